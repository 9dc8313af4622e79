//! Restarted GMRES with right preconditioning, for the Newton tangent of the incremental solver.
//!
//! The consistent tangent of a cracking model is the secant matrix plus one low-rank term per
//! loading CP: $\mathbf K_t = \mathbf K_s(\omega) + \sum_{cp}\mathbf b_{cp}\mathbf g_{cp}^T$. It is
//! non-symmetric, and a sparse LU of it costs about ten times the Cholesky factorization of the
//! symmetric secant matrix on the same pattern (measured in docs/src/cracking/performance.md). Preconditioned by a
//! Cholesky factor of a secant matrix $\mathbf M = \mathbf K_s(\omega')$, the operator
//! $\mathbf K_t\mathbf M^{-1}$ is the identity plus a matrix whose rank is that of the loading
//! terms and of the damage changes since $\omega'$, so GMRES (Saad & Schultz 1986) converges in at
//! most that many iterations plus one, in exact arithmetic, and in far fewer where the changes
//! are small.
//!
//! Right preconditioning: GMRES minimises the true residual $\|\mathbf b - \mathbf K_t\mathbf x\|$
//! over $\mathbf x_0 + \mathbf M^{-1}\mathcal K_j$, so its stopping test needs no estimate of the
//! preconditioned norm. Arnoldi by modified Gram–Schmidt, the least-squares problem by Givens
//! rotations, every sum sequential in index order (the same bits on any thread count).

/// A square matrix in compressed sparse columns (`u32` indices), full storage.
pub(crate) struct Csc<'a> {
    pub col_ptr: &'a [u32],
    pub row_idx: &'a [u32],
    pub values: &'a [f64],
}

impl Csc<'_> {
    /// $\mathbf y = \mathbf A\mathbf x$.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for (j, &xj) in x.iter().enumerate() {
            if xj == 0.0 {
                continue;
            }
            let (a, b) = (self.col_ptr[j] as usize, self.col_ptr[j + 1] as usize);
            for k in a..b {
                y[self.row_idx[k] as usize] += self.values[k] * xj;
            }
        }
    }
}

/// What one GMRES solve did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GmresOutcome {
    /// Matrix-vector products (Arnoldi steps).
    pub iterations: usize,
    /// Whether $\|\mathbf b - \mathbf A\mathbf x\| \le$ `tol` $\|\mathbf b\|$ was reached.
    pub converged: bool,
    /// The final $\|\mathbf b - \mathbf A\mathbf x\| / \|\mathbf b\|$ (true residual).
    pub relative_residual: f64,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// Solves $\mathbf A\mathbf x = \mathbf b$ from the initial guess in `x`, with `apply(v, out)`
/// computing $\mathbf A\mathbf v$ and `precondition(v)` overwriting $\mathbf v$ with
/// $\mathbf M^{-1}\mathbf v$; restarts every `restart` iterations, at most `max_iterations` in all.
pub(crate) fn gmres(
    mut apply: impl FnMut(&[f64], &mut [f64]),
    mut precondition: impl FnMut(&mut [f64]),
    b: &[f64],
    x: &mut [f64],
    restart: usize,
    max_iterations: usize,
    tol: f64,
) -> GmresOutcome {
    let n = b.len();
    assert_eq!(x.len(), n, "one unknown per equation");
    assert!(restart >= 1, "a restart length of at least 1");
    let b_norm = norm(b);
    let mut r = vec![0.0; n];
    let mut w = vec![0.0; n];
    let residual_of = |x: &[f64],
                       r: &mut Vec<f64>,
                       w: &mut Vec<f64>,
                       apply: &mut dyn FnMut(&[f64], &mut [f64])| {
        apply(x, w);
        for i in 0..n {
            r[i] = b[i] - w[i];
        }
        norm(r)
    };
    if b_norm == 0.0 {
        x.iter_mut().for_each(|v| *v = 0.0);
        return GmresOutcome {
            iterations: 0,
            converged: true,
            relative_residual: 0.0,
        };
    }
    let mut beta = residual_of(x, &mut r, &mut w, &mut apply);
    let mut iterations = 0;
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(restart + 1);
    // Hessenberg columns (j + 2 entries each), rotations, the rotated right-hand side.
    let mut h: Vec<Vec<f64>> = Vec::with_capacity(restart);
    let (mut cs, mut sn): (Vec<f64>, Vec<f64>) =
        (Vec::with_capacity(restart), Vec::with_capacity(restart));
    let mut g = Vec::with_capacity(restart + 1);
    while beta > tol * b_norm && beta.is_finite() && iterations < max_iterations {
        basis.clear();
        h.clear();
        cs.clear();
        sn.clear();
        g.clear();
        basis.push(r.iter().map(|v| v / beta).collect());
        g.push(beta);
        let mut estimate = beta;
        while h.len() < restart && iterations < max_iterations && estimate > tol * b_norm {
            let j = h.len();
            let mut z = basis[j].clone();
            precondition(&mut z);
            apply(&z, &mut w);
            iterations += 1;
            let mut col = Vec::with_capacity(j + 2);
            for v in &basis {
                let hij = dot(&w, v);
                for (wi, vi) in w.iter_mut().zip(v) {
                    *wi -= hij * vi;
                }
                col.push(hij);
            }
            let h_next = norm(&w);
            col.push(h_next);
            for i in 0..j {
                let (a, b) = (col[i], col[i + 1]);
                col[i] = cs[i] * a + sn[i] * b;
                col[i + 1] = -sn[i] * a + cs[i] * b;
            }
            let (a, b) = (col[j], col[j + 1]);
            let d = a.hypot(b);
            let (c, s) = if d == 0.0 { (1.0, 0.0) } else { (a / d, b / d) };
            cs.push(c);
            sn.push(s);
            col[j] = d;
            col[j + 1] = 0.0;
            let gj = g[j];
            g[j] = c * gj;
            g.push(-s * gj);
            estimate = g[j + 1].abs();
            h.push(col);
            if h_next == 0.0 || !h_next.is_finite() {
                break; // happy breakdown (or a non-finite operator: the true residual tells)
            }
            basis.push(w.iter().map(|v| v / h_next).collect());
        }
        // Back substitution R y = g, then x += M⁻¹ V y.
        let k = h.len();
        let mut y = vec![0.0; k];
        for i in (0..k).rev() {
            let mut s = g[i];
            for (jj, yj) in y.iter().enumerate().skip(i + 1) {
                s -= h[jj][i] * yj;
            }
            y[i] = if h[i][i] != 0.0 { s / h[i][i] } else { 0.0 };
        }
        let mut update = vec![0.0; n];
        for (v, &yj) in basis.iter().zip(&y) {
            for (u, vi) in update.iter_mut().zip(v) {
                *u += yj * vi;
            }
        }
        precondition(&mut update);
        for (xi, ui) in x.iter_mut().zip(&update) {
            *xi += ui;
        }
        let previous = beta;
        beta = residual_of(x, &mut r, &mut w, &mut apply);
        if beta >= previous {
            break; // stagnation across a restart
        }
    }
    GmresOutcome {
        iterations,
        converged: beta <= tol * b_norm,
        relative_residual: beta / b_norm,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A non-symmetric, diagonally dominant test matrix in CSC: tridiagonal with an upper
    /// second diagonal.
    fn matrix(n: usize) -> (Vec<u32>, Vec<u32>, Vec<f64>) {
        let (mut col_ptr, mut row_idx, mut values) = (vec![0u32], Vec::new(), Vec::new());
        for j in 0..n {
            for i in j.saturating_sub(2)..(j + 2).min(n) {
                row_idx.push(i as u32);
                values.push(if i == j {
                    4.0 + (j % 3) as f64
                } else if i + 1 == j {
                    -1.3
                } else if i == j + 1 {
                    -0.4
                } else {
                    0.7
                });
            }
            col_ptr.push(row_idx.len() as u32);
        }
        (col_ptr, row_idx, values)
    }

    #[test]
    fn solves_a_nonsymmetric_system_to_the_tolerance() {
        let n = 60;
        let (cp, ri, va) = matrix(n);
        let a = Csc {
            col_ptr: &cp,
            row_idx: &ri,
            values: &va,
        };
        let x_true: Vec<f64> = (0..n).map(|i| ((i * 7) % 11) as f64 - 5.0).collect();
        let mut b = vec![0.0; n];
        a.apply(&x_true, &mut b);
        for restart in [5, 60] {
            let mut x = vec![0.0; n];
            let out = gmres(
                |v, o| a.apply(v, o),
                |_| {},
                &b,
                &mut x,
                restart,
                500,
                1e-12,
            );
            assert!(out.converged, "{out:?}");
            let mut r = vec![0.0; n];
            a.apply(&x, &mut r);
            let res = r
                .iter()
                .zip(&b)
                .map(|(p, q)| (p - q).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(res <= 1e-12 * norm(&b) * 1.0001, "{res}");
            let err = x
                .iter()
                .zip(&x_true)
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            assert!(err < 1e-9, "{err}");
        }
    }

    #[test]
    fn an_exact_preconditioner_of_a_rank_one_change_converges_in_two_iterations() {
        // A = D + u vᵀ with M = D: A M⁻¹ = I + u (D⁻¹v)ᵀ has two distinct eigenvalues.
        let n = 40;
        let d: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let u: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let v: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos()).collect();
        let apply = |x: &[f64], y: &mut [f64]| {
            let vx = dot(&v, x);
            for i in 0..n {
                y[i] = d[i] * x[i] + u[i] * vx;
            }
        };
        let b: Vec<f64> = (0..n).map(|i| 1.0 + (i % 4) as f64).collect();
        let mut x = vec![0.0; n];
        let out = gmres(
            apply,
            |z| z.iter_mut().zip(&d).for_each(|(zi, di)| *zi /= di),
            &b,
            &mut x,
            30,
            30,
            1e-12,
        );
        assert!(out.converged && out.iterations <= 2, "{out:?}");
    }

    #[test]
    fn a_zero_right_hand_side_gives_zero() {
        let mut x = vec![1.0; 3];
        let out = gmres(
            |v, o| o.copy_from_slice(v),
            |_| {},
            &[0.0; 3],
            &mut x,
            3,
            3,
            1e-10,
        );
        assert!(out.converged && out.iterations == 0 && x == vec![0.0; 3]);
    }

    #[test]
    fn gives_up_within_the_iteration_budget() {
        // A singular operator (the last row zero) with b outside its range.
        let n = 10;
        let apply = |x: &[f64], y: &mut [f64]| {
            for i in 0..n {
                y[i] = if i + 1 == n {
                    0.0
                } else {
                    x[i] + 0.5 * x[i + 1]
                };
            }
        };
        let b = vec![1.0; n];
        let mut x = vec![0.0; n];
        let out = gmres(apply, |_| {}, &b, &mut x, 4, 20, 1e-12);
        assert!(!out.converged && out.iterations <= 20, "{out:?}");
        assert!(out.relative_residual > 0.1, "{out:?}");
    }
}
