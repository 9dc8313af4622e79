//! The plane stress tensor in Cartesian components.

use std::ops::{Add, Mul, Neg, Sub};

/// A symmetric plane stress tensor in Cartesian components (MPa), tension positive.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Stress {
    /// Normal stress $\sigma_{xx}$.
    pub xx: f64,
    /// Normal stress $\sigma_{yy}$.
    pub yy: f64,
    /// Shear stress $\sigma_{xy} = \sigma_{yx}$.
    pub xy: f64,
}

impl Stress {
    /// The zero stress.
    pub const ZERO: Stress = Stress {
        xx: 0.0,
        yy: 0.0,
        xy: 0.0,
    };

    /// Builds a stress from its components $(\sigma_{xx}, \sigma_{yy}, \sigma_{xy})$.
    #[must_use]
    pub const fn new(xx: f64, yy: f64, xy: f64) -> Self {
        Stress { xx, yy, xy }
    }

    /// The isotropic stress $s\,\mathbf I$.
    #[must_use]
    pub const fn isotropic(s: f64) -> Self {
        Stress {
            xx: s,
            yy: s,
            xy: 0.0,
        }
    }

    /// Builds the Cartesian stress from polar components.
    ///
    /// `theta` is the angle of the radial unit vector $\mathbf e_r = (\cos\theta, \sin\theta)$
    /// from the $+x$ axis (counter-clockwise) and $\mathbf e_\theta = (-\sin\theta, \cos\theta)$;
    /// `srr`, `stt`, `srt` are $\sigma_{rr}$, $\sigma_{\theta\theta}$, $\sigma_{r\theta}$.
    #[must_use]
    pub fn from_polar(srr: f64, stt: f64, srt: f64, theta: f64) -> Self {
        let (s, c) = theta.sin_cos();
        let (s2, c2) = (2.0 * s * c, c * c - s * s);
        let mean = 0.5 * (srr + stt);
        let half = 0.5 * (srr - stt);
        Stress {
            xx: mean + half * c2 - srt * s2,
            yy: mean - half * c2 + srt * s2,
            xy: half * s2 + srt * c2,
        }
    }

    /// The polar components $(\sigma_{rr}, \sigma_{\theta\theta}, \sigma_{r\theta})$ in the frame
    /// $\mathbf e_r = (\cos\theta, \sin\theta)$, $\mathbf e_\theta = (-\sin\theta, \cos\theta)$.
    #[must_use]
    pub fn to_polar(self, theta: f64) -> (f64, f64, f64) {
        let (s, c) = theta.sin_cos();
        let (s2, c2) = (2.0 * s * c, c * c - s * s);
        let mean = 0.5 * (self.xx + self.yy);
        let half = 0.5 * (self.xx - self.yy);
        (
            mean + half * c2 + self.xy * s2,
            mean - half * c2 - self.xy * s2,
            -half * s2 + self.xy * c2,
        )
    }

    /// Every component multiplied by `k`.
    #[must_use]
    pub fn scaled(self, k: f64) -> Self {
        Stress {
            xx: self.xx * k,
            yy: self.yy * k,
            xy: self.xy * k,
        }
    }

    /// The component-wise sum `self + other`.
    // The operator is implemented too; the inherent method keeps `a.add(b)` usable without
    // importing `std::ops::Add`.
    #[allow(clippy::should_implement_trait)]
    #[must_use]
    pub fn add(self, other: Stress) -> Self {
        Stress {
            xx: self.xx + other.xx,
            yy: self.yy + other.yy,
            xy: self.xy + other.xy,
        }
    }

    /// The component-wise difference `self - other`.
    // See `add` for why this is an inherent method as well as an operator.
    #[allow(clippy::should_implement_trait)]
    #[must_use]
    pub fn sub(self, other: Stress) -> Self {
        Stress {
            xx: self.xx - other.xx,
            yy: self.yy - other.yy,
            xy: self.xy - other.xy,
        }
    }

    /// The largest absolute component, $\max(|\sigma_{xx}|, |\sigma_{yy}|, |\sigma_{xy}|)$
    /// (NaN if a component is NaN).
    #[must_use]
    pub fn max_abs(self) -> f64 {
        if self.xx.is_nan() || self.yy.is_nan() || self.xy.is_nan() {
            return f64::NAN;
        }
        self.xx.abs().max(self.yy.abs()).max(self.xy.abs())
    }

    /// Whether every component is finite.
    #[must_use]
    pub fn is_finite(self) -> bool {
        self.xx.is_finite() && self.yy.is_finite() && self.xy.is_finite()
    }

    /// The traction vector $\boldsymbol\sigma\,\mathbf n$ on a plane of (unit) normal
    /// $(n_x, n_y)$.
    #[must_use]
    pub fn traction(self, nx: f64, ny: f64) -> (f64, f64) {
        (self.xx * nx + self.xy * ny, self.xy * nx + self.yy * ny)
    }

    /// The trace $\sigma_{xx} + \sigma_{yy}$.
    #[must_use]
    pub fn trace(self) -> f64 {
        self.xx + self.yy
    }
}

impl Add for Stress {
    type Output = Stress;

    fn add(self, other: Stress) -> Stress {
        Stress::add(self, other)
    }
}

impl Sub for Stress {
    type Output = Stress;

    fn sub(self, other: Stress) -> Stress {
        Stress::sub(self, other)
    }
}

impl Neg for Stress {
    type Output = Stress;

    fn neg(self) -> Stress {
        self.scaled(-1.0)
    }
}

impl Mul<f64> for Stress {
    type Output = Stress;

    fn mul(self, k: f64) -> Stress {
        self.scaled(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helpers() {
        let a = Stress::new(1.0, -2.0, 0.5);
        let b = Stress::new(0.5, 1.0, -1.5);
        assert_eq!(a.scaled(2.0), Stress::new(2.0, -4.0, 1.0));
        assert_eq!(a.sub(b), Stress::new(0.5, -3.0, 2.0));
        assert_eq!(a - b, a.sub(b));
        assert_eq!(a + b, Stress::new(1.5, -1.0, -1.0));
        assert_eq!(-a, a.scaled(-1.0));
        assert_eq!(a * 3.0, a.scaled(3.0));
        assert_eq!(a.max_abs(), 2.0);
        assert_eq!(b.max_abs(), 1.5);
        assert!(Stress::new(f64::NAN, 0.0, 0.0).max_abs().is_nan());
        assert!(!Stress::new(0.0, f64::INFINITY, 0.0).is_finite());
        assert_eq!(a.traction(1.0, 0.0), (1.0, 0.5));
        assert_eq!(a.traction(0.0, 1.0), (0.5, -2.0));
        assert_eq!(a.trace(), -1.0);
        assert_eq!(Stress::isotropic(3.0), Stress::new(3.0, 3.0, 0.0));
    }

    #[test]
    fn polar_round_trip() {
        let a = Stress::new(1.3, -0.7, 0.4);
        for k in 0..16 {
            let th = 0.4 * f64::from(k) - 3.0;
            let (rr, tt, rt) = a.to_polar(th);
            let b = Stress::from_polar(rr, tt, rt, th);
            assert!(a.sub(b).max_abs() < 1e-15, "{a:?} {b:?}");
            // sigma_rr is the normal traction on the plane of normal e_r.
            let (c, s) = (th.cos(), th.sin());
            let (tx, ty) = a.traction(c, s);
            assert!((tx * c + ty * s - rr).abs() < 1e-15);
            assert!((-tx * s + ty * c - rt).abs() < 1e-15);
        }
    }
}
