//! The sparsity pattern of the free-DOF stiffness, built once per tessellation, kinematics and
//! constrained-DOF set from the kinematics' block index sets alone, and the parallel assembly of
//! values into it.
//!
//! * **Pattern.** Each free DOF (a column) collects the free DOFs of the blocks that contain it,
//!   sorted and deduplicated locally (a column sees a few dozen candidates): no global sort of
//!   tens of millions of triplets. A symmetric kinematics stores the lower triangle only (rows
//!   $\ge$ the column), which is all the Cholesky factorization reads.
//! * **Deterministic parallel scatter.** Blocks are coloured greedily, in block order, so that no
//!   two blocks of one colour share a DOF. Colours are processed one after the other and the
//!   blocks of a colour in parallel: every matrix entry and right-hand-side entry then receives
//!   its contributions in colour order, whatever the number of threads, so the values are the
//!   same bits on any machine and thread count. (Entries are written through `AtomicU64` holding
//!   `f64` bits; within a colour no two blocks touch the same entry, so these are plain loads and
//!   stores, never contended.)
//! * **Tiles.** A colour's blocks are spread over the whole mesh, so scattering colour after
//!   colour streams the whole matrix once per colour. The assembly therefore runs tile by tile
//!   (a tile: the blocks whose smallest DOF falls in one range of 4096 DOFs), each tile's blocks
//!   in colour order with its entries in cache, the tiles in parallel; only the entries that
//!   blocks of several tiles share wait for a second, colour-by-colour pass. Each entry still
//!   receives its contributions in colour order: the values are the bits of the untiled
//!   assembly (pinned by a test).

use std::sync::atomic::{AtomicU64, Ordering as AtomicOrdering};

use rayon::prelude::*;
use rbsm_geometry::Tessellation;
use rbsm_kinematics::{DofId, Kinematics};
use rbsm_material::ElasticLaw;

/// Items per task of [`par_csr`].
const CSR_CHUNK: usize = 4096;

/// The lists `fill(item, list)` writes (into a cleared buffer) for items `0..n`, computed in
/// parallel over chunks of items and concatenated in item order: `(ptr, flat)` with item `i`'s
/// list at `flat[ptr[i]..ptr[i + 1]]`. Each chunk fills one flat buffer, so the peak holds a few
/// hundred allocations instead of one per item: at 10⁶ cells the one-per-item lists of the
/// block sets and the columns left gigabytes of freed small allocations resident (the allocator
/// keeps them) through the factorization.
pub(crate) fn par_csr<T: Copy + Send>(
    n: usize,
    fill: impl Fn(usize, &mut Vec<T>) + Sync,
) -> (Vec<u32>, Vec<T>) {
    par_csr_with(n, |i, _: &mut (), list| fill(i, list))
}

/// As [`par_csr`], with a scratch state per chunk that `fill(item, state, list)` may keep from
/// one item to the next (items of a chunk come in increasing order, each chunk from a fresh
/// `S::default()`); the lists must not depend on it.
pub(crate) fn par_csr_with<T: Copy + Send, S: Default>(
    n: usize,
    fill: impl Fn(usize, &mut S, &mut Vec<T>) + Sync,
) -> (Vec<u32>, Vec<T>) {
    let chunks: Vec<(Vec<u32>, Vec<T>)> = (0..n.div_ceil(CSR_CHUNK))
        .into_par_iter()
        .map(|ch| {
            let (lo, hi) = (ch * CSR_CHUNK, ((ch + 1) * CSR_CHUNK).min(n));
            let mut lens = Vec::with_capacity(hi - lo);
            let mut flat = Vec::new();
            let mut buf = Vec::new();
            let mut state = S::default();
            for i in lo..hi {
                buf.clear();
                fill(i, &mut state, &mut buf);
                lens.push(u32::try_from(buf.len()).expect("fewer than 2^32 entries per list"));
                flat.extend_from_slice(&buf);
            }
            (lens, flat)
        })
        .collect();
    let total: usize = chunks.iter().map(|c| c.1.len()).sum();
    let mut ptr = Vec::with_capacity(n + 1);
    ptr.push(0u32);
    let mut flat = Vec::with_capacity(total);
    for (lens, part) in chunks {
        for l in lens {
            let last = *ptr.last().expect("non-empty");
            ptr.push(
                last.checked_add(l)
                    .expect("fewer than 2^32 entries in all lists"),
            );
        }
        flat.extend_from_slice(&part);
    }
    (ptr, flat)
}

/// The free-DOF sparsity pattern (CSC, `u32` indices) with the block colouring.
#[derive(Debug, Clone)]
pub struct Pattern {
    /// Number of DOFs of the model.
    pub n_dofs: usize,
    /// Number of free DOFs (the matrix order).
    pub n_free: usize,
    /// Free index of each DOF, `u32::MAX` if prescribed.
    pub free_index: Vec<u32>,
    /// Whether only the lower triangle is stored (symmetric kinematics).
    pub lower_only: bool,
    /// Column pointers (`n_free + 1`).
    pub col_ptr: Vec<u32>,
    /// Row indices, sorted within each column.
    pub row_idx: Vec<u32>,
    /// Block → DOF index sets (CSR).
    block_ptr: Vec<u32>,
    block_dofs: Vec<u32>,
    /// Blocks of each colour, in increasing block order.
    colours: Vec<Vec<u32>>,
    /// The tiled schedule of the assembly ([`Tiles`]).
    tiles: Tiles,
    /// Where each block's stored entries go in the values, block after block in row-major
    /// block order (`u32::MAX` for an entry not stored), if cached ([`Pattern::cache_positions`]).
    positions: Option<(Vec<usize>, Vec<u32>)>,
}

/// DOFs per tile of the assembly (by a block's smallest DOF).
const TILE_DOFS: u32 = 4096;

/// The assembly's schedule in tiles: each block belongs to the tile of its smallest DOF (DOFs
/// follow the cells' Hilbert numbering, so a tile is a compact patch); a DOF is *shared* if its
/// blocks lie in more than one tile. An entry whose row or column is not shared receives all its
/// contributions from the blocks of one tile: each tile sums them, its blocks in colour order,
/// the tiles in parallel, with the tile's entries in cache. The entries of two shared DOFs (and
/// the right-hand side of a shared DOF) are summed afterwards by the blocks that touch a shared
/// DOF, colour after colour as in the untiled assembly. Every entry thus receives its
/// contributions in colour order, as if all blocks were scattered colour by colour: the same bits.
#[derive(Debug, Clone)]
struct Tiles {
    /// Tile → range of `order` (CSR).
    ptr: Vec<u32>,
    /// The blocks of each tile, by colour, then block.
    order: Vec<u32>,
    /// Per DOF: whether its blocks lie in more than one tile.
    shared: Vec<bool>,
    /// Per colour, the blocks with a shared DOF, in block order.
    shared_colours: Vec<Vec<u32>>,
}

impl Tiles {
    fn new(
        n_dofs: usize,
        block_ptr: &[u32],
        block_dofs: &[u32],
        colour_of: &[u8],
        colours: &[Vec<u32>],
    ) -> Self {
        let nb = block_ptr.len() - 1;
        let dofs = |b: usize| &block_dofs[block_ptr[b] as usize..block_ptr[b + 1] as usize];
        let tile_of: Vec<u32> = (0..nb)
            .into_par_iter()
            .map(|b| dofs(b).iter().min().map_or(0, |&d| d / TILE_DOFS))
            .collect();
        let n_tiles = (n_dofs as u32).div_ceil(TILE_DOFS).max(1) as usize;
        // Per DOF, the tile of its first block, and whether another block is elsewhere.
        let mut first = vec![u32::MAX; n_dofs];
        let mut shared = vec![false; n_dofs];
        for b in 0..nb {
            for &d in dofs(b) {
                let f = &mut first[d as usize];
                if *f == u32::MAX {
                    *f = tile_of[b];
                } else if *f != tile_of[b] {
                    shared[d as usize] = true;
                }
            }
        }
        drop(first);
        // Blocks by (tile, colour, block): a counting sort by tile of the blocks taken colour by
        // colour (each colour in block order).
        let mut ptr = vec![0u32; n_tiles + 1];
        for &t in &tile_of {
            ptr[t as usize + 1] += 1;
        }
        for t in 0..n_tiles {
            ptr[t + 1] += ptr[t];
        }
        let mut pos: Vec<u32> = ptr[..n_tiles].to_vec();
        let mut order = vec![0u32; nb];
        for colour in colours {
            for &b in colour {
                let t = tile_of[b as usize] as usize;
                order[pos[t] as usize] = b;
                pos[t] += 1;
            }
        }
        let mut shared_colours = vec![Vec::new(); colours.len()];
        for b in 0..nb {
            if dofs(b).iter().any(|&d| shared[d as usize]) {
                shared_colours[colour_of[b] as usize].push(b as u32);
            }
        }
        Self {
            ptr,
            order,
            shared,
            shared_colours,
        }
    }
}

impl Pattern {
    /// Builds the pattern for the DOFs not marked in `prescribed`, for the kinematics' declared
    /// symmetry.
    pub fn new<K: Kinematics + ?Sized>(kin: &K, tess: &Tessellation, prescribed: &[bool]) -> Self {
        Self::with_symmetry(kin, tess, prescribed, kin.symmetry())
    }

    /// Builds the pattern for a matrix of the given symmetry (a symmetric one stores its lower
    /// triangle): the secant stiffness of a cracking kinematics may be non-symmetric where the
    /// elastic one is not.
    pub fn with_symmetry<K: Kinematics + ?Sized>(
        kin: &K,
        tess: &Tessellation,
        prescribed: &[bool],
        symmetry: rbsm_kinematics::Symmetry,
    ) -> Self {
        Self::from_blocks(
            kin.dof_count(tess),
            prescribed,
            symmetry == rbsm_kinematics::Symmetry::Symmetric,
            kin.block_count(tess),
            |b, buf| kin.block_dofs_into(tess, b, buf),
        )
    }

    /// Builds the pattern of `n_dofs` DOFs (those not marked in `prescribed`) from `nb` blocks
    /// whose DOF sets `block_dofs_into(block, set)` writes (the lower triangle only if
    /// `lower_only`): the kinematics' blocks, or the blocks of another system over the cells
    /// (the quasi-definite augmented form of [`crate::augmented`]).
    pub fn from_blocks(
        n_dofs: usize,
        prescribed: &[bool],
        lower_only: bool,
        nb: usize,
        block_dofs_into: impl Fn(usize, &mut Vec<DofId>) + Sync,
    ) -> Self {
        assert_eq!(prescribed.len(), n_dofs, "one flag per DOF");
        let mut free_index = vec![u32::MAX; n_dofs];
        let mut n_free = 0u32;
        for d in 0..n_dofs {
            if !prescribed[d] {
                free_index[d] = n_free;
                n_free += 1;
            }
        }
        let n_free = n_free as usize;

        // Block index sets, in parallel, flattened in block order.
        let (block_ptr, block_dofs) = par_csr(nb, &block_dofs_into);
        let block_dofs: Vec<u32> = block_dofs.into_iter().map(|d| d.0).collect();
        let total = block_dofs.len();

        // DOF → blocks (counting sort keeps block order within a DOF).
        let mut dof_ptr = vec![0u32; n_dofs + 1];
        for &d in &block_dofs {
            dof_ptr[d as usize + 1] += 1;
        }
        for d in 0..n_dofs {
            dof_ptr[d + 1] += dof_ptr[d];
        }
        let mut pos: Vec<u32> = dof_ptr[..n_dofs].to_vec();
        let mut dof_blocks = vec![0u32; total];
        for b in 0..nb {
            for &d in &block_dofs[block_ptr[b] as usize..block_ptr[b + 1] as usize] {
                dof_blocks[pos[d as usize] as usize] = b as u32;
                pos[d as usize] += 1;
            }
        }
        drop(pos);

        // Columns: the free DOFs of the blocks around each free DOF.
        let free_dofs: Vec<u32> = (0..n_dofs as u32)
            .filter(|&d| !prescribed[d as usize])
            .collect();
        // A column is the free rows of its DOF's blocks from the column on, sorted. Consecutive
        // DOFs with the same blocks (a cell's DOFs, usually) share the sorted candidates
        // (`state`: the DOF they were gathered for, and them); a lower-triangle column is their
        // tail from the column on. A DOF that shares nothing sorts its lower rows only.
        let blocks_of =
            |d: u32| &dof_blocks[dof_ptr[d as usize] as usize..dof_ptr[d as usize + 1] as usize];
        let gather = |d: u32, min: u32, out: &mut Vec<u32>| {
            for &b in blocks_of(d) {
                for &r in
                    &block_dofs[block_ptr[b as usize] as usize..block_ptr[b as usize + 1] as usize]
                {
                    let fr = free_index[r as usize];
                    if fr != u32::MAX && fr >= min {
                        out.push(fr);
                    }
                }
            }
            out.sort_unstable();
            out.dedup();
        };
        let (col_ptr, row_idx) = par_csr_with(
            free_dofs.len(),
            |k, state: &mut (Option<u32>, Vec<u32>), rows: &mut Vec<u32>| {
                let d = free_dofs[k];
                let col = free_index[d as usize];
                let (last, cand) = state;
                let same = |e: u32| blocks_of(e) == blocks_of(d);
                if !last.is_some_and(same) {
                    if !free_dofs.get(k + 1).is_some_and(|&e| same(e)) {
                        *last = None;
                        gather(d, if lower_only { col } else { 0 }, rows);
                        return;
                    }
                    cand.clear();
                    gather(d, 0, cand);
                    *last = Some(d);
                }
                let from = if lower_only {
                    cand.partition_point(|&r| r < col)
                } else {
                    0
                };
                rows.extend_from_slice(&cand[from..]);
            },
        );
        drop((dof_ptr, dof_blocks, free_dofs));

        // Greedy colouring in block order (a bit mask of used colours per DOF; blocks that find
        // all 128 colours taken go to one extra colour processed sequentially).
        let mut used = vec![0u128; n_dofs];
        let mut colour_of = vec![0u8; nb];
        let mut n_colours = 0usize;
        for b in 0..nb {
            let dofs = &block_dofs[block_ptr[b] as usize..block_ptr[b + 1] as usize];
            let taken = dofs.iter().fold(0u128, |m, &d| m | used[d as usize]);
            let c = (!taken).trailing_zeros() as usize; // 128 when all are taken
            colour_of[b] = c as u8;
            if c < 128 {
                for &d in dofs {
                    used[d as usize] |= 1u128 << c;
                }
            }
            n_colours = n_colours.max(c + 1);
        }
        let mut colours = vec![Vec::new(); n_colours];
        for b in 0..nb {
            colours[colour_of[b] as usize].push(b as u32);
        }
        let tiles = Tiles::new(n_dofs, &block_ptr, &block_dofs, &colour_of, &colours);
        drop(colour_of);
        Self {
            n_dofs,
            n_free,
            free_index,
            lower_only,
            col_ptr,
            row_idx,
            block_ptr,
            block_dofs,
            tiles,
            colours,
            positions: None,
        }
    }

    /// Caches where every block entry goes, so that an assembly scatters without searching the
    /// columns: for the repeated assemblies of an incremental run (on the `rbsm` notched strip
    /// the search was most of the assembly time). Costs 4 bytes per block entry (about 5 MB for
    /// 10⁴ `rbsm` cells); a one-off linear solve does not need it.
    pub fn cache_positions(&mut self) {
        if self.positions.is_some() {
            return;
        }
        let nb = self.block_ptr.len() - 1;
        let mut offsets = Vec::with_capacity(nb + 1);
        offsets.push(0usize);
        for b in 0..nb {
            let m = (self.block_ptr[b + 1] - self.block_ptr[b]) as usize;
            offsets.push(offsets[b] + m * m);
        }
        let mut positions = vec![u32::MAX; offsets[nb]];
        let mut chunks: Vec<&mut [u32]> = Vec::with_capacity(nb);
        let mut rest = positions.as_mut_slice();
        for b in 0..nb {
            let (head, tail) = rest.split_at_mut(offsets[b + 1] - offsets[b]);
            chunks.push(head);
            rest = tail;
        }
        chunks.into_par_iter().enumerate().for_each(|(b, out)| {
            let dofs = &self.block_dofs[self.block_ptr[b] as usize..self.block_ptr[b + 1] as usize];
            let m = dofs.len();
            for (r, &dr) in dofs.iter().enumerate() {
                let fr = self.free_index[dr as usize];
                for (c, &dc) in dofs.iter().enumerate() {
                    let fc = self.free_index[dc as usize];
                    if fr != u32::MAX && fc != u32::MAX && (!self.lower_only || fr >= fc) {
                        out[r * m + c] = self.position(fr, fc) as u32;
                    }
                }
            }
        });
        self.positions = Some((offsets, positions));
    }

    /// Block → DOF pointers (CSR).
    pub fn block_ptr(&self) -> &[u32] {
        &self.block_ptr
    }

    /// Block → DOF indices (CSR).
    pub fn block_dofs(&self) -> &[u32] {
        &self.block_dofs
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Number of block colours (the sequential steps of the assembly).
    pub fn colour_count(&self) -> usize {
        self.colours.len()
    }

    /// Position of entry `(row, col)` (free indices) in `row_idx`.
    #[inline]
    fn position(&self, row: u32, col: u32) -> usize {
        let (a, b) = (
            self.col_ptr[col as usize] as usize,
            self.col_ptr[col as usize + 1] as usize,
        );
        a + self.row_idx[a..b]
            .binary_search(&row)
            .expect("the pattern holds every entry of every block")
    }

    /// Assembles the free-DOF stiffness values and the right-hand side
    /// $\mathbf F_f - \mathbf K_{fp}\mathbf q_p$ (`q` holds the prescribed values; `forces` the nodal
    /// forces, both over all DOFs).
    pub fn assemble<K: Kinematics + ?Sized>(
        &self,
        kin: &K,
        tess: &Tessellation,
        law: &ElasticLaw,
        q: &[f64],
        forces: &[f64],
    ) -> (Vec<f64>, Vec<f64>) {
        self.assemble_with(|b, k| kin.block_values_into(tess, law, b, k), q, forces)
    }

    /// As [`Pattern::assemble`], with the block values from `fill(block, values)` (row-major,
    /// zeroed): e.g. the secant blocks of a damaged model.
    pub fn assemble_with(
        &self,
        fill: impl Fn(usize, &mut [f64]) + Sync,
        q: &[f64],
        forces: &[f64],
    ) -> (Vec<f64>, Vec<f64>) {
        let values: Vec<AtomicU64> = (0..self.nnz()).map(|_| AtomicU64::new(0)).collect();
        let rhs: Vec<AtomicU64> = (0..self.n_dofs)
            .map(|d| {
                AtomicU64::new(
                    if self.free_index[d] == u32::MAX {
                        0.0f64
                    } else {
                        forces[d]
                    }
                    .to_bits(),
                )
            })
            .collect();
        let add = |cell: &AtomicU64, v: f64| {
            let old = f64::from_bits(cell.load(AtomicOrdering::Relaxed));
            cell.store((old + v).to_bits(), AtomicOrdering::Relaxed);
        };
        let shared = &self.tiles.shared;
        // Scatters block `b`'s contributions to the entries of two shared DOFs and the
        // right-hand side of shared DOFs (`late`), or to the others.
        let scatter = |scratch: &mut Vec<f64>, b: u32, late: bool| {
            let dofs = &self.block_dofs
                [self.block_ptr[b as usize] as usize..self.block_ptr[b as usize + 1] as usize];
            let m = dofs.len();
            scratch.clear();
            scratch.resize(m * m, 0.0);
            fill(b as usize, scratch);
            let cached = self
                .positions
                .as_ref()
                .map(|(offsets, p)| &p[offsets[b as usize]..offsets[b as usize + 1]]);
            for (r, &dr) in dofs.iter().enumerate() {
                let fr = self.free_index[dr as usize];
                if fr == u32::MAX {
                    continue;
                }
                let shared_r = shared[dr as usize];
                for (c, &dc) in dofs.iter().enumerate() {
                    let fc = self.free_index[dc as usize];
                    let v = scratch[r * m + c];
                    if fc == u32::MAX {
                        if shared_r == late {
                            add(&rhs[dr as usize], -v * q[dc as usize]);
                        }
                    } else if (shared_r && shared[dc as usize]) != late {
                        continue;
                    } else if let Some(p) = cached {
                        let at = p[r * m + c];
                        if at != u32::MAX {
                            add(&values[at as usize], v);
                        }
                    } else if !self.lower_only || fr >= fc {
                        add(&values[self.position(fr, fc)], v);
                    }
                }
            }
        };
        let tiles = &self.tiles;
        (0..tiles.ptr.len() - 1)
            .into_par_iter()
            .for_each_init(Vec::new, |scratch, t| {
                for &b in &tiles.order[tiles.ptr[t] as usize..tiles.ptr[t + 1] as usize] {
                    scatter(scratch, b, false);
                }
            });
        for (k, colour) in tiles.shared_colours.iter().enumerate() {
            if k == 128 {
                // Blocks that did not fit the colour masks: sequential, in block order.
                let mut scratch = Vec::new();
                colour.iter().for_each(|&b| scatter(&mut scratch, b, true));
            } else {
                colour
                    .par_iter()
                    .for_each_init(Vec::new, |scratch, &b| scatter(scratch, b, true));
            }
        }
        let values = values
            .into_iter()
            .map(|a| f64::from_bits(a.into_inner()))
            .collect();
        let rhs_all: Vec<f64> = rhs
            .into_iter()
            .map(|a| f64::from_bits(a.into_inner()))
            .collect();
        let rhs = (0..self.n_dofs)
            .filter(|&d| self.free_index[d] != u32::MAX)
            .map(|d| rhs_all[d])
            .collect();
        (values, rhs)
    }
}
