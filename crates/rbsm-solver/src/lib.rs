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
//! **Determinism.** Blocks are computed in parallel but collected in block order; every sum runs
//! in a fixed order; the factorization runs sequentially (`Par::Seq`: on two cores faer's parallel
//! sparse Cholesky gains within the noise, and a sequential one gives the same bits on any machine
//! and thread count).

use faer::Side;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, Lu, SymbolicLlt, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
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
    #[error("DOF {component} of cell {cell} is prescribed twice: {first} and {second}")]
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
    #[error("{what} is not finite ({value})")]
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
    /// The factorization failed (a singular or indefinite matrix).
    #[error("the stiffness matrix is singular or not positive definite: {detail}")]
    Singular {
        /// What faer reported.
        detail: String,
    },
    /// The solution is not accurate (relative residual above 1e-6) or not finite.
    #[error("the solve is inaccurate: relative residual {residual:e}")]
    Inaccurate {
        /// $\|\mathbf K\mathbf q - \mathbf F\|/\|\mathbf F\|$.
        residual: f64,
    },
    /// faer could not allocate or build the matrix.
    #[error("sparse matrix error: {0}")]
    Sparse(String),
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

/// Solves the static problem $\mathbf K\mathbf q = \mathbf F^{\rm ext}$ under `bcs`.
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
    let n = kin.dof_count(tess);
    assert_eq!(
        bcs.prescribed.len(),
        n,
        "boundary conditions built for another model"
    );
    let free_modes = free_rigid_modes(kin, tess, &bcs.prescribed);
    if !free_modes.is_empty() {
        return Err(SolverError::Unrestrained {
            rigid_modes: free_modes,
        });
    }
    // Free DOF numbering.
    let mut free_index = vec![u32::MAX; n];
    let mut nf = 0usize;
    for d in 0..n {
        if bcs.prescribed[d].is_none() {
            free_index[d] = nf as u32;
            nf += 1;
        }
    }
    if nf == 0 {
        return Err(SolverError::NoFreeDofs);
    }
    let qp: Vec<f64> = bcs.prescribed.iter().map(|p| p.unwrap_or(0.0)).collect();
    // Blocks in parallel, collected in block order.
    let blocks: Vec<(Vec<rbsm_kinematics::DofId>, Vec<f64>)> = (0..kin.block_count(tess))
        .into_par_iter()
        .map_init(Vec::new, |dofs, b| {
            kin.block_dofs_into(tess, b, dofs);
            let mut vals = vec![0.0; dofs.len() * dofs.len()];
            kin.block_values_into(tess, law, b, &mut vals);
            (dofs.clone(), vals)
        })
        .collect();
    let mut triplets = Vec::new();
    let mut rhs: Vec<f64> = (0..n)
        .filter(|&d| bcs.prescribed[d].is_none())
        .map(|d| bcs.forces[d])
        .collect();
    for (dofs, vals) in &blocks {
        let m = dofs.len();
        for (r, dr) in dofs.iter().enumerate() {
            let fr = free_index[dr.index()];
            if fr == u32::MAX {
                continue;
            }
            for (c, dc) in dofs.iter().enumerate() {
                let v = vals[r * m + c];
                let fc = free_index[dc.index()];
                if fc == u32::MAX {
                    rhs[fr as usize] -= v * qp[dc.index()];
                } else {
                    triplets.push(Triplet::new(fr as usize, fc as usize, v));
                }
            }
        }
    }
    drop(blocks);
    let kff = SparseColMat::<usize, f64>::try_new_from_triplets(nf, nf, &triplets)
        .map_err(|e| SolverError::Sparse(format!("{e:?}")))?;
    drop(triplets);
    faer::set_global_parallelism(faer::Par::Seq);
    let b = faer::Mat::<f64>::from_fn(nf, 1, |i, _| rhs[i]);
    let x = match kin.symmetry() {
        Symmetry::Symmetric => {
            let sym = SymbolicLlt::try_new(kff.symbolic(), Side::Lower)
                .map_err(|e| SolverError::Sparse(format!("{e:?}")))?;
            let llt = Llt::try_new_with_symbolic(sym, kff.as_ref(), Side::Lower).map_err(|e| {
                SolverError::Singular {
                    detail: format!("{e:?}"),
                }
            })?;
            llt.solve(&b)
        }
        Symmetry::NonSymmetric => {
            let sym = SymbolicLu::try_new(kff.symbolic())
                .map_err(|e| SolverError::Sparse(format!("{e:?}")))?;
            let lu = Lu::try_new_with_symbolic(sym, kff.as_ref()).map_err(|e| {
                SolverError::Singular {
                    detail: format!("{e:?}"),
                }
            })?;
            lu.solve(&b)
        }
    };
    // Residual check: a (nearly) singular matrix can factor without error and give garbage.
    let r = &kff * &x - &b;
    let bnorm = b.norm_l2();
    let residual = if bnorm > 0.0 {
        r.norm_l2() / bnorm
    } else {
        r.norm_l2()
    };
    if !residual.is_finite() || residual > 1e-6 {
        return Err(SolverError::Inaccurate { residual });
    }
    let mut q = qp;
    for d in 0..n {
        let f = free_index[d];
        if f != u32::MAX {
            q[d] = x[(f as usize, 0)];
        }
    }
    let mut f_int = vec![0.0; n];
    kin.internal_force_into(tess, law, &q, &mut f_int);
    Ok(Solution {
        q,
        f_int,
        f_ext: bcs.forces.clone(),
        components: kin.dof_components(),
    })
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
