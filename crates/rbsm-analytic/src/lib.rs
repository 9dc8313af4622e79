//! Closed-form plane-elasticity reference stress fields.
//!
//! This crate provides the analytical stress fields against which the rigid-body-spring models
//! (RBSM and FE-RBSM) of the project are compared, following the three test samples of the paper
//! (Safarnejad & Shahbeyk, 2016):
//!
//! * [`Uniform`] — homogeneous stress states (uniaxial tension, equal biaxial tension, the
//!   paper's "pure shear" $\sigma_{xx} = -\sigma_{yy}$) for the square sample;
//! * [`Kirsch`] — an infinite plate with a traction-free circular hole under remote uniaxial
//!   or equal biaxial tension (Kirsch, 1898);
//! * [`Lame`] — a thick-walled ring under inner and outer pressures (Lamé);
//! * [`BrazilianPointLoad`] — a disc compressed by two equal and opposite point forces on a
//!   diameter (the Hertz / Flamant construction, as given by Timoshenko & Goodier, *Theory of
//!   Elasticity*);
//! * [`Hondros`] — the same disc loaded by a uniform radial pressure on two opposite arcs
//!   (Hondros, 1959), evaluated by its Fourier series, by closed forms on the two symmetry
//!   diameters, or by quadrature of Flamant point-force fields over the loaded arcs.
//!
//! All fields are two-dimensional (plane stress or plane strain alike: none of these stress
//! fields depends on the elastic constants, because each problem is simply connected or its hole is
//! traction-free with a self-equilibrated load).
//!
//! # Units and conventions
//!
//! * Units are **N, mm and MPa** (N/mm²) throughout: coordinates and lengths in mm, forces in N,
//!   stresses and pressures in MPa, thicknesses in mm.
//! * The origin is at the centre of every sample: the centre of the hole for [`Kirsch`] and the
//!   centre of the disc for [`BrazilianPointLoad`] and [`Hondros`]. The discs are loaded along
//!   the $y$ axis.
//! * Tension is positive. A [`Stress`] holds the Cartesian components
//!   $(\sigma_{xx}, \sigma_{yy}, \sigma_{xy})$.
//!
//! # Normalisation
//!
//! The paper reports stresses divided by a reference stress $\sigma_0$:
//!
//! * for the square plates (uniform fields and the plate with a hole) $\sigma_0 = R/(W t)$, the
//!   reaction over the loaded cross-section, which is the remote stress: $\sigma_0 = S$;
//! * for the Brazilian disc $\sigma_0 = 2P/(\pi D t)$ with $P$ the resultant of the load on one
//!   side ([`brazilian_sigma0`]); this is the tensile stress at the centre of a disc under
//!   diametral point loads, and the classical "splitting tensile strength" formula.
//!
//! # Domains of validity
//!
//! Each field implements [`StressField`]. [`StressField::try_stress`] checks that the point lies
//! in the solution's domain (outside the hole, inside the disc, away from load points) and
//! returns a typed [`AnalyticError`] otherwise; [`StressField::stress`] skips the check and
//! documents what it returns. Points within a relative distance [`BOUNDARY_TOLERANCE`] outside a
//! boundary are accepted, so that points computed to lie on the boundary are never rejected
//! because of rounding.

//!
//! # Example
//!
//! ```
//! use rbsm_analytic::{BrazilianPointLoad, Hondros, Kirsch, KirschLoad, StressField};
//!
//! // Sample 2: a 10 mm hole under a remote sigma_xx = 1 MPa; 3 S across the load.
//! let plate = Kirsch::try_new(5.0, 1.0, KirschLoad::UniaxialX)?;
//! assert!((plate.stress(0.0, 5.0).xx - 3.0).abs() < 1e-12);
//! assert!(plate.try_stress(0.0, 1.0).is_err()); // inside the hole
//!
//! // Sample 3: a 300 mm disc; the centre of the point-load disc is (1, -3, 0) sigma0.
//! let disc = BrazilianPointLoad::try_new(300.0, 1000.0, 1.0)?;
//! let c = disc.stress(0.0, 0.0).scaled(1.0 / disc.sigma0());
//! assert!((c.xx - 1.0).abs() < 1e-12 && (c.yy + 3.0).abs() < 1e-12);
//!
//! // The same resultant spread over two 5-degree arcs.
//! let arcs = Hondros::from_resultant(300.0, 1000.0, 5f64.to_radians(), 1.0)?;
//! let s = arcs.stress(0.0, 75.0).scaled(1.0 / arcs.sigma0());
//! assert!((s.xx - 0.960).abs() < 1e-3 && (s.yy + 4.282).abs() < 1e-3);
//! # Ok::<(), rbsm_analytic::AnalyticError>(())
//! ```

mod brazilian;
mod error;
mod hondros;
mod kirsch;
mod lame;
mod quadrature;
mod stress;
mod uniform;

pub use brazilian::BrazilianPointLoad;
pub use error::AnalyticError;
pub use hondros::Hondros;
pub use kirsch::{Kirsch, KirschLoad};
pub use lame::Lame;
pub use quadrature::gauss_legendre;
pub use stress::Stress;
pub use uniform::Uniform;

/// Relative tolerance with which points just outside a boundary are still accepted.
///
/// A point at distance $r$ from the centre of a hole of radius $a$ is accepted when
/// $r \ge a(1 - \text{tol})$; a point of a disc of radius $R$ when $r \le R(1 + \text{tol})$.
/// Points of a disc within $\text{tol}\cdot R$ of a concentrated load (or of an end of a loaded
/// arc, where the Hondros stress is singular) are rejected.
pub const BOUNDARY_TOLERANCE: f64 = 1e-9;

/// A two-dimensional stress field given in closed (or numerically exact) form.
///
/// Coordinates are in mm with the origin at the centre of the sample; stresses are in MPa.
pub trait StressField {
    /// The Cartesian stress at $(x, y)$, without checking the domain.
    ///
    /// Implementations document their domain; inside it the result is finite. Outside it the
    /// result is whatever the formula gives there (it has no physical meaning and may be
    /// infinite or NaN), so use [`StressField::try_stress`] when the point may lie outside.
    fn stress(&self, x: f64, y: f64) -> Stress;

    /// The Cartesian stress at $(x, y)$, or an error when the point is outside the domain of
    /// validity of the solution (inside the hole, outside the disc, on a load point) or a
    /// coordinate is not finite.
    fn try_stress(&self, x: f64, y: f64) -> Result<Stress, AnalyticError>;
}

impl<T: StressField + ?Sized> StressField for &T {
    fn stress(&self, x: f64, y: f64) -> Stress {
        (**self).stress(x, y)
    }

    fn try_stress(&self, x: f64, y: f64) -> Result<Stress, AnalyticError> {
        (**self).try_stress(x, y)
    }
}

impl<T: StressField + ?Sized> StressField for Box<T> {
    fn stress(&self, x: f64, y: f64) -> Stress {
        (**self).stress(x, y)
    }

    fn try_stress(&self, x: f64, y: f64) -> Result<Stress, AnalyticError> {
        (**self).try_stress(x, y)
    }
}

/// The Brazilian-test reference stress $\sigma_0 = 2P/(\pi D t)$ in MPa.
///
/// `p_resultant` is the resultant compressive force $P$ (N) applied on each side of the disc,
/// `diameter` is $D$ (mm) and `thickness` is $t$ (mm). For diametral point loads $\sigma_0$ is
/// the uniform tensile stress $\sigma_{xx}$ across the loaded diameter (Timoshenko & Goodier);
/// the paper divides all disc stresses by it, with $P$ the measured reaction. For the square
/// plates the paper's normalisation is simply $\sigma_0 = S$, the remote (applied) stress.
///
/// No validation is done: the formula is returned as is.
#[must_use]
pub fn brazilian_sigma0(p_resultant: f64, diameter: f64, thickness: f64) -> f64 {
    2.0 * p_resultant / (std::f64::consts::PI * diameter * thickness)
}

/// Checks that a coordinate pair is finite.
pub(crate) fn check_point(x: f64, y: f64) -> Result<(), AnalyticError> {
    if !x.is_finite() {
        return Err(AnalyticError::NonFinite {
            name: "x",
            value: x,
        });
    }
    if !y.is_finite() {
        return Err(AnalyticError::NonFinite {
            name: "y",
            value: y,
        });
    }
    Ok(())
}

/// Checks that a parameter is finite and strictly positive.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<f64, AnalyticError> {
    if !value.is_finite() {
        return Err(AnalyticError::NonFinite { name, value });
    }
    if value <= 0.0 {
        return Err(AnalyticError::NonPositive { name, value });
    }
    Ok(value)
}

/// Checks that a parameter is finite.
pub(crate) fn check_finite(name: &'static str, value: f64) -> Result<f64, AnalyticError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(AnalyticError::NonFinite { name, value })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sigma0_formula() {
        let s0 = brazilian_sigma0(1000.0, 300.0, 1.0);
        assert!((s0 - 2000.0 / (std::f64::consts::PI * 300.0)).abs() < 1e-15);
    }

    #[test]
    fn parameter_checks() {
        assert!(matches!(
            check_positive("d", 0.0),
            Err(AnalyticError::NonPositive { name: "d", value }) if value == 0.0
        ));
        assert!(matches!(
            check_positive("d", -1.0),
            Err(AnalyticError::NonPositive { .. })
        ));
        assert!(matches!(
            check_positive("d", f64::NAN),
            Err(AnalyticError::NonFinite { .. })
        ));
        assert!(matches!(
            check_positive("d", f64::INFINITY),
            Err(AnalyticError::NonFinite { .. })
        ));
        assert_eq!(check_positive("d", 2.0), Ok(2.0));
        assert!(check_finite("s", -3.0).is_ok());
        assert!(check_finite("s", f64::NEG_INFINITY).is_err());
        assert!(check_point(0.0, f64::NAN).is_err());
        assert!(check_point(f64::INFINITY, 0.0).is_err());
        assert!(check_point(1.0, 2.0).is_ok());
    }

    #[test]
    fn trait_objects_and_references_work() {
        let u = Uniform::uniaxial_x(2.0);
        let b: Box<dyn StressField> = Box::new(u);
        assert_eq!(b.stress(1.0, 1.0), u.sigma);
        let r = &u;
        assert_eq!(
            <&Uniform as StressField>::try_stress(&r, 0.0, 0.0),
            Ok(u.sigma)
        );
        assert_eq!(<&Uniform as StressField>::stress(&r, 5.0, 0.0), u.sigma);
    }
}
