//! The memory a case needs, estimated before any nucleus is placed, and the memory the machine
//! has (`MemAvailable` from `/proc/meminfo`) and used (`VmHWM` from `/proc/self/status`).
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
//! otherwise `rbsm`'s). A case needing more than `MemAvailable` is refused before any work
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

/// The estimate for a case, and what the machine has.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MemoryEstimate {
    /// Expected cell count.
    pub cells: f64,
    /// The footprint used.
    pub footprint: Footprint,
    /// Estimated peak (MB).
    pub estimate_mb: f64,
    /// `MemAvailable` (MB), if the system reports it.
    pub available_mb: Option<f64>,
}

/// Estimates the peak memory of `cells` cells of footprint `fp` and, unless `ignore`, refuses it
/// if it exceeds `MemAvailable`.
///
/// # Errors
/// [`CliError::TooLarge`] with the estimate; [`CliError::Invalid`] for more cells than 32-bit
/// ids can number (even with `ignore`).
pub fn check(cells: f64, fp: Footprint, ignore: bool) -> Result<MemoryEstimate, CliError> {
    if !cells.is_finite() {
        // An s of 1e-300 overflows area / s²: the estimate below would mean nothing.
        return Err(CliError::invalid(
            "[tessellation] s",
            "more cells than a float can count (area / s² overflows): use a larger s",
        ));
    }
    let estimate_mb = estimate_bytes(cells, fp) / MB;
    let available_mb = mem_available_bytes().map(|b| b / MB);
    if let Some(available_mb) = available_mb
        && estimate_mb > available_mb
        && !ignore
    {
        return Err(CliError::TooLarge {
            cells,
            estimate_mb,
            bytes_per_cell: estimate_bytes(cells, fp) / cells,
            available_mb,
        });
    }
    if cells >= f64::from(u32::MAX) {
        // Cell ids are 32-bit: refused whatever the memory.
        return Err(CliError::invalid(
            "[tessellation] s",
            format!(
                "about {cells:.3e} cells; at most {} are supported",
                u32::MAX
            ),
        ));
    }
    Ok(MemoryEstimate {
        cells,
        footprint: fp,
        estimate_mb,
        available_mb,
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_cases_are_refused_small_ones_pass() {
        if mem_available_bytes().is_none() {
            return;
        }
        let e = check(1e12, FE_RBSM, false).unwrap_err().to_string();
        assert!(e.contains("too large") && e.contains("MemAvailable"), "{e}");
        assert!(check(1e9, FE_RBSM, true).is_ok());
        assert!(
            check(1e12, FE_RBSM, true).is_err(),
            "beyond 32-bit cell ids"
        );
        // An s of 1e-300 (found by the fuzzing): no "inf cells" or "NaN bytes per cell".
        let e = check(f64::INFINITY, FE_RBSM, false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("[tessellation] s") && e.contains("overflows"),
            "{e}"
        );
        let ok = check(1e3, RBSM, false).unwrap();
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
