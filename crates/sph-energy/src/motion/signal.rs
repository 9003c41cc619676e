//! One prescribed degree of freedom s(t) with its first two derivatives: a harmonic with a
//! smooth ramp, or a time series through a natural cubic spline (continuous to the second
//! derivative, so the body force it gives has no jumps).

use std::f64::consts::PI;

/// A natural cubic spline: knots, values and second derivatives.
#[derive(Debug, Clone, PartialEq)]
pub struct Spline {
    t: Vec<f64>,
    s: Vec<f64>,
    m: Vec<f64>,
}

impl Spline {
    /// The natural spline (s'' = 0 at both ends) through the points: the tridiagonal system of
    /// the second derivatives solved by the Thomas algorithm.
    pub fn new(pts: &[[f64; 2]]) -> Spline {
        let n = pts.len();
        let t: Vec<f64> = pts.iter().map(|p| p[0]).collect();
        let s: Vec<f64> = pts.iter().map(|p| p[1]).collect();
        let mut m = vec![0.0; n];
        if n > 2 {
            let (mut c, mut d) = (vec![0.0; n], vec![0.0; n]);
            for i in 1..n - 1 {
                let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
                let rhs = 6.0 * ((s[i + 1] - s[i]) / h1 - (s[i] - s[i - 1]) / h0);
                let (a, b, cc) = (h0, 2.0 * (h0 + h1), h1);
                let den = b - a * c[i - 1];
                c[i] = cc / den;
                d[i] = (rhs - a * d[i - 1]) / den;
            }
            for i in (1..n - 1).rev() {
                m[i] = d[i] - c[i] * m[i + 1];
            }
        }
        Spline { t, s, m }
    }

    /// [s, s', s''] at t; outside the knots the spline goes on straight (s'' = 0 at its ends),
    /// so that s and s' have no jump anywhere: a jump of the tank's velocity would be an
    /// impulse that the body force cannot carry.
    pub fn eval(&self, t: f64) -> [f64; 3] {
        let n = self.t.len();
        let (t0, t1) = (self.t[0], self.t[n - 1]);
        if t < t0 || t > t1 {
            let e = if t < t0 { t0 } else { t1 };
            let [s, ds, _] = self.eval(e);
            return [s + ds * (t - e), ds, 0.0];
        }
        let i = self.t.partition_point(|&x| x <= t).clamp(1, n - 1) - 1;
        let h = self.t[i + 1] - self.t[i];
        let (a, b) = ((self.t[i + 1] - t) / h, (t - self.t[i]) / h);
        let (m0, m1, s0, s1) = (self.m[i], self.m[i + 1], self.s[i], self.s[i + 1]);
        let s = a * s0 + b * s1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let ds = (s1 - s0) / h + (-(3.0 * a * a - 1.0) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
        let dds = a * m0 + b * m1;
        [s, ds, dds]
    }
}

/// A signal ready to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub enum Signal {
    Harmonic {
        amplitude: f64,
        omega: f64,
        phase: f64,
        ramp: f64,
    },
    Series(Spline),
}

impl Signal {
    /// The longest time step that resolves the signal (docs/theory.md §4.3): a fiftieth of a
    /// harmonic's period (`integrator::MOTION_STEPS`), a series' shortest knot interval (its
    /// third derivative jumps at the knots, so a step never spans one whole interval).
    pub fn max_dt(&self) -> f64 {
        match self {
            Signal::Harmonic { omega, .. } => 2.0 * PI / omega / super::MOTION_STEPS,
            Signal::Series(sp) => {
                sp.t.windows(2)
                    .map(|w| w[1] - w[0])
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }

    /// A ramped harmonic A r(t) sin(ω t + φ).
    pub fn harmonic(amplitude: f64, omega: f64, phase: f64, ramp: f64) -> Signal {
        Signal::Harmonic {
            amplitude,
            omega,
            phase,
            ramp,
        }
    }

    /// [s, ṡ, s̈] at t.
    pub fn eval(&self, t: f64) -> [f64; 3] {
        match self {
            Signal::Harmonic {
                amplitude,
                omega,
                phase,
                ramp,
            } => {
                let (r, dr, ddr) = if *ramp > 0.0 && t < *ramp {
                    // r(τ) = τ − sin(2πτ)/2π, τ = t/T_r: r' and r'' vanish at both ends, so the
                    // acceleration has no jump where the ramp ends
                    let tau = t / ramp;
                    let (s, c) = (2.0 * PI * tau).sin_cos();
                    (
                        tau - s / (2.0 * PI),
                        (1.0 - c) / ramp,
                        2.0 * PI * s / (ramp * ramp),
                    )
                } else {
                    (1.0, 0.0, 0.0)
                };
                let (s, c) = (omega * t + phase).sin_cos();
                let a = *amplitude;
                [
                    a * r * s,
                    a * (dr * s + r * omega * c),
                    a * (ddr * s + 2.0 * dr * omega * c - r * omega * omega * s),
                ]
            }
            Signal::Series(sp) => sp.eval(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramped_harmonic_derivatives_match_finite_differences() {
        let s = Signal::harmonic(0.3, 2.0, 0.5, 1.5);
        let h = 1e-5;
        for &t in &[0.2, 0.9, 1.49, 2.3] {
            let (a, b, c) = (s.eval(t - h), s.eval(t), s.eval(t + h));
            assert!(((c[0] - a[0]) / (2.0 * h) - b[1]).abs() < 1e-8);
            assert!(((c[1] - a[1]) / (2.0 * h) - b[2]).abs() < 1e-7);
        }
        // the tank starts from rest, and the acceleration is continuous where the ramp ends
        assert_eq!(s.eval(0.0), [0.0, 0.0, 0.0]);
        let (a, b) = (s.eval(1.5 - 1e-12), s.eval(1.5 + 1e-12));
        assert!((a[2] - b[2]).abs() < 1e-9, "{} {}", a[2], b[2]);
    }

    #[test]
    fn spline_of_a_sine_converges_at_fourth_order() {
        // sin on [0, π] has s'' = 0 at both ends, as a natural spline assumes: the error
        // falls as h⁴
        let err = |n: usize| {
            let pts: Vec<[f64; 2]> = (0..=n)
                .map(|k| {
                    let t = k as f64 * PI / n as f64;
                    [t, t.sin()]
                })
                .collect();
            let sp = Spline::new(&pts);
            (0..=1000)
                .map(|k| {
                    let t = k as f64 * PI / 1000.0;
                    (sp.eval(t)[0] - t.sin()).abs()
                })
                .fold(0.0, f64::max)
        };
        // its derivatives are those of its values
        let pts: Vec<[f64; 2]> = (0..=30)
            .map(|k| [k as f64 * 0.1, (0.1 * k as f64).sin()])
            .collect();
        let sp = Spline::new(&pts);
        let h = 1e-6;
        for &t in &[0.05, 0.77, 1.5, 2.93] {
            let (a, b, c) = (sp.eval(t - h), sp.eval(t), sp.eval(t + h));
            assert!(((c[0] - a[0]) / (2.0 * h) - b[1]).abs() < 1e-6, "s' at {t}");
            assert!(
                ((c[1] - a[1]) / (2.0 * h) - b[2]).abs() < 1e-5,
                "s'' at {t}"
            );
        }
        let (e1, e2) = (err(20), err(40));
        let order = (e1 / e2).log2();
        assert!(order > 3.5, "order {order} ({e1:e}, {e2:e})");
    }
}
