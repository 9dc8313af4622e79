//! Project automation for the rbsm workspace, run as `cargo xtask <command>`.
//!
//! The xtask depends on no crate of the workspace: every numerical step is delegated to
//! `cargo run --release -p <crate> --bin <tool>`, so the numerics always run optimised and the
//! automation itself compiles in a second.

use std::process::{Command, ExitCode};

const USAGE: &str = "\
usage: cargo xtask <command> [args]

commands:
  reproduce [--only LIST] [--quick] [--check]
      regenerate the tables and figures of Safarnejad & Shahbeyk (2016) into results/
  help
      print this message
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("reproduce") => reproduce(&args[1..]),
        Some("help") | Some("--help") | Some("-h") => {
            print!("{USAGE}");
            ExitCode::SUCCESS
        }
        Some(other) => {
            eprintln!("error: unknown xtask command `{other}`\n\n{USAGE}");
            ExitCode::from(2)
        }
        None => {
            eprintln!("error: no xtask command given\n\n{USAGE}");
            ExitCode::from(2)
        }
    }
}

/// Runs `cargo run --release -p <package> --bin <bin> -- <args>` and forwards its exit code.
fn run_release_bin(package: &str, bin: &str, args: &[String]) -> ExitCode {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let status = Command::new(cargo)
        .args([
            "run",
            "--release",
            "--quiet",
            "-p",
            package,
            "--bin",
            bin,
            "--",
        ])
        .args(args)
        .status();
    match status {
        Ok(s) if s.success() => ExitCode::SUCCESS,
        Ok(s) => {
            eprintln!("error: `{package} --bin {bin}` failed ({s})");
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("error: could not start cargo: {e}");
            ExitCode::FAILURE
        }
    }
}

fn reproduce(args: &[String]) -> ExitCode {
    let manifest = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../crates/rbsm-paper-safarnejad2016/Cargo.toml");
    if !manifest.exists() {
        eprintln!(
            "error: `cargo xtask reproduce` needs the crate `rbsm-paper-safarnejad2016`, which does \
             not exist yet (it lands with the reproduction issue). Nothing was written to results/."
        );
        return ExitCode::FAILURE;
    }
    run_release_bin("rbsm-paper-safarnejad2016", "reproduce", args)
}
