//! Gauss–Legendre quadrature rules.

use std::f64::consts::PI;

/// The `n`-point Gauss–Legendre rule on $[-1, 1]$: `(nodes, weights)`, nodes increasing.
///
/// The rule integrates polynomials of degree up to $2n - 1$ exactly. The nodes are the roots of
/// the Legendre polynomial $P_n$, found by Newton's method from the classical asymptotic guesses
/// $\cos(\pi(i - 1/4)/(n + 1/2))$; the weights are $2/((1 - x_i^2) P_n'(x_i)^2)$. Accurate to
/// a few units in the last place for the moderate `n` used here (up to a few hundred). `n = 0`
/// gives empty vectors.
#[must_use]
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = vec![0.0; n];
    let mut weights = vec![0.0; n];
    let nf = n as f64;
    for i in 0..n.div_ceil(2) {
        let mut x = (PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (p, d) = legendre(n, x);
            dp = d;
            let dx = p / d;
            x -= dx;
            // Newton converges quadratically: once the step is this small, the root is exact
            // to rounding.
            if dx.abs() <= 2e-15 {
                break;
            }
        }
        let (_, d) = legendre(n, x);
        if d.is_finite() {
            dp = d;
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        nodes[i] = -x;
        weights[i] = w;
        nodes[n - 1 - i] = x;
        weights[n - 1 - i] = w;
    }
    if n % 2 == 1 {
        nodes[n / 2] = 0.0;
    }
    (nodes, weights)
}

/// $(P_n(x), P_n'(x))$ by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
        p0 = p1;
        p1 = p2;
    }
    let nf = n as f64;
    (p1, nf * (x * p1 - p0) / (x * x - 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_polynomials_exactly() {
        for n in [1usize, 2, 3, 5, 8, 16, 17, 40] {
            let (x, w) = gauss_legendre(n);
            assert_eq!(x.len(), n);
            assert!(
                x.windows(2).all(|p| p[0] < p[1]),
                "{n}: nodes not increasing"
            );
            for deg in 0..2 * n {
                let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(deg as i32)).sum();
                let exact = if deg % 2 == 1 {
                    0.0
                } else {
                    2.0 / (deg as f64 + 1.0)
                };
                assert!(
                    (q - exact).abs() < 1e-14,
                    "n {n} degree {deg}: {q} vs {exact}"
                );
            }
        }
        assert_eq!(gauss_legendre(0), (vec![], vec![]));
    }

    #[test]
    fn integrates_a_smooth_function() {
        let (x, w) = gauss_legendre(16);
        let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.exp()).sum();
        let exact = 1f64.exp() - (-1f64).exp();
        assert!((q - exact).abs() < 1e-15);
    }
}
