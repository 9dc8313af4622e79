//! Fill-reducing orderings for the sparse Cholesky factorization.
//!
//! * [`FillOrdering::Amd`]: faer's approximate minimum degree (the same algorithm as SuiteSparse
//!   AMD), computed inside the symbolic factorization from the matrix graph.
//! * [`FillOrdering::NestedDissection`]: nested dissection by recursive coordinate bisection of
//!   the nuclei. The cells are split at the median of the longer extent of their bounding box; the
//!   cells of the first half with a neighbour in the second half (in the *matrix* graph: cells
//!   sharing a stiffness block) form the separator. Both halves are ordered recursively and the
//!   separator last, down to leaves of [`ND_LEAF`] cells. Each cell's free DOFs stay together.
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
pub(crate) fn nested_dissection_cells(tess: &Tessellation, gptr: &[u32], gadj: &[u32]) -> Vec<u32> {
    let n = tess.cell_count();
    let mut cells: Vec<u32> = (0..n as u32).collect();
    let mut order = Vec::with_capacity(n);
    let mut mark = vec![0u32; n];
    let mut stamp = 0u32;
    let x = tess.nuclei();
    // Explicit stack of tasks: Part(range of a working buffer) or Emit(separator cells).
    enum Task {
        Part(Vec<u32>),
        Emit(Vec<u32>),
    }
    let mut stack = vec![Task::Part(std::mem::take(&mut cells))];
    while let Some(task) = stack.pop() {
        match task {
            Task::Emit(s) => order.extend_from_slice(&s),
            Task::Part(mut part) => {
                if part.len() <= ND_LEAF {
                    order.extend_from_slice(&part);
                    continue;
                }
                let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
                for &c in &part {
                    let p = x[c as usize];
                    lo = [lo[0].min(p.x), lo[1].min(p.y)];
                    hi = [hi[0].max(p.x), hi[1].max(p.y)];
                }
                let axis = usize::from(hi[1] - lo[1] > hi[0] - lo[0]);
                let key = |c: &u32| {
                    let p = x[*c as usize];
                    (if axis == 0 { p.x } else { p.y }, *c)
                };
                let mid = part.len() / 2;
                part.select_nth_unstable_by(mid, |a, b| {
                    let (ka, kb) = (key(a), key(b));
                    ka.0.total_cmp(&kb.0).then(ka.1.cmp(&kb.1))
                });
                let second: Vec<u32> = part[mid..].to_vec();
                stamp += 1;
                for &c in &second {
                    mark[c as usize] = stamp;
                }
                let mut first = Vec::with_capacity(mid);
                let mut sep = Vec::new();
                for &c in &part[..mid] {
                    let nbrs = &gadj[gptr[c as usize] as usize..gptr[c as usize + 1] as usize];
                    if nbrs.iter().any(|&y| mark[y as usize] == stamp) {
                        sep.push(c);
                    } else {
                        first.push(c);
                    }
                }
                sep.sort_unstable();
                // Processed in stack order: first, then second, then the separator.
                stack.push(Task::Emit(sep));
                stack.push(Task::Part(second));
                stack.push(Task::Part(first));
            }
        }
    }
    order
}
