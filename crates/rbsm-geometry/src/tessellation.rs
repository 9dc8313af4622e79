//! The tessellation: Delaunay triangles of the nuclei and their Voronoi dual.
//!
//! Built by [`Tessellation::try_from_nuclei`] in a fixed order (parallel steps only compute
//! independent per-triangle values), so the same nuclei give the same tessellation bit for bit.
//!
//! Conventions (the paper's §2, made precise):
//! * triangles are counter-clockwise; local edge `k` joins nodes `k + 1` and `k + 2` (mod 3) and is
//!   opposite node `k`; its half-facet has id `3·tri + k`;
//! * a facet joins cells `i < j`; its unit normal points from `i` to `j`,
//!   $\mathbf n = (\mathbf x_j - \mathbf x_i)/l$, and its tangent is $\mathbf t = (-n_y, n_x)$;
//! * facets shorter than $10^{-9}\,s$ (four cocircular nuclei, e.g. the diagonals of a square
//!   lattice) are skipped: their half-facets have `facet == FacetId::NONE`.

use rayon::prelude::*;

use crate::domain::{Domain, Shape};
use crate::region::{Region, RegionShape};
use crate::{CellId, FacetId, GeometryError, HalfFacetId, PartId, Point2, Sector, TriId, Vector2};

/// A counter-clockwise Delaunay triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    /// Its three nuclei, counter-clockwise.
    pub nodes: [CellId; 3],
    /// Its circumcentre $\mathbf c_e$ (a Voronoi vertex).
    pub circumcentre: Point2,
    /// Its area $A_e > 0$ (mm²).
    pub area: f64,
}

/// The half-facet of one edge of one triangle: the segment from the edge midpoint $\mathbf m$ to
/// the triangle's circumcentre $\mathbf c$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfFacet {
    /// The owner triangle (whose circumcentre ends the half-facet).
    pub tri: TriId,
    /// Local edge index in the owner triangle.
    pub edge: u8,
    /// The two cells of the edge, lower id first.
    pub cells: [CellId; 2],
    /// Signed length $h = \tfrac{l}{2}\cot\gamma$ (mm); negative when the opposite angle is obtuse.
    pub h: f64,
    /// The facet it belongs to, or `FacetId::NONE` for a skipped zero-length facet.
    pub facet: FacetId,
}

/// A Voronoi facet: the common edge of two cells, made of one (boundary edge) or two half-facets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Facet {
    /// The two cells, `i < j`; the normal points from `i` to `j`.
    pub cells: [CellId; 2],
    /// Its half-facets; the second is `HalfFacetId::NONE` on a boundary edge.
    pub half_facets: [HalfFacetId; 2],
    /// Its length $b = \sum h \ge 0$ (mm).
    pub b: f64,
}

/// Derived geometry of a facet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacetGeometry {
    /// Unit normal from cell `i` to cell `j`.
    pub normal: Vector2,
    /// Unit tangent $(-n_y, n_x)$.
    pub tangent: Vector2,
    /// Distance between the two nuclei (mm).
    pub l: f64,
    /// Facet length (mm).
    pub b: f64,
    /// End points: the two circumcentres, or the boundary-edge midpoint and the circumcentre.
    pub ends: [Point2; 2],
    /// Midpoint (the RBSM contact point).
    pub midpoint: Point2,
}

/// A piece of the domain boundary owned by one boundary cell (half of a boundary edge), oriented
/// with the domain on its left. Tractions on the boundary are integrated over these.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundarySegment {
    /// The owning cell (the nucleus at one end).
    pub cell: CellId,
    /// The boundary part it lies on.
    pub part: PartId,
    /// Start (mm).
    pub a: Point2,
    /// End (mm).
    pub b: Point2,
}

/// One closed component of $\partial\Omega_h$ as a cycle of boundary nuclei, oriented with the
/// domain on its left (outer boundary counter-clockwise, holes clockwise).
#[derive(Debug, Clone, PartialEq)]
pub struct Ring {
    /// Component: 0 = outer boundary, 1 + k = hole k.
    pub component: usize,
    /// Its nuclei in order.
    pub nuclei: Vec<CellId>,
    /// The part of each edge `nuclei[k] → nuclei[k + 1]`.
    pub parts: Vec<PartId>,
}

/// Nuclei, Delaunay triangles, half-facets, facets and cells of one domain.
#[derive(Debug, Clone)]
pub struct Tessellation {
    domain: Domain,
    nuclei: Vec<Point2>,
    tags: Vec<Vec<PartId>>,
    s: f64,
    region: Region,
    rings: Vec<Ring>,
    triangles: Vec<Triangle>,
    neighbours: Vec<[TriId; 3]>,
    half_facets: Vec<HalfFacet>,
    facets: Vec<Facet>,
    cell_area: Vec<f64>,
    cell_facet_ptr: Vec<u32>,
    cell_facets: Vec<FacetId>,
    cell_tri_ptr: Vec<u32>,
    cell_tris: Vec<TriId>,
    segment_ptr: Vec<u32>,
    segments: Vec<BoundarySegment>,
    /// Every facet's [`FacetGeometry`], once [`Tessellation::keep_facet_geometry`] asked.
    facet_geometry: std::sync::OnceLock<Vec<FacetGeometry>>,
}

fn orient(a: Point2, b: Point2, c: Point2) -> f64 {
    (b - a).perp(&(c - a))
}

/// Circumcentre of `a, b, c`, computed relative to `a` to limit cancellation.
fn circumcentre(a: Point2, b: Point2, c: Point2) -> Point2 {
    let (bx, by) = (b.x - a.x, b.y - a.y);
    let (cx, cy) = (c.x - a.x, c.y - a.y);
    let d = 2.0 * (bx * cy - by * cx);
    let b2 = bx * bx + by * by;
    let c2 = cx * cx + cy * cy;
    Point2::new(a.x + (cy * b2 - by * c2) / d, a.y + (bx * c2 - cx * b2) / d)
}

fn midpoint(a: Point2, b: Point2) -> Point2 {
    Point2::new(0.5 * (a.x + b.x), 0.5 * (a.y + b.y))
}

/// Counting sort of `(key, value)` pairs into CSR form, keeping the input order within a key.
fn csr<T: Copy>(
    n: usize,
    items: impl Iterator<Item = (usize, T)> + Clone,
    fill: T,
) -> (Vec<u32>, Vec<T>) {
    let mut ptr = vec![0u32; n + 1];
    for (k, _) in items.clone() {
        ptr[k + 1] += 1;
    }
    for k in 0..n {
        ptr[k + 1] += ptr[k];
    }
    let mut out = vec![fill; ptr[n] as usize];
    let mut pos: Vec<u32> = ptr[..n].to_vec();
    for (k, v) in items {
        out[pos[k] as usize] = v;
        pos[k] += 1;
    }
    (ptr, out)
}

impl Tessellation {
    /// Builds the tessellation of `domain` from given nuclei and their boundary tags (empty for
    /// interior nuclei; [`Domain::tag_points`] derives them from the geometry). The boundary
    /// nuclei of each component, ordered along it, define $\Omega_h$.
    ///
    /// # Errors
    /// Mismatched lengths, non-finite coordinates, unknown parts, tagged nuclei off their part,
    /// polygon corners without a nucleus, duplicate nuclei, untagged nuclei outside $\Omega_h$,
    /// nuclei in no triangle; and the quality checks: a boundary edge that is not a Delaunay edge,
    /// a negative boundary half-facet, a circumcentre outside the domain (each naming the edge
    /// or triangle).
    pub fn try_from_nuclei(
        domain: &Domain,
        nuclei: &[Point2],
        tags: &[Vec<PartId>],
    ) -> Result<Self, GeometryError> {
        let n = nuclei.len();
        if tags.len() != n {
            return Err(GeometryError::TagCountMismatch {
                nuclei: n,
                tags: tags.len(),
            });
        }
        if n < 3 {
            return Err(GeometryError::NoTriangles { n });
        }
        for (k, p) in nuclei.iter().enumerate() {
            crate::check_finite(|| format!("nucleus {k} x"), p.x)?;
            crate::check_finite(|| format!("nucleus {k} y"), p.y)?;
        }
        let mut tags: Vec<Vec<PartId>> = tags.to_vec();
        for (k, t) in tags.iter_mut().enumerate() {
            t.sort();
            t.dedup();
            if let Some(bad) = t.iter().find(|p| p.index() >= domain.parts().len()) {
                return Err(GeometryError::UnknownPart {
                    nucleus: k,
                    part: bad.0,
                });
            }
        }
        let s0 = (domain.area() / n as f64).sqrt();
        let tol_on = 1e-9 * s0.max(f64::MIN_POSITIVE);
        for (k, t) in tags.iter().enumerate() {
            for &part in t {
                let d = domain.distance_to_part(part, nuclei[k]);
                if d > tol_on {
                    return Err(GeometryError::NucleusOffBoundary {
                        nucleus: k,
                        x: nuclei[k].x,
                        y: nuclei[k].y,
                        part: domain.part(part).name.clone(),
                        distance: d,
                    });
                }
            }
        }
        let (rings, region) = build_rings(domain, nuclei, &tags, tol_on)?;
        let area_h = region.area();
        let s = (area_h / n as f64).sqrt();
        let tol = 1e-9 * s;

        // Untagged nuclei must be strictly inside.
        let outside = (0..n)
            .into_par_iter()
            .find_first(|&k| tags[k].is_empty() && region.signed_distance(nuclei[k]) <= tol);
        if let Some(k) = outside {
            return Err(GeometryError::NucleusOutside {
                nucleus: k,
                x: nuclei[k].x,
                y: nuclei[k].y,
            });
        }

        // Delaunay triangulation of all nuclei (of their convex hull).
        let pts: Vec<delaunator::Point> = nuclei
            .iter()
            .map(|p| delaunator::Point { x: p.x, y: p.y })
            .collect();
        let del = delaunator::triangulate(&pts);
        drop(pts);
        let n_old = del.triangles.len() / 3;
        if n_old == 0 {
            return Err(GeometryError::NoTriangles { n });
        }
        // Orient counter-clockwise and keep the triangles whose centroid is in the domain.
        let oriented: Vec<Option<[u32; 3]>> = (0..n_old)
            .into_par_iter()
            .map(|t| {
                let v = [
                    del.triangles[3 * t] as u32,
                    del.triangles[3 * t + 1] as u32,
                    del.triangles[3 * t + 2] as u32,
                ];
                let p = v.map(|i| nuclei[i as usize]);
                let o = orient(p[0], p[1], p[2]);
                let v = if o < 0.0 { [v[0], v[2], v[1]] } else { v };
                let g = Point2::new(
                    (p[0].x + p[1].x + p[2].x) / 3.0,
                    (p[0].y + p[1].y + p[2].y) / 3.0,
                );
                // Three nuclei of one straight boundary edge span at most a sliver of
                // round-off size (e.g. after rotating the nuclei): never a cell's triangle.
                let sliver = tags[v[0] as usize].iter().any(|part| {
                    matches!(domain.part(*part).kind, crate::PartKind::Segment { .. })
                        && tags[v[1] as usize].contains(part)
                        && tags[v[2] as usize].contains(part)
                });
                // So do three boundary nuclei on one straight line across parts (a notch's mouth
                // in line with the edge it cuts): a triangle of round-off area, never a cell's.
                let flat = v.iter().all(|&i| !tags[i as usize].is_empty()) && {
                    let l2 = (p[1] - p[0])
                        .norm_squared()
                        .max((p[2] - p[1]).norm_squared())
                        .max((p[0] - p[2]).norm_squared());
                    o.abs() <= 1e-12 * l2
                };
                (o != 0.0 && !sliver && !flat && region.contains(g)).then_some(v)
            })
            .collect();
        let mut new_id = vec![TriId::NONE; n_old];
        let mut kept_old = Vec::with_capacity(n_old);
        for (t, v) in oriented.iter().enumerate() {
            if v.is_some() {
                new_id[t] = TriId(kept_old.len() as u32);
                kept_old.push(t);
            }
        }
        let nt = kept_old.len();

        // Every nucleus must be in a kept triangle.
        let mut used = vec![0u8; n];
        let mut used_any = vec![false; n];
        for (t, v) in oriented.iter().enumerate() {
            for k in 0..3 {
                used_any[del.triangles[3 * t + k]] = true;
            }
            if let Some(v) = v {
                for &i in v {
                    used[i as usize] = 1;
                }
            }
        }
        if let Some(k) = (0..n).find(|&k| used[k] == 0) {
            if !used_any[k] {
                // delaunator drops (near-)duplicates silently: name the twin.
                let twin = (0..n)
                    .filter(|&j| j != k)
                    .min_by(|&a, &b| {
                        (nuclei[a] - nuclei[k])
                            .norm_squared()
                            .total_cmp(&(nuclei[b] - nuclei[k]).norm_squared())
                    })
                    .expect("n >= 3");
                if (nuclei[twin] - nuclei[k]).norm() <= tol {
                    return Err(GeometryError::DuplicateNucleus {
                        a: twin.min(k),
                        b: twin.max(k),
                        x: nuclei[k].x,
                        y: nuclei[k].y,
                    });
                }
            }
            return Err(GeometryError::NucleusNotTriangulated {
                nucleus: k,
                x: nuclei[k].x,
                y: nuclei[k].y,
            });
        }
        drop(used);
        drop(used_any);

        let triangles: Vec<Triangle> = kept_old
            .par_iter()
            .map(|&t| {
                let v = oriented[t].expect("kept");
                let p = v.map(|i| nuclei[i as usize]);
                Triangle {
                    nodes: v.map(CellId),
                    circumcentre: circumcentre(p[0], p[1], p[2]),
                    area: 0.5 * orient(p[0], p[1], p[2]),
                }
            })
            .collect();
        // Neighbour across each local edge.
        let neighbours: Vec<[TriId; 3]> = kept_old
            .par_iter()
            .enumerate()
            .map(|(new, &t)| {
                let nodes = triangles[new].nodes;
                std::array::from_fn(|k| {
                    let (p, q) = (nodes[(k + 1) % 3].0 as usize, nodes[(k + 2) % 3].0 as usize);
                    for he in 3 * t..3 * t + 3 {
                        let a = del.triangles[he];
                        let b = del.triangles[if he % 3 == 2 { he - 2 } else { he + 1 }];
                        if (a == p && b == q) || (a == q && b == p) {
                            let twin = del.halfedges[he];
                            return if twin == delaunator::EMPTY {
                                TriId::NONE
                            } else {
                                new_id[twin / 3]
                            };
                        }
                    }
                    unreachable!("an edge of a triangle is one of its half-edges")
                })
            })
            .collect();
        drop(del);
        drop(oriented);
        drop(new_id);
        drop(kept_old);

        // Half-facets (3 per triangle).
        let mut half_facets: Vec<HalfFacet> = (0..3 * nt)
            .into_par_iter()
            .map(|hf| {
                let (t, k) = (hf / 3, hf % 3);
                let tri = &triangles[t];
                let (p, q) = (tri.nodes[(k + 1) % 3], tri.nodes[(k + 2) % 3]);
                let (xp, xq) = (nuclei[p.index()], nuclei[q.index()]);
                let e = xq - xp;
                let nu_in = Vector2::new(-e.y, e.x) / e.norm();
                let h = (tri.circumcentre - midpoint(xp, xq)).dot(&nu_in);
                HalfFacet {
                    tri: TriId(t as u32),
                    edge: k as u8,
                    cells: if p < q { [p, q] } else { [q, p] },
                    h,
                    facet: FacetId::NONE,
                }
            })
            .collect();

        // Facets, and the boundary edges of the triangulation.
        let mut facets = Vec::with_capacity(3 * nt / 2 + n);
        let mut boundary_edges: Vec<(u32, u32, HalfFacetId)> = Vec::new();
        for t in 0..nt {
            for k in 0..3 {
                let hf = 3 * t + k;
                let nb = neighbours[t][k];
                let (halves, b) = if nb.is_none() {
                    let c = half_facets[hf].cells;
                    boundary_edges.push((c[0].0, c[1].0, HalfFacetId(hf as u32)));
                    (
                        [HalfFacetId(hf as u32), HalfFacetId::NONE],
                        half_facets[hf].h,
                    )
                } else if (t as u32) < nb.0 {
                    let k2 = (0..3)
                        .find(|&k2| neighbours[nb.index()][k2] == TriId(t as u32))
                        .expect("neighbour relation is symmetric");
                    let hf2 = 3 * nb.index() + k2;
                    (
                        [HalfFacetId(hf as u32), HalfFacetId(hf2 as u32)],
                        half_facets[hf].h + half_facets[hf2].h,
                    )
                } else {
                    continue;
                };
                if b < tol {
                    continue;
                }
                let id = FacetId(facets.len() as u32);
                for h in halves.iter().filter(|h| !h.is_none()) {
                    half_facets[h.index()].facet = id;
                }
                facets.push(Facet {
                    cells: half_facets[hf].cells,
                    half_facets: halves,
                    b,
                });
            }
        }

        // Boundary edges of the triangulation = edges of the rings.
        let mut ring_edges: Vec<(u32, u32, PartId)> = Vec::new();
        for r in &rings {
            let m = r.nuclei.len();
            for k in 0..m {
                let (a, b) = (r.nuclei[k].0, r.nuclei[(k + 1) % m].0);
                ring_edges.push((a.min(b), a.max(b), r.parts[k]));
            }
        }
        ring_edges.sort_by_key(|e| (e.0, e.1));
        boundary_edges.sort_by_key(|e| (e.0, e.1));
        for &(a, b, part) in &ring_edges {
            match boundary_edges.binary_search_by_key(&(a, b), |e| (e.0, e.1)) {
                Ok(pos) => {
                    let h = half_facets[boundary_edges[pos].2.index()].h;
                    if h < -tol {
                        return Err(GeometryError::NegativeBoundaryHalfFacet {
                            a: a as usize,
                            b: b as usize,
                            part: domain.part(part).name.clone(),
                            h,
                        });
                    }
                }
                Err(_) => {
                    return Err(GeometryError::BoundaryEdgeNotDelaunay {
                        a: a as usize,
                        b: b as usize,
                        part: domain.part(part).name.clone(),
                    });
                }
            }
        }
        if let Some(&(a, b, _)) = boundary_edges.iter().find(|e| {
            ring_edges
                .binary_search_by_key(&(e.0, e.1), |r| (r.0, r.1))
                .is_err()
        }) {
            return Err(GeometryError::StrayBoundaryEdge {
                a: a as usize,
                b: b as usize,
            });
        }
        drop(boundary_edges);
        drop(ring_edges);

        // Circumcentres inside the domain.
        if let Some(t) = (0..nt)
            .into_par_iter()
            .find_first(|&t| region.signed_distance(triangles[t].circumcentre) < -tol)
        {
            let tri = &triangles[t];
            return Err(GeometryError::CircumcentreOutside {
                tri: t,
                a: tri.nodes[0].index(),
                b: tri.nodes[1].index(),
                c: tri.nodes[2].index(),
                x: tri.circumcentre.x,
                y: tri.circumcentre.y,
            });
        }

        // Cell areas: each sub-triangle (x_i, x_j, c) of signed area l h / 2 is shared equally.
        let mut cell_area = vec![0.0; n];
        for hf in &half_facets {
            let (xi, xj) = (nuclei[hf.cells[0].index()], nuclei[hf.cells[1].index()]);
            let quarter = 0.25 * (xj - xi).norm() * hf.h;
            cell_area[hf.cells[0].index()] += quarter;
            cell_area[hf.cells[1].index()] += quarter;
        }
        let (cell_facet_ptr, cell_facets) = csr(
            n,
            facets
                .iter()
                .enumerate()
                .flat_map(|(f, fc)| fc.cells.map(|c| (c.index(), FacetId(f as u32)))),
            FacetId::NONE,
        );
        let (cell_tri_ptr, cell_tris) = csr(
            n,
            triangles
                .iter()
                .enumerate()
                .flat_map(|(t, tr)| tr.nodes.map(|c| (c.index(), TriId(t as u32)))),
            TriId::NONE,
        );
        let mut segs = Vec::new();
        for r in &rings {
            let m = r.nuclei.len();
            for k in 0..m {
                let (a, b) = (r.nuclei[k], r.nuclei[(k + 1) % m]);
                let (xa, xb) = (nuclei[a.index()], nuclei[b.index()]);
                let mid = midpoint(xa, xb);
                let part = r.parts[k];
                segs.push(BoundarySegment {
                    cell: a,
                    part,
                    a: xa,
                    b: mid,
                });
                segs.push(BoundarySegment {
                    cell: b,
                    part,
                    a: mid,
                    b: xb,
                });
            }
        }
        let (segment_ptr, segments) = csr(
            n,
            segs.iter().map(|sg| (sg.cell.index(), *sg)),
            BoundarySegment {
                cell: CellId::NONE,
                part: PartId::NONE,
                a: Point2::origin(),
                b: Point2::origin(),
            },
        );

        Ok(Self {
            domain: domain.clone(),
            nuclei: nuclei.to_vec(),
            tags,
            s,
            region,
            rings,
            triangles,
            neighbours,
            half_facets,
            facets,
            cell_area,
            cell_facet_ptr,
            cell_facets,
            cell_tri_ptr,
            cell_tris,
            segment_ptr,
            segments,
            facet_geometry: std::sync::OnceLock::new(),
        })
    }

    /// Random nuclei ([`crate::generate_nuclei`]) and their tessellation.
    ///
    /// # Errors
    /// Those of both steps.
    pub fn try_random(
        domain: &Domain,
        params: &crate::NucleiParams,
    ) -> Result<Self, GeometryError> {
        let nuclei = crate::generate_nuclei(domain, params)?;
        Self::try_from_nuclei(domain, &nuclei.points, &nuclei.tags)
    }

    /// Graded random nuclei ([`crate::generate_nuclei_sized`]) and their tessellation.
    ///
    /// # Errors
    /// Those of both steps.
    pub fn try_graded(
        domain: &Domain,
        params: &crate::NucleiParams,
        field: &crate::SizeField,
    ) -> Result<Self, GeometryError> {
        let nuclei = crate::generate_nuclei_sized(domain, params, field)?;
        Self::try_from_nuclei(domain, &nuclei.points, &nuclei.tags)
    }

    /// The square lattice ([`crate::square_lattice`]) and its tessellation.
    ///
    /// # Errors
    /// Those of both steps.
    pub fn try_lattice(domain: &Domain, s: f64) -> Result<Self, GeometryError> {
        let nuclei = crate::square_lattice(domain, s)?;
        Self::try_from_nuclei(domain, &nuclei.points, &nuclei.tags)
    }

    /// The domain.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }
    /// The nuclei (cell `k` is nucleus `k`).
    pub fn nuclei(&self) -> &[Point2] {
        &self.nuclei
    }
    /// Nucleus of a cell.
    #[inline]
    pub fn nucleus(&self, c: CellId) -> Point2 {
        self.nuclei[c.index()]
    }
    /// Number of cells.
    pub fn cell_count(&self) -> usize {
        self.nuclei.len()
    }
    /// The mean cell size $s = \sqrt{|\Omega_h|/N}$ (mm); tolerances are relative to it.
    pub fn mean_cell_size(&self) -> f64 {
        self.s
    }
    /// Area of $\Omega_h$, the polygon through the boundary nuclei (mm²).
    pub fn area(&self) -> f64 {
        self.region.area()
    }
    /// Signed distance to $\partial\Omega_h$, positive inside (mm).
    pub fn signed_distance(&self, p: Point2) -> f64 {
        self.region.signed_distance(p)
    }
    /// The boundary rings.
    pub fn rings(&self) -> &[Ring] {
        &self.rings
    }
    /// The kept Delaunay triangles.
    pub fn triangles(&self) -> &[Triangle] {
        &self.triangles
    }
    /// The neighbour of each triangle across each local edge (`TriId::NONE` on the boundary).
    pub fn neighbours(&self) -> &[[TriId; 3]] {
        &self.neighbours
    }
    /// All half-facets; `HalfFacetId(3·t + k)` is edge `k` of triangle `t`.
    pub fn half_facets(&self) -> &[HalfFacet] {
        &self.half_facets
    }
    /// The facets of non-zero length.
    pub fn facets(&self) -> &[Facet] {
        &self.facets
    }
    /// Area of a cell (mm²).
    pub fn cell_area(&self, c: CellId) -> f64 {
        self.cell_area[c.index()]
    }
    /// All cell areas (mm²).
    pub fn cell_areas(&self) -> &[f64] {
        &self.cell_area
    }
    /// The facets of a cell, in increasing id.
    pub fn cell_facets(&self, c: CellId) -> &[FacetId] {
        let i = c.index();
        &self.cell_facets[self.cell_facet_ptr[i] as usize..self.cell_facet_ptr[i + 1] as usize]
    }
    /// The triangles around a cell's nucleus, in increasing id.
    pub fn cell_triangles(&self, c: CellId) -> &[TriId] {
        let i = c.index();
        &self.cell_tris[self.cell_tri_ptr[i] as usize..self.cell_tri_ptr[i + 1] as usize]
    }
    /// The neighbouring cells (across a facet of non-zero length).
    pub fn cell_neighbours(&self, c: CellId) -> impl Iterator<Item = CellId> + '_ {
        self.cell_facets(c).iter().map(move |f| {
            let cells = self.facets[f.index()].cells;
            if cells[0] == c { cells[1] } else { cells[0] }
        })
    }
    /// Boundary tags of a cell (empty for interior cells).
    pub fn cell_tags(&self, c: CellId) -> &[PartId] {
        &self.tags[c.index()]
    }
    /// Whether a cell's nucleus is on the boundary.
    pub fn is_boundary_cell(&self, c: CellId) -> bool {
        !self.tags[c.index()].is_empty()
    }
    /// The boundary segments a cell owns (none for interior cells).
    pub fn boundary_segments(&self, c: CellId) -> &[BoundarySegment] {
        let i = c.index();
        &self.segments[self.segment_ptr[i] as usize..self.segment_ptr[i + 1] as usize]
    }
    /// All boundary segments, grouped by cell.
    pub fn all_boundary_segments(&self) -> &[BoundarySegment] {
        &self.segments
    }

    /// Midpoint $\mathbf m$ of a half-facet's Delaunay edge.
    pub fn half_facet_midpoint(&self, hf: HalfFacetId) -> Point2 {
        let c = self.half_facets[hf.index()].cells;
        midpoint(self.nucleus(c[0]), self.nucleus(c[1]))
    }
    /// The FE-RBSM contact point of a half-facet, $(\mathbf m + \mathbf c_e)/2$.
    pub fn half_facet_cp(&self, hf: HalfFacetId) -> Point2 {
        let c = self.triangles[self.half_facets[hf.index()].tri.index()].circumcentre;
        midpoint(self.half_facet_midpoint(hf), c)
    }
    /// Signed area $w = \tfrac12 l h$ of the half-facet's sub-triangle $(\mathbf x_i, \mathbf x_j, \mathbf c_e)$ (mm²).
    pub fn half_facet_weight(&self, hf: HalfFacetId) -> f64 {
        let h = &self.half_facets[hf.index()];
        0.5 * (self.nucleus(h.cells[1]) - self.nucleus(h.cells[0])).norm() * h.h
    }

    /// Normal, tangent, nucleus distance, length, ends and midpoint of a facet.
    pub fn facet_geometry(&self, f: FacetId) -> FacetGeometry {
        match self.facet_geometry.get() {
            Some(kept) => kept[f.index()],
            None => self.compute_facet_geometry(f),
        }
    }

    /// Computes every facet's geometry once and keeps it (96 bytes a facet): for solvers that
    /// evaluate the model thousands of times (the cracking solvers). An elastic solve, which
    /// visits each facet a few times, does not need it; [`Tessellation::facet_geometry`] is the
    /// same either way, bit for bit.
    pub fn keep_facet_geometry(&self) {
        self.facet_geometry.get_or_init(|| {
            (0..self.facets.len())
                .map(|f| self.compute_facet_geometry(FacetId(f as u32)))
                .collect()
        });
    }

    fn compute_facet_geometry(&self, f: FacetId) -> FacetGeometry {
        let fc = &self.facets[f.index()];
        let (xi, xj) = (self.nucleus(fc.cells[0]), self.nucleus(fc.cells[1]));
        let d = xj - xi;
        let l = d.norm();
        let normal = d / l;
        let tri =
            |hf: HalfFacetId| self.triangles[self.half_facets[hf.index()].tri.index()].circumcentre;
        let ends = if fc.half_facets[1].is_none() {
            [midpoint(xi, xj), tri(fc.half_facets[0])]
        } else {
            [tri(fc.half_facets[0]), tri(fc.half_facets[1])]
        };
        FacetGeometry {
            normal,
            tangent: Vector2::new(-normal.y, normal.x),
            l,
            b: fc.b,
            ends,
            midpoint: midpoint(ends[0], ends[1]),
        }
    }

    /// The cell's polygon (counter-clockwise), for drawing: the circumcentres around an interior
    /// nucleus; for a boundary nucleus, the nucleus, the first boundary-edge midpoint, the
    /// circumcentres and the second boundary-edge midpoint.
    pub fn cell_polygon(&self, c: CellId) -> Vec<Point2> {
        let tris = self.cell_triangles(c);
        let pos = |t: TriId| {
            self.triangles[t.index()]
                .nodes
                .iter()
                .position(|&v| v == c)
                .expect("the triangle holds the cell")
        };
        let start = tris[0];
        // Rewind clockwise to the boundary, if there is one.
        let mut first = start;
        let mut boundary = false;
        loop {
            let cw = self.neighbours[first.index()][(pos(first) + 2) % 3];
            if cw.is_none() {
                boundary = true;
                break;
            }
            if cw == start {
                break;
            }
            first = cw;
        }
        let mut poly = Vec::with_capacity(tris.len() + 3);
        let x = self.nucleus(c);
        if boundary {
            let tri = &self.triangles[first.index()];
            poly.push(x);
            poly.push(midpoint(x, self.nucleus(tri.nodes[(pos(first) + 1) % 3])));
        }
        let mut t = first;
        loop {
            poly.push(self.triangles[t.index()].circumcentre);
            let p = pos(t);
            let ccw = self.neighbours[t.index()][(p + 1) % 3];
            if ccw.is_none() {
                let tri = &self.triangles[t.index()];
                poly.push(midpoint(x, self.nucleus(tri.nodes[(p + 2) % 3])));
                break;
            }
            if ccw == first {
                break;
            }
            t = ccw;
        }
        poly
    }

    /// The part with this tag.
    pub fn part_id(&self, name: &str) -> Option<PartId> {
        self.domain.part_id(name)
    }

    /// Cells whose nucleus carries the tag `part`, in increasing id.
    pub fn cells_on_part(&self, part: PartId) -> Vec<CellId> {
        (0..self.cell_count())
            .filter(|&k| self.tags[k].contains(&part))
            .map(|k| CellId(k as u32))
            .collect()
    }

    /// Cells on `part` whose nucleus has polar angle about `centre` in the arc from `from` to
    /// `to` (radians, counter-clockwise, any real values; a tolerance of $10^{-9}$ rad).
    pub fn cells_on_arc(&self, part: PartId, centre: Point2, from: f64, to: f64) -> Vec<CellId> {
        let tau = std::f64::consts::TAU;
        let span = (to - from).rem_euclid(tau);
        let span = if span == 0.0 && to != from { tau } else { span };
        self.cells_on_part(part)
            .into_iter()
            .filter(|&c| {
                let d = self.nucleus(c) - centre;
                let a = (d.y.atan2(d.x) - from).rem_euclid(tau);
                a <= span + 1e-9 || a >= tau - 1e-9
            })
            .collect()
    }

    /// The one rule for loads on an arc: the boundary of $\Omega_h$ (the polygon through the
    /// boundary nuclei) inside `sector` is loaded, each cell of `part` carrying the length
    /// $\ell_I$ of its [`BoundarySegment`]s (the halves of the boundary edges next to its nucleus)
    /// inside the sector. Returns `(cell, ℓ)` for every cell of `part` with $\ell > 0$, in
    /// increasing id; the lengths add up to the part's loaded boundary whichever nuclei happen to
    /// lie near the ends of the arc.
    pub fn lengths_in_sector(&self, part: PartId, sector: &Sector) -> Vec<(CellId, f64)> {
        self.cells_on_part(part)
            .into_iter()
            .filter_map(|c| {
                let ell: f64 = self
                    .boundary_segments(c)
                    .iter()
                    .map(|s| sector.length_inside(s.a, s.b))
                    .sum();
                (ell > 0.0).then_some((c, ell))
            })
            .collect()
    }

    /// The cell whose nucleus is nearest to `p` (lowest id on ties), among `among` or all cells.
    pub fn nearest_cell(&self, p: Point2, among: Option<&[CellId]>) -> Option<CellId> {
        let d = |c: &CellId| (self.nucleus(*c) - p).norm_squared();
        match among {
            Some(cells) => cells.iter().copied().min_by(|a, b| d(a).total_cmp(&d(b))),
            None => (0..self.cell_count() as u32)
                .map(CellId)
                .min_by(|a, b| d(a).total_cmp(&d(b))),
        }
    }
}

/// Orders the boundary nuclei of each component along it and builds $\Omega_h$.
pub(crate) fn build_rings(
    domain: &Domain,
    nuclei: &[Point2],
    tags: &[Vec<PartId>],
    tol: f64,
) -> Result<(Vec<Ring>, Region), GeometryError> {
    let mut rings = Vec::new();
    let mut outer = None;
    let mut holes = Vec::new();
    for (ci, comp) in domain.components.iter().enumerate() {
        let members: Vec<usize> = (0..nuclei.len())
            .filter(|&k| tags[k].iter().any(|p| domain.part(*p).component == ci))
            .collect();
        if members.len() < 3 {
            return Err(GeometryError::TooFewBoundaryNuclei {
                component: comp.name.clone(),
                n: members.len(),
            });
        }
        // Parameter along the component, counter-clockwise around the shape.
        let mut param: Vec<(f64, usize)> = match &comp.shape {
            Shape::Polygon { vertices, .. } => {
                let nv = vertices.len();
                members
                    .iter()
                    .map(|&k| {
                        let p = nuclei[k];
                        let (e, t) = (0..nv)
                            .map(|e| {
                                let (a, b) = (vertices[e], vertices[(e + 1) % nv]);
                                let d = b - a;
                                let t = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
                                (e, t, (p - (a + t * d)).norm())
                            })
                            .min_by(|x, y| x.2.total_cmp(&y.2))
                            .map(|(e, t, _)| (e, t))
                            .expect("a polygon has edges");
                        let len = (vertices[(e + 1) % nv] - vertices[e]).norm();
                        let par = if (1.0 - t) * len <= tol {
                            ((e + 1) % nv) as f64
                        } else if t * len <= tol {
                            e as f64
                        } else {
                            e as f64 + t
                        };
                        (par, k)
                    })
                    .collect()
            }
            Shape::Circle { centre, .. } => members
                .iter()
                .map(|&k| {
                    let d = nuclei[k] - centre;
                    let a = (d.y.atan2(d.x) - std::f64::consts::FRAC_PI_2)
                        .rem_euclid(std::f64::consts::TAU);
                    (a, k)
                })
                .collect(),
        };
        param.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let m = param.len();
        for w in 0..m {
            let (a, b) = (param[w].1, param[(w + 1) % m].1);
            if (nuclei[a] - nuclei[b]).norm() <= tol {
                return Err(GeometryError::DuplicateNucleus {
                    a: a.min(b),
                    b: a.max(b),
                    x: nuclei[a].x,
                    y: nuclei[a].y,
                });
            }
        }
        let (parts, shape) = match &comp.shape {
            Shape::Polygon {
                vertices,
                edge_parts,
            } => {
                for (v, x) in vertices.iter().enumerate() {
                    if !param.iter().any(|&(_, k)| (nuclei[k] - x).norm() <= tol) {
                        return Err(GeometryError::MissingCornerNucleus {
                            polygon: comp.name.clone(),
                            vertex: v,
                            x: x.x,
                            y: x.y,
                        });
                    }
                }
                let parts: Vec<PartId> = param
                    .iter()
                    .map(|&(p, _)| edge_parts[(p.floor() as usize).min(vertices.len() - 1)])
                    .collect();
                (
                    parts,
                    RegionShape::Polygon {
                        vertices: vertices.clone(),
                    },
                )
            }
            Shape::Circle { centre, part, .. } => (
                vec![*part; m],
                RegionShape::inscribed(*centre, param.iter().map(|&(_, k)| nuclei[k]).collect()),
            ),
        };
        let mut ring_nuclei: Vec<CellId> = param.iter().map(|&(_, k)| CellId(k as u32)).collect();
        let mut ring_parts = parts;
        if comp.is_hole {
            // Domain on the left: walk the hole clockwise. Edge k of the reversed ring is edge
            // m - 2 - k of the original one.
            ring_nuclei.reverse();
            ring_parts.reverse();
            ring_parts.rotate_left(1);
        }
        rings.push(Ring {
            component: ci,
            nuclei: ring_nuclei,
            parts: ring_parts,
        });
        if ci == 0 {
            outer = Some(shape);
        } else {
            holes.push(shape);
        }
    }
    Ok((
        rings,
        Region {
            outer: outer.expect("a domain has an outer boundary"),
            holes,
        },
    ))
}
