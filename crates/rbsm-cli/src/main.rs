//! `rbsm`: rigid-body-spring models (FE-RBSM, RBSM) of 2D elastic problems described in a TOML
//! case file. Units N, mm, MPa. See `docs/src/case-file.md` (or `rbsm schema`) for the case
//! file.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{Args, Parser, Subcommand};
use rbsm_cli::Options;

/// Rigid-body-spring models of 2D elastic continua (units N, mm, MPa).
#[derive(Debug, Parser)]
#[command(name = "rbsm", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Solve a case with each kinematics and write cells.csv, contact_points.csv,
    /// triangles.csv, reactions.csv, summary.json (and .vtu files if asked) into a folder; with
    /// `[analysis] kind = "incremental"`, load steps: ID.steps.csv, ID.cps.STEP.csv per saved
    /// step, ID.cracks.svg (and ID.cells.STEP.vtu, ID.cps.STEP.vtu, ID.pvd if asked).
    Run {
        #[command(flatten)]
        common: Common,
        /// Output folder, written atomically (default: rbsm-out/NAME, NAME the case file's stem).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Kinematics to run, comma-separated (overrides `ids` of the case's `kinematics`
        /// table; see `rbsm list`).
        #[arg(long, value_name = "IDS", value_delimiter = ',')]
        kinematics: Option<Vec<String>>,
    },
    /// Build the nuclei and the tessellation only; write cells.csv, triangles.csv,
    /// summary.json (and mesh.vtu if asked).
    Mesh {
        #[command(flatten)]
        common: Common,
        /// Output folder, written atomically (default: rbsm-out/NAME, NAME the case file's stem).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Validate a case (file, material, domain, tessellation, parts, conditions, restraint
    /// against rigid motion) without solving it.
    Check {
        #[command(flatten)]
        common: Common,
        /// Kinematics to check, comma-separated (overrides `ids` of the case's `kinematics`
        /// table).
        #[arg(long, value_name = "IDS", value_delimiter = ',')]
        kinematics: Option<Vec<String>>,
    },
    /// Solve the case once per seed (replacing `[tessellation] seed`), every kinematics on the
    /// same tessellation per seed, seeds in parallel; write runs.csv (one row per seed and
    /// kinematics), ensemble.csv (mean, std, 95 % CI of the mean, min, max, 5 % and 95 %
    /// quantiles of every column over the seeds), failures.csv and summary.json.
    Ensemble {
        /// The case file (TOML).
        #[arg(value_name = "CASE.toml")]
        case: PathBuf,
        /// Seeds A..B, both included (e.g. 1..100).
        #[arg(long, value_name = "A..B")]
        seeds: String,
        /// Kinematics to run, comma-separated (overrides the case's `ids`).
        #[arg(long, value_name = "IDS", value_delimiter = ',')]
        kinematics: Option<Vec<String>>,
        /// Seeds solved at once (threads; default one per core). Results do not depend on it.
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// Run only shard K of M (0 <= K < M): the seeds whose position in the list is K mod M.
        #[arg(long, value_name = "K/M")]
        shard: Option<String>,
        /// Output folder, written atomically.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Print no progress on stderr.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Merge the shard folders of one ensemble (`rbsm ensemble --shard K/M`) into the folder
    /// one process over all seeds writes (ensemble.csv identical, bit for bit).
    Merge {
        /// The shard folders.
        #[arg(value_name = "SHARD", required = true)]
        shards: Vec<PathBuf>,
        /// Output folder, written atomically.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// List the registered kinematics with their parameters, the domain kinds, boundary tags,
    /// part selectors and condition kinds a case file can use.
    List,
    /// Print the case file's reference: every section, key, type, default and unit, and every
    /// `kind` of the tagged tables with its keys (plain text; Markdown with `--markdown`, the
    /// reference of docs/src/case-file.md).
    Schema {
        /// Markdown: one table per section and kind (key | type | default | unit | meaning).
        #[arg(long)]
        markdown: bool,
    },
}

#[derive(Debug, Args)]
struct Common {
    /// The case file (TOML).
    #[arg(value_name = "CASE.toml")]
    case: PathBuf,
    /// Print no progress on stderr.
    #[arg(long, short)]
    quiet: bool,
    /// Run even if the estimated memory exceeds what the machine has available.
    #[arg(long)]
    ignore_memory_estimate: bool,
}

impl Common {
    fn options(&self, kinematics: Option<Vec<String>>) -> Options {
        Options {
            kinematics,
            quiet: self.quiet,
            ignore_memory_estimate: self.ignore_memory_estimate,
            write_fault: None,
        }
    }
}

fn default_out(case: &Path) -> PathBuf {
    let stem = case
        .file_stem()
        .map_or_else(|| "case".into(), |s| s.to_string_lossy().into_owned());
    Path::new("rbsm-out").join(stem)
}

fn print(report: &rbsm_cli::Report) {
    for line in &report.lines {
        println!("{line}");
    }
}

fn execute(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run {
            common,
            out,
            kinematics,
        } => {
            let out = out.unwrap_or_else(|| default_out(&common.case));
            let report = rbsm_cli::run(&common.case, &out, &common.options(kinematics))
                .with_context(|| format!("rbsm run {}", common.case.display()))?;
            print(&report);
        }
        Command::Mesh { common, out } => {
            let out = out.unwrap_or_else(|| default_out(&common.case));
            let report = rbsm_cli::mesh(&common.case, &out, &common.options(None))
                .with_context(|| format!("rbsm mesh {}", common.case.display()))?;
            print(&report);
        }
        Command::Check { common, kinematics } => {
            let report = rbsm_cli::check(&common.case, &common.options(kinematics))
                .with_context(|| format!("rbsm check {}", common.case.display()))?;
            print(&report);
        }
        Command::Ensemble {
            case,
            seeds,
            kinematics,
            jobs,
            shard,
            out,
            quiet,
        } => {
            let opts = rbsm_cli::EnsembleOptions {
                seeds: rbsm_cli::SeedRange::parse(&seeds)?,
                kinematics,
                jobs,
                shard: shard.as_deref().map(rbsm_cli::Shard::parse).transpose()?,
                quiet,
                fail_seeds: Vec::new(),
            };
            let report = rbsm_cli::ensemble(&case, &out, &opts)
                .with_context(|| format!("rbsm ensemble {}", case.display()))?;
            print(&report);
        }
        Command::Merge { shards, out } => {
            let report = rbsm_cli::merge(&shards, &out).context("rbsm merge")?;
            print(&report);
        }
        Command::List => print!("{}", rbsm_cli::list_text()),
        Command::Schema { markdown } => {
            let text = if markdown {
                rbsm_cli::schema::markdown()
            } else {
                rbsm_cli::schema::text()
            };
            std::io::stdout()
                .lock()
                .write_all(text.as_bytes())
                .context("rbsm schema: cannot write to stdout")?;
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Err(e) = rbsm_cli::interrupt::install() {
        eprintln!(
            "rbsm: warning: cannot handle SIGINT and SIGTERM ({e}); an interrupted run leaves its temporary folder, removed by the next run into the same folder"
        );
    }
    match execute(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // The context line and the error itself: every `CliError` message already carries
            // its cause, so the deeper chain would only repeat it.
            let mut chain = e.chain();
            let top = chain.next().map(ToString::to_string).unwrap_or_default();
            match chain.next() {
                Some(cause) => eprintln!("error: {top}: {cause}"),
                None => eprintln!("error: {top}"),
            }
            ExitCode::FAILURE
        }
    }
}
