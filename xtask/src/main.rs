//! Project automation for the rbsm workspace, run as `cargo xtask <command>`.
//!
//! The xtask depends on no crate of the workspace: every numerical step is delegated to
//! `cargo run --release -p <crate> --bin <tool>`, so the numerics always run optimised and the
//! automation itself compiles in a second.

mod docs;

use std::process::{Command, ExitCode};

const USAGE: &str = "\
usage: cargo xtask <command> [args]

commands:
  reproduce [--only LIST] [--quick] [--check] [--all]
      regenerate the tables and figures of Safarnejad & Shahbeyk (2016) into results/;
      `--only fracture` runs the fracture studies instead (rbsm-fracture-benchmarks: the
      issue's sizes into results/fracture/, about 7.5 h on two cores, each finished run kept
      in target/fracture-runs/ so that an interrupted run resumes; with --quick the small
      meshes CI checks, into results/fracture-quick/, minutes), `--all` the paper's artefacts
      and then them
  phases [--kinematics ID] [--cells N[,N...]] [--ordering nd|nd-cover|amd]
         [--form auto|assembled|augmented] [--refactorize] [--sampler grid|plain|tiled]
      time the pipeline phase by phase (uniaxial tension, square of side sqrt(N) mm, s = 1 mm),
      one fresh release process per size; default sizes 1e4, 1e5, 1e6, kinematics fe-rbsm;
      the form of the linear system as the rbsm command chooses it (augmented for the RBSM)
  docs [--check | --print NAME]
      rewrite the generated blocks of README.md and docs/src/**/*.md (between
      `<!-- begin generated: NAME -->` and `<!-- end generated: NAME -->`) with the tables
      made from the committed CSVs of results/ and the case-file reference of `rbsm schema
      --markdown`; --check writes nothing and fails on a block that differs, an unknown or
      unused generator, or a malformed block; --print NAME prints one generator's text
      (an unknown NAME lists them)
  help
      print this message
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("reproduce") => reproduce(&args[1..]),
        Some("phases") => phases(&args[1..]),
        Some("docs") => docs::run(&args[1..]),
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

/// Builds `<package> --bin <bin>` in release mode with cargo's progress shown (the first build
/// of a clean clone compiles every dependency optimised, which takes minutes on two cores; a
/// silent terminal would look hung), after one line saying so.
fn build_release_bin(cargo: &str, package: &str, bin: &str) -> Result<(), ExitCode> {
    eprintln!(
        "xtask: building `{package} --bin {bin}` (release; from a clean clone this takes several minutes, cargo's progress follows)"
    );
    let status = Command::new(cargo)
        .args([
            "build",
            "--release",
            "--locked",
            "-p",
            package,
            "--bin",
            bin,
        ])
        .status();
    match status {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => {
            eprintln!("error: building `{package} --bin {bin}` failed ({s})");
            Err(ExitCode::FAILURE)
        }
        Err(e) => {
            eprintln!("error: could not start cargo: {e}");
            Err(ExitCode::FAILURE)
        }
    }
}

/// Builds (with progress) and then runs `cargo run --release -p <package> --bin <bin> --
/// <args>` quietly (the build is then up to date), forwarding its exit code.
fn run_release_bin(package: &str, bin: &str, args: &[String]) -> ExitCode {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    if let Err(code) = build_release_bin(&cargo, package, bin) {
        return code;
    }
    let status = Command::new(cargo)
        .args([
            "run",
            "--release",
            "--quiet",
            "--locked",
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
    // `--only` may name `fracture` (the fracture studies, their own binary) beside the paper's
    // artefacts; `--all` runs both.
    let mut paper: Vec<String> = Vec::new();
    let mut fracture = false;
    let mut all = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let (flag, inline) = match a.split_once('=') {
            Some((f, v)) if f == "--only" => (f, Some(v.to_owned())),
            _ => (a.as_str(), None),
        };
        match flag {
            "--all" => all = true,
            "--only" => {
                let Some(v) = inline.or_else(|| it.next().cloned()) else {
                    eprintln!("error: `--only` needs a value");
                    return ExitCode::from(2);
                };
                let rest: Vec<&str> = v
                    .split(',')
                    .map(str::trim)
                    .filter(|s| {
                        let f = *s == "fracture";
                        fracture |= f;
                        !f && !s.is_empty()
                    })
                    .collect();
                if !rest.is_empty() {
                    paper.push("--only".into());
                    paper.push(rest.join(","));
                }
            }
            _ => paper.push(a.clone()),
        }
    }
    // The options both binaries take.
    let shared: Vec<String> = paper
        .iter()
        .filter(|a| matches!(a.as_str(), "--quick" | "--check"))
        .cloned()
        .collect();
    let paper_wanted = all || !fracture || paper.iter().any(|a| a == "--only");
    if paper_wanted {
        let code = run_release_bin("rbsm-paper-safarnejad2016", "reproduce", &paper);
        if code != ExitCode::SUCCESS || !(all || fracture) {
            return code;
        }
    }
    run_release_bin("rbsm-fracture-benchmarks", "fracture", &shared)
}

/// Runs the `phases` binary once per size in a fresh process and prints one table.
fn phases(args: &[String]) -> ExitCode {
    let mut sizes: Vec<String> = vec!["10000".into(), "100000".into(), "1000000".into()];
    let mut pass: Vec<String> = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--cells" => match it.next() {
                Some(v) => sizes = v.split(',').map(str::to_owned).collect(),
                None => {
                    eprintln!("error: --cells needs a value");
                    return ExitCode::from(2);
                }
            },
            "--refactorize" => pass.push(a.clone()),
            "--kinematics" | "--ordering" | "--seed" | "--form" | "--sampler" => match it.next() {
                Some(v) => {
                    pass.push(a.clone());
                    pass.push(v.clone());
                }
                None => {
                    eprintln!("error: {a} needs a value");
                    return ExitCode::from(2);
                }
            },
            other => {
                eprintln!("error: unknown argument `{other}`\n\n{USAGE}");
                return ExitCode::from(2);
            }
        }
    }
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    if let Err(code) = build_release_bin(&cargo, "rbsm-solver", "phases") {
        return code;
    }
    let mut columns: Vec<Vec<(String, String)>> = Vec::new();
    for n in &sizes {
        eprintln!("phases: {n} cells ...");
        let out = Command::new(&cargo)
            .args([
                "run",
                "--release",
                "--quiet",
                "-p",
                "rbsm-solver",
                "--bin",
                "phases",
                "--",
                "--machine",
                "--cells",
                n,
            ])
            .args(&pass)
            .output();
        let out = match out {
            Ok(o) if o.status.success() => o,
            Ok(o) => {
                eprintln!(
                    "error: phases --cells {n} failed:\n{}",
                    String::from_utf8_lossy(&o.stderr)
                );
                return ExitCode::FAILURE;
            }
            Err(e) => {
                eprintln!("error: could not start cargo: {e}");
                return ExitCode::FAILURE;
            }
        };
        let text = String::from_utf8_lossy(&out.stdout);
        columns.push(
            text.lines()
                .filter_map(|l| {
                    let l = l.strip_prefix("phase ").unwrap_or(l);
                    let mut w = l.split_whitespace();
                    Some((w.next()?.to_owned(), w.next()?.to_owned()))
                })
                .collect(),
        );
    }
    let rows = [
        "nuclei",
        "tessellate",
        "pattern",
        "assemble",
        "order",
        "factorize",
        "solve",
        "post",
        "total",
        "refactorize",
        "peak_mb",
        "peak_nuclei",
        "peak_tessellate",
        "peak_pattern",
        "peak_order",
        "peak_assemble",
        "peak_factorize",
        "peak_solve",
        "peak_post",
        "form",
        "cells",
        "dofs",
        "order_n",
        "nnz",
        "factor_len",
        "cps",
    ];
    let value = |col: &Vec<(String, String)>, key: &str| {
        col.iter()
            .find(|(k, _)| k == key)
            .map_or("-".to_owned(), |(_, v)| v.clone())
    };
    print!("{:<12}", "phase");
    for c in &columns {
        print!("{:>14}", value(c, "cells"));
    }
    println!();
    for r in rows {
        let unit = match r {
            r if r.starts_with("peak_") => " MB",
            "cells" | "dofs" | "order_n" | "nnz" | "factor_len" | "cps" | "form" => "",
            _ => " s",
        };
        print!("{:<12}", r);
        for c in &columns {
            let v = value(c, r);
            let v = match v.parse::<f64>() {
                Ok(x) if unit == " s" => format!("{x:.3}{unit}"),
                Ok(x) if unit == " MB" => format!("{x:.0}{unit}"),
                _ => v,
            };
            print!("{v:>14}");
        }
        println!();
    }
    ExitCode::SUCCESS
}
