//! The computational domain $\Omega_h$: the polygon through the boundary nuclei.
//!
//! Straight edges keep their shape (their nuclei lie on them), so a polygonal component is its own
//! polygon. A circle becomes the inscribed polygon through its nuclei; containment in it is found
//! in $O(\log n)$ by locating the sector of the point's polar angle and testing one chord.

use crate::Point2;
use crate::domain::{distance_to_polygon, point_in_polygon};

/// One closed component of $\partial\Omega_h$.
#[derive(Debug, Clone)]
pub(crate) enum RegionShape {
    /// A polygon (vertices counter-clockwise around the shape).
    Polygon { vertices: Vec<Point2> },
    /// The polygon through nuclei on a circle, sorted by polar angle in `[0, 2π)`.
    Inscribed {
        centre: Point2,
        angles: Vec<f64>,
        points: Vec<Point2>,
    },
}

impl RegionShape {
    pub fn inscribed(centre: Point2, mut points: Vec<Point2>) -> Self {
        let angle = |p: &Point2| {
            let a = (p.y - centre.y).atan2(p.x - centre.x);
            if a < 0.0 {
                a + std::f64::consts::TAU
            } else {
                a
            }
        };
        points.sort_by(|a, b| angle(a).total_cmp(&angle(b)));
        let angles = points.iter().map(angle).collect();
        RegionShape::Inscribed {
            centre,
            angles,
            points,
        }
    }

    /// Signed distance to the component's boundary, positive inside the shape. Exact for
    /// polygons; for inscribed polygons it is the distance to the chord of the point's sector
    /// (exact near the boundary, which is where it is used).
    pub fn signed_distance(&self, p: Point2) -> f64 {
        match self {
            RegionShape::Polygon { vertices } => {
                let d = distance_to_polygon(p, vertices);
                if point_in_polygon(p, vertices) { d } else { -d }
            }
            RegionShape::Inscribed {
                centre,
                angles,
                points,
            } => {
                let (a, b) = sector_chord(*centre, angles, points, p);
                let ab = b - a;
                ab.perp(&(p - a)) / ab.norm()
            }
        }
    }

    /// Whether `p` is inside the shape (boundary points may go either way).
    pub fn contains(&self, p: Point2) -> bool {
        match self {
            RegionShape::Polygon { vertices } => point_in_polygon(p, vertices),
            RegionShape::Inscribed { .. } => self.signed_distance(p) > 0.0,
        }
    }
}

fn sector_chord(centre: Point2, angles: &[f64], points: &[Point2], p: Point2) -> (Point2, Point2) {
    let mut t = (p.y - centre.y).atan2(p.x - centre.x);
    if t < 0.0 {
        t += std::f64::consts::TAU;
    }
    let n = points.len();
    // Index of the last angle <= t (wrapping to the last point when t precedes the first).
    let k = angles.partition_point(|&a| a <= t);
    let k = if k == 0 { n - 1 } else { k - 1 };
    (points[k], points[(k + 1) % n])
}

/// $\Omega_h$: the outer component minus the holes.
#[derive(Debug, Clone)]
pub(crate) struct Region {
    pub outer: RegionShape,
    pub holes: Vec<RegionShape>,
}

impl Region {
    /// Whether `p` is inside $\Omega_h$ (strictly, up to round-off at the boundary).
    pub fn contains(&self, p: Point2) -> bool {
        self.outer.contains(p) && !self.holes.iter().any(|h| h.contains(p))
    }

    /// Signed distance to $\partial\Omega_h$, positive inside.
    pub fn signed_distance(&self, p: Point2) -> f64 {
        self.holes
            .iter()
            .map(|h| -h.signed_distance(p))
            .fold(self.outer.signed_distance(p), f64::min)
    }

    /// Area of $\Omega_h$ (mm²).
    pub fn area(&self) -> f64 {
        let area = |s: &RegionShape| match s {
            RegionShape::Polygon { vertices } => crate::domain::polygon_area(vertices),
            RegionShape::Inscribed { points, .. } => crate::domain::polygon_area(points),
        };
        area(&self.outer) - self.holes.iter().map(area).sum::<f64>()
    }

    /// The closed rings of $\partial\Omega_h$ (outer first, then the holes), as vertex lists: the
    /// segments between consecutive vertices, last to first included.
    pub fn rings(&self) -> impl Iterator<Item = &[Point2]> {
        std::iter::once(&self.outer)
            .chain(&self.holes)
            .map(|s| match s {
                RegionShape::Polygon { vertices } => vertices.as_slice(),
                RegionShape::Inscribed { points, .. } => points.as_slice(),
            })
    }

    /// Bounding box of $\Omega_h$.
    pub fn bounding_box(&self) -> (Point2, Point2) {
        match &self.outer {
            RegionShape::Polygon { vertices } => crate::domain::bbox(vertices),
            RegionShape::Inscribed { points, .. } => crate::domain::bbox(points),
        }
    }
}
