//! The command under an address-space limit of 1 GB (`ulimit -v 1048576`): the memory estimate
//! reads the limit (`RLIMIT_AS`) and refuses, before any allocation, the linear, incremental and
//! ensemble runs that would exceed it, naming the limit; a run that fits completes under it.

use std::process::{Command, Output};

use crate::{CRACKING, SMALL, Scratch, texts};

/// `rbsm args…` in a shell whose address space is limited to 1 GB.
fn under_1_gb(args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 1048576 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_rbsm"))
        .args(args)
        .output()
        .expect("sh runs")
}

fn refused(args: &[&str], parts: &[&str]) {
    let o = under_1_gb(args);
    let (out, err) = texts(&o);
    assert_eq!(o.status.code(), Some(1), "stdout: {out}\nstderr: {err}");
    for p in ["too large", "the address-space limit (ulimit -v)"]
        .iter()
        .chain(parts)
    {
        assert!(err.contains(p), "expected `{p}` in: {err}");
    }
}

/// A square of side `side` mm at s = 1 mm (about side² cells).
fn square(side: f64) -> String {
    SMALL
        .replace("max = [20.0, 10.0]", &format!("max = [{side}, {side}]"))
        .replace("s = 2.0", "s = 1.0")
}

#[test]
fn a_linear_run_beyond_the_limit_is_refused_and_one_within_it_completes() {
    let dir = Scratch::new("res-linear");
    // 4·10⁵ FE-RBSM cells: about 1.4 GB.
    let big = dir.case("big.toml", &square(632.0));
    refused(&["run", &big, "--out", &dir.arg("out"), "-q"], &["cells"]);
    refused(&["check", &big, "-q"], &["cells"]);
    // 2 500 cells: a few tens of MB, run to the end under the limit.
    let small = dir.case("small.toml", &square(50.0));
    let o = under_1_gb(&["run", &small, "--out", &dir.arg("out"), "-q"]);
    assert!(o.status.success(), "{}", texts(&o).1);
    assert_eq!(dir.entries(), ["big.toml", "out", "small.toml"]);
}

#[test]
fn an_incremental_run_beyond_the_limit_is_refused_by_cells_and_by_steps() {
    let dir = Scratch::new("res-incremental");
    // 40 000 cells under Newton's LU (42 kB a cell): about 1.7 GB.
    let cells = dir.case(
        "cells.toml",
        &CRACKING
            .replace("max = [20.0, 20.0]", "max = [200.0, 200.0]")
            .replace("s = 4.0", "s = 1.0")
            .replace("at = [10.0, 0.0]", "at = [100.0, 0.0]"),
    );
    refused(&["run", &cells, "--out", &dir.arg("out"), "-q"], &["cells"]);
    // Ten million steps' records: about 2 GB.
    let steps = dir.case(
        "steps.toml",
        &CRACKING.replace("save_every = 4", "save_every = 4\nmax_steps = 10000000"),
    );
    refused(&["check", &steps, "-q"], &["steps", "max_steps"]);
    assert_eq!(dir.entries(), ["cells.toml", "steps.toml"]);
}

#[test]
fn an_ensemble_beyond_the_limit_is_refused_by_its_seeds_and_by_one_seed() {
    let dir = Scratch::new("res-ensemble");
    let c = dir.case("c.toml", SMALL);
    // A million seeds' rows: about 2 GB (the machine's 24 GB would hold them).
    refused(
        &[
            "ensemble",
            &c,
            "--seeds",
            "1..1000000",
            "--out",
            &dir.arg("out"),
        ],
        &["1000000 seeds", "--shard"],
    );
    // One seed of 4·10⁵ cells: about 1.4 GB.
    let big = dir.case("big.toml", &square(632.0));
    refused(
        &[
            "ensemble",
            &big,
            "--seeds",
            "1..2",
            "--out",
            &dir.arg("out"),
        ],
        &["cells"],
    );
    assert_eq!(dir.entries(), ["big.toml", "c.toml"]);
}
