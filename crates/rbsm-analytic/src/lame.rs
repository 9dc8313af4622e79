//! Lamé's thick-walled cylinder: a ring $a \le r \le b$ under uniform pressures on its inner and
//! outer circles (Timoshenko & Goodier, *Theory of Elasticity*, the article on thick-walled
//! cylinders).

use crate::{
    AnalyticError, BOUNDARY_TOLERANCE, Stress, StressField, check_finite, check_point,
    check_positive,
};

/// A ring with inner radius $a$ and outer radius $b$, centred at the origin, under the pressure
/// $p_i$ on $r = a$ and $p_o$ on $r = b$ (positive pushing into the material):
///
/// $$\sigma_{rr} = A - \frac{B}{r^2},\qquad \sigma_{\theta\theta} = A + \frac{B}{r^2},\qquad
/// \sigma_{r\theta} = 0,$$
///
/// $$A = \frac{p_i a^2 - p_o b^2}{b^2 - a^2},\qquad B = \frac{(p_i - p_o)\,a^2 b^2}{b^2 - a^2},$$
///
/// so that $\sigma_{rr}(a) = -p_i$ and $\sigma_{rr}(b) = -p_o$. The stress does not depend on the
/// elastic constants (plane stress and plane strain alike).
///
/// # Domain
/// $a \le r \le b$; [`StressField::try_stress`] accepts points within
/// [`BOUNDARY_TOLERANCE`] (relative) of the two circles.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Lame {
    inner: f64,
    outer: f64,
    p_inner: f64,
    p_outer: f64,
}

impl Lame {
    /// A ring of radii `inner` $< $ `outer` (mm) under the pressures `p_inner` and `p_outer`
    /// (MPa).
    ///
    /// # Errors
    /// [`AnalyticError::NonPositive`] or [`AnalyticError::NonFinite`] for a bad radius (also
    /// `outer - inner` must be positive), [`AnalyticError::NonFinite`] for a pressure.
    pub fn try_new(
        inner: f64,
        outer: f64,
        p_inner: f64,
        p_outer: f64,
    ) -> Result<Self, AnalyticError> {
        check_positive("inner radius", inner)?;
        check_positive("outer radius", outer)?;
        check_positive("outer radius - inner radius", outer - inner)?;
        Ok(Self {
            inner,
            outer,
            p_inner: check_finite("p_inner", p_inner)?,
            p_outer: check_finite("p_outer", p_outer)?,
        })
    }

    /// $(\sigma_{rr}, \sigma_{\theta\theta})$ at radius `r` (MPa).
    pub fn polar_stress(&self, r: f64) -> (f64, f64) {
        let (a2, b2) = (self.inner * self.inner, self.outer * self.outer);
        let big_a = (self.p_inner * a2 - self.p_outer * b2) / (b2 - a2);
        let big_b = (self.p_inner - self.p_outer) * a2 * b2 / (b2 - a2);
        (big_a - big_b / (r * r), big_a + big_b / (r * r))
    }
}

impl StressField for Lame {
    /// Lamé's formulas in Cartesian form; finite except at the centre.
    fn stress(&self, x: f64, y: f64) -> Stress {
        let r = x.hypot(y);
        let (srr, stt) = self.polar_stress(r);
        Stress::from_polar(srr, stt, 0.0, y.atan2(x))
    }

    /// Fails for a non-finite coordinate or a point outside the ring.
    fn try_stress(&self, x: f64, y: f64) -> Result<Stress, AnalyticError> {
        check_point(x, y)?;
        let r = x.hypot(y);
        if r < self.inner * (1.0 - BOUNDARY_TOLERANCE)
            || r > self.outer * (1.0 + BOUNDARY_TOLERANCE)
        {
            return Err(AnalyticError::OutsideDomain {
                x,
                y,
                why: "r outside [inner radius, outer radius]",
            });
        }
        Ok(self.stress(x, y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundary_pressures_and_equilibrium() {
        let l = Lame::try_new(40.0, 100.0, 10.0, 2.0).unwrap();
        let (srr_a, _) = l.polar_stress(40.0);
        let (srr_b, _) = l.polar_stress(100.0);
        assert!((srr_a + 10.0).abs() < 1e-12 && (srr_b + 2.0).abs() < 1e-12);
        // Radial equilibrium d(r σrr)/dr = σθθ, by central differences.
        for r in [45.0, 70.0, 95.0] {
            let h = 1e-4;
            let d =
                ((r + h) * l.polar_stress(r + h).0 - (r - h) * l.polar_stress(r - h).0) / (2.0 * h);
            assert!((d - l.polar_stress(r).1).abs() < 1e-6, "{r}");
        }
        // On the x axis σxx = σrr, σyy = σθθ; on the y axis the roles swap.
        let (srr, stt) = l.polar_stress(60.0);
        let s = l.stress(60.0, 0.0);
        assert!((s.xx - srr).abs() < 1e-12 && (s.yy - stt).abs() < 1e-12 && s.xy.abs() < 1e-12);
        let s = l.stress(0.0, 60.0);
        assert!((s.yy - srr).abs() < 1e-12 && (s.xx - stt).abs() < 1e-12);
        assert!(l.try_stress(30.0, 0.0).is_err() && l.try_stress(0.0, 100.0).is_ok());
        assert!(Lame::try_new(50.0, 40.0, 1.0, 0.0).is_err());
    }
}
