//! Reproduction of the tables and figures of Safarnejad & Shahbeyk (2016), *A rigid body-spring
//! model with FE-based kinematic assumptions for the elastic analysis of continua* \[SS16\].
//!
//! Units: N, mm, MPa. Plane stress, thickness $t = 1$ mm, $E_0 = 30\,000$ MPa, $\nu_0 = 0.2$,
//! small strain, static linear solves; the applied strain is $\varepsilon_0 = 10^{-4}$ (any
//! amplitude gives the same normalised results).
//!
//! The paper compares two kinematic formulations on the same Voronoi tessellation: the
//! beam-particle **RBSM** (cells with $u, v, \theta$; registry id `rbsm`) and the proposed
//! **FE-RBSM** (cells with $u, v$, contact-point strains from the Delaunay triangles; id
//! `fe-rbsm`). This crate runs both on the paper's three samples and writes every table and
//! figure as CSV; `cargo xtask reproduce` calls its binary `reproduce`.
//!
//! # The samples ([`Sample`], [`Load`], [`Case`])
//! | sample | body | mean cell size $s$ | loads | artefacts |
//! |---|---|---|---|---|
//! | 1 | square $[-50, 50]^2$ | 5 mm | uniaxial tension along $y$; "pure shear" $\sigma_{xx} = -\sigma_{yy}$ | Table 1, Table 2, Fig. 7 |
//! | 2 | square $[-150, 150]^2$ with a hole $r_0 = 5$ mm at the origin | 3 mm | equal biaxial tension; uniaxial tension along $x$ | Figs. 8–12; `hole_convergence` (also $s = 6$, 1.5 mm) |
//! | 3 | disc $D = 300$ mm | 3 mm | diametral compression along $y$: point load, or pressure on two arcs | Figs. 13, 14 |
//!
//! Nuclei lie on the boundary (on every edge and on the circles) and inside by random sequential
//! addition with the minimum distance $d_{\min} = 0.8\,s$ (see `rbsm-geometry`); each sample has
//! one fixed seed ([`Seeds::RESULTS`]), recorded in `MANIFEST.csv`. Both formulations run on the
//! same tessellation.
//!
//! # Boundary conditions and normalisation (all "rollers", so the Poisson contraction is free)
//! * **Sample 1, uniaxial:** $v = \varepsilon_0 y$ on the nuclei of the top and bottom edges, $u$
//!   free there; $u = 0$ at the bottom-edge nucleus nearest $x = 0$ (against the rigid
//!   translation); the lateral edges are free. $\sigma_0 = R/(W t)$ with $R$ the computed
//!   reaction on the top edge.
//! * **Sample 1, pure shear:** $u = \varepsilon_0 x$ on the lateral edges ($v$ free),
//!   $v = -\varepsilon_0 y$ on the top and bottom edges ($u$ free), corners both. $\sigma_0 =
//!   R_x/(H t)$ from the reaction on the right edge. Exact: $\sigma_{xx} = -\sigma_{yy} = \sigma_0$.
//! * **Sample 2, uniaxial along $x$:** $u = \varepsilon_0 x$ on the lateral edges ($v$ free),
//!   $v = 0$ at the left-edge nucleus nearest $y = 0$; $\sigma_0 = R_x/(H t)$. The section
//!   $x = 0$ then crosses the hole perpendicular to the load, where Kirsch gives $3\sigma_0$.
//! * **Sample 2, equal biaxial:** $u = \varepsilon_0 x$ on the lateral edges, $v = \varepsilon_0 y$
//!   on the top and bottom edges (corners both); $\sigma_0 = R_x/(H t)$.
//! * **Sample 3, point load** (displacement control): $v = \mp\delta/2$ at the poles $(0, \pm R)$,
//!   $u = 0$ at both; $\sigma_0 = 2P/(\pi D t)$ with $P$ the computed reaction at the top pole.
//! * **Sample 3, arc load** (force control): a uniform radial pressure $p$ on two arcs of
//!   half-angle $\alpha_c$ (default 5°) centred on the poles, lumped as nodal forces
//!   $p\,t\,\ell_I$ towards the centre on the boundary cells, with $\ell_I$ the length of the
//!   cell's boundary segments inside the arc; $u = 0$ at both poles and $v = 0$ at the bottom
//!   pole against rigid motion. $\sigma_0 = 2P/(\pi D t)$ with $P$ the applied vertical resultant
//!   on one arc. Force control is what makes the load a uniform pressure, as in Hondros'
//!   solution; a rigid platen over the arc would not give one.
//!
//! The RBSM's rotations are free everywhere.
//!
//! # References ([`Reference`])
//! Each CP is compared with the elastic solution **at its own position**: uniform fields
//! (sample 1), Kirsch's infinite plate with a hole (sample 2; a CP next to a chord of the
//! inscribed decagon that falls inside $r_0$ is moved radially onto the hole), the point-load
//! disc or Hondros' arc-load disc (sample 3), all normalised by their own $\sigma_0$.
//!
//! # Selections
//! A *section* holds the CPs within $s/2$ of its line; the *near-hole set* the CPs whose
//! distance from the hole's centre differs from $r_0$ by at most 2 mm; the *far field* of
//! sample 2 the CPs with $r > 4 r_0$. Statistics are unweighted over CPs, with the population
//! standard deviation.
//!
//! # Beyond the paper: near-hole convergence
//! [`artefacts::hole_convergence`] (id `hole_convergence`) meshes sample 2 again with
//! $s = 6, 3, 1.5$ mm ($d_{\min} = 0.8\,s$) on three seeds (the sample's own, then 1002 and
//! 2002), solves the uniaxial case with every model of the study and writes the rms and largest
//! error against Kirsch of the near-hole set and the far field, per mesh
//! (`hole_convergence.csv`) and averaged over the seeds (`hole_convergence_mean.csv`, drawn as
//! `figures/hole_convergence.svg`). Its $s = 3$ mm row of the sample's own seed is Fig. 12's.
//! `--quick`: the 100 mm plate, $s = 6, 3$ mm, one seed.
//!
//! # Modules
//! One module per table or figure in [`artefacts`] (and one for the convergence study), which
//! also assembles a run's files with `summary.csv` and `MANIFEST.csv` in canonical order
//! ([`artefacts::assemble`]); [`Study`] builds the tessellations and solves each load case once
//! for every model; [`output`] holds what an artefact produces and the index files' columns. The
//! folder is written without ever leaving a half-written file, and compared with the committed
//! one by `--check`, by [`rbsm_io::results`].

pub mod artefacts;
mod disc;
pub mod figures;
mod holed_plate;
pub mod output;
pub mod paper;
mod plate;
mod reference;
mod solved;
mod statistics;
mod study;

pub use reference::Reference;
pub use statistics::{ErrorStats, Stats};
pub use study::{CpSample, ELASTIC_TWINS, Run, Stress, Study, StudyConfig, build_tessellation};

use thiserror::Error;

/// Young's modulus $E_0$ (MPa).
pub const E0: f64 = 30_000.0;
/// Poisson's ratio $\nu_0$.
pub const NU0: f64 = 0.2;
/// Thickness $t$ (mm).
pub const THICKNESS: f64 = 1.0;
/// The applied strain $\varepsilon_0$ (the results are normalised, so any value would do).
pub const EPS0: f64 = 1e-4;
/// Radius $r_0$ of the hole of sample 2 (mm).
pub const HOLE_RADIUS: f64 = 5.0;
/// The near-hole set: CPs within this distance of the hole's circle (mm).
pub const NEAR_HOLE_DISTANCE: f64 = 2.0;
/// The far field of sample 2: CPs with $r > $ this factor $\times\, r_0$.
pub const FAR_FIELD_FACTOR: f64 = 4.0;
/// The minimum distance between nuclei of every mesh, as a fraction of the mean cell size:
/// $d_{\min} = 0.8\,s$.
pub const D_MIN_FACTOR: f64 = 0.8;
/// Default half-angle $\alpha_c$ of the loaded arcs of the disc (degrees).
pub const DEFAULT_ARC_HALF_ANGLE_DEG: f64 = 5.0;
/// The models of the paper, by registry id, in output order.
pub const PAPER_MODELS: [&str; 2] = ["fe-rbsm", "rbsm"];

/// Full size (the paper's samples, for `results/`) or quick (the same cell sizes on smaller
/// bodies, for tests and `--quick`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Scale {
    /// Plate with a hole 300 mm, disc 300 mm.
    Full,
    /// Plate with a hole 100 mm, disc 100 mm (sample 1 is 100 mm in both).
    Quick,
}

impl Scale {
    /// Side of the square of sample 1 (mm): 100 in both scales.
    pub fn plate_side(self) -> f64 {
        100.0
    }
    /// Side of the square of sample 2 (mm).
    pub fn holed_plate_side(self) -> f64 {
        match self {
            Scale::Full => 300.0,
            Scale::Quick => 100.0,
        }
    }
    /// Diameter of the disc of sample 3 (mm).
    pub fn disc_diameter(self) -> f64 {
        match self {
            Scale::Full => 300.0,
            Scale::Quick => 100.0,
        }
    }
    /// `"full"` or `"quick"`.
    pub fn name(self) -> &'static str {
        match self {
            Scale::Full => "full",
            Scale::Quick => "quick",
        }
    }
}

/// The three samples of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Sample {
    /// Sample 1: the square without a hole, $s = 5$ mm.
    Plate,
    /// Sample 2: the square with a central hole of radius $r_0 = 5$ mm, $s = 3$ mm.
    HoledPlate,
    /// Sample 3: the Brazilian disc, $s = 3$ mm.
    Disc,
}

impl Sample {
    /// The paper's sample number (1, 2, 3).
    pub fn number(self) -> u32 {
        match self {
            Sample::Plate => 1,
            Sample::HoledPlate => 2,
            Sample::Disc => 3,
        }
    }
    /// Mean cell size $s$ (mm).
    pub fn cell_size(self) -> f64 {
        match self {
            Sample::Plate => 5.0,
            Sample::HoledPlate | Sample::Disc => 3.0,
        }
    }
    /// Minimum distance between nuclei, $d_{\min} = 0.8\,s$ (mm).
    pub fn d_min(self) -> f64 {
        D_MIN_FACTOR * self.cell_size()
    }
}

/// A load of one of the samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Load {
    /// Uniaxial tension: along $y$ on sample 1, along $x$ on sample 2.
    Uniaxial,
    /// $\sigma_{xx} = -\sigma_{yy}$ (sample 1).
    PureShear,
    /// Equal biaxial tension (sample 2).
    Biaxial,
    /// Diametral point loads, displacement-controlled (sample 3).
    Point,
    /// Uniform radial pressure on two arcs, force-controlled (sample 3).
    Arc,
}

impl Load {
    /// The name used in CSV files: `uniaxial`, `pure_shear`, `biaxial`, `point`, `arc`.
    pub fn name(self) -> &'static str {
        match self {
            Load::Uniaxial => "uniaxial",
            Load::PureShear => "pure_shear",
            Load::Biaxial => "biaxial",
            Load::Point => "point",
            Load::Arc => "arc",
        }
    }
}

/// One load case: a sample under one load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Case {
    /// The sample.
    pub sample: Sample,
    /// The load.
    pub load: Load,
}

impl Case {
    /// Sample 1, uniaxial tension along $y$.
    pub const PLATE_UNIAXIAL: Case = Case {
        sample: Sample::Plate,
        load: Load::Uniaxial,
    };
    /// Sample 1, pure shear.
    pub const PLATE_PURE_SHEAR: Case = Case {
        sample: Sample::Plate,
        load: Load::PureShear,
    };
    /// Sample 2, equal biaxial tension.
    pub const HOLE_BIAXIAL: Case = Case {
        sample: Sample::HoledPlate,
        load: Load::Biaxial,
    };
    /// Sample 2, uniaxial tension along $x$.
    pub const HOLE_UNIAXIAL: Case = Case {
        sample: Sample::HoledPlate,
        load: Load::Uniaxial,
    };
    /// Sample 3, point load.
    pub const DISC_POINT: Case = Case {
        sample: Sample::Disc,
        load: Load::Point,
    };
    /// Sample 3, arc load.
    pub const DISC_ARC: Case = Case {
        sample: Sample::Disc,
        load: Load::Arc,
    };
    /// Every case, in output order.
    pub const ALL: [Case; 6] = [
        Case::PLATE_UNIAXIAL,
        Case::PLATE_PURE_SHEAR,
        Case::HOLE_BIAXIAL,
        Case::HOLE_UNIAXIAL,
        Case::DISC_POINT,
        Case::DISC_ARC,
    ];
}

/// The seed of the random nuclei of each sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Seeds {
    /// Sample 1.
    pub plate: u64,
    /// Sample 2.
    pub holed_plate: u64,
    /// Sample 3.
    pub disc: u64,
}

impl Seeds {
    /// The seeds of the committed results.
    pub const RESULTS: Seeds = Seeds {
        plate: 1,
        holed_plate: 2,
        disc: 3,
    };

    /// The same seed for every sample.
    pub fn all(seed: u64) -> Self {
        Self {
            plate: seed,
            holed_plate: seed,
            disc: seed,
        }
    }

    /// The seed of a sample.
    pub fn of(&self, sample: Sample) -> u64 {
        match sample {
            Sample::Plate => self.plate,
            Sample::HoledPlate => self.holed_plate,
            Sample::Disc => self.disc,
        }
    }
}

/// Errors of the reproduction. The wrapping variants say what was being done and keep the
/// failing crate's typed error as their [`std::error::Error::source`] (print the chain, e.g. with
/// anyhow's `{:#}`, to see both).
#[non_exhaustive]
#[derive(Debug, Error)]
pub enum PaperError {
    /// A model id is not registered, or its parameters are bad.
    #[error("model `{model}`")]
    Kinematics {
        /// The model id.
        model: String,
        /// The registry's error.
        #[source]
        source: rbsm_kinematics::KinematicsError,
    },
    /// Building a sample's tessellation failed.
    #[error("building the tessellation of sample {sample} (seed {seed})")]
    Geometry {
        /// The sample number.
        sample: u32,
        /// The seed.
        seed: u64,
        /// The geometry crate's error.
        #[source]
        source: rbsm_geometry::GeometryError,
    },
    /// A boundary condition or a solve failed.
    #[error("solving sample {sample}, {load}, with model `{model}`")]
    Solver {
        /// The sample number.
        sample: u32,
        /// The load name.
        load: &'static str,
        /// The model id.
        model: String,
        /// The solver's error.
        #[source]
        source: rbsm_solver::SolverError,
    },
    /// A reference solution could not be built.
    #[error("building the reference solution of sample {sample}, {load}")]
    Analytic {
        /// The sample number.
        sample: u32,
        /// The load name.
        load: &'static str,
        /// The analytic crate's error.
        #[source]
        source: rbsm_analytic::AnalyticError,
    },
    /// The material law is invalid (cannot happen with the paper's constants).
    #[error("invalid material law")]
    Material(#[from] rbsm_material::MaterialError),
    /// Writing a CSV table failed.
    #[error(transparent)]
    Io(#[from] rbsm_io::IoError),
    /// Building or writing a VTU file failed.
    #[error(transparent)]
    Vtu(#[from] rbsm_io::VtuError),
    /// A file could not be read or a folder listed.
    #[error("cannot read `{path}`")]
    Read {
        /// The path.
        path: std::path::PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A CSV text (transcribed paper data, or a file to merge or compare) is malformed.
    #[error("`{file}`, line {line}: {why}")]
    Csv {
        /// The file.
        file: String,
        /// One-based line.
        line: usize,
        /// What is wrong.
        why: String,
    },
    /// A load case gives an unusable normalisation (zero or non-finite reaction).
    #[error("sample {sample}, {load}, model `{model}`: the normalising stress is {sigma0}")]
    BadNormalisation {
        /// The sample number.
        sample: u32,
        /// The load name.
        load: &'static str,
        /// The model id.
        model: String,
        /// The value obtained.
        sigma0: f64,
    },
    /// An unknown artefact id.
    #[error("unknown artefact `{id}`; valid: {valid}")]
    UnknownArtefact {
        /// The id given.
        id: String,
        /// The valid ids, comma-separated.
        valid: String,
    },
}
