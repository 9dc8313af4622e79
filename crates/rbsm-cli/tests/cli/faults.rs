//! Faults: runs interrupted by a signal or killed, write failures at every output file (a writer
//! that fails after N bytes, injected below the CSV and VTU writers; `/dev/full`; a full tmpfs
//! where the test runs as root).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use rbsm_cli::{CliError, Options, WriteFault};

use crate::{CRACKING, SMALL, Scratch};

/// A case that runs for seconds (40 000 cells), so that a signal finds it at work.
fn long_case() -> String {
    SMALL
        .replace("max = [20.0, 10.0]", "max = [200.0, 200.0]")
        .replace("s = 2.0", "s = 1.0")
}

/// Every file of a folder and its bytes.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

/// Asserts that `dir` holds exactly the files of `before`, byte for byte.
fn assert_unchanged(dir: &Path, before: &BTreeMap<String, Vec<u8>>, context: &str) {
    let now = snapshot(dir);
    let names = |m: &BTreeMap<String, Vec<u8>>| m.keys().cloned().collect::<Vec<_>>();
    assert_eq!(
        names(&now),
        names(before),
        "{context}: the earlier output's files"
    );
    for (name, bytes) in before {
        assert!(now[name] == *bytes, "{context}: `{name}` changed");
    }
}

/// The temporary folder of a run of process `pid` into `out`.
fn temporary(out: &Path, pid: u32) -> PathBuf {
    let name = out.file_name().unwrap().to_string_lossy();
    out.with_file_name(format!(".{name}.rbsm-{pid}.tmp"))
}

/// Starts `rbsm run case --out out` and waits until its temporary folder exists.
fn start_run(case: &str, out: &Path) -> (Child, PathBuf) {
    let child = Command::new(env!("CARGO_BIN_EXE_rbsm"))
        .args(["run", case, "--out", &out.display().to_string(), "--quiet"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let tmp = temporary(out, child.id());
    let t = Instant::now();
    while !tmp.exists() {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "no {}",
            tmp.display()
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    (child, tmp)
}

fn quiet() -> Options {
    Options {
        quiet: true,
        ..Options::default()
    }
}

/// An earlier output in `dir/out`, from a case other than the one the test then runs.
fn earlier_output(dir: &Scratch) -> (PathBuf, BTreeMap<String, Vec<u8>>) {
    let earlier = dir.case(
        "earlier.toml",
        &SMALL.replace("t = [1.0, 0.0]", "t = [2.0, 0.0]"),
    );
    let out = dir.path("out");
    rbsm_cli::run(Path::new(&earlier), &out, &quiet()).unwrap();
    let before = snapshot(&out);
    (out, before)
}

#[test]
fn a_killed_run_leaves_a_temporary_folder_that_the_next_run_removes() {
    let dir = Scratch::new("killed");
    let (out, before) = earlier_output(&dir);
    let long = dir.case("long.toml", &long_case());
    let (mut child, tmp) = start_run(&long, &out);
    child.kill().unwrap(); // SIGKILL: nothing can be cleaned up
    assert!(!child.wait().unwrap().success());
    assert!(tmp.exists(), "a killed run leaves {}", tmp.display());
    assert_unchanged(&out, &before, "after SIGKILL");
    // The next run into the same folder removes it and says so.
    let small = dir.case("small.toml", SMALL);
    let o = crate::rbsm(&["run", &small, "--out", &out.display().to_string(), "-q"]);
    let (_, err) = crate::texts(&o);
    assert!(o.status.success(), "{err}");
    assert!(!tmp.exists());
    assert!(
        err.contains("removed") && err.contains(&tmp.display().to_string()),
        "{err}"
    );
    assert!(err.contains(&format!("process {}", child.id())), "{err}");
    assert_eq!(
        dir.entries(),
        ["earlier.toml", "long.toml", "out", "small.toml"]
    );
}

#[test]
fn sigint_and_sigterm_remove_the_temporary_folder_and_exit_non_zero() {
    let dir = Scratch::new("signals");
    let (out, before) = earlier_output(&dir);
    let long = dir.case("long.toml", &long_case());
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let (child, tmp) = start_run(&long, &out);
        let k = Command::new("kill")
            .args(["-s", signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(k.success());
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "SIG{signal}: {err}");
        assert!(
            err.contains(&format!("interrupted by SIG{signal}"))
                && err.contains(&tmp.display().to_string()),
            "{err}"
        );
        assert!(!tmp.exists(), "SIG{signal} leaves {}", tmp.display());
        assert_unchanged(&out, &before, &format!("SIG{signal}"));
        assert_eq!(dir.entries(), ["earlier.toml", "long.toml", "out"]);
    }
}

/// Runs `case` into `dir/out` (holding an earlier output) with a write failure injected into
/// each of its files at the byte counts `budgets(size)`: every failure is a typed error naming
/// the file, nothing is left but the earlier output. A budget of the file's full size succeeds
/// (`summary.json`, whose timings change its length from run to run, gets twice its size).
fn fail_every_file(dir: &Scratch, case: &str, budgets: fn(u64) -> Vec<u64>) -> usize {
    let (out, before) = earlier_output(dir);
    let case = PathBuf::from(dir.case("case.toml", case));
    // The files this case writes and their sizes, from a run into another folder.
    let reference = dir.path("reference");
    let _ = rbsm_cli::run(&case, &reference, &quiet());
    let sizes: BTreeMap<String, u64> = snapshot(&reference)
        .into_iter()
        .map(|(k, v)| (k, v.len() as u64))
        .collect();
    std::fs::remove_dir_all(&reference).unwrap();
    assert!(sizes.len() >= 4, "{sizes:?}");
    let mut runs = 0;
    for (name, &size) in &sizes {
        let timed = name == "summary.json";
        let fits = if timed { 2 * size } else { size };
        let mut tried: Vec<u64> = budgets(size);
        tried.retain(|&b| b < size && !(timed && b + 100 > size));
        tried.push(fits);
        for after_bytes in tried {
            let opts = Options {
                write_fault: Some(WriteFault {
                    file: name.clone(),
                    after_bytes,
                }),
                ..quiet()
            };
            let r = rbsm_cli::run(&case, &out, &opts);
            runs += 1;
            if after_bytes == fits {
                // Everything fits: the run succeeds (a stopped incremental run is fine too).
                assert!(
                    !matches!(r, Err(CliError::WriteFile { .. })),
                    "{name} at {size}: {r:?}"
                );
                // Put the earlier output back for the next case.
                std::fs::remove_dir_all(&out).unwrap();
                std::fs::create_dir(&out).unwrap();
                for (name, bytes) in &before {
                    std::fs::write(out.join(name), bytes).unwrap();
                }
                continue;
            }
            match r {
                Err(CliError::WriteFile { file, source }) => {
                    assert_eq!(file, out.join(name), "{name} at {after_bytes}");
                    assert_eq!(source.kind(), std::io::ErrorKind::StorageFull);
                }
                other => panic!("{name} failing after {after_bytes} of {size} bytes: {other:?}"),
            }
            assert_unchanged(&out, &before, &format!("{name} at {after_bytes}"));
            let entries = dir.entries();
            assert_eq!(
                entries,
                ["case.toml", "earlier.toml", "out"],
                "{name} at {after_bytes}: no temporary folder is left"
            );
        }
    }
    runs
}

#[test]
fn a_write_failure_at_any_file_of_a_linear_run_is_a_typed_error_and_leaves_no_trace() {
    let dir = Scratch::new("fail-linear");
    let case = SMALL.to_owned()
        + "\n[kinematics]\nids = [\"fe-rbsm\", \"rbsm\"]\n\n[output]\nvtu = true\n";
    let runs = fail_every_file(&dir, &case, |size| vec![0, size / 2, size - 1]);
    // 9 files (cells, contact points, triangles, reactions, summary, 2 × 2 VTU), 4 budgets each
    // (3 for summary.json, whose last byte counts are not known in advance).
    assert_eq!(runs, 8 * 4 + 3);
}

#[test]
fn a_write_failure_at_any_file_of_an_incremental_run_is_a_typed_error_and_leaves_no_trace() {
    let dir = Scratch::new("fail-incremental");
    // Two load steps, both saved.
    let case = CRACKING.replace("final = 0.004", "final = 0.001");
    let runs = fail_every_file(&dir, &case, |size| vec![size / 2]);
    // steps.csv, per saved step a cps.STEP.csv and two VTU, the .pvd, the .svg, summary.json.
    assert_eq!(runs, 2 * 10, "{runs}");
}

/// Whether the environment variable `name` opts out of a test that needs what this machine
/// may not have (root, `/dev/full`): set and not empty or `0`.
fn opted_out(name: &str) -> bool {
    std::env::var(name).is_ok_and(|v| !v.is_empty() && v != "0")
}

#[test]
fn dev_full_is_a_typed_error_naming_the_file() {
    let full = Path::new("/dev/full");
    let f = match std::fs::OpenOptions::new().write(true).open(full) {
        Ok(f) => f,
        // Not a silent pass: where /dev/full is missing the run must say so.
        Err(e) if opted_out("RBSM_TEST_NO_DEV_FULL") => {
            eprintln!("not run (RBSM_TEST_NO_DEV_FULL is set): cannot open /dev/full: {e}");
            return;
        }
        Err(e) => panic!(
            "cannot open /dev/full for writing ({e}); set RBSM_TEST_NO_DEV_FULL=1 to run without this test"
        ),
    };
    let mut s =
        rbsm_cli::output::CsvStream::create(rbsm_io::FailAfter::unlimited(f), full.into(), &["k"])
            .unwrap();
    // The first megabyte is buffered; the failure comes when it is written out.
    let e = s
        .write_rows(1 << 18, |i| vec![i.into()])
        .and_then(|()| s.finish().map(|_| ()))
        .unwrap_err();
    match &e {
        CliError::WriteFile { file, source } => {
            assert_eq!(file, full);
            assert_eq!(source.kind(), std::io::ErrorKind::StorageFull, "{source}");
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("/dev/full"), "{e}");
    let mut g = rbsm_io::UnstructuredGrid::new();
    g.add_polygon(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
    let mut f = std::fs::OpenOptions::new().write(true).open(full).unwrap();
    assert!(matches!(
        g.write_to(&mut f),
        Err(rbsm_io::VtuError::Stream(_))
    ));
}

/// A 256 KiB tmpfs mounted for one test (as root), unmounted on drop.
struct SmallDisk(PathBuf);

impl SmallDisk {
    fn mount(at: PathBuf) -> Option<Self> {
        std::fs::create_dir_all(&at).unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=256k", "tmpfs"])
            .arg(&at)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then_some(Self(at))
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_is_a_typed_error_and_keeps_the_earlier_output() {
    let dir = Scratch::new("full-disk");
    let Some(disk) = SmallDisk::mount(dir.path("disk")) else {
        // Not a silent pass: CI runs as root, and a run that cannot mount must say so.
        assert!(
            opted_out("RBSM_TEST_NO_ROOT"),
            "cannot mount a 256 KiB tmpfs (the test needs root); set RBSM_TEST_NO_ROOT=1 to run without this test"
        );
        eprintln!("not run (RBSM_TEST_NO_ROOT is set): cannot mount a tmpfs");
        return;
    };
    let out = disk.0.join("out");
    let earlier = dir.case("earlier.toml", SMALL);
    rbsm_cli::run(Path::new(&earlier), &out, &quiet()).unwrap();
    let before = snapshot(&out);
    // 5 000 cells: contact_points.csv alone is several MB.
    let bigger = SMALL
        .replace("max = [20.0, 10.0]", "max = [100.0, 50.0]")
        .replace("s = 2.0", "s = 1.0");
    let bigger = dir.case("bigger.toml", &bigger);
    let e = rbsm_cli::run(Path::new(&bigger), &out, &quiet()).unwrap_err();
    match &e {
        CliError::WriteFile { file, source } => {
            assert!(file.starts_with(&out), "{}", file.display());
            assert_eq!(source.kind(), std::io::ErrorKind::StorageFull, "{source}");
        }
        other => panic!("{other:?}"),
    }
    assert_unchanged(&out, &before, "a full disk");
    let left: Vec<_> = std::fs::read_dir(&disk.0)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["out"], "no temporary folder is left");
}
