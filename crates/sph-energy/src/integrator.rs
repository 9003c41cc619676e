//! Classical fourth-order Runge–Kutta on (r, u, ρ, e) and on the power accumulators (docs/theory.md §4.2), with the time-step rule of docs/theory.md §4.3.

use crate::motion::{RigState, TankSample, rotate};
use crate::neighbours::NeighbourError;
use crate::parallel;
use crate::particles::{Accumulators, State, Vec2};
use crate::scheme::{ParticleRates, Powers, Scheme, Workspace};

/// The weighted sums of the RK4 stages' rates of one particle: Σ w_s (u_s, a_s, Dρ_s/Dt, ė_s).
#[derive(Debug, Clone, Copy, Default)]
struct StageSums {
    pos: Vec2,
    vel: Vec2,
    rho: f64,
    e: f64,
}

impl StageSums {
    #[inline]
    fn add(&mut self, w: f64, v: Vec2, r: &ParticleRates) {
        self.pos[0] += w * v[0];
        self.pos[1] += w * v[1];
        self.vel[0] += w * r.acc[0];
        self.vel[1] += w * r.acc[1];
        self.rho += w * r.drho;
        self.e += w * r.de;
    }
}

/// acc += w · p, term by term.
fn axpy(acc: &mut Accumulators, w: f64, p: &Powers) {
    acc.de_db += w * p.p_db;
    acc.de_visc_wall += w * p.p_visc_wall;
    acc.de_wall += w * p.p_wall;
    acc.de_c += w * p.p_c;
    acc.de_delta += w * p.p_delta;
    acc.de_ext += w * p.p_ext;
    acc.de_tank += w * p.p_tank;
    acc.de_rig += w * p.p_rig;
}

/// One evaluation of the right-hand side at time `t` (the structure at `rig`): the scheme's
/// rates and powers, and for a moving tank its body force added stage by stage (eq. 10.1) with
/// what the tank feels. With a rig, the structure's acceleration comes from the fluid's force of
/// this very evaluation (which the body force does not change, eq. 10.3), so the coupling is
/// explicit within each RK4 stage.
#[allow(clippy::too_many_arguments)]
pub fn evaluate(
    scheme: &Scheme,
    ws: &mut Workspace,
    pos: &[Vec2],
    vel: &[Vec2],
    rho: &[f64],
    mass: &[f64],
    t: f64,
    rig: RigState,
) -> Result<(Powers, Option<TankSample>), NeighbourError> {
    // the walls feel the frame's apparent gravity (docs/theory.md §10.1); a rig's from its
    // last evaluated acceleration `rig.a` (§10.4)
    let mut pw = scheme.rhs_in_frame(ws, pos, vel, rho, mass, scheme.wall_frame(t, rig))?;
    let Some(tank) = scheme.tank.as_ref() else {
        return Ok((pw, None));
    };
    let k0 = tank.kinematics(t, rig, [0.0; 2]);
    let kin = match tank.rig() {
        Some(_) => {
            let f = rotate(k0.theta, pw.wall_force);
            tank.kinematics(t, rig, [-f[0], -f[1]])
        }
        None => k0,
    };
    let frame = tank.frame(&kin, scheme.physics.gravity);
    if !frame.is_rest() {
        scheme.apply_frame(ws, &frame, &mut pw);
    }
    let p_rig = tank.rig().map_or(0.0, |r| r.power(t, rig));
    let s = TankSample::new(tank, kin, pw.wall_force, pw.wall_moment, pw.p_ext, p_rig);
    pw.p_tank = s.p_tank;
    pw.p_rig = p_rig;
    Ok((pw, Some(s)))
}

/// Courant numbers of the time-step rule (docs/theory.md §4.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeStepControl {
    /// C_a in Δt ≤ C_a h/(c0 + max|u|); default 1.5.
    pub courant_acoustic: f64,
    /// C_ν in Δt ≤ C_ν h²/ν; default 0.125.
    pub courant_viscous: f64,
    /// C_f in Δt ≤ C_f √(h/max|a|); default 0.25.
    pub courant_force: f64,
    /// The longest step that resolves a moving tank's motion (`Tank::max_dt`), infinite
    /// without one.
    pub max_dt: f64,
}

/// C_δ in Δt ≤ C_δ h/(δ c0), the explicit limit of δ-SPH's density diffusion (coefficient δ h c0,
/// docs/theory.md §0.4 and §4.3): a still tank with dummy walls blew up for δ·C_a ≥ 0.5 and held
/// at 0.45 and below (δ = 0.3–1, C_a = 0.5–1.5); 0.4 keeps a margin. It binds only above
/// δ = C_δ/C_a = 0.27 at the default C_a.
pub const COURANT_DELTA: f64 = 0.4;

/// Steps per shortest period of a tank's motion (docs/theory.md §4.3): RK4's phase error of an
/// oscillator is (ωΔt)⁵/120 a step, 3e-7 a period at 50 steps.
pub const MOTION_STEPS: f64 = 50.0;

/// C_w in Δt ≤ C_w d/v_n for a particle closing on a dummy wall (docs/theory.md §4.3): a step
/// carries it at most a quarter of its distance to the wall.
pub const COURANT_WALL: f64 = 0.25;

impl Default for TimeStepControl {
    fn default() -> Self {
        Self {
            courant_acoustic: 1.5,
            courant_viscous: 0.125,
            courant_force: 0.25,
            max_dt: f64::INFINITY,
        }
    }
}

impl TimeStepControl {
    /// Δt = min(C_a h/(c0 + max|u|), C_ν h²/ν, C_f √(h/max|a|), C_w / max(v_n/d), max_dt)
    /// (docs/theory.md §4.3; C_w only with dummy walls, `max_approach` = max v_n/d; max_dt
    /// that of a moving tank's motion).
    pub fn dt(
        &self,
        h: f64,
        c0: f64,
        nu: f64,
        max_speed: f64,
        max_acc: f64,
        max_approach: f64,
    ) -> f64 {
        let mut dt = self.courant_acoustic * h / (c0 + max_speed);
        if max_approach > 0.0 {
            dt = dt.min(COURANT_WALL / max_approach);
        }
        if nu > 0.0 {
            dt = dt.min(self.courant_viscous * h * h / nu);
        }
        if max_acc > 0.0 {
            dt = dt.min(self.courant_force * (h / max_acc).sqrt());
        }
        dt.min(self.max_dt)
    }
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    pub dt: f64,
    /// Powers at the start of the step (first stage).
    pub powers: Powers,
    /// Ordered fluid-neighbour pairs summed over the four stages.
    pub pairs: u64,
    /// What a moving tank felt at the start of the step (first stage).
    pub tank: Option<TankSample>,
}

/// RK4 stepper with its stage buffers (reused; no allocation in the step once warmed up).
#[derive(Debug)]
pub struct Rk4 {
    /// Keep the pool's other threads waiting for work through each step
    /// ([`parallel::keep_awake`]), so that no pass waits for a sleeping thread to wake; turn it
    /// off where the threads share their cores with other work.
    pub keep_awake: bool,
    stage_pos: Vec<Vec2>,
    stage_vel: Vec<Vec2>,
    stage_rho: Vec<f64>,
    sums: Vec<StageSums>,
}

impl Default for Rk4 {
    fn default() -> Self {
        Self::new(true)
    }
}

impl Rk4 {
    /// A stepper; `keep_awake` as [`Rk4::keep_awake`].
    pub fn new(keep_awake: bool) -> Self {
        Self {
            keep_awake,
            stage_pos: Vec::new(),
            stage_vel: Vec::new(),
            stage_rho: Vec::new(),
            sums: Vec::new(),
        }
    }

    /// Advance `state` by one step. `dt_max` is the time left to the next output time: the step
    /// is the rule's Δt shortened so that equal steps land exactly on it.
    pub fn step(
        &mut self,
        scheme: &Scheme,
        ws: &mut Workspace,
        state: &mut State,
        ctl: &TimeStepControl,
        dt_max: f64,
    ) -> Result<StepInfo, NeighbourError> {
        if self.keep_awake {
            parallel::keep_awake(|| self.step_awake(scheme, ws, state, ctl, dt_max))
        } else {
            self.step_awake(scheme, ws, state, ctl, dt_max)
        }
    }

    fn step_awake(
        &mut self,
        scheme: &Scheme,
        ws: &mut Workspace,
        state: &mut State,
        ctl: &TimeStepControl,
        dt_max: f64,
    ) -> Result<StepInfo, NeighbourError> {
        let n = state.len();
        let nu = scheme.physics.mu / scheme.physics.rho0;
        // Stage 1 at t_n.
        let (t0, rig0) = (state.t, state.rig);
        let (p1, tank1) = evaluate(
            scheme,
            ws,
            &state.pos,
            &state.vel,
            &state.rho,
            &state.mass,
            t0,
            rig0,
        )?;
        let rig_accel = |s: &Option<TankSample>| s.map_or(0.0, |s| s.kin.a[0]);
        // the structure's last stage rates (Ẋ_s, Ẍ_s) and their RK4 sum Σ w_s (Ẋ_s, Ẍ_s)
        let mut rig_k = [rig0.v, rig_accel(&tank1)];
        let mut rig_sum = rig_k;
        let dt_rule = ctl.dt(
            scheme.kernel.h,
            scheme.physics.c0,
            nu,
            p1.max_speed,
            p1.max_acc,
            p1.max_approach,
        );
        // Land on t_n + dt_max in equal steps no longer than the rule allows.
        let dt = if !dt_max.is_finite() {
            dt_rule
        } else if dt_rule >= dt_max {
            dt_max
        } else {
            dt_max / (dt_max / dt_rule).ceil()
        };
        let mut acc_sum = Accumulators::default();
        axpy(&mut acc_sum, 1.0, &p1);
        let mut pairs = p1.pairs;

        // Stages 2-4: y_s = y_n + c_s dt k_{s-1}, with weights 2, 2, 1 (classical RK4); k_1 enters
        // the sums with weight 1. Each pass over the particles adds the last stage's rates to the
        // sums and forms the next stage (element-wise, in chunks cut into runs per thread, see `parallel::for_each_balanced`).
        self.sums.clear();
        self.sums.resize(n, StageSums::default());
        self.stage_vel.clear();
        self.stage_vel.extend_from_slice(&state.vel);
        self.stage_pos.resize(n, [0.0; 2]);
        self.stage_rho.resize(n, 0.0);
        let mut w_prev = 1.0;
        for (c, w) in [(0.5, 2.0), (0.5, 2.0), (1.0, 1.0)] {
            let cdt = c * dt;
            let (ws_r, st) = (&*ws, &*state);
            let ch = parallel::chunk_len(n);
            let parts: Vec<_> = self
                .stage_pos
                .chunks_mut(ch)
                .zip(self.stage_vel.chunks_mut(ch))
                .zip(self.stage_rho.chunks_mut(ch))
                .zip(self.sums.chunks_mut(ch))
                .enumerate()
                .collect();
            parallel::for_each_balanced(
                parts,
                |p| p.1.0.0.0.len(),
                |(b, (((sp, sv), sr), sums))| {
                    for t in 0..sp.len() {
                        let i = b * ch + t;
                        let r = ws_r.rate(i);
                        let v_prev = sv[t];
                        sums[t].add(w_prev, v_prev, r);
                        sp[t] = [
                            st.pos[i][0] + cdt * v_prev[0],
                            st.pos[i][1] + cdt * v_prev[1],
                        ];
                        sv[t] = [st.vel[i][0] + cdt * r.acc[0], st.vel[i][1] + cdt * r.acc[1]];
                        sr[t] = st.rho[i] + cdt * r.drho;
                    }
                },
            );
            let rig_s = RigState {
                x: rig0.x + cdt * rig_k[0],
                v: rig0.v + cdt * rig_k[1],
                a: rig_k[1],
            };
            let (ps, ts) = evaluate(
                scheme,
                ws,
                &self.stage_pos,
                &self.stage_vel,
                &self.stage_rho,
                &state.mass,
                t0 + cdt,
                rig_s,
            )?;
            rig_k = [rig_s.v, rig_accel(&ts)];
            rig_sum = [rig_sum[0] + w * rig_k[0], rig_sum[1] + w * rig_k[1]];
            axpy(&mut acc_sum, w, &ps);
            pairs += ps.pairs;
            w_prev = w;
        }
        // y_{n+1} = y_n + dt/6 (k1 + 2 k2 + 2 k3 + k4), with k4 added to the sums here
        let h6 = dt / 6.0;
        let (ws_r, sv) = (&*ws, &self.stage_vel);
        let ch = parallel::chunk_len(n);
        let parts: Vec<_> = state
            .pos
            .chunks_mut(ch)
            .zip(state.vel.chunks_mut(ch))
            .zip(state.rho.chunks_mut(ch))
            .zip(state.e.chunks_mut(ch))
            .zip(self.sums.chunks_mut(ch))
            .enumerate()
            .collect();
        parallel::for_each_balanced(
            parts,
            |p| p.1.1.len(),
            |(b, ((((pos, vel), rho), e), sums))| {
                for t in 0..pos.len() {
                    let i = b * ch + t;
                    let s = &mut sums[t];
                    s.add(w_prev, sv[i], ws_r.rate(i));
                    pos[t][0] += h6 * s.pos[0];
                    pos[t][1] += h6 * s.pos[1];
                    vel[t][0] += h6 * s.vel[0];
                    vel[t][1] += h6 * s.vel[1];
                    rho[t] += h6 * s.rho;
                    e[t] += h6 * s.e;
                }
            },
        );
        axpy(
            &mut state.acc,
            h6,
            &Powers {
                p_c: acc_sum.de_c,
                p_db: acc_sum.de_db,
                p_visc_wall: acc_sum.de_visc_wall,
                p_wall: acc_sum.de_wall,
                p_delta: acc_sum.de_delta,
                p_ext: acc_sum.de_ext,
                p_tank: acc_sum.de_tank,
                p_rig: acc_sum.de_rig,
                ..Powers::default()
            },
        );
        if scheme.tank.as_ref().is_some_and(|t| t.rig().is_some()) {
            state.rig = RigState {
                x: rig0.x + h6 * rig_sum[0],
                v: rig0.v + h6 * rig_sum[1],
                a: rig_k[1],
            };
        }
        state.t += dt;
        Ok(StepInfo {
            dt,
            powers: p1,
            pairs,
            tank: tank1,
        })
    }
}
