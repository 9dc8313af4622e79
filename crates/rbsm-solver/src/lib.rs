//! The static linear solve of a rigid-body-spring model, for any [`Kinematics`].
//!
//! Units: N, mm, MPa.
//!
//! 1. [`BoundaryConditions`]: prescribed DOF values (a component, or an affine field
//!    $\mathbf u = \mathbf a + \mathbf B\mathbf x$, on a set of cells) and nodal forces.
//! 2. [`solve`]: checks that the prescribed DOFs restrain every rigid mode of the kinematics
//!    (otherwise [`SolverError::Unrestrained`] names the free modes), assembles the stiffness of the
//!    free DOFs from the kinematics' blocks into a sparse matrix, factorizes it (sparse Cholesky for
//!    a symmetric kinematics, sparse LU otherwise; faer), and solves
//!    $\mathbf K_{ff}\mathbf q_f = \mathbf F_f - \mathbf K_{fp}\mathbf q_p$. Prescribed DOFs are
//!    eliminated, not penalised.
//! 3. [`Solution`]: the DOF vector, the internal force $\mathbf F^{\rm int} = \mathbf K\mathbf q$
//!    (from the kinematics, moments and volumetric terms included), reactions on any cell set, and
//!    CP states.
//!
//!
//! The nonlinear drivers of cracking models (incremental steps, sequentially linear events,
//! factor updates) are the crate `rbsm-cracking`, above this one: they reuse its pattern, its
//! symbolic factorization ([`LinearSolver`]), its numeric factors kept across calls
//! ([`FactorValues`]) and the sparse triangular solves of [`selected`].
//!
//! **Determinism.** Blocks are computed in parallel but collected in block order; every sum runs
//! in a fixed order; the factorization runs sequentially (`Par::Seq`: on two cores faer's parallel
//! sparse Cholesky gains within the noise, and a sequential one gives the same bits on any machine
//! and thread count).

pub mod augmented;
#[cfg(test)]
mod bits;
mod ordering;
mod pattern;
pub mod recovery;
pub mod selected;
pub mod vtk;

pub use augmented::AugmentedSolver;
pub use ordering::{FillOrdering, ND_LEAF};
pub use pattern::Pattern;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Mat, Par, Side};
use rayon::prelude::*;
use rbsm_geometry::{CellId, Tessellation};
use rbsm_kinematics::{Component, CpState, DofId, Kinematics, Symmetry};
use rbsm_material::ElasticLaw;
use thiserror::Error;

/// Errors of the solver. None of them leaves NaN behind.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolverError {
    /// A condition names a component the kinematics does not have.
    #[error("kinematics `{kinematics}` has no component `{component}`")]
    MissingComponent {
        /// Kinematics id.
        kinematics: &'static str,
        /// The component.
        component: &'static str,
    },
    /// A cell id is out of range.
    #[error("cell {cell} does not exist (the tessellation has {count} cells)")]
    CellOutOfRange {
        /// The cell.
        cell: u32,
        /// Number of cells.
        count: usize,
    },
    /// A DOF is prescribed twice with different values.
    #[error("DOF {component} of cell {cell} is prescribed twice: {} and {}", rbsm_geometry::Num(*.first), rbsm_geometry::Num(*.second))]
    ConflictingConstraint {
        /// The cell.
        cell: u32,
        /// The component.
        component: &'static str,
        /// First value.
        first: f64,
        /// Second value.
        second: f64,
    },
    /// A prescribed value or force is NaN or infinite.
    #[error("{what} is not finite ({})", rbsm_geometry::Num(*.value))]
    NonFinite {
        /// What.
        what: String,
        /// The value.
        value: f64,
    },
    /// The prescribed DOFs leave rigid motions free.
    #[error("the model is not restrained against rigid motion: free modes {}", rigid_modes.join(", "))]
    Unrestrained {
        /// The free modes (names from [`Kinematics::rigid_modes`]; combinations as `a + b`).
        rigid_modes: Vec<String>,
    },
    /// Every DOF is prescribed: there is nothing to solve (not an error of the model, but
    /// almost certainly of the input).
    #[error("every DOF is prescribed; nothing to solve")]
    NoFreeDofs,
    /// The factorization failed (a singular or indefinite matrix), or its solve was not finite.
    #[error(
        "the stiffness matrix of the {free_dofs} free DOFs is singular or not positive definite ({detail}); likely a part of the model that can move without straining any spring (held by too few prescribed DOFs, or cut off by cracks or springs of almost no stiffness), or round-off in a model so slender that its bending stiffness is lost next to its axial one"
    )]
    Singular {
        /// The order of the matrix.
        free_dofs: usize,
        /// What failed, in words (`a pivot ≤ 0 at step 6001 of 6120 of the elimination`).
        detail: String,
    },
    /// The solution is not accurate (relative residual above 1e-6) or not finite.
    #[error("the solve is inaccurate: relative residual {residual:e}")]
    Inaccurate {
        /// $\|\mathbf K\mathbf q - \mathbf F\|/\|\mathbf F\|$.
        residual: f64,
    },
    /// faer could not allocate or build the matrix.
    #[error("the sparse matrix cannot be built: {0}")]
    Sparse(String),
    /// The quasi-definite augmented form ([`augmented`]) does not apply.
    #[error("the augmented form does not apply: {detail}")]
    NotQuasiDefinite {
        /// Why (the block and its coefficient, or the kinematics).
        detail: String,
    },
    /// A [`LinearSolver`] was given conditions that prescribe other DOFs than it was built for.
    #[error("the boundary conditions prescribe other DOFs than the solver's pattern was built for")]
    PatternMismatch,
}

/// Prescribed DOF values and nodal forces.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryConditions {
    components: &'static [Component],
    kinematics: &'static str,
    prescribed: Vec<Option<f64>>,
    forces: Vec<f64>,
}

impl BoundaryConditions {
    /// No conditions, for `kin` on `tess`.
    pub fn new<K: Kinematics + ?Sized>(kin: &K, tess: &Tessellation) -> Self {
        let n = kin.dof_count(tess);
        Self {
            components: kin.dof_components(),
            kinematics: kin.id(),
            prescribed: vec![None; n],
            forces: vec![0.0; n],
        }
    }

    fn dof(&self, cell: CellId, component: Component) -> Result<usize, SolverError> {
        let nc = self.components.len();
        if cell.index() >= self.prescribed.len() / nc {
            return Err(SolverError::CellOutOfRange {
                cell: cell.0,
                count: self.prescribed.len() / nc,
            });
        }
        let m = self.components.iter().position(|&c| c == component).ok_or(
            SolverError::MissingComponent {
                kinematics: self.kinematics,
                component: component.name(),
            },
        )?;
        Ok(nc * cell.index() + m)
    }

    /// The DOF id of a cell's component.
    ///
    /// # Errors
    /// [`SolverError::MissingComponent`], [`SolverError::CellOutOfRange`].
    pub fn dof_id(&self, cell: CellId, component: Component) -> Result<DofId, SolverError> {
        self.dof(cell, component).map(|d| DofId(d as u32))
    }

    /// Prescribes `component = value` on every cell of `cells`.
    ///
    /// # Errors
    /// Missing component, bad cell, non-finite value, or a different value already prescribed.
    pub fn fix(
        &mut self,
        cells: &[CellId],
        component: Component,
        value: f64,
    ) -> Result<(), SolverError> {
        for &c in cells {
            self.fix_one(c, component, value)?;
        }
        Ok(())
    }

    fn fix_one(
        &mut self,
        cell: CellId,
        component: Component,
        value: f64,
    ) -> Result<(), SolverError> {
        if !value.is_finite() {
            return Err(SolverError::NonFinite {
                what: format!("prescribed {} of cell {cell}", component.name()),
                value,
            });
        }
        let d = self.dof(cell, component)?;
        match self.prescribed[d] {
            Some(old) if old != value => Err(SolverError::ConflictingConstraint {
                cell: cell.0,
                component: component.name(),
                first: old,
                second: value,
            }),
            _ => {
                self.prescribed[d] = Some(value);
                Ok(())
            }
        }
    }

    /// Prescribes one component of the affine field $\mathbf u = \mathbf a + \mathbf B\mathbf x$ at the
    /// nuclei of `cells` (`component` is `U` or `V`).
    ///
    /// # Errors
    /// As [`BoundaryConditions::fix`]; `Theta` is a [`SolverError::MissingComponent`] here.
    pub fn fix_affine(
        &mut self,
        tess: &Tessellation,
        cells: &[CellId],
        component: Component,
        a: [f64; 2],
        b: [[f64; 2]; 2],
    ) -> Result<(), SolverError> {
        let row = match component {
            Component::U => 0,
            Component::V => 1,
            Component::Theta => {
                return Err(SolverError::MissingComponent {
                    kinematics: "an affine displacement field",
                    component: "theta",
                });
            }
        };
        for &c in cells {
            if c.index() >= tess.cell_count() {
                return Err(SolverError::CellOutOfRange {
                    cell: c.0,
                    count: tess.cell_count(),
                });
            }
            let x = tess.nucleus(c);
            self.fix_one(c, component, a[row] + b[row][0] * x.x + b[row][1] * x.y)?;
        }
        Ok(())
    }

    /// Adds a nodal force (N, or N·mm for `Theta`).
    ///
    /// # Errors
    /// Missing component, bad cell, non-finite value.
    pub fn add_force(
        &mut self,
        cell: CellId,
        component: Component,
        value: f64,
    ) -> Result<(), SolverError> {
        if !value.is_finite() {
            return Err(SolverError::NonFinite {
                what: format!("force {} on cell {cell}", component.name()),
                value,
            });
        }
        let d = self.dof(cell, component)?;
        self.forces[d] += value;
        Ok(())
    }

    /// The prescribed value of each DOF.
    pub fn prescribed(&self) -> &[Option<f64>] {
        &self.prescribed
    }

    /// The external nodal forces.
    pub fn forces(&self) -> &[f64] {
        &self.forces
    }
}

/// The result of a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The DOF vector (mm, rad).
    pub q: Vec<f64>,
    /// $\mathbf F^{\rm int} = \mathbf K\mathbf q$ (N, N·mm).
    pub f_int: Vec<f64>,
    /// The external forces applied.
    pub f_ext: Vec<f64>,
    /// Seconds per phase: `pattern`, `order`, `assemble`, `factorize`, `solve`.
    pub timings: Vec<(&'static str, f64)>,
    /// Relative residual $\|\mathbf F^{\rm int}_f - \mathbf F^{\rm ext}_f\| / \|\mathbf F^{\rm int}\|$.
    pub residual: f64,
    components: &'static [Component],
}

impl Solution {
    /// The reaction on `cells` in `component`: $\sum (\mathbf F^{\rm int} - \mathbf F^{\rm ext})$ over
    /// their DOFs, summed in the order given (N).
    ///
    /// # Panics
    /// If the kinematics has no such component or a cell is out of range.
    pub fn reaction(&self, cells: &[CellId], component: Component) -> f64 {
        let nc = self.components.len();
        let m = self
            .components
            .iter()
            .position(|&c| c == component)
            .expect("the kinematics has this component");
        cells
            .iter()
            .map(|c| self.f_int[nc * c.index() + m] - self.f_ext[nc * c.index() + m])
            .sum()
    }

    /// The value of a cell's component.
    ///
    /// # Panics
    /// If the kinematics has no such component or the cell is out of range.
    pub fn value(&self, cell: CellId, component: Component) -> f64 {
        let nc = self.components.len();
        let m = self
            .components
            .iter()
            .position(|&c| c == component)
            .expect("the kinematics has this component");
        self.q[nc * cell.index() + m]
    }
}

/// Checks that the prescribed DOFs restrain every rigid mode; returns the free ones otherwise.
///
/// With $\mathbf R$ the modes (normalised) restricted to the prescribed DOFs, a combination
/// $\mathbf R\mathbf c = 0$ moves no prescribed DOF: the null space of $\mathbf R^T\mathbf R$
/// (eigenvalues below $10^{-12}$) is the free rigid motion.
pub fn free_rigid_modes<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    prescribed: &[Option<f64>],
) -> Vec<String> {
    let modes = kin.rigid_modes(tess);
    let m = modes.len();
    if m == 0 {
        return vec![];
    }
    let norms: Vec<f64> = modes
        .iter()
        .map(|r| r.q.iter().map(|x| x * x).sum::<f64>().sqrt())
        .collect();
    let mut g = nalgebra::DMatrix::<f64>::zeros(m, m);
    for (d, p) in prescribed.iter().enumerate() {
        if p.is_some() {
            for a in 0..m {
                for b in 0..m {
                    g[(a, b)] += modes[a].q[d] * modes[b].q[d] / (norms[a] * norms[b]);
                }
            }
        }
    }
    let eig = g.symmetric_eigen();
    let mut free = Vec::new();
    for k in 0..m {
        if eig.eigenvalues[k] <= 1e-12 {
            let v = eig.eigenvectors.column(k);
            let names: Vec<&str> = (0..m)
                .filter(|&a| v[a].abs() > 1e-6)
                .map(|a| modes[a].name)
                .collect();
            free.push(names.join(" + "));
        }
    }
    free.sort();
    free
}

/// A reusable linear solver for one tessellation, kinematics and set of prescribed DOFs: the
/// sparsity pattern and the symbolic factorization (ordering included) are computed once by
/// [`LinearSolver::try_new`]; each [`LinearSolver::solve`] assembles the values, factorizes them
/// numerically and solves. Load cases with the same prescribed DOFs (other values, other forces,
/// another law) reuse everything but the numeric work.
#[derive(Debug)]
pub struct LinearSolver {
    pattern: Pattern,
    prescribed: Vec<bool>,
    symbolic: SymbolicFactor,
    ordering: FillOrdering,
    timings: Vec<(&'static str, f64)>,
}

#[derive(Debug)]
enum SymbolicFactor {
    Cholesky(Box<SymbolicCholesky<u32>>),
    Lu(SymbolicLu<u32>),
}

/// The function [`observe_phases`] installed, if any.
static PHASE_OBSERVER: std::sync::OnceLock<fn(&'static str)> = std::sync::OnceLock::new();

/// Installs `observer`, called with the phase's name at the end of every timed solver phase
/// (`pattern`, `order`, `assemble`, `factorize`, `solve`, the names of
/// [`Solution::timings`]), in every solver of the process: e.g. to read and reset the peak
/// memory per phase (the `phases` binary). Once per process; returns `false` (and installs
/// nothing) if an observer is already installed. Without one, a phase's end costs nothing.
pub fn observe_phases(observer: fn(&'static str)) -> bool {
    PHASE_OBSERVER.set(observer).is_ok()
}

/// The seconds since `t` of the phase `name`, reported to the [`observe_phases`] observer.
fn phase_end(name: &'static str, t: std::time::Instant) -> (&'static str, f64) {
    let secs = t.elapsed().as_secs_f64();
    if let Some(observer) = PHASE_OBSERVER.get() {
        observer(name);
    }
    (name, secs)
}

/// Checks that `bcs` restrain every rigid mode and leave a DOF free; the prescribed flags.
pub(crate) fn restrained_prescribed<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    bcs: &BoundaryConditions,
) -> Result<Vec<bool>, SolverError> {
    let free_modes = free_rigid_modes(kin, tess, &bcs.prescribed);
    if !free_modes.is_empty() {
        return Err(SolverError::Unrestrained {
            rigid_modes: free_modes,
        });
    }
    let prescribed: Vec<bool> = bcs.prescribed.iter().map(Option::is_some).collect();
    if prescribed.iter().all(|&p| p) {
        return Err(SolverError::NoFreeDofs);
    }
    Ok(prescribed)
}

impl LinearSolver {
    /// Checks the restraint, builds the pattern and the symbolic factorization.
    ///
    /// # Errors
    /// [`SolverError::Unrestrained`], [`SolverError::NoFreeDofs`], [`SolverError::Sparse`].
    pub fn try_new<K: Kinematics + ?Sized>(
        kin: &K,
        tess: &Tessellation,
        bcs: &BoundaryConditions,
        ordering: FillOrdering,
    ) -> Result<Self, SolverError> {
        Self::try_new_with_symmetry(kin, tess, bcs, ordering, kin.symmetry())
    }

    /// As [`LinearSolver::try_new`], for a matrix of the given symmetry (Cholesky if
    /// symmetric, LU otherwise) on the kinematics' block pattern: the secant stiffness of a
    /// cracking kinematics may be non-symmetric where its elastic stiffness is symmetric.
    ///
    /// # Errors
    /// As [`LinearSolver::try_new`].
    pub fn try_new_with_symmetry<K: Kinematics + ?Sized>(
        kin: &K,
        tess: &Tessellation,
        bcs: &BoundaryConditions,
        ordering: FillOrdering,
        symmetry: Symmetry,
    ) -> Result<Self, SolverError> {
        let n = kin.dof_count(tess);
        assert_eq!(
            bcs.prescribed.len(),
            n,
            "boundary conditions built for another model"
        );
        let prescribed = restrained_prescribed(kin, tess, bcs)?;
        let t = std::time::Instant::now();
        let pattern = Pattern::with_symmetry(kin, tess, &prescribed, symmetry);
        let t_pattern = phase_end("pattern", t);
        let t = std::time::Instant::now();
        let nf = pattern.n_free;
        let sym_ref =
            SymbolicSparseColMatRef::new_checked(nf, nf, &pattern.col_ptr, None, &pattern.row_idx);
        let symbolic = match symmetry {
            Symmetry::Symmetric => {
                let perm = match ordering {
                    FillOrdering::Amd => None,
                    FillOrdering::NestedDissection | FillOrdering::NestedDissectionCover => {
                        Some(dof_permutation(kin, tess, &pattern, ordering))
                    }
                };
                let ord = match &perm {
                    None => SymmetricOrdering::Amd,
                    Some((fwd, inv)) => {
                        SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(fwd, inv, nf))
                    }
                };
                SymbolicFactor::Cholesky(Box::new(
                    factorize_symbolic_cholesky(
                        sym_ref,
                        Side::Lower,
                        ord,
                        CholeskySymbolicParams::default(),
                    )
                    .map_err(|e| SolverError::Sparse(faer_words(e)))?,
                ))
            }
            Symmetry::NonSymmetric => SymbolicFactor::Lu(
                SymbolicLu::try_new(sym_ref).map_err(|e| SolverError::Sparse(faer_words(e)))?,
            ),
        };
        let t_order = phase_end("order", t);
        Ok(Self {
            pattern,
            prescribed,
            symbolic,
            ordering,
            timings: vec![t_pattern, t_order],
        })
    }

    /// The pattern.
    pub fn pattern(&self) -> &Pattern {
        &self.pattern
    }

    /// The fill-reducing ordering in use.
    pub fn ordering(&self) -> FillOrdering {
        self.ordering
    }

    /// Stored values of the factor (a measure of fill; `None` for LU).
    pub fn factor_len(&self) -> Option<usize> {
        match &self.symbolic {
            SymbolicFactor::Cholesky(s) => Some(s.len_val()),
            SymbolicFactor::Lu(_) => None,
        }
    }

    /// Seconds spent on `pattern` and `order` (ordering plus symbolic factorization).
    pub fn timings(&self) -> &[(&'static str, f64)] {
        &self.timings
    }

    /// Assembles the free-DOF matrix and the right-hand side of one load case.
    ///
    /// # Errors
    /// [`SolverError::PatternMismatch`] if `bcs` prescribes other DOFs than the ones this solver
    /// was built for.
    pub fn assemble<K: Kinematics + ?Sized>(
        &self,
        kin: &K,
        tess: &Tessellation,
        law: &ElasticLaw,
        bcs: &BoundaryConditions,
    ) -> Result<AssembledSystem, SolverError> {
        self.assemble_with(|b, k| kin.block_values_into(tess, law, b, k), bcs)
    }

    /// As [`LinearSolver::assemble`], with the block values from `fill(block, values)`.
    ///
    /// # Errors
    /// [`SolverError::PatternMismatch`].
    pub fn assemble_with(
        &self,
        fill: impl Fn(usize, &mut [f64]) + Sync,
        bcs: &BoundaryConditions,
    ) -> Result<AssembledSystem, SolverError> {
        let n = self.pattern.n_dofs;
        if bcs.prescribed.len() != n
            || bcs
                .prescribed
                .iter()
                .zip(&self.prescribed)
                .any(|(a, &b)| a.is_some() != b)
        {
            return Err(SolverError::PatternMismatch);
        }
        let q_prescribed: Vec<f64> = bcs.prescribed.iter().map(|p| p.unwrap_or(0.0)).collect();
        let (values, rhs) = self.pattern.assemble_with(fill, &q_prescribed, &bcs.forces);
        Ok(AssembledSystem {
            values,
            rhs,
            q_prescribed,
        })
    }

    /// Factorizes an assembled matrix numerically (Cholesky or LU, sequential).
    ///
    /// # Errors
    /// [`SolverError::Singular`].
    pub fn factorize(&self, system: &AssembledSystem) -> Result<NumericFactor<'_>, SolverError> {
        let nf = self.pattern.n_free;
        let sym_ref = SymbolicSparseColMatRef::new_checked(
            nf,
            nf,
            &self.pattern.col_ptr,
            None,
            &self.pattern.row_idx,
        );
        let a = SparseColMatRef::new(sym_ref, &system.values);
        let par = factor_parallelism();
        let numeric = match &self.symbolic {
            SymbolicFactor::Cholesky(sym) => {
                let l_values = cholesky_values(sym, &self.pattern, &system.values, false)?;
                Numeric::Cholesky(l_values)
            }
            SymbolicFactor::Lu(sym) => {
                faer::set_global_parallelism(par);
                Numeric::Lu(Box::new(
                    Lu::try_new_with_symbolic(sym.clone(), a).map_err(|e| match e {
                        faer::sparse::linalg::LuError::SymbolicSingular { index } => {
                            SolverError::Singular {
                                free_dofs: self.pattern.n_free,
                                detail: format!(
                                    "no pivot at step {} of {} of the LU factorization",
                                    (index + 1).min(self.pattern.n_free),
                                    self.pattern.n_free
                                ),
                            }
                        }
                        faer::sparse::linalg::LuError::Generic(g) => {
                            SolverError::Sparse(faer_words(g))
                        }
                    })?,
                ))
            }
        };
        Ok(NumericFactor {
            solver: self,
            numeric,
        })
    }

    /// Caches where every block entry goes in the matrix values, for repeated assemblies
    /// ([`Pattern::cache_positions`]; the incremental solver does this).
    pub fn cache_positions(&mut self) {
        self.pattern.cache_positions();
    }

    /// Factorizes symmetric values in this solver's (lower-triangle) pattern as
    /// $\mathbf L\mathbf D\mathbf L^T$ without pivoting: for a symmetric indefinite matrix (the
    /// symmetric part of a softening tangent), on the Cholesky symbolic structure.
    ///
    /// # Errors
    /// [`SolverError::Singular`] on a zero pivot, or if this solver's symbolic factor is an LU.
    pub fn factorize_ldlt(&self, values: &[f64]) -> Result<NumericFactor<'_>, SolverError> {
        let SymbolicFactor::Cholesky(sym) = &self.symbolic else {
            return Err(SolverError::Singular {
                free_dofs: self.pattern.n_free,
                detail: "an LDLᵀ needs a symmetric pattern".into(),
            });
        };
        let l_values = cholesky_values(sym, &self.pattern, values, true)?;
        if l_values.iter().any(|v| !v.is_finite()) {
            return Err(SolverError::Singular {
                free_dofs: self.pattern.n_free,
                detail: "the LDLᵀ factor is not finite".into(),
            });
        }
        Ok(NumericFactor {
            solver: self,
            numeric: Numeric::Ldlt(l_values),
        })
    }

    /// Assembles, factorizes and solves one load case, and checks the residual with the
    /// kinematics' own internal force.
    ///
    /// # Errors
    /// [`SolverError::PatternMismatch`], [`SolverError::Singular`], [`SolverError::Inaccurate`].
    pub fn solve<K: Kinematics + ?Sized>(
        &self,
        kin: &K,
        tess: &Tessellation,
        law: &ElasticLaw,
        bcs: &BoundaryConditions,
    ) -> Result<Solution, SolverError> {
        let (x, q_prescribed, timings) = timed_solve(
            self.timings.clone(),
            || self.assemble(kin, tess, law, bcs),
            |system| self.factorize(system),
            |factor, x| factor.solve_in_place(x),
        )?;
        let mut q = q_prescribed;
        scatter(&self.pattern.free_index, &mut q, &x);
        checked_solution(kin, tess, law, bcs, &self.prescribed, q, timings)
    }
}

/// Writes the free-DOF values `x` into `q` (all DOFs; prescribed ones untouched), `free` the
/// free index of each DOF (`u32::MAX` if prescribed; [`Pattern::free_index`]).
pub fn scatter(free: &[u32], q: &mut [f64], x: &[f64]) {
    for (d, qd) in q.iter_mut().enumerate() {
        if free[d] != u32::MAX {
            *qd = x[free[d] as usize];
        }
    }
}

/// Seconds per named phase.
type Timings = Vec<(&'static str, f64)>;

/// Assembles, factorizes and solves one load case with the given steps, timing each after
/// `timings`: the free-DOF solution, the prescribed values (all DOFs) and the timings.
pub(crate) fn timed_solve<F>(
    mut timings: Timings,
    assemble: impl FnOnce() -> Result<AssembledSystem, SolverError>,
    factorize: impl FnOnce(&AssembledSystem) -> Result<F, SolverError>,
    solve: impl FnOnce(&F, &mut [f64]),
) -> Result<(Vec<f64>, Vec<f64>, Timings), SolverError> {
    let t = std::time::Instant::now();
    let system = assemble()?;
    timings.push(phase_end("assemble", t));
    let t = std::time::Instant::now();
    let factor = factorize(&system)?;
    timings.push(phase_end("factorize", t));
    let t = std::time::Instant::now();
    let AssembledSystem {
        rhs, q_prescribed, ..
    } = system;
    let mut x = rhs;
    solve(&factor, &mut x);
    drop(factor);
    timings.push(phase_end("solve", t));
    Ok((x, q_prescribed, timings))
}

/// The [`Solution`] of the DOF vector `q`, with the residual checked against the kinematics' own
/// internal force: this checks the solve and, with it, that the factorized matrix is the
/// operator (a nearly singular matrix can factor without error and give garbage; an augmented
/// form must reproduce the assembled stiffness).
pub(crate) fn checked_solution<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    law: &ElasticLaw,
    bcs: &BoundaryConditions,
    prescribed: &[bool],
    q: Vec<f64>,
    timings: Vec<(&'static str, f64)>,
) -> Result<Solution, SolverError> {
    let n = q.len();
    let mut f_int = vec![0.0; n];
    kin.internal_force_into(tess, law, &q, &mut f_int);
    let (mut r2, mut f2) = (0.0, 0.0);
    for d in 0..n {
        f2 += f_int[d] * f_int[d];
        if !prescribed[d] {
            let r = f_int[d] - bcs.forces[d];
            r2 += r * r;
        }
    }
    let residual = if f2 > 0.0 {
        (r2 / f2).sqrt()
    } else {
        r2.sqrt()
    };
    if !residual.is_finite() || residual > 1e-6 {
        return Err(SolverError::Inaccurate { residual });
    }
    Ok(Solution {
        q,
        f_int,
        f_ext: bcs.forces.clone(),
        components: kin.dof_components(),
        timings,
        residual,
    })
}

/// The Cholesky ($\mathbf L\mathbf L^T$, `ldlt = false`) or $\mathbf L\mathbf D\mathbf L^T$
/// (no pivoting, `ldlt = true`) factor values, sequential, of symmetric `values` in the
/// lower-triangle `pattern`, on the symbolic analysis `sym`.
pub(crate) fn cholesky_values(
    sym: &SymbolicCholesky<u32>,
    pattern: &Pattern,
    values: &[f64],
    ldlt: bool,
) -> Result<Vec<f64>, SolverError> {
    let nf = pattern.n_free;
    let sym_ref =
        SymbolicSparseColMatRef::new_checked(nf, nf, &pattern.col_ptr, None, &pattern.row_idx);
    let a = SparseColMatRef::new(sym_ref, values);
    let par = factor_parallelism();
    let mut l_values = vec![0.0f64; sym.len_val()];
    let singular = |index: usize, what: &str| SolverError::Singular {
        free_dofs: nf,
        detail: format!(
            "a {what} pivot at step {} of {nf} of the {} factorization",
            (index + 1).min(nf),
            if ldlt { "LDLᵀ" } else { "Cholesky" }
        ),
    };
    if ldlt {
        let mut mem =
            MemBuffer::new(sym.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()));
        sym.factorize_numeric_ldlt::<f64>(
            &mut l_values,
            a,
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map_err(|e| match e {
            faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index } => {
                singular(index, "zero")
            }
        })?;
    } else {
        let mut mem =
            MemBuffer::new(sym.factorize_numeric_llt_scratch::<f64>(par, Default::default()));
        sym.factorize_numeric_llt::<f64>(
            &mut l_values,
            a,
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map_err(|e| match e {
            faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } => {
                singular(index, "non-positive")
            }
        })?;
    }
    Ok(l_values)
}

/// faer's non-numerical errors in words.
pub(crate) fn faer_words(e: impl Into<faer::sparse::FaerError>) -> String {
    match e.into() {
        faer::sparse::FaerError::IndexOverflow => {
            "it has more entries than 32-bit indices can number".into()
        }
        faer::sparse::FaerError::OutOfMemory => "its factor does not fit in memory".into(),
        _ => "faer refused it".into(),
    }
}

/// The values of an assembled free-DOF system.
#[derive(Debug, Clone)]
pub struct AssembledSystem {
    /// Matrix values in the solver's pattern.
    pub values: Vec<f64>,
    /// Right-hand side $\mathbf F_f - \mathbf K_{fp}\mathbf q_p$ (free DOFs).
    pub rhs: Vec<f64>,
    /// All DOFs, prescribed values in place, zero elsewhere.
    pub q_prescribed: Vec<f64>,
}

/// The values of a numeric factorization without the borrow of its [`LinearSolver`]: what a
/// driver keeps between calls ([`NumericFactor::into_values`], [`NumericFactor::from_values`]).
#[derive(Debug)]
pub struct FactorValues(Numeric);

#[derive(Debug)]
pub(crate) enum Numeric {
    Cholesky(Vec<f64>),
    /// $\mathbf L\mathbf D\mathbf L^T$ on the Cholesky symbolic structure (no pivoting): a
    /// symmetric indefinite matrix.
    Ldlt(Vec<f64>),
    Lu(Box<Lu<u32, f64>>),
}

/// A numeric factorization, ready to solve.
#[derive(Debug)]
pub struct NumericFactor<'a> {
    solver: &'a LinearSolver,
    numeric: Numeric,
}

impl<'a> NumericFactor<'a> {
    /// The factor's values without the borrow of its solver (to keep it across calls).
    pub fn into_values(self) -> FactorValues {
        FactorValues(self.numeric)
    }

    /// A factor of `solver` from values kept by [`NumericFactor::into_values`]; `solver` must be
    /// the one that factorized them (its symbolic analysis is reused).
    pub fn from_values(solver: &'a LinearSolver, values: FactorValues) -> Self {
        Self {
            solver,
            numeric: values.0,
        }
    }

    /// Overwrites `rhs` (free DOFs) with the solution.
    pub fn solve_in_place(&self, rhs: &mut [f64]) {
        self.solve_columns_in_place(rhs, 1);
    }

    /// Overwrites `rhs`, `columns` right-hand sides of one value per free DOF each, stored
    /// one after the other, with their solutions (one pass of the factor for all).
    pub fn solve_columns_in_place(&self, rhs: &mut [f64], columns: usize) {
        let nf = self.solver.pattern.n_free;
        assert_eq!(rhs.len(), nf * columns, "one value per free DOF and column");
        if columns == 0 {
            return;
        }
        let par = factor_parallelism();
        let mut x = Mat::<f64>::from_fn(nf, columns, |i, j| rhs[j * nf + i]);
        match (&self.numeric, &self.solver.symbolic) {
            (Numeric::Cholesky(l), SymbolicFactor::Cholesky(sym)) => {
                let llt = LltRef::new(sym, l);
                let mut mem = MemBuffer::new(sym.solve_in_place_scratch::<f64>(columns, par));
                llt.solve_in_place_with_conj(
                    faer::Conj::No,
                    x.as_mut(),
                    par,
                    MemStack::new(&mut mem),
                );
            }
            (Numeric::Ldlt(l), SymbolicFactor::Cholesky(sym)) => ldlt_solve(sym, l, &mut x, par),
            (Numeric::Lu(lu), _) => lu.solve_in_place(x.as_mut()),
            _ => unreachable!("the numeric factor matches its symbolic factor"),
        }
        for (j, col) in rhs.chunks_exact_mut(nf).enumerate() {
            for (i, r) in col.iter_mut().enumerate() {
                *r = x[(i, j)];
            }
        }
    }
}

/// Solves the columns of `x` in place with the $\mathbf L\mathbf D\mathbf L^T$ values `l` of
/// `sym`.
pub(crate) fn ldlt_solve(sym: &SymbolicCholesky<u32>, l: &[f64], x: &mut Mat<f64>, par: Par) {
    let ldlt = faer::sparse::linalg::cholesky::LdltRef::new(sym, l);
    let mut mem = MemBuffer::new(sym.solve_in_place_scratch::<f64>(x.ncols(), par));
    ldlt.solve_in_place_with_conj(faer::Conj::No, x.as_mut(), par, MemStack::new(&mut mem));
}

/// The nested-dissection order of the cells expanded to the free DOFs: `(forward, inverse)` with
/// `forward[new] = old` (free indices).
fn dof_permutation<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    pattern: &Pattern,
    ordering: FillOrdering,
) -> (Vec<u32>, Vec<u32>) {
    let nc = kin.dof_components().len() as u32;
    cell_dof_permutation(
        tess,
        pattern,
        ordering,
        |d| d / nc,
        |c, out| {
            out.extend((0..nc).map(|m| nc * c + m));
        },
    )
}

/// The nested-dissection order of the cells of a pattern expanded to its free DOFs, for any
/// numbering: `cell_of(dof)` is a DOF's cell, `dofs_of(cell, out)` appends a cell's DOFs (in the
/// order they are to be eliminated), `ordering` a nested dissection. `(forward, inverse)`,
/// `forward[new] = old` (free indices).
pub(crate) fn cell_dof_permutation(
    tess: &Tessellation,
    pattern: &Pattern,
    ordering: FillOrdering,
    cell_of: impl Fn(u32) -> u32 + Sync,
    dofs_of: impl Fn(u32, &mut Vec<u32>),
) -> (Vec<u32>, Vec<u32>) {
    let (gptr, gadj) = crate::ordering::cell_graph(
        tess.cell_count(),
        cell_of,
        pattern.block_ptr(),
        pattern.block_dofs(),
    );
    let cells = crate::ordering::nested_dissection_cells(
        tess,
        &gptr,
        &gadj,
        ordering == FillOrdering::NestedDissectionCover,
    );
    drop((gptr, gadj));
    let mut fwd = Vec::with_capacity(pattern.n_free);
    let mut buf = Vec::new();
    for c in cells {
        buf.clear();
        dofs_of(c, &mut buf);
        for &d in &buf {
            let f = pattern.free_index[d as usize];
            if f != u32::MAX {
                fwd.push(f);
            }
        }
    }
    assert_eq!(
        fwd.len(),
        pattern.n_free,
        "every free DOF belongs to one cell"
    );
    let mut inv = vec![0u32; fwd.len()];
    for (new, &old) in fwd.iter().enumerate() {
        inv[old as usize] = new as u32;
    }
    (fwd, inv)
}

/// Which linear system a static solve factorizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverForm {
    /// The assembled stiffness $\mathbf K$ (Cholesky, or LU for a non-symmetric kinematics).
    Assembled,
    /// The quasi-definite augmented form of [`augmented`] ($\mathbf L\mathbf D\mathbf L^T$).
    Augmented,
}

impl SolverForm {
    /// `"assembled"` or `"augmented"` (`summary.json`, `phases`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Assembled => "assembled",
            Self::Augmented => "augmented",
        }
    }

    /// The default form for a kinematics and a law: augmented where it applies (a symmetric
    /// kinematics with outer-product blocks, every coefficient positive: the RBSM with
    /// $\lambda > 0$), assembled otherwise.
    pub fn default_for<K: Kinematics + ?Sized>(
        kin: &K,
        tess: &Tessellation,
        law: &ElasticLaw,
    ) -> Self {
        let outer = kin.outer_product_blocks(tess);
        if kin.symmetry() != Symmetry::Symmetric || outer.is_empty() {
            return Self::Assembled;
        }
        let positive = outer.into_par_iter().all(|b| {
            let mut dofs = Vec::new();
            kin.block_dofs_into(tess, b, &mut dofs);
            let mut g = vec![0.0; dofs.len()];
            let c = kin.outer_product_into(tess, law, b, &mut g);
            c.is_finite() && c > 0.0
        });
        if positive {
            Self::Augmented
        } else {
            Self::Assembled
        }
    }
}

/// A static solver in either form: [`StaticSolver::try_new`] chooses the form
/// ([`SolverForm::default_for`]), so the kinematics only declares its blocks.
#[derive(Debug)]
pub enum StaticSolver {
    /// The assembled stiffness.
    Assembled(LinearSolver),
    /// The quasi-definite augmented form.
    Augmented(AugmentedSolver),
}

impl StaticSolver {
    /// The solver in the default form for `kin` and `law`.
    ///
    /// # Errors
    /// As [`LinearSolver::try_new`].
    pub fn try_new<K: Kinematics + ?Sized>(
        kin: &K,
        tess: &Tessellation,
        law: &ElasticLaw,
        bcs: &BoundaryConditions,
        ordering: FillOrdering,
    ) -> Result<Self, SolverError> {
        let form = SolverForm::default_for(kin, tess, law);
        Self::try_new_with_form(kin, tess, bcs, ordering, form)
    }

    /// The solver in a given form.
    ///
    /// # Errors
    /// As [`LinearSolver::try_new`] and [`AugmentedSolver::try_new`].
    pub fn try_new_with_form<K: Kinematics + ?Sized>(
        kin: &K,
        tess: &Tessellation,
        bcs: &BoundaryConditions,
        ordering: FillOrdering,
        form: SolverForm,
    ) -> Result<Self, SolverError> {
        Ok(match form {
            SolverForm::Assembled => {
                Self::Assembled(LinearSolver::try_new(kin, tess, bcs, ordering)?)
            }
            SolverForm::Augmented => {
                Self::Augmented(AugmentedSolver::try_new(kin, tess, bcs, ordering)?)
            }
        })
    }

    /// The form.
    pub fn form(&self) -> SolverForm {
        match self {
            Self::Assembled(_) => SolverForm::Assembled,
            Self::Augmented(_) => SolverForm::Augmented,
        }
    }

    /// Number of free DOFs of the kinematics.
    pub fn free_dofs(&self) -> usize {
        match self {
            Self::Assembled(s) => s.pattern().n_free,
            Self::Augmented(s) => s.free_dofs(),
        }
    }

    /// Order of the factorized matrix (free DOFs, plus the multipliers of the augmented form).
    pub fn order(&self) -> usize {
        match self {
            Self::Assembled(s) => s.pattern().n_free,
            Self::Augmented(s) => s.pattern().n_free,
        }
    }

    /// Stored entries of the factorized matrix (lower triangle if symmetric).
    pub fn matrix_entries(&self) -> usize {
        match self {
            Self::Assembled(s) => s.pattern().nnz(),
            Self::Augmented(s) => s.pattern().nnz(),
        }
    }

    /// Stored values of the factor (`None` for LU).
    pub fn factor_len(&self) -> Option<usize> {
        match self {
            Self::Assembled(s) => s.factor_len(),
            Self::Augmented(s) => Some(s.factor_len()),
        }
    }

    /// Seconds spent on `pattern` and `order`.
    pub fn timings(&self) -> &[(&'static str, f64)] {
        match self {
            Self::Assembled(s) => s.timings(),
            Self::Augmented(s) => s.timings(),
        }
    }

    /// Assembles, factorizes and solves one load case (see [`LinearSolver::solve`]).
    ///
    /// # Errors
    /// As [`LinearSolver::solve`] and [`AugmentedSolver::solve`].
    pub fn solve<K: Kinematics + ?Sized>(
        &self,
        kin: &K,
        tess: &Tessellation,
        law: &ElasticLaw,
        bcs: &BoundaryConditions,
    ) -> Result<Solution, SolverError> {
        match self {
            Self::Assembled(s) => s.solve(kin, tess, law, bcs),
            Self::Augmented(s) => s.solve(kin, tess, law, bcs),
        }
    }
}

/// Solves the static problem $\mathbf K\mathbf q = \mathbf F^{\rm ext}$ under `bcs`
/// ([`StaticSolver`] in the default form with the default ordering, built and used once).
///
/// # Errors
/// [`SolverError::Unrestrained`] (naming the free rigid modes), [`SolverError::NoFreeDofs`],
/// [`SolverError::Singular`], [`SolverError::Inaccurate`], [`SolverError::Sparse`].
pub fn solve<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    law: &ElasticLaw,
    bcs: &BoundaryConditions,
) -> Result<Solution, SolverError> {
    StaticSolver::try_new(kin, tess, law, bcs, FillOrdering::default())?.solve(kin, tess, law, bcs)
}

/// The CP states of a solution, in the order of [`Kinematics::contact_points`].
pub fn cp_states<K: Kinematics + ?Sized>(
    kin: &K,
    tess: &Tessellation,
    law: &ElasticLaw,
    cps: &[rbsm_kinematics::ContactPoint],
    q: &[f64],
) -> Vec<CpState> {
    cps.par_iter()
        .map(|cp| kin.cp_state(tess, law, cp, q))
        .collect()
}

/// The parallelism of the numeric factorization and the triangular solves: sequential. faer's
/// parallel supernodal Cholesky changes the last bits with the thread count (measured at 3·10^5
/// cells: largest CP error 8.12e-13 with one thread, 8.82e-13 with two), and on two cores it
/// gained nothing measurable; a sequential factorization gives the same bits everywhere.
fn factor_parallelism() -> Par {
    Par::Seq
}
