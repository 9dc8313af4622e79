//! The 4-node element kinematics (`fe-quad4`) end to end: its stiffness is non-symmetric, so
//! the solver factorizes it with the sparse LU. On the paper's sample 1 (100 mm square,
//! s = 5 mm, random nuclei) the patch tests must be exact at every CP; on a plate with a hole the
//! error near the hole is measured against Kirsch's solution, next to the FE-RBSM and the RBSM
//! (`cargo test -p rbsm-solver --test solver fe_quad4:: -- --nocapture` prints it).

use crate::common::*;

use rbsm_geometry::{Domain, NucleiParams, Point2, Tessellation};
use rbsm_kinematics::fe_quad4::cp_operator;
use rbsm_kinematics::{BeamParticle, Component, FeCst, FeQuad4, Kinematics, Symmetry};
use rbsm_material::ElasticLaw;
use rbsm_solver::{BoundaryConditions, cp_states};

#[test]
fn uniaxial_tension_is_exact_at_every_contact_point() {
    for seed in [1, 2, 3] {
        let t = sample1(seed);
        assert!(FeQuad4.contact_points(&t).len() > 2000);
        let sol = solve_checked(
            &FeQuad4,
            &t,
            &uniaxial_bcs(&FeQuad4, &t),
            Symmetry::NonSymmetric,
        );
        let worst = uniaxial_patch_error(&FeQuad4, &t, &law(), &sol);
        println!(
            "seed {seed}: worst CP error {worst:.3e} (residual {:.1e})",
            sol.residual
        );
        assert!(worst < 1e-9, "seed {seed}: worst CP error {worst:.3e}");
    }
}

#[test]
fn pure_shear_is_exact_at_every_contact_point() {
    for seed in [1, 2, 3] {
        let t = sample1(seed);
        let sol = solve_checked(
            &FeQuad4,
            &t,
            &pure_shear_bcs(&FeQuad4, &t),
            Symmetry::NonSymmetric,
        );
        let worst = pure_shear_patch_error(&FeQuad4, &t, &law(), &sol);
        println!("seed {seed}: worst CP error {worst:.3e}");
        assert!(worst < 1e-9, "seed {seed}: worst CP error {worst:.3e}");
    }
}

/// The near-hole errors of one solution, over all CPs within 2 mm of the hole and split by
/// whether `fe-quad4` uses its Q4 element there.
struct NearHole {
    all: ([f64; 3], usize),
    q4: ([f64; 3], usize),
    fallback: ([f64; 3], usize),
}

fn near_hole_errors(k: &dyn Kinematics, t: &Tessellation, law: &ElasticLaw) -> NearHole {
    let [all, q4, fallback] = near_hole_rms(k, t, law, |cp| {
        if !cp.half_facet.is_none() && cp_operator(t, cp.half_facet).rule.is_q4() {
            1
        } else {
            2
        }
    });
    NearHole { all, q4, fallback }
}

#[test]
fn plate_with_hole_near_hole_error_is_measured_and_below_the_fe_rbsm() {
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
        let t = holed_plate(3.0, seed);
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
    // What docs/src/kinematics/fe-quad4.md says of these meshes: the Q4 element lowers the
    // FE-RBSM's σxx error near the hole, by at least 10 % (measured, mean of the three seeds:
    // 0.268 against 0.348, 23 %), but not to the RBSM's (0.208).
    let [fe_rbsm, rbsm, quad4] = mean;
    assert!(
        quad4[0] <= 0.9 * fe_rbsm[0],
        "fe-quad4 σxx {:.3} against fe-rbsm {:.3}",
        quad4[0],
        fe_rbsm[0]
    );
    assert!(
        quad4[0] > rbsm[0],
        "fe-quad4 σxx {:.3} against rbsm {:.3}",
        quad4[0],
        rbsm[0]
    );
}

/// The size the model is meant for: uniaxial tension on a 316 mm square with s = 1 mm (about
/// 10^5 cells) through the LU path, with the solver's phase timings. Slow: run it with
/// `cargo test --release -p rbsm-solver --test solver fe_quad4:: -- --ignored --nocapture`.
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
    let sol = solve_checked(&k, &t, &bcs, Symmetry::NonSymmetric);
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
