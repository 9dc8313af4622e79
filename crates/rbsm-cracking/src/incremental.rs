//! The incremental solver: load steps, Newton (or secant) iterations and the energy balance of
//! a cracking model (a kinematics that carries a contact law, [`rbsm_kinematics::Cracking`]).
//!
//! # Loading
//! The load case's prescribed displacements $\hat{\mathbf q}_p$ and forces $\hat{\mathbf F}$ (the
//! reference [`BoundaryConditions`]) are scaled by a load factor $\lambda$; one constraint per
//! step fixes it:
//! * [`Control::LoadFactor`] (*displacement control* when the load is a prescribed
//!   displacement): $\lambda$ grows by the step;
//! * [`Control::Combination`] (*indirect control*): a linear combination
//!   $\tau = \mathbf c^T\mathbf q$ of DOFs (a crack-mouth opening $u_j - u_i$, say) grows by the
//!   step and $\lambda$ is an unknown: it follows a snap-back where $\lambda$ falls while the
//!   opening grows;
//! * [`Control::Dissipation`] (*indirect control by energy*): the energy released per step,
//!   $\tfrac12(\mathbf F_{n-1}\cdot\mathbf q_n - \mathbf F_n\cdot\mathbf q_{n-1})$, grows by the
//!   step (Gutiérrez 2004), from the elastic limit on. It needs no choice of DOFs and passes
//!   every snap-back, because a damage model dissipates monotonically. Past the elastic limit
//!   the load factor is stepped until the structure softens, and the first dissipative step is
//!   what the last of those steps released, so that it adapts to the mesh
//!   ([`crate::arclength`]); the steps then grow like any other.
//!
//! # Iterations
//! [`Iteration::Newton`] (default): Newton–Raphson on equilibrium and the constraint, with the
//! consistent tangent $\mathbf K_t = \mathbf K_s + \sum_{cp}(\partial\mathbf F/\partial\omega_{cp})
//! (\partial\omega_{cp}/\partial\mathbf q)^T$ of the loading CPs (non-symmetric, LU) and the
//! constraint as a bordering equation: two solves per iteration, $\delta\mathbf q_R = -\mathbf K_t^{-1}\mathbf R$
//! and $\delta\mathbf q_F = \mathbf K_t^{-1}(\hat{\mathbf F}_f - \mathbf K_{t,fp}\hat{\mathbf q}_p)$, then
//! $\delta\lambda$ from the linearised constraint. Where the secant matrix is symmetric
//! (`spring-network`, `rbsm`) the two solves are GMRES on the assembled tangent, preconditioned
//! by an $\mathbf L\mathbf D\mathbf L^T$ factorization of its symmetric part on the secant
//! matrix's Cholesky structure ([`TangentSolve::SymmetricPart`], the default; [`TangentSolve::Lu`]
//! factorizes the tangent by LU instead, the fallback of any iteration whose LDLᵀ or GMRES fails).
//! On the notched strip a sparse LU of the tangent took 23 ms against 8 ms for the LDLᵀ at
//! s = 4 mm (623 cells) and about 0.9 s against 0.11 s at s = 1 mm (9 960 cells): the LU's
//! fill grows faster; GMRES needed 10 and 7 iterations per solve. The damage is always the
//! law's at the current strains (the trial history $\kappa = \max(\kappa_{n-1}, \varepsilon_{eq})$).
//! A CP whose loading state flips three times within a step is *frozen*: the law's state in the
//! residual, its secant stiffness in the tangent (the cycling stops, the convergence becomes
//! linear). Where Newton fails (typically a few CPs cycling between loading and unloading; an
//! attempt is given up early when its error grows a hundredfold), the step is retried with
//! [`Iteration::Secant`] iterations (solve with $\mathbf K_s(\omega)$, update the damage,
//! repeat; Anderson-accelerated), and only then halved.
//!
//! An experiment, off by default ([`IncrementalOptions::hold`], with
//! [`IncrementalOptions::predictor`]): each step first starts from the last step's increment
//! scaled to the new step, and a CP that flips three times is *held* in its state at the third
//! flip, in the residual and the tangent alike — unloading (the committed history) or loading
//! (the law's loading branch continued below $\kappa_{n-1}$ by its tangent), so that Newton
//! solves a smooth problem and converges quadratically. Once it has, each held CP is checked
//! against the law; a contradicted one is held in the other state (frozen after four
//! contradictions) and the iterations go on; when all agree, they are released and the law
//! decides convergence at that state. Such an attempt gets at most 100 iterations, then the
//! step is retried as above; a diverging attempt halves the step at once while it is above an
//! eighth of the nominal one, and the secant fallback gets 60 iterations. On the notched strip
//! at s = 4 mm this took the `spring-network` curve from 1 008 factorizations (failed attempts
//! included) to 528 and the `rbsm` curve from 3 579 to 2 203, but the `spring-network` curve at
//! s = 2 mm took as many (3 854 against 3 861), and at s = 1 mm many of its pre-peak attempts
//! failed (a step of 160 iterations where the default took 5). Hence off. With either, the accepted states are the law's, to the same tolerances.
//!
//! Two more options, off by default, retry a step whose Newton attempt failed:
//! [`IncrementalOptions::implex`] (an attempt that ran out of iterations; one that diverged is
//! halved as before) starts Newton again from the secant solution under the damage
//! extrapolated from the last two steps (IMPL-EX), and [`IncrementalOptions::local_control`]
//! (an attempt that ran out of iterations or diverged) makes the equivalent strain of the CP
//! that snaps back (the first to flip three times) the step's control, the load factor free
//! ([`LOCAL_STRAIN_STEPS`]). On the notched strip at s = 2 mm (`spring-network`) the default
//! stops at a snap after the peak (step 73, the step below its floor), and local control takes
//! the curve to its end (100 steps, 3 953 factorizations in all); the IMPL-EX retry rescued no
//! step there.
//!
//! Convergence: the largest damage change is at most `damage_tol` ($10^{-6}$) and
//! $\|\mathbf F^{\rm int}_f - \lambda\hat{\mathbf F}_f\| \le$ `residual_tol`$\,\|\mathbf F^{\rm ext}\|$
//! ($10^{-6}$; $\mathbf F^{\rm ext}$ with the reactions at the prescribed DOFs; near full
//! separation, where the load vanishes, $\|\mathbf F^{\rm ext}\|$ is floored at a tenth of its
//! largest value so far). The pattern and the symbolic factorization are built once; a numeric
//! factorization is redone only when some CP's damage or loading state changed. A step that
//! does not converge, or whose energy balance fails, is halved; a step below `min_step` is
//! [`IncrementalError::StepTooSmall`] naming the step. After two easy steps the step grows by
//! 1.5, up to `max_step`.
//!
//! The alternative without iterations, sequentially linear analysis on a saw-tooth of the law,
//! is [`crate::sequential`]; it shares this module's secant solver and CP data.
//!
//! # Energy balance
//! Every converged step: the external work $W$ (trapezoid rule over the converged states), the
//! stored energy $U = \tfrac12\mathbf q^T\mathbf F^{\rm int}$, and the dissipation
//! $D = \int\sum_{cp} r_{cp}\,d\omega_{cp}$ with the kinematics' release rates, integrated along
//! the straight path between the two converged states (the law evaluated along it; along a
//! straight strain path the equivalent strain, a convex function, peaks at an end, so the path
//! ends at the step's history) with as many substeps as a relative change of at most $10^{-4}$
//! needs. For a kinematics whose secant stiffness is symmetric, $W = U + D$ must hold within
//! `energy_tol_pre_peak` (0.1 %) of $W$ up to the peak load and `energy_tol` (1 %) after it. A
//! non-symmetric secant stiffness (`fe-rbsm`) has no potential: $W - U - D$ is the work of its
//! non-conservative part $N = \tfrac12\int\mathbf q^T(\mathbf K_s^T - \mathbf K_s)\,d\mathbf q$, which
//! is integrated along the same path and reported; the check is then $W = U + D + N$.
//!
//! # Determinism
//! Every parallel loop collects in a fixed order, every sum runs sequentially in CP or DOF
//! order and the factorizations are sequential, so a run gives the same bits on any thread
//! count.

use rayon::prelude::*;
use rbsm_geometry::Tessellation;
use rbsm_kinematics::{ContactPoint, CpState, Cracking, Damage, DofId, Kinematics};
use rbsm_material::{CpHistory, CpMaterials, DamageLaw, ElasticLaw, MaterialError};
use std::sync::Arc;
use thiserror::Error;

use crate::arclength::Phase;
use crate::progress::{ProgressHook, Report, fraction_done};
use rbsm_solver::{
    AssembledSystem, AugmentedSolver, BoundaryConditions, FillOrdering, LinearSolver, SolverError,
    SolverForm, scatter,
};

/// Errors of the incremental solver.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IncrementalError {
    /// The phases differ in stiffness and the kinematics cannot carry that.
    #[error(
        "kinematics `{kinematics}` cannot carry phases of different stiffness (kinematics that can: spring-network, rbsm); give every phase the same E, or use one of those"
    )]
    Phases {
        /// Its id.
        kinematics: &'static str,
    },
    /// The per-CP materials do not match the body.
    #[error(
        "the phases give {given} CPs and {given_cells} cells, the body has {cps} CPs and {cells} cells"
    )]
    PhaseCount {
        /// CPs in the materials.
        given: usize,
        /// Cells in the materials.
        given_cells: usize,
        /// CPs of the kinematics.
        cps: usize,
        /// Cells of the tessellation.
        cells: usize,
    },
    /// The kinematics cannot carry a contact law.
    #[error("kinematics `{kinematics}` cannot carry a damage law (kinematics that can: {known})")]
    CannotCrack {
        /// Its id.
        kinematics: &'static str,
        /// The ids of the kinematics that can.
        known: String,
    },
    /// A CP would snap back, or the law is invalid.
    #[error(transparent)]
    Material(#[from] MaterialError),
    /// The linear solver failed.
    #[error(transparent)]
    Solver(#[from] SolverError),
    /// An option is out of range.
    #[error("incremental option `{name}` = {} is invalid: {why}", rbsm_geometry::Num(*.value))]
    Option {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What would be valid.
        why: &'static str,
    },
    /// The indirect control does not see the load: $\mathbf c^T\hat{\mathbf q} = 0$, or no CP can
    /// dissipate more.
    #[error(
        "step {step}: the controlled quantity does not change with the load factor (derivative {value:e}): for a combination of DOFs choose ones that the load opens; under dissipation control, no CP can damage further"
    )]
    Uncontrollable {
        /// The step.
        step: usize,
        /// $\mathbf c^T\hat{\mathbf q}$.
        value: f64,
    },
    /// Halving did not make a step converge (or balance) above the floor.
    #[error("step {step} did not converge with a step of {size:e} (floor {min_step:e}): {reason}")]
    StepTooSmall {
        /// The step.
        step: usize,
        /// The last step size tried.
        size: f64,
        /// The floor.
        min_step: f64,
        /// Why the last try failed.
        reason: String,
    },
    /// A sequentially linear event whose energy balance $W = U + D$ fails, the releases
    /// $\Delta D$ and the snaps in $D$ each computed from its own definition: the unit-load
    /// solutions are not in equilibrium or an event's released energy is wrong
    /// ([`crate::sequential`], "Energy balance"; not the saw-tooth's fineness, which the snap
    /// measures).
    #[error(
        "event {step}: energy balance error {error:.3e} of W above {tol:e} (W = {work:e}, U = {stored:e}, D = {dissipated:e}, releases and snaps): the unit-load solutions are not in equilibrium or an event's released energy is wrong"
    )]
    EnergyBalance {
        /// The event.
        step: usize,
        /// $(W - U - D)/W$.
        error: f64,
        /// The tolerance.
        tol: f64,
        /// $W$ (N·mm).
        work: f64,
        /// $U$ (N·mm).
        stored: f64,
        /// $D$ (N·mm).
        dissipated: f64,
    },
    /// A sequentially linear event whose released energy $\Delta D$, computed from the
    /// jumping CP's blocks (the changes the factor update takes), differs from the drop of the
    /// stored energy $\tfrac12\mathbf q^T(\mathbf K(\omega_{\rm old}) - \mathbf K(\omega_{\rm new}))\mathbf q$
    /// evaluated by the kinematics' internal force: the blocks and the internal force disagree
    /// ([`crate::sequential`], "Energy balance").
    #[error(
        "event {step}: CP {cp} releases {blocks:e} N·mm by its blocks but {independent:e} by the internal force (difference {:.3e} of the scale {scale:e}, above {tol:e}): the kinematics' damage blocks and internal force disagree",
        (blocks - independent).abs() / scale
    )]
    ReleasedEnergy {
        /// The event (the record at whose state the CP jumps).
        step: usize,
        /// The CP (an index into the contact points).
        cp: usize,
        /// $\Delta D$ from the blocks (N·mm).
        blocks: f64,
        /// $\Delta D$ from the internal force (N·mm).
        independent: f64,
        /// What the difference is relative to: the larger of the sums of the moduli of the two
        /// evaluations' terms (N·mm; [`crate::sequential::RELEASE_TOL`]).
        scale: f64,
        /// The tolerance ([`crate::sequential::RELEASE_TOL`]).
        tol: f64,
    },
    /// The observer asked to stop (e.g. an output file could not be written).
    #[error("stopped by the observer: {0}")]
    Observer(String),
    /// A constant load ([`crate::sequential::ConstantLoad`]) that does not fit the reference
    /// conditions or the options, naming the DOF and value.
    #[error("constant load: {what}")]
    ConstantLoad {
        /// What is wrong.
        what: String,
    },
}

/// What grows monotonically from step to step.
#[derive(Debug, Clone, PartialEq)]
pub enum Control {
    /// The load factor $\lambda$ (displacement control for prescribed displacements).
    LoadFactor,
    /// $\tau = \sum_k c_k q_{d_k}$ (indirect control; e.g. `[(u_j, 1), (u_i, -1)]`).
    Combination(Vec<(DofId, f64)>),
    /// The dissipated energy (N·mm), as measured by the energy released in a step,
    /// $\tfrac12(\mathbf F_{n-1}\cdot\mathbf q_n - \mathbf F_n\cdot\mathbf q_{n-1})$ (Gutiérrez 2004: for a
    /// secant damage model, the external work minus the change of the stored energy
    /// $\tfrac12\mathbf F\cdot\mathbf q$ by the trapezoid rule). It grows monotonically through
    /// every snap-back and snap-through. The first step goes to the elastic limit (the load
    /// factor at which the first CP reaches $e_0$, from the elastic solution), the next ones
    /// step the load factor until the structure softens ([`crate::arclength`]).
    Dissipation,
}

impl Control {
    /// `"load_factor"`, `"combination"` or `"dissipation"`.
    pub fn name(&self) -> &'static str {
        match self {
            Control::LoadFactor => "load_factor",
            Control::Combination(_) => "combination",
            Control::Dissipation => "dissipation",
        }
    }
}

/// How the equilibrium of a step is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Iteration {
    /// Newton–Raphson with the consistent tangent
    /// ([`rbsm_kinematics::Cracking::tangent_block_values_into`]) and the control as a bordering
    /// equation (LU): quadratic convergence, a few iterations per step.
    Newton,
    /// Secant iterations (solve with $\mathbf K_s(\omega)$, update the damage, repeat), with
    /// Anderson acceleration: robust but linear; near a crack tip that is about to snap back
    /// the convergence ratio tends to 1 and steps cost tens to hundreds of factorizations.
    Secant,
}

/// How Newton's tangent systems are solved where the secant matrix is symmetric.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TangentSolve {
    /// A sparse LU factorization of the assembled tangent.
    Lu,
    /// GMRES on the assembled tangent, right-preconditioned by an $\mathbf L\mathbf D\mathbf L^T$
    /// factorization (no pivoting, on the Cholesky structure and ordering of the secant matrix)
    /// of the tangent's symmetric part $\tfrac12(\mathbf K_t + \mathbf K_t^T)$. The tangent is
    /// the symmetric secant matrix plus one rank-one term per loading CP, nearly symmetric in
    /// opening (mode I): GMRES then converges in a few iterations, and the factorization costs
    /// about what a Cholesky factorization costs, a fraction of a sparse LU. Where the
    /// factorization meets a zero pivot or GMRES does not reach [`GMRES_TOL`], that iteration
    /// falls back to the LU.
    #[default]
    SymmetricPart,
}

/// Relative residual $\|\mathbf b - \mathbf K_t\mathbf x\|/\|\mathbf b\|$ at which a GMRES
/// tangent solve stops ([`TangentSolve::SymmetricPart`]).
pub const GMRES_TOL: f64 = 1e-10;
/// GMRES restart length and iteration budget of one tangent solve.
const GMRES_RESTART: usize = 40;
const GMRES_MAX: usize = 80;

/// The options of an incremental run.
#[derive(Debug, Clone, PartialEq)]
pub struct IncrementalOptions {
    /// The controlled quantity.
    pub control: Control,
    /// The step of the controlled quantity ($\Delta\lambda$, or $\Delta\tau$ in mm).
    pub step: f64,
    /// The smallest step tried after halvings (default `step / 1024`).
    pub min_step: f64,
    /// The largest step: after two steps in a row that converge in at most 6 iterations the
    /// step grows by 1.5, up to this (default `step`: no growth beyond the nominal step).
    pub max_step: f64,
    /// Stop when the controlled quantity reaches this value.
    pub final_value: Option<f64>,
    /// Stop after the peak once the load falls below this fraction of its peak.
    pub stop_load_fraction: Option<f64>,
    /// At most this many converged steps.
    pub max_steps: usize,
    /// Iterations per step before halving (default 200; the secant fallback gets as many). On
    /// the notched strip at s = 4 mm, 60 left `spring-network` stuck before the peak and 200
    /// traced the whole curve.
    pub max_iterations: usize,
    /// Relative residual tolerance (default $10^{-6}$).
    pub residual_tol: f64,
    /// Largest damage change at convergence (default $10^{-6}$).
    pub damage_tol: f64,
    /// Energy balance tolerance after the peak, relative to $W$ (default $10^{-2}$).
    pub energy_tol: f64,
    /// Energy balance tolerance up to the peak (default $10^{-3}$).
    pub energy_tol_pre_peak: f64,
    /// Relative accuracy of a step's dissipation integral: substeps are doubled (up to 4096,
    /// with Richardson extrapolation of the trapezoid rule) until two estimates differ by at
    /// most this fraction (default $10^{-4}$).
    pub dissipation_tol: f64,
    /// Newton (default) or secant iterations.
    pub iteration: Iteration,
    /// The depth of the Anderson acceleration of the secant iterations (default 5; 0 for plain
    /// fixed-point iterations).
    pub acceleration: usize,
    /// The load reported per step: $P = \sum_k w_k F^{\rm int}_{d_k}$ (the reaction on the
    /// loaded DOFs).
    pub load: Vec<(DofId, f64)>,
    /// The displacement reported per step: $\delta = \sum_k w_k q_{d_k}$.
    pub displacement: Vec<(DofId, f64)>,
    /// The fill-reducing ordering of the symmetric factorizations.
    pub ordering: FillOrdering,
    /// How Newton's tangent systems are solved (default [`TangentSolve::SymmetricPart`]).
    pub tangent_solve: TangentSolve,
    /// Whether Newton starts a step from the last step's increment, scaled to the new step
    /// (a secant predictor), instead of from the last converged state (default `false`; see
    /// `hold`).
    pub predictor: bool,
    /// Whether a CP that flips between loading and unloading three times within a step is held
    /// in its state, in the residual and the tangent alike, until Newton has converged and the
    /// law is checked; otherwise it only enters the tangent with its secant stiffness (default
    /// `false`: an experiment, see the module docs; with the predictor it took 38–48 % of the
    /// factorizations off the s = 4 mm notched-strip curves and none off the s = 2 mm one).
    pub hold: bool,
    /// Whether each step starts Newton from an IMPL-EX predictor (Oliver, Huespe & Cante 2008):
    /// the damage extrapolated linearly in the control from the last two converged steps,
    /// $\omega^{\rm ex} = \omega_n + r(\omega_n - \omega_{n-1})$ ($r$ the ratio of this step to the
    /// last, clamped to $[\omega_n, \omega_{\max}]$), one secant solve
    /// $\mathbf K_s(\omega^{\rm ex})\hat{\mathbf q} = \hat{\mathbf f}$ scaled to the step's
    /// control; Newton then iterates with the law from there, and where that attempt fails the
    /// step is retried from the last converged state as usual (default `false`; measured in
    /// the cracking chapter's *The incremental solver*).
    pub implex: bool,
    /// Whether a step that Newton fails (out of iterations, or diverged) is retried under *local
    /// control* before the secant fallback: the equivalent strain of the CP that flipped most often
    /// between loading and unloading (the CP that snaps back) is the step's control, raised by
    /// [`LOCAL_STRAIN_STEPS`] of its $e_0$ in turn, the load factor free, so that the rest of the
    /// structure may unload wholesale while that CP softens. Only under [`Control::Dissipation`]
    /// past the elastic limit, whose control (the released energy) stays monotonic through such a
    /// step (default `false`).
    pub local_control: bool,
    /// Called after every iteration and every converged step (none by default;
    /// [`crate::progress`]).
    pub progress: ProgressHook,
    /// The per-CP materials of a multi-phase body ([`rbsm_material::PhaseTable::cp_materials`];
    /// default none: one material, the run's damage law at every CP).
    pub phases: Option<Arc<CpMaterials>>,
}

impl IncrementalOptions {
    /// Defaults for a control and its step: `min_step = step/1024`, no final value, stop at
    /// 1 % of the peak load, 10 000 steps, 200 iterations, tolerances of the module docs.
    pub fn new(control: Control, step: f64) -> Self {
        Self {
            control,
            step,
            min_step: step / 1024.0,
            max_step: step,
            final_value: None,
            stop_load_fraction: Some(0.01),
            max_steps: 10_000,
            max_iterations: 200,
            residual_tol: 1e-6,
            damage_tol: 1e-6,
            energy_tol: 1e-2,
            energy_tol_pre_peak: 1e-3,
            dissipation_tol: 1e-4,
            iteration: Iteration::Newton,
            acceleration: 5,
            load: Vec::new(),
            displacement: Vec::new(),
            ordering: FillOrdering::default(),
            tangent_solve: TangentSolve::default(),
            predictor: false,
            hold: false,
            implex: false,
            local_control: false,
            progress: ProgressHook::default(),
            phases: None,
        }
    }

    fn validate(&self) -> Result<(), IncrementalError> {
        positive("step", self.step)?;
        positive("min_step", self.min_step)?;
        positive("max_step", self.max_step)?;
        positive("residual_tol", self.residual_tol)?;
        positive("damage_tol", self.damage_tol)?;
        positive("energy_tol", self.energy_tol)?;
        positive("energy_tol_pre_peak", self.energy_tol_pre_peak)?;
        positive("dissipation_tol", self.dissipation_tol)?;
        if self.min_step > self.step {
            return Err(IncrementalError::Option {
                name: "min_step",
                value: self.min_step,
                why: "it must not exceed the step",
            });
        }
        if let Some(v) = self.final_value
            && !(v.is_finite() && v > 0.0)
        {
            return Err(IncrementalError::Option {
                name: "final_value",
                value: v,
                why: "it must be finite and > 0",
            });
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
        if self.max_steps == 0 || self.max_iterations == 0 {
            return Err(IncrementalError::Option {
                name: if self.max_steps == 0 {
                    "max_steps"
                } else {
                    "max_iterations"
                },
                value: 0.0,
                why: "it must be at least 1",
            });
        }
        if let Control::Combination(terms) = &self.control
            && terms.is_empty()
        {
            return Err(IncrementalError::Option {
                name: "control",
                value: 0.0,
                why: "an indirect control needs at least one DOF",
            });
        }
        Ok(())
    }
}

/// One converged step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRecord {
    /// Step number, from 1.
    pub step: usize,
    /// The load factor $\lambda$.
    pub load_factor: f64,
    /// The controlled quantity ($\lambda$ or $\tau$).
    pub control: f64,
    /// The load $P$ ([`IncrementalOptions::load`]) (N).
    pub load: f64,
    /// The displacement $\delta$ ([`IncrementalOptions::displacement`]) (mm).
    pub displacement: f64,
    /// External work $W$ (N·mm).
    pub work: f64,
    /// Stored energy $U$ (N·mm).
    pub elastic_energy: f64,
    /// Dissipated energy $D$ (N·mm).
    pub dissipated: f64,
    /// Work of the non-symmetric part of the secant stiffness $N$ (N·mm; 0 if symmetric).
    pub nonconservative: f64,
    /// Of $D$, the energy released by the relaxations that follow sequentially linear events
    /// ([`crate::sequential`]; 0 for the incremental solver) (N·mm).
    pub snap_loss: f64,
    /// $(W - U - D - N)/W$ (0 while $W = 0$).
    pub balance_error: f64,
    /// CPs with $\omega > 0$.
    pub n_damaged: usize,
    /// CPs with $\omega > 0.5$.
    pub n_cracked: usize,
    /// Secant iterations of the step.
    pub iterations: usize,
    /// Numeric factorizations of the step.
    pub factorizations: usize,
    /// Whether the load is below its peak so far.
    pub post_peak: bool,
    /// The factor $\mu$ of the constant load at this state
    /// ([`crate::sequential::ConstantLoad`]): 1 once it is fully applied, below 1 at an event
    /// where a CP reaches its strength under part of it; 0 without one.
    pub constant_factor: f64,
}

/// The state after a converged step, for observers.
#[derive(Debug, Clone)]
pub struct StepState<'a> {
    /// The DOF vector.
    pub q: &'a [f64],
    /// The internal force (reactions at the prescribed DOFs).
    pub f_int: &'a [f64],
    /// The CP histories.
    pub history: &'a [CpHistory],
    /// The CPs.
    pub contact_points: &'a [ContactPoint],
    /// The dissipated energy per CP so far (N·mm).
    pub dissipated_per_cp: &'a [f64],
}

/// The result of an incremental run.
#[derive(Debug, Clone)]
pub struct IncrementalResult {
    /// One record per converged step (step 0, the unloaded state, excluded).
    pub steps: Vec<StepRecord>,
    /// The final DOF vector.
    pub q: Vec<f64>,
    /// The final internal force.
    pub f_int: Vec<f64>,
    /// The final CP histories.
    pub history: Vec<CpHistory>,
    /// The dissipated energy per CP (N·mm).
    pub dissipated_per_cp: Vec<f64>,
    /// The CPs.
    pub contact_points: Vec<ContactPoint>,
    /// Why the run stopped: `final_value`, `load_fraction` or `max_steps`.
    pub stop_reason: &'static str,
    /// Seconds per phase: `setup`, `assemble`, `factorize`, `solve`, `law`, `energy`; with
    /// [`IncrementalOptions::implex`] and [`IncrementalOptions::local_control`] also `implex`
    /// and `local control`, the seconds spent in those retries (within the others).
    pub timings: Vec<(&'static str, f64)>,
    /// Number of CPs whose release rate was negative while their damage grew (the RBSM's
    /// volumetric term where cells contract).
    pub negative_release_cps: usize,
    /// Numeric factorizations in all (secant and tangent matrices, failed attempts included).
    pub factorizations: usize,
    /// What the GMRES tangent solves did ([`TangentSolve::SymmetricPart`]; zeros otherwise).
    pub gmres: GmresCounts,
}

/// The GMRES tangent solves of a run ([`TangentSolve::SymmetricPart`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GmresCounts {
    /// Solves (two per Newton iteration with a loading CP).
    pub solves: usize,
    /// Iterations (matrix–vector products) in all.
    pub iterations: usize,
    /// Newton iterations that fell back to the LU (a zero pivot, or GMRES short of its
    /// tolerance).
    pub fallbacks: usize,
}

impl IncrementalResult {
    /// The peak load $\max P$ (N).
    pub fn peak_load(&self) -> f64 {
        self.steps.iter().fold(0.0f64, |m, s| m.max(s.load))
    }

    /// The CP states of the final step.
    pub fn cp_states<K: Kinematics + ?Sized>(
        &self,
        kin: &K,
        tess: &Tessellation,
        law: &ElasticLaw,
    ) -> Vec<CpState> {
        final_cp_states(kin, tess, law, &self.contact_points, &self.history, &self.q)
    }
}

/// The damaged CP states for histories `history` and displacements `q`.
///
/// # Panics
/// If the kinematics cannot crack.
pub fn final_cp_states<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    law: &ElasticLaw,
    cps: &[ContactPoint],
    history: &[CpHistory],
    q: &[f64],
) -> Vec<CpState> {
    final_cp_states_with_phases(kin, tess, law, cps, history, q, None)
}

/// [`final_cp_states`] on a multi-phase body (`phases`: its per-CP materials).
///
/// # Panics
/// If the kinematics cannot crack, or `phases` does not have one factor per CP.
pub fn final_cp_states_with_phases<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    law: &ElasticLaw,
    cps: &[ContactPoint],
    history: &[CpHistory],
    q: &[f64],
    phases: Option<&CpMaterials>,
) -> Vec<CpState> {
    let crack = kin.cracking().expect("a kinematics that carries laws");
    let omega: Vec<f64> = history.iter().map(|h| h.omega).collect();
    let mut out = vec![CpState::default(); cps.len()];
    let damage = with_phases(Damage::new(cps, &omega), phases);
    crack.secant_cp_states_into(tess, law, &damage, q, &mut out);
    out
}

/// The kinematics' contact-law interface, or [`IncrementalError::CannotCrack`].
pub(crate) fn cracking_of<K: Kinematics + ?Sized>(
    kin: &K,
) -> Result<&dyn Cracking, IncrementalError> {
    kin.cracking().ok_or_else(|| IncrementalError::CannotCrack {
        kinematics: kin.id(),
        known: cracking_kinematics(),
    })
}

/// `Ok` unless the phases differ in stiffness and the kinematics cannot carry that
/// ([`Cracking::supports_phases`]).
pub(crate) fn check_phases<K: Kinematics + ?Sized>(
    kin: &K,
    crack: &dyn Cracking,
    phases: Option<&CpMaterials>,
) -> Result<(), IncrementalError> {
    match phases {
        Some(m) if !m.uniform_stiffness() && !crack.supports_phases() => {
            Err(IncrementalError::Phases {
                kinematics: kin.id(),
            })
        }
        _ => Ok(()),
    }
}

/// `damage` with the stiffness factors of a multi-phase body, if any.
pub(crate) fn with_phases<'a>(damage: Damage<'a>, phases: Option<&'a CpMaterials>) -> Damage<'a> {
    match phases {
        None => damage,
        Some(m) => damage.with_phases(&m.stiffness, &m.cell_stiffness),
    }
}

/// `Ok` if `value` is finite and > 0, else [`IncrementalError::Option`] naming it.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<(), IncrementalError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(IncrementalError::Option {
            name,
            value,
            why: "it must be finite and > 0",
        })
    }
}

/// The ids of the registered kinematics that carry laws, comma-separated.
pub fn cracking_kinematics() -> String {
    rbsm_kinematics::registry()
        .iter()
        .filter(|e| {
            e.build(&Default::default())
                .is_ok_and(|k| k.cracking().is_some())
        })
        .map(|e| e.id)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The CP data the law needs: lengths and the normal modulus, and on a multi-phase body each
/// CP's law and stiffness factor.
pub(crate) struct LawSite<'a> {
    law: &'a DamageLaw,
    e_n: f64,
    pub(crate) phases: Option<&'a CpMaterials>,
    pub(crate) lengths: Vec<f64>,
    /// Whether each CP carries the law ([`Cracking::carries_damage`]).
    pub(crate) active: Vec<bool>,
}

impl<'a> LawSite<'a> {
    /// The lengths, the normal modulus and the CPs that carry the law (those that can, less
    /// `elastic`); every such CP checked for snap-back.
    pub(crate) fn new(
        crack: &dyn Cracking,
        tess: &Tessellation,
        law: &ElasticLaw,
        damage_law: &'a DamageLaw,
        cps: &[ContactPoint],
        elastic: &[usize],
        phases: Option<&'a CpMaterials>,
    ) -> Result<Self, IncrementalError> {
        if let Some(m) = phases
            && (m.stiffness.len() != cps.len() || m.cell_stiffness.len() != tess.cell_count())
        {
            return Err(IncrementalError::PhaseCount {
                given: m.stiffness.len(),
                given_cells: m.cell_stiffness.len(),
                cps: cps.len(),
                cells: tess.cell_count(),
            });
        }
        let mut site = LawSite {
            law: damage_law,
            phases,
            e_n: crack.normal_modulus(law),
            lengths: crack.law_lengths(tess, cps),
            active: cps.iter().map(|cp| crack.carries_damage(cp)).collect(),
        };
        for &k in elastic {
            match site.active.get_mut(k) {
                Some(a) => *a = false,
                None => {
                    return Err(IncrementalError::Option {
                        name: "elastic_cps",
                        value: k as f64,
                        why: "a CP index beyond the kinematics' contact points",
                    });
                }
            }
        }
        for (k, &l) in site.lengths.iter().enumerate() {
            if site.active[k] {
                site.law(k).check_length(k, l, site.e_n(k))?;
            }
        }
        Ok(site)
    }

    /// The damage law of CP `k`.
    #[inline]
    pub(crate) fn law(&self, k: usize) -> &DamageLaw {
        match self.phases {
            None => self.law,
            Some(m) => m.law(k),
        }
    }

    /// The normal modulus $E_N$ of CP `k` (times its stiffness factor on a multi-phase body).
    #[inline]
    pub(crate) fn e_n(&self, k: usize) -> f64 {
        match self.phases {
            None => self.e_n,
            Some(m) => m.stiffness[k] * self.e_n,
        }
    }

    /// The damage field `omega` over `cps`, with the stiffness factors of a multi-phase body.
    pub(crate) fn damage<'b>(&'b self, cps: &'b [ContactPoint], omega: &'b [f64]) -> Damage<'b> {
        with_phases(Damage::new(cps, omega), self.phases)
    }

    /// The law's trial history at a CP, and its damage rate (elastic CPs: unchanged, 0).
    fn trial_with_rate(
        &self,
        k: usize,
        committed: CpHistory,
        e: [f64; 2],
    ) -> (CpHistory, [f64; 2]) {
        if !self.active[k] {
            return (committed, [0.0, 0.0]);
        }
        self.law(k)
            .trial_with_rate(self.e_n(k), self.lengths[k], committed, e[0], e[1])
    }

    /// A CP held loading (see [`Mode::Load`]): the law's loading branch, continued below the
    /// committed $\kappa_{n-1}$ by its tangent, $\omega = \omega_{n-1} + \omega'(\kappa_{n-1})
    /// (\varepsilon_{eq} - \kappa_{n-1})$ (negative below $e_0$ on a CP that has not yet damaged), so that the held state is smooth
    /// across $\kappa_{n-1}$.
    fn held_loading(&self, k: usize, committed: CpHistory, e: [f64; 2]) -> (CpHistory, [f64; 2]) {
        if !self.active[k] {
            return (committed, [0.0, 0.0]);
        }
        let law = self.law(k);
        let (e_n, l) = (self.e_n(k), self.lengths[k]);
        let eq = law.equivalent_strain(e_n, e[0], e[1]);
        let kc = committed.kappa.max(law.e0(e_n));
        if eq >= kc {
            return law.trial_with_rate(e_n, l, committed, e[0], e[1]);
        }
        let rate = law.damage_rate(e_n, l, kc);
        let omega = committed.omega + rate * (eq - kc);
        let g = law.equivalent_strain_gradient(e_n, e[0], e[1]);
        (CpHistory { omega, ..committed }, [rate * g[0], rate * g[1]])
    }

    /// The equivalent strain of CP `k` at the law strains `e`, and its gradient.
    fn equivalent_strain(&self, k: usize, e: [f64; 2]) -> (f64, [f64; 2]) {
        let law = self.law(k);
        let e_n = self.e_n(k);
        (
            law.equivalent_strain(e_n, e[0], e[1]),
            law.equivalent_strain_gradient(e_n, e[0], e[1]),
        )
    }

    /// The equivalent strain a step under local control sets CP `k` to: `fraction` of its
    /// $e_0$ above $\max(\kappa_{n-1}, e_0)$.
    fn local_target(&self, k: usize, committed: CpHistory, fraction: f64) -> f64 {
        let e0 = self.law(k).e0(self.e_n(k));
        committed.kappa.max(e0) + fraction * e0
    }

    fn trial(&self, k: usize, committed: CpHistory, e: [f64; 2]) -> CpHistory {
        if !self.active[k] {
            return committed;
        }
        self.law(k)
            .trial(self.e_n(k), self.lengths[k], committed, e[0], e[1])
    }
}

impl LawSite<'_> {
    fn trial_into(&self, committed: &[CpHistory], strains: &[[f64; 2]], out: &mut [CpHistory]) {
        out.par_iter_mut()
            .enumerate()
            .for_each(|(k, h)| *h = self.trial(k, committed[k], strains[k]));
    }
}

/// The linear algebra of the iterations: one pattern and symbolic factorization, and the numeric
/// factor of the last secant matrix $\mathbf K_s(\omega)$ with its unit-load solution
/// $\hat{\mathbf q}$, reused while no CP's damage changes.
pub(crate) struct SecantSolver<'a> {
    crack: &'a dyn Cracking,
    tess: &'a Tessellation,
    law: &'a ElasticLaw,
    bcs: &'a BoundaryConditions,
    cps: &'a [ContactPoint],
    /// The per-CP materials of a multi-phase body.
    phases: Option<&'a CpMaterials>,
    /// The secant matrix's solver: the assembled stiffness (Cholesky where the secant matrix is
    /// symmetric), or the RBSM's augmented form ($\mathbf L\mathbf D\mathbf L^T$).
    secant: Secant,
    /// The tangent's LU solver where the secant matrix is symmetric (Cholesky); `None` where
    /// the secant matrix's own LU solver takes the tangent too.
    tangent: Option<LinearSolver>,
    /// The damage of the kept secant factor, the factor and $\hat{\mathbf q}$.
    cache: Option<(Vec<f64>, rbsm_solver::FactorValues, Vec<f64>)>,
    /// For [`TangentSolve::SymmetricPart`]: each lower-triangle entry of the secant pattern,
    /// its positions $(i, j)$ and $(j, i)$ in the tangent's full pattern (empty otherwise).
    symmetric_part: Vec<(u32, u32)>,
    /// The kept factor's solution in its free numbering.
    kept_free: Vec<f64>,
    pub(crate) factorizations: usize,
    /// GMRES tangent solves, their iterations, and the iterations that fell back to the LU.
    gmres_solves: usize,
    gmres_iterations: usize,
    gmres_fallbacks: usize,
    t_assemble: f64,
    t_factorize: f64,
    t_solve: f64,
}

/// The form of the secant matrix a [`SecantSolver`] factorizes.
pub(crate) enum Secant {
    /// The assembled secant stiffness $\mathbf K_s(\omega)$.
    Assembled(LinearSolver),
    /// The quasi-definite augmented form ([`rbsm_solver::augmented`]): the springs'
    /// $\mathbf K_s(\omega)$, the cells' volumetric vectors $\mathbf g_I(\omega)$ and
    /// $-\boldsymbol\Lambda^{-1}$, one pressure per cell after the DOFs.
    Augmented(AugmentedSolver),
}

impl<'a> SecantSolver<'a> {
    /// The assembled form's solver (the incremental solver's iterations run on it alone).
    ///
    /// # Panics
    /// On the augmented form, which only the sequentially linear analysis builds.
    fn linear(&self) -> &LinearSolver {
        match &self.secant {
            Secant::Assembled(l) => l,
            Secant::Augmented(_) => unreachable!("the incremental solver runs the assembled form"),
        }
    }

    /// The form of the secant matrix.
    pub(crate) fn form(&self) -> SolverForm {
        match self.secant {
            Secant::Assembled(_) => SolverForm::Assembled,
            Secant::Augmented(_) => SolverForm::Augmented,
        }
    }

    /// The pattern of the factorized matrix (the augmented one has the DOFs first, then the
    /// multipliers).
    fn pattern(&self) -> &rbsm_solver::Pattern {
        match &self.secant {
            Secant::Assembled(l) => l.pattern(),
            Secant::Augmented(a) => a.pattern(),
        }
    }

    /// The free index of a factor unknown: a DOF, or (augmented form) the multiplier of
    /// kinematics block `block` (`None`: the block has none).
    pub(crate) fn multiplier_free_index(&self, block: usize) -> Option<u32> {
        match &self.secant {
            Secant::Assembled(_) => None,
            Secant::Augmented(a) => a
                .multiplier_of(block)
                .map(|m| a.pattern().free_index[m.index()]),
        }
    }

    /// The augmented form's row of the multiplier of outer-product block `block` under
    /// `damage`: $\tilde c$ returned, $\tilde{\mathbf g}$ over the block's DOFs in `g` (resized),
    /// `None` if the block is not rank one. The block $c\,\mathbf g\mathbf g^T$
    /// ([`Cracking::rank_one_block`]) enters as $\tilde{\mathbf g} = \sqrt{c\,k_0}\,\mathbf g$ and
    /// $\tilde c = 1/k_0$, $k_0 = 2\mu t$ (the multiplier $\tilde\pi = \pi/\sqrt{c\,k_0}$): the
    /// same $\tilde c\,\tilde{\mathbf g}\tilde{\mathbf g}^T$, with the multipliers' diagonal
    /// $-k_0$ and their rows of the springs' order instead of $-1/(\lambda V)$ and
    /// $\mathbf g$ (some $10^{-5}$ and $10^{-1}$ of the springs' stiffness on the strip): the
    /// $\mathbf L\mathbf D\mathbf L^T$ without pivoting keeps its accuracy.
    pub(crate) fn multiplier_row(
        &self,
        damage: &Damage<'_>,
        block: usize,
        g: &mut Vec<f64>,
    ) -> Option<f64> {
        let c = self
            .crack
            .rank_one_block(self.tess, self.law, damage, block, g)?;
        let k0 = 2.0 * self.law.mu() * self.law.thickness();
        let s = (c * k0).sqrt();
        for v in g.iter_mut() {
            *v *= s;
        }
        Some(1.0 / k0)
    }

    /// The kept factor's solution $\hat{\mathbf q}$ in its free numbering (after the free DOFs,
    /// on the augmented form, each cell's pressure $\pi_I$), refined like
    /// [`SecantSolver::unit_solution`]'s.
    pub(crate) fn kept_free_solution(&self) -> &[f64] {
        &self.kept_free
    }

    /// Seconds per phase of a run, with the phases this solver does not time.
    pub(crate) fn timings(&self, setup: f64, law: f64, energy: f64) -> Vec<(&'static str, f64)> {
        vec![
            ("setup", setup),
            ("assemble", self.t_assemble),
            ("factorize", self.t_factorize),
            ("solve", self.t_solve),
            ("law", law),
            ("energy", energy),
        ]
    }

    /// The secant matrix's solver `linear` alone (no tangent), nothing factorized yet.
    pub(crate) fn new(
        crack: &'a dyn Cracking,
        tess: &'a Tessellation,
        law: &'a ElasticLaw,
        bcs: &'a BoundaryConditions,
        cps: &'a [ContactPoint],
        linear: LinearSolver,
    ) -> Self {
        Self::with_secant(crack, tess, law, bcs, cps, Secant::Assembled(linear))
    }

    /// The secant matrix's solver in either form, nothing factorized yet.
    pub(crate) fn with_secant(
        crack: &'a dyn Cracking,
        tess: &'a Tessellation,
        law: &'a ElasticLaw,
        bcs: &'a BoundaryConditions,
        cps: &'a [ContactPoint],
        secant: Secant,
    ) -> Self {
        SecantSolver {
            crack,
            tess,
            law,
            bcs,
            cps,
            phases: None,
            secant,
            tangent: None,
            cache: None,
            symmetric_part: Vec::new(),
            kept_free: Vec::new(),
            factorizations: 0,
            gmres_solves: 0,
            gmres_iterations: 0,
            gmres_fallbacks: 0,
            t_assemble: 0.0,
            t_factorize: 0.0,
            t_solve: 0.0,
        }
    }

    /// The same solver on a multi-phase body.
    pub(crate) fn with_phases(self, phases: Option<&'a CpMaterials>) -> Self {
        Self { phases, ..self }
    }

    fn scatter(&self, q: &mut [f64], x: &[f64]) {
        scatter(self.free_index(), q, x);
    }

    /// Assembles (secant blocks, or tangent blocks where `rates` has a loading CP) and
    /// factorizes; returns the factor and the system.
    fn factor(
        &mut self,
        omega: &[f64],
        tangent: Option<(&[[f64; 2]], &[f64])>,
    ) -> Result<(rbsm_solver::FactorValues, AssembledSystem), SolverError> {
        let system = self.assemble(omega, tangent)?;
        let numeric = self.factorize(&system, tangent.is_some())?;
        Ok((numeric, system))
    }

    /// Factorizes an assembled secant matrix, or tangent (`tangent`) in the tangent's pattern.
    fn factorize(
        &mut self,
        system: &AssembledSystem,
        tangent: bool,
    ) -> Result<rbsm_solver::FactorValues, SolverError> {
        let t = std::time::Instant::now();
        let numeric = match (&self.tangent, tangent, &self.secant) {
            (Some(lu), true, _) => lu.factorize(system)?.into_values(),
            (_, _, Secant::Assembled(l)) => l.factorize(system)?.into_values(),
            (_, _, Secant::Augmented(a)) => a.factorize(system)?.into_values(),
        };
        self.t_factorize += t.elapsed().as_secs_f64();
        self.factorizations += 1;
        Ok(numeric)
    }

    /// Assembles the secant matrix (`tangent = None`) in the secant solver's pattern, or the
    /// tangent in the tangent solver's.
    fn assemble(
        &mut self,
        omega: &[f64],
        tangent: Option<(&[[f64; 2]], &[f64])>,
    ) -> Result<AssembledSystem, SolverError> {
        let t = std::time::Instant::now();
        let damage = with_phases(Damage::new(self.cps, omega), self.phases);
        let (crack, tess, law) = (self.crack, self.tess, self.law);
        let system: AssembledSystem = match (tangent, &self.secant) {
            (None, Secant::Assembled(linear)) => linear.assemble_with(
                |b, k| crack.secant_block_values_into(tess, law, &damage, b, k),
                self.bcs,
            )?,
            (None, Secant::Augmented(aug)) => aug.assemble_with(
                |b, k| crack.secant_block_values_into(tess, law, &damage, b, k),
                |b, g| {
                    let mut v = Vec::with_capacity(g.len());
                    let c = self.multiplier_row(&damage, b, &mut v);
                    g.copy_from_slice(&v);
                    c.unwrap_or(0.0)
                },
                self.bcs,
            )?,
            (Some((rates, u)), _) => {
                let solver = self.tangent.as_ref().unwrap_or(self.linear());
                solver.assemble_with(
                    |b, k| crack.tangent_block_values_into(tess, law, &damage, rates, u, b, k),
                    self.bcs,
                )?
            }
        };
        self.t_assemble += t.elapsed().as_secs_f64();
        Ok(system)
    }

    /// $\hat{\mathbf q}$ for the damage `omega`, refactorizing only if it changed.
    pub(crate) fn unit_solution(&mut self, omega: &[f64]) -> Result<&[f64], SolverError> {
        if self.cache.as_ref().is_some_and(|c| c.0 == omega) {
            return Ok(&self.cache.as_ref().expect("checked").2);
        }
        let (numeric, system) = self.factor(omega, None)?;
        let t = std::time::Instant::now();
        let AssembledSystem {
            rhs, q_prescribed, ..
        } = system;
        let mut x = rhs.clone();
        let mut numeric = Some(numeric);
        self.solve_with(&mut numeric, &mut x, 1);
        let mut q = q_prescribed;
        self.scatter(&mut q, &x);
        // Fixed-precision iterative refinement with the kinematics' own internal force: where
        // cracks have nearly separated a part of the body (CP stiffness ~10⁻⁹ of the intact one)
        // the condition number reaches ~10¹⁰, and one or two corrections bring the backward
        // error back to round-off.
        let forces = self.bcs.forces();
        let rhs_norm = rhs.iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut f = vec![0.0; q.len()];
        let damage = with_phases(Damage::new(self.cps, omega), self.phases);
        // The residual of the free DOFs' rows; on the augmented form the multipliers' rows
        // get 0: the correction then solves the assembled stiffness's rows exactly (π
        // eliminated).
        let mut r = vec![0.0; x.len()];
        for _ in 0..2 {
            self.crack
                .secant_internal_force_into(self.tess, self.law, &damage, &q, &mut f);
            r.fill(0.0);
            for (d, &i) in self.free_index().iter().enumerate() {
                if i != u32::MAX {
                    r[i as usize] = forces[d] - f[d];
                }
            }
            let r_norm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !r_norm.is_finite() || r_norm <= 1e-14 * rhs_norm {
                break;
            }
            self.solve_with(&mut numeric, &mut r, 1);
            for (xi, ri) in x.iter_mut().zip(&r) {
                *xi += ri;
            }
            self.scatter(&mut q, &x);
        }
        let numeric = numeric.expect("a factor");
        if q.iter().any(|v| !v.is_finite()) {
            return Err(SolverError::Singular {
                free_dofs: self.free_count(),
                detail: "the secant solve gave non-finite displacements".into(),
            });
        }
        self.t_solve += t.elapsed().as_secs_f64();
        self.kept_free = x;
        self.cache = Some((omega.to_vec(), numeric, q));
        Ok(&self.cache.as_ref().expect("just set").2)
    }

    /// Solves `columns` right-hand sides (free DOFs, one after the other) in place with the
    /// factor of the last [`SecantSolver::unit_solution`].
    ///
    /// # Panics
    /// If no factor is kept.
    pub(crate) fn solve_kept(&mut self, rhs: &mut [f64], columns: usize) {
        let t = std::time::Instant::now();
        let (omega, numeric, q) = self.cache.take().expect("a kept factor");
        let mut numeric = Some(numeric);
        self.solve_with(&mut numeric, rhs, columns);
        self.cache = Some((omega, numeric.expect("a factor"), q));
        self.t_solve += t.elapsed().as_secs_f64();
    }

    /// Solves `columns` right-hand sides in place with the secant factor `numeric` (taken and
    /// put back), in either form.
    fn solve_with(
        &self,
        numeric: &mut Option<rbsm_solver::FactorValues>,
        rhs: &mut [f64],
        columns: usize,
    ) {
        let values = numeric.take().expect("a factor");
        *numeric = Some(match &self.secant {
            Secant::Assembled(l) => {
                let factor = rbsm_solver::NumericFactor::from_values(l, values);
                factor.solve_columns_in_place(rhs, columns);
                factor.into_values()
            }
            Secant::Augmented(a) => {
                let factor = a
                    .factor_from_values(values)
                    .expect("the augmented solver's own factor");
                factor.solve_columns_in_place(rhs, columns);
                factor.into_values()
            }
        });
    }

    /// Runs `f` on the factor of the last [`SecantSolver::unit_solution`], the time counted
    /// as solving.
    ///
    /// # Panics
    /// If no factor is kept.
    pub(crate) fn with_kept<R>(
        &mut self,
        f: impl FnOnce(&rbsm_solver::NumericFactor<'_>) -> R,
    ) -> R {
        let t = std::time::Instant::now();
        let (omega, numeric, q) = self.cache.take().expect("a kept factor");
        let factor = rbsm_solver::NumericFactor::from_values(self.linear(), numeric);
        let r = f(&factor);
        self.cache = Some((omega, factor.into_values(), q));
        self.t_solve += t.elapsed().as_secs_f64();
        r
    }

    /// The sparse forward solves of the kept factor, if it offers them (an
    /// $\mathbf L\mathbf L^T$, supernodal or simplicial; [`rbsm_solver::selected`]).
    pub(crate) fn sparse_forward_kept(&mut self) -> Option<rbsm_solver::selected::SparseForward> {
        if let Secant::Augmented(_) = self.secant {
            // An LDLᵀ: no forward halves (their dot products would need D's signs).
            return None;
        }
        self.with_kept(rbsm_solver::selected::SparseForward::new)
    }

    /// The forward half $\mathbf L^{-1}\mathbf P\mathbf b$ of a sparse `b` with the kept factor.
    pub(crate) fn forward_kept(
        &mut self,
        tree: &mut rbsm_solver::selected::SparseForward,
        b: &[(u32, f64)],
    ) -> rbsm_solver::selected::Forward {
        self.with_kept(|f| tree.forward(f, b))
    }

    /// The backward half $\mathbf P^T\mathbf L^{-T}\mathbf y$ with the kept factor.
    pub(crate) fn backward_kept(
        &mut self,
        tree: &rbsm_solver::selected::SparseForward,
        y: &[f64],
    ) -> Vec<f64> {
        self.with_kept(|f| tree.backward(f, y))
    }

    /// The free index of every DOF (`u32::MAX` where prescribed), in the factor's numbering
    /// (on the augmented form the multipliers follow: [`SecantSolver::multiplier_free_index`]).
    pub(crate) fn free_index(&self) -> &[u32] {
        let n = self.bcs.prescribed().len();
        &self.pattern().free_index[..n]
    }

    /// Seconds spent so far assembling, factorizing and solving.
    pub(crate) fn solver_seconds(&self) -> f64 {
        self.t_assemble + self.t_factorize + self.t_solve
    }

    /// The factor's free unknowns: the free DOFs, and on the augmented form the multipliers.
    pub(crate) fn free_count(&self) -> usize {
        self.pattern().n_free
    }

    /// $\mathbf F^{\rm int} = \mathbf K_s(\omega)\mathbf q$, overwriting `f`.
    pub(crate) fn internal_force_into(&self, damage: &Damage<'_>, q: &[f64], f: &mut [f64]) {
        self.crack
            .secant_internal_force_into(self.tess, self.law, damage, q, f);
    }

    /// $\sum_d w_d(\mathbf K_t\mathbf v)_d$ over all DOFs (prescribed ones included), block by
    /// block in order; blocks without a weighted DOF are skipped.
    fn weighted_tangent_product(
        &self,
        omega: &[f64],
        rates: &[[f64; 2]],
        u: &[f64],
        v: &[f64],
        w: &[f64],
    ) -> f64 {
        let damage = with_phases(Damage::new(self.cps, omega), self.phases);
        let (ptr, dofs) = (
            self.linear().pattern().block_ptr(),
            self.linear().pattern().block_dofs(),
        );
        let mut k = Vec::new();
        let mut total = 0.0;
        for b in 0..ptr.len() - 1 {
            let d = &dofs[ptr[b] as usize..ptr[b + 1] as usize];
            if d.iter().all(|&x| w[x as usize] == 0.0) {
                continue;
            }
            let m = d.len();
            k.clear();
            k.resize(m * m, 0.0);
            self.crack
                .tangent_block_values_into(self.tess, self.law, &damage, rates, u, b, &mut k);
            for (r, &dr) in d.iter().enumerate() {
                let wr = w[dr as usize];
                if wr != 0.0 {
                    total += wr
                        * d.iter()
                            .enumerate()
                            .map(|(c, &dc)| k[r * m + c] * v[dc as usize])
                            .sum::<f64>();
                }
            }
        }
        total
    }

    /// The two tangent solves ($-\mathbf R$ and the load's right-hand side) by GMRES on the
    /// assembled tangent `system` (full pattern), preconditioned by the LDLᵀ of its symmetric
    /// part; `None` where the factorization or GMRES fails (the caller falls back to the LU).
    fn symmetric_part_solutions(
        &mut self,
        system: &AssembledSystem,
        minus_residual: &[f64],
    ) -> Option<[Vec<f64>; 2]> {
        let t = std::time::Instant::now();
        let values: Vec<f64> = self
            .symmetric_part
            .iter()
            .map(|&(a, b)| 0.5 * (system.values[a as usize] + system.values[b as usize]))
            .collect();
        let linear = match &self.secant {
            Secant::Assembled(l) => l,
            Secant::Augmented(_) => return None,
        };
        let factor = linear.factorize_ldlt(&values);
        self.t_factorize += t.elapsed().as_secs_f64();
        self.factorizations += 1;
        let factor = factor.ok()?;
        let t = std::time::Instant::now();
        let lu = self.tangent.as_ref().expect("the tangent's pattern");
        let a = crate::krylov::Csc {
            col_ptr: &lu.pattern().col_ptr,
            row_idx: &lu.pattern().row_idx,
            values: &system.values,
        };
        let mut out: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        let mut ok = true;
        for (slot, b) in out.iter_mut().zip([minus_residual, &system.rhs]) {
            let mut x = b.to_vec();
            factor.solve_in_place(&mut x);
            let outcome = crate::krylov::gmres(
                |v, o| a.apply(v, o),
                |z| factor.solve_in_place(z),
                b,
                &mut x,
                GMRES_RESTART,
                GMRES_MAX,
                GMRES_TOL,
            );
            self.gmres_solves += 1;
            self.gmres_iterations += outcome.iterations;
            if !(outcome.converged && x.iter().all(|v| v.is_finite())) {
                ok = false;
                break;
            }
            *slot = x;
        }
        self.t_solve += t.elapsed().as_secs_f64();
        ok.then_some(out)
    }

    /// One Newton correction at `u`: $\delta\mathbf q_R = -\mathbf K_t^{-1}\mathbf R$ and
    /// $\delta\mathbf q_F = \mathbf K_t^{-1}(\hat{\mathbf F}_f - \mathbf K_{t,fp}\hat{\mathbf q}_p)$ over all
    /// DOFs (0 and $\hat{\mathbf q}_p$ at the prescribed ones). Without a loading CP the tangent is
    /// the secant matrix, and the kept factor is used.
    fn newton_solutions(
        &mut self,
        omega: &[f64],
        rates: &[[f64; 2]],
        u: &[f64],
        minus_residual: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>), SolverError> {
        let loading = rates.iter().any(|r| r[0] != 0.0 || r[1] != 0.0);
        // Solves with a kept factor of `solver`, scattered over all DOFs onto `base`.
        let solve = |solver: &LinearSolver,
                     numeric: rbsm_solver::FactorValues,
                     rhs: &[f64],
                     base: Vec<f64>| {
            let factor = rbsm_solver::NumericFactor::from_values(solver, numeric);
            let mut x = rhs.to_vec();
            factor.solve_in_place(&mut x);
            let mut dq = base;
            scatter(&solver.pattern().free_index, &mut dq, &x);
            (dq, factor.into_values())
        };
        if !loading {
            self.unit_solution(omega)?;
            let t = std::time::Instant::now();
            let (key, numeric, q_hat) = self.cache.take().expect("just computed");
            let (dq_r, numeric) = solve(self.linear(), numeric, minus_residual, vec![0.0; u.len()]);
            self.t_solve += t.elapsed().as_secs_f64();
            let out = (dq_r, q_hat.clone());
            self.cache = Some((key, numeric, q_hat));
            return Ok(out);
        }
        let system = self.assemble(omega, Some((rates, u)))?;
        if !self.symmetric_part.is_empty() {
            if let Some(solutions) = self.symmetric_part_solutions(&system, minus_residual) {
                let mut dq_r = vec![0.0; u.len()];
                self.scatter(&mut dq_r, &solutions[0]);
                let mut dq_f = system.q_prescribed;
                self.scatter(&mut dq_f, &solutions[1]);
                return Ok((dq_r, dq_f));
            }
            // The same assembled tangent, by LU.
            self.gmres_fallbacks += 1;
        }
        let numeric = self.factorize(&system, true)?;
        let t = std::time::Instant::now();
        let lu = self.tangent.as_ref().unwrap_or(self.linear());
        let (dq_r, numeric) = solve(lu, numeric, minus_residual, vec![0.0; u.len()]);
        let (dq_f, _) = solve(lu, numeric, &system.rhs, system.q_prescribed.clone());
        self.t_solve += t.elapsed().as_secs_f64();
        if dq_r.iter().chain(&dq_f).any(|v| !v.is_finite()) {
            return Err(SolverError::Singular {
                free_dofs: self.free_count(),
                detail: "the tangent solve gave non-finite displacements".into(),
            });
        }
        Ok((dq_r, dq_f))
    }
}

/// What the equilibrium check needs.
struct Equilibrium<'a> {
    crack: &'a dyn Cracking,
    tess: &'a Tessellation,
    law: &'a ElasticLaw,
    bcs: &'a BoundaryConditions,
    cps: &'a [ContactPoint],
    phases: Option<&'a CpMaterials>,
    prescribed: Vec<bool>,
    residual_tol: f64,
}

/// The internal force at `(q, ω)` into `f_int`, the external force (applied forces at the
/// free DOFs, reactions at the prescribed ones) and the relative residual, measured against
/// $\|\mathbf F^{\rm ext}\|$ floored at a tenth of `f_ext_peak`: near full separation the load
/// vanishes, and with it any attainable relative residual (the cracked CPs keep a stiffness of
/// ~10⁻⁹ of the intact ones).
fn equilibrium(
    eq: &Equilibrium<'_>,
    omega: &[f64],
    q: &[f64],
    lambda: f64,
    f_ext_peak: f64,
    f_int: &mut [f64],
) -> (Vec<f64>, f64) {
    eq.crack.secant_internal_force_into(
        eq.tess,
        eq.law,
        &with_phases(Damage::new(eq.cps, omega), eq.phases),
        q,
        f_int,
    );
    let n = q.len();
    let (mut r2, mut f2) = (0.0, 0.0);
    let mut f_ext = vec![0.0; n];
    for d in 0..n {
        if eq.prescribed[d] {
            f_ext[d] = f_int[d];
        } else {
            f_ext[d] = lambda * eq.bcs.forces()[d];
            let r = f_int[d] - f_ext[d];
            r2 += r * r;
        }
        f2 += f_ext[d] * f_ext[d];
    }
    let f_ref = f2.sqrt().max(0.1 * f_ext_peak);
    let residual = if f_ref > 0.0 {
        r2.sqrt() / f_ref
    } else {
        r2.sqrt()
    };
    (f_ext, residual)
}

/// Newton iterations of one step from the converged state `last` to the control value
/// `target` (see [`Iteration::Newton`]).
#[allow(clippy::too_many_arguments)]
fn newton_iterations(
    eq: &Equilibrium<'_>,
    solver: &mut SecantSolver<'_>,
    site: &LawSite<'_>,
    options: &IncrementalOptions,
    last: &Converged,
    control: StepControl<'_>,
    predicted: Option<(&[f64], f64)>,
    hold: bool,
    f_ext_peak: f64,
    step: usize,
    tick: &dyn Fn(usize),
    snapping: &mut Option<usize>,
) -> Result<Result<(Converged, usize), NewtonFailure>, IncrementalError> {
    let n = last.q.len();
    // The weights of the dissipation constraint's reaction term: q_{n−1} at the prescribed DOFs.
    let q_prescribed: Vec<f64> = (0..n)
        .map(|d| if eq.prescribed[d] { last.q[d] } else { 0.0 })
        .collect();
    let ncp = eq.cps.len();
    let mut q = last.q.clone();
    let mut lambda = last.lambda;
    if let Some((dq, dl)) = predicted {
        for (v, d) in q.iter_mut().zip(dq) {
            *v += d;
        }
        lambda += dl;
    }
    let mut prev: Vec<f64> = last.history.iter().map(|h| h.omega).collect();
    let mut strains = vec![[0.0; 2]; ncp];
    let mut f_int = vec![0.0; n];
    let mut last_reason = String::new();
    let mut was_loading = vec![false; ncp];
    let mut flips = vec![0u8; ncp];
    let mut mode = vec![Mode::Free; ncp];
    let mut switches = vec![0u8; ncp];
    let mut first_cycler: Option<usize> = None;
    let mut errors = Vec::new();
    // An attempt with held CPs converges quadratically or not at all: it is given up early
    // for one without them.
    let max_iterations = if hold {
        options.max_iterations.min(HELD_ITERATIONS)
    } else {
        options.max_iterations
    };
    for it in 1..=max_iterations {
        tick(it);
        eq.crack
            .law_strains_into(eq.tess, eq.law, eq.cps, &q, &mut strains);
        // A CP whose loading state flips back and forth between iterations (loading, then
        // unloading elastically, then loading again) makes Newton cycle: after its third flip
        // its state is held (`Mode`) in the residual and the tangent alike, so that the
        // iterations solve a smooth problem and converge quadratically. Where they have
        // converged, each held CP is checked against the law; one the law contradicts by more
        // than `damage_tol` is held in the other state, and a CP contradicted in both is given
        // up (the attempt fails). The accepted state is always evaluated with the law itself.
        let (trial, rates): (Vec<CpHistory>, Vec<[f64; 2]>) = (0..ncp)
            .into_par_iter()
            .map(|k| match mode[k] {
                Mode::Free => site.trial_with_rate(k, last.history[k], strains[k]),
                Mode::Unload => (last.history[k], [0.0, 0.0]),
                Mode::Load => site.held_loading(k, last.history[k], strains[k]),
                Mode::Frozen => (site.trial(k, last.history[k], strains[k]), [0.0, 0.0]),
            })
            .unzip();
        let mut rates = rates;
        for (k, r) in rates.iter_mut().enumerate() {
            let loading = r[0] != 0.0 || r[1] != 0.0;
            if mode[k] == Mode::Free {
                if it > 1 && loading != was_loading[k] {
                    flips[k] = flips[k].saturating_add(1);
                }
                if flips[k] >= 3 {
                    first_cycler.get_or_insert(k);
                    mode[k] = match (hold, loading) {
                        (false, _) => Mode::Frozen,
                        (true, true) => Mode::Load,
                        (true, false) => Mode::Unload,
                    };
                    if mode[k] == Mode::Frozen {
                        // Out of the tangent from this iteration on.
                        *r = [0.0, 0.0];
                    }
                }
            }
            was_loading[k] = loading;
        }
        let omega: Vec<f64> = trial.iter().map(|h| h.omega).collect();
        let change = omega
            .iter()
            .zip(&prev)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let (f_ext, residual) = equilibrium(eq, &omega, &q, lambda, f_ext_peak, &mut f_int);
        let (control_error, measured) = match control {
            StepControl::Lambda(t) => ((lambda - t).abs() / t.abs().max(f64::MIN_POSITIVE), t),
            StepControl::Combination(terms, t) => {
                let c = combination(terms, &q);
                ((c - t).abs() / t.abs().max(f64::MIN_POSITIVE), c)
            }
            StepControl::Dissipation(t) => {
                let r = released(last, &q, &f_ext);
                ((r - t).abs() / t.abs().max(f64::MIN_POSITIVE), r)
            }
            StepControl::Strain(k, t) => {
                let (e, _) = site.equivalent_strain(k, strains[k]);
                ((e - t).abs() / t.abs().max(f64::MIN_POSITIVE), e)
            }
        };
        // The CP that first flipped three times, or else the one that flipped most often (the
        // first of them): the one a step under local control takes as its control where this
        // attempt fails.
        let most = flips.iter().copied().max().unwrap_or(0);
        *snapping = first_cycler
            .or_else(|| (most > 0).then(|| flips.iter().position(|&f| f == most).unwrap_or(0)));
        if !residual.is_finite() {
            return Ok(Err(NewtonFailure::Diverged(format!(
                "non-finite residual after {it} iterations"
            ))));
        }
        let converged = it > 1
            && residual <= eq.residual_tol
            && change <= options.damage_tol
            && control_error <= 1e-9;
        if converged && mode.iter().any(|m| matches!(m, Mode::Load | Mode::Unload)) {
            // Check the held CPs against the law.
            let mut consistent = true;
            for k in 0..ncp {
                if matches!(mode[k], Mode::Free | Mode::Frozen) {
                    continue;
                }
                let law = site.trial(k, last.history[k], strains[k]);
                if (law.omega - trial[k].omega).abs() > options.damage_tol {
                    consistent = false;
                    switches[k] += 1;
                    mode[k] = match mode[k] {
                        _ if switches[k] > 3 => Mode::Frozen,
                        Mode::Load => Mode::Unload,
                        _ => Mode::Load,
                    };
                }
            }
            if consistent {
                // Release them: the next evaluation is the law's, at the same state.
                mode.fill(Mode::Free);
                flips.fill(0);
            }
            // A new problem: the divergence watch starts again.
            errors.clear();
            prev = omega;
            continue;
        } else if converged {
            return Ok(Ok((
                Converged {
                    q,
                    f_int,
                    f_ext,
                    history: trial,
                    lambda,
                    control: measured,
                },
                it,
            )));
        }
        last_reason = format!(
            "relative residual {residual:.3e}, damage change {change:.3e} after {it} iterations"
        );
        // The first iterate is the last converged state (residual ~0): the watch starts at
        // the second.
        if it > 1 && diverged(&mut errors, residual.max(change)) {
            return Ok(Err(NewtonFailure::Diverged(format!(
                "Newton diverged: {last_reason}"
            ))));
        }
        prev = omega;
        let minus_r: Vec<f64> = (0..n)
            .filter(|&d| !eq.prescribed[d])
            .map(|d| f_ext[d] - f_int[d])
            .collect();
        let (dq_r, dq_f) = match solver.newton_solutions(&prev, &rates, &q, &minus_r) {
            Ok(v) => v,
            Err(e) => {
                return Ok(Err(NewtonFailure::Unconverged(format!(
                    "{e} after {it} iterations"
                ))));
            }
        };
        let d_lambda = match control {
            StepControl::Lambda(t) => t - lambda,
            StepControl::Combination(terms, t) => {
                let cf = combination(terms, &dq_f);
                let scale = dq_f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                if cf.is_nan() || cf.abs() <= 1e-12 * scale {
                    return Err(IncrementalError::Uncontrollable { step, value: cf });
                }
                (t - combination(terms, &q) - combination(terms, &dq_r)) / cf
            }
            StepControl::Dissipation(t) => {
                // g = ½(F_{n−1}·q − F·q_{n−1}) − t with F = [λ F̂_f; F_int,p(q)]:
                // δg = A(δq) + B δλ, A(v) = ½(F_{n−1}·v − (K_t v)_p·q_{n−1,p}),
                // B = −½ F̂_f·q_{n−1,f}.
                let g = released(last, &q, &f_ext) - t;
                let a = |v: &[f64]| {
                    0.5 * ((0..n).map(|d| last.f_ext[d] * v[d]).sum::<f64>()
                        - solver.weighted_tangent_product(&prev, &rates, &q, v, &q_prescribed))
                };
                let b = -0.5
                    * (0..n)
                        .filter(|&d| !eq.prescribed[d])
                        .map(|d| eq.bcs.forces()[d] * last.q[d])
                        .sum::<f64>();
                let denom = a(&dq_f) + b;
                if denom.is_nan() || denom == 0.0 {
                    return Err(IncrementalError::Uncontrollable { step, value: denom });
                }
                -(g + a(&dq_r)) / denom
            }
            StepControl::Strain(k, t) => {
                // ε_eq(e_k(q + δq_R + δλ δq_F)) = t, linearized: the CP strains are linear in q.
                let (e, grad) = site.equivalent_strain(k, strains[k]);
                let mut at = vec![[0.0; 2]; ncp];
                let mut along = |v: &[f64]| {
                    eq.crack
                        .law_strains_into(eq.tess, eq.law, eq.cps, v, &mut at);
                    grad[0] * at[k][0] + grad[1] * at[k][1]
                };
                let (gr, gf) = (along(&dq_r), along(&dq_f));
                if !gf.is_finite() || gf == 0.0 {
                    return Ok(Err(NewtonFailure::Unconverged(format!(
                        "the load does not strain the controlled CP {k} (slope {gf:e}) after {it} iterations"
                    ))));
                }
                (t - e - gr) / gf
            }
        };
        // With held CPs, a Newton map that has fallen into a cycle (its error no better than
        // two iterations ago, typically a 2-cycle across a held CP's change of branch) takes
        // half a step.
        let e = &errors;
        let relax = if hold && e.len() >= 3 && e[e.len() - 1] >= 0.9 * e[e.len() - 3] {
            0.5
        } else {
            1.0
        };
        for d in 0..n {
            q[d] += relax * (dq_r[d] + d_lambda * dq_f[d]);
        }
        lambda += relax * d_lambda;
    }
    Ok(Err(NewtonFailure::Unconverged(last_reason)))
}

/// The iterations of a Newton attempt with held CPs (on the notched strip at s = 4 mm those
/// that converged took at most 60, most of them under 10).
const HELD_ITERATIONS: usize = 100;

/// The iterations of the secant fallback of a step Newton failed, with `hold` (on the notched
/// strip it rescued a step in well under a hundred iterations or not at all); without it, 200.
const SECANT_FALLBACK_ITERATIONS: usize = 60;

/// Why Newton gave a step up.
#[derive(Debug)]
enum NewtonFailure {
    /// It left the basin of convergence ([`diverged`]): with `hold`, the step is halved at
    /// once while it is above an eighth of the nominal step (on the notched strip at s = 4 mm
    /// such attempts came near the peak, from a predictor that overshoots, and the secant
    /// fallback never rescued them; without `hold` the same rule took the curve from 1 008
    /// factorizations to 4 551).
    Diverged(String),
    /// It ran out of iterations, or a tangent solve failed: the secant fallback follows.
    Unconverged(String),
}

impl NewtonFailure {
    fn reason(self) -> String {
        match self {
            NewtonFailure::Diverged(r) | NewtonFailure::Unconverged(r) => r,
        }
    }
}

/// The state a CP is held in during Newton iterations (see [`newton_iterations`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// The law's own: loading where the equivalent strain exceeds $\kappa_{n-1}$.
    Free,
    /// Unloading: the committed history, the secant stiffness.
    Unload,
    /// Loading, even below $\kappa_{n-1}$ ([`LawSite::held_loading`]).
    Load,
    /// Contradicted by the law in both held states: the law's own state in the residual, the
    /// secant stiffness in the tangent (the iterations converge linearly to where the CP sits
    /// on the boundary between its branches, if they do).
    Frozen,
}

/// Whether Newton has left the basin of convergence, from the errors (the larger of the
/// relative residual and the damage change) of its iterations so far: the latest 100 times the
/// best, or still above 10 after three iterations. Such an attempt only costs factorizations
/// (on the notched strip at s = 4 mm the first dissipative step spent 30 s in 200 of them);
/// it is given up for the secant iterations and a halved step. A slow attempt is not given up:
/// Newton cycling between a CP's loading and unloading branches just above the tolerance for
/// tens of iterations usually converges once the cycling CPs enter the tangent with their
/// secant stiffness; giving such attempts up after 20 iterations made the s = 4 mm strip stop
/// at step 31 (`spring-network`) and 40 (`rbsm`), halving down to the floor.
fn diverged(errors: &mut Vec<f64>, error: f64) -> bool {
    errors.push(error);
    let best = errors.iter().copied().fold(f64::INFINITY, f64::min);
    (error > 100.0 * best && error > 1e-3) || (errors.len() >= 3 && best > 10.0)
}

/// Anderson acceleration (type II, Walker & Ni 2011) of the fixed-point map $\omega \mapsto G(\omega)$
/// of the secant iterations ($G$: solve with $\mathbf K_s(\omega)$, set $\lambda$, evaluate the law).
///
/// Plain iterations converge linearly with the ratio $|\sigma'|/K$ of a softening CP's slope to
/// the stiffness of what surrounds it, which tends to 1 as a crack tip approaches a snap-back:
/// hundreds of iterations, each a factorization. Anderson mixing of the last `depth` iterates
/// takes the least-squares combination of their residuals $G(\omega) - \omega$; the result is
/// clamped to $[\omega_{n-1}, \omega_{\max}]$ (damage never decreases, never reaches 1). The
/// converged state is still a fixed point of the plain map: acceleration changes how it is
/// found, not what is accepted.
struct Anderson {
    depth: usize,
    /// Past iterates $x_k$ and map values $G(x_k)$.
    xs: Vec<Vec<f64>>,
    gs: Vec<Vec<f64>>,
}

impl Anderson {
    fn new(depth: usize) -> Self {
        Self {
            depth,
            xs: Vec::new(),
            gs: Vec::new(),
        }
    }

    /// The next iterate from $x_k$ and $G(x_k)$.
    fn next(&mut self, x: &[f64], g: &[f64], committed: &[CpHistory]) -> Vec<f64> {
        if self.depth == 0 {
            return g.to_vec();
        }
        self.xs.push(x.to_vec());
        self.gs.push(g.to_vec());
        if self.xs.len() > self.depth + 1 {
            self.xs.remove(0);
            self.gs.remove(0);
        }
        let k = self.xs.len();
        if k < 2 {
            return g.to_vec();
        }
        // Only the CPs that move enter the least squares.
        let n = x.len();
        let f = |j: usize, i: usize| self.gs[j][i] - self.xs[j][i];
        let idx: Vec<usize> = (0..n).filter(|&i| (0..k).any(|j| f(j, i) != 0.0)).collect();
        let m = k - 1;
        // ΔF_j = f_{j+1} − f_j; minimise |f_last − ΔF γ| by the normal equations.
        let df: Vec<Vec<f64>> = (0..m)
            .map(|j| idx.iter().map(|&i| f(j + 1, i) - f(j, i)).collect())
            .collect();
        let fl: Vec<f64> = idx.iter().map(|&i| f(k - 1, i)).collect();
        let mut a = nalgebra::DMatrix::<f64>::zeros(m, m);
        let mut b = nalgebra::DVector::<f64>::zeros(m);
        for r in 0..m {
            for c in 0..m {
                a[(r, c)] = df[r].iter().zip(&df[c]).map(|(p, q)| p * q).sum();
            }
            b[r] = df[r].iter().zip(&fl).map(|(p, q)| p * q).sum();
        }
        let scale = (0..m).map(|r| a[(r, r)]).fold(0.0f64, f64::max);
        for r in 0..m {
            a[(r, r)] += 1e-10 * scale;
        }
        let Some(gamma) = a.clone().cholesky().map(|c| c.solve(&b)) else {
            self.xs.clear();
            self.gs.clear();
            return g.to_vec();
        };
        let mut out = g.to_vec();
        for &i in &idx {
            let mut v = g[i];
            for j in 0..m {
                v -= gamma[j] * (self.gs[j + 1][i] - self.gs[j][i]);
            }
            out[i] = v.clamp(
                committed[i].omega,
                rbsm_material::damage::OMEGA_MAX_EXPONENTIAL,
            );
        }
        out
    }
}

/// The constraint of one step.
#[derive(Debug, Clone, Copy)]
enum StepControl<'a> {
    /// $\lambda$ = the value.
    Lambda(f64),
    /// $\mathbf c^T\mathbf q$ = the value.
    Combination(&'a [(DofId, f64)], f64),
    /// $\tfrac12(\mathbf F_{n-1}\cdot\mathbf q - \mathbf F(\mathbf q, \lambda)\cdot\mathbf q_{n-1})$ = the value.
    Dissipation(f64),
    /// Local control ([`IncrementalOptions::local_control`]): the equivalent strain of CP `.0`
    /// = the value.
    Strain(usize, f64),
}

/// The raises of the snapping CP's equivalent strain tried in turn by a step under local
/// control ([`IncrementalOptions::local_control`]), as fractions of its $e_0$, above
/// $\max(\kappa_{n-1}, e_0)$.
pub const LOCAL_STRAIN_STEPS: [f64; 3] = [0.1, 0.03, 0.01];

/// The IMPL-EX damage of a step (Oliver, Huespe & Cante 2008): $\omega_n + r(\omega_n -
/// \omega_{n-1})$, $r$ the ratio of this step's increment of the control to the last step's
/// (`base`: $\omega_{n-1}$ and the last step's increments of $\lambda$ and of the control),
/// clamped to $[\omega_n, \omega_{\max}]$; $\omega_n$ where there is no last step to extrapolate
/// from.
fn implex_damage(
    last: &Converged,
    base: Option<&(Vec<f64>, f64, f64)>,
    control: StepControl<'_>,
) -> Vec<f64> {
    let omega = last.history.iter().map(|h| h.omega);
    let Some((before, dl, dc)) = base else {
        return omega.collect();
    };
    let r = match control {
        StepControl::Lambda(t) if *dl > 0.0 => (t - last.lambda) / dl,
        StepControl::Dissipation(t) if *dc > 0.0 => t / dc,
        StepControl::Combination(_, t) if *dc > 0.0 => (t - last.control) / dc,
        _ => 0.0,
    };
    omega
        .zip(before)
        .map(|(w, b)| {
            let top = rbsm_material::damage::OMEGA_MAX.max(w);
            (w + r.max(0.0) * (w - b)).clamp(w, top)
        })
        .collect()
}

/// The load factor $\lambda$ at which the secant solution $\lambda\hat{\mathbf q}$ under the
/// damage `omega` meets the step's control (all four controls are linear in $\lambda$ at fixed
/// damage, the equivalent strain along the ray of the CP's strains).
#[allow(clippy::too_many_arguments)]
fn secant_load_factor(
    eq: &Equilibrium<'_>,
    site: &LawSite<'_>,
    control: StepControl<'_>,
    last: &Converged,
    omega: &[f64],
    q_hat: &[f64],
    f_int: &mut [f64],
    step: usize,
) -> Result<f64, IncrementalError> {
    let uncontrollable = |value: f64| IncrementalError::Uncontrollable { step, value };
    match control {
        StepControl::Lambda(t) => Ok(t),
        StepControl::Combination(terms, t) => {
            let c = combination(terms, q_hat);
            let scale = q_hat.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if c.is_nan() || c.abs() <= 1e-12 * scale {
                return Err(uncontrollable(c));
            }
            Ok(t / c)
        }
        StepControl::Dissipation(t) => {
            // Linear in λ at fixed damage: F = λ [F̂_f; F_int,p(q̂)].
            let (f_hat, _) = equilibrium(eq, omega, q_hat, 1.0, 0.0, f_int);
            let c = 0.5
                * (0..q_hat.len())
                    .map(|d| last.f_ext[d] * q_hat[d] - f_hat[d] * last.q[d])
                    .sum::<f64>();
            if c.is_nan() || c == 0.0 {
                return Err(uncontrollable(c));
            }
            Ok(t / c)
        }
        StepControl::Strain(k, t) => {
            let mut strains = vec![[0.0; 2]; eq.cps.len()];
            eq.crack
                .law_strains_into(eq.tess, eq.law, eq.cps, q_hat, &mut strains);
            site.law(k)
                .ray_crossing(site.e_n(k), strains[k], t)
                .ok_or(uncontrollable(0.0))
        }
    }
}

/// The energy released from `last` to the state `(q, f_ext)`:
/// $\tfrac12(\mathbf F_{n-1}\cdot\mathbf q - \mathbf F\cdot\mathbf q_{n-1})$.
fn released(last: &Converged, q: &[f64], f_ext: &[f64]) -> f64 {
    0.5 * (0..q.len())
        .map(|d| last.f_ext[d] * q[d] - f_ext[d] * last.q[d])
        .sum::<f64>()
}

/// The progress report at the converged steps `steps`, `iterations` into the next one.
fn standing(
    steps: &[StepRecord],
    peak: f64,
    options: &IncrementalOptions,
    iterations: usize,
) -> Report {
    let (load, load_factor, control, dissipated) = steps.last().map_or((0.0, 0.0, 0.0, 0.0), |r| {
        (r.load, r.load_factor, r.control, r.dissipated)
    });
    Report {
        done: steps.len(),
        events: false,
        iterations,
        load,
        peak_load: peak,
        load_factor,
        control,
        dissipated,
        fraction: fraction_done(
            control,
            options.final_value,
            load,
            peak,
            options.stop_load_fraction,
        ),
    }
}

/// The load factor at which the first CP reaches $e_0$ under the elastic unit solution `q_hat`:
/// per CP, $\varepsilon_{eq}(\lambda\boldsymbol\varepsilon) = e_0$ is the quadratic
/// $\lambda^2(\varepsilon_N^2/A^2 + \varepsilon_T^2/B^2) + 2\lambda\varepsilon_N C/A^2 + C^2/A^2 - 1 = 0$.
fn elastic_limit(site: &LawSite<'_>, strains: &[[f64; 2]]) -> Option<f64> {
    strains
        .iter()
        .enumerate()
        .filter_map(|(k, e)| ray_crossing(site, k, *e, site.law(k).e0(site.e_n(k))))
        .min_by(f64::total_cmp)
}

/// The factor $\lambda > 0$ at which the equivalent strain of the strains $\lambda\,e$ of CP
/// `k` reaches `target` $= t > 0$: the ray's crossing of the level of the CP's law
/// ([`rbsm_material::DamageLaw::ray_crossing`]; `None` for zero strains).
pub(crate) fn ray_crossing(site: &LawSite<'_>, k: usize, e: [f64; 2], target: f64) -> Option<f64> {
    site.law(k).ray_crossing(site.e_n(k), e, target)
}

/// The factor $\lambda \ge 0$ at which the equivalent strain of $\mathbf e_c + \lambda\mathbf e$
/// of CP `k` first reaches `target` $= t$, for a `base` $\mathbf e_c$ inside the level: the
/// line's exit ([`rbsm_material::DamageLaw::line_crossing`]; 0 for a base on or beyond the
/// level, the caller taking those by [`ray_crossing`] of the base; [`ray_crossing`] itself, bit
/// for bit, for a zero base; `None` for zero strains `e`).
pub(crate) fn line_crossing(
    site: &LawSite<'_>,
    k: usize,
    base: [f64; 2],
    e: [f64; 2],
    target: f64,
) -> Option<f64> {
    site.law(k).line_crossing(site.e_n(k), base, e, target)
}

fn combination(terms: &[(DofId, f64)], q: &[f64]) -> f64 {
    terms.iter().map(|&(d, c)| c * q[d.index()]).sum()
}

/// One converged state.
#[derive(Debug, Clone)]
struct Converged {
    q: Vec<f64>,
    f_int: Vec<f64>,
    /// External force (applied forces at free DOFs, reactions at prescribed DOFs).
    f_ext: Vec<f64>,
    history: Vec<CpHistory>,
    lambda: f64,
    control: f64,
}

/// Energies integrated between two converged states along the straight path.
struct PathEnergy {
    dissipated: f64,
    per_cp: Vec<(usize, f64)>,
    nonconservative: f64,
    negative: Vec<usize>,
}

impl PathEnergy {
    fn clone_values(&self) -> PathEnergy {
        PathEnergy {
            dissipated: self.dissipated,
            per_cp: self.per_cp.clone(),
            nonconservative: self.nonconservative,
            negative: self.negative.clone(),
        }
    }

    /// Replaces the estimate with $m$ substeps (`self`, from $2m$) by the Richardson
    /// extrapolation $(4 I_{2m} - I_m)/3$.
    fn richardson(&mut self, coarse: &PathEnergy) {
        let ex = |fine: f64, coarse: f64| fine + (fine - coarse) / 3.0;
        self.dissipated = ex(self.dissipated, coarse.dissipated);
        self.nonconservative = ex(self.nonconservative, coarse.nonconservative);
        for ((_, f), (_, c)) in self.per_cp.iter_mut().zip(&coarse.per_cp) {
            *f = ex(*f, *c);
        }
    }
}

/// $\int\sum r\,d\omega$ (and $N$ when non-symmetric) from `a` to `b` along
/// $\mathbf q(s) = \mathbf q_a + s(\mathbf q_b - \mathbf q_a)$, with `m` substeps.
#[allow(clippy::too_many_arguments)]
fn path_energy_with(
    crack: &dyn Cracking,
    tess: &Tessellation,
    law: &ElasticLaw,
    site: &LawSite<'_>,
    cps: &[ContactPoint],
    a: &Converged,
    b: &Converged,
    active: &[usize],
    strains_a: &[[f64; 2]],
    strains_b: &[[f64; 2]],
    m: usize,
    nonsymmetric: bool,
) -> PathEnergy {
    let n = a.q.len();
    let dq: Vec<f64> = (0..n).map(|d| b.q[d] - a.q[d]).collect();
    let mut omega: Vec<f64> = a.history.iter().map(|h| h.omega).collect();
    // The damage of the active CPs along the path; the others keep theirs.
    let omega_at = |s: f64, omega: &mut Vec<f64>| {
        for &k in active {
            let e = [
                strains_a[k][0] + s * (strains_b[k][0] - strains_a[k][0]),
                strains_a[k][1] + s * (strains_b[k][1] - strains_a[k][1]),
            ];
            omega[k] = site.trial(k, a.history[k], e).omega;
        }
    };
    let q_at = |s: f64| -> Vec<f64> { (0..n).map(|d| a.q[d] + s * dq[d]).collect() };
    let mut r_prev = vec![0.0; cps.len()];
    let mut r_next = vec![0.0; cps.len()];
    let mut om_prev: Vec<f64> = omega.clone();
    crack.release_rates_into(tess, law, &site.damage(cps, &omega), &a.q, &mut r_prev);
    let mut per_cp: Vec<f64> = vec![0.0; active.len()];
    let mut negative = vec![false; active.len()];
    let mut nonconservative = 0.0;
    let mut f1 = vec![0.0; n];
    let mut f2 = vec![0.0; n];
    for k in 1..=m {
        let s = k as f64 / m as f64;
        omega_at(s, &mut omega);
        let q = q_at(s);
        crack.release_rates_into(tess, law, &site.damage(cps, &omega), &q, &mut r_next);
        for (pos, &c) in active.iter().enumerate() {
            let dw = omega[c] - om_prev[c];
            let inc = 0.5 * (r_prev[c] + r_next[c]) * dw;
            per_cp[pos] += inc;
            if dw > 0.0 && (r_prev[c] < 0.0 || r_next[c] < 0.0) {
                negative[pos] = true;
            }
        }
        if nonsymmetric {
            // ½ [F(q, ω)·dq − q·F(dq, ω)] at the substep midpoint.
            let sm = (k as f64 - 0.5) / m as f64;
            let mut om_mid = omega.clone();
            omega_at(sm, &mut om_mid);
            let qm = q_at(sm);
            let damage = site.damage(cps, &om_mid);
            let dqs: Vec<f64> = dq.iter().map(|v| v / m as f64).collect();
            crack.secant_internal_force_into(tess, law, &damage, &qm, &mut f1);
            crack.secant_internal_force_into(tess, law, &damage, &dqs, &mut f2);
            let mut acc = 0.0;
            for d in 0..n {
                acc += f1[d] * dqs[d] - qm[d] * f2[d];
            }
            nonconservative += 0.5 * acc;
        }
        std::mem::swap(&mut r_prev, &mut r_next);
        om_prev.clone_from(&omega);
    }
    PathEnergy {
        dissipated: per_cp.iter().sum(),
        per_cp: active.iter().copied().zip(per_cp).collect(),
        nonconservative,
        negative: active
            .iter()
            .zip(&negative)
            .filter(|(_, n)| **n)
            .map(|(&c, _)| c)
            .collect(),
    }
}

/// Runs an incremental analysis of `kin` on `tess` with the elastic law `law`, the damage law
/// `damage_law` at every CP, and the reference load `bcs`, calling `observer` after every
/// converged step (an `Err` from it stops the run).
///
/// # Errors
/// [`IncrementalError::CannotCrack`], [`IncrementalError::Material`] (a CP that snaps back),
/// [`IncrementalError::Option`], [`IncrementalError::Solver`] (unrestrained model),
/// [`IncrementalError::Uncontrollable`], [`IncrementalError::StepTooSmall`],
/// [`IncrementalError::Observer`].
pub fn run<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    law: &ElasticLaw,
    damage_law: &DamageLaw,
    bcs: &BoundaryConditions,
    options: &IncrementalOptions,
    mut observer: impl FnMut(&StepRecord, &StepState<'_>) -> Result<(), String>,
) -> Result<IncrementalResult, IncrementalError> {
    let t_setup = std::time::Instant::now();
    tess.keep_facet_geometry();
    options.validate()?;
    let crack = cracking_of(kin)?;
    check_phases(kin, crack, options.phases.as_deref())?;
    let cps = kin.contact_points(tess);
    let site = LawSite::new(
        crack,
        tess,
        law,
        damage_law,
        &cps,
        &[],
        options.phases.as_deref(),
    )?;
    let nonsymmetric = crack.secant_symmetry() != rbsm_kinematics::Symmetry::Symmetric;
    // The secant matrix keeps the kinematics' secant symmetry (Cholesky where symmetric).
    // Newton's tangent is non-symmetric for every kinematics: where the secant matrix is
    // symmetric the tangent gets its own LU solver, so that the secant solves (the unit-load
    // solutions, the secant fallback) keep the Cholesky factorization, about ten times cheaper.
    let secant_symmetry = crack.secant_symmetry();
    let mut linear =
        LinearSolver::try_new_with_symmetry(kin, tess, bcs, options.ordering, secant_symmetry)?;
    linear.cache_positions();
    let mut tangent = match (options.iteration, secant_symmetry) {
        (Iteration::Newton, rbsm_kinematics::Symmetry::Symmetric) => {
            Some(LinearSolver::try_new_with_symmetry(
                kin,
                tess,
                bcs,
                options.ordering,
                rbsm_kinematics::Symmetry::NonSymmetric,
            )?)
        }
        _ => None,
    };
    if let Some(t) = tangent.as_mut() {
        t.cache_positions();
    }
    let n = kin.dof_count(tess);
    let prescribed: Vec<bool> = bcs.prescribed().iter().map(Option::is_some).collect();
    let eq = Equilibrium {
        crack,
        tess,
        law,
        bcs,
        cps: &cps,
        phases: options.phases.as_deref(),
        prescribed: prescribed.clone(),
        residual_tol: options.residual_tol,
    };
    let symmetric_part = match (&tangent, options.tangent_solve) {
        (Some(full), TangentSolve::SymmetricPart) => {
            let (lower, full) = (linear.pattern(), full.pattern());
            let at = |i: u32, j: u32| {
                let (a, b) = (
                    full.col_ptr[j as usize] as usize,
                    full.col_ptr[j as usize + 1] as usize,
                );
                let k = full.row_idx[a..b]
                    .binary_search(&i)
                    .expect("the full pattern holds the lower pattern's entries");
                (a + k) as u32
            };
            let mut map = Vec::with_capacity(lower.row_idx.len());
            for j in 0..lower.n_free {
                for &i in &lower.row_idx[lower.col_ptr[j] as usize..lower.col_ptr[j + 1] as usize] {
                    map.push((at(i, j as u32), at(j as u32, i)));
                }
            }
            map
        }
        _ => Vec::new(),
    };
    let mut solver = SecantSolver::new(crack, tess, law, bcs, &cps, linear)
        .with_phases(options.phases.as_deref());
    solver.tangent = tangent;
    solver.symmetric_part = symmetric_part;
    let setup = t_setup.elapsed().as_secs_f64();
    let (mut t_law, mut t_energy) = (0.0, 0.0);
    // The seconds spent in the IMPL-EX and local-control retries of failed steps.
    let (mut t_implex, mut t_local) = (0.0, 0.0);

    let ncp = cps.len();
    let mut last = Converged {
        q: vec![0.0; n],
        f_int: vec![0.0; n],
        f_ext: vec![0.0; n],
        history: vec![CpHistory::default(); ncp],
        lambda: 0.0,
        control: 0.0,
    };
    let mut strains_last = vec![[0.0; 2]; ncp];
    let (mut work, mut dissipated, mut nonconservative) = (0.0, 0.0, 0.0);
    let mut dissipated_per_cp = vec![0.0; ncp];
    let mut negative_release = vec![false; ncp];
    let mut steps: Vec<StepRecord> = Vec::new();
    let mut peak = 0.0f64;
    let mut f_ext_peak = 0.0f64;
    let mut size = options.step;
    let mut good_in_a_row = 0usize;
    let mut increment: Option<(Vec<f64>, f64, f64)> = None;
    // IMPL-EX: the damage before the last converged step, and that step's increments of λ
    // and of the control.
    let mut implex_base: Option<(Vec<f64>, f64, f64)> = None;
    let mut schedule = crate::arclength::Schedule::new();
    let largest_step = options.max_step.max(options.step);
    let stop_reason;

    // Scratch.
    let mut strains = vec![[0.0; 2]; ncp];
    let mut trial = vec![CpHistory::default(); ncp];
    let mut f_int = vec![0.0; n];

    'steps: loop {
        let step = steps.len() + 1;
        if steps.len() >= options.max_steps {
            stop_reason = "max_steps";
            break;
        }
        let mut target = last.control + size;
        if let Some(fv) = options.final_value
            && target > fv
        {
            target = fv;
        }
        let f0 = solver.factorizations;
        let control = match &options.control {
            Control::LoadFactor => StepControl::Lambda(target),
            Control::Combination(terms) => StepControl::Combination(terms, target),
            Control::Dissipation if schedule.phase == Phase::ToLimit => {
                // To the elastic limit first: nothing dissipates before it.
                let zeros = vec![0.0; ncp];
                let q_hat = solver.unit_solution(&zeros)?.to_vec();
                crack.law_strains_into(tess, law, &cps, &q_hat, &mut strains);
                let limit = elastic_limit(&site, &strains)
                    .ok_or(IncrementalError::Uncontrollable { step, value: 0.0 })?;
                StepControl::Lambda(limit)
            }
            Control::Dissipation => match schedule.phase {
                // Past it, by load-factor steps until the structure has softened
                // ([`crate::arclength`]).
                Phase::Onset { d_lambda, .. } => StepControl::Lambda(last.lambda + d_lambda),
                _ => StepControl::Dissipation(target - last.control),
            },
        };
        // The secant predictor: the last step's increment, scaled to this step's size.
        let predicted: Option<(Vec<f64>, f64)> = match (&increment, control) {
            (Some((dq, dl, dc)), StepControl::Dissipation(t) | StepControl::Combination(_, t))
                if options.predictor && *dc > 0.0 =>
            {
                let t = match control {
                    StepControl::Combination(..) => t - last.control,
                    _ => t,
                };
                let r = t / dc;
                Some((dq.iter().map(|v| r * v).collect(), r * dl))
            }
            _ => None,
        };
        // Newton first (if chosen): with the predictor and held CPs (if chosen), then, where
        // that fails, from the last converged state without them. Where both fail — typically
        // cycling between the loading and unloading of a few CPs — the step is retried with
        // secant iterations before it is halved.
        let tick = |it: usize| {
            options
                .progress
                .report(|| standing(&steps, peak, options, it))
        };
        let attempt = |solver: &mut SecantSolver<'_>,
                       start: Option<&(Vec<f64>, f64)>,
                       hold: bool,
                       control: StepControl<'_>,
                       snapping: &mut Option<usize>| {
            newton_iterations(
                &eq,
                solver,
                &site,
                options,
                &last,
                control,
                start.map(|(dq, dl)| (dq.as_slice(), *dl)),
                hold,
                f_ext_peak,
                step,
                &tick,
                snapping,
            )
        };
        let mut snapping = None;
        let newton = match options.iteration {
            Iteration::Newton => {
                let fast = if options.hold || predicted.is_some() {
                    Some(attempt(
                        &mut solver,
                        predicted.as_ref(),
                        options.hold,
                        control,
                        &mut snapping,
                    )?)
                } else {
                    None
                };
                match fast {
                    Some(Ok(done)) => Some(Ok(done)),
                    _ => Some(attempt(&mut solver, None, false, control, &mut snapping)?),
                }
            }
            Iteration::Secant => None,
        };
        // IMPL-EX: where Newton failed from the last state, it starts again from the secant
        // solution under the extrapolated damage.
        let newton = match newton {
            Some(Err(failure @ NewtonFailure::Unconverged(_))) if options.implex => {
                let t = std::time::Instant::now();
                let omega = implex_damage(&last, implex_base.as_ref(), control);
                let q_hat = solver.unit_solution(&omega)?.to_vec();
                let lambda = secant_load_factor(
                    &eq, &site, control, &last, &omega, &q_hat, &mut f_int, step,
                )?;
                let start = (
                    (0..n).map(|d| lambda * q_hat[d] - last.q[d]).collect(),
                    lambda - last.lambda,
                );
                let r = attempt(&mut solver, Some(&start), false, control, &mut None)?;
                t_implex += t.elapsed().as_secs_f64();
                Some(r.map_err(|_| failure))
            }
            newton => newton,
        };
        // Local control: where Newton failed (ran out of iterations or diverged), the CP that
        // snaps controls the step.
        let mut used = control;
        let newton = match (newton, snapping) {
            (
                Some(Err(failure @ (NewtonFailure::Unconverged(_) | NewtonFailure::Diverged(_)))),
                Some(k),
            ) if options.local_control
                && options.control == Control::Dissipation
                && schedule.phase != Phase::ToLimit =>
            {
                let t = std::time::Instant::now();
                let mut out = Err(failure);
                for &fraction in &LOCAL_STRAIN_STEPS {
                    let local =
                        StepControl::Strain(k, site.local_target(k, last.history[k], fraction));
                    if let Ok(done) = attempt(&mut solver, None, false, local, &mut None)? {
                        used = local;
                        out = Ok(done);
                        break;
                    }
                }
                t_local += t.elapsed().as_secs_f64();
                Some(out)
            }
            (newton, _) => newton,
        };
        let outcome = match newton {
            Some(Ok(done)) => Ok(done),
            Some(Err(NewtonFailure::Diverged(reason)))
                if options.hold && size > options.step / 8.0 =>
            {
                Err(format!("Newton: {reason}"))
            }
            other => {
                let newton_reason =
                    other.map(|r| r.err().map(NewtonFailure::reason).unwrap_or_default());
                let secant: Result<(Converged, usize), String> = {
                    // Secant iterations from the last converged damage.
                    let mut omega: Vec<f64> = last.history.iter().map(|h| h.omega).collect();
                    let mut anderson = Anderson::new(options.acceleration);
                    let mut outcome: Result<(Converged, usize), String> = Err(String::new());
                    let secant_iterations = if options.hold {
                        options.max_iterations.min(SECANT_FALLBACK_ITERATIONS)
                    } else {
                        options.max_iterations.max(200)
                    };
                    for it in 1..=secant_iterations {
                        tick(it);
                        let q_hat = solver.unit_solution(&omega)?;
                        let lambda = secant_load_factor(
                            &eq, &site, control, &last, &omega, q_hat, &mut f_int, step,
                        )?;
                        let q_hat = solver.unit_solution(&omega)?;
                        let q: Vec<f64> = q_hat.iter().map(|v| lambda * v).collect();
                        let t = std::time::Instant::now();
                        crack.law_strains_into(tess, law, &cps, &q, &mut strains);
                        site.trial_into(&last.history, &strains, &mut trial);
                        t_law += t.elapsed().as_secs_f64();
                        let change = trial
                            .iter()
                            .zip(&omega)
                            .fold(0.0f64, |m, (h, w)| m.max((h.omega - w).abs()));
                        if change <= options.damage_tol {
                            let om_new: Vec<f64> = trial.iter().map(|h| h.omega).collect();
                            let (f_ext, residual) =
                                equilibrium(&eq, &om_new, &q, lambda, f_ext_peak, &mut f_int);
                            if residual <= options.residual_tol {
                                outcome = Ok((
                                    Converged {
                                        control: match control {
                                            StepControl::Lambda(t) => t,
                                            StepControl::Combination(terms, _) => {
                                                combination(terms, &q)
                                            }
                                            StepControl::Dissipation(_)
                                            | StepControl::Strain(..) => {
                                                released(&last, &q, &f_ext)
                                            }
                                        },
                                        q,
                                        f_int: f_int.clone(),
                                        f_ext,
                                        history: trial.clone(),
                                        lambda,
                                    },
                                    it,
                                ));
                                break;
                            }
                            outcome = Err(format!(
                                "relative residual {residual:e} after {it} iterations"
                            ));
                            omega = om_new;
                        } else {
                            outcome = Err(format!(
                                "largest damage change {change:e} after {it} iterations"
                            ));
                            let g: Vec<f64> = trial.iter().map(|h| h.omega).collect();
                            omega = anderson.next(&omega, &g, &last.history);
                        }
                    }
                    outcome
                };
                secant.map_err(|e| match newton_reason {
                    Some(nr) => format!("Newton: {nr}; secant: {e}"),
                    None => e,
                })
            }
        };
        let reason = match outcome {
            Ok((mut state, iterations)) => {
                if options.control == Control::Dissipation {
                    // The control is the cumulative released energy (0 at the elastic limit),
                    // also over the load-factor steps of the onset.
                    state.control = last.control
                        + match used {
                            StepControl::Dissipation(_) => state.control,
                            _ => released(&last, &state.q, &state.f_ext),
                        };
                }
                // Energies.
                let t = std::time::Instant::now();
                let d_work: f64 = (0..n)
                    .map(|d| 0.5 * (last.f_ext[d] + state.f_ext[d]) * (state.q[d] - last.q[d]))
                    .sum();
                let w_new = work + d_work;
                let u_new = 0.5 * (0..n).map(|d| state.q[d] * state.f_int[d]).sum::<f64>();
                crack.law_strains_into(tess, law, &cps, &state.q, &mut strains);
                let active: Vec<usize> = (0..ncp)
                    .filter(|&k| state.history[k].omega != last.history[k].omega)
                    .collect();
                let nonsym_damaged = nonsymmetric && state.history.iter().any(|h| h.omega > 0.0);
                // Trapezoid estimates T_m, T_2m, … with Richardson extrapolation
                // R_2m = T_2m + (T_2m − T_m)/3, until two extrapolations agree.
                let integrate = |m: usize| {
                    path_energy_with(
                        crack,
                        tess,
                        law,
                        &site,
                        &cps,
                        &last,
                        &state,
                        &active,
                        &strains_last,
                        &strains,
                        m,
                        nonsym_damaged,
                    )
                };
                let mut m = 2usize;
                let mut raw = integrate(m);
                let mut pe = integrate(m); // replaced below whenever there is anything to do
                if !active.is_empty() || nonsym_damaged {
                    let mut previous: Option<(f64, f64)> = None;
                    loop {
                        m *= 2;
                        let fine = integrate(m);
                        let mut extrapolated = fine.clone_values();
                        extrapolated.richardson(&raw);
                        let now = (extrapolated.dissipated, extrapolated.nonconservative);
                        raw = fine;
                        pe = extrapolated;
                        if let Some(prev) = previous {
                            let scale = now.0.abs() + now.1.abs();
                            let diff = (now.0 - prev.0).abs() + (now.1 - prev.1).abs();
                            if diff <= options.dissipation_tol * scale || scale == 0.0 || m >= 4096
                            {
                                break;
                            }
                        }
                        previous = Some(now);
                    }
                }
                t_energy += t.elapsed().as_secs_f64();
                let d_new = dissipated + pe.dissipated;
                let n_new = nonconservative + pe.nonconservative;
                let load: f64 = options
                    .load
                    .iter()
                    .map(|&(d, w)| w * state.f_int[d.index()])
                    .sum();
                let post_peak = load < peak;
                let balance = if w_new.abs() > 0.0 {
                    (w_new - u_new - d_new - n_new) / w_new
                } else {
                    0.0
                };
                let tol = if post_peak {
                    options.energy_tol
                } else {
                    options.energy_tol_pre_peak
                };
                if balance.abs() > tol {
                    Some(format!(
                        "energy balance error {:.3e} of W above {tol:e} (W = {w_new:e}, U = {u_new:e}, D = {d_new:e}, N = {n_new:e})",
                        balance.abs()
                    ))
                } else if options.control == Control::Dissipation
                    && schedule.too_far(pe.dissipated, largest_step)
                {
                    Some(format!(
                        "the load step of the onset released {:e} N·mm, above the largest step {largest_step:e}",
                        pe.dissipated
                    ))
                } else {
                    // Accept.
                    work = w_new;
                    dissipated = d_new;
                    nonconservative = n_new;
                    for (c, e) in &pe.per_cp {
                        dissipated_per_cp[*c] += e;
                    }
                    for c in pe.negative {
                        negative_release[c] = true;
                    }
                    let schedule_step = crate::arclength::Accepted {
                        lambda: [last.lambda, state.lambda],
                        load: [steps.last().map_or(0.0, |r| r.load), load],
                        dissipated: pe.dissipated,
                        iterations,
                        local: matches!(used, StepControl::Strain(..)),
                    };
                    peak = peak.max(load);
                    f_ext_peak =
                        f_ext_peak.max(state.f_ext.iter().map(|v| v * v).sum::<f64>().sqrt());
                    let record = StepRecord {
                        step,
                        load_factor: state.lambda,
                        control: state.control,
                        load,
                        displacement: options
                            .displacement
                            .iter()
                            .map(|&(d, w)| w * state.q[d.index()])
                            .sum(),
                        work,
                        elastic_energy: u_new,
                        dissipated,
                        nonconservative,
                        snap_loss: 0.0,
                        balance_error: balance,
                        n_damaged: state.history.iter().filter(|h| h.omega > 0.0).count(),
                        n_cracked: state.history.iter().filter(|h| h.omega > 0.5).count(),
                        iterations,
                        factorizations: solver.factorizations - f0,
                        post_peak,
                        constant_factor: 0.0,
                    };
                    observer(
                        &record,
                        &StepState {
                            q: &state.q,
                            f_int: &state.f_int,
                            history: &state.history,
                            contact_points: &cps,
                            dissipated_per_cp: &dissipated_per_cp,
                        },
                    )
                    .map_err(IncrementalError::Observer)?;
                    steps.push(record);
                    options
                        .progress
                        .report(|| standing(&steps, peak, options, 0));
                    // The increment for the next step's predictor (none from the step to the
                    // elastic limit: it is not on the dissipative path).
                    implex_base = Some((
                        last.history.iter().map(|h| h.omega).collect(),
                        state.lambda - last.lambda,
                        state.control - last.control,
                    ));
                    increment = match used {
                        StepControl::Lambda(_) | StepControl::Strain(..) => None,
                        _ => Some((
                            (0..n).map(|d| state.q[d] - last.q[d]).collect(),
                            state.lambda - last.lambda,
                            state.control - last.control,
                        )),
                    };
                    last = state;
                    std::mem::swap(&mut strains_last, &mut strains);
                    // Grow after two easy steps in a row: back towards the nominal step after a
                    // halving, and beyond it up to `max_step`.
                    good_in_a_row = if iterations <= 6 {
                        good_in_a_row + 1
                    } else {
                        0
                    };
                    if good_in_a_row >= 2 {
                        size = (1.5 * size).min(options.max_step.max(options.step));
                        good_in_a_row = 0;
                    }
                    if options.control == Control::Dissipation {
                        // The elastic limit, the onset and the dissipative steps
                        // ([`crate::arclength`]): the first dissipative step is what the last
                        // load step of the onset released.
                        schedule.accepted(
                            &schedule_step,
                            &mut size,
                            options.min_step,
                            largest_step,
                        );
                    }
                    if let Some(fv) = options.final_value
                        && last.control >= fv
                    {
                        stop_reason = "final_value";
                        break 'steps;
                    }
                    if let Some(frac) = options.stop_load_fraction
                        && post_peak
                        && load < frac * peak
                    {
                        stop_reason = "load_fraction";
                        break 'steps;
                    }
                    None
                }
            }
            Err(reason) => Some(reason),
        };
        if let Some(reason) = reason {
            good_in_a_row = 0;
            let fallback = (options.energy_tol_pre_peak * work.abs()).min(size);
            if options.control == Control::Dissipation
                && schedule.rejected(&mut size, options.min_step, largest_step, fallback)
            {
                continue;
            }
            size *= 0.5;
            if size < options.min_step {
                return Err(IncrementalError::StepTooSmall {
                    step,
                    size: size * 2.0,
                    min_step: options.min_step,
                    reason,
                });
            }
        }
    }
    let factorizations = solver.factorizations;
    let gmres = GmresCounts {
        solves: solver.gmres_solves,
        iterations: solver.gmres_iterations,
        fallbacks: solver.gmres_fallbacks,
    };
    let mut timings = solver.timings(setup, t_law, t_energy);
    if options.implex {
        timings.push(("implex", t_implex));
    }
    if options.local_control {
        timings.push(("local control", t_local));
    }
    Ok(IncrementalResult {
        steps,
        q: last.q,
        f_int: last.f_int,
        history: last.history,
        dissipated_per_cp,
        contact_points: cps,
        stop_reason,
        timings,
        negative_release_cps: negative_release.iter().filter(|&&b| b).count(),
        factorizations,
        gmres,
    })
}

#[cfg(test)]
mod tests {
    use super::diverged;

    fn first_verdict(errors: &[f64]) -> Option<usize> {
        let mut seen = Vec::new();
        errors.iter().position(|&e| diverged(&mut seen, e))
    }

    #[test]
    fn newton_is_given_up_when_it_diverges_and_not_while_it_converges_or_cycles() {
        // Quadratic convergence: never given up.
        assert_eq!(first_verdict(&[1e-1, 1e-2, 1e-4, 1e-8, 1e-15]), None);
        // A jump to 100 times the best (above 1e-3).
        assert_eq!(first_verdict(&[1e-2, 1e-3, 0.5]), Some(2));
        // Still above 10 after three iterations.
        assert_eq!(first_verdict(&[50.0, 20.0, 15.0]), Some(2));
        // A 2-cycle just above the tolerance is left to run (it usually breaks).
        let cycle: Vec<f64> = (0..40)
            .map(|k| {
                if k < 5 {
                    10f64.powi(-k)
                } else if k % 2 == 0 {
                    8e-7
                } else {
                    3e-6
                }
            })
            .collect();
        assert_eq!(first_verdict(&cycle), None);
    }
}
