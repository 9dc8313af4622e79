//! The rigid-body-spring network (`spring-network`) on the paper's sample 1: 100 mm squares,
//! s = 5 mm, random nuclei with d_min = 0.8 s, plane stress, t = 1 mm, all θ free, uniaxial
//! tension along y (v = ε0 y on the top and bottom nuclei, u = 0 at the bottom nucleus at x = 0).
//!
//! The apparent modulus is E = σ0/ε0 with σ0 the top reaction over the width; the apparent
//! Poisson ratio is ν = −ε_xx/ε0 with ε_xx the change of the mean u of the right and left edge
//! nuclei over the width. For α in {1, 0.5, 0.25} and three seeds: E at or below the affine
//! estimate 2E_n(1+α)/(3+α) and within 20 % of it, ν above the affine estimate (1−α)/(3+α) for
//! α < 1. The table is printed (`cargo test -p rbsm-solver --test solver spring_network:: -- --nocapture`).

use crate::common::*;

use rbsm_geometry::CellId;
use rbsm_kinematics::spring_network::{ALPHA_MIN, affine_constants};
use rbsm_kinematics::{Component, Kinematics, SpringNetwork};
use rbsm_material::ElasticLaw;
use rbsm_solver::{cp_states, solve};

const SEEDS: [u64; 3] = [1, 2, 3];

/// Apparent E (MPa), apparent ν and the std of the CP σyy/σ0 under uniaxial tension.
fn uniaxial(k: &SpringNetwork, law: &ElasticLaw, seed: u64) -> (f64, f64, f64) {
    let t = sample1(seed);
    let bcs = uniaxial_bcs(k, &t);
    let (bottom, top) = (part(&t, "bottom"), part(&t, "top"));
    let sol = solve(k, &t, law, &bcs).unwrap();
    let sigma0 = sol.reaction(&top, Component::V) / (100.0 * law.thickness());
    let r_bottom = sol.reaction(&bottom, Component::V) / (100.0 * law.thickness());
    assert!((r_bottom + sigma0).abs() < 1e-9 * sigma0, "seed {seed}");
    let mean = |cells: &[CellId], f: &dyn Fn(CellId) -> f64| {
        cells.iter().map(|&c| f(c)).sum::<f64>() / cells.len() as f64
    };
    let (left, right) = (part(&t, "left"), part(&t, "right"));
    let du = mean(&right, &|c| sol.value(c, Component::U))
        - mean(&left, &|c| sol.value(c, Component::U));
    let dx = mean(&right, &|c| t.nucleus(c).x) - mean(&left, &|c| t.nucleus(c).x);
    let cps = k.contact_points(&t);
    let syy: Vec<f64> = cp_states(k, &t, law, &cps, &sol.q)
        .iter()
        .map(|s| s.sigma_xy[1] / sigma0)
        .collect();
    (sigma0 / EPS0, -(du / dx) / EPS0, mean_std(&syy).1)
}

#[test]
fn apparent_constants_against_the_affine_estimate() {
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    println!("| α | seed | E/E_n | affine E/E_n | ν | affine ν | std σyy/σ0 |");
    println!("|---|---|---|---|---|---|---|");
    for alpha in [1.0, 0.5, 0.25] {
        let k = SpringNetwork::with_alpha(alpha);
        let e_n = k.normal_modulus(&law);
        let (e_aff, nu_aff) = affine_constants(e_n, alpha);
        for seed in SEEDS {
            let (e, nu, s_yy) = uniaxial(&k, &law, seed);
            let (e_rel, aff_rel) = (e / e_n, e_aff / e_n);
            println!(
                "| {alpha} | {seed} | {e_rel:.4} | {aff_rel:.4} | {nu:.4} | {nu_aff:.4} | {s_yy:.4} |"
            );
            assert!(
                e <= e_aff,
                "α = {alpha}, seed {seed}: E/E_aff = {}",
                e / e_aff
            );
            assert!(
                e >= 0.8 * e_aff,
                "α = {alpha}, seed {seed}: E/E_aff = {}",
                e / e_aff
            );
            if alpha < 1.0 {
                assert!(nu > nu_aff, "α = {alpha}, seed {seed}: ν = {nu}");
            } else {
                // α = 1: the affine field is in equilibrium in the interior; only the boundary
                // cells relax, and the CP stresses are almost uniform.
                assert!(
                    nu.abs() < 0.01 && e >= 0.98 * e_aff,
                    "seed {seed}: {e_rel}, {nu}"
                );
            }
        }
    }
}

#[test]
fn the_bound_holds_beyond_the_tabulated_alphas() {
    // Informational rows for docs/src/kinematics/spring-network.md: the smallest α (the affine ν is 0.3328) and an
    // auxetic network (α = 2, affine ν = −0.2).
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    for alpha in [ALPHA_MIN, 2.0] {
        let k = SpringNetwork::with_alpha(alpha);
        let e_n = k.normal_modulus(&law);
        let (e_aff, nu_aff) = affine_constants(e_n, alpha);
        for seed in SEEDS {
            let (e, nu, s_yy) = uniaxial(&k, &law, seed);
            println!(
                "| {alpha} | {seed} | {:.4} | {:.4} | {nu:.4} | {nu_aff:.4} | {s_yy:.4} |",
                e / e_n,
                e_aff / e_n
            );
            assert!(e <= e_aff && nu > nu_aff, "α = {alpha}, seed {seed}");
        }
    }
}

#[test]
fn calibrated_from_the_law_it_misses_the_law() {
    // The default α = (1 − 3ν)/(1 + ν) and E_n = E/(1 − ν) make the affine estimate the law's
    // (E, ν); the relaxed network is softer and more contractile than the law.
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    let k = SpringNetwork::default();
    for seed in SEEDS {
        let (e, nu, s_yy) = uniaxial(&k, &law, seed);
        println!(
            "default (α = 1/3), ν0 = 0.2, seed {seed}: E/E0 = {:.4}, ν/ν0 = {:.4}, std σyy/σ0 = {s_yy:.4}",
            e / law.e(),
            nu / law.nu()
        );
        assert!(e <= law.e() && e >= 0.8 * law.e(), "seed {seed}: {e}");
        assert!(nu > law.nu(), "seed {seed}: {nu}");
    }
}
