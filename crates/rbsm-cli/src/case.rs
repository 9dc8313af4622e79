//! The case file: a TOML description of one problem (material and its optional damage law,
//! domain, tessellation, boundary parts, conditions, kinematics, outputs, analysis), read with
//! serde and `deny_unknown_fields` everywhere, so that a misspelt key is an error with its line
//! and column, never silently ignored.
//!
//! Without `[analysis]` a case is one linear elastic solve. With `[analysis] kind =
//! "incremental"` ([`AnalysisSpec`], [`IncrementalSpec`]) the `[[conditions]]` become the
//! reference load, scaled by a load factor step by step, and `[material.damage]`
//! ([`DamageSpec`]) gives every contact point a damage law (cracking); a damage law without an
//! incremental analysis is refused.
//!
//! Units: N, mm, MPa; angles in degrees in the file. `docs/src/case-file.md` is the reference of
//! the format (its tables are `rbsm schema --markdown`, from [`crate::schema`], which the tests
//! hold to this parser), with complete examples in `data/cases/`.
//!
//! [`Case::resolved`] fills every default (the minimum distance $d_{\min} = 0.8\,s$, the
//! selector tolerance $10^{-9}\,s$, the vertex count of an ellipse, the centre of an arc, the
//! kinematics and their parameters, an incremental analysis' `max_step` and
//! `stop_load_fraction`); the resolved case is what `summary.json` records, in the
//! same schema, so that it can be read back as a case.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use rbsm_geometry::NucleiParams;
use serde::{Deserialize, Serialize};

use crate::error::CliError;
use crate::num::Num;

/// A point or vector of the plane, `[x, y]` (mm, or N, MPa for forces and tractions).
pub type Xy = [f64; 2];

/// The whole case file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// A free title, copied to `summary.json`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
    /// `[material]`.
    pub material: MaterialSpec,
    /// `[domain]`, with its `[[domain.holes]]`.
    pub domain: DomainSpec,
    /// `[tessellation]`.
    pub tessellation: TessellationSpec,
    /// `[kinematics]`: which to run and their parameters.
    #[serde(default)]
    pub kinematics: KinematicsSpec,
    /// `[parts.<name>]`: boundary parts selected geometrically, beside the domain's own tags.
    #[serde(default)]
    pub parts: BTreeMap<String, PartSpec>,
    /// `[[conditions]]`: displacements, forces, tractions, pressures.
    #[serde(default)]
    pub conditions: Vec<ConditionSpec>,
    /// `[output]`: which files to write.
    #[serde(default)]
    pub output: OutputSpec,
    /// `[analysis]`: one linear solve (default) or an incremental (cracking) analysis; not
    /// recorded in `summary.json` when linear.
    #[serde(default, skip_serializing_if = "AnalysisSpec::is_linear")]
    pub analysis: AnalysisSpec,
    /// `[ensemble]`: what `rbsm ensemble` records per seed besides the CP statistics (probe
    /// points, an analytic reference); ignored by the other commands.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ensemble: Option<EnsembleSpec>,
    /// `[mesostructure]`: aggregates in a matrix (a random tessellation whose cells follow
    /// their outlines); absent, the body is one material.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesostructure: Option<MesostructureSpec>,
    /// `[[phases]]`: the constants of `mortar` and `aggregate` (needs `[mesostructure]`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub phases: Vec<PhaseSpec>,
    /// `[interface]`: the factors of the interface (ITZ) law on the weaker phase's constants.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interface: Option<InterfaceSpec>,
}

/// `[mesostructure]`: the aggregates, by `kind` (see `docs/src/mesostructure.md`).
///
/// ```toml
/// [mesostructure]
/// kind = "random"              # take and place; or "file" (file = "aggregates.csv")
/// grading = "fuller"           # or "sieve" (sizes = [...], passing = [...])
/// d_min = 2.0                  # mm (fuller)
/// d_max = 8.0                  # mm (fuller)
/// exponent = 0.5               # fuller: P(d) = (d/d_max)^q; default 0.5
/// fraction = 0.35              # target aggregate area fraction, in (0, 0.7]
/// gap = 1.0                    # least surface-to-surface distance (mm); default 0.8 s
/// cover = 1.0                  # least distance to the boundary (mm); default 0.8 s
/// seed = 1                     # default 1
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MesostructureSpec {
    /// Aggregates placed by take and place (`rbsm_geometry::aggregates::place_aggregates`).
    Random {
        /// `fuller` or `sieve`.
        grading: GradingCurveSpec,
        /// Fuller: the smallest diameter (mm).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        d_min: Option<f64>,
        /// Fuller: the largest diameter (mm).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        d_max: Option<f64>,
        /// Fuller: the exponent $q$; default 0.5.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        exponent: Option<f64>,
        /// Sieve: the sizes (mm), increasing.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        sizes: Vec<f64>,
        /// Sieve: the passing fraction at each size, non-decreasing, in [0, 1].
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        passing: Vec<f64>,
        /// The target aggregate area fraction.
        fraction: f64,
        /// Least surface-to-surface distance between aggregates (mm); default $0.8\,s$.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        gap: Option<f64>,
        /// Least distance to the boundary (mm); default $0.8\,s$.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        cover: Option<f64>,
        /// The seed; default 1.
        #[serde(default = "one_u64")]
        seed: u64,
    },
    /// The aggregates of a CSV file `x_mm,y_mm,d_mm` (as `rbsm mesh` writes `aggregates.csv`).
    File {
        /// The file, relative to the case file's folder.
        file: String,
        /// The aggregates read (by [`Case::read_points`]).
        #[serde(skip)]
        rows: Vec<rbsm_geometry::aggregates::Aggregate>,
    },
}

/// `[mesostructure] grading`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GradingCurveSpec {
    /// Fuller's curve $P(d) = (d/d_{\max})^q$.
    Fuller,
    /// A table of sieve sizes and passing fractions.
    Sieve,
}

/// `[[phases]]`: one phase's constants.
///
/// ```toml
/// [[phases]]
/// name = "aggregate"           # "mortar" or "aggregate"
/// E = 60000.0                  # MPa
/// f_t = 9.0                    # MPa (needs [material.damage], whose coh, ec, softening it shares)
/// G_F = 0.3                    # N/mm
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    /// `mortar` or `aggregate`.
    pub name: String,
    /// Young's modulus (MPa); default `[material] E`.
    #[serde(rename = "E", default, skip_serializing_if = "Option::is_none")]
    pub e: Option<f64>,
    /// Poisson's ratio: the phases share `[material] nu`; if given it must equal it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nu: Option<f64>,
    /// Tensile strength (MPa); default `[material.damage] f_t`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_t: Option<f64>,
    /// Fracture energy (N/mm); default `[material.damage] G_F`.
    #[serde(rename = "G_F", default, skip_serializing_if = "Option::is_none")]
    pub g_f: Option<f64>,
}

/// `[interface]`: the interface (ITZ) law, the weaker phase's constants times these factors.
///
/// ```toml
/// [interface]
/// E = 1.0                      # factor on the weaker phase's E; default 1
/// f_t = 0.5                    # factor on the weaker phase's f_t; default 1
/// G_F = 0.5                    # factor on the weaker phase's G_F; default 1
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterfaceSpec {
    /// The factor on the weaker phase's $E$; default 1.
    #[serde(rename = "E", default = "one")]
    pub e: f64,
    /// The factor on the weaker phase's $f_t$; default 1.
    #[serde(default = "one")]
    pub f_t: f64,
    /// The factor on the weaker phase's $G_F$; default 1.
    #[serde(rename = "G_F", default = "one")]
    pub g_f: f64,
}

/// `[ensemble]`: the extra columns of `rbsm ensemble`'s `runs.csv`.
///
/// ```toml
/// [ensemble]
/// probes = [[50.0, 100.0], [0.0, 50.0]]   # displacements u, v of the nucleus nearest each point
/// boundary_distance = 2.0                 # the "interior" CPs: farther than this × s from the
///                                         #   boundary; default 2
/// reference = { kind = "uniform", sigma = [0.0, 3.0, 0.0] }   # MPa: σxx, σyy, σxy
/// # or { kind = "kirsch", centre = [0, 0], radius = 5.0, remote = 3.0, load = "uniaxial-x" }
/// #   (load "uniaxial-x", "uniaxial-y" or "equal-biaxial", the last being Lamé's solution)
/// # or { kind = "lame", centre = [0, 0], inner_radius = 40.0, outer_radius = 100.0, p_inner = 10.0 }
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnsembleSpec {
    /// Probe points (mm): the nearest nucleus' displacements.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub probes: Vec<Xy>,
    /// Interior CPs are farther than `boundary_distance × s` from the boundary; default 2.
    #[serde(default = "two")]
    pub boundary_distance: f64,
    /// The analytic stress field to compare the CP stresses with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceSpec>,
}

/// An analytic reference stress field (`rbsm-analytic`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ReferenceSpec {
    /// A uniform stress $(\sigma_{xx}, \sigma_{yy}, \sigma_{xy})$ (MPa).
    Uniform {
        /// The stress (MPa).
        sigma: [f64; 3],
    },
    /// Kirsch's infinite plate with a circular hole under a remote stress; CPs inside the hole
    /// (next to its chords) are moved radially onto it.
    Kirsch {
        /// The hole's centre (mm).
        centre: Xy,
        /// Its radius (mm).
        radius: f64,
        /// The remote stress $S$ (MPa).
        remote: f64,
        /// `uniaxial-x`, `uniaxial-y` or `equal-biaxial` (Lamé's solution).
        load: KirschLoadSpec,
    },
    /// Lamé's ring $a \le r \le b$ under the pressures $p_i$ on $r = a$ and $p_o$ on $r = b$
    /// (MPa, positive pushing into the material).
    Lame {
        /// The centre (mm).
        centre: Xy,
        /// $a$ (mm).
        inner_radius: f64,
        /// $b$ (mm).
        outer_radius: f64,
        /// $p_i$ (MPa).
        p_inner: f64,
        /// $p_o$ (MPa); default 0.
        #[serde(default)]
        p_outer: f64,
    },
}

/// The remote load of [`ReferenceSpec::Kirsch`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KirschLoadSpec {
    /// $\sigma_{xx} = S$.
    UniaxialX,
    /// $\sigma_{yy} = S$.
    UniaxialY,
    /// $\sigma_{xx} = \sigma_{yy} = S$.
    EqualBiaxial,
}

/// `[material]`: an isotropic linear elastic law.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Young's modulus $E$ (MPa), key `E`.
    #[serde(rename = "E")]
    pub e: f64,
    /// Poisson's ratio $\nu$, in $(-1, 0.5)$.
    pub nu: f64,
    /// `plane-stress` or `plane-strain`.
    pub hypothesis: HypothesisSpec,
    /// Thickness $t$ (mm); default 1.
    #[serde(default = "one")]
    pub thickness: f64,
    /// `[material.damage]`: the contact law of a cracking analysis; absent, the material stays
    /// elastic. It needs `[analysis] kind = "incremental"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damage: Option<DamageSpec>,
}

/// `[material.damage]`: the damage law at every contact point (see `rbsm_material::damage`).
///
/// ```toml
/// [material.damage]
/// law = "lattice-damage"       # the only law for now
/// f_t = 3.0                    # tensile strength (MPa)
/// G_F = 0.1                    # fracture energy (N/mm)
/// coh = 2.0                    # shear-to-tension strength ratio; default 2
/// ec = 10.0                    # compression-to-tension strength ratio (> 1); default 10
/// softening = "exponential"    # or "linear"; default exponential
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DamageSpec {
    /// The law: `lattice-damage`.
    pub law: DamageLawSpec,
    /// Tensile strength $f_t$ (MPa).
    pub f_t: f64,
    /// Fracture energy $G_F$ (N/mm), key `G_F`.
    #[serde(rename = "G_F")]
    pub g_f: f64,
    /// Shear-to-tension strength ratio; default 2.
    #[serde(default = "two")]
    pub coh: f64,
    /// Compression-to-tension strength ratio (> 1); default 10.
    #[serde(default = "ten")]
    pub ec: f64,
    /// The softening branch; default `exponential`.
    #[serde(default = "exponential")]
    pub softening: SofteningSpec,
}

/// The damage laws a case can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DamageLawSpec {
    /// The isotropic lattice damage law (Grassl; OOFEM's `latticedamage`).
    LatticeDamage,
}

/// The softening branch of the damage law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SofteningSpec {
    /// $\sigma = f_t(1 - w/w_f)$, $w_f = 2G_F/f_t$.
    Linear,
    /// $\sigma = f_t e^{-w/w_f}$, $w_f = G_F/f_t$.
    Exponential,
}

impl SofteningSpec {
    /// The material crate's softening.
    pub fn softening(self) -> rbsm_material::Softening {
        match self {
            SofteningSpec::Linear => rbsm_material::Softening::Linear,
            SofteningSpec::Exponential => rbsm_material::Softening::Exponential,
        }
    }
}

impl DamageSpec {
    /// The law.
    ///
    /// # Errors
    /// [`CliError::Damage`] naming the parameter that is out of range.
    pub fn law(&self) -> Result<rbsm_material::DamageLaw, CliError> {
        rbsm_material::DamageLaw::try_new(
            self.f_t,
            self.g_f,
            self.coh,
            self.ec,
            self.softening.softening(),
        )
        .map_err(CliError::Damage)
    }
}

/// `[analysis]`: what `rbsm run` computes, by `kind`.
///
/// * `linear` (the default): one elastic solve under the case's conditions;
/// * `incremental`: load steps under the case's conditions scaled by a load factor $\lambda$
///   (the `[[conditions]]` are the reference load: prescribed displacements and forces at
///   $\lambda = 1$ are the case's values), with the `[material.damage]` law at every contact
///   point if there is one (elastic otherwise).
///
/// ```toml
/// [analysis]
/// kind = "incremental"
/// control = "opening"          # or "load-factor", "dissipation", "sequential" (no steps:
///                              #   sequentially linear; keys teeth_damage = 20,
///                              #   teeth_stress = 20, max_drop = 1.5, max_update = 240,
///                              #   delta = 0, process_zone = 2 (default none))
/// implex = false               # not sequential: retry a step Newton ran out of iterations on
///                              #   from an IMPL-EX predictor
/// local_control = false        # dissipation only: retry it under the control of the CP
///                              #   that snaps back
/// a = [50.0, 40.0]             # opening only: the nuclei nearest a and b;
/// b = [50.0, 60.0]             #   the controlled quantity is value(b) - value(a)
/// component = "v"              # opening only: "u" or "v"
/// step = 0.001                 # step of the controlled quantity (λ; mm for an opening;
///                              #   N·mm of dissipated energy for dissipation)
/// max_step = 0.004             # largest step after easy steps; default step
/// final = 0.2                  # stop when the controlled quantity reaches it; default none
/// stop_load_fraction = 0.01    # stop after the peak once P < this × peak (sequential: for
///                              #   50 events in a row); default 0.01 without `final`, none with it
/// max_steps = 10000            # default 10 000
/// load = "top"                 # the part whose reaction (in load_component) is the load P
/// load_component = "v"
/// save_every = 10              # per-step files every N steps (and the peak and last); default 10
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum AnalysisSpec {
    /// One linear elastic solve.
    Linear {},
    /// Load steps (see [`IncrementalSpec`]).
    Incremental(Box<IncrementalSpec>),
}

impl Default for AnalysisSpec {
    fn default() -> Self {
        AnalysisSpec::Linear {}
    }
}

impl AnalysisSpec {
    /// Whether it is `kind = "linear"`.
    pub fn is_linear(&self) -> bool {
        matches!(self, AnalysisSpec::Linear {})
    }

    /// The incremental analysis, if it is one.
    pub fn incremental(&self) -> Option<&IncrementalSpec> {
        match self {
            AnalysisSpec::Incremental(s) => Some(s),
            AnalysisSpec::Linear {} => None,
        }
    }
}

/// The keys of `[analysis] kind = "incremental"` (see [`AnalysisSpec`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IncrementalSpec {
    /// What grows monotonically from step to step.
    pub control: ControlSpec,
    /// `opening`: the nucleus nearest this point is the first end (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<Xy>,
    /// `opening`: the nucleus nearest this point is the second end (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<Xy>,
    /// `opening`: the displacement component whose difference $b - a$ is controlled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub component: Option<UvComponent>,
    /// The step of the controlled quantity ($\Delta\lambda$; mm for an opening; N·mm for
    /// dissipation), > 0; required except for `control = "sequential"`, which has no steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<f64>,
    /// `sequential`: damage levels of the saw-tooth near the peak (≥ 1); default 20.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teeth_damage: Option<usize>,
    /// `sequential`: stress levels of the saw-tooth along the softening branch (≥ 1); default 20.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teeth_stress: Option<usize>,
    /// `sequential`: the largest stiffness ratio between two teeth (> 1); default 1.5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_drop: Option<f64>,
    /// `sequential`: the most free DOFs the kept factorization is updated on before the
    /// secant matrix is refactorized (0: at every event); default 240.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_update: Option<usize>,
    /// `sequential`: every CP whose critical load factor lies within $(1 + \delta)$ of the
    /// smallest enters the same event (finite, ≥ 0); default 0, one CP an event.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delta: Option<f64>,
    /// `sequential`: run the events on a process zone, the CPs whose critical load factor is
    /// at most this times the event's (finite, ≥ 1), the far field checked every 50 events
    /// with a margin of 0.05 and a rollback where it would have cracked first (the per-step
    /// files' displacements recomputed by one solve per saved step); default none, every event
    /// on the whole model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub process_zone: Option<f64>,
    /// Not `sequential`: retry a step whose Newton attempt ran out of iterations from an
    /// IMPL-EX predictor (the damage extrapolated from the last two steps); default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub implex: Option<bool>,
    /// `dissipation`: retry a step whose Newton attempt ran out of iterations with the
    /// equivalent strain of the CP that snaps back as its control, the load factor free;
    /// default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub local_control: Option<bool>,
    /// The largest step (the step grows by 1.5 after two easy steps); default `step`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_step: Option<f64>,
    /// Stop when the controlled quantity reaches this value (> 0); default none.
    #[serde(rename = "final", default, skip_serializing_if = "Option::is_none")]
    pub final_value: Option<f64>,
    /// Stop after the peak once the load falls below this fraction of the peak, in (0, 1);
    /// default 0.01 when `final` is absent, none otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_load_fraction: Option<f64>,
    /// At most this many converged steps (≥ 1); default 10 000.
    #[serde(default = "default_max_steps")]
    pub max_steps: usize,
    /// The part (domain tag or `[parts.<name>]`) whose reaction is the reported load $P$ and
    /// whose mean displacement is the reported displacement $\delta$.
    pub load: String,
    /// The component of the load part's reaction and displacement.
    pub load_component: UvComponent,
    /// Per-step files every this many steps (≥ 1), besides the peak and the last step;
    /// default 10.
    #[serde(default = "default_save_every")]
    pub save_every: usize,
}

/// `[analysis] control`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControlSpec {
    /// The load factor $\lambda$ grows by `step` (displacement control when the reference load
    /// is a prescribed displacement).
    LoadFactor,
    /// Indirect control: the relative displacement `component(b) - component(a)` of the
    /// nuclei nearest `a` and `b` grows by `step` (mm); follows snap-backs.
    Opening,
    /// Indirect control by energy: the energy dissipated per step is `step` (N·mm), from the
    /// elastic limit on (the first step goes there); needs no choice of points and passes every
    /// snap-back (Gutiérrez 2004).
    Dissipation,
    /// No control: sequentially linear analysis (Rots), every CP on a saw-tooth of the law,
    /// one CP damaged per event and one linear solve per event; the load factor of each event
    /// is the one at which the next CP reaches its tooth's strength, so snap-backs are traced
    /// without iterations. `step` and `max_step` do not apply; `final` is a load factor,
    /// `max_steps` counts events.
    Sequential,
}

impl ControlSpec {
    /// As written in case files.
    pub fn name(self) -> &'static str {
        match self {
            ControlSpec::LoadFactor => "load-factor",
            ControlSpec::Opening => "opening",
            ControlSpec::Dissipation => "dissipation",
            ControlSpec::Sequential => "sequential",
        }
    }
}

/// The 2D hypothesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HypothesisSpec {
    /// $\sigma_{zz} = 0$.
    PlaneStress,
    /// $\varepsilon_{zz} = 0$.
    PlaneStrain,
}

/// `[domain]`: the outer boundary, by `kind`, and its holes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DomainSpec {
    /// An axis-aligned rectangle; tags `bottom`, `right`, `top`, `left`.
    Rectangle {
        /// Lower-left corner (mm).
        min: Xy,
        /// Upper-right corner (mm).
        max: Xy,
        /// Holes.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        holes: Vec<HoleSpec>,
    },
    /// A disc; tag `rim`.
    Disc {
        /// Centre (mm).
        centre: Xy,
        /// Radius (mm).
        radius: f64,
        /// Holes.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        holes: Vec<HoleSpec>,
    },
    /// A simple polygon, either orientation; tags `edge0` … from its first vertex.
    Polygon {
        /// Vertices (mm).
        vertices: Vec<Xy>,
        /// Holes.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        holes: Vec<HoleSpec>,
    },
}

impl DomainSpec {
    /// The holes.
    pub fn holes(&self) -> &[HoleSpec] {
        match self {
            DomainSpec::Rectangle { holes, .. }
            | DomainSpec::Disc { holes, .. }
            | DomainSpec::Polygon { holes, .. } => holes,
        }
    }

    fn holes_mut(&mut self) -> &mut Vec<HoleSpec> {
        match self {
            DomainSpec::Rectangle { holes, .. }
            | DomainSpec::Disc { holes, .. }
            | DomainSpec::Polygon { holes, .. } => holes,
        }
    }

    /// The centre of the circle tagged `tag` (`rim` of a disc, `hole<k>` of a circular hole).
    pub fn circle_centre(&self, tag: &str) -> Option<Xy> {
        if let (DomainSpec::Disc { centre, .. }, "rim") = (self, tag) {
            return Some(*centre);
        }
        let k: usize = tag.strip_prefix("hole")?.parse().ok()?;
        match self.holes().get(k)? {
            HoleSpec::Circle { centre, .. } => Some(*centre),
            _ => None,
        }
    }
}

/// `[[domain.holes]]`: a hole, by `kind`; hole `k` is tagged `hole<k>` (polygonal holes also
/// `hole<k>.edge<m>` edge by edge).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum HoleSpec {
    /// A circular hole.
    Circle {
        /// Centre (mm).
        centre: Xy,
        /// Radius (mm).
        radius: f64,
    },
    /// A polygonal hole, either orientation.
    Polygon {
        /// Vertices (mm).
        vertices: Vec<Xy>,
    },
    /// An elliptical hole, discretised as a polygon with vertices equally spaced in arc length,
    /// the first at the end of the first semi-axis.
    Ellipse {
        /// Centre (mm).
        centre: Xy,
        /// Semi-axes $(a, b)$ (mm), $a$ along the direction `angle_deg`.
        semi_axes: Xy,
        /// Direction of the first semi-axis, degrees counter-clockwise from $x$; default 0.
        #[serde(default)]
        angle_deg: f64,
        /// Number of polygon vertices (3 to [`MAX_ELLIPSE_VERTICES`]); default
        /// $\mathrm{round}(P/s)$ with $P$ the perimeter, so that each polygon edge gets one
        /// boundary cell, kept within 8 to [`MAX_ELLIPSE_VERTICES`].
        #[serde(default, skip_serializing_if = "Option::is_none")]
        vertices: Option<usize>,
    },
}

/// `[tessellation]`: how the nuclei are placed, by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TessellationSpec {
    /// Boundary nuclei every $s$ along the boundary, interior nuclei by random sequential
    /// addition with minimum distance $d_{\min}$; the mean cell area is $s^2$.
    Random {
        /// Mean cell size $s$ (mm).
        s: f64,
        /// Minimum distance between nuclei (mm); default $0.8\,s$, at most $0.83\,s$.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        d_min: Option<f64>,
        /// Seed of the random generator (ChaCha8); default 1. `rbsm ensemble` replaces it.
        #[serde(default = "one_u64")]
        seed: u64,
        /// Least distance of an interior nucleus from the boundary line (mm), in $[0, s)$;
        /// default none (0): interior nuclei keep $d_{\min}$ from the boundary nuclei only.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        boundary_margin: Option<f64>,
        /// Automatic grading to the local feature size; absent: `none`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        grading: Option<GradingSpec>,
        /// Refinement regions, each with its own cell size.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        refine: Vec<RefineSpec>,
    },
    /// The square lattice of spacing about $s$ (a rectangle without holes only).
    Lattice {
        /// Spacing (mm).
        s: f64,
    },
    /// The user's own nuclei, from a CSV file with columns `x_mm,y_mm` and an optional
    /// `boundary` (tags joined with `;`, as `rbsm mesh` writes `nuclei.csv`); other columns are
    /// ignored. Nuclei on the boundary are recognised by position (within $10^{-9}\,s$,
    /// $s = \sqrt{|\Omega|/N}$) and tagged like generated ones; a `boundary` field, where given,
    /// must name the same tags.
    Points {
        /// The file, relative to the case file's folder.
        file: String,
        /// The file's rows, filled when the case is read ([`Case::read_points`]).
        #[serde(skip)]
        rows: PointRows,
    },
}

/// `[tessellation] grading`: automatic grading of a random tessellation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GradingSpec {
    /// $h = s$ but in the refinement regions.
    None,
    /// Also $h \le k\,\mathrm{lfs}$ near small features ([`rbsm_geometry::Grading::Auto`]).
    Auto,
}

/// `[[tessellation.refine]]`: a region of finer cells, by `kind`, each with its own `s`; the
/// size grows away from it with slope [`rbsm_geometry::LIPSCHITZ`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum RefineSpec {
    /// A disc.
    Circle {
        /// Centre (mm).
        centre: Xy,
        /// Radius (mm).
        radius: f64,
        /// Cell size inside (mm).
        s: f64,
    },
    /// An axis-aligned rectangle.
    Rectangle {
        /// Lower-left corner (mm).
        min: Xy,
        /// Upper-right corner (mm).
        max: Xy,
        /// Cell size inside (mm).
        s: f64,
    },
    /// A simple polygon.
    Polygon {
        /// Vertices (mm).
        vertices: Vec<Xy>,
        /// Cell size inside (mm).
        s: f64,
    },
    /// The band within `width` of a boundary tag of the domain (`bottom`, `hole0`, `edge2`, …).
    Band {
        /// The domain tag.
        part: String,
        /// Half-width of the band (mm).
        width: f64,
        /// Cell size inside (mm).
        s: f64,
    },
}

impl RefineSpec {
    /// The geometry crate's refinement.
    pub fn refinement(&self) -> rbsm_geometry::Refinement {
        use rbsm_geometry::{Point2, RefineShape};
        let pt = |p: &Xy| Point2::new(p[0], p[1]);
        let (shape, s) = match self {
            RefineSpec::Circle { centre, radius, s } => (
                RefineShape::Circle {
                    centre: pt(centre),
                    radius: *radius,
                },
                *s,
            ),
            RefineSpec::Rectangle { min, max, s } => (
                RefineShape::Rectangle {
                    min: pt(min),
                    max: pt(max),
                },
                *s,
            ),
            RefineSpec::Polygon { vertices, s } => (
                RefineShape::Polygon {
                    vertices: vertices.iter().map(pt).collect(),
                },
                *s,
            ),
            RefineSpec::Band { part, width, s } => (
                RefineShape::Band {
                    part: part.clone(),
                    width: *width,
                },
                *s,
            ),
        };
        rbsm_geometry::Refinement { shape, s }
    }
}

/// The rows of a `[tessellation] kind = "points"` file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointRows {
    /// The file as opened (the case file's folder joined with `file`).
    pub path: std::path::PathBuf,
    /// The points (mm), in file order.
    pub points: Vec<Xy>,
    /// The `boundary` field of each row, if the file has that column.
    pub boundary: Option<Vec<String>>,
    /// The mean cell size $\sqrt{|\Omega|/N}$ (mm) of the domain as written.
    pub s: f64,
}

impl TessellationSpec {
    /// The mean cell size $s$ (mm); for `points`, $\sqrt{|\Omega|/N}$ (0 before the file is read).
    pub fn s(&self) -> f64 {
        match self {
            TessellationSpec::Random { s, .. } | TessellationSpec::Lattice { s } => *s,
            TessellationSpec::Points { rows, .. } => rows.s,
        }
    }
}

/// `[kinematics]`: `ids` to run (default `["fe-rbsm"]`) and one `[kinematics.<id>]` table of
/// parameters per kinematics (see `rbsm list`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KinematicsSpec {
    /// The kinematics to run, in order; `--kinematics` overrides it.
    #[serde(default = "default_ids")]
    pub ids: Vec<String>,
    /// Parameters by kinematics id.
    #[serde(flatten)]
    pub params: BTreeMap<String, BTreeMap<String, f64>>,
}

impl Default for KinematicsSpec {
    fn default() -> Self {
        Self {
            ids: default_ids(),
            params: BTreeMap::new(),
        }
    }
}

/// `[parts.<name>]`: a boundary part selected geometrically, by `kind`. Line, segment and circle
/// select the **boundary** nuclei within `tol` (default $10^{-9}\,s$) of the shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PartSpec {
    /// The union of domain tags or other (non-union) parts.
    Union {
        /// The parts.
        of: Vec<String>,
    },
    /// An infinite line through `point` along `direction`.
    Line {
        /// A point of the line (mm).
        point: Xy,
        /// Its direction (need not be unit).
        direction: Xy,
        /// Tolerance (mm).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tol: Option<f64>,
    },
    /// The segment from `a` to `b`.
    Segment {
        /// Start (mm).
        a: Xy,
        /// End (mm).
        b: Xy,
        /// Tolerance (mm).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tol: Option<f64>,
    },
    /// A circle.
    Circle {
        /// Centre (mm).
        centre: Xy,
        /// Radius (mm).
        radius: f64,
        /// Tolerance (mm).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tol: Option<f64>,
    },
    /// The nuclei of the domain tag `of` whose polar angle about `centre` lies in the arc from
    /// `from_deg` to `to_deg` (counter-clockwise).
    Arc {
        /// A domain tag (`rim`, `hole0`, …).
        of: String,
        /// Centre (mm); default the centre of the circle `of`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        centre: Option<Xy>,
        /// Start angle (degrees).
        from_deg: f64,
        /// End angle (degrees).
        to_deg: f64,
    },
}

/// A displacement component that an affine field can prescribe.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UvComponent {
    /// Along $x$.
    U,
    /// Along $y$.
    V,
}

/// `[[conditions]]`: one boundary condition, by `kind`. `on` names a domain tag or a
/// `[parts.<name>]`; `at = [x, y]` narrows the condition to the one nucleus nearest that point
/// (among the nuclei of `on`, or all nuclei).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ConditionSpec {
    /// Prescribed components (mm, rad); θ applies only to kinematics that have it.
    Displacement {
        /// The part.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        on: Option<String>,
        /// The nucleus nearest this point (mm).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<Xy>,
        /// $u$ (mm).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        u: Option<f64>,
        /// $v$ (mm).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        v: Option<f64>,
        /// $\theta$ (rad).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        theta: Option<f64>,
    },
    /// The affine field $\mathbf u = \mathbf a + \mathbf B\mathbf x$ at the nuclei.
    Affine {
        /// The part.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        on: Option<String>,
        /// The nucleus nearest this point (mm).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<Xy>,
        /// $\mathbf a$ (mm); default 0.
        #[serde(default)]
        a: Xy,
        /// $\mathbf B$, row by row: $u = a_x + B_{00}x + B_{01}y$, $v = a_y + B_{10}x + B_{11}y$.
        #[serde(rename = "B")]
        b: [Xy; 2],
        /// Which components to prescribe; default both.
        #[serde(default = "both_components")]
        components: Vec<UvComponent>,
    },
    /// A radial displacement $\mathbf u = u_r(\mathbf x - \mathbf c)/|\mathbf x - \mathbf c|$.
    Radial {
        /// The part.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        on: Option<String>,
        /// The nucleus nearest this point (mm).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<Xy>,
        /// Centre $\mathbf c$ (mm).
        centre: Xy,
        /// $u_r$ (mm), positive outwards from the centre.
        u_r: f64,
    },
    /// A point force on the nucleus nearest `at`.
    Force {
        /// Restricts the search to this part.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        on: Option<String>,
        /// The point (mm).
        at: Xy,
        /// The force $(F_x, F_y)$ (N).
        f: Xy,
    },
    /// A uniform traction $\mathbf t$ (MPa) on the boundary edges of a part.
    Traction {
        /// The part.
        on: String,
        /// $(t_x, t_y)$ (MPa).
        t: Xy,
    },
    /// A uniform pressure $p$ (MPa) on the boundary edges of a part, along the inward normal
    /// (positive pushes into the body).
    Pressure {
        /// The part.
        on: String,
        /// $p$ (MPa).
        p: f64,
    },
}

impl ConditionSpec {
    /// `displacement`, `affine`, …
    pub fn kind(&self) -> &'static str {
        match self {
            ConditionSpec::Displacement { .. } => "displacement",
            ConditionSpec::Affine { .. } => "affine",
            ConditionSpec::Radial { .. } => "radial",
            ConditionSpec::Force { .. } => "force",
            ConditionSpec::Traction { .. } => "traction",
            ConditionSpec::Pressure { .. } => "pressure",
        }
    }

    /// The part it refers to, if any.
    pub fn on(&self) -> Option<&str> {
        match self {
            ConditionSpec::Displacement { on, .. }
            | ConditionSpec::Affine { on, .. }
            | ConditionSpec::Radial { on, .. }
            | ConditionSpec::Force { on, .. } => on.as_deref(),
            ConditionSpec::Traction { on, .. } | ConditionSpec::Pressure { on, .. } => Some(on),
        }
    }

    /// The point whose nearest nucleus it applies to, if any.
    pub fn at(&self) -> Option<Xy> {
        match self {
            ConditionSpec::Displacement { at, .. }
            | ConditionSpec::Affine { at, .. }
            | ConditionSpec::Radial { at, .. } => *at,
            ConditionSpec::Force { at, .. } => Some(*at),
            ConditionSpec::Traction { .. } | ConditionSpec::Pressure { .. } => None,
        }
    }
}

/// `[output]`: which files `rbsm run` writes (`summary.json` always).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// `cells.csv`; default true.
    #[serde(default = "yes")]
    pub cells: bool,
    /// `contact_points.csv` (one row per CP and kinematics); default true. An incremental
    /// analysis writes `<id>.cps.<step>.csv` per saved step instead.
    #[serde(default = "yes")]
    pub contact_points: bool,
    /// `triangles.csv`; default true.
    #[serde(default = "yes")]
    pub triangles: bool,
    /// `reactions.csv`; default true.
    #[serde(default = "yes")]
    pub reactions: bool,
    /// `<id>.cells.vtu` and `<id>.cps.vtu` per kinematics (`mesh.vtu` for `rbsm mesh`; an
    /// incremental analysis: `<id>.cells.<step>.vtu`, `<id>.cps.<step>.vtu` per saved step and
    /// the collection `<id>.pvd`); default false.
    #[serde(default)]
    pub vtu: bool,
    /// `mesh.svg` for `rbsm mesh`: the cells coloured by size; absent: false.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub svg: bool,
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            cells: true,
            contact_points: true,
            triangles: true,
            reactions: true,
            vtu: false,
            svg: false,
        }
    }
}

fn one() -> f64 {
    1.0
}
fn one_u64() -> u64 {
    1
}
fn yes() -> bool {
    true
}
fn two() -> f64 {
    2.0
}
fn ten() -> f64 {
    10.0
}
fn exponential() -> SofteningSpec {
    SofteningSpec::Exponential
}
fn default_max_steps() -> usize {
    10_000
}
fn default_save_every() -> usize {
    10
}
fn default_ids() -> Vec<String> {
    vec!["fe-rbsm".to_owned()]
}
fn both_components() -> Vec<UvComponent> {
    vec![UvComponent::U, UvComponent::V]
}

/// The most vertices an ellipse may have (the domain's validation is quadratic in them).
pub const MAX_ELLIPSE_VERTICES: usize = 20_000;

/// toml's message with its last line (what is wrong) in words where it speaks of Rust types:
/// an integer beyond 64 bits ("invalid type: integer `…` as i128", "integer number overflowed")
/// and a negative count ("invalid value: integer `-1`, expected u64").
/// A wrong type or value that toml can place only at its table's header (the tables with a
/// `kind`, whose keys serde reads after the tag): the message again, at the key's line and
/// naming it, where exactly one key of that table holds the value the message quotes.
fn the_key_of(text: &str, e: &toml::de::Error) -> Option<String> {
    let span = e.span()?;
    let header = text.get(span.clone())?.trim();
    let name = header.trim_start_matches('[').trim_end_matches(']').trim();
    if !header.starts_with('[') || name.is_empty() {
        return None;
    }
    let message = e.message().trim_end();
    let quoted = |v: &toml::Value| -> String {
        match v {
            toml::Value::Integer(i) => format!("integer `{i}`"),
            toml::Value::Float(f) => {
                let d = f.to_string();
                if d.contains(['.', 'e', 'i', 'N']) {
                    format!("floating point `{d}`")
                } else {
                    format!("floating point `{d}.0`")
                }
            }
            toml::Value::String(s) => format!("string \"{}\"", s.escape_debug()),
            toml::Value::Boolean(b) => format!("boolean `{b}`"),
            toml::Value::Array(_) => "sequence".to_owned(),
            _ => "map".to_owned(),
        }
    };
    // The header's table, or for an array of tables (whose error toml places at its first
    // header) every table of that array.
    let array = header.starts_with("[[");
    let mut inside = false;
    let mut found = None;
    for (k, line) in text.lines().enumerate() {
        let t = line.trim_start();
        if t.starts_with('[') {
            let this = t.split('#').next().unwrap_or("").trim();
            inside = if array {
                this == header
            } else {
                // The one table: where the span starts.
                let start = line.as_ptr() as usize - text.as_ptr() as usize;
                start + (line.len() - t.len()) == span.start
            };
            continue;
        }
        if !inside {
            continue;
        }
        let Ok(entry) = toml::from_str::<toml::Table>(line) else {
            continue;
        };
        let Some((key, value)) = entry.iter().next() else {
            continue;
        };
        let what = quoted(value);
        if [
            format!("invalid type: {what},"),
            format!("invalid value: {what},"),
        ]
        .iter()
        .any(|p| message.starts_with(p.as_str()))
        {
            if found.is_some() {
                return None;
            }
            found = Some((k + 1, key.clone()));
        }
    }
    let (line, key) = found?;
    Some(format!(
        "line {line}, `{key}` of {header}: {}",
        plain_toml_message(message)
    ))
}

fn plain_toml_message(message: &str) -> String {
    let (head, last) = message.rsplit_once('\n').unwrap_or(("", message));
    let beyond = "is beyond 64 bits: integers in a case file lie between -9223372036854775808 and 9223372036854775807 (a seed or a count between 0 and 18446744073709551615)";
    let last = &shorten_numbers(last);
    let plain = if let Some(rest) = last.strip_prefix("invalid type: integer `")
        && let Some((n, _)) = rest.split_once("` as i128")
    {
        format!("the integer `{n}` {beyond}")
    } else if last.trim() == "integer number overflowed" {
        format!("the integer {beyond}")
    } else if let Some(rest) = last.strip_prefix("invalid value: integer `")
        && let Some((n, want)) = rest.split_once("`, expected ")
        && matches!(want, "u64" | "usize" | "u32")
    {
        format!("the integer `{n}` must be 0 or more here (a seed or a count)")
    } else {
        last.to_owned()
    };
    if head.is_empty() {
        plain
    } else {
        format!("{head}\n{plain}")
    }
}

/// `text` with every number quoted in backticks and longer than 20 characters (toml quotes
/// -1e300 in full) in the shortest form ([`Num`]).
fn shorten_numbers(text: &str) -> String {
    let parts: Vec<&str> = text.split('`').collect();
    let mut out = String::with_capacity(text.len());
    for (k, p) in parts.iter().enumerate() {
        if k > 0 {
            out.push('`');
        }
        match p.parse::<f64>() {
            Ok(x) if k % 2 == 1 && p.len() > 20 => out.push_str(&Num(x).to_string()),
            _ => out.push_str(p),
        }
    }
    out
}

/// The bytes held while a points file is read, per byte of the file (the text and its fields).
pub const POINTS_BYTES_PER_BYTE: f64 = 6.0;

/// The default tolerance of geometric selectors, relative to $s$.
pub const SELECTOR_TOLERANCE: f64 = 1e-9;

impl Case {
    /// Parses a case file's text; `path` names it in messages.
    ///
    /// # Errors
    /// [`CliError::Syntax`] with toml's message: line, column and the offending text, for
    /// syntax errors, unknown keys, missing values and wrong types.
    pub fn from_toml(text: &str, path: &str) -> Result<Self, CliError> {
        toml::from_str(text).map_err(|e| CliError::Syntax {
            path: path.to_owned(),
            message: the_key_of(text, &e)
                .unwrap_or_else(|| plain_toml_message(e.to_string().trim_end())),
        })
    }

    /// Reads the points file of a `[tessellation] kind = "points"` case and the aggregates file
    /// of a `[mesostructure] kind = "file"` one (relative to `case_dir`); nothing for other
    /// kinds.
    ///
    /// # Errors
    /// [`CliError::ReadPoints`] if the file cannot be read; [`CliError::TooLarge`] if reading it
    /// would exceed the memory left; [`CliError::PointsFile`] naming the line
    /// for a file that is not CSV, has no `x_mm` or `y_mm` column, a value that is not a finite
    /// number, or no rows.
    pub fn read_points(&mut self, case_dir: &std::path::Path) -> Result<(), CliError> {
        if let Some(MesostructureSpec::File { file, rows }) = &mut self.mesostructure {
            *rows = crate::meso::read_aggregates(&case_dir.join(&*file))?;
        }
        let area = self.domain_area();
        let TessellationSpec::Points { file, rows } = &mut self.tessellation else {
            return Ok(());
        };
        let path = case_dir.join(&*file);
        let read_error = |source| CliError::ReadPoints {
            path: path.clone(),
            source,
        };
        // The file and its fields are held at once: about six times its size (a field is a
        // 24-byte string header and its own allocation). Refused before it is read if that
        // exceeds the memory left.
        let len = std::fs::metadata(&path).map_err(read_error)?.len() as f64;
        crate::memory::check_mb(
            format!(
                "the points file `{}` ({} MB)",
                path.display(),
                crate::num::g((len / 1048576.0).ceil())
            ),
            crate::memory::BASE_MB + POINTS_BYTES_PER_BYTE * len / 1048576.0,
            1,
            false,
            "split the nuclei into a coarser set",
        )?;
        let bytes = std::fs::read(&path).map_err(read_error)?;
        let bad = |line: u64, why: String| CliError::PointsFile {
            path: path.clone(),
            line,
            why,
        };
        // The header first: a file without one would otherwise be reported by the CSV reader as
        // rows of unequal length.
        let first = bytes
            .split(|&b| b == b'\n')
            .map(|l| String::from_utf8_lossy(l).trim().to_owned())
            .find(|l| !l.is_empty());
        let Some(first) = first else {
            return Err(bad(1, "the file is empty; want the header `x_mm,y_mm` (and optionally `boundary`) and one row per nucleus".into()));
        };
        let names: Vec<&str> = first
            .split(',')
            .map(|f| f.trim().trim_matches('"'))
            .collect();
        if !(names.contains(&"x_mm") && names.contains(&"y_mm")) {
            let shown: String = first.chars().take(80).collect();
            return Err(bad(
                1,
                format!(
                    "the first line `{shown}` has no `x_mm` and `y_mm` columns (mm): the file must start with the header `x_mm,y_mm` (and optionally `,boundary`), one nucleus per line after it"
                ),
            ));
        }
        let records = rbsm_io::read_records(file, &bytes).map_err(|e| match e {
            rbsm_io::IoError::Csv { line, why, .. } => bad(line, format!("not CSV: {why}")),
            other => bad(0, other.to_string()),
        })?;
        let Some(header) = records.first() else {
            return Err(bad(1, "the file is empty; want the header `x_mm,y_mm` (and optionally `boundary`) and one row per nucleus".into()));
        };
        let column = |name: &str| header.iter().position(|h| h.trim() == name);
        let (Some(cx), Some(cy)) = (column("x_mm"), column("y_mm")) else {
            return Err(bad(
                1,
                format!(
                    "the header `{}` has no `x_mm` and `y_mm` columns (mm); want `x_mm,y_mm` and optionally `boundary`",
                    header.join(",")
                ),
            ));
        };
        let cb = column("boundary");
        if records.len() < 2 {
            return Err(bad(1, "the file has a header but no nuclei".into()));
        }
        let mut points = Vec::with_capacity(records.len() - 1);
        let mut boundary = cb.map(|_| Vec::with_capacity(records.len() - 1));
        for (k, r) in records[1..].iter().enumerate() {
            let line = k as u64 + 2;
            let value = |c: usize| -> Result<f64, CliError> {
                let text = r[c].trim();
                match text.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(bad(
                        line,
                        format!("`{}` = `{text}` is not a finite number (mm)", header[c]),
                    )),
                }
            };
            points.push([value(cx)?, value(cy)?]);
            if let (Some(b), Some(c)) = (boundary.as_mut(), cb) {
                b.push(r[c].trim().to_owned());
            }
        }
        rows.s = (area / points.len() as f64).sqrt();
        rows.path = path;
        rows.points = points;
        rows.boundary = boundary;
        Ok(())
    }

    /// Checks `[mesostructure]`, `[[phases]]` and `[interface]` against the rest of the case and
    /// fills the mesostructure's defaults (gap and cover $0.8\,s$, Fuller's exponent 0.5).
    fn resolve_mesostructure(&mut self) -> Result<(), CliError> {
        let Some(m) = &mut self.mesostructure else {
            if !self.phases.is_empty() || self.interface.is_some() {
                return Err(CliError::invalid(
                    "[[phases]]",
                    "phases and [interface] need a [mesostructure] to say which cells are aggregate",
                ));
            }
            return Ok(());
        };
        let TessellationSpec::Random {
            s, grading, refine, ..
        } = &self.tessellation
        else {
            return Err(CliError::invalid(
                "[mesostructure]",
                "a mesostructure needs [tessellation] kind = \"random\" (its cells follow the outlines)",
            ));
        };
        if !refine.is_empty() || *grading == Some(GradingSpec::Auto) {
            return Err(CliError::invalid(
                "[mesostructure]",
                "a mesostructure's tessellation has one cell size: remove [[tessellation.refine]] and grading",
            ));
        }
        let s = *s;
        match m {
            MesostructureSpec::Random {
                grading,
                exponent,
                gap,
                cover,
                ..
            } => {
                if *grading == GradingCurveSpec::Fuller {
                    exponent.get_or_insert(0.5);
                }
                gap.get_or_insert(0.8 * s);
                cover.get_or_insert(0.8 * s);
            }
            MesostructureSpec::File { file, rows } => {
                if rows.is_empty() {
                    return Err(CliError::invalid(
                        "[mesostructure] file",
                        format!("the aggregates of `{file}` were not read (Case::read_points)"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The case with every default filled in, running `ids` (or the case's own list).
    ///
    /// # Errors
    /// [`CliError::Kinematics`] for an unknown id or parameter, a parameter out of range;
    /// [`CliError::Invalid`] for an empty or repeated id list, a non-positive or non-finite
    /// `s` or tolerance, an ellipse with fewer than 3 vertices, an arc without a centre, a
    /// `[material.damage]` without an incremental analysis, an `[analysis]` value out of range
    /// (`step`, `max_step`, `final`, `stop_load_fraction`, `max_steps`, `save_every`) or the
    /// points of an `opening` control missing (or given to another control), a `[mesostructure]`
    /// on another tessellation than an ungraded random one, `[[phases]]` without a mesostructure.
    pub fn resolved(&self, ids: Option<&[String]>) -> Result<Case, CliError> {
        let mut case = self.clone();
        if let Some(ids) = ids {
            case.kinematics.ids = ids.to_vec();
        }
        if case.kinematics.ids.is_empty() {
            return Err(CliError::invalid(
                "[kinematics] ids",
                "the list is empty; name at least one kinematics (see `rbsm list`)",
            ));
        }
        for (k, id) in case.kinematics.ids.iter().enumerate() {
            if case.kinematics.ids[..k].contains(id) {
                return Err(CliError::invalid(
                    "[kinematics] ids",
                    format!("`{id}` is listed twice"),
                ));
            }
            rbsm_kinematics::lookup(id).map_err(CliError::Kinematics)?;
        }
        for (id, params) in &case.kinematics.params {
            let entry = rbsm_kinematics::lookup(id).map_err(CliError::Kinematics)?;
            entry.build(params).map_err(CliError::Kinematics)?;
        }
        for id in case.kinematics.ids.clone() {
            let entry = rbsm_kinematics::lookup(&id).map_err(CliError::Kinematics)?;
            if entry.params.is_empty() {
                continue;
            }
            let params = case.kinematics.params.entry(id).or_default();
            for spec in entry.params {
                params.entry(spec.name.to_owned()).or_insert(spec.default);
            }
        }

        case.resolve_mesostructure()?;
        if let TessellationSpec::Points { file, rows } = &case.tessellation
            && rows.points.is_empty()
        {
            return Err(CliError::invalid(
                "[tessellation] file",
                format!("the points of `{file}` were not read (Case::read_points)"),
            ));
        }
        let s = case.tessellation.s();
        if !(s.is_finite() && s > 0.0) {
            return Err(CliError::invalid(
                "[tessellation] s",
                format!(
                    "the mean cell size s = {} mm must be finite and > 0",
                    Num(s)
                ),
            ));
        }
        if let TessellationSpec::Random { s, d_min, seed, .. } = &mut case.tessellation {
            *d_min = Some(
                NucleiParams {
                    d_min: *d_min,
                    ..NucleiParams::new(*s, *seed)
                }
                .d_min(),
            );
        }
        let tol_default = SELECTOR_TOLERANCE * s;
        let domain = case.domain.clone();
        for (name, part) in &mut case.parts {
            let what = format!("[parts.{name}]");
            match part {
                PartSpec::Line { tol, .. }
                | PartSpec::Segment { tol, .. }
                | PartSpec::Circle { tol, .. } => {
                    let t = tol.unwrap_or(tol_default);
                    if !(t.is_finite() && t >= 0.0) {
                        return Err(CliError::invalid(
                            what,
                            format!("tol = {} mm must be finite and >= 0", Num(t)),
                        ));
                    }
                    *tol = Some(t);
                }
                PartSpec::Arc { of, centre, .. } => {
                    if centre.is_none() {
                        *centre = Some(domain.circle_centre(of).ok_or_else(|| {
                            CliError::invalid(
                                what,
                                format!(
                                    "`{of}` is not a circle of the domain (`rim` of a disc or a circular `hole<k>`): give `centre = [x, y]`"
                                ),
                            )
                        })?);
                    }
                }
                PartSpec::Union { .. } => {}
            }
        }
        resolve_analysis(&mut case)?;
        for (k, hole) in case.domain.holes_mut().iter_mut().enumerate() {
            if let HoleSpec::Ellipse {
                semi_axes,
                vertices,
                ..
            } = hole
            {
                let [a, b] = *semi_axes;
                if !(a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0) {
                    return Err(CliError::invalid(
                        format!("[[domain.holes]] {k} (ellipse)"),
                        format!(
                            "semi_axes = {} mm must be finite and > 0",
                            crate::num::xy([a, b])
                        ),
                    ));
                }
                let n = vertices.unwrap_or_else(|| {
                    ((ellipse_perimeter(a, b) / s).round() as usize).clamp(8, MAX_ELLIPSE_VERTICES)
                });
                if !(3..=MAX_ELLIPSE_VERTICES).contains(&n) {
                    return Err(CliError::invalid(
                        format!("[[domain.holes]] {k} (ellipse)"),
                        format!(
                            "vertices = {n}: between 3 and {MAX_ELLIPSE_VERTICES} are supported (the default is the perimeter over s)"
                        ),
                    ));
                }
                *vertices = Some(n);
            }
        }
        Ok(case)
    }
}

/// Refuses the first of `keys` that is given (`true`) with `why(key)`, naming `[analysis] key`.
fn refuse_given(keys: &[(&str, bool)], why: impl Fn(&str) -> String) -> Result<(), CliError> {
    match keys.iter().find(|(_, given)| *given) {
        Some((key, _)) => Err(CliError::invalid(format!("[analysis] {key}"), why(key))),
        None => Ok(()),
    }
}

/// Checks `[material.damage]` against `[analysis]` and the numbers of an incremental analysis,
/// and fills its defaults (`max_step`, `stop_load_fraction`).
fn resolve_analysis(case: &mut Case) -> Result<(), CliError> {
    let damage = case.material.damage.is_some();
    let Some(a) = (match &mut case.analysis {
        AnalysisSpec::Incremental(a) => Some(a),
        AnalysisSpec::Linear {} => None,
    }) else {
        if damage {
            return Err(CliError::invalid(
                "[material.damage]",
                "a damage law needs an incremental analysis: add `[analysis]` with `kind = \"incremental\"` (or remove `[material.damage]` for a linear elastic solve)",
            ));
        }
        return Ok(());
    };
    let positive = |key: &str, value: f64, unit: &str| {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(CliError::invalid(
                format!("[analysis] {key}"),
                format!("{key} = {}{unit} must be finite and > 0", Num(value)),
            ))
        }
    };
    let unit = match a.control {
        ControlSpec::LoadFactor | ControlSpec::Sequential => "",
        ControlSpec::Opening => " mm",
        ControlSpec::Dissipation => " N·mm",
    };
    if a.control == ControlSpec::Sequential {
        refuse_given(
            &[
                ("step", a.step.is_some()),
                ("max_step", a.max_step.is_some()),
            ],
            |key| {
                format!(
                    "control = \"sequential\" has no steps (every event is one CP's next tooth); remove `{key}`"
                )
            },
        )?;
        for (key, value) in [
            ("teeth_damage", a.teeth_damage),
            ("teeth_stress", a.teeth_stress),
        ] {
            if value == Some(0) {
                return Err(CliError::invalid(
                    format!("[analysis] {key}"),
                    format!("{key} = 0: it must be at least 1"),
                ));
            }
        }
        for (key, value, least, strict) in [
            ("max_drop", a.max_drop, 1.0, true),
            ("delta", a.delta, 0.0, false),
            ("process_zone", a.process_zone, 1.0, false),
        ] {
            if let Some(v) = value
                && !(v.is_finite() && if strict { v > least } else { v >= least })
            {
                let bound = if strict { ">" } else { "≥" };
                return Err(CliError::invalid(
                    format!("[analysis] {key}"),
                    format!("{key} = {} must be finite and {bound} {least}", Num(v)),
                ));
            }
        }
        refuse_given(
            &[
                ("implex", a.implex.is_some()),
                ("local_control", a.local_control.is_some()),
            ],
            |key| {
                format!(
                    "`{key}` retries a Newton step; control = \"sequential\" has no iterations: remove `{key}`"
                )
            },
        )?;
        if !damage {
            return Err(CliError::invalid(
                "[analysis] control",
                "control = \"sequential\" needs a `[material.damage]` law: without one nothing ever damages (use \"load-factor\")",
            ));
        }
    } else {
        let control = a.control.name();
        refuse_given(
            &[
                ("teeth_damage", a.teeth_damage.is_some()),
                ("teeth_stress", a.teeth_stress.is_some()),
                ("max_drop", a.max_drop.is_some()),
                ("max_update", a.max_update.is_some()),
                ("delta", a.delta.is_some()),
                ("process_zone", a.process_zone.is_some()),
            ],
            |key| {
                format!(
                    "`{key}` belongs to control = \"sequential\"; control = \"{control}\" follows the law itself"
                )
            },
        )?;
        refuse_given(
            &[(
                "local_control",
                a.local_control.is_some() && a.control != ControlSpec::Dissipation,
            )],
            |key| {
                format!(
                    "`{key}` belongs to control = \"dissipation\", whose control stays monotonic through a step controlled by one CP; control = \"{control}\" cannot take it"
                )
            },
        )?;
        let Some(step) = a.step else {
            return Err(CliError::invalid(
                "[analysis] step",
                format!(
                    "control = \"{}\" needs `step`, the step of the controlled quantity",
                    a.control.name()
                ),
            ));
        };
        positive("step", step, unit)?;
        let max_step = a.max_step.unwrap_or(step);
        positive("max_step", max_step, unit)?;
        if max_step < step {
            return Err(CliError::invalid(
                "[analysis] max_step",
                format!(
                    "max_step = {}{unit} is below step = {}{unit}; it must be at least the step",
                    Num(max_step),
                    Num(step)
                ),
            ));
        }
        a.max_step = Some(max_step);
    }
    if let Some(f) = a.final_value {
        positive("final", f, unit)?;
    }
    if let Some(f) = a.stop_load_fraction
        && !(f.is_finite() && f > 0.0 && f < 1.0)
    {
        return Err(CliError::invalid(
            "[analysis] stop_load_fraction",
            format!("stop_load_fraction = {} must be in (0, 1)", Num(f)),
        ));
    }
    if a.final_value.is_none() && a.stop_load_fraction.is_none() {
        a.stop_load_fraction = Some(DEFAULT_STOP_LOAD_FRACTION);
    }
    for (key, value) in [("max_steps", a.max_steps), ("save_every", a.save_every)] {
        if value == 0 {
            return Err(CliError::invalid(
                format!("[analysis] {key}"),
                format!("{key} = 0: it must be at least 1"),
            ));
        }
    }
    if a.control == ControlSpec::Dissipation && !damage {
        return Err(CliError::invalid(
            "[analysis] control",
            "control = \"dissipation\" needs a `[material.damage]` law: an elastic run dissipates nothing (use \"load-factor\")",
        ));
    }
    match a.control {
        ControlSpec::Opening => {
            for (key, given) in [
                ("a", a.a.is_some()),
                ("b", a.b.is_some()),
                ("component", a.component.is_some()),
            ] {
                if !given {
                    return Err(CliError::invalid(
                        format!("[analysis] {key}"),
                        format!(
                            "control = \"opening\" needs `a = [x, y]`, `b = [x, y]` (the nuclei nearest them) and `component = \"u\"` or `\"v\"`; `{key}` is missing"
                        ),
                    ));
                }
            }
            let (pa, pb) = (a.a.unwrap_or_default(), a.b.unwrap_or_default());
            for (key, p) in [("a", pa), ("b", pb)] {
                if !(p[0].is_finite() && p[1].is_finite()) {
                    return Err(CliError::invalid(
                        format!("[analysis] {key}"),
                        format!("{} is not a finite point", crate::num::xy(p)),
                    ));
                }
            }
        }
        ControlSpec::LoadFactor | ControlSpec::Dissipation | ControlSpec::Sequential => {
            let control = a.control.name();
            refuse_given(
                &[
                    ("a", a.a.is_some()),
                    ("b", a.b.is_some()),
                    ("component", a.component.is_some()),
                ],
                |key| {
                    format!(
                        "`{key}` belongs to control = \"opening\"; control = \"{control}\" takes no points"
                    )
                },
            )?;
        }
    }
    Ok(())
}

/// The default `stop_load_fraction` of an incremental analysis without `final`.
pub const DEFAULT_STOP_LOAD_FRACTION: f64 = 0.01;

impl Case {
    /// The expected number of cells before any nucleus is placed: the area of the domain as
    /// written (holes subtracted, an ellipse as an ellipse) over $s^2$; for the lattice, its node
    /// count over the bounding box.
    pub fn estimated_cells(&self) -> f64 {
        let area = self.domain_area();
        match &self.tessellation {
            TessellationSpec::Random { s, .. } => area / (s * s),
            TessellationSpec::Lattice { s } => {
                let (lo, hi) = self.domain_box();
                ((hi[0] - lo[0]).abs() / s + 1.0) * ((hi[1] - lo[1]).abs() / s + 1.0)
            }
            TessellationSpec::Points { rows, .. } => rows.points.len() as f64,
        }
    }

    /// The domain's box as written: `(min, max)`.
    fn domain_box(&self) -> (Xy, Xy) {
        match &self.domain {
            DomainSpec::Rectangle { min, max, .. } => (*min, *max),
            DomainSpec::Disc { centre, radius, .. } => (
                [centre[0] - radius, centre[1] - radius],
                [centre[0] + radius, centre[1] + radius],
            ),
            DomainSpec::Polygon { vertices, .. } => {
                let fold = |f: fn(f64, f64) -> f64, init: f64, k: usize| {
                    vertices.iter().map(|v| v[k]).fold(init, f)
                };
                (
                    [fold(f64::min, f64::MAX, 0), fold(f64::min, f64::MAX, 1)],
                    [fold(f64::max, f64::MIN, 0), fold(f64::max, f64::MIN, 1)],
                )
            }
        }
    }

    /// The area of the domain as written (holes subtracted, an ellipse as an ellipse), mm².
    pub fn domain_area(&self) -> f64 {
        let shoelace = |v: &[Xy]| {
            let n = v.len();
            (0..n)
                .map(|k| {
                    let (p, q) = (v[k], v[(k + 1) % n]);
                    p[0] * q[1] - q[0] * p[1]
                })
                .sum::<f64>()
                .abs()
                * 0.5
        };
        let outer = match &self.domain {
            DomainSpec::Rectangle { min, max, .. } => (max[0] - min[0]) * (max[1] - min[1]),
            DomainSpec::Disc { radius, .. } => PI * radius * radius,
            DomainSpec::Polygon { vertices, .. } => shoelace(vertices),
        };
        let holes: f64 = self
            .domain
            .holes()
            .iter()
            .map(|h| match h {
                HoleSpec::Circle { radius, .. } => PI * radius * radius,
                HoleSpec::Polygon { vertices } => shoelace(vertices),
                HoleSpec::Ellipse { semi_axes, .. } => PI * semi_axes[0] * semi_axes[1],
            })
            .sum();
        (outer - holes).abs()
    }
}

/// The perimeter of an ellipse of semi-axes $a$, $b$ (Ramanujan's second approximation,
/// relative error below $10^{-9}$ for $b/a > 0.1$ and $4\times10^{-5}$ at worst).
pub fn ellipse_perimeter(a: f64, b: f64) -> f64 {
    let h = ((a - b) / (a + b)).powi(2);
    PI * (a + b) * (1.0 + 3.0 * h / (10.0 + (4.0 - 3.0 * h).sqrt()))
}

/// `n` points on the ellipse of centre `centre`, semi-axes `(a, b)` rotated by `angle` (rad),
/// equally spaced in arc length (to about $10^{-6}$ of the spacing), counter-clockwise from the
/// end of the first semi-axis.
pub fn ellipse_vertices(centre: Xy, semi_axes: Xy, angle: f64, n: usize) -> Vec<Xy> {
    let [a, b] = semi_axes;
    let at = |t: f64| (a * t.cos(), b * t.sin());
    // Arc length on a fine parameter grid, then inverted by linear interpolation. The grid is
    // walked twice (its length, then the vertices) rather than stored: up to 2^22 points.
    let m = (256 * n.max(1)).min(1 << 22);
    let point = |k: usize| at(2.0 * PI * k as f64 / m as f64);
    let chord = |p: (f64, f64), q: (f64, f64)| ((q.0 - p.0).powi(2) + (q.1 - p.1).powi(2)).sqrt();
    let mut total = 0.0;
    let mut prev = at(0.0);
    for k in 1..=m {
        let p = point(k);
        total += chord(prev, p);
        prev = p;
    }
    let (sa, ca) = angle.sin_cos();
    // The segment j of the grid, from cum[j] to cum[j + 1].
    let (mut j, mut cum_j) = (0usize, 0.0f64);
    let mut p_j1 = point(1);
    let mut cum_j1 = chord(at(0.0), p_j1);
    (0..n)
        .map(|k| {
            let target = total * k as f64 / n as f64;
            while j + 1 < m && cum_j1 < target {
                j += 1;
                cum_j = cum_j1;
                let p = point(j + 1);
                cum_j1 += chord(p_j1, p);
                p_j1 = p;
            }
            let span = cum_j1 - cum_j;
            let f = if span > 0.0 {
                ((target - cum_j) / span).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let t = 2.0 * PI * (j as f64 + f) / m as f64;
            let (x, y) = at(t);
            [centre[0] + ca * x - sa * y, centre[1] + sa * x + ca * y]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
[material]
E = 30000
nu = 0.2
hypothesis = "plane-stress"

[domain]
kind = "rectangle"
min = [0, 0]
max = [10, 10]

[tessellation]
kind = "random"
s = 2.0
"#;

    #[test]
    fn defaults_are_filled_and_the_resolved_case_reads_back() {
        let case = Case::from_toml(MINIMAL, "t.toml").unwrap();
        assert_eq!(case.material.thickness, 1.0);
        assert_eq!(case.kinematics.ids, ["fe-rbsm"]);
        let r = case.resolved(Some(&["rbsm".to_owned()])).unwrap();
        assert_eq!(
            r.tessellation,
            TessellationSpec::Random {
                s: 2.0,
                d_min: Some(1.6),
                seed: 1,
                boundary_margin: None,
                grading: None,
                refine: Vec::new(),
            }
        );
        assert_eq!(r.kinematics.params["rbsm"]["kth_factor"], 1.0);
        let json = serde_json::to_string(&r).unwrap();
        let back: Case = serde_json::from_str(&json).unwrap();
        assert_eq!(back, r);
    }

    #[test]
    fn incremental_defaults_are_filled_and_a_linear_analysis_is_not_recorded() {
        let inc = format!(
            "{MINIMAL}\n[material.damage]\nlaw = \"lattice-damage\"\nf_t = 3.0\nG_F = 0.1\n\n[analysis]\nkind = \"incremental\"\ncontrol = \"load-factor\"\nstep = 0.01\nload = \"top\"\nload_component = \"v\"\n"
        );
        let case = Case::from_toml(&inc, "t.toml").unwrap();
        let d = case.material.damage.as_ref().unwrap();
        assert_eq!(
            (d.coh, d.ec, d.softening),
            (2.0, 10.0, SofteningSpec::Exponential)
        );
        let r = case.resolved(None).unwrap();
        let a = r.analysis.incremental().unwrap();
        assert_eq!(a.max_step, Some(0.01));
        assert_eq!(a.stop_load_fraction, Some(DEFAULT_STOP_LOAD_FRACTION));
        assert_eq!((a.max_steps, a.save_every), (10_000, 10));
        let json = serde_json::to_string(&r).unwrap();
        assert!(json.contains("\"final\"") == a.final_value.is_some());
        let back: Case = serde_json::from_str(&json).unwrap();
        assert_eq!(back, r);
        // A linear case records no `analysis`.
        let lin = Case::from_toml(MINIMAL, "t.toml").unwrap();
        assert!(lin.analysis.is_linear());
        assert!(!serde_json::to_string(&lin).unwrap().contains("analysis"));
        let explicit = Case::from_toml(
            &format!("{MINIMAL}\n[analysis]\nkind = \"linear\"\n"),
            "t.toml",
        )
        .unwrap();
        assert_eq!(explicit, lin);
        // Keys of the incremental analysis are unknown to a linear one.
        let e = Case::from_toml(
            &format!("{MINIMAL}\n[analysis]\nkind = \"linear\"\nstep = 0.1\n"),
            "t.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("unknown field `step`"), "{e}");
    }

    #[test]
    fn unknown_keys_and_missing_values_name_line_and_column() {
        let e = Case::from_toml(
            &MINIMAL.replace("nu = 0.2", "nu = 0.2\nrho = 2.4"),
            "t.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("rho") && e.contains("line 5"), "{e}");
        let e = Case::from_toml(&MINIMAL.replace("nu = 0.2\n", ""), "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("nu"), "{e}");
    }

    #[test]
    fn ellipse_vertices_are_on_the_ellipse_and_evenly_spaced() {
        let v = ellipse_vertices([1.0, -2.0], [6.0, 2.0], 0.5, 40);
        assert_eq!(v.len(), 40);
        let (s, c) = 0.5f64.sin_cos();
        for p in &v {
            let (dx, dy) = (p[0] - 1.0, p[1] + 2.0);
            let (x, y) = (c * dx + s * dy, -s * dx + c * dy);
            assert!(((x / 6.0).powi(2) + (y / 2.0).powi(2) - 1.0).abs() < 1e-12);
        }
        let d: Vec<f64> = (0..40)
            .map(|k| {
                let (p, q) = (v[k], v[(k + 1) % 40]);
                ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
            })
            .collect();
        let (lo, hi) = d
            .iter()
            .fold((f64::MAX, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
        // Equal arcs: the chords differ only by the curvature (about 4 % here).
        assert!(hi / lo < 1.06, "chords {lo}..{hi}");
        let chords: f64 = d.iter().sum();
        let p = ellipse_perimeter(6.0, 2.0);
        assert!(chords < p && chords > 0.99 * p, "{chords} vs {p}");
        assert!((ellipse_perimeter(3.0, 3.0) - 6.0 * PI).abs() < 1e-12);
    }
}
