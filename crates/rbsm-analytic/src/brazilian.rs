//! The Brazilian disc under two diametral point loads.

use crate::{
    AnalyticError, BOUNDARY_TOLERANCE, Stress, StressField, brazilian_sigma0, check_point,
    check_positive,
};
use std::f64::consts::PI;

/// A disc of diameter $D$ and thickness $t$ compressed by two equal and opposite concentrated
/// forces $P$ applied at the poles $(0, \pm R)$, $R = D/2$, along the $y$ diameter (the
/// classical solution of Hertz, given by Timoshenko & Goodier, *Theory of Elasticity*, in the
/// article on the circular disk).
///
/// # The solution
///
/// A concentrated force $P$ pressing normally on the straight edge of a half-plane of thickness
/// $t$ produces Flamant's *simple radial distribution*: about the load point, in polar
/// coordinates $(\varrho, \phi)$ with $\phi$ measured from the direction of the force, the only
/// stress is the radial compression $\sigma_\varrho = -\dfrac{2P}{\pi t}\dfrac{\cos\phi}{\varrho}$.
/// Its contour lines $\cos\phi/\varrho = $ const are circles through the load point tangent to the
/// edge, so on the circle of diameter $D$ through the load point it is a compression of constant
/// value $2P/(\pi D t)$ along the chord from the load point.
///
/// Put one such field at each pole. At a point of the rim the two chords to the poles are
/// perpendicular (the angle in a semicircle is a right angle), so the two fields add up to an
/// isotropic compression $2P/(\pi D t)$ there, i.e. a uniform normal pressure on the rim.
/// Superposing the uniform tension $\sigma_0\,\mathbf I$, $\sigma_0 = 2P/(\pi D t)$, cancels
/// it and leaves a rim free of traction except at the two poles. With
/// $r_1^2 = x^2 + (R - y)^2$ and $r_2^2 = x^2 + (R + y)^2$ the distances to the poles:
///
/// ```text
/// σxx = −(2P/πt) [ (R − y) x² / r1⁴ + (R + y) x² / r2⁴ − 1/D ]
/// σyy = −(2P/πt) [ (R − y)³ / r1⁴ + (R + y)³ / r2⁴ − 1/D ]
/// σxy =  (2P/πt) [ (R − y)² x / r1⁴ − (R + y)² x / r2⁴ ]
/// ```
///
/// At the centre $(\sigma_{xx}, \sigma_{yy}, \sigma_{xy}) = (1, -3, 0)\,\sigma_0$. Across the
/// loaded diameter ($x = 0$) the horizontal stress is the uniform tension
/// $\sigma_{xx} = \sigma_0$ that splits the disc in the Brazilian test, while
/// $\sigma_{yy} = -\tfrac{2P}{\pi t}\big(\tfrac{2}{D - 2y} + \tfrac{2}{D + 2y} - \tfrac1D\big)$.
/// On $y = 0$: $\sigma_{xx}/\sigma_0 = \big(\tfrac{D^2 - 4x^2}{D^2 + 4x^2}\big)^2$ and
/// $\sigma_{yy}/\sigma_0 = 1 - \tfrac{4D^4}{(D^2 + 4x^2)^2}$.
///
/// The paper normalises the disc stresses by this $\sigma_0$ ([`brazilian_sigma0`]), with $P$
/// the measured reaction.
///
/// # Domain
///
/// The closed disc $r \le R$ without the two poles, where the stress is infinite. The formulas
/// are rational functions of $x, y$, finite everywhere except at the poles; inside the disc they
/// are evaluated as written. [`StressField::try_stress`] accepts points up to
/// $r = R(1 + \epsilon)$ and rejects points within $\epsilon R$ of a pole, with
/// $\epsilon$ = [`BOUNDARY_TOLERANCE`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct BrazilianPointLoad {
    diameter: f64,
    load: f64,
    thickness: f64,
}

impl BrazilianPointLoad {
    /// A disc of diameter `diameter` ($D$, mm) and thickness `thickness` ($t$, mm) under two
    /// compressive point forces of magnitude `load` ($P$, N).
    ///
    /// # Errors
    /// [`AnalyticError::NonPositive`] or [`AnalyticError::NonFinite`] when a parameter is not a
    /// positive finite number.
    pub fn try_new(diameter: f64, load: f64, thickness: f64) -> Result<Self, AnalyticError> {
        Ok(BrazilianPointLoad {
            diameter: check_positive("diameter", diameter)?,
            load: check_positive("load", load)?,
            thickness: check_positive("thickness", thickness)?,
        })
    }

    /// The diameter $D$ (mm).
    #[must_use]
    pub fn diameter(&self) -> f64 {
        self.diameter
    }

    /// The radius $R = D/2$ (mm).
    #[must_use]
    pub fn radius(&self) -> f64 {
        0.5 * self.diameter
    }

    /// The magnitude $P$ of each point force (N).
    #[must_use]
    pub fn load(&self) -> f64 {
        self.load
    }

    /// The thickness $t$ (mm).
    #[must_use]
    pub fn thickness(&self) -> f64 {
        self.thickness
    }

    /// The reference stress $\sigma_0 = 2P/(\pi D t)$ (MPa), the tension at the centre.
    #[must_use]
    pub fn sigma0(&self) -> f64 {
        brazilian_sigma0(self.load, self.diameter, self.thickness)
    }
}

impl StressField for BrazilianPointLoad {
    /// The Hertz–Timoshenko formulas; finite everywhere except at the poles $(0, \pm R)$.
    /// Meaningful in the disc $r \le R$.
    fn stress(&self, x: f64, y: f64) -> Stress {
        let r = self.radius();
        let (a, b) = (r - y, r + y);
        let x2 = x * x;
        let r1_4 = (x2 + a * a).powi(2);
        let r2_4 = (x2 + b * b).powi(2);
        let k = 2.0 * self.load / (PI * self.thickness);
        let inv_d = 1.0 / self.diameter;
        Stress::new(
            -k * (a * x2 / r1_4 + b * x2 / r2_4 - inv_d),
            -k * (a * a * a / r1_4 + b * b * b / r2_4 - inv_d),
            k * (a * a * x / r1_4 - b * b * x / r2_4),
        )
    }

    /// Fails for a non-finite coordinate, a point outside the disc or a point at a pole.
    fn try_stress(&self, x: f64, y: f64) -> Result<Stress, AnalyticError> {
        check_point(x, y)?;
        let r = self.radius();
        if x.hypot(y) > r * (1.0 + BOUNDARY_TOLERANCE) {
            return Err(AnalyticError::OutsideDomain {
                x,
                y,
                why: "outside the disc",
            });
        }
        if x.hypot(r - y.abs()) <= BOUNDARY_TOLERANCE * r {
            return Err(AnalyticError::OutsideDomain {
                x,
                y,
                why: "at a point load",
            });
        }
        Ok(self.stress(x, y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disc() -> BrazilianPointLoad {
        BrazilianPointLoad::try_new(300.0, 1000.0, 1.0).unwrap()
    }

    #[test]
    fn centre_is_one_minus_three_zero() {
        let d = disc();
        let s0 = d.sigma0();
        let c = d.stress(0.0, 0.0);
        assert!((c.xx - s0).abs() < 1e-12 * s0, "{c:?}");
        assert!((c.yy + 3.0 * s0).abs() < 1e-12 * s0, "{c:?}");
        assert!(c.xy.abs() < 1e-12 * s0, "{c:?}");
    }

    #[test]
    fn loaded_diameter_closed_forms() {
        let d = disc();
        let (s0, dd) = (d.sigma0(), d.diameter());
        let k = 2.0 * d.load() / PI;
        for i in -19..20 {
            let y = 7.5 * f64::from(i);
            let t = d.stress(0.0, y);
            assert!((t.xx - s0).abs() < 1e-13 * s0, "{y} {t:?}");
            let syy = -k * (2.0 / (dd - 2.0 * y) + 2.0 / (dd + 2.0 * y) - 1.0 / dd);
            assert!((t.yy - syy).abs() < 1e-13 * syy.abs(), "{y} {t:?}");
            assert_eq!(t.xy, 0.0);
        }
        // The value quoted for y = 75 mm: sigma_yy = -13/3 sigma0.
        let t = d.stress(0.0, 75.0);
        assert!((t.yy / s0 + 13.0 / 3.0).abs() < 1e-13);
    }

    #[test]
    fn horizontal_diameter_closed_forms() {
        let d = disc();
        let (s0, dd) = (d.sigma0(), d.diameter());
        for i in -20..=20 {
            let x = 7.5 * f64::from(i);
            let t = d.stress(x, 0.0);
            let u = dd * dd + 4.0 * x * x;
            let sxx = ((dd * dd - 4.0 * x * x) / u).powi(2);
            let syy = 1.0 - 4.0 * dd.powi(4) / (u * u);
            assert!((t.xx / s0 - sxx).abs() < 1e-13, "{x} {t:?}");
            assert!((t.yy / s0 - syy).abs() < 1e-13, "{x} {t:?}");
            assert!(t.xy.abs() < 1e-13 * s0);
        }
    }

    #[test]
    fn domain_checks() {
        let d = disc();
        assert!(matches!(
            d.try_stress(0.0, 150.0),
            Err(AnalyticError::OutsideDomain {
                why: "at a point load",
                ..
            })
        ));
        assert!(d.try_stress(0.0, -150.0).is_err());
        assert!(matches!(
            d.try_stress(150.0, 1.0),
            Err(AnalyticError::OutsideDomain {
                why: "outside the disc",
                ..
            })
        ));
        assert!(d.try_stress(f64::NAN, 0.0).is_err());
        assert!(d.try_stress(150.0, 0.0).is_ok());
        assert!(d.try_stress(0.0, 149.999).is_ok());
        assert!(d.try_stress(150.0 * (1.0 + 1e-12), 0.0).is_ok());
    }

    #[test]
    fn constructor_rejects_bad_values() {
        let bad = [0.0, -1.0, f64::NAN, f64::INFINITY];
        for v in bad {
            assert!(BrazilianPointLoad::try_new(v, 1.0, 1.0).is_err());
            assert!(BrazilianPointLoad::try_new(1.0, v, 1.0).is_err());
            assert!(BrazilianPointLoad::try_new(1.0, 1.0, v).is_err());
        }
        assert!(matches!(
            BrazilianPointLoad::try_new(300.0, -5.0, 1.0),
            Err(AnalyticError::NonPositive { name: "load", value }) if value == -5.0
        ));
        assert!(matches!(
            BrazilianPointLoad::try_new(300.0, 5.0, f64::NAN),
            Err(AnalyticError::NonFinite {
                name: "thickness",
                ..
            })
        ));
        let d = disc();
        assert_eq!(
            (d.diameter(), d.radius(), d.load(), d.thickness()),
            (300.0, 150.0, 1000.0, 1.0)
        );
    }
}
