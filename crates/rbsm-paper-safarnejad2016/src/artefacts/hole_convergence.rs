//! Not in \[SS16\]: how the error near the hole of sample 2 falls as the cells get smaller, for
//! every model of the study.
//!
//! The plate of sample 2 (300 mm square, hole $r_0 = 5$ mm at the origin; 100 mm at the quick
//! scale) under uniaxial tension along $x$, with the boundary conditions, the normalisation by
//! $\sigma_0$ and the Kirsch reference of Figs. 10–12 (the same code: each CP against Kirsch at its
//! own position, CPs inside $r_0$ moved radially onto the hole), is meshed with the mean cell
//! sizes $s$ of [`CELL_SIZES`] ($d_{\min} = 0.8\,s$, as the samples) and the seeds of
//! [`Plan::of`], and solved with every model of the study. Per model, $s$ and seed it records the
//! error of each stress component, raw and recovered, over these regions, in units of $\sigma_0$
//! (and the binned and peak regions of [`REGIONS`]):
//!
//! * `near_2mm`: the CPs within 2 mm of the hole's circle, selected and summed in the same order
//!   as Fig. 12, so that the row of $s = 3$ mm and the study's own sample-2 seed (seed 2 in
//!   `results/`) is Fig. 12's row of `summary.csv`, bit for bit;
//! * `far_r_gt_4r0`: **every** CP of the plate with $r > 4 r_0$ (in `summary.csv` the same name
//!   means the CPs of a section with $r > 4 r_0$). On the finite plate this error cannot fall below
//!   the plate's own departure from the infinite one (about 0.1 % of $\sigma_0$ at 300 mm, 1 % at
//!   100 mm), and it includes the CPs on the plate's edges.
//!
//! # Files
//! * [`FILE`] (`hole_convergence.csv`), one row per model, $s$, seed, stress (`raw`, then
//!   `recovered`: [`crate::Stress`]), region and component, in that order (models in the study's
//!   order, $s$ and seeds as in the [`Plan`], regions as in [`REGIONS`], then
//!   $\sigma_{xx}, \sigma_{yy}, \sigma_{xy}$; the peak region has $\sigma_{xx}$ only):
//!   `model,stress,s_mm,seed,n_cells,region,component,n_cp,rms_error,max_abs_error`.
//! * [`MEAN_FILE`] (`hole_convergence_mean.csv`), the same rows aggregated over the seeds:
//!   `model,stress,s_mm,region,component,n_seeds,n_cells_mean,n_cp_mean,rms_error_mean,rms_error_std,`
//!   `rms_error_min,rms_error_max,max_abs_error_mean` (population std over the seeds). The figure
//!   `figures/hole_convergence.svg` is drawn from it.
//!
//! `MANIFEST.csv` gets one row per model, $s$ and seed for [`FILE`] (its `n_cp` counts the CPs of
//! both regions) and one per model and $s$ for [`MEAN_FILE`]. The rows are not in `summary.csv`,
//! which has no column for $s$ or the seed.
//!
//! # Cost and determinism
//! At full size $s = 1.5$ mm gives about 40 000 cells. The meshes (one per $s$ and seed) are
//! built in parallel and each is solved for every model in parallel (rayon); every result depends
//! only on its mesh and model, and results are stored in the fixed order above, so the files are
//! the same on any number of threads.

use rayon::prelude::*;
use rbsm_io::results::OutputFile;
use rbsm_io::{CsvTable, Field};

use super::Artefact;
use super::section::{self, FAR, NEAR, Selection};
use crate::output::{ArtefactOutput, ManifestRow};
use crate::study::{build_tessellation_sized, solve_on};
use crate::{
    Case, D_MIN_FACTOR, ErrorStats, HOLE_RADIUS, NEAR_HOLE_DISTANCE, PaperError, Run, Sample,
    Scale, Stats, Stress, Study, StudyConfig,
};
use rbsm_geometry::Point2;

/// The per-seed file.
pub const FILE: &str = "hole_convergence.csv";
/// The file of means and spreads over the seeds.
pub const MEAN_FILE: &str = "hole_convergence_mean.csv";
/// The mean cell sizes $s$ (mm) at full size, coarsest first.
pub const CELL_SIZES: [f64; 3] = [6.0, 3.0, 1.5];
/// The mean cell sizes $s$ (mm) at the quick scale.
pub const QUICK_CELL_SIZES: [f64; 2] = [6.0, 3.0];
/// The seeds used at full size after the study's own sample-2 seed.
pub const EXTRA_SEEDS: [u64; 2] = [1002, 2002];

/// The artefact entry. It needs none of the study's load cases: it builds its own meshes.
pub const ARTEFACT: Artefact = Artefact {
    id: "hole_convergence",
    cases: &[],
    files: &[FILE, MEAN_FILE],
    build,
};

const CAPTION: &str = "Near-hole convergence (not in the paper): rms and largest error against \
                       Kirsch (in units of sigma0) of the CP stresses within 2 mm of the hole and \
                       at r > 4 r0; sample 2 meshed with mean cell size s; uniaxial tension along x";
const MEAN_CAPTION: &str = "Near-hole convergence (not in the paper): the errors of \
                            hole_convergence.csv averaged over the seeds (mean and population std \
                            and range of the rms error); sample 2; uniaxial tension along x";

/// The meshes of the convergence study: every cell size with every seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Mean cell sizes $s$ (mm), in output order.
    pub cell_sizes: Vec<f64>,
    /// Seeds of the nuclei, in output order.
    pub seeds: Vec<u64>,
}

impl Plan {
    /// The plan of a study: at full size $s \in \{6, 3, 1.5\}$ mm with the study's sample-2 seed
    /// (2 for `results/`, [`crate::Seeds::RESULTS`]) followed by [`EXTRA_SEEDS`] (1002, 2002);
    /// at the quick scale $s \in \{6, 3\}$ mm with the study's sample-2 seed only. A seed that
    /// repeats an earlier one is dropped.
    pub fn of(config: &StudyConfig) -> Self {
        let first = config.seeds.holed_plate;
        let (cell_sizes, seeds) = match config.scale {
            Scale::Full => {
                let mut seeds = vec![first];
                for s in EXTRA_SEEDS {
                    if !seeds.contains(&s) {
                        seeds.push(s);
                    }
                }
                (CELL_SIZES.to_vec(), seeds)
            }
            Scale::Quick => (QUICK_CELL_SIZES.to_vec(), vec![first]),
        };
        Self { cell_sizes, seeds }
    }
}

/// The error of one model's CP stresses over one region of one mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvergenceRow {
    /// Model id.
    pub model: &'static str,
    /// `raw` or `recovered`.
    pub stress: &'static str,
    /// Mean cell size $s$ (mm).
    pub s_mm: f64,
    /// Seed of the nuclei.
    pub seed: u64,
    /// Number of cells of the mesh.
    pub n_cells: usize,
    /// The region ([`REGIONS`]).
    pub region: &'static str,
    /// `sigma_xx`, `sigma_yy` or `sigma_xy`.
    pub component: &'static str,
    /// Number of CPs in the region.
    pub n_cp: usize,
    /// Root mean square of the error (units of $\sigma_0$).
    pub rms_error: f64,
    /// Largest absolute error (units of $\sigma_0$).
    pub max_abs_error: f64,
}

/// The rows of one model, cell size, region and component, aggregated over the seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvergenceMean {
    /// Model id.
    pub model: &'static str,
    /// `raw` or `recovered`.
    pub stress: &'static str,
    /// Mean cell size $s$ (mm).
    pub s_mm: f64,
    /// The region ([`REGIONS`]).
    pub region: &'static str,
    /// `sigma_xx`, `sigma_yy` or `sigma_xy`.
    pub component: &'static str,
    /// Mean number of cells.
    pub n_cells_mean: f64,
    /// Mean number of CPs in the region.
    pub n_cp_mean: f64,
    /// Statistics of the rms error over the seeds (`n` is the number of seeds; population std).
    pub rms_error: Stats,
    /// Mean of the largest absolute error.
    pub max_abs_error_mean: f64,
}

/// The regions of the study, in output order: the 2 mm band, the same CPs binned by their
/// distance $d = r - r_0$ to the hole ($d < 0.5$ mm, CPs next to the chords inside $r_0$
/// included; $0.5 \le d < 1$; $1 \le d \le 2$), the far field, and the peak.
pub const REGIONS: [&str; 6] = [
    NEAR,
    "near_0_0.5mm",
    "near_0.5_1mm",
    "near_1_2mm",
    FAR,
    PEAK,
];

/// The region of the peak: on each side of the hole ($y > 0$ and $y < 0$), the largest
/// $\sigma_{xx}$ of the band's CPs within $s/2$ of $x = 0$ (about $\theta = \pm 90°$) against
/// the reference at $(0, \pm r_0)$, Kirsch's $3\sigma_0$ (component `sigma_xx` only; `n_cp` counts
/// the CPs searched, `rms_error` and `max_abs_error` are over the two sides' errors).
pub const PEAK: &str = "peak_sigma_xx_theta_pm90";

/// The error of the peak $\sigma_{xx}$ on each side of the hole ([`PEAK`]): the CPs searched and
/// the two signed errors (top, bottom; `None` for a side without a CP).
pub fn peak_errors(
    run: &Run,
    near: &[usize],
    s_mm: f64,
    stress: Stress,
) -> (usize, [Option<f64>; 2]) {
    let mut n = 0;
    let errors = [1.0, -1.0].map(|side: f64| {
        let mut peak: Option<f64> = None;
        for &k in near {
            let cp = &run.cps[k];
            if cp.x.x.abs() <= 0.5 * s_mm && cp.x.y * side > 0.0 {
                let v = cp.stress(stress)?[0];
                n += 1;
                peak = Some(peak.map_or(v, |p: f64| p.max(v)));
            }
        }
        let reference = run.reference.at(Point2::new(0.0, side * HOLE_RADIUS))[0];
        peak.map(|p| p - reference)
    });
    (n, errors)
}

/// The rows of one solved mesh.
fn rows_of(run: &Run, s_mm: f64, seed: u64) -> (Vec<ConvergenceRow>, usize) {
    let near = section::select(run, Selection::NearHole, 0.5 * s_mm);
    let far: Vec<usize> = (0..run.cps.len())
        .filter(|&k| section::in_far_field(run.cps[k].x))
        .collect();
    let n_cp = near.len() + far.len();
    let bin = |lo: f64, hi: f64| -> Vec<usize> {
        near.iter()
            .copied()
            .filter(|&k| {
                let d = run.cps[k].x.coords.norm() - HOLE_RADIUS;
                (lo == 0.0 || d >= lo) && (d < hi || hi == NEAR_HOLE_DISTANCE)
            })
            .collect()
    };
    let regions: Vec<(&'static str, Vec<usize>)> = vec![
        (REGIONS[0], near.clone()),
        (REGIONS[1], bin(0.0, 0.5)),
        (REGIONS[2], bin(0.5, 1.0)),
        (REGIONS[3], bin(1.0, NEAR_HOLE_DISTANCE)),
        (REGIONS[4], far),
    ];
    let mut rows = Vec::new();
    for stress in Stress::ALL {
        let row = |region, component, e: ErrorStats| ConvergenceRow {
            model: run.model,
            stress: stress.name(),
            s_mm,
            seed,
            n_cells: run.n_cells,
            region,
            component,
            n_cp: e.n,
            rms_error: e.rms,
            max_abs_error: e.max_abs,
        };
        for (region, members) in &regions {
            for (component, e) in section::stress_errors(run, members, stress) {
                rows.push(row(*region, component, e));
            }
        }
        let (searched, errors) = peak_errors(run, &near, s_mm, stress);
        let found: Vec<f64> = errors.iter().flatten().copied().collect();
        if let Some(e) = ErrorStats::of(found.iter().map(|&e| (e, 0.0))) {
            rows.push(row(PEAK, "sigma_xx", ErrorStats { n: searched, ..e }));
        }
    }
    (rows, n_cp)
}

/// One model on one mesh: its rows and the number of CPs they cover (for the manifest).
struct MeshRun {
    rows: Vec<ConvergenceRow>,
    n_cp: usize,
}

/// Builds every mesh of `plan` and solves it with every model of `study`, in parallel; returns
/// `[model][mesh]`, meshes in the plan's order ($s$ outer, seed inner).
fn solve_all(study: &Study, plan: &Plan) -> Result<Vec<Vec<MeshRun>>, PaperError> {
    let config = study.config();
    let (scale, arc) = (config.scale, config.arc_half_angle_deg);
    let meshes: Vec<(f64, u64)> = plan
        .cell_sizes
        .iter()
        .flat_map(|&s| plan.seeds.iter().map(move |&seed| (s, seed)))
        .collect();
    let models = study.kinematics();
    let solved: Vec<Result<Vec<Result<MeshRun, PaperError>>, PaperError>> = meshes
        .par_iter()
        .map(|&(s, seed)| {
            let tess = build_tessellation_sized(scale, Sample::HoledPlate, seed, s)?;
            Ok(models
                .par_iter()
                .map(|kin| {
                    let run = solve_on(
                        kin.as_ref(),
                        &tess,
                        study.law(),
                        scale,
                        Case::HOLE_UNIAXIAL,
                        arc,
                    )?;
                    let (rows, n_cp) = rows_of(&run, s, seed);
                    Ok(MeshRun { rows, n_cp })
                })
                .collect())
        })
        .collect();
    // The first error in the fixed order, whichever thread met it first.
    let mut by_mesh = Vec::with_capacity(solved.len());
    for mesh in solved {
        by_mesh.push(mesh?.into_iter().collect::<Result<Vec<_>, _>>()?);
    }
    let mut by_model: Vec<Vec<MeshRun>> = (0..models.len()).map(|_| Vec::new()).collect();
    for runs in by_mesh {
        for (m, run) in runs.into_iter().enumerate() {
            by_model[m].push(run);
        }
    }
    Ok(by_model)
}

/// Every row of the study's convergence runs on the meshes of `plan`, in output order (model,
/// $s$, seed, region, component).
///
/// # Errors
/// [`PaperError::Geometry`] for a mesh that cannot be built (e.g. a non-positive or too large
/// cell size), [`PaperError::Solver`] or [`PaperError::BadNormalisation`] for a failed solve,
/// [`PaperError::Analytic`] for the reference; the first in output order.
pub fn compute(study: &Study, plan: &Plan) -> Result<Vec<ConvergenceRow>, PaperError> {
    Ok(solve_all(study, plan)?
        .into_iter()
        .flatten()
        .flat_map(|r| r.rows)
        .collect())
}

/// The rows aggregated over the seeds: one per model, $s$, region and component, in the order of
/// their first appearance in `rows`.
pub fn means(rows: &[ConvergenceRow]) -> Vec<ConvergenceMean> {
    type Key = (&'static str, &'static str, u64, &'static str, &'static str);
    let key = |r: &ConvergenceRow| -> Key {
        (r.model, r.stress, r.s_mm.to_bits(), r.region, r.component)
    };
    let mut keys: Vec<Key> = Vec::new();
    for r in rows {
        if !keys.contains(&key(r)) {
            keys.push(key(r));
        }
    }
    keys.into_iter()
        .filter_map(|k| {
            let group: Vec<&ConvergenceRow> = rows.iter().filter(|r| key(r) == k).collect();
            let n = group.len() as f64;
            let rms: Vec<f64> = group.iter().map(|r| r.rms_error).collect();
            Some(ConvergenceMean {
                model: k.0,
                stress: k.1,
                s_mm: f64::from_bits(k.2),
                region: k.3,
                component: k.4,
                n_cells_mean: group.iter().map(|r| r.n_cells as f64).sum::<f64>() / n,
                n_cp_mean: group.iter().map(|r| r.n_cp as f64).sum::<f64>() / n,
                rms_error: Stats::of(&rms)?,
                max_abs_error_mean: group.iter().map(|r| r.max_abs_error).sum::<f64>() / n,
            })
        })
        .collect()
}

fn build(study: &Study) -> Result<ArtefactOutput, PaperError> {
    let plan = Plan::of(study.config());
    let by_model = solve_all(study, &plan)?;
    let id = ARTEFACT.id;
    let sample = Sample::HoledPlate;
    let load = Case::HOLE_UNIAXIAL.load.name();
    let mut table = CsvTable::new(&[
        "model",
        "stress",
        "s_mm",
        "seed",
        "n_cells",
        "region",
        "component",
        "n_cp",
        "rms_error",
        "max_abs_error",
    ]);
    let mut manifest = Vec::new();
    let mut rows = Vec::new();
    for runs in &by_model {
        for run in runs {
            let Some(first) = run.rows.first() else {
                continue;
            };
            manifest.push(ManifestRow {
                file: FILE.to_owned(),
                artefact: id,
                caption: CAPTION.to_owned(),
                sample: Some(sample.number()),
                load: Some(load),
                model: Some(first.model.to_owned()),
                seed: Some(first.seed),
                s_mm: Some(first.s_mm),
                d_min_mm: Some(D_MIN_FACTOR * first.s_mm),
                n_cells: Some(first.n_cells),
                n_cp: Some(run.n_cp),
            });
            for r in &run.rows {
                table.push(
                    FILE,
                    vec![
                        r.model.into(),
                        r.stress.into(),
                        r.s_mm.into(),
                        Field::Text(r.seed.to_string()),
                        r.n_cells.into(),
                        r.region.into(),
                        r.component.into(),
                        r.n_cp.into(),
                        r.rms_error.into(),
                        r.max_abs_error.into(),
                    ],
                )?;
                rows.push(r.clone());
            }
        }
    }
    let mut mean_table = CsvTable::new(&[
        "model",
        "stress",
        "s_mm",
        "region",
        "component",
        "n_seeds",
        "n_cells_mean",
        "n_cp_mean",
        "rms_error_mean",
        "rms_error_std",
        "rms_error_min",
        "rms_error_max",
        "max_abs_error_mean",
    ]);
    let mean_rows = means(&rows);
    for m in &mean_rows {
        mean_table.push(
            MEAN_FILE,
            vec![
                m.model.into(),
                m.stress.into(),
                m.s_mm.into(),
                m.region.into(),
                m.component.into(),
                m.rms_error.n.into(),
                m.n_cells_mean.into(),
                m.n_cp_mean.into(),
                m.rms_error.mean.into(),
                m.rms_error.std.into(),
                m.rms_error.min.into(),
                m.rms_error.max.into(),
                m.max_abs_error_mean.into(),
            ],
        )?;
    }
    // One manifest row per model and cell size for the means.
    let mut groups: Vec<(&'static str, f64)> = Vec::new();
    for m in &mean_rows {
        if !groups
            .iter()
            .any(|g| g.0 == m.model && g.1.to_bits() == m.s_mm.to_bits())
        {
            groups.push((m.model, m.s_mm));
        }
    }
    for (model, s_mm) in groups {
        manifest.push(ManifestRow {
            file: MEAN_FILE.to_owned(),
            artefact: id,
            caption: MEAN_CAPTION.to_owned(),
            sample: Some(sample.number()),
            load: Some(load),
            model: Some(model.to_owned()),
            seed: None,
            s_mm: Some(s_mm),
            d_min_mm: Some(D_MIN_FACTOR * s_mm),
            n_cells: None,
            n_cp: None,
        });
    }
    Ok(ArtefactOutput {
        id,
        files: vec![
            OutputFile {
                name: FILE.to_owned(),
                table,
            },
            OutputFile {
                name: MEAN_FILE.to_owned(),
                table: mean_table,
            },
        ],
        summary: Vec::new(),
        manifest,
    })
}
