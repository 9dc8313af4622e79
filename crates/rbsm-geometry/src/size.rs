//! The size field $h(\mathbf x)$: the local cell size of a graded tessellation.
//!
//! $$h(\mathbf x) = \min\Big(s,\ \min_i \big(s_i + L\,d(\mathbf x, R_i)\big)\Big)$$
//!
//! over *sources* $i$: each user [`Refinement`] (a region $R_i$ with its own size $s_i$), and,
//! with [`Grading::Auto`], each point $\mathbf p_i$ of the boundary whose local feature size
//! $\mathrm{lfs}(\mathbf p_i)$ asks for $s_i = k\,\mathrm{lfs}(\mathbf p_i) < s$. The distance
//! $d(\mathbf x, R)$ is 0 inside $R$ and 1-Lipschitz, so every term and their minimum are
//! Lipschitz with constant $L$ = [`LIPSCHITZ`]: $|h(\mathbf x) - h(\mathbf y)| \le
//! L\,|\mathbf x - \mathbf y|$, by construction and exactly (no background grid, no sweep).
//! With $L = 0.4$ neighbouring cells differ in size by at most about 40 %.
//!
//! **Local feature size.** At a point $\mathbf p$ of a boundary feature (an edge, a vertex, a
//! circle), $\mathrm{lfs}(\mathbf p)$ is the distance to the nearest boundary feature not incident
//! to it: for a point of an edge every vertex but the edge's ends and every edge sharing no vertex
//! with it; for a vertex every edge not ending at it and every other vertex; for a circle every
//! other feature and its own radius. Edges meeting at a corner are incident, so a sharp corner
//! alone does not refine (its boundary nuclei are split in concentric shells instead, see the
//! crate docs); a slit, a hole near an edge or near another hole, a short edge and a small hole
//! do. It is sampled at spacing $s/4$ along every edge and circle (and at every vertex), and
//! $k$ = [`LFS_FACTOR`].
//!
//! A source that cannot reach below $s$ (its $s_i \ge s$) is dropped; with no source left the
//! field is *uniform* ([`SizeField::is_uniform`]) and [`crate::generate_nuclei_sized`] takes
//! exactly the path of [`crate::generate_nuclei`], random draws included. Evaluation looks up
//! the sources whose reach ($d < (s - s_i)/L$) meets a bucket of a uniform grid, so it costs
//! $O(1)$ per point for sources of bounded extent.

use crate::domain::{Domain, Shape, distance_to_segment, point_in_polygon};
use crate::{GeometryError, Point2, check_positive};

/// The Lipschitz constant $L$ of the size field: $|h(\mathbf x) - h(\mathbf y)| \le L\,|\mathbf x -
/// \mathbf y|$.
pub const LIPSCHITZ: f64 = 0.4;

/// The factor $k$ of the local feature size in [`Grading::Auto`]: $h \le k\,\mathrm{lfs}$.
pub const LFS_FACTOR: f64 = 0.5;

/// Automatic grading to the local feature size.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Grading {
    /// None: $h = s$ but where a [`Refinement`] asks for less (the default).
    #[default]
    None,
    /// Also $h \le k\,\mathrm{lfs}(\mathbf x)$ near small features (see the module docs).
    Auto,
}

/// Where a [`Refinement`] acts.
#[derive(Debug, Clone, PartialEq)]
pub enum RefineShape {
    /// A disc.
    Circle {
        /// Centre (mm).
        centre: Point2,
        /// Radius (mm).
        radius: f64,
    },
    /// An axis-aligned rectangle.
    Rectangle {
        /// Lower-left corner (mm).
        min: Point2,
        /// Upper-right corner (mm).
        max: Point2,
    },
    /// A simple polygon, either orientation.
    Polygon {
        /// Vertices (mm).
        vertices: Vec<Point2>,
    },
    /// The band of points within `width` of a boundary part of the domain.
    Band {
        /// The part's tag (`bottom`, `hole0`, `edge3`, …).
        part: String,
        /// Half-width of the band (mm), ≥ 0.
        width: f64,
    },
}

/// A user's refinement region: $h \le s$ of the region inside it, graded outside.
#[derive(Debug, Clone, PartialEq)]
pub struct Refinement {
    /// The region.
    pub shape: RefineShape,
    /// The cell size inside it (mm).
    pub s: f64,
}

/// A segment `(a, b)`.
type Segment = (Point2, Point2);

/// The region of one source, for its distance.
#[derive(Debug, Clone)]
enum Where {
    Point(Point2),
    Circle {
        centre: Point2,
        radius: f64,
    },
    Rectangle {
        min: Point2,
        max: Point2,
    },
    Polygon {
        vertices: Vec<Point2>,
    },
    /// Segments and circles of a boundary part, widened by `width`.
    Band {
        segments: Vec<Segment>,
        circles: Vec<(Point2, f64)>,
        width: f64,
    },
}

impl Where {
    /// The distance from `p` (0 inside).
    fn distance(&self, p: Point2) -> f64 {
        match self {
            Where::Point(q) => (p - q).norm(),
            Where::Circle { centre, radius } => ((p - centre).norm() - radius).max(0.0),
            Where::Rectangle { min, max } => {
                let dx = (min.x - p.x).max(p.x - max.x).max(0.0);
                let dy = (min.y - p.y).max(p.y - max.y).max(0.0);
                dx.hypot(dy)
            }
            Where::Polygon { vertices } => {
                if point_in_polygon(p, vertices) {
                    0.0
                } else {
                    polygon_distance(p, vertices)
                }
            }
            Where::Band {
                segments,
                circles,
                width,
            } => {
                let d = segments
                    .iter()
                    .map(|&(a, b)| distance_to_segment(p, a, b))
                    .chain(circles.iter().map(|&(c, r)| ((p - c).norm() - r).abs()))
                    .fold(f64::INFINITY, f64::min);
                (d - width).max(0.0)
            }
        }
    }

    /// The smallest box holding the region.
    fn bounding_box(&self) -> (Point2, Point2) {
        let of = |pts: &mut dyn Iterator<Item = (Point2, f64)>| {
            let mut lo = Point2::new(f64::INFINITY, f64::INFINITY);
            let mut hi = Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
            for (p, r) in pts {
                lo = Point2::new(lo.x.min(p.x - r), lo.y.min(p.y - r));
                hi = Point2::new(hi.x.max(p.x + r), hi.y.max(p.y + r));
            }
            (lo, hi)
        };
        match self {
            Where::Point(p) => (*p, *p),
            Where::Circle { centre, radius } => of(&mut std::iter::once((*centre, *radius))),
            Where::Rectangle { min, max } => (*min, *max),
            Where::Polygon { vertices } => of(&mut vertices.iter().map(|v| (*v, 0.0))),
            Where::Band {
                segments,
                circles,
                width,
            } => of(&mut segments
                .iter()
                .flat_map(|&(a, b)| [(a, *width), (b, *width)])
                .chain(circles.iter().map(|&(c, r)| (c, r + width)))),
        }
    }
}

fn polygon_distance(p: Point2, v: &[Point2]) -> f64 {
    (0..v.len())
        .map(|k| distance_to_segment(p, v[k], v[(k + 1) % v.len()]))
        .fold(f64::INFINITY, f64::min)
}

/// One source: $h \le s_i + L\,d(\mathbf x, R_i)$.
#[derive(Debug, Clone)]
struct Source {
    at: Where,
    s: f64,
}

/// The size field of a domain (see the module docs).
#[derive(Debug, Clone)]
pub struct SizeField {
    s: f64,
    sources: Vec<Source>,
    /// Buckets of the sources whose reach meets each grid cell (CSR).
    lo: Point2,
    size: f64,
    nx: usize,
    ny: usize,
    ptr: Vec<u32>,
    ids: Vec<u32>,
}

impl SizeField {
    /// The uniform field $h = s$.
    pub fn uniform(s: f64) -> Self {
        Self {
            s,
            sources: Vec::new(),
            lo: Point2::origin(),
            size: 1.0,
            nx: 1,
            ny: 1,
            ptr: vec![0, 0],
            ids: Vec::new(),
        }
    }

    /// The field of `domain` at far-field size `s` with the user's `refinements` and automatic
    /// `grading`.
    ///
    /// # Errors
    /// A non-finite or non-positive `s`, refinement size or radius; a negative band width; a
    /// band along a part the domain does not have ([`GeometryError::UnknownRefinePart`]); a
    /// refinement polygon with fewer than 3 vertices.
    pub fn try_new(
        domain: &Domain,
        s: f64,
        refinements: &[Refinement],
        grading: Grading,
    ) -> Result<Self, GeometryError> {
        check_positive(|| "mean cell size s".into(), s)?;
        let mut sources = Vec::new();
        for (k, r) in refinements.iter().enumerate() {
            check_positive(|| format!("refine[{k}] s"), r.s)?;
            let at = match &r.shape {
                RefineShape::Circle { centre, radius } => {
                    check_point(k, *centre)?;
                    check_positive(|| format!("refine[{k}] radius"), *radius)?;
                    Where::Circle {
                        centre: *centre,
                        radius: *radius,
                    }
                }
                RefineShape::Rectangle { min, max } => {
                    check_point(k, *min)?;
                    check_point(k, *max)?;
                    check_positive(
                        || format!("refine[{k}] width (max.x - min.x)"),
                        max.x - min.x,
                    )?;
                    check_positive(
                        || format!("refine[{k}] height (max.y - min.y)"),
                        max.y - min.y,
                    )?;
                    Where::Rectangle {
                        min: *min,
                        max: *max,
                    }
                }
                RefineShape::Polygon { vertices } => {
                    for v in vertices {
                        check_point(k, *v)?;
                    }
                    if vertices.len() < 3 {
                        return Err(GeometryError::DegeneratePolygon {
                            polygon: format!("refine[{k}] polygon"),
                            why: format!("{} vertices; at least 3 are needed", vertices.len()),
                        });
                    }
                    Where::Polygon {
                        vertices: vertices.clone(),
                    }
                }
                RefineShape::Band { part, width } => {
                    crate::check_finite(|| format!("refine[{k}] width"), *width)?;
                    if *width < 0.0 {
                        return Err(GeometryError::NonPositive {
                            what: format!("refine[{k}] width + 0 (the width must be >= 0)"),
                            value: *width,
                        });
                    }
                    let id =
                        domain
                            .part_id(part)
                            .ok_or_else(|| GeometryError::UnknownRefinePart {
                                refine: k,
                                part: part.clone(),
                            })?;
                    let (segments, circles) = part_features(domain, id);
                    Where::Band {
                        segments,
                        circles,
                        width: *width,
                    }
                }
            };
            if r.s < s {
                sources.push(Source { at, s: r.s });
            }
        }
        if grading == Grading::Auto {
            for (p, lfs) in feature_sizes(domain, s) {
                let si = LFS_FACTOR * lfs;
                if si < s && si > 0.0 {
                    sources.push(Source {
                        at: Where::Point(p),
                        s: si,
                    });
                }
            }
        }
        let mut field = Self::uniform(s);
        if sources.is_empty() {
            return Ok(field);
        }
        // Buckets of side s over the union of the sources' reaches.
        let reach = |src: &Source| {
            let (lo, hi) = src.at.bounding_box();
            let r = (s - src.s) / LIPSCHITZ;
            (
                Point2::new(lo.x - r, lo.y - r),
                Point2::new(hi.x + r, hi.y + r),
            )
        };
        let (mut lo, mut hi) = reach(&sources[0]);
        for src in &sources[1..] {
            let (a, b) = reach(src);
            lo = Point2::new(lo.x.min(a.x), lo.y.min(a.y));
            hi = Point2::new(hi.x.max(b.x), hi.y.max(b.y));
        }
        let size = s;
        let nx = (((hi.x - lo.x) / size).ceil() as usize).max(1);
        let ny = (((hi.y - lo.y) / size).ceil() as usize).max(1);
        let cell =
            |x: f64, lo: f64, n: usize| (((x - lo) / size).floor().max(0.0) as usize).min(n - 1);
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
        for (k, src) in sources.iter().enumerate() {
            let (a, b) = reach(src);
            for j in cell(a.y, lo.y, ny)..=cell(b.y, lo.y, ny) {
                for i in cell(a.x, lo.x, nx)..=cell(b.x, lo.x, nx) {
                    lists[j * nx + i].push(k as u32);
                }
            }
        }
        let mut ptr = Vec::with_capacity(nx * ny + 1);
        let mut ids = Vec::new();
        ptr.push(0);
        for l in lists {
            ids.extend(l);
            ptr.push(ids.len() as u32);
        }
        field.sources = sources;
        field.lo = lo;
        field.size = size;
        field.nx = nx;
        field.ny = ny;
        field.ptr = ptr;
        field.ids = ids;
        Ok(field)
    }

    /// The far-field size $s$ (mm).
    pub fn s(&self) -> f64 {
        self.s
    }

    /// Whether $h = s$ everywhere (no source binds).
    pub fn is_uniform(&self) -> bool {
        self.sources.is_empty()
    }

    /// The number of sources (refinements and feature-size points below $s$).
    pub fn source_count(&self) -> usize {
        self.sources.len()
    }

    /// A lower bound of $h$ everywhere: the least $s_i$.
    pub fn h_min(&self) -> f64 {
        self.sources.iter().map(|s| s.s).fold(self.s, f64::min)
    }

    /// The size $h(\mathbf p)$ (mm).
    pub fn h(&self, p: Point2) -> f64 {
        if self.sources.is_empty() {
            return self.s;
        }
        let (fx, fy) = ((p.x - self.lo.x) / self.size, (p.y - self.lo.y) / self.size);
        if fx < 0.0 || fy < 0.0 || fx >= self.nx as f64 || fy >= self.ny as f64 {
            return self.s;
        }
        let c = fy as usize * self.nx + fx as usize;
        let mut h = self.s;
        for &k in &self.ids[self.ptr[c] as usize..self.ptr[c + 1] as usize] {
            let src = &self.sources[k as usize];
            if src.s >= h {
                continue;
            }
            h = h.min(src.s + LIPSCHITZ * src.at.distance(p));
        }
        h
    }
}

fn check_point(k: usize, p: Point2) -> Result<(), GeometryError> {
    crate::check_finite(|| format!("refine[{k}] x"), p.x)?;
    crate::check_finite(|| format!("refine[{k}] y"), p.y)
}

/// The segments and circles of boundary part `id`.
fn part_features(domain: &Domain, id: crate::PartId) -> (Vec<Segment>, Vec<(Point2, f64)>) {
    use crate::PartKind;
    match &domain.part(id).kind {
        PartKind::Segment { a, b } => (vec![(*a, *b)], Vec::new()),
        PartKind::Circle { centre, radius } => (Vec::new(), vec![(*centre, *radius)]),
        PartKind::PolygonHole { hole } => match &domain.components[1 + hole].shape {
            Shape::Polygon { vertices, .. } => (
                (0..vertices.len())
                    .map(|k| (vertices[k], vertices[(k + 1) % vertices.len()]))
                    .collect(),
                Vec::new(),
            ),
            Shape::Circle { .. } => unreachable!("a polygon hole has a polygon shape"),
        },
    }
}

/// A boundary feature for the local feature size.
#[derive(Debug, Clone, Copy)]
enum Feature {
    /// Vertex `v` of component `c`.
    Vertex { c: usize, v: usize, p: Point2 },
    /// Edge `e` (from vertex `e` to `e + 1`) of component `c` with `n` vertices.
    Edge {
        c: usize,
        e: usize,
        n: usize,
        a: Point2,
        b: Point2,
    },
    /// The circle of component `c`.
    Circle {
        c: usize,
        centre: Point2,
        radius: f64,
    },
}

impl Feature {
    fn distance(&self, p: Point2) -> f64 {
        match *self {
            Feature::Vertex { p: q, .. } => (p - q).norm(),
            Feature::Edge { a, b, .. } => distance_to_segment(p, a, b),
            Feature::Circle { centre, radius, .. } => ((p - centre).norm() - radius).abs(),
        }
    }
}

/// Whether feature `g` is incident to (touches) feature `f`.
fn incident(f: &Feature, g: &Feature) -> bool {
    use Feature::{Circle, Edge, Vertex};
    match (*f, *g) {
        (Vertex { c, v, .. }, Vertex { c: c2, v: v2, .. }) => c == c2 && v == v2,
        (Vertex { c, v, .. }, Edge { c: c2, e, n, .. })
        | (Edge { c: c2, e, n, .. }, Vertex { c, v, .. }) => {
            c == c2 && (v == e || v == (e + 1) % n)
        }
        (Edge { c, e, n, .. }, Edge { c: c2, e: e2, .. }) => {
            c == c2 && (e == e2 || e2 == (e + 1) % n || e == (e2 + 1) % n)
        }
        (Circle { c, .. }, Circle { c: c2, .. }) => c == c2,
        _ => false,
    }
}

/// Boundary sample points and their local feature sizes (see the module docs): every vertex, and
/// points at spacing about $s/4$ along every edge and circle.
fn feature_sizes(domain: &Domain, s: f64) -> Vec<(Point2, f64)> {
    let mut features = Vec::new();
    for (ci, comp) in domain.components.iter().enumerate() {
        match &comp.shape {
            Shape::Polygon { vertices, .. } => {
                let n = vertices.len();
                for (v, p) in vertices.iter().enumerate() {
                    features.push(Feature::Vertex { c: ci, v, p: *p });
                }
                for e in 0..n {
                    features.push(Feature::Edge {
                        c: ci,
                        e,
                        n,
                        a: vertices[e],
                        b: vertices[(e + 1) % n],
                    });
                }
            }
            Shape::Circle { centre, radius, .. } => features.push(Feature::Circle {
                c: ci,
                centre: *centre,
                radius: *radius,
            }),
        }
    }
    let lfs = |f: &Feature, p: Point2| {
        let own = match f {
            Feature::Circle { radius, .. } => *radius,
            _ => f64::INFINITY,
        };
        features
            .iter()
            .filter(|g| !incident(f, g))
            .map(|g| g.distance(p))
            .fold(own, f64::min)
    };
    let step = 0.25 * s;
    let mut out = Vec::new();
    for f in &features {
        match *f {
            Feature::Vertex { p, .. } => out.push((p, lfs(f, p))),
            Feature::Edge { a, b, .. } => {
                let m = ((b - a).norm() / step).ceil().max(1.0) as usize;
                for k in 1..m {
                    let p = a + (b - a) * (k as f64 / m as f64);
                    out.push((p, lfs(f, p)));
                }
            }
            Feature::Circle { centre, radius, .. } => {
                let m = ((std::f64::consts::TAU * radius / step).ceil() as usize).max(16);
                for k in 0..m {
                    let phi = std::f64::consts::TAU * k as f64 / m as f64;
                    let p =
                        Point2::new(centre.x + radius * phi.cos(), centre.y + radius * phi.sin());
                    out.push((p, lfs(f, p)));
                }
            }
        }
    }
    out
}
