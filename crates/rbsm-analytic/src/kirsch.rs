//! Kirsch's solution: a traction-free circular hole in an infinite plate under remote tension.

use crate::{
    AnalyticError, BOUNDARY_TOLERANCE, Stress, StressField, check_finite, check_point,
    check_positive,
};

/// Direction of the remote stress of a [`Kirsch`] plate.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum KirschLoad {
    /// Remote uniaxial stress $\sigma_{xx} = S$.
    UniaxialX,
    /// Remote uniaxial stress $\sigma_{yy} = S$.
    UniaxialY,
    /// Remote equal biaxial stress $\sigma_{xx} = \sigma_{yy} = S$.
    EqualBiaxial,
}

/// An infinite plate with a traction-free circular hole of radius $a$ centred at the origin,
/// under a remote stress of magnitude $S$ (Kirsch, 1898; Timoshenko & Goodier, *Theory of
/// Elasticity*, the article on the effect of circular holes on stress distributions).
///
/// # The solution
///
/// Use polar coordinates $(r, \theta)$ with $\theta$ measured counter-clockwise from $+x$. A
/// remote uniaxial stress $\sigma_{xx} = S$ is, on a large circle, the sum of an isotropic part
/// $S/2$ and a part $\tfrac S2\cos2\theta$ (normal) and $-\tfrac S2\sin2\theta$ (shear). Kirsch
/// solved each part with an Airy stress function: $A\ln r + Br^2$ for the isotropic part (the
/// Lamé thick-cylinder form) and $(Cr^2 + D + E r^{-2})\cos2\theta$ for the other, fixing the
/// constants so that the field tends to the remote one as $r\to\infty$ and the hole edge is
/// free of traction. The result is
///
/// ```text
/// σrr = S/2 (1 − a²/r²) + S/2 (1 − 4a²/r² + 3a⁴/r⁴) cos 2θ
/// σθθ = S/2 (1 + a²/r²) − S/2 (1 + 3a⁴/r⁴) cos 2θ
/// σrθ = −S/2 (1 + 2a²/r² − 3a⁴/r⁴) sin 2θ
/// ```
///
/// which, turned into Cartesian components, reads
///
/// ```text
/// σxx / S = 1 − a²/r² (3/2 cos 2θ + cos 4θ) + 3/2 a⁴/r⁴ cos 4θ
/// σyy / S =   − a²/r² (1/2 cos 2θ − cos 4θ) − 3/2 a⁴/r⁴ cos 4θ
/// σxy / S =   − a²/r² (1/2 sin 2θ + sin 4θ) + 3/2 a⁴/r⁴ sin 4θ
/// ```
///
/// These are the formulas evaluated by [`StressField::stress`] (with $\cos2\theta$,
/// $\sin2\theta$ obtained from $x, y$ without trigonometric calls). On the hole edge the hoop
/// stress is $\sigma_{\theta\theta} = S(1 - 2\cos2\theta)$: $3S$ at $(0, \pm a)$, across the
/// load, and $-S$ at $(\pm a, 0)$, in line with it. On the section $x = 0$,
/// $\sigma_{xx} = S(1 + \tfrac{a^2}{2y^2} + \tfrac{3a^4}{2y^4})$ and
/// $\sigma_{yy} = \tfrac32 S(\tfrac{a^2}{y^2} - \tfrac{a^4}{y^4})$. The perturbation of the
/// remote field decays like $a^2/r^2$.
///
/// A remote $\sigma_{yy} = S$ ([`KirschLoad::UniaxialY`]) is the same problem turned by 90°;
/// it is evaluated by reflecting the $x$ solution in the line $y = x$ (which swaps the roles of
/// $x$ and $y$ and of $\sigma_{xx}$ and $\sigma_{yy}$). Equal biaxial tension
/// ([`KirschLoad::EqualBiaxial`]) is the sum of the two, Lamé's solution
/// $\sigma_{rr} = S(1 - a^2/r^2)$, $\sigma_{\theta\theta} = S(1 + a^2/r^2)$,
/// $\sigma_{r\theta} = 0$, with a hoop stress of $2S$ all round the hole.
///
/// The stress does not depend on the elastic constants, so it holds in plane stress and in plane
/// strain. In the paper the plate is a 300 mm square with a hole of 10 mm diameter; at its edges
/// ($r \ge 30a$) the hole perturbs the stress by about $0.1\,\%$, so the finite plate is
/// well represented by the infinite one and its normalisation $\sigma_0 = R/(Wt)$ is $S$.
///
/// # Domain
///
/// The plate outside the hole, $r \ge a$; [`StressField::try_stress`] accepts points down to
/// $r = a(1 - \epsilon)$ with $\epsilon$ = [`BOUNDARY_TOLERANCE`]. Inside the hole [`StressField::stress`]
/// evaluates the same formulas, which have no physical meaning there and are infinite at the
/// centre; [`Kirsch::stress_clamped`] instead moves such points radially onto the hole edge.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Kirsch {
    radius: f64,
    remote: f64,
    load: KirschLoad,
}

impl Kirsch {
    /// A hole of radius `radius` ($a$, mm) under the remote stress `remote` ($S$, MPa; any sign)
    /// applied as `load`.
    ///
    /// # Errors
    /// [`AnalyticError::NonPositive`] or [`AnalyticError::NonFinite`] for a bad radius,
    /// [`AnalyticError::NonFinite`] for a non-finite remote stress.
    pub fn try_new(radius: f64, remote: f64, load: KirschLoad) -> Result<Self, AnalyticError> {
        Ok(Kirsch {
            radius: check_positive("radius", radius)?,
            remote: check_finite("remote", remote)?,
            load,
        })
    }

    /// The hole radius $a$ (mm).
    #[must_use]
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The remote stress $S$ (MPa), which is also the paper's $\sigma_0$ for this sample.
    #[must_use]
    pub fn remote(&self) -> f64 {
        self.remote
    }

    /// The loading.
    #[must_use]
    pub fn load(&self) -> KirschLoad {
        self.load
    }

    /// The remote (far-field) stress.
    #[must_use]
    pub fn remote_stress(&self) -> Stress {
        let s = self.remote;
        match self.load {
            KirschLoad::UniaxialX => Stress::new(s, 0.0, 0.0),
            KirschLoad::UniaxialY => Stress::new(0.0, s, 0.0),
            KirschLoad::EqualBiaxial => Stress::new(s, s, 0.0),
        }
    }

    /// The polar components $(\sigma_{rr}, \sigma_{\theta\theta}, \sigma_{r\theta})$ at radius
    /// `r` and angle `theta` (from $+x$, counter-clockwise), from Kirsch's polar formulas.
    ///
    /// For [`KirschLoad::UniaxialY`] $\theta$ is replaced by $\theta - \pi/2$ in the
    /// $x$ formulas. The frame is $\mathbf e_r = (\cos\theta, \sin\theta)$,
    /// $\mathbf e_\theta = (-\sin\theta, \cos\theta)$, as in [`Stress::from_polar`].
    #[must_use]
    pub fn polar_stress(&self, r: f64, theta: f64) -> (f64, f64, f64) {
        let s = self.remote;
        let q = (self.radius / r).powi(2);
        let q2 = q * q;
        let axisymmetric = (0.5 * s * (1.0 - q), 0.5 * s * (1.0 + q));
        let (sin2, cos2) = match self.load {
            KirschLoad::UniaxialX => (2.0 * theta).sin_cos(),
            KirschLoad::UniaxialY => {
                let (sn, cs) = (2.0 * theta).sin_cos();
                (-sn, -cs)
            }
            KirschLoad::EqualBiaxial => {
                return (2.0 * axisymmetric.0, 2.0 * axisymmetric.1, 0.0);
            }
        };
        (
            axisymmetric.0 + 0.5 * s * (1.0 - 4.0 * q + 3.0 * q2) * cos2,
            axisymmetric.1 - 0.5 * s * (1.0 + 3.0 * q2) * cos2,
            -0.5 * s * (1.0 + 2.0 * q - 3.0 * q2) * sin2,
        )
    }

    /// Like [`StressField::stress`], but a point inside the hole is first moved radially onto
    /// the hole edge, so the result is the edge stress at the same polar angle (the centre is
    /// mapped to $(a, 0)$). Useful for comparing with a discretised hole whose sample points can
    /// fall slightly inside the circle.
    #[must_use]
    pub fn stress_clamped(&self, x: f64, y: f64) -> Stress {
        let r = x.hypot(y);
        if r >= self.radius {
            self.stress(x, y)
        } else if r > 0.0 {
            let k = self.radius / r;
            self.stress(x * k, y * k)
        } else {
            self.stress(self.radius, 0.0)
        }
    }

    /// The field for a remote $\sigma_{xx} = S$ in Cartesian form.
    fn uniaxial_x_stress(&self, x: f64, y: f64) -> Stress {
        let r2 = x * x + y * y;
        let c2 = (x * x - y * y) / r2;
        let s2 = 2.0 * x * y / r2;
        let c4 = c2 * c2 - s2 * s2;
        let s4 = 2.0 * s2 * c2;
        let q = self.radius * self.radius / r2;
        let q2 = q * q;
        Stress::new(
            1.0 - q * (1.5 * c2 + c4) + 1.5 * q2 * c4,
            -q * (0.5 * c2 - c4) - 1.5 * q2 * c4,
            -q * (0.5 * s2 + s4) + 1.5 * q2 * s4,
        )
        .scaled(self.remote)
    }
}

impl StressField for Kirsch {
    /// Kirsch's Cartesian formulas; finite for every point except the centre of the hole.
    /// Meaningful for $r \ge a$.
    fn stress(&self, x: f64, y: f64) -> Stress {
        match self.load {
            KirschLoad::UniaxialX => self.uniaxial_x_stress(x, y),
            KirschLoad::UniaxialY => {
                let t = self.uniaxial_x_stress(y, x);
                Stress::new(t.yy, t.xx, t.xy)
            }
            KirschLoad::EqualBiaxial => {
                let r2 = x * x + y * y;
                let q = self.radius * self.radius / r2;
                let c2 = (x * x - y * y) / r2;
                let s2 = 2.0 * x * y / r2;
                Stress::new(1.0 - q * c2, 1.0 + q * c2, -q * s2).scaled(self.remote)
            }
        }
    }

    /// Fails for a non-finite coordinate or a point inside the hole.
    fn try_stress(&self, x: f64, y: f64) -> Result<Stress, AnalyticError> {
        check_point(x, y)?;
        if x.hypot(y) < self.radius * (1.0 - BOUNDARY_TOLERANCE) {
            return Err(AnalyticError::OutsideDomain {
                x,
                y,
                why: "inside the hole",
            });
        }
        Ok(self.stress(x, y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    const LOADS: [KirschLoad; 3] = [
        KirschLoad::UniaxialX,
        KirschLoad::UniaxialY,
        KirschLoad::EqualBiaxial,
    ];

    #[test]
    fn cartesian_matches_polar() {
        let mut worst: f64 = 0.0;
        for load in LOADS {
            let k = Kirsch::try_new(5.0, 2.0, load).unwrap();
            for i in 0..40 {
                let r = 5.0 * (1.0 + 0.2 * f64::from(i));
                for j in 0..36 {
                    let th = -PI + 2.0 * PI * f64::from(j) / 36.0 + 0.01;
                    let (rr, tt, rt) = k.polar_stress(r, th);
                    let p = Stress::from_polar(rr, tt, rt, th);
                    let c = k.stress(r * th.cos(), r * th.sin());
                    worst = worst.max(p.sub(c).max_abs() / 2.0);
                }
            }
        }
        assert!(worst < 1e-14, "worst {worst:e}");
    }

    #[test]
    fn concentrations_on_the_hole_edge() {
        let a = 5.0;
        let s = 3.0;
        let k = Kirsch::try_new(a, s, KirschLoad::UniaxialX).unwrap();
        for y in [a, -a] {
            let t = k.stress(0.0, y);
            assert!((t.xx - 3.0 * s).abs() < 1e-14, "{t:?}");
            assert!(t.yy.abs() < 1e-14 && t.xy.abs() < 1e-14);
        }
        for x in [a, -a] {
            let t = k.stress(x, 0.0);
            assert!((t.yy + s).abs() < 1e-14, "{t:?}");
            assert!(t.xx.abs() < 1e-14 && t.xy.abs() < 1e-14);
        }
        let k = Kirsch::try_new(a, s, KirschLoad::UniaxialY).unwrap();
        let t = k.stress(a, 0.0);
        assert!((t.yy - 3.0 * s).abs() < 1e-14, "{t:?}");
        let t = k.stress(0.0, -a);
        assert!((t.xx + s).abs() < 1e-14, "{t:?}");
        let k = Kirsch::try_new(a, s, KirschLoad::EqualBiaxial).unwrap();
        for j in 0..24 {
            let th = 2.0 * PI * f64::from(j) / 24.0;
            let (_, tt, _) = k.stress(a * th.cos(), a * th.sin()).to_polar(th);
            assert!((tt - 2.0 * s).abs() < 1e-14, "{th} {tt}");
        }
    }

    #[test]
    fn section_x0_closed_form() {
        let (a, s) = (5.0, 1.0);
        let k = Kirsch::try_new(a, s, KirschLoad::UniaxialX).unwrap();
        for i in 0..50 {
            let y = a * (1.0 + 0.37 * f64::from(i));
            let t = k.stress(0.0, y);
            let q = (a / y).powi(2);
            assert!((t.xx - s * (1.0 + 0.5 * q + 1.5 * q * q)).abs() < 1e-14);
            assert!((t.yy - 1.5 * s * (q - q * q)).abs() < 1e-14);
            assert!(t.xy.abs() < 1e-15);
        }
    }

    #[test]
    fn superposition_of_the_two_uniaxial_loads_is_biaxial() {
        let kx = Kirsch::try_new(2.0, 1.5, KirschLoad::UniaxialX).unwrap();
        let ky = Kirsch::try_new(2.0, 1.5, KirschLoad::UniaxialY).unwrap();
        let kb = Kirsch::try_new(2.0, 1.5, KirschLoad::EqualBiaxial).unwrap();
        for (x, y) in [(2.0, 0.3), (-3.0, 4.0), (0.5, -7.0), (10.0, 10.0)] {
            let d = kx.stress(x, y).add(ky.stress(x, y)).sub(kb.stress(x, y));
            assert!(d.max_abs() < 1e-14, "{d:?}");
        }
        // Turning the x solution by 90 degrees gives the y solution (polar form).
        for (r, th) in [(2.5, 0.3), (4.0, 2.0), (9.0, -1.0)] {
            let (a, b, c) = ky.polar_stress(r, th);
            let (d, e, f) = kx.polar_stress(r, th - FRAC_PI_2);
            assert!((a - d).abs() < 1e-14 && (b - e).abs() < 1e-14 && (c - f).abs() < 1e-14);
        }
    }

    #[test]
    fn clamped_and_domain() {
        let k = Kirsch::try_new(5.0, 1.0, KirschLoad::UniaxialX).unwrap();
        assert_eq!(k.stress_clamped(0.0, 2.0), k.stress(0.0, 5.0));
        assert_eq!(k.stress_clamped(0.0, 0.0), k.stress(5.0, 0.0));
        assert_eq!(k.stress_clamped(3.0, 7.0), k.stress(3.0, 7.0));
        assert!(matches!(
            k.try_stress(0.0, 4.9),
            Err(AnalyticError::OutsideDomain { x, y, .. }) if x == 0.0 && y == 4.9
        ));
        assert!(k.try_stress(0.0, 0.0).is_err());
        assert!(k.try_stress(0.0, 5.0 * (1.0 - 1e-12)).is_ok());
        assert!(k.try_stress(f64::NAN, 6.0).is_err());
        assert!(k.try_stress(6.0, f64::INFINITY).is_err());
        assert_eq!(k.remote_stress(), Stress::new(1.0, 0.0, 0.0));
        assert_eq!(k.radius(), 5.0);
        assert_eq!(k.remote(), 1.0);
        assert_eq!(k.load(), KirschLoad::UniaxialX);
    }

    #[test]
    fn constructor_rejects_bad_values() {
        for a in [0.0, -1.0] {
            assert!(matches!(
                Kirsch::try_new(a, 1.0, KirschLoad::UniaxialX),
                Err(AnalyticError::NonPositive { name: "radius", .. })
            ));
        }
        assert!(matches!(
            Kirsch::try_new(f64::NAN, 1.0, KirschLoad::UniaxialX),
            Err(AnalyticError::NonFinite { name: "radius", .. })
        ));
        assert!(matches!(
            Kirsch::try_new(1.0, f64::NAN, KirschLoad::EqualBiaxial),
            Err(AnalyticError::NonFinite { name: "remote", .. })
        ));
        assert!(Kirsch::try_new(1.0, -2.0, KirschLoad::UniaxialY).is_ok());
    }
}
