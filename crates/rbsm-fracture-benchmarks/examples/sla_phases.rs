//! The phase table of one sequentially linear run of a fracture specimen: where an event's
//! time goes (the factorizations, the updated solves, the CPs' law, the energy balance).
//!
//! ```sh
//! cargo run --release -p rbsm-fracture-benchmarks --example sla_phases -- rbsm strip 1 2000
//! cargo run --release -p rbsm-fracture-benchmarks --example sla_phases -- spring-network beam:200 2 500
//! ```
//!
//! Arguments: the kinematics, the specimen (`strip`, `beam:D` with the depth D in mm and the
//! studies' 4 mm bearing zones, `disc` with D = 100 mm, 5° arcs and the 0.1 D bearing zones),
//! the cell size s (mm) and the number of events (the run stops there, or earlier by the
//! studies' stop rule). Seed 1. The phases are those of `rbsm_cracking::sequential::run`'s
//! timings: `solve` holds the updated solutions' backward half-solves and the new DOFs'
//! forward halves, `update` the capacitance systems and the kinematics' internal force that
//! checks every updated solution, `law` the CP strains and the critical factor. The rows
//! marked `·` split the phase above them: the backward half-solves and the forward halves of
//! `solve`; the capacitance system (formed, factorized, solved), the panel of the new slots'
//! dot products, the combination of the slots' forward halves and the residual check's
//! internal force of `update`; the strains and the critical-factor search of `law`; the
//! released energy's second evaluation (an internal force) of `energy`.
//!
//! `RBSM_FORM=augmented` factorizes the RBSM's first-neighbour augmented form
//! (`SequentialOptions::form`; `assembled`, the default, the assembled stiffness); the first
//! line gives both forms' factor values, and the run's CPU seconds (user + system, all
//! threads) beside its wall time.

use std::process::ExitCode;

use rbsm_cracking::condensed::ProcessZone;
use rbsm_cracking::sequential::{self, SequentialOptions};
use rbsm_fracture_benchmarks::beam::NotchedBeam;
use rbsm_fracture_benchmarks::brazilian::BrazilianDisc;
use rbsm_fracture_benchmarks::strip::NotchedStrip;
use rbsm_fracture_benchmarks::studies::Plan;
use rbsm_fracture_benchmarks::{Loading, Material, Specimen};
use rbsm_solver::{AugmentedSolver, LinearSolver, SolverForm};

fn run(args: &[String]) -> Result<(), String> {
    let [id, what, s, events] = args else {
        return Err("usage: sla_phases KINEMATICS strip|beam:D|disc S EVENTS".into());
    };
    let s: f64 = s
        .parse()
        .map_err(|_| format!("S = `{s}` is not a number"))?;
    let events: usize = events
        .parse()
        .map_err(|_| format!("EVENTS = `{events}` is not a whole number"))?;
    let err = |e: rbsm_fracture_benchmarks::BenchmarkError| e.to_string();
    // The full variant's bearing zones.
    let plan = Plan::full();
    let (specimen, thickness, stop): (Box<dyn Specimen>, f64, f64) = match what.as_str() {
        "strip" => (
            Box::new(NotchedStrip::try_new(s, 1).map_err(err)?),
            1.0,
            0.01,
        ),
        "disc" => (
            Box::new(
                BrazilianDisc::try_new(100.0, s, 1, 5.0)
                    .and_then(|d| d.with_bearing(plan.bearing * 100.0))
                    .map_err(err)?,
            ),
            1.0,
            0.05,
        ),
        other => {
            let depth = other
                .strip_prefix("beam:")
                .and_then(|d| d.parse::<f64>().ok())
                .ok_or_else(|| format!("specimen `{other}`: strip, beam:D or disc"))?;
            (
                Box::new(
                    NotchedBeam::try_new(depth, s, 1)
                        .and_then(|b| b.with_bearing(plan.beam_bearing))
                        .map_err(err)?,
                ),
                50.0,
                0.05,
            )
        }
    };
    let material = Material::concrete(thickness);
    let tess = specimen.tessellation();
    let kin = rbsm_kinematics::lookup(id)
        .and_then(|k| k.build(&Default::default()))
        .map_err(|e| e.to_string())?;
    let (law, damage) = material.laws().map_err(err)?;
    let Loading {
        bcs,
        load,
        displacement,
        elastic_cps,
    } = specimen.loading(kin.as_ref()).map_err(err)?;
    // RBSM_CONDENSE=factor runs the events on a process zone (`1` or not a number: the
    // default's factor), RBSM_DELTA=δ batches them, RBSM_FULL_RELEASE (any value) evaluates
    // the released energy's internal force over the whole model (the reference).
    let env = |name: &str| std::env::var(name).ok().filter(|v| !v.is_empty());
    let delta = match env("RBSM_DELTA") {
        Some(v) => v
            .parse()
            .map_err(|_| format!("RBSM_DELTA = `{v}` is not a number"))?,
        None => 0.0,
    };
    let form = match env("RBSM_FORM").as_deref() {
        None | Some("assembled") => SolverForm::Assembled,
        Some("augmented") => SolverForm::Augmented,
        Some(other) => {
            return Err(format!("RBSM_FORM = `{other}`: `assembled` or `augmented`"));
        }
    };
    // Both forms' factor values (the symbolic analyses alone).
    let solver_err = |e: rbsm_solver::SolverError| e.to_string();
    let assembled_len = LinearSolver::try_new(kin.as_ref(), tess, &bcs, Default::default())
        .map_err(solver_err)?
        .factor_len();
    let augmented_len = match SolverForm::default_for(kin.as_ref(), tess, &law) {
        SolverForm::Augmented => Some(
            AugmentedSolver::try_new(kin.as_ref(), tess, &bcs, Default::default())
                .map_err(solver_err)?
                .factor_len(),
        ),
        SolverForm::Assembled => None,
    };
    let options = SequentialOptions {
        form,
        load,
        displacement,
        elastic_cps,
        max_events: events,
        stop_load_fraction: Some(stop),
        delta,
        full_release_force: env("RBSM_FULL_RELEASE").is_some(),
        condense: env("RBSM_CONDENSE").map(|v| ProcessZone {
            factor: v.parse().unwrap_or(ProcessZone::default().factor),
            ..Default::default()
        }),
        ..Default::default()
    };
    let (t, cpu) = (std::time::Instant::now(), cpu_seconds());
    let (r, zone) =
        sequential::run_reporting(kin.as_ref(), tess, &law, &damage, &bcs, &options, |_, _| {
            Ok(())
        })
        .map_err(|e| e.to_string())?;
    let wall = t.elapsed().as_secs_f64();
    let cpu = cpu_seconds().zip(cpu).map(|(b, a)| b - a);
    let n = r.steps.len().max(1) as f64;
    let worst = r
        .steps
        .iter()
        .map(|s| s.balance_error.abs())
        .fold(0.0, f64::max);
    let on = if r.timings.iter().any(|(p, _)| *p == "augmented form") {
        "augmented"
    } else {
        "assembled"
    };
    println!(
        "form {on}; factor values assembled {assembled_len:?}, augmented {augmented_len:?}; CPU {}",
        cpu.map_or("unknown".into(), |c| format!("{c:.2} s"))
    );
    println!(
        "{id}, {what}, s = {s} mm, δ = {delta}: {} cells, {} events ({}), {} factorizations, {wall:.2} s ({:.2} ms per event); peak {:.3} N, D {:.5} N·mm, worst |W − U − D| / W {worst:.1e}",
        tess.cell_count(),
        r.steps.len(),
        r.stop_reason,
        r.factorizations,
        1e3 * wall / n,
        r.peak_load(),
        r.steps.last().map_or(0.0, |s| s.dissipated),
    );
    if options.condense.is_some() {
        println!("zone: {zone:?}");
    }
    println!("{:>24} {:>9} {:>10}", "phase", "s", "ms/event");
    let mut sum = 0.0;
    for (phase, secs) in r
        .timings
        .iter()
        .filter(|(p, _)| *p != "forward halves" && *p != "augmented form")
    {
        // A finer phase (`coarse/part`) is part of its coarse one: indented, not summed.
        match phase.split_once('/') {
            Some((_, part)) => println!(
                "{:>24} {secs:9.3} {:10.3}",
                format!("· {part}"),
                1e3 * secs / n
            ),
            None => {
                println!("{phase:>24} {secs:9.3} {:10.3}", 1e3 * secs / n);
                sum += secs;
            }
        }
    }
    println!(
        "{:>24} {:9.3} {:10.3}",
        "rest",
        wall - sum,
        1e3 * (wall - sum) / n
    );
    Ok(())
}

/// The process's CPU seconds so far (user and system, every thread), from `/proc/self/stat`
/// (`None` where there is none); clock ticks taken as 100 per second, Linux's `USER_HZ`.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the command name (which may hold spaces) in parentheses.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i)?.parse::<f64>().ok();
    // utime and stime are the 14th and 15th fields, the 12th and 13th after the name.
    Some((ticks(11)? + ticks(12)?) / 100.0)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
