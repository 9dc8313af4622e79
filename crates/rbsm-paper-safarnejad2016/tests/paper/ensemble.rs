//! The ensemble artefact (Tables 1–2 over random meshes, the RBSM's geometry study) at the quick
//! scale (10 seeds, 4 per geometry) with the paper's two models: its rows agree with Table 1 on
//! seed 1, the paper's percentiles are percentiles, a margin of d_min/2 changes no mesh while
//! d_min does, and the figures draw.

use std::sync::OnceLock;

use rbsm_io::results::{OutputFile, write_folder};
use rbsm_paper_safarnejad2016::artefacts::ensemble::{self, SENSITIVITY_FILE, TABLE1_FILE};
use rbsm_paper_safarnejad2016::artefacts::{self, table1};
use rbsm_paper_safarnejad2016::output::ArtefactOutput;
use rbsm_paper_safarnejad2016::{Scale, Seeds, Study, StudyConfig, figures};

fn data() -> &'static Vec<ArtefactOutput> {
    static DATA: OnceLock<Vec<ArtefactOutput>> = OnceLock::new();
    DATA.get_or_init(|| {
        let config = StudyConfig {
            seeds: Seeds::all(1),
            ..StudyConfig::paper(Scale::Quick)
        };
        let mut study = Study::try_new(config).expect("the paper's models build");
        artefacts::build_all(
            &mut study,
            &[&table1::ARTEFACT, &ensemble::ARTEFACT],
            &|_| {},
        )
        .expect("the ensemble runs")
    })
}

/// The rows of a file as maps from column to text.
fn rows(file: &str) -> Vec<std::collections::HashMap<String, String>> {
    let f = data()
        .iter()
        .flat_map(|o| &o.files)
        .find(|f| f.name == file)
        .unwrap_or_else(|| panic!("{file} is written"));
    let recs = rbsm_io::read_records(file, f.table.as_str().as_bytes()).unwrap();
    recs[1..]
        .iter()
        .map(|r| recs[0].iter().cloned().zip(r.iter().cloned()).collect())
        .collect()
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or_else(|_| panic!("`{s}` is a number"))
}

#[test]
fn seed_one_is_table_one_and_percentiles_are_percentiles() {
    let table = rows(table1::FILE);
    let ens = rows(TABLE1_FILE);
    assert_eq!(
        ens.len(),
        4 * 2 * 4,
        "4 variables × 2 models × 4 statistics"
    );
    for r in &ens {
        assert_eq!(r["n_meshes"], "10");
        // Seed 1 of the ensemble is the committed Table 1's mesh: the same numbers.
        let t = table
            .iter()
            .find(|t| {
                t["variable"] == r["variable"] && t["model"] == r["model"] && t["stress"] == "raw"
            })
            .expect("table 1 has the row");
        let (a, b) = (num(&r["seed1"]), num(&t[r["statistic"].as_str()]));
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1e-12),
            "{r:?}: {a} vs {b}"
        );
        let (lo, hi) = (num(&r["min"]), num(&r["max"]));
        assert!(lo <= a && a <= hi && num(&r["q05"]) <= num(&r["q95"]));
        let (cl, ch, mean) = (num(&r["ci95_low"]), num(&r["ci95_high"]), num(&r["mean"]));
        assert!(cl <= mean && mean <= ch);
        let p = num(&r["paper_percentile"]);
        assert!((0.0..=100.0).contains(&p), "{r:?}");
        // 10 meshes: a mid-rank percentile is a multiple of 5.
        assert_eq!((p / 5.0).fract(), 0.0, "{r:?}");
    }
    // The FE-RBSM's scatter is round-off on every mesh, far below the paper's: percentile 100.
    let fe_std = ens
        .iter()
        .find(|r| {
            r["model"] == "fe-rbsm"
                && r["variable"] == "sigma_yy_over_sigma0"
                && r["statistic"] == "std"
        })
        .unwrap();
    assert!(num(&fe_std["max"]) < 1e-12);
    assert_eq!(fe_std["paper_percentile"], "1.000000000000e2");
}

#[test]
fn half_d_min_margin_changes_nothing_and_d_min_does() {
    let sens = rows(SENSITIVITY_FILE);
    assert_eq!(
        sens.len(),
        4 * 3 * 2 * 4,
        "d_min × margins × regions × variables"
    );
    let find = |d: &str, m: &str, region: &str, v: &str| {
        sens.iter()
            .find(|r| {
                r["d_min_over_s"].starts_with(d)
                    && r["boundary_margin"] == m
                    && r["region"] == region
                    && r["variable"] == v
            })
            .unwrap()
            .clone()
    };
    for d in ["5.0", "6.0", "7.0", "8.0"] {
        for v in ["nu_over_nu0", "sigma_yy_over_sigma0"] {
            let (none, half, full) = (
                find(d, "none", "all", v),
                find(d, "half_d_min", "all", v),
                find(d, "d_min", "all", v),
            );
            assert_eq!(none["std_mean"], half["std_mean"], "{d} {v}");
            assert_eq!(
                none["n_cp_boundary_pairs_mean"],
                half["n_cp_boundary_pairs_mean"]
            );
            assert_ne!(none["std_mean"], full["std_mean"], "{d} {v}");
        }
    }
}

#[test]
fn the_figures_draw_from_the_files() {
    let dir = std::env::temp_dir().join(format!("rbsm-ensemble-fig-{}", std::process::id()));
    let files: Vec<OutputFile> = data().iter().flat_map(|o| o.files.clone()).collect();
    write_folder(&dir, &files).unwrap();
    let figs = figures::ensemble_figures(&dir).unwrap();
    assert_eq!(figs.len(), 2);
    for (name, svg) in &figs {
        assert!(svg.starts_with("<svg") && svg.contains("paper"), "{name}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
