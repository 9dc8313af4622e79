//! The RBSM (beam-particle kinematics) on the paper's sample 1: 100 mm squares, s = 5 mm, random
//! nuclei with d_min = 0.8 s, plane stress, E0 = 30 000 MPa, ν0 = 0.2, t = 1 mm, all θ free.
//!
//! Uniaxial tension must give the apparent modulus E0 (within 1 %), a mean per-CP Poisson ratio
//! close to ν0 and a CP scatter of σyy of the size the paper reports (its Table 1: std 0.039).
//! The statistics of uniaxial tension and pure shear are printed for comparison with Tables 1–2
//! (`cargo test -p rbsm-solver --test solver rbsm:: -- --nocapture`).

use crate::common::*;

use rbsm_kinematics::{BeamParticle, Component, CpState, Kinematics};
use rbsm_solver::{cp_states, solve};

const SEEDS: [u64; 3] = [1, 2, 3];

/// Mean, std, max, min of one CP quantity, as a table row.
fn row(name: &str, v: &[f64]) -> String {
    let (m, s) = mean_std(v);
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    format!("{name:>10}: mean {m:+.6} std {s:.6} max {max:+.6} min {min:+.6}")
}

/// The normalised stresses σ/σ0 of every CP, by component.
fn normalised(states: &[CpState], sigma0: f64) -> [Vec<f64>; 3] {
    std::array::from_fn(|m| states.iter().map(|s| s.sigma_xy[m] / sigma0).collect())
}

/// Uniaxial tension along y: v = ε0 y on the top and bottom nuclei, u = 0 at the bottom nucleus
/// nearest x = 0, θ free. Returns σ0/(E0 ε0), the CP stresses σ/σ0 and the per-CP ν/ν0.
fn uniaxial(seed: u64) -> (f64, [Vec<f64>; 3], Vec<f64>) {
    let (law, t, k) = (law(), sample1(seed), BeamParticle::default());
    let bcs = uniaxial_bcs(&k, &t);
    let (bottom, top) = (part(&t, "bottom"), part(&t, "top"));
    let sol = solve(&k, &t, &law, &bcs).unwrap();
    let sigma0 = sol.reaction(&top, Component::V) / (100.0 * law.thickness());
    // The two loaded edges carry opposite reactions; the moments of the free θ balance.
    let r_bottom = sol.reaction(&bottom, Component::V) / (100.0 * law.thickness());
    assert!((r_bottom + sigma0).abs() < 1e-9 * sigma0, "seed {seed}");
    let cps = k.contact_points(&t);
    let states = cp_states(&k, &t, &law, &cps, &sol.q);
    let nu = states
        .iter()
        .map(|s| s.nu_uniaxial_y() / law.nu())
        .collect();
    (sigma0 / (law.e() * EPS0), normalised(&states, sigma0), nu)
}

/// Pure shear: u = ε0 x on the left and right nuclei, v = −ε0 y on the top and bottom nuclei.
/// Returns σ0/(2G ε0) with σ0 = R_x/(H t), R_y/(W t σ0), and the CP stresses σ/σ0.
fn pure_shear(seed: u64) -> (f64, f64, [Vec<f64>; 3]) {
    let (law, t, k) = (law(), sample1(seed), BeamParticle::default());
    let bcs = pure_shear_bcs(&k, &t);
    let sol = solve(&k, &t, &law, &bcs).unwrap();
    let sigma0 = sol.reaction(&part(&t, "right"), Component::U) / (100.0 * law.thickness());
    let sigma_y = sol.reaction(&part(&t, "top"), Component::V) / (100.0 * law.thickness());
    let cps = k.contact_points(&t);
    let states = cp_states(&k, &t, &law, &cps, &sol.q);
    (
        sigma0 / (2.0 * law.mu() * EPS0),
        sigma_y / sigma0,
        normalised(&states, sigma0),
    )
}

#[test]
fn uniaxial_tension_reproduces_e_nu_and_the_paper_scatter() {
    for seed in SEEDS {
        let (e_rel, [sxx, syy, sxy], nu) = uniaxial(seed);
        println!(
            "uniaxial, seed {seed}: {} CPs, apparent E/E0 = {e_rel:.6}",
            nu.len()
        );
        for (name, v) in [
            ("nu/nu0", &nu),
            ("sxy/s0", &sxy),
            ("syy/s0", &syy),
            ("sxx/s0", &sxx),
        ] {
            println!("  {}", row(name, v));
        }
        assert!((e_rel - 1.0).abs() < 0.01, "seed {seed}: E/E0 = {e_rel}");
        let (nu_mean, _) = mean_std(&nu);
        assert!(
            (0.95..=1.05).contains(&nu_mean),
            "seed {seed}: mean ν/ν0 = {nu_mean}"
        );
        let (syy_mean, syy_std) = mean_std(&syy);
        assert!(
            (0.02..=0.08).contains(&syy_std),
            "seed {seed}: std σyy/σ0 = {syy_std}"
        );
        // The mean CP stress is the applied one, to the model's small mean bias.
        assert!((syy_mean - 1.0).abs() < 0.02, "seed {seed}: {syy_mean}");
        assert!(mean_std(&sxx).0.abs() < 0.02 && mean_std(&sxy).0.abs() < 0.02);
    }
}

#[test]
fn pure_shear_statistics() {
    for seed in SEEDS {
        let (g_rel, ry, [sxx, syy, sxy]) = pure_shear(seed);
        println!(
            "pure shear, seed {seed}: {} CPs, σ0/(2G ε0) = {g_rel:.6}, R_y/(W t σ0) = {ry:.6}",
            sxx.len()
        );
        for (name, v) in [("sxy/s0", &sxy), ("syy/s0", &syy), ("sxx/s0", &sxx)] {
            println!("  {}", row(name, v));
        }
        assert!((g_rel - 1.0).abs() < 0.01, "seed {seed}: {g_rel}");
        assert!((ry + 1.0).abs() < 0.01, "seed {seed}: {ry}");
        let (m_xx, s_xx) = mean_std(&sxx);
        let (m_yy, s_yy) = mean_std(&syy);
        assert!((m_xx - 1.0).abs() < 0.02 && (m_yy + 1.0).abs() < 0.02);
        // Measured on seeds 1–15: std σxx 0.080–0.103, σyy 0.079–0.107, σxy 0.049–0.054 (the
        // paper's Table 2: 0.078, 0.077, 0.033).
        let s_xy = mean_std(&sxy).1;
        assert!(
            (0.06..=0.12).contains(&s_xx) && (0.06..=0.12).contains(&s_yy),
            "seed {seed}: std σxx {s_xx}, σyy {s_yy}"
        );
        assert!((0.03..=0.07).contains(&s_xy), "seed {seed}: std σxy {s_xy}");
    }
}
