//! `phases`: the pipeline on spec-sized inputs, timed phase by phase.
//!
//! Uniaxial tension along y (v = ε0 y on the top and bottom nuclei, u = 0 at the bottom nucleus
//! nearest x = 0) on a square of side √N mm with mean cell size s = 1 mm, G-B nuclei,
//! d_min = 0.8 s. Prints the seconds of `nuclei`, `tessellate`, `pattern`, `assemble`, `order`
//! (fill-reducing ordering + symbolic factorization), `factorize` (numeric), `solve`, `post` (every
//! CP state, reduced on the fly to the statistics of σ/σ0: no per-CP array is kept), `total`, and
//! the peak resident memory read from the OS, in all and per phase (the kernel's peak is reset
//! at the end of each phase, [`rbsm_solver::observe_phases`]); the form of the linear system (`assembled`, or
//! `augmented` for the RBSM with λ > 0: [`rbsm_solver::augmented`]), chosen as by the `rbsm`
//! command unless `--form` says otherwise. With `--refactorize`, also `refactorize`: a second
//! assembly and numeric factorization on the kept symbolic analysis (not in `total`). Writes no
//! file.
//!
//! ```text
//! phases [--kinematics ID] [--cells N] [--ordering nd|nd-cover|amd] [--form auto|assembled|augmented]
//!        [--refactorize] [--sampler grid|plain|tiled] [--nuclei-only] [--seed S] [--machine]
//! ```

use std::process::ExitCode;
use std::time::Instant;

use rayon::prelude::*;
use rbsm_geometry::{Domain, NucleiParams, Point2, Sampler, Tessellation, generate_nuclei_with};
use rbsm_kinematics::Component;
use rbsm_material::ElasticLaw;
use rbsm_solver::{BoundaryConditions, FillOrdering, SolverForm, StaticSolver};

struct Args {
    kinematics: String,
    cells: usize,
    ordering: FillOrdering,
    form: Option<SolverForm>,
    refactorize: bool,
    sampler: Sampler,
    nuclei_only: bool,
    seed: u64,
    machine: bool,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        kinematics: "fe-rbsm".into(),
        cells: 10_000,
        ordering: FillOrdering::default(),
        form: None,
        refactorize: false,
        sampler: Sampler::default(),
        nuclei_only: false,
        seed: 1,
        machine: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        match arg.as_str() {
            "--kinematics" => a.kinematics = value("--kinematics")?,
            "--cells" => {
                let v = value("--cells")?;
                a.cells = v
                    .replace('_', "")
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite() && *x >= 100.0 && *x <= 2e7)
                    .map(|x| x as usize)
                    .ok_or(format!(
                        "--cells {v}: give a number of cells between 100 and 2e7"
                    ))?;
            }
            "--ordering" => {
                a.ordering = match value("--ordering")?.as_str() {
                    "nd" => FillOrdering::NestedDissection,
                    "amd" => FillOrdering::Amd,
                    "nd-cover" => FillOrdering::NestedDissectionCover,
                    o => return Err(format!("--ordering {o}: use `nd`, `nd-cover` or `amd`")),
                }
            }
            "--form" => {
                a.form = match value("--form")?.as_str() {
                    "auto" => None,
                    "assembled" => Some(SolverForm::Assembled),
                    "augmented" => Some(SolverForm::Augmented),
                    o => {
                        return Err(format!(
                            "--form {o}: use `auto`, `assembled` or `augmented`"
                        ));
                    }
                }
            }
            "--refactorize" => a.refactorize = true,
            "--sampler" => {
                a.sampler = match value("--sampler")?.as_str() {
                    "grid" => Sampler::Grid,
                    "plain" => Sampler::Plain,
                    "tiled" => Sampler::Tiled,
                    o => return Err(format!("--sampler {o}: use `grid`, `plain` or `tiled`")),
                }
            }
            "--nuclei-only" => a.nuclei_only = true,
            "--seed" => {
                let v = value("--seed")?;
                a.seed = v
                    .parse()
                    .map_err(|_| format!("--seed {v}: not an unsigned integer"))?;
            }
            "--machine" => a.machine = true,
            "--help" | "-h" => {
                return Err("usage: phases [--kinematics ID] [--cells N] [--ordering nd|nd-cover|amd] [--form auto|assembled|augmented] [--refactorize] [--sampler grid|plain|tiled] [--nuclei-only] [--seed S] [--machine]".into());
            }
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    Ok(a)
}

/// A field of /proc/self/status in MB (`VmHWM`: the peak resident memory, `VmRSS`: the
/// resident memory now).
fn status_mb(field: &str) -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(field))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn peak_rss_mb() -> Option<f64> {
    status_mb("VmHWM:")
}

/// Per phase: (name, peak resident MB during the phase, resident MB at its end).
static PHASE_PEAKS: std::sync::Mutex<Vec<(&'static str, f64, f64)>> =
    std::sync::Mutex::new(Vec::new());

/// Records the peak resident memory since the last call (or the start) as the peak of phase
/// `name`, then resets the kernel's peak (`/proc/self/clear_refs`, value 5) for the next phase.
/// Where the reset is not allowed, the peaks become the running maxima.
fn end_of_phase(name: &'static str) {
    let peak = peak_rss_mb().unwrap_or(f64::NAN);
    let now = status_mb("VmRSS:").unwrap_or(f64::NAN);
    PHASE_PEAKS
        .lock()
        .expect("no panic while holding the lock")
        .push((name, peak, now));
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

fn run(a: &Args) -> Result<(), String> {
    let entry = rbsm_kinematics::lookup(&a.kinematics).map_err(|e| e.to_string())?;
    let kin = entry
        .build(&Default::default())
        .map_err(|e| e.to_string())?;
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).map_err(|e| e.to_string())?;
    let half = 0.5 * (a.cells as f64).sqrt();
    let domain = Domain::try_rectangle(-half, -half, half, half).map_err(|e| e.to_string())?;
    let mut phases: Vec<(&str, f64)> = Vec::new();

    let _ = std::fs::write("/proc/self/clear_refs", "5");
    rbsm_solver::observe_phases(end_of_phase);
    let t = Instant::now();
    let nuclei = generate_nuclei_with(&domain, &NucleiParams::new(1.0, a.seed), a.sampler)
        .map_err(|e| e.to_string())?;
    phases.push(("nuclei", t.elapsed().as_secs_f64()));
    end_of_phase("nuclei");
    if a.nuclei_only {
        // FNV-1a over the coordinates' bits: equal hashes, equal nuclei.
        let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
        for p in &nuclei.points {
            for b in
                p.x.to_bits()
                    .to_le_bytes()
                    .into_iter()
                    .chain(p.y.to_bits().to_le_bytes())
            {
                hash = (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
        }
        println!(
            "nuclei {} ({:?} sampler): {:.3} s, bits hash {hash:#018x}",
            nuclei.points.len(),
            a.sampler,
            phases[0].1
        );
        return Ok(());
    }
    let t = Instant::now();
    let tess = Tessellation::try_from_nuclei(&domain, &nuclei.points, &nuclei.tags)
        .map_err(|e| e.to_string())?;
    phases.push(("tessellate", t.elapsed().as_secs_f64()));
    drop(nuclei);
    end_of_phase("tessellate");

    let eps0 = 1e-4;
    let part = |name: &str| tess.cells_on_part(tess.part_id(name).expect("rectangle parts"));
    let (top, bottom) = (part("top"), part("bottom"));
    let mut bcs = BoundaryConditions::new(kin.as_ref(), &tess);
    let g = [[0.0, 0.0], [0.0, eps0]];
    let err = |e: rbsm_solver::SolverError| e.to_string();
    bcs.fix_affine(&tess, &bottom, Component::V, [0.0; 2], g)
        .map_err(err)?;
    bcs.fix_affine(&tess, &top, Component::V, [0.0; 2], g)
        .map_err(err)?;
    let pin = tess
        .nearest_cell(Point2::new(0.0, -half), Some(&bottom))
        .expect("bottom cells");
    bcs.fix(&[pin], Component::U, 0.0).map_err(err)?;

    let form = a
        .form
        .unwrap_or_else(|| SolverForm::default_for(kin.as_ref(), &tess, &law));
    let solver = StaticSolver::try_new_with_form(kin.as_ref(), &tess, &bcs, a.ordering, form)
        .map_err(err)?;
    let sol = solver.solve(kin.as_ref(), &tess, &law, &bcs).map_err(err)?;
    // A second numeric factorization on the kept symbolic analysis (the cracking solver's
    // iterations), values assembled anew.
    let refactorize = if a.refactorize {
        let t = Instant::now();
        match &solver {
            StaticSolver::Assembled(s) => {
                let system = s.assemble(kin.as_ref(), &tess, &law, &bcs).map_err(err)?;
                drop(s.factorize(&system).map_err(err)?);
            }
            StaticSolver::Augmented(s) => {
                let system = s.assemble(kin.as_ref(), &tess, &law, &bcs).map_err(err)?;
                drop(s.factorize(&system).map_err(err)?);
            }
        }
        Some(t.elapsed().as_secs_f64())
    } else {
        None
    };
    let time = |name: &str| {
        sol.timings
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(0.0, |(_, t)| *t)
    };
    for name in ["pattern", "assemble", "order", "factorize", "solve"] {
        phases.push((leak(name), time(name)));
    }
    let sigma0 = sol.reaction(&top, Component::V) / (2.0 * half * law.thickness());

    // Post: every CP state, reduced in fixed-size chunks in a fixed order.
    let t = Instant::now();
    let cps = kin.contact_points(&tess);
    let partial: Vec<[f64; 4]> = cps
        .par_chunks(1 << 14)
        .map(|chunk| {
            let mut acc = [0.0, 0.0, 0.0, 0.0];
            for cp in chunk {
                let s = kin.cp_state(&tess, &law, cp, &sol.q).sigma_xy[1] / sigma0;
                // Shifted by the exact value 1 to avoid cancellation in the variance.
                acc[0] += 1.0;
                acc[1] += s - 1.0;
                acc[2] += (s - 1.0) * (s - 1.0);
                acc[3] = acc[3].max((s - 1.0).abs());
            }
            acc
        })
        .collect();
    let acc = partial.iter().fold([0.0; 4], |a, p| {
        [a[0] + p[0], a[1] + p[1], a[2] + p[2], a[3].max(p[3])]
    });
    phases.push(("post", t.elapsed().as_secs_f64()));
    end_of_phase("post");
    let shifted_mean = acc[1] / acc[0];
    let std = (acc[2] / acc[0] - shifted_mean * shifted_mean)
        .max(0.0)
        .sqrt();
    let mean = 1.0 + shifted_mean;
    let total: f64 = phases.iter().map(|p| p.1).sum();
    let peaks = PHASE_PEAKS
        .lock()
        .expect("no panic while holding the lock")
        .clone();
    // The peak of the run: the largest of the phases' (the kernel's is reset per phase).
    let peak = peaks.iter().map(|p| p.1).fold(f64::NAN, f64::max);

    if a.machine {
        for (n, t) in &phases {
            println!("phase {n} {t:.6}");
        }
        println!("phase total {total:.6}");
        if let Some(r) = refactorize {
            println!("phase refactorize {r:.6}");
        }
        println!("form {}", solver.form().name());
        println!("order_n {}", solver.order());
        println!("peak_mb {peak:.1}");
        for (n, p, _) in &peaks {
            println!("peak_{n} {p:.1}");
        }
        println!("cells {}", tess.cell_count());
        println!("dofs {}", kin.dof_count(&tess));
        println!("nnz {}", solver.matrix_entries());
        println!("factor_len {}", solver.factor_len().unwrap_or(0));
        println!("cps {}", cps.len());
        println!("sigma_yy_mean {mean:.12e}");
        println!("sigma_yy_std {std:.3e}");
        println!("residual {:.3e}", sol.residual);
    } else {
        println!(
            "{} on {} cells ({} DOFs, {} form of order {}, {} stored entries, factor {} values, ordering {:?}, threads {})",
            kin.id(),
            tess.cell_count(),
            kin.dof_count(&tess),
            solver.form().name(),
            solver.order(),
            solver.matrix_entries(),
            solver.factor_len().map_or("-".into(), |v| v.to_string()),
            a.ordering,
            rayon::current_num_threads()
        );
        for (n, t) in &phases {
            println!("{n:>12} {t:>9.3} s");
        }
        println!("{:>12} {total:>9.3} s", "total");
        if let Some(r) = refactorize {
            println!("{:>12} {r:>9.3} s", "refactorize");
        }
        println!("{:>12} {peak:>9.0} MB", "peak RSS");
        for (n, p, r) in &peaks {
            println!(
                "{:>12} {p:>9.0} MB peak, {r:>7.0} MB resident at its end",
                n
            );
        }
        println!(
            "sigma_yy/sigma0 over {} CPs: mean {mean:.12}, std {std:.2e}, max |error| {:.2e}; residual {:.1e}",
            cps.len(),
            acc[3],
            sol.residual
        );
    }
    Ok(())
}

fn leak(name: &str) -> &'static str {
    match name {
        "pattern" => "pattern",
        "assemble" => "assemble",
        "order" => "order",
        "factorize" => "factorize",
        _ => "solve",
    }
}

fn main() -> ExitCode {
    match parse().and_then(|a| run(&a)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
