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

/// An angular sector about `centre`: the directions within `half_angle` (radians, in
/// $[0, \pi]$) of the unit vector `axis`. Arc loads act on the part of the boundary inside one
/// ([`crate::Tessellation::lengths_in_sector`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sector {
    /// The apex (mm).
    pub centre: Point2,
    /// The bisector (a unit vector).
    pub axis: Vector2,
    /// Half the opening angle (radians).
    pub half_angle: f64,
}

impl Sector {
    /// The sector from polar angle `from` to `to` (radians, counter-clockwise, any real values;
    /// `to = from + 2π` is the whole plane, `to = from` a single ray).
    pub fn from_angles(centre: Point2, from: f64, to: f64) -> Self {
        let tau = std::f64::consts::TAU;
        let span = (to - from).rem_euclid(tau);
        let span = if span == 0.0 && to != from { tau } else { span };
        let mid = from + 0.5 * span;
        Self {
            centre,
            axis: Vector2::new(mid.cos(), mid.sin()),
            half_angle: 0.5 * span,
        }
    }

    /// The length of the part of the segment $[\mathbf a, \mathbf b]$ inside the sector (mm).
    ///
    /// Up to a right angle, the sector is the intersection of two half-planes bounded by the rays
    /// at $\pm\alpha$ from the axis and of the half-plane on the axis' side; each condition is
    /// linear along the segment, so the inside part is one interval of the segment's parameter.
    /// A wider sector is the plane less the (convex) sector opposite it.
    pub fn length_inside(&self, a: Point2, b: Point2) -> f64 {
        let half_pi = std::f64::consts::FRAC_PI_2;
        if self.half_angle > half_pi {
            let opposite = Sector {
                centre: self.centre,
                axis: -self.axis,
                half_angle: std::f64::consts::PI - self.half_angle,
            };
            return ((b - a).norm() - opposite.length_inside(a, b)).max(0.0);
        }
        let rotate = |v: Vector2, t: f64| {
            let (s, c) = t.sin_cos();
            Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
        };
        let cross = |u: Vector2, v: Vector2| u.x * v.y - u.y * v.x;
        let (axis, alpha) = (self.axis, self.half_angle);
        let (e_minus, e_plus) = (rotate(axis, -alpha), rotate(axis, alpha));
        let (pa, d) = (a - self.centre, b - a);
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        // Inside: counter-clockwise of e_minus, clockwise of e_plus, and on the side of `axis`;
        // each as c0 + t c1 >= 0 for the point a + t d.
        for (c0, c1) in [
            (cross(e_minus, pa), cross(e_minus, d)),
            (cross(pa, e_plus), cross(d, e_plus)),
            (axis.dot(&pa), axis.dot(&d)),
        ] {
            if c1 == 0.0 {
                if c0 < 0.0 {
                    return 0.0;
                }
            } else if c1 > 0.0 {
                lo = lo.max(-c0 / c1);
            } else {
                hi = hi.min(-c0 / c1);
            }
        }
        if hi > lo { (hi - lo) * d.norm() } else { 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point2 {
        Point2::new(x, y)
    }

    #[test]
    fn sector_clips_segments() {
        let up = Sector {
            centre: Point2::origin(),
            axis: Vector2::new(0.0, 1.0),
            half_angle: 30f64.to_radians(),
        };
        let t = up.half_angle.tan();
        // A horizontal segment at y = 1 across the whole sector: its inside part is 2 tan 30°.
        let l = up.length_inside(p(-2.0, 1.0), p(2.0, 1.0));
        assert!((l - 2.0 * t).abs() < 1e-14, "{l}");
        // Half inside, reversed direction.
        let l = up.length_inside(p(0.0, 1.0), p(-2.0, 1.0));
        assert!((l - t).abs() < 1e-14, "{l}");
        // Entirely inside, entirely outside, and on the opposite side of the centre.
        assert!((up.length_inside(p(-0.1, 1.0), p(0.1, 1.0)) - 0.2).abs() < 1e-15);
        assert_eq!(up.length_inside(p(1.0, 1.0), p(2.0, 1.0)), 0.0);
        assert_eq!(up.length_inside(p(-0.1, -1.0), p(0.1, -1.0)), 0.0);
    }

    #[test]
    fn length_inside_a_sector() {
        // The quarter-plane x, y > 0 seen as a sector of half-angle 45° about (1, 1)/√2.
        let q = Sector::from_angles(p(0.0, 0.0), 0.0, std::f64::consts::FRAC_PI_2);
        assert!((q.length_inside(p(-1.0, 1.0), p(3.0, 1.0)) - 3.0).abs() < 1e-12);
        assert_eq!(q.length_inside(p(-2.0, -1.0), p(-1.0, -1.0)), 0.0);
        // A segment through the apex's opposite side is outside (the third condition).
        let narrow = Sector {
            centre: p(0.0, 0.0),
            axis: Vector2::new(0.0, 1.0),
            half_angle: 0.1,
        };
        assert_eq!(narrow.length_inside(p(-0.01, -1.0), p(0.01, -1.0)), 0.0);
        assert!(
            (narrow.length_inside(p(-1.0, 1.0), p(1.0, 1.0)) - 2.0 * 0.1f64.tan()).abs() < 1e-12
        );
        // Wider than a half-plane: the complement of the opposite sector.
        let wide = Sector::from_angles(p(0.0, 0.0), 0.0, 1.5 * std::f64::consts::PI);
        let l = wide.length_inside(p(1.0, -1.0), p(1.0, 1.0));
        assert!((l - 1.0).abs() < 1e-12, "{l}");
        let whole = Sector::from_angles(p(0.0, 0.0), 1.0, 1.0 + std::f64::consts::TAU);
        assert!((whole.length_inside(p(1.0, -1.0), p(1.0, 1.0)) - 2.0).abs() < 1e-12);
    }
}
