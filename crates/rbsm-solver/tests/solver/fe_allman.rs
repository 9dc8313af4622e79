//! Allman's triangle with rotational DOFs (`fe-allman`) end to end: its stiffness is symmetric,
//! so the solver takes the Cholesky path; on the paper's sample 1 the patch tests are exact at
//! every CP; on a 100 mm plate with a hole (r0 = 5 mm) the error near the hole is measured
//! against Kirsch's solution next to the FE-RBSM and the RBSM at s = 3 and 1.5 mm, and with the
//! drilling penalty varied over six orders of magnitude
//! (`cargo test -p rbsm-solver --test solver fe_allman:: -- --nocapture` prints it).

use crate::common::*;

use rbsm_kinematics::{BeamParticle, Component, FeAllman, FeCst, Kinematics, Symmetry};

#[test]
fn patch_tests_are_exact_at_every_contact_point() {
    let k = FeAllman::default();
    for seed in [1, 2, 3] {
        let t = sample1(seed);
        let sol = solve_checked(&k, &t, &uniaxial_bcs(&k, &t), Symmetry::Symmetric);
        let uniaxial = uniaxial_patch_error(&k, &t, &law(), &sol);
        let sol = solve_checked(&k, &t, &pure_shear_bcs(&k, &t), Symmetry::Symmetric);
        let shear = pure_shear_patch_error(&k, &t, &law(), &sol);
        println!("seed {seed}: worst CP error, uniaxial {uniaxial:.2e}, pure shear {shear:.2e}");
        assert!(uniaxial < 1e-9 && shear < 1e-9, "seed {seed}");
    }
}

#[test]
fn near_hole_error_is_measured_against_the_fe_rbsm_and_the_rbsm() {
    let law = law();
    let allman = FeAllman::default();
    let models: [(&str, &dyn Kinematics); 3] = [
        ("fe-rbsm", &FeCst),
        ("rbsm", &BeamParticle::default()),
        ("fe-allman", &allman),
    ];
    println!("rms error / σ0 of the CPs within 2 mm of the hole, uniaxial tension along x:");
    let seeds = [1, 2, 3];
    let mut mean = [[[0.0; 3]; 3]; 2];
    for (level, s) in [3.0, 1.5].into_iter().enumerate() {
        for seed in seeds {
            let t = holed_plate(s, seed);
            for (m, (name, k)) in models.iter().enumerate() {
                let [(e, n), ..] = near_hole_rms(*k, &t, &law, |_| 1);
                println!(
                    "s = {s} mm, seed {seed}, {} cells, {name:>9}: {n:3} CPs, σxx {:.3}, σyy {:.3}, σxy {:.3}",
                    t.cell_count(),
                    e[0],
                    e[1],
                    e[2]
                );
                assert!(e.iter().all(|v| v.is_finite()), "{name}: {e:?}");
                for c in 0..3 {
                    mean[level][m][c] += e[c] / seeds.len() as f64;
                }
            }
        }
    }
    for (level, s) in [3.0, 1.5].into_iter().enumerate() {
        for (m, (name, _)) in models.iter().enumerate() {
            let e = mean[level][m];
            println!(
                "s = {s} mm, mean of {} seeds, {name:>9}: σxx {:.3}, σyy {:.3}, σxy {:.3}",
                seeds.len(),
                e[0],
                e[1],
                e[2]
            );
        }
    }
    // What the measurements show (and what a regression would break): the linear strain of
    // Allman's triangle lowers the FE-RBSM's error in every component at both sizes, and both
    // FE kinematics converge with the cell size.
    for level in 0..2 {
        for c in 0..3 {
            assert!(
                mean[level][2][c] < mean[level][0][c],
                "s level {level}, component {c}"
            );
        }
    }
    for m in [0, 2] {
        for c in 0..3 {
            assert!(mean[1][m][c] < mean[0][m][c], "model {m}, component {c}");
        }
    }
}

#[test]
fn drilling_penalty_sensitivity_is_measured() {
    let (law, t) = (law(), holed_plate(3.0, 1));
    let mut rows = Vec::new();
    for beta in [1e-4, 1e-2, 1.0, 1e2] {
        let [(e, _), ..] = near_hole_rms(
            &FeAllman {
                drill_factor: beta,
                ..FeAllman::default()
            },
            &t,
            &law,
            |_| 1,
        );
        println!(
            "drill_factor {beta:.0e}: near-hole rms σxx {:.3}, σyy {:.3}, σxy {:.3}",
            e[0], e[1], e[2]
        );
        rows.push(e);
    }
    // Below the default the answer barely moves (the penalty only has to remove one mode); a
    // penalty far above μ stiffens the element towards the CST.
    for c in 0..3 {
        assert!(
            (rows[0][c] - rows[2][c]).abs() < 0.05,
            "component {c}: {rows:?}"
        );
        assert!(rows[3][c] > rows[2][c], "component {c}: {rows:?}");
    }
}

/// Why the boundary edges stay straight: with Allman's correction on them too, a displacement
/// prescribed at the boundary nuclei with the rotations free (as in every load case here) does
/// not prescribe it along the edges, and the loaded cells' rotations take up the edge moments of
/// the uneven boundary spacing. Measured on sample 1 (seed 1).
#[test]
fn bent_boundary_edges_fail_the_patch_tests_with_free_rotations() {
    let t = sample1(1);
    let mut worst = [0.0; 2];
    for (m, bend_boundary) in [false, true].into_iter().enumerate() {
        let k = FeAllman {
            bend_boundary,
            ..FeAllman::default()
        };
        let law = law();
        let sol = rbsm_solver::solve(&k, &t, &law, &uniaxial_bcs(&k, &t)).unwrap();
        let sigma0 = sol.reaction(&part(&t, "top"), Component::V) / 100.0;
        let uni = worst_uniform_error(&k, &t, &law, &sol.q, sigma0, [0.0, 1.0, 0.0], false);
        let sol = rbsm_solver::solve(&k, &t, &law, &pure_shear_bcs(&k, &t)).unwrap();
        let sigma0 = sol.reaction(&part(&t, "right"), Component::U) / 100.0;
        let shear = worst_uniform_error(&k, &t, &law, &sol.q, sigma0, [1.0, -1.0, 0.0], false);
        println!(
            "bend_boundary = {bend_boundary}: worst CP error / σ0, uniaxial {uni:.3e}, pure shear {shear:.3e}"
        );
        worst[m] = uni.max(shear);
    }
    assert!(worst[0] < 1e-9, "{worst:?}");
    assert!(worst[1] > 0.05, "{worst:?}");
}
