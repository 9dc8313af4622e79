//! Hondros' solution: a disc under uniform radial pressure on two opposite arcs.

use crate::quadrature::gauss_legendre;
use crate::{
    AnalyticError, BOUNDARY_TOLERANCE, Stress, StressField, brazilian_sigma0, check_point,
    check_positive,
};
use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::OnceLock;

/// Gauss–Legendre nodes per panel used by [`StressField::stress`] in the quadrature region.
const DEFAULT_NODES: usize = 16;

/// Radius ratio up to which [`StressField::stress`] uses the Fourier series.
const SERIES_LIMIT: f64 = 0.9;

/// A panel is split while its arc length exceeds this multiple of its distance to the point.
const PANEL_RATIO: f64 = 1.0;

/// Deepest panel subdivision (a panel of $2^{-60}$ of the arc is far below rounding).
const MAX_DEPTH: u32 = 60;

/// Points closer than this fraction of $R$ to the rim are evaluated as rim points.
const RIM_SNAP: f64 = 1e-14;

/// A disc of diameter $D$ and thickness $t$ loaded by a uniform radial pressure $p$ on two
/// opposite arcs of half-angle $\alpha$ centred on the poles $(0, \pm R)$ of the $y$ diameter
/// (Hondros, *Aust. J. Appl. Sci.* 10 (1959) 243–268), the usual model of a Brazilian test with
/// a distributed contact.
///
/// The load on each arc has the resultant $P = 2pRt\sin\alpha = pDt\sin\alpha$ along $y$
/// (Hondros writes its small-angle form $P \approx p\alpha D t$); [`Hondros::from_resultant`]
/// builds the disc from $P$. As $\alpha\to 0$ at fixed $P$ the field tends to the point-load
/// solution [`crate::BrazilianPointLoad`], and the same normalisation
/// $\sigma_0 = 2P/(\pi D t)$ is used ([`Hondros::sigma0`]).
///
/// Polar coordinates here are $(r, \vartheta)$ with $\vartheta$ measured **from the loaded
/// ($+y$) diameter** towards $+x$, so that $(x, y) = r(\sin\vartheta, \cos\vartheta)$, with unit
/// vectors $\mathbf e_r = (\sin\vartheta, \cos\vartheta)$ and
/// $\mathbf e_\vartheta = (\cos\vartheta, -\sin\vartheta)$; $\rho = r/R$. The arcs are
/// $|\vartheta| < \alpha$ and $|\vartheta - \pi| < \alpha$.
///
/// # Fourier series ([`Hondros::stress_series`])
///
/// The rim pressure $p(\vartheta)$, equal to $p$ on the arcs and to $0$ elsewhere, is an even
/// function of $\vartheta$ of period $\pi$, with the Fourier expansion
/// $p(\vartheta) = \tfrac{2p\alpha}{\pi} + \tfrac{2p}{\pi}\sum_{m\ge1}\tfrac{\sin2m\alpha}{m}\cos2m\vartheta$.
/// The mean part is an isotropic compression $-2p\alpha/\pi$; each harmonic is carried by the two
/// regular Michell stress functions $\rho^{2m}\cos2m\vartheta$ and $\rho^{2m+2}\cos2m\vartheta$,
/// combined so that the rim shear vanishes and the rim normal stress is the harmonic of the load.
/// The sum is
///
/// ```text
/// σrr = −2pα/π − (2p/π) Σ [1 − (1 − 1/m) ρ²] ρ^(2m−2) sin 2mα cos 2mϑ
/// σϑϑ = −2pα/π + (2p/π) Σ [1 − (1 + 1/m) ρ²] ρ^(2m−2) sin 2mα cos 2mϑ
/// σrϑ =          (2p/π) Σ (1 − ρ²) ρ^(2m−2) sin 2mα sin 2mϑ          (m = 1, 2, …)
/// ```
///
/// The terms decay like $\rho^{2m-2}$, so the series converges geometrically inside the disc but
/// only conditionally on the rim: [`Hondros::series_terms`] chooses the number of terms.
///
/// # Closed forms on the symmetry diameters ([`Hondros::stress_on_diameters`])
///
/// On the two diameters the series can be summed ($\sum_m z^m/m = -\ln(1 - z)$), giving
/// Hondros' closed forms. On the horizontal diameter $y = 0$, with $\rho = |x|/R$,
///
/// ```text
/// σxx =  (2p/π) [ (1 − ρ²) sin 2α / (1 + 2ρ² cos 2α + ρ⁴) − atan( (1 − ρ²)/(1 + ρ²) · tan α ) ]
/// σyy = −(2p/π) [ (1 − ρ²) sin 2α / (1 + 2ρ² cos 2α + ρ⁴) + atan( (1 − ρ²)/(1 + ρ²) · tan α ) ]
/// ```
///
/// and on the loaded diameter $x = 0$, with $\rho = |y|/R$, the same with
/// $+2\rho^2\cos2\alpha$ replaced by $-2\rho^2\cos2\alpha$ and $(1-\rho^2)/(1+\rho^2)$ by
/// $(1+\rho^2)/(1-\rho^2)$. By symmetry $\sigma_{xy} = 0$ on both. At the centre
/// $\sigma_{xx} = \sigma_0(\sin2\alpha - \alpha)/\sin\alpha$ and
/// $\sigma_{yy} = -\sigma_0(\sin2\alpha + \alpha)/\sin\alpha$ ([`Hondros::centre_stress`]),
/// which tend to $(1, -3)\,\sigma_0$ as $\alpha\to0$.
///
/// # Superposition of point forces ([`Hondros::stress_quadrature`])
///
/// The pressure is a continuum of radial forces $\mathrm dF = pRt\,\mathrm d\psi$ pointing to the
/// centre from the rim points $\mathbf b(\psi) = R(\sin\psi, \cos\psi)$. Each force, paired with the
/// opposite one, is a diametral point-load problem; equivalently (Flamant's half-plane solution
/// plus half of the uniform tension of the Brazilian point-load solution, split between the two forces) each
/// force contributes
///
/// ```text
/// dσ = −(2 dF / π t) (cos φ / ϱ) e_ϱ ⊗ e_ϱ  +  dF / (π D t) I
/// ```
///
/// where $\varrho$ is the distance from $\mathbf b$, $\mathbf e_\varrho$ the unit vector from
/// $\mathbf b$ to the point and $\phi$ its angle with the force. (For any balanced set of radial
/// rim forces this leaves the rim free of traction: one force gives the rim traction
/// $\mathrm dF/(\pi D t)$ times the outward normal at its own point of application, the same at
/// every rim point, and these cancel between opposite forces.) The isotropic terms add up
/// exactly to $+2p\alpha/\pi$; the Flamant terms are integrated over the two arcs with composite
/// Gauss–Legendre quadrature. The integrand has poles at a complex distance of about
/// $(1 - \rho)$ from the real $\psi$ axis, so the panels are refined towards the point until each
/// panel is no longer than its distance to the point, which keeps the quadrature at rounding
/// level even very close to the rim. The geometry is evaluated in the polar frame of the point,
/// with the half-angle form $R - r\cos(\psi - \vartheta) = (R - r) + 2r\sin^2\tfrac{\psi-\vartheta}2$
/// to avoid cancellation near the rim.
///
/// On the rim itself every point force but the one at the point gives a bounded stress, and the
/// limit from inside picks up an extra $-p\,\mathbf I$ on the loaded arcs. The stress on the rim
/// is then exactly $-p\,\mathbf I$ on the arcs and zero elsewhere (the hoop stress vanishes too,
/// as for the point-load disc).
///
/// # Which method [`StressField::stress`] uses
///
/// * exactly on a diameter ($x = 0$ or $y = 0$): the closed forms, exact and cheap at any $\rho$;
/// * elsewhere for $\rho \le 0.9$: the series, with enough terms for a truncation below
///   $10^{-16}\sigma_0$ (about 200 terms at $\rho = 0.9$);
/// * for $0.9 < \rho$: the adaptive quadrature with 16 nodes per panel (the series would need
///   thousands of terms and loses accuracy as $\rho\to1$).
///
/// All three agree to about $10^{-13}\sigma_0$ where they overlap.
///
/// # Domain
///
/// The closed disc $r \le R$ except the four ends of the arcs, $(\pm R\sin\alpha, \pm R\cos\alpha)$,
/// where the hoop stress has a logarithmic singularity. [`StressField::try_stress`] accepts points
/// up to $r = R(1 + \epsilon)$ and rejects points within $\epsilon R$ of an arc end,
/// $\epsilon$ = [`BOUNDARY_TOLERANCE`]. [`StressField::stress`] evaluates points outside the disc
/// at the rim point on the same radius, and points within $10^{-14}R$ of the rim as rim points.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Hondros {
    diameter: f64,
    pressure: f64,
    alpha: f64,
    thickness: f64,
}

impl Hondros {
    /// A disc of diameter `diameter` ($D$, mm) and thickness `thickness` ($t$, mm) under the
    /// radial pressure `pressure` ($p$, MPa, compressive) on two arcs of half-angle `half_angle`
    /// ($\alpha$, rad, $0 < \alpha < \pi/2$).
    ///
    /// # Errors
    /// [`AnalyticError::NonPositive`] or [`AnalyticError::NonFinite`] when the diameter, the
    /// pressure or the thickness is not a positive finite number;
    /// [`AnalyticError::NonFinite`] or [`AnalyticError::HalfAngleOutOfRange`] for a bad
    /// half-angle.
    pub fn try_new(
        diameter: f64,
        pressure: f64,
        half_angle: f64,
        thickness: f64,
    ) -> Result<Self, AnalyticError> {
        let diameter = check_positive("diameter", diameter)?;
        let pressure = check_positive("pressure", pressure)?;
        let alpha = check_half_angle(half_angle)?;
        let thickness = check_positive("thickness", thickness)?;
        Ok(Hondros {
            diameter,
            pressure,
            alpha,
            thickness,
        })
    }

    /// The disc with the resultant force `resultant` ($P$, N) on each arc: the pressure is
    /// $p = P/(D t \sin\alpha)$.
    ///
    /// # Errors
    /// As [`Hondros::try_new`], with the resultant checked in place of the pressure.
    pub fn from_resultant(
        diameter: f64,
        resultant: f64,
        half_angle: f64,
        thickness: f64,
    ) -> Result<Self, AnalyticError> {
        let diameter = check_positive("diameter", diameter)?;
        let resultant = check_positive("resultant", resultant)?;
        let alpha = check_half_angle(half_angle)?;
        let thickness = check_positive("thickness", thickness)?;
        let pressure = resultant / (diameter * thickness * alpha.sin());
        Hondros::try_new(diameter, pressure, alpha, thickness)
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

    /// The pressure $p$ on the arcs (MPa).
    #[must_use]
    pub fn pressure(&self) -> f64 {
        self.pressure
    }

    /// The half-angle $\alpha$ of each arc (rad).
    #[must_use]
    pub fn half_angle(&self) -> f64 {
        self.alpha
    }

    /// The thickness $t$ (mm).
    #[must_use]
    pub fn thickness(&self) -> f64 {
        self.thickness
    }

    /// The resultant of the pressure on one arc, $P = pDt\sin\alpha$ (N).
    #[must_use]
    pub fn resultant(&self) -> f64 {
        self.pressure * self.diameter * self.thickness * self.alpha.sin()
    }

    /// The reference stress $\sigma_0 = 2P/(\pi D t) = 2p\sin\alpha/\pi$ (MPa), with $P$ the
    /// resultant.
    #[must_use]
    pub fn sigma0(&self) -> f64 {
        brazilian_sigma0(self.resultant(), self.diameter, self.thickness)
    }

    /// The stress at the centre: $\sigma_{xx} = \sigma_0(\sin2\alpha - \alpha)/\sin\alpha$,
    /// $\sigma_{yy} = -\sigma_0(\sin2\alpha + \alpha)/\sin\alpha$, $\sigma_{xy} = 0$.
    #[must_use]
    pub fn centre_stress(&self) -> Stress {
        let a = self.alpha;
        let k = self.sigma0() / a.sin();
        let s2 = (2.0 * a).sin();
        Stress::new(k * (s2 - a), -k * (s2 + a), 0.0)
    }

    /// Number of series terms that brings the truncation error below $10^{-16}\sigma_0$ at the
    /// radius ratio `rho` (the tail is bounded by $\tfrac{2p}{\pi}\rho^{2M}/(1 - \rho^2)$).
    /// Capped at $10^6$ (reached only very close to the rim, where the series should not be
    /// used).
    #[must_use]
    pub fn series_terms(&self, rho: f64) -> usize {
        const CAP: usize = 1_000_000;
        let rho = rho.abs();
        if rho < 1e-300 {
            return 1;
        }
        if !rho.is_finite() || rho >= 1.0 {
            return CAP;
        }
        let target = 1e-16 * (1.0 - rho * rho) * self.alpha.sin();
        let m = (target.ln() / (2.0 * rho.ln())).ceil();
        if m >= CAP as f64 {
            CAP
        } else {
            (m as usize).max(1)
        }
    }

    /// The series in polar form: $(\sigma_{rr}, \sigma_{\vartheta\vartheta}, \sigma_{r\vartheta})$
    /// at radius `r` (mm) and angle `vartheta` from the loaded diameter, summed over
    /// `terms` harmonics. Meaningful for $r < R$ (and at $r = R$ only in the limit of many
    /// terms).
    #[must_use]
    pub fn polar_stress_series(&self, r: f64, vartheta: f64, terms: usize) -> (f64, f64, f64) {
        let rho = r / self.radius();
        let rho2 = rho * rho;
        let k = 2.0 * self.pressure / PI;
        let (mut srr, mut stt, mut srt) = (0.0, 0.0, 0.0);
        let mut power = 1.0; // rho^(2m - 2)
        for m in 1..=terms {
            let mf = m as f64;
            let amp = power * (2.0 * mf * self.alpha).sin();
            let (s, c) = (2.0 * mf * vartheta).sin_cos();
            srr -= (1.0 - (1.0 - 1.0 / mf) * rho2) * amp * c;
            stt += (1.0 - (1.0 + 1.0 / mf) * rho2) * amp * c;
            srt += (1.0 - rho2) * amp * s;
            power *= rho2;
            if power == 0.0 {
                break;
            }
        }
        let mean = -k * self.alpha;
        (mean + k * srr, mean + k * stt, k * srt)
    }

    /// The Cartesian stress at $(x, y)$ from the Fourier series with `terms` harmonics.
    ///
    /// Accurate inside the disc when `terms` is at least [`Hondros::series_terms`] of
    /// $\rho = r/R$; diverges outside the disc.
    #[must_use]
    pub fn stress_series(&self, x: f64, y: f64, terms: usize) -> Stress {
        let r = x.hypot(y);
        let vartheta = x.atan2(y);
        let (srr, stt, srt) = self.polar_stress_series(r, vartheta, terms);
        from_loaded_polar(srr, stt, srt, vartheta)
    }

    /// The closed forms on the symmetry diameters: `Some` stress when $x = 0$ or $y = 0$
    /// exactly, `None` elsewhere. $\rho$ is clamped to 1 (a point beyond the rim gives the rim
    /// value).
    #[must_use]
    pub fn stress_on_diameters(&self, x: f64, y: f64) -> Option<Stress> {
        let (on_vertical, coordinate) = if x == 0.0 {
            (true, y)
        } else if y == 0.0 {
            (false, x)
        } else {
            return None;
        };
        let rho = (coordinate.abs() / self.radius()).min(1.0);
        let rho2 = rho * rho;
        let a = self.alpha;
        let (s2a, c2a) = (2.0 * a).sin_cos();
        let (mixed, ratio) = if on_vertical {
            (-2.0 * rho2 * c2a, (1.0 + rho2) / (1.0 - rho2))
        } else {
            (2.0 * rho2 * c2a, (1.0 - rho2) / (1.0 + rho2))
        };
        let first = (1.0 - rho2) * s2a / (1.0 + mixed + rho2 * rho2);
        let second = (ratio * a.tan()).atan();
        let k = 2.0 * self.pressure / PI;
        Some(Stress::new(
            k * (first - second),
            -k * (first + second),
            0.0,
        ))
    }

    /// The Cartesian stress at $(x, y)$ by composite Gauss–Legendre quadrature of the point-force
    /// fields over the two arcs, with `nodes` nodes per panel (at least 2; 16 gives rounding-level
    /// accuracy) and panels refined adaptively towards the point.
    ///
    /// Works in the whole closed disc, including the rim; a point outside the disc is evaluated
    /// at the rim point on the same radius.
    #[must_use]
    pub fn stress_quadrature(&self, x: f64, y: f64, nodes: usize) -> Stress {
        let nodes = nodes.max(2);
        if nodes == DEFAULT_NODES {
            self.quadrature_with(x, y, default_rule())
        } else {
            let rule = gauss_legendre(nodes);
            self.quadrature_with(x, y, &rule)
        }
    }

    fn quadrature_with(&self, x: f64, y: f64, rule: &(Vec<f64>, Vec<f64>)) -> Stress {
        let big_r = self.radius();
        let r_raw = x.hypot(y);
        let vartheta = x.atan2(y);
        let mut h = big_r - r_raw;
        let mut r = r_raw;
        let on_rim = h <= RIM_SNAP * big_r;
        if on_rim {
            h = 0.0;
            r = big_r;
        }
        let point = PanelPoint { big_r, r, h };
        let mut acc = [0.0; 3];
        for centre in [0.0, PI] {
            // The arc's centre seen from the point's radius, in (-pi, pi].
            let mut w = centre - vartheta;
            if w > PI {
                w -= 2.0 * PI;
            } else if w <= -PI {
                w += 2.0 * PI;
            }
            point.integrate(w - self.alpha, w + self.alpha, 0, rule, &mut acc);
        }
        let k = -2.0 * self.pressure * big_r / PI;
        let iso = 2.0 * self.pressure * self.alpha / PI;
        let mut srr = k * acc[0] + iso;
        let mut stt = k * acc[1] + iso;
        let srt = k * acc[2];
        if on_rim {
            // The limit from inside: the force at the point itself adds -p I on a loaded arc.
            let fold = vartheta.abs().min(PI - vartheta.abs());
            let jump = if fold < self.alpha {
                self.pressure
            } else if fold == self.alpha {
                0.5 * self.pressure
            } else {
                0.0
            };
            srr -= jump;
            stt -= jump;
        }
        from_loaded_polar(srr, stt, srt, vartheta)
    }

    /// Whether the point is within `tol * R` of an end of a loaded arc.
    fn near_arc_end(&self, x: f64, y: f64, tol: f64) -> bool {
        let (s, c) = self.alpha.sin_cos();
        let r = self.radius();
        (x.abs() - r * s).hypot(y.abs() - r * c) <= tol * r
    }
}

/// Checks the half-angle.
fn check_half_angle(alpha: f64) -> Result<f64, AnalyticError> {
    if !alpha.is_finite() {
        return Err(AnalyticError::NonFinite {
            name: "half_angle",
            value: alpha,
        });
    }
    if alpha <= 0.0 || alpha >= FRAC_PI_2 {
        return Err(AnalyticError::HalfAngleOutOfRange { alpha });
    }
    Ok(alpha)
}

/// The cached default Gauss–Legendre rule.
fn default_rule() -> &'static (Vec<f64>, Vec<f64>) {
    static RULE: OnceLock<(Vec<f64>, Vec<f64>)> = OnceLock::new();
    RULE.get_or_init(|| gauss_legendre(DEFAULT_NODES))
}

/// Cartesian components from the polar ones in the frame $\mathbf e_r = (\sin\vartheta,
/// \cos\vartheta)$, $\mathbf e_\vartheta = (\cos\vartheta, -\sin\vartheta)$.
fn from_loaded_polar(srr: f64, stt: f64, srt: f64, vartheta: f64) -> Stress {
    let (s, c) = vartheta.sin_cos();
    let (ss, cc, sc) = (s * s, c * c, s * c);
    Stress::new(
        srr * ss + stt * cc + 2.0 * srt * sc,
        srr * cc + stt * ss - 2.0 * srt * sc,
        (srr - stt) * sc + srt * (cc - ss),
    )
}

/// The evaluation point of the quadrature, in the polar frame of the disc.
///
/// The force points are parametrised by $\Delta = \psi - \vartheta$, their angle from the
/// point's own radius, so that the nodes close to the point are small numbers known to full
/// relative precision (parametrising by $\psi$ near $\psi = \pi$ would leave an absolute rounding
/// of about $10^{-16}$ rad in every node, which matters when the point is within $10^{-8}R$ of
/// the rim).
struct PanelPoint {
    big_r: f64,
    r: f64,
    /// $R - r$, zero on the rim.
    h: f64,
}

impl PanelPoint {
    /// The distance from the point to the rim arc $\Delta\in[a, b]$.
    fn distance_to_panel(&self, a: f64, b: f64) -> f64 {
        let gap = |c: f64| (a - c).max(c - b).max(0.0);
        let excess = gap(0.0).min(gap(2.0 * PI)).min(gap(-2.0 * PI));
        let s = (0.5 * excess).sin();
        (self.h * self.h + 4.0 * self.big_r * self.r * s * s).sqrt()
    }

    /// Adds to `acc` the integral over $\Delta\in[a, b]$ of the Flamant kernel
    /// $(\mathbf x - \mathbf b)\cdot\mathbf d\,(\mathbf x - \mathbf b)\otimes(\mathbf x - \mathbf b)/\varrho^4$
    /// in the polar frame of the point: `[rr, ϑϑ, rϑ]`.
    fn integrate(
        &self,
        a: f64,
        b: f64,
        depth: u32,
        rule: &(Vec<f64>, Vec<f64>),
        acc: &mut [f64; 3],
    ) {
        let length = self.big_r * (b - a);
        // On the rim the kernel is smooth (see `kernel`), so only the arc length matters.
        let reference = if self.h == 0.0 {
            self.big_r
        } else {
            self.distance_to_panel(a, b)
        };
        if depth < MAX_DEPTH && length > PANEL_RATIO * reference {
            let mid = 0.5 * (a + b);
            self.integrate(a, mid, depth + 1, rule, acc);
            self.integrate(mid, b, depth + 1, rule, acc);
            return;
        }
        let half = 0.5 * (b - a);
        let mid = 0.5 * (a + b);
        let (nodes, weights) = rule;
        for (t, w) in nodes.iter().zip(weights) {
            let k = self.kernel(mid + half * t);
            let wh = w * half;
            acc[0] += wh * k[0];
            acc[1] += wh * k[1];
            acc[2] += wh * k[2];
        }
    }

    /// The Flamant kernel for the force at angle `delta` from the point's radius, polar
    /// components `[rr, ϑϑ, rϑ]`.
    fn kernel(&self, delta: f64) -> [f64; 3] {
        let (s, c) = (0.5 * delta).sin_cos();
        if self.h == 0.0 {
            // On the rim: (x - b) = 2R s (s, -c), (x - b).d = 2R s^2, rho^2 = 4R^2 s^2, so the
            // kernel is (s, -c) ⊗ (s, -c) / (2R), bounded even as the force point meets the point.
            let k = 0.5 / self.big_r;
            return [k * s * s, k * c * c, -k * s * c];
        }
        let (big_r, r, h) = (self.big_r, self.r, self.h);
        let ar = -h + 2.0 * big_r * s * s;
        let at = -2.0 * big_r * s * c;
        let normal = h + 2.0 * r * s * s;
        let rho2 = h * h + 4.0 * big_r * r * s * s;
        let f = normal / (rho2 * rho2);
        [f * ar * ar, f * at * at, f * ar * at]
    }
}

impl StressField for Hondros {
    /// The closed forms on the diameters, the series for $\rho \le 0.9$, the quadrature closer
    /// to the rim (see the type's documentation). Finite for every finite point; at the arc
    /// ends, where the true stress is singular, the value is meaningless. Points outside the disc
    /// get the stress of the rim point on the same radius.
    fn stress(&self, x: f64, y: f64) -> Stress {
        let rho = x.hypot(y) / self.radius();
        if rho >= 1.0 - RIM_SNAP {
            return self.quadrature_with(x, y, default_rule());
        }
        if let Some(s) = self.stress_on_diameters(x, y) {
            return s;
        }
        if rho <= SERIES_LIMIT {
            self.stress_series(x, y, self.series_terms(rho))
        } else {
            self.quadrature_with(x, y, default_rule())
        }
    }

    /// Fails for a non-finite coordinate, a point outside the disc or a point at an end of a
    /// loaded arc.
    fn try_stress(&self, x: f64, y: f64) -> Result<Stress, AnalyticError> {
        check_point(x, y)?;
        if x.hypot(y) > self.radius() * (1.0 + BOUNDARY_TOLERANCE) {
            return Err(AnalyticError::OutsideDomain {
                x,
                y,
                why: "outside the disc",
            });
        }
        if self.near_arc_end(x, y, BOUNDARY_TOLERANCE) {
            return Err(AnalyticError::OutsideDomain {
                x,
                y,
                why: "at an end of a loaded arc",
            });
        }
        Ok(self.stress(x, y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BrazilianPointLoad;

    const D: f64 = 300.0;
    const P: f64 = 1000.0;

    fn disc(alpha_deg: f64) -> Hondros {
        Hondros::from_resultant(D, P, alpha_deg.to_radians(), 1.0).unwrap()
    }

    /// A small deterministic generator (SplitMix64) for sample points.
    struct Rng(u64);

    impl Rng {
        fn next_f64(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        }

        /// A point at radius ratio in `[lo, hi]` and a uniformly random angle.
        fn point(&mut self, lo: f64, hi: f64) -> (f64, f64) {
            let rho = lo + (hi - lo) * self.next_f64();
            let th = 2.0 * PI * self.next_f64();
            (0.5 * D * rho * th.sin(), 0.5 * D * rho * th.cos())
        }
    }

    #[test]
    fn resultant_and_sigma0() {
        let h = disc(5.0);
        assert!((h.resultant() - P).abs() < 1e-12 * P);
        assert!((h.sigma0() - 2.0 * P / (PI * D)).abs() < 1e-15 * h.sigma0());
        let s = h.half_angle().sin();
        assert!((h.pressure() - P / (D * s)).abs() < 1e-12 * h.pressure());
        let g = Hondros::try_new(D, h.pressure(), h.half_angle(), 1.0).unwrap();
        assert!((g.sigma0() - 2.0 * g.pressure() * s / PI).abs() < 1e-14 * g.sigma0());
        assert_eq!((h.diameter(), h.radius(), h.thickness()), (D, 150.0, 1.0));
    }

    #[test]
    fn centre_values() {
        for deg in [1.0, 5.0, 15.0, 45.0, 80.0] {
            let h = disc(deg);
            let c = h.centre_stress();
            for s in [
                h.stress(0.0, 0.0),
                h.stress_series(0.0, 0.0, 1),
                h.stress_on_diameters(0.0, 0.0).unwrap(),
                h.stress_quadrature(0.0, 0.0, 16),
            ] {
                assert!(
                    s.sub(c).max_abs() < 1e-13 * h.sigma0(),
                    "{deg}: {s:?} vs {c:?}"
                );
            }
        }
        // The values quoted for alpha = 5 degrees.
        let h = disc(5.0);
        let s0 = h.sigma0();
        let c = h.centre_stress();
        assert!((c.xx / s0 - 0.991).abs() < 5e-4, "{c:?}");
        let t = h.stress(0.0, 75.0);
        assert!((t.xx / s0 - 0.960).abs() < 5e-4, "{t:?}");
        assert!((t.yy / s0 + 4.282).abs() < 5e-4, "{t:?}");
        // alpha -> 0 limit of the centre: (1, -3) sigma0.
        let c = disc(0.01).centre_stress().scaled(1.0 / s0);
        assert!(
            (c.xx - 1.0).abs() < 1e-7 && (c.yy + 3.0).abs() < 1e-7,
            "{c:?}"
        );
    }

    #[test]
    fn the_three_methods_agree_on_the_diameters() {
        let mut worst: f64 = 0.0;
        for deg in [2.5, 5.0, 20.0, 60.0] {
            let h = disc(deg);
            let s0 = h.sigma0();
            for i in 0..=90 {
                let c = 0.5 * D * 0.01 * f64::from(i);
                for (x, y) in [(0.0, c), (0.0, -c), (c, 0.0), (-c, 0.0)] {
                    let rho = c / (0.5 * D);
                    let closed = h.stress_on_diameters(x, y).unwrap();
                    let series = h.stress_series(x, y, h.series_terms(rho));
                    let quad = h.stress_quadrature(x, y, 16);
                    worst = worst.max(closed.sub(series).max_abs() / s0);
                    worst = worst.max(closed.sub(quad).max_abs() / s0);
                    assert_eq!(closed.xy, 0.0);
                }
            }
        }
        eprintln!("diameters: worst |closed - series|, |closed - quadrature| = {worst:.2e} sigma0");
        assert!(worst < 1e-9, "worst {worst:e}");
    }

    #[test]
    fn closed_forms_agree_with_the_quadrature_up_to_the_rim() {
        let mut worst: f64 = 0.0;
        for deg in [5.0, 30.0] {
            let h = disc(deg);
            let s0 = h.sigma0();
            for gap in [0.1, 0.05, 1e-2, 1e-3, 1e-5, 1e-8, 1e-12, 0.0] {
                let c = 0.5 * D * (1.0 - gap);
                for (x, y) in [(0.0, c), (0.0, -c), (c, 0.0), (-c, 0.0)] {
                    let closed = h.stress_on_diameters(x, y).unwrap();
                    let quad = h.stress_quadrature(x, y, 16);
                    // The stress near the rim is O(p), not O(sigma0).
                    worst = worst.max(closed.sub(quad).max_abs() / h.pressure());
                    let rel = closed.sub(quad).max_abs() / s0;
                    assert!(
                        rel < 1e-9 * h.pressure() / s0,
                        "{deg} {gap} {x} {y}: {rel:e}"
                    );
                }
            }
        }
        eprintln!("diameters near the rim: worst |closed - quadrature| = {worst:.2e} p");
    }

    #[test]
    fn series_and_quadrature_agree_off_the_axes() {
        let mut rng = Rng(7);
        let mut worst: f64 = 0.0;
        for deg in [2.5, 5.0, 20.0, 60.0] {
            let h = disc(deg);
            let s0 = h.sigma0();
            for _ in 0..100 {
                let (x, y) = rng.point(0.0, 0.9);
                let rho = x.hypot(y) / h.radius();
                let series = h.stress_series(x, y, h.series_terms(rho));
                let quad = h.stress_quadrature(x, y, 16);
                worst = worst.max(series.sub(quad).max_abs() / s0);
            }
        }
        eprintln!("off-axis, rho <= 0.9: worst |series - quadrature| = {worst:.2e} sigma0");
        assert!(worst < 1e-9, "worst {worst:e}");
        // Closer to the rim the series needs thousands of terms but still agrees.
        let h = disc(5.0);
        let mut worst: f64 = 0.0;
        for _ in 0..20 {
            let (x, y) = rng.point(0.9, 0.99);
            let rho = x.hypot(y) / h.radius();
            let series = h.stress_series(x, y, h.series_terms(rho));
            let quad = h.stress_quadrature(x, y, 16);
            worst = worst.max(series.sub(quad).max_abs() / h.sigma0());
        }
        eprintln!("off-axis, 0.9 < rho <= 0.99: worst |series - quadrature| = {worst:.2e} sigma0");
        assert!(worst < 1e-9, "worst {worst:e}");
    }

    #[test]
    fn quadrature_is_converged_near_the_rim() {
        let mut rng = Rng(11);
        let h = disc(5.0);
        let mut worst: f64 = 0.0;
        for k in 0..60 {
            let gap = 10f64.powi(-(k % 12) - 1);
            let (x, y) = rng.point(1.0 - gap, 1.0 - gap);
            let a = h.stress_quadrature(x, y, 16);
            let b = h.stress_quadrature(x, y, 32);
            worst = worst.max(a.sub(b).max_abs() / h.pressure());
        }
        eprintln!("quadrature, 16 vs 32 nodes near the rim: worst {worst:.2e} p");
        assert!(worst < 1e-12, "worst {worst:e}");
    }

    #[test]
    fn rim_stress_is_minus_p_on_the_arcs_and_zero_elsewhere() {
        for deg in [5.0, 40.0] {
            let h = disc(deg);
            let (p, a) = (h.pressure(), h.half_angle());
            for j in 0..720 {
                let th = 2.0 * PI * (f64::from(j) + 0.25) / 720.0;
                let (x, y) = (h.radius() * th.sin(), h.radius() * th.cos());
                let fold = x.atan2(y).abs().min(PI - x.atan2(y).abs());
                let expect = if fold < a { -p } else { 0.0 };
                let s = h.stress(x, y);
                let err = s.sub(Stress::isotropic(expect)).max_abs();
                assert!(err < 1e-12 * p, "{deg} {th}: {s:?}");
            }
        }
    }

    /// At a distance $d$ from the poles the distributed load differs from the point force by its
    /// second moment, so the difference from the point-load field is $O(\alpha^2 (R/d)^3)\sigma_0$
    /// (measured coefficient 1.13 at $d = 0.2R$, i.e. $1.4\times10^{-4}\sigma_0$ for
    /// $\alpha = 10^{-3}$). Checks the bound $1.5\,\alpha^2(R/d)^3\sigma_0$ pointwise and the
    /// quadratic convergence in $\alpha$.
    #[test]
    fn tends_to_the_point_load_as_the_arcs_shrink() {
        let b = BrazilianPointLoad::try_new(D, P, 1.0).unwrap();
        let s0 = b.sigma0();
        let h1 = Hondros::from_resultant(D, P, 1e-3, 1.0).unwrap();
        let h2 = Hondros::from_resultant(D, P, 5e-4, 1.0).unwrap();
        assert!((h1.sigma0() - s0).abs() < 1e-14 * s0);
        let mut rng = Rng(3);
        let (mut worst, mut worst_scaled, mut ratio_min, mut ratio_max) =
            (0.0f64, 0.0f64, 9.0f64, 0.0f64);
        let mut n = 0;
        while n < 200 {
            let (x, y) = rng.point(0.0, 1.0);
            let d = x.hypot(h1.radius() - y.abs()) / h1.radius();
            if d < 0.2 {
                continue;
            }
            n += 1;
            let e1 = h1.stress(x, y).sub(b.stress(x, y)).max_abs() / s0;
            let e2 = h2.stress(x, y).sub(b.stress(x, y)).max_abs() / s0;
            let bound = 1e-6 / (d * d * d);
            worst = worst.max(e1);
            worst_scaled = worst_scaled.max(e1 / bound);
            assert!(e1 < 1.5 * bound, "({x}, {y}): {e1:e} vs bound {bound:e}");
            if e1 > 1e-7 {
                ratio_min = ratio_min.min(e1 / e2);
                ratio_max = ratio_max.max(e1 / e2);
            }
        }
        eprintln!(
            "alpha = 1e-3 vs point load (d >= 0.2 R from the poles): worst {worst:.2e} sigma0, \
             worst / (alpha^2 (R/d)^3) = {worst_scaled:.3}, halving alpha divides by {ratio_min:.3}..{ratio_max:.3}"
        );
        assert!(worst < 1.5e-6 / 0.008);
        assert!(ratio_min > 3.9 && ratio_max < 4.1);
    }

    #[test]
    fn symmetry_about_both_diameters() {
        let h = disc(10.0);
        let mut rng = Rng(5);
        for _ in 0..50 {
            let (x, y) = rng.point(0.0, 1.0);
            let s = h.stress(x, y);
            let m = h.stress(-x, y);
            let n = h.stress(x, -y);
            let tol = 1e-12 * h.pressure();
            assert!((s.xx - m.xx).abs() < tol && (s.yy - m.yy).abs() < tol);
            assert!((s.xy + m.xy).abs() < tol);
            assert!((s.xx - n.xx).abs() < tol && (s.xy + n.xy).abs() < tol);
        }
    }

    #[test]
    fn dispatch_is_continuous_at_the_series_limit() {
        let h = disc(5.0);
        for j in 0..36 {
            let th = 0.1 + 2.0 * PI * f64::from(j) / 36.0;
            // Two points 1e-12 mm apart on either side of the switch (the stress gradient
            // there is about p/(0.1 R), so the field itself changes by ~1e-13 sigma0).
            let r = SERIES_LIMIT * h.radius();
            let inner = h.stress(r * th.sin(), r * th.cos());
            let outer = h.stress((r + 1e-12) * th.sin(), (r + 1e-12) * th.cos());
            assert!(inner.sub(outer).max_abs() < 1e-12 * h.sigma0(), "{th}");
        }
    }

    #[test]
    fn series_terms_grow_towards_the_rim() {
        let h = disc(5.0);
        assert_eq!(h.series_terms(0.0), 1);
        let n9 = h.series_terms(0.9);
        assert!((150..400).contains(&n9), "{n9}");
        assert!(h.series_terms(0.5) < n9 && n9 < h.series_terms(0.99));
        assert_eq!(h.series_terms(1.0), 1_000_000);
        assert_eq!(h.series_terms(f64::NAN), 1_000_000);
    }

    #[test]
    fn constructors_reject_bad_values() {
        let a = 0.1;
        for v in [0.0, -2.0, f64::NAN, f64::INFINITY] {
            assert!(Hondros::try_new(v, 1.0, a, 1.0).is_err());
            assert!(Hondros::try_new(1.0, v, a, 1.0).is_err());
            assert!(Hondros::try_new(1.0, 1.0, a, v).is_err());
            assert!(Hondros::from_resultant(v, 1.0, a, 1.0).is_err());
            assert!(Hondros::from_resultant(1.0, v, a, 1.0).is_err());
            assert!(Hondros::from_resultant(1.0, 1.0, a, v).is_err());
        }
        for alpha in [0.0, -0.1, FRAC_PI_2, 2.0] {
            assert_eq!(
                Hondros::try_new(1.0, 1.0, alpha, 1.0),
                Err(AnalyticError::HalfAngleOutOfRange { alpha })
            );
            assert_eq!(
                Hondros::from_resultant(1.0, 1.0, alpha, 1.0),
                Err(AnalyticError::HalfAngleOutOfRange { alpha })
            );
        }
        assert!(matches!(
            Hondros::try_new(1.0, 1.0, f64::NAN, 1.0),
            Err(AnalyticError::NonFinite {
                name: "half_angle",
                ..
            })
        ));
        assert!(matches!(
            Hondros::from_resultant(1.0, -1.0, 0.1, 1.0),
            Err(AnalyticError::NonPositive {
                name: "resultant",
                ..
            })
        ));
        assert!(matches!(
            Hondros::try_new(1.0, 0.0, 0.1, 1.0),
            Err(AnalyticError::NonPositive {
                name: "pressure",
                ..
            })
        ));
    }

    #[test]
    fn try_stress_checks_the_domain() {
        let h = disc(5.0);
        let (s, c) = h.half_angle().sin_cos();
        let r = h.radius();
        for (x, y) in [
            (r * s, r * c),
            (-r * s, r * c),
            (r * s, -r * c),
            (-r * s, -r * c),
        ] {
            assert!(matches!(
                h.try_stress(x, y),
                Err(AnalyticError::OutsideDomain {
                    why: "at an end of a loaded arc",
                    ..
                })
            ));
            // The formulas stay finite there (the singularity is logarithmic).
            assert!(h.stress(x * (1.0 - 1e-6), y * (1.0 - 1e-6)).is_finite());
        }
        assert!(matches!(
            h.try_stress(0.0, 150.1),
            Err(AnalyticError::OutsideDomain {
                why: "outside the disc",
                ..
            })
        ));
        assert!(h.try_stress(f64::NAN, 0.0).is_err());
        assert!(h.try_stress(0.0, f64::NEG_INFINITY).is_err());
        assert!(h.try_stress(0.0, 150.0).is_ok());
        assert!(h.try_stress(0.0, 150.0 * (1.0 + 1e-12)).is_ok());
        assert!(h.try_stress(10.0, -20.0).is_ok());
        // Outside the disc `stress` gives the rim value on the same radius.
        assert_eq!(h.stress(0.0, 160.0), h.stress(0.0, 150.0));
        let rim = h.stress(0.0, 150.0).sub(Stress::isotropic(-h.pressure()));
        assert!(rim.max_abs() < 1e-13 * h.pressure(), "{rim:?}");
    }
}
