//! The commands: `run` (solve and write every output), `mesh` (geometry only), `check`
//! (validate everything without solving) and `list` (what a case file can name).
//!
//! Every command validates in the same order, cheapest first, so that a bad case fails in
//! milliseconds: the file (syntax, unknown keys, missing values), the kinematics and their
//! parameters, the material, the domain, the part and condition names, the memory estimate, the
//! output folder; then the nuclei and the tessellation, the parts' selections and the restraint
//! of every kinematics against rigid motion, and for an incremental analysis the load part, the
//! nuclei of an opening control and the lengths of the CPs under the damage law. Only then does
//! `run` solve, one kinematics after the other on the one tessellation: one linear solve each,
//! or the load steps of [`crate::incremental`].

use std::path::{Path, PathBuf};
use std::time::Instant;

use rbsm_geometry::{CellId, Point2, Tessellation};
use rbsm_io::{CsvTable, Field};
use rbsm_kinematics::{Component, ContactPoint, Kinematics};
use rbsm_solver::{BoundaryConditions, FillOrdering, Solution, SolverError, StaticSolver};
use serde::Serialize;

use crate::case::Case;
use crate::cp_table::{CONTACT_POINTS_HEADER, cp_row};
use crate::error::CliError;
use crate::incremental::{self, IncrementalSummary, Loading};
use crate::memory::{self, MemoryEstimate};
use crate::output::{CsvStream, OutputFolder, WriteFault};
use crate::problem::{AppliedCondition, Problem, boundary_conditions};
use crate::progress::Progress;

/// Command-line options shared by the commands.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Kinematics to run instead of the case's `[kinematics] ids`.
    pub kinematics: Option<Vec<String>>,
    /// No progress on stderr.
    pub quiet: bool,
    /// Run even if the memory estimate exceeds `MemAvailable`.
    pub ignore_memory_estimate: bool,
    /// A write failure to inject into one output file (fault-injection tests; `None` in use).
    pub write_fault: Option<WriteFault>,
}

/// Column names of `cells.csv` (`rbsm run`).
pub const CELLS_HEADER: [&str; 9] = [
    "model",
    "cell",
    "x_mm",
    "y_mm",
    "area_mm2",
    "boundary",
    "u_mm",
    "v_mm",
    "theta_rad",
];

/// Column names of `cells.csv` written by `rbsm mesh`.
pub const MESH_CELLS_HEADER: [&str; 5] = ["cell", "x_mm", "y_mm", "area_mm2", "boundary"];
/// Columns of `nuclei.csv` (`rbsm mesh`), the format `[tessellation] kind = "points"` reads:
/// coordinates in the shortest text that reads back to the same bits, so that the file gives
/// the same tessellation bit for bit.
pub const NUCLEI_HEADER: [&str; 3] = ["x_mm", "y_mm", "boundary"];

/// Column names of `contact_points.csv` of a linear run: [`CONTACT_POINTS_HEADER`] then the
/// recovered stress (`rbsm_solver::recovery`; empty for a kinematics without a recovery).
pub const CONTACT_POINTS_REC_HEADER: [&str; 22] = {
    let mut h = [""; 22];
    let mut k = 0;
    while k < CONTACT_POINTS_HEADER.len() {
        h[k] = CONTACT_POINTS_HEADER[k];
        k += 1;
    }
    h[19] = "sigma_xx_rec_mpa";
    h[20] = "sigma_yy_rec_mpa";
    h[21] = "sigma_xy_rec_mpa";
    h
};

/// Column names of `triangles.csv`.
pub const TRIANGLES_HEADER: [&str; 4] = ["tri", "cell_a", "cell_b", "cell_c"];

/// Column names of `reactions.csv`.
pub const REACTIONS_HEADER: [&str; 5] =
    ["model", "part", "component", "prescribed_mm", "reaction_n"];

/// The time of one phase.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhaseRecord {
    /// Phase name (`nuclei`, `tessellate`, `factorize`, `write contact_points.csv`, …).
    pub phase: String,
    /// The kinematics, for per-kinematics phases.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// The phases of a command and their times, named on a [`Progress`] while they run (what
/// `summary.json` records as `phases`).
#[derive(Debug)]
pub struct Phases<'p> {
    records: Vec<PhaseRecord>,
    progress: &'p Progress,
}

impl<'p> Phases<'p> {
    /// No phases yet; each is named on `progress` while it runs.
    pub fn new(progress: &'p Progress) -> Self {
        Self {
            records: Vec::new(),
            progress,
        }
    }

    /// Runs `f` as the phase `phase` (of kinematics `model`) and records its time.
    pub fn time<T>(&mut self, phase: &str, model: Option<&str>, f: impl FnOnce() -> T) -> T {
        self.progress.begin(&label(phase, model));
        let t = Instant::now();
        let r = f();
        self.progress.end();
        self.record(phase, model, t.elapsed().as_secs_f64());
        r
    }

    /// Records a phase timed elsewhere.
    pub fn record(&mut self, phase: &str, model: Option<&str>, seconds: f64) {
        self.records.push(PhaseRecord {
            phase: phase.to_owned(),
            model: model.map(str::to_owned),
            seconds,
        });
    }

    /// The phases recorded so far, in order.
    pub fn records(&self) -> &[PhaseRecord] {
        &self.records
    }
}

fn label(phase: &str, model: Option<&str>) -> String {
    match model {
        Some(m) => format!("{phase} [{m}]"),
        None => phase.to_owned(),
    }
}

/// Counts of the tessellation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Counts {
    /// Cells (= nuclei).
    pub cells: usize,
    /// Cells whose nucleus is on the boundary.
    pub boundary_cells: usize,
    /// Delaunay triangles.
    pub triangles: usize,
    /// Voronoi facets.
    pub facets: usize,
    /// Area of the model, the polygon through the boundary nuclei (mm²).
    pub area_mm2: f64,
}

/// What one kinematics' solve produced.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelSummary {
    /// The kinematics.
    pub id: String,
    /// DOFs.
    pub dofs: usize,
    /// Free (unknown) DOFs.
    pub free_dofs: usize,
    /// Stored entries of the factorized matrix (the free-DOF stiffness, or the augmented matrix
    /// when `form` is `augmented`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stiffness_entries: Option<usize>,
    /// Stored values of the Cholesky or LDLᵀ factor (none for LU).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub factor_values: Option<usize>,
    /// The linear system factorized: `assembled` (the stiffness) or `augmented` (the
    /// quasi-definite form with the cells' pressures as unknowns, the RBSM with λ > 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub form: Option<&'static str>,
    /// Contact points (when computed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_points: Option<usize>,
    /// Relative residual of the solve.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub residual: Option<f64>,
    /// The steps of an incremental analysis.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub incremental: Option<IncrementalSummary>,
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// `rbsm`.
    pub program: &'static str,
    /// Its version.
    pub version: &'static str,
    /// `run` or `mesh`.
    pub command: &'static str,
    /// The case file as given.
    pub case_file: String,
    /// Worker threads.
    pub threads: usize,
    /// Tessellation counts.
    pub counts: Counts,
    /// One entry per kinematics.
    pub models: Vec<ModelSummary>,
    /// Seconds per phase, in order.
    pub phases: Vec<PhaseRecord>,
    /// Seconds from start to the summary.
    pub total_seconds: f64,
    /// The memory estimate and the peak resident memory (`VmHWM`, MB).
    pub memory: MemorySummary,
    /// The files written, besides `summary.json`.
    pub files: Vec<String>,
    /// The case with every default filled in.
    pub resolved_case: Case,
}

/// Memory in `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MemorySummary {
    /// The estimate made before the run.
    pub estimate: MemoryEstimate,
    /// `VmHWM` when the summary was written (MB).
    pub peak_mb: Option<f64>,
}

/// What a command reports on stdout.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Lines to print.
    pub lines: Vec<String>,
    /// The output folder written, if any.
    pub folder: Option<PathBuf>,
}

/// Reads and validates a case file (no nuclei yet), checking the memory estimate of `stage`
/// before the domain is built.
///
/// # Errors
/// [`CliError::Read`], [`CliError::Syntax`] and those of [`load_case`].
fn load(
    case_path: &Path,
    stage: Stage,
    opts: &Options,
) -> Result<(Problem, MemoryEstimate), CliError> {
    let text = std::fs::read_to_string(case_path).map_err(|source| CliError::Read {
        path: case_path.to_path_buf(),
        source,
    })?;
    let mut case = Case::from_toml(&text, &case_path.display().to_string())?;
    let case_dir = case_path.parent().unwrap_or_else(|| Path::new(""));
    case.read_points(case_dir)?;
    load_case(&case, stage, opts)
}

/// Validates a parsed case (its points file read by [`Case::read_points`]; no nuclei yet),
/// checking the memory estimate of `stage` before the domain is built: what every command does
/// once the file is read, and what the Python module does with a case from text or a dict.
///
/// # Errors
/// [`CliError::TooLarge`] and those of [`Problem::try_new`].
pub fn load_case(
    case: &Case,
    stage: Stage,
    opts: &Options,
) -> Result<(Problem, MemoryEstimate), CliError> {
    let mut estimate = None;
    let problem = Problem::try_new_gated(case, opts.kinematics.as_deref(), |case, models| {
        let fp = match stage {
            Stage::Mesh => memory::GEOMETRY,
            // Newton's consistent tangent is non-symmetric for every kinematics (sparse LU).
            _ if !case.analysis.is_linear() => memory::LU,
            _ => models
                .iter()
                .map(|m| memory::footprint(m.as_ref(), case.material.nu))
                .max_by(|a, b| a.bytes_per_cell.total_cmp(&b.bytes_per_cell))
                .unwrap_or(memory::GEOMETRY),
        };
        let cells = case.estimated_cells();
        estimate = Some(memory::check(
            cells,
            fp,
            analysis_mb(case, models, cells),
            opts.ignore_memory_estimate,
        )?);
        Ok(())
    })?;
    Ok((problem, estimate.expect("the gate ran")))
}

/// The memory an incremental analysis holds beyond its matrices ([`memory::analysis_mb`]), 0
/// for a linear one.
pub(crate) fn analysis_mb(case: &Case, models: &[Box<dyn Kinematics>], cells: f64) -> f64 {
    let Some(a) = case.analysis.incremental() else {
        return 0.0;
    };
    let per_cell = models
        .iter()
        .map(|m| m.dof_components().len())
        .max()
        .unwrap_or(3) as f64;
    let sequential = (a.control == crate::case::ControlSpec::Sequential).then(|| {
        let d = rbsm_cracking::sequential::SequentialOptions::default();
        let max_drop = a.max_drop.unwrap_or(d.max_drop);
        // The saw-tooth's levels: the damage and stress levels, the halvings of the stress down
        // to 1e-4 f_t, and the levels that keep every drop within max_drop down to the cap
        // 1 - 1e-12 (ln 1e12 = 27.6).
        let teeth = a.teeth_damage.unwrap_or(d.teeth_damage) as f64
            + a.teeth_stress.unwrap_or(d.teeth_stress) as f64
            + 14.0
            + 27.7 / max_drop.ln();
        (teeth, a.max_update.unwrap_or(d.max_update) as f64)
    });
    memory::analysis_mb(a.max_steps as f64, sequential, cells, cells * per_cell)
}

/// The memory estimate `rbsm run` makes for a case (without refusing it): what `summary.json`
/// records, for a caller that wants it without running the case.
///
/// # Errors
/// Those of reading and validating the case, up to the estimate.
pub fn memory_estimate(case_path: &Path, opts: &Options) -> Result<MemoryEstimate, CliError> {
    let opts = Options {
        ignore_memory_estimate: true,
        ..opts.clone()
    };
    load(case_path, Stage::Run, &opts).map(|(_, m)| m)
}

/// The counts of `summary.json`.
pub fn counts(tess: &Tessellation) -> Counts {
    Counts {
        cells: tess.cell_count(),
        boundary_cells: (0..tess.cell_count() as u32)
            .filter(|&c| tess.is_boundary_cell(CellId(c)))
            .count(),
        triangles: tess.triangles().len(),
        facets: tess.facets().len(),
        area_mm2: tess.area(),
    }
}

fn restraint(
    kin: &dyn Kinematics,
    tess: &Tessellation,
    bcs: &BoundaryConditions,
) -> Result<(), CliError> {
    let free = rbsm_solver::free_rigid_modes(kin, tess, bcs.prescribed());
    if free.is_empty() {
        Ok(())
    } else {
        Err(solve_error(
            kin.id(),
            SolverError::Unrestrained { rigid_modes: free },
        ))
    }
}

fn solve_error(id: &str, e: SolverError) -> CliError {
    let hint = match &e {
        SolverError::Unrestrained { .. } => {
            "; prescribe enough displacements to hold the body (for example `v = 0` at one nucleus against the translation along y, or a second nucleus against the rotation)"
        }
        SolverError::NoFreeDofs => "; leave some DOFs free",
        SolverError::Inaccurate { residual } if !residual.is_finite() => {
            "; the residual is not finite: the solution overflowed double precision (the modulus, the loads or the prescribed values are too large or too small for these units)"
        }
        _ => "",
    };
    CliError::Solve {
        kinematics: id.to_owned(),
        source: e,
        hint: hint.to_owned(),
    }
}

/// Everything `check`, `mesh` and `run` share up to the boundary conditions.
struct Prepared {
    problem: Problem,
    tess: Tessellation,
    applied: Vec<AppliedCondition>,
    bcs: Vec<BoundaryConditions>,
    /// One per kinematics for an incremental analysis (`check` and `run`).
    loadings: Option<Vec<Loading>>,
    memory: MemoryEstimate,
    folder: Option<OutputFolder>,
}

/// How far a command goes, which decides its memory estimate and what [`build`] sets up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// `rbsm check`: everything but the solve.
    Check,
    /// `rbsm mesh`: the geometry only (no conditions).
    Mesh,
    /// `rbsm run`: everything.
    Run,
}

fn prepare(
    case_path: &Path,
    out: Option<&Path>,
    stage: Stage,
    opts: &Options,
    phases: &mut Phases<'_>,
) -> Result<Prepared, CliError> {
    let (problem, memory) = phases.time("read case", None, || load(case_path, stage, opts))?;
    // The output folder before the expensive work, so that an unwritable one fails at once.
    let folder = out
        .map(|o| OutputFolder::create_with_fault(o, opts.write_fault.clone()))
        .transpose()?;
    let (tess, applied, bcs, loadings) = build(&problem, stage, phases)?;
    Ok(Prepared {
        problem,
        tess,
        applied,
        bcs,
        loadings,
        memory,
        folder,
    })
}

/// The nuclei, the tessellation, the conditions on it and the boundary conditions of every
/// kinematics (checked against rigid motion), and for an incremental analysis its set-up: what
/// `check`, `mesh`, `run` and each seed of `ensemble` share after the case is read.
pub fn build(problem: &Problem, stage: Stage, phases: &mut Phases<'_>) -> Result<Built, CliError> {
    let nuclei = phases.time("nuclei", None, || problem.nuclei())?;
    let tess = phases.time("tessellate", None, || problem.tessellate(&nuclei))?;
    drop(nuclei);
    let (applied, bcs, loadings) = if stage == Stage::Mesh {
        (Vec::new(), Vec::new(), None)
    } else {
        let applied = phases.time("conditions", None, || problem.apply_conditions(&tess))?;
        let bcs = phases.time("restraint", None, || {
            problem
                .models
                .iter()
                .map(|kin| {
                    let bcs = boundary_conditions(kin.as_ref(), &tess, &applied)?;
                    restraint(kin.as_ref(), &tess, &bcs)?;
                    Ok(bcs)
                })
                .collect::<Result<Vec<_>, CliError>>()
        })?;
        let loadings = match problem.case.analysis.incremental() {
            Some(spec) => Some(phases.time("analysis", None, || {
                problem
                    .models
                    .iter()
                    .zip(&bcs)
                    .map(|(kin, bcs)| incremental::set_up(problem, spec, kin.as_ref(), &tess, bcs))
                    .collect::<Result<Vec<_>, CliError>>()
            })?),
            None => None,
        };
        (applied, bcs, loadings)
    };
    Ok((tess, applied, bcs, loadings))
}

/// What [`build`] makes: the tessellation, the applied conditions, the boundary conditions of
/// each kinematics and, for an incremental analysis, the loading of each.
pub type Built = (
    Tessellation,
    Vec<AppliedCondition>,
    Vec<BoundaryConditions>,
    Option<Vec<Loading>>,
);

/// The boundary tags of cell `c`, joined with `;` (empty for an interior cell), as the CSVs
/// write them.
pub fn tags_text(tess: &Tessellation, c: CellId) -> String {
    tess.cell_tags(c)
        .iter()
        .map(|p| tess.domain().part(*p).name.as_str())
        .collect::<Vec<_>>()
        .join(";")
}

/// `rbsm check`: validates the case without solving.
///
/// # Errors
/// Every validation error of the case (see the module docs).
pub fn check(case_path: &Path, opts: &Options) -> Result<Report, CliError> {
    let progress = Progress::new(!opts.quiet);
    let mut phases = Phases::new(&progress);
    let p = prepare(case_path, None, Stage::Check, opts, &mut phases)?;
    let c = counts(&p.tess);
    let mut lines = vec![format!(
        "{}: valid; {} cells ({} on the boundary), {} triangles, area {:.6e} mm²; memory estimate {:.0} MB",
        case_path.display(),
        c.cells,
        c.boundary_cells,
        c.triangles,
        c.area_mm2,
        p.memory.estimate_mb
    )];
    for a in &p.applied {
        lines.push(format!(
            "  {}: {} {}{}",
            a.label,
            a.cells.len(),
            if a.cells.len() == 1 {
                "nucleus"
            } else {
                "nuclei"
            },
            if a.forces.is_empty() {
                String::new()
            } else {
                format!(", {} loaded", a.forces.len())
            }
        ));
    }
    for (k, (kin, bcs)) in p.problem.models.iter().zip(&p.bcs).enumerate() {
        let prescribed = bcs.prescribed().iter().filter(|v| v.is_some()).count();
        lines.push(format!(
            "  {}: {} DOFs, {} prescribed; restrained against rigid motion",
            kin.id(),
            kin.dof_count(&p.tess),
            prescribed
        ));
        if let (Some(spec), Some(loadings)) =
            (p.problem.case.analysis.incremental(), p.loadings.as_ref())
        {
            lines.push(incremental::describe(kin.as_ref(), spec, &loadings[k]));
        }
    }
    Ok(Report {
        lines,
        folder: None,
    })
}

/// Writes `triangles.csv`.
///
/// # Errors
/// [`CliError::Output`] if it cannot be written.
pub fn write_triangles(tess: &Tessellation, folder: &OutputFolder) -> Result<(), CliError> {
    let mut s = folder.csv("triangles.csv", &TRIANGLES_HEADER)?;
    let tris = tess.triangles();
    s.write_rows(tris.len(), |t| {
        let n = tris[t].nodes;
        vec![t.into(), n[0].0.into(), n[1].0.into(), n[2].0.into()]
    })?;
    s.finish()?;
    Ok(())
}

/// Writes `summary.json`.
///
/// # Errors
/// [`CliError::Output`] if it cannot be written.
pub fn write_summary(folder: &OutputFolder, summary: &Summary) -> Result<(), CliError> {
    let mut text = serde_json::to_string_pretty(summary)
        .map_err(|e| CliError::output(folder.target().join("summary.json"), e))?;
    text.push('\n');
    folder.write_file("summary.json", text.as_bytes())
}

/// `rbsm mesh`: the nuclei and the tessellation only: `cells.csv` (geometry columns),
/// `nuclei.csv` (to be read back with `[tessellation] kind = "points"`), `triangles.csv`, `mesh.vtu` if asked, `summary.json`.
///
/// # Errors
/// Validation errors of the geometry, [`CliError::Output`].
pub fn mesh(case_path: &Path, out: &Path, opts: &Options) -> Result<Report, CliError> {
    let progress = Progress::new(!opts.quiet);
    let mut phases = Phases::new(&progress);
    let p = prepare(case_path, Some(out), Stage::Mesh, opts, &mut phases)?;
    let folder = p.folder.expect("mesh has an output folder");
    let tess = &p.tess;
    let mut files = Vec::new();
    let aggregates = p.problem.aggregates.as_deref();
    let (cell_phase, cell_aggregate) = crate::meso::cell_phase_indices(tess, aggregates);
    phases.time("write cells.csv", None, || -> Result<(), CliError> {
        let header: Vec<&str> = match aggregates {
            Some(_) => MESH_CELLS_HEADER
                .iter()
                .chain(&crate::meso::CELL_PHASE_COLUMNS)
                .copied()
                .collect(),
            None => MESH_CELLS_HEADER.to_vec(),
        };
        let mut s = folder.csv("cells.csv", &header)?;
        s.write_rows(tess.cell_count(), |i| {
            let c = CellId(i as u32);
            let x = tess.nucleus(c);
            let mut row = vec![
                i.into(),
                x.x.into(),
                x.y.into(),
                tess.cell_area(c).into(),
                tags_text(tess, c).into(),
            ];
            if aggregates.is_some() {
                row.extend(crate::meso::cell_phase_fields(
                    cell_phase[i],
                    cell_aggregate[i],
                ));
            }
            row
        })?;
        s.finish()?;
        Ok(())
    })?;
    files.push("cells.csv".to_owned());
    if let Some(aggregates) = aggregates {
        phases.time("write aggregates.csv", None, || {
            crate::meso::write_aggregates(&folder, aggregates)
        })?;
        files.push("aggregates.csv".to_owned());
    }
    phases.time("write nuclei.csv", None, || -> Result<(), CliError> {
        let mut s = folder.csv("nuclei.csv", &NUCLEI_HEADER)?;
        s.write_rows(tess.cell_count(), |i| {
            let c = CellId(i as u32);
            let x = tess.nucleus(c);
            vec![
                Field::Exact(x.x),
                Field::Exact(x.y),
                tags_text(tess, c).into(),
            ]
        })?;
        s.finish()?;
        Ok(())
    })?;
    files.push("nuclei.csv".to_owned());
    if p.problem.case.output.triangles {
        phases.time("write triangles.csv", None, || {
            write_triangles(tess, &folder)
        })?;
        files.push("triangles.csv".to_owned());
    }
    if p.problem.case.output.vtu {
        phases.time("write mesh.vtu", None, || -> Result<(), CliError> {
            let mut g = rbsm_solver::vtk::cell_grid(tess);
            let n = tess.cell_count();
            g.add_cell_data("cell", 1, (0..n).map(|c| c as f64).collect())?;
            g.add_cell_data("area_mm2", 1, tess.cell_areas().to_vec())?;
            if aggregates.is_some() {
                crate::meso::add_phase_data(&mut g, &cell_phase, &cell_aggregate)?;
            }
            folder.write_grid(&g, "mesh.vtu")
        })?;
        files.push("mesh.vtu".to_owned());
    }
    if p.problem.case.output.svg {
        let title = p.problem.case.title.clone().unwrap_or_default();
        phases.time("write mesh.svg", None, || {
            let phase = aggregates.map(|_| cell_phase.as_slice());
            folder.write_file("mesh.svg", mesh_svg_with(tess, &title, phase).as_bytes())
        })?;
        files.push("mesh.svg".to_owned());
    }
    let summary = Summary {
        program: "rbsm",
        version: env!("CARGO_PKG_VERSION"),
        command: "mesh",
        case_file: case_path.display().to_string(),
        threads: rayon::current_num_threads(),
        counts: counts(tess),
        models: Vec::new(),
        phases: phases.records.clone(),
        total_seconds: progress.elapsed(),
        memory: MemorySummary {
            estimate: p.memory,
            peak_mb: memory::peak_resident_mb(),
        },
        files,
        resolved_case: p.problem.case.clone(),
    };
    write_summary(&folder, &summary)?;
    let target = folder.commit()?;
    Ok(Report {
        lines: vec![format!(
            "{} cells, {} triangles; wrote {}",
            summary.counts.cells,
            summary.counts.triangles,
            target.display()
        )],
        folder: Some(target),
    })
}

/// The tessellation's cells coloured by their size $\sqrt A$ (logarithmic scale from the smallest
/// to the largest, dark blue to yellow) with a legend, over the boundary, about 800 px on the
/// longer side.
pub fn mesh_svg(tess: &Tessellation, title: &str) -> String {
    mesh_svg_with(tess, title, None)
}

/// [`mesh_svg`], or with `phase` (one per cell: 0 mortar, 1 aggregate) the cells coloured by
/// their phase, mortar light grey and aggregates brown, with that legend.
pub fn mesh_svg_with(tess: &Tessellation, title: &str, phase: Option<&[usize]>) -> String {
    use std::fmt::Write as _;
    let n = tess.cell_count();
    let polygons: Vec<Vec<Point2>> = (0..n)
        .map(|c| tess.cell_polygon(CellId(c as u32)))
        .collect();
    let ext = polygons.iter().flatten().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |e, p| (e.0.min(p.x), e.1.max(p.x), e.2.min(p.y), e.3.max(p.y)),
    );
    let (wx, wy) = ((ext.1 - ext.0).max(1e-12), (ext.3 - ext.2).max(1e-12));
    let scale = 800.0 / wx.max(wy);
    let (m, top, bottom) = (10.0, 30.0, 30.0);
    let (w, h) = (wx * scale + 2.0 * m, wy * scale + top + bottom);
    let px = |p: Point2| (m + (p.x - ext.0) * scale, top + (ext.3 - p.y) * scale);
    let sizes: Vec<f64> = tess
        .cell_areas()
        .iter()
        .map(|a| a.max(0.0).sqrt())
        .collect();
    let lo = sizes
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .max(1e-300);
    let hi = sizes.iter().copied().fold(0.0, f64::max).max(lo);
    // Five stops from dark blue through teal and green to yellow.
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let colour = |x: f64| {
        let t = if hi > lo {
            ((x.max(lo).ln() - lo.ln()) / (hi.ln() - lo.ln())).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let f = t * (STOPS.len() - 1) as f64;
        let k = (f.floor() as usize).min(STOPS.len() - 2);
        let u = f - k as f64;
        let (a, b) = (STOPS[k], STOPS[k + 1]);
        let mix = |p: f64, q: f64| (p + u * (q - p)).round() as u8;
        format!(
            "#{:02x}{:02x}{:02x}",
            mix(a.0, b.0),
            mix(a.1, b.1),
            mix(a.2, b.2)
        )
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}" font-family="DejaVu Sans, Arial, Helvetica, sans-serif">"#
    );
    let _ = writeln!(
        out,
        r##"<rect width="100%" height="100%" fill="#ffffff"/>"##
    );
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="20" font-size="14" text-anchor="middle" font-weight="bold">{}</text>"#,
        0.5 * w,
        crate::incremental::xml_escape(title)
    );
    let _ = writeln!(
        out,
        r##"<g class="cells" data-count="{n}" stroke="#ffffff" stroke-width="0.3" stroke-linejoin="round">"##
    );
    for (c, (poly, size)) in polygons.iter().zip(&sizes).enumerate() {
        let mut d = String::new();
        for (k, p) in poly.iter().enumerate() {
            let (x, y) = px(*p);
            let _ = write!(d, "{}{x:.2},{y:.2}", if k == 0 { 'M' } else { 'L' });
        }
        let fill = match phase {
            Some(ph) => crate::meso::PHASE_COLOURS[ph[c].min(1)].to_owned(),
            None => colour(*size),
        };
        let _ = writeln!(out, r#"<path d="{d}Z" fill="{fill}"/>"#);
    }
    let _ = writeln!(out, "</g>");
    let mut d = String::new();
    let segments = tess.all_boundary_segments();
    for s in segments {
        let (a, b) = (px(s.a), px(s.b));
        let _ = write!(d, "M{:.2},{:.2}L{:.2},{:.2}", a.0, a.1, b.0, b.1);
    }
    let _ = writeln!(
        out,
        r##"<g class="outline" fill="none" stroke="#000000" stroke-width="1"><path d="{d}"/></g>"##
    );
    let (lx, ly, lw) = (m, h - 22.0, 200.0);
    if let Some(ph) = phase {
        // The legend: the phases' colours and cell counts.
        let mut x = lx;
        for (k, name) in crate::meso::PHASE_NAMES.iter().enumerate() {
            let count = ph.iter().filter(|&&p| p == k).count();
            let _ = writeln!(
                out,
                r#"<rect x="{x:.2}" y="{ly:.1}" width="14" height="10" fill="{}"/><text x="{:.1}" y="{:.1}" font-size="12">{name} ({count} cells)</text>"#,
                crate::meso::PHASE_COLOURS[k],
                x + 18.0,
                ly + 9.5
            );
            x += 180.0;
        }
        let _ = writeln!(out, "</svg>");
        return out;
    }
    // The legend: the colour ramp from the smallest to the largest cell size.
    for k in 0..40 {
        let t = (k as f64 + 0.5) / 40.0;
        let x = (lo.ln() + t * (hi.ln() - lo.ln())).exp();
        let _ = writeln!(
            out,
            r#"<rect x="{:.2}" y="{ly:.1}" width="{:.2}" height="10" fill="{}"/>"#,
            lx + lw * k as f64 / 40.0,
            lw / 40.0 + 0.05,
            colour(x)
        );
    }
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" font-size="12">cell size √A: {lo:.3} to {hi:.3} mm ({n} cells)</text>"#,
        lx + lw + 8.0,
        ly + 9.5,
    );
    let _ = writeln!(out, "</svg>");
    out
}

/// `rbsm run`: solves the case with each kinematics on one tessellation and writes the outputs
/// (one linear solve each, or an incremental analysis: see [`crate::incremental`]).
///
/// # Errors
/// Every validation error, [`CliError::Solve`], [`CliError::Incremental`],
/// [`CliError::Output`]; [`CliError::Stopped`] after the outputs were written if an incremental
/// analysis stopped early.
pub fn run(case_path: &Path, out: &Path, opts: &Options) -> Result<Report, CliError> {
    let progress = Progress::new(!opts.quiet);
    let mut phases = Phases::new(&progress);
    let p = prepare(case_path, Some(out), Stage::Run, opts, &mut phases)?;
    let folder = p.folder.as_ref().expect("run has an output folder");
    let mut files = Vec::new();
    let mut lines = Vec::new();

    if p.problem.case.output.triangles {
        phases.time("write triangles.csv", None, || {
            write_triangles(&p.tess, folder)
        })?;
        files.push("triangles.csv".to_owned());
    }
    let (models, stopped) = if p.loadings.is_some() {
        run_incremental(&p, folder, &mut phases, &progress, &mut files, &mut lines)?
    } else {
        let models = run_linear(&p, folder, &mut phases, &progress, &mut files, &mut lines)?;
        (models, None)
    };
    let summary = Summary {
        program: "rbsm",
        version: env!("CARGO_PKG_VERSION"),
        command: "run",
        case_file: case_path.display().to_string(),
        threads: rayon::current_num_threads(),
        counts: counts(&p.tess),
        models,
        phases: phases.records.clone(),
        total_seconds: progress.elapsed(),
        memory: MemorySummary {
            estimate: p.memory,
            peak_mb: memory::peak_resident_mb(),
        },
        files,
        resolved_case: p.problem.case.clone(),
    };
    write_summary(folder, &summary)?;
    let Prepared { folder, .. } = p;
    let target = folder.expect("run has an output folder").commit()?;
    progress.note(&format!("wrote {}", target.display()));
    if let Some((kinematics, steps, source, hint)) = stopped {
        return Err(CliError::Stopped {
            kinematics,
            steps,
            source: Box::new(source),
            folder: target,
            hint,
        });
    }
    lines.push(format!(
        "wrote {} in {:.2} s (peak memory {})",
        target.display(),
        summary.total_seconds,
        summary
            .memory
            .peak_mb
            .map_or("unknown".to_owned(), |m| format!("{m:.0} MB"))
    ));
    Ok(Report {
        lines,
        folder: Some(target),
    })
}

/// One linear solve of `kin` (pattern and ordering, assembly, factorization, solve) with its
/// summary (no contact points yet): what `run` and each seed of `ensemble` do per kinematics.
///
/// # Errors
/// [`CliError::Solve`] with the hint the command prints.
pub fn solve_linear(
    kin: &dyn Kinematics,
    tess: &Tessellation,
    law: &rbsm_material::ElasticLaw,
    bcs: &BoundaryConditions,
    progress: &Progress,
) -> Result<(Solution, ModelSummary), CliError> {
    let id = kin.id();
    progress.begin(&label("symbolic analysis (pattern, ordering)", Some(id)));
    let solver = StaticSolver::try_new(kin, tess, law, bcs, FillOrdering::default())
        .map_err(|e| solve_error(id, e));
    progress.end();
    let solver = solver?;
    progress.begin(&label("assemble, factorize, solve", Some(id)));
    let sol = solver
        .solve(kin, tess, law, bcs)
        .map_err(|e| solve_error(id, e));
    progress.end();
    let sol = sol?;
    let summary = ModelSummary {
        id: id.to_owned(),
        dofs: kin.dof_count(tess),
        free_dofs: solver.free_dofs(),
        stiffness_entries: Some(solver.matrix_entries()),
        factor_values: solver.factor_len(),
        form: Some(solver.form().name()),
        contact_points: None,
        residual: Some(sol.residual),
        incremental: None,
    };
    drop(solver);
    Ok((sol, summary))
}

/// One linear solve per kinematics, with `cells.csv`, `contact_points.csv`, `reactions.csv`
/// and the VTU files.
fn run_linear(
    p: &Prepared,
    folder: &OutputFolder,
    phases: &mut Phases<'_>,
    progress: &Progress,
    files: &mut Vec<String>,
    lines: &mut Vec<String>,
) -> Result<Vec<ModelSummary>, CliError> {
    let (tess, law) = (&p.tess, &p.problem.law);
    let output = p.problem.case.output.clone();
    let mut cells_csv = output
        .cells
        .then(|| folder.csv("cells.csv", &CELLS_HEADER))
        .transpose()?;
    let mut cps_csv = output
        .contact_points
        .then(|| folder.csv("contact_points.csv", &CONTACT_POINTS_REC_HEADER))
        .transpose()?;
    let mut reactions = CsvTable::new(&REACTIONS_HEADER);
    let mut models = Vec::new();

    for (kin, bcs) in p.problem.models.iter().zip(&p.bcs) {
        let kin = kin.as_ref();
        let id = kin.id();
        let (sol, mut summary) = solve_linear(kin, tess, law, bcs, progress)?;
        for (name, secs) in &sol.timings {
            phases.record(name, Some(id), *secs);
        }

        phases.time("reactions", Some(id), || {
            reaction_rows(
                kin,
                &p.applied,
                1.0,
                |c, comp| sol.reaction(c, comp),
                &mut reactions,
            )
        })?;
        if let Some(s) = cells_csv.as_mut() {
            phases.time("write cells.csv", Some(id), || {
                write_cells(s, kin, tess, &sol)
            })?;
        }
        if output.contact_points || output.vtu {
            let cps = phases.time("contact points", Some(id), || kin.contact_points(tess));
            summary.contact_points = Some(cps.len());
            if let Some(s) = cps_csv.as_mut() {
                phases.time("write contact_points.csv", Some(id), || {
                    write_contact_points(s, kin, tess, law, &cps, &sol.q)
                })?;
            }
            if output.vtu {
                phases.time("write vtu", Some(id), || -> Result<(), CliError> {
                    let states =
                        rbsm_solver::recovery::cp_states_recovered(kin, tess, law, &cps, &sol.q);
                    folder.write_grid(
                        &rbsm_solver::vtk::cells_vtu(kin, tess, &sol, &cps, &states)?,
                        &format!("{id}.cells.vtu"),
                    )?;
                    folder.write_grid(
                        &rbsm_solver::vtk::cps_vtu(&cps, &states)?,
                        &format!("{id}.cps.vtu"),
                    )
                })?;
                files.push(format!("{id}.cells.vtu"));
                files.push(format!("{id}.cps.vtu"));
            }
        }
        lines.push(format!(
            "{id}: {} cells, {} DOFs ({} free), {} form, relative residual {:.1e}",
            tess.cell_count(),
            summary.dofs,
            summary.free_dofs,
            summary.form.unwrap_or("assembled"),
            sol.residual
        ));
        models.push(summary);
    }
    if let Some(s) = cells_csv {
        s.finish()?;
        files.push("cells.csv".to_owned());
    }
    if let Some(s) = cps_csv {
        phases.time("close contact_points.csv", None, || s.finish())?;
        files.push("contact_points.csv".to_owned());
    }
    if output.reactions {
        folder.write_file("reactions.csv", reactions.as_str().as_bytes())?;
        files.push("reactions.csv".to_owned());
    }
    Ok(models)
}

/// The first kinematics whose incremental analysis stopped early: its id, its converged steps
/// and the solver's error.
type StoppedRun = Option<(
    String,
    usize,
    rbsm_cracking::incremental::IncrementalError,
    String,
)>;

/// The incremental analysis of each kinematics ([`crate::incremental`]), with `cells.csv` and
/// `reactions.csv` of the last converged states.
fn run_incremental(
    p: &Prepared,
    folder: &OutputFolder,
    phases: &mut Phases<'_>,
    progress: &Progress,
    files: &mut Vec<String>,
    lines: &mut Vec<String>,
) -> Result<(Vec<ModelSummary>, StoppedRun), CliError> {
    let tess = &p.tess;
    let output = p.problem.case.output.clone();
    let spec = p
        .problem
        .case
        .analysis
        .incremental()
        .expect("an incremental analysis");
    let loadings = p.loadings.as_ref().expect("set up by `prepare`");
    let aggregates = p.problem.aggregates.as_deref();
    let (cell_phase, cell_aggregate) = crate::meso::cell_phase_indices(tess, aggregates);
    let cells_header: Vec<&str> = match aggregates {
        Some(_) => CELLS_HEADER
            .iter()
            .chain(&crate::meso::CELL_PHASE_COLUMNS)
            .copied()
            .collect(),
        None => CELLS_HEADER.to_vec(),
    };
    let mut cells_csv = output
        .cells
        .then(|| folder.csv("cells.csv", &cells_header))
        .transpose()?;
    if let Some(aggregates) = aggregates {
        crate::meso::write_aggregates(folder, aggregates)?;
        files.push("aggregates.csv".to_owned());
    }
    let mut reactions = CsvTable::new(&REACTIONS_HEADER);
    let mut models = Vec::new();
    let mut stopped: StoppedRun = None;
    for ((kin, bcs), loading) in p.problem.models.iter().zip(&p.bcs).zip(loadings) {
        let kin = kin.as_ref();
        let id = kin.id();
        progress.begin(&label("incremental analysis", Some(id)));
        let t = Instant::now();
        let outcome =
            incremental::run_model(&p.problem, spec, kin, tess, bcs, loading, folder, progress);
        progress.end();
        let outcome = outcome?;
        phases.record("incremental analysis", Some(id), t.elapsed().as_secs_f64());
        for (name, secs) in &outcome.timings {
            phases.record(&format!("incremental {name}"), Some(id), *secs);
        }
        files.extend(outcome.files.iter().cloned());
        if let Some(s) = cells_csv.as_mut() {
            phases.time("write cells.csv", Some(id), || {
                incremental::cell_rows_with(
                    kin,
                    tess,
                    &outcome.last.q,
                    |c| tags_text(tess, c),
                    |i| match aggregates {
                        Some(_) => crate::meso::cell_phase_fields(cell_phase[i], cell_aggregate[i])
                            .to_vec(),
                        None => Vec::new(),
                    },
                    s,
                )
            })?;
        }
        let last = &outcome.last;
        reaction_rows(
            kin,
            &p.applied,
            last.load_factor,
            |cells, comp| incremental::last_reaction(bcs, last, cells, comp),
            &mut reactions,
        )?;
        let s = &outcome.summary;
        lines.push(format!(
            "{id}: {} cells, {} steps ({}), peak load {:.6e} N at step {}, dissipated {:.6e} N·mm, worst |balance error| {:.1e}",
            tess.cell_count(),
            s.steps,
            s.stop_reason,
            s.peak_load_n,
            s.peak_step,
            s.final_dissipated_nmm,
            s.worst_abs_balance_error
        ));
        if let Some(e) = outcome.error
            && stopped.is_none()
        {
            let damaged = outcome.damaged;
            let hint = incremental::stopped_hint(spec.control, &e, damaged);
            stopped = Some((id.to_owned(), s.steps, e, hint));
        }
        models.push(ModelSummary {
            id: id.to_owned(),
            dofs: kin.dof_count(tess),
            free_dofs: bcs.prescribed().iter().filter(|v| v.is_none()).count(),
            stiffness_entries: None,
            factor_values: None,
            form: None,
            contact_points: Some(outcome.last.history.len()),
            residual: None,
            incremental: Some(outcome.summary),
        });
    }
    if let Some(s) = cells_csv {
        s.finish()?;
        files.push("cells.csv".to_owned());
    }
    if output.reactions {
        folder.write_file("reactions.csv", reactions.as_str().as_bytes())?;
        files.push("reactions.csv".to_owned());
    }
    Ok((models, stopped))
}

/// One prescribed component of one displacement condition and its reaction: a row of
/// `reactions.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Reaction<'a> {
    /// The part (tag or named part) the condition is on.
    pub part: &'a str,
    /// The prescribed component.
    pub component: Component,
    /// The prescribed value times the scale, when it is the same on every cell of the part.
    pub prescribed: Option<f64>,
    /// The reaction $\sum(F^{\rm int} - F^{\rm ext})$ over the part (N; for θ, N·mm).
    pub value: f64,
}

/// One [`Reaction`] per prescribed component of each displacement condition that `kin` has a
/// DOF for: the prescribed value when it is the same on every cell of the part, times `scale`
/// (the load factor of an incremental run, 1 for a linear one), and `reaction(cells,
/// component)`, the reaction over the part.
pub fn reactions<'a>(
    kin: &dyn Kinematics,
    applied: &'a [AppliedCondition],
    scale: f64,
    reaction: impl Fn(&[CellId], Component) -> f64,
) -> Vec<Reaction<'a>> {
    let mut out = Vec::new();
    for a in applied {
        for (comp, values) in &a.fixes {
            if !kin.dof_components().contains(comp) {
                continue;
            }
            let prescribed = values
                .first()
                .copied()
                .filter(|v0| values.iter().all(|v| v == v0))
                .map(|v| scale * v);
            out.push(Reaction {
                part: &a.part,
                component: *comp,
                prescribed,
                value: reaction(&a.cells, *comp),
            });
        }
    }
    out
}

/// The [`reactions`] as rows of `reactions.csv` (the prescribed value empty where it is not
/// uniform).
///
/// # Errors
/// [`CliError::Output`] if a row cannot be formatted.
pub fn reaction_rows(
    kin: &dyn Kinematics,
    applied: &[AppliedCondition],
    scale: f64,
    reaction: impl Fn(&[CellId], Component) -> f64,
    table: &mut CsvTable,
) -> Result<(), CliError> {
    for r in reactions(kin, applied, scale, reaction) {
        table.push(
            "reactions.csv",
            vec![
                kin.id().into(),
                r.part.to_owned().into(),
                r.component.name().into(),
                r.prescribed.into(),
                r.value.into(),
            ],
        )?;
    }
    Ok(())
}

/// The `cells.csv` rows of one kinematics' linear solution.
///
/// # Errors
/// [`CliError::Output`] if they cannot be written.
pub fn write_cells(
    s: &mut CsvStream,
    kin: &dyn Kinematics,
    tess: &Tessellation,
    sol: &Solution,
) -> Result<(), CliError> {
    let has_theta = kin.dof_components().contains(&Component::Theta);
    s.write_rows(tess.cell_count(), |i| {
        let c = CellId(i as u32);
        let x = tess.nucleus(c);
        vec![
            kin.id().into(),
            i.into(),
            x.x.into(),
            x.y.into(),
            tess.cell_area(c).into(),
            tags_text(tess, c).into(),
            sol.value(c, Component::U).into(),
            sol.value(c, Component::V).into(),
            has_theta.then(|| sol.value(c, Component::Theta)).into(),
        ]
    })
}

/// The `contact_points.csv` rows of one kinematics' linear solution (`cps` its contact
/// points, `q` its DOFs), with the recovered stresses.
///
/// # Errors
/// [`CliError::Output`] if they cannot be written.
pub fn write_contact_points(
    s: &mut CsvStream,
    kin: &dyn Kinematics,
    tess: &Tessellation,
    law: &rbsm_material::ElasticLaw,
    cps: &[ContactPoint],
    q: &[f64],
) -> Result<(), CliError> {
    let t = law.thickness();
    let states = rbsm_solver::recovery::cp_states_recovered(kin, tess, law, cps, q);
    s.write_rows(cps.len(), |k| {
        let st = &states[k];
        let mut row = cp_row(kin.id(), k, &cps[k], st, t);
        match st.sigma_rec_xy {
            Some(r) => row.extend(r.map(Field::from)),
            None => row.extend([Field::Empty, Field::Empty, Field::Empty]),
        }
        row
    })
}

/// `rbsm list`: the registered kinematics with their parameters, the domain and hole kinds
/// with their boundary tags, the part selectors and the condition kinds.
pub fn list_text() -> String {
    let mut s = String::new();
    s.push_str("Kinematics ([kinematics] ids = [...], parameters in [kinematics.<id>]):\n");
    for e in rbsm_kinematics::registry() {
        s.push_str(&format!("  {}\n      {}\n", e.id, e.summary));
        if e.params.is_empty() {
            s.push_str("      (no parameters)\n");
        }
        for p in e.params {
            s.push_str(&format!(
                "      {} = {} (range [{}, {}]): {}\n",
                p.name, p.default, p.range.0, p.range.1, p.doc
            ));
        }
    }
    s.push_str(
        "\nDomains ([domain] kind = ...) and their boundary tags:\n\
         \x20 rectangle  min = [x, y], max = [x, y]       tags bottom, right, top, left\n\
         \x20 disc       centre = [x, y], radius = r      tag rim\n\
         \x20 polygon    vertices = [[x, y], ...]         tags edge0, edge1, ... (from the first vertex)\n\
         \nHoles ([[domain.holes]] kind = ...), hole k tagged hole<k>:\n\
         \x20 circle     centre, radius\n\
         \x20 polygon    vertices                         also hole<k>.edge0, ...\n\
         \x20 ellipse    centre, semi_axes = [a, b], angle_deg = 0, vertices = round(perimeter/s)\n\
         \x20                                             also hole<k>.edge0, ...\n\
         \nTessellations ([tessellation] kind = ...):\n\
         \x20 random     s, d_min = 0.8 s, seed = 1, boundary_margin = 0 (mm from the boundary line)\n\
         \x20            grading = \"none\" | \"auto\" (h <= 0.5 lfs near small features),\n\
         \x20            refine = [[tessellation.refine]] kind = circle | rectangle | polygon | band, each with s\n\
         \x20 lattice    s (a rectangle without holes)\n\
         \x20 points     file = \"nuclei.csv\" (relative to the case file): columns x_mm, y_mm and an\n\
         \x20            optional boundary (tags joined with ;), the format `rbsm mesh` writes\n\
         \nParts ([parts.<name>] kind = ...), beside the domain's tags:\n\
         \x20 line       point, direction, tol = 1e-9 s   boundary nuclei near the line\n\
         \x20 segment    a, b, tol = 1e-9 s               boundary nuclei near the segment\n\
         \x20 circle     centre, radius, tol = 1e-9 s     boundary nuclei near the circle\n\
         \x20 arc        of = <tag>, from_deg, to_deg, centre = the circle's\n\
         \x20 union      of = [<part>, ...]\n\
         \nConditions ([[conditions]] kind = ...; on = <part>, at = [x, y] for the nearest nucleus):\n\
         \x20 displacement  u, v, theta (any of them; mm, rad)\n\
         \x20 affine        a = [0, 0], B = [[Bxx, Bxy], [Byx, Byy]], components = [\"u\", \"v\"]\n\
         \x20 radial        centre, u_r (mm, outwards)\n\
         \x20 force         at, f = [Fx, Fy] (N), on optional\n\
         \x20 traction      on, t = [tx, ty] (MPa)\n\
         \x20 pressure      on, p (MPa, positive pushes into the body)\n\
         \nOutputs ([output]): cells, contact_points, triangles, reactions (default true), vtu (default false)\n\
         \nEnsembles ([ensemble], read by `rbsm ensemble --seeds A..B`):\n\
         \x20 probes = [[x, y], ...]      u, v of the nearest nucleus per seed\n\
         \x20 boundary_distance = 2       interior CPs: farther than this × s from the boundary\n\
         \x20 reference = { kind = \"uniform\", sigma = [sxx, syy, sxy] }\n\
         \x20           | { kind = \"kirsch\", centre, radius, remote, load = \"uniaxial-x\" | \"uniaxial-y\" | \"equal-biaxial\" }\n\
         \x20           | { kind = \"lame\", centre, inner_radius, outer_radius, p_inner, p_outer = 0 }\n\
         \nAnalyses ([analysis] kind = ...):\n\
         \x20 linear       one elastic solve (the default)\n\
         \x20 incremental  load steps, the conditions scaled by the load factor λ (λ = 1: the case's values):\n\
         \x20              control = \"load-factor\" | \"dissipation\" (N·mm per step)\n\
         \x20              | \"opening\" (a = [x, y], b = [x, y], component = \"u\" | \"v\")\n\
         \x20              | \"sequential\" (no steps: one CP damaged per event; teeth_damage = 20,\n\
         \x20                teeth_stress = 20, max_drop = 1.5, max_update = 240, delta = 0,\n\
         \x20                process_zone = none | factor ≥ 1),\n\
         \x20              step (not for sequential), max_step = step, final, stop_load_fraction = 0.01\n\
         \x20              (without final), max_steps = 10000, load = <part>, load_component = \"u\" | \"v\",\n\
         \x20              save_every = 10, implex = false (not for sequential),\n\
         \x20              local_control = false (dissipation only)\n\
         \nDamage laws ([material.damage] law = ..., with an incremental analysis):\n\
         \x20 lattice-damage  f_t (MPa), G_F (N/mm), coh = 2, ec = 10, softening = \"exponential\" | \"linear\"\n",
    );
    s.push_str(&format!(
        "      kinematics that can crack: {}\n",
        rbsm_cracking::incremental::cracking_kinematics()
    ));
    s
}
