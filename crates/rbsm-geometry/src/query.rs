//! Geometric selections of points (contact points, nuclei): a band around a line, a ring around a
//! circle. Sections of the paper's figures are bands of half-width $s/2$ around a line; near-hole
//! sets are rings around the hole.

use crate::{Point2, Vector2};

/// An infinite line through `point` along `direction` (need not be unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// A point of the line.
    pub point: Point2,
    /// Its direction.
    pub direction: Vector2,
}

impl Line {
    /// The vertical line $x = x_0$.
    pub fn vertical(x0: f64) -> Self {
        Self {
            point: Point2::new(x0, 0.0),
            direction: Vector2::new(0.0, 1.0),
        }
    }
    /// The horizontal line $y = y_0$.
    pub fn horizontal(y0: f64) -> Self {
        Self {
            point: Point2::new(0.0, y0),
            direction: Vector2::new(1.0, 0.0),
        }
    }
    /// Distance from `p` to the line.
    pub fn distance(&self, p: Point2) -> f64 {
        (self.direction.perp(&(p - self.point)) / self.direction.norm()).abs()
    }
}

/// Indices of the points within `half_width` of `line` (inclusive), in input order.
pub fn select_in_band(
    points: impl IntoIterator<Item = Point2>,
    line: &Line,
    half_width: f64,
) -> Vec<usize> {
    points
        .into_iter()
        .enumerate()
        .filter(|(_, p)| line.distance(*p) <= half_width)
        .map(|(k, _)| k)
        .collect()
}

/// Indices of the points whose distance from `centre` differs from `radius` by at most
/// `max_distance` (inclusive), in input order: a ring on both sides of the circle, so points next
/// to the chords of an inscribed polygon (slightly inside the circle) are kept.
pub fn select_near_circle(
    points: impl IntoIterator<Item = Point2>,
    centre: Point2,
    radius: f64,
    max_distance: f64,
) -> Vec<usize> {
    points
        .into_iter()
        .enumerate()
        .filter(|(_, p)| ((p - centre).norm() - radius).abs() <= max_distance)
        .map(|(k, _)| k)
        .collect()
}
