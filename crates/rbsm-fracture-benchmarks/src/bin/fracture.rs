//! `fracture`: run the fracture studies and write their CSV files and figures. Normally run as
//! `cargo xtask reproduce --only fracture [--quick] [--check]`; see `--help`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use rbsm_fracture_benchmarks::CRACKING_KINEMATICS;
use rbsm_fracture_benchmarks::cache::RunCache;
use rbsm_fracture_benchmarks::figures::{FIGURE_DIR, figures_from_csv};
use rbsm_fracture_benchmarks::studies::{Plan, STUDIES, Scale, StudyFile, assemble, run_plan};
use rbsm_io::results::{OutputFile, compare_folders, write_folder};

#[path = "fracture/part.rs"]
mod part;

const USAGE: &str = "\
usage: fracture [--quick] [--check] [--only LIST --out DIR]
       fracture [--quick] [--check] --assemble DIR[,DIR...] [--out DIR]

Runs the fracture studies (Brazilian splitting, the splitting disc under bearing strips, notched
three-point bending and the size effect, notched-strip tension objectivity, Winkler's L-shaped
panel against the experiment, Nooru-Mohamed's mixed-mode test, the notched beam with aggregates
against its homogeneous model) with every cracking kinematics and writes their CSV files and
SVG figures.

options:
  --quick        small meshes of the same specimens (minutes; CI checks this variant), into
                 results/fracture-quick/ instead of results/fracture/ (the issue's sizes: hours)
  --check        run into a temporary folder and compare with the committed folder (same files,
                 headers and row counts, numbers within 1e-9 + 1e-9 |committed|), and draw the
                 figures again from the committed CSV files (byte for byte); with --only,
                 --seeds, --depths, --strip-sizes or --kinematics a part: its runs' rows of
                 the per-run files against the committed rows of the same runs (the files of
                 aggregates are left to the whole variant's check)
  --only LIST    comma-separated studies (brazilian, beam, tension, lpanel,
                 mixed, meso, splitting); needs --out
  --seeds LIST   only these seeds (comma-separated); needs --out
  --depths LIST  only the beams of these depths (mm, comma-separated); needs --out
  --strip-sizes LIST
                 the strips at these cell sizes (mm, comma-separated; the full variant has
                 2, 1 and 0.5; 0.5 takes 0.9-1.9 h per seed and kinematics), every seed
                 and kinematics; needs --out
  --kinematics LIST
                 only these kinematics (comma-separated registry ids; default every one
                 that carries a law but fe-rbsm-hybrid and fe-rbsm-hybrid-tri, which run only
                 when named here, but for the full variant's strips of fe-rbsm-hybrid-tri
                 at s = 2 and 1 mm, its discs and its beams); needs --out
  --bearing F    the disc's bearing zones F D deep (default 0.1; 0 for none); needs --out
  --beam-bearing MM
                 the CPs within MM of a beam's support nuclei stay elastic (default
                 4; 0: the issue's bare point supports); needs --out
  --assemble DIRS
                 run nothing: assemble the variant from folders of per-run files (the
                 committed folder, parts written with --out, comma-separated) - each run of
                 the variant from the one folder that holds it, the aggregates computed
                 from the runs' rows; a run in no folder or in two is an error. With
                 --check, compared with the committed folder whole (`--check --assemble
                 results/fracture` checks the aggregates of the committed runs)
  --delta F      take in one event every CP whose critical load factor lies within (1 + F) of
                 the smallest (default 0: one CP a tooth, the committed variants); fewer
                 events, another curve (the cracking chapter measures how far); needs --out
  --out DIR      write into DIR
  --cache DIR    keep each finished run in DIR and take the runs found there (default
                 target/fracture-runs/<variant>/; a run is taken only if the same sources
                 of the solver and specimens made it with the same options): an interrupted
                 run resumes, and parts run elsewhere (--only, --seeds, --depths with the
                 same cache) are assembled
  --no-cache     run everything again (--check never reads a cache)
  -h, --help     print this message

Progress and the wall time of every run go to stderr; the runs share the cores (rayon), the
largest first.
";

struct Options {
    quick: bool,
    check: bool,
    only: Option<Vec<String>>,
    seeds: Option<Vec<u64>>,
    depths: Option<Vec<f64>>,
    strip_sizes: Option<Vec<f64>>,
    kinematics: Option<Vec<String>>,
    bearing: Option<f64>,
    beam_bearing: Option<f64>,
    delta: Option<f64>,
    out: Option<PathBuf>,
    cache: Option<PathBuf>,
    no_cache: bool,
    assemble: Option<Vec<PathBuf>>,
}

/// A comma-separated list of numbers for `flag`.
fn numbers<T: std::str::FromStr>(flag: &str, v: &str) -> Result<Vec<T>> {
    items(v)
        .iter()
        .map(|s| {
            s.parse()
                .map_err(|_| anyhow::anyhow!("`{flag} {v}`: `{s}` is not a number"))
        })
        .collect()
}

/// The one number of `flag`.
fn number(flag: &str, v: &str) -> Result<f64> {
    v.parse()
        .map_err(|_| anyhow::anyhow!("`{flag} {v}` is not a number"))
}

/// The items of a comma-separated list, trimmed, the empty ones dropped.
fn items(v: &str) -> Vec<String> {
    v.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect()
}

fn parse(args: &[String]) -> Result<Option<Options>> {
    let mut o = Options {
        quick: false,
        check: false,
        only: None,
        seeds: None,
        depths: None,
        strip_sizes: None,
        kinematics: None,
        bearing: None,
        beam_bearing: None,
        delta: None,
        out: None,
        cache: None,
        no_cache: false,
        assemble: None,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-h" | "--help" => return Ok(None),
            "--quick" => o.quick = true,
            "--check" => o.check = true,
            "--only" => {
                let v = it.next().context("`--only` needs a value")?;
                let list = items(v);
                for s in &list {
                    if !STUDIES.contains(&s.as_str()) {
                        bail!(
                            "`--only {v}`: unknown study `{s}` (known: {})",
                            STUDIES.join(", ")
                        );
                    }
                }
                o.only = Some(list);
            }
            "--seeds" => {
                let v = it.next().context("`--seeds` needs a value")?;
                o.seeds = Some(numbers("--seeds", v)?);
            }
            "--depths" => {
                let v = it.next().context("`--depths` needs a value")?;
                o.depths = Some(numbers("--depths", v)?);
            }
            "--strip-sizes" => {
                let v = it.next().context("`--strip-sizes` needs a value")?;
                let sizes: Vec<f64> = numbers("--strip-sizes", v)?;
                if let Some(bad) = sizes.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
                    bail!("`--strip-sizes {v}`: the cell size {bad} must be finite and positive");
                }
                o.strip_sizes = Some(sizes);
            }
            "--kinematics" => {
                let v = it.next().context("`--kinematics` needs a value")?;
                let ids = items(v);
                if ids.is_empty() {
                    bail!("`--kinematics {v}`: no kinematics named");
                }
                o.kinematics = Some(ids);
            }
            "--bearing" => {
                let v = it.next().context("`--bearing` needs a value")?;
                let f = number("--bearing", v)?;
                if !(0.0..0.5).contains(&f) {
                    bail!("`--bearing {v}`: the depth over the diameter must lie in [0, 0.5)");
                }
                o.bearing = Some(f);
            }
            "--beam-bearing" => {
                let v = it.next().context("`--beam-bearing` needs a value")?;
                let r = number("--beam-bearing", v)?;
                if !(r.is_finite() && r >= 0.0) {
                    bail!("`--beam-bearing {v}`: the radius must be finite and not negative");
                }
                o.beam_bearing = Some(r);
            }
            "--delta" => {
                let v = it.next().context("`--delta` needs a value")?;
                let d = number("--delta", v)?;
                if !(d.is_finite() && (0.0..1.0).contains(&d)) {
                    bail!("`--delta {v}`: the band of critical load factors must lie in [0, 1)");
                }
                o.delta = Some(d);
            }
            "--out" => o.out = Some(PathBuf::from(it.next().context("`--out` needs a value")?)),
            "--cache" => {
                o.cache = Some(PathBuf::from(it.next().context("`--cache` needs a value")?))
            }
            "--no-cache" => o.no_cache = true,
            "--assemble" => {
                let v = it.next().context("`--assemble` needs a value")?;
                let dirs: Vec<PathBuf> = items(v).into_iter().map(PathBuf::from).collect();
                if dirs.is_empty() {
                    bail!("`--assemble {v}`: no folder named");
                }
                o.assemble = Some(dirs);
            }
            other => bail!("unknown argument `{other}`\n\n{USAGE}"),
        }
    }
    let partial =
        is_part(&o) || o.bearing.is_some() || o.beam_bearing.is_some() || o.delta.is_some();
    if o.assemble.is_some() && (partial || o.cache.is_some() || o.no_cache) {
        bail!(
            "`--assemble` takes the whole variant's runs from its folders; it refuses `--only`, `--seeds`, `--depths`, `--strip-sizes`, `--kinematics`, `--bearing`, `--beam-bearing`, `--delta`, `--cache` and `--no-cache`"
        );
    }
    if o.check
        && (o.bearing.is_some() || o.beam_bearing.is_some() || o.delta.is_some() || o.out.is_some())
    {
        bail!(
            "`--check` compares with the committed variant; it refuses `--bearing`, `--beam-bearing`, `--delta` (another variant) and `--out`"
        );
    }
    if o.check && o.cache.is_some() {
        bail!("`--check` runs everything again; it refuses `--cache`");
    }
    if o.no_cache && o.cache.is_some() {
        bail!("`--cache` and `--no-cache` contradict each other");
    }
    if partial && o.out.is_none() && !o.check {
        bail!(
            "`--only`, `--seeds`, `--depths`, `--strip-sizes`, `--kinematics`, `--bearing`, `--beam-bearing` and `--delta` write a part or a variant of the studies; give it a folder of its own with `--out`"
        );
    }
    Ok(Some(o))
}

fn workspace_root() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    root.canonicalize().unwrap_or(root)
}

/// Whether `o` asks for a part of the variant.
fn is_part(o: &Options) -> bool {
    o.only.is_some()
        || o.seeds.is_some()
        || o.depths.is_some()
        || o.strip_sizes.is_some()
        || o.kinematics.is_some()
}

/// The files as written.
fn output_files(files: Vec<StudyFile>) -> Vec<OutputFile> {
    files
        .into_iter()
        .map(|f| OutputFile {
            name: f.name,
            table: f.table,
        })
        .collect()
}

/// The whole variant `o` names (`--quick` or the full one).
fn variant(o: &Options) -> Plan {
    if o.quick { Plan::quick() } else { Plan::full() }
}

/// The variant assembled from the folders of `--assemble`.
fn assembled(o: &Options, dirs: &[PathBuf]) -> Result<Vec<StudyFile>> {
    let plan = variant(o);
    let (files, left_out) = assemble(&plan, dirs).context("assembling the variant")?;
    for r in &left_out {
        eprintln!(
            "[fracture] left out (not a run of the {} variant): {r}",
            plan.scale.folder()
        );
    }
    Ok(files)
}

/// Runs the plan, prints the timings, returns the files (or assembles them, `--assemble`).
fn generate(o: &Options, start: Instant) -> Result<Vec<StudyFile>> {
    if let Some(dirs) = &o.assemble {
        return assembled(o, dirs);
    }
    let mut plan = variant(o);
    if let Some(only) = &o.only {
        let names: Vec<&str> = only.iter().map(String::as_str).collect();
        plan = plan.only(&names)?;
    }
    if let Some(sizes) = &o.strip_sizes {
        plan = plan.strip_sizes(sizes);
    }
    if let Some(seeds) = &o.seeds {
        plan = plan.seeds(seeds);
    }
    if let Some(depths) = &o.depths {
        plan = plan.depths(depths);
    }
    if let Some(ids) = &o.kinematics {
        for id in ids {
            if !CRACKING_KINEMATICS.contains(&id.as_str()) {
                bail!(
                    "`--kinematics`: `{id}` is not one of the cracking kinematics ({})",
                    CRACKING_KINEMATICS.join(", ")
                );
            }
        }
        // The opt-in kinematics run only when named, in the studies' order.
        plan.kinematics = CRACKING_KINEMATICS
            .iter()
            .filter(|k| ids.iter().any(|id| id == *k))
            .map(|k| k.to_string())
            .collect();
    }
    if let Some(b) = o.bearing {
        plan.bearing = b;
    }
    if let Some(r) = o.beam_bearing {
        plan.beam_bearing = r;
    }
    if let Some(d) = o.delta {
        plan.options.delta = d;
    }
    let runs = plan.disc.as_ref().map_or(0, |d| d.2.len())
        + plan.beams.iter().map(|b| b.2.len()).sum::<usize>()
        + plan.strips.iter().map(|s| s.1.len()).sum::<usize>()
        + plan.lpanel.as_ref().map_or(0, |p| p.1.len())
        + plan.mixed.as_ref().map_or(0, |p| p.1.len())
        + plan.meso.as_ref().map_or(0, |m| m.2.len())
        + plan.splitting.as_ref().map_or(0, |p| p.1.len());
    if runs == 0 {
        let full = variant(o);
        let depths: Vec<String> = full.beams.iter().map(|b| b.0.to_string()).collect();
        bail!(
            "the selection holds no run of the {} variant (`--only`, `--seeds`, `--depths`, `--strip-sizes` and `--kinematics` leave none; its beam depths: {} mm)",
            plan.scale.folder(),
            depths.join(", ")
        );
    }
    eprintln!(
        "[fracture] {} variant, kinematics {}",
        plan.scale.folder(),
        plan.kinematics.join(",")
    );
    let progress =
        move |msg: &str| eprintln!("[fracture {:7.1} s] {msg}", start.elapsed().as_secs_f64());
    let cache = if o.check || o.no_cache {
        None
    } else {
        let dir = o.cache.clone().unwrap_or_else(|| {
            workspace_root()
                .join("target")
                .join("fracture-runs")
                .join(plan.scale.folder())
        });
        eprintln!("[fracture] finished runs kept in {}", dir.display());
        Some(RunCache::open(&dir).context("opening the cache of finished runs")?)
    };
    let (files, timings) =
        run_plan(&plan, cache.as_ref(), &progress).context("running the studies")?;
    let mut per_study: Vec<(String, f64)> = Vec::new();
    for (study, _, _, _, secs) in &timings {
        match per_study.iter_mut().find(|(s, _)| s == study) {
            Some(e) => e.1 += secs,
            None => per_study.push((study.clone(), *secs)),
        }
    }
    for (study, secs) in &per_study {
        eprintln!("[fracture] {study}: {secs:.1} s of runs (summed over the runs)");
    }
    eprintln!(
        "[fracture] all runs in {:.1} s wall",
        start.elapsed().as_secs_f64()
    );
    Ok(files)
}

fn run(o: &Options) -> Result<ExitCode> {
    let start = Instant::now();
    let scale = if o.quick { Scale::Quick } else { Scale::Full };
    let committed = workspace_root().join("results").join(scale.folder());
    if o.check {
        let scratch =
            std::env::temp_dir().join(format!("rbsm-fracture-check-{}", std::process::id()));
        let files = generate(o, start)?;
        // A part: its per-run files against the committed rows of its runs.
        let (reference, fresh, mut problems) = if is_part(o) {
            let part = part::committed_part(files, |name| {
                std::fs::read_to_string(committed.join(name)).ok()
            })?;
            if !part.left_out.is_empty() {
                eprintln!(
                    "check: a part: {} left to the check of the whole variant (`fracture {}--check --assemble {}` computes them from the committed rows)",
                    part.left_out.join(", "),
                    if o.quick { "--quick " } else { "" },
                    committed.display()
                );
            }
            let reference = scratch.join("committed");
            write_folder(&reference, &output_files(part.committed)).with_context(|| {
                format!("writing the committed rows to {}", reference.display())
            })?;
            (reference, output_files(part.fresh), part.missing)
        } else {
            (committed.clone(), output_files(files), Vec::new())
        };
        let regenerated = scratch.join("regenerated");
        write_folder(&regenerated, &fresh).with_context(|| {
            format!("writing the regenerated files to {}", regenerated.display())
        })?;
        let report = compare_folders(&reference, &regenerated, &[]);
        let _ = std::fs::remove_dir_all(&scratch);
        let report = report.with_context(|| format!("comparing with {}", committed.display()))?;
        problems.extend(report.problems.iter().cloned());
        for p in &problems {
            eprintln!("check: {p}");
        }
        let figs = figures_from_csv(&committed)?;
        let mut figure_problems = Vec::new();
        for (name, svg) in &figs {
            match std::fs::read(committed.join(FIGURE_DIR).join(name)) {
                Ok(b) if b == svg.as_bytes() => {}
                Ok(_) => figure_problems.push(format!("`{FIGURE_DIR}/{name}` differs")),
                Err(_) => figure_problems.push(format!("`{FIGURE_DIR}/{name}` is not committed")),
            }
        }
        for p in &figure_problems {
            eprintln!("check: {p}");
        }
        if let Some(w) = report.worst.as_ref().filter(|w| w.ratio > 0.0) {
            eprintln!(
                "check: largest difference: {} line {}, column `{}`: committed {}, regenerated {} ({:.3e} of the tolerance)",
                w.file, w.line, w.column, w.committed, w.fresh, w.ratio
            );
        }
        if report.passed() && problems.is_empty() && figure_problems.is_empty() {
            eprintln!(
                "check: passed: {} files, {} numbers, {} figures ({:.1} s)",
                report.files,
                report.numbers,
                figs.len(),
                start.elapsed().as_secs_f64()
            );
            return Ok(ExitCode::SUCCESS);
        }
        eprintln!(
            "error: {} differs from a fresh run ({} problems, {} of {} numbers outside the tolerance, {} figures); run `cargo xtask reproduce --only fracture{}` and commit it",
            committed.display(),
            problems.len(),
            report.numbers_failed,
            report.numbers,
            figure_problems.len(),
            if o.quick { " --quick" } else { "" }
        );
        return Ok(ExitCode::FAILURE);
    }
    let out = o.out.clone().unwrap_or(committed);
    let files = output_files(generate(o, start)?);
    write_folder(&out, &files).with_context(|| format!("writing {}", out.display()))?;
    let figs = figures_from_csv(&out)?;
    let dir = out.join(FIGURE_DIR);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    for (name, svg) in &figs {
        rbsm_io::write_atomic(&dir.join(name), svg.as_bytes())?;
    }
    eprintln!(
        "[fracture] wrote {} files and {} figures to {} in {:.1} s",
        files.len(),
        figs.len(),
        out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match parse(&args).and_then(|o| match o {
        None => {
            print!("{USAGE}");
            Ok(ExitCode::SUCCESS)
        }
        Some(o) => run(&o),
    }) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
