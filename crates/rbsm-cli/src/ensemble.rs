//! `rbsm ensemble` and `rbsm merge`: one case over many random meshes, one seed each.
//!
//! For every seed of `--seeds A..B` (both ends included) the case's `[tessellation] seed` is
//! replaced, the nuclei and the tessellation are built once and every kinematics is solved on
//! them through the same steps as `rbsm run` (the pipeline's `build` and `solve_linear`). Each
//! (seed, kinematics) pair gives one row of `runs.csv`: the cell and DOF counts, the reaction of each prescribed component of each
//! displacement condition, the mean, (population) standard deviation, minimum and maximum of
//! $\sigma_{xx}$, $\sigma_{yy}$, $\sigma_{xy}$ over all CPs and over the CPs farther than
//! `boundary_distance` × s from the boundary (the "interior"), the displacements of the
//! nucleus nearest each `[ensemble] probes` point and, with an `[ensemble] reference`, the rms
//! error of the CP stresses against it. Numbers in `runs.csv` are written in the shortest form
//! that reads back to the same bits, so that `rbsm merge` recomputes exactly what one process
//! computed.
//!
//! `ensemble.csv` summarises every column of `runs.csv` over the seeds, per kinematics, with
//! `rbsm_statistics::Summary` (mean, sample standard deviation, Student-t 95 % confidence
//! interval of the mean, minimum, maximum, 5 % and 95 % quantiles by Hyndman & Fan's
//! definition 7). The rows enter every sum in seed order, so the file does not depend on
//! `--jobs` or on how the seeds were split into shards.
//!
//! Seeds run in parallel on a rayon pool of `--jobs` threads (each solve may use the same pool).
//! A seed that fails is reported with its error; the others complete and are written, and the
//! command then fails ([`CliError::SeedsFailed`]).
//!
//! **Shards.** `--shard K/M` runs the seeds whose position in the list is $K \bmod M$
//! ($0 \le K < M$). Each output folder's `summary.json` records the seed list, the shard, the
//! kinematics, the columns, the program version and a hash of the resolved case (without its
//! seed); `rbsm merge` refuses shards that differ in any of these or that do not make up the
//! whole list exactly once.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use rbsm_analytic::{Kirsch, KirschLoad, Lame, StressField};
use rbsm_geometry::{CellId, Point2};
use rbsm_io::{CsvTable, Field};
use rbsm_kinematics::Component;
use rbsm_statistics::Summary;
use serde::{Deserialize, Serialize};

use crate::case::{
    Case, ConditionSpec, KirschLoadSpec, ReferenceSpec, TessellationSpec, UvComponent,
};
use crate::error::CliError;
use crate::memory;
use crate::output::OutputFolder;
use crate::pipeline::{Phases, Stage, build, solve_linear};
use crate::problem::Problem;
use crate::progress::Progress;

/// Seeds `first..last`, both included.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SeedRange {
    /// The first seed.
    pub first: u64,
    /// The last seed (included).
    pub last: u64,
}

impl SeedRange {
    /// Parses `A..B` (or `A..=B`; both ends included) or a single seed `A`.
    ///
    /// # Errors
    /// [`CliError::Invalid`] naming the text: empty, not two unsigned integers, or reversed
    /// ($B < A$).
    pub fn parse(text: &str) -> Result<Self, CliError> {
        let bad = |why: String| CliError::invalid(format!("--seeds {text}"), why);
        let t = text.trim();
        if t.is_empty() {
            return Err(bad(
                "the seed range is empty; give A..B (both included), e.g. 1..100".into(),
            ));
        }
        let (a, b) = match t.split_once("..") {
            Some((a, b)) => (a, b.strip_prefix('=').unwrap_or(b)),
            None => (t, t),
        };
        let num = |s: &str, which: &str| {
            let s = s.trim();
            s.parse::<u64>().map_err(|_| {
                let digits = !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
                bad(if digits {
                    format!(
                        "the {which} seed `{s}` is beyond the largest seed, {} (2^64 - 1); give A..B (both included), e.g. 1..100",
                        u64::MAX
                    )
                } else {
                    format!(
                        "the {which} seed `{s}` is not an unsigned integer; give A..B (both included), e.g. 1..100"
                    )
                })
            })
        };
        let (first, last) = (num(a, "first")?, num(b, "last")?);
        if last < first {
            return Err(bad(format!(
                "the range is reversed ({last} < {first}); give the smaller seed first, e.g. {last}..{first}"
            )));
        }
        Ok(Self { first, last })
    }

    /// Number of seeds (up to $2^{64}$, for `0..18446744073709551615`).
    pub fn len(&self) -> u128 {
        u128::from(self.last - self.first) + 1
    }

    /// The seeds of shard `shard` (all of them for `None`): those whose position in the list is
    /// $k \bmod m$, in order, without forming the whole list.
    pub fn shard_seeds(&self, shard: Option<Shard>) -> impl Iterator<Item = u64> + use<> {
        let (k, m) = shard.map_or((0, 1), |s| (s.k, s.m));
        let (first, len) = (self.first, self.len());
        let count = Self::shard_len_of(len, k, m);
        (0..count).map(move |i| {
            // Position k + i m < len <= 2^64, so the seed fits in 64 bits.
            (u128::from(first) + u128::from(k) + i * u128::from(m)) as u64
        })
    }

    /// The number of seeds in shard `shard` (all seeds for `None`).
    pub fn shard_len(&self, shard: Option<Shard>) -> u128 {
        let (k, m) = shard.map_or((0, 1), |s| (s.k, s.m));
        Self::shard_len_of(self.len(), k, m)
    }

    fn shard_len_of(len: u128, k: u64, m: u64) -> u128 {
        let (k, m) = (u128::from(k), u128::from(m));
        if k < len { (len - 1 - k) / m + 1 } else { 0 }
    }

    /// Whether the range holds no seed (never, once parsed).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The text `A..B`.
    pub fn text(&self) -> String {
        format!("{}..{}", self.first, self.last)
    }
}

/// Shard `k` of `m`: the seeds whose position in the list is $k \bmod m$.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, $0 \le k < m$.
    pub k: u64,
    /// Number of shards.
    pub m: u64,
}

impl Shard {
    /// Parses `K/M`.
    ///
    /// # Errors
    /// [`CliError::Invalid`]: not two unsigned integers, $M = 0$ or $K \ge M$.
    pub fn parse(text: &str) -> Result<Self, CliError> {
        let bad = |why: &str| CliError::invalid(format!("--shard {text}"), why.to_owned());
        let (k, m) = text
            .split_once('/')
            .ok_or_else(|| bad("give K/M: shard K (0 ≤ K < M) of M, e.g. 0/4"))?;
        let (Ok(k), Ok(m)) = (k.trim().parse::<u64>(), m.trim().parse::<u64>()) else {
            return Err(bad(
                "K and M must be unsigned integers below 2^64, e.g. 0/4",
            ));
        };
        if m == 0 || k >= m {
            return Err(bad("want 0 ≤ K < M (shards are numbered from 0), e.g. 0/4"));
        }
        Ok(Self { k, m })
    }

    /// The text `K/M`.
    pub fn text(&self) -> String {
        format!("{}/{}", self.k, self.m)
    }
}

/// Options of `rbsm ensemble`.
#[derive(Debug, Clone)]
pub struct EnsembleOptions {
    /// The seeds.
    pub seeds: SeedRange,
    /// Kinematics to run instead of the case's `[kinematics] ids`.
    pub kinematics: Option<Vec<String>>,
    /// Worker threads (default: rayon's, one per core).
    pub jobs: Option<usize>,
    /// Run only this shard of the seeds.
    pub shard: Option<Shard>,
    /// No progress on stderr.
    pub quiet: bool,
    /// Seeds made to fail before their mesh is built (fault-injection tests; empty in use).
    pub fail_seeds: Vec<u64>,
}

/// Columns of `failures.csv`.
pub const FAILURES_HEADER: [&str; 2] = ["seed", "error"];

/// Columns of `ensemble.csv`.
pub const ENSEMBLE_HEADER: [&str; 12] = [
    "model",
    "quantity",
    "n",
    "mean",
    "std",
    "ci95_low",
    "ci95_high",
    "min",
    "max",
    "q05",
    "q95",
    "n_missing",
];

/// `summary.json` of an ensemble or merge folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnsembleSummary {
    /// `rbsm`.
    pub program: String,
    /// Its version.
    pub version: String,
    /// `ensemble` or `merge`.
    pub command: String,
    /// The case file as given.
    pub case_file: String,
    /// FNV-1a (64 bits, hex) of the resolved case without its seed, as JSON.
    pub case_hash: String,
    /// The whole seed list.
    pub seeds: SeedRange,
    /// The shard run (`None` for all seeds, and for a merge).
    pub shard: Option<Shard>,
    /// The number of shards a merge combined (1 for a single ensemble run).
    pub shards: u64,
    /// The kinematics, in order.
    pub kinematics: Vec<String>,
    /// The columns of `runs.csv`.
    pub columns: Vec<String>,
    /// The seeds whose rows are in `runs.csv`, in list order.
    pub seeds_done: Vec<u64>,
    /// Failed seeds and their errors.
    pub failures: Vec<Failure>,
    /// Worker threads (`ensemble` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jobs: Option<usize>,
    /// Wall-clock seconds (`ensemble` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub total_seconds: Option<f64>,
    /// The resolved case (its seed is the case file's).
    pub resolved_case: Case,
}

/// A failed seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// The seed.
    pub seed: u64,
    /// The error message.
    pub error: String,
}

/// One row of `runs.csv`: a seed solved with one kinematics.
#[derive(Debug, Clone, PartialEq)]
struct Row {
    seed: u64,
    model: String,
    /// One value per column after `seed,model` (`None`: empty, e.g. θ for a kinematics
    /// without rotations).
    values: Vec<Option<f64>>,
}

/// The columns of `runs.csv` after `seed,model`, and what fills them.
struct Layout {
    names: Vec<String>,
    /// Integer columns (written without exponent).
    integer: Vec<bool>,
    reactions: Vec<(usize, Component)>,
    probes: Vec<Point2>,
    reference: Option<Reference>,
    /// Interior: farther than this from the boundary (mm).
    interior_mm: f64,
}

enum Reference {
    Uniform([f64; 3]),
    Kirsch { centre: Point2, field: Kirsch },
    Lame { centre: Point2, field: Lame },
}

impl Reference {
    fn sigma(&self, x: Point2) -> [f64; 3] {
        match self {
            Reference::Uniform(s) => *s,
            Reference::Kirsch { centre, field } => {
                let s = field.stress_clamped(x.x - centre.x, x.y - centre.y);
                [s.xx, s.yy, s.xy]
            }
            Reference::Lame { centre, field } => {
                let s = field.stress(x.x - centre.x, x.y - centre.y);
                [s.xx, s.yy, s.xy]
            }
        }
    }
}

const COMPONENTS: [&str; 3] = ["sigma_xx", "sigma_yy", "sigma_xy"];
const STATS: [&str; 4] = ["mean", "std", "min", "max"];
const REGIONS: [(&str, bool); 2] = [("", false), ("interior_", true)];

fn component_name(c: Component) -> &'static str {
    c.name()
}

impl Layout {
    fn new(case: &Case) -> Result<Self, CliError> {
        let mut names: Vec<String> = vec!["cells".into(), "dofs".into()];
        let mut integer = vec![true, true];
        let mut reactions = Vec::new();
        for (k, c) in case.conditions.iter().enumerate() {
            let comps: Vec<Component> = match c {
                ConditionSpec::Displacement { u, v, theta, .. } => [
                    (u.is_some(), Component::U),
                    (v.is_some(), Component::V),
                    (theta.is_some(), Component::Theta),
                ]
                .into_iter()
                .filter_map(|(on, c)| on.then_some(c))
                .collect(),
                ConditionSpec::Affine { components, .. } => components
                    .iter()
                    .map(|c| match c {
                        UvComponent::U => Component::U,
                        UvComponent::V => Component::V,
                    })
                    .collect(),
                ConditionSpec::Radial { .. } => vec![Component::U, Component::V],
                _ => Vec::new(),
            };
            let on = c.on().unwrap_or("point");
            for comp in comps {
                names.push(format!(
                    "reaction_c{k}_{on}_{}_{}",
                    component_name(comp),
                    if comp == Component::Theta { "nmm" } else { "n" }
                ));
                integer.push(false);
                reactions.push((k, comp));
            }
        }
        for (prefix, _) in REGIONS {
            names.push(format!("{prefix}n_cp"));
            integer.push(true);
            for comp in COMPONENTS {
                for stat in STATS {
                    names.push(format!("{prefix}{comp}_{stat}_mpa"));
                    integer.push(false);
                }
            }
        }
        let spec = case.ensemble.clone();
        let probes: Vec<Point2> = spec
            .as_ref()
            .map(|e| e.probes.iter().map(|p| Point2::new(p[0], p[1])).collect())
            .unwrap_or_default();
        for (k, p) in probes.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(CliError::invalid(
                    format!("[ensemble] probes[{k}]"),
                    format!("{} must be finite (mm)", crate::num::xy([p.x, p.y])),
                ));
            }
            for c in ["u", "v"] {
                names.push(format!("probe{k}_{c}_mm"));
                integer.push(false);
            }
        }
        let distance = spec.as_ref().map_or(2.0, |e| e.boundary_distance);
        if !(distance.is_finite() && distance >= 0.0) {
            return Err(CliError::invalid(
                "[ensemble] boundary_distance",
                format!(
                    "{} must be finite and >= 0 (in units of s)",
                    crate::num::g(distance)
                ),
            ));
        }
        let reference = match spec.as_ref().and_then(|e| e.reference.clone()) {
            None => None,
            Some(ReferenceSpec::Uniform { sigma }) => {
                if sigma.iter().any(|s| !s.is_finite()) {
                    return Err(CliError::invalid(
                        "[ensemble] reference",
                        format!("sigma = {} must be finite (MPa)", crate::num::list(&sigma)),
                    ));
                }
                Some(Reference::Uniform(sigma))
            }
            Some(ReferenceSpec::Kirsch {
                centre,
                radius,
                remote,
                load,
            }) => {
                let load = match load {
                    KirschLoadSpec::UniaxialX => KirschLoad::UniaxialX,
                    KirschLoadSpec::UniaxialY => KirschLoad::UniaxialY,
                    KirschLoadSpec::EqualBiaxial => KirschLoad::EqualBiaxial,
                };
                let field = Kirsch::try_new(radius, remote, load).map_err(|e| {
                    CliError::invalid("[ensemble] reference (kirsch)", e.to_string())
                })?;
                if !(centre[0].is_finite() && centre[1].is_finite()) {
                    return Err(CliError::invalid(
                        "[ensemble] reference (kirsch)",
                        format!("centre = {} must be finite (mm)", crate::num::xy(centre)),
                    ));
                }
                Some(Reference::Kirsch {
                    centre: Point2::new(centre[0], centre[1]),
                    field,
                })
            }
            Some(ReferenceSpec::Lame {
                centre,
                inner_radius,
                outer_radius,
                p_inner,
                p_outer,
            }) => {
                let field = Lame::try_new(inner_radius, outer_radius, p_inner, p_outer)
                    .map_err(|e| CliError::invalid("[ensemble] reference (lame)", e.to_string()))?;
                if !(centre[0].is_finite() && centre[1].is_finite()) {
                    return Err(CliError::invalid(
                        "[ensemble] reference (lame)",
                        format!("centre = {} must be finite (mm)", crate::num::xy(centre)),
                    ));
                }
                Some(Reference::Lame {
                    centre: Point2::new(centre[0], centre[1]),
                    field,
                })
            }
        };
        if reference.is_some() {
            for (prefix, _) in REGIONS {
                for comp in COMPONENTS {
                    names.push(format!("{prefix}rms_error_{comp}_mpa"));
                    integer.push(false);
                }
            }
        }
        Ok(Self {
            names,
            integer,
            reactions,
            probes,
            reference,
            interior_mm: distance * case.tessellation.s(),
        })
    }
}

/// FNV-1a, 64 bits: a hash whose value is fixed by its definition (std's hasher is not).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The hash of a resolved case without its seed.
fn case_hash(case: &Case) -> Result<String, CliError> {
    let mut c = case.clone();
    if let TessellationSpec::Random { seed, .. } = &mut c.tessellation {
        *seed = 0;
    }
    let json = serde_json::to_string(&c)
        .map_err(|e| CliError::invalid("the resolved case", format!("cannot be hashed: {e}")))?;
    Ok(format!("{:016x}", fnv1a(json.as_bytes())))
}

/// Solves one seed with every kinematics: one row per kinematics.
fn run_seed(base: &Case, layout: &Layout, seed: u64) -> Result<Vec<Row>, CliError> {
    let mut case = base.clone();
    if let TessellationSpec::Random { seed: s, .. } = &mut case.tessellation {
        *s = seed;
    }
    let problem = Problem::try_new(&case, None)?;
    let progress = Progress::new(false);
    let mut phases = Phases::new(&progress);
    let (tess, applied, bcs, _) = build(&problem, Stage::Run, &mut phases)?;
    let mut rows = Vec::with_capacity(problem.models.len());
    for (kin, bcs) in problem.models.iter().zip(&bcs) {
        let kin = kin.as_ref();
        let (sol, summary) = solve_linear(kin, &tess, &problem.law, bcs, &progress)?;
        let mut v: Vec<Option<f64>> = Vec::with_capacity(layout.names.len());
        v.push(Some(tess.cell_count() as f64));
        v.push(Some(summary.dofs as f64));
        for (k, comp) in &layout.reactions {
            let a = applied
                .iter()
                .find(|a| a.index == *k)
                .expect("every displacement condition is applied");
            v.push(
                kin.dof_components()
                    .contains(comp)
                    .then(|| sol.reaction(&a.cells, *comp)),
            );
        }
        let cps = kin.contact_points(&tess);
        let states: Vec<[f64; 3]> = cps
            .iter()
            .map(|cp| kin.cp_state(&tess, &problem.law, cp, &sol.q).sigma_xy)
            .collect();
        let interior: Vec<bool> = cps
            .iter()
            .map(|cp| tess.signed_distance(cp.x) > layout.interior_mm)
            .collect();
        for (_, only_interior) in REGIONS {
            let keep = |i: usize| !only_interior || interior[i];
            let n = (0..cps.len()).filter(|&i| keep(i)).count();
            v.push(Some(n as f64));
            for c in 0..3 {
                let values: Vec<f64> = (0..cps.len())
                    .filter(|&i| keep(i))
                    .map(|i| states[i][c])
                    .collect();
                match rbsm_statistics::Population::of(&values) {
                    Some(s) => v.extend([s.mean, s.std, s.min, s.max].map(Some)),
                    None => v.extend([None; 4]),
                }
            }
        }
        for p in &layout.probes {
            let c = tess.nearest_cell(*p, None).unwrap_or(CellId(0));
            v.push(Some(sol.value(c, Component::U)));
            v.push(Some(sol.value(c, Component::V)));
        }
        if let Some(r) = &layout.reference {
            let refs: Vec<[f64; 3]> = cps.iter().map(|cp| r.sigma(cp.x)).collect();
            for (_, only_interior) in REGIONS {
                for c in 0..3 {
                    let e = rbsm_statistics::ErrorStats::of(
                        (0..cps.len())
                            .filter(|&i| !only_interior || interior[i])
                            .map(|i| (states[i][c], refs[i][c])),
                    );
                    v.push(e.map(|e| e.rms));
                }
            }
        }
        debug_assert_eq!(v.len(), layout.names.len());
        rows.push(Row {
            seed,
            model: kin.id().to_owned(),
            values: v.into_iter().map(|x| x.filter(|x| x.is_finite())).collect(),
        });
    }
    Ok(rows)
}

/// Progress on stderr: seeds done out of the total and the estimated time left, at most twice a
/// second and once at the end.
struct SeedProgress {
    enabled: bool,
    total: usize,
    done: AtomicUsize,
    start: Instant,
    last: Mutex<f64>,
}

impl SeedProgress {
    fn tick(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if !self.enabled {
            return;
        }
        let t = self.start.elapsed().as_secs_f64();
        let mut last = self.last.lock().unwrap_or_else(|p| p.into_inner());
        if done < self.total && t - *last < 0.5 {
            return;
        }
        *last = t;
        let left = t / done as f64 * (self.total - done) as f64;
        eprintln!(
            "rbsm ensemble: {done}/{} seeds done, {t:.1} s elapsed, about {left:.1} s left",
            self.total
        );
    }
}

fn fields(layout_integer: &[bool], r: &Row) -> Vec<Field> {
    // As text: a seed above 2^63 is no i64.
    let mut f = vec![
        Field::from(r.seed.to_string()),
        Field::from(r.model.as_str()),
    ];
    for (v, int) in r.values.iter().zip(layout_integer) {
        f.push(match v {
            None => Field::Empty,
            Some(x) if *int => Field::from(*x as usize),
            Some(x) => Field::Exact(*x),
        });
    }
    f
}

/// The `ensemble.csv` table of rows in seed order.
fn ensemble_table(
    kinematics: &[String],
    columns: &[String],
    rows: &[Row],
) -> Result<CsvTable, CliError> {
    let mut t = CsvTable::new(&ENSEMBLE_HEADER);
    for model in kinematics {
        let mine: Vec<&Row> = rows.iter().filter(|r| &r.model == model).collect();
        for (c, name) in columns.iter().enumerate() {
            let values: Vec<f64> = mine.iter().filter_map(|r| r.values[c]).collect();
            let missing = mine.len() - values.len();
            let s = Summary::of(&values);
            let opt = |x: Option<f64>| x.map_or(Field::Empty, Field::from);
            t.push(
                "ensemble.csv",
                vec![
                    model.as_str().into(),
                    name.as_str().into(),
                    values.len().into(),
                    opt(s.map(|s| s.mean)),
                    opt(s.and_then(|s| s.std)),
                    opt(s.and_then(|s| s.ci95.map(|c| c.0))),
                    opt(s.and_then(|s| s.ci95.map(|c| c.1))),
                    opt(s.map(|s| s.min)),
                    opt(s.map(|s| s.max)),
                    opt(s.map(|s| s.q05)),
                    opt(s.map(|s| s.q95)),
                    missing.into(),
                ],
            )?;
        }
    }
    Ok(t)
}

/// Writes `runs.csv`, `ensemble.csv`, `failures.csv` and `summary.json` into `folder` and
/// commits it.
fn write_outputs(
    folder: OutputFolder,
    summary: &EnsembleSummary,
    integer: &[bool],
    rows: &[Row],
) -> Result<PathBuf, CliError> {
    let mut header = vec!["seed".to_owned(), "model".to_owned()];
    header.extend(summary.columns.iter().cloned());
    let mut runs = CsvTable::new(&header);
    for r in rows {
        runs.push("runs.csv", fields(integer, r))?;
    }
    folder.write_file("runs.csv", runs.as_str().as_bytes())?;
    let table = ensemble_table(&summary.kinematics, &summary.columns, rows)?;
    folder.write_file("ensemble.csv", table.as_str().as_bytes())?;
    let mut failures = CsvTable::new(&FAILURES_HEADER);
    for f in &summary.failures {
        failures.push(
            "failures.csv",
            vec![f.seed.to_string().into(), f.error.as_str().into()],
        )?;
    }
    folder.write_file("failures.csv", failures.as_str().as_bytes())?;
    let mut text = serde_json::to_string_pretty(summary)
        .map_err(|e| CliError::output(folder.target().join("summary.json"), e))?;
    text.push('\n');
    folder.write_file("summary.json", text.as_bytes())?;
    folder.commit()
}

/// The bytes one (seed, kinematics) pair holds until the outputs are written, per column of
/// `runs.csv`: its value (16 bytes), its copy in the column summaries (8), its text in `runs.csv`
/// (about 24); and per pair, the row's own allocations and the seed in `summary.json`.
const ROW_BYTES_PER_COLUMN: f64 = 48.0;
/// See [`ROW_BYTES_PER_COLUMN`].
const ROW_BYTES: f64 = 160.0;

/// The worker threads of an ensemble: `--jobs` (default one per core), at most one per core and
/// one per seed, and as many as the memory left holds seeds solved at once (each needs the
/// memory estimate of one run of the case); a notice on stderr when `--jobs` is lowered.
///
/// # Errors
/// [`CliError::TooLarge`] if the rows of all the seeds, or one seed's solve beside them, exceed
/// the memory left.
fn ensemble_jobs(
    case_path: &Path,
    per_seed: f64,
    resolved: &Case,
    layout: &Layout,
    opts: &EnsembleOptions,
    total: u128,
) -> Result<usize, CliError> {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    let kinematics = resolved.kinematics.ids.len() as f64;
    let rows_mb = total as f64
        * kinematics
        * (ROW_BYTES + ROW_BYTES_PER_COLUMN * (layout.names.len() + 2) as f64)
        / 1048576.0;
    let seeds_text = match opts.shard {
        Some(sh) => format!(
            "{total} seeds (shard {} of {} seeds) × {kinematics} kinematics",
            sh.text(),
            opts.seeds.len()
        ),
        None => format!("{total} seeds × {kinematics} kinematics"),
    };
    let advice = format!(
        "run fewer seeds (`--seeds {}..{}` is {} of them), or split them into shards (`--shard K/M`) run one after the other and joined by `rbsm merge`",
        opts.seeds.first,
        opts.seeds.last,
        opts.seeds.len()
    );
    let available = memory::check_mb(
        format!("the rows of {seeds_text}"),
        memory::BASE_MB + rows_mb + per_seed,
        1,
        false,
        &advice,
    )?;
    let asked = opts.jobs.unwrap_or(cores);
    let mut jobs = asked
        .min(cores)
        .min(usize::try_from(total).unwrap_or(usize::MAX))
        .max(1);
    if let Some(available) = available {
        // As many seeds at once as the memory holds, beside the rows.
        while jobs > 1
            && memory::BASE_MB + rows_mb + jobs as f64 * per_seed
                > memory::budget(jobs).map_or(available, |b| b.available_mb)
        {
            jobs -= 1;
        }
        memory::check_mb(
            format!("{seeds_text} (one seed solved at a time)"),
            memory::BASE_MB + rows_mb + per_seed,
            1,
            false,
            "use a larger mean cell size s",
        )?;
    }
    if let Some(j) = opts.jobs
        && j > jobs
    {
        let why = if j > cores && jobs == cores.min(j) {
            format!("this machine has {cores} cores")
        } else if u128::from(j as u64) > total && jobs as u128 == total {
            format!("there are {total} seeds")
        } else {
            format!(
                "the memory left holds {jobs} seeds solved at once (about {} MB each)",
                crate::num::g(per_seed.ceil())
            )
        };
        eprintln!(
            "rbsm ensemble {}: --jobs {j} lowered to {jobs}: {why}",
            case_path.display()
        );
    }
    Ok(jobs)
}

/// `rbsm ensemble`: the case over the seeds (or one shard of them); see the module docs.
///
/// # Errors
/// Validation errors of the case or of the options (a case whose tessellation is not random, an
/// empty shard), [`CliError::Output`] for an unwritable folder (before any seed runs),
/// [`CliError::SeedsFailed`] after the outputs were written if some seeds failed.
pub fn ensemble(
    case_path: &Path,
    out: &Path,
    opts: &EnsembleOptions,
) -> Result<crate::Report, CliError> {
    let start = Instant::now();
    let text = std::fs::read_to_string(case_path).map_err(|source| CliError::Read {
        path: case_path.to_path_buf(),
        source,
    })?;
    let mut case = Case::from_toml(&text, &case_path.display().to_string())?;
    if !matches!(case.tessellation, TessellationSpec::Random { .. }) {
        return Err(CliError::invalid(
            "[tessellation] kind",
            "an ensemble replaces the seed of a random tessellation; use kind = \"random\"",
        ));
    }
    if !case.analysis.is_linear() {
        return Err(CliError::invalid(
            "[analysis] kind",
            "an ensemble solves linear cases only; remove [analysis] or use kind = \"linear\"",
        ));
    }
    let case_dir = case_path.parent().unwrap_or_else(|| Path::new(""));
    case.read_points(case_dir)?;
    // Validates everything the case says (before any folder or mesh), with the kinematics
    // override, and gives the resolved case.
    // One seed's solve: the memory estimate of the case's most demanding kinematics.
    let mut per_seed = 0.0;
    let problem = Problem::try_new_gated(&case, opts.kinematics.as_deref(), |c, models| {
        let fp = models
            .iter()
            .map(|m| memory::footprint(m.as_ref(), c.material.nu))
            .max_by(|a, b| a.bytes_per_cell.total_cmp(&b.bytes_per_cell))
            .unwrap_or(memory::GEOMETRY);
        let cells = c.estimated_cells();
        // Refuses what no machine could number, and a seed larger than the memory left.
        per_seed = memory::check(cells, fp, 0.0, false)?.estimate_mb - memory::BASE_MB;
        Ok(())
    })?;
    let resolved = problem.case.clone();
    drop(problem);
    let layout = Layout::new(&resolved)?;
    let total = opts.seeds.shard_len(opts.shard);
    if total == 0 {
        let sh = opts.shard.expect("only a shard can be empty");
        return Err(CliError::invalid(
            format!("--shard {}", sh.text()),
            format!(
                "the shard has no seeds: {} holds {} seeds, fewer than {} shards; use at most {} shards",
                opts.seeds.text(),
                opts.seeds.len(),
                sh.m,
                opts.seeds.len()
            ),
        ));
    }
    if opts.jobs == Some(0) {
        return Err(CliError::invalid("--jobs 0", "want at least 1 job"));
    }
    let jobs = ensemble_jobs(case_path, per_seed, &resolved, &layout, opts, total)?;
    let seeds: Vec<u64> = opts.seeds.shard_seeds(opts.shard).collect();
    let folder = OutputFolder::create(out)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| CliError::invalid(format!("--jobs {jobs}"), e.to_string()))?;
    let progress = SeedProgress {
        enabled: !opts.quiet,
        total: seeds.len(),
        done: AtomicUsize::new(0),
        start,
        last: Mutex::new(0.0),
    };
    let results: Vec<Result<Vec<Row>, CliError>> = pool.install(|| {
        seeds
            .par_iter()
            .map(|&seed| {
                let r = if opts.fail_seeds.contains(&seed) {
                    Err(CliError::invalid(
                        "fault injection",
                        format!("seed {seed} made to fail"),
                    ))
                } else {
                    run_seed(&resolved, &layout, seed)
                };
                progress.tick();
                r
            })
            .collect()
    });
    let jobs = pool.current_num_threads();
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    let mut seeds_done = Vec::new();
    for (seed, r) in seeds.iter().zip(results) {
        match r {
            Ok(r) => {
                rows.extend(r);
                seeds_done.push(*seed);
            }
            Err(e) => {
                if !opts.quiet {
                    eprintln!("rbsm ensemble: seed {seed} failed: {e}");
                }
                failures.push(Failure {
                    seed: *seed,
                    error: e.to_string(),
                });
            }
        }
    }
    let summary = EnsembleSummary {
        program: "rbsm".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        command: "ensemble".into(),
        case_file: case_path.display().to_string(),
        case_hash: case_hash(&resolved)?,
        seeds: opts.seeds,
        shard: opts.shard,
        shards: 1,
        kinematics: resolved.kinematics.ids.clone(),
        columns: layout.names.clone(),
        seeds_done,
        failures,
        jobs: Some(jobs),
        total_seconds: Some(start.elapsed().as_secs_f64()),
        resolved_case: resolved,
    };
    let target = write_outputs(folder, &summary, &layout.integer, &rows)?;
    finish(&summary, target, seeds.len())
}

fn finish(
    summary: &EnsembleSummary,
    target: PathBuf,
    total: usize,
) -> Result<crate::Report, CliError> {
    if let Some(first) = summary.failures.first() {
        return Err(CliError::SeedsFailed {
            failed: summary
                .failures
                .iter()
                .map(|f| (f.seed, f.error.clone()))
                .collect(),
            total,
            first_seed: first.seed,
            first_error: first.error.clone(),
            folder: target,
        });
    }
    Ok(crate::Report {
        lines: vec![format!(
            "{} seeds × {} kinematics{}; wrote {}",
            summary.seeds_done.len(),
            summary.kinematics.len(),
            summary
                .total_seconds
                .map_or(String::new(), |t| format!(" in {t:.2} s")),
            target.display()
        )],
        folder: Some(target),
    })
}

/// A shard folder read back.
struct ShardRead {
    path: PathBuf,
    summary: EnsembleSummary,
    rows: Vec<Row>,
}

fn read_shard(path: &Path) -> Result<ShardRead, CliError> {
    let bad = |why: String| CliError::Merge {
        shard: path.to_path_buf(),
        why,
    };
    let json = std::fs::read_to_string(path.join("summary.json")).map_err(|e| {
        bad(format!(
            "no readable summary.json ({e}); is it an `rbsm ensemble` folder?"
        ))
    })?;
    let summary: EnsembleSummary = serde_json::from_str(&json)
        .map_err(|e| bad(format!("summary.json is not an ensemble summary: {e}")))?;
    let bytes = std::fs::read(path.join("runs.csv"))
        .map_err(|e| bad(format!("no readable runs.csv ({e})")))?;
    let records = rbsm_io::read_records("runs.csv", &bytes).map_err(|e| bad(e.to_string()))?;
    let mut want = vec!["seed".to_owned(), "model".to_owned()];
    want.extend(summary.columns.iter().cloned());
    match records.first() {
        Some(h) if *h == want => {}
        _ => {
            return Err(bad(
                "runs.csv's header differs from the columns in summary.json".into(),
            ));
        }
    }
    let mut rows = Vec::new();
    for (k, r) in records[1..].iter().enumerate() {
        let line = k + 2;
        let seed = r[0].parse::<u64>().map_err(|_| {
            bad(format!(
                "runs.csv line {line}: seed `{}` is not an integer",
                r[0]
            ))
        })?;
        let mut values = Vec::with_capacity(r.len() - 2);
        for (c, f) in r[2..].iter().enumerate() {
            values.push(if f.is_empty() {
                None
            } else {
                Some(f.parse::<f64>().map_err(|_| {
                    bad(format!(
                        "runs.csv line {line}, column `{}`: `{f}` is not a number",
                        summary.columns[c]
                    ))
                })?)
            });
        }
        rows.push(Row {
            seed,
            model: r[1].clone(),
            values,
        });
    }
    Ok(ShardRead {
        path: path.to_path_buf(),
        summary,
        rows,
    })
}

/// `rbsm merge`: combines the shard folders of one ensemble into the folder that one process
/// over all seeds writes (`runs.csv`, `ensemble.csv` and `failures.csv` identical, byte for
/// byte; `summary.json` says `merge`).
///
/// # Errors
/// [`CliError::Merge`] naming the shard: not an ensemble folder, another case (hash), version,
/// seed list, shard count, kinematics or columns, a shard given twice or missing;
/// [`CliError::Output`]; [`CliError::SeedsFailed`] (after writing) if a shard had failures.
pub fn merge(shards: &[PathBuf], out: &Path) -> Result<crate::Report, CliError> {
    let Some(first_path) = shards.first() else {
        return Err(CliError::invalid(
            "rbsm merge",
            "name at least one shard folder",
        ));
    };
    let read: Vec<ShardRead> = shards
        .iter()
        .map(|p| read_shard(p))
        .collect::<Result<_, _>>()?;
    let a = &read[0].summary;
    let m = a.shard.map_or(1, |s| s.m);
    if m > shards.len() as u64 {
        // Also keeps a corrupt `m` from sizing the list below.
        return Err(CliError::Merge {
            shard: first_path.clone(),
            why: format!(
                "it is one of {m} shards, but {} folders are given: {} shards missing; merge needs all {m}",
                shards.len(),
                m - shards.len() as u64
            ),
        });
    }
    let mut seen: Vec<Option<&Path>> = vec![None; m as usize];
    for s in &read {
        let b = &s.summary;
        let bad = |why: String| CliError::Merge {
            shard: s.path.clone(),
            why,
        };
        let against = first_path.display();
        if b.version != a.version {
            return Err(bad(format!(
                "written by rbsm {}, `{against}` by rbsm {}",
                b.version, a.version
            )));
        }
        if b.kinematics != a.kinematics {
            return Err(bad(format!(
                "other kinematics: {} against {} of `{against}`",
                b.kinematics.join(","),
                a.kinematics.join(",")
            )));
        }
        if b.case_hash != a.case_hash {
            return Err(bad(format!(
                "another case: resolved-case hash {} against {} of `{against}`",
                b.case_hash, a.case_hash
            )));
        }
        if b.seeds != a.seeds {
            return Err(bad(format!(
                "another seed list: {} against {} of `{against}`",
                b.seeds.text(),
                a.seeds.text()
            )));
        }
        if b.columns != a.columns {
            return Err(bad(format!("other columns than `{against}`")));
        }
        if b.command != "ensemble" {
            return Err(bad(format!(
                "a `{}` folder; merge the shard folders themselves",
                b.command
            )));
        }
        let (k, bm) = b.shard.map_or((0, 1), |s| (s.k, s.m));
        if bm != m {
            return Err(bad(format!(
                "shard {k}/{bm}, but `{against}` is one of {m} shards"
            )));
        }
        if k >= m {
            return Err(bad(format!(
                "summary.json names shard {k}/{m}: a shard is numbered from 0 to {}",
                m - 1
            )));
        }
        if let Some(p) = seen[k as usize] {
            return Err(bad(format!(
                "shard {k}/{m} is given twice (also `{}`)",
                p.display()
            )));
        }
        seen[k as usize] = Some(&s.path);
    }
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, p)| p.is_none())
        .map(|(k, _)| format!("{k}/{m}"))
        .collect();
    if !missing.is_empty() {
        return Err(CliError::Merge {
            shard: first_path.clone(),
            why: format!(
                "shard(s) {} missing; merge needs all {m}",
                missing.join(", ")
            ),
        });
    }
    let folder = OutputFolder::create(out)?;
    // Back into seed order, kinematics in case order within a seed.
    let seeds = a.seeds;
    let kin = a.kinematics.clone();
    let mut rows: Vec<Row> = read.iter().flat_map(|s| s.rows.iter().cloned()).collect();
    rows.sort_by_key(|r| (r.seed, kin.iter().position(|k| *k == r.model)));
    let mut seeds_done: Vec<u64> = read
        .iter()
        .flat_map(|s| s.summary.seeds_done.iter().copied())
        .collect();
    seeds_done.sort_unstable();
    let mut failures: Vec<Failure> = read
        .iter()
        .flat_map(|s| s.summary.failures.iter().cloned())
        .collect();
    failures.sort_by_key(|f| f.seed);
    let integer = integer_columns(&a.columns);
    let summary = EnsembleSummary {
        program: a.program.clone(),
        version: a.version.clone(),
        command: "merge".into(),
        case_file: a.case_file.clone(),
        case_hash: a.case_hash.clone(),
        seeds,
        shard: None,
        shards: m,
        kinematics: kin,
        columns: a.columns.clone(),
        seeds_done,
        failures,
        jobs: None,
        total_seconds: None,
        resolved_case: a.resolved_case.clone(),
    };
    let target = write_outputs(folder, &summary, &integer, &rows)?;
    finish(&summary, target, seeds_done_total(&summary))
}

/// The seeds a merged summary covers: those done and those failed.
fn seeds_done_total(summary: &EnsembleSummary) -> usize {
    summary.seeds_done.len() + summary.failures.len()
}

/// Which columns hold counts (the layout's integer columns, recognised by name).
fn integer_columns(columns: &[String]) -> Vec<bool> {
    columns
        .iter()
        .map(|c| matches!(c.as_str(), "cells" | "dofs" | "n_cp" | "interior_n_cp"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_ranges_and_shards_parse_or_name_the_bad_text() {
        assert_eq!(SeedRange::parse("1..100").unwrap().len(), 100);
        assert_eq!(SeedRange::parse("3..=3").unwrap().len(), 1);
        assert_eq!(
            SeedRange::parse("7").unwrap(),
            SeedRange { first: 7, last: 7 }
        );
        for (text, want) in [
            ("", "empty"),
            ("5..2", "reversed"),
            ("a..3", "`a` is not"),
            ("1..", "`` is not"),
        ] {
            let e = SeedRange::parse(text).unwrap_err().to_string();
            assert!(e.contains(want) && e.contains("--seeds"), "{text}: {e}");
        }
        assert_eq!(Shard::parse("2/4").unwrap(), Shard { k: 2, m: 4 });
        for text in ["4/4", "1/0", "x/2", "3"] {
            let e = Shard::parse(text).unwrap_err().to_string();
            assert!(e.contains(&format!("--shard {text}")), "{e}");
        }
    }

    #[test]
    fn the_hash_is_fixed_by_its_definition() {
        // FNV-1a 64 of "a" (the published test vector).
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
    }

    #[test]
    fn integer_columns_are_the_layouts() {
        let case = Case::from_toml(
            "[material]\nE = 1.0\nnu = 0.2\nhypothesis = \"plane-stress\"\n[domain]\nkind = \"rectangle\"\nmin = [0.0, 0.0]\nmax = [10.0, 10.0]\n[tessellation]\nkind = \"random\"\ns = 2.0\n[[conditions]]\nkind = \"displacement\"\non = \"bottom\"\nv = 0.0\n",
            "t.toml",
        )
        .unwrap();
        let l = Layout::new(&case).unwrap();
        assert_eq!(integer_columns(&l.names), l.integer);
        assert!(l.names.contains(&"reaction_c0_bottom_v_n".to_owned()));
    }
}
