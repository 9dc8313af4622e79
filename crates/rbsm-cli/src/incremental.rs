//! The incremental (cracking) analysis of `rbsm run`: `[analysis] kind = "incremental"`.
//!
//! The case's `[[conditions]]` are the reference load: their prescribed displacements and forces
//! are scaled by the load factor $\lambda$ ($\lambda = 1$ is the case's values), and the control
//! (`load-factor`; `opening`: the relative displacement of two nuclei; `dissipation`: the
//! dissipated energy) grows step by step ([`rbsm_cracking::incremental::run`]). Every contact point follows the `[material.damage]` law;
//! without one the run is elastic (a law whose strength is never reached).
//!
//! # Outputs, per kinematics `<id>`
//! * `<id>.steps.csv`: step 0, the unloaded state (every column 0, so that a curve plots from
//!   the origin), then one row per converged step ([`STEPS_HEADER`]): the load factor, the
//!   controlled quantity, the load $P$ (the reaction of the `load` part, summed over its nuclei,
//!   in `load_component`, N), the displacement $\delta$ (the mean of that component over the
//!   part, mm), the work, stored and dissipated energies (N·mm), the damaged ($\omega > 0$) and
//!   cracked ($\omega > 0.5$) CP counts, the iterations, the work of the non-symmetric part of the
//!   secant stiffness and the relative energy balance error $(W - U - D - N)/W$;
//! * per saved step (every `save_every` steps, the peak-load step and the last step):
//!   `<id>.cps.<step>.csv` ([`CPS_STEP_HEADER`]: the columns of `contact_points.csv` with the
//!   damaged stresses, then $\omega$, $\kappa$, the crack opening $w = \omega\kappa l$ with $l$
//!   the distance of the CP's two nuclei, and the energy the CP dissipated), if
//!   `[output] contact_points`; `<id>.cells.<step>.vtu` (displacement, rotation, the largest
//!   $\omega$ of the cell's CPs) and `<id>.cps.<step>.vtu` (stresses, $\omega$, $\kappa$, $w$) if
//!   `[output] vtu`, with the ParaView collection `<id>.pvd` listing them (`timestep` = the step
//!   number; part 0 the cells, part 1 the CPs);
//! * `<id>.cracks.svg`: the facets of the CPs with $\omega > 0.5$ at the last step (FE-RBSM: the
//!   half-facets, edge midpoint to circumcentre), stroke width and opacity growing with $\omega$,
//!   over the outline of the model;
//! * `cells.csv` and `reactions.csv` (if asked) hold the last converged state;
//!   `contact_points.csv` is not written (the per-step CP files replace it).
//!
//! A step that does not converge after some steps have: the outputs up to the last converged
//! step are written, the other kinematics run, and the command fails naming the step
//! ([`CliError::Stopped`]). A failure before the first converged step writes nothing
//! ([`CliError::Incremental`]).

use std::fmt::Write as _;

use rbsm_cracking::condensed::{ProcessZone, ZoneReport};
use rbsm_cracking::incremental::{
    self, Control, IncrementalError, IncrementalOptions, StepRecord, StepState,
};
use rbsm_cracking::sequential::{self, SequentialOptions};
use rbsm_geometry::{CellId, Point2, Tessellation};
use rbsm_io::{Field, UnstructuredGrid};
use rbsm_kinematics::{Component, ContactPoint, DofId, Kinematics};
use rbsm_material::CpMaterials;
use rbsm_material::{CpHistory, DamageLaw, ElasticLaw, Softening};
use rbsm_solver::BoundaryConditions;
use serde::Serialize;
use std::sync::Arc;

use crate::case::{ControlSpec, IncrementalSpec, UvComponent};
use crate::cp_table::{CONTACT_POINTS_HEADER, cp_row};
use crate::error::CliError;
use crate::num;
use crate::output::{CsvStream, OutputFolder};
use crate::problem::Problem;
use crate::progress::Progress;

/// Column names of `<id>.steps.csv`.
pub const STEPS_HEADER: [&str; 14] = [
    "step",
    "load_factor",
    "control",
    "reaction_n",
    "displacement_mm",
    "work_nmm",
    "elastic_energy_nmm",
    "dissipated_nmm",
    "n_damaged",
    "n_cracked",
    "iterations",
    "nonconservative_nmm",
    "balance_error",
    "snap_nmm",
];

/// The columns `<id>.cps.<step>.csv` adds to those of `contact_points.csv`.
pub const CPS_DAMAGE_COLUMNS: [&str; 4] = ["omega", "kappa", "w_mm", "dissipated_nmm"];

/// Column names of `<id>.cps.<step>.csv`: [`CONTACT_POINTS_HEADER`] then
/// [`CPS_DAMAGE_COLUMNS`].
pub const CPS_STEP_HEADER: [&str; 23] = {
    let mut h = [""; 23];
    let mut k = 0;
    while k < 19 {
        h[k] = CONTACT_POINTS_HEADER[k];
        k += 1;
    }
    while k < 23 {
        h[k] = CPS_DAMAGE_COLUMNS[k - 19];
        k += 1;
    }
    h
};

/// The damage above which a CP counts as cracked (and is drawn in `<id>.cracks.svg`).
pub const CRACKED: f64 = 0.5;

/// The contact law of an elastic incremental run (no `[material.damage]`): a lattice damage law
/// whose tensile strength ($10^{60}$ MPa) is never reached, with a fracture energy
/// ($10^{150}$ N/mm) that keeps every CP far from a snap-back; $\omega$ stays 0.
pub fn elastic_contact_law() -> DamageLaw {
    DamageLaw::try_new(1e60, 1e150, 2.0, 10.0, Softening::Exponential)
        .expect("valid constants of the elastic contact law")
}

fn component(c: UvComponent) -> Component {
    match c {
        UvComponent::U => Component::U,
        UvComponent::V => Component::V,
    }
}

fn point(p: [f64; 2]) -> Point2 {
    Point2::new(p[0], p[1])
}

/// An incremental analysis of one kinematics, set up on the tessellation.
#[derive(Debug, Clone)]
pub struct Loading {
    /// The solver's options (control, steps, stop criteria, load and displacement DOFs).
    pub options: IncrementalOptions,
    /// With `control = "sequential"`: the sequentially linear solver's options (these, not
    /// `options`, drive the run).
    pub sequential: Option<SequentialOptions>,
    /// The nuclei of the load part.
    pub load_cells: Vec<CellId>,
    /// The two nuclei of an `opening` control, `[a, b]`.
    pub opening: Option<[CellId; 2]>,
    /// The longest CP that carries the law, as the law sees it (the distance of its two
    /// nuclei, mm).
    pub longest_cp: f64,
    /// The longest CP the damage law admits without a snap-back (mm), with a damage law.
    pub max_length: Option<f64>,
    /// Keep the CP state of every saved step in memory ([`ModelOutcome::kept`]); false for the
    /// command, which writes them to files only; the Python module sets it.
    pub keep_states: bool,
}

/// The CP state of one saved step, kept in memory when [`Loading::keep_states`] is set.
#[derive(Debug, Clone)]
pub struct KeptStep {
    /// The step.
    pub step: usize,
    /// The CP histories ($\kappa$, $\omega$).
    pub history: Vec<CpHistory>,
    /// The energy each CP dissipated (N·mm).
    pub dissipated_per_cp: Vec<f64>,
}

/// Sets up `spec` for `kin` under `bcs`: selects the load part and the opening's nuclei, and
/// checks that no CP would snap back under the damage law.
///
/// # Errors
/// [`CliError::UnknownPart`], [`CliError::EmptySelection`] (the load part),
/// [`CliError::CannotCrack`], [`CliError::Invalid`] (both ends of an opening at one nucleus, a
/// CP too long for the damage law), [`CliError::Condition`] (a component the kinematics lacks).
pub fn set_up(
    problem: &Problem,
    spec: &IncrementalSpec,
    kin: &dyn Kinematics,
    tess: &Tessellation,
    bcs: &BoundaryConditions,
) -> Result<Loading, CliError> {
    let id = kin.id();
    let crack = kin.cracking().ok_or_else(|| CliError::CannotCrack {
        kinematics: id.to_owned(),
        known: incremental::cracking_kinematics(),
    })?;
    let dof = |what: &str, c: CellId, comp: Component| -> Result<DofId, CliError> {
        bcs.dof_id(c, comp).map_err(|source| CliError::Condition {
            context: format!("[analysis] {what} for `{id}`"),
            source,
        })
    };
    nothing_loaded(kin, tess, bcs, spec)?;
    let load_cells = problem.select(tess, &spec.load, "[analysis] load")?;
    let comp = component(spec.load_component);
    let mut load = Vec::with_capacity(load_cells.len());
    for &c in &load_cells {
        load.push(dof("load", c, comp)?);
    }
    let n = load.len() as f64;
    let (control, opening) = match spec.control {
        ControlSpec::LoadFactor | ControlSpec::Sequential => (Control::LoadFactor, None),
        ControlSpec::Dissipation => (Control::Dissipation, None),
        ControlSpec::Opening => {
            // `Case::resolved` made sure that a, b and the component are there.
            let (pa, pb) = (spec.a.unwrap_or_default(), spec.b.unwrap_or_default());
            let s = tess.mean_cell_size();
            for (key, p) in [("a", pa), ("b", pb)] {
                let outside = -tess.signed_distance(point(p));
                if outside > s {
                    return Err(CliError::invalid(
                        format!("[analysis] {key}"),
                        format!(
                            "{key} = {} is {} mm outside the body, farther than the cell size s = {} mm: its nearest nucleus would stand for a point that is not in the model; put `a` and `b` inside the body, on both sides of where the crack opens",
                            num::xy(p),
                            num::g(outside),
                            num::g(s)
                        ),
                    ));
                }
            }
            let ca = tess.nearest_cell(point(pa), None).expect("cells");
            let cb = tess.nearest_cell(point(pb), None).expect("cells");
            if ca == cb {
                return Err(CliError::invalid(
                    "[analysis] a, b",
                    format!(
                        "a = {} and b = {} are both nearest to nucleus {ca}: choose points farther apart than the cell size s = {} mm",
                        num::xy(pa),
                        num::xy(pb),
                        num::g(s)
                    ),
                ));
            }
            let oc = component(spec.component.unwrap_or(UvComponent::V));
            (
                Control::Combination(vec![
                    (dof("component", cb, oc)?, 1.0),
                    (dof("component", ca, oc)?, -1.0),
                ]),
                Some([ca, cb]),
            )
        }
    };
    // `Case::resolved` made sure that a step is there unless the control is sequential.
    let step = spec.step.unwrap_or(1.0);
    let mut options = IncrementalOptions::new(control, step);
    options.max_step = spec.max_step.unwrap_or(step);
    options.final_value = spec.final_value;
    options.stop_load_fraction = spec.stop_load_fraction;
    options.max_steps = spec.max_steps;
    options.implex = spec.implex.unwrap_or(options.implex);
    options.local_control = spec.local_control.unwrap_or(options.local_control);
    options.displacement = load.iter().map(|&d| (d, 1.0 / n)).collect();
    options.load = load.into_iter().map(|d| (d, 1.0)).collect();
    let sequential = (spec.control == ControlSpec::Sequential).then(|| {
        let defaults = SequentialOptions::default();
        SequentialOptions {
            teeth_damage: spec.teeth_damage.unwrap_or(defaults.teeth_damage),
            teeth_stress: spec.teeth_stress.unwrap_or(defaults.teeth_stress),
            max_drop: spec.max_drop.unwrap_or(defaults.max_drop),
            max_update: spec.max_update.unwrap_or(defaults.max_update),
            delta: spec.delta.unwrap_or(defaults.delta),
            condense: spec.process_zone.map(|factor| ProcessZone {
                factor,
                ..ProcessZone::default()
            }),
            final_value: spec.final_value,
            stop_load_fraction: spec.stop_load_fraction,
            max_events: spec.max_steps,
            load: options.load.clone(),
            displacement: options.displacement.clone(),
            ..defaults
        }
    });

    // The solver's own check, before any step: every CP that carries the law (an FE-RBSM
    // half-facet of negative length stays elastic) must not snap back.
    let cps = kin.contact_points(tess);
    let lengths = crack.law_lengths(tess, &cps);
    let carries: Vec<bool> = cps.iter().map(|cp| crack.carries_damage(cp)).collect();
    let longest_cp = lengths
        .iter()
        .zip(&carries)
        .filter(|(_, c)| **c)
        .fold(0.0f64, |m, (&l, _)| m.max(l));
    let mut max_length = None;
    // A mesostructure: each CP's phase or interface law and stiffness.
    let phases = match (&problem.phase_table, &problem.aggregates) {
        (Some(table), Some(aggregates)) => {
            let (phase, _) = crate::meso::cell_phase_indices(tess, Some(aggregates));
            Some(crate::meso::cp_materials(
                table,
                problem.law.e(),
                kin,
                tess,
                &phase,
            )?)
        }
        _ => None,
    };
    if let Some(single) = &problem.damage {
        let e_n = crack.normal_modulus(&problem.law);
        let mut shortest_max = f64::INFINITY;
        for (k, &l) in lengths.iter().enumerate() {
            let (damage, e_k) = match &phases {
                Some(m) => (m.law(k), m.stiffness[k] * e_n),
                None => (single, e_n),
            };
            shortest_max = shortest_max.min(damage.max_length(e_k));
            if carries[k] {
                damage.check_length(k, l, e_k).map_err(|e| {
                    CliError::invalid(format!("[material.damage] for `{id}`"), e.to_string())
                })?;
            }
        }
        max_length = Some(shortest_max);
    }
    options.phases = phases.clone();
    let sequential = sequential.map(|o| SequentialOptions { phases, ..o });
    Ok(Loading {
        options,
        sequential,
        load_cells,
        opening,
        longest_cp,
        max_length,
        keep_states: false,
    })
}

/// Refuses a reference load that strains no contact point: no force (of a force, traction or
/// pressure condition) and prescribed values that are all 0, or together a rigid motion
/// $u = a - \omega(y - y_c)$, $v = b + \omega(x - x_c)$, $\theta = \omega$ (a least-squares fit
/// whose largest misfit is below $10^{-9}$ of the largest value).
///
/// # Errors
/// [`CliError::NothingLoaded`].
pub fn nothing_loaded(
    kin: &dyn Kinematics,
    tess: &Tessellation,
    bcs: &BoundaryConditions,
    spec: &IncrementalSpec,
) -> Result<(), CliError> {
    if bcs.forces().iter().any(|&f| f != 0.0) {
        return Ok(());
    }
    let comps = kin.dof_components();
    let nc = comps.len();
    // (cell, component, value) of every prescribed DOF.
    let fixed: Vec<(usize, Component, f64)> = bcs
        .prescribed()
        .iter()
        .enumerate()
        .filter_map(|(d, p)| p.map(|v| (d / nc, comps[d % nc], v)))
        .collect();
    let largest = fixed.iter().fold(0.0f64, |m, f| m.max(f.2.abs()));
    let refuse = |why: &str| {
        Err(CliError::NothingLoaded {
            why: why.to_owned(),
            load: spec.load.clone(),
            component: component(spec.load_component).name().to_owned(),
        })
    };
    if largest == 0.0 {
        return refuse(
            "every prescribed value is 0, and no force, traction or pressure is applied",
        );
    }
    // The rigid motion nearest the prescribed values, in coordinates centred on their nuclei
    // and scaled by their extent (unknowns a, b and ω L).
    let nuclei: Vec<Point2> = fixed
        .iter()
        .map(|f| tess.nucleus(CellId(f.0 as u32)))
        .collect();
    let n = nuclei.len() as f64;
    let (xc, yc) = (
        nuclei.iter().map(|p| p.x).sum::<f64>() / n,
        nuclei.iter().map(|p| p.y).sum::<f64>() / n,
    );
    let l = nuclei
        .iter()
        .map(|p| (p.x - xc).hypot(p.y - yc))
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    let row = |(c, p): (Component, Point2)| -> [f64; 3] {
        match c {
            Component::U => [1.0, 0.0, -(p.y - yc) / l],
            Component::V => [0.0, 1.0, (p.x - xc) / l],
            _ => [0.0, 0.0, 1.0 / l],
        }
    };
    let mut ata = [[0.0f64; 3]; 3];
    let mut aty = [0.0f64; 3];
    for (f, p) in fixed.iter().zip(&nuclei) {
        let r = row((f.1, *p));
        for i in 0..3 {
            aty[i] += r[i] * f.2;
            for j in 0..3 {
                ata[i][j] += r[i] * r[j];
            }
        }
    }
    // Ridge-regularised: a direction the prescribed DOFs do not see takes 0.
    let trace = ata[0][0] + ata[1][1] + ata[2][2];
    for (i, r) in ata.iter_mut().enumerate() {
        r[i] += 1e-12 * trace;
    }
    let Some(x) = solve3(ata, aty) else {
        return Ok(());
    };
    let misfit = fixed
        .iter()
        .zip(&nuclei)
        .map(|(f, p)| {
            let r = row((f.1, *p));
            (r[0] * x[0] + r[1] * x[1] + r[2] * x[2] - f.2).abs()
        })
        .fold(0.0f64, f64::max);
    if misfit <= 1e-9 * largest {
        return refuse(
            "the prescribed values together move the body rigidly, and no force, traction or pressure is applied",
        );
    }
    Ok(())
}

/// The solution of a 3 × 3 system by Cramer's rule, if its determinant is not 0.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if !(d.is_finite() && d != 0.0) {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = a;
        for i in 0..3 {
            m[i][k] = b[i];
        }
        *xk = det(m) / d;
    }
    Some(x)
}

/// What to change when the secant matrix of an incremental analysis is singular.
pub const SINGULAR_HINT: &str = "; the incremental solver factorizes the assembled secant stiffness (Cholesky where it is symmetric), which round-off can break for a very slender body even where a linear run (no `[analysis]`) of the same mesh solves: try kinematics `fe-rbsm` or `spring-network`, or a shorter body";

/// The hint of [`CliError::Stopped`]: what to change after a run stopped by `error` under
/// `control`, with `damaged` CPs at its last converged step.
pub fn stopped_hint(control: ControlSpec, error: &IncrementalError, damaged: usize) -> String {
    match (control, error) {
        (ControlSpec::LoadFactor, IncrementalError::StepTooSmall { .. }) if damaged > 0 => {
            "; past the peak, the load and the displacement of a long or slender body both fall as a crack opens (a snap-back), which load-factor control cannot follow: use control = \"dissipation\" (or \"opening\", or \"sequential\")".into()
        }
        (_, IncrementalError::StepTooSmall { .. }) => "; try a smaller `step`".into(),
        (_, IncrementalError::Solver(rbsm_solver::SolverError::Singular { .. })) => {
            "; the cracks may have cut the body through".into()
        }
        _ => String::new(),
    }
}

/// One line of `rbsm check` on a set-up analysis.
pub fn describe(kin: &dyn Kinematics, spec: &IncrementalSpec, l: &Loading) -> String {
    let control = match (spec.control, l.opening) {
        (ControlSpec::Opening, Some([a, b])) => format!(
            "opening {}(nucleus {b}) - {}(nucleus {a})",
            component(spec.component.unwrap_or(UvComponent::V)).name(),
            component(spec.component.unwrap_or(UvComponent::V)).name()
        ),
        _ => spec.control.name().to_owned(),
    };
    let lengths = match l.max_length {
        Some(m) => format!(
            "longest CP {:.4} mm (the damage law admits {m:.4} mm)",
            l.longest_cp
        ),
        None => format!(
            "elastic contact law (no [material.damage]); longest CP {:.4} mm",
            l.longest_cp
        ),
    };
    let mut steps = match &l.sequential {
        Some(o) => format!(
            "saw-tooth of {} damage and {} stress levels, largest stiffness drop {}, factor updated on up to {} DOFs",
            o.teeth_damage, o.teeth_stress, o.max_drop, o.max_update
        ),
        None => format!("step {:e}", spec.step.unwrap_or(f64::NAN)),
    };
    if let Some(o) = &l.sequential {
        if o.delta > 0.0 {
            let _ = write!(
                steps,
                ", every CP within 1 + delta = {} of the smallest critical load factor in one event",
                num::g(1.0 + o.delta)
            );
        }
        if let Some(z) = &o.condense {
            let _ = write!(
                steps,
                ", events on a process zone of factor {} (far field checked every {} events, margin {})",
                num::g(z.factor),
                z.check_every,
                num::g(z.margin)
            );
        }
    } else {
        match (l.options.implex, l.options.local_control) {
            (true, true) => steps.push_str(
                ", a step Newton runs out of iterations on retried by IMPL-EX, then local \
                 control, one it diverges on by local control",
            ),
            (true, false) => {
                steps.push_str(", a step Newton runs out of iterations on retried by IMPL-EX");
            }
            (false, true) => steps.push_str(
                ", a step Newton runs out of iterations or diverges on retried by local control",
            ),
            (false, false) => {}
        }
    }
    format!(
        "  {}: incremental, control {control}, {steps}; load = reaction of `{}` ({} nuclei) in {}; {lengths}",
        kin.id(),
        spec.load,
        l.load_cells.len(),
        component(spec.load_component).name(),
    )
}

/// The incremental part of a model's entry in `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IncrementalSummary {
    /// `load-factor`, `opening` or `dissipation`.
    pub control: &'static str,
    /// Converged steps.
    pub steps: usize,
    /// `final_value`, `load_fraction`, `max_steps`, `exhausted` or `separated` (sequential
    /// only), or `error` (then see `error`).
    pub stop_reason: String,
    /// Why the run stopped early.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The peak load $\max P$ (N).
    pub peak_load_n: f64,
    /// The step of the peak load.
    pub peak_step: usize,
    /// $\lambda$ at the last step.
    pub final_load_factor: f64,
    /// The controlled quantity at the last step.
    pub final_control: f64,
    /// The dissipated energy at the last step (N·mm).
    pub final_dissipated_nmm: f64,
    /// The largest $|W - U - D - N|/W$ of all steps.
    pub worst_abs_balance_error: f64,
    /// CPs with $\omega > 0.5$ at the last step.
    pub final_cracked: usize,
    /// Iterations of all steps.
    pub iterations: usize,
    /// Numeric factorizations of all steps.
    pub factorizations: usize,
    /// CPs whose release rate was negative while their damage grew (when the run ended).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub negative_release_cps: Option<usize>,
    /// The steps with per-step files.
    pub saved_steps: Vec<usize>,
    /// What the process zone did (`process_zone` given).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub process_zone: Option<ZoneSummary>,
}

/// What the process zone of a sequentially linear run did, in `summary.json`
/// ([`rbsm_cracking::condensed::ZoneReport`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ZoneSummary {
    /// Events solved on the zone alone (retraced ones included).
    pub zone_events: usize,
    /// Events solved on the whole model (the far field's checks included).
    pub full_events: usize,
    /// Returns to a checkpoint.
    pub rollbacks: usize,
    /// Events retraced after the rollbacks.
    pub retraced: usize,
    /// The zone's CPs at the end.
    pub zone_cps: usize,
}

impl From<ZoneReport> for ZoneSummary {
    fn from(r: ZoneReport) -> Self {
        Self {
            zone_events: r.zone_events,
            full_events: r.full_events,
            rollbacks: r.rollbacks,
            retraced: r.retraced,
            zone_cps: r.zone_cps,
        }
    }
}

/// What one kinematics' incremental run left.
#[derive(Debug)]
pub struct ModelOutcome {
    /// For `summary.json`.
    pub summary: IncrementalSummary,
    /// The files written, in order.
    pub files: Vec<String>,
    /// The last converged state.
    pub last: Snapshot,
    /// The solver's error, if the run stopped early.
    pub error: Option<IncrementalError>,
    /// The solver's seconds per phase (when it finished).
    pub timings: Vec<(&'static str, f64)>,
    /// The damaged CPs at the last converged step.
    pub damaged: usize,
    /// The rows of `<id>.steps.csv`: step 0 ([`UNLOADED`]), then the converged steps.
    pub records: Vec<StepRecord>,
    /// The CP state of each saved step, in step order, if [`Loading::keep_states`].
    pub kept: Vec<KeptStep>,
}

/// A converged state kept for the files written after the run.
#[derive(Debug, Clone, Default)]
pub struct Snapshot {
    /// The step.
    pub step: usize,
    /// The load factor.
    pub load_factor: f64,
    /// The load $P$ (N).
    pub load: f64,
    /// DOFs.
    pub q: Vec<f64>,
    /// Internal forces.
    pub f_int: Vec<f64>,
    /// CP histories.
    pub history: Vec<CpHistory>,
    /// Dissipated energy per CP (N·mm).
    pub dissipated_per_cp: Vec<f64>,
}

impl Snapshot {
    fn set(&mut self, r: &StepRecord, st: &StepState<'_>) {
        self.step = r.step;
        self.load_factor = r.load_factor;
        self.load = r.load;
        copy_into(&mut self.q, st.q);
        copy_into(&mut self.f_int, st.f_int);
        copy_into(&mut self.history, st.history);
        copy_into(&mut self.dissipated_per_cp, st.dissipated_per_cp);
    }
}

/// `dst = src`, reusing `dst`'s allocation.
fn copy_into<T: Clone>(dst: &mut Vec<T>, src: &[T]) {
    dst.clear();
    dst.extend_from_slice(src);
}

/// Writes the per-step files of one kinematics.
struct Saver<'a> {
    kin: &'a dyn Kinematics,
    tess: &'a Tessellation,
    law: &'a ElasticLaw,
    folder: &'a OutputFolder,
    csv: bool,
    vtu: bool,
    keep: bool,
    saved: Vec<usize>,
    files: Vec<String>,
    kept: Vec<KeptStep>,
    /// A mesostructure: the per-CP materials, and the cells' phases and aggregates.
    phases: Option<(Arc<CpMaterials>, Vec<usize>, Vec<i64>)>,
    /// With a process zone, whose observer sees the zone's rows only: the conditions and
    /// options that recompute a saved state's whole displacements.
    zone: Option<(&'a BoundaryConditions, &'a SequentialOptions)>,
}

impl Saver<'_> {
    /// The whole model's displacements of a state: `q` itself, or with a process zone
    /// recomputed from the CP histories and the load factor (one secant solve,
    /// [`sequential::state_displacements`]).
    fn whole<'q>(
        &self,
        history: &[CpHistory],
        load_factor: f64,
        q: &'q [f64],
    ) -> Result<std::borrow::Cow<'q, [f64]>, CliError> {
        let Some((bcs, options)) = self.zone else {
            return Ok(q.into());
        };
        sequential::state_displacements(
            self.kin,
            self.tess,
            self.law,
            bcs,
            history,
            load_factor,
            options,
        )
        .map(Into::into)
        .map_err(|source| CliError::Incremental {
            kinematics: self.kin.id().to_owned(),
            source,
            hint: "; recomputing a saved step's displacements off the process zone".to_owned(),
        })
    }

    /// Writes the files of one step; `q` the whole model's ([`Saver::whole`]).
    fn save(
        &mut self,
        step: usize,
        cps: &[ContactPoint],
        lengths: &[f64],
        history: &[CpHistory],
        q: &[f64],
        dissipated: &[f64],
    ) -> Result<(), CliError> {
        if self.saved.contains(&step) {
            return Ok(());
        }
        if self.keep {
            self.kept.push(KeptStep {
                step,
                history: history.to_vec(),
                dissipated_per_cp: dissipated.to_vec(),
            });
        }
        let id = self.kin.id();
        let materials = self.phases.as_ref().map(|p| p.0.as_ref());
        let states = incremental::final_cp_states_with_phases(
            self.kin, self.tess, self.law, cps, history, q, materials,
        );
        let w = |k: usize| history[k].omega * history[k].kappa * lengths[k];
        if self.csv {
            let name = format!("{id}.cps.{step}.csv");
            let header: Vec<&str> = match materials {
                Some(_) => CPS_STEP_HEADER
                    .iter()
                    .chain(&crate::meso::CP_PHASE_COLUMNS)
                    .copied()
                    .collect(),
                None => CPS_STEP_HEADER.to_vec(),
            };
            let mut s = self.folder.csv(&name, &header)?;
            let t = self.law.thickness();
            s.write_rows(cps.len(), |k| {
                let mut row = cp_row(id, k, &cps[k], &states[k], t);
                row.extend([
                    Field::from(history[k].omega),
                    history[k].kappa.into(),
                    w(k).into(),
                    dissipated[k].into(),
                ]);
                if let Some(m) = materials {
                    row.extend(crate::meso::cp_phase_fields(
                        m,
                        &crate::meso::PHASE_NAMES,
                        k,
                    ));
                }
                row
            })?;
            s.finish()?;
            self.files.push(name);
        }
        if self.vtu {
            let name = format!("{id}.cells.{step}.vtu");
            let mut g = cells_grid(self.kin, self.tess, cps, history, q)?;
            if let Some((_, phase, aggregate)) = &self.phases {
                crate::meso::add_phase_data(&mut g, phase, aggregate)?;
            }
            self.folder.write_grid(&g, &name)?;
            self.files.push(name);
            let mut g = rbsm_solver::vtk::cps_vtu(cps, &states)?;
            if let Some(m) = materials {
                g.add_point_data(
                    "interface",
                    1,
                    m.interface
                        .iter()
                        .map(|&i| f64::from(u8::from(i)))
                        .collect(),
                )?;
            }
            g.add_point_data("omega", 1, history.iter().map(|h| h.omega).collect())?;
            g.add_point_data("kappa", 1, history.iter().map(|h| h.kappa).collect())?;
            g.add_point_data("w_mm", 1, (0..cps.len()).map(w).collect())?;
            g.add_point_data("dissipated_nmm", 1, dissipated.to_vec())?;
            let name = format!("{id}.cps.{step}.vtu");
            self.folder.write_grid(&g, &name)?;
            self.files.push(name);
        }
        self.saved.push(step);
        Ok(())
    }
}

/// The cells with their displacement, rotation and the largest damage of their CPs.
fn cells_grid(
    kin: &dyn Kinematics,
    tess: &Tessellation,
    cps: &[ContactPoint],
    history: &[CpHistory],
    q: &[f64],
) -> Result<UnstructuredGrid, CliError> {
    let mut g = rbsm_solver::vtk::cell_grid(tess);
    let n = tess.cell_count();
    let comps = kin.dof_components();
    let nc = comps.len();
    let value = |c: usize, comp: Component| {
        comps
            .iter()
            .position(|&x| x == comp)
            .map_or(0.0, |m| q[nc * c + m])
    };
    g.add_cell_data("cell", 1, (0..n).map(|c| c as f64).collect())?;
    g.add_cell_data(
        "displacement_mm",
        3,
        (0..n)
            .flat_map(|c| [value(c, Component::U), value(c, Component::V), 0.0])
            .collect(),
    )?;
    if comps.contains(&Component::Theta) {
        g.add_cell_data(
            "theta_rad",
            1,
            (0..n).map(|c| value(c, Component::Theta)).collect(),
        )?;
    }
    let mut omega = vec![0.0f64; n];
    for (cp, h) in cps.iter().zip(history) {
        for c in cp.cells {
            omega[c.index()] = omega[c.index()].max(h.omega);
        }
    }
    g.add_cell_data("omega_max", 1, omega)?;
    Ok(g)
}

/// Step 0 of `<id>.steps.csv` and of [`ModelOutcome::records`]: the unloaded state (zero
/// load, displacement and energies).
pub const UNLOADED: StepRecord = StepRecord {
    step: 0,
    load_factor: 0.0,
    control: 0.0,
    load: 0.0,
    displacement: 0.0,
    work: 0.0,
    elastic_energy: 0.0,
    dissipated: 0.0,
    nonconservative: 0.0,
    snap_loss: 0.0,
    balance_error: 0.0,
    n_damaged: 0,
    n_cracked: 0,
    iterations: 0,
    factorizations: 0,
    post_peak: false,
    constant_factor: 0.0,
};

fn step_row(r: &StepRecord) -> Vec<Field> {
    vec![
        r.step.into(),
        r.load_factor.into(),
        r.control.into(),
        r.load.into(),
        r.displacement.into(),
        r.work.into(),
        r.elastic_energy.into(),
        r.dissipated.into(),
        r.n_damaged.into(),
        r.n_cracked.into(),
        r.iterations.into(),
        r.nonconservative.into(),
        r.balance_error.into(),
        r.snap_loss.into(),
    ]
}

/// The state of one run while its steps arrive.
struct Recorder<'a> {
    id: &'static str,
    save_every: usize,
    steps_csv: CsvStream,
    saver: Saver<'a>,
    progress: &'a Progress,
    cps: Vec<ContactPoint>,
    lengths: Vec<f64>,
    records: Vec<StepRecord>,
    last: Snapshot,
    peak: Option<Snapshot>,
    peak_load: f64,
    peak_step: usize,
    failure: Option<CliError>,
}

impl Recorder<'_> {
    fn step(&mut self, r: &StepRecord, st: &StepState<'_>) -> Result<(), CliError> {
        if self.records.is_empty() {
            self.cps = st.contact_points.to_vec();
            self.lengths = match self.saver.kin.cracking() {
                Some(crack) => crack.law_lengths(self.saver.tess, &self.cps),
                None => rbsm_kinematics::cracking::law_lengths(self.saver.tess, &self.cps),
            };
            // The curve starts from the origin.
            self.steps_csv.write_rows(1, |_| step_row(&UNLOADED))?;
        }
        self.steps_csv.write_rows(1, |_| step_row(r))?;
        self.progress.step_note(&format!(
            "{} step {}: λ = {:.5e}, control {:.5e}, P = {:.5e} N, D = {:.4e} N·mm, {} cracked, {} iterations",
            self.id, r.step, r.load_factor, r.control, r.load, r.dissipated, r.n_cracked, r.iterations
        ));
        let save_now = r.step.is_multiple_of(self.save_every);
        if save_now {
            let q = self.saver.whole(st.history, r.load_factor, st.q)?;
            self.saver.save(
                r.step,
                st.contact_points,
                &self.lengths,
                st.history,
                &q,
                st.dissipated_per_cp,
            )?;
        }
        if self.records.is_empty() || r.load > self.peak_load {
            self.peak_load = r.load;
            self.peak_step = r.step;
            if save_now {
                self.peak = None;
            } else {
                let mut p = self.peak.take().unwrap_or_default();
                p.set(r, st);
                self.peak = Some(p);
            }
        }
        self.last.set(r, st);
        self.records.push(*r);
        Ok(())
    }
}

/// Runs the incremental analysis of one kinematics and writes its files (see the module docs).
///
/// # Errors
/// [`CliError::Incremental`] if it fails before its first converged step; [`CliError::Output`],
/// [`CliError::Io`], [`CliError::Vtu`] for a file that cannot be written. A failure after some
/// converged steps is not an error here: it is [`ModelOutcome::error`].
pub fn run_model(
    problem: &Problem,
    spec: &IncrementalSpec,
    kin: &dyn Kinematics,
    tess: &Tessellation,
    bcs: &BoundaryConditions,
    loading: &Loading,
    folder: &OutputFolder,
    progress: &Progress,
) -> Result<ModelOutcome, CliError> {
    let id = kin.id();
    let law = &problem.law;
    let damage = problem.damage.unwrap_or_else(elastic_contact_law);
    let output = &problem.case.output;
    let steps_name = format!("{id}.steps.csv");
    let mut rec = Recorder {
        id,
        save_every: spec.save_every.max(1),
        steps_csv: folder.csv(&steps_name, &STEPS_HEADER)?,
        saver: Saver {
            kin,
            tess,
            law,
            folder,
            csv: output.contact_points,
            vtu: output.vtu,
            keep: loading.keep_states,
            saved: Vec::new(),
            files: Vec::new(),
            kept: Vec::new(),
            phases: loading.options.phases.clone().map(|m| {
                let (phase, aggregate) =
                    crate::meso::cell_phase_indices(tess, problem.aggregates.as_deref());
                (m, phase, aggregate)
            }),
            zone: loading
                .sequential
                .as_ref()
                .filter(|o| o.condense.is_some())
                .map(|o| (bcs, o)),
        },
        progress,
        cps: Vec::new(),
        lengths: Vec::new(),
        records: Vec::new(),
        last: Snapshot::default(),
        peak: None,
        peak_load: 0.0,
        peak_step: 0,
        failure: None,
    };
    let observe = |r: &StepRecord, st: &StepState<'_>| {
        rec.step(r, st).map_err(|e| {
            let m = e.to_string();
            rec.failure = Some(e);
            m
        })
    };
    let hook = progress.solver_hook(id);
    let mut zone = None;
    let result = match &loading.sequential {
        Some(options) => {
            let options = SequentialOptions {
                progress: hook,
                ..options.clone()
            };
            sequential::run_reporting(kin, tess, law, &damage, bcs, &options, observe).map(
                |(res, report)| {
                    zone = options
                        .condense
                        .is_some()
                        .then(|| ZoneSummary::from(report));
                    res
                },
            )
        }
        None => {
            let options = IncrementalOptions {
                progress: hook,
                ..loading.options.clone()
            };
            incremental::run(kin, tess, law, &damage, bcs, &options, observe)
        }
    };
    let (error, timings, negative, reason) = match result {
        Ok(res) => (
            None,
            res.timings,
            Some(res.negative_release_cps),
            res.stop_reason,
        ),
        Err(IncrementalError::Observer(m)) => {
            return Err(rec
                .failure
                .take()
                .unwrap_or_else(|| CliError::output(folder.target(), m)));
        }
        Err(source) if rec.records.is_empty() => {
            let hint = match (&source, spec.control) {
                (IncrementalError::Uncontrollable { .. }, ControlSpec::Opening) => {
                    "; the two nuclei of the opening control do not move apart under the reference load: choose `a` and `b` on both sides of where the crack opens, and the component across it"
                }
                (IncrementalError::Uncontrollable { .. }, _) => {
                    "; the reference load strains no contact point, so nothing can crack: check the `[[conditions]]`"
                }
                (IncrementalError::StepTooSmall { .. }, ControlSpec::LoadFactor) => {
                    "; try a smaller `step`, or control = \"dissipation\", which follows a snap-back that load-factor control cannot"
                }
                (IncrementalError::StepTooSmall { .. }, _) => "; try a smaller `step`",
                (IncrementalError::Solver(rbsm_solver::SolverError::Singular { .. }), _) => {
                    SINGULAR_HINT
                }
                _ => "",
            };
            return Err(CliError::Incremental {
                kinematics: id.to_owned(),
                source,
                hint: hint.to_owned(),
            });
        }
        Err(e) => (Some(e), Vec::new(), None, "error"),
    };
    // The peak and the last step always have their files.
    let Recorder {
        steps_csv,
        mut saver,
        cps,
        lengths,
        records,
        mut last,
        peak,
        peak_load,
        peak_step,
        ..
    } = rec;
    if let Some(p) = peak {
        let q = saver.whole(&p.history, p.load_factor, &p.q)?;
        saver.save(p.step, &cps, &lengths, &p.history, &q, &p.dissipated_per_cp)?;
    }
    // The last state is the outcome's (`cells.csv`, the Python module's displacements).
    if saver.zone.is_some() {
        last.q = saver
            .whole(&last.history, last.load_factor, &last.q)?
            .into_owned();
    }
    saver.save(
        last.step,
        &cps,
        &lengths,
        &last.history,
        &last.q,
        &last.dissipated_per_cp,
    )?;
    steps_csv.finish()?;
    saver.saved.sort_unstable();
    saver.kept.sort_by_key(|k| k.step);
    let mut files = vec![steps_name];
    files.append(&mut saver.files);
    if output.vtu {
        let name = format!("{id}.pvd");
        folder.write_file(&name, pvd(id, &saver.saved).as_bytes())?;
        files.push(name);
    }
    let name = format!("{id}.cracks.svg");
    let title = format!(
        "{id}: cracks (ω > {CRACKED}) at step {} (λ = {:.4e}); peak load {:.4e} N at step {peak_step}",
        last.step, last.load_factor, peak_load
    );
    folder.write_file(
        &name,
        cracks_svg(tess, &cps, &last.history, &title).as_bytes(),
    )?;
    files.push(name);

    let end = records
        .last()
        .copied()
        .expect("at least one converged step");
    let summary = IncrementalSummary {
        control: spec.control.name(),
        steps: records.len(),
        stop_reason: reason.to_owned(),
        error: error.as_ref().map(ToString::to_string),
        peak_load_n: peak_load,
        peak_step,
        final_load_factor: end.load_factor,
        final_control: end.control,
        final_dissipated_nmm: end.dissipated,
        worst_abs_balance_error: records
            .iter()
            .fold(0.0f64, |m, r| m.max(r.balance_error.abs())),
        final_cracked: end.n_cracked,
        iterations: records.iter().map(|r| r.iterations).sum(),
        factorizations: records.iter().map(|r| r.factorizations).sum(),
        negative_release_cps: negative,
        saved_steps: saver.saved.clone(),
        process_zone: zone,
    };
    let mut records = records;
    records.insert(0, UNLOADED);
    Ok(ModelOutcome {
        summary,
        files,
        last,
        error,
        timings,
        damaged: end.n_damaged,
        records,
        kept: std::mem::take(&mut saver.kept),
    })
}

/// The ParaView collection of the saved steps: `<id>.cells.<step>.vtu` as part 0 and
/// `<id>.cps.<step>.vtu` as part 1, `timestep` the step number.
pub fn pvd(id: &str, steps: &[usize]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for step in steps {
        for (part, kind) in ["cells", "cps"].iter().enumerate() {
            let _ = writeln!(
                s,
                "    <DataSet timestep=\"{step}\" group=\"\" part=\"{part}\" file=\"{}.{kind}.{step}.vtu\"/>",
                xml_escape(id)
            );
        }
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}

pub(crate) fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The segment a CP's crack is drawn as: its facet (`spring-network`, `rbsm`), or its half-facet
/// from the edge midpoint to the owner triangle's circumcentre (`fe-rbsm`).
fn crack_segment(tess: &Tessellation, cp: &ContactPoint) -> Option<[Point2; 2]> {
    if !cp.half_facet.is_none() {
        let hf = cp.half_facet;
        let tri = tess.half_facets()[hf.index()].tri;
        Some([
            tess.half_facet_midpoint(hf),
            tess.triangles()[tri.index()].circumcentre,
        ])
    } else if !cp.facet.is_none() {
        Some(tess.facet_geometry(cp.facet).ends)
    } else {
        None
    }
}

/// The crack pattern: the segments of the CPs with $\omega > 0.5$ (width 1 to 3 px and opacity
/// 0.5 to 1 growing with $\omega$) over the model's outline, about 800 px on the longer side.
pub fn cracks_svg(
    tess: &Tessellation,
    cps: &[ContactPoint],
    history: &[CpHistory],
    title: &str,
) -> String {
    let segments = tess.all_boundary_segments();
    let ext = segments.iter().flat_map(|s| [s.a, s.b]).fold(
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
    let (m, top) = (10.0, 30.0);
    let (w, h) = (wx * scale + 2.0 * m, wy * scale + m + top);
    let px = |p: Point2| (m + (p.x - ext.0) * scale, top + (ext.3 - p.y) * scale);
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
        xml_escape(title)
    );
    let mut d = String::new();
    for s in segments {
        let (a, b) = (px(s.a), px(s.b));
        let _ = write!(d, "M{:.2},{:.2}L{:.2},{:.2}", a.0, a.1, b.0, b.1);
    }
    let _ = writeln!(
        out,
        r##"<g class="outline" data-count="{}" fill="none" stroke="#000000" stroke-width="1.2" stroke-linecap="round"><path d="{d}"/></g>"##,
        segments.len()
    );
    let cracked: Vec<(usize, [Point2; 2])> = cps
        .iter()
        .enumerate()
        .filter(|(k, _)| history[*k].omega > CRACKED)
        .filter_map(|(k, cp)| crack_segment(tess, cp).map(|s| (k, s)))
        .collect();
    let _ = writeln!(
        out,
        r##"<g class="cracks" data-count="{}" fill="none" stroke="#c0392b" stroke-linecap="round">"##,
        cracked.len()
    );
    for (k, [a, b]) in cracked {
        let omega = history[k].omega.min(1.0);
        let width = 1.0 + 2.0 * (omega - CRACKED) / (1.0 - CRACKED);
        let (a, b) = (px(a), px(b));
        let _ = writeln!(
            out,
            r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke-width="{width:.2}" stroke-opacity="{omega:.3}"/>"#,
            a.0, a.1, b.0, b.1
        );
    }
    let _ = writeln!(out, "</g>\n</svg>");
    out
}

/// The `cells.csv` rows of a kinematics' last converged state.
pub fn cell_rows(
    kin: &dyn Kinematics,
    tess: &Tessellation,
    q: &[f64],
    tags: impl Fn(CellId) -> String + Sync,
    s: &mut CsvStream,
) -> Result<(), CliError> {
    cell_rows_with(kin, tess, q, tags, |_| Vec::new(), s)
}

/// [`cell_rows`] with the fields `extra(cell)` after each row's own (a mesostructure's phase
/// columns).
///
/// # Errors
/// [`CliError::Output`] if they cannot be written.
pub fn cell_rows_with(
    kin: &dyn Kinematics,
    tess: &Tessellation,
    q: &[f64],
    tags: impl Fn(CellId) -> String + Sync,
    extra: impl Fn(usize) -> Vec<Field> + Sync,
    s: &mut CsvStream,
) -> Result<(), CliError> {
    let comps = kin.dof_components();
    let nc = comps.len();
    let value = |c: usize, comp: Component| -> Option<f64> {
        comps.iter().position(|&x| x == comp).map(|m| q[nc * c + m])
    };
    s.write_rows(tess.cell_count(), |i| {
        let c = CellId(i as u32);
        let x = tess.nucleus(c);
        let mut row = vec![
            kin.id().into(),
            i.into(),
            x.x.into(),
            x.y.into(),
            tess.cell_area(c).into(),
            tags(c).into(),
            value(i, Component::U).into(),
            value(i, Component::V).into(),
            value(i, Component::Theta).into(),
        ];
        row.extend(extra(i));
        row
    })
}

/// The reaction of a kinematics' last converged state on `cells` in `component`:
/// $\sum(F^{\rm int} - \lambda\hat F)$ over their DOFs (N).
pub fn last_reaction(
    bcs: &BoundaryConditions,
    last: &Snapshot,
    cells: &[CellId],
    component: Component,
) -> f64 {
    cells
        .iter()
        .filter_map(|&c| bcs.dof_id(c, component).ok())
        .map(|d| last.f_int[d.index()] - last.load_factor * bcs.forces()[d.index()])
        .sum()
}
