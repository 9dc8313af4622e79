//! Not in the paper: its Tables 1 and 2 over 100 random meshes, and what arrangement of the
//! nuclei gives the RBSM the paper's scatter.
//!
//! The paper draws every number of Tables 1–2 from one random mesh per model. Here sample 1 is
//! meshed with seeds 1–100 (10 with `--quick`), every model solves uniaxial tension and pure shear
//! on each mesh, and each statistic of the tables (mean, population standard deviation, maximum
//! and minimum over the CPs of one mesh) becomes a distribution over the meshes, summarised by
//! `rbsm_statistics::Summary` (mean, sample standard deviation, Student-t 95 % confidence
//! interval of the mean, minimum, maximum, 5 % and 95 % quantiles by Hyndman & Fan's
//! definition 7), with the paper's value and its mid-rank percentile among our meshes
//! (`ensemble/table1_ensemble.csv`, `ensemble/table2_ensemble.csv`; the per-mesh values in
//! `ensemble/tables_per_mesh.csv`).
//!
//! The geometry study (`ensemble/rbsm_geometry_sensitivity.csv`) solves the RBSM under uniaxial
//! tension on 20 seeds for each minimum distance $d_{\min}/s = 0.5, 0.6, 0.7, 0.8$ and each
//! boundary margin (interior nuclei at least $m$ from the boundary line besides $d_{\min}$ from
//! the boundary nuclei: $m = 0$, $d_{\min}/2$, $d_{\min}$; see `rbsm_geometry::nuclei`), and
//! summarises the CP standard deviations of $\nu/\nu_0$ and the three stresses over all CPs and
//! over the CPs farther than $2s$ from the boundary (the interior), with the number of CPs
//! between two boundary cells.

use rayon::prelude::*;
use rbsm_geometry::{NucleiParams, Tessellation};
use rbsm_io::results::OutputFile;
use rbsm_io::{CsvTable, Field};
use rbsm_kinematics::Kinematics;
use rbsm_statistics::{Summary, percentile_of};

use super::cp_table::nu_over_nu0;
use super::{Artefact, STRESS_COMPONENTS};
use crate::output::{ArtefactOutput, ManifestRow, SummaryRow};
use crate::paper::{PaperRow, lookup};
use crate::study::{build_tessellation_with, solve_on};
use crate::{Case, ErrorStats, PaperError, Run, Sample, Scale, Stats, Study};

/// The folder of the files, inside `results/`.
pub const DIR: &str = "ensemble";
/// Table 1 over the meshes.
pub const TABLE1_FILE: &str = "ensemble/table1_ensemble.csv";
/// Table 2 over the meshes.
pub const TABLE2_FILE: &str = "ensemble/table2_ensemble.csv";
/// Every mesh's statistics.
pub const PER_MESH_FILE: &str = "ensemble/tables_per_mesh.csv";
/// The RBSM's geometry sensitivity.
pub const SENSITIVITY_FILE: &str = "ensemble/rbsm_geometry_sensitivity.csv";

/// The files the figures are drawn from.
pub const FILES_FOR_FIGURES: [&str; 3] = [TABLE1_FILE, TABLE2_FILE, SENSITIVITY_FILE];

/// The minimum distances of the geometry study, over $s$.
pub const D_MIN_RATIOS: [f64; 4] = [0.5, 0.6, 0.7, 0.8];
/// The boundary margins of the geometry study: name and $m/d_{\min}$.
pub const MARGINS: [(&str, f64); 3] = [("none", 0.0), ("half_d_min", 0.5), ("d_min", 1.0)];
/// Interior CPs are farther than this many $s$ from the boundary.
pub const INTERIOR_DISTANCE: f64 = 2.0;

/// The statistics of Tables 1–2, in their order.
const STATISTICS: [&str; 4] = ["mean", "std", "max", "min"];

/// Columns of the two ensemble tables.
pub const TABLE_HEADER: [&str; 16] = [
    "variable",
    "model",
    "statistic",
    "n_meshes",
    "mean",
    "std",
    "ci95_low",
    "ci95_high",
    "min",
    "max",
    "q05",
    "q95",
    "seed1",
    "paper",
    "paper_percentile",
    "paper_in_q05_q95",
];

/// Columns of the geometry study.
pub const SENSITIVITY_HEADER: [&str; 17] = [
    "d_min_over_s",
    "boundary_margin",
    "boundary_margin_mm",
    "region",
    "variable",
    "n_meshes",
    "std_mean",
    "std_std",
    "std_ci95_low",
    "std_ci95_high",
    "std_q05",
    "std_q95",
    "paper_std",
    "paper_percentile",
    "n_cp_mean",
    "n_cp_boundary_pairs_mean",
    "mean_mean",
];

/// The artefact entry.
pub const ARTEFACT: Artefact = Artefact {
    id: "ensemble",
    cases: &[],
    files: &[TABLE1_FILE, TABLE2_FILE, PER_MESH_FILE, SENSITIVITY_FILE],
    build,
};

/// The seeds of the tables and of the geometry study at a scale.
pub fn seeds(scale: Scale) -> (Vec<u64>, Vec<u64>) {
    match scale {
        Scale::Full => ((1..=100).collect(), (1..=20).collect()),
        Scale::Quick => ((1..=10).collect(), (1..=4).collect()),
    }
}

/// One mesh's statistics of one variable.
#[derive(Debug, Clone)]
struct MeshStat {
    seed: u64,
    model: &'static str,
    table: u32,
    variable: &'static str,
    short: &'static str,
    stats: Stats,
    error: ErrorStats,
}

/// The variables of a table for one run: `(short, long, per-CP values, reference)`, over the
/// CPs `keep` accepts.
fn variables(
    run: &Run,
    with_nu: bool,
    keep: impl Fn(usize) -> bool,
) -> Vec<(&'static str, &'static str, Vec<f64>, Vec<f64>)> {
    let mut out = Vec::new();
    let idx: Vec<usize> = (0..run.cps.len()).filter(|&i| keep(i)).collect();
    if with_nu {
        out.push((
            "nu",
            "nu_over_nu0",
            idx.iter().map(|&i| nu_over_nu0(&run.cps[i])).collect(),
            vec![1.0; idx.len()],
        ));
    }
    for (k, (short, long)) in STRESS_COMPONENTS.iter().enumerate() {
        out.push((
            *short,
            *long,
            idx.iter().map(|&i| run.cps[i].sigma[k]).collect(),
            idx.iter()
                .map(|&i| run.reference.at(run.cps[i].x)[k])
                .collect(),
        ));
    }
    out
}

fn stat_value(s: &Stats, statistic: &str) -> f64 {
    match statistic {
        "mean" => s.mean,
        "std" => s.std,
        "max" => s.max,
        _ => s.min,
    }
}

/// `Summary` fields as CSV fields (empty where undefined).
fn summary_fields(s: &Summary) -> Vec<Field> {
    let opt = |x: Option<f64>| x.map_or(Field::Empty, Field::from);
    vec![
        s.n.into(),
        s.mean.into(),
        opt(s.std),
        opt(s.ci95.map(|c| c.0)),
        opt(s.ci95.map(|c| c.1)),
        s.min.into(),
        s.max.into(),
        s.q05.into(),
        s.q95.into(),
    ]
}

fn too_few(file: &str) -> PaperError {
    PaperError::Csv {
        file: file.to_owned(),
        line: 0,
        why: "no mesh gave a finite value".into(),
    }
}

/// The RBSM with its default parameters (the geometry study runs it whatever `--models` says).
fn rbsm_model() -> Result<Box<dyn Kinematics>, PaperError> {
    rbsm_kinematics::lookup("rbsm")
        .and_then(|e| e.build(&Default::default()))
        .map_err(|source| PaperError::Kinematics {
            model: "rbsm".into(),
            source,
        })
}

/// Interior CPs of a run: farther than [`INTERIOR_DISTANCE`] $s$ from the boundary.
fn interior(tess: &Tessellation, run: &Run, s: f64) -> Vec<bool> {
    run.cps
        .iter()
        .map(|cp| tess.signed_distance(cp.x) > INTERIOR_DISTANCE * s)
        .collect()
}

fn build(study: &Study) -> Result<ArtefactOutput, PaperError> {
    let scale = study.config().scale;
    let arc = study.config().arc_half_angle_deg;
    let (seeds, sensitivity_seeds) = seeds(scale);
    let sample = Sample::Plate;
    let s = sample.cell_size();
    let cases = [
        (1u32, Case::PLATE_UNIAXIAL, true),
        (2u32, Case::PLATE_PURE_SHEAR, false),
    ];
    // Every seed on its own: the results are stored by seed, so the order of completion does
    // not matter.
    let per_seed: Vec<Result<Vec<MeshStat>, PaperError>> = seeds
        .par_iter()
        .map(|&seed| {
            let params = NucleiParams {
                d_min: Some(sample.d_min()),
                ..NucleiParams::new(s, seed)
            };
            let tess = build_tessellation_with(scale, sample, &params)?;
            let mut out = Vec::new();
            for kin in study.kinematics() {
                for (table, case, with_nu) in cases {
                    let run = solve_on(kin.as_ref(), &tess, study.law(), scale, case, arc)?;
                    for (short, long, values, refs) in variables(&run, with_nu, |_| true) {
                        let (Some(stats), Some(error)) = (
                            Stats::of(&values),
                            ErrorStats::of(values.iter().copied().zip(refs)),
                        ) else {
                            continue;
                        };
                        out.push(MeshStat {
                            seed,
                            model: run.model,
                            table,
                            variable: long,
                            short,
                            stats,
                            error,
                        });
                    }
                }
            }
            Ok(out)
        })
        .collect();
    let mut stats = Vec::new();
    for r in per_seed {
        stats.extend(r?);
    }

    let models = study.model_ids();
    let paper = [crate::paper::table1()?, crate::paper::table2()?];
    let mut files = Vec::new();
    let mut summary_rows = Vec::new();
    for (table, file, load) in [
        (1u32, TABLE1_FILE, Case::PLATE_UNIAXIAL.load),
        (2u32, TABLE2_FILE, Case::PLATE_PURE_SHEAR.load),
    ] {
        let mut t = CsvTable::new(&TABLE_HEADER);
        let variables: Vec<(&str, &str)> = {
            let mut v: Vec<(&str, &str)> = Vec::new();
            for m in stats.iter().filter(|m| m.table == table) {
                if !v.iter().any(|x| x.0 == m.variable) {
                    v.push((m.variable, m.short));
                }
            }
            v
        };
        for &(variable, short) in &variables {
            for model in &models {
                let mine: Vec<&MeshStat> = stats
                    .iter()
                    .filter(|m| m.table == table && m.variable == variable && m.model == *model)
                    .collect();
                if mine.is_empty() {
                    continue;
                }
                let p: Option<&[f64; 4]> = lookup(&paper[table as usize - 1], variable, model);
                for (k, statistic) in STATISTICS.iter().enumerate() {
                    let values: Vec<f64> = mine
                        .iter()
                        .map(|m| stat_value(&m.stats, statistic))
                        .collect();
                    let sm = Summary::of(&values).ok_or_else(|| too_few(file))?;
                    let mut row: Vec<Field> =
                        vec![variable.into(), (*model).into(), (*statistic).into()];
                    row.extend(summary_fields(&sm));
                    let seed1 = mine
                        .iter()
                        .find(|m| m.seed == 1)
                        .map(|m| stat_value(&m.stats, statistic));
                    row.push(seed1.map_or(Field::Empty, Field::from));
                    match p.map(|p| p[k]) {
                        Some(pv) => {
                            row.push(Field::Float(pv));
                            row.push(percentile_of(&values, pv).map_or(Field::Empty, Field::from));
                            row.push(Field::Text(
                                if (sm.q05..=sm.q95).contains(&pv) {
                                    "yes"
                                } else {
                                    "no"
                                }
                                .into(),
                            ));
                        }
                        None => row.extend([Field::Empty, Field::Empty, Field::Empty]),
                    }
                    t.push(file, row)?;
                }
                // summary.csv: the error over every CP of every mesh (pooled rms, largest error).
                let n: usize = mine.iter().map(|m| m.error.n).sum();
                let sum2: f64 = mine
                    .iter()
                    .map(|m| m.error.rms * m.error.rms * m.error.n as f64)
                    .sum();
                summary_rows.push(SummaryRow {
                    artefact: ARTEFACT.id,
                    model: (*model).to_owned(),
                    stress: "raw",
                    load: load.name(),
                    region: "all_meshes",
                    component: short,
                    n_cp: n,
                    rms_error: (sum2 / n as f64).sqrt(),
                    max_abs_error: mine.iter().map(|m| m.error.max_abs).fold(0.0, f64::max),
                    reference: "uniform",
                });
            }
        }
        files.push(OutputFile {
            name: file.to_owned(),
            table: t,
        });
    }

    let mut per_mesh = CsvTable::new(&[
        "seed", "table", "variable", "model", "mean", "std", "max", "min", "n_cp",
    ]);
    for m in &stats {
        per_mesh.push(
            PER_MESH_FILE,
            vec![
                Field::Text(m.seed.to_string()),
                (m.table as usize).into(),
                m.variable.into(),
                m.model.into(),
                m.stats.mean.into(),
                m.stats.std.into(),
                m.stats.max.into(),
                m.stats.min.into(),
                m.stats.n.into(),
            ],
        )?;
    }
    files.push(OutputFile {
        name: PER_MESH_FILE.to_owned(),
        table: per_mesh,
    });

    let sensitivity = sensitivity(study, scale, arc, &sensitivity_seeds, &paper[0])?;
    files.push(OutputFile {
        name: SENSITIVITY_FILE.to_owned(),
        table: sensitivity,
    });

    let (lo, hi) = (seeds[0], seeds[seeds.len() - 1]);
    let (slo, shi) = (
        sensitivity_seeds[0],
        sensitivity_seeds[sensitivity_seeds.len() - 1],
    );
    let manifest = [
        (TABLE1_FILE, format!("Table 1 over seeds {lo}-{hi} (sample 1, uniaxial tension along y): each statistic's mean, std, 95 % CI of the mean, quantiles over the meshes, the paper's value and its percentile among them"), Some(Case::PLATE_UNIAXIAL.load.name())),
        (TABLE2_FILE, format!("Table 2 over seeds {lo}-{hi} (sample 1, pure shear): as table1_ensemble"), Some(Case::PLATE_PURE_SHEAR.load.name())),
        (PER_MESH_FILE, format!("the statistics of Tables 1-2 of every mesh (seeds {lo}-{hi}) and model"), None),
        (SENSITIVITY_FILE, format!("RBSM, sample 1, uniaxial: the CP standard deviations over seeds {slo}-{shi} for d_min/s = 0.5-0.8 and boundary margins 0, d_min/2, d_min, over all CPs and those farther than 2 s from the boundary"), Some(Case::PLATE_UNIAXIAL.load.name())),
    ]
    .into_iter()
    .map(|(file, caption, load)| ManifestRow {
        file: file.to_owned(),
        artefact: ARTEFACT.id,
        caption,
        sample: Some(sample.number()),
        load,
        model: None,
        seed: None,
        s_mm: Some(s),
        d_min_mm: (file != SENSITIVITY_FILE).then(|| sample.d_min()),
        n_cells: None,
        n_cp: None,
    })
    .collect();
    Ok(ArtefactOutput {
        id: ARTEFACT.id,
        files,
        summary: summary_rows,
        manifest,
    })
}

/// One mesh of the geometry study: per region, the std and mean of each variable; CP counts.
struct GeometryRun {
    d_ratio: usize,
    margin: usize,
    /// `[region][variable] = (std, mean)`, regions all and interior.
    values: [Vec<(&'static str, f64, f64)>; 2],
    n_cp: [usize; 2],
    boundary_pairs: usize,
}

fn sensitivity(
    study: &Study,
    scale: Scale,
    arc: f64,
    seeds: &[u64],
    paper: &[PaperRow],
) -> Result<CsvTable, PaperError> {
    let kin = rbsm_model()?;
    let sample = Sample::Plate;
    let s = sample.cell_size();
    let jobs: Vec<(usize, usize, u64)> = (0..D_MIN_RATIOS.len())
        .flat_map(|d| (0..MARGINS.len()).flat_map(move |m| seeds.iter().map(move |&k| (d, m, k))))
        .collect();
    let runs: Vec<Result<GeometryRun, PaperError>> = jobs
        .par_iter()
        .map(|&(d, m, seed)| {
            let d_min = D_MIN_RATIOS[d] * s;
            let params = NucleiParams {
                d_min: Some(d_min),
                boundary_margin: MARGINS[m].1 * d_min,
                ..NucleiParams::new(s, seed)
            };
            let tess = build_tessellation_with(scale, sample, &params)?;
            let run = solve_on(
                kin.as_ref(),
                &tess,
                study.law(),
                scale,
                Case::PLATE_UNIAXIAL,
                arc,
            )?;
            let inside = interior(&tess, &run, s);
            let mut values: [Vec<(&'static str, f64, f64)>; 2] = [Vec::new(), Vec::new()];
            for (r, only_interior) in [false, true].into_iter().enumerate() {
                for (_, long, v, _) in variables(&run, true, |i| !only_interior || inside[i]) {
                    if let Some(st) = Stats::of(&v) {
                        values[r].push((long, st.std, st.mean));
                    }
                }
            }
            let cps = kin.contact_points(&tess);
            let boundary_pairs = cps
                .iter()
                .filter(|cp| {
                    tess.is_boundary_cell(cp.cells[0]) && tess.is_boundary_cell(cp.cells[1])
                })
                .count();
            Ok(GeometryRun {
                d_ratio: d,
                margin: m,
                values,
                n_cp: [run.cps.len(), inside.iter().filter(|&&b| b).count()],
                boundary_pairs,
            })
        })
        .collect();
    let runs: Vec<GeometryRun> = runs.into_iter().collect::<Result<_, _>>()?;
    let mut t = CsvTable::new(&SENSITIVITY_HEADER);
    for (d, ratio) in D_MIN_RATIOS.iter().enumerate() {
        for (m, (margin, factor)) in MARGINS.iter().enumerate() {
            let group: Vec<&GeometryRun> = runs
                .iter()
                .filter(|r| r.d_ratio == d && r.margin == m)
                .collect();
            let mean = |f: &dyn Fn(&GeometryRun) -> f64| {
                group.iter().map(|r| f(r)).sum::<f64>() / group.len() as f64
            };
            for (region_k, region) in ["all", "interior"].into_iter().enumerate() {
                let names: Vec<&'static str> =
                    group[0].values[region_k].iter().map(|v| v.0).collect();
                for name in names {
                    let pick = |r: &GeometryRun, which: usize| {
                        r.values[region_k]
                            .iter()
                            .find(|v| v.0 == name)
                            .map(|v| if which == 0 { v.1 } else { v.2 })
                    };
                    let stds: Vec<f64> = group.iter().filter_map(|r| pick(r, 0)).collect();
                    let means: Vec<f64> = group.iter().filter_map(|r| pick(r, 1)).collect();
                    let sm = Summary::of(&stds).ok_or_else(|| too_few(SENSITIVITY_FILE))?;
                    let paper_std = lookup(paper, name, "rbsm").map(|p| p[1]);
                    let mut row: Vec<Field> = vec![
                        (*ratio).into(),
                        (*margin).into(),
                        (factor * ratio * s).into(),
                        region.into(),
                        name.into(),
                    ];
                    let f = summary_fields(&sm);
                    // n, mean, std, ci low, ci high, (skip min, max), q05, q95.
                    row.extend([
                        f[0].clone(),
                        f[1].clone(),
                        f[2].clone(),
                        f[3].clone(),
                        f[4].clone(),
                        f[7].clone(),
                        f[8].clone(),
                    ]);
                    match paper_std {
                        Some(p) => {
                            row.push(Field::Float(p));
                            row.push(percentile_of(&stds, p).map_or(Field::Empty, Field::from));
                        }
                        None => row.extend([Field::Empty, Field::Empty]),
                    }
                    row.push(mean(&|r| r.n_cp[region_k] as f64).into());
                    row.push(mean(&|r| r.boundary_pairs as f64).into());
                    row.push((means.iter().sum::<f64>() / means.len().max(1) as f64).into());
                    t.push(SENSITIVITY_FILE, row)?;
                }
            }
        }
    }
    Ok(t)
}
