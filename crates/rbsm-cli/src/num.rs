//! Numbers in messages: the shortest text that reads back to the same value, in exponent form
//! where the plain form would be long (`1e300`, not a 301-digit integer; `5e-324`, not 324
//! zeros).

pub use rbsm_geometry::Num;

/// [`Num`] as a string.
pub fn g(x: f64) -> String {
    Num(x).to_string()
}

/// Four significant digits in exponent form (`1.000e12`): estimates and counts of cells.
pub fn sci(x: f64) -> String {
    format!("{x:.3e}")
}

/// `[x, y]` with [`Num`] coordinates.
pub fn xy(p: [f64; 2]) -> String {
    format!("[{}, {}]", Num(p[0]), Num(p[1]))
}

/// `[a, b, c, …]` with [`Num`] entries.
pub fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|&x| g(x)).collect();
    format!("[{}]", items.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_read_back() {
        for (x, want) in [
            (0.0, "0"),
            (0.25, "0.25"),
            (-3.0, "-3"),
            (1.5e6, "1500000"),
            (1e7, "1e7"),
            (1e300, "1e300"),
            (f64::MAX, "1.7976931348623157e308"),
            (5e-324, "5e-324"),
            (1e-5, "1e-5"),
            (-2.5e-7, "-2.5e-7"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(g(x), want);
            if x.is_finite() {
                assert_eq!(want.parse::<f64>().unwrap().to_bits(), x.to_bits());
            }
        }
        assert_eq!(xy([1e300, 0.5]), "[1e300, 0.5]");
        assert_eq!(sci(1e12), "1.000e12");
    }
}
