//! Fill-reducing orderings for the sparse Cholesky factorization.
//!
//! * [`FillOrdering::Amd`]: faer's approximate minimum degree (the same algorithm as SuiteSparse
//!   AMD), computed inside the symbolic factorization from the matrix graph.
//! * [`FillOrdering::NestedDissection`]: nested dissection by recursive coordinate bisection of
//!   the nuclei. The cells are split at the median of the longer extent of their bounding box; the
//!   cells of one half with a neighbour in the other half (in the *matrix* graph: cells sharing a
//!   stiffness block) form the separator; of nine cut positions between 42 and 58 % of the cells,
//!   on both axes and with the separator on either side, the smallest separator wins. Both parts
//!   are ordered recursively and the separator last, down to leaves of [`ND_LEAF`] cells (the
//!   leaf size hardly matters: 2 to 64 cells changed the factor by 1 % at 10^5 cells). Each cell's
//!   free DOFs stay together.
//!   It needs no graph partitioner, costs $O(n\log n)$, and the geometry gives separators of
//!   $O(\sqrt n)$ cells, the optimal order for planar meshes.
//! * [`FillOrdering::NestedDissectionCover`] (opt-in): the same candidate cuts, but each cut's
//!   separator is a minimum vertex cover of the edges across it (König's theorem on the
//!   bipartite graph of the cut edges: a maximum matching, then the unmatched low-side cells'
//!   alternating reach), cells of both sides mixed, never larger than the one-sided separator;
//!   the smallest cover wins. About 8 % less fill at 10^5 cells, for a costlier ordering.

use std::sync::atomic::AtomicU64;
use std::sync::atomic::Ordering::Relaxed;

use rayon::prelude::*;
use rbsm_geometry::Tessellation;

/// Leaf size of the nested dissection (cells).
pub const ND_LEAF: usize = 16;

/// Which fill-reducing ordering to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FillOrdering {
    /// Approximate minimum degree (faer).
    Amd,
    /// Nested dissection by coordinate bisection of the nuclei (the default: faster end to end
    /// at every size measured, see docs/src/performance.md).
    #[default]
    NestedDissection,
    /// Nested dissection with minimum-vertex-cover separators (per candidate cut, the smallest
    /// set of cells covering every edge across it). Opt-in: the default's permutation is what
    /// the committed results were computed with.
    NestedDissectionCover,
}

/// The cell graph of the matrix: cells that share a block (CSR, sorted neighbours);
/// `cell_of(dof)` is the cell a DOF belongs to.
pub(crate) fn cell_graph(
    n_cells: usize,
    cell_of: impl Fn(u32) -> u32 + Sync,
    block_ptr: &[u32],
    block_dofs: &[u32],
) -> (Vec<u32>, Vec<u32>) {
    use crate::pattern::par_csr;
    let nb = block_ptr.len() - 1;
    // Each block's cells (sorted, once each), in parallel.
    let (bc_ptr, bc) = par_csr(nb, |b, out: &mut Vec<u32>| {
        out.extend(
            block_dofs[block_ptr[b] as usize..block_ptr[b + 1] as usize]
                .iter()
                .map(|&d| cell_of(d)),
        );
        out.sort_unstable();
        out.dedup();
    });
    let block_cells = |b: u32| &bc[bc_ptr[b as usize] as usize..bc_ptr[b as usize + 1] as usize];
    // Cell -> blocks (counting sort; a block is listed once per cell it touches).
    let mut ptr = vec![0u32; n_cells + 1];
    for &x in &bc {
        ptr[x as usize + 1] += 1;
    }
    for k in 0..n_cells {
        ptr[k + 1] += ptr[k];
    }
    let mut pos: Vec<u32> = ptr[..n_cells].to_vec();
    let mut blocks = vec![0u32; ptr[n_cells] as usize];
    for b in 0..nb as u32 {
        for &x in block_cells(b) {
            blocks[pos[x as usize] as usize] = b;
            pos[x as usize] += 1;
        }
    }
    drop(pos);
    // Neighbours, in chunks of cells (flat buffers, concatenated in order).
    par_csr(n_cells, |x, local: &mut Vec<u32>| {
        for &b in &blocks[ptr[x] as usize..ptr[x + 1] as usize] {
            local.extend(block_cells(b).iter().filter(|&&y| y as usize != x));
        }
        local.sort_unstable();
        local.dedup();
    })
}

/// The nested-dissection order of the cells (new position → cell).
///
/// Each part keeps its cells sorted by $x$ and by $y$ (a part is split by filtering both lists,
/// which keeps them sorted, as in a k-d tree), so a split costs $O(n)$. Eighteen cuts are tried
/// per part (both axes, nine positions from 42 to 58 % of the cells); only cells within the
/// longest graph edge of a cut can be adjacent across it, so each candidate separator costs the
/// size of that window. The cut with the smallest one-sided separator (either side) wins. The two
/// halves are independent and are ordered in parallel (`rayon::join`); their orders are
/// concatenated in a fixed order, so the result does not depend on the thread count.
pub(crate) fn nested_dissection_cells(
    tess: &Tessellation,
    gptr: &[u32],
    gadj: &[u32],
    cover: bool,
) -> Vec<u32> {
    let n = tess.cell_count();
    let x = tess.nuclei();
    let lmax = (0..n)
        .into_par_iter()
        .map(|c| {
            gadj[gptr[c] as usize..gptr[c + 1] as usize]
                .iter()
                .map(|&y| (x[c] - x[y as usize]).norm())
                .fold(0.0f64, f64::max)
        })
        .reduce(|| 0.0, f64::max);
    let ctx = NdContext {
        x,
        gptr,
        gadj,
        lmax,
        mark: (0..n).map(|_| AtomicU64::new(0)).collect(),
        next_tag: AtomicU64::new(0),
        cover,
    };
    let sorted = |axis: usize| {
        let mut v: Vec<u32> = (0..n as u32).collect();
        v.par_sort_unstable_by(|&a, &b| ctx.cmp(axis, a, b));
        v
    };
    let (bx, by) = rayon::join(|| sorted(0), || sorted(1));
    let mut order = Vec::with_capacity(n);
    ctx.dissect([bx, by], &mut order);
    order
}

/// Parts smaller than this are split on one thread (their halves in sequence).
const ND_PAR_MIN: usize = 4096;

struct NdContext<'a> {
    x: &'a [rbsm_geometry::Point2],
    gptr: &'a [u32],
    gadj: &'a [u32],
    lmax: f64,
    /// Per cell, the tag of the last set it was put in: a set's membership is one load. Tags are
    /// unique (`next_tag`), and a part only marks its own cells, so the halves processed in
    /// parallel never see each other's sets: the result does not depend on the thread count.
    mark: Vec<AtomicU64>,
    next_tag: AtomicU64,
    /// Minimum-vertex-cover separators ([`FillOrdering::NestedDissectionCover`]).
    cover: bool,
}

impl NdContext<'_> {
    fn coord(&self, axis: usize, c: u32) -> f64 {
        let p = self.x[c as usize];
        if axis == 0 { p.x } else { p.y }
    }

    /// The total order of cells along an axis (coordinate, then id).
    fn cmp(&self, axis: usize, a: u32, b: u32) -> std::cmp::Ordering {
        self.coord(axis, a)
            .total_cmp(&self.coord(axis, b))
            .then(a.cmp(&b))
    }

    fn neighbours(&self, c: u32) -> &[u32] {
        &self.gadj[self.gptr[c as usize] as usize..self.gptr[c as usize + 1] as usize]
    }

    /// Marks `cells` as one new set; returns its tag.
    fn mark_set(&self, cells: &[u32]) -> u64 {
        let tag = self.next_tag.fetch_add(1, Relaxed) + 1;
        for &c in cells {
            self.mark[c as usize].store(tag, Relaxed);
        }
        tag
    }

    fn in_set(&self, c: u32, tag: u64) -> bool {
        self.mark[c as usize].load(Relaxed) == tag
    }

    /// Cells of `inner` with a neighbour in `outer`.
    fn one_sided(&self, inner: &[u32], outer: &[u32]) -> Vec<u32> {
        let tag = self.mark_set(outer);
        inner
            .iter()
            .copied()
            .filter(|&c| self.neighbours(c).iter().any(|&y| self.in_set(y, tag)))
            .collect()
    }

    /// A minimum set of cells covering every edge between the windows `low` and `high` (König:
    /// a maximum matching of the bipartite cut graph by augmenting paths, then the cover
    /// $(L\setminus Z)\cup(R\cap Z)$ with $Z$ the cells reachable from unmatched cells of $L$
    /// along alternating paths).
    fn min_cover(&self, low: &[u32], high: &[u32]) -> Vec<u32> {
        let l = self.one_sided(low, high);
        let mut r = self.one_sided(high, low);
        r.sort_unstable();
        // Cut edges, L index -> R indices (CSR).
        let r_tag = self.mark_set(&r);
        let mut ptr = vec![0usize];
        let mut adj = Vec::new();
        for &c in &l {
            for &y in self.neighbours(c) {
                if self.in_set(y, r_tag) {
                    adj.push(r.binary_search(&y).expect("marked cells are in R"));
                }
            }
            ptr.push(adj.len());
        }
        let edges = |i: usize| &adj[ptr[i]..ptr[i + 1]];
        const FREE: usize = usize::MAX;
        let (mut mate_l, mut mate_r) = (vec![FREE; l.len()], vec![FREE; r.len()]);
        // Augmenting paths by breadth-first search from each unmatched L cell.
        let mut parent = vec![FREE; r.len()];
        let mut seen = vec![usize::MAX; r.len()];
        let mut queue = Vec::new();
        for s in 0..l.len() {
            if let Some(&j) = edges(s).iter().find(|&&j| mate_r[j] == FREE) {
                mate_l[s] = j;
                mate_r[j] = s;
                continue;
            }
            queue.clear();
            queue.push(s);
            let mut head = 0;
            let mut end = FREE;
            'bfs: while head < queue.len() {
                let i = queue[head];
                head += 1;
                for &j in edges(i) {
                    if seen[j] == s {
                        continue;
                    }
                    seen[j] = s;
                    parent[j] = i;
                    if mate_r[j] == FREE {
                        end = j;
                        break 'bfs;
                    }
                    queue.push(mate_r[j]);
                }
            }
            // Flip the path ending at `end`.
            let mut j = end;
            while j != FREE {
                let i = parent[j];
                let next = mate_l[i];
                mate_l[i] = j;
                mate_r[j] = i;
                j = next;
            }
        }
        // Z: alternating reach from the unmatched L cells.
        let mut in_z_l = vec![false; l.len()];
        let mut in_z_r = vec![false; r.len()];
        queue.clear();
        for i in 0..l.len() {
            if mate_l[i] == FREE {
                in_z_l[i] = true;
                queue.push(i);
            }
        }
        while let Some(i) = queue.pop() {
            for &j in edges(i) {
                if !in_z_r[j] {
                    in_z_r[j] = true;
                    let k = mate_r[j];
                    if k != FREE && !in_z_l[k] {
                        in_z_l[k] = true;
                        queue.push(k);
                    }
                }
            }
        }
        let mut cover: Vec<u32> = (0..l.len()).filter(|&i| !in_z_l[i]).map(|i| l[i]).collect();
        cover.extend((0..r.len()).filter(|&j| in_z_r[j]).map(|j| r[j]));
        cover
    }

    fn dissect(&self, lists: [Vec<u32>; 2], order: &mut Vec<u32>) {
        let len = lists[0].len();
        if len <= ND_LEAF {
            order.extend_from_slice(&lists[0]);
            return;
        }
        // (axis, mid, separator)
        let mut best: Option<(usize, usize, Vec<u32>)> = None;
        for axis in 0..2 {
            let list = &lists[axis];
            for pct in [42, 44, 46, 48, 50, 52, 54, 56, 58] {
                let mid = (len * pct / 100).clamp(1, len - 1);
                let cut = 0.5 * (self.coord(axis, list[mid - 1]) + self.coord(axis, list[mid]));
                let mut lo = mid;
                while lo > 0 && self.coord(axis, list[lo - 1]) >= cut - self.lmax {
                    lo -= 1;
                }
                let mut hi = mid;
                while hi < len && self.coord(axis, list[hi]) <= cut + self.lmax {
                    hi += 1;
                }
                let low = self.one_sided(&list[lo..mid], &list[mid..hi]);
                let high = self.one_sided(&list[mid..hi], &list[lo..mid]);
                let sep = if self.cover {
                    self.min_cover(&list[lo..mid], &list[mid..hi])
                } else if low.len() <= high.len() {
                    low
                } else {
                    high
                };
                if best.as_ref().is_none_or(|b| sep.len() < b.2.len()) {
                    best = Some((axis, mid, sep));
                }
            }
        }
        let (axis, mid, mut sep) = best.expect("a candidate cut");
        sep.sort_unstable();
        // The low side is the cut list's cells before `mid`; the separator's mark overrides it.
        let low_tag = self.mark_set(&lists[axis][..mid]);
        let sep_tag = self.mark_set(&sep);
        let keep = |c: u32, low: bool| {
            let m = self.mark[c as usize].load(Relaxed);
            if low {
                m == low_tag
            } else {
                m != low_tag && m != sep_tag
            }
        };
        let split = |list: &[u32], low: bool| -> Vec<u32> {
            if len > ND_PAR_MIN {
                list.par_iter().copied().filter(|&c| keep(c, low)).collect()
            } else {
                list.iter().copied().filter(|&c| keep(c, low)).collect()
            }
        };
        let first = [split(&lists[0], true), split(&lists[1], true)];
        let second = [split(&lists[0], false), split(&lists[1], false)];
        drop(lists);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        if len > ND_PAR_MIN {
            rayon::join(
                || self.dissect(first, &mut a),
                || self.dissect(second, &mut b),
            );
        } else {
            self.dissect(first, &mut a);
            self.dissect(second, &mut b);
        }
        order.extend_from_slice(&a);
        order.extend_from_slice(&b);
        order.extend_from_slice(&sep);
    }
}
