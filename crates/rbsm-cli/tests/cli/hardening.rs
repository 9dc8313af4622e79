//! Issue 41's hostile but realistic inputs: resource-sized flags and keys refused or capped before
//! anything is allocated, analyses that would mean nothing refused by `check` and `run`, and
//! messages a user can act on.

use std::path::Path;
use std::time::Instant;

use crate::{CRACKING, SMALL, Scratch, rbsm, texts};

/// Runs `rbsm` expecting a clean failure: exit code 1, no panic; returns stderr.
fn fails(args: &[&str]) -> String {
    let o = rbsm(args);
    let (out, err) = texts(&o);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{args:?}\nstdout: {out}\nstderr: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.starts_with("error: "), "{err}");
    err
}

fn assert_contains(text: &str, parts: &[&str]) {
    for p in parts {
        assert!(text.contains(p), "expected `{p}` in: {text}");
    }
}

/// No number longer than 25 digits and no `Debug` text of an internal type.
fn assert_readable(text: &str) {
    assert!(
        !text
            .split(|c: char| !c.is_ascii_digit())
            .any(|run| run.len() > 25),
        "a huge number printed in full: {text}"
    );
    for debug in ["NonPositivePivot", "ZeroPivot", "Some(", "{ index"] {
        assert!(!text.contains(debug), "debug text `{debug}`: {text}");
    }
}

fn ensemble_case(dir: &Scratch) -> String {
    dir.case("c.toml", SMALL)
}

#[test]
fn seed_ranges_beyond_the_memory_are_refused_before_anything_is_allocated() {
    let dir = Scratch::new("hard-seeds");
    let c = ensemble_case(&dir);
    let out = dir.arg("out");
    // The whole 64-bit range: 2^64 seeds (the count overflowed a u64 and panicked).
    let e = fails(&[
        "ensemble",
        &c,
        "--seeds",
        "0..18446744073709551615",
        "--out",
        &out,
    ]);
    assert_contains(&e, &["too large", "18446744073709551616 seeds", "--shard"]);
    assert_readable(&e);
    // A typo for 1..4000: 4·10⁹ seeds tried to allocate 32 GB.
    let t = Instant::now();
    let e = fails(&["ensemble", &c, "--seeds", "1..4000000000", "--out", &out]);
    assert!(t.elapsed().as_secs_f64() < 10.0, "refused at once");
    assert_contains(&e, &["too large", "4000000000 seeds", "MB"]);
    // Beyond 64 bits, and one shard of the whole range (a single seed) runs.
    let e = fails(&[
        "ensemble",
        &c,
        "--seeds",
        "1..18446744073709551616",
        "--out",
        &out,
    ]);
    assert_contains(
        &e,
        &["--seeds", "beyond the largest seed", "18446744073709551615"],
    );
    let o = rbsm(&[
        "ensemble",
        &c,
        "--seeds",
        "18446744073709551614..18446744073709551615",
        "--shard",
        "1/18446744073709551615",
        "--out",
        &out,
        "-q",
    ]);
    assert!(o.status.success(), "{}", texts(&o).1);
    let runs = crate::Csv::read(&Path::new(&out).join("runs.csv"));
    assert_eq!(runs.rows.len(), 1);
    assert_eq!(runs.rows[0]["seed"], "18446744073709551615");
    assert_eq!(dir.entries(), ["c.toml", "out"]);
}

#[test]
fn jobs_beyond_the_cores_or_the_seeds_are_lowered_with_a_notice() {
    let dir = Scratch::new("hard-jobs");
    let c = ensemble_case(&dir);
    let out = dir.arg("out");
    let o = rbsm(&[
        "ensemble", &c, "--seeds", "1..2", "--jobs", "100000", "--out", &out, "-q",
    ]);
    let (_, err) = texts(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("--jobs 100000 lowered to"), "{err}");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(Path::new(&out).join("summary.json")).unwrap(),
    )
    .unwrap();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = summary["jobs"].as_u64().unwrap() as usize;
    assert!(jobs >= 1 && jobs <= cores.min(2), "{jobs} jobs");
}

/// The cracking case with `from` replaced by `to`.
fn cracking(from: &str, to: &str) -> String {
    assert!(CRACKING.contains(from), "{from}");
    CRACKING.replace(from, to)
}

fn refused_by_check_and_run(name: &str, case: &str, parts: &[&str]) {
    let dir = Scratch::new(name);
    let path = dir.case("case.toml", case);
    let e = fails(&["check", &path, "-q"]);
    assert_contains(&e, parts);
    assert_readable(&e);
    let e2 = fails(&["run", &path, "--out", &dir.arg("out"), "-q"]);
    assert_eq!(e.replace("rbsm check", "rbsm run"), e2);
    assert_eq!(dir.entries(), ["case.toml"], "nothing written");
}

#[test]
fn an_incremental_analysis_that_loads_nothing_is_refused_by_check_and_run() {
    let unloaded = cracking("on = \"top\"\nv = 1.0", "on = \"top\"\nv = 0.0");
    for control in ["load-factor", "dissipation"] {
        let case = unloaded.replace(
            "control = \"load-factor\"\nstep = 0.0005\nfinal = 0.004",
            &format!(
                "control = \"{control}\"\nstep = {}\nfinal = 0.004",
                if control == "dissipation" {
                    "0.001"
                } else {
                    "0.0005"
                }
            ),
        );
        refused_by_check_and_run(
            &format!("hard-unloaded-{control}"),
            &case,
            &[
                "[analysis]",
                "nothing is loaded",
                "every prescribed value is 0",
                "`top`",
            ],
        );
    }
    // Every value the same translation: a rigid motion, which strains nothing either.
    let rigid = cracking("on = \"bottom\"\nv = 0.0", "on = \"bottom\"\nv = 1.0");
    refused_by_check_and_run(
        "hard-unloaded-rigid",
        &rigid,
        &["nothing is loaded", "rigidly"],
    );
}

#[test]
fn opening_points_far_outside_the_body_are_refused_naming_the_point() {
    let opening = |a: &str| {
        cracking(
            "control = \"load-factor\"\nstep = 0.0005\nfinal = 0.004",
            &format!(
                "control = \"opening\"\na = {a}\nb = [10.0, 15.0]\ncomponent = \"v\"\nstep = 0.0005\nfinal = 0.004"
            ),
        )
    };
    refused_by_check_and_run(
        "hard-opening-far",
        &opening("[1000000.0, 5.0]"),
        &[
            "[analysis] a",
            "a = [1000000, 5]",
            "outside the body",
            "cell size",
        ],
    );
    // Just outside (within a cell size) is the nearest nucleus, as documented.
    let dir = Scratch::new("hard-opening-near");
    let path = dir.case("case.toml", &opening("[10.0, -1.0]"));
    let o = rbsm(&["check", &path, "-q"]);
    assert!(o.status.success(), "{}", texts(&o).1);
}

#[test]
fn messages_name_the_points_file_and_show_numbers_shortly() {
    let dir = Scratch::new("hard-messages");
    let points = |file: &str| {
        SMALL.replace(
            "kind = \"random\"\ns = 2.0\nseed = 5",
            &format!("kind = \"points\"\nfile = \"{file}\""),
        )
    };
    // A missing nuclei file is the points file, not the case file.
    let c = dir.case("missing.toml", &points("nowhere.csv"));
    let e = fails(&["check", &c]);
    assert_contains(
        &e,
        &[
            "[tessellation] file",
            "cannot read the points file",
            "nowhere.csv",
        ],
    );
    assert!(!e.contains("the case file"), "{e}");
    // No header: said so, not "4 fields".
    std::fs::write(
        dir.path("noheader.csv"),
        "0.0,0.0\n20.0,0.0\n20.0,10.0,right,x\n",
    )
    .unwrap();
    let c = dir.case("noheader.toml", &points("noheader.csv"));
    let e = fails(&["check", &c]);
    assert_contains(&e, &["line 1", "the first line `0.0,0.0`", "x_mm,y_mm"]);
    assert!(!e.contains("fields"), "{e}");
    // A nucleus at 1e300 is printed as 1e300.
    std::fs::write(
        dir.path("huge.csv"),
        "x_mm,y_mm\n0,0\n20,0\n20,10\n0,10\n1e300,5\n",
    )
    .unwrap();
    let c = dir.case("huge.toml", &points("huge.csv"));
    let e = fails(&["check", &c]);
    assert_contains(&e, &["1e300"]);
    assert_readable(&e);
    // A domain coordinate of 1e300, and a huge s.
    let c = dir.case("huge-s.toml", &SMALL.replace("s = 2.0", "s = 1e300"));
    let e = fails(&["check", &c]);
    assert_contains(&e, &["1e300"]);
    assert_readable(&e);
    // Integers beyond 64 bits, in the case file and on the command line.
    let c = dir.case(
        "big-seed.toml",
        &SMALL.replace("seed = 5", "seed = 99999999999999999999"),
    );
    let e = fails(&["check", &c]);
    assert_contains(&e, &["seed", "99999999999999999999", "64"]);
    assert!(!e.contains("i128") && !e.contains("invalid type"), "{e}");
    let c = dir.case(
        "big-steps.toml",
        &CRACKING.replace(
            "save_every = 4",
            "save_every = 340282366920938463463374607431768211456",
        ),
    );
    let e = fails(&["check", &c]);
    assert_contains(&e, &["save_every", "64"]);
    assert!(!e.contains("i128") && !e.contains("invalid type"), "{e}");
}

#[test]
fn quiet_still_says_that_a_stale_temporary_folder_was_removed() {
    let dir = Scratch::new("hard-stale");
    let c = dir.case("case.toml", SMALL);
    // A process id that does not exist.
    let pid = (4_000_000u32..)
        .find(|p| !Path::new(&format!("/proc/{p}")).exists())
        .unwrap();
    let stale = dir.path(&format!(".out.rbsm-{pid}.tmp"));
    std::fs::create_dir(&stale).unwrap();
    let o = rbsm(&["run", &c, "--out", &dir.arg("out"), "-q"]);
    let (_, err) = texts(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("removed") && err.contains(&format!(".out.rbsm-{pid}.tmp")),
        "{err}"
    );
    assert!(!stale.exists());
}

/// The sources of the errors `rbsm` prints, their tests modules cut off: the CLI's own and those
/// of the crates it wraps (not their `bin/` tools, nor the kinematics' conformance report, a
/// developer's tool).
fn message_sources() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut out = Vec::new();
    for krate in [
        "rbsm-cli",
        "rbsm-solver",
        "rbsm-geometry",
        "rbsm-material",
        "rbsm-kinematics",
        "rbsm-io",
    ] {
        let dir = root.join(krate).join("src");
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if !name.ends_with(".rs") || name == "conformance.rs" {
                continue;
            }
            let text = std::fs::read_to_string(&p).unwrap();
            let code = text.split("#[cfg(test)]").next().unwrap_or("").to_owned();
            out.push((format!("{krate}/src/{name}"), code));
        }
    }
    out
}

#[test]
fn no_user_facing_message_formats_an_internal_type_with_debug() {
    let mut found = Vec::new();
    for (file, code) in message_sources() {
        for (k, line) in code.lines().enumerate() {
            let t = line.trim_start();
            if t.starts_with("//") || t.contains("debug_assert") {
                continue;
            }
            if line.contains(":?}") || line.contains("{:?") || line.contains(":#?}") {
                found.push(format!("{file}:{}: {}", k + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "Debug formatting in messages:\n{}",
        found.join("\n")
    );
}

#[test]
fn a_singular_matrix_is_reported_in_words_with_its_free_dofs_and_kinematics() {
    let e = rbsm_cli::CliError::Solve {
        kinematics: "rbsm".into(),
        source: rbsm_solver::SolverError::Singular {
            free_dofs: 6001,
            detail: "a non-positive pivot at step 6001 of 6001 of the Cholesky factorization"
                .into(),
        },
        hint: String::new(),
    };
    let m = e.to_string();
    assert_contains(
        &m,
        &[
            "kinematics `rbsm`",
            "6001 free DOFs",
            "non-positive pivot",
            "likely",
            "slender",
        ],
    );
    assert_readable(&m);
}

/// A 40 × 2 mm strip pulled along its length, with a characteristic length E G_F / f_t² of
/// 3.3 mm: far longer than twice that, it snaps back when its crack opens (the elastic energy it
/// stores at the peak exceeds what the crack dissipates), as the 1000 × 1 mm strip of ordinary
/// concrete (333 mm) does.
const SNAP_BACK: &str = r#"
[material]
E = 30000.0
nu = 0.2
hypothesis = "plane-stress"

[material.damage]
law = "lattice-damage"
f_t = 3.0
G_F = 0.001

[domain]
kind = "rectangle"
min = [0.0, 0.0]
max = [40.0, 2.0]

[tessellation]
kind = "random"
s = 1.0

[[conditions]]
kind = "displacement"
on = "left"
u = 0.0

[[conditions]]
kind = "displacement"
on = "left"
at = [0.0, 0.0]
v = 0.0

[[conditions]]
kind = "displacement"
on = "right"
u = 1.0

[analysis]
kind = "incremental"
control = "load-factor"
step = 0.0005
final = 0.02
load = "right"
load_component = "u"
"#;

#[test]
fn a_snap_back_stalls_load_factor_control_which_then_suggests_dissipation_control() {
    let dir = Scratch::new("hard-snap-back");
    let path = dir.case("case.toml", SNAP_BACK);
    let e = fails(&["run", &path, "--out", &dir.arg("lf"), "-q"]);
    assert_contains(
        &e,
        &[
            "stopped after",
            "did not converge",
            "snap-back",
            "control = \"dissipation\"",
        ],
    );
    assert_readable(&e);
    let dissipation = SNAP_BACK
        .replace("control = \"load-factor\"", "control = \"dissipation\"")
        .replace("step = 0.0005", "step = 0.00001")
        .replace("final = 0.02", "final = 0.002");
    let path = dir.case("dissipation.toml", &dissipation);
    let o = rbsm(&["run", &path, "--out", &dir.arg("d"), "-q"]);
    assert!(o.status.success(), "{}", texts(&o).1);
}
