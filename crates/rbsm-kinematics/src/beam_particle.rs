//! RBSM: the beam-particle model of Mariotti (2007) and Monasse & Mariotti (2012), as used by
//! Safarnejad & Shahbeyk (2016, §2, eqs. (1)–(13)) — rigid Voronoi cells with a translation and a
//! rotation at the nucleus, joined on every facet by a normal and a tangential spring at the facet
//! midpoint, coupled through the volumetric strain of the two cells (the Poisson effect), and by a
//! flexural beam between the two nuclei.
//!
//! # Degrees of freedom and contact points
//! Every cell $I$ has $(u_I, v_I, \theta_I)$ at its nucleus $\mathbf x_I$; a rigid motion moves a
//! point $\mathbf x$ of the cell by $(u_I - \theta_I(y - y_I),\ v_I + \theta_I(x - x_I))$. Every
//! facet $f = (i, j)$, $i < j$, of non-zero length carries one CP at its midpoint
//! $\mathbf x_{CP}$, with the facet's unit normal $\mathbf n$ (from $i$ to $j$), tangent
//! $\mathbf t = (-n_y, n_x)$, length $b$, area $A = b\,t$ and nucleus distance $l$. The CP stands for
//! the kite nucleus–facet–nucleus, of area $b\,l/2$ (the kites tile the domain).
//!
//! # Displacement jump (eqs. (4)–(8))
//! The jump of the two rigid motions at the CP is $[\mathbf u_{CP}] = \mathbf J_f\mathbf q_f$ with
//! $\mathbf q_f = [u_i, v_i, \theta_i, u_j, v_j, \theta_j]^T$ and
//! $$
//! \mathbf J_f = \begin{bmatrix} -1 & 0 & y_{CP} - y_i & 1 & 0 & y_j - y_{CP}\\
//! 0 & -1 & x_i - x_{CP} & 0 & 1 & x_{CP} - x_j \end{bmatrix}
//! $$
//! (the printed eq. (7)); $u_N = \mathbf n\cdot[\mathbf u_{CP}] = \varepsilon_N l$ and
//! $u_T = \mathbf t\cdot[\mathbf u_{CP}] = \varepsilon_T l$ (eqs. (4)–(5)). Under an affine field
//! $\mathbf u = \mathbf a + (\boldsymbol\varepsilon + \mathbf W)\mathbf x$ with every $\theta_I$ equal to
//! the rotation $\omega$ of $\mathbf W$, the jump is $l\,\boldsymbol\varepsilon\mathbf n$ everywhere on
//! the facet, so $\varepsilon_N = \varepsilon_{nn}$ and $\varepsilon_T = \varepsilon_{nt}$, the
//! **tensor** shear strain.
//!
//! # Volumetric strain of a cell (eqs. (11)–(12))
//! $$
//! \varepsilon_V^{(I)} = \frac{1}{2V_I}\sum_{f \ni I} A_f\,u_{N,f},\qquad V_I = (\text{cell area})\,t,
//! \qquad \bar\varepsilon_V^{\,f} = \tfrac12\big(\varepsilon_V^{(i)} + \varepsilon_V^{(j)}\big).
//! $$
//! The sum runs over the cell's facets that carry a CP ($u_{N,f}$ does not depend on which cell is
//! taken first); the thickness cancels. The factor is $1/(2V)$, not $1/V$: by the divergence
//! theorem, $\varepsilon_V V$ is the flux of the displacement relative to the cell's own rigid
//! motion (which does not change its area) through the cell's contour. Taking the facet's
//! displacement as the mean of the two rigid motions, it is $\tfrac12[\mathbf u]$ relative to cell
//! $I$, affine along the facet, so the facet contributes $\tfrac12 A_f u_{N,f}$. In the boundary
//! cells of the default geometry (nuclei on the boundary) the boundary edges pass through the
//! nucleus and carry no CP; no correction for free faces is applied.
//!
//! Under an affine field (all $\theta = \omega$) the estimate of an interior cell is
//! $\varepsilon_V^{(I)} = \operatorname{tr}\boldsymbol\varepsilon - \tfrac1{V_I}\sum_f b_f s_f t\,\varepsilon_{nt,f}$,
//! where $s_f$ is the offset of the facet midpoint from the nucleus–nucleus segment along the
//! tangent of the outward normal. It is exact for every affine field on regular square or
//! hexagonal grids ($s_f = 0$; on the square lattice with nuclei on the edges the boundary cells
//! are exact too) and for an isotropic strain on any mesh ($\varepsilon_{nt} = 0$). On a random
//! mesh the error is proportional to the shear strain on the facets, of order 10 % per cell
//! under uniaxial stress. It is the main source of the RBSM's CP scatter, so this kinematics
//! declares [`UniformStrain::Mean`], not `Exact`. Even the mean is slightly off: the estimate is unbiased cell by cell on average,
//! but its error correlates with the facet orientations, so the volume-weighted mean of the CP
//! stresses over the interior falls short of the deviatoric stress by about 0.6 % on large random
//! meshes and by 1.1–1.7 % on meshes of about 100 cells (measured; an isotropic stress is exact).
//! The declared tolerance is 1 %; the conformance suite checks it on a mesh of about 1100 cells.
//!
//! # Facet force (eqs. (1)–(3), (9)–(10), for plane stress)
//! With the law's in-plane Lamé constants $\mu$ and $\lambda$ ([`ElasticLaw::mu`],
//! [`ElasticLaw::lambda`]), the force of the two springs is
//! $$
//! \mathbf f = f_N\mathbf n + f_T\mathbf t = \frac{2\mu A}{l}[\mathbf u_{CP}] + \lambda A\,\bar\varepsilon_V\,\mathbf n,
//! $$
//! i.e. $f_N = k_N[u_N + \nu'(\bar\varepsilon_V l - u_N)]$ with $k_N = (\lambda + 2\mu)A/l$,
//! $\nu' = \lambda/(\lambda + 2\mu)$, and $f_T = k_T u_T$ with $k_T = 2\mu A/l = EA/((1+\nu)l)$: the
//! printed eqs. (2), (3), (9), (10) rewritten (Monasse & Mariotti's form). It is the force cell $i$
//! receives from cell $j$ and acts on the jump; its moments about the two nuclei enter through the
//! $\theta$ columns of $\mathbf J_f$. The contact stresses are $\sigma_N = f_N/A$ and
//! $\sigma_T = f_T/A = 2\mu\varepsilon_T$. If $\bar\varepsilon_V$ were exact, $\mathbf f$ would be the
//! traction $A\boldsymbol\sigma\mathbf n$ of the continuum; its resultant and (the CP being the facet
//! midpoint) its moment vanish over a closed cell.
//!
//! # Bending beam (the lost eq. (13))
//! The springs already carry the axial and shear forces of the beam joining the two nuclei, so the
//! beam adds only its bending stiffness against the relative rotation:
//! $$
//! U_\theta^f = \tfrac12 k_\theta(\theta_j - \theta_i)^2,\qquad
//! k_\theta = \kappa\,\frac{E_b\,t\,b^3}{12\,l},
//! $$
//! the Euler–Bernoulli stiffness $E_bI/l$ of a bar of length $l$ whose cross-section is the facet
//! ($I = t b^3/12$), with $E_b = E$ in plane stress and $E/(1-\nu^2)$ in plane strain
//! ([`ElasticLaw::bending_modulus`]), and $\kappa$ = [`BeamParticle::kth_factor`] (1 by default)
//! for sensitivity studies. This is the small-rotation, two-dimensional reduction of the flexion
//! energy of Monasse & Mariotti's three-dimensional links. A full 6 × 6 frame element is not
//! used on top of the springs: its shear term $12EI/l^3$ would resist a homogeneous shear. The
//! beam does not act in a homogeneous field (all $\theta$ equal) but stiffens the rotations of
//! a random mesh and so reduces its scatter.
//!
//! # Potential and stiffness
//! The force derives from
//! $$
//! U(\mathbf q) = \sum_f\Big[\frac{\mu A_f}{l_f}\big(u_{N,f}^2 + u_{T,f}^2\big) + \tfrac12 k_{\theta,f}(\theta_j - \theta_i)^2\Big] +
//! \sum_I \frac{\lambda}{2} V_I\big(\varepsilon_V^{(I)}\big)^2 ,
//! $$
//! since $\partial U_{\rm vol}/\partial[\mathbf u]_f = \lambda A_f\bar\varepsilon_V^{\,f}\mathbf n_f$
//! exactly when $\bar\varepsilon_V$ is the simple mean of eq. (11). With
//! $\mathbf g_I = \frac{1}{2V_I}\sum_{f\ni I}A_f\mathbf J_f^T\mathbf n_f$ (so
//! $\varepsilon_V^{(I)} = \mathbf g_I^T\mathbf q$),
//! $$
//! \mathbf K = \sum_f\Big[\frac{2\mu A_f}{l_f}\mathbf J_f^T\mathbf J_f +
//! k_{\theta,f}(\mathbf e_{\theta_j} - \mathbf e_{\theta_i})(\mathbf e_{\theta_j} - \mathbf e_{\theta_i})^T\Big] +
//! \sum_I \lambda V_I\,\mathbf g_I\mathbf g_I^T ,
//! $$
//! symmetric and positive semi-definite, with exactly three zero-energy modes: the two translations
//! and the rigid rotation $u = -\omega y$, $v = \omega x$, $\theta = \omega$. The stiffness comes in
//! `facets + cells` blocks: block $f <$ `facets` is the 6 × 6 spring-and-beam block of facet $f$
//! over $\mathbf q_f$; block `facets` $+ I$ is the volumetric block of cell $I$ over the DOFs of the
//! cell and of its neighbours (the cell first, then the neighbours in the order of
//! [`Tessellation::cell_facets`]). The volumetric term couples second neighbours. Its blocks are
//! declared as outer products ([`Kinematics::outer_product_blocks`],
//! [`BeamParticle::volumetric_vector_with`]), so a solver can keep the cells' pressures
//! $\pi_I = \lambda V_I\varepsilon_V^{(I)}$ as unknowns instead: the system
//! $\begin{bmatrix}\mathbf K_s & \mathbf G^T\\ \mathbf G & -\boldsymbol\Lambda^{-1}\end{bmatrix}$, with
//! $\mathbf K_s$ the springs and beams, the rows of $\mathbf G$ the $\mathbf g_I^T$ and
//! $\boldsymbol\Lambda = \operatorname{diag}(\lambda V_I)$, couples first neighbours only.
//! [`Kinematics::internal_force_into`] evaluates $\mathbf K\mathbf q = \sum_f\mathbf J_f^T\mathbf f_f$
//! plus the beam moments from the forces themselves, with all the cells' volumetric strains
//! computed in one pass.
//!
//! # Output at a CP
//! $\varepsilon_N = u_N/l$, $\varepsilon_T = u_T/l$ (tensor) and $\varepsilon_L = \bar\varepsilon_V - \varepsilon_N$,
//! the lateral strain that completes the 2D trace; the stresses follow from
//! [`CpState::from_local_strain`] ($\sigma_N = C_{11}\varepsilon_N + \lambda\varepsilon_L = f_N/A$,
//! $\sigma_L = C_{11}\varepsilon_L + \lambda\varepsilon_N$, $\sigma_T = 2\mu\varepsilon_T = f_T/A$) and are
//! rotated to $x, y$. $\sigma_L$ is a post-processed value; no force corresponds to it.
//!
//! # Where this follows and where it departs from the printed equations
//! * **Plane stress (departure).** Eqs. (2) and (9) print the plane-strain constants:
//!   $k_N(1 - \tfrac{\nu}{1-\nu}) = 2\mu A/l$ and $k_N\tfrac{\nu}{1-\nu}l = \lambda A$ with the
//!   plane-strain $\lambda = E\nu/((1+\nu)(1-2\nu))$. The paper analyses plane stress, and its own
//!   results show plane-stress behaviour (mean $\nu/\nu_0 \approx 1$, where the printed constants
//!   give an in-plane Poisson ratio $\nu/(1-\nu)$, i.e. $\nu/\nu_0 = 1.25$ for $\nu = 0.2$). Only
//!   $\lambda^* = E\nu/(1-\nu^2)$ reproduces a uniform plane-stress state, so in plane stress the
//!   law's $\lambda^*$ is used: $k_N = EA/((1-\nu^2)l)$, $f_N = k_N[u_N + \nu(\bar\varepsilon_V l - u_N)]$.
//!   The printed formulas are recovered with a plane-strain law, and a plane-strain law with
//!   $E^* = E(1+2\nu)/(1+\nu)^2$, $\nu^* = \nu/(1+\nu)$ gives the same stiffness as the
//!   plane-stress law with $(E, \nu)$.
//! * **Eq. (13) (reconstruction).** The beam's stiffness is missing from the text; it is
//!   reconstructed as the bending stiffness $k_\theta = E_b t b^3/(12 l)$ above.
//! * **The factor $1/(2V)$ of eq. (12) (kept).** It is right as printed (see the divergence
//!   argument above); $1/V$ would double every volumetric strain.
//! * **The simple mean of eq. (11) (kept).** It is the choice that makes the force derive from the
//!   potential $U$, hence a symmetric stiffness. A mean weighted by the position of the CP between
//!   the nuclei would not.

use rayon::prelude::*;
use rbsm_geometry::{CellId, FacetId, Tessellation, Vector2};
use rbsm_material::ElasticLaw;

use crate::{
    Component, ContactPoint, CpState, DofId, Kinematics, RigidMode, Symmetry, UniformStrain,
    conformance::translation_and_rotation_modes,
    cracking::{Cracking, Damage, scaled_stresses},
    facet::{
        FacetLink, cells_of_facets, facet_contact_points, facet_law_strains_into,
        gather_facet_contributions, regather_cells,
    },
    in_plane_young,
};

/// The RBSM beam-particle kinematics (`rbsm`): $u, v, \theta$ per cell, one CP per facet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamParticle {
    /// Multiplier $\kappa$ of the bending stiffness $k_\theta = \kappa\,E_b t b^3/(12 l)$ (1 by
    /// default; 0 removes the beam).
    pub kth_factor: f64,
}

impl Default for BeamParticle {
    fn default() -> Self {
        Self { kth_factor: 1.0 }
    }
}

/// The volumetric strain $\varepsilon_V^{(I)} = \frac{1}{2V_I}\sum_{f\ni I}A_f u_{N,f}$ of one cell
/// (eq. (12); the thickness cancels).
pub fn volumetric_strain(tess: &Tessellation, cell: CellId, u: &[f64]) -> f64 {
    let sum: f64 = tess
        .cell_facets(cell)
        .iter()
        .map(|&f| {
            let link = FacetLink::new(tess, f);
            link.b * link.jump(u).dot(&link.normal)
        })
        .sum();
    sum / (2.0 * tess.cell_area(cell))
}

/// The volumetric strains of all cells in one pass over the facets, in cell order.
pub fn volumetric_strains(tess: &Tessellation, u: &[f64]) -> Vec<f64> {
    volumetric_strains_with(tess, u, &|_| 1.0)
}

/// The volumetric strains counting only the elastic part $(1-\omega_f)$ of each facet's opening,
/// $\varepsilon_V^{(I)} = \frac{1}{2V_I}\sum_{f\ni I}(1-\omega_f)A_f u_{N,f}$, with
/// `keep(f)` $= 1 - \omega_f$.
pub fn volumetric_strains_with(
    tess: &Tessellation,
    u: &[f64],
    keep: &(impl Fn(usize) -> f64 + Sync),
) -> Vec<f64> {
    let flux: Vec<f64> = (0..tess.facets().len())
        .into_par_iter()
        .map(|f| {
            let link = FacetLink::new(tess, FacetId(f as u32));
            keep(f) * link.b * link.jump(u).dot(&link.normal)
        })
        .collect();
    cell_strains_from_fluxes(tess, &flux)
}

/// $\varepsilon_V^{(I)}$ from the per-facet $b_f u_{N,f}$, summed per cell in `cell_facets` order.
fn cell_strains_from_fluxes(tess: &Tessellation, flux: &[f64]) -> Vec<f64> {
    (0..tess.cell_count())
        .into_par_iter()
        .map(|c| cell_strain(tess, CellId(c as u32), |k| flux[k]))
        .collect()
}

/// One cell's share of [`cell_strains_from_fluxes`], facet `k`'s flux from `flux(k)`: the same
/// sum in the same order.
fn cell_strain(tess: &Tessellation, c: CellId, flux: impl Fn(usize) -> f64) -> f64 {
    let sum: f64 = tess.cell_facets(c).iter().map(|f| flux(f.index())).sum();
    sum / (2.0 * tess.cell_area(c))
}

impl BeamParticle {
    /// The facet force $\mathbf f = \frac{2\mu A}{l}[\mathbf u_{CP}] + \lambda A\bar\varepsilon_V\mathbf n$ (N)
    /// for a given jump and mean volumetric strain.
    #[inline]
    fn spring_force(link: &FacetLink, law: &ElasticLaw, jump: Vector2, eps_v_mean: f64) -> Vector2 {
        Self::spring_force_with(link, law, 1.0, jump, eps_v_mean)
    }

    /// The stiffness block `block` under the damage `d` (`None`: the elastic stiffness): the
    /// facet blocks scaled by $\varphi_f(1-\omega_f)$, the cells' volumetric blocks by
    /// $\varphi_I$ with $(1-\omega_f)$ inside $\mathbf g_I$ ([`Damage::with_phases`]).
    fn block_values_with(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        d: Option<&Damage<'_>>,
        block: usize,
        k: &mut [f64],
    ) {
        let nf = tess.facets().len();
        if block < nf {
            // Springs and beam of one facet: (1 − ω)[(2μA/l) JᵀJ + k_θ (e_θj − e_θi)(e_θj − e_θi)ᵀ].
            let link = FacetLink::new(tess, FacetId(block as u32));
            let w = d.map_or(1.0, |d| d.keep_of_facet(block));
            let ks = w * 2.0 * law.mu() * link.b * law.thickness() / link.l;
            let kt = w * link.k_theta(law, self.kth_factor);
            let jm = &link.jump_matrix;
            for r in 0..6 {
                for c in 0..6 {
                    k[6 * r + c] = ks * (jm[0][r] * jm[0][c] + jm[1][r] * jm[1][c]);
                }
            }
            k[6 * 2 + 2] += kt;
            k[6 * 5 + 5] += kt;
            k[6 * 2 + 5] -= kt;
            k[6 * 5 + 2] -= kt;
        } else {
            // Volumetric term of one cell: λ V g gᵀ over the cell and its neighbours.
            let m = k.len().isqrt();
            let mut g = vec![0.0; m];
            let lv = self.cell_volumetric_vector(tess, law, d, block - nf, &mut g);
            for r in 0..m {
                for c in 0..m {
                    k[m * r + c] = lv * g[r] * g[c];
                }
            }
        }
    }

    /// [`BeamParticle::volumetric_vector_with`] of cell `cell` under the damage `d`, its
    /// coefficient times the cell's stiffness factor $\varphi_I$.
    fn cell_volumetric_vector(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        d: Option<&Damage<'_>>,
        cell: usize,
        g: &mut [f64],
    ) -> f64 {
        let id = CellId(cell as u32);
        match d {
            None => self.volumetric_vector_with(tess, law, &|_| 1.0, id, g),
            Some(d) => {
                let keep = |f: usize| d.damage_keep_of_facet(f);
                d.cell_stiffness(cell) * self.volumetric_vector_with(tess, law, &keep, id, g)
            }
        }
    }

    /// The volumetric vector of a cell, $\mathbf g_I = \frac{1}{2V_I}\sum_f(1-\omega_f)A_f\mathbf J_f^T\mathbf n_f$
    /// over the DOFs of the cell and of its neighbours (the order of the cell's volumetric block:
    /// the cell, then its neighbours in [`Tessellation::cell_facets`] order), so that
    /// $\varepsilon_V^{(I)} = \mathbf g_I^T\mathbf q$; written into `g` (`3 (1 + facets)` entries,
    /// overwritten). Returns $\lambda V_I$, the coefficient of the block
    /// $\lambda V_I\,\mathbf g_I\mathbf g_I^T$. `keep(f)` $= 1 - \omega_f$ (1 for the elastic
    /// stiffness): the secant of a damaged model, for the augmented form of the cracking solver.
    pub fn volumetric_vector_with(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        keep: &(impl Fn(usize) -> f64 + Sync),
        cell: CellId,
        g: &mut [f64],
    ) -> f64 {
        let facets = tess.cell_facets(cell);
        assert_eq!(
            g.len(),
            3 * (1 + facets.len()),
            "one entry per DOF of the block"
        );
        g.fill(0.0);
        let v = tess.cell_area(cell) * law.thickness();
        for (pos, &f) in facets.iter().enumerate() {
            let link = FacetLink::new(tess, f);
            let w = keep(f.index()) * link.b * law.thickness() / (2.0 * v);
            let jt = link.jump_transpose(w * link.normal);
            // The cell's own DOFs are at 0, the neighbour's at 3 (1 + pos).
            let (own, other) = if link.cells[0] == cell {
                (0, 3)
            } else {
                (3, 0)
            };
            for a in 0..3 {
                g[a] += jt[own + a];
                g[3 * (1 + pos) + a] += jt[other + a];
            }
        }
        law.lambda() * v
    }

    /// $\mathbf F^{\rm int} = \mathbf K_s\mathbf u$ under the damage `d` (`None`: elastic).
    fn internal_force_with(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        d: Option<&Damage<'_>>,
        u: &[f64],
        f: &mut [f64],
    ) {
        let nf = tess.facets().len();
        // Pass 1: the jumps and the per-facet fluxes b u_N of the volumetric strains.
        let jumps: Vec<(Vector2, f64)> = (0..nf)
            .into_par_iter()
            .map(|k| Self::facet_flux(tess, d, k, u))
            .collect();
        let flux: Vec<f64> = jumps.iter().map(|j| j.1).collect();
        let eps_v = cell_strains_from_fluxes(tess, &flux);
        drop(flux);
        // Pass 2: each facet's generalised force on q_f, Jᵀ f plus the beam moments.
        let contributions: Vec<[f64; 6]> = jumps
            .par_iter()
            .enumerate()
            .map(|(k, (jump, _))| self.facet_force(tess, law, d, k, *jump, |c| eps_v[c], u))
            .collect();
        drop(jumps);
        // Pass 3: gather per cell (deterministic, no write conflicts).
        gather_facet_contributions(tess, &contributions, f);
    }

    /// Facet `k`'s flux $(1-\omega_f) b_f u_{N,f}$ (pass 1 of the internal force) and its jump.
    #[inline]
    fn facet_flux(
        tess: &Tessellation,
        d: Option<&Damage<'_>>,
        k: usize,
        u: &[f64],
    ) -> (Vector2, f64) {
        let keep = d.map_or(1.0, |d| d.damage_keep_of_facet(k));
        let link = FacetLink::new(tess, FacetId(k as u32));
        let jump = link.jump(u);
        (jump, keep * link.b * jump.dot(&link.normal))
    }

    /// Facet `k`'s generalised force on its cells' DOFs (pass 2 of the internal force) for its
    /// `jump` and the cells' volumetric strains `eps_v(cell)`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn facet_force(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        d: Option<&Damage<'_>>,
        k: usize,
        jump: Vector2,
        eps_v: impl Fn(usize) -> f64,
        u: &[f64],
    ) -> [f64; 6] {
        let link = FacetLink::new(tess, FacetId(k as u32));
        let [i, j] = link.cells.map(|c| c.index());
        let (w, phi) = Self::facet_factors(d, k);
        let ev = Self::mean_of(d, i, eps_v(i), j, eps_v(j));
        let force = w * Self::spring_force_with(&link, law, phi, jump, ev);
        let mut g = link.jump_transpose(force);
        let moment = w * phi * link.k_theta(law, self.kth_factor) * (u[3 * j + 2] - u[3 * i + 2]);
        g[2] -= moment;
        g[5] += moment;
        g
    }

    /// A facet's damage factor $1-\omega_f$ and stiffness factor $\varphi_f$ under `d`.
    #[inline]
    fn facet_factors(d: Option<&Damage<'_>>, f: usize) -> (f64, f64) {
        match d {
            None => (1.0, 1.0),
            Some(d) => {
                let phi = d
                    .cp_of_facet(FacetId(f as u32))
                    .map_or(1.0, |k| d.stiffness(k));
                (d.damage_keep_of_facet(f), phi)
            }
        }
    }

    /// $\tfrac12(\varphi_i\varepsilon_V^{(i)} + \varphi_j\varepsilon_V^{(j)})$: the mean of
    /// the two cells' volumetric strains, each weighted by its cell's stiffness factor (so that
    /// $\lambda A$ times it is the facet's share of the cells' pressures).
    #[inline]
    fn mean_weighted(d: Option<&Damage<'_>>, eps_v: &[f64], i: usize, j: usize) -> f64 {
        Self::mean_of(d, i, eps_v[i], j, eps_v[j])
    }

    /// [`BeamParticle::mean_weighted`] for cells `i`, `j` with volumetric strains `ei`, `ej`.
    #[inline]
    fn mean_of(d: Option<&Damage<'_>>, i: usize, ei: f64, j: usize, ej: f64) -> f64 {
        match d {
            None => 0.5 * (ei + ej),
            Some(d) => 0.5 * (d.cell_stiffness(i) * ei + d.cell_stiffness(j) * ej),
        }
    }

    /// The facet force $\varphi_f\frac{2\mu A}{l}[\mathbf u_{CP}] + \lambda A\bar\varepsilon_V\mathbf n$ (N)
    /// with the stiffness factor `phi` $= \varphi_f$ on the springs.
    #[inline]
    fn spring_force_with(
        link: &FacetLink,
        law: &ElasticLaw,
        phi: f64,
        jump: Vector2,
        eps_v_mean: f64,
    ) -> Vector2 {
        let a = link.b * law.thickness();
        (phi * (2.0 * law.mu() * a / link.l)) * jump + (law.lambda() * a * eps_v_mean) * link.normal
    }

    /// The mean volumetric strain $\bar\varepsilon_V$ of a facet's two cells.
    fn mean_volumetric_strain(tess: &Tessellation, link: &FacetLink, u: &[f64]) -> f64 {
        0.5 * (volumetric_strain(tess, link.cells[0], u)
            + volumetric_strain(tess, link.cells[1], u))
    }
}

impl Kinematics for BeamParticle {
    fn id(&self) -> &'static str {
        "rbsm"
    }

    fn dof_components(&self) -> &'static [Component] {
        &[Component::U, Component::V, Component::Theta]
    }

    fn symmetry(&self) -> Symmetry {
        Symmetry::Symmetric
    }

    fn uniform_strain(&self) -> UniformStrain {
        UniformStrain::Mean { tol: 0.01 }
    }

    fn rigid_modes(&self, tess: &Tessellation) -> Vec<RigidMode> {
        translation_and_rotation_modes(tess, true)
    }

    fn contact_points(&self, tess: &Tessellation) -> Vec<ContactPoint> {
        facet_contact_points(tess)
    }

    fn block_count(&self, tess: &Tessellation) -> usize {
        tess.facets().len() + tess.cell_count()
    }

    fn block_dofs_into(&self, tess: &Tessellation, block: usize, dofs: &mut Vec<DofId>) {
        dofs.clear();
        let nf = tess.facets().len();
        let push = |dofs: &mut Vec<DofId>, c: CellId| {
            dofs.extend((0..3).map(|m| DofId(3 * c.0 + m)));
        };
        if block < nf {
            for c in tess.facets()[block].cells {
                push(dofs, c);
            }
        } else {
            let c = CellId((block - nf) as u32);
            push(dofs, c);
            for nb in tess.cell_neighbours(c) {
                push(dofs, nb);
            }
        }
    }

    fn block_values_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        block: usize,
        k: &mut [f64],
    ) {
        self.block_values_with(tess, law, None, block, k);
    }

    fn internal_force_into(&self, tess: &Tessellation, law: &ElasticLaw, u: &[f64], f: &mut [f64]) {
        self.internal_force_with(tess, law, None, u, f);
    }

    fn outer_product_blocks(&self, tess: &Tessellation) -> std::ops::Range<usize> {
        let nf = tess.facets().len();
        nf..nf + tess.cell_count()
    }

    fn outer_product_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        block: usize,
        g: &mut [f64],
    ) -> f64 {
        let cell = CellId((block - tess.facets().len()) as u32);
        self.volumetric_vector_with(tess, law, &|_| 1.0, cell, g)
    }

    fn cp_force(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        cp: &ContactPoint,
        u: &[f64],
    ) -> Vector2 {
        let link = FacetLink::new(tess, cp.facet);
        let eps_v = Self::mean_volumetric_strain(tess, &link, u);
        Self::spring_force(&link, law, link.jump(u), eps_v)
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
        let link = FacetLink::new(tess, cp.facet);
        let jump = link.jump(u);
        let eps_n = jump.dot(&link.normal) / link.l;
        let eps_t = jump.dot(&link.tangent) / link.l;
        let eps_l = Self::mean_volumetric_strain(tess, &link, u) - eps_n;
        CpState::from_local_strain(law, link.normal, [eps_n, eps_l, eps_t])
    }

    fn forces_from_cps_only(&self) -> bool {
        false
    }

    fn cracking(&self) -> Option<&dyn Cracking> {
        Some(self)
    }
}

/// Damage on the RBSM (`rbsm`): the facet force becomes
/// $(1-\omega_f)\,[2\mu A/l\,[\mathbf u] + \lambda A\bar\varepsilon_V\mathbf n]$, the beam
/// $(1-\omega_f)k_\theta$, and the cells' volumetric strain counts only the elastic part of the
/// openings, $\varepsilon_V^{(I)} = \frac{1}{2V_I}\sum_f(1-\omega_f)A_f u_{N,f}$. The force then
/// derives from
/// $U = \sum_f(1-\omega_f)[\mu A/l\,|[\mathbf u]|^2 + \tfrac12k_\theta\Delta\theta^2] + \sum_I\tfrac12\lambda V_I(\varepsilon_V^{(I)})^2$,
/// the secant stiffness is symmetric (the facet blocks scaled, $\mathbf g_I$ with the factors
/// inside), and $r_f = \mu A/l\,|[\mathbf u]|^2 + \tfrac12k_\theta\Delta\theta^2 + \lambda A u_N\bar\varepsilon_V$.
/// The last term is negative where the cells contract. Without the factors in $\varepsilon_V$ an
/// open crack would inflate its cells' volumetric strain and push lateral stress into the intact
/// facets around it. The law reads $\varepsilon_N = u_N/l$, $\varepsilon_T = u_T/l$ and $E_N$ = the
/// in-plane Young's modulus ($E$ in plane stress).
impl Cracking for BeamParticle {
    fn normal_modulus(&self, law: &ElasticLaw) -> f64 {
        in_plane_young(law)
    }

    /// On a multi-phase body the springs and beam of facet $f$ carry $\varphi_f$ and the
    /// volumetric term of cell $I$ carries $\varphi_I$ (its phase's $\lambda$, the phases
    /// sharing $\nu$): $U = \sum_f\varphi_f(1-\omega_f)[\ldots] + \sum_I\tfrac12\varphi_I\lambda V_I(\varepsilon_V^{(I)})^2$,
    /// so the facet force's volumetric part is $(1-\omega_f)\lambda A\,\tfrac12(\varphi_i\varepsilon_V^{(i)} + \varphi_j\varepsilon_V^{(j)})\mathbf n$.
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
        tess: &Tessellation,
        cps: &[ContactPoint],
        cp: usize,
        blocks: &mut Vec<usize>,
    ) {
        // The facet's springs, and the volumetric strain of its two cells (the elastic part of
        // the facet's opening enters both).
        blocks.clear();
        let nf = tess.facets().len();
        blocks.push(cps[cp].facet.index());
        blocks.extend(cps[cp].cells.iter().map(|c| nf + c.index()));
    }

    fn rank_one_block(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        block: usize,
        g: &mut Vec<f64>,
    ) -> Option<f64> {
        // A cell's volumetric block λ V g gᵀ; a facet's block is not of this form.
        let nf = tess.facets().len();
        let cell = CellId(block.checked_sub(nf)? as u32);
        g.clear();
        g.resize(3 * (1 + tess.cell_facets(cell).len()), 0.0);
        Some(self.cell_volumetric_vector(tess, law, Some(damage), cell.index(), g))
    }

    fn secant_block_values_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage: &Damage<'_>,
        block: usize,
        k: &mut [f64],
    ) {
        self.block_values_with(tess, law, Some(damage), block, k);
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
        let keep = |k: usize| damage.damage_keep_of_facet(k);
        let t = law.thickness();
        // ∂ω_f/∂q_f = (r_N Jᵀn + r_T Jᵀt)/l over the facet's six DOFs, if f is loading.
        let d_omega = |f: FacetId, link: &FacetLink| -> Option<[f64; 6]> {
            let cp = damage.cp_of_facet(f)?;
            let [r_n, r_t] = rates[cp];
            (r_n != 0.0 || r_t != 0.0).then(|| {
                link.jump_transpose((r_n / link.l) * link.normal + (r_t / link.l) * link.tangent)
            })
        };
        let eps_v_cell = |c: CellId| {
            let sum: f64 = tess
                .cell_facets(c)
                .iter()
                .map(|&f| {
                    let l = FacetLink::new(tess, f);
                    keep(f.index()) * l.b * l.jump(u).dot(&l.normal)
                })
                .sum();
            sum / (2.0 * tess.cell_area(c))
        };
        let nf = tess.facets().len();
        if block < nf {
            // The facet part of ∂r_f/∂q: 2μA/l Jᵀ[u] + k_θ Δθ (e_θj − e_θi) + λ A ε̄_V Jᵀn.
            let f = FacetId(block as u32);
            let link = FacetLink::new(tess, f);
            let Some(dw) = d_omega(f, &link) else {
                return;
            };
            let [i, j] = link.cells;
            let ev = match damage.has_phases() {
                false => 0.5 * (eps_v_cell(i) + eps_v_cell(j)),
                true => {
                    let phi = |c: CellId| damage.cell_stiffness(c.index());
                    0.5 * (phi(i) * eps_v_cell(i) + phi(j) * eps_v_cell(j))
                }
            };
            let phi = Self::facet_factors(Some(damage), block).1;
            let jump = link.jump(u);
            let mut p = link.jump_transpose(Self::spring_force_with(&link, law, phi, jump, ev));
            let m = phi
                * link.k_theta(law, self.kth_factor)
                * (u[3 * j.index() + 2] - u[3 * i.index() + 2]);
            p[2] -= m;
            p[5] += m;
            for r in 0..6 {
                for c in 0..6 {
                    k[6 * r + c] -= p[r] * dw[c];
                }
            }
        } else {
            // The volumetric part, λ A_f u_N,f ½ g_I, of the facets f of cell I.
            let cell = CellId((block - nf) as u32);
            let facets = tess.cell_facets(cell);
            let m = 3 * (1 + facets.len());
            let v = tess.cell_area(cell) * t;
            let mut g = vec![0.0; m];
            let links: Vec<FacetLink> = facets.iter().map(|&f| FacetLink::new(tess, f)).collect();
            for (pos, (&f, link)) in facets.iter().zip(&links).enumerate() {
                let w = keep(f.index()) * link.b * t / (2.0 * v);
                let jt = link.jump_transpose(w * link.normal);
                let (own, other) = if link.cells[0] == cell {
                    (0, 3)
                } else {
                    (3, 0)
                };
                for a in 0..3 {
                    g[a] += jt[own + a];
                    g[3 * (1 + pos) + a] += jt[other + a];
                }
            }
            for (pos, (&f, link)) in facets.iter().zip(&links).enumerate() {
                let Some(dw) = d_omega(f, link) else {
                    continue;
                };
                let coef = damage.cell_stiffness(cell.index())
                    * (0.5 * law.lambda() * link.b * t * link.jump(u).dot(&link.normal));
                // The facet's DOFs in the block: the cell at 0, the neighbour at 3 (1 + pos).
                let (own, other) = if link.cells[0] == cell {
                    (0, 3)
                } else {
                    (3, 0)
                };
                for r in 0..m {
                    let gr = coef * g[r];
                    if gr == 0.0 {
                        continue;
                    }
                    for a in 0..3 {
                        k[m * r + a] -= gr * dw[own + a];
                        k[m * r + 3 * (1 + pos) + a] -= gr * dw[other + a];
                    }
                }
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
        self.internal_force_with(tess, law, Some(damage), u, f);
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
        // A CP's factor enters its facet's force and its two cells' volumetric strains, which
        // enter the forces of every facet of theirs; those reach the facets' cells: gather
        // those again, each in full, the volumetric strains summed as the full pass sums them.
        let d = Some(damage);
        let strained = cells_of_facets(tess, changed.iter().map(|&c| cps[c].facet.index()));
        let reached = cells_of_facets(
            tess,
            strained
                .iter()
                .flat_map(|&c| tess.cell_facets(c).iter().map(|k| k.index())),
        );
        let eps_v = |c: usize| {
            cell_strain(tess, CellId(c as u32), |k| {
                Self::facet_flux(tess, d, k, u).1
            })
        };
        regather_cells(
            tess,
            &reached,
            |k| {
                let jump = Self::facet_flux(tess, d, k, u).0;
                self.facet_force(tess, law, d, k, jump, eps_v, u)
            },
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
        let keep = |k: usize| damage.damage_keep_of_facet(k);
        let eps_v = volumetric_strains_with(tess, u, &keep);
        let t = law.thickness();
        r.par_iter_mut()
            .zip(damage.contact_points())
            .enumerate()
            .for_each(|(k, (r, cp))| {
                let link = FacetLink::new(tess, cp.facet);
                let [i, j] = link.cells.map(|c| c.index());
                let jump = link.jump(u);
                let a = link.b * t;
                let dth = u[3 * j + 2] - u[3 * i + 2];
                let ev = Self::mean_weighted(Some(damage), &eps_v, i, j);
                *r = damage.stiffness(k)
                    * (law.mu() * a / link.l * jump.norm_squared()
                        + 0.5 * link.k_theta(law, self.kth_factor) * dth * dth)
                    + law.lambda() * a * jump.dot(&link.normal) * ev;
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
        let keep = |k: usize| damage.damage_keep_of_facet(k);
        let eps_v = volumetric_strains_with(tess, u, &keep);
        out.par_iter_mut()
            .zip(damage.contact_points())
            .zip(damage.omega())
            .enumerate()
            .for_each(|(k, ((st, cp), &om))| {
                let link = FacetLink::new(tess, cp.facet);
                let [i, j] = link.cells.map(|c| c.index());
                let jump = link.jump(u);
                let eps_n = jump.dot(&link.normal) / link.l;
                let eps_t = jump.dot(&link.tangent) / link.l;
                let eps_l = 0.5 * (eps_v[i] + eps_v[j]) - eps_n;
                *st = scaled_stresses(
                    CpState::from_local_strain(law, link.normal, [eps_n, eps_l, eps_t]),
                    damage.stiffness(k) * (1.0 - om),
                );
            });
    }
}
