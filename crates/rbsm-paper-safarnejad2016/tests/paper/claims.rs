//! The paper's conclusions as assertions, on the quick meshes (sample 1 at full size, the plate
//! with a hole and the disc at 100 mm, the same cell sizes) and on three seeds each. The one
//! exception is claim 3 (the section figures), checked at the paper's size: its metric depends
//! on the body's size relative to the cell size, as its test explains and a second test shows.
//!
//! Each claim states its metric and threshold next to the assertion. Metrics come from the same
//! code that writes `results/summary.csv`: the rms, over a region's CPs, of the difference between
//! a model's normalised CP stress and the reference at the CP's position (units of $\sigma_0$).
//! A claim our measurements refute is not bent: its test is ignored with the reason, and a
//! second test asserts the direction we do observe.

use std::sync::OnceLock;

use rbsm_paper_safarnejad2016::artefacts;
use rbsm_paper_safarnejad2016::output::SummaryRow;
use rbsm_paper_safarnejad2016::{Case, Scale, Seeds, Stats, Study, StudyConfig};

/// The seeds every claim is checked on.
const SEEDS: [u64; 3] = [11, 12, 13];

/// What one seed's study gives.
struct SeedData {
    seed: u64,
    /// `(case, model, variable, std)` over all CPs of sample 1 (raw CP stresses).
    uniform_std: Vec<(Case, &'static str, &'static str, f64)>,
    /// The same for the recovered stresses (σ components only).
    uniform_std_recovered: Vec<(Case, &'static str, &'static str, f64)>,
    summary: Vec<SummaryRow>,
}

fn compute(scale: Scale, seed: u64, ids: &[&str]) -> SeedData {
    let config = StudyConfig {
        seeds: Seeds::all(seed),
        ..StudyConfig::paper(scale)
    };
    let mut study = Study::try_new(config).expect("the paper's models are registered");
    let chosen: Vec<&artefacts::Artefact> = artefacts::ALL
        .iter()
        .filter(|a| ids.contains(&a.id))
        .collect();
    let outputs = artefacts::build_all(&mut study, &chosen, &|_| {}).expect("the study runs");
    let mut uniform_std = Vec::new();
    let mut uniform_std_recovered = Vec::new();
    for case in [Case::PLATE_UNIAXIAL, Case::PLATE_PURE_SHEAR] {
        if !chosen.iter().any(|a| a.cases.contains(&case)) {
            continue;
        }
        for run in study.runs(case) {
            let mut vars: Vec<(&'static str, Vec<f64>)> = ["sigma_xx", "sigma_yy", "sigma_xy"]
                .iter()
                .enumerate()
                .map(|(k, name)| (*name, run.cps.iter().map(|cp| cp.sigma[k]).collect()))
                .collect();
            if case == Case::PLATE_UNIAXIAL {
                let nu = run
                    .cps
                    .iter()
                    .map(|cp| -cp.eps[0] / cp.eps[1] / rbsm_paper_safarnejad2016::NU0)
                    .collect();
                vars.push(("nu", nu));
            }
            for (name, values) in vars {
                let s = Stats::of(&values).expect("sample 1 has CPs");
                uniform_std.push((case, run.model, name, s.std));
            }
            for (k, name) in COMPONENTS.iter().enumerate() {
                let values: Vec<f64> = run
                    .cps
                    .iter()
                    .map(|cp| cp.sigma_rec.expect("both models recover")[k])
                    .collect();
                let s = Stats::of(&values).expect("sample 1 has CPs");
                uniform_std_recovered.push((case, run.model, *name, s.std));
            }
        }
    }
    SeedData {
        seed,
        uniform_std,
        uniform_std_recovered,
        summary: outputs.into_iter().flat_map(|o| o.summary).collect(),
    }
}

/// Every artefact on the quick meshes.
fn quick() -> &'static [SeedData] {
    static DATA: OnceLock<Vec<SeedData>> = OnceLock::new();
    DATA.get_or_init(|| {
        // The ensemble has its own test (`ensemble.rs`): it solves its own meshes.
        let ids: Vec<&str> = artefacts::ALL
            .iter()
            .map(|a| a.id)
            .filter(|id| *id != "ensemble")
            .collect();
        SEEDS
            .iter()
            .map(|&s| compute(Scale::Quick, s, &ids))
            .collect()
    })
}

/// The section figures of the uniaxial plate and the disc at the paper's size.
fn full_sections() -> &'static [SeedData] {
    static DATA: OnceLock<Vec<SeedData>> = OnceLock::new();
    DATA.get_or_init(|| {
        SEEDS
            .iter()
            .map(|&s| compute(Scale::Full, s, &SECTION_ARTEFACTS))
            .collect()
    })
}

/// The sections of claim 3.
const SECTION_ARTEFACTS: [&str; 4] = ["fig10", "fig11", "fig13", "fig14"];

/// The rms error of `model` in one artefact, load, region and component.
fn rms(
    d: &SeedData,
    artefact: &str,
    model: &str,
    load: &str,
    region: &str,
    component: &str,
) -> f64 {
    d.summary
        .iter()
        .find(|r| {
            r.artefact == artefact
                && r.model == model
                && r.stress == "raw"
                && r.load == load
                && r.region == region
                && r.component == component
        })
        .unwrap_or_else(|| {
            panic!(
                "seed {}: no summary row {artefact}/{model}/{load}/{region}/{component}",
                d.seed
            )
        })
        .rms_error
}

const COMPONENTS: [&str; 3] = ["sigma_xx", "sigma_yy", "sigma_xy"];

/// Fails unless `rows` holds a row for both models, both uniform cases and every variable
/// (`nu` under uniaxial tension when `with_nu`): a claim checked over rows that are not there
/// would pass with nothing checked.
fn assert_uniform_rows(seed: u64, rows: &[(Case, &'static str, &'static str, f64)], with_nu: bool) {
    for case in [Case::PLATE_UNIAXIAL, Case::PLATE_PURE_SHEAR] {
        for model in ["fe-rbsm", "rbsm"] {
            let nu = (with_nu && case == Case::PLATE_UNIAXIAL).then_some("nu");
            for var in COMPONENTS.iter().copied().chain(nu) {
                let n = rows
                    .iter()
                    .filter(|r| r.0 == case && r.1 == model && r.2 == var)
                    .count();
                assert!(
                    n > 0,
                    "seed {seed}: no row of {model} {var} under {}",
                    case.load.name()
                );
            }
        }
    }
}

/// The sections of claim 3: `(artefact, load, region)`.
const SECTIONS: [(&str, &str, &str); 6] = [
    ("fig10", "uniaxial", "far_r_gt_4r0"),
    ("fig11", "uniaxial", "far_r_gt_4r0"),
    ("fig13", "point", "all"),
    ("fig13", "arc", "all"),
    ("fig14", "point", "all"),
    ("fig14", "arc", "all"),
];

/// FE-RBSM rms over RBSM rms on one section and component.
fn section_ratio(d: &SeedData, (artefact, load, region): (&str, &str, &str), c: &str) -> f64 {
    rms(d, artefact, "fe-rbsm", load, region, c) / rms(d, artefact, "rbsm", load, region, c)
}

/// Claim 1 (Tables 1–2, Fig. 7): in uniform fields the FE-RBSM's CP scatter is at round-off
/// and the RBSM's is not.
/// Metric: population std over all CPs of sample 1 of $\nu/\nu_0$ (uniaxial) and of each
/// $\sigma/\sigma_0$ (uniaxial and pure shear). Threshold: FE-RBSM std < 1e-9; RBSM std ≥ 1e-2.
#[test]
fn uniform_fields_fe_rbsm_scatter_is_round_off_rbsm_is_not() {
    const FE_MAX_STD: f64 = 1e-9;
    const RBSM_MIN_STD: f64 = 1e-2;
    for d in quick() {
        assert_uniform_rows(d.seed, &d.uniform_std, true);
        for &(case, model, var, std) in &d.uniform_std {
            println!(
                "seed {} {} {model} {var}: std {std:.3e}",
                d.seed,
                case.load.name()
            );
            match model {
                "fe-rbsm" => assert!(
                    std < FE_MAX_STD,
                    "seed {}: FE-RBSM std of {var} ({}) = {std:e}",
                    d.seed,
                    case.load.name()
                ),
                "rbsm" => assert!(
                    std >= RBSM_MIN_STD,
                    "seed {}: RBSM std of {var} ({}) = {std:e}",
                    d.seed,
                    case.load.name()
                ),
                _ => {}
            }
        }
    }
}

/// Claim 1 with the recovered stresses (not in the paper): the FE-RBSM's patch recovery keeps
/// uniform fields exact, and the RBSM's Love–Weber cell average smooths its scatter.
/// Metric: as claim 1, of the recovered $\sigma/\sigma_0$. Threshold: FE-RBSM std < 1e-9; RBSM
/// recovered std ≤ 0.5 × its raw std, on every seed, load and component (measured on the
/// committed seed: 0.13–0.39 ×).
#[test]
fn uniform_fields_recovered_fe_rbsm_exact_rbsm_smoothed() {
    for d in quick() {
        assert_uniform_rows(d.seed, &d.uniform_std_recovered, false);
        for &(case, model, var, std) in &d.uniform_std_recovered {
            let raw = d
                .uniform_std
                .iter()
                .find(|r| r.0 == case && r.1 == model && r.2 == var)
                .expect("a raw row for every recovered one")
                .3;
            println!(
                "seed {} {} {model} {var}: recovered std {std:.3e}, raw {raw:.3e}",
                d.seed,
                case.load.name()
            );
            match model {
                "fe-rbsm" => assert!(std < 1e-9, "seed {}: {var} {std:e}", d.seed),
                "rbsm" => assert!(
                    std <= 0.5 * raw,
                    "seed {}: {var} {std:e} vs {raw:e}",
                    d.seed
                ),
                _ => {}
            }
        }
    }
}

/// Claim 2 (Fig. 8): under equal biaxial tension both models follow Kirsch away from the hole.
/// Metric: rms error of each stress component on the section $x = 0$ over the CPs with
/// $r > 4r_0$. Threshold: ≤ 0.01 (1 % of $\sigma_0$) for both models, on every seed.
#[test]
fn biaxial_far_field_both_models_within_one_percent_of_kirsch() {
    const MAX_RMS: f64 = 0.01;
    for d in quick() {
        for model in ["fe-rbsm", "rbsm"] {
            for c in COMPONENTS {
                let e = rms(d, "fig08", model, "biaxial", "far_r_gt_4r0", c);
                println!("seed {} {model} {c}: rms {e:.4e}", d.seed);
                assert!(e <= MAX_RMS, "seed {}: {model} {c} rms {e:.4e}", d.seed);
            }
        }
    }
}

/// Claim 3 (Figs. 10, 11, 13, 14): on the uniaxial sections (far field) and the disc sections
/// the FE-RBSM scatters much less than the RBSM.
/// Metric: rms error of each stress component on the section: Figs. 10 and 11 over the CPs with
/// $r > 4r_0$; Figs. 13 and 14 over all CPs of the section, for the point load and the arc load.
/// Threshold: FE-RBSM rms ≤ 0.5 × RBSM rms, on every seed, section, load and component.
///
/// Measured at the paper's size (300 mm plate and disc): the FE-RBSM's error on a section is
/// the constant-strain triangles' discretisation error, proportional to the cell size times the
/// stress gradient in units of $\sigma_0/\text{mm}$, which is three times steeper on the 100 mm
/// quick bodies (and the 100 mm plate's finite width moves its far field off Kirsch's). On the
/// quick meshes the claim therefore measures the resolution, not the models; see the next test.
#[test]
fn sections_fe_rbsm_error_at_most_half_of_rbsm() {
    const RATIO: f64 = 0.5;
    for d in full_sections() {
        for section in SECTIONS {
            for c in COMPONENTS {
                let r = section_ratio(d, section, c);
                println!(
                    "seed {} {} {} {c}: fe-rbsm / rbsm rms = {r:.3}",
                    d.seed, section.0, section.1
                );
                assert!(
                    r <= RATIO,
                    "seed {}: {} {} {c}: fe-rbsm rms is {r:.3} × rbsm's",
                    d.seed,
                    section.0,
                    section.1
                );
            }
        }
    }
}

/// What we observe on the quick disc (100 mm, $D/s = 33$ instead of 100): the FE-RBSM's
/// advantage on the disc sections shrinks and can vanish.
/// Metric: the largest FE-RBSM/RBSM rms ratio over the disc sections' components and loads.
/// Threshold: on every seed it is larger on the quick disc than on the full one, and above 0.5.
#[test]
fn quick_disc_shrinks_the_fe_rbsm_advantage() {
    for (q, f) in quick().iter().zip(full_sections()) {
        let worst = |d: &SeedData| {
            SECTIONS[2..]
                .iter()
                .flat_map(|&s| COMPONENTS.iter().map(move |c| section_ratio(d, s, c)))
                .fold(0.0f64, f64::max)
        };
        let (wq, wf) = (worst(q), worst(f));
        println!(
            "seed {}: largest disc ratio quick {wq:.3}, full {wf:.3}",
            q.seed
        );
        assert!(
            wq > wf && wq > 0.5,
            "seed {}: quick {wq:.3}, full {wf:.3}",
            q.seed
        );
    }
}

/// Claim 4 (Figs. 9, 12): within 2 mm of the hole the RBSM is closer to Kirsch than the FE-RBSM.
/// Metric: rms error of each stress component over the CPs within 2 mm of the hole, under
/// biaxial (Fig. 9) and uniaxial (Fig. 12) tension. Threshold: RBSM rms < FE-RBSM rms, on every
/// seed, load and component.
///
/// Refuted for $\sigma_{yy}$ under uniaxial tension: there the FE-RBSM is closer on every quick
/// seed (see the next test and docs/src/paper.md, claim 4).
#[test]
#[ignore = "refuted: see docs/src/paper.md, claim 4"]
fn near_hole_rbsm_closer_to_kirsch_than_fe_rbsm() {
    for d in quick() {
        for (artefact, load) in [("fig09", "biaxial"), ("fig12", "uniaxial")] {
            for c in COMPONENTS {
                let fe = rms(d, artefact, "fe-rbsm", load, "near_2mm", c);
                let rb = rms(d, artefact, "rbsm", load, "near_2mm", c);
                assert!(
                    rb < fe,
                    "seed {}: {artefact} {load} {c}: rbsm rms {rb:.4e} ≥ fe-rbsm {fe:.4e}",
                    d.seed
                );
            }
        }
    }
}

/// What we observe within 2 mm of the hole (same metric as claim 4): the RBSM is closer to
/// Kirsch for $\sigma_{xx}$ and $\sigma_{xy}$ under both loads and for $\sigma_{yy}$ under biaxial
/// tension (RBSM rms < FE-RBSM rms), but the FE-RBSM is closer for $\sigma_{yy}$ under uniaxial
/// tension (FE-RBSM rms < RBSM rms), on every seed.
#[test]
fn near_hole_rbsm_closer_except_sigma_yy_under_uniaxial_tension() {
    for d in quick() {
        for (artefact, load) in [("fig09", "biaxial"), ("fig12", "uniaxial")] {
            for c in COMPONENTS {
                let fe = rms(d, artefact, "fe-rbsm", load, "near_2mm", c);
                let rb = rms(d, artefact, "rbsm", load, "near_2mm", c);
                println!(
                    "seed {} {artefact} {load} {c}: fe-rbsm {fe:.4e} rbsm {rb:.4e}",
                    d.seed
                );
                if load == "uniaxial" && c == "sigma_yy" {
                    assert!(
                        fe < rb,
                        "seed {}: {artefact} {c}: fe {fe:.4e}, rbsm {rb:.4e}",
                        d.seed
                    );
                } else {
                    assert!(
                        rb < fe,
                        "seed {}: {artefact} {c}: rbsm {rb:.4e}, fe {fe:.4e}",
                        d.seed
                    );
                }
            }
        }
    }
}
