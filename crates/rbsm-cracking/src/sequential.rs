//! Sequentially linear analysis (SLA, Rots and Invernizzi 2004; Rots et al. 2008): the
//! alternative to the incremental solver's iterations that the cracking specification admits,
//! one CP damaged per *event*, each event a linear solve.
//!
//! # The saw-tooth
//! Every CP that carries the law follows a saw-tooth approximation of it
//! ([`rbsm_material::DamageLaw::saw_tooth`]): tooth $j$ has the law's damage $\omega_j$ at a level
//! $\kappa_j$ and holds until the CP's equivalent strain reaches its strength: near the peak
//! $\kappa_j$ itself (on the law's envelope; $e_0$ for the intact tooth), beyond it the strain
//! $\kappa^*_j$ at which the jump to $\omega_{j+1}$ releases, in pure opening, the law's own
//! dissipation between the two levels. The levels are fine in damage near the peak
//! (`teeth_damage`) and in stress along the softening branch (`teeth_stress`, equal shares of
//! $G_F$), and no tooth keeps less than `1/max_drop` of the last one's stiffness.
//!
//! # An event
//! With every CP on its tooth the model is linear: the unit-load solution
//! $\hat{\mathbf q} = \mathbf K_s(\omega)^{-1}\hat{\mathbf F}$ (by an update of a kept factorization,
//! below, or a numeric refactorization on the symbolic one of the first event) gives each CP the factor $\lambda_{cp}$ at which its equivalent
//! strain $\varepsilon_{eq}(\lambda\hat{\boldsymbol\varepsilon}_{cp})$ reaches its tooth's strength
//! (the ray's crossing of the ellipse, a quadratic). The smallest, $\lambda^*$ (ties to the lowest
//! CP index), is the event: the state $\lambda^*\hat{\mathbf q}$ is recorded (a [`StepRecord`] with
//! one iteration and one linear solve), and that CP moves to its next tooth. The load factor is
//! free to fall from one event to the next: snap-back is traced without any control.
//!
//! # Updating the factorization
//! An event changes the secant matrix in the few blocks that hold its CP
//! ([`rbsm_kinematics::cracking::Cracking::damage_blocks_into`]). Rather than refactorizing,
//! the factorization of an earlier event is kept and updated by the Woodbury identity over
//! the free DOFs those blocks touch: a new DOF costs one solve with the kept factor (its
//! column of $\mathbf K_0^{-1}$), an event a dense solve of the order of the touched DOFs and
//! one pass over their columns. With a Cholesky factor the columns are never formed: a DOF
//! entering costs a sparse forward solve, the capacitance matrix is the dot products of those
//! forward halves and an event one backward half-solve (module `selected`;
//! `full_columns = true` keeps the full columns). The updated solution's residual is checked with the
//! kinematics' own internal force and refined (at most twice) like a direct solve's; the
//! matrix is refactorized when more than `max_update` free DOFs are touched, or when the
//! residual stays above $10^{-10}$ of the internal force and above ten times the residual
//! the last refactorization's own solution had (the round-off of the internal force does not
//! fall with the post-peak load, so a purely relative test would refactorize at nearly every
//! event late in a softening branch). The energy released at an event is
//! computed from the same changed blocks, $\Delta D = -\tfrac12\mathbf q_b^T\Delta\mathbf K\mathbf q_b$.
//! `max_update = 0` refactorizes at every event (the reference the tests compare the
//! updates with).
//!
//! # Energy balance
//! Between events the model is linear, so the work along the path — the trapezoid rule over
//! the states before and after every event, exact here — equals the change of the stored
//! energy $U = \tfrac12\mathbf q^T\mathbf F^{\rm int}$ to the residual of the unit-load solves.
//! At an event the CP's damage jumps at the fixed state $\mathbf q_b$: that releases
//! $\Delta D = -\tfrac12\mathbf q_b^T\Delta\mathbf K\mathbf q_b$, computed from the changed
//! blocks (above) and counted as dissipated. It is checked at every event against the same
//! release by an independent evaluation, the kinematics' internal force with the factors
//! $1-\omega$: $\tfrac12\mathbf q_b^T(\mathbf F^{\rm int}(\omega_{\rm old}, \mathbf q_b) -
//! \mathbf F^{\rm int}(\omega_{\rm new}, \mathbf q_b))$, to [`RELEASE_TOL`] of the moduli of its
//! terms; an event whose two values disagree is [`IncrementalError::ReleasedEnergy`] (the
//! blocks, hence the factor update, and the internal force describe different matrices).
//! Where the kinematics offers it
//! ([`rbsm_kinematics::cracking::Cracking::secant_internal_force_rows_into`]: the spring
//! network and the RBSM) the internal force with the new damage is evaluated again only at
//! the DOFs the event can reach, starting from the one that checked the event's solution:
//! the bits of a full evaluation (every other term of the sum is exactly zero) at the cost of
//! a few cells instead of a pass over the model.
//!
//! The model then relaxes into equilibrium $\mathbf q_a$ with the new damage at the same load
//! factor, and releases a second amount that no law accounts for: the energy a quasi-static
//! path would have spent in further damage, lost in a *snap*. It is computed from its own
//! definition, the energy that relaxation releases at fixed load,
//! $\tfrac12(\mathbf q_b - \mathbf q_a)^T\mathbf K(\omega_{\rm new})(\mathbf q_b - \mathbf q_a)$
//! (by the internal forces at the two states; with a non-symmetric secant stiffness, `fe-rbsm`,
//! plus the work of its skew part, $\tfrac12(\mathbf q_a^T\mathbf K\mathbf q_b - \mathbf q_b^T\mathbf K\mathbf q_a)$),
//! not as what the balance leaves over, and counted as dissipated too
//! ([`StepRecord::snap_loss`] apart). It is of second order in the jump (the first-order change
//! of the equilibrium energy with a stiffness is the fixed-state one), so the snap's share of
//! $D$ measures how fine the saw-tooth is.
//!
//! $W = U + D$ ($D$ the releases and the snaps) is then checked at every event against the
//! incremental solver's tolerances (0.1 % of $W$ up to the peak, 1 % after), an event that
//! fails being [`IncrementalError::EnergyBalance`]. Its four terms come from four computations
//! (the trapezoid rule over the external forces, the stored energy of the state, the blocks,
//! the internal force at the relaxation's ends), so it holds only if the unit-load solutions are
//! in equilibrium and every $\Delta D$ is right: it holds to round-off on correct runs (below
//! $2\cdot10^{-10}$ of $W$ at every event of the quick fracture variant, $10^{-7}$ on the finest
//! FE-RBSM strip), and a wrong $\Delta D$ (a sign, a factor ½)
//! breaks it by the order of $D$ — the tests inject both ([`EnergyFault`]). It does not check
//! the saw-tooth's fineness (the snap does not enter it as a remainder any more, so the
//! saw-tooth cannot be "too coarse" for it). With a non-symmetric secant stiffness
//! (`fe-rbsm`) the same holds: along a proportional path $\int\mathbf F\cdot d\mathbf q =
//! \tfrac12\mathbf q^T\mathbf K\mathbf q$ whatever $\mathbf K$'s symmetry, and the relaxations'
//! skew work is in the snap, so the non-conservative work $N$ reported is 0.
//!
//! # Non-proportional loading
//! [`SequentialOptions::constant`] holds a load at its full value while the reference load is
//! scaled (DeJong, Rots and Hendriks 2008; Eliáš 2017): the forces $\mathbf F_c$ at free DOFs
//! and values $\bar{\mathbf u}_c$ at DOFs the reference conditions prescribe. The model being
//! linear between events, a state with the constant load's factor $\mu$ and the load factor
//! $\lambda$ is $\mathbf q = \mu\mathbf q_c + \lambda\hat{\mathbf q}$, with
//! $\mathbf q_c = \mathbf K_s(\omega)^{-1}(\mathbf F_c; \bar{\mathbf u}_c)$ solved at every
//! event with the same factor (and update) as $\hat{\mathbf q}$ (a solve of its residual and
//! up to three corrections; a residual above $10^{-10}$ of the load after an update
//! refactorizes), and each CP's strains are $\boldsymbol\varepsilon_c +
//! \lambda\hat{\boldsymbol\varepsilon}$.
//!
//! An event's path is the constant load applied first, $\mu$ from 0 to 1 at $\lambda = 0$,
//! then $\lambda$ from 0 at $\mu = 1$, and the event is the first point along it where a CP
//! reaches its tooth's strength. On the second leg a CP's factor is the larger root of the
//! quadratic $\varepsilon_{eq}(\boldsymbol\varepsilon_c + \lambda\hat{\boldsymbol\varepsilon}) =
//! \kappa$, the line's exit from the ellipse, $\ge 0$. A CP that the constant load alone takes
//! beyond its strength (the quadratic has no admissible root, or only negative ones: the
//! reference load would have to reverse) is the case the first leg settles: it reaches its
//! strength at $\mu = \lambda_{\rm ray}(\boldsymbol\varepsilon_c) \le 1$, and the event is taken
//! there with $\lambda = 0$, under that part of the constant load. This is DeJong et al.'s
//! choice of scaling the constant load within such an event, rather than accepting a negative
//! $\lambda$; the next events restore it ([`StepRecord::constant_factor`] is each event's $\mu$).
//! With a zero constant load every event is on the second leg and equals the proportional
//! run's, bit for bit (the tests).
//!
//! The work is the trapezoid rule over both loads' external forces (the applied
//! $\mu\mathbf F_c + \lambda\mathbf F_v$ at the free DOFs, the reactions at the prescribed
//! ones) along straight segments in $(\mu, \lambda)$, exact between events. The release is
//! checked at the event's own state ($\tfrac12\mathbf q_b\cdot(\mathbf F^{\rm int}(\omega_{\rm
//! old}, \mathbf q_b) - \mathbf F^{\rm int}(\omega_{\rm new}, \mathbf q_b))$) and the snap
//! computed there too. A segment that is not a ray does work other than the change of
//! $\tfrac12\mathbf q\cdot\mathbf F^{\rm int}$ where the secant stiffness is not symmetric
//! (`fe-rbsm`): $\tfrac12(\mathbf F_a\cdot\mathbf q_b - \mathbf F_b\cdot\mathbf q_a)$, the
//! non-conservative work $N$, and the balance is $W = U + D + N$. The tests corrupt the
//! constant load's share of $W$ ([`EnergyFault::ConstantWork`]) and see the balance refuse the
//! run. A constant load does not run on a process zone ([`SequentialOptions::condense`] is
//! refused with it).
//!
//! # A process zone and batched events
//! [`SequentialOptions::condense`] runs the events on the CPs that can crack next, the far
//! field condensed onto them through the kept factor and checked at an interval, with a
//! rollback where it would have cracked first (module [`crate::condensed`]): the same events
//! and curve at a cost that grows with the zone. [`SequentialOptions::delta`] takes every CP
//! within $(1 + \delta)$ of the smallest critical factor in one event.
//!
//! # The RBSM's augmented form
//! [`SequentialOptions::form`] `= Augmented` factorizes, for the RBSM with $\lambda > 0$, the
//! quasi-definite first-neighbour matrix of [`rbsm_solver::augmented`] instead of the
//! assembled secant stiffness: the springs' $\mathbf K_s(\omega)$, one pressure per cell with
//! the row $\tilde{\mathbf g}_I = \sqrt{c_I k_0}\,\mathbf g_I(\omega)$ and the diagonal $-k_0$
//! ($c_I = \varphi_I\lambda V_I$, $k_0 = 2\mu t$; eliminating the pressures gives the assembled
//! matrix), as an $\mathbf L\mathbf D\mathbf L^T$. An event changes $\mathbf K_s$ on its
//! facet's DOFs and the rows of its two cells' pressures there; the factor update takes both as
//! plain slots (full columns: an $\mathbf L\mathbf D\mathbf L^T$ has no forward halves). The
//! residual checks, the releases, the snaps and the balance are the assembled form's, from the
//! displacements, so the run takes the assembled form's events to round-off.
//!
//! # Determinism
//! The factorizations are sequential, the per-CP loops collect in CP order (the critical
//! factors are computed on any thread, each CP's alone) and the smallest factor is found
//! sequentially: the same bits on any thread count.

use rayon::prelude::*;
use rbsm_geometry::Tessellation;
use rbsm_kinematics::{Damage, DofId, Kinematics, Symmetry};
use rbsm_material::{CpHistory, DamageLaw, ElasticLaw, Tooth};

use crate::condensed::{ProcessZone, Zone, ZoneReport};
use crate::incremental::Secant;
use crate::incremental::{
    IncrementalError, IncrementalResult, LawSite, SecantSolver, StepRecord, StepState,
    check_phases, cracking_of, line_crossing, positive, ray_crossing,
};
use crate::update::FactorUpdate;
use rbsm_solver::selected::SparseForward;
use rbsm_solver::{
    AugmentedSolver, BoundaryConditions, FillOrdering, LinearSolver, SolverError, SolverForm,
};

/// The options of a sequentially linear run.
#[derive(Debug, Clone, PartialEq)]
pub struct SequentialOptions {
    /// Damage levels near the peak, $\kappa = e_0/(1 - j/n_\omega)$ (default 20).
    pub teeth_damage: usize,
    /// Stress levels along the softening branch, $f_t(1 - j/n_\sigma)$ (default 20).
    pub teeth_stress: usize,
    /// The largest stiffness ratio between two teeth, $(1-\omega_j)/(1-\omega_{j+1})$ (default
    /// 1.5; the last jump, to full separation, excepted).
    pub max_drop: f64,
    /// Stop at the first event whose load factor exceeds this.
    pub final_value: Option<f64>,
    /// Stop after the peak once the load has stayed below this fraction of its peak for
    /// `stop_window` events in a row (default 0.01).
    pub stop_load_fraction: Option<f64>,
    /// The events in a row below `stop_load_fraction` that stop the run (default 50). An
    /// event's load is the load at which the next CP reaches its tooth's strength, and right
    /// after a large jump it may dip far below the curve's envelope for a few events (on the
    /// 200 mm beam, below 5 % of the peak long before the crack had crossed the ligament;
    /// the FE-RBSM's, whose secant stiffness is not definite, even below zero); 1 stops at the
    /// first such event.
    pub stop_window: usize,
    /// At most this many events (default 1 000 000).
    pub max_events: usize,
    /// Energy balance tolerance after the peak, relative to $W$ (default $10^{-2}$).
    pub energy_tol: f64,
    /// Energy balance tolerance up to the peak (default $10^{-3}$).
    pub energy_tol_pre_peak: f64,
    /// The load reported per event: $P = \sum_k w_k F^{\rm int}_{d_k}$.
    pub load: Vec<(DofId, f64)>,
    /// The displacement reported per event: $\delta = \sum_k w_k q_{d_k}$.
    pub displacement: Vec<(DofId, f64)>,
    /// The fill-reducing ordering of the factorizations.
    pub ordering: FillOrdering,
    /// The most free DOFs the kept factorization is updated on (the blocks the events changed,
    /// by the Woodbury identity) before the secant matrix is refactorized (default 240; 0
    /// refactorizes at every event).
    pub max_update: usize,
    /// CPs that stay elastic whatever their strain (indices into the kinematics' contact
    /// points; default none): the bearing zone under a loading platen, where the law's
    /// compressive and shear limits would otherwise fail the cells a rigid platen presses.
    pub elastic_cps: Vec<usize>,
    /// Update by full columns of $\mathbf K_0^{-1}$ even where the factor offers sparse
    /// forward solves (a supernodal $\mathbf L\mathbf L^T$; default `false`: the forward
    /// halves, the same solutions to round-off at a fraction of the cost; `true` is the
    /// reference the tests compare them with).
    pub full_columns: bool,
    /// Evaluate the released energy's second evaluation (the internal force under the event's
    /// new damage) over the whole model even where the kinematics can evaluate it again at the
    /// few DOFs the event reaches
    /// ([`rbsm_kinematics::cracking::Cracking::secant_internal_force_rows_into`], the same
    /// bits; default `false`; `true` is the reference the tests compare it with).
    pub full_release_force: bool,
    /// Take in one event every CP whose critical load factor is within $(1 + \delta)$ of the
    /// smallest (default 0: the critical CP alone, ties to the lowest index).
    pub delta: f64,
    /// Run the events on a process zone, checking the far field at an interval and rolling
    /// back where it would have cracked first (module [`crate::condensed`]; default none: every
    /// event on the whole model). With a zone the observer's `q` and `f_int` hold the zone's
    /// rows (zero elsewhere) except at the full events; the result's are the whole model's.
    pub condense: Option<ProcessZone>,
    /// A load held at its full value while the reference load (`bcs`) is scaled by the load
    /// factor: non-proportional loading (the module docs, "Non-proportional loading"; default
    /// none). Not with [`SequentialOptions::condense`].
    pub constant: Option<ConstantLoad>,
    /// A fault injected on purpose (default none): for the tests that show that the released
    /// energy check and the energy balance fire.
    #[doc(hidden)]
    pub fault: Option<EnergyFault>,
    /// Called after every event (none by default; [`crate::progress`]).
    pub progress: crate::progress::ProgressHook,
    /// The per-CP materials of a multi-phase body ([`rbsm_material::PhaseTable::cp_materials`]:
    /// each CP's damage law and stiffness factor; default none: one material, the run's damage
    /// law at every CP).
    pub phases: Option<std::sync::Arc<rbsm_material::CpMaterials>>,
    /// The form of the secant matrix (the module docs, "The RBSM's augmented form"; default
    /// [`SolverForm::Assembled`]): [`SolverForm::Augmented`] factorizes the RBSM's
    /// first-neighbour augmented form where it applies (a symmetric secant, every cell's
    /// coefficient $\varphi_I\lambda V_I > 0$: $\nu > 0$) and the assembled stiffness
    /// elsewhere. The run's timings say which was used (an `"augmented form"` entry).
    pub form: SolverForm,
}

/// A fault in the released energy $\Delta D$ of an event, injected by the tests that show the
/// checks fire (the module docs, "Energy balance").
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EnergyFault {
    /// $\Delta D$ from the blocks scaled by this factor (−1 a wrong sign, 2 a missing ½).
    Released(f64),
    /// The same, with the released energy check skipped: only the balance can see it.
    ReleasedUnchecked(f64),
    /// The constant load's forces scaled by this factor in the external work alone (0 drops
    /// the constant load's work).
    ConstantWork(f64),
}

/// A load held constant while the reference load is scaled ([`SequentialOptions::constant`]):
/// at a state with load factor $\lambda$ the forces are $\mathbf F_c + \lambda\mathbf F_v$ and
/// the prescribed values $\bar{\mathbf u}_c + \lambda\bar{\mathbf u}_v$ ($\mathbf F_v$ and
/// $\bar{\mathbf u}_v$ the reference conditions').
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ConstantLoad {
    /// Forces at DOFs the reference conditions leave free (N, N·mm for a rotation; a DOF
    /// listed twice takes the sum).
    pub forces: Vec<(DofId, f64)>,
    /// Values held at DOFs the reference conditions prescribe (mm, rad), added to the
    /// reference's scaled value.
    pub prescribed: Vec<(DofId, f64)>,
    /// DOFs tied to one free value under a held force (default none; [`Tie`]).
    pub tie: Option<Tie>,
}

/// DOFs that take one common value, free, under a held total force: a rigid platen's
/// translation under a force-controlled actuator (the Nooru-Mohamed frame's shear). The
/// reference conditions prescribe every tied DOF at 0; at every event the model's solution
/// is the untied one plus the common value $X$ times the tie's own solution
/// $\mathbf q_t = \mathbf K_s(\omega)^{-1}(\mathbf 0; \mathbf 1_{\rm tie})$ (the same factor and
/// update), with $X$ such that the tied DOFs' reactions sum to $\mu$ times [`Tie::force`] in
/// the constant load and to 0 in the reference load. This is exact for the tied system (the
/// multi-point constraint eliminated by one Schur complement, $H_t = \sum_{d\in\rm tie}
/// F^{\rm int}_d(\mathbf q_t) > 0$), and the tied DOFs being prescribed, their work is the
/// reactions' sum times $\Delta X$ in the balance like any prescribed DOF's.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tie {
    /// The tied DOFs (each once; the reference conditions prescribe each at 0).
    pub dofs: Vec<DofId>,
    /// The total force on the tied DOFs, held with the constant load (N, N·mm).
    pub force: f64,
}

impl Tie {
    /// Its DOF indices, checked against the reference conditions and the constant load's
    /// held values.
    fn resolve(
        &self,
        reference: &[Option<f64>],
        held: &[(DofId, f64)],
    ) -> Result<(Vec<usize>, f64), IncrementalError> {
        let bad = |what: String| Err(IncrementalError::ConstantLoad { what });
        let n = reference.len();
        if self.dofs.is_empty() {
            return bad("a tie without DOFs".into());
        }
        if !self.force.is_finite() {
            return bad(format!("the tie's force {} is not finite", self.force));
        }
        let mut seen = vec![false; n];
        let mut dofs = Vec::with_capacity(self.dofs.len());
        for d in &self.dofs {
            let i = d.index();
            if i >= n {
                return bad(format!("tied DOF {i}, beyond the model's {n} DOFs"));
            }
            if reference[i] != Some(0.0) {
                return bad(format!(
                    "tied DOF {i}: the reference conditions must prescribe it at 0, not {:?}",
                    reference[i]
                ));
            }
            if seen[i] || held.iter().any(|(h, _)| h.index() == i) {
                return bad(format!(
                    "tied DOF {i} listed twice, or also held by the constant load"
                ));
            }
            seen[i] = true;
            dofs.push(i);
        }
        Ok((dofs, self.force))
    }
}

impl ConstantLoad {
    /// Its forces and prescribed values as DOF vectors, checked against the reference
    /// conditions' prescribed DOFs.
    fn resolve(&self, prescribed: &[bool]) -> Result<(Vec<f64>, Vec<f64>), IncrementalError> {
        let n = prescribed.len();
        let bad = |what: String| Err(IncrementalError::ConstantLoad { what });
        let (mut forces, mut values) = (vec![0.0; n], vec![0.0; n]);
        let mut set = vec![false; n];
        for &(d, f) in &self.forces {
            let i = d.index();
            if i >= n {
                return bad(format!("force {f} on DOF {i}, beyond the model's {n} DOFs"));
            }
            if !f.is_finite() {
                return bad(format!("force {f} on DOF {i} is not finite"));
            }
            if prescribed[i] {
                return bad(format!(
                    "force {f} on DOF {i}, which the reference conditions prescribe (hold its \
                     value with `prescribed` instead)"
                ));
            }
            forces[i] += f;
        }
        for &(d, v) in &self.prescribed {
            let i = d.index();
            if i >= n {
                return bad(format!("value {v} at DOF {i}, beyond the model's {n} DOFs"));
            }
            if !v.is_finite() {
                return bad(format!("value {v} at DOF {i} is not finite"));
            }
            if !prescribed[i] {
                return bad(format!(
                    "value {v} at DOF {i}, which the reference conditions leave free (the \
                     constant and the scaled load share one factorization: prescribe it there, \
                     e.g. at 0)"
                ));
            }
            if set[i] && values[i] != v {
                return bad(format!("DOF {i} held at both {} and {v}", values[i]));
            }
            set[i] = true;
            values[i] = v;
        }
        Ok((forces, values))
    }
}

/// The relative tolerance of the released energy check: the blocks' $\Delta D$ and the
/// internal force's must agree to this fraction of their scale, the larger of the sums of the
/// moduli of their terms ($\tfrac12 q_a\,\Delta K_{ac}\,q_c$ over the blocks,
/// $\tfrac12 q_d\,\Delta F^{\rm int}_d$ over the DOFs): their round-off is relative to that,
/// not to $\Delta D$ (each term carries the rigid motion of the CP's cells, $\Delta D$ only
/// its opening). Measured over the 97 469 events of the quick fracture variant (every study
/// and kinematics): median $3\cdot10^{-16}$, 99th percentile $4\cdot10^{-12}$, worst
/// $8.7\cdot10^{-10}$ (`rbsm`; `spring-network` $6.5\cdot10^{-11}$, `fe-rbsm`
/// $7.4\cdot10^{-11}$), so $10^{-7}$ leaves a margin of 100. A wrong factor on $\Delta D$ (a
/// sign, a lost ½) moves the difference by $|\Delta D|$, above the tolerance wherever the scale
/// is below $10^7|\Delta D|$: the scale is a median 54 and a 90th percentile 2 200 times
/// $|\Delta D|$ (worst $3.6\cdot10^7$, late events of small releases), so a systematic error is
/// caught at the first events.
pub const RELEASE_TOL: f64 = 1e-7;

/// The absolute floor of the released energy check, a fraction of the work done so far: where
/// an event's release is zero by its geometry (a CP between two cells that move as one, as
/// inside a rigid frame, [`ConstantLoad::tie`]), both sums are round-off and so is their scale,
/// so the relative [`RELEASE_TOL`] alone would compare round-off with round-off (measured: 0
/// against $2.4\cdot10^{-14}$ N·mm on a scale of $4.5\cdot10^{-11}$ in a Nooru-Mohamed run whose
/// work is hundreds of N·mm). A wrong factor on $\Delta D$ is still caught wherever
/// $|\Delta D| > 10^{-13} W$.
pub const RELEASE_FLOOR: f64 = 1e-13;

/// The jump of the load factor that means the body has separated: an event whose critical
/// factor exceeds this many times the largest factor of the events before it stops the run
/// (`stop_reason` `separated`; proportional loads only). Once the last CPs holding the load
/// path are at full separation, only the residual stiffness of the cap
/// ($1-\omega_{\max} = 10^{-9}$ or $10^{-12}$) carries the load, so the next CP reaches its
/// strength at a factor $10^{3}$–$10^{12}$ times larger, on a matrix whose condition number has
/// grown by as much: the states beyond are the residual stiffness's, not the material's, and
/// their round-off is no longer small (measured on a 20 mm square with `delta = 0.05`: the
/// factor jumps from 0.31 to $3.1\cdot10^8$ at event 108, after which the dissipation turns
/// negative and the balance fails by $1.2\cdot10^{-2}$ of $W$ at event 175). A tooth lowers a
/// CP's stiffness by at most `max_drop`, except its last, to full separation, so the body's
/// stiffness along the load falls by $10^3$ in one event only where the CPs taking their last
/// teeth were all that held the load path: over the committed fracture studies' recorded
/// events (both variants, every kinematics) the largest ratio of a factor to the largest
/// before it is 2.5 without a constant load.
pub const SEPARATION_JUMP: f64 = 1e3;

impl Default for SequentialOptions {
    fn default() -> Self {
        Self {
            teeth_damage: 20,
            teeth_stress: 20,
            max_drop: 1.5,
            final_value: None,
            stop_load_fraction: Some(0.01),
            stop_window: 50,
            max_events: 1_000_000,
            energy_tol: 1e-2,
            energy_tol_pre_peak: 1e-3,
            load: Vec::new(),
            displacement: Vec::new(),
            ordering: FillOrdering::default(),
            max_update: 240,
            elastic_cps: Vec::new(),
            full_columns: false,
            full_release_force: false,
            delta: 0.0,
            condense: None,
            constant: None,
            fault: None,
            progress: Default::default(),
            phases: None,
            form: SolverForm::Assembled,
        }
    }
}

impl SequentialOptions {
    fn validate(&self) -> Result<(), IncrementalError> {
        positive("energy_tol", self.energy_tol)?;
        if !(self.max_drop.is_finite() && self.max_drop > 1.0) {
            return Err(IncrementalError::Option {
                name: "max_drop",
                value: self.max_drop,
                why: "it must be finite and > 1",
            });
        }
        positive("energy_tol_pre_peak", self.energy_tol_pre_peak)?;
        if !(self.delta.is_finite() && self.delta >= 0.0) {
            return Err(IncrementalError::Option {
                name: "delta",
                value: self.delta,
                why: "it must be finite and ≥ 0",
            });
        }
        if let Some(z) = &self.condense {
            z.validate()?;
            if self.constant.is_some() {
                return Err(IncrementalError::ConstantLoad {
                    what: "the process zone (`condense`) does not take a constant load: run \
                           without it"
                        .into(),
                });
            }
        }
        if let Some(v) = self.final_value {
            positive("final_value", v)?;
        }
        if let Some(f) = self.stop_load_fraction
            && !(f.is_finite() && f > 0.0 && f < 1.0)
        {
            return Err(IncrementalError::Option {
                name: "stop_load_fraction",
                value: f,
                why: "it must be in (0, 1)",
            });
        }
        for (name, n) in [
            ("teeth_damage", self.teeth_damage),
            ("teeth_stress", self.teeth_stress),
            ("max_events", self.max_events),
            ("stop_window", self.stop_window),
        ] {
            if n == 0 {
                return Err(IncrementalError::Option {
                    name,
                    value: 0.0,
                    why: "it must be at least 1",
                });
            }
        }
        Ok(())
    }
}

/// The secant matrix's solver of a run: the augmented form where
/// [`SequentialOptions::form`] asks for it and it applies (a symmetric secant and
/// [`SolverForm::default_for`] `Augmented`, every cell's stiffness factor positive), the
/// assembled stiffness otherwise (Cholesky where the secant is symmetric, LU where not).
fn secant_matrix<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    law: &ElasticLaw,
    bcs: &BoundaryConditions,
    crack: &dyn rbsm_kinematics::Cracking,
    options: &SequentialOptions,
) -> Result<Secant, IncrementalError> {
    let applies = options.form == SolverForm::Augmented
        && crack.secant_symmetry() == Symmetry::Symmetric
        && SolverForm::default_for(kin, tess, law) == SolverForm::Augmented
        && options
            .phases
            .as_ref()
            .is_none_or(|m| m.cell_stiffness.iter().all(|&p| p.is_finite() && p > 0.0));
    if applies {
        match AugmentedSolver::try_new(kin, tess, bcs, options.ordering) {
            Ok(mut a) => {
                a.cache_positions();
                return Ok(Secant::Augmented(a));
            }
            // Not quasi-definite after all: the assembled form.
            Err(SolverError::NotQuasiDefinite { .. }) => {}
            Err(e) => return Err(e.into()),
        }
    }
    let mut linear = LinearSolver::try_new_with_symmetry(
        kin,
        tess,
        bcs,
        options.ordering,
        crack.secant_symmetry(),
    )?;
    linear.cache_positions();
    Ok(Secant::Assembled(linear))
}

/// A block's rank-one form $(c, \mathbf g)$ as the factor update takes it: the kinematics'
/// ([`rbsm_kinematics::Cracking::rank_one_block`]) on the assembled form, the multiplier's row
/// ([`SecantSolver::multiplier_row`]) on the augmented one.
fn rank_one_of(
    solver: &SecantSolver<'_>,
    crack: &dyn rbsm_kinematics::Cracking,
    tess: &Tessellation,
    law: &ElasticLaw,
    damage: &Damage<'_>,
    block: usize,
    g: &mut Vec<f64>,
) -> Option<f64> {
    match solver.multiplier_free_index(block) {
        Some(_) => solver.multiplier_row(damage, block, g),
        None => crack.rank_one_block(tess, law, damage, block, g),
    }
}

/// Adds to the update `u` an event's change of an outer-product block on the augmented form:
/// the block $c\,\mathbf g\mathbf g^T$ over `dofs` is the multiplier's row $\mathbf g^T$ (free
/// index `multiplier`) and its diagonal $-1/c$, so its change from `old` to `new` ($(c,
/// \mathbf g)$) is $\Delta\mathbf g$ on that row and column (on the DOFs where $\mathbf g$
/// moved: the event's facet's two cells) and $1/c_{\rm old} - 1/c_{\rm new}$ on the diagonal.
/// A prescribed DOF's part of $\Delta\mathbf g$ moves the multiplier's right-hand side,
/// $-\Delta\mathbf g_p^T\mathbf q_p$ (`q_prescribed`). `false` (nothing added) where either
/// form is missing or a coefficient is not positive: the caller refactorizes.
fn add_multiplier_change(
    u: &mut FactorUpdate,
    free_index: &[u32],
    q_prescribed: &[f64],
    dofs: &[DofId],
    multiplier: u32,
    old: Option<(f64, &[f64])>,
    new: Option<(f64, &[f64])>,
) -> bool {
    let (Some((c_old, g_old)), Some((c_new, g_new))) = (old, new) else {
        return false;
    };
    if !(c_old > 0.0 && c_new > 0.0) || g_old.len() != dofs.len() || g_new.len() != dofs.len() {
        return false;
    }
    // The block in local numbering: the DOFs where g moved, then the multiplier.
    let moved: Vec<usize> = (0..dofs.len()).filter(|&a| g_new[a] != g_old[a]).collect();
    if moved.is_empty() && c_old == c_new {
        return true;
    }
    let m = moved.len() + 1;
    let mut local_free: Vec<u32> = moved.iter().map(|&a| free_index[dofs[a].index()]).collect();
    local_free.push(multiplier);
    let mut local_q: Vec<f64> = moved
        .iter()
        .map(|&a| q_prescribed[dofs[a].index()])
        .collect();
    local_q.push(0.0);
    let mut delta = vec![0.0; m * m];
    for (r, &a) in moved.iter().enumerate() {
        let dg = g_new[a] - g_old[a];
        delta[r * m + m - 1] = dg;
        delta[(m - 1) * m + r] = dg;
    }
    delta[m * m - 1] = 1.0 / c_old - 1.0 / c_new;
    let local: Vec<DofId> = (0..m as u32).map(DofId).collect();
    u.add_block(&local_free, &local, &delta, &local_q);
    true
}

/// The seconds of an event's finer phases, reported after the coarse ones in the result's
/// `timings` under names with a `/` (each is part of the coarse phase its name starts with).
#[derive(Default)]
struct FinePhases {
    /// The backward half-solves of the updated solutions (and their corrections).
    backward: f64,
    /// The new slots' forward halves.
    forward: f64,
    /// The capacitance systems, the panels $\mathbf Z_T$, the combinations of slots.
    update: [f64; 3],
    /// The kinematics' internal force that checks every updated solution.
    residual_force: f64,
    /// The CPs' strains.
    strains: f64,
    /// The released energy's second evaluation (the internal force with the new damage).
    release_force: f64,
}

impl FinePhases {
    /// Adds what `update` spent since it was last asked.
    fn take(&mut self, update: Option<&mut FactorUpdate>) {
        if let Some(u) = update {
            for (a, b) in self.update.iter_mut().zip(u.take_seconds()) {
                *a += b;
            }
        }
    }

    /// The named timings.
    fn timings(&self, law: f64) -> [(&'static str, f64); 8] {
        [
            ("solve/backward", self.backward),
            ("solve/forward halves", self.forward),
            ("update/capacitance", self.update[0]),
            ("update/panel", self.update[1]),
            ("update/combine", self.update[2]),
            ("update/residual force", self.residual_force),
            ("law/strains", self.strains),
            ("law/critical", law - self.strains),
        ]
    }
}

/// The energy a relaxation at fixed loads releases from the event's state `q_b` (internal
/// force with the new damage `f_b`) to the new equilibrium `q_a` (`f_a`):
/// ½ (q_b − q_a)·(f_b − f_a), plus the work of the secant's skew part ½ (q_a·f_b − q_b·f_a)
/// where it is not `symmetric`.
fn relaxation_release(q_b: &[f64], q_a: &[f64], f_b: &[f64], f_a: &[f64], symmetric: bool) -> f64 {
    let (mut sym, mut skew) = (0.0f64, 0.0f64);
    for d in 0..q_b.len() {
        sym += (q_b[d] - q_a[d]) * (f_b[d] - f_a[d]);
        skew += q_a[d] * f_b[d] - q_b[d] * f_a[d];
    }
    let skew = if symmetric { 0.0 } else { skew };
    0.5 * (sym + skew)
}

/// Work of the straight path from `(q0, f0)` to `(q1, f1)` by the trapezoid rule.
fn trapezoid(q0: &[f64], f0: &[f64], q1: &[f64], f1: &[f64]) -> f64 {
    (0..q0.len())
        .map(|d| 0.5 * (f0[d] + f1[d]) * (q1[d] - q0[d]))
        .sum()
}

/// The residual norm $\|\mathbf F - \mathbf F^{\rm int}(\mathbf q)\|$ over the free DOFs.
fn free_residual(free: &[u32], forces: &[f64], f_int: &[f64]) -> f64 {
    free.iter()
        .zip(forces.iter().zip(f_int))
        .filter(|(f, _)| **f != u32::MAX)
        .map(|(_, (a, b))| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt()
}

/// The unit-load solution by the kept factor's update (its new columns solved first), with
/// up to two corrections of iterative refinement against the kinematics' own internal force
/// (written to `f_hat`); `None` if the residual stays above both $10^{-10}$ of the forces and
/// `floor` (the caller refactorizes).
///
/// `floor` is what a direct solve attains: ten times the residual of the last refactorization's
/// (refined) solution. After the peak the unit-load forces fall with the load while the
/// round-off of the internal force does not (it is that of the springs' forces, differences of
/// displacements of order one times the intact stiffness), so a purely relative test would
/// refactorize at nearly every event of a late post-peak branch for no gain in accuracy.
#[allow(clippy::too_many_arguments)]
fn updated_solution(
    solver: &mut SecantSolver<'_>,
    update: &mut FactorUpdate,
    mut tree: Option<&mut SparseForward>,
    damage: &Damage<'_>,
    free: &[u32],
    forces: &[f64],
    q_unit: &[f64],
    f_hat: &mut [f64],
    floor: f64,
    fine: &mut FinePhases,
) -> Option<Vec<f64>> {
    let nf = solver.free_count();
    let mut x = vec![0.0; nf];
    // The update was made by forward halves exactly when the run has the factor's tree.
    debug_assert_eq!(tree.is_some(), update.is_forward());
    match tree.as_deref_mut() {
        None => {
            let (mut columns, count) = update.pending_columns();
            if count > 0 {
                solver.solve_kept(&mut columns, count);
                update.push_columns(&columns);
            }
            update.solve_into(&mut x);
        }
        Some(tree) => {
            let y = forward_update(solver, tree, update, fine);
            let clock = std::time::Instant::now();
            let dx = solver.backward_kept(tree, &y);
            fine.backward += clock.elapsed().as_secs_f64();
            for ((xi, x0), d) in x.iter_mut().zip(update.x0()).zip(&dx) {
                *xi = x0 + d;
            }
        }
    }
    let mut q = q_unit.to_vec();
    let mut r = vec![0.0; nf];
    let mut last = f64::INFINITY;
    for pass in 0..3 {
        rbsm_solver::scatter(free, &mut q, &x);
        let clock = std::time::Instant::now();
        solver.internal_force_into(damage, &q, f_hat);
        fine.residual_force += clock.elapsed().as_secs_f64();
        let scale = f_hat.iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut r_norm = 0.0;
        for (d, &f) in free.iter().enumerate() {
            if f != u32::MAX {
                r[f as usize] = forces[d] - f_hat[d];
                r_norm += r[f as usize] * r[f as usize];
            }
        }
        let r_norm = r_norm.sqrt();
        if !(r_norm.is_finite() && scale.is_finite()) {
            return None;
        }
        // Converged, or stalled at the round-off of the internal force itself (after the
        // peak the load, and with it |F_int|, falls to 1 % of the stiffness times the
        // displacements, whose sums it is): accept what a direct solve would give.
        if r_norm <= (1e-12 * scale).max(floor) {
            return Some(q);
        }
        if pass == 2 || r_norm > 0.5 * last {
            return (r_norm <= (1e-10 * scale).max(floor)).then_some(q);
        }
        last = r_norm;
        solver.solve_kept(&mut r, 1);
        match tree.as_deref_mut() {
            Some(t) => {
                let y = update.correct_forward(&r);
                let clock = std::time::Instant::now();
                let dr = solver.backward_kept(t, &y);
                fine.backward += clock.elapsed().as_secs_f64();
                for (ri, d) in r.iter_mut().zip(&dr) {
                    *ri -= d;
                }
            }
            None => update.correct(&mut r),
        }
        for (xi, ri) in x.iter_mut().zip(&r) {
            *xi += ri;
        }
    }
    unreachable!("the loop returns")
}

/// The forward half of the updated solution's correction (the new slots' forward halves
/// solved first): its backward half-solve added to the kept solution is the updated one.
fn forward_update(
    solver: &mut SecantSolver<'_>,
    tree: &mut SparseForward,
    update: &mut FactorUpdate,
    fine: &mut FinePhases,
) -> Vec<f64> {
    let clock = std::time::Instant::now();
    let halves = update
        .pending_rhs()
        .iter()
        .map(|b| solver.forward_kept(tree, b))
        .collect();
    fine.forward += clock.elapsed().as_secs_f64();
    update.push_forward(halves);
    update.solve_forward()
}

/// The constant load's solution $\mathbf q_c = \mathbf K_s(\omega)^{-1}(\mathbf F_c;
/// \bar{\mathbf u}_c)$ with the factor of this event's unit-load solution (the kept one and
/// its update, if any), written to `q` (whose prescribed entries hold $\bar{\mathbf u}_c$) with
/// its internal force in `f`: from zero at the free DOFs, a solve of the residual
/// $\mathbf F_c - \mathbf F^{\rm int}(\mathbf q)$ and up to three corrections of iterative
/// refinement. Returns the residual's norm relative to the larger of $|\mathbf F_c|$ and
/// $|\mathbf F^{\rm int}|$ (0 for a zero constant load).
#[allow(clippy::too_many_arguments)]
fn constant_solution(
    solver: &mut SecantSolver<'_>,
    mut update: Option<&mut FactorUpdate>,
    mut tree: Option<&mut SparseForward>,
    damage: &Damage<'_>,
    free: &[u32],
    forces: &[f64],
    q: &mut [f64],
    f: &mut [f64],
) -> f64 {
    let nf = solver.free_count();
    let (mut x, mut r) = (vec![0.0; nf], vec![0.0; nf]);
    let f_norm = forces.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut relative = 0.0;
    for pass in 0..5 {
        rbsm_solver::scatter(free, q, &x);
        solver.internal_force_into(damage, q, f);
        let scale = f.iter().map(|v| v * v).sum::<f64>().sqrt().max(f_norm);
        let mut r_norm = 0.0;
        for (d, &i) in free.iter().enumerate() {
            if i != u32::MAX {
                r[i as usize] = forces[d] - f[d];
                r_norm += r[i as usize] * r[i as usize];
            }
        }
        let r_norm = r_norm.sqrt();
        relative = if r_norm == 0.0 { 0.0 } else { r_norm / scale };
        // A NaN is not converged, and not improved by more passes.
        if relative.is_nan() || relative <= 1e-13 || pass == 4 {
            break;
        }
        solver.solve_kept(&mut r, 1);
        match (tree.as_deref_mut(), update.as_deref_mut()) {
            (Some(t), Some(u)) if u.len() > 0 => {
                let y = u.correct_forward(&r);
                let dr = solver.backward_kept(t, &y);
                for (ri, d) in r.iter_mut().zip(&dr) {
                    *ri -= d;
                }
            }
            (None, Some(u)) if u.len() > 0 => u.correct(&mut r),
            _ => {}
        }
        for (xi, ri) in x.iter_mut().zip(&r) {
            *xi += ri;
        }
    }
    relative
}

/// Runs a sequentially linear analysis of `kin` on `tess` (the module docs), with the elastic
/// law `law`, the damage law `damage_law` at every CP that carries it and the reference load
/// `bcs`, calling `observer` after every event (an `Err` from it stops the run).
///
/// The result's `stop_reason` is `final_value`, `load_fraction`, `max_steps` (the events),
/// `exhausted` (no CP can damage further) or `separated` (the load path is cut:
/// [`SEPARATION_JUMP`]).
///
/// # Errors
/// [`IncrementalError::CannotCrack`], [`IncrementalError::Material`] (a CP that snaps back),
/// [`IncrementalError::Option`], [`IncrementalError::Solver`],
/// [`IncrementalError::EnergyBalance`], [`IncrementalError::ReleasedEnergy`],
/// [`IncrementalError::Observer`].
pub fn run<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    law: &ElasticLaw,
    damage_law: &DamageLaw,
    bcs: &BoundaryConditions,
    options: &SequentialOptions,
    observer: impl FnMut(&StepRecord, &StepState<'_>) -> Result<(), String>,
) -> Result<IncrementalResult, IncrementalError> {
    run_reporting(kin, tess, law, damage_law, bcs, options, observer).map(|(r, _)| r)
}

/// The whole model's displacements $\mathbf q = \lambda\hat{\mathbf q}(\omega)$ of a
/// sequentially linear state: the unit-load solution of the secant stiffness under the damage of
/// `history` (one assembly and factorization in `options`' form and ordering, on its phases,
/// refined as an event's solve is), scaled by the load factor `load_factor`. With a process
/// zone ([`SequentialOptions::condense`]) the observer sees a record's displacements on the
/// zone's rows only (zero elsewhere) except at full events; this recovers them everywhere from
/// the record's CP histories and load factor, equal to the uncondensed run's to round-off.
///
/// # Errors
/// [`IncrementalError::ConstantLoad`] with [`SequentialOptions::constant`] (the state is then
/// not a multiple of one solution), [`IncrementalError::CannotCrack`],
/// [`IncrementalError::Option`] (phases that do not fit), [`IncrementalError::Solver`].
pub fn state_displacements<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    law: &ElasticLaw,
    bcs: &BoundaryConditions,
    history: &[CpHistory],
    load_factor: f64,
    options: &SequentialOptions,
) -> Result<Vec<f64>, IncrementalError> {
    if options.constant.is_some() {
        return Err(IncrementalError::ConstantLoad {
            what: "a state under a constant load is not a multiple of one unit-load solution"
                .into(),
        });
    }
    tess.keep_facet_geometry();
    let crack = cracking_of(kin)?;
    let phases = options.phases.as_deref();
    check_phases(kin, crack, phases)?;
    let cps = kin.contact_points(tess);
    let secant = secant_matrix(kin, tess, law, bcs, crack, options)?;
    let mut solver =
        SecantSolver::with_secant(crack, tess, law, bcs, &cps, secant).with_phases(phases);
    let omega: Vec<f64> = history.iter().map(|h| h.omega).collect();
    let q_hat = solver.unit_solution(&omega)?;
    Ok(q_hat.iter().map(|v| load_factor * v).collect())
}

/// The state a rollback returns to: right after a full event's record, before its event.
struct Checkpoint {
    steps: usize,
    event_cps: Vec<usize>,
    tooth: Vec<usize>,
    omega: Vec<f64>,
    history: Vec<CpHistory>,
    dissipated_per_cp: Vec<f64>,
    negative_release: Vec<bool>,
    q_hat: Vec<f64>,
    f_hat: Vec<f64>,
    q_prev: Vec<f64>,
    f_ext_prev: Vec<f64>,
    f_int_prev: Vec<f64>,
    lambda_prev: f64,
    energies: [f64; 3],
    peak: f64,
    below: usize,
}

/// A record the observer has not seen yet (with a process zone): its index, the CP changes
/// up to it, and its state on the zone's rows.
struct Buffered {
    step: usize,
    changes: usize,
    q: Vec<f64>,
    f_int: Vec<f64>,
}

/// What the observer has not seen yet with a process zone: the records since the checkpoint,
/// the CP changes since the last record it saw (CP, history, dissipation), and its copies of
/// the per-CP state and of the state on the zone's rows (zero elsewhere).
struct Observed {
    buffered: Vec<Buffered>,
    changes: Vec<(usize, CpHistory, f64)>,
    history: Vec<CpHistory>,
    dissipated: Vec<f64>,
    q: Vec<f64>,
    f_int: Vec<f64>,
}

impl Observed {
    /// Calls `observer` for every buffered record, in order, with its state.
    fn flush(
        &mut self,
        observer: &mut impl FnMut(&StepRecord, &StepState<'_>) -> Result<(), String>,
        steps: &[StepRecord],
        rows: &[usize],
        cps: &[rbsm_kinematics::ContactPoint],
    ) -> Result<(), IncrementalError> {
        let mut applied = 0;
        for b in std::mem::take(&mut self.buffered) {
            for &(k, h, d) in &self.changes[applied..b.changes] {
                self.history[k] = h;
                self.dissipated[k] = d;
            }
            applied = b.changes;
            for (i, &d) in rows.iter().enumerate() {
                self.q[d] = b.q[i];
                self.f_int[d] = b.f_int[i];
            }
            observer(
                &steps[b.step],
                &StepState {
                    q: &self.q,
                    f_int: &self.f_int,
                    history: &self.history,
                    contact_points: cps,
                    dissipated_per_cp: &self.dissipated,
                },
            )
            .map_err(IncrementalError::Observer)?;
        }
        self.changes.clear();
        Ok(())
    }
}

/// [`run`], with what the process zone did ([`SequentialOptions::condense`]; zeros without
/// one).
///
/// # Errors
/// As [`run`].
pub fn run_reporting<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    law: &ElasticLaw,
    damage_law: &DamageLaw,
    bcs: &BoundaryConditions,
    options: &SequentialOptions,
    mut observer: impl FnMut(&StepRecord, &StepState<'_>) -> Result<(), String>,
) -> Result<(IncrementalResult, ZoneReport), IncrementalError> {
    let t_setup = std::time::Instant::now();
    tess.keep_facet_geometry();
    options.validate()?;
    let crack = cracking_of(kin)?;
    let phases = options.phases.as_deref();
    check_phases(kin, crack, phases)?;
    let cps = kin.contact_points(tess);
    let site = LawSite::new(
        crack,
        tess,
        law,
        damage_law,
        &cps,
        &options.elastic_cps,
        phases,
    )?;
    let secant = secant_matrix(kin, tess, law, bcs, crack, options)?;
    let mut solver =
        SecantSolver::with_secant(crack, tess, law, bcs, &cps, secant).with_phases(phases);
    let setup = t_setup.elapsed().as_secs_f64();
    let (mut t_law, mut t_energy) = (0.0, 0.0);

    let n = kin.dof_count(tess);
    let ncp = cps.len();
    let prescribed: Vec<bool> = bcs.prescribed().iter().map(Option::is_some).collect();
    let forces = bcs.forces();
    // The constant load, if any: its forces and held values, its solution and internal force
    // with the current damage, its strains; the constant factor μ of the last record.
    let constant = match &options.constant {
        Some(c) => Some(c.resolve(&prescribed)?),
        None => None,
    };
    let tie = match options
        .constant
        .as_ref()
        .and_then(|c| c.tie.as_ref().map(|t| (t, c)))
    {
        Some((t, c)) => Some(t.resolve(bcs.prescribed(), &c.prescribed)?),
        None => None,
    };
    let (mut q_con, mut f_con) = (vec![0.0; n], vec![0.0; n]);
    let (mut q_tie, mut f_tie) = (vec![0.0; n], vec![0.0; n]);
    let no_forces = vec![0.0; if tie.is_some() { n } else { 0 }];
    let mut strains_con = vec![[0.0; 2]; if constant.is_some() { ncp } else { 0 }];
    let mut mu_prev = 0.0;
    let mut nonconservative = 0.0f64;
    let constant_work = match options.fault {
        Some(EnergyFault::ConstantWork(f)) => f,
        _ => 1.0,
    };
    // Each CP's teeth, built when it first damages; its current tooth.
    let mut teeth: Vec<Option<Vec<Tooth>>> = vec![None; ncp];
    let mut tooth = vec![0usize; ncp];
    let mut omega = vec![0.0; ncp];
    let mut history = vec![CpHistory::default(); ncp];
    let mut dissipated_per_cp = vec![0.0; ncp];
    let mut negative_release = vec![false; ncp];
    let mut strains = vec![[0.0; 2]; ncp];
    let mut f_hat = vec![0.0; n];
    // The unit-load internal force with an event's new damage (the released energy's check).
    let mut f_jumped = vec![0.0; n];
    // The DOFs where `f_jumped` was evaluated again (all of them without a restricted form).
    let mut jumped_rows: Vec<usize> = Vec::new();
    let symmetric = crack.secant_symmetry() == Symmetry::Symmetric;
    // The unit load's prescribed values; the kept factorization's update; scratch.
    let q_unit: Vec<f64> = bcs.prescribed().iter().map(|p| p.unwrap_or(0.0)).collect();
    let mut update: Option<FactorUpdate> = None;
    let mut residual_floor = 0.0;
    let mut tree: Option<SparseForward> = None;
    let free_index = solver.free_index().to_vec();
    let mut t_update = 0.0;
    let mut fine = FinePhases::default();
    let (mut blocks, mut dofs) = (Vec::new(), Vec::new());
    // The last point of the path (the last record's state, before its event), its internal
    // force, and the work so far.
    let (mut q_prev, mut f_ext_prev, mut f_int_prev) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut lambda_prev = 0.0;
    let (mut work, mut dissipated, mut snap_loss) = (0.0f64, 0.0f64, 0.0f64);
    // The last event's CPs and their histories before the event (to undo it if no record
    // follows; not empty between an event and the next record, while its relaxation is
    // pending).
    let mut undo: Vec<(usize, CpHistory)> = Vec::new();
    let mut peak = 0.0f64;
    // The events in a row whose load was below the stop fraction.
    let mut below = 0usize;
    let mut steps: Vec<StepRecord> = Vec::new();
    // The process zone, if any: the zone, what it did, the checkpoint, the records the
    // observer has not seen, the CP changes since the last record it saw (CP, history,
    // dissipation) and the observer's copies of the per-CP state.
    let mut zone = options.condense.as_ref().map(|_| {
        let mut base: Vec<usize> = (0..n)
            .filter(|&d| prescribed[d] || forces[d] != 0.0)
            .chain(options.load.iter().map(|(d, _)| d.index()))
            .chain(options.displacement.iter().map(|(d, _)| d.index()))
            .collect();
        base.sort_unstable();
        base.dedup();
        Zone::new(kin, tess, ncp, n, solver.free_count(), base)
    });
    if let Some(z) = zone.as_mut() {
        z.grow(
            kin,
            crack,
            tess,
            law,
            &site.damage(&cps, &omega),
            &cps,
            &free_index,
            std::iter::empty(),
        );
    }
    let (factor, check_every, margin) = options
        .condense
        .as_ref()
        .map_or((1.0, 1, 0.0), |z| (z.factor, z.check_every, z.margin));
    // The smallest critical factor outside the zone at the last full recovery.
    let mut far_at_check = f64::INFINITY;
    let mut report = ZoneReport::default();
    let mut checkpoint: Option<Checkpoint> = None;
    let mut observed = Observed {
        buffered: Vec::new(),
        changes: Vec::new(),
        history: history.clone(),
        dissipated: dissipated_per_cp.clone(),
        q: vec![0.0; n],
        f_int: vec![0.0; n],
    };
    let mut force_full = true;
    let mut since_check = 0usize;
    let mut resume: Option<Vec<usize>> = None;
    let mut q_hat = vec![0.0; n];
    let mut lams: Vec<f64> = Vec::new();
    // The external force of a state λ q̂ with internal force λ F̂: applied forces at the free
    // DOFs, reactions at the prescribed ones.
    let external_at = |d: usize, lambda: f64, f_hat: &[f64]| -> f64 {
        if prescribed[d] {
            lambda * f_hat[d]
        } else {
            lambda * forces[d]
        }
    };
    let external = |lambda: f64, f_hat: &[f64]| -> Vec<f64> {
        (0..n).map(|d| external_at(d, lambda, f_hat)).collect()
    };
    let stop_reason = loop {
        let (lambda, batch) = if let Some(batch) = resume.take() {
            // Back at the checkpoint: its event again, on the enlarged zone.
            (lambda_prev, batch)
        } else {
            let event = steps.len() + 1;
            if steps.len() >= options.max_events {
                break "max_steps";
            }
            let (t, in_solver) = (std::time::Instant::now(), solver.solver_seconds());
            let factorized_before = solver.factorizations;
            let damage = site.damage(&cps, &omega);
            let kept = update
                .as_ref()
                .is_some_and(|u| u.len() <= options.max_update);
            let full = match zone.as_ref() {
                None => true,
                Some(_) => force_full || !kept || since_check + 1 >= check_every,
            };
            if let (false, Some(z), Some(u)) = (full, zone.as_mut(), update.as_mut()) {
                // A zone event: the updated solution on Q alone.
                let mut x = vec![0.0; z.free_q.len()];
                match tree.as_mut() {
                    Some(tree) => {
                        let y = forward_update(&mut solver, tree, u, &mut fine);
                        if z.nodes.is_none() {
                            let nodes = solver.with_kept(|f| tree.ancestors(f, &z.free_q));
                            z.nodes = Some(nodes);
                        }
                        let (nodes, work) = (z.nodes.as_deref().unwrap_or(&[]), &mut z.work);
                        let clock = std::time::Instant::now();
                        solver
                            .with_kept(|f| tree.backward_on(f, &y, nodes, work, &z.free_q, &mut x));
                        fine.backward += clock.elapsed().as_secs_f64();
                        for (xi, &j) in x.iter_mut().zip(&z.free_q) {
                            *xi += u.x0()[j as usize];
                        }
                    }
                    None => {
                        let (mut columns, count) = u.pending_columns();
                        if count > 0 {
                            solver.solve_kept(&mut columns, count);
                            u.push_columns(&columns);
                        }
                        u.solve_rows_into(&z.free_q, &mut x);
                    }
                }
                let mut xs = x.iter();
                for &d in &z.dofs {
                    q_hat[d] = match free_index[d] {
                        u32::MAX => q_unit[d],
                        _ => *xs.next().unwrap_or(&0.0),
                    };
                }
                z.internal_force_into(&q_hat, &mut f_hat);
                let (mut r2, mut s2) = (0.0f64, 0.0f64);
                for &d in &z.rows {
                    s2 += f_hat[d] * f_hat[d];
                    if free_index[d] != u32::MAX {
                        r2 += (forces[d] - f_hat[d]) * (forces[d] - f_hat[d]);
                    }
                }
                t_update += t.elapsed().as_secs_f64() - (solver.solver_seconds() - in_solver);
                // A NaN is not within.
                let within = r2.sqrt() <= (1e-12 * s2.sqrt()).max(residual_floor);
                if !within {
                    // Not what a direct solve attains: this event on the whole model.
                    force_full = true;
                    continue;
                }
            } else {
                let solved = update
                    .as_mut()
                    .filter(|u| u.len() <= options.max_update)
                    .and_then(|u| {
                        updated_solution(
                            &mut solver,
                            u,
                            tree.as_mut(),
                            &damage,
                            &free_index,
                            forces,
                            &q_unit,
                            &mut f_hat,
                            residual_floor,
                            &mut fine,
                        )
                    });
                q_hat = match solved {
                    Some(q) => q,
                    None => {
                        fine.take(update.as_mut());
                        let q = solver.unit_solution(&omega)?.to_vec();
                        crack.secant_internal_force_into(tess, law, &damage, &q, &mut f_hat);
                        residual_floor = 10.0 * free_residual(&free_index, forces, &f_hat);
                        if tree.is_none() && options.max_update > 0 && !options.full_columns {
                            tree = solver.sparse_forward_kept();
                        }
                        update = (options.max_update > 0).then(|| {
                            FactorUpdate::new(solver.kept_free_solution().to_vec(), tree.is_some())
                        });
                        q
                    }
                };
                t_update += t.elapsed().as_secs_f64() - (solver.solver_seconds() - in_solver);
                if let Some(z) = zone.as_ref() {
                    // The rows' internal force from the kept blocks, like a zone event's.
                    z.internal_force_into(&q_hat, &mut f_hat);
                }
                if let Some((forces_con, held)) = &constant {
                    // The constant load's solution with the same factor (and update).
                    q_con.clone_from(held);
                    let fresh = update.as_ref().is_none_or(|u| u.len() == 0);
                    let relative = constant_solution(
                        &mut solver,
                        update.as_mut(),
                        tree.as_mut(),
                        &damage,
                        &free_index,
                        forces_con,
                        &mut q_con,
                        &mut f_con,
                    );
                    if !fresh && (relative.is_nan() || relative > 1e-10) {
                        // Not what a direct solve attains: refactorize, then solve both again.
                        update = None;
                        continue;
                    }
                    if !relative.is_finite() {
                        return Err(rbsm_solver::SolverError::Singular {
                            free_dofs: solver.free_count(),
                            detail: "the constant load's solve gave non-finite displacements"
                                .into(),
                        }
                        .into());
                    }
                    if let Some((tied, force)) = &tie {
                        // The tie's own solution, then its common value in both loads.
                        q_tie.fill(0.0);
                        for &d in tied {
                            q_tie[d] = 1.0;
                        }
                        let relative = constant_solution(
                            &mut solver,
                            update.as_mut(),
                            tree.as_mut(),
                            &damage,
                            &free_index,
                            &no_forces,
                            &mut q_tie,
                            &mut f_tie,
                        );
                        if !fresh && (relative.is_nan() || relative > 1e-10) {
                            update = None;
                            continue;
                        }
                        let sum = |f: &[f64]| tied.iter().map(|&d| f[d]).sum::<f64>();
                        let stiffness = sum(&f_tie);
                        if !(relative.is_finite() && stiffness.is_finite() && stiffness > 0.0) {
                            return Err(rbsm_solver::SolverError::Singular {
                                free_dofs: solver.free_count(),
                                detail: format!(
                                    "the tie's stiffness is {stiffness} (the tied DOFs are not \
                                     restrained)"
                                ),
                            }
                            .into());
                        }
                        let x_hat = -sum(&f_hat) / stiffness;
                        let x_con = (force - sum(&f_con)) / stiffness;
                        for d in 0..n {
                            q_hat[d] += x_hat * q_tie[d];
                            f_hat[d] += x_hat * f_tie[d];
                            q_con[d] += x_con * q_tie[d];
                            f_con[d] += x_con * f_tie[d];
                        }
                    }
                    crack.law_strains_into(tess, law, &cps, &q_con, &mut strains_con);
                }
            }
            fine.take(update.as_mut());
            let t = std::time::Instant::now();
            // The candidates: the zone's CPs on a zone event, every CP otherwise.
            let zone_cps = zone.as_ref().filter(|_| !full).map(|z| &z.cps[..]);
            match zone_cps {
                Some(_) => {
                    let z = zone.as_ref().expect("a zone event");
                    crack.law_strains_into(
                        tess,
                        law,
                        &z.cp_list,
                        &q_hat,
                        &mut strains[..z.cps.len()],
                    );
                }
                None => crack.law_strains_into(tess, law, &cps, &q_hat, &mut strains),
            }
            fine.strains += t.elapsed().as_secs_f64();
            let count = zone_cps.map_or(ncp, <[usize]>::len);
            // With a constant load, the path of an event is μ from 0 to 1 at λ = 0, then λ
            // from 0 at μ = 1: a CP that the constant load alone takes beyond its strength
            // cracks on the first leg, at the μ ≤ 1 where it reaches it (the module docs).
            let mut mu = 1.0;
            let strength_of = |k: usize| -> Option<f64> {
                let strength = match &teeth[k] {
                    None => site.law(k).e0(site.e_n(k)),
                    Some(t) => t[tooth[k]].strength,
                };
                (site.active[k] && strength.is_finite()).then_some(strength)
            };
            let mut critical: Option<(f64, usize)> = None;
            lams.clear();
            if constant.is_some() {
                for (k, e) in strains_con.iter().enumerate() {
                    let m = strength_of(k)
                        .and_then(|s| ray_crossing(&site, k, *e, s))
                        .filter(|&m| m <= 1.0);
                    if let Some(m) = m
                        && critical.is_none_or(|(c, _)| m < c)
                    {
                        critical = Some((m, k));
                    }
                    lams.push(m.unwrap_or(f64::INFINITY));
                }
                if let Some((m, k)) = critical {
                    // The first leg: the event at μ = m, λ = 0.
                    mu = m;
                    critical = Some((0.0, k));
                } else {
                    lams.clear();
                }
            }
            if mu == 1.0 {
                // The critical CP: the smallest factor at which a CP reaches its tooth's strength,
                // each CP's factor on any thread, the smallest found in CP order (the same bits
                // and ties on any thread count).
                let factors: Vec<Option<f64>> = (0..count)
                    .into_par_iter()
                    .map(|i| {
                        let k = zone_cps.map_or(i, |z| z[i]);
                        strength_of(k).and_then(|s| match constant {
                            None => ray_crossing(&site, k, strains[i], s),
                            Some(_) => line_crossing(&site, k, strains_con[i], strains[i], s),
                        })
                    })
                    .collect();
                for (i, l) in factors.into_iter().enumerate() {
                    let k = zone_cps.map_or(i, |z| z[i]);
                    if let Some(l) = l
                        && critical.is_none_or(|(m, _)| l < m)
                    {
                        critical = Some((l, k));
                    }
                    lams.push(l.unwrap_or(f64::INFINITY));
                }
            }
            t_law += t.elapsed().as_secs_f64();
            // Where the run stops at this event: no CP anywhere can crack (`exhausted`), or the
            // body's load path is cut and the next CP cracks only on the cap's residual
            // stiffness, at a factor [`SEPARATION_JUMP`] times the largest so far (the factor of
            // the last event bounds the largest from below: the scan is rare). A zone event
            // asks the whole model first; a full one keeps the records since the checkpoint.
            let stop = match critical {
                None => Some("exhausted"),
                Some((lambda, _))
                    if constant.is_none()
                        && !steps.is_empty()
                        && lambda > SEPARATION_JUMP * lambda_prev
                        && lambda
                            > SEPARATION_JUMP
                                * steps.iter().map(|s| s.load_factor).fold(0.0, f64::max) =>
                {
                    Some("separated")
                }
                Some(_) => None,
            };
            if let Some(reason) = stop {
                if zone_cps.is_some() {
                    force_full = true;
                    continue;
                }
                if let Some(z) = zone.as_ref() {
                    observed.flush(&mut observer, &steps, &z.rows, &cps)?;
                }
                break reason;
            }
            let (lambda, k) = critical.expect("a critical CP where the run goes on");
            // The event's CPs: the critical one, and with δ every CP within (1 + δ) of it.
            let batch: Vec<usize> = if options.delta > 0.0 {
                // On the first leg the factors in `lams` are μ's.
                let smallest = if mu < 1.0 { mu } else { lambda };
                (0..count)
                    .filter(|&i| lams[i] <= (1.0 + options.delta) * smallest)
                    .map(|i| zone_cps.map_or(i, |z| z[i]))
                    .collect()
            } else {
                vec![k]
            };
            let load_at = |f: &[f64]| -> f64 {
                match constant {
                    None => options
                        .load
                        .iter()
                        .map(|&(d, w)| w * (lambda * f[d.index()]))
                        .sum(),
                    Some(_) => options
                        .load
                        .iter()
                        .map(|&(d, w)| w * (mu * f_con[d.index()] + lambda * f[d.index()]))
                        .sum(),
                }
            };
            let zone_event = zone_cps.is_some();
            if let Some(z) = zone.as_mut() {
                if zone_event
                    && (batch.iter().any(|&i| !z.member[i])
                        || (1.0 + margin) * lambda >= far_at_check)
                {
                    // A CP at the zone's edge cracks first: this event on the whole model.
                    force_full = true;
                    continue;
                }
                if zone_event {
                    // Where the run would stop, the far field is checked first.
                    let load = load_at(&f_hat);
                    let stops = options.final_value.is_some_and(|fv| lambda >= fv)
                        || steps.len() + 1 >= options.max_events
                        || options.stop_load_fraction.is_some_and(|frac| {
                            load < peak && load < frac * peak && below + 1 >= options.stop_window
                        });
                    if stops {
                        force_full = true;
                        continue;
                    }
                    report.zone_events += 1;
                    since_check += 1;
                } else {
                    report.full_events += 1;
                    // The far field: a CP outside the zone that cracks below an event taken since
                    // the checkpoint sends the run back there.
                    let since = checkpoint.as_ref().map_or(steps.len(), |c| c.steps);
                    let taken = steps[since..]
                        .iter()
                        .map(|s| s.load_factor)
                        .fold(0.0, f64::max);
                    let far = (0..ncp)
                        .filter(|&i| !z.member[i])
                        .map(|i| lams[i])
                        .fold(f64::INFINITY, f64::min);
                    if steps.len() > since && far < (1.0 + margin) * taken {
                        let ck = checkpoint.as_ref().expect("events since a checkpoint");
                        report.rollbacks += 1;
                        report.retraced += steps.len() - since;
                        let late: Vec<usize> = (0..ncp)
                            .filter(|&i| !z.member[i] && lams[i] < factor.max(1.0 + margin) * taken)
                            .collect();
                        steps.truncate(ck.steps);
                        tooth.clone_from(&ck.tooth);
                        omega.clone_from(&ck.omega);
                        history.clone_from(&ck.history);
                        dissipated_per_cp.clone_from(&ck.dissipated_per_cp);
                        negative_release.clone_from(&ck.negative_release);
                        q_hat.clone_from(&ck.q_hat);
                        f_hat.clone_from(&ck.f_hat);
                        q_prev.clone_from(&ck.q_prev);
                        f_ext_prev.clone_from(&ck.f_ext_prev);
                        f_int_prev.clone_from(&ck.f_int_prev);
                        lambda_prev = ck.lambda_prev;
                        [work, dissipated, snap_loss] = ck.energies;
                        peak = ck.peak;
                        below = ck.below;
                        undo.clear();
                        observed.buffered.clear();
                        observed.changes.clear();
                        update = None;
                        since_check = 0;
                        let damage = site.damage(&cps, &omega);
                        z.refresh_all(crack, tess, law, &damage);
                        z.grow(kin, crack, tess, law, &damage, &cps, &free_index, late);
                        z.internal_force_into(&q_hat, &mut f_hat);
                        resume = Some(ck.event_cps.clone());
                        continue;
                    }
                    // Confirmed: the observer sees the records since the checkpoint.
                    observed.flush(&mut observer, &steps, &z.rows, &cps)?;
                    observed.history.clone_from(&history);
                    observed.dissipated.clone_from(&dissipated_per_cp);
                    since_check = 0;
                    force_full = false;
                }
            }
            // The path: the relaxation at the last event's load factor, then the linear branch.
            let t = std::time::Instant::now();
            let rows = zone.as_ref().map(|z| &z.rows[..]);
            let (relaxation_work, snap, q, f_ext, stored) = match rows {
                None if constant.is_some() => {
                    // The same with the constant load: a state (μ, λ) is μ q_c + λ q̂, its
                    // internal force μ F_c^int + λ F̂, its external force the applied
                    // μ F_c + λ F_v at the free DOFs and the reactions at the prescribed ones.
                    let forces_con = constant.as_ref().map_or(&[][..], |c| &c.0[..]);
                    let state = |m: f64, l: f64| -> (Vec<f64>, Vec<f64>, Vec<f64>) {
                        let q: Vec<f64> = (0..n).map(|d| m * q_con[d] + l * q_hat[d]).collect();
                        let f: Vec<f64> = (0..n).map(|d| m * f_con[d] + l * f_hat[d]).collect();
                        let ext = (0..n)
                            .map(|d| {
                                if prescribed[d] {
                                    f[d]
                                } else {
                                    m * constant_work * forces_con[d] + l * forces[d]
                                }
                            })
                            .collect();
                        (q, f, ext)
                    };
                    let (q_after, f_after, ext_after) = state(mu_prev, lambda_prev);
                    let relaxation_work = trapezoid(&q_prev, &f_ext_prev, &q_after, &ext_after);
                    // The snap from its definition, F_b = F_int(ω_new, q_b) in `f_jumped`.
                    let snap = if undo.is_empty() {
                        0.0
                    } else {
                        relaxation_release(&q_prev, &q_after, &f_jumped, &f_after, symmetric)
                    };
                    let (q, f, f_ext) = state(mu, lambda);
                    let loading = trapezoid(&q_after, &ext_after, &q, &f_ext);
                    // A straight path that is not a ray: with a non-symmetric secant stiffness
                    // its work differs from the change of ½ q·F_int by ½ (F_a·q − F·q_a).
                    if !symmetric {
                        nonconservative += 0.5
                            * (0..n)
                                .map(|d| f_after[d] * q[d] - f[d] * q_after[d])
                                .sum::<f64>();
                    }
                    let stored = 0.5 * (0..n).map(|d| q[d] * f[d]).sum::<f64>();
                    ([relaxation_work, loading], snap, q, f_ext, stored)
                }
                None => {
                    let q_after: Vec<f64> = q_hat.iter().map(|v| lambda_prev * v).collect();
                    let f_after = external(lambda_prev, &f_hat);
                    let relaxation_work = trapezoid(&q_prev, &f_ext_prev, &q_after, &f_after);
                    // The snap, from its definition (not the remainder of the balance): the
                    // energy the relaxation at the fixed load factor releases, from the event's
                    // state q_b = q_prev (internal force with the new damage F_b = λ F_jumped)
                    // to the new equilibrium q_a = q_after (F_a = λ F̂):
                    // ½ (q_b − q_a)·(F_b − F_a) = ½ Δqᵀ K(ω_new) Δq, and where the secant
                    // stiffness is not symmetric the work of its skew part,
                    // ½ (q_a·F_b − q_b·F_a). It uses neither ΔD nor the work nor a stored
                    // energy, so W = U + D checks all three.
                    let snap = if undo.is_empty() {
                        0.0
                    } else {
                        // λ ½(…) rounds as ½λ(…): the halving is exact.
                        lambda_prev
                            * relaxation_release(&q_prev, &q_after, &f_jumped, &f_hat, symmetric)
                    };
                    let q: Vec<f64> = q_hat.iter().map(|v| lambda * v).collect();
                    let f_ext = external(lambda, &f_hat);
                    let loading = trapezoid(&q_after, &f_after, &q, &f_ext);
                    let stored = 0.5 * (0..n).map(|d| q[d] * (lambda * f_hat[d])).sum::<f64>();
                    ([relaxation_work, loading], snap, q, f_ext, stored)
                }
                Some(rows) => {
                    // The same sums over the zone's rows: elsewhere a DOF is free, unloaded and
                    // untouched, and its terms are its residual's (the module `condensed`).
                    let (mut w0, mut w1, mut sym, mut skew, mut stored) =
                        (0.0f64, 0.0, 0.0, 0.0, 0.0);
                    for &d in rows {
                        let (qa, fa) =
                            (lambda_prev * q_hat[d], external_at(d, lambda_prev, &f_hat));
                        let (q1, f1) = (lambda * q_hat[d], external_at(d, lambda, &f_hat));
                        w0 += 0.5 * (f_ext_prev[d] + fa) * (qa - q_prev[d]);
                        w1 += 0.5 * (fa + f1) * (q1 - qa);
                        sym += (q_prev[d] - qa) * (f_jumped[d] - f_hat[d]);
                        skew += qa * f_jumped[d] - q_prev[d] * f_hat[d];
                        stored += q1 * lambda * f_hat[d];
                    }
                    let skew = if symmetric { 0.0 } else { skew };
                    let snap = if undo.is_empty() {
                        0.0
                    } else {
                        0.5 * lambda_prev * (sym + skew)
                    };
                    let (q, f_ext) = if full {
                        (
                            q_hat.iter().map(|v| lambda * v).collect(),
                            external(lambda, &f_hat),
                        )
                    } else {
                        (Vec::new(), Vec::new())
                    };
                    ([w0, w1], snap, q, f_ext, 0.5 * stored)
                }
            };
            work += relaxation_work[0];
            dissipated += snap;
            snap_loss += snap;
            if let Some(&(k, _)) = undo.first() {
                dissipated_per_cp[k] += snap;
                if zone.is_some() {
                    observed.changes.push((k, history[k], dissipated_per_cp[k]));
                }
            }
            work += relaxation_work[1];
            let load = load_at(&f_hat);
            let post_peak = load < peak;
            let balance = if work.abs() > 0.0 {
                (work - stored - dissipated - nonconservative) / work
            } else {
                0.0
            };
            let tol = if post_peak {
                options.energy_tol
            } else {
                options.energy_tol_pre_peak
            };
            t_energy += t.elapsed().as_secs_f64();
            if balance.abs() > tol {
                return Err(IncrementalError::EnergyBalance {
                    step: event,
                    error: balance,
                    tol,
                    work,
                    stored,
                    dissipated,
                });
            }
            peak = peak.max(load);
            let displacement = match constant {
                None => options
                    .displacement
                    .iter()
                    .map(|&(d, w)| w * (lambda * q_hat[d.index()]))
                    .sum(),
                Some(_) => options
                    .displacement
                    .iter()
                    .map(|&(d, w)| w * q[d.index()])
                    .sum(),
            };
            let record = StepRecord {
                step: event,
                load_factor: lambda,
                control: lambda,
                load,
                displacement,
                work,
                elastic_energy: stored,
                dissipated,
                nonconservative,
                snap_loss,
                balance_error: balance,
                n_damaged: omega.iter().filter(|&&w| w > 0.0).count(),
                n_cracked: omega.iter().filter(|&&w| w > 0.5).count(),
                iterations: 1,
                factorizations: solver.factorizations - factorized_before,
                post_peak,
                constant_factor: if constant.is_some() { mu } else { 0.0 },
            };
            if full {
                let f_int: Vec<f64> = match constant {
                    None => f_hat.iter().map(|v| lambda * v).collect(),
                    Some(_) => (0..n).map(|d| mu * f_con[d] + lambda * f_hat[d]).collect(),
                };
                observer(
                    &record,
                    &StepState {
                        q: &q,
                        f_int: &f_int,
                        history: &history,
                        contact_points: &cps,
                        dissipated_per_cp: &dissipated_per_cp,
                    },
                )
                .map_err(IncrementalError::Observer)?;
                q_prev = q;
                f_ext_prev = f_ext;
                f_int_prev = f_int;
            } else {
                let z = zone.as_ref().expect("a zone event");
                observed.buffered.push(Buffered {
                    step: steps.len(),
                    changes: observed.changes.len(),
                    q: z.rows.iter().map(|&d| lambda * q_hat[d]).collect(),
                    f_int: z.rows.iter().map(|&d| lambda * f_hat[d]).collect(),
                });
                for &d in &z.rows {
                    q_prev[d] = lambda * q_hat[d];
                    f_ext_prev[d] = external_at(d, lambda, &f_hat);
                }
            }
            steps.push(record);
            options.progress.report(|| crate::progress::Report {
                done: steps.len(),
                events: true,
                iterations: 0,
                load,
                peak_load: peak,
                load_factor: lambda,
                control: lambda,
                dissipated,
                fraction: crate::progress::fraction_done(
                    lambda,
                    options.final_value,
                    load,
                    peak,
                    options.stop_load_fraction,
                ),
            });
            undo.clear();
            lambda_prev = lambda;
            mu_prev = mu;
            if let Some(fv) = options.final_value
                && lambda >= fv
            {
                break "final_value";
            }
            if let Some(frac) = options.stop_load_fraction {
                // An event under part of the constant load (λ = 0) counts too: past the peak,
                // a body that no longer holds the constant load cracks on at λ = 0.
                below = if post_peak && load < frac * peak {
                    below + 1
                } else {
                    0
                };
                if below >= options.stop_window {
                    break "load_fraction";
                }
            }
            if let (true, Some(z)) = (full, zone.as_mut()) {
                // The checkpoint: the zone takes the CPs within its factor of this event.
                let grow: Vec<usize> = (0..ncp)
                    .filter(|&i| lams[i] <= factor * lambda || omega[i] > 0.0)
                    .chain(batch.iter().copied())
                    .collect();
                let damage = site.damage(&cps, &omega);
                z.grow(kin, crack, tess, law, &damage, &cps, &free_index, grow);
                z.internal_force_into(&q_hat, &mut f_hat);
                far_at_check = (0..ncp)
                    .filter(|&i| !z.member[i] && !batch.contains(&i))
                    .map(|i| lams[i])
                    .fold(f64::INFINITY, f64::min);
                checkpoint = Some(Checkpoint {
                    steps: steps.len(),
                    event_cps: batch.clone(),
                    tooth: tooth.clone(),
                    omega: omega.clone(),
                    history: history.clone(),
                    dissipated_per_cp: dissipated_per_cp.clone(),
                    negative_release: negative_release.clone(),
                    q_hat: q_hat.clone(),
                    f_hat: f_hat.clone(),
                    q_prev: q_prev.clone(),
                    f_ext_prev: f_ext_prev.clone(),
                    f_int_prev: f_int_prev.clone(),
                    lambda_prev,
                    energies: [work, dissipated, snap_loss],
                    peak,
                    below,
                });
            }
            (lambda, batch)
        };
        // The event: its CPs take their next teeth, releasing energy at the fixed state q_prev.
        let t = std::time::Instant::now();
        let mut changed = Vec::new();
        let (mut released, mut released_moduli) = (0.0, 0.0f64);
        let mut released_cp = Vec::with_capacity(batch.len());
        for &k in &batch {
            let teeth_k = match &mut teeth[k] {
                Some(t) => t,
                slot => slot.insert(site.law(k).saw_tooth(
                    site.e_n(k),
                    site.lengths[k],
                    options.teeth_damage,
                    options.teeth_stress,
                    options.max_drop,
                )?),
            };
            tooth[k] += 1;
            let next = teeth_k[tooth[k]];
            undo.push((k, history[k]));
            // The blocks the event changes: their change updates the kept factor, and
            // releases ΔD = −½ q_bᵀ ΔK q_b at the fixed state (computed block by block, free of
            // the cancellation of two stored energies).
            crack.damage_blocks_into(tess, &cps, k, &mut blocks);
            let mut before = Vec::with_capacity(blocks.len());
            for &b in &blocks {
                kin.block_dofs_into(tess, b, &mut dofs);
                let mut v = vec![0.0; dofs.len() * dofs.len()];
                let damage = site.damage(&cps, &omega);
                crack.secant_block_values_into(tess, law, &damage, b, &mut v);
                let mut g = Vec::new();
                let rank_one = rank_one_of(&solver, crack, tess, law, &damage, b, &mut g)
                    .map(|alpha| (alpha, g));
                before.push((dofs.clone(), v, rank_one));
            }
            omega[k] = next.omega;
            history[k] = CpHistory {
                kappa: next.kappa,
                omega: next.omega,
            };
            // ΔD, and the sum of the moduli of its terms (what its round-off is relative to).
            let mut released_k = 0.0;
            for (&b, (dofs, old, old_rank_one)) in blocks.iter().zip(&before) {
                let m = dofs.len();
                let mut delta = vec![0.0; m * m];
                let damage = site.damage(&cps, &omega);
                crack.secant_block_values_into(tess, law, &damage, b, &mut delta);
                for (dv, ov) in delta.iter_mut().zip(old) {
                    *dv -= ov;
                }
                for (a, da) in dofs.iter().enumerate() {
                    for (c, dc) in dofs.iter().enumerate() {
                        let term = 0.5 * q_prev[da.index()] * delta[a * m + c] * q_prev[dc.index()];
                        released_k -= term;
                        released_moduli += term.abs();
                    }
                }
                let mut g = Vec::new();
                let new_rank_one = rank_one_of(&solver, crack, tess, law, &damage, b, &mut g);
                if let Some(multiplier) = solver.multiplier_free_index(b) {
                    // The augmented form: the block's change is its vector's, on the row of
                    // its multiplier.
                    let kept = update.as_mut().is_some_and(|u| {
                        add_multiplier_change(
                            u,
                            &free_index,
                            &q_unit,
                            dofs,
                            multiplier,
                            old_rank_one.as_ref().map(|(a, g)| (*a, &g[..])),
                            new_rank_one.map(|a| (a, &g[..])),
                        )
                    });
                    if !kept {
                        update = None;
                    }
                } else if let Some(u) = update.as_mut() {
                    // A rank-one block by its vector where it can, else by its DOFs.
                    let by_vector = match (old_rank_one, new_rank_one) {
                        (Some((alpha_old, g_old)), Some(alpha)) if *alpha_old == alpha => {
                            u.add_rank_one(&free_index, b, dofs, alpha, g_old, &g, &q_unit)
                        }
                        _ => false,
                    };
                    if !by_vector {
                        u.add_block(&free_index, dofs, &delta, &q_unit);
                    }
                }
            }
            match options.fault {
                Some(EnergyFault::Released(f) | EnergyFault::ReleasedUnchecked(f)) => {
                    released_k *= f;
                }
                Some(EnergyFault::ConstantWork(_)) | None => {}
            }
            released += released_k;
            released_cp.push(released_k);
            changed.extend_from_slice(&blocks);
        }
        // The same release by an independent evaluation, the kinematics' internal force with
        // the factors 1 − ω: ½ q·(F_int(ω_old, q) − F_int(ω_new, q)), term by term (a term is
        // exactly 0 where the CP does not act), free of the cancellation of two stored
        // energies. F_int(ω_new, q̂) is kept: the next relaxation's snap starts from it. With a
        // process zone, on its rows by its kept blocks.
        let damage = site.damage(&cps, &omega);
        let (mut independent, mut scale) = (0.0f64, 0.0f64);
        match zone.as_mut() {
            None if constant.is_some() => {
                // With a constant load, at the state itself: F_int(ω_old, q_b) is the record's
                // internal force.
                crack.secant_internal_force_into(tess, law, &damage, &q_prev, &mut f_jumped);
                for d in 0..n {
                    let term = 0.5 * q_prev[d] * (f_int_prev[d] - f_jumped[d]);
                    independent += term;
                    scale += term.abs();
                }
            }
            None => {
                let clock = std::time::Instant::now();
                // F̂ = F_int(ω_old, q̂): only the entries the event reaches can move, and every
                // other term of the sum is exactly zero.
                f_jumped.copy_from_slice(&f_hat);
                let by_rows = !options.full_release_force
                    && crack.secant_internal_force_rows_into(
                        tess,
                        law,
                        &damage,
                        &cps,
                        &batch,
                        &q_hat,
                        &mut f_jumped,
                        &mut jumped_rows,
                    );
                if !by_rows {
                    crack.secant_internal_force_into(tess, law, &damage, &q_hat, &mut f_jumped);
                    jumped_rows.clear();
                    jumped_rows.extend(0..n);
                }
                fine.release_force += clock.elapsed().as_secs_f64();
                for &d in &jumped_rows {
                    let term = 0.5 * q_prev[d] * lambda * (f_hat[d] - f_jumped[d]);
                    independent += term;
                    scale += term.abs();
                }
            }
            Some(z) => {
                z.refresh(crack, tess, law, &damage, &changed);
                z.internal_force_into(&q_hat, &mut f_jumped);
                for &d in &z.rows {
                    let term = 0.5 * q_prev[d] * lambda * (f_hat[d] - f_jumped[d]);
                    independent += term;
                    scale += term.abs();
                }
            }
        }
        let scale = scale.max(released_moduli);
        let event = steps.len();
        if !matches!(options.fault, Some(EnergyFault::ReleasedUnchecked(_)))
            // A NaN fails too.
            && !matches!(
                (released - independent)
                    .abs()
                    .partial_cmp(&(RELEASE_TOL * scale + RELEASE_FLOOR * work.abs())),
                Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
            )
        {
            return Err(IncrementalError::ReleasedEnergy {
                step: event,
                cp: batch[0],
                blocks: released,
                independent,
                scale,
                tol: RELEASE_TOL,
            });
        }
        dissipated += released;
        for (&k, &r) in batch.iter().zip(&released_cp) {
            dissipated_per_cp[k] += r;
            if r < 0.0 {
                negative_release[k] = true;
            }
            if zone.is_some() {
                observed.changes.push((k, history[k], dissipated_per_cp[k]));
            }
        }
        t_energy += t.elapsed().as_secs_f64();
    };
    // The result is the last record's state: a run that stopped before recording the state
    // after an event has that event undone.
    for &(k, h) in undo.iter().rev() {
        history[k] = h;
    }
    let mut timings = solver.timings(setup, t_law, t_energy);
    timings.push(("update", t_update));
    fine.take(update.as_mut());
    timings.extend(fine.timings(t_law));
    timings.push(("energy/release force", fine.release_force));
    if tree.is_some() {
        // Marks a run whose updates used forward halves (the time is in "solve" and "update").
        timings.push(("forward halves", 0.0));
    }
    if solver.form() == SolverForm::Augmented {
        // Marks a run on the augmented form.
        timings.push(("augmented form", 0.0));
    }
    if let Some(z) = zone.as_ref() {
        report.zone_cps = z.member.iter().filter(|&&m| m).count();
        report.watched_cps = z.cps.len();
        report.zone_dofs = z.n_dofs();
    }
    let factorizations = solver.factorizations;
    drop(solver);
    Ok((
        IncrementalResult {
            steps,
            q: q_prev,
            f_int: f_int_prev,
            history,
            dissipated_per_cp,
            contact_points: cps,
            stop_reason,
            timings,
            negative_release_cps: negative_release.iter().filter(|&&b| b).count(),
            factorizations,
            gmres: Default::default(),
        },
        report,
    ))
}
