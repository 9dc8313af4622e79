//! Statistics over an ensemble: one value per random mesh (seed), summarised by its mean, sample
//! standard deviation, the 95 % confidence interval of the mean, extremes and quantiles. Both
//! the `rbsm ensemble` command and the paper's 100-mesh tables use this crate, so a statistic
//! means the same thing everywhere.
//!
//! Definitions, for values $x_1, \dots, x_n$ in the order given:
//!
//! * mean $\bar x = \frac1n \sum x_i$, summed sequentially in input order (so the result is the
//!   same bits for the same input order on every machine and thread count);
//! * sample standard deviation $s = \sqrt{\frac{1}{n-1}\sum (x_i - \bar x)^2}$ (two passes,
//!   $n \ge 2$);
//! * 95 % confidence interval of the mean (Student t):
//!   $\bar x \pm t_{0.975,\,n-1}\, s/\sqrt n$, with $t_{p,\nu}$ the $p$-quantile of Student's t
//!   distribution with $\nu$ degrees of freedom ([`student_t_quantile`]); it assumes the
//!   meshes are independent draws, which they are (one seed each), and is exact for normally
//!   distributed values, approximate otherwise;
//! * quantiles: Hyndman & Fan's definition 7 (R's default, NumPy's `linear`): with the values
//!   sorted, $x_{(1)} \le \dots \le x_{(n)}$, and $h = (n - 1)p$, the $p$-quantile is
//!   $x_{(\lfloor h\rfloor + 1)} + (h - \lfloor h\rfloor)(x_{(\lfloor h\rfloor + 2)} -
//!   x_{(\lfloor h\rfloor + 1)})$ ([`quantile`]);
//! * the percentile of a value $y$ among the $x_i$ (mid-rank):
//!   $100\,(\#\{x_i < y\} + \tfrac12\#\{x_i = y\})/n$ ([`percentile_of`]).
//!
//! [`Population`] and [`ErrorStats`] are the statistics over the contact points of one mesh
//! (the paper's population standard deviation, divided by $n$; the rms and largest error against
//! a reference), which then become the values of an ensemble.
//!
//! Units are those of the values.

/// The summary of one quantity over an ensemble.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Number of values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (divided by $n - 1$); `None` for one value.
    pub std: Option<f64>,
    /// The 95 % confidence interval of the mean (Student t); `None` for one value.
    pub ci95: Option<(f64, f64)>,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// The 5 % quantile (definition 7).
    pub q05: f64,
    /// The 95 % quantile (definition 7).
    pub q95: f64,
}

impl Summary {
    /// The summary of `values`, or `None` if there are none or one is not finite.
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() || values.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let n = values.len();
        let mean = values.iter().sum::<f64>() / n as f64;
        let (std, ci95) = if n >= 2 {
            let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64;
            let std = var.sqrt();
            let half = student_t_quantile(0.975, (n - 1) as f64) * std / (n as f64).sqrt();
            (Some(std), Some((mean - half, mean + half)))
        } else {
            (None, None)
        };
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        Some(Self {
            n,
            mean,
            std,
            ci95,
            min: sorted[0],
            max: sorted[n - 1],
            q05: quantile(&sorted, 0.05),
            q95: quantile(&sorted, 0.95),
        })
    }
}

/// Mean, population standard deviation (divided by $n$), maximum and minimum of a set of values:
/// the paper's statistics over the contact points of one mesh (its Tables 1–2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Population {
    /// Number of values.
    pub n: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Population standard deviation (divided by $n$, not $n - 1$).
    pub std: f64,
    /// Largest value.
    pub max: f64,
    /// Smallest value.
    pub min: f64,
}

impl Population {
    /// The statistics of `values`, or `None` if there are none.
    ///
    /// Two passes (mean, then squared deviations), so a tiny scatter around a large mean (the
    /// FE-RBSM's round-off around 1) is not lost to cancellation.
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        Some(Self {
            n: values.len(),
            mean,
            std: var.sqrt(),
            max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            min: values.iter().copied().fold(f64::INFINITY, f64::min),
        })
    }
}

/// The error of computed values against reference values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorStats {
    /// Number of pairs.
    pub n: usize,
    /// Root mean square of the differences.
    pub rms: f64,
    /// Largest absolute difference.
    pub max_abs: f64,
}

impl ErrorStats {
    /// The error of `(computed, reference)` pairs, or `None` if there are none.
    pub fn of(pairs: impl IntoIterator<Item = (f64, f64)>) -> Option<Self> {
        let (mut n, mut sum2, mut max_abs) = (0usize, 0.0f64, 0.0f64);
        for (a, b) in pairs {
            let d = a - b;
            n += 1;
            sum2 += d * d;
            max_abs = max_abs.max(d.abs());
        }
        (n > 0).then(|| Self {
            n,
            rms: (sum2 / n as f64).sqrt(),
            max_abs,
        })
    }
}

/// The $p$-quantile of sorted values by Hyndman & Fan's definition 7 (see the crate docs).
///
/// # Panics
/// If `sorted` is empty or `p` is outside $[0, 1]$ (contract of the callers in this workspace).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    assert!(!sorted.is_empty(), "the quantile of no values");
    assert!(
        (0.0..=1.0).contains(&p),
        "quantile level {p} outside [0, 1]"
    );
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The mid-rank percentile of `y` among `values` (0–100; see the crate docs), `None` for no
/// values.
pub fn percentile_of(values: &[f64], y: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let below = values.iter().filter(|&&v| v < y).count() as f64;
    let equal = values.iter().filter(|&&v| v == y).count() as f64;
    Some(100.0 * (below + 0.5 * equal) / values.len() as f64)
}

/// $\ln\Gamma(x)$ for $x > 0$: Lanczos' approximation ($g = 7$, nine coefficients; relative
/// error below $10^{-15}$ for the arguments used here, half-integers and integers).
fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (k, c) in C.iter().enumerate().skip(1) {
        a += c / (x + k as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised incomplete beta function $I_x(a, b)$: the continued fraction (modified
/// Lentz), on the side where it converges fast.
fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * beta_fraction(x, a, b) / a
    } else {
        1.0 - ln_front.exp() * beta_fraction(1.0 - x, b, a) / b
    }
}

/// The continued fraction of $I_x(a, b)$ (Numerical Recipes' `betacf`).
fn beta_fraction(x: f64, a: f64, b: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..=1000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-16 {
            break;
        }
    }
    h
}

/// The distribution function of Student's t with `df` degrees of freedom at `t`:
/// $F(t) = 1 - \tfrac12 I_{\nu/(\nu + t^2)}(\nu/2, 1/2)$ for $t \ge 0$, symmetric.
pub fn student_t_cdf(t: f64, df: f64) -> f64 {
    let tail = 0.5 * incomplete_beta(df / (df + t * t), 0.5 * df, 0.5);
    if t >= 0.0 { 1.0 - tail } else { tail }
}

/// The $p$-quantile $t_{p,\nu}$ of Student's t with $\nu$ = `df` degrees of freedom, for
/// $p \in (0, 1)$: [`student_t_cdf`] inverted by bisection to the last bit (deterministic).
///
/// # Panics
/// If `p` is not in $(0, 1)$ or `df` is not positive (contract of the callers).
pub fn student_t_quantile(p: f64, df: f64) -> f64 {
    assert!(p > 0.0 && p < 1.0, "quantile level {p} outside (0, 1)");
    assert!(df > 0.0, "degrees of freedom {df} must be > 0");
    if p < 0.5 {
        return -student_t_quantile(1.0 - p, df);
    }
    let mut hi = 1.0;
    while student_t_cdf(hi, df) < p {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if student_t_cdf(mid, df) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn student_t_quantiles_match_the_tables() {
        // Reference values: R's qt(p, df) (17 significant digits).
        for (p, df, want) in [
            (0.975, 1.0, 12.706204736174698),
            (0.975, 2.0, 4.302652729749464),
            (0.975, 4.0, 2.7764451051977934),
            (0.975, 9.0, 2.2621571627409915),
            (0.975, 19.0, 2.0930240544083096),
            (0.975, 99.0, 1.9842169515086827),
            (0.95, 1.0, 6.313751514675041),
            (0.025, 4.0, -2.7764451051977934),
        ] {
            let t = student_t_quantile(p, df);
            assert!(
                (t - want).abs() < 1e-9 * want.abs(),
                "t({p}, {df}) = {t}, want {want}"
            );
        }
        assert!((student_t_cdf(0.0, 3.0) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn summary_by_hand() {
        // 1, 2, 3, 4, 10: mean 4, sum of squared deviations 9 + 4 + 1 + 0 + 36 = 50,
        // s = sqrt(50 / 4); half-width t(0.975, 4) s / sqrt(5); definition 7: h = 4p,
        // q05 = 1 + 0.2 (2 − 1) = 1.2, q95 = 4 + 0.8 (10 − 4) = 8.8.
        let s = Summary::of(&[3.0, 10.0, 1.0, 4.0, 2.0]).unwrap();
        assert_eq!(s.n, 5);
        assert_eq!(s.mean, 4.0);
        let std = (50.0f64 / 4.0).sqrt();
        assert!((s.std.unwrap() - std).abs() < 1e-15);
        let half = 2.7764451051977934 * std / 5f64.sqrt();
        let (lo, hi) = s.ci95.unwrap();
        assert!((lo - (4.0 - half)).abs() < 1e-9 && (hi - (4.0 + half)).abs() < 1e-9);
        assert_eq!((s.min, s.max), (1.0, 10.0));
        assert!((s.q05 - 1.2).abs() < 1e-12 && (s.q95 - 8.8).abs() < 1e-12);
    }

    #[test]
    fn one_value_has_no_spread_and_bad_input_no_summary() {
        let s = Summary::of(&[2.5]).unwrap();
        assert_eq!((s.mean, s.std, s.ci95), (2.5, None, None));
        assert_eq!((s.q05, s.q95, s.min, s.max), (2.5, 2.5, 2.5, 2.5));
        assert!(Summary::of(&[]).is_none());
        assert!(Summary::of(&[1.0, f64::NAN]).is_none());
    }

    #[test]
    fn quantile_endpoints_and_percentiles() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 4.0);
        assert_eq!(quantile(&v, 0.5), 2.5);
        assert_eq!(percentile_of(&v, 2.0), Some(37.5)); // (1 + 0.5) / 4
        assert_eq!(percentile_of(&v, 0.0), Some(0.0));
        assert_eq!(percentile_of(&v, 9.0), Some(100.0));
        assert_eq!(percentile_of(&[], 1.0), None);
    }
}
