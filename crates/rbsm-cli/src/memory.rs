//! The memory a case needs, estimated before any nucleus is placed, the memory the process may
//! use ([`budget`]: `MemAvailable`, `ulimit -v`, the cgroup's limit) and the memory it used
//! (`VmHWM` from `/proc/self/status`).
//!
//! The estimate is $N\,b\,(1 + \alpha\max(0, \log_{10}(N/10^6)))$ bytes for $N = |\Omega|/s^2$
//! cells, with $b$ the peak resident bytes per cell of the most demanding kinematics of the run
//! (the kinematics run one after the other, so their peaks do not add up) and $\alpha$ the growth
//! of the Cholesky factor's fill with $N$ (nested dissection: $O(N\log N)$). The figures are the
//! `VmHWM` of `rbsm run` (no per-CP file: the per-CP output runs after the factor is freed and
//! stays below its peak) and `rbsm mesh` on a square with $s = 1$ mm, release build, rounded up:
//!
//! | what | 10⁴ cells | 10⁵ | 3·10⁵ | 10⁶ | $b$ used |
//! |---|---|---|---|---|---|
//! | `rbsm mesh` | | 580 B | | 520 B | 600 B |
//! | `fe-rbsm` (2 DOFs per cell) | 3.0 kB | 3.0 kB | 3.2 kB | 3.4 kB | 3.6 kB, $\alpha = 0.15$ |
//! | `rbsm` (3 DOFs per cell, augmented form: the default for $\nu > 0$; `phases` runs) | 7.8 kB | 9.0 kB | 9.4 kB | 10.1 kB | 10.5 kB, $\alpha = 0.2$ |
//! | `rbsm` with $\nu \le 0$ (assembled form, second-neighbour stencil) | 12.6 kB | 15.0 kB | 17.5 kB | (21 kB extrapolated) | 21 kB, $\alpha = 0.35$ |
//! | `fe-quad4` (non-symmetric: sparse LU; dev build) | 18.3 kB | 27.5 kB | | (41 kB extrapolated) | 42 kB, $\alpha = 0.5$ |
//!
//! A non-symmetric kinematics takes the LU figure; a symmetric one without a measured figure
//! takes that of the registered one with the same number of DOFs per cell (two: `fe-rbsm`'s,
//! otherwise `rbsm`'s). Every estimate adds [`BASE_MB`], and an incremental analysis its steps'
//! records and saw-teeth ([`analysis_mb`]). A case needing more than the [`budget`] (the
//! tightest of `MemAvailable`, `RLIMIT_AS` and the cgroup's limit) is refused before any work
//! starts; `--ignore-memory-estimate` overrides.

use rbsm_kinematics::{Kinematics, Symmetry};

use crate::error::CliError;

/// Peak bytes per cell and their growth with the cell count.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Footprint {
    /// Peak resident bytes per cell at $10^6$ cells.
    pub bytes_per_cell: f64,
    /// Relative growth per decade above $10^6$ cells.
    pub growth: f64,
}

/// The nuclei and the tessellation (`rbsm mesh`).
pub const GEOMETRY: Footprint = Footprint {
    bytes_per_cell: 600.0,
    growth: 0.0,
};

/// An FE-RBSM run (2 DOFs per cell).
pub const FE_RBSM: Footprint = Footprint {
    bytes_per_cell: 3_600.0,
    growth: 0.15,
};

/// An RBSM run in the augmented form (3 DOFs and a pressure per cell, first-neighbour stencil;
/// the default for $\nu > 0$).
pub const RBSM: Footprint = Footprint {
    bytes_per_cell: 10_500.0,
    growth: 0.2,
};

/// An RBSM run in the assembled form ($\nu \le 0$: the volumetric coupling widens the stencil
/// to second neighbours).
pub const RBSM_ASSEMBLED: Footprint = Footprint {
    bytes_per_cell: 21_000.0,
    growth: 0.35,
};

/// A run of a non-symmetric kinematics (sparse LU: more fill than Cholesky, and growing faster).
pub const LU: Footprint = Footprint {
    bytes_per_cell: 42_000.0,
    growth: 0.5,
};

/// The footprint of a run of `kin` (geometry included) for a material of Poisson's ratio `nu`
/// (the solver's form depends on the sign of λ, i.e. of ν).
pub fn footprint(kin: &dyn Kinematics, nu: f64) -> Footprint {
    if kin.symmetry() == Symmetry::NonSymmetric {
        return LU;
    }
    match (kin.id(), kin.dof_components().len()) {
        ("fe-rbsm", _) | (_, 0..=2) => FE_RBSM,
        _ if nu > 0.0 => RBSM,
        _ => RBSM_ASSEMBLED,
    }
}

/// The estimated peak bytes of `cells` cells.
pub fn estimate_bytes(cells: f64, fp: Footprint) -> f64 {
    let decades = (cells / 1e6).log10().max(0.0);
    cells * fp.bytes_per_cell * (1.0 + fp.growth * decades)
}

/// The fixed part of every run's peak (MB): the program, its threads' stacks, the output
/// writers' buffers and the allocator's slack, measured as the `VmHWM` of `rbsm run` on a case of
/// 50 cells (9 MB), with room. It is added to every estimate.
pub const BASE_MB: f64 = 16.0;

/// The address space each worker thread may reserve beyond what is resident (MB): glibc's
/// per-thread malloc arena (64 MB of address space, mostly never touched) and a 2 MB stack. It
/// counts against an address-space limit (`ulimit -v`) only.
pub const THREAD_ADDRESS_MB: f64 = 66.0;

/// How much memory a run may use, and which limit says so.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Budget {
    /// The memory left (MB).
    pub available_mb: f64,
    /// The limit that set it: `MemAvailable`, `the address-space limit (ulimit -v)`,
    /// `the cgroup's memory limit`.
    pub limit: String,
}

/// The tightest of the limits this process runs under, for a run of `threads` worker threads:
/// `MemAvailable` (`/proc/meminfo`); the soft `RLIMIT_AS` (`/proc/self/limits`, "Max address
/// space") less the address space already mapped (`VmSize`) and [`THREAD_ADDRESS_MB`] per
/// thread; the memory limit of this process' cgroup and its parents less their usage (v2
/// `memory.max` and `memory.current`, v1 `memory.limit_in_bytes` and `memory.usage_in_bytes`).
/// `None` where the system reports none of them.
pub fn budget(threads: usize) -> Option<Budget> {
    let mut best: Option<Budget> = None;
    let mut offer = |mb: f64, limit: &str| {
        if best.as_ref().is_none_or(|b| mb < b.available_mb) {
            best = Some(Budget {
                available_mb: mb.max(0.0),
                limit: limit.to_owned(),
            });
        }
    };
    if let Some(b) = mem_available_bytes() {
        offer(b / MB, "MemAvailable");
    }
    if let Some(limit) = address_space_limit_bytes() {
        let mapped = proc_kb("/proc/self/status", "VmSize:").unwrap_or(0.0);
        offer(
            (limit - mapped) / MB - THREAD_ADDRESS_MB * threads as f64,
            "the address-space limit (ulimit -v)",
        );
    }
    if let Some(left) = cgroup_left_bytes() {
        offer(left / MB, "the cgroup's memory limit");
    }
    best
}

/// The soft `RLIMIT_AS` (bytes), if there is one.
pub fn address_space_limit_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/self/limits").ok()?;
    let line = text.lines().find(|l| l.starts_with("Max address space"))?;
    let soft = line["Max address space".len()..]
        .split_whitespace()
        .next()?;
    soft.parse::<f64>().ok()
}

/// The memory left under this process' cgroup limits (bytes), the tightest of its cgroup and
/// their parents; `None` without a limit.
fn cgroup_left_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let read = |p: &std::path::Path| -> Option<f64> {
        std::fs::read_to_string(p).ok()?.trim().parse::<f64>().ok()
    };
    let mut left: Option<f64> = None;
    let mut take = |limit: Option<f64>, usage: Option<f64>| {
        // v1 reports "no limit" as a number near 2^63.
        if let (Some(l), Some(u)) = (limit, usage)
            && l < 1e18
        {
            left = Some(left.map_or(l - u, |x: f64| x.min(l - u)));
        }
    };
    for line in text.lines() {
        let mut f = line.splitn(3, ':');
        let (_, controllers, path) = (f.next()?, f.next()?, f.next()?);
        let (root, limit, usage) = match controllers {
            "" => ("/sys/fs/cgroup", "memory.max", "memory.current"),
            c if c.split(',').any(|c| c == "memory") => (
                "/sys/fs/cgroup/memory",
                "memory.limit_in_bytes",
                "memory.usage_in_bytes",
            ),
            _ => continue,
        };
        // The cgroup and its parents (inside a container the path may not exist: then the
        // mount's root is the cgroup).
        let mut dir = std::path::PathBuf::from(root);
        dir.push(path.trim_start_matches('/'));
        loop {
            take(read(&dir.join(limit)), read(&dir.join(usage)));
            if dir.as_os_str().len() <= root.len() || !dir.pop() {
                break;
            }
        }
    }
    left
}

/// The estimate for a case, and what the machine has.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MemoryEstimate {
    /// Expected cell count.
    pub cells: f64,
    /// The footprint used.
    pub footprint: Footprint,
    /// Estimated peak (MB).
    pub estimate_mb: f64,
    /// The memory available (MB) under the tightest limit, if the system reports one.
    pub available_mb: Option<f64>,
}

/// Estimates the peak memory of `cells` cells of footprint `fp` plus `extra_mb` (per-step
/// records, saw-teeth, …; see [`analysis_mb`]) and, unless `ignore`, refuses it if it exceeds
/// the [`budget`].
///
/// # Errors
/// [`CliError::TooLarge`] with the estimate; [`CliError::Invalid`] for more cells than 32-bit
/// ids can number (even with `ignore`).
pub fn check(
    cells: f64,
    fp: Footprint,
    extra_mb: f64,
    ignore: bool,
) -> Result<MemoryEstimate, CliError> {
    if !cells.is_finite() {
        // An s of 1e-300 overflows area / s²: the estimate below would mean nothing.
        return Err(CliError::invalid(
            "[tessellation] s",
            "more cells than a float can count (area / s² overflows): use a larger s",
        ));
    }
    let estimate_mb = BASE_MB + estimate_bytes(cells, fp) / MB + extra_mb;
    let budget = budget(rayon::current_num_threads());
    if let Some(b) = &budget
        && estimate_mb > b.available_mb
        && !ignore
    {
        return Err(CliError::TooLarge {
            what: format!(
                "about {} cells ({} bytes per cell{})",
                crate::num::sci(cells),
                crate::num::g(estimate_bytes(cells, fp) / cells.max(1.0)),
                if extra_mb > 0.0 {
                    format!(
                        ", and {} MB for the analysis' steps",
                        crate::num::g(extra_mb)
                    )
                } else {
                    String::new()
                }
            ),
            estimate_mb,
            available_mb: b.available_mb,
            limit: b.limit.clone(),
            advice: if extra_mb > estimate_mb / 2.0 {
                "lower `max_steps` (or `teeth_damage`, `teeth_stress`, `max_update`), or use a larger mean cell size s".into()
            } else {
                "use a larger mean cell size s (the cell count scales as area/s²)".into()
            },
        });
    }
    if cells >= f64::from(u32::MAX) {
        // Cell ids are 32-bit: refused whatever the memory.
        return Err(CliError::invalid(
            "[tessellation] s",
            format!(
                "about {} cells; at most {} are supported",
                crate::num::sci(cells),
                u32::MAX
            ),
        ));
    }
    Ok(MemoryEstimate {
        cells,
        footprint: fp,
        estimate_mb,
        available_mb: budget.map(|b| b.available_mb),
    })
}

/// Refuses `estimate_mb` of `what` if it exceeds the [`budget`] of `threads` threads (unless
/// `ignore`), advising `advice`.
///
/// # Errors
/// [`CliError::TooLarge`].
pub fn check_mb(
    what: String,
    estimate_mb: f64,
    threads: usize,
    ignore: bool,
    advice: &str,
) -> Result<Option<f64>, CliError> {
    let budget = budget(threads);
    if let Some(b) = &budget
        && (estimate_mb.is_nan() || estimate_mb > b.available_mb)
        && !ignore
    {
        return Err(CliError::TooLarge {
            what,
            estimate_mb,
            available_mb: b.available_mb,
            limit: b.limit.clone(),
            advice: advice.to_owned(),
        });
    }
    Ok(budget.map(|b| b.available_mb))
}

/// The memory an incremental analysis holds beyond its matrices (MB): a record of every step
/// (`max_steps` of them, about 200 bytes each with the CLI's copy) and, for a sequentially
/// linear one, the saw-tooth of every CP that damages (24 bytes a tooth, `teeth` teeth, about
/// three CPs per cell) and the columns of the factorization's update (`max_update` of the
/// `dofs` free DOFs, 8 bytes each, and their dense capacitance matrix).
pub fn analysis_mb(max_steps: f64, sequential: Option<(f64, f64)>, cells: f64, dofs: f64) -> f64 {
    let steps = max_steps * 200.0;
    let seq = sequential.map_or(0.0, |(teeth, max_update)| {
        let k = max_update.min(dofs);
        3.0 * cells * teeth * 24.0 + k * dofs * 8.0 + k * k * 8.0
    });
    (steps + seq) / MB
}

const MB: f64 = 1024.0 * 1024.0;

/// A `kB` field of a `/proc` file, in bytes.
fn proc_kb(file: &str, key: &str) -> Option<f64> {
    let text = std::fs::read_to_string(file).ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kb: f64 = line[key.len()..].split_whitespace().next()?.parse().ok()?;
    Some(kb * 1024.0)
}

/// `MemAvailable` (bytes), where the system reports it (Linux).
pub fn mem_available_bytes() -> Option<f64> {
    proc_kb("/proc/meminfo", "MemAvailable:")
}

/// The peak resident memory of this process so far, `VmHWM` (MB), where the system reports it.
pub fn peak_resident_mb() -> Option<f64> {
    proc_kb("/proc/self/status", "VmHWM:").map(|b| b / MB)
}

/// The resident memory of this process now, `VmRSS` (MB), where the system reports it.
pub fn resident_mb() -> Option<f64> {
    proc_kb("/proc/self/status", "VmRSS:").map(|b| b / MB)
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_cases_are_refused_small_ones_pass() {
        if mem_available_bytes().is_none() {
            return;
        }
        let e = check(1e12, FE_RBSM, 0.0, false).unwrap_err().to_string();
        assert!(e.contains("too large") && e.contains("available ("), "{e}");
        assert!(check(1e9, FE_RBSM, 0.0, true).is_ok());
        assert!(
            check(1e12, FE_RBSM, 0.0, true).is_err(),
            "beyond 32-bit cell ids"
        );
        // An s of 1e-300 (found by the fuzzing): no "inf cells" or "NaN bytes per cell".
        let e = check(f64::INFINITY, FE_RBSM, 0.0, false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("[tessellation] s") && e.contains("overflows"),
            "{e}"
        );
        let ok = check(1e3, RBSM, 0.0, false).unwrap();
        assert!(ok.estimate_mb < 100.0);
        assert!(peak_resident_mb().unwrap() > 0.0);
    }

    #[test]
    fn estimate_grows_faster_than_the_cell_count_above_a_million() {
        let per_cell = |n: f64| estimate_bytes(n, RBSM) / n;
        assert_eq!(per_cell(1e5), RBSM.bytes_per_cell);
        assert!((per_cell(1e7) / RBSM.bytes_per_cell - 1.2).abs() < 1e-12);
        let fe = rbsm_kinematics::lookup("fe-rbsm")
            .unwrap()
            .build(&Default::default())
            .unwrap();
        assert_eq!(footprint(fe.as_ref(), 0.2), FE_RBSM);
        for e in rbsm_kinematics::registry() {
            let k = e.build(&Default::default()).unwrap();
            if k.symmetry() == Symmetry::NonSymmetric {
                assert_eq!(footprint(k.as_ref(), 0.2), LU, "{}", e.id);
            }
        }
        let rbsm = rbsm_kinematics::lookup("rbsm")
            .unwrap()
            .build(&Default::default())
            .unwrap();
        assert_eq!(footprint(rbsm.as_ref(), 0.2), RBSM);
        assert_eq!(footprint(rbsm.as_ref(), 0.0), RBSM_ASSEMBLED);
        assert_eq!(footprint(rbsm.as_ref(), -0.3), RBSM_ASSEMBLED);
    }
}
