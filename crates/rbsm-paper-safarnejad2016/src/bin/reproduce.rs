//! `reproduce`: regenerate the tables and figures of Safarnejad & Shahbeyk (2016) as CSV.
//! Normally run as `cargo xtask reproduce [OPTIONS]`; see `--help`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use rbsm_io::results::{OutputFile, compare_folders, write_folder};
use rbsm_paper_safarnejad2016::artefacts::{self, Artefact, ensemble, hole_convergence};
use rbsm_paper_safarnejad2016::{Scale, Study, StudyConfig, build_tessellation, figures};

const USAGE: &str = "\
usage: reproduce [--only LIST] [--quick] [--check] [--models LIST] [--arc-half-angle DEG] [--out DIR]

Regenerates the tables and figures of Safarnejad & Shahbeyk (2016) as CSV files.

options:
  --only LIST            comma-separated artefacts to regenerate (default: all):
                         table1, table2, fig07, fig08, fig09, fig10, fig11, fig12, fig13, fig14,
                         hole_convergence, ensemble (Tables 1-2 over seeds 1-100 and the
                         RBSM's geometry study, into ensemble/); summary.csv and MANIFEST.csv keep the other
                         artefacts' rows; figures whose CSV files are missing are skipped
  --quick                the same cell sizes on smaller bodies (plate with a hole 100 mm,
                         disc 100 mm; hole_convergence: s = 6, 3 mm, one seed; ensemble:
                         10 seeds, 4 per geometry), written to
                         target/reproduce-quick/, never to results/
  --check                regenerate everything into a temporary folder and compare with
                         results/ (same files, headers and row counts, numbers within
                         1e-9 + 1e-9 |committed|); fails naming the worst file, line and column
  --models LIST          comma-separated kinematics ids (default: fe-rbsm, rbsm, then every
                         other registered kinematics)
  --arc-half-angle DEG   half-angle of the disc's loaded arcs (default: 5)
  --out DIR              write into DIR instead of results/ (or target/reproduce-quick/)
  --vtk                  also write every sample, load case and model as ParaView files
                         (cells and contact points, .vtu) into target/vtk/
  -h, --help             print this message

Progress goes to stderr. Seeds are fixed and recorded in MANIFEST.csv.
";

#[derive(Debug)]
struct Options {
    only: Option<Vec<&'static Artefact>>,
    quick: bool,
    check: bool,
    models: Option<Vec<String>>,
    arc_half_angle: Option<f64>,
    out: Option<PathBuf>,
    vtk: bool,
}

fn value<'a>(args: &'a [String], k: &mut usize, flag: &str) -> Result<&'a str> {
    *k += 1;
    args.get(*k)
        .map(String::as_str)
        .with_context(|| format!("`{flag}` needs a value\n\n{USAGE}"))
}

fn list(text: &str) -> Vec<String> {
    text.split(',')
        .map(|s| s.trim().to_owned())
        .filter(|s| !s.is_empty())
        .collect()
}

fn parse(args: &[String]) -> Result<Option<Options>> {
    let mut o = Options {
        only: None,
        quick: false,
        check: false,
        models: None,
        arc_half_angle: None,
        out: None,
        vtk: false,
    };
    let mut k = 0;
    while k < args.len() {
        let a = args[k].as_str();
        let (flag, inline) = match a.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f, Some(v)),
            _ => (a, None),
        };
        let take = |k: &mut usize| -> Result<String> {
            match inline {
                Some(v) => Ok(v.to_owned()),
                None => value(args, k, flag).map(str::to_owned),
            }
        };
        match flag {
            "-h" | "--help" => return Ok(None),
            "--quick" => o.quick = true,
            "--check" => o.check = true,
            "--vtk" => o.vtk = true,
            "--only" => {
                let ids = list(&take(&mut k)?);
                if ids.is_empty() {
                    bail!("`--only` needs at least one artefact id");
                }
                let mut chosen = Vec::new();
                for id in &ids {
                    chosen.push(artefacts::find(id)?);
                }
                // Canonical order, no duplicates.
                chosen.sort_by_key(|a| artefacts::ALL.iter().position(|b| b.id == a.id));
                chosen.dedup_by_key(|a| a.id);
                o.only = Some(chosen);
            }
            "--models" => {
                let m = list(&take(&mut k)?);
                if m.is_empty() {
                    bail!("`--models` needs at least one kinematics id");
                }
                o.models = Some(m);
            }
            "--arc-half-angle" => {
                let v = take(&mut k)?;
                let deg: f64 = v
                    .parse()
                    .with_context(|| format!("`--arc-half-angle {v}` is not a number"))?;
                if !(deg > 0.0 && deg < 90.0) {
                    bail!("`--arc-half-angle {v}`: the half-angle must be in (0, 90) degrees");
                }
                o.arc_half_angle = Some(deg);
            }
            "--out" => o.out = Some(PathBuf::from(take(&mut k)?)),
            other => bail!("unknown argument `{other}`\n\n{USAGE}"),
        }
        if inline.is_some() && matches!(flag, "--quick" | "--check" | "--vtk" | "-h" | "--help") {
            bail!("`{flag}` takes no value");
        }
        k += 1;
    }
    if o.check {
        if o.quick {
            bail!("`--check` compares the full-size results with results/; it refuses `--quick`");
        }
        for (given, name) in [
            (o.only.is_some(), "--only"),
            (o.models.is_some(), "--models"),
            (o.arc_half_angle.is_some(), "--arc-half-angle"),
            (o.out.is_some(), "--out"),
            (o.vtk, "--vtk"),
        ] {
            if given {
                bail!("`--check` regenerates the full default set; it refuses `{name}`");
            }
        }
    }
    Ok(Some(o))
}

/// The workspace root, two levels above this crate.
fn workspace_root() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    root.canonicalize().unwrap_or(root)
}

fn progress_printer(start: Instant) -> impl Fn(&str) + Sync {
    move |msg: &str| eprintln!("[reproduce {:6.1} s] {msg}", start.elapsed().as_secs_f64())
}

fn study_config(o: &Options) -> StudyConfig {
    let scale = if o.quick { Scale::Quick } else { Scale::Full };
    // By default the paper's two models first, then every other registered kinematics as extra
    // rows.
    let mut config = StudyConfig::every_model(scale);
    if let Some(m) = &o.models {
        config.models = m.clone();
    }
    if let Some(a) = o.arc_half_angle {
        config.arc_half_angle_deg = a;
    }
    config
}

/// The SVG figures: Figs 7–14 and the convergence figure drawn from the CSV files in `csv_dir`,
/// Figs 5–6 from the regenerated tessellations. A figure whose CSV files are not in `csv_dir`
/// (a partial run into a new folder) is skipped with a note; `--check` finds a missing CSV file
/// through the CSV comparison.
fn draw_figures(config: &StudyConfig, csv_dir: &Path) -> Result<Vec<(String, String)>> {
    let context = || {
        format!(
            "drawing the figures from the CSV files in {}",
            csv_dir.display()
        )
    };
    let missing = |files: &[&str]| -> Vec<String> {
        files
            .iter()
            .filter(|f| !csv_dir.join(f).is_file())
            .map(|f| (*f).to_owned())
            .collect()
    };
    let mut figs = Vec::new();
    let absent = missing(&figures::FIGURE_SOURCES);
    if absent.is_empty() {
        figs.extend(
            figures::figures_from_csv(csv_dir, config.scale, config.arc_half_angle_deg)
                .with_context(context)?,
        );
    } else {
        eprintln!(
            "[reproduce] Figs. 7–14 not drawn: {} missing in {}",
            absent.join(", "),
            csv_dir.display()
        );
    }
    if missing(&[hole_convergence::MEAN_FILE]).is_empty() {
        figs.push(figures::hole_convergence_figure(csv_dir).with_context(context)?);
    } else {
        eprintln!(
            "[reproduce] {} not drawn: {} missing in {}",
            figures::HOLE_CONVERGENCE_FIGURE,
            hole_convergence::MEAN_FILE,
            csv_dir.display()
        );
    }
    if missing(&ensemble::FILES_FOR_FIGURES).is_empty() {
        figs.extend(figures::ensemble_figures(csv_dir).with_context(context)?);
    } else {
        eprintln!(
            "[reproduce] {}, {} not drawn: the ensemble's CSV files are missing in {}",
            figures::ENSEMBLE_TABLES_FIGURE,
            figures::ENSEMBLE_SENSITIVITY_FIGURE,
            csv_dir.display()
        );
    }
    figs.extend(
        figures::mesh_figures(|s| build_tessellation(config.scale, s, config.seeds.of(s)))
            .context("drawing the tessellations")?,
    );
    Ok(figs)
}

fn write_figures(dir: &Path, figs: &[(String, String)]) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for (name, svg) in figs {
        rbsm_io::write_atomic(&dir.join(name), svg.as_bytes())?;
    }
    Ok(())
}

/// Byte comparison of regenerated figures with the committed ones; returns the problems.
fn compare_figures(dir: &Path, figs: &[(String, String)]) -> Vec<String> {
    let mut problems = Vec::new();
    let committed: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".svg"))
                .collect()
        })
        .unwrap_or_default();
    for (name, svg) in figs {
        match std::fs::read(dir.join(name)) {
            Ok(bytes) if bytes == svg.as_bytes() => {}
            Ok(_) => problems.push(format!(
                "`figures/{name}` differs from the figure drawn from the committed CSV files"
            )),
            Err(_) => problems.push(format!("`figures/{name}` is generated but not committed")),
        }
    }
    for name in committed
        .iter()
        .filter(|n| !figs.iter().any(|f| &f.0 == *n))
    {
        problems.push(format!(
            "`figures/{name}` is committed but no longer generated"
        ));
    }
    problems
}

fn generate(o: &Options, previous: Option<&Path>, start: Instant) -> Result<Vec<OutputFile>> {
    let config = study_config(o);
    let scale = config.scale;
    let chosen: Vec<&Artefact> = match &o.only {
        Some(list) => list.clone(),
        None => artefacts::ALL.iter().collect(),
    };
    eprintln!(
        "[reproduce] {} scale, models {}, artefacts {}",
        scale.name(),
        config.models.join(","),
        chosen.iter().map(|a| a.id).collect::<Vec<_>>().join(",")
    );
    let mut study = Study::try_new(config).context("setting up the study")?;
    let progress = progress_printer(start);
    let outputs =
        artefacts::build_all(&mut study, &chosen, &progress).context("computing the artefacts")?;
    if o.vtk {
        let dir = workspace_root().join("target").join("vtk");
        let names = study.write_vtk(&dir).context("writing the VTU files")?;
        eprintln!(
            "[reproduce] wrote {} VTU files into {}",
            names.len(),
            dir.display()
        );
    }
    let previous = if o.only.is_some() { previous } else { None };
    artefacts::assemble(&outputs, previous).context("assembling summary.csv and MANIFEST.csv")
}

/// The subfolders of `results/` that `--check` leaves out: the fracture studies' folders, which
/// their own binary checks (`rbsm-fracture-benchmarks`, `cargo xtask reproduce --only fracture
/// --check`).
const FRACTURE_FOLDERS: &[&str] = &["fracture"];

fn run(o: &Options) -> Result<ExitCode> {
    let start = Instant::now();
    let root = workspace_root();
    let results = root.join("results");
    if o.check {
        let scratch =
            std::env::temp_dir().join(format!("rbsm-reproduce-check-{}", std::process::id()));
        let files = generate(o, None, start)?;
        write_folder(&scratch, &files)
            .with_context(|| format!("writing the regenerated files to {}", scratch.display()))?;
        let report = compare_folders(&results, &scratch, FRACTURE_FOLDERS);
        let _ = std::fs::remove_dir_all(&scratch);
        let report = report.context("comparing with results/")?;
        for p in &report.problems {
            eprintln!("check: {p}");
        }
        // The figures: drawn again from the committed CSV files, compared byte for byte.
        let figs = draw_figures(&study_config(o), &results)?;
        let figure_problems = compare_figures(&results.join(figures::FIGURE_DIR), &figs);
        for p in &figure_problems {
            eprintln!("check: {p}");
        }
        if !figure_problems.is_empty() {
            eprintln!(
                "error: {} figure(s) differ; run `cargo xtask reproduce` and commit results/",
                figure_problems.len()
            );
            return Ok(ExitCode::FAILURE);
        }
        eprintln!("check: {} figures identical", figs.len());
        if let Some(w) = report.worst.as_ref().filter(|w| w.ratio > 0.0) {
            eprintln!(
                "check: largest difference: {} line {}, column `{}`: committed {}, regenerated {} ({:.3e} of the tolerance)",
                w.file, w.line, w.column, w.committed, w.fresh, w.ratio
            );
        }
        if report.passed() {
            eprintln!(
                "check: passed: {} files, {} numbers within 1e-9 + 1e-9 |b| ({:.1} s)",
                report.files,
                report.numbers,
                start.elapsed().as_secs_f64()
            );
            return Ok(ExitCode::SUCCESS);
        }
        let worst = report
            .worst
            .as_ref()
            .filter(|w| w.ratio > 1.0)
            .map(|w| format!("; worst: {} line {}, column `{}`", w.file, w.line, w.column))
            .unwrap_or_default();
        eprintln!(
            "error: results/ differs from a fresh run: {} structural or text problems, {} of {} numbers outside the tolerance{worst}",
            report.problems.len(),
            report.numbers_failed,
            report.numbers
        );
        return Ok(ExitCode::FAILURE);
    }
    let out = match (&o.out, o.quick) {
        (Some(dir), _) => dir.clone(),
        (None, true) => root.join("target").join("reproduce-quick"),
        (None, false) => results,
    };
    let files = generate(o, Some(&out), start)?;
    write_folder(&out, &files)
        .with_context(|| format!("writing the results to {}", out.display()))?;
    let figs = draw_figures(&study_config(o), &out)?;
    write_figures(&out.join(figures::FIGURE_DIR), &figs)?;
    eprintln!(
        "[reproduce] drew {} figures into {}",
        figs.len(),
        out.join(figures::FIGURE_DIR).display()
    );
    eprintln!(
        "[reproduce] wrote {} files to {} in {:.1} s",
        files.len(),
        out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = parse(&args).and_then(|o| match o {
        None => {
            print!("{USAGE}");
            Ok(ExitCode::SUCCESS)
        }
        Some(o) => run(&o),
    });
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
