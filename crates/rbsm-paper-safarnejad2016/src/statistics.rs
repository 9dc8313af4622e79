//! Statistics over contact points: the paper's mean, population standard deviation, maximum and
//! minimum (Tables 1–2), and the error measures of `summary.csv`.
//!
//! Every sum runs sequentially in the order of the input (the CPs' fixed order), so the results
//! are the same bits on every machine and thread count.

/// Mean, population standard deviation, maximum and minimum of a set of values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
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

impl Stats {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn population_statistics() {
        let s = Stats::of(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!(s.n, 4);
        assert_eq!(s.mean, 2.5);
        assert!((s.std - 1.25f64.sqrt()).abs() < 1e-15);
        assert_eq!((s.max, s.min), (4.0, 1.0));
        assert!(Stats::of(&[]).is_none());
    }

    #[test]
    fn scatter_around_a_large_mean_survives() {
        let v: Vec<f64> = (0..1000)
            .map(|k| 1.0 + if k % 2 == 0 { 1e-13 } else { -1e-13 })
            .collect();
        let s = Stats::of(&v).unwrap();
        assert!((s.std / 1e-13 - 1.0).abs() < 1e-2, "{}", s.std);
    }

    #[test]
    fn error_measures() {
        let e = ErrorStats::of([(1.0, 1.0), (2.0, 0.0), (0.0, 1.0)]).unwrap();
        assert_eq!(e.n, 3);
        assert!((e.rms - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(e.max_abs, 2.0);
        assert!(ErrorStats::of(std::iter::empty()).is_none());
    }
}
