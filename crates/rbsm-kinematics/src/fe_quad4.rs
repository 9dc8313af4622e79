//! FE-RBSM with the paper's 4-node element: Voronoi cells with translations only, whose
//! contact-point strains come from the bilinear quadrilateral ABCD formed by the two Delaunay
//! triangles that share the facet's edge [Safarnejad & Shahbeyk 2016, §3, the closing paragraph
//! after eq. (23), Fig. 4].
//!
//! The paper proposes this element as one way to put more kinematic information into a CP than
//! the constant strain of one triangle: for the two CPs on the facet of the Delaunay edge AC,
//! join the triangles ABC and ACD into a four-node element ABCD and interpolate the strain with
//! it, "assuming that the CPs lie inside this element". It gives no equations; what follows is
//! the construction made precise, with the choices the paper leaves open.
//!
//! # Contact points
//! The same as the FE-RBSM's ([`FeCst`]): one CP per half-facet with $|h| \ge 10^{-9}\,s$, at
//! $(\mathbf m + \mathbf c_e)/2$, signed length $h$, area $A_{CP} = h\,t$, volume $\tfrac12 l h$ (its
//! sub-triangle). `owner_tri` is the half-facet's owner triangle, the one the CST fallback below
//! uses; a Q4 CP takes its strain from the quadrilateral instead.
//!
//! # The element ABCD
//! Let the half-facet belong to local edge $k$ of its owner triangle $(P, Q, R)$ (counter-clockwise,
//! edge $k$ joins $Q$ and $R$, opposite $P$), and let $S$ be the far vertex of the neighbouring
//! triangle across that edge. The quadrilateral is
//! $$
//! A = Q,\quad B = S,\quad C = R,\quad D = P \qquad(\text{counter-clockwise}),
//! $$
//! so the edge AC is its diagonal and the jump's two cells are the corners A and C. Both CPs of
//! a facet use the same quadrilateral (the second one starts at the opposite corner, a
//! half-turn of the reference square, which does not change the interpolant). The bilinear
//! isoparametric interpolation maps the reference square $[-1, 1]^2$ onto it with
//! $$
//! N_A = \tfrac14(1-\xi)(1-\eta),\quad N_B = \tfrac14(1+\xi)(1-\eta),\quad
//! N_C = \tfrac14(1+\xi)(1+\eta),\quad N_D = \tfrac14(1-\xi)(1+\eta),
//! $$
//! $\mathbf x(\xi, \eta) = \sum_a N_a\mathbf x_a$ and the same for the displacement. The reference
//! coordinates of a CP are found by Newton's method on $\mathbf x(\xi, \eta) = \mathbf x_{CP}$
//! (from the centre; quadratic convergence, a few iterations), and its strain is
//! $$
//! \boldsymbol\varepsilon_{CP} = \mathbf B_{Q4}(\xi, \eta)\,\bar{\mathbf u}_{ABCD},\qquad
//! \begin{bmatrix}\partial_x N_a\\ \partial_y N_a\end{bmatrix} = \mathbf J^{-1}
//! \begin{bmatrix}\partial_\xi N_a\\ \partial_\eta N_a\end{bmatrix},\qquad
//! \mathbf J = \begin{bmatrix}\partial_\xi x & \partial_\xi y\\ \partial_\eta x & \partial_\eta y\end{bmatrix},
//! $$
//! $\mathbf B_{Q4}$ being $3 \times 8$ with the engineering shear in its third row, like the CST
//! matrix of eq. (15). The strain now varies across the element, so the two CPs of a facet get
//! different strains where the CST would give each the constant strain of its own triangle.
//!
//! # CST fallback ([`CpRule`])
//! The CP takes the strain of its owner triangle, exactly as in [`FeCst`] (eqs. (14)–(18)), when
//! * its edge is on the boundary (there is no second triangle): [`CpRule::BoundaryEdge`];
//! * the quadrilateral is not strictly convex — the sine of one of its interior angles is below
//!   [`CONVEXITY_TOL`]: [`CpRule::NonConvex`]. In practice this is the angle at A or C (at B and
//!   D it is an angle of a counter-clockwise triangle); it is a straight angle at a boundary
//!   nucleus with only two triangles, and a reflex angle next to flat triangles. The Jacobian
//!   determinant of the bilinear map is affine in $(\xi, \eta)$ and at each corner proportional to
//!   the sine of the corner's angle, so a strictly convex quadrilateral has $\det\mathbf J > 0$ on
//!   the whole reference square, while a reflex corner folds the map;
//! * the CP is not inside the element: Newton does not converge, or it converges to a point
//!   with $|\xi|$ or $|\eta|$ above $1 + $ [`INSIDE_TOL`]: [`CpRule::Outside`]. This happens for
//!   CPs of half-facets whose circumcentre lies far outside the owner triangle (obtuse
//!   triangles), where the CP sits in a third triangle.
//!
//! # Force form, and why the stiffness is not symmetric
//! As in the FE-RBSM, the CP force is the traction on the facet times the signed CP area,
//! acting on the jump:
//! $$
//! \mathbf f_{CP} = A_{CP}\,\boldsymbol\sigma_{CP}\mathbf n = A_{CP}\,\mathbf T(\mathbf n)\,\mathbf D\,\mathbf B_{Q4}\bar{\mathbf u},
//! \qquad \mathbf T(\mathbf n) = \begin{bmatrix}n_1 & 0 & n_2\\ 0 & n_2 & n_1\end{bmatrix},\qquad
//! \mathbf K = \sum_{CP} A_{CP}\,\mathbf G^T\,\mathbf T(\mathbf n)\,\mathbf D\,\mathbf B_{Q4},
//! $$
//! with $\mathbf G$ the map from the element's DOFs to the jump $\mathbf u_j - \mathbf u_i$ ($+1$
//! on cell $j$, $-1$ on cell $i$, zero on the other two corners). This is a finite-volume
//! (Petrov–Galerkin) scheme: the trial field is the Q4 interpolant, the test field is the
//! piecewise-constant indicator of the Voronoi cells. For the CST the two coincide in effect — the half-facet
//! tractions of a triangle sum to its Galerkin nodal forces (see [`crate::fe_cst`]) because the
//! strain is constant on it — but here the strain varies over the element and nothing pairs
//! $\mathbf K_{ab}$ with $\mathbf K_{ba}$: the stiffness is **not symmetric** (measured:
//! $\max|\mathbf K - \mathbf K^T|$ is 0.19–0.26 of $\max|\mathbf K|$ on random meshes, see
//! `tests/fe_quad4.rs`). The kinematics declares [`Symmetry::NonSymmetric`] and the solver
//! factorizes it with a sparse LU.
//! The internal forces still sum to zero (each CP force acts with opposite signs on two cells),
//! but their moment about the origin does not vanish in general: the rigid rotation is in the
//! right null space of $\mathbf K$, not in its left one.
//!
//! The symmetric alternative, the energy form
//! $\sum_{CP}\tfrac12 l h\,t\,\mathbf B_{Q4}^T\mathbf D\mathbf B_{Q4}$, is not used: the CP weights are not a consistent quadrature for the overlapping elements, and
//! it fails the patch test (measured in `tests/fe_quad4.rs`: a 6.5 % displacement error in
//! uniaxial tension on the paper's sample 1).
//!
//! # Patch test
//! The bilinear interpolant reproduces every affine displacement field exactly, so
//! $\mathbf B_{Q4}\bar{\mathbf u}$ is the exact strain at every Q4 CP, as the CST strain is at every
//! fallback CP: every CP strain and stress is exact ([`UniformStrain::Exact`]). The CP forces are
//! then $h\,t\,\boldsymbol\sigma\mathbf n$ with one constant $\boldsymbol\sigma$, and on a cell with a
//! closed contour (an interior cell) they sum to $t\,\boldsymbol\sigma\oint\mathbf n\,ds = 0$: the
//! internal force of an interior cell vanishes, and the affine field solves the patch tests.
//!
//! # Stiffness blocks
//! Block $b$ belongs to half-facet $b$ (`HalfFacetId(b)`, so `block_count` $= 3\times$ triangles):
//! one block per CP, over the 8 DOFs of its element $[u_A, v_A, u_B, v_B, u_C, v_C, u_D, v_D]$
//! (or the 6 of the owner triangle for a fallback CP; the jump's two cells are among them either
//! way), row-major values $A_{CP}\,t\,\mathbf G^T\mathbf T\mathbf D\mathbf B$ (only the rows of the
//! jump's cells are non-zero). The half-facets that carry no CP have empty blocks. Everything is
//! local to a half-facet, so the model scales like the FE-RBSM (meant for up to $10^5$ cells);
//! the price is the LU factorization instead of a Cholesky (about 20 s for $10^5$ cells in the
//! dev profile, measured by an ignored test in `rbsm-solver`).
//!
//! # Accuracy near a hole (measured)
//! On the paper's sample 1 about 91 % of the CPs use the Q4 element; the rest are boundary edges,
//! degenerate or reflex quadrilaterals and a few CPs outside theirs. On a 100 mm plate with a
//! central hole of radius 5 mm ($s = 3$ mm, uniaxial tension along $x$, three meshes), the
//! root-mean-square error of the CP stresses within 2 mm of the hole against Kirsch's solution,
//! in units of $\sigma_0$, is 0.23 / 0.12 / 0.14 for $\sigma_{xx}$ / $\sigma_{yy}$ / $\sigma_{xy}$,
//! against 0.31 / 0.13 / 0.14 for the FE-RBSM and 0.20 / 0.14 / 0.06 for the RBSM
//! (`rbsm-solver`'s `tests/fe_quad4.rs`). The CPs of the hole's own chords are boundary edges:
//! they keep the CST and carry the largest errors.

use rayon::prelude::*;
use rbsm_geometry::{CellId, HalfFacetId, Point2, Tessellation, Vector2};
use rbsm_material::ElasticLaw;

use crate::{
    Component, ContactPoint, CpState, DofId, FeCst, Kinematics, RigidMode, Symmetry, UniformStrain,
    conformance::translation_and_rotation_modes, fe_cst::cst_b, traction_force,
};

/// The `fe-quad4` kinematics: 2 DOFs per cell, one CP per half-facet, CP strain from the
/// bilinear element of the two triangles sharing the facet's edge (CST fallback).
#[derive(Debug, Clone, Copy, Default)]
pub struct FeQuad4;

/// The smallest sine of the interior angles for a quadrilateral to count as strictly convex.
pub const CONVEXITY_TOL: f64 = 1e-6;

/// How far outside the reference square $[-1, 1]^2$ a CP may lie and still count as inside.
pub const INSIDE_TOL: f64 = 1e-9;

/// Newton: stop when the step is below this (reference coordinates) …
const NEWTON_STEP_TOL: f64 = 1e-14;
/// … or give up after this many iterations.
const NEWTON_MAX_ITER: usize = 30;

/// Where a CP's strain comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CpRule {
    /// The bilinear element ABCD.
    Q4,
    /// CST fallback: the edge is on the boundary.
    BoundaryEdge,
    /// CST fallback: the quadrilateral is not strictly convex.
    NonConvex,
    /// CST fallback: the CP is outside the quadrilateral (or Newton did not converge).
    Outside,
}

impl CpRule {
    /// Whether the CP uses the bilinear element.
    pub fn is_q4(self) -> bool {
        self == CpRule::Q4
    }
}

/// The strain operator of one CP: $\boldsymbol\varepsilon = \mathbf B\bar{\mathbf u}$ over the cells
/// of its element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CpOperator {
    /// Which rule gave it.
    pub rule: CpRule,
    /// The element's cells: A, B, C, D for [`CpRule::Q4`], the owner triangle's nodes (and
    /// `CellId::NONE` last) for a fallback.
    pub cells: [CellId; 4],
    /// `B` (3 × 8, row-major over $[u_0, v_0, u_1, v_1, \dots]$ of `cells`, engineering shear in
    /// the third row); the last two columns are zero for a fallback.
    pub b: [[f64; 8]; 3],
    /// The CP's reference coordinates $(\xi, \eta)$ for [`CpRule::Q4`].
    pub xi_eta: Option<[f64; 2]>,
}

impl CpOperator {
    /// The number of cells of the element (4, or 3 for a fallback).
    pub fn cell_count(&self) -> usize {
        if self.rule.is_q4() { 4 } else { 3 }
    }

    /// The strain $[\varepsilon_{xx}, \varepsilon_{yy}, \gamma_{xy}]$ for the global DOF vector `u`
    /// (2 components per cell).
    pub fn strain(&self, u: &[f64]) -> [f64; 3] {
        let m = 2 * self.cell_count();
        let ue: [f64; 8] = std::array::from_fn(|k| {
            if k < m {
                u[2 * self.cells[k / 2].index() + k % 2]
            } else {
                0.0
            }
        });
        self.b
            .map(|row| row[..m].iter().zip(&ue[..m]).map(|(b, u)| b * u).sum())
    }
}

/// Whether half-facet `hf` carries a CP: $|h| \ge 10^{-9}\,s$ (the FE-RBSM's rule).
pub fn carries_cp(tess: &Tessellation, hf: HalfFacetId) -> bool {
    tess.half_facets()[hf.index()].h.abs() >= 1e-9 * tess.mean_cell_size()
}

/// The quadrilateral ABCD of a half-facet's edge (counter-clockwise; A and C are the edge's
/// cells, D the third node of the owner triangle, B that of its neighbour), or `None` for a
/// boundary edge.
pub fn quad_of(tess: &Tessellation, hf: HalfFacetId) -> Option<[CellId; 4]> {
    let h = &tess.half_facets()[hf.index()];
    let (t, k) = (h.tri.index(), h.edge as usize);
    let nodes = tess.triangles()[t].nodes;
    let (p, q, r) = (nodes[k], nodes[(k + 1) % 3], nodes[(k + 2) % 3]);
    let nb = tess.neighbours()[t][k];
    if nb.is_none() {
        return None;
    }
    let s = tess.triangles()[nb.index()]
        .nodes
        .into_iter()
        .find(|&c| c != q && c != r)
        .expect("the neighbour across an edge has a third node");
    Some([q, s, r, p])
}

/// Whether a counter-clockwise quadrilateral is strictly convex: the sine of every interior
/// angle is at least [`CONVEXITY_TOL`].
pub fn is_strictly_convex(x: &[Point2; 4]) -> bool {
    (0..4).all(|k| {
        let (prev, cur, next) = (x[(k + 3) % 4], x[k], x[(k + 1) % 4]);
        let (a, b) = (cur - prev, next - cur);
        a.perp(&b) >= CONVEXITY_TOL * a.norm() * b.norm()
    })
}

/// The bilinear shape functions at $(\xi, \eta)$ and their derivatives:
/// $(N_a, \partial_\xi N_a, \partial_\eta N_a)$ for the corners A, B, C, D at
/// $(-1,-1), (1,-1), (1,1), (-1,1)$.
pub fn q4_shape(xi: f64, eta: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let (xm, xp, em, ep) = (1.0 - xi, 1.0 + xi, 1.0 - eta, 1.0 + eta);
    (
        [
            0.25 * xm * em,
            0.25 * xp * em,
            0.25 * xp * ep,
            0.25 * xm * ep,
        ],
        [-0.25 * em, 0.25 * em, 0.25 * ep, -0.25 * ep],
        [-0.25 * xm, -0.25 * xp, 0.25 * xp, 0.25 * xm],
    )
}

/// $\mathbf J(\xi, \eta)$ = `[[∂ξ x, ∂ξ y], [∂η x, ∂η y]]` of the corners `x`.
fn jacobian(x: &[Vector2; 4], dxi: &[f64; 4], deta: &[f64; 4]) -> [[f64; 2]; 2] {
    let mut j = [[0.0; 2]; 2];
    for a in 0..4 {
        j[0][0] += dxi[a] * x[a].x;
        j[0][1] += dxi[a] * x[a].y;
        j[1][0] += deta[a] * x[a].x;
        j[1][1] += deta[a] * x[a].y;
    }
    j
}

/// The corners relative to their centroid (limits cancellation far from the origin).
fn local_corners(x: &[Point2; 4]) -> (Point2, [Vector2; 4]) {
    let c = Point2::from((x[0].coords + x[1].coords + x[2].coords + x[3].coords) / 4.0);
    (c, x.map(|p| p - c))
}

/// The reference coordinates $(\xi, \eta)$ of point `p` in the quadrilateral `x` (A, B, C, D),
/// by Newton's method from the centre; `None` if it does not converge or meets a singular
/// Jacobian. The result may lie outside $[-1, 1]^2$.
pub fn q4_inverse_map(x: &[Point2; 4], p: Point2) -> Option<[f64; 2]> {
    let (c, xl) = local_corners(x);
    let target = p - c;
    let (mut xi, mut eta) = (0.0, 0.0);
    for _ in 0..NEWTON_MAX_ITER {
        let (n, dxi, deta) = q4_shape(xi, eta);
        let pos = (0..4).fold(Vector2::zeros(), |acc, a| acc + n[a] * xl[a]);
        let r = pos - target;
        let j = jacobian(&xl, &dxi, &deta);
        // x(ξ + δ) ≈ x + Jᵀ δ (the rows of J are ∂ξ x and ∂η x).
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if !det.is_normal() {
            return None;
        }
        let dxi_step = (j[1][1] * r.x - j[1][0] * r.y) / det;
        let deta_step = (-j[0][1] * r.x + j[0][0] * r.y) / det;
        xi -= dxi_step;
        eta -= deta_step;
        if !xi.is_finite() || !eta.is_finite() || xi.abs().max(eta.abs()) > 1e3 {
            return None;
        }
        if dxi_step.abs().max(deta_step.abs()) < NEWTON_STEP_TOL {
            return Some([xi, eta]);
        }
    }
    None
}

/// $\mathbf B_{Q4}(\xi, \eta)$ of the quadrilateral `x` (3 × 8 over
/// $[u_A, v_A, u_B, v_B, u_C, v_C, u_D, v_D]$, engineering shear in the third row).
pub fn q4_b(x: &[Point2; 4], xi: f64, eta: f64) -> [[f64; 8]; 3] {
    let (_, xl) = local_corners(x);
    let (_, dxi, deta) = q4_shape(xi, eta);
    let j = jacobian(&xl, &dxi, &deta);
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let mut b = [[0.0; 8]; 3];
    for a in 0..4 {
        let dx = (j[1][1] * dxi[a] - j[0][1] * deta[a]) / det;
        let dy = (-j[1][0] * dxi[a] + j[0][0] * deta[a]) / det;
        b[0][2 * a] = dx;
        b[1][2 * a + 1] = dy;
        b[2][2 * a] = dy;
        b[2][2 * a + 1] = dx;
    }
    b
}

/// The strain operator of the CP of half-facet `hf`: the Q4 element where it applies, the owner
/// triangle's CST otherwise (see [`CpRule`]).
pub fn cp_operator(tess: &Tessellation, hf: HalfFacetId) -> CpOperator {
    let cst = |rule| {
        let tri = tess.half_facets()[hf.index()].tri;
        let (b6, _) = cst_b(tess, tri);
        let nodes = tess.triangles()[tri.index()].nodes;
        CpOperator {
            rule,
            cells: [nodes[0], nodes[1], nodes[2], CellId::NONE],
            b: b6.map(|row| std::array::from_fn(|k| if k < 6 { row[k] } else { 0.0 })),
            xi_eta: None,
        }
    };
    let Some(cells) = quad_of(tess, hf) else {
        return cst(CpRule::BoundaryEdge);
    };
    let x = cells.map(|c| tess.nucleus(c));
    if !is_strictly_convex(&x) {
        return cst(CpRule::NonConvex);
    }
    match q4_inverse_map(&x, tess.half_facet_cp(hf)) {
        Some([xi, eta]) if xi.abs() <= 1.0 + INSIDE_TOL && eta.abs() <= 1.0 + INSIDE_TOL => {
            CpOperator {
                rule: CpRule::Q4,
                cells,
                b: q4_b(&x, xi, eta),
                xi_eta: Some([xi, eta]),
            }
        }
        _ => cst(CpRule::Outside),
    }
}

/// The rule of every CP, in the order of [`Kinematics::contact_points`].
pub fn cp_rules(tess: &Tessellation) -> Vec<CpRule> {
    (0..tess.half_facets().len() as u32)
        .into_par_iter()
        .map(HalfFacetId)
        .filter(|&hf| carries_cp(tess, hf))
        .map(|hf| cp_operator(tess, hf).rule)
        .collect()
}

/// `T(n) D B` (2 × 8): the traction $\boldsymbol\sigma\mathbf n$ per unit element DOF.
fn traction_operator(law: &ElasticLaw, n: Vector2, b: &[[f64; 8]; 3]) -> [[f64; 8]; 2] {
    let d = law.d_matrix();
    let db: [[f64; 8]; 3] =
        std::array::from_fn(|r| std::array::from_fn(|c| (0..3).map(|m| d[r][m] * b[m][c]).sum()));
    [
        std::array::from_fn(|c| n.x * db[0][c] + n.y * db[2][c]),
        std::array::from_fn(|c| n.y * db[1][c] + n.x * db[2][c]),
    ]
}

/// The unit normal from the lower to the higher cell of a half-facet, and the cells.
fn half_facet_normal(tess: &Tessellation, hf: HalfFacetId) -> ([CellId; 2], Vector2) {
    let cells = tess.half_facets()[hf.index()].cells;
    let d = tess.nucleus(cells[1]) - tess.nucleus(cells[0]);
    (cells, d / d.norm())
}

impl Kinematics for FeQuad4 {
    fn id(&self) -> &'static str {
        "fe-quad4"
    }

    fn dof_components(&self) -> &'static [Component] {
        &[Component::U, Component::V]
    }

    fn symmetry(&self) -> Symmetry {
        Symmetry::NonSymmetric
    }

    fn uniform_strain(&self) -> UniformStrain {
        UniformStrain::Exact
    }

    fn rigid_modes(&self, tess: &Tessellation) -> Vec<RigidMode> {
        translation_and_rotation_modes(tess, false)
    }

    fn contact_points(&self, tess: &Tessellation) -> Vec<ContactPoint> {
        FeCst.contact_points(tess)
    }

    fn block_count(&self, tess: &Tessellation) -> usize {
        tess.half_facets().len()
    }

    fn block_dofs_into(&self, tess: &Tessellation, block: usize, dofs: &mut Vec<DofId>) {
        dofs.clear();
        let hf = HalfFacetId(block as u32);
        if !carries_cp(tess, hf) {
            return;
        }
        // The element's cells: the quadrilateral's, or the owner triangle's for a fallback.
        let op = cp_operator(tess, hf);
        for c in &op.cells[..op.cell_count()] {
            dofs.extend([DofId(2 * c.0), DofId(2 * c.0 + 1)]);
        }
    }

    fn block_values_into(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        block: usize,
        k: &mut [f64],
    ) {
        let hf = HalfFacetId(block as u32);
        if !carries_cp(tess, hf) {
            return;
        }
        let op = cp_operator(tess, hf);
        let ([i, j], n) = half_facet_normal(tess, hf);
        let w = tess.half_facets()[hf.index()].h * law.thickness();
        let tdb = traction_operator(law, n, &op.b);
        let nc = op.cell_count();
        let m = 2 * nc;
        k[..m * m].iter_mut().for_each(|v| *v = 0.0);
        for p in 0..nc {
            let sign = if op.cells[p] == j {
                w
            } else if op.cells[p] == i {
                -w
            } else {
                continue;
            };
            for a in 0..2 {
                for c in 0..m {
                    k[(2 * p + a) * m + c] = sign * tdb[a][c];
                }
            }
        }
    }

    fn internal_force_into(&self, tess: &Tessellation, law: &ElasticLaw, u: &[f64], f: &mut [f64]) {
        f.iter_mut().for_each(|x| *x = 0.0);
        let t = law.thickness();
        let forces: Vec<Option<([CellId; 2], Vector2)>> = (0..tess.half_facets().len() as u32)
            .into_par_iter()
            .map(HalfFacetId)
            .map(|hf| {
                carries_cp(tess, hf).then(|| {
                    let (cells, n) = half_facet_normal(tess, hf);
                    let s = law.stress(cp_operator(tess, hf).strain(u));
                    let h = tess.half_facets()[hf.index()].h;
                    (
                        cells,
                        h * t * Vector2::new(s[0] * n.x + s[2] * n.y, s[2] * n.x + s[1] * n.y),
                    )
                })
            })
            .collect();
        for ([i, j], force) in forces.into_iter().flatten() {
            f[2 * j.index()] += force.x;
            f[2 * j.index() + 1] += force.y;
            f[2 * i.index()] -= force.x;
            f[2 * i.index() + 1] -= force.y;
        }
    }

    fn cp_force(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        cp: &ContactPoint,
        u: &[f64],
    ) -> Vector2 {
        traction_force(law, cp, cp_operator(tess, cp.half_facet).strain(u))
    }

    fn stress_recovery(&self) -> crate::StressRecovery {
        crate::StressRecovery::Patch(crate::SamplingPoints::ContactPoints)
    }

    fn cp_state(
        &self,
        tess: &Tessellation,
        law: &ElasticLaw,
        cp: &ContactPoint,
        u: &[f64],
    ) -> CpState {
        CpState::from_engineering_strain(law, cp.normal, cp_operator(tess, cp.half_facet).strain(u))
    }

    fn forces_from_cps_only(&self) -> bool {
        true
    }
}
