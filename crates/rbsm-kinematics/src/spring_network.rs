//! The classic rigid-body-spring network (`spring-network`): Kawai's RBSM as used on Voronoi cells
//! by Bolander and co-workers (RBSN) and by lattice codes such as OOFEM's — rigid cells with a
//! translation and a rotation, joined on every facet by a normal and a tangential spring at the
//! facet midpoint and a rotational spring, **without** Poisson coupling. It is the baseline the
//! Poisson-coupled models (`rbsm`, `fe-rbsm`) improve on.
//!
//! # Degrees of freedom, contact points, jump
//! As in [`crate::beam_particle`]: $(u_I, v_I, \theta_I)$ at every nucleus, one CP at the midpoint
//! of every facet $f = (i, j)$ of non-zero length, with normal $\mathbf n$ (from $i$ to $j$),
//! tangent $\mathbf t = (-n_y, n_x)$, facet length $b$, area $A = b\,t$, nucleus distance $l$, and the
//! jump of the two rigid motions at the CP $[\mathbf u_{CP}] = \mathbf J_f\mathbf q_f$
//! ([`FacetLink`]); $u_N = \mathbf n\cdot[\mathbf u_{CP}]$, $u_T = \mathbf t\cdot[\mathbf u_{CP}]$. The CP
//! stands for the kite nucleus–facet–nucleus, of area $b\,l/2$.
//!
//! # Springs
//! $$
//! f_N = k_N u_N,\quad k_N = \frac{E_n A}{l},\qquad f_T = k_T u_T,\quad k_T = \alpha\,k_N,\qquad
//! M = k_\theta(\theta_j - \theta_i),\quad k_\theta = \kappa\,\frac{E_b\,t\,b^3}{12\,l},
//! $$
//! with the facet force $\mathbf f = f_N\mathbf n + f_T\mathbf t$ acting on the jump (cell $j$
//! receives $+\mathbf f$, cell $i$ receives $-\mathbf f$, and their moments about the nuclei enter
//! through the $\theta$ columns of $\mathbf J_f$), and the moment $M$ on $\theta_j$ ($-M$ on
//! $\theta_i$). $E_n$ is the normal modulus of the network and $\alpha$ its shear-to-normal
//! stiffness ratio; there is no term in the cells' volumetric strain. The rotational spring is
//! the bending stiffness the `rbsm` kinematics uses: $E_b$ the in-plane Young's modulus of the law
//! ($E$ in plane stress, $E/(1-\nu^2)$ in plane strain, [`ElasticLaw::bending_modulus`]) and
//! $\kappa$ = [`SpringNetwork::rot_factor`] (1 by default). It does not act in a uniform field
//! (all $\theta$ equal). The potential is
//! $$
//! U = \sum_f \tfrac12\big(k_N u_N^2 + k_T u_T^2 + k_\theta(\theta_j - \theta_i)^2\big),\qquad
//! \mathbf K = \sum_f \Big[\mathbf J_f^T\big(k_N\mathbf n\mathbf n^T + k_T\mathbf t\mathbf t^T\big)\mathbf J_f +
//! k_\theta(\mathbf e_{\theta_j} - \mathbf e_{\theta_i})(\mathbf e_{\theta_j} - \mathbf e_{\theta_i})^T\Big],
//! $$
//! one symmetric 6 × 6 block per facet over $[u_i, v_i, \theta_i, u_j, v_j, \theta_j]$. Its zero-energy
//! modes are the two translations and the rigid rotation.
//!
//! # Choosing $E_n$ and $\alpha$: the affine estimate
//! A network has no Poisson ratio of its own; one chooses $E_n$ and $\alpha$ so that its
//! response to a uniform strain approximates the law's $(E, \nu)$. Impose the affine field
//! $\mathbf u = \mathbf a + (\boldsymbol\varepsilon + \mathbf W)\mathbf x$ on all DOFs, with every
//! $\theta_I$ equal to the rotation $\omega$ of $\mathbf W$. The two rigid motions of a facet then differ
//! by $\boldsymbol\varepsilon(\mathbf x_j - \mathbf x_i)$ at every point, so $[\mathbf u] = l\,\boldsymbol\varepsilon\mathbf n$,
//! $u_N = l\,\varepsilon_{nn}$, $u_T = l\,\varepsilon_{nt}$ (tensor shear), and the energy of the
//! facet is
//! $$
//! U_f = \tfrac12 E_n\,b\,t\,l\,\big(\varepsilon_{nn}^2 + \alpha\,\varepsilon_{nt}^2\big)
//! = E_n\,t\,w_f|\Omega|\,\big(\alpha\,|\boldsymbol\varepsilon\mathbf n|^2 + (1-\alpha)\,\varepsilon_{nn}^2\big),
//! \qquad w_f = \frac{b_f l_f}{2|\Omega|},
//! $$
//! using $\varepsilon_{nt}^2 = |\boldsymbol\varepsilon\mathbf n|^2 - \varepsilon_{nn}^2$. The kites tile the
//! domain, so the weights $w_f$ sum to 1, and the energy density is
//! $$
//! \frac{U}{|\Omega|\,t} = E_n\Big[\alpha\,\boldsymbol\varepsilon^2 : \mathbf F_2 + (1-\alpha)\,\boldsymbol\varepsilon : \mathbf F_4 : \boldsymbol\varepsilon\Big],
//! \qquad \mathbf F_2 = \sum_f w_f\,\mathbf n\otimes\mathbf n,\quad \mathbf F_4 = \sum_f w_f\,\mathbf n\otimes\mathbf n\otimes\mathbf n\otimes\mathbf n ,
//! $$
//! with the fabric tensors $\mathbf F_2$, $\mathbf F_4$ of the network.
//!
//! * $\mathbf F_2 = \tfrac12\mathbf I$ **exactly**, on any mesh. Per cell, the divergence theorem gives
//!   $\oint(\mathbf x - \mathbf x_I)\otimes\mathbf n_{\rm out}\,ds = V_I\mathbf I$; summed over the cells, the two
//!   sides of a facet combine into $b\,(\mathbf x_j - \mathbf x_i)\otimes\mathbf n = b\,l\,\mathbf n\otimes\mathbf n$,
//!   and the halves of a boundary edge owned by its two boundary nuclei cancel, so
//!   $\sum_f b_f l_f\,\mathbf n\otimes\mathbf n = |\Omega|\,\mathbf I$.
//! * $\mathbf F_4$ is isotropic only statistically. For normals spread uniformly in angle it is
//!   $\langle n_in_jn_kn_l\rangle = \tfrac18(\delta_{ij}\delta_{kl} + \delta_{ik}\delta_{jl} + \delta_{il}\delta_{jk})$,
//!   i.e. $\boldsymbol\varepsilon : \mathbf F_4 : \boldsymbol\varepsilon = \tfrac18\big((\operatorname{tr}\boldsymbol\varepsilon)^2 + 2\,\boldsymbol\varepsilon : \boldsymbol\varepsilon\big)$.
//!
//! Then the energy density is $\tfrac{\lambda}{2}(\operatorname{tr}\boldsymbol\varepsilon)^2 + \mu\,\boldsymbol\varepsilon : \boldsymbol\varepsilon$,
//! that of an isotropic 2D medium with the in-plane Lamé constants
//! $$
//! \lambda_{\rm aff} = \frac{E_n(1-\alpha)}{4},\qquad \mu_{\rm aff} = \frac{E_n(1+\alpha)}{4},\qquad
//! \kappa_{\rm aff} = \lambda_{\rm aff} + \mu_{\rm aff} = \frac{E_n}{2},
//! $$
//! and in plane stress ($\nu = \lambda/(\lambda + 2\mu)$, $E = 4\mu(\lambda + \mu)/(\lambda + 2\mu)$)
//! $$
//! \boxed{\ \nu_{\rm aff} = \frac{1-\alpha}{3+\alpha},\qquad E_{\rm aff} = \frac{2E_n(1+\alpha)}{3+\alpha}\ }
//! \qquad\Longleftrightarrow\qquad
//! \alpha = \frac{1-3\nu}{1+\nu},\qquad E_n = \frac{E(3+\alpha)}{2(1+\alpha)} \;\Big(= \frac{E}{1-\nu}\Big).
//! $$
//! ([`affine_constants`], [`alpha_from_nu`].) As $\alpha$ runs over $[0, \infty)$, $\nu_{\rm aff}$
//! runs from $1/3$ down to $-1$ (excluded): the network cannot represent $\nu > 1/3$.
//! $\alpha = 1$ gives $\nu = 0$, $E = E_n$ exactly on any mesh (only $\mathbf F_2$ enters).
//!
//! **It is an upper bound on the stiffness.** The affine field is kinematically admissible for
//! any test that prescribes the boundary displacements of a uniform strain, and the network's
//! solution minimises the potential energy among admissible fields; the real network relaxes
//! away from the affine field (non-affinely: each cell moves and rotates to balance its own
//! facets), so its energy, hence its apparent stiffness, is at most the affine one. Under an
//! isotropic strain there is nothing to relax: the facet forces $E_n A\,\varepsilon\,\mathbf n$ are the
//! tractions of a uniform pressure, whose resultant and moment vanish over every closed cell, so
//! an interior cell is in equilibrium for every $\alpha$ and the bulk modulus $E_n/2$ is exact.
//! The relaxation is purely deviatoric: the apparent $\mu$ is below $\mu_{\rm aff}$, so the
//! apparent $E = 4\kappa\mu/(\kappa + \mu)$ is **below** $E_{\rm aff}$ and the apparent
//! $\nu = (\kappa - \mu)/(\kappa + \mu)$ is **above** $\nu_{\rm aff}$. At $\alpha = 1$ the facet force
//! $E_n A\,\boldsymbol\varepsilon\mathbf n$ is the traction of the uniform stress $E_n\boldsymbol\varepsilon$ for every
//! strain, interior cells are in equilibrium, and only the boundary cells (whose boundary
//! edges carry no CP) relax. The amount of relaxation depends on the mesh and is measured, not
//! predicted. Under uniaxial tension on random 100 mm squares with s = 5 mm (three seeds), the
//! apparent $E$ is 0.1 % below $E_{\rm aff}$ at $\alpha = 1$, 0.1–1.2 % below at $\alpha = 0.5$,
//! 3.4–5.6 % below at $\alpha = 0.25$ and 23–26 % below at $\alpha = 10^{-3}$, and the apparent
//! $\nu$ is 1–8 % above $\nu_{\rm aff}$ at $\alpha = 0.5$ and 12–19 % above at $\alpha = 0.25$.
//!
//! # Parameters and their resolution from the law
//! [`SpringNetwork::alpha`] is `None` by default: $\alpha$ then comes from the law's in-plane
//! Poisson ratio $\nu'$ ([`ElasticLaw::nu_in_plane`]: $\nu$ in plane stress, $\nu/(1-\nu)$ in plane
//! strain) by the affine estimate, **clamped** below at [`ALPHA_MIN`] $= 10^{-3}$:
//! $\alpha = \max\big(\alpha_{\min}, (1-3\nu')/(1+\nu')\big)$. For $\nu' > 1/3$ (plane stress
//! $\nu > 1/3$, plane strain $\nu > 1/4$) the law cannot be matched; the network then has almost
//! no shear springs, matches the law's in-plane Young's modulus and has the affine Poisson ratio
//! $\nu_{\rm aff}(10^{-3}) = 0.3328$, the nearest it can represent. An explicit `alpha` is clamped
//! the same way. The floor is not 0 because at $\alpha = 0$ the network has a fourth zero-energy
//! mode: all cells rotating by the same $\theta$ while the translations stay at rest stretches no
//! normal spring ($u_N = \mathbf n\cdot\Delta\mathbf u - s\,\Delta\theta$, with $s$ the offset of the
//! CP from the nucleus segment, depends on the relative rotation only) and bends no rotational
//! spring; only the shear springs ($u_T$ contains $-l\,\theta$) tie the rotations to the
//! translations. Give an explicit `alpha` to choose another compromise. In every
//! case $E_n = E'(3+\alpha)/(2(1+\alpha))$ with $E'$ the in-plane Young's modulus
//! ($4\mu(\lambda + \mu)/(\lambda + 2\mu)$ with the law's in-plane Lamé constants: $E$ in plane stress),
//! so the affine Young's modulus is the law's; with an explicit $\alpha$ the affine Poisson ratio is
//! $\nu_{\rm aff}(\alpha)$, whatever the law's. Because only the in-plane constants enter, a
//! plane-strain law with the mapped constants $E^* = E(1+2\nu)/(1+\nu)^2$, $\nu^* = \nu/(1+\nu)$
//! gives the same stiffness as the plane-stress law $(E, \nu)$.
//!
//! In a case file: `[kinematics.spring-network] alpha = 0.5` (a negative value, the default
//! $-1$, means "from the law"), `rot_factor = 1` ($\kappa$, in $[0, 1000]$).
//!
//! # Uniform strain
//! The network reproduces a uniform strain (every CP strain and stress exact, zero force on
//! interior cells) only when its springs are isotropic, $\alpha = 1$, and the law's $\nu$ is 0
//! (so that $E_n = E$ and the law's stress is $E\boldsymbol\varepsilon$). With $\alpha$ from the law that is
//! the case $\nu = 0$: it declares [`UniformStrain::Restricted`] `{ nu: 0 }`. With an explicit
//! $\alpha \ne 1$ there is no Poisson ratio at which it is exact, and it declares
//! [`UniformStrain::Inexact`] (the check is then skipped). For $\nu \ne 0$
//! (α ≠ 1) the affine field is not in equilibrium — the facet tractions $E_n(\varepsilon_{nn}, \alpha\varepsilon_{nt})$
//! are not those of any uniform stress — and the CP stresses scatter even under a uniform load.
//!
//! # Output at a CP
//! $\varepsilon_N = u_N/l$, $\varepsilon_T = u_T/l$ (tensor), $\sigma_N = f_N/A = E_n\varepsilon_N$ and
//! $\sigma_T = f_T/A = \alpha E_n\varepsilon_T$: the spring forces. The network has no lateral strain;
//! for the report, $\varepsilon_L$ is post-processed as the lateral strain $\mathbf t\cdot\bar{\boldsymbol\varepsilon}\,\mathbf t$
//! of the area-weighted mean $\bar{\boldsymbol\varepsilon}$ of the constant strains of the Delaunay
//! triangles that share the edge $ij$ (one or two; computed from the nuclei's translations, exact
//! for an affine field, zero for a rigid motion; [`lateral_strain`]), and
//! $\sigma_L = (\lambda_{\rm aff} + 2\mu_{\rm aff})\varepsilon_L + \lambda_{\rm aff}\varepsilon_N$ with the affine
//! Lamé constants (the law's own when $\alpha$ comes from the law and $\nu' \le 1/3$). Neither enters
//! the forces.

use rayon::prelude::*;
use rbsm_geometry::{FacetId, Tessellation, Vector2};
use rbsm_material::ElasticLaw;

use crate::{
    Component, ContactPoint, CpState, DofId, Kinematics, RigidMode, Symmetry, UniformStrain,
    conformance::translation_and_rotation_modes,
    cracking::{Cracking, Damage, scaled_stresses},
    facet::{
        FacetLink, cells_of_facets, facet_contact_points, facet_law_strains_into,
        gather_facet_contributions, regather_cells,
    },
    fe_cst::cst_b,
    in_plane_young, to_global,
};

/// The rigid-body-spring network kinematics (`spring-network`): $u, v, \theta$ per cell, one CP
/// per facet, normal, tangential and rotational springs, no Poisson coupling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringNetwork {
    /// The shear-to-normal stiffness ratio $\alpha = k_T/k_N$, used as at least [`ALPHA_MIN`].
    /// `None` (the default; also any negative or NaN value):
    /// $\alpha = \max(\alpha_{\min}, (1-3\nu')/(1+\nu'))$ from the law's in-plane Poisson ratio
    /// $\nu'$ ([`alpha_from_nu`]).
    pub alpha: Option<f64>,
    /// Multiplier $\kappa$ of the rotational stiffness $k_\theta = \kappa\,E_b t b^3/(12 l)$ (1 by
    /// default; 0 removes it).
    pub rot_factor: f64,
}

impl Default for SpringNetwork {
    fn default() -> Self {
        Self {
            alpha: None,
            rot_factor: 1.0,
        }
    }
}

/// The affine (uniform-strain) estimate of a network's in-plane constants in plane stress:
/// $(E, \nu) = \big(2E_n(1+\alpha)/(3+\alpha),\ (1-\alpha)/(3+\alpha)\big)$.
pub fn affine_constants(e_n: f64, alpha: f64) -> (f64, f64) {
    (
        2.0 * e_n * (1.0 + alpha) / (3.0 + alpha),
        (1.0 - alpha) / (3.0 + alpha),
    )
}

/// The affine estimate's in-plane Lamé constants $(\lambda, \mu) = \big(E_n(1-\alpha)/4,\ E_n(1+\alpha)/4\big)$ (MPa).
pub fn affine_lame(e_n: f64, alpha: f64) -> (f64, f64) {
    (0.25 * e_n * (1.0 - alpha), 0.25 * e_n * (1.0 + alpha))
}

/// The smallest $\alpha$ used, $10^{-3}$ (affine Poisson ratio 0.3328): at $\alpha = 0$ a common
/// rotation of all cells costs no energy.
pub const ALPHA_MIN: f64 = 1e-3;

/// The $\alpha$ whose affine Poisson ratio is `nu`, clamped below at [`ALPHA_MIN`]:
/// $\max\big(\alpha_{\min}, (1-3\nu)/(1+\nu)\big)$ for $\nu > -1$.
pub fn alpha_from_nu(nu: f64) -> f64 {
    ((1.0 - 3.0 * nu) / (1.0 + nu)).max(ALPHA_MIN)
}

/// The lateral strain $\mathbf t\cdot\bar{\boldsymbol\varepsilon}\,\mathbf t$ at facet `f`:
/// $\bar{\boldsymbol\varepsilon}$ is the area-weighted mean of the constant strains of the Delaunay
/// triangles that own its half-facets, from the translations of `u` (3 DOFs per cell).
pub fn lateral_strain(tess: &Tessellation, f: FacetId, u: &[f64]) -> f64 {
    let fc = &tess.facets()[f.index()];
    let t = tess.facet_geometry(f).tangent;
    let (mut sum, mut w) = (0.0, 0.0);
    for hf in fc.half_facets.iter().filter(|h| !h.is_none()) {
        let tri = tess.half_facets()[hf.index()].tri;
        let (b, area) = cst_b(tess, tri);
        let nodes = tess.triangles()[tri.index()].nodes;
        let ue: [f64; 6] = std::array::from_fn(|k| u[3 * nodes[k / 2].index() + k % 2]);
        let e: [f64; 3] = b.map(|row| row.iter().zip(&ue).map(|(b, u)| b * u).sum());
        sum += area * (e[0] * t.x * t.x + e[1] * t.y * t.y + e[2] * t.x * t.y);
        w += area;
    }
    sum / w
}

impl SpringNetwork {
    /// The network with an explicit $\alpha$ and $\kappa = 1$.
    pub fn with_alpha(alpha: f64) -> Self {
        Self {
            alpha: Some(alpha),
            rot_factor: 1.0,
        }
    }

    /// The $\alpha$ used with `law`: the explicit one if non-negative (at least [`ALPHA_MIN`]),
    /// else [`alpha_from_nu`] of the law's in-plane Poisson ratio.
    pub fn alpha_for(&self, law: &ElasticLaw) -> f64 {
        match self.alpha {
            Some(a) if a >= 0.0 => a.max(ALPHA_MIN),
            _ => alpha_from_nu(law.nu_in_plane()),
        }
    }

    /// The normal modulus $E_n = E'(3+\alpha)/(2(1+\alpha))$ (MPa) used with `law`, $E'$ its
    /// in-plane Young's modulus ([`in_plane_young`]).
    pub fn normal_modulus(&self, law: &ElasticLaw) -> f64 {
        let a = self.alpha_for(law);
        in_plane_young(law) * (3.0 + a) / (2.0 * (1.0 + a))
    }

    /// The spring stiffnesses $(k_N, k_T) = (E_n A/l,\ \alpha E_n A/l)$ of a facet (N/mm).
    pub fn spring_stiffnesses(&self, link: &FacetLink, law: &ElasticLaw) -> (f64, f64) {
        let k_n = self.normal_modulus(law) * link.b * law.thickness() / link.l;
        (k_n, self.alpha_for(law) * k_n)
    }

    /// The block of facet `block` with its secant factor `keep` $= 1 - \omega_f$:
    /// $(1-\omega_f)[\mathbf J^T(k_N\mathbf n\mathbf n^T + k_T\mathbf t\mathbf t^T)\mathbf J + k_\theta(\ldots)]$.
    fn block_values_with(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        keep: f64,
        block: usize,
        k: &mut [f64],
    ) {
        // Jᵀ(k_N n nᵀ + k_T t tᵀ)J + k_θ (e_θj − e_θi)(e_θj − e_θi)ᵀ.
        let link = FacetLink::new(tess, FacetId(block as u32));
        let (k_n, k_t) = self.spring_stiffnesses(&link, law);
        let (k_n, k_t) = (keep * k_n, keep * k_t);
        let gn = link.jump_transpose(link.normal);
        let gt = link.jump_transpose(link.tangent);
        let kt = keep * link.k_theta(law, self.rot_factor);
        for r in 0..6 {
            for c in 0..6 {
                k[6 * r + c] = k_n * gn[r] * gn[c] + k_t * gt[r] * gt[c];
            }
        }
        k[6 * 2 + 2] += kt;
        k[6 * 5 + 5] += kt;
        k[6 * 2 + 5] -= kt;
        k[6 * 5 + 2] -= kt;
    }

    /// $\mathbf F^{\rm int}$ with the secant factors `keep(f)` of the facets.
    fn internal_force_with(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        keep: &(impl Fn(usize) -> f64 + Sync),
        u: &[f64],
        f: &mut [f64],
    ) {
        // Each facet's generalised force on q_f (Jᵀ f plus the moments), then a gather per cell
        // in `cell_facets` order (deterministic, no write conflicts).
        let contributions: Vec<[f64; 6]> = (0..tess.facets().len())
            .into_par_iter()
            .map(|k| self.facet_force(tess, law, keep(k), k, u))
            .collect();
        gather_facet_contributions(tess, &contributions, f);
    }

    /// Facet `k`'s generalised force on its cells' DOFs with the secant factor `w`.
    fn facet_force(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        w: f64,
        k: usize,
        u: &[f64],
    ) -> [f64; 6] {
        let link = FacetLink::new(tess, FacetId(k as u32));
        let [i, j] = link.cells.map(|c| c.index());
        let force = w * Self::force(&link, self.spring_stiffnesses(&link, law), link.jump(u));
        let mut g = link.jump_transpose(force);
        let moment = w * link.k_theta(law, self.rot_factor) * (u[3 * j + 2] - u[3 * i + 2]);
        g[2] -= moment;
        g[5] += moment;
        g
    }

    /// The facet force $\mathbf f = k_N u_N\mathbf n + k_T u_T\mathbf t$ (N) for a jump.
    #[inline]
    fn force(link: &FacetLink, k: (f64, f64), jump: Vector2) -> Vector2 {
        (k.0 * jump.dot(&link.normal)) * link.normal
            + (k.1 * jump.dot(&link.tangent)) * link.tangent
    }
}

impl Kinematics for SpringNetwork {
    fn id(&self) -> &'static str {
        "spring-network"
    }

    fn dof_components(&self) -> &'static [Component] {
        &[Component::U, Component::V, Component::Theta]
    }

    fn symmetry(&self) -> Symmetry {
        Symmetry::Symmetric
    }

    fn uniform_strain(&self) -> UniformStrain {
        match self.alpha {
            Some(a) if a >= 0.0 && a != 1.0 => UniformStrain::Inexact,
            _ => UniformStrain::Restricted { nu: 0.0 },
        }
    }

    fn rigid_modes(&self, tess: &Tessellation) -> Vec<RigidMode> {
        translation_and_rotation_modes(tess, true)
    }

    fn contact_points(&self, tess: &Tessellation) -> Vec<ContactPoint> {
        facet_contact_points(tess)
    }

    fn block_count(&self, tess: &Tessellation) -> usize {
        tess.facets().len()
    }

    fn block_dofs_into(&self, tess: &Tessellation, block: usize, dofs: &mut Vec<DofId>) {
        dofs.clear();
        for c in tess.facets()[block].cells {
            dofs.extend((0..3).map(|m| DofId(3 * c.0 + m)));
        }
    }

    fn block_values_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        block: usize,
        k: &mut [f64],
    ) {
        self.block_values_with(tess, law, 1.0, block, k);
    }

    fn internal_force_into(&self, tess: &Tessellation, law: &ElasticLaw, u: &[f64], f: &mut [f64]) {
        self.internal_force_with(tess, law, &|_| 1.0, u, f);
    }

    fn cp_force(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        cp: &ContactPoint,
        u: &[f64],
    ) -> Vector2 {
        let link = FacetLink::new(tess, cp.facet);
        Self::force(&link, self.spring_stiffnesses(&link, law), link.jump(u))
    }

    fn stress_recovery(&self) -> crate::StressRecovery {
        crate::StressRecovery::CellAverage
    }

    fn cp_state(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        cp: &ContactPoint,
        u: &[f64],
    ) -> CpState {
        self.elastic_cp_state(tess, law, cp, u)
    }

    fn cracking(&self) -> Option<&dyn Cracking> {
        Some(self)
    }
}

impl SpringNetwork {
    fn elastic_cp_state(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        cp: &ContactPoint,
        u: &[f64],
    ) -> CpState {
        let link = FacetLink::new(tess, cp.facet);
        let jump = link.jump(u);
        let eps_n = jump.dot(&link.normal) / link.l;
        let eps_t = jump.dot(&link.tangent) / link.l;
        let eps_l = lateral_strain(tess, cp.facet, u);
        let (e_n, alpha) = (self.normal_modulus(law), self.alpha_for(law));
        let (lam, mu) = affine_lame(e_n, alpha);
        let eps_nlt = [eps_n, eps_l, eps_t];
        let sigma_nlt = [
            e_n * eps_n,
            (lam + 2.0 * mu) * eps_l + lam * eps_n,
            alpha * e_n * eps_t,
        ];
        CpState {
            eps_nlt,
            sigma_nlt,
            eps_xy: to_global(link.normal, eps_nlt),
            sigma_xy: to_global(link.normal, sigma_nlt),
            sigma_rec_xy: None,
        }
    }
}

/// Damage on the network (`spring-network`, as OOFEM's lattice): $(1-\omega_f)$ on the normal,
/// shear and rotational springs of the facet. Symmetric secant stiffness;
/// $U = \sum_f\tfrac12(1-\omega_f)(k_N u_N^2 + k_T u_T^2 + k_\theta\Delta\theta^2)$, so
/// $r_f = \tfrac12(k_N u_N^2 + k_T u_T^2 + k_\theta\Delta\theta^2)$. The law reads
/// $\varepsilon_N = u_N/l$, $\varepsilon_T = u_T/l$ and $E_N = E_n$, the network's normal modulus.
impl Cracking for SpringNetwork {
    fn normal_modulus(&self, law: &ElasticLaw) -> f64 {
        SpringNetwork::normal_modulus(self, law)
    }

    /// Every stiffness of the network is a facet's (springs in $E_n$, which is linear in
    /// $E$ at a fixed $\nu$): the factor $\varphi_f$ scales the facet's springs exactly.
    fn supports_phases(&self) -> bool {
        true
    }

    fn secant_symmetry(&self) -> Symmetry {
        Symmetry::Symmetric
    }

    fn law_strains_into(
        &self,
        tess: &Tessellation,
        _law: &ElasticLaw,
        cps: &[ContactPoint],
        u: &[f64],
        out: &mut [[f64; 2]],
    ) {
        facet_law_strains_into(tess, cps, u, out);
    }

    fn damage_blocks_into(
        &self,
        _tess: &Tessellation,
        cps: &[ContactPoint],
        cp: usize,
        blocks: &mut Vec<usize>,
    ) {
        // A facet's springs are its block alone.
        blocks.clear();
        blocks.push(cps[cp].facet.index());
    }

    fn secant_block_values_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        block: usize,
        k: &mut [f64],
    ) {
        let keep = damage.keep_of_facet(block);
        self.block_values_with(tess, law, keep, block, k);
    }

    fn tangent_block_values_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        rates: &[[f64; 2]],
        u: &[f64],
        block: usize,
        k: &mut [f64],
    ) {
        self.secant_block_values_into(tess, law, damage, block, k);
        let Some(cp) = damage.cp_of_facet(FacetId(block as u32)) else {
            return;
        };
        let [r_n, r_t] = rates[cp];
        if r_n == 0.0 && r_t == 0.0 {
            return;
        }
        // ∂F/∂ω = −φ (the facet's elastic generalised force); ∂ω/∂q = (r_N Jᵀn + r_T Jᵀt)/l.
        let link = FacetLink::new(tess, FacetId(block as u32));
        let [i, j] = link.cells.map(|c| c.index());
        let phi = damage.stiffness(cp);
        let force = phi * Self::force(&link, self.spring_stiffnesses(&link, law), link.jump(u));
        let mut g = link.jump_transpose(force);
        let moment = phi * link.k_theta(law, self.rot_factor) * (u[3 * j + 2] - u[3 * i + 2]);
        g[2] -= moment;
        g[5] += moment;
        let dw = link.jump_transpose((r_n / link.l) * link.normal + (r_t / link.l) * link.tangent);
        for r in 0..6 {
            for c in 0..6 {
                k[6 * r + c] -= g[r] * dw[c];
            }
        }
    }

    fn secant_internal_force_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        u: &[f64],
        f: &mut [f64],
    ) {
        let keep = |k: usize| damage.keep_of_facet(k);
        self.internal_force_with(tess, law, &keep, u, f);
    }

    fn secant_internal_force_rows_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        cps: &[ContactPoint],
        changed: &[usize],
        u: &[f64],
        f: &mut [f64],
        rows: &mut Vec<usize>,
    ) -> bool {
        // A CP's factor enters its facet's force alone, which reaches the facet's two cells:
        // gather those again, each in full.
        let cells = cells_of_facets(tess, changed.iter().map(|&c| cps[c].facet.index()));
        regather_cells(
            tess,
            &cells,
            |k| self.facet_force(tess, law, damage.keep_of_facet(k), k, u),
            f,
            rows,
        );
        true
    }

    fn release_rates_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        u: &[f64],
        r: &mut [f64],
    ) {
        r.par_iter_mut()
            .zip(damage.contact_points())
            .enumerate()
            .for_each(|(k, (r, cp))| {
                let link = FacetLink::new(tess, cp.facet);
                let [i, j] = link.cells.map(|c| c.index());
                let (k_n, k_t) = self.spring_stiffnesses(&link, law);
                let jump = link.jump(u);
                let (u_n, u_t) = (jump.dot(&link.normal), jump.dot(&link.tangent));
                let dth = u[3 * j + 2] - u[3 * i + 2];
                *r = damage.stiffness(k)
                    * 0.5
                    * (k_n * u_n * u_n
                        + k_t * u_t * u_t
                        + link.k_theta(law, self.rot_factor) * dth * dth);
            });
    }

    fn secant_cp_states_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        u: &[f64],
        out: &mut [CpState],
    ) {
        out.par_iter_mut()
            .zip(damage.contact_points())
            .zip(damage.omega())
            .enumerate()
            .for_each(|(k, ((st, cp), &om))| {
                let keep = damage.stiffness(k) * (1.0 - om);
                *st = scaled_stresses(self.elastic_cp_state(tess, law, cp, u), keep);
            });
    }
}
