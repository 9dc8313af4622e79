//! The facet links of the facet-spring kinematics (`rbsm`, [`crate::beam_particle`], and
//! `spring-network`, [`crate::spring_network`]): one CP per facet at its midpoint, the facet's
//! frame, sizes and jump matrix $\mathbf J_f$ ([`FacetLink`]), the gathering of per-facet force
//! contributions into the cells' force vectors, and the strains a contact law reads at the facet
//! CPs. Both kinematics import this module; neither imports the other.

use rayon::prelude::*;
use rbsm_geometry::{CellId, FacetId, HalfFacetId, Point2, Tessellation, TriId, Vector2};
use rbsm_material::ElasticLaw;

use crate::ContactPoint;

/// The geometry of one facet link: its cells, CP, frame, sizes and the jump matrix $\mathbf J_f$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacetLink {
    /// The two cells $i < j$.
    pub cells: [CellId; 2],
    /// The CP, at the facet midpoint (mm).
    pub cp: Point2,
    /// Unit normal from $i$ to $j$.
    pub normal: Vector2,
    /// Unit tangent $(-n_y, n_x)$.
    pub tangent: Vector2,
    /// Nucleus distance $l$ (mm).
    pub l: f64,
    /// Facet length $b$ (mm).
    pub b: f64,
    /// $\mathbf J_f$ (2 × 6, row-major over $[u_i, v_i, \theta_i, u_j, v_j, \theta_j]$).
    pub jump_matrix: [[f64; 6]; 2],
}

impl FacetLink {
    /// The link of facet `f`.
    pub fn new(tess: &Tessellation, f: FacetId) -> Self {
        let g = tess.facet_geometry(f);
        let cells = tess.facets()[f.index()].cells;
        let (xi, xj) = (tess.nucleus(cells[0]), tess.nucleus(cells[1]));
        let p = g.midpoint;
        Self {
            cells,
            cp: p,
            normal: g.normal,
            tangent: g.tangent,
            l: g.l,
            b: g.b,
            jump_matrix: [
                [-1.0, 0.0, p.y - xi.y, 1.0, 0.0, xj.y - p.y],
                [0.0, -1.0, xi.x - p.x, 0.0, 1.0, p.x - xj.x],
            ],
        }
    }

    /// The facet's DOFs $\mathbf q_f$, gathered from the global vector `u`.
    #[inline]
    pub fn local_dofs(&self, u: &[f64]) -> [f64; 6] {
        let [i, j] = self.cells.map(|c| 3 * c.index());
        [u[i], u[i + 1], u[i + 2], u[j], u[j + 1], u[j + 2]]
    }

    /// The jump $[\mathbf u_{CP}] = \mathbf J_f\mathbf q_f$ (mm).
    #[inline]
    pub fn jump(&self, u: &[f64]) -> Vector2 {
        let q = self.local_dofs(u);
        let row = |r: &[f64; 6]| r.iter().zip(&q).map(|(a, b)| a * b).sum::<f64>();
        Vector2::new(row(&self.jump_matrix[0]), row(&self.jump_matrix[1]))
    }

    /// $\mathbf J_f^T\mathbf v$ for a vector $\mathbf v$ on the jump (6 entries over $\mathbf q_f$).
    #[inline]
    pub fn jump_transpose(&self, v: Vector2) -> [f64; 6] {
        std::array::from_fn(|k| self.jump_matrix[0][k] * v.x + self.jump_matrix[1][k] * v.y)
    }

    /// The bending stiffness $k_\theta = \kappa\,E_b t b^3/(12 l)$ (N·mm).
    #[inline]
    pub fn k_theta(&self, law: &ElasticLaw, kth_factor: f64) -> f64 {
        kth_factor * law.bending_modulus() * law.thickness() * self.b.powi(3) / (12.0 * self.l)
    }
}

/// One contact point per facet, at its midpoint (length b, volume b·l/2): the CPs of the
/// facet-spring kinematics (`rbsm`, `spring-network`).
pub(crate) fn facet_contact_points(tess: &Tessellation) -> Vec<ContactPoint> {
    tess.facets()
        .iter()
        .enumerate()
        .map(|(f, fc)| {
            let g = tess.facet_geometry(FacetId(f as u32));
            ContactPoint {
                cells: fc.cells,
                x: g.midpoint,
                normal: g.normal,
                length: g.b,
                volume: 0.5 * g.b * g.l,
                facet: FacetId(f as u32),
                half_facet: HalfFacetId::NONE,
                owner_tri: TriId::NONE,
            }
        })
        .collect()
}

/// Gathers per-facet contributions `[cell i: u, v, θ | cell j: u, v, θ]` into the cells' force
/// vectors, cell by cell in `cell_facets` order: deterministic, and free of write conflicts
/// when run in parallel.
pub(crate) fn gather_facet_contributions(
    tess: &Tessellation,
    contributions: &[[f64; 6]],
    f: &mut [f64],
) {
    f.par_chunks_mut(3).enumerate().for_each(|(c, out)| {
        out.copy_from_slice(&gather_cell(tess, CellId(c as u32), |k| contributions[k]));
    });
}

/// The cells of the facets `facets`, in increasing order, each once.
pub(crate) fn cells_of_facets(
    tess: &Tessellation,
    facets: impl Iterator<Item = usize>,
) -> Vec<CellId> {
    let all = tess.facets();
    let mut cells: Vec<CellId> = facets.flat_map(|k| all[k].cells).collect();
    cells.sort_unstable();
    cells.dedup();
    cells
}

/// Gathers the cells `cells` (increasing) again into `f`, each as [`gather_facet_contributions`]
/// does, listing their DOFs ($u, v, \theta$) in increasing order in `rows`.
pub(crate) fn regather_cells(
    tess: &Tessellation,
    cells: &[CellId],
    contribution: impl Fn(usize) -> [f64; 6],
    f: &mut [f64],
    rows: &mut Vec<usize>,
) {
    rows.clear();
    for &cell in cells {
        let c = cell.index();
        f[3 * c..3 * c + 3].copy_from_slice(&gather_cell(tess, cell, &contribution));
        rows.extend(3 * c..3 * c + 3);
    }
}

/// One cell's share of [`gather_facet_contributions`], the contribution of facet `k` from
/// `contribution(k)`: the same sums in the same order, so a cell gathered alone has the bits
/// of the whole gather.
pub(crate) fn gather_cell(
    tess: &Tessellation,
    cell: CellId,
    contribution: impl Fn(usize) -> [f64; 6],
) -> [f64; 3] {
    let facets = tess.facets();
    let mut acc = [0.0; 3];
    for &fid in tess.cell_facets(cell) {
        let off = if facets[fid.index()].cells[0] == cell {
            0
        } else {
            3
        };
        let g = contribution(fid.index());
        for a in 0..3 {
            acc[a] += g[off + a];
        }
    }
    acc
}

/// $(\varepsilon_N, \varepsilon_T) = (u_N/l, u_T/l)$ at the facet CPs (`rbsm`, `spring-network`).
pub(crate) fn facet_law_strains_into(
    tess: &Tessellation,
    cps: &[ContactPoint],
    u: &[f64],
    out: &mut [[f64; 2]],
) {
    out.par_iter_mut().zip(cps).for_each(|(e, cp)| {
        let link = FacetLink::new(tess, cp.facet);
        let jump = link.jump(u);
        *e = [
            jump.dot(&link.normal) / link.l,
            jump.dot(&link.tangent) / link.l,
        ];
    });
}
