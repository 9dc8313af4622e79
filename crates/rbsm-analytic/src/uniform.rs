//! Homogeneous stress states (the square sample of the paper).

use crate::{AnalyticError, Stress, StressField, check_finite, check_point};

/// A homogeneous stress field $\boldsymbol\sigma(x, y) = \boldsymbol\sigma$ everywhere.
///
/// This is the exact elasticity solution of a plate whose edges carry uniform tractions
/// $\boldsymbol\sigma\,\mathbf n$; equilibrium holds trivially and, for a linear elastic
/// material, the strain is uniform too. In the paper's square sample the loaded edges are
/// displaced uniformly with rollers, which produces exactly such a state; its reference stress is
/// the applied one, $\sigma_0 = R/(W t) = s$.
///
/// The domain is the whole plane.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Uniform {
    /// The stress everywhere (MPa).
    pub sigma: Stress,
}

impl Uniform {
    /// A uniform field with the given stress, checking that its components are finite.
    ///
    /// # Errors
    /// [`AnalyticError::NonFinite`] when a component is NaN or infinite.
    pub fn try_new(sigma: Stress) -> Result<Self, AnalyticError> {
        check_finite("sigma.xx", sigma.xx)?;
        check_finite("sigma.yy", sigma.yy)?;
        check_finite("sigma.xy", sigma.xy)?;
        Ok(Uniform { sigma })
    }

    /// Uniaxial stress along $x$: $\sigma_{xx} = s$, $\sigma_{yy} = \sigma_{xy} = 0$.
    #[must_use]
    pub const fn uniaxial_x(s: f64) -> Self {
        Uniform {
            sigma: Stress::new(s, 0.0, 0.0),
        }
    }

    /// Uniaxial stress along $y$: $\sigma_{yy} = s$, $\sigma_{xx} = \sigma_{xy} = 0$ (the
    /// paper's uniaxial test of the square sample).
    #[must_use]
    pub const fn uniaxial_y(s: f64) -> Self {
        Uniform {
            sigma: Stress::new(0.0, s, 0.0),
        }
    }

    /// Equal biaxial stress $\sigma_{xx} = \sigma_{yy} = s$, $\sigma_{xy} = 0$.
    #[must_use]
    pub const fn equal_biaxial(s: f64) -> Self {
        Uniform {
            sigma: Stress::new(s, s, 0.0),
        }
    }

    /// The paper's "pure shear": $\sigma_{xx} = s$, $\sigma_{yy} = -s$, $\sigma_{xy} = 0$
    /// (its Table 2).
    ///
    /// In axes turned by 45° this is the shear stress $\tau = s$ with no normal stress, and its
    /// Mohr circle is centred at the origin with radius $s$.
    #[must_use]
    pub const fn pure_shear(s: f64) -> Self {
        Uniform {
            sigma: Stress::new(s, -s, 0.0),
        }
    }
}

impl StressField for Uniform {
    /// Returns `self.sigma` at every point.
    fn stress(&self, _x: f64, _y: f64) -> Stress {
        self.sigma
    }

    /// Returns `self.sigma`; fails only for a non-finite coordinate.
    fn try_stress(&self, x: f64, y: f64) -> Result<Stress, AnalyticError> {
        check_point(x, y)?;
        Ok(self.sigma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constructors() {
        assert_eq!(Uniform::uniaxial_x(2.0).sigma, Stress::new(2.0, 0.0, 0.0));
        assert_eq!(Uniform::uniaxial_y(2.0).sigma, Stress::new(0.0, 2.0, 0.0));
        assert_eq!(
            Uniform::equal_biaxial(2.0).sigma,
            Stress::new(2.0, 2.0, 0.0)
        );
        assert_eq!(Uniform::pure_shear(2.0).sigma, Stress::new(2.0, -2.0, 0.0));
        let s = Stress::new(1.0, 2.0, 3.0);
        assert_eq!(Uniform::try_new(s), Ok(Uniform { sigma: s }));
    }

    #[test]
    fn rejects_non_finite() {
        assert!(matches!(
            Uniform::try_new(Stress::new(f64::NAN, 0.0, 0.0)),
            Err(AnalyticError::NonFinite {
                name: "sigma.xx",
                ..
            })
        ));
        assert!(matches!(
            Uniform::try_new(Stress::new(0.0, 0.0, f64::INFINITY)),
            Err(AnalyticError::NonFinite {
                name: "sigma.xy",
                ..
            })
        ));
        let u = Uniform::pure_shear(1.0);
        assert!(matches!(
            u.try_stress(f64::NAN, 0.0),
            Err(AnalyticError::NonFinite { name: "x", .. })
        ));
        assert_eq!(u.stress(1e6, -3.0), u.sigma);
    }

    #[test]
    fn pure_shear_is_shear_at_45_degrees() {
        let u = Uniform::pure_shear(1.5);
        let (rr, tt, rt) = u.sigma.to_polar(std::f64::consts::FRAC_PI_4);
        assert!(rr.abs() < 1e-15 && tt.abs() < 1e-15);
        assert!((rt.abs() - 1.5).abs() < 1e-15);
    }
}
