//! `rbsm.run`, its `rbsm.Result` and each kinematics' `rbsm.ModelResult`, and `Result.write`,
//! which writes the files of `rbsm run`.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyIndexError, PyKeyError, PyRuntimeWarning};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rbsm_cli::CliError;
use rbsm_cli::incremental::{self, ModelOutcome};
use rbsm_cli::memory::{self, MemoryEstimate};
use rbsm_cli::output::OutputFolder;
use rbsm_cli::pipeline::{
    self, CELLS_HEADER, CONTACT_POINTS_REC_HEADER, MemorySummary, ModelSummary, Options,
    PhaseRecord, Phases, REACTIONS_HEADER, Stage, Summary,
};
use rbsm_cli::problem::AppliedCondition;
use rbsm_cli::progress::{Progress, Sink};
use rbsm_geometry::{CellId, Tessellation};
use rbsm_io::CsvTable;
use rbsm_kinematics::{Component, ContactPoint, CpState, Kinematics};
use rbsm_solver::{BoundaryConditions, Solution};

use crate::case::{PyCase, PyNuclei, kinematics_arg, with_nuclei};
use crate::mesh::{PyTessellation, array1, array2};
use crate::py_error;

/// What one kinematics' solve left for `Result.write`.
#[derive(Debug)]
enum Solved {
    Linear(Solution),
    Incremental(Box<ModelOutcome>),
}

/// Everything `Result.write` needs besides the case: the command's state after the solves.
#[derive(Debug)]
pub struct RunState {
    case: PyCase,
    kinematics: Option<Vec<String>>,
    tess: Arc<Tessellation>,
    applied: Vec<AppliedCondition>,
    bcs: Vec<BoundaryConditions>,
    memory: MemoryEstimate,
    phases: Vec<PhaseRecord>,
    total_seconds: f64,
    models: Vec<(Solved, ModelSummary)>,
    /// The per-step files of an incremental run, written while it ran.
    staging: Option<OutputFolder>,
}

/// One kinematics' arrays, filled without the GIL and handed to numpy without a copy.
#[derive(Debug, Default)]
struct Arrays {
    id: String,
    components: Vec<String>,
    dofs: Vec<f64>,
    residual: Option<f64>,
    cp_cells: Vec<i64>,
    cp_owner_tri: Vec<i64>,
    cp_positions: Vec<f64>,
    cp_normals: Vec<f64>,
    cp_areas: Vec<f64>,
    cp_strain: Vec<f64>,
    cp_stress_ntl: Vec<f64>,
    cp_stress: Vec<f64>,
    cp_stress_recovered: Option<Vec<f64>>,
    reaction_part: Vec<String>,
    reaction_component: Vec<String>,
    reaction_prescribed: Vec<f64>,
    reaction: Vec<f64>,
    steps: Option<Vec<rbsm_cracking::incremental::StepRecord>>,
    saved_steps: Vec<i64>,
    damage: Vec<f64>,
    kappa: Vec<f64>,
    cp_dissipated: Vec<f64>,
    summary_json: String,
    error: Option<String>,
}

fn fill_cps(a: &mut Arrays, cps: &[ContactPoint], states: &[CpState], thickness: f64) {
    let k = cps.len();
    a.cp_cells.reserve(2 * k);
    for (cp, st) in cps.iter().zip(states) {
        a.cp_cells
            .extend([i64::from(cp.cells[0].0), i64::from(cp.cells[1].0)]);
        a.cp_owner_tri.push(if cp.owner_tri.is_none() {
            -1
        } else {
            i64::from(cp.owner_tri.0)
        });
        a.cp_positions.extend([cp.x.x, cp.x.y]);
        a.cp_normals.extend([cp.normal.x, cp.normal.y]);
        a.cp_areas.push(cp.length * thickness);
        a.cp_strain
            .extend([st.eps_nlt[0], st.eps_nlt[2], st.eps_nlt[1]]);
        a.cp_stress_ntl
            .extend([st.sigma_nlt[0], st.sigma_nlt[2], st.sigma_nlt[1]]);
        a.cp_stress.extend(st.sigma_xy);
    }
    if states.iter().any(|s| s.sigma_rec_xy.is_some()) {
        a.cp_stress_recovered = Some(
            states
                .iter()
                .flat_map(|s| s.sigma_rec_xy.unwrap_or([f64::NAN; 3]))
                .collect(),
        );
    }
}

/// The rows of `reactions.csv` as arrays ([`pipeline::reactions`]), with NaN for a prescribed
/// value that is not the same on every cell of the part.
fn fill_reactions(
    a: &mut Arrays,
    kin: &dyn Kinematics,
    applied: &[AppliedCondition],
    scale: f64,
    reaction: impl Fn(&[CellId], Component) -> f64,
) {
    for r in pipeline::reactions(kin, applied, scale, reaction) {
        a.reaction_part.push(r.part.to_owned());
        a.reaction_component.push(r.component.name().to_owned());
        a.reaction_prescribed.push(r.prescribed.unwrap_or(f64::NAN));
        a.reaction.push(r.value);
    }
}

static STAGING: AtomicUsize = AtomicUsize::new(0);

/// The folder an incremental run writes its per-step files into until `Result.write`.
fn staging_target() -> PathBuf {
    std::env::temp_dir().join(format!(
        "rbsm-py-{}-{}",
        std::process::id(),
        STAGING.fetch_add(1, Ordering::Relaxed)
    ))
}

/// The solves of `rbsm run`, keeping what they return instead of writing it.
fn solve(
    case: &PyCase,
    opts: &Options,
    progress: &Progress,
) -> Result<(RunState, Vec<Arrays>), CliError> {
    let mut phases = Phases::new(progress);
    let (problem, memory) = phases.time("read case", None, || {
        pipeline::load_case(&case.case, Stage::Run, opts)
    })?;
    let (tess, applied, bcs, loadings) = pipeline::build(&problem, Stage::Run, &mut phases)?;
    let law = &problem.law;
    let t = law.thickness();
    let mut models = Vec::new();
    let mut arrays = Vec::new();
    let mut staging = None;
    match loadings {
        None => {
            for (kin, b) in problem.models.iter().zip(&bcs) {
                let kin = kin.as_ref();
                let id = kin.id();
                let (sol, mut summary) = pipeline::solve_linear(kin, &tess, law, b, progress)?;
                for (name, secs) in &sol.timings {
                    phases.record(name, Some(id), *secs);
                }
                let cps = phases.time("contact points", Some(id), || kin.contact_points(&tess));
                summary.contact_points = Some(cps.len());
                // The command computes these while it writes `contact_points.csv`.
                let states = phases.time("recovery", Some(id), || {
                    rbsm_solver::recovery::cp_states_recovered(kin, &tess, law, &cps, &sol.q)
                });
                let mut a = phases.time("arrays", Some(id), || {
                    let mut a = Arrays {
                        id: id.to_owned(),
                        dofs: sol.q.clone(),
                        residual: Some(sol.residual),
                        ..Arrays::default()
                    };
                    fill_cps(&mut a, &cps, &states, t);
                    fill_reactions(&mut a, kin, &applied, 1.0, |c, comp| sol.reaction(c, comp));
                    a
                });
                a.components = kin
                    .dof_components()
                    .iter()
                    .map(|c| c.name().to_owned())
                    .collect();
                a.summary_json = serde_json::to_string(&summary).unwrap_or_default();
                arrays.push(a);
                models.push((Solved::Linear(sol), summary));
            }
        }
        Some(mut loadings) => {
            let spec = problem
                .case
                .analysis
                .incremental()
                .expect("loadings come with an incremental analysis");
            let folder = OutputFolder::create(&staging_target())?;
            for ((kin, b), loading) in problem.models.iter().zip(&bcs).zip(&mut loadings) {
                let kin = kin.as_ref();
                let id = kin.id();
                loading.keep_states = true;
                progress.begin(&format!("incremental analysis [{id}]"));
                let start = Instant::now();
                let outcome = incremental::run_model(
                    &problem, spec, kin, &tess, b, loading, &folder, progress,
                );
                progress.end();
                let outcome = outcome?;
                phases.record(
                    "incremental analysis",
                    Some(id),
                    start.elapsed().as_secs_f64(),
                );
                for (name, secs) in &outcome.timings {
                    phases.record(&format!("incremental {name}"), Some(id), *secs);
                }
                let summary = ModelSummary {
                    id: id.to_owned(),
                    dofs: kin.dof_count(&tess),
                    free_dofs: b.prescribed().iter().filter(|v| v.is_none()).count(),
                    stiffness_entries: None,
                    factor_values: None,
                    form: None,
                    contact_points: Some(outcome.last.history.len()),
                    residual: None,
                    incremental: Some(outcome.summary.clone()),
                };
                let cps = kin.contact_points(&tess);
                let last = &outcome.last;
                let states = rbsm_cracking::incremental::final_cp_states(
                    kin,
                    &tess,
                    law,
                    &cps,
                    &last.history,
                    &last.q,
                );
                let mut a = Arrays {
                    id: id.to_owned(),
                    components: kin
                        .dof_components()
                        .iter()
                        .map(|c| c.name().to_owned())
                        .collect(),
                    dofs: last.q.clone(),
                    steps: Some(outcome.records.clone()),
                    summary_json: serde_json::to_string(&summary).unwrap_or_default(),
                    error: outcome.error.as_ref().map(ToString::to_string),
                    ..Arrays::default()
                };
                fill_cps(&mut a, &cps, &states, t);
                fill_reactions(&mut a, kin, &applied, last.load_factor, |c, comp| {
                    incremental::last_reaction(b, last, c, comp)
                });
                for k in &outcome.kept {
                    a.saved_steps.push(k.step as i64);
                    a.damage.extend(k.history.iter().map(|h| h.omega));
                    a.kappa.extend(k.history.iter().map(|h| h.kappa));
                    a.cp_dissipated.extend_from_slice(&k.dissipated_per_cp);
                }
                arrays.push(a);
                models.push((Solved::Incremental(Box::new(outcome)), summary));
            }
            staging = Some(folder);
        }
    }
    let state = RunState {
        case: case.clone(),
        kinematics: opts.kinematics.clone(),
        tess: Arc::new(tess),
        applied,
        bcs,
        memory,
        phases: phases.records().to_vec(),
        total_seconds: progress.elapsed(),
        models,
        staging,
    };
    Ok((state, arrays))
}

/// Writes the files of `rbsm run` for a finished run into `target`, atomically.
fn write_folder(st: &RunState, target: &Path) -> Result<PathBuf, CliError> {
    let folder = OutputFolder::create(target)?;
    let opts = Options {
        kinematics: st.kinematics.clone(),
        quiet: true,
        ignore_memory_estimate: true,
        write_fault: None,
    };
    let (problem, _) = pipeline::load_case(&st.case.case, Stage::Run, &opts)?;
    let tess = &*st.tess;
    let law = &problem.law;
    let output = problem.case.output.clone();
    let mut files = Vec::new();
    if output.triangles {
        pipeline::write_triangles(tess, &folder)?;
        files.push("triangles.csv".to_owned());
    }
    let mut cells_csv = output
        .cells
        .then(|| folder.csv("cells.csv", &CELLS_HEADER))
        .transpose()?;
    let mut reactions = CsvTable::new(&REACTIONS_HEADER);
    let incremental_run = st.staging.is_some();
    let mut cps_csv = (output.contact_points && !incremental_run)
        .then(|| folder.csv("contact_points.csv", &CONTACT_POINTS_REC_HEADER))
        .transpose()?;
    for ((kin, bcs), (solved, _)) in problem.models.iter().zip(&st.bcs).zip(&st.models) {
        let kin = kin.as_ref();
        let id = kin.id();
        match solved {
            Solved::Linear(sol) => {
                pipeline::reaction_rows(
                    kin,
                    &st.applied,
                    1.0,
                    |c, comp| sol.reaction(c, comp),
                    &mut reactions,
                )?;
                if let Some(s) = cells_csv.as_mut() {
                    pipeline::write_cells(s, kin, tess, sol)?;
                }
                if output.contact_points || output.vtu {
                    let cps = kin.contact_points(tess);
                    if let Some(s) = cps_csv.as_mut() {
                        pipeline::write_contact_points(s, kin, tess, law, &cps, &sol.q)?;
                    }
                    if output.vtu {
                        let states = rbsm_solver::recovery::cp_states_recovered(
                            kin, tess, law, &cps, &sol.q,
                        );
                        folder.write_grid(
                            &rbsm_solver::vtk::cells_vtu(kin, tess, sol, &cps, &states)?,
                            &format!("{id}.cells.vtu"),
                        )?;
                        folder.write_grid(
                            &rbsm_solver::vtk::cps_vtu(&cps, &states)?,
                            &format!("{id}.cps.vtu"),
                        )?;
                        files.push(format!("{id}.cells.vtu"));
                        files.push(format!("{id}.cps.vtu"));
                    }
                }
            }
            Solved::Incremental(outcome) => {
                let staging = st.staging.as_ref().expect("an incremental run is staged");
                for name in &outcome.files {
                    let path = staging.file(name);
                    let bytes = std::fs::read(&path).map_err(|e| CliError::output(&path, e))?;
                    folder.write_file(name, &bytes)?;
                }
                files.extend(outcome.files.iter().cloned());
                if let Some(s) = cells_csv.as_mut() {
                    incremental::cell_rows(
                        kin,
                        tess,
                        &outcome.last.q,
                        |c| pipeline::tags_text(tess, c),
                        s,
                    )?;
                }
                let last = &outcome.last;
                pipeline::reaction_rows(
                    kin,
                    &st.applied,
                    last.load_factor,
                    |cells, comp| incremental::last_reaction(bcs, last, cells, comp),
                    &mut reactions,
                )?;
            }
        }
    }
    if let Some(s) = cells_csv {
        s.finish()?;
        files.push("cells.csv".to_owned());
    }
    if let Some(s) = cps_csv {
        s.finish()?;
        files.push("contact_points.csv".to_owned());
    }
    if output.reactions {
        folder.write_file("reactions.csv", reactions.as_str().as_bytes())?;
        files.push("reactions.csv".to_owned());
    }
    let summary = Summary {
        program: "rbsm",
        version: env!("CARGO_PKG_VERSION"),
        command: "run",
        case_file: st.case.label.clone(),
        threads: rayon::current_num_threads(),
        counts: pipeline::counts(tess),
        models: st.models.iter().map(|(_, s)| s.clone()).collect(),
        phases: st.phases.clone(),
        total_seconds: st.total_seconds,
        memory: MemorySummary {
            estimate: st.memory,
            peak_mb: memory::peak_resident_mb(),
        },
        files,
        resolved_case: problem.case.clone(),
    };
    pipeline::write_summary(&folder, &summary)?;
    folder.commit()
}

/// One kinematics' results: numpy arrays, each made once (handed over from Rust without a
/// copy) and returned as is on every access. With `n` cells, `c` DOF components per cell and
/// `k` contact points (CPs):
///
/// * `dofs`: `(n, c)` float64, the DOFs of each cell in the order of `components`
///   (`("u", "v")` or `("u", "v", "theta")`; mm, rad); the last converged step of an
///   incremental run;
/// * `cp_cells` `(k, 2)` int64, `cp_owner_tri` `(k,)` int64 (-1 for a facet CP),
///   `cp_positions` `(k, 2)` float64 (mm), `cp_normals` `(k, 2)` float64, `cp_areas` `(k,)`
///   float64 (mm², length times thickness);
/// * `cp_strain` `(k, 3)` float64 (ε_N, ε_T, ε_L), `cp_stress_ntl` `(k, 3)` (σ_N, σ_T, σ_L,
///   MPa), `cp_stress` `(k, 3)` (σ_xx, σ_yy, σ_xy, MPa): the columns of `contact_points.csv`
///   (damaged stresses at the last step of an incremental run); `cp_stress_recovered` `(k, 3)`
///   float64 or None (a kinematics without a recovery, or an incremental run);
/// * `reactions`: a dict of the columns of `reactions.csv`: `part` and `component` (lists of
///   str), `prescribed_mm` and `reaction_n` (float64 arrays; NaN where the prescribed value
///   varies over the part);
/// * an incremental run only (None otherwise): `steps`, a dict of the columns of
///   `<id>.steps.csv` (`(s,)` arrays, from step 0, the unloaded state: int64 for `step`,
///   `n_damaged`, `n_cracked`, `iterations`, float64 otherwise; `pandas.DataFrame(m.steps)`
///   makes the table);
///   `saved_steps` `(p,)` int64, the steps with per-step files (every `save_every`, the peak
///   and the last); `damage`, `kappa`, `cp_dissipated`: `(p, k)` float64, ω, κ and the energy
///   dissipated (N·mm) of every CP at each saved step;
/// * `summary`: the kinematics' entry of `summary.json` (a dict); `error`: why an
///   incremental run stopped early (None if it did not).
#[pyclass(module = "rbsm", name = "ModelResult", frozen)]
pub struct PyModelResult {
    /// The kinematics' id.
    #[pyo3(get)]
    id: String,
    /// The DOF components of a cell, the columns of `dofs`.
    #[pyo3(get)]
    components: Vec<String>,
    /// `(n, c)` float64: each cell's DOFs (mm, rad), columns as `components`.
    #[pyo3(get)]
    dofs: Py<PyArray2<f64>>,
    /// The relative residual of a linear solve (None for an incremental run).
    #[pyo3(get)]
    residual: Option<f64>,
    /// `(k, 2)` int64: the two cells of each CP.
    #[pyo3(get)]
    cp_cells: Py<PyArray2<i64>>,
    /// `(k,)` int64: the triangle whose strain an FE-RBSM CP takes, -1 for a facet CP.
    #[pyo3(get)]
    cp_owner_tri: Py<PyArray1<i64>>,
    /// `(k, 2)` float64: CP positions (mm).
    #[pyo3(get)]
    cp_positions: Py<PyArray2<f64>>,
    /// `(k, 2)` float64: CP unit normals, from the first cell to the second.
    #[pyo3(get)]
    cp_normals: Py<PyArray2<f64>>,
    /// `(k,)` float64: CP areas (mm²), length times thickness.
    #[pyo3(get)]
    cp_areas: Py<PyArray1<f64>>,
    /// `(k, 3)` float64: (ε_N, ε_T, ε_L) at each CP.
    #[pyo3(get)]
    cp_strain: Py<PyArray2<f64>>,
    /// `(k, 3)` float64: (σ_N, σ_T, σ_L) at each CP (MPa).
    #[pyo3(get)]
    cp_stress_ntl: Py<PyArray2<f64>>,
    /// `(k, 3)` float64: the raw CP stress (σ_xx, σ_yy, σ_xy) (MPa).
    #[pyo3(get)]
    cp_stress: Py<PyArray2<f64>>,
    /// `(k, 3)` float64: the recovered stress (σ_xx, σ_yy, σ_xy) (MPa), or None.
    #[pyo3(get)]
    cp_stress_recovered: Option<Py<PyArray2<f64>>>,
    /// The columns of `reactions.csv` for this kinematics: `part`, `component`,
    /// `prescribed_mm`, `reaction_n`.
    #[pyo3(get)]
    reactions: Py<PyDict>,
    /// An incremental run's steps: the columns of `<id>.steps.csv` as arrays; else None.
    #[pyo3(get)]
    steps: Option<Py<PyDict>>,
    /// `(p,)` int64: the saved steps of an incremental run; else None.
    #[pyo3(get)]
    saved_steps: Option<Py<PyArray1<i64>>>,
    /// `(p, k)` float64: the damage ω of every CP at each saved step; else None.
    #[pyo3(get)]
    damage: Option<Py<PyArray2<f64>>>,
    /// `(p, k)` float64: the history variable κ of every CP at each saved step; else None.
    #[pyo3(get)]
    kappa: Option<Py<PyArray2<f64>>>,
    /// `(p, k)` float64: the energy each CP dissipated (N·mm) at each saved step; else None.
    #[pyo3(get)]
    cp_dissipated: Option<Py<PyArray2<f64>>>,
    /// The kinematics' entry of `summary.json`, a dict.
    #[pyo3(get)]
    summary: Py<PyAny>,
    /// Why an incremental run stopped before its end (None if it did not).
    #[pyo3(get)]
    error: Option<String>,
}

#[pymethods]
impl PyModelResult {
    fn __repr__(&self) -> String {
        format!("rbsm.ModelResult({:?})", self.id)
    }
}

fn model_result(py: Python<'_>, a: Arrays) -> PyResult<PyModelResult> {
    let nc = a.components.len().max(1);
    let k = a.cp_areas.len();
    let reactions = PyDict::new(py);
    reactions.set_item("part", a.reaction_part)?;
    reactions.set_item("component", a.reaction_component)?;
    reactions.set_item("prescribed_mm", array1(py, a.reaction_prescribed))?;
    reactions.set_item("reaction_n", array1(py, a.reaction))?;
    let steps = match &a.steps {
        Some(records) => {
            let d = PyDict::new(py);
            let col_i = |f: fn(&rbsm_cracking::incremental::StepRecord) -> i64| {
                array1(py, records.iter().map(f).collect::<Vec<i64>>())
            };
            let col_f = |f: fn(&rbsm_cracking::incremental::StepRecord) -> f64| {
                array1(py, records.iter().map(f).collect::<Vec<f64>>())
            };
            d.set_item("step", col_i(|r| r.step as i64))?;
            d.set_item("load_factor", col_f(|r| r.load_factor))?;
            d.set_item("control", col_f(|r| r.control))?;
            d.set_item("reaction_n", col_f(|r| r.load))?;
            d.set_item("displacement_mm", col_f(|r| r.displacement))?;
            d.set_item("work_nmm", col_f(|r| r.work))?;
            d.set_item("elastic_energy_nmm", col_f(|r| r.elastic_energy))?;
            d.set_item("dissipated_nmm", col_f(|r| r.dissipated))?;
            d.set_item("n_damaged", col_i(|r| r.n_damaged as i64))?;
            d.set_item("n_cracked", col_i(|r| r.n_cracked as i64))?;
            d.set_item("iterations", col_i(|r| r.iterations as i64))?;
            d.set_item("nonconservative_nmm", col_f(|r| r.nonconservative))?;
            d.set_item("balance_error", col_f(|r| r.balance_error))?;
            d.set_item("snap_nmm", col_f(|r| r.snap_loss))?;
            Some(d.unbind())
        }
        None => None,
    };
    let incremental = a.steps.is_some();
    let per_step = |v: Vec<f64>| -> PyResult<Option<Py<PyArray2<f64>>>> {
        if !incremental {
            return Ok(None);
        }
        let p = a.saved_steps.len();
        let _ = p;
        Ok(Some(array2(py, v, k.max(1))?.unbind()))
    };
    let json = py.import("json")?;
    let summary = json
        .call_method1("loads", (a.summary_json.as_str(),))?
        .unbind();
    Ok(PyModelResult {
        dofs: array2(py, a.dofs, nc)?.unbind(),
        residual: a.residual,
        cp_cells: array2(py, a.cp_cells, 2)?.unbind(),
        cp_owner_tri: array1(py, a.cp_owner_tri).unbind(),
        cp_positions: array2(py, a.cp_positions, 2)?.unbind(),
        cp_normals: array2(py, a.cp_normals, 2)?.unbind(),
        cp_areas: array1(py, a.cp_areas).unbind(),
        cp_strain: array2(py, a.cp_strain, 3)?.unbind(),
        cp_stress_ntl: array2(py, a.cp_stress_ntl, 3)?.unbind(),
        cp_stress: array2(py, a.cp_stress, 3)?.unbind(),
        cp_stress_recovered: a
            .cp_stress_recovered
            .map(|v| array2(py, v, 3).map(Bound::unbind))
            .transpose()?,
        reactions: reactions.unbind(),
        steps,
        saved_steps: incremental.then(|| array1(py, a.saved_steps.clone()).unbind()),
        damage: per_step(a.damage)?,
        kappa: per_step(a.kappa)?,
        cp_dissipated: per_step(a.cp_dissipated)?,
        summary,
        error: a.error,
        id: a.id,
        components: a.components,
    })
}

/// The result of `rbsm.run`: one `rbsm.ModelResult` per kinematics, in the case's order
/// (`result["fe-rbsm"]`, `result[0]`, `for m in result`), the shared `tessellation`, and
/// `write(folder)` for the files of `rbsm run`.
#[pyclass(module = "rbsm", name = "Result", frozen)]
pub struct RunResult {
    state: RunState,
    models: Vec<Py<PyModelResult>>,
    tessellation: Py<PyTessellation>,
}

#[pymethods]
impl RunResult {
    /// The kinematics run, in order.
    #[getter]
    fn kinematics(&self) -> Vec<String> {
        self.models.iter().map(|m| m.get().id.clone()).collect()
    }

    /// The `rbsm.ModelResult` of each kinematics, in order.
    #[getter]
    fn models(&self, py: Python<'_>) -> Vec<Py<PyModelResult>> {
        self.models.iter().map(|m| m.clone_ref(py)).collect()
    }

    /// The tessellation every kinematics ran on (an `rbsm.Tessellation`).
    #[getter]
    fn tessellation(&self, py: Python<'_>) -> Py<PyTessellation> {
        self.tessellation.clone_ref(py)
    }

    /// `True` for an incremental (cracking) analysis.
    #[getter]
    fn incremental(&self) -> bool {
        self.state.staging.is_some()
    }

    /// The phases and their seconds, as `summary.json` records them: a list of
    /// `(phase, kinematics or None, seconds)`.
    #[getter]
    fn phases(&self) -> Vec<(String, Option<String>, f64)> {
        self.state
            .phases
            .iter()
            .map(|p| (p.phase.clone(), p.model.clone(), p.seconds))
            .collect()
    }

    /// Seconds from the start of the run to the end of the last solve.
    #[getter]
    fn seconds(&self) -> f64 {
        self.state.total_seconds
    }

    /// Writes the files `rbsm run` writes for this case into `folder` (a str or
    /// `os.PathLike`), atomically, with the command's rules: `cells.csv`,
    /// `contact_points.csv`, `reactions.csv`, `triangles.csv`, the VTU files if
    /// `[output] vtu`, the per-step files of an incremental run and `summary.json`
    /// (`case_file` is the case's `source`). An existing folder is replaced only if it is
    /// empty or an earlier rbsm output. Returns the folder's path as a str; raises `OSError`
    /// if it cannot be written.
    fn write(&self, py: Python<'_>, folder: PathBuf) -> PyResult<String> {
        py.detach(|| write_folder(&self.state, &folder))
            .map(|p| p.display().to_string())
            .map_err(py_error)
    }

    /// A `meshio.Mesh` of one kinematics' result (default the first): `what="cells"`, the
    /// cells as polygons with `displacement_mm`, `theta_rad` (if the kinematics has θ) and, for
    /// an incremental run, `omega_max` (the largest ω of each cell's CPs at the last saved
    /// step) as cell data; `what="cps"`, the contact points as vertices with their normals,
    /// areas, strains, stresses (and ω, κ) as point data. Needs meshio (`pip install meshio`).
    #[pyo3(signature = (kinematics = None, what = "cells"))]
    fn to_meshio<'py>(
        slf: &Bound<'py, Self>,
        kinematics: Option<&Bound<'py, PyAny>>,
        what: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        slf.py()
            .import("rbsm._meshio")?
            .call_method1("result_to_meshio", (slf, kinematics, what))
    }

    fn __len__(&self) -> usize {
        self.models.len()
    }

    fn __getitem__(&self, py: Python<'_>, key: &Bound<'_, PyAny>) -> PyResult<Py<PyModelResult>> {
        if let Ok(i) = key.extract::<isize>() {
            let n = self.models.len() as isize;
            let j = if i < 0 { i + n } else { i };
            if j < 0 || j >= n {
                return Err(PyIndexError::new_err(format!(
                    "index {i} out of range for {n} kinematics"
                )));
            }
            return Ok(self.models[j as usize].clone_ref(py));
        }
        let id: String = key.extract()?;
        self.models
            .iter()
            .find(|m| m.get().id == id)
            .map(|m| m.clone_ref(py))
            .ok_or_else(|| {
                PyKeyError::new_err(format!(
                    "`{id}` was not run; the result has {}",
                    self.models
                        .iter()
                        .map(|m| m.get().id.clone())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })
    }

    fn __iter__(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let list = pyo3::types::PyList::new(py, self.models.iter().map(|m| m.clone_ref(py)))?;
        Ok(list.try_iter()?.into_any().unbind())
    }

    fn __repr__(&self) -> String {
        format!(
            "rbsm.Result({:?}, kinematics=[{}], cells={})",
            self.state.case.label,
            self.models
                .iter()
                .map(|m| format!("{:?}", m.get().id))
                .collect::<Vec<_>>()
                .join(", "),
            self.state.tess.cell_count()
        )
    }
}

/// How `run` reports progress.
enum ProgressMode {
    Silent,
    Stderr,
    Callback(Py<PyAny>),
}

/// Solves a case as `rbsm run` does, with the same validation and messages, and returns an
/// `rbsm.Result` of numpy arrays instead of writing files (`Result.write(folder)` writes
/// them). One linear solve per kinematics, or the load steps of an incremental analysis
/// (`[analysis] kind = "incremental"`).
///
/// * `kinematics`: a str (comma-separated) or a list of str replacing the case's
///   `[kinematics] ids` (see `rbsm.kinematics()`);
/// * `nuclei`: an `rbsm.Nuclei` replacing the case's `[tessellation]`;
/// * `progress`: None or False (silent), True (the command's progress lines on stderr), or
///   a callable called with each line (str): a phase starting (`"<phase> ..."`) and ending
///   (`"<phase> done in <s> s"`), each step of an incremental run. An exception it raises
///   is re-raised when the run ends;
/// * `ignore_memory_estimate`: run even if the estimate exceeds the available memory.
///
/// The GIL is released during the solves (other Python threads run meanwhile; Ctrl-C is
/// seen when the run ends). Raises `CaseError` with the command's message. An incremental
/// run that stops early after some converged steps returns its result (the model's `error`
/// says why) and warns with `RuntimeWarning`, where the command would fail after writing.
#[pyfunction]
#[pyo3(signature = (case, kinematics = None, nuclei = None, progress = None, ignore_memory_estimate = false))]
pub fn run(
    py: Python<'_>,
    case: &PyCase,
    kinematics: Option<&Bound<'_, PyAny>>,
    nuclei: Option<&PyNuclei>,
    progress: Option<&Bound<'_, PyAny>>,
    ignore_memory_estimate: bool,
) -> PyResult<RunResult> {
    let case = with_nuclei(case, nuclei);
    let opts = Options {
        kinematics: kinematics_arg(kinematics)?,
        quiet: true,
        ignore_memory_estimate,
        write_fault: None,
    };
    let mode = match progress {
        None => ProgressMode::Silent,
        Some(p) if p.is_none() => ProgressMode::Silent,
        Some(p) if p.is_callable() => ProgressMode::Callback(p.clone().unbind()),
        Some(p) => {
            if p.is_truthy()? {
                ProgressMode::Stderr
            } else {
                ProgressMode::Silent
            }
        }
    };
    let stderr = matches!(mode, ProgressMode::Stderr);
    let failure: Arc<Mutex<Option<PyErr>>> = Arc::new(Mutex::new(None));
    let sink: Option<Sink> = match mode {
        ProgressMode::Callback(cb) => {
            let failure = Arc::clone(&failure);
            Some(Arc::new(move |line: &str| {
                Python::attach(|py| {
                    if let Err(e) = cb.call1(py, (line,)) {
                        let mut f = failure.lock().unwrap_or_else(|p| p.into_inner());
                        if f.is_none() {
                            *f = Some(e);
                        }
                    }
                });
            }))
        }
        ProgressMode::Stderr | ProgressMode::Silent => None,
    };
    let solved = py.detach(|| {
        let progress = match sink {
            Some(s) => Progress::with_sink(s),
            None => Progress::new(stderr),
        };
        solve(&case, &opts, &progress)
    });
    if let Some(e) = failure.lock().unwrap_or_else(|p| p.into_inner()).take() {
        return Err(e);
    }
    let (state, arrays) = solved.map_err(py_error)?;
    let mut models = Vec::with_capacity(arrays.len());
    for a in arrays {
        if let Some(e) = &a.error {
            let msg = format!(
                "rbsm.run: the incremental analysis of `{}` stopped early: {e}; the result holds its converged steps",
                a.id
            );
            let cmsg = std::ffi::CString::new(msg).unwrap_or_default();
            PyErr::warn(py, &py.get_type::<PyRuntimeWarning>(), &cmsg, 1)?;
        }
        models.push(Py::new(py, model_result(py, a)?)?);
    }
    let tessellation = Py::new(
        py,
        PyTessellation {
            tess: Arc::clone(&state.tess),
        },
    )?;
    Ok(RunResult {
        state,
        models,
        tessellation,
    })
}
