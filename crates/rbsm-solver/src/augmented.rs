//! The quasi-definite augmented form: a kinematics' outer-product blocks
//! ([`Kinematics::outer_product_blocks`], the RBSM's volumetric term
//! $\lambda V_I\,\mathbf g_I\mathbf g_I^T$) are not assembled; each keeps a multiplier
//! $\pi_b = c_b\,\mathbf g_b^T\mathbf q$ as an extra unknown, and the solver factorizes
//! $$
//! \begin{bmatrix}\mathbf K_s & \mathbf G^T\\ \mathbf G & -\boldsymbol\Lambda^{-1}\end{bmatrix}
//! \begin{bmatrix}\mathbf q_f\\ \boldsymbol\pi\end{bmatrix} =
//! \begin{bmatrix}\mathbf F_f - \mathbf K_{s,fp}\mathbf q_p\\ -\mathbf G_p\mathbf q_p\end{bmatrix},
//! $$
//! with $\mathbf K_s$ the other blocks (the RBSM's springs and beams), the rows of $\mathbf G$ the
//! $\mathbf g_b^T$ and $\boldsymbol\Lambda = \operatorname{diag}(c_b)$. Eliminating
//! $\boldsymbol\pi$ gives back $(\mathbf K_s + \mathbf G^T\boldsymbol\Lambda\mathbf G)\mathbf q_f$, the
//! assembled stiffness, exactly. Where $\mathbf K_s$ is positive definite on the free DOFs and
//! every $c_b > 0$ the matrix is symmetric quasi-definite, so an $\mathbf L\mathbf D\mathbf L^T$
//! factorization without pivoting exists for every symmetric ordering (Vanderbei 1995); faer's
//! supernodal $\mathbf L\mathbf D\mathbf L^T$ is used on the symbolic analysis of the Cholesky
//! factorization. A $c_b \le 0$ (the RBSM with $\lambda \le 0$, i.e. $\nu \le 0$) is refused with
//! [`SolverError::NotQuasiDefinite`]; [`crate::StaticSolver`] then falls back to the assembled
//! form.
//!
//! Why: an outer-product block couples all its DOFs, so the RBSM's volumetric blocks couple
//! second neighbours, and the nested-dissection separators of the assembled stiffness are two
//! cells wide with 3 DOFs each. The augmented matrix couples first neighbours only (the
//! multiplier of cell $I$ touches the DOFs of $I$ and of its neighbours, and no two of them
//! through it); its separators are one cell wide with 4 DOFs.
//!
//! **Numbering.** The augmented DOFs are the kinematics' DOFs followed by one multiplier per
//! outer-product block, attached to the cell of the block's first DOF (the RBSM: cell $I$'s own
//! block). Each outer-product block enters the pattern as one sub-block per cell it touches: the
//! cell's DOFs of the block and the multiplier (the DOF–DOF part is zero, so it adds no entry the
//! other blocks do not have). The nested dissection orders the cells of this first-neighbour
//! graph and eliminates each cell's DOFs, then its multipliers.
//!
//! **Reuse.** As for [`crate::LinearSolver`]: the pattern and the symbolic analysis are built once
//! by [`AugmentedSolver::try_new`]; [`AugmentedSolver::assemble_with`] takes any values of
//! $\mathbf K_s$ (block by block) and of $\mathbf g_b, c_b$ (e.g. the secant of a damaged RBSM,
//! [`rbsm_kinematics::beam_particle::BeamParticle::volumetric_vector_with`] with the facets'
//! $1-\omega_f$), and [`AugmentedSolver::factorize`] refactorizes numerically.
//!
//! **In the cracking solver.** The sequentially linear analysis (`rbsm_cracking::sequential`,
//! `SequentialOptions::form`) builds one `AugmentedSolver` instead of the
//! [`crate::LinearSolver`] where the secant is symmetric and [`crate::SolverForm::default_for`]
//! is `Augmented`, and assembles the secant with `assemble_with(|b, k|
//! cracking.secant_block_values_into(tess, law, &damage, b, k), |b, g|
//! cracking.rank_one_block(tess, law, &damage, b, g))` (the RBSM's
//! [`rbsm_kinematics::beam_particle::BeamParticle::volumetric_vector_with`] with the facets'
//! $1-\omega_f$, times the cell's stiffness factor), then [`AugmentedSolver::factorize`], keeps
//! the factor across events ([`AugmentedFactor::into_values`],
//! [`AugmentedSolver::factor_from_values`]) and solves with it
//! ([`AugmentedFactor::solve_columns_in_place`]). $\boldsymbol\Lambda$ does not change with
//! damage; $\mathbf K_s$ loses the springs of broken facets, and a cell cut free makes it
//! singular, in both forms. The incremental solver (Newton) stays on the assembled pattern.

use std::ops::Range;

use faer::Side;
use faer::sparse::SymbolicSparseColMatRef;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::{Mat, Par};
use rayon::prelude::*;
use rbsm_geometry::Tessellation;
use rbsm_kinematics::{DofId, Kinematics, Symmetry};
use rbsm_material::ElasticLaw;

use crate::{
    AssembledSystem, BoundaryConditions, FillOrdering, Pattern, Solution, SolverError,
    cell_dof_permutation, checked_solution, restrained_prescribed,
};

/// One cell's share of an outer-product block: `len` DOFs of the block from `start` (in the
/// block's DOF order) and the block's multiplier.
#[derive(Debug, Clone, Copy)]
struct SubBlock {
    outer: u32,
    start: u32,
    len: u32,
}

/// The augmented form's pattern, symbolic analysis and numbering, for one tessellation,
/// kinematics and set of prescribed DOFs (see the [module](self) documentation).
#[derive(Debug)]
pub struct AugmentedSolver {
    pattern: Pattern,
    n_q: usize,
    prescribed: Vec<bool>,
    outer: Range<usize>,
    n_plain: usize,
    sub: Vec<SubBlock>,
    /// Outer block → first sub-block (CSR over `sub`), and → offset of its DOFs in `g`.
    sub_ptr: Vec<u32>,
    g_ptr: Vec<u32>,
    symbolic: Box<SymbolicCholesky<u32>>,
    ordering: FillOrdering,
    timings: Vec<(&'static str, f64)>,
}

impl AugmentedSolver {
    /// Checks the restraint, builds the augmented pattern, the ordering and the symbolic
    /// analysis.
    ///
    /// # Errors
    /// [`SolverError::Unrestrained`], [`SolverError::NoFreeDofs`], [`SolverError::Sparse`];
    /// [`SolverError::NotQuasiDefinite`] for a non-symmetric kinematics.
    pub fn try_new<K: Kinematics + ?Sized>(
        kin: &K,
        tess: &Tessellation,
        bcs: &BoundaryConditions,
        ordering: FillOrdering,
    ) -> Result<Self, SolverError> {
        if kin.symmetry() != Symmetry::Symmetric {
            return Err(SolverError::NotQuasiDefinite {
                detail: format!("kinematics `{}` is not symmetric", kin.id()),
            });
        }
        let prescribed = restrained_prescribed(kin, tess, bcs)?;
        let t = std::time::Instant::now();
        let n_q = kin.dof_count(tess);
        let nc = kin.dof_components().len() as u32;
        let outer = kin.outer_product_blocks(tess);
        let n_outer = outer.len();
        let n_plain = kin.block_count(tess) - n_outer;
        let plain_block = |pb: usize| {
            if pb < outer.start { pb } else { pb + n_outer }
        };
        // The outer blocks' DOFs, flattened, and their per-cell sub-blocks.
        let (g_ptr, g_dofs) = crate::pattern::par_csr(n_outer, |m, buf: &mut Vec<DofId>| {
            kin.block_dofs_into(tess, outer.start + m, buf);
        });
        let g_dofs: Vec<u32> = g_dofs.into_iter().map(|d| d.0).collect();
        let mut sub_ptr = Vec::with_capacity(n_outer + 1);
        let mut sub = Vec::new();
        let mut mult_cell = Vec::with_capacity(n_outer);
        sub_ptr.push(0u32);
        for m in 0..n_outer {
            let set = &g_dofs[g_ptr[m] as usize..g_ptr[m + 1] as usize];
            mult_cell.push(set.first().map_or(0, |&d| d / nc));
            let mut start = 0usize;
            while start < set.len() {
                let cell = set[start] / nc;
                let mut end = start + 1;
                while end < set.len() && set[end] / nc == cell {
                    end += 1;
                }
                sub.push(SubBlock {
                    outer: m as u32,
                    start: start as u32,
                    len: (end - start) as u32,
                });
                start = end;
            }
            sub_ptr.push(sub.len() as u32);
        }
        let n_aug = n_q + n_outer;
        let mut prescribed_aug = prescribed.clone();
        prescribed_aug.resize(n_aug, false);
        let pattern = Pattern::from_blocks(
            n_aug,
            &prescribed_aug,
            true,
            n_plain + sub.len(),
            |pb, buf| {
                if pb < n_plain {
                    kin.block_dofs_into(tess, plain_block(pb), buf);
                } else {
                    let s = sub[pb - n_plain];
                    let base = g_ptr[s.outer as usize] as usize + s.start as usize;
                    buf.clear();
                    buf.extend(
                        g_dofs[base..base + s.len as usize]
                            .iter()
                            .map(|&d| DofId(d)),
                    );
                    buf.push(DofId((n_q + s.outer as usize) as u32));
                }
            },
        );
        drop(g_dofs);
        let t_pattern = crate::phase_end("pattern", t);
        let t = std::time::Instant::now();
        let nf = pattern.n_free;
        let perm = match ordering {
            FillOrdering::Amd => None,
            FillOrdering::NestedDissection | FillOrdering::NestedDissectionCover => {
                // Cell → multipliers (CSR).
                let n_cells = tess.cell_count();
                let mut mptr = vec![0u32; n_cells + 1];
                for &c in &mult_cell {
                    mptr[c as usize + 1] += 1;
                }
                for c in 0..n_cells {
                    mptr[c + 1] += mptr[c];
                }
                let mut pos = mptr[..n_cells].to_vec();
                let mut mults = vec![0u32; n_outer];
                for (m, &c) in mult_cell.iter().enumerate() {
                    mults[pos[c as usize] as usize] = (n_q + m) as u32;
                    pos[c as usize] += 1;
                }
                Some(cell_dof_permutation(
                    tess,
                    &pattern,
                    ordering,
                    |d| {
                        if (d as usize) < n_q {
                            d / nc
                        } else {
                            mult_cell[d as usize - n_q]
                        }
                    },
                    |c, out| {
                        out.extend((0..nc).map(|k| nc * c + k));
                        out.extend_from_slice(
                            &mults[mptr[c as usize] as usize..mptr[c as usize + 1] as usize],
                        );
                    },
                ))
            }
        };
        let sym_ref =
            SymbolicSparseColMatRef::new_checked(nf, nf, &pattern.col_ptr, None, &pattern.row_idx);
        let ord = match &perm {
            None => SymmetricOrdering::Amd,
            Some((fwd, inv)) => {
                SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(fwd, inv, nf))
            }
        };
        let symbolic = Box::new(
            factorize_symbolic_cholesky(
                sym_ref,
                Side::Lower,
                ord,
                CholeskySymbolicParams::default(),
            )
            .map_err(|e| SolverError::Sparse(crate::faer_words(e)))?,
        );
        let t_order = crate::phase_end("order", t);
        Ok(Self {
            pattern,
            n_q,
            prescribed,
            outer,
            n_plain,
            sub,
            sub_ptr,
            g_ptr,
            symbolic,
            ordering,
            timings: vec![t_pattern, t_order],
        })
    }

    /// The augmented pattern (the kinematics' DOFs, then the multipliers).
    pub fn pattern(&self) -> &Pattern {
        &self.pattern
    }

    /// Number of free DOFs of the kinematics (the augmented order less the multipliers).
    pub fn free_dofs(&self) -> usize {
        self.prescribed.iter().filter(|&&p| !p).count()
    }

    /// Number of multipliers (outer-product blocks).
    pub fn multipliers(&self) -> usize {
        self.outer.len()
    }

    /// The fill-reducing ordering in use.
    pub fn ordering(&self) -> FillOrdering {
        self.ordering
    }

    /// Stored values of the factor.
    pub fn factor_len(&self) -> usize {
        self.symbolic.len_val()
    }

    /// Seconds spent on `pattern` and `order` (ordering plus symbolic analysis).
    pub fn timings(&self) -> &[(&'static str, f64)] {
        &self.timings
    }

    /// The symbolic analysis (its permutation, for the tests that pin its bits).
    #[cfg(test)]
    pub(crate) fn symbolic(&self) -> &SymbolicCholesky<u32> {
        &self.symbolic
    }

    /// Assembles the augmented matrix and right-hand side with the kinematics' elastic values.
    ///
    /// # Errors
    /// As [`AugmentedSolver::assemble_with`].
    pub fn assemble<K: Kinematics + ?Sized>(
        &self,
        kin: &K,
        tess: &Tessellation,
        law: &ElasticLaw,
        bcs: &BoundaryConditions,
    ) -> Result<AssembledSystem, SolverError> {
        self.assemble_with(
            |b, k| kin.block_values_into(tess, law, b, k),
            |b, g| kin.outer_product_into(tess, law, b, g),
            bcs,
        )
    }

    /// Assembles the augmented matrix from `fill_plain(block, values)` (the row-major values of
    /// every block that is not an outer product, zeroed: $\mathbf K_s$) and
    /// `fill_outer(block, g) -> c` (the vector $\mathbf g_b$ over the block's DOFs and the
    /// coefficient $c_b$ of each outer-product block), with the kinematics' block numbering. The
    /// right-hand side holds the free DOFs' $\mathbf F_f - \mathbf K_{s,fp}\mathbf q_p$, then the
    /// multipliers' $-\mathbf G_p\mathbf q_p$, in the pattern's free numbering.
    ///
    /// # Errors
    /// [`SolverError::PatternMismatch`]; [`SolverError::NotQuasiDefinite`] if a $c_b$ is not
    /// positive and finite.
    pub fn assemble_with(
        &self,
        fill_plain: impl Fn(usize, &mut [f64]) + Sync,
        fill_outer: impl Fn(usize, &mut [f64]) -> f64 + Sync,
        bcs: &BoundaryConditions,
    ) -> Result<AssembledSystem, SolverError> {
        if bcs.prescribed.len() != self.n_q
            || bcs
                .prescribed
                .iter()
                .zip(&self.prescribed)
                .any(|(a, &b)| a.is_some() != b)
        {
            return Err(SolverError::PatternMismatch);
        }
        let n_outer = self.outer.len();
        let mut g = vec![0.0; *self.g_ptr.last().expect("non-empty") as usize];
        let mut chunks = Vec::with_capacity(n_outer);
        let mut rest = g.as_mut_slice();
        for m in 0..n_outer {
            let (head, tail) = rest.split_at_mut((self.g_ptr[m + 1] - self.g_ptr[m]) as usize);
            chunks.push(head);
            rest = tail;
        }
        let coef: Vec<f64> = chunks
            .into_par_iter()
            .enumerate()
            .map(|(m, gm)| fill_outer(self.outer.start + m, gm))
            .collect();
        if let Some((m, &c)) = coef
            .iter()
            .enumerate()
            .find(|(_, c)| !(c.is_finite() && **c > 0.0))
        {
            return Err(SolverError::NotQuasiDefinite {
                detail: format!(
                    "outer-product block {} has coefficient {c} (it must be positive)",
                    self.outer.start + m
                ),
            });
        }
        let q_prescribed: Vec<f64> = bcs.prescribed.iter().map(|p| p.unwrap_or(0.0)).collect();
        let mut q_aug = q_prescribed.clone();
        q_aug.resize(self.n_q + n_outer, 0.0);
        let mut f_aug = bcs.forces.clone();
        f_aug.resize(self.n_q + n_outer, 0.0);
        let (n_plain, outer_start) = (self.n_plain, self.outer.start);
        let (values, rhs) = self.pattern.assemble_with(
            |pb, k| {
                if pb < n_plain {
                    let b = if pb < outer_start { pb } else { pb + n_outer };
                    fill_plain(b, k);
                } else {
                    let s = self.sub[pb - n_plain];
                    let m = s.outer as usize;
                    let base = self.g_ptr[m] as usize + s.start as usize;
                    let len = s.len as usize;
                    let w = len + 1;
                    for (r, &gr) in g[base..base + len].iter().enumerate() {
                        k[w * r + len] = gr;
                        k[w * len + r] = gr;
                    }
                    if pb - n_plain == self.sub_ptr[m] as usize {
                        k[w * len + len] = -1.0 / coef[m];
                    }
                }
            },
            &q_aug,
            &f_aug,
        );
        Ok(AssembledSystem {
            values,
            rhs,
            q_prescribed,
        })
    }

    /// Factorizes an assembled augmented matrix numerically ($\mathbf L\mathbf D\mathbf L^T$,
    /// sequential, on the kept symbolic analysis).
    ///
    /// # Errors
    /// [`SolverError::Singular`].
    pub fn factorize(&self, system: &AssembledSystem) -> Result<AugmentedFactor<'_>, SolverError> {
        let l_values = crate::cholesky_values(&self.symbolic, &self.pattern, &system.values, true)?;
        Ok(AugmentedFactor {
            solver: self,
            l_values,
        })
    }

    /// Caches where every block entry goes in the matrix values, for repeated assemblies
    /// ([`Pattern::cache_positions`]; the cracking solvers do this).
    pub fn cache_positions(&mut self) {
        self.pattern.cache_positions();
    }

    /// The augmented DOF of the multiplier of kinematics block `block`, if it is an
    /// outer-product block (the kinematics' DOFs are `0..n`, the multipliers follow in block
    /// order); with [`Pattern::free_index`] its free index.
    pub fn multiplier_of(&self, block: usize) -> Option<DofId> {
        self.outer
            .contains(&block)
            .then(|| DofId((self.n_q + block - self.outer.start) as u32))
    }

    /// A factor of this solver from values kept by [`AugmentedFactor::into_values`].
    ///
    /// # Errors
    /// [`SolverError::PatternMismatch`] if the values are not an $\mathbf L\mathbf D\mathbf L^T$
    /// of this solver's symbolic analysis.
    pub fn factor_from_values(
        &self,
        values: crate::FactorValues,
    ) -> Result<AugmentedFactor<'_>, SolverError> {
        match values.0 {
            crate::Numeric::Ldlt(l_values) if l_values.len() == self.symbolic.len_val() => {
                Ok(AugmentedFactor {
                    solver: self,
                    l_values,
                })
            }
            _ => Err(SolverError::PatternMismatch),
        }
    }

    /// The kinematics' DOF vector from an augmented solution `x` (free numbering) and the
    /// prescribed values.
    pub fn dofs_from(&self, x: &[f64], q_prescribed: Vec<f64>) -> Vec<f64> {
        let mut q = q_prescribed;
        crate::scatter(&self.pattern.free_index, &mut q, x);
        q
    }

    /// Assembles, factorizes and solves one load case, and checks the residual with the
    /// kinematics' own internal force (the assembled operator).
    ///
    /// # Errors
    /// [`SolverError::PatternMismatch`], [`SolverError::NotQuasiDefinite`],
    /// [`SolverError::Singular`], [`SolverError::Inaccurate`].
    pub fn solve<K: Kinematics + ?Sized>(
        &self,
        kin: &K,
        tess: &Tessellation,
        law: &ElasticLaw,
        bcs: &BoundaryConditions,
    ) -> Result<Solution, SolverError> {
        let (x, q_prescribed, timings) = crate::timed_solve(
            self.timings.clone(),
            || self.assemble(kin, tess, law, bcs),
            |system| self.factorize(system),
            |factor, x| factor.solve_in_place(x),
        )?;
        let q = self.dofs_from(&x, q_prescribed);
        checked_solution(kin, tess, law, bcs, &self.prescribed, q, timings)
    }
}

/// A numeric $\mathbf L\mathbf D\mathbf L^T$ factorization of the augmented matrix.
#[derive(Debug)]
pub struct AugmentedFactor<'a> {
    solver: &'a AugmentedSolver,
    l_values: Vec<f64>,
}

impl AugmentedFactor<'_> {
    /// The factor's values (for the tests that pin their bits).
    #[cfg(test)]
    pub(crate) fn l_values(&self) -> &[f64] {
        &self.l_values
    }

    /// Overwrites `rhs` (the augmented free numbering: DOFs and multipliers) with the solution.
    pub fn solve_in_place(&self, rhs: &mut [f64]) {
        self.solve_columns_in_place(rhs, 1);
    }

    /// Overwrites `rhs`, `columns` right-hand sides of one value per free augmented DOF each,
    /// stored one after the other, with their solutions (one pass of the factor for all).
    pub fn solve_columns_in_place(&self, rhs: &mut [f64], columns: usize) {
        let nf = self.solver.pattern.n_free;
        assert_eq!(
            rhs.len(),
            nf * columns,
            "one value per free augmented DOF and column"
        );
        if columns == 0 {
            return;
        }
        let mut x = Mat::<f64>::from_fn(nf, columns, |i, j| rhs[j * nf + i]);
        crate::ldlt_solve(&self.solver.symbolic, &self.l_values, &mut x, Par::Seq);
        for (j, col) in rhs.chunks_exact_mut(nf).enumerate() {
            for (i, r) in col.iter_mut().enumerate() {
                *r = x[(i, j)];
            }
        }
    }

    /// The factor's values without the borrow of its solver (to keep it across calls;
    /// [`AugmentedSolver::factor_from_values`]).
    pub fn into_values(self) -> crate::FactorValues {
        crate::FactorValues(crate::Numeric::Ldlt(self.l_values))
    }
}
