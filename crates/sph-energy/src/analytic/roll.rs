//! Linear roll of a 2D rectangular tank about a pivot on its centre line (docs/theory.md §10.7):
//! the liquid's moment about the pivot and its horizontal force for θ(t) = Re(θ̂ e^{iωt}), from
//! the linear potential solution (wall and bottom conditions on the mean walls, the free
//! surface at its mean level), each mode damped at its γ_n of eq. (10.11) if asked. The
//! potential is θ'Ψ + φ_s: Ψ meets the walls' normal velocity, φ_s the free surface.

use super::sloshing::RectTank;
use num_complex::Complex64 as C;
use std::f64::consts::PI;

/// The liquid's loads on the tank per unit θ̂ (complex, e^{iωt}): M_O/θ̂ and F_x/θ̂ (lab axes),
/// totals, and the part of each that is the wall layers' shear (eq. 10.17; zero undamped).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollLoads {
    pub moment: C,
    pub force_x: C,
    pub moment_layers: C,
    pub force_x_layers: C,
}

/// The terms of odd mode n (eq. 10.13): σ_n = (−1)^{(n−1)/2}; x_n, the sin k_n x coefficient of
/// x on the tank's breadth; A_n, the forcing of the elevation by θ''.
struct Mode {
    k: f64,
    omega: f64,
    tanh: f64,
    sigma: f64,
    x: f64,
    a: f64,
}

impl RectTank {
    fn roll_mode(&self, j: usize, z_o: f64) -> Mode {
        let n = 2 * j + 1;
        let (k, d) = (self.k(n), self.depth);
        let sigma = if j.is_multiple_of(2) { 1.0 } else { -1.0 };
        let x = 4.0 * sigma / (self.breadth * k * k);
        let tanh = (k * d).tanh();
        let sech = 1.0 / (k * d).cosh();
        Mode {
            k,
            omega: self.omega(n),
            tanh,
            sigma,
            x,
            a: x * (1.0 + k * tanh * z_o - 2.0 * sech),
        }
    }

    /// J_Ψ: the angular momentum about O of the flow θ'Ψ per unit θ' and ρ (eq. 10.15).
    fn roll_inertia(&self, z_o: f64, modes: usize) -> f64 {
        let (l, d) = (self.breadth, self.depth);
        let mut series = 0.0;
        for j in 0..modes {
            let m = self.roll_mode(j, z_o);
            series += l * m.x * m.x * 2.0 * (0.5 * m.k * d).tanh() / m.k;
        }
        // Σ L x_n² (d + z_O) summed in closed form by Parseval: Σ x_n² = L²/6
        -d * l.powi(3) / 12.0 + l * ((d + z_o).powi(3) - z_o.powi(3)) / 3.0 + series
            - l.powi(3) * (d + z_o) / 6.0
    }

    /// The loads of roll at ω about a pivot z_o above the still free surface, on the tank's
    /// centre line, over `modes` odd modes (eq. 10.13–10.16); `damped`: each mode damped at its
    /// γ_n and the Stokes layers' shear on the walls added (eq. 10.17).
    pub fn roll_loads(&self, omega: f64, z_o: f64, modes: usize, damped: bool) -> RollLoads {
        let (l, d, rho, g) = (self.breadth, self.depth, self.rho, self.g);
        let i = C::i();
        let w2 = omega * omega;
        // Σ over the modes of the angular momentum, the horizontal momentum and the elevation's
        // first moment ∫ x ζ dx, each per unit θ̂
        let (mut ang, mut lin, mut first) = (C::new(0.0, 0.0), C::new(0.0, 0.0), C::new(0.0, 0.0));
        // the slip of the walls past the potential flow, integrated over a side wall and the
        // bottom (eq. 10.17), per unit θ̂
        let (mut side, mut bottom) = (C::new(0.0, 0.0), C::new(0.0, 0.0));
        for j in 0..modes {
            let m = self.roll_mode(j, z_o);
            let gamma = if damped {
                self.decay_rate(2 * j + 1)
            } else {
                0.0
            };
            let zeta = w2 * m.a / C::new(m.omega * m.omega - w2, 2.0 * gamma * omega);
            let p = i * omega * (zeta + m.x) / (m.k * m.tanh);
            ang += 0.5 * l * p * (m.a + m.x);
            lin += p * 2.0 * m.sigma * m.tanh / m.k;
            first += 0.5 * l * zeta * m.x;
            let (half, sech) = ((0.5 * m.k * d).tanh(), 1.0 / (m.k * d).cosh());
            side -= i * omega * 2.0 * m.sigma * m.x * half / m.k + p * m.sigma * (1.0 - sech);
            bottom += (i * omega * 2.0 * m.x / m.tanh - p * m.k * sech) * 2.0 * m.sigma / m.k;
        }
        let angular = rho * (i * omega * self.roll_inertia(z_o, modes) + ang);
        let tilt = l * d * (0.5 * d + z_o) - l.powi(3) / 12.0;
        let gravity = -rho * g * (tilt + first);
        let momentum = rho * (i * omega * (l * d * (0.5 * d + z_o) - l.powi(3) / 6.0) + lin);
        // the shear on a wall sliding at ŝ past the outer flow: −ρ√(νω) e^{iπ/4} ŝ
        let (moment_layers, force_x_layers) = if damped {
            side += i * omega * l * d;
            let shear = -rho * (self.nu * omega).sqrt() * C::from_polar(1.0, 0.25 * PI);
            (shear * (l * side + (d + z_o) * bottom), shear * bottom)
        } else {
            (C::new(0.0, 0.0), C::new(0.0, 0.0))
        };
        RollLoads {
            moment: -i * omega * angular + gravity + moment_layers,
            force_x: -i * omega * momentum + force_x_layers,
            moment_layers,
            force_x_layers,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tank(depth: f64) -> RectTank {
        RectTank {
            breadth: 1.0,
            depth,
            g: 1.0,
            nu: 1e-3,
            rho: 1.0,
        }
    }

    /// J_Ψ's closed form against a midpoint quadrature of ∫∫ (x Ψ_z − (z − z_O) Ψ_x) dA, with
    /// Ψ = −x(z − z_O) + Σ b_n sin(k_n x) cosh(k_n z), b_n = −2x_n/(k_n sinh k_n d), built
    /// from its definition (walls: Ψ_x = −(z − z_O); bottom: Ψ_z = x).
    #[test]
    fn the_rotation_potentials_inertia_is_its_quadrature() {
        for (depth, z_o) in [(0.5, -0.5), (0.2, 0.3), (1.0, 0.0)] {
            let t = tank(depth);
            let modes = 150;
            let b: Vec<(f64, f64)> = (0..modes)
                .map(|j| {
                    let m = t.roll_mode(j, z_o);
                    (m.k, -2.0 * m.x / m.k)
                })
                .collect();
            let (nx, nz) = (160, 160);
            let mut sum = 0.0;
            for ix in 0..nx {
                let x = -0.5 + (ix as f64 + 0.5) / nx as f64;
                for iz in 0..nz {
                    let z = -depth + (iz as f64 + 0.5) * depth / nz as f64;
                    let (mut px, mut pz) = (-(z - z_o), -x);
                    for &(k, bn) in &b {
                        // cosh(kz)/sinh(kd) and sinh(kz)/sinh(kd) without the overflow (z ≤ 0)
                        let den = 1.0 - (-2.0 * k * depth).exp();
                        let (e1, e2) = ((k * (-z - depth)).exp(), (k * (z - depth)).exp());
                        px += bn * k * (k * x).cos() * (e1 + e2) / den;
                        pz += bn * k * (k * x).sin() * (e2 - e1) / den;
                    }
                    sum += x * pz - (z - z_o) * px;
                }
            }
            let quad = sum * depth / (nx * nz) as f64;
            let closed = t.roll_inertia(z_o, modes);
            assert!(
                (quad - closed).abs() < 2e-4 * closed.abs().max(1e-2),
                "d {depth}, z_O {z_o}: {quad} vs {closed}"
            );
        }
    }

    /// Roll about a pivot far above the tank is sway by z_O θ: F_x/(z_O θ̂) tends to the
    /// potential sway force of eq. (10.10), −M(−ω²)(1 + Σ…), below, near and above the first
    /// resonance.
    #[test]
    fn roll_about_a_far_pivot_is_sway() {
        let t = tank(0.5);
        let w1 = t.omega(1);
        for r in [0.6, 0.95, 1.4] {
            let w = r * w1;
            let z_o = 1e5;
            let f = t.roll_loads(w, z_o, 200, false).force_x / z_o;
            let (re, im) = t.force_ratio(w, 200, false);
            let sway = t.mass() * w * w * C::new(re, im);
            assert!(
                (f - sway).norm() < 1e-3 * sway.norm(),
                "ω/ω₁ {r}: {f} vs {sway}"
            );
        }
    }

    /// Slow roll: the moment is the hydrostatic one of the tilted liquid, the pendulum term of
    /// its centre of mass and the free surface's ρ g L³/12 (a ship's free-surface correction).
    #[test]
    fn slow_roll_is_hydrostatic() {
        for (depth, z_o) in [(0.5, -0.5), (0.2, 0.3)] {
            let t = tank(depth);
            let got = t.roll_loads(1e-5, z_o, 200, false).moment;
            let want = -(depth * (0.5 * depth + z_o) - 1.0 / 12.0);
            assert!(
                (got.re - want).abs() < 1e-8 && got.im == 0.0,
                "{got} vs {want}"
            );
        }
        // potential solution: real, and through the first resonance it changes sign
        let t = tank(0.5);
        let w1 = t.omega(1);
        let below = t.roll_loads(0.99 * w1, -0.5, 50, false).moment;
        let above = t.roll_loads(1.01 * w1, -0.5, 50, false).moment;
        assert!(
            below.im == 0.0 && below.re * above.re < 0.0,
            "{below} {above}"
        );
    }
}
