//! The nonlinear drivers of rbsm's cracking models: how a model whose contact points carry a
//! damage law ([`rbsm_material::DamageLaw`], carried by a kinematics that implements
//! [`rbsm_kinematics::Cracking`]) is taken from the unloaded state through its peak to
//! separation.
//!
//! Units: N, mm, MPa.
//!
//! * [`incremental`]: load steps under load-factor, indirect (a combination of DOFs) or
//!   dissipation control; Newton iterations with the consistent tangent (GMRES preconditioned by
//!   the LDLᵀ of its symmetric part, or LU), a secant fallback, step halving; the energy balance
//!   $W = U + D$ checked at every step.
//! * [`sequential`]: sequentially linear analysis on a saw-tooth of the law: one CP's stiffness
//!   reduced per event, one linear solve per event, the kept factorization updated by low-rank
//!   corrections between refactorizations; the balance checked at every event.
//!
//! The linear algebra below them — the DOF map and boundary conditions, assembly, ordering, the
//! symbolic and numeric factorizations, the sparse triangular solves, recovery — is
//! `rbsm-solver`'s; this crate keeps only what a curve needs on top of it: controls,
//! iterations, events, factor updates and the energy bookkeeping.
//!
//! **Determinism.** Every parallel loop collects in a fixed order, every sum runs sequentially
//! in CP or DOF order and the factorizations are sequential, so a curve gives the same bits on
//! any thread count.

pub mod arclength;
pub mod condensed;
pub mod incremental;
mod krylov;
pub mod progress;
pub mod sequential;
mod update;
