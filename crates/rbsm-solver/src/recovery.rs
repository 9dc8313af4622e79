//! Recovered stresses: a smoother stress at every contact point (CP), computed from all CPs of a
//! solution, kept beside the raw CP stress.
//!
//! Units: MPa. Which method a kinematics gets is its [`Kinematics::stress_recovery`]; the
//! recovered stress of a CP lands in [`CpState::sigma_rec_xy`] ([`recover_into`]).
//!
//! # Patch recovery (triangle-based kinematics: `fe-rbsm`, `fe-allman`, `fe-quad4`)
//! The superconvergent patch recovery of Zienkiewicz & Zhu (*The superconvergent patch recovery
//! and a posteriori error estimates*, Int. J. Numer. Meth. Eng. 33, 1992, parts 1 and 2). The
//! *patch* of a nucleus $I$ is the set of Delaunay triangles around it. Each triangle samples its
//! stress at fixed points ([`SamplingPoints`]: the centroid for the constant-strain triangle, the
//! three edge midpoints for Allman's linear-strain triangle, the CPs themselves for the 4-node
//! element, whose strain belongs to a facet rather than a triangle). Per stress component, a
//! polynomial $p_I(\mathbf x) = \mathbf P(\mathbf x)\,\mathbf a_I$ is fitted to the samples of
//! the patch by least squares, $\min_{\mathbf a}\sum_k \big(\mathbf P(\mathbf x_k)\mathbf a -
//! \sigma_k\big)^2$, with $\mathbf P = [1, \xi, \eta]$ (linear) or
//! $[1, \xi, \eta, \xi^2, \xi\eta, \eta^2]$ (quadratic) in coordinates $\xi, \eta$ centred on the
//! nucleus and scaled by the patch size (so that the normal equations stay well conditioned).
//! The nodal value is $\sigma^*_I = p_I(\mathbf x_I)$.
//!
//! *Boundary nuclei* (on $\partial\Omega_h$) have one-sided patches, often with fewer samples
//! than coefficients. Zienkiewicz & Zhu's rule: their value is the mean of the polynomials of
//! the neighbouring **interior** nuclei evaluated at the boundary nucleus,
//! $\sigma^*_B = \tfrac1{|J|}\sum_{J} p_J(\mathbf x_B)$, the neighbours $J$ being the other
//! nodes of $B$'s triangles. A boundary nucleus with no interior neighbour (the corner of a
//! coarse mesh) is fitted on the union of its own and its neighbours' triangles; where even that
//! cannot carry a linear fit, it takes the mean of its samples. A quadratic fit falls back to a
//! linear one where the patch cannot determine it (fewer than twelve samples, twice its terms, or
//! a rank-deficient design matrix: singular values below $10^{-8}$ of the largest).
//!
//! *Traction-free boundaries* ([`RecoveryOptions::traction_free`], off by default: measured near
//! the hole it lowers the error of one component and raises another's). A boundary
//! nucleus whose nodal force vanishes lies on a free part of the boundary, where
//! $\boldsymbol\sigma\mathbf n = 0$; its recovered value keeps only the stress along the boundary,
//! $(\mathbf t\cdot\boldsymbol\sigma^*\mathbf t)\,\mathbf t\otimes\mathbf t$ (zero at a free corner).
//! This is the boundary-condition constraint of the later SPR variants (Wiberg & Abdulwahab,
//! 1993–97) reduced to its simplest form; it leaves every field that satisfies the condition
//! unchanged, so the exactness below holds with it.
//!
//! The recovered stress at a CP is interpolated linearly from the nodal values of its **owner**
//! triangle at the CP's position (barycentric coordinates; a CP of an obtuse triangle, outside
//! its owner, is extrapolated from the same plane).
//!
//! *Exactness.* If the sampled stresses are the values of a polynomial field of the fit's degree,
//! every patch reproduces it, every boundary value is a value of it, and the linear interpolation
//! is exact for a linear field: the recovery reproduces every linear stress field exactly (a
//! quadratic fit: the nodal values of a quadratic one). What the FE solution samples is another
//! matter: the constant-strain triangle's stress is exact only for a uniform field, so under a
//! linearly varying stress (pure bending) the recovered stress is far better than the raw one
//! but not exact (the tests of this module measure both statements).
//!
//! # Cell average (facet kinematics: `rbsm`, `spring-network`)
//! The average stress of a rigid cell from the forces on its boundary, as in granular mechanics
//! (Love's formula, A. E. H. Love, *A Treatise on the Mathematical Theory of Elasticity*, 1927;
//! for contact networks Weber 1966, and Christoffersen, Mehrabadi & Nemat-Nasser 1981). For a
//! body in equilibrium, $\int_V\sigma\,dV = \oint \mathbf t\otimes\mathbf x\,ds$, so with the
//! facet forces $\mathbf f_f$ the cell receives at its CPs $\mathbf x_f$,
//! $$\boldsymbol\sigma_I = \frac{1}{V_I}\,\mathrm{sym}\sum_{f\ni I}(\mathbf x_f - \mathbf x_I)\otimes\mathbf f_f,\qquad V_I = A_I\,t .$$
//! A boundary cell's contour is closed by its boundary segments: the force the boundary exerts
//! on the cell (an applied load or a support reaction, which the model puts at the nucleus) is
//! $\mathbf b_I = -\sum_f\mathbf f_f$, and it is spread over the cell's boundary segments in
//! proportion to their lengths, acting at their midpoints (a uniform traction along them, which
//! is what a uniform stress puts on a straight edge). With all forces in balance the sum does not
//! depend on the reference point, and only the symmetric part is kept (the bending couples of the
//! rotational springs only enter the antisymmetric part). If every facet force is the traction of
//! one uniform stress, $\mathbf f_f = b_f t\,\boldsymbol\sigma\mathbf n_f$ at the facet midpoint,
//! the formula returns that stress exactly, on every cell whose boundary segments lie on one
//! straight edge (corner cells of a rectangle get a uniform traction where the true one differs
//! on its two edges).
//!
//! The CP value comes from its two cells ([`CellToCp`]): their mean (default), or the mean of
//! two linear least-squares fits, each over a cell's stress and its neighbours' at their nuclei,
//! evaluated at the CP.

use rayon::prelude::*;
use rbsm_geometry::{CellId, FacetId, HalfFacetId, Point2, Tessellation, TriId, Vector2};
use rbsm_kinematics::{ContactPoint, CpState, Kinematics, SamplingPoints, StressRecovery};
use rbsm_material::ElasticLaw;

/// The degree of the patch polynomials.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Degree {
    /// $[1, \xi, \eta]$.
    Linear,
    /// $[1, \xi, \eta, \xi^2, \xi\eta, \eta^2]$, linear where the patch cannot carry it.
    Quadratic,
}

impl Degree {
    fn terms(self) -> usize {
        match self {
            Degree::Linear => 3,
            Degree::Quadratic => 6,
        }
    }
}

/// How the CP value of a cell-average recovery follows from its two cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellToCp {
    /// $\tfrac12(\boldsymbol\sigma_i + \boldsymbol\sigma_j)$.
    Mean,
    /// $\tfrac12(p_i(\mathbf x_{CP}) + p_j(\mathbf x_{CP}))$, $p_I$ the linear least-squares fit of
    /// the stresses of cell $I$ and its neighbours at their nuclei.
    LinearFit,
}

/// Where a boundary nucleus's patch value comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoundaryRule {
    /// The mean of the neighbouring interior nuclei's polynomials at the boundary nucleus
    /// (Zienkiewicz & Zhu).
    InteriorNeighbours,
    /// Its own one-sided patch where that carries the fit, the interior neighbours' otherwise.
    OwnPatch,
}

/// The choices of the recovery.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecoveryOptions {
    /// Degree of the patch polynomials (patch recovery).
    pub degree: Degree,
    /// Boundary nuclei (patch recovery).
    pub boundary: BoundaryRule,
    /// CP value from the cells (cell average).
    pub cell_to_cp: CellToCp,
    /// Patch recovery: at every boundary nucleus that carries no force (its internal force
    /// vanishes, so its part of the boundary is traction-free) keep only the tangential stress
    /// of the recovered value, $\boldsymbol\sigma^* \mapsto (\mathbf t\cdot\boldsymbol\sigma^*\mathbf t)\,
    /// \mathbf t\otimes\mathbf t$ ($\boldsymbol\sigma^* \mapsto 0$ at a free corner).
    pub traction_free: bool,
}

impl Default for RecoveryOptions {
    /// Quadratic patches where the patch carries them (`fe-allman`'s edge midpoints and
    /// `fe-quad4`'s CPs give about 18 samples per interior patch; the constant-strain triangle's
    /// centroids about 6, so `fe-rbsm` stays linear), Zienkiewicz–Zhu's boundary rule, no
    /// traction-free projection, and the two cells' mean: what measured best near the hole of the
    /// plate (`tests/solver/recovery.rs`, `near_hole_error_raw_and_recovered`, prints every variant; the
    /// docs/src/recovery.md gives the numbers).
    fn default() -> Self {
        Self {
            degree: Degree::Quadratic,
            boundary: BoundaryRule::InteriorNeighbours,
            cell_to_cp: CellToCp::Mean,
            traction_free: false,
        }
    }
}

/// The CP states of a solution with their recovered stresses (default options).
pub fn cp_states_recovered<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    law: &ElasticLaw,
    cps: &[ContactPoint],
    q: &[f64],
) -> Vec<CpState> {
    let mut states = crate::cp_states(kin, tess, law, cps, q);
    recover_into(
        kin,
        tess,
        law,
        cps,
        q,
        &mut states,
        RecoveryOptions::default(),
    );
    states
}

/// Fills [`CpState::sigma_rec_xy`] of `states` (the raw states of `cps`, in order) with the
/// recovery of `kin` ([`Kinematics::stress_recovery`]); leaves it `None` for a kinematics without
/// one and for a CP the recovery cannot reach (a facet CP under patch recovery).
///
/// # Panics
/// If `states` and `cps` differ in length.
pub fn recover_into<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    law: &ElasticLaw,
    cps: &[ContactPoint],
    q: &[f64],
    states: &mut [CpState],
    options: RecoveryOptions,
) {
    assert_eq!(cps.len(), states.len(), "one state per CP");
    let recovered: Vec<Option<[f64; 3]>> = match kin.stress_recovery() {
        StressRecovery::None => return,
        StressRecovery::Patch(points) => {
            let samples = triangle_samples(kin, tess, law, cps, states, q, points);
            let mut nodal = nodal_patch_values(tess, &samples, options.degree, options.boundary);
            if options.traction_free {
                let mut f = vec![0.0; kin.dof_count(tess)];
                kin.internal_force_into(tess, law, q, &mut f);
                let free = force_free_boundary_cells(tess, &f, kin.dof_components().len());
                project_on_free_boundary(tess, &free, &mut nodal);
            }
            cps.iter()
                .map(|cp| interpolate_in_triangle(tess, cp.owner_tri, cp.x, &nodal))
                .collect()
        }
        StressRecovery::CellAverage => {
            let forces: Vec<Vector2> = cps
                .par_iter()
                .map(|cp| kin.cp_force(tess, law, cp, q))
                .collect();
            let cell = cell_average_stresses(tess, law.thickness(), cps, &forces);
            cell_to_cps(tess, cps, &cell, options.cell_to_cp)
        }
    };
    for (st, r) in states.iter_mut().zip(recovered) {
        st.sigma_rec_xy = r;
    }
}

/// One sampled stress: position and $(\sigma_{xx}, \sigma_{yy}, \sigma_{xy})$.
pub type Sample = (Point2, [f64; 3]);

fn centroid(tess: &Tessellation, e: TriId) -> Point2 {
    let n = tess.triangles()[e.index()].nodes.map(|c| tess.nucleus(c));
    Point2::from((n[0].coords + n[1].coords + n[2].coords) / 3.0)
}

/// The stress samples of every triangle.
fn triangle_samples<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    law: &ElasticLaw,
    cps: &[ContactPoint],
    states: &[CpState],
    q: &[f64],
    points: SamplingPoints,
) -> Vec<Vec<Sample>> {
    let n_tri = tess.triangles().len();
    // The stress of triangle `e` at `x`: a CP of `e` placed at `x` (the triangle kinematics read
    // only the owner triangle and the position; the normal does not change x, y components).
    let at = |e: usize, x: Point2| -> Sample {
        let tri = &tess.triangles()[e];
        let cp = ContactPoint {
            cells: [tri.nodes[1], tri.nodes[2]],
            x,
            normal: Vector2::new(1.0, 0.0),
            length: 0.0,
            volume: 0.0,
            facet: FacetId::NONE,
            half_facet: HalfFacetId(3 * e as u32),
            owner_tri: TriId(e as u32),
        };
        (x, kin.cp_state(tess, law, &cp, q).sigma_xy)
    };
    match points {
        SamplingPoints::Centroid => (0..n_tri)
            .into_par_iter()
            .map(|e| vec![at(e, centroid(tess, TriId(e as u32)))])
            .collect(),
        SamplingPoints::EdgeMidpoints => (0..n_tri)
            .into_par_iter()
            .map(|e| {
                let n = tess.triangles()[e].nodes.map(|c| tess.nucleus(c));
                (0..3)
                    .map(|k| {
                        at(
                            e,
                            Point2::from(0.5 * (n[(k + 1) % 3].coords + n[(k + 2) % 3].coords)),
                        )
                    })
                    .collect()
            })
            .collect(),
        SamplingPoints::ContactPoints => {
            let mut out = vec![Vec::new(); n_tri];
            for (cp, st) in cps.iter().zip(states) {
                if !cp.owner_tri.is_none() {
                    out[cp.owner_tri.index()].push((cp.x, st.sigma_xy));
                }
            }
            out
        }
    }
}

/// A fitted patch polynomial: centre, scale and coefficients per component.
#[derive(Debug, Clone, PartialEq)]
pub struct PatchFit {
    centre: Point2,
    scale: f64,
    coefficients: Vec<[f64; 3]>,
}

fn basis(p: Point2, centre: Point2, scale: f64, terms: usize, out: &mut [f64; 6]) {
    let (xi, eta) = ((p.x - centre.x) / scale, (p.y - centre.y) / scale);
    *out = [1.0, xi, eta, xi * xi, xi * eta, eta * eta];
    for v in out.iter_mut().skip(terms) {
        *v = 0.0;
    }
}

impl PatchFit {
    /// The least-squares fit of `degree` to `samples` about `centre`, or `None` if the samples
    /// cannot determine it (fewer samples than terms, or a rank-deficient design matrix).
    pub fn try_new(samples: &[Sample], centre: Point2, degree: Degree) -> Option<Self> {
        let terms = degree.terms();
        // A quadratic fit to barely more samples than terms follows the samples' noise (measured:
        // centroid patches of ~6 triangles blew the recovered stress up a hundredfold), so it
        // asks for twice its terms; a linear fit only for its three.
        let needed = match degree {
            Degree::Linear => terms,
            Degree::Quadratic => 2 * terms,
        };
        if samples.len() < needed {
            return None;
        }
        let scale = samples
            .iter()
            .map(|(x, _)| (x - centre).norm())
            .fold(0.0, f64::max);
        if !(scale > 0.0 && scale.is_finite()) {
            return None;
        }
        let mut a = nalgebra::DMatrix::<f64>::zeros(samples.len(), terms);
        let mut b = nalgebra::DMatrix::<f64>::zeros(samples.len(), 3);
        let mut row = [0.0; 6];
        for (k, (x, s)) in samples.iter().enumerate() {
            basis(*x, centre, scale, terms, &mut row);
            for t in 0..terms {
                a[(k, t)] = row[t];
            }
            for c in 0..3 {
                b[(k, c)] = s[c];
            }
        }
        let svd = a.svd(true, true);
        let largest = svd.singular_values.max();
        // Rank check: a patch whose samples lie on a line (linear) or a conic (quadratic).
        if largest.is_nan() || largest <= 0.0 || svd.singular_values.min() < 1e-8 * largest {
            return None;
        }
        let x = svd.solve(&b, 0.0).ok()?;
        let coefficients: Vec<[f64; 3]> = (0..terms)
            .map(|t| [x[(t, 0)], x[(t, 1)], x[(t, 2)]])
            .collect();
        coefficients
            .iter()
            .all(|c| c.iter().all(|v| v.is_finite()))
            .then_some(Self {
                centre,
                scale,
                coefficients,
            })
    }

    /// The polynomial at `p`.
    pub fn at(&self, p: Point2) -> [f64; 3] {
        let mut row = [0.0; 6];
        basis(
            p,
            self.centre,
            self.scale,
            self.coefficients.len(),
            &mut row,
        );
        let mut out = [0.0; 3];
        for (t, c) in self.coefficients.iter().enumerate() {
            for m in 0..3 {
                out[m] += row[t] * c[m];
            }
        }
        out
    }
}

/// The fit of `degree`, or a linear one where the patch cannot carry it.
fn fit_with_fallback(samples: &[Sample], centre: Point2, degree: Degree) -> Option<PatchFit> {
    PatchFit::try_new(samples, centre, degree).or_else(|| match degree {
        Degree::Quadratic => PatchFit::try_new(samples, centre, Degree::Linear),
        Degree::Linear => None,
    })
}

/// The other nodes of a cell's triangles (its Delaunay neighbours, zero-length facets included),
/// in increasing id.
fn delaunay_neighbours(tess: &Tessellation, c: CellId) -> Vec<CellId> {
    let mut out: Vec<CellId> = tess
        .cell_triangles(c)
        .iter()
        .flat_map(|e| tess.triangles()[e.index()].nodes)
        .filter(|&n| n != c)
        .collect();
    out.sort();
    out.dedup();
    out
}

fn patch_samples(
    tess: &Tessellation,
    samples: &[Vec<Sample>],
    cells: impl Iterator<Item = CellId>,
) -> Vec<Sample> {
    let mut tris: Vec<TriId> = cells
        .flat_map(|c| tess.cell_triangles(c).iter().copied())
        .collect();
    tris.sort();
    tris.dedup();
    tris.iter()
        .flat_map(|e| samples[e.index()].iter().copied())
        .collect()
}

fn mean_of(samples: &[Sample]) -> Option<[f64; 3]> {
    if samples.is_empty() {
        return None;
    }
    let n = samples.len() as f64;
    let mut out = [0.0; 3];
    for (_, s) in samples {
        for m in 0..3 {
            out[m] += s[m] / n;
        }
    }
    Some(out)
}

/// The recovered stress at every nucleus from per-triangle samples ([`SamplingPoints`] made
/// concrete): interior nuclei from their own patch, boundary nuclei from their interior
/// neighbours' patches (Zienkiewicz–Zhu). `None` only for a nucleus none of whose (or whose
/// neighbours') triangles has a sample.
pub fn nodal_patch_values(
    tess: &Tessellation,
    samples: &[Vec<Sample>],
    degree: Degree,
    boundary: BoundaryRule,
) -> Vec<Option<[f64; 3]>> {
    let n = tess.cell_count();
    let fits: Vec<Option<PatchFit>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let c = CellId(i as u32);
            if tess.is_boundary_cell(c) {
                return None;
            }
            let own = patch_samples(tess, samples, std::iter::once(c));
            fit_with_fallback(&own, tess.nucleus(c), degree)
        })
        .collect();
    let own_boundary: Vec<Option<PatchFit>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let c = CellId(i as u32);
            if boundary != BoundaryRule::OwnPatch || !tess.is_boundary_cell(c) {
                return None;
            }
            let own = patch_samples(tess, samples, std::iter::once(c));
            fit_with_fallback(&own, tess.nucleus(c), degree)
        })
        .collect();
    (0..n)
        .into_par_iter()
        .map(|i| {
            let c = CellId(i as u32);
            let x = tess.nucleus(c);
            if let Some(f) = fits[i].as_ref().or(own_boundary[i].as_ref()) {
                return Some(f.at(x));
            }
            let neighbours = delaunay_neighbours(tess, c);
            let values: Vec<[f64; 3]> = neighbours
                .iter()
                .filter_map(|j| fits[j.index()].as_ref())
                .map(|f| f.at(x))
                .collect();
            if !values.is_empty() {
                let k = values.len() as f64;
                return Some(std::array::from_fn(|m| {
                    values.iter().map(|v| v[m]).sum::<f64>() / k
                }));
            }
            let wide = patch_samples(
                tess,
                samples,
                std::iter::once(c).chain(neighbours.iter().copied()),
            );
            fit_with_fallback(&wide, x, degree)
                .map(|f| f.at(x))
                .or_else(|| mean_of(&wide))
        })
        .collect()
}

/// The boundary cells whose nodal force (its $u, v$ components in `f`, `nc` DOFs per cell)
/// vanishes: at most $10^{-8}$ of the largest nodal force of the model (none if every force is
/// zero). Equilibrium makes the internal force of a cell the external force on it, so these are
/// the nuclei of the traction-free parts of the boundary.
pub fn force_free_boundary_cells(tess: &Tessellation, f: &[f64], nc: usize) -> Vec<bool> {
    let norm = |c: usize| f[nc * c].hypot(f[nc * c + 1]);
    let largest = (0..tess.cell_count()).map(norm).fold(0.0, f64::max);
    (0..tess.cell_count())
        .map(|c| {
            largest > 0.0 && tess.is_boundary_cell(CellId(c as u32)) && norm(c) <= 1e-8 * largest
        })
        .collect()
}

/// Makes the nodal values of the `free` boundary cells traction-free: only the stress along the
/// boundary is kept (its tangent at the nucleus: the mean direction of the cell's two boundary
/// segments, which for a polygon inscribed in a circle is the circle's tangent); at a corner
/// (a nucleus on two parts) both normals are free, so the stress is zero.
fn project_on_free_boundary(tess: &Tessellation, free: &[bool], nodal: &mut [Option<[f64; 3]>]) {
    for (c, v) in nodal.iter_mut().enumerate() {
        let cell = CellId(c as u32);
        let Some(s) = v.as_mut() else { continue };
        if !free[c] {
            continue;
        }
        if tess.cell_tags(cell).len() > 1 {
            *s = [0.0; 3];
            continue;
        }
        let dir: Vector2 = tess
            .boundary_segments(cell)
            .iter()
            .map(|seg| (seg.b - seg.a).normalize())
            .sum();
        let Some(t) = dir.try_normalize(1e-12) else {
            continue;
        };
        let s_tt = s[0] * t.x * t.x + s[1] * t.y * t.y + 2.0 * s[2] * t.x * t.y;
        *s = [s_tt * t.x * t.x, s_tt * t.y * t.y, s_tt * t.x * t.y];
    }
}

/// The linear interpolation of nodal values in triangle `e` at `p` (barycentric coordinates,
/// extrapolating outside `e`); `None` for `TriId::NONE` or a node without a value.
fn interpolate_in_triangle(
    tess: &Tessellation,
    e: TriId,
    p: Point2,
    nodal: &[Option<[f64; 3]>],
) -> Option<[f64; 3]> {
    if e.is_none() {
        return None;
    }
    let nodes = tess.triangles()[e.index()].nodes;
    let [a, b, c] = nodes.map(|n| tess.nucleus(n));
    let det = (b - a).perp(&(c - a));
    let l1 = (c - b).perp(&(p - b)) / det;
    let l2 = (a - c).perp(&(p - c)) / det;
    let l3 = 1.0 - l1 - l2;
    let [va, vb, vc] = [
        nodal[nodes[0].index()]?,
        nodal[nodes[1].index()]?,
        nodal[nodes[2].index()]?,
    ];
    Some(std::array::from_fn(|m| {
        l1 * va[m] + l2 * vb[m] + l3 * vc[m]
    }))
}

/// The Love–Weber average stress of every cell, $(\sigma_{xx}, \sigma_{yy}, \sigma_{xy})$ (MPa),
/// from the CP forces `forces` (the force `cps[k].cells[0]` receives; `cells[1]` receives its
/// negative) and thickness `t`; boundary segments close the contour of boundary cells.
pub fn cell_average_stresses(
    tess: &Tessellation,
    t: f64,
    cps: &[ContactPoint],
    forces: &[Vector2],
) -> Vec<[f64; 3]> {
    let n = tess.cell_count();
    // Moment tensor M_ab = Σ (x − x_I)_a F_b and resultant of the facet forces, per cell.
    let mut moment = vec![[0.0f64; 4]; n];
    let mut resultant = vec![Vector2::zeros(); n];
    let mut add = |c: CellId, x: Point2, f: Vector2| {
        let r = x - tess.nucleus(c);
        let m = &mut moment[c.index()];
        m[0] += r.x * f.x;
        m[1] += r.x * f.y;
        m[2] += r.y * f.x;
        m[3] += r.y * f.y;
    };
    for (cp, &f) in cps.iter().zip(forces) {
        let [i, j] = cp.cells;
        add(i, cp.x, f);
        add(j, cp.x, -f);
        resultant[i.index()] += f;
        resultant[j.index()] -= f;
    }
    for c in 0..n {
        let cell = CellId(c as u32);
        let segments = tess.boundary_segments(cell);
        let total: f64 = segments.iter().map(|s| (s.b - s.a).norm()).sum();
        if total > 0.0 {
            let b = -resultant[c];
            for s in segments {
                let mid = Point2::from(0.5 * (s.a.coords + s.b.coords));
                add(cell, mid, b * ((s.b - s.a).norm() / total));
            }
        }
    }
    (0..n)
        .map(|c| {
            let v = tess.cell_area(CellId(c as u32)) * t;
            let m = moment[c];
            [m[0] / v, m[3] / v, 0.5 * (m[1] + m[2]) / v]
        })
        .collect()
}

/// The CP values of a cell-average recovery.
fn cell_to_cps(
    tess: &Tessellation,
    cps: &[ContactPoint],
    cell: &[[f64; 3]],
    how: CellToCp,
) -> Vec<Option<[f64; 3]>> {
    match how {
        CellToCp::Mean => cps
            .iter()
            .map(|cp| {
                let [i, j] = cp.cells.map(|c| cell[c.index()]);
                Some(std::array::from_fn(|m| 0.5 * (i[m] + j[m])))
            })
            .collect(),
        CellToCp::LinearFit => {
            let fits: Vec<Option<PatchFit>> = (0..tess.cell_count())
                .into_par_iter()
                .map(|i| {
                    let c = CellId(i as u32);
                    let samples: Vec<Sample> = std::iter::once(c)
                        .chain(tess.cell_neighbours(c))
                        .map(|n| (tess.nucleus(n), cell[n.index()]))
                        .collect();
                    PatchFit::try_new(&samples, tess.nucleus(c), Degree::Linear)
                })
                .collect();
            cps.iter()
                .map(|cp| {
                    let [i, j] = cp.cells.map(|c| {
                        fits[c.index()]
                            .as_ref()
                            .map_or(cell[c.index()], |f| f.at(cp.x))
                    });
                    Some(std::array::from_fn(|m| 0.5 * (i[m] + j[m])))
                })
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rbsm_geometry::{Domain, NucleiParams};

    fn linear_field(p: Point2) -> [f64; 3] {
        [
            1.0 + 2.0 * p.x - 3.0 * p.y,
            -0.5 + 0.25 * p.x + p.y,
            0.7 - p.x + 0.1 * p.y,
        ]
    }

    /// The recovery operator reproduces a linear field sampled exactly, at every nucleus,
    /// boundary nuclei included, for both degrees and every sampling rule.
    #[test]
    fn patch_recovery_reproduces_sampled_linear_fields() {
        let d = Domain::try_rectangle(-10.0, -10.0, 10.0, 10.0).unwrap();
        for seed in [1, 2, 3] {
            let tess = Tessellation::try_random(&d, &NucleiParams::new(2.0, seed)).unwrap();
            for per_tri in [1usize, 3] {
                let samples: Vec<Vec<Sample>> = (0..tess.triangles().len())
                    .map(|e| {
                        let c = centroid(&tess, TriId(e as u32));
                        let n = tess.triangles()[e].nodes.map(|c| tess.nucleus(c));
                        (0..per_tri)
                            .map(|k| {
                                let p = if per_tri == 1 {
                                    c
                                } else {
                                    Point2::from(0.5 * (n[k].coords + n[(k + 1) % 3].coords))
                                };
                                (p, linear_field(p))
                            })
                            .collect()
                    })
                    .collect();
                for (degree, rule) in [
                    (Degree::Linear, BoundaryRule::InteriorNeighbours),
                    (Degree::Quadratic, BoundaryRule::InteriorNeighbours),
                    (Degree::Linear, BoundaryRule::OwnPatch),
                ] {
                    let nodal = nodal_patch_values(&tess, &samples, degree, rule);
                    let mut worst = 0.0f64;
                    for (i, v) in nodal.iter().enumerate() {
                        let exact = linear_field(tess.nucleus(CellId(i as u32)));
                        let v = v.expect("every nucleus is reached");
                        for m in 0..3 {
                            worst = worst.max((v[m] - exact[m]).abs());
                        }
                    }
                    assert!(
                        worst < 1e-9,
                        "seed {seed}, {per_tri} samples, {degree:?}: {worst:e}"
                    );
                }
            }
        }
    }

    #[test]
    fn cell_average_of_uniform_tractions_on_a_lattice() {
        let d = Domain::try_rectangle(-10.0, -10.0, 10.0, 10.0).unwrap();
        let tess = Tessellation::try_lattice(&d, 2.0).unwrap();
        let sigma = [3.0, -1.0, 0.5];
        let t = 2.0;
        let mut cps = Vec::new();
        let mut forces = Vec::new();
        for (f, fc) in tess.facets().iter().enumerate() {
            let g = tess.facet_geometry(FacetId(f as u32));
            let n = g.normal;
            let tr = Vector2::new(
                sigma[0] * n.x + sigma[2] * n.y,
                sigma[2] * n.x + sigma[1] * n.y,
            );
            cps.push(ContactPoint {
                cells: fc.cells,
                x: g.midpoint,
                normal: n,
                length: g.b,
                volume: 0.5 * g.b * g.l,
                facet: FacetId(f as u32),
                half_facet: HalfFacetId::NONE,
                owner_tri: TriId::NONE,
            });
            forces.push(g.b * t * tr);
        }
        let cell = cell_average_stresses(&tess, t, &cps, &forces);
        for (c, s) in cell.iter().enumerate() {
            let corner = tess.cell_tags(CellId(c as u32)).len() > 1;
            let err = (0..3).map(|m| (s[m] - sigma[m]).abs()).fold(0.0, f64::max);
            if corner {
                // A corner's two edges carry different tractions; the uniform spread is off.
                continue;
            }
            assert!(err < 1e-12, "cell {c}: {s:?}");
        }
    }
}
