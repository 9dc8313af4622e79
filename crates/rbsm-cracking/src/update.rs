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
//! factorization. A column of $\mathbf E$ may also be a sparse vector instead of a DOF (a
//! *vector slot*): a block of the form $\alpha\mathbf g\mathbf g^T$ whose $\mathbf g$ changes
//! only on DOFs already touched, $\mathbf g = \mathbf g_0 + \boldsymbol\delta$, changes by
//! $\alpha(\mathbf g_0\boldsymbol\delta^T + \boldsymbol\delta\mathbf g_0^T + \boldsymbol\delta\boldsymbol\delta^T)$:
//! one slot for $\mathbf g_0$ instead of every DOF it spans. The form needs no inverse of $\mathbf C$ (a change that removes a block's
//! stiffness entirely is singular). Its accuracy is that of the kept factor applied to the
//! updated matrix; the caller checks the residual with the kinematics' own internal force,
//! refines, and refactorizes when the update stops converging or $t$ grows past a bound.

use faer::Mat;
use faer::linalg::solvers::{PartialPivLu, SolveCore};
use rbsm_kinematics::DofId;

use rbsm_solver::selected::Forward;

/// The accumulated change of a kept factorization and what the updated solve needs.
pub(crate) struct FactorUpdate {
    nf: usize,
    /// Free index → slot in `touched` (`u32::MAX` if untouched).
    slot: Vec<u32>,
    /// The slots in the order they entered: a touched free index, or (`u32::MAX`) a vector.
    touched: Vec<u32>,
    /// A vector slot's free entries `(free index, value)` (empty for a DOF slot).
    vectors: Vec<Vec<(u32, f64)>>,
    /// The vector slot of a rank-one block, and its $\mathbf g_0$ over the block's DOFs.
    rank_one: std::collections::HashMap<usize, (usize, Vec<f64>)>,
    /// $\mathbf Z$, column-major: `z[j * nf + i]`, for the first `z.len() / nf` slots (full
    /// columns), or nothing (forward halves).
    z: Vec<f64>,
    /// The forward halves $\mathbf s_j = \mathbf L^{-1}\mathbf P\mathbf e_j$ of the slots that
    /// have them, if the kept factor offers sparse forward solves
    /// ([`rbsm_solver::selected`]): then $\mathbf Z$ is never formed, $\mathbf Z_T = \mathbf S^T\mathbf S$
    /// and a solution costs one backward half-solve.
    forward: Option<Vec<Forward>>,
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
    /// Seconds since the last [`FactorUpdate::take_seconds`]: the capacitance system (formed,
    /// factorized, solved), the panel $\mathbf Z_T$ of new slots, the combinations of slots.
    seconds: [f64; 3],
}

impl FactorUpdate {
    /// No change yet to the factor whose solution (free DOFs) is `x0`; `forward`: the slots
    /// get forward halves ([`FactorUpdate::pending_rhs`]) instead of full columns
    /// ([`FactorUpdate::pending_columns`]).
    pub(crate) fn new(x0: Vec<f64>, forward: bool) -> Self {
        let nf = x0.len();
        Self {
            nf,
            slot: vec![u32::MAX; nf],
            touched: Vec::new(),
            vectors: Vec::new(),
            rank_one: Default::default(),
            z: Vec::new(),
            forward: forward.then(Vec::new),
            zt: Vec::new(),
            c: Vec::new(),
            d: Vec::new(),
            x0,
            lu: None,
            seconds: [0.0; 3],
        }
    }

    /// The seconds spent since the last call on the capacitance system, on the panel
    /// $\mathbf Z_T$ of new slots and on combining the slots' columns or forward halves; resets
    /// them.
    pub(crate) fn take_seconds(&mut self) -> [f64; 3] {
        std::mem::take(&mut self.seconds)
    }

    /// $t$, the slots (touched free DOFs and vectors).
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
        self.push_slot(free, Vec::new());
        s
    }

    fn push_slot(&mut self, free: u32, vector: Vec<(u32, f64)>) {
        self.touched.push(free);
        self.vectors.push(vector);
        self.c.push(Vec::new());
        self.d.push(0.0);
    }

    /// $\mathbf u_i^T\mathbf v$ for slot `i` and a free-DOF vector `v`.
    fn project(&self, i: usize, v: &[f64]) -> f64 {
        match self.touched[i] {
            u32::MAX => self.vectors[i]
                .iter()
                .map(|&(k, a)| a * v[k as usize])
                .sum(),
            f => v[f as usize],
        }
    }

    /// Adds `v` to $\mathbf C$ at `(row, col)` (slots).
    fn add_c(&mut self, row: usize, col: usize, v: f64) {
        let row = &mut self.c[row];
        match row.iter_mut().find(|e| e.0 == col as u32) {
            Some(e) => e.1 += v,
            None => row.push((col as u32, v)),
        }
    }

    /// The change of a rank-one block $\alpha\mathbf g\mathbf g^T$ over `dofs` from `g_old` to
    /// `g_new`; `false` (nothing added) if $\mathbf g$ moved outside the DOFs already touched
    /// or the block's first $\mathbf g_0$ (the caller adds the block's full change instead).
    pub(crate) fn add_rank_one(
        &mut self,
        free_index: &[u32],
        block: usize,
        dofs: &[DofId],
        alpha: f64,
        g_old: &[f64],
        g_new: &[f64],
        q_prescribed: &[f64],
    ) -> bool {
        let m = dofs.len();
        let (slot, g0) = match self.rank_one.get(&block) {
            Some((slot, g0)) => (*slot, g0.clone()),
            None => {
                // g_old is the block's vector at the factorization (its first change).
                let entries = dofs
                    .iter()
                    .zip(g_old)
                    .filter(|&(d, &a)| free_index[d.index()] != u32::MAX && a != 0.0)
                    .map(|(d, &a)| (free_index[d.index()], a))
                    .collect();
                let slot = self.touched.len();
                self.push_slot(u32::MAX, entries);
                self.rank_one.insert(block, (slot, g_old.to_vec()));
                (slot, g_old.to_vec())
            }
        };
        // The prescribed part of g0 against the prescribed values (the slot's share of −K_fp q_p).
        let g0_p: f64 = dofs
            .iter()
            .zip(&g0)
            .filter(|(d, _)| free_index[d.index()] == u32::MAX)
            .map(|(d, &a)| a * q_prescribed[d.index()])
            .sum();
        let delta_old: Vec<f64> = g_old.iter().zip(&g0).map(|(a, b)| a - b).collect();
        let delta_new: Vec<f64> = g_new.iter().zip(&g0).map(|(a, b)| a - b).collect();
        let support: Vec<usize> = (0..m)
            .filter(|&a| delta_old[a] != 0.0 || delta_new[a] != 0.0)
            .collect();
        // Only DOFs already touched (or prescribed) may carry δ: otherwise the slot saves nothing.
        if support.iter().any(|&a| {
            let f = free_index[dofs[a].index()];
            f != u32::MAX && self.slot[f as usize] == u32::MAX
        }) {
            return false;
        }
        self.lu = None;
        // α(g0 δᵀ + δ g0ᵀ + δ δᵀ), new less old, in the coordinates (slot of g0, DOFs of δ).
        for &a in &support {
            let da = delta_new[a] - delta_old[a];
            let fa = free_index[dofs[a].index()];
            let qa = q_prescribed[dofs[a].index()];
            // Row of g0's slot, column a; and row a, column of g0's slot.
            if fa == u32::MAX {
                self.d[slot] -= alpha * da * qa;
            } else {
                let sa = self.slot[fa as usize] as usize;
                self.add_c(slot, sa, alpha * da);
                self.add_c(sa, slot, alpha * da);
                self.d[sa] -= alpha * da * g0_p;
            }
            if fa == u32::MAX {
                continue;
            }
            let sa = self.slot[fa as usize] as usize;
            for &b in &support {
                let v = alpha * (delta_new[a] * delta_new[b] - delta_old[a] * delta_old[b]);
                if v == 0.0 {
                    continue;
                }
                let fb = free_index[dofs[b].index()];
                if fb == u32::MAX {
                    self.d[sa] -= v * q_prescribed[dofs[b].index()];
                } else {
                    let sb = self.slot[fb as usize] as usize;
                    self.add_c(sa, sb, v);
                }
            }
        }
        true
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
                let sb = self.slot_of(fb);
                self.add_c(sa, sb, v);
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
        for j in 0..count {
            let col = &mut e[j * self.nf..(j + 1) * self.nf];
            match self.touched[done + j] {
                u32::MAX => {
                    for &(k, a) in &self.vectors[done + j] {
                        col[k as usize] = a;
                    }
                }
                f => col[f as usize] = 1.0,
            }
        }
        (e, count)
    }

    /// Whether the slots get forward halves instead of full columns.
    pub(crate) fn is_forward(&self) -> bool {
        self.forward.is_some()
    }

    /// The solution of the kept factor, $\mathbf x_0$.
    pub(crate) fn x0(&self) -> &[f64] {
        &self.x0
    }

    /// The right-hand sides $\mathbf e_j$ (sparse, free DOFs) of the slots without a forward
    /// half yet; hand their forward halves to [`FactorUpdate::push_forward`].
    pub(crate) fn pending_rhs(&self) -> Vec<Vec<(u32, f64)>> {
        let done = self.forward.as_ref().map_or(0, Vec::len);
        (done..self.touched.len())
            .map(|j| match self.touched[j] {
                u32::MAX => self.vectors[j].clone(),
                f => vec![(f, 1.0)],
            })
            .collect()
    }

    /// Appends the forward halves of [`FactorUpdate::pending_rhs`] and the entries of
    /// $\mathbf Z_T = \mathbf S^T\mathbf S$ they bring.
    ///
    /// # Panics
    /// If this update keeps full columns.
    pub(crate) fn push_forward(&mut self, halves: Vec<Forward>) {
        if halves.is_empty() {
            return;
        }
        let clock = std::time::Instant::now();
        let s = self.forward.as_mut().expect("an update by forward halves");
        let old = s.len();
        s.extend(halves);
        let t = s.len();
        assert_eq!(t, self.touched.len(), "every slot has its forward half");
        let mut zt = vec![0.0; t * t];
        for i in 0..old {
            zt[i * t..i * t + old].copy_from_slice(&self.zt[i * old..(i + 1) * old]);
        }
        let mut scatter = vec![0.0; self.nf];
        for j in old..t {
            for &(p, v) in &s[j] {
                scatter[p as usize] = v;
            }
            for i in 0..=j {
                let v = rbsm_solver::selected::dot_scattered(&s[i], &scatter);
                zt[i * t + j] = v;
                zt[j * t + i] = v;
            }
            for &(p, _) in &s[j] {
                scatter[p as usize] = 0.0;
            }
        }
        self.zt = zt;
        self.lu = None;
        self.seconds[1] += clock.elapsed().as_secs_f64();
    }

    /// $\sum_j a_j\mathbf s_j$ (dense, the permuted space) for `a` on the slots.
    fn combine_forward(&mut self, a: impl Fn(usize) -> f64) -> Vec<f64> {
        let clock = std::time::Instant::now();
        let s = self.forward.as_ref().expect("an update by forward halves");
        let mut out = vec![0.0; self.nf];
        for (j, sj) in s.iter().enumerate() {
            let aj = a(j);
            if aj != 0.0 {
                for &(p, v) in sj {
                    out[p as usize] += aj * v;
                }
            }
        }
        self.seconds[2] += clock.elapsed().as_secs_f64();
        out
    }

    /// The forward half of $\mathbf A^{-1}\mathbf b - \mathbf x_0$: the backward half-solve
    /// of the returned vector added to [`FactorUpdate::x0`] is the updated solution.
    pub(crate) fn solve_forward(&mut self) -> Vec<f64> {
        let y = self.capacitance_solution();
        let d = std::mem::take(&mut self.d);
        let out = self.combine_forward(|j| d[j] - y[(j, 0)]);
        self.d = d;
        out
    }

    /// The forward half of $\mathbf K_0^{-1}\mathbf r - \mathbf A^{-1}\mathbf r$ for
    /// `w` $=\mathbf K_0^{-1}\mathbf r$: subtract its backward half-solve from `w`.
    pub(crate) fn correct_forward(&mut self, w: &[f64]) -> Vec<f64> {
        let t = self.touched.len();
        let w_t: Vec<f64> = (0..t).map(|i| self.project(i, w)).collect();
        let y = self.y_of(&w_t);
        self.combine_forward(|j| y[(j, 0)])
    }

    /// $\mathbf y$ of the updated solution.
    fn capacitance_solution(&mut self) -> Mat<f64> {
        let t = self.touched.len();
        // w_T = x0_T + Z_T d.
        let w_t: Vec<f64> = (0..t)
            .map(|i| {
                self.project(i, &self.x0) + (0..t).map(|j| self.z_at(i, j) * self.d[j]).sum::<f64>()
            })
            .collect();
        self.y_of(&w_t)
    }

    /// Appends the solved columns of [`FactorUpdate::pending_columns`].
    pub(crate) fn push_columns(&mut self, columns: &[f64]) {
        self.z.extend_from_slice(columns);
        let t = self.z.len() / self.nf;
        assert_eq!(t, self.touched.len(), "every slot has its column");
        self.zt = vec![0.0; t * t];
        for j in 0..t {
            let col = &self.z[j * self.nf..(j + 1) * self.nf];
            for i in 0..t {
                self.zt[i * t + j] = self.project(i, col);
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
        assert_eq!(self.zt.len(), t * t, "every slot has its column");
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
        let clock = std::time::Instant::now();
        self.factor();
        let mut y = self.c_times(v);
        if y.nrows() > 0 {
            self.lu
                .as_ref()
                .expect("just factorized")
                .solve_in_place_with_conj(faer::Conj::No, y.as_mut());
        }
        self.seconds[0] += clock.elapsed().as_secs_f64();
        y
    }

    /// The updated solution $\mathbf A^{-1}\mathbf b$ (free DOFs), overwriting `x`.
    pub(crate) fn solve_into(&mut self, x: &mut [f64]) {
        let y = self.capacitance_solution();
        let t = self.touched.len();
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

    /// The updated solution $\mathbf A^{-1}\mathbf b$ at the free indices `rows` only
    /// (full columns), written to `out` in their order.
    pub(crate) fn solve_rows_into(&mut self, rows: &[u32], out: &mut [f64]) {
        let y = self.capacitance_solution();
        for (o, &r) in out.iter_mut().zip(rows) {
            *o = self.x0[r as usize];
        }
        for j in 0..self.touched.len() {
            let a = self.d[j] - y[(j, 0)];
            if a != 0.0 {
                let col = &self.z[j * self.nf..(j + 1) * self.nf];
                for (o, &r) in out.iter_mut().zip(rows) {
                    *o += a * col[r as usize];
                }
            }
        }
    }

    /// Turns `w` $=\mathbf K_0^{-1}\mathbf r$ into $\mathbf A^{-1}\mathbf r$ (a correction of
    /// iterative refinement).
    pub(crate) fn correct(&mut self, w: &mut [f64]) {
        let t = self.touched.len();
        let w_t: Vec<f64> = (0..t).map(|i| self.project(i, w)).collect();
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

    /// The tests' system: 12 DOFs, a tridiagonal SPD stiffness, DOF 11 prescribed (q = 0.5), the
    /// others free.
    const N: usize = 12;
    const NF: usize = N - 1;

    fn tridiagonal() -> Mat<f64> {
        Mat::<f64>::from_fn(N, N, |i, j| {
            if i == j {
                4.0
            } else if i.abs_diff(j) == 1 {
                -1.0
            } else {
                0.0
            }
        })
    }

    fn free_index() -> Vec<u32> {
        (0..N as u32)
            .map(|i| if i == 11 { u32::MAX } else { i })
            .collect()
    }

    fn prescribed() -> Vec<f64> {
        (0..N).map(|i| if i == 11 { 0.5 } else { 0.0 }).collect()
    }

    /// The free DOFs' right-hand side: a load less the prescribed DOF's column.
    fn b_of(k: &Mat<f64>) -> Mat<f64> {
        Mat::<f64>::from_fn(NF, 1, |i, _| 1.0 + i as f64 - k[(i, 11)] * 0.5)
    }

    fn kff(k: &Mat<f64>) -> Mat<f64> {
        Mat::<f64>::from_fn(NF, NF, |i, j| k[(i, j)])
    }

    /// Solves the pending columns with the unchanged factor `lu0` and hands them back.
    fn push_solved(up: &mut FactorUpdate, lu0: &faer::linalg::solvers::PartialPivLu<f64>) {
        let (mut e, count) = up.pending_columns();
        let mut cols = Mat::<f64>::from_fn(NF, count, |i, j| e[j * NF + i]);
        lu0.solve_in_place_with_conj(faer::Conj::No, cols.as_mut());
        for j in 0..count {
            for i in 0..NF {
                e[j * NF + i] = cols[(i, j)];
            }
        }
        up.push_columns(&e);
    }

    /// The updated solve against a direct solve of the changed matrix `k`.
    fn assert_solves(up: &mut FactorUpdate, k: &Mat<f64>) {
        let mut x = vec![0.0; NF];
        up.solve_into(&mut x);
        let direct = kff(k).partial_piv_lu().solve(b_of(k));
        let err = (0..NF)
            .map(|i| (x[i] - direct[(i, 0)]).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-13, "updated solve off by {err:.3e}");
    }

    /// A dense SPD matrix, its change on a few DOFs, and the updated solve against a direct one.
    #[test]
    fn the_updated_solve_is_the_direct_solve_of_the_changed_matrix() {
        let k0 = tridiagonal();
        let (free_index, nf, qp) = (free_index(), NF, prescribed());
        let x0 = kff(&k0).partial_piv_lu().solve(b_of(&k0));
        let mut up = FactorUpdate::new((0..nf).map(|i| x0[(i, 0)]).collect(), false);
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
        assert_eq!(up.pending_columns().1, 4);
        let lu0 = kff(&k0).partial_piv_lu();
        push_solved(&mut up, &lu0);
        assert_solves(&mut up, &k);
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

    /// A rank-one block α g gᵀ tracked by its vector: g changes on touched DOFs (and a
    /// prescribed one) over two events; the updated solve is the direct one.
    #[test]
    fn a_rank_one_block_is_tracked_by_one_vector() {
        let mut k = tridiagonal();
        let (free_index, nf, qp) = (free_index(), NF, prescribed());
        let dofs = [DofId(2), DofId(3), DofId(4), DofId(7), DofId(11)];
        let alpha = 0.7;
        let g0 = [0.3, -0.5, 0.2, 0.4, 0.6];
        let add_outer = |k: &mut Mat<f64>, g: &[f64], sign: f64| {
            for (a, da) in dofs.iter().enumerate() {
                for (b, db) in dofs.iter().enumerate() {
                    k[(da.index(), db.index())] += sign * alpha * g[a] * g[b];
                }
            }
        };
        add_outer(&mut k, &g0, 1.0);
        let lu0 = kff(&k).partial_piv_lu();
        let x0 = lu0.solve(b_of(&k));
        let mut up = FactorUpdate::new((0..nf).map(|i| x0[(i, 0)]).collect(), false);
        // A DOF block on 3, 4 and the prescribed 11 touches them; then g moves there, twice.
        let dof_block = [DofId(3), DofId(4)];
        let delta = [-0.5, 0.2, 0.2, -0.3];
        up.add_block(&free_index, &dof_block, &delta, &qp);
        for (a, da) in dof_block.iter().enumerate() {
            for (b, db) in dof_block.iter().enumerate() {
                k[(da.index(), db.index())] += delta[2 * a + b];
            }
        }
        let g1 = [0.3, -0.4, 0.1, 0.4, 0.5];
        let g2 = [0.3, -0.2, 0.15, 0.4, 0.45];
        for (old, new) in [(&g0, &g1), (&g1, &g2)] {
            assert!(up.add_rank_one(&free_index, 9, &dofs, alpha, old, new, &qp));
            add_outer(&mut k, old, -1.0);
            add_outer(&mut k, new, 1.0);
        }
        // g moving onto an untouched DOF (2) is refused.
        let g3 = [0.31, -0.2, 0.15, 0.4, 0.45];
        assert!(!up.add_rank_one(&free_index, 9, &dofs, alpha, &g2, &g3, &qp));
        assert_eq!(up.pending_columns().1, 3, "two DOFs and one vector");
        push_solved(&mut up, &lu0);
        assert_solves(&mut up, &k);
    }
}
