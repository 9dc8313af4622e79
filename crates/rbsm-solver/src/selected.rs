//! Solves with a sparse right-hand side on a Cholesky factor $\mathbf L\mathbf L^T$: the
//! forward half $\mathbf s = \mathbf L^{-1}\mathbf P\mathbf b$ touches only the columns on the
//! paths from $\mathbf b$'s entries to the root of the elimination tree (Gilbert's theorem: the
//! nonzeros of $\mathbf L^{-1}\mathbf b$ are the ancestors of $\mathbf b$'s), on a
//! nested-dissection order the separators above the entries, a small part of the factor; the
//! entries of $\mathbf K^{-1}$ between two such vectors are dot products,
//! $\mathbf b_i^T\mathbf K^{-1}\mathbf b_j = \mathbf s_i^T\mathbf s_j$. The updates of
//! factor updates of `rbsm-cracking` use them so that a DOF entering the update costs a sparse forward solve
//! instead of a full solve, and an updated solution one backward half-solve instead of a pass
//! over full columns.
//!
//! With $\mathbf P\mathbf K\mathbf P^T = \mathbf L\mathbf L^T$ (faer's convention: the permuted
//! vector is $(\mathbf P\mathbf b)_i = b_{\mathrm{fwd}(i)}$), the columns are grouped in
//! *nodes* — the supernodes of a supernodal factor, single columns of a simplicial one — and a
//! node's rows below its diagonal block (its *pattern*) all lie in ancestor nodes, so a forward
//! solve restricted to the reached nodes, in increasing order, is exact.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::SymbolicCholeskyRaw;
use faer::sparse::linalg::cholesky::simplicial::SymbolicSimplicialCholesky;
use faer::sparse::linalg::cholesky::supernodal::{SupernodalLltRef, SymbolicSupernodalCholesky};
use faer::{Mat, Par};

use crate::{Numeric, NumericFactor, SymbolicFactor};

/// A sparse vector of the permuted space: `(position, value)` in increasing position.
pub type Forward = Vec<(u32, f64)>;

/// The columns of a Cholesky factor grouped in nodes: the supernodes of a supernodal factor,
/// single columns of a simplicial one (the diagonal entry first, then the pattern: the same
/// column-major layout as a supernode of one column).
enum Layout<'a> {
    Supernodal(&'a SymbolicSupernodalCholesky<u32>),
    Simplicial(&'a SymbolicSimplicialCholesky<u32>),
}

impl Layout<'_> {
    fn n_nodes(&self) -> usize {
        match self {
            Layout::Supernodal(s) => s.n_supernodes(),
            Layout::Simplicial(s) => s.ncols(),
        }
    }

    /// Node `s`: its first column, its column count, its pattern (rows below its diagonal
    /// block) and where its values start (column-major, `size + pattern.len()` rows).
    fn node(&self, s: usize) -> (usize, usize, &[u32], usize) {
        match self {
            Layout::Supernodal(sup) => {
                let start = sup.supernode_begin()[s] as usize;
                let size = sup.supernode_end()[s] as usize - start;
                (
                    start,
                    size,
                    sup.supernode(s).pattern(),
                    sup.col_ptr_for_val()[s] as usize,
                )
            }
            Layout::Simplicial(sim) => {
                let (b, e) = (sim.col_ptr()[s] as usize, sim.col_ptr()[s + 1] as usize);
                (s, 1, &sim.row_idx()[b + 1..e], b)
            }
        }
    }
}

/// A factor's layout, its values and its inverse permutation (`None`: the identity).
type Parts<'a> = (Layout<'a>, &'a [f64], Option<&'a [u32]>);

/// The parts of a factor, if it is an $\mathbf L\mathbf L^T$.
fn parts<'a>(factor: &'a NumericFactor<'_>) -> Option<Parts<'a>> {
    let (Numeric::Cholesky(values), SymbolicFactor::Cholesky(sym)) =
        (&factor.numeric, &factor.solver.symbolic)
    else {
        return None;
    };
    let layout = match sym.raw() {
        SymbolicCholeskyRaw::Supernodal(s) => Layout::Supernodal(s),
        SymbolicCholeskyRaw::Simplicial(s) => Layout::Simplicial(s),
    };
    Some((layout, values, sym.perm().map(|p| p.arrays().1)))
}

/// The elimination tree of a factor's nodes and the scratch of its sparse forward solves.
pub struct SparseForward {
    /// The node of each permuted column.
    of: Vec<u32>,
    /// Each node's parent (`u32::MAX` at a root).
    parent: Vec<u32>,
    /// A zeroed dense vector of the permuted space, and the nodes' marks.
    work: Vec<f64>,
    mark: Vec<bool>,
}

impl SparseForward {
    /// The tree of `factor`'s symbolic structure; `None` unless `factor` is an
    /// $\mathbf L\mathbf L^T$ (an $\mathbf L\mathbf D\mathbf L^T$ or an LU keep the full
    /// solves).
    pub fn new(factor: &NumericFactor<'_>) -> Option<Self> {
        let (layout, _, _) = parts(factor)?;
        let ns = layout.n_nodes();
        let mut of = Vec::new();
        for s in 0..ns {
            let (_, size, _, _) = layout.node(s);
            of.extend(std::iter::repeat_n(s as u32, size));
        }
        let parent = (0..ns)
            .map(|s| {
                let (_, _, pattern, _) = layout.node(s);
                pattern
                    .iter()
                    .map(|&r| of[r as usize])
                    .min()
                    .unwrap_or(u32::MAX)
            })
            .collect();
        let n = of.len();
        Some(Self {
            of,
            parent,
            work: vec![0.0; n],
            mark: vec![false; ns],
        })
    }

    /// $\mathbf L^{-1}\mathbf P\mathbf b$ for `b` given by its free-DOF entries.
    ///
    /// # Panics
    /// If `factor` is not an $\mathbf L\mathbf L^T$ on the structure this tree was built from.
    pub fn forward(&mut self, factor: &NumericFactor<'_>, b: &[(u32, f64)]) -> Forward {
        let (layout, values, inv) = parts(factor).expect("an LLᵀ");
        let mut reached = Vec::new();
        for &(j, v) in b {
            let p = inv.map_or(j as usize, |inv| inv[j as usize] as usize);
            self.work[p] += v;
            let mut s = self.of[p];
            while s != u32::MAX && !self.mark[s as usize] {
                self.mark[s as usize] = true;
                reached.push(s);
                s = self.parent[s as usize];
            }
        }
        reached.sort_unstable();
        let mut out = Vec::new();
        for &s in &reached {
            let (start, size, pattern, at) = layout.node(s as usize);
            let rows = size + pattern.len();
            let l = &values[at..at + rows * size];
            for c in 0..size {
                let col = &l[c * rows..(c + 1) * rows];
                let xc = self.work[start + c] / col[c];
                self.work[start + c] = xc;
                if xc == 0.0 {
                    continue;
                }
                for r in c + 1..size {
                    self.work[start + r] -= col[r] * xc;
                }
                for (&row, &lv) in pattern.iter().zip(&col[size..]) {
                    self.work[row as usize] -= lv * xc;
                }
            }
        }
        for &s in &reached {
            self.mark[s as usize] = false;
            let (start, size, _, _) = layout.node(s as usize);
            for p in start..start + size {
                out.push((p as u32, self.work[p]));
                self.work[p] = 0.0;
            }
        }
        out
    }

    /// $\mathbf P^T\mathbf L^{-T}\mathbf y$ (free DOFs) for a dense `y` of the permuted space:
    /// the backward half of a solve whose forward half is `y`.
    ///
    /// # Panics
    /// As [`SparseForward::forward`].
    pub fn backward(&self, factor: &NumericFactor<'_>, y: &[f64]) -> Vec<f64> {
        let (layout, values, inv) = parts(factor).expect("an LLᵀ");
        // The solution in the permuted space, then P^T.
        let unpermute = |x: &dyn Fn(usize) -> f64| -> Vec<f64> {
            match inv {
                None => (0..y.len()).map(x).collect(),
                Some(inv) => inv.iter().map(|&p| x(p as usize)).collect(),
            }
        };
        match layout {
            Layout::Supernodal(sup) => {
                // faer's blocked backward solve (a matrix–vector product per supernode).
                let mut m = Mat::<f64>::from_fn(y.len(), 1, |i, _| y[i]);
                let mut mem = MemBuffer::new(sup.solve_in_place_scratch::<f64>(1, Par::Seq));
                SupernodalLltRef::new(sup, values).l_transpose_solve_with_conj(
                    faer::Conj::No,
                    m.as_mut(),
                    Par::Seq,
                    MemStack::new(&mut mem),
                );
                unpermute(&|i| m[(i, 0)])
            }
            Layout::Simplicial(_) => {
                let mut x = y.to_vec();
                backward_by_nodes(&layout, values, &mut x);
                unpermute(&|i| x[i])
            }
        }
    }
}

impl SparseForward {
    /// The nodes on the paths from the free DOFs `free` to the roots of the elimination tree,
    /// in decreasing order: closed under ancestors, what [`SparseForward::backward_on`] needs.
    ///
    /// # Panics
    /// As [`SparseForward::forward`].
    pub fn ancestors(&mut self, factor: &NumericFactor<'_>, free: &[u32]) -> Vec<u32> {
        let (_, _, inv) = parts(factor).expect("an LLᵀ");
        let mut reached = Vec::new();
        for &j in free {
            let p = inv.map_or(j as usize, |inv| inv[j as usize] as usize);
            let mut s = self.of[p];
            while s != u32::MAX && !self.mark[s as usize] {
                self.mark[s as usize] = true;
                reached.push(s);
                s = self.parent[s as usize];
            }
        }
        for &s in &reached {
            self.mark[s as usize] = false;
        }
        reached.sort_unstable_by(|a, b| b.cmp(a));
        reached
    }

    /// The backward half-solve $\mathbf P^T\mathbf L^{-T}\mathbf y$ restricted to `nodes`
    /// ([`SparseForward::ancestors`] of the free DOFs `free`): the values at `free`, written to
    /// `out` in their order, exact because a node's pattern lies in its ancestors. `work` is a
    /// scratch of the permuted space (only `nodes`' columns are written).
    ///
    /// # Panics
    /// As [`SparseForward::forward`].
    pub fn backward_on(
        &self,
        factor: &NumericFactor<'_>,
        y: &[f64],
        nodes: &[u32],
        work: &mut [f64],
        free: &[u32],
        out: &mut [f64],
    ) {
        let (layout, values, inv) = parts(factor).expect("an LLᵀ");
        for &s in nodes {
            let (start, size, pattern, at) = layout.node(s as usize);
            let rows = size + pattern.len();
            let l = &values[at..at + rows * size];
            for c in (0..size).rev() {
                let col = &l[c * rows..(c + 1) * rows];
                let mut v = y[start + c];
                for r in c + 1..size {
                    v -= col[r] * work[start + r];
                }
                for (&row, &lv) in pattern.iter().zip(&col[size..]) {
                    v -= lv * work[row as usize];
                }
                work[start + c] = v / col[c];
            }
        }
        for (o, &j) in out.iter_mut().zip(free) {
            *o = work[inv.map_or(j as usize, |inv| inv[j as usize] as usize)];
        }
    }
}

/// $\mathbf L^{-T}\mathbf x$ in place, node by node (the simplicial factor's backward solve).
fn backward_by_nodes(layout: &Layout<'_>, values: &[f64], x: &mut [f64]) {
    for s in (0..layout.n_nodes()).rev() {
        let (start, size, pattern, at) = layout.node(s);
        let rows = size + pattern.len();
        let l = &values[at..at + rows * size];
        for c in (0..size).rev() {
            let col = &l[c * rows..(c + 1) * rows];
            let mut v = x[start + c];
            for r in c + 1..size {
                v -= col[r] * x[start + r];
            }
            for (&row, &lv) in pattern.iter().zip(&col[size..]) {
                v -= lv * x[row as usize];
            }
            x[start + c] = v / col[c];
        }
    }
}

/// $\mathbf s_a^T\mathbf s_b$ of two forward vectors, `scatter` holding `b` densely.
pub fn dot_scattered(a: &Forward, scatter: &[f64]) -> f64 {
    a.iter().map(|&(p, v)| v * scatter[p as usize]).sum()
}
