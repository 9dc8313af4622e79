//! Shared set-up of the solver's integration tests: the paper's sample 1 (100 mm square,
//! s = 5 mm, d_min = 0.8 s, random G-B nuclei) and its two load cases; a 100 mm plate with a
//! hole under uniaxial tension and its near-hole error against Kirsch.
#![allow(dead_code)]

use rbsm_analytic::{Kirsch, KirschLoad};
use rbsm_geometry::{CellId, Domain, Hole, NucleiParams, Outline, Point2, Tessellation};
use rbsm_kinematics::{Component, ContactPoint, Kinematics, Symmetry};
use rbsm_material::ElasticLaw;
use rbsm_solver::{BoundaryConditions, FillOrdering, LinearSolver, Solution, cp_states};

/// The imposed strain.
pub const EPS0: f64 = 1e-4;

/// Sample 1 with the given seed.
pub fn sample1(seed: u64) -> Tessellation {
    let d = Domain::try_rectangle(-50.0, -50.0, 50.0, 50.0).unwrap();
    Tessellation::try_random(&d, &NucleiParams::new(5.0, seed)).unwrap()
}

/// The cells of a tagged boundary part.
pub fn part(t: &Tessellation, name: &str) -> Vec<CellId> {
    t.cells_on_part(t.part_id(name).unwrap())
}

/// E0 = 30 000 MPa, ν0 = 0.2, plane stress, t = 1 mm.
pub fn law() -> ElasticLaw {
    ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap()
}

/// Uniaxial tension along y: v = ε0 y on the top and bottom nuclei, u = 0 at the bottom nucleus
/// nearest x = 0 (σ0 = R/(W t) from the reaction on the top edge).
pub fn uniaxial_bcs<K: Kinematics + ?Sized>(k: &K, t: &Tessellation) -> BoundaryConditions {
    let mut bcs = BoundaryConditions::new(k, t);
    let g = [[0.0, 0.0], [0.0, EPS0]];
    let bottom = part(t, "bottom");
    bcs.fix_affine(t, &bottom, Component::V, [0.0; 2], g)
        .unwrap();
    bcs.fix_affine(t, &part(t, "top"), Component::V, [0.0; 2], g)
        .unwrap();
    let c = t
        .nearest_cell(Point2::new(0.0, -50.0), Some(&bottom))
        .unwrap();
    bcs.fix(&[c], Component::U, 0.0).unwrap();
    bcs
}

/// "Pure shear": u = ε0 x on the lateral nuclei, v = −ε0 y on the top and bottom ones.
pub fn pure_shear_bcs<K: Kinematics + ?Sized>(k: &K, t: &Tessellation) -> BoundaryConditions {
    let mut bcs = BoundaryConditions::new(k, t);
    let g = [[EPS0, 0.0], [0.0, -EPS0]];
    for side in ["left", "right"] {
        bcs.fix_affine(t, &part(t, side), Component::U, [0.0; 2], g)
            .unwrap();
    }
    for side in ["bottom", "top"] {
        bcs.fix_affine(t, &part(t, side), Component::V, [0.0; 2], g)
            .unwrap();
    }
    bcs
}

/// Mean and population standard deviation.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (
        m,
        (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n).sqrt(),
    )
}

/// Radius of the hole of [`holed_plate`] (mm).
pub const R0: f64 = 5.0;

/// A plate with a hole: a 100 mm square with a central hole r0 = 5 mm, mean cell size `s`.
pub fn holed_plate(s: f64, seed: u64) -> Tessellation {
    let d = Domain::try_new(
        Outline::Rectangle {
            min: Point2::new(-50.0, -50.0),
            max: Point2::new(50.0, 50.0),
        },
        vec![Hole::Circle {
            centre: Point2::origin(),
            radius: R0,
        }],
    )
    .unwrap();
    Tessellation::try_random(&d, &NucleiParams::new(s, seed)).unwrap()
}

/// Uniaxial tension along x on [`holed_plate`] (u = ε0 x on the lateral edges, v free, v = 0 at
/// the left-edge nucleus nearest y = 0), σ0 = R/(H t) from the reaction on the right edge,
/// compared with Kirsch at each CP within 2 mm of the hole (radius clamped to r0): the
/// root-mean-square of (σ − σ_Kirsch)/σ0 per component and the CP count, over all of them
/// (slot 0) and over each class `classify` (returning 1 or 2) puts them in.
pub fn near_hole_rms(
    k: &dyn Kinematics,
    t: &Tessellation,
    law: &ElasticLaw,
    classify: impl Fn(&ContactPoint) -> usize,
) -> [([f64; 3], usize); 3] {
    const SIDE: f64 = 100.0;
    let mut bcs = BoundaryConditions::new(k, t);
    let g = [[EPS0, 0.0], [0.0, 0.0]];
    let (left, right) = (part(t, "left"), part(t, "right"));
    bcs.fix_affine(t, &left, Component::U, [0.0; 2], g).unwrap();
    bcs.fix_affine(t, &right, Component::U, [0.0; 2], g)
        .unwrap();
    let anchor = t
        .nearest_cell(Point2::new(-0.5 * SIDE, 0.0), Some(&left))
        .unwrap();
    bcs.fix(&[anchor], Component::V, 0.0).unwrap();
    let sol = rbsm_solver::solve(k, t, law, &bcs).unwrap();
    let sigma0 = sol.reaction(&right, Component::U) / (SIDE * law.thickness());
    let kirsch = Kirsch::try_new(R0, sigma0, KirschLoad::UniaxialX).unwrap();
    let cps = k.contact_points(t);
    let states = cp_states(k, t, law, &cps, &sol.q);
    let mut acc = [([0.0; 3], 0usize); 3];
    for (cp, st) in cps.iter().zip(&states) {
        if cp.x.coords.norm() - R0 > 2.0 {
            continue;
        }
        let exact = kirsch.stress_clamped(cp.x.x, cp.x.y);
        let exact = [exact.xx, exact.yy, exact.xy];
        for slot in [0, classify(cp)] {
            for m in 0..3 {
                acc[slot].0[m] += ((st.sigma_xy[m] - exact[m]) / sigma0).powi(2);
            }
            acc[slot].1 += 1;
        }
    }
    acc.map(|(e, n)| (e.map(|s| (s / n.max(1) as f64).sqrt()), n))
}

/// The worst error over every CP of a uniaxial-tension solution of sample 1 ([`uniaxial_bcs`]):
/// of σ/σ0 against (0, 1, 0) and of ν_CP/ν against 1, with σ0 from the top reaction (checked:
/// equal and opposite at the bottom, and E ε0).
pub fn uniaxial_patch_error<K: Kinematics + ?Sized>(
    k: &K,
    t: &Tessellation,
    law: &ElasticLaw,
    sol: &Solution,
) -> f64 {
    let sigma0 = sol.reaction(&part(t, "top"), Component::V) / (100.0 * law.thickness());
    let r_bottom = sol.reaction(&part(t, "bottom"), Component::V) / (100.0 * law.thickness());
    assert!((r_bottom + sigma0).abs() < 1e-9 * sigma0);
    assert!((sigma0 / (law.e() * EPS0) - 1.0).abs() < 1e-9);
    worst_uniform_error(k, t, law, &sol.q, sigma0, [0.0, 1.0, 0.0], true)
}

/// The worst error over every CP of a pure-shear solution of sample 1 ([`pure_shear_bcs`]): of
/// σ/σ0 against (1, −1, 0), with σ0 from the right reaction (checked: the top one is −σ0, and
/// 2μ ε0).
pub fn pure_shear_patch_error<K: Kinematics + ?Sized>(
    k: &K,
    t: &Tessellation,
    law: &ElasticLaw,
    sol: &Solution,
) -> f64 {
    let sigma0 = sol.reaction(&part(t, "right"), Component::U) / (100.0 * law.thickness());
    let sigma_y = sol.reaction(&part(t, "top"), Component::V) / (100.0 * law.thickness());
    assert!((sigma_y / sigma0 + 1.0).abs() < 1e-9);
    assert!((sigma0 / (2.0 * law.mu() * EPS0) - 1.0).abs() < 1e-9);
    worst_uniform_error(k, t, law, &sol.q, sigma0, [1.0, -1.0, 0.0], false)
}

/// The worst error over every CP of a solution against a uniform stress: of σ/σ0 against
/// `expected` (σxx, σyy, σxy over σ0) and, if `nu_check`, of ν_CP/ν against 1 (uniaxial along y).
pub fn worst_uniform_error<K: Kinematics + ?Sized>(
    k: &K,
    t: &Tessellation,
    law: &ElasticLaw,
    q: &[f64],
    sigma0: f64,
    expected: [f64; 3],
    nu_check: bool,
) -> f64 {
    let cps = k.contact_points(t);
    let mut worst = 0.0f64;
    for st in cp_states(k, t, law, &cps, q) {
        for m in 0..3 {
            worst = worst.max((st.sigma_xy[m] / sigma0 - expected[m]).abs());
        }
        if nu_check {
            worst = worst.max((st.nu_uniaxial_y() / law.nu() - 1.0).abs());
        }
    }
    worst
}

/// Solves through a [`LinearSolver`] and checks the factorization it took: Cholesky (a factor
/// length) for a symmetric kinematics, LU (none) otherwise, and that `k` declares `symmetry`.
pub fn solve_checked<K: Kinematics>(
    k: &K,
    t: &Tessellation,
    bcs: &BoundaryConditions,
    symmetry: Symmetry,
) -> Solution {
    assert_eq!(k.symmetry(), symmetry);
    let solver = LinearSolver::try_new(k, t, bcs, FillOrdering::default()).unwrap();
    assert_eq!(
        solver.factor_len().is_some(),
        symmetry == Symmetry::Symmetric,
        "a symmetric model is solved by Cholesky, a non-symmetric one by LU"
    );
    solver.solve(k, t, &law(), bcs).unwrap()
}
