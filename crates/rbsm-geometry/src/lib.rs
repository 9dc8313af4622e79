//! Geometry of 2D rigid-body-spring models: domains, nuclei, the Delaunay triangulation of the
//! nuclei and its Voronoi dual (half-facets, facets, cells).
//!
//! Units: mm. All coordinates are `f64`.
//!
//! # The pipeline
//! 1. A [`Domain`] describes the body: an outer boundary (rectangle, disc or polygon) with any number
//!    of circular or polygonal holes. Its boundary parts are tagged (`bottom`, `right`, `top`,
//!    `left`; `edge0`…; `rim`; `hole0`, `hole0.edge0`…).
//! 2. [`generate_nuclei`] places the nuclei ("seeds" of the cells): first on the boundary, then
//!    inside by random sequential addition (RSA) with a minimum distance; [`square_lattice`] gives a
//!    regular arrangement for exactness tests; [`nuclei_from_points`] takes a user's own points
//!    (another code's mesh, a regular arrangement) and tags those on the boundary by position.
//!    The computational domain $\Omega_h$ is the polygon
//!    through the boundary nuclei (circles become inscribed polygons).
//!    A [`SizeField`] $h(\mathbf x)$ (user [`Refinement`] regions, [`Grading::Auto`] to the local
//!    feature size; Lipschitz with constant [`LIPSCHITZ`] = 0.4) grades them:
//!    [`generate_nuclei_sized`] spaces the boundary nuclei by $h$ and adds interior nuclei by
//!    random sequential addition with $d_{\min}(\mathbf x) = 0.8\,h(\mathbf x)$; where $h = s$
//!    everywhere it is [`generate_nuclei`], bit for bit.
//! 3. [`Tessellation::try_from_nuclei`] triangulates the nuclei (Delaunay), keeps the triangles
//!    inside $\Omega_h$ and builds the dual: circumcentres, half-facets with **signed** lengths,
//!    facets and cells. It is the one way to build a tessellation, from generated or user nuclei.
//!
//! # The dual (the paper's Fig. 2)
//! For a counter-clockwise Delaunay triangle $e$ with circumcentre $\mathbf c_e$ and an edge $(i, j)$
//! with midpoint $\mathbf m_{ij}$, the **half-facet** is the segment $[\mathbf m_{ij}, \mathbf c_e]$ of
//! the perpendicular bisector of the edge. Its signed length
//! $h = (\mathbf c_e - \mathbf m_{ij})\cdot\boldsymbol\nu^{\rm in}_{ij} = \tfrac{l_{ij}}{2}\cot\gamma_k$
//! ($\boldsymbol\nu^{\rm in}$ the unit normal of the edge pointing into $e$, $\gamma_k$ the angle
//! opposite the edge) is negative when that angle is obtuse: the circumcentre then lies outside the
//! triangle, beyond the edge. Signed lengths make every identity exact, obtuse triangles included:
//! the three sub-triangles $(\mathbf x_i, \mathbf x_j, \mathbf c_e)$ have signed areas
//! $w = \tfrac12 l h$ summing to the triangle's area, a facet's length is the sum $b$ of its (one or
//! two) halves, and a cell's area is half the sum of the sub-triangle areas around it. The
//! FE-RBSM's contact points are the half-facets' midpoints; the RBSM's are the facets' midpoints.
//!
//! # The guarantee: every valid domain tessellates
//! Boundary nuclei sit on the boundary ("G-B" geometry). For every [`Domain`] (any simple polygon,
//! rectangle or disc with any simple holes inside it and apart from each other) and every $s$
//! with $s^2$ below its area, [`generate_nuclei`] gives nuclei whose
//! [`Tessellation::try_from_nuclei`] succeeds: every boundary edge is a Delaunay edge, every
//! boundary half-facet is non-negative, every Voronoi vertex lies in $\Omega_h$, and the cells
//! tile $\Omega_h$ exactly. The argument:
//! 1. **Boundary nuclei.** Each part gets nuclei at spacing about $s$ (a circle too small for
//!    3 of them gets 6, at its own radius). Then every boundary *subsegment* (two consecutive
//!    boundary nuclei) with a boundary nucleus of any component strictly inside its diametral
//!    disc is split — a hole near the edge or near another hole, an acute corner whose edges got
//!    unequal spacings — pass after pass until none is (Ruppert's and Shewchuk's Delaunay
//!    refinement, restricted to the boundary). Splitting ends: a subsegment of length $\ell$ is
//!    encroached only by a nucleus within $\ell/2$ of its midpoint, so subsegments stop
//!    shrinking at about the distance to the nearest other feature; at a corner, a subsegment
//!    with one corner end is split at distance $2^m s$ from the corner (concentric shells), so
//!    the nuclei of both edges sit at the same distances from it and, for any corner angle
//!    $\theta$, cannot encroach each other (the isosceles triangle they form with the corner has
//!    base angles $(180° - \theta)/2 < 90°$). More than 200 passes (two parts about
//!    $10^{-12}\,s$ apart) is a typed error.
//! 2. **Interior nuclei** are rejected inside the diametral disc of every subsegment. So no
//!    nucleus is strictly inside any subsegment's diametral disc: every boundary edge is a
//!    *Gabriel* edge, hence a Delaunay edge (its diametral circle is an empty circle through
//!    its ends). With all of $\partial\Omega_h$ made of Delaunay edges, the Delaunay triangles
//!    inside $\Omega_h$ tile it exactly (no constrained triangulation is needed) and the dual cells
//!    are the Voronoi cells clipped to $\Omega_h$.
//! 3. **Boundary half-facets.** The triangle on a boundary edge has its third nucleus outside
//!    the edge's open diametral disc, so the angle there is at most 90° and
//!    $h = \tfrac l2\cot\gamma \ge 0$; $h = 0$ only for a nucleus exactly on the circle (four
//!    cocircular nuclei), and then the facet of length $b < 10^{-9}\,s$ is dropped, as every
//!    zero-length facet is (its half-facets get `FacetId::NONE`), so the cell areas are unchanged.
//! 4. **Voronoi vertices.** If the circumcentre $\mathbf z$ of a kept triangle $T$ lay outside
//!    $\Omega_h$, the segment from a point of $T$ to $\mathbf z$ would leave $\Omega_h$ through a
//!    boundary edge $ab$; its open circumdisc $D$ (centre $\mathbf z$, holding no nucleus) then
//!    meets the line $ab$ in a chord inside $ab$, and the cap of $D$ on $T$'s side of it — less
//!    than half of $D$, since $\mathbf z$ is on the other side — lies in the diametral disc of
//!    $ab$ and holds a vertex of $T$: $ab$ would be encroached (Ruppert 1995; Shewchuk 2002,
//!    "Delaunay refinement algorithms for triangular mesh generation", Lemma 1).
//!
//! Graded nuclei ([`generate_nuclei_sized`]) keep every step: boundary nuclei at spacing $h$
//! instead of $s$, the same splitting, the same diametral-disc rejection of interior nuclei, so
//! the guarantee holds for every size field (the tests check it on graded random domains).
//!
//! Where no subsegment is encroached (the paper's squares, plate and disc; the fracture
//! benchmarks' specimens) nothing is split and the nuclei are those of the plain spacing rule,
//! bit for bit. A user's own nuclei ([`nuclei_from_points`]) are not refined: their boundary
//! edges must be Gabriel already, and [`Tessellation::try_from_nuclei`] checks all of the above,
//! reporting a typed error naming the edge or triangle otherwise.
//!
//! # Determinism
//! The nuclei depend only on the domain, the parameters and the seed ([`NucleiRng`] is ChaCha8):
//! the same bits on every machine and thread count. The tessellation is built in a fixed order.

pub mod aggregates;
mod domain;
mod graded;
mod nuclei;
mod query;
mod region;
mod size;
mod tessellation;

/// A number in a message: the shortest text that reads back to the same value, plain
/// (`0.25`, `1500000`) for $10^{-4} \le |x| < 10^7$ and 0, in exponent form otherwise (`1e300`,
/// not a 301-digit integer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if !x.is_finite() || x == 0.0 || (1e-4..1e7).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

pub use domain::{BoundaryPart, Domain, Hole, Outline, PartKind};
pub use graded::generate_nuclei_sized;
pub use nuclei::{
    Nuclei, NucleiParams, NucleiRng, Sampler, generate_nuclei, generate_nuclei_with,
    nuclei_from_points, square_lattice,
};
pub use query::{Line, Sector, select_in_band, select_near_circle};
pub use size::{Grading, LFS_FACTOR, LIPSCHITZ, RefineShape, Refinement, SizeField};
pub use tessellation::{
    BoundarySegment, Facet, FacetGeometry, HalfFacet, Ring, Tessellation, Triangle,
};

use thiserror::Error;

/// A point of the plane (mm).
pub type Point2 = nalgebra::Point2<f64>;
/// A vector of the plane (mm).
pub type Vector2 = nalgebra::Vector2<f64>;

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident($int:ty)) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub $int);
        impl $name {
            /// The "no such item" value.
            pub const NONE: $name = $name(<$int>::MAX);
            /// The index as `usize`.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }
            /// Whether this is [`Self::NONE`].
            #[inline]
            pub fn is_none(self) -> bool {
                self == Self::NONE
            }
        }
        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{}", self.0)
            }
        }
    };
}

id_type!(
    /// A cell (= a nucleus) of the tessellation.
    CellId(u32)
);
id_type!(
    /// A Delaunay triangle kept in the tessellation.
    TriId(u32)
);
id_type!(
    /// A Voronoi facet (one per Delaunay edge of non-zero facet length).
    FacetId(u32)
);
id_type!(
    /// A half-facet: one per (triangle, edge) pair; id = 3·triangle + local edge.
    HalfFacetId(u32)
);
id_type!(
    /// A tagged boundary part of a [`Domain`].
    PartId(u16)
);

/// Errors of the geometry crate. Each names the offending value, part, nucleus, edge or triangle.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GeometryError {
    /// A coordinate or size is NaN or infinite.
    #[error("{what} is not finite ({})", crate::Num(*.value))]
    NonFinite {
        /// What the value is.
        what: String,
        /// The value.
        value: f64,
    },
    /// A size that must be positive is not.
    #[error("{what} = {} must be > 0", crate::Num(*.value))]
    NonPositive {
        /// What the value is.
        what: String,
        /// The value.
        value: f64,
    },
    /// A polygon has fewer than 3 vertices or zero area.
    #[error("{polygon} is degenerate: {why}")]
    DegeneratePolygon {
        /// Which polygon.
        polygon: String,
        /// Why.
        why: String,
    },
    /// Two edges of a polygon intersect.
    #[error("{polygon} is self-intersecting: edges {edge_a} and {edge_b} cross")]
    SelfIntersecting {
        /// Which polygon.
        polygon: String,
        /// First edge index.
        edge_a: usize,
        /// Second edge index.
        edge_b: usize,
    },
    /// A hole is not strictly inside the outer boundary.
    #[error("hole{hole} is not strictly inside the outer boundary")]
    HoleOutside {
        /// Hole index.
        hole: usize,
    },
    /// Two holes overlap or touch.
    #[error("hole{a} and hole{b} overlap or touch")]
    HolesOverlap {
        /// First hole.
        a: usize,
        /// Second hole.
        b: usize,
    },
    /// The mean cell size exceeds the domain.
    #[error("mean cell size s = {} mm is too large for a domain of area {} mm² (need s² < area)", crate::Num(*.s), crate::Num(*.area))]
    CellSizeTooLarge {
        /// Mean cell size (mm).
        s: f64,
        /// Domain area (mm²).
        area: f64,
    },
    /// The minimum distance is above the jamming limit of random sequential addition.
    #[error("d_min = {} mm is too large for s = {} mm: random sequential addition jams above d_min ≈ {} mm (0.83 s); use d_min ≤ 0.8 s", crate::Num(*.d_min), crate::Num(*.s), crate::Num(*.limit))]
    MinDistanceTooLarge {
        /// Requested minimum distance.
        d_min: f64,
        /// Mean cell size.
        s: f64,
        /// The limit.
        limit: f64,
    },
    /// A circle would get fewer than 3 boundary nuclei.
    #[error("boundary part `{part}` (circle of radius {} mm) would get {n} nuclei with s = {} mm; at least 3 are needed", crate::Num(*.radius), crate::Num(*.s))]
    CircleTooFewNuclei {
        /// Part name.
        part: String,
        /// Radius (mm).
        radius: f64,
        /// Mean cell size (mm).
        s: f64,
        /// Nuclei it would get.
        n: usize,
    },
    /// Splitting the boundary subsegments that other boundary nuclei encroach did not end (two
    /// boundary components closer than about $10^{-12}\,s$).
    #[error(
        "splitting encroached boundary subsegments did not end after {passes} passes ({splits} splits): two boundary parts are closer than about 1e-12 s"
    )]
    BoundaryRefinementStalled {
        /// Passes made.
        passes: usize,
        /// Subsegments split.
        splits: usize,
    },
    /// A band refinement names a part the domain does not have.
    #[error(
        "refine[{refine}] is a band along `{part}`, which is not a boundary part of the domain"
    )]
    UnknownRefinePart {
        /// Index of the refinement.
        refine: usize,
        /// The name given.
        part: String,
    },
    /// A size field built for another $s$ than the nuclei's parameters.
    #[error("the size field has s = {} mm but the nuclei's parameters s = {} mm", crate::Num(*.field), crate::Num(*.s))]
    SizeFieldMismatch {
        /// The field's far-field size (mm).
        field: f64,
        /// The parameters' s (mm).
        s: f64,
    },
    /// Random sequential addition stopped placing nuclei.
    #[error(
        "random sequential addition stalled: {placed} of {target} nuclei placed after {rejections} consecutive rejections (lower d_min or s)"
    )]
    RsaStalled {
        /// Nuclei placed so far (boundary included).
        placed: usize,
        /// Target count.
        target: usize,
        /// Consecutive rejections.
        rejections: usize,
    },
    /// The square lattice needs a rectangle without holes.
    #[error("the square lattice is defined on a rectangle without holes only")]
    LatticeNeedsRectangle,
    /// The nuclei and tag arrays differ in length.
    #[error("{nuclei} nuclei but {tags} tag sets")]
    TagCountMismatch {
        /// Number of nuclei.
        nuclei: usize,
        /// Number of tag sets.
        tags: usize,
    },
    /// A tag refers to a part the domain does not have.
    #[error("nucleus {nucleus} is tagged with part {part}, which the domain does not have")]
    UnknownPart {
        /// Nucleus index.
        nucleus: usize,
        /// Part id.
        part: u16,
    },
    /// A nucleus is tagged with a boundary part it does not lie on.
    #[error("nucleus {nucleus} at ({}, {}) is tagged `{part}` but lies {} mm from it", crate::Num(*.x), crate::Num(*.y), crate::Num(*.distance))]
    NucleusOffBoundary {
        /// Nucleus index.
        nucleus: usize,
        /// x (mm).
        x: f64,
        /// y (mm).
        y: f64,
        /// Part name.
        part: String,
        /// Distance to the part (mm).
        distance: f64,
    },
    /// A polygon vertex carries no nucleus (the polygon through the boundary nuclei would cut the corner).
    #[error("vertex {vertex} of {polygon} at ({}, {}) has no boundary nucleus", crate::Num(*.x), crate::Num(*.y))]
    MissingCornerNucleus {
        /// Which polygon.
        polygon: String,
        /// Vertex index.
        vertex: usize,
        /// x (mm).
        x: f64,
        /// y (mm).
        y: f64,
    },
    /// A boundary component has fewer than 3 nuclei.
    #[error("boundary component `{component}` has {n} nuclei; at least 3 are needed")]
    TooFewBoundaryNuclei {
        /// Component name.
        component: String,
        /// Count.
        n: usize,
    },
    /// Two nuclei coincide (the Delaunay triangulation would drop one of them silently).
    #[error("nuclei {a} and {b} coincide (at ({}, {}))", crate::Num(*.x), crate::Num(*.y))]
    DuplicateNucleus {
        /// First nucleus.
        a: usize,
        /// Second nucleus.
        b: usize,
        /// x (mm).
        x: f64,
        /// y (mm).
        y: f64,
    },
    /// An untagged nucleus is not strictly inside the domain.
    #[error("nucleus {nucleus} at ({}, {}) is not tagged as a boundary nucleus and is not strictly inside the domain", crate::Num(*.x), crate::Num(*.y))]
    NucleusOutside {
        /// Nucleus index.
        nucleus: usize,
        /// x (mm).
        x: f64,
        /// y (mm).
        y: f64,
    },
    /// A nucleus belongs to no kept triangle.
    #[error("nucleus {nucleus} at ({}, {}) belongs to no triangle of the domain", crate::Num(*.x), crate::Num(*.y))]
    NucleusNotTriangulated {
        /// Nucleus index.
        nucleus: usize,
        /// x (mm).
        x: f64,
        /// y (mm).
        y: f64,
    },
    /// The nuclei are all collinear, or too few.
    #[error("the {n} nuclei do not span a triangle")]
    NoTriangles {
        /// Number of nuclei.
        n: usize,
    },
    /// An edge of the boundary polygon is not an edge of the Delaunay triangulation.
    #[error(
        "boundary edge {a}–{b} of `{part}` is not a Delaunay edge (a nucleus lies in its diametral disc, or a hole is too close)"
    )]
    BoundaryEdgeNotDelaunay {
        /// First nucleus.
        a: usize,
        /// Second nucleus.
        b: usize,
        /// Part name.
        part: String,
    },
    /// A Delaunay edge on the border of the kept triangles is not on the domain's boundary.
    #[error(
        "Delaunay edge {a}–{b} borders the kept triangles but is not a boundary edge of the domain"
    )]
    StrayBoundaryEdge {
        /// First nucleus.
        a: usize,
        /// Second nucleus.
        b: usize,
    },
    /// A boundary edge has a negative half-facet (its opposite angle is obtuse): the nucleus
    /// opposite it lies in its diametral disc, so the Voronoi vertex falls outside the domain.
    /// Generated nuclei never do (see the crate docs); nuclei given to
    /// [`Tessellation::try_from_nuclei`] directly can.
    #[error("boundary edge {a}–{b} of `{part}` has a negative half-facet h = {} mm (obtuse opposite angle: a nucleus lies in the edge's diametral disc); generated nuclei never do this, so move that nucleus away from the boundary or add boundary nuclei between {a} and {b}", crate::Num(*.h))]
    NegativeBoundaryHalfFacet {
        /// First nucleus.
        a: usize,
        /// Second nucleus.
        b: usize,
        /// Part name.
        part: String,
        /// Signed length (mm).
        h: f64,
    },
    /// A boundary edge of a user's point set is not a Gabriel edge: a nucleus lies inside its
    /// diametral disc (generated nuclei never do; see the crate docs).
    #[error("boundary edge {a}–{b} of `{part}` is not a Gabriel edge: nucleus {inside} at ({}, {}) lies inside its diametral disc (move it away from the boundary, or add boundary nuclei between {a} and {b})", crate::Num(*.x), crate::Num(*.y))]
    NotGabriel {
        /// First nucleus of the edge.
        a: usize,
        /// Second nucleus of the edge.
        b: usize,
        /// Part name.
        part: String,
        /// The nucleus inside the disc.
        inside: usize,
        /// x (mm).
        x: f64,
        /// y (mm).
        y: f64,
    },
    /// A circumcentre (Voronoi vertex) lies outside the domain.
    #[error("the circumcentre ({}, {}) of triangle {tri} (nuclei {a}, {b}, {c}) lies outside the domain, beyond its edge {a}–{b}/{b}–{c}/{c}–{a} nearest to it; a hole too close to an edge or to another hole usually causes this", crate::Num(*.x), crate::Num(*.y))]
    CircumcentreOutside {
        /// Triangle.
        tri: usize,
        /// Its nuclei.
        a: usize,
        /// Its nuclei.
        b: usize,
        /// Its nuclei.
        c: usize,
        /// x (mm).
        x: f64,
        /// y (mm).
        y: f64,
    },
}

/// `Err(NonFinite)` unless `value` is finite.
pub(crate) fn check_finite(what: impl Fn() -> String, value: f64) -> Result<(), GeometryError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(GeometryError::NonFinite {
            what: what(),
            value,
        })
    }
}

/// `Err(NonFinite | NonPositive)` unless `value` is finite and > 0.
pub(crate) fn check_positive(what: impl Fn() -> String, value: f64) -> Result<(), GeometryError> {
    check_finite(&what, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(GeometryError::NonPositive {
            what: what(),
            value,
        })
    }
}
