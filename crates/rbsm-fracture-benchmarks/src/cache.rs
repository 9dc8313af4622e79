//! Finished runs kept on disk, so that a study of hours resumes where it was interrupted.
//!
//! The full studies run for hours, and their files can only be written once every run has
//! ended (the size-effect fit needs all depths, the objectivity table all cell sizes). A
//! [`RunCache`] keeps each finished [`FractureRun`] in a file of its own, written atomically
//! ([`rbsm_io::write_atomic`]), and a later invocation of the same plan takes the runs it
//! finds instead of running them again. That is also how the studies are spread over several
//! processes or machines: give each a part of the plan (`fracture --only …`, `--seeds …`, with
//! GNU parallel or a Slurm job array) and the same cache folder, then run the whole plan once
//! more, which only reads.
//!
//! A file is used only if it was written from the same sources for the same run. The sources
//! are those its numbers depend on, hashed when the crate is built (`build.rs`: the geometry,
//! material, kinematics and solver crates, [`crate::run`] and the lock file, and its specimen's
//! file; a change to the solver makes every run miss, a change to the beam the beams' runs, a
//! change to how the studies are tabulated or drawn none); the run is its specimen, size,
//! seed, kinematics, options and material (their `Debug` text hashed with the specimen's
//! source hash, [`SPECIMEN_SOURCES`]). Numbers are written
//! by `f64`'s `Display`, the shortest text that reads back to the same bits, so a run read
//! from the cache gives byte-identical CSV files. Anything the reader does not understand is a
//! miss, not an error: the run is made again and its file replaced.

use std::fmt::Write as _;
use std::path::PathBuf;

use rbsm_geometry::Point2;

use crate::{BenchmarkError, CpOutcome, CurvePoint, FractureRun};

/// The build-time hash of each study's specimen file (`beam.rs`, `brazilian.rs`, `strip.rs`,
/// `lpanel.rs`, `nooru_mohamed.rs`; `beam.rs` and `meso.rs` for the mesoscale beam, `brazilian.rs`
/// and `splitting.rs` for the splitting disc), by study name, to go into the text
/// [`RunCache::fingerprint`] hashes.
pub const SPECIMEN_SOURCES: [(&str, &str); 7] = [
    ("beam", env!("RBSM_RUN_SOURCES_BEAM")),
    ("brazilian", env!("RBSM_RUN_SOURCES_BRAZILIAN")),
    ("tension", env!("RBSM_RUN_SOURCES_STRIP")),
    ("lpanel", env!("RBSM_RUN_SOURCES_LPANEL")),
    ("mixed", env!("RBSM_RUN_SOURCES_MIXED")),
    ("meso", env!("RBSM_RUN_SOURCES_MESO")),
    ("splitting", env!("RBSM_RUN_SOURCES_SPLITTING")),
];

/// The first line of a cache file.
const MAGIC: &str = "rbsm fracture run v1";

/// The stop reasons a run may record (the solver's `&'static str`s).
const STOP_REASONS: [&str; 5] = [
    "load_fraction",
    "final_value",
    "max_steps",
    "exhausted",
    "separated",
];

/// A folder of finished runs.
#[derive(Debug, Clone)]
pub struct RunCache {
    dir: PathBuf,
    build: u64,
}

include!("fnv.rs");

impl RunCache {
    /// A cache in `dir` (created if missing) for runs of these sources.
    ///
    /// # Errors
    /// [`BenchmarkError::Io`] if the folder cannot be created.
    pub fn open(dir: impl Into<PathBuf>) -> Result<Self, BenchmarkError> {
        let sources = u64::from_str_radix(env!("RBSM_RUN_SOURCES"), 16).unwrap_or(0);
        Self::with_build(dir, sources)
    }

    /// A cache in `dir` whose runs are tagged `build` instead of the sources' hash (tests).
    ///
    /// # Errors
    /// [`BenchmarkError::Io`] if the folder cannot be created.
    pub fn with_build(dir: impl Into<PathBuf>, build: u64) -> Result<Self, BenchmarkError> {
        let dir = dir.into();
        std::fs::create_dir_all(&dir)
            .map_err(|e| BenchmarkError::Io(format!("creating {}: {e}", dir.display())))?;
        Ok(Self { dir, build })
    }

    /// The fingerprint of a run described by `what` (its job, kinematics, options and
    /// material, as `Debug` text) made by this build.
    pub fn fingerprint(&self, what: &str) -> u64 {
        fnv1a(
            fnv1a(FNV_OFFSET, &self.build.to_le_bytes()),
            what.as_bytes(),
        )
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(format!("{name}.run"))
    }

    /// The run kept as `name` with this `fingerprint`, if there is one.
    pub fn get(&self, name: &str, fingerprint: u64) -> Option<FractureRun> {
        let text = std::fs::read_to_string(self.path(name)).ok()?;
        parse(&text, fingerprint)
    }

    /// Keeps `run` as `name` with `fingerprint` (atomically: an interrupted write leaves the
    /// previous file or none).
    ///
    /// # Errors
    /// [`BenchmarkError::Io`] naming the file.
    pub fn put(
        &self,
        name: &str,
        fingerprint: u64,
        run: &FractureRun,
    ) -> Result<(), BenchmarkError> {
        let path = self.path(name);
        rbsm_io::write_atomic(&path, format(run, fingerprint).as_bytes())
            .map_err(|e| BenchmarkError::Io(e.to_string()))
    }
}

fn format(run: &FractureRun, fingerprint: u64) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{MAGIC}");
    let _ = writeln!(s, "fingerprint {fingerprint:016x}");
    let _ = writeln!(s, "kinematics {}", run.kinematics);
    let _ = writeln!(s, "cells {}", run.cells);
    match run.first_crack {
        Some(p) => {
            let _ = writeln!(s, "first_crack {} {}", p.x, p.y);
        }
        None => {
            let _ = writeln!(s, "first_crack none");
        }
    }
    let _ = writeln!(s, "stop_reason {}", run.stop_reason);
    let _ = writeln!(s, "seconds {}", run.seconds);
    let _ = writeln!(s, "factorizations {}", run.factorizations);
    let _ = writeln!(s, "curve {}", run.curve.len());
    for p in &run.curve {
        let _ = writeln!(
            s,
            "{} {} {} {} {} {} {} {} {} {}",
            p.event,
            p.load_factor,
            p.load,
            p.displacement,
            p.work,
            p.stored,
            p.dissipated,
            p.nonconservative,
            p.balance_error,
            p.n_cracked
        );
    }
    let _ = writeln!(s, "cps {}", run.cps.len());
    for c in &run.cps {
        let _ = writeln!(s, "{} {} {} {}", c.x.x, c.x.y, c.omega, c.dissipated);
    }
    let _ = writeln!(s, "end");
    s
}

/// The value after `key ` on the next line.
fn field<'a>(lines: &mut impl Iterator<Item = &'a str>, key: &str) -> Option<&'a str> {
    lines.next()?.strip_prefix(key)?.strip_prefix(' ')
}

fn numbers<const N: usize>(line: &str) -> Option<[f64; N]> {
    let mut out = [0.0; N];
    let mut it = line.split(' ');
    for v in &mut out {
        *v = it.next()?.parse().ok()?;
    }
    it.next().is_none().then_some(out)
}

fn parse(text: &str, fingerprint: u64) -> Option<FractureRun> {
    let mut lines = text.lines();
    (lines.next()? == MAGIC).then_some(())?;
    let fp = u64::from_str_radix(field(&mut lines, "fingerprint")?, 16).ok()?;
    (fp == fingerprint).then_some(())?;
    let kinematics = field(&mut lines, "kinematics")?.to_string();
    let cells = field(&mut lines, "cells")?.parse().ok()?;
    let first_crack = match field(&mut lines, "first_crack")? {
        "none" => None,
        xy => {
            let [x, y] = numbers::<2>(xy)?;
            Some(Point2::new(x, y))
        }
    };
    let reason = field(&mut lines, "stop_reason")?;
    let stop_reason = *STOP_REASONS.iter().find(|r| **r == reason)?;
    let seconds = field(&mut lines, "seconds")?.parse().ok()?;
    let factorizations = field(&mut lines, "factorizations")?.parse().ok()?;
    let n: usize = field(&mut lines, "curve")?.parse().ok()?;
    let mut curve = Vec::with_capacity(n);
    for _ in 0..n {
        let v = numbers::<10>(lines.next()?)?;
        let count = |x: f64| (x >= 0.0 && x.fract() == 0.0).then_some(x as usize);
        curve.push(CurvePoint {
            event: count(v[0])?,
            load_factor: v[1],
            load: v[2],
            displacement: v[3],
            work: v[4],
            stored: v[5],
            dissipated: v[6],
            nonconservative: v[7],
            balance_error: v[8],
            n_cracked: count(v[9])?,
        });
    }
    let n: usize = field(&mut lines, "cps")?.parse().ok()?;
    let mut cps = Vec::with_capacity(n);
    for _ in 0..n {
        let [x, y, omega, dissipated] = numbers::<4>(lines.next()?)?;
        cps.push(CpOutcome {
            x: Point2::new(x, y),
            omega,
            dissipated,
        });
    }
    (lines.next()? == "end").then_some(())?;
    Some(FractureRun {
        kinematics,
        cells,
        curve,
        cps,
        first_crack,
        stop_reason,
        seconds,
        factorizations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> FractureRun {
        FractureRun {
            kinematics: "rbsm".into(),
            cells: 12,
            curve: vec![
                CurvePoint {
                    event: 1,
                    load_factor: 0.1 + 0.2,
                    load: 1.0 / 3.0,
                    displacement: -2.5e-300,
                    work: 7.0,
                    stored: 6.999_999_999_999_999,
                    dissipated: 0.0,
                    nonconservative: -0.0,
                    balance_error: 1.1e-16,
                    n_cracked: 0,
                },
                CurvePoint {
                    event: 2,
                    load_factor: f64::MAX,
                    load: f64::MIN_POSITIVE,
                    displacement: 3.0,
                    work: 8.0,
                    stored: 4.0,
                    dissipated: 4.0,
                    nonconservative: 0.0,
                    balance_error: 0.0,
                    n_cracked: 3,
                },
            ],
            cps: vec![CpOutcome {
                x: Point2::new(std::f64::consts::PI, -1e-12),
                omega: 0.999_999,
                dissipated: 2.0 / 7.0,
            }],
            first_crack: Some(Point2::new(0.5, -0.25)),
            stop_reason: "load_fraction",
            seconds: 1.5,
            factorizations: 4,
        }
    }

    fn same(a: &FractureRun, b: &FractureRun) -> bool {
        a.kinematics == b.kinematics
            && a.cells == b.cells
            && a.stop_reason == b.stop_reason
            && a.factorizations == b.factorizations
            && a.seconds.to_bits() == b.seconds.to_bits()
            && a.first_crack == b.first_crack
            && a.curve.len() == b.curve.len()
            && a.curve.iter().zip(&b.curve).all(|(p, q)| {
                p.event == q.event
                    && p.n_cracked == q.n_cracked
                    && [
                        (p.load_factor, q.load_factor),
                        (p.load, q.load),
                        (p.displacement, q.displacement),
                        (p.work, q.work),
                        (p.stored, q.stored),
                        (p.dissipated, q.dissipated),
                        (p.nonconservative, q.nonconservative),
                        (p.balance_error, q.balance_error),
                    ]
                    .iter()
                    .all(|(x, y)| x.to_bits() == y.to_bits())
            })
            && a.cps.iter().zip(&b.cps).all(|(p, q)| {
                p.x.x.to_bits() == q.x.x.to_bits()
                    && p.x.y.to_bits() == q.x.y.to_bits()
                    && p.omega.to_bits() == q.omega.to_bits()
                    && p.dissipated.to_bits() == q.dissipated.to_bits()
            })
    }

    #[test]
    fn a_run_reads_back_bit_for_bit_and_only_with_its_fingerprint() {
        let dir = std::env::temp_dir().join(format!("rbsm-run-cache-{}", std::process::id()));
        let cache = RunCache::with_build(&dir, 7).unwrap();
        let run = sample();
        let fp = cache.fingerprint("beam d200 rbsm");
        assert_ne!(fp, cache.fingerprint("beam d200 fe-rbsm"));
        assert_ne!(
            fp,
            RunCache::with_build(&dir, 8)
                .unwrap()
                .fingerprint("beam d200 rbsm")
        );
        assert!(cache.get("one", fp).is_none(), "an empty cache misses");
        cache.put("one", fp, &run).unwrap();
        let back = cache.get("one", fp).expect("the run reads back");
        assert!(same(&run, &back));
        assert!(
            cache.get("one", fp ^ 1).is_none(),
            "another fingerprint misses"
        );
        // A truncated file (a write the rename would never have exposed, or a damaged disk)
        // misses instead of giving a shorter run.
        let path = dir.join("one.run");
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, &text[..text.len() - 10]).unwrap();
        assert!(cache.get("one", fp).is_none());
        let mut bad = run.clone();
        bad.first_crack = None;
        bad.stop_reason = "exhausted";
        cache.put("one", fp, &bad).unwrap();
        assert!(same(&bad, &cache.get("one", fp).unwrap()));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
