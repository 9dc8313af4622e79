//! The near-hole convergence study (`hole_convergence`) on the quick plate (100 mm, s = 6 and
//! 3 mm, the study's sample-2 seed), with every registered kinematics: its rows, its agreement with
//! Fig. 12, its independence of the thread count, its figure, and its errors.

use std::sync::OnceLock;

use rbsm_io::results::write_folder;
use rbsm_paper_safarnejad2016::artefacts::hole_convergence::{
    self, ConvergenceRow, FILE, MEAN_FILE, PEAK, Plan, REGIONS,
};
use rbsm_paper_safarnejad2016::artefacts::{self, fig12};
use rbsm_paper_safarnejad2016::output::{ArtefactOutput, MANIFEST_FILE};
use rbsm_paper_safarnejad2016::{PaperError, Scale, Seeds, Study, StudyConfig, figures};

/// What the quick study with every model gives.
struct Data {
    /// Its model ids, in output order.
    models: Vec<&'static str>,
    /// The outputs of Fig. 12 and of the convergence study.
    outputs: Vec<ArtefactOutput>,
    /// The convergence study's typed rows, recomputed with the quick plan.
    rows: Vec<ConvergenceRow>,
}

/// The quick study with every registered model (the default of `reproduce`).
fn study() -> Study {
    Study::try_new(StudyConfig::every_model(Scale::Quick)).expect("every registered model builds")
}

fn data() -> &'static Data {
    static DATA: OnceLock<Data> = OnceLock::new();
    DATA.get_or_init(|| {
        let mut study = study();
        let chosen = [&fig12::ARTEFACT, &hole_convergence::ARTEFACT];
        let outputs = artefacts::build_all(&mut study, &chosen, &|_| {}).expect("the study runs");
        let rows =
            hole_convergence::compute(&study, &Plan::of(study.config())).expect("the plan runs");
        Data {
            models: study.model_ids(),
            outputs,
            rows,
        }
    })
}

fn output(id: &str) -> &'static ArtefactOutput {
    data()
        .outputs
        .iter()
        .find(|o| o.id == id)
        .expect("the artefact was built")
}

/// The records (header first) of one of the convergence study's files.
fn records(name: &str) -> Vec<Vec<String>> {
    let file = output("hole_convergence")
        .files
        .iter()
        .find(|f| f.name == name)
        .expect("the artefact writes the file");
    rbsm_io::read_records(name, file.table.as_str().as_bytes()).expect("valid CSV")
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column `{name}` in {header:?}"))
}

fn rows() -> &'static [ConvergenceRow] {
    &data().rows
}

#[test]
fn the_quick_plan_is_two_cell_sizes_on_the_study_seed() {
    let plan = Plan::of(&StudyConfig::paper(Scale::Quick));
    assert_eq!(plan.cell_sizes, vec![6.0, 3.0]);
    assert_eq!(plan.seeds, vec![Seeds::RESULTS.holed_plate]);
    let full = Plan::of(&StudyConfig::paper(Scale::Full));
    assert_eq!(full.cell_sizes, vec![6.0, 3.0, 1.5]);
    assert_eq!(full.seeds, vec![Seeds::RESULTS.holed_plate, 1002, 2002]);
    // A study seed equal to an extra one is not used twice.
    let config = StudyConfig {
        seeds: Seeds::all(1002),
        ..StudyConfig::paper(Scale::Full)
    };
    assert_eq!(Plan::of(&config).seeds, vec![1002, 2002]);
}

#[test]
fn every_registered_model_has_every_row_and_a_manifest_entry() {
    let recs = records(FILE);
    let header = &recs[0];
    assert_eq!(
        header.join(","),
        "model,stress,s_mm,seed,n_cells,region,component,n_cp,rms_error,max_abs_error"
    );
    let (cm, cst, cs, cr, cc, cn) = (
        col(header, "model"),
        col(header, "stress"),
        col(header, "s_mm"),
        col(header, "region"),
        col(header, "component"),
        col(header, "n_cp"),
    );
    // The study's models: every registered kinematics but the elastic twins of `fe-rbsm`.
    let registry: Vec<_> = rbsm_kinematics::registry()
        .iter()
        .filter(|e| !rbsm_paper_safarnejad2016::ELASTIC_TWINS.contains(&e.id))
        .collect();
    // models × 2 cell sizes × 1 seed × 2 stresses × (5 regions × 3 components + the peak).
    assert_eq!(recs.len() - 1, registry.len() * 2 * 2 * (5 * 3 + 1));
    for entry in &registry {
        for (s, stress) in [6.0, 3.0]
            .into_iter()
            .flat_map(|s| ["raw", "recovered"].map(|t| (s, t)))
        {
            for region in REGIONS {
                let components: &[&str] = if region == PEAK {
                    &["sigma_xx"]
                } else {
                    &["sigma_xx", "sigma_yy", "sigma_xy"]
                };
                for &component in components {
                    let hits: Vec<&Vec<String>> = recs[1..]
                        .iter()
                        .filter(|r| {
                            r[cm] == entry.id
                                && r[cst] == stress
                                && r[cs].parse::<f64>() == Ok(s)
                                && r[cr] == region
                                && r[cc] == component
                        })
                        .collect();
                    assert_eq!(hits.len(), 1, "{} s={s} {region} {component}", entry.id);
                    let n: usize = hits[0][cn].parse().unwrap();
                    assert!(n > 0, "{} s={s} {region}: no CPs", entry.id);
                }
            }
        }
    }
    // The means: one seed, so no spread and the mean is the row.
    let means = records(MEAN_FILE);
    assert_eq!(means.len(), recs.len());
    let (mstd, mmean, mseeds) = (
        col(&means[0], "rms_error_std"),
        col(&means[0], "rms_error_mean"),
        col(&means[0], "n_seeds"),
    );
    let crms = col(header, "rms_error");
    for (m, r) in means[1..].iter().zip(&recs[1..]) {
        assert_eq!(m[mseeds], "1");
        assert_eq!(m[mstd].parse::<f64>(), Ok(0.0));
        assert_eq!(m[mmean], r[crms]);
    }
    // MANIFEST.csv: one row per model and mesh for the per-seed file.
    let files = artefacts::assemble(&[output("hole_convergence").clone()], None).unwrap();
    let manifest = files.iter().find(|f| f.name == MANIFEST_FILE).unwrap();
    let man = rbsm_io::read_records(MANIFEST_FILE, manifest.table.as_str().as_bytes()).unwrap();
    let per_seed = man[1..].iter().filter(|r| r[0] == FILE).count();
    assert_eq!(per_seed, registry.len() * 2);
    assert_eq!(
        man[1..].iter().filter(|r| r[0] == MEAN_FILE).count(),
        registry.len() * 2
    );
}

#[test]
fn the_s3_row_of_the_study_seed_is_fig12() {
    let fig12_rows = &output("fig12").summary;
    let seed = StudyConfig::every_model(Scale::Quick).seeds.holed_plate;
    let mut compared = 0;
    for &model in &data().models {
        for s in &fig12_rows
            .iter()
            .filter(|r| r.model == model)
            .collect::<Vec<_>>()
        {
            let row = rows()
                .iter()
                .find(|r| {
                    r.model == model
                        && r.stress == s.stress
                        && r.s_mm == 3.0
                        && r.seed == seed
                        && r.region == "near_2mm"
                        && r.component == s.component
                })
                .unwrap_or_else(|| panic!("no s = 3 row for {model} {}", s.component));
            assert_eq!(
                (
                    row.n_cp,
                    row.rms_error.to_bits(),
                    row.max_abs_error.to_bits()
                ),
                (s.n_cp, s.rms_error.to_bits(), s.max_abs_error.to_bits()),
                "{model} {}",
                s.component
            );
            compared += 1;
        }
    }
    // Three components of the raw and of the recovered stress.
    assert_eq!(compared, 2 * 3 * data().models.len());
}

#[test]
fn fe_rbsm_near_hole_error_falls_from_s6_to_s3() {
    // The constant-strain triangles' error is proportional to the cell size times the stress
    // gradient, so halving s should cut the near-hole rms error well below the coarse one; we
    // ask for at least 20 % less in every component (measured: 41–48 % less).
    for component in ["sigma_xx", "sigma_yy", "sigma_xy"] {
        let rms = |s: f64| {
            rows()
                .iter()
                .find(|r| {
                    r.model == "fe-rbsm"
                        && r.stress == "raw"
                        && r.s_mm == s
                        && r.region == "near_2mm"
                        && r.component == component
                })
                .map(|r| r.rms_error)
                .expect("the row exists")
        };
        let (coarse, fine) = (rms(6.0), rms(3.0));
        assert!(
            fine < 0.8 * coarse,
            "{component}: rms {coarse:.4} at s = 6 mm, {fine:.4} at s = 3 mm"
        );
    }
}

#[test]
fn the_rows_do_not_depend_on_the_thread_count() {
    let study = study();
    let plan = Plan::of(study.config());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let serial = pool
        .install(|| hole_convergence::compute(&study, &plan))
        .unwrap();
    assert_eq!(serial, rows());
}

#[test]
fn a_bad_cell_size_is_an_error_not_a_panic() {
    let study = study();
    for s in [0.0, -3.0, f64::NAN, 500.0] {
        let plan = Plan {
            cell_sizes: vec![s],
            seeds: vec![1],
        };
        let e = hole_convergence::compute(&study, &plan);
        assert!(
            matches!(e, Err(PaperError::Geometry { sample: 2, .. })),
            "s = {s}: {e:?}"
        );
    }
}

#[test]
fn the_figure_has_a_line_per_model_and_component() {
    let dir = std::env::temp_dir().join(format!("rbsm-hole-convergence-{}", std::process::id()));
    let files = artefacts::assemble(&[output("hole_convergence").clone()], None).unwrap();
    write_folder(&dir, &files).unwrap();
    let (name, svg) = figures::hole_convergence_figure(&dir).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(name, figures::HOLE_CONVERGENCE_FIGURE);
    let doc = roxmltree::Document::parse(&svg).expect("well-formed XML");
    let series: Vec<(String, usize)> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("series"))
        .map(|n| {
            (
                n.attribute("data-name").unwrap().to_owned(),
                n.attribute("data-count").unwrap().parse().unwrap(),
            )
        })
        .collect();
    for entry in rbsm_kinematics::registry()
        .iter()
        .filter(|e| !rbsm_paper_safarnejad2016::ELASTIC_TWINS.contains(&e.id))
    {
        assert_eq!(
            series
                .iter()
                .filter(|s| s.0 == entry.id && s.1 == 2)
                .count(),
            6,
            "{}: one line of two cell sizes in each of the three panels, raw and recovered: {series:?}",
            entry.id
        );
    }
    assert_eq!(series.iter().filter(|s| s.0 == "slope 1").count(), 6);
}

/// Issue 20's question on the quick plate (s = 6 and 3 mm, the study's seed, every model): is
/// there a kinematics whose recovered stress is at or below the raw RBSM's near-hole rms in
/// every component at every size? Measured: no (at full size too, docs/src/recovery.md). The test asserts what
/// we observe, so that a recovery that changes the answer shows up: for every model, some
/// component at some size has a recovered near-hole rms above the raw RBSM's. It also checks
/// the far field: the FE kinematics' recovered error there stays within 10 % of their raw one
/// (both are the discretisation error), and the facet kinematics' Love–Weber average cuts
/// theirs at least in half (measured at full size: 4–8 ×).
#[test]
fn no_recovered_stress_beats_the_raw_rbsm_near_the_hole_everywhere() {
    let find = |model: &str, stress: &str, s: f64, region: &str, component: &str| {
        rows()
            .iter()
            .find(|r| {
                r.model == model
                    && r.stress == stress
                    && r.s_mm == s
                    && r.region == region
                    && r.component == component
            })
            .map(|r| r.rms_error)
            .expect("the row exists")
    };
    for &model in &data().models {
        let mut beaten_somewhere = false;
        for s in [6.0, 3.0] {
            for component in ["sigma_xx", "sigma_yy", "sigma_xy"] {
                let rec = find(model, "recovered", s, "near_2mm", component);
                let rbsm = find("rbsm", "raw", s, "near_2mm", component);
                println!("{model} s = {s} {component}: recovered {rec:.4}, raw rbsm {rbsm:.4}");
                beaten_somewhere |= rec > rbsm;
                let (far_rec, far_raw) = (
                    find(model, "recovered", s, "far_r_gt_4r0", component),
                    find(model, "raw", s, "far_r_gt_4r0", component),
                );
                if model.starts_with("fe-") {
                    assert!(
                        far_rec <= 1.1 * far_raw,
                        "{model} s = {s} {component}: far field {far_rec} vs {far_raw}"
                    );
                } else {
                    assert!(
                        far_rec <= 0.5 * far_raw,
                        "{model} s = {s} {component}: far field {far_rec} vs {far_raw}"
                    );
                }
            }
        }
        assert!(
            beaten_somewhere,
            "{model}: recovered at or below the raw RBSM everywhere"
        );
    }
}
