//! Random mesostructures: circular aggregates in a matrix, placed by *take and place*.
//!
//! Concrete at the mesoscale is stones (aggregates) in mortar. A section through it shows
//! circles-like outlines whose sizes follow the mix's grading curve. This module generates such a
//! section deterministically per seed:
//!
//! 1. **Take.** The target aggregate area is $A_a = \phi\,A$ ($\phi$ the area fraction, $A$ the
//!    domain's exact area). The grading curve $P(d)$ (the fraction passing a sieve of size $d$)
//!    is read as the distribution of that area over diameters between $d_{\min}$ and
//!    $d_{\max}$: the class $[d_i, d_{i+1}]$ receives
//!    $A_i = A_a\,(P(d_{i+1}) - P(d_i)) / (P(d_{\max}) - P(d_{\min}))$. Diameters are drawn
//!    uniformly in a class, largest class first, until the class's area (plus what the larger
//!    classes left unfilled) is reached: an aggregate is taken while the class is short of its
//!    target by more than half that aggregate's area, so each class ends within half of one of
//!    its aggregates of its target. The curve is applied to the section directly; no
//!    3D-to-2D conversion (Walraven's) is made, so a user's table is a table of the section.
//!    [`Grading::Fuller`] is $P(d) = (d/d_{\max})^q$ ($q = 0.5$: Fuller and Thompson), in
//!    [`FULLER_CLASSES`] classes of equal ratio $d_{i+1}/d_i$; [`Grading::Sieve`] takes the
//!    user's sieve sizes as the class bounds.
//! 2. **Place.** Largest first, each aggregate gets up to `max_tries` uniformly random centres in
//!    the domain's bounding box; a centre is accepted where the disc keeps `cover` from the
//!    domain's boundary (holes included; circles as circles) and `gap` from every aggregate
//!    already placed (surface to surface). The neighbours are found on a uniform grid of cell
//!    size $d_{\min}$ on which each placed aggregate occupies the cells its disc grown by `gap`
//!    overlaps, so a test costs the few cells under the candidate whatever the size ratio.
//!    An aggregate that finds no place is [`MesostructureError::CannotPlace`], saying how many
//!    were placed and the area fraction reached.
//!
//! Random numbers: [`crate::NucleiRng`] (ChaCha8) seeded with `seed`, one draw per diameter and
//! two per trial centre, in the order above: the same aggregates on every machine.
//!
//! # Cells that follow the outlines
//! [`mesostructure_nuclei`] makes every aggregate outline a chain of Voronoi facets, so that no
//! cell straddles it: each outline of radius $r$ gets $n = \max(6, \lceil 2\pi r / s\rceil)$
//! *pairs* of nuclei at the angles $\theta_i = 2\pi i/n$, one at radius $r - \delta$ (inside)
//! and one at $r + \delta$ (outside), $\delta = \min(0.2\,s,\ 0.4\,r)$. The facet between the two nuclei of a pair is their perpendicular bisector, the tangent
//! of the circle at $\theta_i$; the four nuclei of two neighbouring pairs form an isosceles
//! trapezoid whose circumcentre lies on the bisecting ray at $r/\cos(\pi/n)$, so the tangents
//! meet there: the outline becomes the circumscribed $n$-gon, its area within
//! $\tan(\pi/n)/(\pi/n) - 1$ ($\le 10\,\%$ for $n = 6$, 0.6 % for $n = 24$) of the disc's.
//! The two diagonals of each trapezoid are cocircular, so their shared facet has zero length and
//! is dropped like any zero-length facet ([`crate::Tessellation`]). The random interior nuclei
//! within $\delta + 0.4\,s$ of an outline are removed first (the pairs take their place);
//! the rest are kept as [`crate::generate_nuclei`] placed them. Two outlines, or an outline
//! and the boundary, must be at least $0.8\,s$ apart, or an outer nucleus could fall inside
//! the empty circle of a neighbouring trapezoid (radius about $\sqrt{\delta^2 + s^2/4}$): the
//! construction refuses closer ones. A cell's phase is that of its nucleus ([`cell_phases`]).

use rand_core::SeedableRng;
use thiserror::Error;

use crate::domain::{Shape, distance_to_polygon, point_in_polygon};
use crate::nuclei::uniform01;
use crate::{
    Domain, GeometryError, Nuclei, NucleiParams, NucleiRng, Num, Point2, Tessellation,
    generate_nuclei,
};

/// Classes of a [`Grading::Fuller`] curve (equal diameter ratio per class).
pub const FULLER_CLASSES: usize = 16;

/// A grading curve: how the aggregates' area is distributed over their diameters (mm).
#[derive(Debug, Clone, PartialEq)]
pub enum Grading {
    /// $P(d) = (d/d_{\max})^q$ between `d_min` and `d_max`; `exponent` $q$ (0.5: Fuller and
    /// Thompson's curve).
    Fuller {
        /// Smallest aggregate diameter (mm).
        d_min: f64,
        /// Largest aggregate diameter (mm).
        d_max: f64,
        /// The exponent $q > 0$.
        exponent: f64,
    },
    /// A sieve table: `(size, passing)` with sizes increasing (mm) and passing fractions
    /// non-decreasing, at least two rows; the first size is $d_{\min}$, the last $d_{\max}$.
    Sieve(Vec<(f64, f64)>),
}

impl Grading {
    /// Fuller and Thompson's curve ($q = 0.5$) between `d_min` and `d_max`.
    pub fn fuller(d_min: f64, d_max: f64) -> Self {
        Grading::Fuller {
            d_min,
            d_max,
            exponent: 0.5,
        }
    }

    /// The smallest and largest diameters.
    pub fn range(&self) -> (f64, f64) {
        match self {
            Grading::Fuller { d_min, d_max, .. } => (*d_min, *d_max),
            Grading::Sieve(rows) => (
                rows.first().map_or(f64::NAN, |r| r.0),
                rows.last().map_or(f64::NAN, |r| r.0),
            ),
        }
    }

    /// The class bounds and each class's share of the aggregate area (shares sum to 1), largest
    /// class first.
    ///
    /// # Errors
    /// [`MesostructureError::Grading`] for a curve that does not describe any area.
    pub fn classes(&self) -> Result<Vec<(f64, f64, f64)>, MesostructureError> {
        let bad = |why: String| Err(MesostructureError::Grading { why });
        let rows: Vec<(f64, f64)> = match self {
            Grading::Fuller {
                d_min,
                d_max,
                exponent,
            } => {
                if !(d_min.is_finite() && *d_min > 0.0) {
                    return bad(format!("d_min = {} must be > 0", Num(*d_min)));
                }
                if !(d_max.is_finite() && d_max > d_min) {
                    return bad(format!(
                        "d_max = {} must be > d_min = {}",
                        Num(*d_max),
                        Num(*d_min)
                    ));
                }
                if !(exponent.is_finite() && *exponent > 0.0) {
                    return bad(format!("the exponent q = {} must be > 0", Num(*exponent)));
                }
                let ratio = (d_max / d_min).powf(1.0 / FULLER_CLASSES as f64);
                (0..=FULLER_CLASSES)
                    .map(|i| {
                        let d = if i == FULLER_CLASSES {
                            *d_max
                        } else {
                            d_min * ratio.powi(i as i32)
                        };
                        (d, (d / d_max).powf(*exponent))
                    })
                    .collect()
            }
            Grading::Sieve(rows) => {
                if rows.len() < 2 {
                    return bad(format!(
                        "a sieve table needs at least 2 rows, it has {}",
                        rows.len()
                    ));
                }
                for (k, &(d, p)) in rows.iter().enumerate() {
                    if !(d.is_finite() && d > 0.0) {
                        return bad(format!("sieve row {k}: size {} must be > 0", Num(d)));
                    }
                    if !(p.is_finite() && (0.0..=1.0).contains(&p)) {
                        return bad(format!(
                            "sieve row {k}: passing fraction {} must lie in [0, 1]",
                            Num(p)
                        ));
                    }
                    if k > 0 && (d <= rows[k - 1].0 || p < rows[k - 1].1) {
                        return bad(format!(
                            "sieve row {k} ({}, {}): sizes must increase and passing fractions \
                             must not decrease",
                            Num(d),
                            Num(p)
                        ));
                    }
                }
                rows.clone()
            }
        };
        let total = rows[rows.len() - 1].1 - rows[0].1;
        if total <= 0.0 {
            return bad(
                "the passing fraction does not grow between the smallest and the largest \
                        size: no aggregate area"
                    .into(),
            );
        }
        Ok(rows
            .windows(2)
            .rev()
            .map(|w| (w[0].0, w[1].0, (w[1].1 - w[0].1) / total))
            .collect())
    }
}

/// How to generate a mesostructure.
#[derive(Debug, Clone, PartialEq)]
pub struct MesostructureParams {
    /// The grading curve.
    pub grading: Grading,
    /// Target aggregate area over the domain's area, in (0, 0.7].
    pub area_fraction: f64,
    /// Least surface-to-surface distance between two aggregates (mm, ≥ 0).
    pub gap: f64,
    /// Least distance of an aggregate from the domain's boundary (mm, ≥ 0).
    pub cover: f64,
    /// The seed of [`NucleiRng`].
    pub seed: u64,
    /// Trial centres per aggregate before [`MesostructureError::CannotPlace`].
    pub max_tries: usize,
}

impl MesostructureParams {
    /// Fuller's curve between `d_min` and `d_max`, the fraction `area_fraction`, a gap and a
    /// cover of $0.1\,d_{\min}$, 100 000 trials per aggregate.
    pub fn new(d_min: f64, d_max: f64, area_fraction: f64, seed: u64) -> Self {
        Self {
            grading: Grading::fuller(d_min, d_max),
            area_fraction,
            gap: 0.1 * d_min,
            cover: 0.1 * d_min,
            seed,
            max_tries: 100_000,
        }
    }
}

/// One aggregate: a disc (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aggregate {
    /// Its centre.
    pub centre: Point2,
    /// Its radius.
    pub radius: f64,
}

/// The most trial centres per aggregate accepted in [`MesostructureParams::max_tries`].
pub const MAX_TRIES: usize = 10_000_000;
/// The most aggregates a mesostructure may hold (a bound on the memory a case can ask for).
pub const MAX_AGGREGATES: usize = 2_000_000;

/// Errors of mesostructure generation; each names the bad value.
///
/// (Placement errors; the tessellation's own are [`GeometryError`] inside
/// [`MesostructureError::Geometry`].)
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MesostructureError {
    /// The grading curve is malformed.
    #[error("grading curve: {why}")]
    Grading {
        /// Why.
        why: String,
    },
    /// A parameter is out of range.
    #[error("mesostructure `{name}` = {} is invalid: {why}", Num(*.value))]
    Parameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What would be valid.
        why: &'static str,
    },
    /// The largest aggregate does not fit in the domain with its cover.
    #[error(
        "an aggregate of diameter {} mm with cover {} mm does not fit in the domain (its largest \
         inscribed disc has a diameter of at most {} mm)",
        Num(*.diameter), Num(*.cover), Num(*.room)
    )]
    TooLarge {
        /// The aggregate's diameter.
        diameter: f64,
        /// The cover asked for.
        cover: f64,
        /// An upper bound of the largest inscribed disc's diameter.
        room: f64,
    },
    /// The target area is below half of the smallest aggregate's: the grading is too coarse for
    /// the body.
    #[error(
        "the target aggregate area {} mm² is less than half a disc of d_min = {} mm: no \
         aggregate would be placed; raise the fraction or lower the sizes",
        Num(*.target), Num(*.d_min)
    )]
    NoneTaken {
        /// The target area (mm²).
        target: f64,
        /// The smallest diameter of the grading (mm).
        d_min: f64,
    },
    /// The fraction asks for more aggregates than [`MAX_AGGREGATES`].
    #[error(
        "the mesostructure would hold more than {limit} aggregates; raise d_min or lower the \
         area fraction"
    )]
    TooMany {
        /// The limit.
        limit: usize,
    },
    /// The nuclei or the tessellation failed.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// An aggregate is too close to the boundary or to another for the outline's pairs of
    /// nuclei at the cell size.
    #[error(
        "aggregate {index} is {} mm from {what}; with s = {} mm its outline's nuclei need at least \
         {} mm: raise the gap or cover, or lower s",
        Num(*.distance), Num(*.s), Num(*.needed)
    )]
    TooClose {
        /// The aggregate.
        index: usize,
        /// What it is close to (`the boundary`, `aggregate 3`).
        what: String,
        /// The distance (surface to surface, mm).
        distance: f64,
        /// The cell size.
        s: f64,
        /// The least distance the construction needs (mm).
        needed: f64,
    },
    /// An aggregate found no place.
    #[error(
        "could not place aggregate {index} (diameter {} mm) in {tries} tries: {index} of {total} \
         placed, area fraction {} of the target {}; lower the fraction, the gap or the cover, or \
         widen the grading",
        Num(*.diameter), Num(*.reached), Num(*.target)
    )]
    CannotPlace {
        /// Its index (largest first).
        index: usize,
        /// Its diameter (mm).
        diameter: f64,
        /// Trials made.
        tries: usize,
        /// Aggregates to place.
        total: usize,
        /// The area fraction of those placed.
        reached: f64,
        /// The target fraction.
        target: f64,
    },
}

/// The diameters the grading asks for on a domain of area `area`, largest first (the *take*
/// step of the module docs).
///
/// # Errors
/// A malformed curve or parameter, [`MesostructureError::TooMany`].
pub fn take_diameters(
    area: f64,
    params: &MesostructureParams,
    rng: &mut NucleiRng,
) -> Result<Vec<f64>, MesostructureError> {
    check_params(params)?;
    let classes = params.grading.classes()?;
    let target = params.area_fraction * area;
    let disc = |d: f64| 0.25 * std::f64::consts::PI * d * d;
    let mut out = Vec::new();
    let (mut wanted, mut taken) = (0.0, 0.0);
    for (lo, hi, share) in classes {
        wanted += share * target;
        loop {
            let d = lo + (hi - lo) * uniform01(rng);
            if wanted - taken <= 0.5 * disc(d) {
                break;
            }
            if out.len() == MAX_AGGREGATES {
                return Err(MesostructureError::TooMany {
                    limit: MAX_AGGREGATES,
                });
            }
            out.push(d);
            taken += disc(d);
        }
    }
    // Largest first: uniform draws within a class come in any order.
    out.sort_by(|a, b| b.total_cmp(a));
    Ok(out)
}

fn check_params(p: &MesostructureParams) -> Result<(), MesostructureError> {
    let bad = |name, value, why| Err(MesostructureError::Parameter { name, value, why });
    if !(p.area_fraction.is_finite() && p.area_fraction > 0.0 && p.area_fraction <= 0.7) {
        return bad(
            "area_fraction",
            p.area_fraction,
            "must lie in (0, 0.7] (random packings of discs jam near 0.55 in 2D sections)",
        );
    }
    if !(p.gap.is_finite() && p.gap >= 0.0) {
        return bad("gap", p.gap, "must be finite and >= 0");
    }
    if !(p.cover.is_finite() && p.cover >= 0.0) {
        return bad("cover", p.cover, "must be finite and >= 0");
    }
    if p.max_tries == 0 || p.max_tries > MAX_TRIES {
        return bad("max_tries", p.max_tries as f64, "must lie in 1..=10000000");
    }
    Ok(())
}

/// The signed distance from `p` to the domain's boundary, positive inside (circles as circles).
pub(crate) fn clearance(domain: &Domain, p: Point2) -> f64 {
    domain
        .components
        .iter()
        .map(|c| {
            let inside_shape = match &c.shape {
                Shape::Polygon { vertices, .. } => {
                    let d = distance_to_polygon(p, vertices);
                    if point_in_polygon(p, vertices) { d } else { -d }
                }
                Shape::Circle { centre, radius, .. } => radius - (p - centre).norm(),
            };
            if c.is_hole {
                -inside_shape
            } else {
                inside_shape
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// A uniform grid over a box: each cell lists the aggregates whose grown disc overlaps it.
struct Grid {
    origin: Point2,
    h: f64,
    nx: usize,
    ny: usize,
    cells: Vec<Vec<u32>>,
}

impl Grid {
    fn new(lo: Point2, hi: Point2, h: f64) -> Self {
        // At most ~4·10^6 cells: h grows for a domain much larger than d_min.
        let (w, t) = ((hi.x - lo.x).max(h), (hi.y - lo.y).max(h));
        let h = h.max((w * t / 4.0e6).sqrt());
        let nx = (w / h).ceil() as usize + 1;
        let ny = (t / h).ceil() as usize + 1;
        Self {
            origin: lo,
            h,
            nx,
            ny,
            cells: vec![Vec::new(); nx * ny],
        }
    }

    /// The cell ranges a disc of radius `r` at `c` overlaps (clamped to the grid).
    fn span(&self, c: Point2, r: f64) -> (usize, usize, usize, usize) {
        let f = |v: f64, n: usize| (v / self.h).floor().clamp(0.0, (n - 1) as f64) as usize;
        (
            f(c.x - r - self.origin.x, self.nx),
            f(c.x + r - self.origin.x, self.nx),
            f(c.y - r - self.origin.y, self.ny),
            f(c.y + r - self.origin.y, self.ny),
        )
    }

    fn insert(&mut self, k: u32, c: Point2, r: f64) {
        let (x0, x1, y0, y1) = self.span(c, r);
        for j in y0..=y1 {
            for i in x0..=x1 {
                self.cells[j * self.nx + i].push(k);
            }
        }
    }
}

/// Places aggregates in `domain` (the module docs' take and place), largest first.
///
/// # Errors
/// A malformed grading or parameter; [`MesostructureError::TooLarge`] when the largest
/// aggregate cannot fit at all; [`MesostructureError::CannotPlace`] when one finds no place in
/// `max_tries` trials.
pub fn place_aggregates(
    domain: &Domain,
    params: &MesostructureParams,
) -> Result<Vec<Aggregate>, MesostructureError> {
    let mut rng = NucleiRng::seed_from_u64(params.seed);
    let area = domain.area();
    let diameters = take_diameters(area, params, &mut rng)?;
    let (lo, hi) = domain.bounding_box();
    let (d_min, _) = params.grading.range();
    let Some(&d_big) = diameters.first() else {
        return Err(MesostructureError::NoneTaken {
            target: params.area_fraction * area,
            d_min,
        });
    };
    let room = largest_inscribed_diameter(domain, lo, hi);
    if d_big + 2.0 * params.cover > room {
        return Err(MesostructureError::TooLarge {
            diameter: d_big,
            cover: params.cover,
            room,
        });
    }
    let mut grid = Grid::new(lo, hi, d_min.max(1e-9 * (hi.x - lo.x)));
    let mut placed: Vec<Aggregate> = Vec::with_capacity(diameters.len());
    let disc = |d: f64| 0.25 * std::f64::consts::PI * d * d;
    let mut placed_area = 0.0;
    for (index, &d) in diameters.iter().enumerate() {
        let r = 0.5 * d;
        let margin = r + params.cover;
        let (x0, x1) = (lo.x + margin, hi.x - margin);
        let (y0, y1) = (lo.y + margin, hi.y - margin);
        let mut found = None;
        if x1 >= x0 && y1 >= y0 {
            for _ in 0..params.max_tries {
                let c = Point2::new(
                    x0 + (x1 - x0) * uniform01(&mut rng),
                    y0 + (y1 - y0) * uniform01(&mut rng),
                );
                if clearance(domain, c) < margin {
                    continue;
                }
                let (i0, i1, j0, j1) = grid.span(c, r);
                let clear = (j0..=j1).all(|j| {
                    (i0..=i1).all(|i| {
                        grid.cells[j * grid.nx + i].iter().all(|&k| {
                            let a = &placed[k as usize];
                            (a.centre - c).norm() >= a.radius + r + params.gap
                        })
                    })
                });
                if clear {
                    found = Some(c);
                    break;
                }
            }
        }
        let Some(c) = found else {
            return Err(MesostructureError::CannotPlace {
                index,
                diameter: d,
                tries: params.max_tries,
                total: diameters.len(),
                reached: placed_area / area,
                target: params.area_fraction,
            });
        };
        grid.insert(placed.len() as u32, c, r + params.gap);
        placed.push(Aggregate {
            centre: c,
            radius: r,
        });
        placed_area += disc(d);
    }
    Ok(placed)
}

/// An upper bound of the diameter of the largest disc inside the domain: the clearance is
/// 1-Lipschitz, so its maximum is at most the largest value on a 64 × 64 grid of the bounding
/// box plus half the grid's diagonal spacing.
fn largest_inscribed_diameter(domain: &Domain, lo: Point2, hi: Point2) -> f64 {
    let n = 64;
    let (dx, dy) = ((hi.x - lo.x) / n as f64, (hi.y - lo.y) / n as f64);
    let mut best = f64::NEG_INFINITY;
    for j in 0..=n {
        for i in 0..=n {
            let p = Point2::new(lo.x + dx * i as f64, lo.y + dy * j as f64);
            best = best.max(clearance(domain, p));
        }
    }
    2.0 * (best + 0.5 * dx.hypot(dy))
}

/// The aggregate holding `p`, if any, by a linear scan (see [`AggregateIndex`] for many points).
pub fn aggregate_at(aggregates: &[Aggregate], p: Point2) -> Option<usize> {
    aggregates
        .iter()
        .position(|a| (p - a.centre).norm_squared() < a.radius * a.radius)
}

/// Finds which aggregate holds a point, on a grid: for tagging the cells of a tessellation.
pub struct AggregateIndex<'a> {
    aggregates: &'a [Aggregate],
    grid: Grid,
}

impl<'a> AggregateIndex<'a> {
    /// An index of `aggregates` (an empty set is fine).
    pub fn new(aggregates: &'a [Aggregate]) -> Self {
        let (mut lo, mut hi) = (
            Point2::new(f64::INFINITY, f64::INFINITY),
            Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        let mut r_min = f64::INFINITY;
        for a in aggregates {
            lo = Point2::new(
                lo.x.min(a.centre.x - a.radius),
                lo.y.min(a.centre.y - a.radius),
            );
            hi = Point2::new(
                hi.x.max(a.centre.x + a.radius),
                hi.y.max(a.centre.y + a.radius),
            );
            r_min = r_min.min(a.radius);
        }
        if aggregates.is_empty() {
            (lo, hi, r_min) = (Point2::origin(), Point2::new(1.0, 1.0), 0.5);
        }
        let mut grid = Grid::new(lo, hi, 2.0 * r_min);
        for (k, a) in aggregates.iter().enumerate() {
            grid.insert(k as u32, a.centre, a.radius);
        }
        Self { aggregates, grid }
    }

    /// The aggregates whose disc may come within `reach` of `p` (a superset, sorted).
    pub fn near(&self, p: Point2, reach: f64) -> Vec<usize> {
        let (i0, i1, j0, j1) = self.grid.span(p, reach);
        let mut out: Vec<usize> = (j0..=j1)
            .flat_map(|j| (i0..=i1).map(move |i| (i, j)))
            .flat_map(|(i, j)| {
                self.grid.cells[j * self.grid.nx + i]
                    .iter()
                    .map(|&k| k as usize)
            })
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// The aggregate holding `p` strictly inside, if any (the lowest index where two overlap).
    pub fn at(&self, p: Point2) -> Option<usize> {
        let g = &self.grid;
        let (x, y) = ((p.x - g.origin.x) / g.h, (p.y - g.origin.y) / g.h);
        if !(x >= 0.0 && y >= 0.0 && x < g.nx as f64 && y < g.ny as f64) {
            return None;
        }
        g.cells[y as usize * g.nx + x as usize]
            .iter()
            .copied()
            .filter(|&k| {
                let a = &self.aggregates[k as usize];
                (p - a.centre).norm_squared() < a.radius * a.radius
            })
            .min()
            .map(|k| k as usize)
    }
}

/// The phase of a point or cell: the matrix, or aggregate `k` (an index into the aggregates).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Phase {
    /// Outside every aggregate (mortar).
    Matrix,
    /// Inside the aggregate of this index.
    Aggregate(u32),
}

/// The half-distance $\delta$ of an outline's pairs (the module docs).
fn pair_offset(s: f64, r: f64) -> f64 {
    (0.2 * s).min(0.4 * r)
}

/// Nuclei whose cells follow the aggregate outlines (the module docs): [`generate_nuclei`]'s,
/// without the interior nuclei near an outline, and a pair of nuclei across each outline
/// every $s$ along it. The aggregates must be at least $0.8\,s$ apart and from the boundary
/// (place them with `gap` and `cover` of at least that).
///
/// # Errors
/// The nuclei's own errors; [`MesostructureError::TooClose`] when two aggregates, or an
/// aggregate and the boundary, are closer than $0.8\,s$ (the outer nuclei of one outline would
/// then fall into the empty circles that make another outline, or a boundary edge, a chain of
/// facets).
pub fn mesostructure_nuclei(
    domain: &Domain,
    params: &NucleiParams,
    aggregates: &[Aggregate],
) -> Result<Nuclei, MesostructureError> {
    let s = params.s;
    let mut nuclei = generate_nuclei(domain, params)?;
    // The pairs' outer nuclei must stay out of the empty circles of the neighbouring outlines'
    // trapezoids and of the boundary subsegments' diametral discs.
    let needed = 0.8 * s;
    let index = AggregateIndex::new(aggregates);
    for (k, a) in aggregates.iter().enumerate() {
        let cover = clearance(domain, a.centre) - a.radius;
        if cover < needed {
            return Err(MesostructureError::TooClose {
                index: k,
                what: "the boundary".into(),
                distance: cover,
                s,
                needed,
            });
        }
        let reach = a.radius + needed;
        for j in index.near(a.centre, reach) {
            let b = &aggregates[j];
            let g = (a.centre - b.centre).norm() - a.radius - b.radius;
            if j != k && g < needed {
                return Err(MesostructureError::TooClose {
                    index: k.max(j),
                    what: format!("aggregate {}", k.min(j)),
                    distance: g,
                    s,
                    needed,
                });
            }
        }
    }
    let offsets: Vec<f64> = aggregates
        .iter()
        .map(|a| pair_offset(s, a.radius))
        .collect();
    // Remove the random interior nuclei near an outline.
    let near = |p: Point2| {
        aggregates.iter().zip(&offsets).any(|(a, &d)| {
            let band = d + 0.4 * s;
            let r = (p - a.centre).norm();
            (r - a.radius).abs() < band
        })
    };
    let (mut points, mut tags) = (Vec::new(), Vec::new());
    for (p, t) in nuclei.points.iter().zip(&nuclei.tags) {
        if t.is_empty() && near(*p) {
            continue;
        }
        points.push(*p);
        tags.push(t.clone());
    }
    for (a, &d) in aggregates.iter().zip(&offsets) {
        let n = ((std::f64::consts::TAU * a.radius / s).ceil() as usize).max(6);
        for i in 0..n {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let (sn, cs) = t.sin_cos();
            for r in [a.radius - d, a.radius + d] {
                points.push(Point2::new(a.centre.x + r * cs, a.centre.y + r * sn));
                tags.push(Vec::new());
            }
        }
    }
    nuclei.points = points;
    nuclei.tags = tags;
    Ok(nuclei)
}

/// Each cell's phase: that of its nucleus.
pub fn cell_phases(tess: &Tessellation, aggregates: &[Aggregate]) -> Vec<Phase> {
    let index = AggregateIndex::new(aggregates);
    tess.nuclei()
        .iter()
        .map(|&p| {
            index
                .at(p)
                .map_or(Phase::Matrix, |k| Phase::Aggregate(k as u32))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Hole, Outline};

    fn square(side: f64) -> Domain {
        Domain::try_rectangle(0.0, 0.0, side, side).unwrap()
    }

    #[test]
    fn fuller_classes_share_the_area_as_the_curve() {
        let classes = Grading::fuller(2.0, 16.0).classes().unwrap();
        assert_eq!(classes.len(), FULLER_CLASSES);
        let total: f64 = classes.iter().map(|c| c.2).sum();
        assert!((total - 1.0).abs() < 1e-12);
        // The largest class first; P(d) = sqrt(d / 16) normalised over [2, 16].
        let p = |d: f64| (d / 16.0f64).sqrt();
        let (lo, hi, share) = classes[0];
        assert_eq!(hi, 16.0);
        assert!((share - (p(hi) - p(lo)) / (p(16.0) - p(2.0))).abs() < 1e-12);
    }

    #[test]
    fn malformed_curves_and_parameters_are_named() {
        let e = Grading::Sieve(vec![(4.0, 0.2), (2.0, 1.0)])
            .classes()
            .unwrap_err();
        assert!(e.to_string().contains("sizes must increase"), "{e}");
        let e = Grading::fuller(8.0, 4.0).classes().unwrap_err();
        assert!(e.to_string().contains("d_max = 4"), "{e}");
        let mut p = MesostructureParams::new(2.0, 8.0, 0.9, 1);
        let e = place_aggregates(&square(100.0), &p).unwrap_err();
        assert!(e.to_string().contains("area_fraction` = 0.9"), "{e}");
        p.area_fraction = 0.3;
        p.gap = f64::NAN;
        let e = place_aggregates(&square(100.0), &p).unwrap_err();
        assert!(e.to_string().contains("gap"), "{e}");
    }

    #[test]
    fn placement_keeps_gap_and_cover_and_reaches_the_fraction() {
        let domain = Domain::try_new(
            Outline::Rectangle {
                min: Point2::new(0.0, 0.0),
                max: Point2::new(150.0, 100.0),
            },
            vec![Hole::Circle {
                centre: Point2::new(75.0, 50.0),
                radius: 15.0,
            }],
        )
        .unwrap();
        let mut p = MesostructureParams::new(2.0, 12.0, 0.35, 7);
        p.gap = 0.4;
        p.cover = 1.0;
        let a = place_aggregates(&domain, &p).unwrap();
        assert!(a.len() > 100, "{} aggregates", a.len());
        for (i, x) in a.iter().enumerate() {
            assert!(clearance(&domain, x.centre) >= x.radius + p.cover - 1e-12);
            for y in &a[..i] {
                assert!((x.centre - y.centre).norm() >= x.radius + y.radius + p.gap - 1e-12);
            }
        }
        let placed: f64 = a
            .iter()
            .map(|x| std::f64::consts::PI * x.radius * x.radius)
            .sum();
        let fraction = placed / domain.area();
        // Each class ends within half of its smallest aggregate of its target: within
        // 16 half-discs of 2 mm of the whole.
        let slack = 16.0 * 0.5 * std::f64::consts::PI / domain.area();
        assert!((fraction - 0.35).abs() <= slack, "fraction {fraction}");
        // The placed area passing each class bound follows the curve: each class ends within
        // half of one of its aggregates of its target (carried to the next one), so the area
        // finer than a bound differs from the curve's by at most half a disc of that bound.
        let target = 0.35 * domain.area();
        let disc = |d: f64| 0.25 * std::f64::consts::PI * d * d;
        for (lo, hi, _) in p.grading.classes().unwrap() {
            let finer: f64 = a
                .iter()
                .filter(|x| 2.0 * x.radius < lo)
                .map(|x| disc(2.0 * x.radius))
                .sum();
            let curve = target * ((lo / 12.0f64).sqrt() - (2.0f64 / 12.0).sqrt())
                / (1.0 - (2.0f64 / 12.0).sqrt());
            assert!(
                (finer - curve).abs() <= 0.5 * disc(hi) + 0.5 * disc(lo) + 1e-9,
                "below {lo} mm: {finer} mm² placed against {curve} mm² on the curve"
            );
        }
    }

    #[test]
    fn placement_is_deterministic_per_seed() {
        let p = MesostructureParams::new(2.0, 8.0, 0.3, 3);
        let a = place_aggregates(&square(60.0), &p).unwrap();
        let b = place_aggregates(&square(60.0), &p).unwrap();
        assert_eq!(a, b);
        let c = place_aggregates(&square(60.0), &MesostructureParams { seed: 4, ..p }).unwrap();
        assert_ne!(a, c);
    }

    #[test]
    fn an_impossible_fraction_says_how_far_it_got() {
        let mut p = MesostructureParams::new(4.0, 8.0, 0.7, 1);
        p.max_tries = 2_000;
        let e = place_aggregates(&square(60.0), &p).unwrap_err();
        let MesostructureError::CannotPlace {
            index,
            total,
            reached,
            ..
        } = e
        else {
            panic!("{e}")
        };
        assert!(
            index > 0 && index < total && reached > 0.2 && reached < 0.7,
            "{e}"
        );
        assert!(e.to_string().contains("placed, area fraction"), "{e}");
    }

    #[test]
    fn an_aggregate_larger_than_the_body_is_refused() {
        let p = MesostructureParams::new(18.0, 19.5, 0.5, 1);
        let e = place_aggregates(&square(20.0), &p).unwrap_err();
        assert!(matches!(e, MesostructureError::TooLarge { .. }), "{e}");
        let p = MesostructureParams::new(30.0, 40.0, 0.5, 1);
        let e = place_aggregates(&square(20.0), &p).unwrap_err();
        assert!(matches!(e, MesostructureError::NoneTaken { .. }), "{e}");
    }

    #[test]
    fn cells_follow_the_outlines_exactly() {
        let domain = square(40.0);
        let mut p = MesostructureParams::new(3.0, 8.0, 0.3, 2);
        (p.gap, p.cover) = (0.8, 0.8);
        let aggregates = place_aggregates(&domain, &p).unwrap();
        let nuclei =
            mesostructure_nuclei(&domain, &NucleiParams::new(1.0, 5), &aggregates).unwrap();
        let tess = Tessellation::try_from_nuclei(&domain, &nuclei.points, &nuclei.tags).unwrap();
        let phases = cell_phases(&tess, &aggregates);
        let mut area = vec![0.0; aggregates.len()];
        for (c, ph) in phases.iter().enumerate() {
            if let Phase::Aggregate(k) = ph {
                area[*k as usize] += tess.cell_areas()[c];
            }
        }
        for (k, a) in aggregates.iter().enumerate() {
            // The outline is the circumscribed n-gon: its area n r² tan(π/n).
            let n = ((std::f64::consts::TAU * a.radius).ceil() as usize).max(6) as f64;
            let exact = n * a.radius * a.radius * (std::f64::consts::PI / n).tan();
            assert!(
                (area[k] - exact).abs() <= 1e-9 * exact,
                "aggregate {k}: cells {} vs n-gon {exact}",
                area[k]
            );
        }
        // No facet joins two cells of different aggregates.
        for f in tess.facets() {
            let (a, b) = (phases[f.cells[0].index()], phases[f.cells[1].index()]);
            assert!(
                a == b || a == Phase::Matrix || b == Phase::Matrix,
                "{a:?} meets {b:?}"
            );
        }
        let total: f64 = tess.cell_areas().iter().sum();
        assert!((total - domain.area()).abs() <= 1e-9 * domain.area());
    }

    #[test]
    fn outlines_too_close_for_the_cell_size_are_refused() {
        let domain = square(40.0);
        let mut p = MesostructureParams::new(3.0, 8.0, 0.3, 2);
        (p.gap, p.cover) = (0.5, 0.5);
        let aggregates = place_aggregates(&domain, &p).unwrap();
        let e = mesostructure_nuclei(&domain, &NucleiParams::new(1.0, 5), &aggregates).unwrap_err();
        assert!(matches!(e, MesostructureError::TooClose { .. }), "{e}");
        assert!(e.to_string().contains("raise the gap or cover"), "{e}");
    }

    #[test]
    fn the_index_finds_the_same_aggregate_as_a_scan() {
        let p = MesostructureParams::new(1.0, 8.0, 0.4, 11);
        let a = place_aggregates(&square(50.0), &p).unwrap();
        let index = AggregateIndex::new(&a);
        let mut rng = NucleiRng::seed_from_u64(5);
        let mut inside = 0;
        for _ in 0..20_000 {
            let q = Point2::new(50.0 * uniform01(&mut rng), 50.0 * uniform01(&mut rng));
            let k = index.at(q);
            assert_eq!(k, aggregate_at(&a, q), "{q:?}");
            inside += usize::from(k.is_some());
        }
        // The points inside aggregates sample the area fraction.
        let f = inside as f64 / 20_000.0;
        assert!((f - 0.4).abs() < 0.03, "{f}");
    }
}
