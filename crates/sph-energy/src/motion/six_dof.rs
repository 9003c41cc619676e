//! A 3D tank's prescribed rigid-body motion in six degrees of freedom (docs/theory.md §10, §11):
//! the pivot's surge, sway and heave (lab x, y, z) and the tank's roll φ, pitch θ and yaw ψ about
//! the pivot, right-handed about x, y and z, composed as R = R_z(ψ) R_y(θ) R_x(φ) (yaw, then
//! pitch, then roll: the naval convention). The fluid is solved in the tank frame, where the
//! motion is the body force of eq. (10.1) in three dimensions,
//!
//!   b = (Rᵀg − g) − Rᵀa_O − Ω̇ × ρ − Ω × (Ω × ρ) − 2 Ω × u,   ρ = r − r_O,
//!
//! with Ω and Ω̇ the tank's angular velocity and acceleration in tank axes:
//! Ω = (φ̇ − ψ̇ sθ, θ̇ cφ + ψ̇ sφ cθ, −θ̇ sφ + ψ̇ cφ cθ) and Ω̇ its time derivative (the derivative
//! in tank axes is the lab's: Ω × Ω = 0).

use super::Signal;
use crate::particles::Vector;

type V = Vector<3>;

fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Which degree of freedom each slot of [`SixDof::dof`] is.
pub const DOF: [&str; 6] = ["surge", "sway", "heave", "roll", "pitch", "yaw"];

/// The prescribed motion: the pivot r_O (tank coordinates) and a signal for each degree of
/// freedom in the order of [`DOF`] (absent: fixed).
#[derive(Debug, Clone, PartialEq)]
pub struct SixDof {
    pub pivot: V,
    pub dof: [Option<Signal>; 6],
}

/// The tank's motion at one instant: the pivot's displacement, velocity and acceleration (lab
/// axes), the rotation R (tank axes to lab axes), Ω and Ω̇ (tank axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics3 {
    pub x: V,
    pub v: V,
    pub a: V,
    pub r: [[f64; 3]; 3],
    pub omega: V,
    pub alpha: V,
}

/// The non-inertial frame of one evaluation, in tank axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame3 {
    pub pivot: V,
    /// Rᵀg − g: gravity turned into tank axes, less the case's g.
    pub g_turn: V,
    /// Rᵀa_O.
    pub a_pivot: V,
    /// Rᵀv_O: the pivot's lab velocity in tank axes.
    pub v_pivot: V,
    pub omega: V,
    pub alpha: V,
}

impl Frame3 {
    /// The lab velocity (tank axes) of the tank's point r: Rᵀv_O + Ω × (r − r_O).
    #[inline]
    pub fn carried(&self, r: V) -> V {
        let rho = [
            r[0] - self.pivot[0],
            r[1] - self.pivot[1],
            r[2] - self.pivot[2],
        ];
        let w = cross(self.omega, rho);
        std::array::from_fn(|k| self.v_pivot[k] + w[k])
    }

    /// The body force per unit mass beyond g at r with velocity u (module docs).
    #[inline]
    pub fn body(&self, r: V, u: V) -> V {
        let rho = [
            r[0] - self.pivot[0],
            r[1] - self.pivot[1],
            r[2] - self.pivot[2],
        ];
        let (ar, wr) = (cross(self.alpha, rho), cross(self.omega, rho));
        let (wwr, wu) = (cross(self.omega, wr), cross(self.omega, u));
        std::array::from_fn(|k| self.g_turn[k] - self.a_pivot[k] - ar[k] - wwr[k] - 2.0 * wu[k])
    }
}

impl SixDof {
    /// The longest step that resolves every signal (docs/theory.md §4.3).
    pub fn max_dt(&self) -> f64 {
        self.dof
            .iter()
            .flatten()
            .map(Signal::max_dt)
            .fold(f64::INFINITY, f64::min)
    }

    /// The kinematics at t.
    pub fn kinematics(&self, t: f64) -> Kinematics3 {
        let e = |k: usize| self.dof[k].as_ref().map_or([0.0; 3], |s| s.eval(t));
        let [sx, sy, sz, ph, th, ps] = std::array::from_fn(e);
        let (sf, cf) = ph[0].sin_cos();
        let (st, ct) = th[0].sin_cos();
        let (sp, cp) = ps[0].sin_cos();
        // R = R_z(ψ) R_y(θ) R_x(φ)
        let r = [
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ];
        let (df, dt, dp) = (ph[1], th[1], ps[1]);
        let (ddf, ddt, ddp) = (ph[2], th[2], ps[2]);
        let omega = [
            df - dp * st,
            dt * cf + dp * sf * ct,
            -dt * sf + dp * cf * ct,
        ];
        let alpha = [
            ddf - ddp * st - dp * dt * ct,
            ddt * cf - dt * df * sf + ddp * sf * ct + dp * df * cf * ct - dp * dt * sf * st,
            -ddt * sf - dt * df * cf + ddp * cf * ct - dp * df * sf * ct - dp * dt * cf * st,
        ];
        Kinematics3 {
            x: [sx[0], sy[0], sz[0]],
            v: [sx[1], sy[1], sz[1]],
            a: [sx[2], sy[2], sz[2]],
            r,
            omega,
            alpha,
        }
    }

    /// The tank's point r (tank coordinates) in the lab at t: r_O + x_O(t) + R (r − r_O).
    pub fn lab_position(&self, k: &Kinematics3, r: V) -> V {
        let rho = [
            r[0] - self.pivot[0],
            r[1] - self.pivot[1],
            r[2] - self.pivot[2],
        ];
        std::array::from_fn(|i| {
            self.pivot[i] + k.x[i] + (0..3).map(|j| k.r[i][j] * rho[j]).sum::<f64>()
        })
    }

    /// The frame at t for the case's gravity g (lab axes).
    pub fn frame(&self, t: f64, g: V) -> Frame3 {
        let k = self.kinematics(t);
        // Rᵀ v: lab axes into tank axes
        let rt = |v: V| -> V { std::array::from_fn(|i| (0..3).map(|j| k.r[j][i] * v[j]).sum()) };
        let gt = rt(g);
        Frame3 {
            pivot: self.pivot,
            g_turn: std::array::from_fn(|i| gt[i] - g[i]),
            a_pivot: rt(k.a),
            v_pivot: rt(k.v),
            omega: k.omega,
            alpha: k.alpha,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ω and Ω̇ from the Euler angles against the rotation itself: Rᵀ Ṙ = [Ω]× (finite
    /// differences of R), and Ω̇ against finite differences of Ω, at a motion in all three angles.
    #[test]
    fn the_angular_velocity_is_the_rotation_s_own() {
        let m = SixDof {
            pivot: [0.0; 3],
            dof: [
                None,
                None,
                None,
                Some(Signal::harmonic(0.3, 2.0, 0.1, 0.0)),
                Some(Signal::harmonic(0.2, 3.0, 0.7, 0.0)),
                Some(Signal::harmonic(0.4, 1.3, 1.1, 0.0)),
            ],
        };
        let (t, h) = (0.37, 1e-6);
        let (k0, km, kp) = (m.kinematics(t), m.kinematics(t - h), m.kinematics(t + h));
        // Rᵀ (R(t+h) − R(t−h))/2h = [Ω]×
        let w: [[f64; 3]; 3] = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                (0..3)
                    .map(|l| k0.r[l][i] * (kp.r[l][j] - km.r[l][j]) / (2.0 * h))
                    .sum()
            })
        });
        let omega = [w[2][1], w[0][2], w[1][0]];
        for a in 0..3 {
            assert!(
                (omega[a] - k0.omega[a]).abs() < 1e-8,
                "{omega:?} {:?}",
                k0.omega
            );
            let fd = (kp.omega[a] - km.omega[a]) / (2.0 * h);
            assert!((fd - k0.alpha[a]).abs() < 1e-7, "{fd} {:?}", k0.alpha);
        }
        // the carried velocity is the lab velocity of the tank's point, in tank axes
        let r = [0.3, -0.2, 0.5];
        let lab = |k: &Kinematics3| m.lab_position(k, r);
        let (a, b) = (lab(&km), lab(&kp));
        let v_lab: V = std::array::from_fn(|i| (b[i] - a[i]) / (2.0 * h));
        let c = m.frame(t, [0.0, 0.0, -9.81]).carried(r);
        let c_lab: V = std::array::from_fn(|i| (0..3).map(|j| k0.r[i][j] * c[j]).sum());
        for a in 0..3 {
            assert!((c_lab[a] - v_lab[a]).abs() < 1e-7, "{c_lab:?} {v_lab:?}");
        }
        // a rotation: RᵀR = I
        for i in 0..3 {
            for j in 0..3 {
                let d: f64 = (0..3).map(|l| k0.r[l][i] * k0.r[l][j]).sum();
                assert!((d - f64::from(u8::from(i == j))).abs() < 1e-14);
            }
        }
    }

    /// A tank pitched by a constant θ (right-handed about y) sees gravity in its axes as
    /// |g| (sin θ, 0, −cos θ), and no other body force.
    #[test]
    fn a_pitched_tank_sees_gravity_turned() {
        let theta = 0.1f64;
        let m = SixDof {
            pivot: [0.0; 3],
            dof: [
                None,
                None,
                None,
                None,
                Some(Signal::Series(super::super::Spline::new(&[
                    [0.0, theta],
                    [1.0, theta],
                ]))),
                None,
            ],
        };
        let g = [0.0, 0.0, -9.81];
        let f = m.frame(0.5, g);
        let app: V = std::array::from_fn(|k| g[k] + f.body([0.3, 0.2, 0.1], [0.0; 3])[k]);
        assert!((app[0] - 9.81 * theta.sin()).abs() < 1e-12, "{app:?}");
        assert!((app[2] + 9.81 * theta.cos()).abs() < 1e-12, "{app:?}");
        assert_eq!(app[1], 0.0);
    }
}
