//! Field-wide properties of the reference solutions: equilibrium, boundary tractions and the
//! far field, checked at seeded pseudo-random points.
//!
//! Equilibrium is checked with central finite differences of step $h = 10^{-5}L$, where $L$ is
//! the local length scale of the field (the distance to the nearest singularity or load). With
//! $\sigma$ of size $\Sigma$ varying on the scale $L$, the divergence itself is of size
//! $\Sigma/L$ for a wrong field; the truncation error of the central difference is
//! $\tfrac{h^2}{6}|\partial^3\sigma| \approx \tfrac16 (h/L)^2 C\,\Sigma/L$ with $C \lesssim 10^3$
//! for the $r^{-4}$ terms present here, i.e. $\lesssim 2\times10^{-8}\,\Sigma/L$, and the rounding
//! error is about $4\epsilon\,\Sigma/(2h) \approx 4\times10^{-11}\,\Sigma/L$ (times the ratio of the
//! total stress to the varying part $\Sigma$ where that exceeds 1). A tolerance of
//! $10^{-7}\,\Sigma/L$ therefore has a margin of 5 over the expected error and is $10^{7}$ times
//! smaller than the divergence of a field with a wrong coefficient.

use rbsm_analytic::{
    BrazilianPointLoad, Hondros, Kirsch, KirschLoad, Stress, StressField, Uniform,
};
use std::f64::consts::PI;

/// SplitMix64: a tiny deterministic generator for the sample points.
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

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

const FD_STEP: f64 = 1e-5;
const FD_TOL: f64 = 1e-7;
const POINTS: usize = 200;

/// The divergence $(\partial_x\sigma_{xx} + \partial_y\sigma_{xy},\;
/// \partial_x\sigma_{xy} + \partial_y\sigma_{yy})$ by central differences of step `h`.
fn divergence(f: impl Fn(f64, f64) -> Stress, x: f64, y: f64, h: f64) -> (f64, f64) {
    let dx = f(x + h, y).sub(f(x - h, y)).scaled(0.5 / h);
    let dy = f(x, y + h).sub(f(x, y - h)).scaled(0.5 / h);
    (dx.xx + dy.xy, dx.xy + dy.yy)
}

/// Largest normalised divergence `|div| * scale_length / scale_stress` over the points.
fn worst_divergence(
    f: impl Fn(f64, f64) -> Stress,
    points: &[(f64, f64, f64, f64)], // (x, y, local length L, stress scale)
) -> f64 {
    points
        .iter()
        .map(|&(x, y, l, s)| {
            let (a, b) = divergence(&f, x, y, FD_STEP * l);
            a.abs().max(b.abs()) * l / s
        })
        .fold(0.0, f64::max)
}

#[test]
fn kirsch_is_in_equilibrium() {
    let (a, s) = (5.0, 2.0);
    let mut rng = Rng(1);
    let points: Vec<_> = (0..POINTS)
        .map(|_| {
            // Log-uniform radius in [a, 20a]: the perturbation of the remote field is
            // S a^2 / r^2 and varies on the scale r.
            let r = a * 20f64.powf(rng.next_f64());
            let th = rng.range(-PI, PI);
            (r * th.cos(), r * th.sin(), r, s * (a / r).powi(2))
        })
        .collect();
    for load in [
        KirschLoad::UniaxialX,
        KirschLoad::UniaxialY,
        KirschLoad::EqualBiaxial,
    ] {
        let k = Kirsch::try_new(a, s, load).unwrap();
        let worst = worst_divergence(|x, y| k.stress(x, y), &points);
        eprintln!("Kirsch {load:?}: worst |div| r^3/(S a^2) = {worst:.2e}");
        assert!(worst < FD_TOL, "{load:?}: {worst:e}");
    }
}

#[test]
fn uniform_fields_are_in_equilibrium() {
    for u in [
        Uniform::uniaxial_x(1.0),
        Uniform::uniaxial_y(-2.0),
        Uniform::equal_biaxial(3.0),
        Uniform::pure_shear(1.0),
    ] {
        let (a, b) = divergence(|x, y| u.stress(x, y), 3.0, -4.0, 1e-3);
        assert_eq!((a, b), (0.0, 0.0));
    }
}

/// Points of the disc of radius `r_disc` at least `min_pole` from both poles.
fn disc_points(rng: &mut Rng, r_disc: f64, rho_max: f64, min_pole: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(POINTS);
    while out.len() < POINTS {
        let rho = rho_max * rng.next_f64().sqrt();
        let th = rng.range(-PI, PI);
        let (x, y) = (r_disc * rho * th.sin(), r_disc * rho * th.cos());
        if x.hypot(r_disc - y.abs()) >= min_pole {
            out.push((x, y));
        }
    }
    out
}

#[test]
fn brazilian_point_load_is_in_equilibrium() {
    let b = BrazilianPointLoad::try_new(300.0, 1000.0, 1.0).unwrap();
    let r = b.radius();
    let mut rng = Rng(2);
    let points: Vec<_> = disc_points(&mut rng, r, 1.0, 0.02 * r)
        .into_iter()
        .map(|(x, y)| {
            // Each point force gives a stress of size sigma0 D / d at distance d.
            let d = x.hypot(r - y.abs());
            (x, y, d, b.sigma0() * b.diameter() / d)
        })
        .collect();
    let worst = worst_divergence(|x, y| b.stress(x, y), &points);
    eprintln!("Brazilian point load: worst |div| d^2/(sigma0 D) = {worst:.2e}");
    assert!(worst < FD_TOL, "{worst:e}");
}

/// Distance from `(x, y)` to the loaded arcs of `h`.
fn distance_to_arcs(h: &Hondros, x: f64, y: f64) -> f64 {
    let r = h.radius();
    let vartheta = x.atan2(y);
    let fold = vartheta.abs().min(PI - vartheta.abs());
    let excess = (fold - h.half_angle()).max(0.0);
    let rho = x.hypot(y);
    ((r - rho).powi(2) + 4.0 * r * rho * (0.5 * excess).sin().powi(2)).sqrt()
}

#[test]
fn hondros_is_in_equilibrium() {
    for deg in [5.0, 30.0] {
        let h = Hondros::from_resultant(300.0, 1000.0, f64::to_radians(deg), 1.0).unwrap();
        let r = h.radius();
        let p = h.pressure();
        let mut rng = Rng(3);
        let with_scale = |pts: Vec<(f64, f64)>| -> Vec<(f64, f64, f64, f64)> {
            pts.into_iter()
                .map(|(x, y)| (x, y, distance_to_arcs(&h, x, y), p))
                .collect()
        };
        // Series region.
        let inner = with_scale(disc_points(&mut rng, r, 0.9, 0.0));
        let terms = |x: f64, y: f64| h.series_terms(x.hypot(y) / r + 1e-3);
        let worst_series = worst_divergence(|x, y| h.stress_series(x, y, terms(x, y)), &inner);
        let worst_dispatch = worst_divergence(|x, y| h.stress(x, y), &inner);
        // Quadrature region, up to 1e-4 R from the rim.
        let mut outer = Vec::with_capacity(POINTS);
        while outer.len() < POINTS {
            let rho = 1.0 - 10f64.powf(rng.range(-4.0, -1.0));
            let th = rng.range(-PI, PI);
            outer.push((r * rho * th.sin(), r * rho * th.cos()));
        }
        let outer = with_scale(outer);
        let worst_quad = worst_divergence(|x, y| h.stress_quadrature(x, y, 16), &outer);
        let worst_outer = worst_divergence(|x, y| h.stress(x, y), &outer);
        eprintln!(
            "Hondros {deg} deg: worst |div| L/p: series {worst_series:.2e}, stress() inside \
             {worst_dispatch:.2e}, quadrature {worst_quad:.2e}, stress() near rim {worst_outer:.2e}"
        );
        for w in [worst_series, worst_dispatch, worst_quad, worst_outer] {
            assert!(w < FD_TOL, "{deg}: {w:e}");
        }
    }
}

#[test]
fn kirsch_hole_edge_is_traction_free() {
    let (a, s) = (5.0, 2.0);
    let mut worst: f64 = 0.0;
    for load in [
        KirschLoad::UniaxialX,
        KirschLoad::UniaxialY,
        KirschLoad::EqualBiaxial,
    ] {
        let k = Kirsch::try_new(a, s, load).unwrap();
        for j in 0..360 {
            let th = 2.0 * PI * (f64::from(j) + 0.3) / 360.0;
            let (c, sn) = (th.cos(), th.sin());
            let (tx, ty) = k.stress(a * c, a * sn).traction(c, sn);
            worst = worst.max(tx.hypot(ty) / s);
            let (rr, _, rt) = k.polar_stress(a, th);
            worst = worst.max(rr.abs().max(rt.abs()) / s);
        }
    }
    eprintln!("Kirsch hole edge: worst |traction| = {worst:.2e} S");
    assert!(worst < 1e-14, "{worst:e}");
}

#[test]
fn kirsch_far_field_is_the_remote_stress() {
    let (a, s) = (5.0, 2.0);
    for load in [
        KirschLoad::UniaxialX,
        KirschLoad::UniaxialY,
        KirschLoad::EqualBiaxial,
    ] {
        let k = Kirsch::try_new(a, s, load).unwrap();
        let mut worst: f64 = 0.0;
        for j in 0..72 {
            let th = 2.0 * PI * (f64::from(j) + 0.1) / 72.0;
            let r = 1000.0 * a;
            let d = k.stress(r * th.cos(), r * th.sin()).sub(k.remote_stress());
            worst = worst.max(d.max_abs() / s);
            // The perturbation decays like a^2 / r^2 (the a^4 / r^4 terms are 1e-6 smaller).
            let d2 = k
                .stress(2.0 * r * th.cos(), 2.0 * r * th.sin())
                .sub(k.remote_stress());
            assert!(d.sub(d2.scaled(4.0)).max_abs() < 1e-11 * s, "{load:?} {th}");
        }
        // The largest a^2/r^2 coefficient is 5/2 (sigma_xx at theta = 0 for UniaxialX).
        eprintln!("Kirsch {load:?} at r = 1000 a: worst |sigma - remote| = {worst:.3e} S");
        assert!(worst <= 2.5e-6 * (1.0 + 1e-6), "{load:?}: {worst:e}");
        assert!(
            worst > 0.9e-6,
            "{load:?}: the hole must still be felt: {worst:e}"
        );
    }
}

#[test]
fn point_load_rim_is_free_of_stress_away_from_the_loads() {
    let b = BrazilianPointLoad::try_new(300.0, 1000.0, 1.0).unwrap();
    let r = b.radius();
    let mut worst: f64 = 0.0;
    for j in 0..720 {
        let th = 2.0 * PI * (f64::from(j) + 0.5) / 720.0;
        let (sn, c) = th.sin_cos();
        let (x, y) = (r * sn, r * c);
        let d = x.hypot(r - y.abs());
        let sigma = b.try_stress(x, y).unwrap();
        let (tx, ty) = sigma.traction(sn, c);
        // Relative to the size sigma0 D / d of the Flamant terms that cancel there.
        let scale = b.sigma0() * b.diameter() / d;
        worst = worst.max(tx.hypot(ty) / scale);
        assert!(sigma.max_abs() < 1e-13 * scale, "{th}: {sigma:?}");
    }
    eprintln!("point-load rim: worst |traction| = {worst:.2e} sigma0 D/d");
    assert!(worst < 1e-14, "{worst:e}");
}

#[test]
fn hondros_rim_tractions() {
    for deg in [5.0, 30.0] {
        let h = Hondros::from_resultant(300.0, 1000.0, f64::to_radians(deg), 1.0).unwrap();
        let (r, p, alpha) = (h.radius(), h.pressure(), h.half_angle());
        let (mut worst_free, mut worst_loaded) = (0.0f64, 0.0f64);
        for gap in [0.0, 1e-10] {
            for j in 0..720 {
                let th = 2.0 * PI * (f64::from(j) + 0.5) / 720.0;
                let (sn, c) = th.sin_cos();
                let rho = r * (1.0 - gap);
                let (x, y) = (rho * sn, rho * c);
                let fold = th.min(2.0 * PI - th).min((PI - th).abs());
                // Keep off the arc ends, where the hoop stress is singular.
                if (fold - alpha).abs() < 0.01 {
                    continue;
                }
                let (tx, ty) = h.try_stress(x, y).unwrap().traction(sn, c);
                if fold < alpha {
                    // Normal traction -p, no shear.
                    worst_loaded = worst_loaded.max((tx + p * sn).hypot(ty + p * c) / p);
                } else {
                    worst_free = worst_free.max(tx.hypot(ty) / p);
                }
            }
        }
        eprintln!(
            "Hondros {deg} deg rim (r = R and R(1 - 1e-10)): worst |t| off the arcs {worst_free:.2e} p, \
             worst |t + p n| on the arcs {worst_loaded:.2e} p"
        );
        assert!(
            worst_free < 1e-8 && worst_loaded < 1e-8,
            "{worst_free:e} {worst_loaded:e}"
        );
    }
}

#[test]
fn hondros_series_shear_vanishes_on_the_rim_and_normal_stress_tends_to_the_load() {
    // The series converges only slowly at rho = 1, but its shear term carries the factor
    // (1 - rho^2) and vanishes identically there, and just inside the rim the normal stress
    // approaches -p on the arcs and 0 elsewhere (the error is O(1 - rho) away from arc ends).
    let h = Hondros::from_resultant(300.0, 1000.0, f64::to_radians(10.0), 1.0).unwrap();
    let p = h.pressure();
    for vartheta in [0.0, 0.05, 0.4, 1.0, 1.5, 2.0, 3.0] {
        let (_, _, srt) = h.polar_stress_series(h.radius(), vartheta, 1000);
        assert_eq!(srt, 0.0);
        let rho = 1.0 - 1e-4;
        let terms = h.series_terms(rho);
        let (srr, _, _) = h.polar_stress_series(rho * h.radius(), vartheta, terms);
        let fold = f64::abs(vartheta).min(PI - f64::abs(vartheta));
        let expect = if fold < h.half_angle() { -p } else { 0.0 };
        assert!(
            (srr - expect).abs() < 1e-3 * p,
            "{vartheta}: {srr} vs {expect}"
        );
    }
}
