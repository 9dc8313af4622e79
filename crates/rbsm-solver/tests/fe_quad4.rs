//! The 4-node element kinematics (`fe-quad4`) end to end: its stiffness is non-symmetric, so
//! the solver factorizes it with the sparse LU. On the paper's sample 1 (100 mm square,
//! s = 5 mm, random nuclei) the patch tests must be exact at every CP; on a plate with a hole the
//! error near the hole is measured against Kirsch's solution, next to the FE-RBSM and the RBSM
//! (`cargo test -p rbsm-solver --test fe_quad4 -- --nocapture` prints it).

mod common;
use common::*;

use rbsm_analytic::{Kirsch, KirschLoad};
use rbsm_geometry::{Domain, Hole, NucleiParams, Outline, Point2, Tessellation};
use rbsm_kinematics::fe_quad4::cp_operator;
use rbsm_kinematics::{BeamParticle, Component, FeCst, FeQuad4, Kinematics, Symmetry};
use rbsm_material::ElasticLaw;
use rbsm_solver::{BoundaryConditions, FillOrdering, LinearSolver, Solution, cp_states};

/// Solves through a [`LinearSolver`] and checks that it took the LU path (no Cholesky factor).
fn solve_lu<K: Kinematics>(k: &K, t: &Tessellation, bcs: &BoundaryConditions) -> Solution {
    let solver = LinearSolver::try_new(k, t, bcs, FillOrdering::default()).unwrap();
    assert_eq!(k.symmetry(), Symmetry::NonSymmetric);
    assert!(
        solver.factor_len().is_none(),
        "a non-symmetric model is solved by LU"
    );
    solver.solve(k, t, &law(), bcs).unwrap()
}

#[test]
fn uniaxial_tension_is_exact_at_every_contact_point() {
    let law = law();
    for seed in [1, 2, 3] {
        let t = sample1(seed);
        let k = FeQuad4;
        // v = ε0 y on the top and bottom nuclei, u = 0 at the bottom nucleus nearest x = 0.
        let bcs = uniaxial_bcs(&k, &t);
        let (bottom, top) = (part(&t, "bottom"), part(&t, "top"));
        let sol = solve_lu(&k, &t, &bcs);
        let sigma0 = sol.reaction(&top, Component::V) / (100.0 * law.thickness());
        let r_bottom = sol.reaction(&bottom, Component::V) / (100.0 * law.thickness());
        assert!((r_bottom + sigma0).abs() < 1e-9 * sigma0);
        assert!((sigma0 / (law.e() * EPS0) - 1.0).abs() < 1e-9);
        let cps = k.contact_points(&t);
        assert!(cps.len() > 2000);
        let mut worst = 0.0f64;
        for st in cp_states(&k, &t, &law, &cps, &sol.q) {
            let s = st.sigma_xy.map(|v| v / sigma0);
            worst = worst
                .max(s[0].abs())
                .max((s[1] - 1.0).abs())
                .max(s[2].abs())
                .max((st.nu_uniaxial_y() / law.nu() - 1.0).abs());
        }
        println!(
            "seed {seed}: worst CP error {worst:.3e} (residual {:.1e})",
            sol.residual
        );
        assert!(worst < 1e-9, "seed {seed}: worst CP error {worst:.3e}");
    }
}

#[test]
fn pure_shear_is_exact_at_every_contact_point() {
    let law = law();
    for seed in [1, 2, 3] {
        let t = sample1(seed);
        let k = FeQuad4;
        let bcs = pure_shear_bcs(&k, &t);
        let sol = solve_lu(&k, &t, &bcs);
        let sigma0 = sol.reaction(&part(&t, "right"), Component::U) / 100.0;
        let sigma_y = sol.reaction(&part(&t, "top"), Component::V) / 100.0;
        assert!((sigma_y / sigma0 + 1.0).abs() < 1e-9);
        assert!((sigma0 / (2.0 * law.mu() * EPS0) - 1.0).abs() < 1e-9);
        let cps = k.contact_points(&t);
        let mut worst = 0.0f64;
        for st in cp_states(&k, &t, &law, &cps, &sol.q) {
            let s = st.sigma_xy.map(|v| v / sigma0);
            worst = worst
                .max((s[0] - 1.0).abs())
                .max((s[1] + 1.0).abs())
                .max(s[2].abs());
        }
        println!("seed {seed}: worst CP error {worst:.3e}");
        assert!(worst < 1e-9, "seed {seed}: worst CP error {worst:.3e}");
    }
}

/// The plate with a hole: a 100 mm square with a central hole r0 = 5 mm, s = 3 mm.
fn holed_plate(seed: u64) -> Tessellation {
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
    Tessellation::try_random(&d, &NucleiParams::new(3.0, seed)).unwrap()
}

const R0: f64 = 5.0;

/// The near-hole errors of one solution: the root-mean-square of (σ - σ_Kirsch)/σ0 per component
/// over the CPs within 2 mm of the hole (all of them, and split by whether `fe-quad4` uses its
/// Q4 element there), with their counts.
struct NearHole {
    all: ([f64; 3], usize),
    q4: ([f64; 3], usize),
    fallback: ([f64; 3], usize),
}

fn rms(acc: ([f64; 3], usize)) -> ([f64; 3], usize) {
    (acc.0.map(|s| (s / acc.1.max(1) as f64).sqrt()), acc.1)
}

/// Uniaxial tension along x (u = ε0 x on the lateral edges, v free, v = 0 at the left-edge
/// nucleus nearest y = 0), σ0 = R/(H t) from the reaction on the right edge, compared with
/// Kirsch at each CP (radius clamped to r0).
fn near_hole_errors(k: &dyn Kinematics, t: &Tessellation, law: &ElasticLaw) -> NearHole {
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
        let q4 = !cp.half_facet.is_none() && cp_operator(t, cp.half_facet).rule.is_q4();
        for slot in [0, if q4 { 1 } else { 2 }] {
            for m in 0..3 {
                acc[slot].0[m] += ((st.sigma_xy[m] - exact[m]) / sigma0).powi(2);
            }
            acc[slot].1 += 1;
        }
    }
    NearHole {
        all: rms(acc[0]),
        q4: rms(acc[1]),
        fallback: rms(acc[2]),
    }
}

#[test]
fn plate_with_hole_near_hole_error_is_measured() {
    let law = law();
    let models: [(&str, &dyn Kinematics); 3] = [
        ("fe-rbsm", &FeCst),
        ("rbsm", &BeamParticle::default()),
        ("fe-quad4", &FeQuad4),
    ];
    let fmt = |(e, n): ([f64; 3], usize)| {
        format!(
            "{n:3} CPs: σxx {:.3}, σyy {:.3}, σxy {:.3}",
            e[0], e[1], e[2]
        )
    };
    println!(
        "plate with hole (100 mm, r0 = 5 mm, s = 3 mm), uniaxial x: rms error / σ0 of the CPs \
         within 2 mm of the hole"
    );
    let seeds = [1, 2, 3];
    let mut mean = [[0.0; 3]; 3];
    for seed in seeds {
        let t = holed_plate(seed);
        for (m, (name, k)) in models.iter().enumerate() {
            let e = near_hole_errors(*k, &t, &law);
            println!(
                "seed {seed}, {} cells, {name:>8}: {}",
                t.cell_count(),
                fmt(e.all)
            );
            if m != 1 {
                // Split by the CPs where fe-quad4 uses the Q4 element and where it falls back
                // (the hole's chords are boundary edges).
                println!(
                    "{:>29}  Q4 CPs {} | CST-fallback CPs {}",
                    "",
                    fmt(e.q4),
                    fmt(e.fallback)
                );
            }
            assert!(
                e.all.0.iter().all(|v| v.is_finite() && *v < 1.0),
                "{name}: {:?}",
                e.all
            );
            for c in 0..3 {
                mean[m][c] += e.all.0[c] / seeds.len() as f64;
            }
        }
    }
    for (m, (name, _)) in models.iter().enumerate() {
        println!(
            "mean of {} seeds, {name:>8}: σxx {:.3}, σyy {:.3}, σxy {:.3}",
            seeds.len(),
            mean[m][0],
            mean[m][1],
            mean[m][2]
        );
    }
}

/// The size the model is meant for: uniaxial tension on a 316 mm square with s = 1 mm (about
/// 10^5 cells) through the LU path, with the solver's phase timings. Slow: run it with
/// `cargo test --release -p rbsm-solver --test fe_quad4 -- --ignored --nocapture`.
#[test]
#[ignore = "10^5 cells: a timing, not a check"]
fn hundred_thousand_cells_solve_by_lu() {
    let law = law();
    let t0 = std::time::Instant::now();
    let d = Domain::try_rectangle(-158.0, -158.0, 158.0, 158.0).unwrap();
    let t = Tessellation::try_random(&d, &NucleiParams::new(1.0, 1)).unwrap();
    let t_mesh = t0.elapsed().as_secs_f64();
    let k = FeQuad4;
    let mut bcs = BoundaryConditions::new(&k, &t);
    let g = [[0.0, 0.0], [0.0, EPS0]];
    let (bottom, top) = (part(&t, "bottom"), part(&t, "top"));
    bcs.fix_affine(&t, &bottom, Component::V, [0.0; 2], g)
        .unwrap();
    bcs.fix_affine(&t, &top, Component::V, [0.0; 2], g).unwrap();
    let c = t
        .nearest_cell(Point2::new(0.0, -158.0), Some(&bottom))
        .unwrap();
    bcs.fix(&[c], Component::U, 0.0).unwrap();
    let sol = solve_lu(&k, &t, &bcs);
    let cps = k.contact_points(&t);
    let sigma0 = sol.reaction(&top, Component::V) / (316.0 * law.thickness());
    let worst = cp_states(&k, &t, &law, &cps, &sol.q)
        .iter()
        .map(|st| {
            (st.sigma_xy[1] / sigma0 - 1.0)
                .abs()
                .max((st.sigma_xy[0] / sigma0).abs())
        })
        .fold(0.0, f64::max);
    println!(
        "{} cells, {} CPs: mesh {t_mesh:.2} s, solver {:?}, residual {:.1e}, worst CP error {worst:.1e}",
        t.cell_count(),
        cps.len(),
        sol.timings,
        sol.residual
    );
    assert!(worst < 1e-8, "{worst:e}");
}
