//! The errors of the `rbsm` command: each names the section, part or condition of the case file
//! that is wrong and what would be valid.

use std::path::PathBuf;

use rbsm_cracking::incremental::IncrementalError;
use rbsm_geometry::GeometryError;
use rbsm_io::{IoError, VtuError};
use rbsm_kinematics::KinematicsError;
use rbsm_material::MaterialError;
use rbsm_solver::SolverError;
use thiserror::Error;

/// Everything that can go wrong between reading a case file and writing its outputs.
#[non_exhaustive]
#[derive(Debug, Error)]
pub enum CliError {
    /// The case file cannot be read.
    #[error("cannot read the case file `{path}`: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The case file is not valid TOML, has an unknown key, misses a required value or has a
    /// value of the wrong type. The message carries the line and column.
    #[error("{path}: {message}")]
    Syntax {
        /// The file (as given).
        path: String,
        /// toml's message, with line, column and the offending text.
        message: String,
    },
    /// `[material]` is invalid.
    #[error("[material]: {0}")]
    Material(#[source] MaterialError),
    /// `[material.damage]` is invalid (a parameter out of range), or a contact point of the
    /// tessellation is too long for it (snap-back).
    #[error("[material.damage]: {0}")]
    Damage(#[source] MaterialError),
    /// An incremental analysis asks a kinematics that cannot carry a contact law.
    #[error(
        "[analysis]: kinematics `{kinematics}` cannot carry a damage law, so it cannot run an incremental analysis; kinematics that can: {known}"
    )]
    CannotCrack {
        /// The kinematics.
        kinematics: String,
        /// The ids of those that can.
        known: String,
    },
    /// An incremental analysis failed before its first converged step (an indirect control
    /// that the load does not move, a first step that does not converge, …).
    #[error("kinematics `{kinematics}`: [analysis]: {source}{hint}")]
    Incremental {
        /// The kinematics.
        kinematics: String,
        /// The solver's error.
        #[source]
        source: IncrementalError,
        /// A hint on what to change, starting with `; ` or empty.
        hint: String,
    },
    /// An incremental analysis stopped after some converged steps; everything up to the last
    /// converged step was written (and the other kinematics ran).
    #[error(
        "kinematics `{kinematics}`: the incremental analysis stopped after {steps} converged steps: {source}{hint}; the outputs up to the last converged step are in `{}`",
        folder.display()
    )]
    Stopped {
        /// The kinematics.
        kinematics: String,
        /// Converged steps.
        steps: usize,
        /// The solver's error.
        #[source]
        source: Box<IncrementalError>,
        /// The output folder written.
        folder: PathBuf,
        /// A hint on what to change, starting with `; ` or empty.
        hint: String,
    },
    /// `[domain]` is invalid (bad sizes, holes outside the domain or overlapping, …).
    #[error("[domain]: {0}")]
    Domain(#[source] GeometryError),
    /// The points file of `[tessellation] kind = "points"` cannot be read.
    #[error("[tessellation] file: cannot read the points file `{path}`: {source}")]
    ReadPoints {
        /// The file, as opened (the case file's folder joined with `file`).
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A `[tessellation] kind = "points"` file is not usable: not CSV, no `x_mm`/`y_mm`
    /// columns, a value that is not a number, a `boundary` field that disagrees with the
    /// position (line 1 is the header, line `k + 2` nucleus `k`).
    #[error("[tessellation] points file `{path}`, line {line}: {why}")]
    PointsFile {
        /// The file.
        path: PathBuf,
        /// One-based line.
        line: u64,
        /// What is wrong.
        why: String,
    },
    /// The nuclei of a points file do not make a valid tessellation (nucleus `k` is on line
    /// `k + 2` of the file).
    #[error("[tessellation] points file `{path}`: {source}{lines}")]
    PointsGeometry {
        /// The file.
        path: PathBuf,
        /// Where the nuclei named by `source` are in the file (`; nucleus 7 is on line 9`).
        lines: String,
        /// The geometry crate's error, naming the nuclei.
        #[source]
        source: GeometryError,
    },
    /// The nuclei or the tessellation cannot be built.
    #[error("[tessellation]: {0}")]
    Tessellation(#[source] GeometryError),
    /// `[kinematics]` names an unknown kinematics or an unknown or out-of-range parameter.
    #[error("[kinematics]: {0}")]
    Kinematics(#[source] KinematicsError),
    /// A value that is well-formed but not acceptable.
    #[error("{what}: {why}")]
    Invalid {
        /// Where in the case file (`[parts.top_arc]`, `conditions[2] (pressure)`, …).
        what: String,
        /// What is wrong and what would be valid.
        why: String,
    },
    /// A condition or part refers to a part that neither the domain nor `[parts]` defines.
    #[error("{by}: there is no boundary part `{name}`; defined parts: {known}")]
    UnknownPart {
        /// The referring item.
        by: String,
        /// The name used.
        name: String,
        /// The tags of the domain and the names of `[parts]`.
        known: String,
    },
    /// A part selects no nucleus.
    #[error("{by}: part `{part}` selects no nucleus{hint}")]
    EmptySelection {
        /// The referring item.
        by: String,
        /// The part.
        part: String,
        /// A hint (the tolerance in force, …), starting with `; ` or empty.
        hint: String,
    },
    /// A condition cannot be applied (a component the kinematics lacks, two conditions
    /// prescribing different values on one DOF, a non-finite value).
    #[error("{context}: {source}")]
    Condition {
        /// The condition and the kinematics.
        context: String,
        /// The solver's error.
        #[source]
        source: SolverError,
    },
    /// The solve failed; [`SolverError::Unrestrained`] names the free rigid modes.
    #[error("kinematics `{kinematics}`: {source}{hint}")]
    Solve {
        /// The kinematics.
        kinematics: String,
        /// The solver's error.
        #[source]
        source: SolverError,
        /// A hint on what to change, starting with `; ` or empty.
        hint: String,
    },
    /// The case would need more memory than the machine (or a limit it runs under: `ulimit -v`,
    /// a cgroup) leaves it.
    #[error(
        "the case is too large for this machine: {what} need an estimated {} MB, but only {} MB are available ({limit}); {advice}",
        crate::num::g(estimate_mb.ceil()),
        crate::num::g(available_mb.floor())
    )]
    TooLarge {
        /// What needs the memory (`about 1.000e12 cells (3600 bytes per cell)`, `2000 seeds ×
        /// 2 kinematics`, …).
        what: String,
        /// Estimated peak memory (MB).
        estimate_mb: f64,
        /// Available memory (MB).
        available_mb: f64,
        /// The limit that leaves it: `MemAvailable`, `the address-space limit (ulimit -v)`,
        /// `the cgroup's memory limit`.
        limit: String,
        /// What to change.
        advice: String,
    },
    /// An incremental analysis whose reference load strains no contact point: every prescribed
    /// value is 0 (or together a rigid motion) and no force, traction or pressure is applied,
    /// so every load step would be the unloaded state.
    #[error(
        "[analysis]: nothing is loaded: the reference load of the `[[conditions]]` ({why}) strains no contact point, so every load step would repeat the unloaded state; prescribe a non-zero displacement on the load part `{load}` (for example `{component} = 0.1`) or apply a force, traction or pressure"
    )]
    NothingLoaded {
        /// What the conditions prescribe (`every prescribed value is 0 and no force is applied`).
        why: String,
        /// The load part.
        load: String,
        /// The load component.
        component: String,
    },
    /// The output folder cannot be created or written.
    #[error("cannot write the output folder `{path}`: {why}")]
    Output {
        /// The folder or file.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// A file of the output folder cannot be written (no space left, a folder removed or
    /// replaced during the run, …). The run's temporary folder is removed and an earlier output
    /// is left as it was.
    #[error(
        "cannot write `{}`: {source}; nothing was written (an earlier output there is unchanged)",
        file.display()
    )]
    WriteFile {
        /// The file, where it would have been in the output folder.
        file: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A CSV or atomic write failed.
    #[error(transparent)]
    Io(#[from] IoError),
    /// A VTU write failed.
    #[error(transparent)]
    Vtu(#[from] VtuError),
    /// Some seeds of an ensemble failed; the others were written (with the failures listed in
    /// `failures.csv` and `summary.json`).
    #[error(
        "{} of {total} seeds failed (seed {first_seed}: {first_error}); the other seeds were written to `{}`, the failures to its failures.csv",
        failed.len(),
        folder.display()
    )]
    SeedsFailed {
        /// Each failed seed with its error message.
        failed: Vec<(u64, String)>,
        /// Seeds run.
        total: usize,
        /// The first failed seed.
        first_seed: u64,
        /// Its error.
        first_error: String,
        /// The output folder.
        folder: PathBuf,
    },
    /// `rbsm merge`: a shard that does not belong with the others, or a shard missing.
    #[error("cannot merge `{}`: {why}", shard.display())]
    Merge {
        /// The shard folder concerned.
        shard: PathBuf,
        /// What differs or is missing.
        why: String,
    },
}

impl CliError {
    /// An [`CliError::Invalid`] error.
    pub fn invalid(what: impl Into<String>, why: impl Into<String>) -> Self {
        CliError::Invalid {
            what: what.into(),
            why: why.into(),
        }
    }

    /// An [`CliError::Output`] error from an I/O error.
    pub fn output(path: impl Into<PathBuf>, err: impl std::fmt::Display) -> Self {
        CliError::Output {
            path: path.into(),
            why: err.to_string(),
        }
    }
}
