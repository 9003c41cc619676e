//! Classical fourth-order Runge–Kutta on (r, u, ρ, e) and on the power accumulators (docs/theory.md §4.2), with the time-step rule of docs/theory.md §4.3.

use crate::ledger::Budget;
use crate::motion::TankSample;
use crate::neighbours::NeighbourError;
use crate::parallel;
use crate::particles::{DIM, RigState, State, Vec2};
use crate::scheme::{Powers, Scheme, Workspace};

mod cpu;
pub mod dist;
pub mod nd;

pub use cpu::Cpu;
use cpu::StageBuffers;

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
    // a rig driven by the liquid's load with the walls of this evaluation
    let kin = tank.driven_kinematics(t, rig, pw.wall_force, pw.wall_moment, 1.0);
    let frame = tank.frame(&kin, scheme.physics.gravity);
    if !frame.is_rest() {
        scheme.apply_frame(ws, &frame, &mut pw);
    }
    let p_rig = tank.rig().map_or(0.0, |r| r.power(t, rig));
    let s = TankSample::new(
        tank,
        kin,
        pw.wall_force,
        pw.wall_moment,
        pw.budget.ext,
        p_rig,
    );
    pw.budget.tank = s.p_tank;
    pw.budget.rig = p_rig;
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

/// C_F in Δt ≤ C_F/λ for the faces' friction −λu (docs/theory.md §3.6): RK4 is stable to
/// λΔt = 2.78; at 0.25 a step's relative error in the decay is (λΔt)⁵/120 ≈ 8e-6.
pub const COURANT_FACES: f64 = 0.25;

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
        let limits = self.limits(h, c0, nu, max_speed, max_acc, max_approach);
        limits.iter().fold(f64::INFINITY, |dt, l| dt.min(l.0))
    }

    /// The rule's limits, each with its name (infinite where it does not apply): the acoustic,
    /// the dummy walls', the viscous, the force limit and the fixed one (a tank's motion, δ-SPH).
    pub fn limits(
        &self,
        h: f64,
        c0: f64,
        nu: f64,
        max_speed: f64,
        max_acc: f64,
        max_approach: f64,
    ) -> [(f64, &'static str); 5] {
        let when = |on: bool, v: f64| if on { v } else { f64::INFINITY };
        [
            (
                self.courant_acoustic * h / (c0 + max_speed),
                "acoustic limit C_a h/(c0 + max|u|)",
            ),
            (
                when(max_approach > 0.0, COURANT_WALL / max_approach),
                "dummy walls' limit C_w d/v_n",
            ),
            (
                when(nu > 0.0, self.courant_viscous * h * h / nu),
                "viscous limit C_ν h²/ν",
            ),
            (
                when(max_acc > 0.0, self.courant_force * (h / max_acc).sqrt()),
                "force limit C_f √(h/max|a|)",
            ),
            (
                self.max_dt,
                "the tank motion's or δ-SPH's limit (docs/theory.md §4.3)",
            ),
        ]
    }

    /// The longest step the rule can give (the fluid at rest, no force), with the limit that
    /// binds: what a case's step count is checked against before it runs.
    pub fn longest(&self, h: f64, c0: f64, nu: f64) -> (f64, &'static str) {
        self.limits(h, c0, nu, 0.0, 0.0, 0.0)
            .into_iter()
            .fold((f64::INFINITY, ""), |a, l| if l.0 < a.0 { l } else { a })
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

/// The structure's acceleration of an evaluation (0 without a tank).
fn rig_accel(s: &Option<TankSample>) -> f64 {
    s.map_or(0.0, |s| s.rig_a)
}

/// What the RK4 step needs of the scheme, whatever the dimension and the backend: the scales of
/// the time-step rule and whether a structure is advanced with the fluid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRule {
    /// Smoothing length h.
    pub h: f64,
    /// Sound speed c0.
    pub c0: f64,
    /// Kinematic viscosity ν.
    pub nu: f64,
    /// A tank on a rig: its state advanced by the same stages.
    pub rig: bool,
}

impl StepRule {
    /// The rule of `scheme`.
    pub fn of(scheme: &Scheme) -> Self {
        Self {
            h: scheme.kernel.h,
            c0: scheme.physics.c0,
            nu: scheme.physics.nu(),
            rig: scheme.tank.as_ref().is_some_and(|t| t.rig().is_some()),
        }
    }
}

/// The step: the rule's Δt from the first stage's maxima, shortened so that equal steps land
/// exactly on t_n + dt_max.
fn step_length(rule: &StepRule, ctl: &TimeStepControl, p1: &Powers, dt_max: f64) -> f64 {
    let dt_rule = ctl.dt(
        rule.h,
        rule.c0,
        rule.nu,
        p1.max_speed,
        p1.max_acc,
        p1.max_approach,
    );
    if !dt_max.is_finite() {
        dt_rule
    } else if dt_rule >= dt_max {
        dt_max
    } else {
        dt_max / (dt_max / dt_rule).ceil()
    }
}

/// What the integrator needs from where the particles' arithmetic runs (docs/architecture.md,
/// "the backend seam"), in `D` dimensions: the backend holds the scheme, the stage particles, the
/// rates of its last evaluation and the stage sums; the integrator keeps the step's scalars (Δt,
/// the ledger's Σ w_s P_s, the structure's stages). [`Cpu`] is the CPU implementation in 2D;
/// another (a GPU's, a distributed one, a 3D scheme's) implements the same three calls and must
/// give the same bits: the element-wise updates in the order written, the powers reduced in a
/// fixed order whatever the thread count (the scheme's `Reduction::Ordered`). `tests/backend.rs`
/// holds a second, plain implementation held to that.
pub trait Backend<const D: usize = DIM> {
    /// k_1: the right-hand side at `state` itself (its time and structure).
    fn first_stage(
        &mut self,
        state: &State<D>,
    ) -> Result<(Powers, Option<TankSample>), NeighbourError>;

    /// Add the last stage's rates to the sums with weight `w_prev`, form the stage
    /// y_s = y_n + `cdt` k_{s−1}, and evaluate k_s there at time `t` with the structure at `rig`.
    fn next_stage(
        &mut self,
        state: &State<D>,
        cdt: f64,
        w_prev: f64,
        t: f64,
        rig: RigState,
    ) -> Result<(Powers, Option<TankSample>), NeighbourError>;

    /// y_{n+1} = y_n + `h6` Σ_s w_s k_s, the last stage's rates taken with weight `w_last`.
    fn combine(&mut self, state: &mut State<D>, h6: f64, w_last: f64);
}

/// RK4 stepper with its stage buffers (reused; no allocation in the step once warmed up).
#[derive(Debug)]
pub struct Rk4 {
    /// Keep the pool's other threads waiting for work through each step
    /// ([`parallel::keep_awake`]), so that no pass waits for a sleeping thread to wake; turn it
    /// off where the threads share their cores with other work.
    pub keep_awake: bool,
    stages: StageBuffers,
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
            stages: StageBuffers::default(),
        }
    }

    /// Advance `state` by one step on the CPU, `ws` the scheme's workspace. `dt_max` is the time
    /// left to the next output time: the step is the rule's Δt shortened so that equal steps
    /// land exactly on it.
    pub fn step(
        &mut self,
        scheme: &Scheme,
        ws: &mut Workspace,
        state: &mut State,
        ctl: &TimeStepControl,
        dt_max: f64,
    ) -> Result<StepInfo, NeighbourError> {
        let mut cpu = Cpu {
            scheme,
            ws,
            stages: &mut self.stages,
        };
        let rule = StepRule::of(scheme);
        if self.keep_awake {
            parallel::keep_awake(|| step_on(&mut cpu, &rule, state, ctl, dt_max))
        } else {
            step_on(&mut cpu, &rule, state, ctl, dt_max)
        }
    }
}

/// One classical RK4 step of `state` on `backend` (docs/theory.md §4.2): four evaluations with
/// weights 1, 2, 2, 1 over 6, the ledger's integrals and the structure advanced by the same
/// stages; written once for any dimension `D`.
pub fn step_on<const D: usize, B: Backend<D>>(
    backend: &mut B,
    rule: &StepRule,
    state: &mut State<D>,
    ctl: &TimeStepControl,
    dt_max: f64,
) -> Result<StepInfo, NeighbourError> {
    // Stage 1 at t_n.
    let (t0, rig0) = (state.t, state.rig);
    let (p1, tank1) = backend.first_stage(state)?;
    let dt = step_length(rule, ctl, &p1, dt_max);
    // the ledger's Σ w_s P_s, the structure's last stage rates (Ẋ_s, Ẍ_s) and their RK4 sum
    let mut acc = Budget::default();
    acc.axpy(1.0, &p1.budget);
    let mut rig_k = [rig0.v, rig_accel(&tank1)];
    let mut rig_sum = rig_k;
    let mut pairs = p1.pairs;
    // Stages 2-4: y_s = y_n + c_s dt k_{s-1}, with weights 2, 2, 1; k_1 enters the sums with
    // weight 1.
    let mut w_prev = 1.0;
    for (c, w) in [(0.5, 2.0), (0.5, 2.0), (1.0, 1.0)] {
        let cdt = c * dt;
        let rig_s = RigState {
            x: rig0.x + cdt * rig_k[0],
            v: rig0.v + cdt * rig_k[1],
            a: rig_k[1],
        };
        let (ps, ts) = backend.next_stage(state, cdt, w_prev, t0 + cdt, rig_s)?;
        rig_k = [rig_s.v, rig_accel(&ts)];
        rig_sum = [rig_sum[0] + w * rig_k[0], rig_sum[1] + w * rig_k[1]];
        acc.axpy(w, &ps.budget);
        pairs += ps.pairs;
        w_prev = w;
    }
    // y_{n+1} = y_n + dt/6 (k1 + 2 k2 + 2 k3 + k4)
    let h6 = dt / 6.0;
    backend.combine(state, h6, w_prev);
    state.acc.axpy(h6, &acc);
    if rule.rig {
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
