//! Hashes the sources a fracture run's numbers depend on (the geometry, material, kinematics
//! and solver crates, this crate's specimens and `run`, the lock file) into `RBSM_RUN_SOURCES`,
//! the build part of a cached run's fingerprint (`src/cache.rs`): a change there makes every
//! cached run miss, a change to how the studies are tabulated or drawn does not.

use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn main() {
    let here = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let crates = here.join("..");
    let mut inputs = Vec::new();
    for c in [
        "rbsm-geometry",
        "rbsm-material",
        "rbsm-kinematics",
        "rbsm-solver",
    ] {
        let dir = crates.join(c);
        println!("cargo:rerun-if-changed={}", dir.join("src").display());
        println!(
            "cargo:rerun-if-changed={}",
            dir.join("Cargo.toml").display()
        );
        files(&dir.join("src"), &mut inputs);
        inputs.push(dir.join("Cargo.toml"));
    }
    for f in ["lib.rs", "beam.rs", "brazilian.rs", "strip.rs"] {
        let p = here.join("src").join(f);
        println!("cargo:rerun-if-changed={}", p.display());
        inputs.push(p);
    }
    let lock = crates.join("../Cargo.lock");
    println!("cargo:rerun-if-changed={}", lock.display());
    inputs.push(lock);
    inputs.sort();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(std::env::var("PROFILE").unwrap_or_default().as_bytes());
    for p in &inputs {
        // The path within the workspace, not the checkout's place on disk.
        let rel = p.strip_prefix(&crates).unwrap_or(p);
        eat(rel.to_string_lossy().as_bytes());
        eat(&std::fs::read(p).unwrap_or_default());
    }
    println!("cargo:rustc-env=RBSM_RUN_SOURCES={h:016x}");
}
