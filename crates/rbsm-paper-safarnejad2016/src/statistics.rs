//! Statistics over contact points: the paper's mean, population standard deviation, maximum and
//! minimum (Tables 1–2), and the error measures of `summary.csv`. They live in
//! `rbsm-statistics` (beside the statistics over an ensemble of meshes), so that the `rbsm`
//! command and this crate compute the same numbers; here under the names this crate uses.
//!
//! Every sum runs sequentially in the order of the input (the CPs' fixed order), so the results
//! are the same bits on every machine and thread count.

pub use rbsm_statistics::{ErrorStats, Population as Stats};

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
