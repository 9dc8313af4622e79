//! FE-RBSM with rotational degrees of freedom: Voronoi cells with $(u, v, \theta)$ whose
//! contact-point strains come from Allman's triangle on the Delaunay triangulation of the nuclei
//! [Safarnejad & Shahbeyk 2016, §3, the paragraph after eq. (23) that also proposes the 4-node
//! element (`fe_quad4`): triangles with rotational degrees of freedom; Allman, Comput. Struct. 19 (1984) 1–8; the drilling penalty of
//! Hughes & Brezzi, Comput. Methods Appl. Mech. Eng. 72 (1989) 105–121].
//!
//! The paper finds the FE-RBSM (one constant-strain triangle behind every CP, [`crate::fe_cst`])
//! free of scatter in smooth fields but less accurate than the RBSM where the stress varies
//! steeply, and credits the RBSM's rotational DOF. This kinematics gives the FE-RBSM's cells the
//! RBSM's DOF set, and uses the extra DOF the way a finite element with drilling rotations does:
//! the strain becomes linear in each triangle.
//!
//! # The displacement field of a triangle
//! Let $(1, 2, 3)$ be a Delaunay triangle (counter-clockwise), $L_k$ its barycentric coordinates
//! and $\mathbf u_k, \omega_k$ the DOFs of its three cells. Allman's field is the 6-node quadratic
//! triangle whose mid-side displacements are condensed on the vertex rotations,
//! $$
//! \mathbf u_{m_{ij}} = \tfrac12(\mathbf u_i + \mathbf u_j) + \tfrac{l_{ij}}8(\omega_j - \omega_i)\,\boldsymbol\nu_{ij},
//! $$
//! for every edge $i \to j$ taken counter-clockwise, with $\boldsymbol\nu_{ij}$ its outward unit
//! normal: the mid-point value of the cubic whose end slopes are the vertex rotations. With the
//! quadratic shape functions $L_k(2L_k - 1)$ and $4L_iL_j$ this is
//! $$
//! \mathbf u_h(\mathbf x) = \sum_k L_k\,\mathbf u_k + \sum_{(i, j)} \tfrac12 L_iL_j\,(\omega_j - \omega_i)\,\mathbf r_{ij},
//! \qquad \mathbf r_{ij} = l_{ij}\boldsymbol\nu_{ij} = (y_j - y_i,\; -(x_j - x_i)),
//! $$
//! summed over the edges $(1,2), (2,3), (3,1)$. On an edge the correction depends only on the
//! edge's two cells and is the same seen from both triangles (the edge is traversed the other way
//! and both factors change sign), so the field is continuous: the element is conforming.
//!
//! **Boundary edges stay straight** (the one departure from Allman's element, field
//! [`FeAllman::bend_boundary`]): on an edge of the triangulation's boundary the correction is
//! left out, $\mathbf u_{m_{ij}} = \tfrac12(\mathbf u_i + \mathbf u_j)$. With the correction there
//! too, a displacement prescribed at the boundary nuclei does not prescribe it along the edges
//! between them, and when the rotations are free (in every load case of the reproduction, as for
//! the RBSM) the rotation rows of the loaded cells carry the edge moments of a uniform traction
//! $\mathbf p$, $\pm\,\mathbf p\cdot\boldsymbol\nu\,l^2/12$ per edge, which do not cancel between a cell's two
//! boundary edges of unequal length: the patch tests then fail, by 31 % (uniaxial) and 50 % (pure
//! shear) of $\sigma_0$ at the worst CP of the paper's sample 1 (`rbsm-solver`'s
//! `tests/kinematics/fe_allman.rs`). Straight boundary edges make every shape function of a rotation vanish
//! on the boundary, so a rotation never does work against a boundary traction, the patch tests
//! are exact with the rotations free, and the field stays conforming (a boundary edge belongs to
//! one triangle). The price is the quadratic enrichment of the boundary edges, the hole's chords
//! among them; what it does to the near-hole error is measured (see docs/src/kinematics/fe-allman.md).
//!
//! Its strain $\boldsymbol\varepsilon = \mathbf B(\mathbf x)\,\bar{\mathbf u}_e$ is **linear** in each triangle
//! ($\mathbf B$ is $3 \times 9$ over $[u_1, v_1, \omega_1, \ldots, \omega_3]$, engineering shear in its
//! third row, as the CST matrix of eqs. (14)–(18)), and its continuum rotation
//! $\tfrac12(\partial_x v - \partial_y u)$ is linear too.
//!
//! # Stiffness: the exact element integral, with a drilling penalty
//! $$
//! \mathbf K = \sum_e \Big[\,t\int_e \mathbf B^T\mathbf D\,\mathbf B\,dA
//!   \;+\; \gamma\,t\,A_e\,\mathbf p_e^T\mathbf p_e\Big],\qquad
//! \mathbf p_e\bar{\mathbf u}_e = \tfrac13(\omega_1 + \omega_2 + \omega_3) - \tfrac12(\partial_x v - \partial_y u)_h(\mathbf x_c),
//! \qquad \gamma = \beta\,\mu .
//! $$
//! The first term is integrated exactly by the three mid-side points (weights $A_e/3$; the
//! integrand is quadratic). It has spurious zero-energy modes: equal rotations at every cell with
//! $\mathbf u = \mathbf 0$ (every $\omega_j - \omega_i$ vanishes, so does the field), Allman's own, and,
//! with straight boundary edges, the rotation of a cell none of whose Delaunay edges is interior
//! (a corner nucleus with a single triangle). The penalty ties each cell's rotation to the
//! continuum rotation of the field and removes them all. It is the Hughes–Brezzi drilling term,
//! integrated at the centroid only (one constraint per triangle: enough to remove the modes
//! without stiffening the element; the full quadratic integral would impose three).
//! $\beta$ is the parameter `drill_factor` (default 1: Hughes and Brezzi's $\gamma = \mu$). Measured
//! near the hole (`rbsm-solver`'s `tests/solver/fe_allman.rs`): from $\beta = 10^{-4}$ to 1 the rms
//! errors move by at most 0.02 $\sigma_0$; at $\beta = 100$ the element stiffens and they grow by
//! a third to a half.
//!
//! Both terms are quadratic forms, so $\mathbf K$ is **symmetric** (to round-off) and positive
//! semi-definite with exactly the three rigid modes in its null space (translations; the rigid
//! rotation $\mathbf u = \omega\,\mathbf e_z \times \mathbf x$, $\theta = \omega$, which has zero strain
//! and zero penalty). The solver factorizes it with a sparse Cholesky.
//!
//! # Contact points: where the strain is read
//! The same CPs as the FE-RBSM's: one per half-facet with $|h| \ge 10^{-9}\,s$, at
//! $(\mathbf m + \mathbf c_e)/2$, signed length $h$, area $h\,t$, volume $\tfrac12 l h$. A CP's strain
//! is the linear strain of its **owner** triangle evaluated at the CP's position (for the CP of
//! an obtuse triangle's long edge, which lies outside its owner, the owner's linear field is
//! extended there). The three CPs of a triangle are not a consistent quadrature of a linear strain
//! (their weights do not reproduce the triangle's first moments), so the CPs serve for output only:
//! the stiffness is the element integral above. [`Kinematics::cp_force`] is the traction
//! $A_{CP}\,\boldsymbol\sigma(\mathbf x_{CP})\,\mathbf n$ on the facet, for output; unlike the
//! FE-RBSM's, these forces do not add up to the internal force.
//!
//! **Why not the force form.** The FE-RBSM's force form (CP traction × area, acting on the jump)
//! equals the CST because the strain is constant on each triangle. With a linear strain the CP
//! tractions of a triangle no longer sum to its Galerkin nodal forces, and the force form has no
//! equation for the rotations at all: the cells' test functions are their indicators, which see
//! only forces. A moment balance of each cell would have to be added, and for a symmetric stress it
//! is nearly implied by the force balance, i.e. nearly singular. The element integral has neither
//! problem and keeps the stiffness symmetric.
//!
//! # Uniform strain
//! For an affine field with $\theta$ the field's rigid rotation (what the conformance suite
//! imposes), every $\omega_j - \omega_i$ vanishes, the field is the affine one, every CP strain is
//! exact and the penalty is zero; the nodal forces are boundary integrals of the (conforming) shape
//! functions, zero on interior cells. Hence [`UniformStrain::Exact`]: the FE-RBSM's patch-test
//! exactness is kept. With straight boundary edges it holds for free rotations as well: the
//! rotation rows of boundary cells receive no work from the boundary traction, so the affine field
//! with $\theta = \omega$ solves the patch tests whatever rotations the boundary conditions leave
//! free (measured: worst CP error $10^{-13}\sigma_0$ on sample 1, three seeds).
//!
//! # Accuracy near a hole (measured)
//! On the paper's sample 2 (300 mm, hole $r_0 = 5$ mm, uniaxial tension; `cargo xtask reproduce`,
//! `results/hole_convergence_mean.csv`, three seeds), the rms error against Kirsch of the CPs
//! within 2 mm of the hole, in units of $\sigma_0$, for $\sigma_{xx}$ / $\sigma_{yy}$ /
//! $\sigma_{xy}$:
//!
//! | $s$ | `fe-allman` | `fe-rbsm` | `rbsm` |
//! |---|---|---|---|
//! | 6 mm | 0.570 / 0.256 / 0.197 | 0.586 / 0.294 / 0.223 | 0.638 / 0.467 / 0.167 |
//! | 3 mm | 0.240 / 0.090 / 0.082 | 0.341 / 0.129 / 0.136 | 0.214 / 0.146 / 0.061 |
//! | 1.5 mm | 0.141 / 0.065 / 0.052 | 0.220 / 0.114 / 0.092 | 0.074 / 0.077 / 0.034 |
//!
//! Lower than the FE-RBSM everywhere; lower than the RBSM for $\sigma_{yy}$ at every size, not for
//! $\sigma_{xy}$, and for $\sigma_{xx}$ only on the coarsest mesh.

use rbsm_geometry::{Point2, Tessellation, TriId, Vector2};
use rbsm_material::ElasticLaw;

use crate::{
    Component, ContactPoint, CpState, DofId, Kinematics, RigidMode, Symmetry, UniformStrain,
    add_bt_d_b, conformance::translation_and_rotation_modes, fe_cst::FeCst, traction_force,
};

/// Allman's triangle with a drilling penalty (`fe-allman`): 3 DOFs per cell, the FE-RBSM's CPs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeAllman {
    /// $\beta$: the drilling penalty is $\gamma = \beta\mu$. Zero leaves the spurious mode (a
    /// singular stiffness); the registry requires at least $10^{-6}$.
    pub drill_factor: f64,
    /// Whether the boundary edges carry the rotation correction too (`true`, Allman's element
    /// everywhere) or stay straight (`false`, the default; see the module docs: with free
    /// rotations the bent boundary fails the patch test by tens of per cent).
    pub bend_boundary: bool,
}

impl Default for FeAllman {
    fn default() -> Self {
        Self {
            drill_factor: 1.0,
            bend_boundary: false,
        }
    }
}

/// The strain-displacement operators of one Allman triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AllmanTriangle {
    /// The nuclei, counter-clockwise.
    pub x: [Point2; 3],
    /// The cells, as in the triangulation.
    pub cells: [rbsm_geometry::CellId; 3],
    /// Area $A_e$ (mm²).
    pub area: f64,
    /// $\nabla L_k$.
    grad: [Vector2; 3],
    /// Whether edge `EDGES[m]` carries the rotation correction.
    bent: [bool; 3],
}

/// The edges $(i, j)$ of a counter-clockwise triangle, local indices.
const EDGES: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];

impl AllmanTriangle {
    /// The triangle `tri` of `tess`, Allman's element on all three edges.
    pub fn new(tess: &Tessellation, tri: TriId) -> Self {
        Self::with_boundary(tess, tri, true)
    }

    /// The triangle `tri`, with its boundary edges (those with no neighbouring triangle) straight
    /// unless `bend_boundary`.
    pub fn with_boundary(tess: &Tessellation, tri: TriId, bend_boundary: bool) -> Self {
        let nb = tess.neighbours()[tri.index()];
        let bent = EDGES.map(|(i, j)| bend_boundary || !nb[3 - i - j].is_none());
        let t = &tess.triangles()[tri.index()];
        let x = t.nodes.map(|c| tess.nucleus(c));
        let det = 2.0 * t.area;
        let grad = std::array::from_fn(|k| {
            let (a, b) = (x[(k + 1) % 3], x[(k + 2) % 3]);
            Vector2::new(a.y - b.y, b.x - a.x) / det
        });
        Self {
            x,
            cells: t.nodes,
            area: t.area,
            grad,
            bent,
        }
    }

    /// Barycentric coordinates of a point (any point of the plane; outside the triangle some are
    /// negative).
    pub fn barycentric(&self, p: Point2) -> [f64; 3] {
        let l1 = self.grad[1].dot(&(p - self.x[0]));
        let l2 = self.grad[2].dot(&(p - self.x[0]));
        [1.0 - l1 - l2, l1, l2]
    }

    /// $\mathbf B$ (3 × 9, engineering shear) and the rotation row
    /// $\tfrac12(\partial_x v - \partial_y u)$ (1 × 9) at barycentric coordinates `l`, over
    /// $[u_1, v_1, \omega_1, u_2, v_2, \omega_2, u_3, v_3, \omega_3]$.
    pub fn b_and_rotation(&self, l: [f64; 3]) -> ([[f64; 9]; 3], [f64; 9]) {
        let mut b = [[0.0; 9]; 3];
        let mut rot = [0.0; 9];
        for k in 0..3 {
            let g = self.grad[k];
            b[0][3 * k] = g.x;
            b[1][3 * k + 1] = g.y;
            b[2][3 * k] = g.y;
            b[2][3 * k + 1] = g.x;
            rot[3 * k] = -0.5 * g.y;
            rot[3 * k + 1] = 0.5 * g.x;
        }
        for (m, &(i, j)) in EDGES.iter().enumerate() {
            if !self.bent[m] {
                continue;
            }
            let d = self.x[j] - self.x[i];
            let r = Vector2::new(d.y, -d.x);
            // ∇(L_i L_j), times ½ for the field's factor.
            let gij = 0.5 * (l[i] * self.grad[j] + l[j] * self.grad[i]);
            // The correction ½ L_i L_j (ω_j − ω_i) r: its gradient is (ω_j − ω_i) r ⊗ gij.
            let (exx, eyy, gxy) = (r.x * gij.x, r.y * gij.y, r.x * gij.y + r.y * gij.x);
            let w = 0.5 * (r.y * gij.x - r.x * gij.y);
            for (node, sign) in [(j, 1.0), (i, -1.0)] {
                b[0][3 * node + 2] += sign * exx;
                b[1][3 * node + 2] += sign * eyy;
                b[2][3 * node + 2] += sign * gxy;
                rot[3 * node + 2] += sign * w;
            }
        }
        (b, rot)
    }

    /// The element stiffness (9 × 9, row-major): exact integral of $t\,\mathbf B^T\mathbf D\mathbf B$
    /// plus the centroid drilling penalty $\gamma t A_e\,\mathbf p^T\mathbf p$.
    pub fn stiffness(&self, law: &ElasticLaw, gamma: f64) -> [f64; 81] {
        let d = law.d_matrix();
        let t = law.thickness();
        let mut k = [0.0; 81];
        // The mid-side points: L = (½, ½, 0) and permutations; weight A/3 each.
        for (i, j) in EDGES {
            let mut l = [0.0; 3];
            l[i] = 0.5;
            l[j] = 0.5;
            let (b, _) = self.b_and_rotation(l);
            add_bt_d_b(&b, &d, t * self.area / 3.0, &mut k);
        }
        let p = self.penalty_row();
        let w = gamma * t * self.area;
        for r in 0..9 {
            for c in 0..9 {
                k[9 * r + c] += w * p[r] * p[c];
            }
        }
        k
    }

    /// $\mathbf p$: mean cell rotation minus the field's rotation at the centroid.
    pub fn penalty_row(&self) -> [f64; 9] {
        let (_, rot) = self.b_and_rotation([1.0 / 3.0; 3]);
        let mut p = rot.map(|r| -r);
        for k in 0..3 {
            p[3 * k + 2] += 1.0 / 3.0;
        }
        p
    }

    /// The displacement $\mathbf u_h$ at a point, from the element's DOFs `ue`
    /// ($[u_1, v_1, \omega_1, \ldots]$): the field whose gradient [`Self::b_and_rotation`] is.
    pub fn displacement_at(&self, p: Point2, ue: &[f64; 9]) -> Vector2 {
        let l = self.barycentric(p);
        let mut u = Vector2::zeros();
        for k in 0..3 {
            u += l[k] * Vector2::new(ue[3 * k], ue[3 * k + 1]);
        }
        for (m, &(i, j)) in EDGES.iter().enumerate() {
            if !self.bent[m] {
                continue;
            }
            let d = self.x[j] - self.x[i];
            u += 0.5 * l[i] * l[j] * (ue[3 * j + 2] - ue[3 * i + 2]) * Vector2::new(d.y, -d.x);
        }
        u
    }

    /// The element's DOF values, gathered from the global vector (3 per cell).
    pub fn local_dofs(&self, q: &[f64]) -> [f64; 9] {
        std::array::from_fn(|m| q[3 * self.cells[m / 3].index() + m % 3])
    }

    /// The strain $(\varepsilon_{xx}, \varepsilon_{yy}, \gamma_{xy})$ at a point.
    pub fn strain_at(&self, p: Point2, q: &[f64]) -> [f64; 3] {
        let (b, _) = self.b_and_rotation(self.barycentric(p));
        let ue = self.local_dofs(q);
        b.map(|row| row.iter().zip(&ue).map(|(b, u)| b * u).sum())
    }
}

impl FeAllman {
    fn element(&self, tess: &Tessellation, tri: TriId) -> AllmanTriangle {
        AllmanTriangle::with_boundary(tess, tri, self.bend_boundary)
    }

    fn gamma(&self, law: &ElasticLaw) -> f64 {
        self.drill_factor * law.mu()
    }
}

impl Kinematics for FeAllman {
    fn id(&self) -> &'static str {
        "fe-allman"
    }

    fn dof_components(&self) -> &'static [Component] {
        &[Component::U, Component::V, Component::Theta]
    }

    fn symmetry(&self) -> Symmetry {
        Symmetry::Symmetric
    }

    fn uniform_strain(&self) -> UniformStrain {
        UniformStrain::Exact
    }

    fn rigid_modes(&self, tess: &Tessellation) -> Vec<RigidMode> {
        translation_and_rotation_modes(tess, true)
    }

    fn contact_points(&self, tess: &Tessellation) -> Vec<ContactPoint> {
        FeCst.contact_points(tess)
    }

    fn block_count(&self, tess: &Tessellation) -> usize {
        tess.triangles().len()
    }

    fn block_dofs_into(&self, tess: &Tessellation, block: usize, dofs: &mut Vec<DofId>) {
        dofs.clear();
        for c in tess.triangles()[block].nodes {
            dofs.extend([DofId(3 * c.0), DofId(3 * c.0 + 1), DofId(3 * c.0 + 2)]);
        }
    }

    fn block_values_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        block: usize,
        k: &mut [f64],
    ) {
        let e = self.element(tess, TriId(block as u32));
        k.copy_from_slice(&e.stiffness(law, self.gamma(law)));
    }

    fn internal_force_into(&self, tess: &Tessellation, law: &ElasticLaw, u: &[f64], f: &mut [f64]) {
        f.iter_mut().for_each(|x| *x = 0.0);
        let gamma = self.gamma(law);
        for t in 0..tess.triangles().len() {
            let e = self.element(tess, TriId(t as u32));
            let k = e.stiffness(law, gamma);
            let ue = e.local_dofs(u);
            for r in 0..9 {
                f[3 * e.cells[r / 3].index() + r % 3] +=
                    (0..9).map(|c| k[9 * r + c] * ue[c]).sum::<f64>();
            }
        }
    }

    fn cp_force(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        cp: &ContactPoint,
        u: &[f64],
    ) -> Vector2 {
        traction_force(law, cp, self.element(tess, cp.owner_tri).strain_at(cp.x, u))
    }

    fn stress_recovery(&self) -> crate::StressRecovery {
        crate::StressRecovery::Patch(crate::SamplingPoints::EdgeMidpoints)
    }

    fn cp_state(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        cp: &ContactPoint,
        u: &[f64],
    ) -> CpState {
        CpState::from_engineering_strain(
            law,
            cp.normal,
            self.element(tess, cp.owner_tri).strain_at(cp.x, u),
        )
    }
}
