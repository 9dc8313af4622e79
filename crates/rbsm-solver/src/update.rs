//! Updates of a kept factorization by the blocks that changed since it was computed (the
//! Sherman–Morrison–Woodbury identity), for solvers whose matrix changes a few blocks at a
//! time: the sequentially linear analysis damages one CP per event.
//!
//! Let $\mathbf K_0$ be the factorized free-DOF matrix and $\mathbf b_0$ its right-hand side,
//! $\mathbf x_0 = \mathbf K_0^{-1}\mathbf b_0$. The blocks changed since touch the free DOFs $T$
//! ($t$ of them, $\mathbf E$ the $n_f\times t$ selection): the matrix is
//! $\mathbf A = \mathbf K_0 + \mathbf E\mathbf C\mathbf E^T$, $\mathbf C$ the accumulated change of
//! the blocks on $T$ ($t\times t$, symmetric or not), and the right-hand side
//! $\mathbf b = \mathbf b_0 + \mathbf E\mathbf d$, $\mathbf d$ the change of
//! $-\mathbf K_{fp}\mathbf q_p$ (the prescribed DOFs' coupling) on $T$. With the columns
//! $\mathbf Z = \mathbf K_0^{-1}\mathbf E$ (one solve per DOF when it first enters $T$) and
//! $\mathbf Z_T = \mathbf E^T\mathbf Z$,
//! $$\mathbf A^{-1}\mathbf b = \mathbf w - \mathbf Z\mathbf y,\quad
//! \mathbf w = \mathbf x_0 + \mathbf Z\mathbf d,\quad
//! (\mathbf I + \mathbf C\mathbf Z_T)\,\mathbf y = \mathbf C\,\mathbf E^T\mathbf w,$$
//! a dense $t\times t$ system and one pass over $\mathbf Z$: $O(n_f t + t^3)$ instead of a
//! factorization. The form needs no inverse of $\mathbf C$ (a change that removes a block's
//! stiffness entirely is singular). Its accuracy is that of the kept factor applied to the
//! updated matrix; the caller checks the residual with the kinematics' own internal force,
//! refines, and refactorizes when the update stops converging or $t$ grows past a bound.

use faer::Mat;
use faer::linalg::solvers::{PartialPivLu, SolveCore};
use rbsm_kinematics::DofId;

/// The accumulated change of a kept factorization and what the updated solve needs.
pub(crate) struct FactorUpdate {
    nf: usize,
    /// Free index → slot in `touched` (`u32::MAX` if untouched).
    slot: Vec<u32>,
    /// The touched free indices $T$, in the order they entered.
    touched: Vec<u32>,
    /// $\mathbf Z$, column-major: `z[j * nf + i]`, for the first `z.len() / nf` slots.
    z: Vec<f64>,
    /// $\mathbf Z_T$ row-major ($t\times t$ once every slot has its column).
    zt: Vec<f64>,
    /// $\mathbf C$ row by row: `(slot, value)`.
    c: Vec<Vec<(u32, f64)>>,
    /// $\mathbf d$ per slot.
    d: Vec<f64>,
    /// $\mathbf x_0$ (free DOFs).
    x0: Vec<f64>,
    /// The LU factor of $\mathbf I + \mathbf C\mathbf Z_T$ for the current $\mathbf C$.
    lu: Option<PartialPivLu<f64>>,
}

impl FactorUpdate {
    /// No change yet to the factor whose solution (free DOFs) is `x0`.
    pub(crate) fn new(x0: Vec<f64>) -> Self {
        let nf = x0.len();
        Self {
            nf,
            slot: vec![u32::MAX; nf],
            touched: Vec::new(),
            z: Vec::new(),
            zt: Vec::new(),
            c: Vec::new(),
            d: Vec::new(),
            x0,
            lu: None,
        }
    }

    /// $t$, the touched free DOFs.
    pub(crate) fn len(&self) -> usize {
        self.touched.len()
    }

    fn slot_of(&mut self, free: u32) -> usize {
        let s = self.slot[free as usize];
        if s != u32::MAX {
            return s as usize;
        }
        let s = self.touched.len();
        self.slot[free as usize] = s as u32;
        self.touched.push(free);
        self.c.push(Vec::new());
        self.d.push(0.0);
        s
    }

    /// Adds the change `delta` (row-major, $m\times m$) of one block over its DOFs `dofs`;
    /// `free_index` maps a DOF to its free index (`u32::MAX` if prescribed) and `q_prescribed`
    /// holds the prescribed values of the right-hand side.
    pub(crate) fn add_block(
        &mut self,
        free_index: &[u32],
        dofs: &[DofId],
        delta: &[f64],
        q_prescribed: &[f64],
    ) {
        let m = dofs.len();
        debug_assert_eq!(delta.len(), m * m);
        self.lu = None;
        for (a, da) in dofs.iter().enumerate() {
            let fa = free_index[da.index()];
            if fa == u32::MAX {
                continue;
            }
            let sa = self.slot_of(fa);
            for (b, db) in dofs.iter().enumerate() {
                let v = delta[a * m + b];
                if v == 0.0 {
                    continue;
                }
                let fb = free_index[db.index()];
                if fb == u32::MAX {
                    self.d[sa] -= v * q_prescribed[db.index()];
                    continue;
                }
                let sb = self.slot_of(fb) as u32;
                let row = &mut self.c[sa];
                match row.iter_mut().find(|e| e.0 == sb) {
                    Some(e) => e.1 += v,
                    None => row.push((sb, v)),
                }
            }
        }
    }

    /// The unit right-hand sides of the slots without a column of $\mathbf Z$ yet (column-major,
    /// `nf` values each) and their count; solve them with the kept factor and hand them to
    /// [`FactorUpdate::push_columns`].
    pub(crate) fn pending_columns(&self) -> (Vec<f64>, usize) {
        let done = self.z.len() / self.nf;
        let count = self.touched.len() - done;
        let mut e = vec![0.0; count * self.nf];
        for (j, &f) in self.touched[done..].iter().enumerate() {
            e[j * self.nf + f as usize] = 1.0;
        }
        (e, count)
    }

    /// Appends the solved columns of [`FactorUpdate::pending_columns`].
    pub(crate) fn push_columns(&mut self, columns: &[f64]) {
        self.z.extend_from_slice(columns);
        let t = self.z.len() / self.nf;
        assert_eq!(t, self.touched.len(), "every slot has its column");
        self.zt = vec![0.0; t * t];
        for j in 0..t {
            let col = &self.z[j * self.nf..(j + 1) * self.nf];
            for (i, &f) in self.touched.iter().enumerate() {
                self.zt[i * t + j] = col[f as usize];
            }
        }
        self.lu = None;
    }

    fn z_at(&self, row_slot: usize, col: usize) -> f64 {
        self.zt[row_slot * self.touched.len() + col]
    }

    /// $\mathbf C\mathbf v$ for `v` on the slots.
    fn c_times(&self, v: &[f64]) -> Mat<f64> {
        let t = self.touched.len();
        Mat::from_fn(t, 1, |i, _| {
            self.c[i].iter().map(|&(j, cij)| cij * v[j as usize]).sum()
        })
    }

    /// Factorizes $\mathbf I + \mathbf C\mathbf Z_T$ if the change moved since.
    fn factor(&mut self) {
        if self.lu.is_some() {
            return;
        }
        let t = self.touched.len();
        assert_eq!(self.z.len(), t * self.nf, "every slot has its column");
        // Row i of I + C Z_T: e_i + Σ_k c_ik (row k of Z_T), built row-major.
        let mut rows = vec![0.0; t * t];
        for (i, row) in self.c.iter().enumerate() {
            let mi = &mut rows[i * t..(i + 1) * t];
            mi[i] = 1.0;
            for &(k, cik) in row {
                let zk = &self.zt[k as usize * t..(k as usize + 1) * t];
                for (m, z) in mi.iter_mut().zip(zk) {
                    *m += cik * z;
                }
            }
        }
        let m = Mat::<f64>::from_fn(t, t, |i, j| rows[i * t + j]);
        faer::set_global_parallelism(faer::Par::Seq);
        self.lu = Some(m.partial_piv_lu());
    }

    /// $\mathbf y = (\mathbf I + \mathbf C\mathbf Z_T)^{-1}\mathbf C\,\mathbf v$ for `v` on the slots.
    fn y_of(&mut self, v: &[f64]) -> Mat<f64> {
        self.factor();
        let mut y = self.c_times(v);
        if y.nrows() > 0 {
            self.lu
                .as_ref()
                .expect("just factorized")
                .solve_in_place_with_conj(faer::Conj::No, y.as_mut());
        }
        y
    }

    /// The updated solution $\mathbf A^{-1}\mathbf b$ (free DOFs), overwriting `x`.
    pub(crate) fn solve_into(&mut self, x: &mut [f64]) {
        let t = self.touched.len();
        // w_T = x0_T + Z_T d.
        let w_t: Vec<f64> = (0..t)
            .map(|i| {
                self.x0[self.touched[i] as usize]
                    + (0..t).map(|j| self.z_at(i, j) * self.d[j]).sum::<f64>()
            })
            .collect();
        let y = self.y_of(&w_t);
        // x = x0 + Z (d − y).
        x.copy_from_slice(&self.x0);
        for j in 0..t {
            let a = self.d[j] - y[(j, 0)];
            if a != 0.0 {
                let col = &self.z[j * self.nf..(j + 1) * self.nf];
                for (xi, zi) in x.iter_mut().zip(col) {
                    *xi += a * zi;
                }
            }
        }
    }

    /// Turns `w` $=\mathbf K_0^{-1}\mathbf r$ into $\mathbf A^{-1}\mathbf r$ (a correction of
    /// iterative refinement).
    pub(crate) fn correct(&mut self, w: &mut [f64]) {
        let t = self.touched.len();
        let w_t: Vec<f64> = (0..t).map(|i| w[self.touched[i] as usize]).collect();
        let y = self.y_of(&w_t);
        for j in 0..t {
            let a = y[(j, 0)];
            if a != 0.0 {
                let col = &self.z[j * self.nf..(j + 1) * self.nf];
                for (wi, zi) in w.iter_mut().zip(col) {
                    *wi -= a * zi;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::Solve;

    /// A dense SPD matrix, its change on a few DOFs, and the updated solve against a direct one.
    #[test]
    fn the_updated_solve_is_the_direct_solve_of_the_changed_matrix() {
        let n = 12;
        let k0 = Mat::<f64>::from_fn(n, n, |i, j| {
            if i == j {
                4.0
            } else if i.abs_diff(j) == 1 {
                -1.0
            } else {
                0.0
            }
        });
        // DOF 11 prescribed (q = 0.5), the others free.
        let free_index: Vec<u32> = (0..n as u32)
            .map(|i| if i == 11 { u32::MAX } else { i })
            .collect();
        let nf = n - 1;
        let qp: Vec<f64> = (0..n).map(|i| if i == 11 { 0.5 } else { 0.0 }).collect();
        let b_of =
            |k: &Mat<f64>| Mat::<f64>::from_fn(nf, 1, |i, _| 1.0 + i as f64 - k[(i, 11)] * 0.5);
        let kff = |k: &Mat<f64>| Mat::<f64>::from_fn(nf, nf, |i, j| k[(i, j)]);
        let x0 = kff(&k0).partial_piv_lu().solve(b_of(&k0));
        let mut up = FactorUpdate::new((0..nf).map(|i| x0[(i, 0)]).collect());
        // Two block changes: DOFs (3, 4) softened to zero, and (9, 10, 11) non-symmetrically.
        let mut k = k0.clone();
        let blocks: [(Vec<DofId>, Vec<f64>); 2] = [
            (vec![DofId(3), DofId(4)], vec![-1.0, 1.0, 1.0, -1.0]),
            (
                vec![DofId(9), DofId(10), DofId(11)],
                vec![0.3, -0.2, 0.1, -0.1, 0.5, 0.2, 0.4, 0.0, -0.3],
            ),
        ];
        for (dofs, delta) in &blocks {
            up.add_block(&free_index, dofs, delta, &qp);
            for (a, da) in dofs.iter().enumerate() {
                for (b, db) in dofs.iter().enumerate() {
                    k[(da.index(), db.index())] += delta[a * dofs.len() + b];
                }
            }
        }
        let (mut e, count) = up.pending_columns();
        assert_eq!(count, 4);
        let lu0 = kff(&k0).partial_piv_lu();
        let mut cols = Mat::<f64>::from_fn(nf, count, |i, j| e[j * nf + i]);
        lu0.solve_in_place_with_conj(faer::Conj::No, cols.as_mut());
        for j in 0..count {
            for i in 0..nf {
                e[j * nf + i] = cols[(i, j)];
            }
        }
        up.push_columns(&e);
        let mut x = vec![0.0; nf];
        up.solve_into(&mut x);
        let direct = kff(&k).partial_piv_lu().solve(b_of(&k));
        let err = (0..nf)
            .map(|i| (x[i] - direct[(i, 0)]).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-13, "updated solve off by {err:.3e}");
        // A correction: A⁻¹ r from K0⁻¹ r.
        let r = Mat::<f64>::from_fn(nf, 1, |i, _| (i as f64).sin());
        let mut w: Vec<f64> = {
            let w = lu0.solve(&r);
            (0..nf).map(|i| w[(i, 0)]).collect()
        };
        up.correct(&mut w);
        let direct = kff(&k).partial_piv_lu().solve(&r);
        let err = (0..nf)
            .map(|i| (w[i] - direct[(i, 0)]).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-13, "correction off by {err:.3e}");
    }
}
