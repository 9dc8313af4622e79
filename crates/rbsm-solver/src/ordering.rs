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

use rbsm_geometry::Tessellation;

/// Leaf size of the nested dissection (cells).
pub const ND_LEAF: usize = 16;

/// Which fill-reducing ordering to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FillOrdering {
    /// Approximate minimum degree (faer).
    Amd,
    /// Nested dissection by coordinate bisection of the nuclei (the default: faster end to end
    /// at every size measured, see the README's performance section).
    #[default]
    NestedDissection,
}

/// The cell graph of the matrix: cells that share a block (CSR, sorted neighbours).
pub(crate) fn cell_graph(
    n_cells: usize,
    n_comp: usize,
    block_ptr: &[u32],
    block_dofs: &[u32],
) -> (Vec<u32>, Vec<u32>) {
    // cell -> blocks
    let nb = block_ptr.len() - 1;
    let mut cells_of_block: Vec<Vec<u32>> = Vec::with_capacity(nb);
    for b in 0..nb {
        let mut c: Vec<u32> = block_dofs[block_ptr[b] as usize..block_ptr[b + 1] as usize]
            .iter()
            .map(|&d| d / n_comp as u32)
            .collect();
        c.sort_unstable();
        c.dedup();
        cells_of_block.push(c);
    }
    let mut ptr = vec![0u32; n_cells + 1];
    for c in &cells_of_block {
        for &x in c {
            ptr[x as usize + 1] += 1;
        }
    }
    for k in 0..n_cells {
        ptr[k + 1] += ptr[k];
    }
    let mut pos: Vec<u32> = ptr[..n_cells].to_vec();
    let mut blocks = vec![0u32; ptr[n_cells] as usize];
    for (b, c) in cells_of_block.iter().enumerate() {
        for &x in c {
            blocks[pos[x as usize] as usize] = b as u32;
            pos[x as usize] += 1;
        }
    }
    use rayon::prelude::*;
    let adj: Vec<Vec<u32>> = (0..n_cells)
        .into_par_iter()
        .map(|x| {
            let mut nb: Vec<u32> = blocks[ptr[x] as usize..ptr[x + 1] as usize]
                .iter()
                .flat_map(|&b| cells_of_block[b as usize].iter().copied())
                .filter(|&y| y as usize != x)
                .collect();
            nb.sort_unstable();
            nb.dedup();
            nb
        })
        .collect();
    let mut gptr = Vec::with_capacity(n_cells + 1);
    gptr.push(0u32);
    let mut total = 0u32;
    for a in &adj {
        total += a.len() as u32;
        gptr.push(total);
    }
    let mut gadj = Vec::with_capacity(total as usize);
    for a in adj {
        gadj.extend_from_slice(&a);
    }
    (gptr, gadj)
}

/// The nested-dissection order of the cells (new position → cell).
///
/// Each part keeps its cells sorted by $x$ and by $y$ (a stable filter keeps both orders when a
/// part is split, as in a k-d tree), so a split costs $O(n)$. Eighteen cuts are tried per part (both
/// axes, nine positions from 42 to 58 % of the cells); only cells within the longest graph edge of a cut can
/// be adjacent across it, so each candidate separator costs the size of that window. The cut with
/// the smallest one-sided separator (either side) wins.
pub(crate) fn nested_dissection_cells(tess: &Tessellation, gptr: &[u32], gadj: &[u32]) -> Vec<u32> {
    use rayon::prelude::*;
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
    let coord = |axis: usize, c: u32| {
        if axis == 0 {
            x[c as usize].x
        } else {
            x[c as usize].y
        }
    };
    let sorted = |axis: usize| {
        let mut v: Vec<u32> = (0..n as u32).collect();
        v.par_sort_unstable_by(|&a, &b| coord(axis, a).total_cmp(&coord(axis, b)).then(a.cmp(&b)));
        v
    };
    let mut order = Vec::with_capacity(n);
    let mut mark = vec![0u32; n];
    let mut stamp = 0u32;
    let mut flag = vec![0u8; n];
    enum Task {
        Part([Vec<u32>; 2]),
        Emit(Vec<u32>),
    }
    let mut stack = vec![Task::Part([sorted(0), sorted(1)])];
    while let Some(task) = stack.pop() {
        let lists = match task {
            Task::Emit(s) => {
                order.extend_from_slice(&s);
                continue;
            }
            Task::Part(lists) => lists,
        };
        let len = lists[0].len();
        if len <= ND_LEAF {
            order.extend_from_slice(&lists[0]);
            continue;
        }
        // (separator size, axis, mid, separator on the low side?, separator)
        let mut best: Option<(usize, usize, bool, Vec<u32>)> = None;
        for axis in 0..2 {
            let list = &lists[axis];
            for pct in [42, 44, 46, 48, 50, 52, 54, 56, 58] {
                let mid = (len * pct / 100).clamp(1, len - 1);
                let cut = 0.5 * (coord(axis, list[mid - 1]) + coord(axis, list[mid]));
                let mut lo = mid;
                while lo > 0 && coord(axis, list[lo - 1]) >= cut - lmax {
                    lo -= 1;
                }
                let mut hi = mid;
                while hi < len && coord(axis, list[hi]) <= cut + lmax {
                    hi += 1;
                }
                let mut one_sided = |inner: &[u32], outer: &[u32]| {
                    stamp += 1;
                    for &c in outer {
                        mark[c as usize] = stamp;
                    }
                    inner
                        .iter()
                        .copied()
                        .filter(|&c| {
                            gadj[gptr[c as usize] as usize..gptr[c as usize + 1] as usize]
                                .iter()
                                .any(|&y| mark[y as usize] == stamp)
                        })
                        .collect::<Vec<u32>>()
                };
                let low = one_sided(&list[lo..mid], &list[mid..hi]);
                let high = one_sided(&list[mid..hi], &list[lo..mid]);
                let (on_low, sep) = if low.len() <= high.len() {
                    (true, low)
                } else {
                    (false, high)
                };
                if best.as_ref().is_none_or(|b| sep.len() < b.3.len()) {
                    best = Some((axis, mid, on_low, sep));
                }
            }
        }
        let (axis, mid, _, mut sep) = best.expect("a candidate cut");
        for (k, &c) in lists[axis].iter().enumerate() {
            flag[c as usize] = u8::from(k >= mid);
        }
        for &c in &sep {
            flag[c as usize] = 2;
        }
        let split = |list: &Vec<u32>, side: u8| {
            list.iter()
                .copied()
                .filter(|&c| flag[c as usize] == side)
                .collect::<Vec<u32>>()
        };
        let first = [split(&lists[0], 0), split(&lists[1], 0)];
        let second = [split(&lists[0], 1), split(&lists[1], 1)];
        sep.sort_unstable();
        stack.push(Task::Emit(sep));
        stack.push(Task::Part(second));
        stack.push(Task::Part(first));
    }
    order
}
