//! Nuclei: boundary nuclei on every edge and circle, interior nuclei by random sequential
//! addition (RSA) with a minimum distance, and the square lattice.
//!
//! * **Boundary ("G-B").** A straight edge of length $L$ gets $\max(1, \mathrm{round}(L/s))$ equal
//!   segments, its end points (corners) included; a circle of radius $r$ gets
//!   $\mathrm{round}(2\pi r/s)$ equally spaced nuclei starting at the pole $\varphi = \pi/2$ — for
//!   a disc's rim the count is made even, so that both poles $(0, \pm r)$ are nuclei (the Brazilian
//!   test loads them); a circle that rule gives fewer than 3 (a hole of radius below about
//!   $0.4\,s$) gets 6, at the local spacing $r$. Then every subsegment (two consecutive boundary
//!   nuclei) with another boundary nucleus strictly inside its diametral disc is split — at its
//!   midpoint, at its arc midpoint on a circle, or at distance $2^m s$ from a corner it ends at
//!   (the power of two nearest its middle: concentric shells) — pass after pass, in a fixed
//!   order, until none is (the crate docs give the argument). Where nothing is encroached
//!   nothing is split: the nuclei are those of the spacing rule alone.
//! * **Interior.** Uniform candidates in $\Omega_h$ are accepted if (a) they are at least
//!   $d_{\min}$ from every accepted nucleus (boundary nuclei included) and (b) they lie outside the
//!   diametral disc of every boundary edge, which makes every boundary edge a Gabriel edge
//!   (see the crate docs). RSA stops when the total reaches $N = \mathrm{round}(|\Omega_h|/s^2)$,
//!   so $s$ is the mean cell size: the mean cell area is $s^2$. The default $d_{\min} = 0.8\,s$
//!   gives a coverage $N\pi d_{\min}^2/(4|\Omega_h|) \approx 0.50$, close to the RSA jamming limit
//!   0.547 ($d_{\min} \approx 0.834\,s$); above $0.83\,s$ the request is refused. After
//!   $\max(10^6, 100 N)$ consecutive rejections (or, with the grid sampler, when no cell is
//!   left) RSA gives up with a typed error.
//! * **Boundary margin** (optional, off by default): with
//!   [`NucleiParams::boundary_margin`] $= m > 0$ a candidate is also rejected if it lies closer
//!   than $m$ to the boundary line itself (the segments between consecutive boundary nuclei),
//!   not only closer than $d_{\min}$ to the boundary nuclei. Between boundary nuclei $s$ apart
//!   those nuclei's exclusion discs and the edges' diametral discs already keep interior nuclei
//!   at least $\sqrt{d_{\min}^2 - s^2/4}$ from the line ($0.62\,s$ at $d_{\min} = 0.8\,s$), so
//!   only a larger margin binds. The test only rejects more candidates, so with $m = 0$ the
//!   draws and the nuclei are exactly those without it (the grid sampler only rejects the
//!   candidates in the band; it drops no cell for it, so a margin that never binds leaves its
//!   draws unchanged too).
//! * The distance test uses a uniform grid of cell size $d_{\min}$ (a 3 × 3 block of grid cells
//!   holds every possible conflict), so each candidate costs $O(1)$.
//! * **Where the candidates come from** ([`Sampler`]). Plain RSA ([`Sampler::Plain`], the
//!   reference) draws them uniformly over the bounding box; near the end almost all of them fall
//!   in excluded area (about 60 candidates per nucleus at $10^6$ cells). The default
//!   [`Sampler::Grid`] (after Ebeida et al. 2011) draws a cell of a background grid uniformly
//!   from the *active* ones, then a point uniformly in it. All active cells have the same area,
//!   and a cell is dropped only when it provably holds no valid point: it lies outside
//!   $\Omega_h$ (no boundary segment crosses it and its centre is outside), or its four corners
//!   lie in one exclusion disc or one diametral disc (both convex; a nucleus's own cell, of
//!   diagonal $0.71\,d_{\min}$, is always covered). A cell is tested for coverage when a
//!   candidate drawn in it is rejected, and dropped then; at level 0 the cells a new nucleus
//!   covers by itself are also dropped at once. So each accepted point is uniform over the valid region, exactly as in plain
//!   RSA, and the same stopping rule gives the same point process (in law, not point by point:
//!   the random numbers are used differently). When the rejections at a level reach the number
//!   of active cells, every active cell is split into four and the covered children are dropped
//!   (5 levels at most, down to $d_{\min}/64$). Sequential, hence deterministic per seed (the
//!   level-0 scan and the refinements, which decide each cell alone and keep the cells in order,
//!   run on all threads and give the same cells for any thread count).
//! * **Tiles** ([`Sampler::Tiled`], opt-in; the committed results use [`Sampler::Grid`]). The
//!   level-0 grid is cut into square tiles of $32 \times 32$ cells ($16\,d_{\min}$), coloured
//!   0–3 by the parities of their column and row; colour by colour, the tiles of one colour are
//!   filled in parallel (two of them are a whole tile apart, so no nucleus of one can exclude a
//!   point of the other), each by the grid method above with its own cells, a private exclusion
//!   grid holding the nuclei already placed within $d_{\min}$ of it, and its own random stream
//!   (ChaCha8 of the seed, stream = tile index + 1); the new nuclei are merged in tile order.
//!   Each tile's output depends only on the seed, its index and the nuclei of the earlier
//!   colours, so the nuclei are bit-identical for any thread count. *When a tile stops* keeps the
//!   statistics of plain RSA: a count per tile would not (boundary tiles and bulk tiles reach
//!   different densities, and any split of $N$ by area shifts the bulk's nearest-neighbour
//!   distances). Instead each tile keeps the time of RSA as a Poisson arrival process of unit
//!   rate per unit area: a candidate is one arrival in the active cells, $1/|\text{active}|$ after
//!   the previous one (the arrivals in dropped cells, all rejected, are not drawn). Every tile runs
//!   to one time $T$, the time at which a pilot — the grid method on a free square of
//!   $4 \times 4$ tiles with its own stream, filled in steps of a count rather than to
//!   saturation — reaches, in its central $2 \times 2$ tiles, the
//!   density of the interior nuclei over $\Omega_h$ (the number left to place over
//!   $|\Omega_h|$). If that gives more than $N$ in all, the earliest arrivals are kept (ties by
//!   tile, then order: the state of each tile at an earlier time); if fewer (the boundary's
//!   strip holds no interior nuclei, so the bulk needs a little more), the grid method over the
//!   whole domain, with its own stream, adds the rest from that state — random sequential
//!   addition continued. Tiles that no boundary segment comes near (farther than the edge
//!   grid's bucket from any cell a segment may cross) skip the tests of $\Omega_h$, the
//!   diametral discs and the margin, which all pass there; tiles wholly outside are skipped.
//!   Like the grid sampler it stops at $N$, below the jamming limit: neither is a maximal
//!   sampling (at $d_{\min} = 0.8\,s$ a few uncovered gaps remain, as in plain RSA).
//!   `tests/sampler.rs` compares it with plain RSA as the grid sampler is (20 seeds, a 40 mm
//!   square with a hole, 16 tiles): the same counts and minimum distance, nearest-neighbour
//!   distances KS $p = 0.047$ (grid sampler: 0.125), radial distribution functions within 0.021
//!   (tolerance 0.05); within $d_{\min}$ of a tile edge the density is 1.000 of plain RSA's
//!   there and the mean nearest-neighbour distance 0.996 (tolerances 3 % and 1 %), away from the
//!   edges 0.8766 against 0.8767; 1 and 2 threads give the same
//!   bits on four domains (with holes, polygons, a margin).
//!
//! Candidates are drawn from [`NucleiRng`] (ChaCha8, seeded from a `u64`): a fixed sequence of
//! bits on every platform, turned into `f64` by the top 53 bits, so the nuclei are identical on
//! every machine and thread count.

use rand_core::{Rng, SeedableRng};
use rayon::prelude::*;

use crate::domain::{Domain, Outline, Shape};
use crate::region::{Region, RegionShape};
use crate::size::SizeField;
use crate::{GeometryError, PartId, Point2, check_positive};

/// The random generator of the nuclei: ChaCha8, value-stable across platforms and versions.
pub type NucleiRng = rand_chacha::ChaCha8Rng;

/// Parameters of the random nuclei.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NucleiParams {
    /// Mean cell size $s$ (mm): the mean cell area is $s^2$.
    pub s: f64,
    /// Minimum distance between nuclei (mm); `None` means the default $0.8\,s$.
    pub d_min: Option<f64>,
    /// The seed of [`NucleiRng`].
    pub seed: u64,
    /// Least distance of an interior nucleus from the boundary line (mm); 0 (the default):
    /// no such condition (see the module docs).
    pub boundary_margin: f64,
}

impl NucleiParams {
    /// Cell size `s` with the default $d_{\min} = 0.8\,s$.
    pub fn new(s: f64, seed: u64) -> Self {
        Self {
            s,
            d_min: None,
            seed,
            boundary_margin: 0.0,
        }
    }

    /// The minimum distance in force (mm).
    pub fn d_min(&self) -> f64 {
        self.d_min.unwrap_or(0.8 * self.s)
    }
}

/// A set of nuclei with their boundary tags (empty for interior nuclei).
#[derive(Debug, Clone, PartialEq)]
pub struct Nuclei {
    /// Positions (mm).
    pub points: Vec<Point2>,
    /// Boundary parts of each nucleus, sorted by id.
    pub tags: Vec<Vec<PartId>>,
}

/// Uniform `f64` in `[0, 1)` from the top 53 bits of one draw.
pub(crate) fn uniform01(rng: &mut NucleiRng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Where a boundary nucleus sits on its component: what splitting a subsegment needs.
#[derive(Debug, Clone, Copy)]
enum At {
    /// On edge `edge` of a polygon; `corner`: at its first vertex.
    Edge { edge: usize, corner: bool },
    /// On a circle at polar angle `phi`.
    Arc { phi: f64 },
}

/// A boundary nucleus during the construction.
#[derive(Debug, Clone)]
struct BoundaryNucleus {
    p: Point2,
    tags: Vec<PartId>,
    at: At,
}

/// The nuclei a circle of radius `radius` gets at spacing `s`: $\mathrm{round}(2\pi r/s)$ (made
/// even on a disc's rim); a circle smaller than that rule allows (fewer than 3) gets 6, at the
/// local spacing $r$ of its own size.
fn circle_count(radius: f64, s: f64, rim: bool) -> usize {
    let n = if rim {
        2 * (std::f64::consts::PI * radius / s).round() as usize
    } else {
        (std::f64::consts::TAU * radius / s).round() as usize
    };
    if n < 3 { SMALL_CIRCLE_NUCLEI } else { n }
}

/// The parameters $t \in [0, 1)$ of the nuclei of the edge from `a` to `b` (its first vertex
/// included, its last excluded): $\max(1, \mathrm{round}(L/s))$ equal segments where $h = s$
/// along it; otherwise $\mathrm{round}(\int dl/h)$ segments of equal $\int dl/h$.
fn edge_params(a: Point2, b: Point2, s: f64, field: &SizeField) -> Vec<f64> {
    let len = (b - a).norm();
    let graded = (!field.is_uniform())
        .then(|| graded_params(len, s, |t| field.h(a + t * (b - a))))
        .flatten();
    match graded {
        None => {
            let ne = (len / s).round().max(1.0) as usize;
            (0..ne).map(|m| m as f64 / ne as f64).collect()
        }
        Some(table) => {
            let n = table.total().round().max(1.0) as usize;
            table.positions(n)
        }
    }
}

/// The polar angles of the nuclei of a circle, from the pole $\varphi = \pi/2$ on: equally
/// spaced ([`circle_count`]) where $h = s$ on it; otherwise $\mathrm{round}(\int dl/h)$ (made
/// even on a disc's rim) at equal $\int dl/h$, or 6 equally spaced if that is below 3.
fn circle_angles(centre: Point2, radius: f64, s: f64, rim: bool, field: &SizeField) -> Vec<f64> {
    let at = |t: f64| {
        let phi = std::f64::consts::FRAC_PI_2 + std::f64::consts::TAU * t;
        Point2::new(centre.x + radius * phi.cos(), centre.y + radius * phi.sin())
    };
    let graded = (!field.is_uniform())
        .then(|| graded_params(std::f64::consts::TAU * radius, s, |t| field.h(at(t))))
        .flatten();
    let ts: Vec<f64> = match graded {
        Some(table) => {
            let f = table.total();
            let n = if rim {
                2 * (0.5 * f).round() as usize
            } else {
                f.round() as usize
            };
            if n < 3 {
                let n = SMALL_CIRCLE_NUCLEI;
                (0..n).map(|k| k as f64 / n as f64).collect()
            } else {
                table.positions(n)
            }
        }
        None => {
            let n = circle_count(radius, s, rim);
            return (0..n)
                .map(|k| std::f64::consts::FRAC_PI_2 + std::f64::consts::TAU * k as f64 / n as f64)
                .collect();
        }
    };
    ts.into_iter()
        .map(|t| std::f64::consts::FRAC_PI_2 + std::f64::consts::TAU * t)
        .collect()
}

/// The cumulative $\int dl/h$ along a curve of length `len` parametrised by $t \in [0, 1]$.
struct Cumulative {
    t: Vec<f64>,
    f: Vec<f64>,
}

impl Cumulative {
    fn total(&self) -> f64 {
        *self.f.last().expect("at least two samples")
    }

    /// The parameters of `n` points at equal steps of the integral, the first at 0.
    fn positions(&self, n: usize) -> Vec<f64> {
        let step = self.total() / n as f64;
        let mut out = Vec::with_capacity(n);
        let mut k = 0;
        for m in 0..n {
            let target = step * m as f64;
            while k + 2 < self.f.len() && self.f[k + 1] <= target {
                k += 1;
            }
            let (f0, f1) = (self.f[k], self.f[k + 1]);
            let w = if f1 > f0 {
                (target - f0) / (f1 - f0)
            } else {
                0.0
            };
            out.push(self.t[k] + w.clamp(0.0, 1.0) * (self.t[k + 1] - self.t[k]));
        }
        out
    }
}

/// The integral table of $1/h$ along a curve (trapezoids at steps of $h/8$), or `None` if
/// $h = s$ at every sample (the uniform rule then applies).
fn graded_params(len: f64, s: f64, h: impl Fn(f64) -> f64) -> Option<Cumulative> {
    let h0 = h(0.0);
    let mut t = vec![0.0];
    let mut f = vec![0.0];
    let mut graded = h0 < s;
    let (mut tk, mut hk) = (0.0f64, h0);
    while tk < 1.0 {
        let dt = (0.125 * hk / len).max(1e-9);
        let tn = (tk + dt).min(1.0);
        let hn = h(tn);
        graded |= hn < s;
        let df = 0.5 * (tn - tk) * len * (1.0 / hk + 1.0 / hn);
        t.push(tn);
        f.push(f.last().expect("non-empty") + df);
        (tk, hk) = (tn, hn);
    }
    graded.then_some(Cumulative { t, f })
}

/// The nuclei of a circle below the spacing rule's 3 (a hole smaller than about $s/2$).
const SMALL_CIRCLE_NUCLEI: usize = 6;

/// The most passes of encroachment splitting (each at least halves the subsegments it splits;
/// a gap of $10^{-12}\,s$ needs about 40).
const MAX_SPLIT_PASSES: usize = 200;

/// Boundary nuclei of every component at spacing $h$ ($s$ where the field is uniform), each
/// component's in order around it.
fn initial_boundary(domain: &Domain, field: &SizeField) -> Vec<Vec<BoundaryNucleus>> {
    let s = field.s();
    let mut out = Vec::with_capacity(domain.components.len());
    for (ci, comp) in domain.components.iter().enumerate() {
        let mut ring = Vec::new();
        match &comp.shape {
            Shape::Polygon {
                vertices,
                edge_parts,
            } => {
                let n = vertices.len();
                for k in 0..n {
                    let (a, b) = (vertices[k], vertices[(k + 1) % n]);
                    let ts = edge_params(a, b, s, field);
                    for (m, &t) in ts.iter().enumerate() {
                        let mut tag = vec![edge_parts[k]];
                        if m == 0 {
                            tag.push(edge_parts[(k + n - 1) % n]);
                        }
                        tag.extend(comp.whole);
                        tag.sort();
                        ring.push(BoundaryNucleus {
                            p: a + t * (b - a),
                            tags: tag,
                            at: At::Edge {
                                edge: k,
                                corner: m == 0,
                            },
                        });
                    }
                }
            }
            Shape::Circle {
                centre,
                radius,
                part,
            } => {
                for phi in circle_angles(*centre, *radius, s, ci == 0, field) {
                    ring.push(BoundaryNucleus {
                        p: Point2::new(
                            centre.x + radius * phi.cos(),
                            centre.y + radius * phi.sin(),
                        ),
                        tags: vec![*part],
                        at: At::Arc { phi },
                    });
                }
            }
        }
        out.push(ring);
    }
    out
}

/// The nucleus that splits the subsegment from `a` to `b` (the next nucleus of the ring) of
/// component `comp`: the midpoint of a straight subsegment with no corner end or two; on a
/// subsegment with one corner end, the point at distance $2^m s$ from the corner nearest to its
/// middle (concentric shells: around a corner the nuclei of both edges then sit at the same
/// distances from it); the arc midpoint on a circle.
fn split_point(
    comp: &crate::domain::Component,
    a: &BoundaryNucleus,
    b: &BoundaryNucleus,
    s: f64,
) -> BoundaryNucleus {
    match (&comp.shape, a.at) {
        (Shape::Polygon { edge_parts, .. }, At::Edge { edge, corner }) => {
            let b_corner = matches!(b.at, At::Edge { corner: true, .. });
            let len = (b.p - a.p).norm();
            let p = if corner != b_corner {
                let (apex, other) = if corner { (a.p, b.p) } else { (b.p, a.p) };
                let m = (len / (2.0 * s)).log2().round();
                let d = s * m.exp2();
                apex + (other - apex) * (d / len)
            } else {
                midpoint(a.p, b.p)
            };
            let mut tags = vec![edge_parts[edge]];
            tags.extend(comp.whole);
            tags.sort();
            BoundaryNucleus {
                p,
                tags,
                at: At::Edge {
                    edge,
                    corner: false,
                },
            }
        }
        (
            Shape::Circle {
                centre,
                radius,
                part,
            },
            At::Arc { phi: pa },
        ) => {
            let At::Arc { phi: pb } = b.at else {
                unreachable!("a circle's nuclei are on arcs")
            };
            let phi = pa + 0.5 * (pb - pa).rem_euclid(std::f64::consts::TAU);
            BoundaryNucleus {
                p: Point2::new(centre.x + radius * phi.cos(), centre.y + radius * phi.sin()),
                tags: vec![*part],
                at: At::Arc { phi },
            }
        }
        _ => unreachable!("a nucleus's position matches its component's shape"),
    }
}

/// Splits every boundary subsegment encroached by a boundary nucleus (one strictly inside its
/// diametral disc, whatever component it is on) until none is; returns the number of splits.
fn split_encroached(
    domain: &Domain,
    rings: &mut [Vec<BoundaryNucleus>],
    s: f64,
) -> Result<usize, GeometryError> {
    let (lo, hi) = domain.bounding_box();
    let mut splits = 0;
    for _ in 0..MAX_SPLIT_PASSES {
        let max_half = rings
            .iter()
            .flat_map(|r| (0..r.len()).map(move |k| 0.5 * (r[(k + 1) % r.len()].p - r[k].p).norm()))
            .fold(0.0, f64::max);
        let all: Vec<Point2> = rings.iter().flatten().map(|b| b.p).collect();
        let mut grid = Grid::new(lo, hi, max_half.max(1e-6 * s));
        for p in &all {
            grid.insert(*p);
        }
        let mut split_now = 0;
        for (ci, ring) in rings.iter_mut().enumerate() {
            let m = ring.len();
            let mut next = Vec::with_capacity(m);
            for k in 0..m {
                let (a, b) = (&ring[k], &ring[(k + 1) % m]);
                next.push(a.clone());
                let (pa, pb) = (a.p, b.p);
                let encroached = grid.any_near(midpoint(pa, pb), |j| {
                    let c = all[j];
                    c != pa && c != pb && (pa - c).dot(&(pb - c)) < 0.0
                });
                if encroached {
                    next.push(split_point(&domain.components[ci], a, b, s));
                    split_now += 1;
                }
            }
            *ring = next;
        }
        if split_now == 0 {
            return Ok(splits);
        }
        splits += split_now;
    }
    Err(GeometryError::BoundaryRefinementStalled {
        passes: MAX_SPLIT_PASSES,
        splits,
    })
}

/// Boundary nuclei of every component, their tags, and the region $\Omega_h$ they bound: at
/// spacing $s$, then every subsegment encroached by another boundary nucleus split (see the
/// module docs).
pub(crate) fn boundary_nuclei(
    domain: &Domain,
    field: &SizeField,
) -> Result<(Nuclei, Region), GeometryError> {
    let s = field.s();
    let mut rings = initial_boundary(domain, field);
    split_encroached(domain, &mut rings, s)?;
    let mut points = Vec::new();
    let mut tags: Vec<Vec<PartId>> = Vec::new();
    let mut outer = None;
    let mut holes = Vec::new();
    for (ci, (comp, ring)) in domain.components.iter().zip(rings).enumerate() {
        let ring_points: Vec<Point2> = ring.iter().map(|b| b.p).collect();
        points.extend_from_slice(&ring_points);
        tags.extend(ring.into_iter().map(|b| b.tags));
        let shape = match &comp.shape {
            Shape::Polygon { vertices, .. } => RegionShape::Polygon {
                vertices: vertices.clone(),
            },
            Shape::Circle { centre, .. } => RegionShape::inscribed(*centre, ring_points),
        };
        if ci == 0 {
            outer = Some(shape);
        } else {
            holes.push(shape);
        }
    }
    let region = Region {
        outer: outer.expect("a domain has an outer boundary"),
        holes,
    };
    Ok((Nuclei { points, tags }, region))
}

/// Consecutive boundary nuclei on each component (the boundary edges of $\Omega_h$).
pub(crate) fn boundary_edges(domain: &Domain, nuclei: &Nuclei) -> Vec<(Point2, Point2)> {
    // Boundary nuclei are generated component by component, in order around each shape.
    let mut edges = Vec::with_capacity(nuclei.points.len());
    let mut start = 0;
    for comp in &domain.components {
        let parts: Vec<PartId> = match &comp.shape {
            Shape::Polygon { edge_parts, .. } => edge_parts.clone(),
            Shape::Circle { part, .. } => vec![*part],
        };
        let mut end = start;
        while end < nuclei.points.len() && nuclei.tags[end].iter().any(|t| parts.contains(t)) {
            end += 1;
        }
        for k in start..end {
            let next = if k + 1 == end { start } else { k + 1 };
            edges.push((nuclei.points[k], nuclei.points[next]));
        }
        start = end;
    }
    edges
}

/// A uniform grid of buckets over a box: linked lists of indices per grid cell.
pub(crate) struct Grid {
    lo: Point2,
    /// The side of a bucket.
    size: f64,
    nx: usize,
    ny: usize,
    head: Vec<u32>,
    next: Vec<u32>,
}

impl Grid {
    pub(crate) fn new(lo: Point2, hi: Point2, size: f64) -> Self {
        let nx = (((hi.x - lo.x) / size).ceil() as usize).max(1) + 1;
        let ny = (((hi.y - lo.y) / size).ceil() as usize).max(1) + 1;
        Self {
            lo,
            size,
            nx,
            ny,
            head: vec![u32::MAX; nx * ny],
            next: Vec::new(),
        }
    }

    fn cell(&self, p: Point2) -> (usize, usize) {
        // Clamped to >= 0 first, the cast's truncation is the floor.
        let i = ((p.x - self.lo.x) / self.size).clamp(0.0, (self.nx - 1) as f64);
        let j = ((p.y - self.lo.y) / self.size).clamp(0.0, (self.ny - 1) as f64);
        (i as usize, j as usize)
    }

    /// Inserts item number `self.next.len()` at `p`.
    pub(crate) fn insert(&mut self, p: Point2) {
        let (i, j) = self.cell(p);
        let id = self.next.len() as u32;
        self.next.push(self.head[j * self.nx + i]);
        self.head[j * self.nx + i] = id;
    }

    /// Whether `pred` holds for any item in the grid cells within `r` of `p` (a box of them).
    pub(crate) fn any_within(
        &self,
        p: Point2,
        r: f64,
        mut pred: impl FnMut(usize) -> bool,
    ) -> bool {
        let (i0, j0) = self.cell(Point2::new(p.x - r, p.y - r));
        let (i1, j1) = self.cell(Point2::new(p.x + r, p.y + r));
        for jj in j0..=j1 {
            for ii in i0..=i1 {
                let mut k = self.head[jj * self.nx + ii];
                while k != u32::MAX {
                    if pred(k as usize) {
                        return true;
                    }
                    k = self.next[k as usize];
                }
            }
        }
        false
    }

    /// Whether `pred` holds for any item in the 3 × 3 block of grid cells around `p`.
    pub(crate) fn any_near(&self, p: Point2, mut pred: impl FnMut(usize) -> bool) -> bool {
        let (i, j) = self.cell(p);
        for jj in j.saturating_sub(1)..=(j + 1).min(self.ny - 1) {
            for ii in i.saturating_sub(1)..=(i + 1).min(self.nx - 1) {
                let mut k = self.head[jj * self.nx + ii];
                while k != u32::MAX {
                    if pred(k as usize) {
                        return true;
                    }
                    k = self.next[k as usize];
                }
            }
        }
        false
    }
}

/// How the interior nuclei of random sequential addition are drawn. Both give the same point
/// process: each new nucleus uniform over the part of $\Omega_h$ not yet excluded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Sampler {
    /// Candidates from a background grid whose covered cells are dropped (the default; see the
    /// module docs).
    #[default]
    Grid,
    /// Plain RSA: candidates uniform over the bounding box (the reference).
    Plain,
    /// The grid method tile by tile, the tiles of one colour in parallel, each to one time of
    /// random sequential addition (opt-in; see the module docs): the same nuclei for any thread
    /// count, not those of [`Sampler::Grid`].
    Tiled,
}

/// Refinements of the background grid of [`Sampler::Grid`] (level 0 has cells of side
/// $d_{\min}/2$; level 5 of side $d_{\min}/64$).
pub(crate) const GRID_LEVELS: u32 = 5;

/// The checked $s$, $d_{\min}$ and boundary margin of `params`.
pub(crate) fn checked_params(
    domain: &Domain,
    params: &NucleiParams,
) -> Result<(f64, f64, f64), GeometryError> {
    let s = params.s;
    check_positive(|| "mean cell size s".into(), s)?;
    let d_min = params.d_min();
    check_positive(|| "minimum distance d_min".into(), d_min)?;
    let area = domain.area();
    if s * s >= area {
        return Err(GeometryError::CellSizeTooLarge { s, area });
    }
    if d_min > 0.83 * s {
        return Err(GeometryError::MinDistanceTooLarge {
            d_min,
            s,
            limit: 0.83 * s,
        });
    }
    let margin = params.boundary_margin;
    if !(margin.is_finite() && (0.0..s).contains(&margin)) {
        return Err(GeometryError::NonPositive {
            what: format!(
                "s - boundary_margin (boundary_margin = {margin} mm must be >= 0 and < s = {s} mm)"
            ),
            value: s - margin,
        });
    }
    Ok((s, d_min, margin))
}

/// Boundary nuclei plus interior nuclei by random sequential addition (see the module docs),
/// with the default [`Sampler::Grid`].
///
/// # Errors
/// Non-finite or non-positive `s` or `d_min`; `s² ≥` the domain's area; $d_{\min} > 0.83\,s$; a
/// circle with fewer than 3 nuclei; RSA stalled.
pub fn generate_nuclei(domain: &Domain, params: &NucleiParams) -> Result<Nuclei, GeometryError> {
    generate_nuclei_with(domain, params, Sampler::default())
}

/// As [`generate_nuclei`], with the given sampler.
///
/// # Errors
/// As [`generate_nuclei`].
pub fn generate_nuclei_with(
    domain: &Domain,
    params: &NucleiParams,
    sampler: Sampler,
) -> Result<Nuclei, GeometryError> {
    let (s, d_min, margin) = checked_params(domain, params)?;
    let (mut nuclei, region) = boundary_nuclei(domain, &SizeField::uniform(s))?;
    let target = (region.area() / (s * s)).round() as usize;
    if nuclei.points.len() >= target {
        return Ok(nuclei);
    }
    let (lo, hi) = region.bounding_box();
    let mut grid = Grid::new(lo, hi, d_min);
    for p in &nuclei.points {
        grid.insert(*p);
    }
    let edges = boundary_edges(domain, &nuclei);
    let max_half = edges
        .iter()
        .map(|(a, b)| 0.5 * (b - a).norm())
        .fold(0.0, f64::max);
    // A grid cell at least as large as half an edge plus the margin: the 3 × 3 block around a
    // candidate then holds the midpoint of every edge within the margin of it.
    let mut edge_grid = Grid::new(lo, hi, (max_half + margin).max(d_min));
    for (a, b) in &edges {
        edge_grid.insert(midpoint(*a, *b));
    }
    let max_rejections = 1_000_000usize.max(100 * target);
    let (w, h) = (hi.x - lo.x, hi.y - lo.y);
    nuclei.points.reserve(target - nuclei.points.len());
    let rsa = Rsa {
        region: &region,
        edges: &edges,
        edge_grid: &edge_grid,
        d2: d_min * d_min,
        margin,
        bounded: true,
    };
    let stalled = |placed: usize, rejections: usize| GeometryError::RsaStalled {
        placed,
        target,
        rejections,
    };
    match sampler {
        Sampler::Plain => {
            let mut rng = NucleiRng::seed_from_u64(params.seed);
            let mut rejections = 0usize;
            while nuclei.points.len() < target {
                let c = Point2::new(
                    lo.x + w * uniform01(&mut rng),
                    lo.y + h * uniform01(&mut rng),
                );
                if !region.contains(c) {
                    continue;
                }
                if !rsa.valid(c, &nuclei.points, &grid) {
                    rejections += 1;
                    if rejections > max_rejections {
                        return Err(stalled(nuclei.points.len(), rejections));
                    }
                    continue;
                }
                rejections = 0;
                grid.insert(c);
                nuclei.points.push(c);
            }
        }
        Sampler::Grid => {
            let lattice = Lattice::new(&region, lo, w, h, d_min);
            let mut rng = NucleiRng::seed_from_u64(params.seed);
            let all = lattice.all();
            let active = lattice.active(&rsa, all, &nuclei.points, &grid);
            lattice
                .fill(
                    &rsa,
                    all,
                    active,
                    &mut nuclei.points,
                    &mut grid,
                    &mut rng,
                    target,
                    max_rejections,
                    None,
                )
                .map_err(|rejections| stalled(nuclei.points.len(), rejections))?;
        }
        Sampler::Tiled => {
            let lattice = Lattice::new(&region, lo, w, h, d_min);
            tiled(
                &rsa,
                &lattice,
                &mut nuclei.points,
                &mut grid,
                params.seed,
                target,
            )
            .map_err(|rejections| stalled(nuclei.points.len(), rejections))?;
        }
    }
    nuclei.tags.resize(nuclei.points.len(), Vec::new());
    hilbert_order(&mut nuclei, lo, w, h);
    Ok(nuclei)
}

/// What the tests of random sequential addition read (fixed while nuclei are added).
struct Rsa<'a> {
    region: &'a Region,
    edges: &'a [(Point2, Point2)],
    /// The midpoints of `edges`, in buckets at least as large as half an edge plus the margin.
    edge_grid: &'a Grid,
    /// $d_{\min}^2$.
    d2: f64,
    margin: f64,
    /// Whether the tests of $\Omega_h$ and its edges apply: `false` only for the points of a
    /// tile of [`Sampler::Tiled`] that no boundary segment comes near (inside $\Omega_h$, and
    /// farther from every edge than any of those tests reaches), where they all pass.
    bounded: bool,
}

impl Rsa<'_> {
    /// Whether `c` lies in the open diametral disc of a boundary edge.
    fn in_diametral_disc(&self, c: Point2) -> bool {
        self.bounded
            && self.edge_grid.any_near(c, |k| {
                let (a, b) = self.edges[k];
                (a - c).dot(&(b - c)) < 0.0
            })
    }

    /// Whether `c` lies closer than the boundary margin to the boundary line.
    fn near_line(&self, c: Point2) -> bool {
        self.bounded
            && self.margin > 0.0
            && self.edge_grid.any_near(c, |k| {
                let (a, b) = self.edges[k];
                segment_distance_squared(c, a, b) < self.margin * self.margin
            })
    }

    /// Whether `c` lies in $\Omega_h$.
    fn inside(&self, c: Point2) -> bool {
        !self.bounded || self.region.contains(c)
    }

    /// Whether `c` may be added to `points` (bucketed in `grid`).
    fn valid(&self, c: Point2, points: &[Point2], grid: &Grid) -> bool {
        self.inside(c)
            && !grid.any_near(c, |k| (points[k] - c).norm_squared() < self.d2)
            && !self.in_diametral_disc(c)
            && !self.near_line(c)
    }

    /// Whether the cell of corners `c` holds no valid point: one exclusion disc or one
    /// diametral disc (both open, both convex) holds its four corners.
    fn covered(&self, c: &[Point2; 4], points: &[Point2], grid: &Grid) -> bool {
        let centre = midpoint(c[0], c[3]);
        grid.any_near(centre, |k| disc_covers(points[k], c, self.d2)) || self.edge_covers(c)
    }

    /// Whether one diametral disc holds the four corners `c` of a cell.
    fn edge_covers(&self, c: &[Point2; 4]) -> bool {
        self.bounded
            && self.edge_grid.any_near(c[0], |k| {
                let (a, b) = self.edges[k];
                c.iter().all(|q| (a - q).dot(&(b - q)) < 0.0)
            })
    }
}

/// Whether the open disc of squared radius `d2` around `p` holds the four corners `c` of a cell:
/// whether the farthest one is closer than that. Its squared distance is the larger square in x
/// plus the larger in y (rounding is monotone: exactly the largest of the four corners' sums).
fn disc_covers(p: Point2, c: &[Point2; 4], d2: f64) -> bool {
    let far = |p: f64, a: f64, b: f64| ((p - a) * (p - a)).max((p - b) * (p - b));
    far(p.x, c[0].x, c[3].x) + far(p.y, c[0].y, c[3].y) < d2
}

/// The level-0 background grid of [`Sampler::Grid`] and [`Sampler::Tiled`]: `nx` × `ny` cells
/// of side $a_0 = d_{\min}/2$ from `lo` (diagonal $0.71\,d_{\min}$: a nucleus covers its own
/// cell), and which of them a boundary segment may cross.
struct Lattice {
    lo: Point2,
    a0: f64,
    nx: usize,
    ny: usize,
    /// Cells a boundary segment may cross (a superset: the segment's box, one cell wider).
    boundary: Vec<bool>,
}

/// A rectangle of level-0 cells, `i0..i1` × `j0..j1`.
#[derive(Debug, Clone, Copy)]
struct CellRect {
    i0: usize,
    i1: usize,
    j0: usize,
    j1: usize,
}

impl Lattice {
    fn new(region: &Region, lo: Point2, w: f64, h: f64, d_min: f64) -> Self {
        let a0 = 0.5 * d_min;
        let nx = ((w / a0).ceil() as usize).max(1);
        let ny = ((h / a0).ceil() as usize).max(1);
        let mut boundary = vec![false; nx * ny];
        for ring in region.rings() {
            for k in 0..ring.len() {
                let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
                let index = |x: f64, n: usize| ((x / a0).floor().max(0.0) as usize).min(n - 1);
                let (i0, i1) = (
                    index(a.x.min(b.x) - lo.x, nx).saturating_sub(1),
                    (index(a.x.max(b.x) - lo.x, nx) + 1).min(nx - 1),
                );
                let (j0, j1) = (
                    index(a.y.min(b.y) - lo.y, ny).saturating_sub(1),
                    (index(a.y.max(b.y) - lo.y, ny) + 1).min(ny - 1),
                );
                for j in j0..=j1 {
                    for i in i0..=i1 {
                        boundary[j * nx + i] = true;
                    }
                }
            }
        }
        Self {
            lo,
            a0,
            nx,
            ny,
            boundary,
        }
    }

    /// Every cell.
    fn all(&self) -> CellRect {
        CellRect {
            i0: 0,
            i1: self.nx,
            j0: 0,
            j1: self.ny,
        }
    }

    /// The corners of cell `(i, j)` of side `size` (the cells of a level are numbered from
    /// `lo` like those of level 0).
    fn corners(&self, i: u32, j: u32, size: f64) -> [Point2; 4] {
        let (x0, y0) = (self.lo.x + i as f64 * size, self.lo.y + j as f64 * size);
        [
            Point2::new(x0, y0),
            Point2::new(x0 + size, y0),
            Point2::new(x0, y0 + size),
            Point2::new(x0 + size, y0 + size),
        ]
    }

    /// The level-0 cells of `rect` inside $\Omega_h$ or crossed by its boundary and not
    /// covered by `points`, row by row.
    fn active(
        &self,
        rsa: &Rsa<'_>,
        rect: CellRect,
        points: &[Point2],
        grid: &Grid,
    ) -> Vec<(u32, u32)> {
        let row = |j: usize| {
            (rect.i0..rect.i1).filter_map(move |i| {
                let c = self.corners(i as u32, j as u32, self.a0);
                // A cell no boundary segment crosses is inside Ω_h if its centre is.
                let keep = (self.boundary[j * self.nx + i] || rsa.inside(midpoint(c[0], c[3])))
                    && !rsa.covered(&c, points, grid);
                keep.then_some((i as u32, j as u32))
            })
        };
        if rect.i1 - rect.i0 >= PARALLEL_ROW {
            (rect.j0..rect.j1)
                .into_par_iter()
                .flat_map_iter(row)
                .collect()
        } else {
            (rect.j0..rect.j1).flat_map(row).collect()
        }
    }

    /// Random sequential addition into the cells of `rect` by the grid method (see the module
    /// docs), from the level-0 cells `active` (every cell of `rect` that may hold a valid
    /// point, [`Lattice::active`]; cells covered since cost rejections only), until `points`
    /// holds `target` points, each added to `grid` too. `Err` with the
    /// count of consecutive rejections if no cell is left (or too many rejections in a row)
    /// first.
    #[allow(clippy::too_many_arguments)]
    fn fill(
        &self,
        rsa: &Rsa<'_>,
        rect: CellRect,
        mut active: Vec<(u32, u32)>,
        points: &mut Vec<Point2>,
        grid: &mut Grid,
        rng: &mut NucleiRng,
        target: usize,
        max_rejections: usize,
        mut clock: Option<Clock<'_>>,
    ) -> Result<(), usize> {
        let (a0, d2) = (self.a0, rsa.d2);
        let mut now = clock.as_ref().map_or(0.0, |c| c.start);
        // Level 0 only: each cell's position in `active` (u32::MAX once dropped), so that the
        // cells a new nucleus covers by itself are dropped at once.
        let rw = rect.i1 - rect.i0;
        let mut pos = Positions {
            at: vec![u32::MAX; rw * (rect.j1 - rect.j0)],
            rect,
        };
        for (k, &cell) in active.iter().enumerate() {
            *pos.get(cell) = k as u32;
        }
        // d_min = 2 a0: a cell farther than reach cells holds no point within d_min.
        let reach = ((2.0 * a0) / a0).ceil() as i64 + 1;
        let (mut size, mut level, mut level_rejections) = (a0, 0u32, 0usize);
        let mut rejections = 0usize;
        while points.len() < target {
            if active.is_empty() {
                return Err(rejections);
            }
            if level_rejections >= active.len() && level < GRID_LEVELS {
                // Refine: split every cell not covered into four, keeping those not covered.
                // Each cell's children depend on that cell alone: in parallel, in order.
                let half = 0.5 * size;
                let children = |&(i, j): &(u32, u32)| {
                    let mut out = [None; 4];
                    let c = self.corners(i, j, size);
                    // A nucleus whose disc holds the cell's or a child's corners holds a point
                    // within round-off of the cell's centre: gather those within d_min + size
                    // of it once for the five tests.
                    let centre = midpoint(c[0], c[3]);
                    let reach2 = (d2.sqrt() + size).powi(2);
                    let mut near = [Point2::origin(); NEAR];
                    let mut n = 0;
                    let overflow = grid.any_near(centre, |k| {
                        let p = points[k];
                        if (p - centre).norm_squared() < reach2 {
                            if n == NEAR {
                                return true;
                            }
                            near[n] = p;
                            n += 1;
                        }
                        false
                    });
                    let covered = |c: &[Point2; 4]| {
                        if overflow {
                            rsa.covered(c, points, grid)
                        } else {
                            near[..n].iter().any(|p| disc_covers(*p, c, d2)) || rsa.edge_covers(c)
                        }
                    };
                    if !covered(&c) {
                        for (o, (di, dj)) in out.iter_mut().zip([(0, 0), (1, 0), (0, 1), (1, 1)]) {
                            let (ci, cj) = (2 * i + di, 2 * j + dj);
                            if !covered(&self.corners(ci, cj, half)) {
                                *o = Some((ci, cj));
                            }
                        }
                    }
                    out.into_iter().flatten()
                };
                active = if active.len() >= PARALLEL_CELLS {
                    active.par_iter().flat_map_iter(children).collect()
                } else {
                    active.iter().flat_map(children).collect()
                };
                if level == 0 {
                    pos.at = Vec::new();
                }
                size = half;
                level += 1;
                level_rejections = 0;
                continue;
            }
            // One arrival of unit rate per unit area in the active cells' area.
            now += 1.0 / (active.len() as f64 * size * size);
            if clock.as_ref().is_some_and(|c| now > c.until) {
                return Ok(());
            }
            let k = ((uniform01(rng) * active.len() as f64) as usize).min(active.len() - 1);
            let (i, j) = active[k];
            let c = Point2::new(
                self.lo.x + (i as f64 + uniform01(rng)) * size,
                self.lo.y + (j as f64 + uniform01(rng)) * size,
            );
            if !rsa.valid(c, points, grid) {
                // A rejection is the moment to test whether the cell is covered.
                if rsa.covered(&self.corners(i, j, size), points, grid) {
                    if level == 0 {
                        pos.drop_cell(&mut active, k);
                    } else {
                        active.swap_remove(k);
                    }
                }
                rejections += 1;
                level_rejections += 1;
                if rejections > max_rejections {
                    return Err(rejections);
                }
                continue;
            }
            rejections = 0;
            grid.insert(c);
            points.push(c);
            if let Some(c) = clock.as_mut() {
                c.times.push(now);
            }
            if level == 0 {
                // Drop the level-0 cells the new nucleus covers by itself.
                let (ci, cj) = (
                    // c lies in the lattice: the truncation is the floor.
                    ((c.x - self.lo.x) / a0) as i64,
                    ((c.y - self.lo.y) / a0) as i64,
                );
                for jj in (cj - reach).max(rect.j0 as i64)..=(cj + reach).min(rect.j1 as i64 - 1) {
                    for ii in
                        (ci - reach).max(rect.i0 as i64)..=(ci + reach).min(rect.i1 as i64 - 1)
                    {
                        let cell = (ii as u32, jj as u32);
                        let at = *pos.get(cell);
                        if at != u32::MAX && disc_covers(c, &self.corners(cell.0, cell.1, a0), d2) {
                            pos.drop_cell(&mut active, at as usize);
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// The time of random sequential addition in [`Lattice::fill`]: Poisson arrivals of unit rate
/// per unit area, each candidate one arrival in the active cells (the arrivals in dropped cells,
/// all rejected, are not drawn), counted by its expected spacing $1/|\text{active}|$.
struct Clock<'a> {
    /// The time at the start of the fill.
    start: f64,
    /// The fill stops at this time.
    until: f64,
    /// The time of each point added.
    times: &'a mut Vec<f64>,
}

/// Each level-0 cell's position in the list of active cells (`u32::MAX`: not in it).
struct Positions {
    at: Vec<u32>,
    rect: CellRect,
}

impl Positions {
    fn get(&mut self, (i, j): (u32, u32)) -> &mut u32 {
        let rw = self.rect.i1 - self.rect.i0;
        &mut self.at[(j as usize - self.rect.j0) * rw + (i as usize - self.rect.i0)]
    }

    /// Removes entry `k` of the level-0 active cells, keeping the positions up to date.
    fn drop_cell(&mut self, active: &mut Vec<(u32, u32)>, k: usize) {
        *self.get(active[k]) = u32::MAX;
        active.swap_remove(k);
        if let Some(&moved) = active.get(k) {
            *self.get(moved) = k as u32;
        }
    }
}

/// The most nuclei a refinement gathers around a cell before it falls back to the grid.
const NEAR: usize = 24;

/// Rows of at least this many cells are scanned in parallel.
const PARALLEL_ROW: usize = 256;

/// A refinement of at least this many active cells runs in parallel.
const PARALLEL_CELLS: usize = 4096;

/// Numbers the interior nuclei along a Hilbert curve over the box from `lo` of size `w` × `h`.
pub(crate) fn hilbert_order(nuclei: &mut Nuclei, lo: Point2, w: f64, h: f64) {
    // Number the interior nuclei along a Hilbert curve: neighbouring cells get nearby ids, which
    // keeps every later pass over cells, triangles and matrix columns cache-friendly. (Sorting by
    // an integer key with the RSA index as tie-break is deterministic.)
    let nb = nuclei.points.len() - nuclei.tags.iter().filter(|t| t.is_empty()).count();
    let scale = (1u32 << 16) as f64 - 1.0;
    let mut keyed: Vec<(u64, Point2)> = nuclei.points[nb..]
        .par_iter()
        .map(|p| {
            let i = ((p.x - lo.x) / w * scale).clamp(0.0, scale) as u32;
            let j = ((p.y - lo.y) / h * scale).clamp(0.0, scale) as u32;
            (hilbert_index(i, j), *p)
        })
        .collect();
    // Stable, as the sequential sort: the same order for any thread count.
    keyed.par_sort_by_key(|k| k.0);
    for (k, (_, p)) in keyed.into_iter().enumerate() {
        nuclei.points[nb + k] = p;
    }
}

/// The side of a tile of [`Sampler::Tiled`] in level-0 cells ($16\,d_{\min}$).
pub(crate) const TILE_CELLS: usize = 32;

/// [`Sampler::Tiled`]: the interior nuclei up to `target` in all, tile by tile (see the module
/// docs); `points` (bucketed in `grid`) holds the boundary nuclei on entry. `Err` with the
/// count of consecutive rejections if the final pass over the whole domain stalls.
fn tiled(
    rsa: &Rsa<'_>,
    lattice: &Lattice,
    points: &mut Vec<Point2>,
    grid: &mut Grid,
    seed: u64,
    target: usize,
) -> Result<(), usize> {
    let (tx, ty) = (
        lattice.nx.div_ceil(TILE_CELLS),
        lattice.ny.div_ceil(TILE_CELLS),
    );
    let rect = |t: usize| {
        let (ti, tj) = (t % tx, t / tx);
        CellRect {
            i0: ti * TILE_CELLS,
            i1: ((ti + 1) * TILE_CELLS).min(lattice.nx),
            j0: tj * TILE_CELLS,
            j1: ((tj + 1) * TILE_CELLS).min(lattice.ny),
        }
    };
    // The tiles a boundary segment comes near: within the reach of the boundary tests (the
    // edge grid's bucket side) of a cell a segment may cross.
    let reach = (rsa.edge_grid.size / lattice.a0).ceil() as usize + 1;
    let mut near = vec![false; tx * ty];
    for j in 0..lattice.ny {
        for i in 0..lattice.nx {
            if lattice.boundary[j * lattice.nx + i] {
                let tiles = |c: usize, n: usize| {
                    c.saturating_sub(reach) / TILE_CELLS..=((c + reach) / TILE_CELLS).min(n - 1)
                };
                for tj in tiles(j, ty) {
                    for ti in tiles(i, tx) {
                        near[tj * tx + ti] = true;
                    }
                }
            }
        }
    }
    // A tile no segment comes near lies wholly inside Ω_h or wholly outside it.
    let inside: Vec<bool> = (0..tx * ty)
        .map(|t| {
            let r = rect(t);
            let (a, b) = (
                lattice.corners(r.i0 as u32, r.j0 as u32, lattice.a0)[0],
                lattice.corners(r.i1 as u32, r.j1 as u32, lattice.a0)[0],
            );
            near[t] || rsa.region.contains(midpoint(a, b))
        })
        .collect();
    let tile_rsa = |t: usize| Rsa {
        bounded: near[t],
        ..*rsa
    };
    let d_min = 2.0 * lattice.a0;
    // The time at which the bulk reaches the density of the interior nuclei over all of Ω_h
    // (an underestimate near the boundary, whose strip has none: the final pass adds those).
    let boundary = points.len();
    let want = target - boundary;
    let until = rsa_time(rsa, lattice.a0, want as f64 / rsa.region.area(), seed);
    let max_rejections = 100_000usize;
    // The interior nuclei with their arrival times and tiles, in the order added.
    let mut stamped: Vec<(f64, usize)> = Vec::new();
    // Colours 0..4 by the parities of the tile's column and row: two tiles of one colour are a
    // whole tile (16 d_min) apart, so neither's nuclei can exclude a point of the other.
    for colour in 0..4 {
        let tiles: Vec<usize> = (0..tx * ty)
            .filter(|&t| inside[t] && (t % tx) % 2 + 2 * ((t / tx) % 2) == colour)
            .collect();
        let added: Vec<(Vec<Point2>, Vec<f64>)> = tiles
            .par_iter()
            .map(|&t| {
                let r = rect(t);
                let c = lattice.corners(r.i0 as u32, r.j0 as u32, lattice.a0);
                let far = lattice.corners(r.i1 as u32, r.j1 as u32, lattice.a0)[0];
                // The nuclei that may exclude a point of the tile: within d_min of it.
                let (lo, hi) = (
                    Point2::new(c[0].x - d_min, c[0].y - d_min),
                    Point2::new(far.x + d_min, far.y + d_min),
                );
                let mut local = Vec::new();
                let centre = midpoint(lo, hi);
                grid.any_within(centre, 0.5 * (hi.x - lo.x).max(hi.y - lo.y), |k| {
                    let p = points[k];
                    if (lo.x..=hi.x).contains(&p.x) && (lo.y..=hi.y).contains(&p.y) {
                        local.push(p);
                    }
                    false
                });
                let mut local_grid = Grid::new(lo, hi, d_min);
                for p in &local {
                    local_grid.insert(*p);
                }
                let before = local.len();
                let rsa = tile_rsa(t);
                let cells = lattice.active(&rsa, r, &local, &local_grid);
                let mut rng = NucleiRng::seed_from_u64(seed);
                rng.set_stream(t as u64 + 1);
                let mut times = Vec::new();
                // Until the time, or until no cell is left (the tile is saturated).
                let _ = lattice.fill(
                    &rsa,
                    r,
                    cells,
                    &mut local,
                    &mut local_grid,
                    &mut rng,
                    usize::MAX,
                    max_rejections,
                    Some(Clock {
                        start: 0.0,
                        until,
                        times: &mut times,
                    }),
                );
                (local.split_off(before), times)
            })
            .collect();
        for (&t, (p, times)) in tiles.iter().zip(added) {
            for (p, time) in p.into_iter().zip(times) {
                grid.insert(p);
                points.push(p);
                stamped.push((time, t));
            }
        }
    }
    if stamped.len() > want {
        // Too many: keep the earliest arrivals (ties by tile, then order), the state of random
        // sequential addition at an earlier time.
        let mut order: Vec<usize> = (0..stamped.len()).collect();
        // A total order (no two entries equal): the `want` first are one set.
        order.select_nth_unstable_by(want, |&a, &b| {
            (stamped[a].0.total_cmp(&stamped[b].0))
                .then(stamped[a].1.cmp(&stamped[b].1))
                .then(a.cmp(&b))
        });
        let mut keep = vec![false; stamped.len()];
        for &k in &order[..want] {
            keep[k] = true;
        }
        let mut k = 0;
        points.retain(|_| {
            k += 1;
            k <= boundary || keep[k - 1 - boundary]
        });
        // N is reached: `grid` (which still holds the dropped nuclei) is not read again.
        return Ok(());
    }
    if points.len() < target {
        // Too few (a domain whose interior needs a higher density than the estimate): the
        // grid method over the whole domain adds the rest.
        let mut rng = NucleiRng::seed_from_u64(seed);
        rng.set_stream(u64::MAX);
        let all = lattice.all();
        lattice.fill(
            rsa,
            all,
            lattice.active(rsa, all, points, grid),
            points,
            grid,
            &mut rng,
            target,
            1_000_000usize.max(100 * target),
            None,
        )?;
    }
    Ok(())
}

/// The time at which random sequential addition away from any boundary reaches `density`
/// (nuclei per mm²): the grid method on a free square of 4 × 4 tiles, counted in its central 2 × 2
/// (farther than a tile from the square's edges), with its own random stream.
fn rsa_time(rsa: &Rsa<'_>, a0: f64, density: f64, seed: u64) -> f64 {
    let n = 4 * TILE_CELLS;
    let side = n as f64 * a0;
    let pilot = Lattice {
        lo: Point2::origin(),
        a0,
        nx: n,
        ny: n,
        boundary: vec![false; n * n],
    };
    let free = Rsa {
        bounded: false,
        ..*rsa
    };
    let mut points = Vec::new();
    let mut grid = Grid::new(Point2::origin(), Point2::new(side, side), 2.0 * a0);
    let mut rng = NucleiRng::seed_from_u64(seed);
    rng.set_stream(u64::MAX - 1);
    let mut times = Vec::new();
    let all = pilot.all();
    let (c0, c1) = (0.25 * side, 0.75 * side);
    let wanted = (density * (c1 - c0).powi(2)).ceil() as usize;
    // Filled in steps (the free edges are denser than the bulk) rather than to saturation.
    let mut cap = (1.02 * density * side * side).ceil() as usize;
    let central = loop {
        let active = pilot.active(&free, all, &points, &grid);
        let saturated = pilot
            .fill(
                &free,
                all,
                active,
                &mut points,
                &mut grid,
                &mut rng,
                cap,
                100_000,
                Some(Clock {
                    start: times.last().copied().unwrap_or(0.0),
                    until: f64::INFINITY,
                    times: &mut times,
                }),
            )
            .is_err();
        let mut central: Vec<f64> = points
            .iter()
            .zip(&times)
            .filter(|(p, _)| (c0..c1).contains(&p.x) && (c0..c1).contains(&p.y))
            .map(|(_, &t)| t)
            .collect();
        if saturated || central.len() >= wanted {
            central.sort_by(f64::total_cmp);
            break central;
        }
        cap += cap / 64 + 1;
    };
    central
        .get(wanted.saturating_sub(1))
        .copied()
        .unwrap_or(f64::INFINITY)
}

/// Position of grid point `(x, y)` (16-bit coordinates) along the Hilbert curve of order 16.
fn hilbert_index(mut x: u32, mut y: u32) -> u64 {
    let n: u32 = 1 << 16;
    let mut d: u64 = 0;
    let mut s = n / 2;
    while s > 0 {
        let rx = u32::from(x & s > 0);
        let ry = u32::from(y & s > 0);
        d += u64::from(s) * u64::from(s) * u64::from((3 * rx) ^ ry);
        if ry == 0 {
            if rx == 1 {
                x = n - 1 - x;
                y = n - 1 - y;
            }
            std::mem::swap(&mut x, &mut y);
        }
        s /= 2;
    }
    d
}

pub(crate) fn midpoint(a: Point2, b: Point2) -> Point2 {
    Point2::new(0.5 * (a.x + b.x), 0.5 * (a.y + b.y))
}

/// A user's own nuclei: the points on the boundary (within $10^{-9}\,s$ of a part,
/// $s = \sqrt{|\Omega|/N}$ the mean cell size) are recognised by position and tagged like generated
/// ones (corners with both edges, a polygonal hole's nuclei also with `hole{k}`), the others are
/// interior nuclei; the order is kept (nucleus $k$ becomes cell $k$). Every boundary edge between
/// consecutive boundary nuclei must be a Gabriel edge, as generated ones are by construction.
/// [`crate::Tessellation::try_from_nuclei`] then checks the rest (a point outside the domain, …).
///
/// # Errors
/// Naming the point by its index: [`GeometryError::NonFinite`], [`GeometryError::DuplicateNucleus`]
/// (exactly equal coordinates), [`GeometryError::NotGabriel`]; naming the boundary:
/// [`GeometryError::TooFewBoundaryNuclei`] (a component with fewer than 3),
/// [`GeometryError::MissingCornerNucleus`]; [`GeometryError::NoTriangles`] for fewer than 3 points.
pub fn nuclei_from_points(domain: &Domain, points: &[Point2]) -> Result<Nuclei, GeometryError> {
    let n = points.len();
    if n < 3 {
        return Err(GeometryError::NoTriangles { n });
    }
    for (k, p) in points.iter().enumerate() {
        crate::check_finite(|| format!("nucleus {k} x"), p.x)?;
        crate::check_finite(|| format!("nucleus {k} y"), p.y)?;
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| {
        (points[i].x, points[i].y, i)
            .partial_cmp(&(points[j].x, points[j].y, j))
            .expect("finite coordinates")
    });
    if let Some(w) = order
        .windows(2)
        .filter(|w| points[w[0]] == points[w[1]])
        .min_by_key(|w| (w[0].min(w[1]), w[0].max(w[1])))
    {
        let (a, b) = (w[0].min(w[1]), w[0].max(w[1]));
        return Err(GeometryError::DuplicateNucleus {
            a,
            b,
            x: points[a].x,
            y: points[a].y,
        });
    }
    // The same tolerance as `Tessellation::try_from_nuclei`'s check of tags.
    let s = (domain.area() / n as f64).sqrt();
    let tol = 1e-9 * s;
    let tags = domain.tag_points(points, tol);
    let (rings, _) = crate::tessellation::build_rings(domain, points, &tags, tol)?;
    // Gabriel: no nucleus strictly inside the diametral disc of a boundary edge (the test of
    // random sequential addition). Buckets of the longest half edge hold every candidate.
    let edges: Vec<(usize, usize, PartId)> = rings
        .iter()
        .flat_map(|r| {
            let m = r.nuclei.len();
            (0..m).map(move |k| {
                (
                    r.nuclei[k].index(),
                    r.nuclei[(k + 1) % m].index(),
                    r.parts[k],
                )
            })
        })
        .collect();
    let max_half = edges
        .iter()
        .map(|&(a, b, _)| 0.5 * (points[b] - points[a]).norm())
        .fold(0.0, f64::max);
    let (lo, hi) = domain.bounding_box();
    let mut grid = Grid::new(lo, hi, max_half.max(s));
    for p in points {
        grid.insert(*p);
    }
    for &(a, b, part) in &edges {
        let (pa, pb) = (points[a], points[b]);
        let mut inside = None;
        grid.any_near(midpoint(pa, pb), |k| {
            let c = points[k];
            let hit = k != a && k != b && (pa - c).dot(&(pb - c)) < 0.0;
            if hit && inside.is_none_or(|i| k < i) {
                inside = Some(k);
            }
            false
        });
        if let Some(k) = inside {
            return Err(GeometryError::NotGabriel {
                a,
                b,
                part: domain.part(part).name.clone(),
                inside: k,
                x: points[k].x,
                y: points[k].y,
            });
        }
    }
    Ok(Nuclei {
        points: points.to_vec(),
        tags,
    })
}

/// The square lattice on a rectangle without holes: spacing $W/\mathrm{round}(W/s)$ by
/// $H/\mathrm{round}(H/s)$, nuclei on the edges included, tagged. Its Delaunay diagonals have
/// zero-length facets (four cocircular nuclei per square), which the tessellation skips.
///
/// # Errors
/// [`GeometryError::LatticeNeedsRectangle`] for other domains; non-finite or non-positive `s`;
/// $s$ larger than a side.
pub fn square_lattice(domain: &Domain, s: f64) -> Result<Nuclei, GeometryError> {
    check_positive(|| "lattice spacing s".into(), s)?;
    let (min, max) = match domain.outer() {
        Outline::Rectangle { min, max } if domain.holes().is_empty() => (*min, *max),
        _ => return Err(GeometryError::LatticeNeedsRectangle),
    };
    let (w, h) = (max.x - min.x, max.y - min.y);
    if s >= w.min(h) {
        return Err(GeometryError::CellSizeTooLarge { s, area: w * h });
    }
    let nx = (w / s).round().max(1.0) as usize;
    let ny = (h / s).round().max(1.0) as usize;
    let coord = |lo: f64, hi: f64, k: usize, n: usize| {
        if k == n {
            hi
        } else {
            lo + (hi - lo) * k as f64 / n as f64
        }
    };
    let mut points = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            points.push(Point2::new(
                coord(min.x, max.x, i, nx),
                coord(min.y, max.y, j, ny),
            ));
        }
    }
    let tags = domain.tag_points(&points, 1e-9 * s);
    Ok(Nuclei { points, tags })
}

/// The squared distance from `p` to the segment `ab`.
pub(crate) fn segment_distance_squared(p: Point2, a: Point2, b: Point2) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (a + t * ab - p).norm_squared()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_draws_are_pinned() {
        // ChaCha8 from seed 7: these are the first three uniforms on any platform.
        let mut rng = NucleiRng::seed_from_u64(7);
        let u: Vec<String> = (0..3)
            .map(|_| format!("{:.17e}", uniform01(&mut rng)))
            .collect();
        assert_eq!(u, PINNED_UNIFORMS, "ChaCha8 draws of seed 7 changed");
    }

    const PINNED_UNIFORMS: [&str; 3] = [
        "1.57796097020619364e-1",
        "1.67989362772101303e-1",
        "7.04276128036456450e-1",
    ];

    #[test]
    fn disc_rim_has_an_even_count_and_both_poles() {
        let d = Domain::try_disc(Point2::origin(), 150.0).unwrap();
        let (n, _) = boundary_nuclei(&d, &SizeField::uniform(3.0)).unwrap();
        assert_eq!(n.points.len(), 314);
        assert!(
            n.points
                .iter()
                .any(|p| (p - Point2::new(0.0, 150.0)).norm() < 1e-12)
        );
        assert!(
            n.points
                .iter()
                .any(|p| (p - Point2::new(0.0, -150.0)).norm() < 1e-9)
        );
    }
}
