//! The fracture benchmarks of rigid-body-spring models, every kinematics that carries a damage
//! law on one tessellation per specimen and seed.
//!
//! Units: N, mm, MPa. Plane stress; the common material (unless a study varies it) is
//! $E = 30\,000$ MPa, $\nu = 0.2$, $f_t = 3$ MPa, $G_F = 0.1$ N/mm, exponential softening,
//! $\mathrm{coh} = 2$, $\mathrm{ec} = 10$ ([`Material::concrete`]). The law at the contact
//! points and how each kinematics carries it are `rbsm-material::damage` and
//! `rbsm-kinematics::cracking`; the curves are traced by sequentially linear analysis
//! (`rbsm_cracking::sequential`): every CP follows a saw-tooth of the law, each *event* damages the
//! one CP that reaches its tooth's strength first at the current load factor, so that snap-backs
//! need no path control and every event is an exactly balanced linear state
//! ($W = U + D$ checked at every event, [`FractureRun::worst_balance`]).
//!
//! # The specimens
//! | module | specimen | loading | reported load $P$ | reported displacement |
//! |---|---|---|---|---|
//! | [`brazilian`] | disc of diameter $D$ | the rim nuclei within two arcs of half-angle $\alpha$ about the poles moved towards the centre (rigid, frictionless platens) | the top platen's force | the horizontal opening of the two equator nuclei |
//! | [`beam`] | notched three-point-bending beam | the top nuclei within $\pm s$ of mid-span moved down | the loaded nuclei's force | the crack-mouth opening (CMOD) |
//! | [`strip`] | double-edge-notched tension strip | the top nuclei moved up, the bottom held | the top's force | the top's displacement |
//! | [`nooru_mohamed`] | Nooru-Mohamed's double-edge-notched 200 mm square, path 4b | a shear force held on the upper left side, then the top moved up (non-proportional) | the top's force | the top's displacement |
//! | [`splitting`] | the disc under ASTM C496's bearing strips, a law with friction | the rim nuclei under the strips moved towards the centre | the top strip's force | as the disc |
//! | [`lpanel`] | Winkler's L-shaped panel | the nuclei under a plate on the arm moved up, the leg's bottom clamped | the plate's force | the displacement at the load |
//! | [`meso`] | the notched beam with aggregates, mortar and a weak interface, beside its homogeneous model | as [`beam`] | as [`beam`] | as [`beam`] |
//!
//! [`studies`] runs them over sizes, seeds and kinematics and writes their CSV files,
//! [`figures`] draws the figures from those files, [`cache`] keeps each finished run so that
//! an interrupted study resumes; the binary `fracture` (`cargo xtask reproduce --only
//! fracture`) does all three.
//!
//! This is not the paper crate (`rbsm-paper-safarnejad2016`): that crate holds the paper's
//! elastic artefacts and the paper's own numbers beside them; these benchmarks are the field's,
//! not the paper's, and need the cracking machinery only.

#![warn(missing_docs)]

pub mod beam;
pub mod brazilian;
pub mod cache;
pub mod figures;
pub mod lpanel;
pub mod meso;
pub mod nooru_mohamed;
pub mod splitting;
pub mod strip;
pub mod studies;

use rbsm_cracking::incremental::IncrementalError;
use rbsm_cracking::sequential::{self, ConstantLoad, SequentialOptions};
use rbsm_geometry::{CellId, GeometryError, Point2, Tessellation};
use rbsm_kinematics::{Component, DofId, Kinematics, KinematicsError, lookup};
use rbsm_material::{DamageLaw, ElasticLaw, Hypothesis, MaterialError, Softening};
use rbsm_solver::{BoundaryConditions, SolverError};
use thiserror::Error;

/// The kinematics that carry a damage law, in the order the studies report them.
pub const CRACKING_KINEMATICS: [&str; 7] = [
    "spring-network",
    "rbsm",
    "fe-rbsm",
    "fe-rbsm-cb",
    "fe-rbsm-iso",
    "fe-rbsm-hybrid",
    "fe-rbsm-hybrid-tri",
];

/// The cracking kinematics that the studies run only where asked for by `--kinematics`, but
/// for the full variant's strips, discs and beams of `fe-rbsm-hybrid-tri`
/// ([`studies::HYBRID_FULL`]); the crack-band chapter of the docs
/// gives the other numbers and the commands that make them.
pub const OPT_IN_KINEMATICS: [&str; 2] = ["fe-rbsm-hybrid", "fe-rbsm-hybrid-tri"];

/// Why a benchmark could not be built or run.
#[non_exhaustive]
#[derive(Debug, Error)]
pub enum BenchmarkError {
    /// The specimen's domain or tessellation.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// The kinematics.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The material parameters.
    #[error(transparent)]
    Material(#[from] MaterialError),
    /// The boundary conditions.
    #[error(transparent)]
    Solver(#[from] SolverError),
    /// The sequentially linear run.
    #[error(transparent)]
    Run(#[from] IncrementalError),
    /// A specimen parameter out of its range, naming it.
    #[error("{name} = {value}: {why}")]
    Parameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        why: &'static str,
    },
    /// The aggregates of a mesostructure ([`meso`]).
    #[error(transparent)]
    Mesostructure(#[from] rbsm_geometry::aggregates::MesostructureError),
    /// Writing a CSV row.
    #[error("{0}")]
    Io(String),
    /// An unknown study name.
    #[error("unknown study `{0}` (known: brazilian, beam, tension, lpanel, meso)")]
    Study(String),
    /// A specimen whose tessellation lacks a nucleus the loading needs.
    #[error("the {specimen} has no nucleus {what}")]
    Specimen {
        /// The specimen.
        specimen: &'static str,
        /// The missing nucleus.
        what: String,
    },
}

/// Checks that a specimen parameter is finite and positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<(), BenchmarkError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(BenchmarkError::Parameter {
            name,
            value,
            why: "must be finite and positive",
        })
    }
}

/// The material of a study: elastic constants, thickness and the lattice damage law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus $E$ (MPa).
    pub e: f64,
    /// Poisson's ratio $\nu$.
    pub nu: f64,
    /// Thickness $t$ (mm).
    pub thickness: f64,
    /// Tensile strength $f_t$ (MPa).
    pub f_t: f64,
    /// Fracture energy $G_F$ (N/mm).
    pub g_f: f64,
    /// Shear-to-tension strength ratio.
    pub coh: f64,
    /// Compression-to-tension strength ratio.
    pub ec: f64,
    /// The softening branch.
    pub softening: Softening,
}

impl Material {
    /// The common material of the studies with thickness `thickness` (mm): $E = 30\,000$ MPa,
    /// $\nu = 0.2$, $f_t = 3$ MPa, $G_F = 0.1$ N/mm, coh = 2, ec = 10, exponential softening.
    pub fn concrete(thickness: f64) -> Self {
        Self {
            e: 30_000.0,
            nu: 0.2,
            thickness,
            f_t: 3.0,
            g_f: 0.1,
            coh: 2.0,
            ec: 10.0,
            softening: Softening::Exponential,
        }
    }

    /// The elastic law (plane stress) and the damage law.
    ///
    /// # Errors
    /// [`BenchmarkError::Material`] naming the bad parameter.
    pub fn laws(&self) -> Result<(ElasticLaw, DamageLaw), BenchmarkError> {
        Ok((
            ElasticLaw::try_new(self.e, self.nu, Hypothesis::PlaneStress, self.thickness)?,
            DamageLaw::try_new(self.f_t, self.g_f, self.coh, self.ec, self.softening)?,
        ))
    }
}

/// What a specimen prescribes for one kinematics: the boundary conditions at $\lambda = 1$ and
/// the DOF weights of the reported load (of the internal force: the reactions) and displacement.
#[derive(Debug, Clone)]
pub struct Loading {
    /// The conditions, scaled by the load factor.
    pub bcs: BoundaryConditions,
    /// $P = \sum_i w_i F_i$ over these `(DOF, weight)`.
    pub load: Vec<(DofId, f64)>,
    /// $\delta = \sum_i w_i q_i$ over these `(DOF, weight)`.
    pub displacement: Vec<(DofId, f64)>,
    /// The CPs that stay elastic (indices into the kinematics' contact points).
    pub elastic_cps: Vec<usize>,
}

impl Loading {
    /// The loading with no elastic CPs.
    pub fn new(
        bcs: BoundaryConditions,
        load: Vec<(DofId, f64)>,
        displacement: Vec<(DofId, f64)>,
    ) -> Self {
        Self {
            bcs,
            load,
            displacement,
            elastic_cps: Vec::new(),
        }
    }
}

/// `(DOF, weight)` of `component` at every cell of `cells`.
pub(crate) fn weights(
    bcs: &BoundaryConditions,
    cells: &[CellId],
    component: Component,
    weight: f64,
) -> Result<Vec<(DofId, f64)>, BenchmarkError> {
    cells
        .iter()
        .map(|&c| Ok((bcs.dof_id(c, component)?, weight)))
        .collect()
}

/// The cells on the boundary part `part` of `specimen`'s tessellation.
///
/// # Errors
/// [`BenchmarkError::Specimen`] if the tessellation has no such part.
pub(crate) fn part_cells(
    tess: &Tessellation,
    specimen: &'static str,
    part: &str,
) -> Result<Vec<CellId>, BenchmarkError> {
    let id = tess.part_id(part).ok_or_else(|| BenchmarkError::Specimen {
        specimen,
        what: format!("on {part}"),
    })?;
    Ok(tess.cells_on_part(id))
}

/// The indices of `kin`'s contact points on `tess` whose position satisfies `inside` (a
/// specimen's bearing zones, [`Loading::elastic_cps`]).
pub(crate) fn cps_where(
    kin: &dyn Kinematics,
    tess: &Tessellation,
    inside: impl Fn(Point2) -> bool,
) -> Vec<usize> {
    kin.contact_points(tess)
        .iter()
        .enumerate()
        .filter(|(_, cp)| inside(cp.x))
        .map(|(k, _)| k)
        .collect()
}

/// A point's coordinates, or none (a CSV row's empty fields).
pub(crate) fn xy(p: Option<Point2>) -> (Option<f64>, Option<f64>) {
    p.map_or((None, None), |p| (Some(p.x), Some(p.y)))
}

/// A specimen: its tessellation and how it is loaded, for any kinematics.
pub trait Specimen {
    /// A short name (`"disc"`, `"beam"`), for errors and files.
    fn name(&self) -> &'static str;
    /// The tessellation.
    fn tessellation(&self) -> &Tessellation;
    /// The loading for `kin` on [`Specimen::tessellation`].
    ///
    /// # Errors
    /// [`BenchmarkError::Solver`] if `kin` lacks a component the loading prescribes.
    fn loading(&self, kin: &dyn Kinematics) -> Result<Loading, BenchmarkError>;
    /// The load held constant while `loading` is scaled (non-proportional loading,
    /// [`rbsm_cracking::sequential::ConstantLoad`]); none by default.
    ///
    /// # Errors
    /// As [`Specimen::loading`].
    fn constant_load(&self, loading: &Loading) -> Result<Option<ConstantLoad>, BenchmarkError> {
        let _ = loading;
        Ok(None)
    }
    /// The per-CP materials of a multi-phase specimen for `kin` with the study's `material`
    /// as the reference ([`SequentialOptions::phases`]); none by default (one material).
    ///
    /// # Errors
    /// [`BenchmarkError::Material`] from the phase table.
    fn phases(
        &self,
        kin: &dyn Kinematics,
        material: &Material,
    ) -> Result<Option<std::sync::Arc<rbsm_material::CpMaterials>>, BenchmarkError> {
        let _ = (kin, material);
        Ok(None)
    }
}

/// One event of a curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// The event, from 1.
    pub event: usize,
    /// The load factor $\lambda$.
    pub load_factor: f64,
    /// The load $P$ (N).
    pub load: f64,
    /// The displacement $\delta$ (mm).
    pub displacement: f64,
    /// External work $W$ (N·mm).
    pub work: f64,
    /// Stored energy $U$ (N·mm).
    pub stored: f64,
    /// Dissipated energy $D$ (N·mm).
    pub dissipated: f64,
    /// The work of the secant stiffness's non-symmetric part $N$ (N·mm; `fe-rbsm` only).
    pub nonconservative: f64,
    /// $(W - U - D - N)/W$.
    pub balance_error: f64,
    /// CPs with $\omega > 0.5$.
    pub n_cracked: usize,
}

/// The final state of one contact point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CpOutcome {
    /// Its position.
    pub x: Point2,
    /// Its damage $\omega$.
    pub omega: f64,
    /// The energy it dissipated (N·mm): its saw-tooth jumps and the relaxations after them.
    pub dissipated: f64,
}

/// One kinematics' run of a specimen.
#[derive(Debug, Clone)]
pub struct FractureRun {
    /// The kinematics' registry id.
    pub kinematics: String,
    /// Cells of the tessellation.
    pub cells: usize,
    /// Every event.
    pub curve: Vec<CurvePoint>,
    /// Every CP at the end.
    pub cps: Vec<CpOutcome>,
    /// Where the first CP with $\omega > 0.5$ is, if any cracked.
    pub first_crack: Option<Point2>,
    /// Why the run stopped (`load_fraction`, `final_value`, `max_steps`, `exhausted`).
    pub stop_reason: &'static str,
    /// Wall time (s).
    pub seconds: f64,
    /// Numeric factorizations.
    pub factorizations: usize,
}

impl FractureRun {
    /// The largest load $P$ of the curve (N).
    pub fn peak_load(&self) -> f64 {
        self.curve.iter().fold(0.0f64, |m, p| m.max(p.load))
    }

    /// The dissipated energy at the end (N·mm).
    pub fn dissipated(&self) -> f64 {
        self.curve.last().map_or(0.0, |p| p.dissipated)
    }

    /// The worst $|W - U - D - N|/W$ over the events.
    pub fn worst_balance(&self) -> f64 {
        self.curve
            .iter()
            .fold(0.0f64, |m, p| m.max(p.balance_error.abs()))
    }

    /// Whether $D$ never fell from one event to the next (it may, by round-off or for a
    /// kinematics without a potential: `fe-rbsm`).
    pub fn dissipation_is_monotonic(&self) -> bool {
        self.curve
            .windows(2)
            .all(|w| w[1].dissipated >= w[0].dissipated)
    }

    /// The share of the CPs' dissipated energy at CPs where `inside(x)` holds.
    pub fn dissipated_share(&self, inside: impl Fn(Point2) -> bool) -> f64 {
        let total: f64 = self.cps.iter().map(|c| c.dissipated).sum();
        let part: f64 = self
            .cps
            .iter()
            .filter(|c| inside(c.x))
            .map(|c| c.dissipated)
            .sum();
        if total > 0.0 { part / total } else { 0.0 }
    }
}

/// Runs `specimen` with the kinematics `id` by sequentially linear analysis with `options`
/// (its `load` and `displacement` are the specimen's).
///
/// # Errors
/// [`BenchmarkError`]: an unknown kinematics or one that cannot carry a law, bad material
/// parameters, a CP that would snap back, a failed solve or energy balance.
pub fn run(
    id: &str,
    specimen: &dyn Specimen,
    material: &Material,
    options: &SequentialOptions,
) -> Result<FractureRun, BenchmarkError> {
    let (_, damage) = material.laws()?;
    run_laws(id, specimen, material, &damage, options)
}

/// [`run`] with this damage law in place of the [`Material`]'s own (a law the [`Material`] does
/// not describe, such as one with friction, [`DamageLaw::with_friction`]); the elastic law and
/// a multi-phase specimen's reference material stay the [`Material`]'s.
///
/// # Errors
/// As [`run`].
pub fn run_laws(
    id: &str,
    specimen: &dyn Specimen,
    material: &Material,
    damage: &DamageLaw,
    options: &SequentialOptions,
) -> Result<FractureRun, BenchmarkError> {
    let (law, _) = material.laws()?;
    let law = &law;
    let tess = specimen.tessellation();
    let kin = lookup(id)?.build(&Default::default())?;
    let loading = specimen.loading(kin.as_ref())?;
    let constant = specimen.constant_load(&loading)?;
    let phases = specimen.phases(kin.as_ref(), material)?;
    let Loading {
        bcs,
        load,
        displacement,
        elastic_cps,
    } = loading;
    let mut opts = options.clone();
    if constant.is_some() {
        opts.constant = constant;
    }
    if phases.is_some() {
        opts.phases = phases;
    }
    opts.load = load;
    opts.displacement = displacement;
    opts.elastic_cps = elastic_cps;
    let mut first_crack = None;
    let t = std::time::Instant::now();
    let result = sequential::run(kin.as_ref(), tess, law, damage, &bcs, &opts, |r, state| {
        if first_crack.is_none() && r.n_cracked > 0 {
            first_crack = state
                .history
                .iter()
                .zip(state.contact_points)
                .find(|(h, _)| h.omega > 0.5)
                .map(|(_, cp)| cp.x);
        }
        Ok(())
    })?;
    let seconds = t.elapsed().as_secs_f64();
    let curve = result
        .steps
        .iter()
        .map(|s| CurvePoint {
            event: s.step,
            load_factor: s.load_factor,
            load: s.load,
            displacement: s.displacement,
            work: s.work,
            stored: s.elastic_energy,
            dissipated: s.dissipated,
            nonconservative: s.nonconservative,
            balance_error: s.balance_error,
            n_cracked: s.n_cracked,
        })
        .collect();
    let cps = result
        .contact_points
        .iter()
        .zip(&result.history)
        .zip(&result.dissipated_per_cp)
        .map(|((cp, h), &d)| CpOutcome {
            x: cp.x,
            omega: h.omega,
            dissipated: d,
        })
        .collect();
    Ok(FractureRun {
        kinematics: id.to_string(),
        cells: tess.cell_count(),
        curve,
        cps,
        first_crack,
        stop_reason: result.stop_reason,
        seconds,
        factorizations: result.factorizations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::studies::Plan;

    /// The quick variant runs no opt-in kinematics, the full one `fe-rbsm-hybrid-tri` alone
    /// (its strips, discs and beams, `studies`' tests).
    #[test]
    fn the_opt_in_kinematics_carry_laws_and_only_the_full_variant_runs_one() {
        for id in OPT_IN_KINEMATICS {
            assert!(CRACKING_KINEMATICS.contains(&id), "{id}");
            let k = lookup(id).unwrap().build(&Default::default()).unwrap();
            assert!(k.cracking().is_some(), "{id}");
        }
        for (plan, hybrid) in [
            (Plan::full(), Some(crate::studies::HYBRID_FULL.0)),
            (Plan::quick(), None),
        ] {
            let expected: Vec<&str> = CRACKING_KINEMATICS
                .into_iter()
                .filter(|m| !OPT_IN_KINEMATICS.contains(m) || Some(*m) == hybrid)
                .collect();
            assert_eq!(plan.kinematics, expected, "{:?}", plan.scale);
        }
    }
}
