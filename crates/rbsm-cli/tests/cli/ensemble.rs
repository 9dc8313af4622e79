//! `rbsm ensemble` and `rbsm merge`: results independent of `--jobs`, shards merged bit for bit,
//! failed seeds, and every kind of bad input named.

use std::path::PathBuf;

use rbsm_cli::{CliError, EnsembleOptions, SeedRange};

use crate::{Csv, SMALL, Scratch, rbsm, texts};

/// [`SMALL`] with two kinematics, a probe and a uniform reference.
fn case(extra: &str) -> String {
    format!(
        "{SMALL}\n[kinematics]\nids = [\"fe-rbsm\", \"rbsm\"]\n\n[ensemble]\nprobes = [[20.0, 10.0]]\nreference = {{ kind = \"uniform\", sigma = [1.0, 0.0, 0.0] }}\n{extra}"
    )
}

fn read(dir: &str, file: &str) -> String {
    std::fs::read_to_string(PathBuf::from(dir).join(file)).unwrap()
}

fn run(args: &[&str]) -> (bool, String) {
    let o = rbsm(args);
    let (_, err) = texts(&o);
    (o.status.success(), err)
}

#[test]
fn results_do_not_depend_on_jobs_and_shards_merge_bit_for_bit() {
    let s = Scratch::new("ensemble-jobs");
    let c = s.case("c.toml", &case(""));
    let (one, two) = (s.arg("one"), s.arg("two"));
    for (out, jobs) in [(&one, "1"), (&two, "2")] {
        let (ok, err) = run(&[
            "ensemble", &c, "--seeds", "1..5", "--jobs", jobs, "--out", out, "-q",
        ]);
        assert!(ok, "{err}");
    }
    for f in ["runs.csv", "ensemble.csv", "failures.csv"] {
        assert_eq!(read(&one, f), read(&two, f), "{f}");
    }
    let runs = Csv::read(&PathBuf::from(&one).join("runs.csv"));
    assert_eq!(runs.rows.len(), 10, "5 seeds × 2 kinematics");
    // The seeds differ: not one mesh five times.
    let stds: Vec<&str> = runs
        .rows
        .iter()
        .map(|r| r["sigma_yy_std_mpa"].as_str())
        .collect();
    assert!(stds.windows(2).any(|w| w[0] != w[1]));
    // The FE-RBSM is exact under uniform tension: its rms error is round-off.
    for r in runs.rows.iter().filter(|r| r["model"] == "fe-rbsm") {
        assert!(Csv::f(r, "rms_error_sigma_xx_mpa") < 1e-9, "{r:?}");
        assert!(Csv::f(r, "probe0_u_mm") > 0.0);
    }
    // Three shards, merged: the same files as one process.
    let mut shards = Vec::new();
    for k in 0..3 {
        let out = s.arg(&format!("shard{k}"));
        let shard = format!("{k}/3");
        let (ok, err) = run(&[
            "ensemble", &c, "--seeds", "1..5", "--shard", &shard, "--out", &out, "-q",
        ]);
        assert!(ok, "{err}");
        shards.push(out);
    }
    let shard0 = Csv::read(&PathBuf::from(&shards[0]).join("runs.csv"));
    let seeds: Vec<&str> = shard0.rows.iter().map(|r| r["seed"].as_str()).collect();
    assert_eq!(seeds, ["1", "1", "4", "4"], "positions 0 and 3 of 1..5");
    let merged = s.arg("merged");
    let mut args = vec!["merge"];
    // In another order than the shards' numbers: the merge sorts by seed.
    args.extend([&shards[2], &shards[0], &shards[1]].map(String::as_str));
    args.extend(["--out", &merged]);
    let (ok, err) = run(&args);
    assert!(ok, "{err}");
    for f in ["runs.csv", "ensemble.csv", "failures.csv"] {
        assert_eq!(read(&one, f), read(&merged, f), "{f}");
    }
}

#[test]
fn merge_refuses_shards_that_do_not_belong_together() {
    let s = Scratch::new("ensemble-merge");
    let c = s.case("c.toml", &case(""));
    let other = s.case("d.toml", &case("boundary_distance = 1.0\n"));
    let shard = |case: &str, name: &str, shard: &str, extra: &[&str]| {
        let out = s.arg(name);
        let mut args = vec![
            "ensemble", case, "--seeds", "1..4", "--shard", shard, "--out", &out, "-q",
        ];
        args.extend(extra);
        let (ok, err) = run(&args);
        assert!(ok, "{err}");
        out
    };
    let a0 = shard(&c, "a0", "0/2", &[]);
    let a1 = shard(&c, "a1", "1/2", &[]);
    let b1 = shard(&other, "b1", "1/2", &[]);
    let k1 = shard(&c, "k1", "1/2", &["--kinematics", "rbsm"]);
    let t1 = shard(&c, "t1", "1/3", &[]);
    let out = s.arg("m");
    for (shards, want) in [
        (vec![&a0, &b1], "another case"),
        (vec![&a0, &k1], "other kinematics"),
        (vec![&a0, &t1], "one of 2 shards"),
        (vec![&a0, &a0], "given twice"),
        (vec![&a0], "missing"),
    ] {
        let mut args = vec!["merge"];
        args.extend(shards.iter().map(|p| p.as_str()));
        args.extend(["--out", &out]);
        let (ok, err) = run(&args);
        assert!(!ok && err.contains(want), "{want}: {err}");
        assert!(!PathBuf::from(&out).exists(), "nothing written");
    }
    let (ok, err) = run(&["merge", &a0, &c, "--out", &out]);
    assert!(!ok && err.contains("summary.json"), "{err}");
    let (ok, err) = run(&["merge", &a0, &a1, "--out", &out]);
    assert!(ok, "{err}");
}

#[test]
fn bad_seed_ranges_shards_and_folders_are_named() {
    let s = Scratch::new("ensemble-bad");
    let c = s.case("c.toml", &case(""));
    let out = s.arg("out");
    for (seeds, shard, want) in [
        ("", None, "the seed range is empty"),
        ("9..3", None, "reversed"),
        ("1..x", None, "`x` is not an unsigned integer"),
        ("1..2", Some("0/0"), "0 ≤ K < M"),
        ("1..2", Some("2/2"), "0 ≤ K < M"),
        ("1..2", Some("2/3"), "the shard has no seeds"),
    ] {
        let mut args = vec!["ensemble", &c, "--seeds", seeds, "--out", &out];
        if let Some(sh) = shard {
            args.extend(["--shard", sh]);
        }
        let (ok, err) = run(&args);
        assert!(!ok && err.contains(want), "{seeds} {shard:?}: {err}");
    }
    // An unwritable folder: its parent is a file. Refused before any seed is solved.
    std::fs::write(s.path("file"), "x").unwrap();
    let bad = s.arg("file/out");
    let (ok, err) = run(&["ensemble", &c, "--seeds", "1..2", "--out", &bad]);
    assert!(
        !ok && err.contains("cannot write the output folder"),
        "{err}"
    );
    let lattice = s.case(
        "l.toml",
        &SMALL.replace(
            "kind = \"random\"\ns = 2.0\nseed = 5",
            "kind = \"lattice\"\ns = 2.0",
        ),
    );
    let (ok, err) = run(&["ensemble", &lattice, "--seeds", "1..2", "--out", &out]);
    assert!(!ok && err.contains("kind = \"random\""), "{err}");
}

#[test]
fn a_failed_seed_is_reported_and_the_others_are_written() {
    let s = Scratch::new("ensemble-fail");
    let c = s.case("c.toml", &case(""));
    let out = s.path("out");
    let opts = EnsembleOptions {
        seeds: SeedRange::parse("1..4").unwrap(),
        kinematics: None,
        jobs: Some(2),
        shard: None,
        quiet: true,
        fail_seeds: vec![3],
    };
    let e = rbsm_cli::ensemble(c.as_ref(), &out, &opts).unwrap_err();
    match &e {
        CliError::SeedsFailed { failed, total, .. } => {
            assert_eq!(*total, 4);
            assert_eq!(failed.len(), 1);
            assert_eq!(failed[0].0, 3);
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("seed 3"), "{e}");
    let runs = Csv::read(&out.join("runs.csv"));
    let seeds: Vec<&str> = runs.rows.iter().map(|r| r["seed"].as_str()).collect();
    assert_eq!(seeds, ["1", "1", "2", "2", "4", "4"]);
    let failures = Csv::read(&out.join("failures.csv"));
    assert_eq!(failures.rows.len(), 1);
    assert_eq!(failures.rows[0]["seed"], "3");
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("seed 3 made to fail"), "{summary}");
}

#[test]
fn the_lame_reference_measures_the_annulus() {
    // The annulus example under 10 MPa inside: the FE-RBSM's interior CP stresses follow Lamé's
    // ring within 0.26 MPa rms (seed 1), against 3.5 MPa from a wrong (unloaded) reference.
    let s = Scratch::new("ensemble-lame");
    let text = std::fs::read_to_string(crate::example("annulus.toml")).unwrap();
    let with = |p: f64| {
        format!(
            "{text}\n[ensemble]\nreference = {{ kind = \"lame\", centre = [0.0, 0.0], inner_radius = 40.0, outer_radius = 100.0, p_inner = {p} }}\n"
        )
    };
    let mut rms = Vec::new();
    for (name, p) in [("right", 10.0), ("wrong", 0.0)] {
        let c = s.case(&format!("{name}.toml"), &with(p));
        let out = s.arg(name);
        let (ok, err) = run(&[
            "ensemble",
            &c,
            "--seeds",
            "1..2",
            "--kinematics",
            "fe-rbsm",
            "--out",
            &out,
            "-q",
        ]);
        assert!(ok, "{err}");
        let runs = Csv::read(&PathBuf::from(&out).join("runs.csv"));
        rms.push(Csv::f(&runs.rows[0], "interior_rms_error_sigma_xx_mpa"));
    }
    assert!(rms[0] < 0.5 && rms[1] > 2.0, "{rms:?}");
    let bad = s.case(
        "bad.toml",
        &format!("{text}\n[ensemble]\nreference = {{ kind = \"lame\", centre = [0.0, 0.0], inner_radius = 100.0, outer_radius = 40.0, p_inner = 1.0 }}\n"),
    );
    let (ok, err) = run(&["ensemble", &bad, "--seeds", "1", "--out", &s.arg("bad")]);
    assert!(!ok && err.contains("reference (lame)"), "{err}");
}
