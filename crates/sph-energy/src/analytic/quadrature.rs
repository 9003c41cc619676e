//! Quadrature and spectral pieces of the linear reference: Gauss–Legendre rules, a composite rule
//! graded towards both ends of [0, H], Chebyshev–Gauss–Lobatto differentiation and
//! Clenshaw–Curtis weights.

use nalgebra::DMatrix;
use std::f64::consts::PI;

/// Gauss–Legendre nodes and weights on [-1, 1] (Newton iteration on P_n).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else { p1 };
            let pnm1 = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (z * pn - pnm1) / (z * z - 1.0);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = -z;
        x[n - 1 - i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
        w[n - 1 - i] = w[i];
    }
    (x, w)
}

/// Composite Gauss–Legendre rule on [0, h] with panels graded geometrically (ratio 1/2) towards
/// both ends down to `finest`, `per_panel` nodes each: resolves boundary layers at y = 0 and y = h.
pub fn graded_rule(h: f64, finest: f64, per_panel: usize) -> (Vec<f64>, Vec<f64>) {
    let (gx, gw) = gauss_legendre(per_panel);
    // breakpoints of [0, h/2]: 0, finest, 2 finest, ..., h/2
    let mut edges = vec![0.0];
    let mut d = finest;
    while d < 0.5 * h {
        edges.push(d);
        d *= 2.0;
    }
    edges.push(0.5 * h);
    let mut nodes = Vec::new();
    let mut weights = Vec::new();
    let mut panel = |a: f64, b: f64| {
        for (x, w) in gx.iter().zip(&gw) {
            nodes.push(0.5 * (a + b) + 0.5 * (b - a) * x);
            weights.push(0.5 * (b - a) * w);
        }
    };
    for p in edges.windows(2) {
        panel(p[0], p[1]);
    }
    for p in edges.windows(2).rev() {
        panel(h - p[1], h - p[0]);
    }
    (nodes, weights)
}

/// Chebyshev–Gauss–Lobatto nodes x_j = cos(πj/N), j = 0..N, and the differentiation matrix
/// (Trefethen, Spectral Methods in MATLAB, `cheb`), with the diagonal from the negative row sums.
pub fn chebyshev(n: usize) -> (Vec<f64>, DMatrix<f64>) {
    let x: Vec<f64> = (0..=n).map(|j| (PI * j as f64 / n as f64).cos()).collect();
    let c = |j: usize| {
        let cj = if j == 0 || j == n { 2.0 } else { 1.0 };
        if j.is_multiple_of(2) { cj } else { -cj }
    };
    let mut d = DMatrix::zeros(n + 1, n + 1);
    for i in 0..=n {
        for j in 0..=n {
            if i != j {
                d[(i, j)] = c(i) / c(j) / (x[i] - x[j]);
            }
        }
    }
    for i in 0..=n {
        let s: f64 = (0..=n).filter(|&j| j != i).map(|j| d[(i, j)]).sum();
        d[(i, i)] = -s;
    }
    (x, d)
}

/// Clenshaw–Curtis weights on [-1, 1] for the nodes of [`chebyshev`].
pub fn clenshaw_curtis(n: usize) -> Vec<f64> {
    let theta: Vec<f64> = (0..=n).map(|j| PI * j as f64 / n as f64).collect();
    let mut w = vec![0.0; n + 1];
    let mut v = vec![1.0; n - 1];
    if n.is_multiple_of(2) {
        w[0] = 1.0 / ((n * n - 1) as f64);
        w[n] = w[0];
        for k in 1..n / 2 {
            for (i, vi) in v.iter_mut().enumerate() {
                *vi -= 2.0 * (2.0 * k as f64 * theta[i + 1]).cos() / ((4 * k * k - 1) as f64);
            }
        }
        for (i, vi) in v.iter_mut().enumerate() {
            *vi -= (n as f64 * theta[i + 1]).cos() / ((n * n - 1) as f64);
        }
    } else {
        w[0] = 1.0 / ((n * n) as f64);
        w[n] = w[0];
        for k in 1..=(n - 1) / 2 {
            for (i, vi) in v.iter_mut().enumerate() {
                *vi -= 2.0 * (2.0 * k as f64 * theta[i + 1]).cos() / ((4 * k * k - 1) as f64);
            }
        }
    }
    for i in 1..n {
        w[i] = 2.0 * v[i - 1] / n as f64;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_integrate_what_they_should() {
        let (x, w) = gauss_legendre(12);
        let i: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(22)).sum();
        assert!((i - 2.0 / 23.0).abs() < 1e-14);
        // a boundary layer e^{-m(1-y)} with m = 5000 and one at the bottom
        let (y, w) = graded_rule(1.0, 2e-6, 12);
        let m = 5000.0f64;
        let i: f64 = y
            .iter()
            .zip(&w)
            .map(|(y, w)| w * (-(m * (1.0 - y))).exp())
            .sum();
        assert!((i * m - 1.0).abs() < 1e-12, "{}", i * m);
        let i: f64 = y.iter().zip(&w).map(|(y, w)| w * (-m * y).exp()).sum();
        assert!((i * m - 1.0).abs() < 1e-12);
        let n = 32;
        let (x, d) = chebyshev(n);
        let cw = clenshaw_curtis(n);
        let f: Vec<f64> = x.iter().map(|x| (2.0 * x).sin()).collect();
        for j in 0..=n {
            let df: f64 = (0..=n).map(|k| d[(j, k)] * f[k]).sum();
            assert!((df - 2.0 * (2.0 * x[j]).cos()).abs() < 1e-12);
        }
        let i: f64 = x.iter().zip(&cw).map(|(x, w)| w * x.exp()).sum();
        assert!((i - (1f64.exp() - (-1f64).exp())).abs() < 1e-14);
    }
}
