//! The three studies and their CSV files (`results/fracture/`, and the quick variant that CI
//! checks, `results/fracture-quick/`).
//!
//! | file | rows |
//! |---|---|
//! | `brazilian.csv` | one per kinematics and seed: $P_{\max}$, $f_{sp}$, $f_{sp}/f_t$, the first crack, the central share of $D$ |
//! | `brazilian_steps.csv` | the load–opening curves (at most about 400 events per run, the peak and the last always) |
//! | `brazilian_cracks.csv` | the CPs with $\omega > 0.5$ at the end, per kinematics and seed |
//! | `beam.csv` | one per kinematics, depth and seed: $P_{\max}$, $\sigma_N$, the work of fracture |
//! | `beam_steps.csv`, `beam_cracks.csv` | the load–CMOD curves, the cracked CPs |
//! | `beam_size_effect.csv` | per kinematics and depth: $\sigma_N$ mean ± std over the seeds, the fitted law and its $B$, $D_0$, residual |
//! | `tension.csv` | one per kinematics, cell size and seed |
//! | `tension_objectivity.csv` | per kinematics and cell size: mean ± std over the seeds |
//! | `tension_steps.csv`, `tension_cracks.csv` | the load–displacement curves, the cracked CPs |
//! | `lpanel.csv` | one per kinematics and seed: $P_{\max}$, the displacement at the peak, the peak's error against the experiment, the crack path's deviation from the experimental one |
//! | `lpanel_steps.csv`, `lpanel_cracks.csv` | the load–displacement curves, the cracked CPs |
//! | `lpanel_experiment_curve.csv`, `lpanel_experiment_path.csv` | the experiment's curve and crack path (`data/experiments/`) |
//! | `mixed.csv` | one per kinematics and seed: Nooru-Mohamed's specimen under path 4b, the held shear, $P_{\max}$, the displacement at the peak, each crack's energy-weighted mean angle and end point |
//! | `mixed_steps.csv`, `mixed_cracks.csv` | the tension load–displacement curves, the cracked CPs |
//! | `meso.csv` | one per kinematics, mesostructure (`aggregates` or its `homogeneous` model) and seed: $P_{\max}$, $\sigma_N$, the work of fracture, the crack's tortuosity, the interface shares ([`crate::meso`]) |
//! | `meso_steps.csv`, `meso_cracks.csv` | the load–CMOD curves, the cracked CPs |
//! | `meso_aggregates.csv` | the aggregates of each seed (centre, diameter), for the figure |
//! | `splitting.csv` | one per kinematics and seed: the disc under ASTM C496's strips with the frictional law ([`crate::splitting`]): $P_{\max}$, $f_{sp}$, $f_{sp}/f_t$, the coverage of the loaded diameter, whether the crack crosses the centre |
//! | `splitting_steps.csv`, `splitting_cracks.csv` | the load–opening curves, the cracked CPs |
//! | `summary.csv` | one row per number the book quotes (docs/src/cracking/): `study, model, quantity, value` |
//!
//! Every file has the `model`, `seed` (or `n_seeds`), `s_mm` and `n_cells` columns of the
//! elastic artefacts. Wall times are not written (they are not reproducible); the binary prints
//! them.

use rayon::prelude::*;
use rbsm_cracking::sequential::SequentialOptions;
use rbsm_io::{CsvTable, Field, IoError};
use rbsm_statistics::Summary;

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::Specimen;
use crate::beam::{NotchedBeam, fit_size_effect};
use crate::brazilian::BrazilianDisc;
use crate::cache::{RunCache, SPECIMEN_SOURCES};
use crate::lpanel::{self, LPanel};
use crate::meso::{MesoBeam, MesoParams};
use crate::nooru_mohamed::{self, NooruMohamed};
use crate::splitting;
use crate::strip::NotchedStrip;
use crate::{BenchmarkError, CRACKING_KINEMATICS, FractureRun, Material, run_laws, xy};

mod meso_rows;

/// Which variant of the studies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// The sizes (hours on two cores).
    Full,
    /// Small meshes of the same specimens, for CI (minutes).
    Quick,
}

impl Scale {
    /// The folder under `results/`.
    pub fn folder(self) -> &'static str {
        match self {
            Scale::Full => "fracture",
            Scale::Quick => "fracture-quick",
        }
    }
}

/// The specimens, sizes and seeds of a run of the studies.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The variant.
    pub scale: Scale,
    /// The disc: diameter, cell size, seeds, arc half-angle (degrees).
    pub disc: Option<(f64, f64, Vec<u64>, f64)>,
    /// The depth of the disc's bearing zones over its diameter (default 0.1;
    /// [`BrazilianDisc::with_bearing`]).
    pub bearing: f64,
    /// The beams: depth, cell size, seeds.
    pub beams: Vec<(f64, f64, Vec<u64>)>,
    /// The radius of the beams' bearing zones at the supports (mm; 4 in both variants, two
    /// cells at the s = 2 mm; 0 for the bare point supports, which fail first at
    /// D = 200 mm; [`NotchedBeam::with_bearing`]).
    pub beam_bearing: f64,
    /// The strips: cell size, seeds.
    pub strips: Vec<(f64, Vec<u64>)>,
    /// Winkler's L-shaped panel: the cell size in its band across the leg, seeds
    /// ([`LPanel`]).
    pub lpanel: Option<(f64, Vec<u64>)>,
    /// Nooru-Mohamed's double-edge-notched specimen under load path 4b (the `mixed` study):
    /// the cell size, seeds ([`NooruMohamed`], [`MIXED_SHEAR`]).
    pub mixed: Option<(f64, Vec<u64>)>,
    /// The notched beam with aggregates ([`MesoBeam`]), each seed with its homogeneous model:
    /// depth, cell size, seeds, the mesostructure ([`MESO_KINEMATICS`] only).
    pub meso: Option<(f64, f64, Vec<u64>, MesoParams)>,
    /// The splitting disc ([`crate::splitting`]): cell size, seeds.
    pub splitting: Option<(f64, Vec<u64>)>,
    /// The kinematics.
    pub kinematics: Vec<String>,
    /// Runs left out.
    pub skip: Vec<Runs>,
    /// Runs stopped after at most this many events (their `stop` column then reads
    /// `max_steps` unless the stopping rule came first).
    pub caps: Vec<(Runs, usize)>,
    /// The sequentially linear analysis (the stopping rule is the studies').
    pub options: SequentialOptions,
}

impl Plan {
    /// The studies (about seven and a half hours on two cores): the disc at D = 100 mm,
    /// s = 1 mm, seeds 1–3, bearing zones 0.1 D deep; the beams at s = 2 mm, D = 50 and 100 mm
    /// (seeds 1–3) and 200 mm (seed 1; `fe-rbsm` stopped after 20 000 events: its load wanders,
    /// negative at some events, and had not stayed below 5 % of its peak after 40 minutes),
    /// bearing zones of 4 mm at the supports; the strip at s = 2, 1 and 0.5 mm, seeds 1–3 (the
    /// s = 0.5 mm strips 56–111 minutes each on one thread, so each was made as a part,
    /// `fracture --only tension --strip-sizes 0.5 --seeds N --kinematics ID --out DIR`, and
    /// joined the variant by `fracture --assemble results/fracture,DIR`); the crack-band
    /// variants ([`CRACK_BAND_KINEMATICS`]): `fe-rbsm-cb` on the strips at s = 2 mm, seeds 1
    /// and 2, on the disc and on the beams, `fe-rbsm-iso` nowhere; `fe-rbsm-hybrid-tri` on the strips of
    /// [`HYBRID_FULL`] (s = 2 and 1 mm, seeds 1–3), the disc and the beams;
    /// the L-panel at s = 4 mm in its band, seeds 1–3,
    /// without `fe-rbsm-iso` (more than 5 minutes a panel already at s = 5 mm); Nooru-Mohamed's specimen (`mixed`) at
    /// s = 5 mm, seeds 1–3, `spring-network`, `rbsm` and `fe-rbsm`, the crack-band variants
    /// skipped; the notched beam with
    /// aggregates at D = 50 mm and s = 2 mm ([`MESO_FULL`]; not the 100 mm, whose curves
    /// take more than 3 minutes each on the shared machine), seeds 1–5, with
    /// [`MESO_KINEMATICS`], each beside its homogeneous model (9–63 s a curve, each as a part
    /// joined by `--assemble`); the splitting disc ([`crate::splitting`]) at s = 2 mm, seeds
    /// 1–3, without the crack-band variants.
    pub fn full() -> Self {
        Self {
            scale: Scale::Full,
            disc: Some((100.0, 1.0, vec![1, 2, 3], 5.0)),
            bearing: 0.1,
            beam_bearing: 4.0,
            beams: vec![
                (50.0, 2.0, vec![1, 2, 3]),
                (100.0, 2.0, vec![1, 2, 3]),
                (200.0, 2.0, vec![1]),
            ],
            strips: vec![
                (2.0, vec![1, 2, 3]),
                (1.0, vec![1, 2, 3]),
                (0.5, vec![1, 2, 3]),
            ],
            lpanel: Some((LPANEL_S_FULL, vec![1, 2, 3])),
            splitting: Some((SPLITTING_S_FULL, vec![1, 2, 3])),
            mixed: Some((MIXED_S_FULL, vec![1, 2, 3])),
            meso: Some((
                MESO_FULL.0,
                MESO_FULL.1,
                MESO_FULL.2.to_vec(),
                MesoParams::study(MESO_FULL.1),
            )),
            kinematics: CRACKING_KINEMATICS
                .iter()
                .filter(|m| !crate::OPT_IN_KINEMATICS.contains(m) || **m == HYBRID_FULL.0)
                .map(|s| s.to_string())
                .collect(),
            skip: CRACK_BAND_KINEMATICS
                .iter()
                .flat_map(|m| {
                    [
                        Runs::every_seed("tension", m, 1.0),
                        Runs::every_seed("tension", m, 0.5),
                        Runs::every_seed("splitting", m, splitting::DIAMETER),
                    ]
                })
                .chain([
                    Runs::every_seed("tension", "fe-rbsm-cb", 2.0).seed(3),
                    Runs::every_seed("tension", "fe-rbsm-iso", 2.0),
                    Runs::every_seed("brazilian", "fe-rbsm-iso", 100.0),
                    Runs::every_seed("beam", "fe-rbsm-iso", 50.0),
                    Runs::every_seed("beam", "fe-rbsm-iso", 100.0),
                    Runs::every_seed("beam", "fe-rbsm-iso", 200.0),
                    // More than 5 minutes a panel already at s = 5 mm.
                    Runs::every_seed("lpanel", "fe-rbsm-iso", LPANEL_S_FULL),
                ])
                .chain(mixed_skips(MIXED_S_FULL))
                .chain(meso_skips(MESO_FULL.0))
                .chain(hybrid_full_skips())
                .collect(),
            caps: vec![(Runs::every_seed("beam", "fe-rbsm", 200.0), 20_000)],
            options: SequentialOptions::default(),
        }
    }

    /// The quick variant: the disc at D = 100 mm, s = 5 mm, seeds 1–3; the beams at s = 5 mm,
    /// D = 40, 80 and 160 mm, seed 1 (the same 4 mm bearing zones; `fe-rbsm-iso` at D = 40 and
    /// 80 mm only); the strip at s = 5 and
    /// 4 mm, seeds 1–2, without `fe-rbsm-iso` (whose strips take 21 000–35 000 events each);
    /// the L-panel at s = 10 mm in its band (482 cells), seeds 1–3, without `fe-rbsm-iso`;
    /// `mixed` at s = 10 mm (398 cells), seed 1, without the crack-band variants; the notched
    /// beam with aggregates at D = 40 mm (2 035 cells), seed 1, `spring-network` and `rbsm`,
    /// each beside its homogeneous model ([`MESO_QUICK`]); the splitting disc at s = 5 mm,
    /// seeds 1–3, without the crack-band variants.
    pub fn quick() -> Self {
        Self {
            scale: Scale::Quick,
            disc: Some((100.0, 5.0, vec![1, 2, 3], 5.0)),
            beams: vec![
                (40.0, 5.0, vec![1]),
                (80.0, 5.0, vec![1]),
                (160.0, 5.0, vec![1]),
            ],
            strips: vec![(5.0, vec![1, 2]), (4.0, vec![1, 2])],
            lpanel: Some((LPANEL_S_QUICK, vec![1, 2, 3])),
            mixed: Some((MIXED_S_QUICK, vec![1])),
            meso: Some((
                MESO_QUICK.0,
                MESO_QUICK.1,
                MESO_QUICK.2.to_vec(),
                MesoParams::study(MESO_QUICK.1),
            )),
            splitting: Some((SPLITTING_S_QUICK, vec![1, 2, 3])),
            // 21 000–35 000 events a strip, most of the variant's time: CI checks this variant.
            skip: vec![
                Runs::every_seed("tension", "fe-rbsm-iso", 5.0),
                Runs::every_seed("tension", "fe-rbsm-iso", 4.0),
                // 16 603 events on 4 156 cells, about 140 s: the variant's longest run, which
                // alone set the wall time of the check CI runs.
                Runs::every_seed("beam", "fe-rbsm-iso", 160.0),
                // 12 000–19 000 events a panel, 24–37 s each: over the quick L-panel's budget.
                Runs::every_seed("lpanel", "fe-rbsm-iso", LPANEL_S_QUICK),
                // The crack-band variants are `fe-rbsm`'s regularisations of its tension
                // softening; the splitting disc asks what the frictional law does per kinematics.
                Runs::every_seed("splitting", "fe-rbsm-cb", splitting::DIAMETER),
                Runs::every_seed("splitting", "fe-rbsm-iso", splitting::DIAMETER),
            ]
            .into_iter()
            .chain(mixed_skips(MIXED_S_QUICK))
            .chain(meso_skips(MESO_QUICK.0))
            .chain(
                MESO_QUICK_LEFT_OUT
                    .iter()
                    .map(|m| Runs::every_seed("meso", m, MESO_QUICK.0)),
            )
            .collect(),
            caps: Vec::new(),
            // Not the full variant's hybrid.
            kinematics: CRACKING_KINEMATICS
                .iter()
                .filter(|m| !crate::OPT_IN_KINEMATICS.contains(m))
                .map(|s| s.to_string())
                .collect(),
            ..Self::full()
        }
    }

    /// Keeps only the named studies (`brazilian`, `beam`, `tension`, `lpanel`, `mixed`, `meso`,
    /// `splitting`).
    ///
    /// # Errors
    /// [`BenchmarkError::Study`] naming an unknown study.
    pub fn only(mut self, studies: &[&str]) -> Result<Self, BenchmarkError> {
        for s in studies {
            if !STUDIES.contains(s) {
                return Err(BenchmarkError::Study((*s).to_string()));
            }
        }
        if !studies.contains(&"brazilian") {
            self.disc = None;
        }
        if !studies.contains(&"beam") {
            self.beams.clear();
        }
        if !studies.contains(&"tension") {
            self.strips.clear();
        }
        if !studies.contains(&"lpanel") {
            self.lpanel = None;
        }
        if !studies.contains(&"mixed") {
            self.mixed = None;
        }
        if !studies.contains(&"meso") {
            self.meso = None;
        }
        if !studies.contains(&"splitting") {
            self.splitting = None;
        }
        Ok(self)
    }
}

impl Plan {
    /// Keeps only the runs of these seeds.
    pub fn seeds(mut self, seeds: &[u64]) -> Self {
        let keep = |v: &mut Vec<u64>| v.retain(|s| seeds.contains(s));
        if let Some(d) = self.disc.as_mut() {
            keep(&mut d.2);
        }
        self.beams.iter_mut().for_each(|b| keep(&mut b.2));
        self.strips.iter_mut().for_each(|b| keep(&mut b.1));
        if let Some(p) = self.lpanel.as_mut() {
            keep(&mut p.1);
        }
        if let Some(p) = self.mixed.as_mut() {
            keep(&mut p.1);
        }
        if let Some(m) = self.meso.as_mut() {
            keep(&mut m.2);
        }
        if let Some(p) = self.splitting.as_mut() {
            keep(&mut p.1);
        }
        self
    }

    /// The strips at these cell sizes (mm), with the seeds of the plan's first strip size and
    /// every kinematics (the plan's strips left out, [`Plan::skip`], are asked for again).
    pub fn strip_sizes(mut self, sizes: &[f64]) -> Self {
        let seeds = self
            .strips
            .first()
            .map_or_else(|| vec![1, 2, 3], |s| s.1.clone());
        self.strips = sizes.iter().map(|&s| (s, seeds.clone())).collect();
        self.skip.retain(|r| r.study != "tension");
        self
    }

    /// Keeps only the beams of these depths (mm). In the quick variant the beams it leaves out
    /// at these depths ([`Plan::skip`]: `fe-rbsm-iso` at D = 160 mm) are asked for again.
    pub fn depths(mut self, depths: &[f64]) -> Self {
        self.beams.retain(|b| depths.contains(&b.0));
        if self.scale == Scale::Quick {
            self.skip
                .retain(|r| r.study != "beam" || !depths.contains(&r.size));
        }
        self
    }
}

/// Runs of a plan named by their study, kinematics and size (a beam's depth, a disc's
/// diameter, a strip's cell size), of every seed or of one ([`Plan::skip`], [`Plan::caps`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Runs {
    /// The study (`brazilian`, `beam`, `tension`).
    pub study: String,
    /// The kinematics.
    pub model: String,
    /// The size.
    pub size: f64,
    /// The seed, `None` for every seed.
    pub seed: Option<u64>,
}

impl Runs {
    /// The runs of every seed.
    pub fn every_seed(study: &str, model: &str, size: f64) -> Self {
        Self {
            study: study.into(),
            model: model.into(),
            size,
            seed: None,
        }
    }

    /// Only the run of this seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = Some(seed);
        self
    }

    /// Whether these runs hold the run of `j` with kinematics `m`.
    fn hold(&self, j: Job, m: &str) -> bool {
        self.study == j.study()
            && self.model == m
            && self.size == j.size().unwrap_or(j.s())
            && self.seed.is_none_or(|s| s == j.seed())
    }
}

/// The crack-band variants of the FE-RBSM: in the quick variant everywhere but
/// `fe-rbsm-iso`'s strips; in the full variant only `fe-rbsm-cb`, on the strips at s = 2 mm,
/// seeds 1 and 2, on the disc and on the beams, the other runs left out ([`Plan::skip`];
/// `--strip-sizes` asks for the strips again).
pub const CRACK_BAND_KINEMATICS: [&str; 2] = ["fe-rbsm-cb", "fe-rbsm-iso"];

/// The hybrid the full variant runs, and its strips: `fe-rbsm-hybrid-tri` on the strips at
/// these cell sizes (mm) and seeds, on the disc and on the beams; its other strips, L-panels,
/// `mixed` and splitting discs left out ([`Plan::skip`]; `--strip-sizes` and `--kinematics`
/// ask for the strips). The quick variant runs no hybrid.
pub const HYBRID_FULL: (&str, [(f64, &[u64]); 2]) =
    ("fe-rbsm-hybrid-tri", [(2.0, &[1, 2, 3]), (1.0, &[1, 2, 3])]);

/// The full variant's runs of [`HYBRID_FULL`]'s kinematics left out: all but its strips, discs
/// and beams.
fn hybrid_full_skips() -> impl Iterator<Item = Runs> {
    let m = HYBRID_FULL.0;
    // The full variant's strips: s = 2, 1 and 0.5 mm, seeds 1–3.
    let strips = [2.0, 1.0, 0.5].into_iter().flat_map(move |s| {
        let kept = HYBRID_FULL
            .1
            .iter()
            .find(|k| k.0 == s)
            .map_or(&[][..], |k| k.1);
        [1, 2, 3]
            .into_iter()
            .filter(move |n| !kept.contains(n))
            .map(move |n| Runs::every_seed("tension", m, s).seed(n))
    });
    [
        Runs::every_seed("lpanel", m, LPANEL_S_FULL),
        Runs::every_seed("mixed", m, MIXED_S_FULL),
        Runs::every_seed("splitting", m, splitting::DIAMETER),
    ]
    .into_iter()
    .chain(strips)
}

/// The studies, by name.
pub const STUDIES: [&str; 7] = [
    "brazilian",
    "beam",
    "tension",
    "lpanel",
    "mixed",
    "meso",
    "splitting",
];

/// The kinematics of the mesostructure study (the others of the plan are left out of it,
/// [`Plan::skip`]); `fe-rbsm` with aggregates of the mortar's stiffness
/// ([`crate::meso::STIFFNESS_CONTRAST`]).
pub const MESO_KINEMATICS: [&str; 3] = ["spring-network", "rbsm", "fe-rbsm"];

/// The full variant's mesoscale beam: depth, cell size (mm), seeds.
pub const MESO_FULL: (f64, f64, [u64; 5]) = (50.0, 2.0, [1, 2, 3, 4, 5]);

/// The quick variant's mesoscale beam: depth, cell size (mm), seeds.
pub const MESO_QUICK: (f64, f64, [u64; 1]) = (40.0, 2.0, [1]);

/// The kinematics of [`MESO_KINEMATICS`] the quick variant leaves out (its budget).
pub const MESO_QUICK_LEFT_OUT: [&str; 1] = ["fe-rbsm"];

/// The runs of the mesostructure study at depth `d` of the kinematics not in
/// [`MESO_KINEMATICS`].
fn meso_skips(d: f64) -> impl Iterator<Item = Runs> {
    CRACKING_KINEMATICS
        .into_iter()
        .filter(|m| !MESO_KINEMATICS.contains(m))
        .map(move |m| Runs::every_seed("meso", m, d))
}

/// The L-panel's cell size in its band in the full variant (mm).
pub const LPANEL_S_FULL: f64 = 4.0;

/// The L-panel's cell size in its band in the quick variant (mm).
pub const LPANEL_S_QUICK: f64 = 10.0;

/// The `mixed` study's cell size in the full variant (mm).
pub const MIXED_S_FULL: f64 = 5.0;

/// The `mixed` study's cell size in the quick variant (mm; 398 cells at seed 1).
pub const MIXED_S_QUICK: f64 = 10.0;

/// The `mixed` study's held shear: load path 4b's $P_s$ (N).
pub const MIXED_SHEAR: f64 = nooru_mohamed::SHEAR_4B;

/// The `mixed` study's runs left out: the crack-band variants ([`CRACK_BAND_KINEMATICS`]),
/// remedies of the FE-RBSM's fracture measured on the tension strip (where neither made it
/// crack); the study compares the three base kinematics.
fn mixed_skips(s: f64) -> impl Iterator<Item = Runs> {
    CRACK_BAND_KINEMATICS
        .iter()
        .map(move |m| Runs::every_seed("mixed", m, s))
}

/// The splitting disc's cell size in the full variant (mm).
pub const SPLITTING_S_FULL: f64 = 2.0;

/// The splitting disc's cell size in the quick variant (mm).
pub const SPLITTING_S_QUICK: f64 = 5.0;

/// One run of the plan.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Job {
    Disc {
        d: f64,
        s: f64,
        seed: u64,
        alpha: f64,
        bearing: f64,
    },
    Beam {
        d: f64,
        s: f64,
        seed: u64,
        bearing: f64,
    },
    Strip {
        s: f64,
        seed: u64,
    },
    LPanel {
        s: f64,
        seed: u64,
    },
    Mixed {
        s: f64,
        seed: u64,
    },
    Meso {
        d: f64,
        s: f64,
        seed: u64,
        bearing: f64,
        params: MesoParams,
        /// With the aggregates' phases, or the homogeneous model of the same cells.
        phases: bool,
    },
    Split {
        s: f64,
        seed: u64,
    },
}

/// The common material per specimen: the disc and the strip 1 mm thick, the beams 50 mm.
fn material(job: Job) -> Material {
    match job {
        Job::Beam { .. } | Job::Meso { .. } => Material::concrete(50.0),
        Job::LPanel { .. } => Material::winkler(),
        Job::Mixed { .. } => nooru_mohamed::MATERIAL,
        _ => Material::concrete(1.0),
    }
}

/// What one run gave, with what its rows need.
struct Done {
    job: Job,
    model: String,
    run: FractureRun,
    /// Whether the run was read from the cache.
    cached: bool,
    /// Specimen outcomes as `(column, value)` (`None`: no crack, written empty).
    outcome: Vec<(&'static str, Option<f64>)>,
}

/// A CSV file of the studies.
#[derive(Debug, Clone)]
pub struct StudyFile {
    /// The name within the results folder.
    pub name: String,
    /// The table.
    pub table: CsvTable,
}

/// The wall time of each run: `(specimen, model, size, seed, seconds)`.
pub type Timing = (String, String, f64, u64, f64);

/// [`run`], or the cache's copy of it (a run made by this executable with these options).
fn run_cached(
    cache: Option<&RunCache>,
    job: Job,
    model: &str,
    specimen: &dyn Specimen,
    m: &Material,
    options: &SequentialOptions,
) -> Result<(FractureRun, bool), BenchmarkError> {
    // The material's laws, the splitting disc's with its friction (its source file, in the
    // fingerprint, holds the coefficient).
    let make = || -> Result<FractureRun, BenchmarkError> {
        let (_, damage) = m.laws()?;
        let damage = match job {
            Job::Split { .. } => damage.with_friction(splitting::FRICTION)?,
            _ => damage,
        };
        run_laws(model, specimen, m, &damage, options)
    };
    let Some(cache) = cache else {
        return Ok((make()?, false));
    };
    let name = job.file_name(model);
    let sources = SPECIMEN_SOURCES
        .iter()
        .find(|(study, _)| *study == job.study())
        .map_or("", |(_, h)| h);
    let fp = cache.fingerprint(&format!("{sources} {job:?} {model} {options:?} {m:?}"));
    if let Some(r) = cache.get(&name, fp) {
        return Ok((r, true));
    }
    let r = make()?;
    cache.put(&name, fp, &r)?;
    Ok((r, false))
}

fn run_job(
    job: Job,
    model: &str,
    options: &SequentialOptions,
    cache: Option<&RunCache>,
) -> Result<Done, BenchmarkError> {
    let m = material(job);
    // The disc and the beams to 5 % of their peak, the strip to 1 %, the L-panel to 10 %
    // (the experiment's curve ends at 14 %).
    let stop = SequentialOptions {
        stop_load_fraction: Some(match job {
            Job::Strip { .. } => 0.01,
            Job::LPanel { .. } | Job::Mixed { .. } => 0.1,
            _ => 0.05,
        }),
        ..options.clone()
    };
    Ok(match job {
        Job::Disc {
            d,
            s,
            seed,
            alpha,
            bearing,
        } => {
            let disc = BrazilianDisc::try_new(d, s, seed, alpha)?.with_bearing(bearing * d)?;
            let (run, cached) = run_cached(cache, job, model, &disc, &m, &stop)?;
            let o = disc.splitting(&run, &m);
            let (fx, fy) = xy(o.first_crack);
            Done {
                job,
                model: model.into(),
                outcome: vec![
                    ("p_max_n", Some(o.p_max)),
                    ("f_sp_mpa", Some(o.f_sp)),
                    ("f_sp_over_f_t", Some(o.f_sp_over_f_t)),
                    ("first_crack_x_mm", fx),
                    ("first_crack_y_mm", fy),
                    ("first_crack_abs_y_over_r", fy.map(|y| y.abs() / (0.5 * d))),
                    ("central_share", Some(o.central_share)),
                    ("coverage", Some(o.coverage)),
                ],
                run,
                cached,
            }
        }
        Job::Beam {
            d,
            s,
            seed,
            bearing,
        } => {
            let beam = NotchedBeam::try_new(d, s, seed)?.with_bearing(bearing)?;
            let (run, cached) = run_cached(cache, job, model, &beam, &m, &stop)?;
            let o = beam.bending(&run, &m);
            let (fx, fy) = run.first_crack.map_or((None, None), |p| {
                (Some(p.x - 0.5 * beam.length()), Some(p.y))
            });
            Done {
                job,
                model: model.into(),
                outcome: vec![
                    ("p_max_n", Some(o.p_max)),
                    ("sigma_n_mpa", Some(o.sigma_n)),
                    ("work_of_fracture_n_per_mm", Some(o.work_of_fracture)),
                    (
                        "dissipated_per_ligament_n_per_mm",
                        Some(o.dissipated_per_ligament),
                    ),
                    ("first_crack_x_from_mid_mm", fx),
                    ("first_crack_y_mm", fy),
                ],
                run,
                cached,
            }
        }
        Job::Strip { s, seed } => {
            let strip = NotchedStrip::try_new(s, seed)?;
            let (run, cached) = run_cached(cache, job, model, &strip, &m, &stop)?;
            let o = strip.tension(&run, &m);
            Done {
                job,
                model: model.into(),
                outcome: vec![
                    ("p_max_n", Some(o.p_max)),
                    (
                        "dissipated_per_ligament_n_per_mm",
                        Some(o.dissipated_per_ligament),
                    ),
                    ("band_rms_mm", Some(o.band_rms)),
                ],
                run,
                cached,
            }
        }
        Job::Meso {
            d,
            s,
            seed,
            bearing,
            params,
            phases,
        } => {
            let beam = MesoBeam::try_new(d, s, seed, &params, phases)?.with_bearing(bearing)?;
            let (run, cached) = run_cached(cache, job, model, &beam, &m, &stop)?;
            let kin = rbsm_kinematics::lookup(model)?.build(&Default::default())?;
            let o = beam.outcome(&run, kin.as_ref(), &m);
            Done {
                job,
                model: model.into(),
                outcome: vec![
                    ("p_max_n", Some(o.bending.p_max)),
                    ("sigma_n_mpa", Some(o.bending.sigma_n)),
                    (
                        "work_of_fracture_n_per_mm",
                        Some(o.bending.work_of_fracture),
                    ),
                    (
                        "dissipated_per_ligament_n_per_mm",
                        Some(o.bending.dissipated_per_ligament),
                    ),
                    ("tortuosity", o.tortuosity),
                    ("crack_height_over_ligament", Some(o.crack_height)),
                    ("interface_share_cracked", o.interface_share_cracked),
                    ("interface_share_dissipated", o.interface_share_dissipated),
                    ("interface_share_mesh", Some(o.interface_share_mesh)),
                    ("aggregate_fraction", Some(beam.area_fraction())),
                    ("n_aggregates", Some(beam.aggregate_count() as f64)),
                ],
                run,
                cached,
            }
        }
        Job::LPanel { s, seed } => {
            let panel = LPanel::try_new(s, seed)?;
            let (run, cached) = run_cached(cache, job, model, &panel, &m, &stop)?;
            let o = panel.outcome(&run)?;
            let (fx, fy) = xy(run.first_crack);
            Done {
                job,
                model: model.into(),
                outcome: vec![
                    ("p_max_n", Some(o.p_max)),
                    ("displacement_at_peak_mm", Some(o.displacement_at_peak)),
                    ("peak_error", Some(o.peak_error)),
                    ("path_deviation_mm", o.path_deviation),
                    ("path_coverage", Some(o.path_coverage)),
                    ("first_crack_x_mm", fx),
                    ("first_crack_y_mm", fy),
                ],
                run,
                cached,
            }
        }
        Job::Mixed { s, seed } => {
            let specimen = NooruMohamed::try_new(s, seed, MIXED_SHEAR)?;
            let (run, cached) = run_cached(cache, job, model, &specimen, &m, &stop)?;
            Done {
                job,
                model: model.into(),
                outcome: specimen.mixed_mode(&run).columns(specimen.shear()),
                run,
                cached,
            }
        }
        Job::Split { s, seed } => {
            let disc = splitting::disc(s, seed)?;
            let (run, cached) = run_cached(cache, job, model, &disc, &m, &stop)?;
            let o = splitting::outcome(&disc, &run, &m);
            let (fx, fy) = xy(o.splitting.first_crack);
            Done {
                job,
                model: model.into(),
                outcome: vec![
                    ("p_max_n", Some(o.splitting.p_max)),
                    ("f_sp_mpa", Some(o.splitting.f_sp)),
                    ("f_sp_over_f_t", Some(o.splitting.f_sp_over_f_t)),
                    ("first_crack_x_mm", fx),
                    ("first_crack_y_mm", fy),
                    ("coverage", Some(o.splitting.coverage)),
                    (
                        "crosses_centre",
                        Some(f64::from(u8::from(o.crosses_centre))),
                    ),
                ],
                run,
                cached,
            }
        }
    })
}

impl Job {
    /// The run of this job with `model`, in words (`tension s = 0.5 mm seed 2, fe-rbsm`).
    fn describe(self, model: &str) -> String {
        let size = self
            .size()
            .map(|d| format!(" D = {d} mm,"))
            .unwrap_or_default();
        let tag = self.tag().map(|t| format!(" {t}")).unwrap_or_default();
        format!(
            "{}{tag}{size} s = {} mm, seed {}, {model}",
            self.study(),
            self.s(),
            self.seed()
        )
    }
    /// The mesostructure column of the mesoscale beam's runs (`aggregates`, `homogeneous`).
    fn tag(self) -> Option<&'static str> {
        match self {
            Job::Meso { phases: true, .. } => Some("aggregates"),
            Job::Meso { phases: false, .. } => Some("homogeneous"),
            _ => None,
        }
    }
    fn study(self) -> &'static str {
        match self {
            Job::Disc { .. } => "brazilian",
            Job::Beam { .. } => "beam",
            Job::Strip { .. } => "tension",
            Job::LPanel { .. } => "lpanel",
            Job::Mixed { .. } => "mixed",
            Job::Meso { .. } => "meso",
            Job::Split { .. } => "splitting",
        }
    }
    fn s(self) -> f64 {
        match self {
            Job::Disc { s, .. }
            | Job::Beam { s, .. }
            | Job::Strip { s, .. }
            | Job::LPanel { s, .. }
            | Job::Mixed { s, .. }
            | Job::Meso { s, .. }
            | Job::Split { s, .. } => s,
        }
    }
    fn seed(self) -> u64 {
        match self {
            Job::Disc { seed, .. }
            | Job::Beam { seed, .. }
            | Job::Strip { seed, .. }
            | Job::LPanel { seed, .. }
            | Job::Mixed { seed, .. }
            | Job::Meso { seed, .. }
            | Job::Split { seed, .. } => seed,
        }
    }
    /// The cache file of this run with `model`.
    fn file_name(self, model: &str) -> String {
        let size = self.size().map(|d| format!("-d{d}")).unwrap_or_default();
        let tag = self.tag().map(|t| format!("-{t}")).unwrap_or_default();
        format!(
            "{}{tag}{size}-s{}-seed{}-{model}",
            self.study(),
            self.s(),
            self.seed()
        )
    }
    /// About how many cells the run has (the order the runs are started in: the largest
    /// first, so that two threads do not end with one of them alone on the longest run).
    fn estimated_cells(self) -> f64 {
        match self {
            Job::Disc { d, s, .. } => std::f64::consts::FRAC_PI_4 * d * d / (s * s),
            Job::Split { s, .. } => {
                std::f64::consts::FRAC_PI_4 * splitting::DIAMETER.powi(2) / (s * s)
            }
            Job::Beam { d, s, .. } | Job::Meso { d, s, .. } => (4.0 * d + 2.0 * s) * d / (s * s),
            Job::Strip { s, .. } => 100.0 * 100.0 / (s * s),
            Job::LPanel { s, .. } => {
                let ((x0, y0), (x1, y1)) = lpanel::BAND;
                let band = (x1 - x0) * (y1 - y0);
                band / (s * s) + (187_500.0 - band) / (lpanel::FAR_FIELD * s).powi(2)
            }
            Job::Mixed { s, .. } => 40_000.0 / (s * s),
        }
    }
    /// The size column before `seed`: the beam's depth, the disc's diameter.
    fn size(self) -> Option<f64> {
        match self {
            Job::Beam { d, .. } | Job::Disc { d, .. } | Job::Meso { d, .. } => Some(d),
            Job::Split { .. } => Some(splitting::DIAMETER),
            Job::Strip { .. } | Job::LPanel { .. } | Job::Mixed { .. } => None,
        }
    }
}

/// The identifying columns of a run's rows.
fn key_header(study: &str) -> Vec<&'static str> {
    match study {
        "beam" => vec!["model", "depth_mm", "seed", "s_mm", "n_cells"],
        "brazilian" | "splitting" => vec!["model", "diameter_mm", "seed", "s_mm", "n_cells"],
        "meso" => vec![
            "model",
            "mesostructure",
            "depth_mm",
            "seed",
            "s_mm",
            "n_cells",
        ],
        _ => vec!["model", "seed", "s_mm", "n_cells"],
    }
}

fn key(d: &Done) -> Vec<Field> {
    let mut k: Vec<Field> = vec![d.model.clone().into()];
    if let Some(tag) = d.job.tag() {
        k.push(tag.into());
    }
    if let Some(size) = d.job.size() {
        k.push(Field::Exact(size));
    }
    k.push((d.job.seed() as usize).into());
    k.push(Field::Exact(d.job.s()));
    k.push(d.run.cells.into());
    k
}

/// The events kept in a `*_steps.csv`: the first, every ⌈n/400⌉-th, the peak and the last.
fn kept_events(run: &FractureRun) -> Vec<usize> {
    let n = run.curve.len();
    let every = n.div_ceil(400).max(1);
    let peak = run
        .curve
        .iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |b, (k, p)| {
            if p.load > b.1 { (k, p.load) } else { b }
        })
        .0;
    (0..n)
        .filter(|&k| k % every == 0 || k == peak || k + 1 == n)
        .collect()
}

fn push(table: &mut CsvTable, name: &str, row: Vec<Field>) -> Result<(), BenchmarkError> {
    table.push(name, row).map_err(BenchmarkError::from)
}

/// The column of a study's curve that its control reads.
fn displacement_column(study: &str) -> &'static str {
    match study {
        "brazilian" | "splitting" => "opening_mm",
        "beam" | "meso" => "cmod_mm",
        _ => "displacement_mm",
    }
}

/// The columns of a per-run file after the run's name: `{study}.csv` (after the outcomes),
/// `{study}_steps.csv`, `{study}_cracks.csv`.
const RUN_COLUMNS: [&str; 6] = [
    "events",
    "dissipated_nmm",
    "worst_balance",
    "dissipation_monotonic",
    "factorizations",
    "stop",
];
const CRACK_COLUMNS: [&str; 4] = ["x_mm", "y_mm", "omega", "dissipated_nmm"];
fn step_columns(study: &str) -> [&'static str; 10] {
    [
        "event",
        "load_factor",
        "load_n",
        displacement_column(study),
        "work_nmm",
        "stored_nmm",
        "dissipated_nmm",
        "nonconservative_nmm",
        "balance_error",
        "n_cracked",
    ]
}

/// What one run puts in the files: its rows of the three per-run files and what the
/// aggregates read from it. Made from a run ([`RunRows::of`]) or read back from a folder of
/// per-run files ([`assemble`]); the variant's files are built from these alone, so the two
/// give the same files.
#[derive(Debug, Clone)]
struct RunRows {
    job: Job,
    model: String,
    cells: usize,
    /// The specimen's outcomes (`None`: no crack, written empty).
    outcome: Vec<(String, Option<f64>)>,
    worst_balance: f64,
    /// Its rows of `{study}.csv`, `{study}_steps.csv` and `{study}_cracks.csv`.
    rows: [Vec<Vec<Field>>; 3],
}

impl RunRows {
    fn of(d: &Done) -> Self {
        let key = key(d);
        let with_key = |fields: Vec<Field>| {
            let mut row = key.clone();
            row.extend(fields);
            row
        };
        let mut main: Vec<Field> = d.outcome.iter().map(|&(_, v)| Field::from(v)).collect();
        main.extend([
            d.run.curve.len().into(),
            d.run.dissipated().into(),
            d.run.worst_balance().into(),
            (d.run.dissipation_is_monotonic() as usize).into(),
            d.run.factorizations.into(),
            d.run.stop_reason.into(),
        ]);
        let steps = kept_events(&d.run)
            .into_iter()
            .map(|k| {
                let p = d.run.curve[k];
                with_key(vec![
                    p.event.into(),
                    p.load_factor.into(),
                    p.load.into(),
                    p.displacement.into(),
                    p.work.into(),
                    p.stored.into(),
                    p.dissipated.into(),
                    p.nonconservative.into(),
                    p.balance_error.into(),
                    p.n_cracked.into(),
                ])
            })
            .collect();
        let cracks = d
            .run
            .cps
            .iter()
            .filter(|c| c.omega > 0.5)
            .map(|c| {
                with_key(vec![
                    c.x.x.into(),
                    c.x.y.into(),
                    c.omega.into(),
                    c.dissipated.into(),
                ])
            })
            .collect();
        // What the aggregates read, as the rows hold it (13 digits): the files assembled
        // from the rows are then those of the runs, bit for bit.
        let as_written = |v: f64| rbsm_io::fmt_f64(v).parse().unwrap_or(v);
        Self {
            job: d.job,
            model: d.model.clone(),
            cells: d.run.cells,
            outcome: d
                .outcome
                .iter()
                .map(|&(c, v)| (c.to_string(), v.map(as_written)))
                .collect(),
            worst_balance: as_written(d.run.worst_balance()),
            rows: [vec![with_key(main)], steps, cracks],
        }
    }
}

/// The headers of a study's three per-run files, with these outcome columns.
fn run_headers(study: &str, outcome: &[String]) -> [Vec<String>; 3] {
    let keys: Vec<String> = key_header(study).iter().map(|s| s.to_string()).collect();
    let with = |cols: &[&str]| {
        let mut h = keys.clone();
        h.extend(cols.iter().map(|s| s.to_string()));
        h
    };
    let mut main = keys.clone();
    main.extend(outcome.iter().cloned());
    main.extend(RUN_COLUMNS.iter().map(|s| s.to_string()));
    [main, with(&step_columns(study)), with(&CRACK_COLUMNS)]
}

/// The names of a study's three per-run files.
fn run_file_names(study: &str) -> [String; 3] {
    [
        format!("{study}.csv"),
        format!("{study}_steps.csv"),
        format!("{study}_cracks.csv"),
    ]
}

/// The three files every study writes for its runs: one row per run, the curves, the cracks.
fn run_files(study: &str, runs: &[&RunRows]) -> Result<Vec<StudyFile>, BenchmarkError> {
    let Some(first) = runs.first() else {
        return Ok(Vec::new());
    };
    let outcome: Vec<String> = first.outcome.iter().map(|(c, _)| c.clone()).collect();
    let mut files = Vec::new();
    for (k, (name, header)) in run_file_names(study)
        .into_iter()
        .zip(run_headers(study, &outcome))
        .enumerate()
    {
        let mut t = CsvTable::new(&header);
        for r in runs {
            for row in &r.rows[k] {
                push(&mut t, &name, row.clone())?;
            }
        }
        files.push(StudyFile { name, table: t });
    }
    Ok(files)
}

/// Mean and sample standard deviation ([`Summary`]; the deviation 0 for one value, NaN for
/// none or a value that is not finite, which the CSV table then refuses by name).
fn mean_std(v: &[f64]) -> (f64, f64) {
    Summary::of(v).map_or((f64::NAN, f64::NAN), |s| (s.mean, s.std.unwrap_or(0.0)))
}

/// A run's outcome `column` (NaN where it has none: a run without a crack).
fn outcome(d: &RunRows, column: &str) -> f64 {
    d.outcome
        .iter()
        .find(|(c, _)| *c == column)
        .and_then(|&(_, v)| v)
        .unwrap_or(f64::NAN)
}

/// The finite values of the outcome `column` over `runs` (those of the runs that have it).
fn finite_outcomes(runs: &[&&RunRows], column: &str) -> Vec<f64> {
    runs.iter()
        .map(|d| outcome(d, column))
        .filter(|v| v.is_finite())
        .collect()
}

/// The plan's runs in its order (the disc's seeds, the beams', the strips', each with every
/// kinematics), less those it skips.
fn plan_runs(plan: &Plan) -> Vec<(Job, &str)> {
    let mut jobs = Vec::new();
    if let Some((d, s, seeds, alpha)) = &plan.disc {
        jobs.extend(seeds.iter().map(|&seed| Job::Disc {
            d: *d,
            s: *s,
            seed,
            alpha: *alpha,
            bearing: plan.bearing,
        }));
    }
    for (d, s, seeds) in &plan.beams {
        jobs.extend(seeds.iter().map(|&seed| Job::Beam {
            d: *d,
            s: *s,
            seed,
            bearing: plan.beam_bearing,
        }));
    }
    for (s, seeds) in &plan.strips {
        jobs.extend(seeds.iter().map(|&seed| Job::Strip { s: *s, seed }));
    }
    if let Some((s, seeds)) = &plan.lpanel {
        jobs.extend(seeds.iter().map(|&seed| Job::LPanel { s: *s, seed }));
    }
    if let Some((s, seeds)) = &plan.mixed {
        jobs.extend(seeds.iter().map(|&seed| Job::Mixed { s: *s, seed }));
    }
    if let Some((d, s, seeds, params)) = &plan.meso {
        jobs.extend(seeds.iter().flat_map(|&seed| {
            [true, false].map(|phases| Job::Meso {
                d: *d,
                s: *s,
                seed,
                bearing: plan.beam_bearing,
                params: *params,
                phases,
            })
        }));
    }
    if let Some((s, seeds)) = &plan.splitting {
        jobs.extend(seeds.iter().map(|&seed| Job::Split { s: *s, seed }));
    }
    let skipped = |j: Job, m: &str| plan.skip.iter().any(|r| r.hold(j, m));
    jobs.iter()
        .flat_map(|&j| plan.kinematics.iter().map(move |m| (j, m.as_str())))
        .filter(|&(j, m)| !skipped(j, m))
        .collect()
}

/// Runs the plan (the runs in parallel, the largest first, each deterministic) and builds its
/// files; `progress` is called once per finished run with its wall time. With a `cache`, a run
/// found there is read instead of made, and each run made is kept there as soon as it ends
/// ([`RunCache`]): an interrupted plan resumes, and parts of it run elsewhere are assembled.
///
/// # Errors
/// The first [`BenchmarkError`] of any run, or of writing a row.
pub fn run_plan(
    plan: &Plan,
    cache: Option<&RunCache>,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<(Vec<StudyFile>, Vec<Timing>), BenchmarkError> {
    let runs = plan_runs(plan);
    let cap = |j: Job, m: &str| plan.caps.iter().find(|c| c.0.hold(j, m)).map(|c| c.1);
    // The largest runs first, each thread taking the next when it is free; the results in
    // the plan's order whatever the threads did.
    let mut order: Vec<usize> = (0..runs.len()).collect();
    order.sort_by(|&a, &b| {
        runs[b]
            .0
            .estimated_cells()
            .total_cmp(&runs[a].0.estimated_cells())
    });
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let slots: Vec<Mutex<Option<Result<Done, BenchmarkError>>>> =
        runs.iter().map(|_| Mutex::new(None)).collect();
    (0..rayon::current_num_threads().min(runs.len()))
        .into_par_iter()
        .for_each(|_| {
            loop {
                let k = next.fetch_add(1, Ordering::SeqCst);
                if k >= order.len() || failed.load(Ordering::SeqCst) {
                    break;
                }
                let i = order[k];
                let (job, model) = runs[i];
                let capped;
                let options = match cap(job, model) {
                    Some(n) => {
                        capped = SequentialOptions {
                            max_events: n,
                            ..plan.options.clone()
                        };
                        &capped
                    }
                    None => &plan.options,
                };
                let r = run_job(job, model, options, cache);
                match &r {
                    Ok(d) => progress(&format!(
                        "{} {model} s = {} seed {}{}: {} cells, {} events, {:.1} s{}",
                        job.study(),
                        job.s(),
                        job.seed(),
                        job.size()
                            .map(|d| format!(" D = {d} mm"))
                            .unwrap_or_default(),
                        d.run.cells,
                        d.run.curve.len(),
                        d.run.seconds,
                        if d.cached { " (from the cache)" } else { "" }
                    )),
                    Err(_) => failed.store(true, Ordering::SeqCst),
                }
                *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
            }
        });
    let mut done = Vec::with_capacity(runs.len());
    // A run not started (`None`) is one another's failure stopped; that error is returned.
    for r in slots
        .into_iter()
        .filter_map(|slot| slot.into_inner().unwrap_or_else(|e| e.into_inner()))
    {
        done.push(r?);
    }
    let timings = done
        .iter()
        .map(|d| {
            (
                d.job.study().to_string(),
                d.model.clone(),
                d.job.size().unwrap_or(d.job.s()),
                d.job.seed(),
                d.run.seconds,
            )
        })
        .collect();
    let rows: Vec<RunRows> = done.iter().map(RunRows::of).collect();
    Ok((files_of(plan, &rows)?, timings))
}

/// The summary rows of a study whose every run has each of `quantities`: per kinematics of the
/// plan with runs among `runs`, each quantity's mean and std over the seeds, then the worst
/// energy balance.
fn quote_means<E>(
    plan: &Plan,
    study: &str,
    runs: &[&RunRows],
    quantities: &[&str],
    quote: &mut impl FnMut(&str, &str, String, f64) -> Result<(), E>,
) -> Result<(), BenchmarkError>
where
    BenchmarkError: From<E>,
{
    for m in &plan.kinematics {
        let mine: Vec<&&RunRows> = runs.iter().filter(|d| &d.model == m).collect();
        if mine.is_empty() {
            continue;
        }
        for q in quantities {
            let v: Vec<f64> = mine.iter().map(|d| outcome(d, q)).collect();
            let (mean, std) = mean_std(&v);
            quote(study, m, format!("{q}_mean"), mean)?;
            quote(study, m, format!("{q}_std"), std)?;
        }
        let worst = mine.iter().fold(0.0f64, |w, d| w.max(d.worst_balance));
        quote(study, m, "worst_balance".into(), worst)?;
    }
    Ok(())
}

/// The variant's files from its runs' rows, in the plan's order: the per-run files of each
/// study and the aggregates (`beam_size_effect.csv`, `tension_objectivity.csv`,
/// `summary.csv`).
fn files_of(plan: &Plan, done: &[RunRows]) -> Result<Vec<StudyFile>, BenchmarkError> {
    let of =
        |study: &str| -> Vec<&RunRows> { done.iter().filter(|d| d.job.study() == study).collect() };
    let mut files = Vec::new();
    let mut summary = CsvTable::new(&["study", "model", "quantity", "value"]);
    let mut quote = |study: &str, model: &str, quantity: String, value: f64| {
        summary.push(
            "summary.csv",
            vec![study.into(), model.into(), quantity.into(), value.into()],
        )
    };
    // Brazilian splitting.
    let disc = of("brazilian");
    files.extend(run_files("brazilian", &disc)?);
    quote_means(
        plan,
        "brazilian",
        &disc,
        &[
            "p_max_n",
            "f_sp_over_f_t",
            "first_crack_abs_y_over_r",
            "central_share",
            "coverage",
        ],
        &mut quote,
    )?;
    // Three-point bending and the size effect.
    let beams = of("beam");
    files.extend(run_files("beam", &beams)?);
    if !beams.is_empty() {
        let name = "beam_size_effect.csv";
        let mut t = CsvTable::new(&[
            "model",
            "depth_mm",
            "n_seeds",
            "s_mm",
            "n_cells_mean",
            "sigma_n_mean_mpa",
            "sigma_n_std_mpa",
            "work_of_fracture_mean_n_per_mm",
            "sigma_n_fit_mpa",
            "b",
            "d0_mm",
            "fit_rms_residual",
        ]);
        for m in &plan.kinematics {
            let mut rows = Vec::new();
            for (depth, s, _) in &plan.beams {
                let runs: Vec<&&RunRows> = beams
                    .iter()
                    .filter(|d| &d.model == m && d.job.size() == Some(*depth))
                    .collect();
                if runs.is_empty() {
                    continue;
                }
                let sig: Vec<f64> = runs.iter().map(|d| outcome(d, "sigma_n_mpa")).collect();
                let wf: Vec<f64> = runs
                    .iter()
                    .map(|d| outcome(d, "work_of_fracture_n_per_mm"))
                    .collect();
                let cells: Vec<f64> = runs.iter().map(|d| d.cells as f64).collect();
                rows.push((
                    *depth,
                    *s,
                    runs.len(),
                    mean_std(&cells).0,
                    mean_std(&sig),
                    mean_std(&wf).0,
                ));
            }
            let f_t = Material::concrete(50.0).f_t;
            let fit = fit_size_effect(&rows.iter().map(|r| (r.0, r.4.0)).collect::<Vec<_>>(), f_t);
            for r in &rows {
                let fitted: Field = fit.map(|f| f.sigma_n(f_t, r.0)).into();
                push(
                    &mut t,
                    name,
                    vec![
                        m.clone().into(),
                        Field::Exact(r.0),
                        r.2.into(),
                        Field::Exact(r.1),
                        r.3.into(),
                        r.4.0.into(),
                        r.4.1.into(),
                        r.5.into(),
                        fitted,
                        fit.map(|f| f.b).into(),
                        fit.map(|f| f.d0).into(),
                        fit.map(|f| f.rms_residual).into(),
                    ],
                )?;
                quote("beam", m, format!("sigma_n_mean_mpa_d{}", r.0), r.4.0)?;
                quote("beam", m, format!("work_of_fracture_mean_d{}", r.0), r.5)?;
            }
            if let Some(f) = fit {
                quote("beam", m, "size_effect_b".into(), f.b)?;
                quote("beam", m, "size_effect_d0_mm".into(), f.d0)?;
                quote("beam", m, "size_effect_rms_residual".into(), f.rms_residual)?;
            }
        }
        files.push(StudyFile {
            name: name.into(),
            table: t,
        });
    }
    // Direct tension objectivity.
    let strips = of("tension");
    files.extend(run_files("tension", &strips)?);
    if !strips.is_empty() {
        let name = "tension_objectivity.csv";
        let mut t = CsvTable::new(&[
            "model",
            "s_mm",
            "n_seeds",
            "n_cells_mean",
            "dissipated_per_ligament_mean_n_per_mm",
            "dissipated_per_ligament_std_n_per_mm",
            "p_max_mean_n",
            "p_max_std_n",
            "band_rms_mean_mm",
            "band_rms_std_mm",
        ]);
        for m in &plan.kinematics {
            for (s, _) in &plan.strips {
                let runs: Vec<&&RunRows> = strips
                    .iter()
                    .filter(|d| &d.model == m && d.job.s() == *s)
                    .collect();
                if runs.is_empty() {
                    continue;
                }
                let col =
                    |c: &str| mean_std(&runs.iter().map(|d| outcome(d, c)).collect::<Vec<_>>());
                let cells = mean_std(&runs.iter().map(|d| d.cells as f64).collect::<Vec<_>>());
                let (g, p, b) = (
                    col("dissipated_per_ligament_n_per_mm"),
                    col("p_max_n"),
                    col("band_rms_mm"),
                );
                push(
                    &mut t,
                    name,
                    vec![
                        m.clone().into(),
                        Field::Exact(*s),
                        runs.len().into(),
                        cells.0.into(),
                        g.0.into(),
                        g.1.into(),
                        p.0.into(),
                        p.1.into(),
                        b.0.into(),
                        b.1.into(),
                    ],
                )?;
                quote(
                    "tension",
                    m,
                    format!("dissipated_per_ligament_mean_s{s}"),
                    g.0,
                )?;
                quote("tension", m, format!("p_max_mean_s{s}"), p.0)?;
                quote("tension", m, format!("band_rms_mean_s{s}"), b.0)?;
            }
        }
        files.push(StudyFile {
            name: name.into(),
            table: t,
        });
    }
    // The L-shaped panel against the experiment.
    let panels = of("lpanel");
    files.extend(run_files("lpanel", &panels)?);
    if !panels.is_empty() {
        files.extend(experiment_files()?);
    }
    for m in &plan.kinematics {
        let runs: Vec<&&RunRows> = panels.iter().filter(|d| &d.model == m).collect();
        if runs.is_empty() {
            continue;
        }
        for q in [
            "p_max_n",
            "displacement_at_peak_mm",
            "peak_error",
            "path_deviation_mm",
            "path_coverage",
        ] {
            // The runs that have the quantity (a panel that never cracked has no path).
            let v = finite_outcomes(&runs, q);
            if v.is_empty() {
                continue;
            }
            let (mean, std) = mean_std(&v);
            quote("lpanel", m, format!("{q}_mean"), mean)?;
            quote("lpanel", m, format!("{q}_std"), std)?;
        }
        let worst = runs.iter().fold(0.0f64, |w, d| w.max(d.worst_balance));
        quote("lpanel", m, "worst_balance".into(), worst)?;
    }
    // Nooru-Mohamed's mixed-mode test: the per-run files, and per kinematics the outcomes'
    // mean and deviation over the seeds and the worst balance.
    let mixed = of("mixed");
    files.extend(run_files("mixed", &mixed)?);
    for m in &plan.kinematics {
        let runs: Vec<&&RunRows> = mixed.iter().filter(|d| &d.model == m).collect();
        if runs.is_empty() {
            continue;
        }
        for q in nooru_mohamed::SUMMARY_COLUMNS {
            let v: Vec<f64> = runs.iter().map(|d| outcome(d, q)).collect();
            let (mean, std) = mean_std(&v);
            quote("mixed", m, format!("{q}_mean"), mean)?;
            quote("mixed", m, format!("{q}_std"), std)?;
        }
        let worst = runs.iter().fold(0.0f64, |w, d| w.max(d.worst_balance));
        quote("mixed", m, "worst_balance".into(), worst)?;
    }
    // The splitting disc.
    let split = of("splitting");
    files.extend(run_files("splitting", &split)?);
    quote_means(
        plan,
        "splitting",
        &split,
        &["p_max_n", "f_sp_over_f_t", "coverage", "crosses_centre"],
        &mut quote,
    )?;
    // The beam at the mesoscale against its homogeneous model.
    files.extend(meso_rows::files(plan, &of("meso"), &mut summary)?);
    files.push(StudyFile {
        name: "summary.csv".into(),
        table: summary,
    });
    Ok(files)
}

/// The experiment's curve and crack path as the L-panel's figure reads them
/// (`lpanel_experiment_curve.csv`, `lpanel_experiment_path.csv`, from `data/experiments/`).
fn experiment_files() -> Result<Vec<StudyFile>, BenchmarkError> {
    let mut files = Vec::new();
    for (name, text, columns) in [
        (
            "lpanel_experiment_curve.csv",
            lpanel::EXPERIMENT_CURVE,
            ["displacement_mm", "load_n"],
        ),
        (
            "lpanel_experiment_path.csv",
            lpanel::EXPERIMENT_PATH,
            ["x_mm", "y_mm"],
        ),
    ] {
        let mut t = CsvTable::new(&columns);
        for (a, b) in lpanel::experiment_points(text)? {
            push(&mut t, name, vec![a.into(), b.into()])?;
        }
        files.push(StudyFile {
            name: name.into(),
            table: t,
        });
    }
    Ok(files)
}

/// Why a variant could not be assembled from folders of per-run files ([`assemble`]).
#[derive(Debug, thiserror::Error)]
pub enum AssembleError {
    /// A file that could not be read, or is not CSV.
    #[error("{path}: {why}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// A per-run file whose header is not the study's.
    #[error("{path}: its header `{found}` is not the study's (`{expected}`)")]
    Header {
        /// The file.
        path: PathBuf,
        /// Its header.
        found: String,
        /// The header expected.
        expected: String,
    },
    /// A field that should hold a number.
    #[error("{path}, line {line}: column `{column}` holds `{text}`, not a number")]
    Value {
        /// The file.
        path: PathBuf,
        /// The line (1: the header).
        line: usize,
        /// The column.
        column: String,
        /// The field.
        text: String,
    },
    /// A run of the plan that no folder holds.
    #[error("the run {run} is in none of the folders ({folders})")]
    Missing {
        /// The run.
        run: String,
        /// The folders searched.
        folders: String,
    },
    /// A run held twice (by two folders, or twice by one), which would leave the choice to
    /// the order of the folders.
    #[error("the run {run} is held twice, by {first} and by {second}: keep one")]
    Twice {
        /// The run.
        run: String,
        /// The first folder holding it.
        first: PathBuf,
        /// The second.
        second: PathBuf,
    },
    /// Building the rows.
    #[error(transparent)]
    Rows(#[from] BenchmarkError),
}

/// A per-run file read back: its path and records (the header first).
struct ReadFile {
    path: PathBuf,
    records: Vec<Vec<String>>,
}

fn read_file(path: &Path) -> Result<Option<ReadFile>, AssembleError> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => {
            return Err(AssembleError::Read {
                path: path.into(),
                why: e.to_string(),
            });
        }
    };
    let name = path.display().to_string();
    let records = rbsm_io::read_records(&name, &bytes).map_err(|e| AssembleError::Read {
        path: path.into(),
        why: e.to_string(),
    })?;
    Ok(Some(ReadFile {
        path: path.into(),
        records,
    }))
}

/// The folders, comma-separated.
fn listed(folders: &[PathBuf]) -> String {
    let names: Vec<String> = folders.iter().map(|d| d.display().to_string()).collect();
    names.join(", ")
}

/// Whether a record of a per-run file of `job`'s study is one of the run of `job` with `model`
/// (its name columns, `key_header`, read as numbers).
fn record_is(record: &[String], job: Job, model: &str) -> bool {
    let field = |k: usize| record.get(k).map_or("", String::as_str);
    let mut k = 1;
    if let Some(tag) = job.tag() {
        if field(k) != tag {
            return false;
        }
        k += 1;
    }
    if let Some(size) = job.size() {
        if field(k).parse::<f64>().ok() != Some(size) {
            return false;
        }
        k += 1;
    }
    field(0) == model
        && field(k).parse::<u64>().ok() == Some(job.seed())
        && field(k + 1).parse::<f64>().ok() == Some(job.s())
}

/// The variant of `plan` assembled from folders of per-run files (a committed variant,
/// parts run as separate jobs with `--out`, one session's runs beside another's) instead of
/// from runs: each run of the plan is taken from the one folder that holds its row of
/// `{study}.csv`, with its rows of `{study}_steps.csv` and `{study}_cracks.csv` in the same
/// folder, and the aggregates are computed from those rows by the code that computes them
/// from runs. The aggregates of a run of the plan read its outcomes as its row holds them (13
/// significant digits), so the files are those the runs themselves give, byte for byte.
/// Returns the files and the runs the folders hold that the plan does not (left out, in
/// words).
///
/// # Errors
/// [`AssembleError`]: a run in no folder or held twice, a file that is not CSV or whose header
/// is not the study's, a field that is not a number.
pub fn assemble(
    plan: &Plan,
    folders: &[PathBuf],
) -> Result<(Vec<StudyFile>, Vec<String>), AssembleError> {
    let runs = plan_runs(plan);
    let mut rows: Vec<RunRows> = Vec::with_capacity(runs.len());
    let mut left_out = Vec::new();
    for study in STUDIES {
        let mine: Vec<(Job, &str)> = runs
            .iter()
            .copied()
            .filter(|(j, _)| j.study() == study)
            .collect();
        // Per folder, its three files of the study (a folder without the first holds no run of
        // the study).
        let names = run_file_names(study);
        let keys = key_header(study).len();
        let mut read: Vec<[Option<ReadFile>; 3]> = Vec::new();
        let mut outcome: Option<Vec<String>> = None;
        for dir in folders {
            let files = [
                read_file(&dir.join(&names[0]))?,
                read_file(&dir.join(&names[1]))?,
                read_file(&dir.join(&names[2]))?,
            ];
            if let Some(main) = &files[0] {
                let header = main.records.first().cloned().unwrap_or_default();
                let n = header.len().saturating_sub(keys + RUN_COLUMNS.len());
                let found: Vec<String> = header.iter().skip(keys).take(n).cloned().collect();
                // Every folder's headers those of the first folder holding the study.
                let expected = run_headers(study, outcome.as_ref().unwrap_or(&found));
                for (k, f) in files.iter().enumerate() {
                    let Some(f) = f else {
                        return Err(AssembleError::Read {
                            path: dir.join(&names[k]),
                            why: format!("missing beside {}", names[0]),
                        });
                    };
                    let h = f.records.first().cloned().unwrap_or_default();
                    if h != expected[k] {
                        return Err(AssembleError::Header {
                            path: f.path.clone(),
                            found: h.join(","),
                            expected: expected[k].join(","),
                        });
                    }
                }
                outcome.get_or_insert(found);
            }
            read.push(files);
        }
        let Some(outcome) = outcome else {
            if let Some(&(j, m)) = mine.first() {
                return Err(AssembleError::Missing {
                    run: j.describe(m),
                    folders: listed(folders),
                });
            }
            continue;
        };
        let mut taken: Vec<Vec<bool>> = read
            .iter()
            .map(|f| vec![false; f[0].as_ref().map_or(0, |m| m.records.len())])
            .collect();
        for &(job, model) in &mine {
            let mut at: Option<(usize, usize)> = None;
            for (f, files) in read.iter().enumerate() {
                let Some(main) = &files[0] else { continue };
                for (line, r) in main.records.iter().enumerate().skip(1) {
                    if !record_is(r, job, model) {
                        continue;
                    }
                    if let Some((g, _)) = at {
                        return Err(AssembleError::Twice {
                            run: job.describe(model),
                            first: folders[g].clone(),
                            second: folders[f].clone(),
                        });
                    }
                    at = Some((f, line));
                    taken[f][line] = true;
                }
            }
            let Some((f, line)) = at else {
                return Err(AssembleError::Missing {
                    run: job.describe(model),
                    folders: listed(folders),
                });
            };
            let files = &read[f];
            let main = files[0].as_ref().map(|m| &m.records[line]);
            let main = main.cloned().unwrap_or_default();
            let number = |column: usize| -> Result<Option<f64>, AssembleError> {
                let text = main.get(column).cloned().unwrap_or_default();
                if text.is_empty() {
                    return Ok(None);
                }
                text.parse::<f64>()
                    .map(Some)
                    .map_err(|_| AssembleError::Value {
                        path: folders[f].join(&names[0]),
                        line: line + 1,
                        column: run_headers(study, &outcome)[0][column].clone(),
                        text,
                    })
            };
            // A field every run has: empty is not a number either.
            let required = |column: usize| -> Result<f64, AssembleError> {
                number(column)?.ok_or_else(|| AssembleError::Value {
                    path: folders[f].join(&names[0]),
                    line: line + 1,
                    column: run_headers(study, &outcome)[0][column].clone(),
                    text: String::new(),
                })
            };
            let cells = required(keys - 1)?;
            let worst_balance = required(keys + outcome.len() + 2)?;
            let values = (0..outcome.len())
                .map(|c| Ok((outcome[c].clone(), number(keys + c)?)))
                .collect::<Result<Vec<_>, AssembleError>>()?;
            let text_rows = |k: usize| -> Vec<Vec<Field>> {
                files[k].as_ref().map_or_else(Vec::new, |file| {
                    file.records
                        .iter()
                        .skip(1)
                        .filter(|r| record_is(r, job, model))
                        .map(|r| r.iter().cloned().map(Field::Text).collect())
                        .collect()
                })
            };
            rows.push(RunRows {
                job,
                model: model.to_string(),
                cells: cells as usize,
                outcome: values,
                worst_balance,
                rows: [text_rows(0), text_rows(1), text_rows(2)],
            });
        }
        for (f, files) in read.iter().enumerate() {
            let Some(main) = &files[0] else { continue };
            for (line, r) in main.records.iter().enumerate().skip(1) {
                if !taken[f][line] {
                    left_out.push(format!(
                        "{}: {study} {}",
                        folders[f].join(&names[0]).display(),
                        r.iter().take(keys).cloned().collect::<Vec<_>>().join(", ")
                    ));
                }
            }
        }
    }
    // The plan's order, whatever the studies' order above.
    let order = |r: &RunRows| {
        runs.iter()
            .position(|&(j, m)| j == r.job && m == r.model)
            .unwrap_or(usize::MAX)
    };
    rows.sort_by_key(order);
    Ok((files_of(plan, &rows)?, left_out))
}

impl From<IoError> for BenchmarkError {
    fn from(e: IoError) -> Self {
        BenchmarkError::Io(e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The full plan's runs: the 139 committed (`fe-rbsm-cb`'s two at s = 2 mm, its and
    /// `fe-rbsm-hybrid-tri`'s ten discs and beams, the L-panel's 12, the `mixed` study's nine,
    /// the mesoscale beam's 30 and the splitting disc's 9 among them), the nine s = 0.5 mm
    /// strips; a part at s = 0.5 mm asks for those nine and the
    /// crack-band variants' six, and a run named in [`Plan::skip`] leaves the plan.
    #[test]
    fn the_full_plan_runs_every_strip_and_skips_runs_by_kinematics_and_seed() {
        // The plan's run count and its s = 0.5 mm strips, by name.
        let strips_of = |plan: &Plan| {
            let runs = plan_runs(plan);
            let strips: Vec<String> = runs
                .iter()
                .filter(|(j, _)| j.study() == "tension" && j.s() == 0.5)
                .map(|&(j, m)| j.describe(m))
                .collect();
            (runs.len(), strips)
        };
        let (n, strips) = strips_of(&Plan::full());
        // The 59 of the disc, beams and strips, the L-panel's 12, the mixed study's 9, the
        // mesoscale beam's 30, the splitting disc's 9, the disc's 3 and the beams' 7 of
        // `fe-rbsm-cb` and of `fe-rbsm-hybrid-tri`, and the latter's strips.
        let hybrid: usize = HYBRID_FULL.1.iter().map(|k| k.1.len()).sum();
        assert_eq!(n, 139 + hybrid);
        let full = Plan::full();
        let runs = plan_runs(&full);
        for m in ["fe-rbsm-cb", HYBRID_FULL.0] {
            for study in ["brazilian", "beam"] {
                let count = runs
                    .iter()
                    .filter(|(j, k)| *k == m && j.study() == study)
                    .count();
                assert_eq!(count, if study == "beam" { 7 } else { 3 }, "{m} {study}");
            }
        }
        let hybrids: Vec<String> = runs
            .iter()
            .filter(|(j, m)| *m == HYBRID_FULL.0 && j.study() == "tension")
            .map(|&(j, m)| j.describe(m))
            .collect();
        let expected: Vec<String> = HYBRID_FULL
            .1
            .iter()
            .flat_map(|&(s, seeds)| {
                seeds
                    .iter()
                    .map(move |n| format!("tension s = {s} mm, seed {n}, {}", HYBRID_FULL.0))
            })
            .collect();
        assert_eq!(hybrids, expected);
        assert_eq!(
            strips,
            [
                "tension s = 0.5 mm, seed 1, spring-network",
                "tension s = 0.5 mm, seed 1, rbsm",
                "tension s = 0.5 mm, seed 1, fe-rbsm",
                "tension s = 0.5 mm, seed 2, spring-network",
                "tension s = 0.5 mm, seed 2, rbsm",
                "tension s = 0.5 mm, seed 2, fe-rbsm",
                "tension s = 0.5 mm, seed 3, spring-network",
                "tension s = 0.5 mm, seed 3, rbsm",
                "tension s = 0.5 mm, seed 3, fe-rbsm"
            ]
        );
        // The nine, the crack-band variants' six and the hybrid's three.
        let part = Plan::full().only(&["tension"]).unwrap().strip_sizes(&[0.5]);
        assert_eq!(plan_runs(&part).len(), 18);
        let mut fewer = Plan::full();
        fewer.skip.extend(
            [("rbsm", 3), ("fe-rbsm", 2)].map(|(m, n)| Runs::every_seed("tension", m, 0.5).seed(n)),
        );
        let (n, left) = strips_of(&fewer);
        assert_eq!(n, 137 + hybrid);
        assert_eq!(left.len(), 7);
        let gone = [
            "tension s = 0.5 mm, seed 3, rbsm",
            "tension s = 0.5 mm, seed 2, fe-rbsm",
        ];
        assert!(left.iter().all(|d| !gone.contains(&d.as_str())), "{left:?}");
    }

    /// The quick variant's beams: every kinematics at D = 40 and 80 mm, all but `fe-rbsm-iso`
    /// at 160 mm; `depths` with 160 asks for that run again.
    #[test]
    fn the_quick_beams_leave_out_fe_rbsm_iso_at_160_mm_but_for_depths() {
        let runs = |plan: Plan| -> Vec<(f64, String)> {
            plan_runs(&plan)
                .iter()
                .map(|&(j, m)| (j.size().unwrap(), m.to_string()))
                .collect()
        };
        let quick = runs(Plan::quick().only(&["beam"]).unwrap());
        let iso = |d: f64| (d, "fe-rbsm-iso".to_string());
        assert!(quick.contains(&iso(40.0)) && quick.contains(&iso(80.0)));
        assert!(!quick.contains(&iso(160.0)));
        assert!(quick.contains(&(160.0, "rbsm".to_string())));
        let asked = runs(Plan::quick().only(&["beam"]).unwrap().depths(&[160.0]));
        assert!(asked.contains(&iso(160.0)));
        assert!(asked.iter().all(|(d, _)| *d == 160.0));
        // The full variant's beams left out stay out.
        let full = runs(Plan::full().only(&["beam"]).unwrap().depths(&[50.0]));
        assert!(!full.contains(&(50.0, "fe-rbsm-iso".to_string())));
    }

    /// The L-panel study: every kinematics but `fe-rbsm-iso` and every seed in both variants,
    /// and alone after `only`.
    #[test]
    fn the_lpanel_study_holds_its_runs() {
        let runs = |plan: &Plan| -> Vec<(String, String)> {
            plan_runs(plan)
                .iter()
                .map(|&(j, m)| (j.study().to_string(), m.to_string()))
                .collect()
        };
        let full = runs(&Plan::full().only(&["lpanel"]).unwrap());
        assert_eq!(full.len(), 12);
        assert!(
            full.iter()
                .all(|(s, m)| s == "lpanel" && m != "fe-rbsm-iso")
        );
        let quick = runs(&Plan::quick().only(&["lpanel"]).unwrap());
        assert_eq!(quick.len(), 12);
        assert!(quick.iter().all(|(_, m)| m != "fe-rbsm-iso"));
        assert!(
            runs(&Plan::full().only(&["beam"]).unwrap())
                .iter()
                .all(|(s, _)| s == "beam")
        );
    }

    /// The `mixed` study: `spring-network`, `rbsm` and `fe-rbsm` (the crack-band variants
    /// skipped), seeds 1–3 in the full variant and seed 1 in the quick one,
    /// alone after `only` and with one seed after `seeds`.
    #[test]
    fn the_mixed_study_holds_its_runs() {
        let runs = |plan: &Plan| -> Vec<String> {
            plan_runs(plan)
                .iter()
                .map(|&(j, m)| j.describe(m))
                .collect()
        };
        let full = runs(&Plan::full().only(&["mixed"]).unwrap());
        assert_eq!(full.len(), 9);
        assert_eq!(
            full[..3],
            [
                "mixed s = 5 mm, seed 1, spring-network",
                "mixed s = 5 mm, seed 1, rbsm",
                "mixed s = 5 mm, seed 1, fe-rbsm",
            ]
        );
        assert_eq!(
            runs(&Plan::full().only(&["mixed"]).unwrap().seeds(&[3])).len(),
            3
        );
        assert_eq!(
            runs(&Plan::quick().only(&["mixed"]).unwrap()),
            [
                "mixed s = 10 mm, seed 1, spring-network",
                "mixed s = 10 mm, seed 1, rbsm",
                "mixed s = 10 mm, seed 1, fe-rbsm",
            ]
        );
    }

    /// The mesostructure study: each seed with aggregates and homogeneous, only
    /// [`MESO_KINEMATICS`] (less [`MESO_QUICK_LEFT_OUT`] in the quick variant), alone after
    /// `only`; a row names its run by the mesostructure too.
    #[test]
    fn the_meso_study_holds_its_runs_with_their_homogeneous_models() {
        let runs = |plan: &Plan| -> Vec<(Job, String)> {
            plan_runs(plan)
                .iter()
                .map(|&(j, m)| (j, m.to_string()))
                .collect()
        };
        let quick = runs(&Plan::quick().only(&["meso"]).unwrap());
        let names: Vec<String> = quick.iter().map(|(j, m)| j.describe(m)).collect();
        assert_eq!(
            names,
            [
                "meso aggregates D = 40 mm, s = 2 mm, seed 1, spring-network",
                "meso aggregates D = 40 mm, s = 2 mm, seed 1, rbsm",
                "meso homogeneous D = 40 mm, s = 2 mm, seed 1, spring-network",
                "meso homogeneous D = 40 mm, s = 2 mm, seed 1, rbsm",
            ]
        );
        let full = runs(&Plan::full().only(&["meso"]).unwrap().seeds(&[2]));
        assert!(full.iter().all(|(j, m)| j.study() == "meso"
            && j.seed() == 2
            && MESO_KINEMATICS.contains(&m.as_str())));
        let (a, h) = (quick[0].0, quick[2].0);
        let row = |tag: &str| -> Vec<String> {
            ["spring-network", tag, "4e1", "1", "2e0", "2035"]
                .map(String::from)
                .to_vec()
        };
        assert!(record_is(&row("aggregates"), a, "spring-network"));
        assert!(!record_is(&row("aggregates"), h, "spring-network"));
        assert!(record_is(&row("homogeneous"), h, "spring-network"));
        assert!(!record_is(&row("homogeneous"), h, "rbsm"));
        assert_ne!(a.file_name("rbsm"), h.file_name("rbsm"));
    }

    /// The splitting study: three kinematics (the crack-band variants skipped) and three seeds
    /// in both variants, at its own cell sizes, and `only` keeps it alone.
    #[test]
    fn the_splitting_study_holds_its_runs() {
        for (plan, s) in [
            (Plan::full(), SPLITTING_S_FULL),
            (Plan::quick(), SPLITTING_S_QUICK),
        ] {
            let plan = plan.only(&["splitting"]).unwrap();
            let runs = plan_runs(&plan);
            assert_eq!(runs.len(), 9);
            for (j, m) in &runs {
                assert_eq!(j.study(), "splitting");
                assert_eq!(j.s(), s);
                assert_eq!(j.size(), Some(splitting::DIAMETER));
                assert!(["spring-network", "rbsm", "fe-rbsm"].contains(m), "{m}");
            }
        }
        let one = Plan::quick().only(&["splitting"]).unwrap().seeds(&[2]);
        assert!(plan_runs(&one).iter().all(|(j, _)| j.seed() == 2));
        assert!(
            plan_runs(&Plan::quick().only(&["brazilian"]).unwrap())
                .iter()
                .all(|(j, _)| j.study() == "brazilian")
        );
    }

    /// A capped run stops at its cap and says so; the others of the plan run to their stop.
    #[test]
    fn a_capped_run_stops_at_its_cap_and_says_so() {
        let mut plan = Plan::quick().only(&["beam"]).unwrap().depths(&[40.0]);
        plan.kinematics = vec!["spring-network".into(), "rbsm".into()];
        plan.caps = vec![(Runs::every_seed("beam", "rbsm", 40.0), 60)];
        let (files, _) = run_plan(&plan, None, &|_| {}).unwrap();
        let beam = files.iter().find(|f| f.name == "beam.csv").unwrap();
        let rows = rbsm_io::read_records("beam.csv", beam.table.as_str().as_bytes()).unwrap();
        let col = |name: &str| rows[0].iter().position(|h| h == name).unwrap();
        let (model, events, stop) = (col("model"), col("events"), col("stop"));
        let of = |m: &str| rows.iter().find(|r| r[model] == m).unwrap();
        assert_eq!(
            (of("rbsm")[events].as_str(), of("rbsm")[stop].as_str()),
            ("60", "max_steps")
        );
        assert_eq!(of("spring-network")[stop], "load_fraction");
    }
}
