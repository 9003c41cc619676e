//! The packing stage (docs/theory.md §4.4): before t = 0 the particles settle under gravity
//! with the scheme itself (its walls, δ-SPH, the tank at rest) and their velocities damped,
//! u ← u e^{−Δt/τ} after every step, until the kinetic energy is a tolerance of M|g|D. The run
//! then starts from the scheme's own discrete equilibrium: the settled positions and densities,
//! the case's initial velocities set there, and every budget term zero.

use crate::diagnostics::energy::kinetic_energy;
use crate::integrator::{Rk4, TimeStepControl, nd};
use crate::neighbours::NeighbourError;
use crate::particles::State;
use crate::scheme::nd::{SchemeNd, WorkspaceNd};
use crate::scheme::{Scheme, Workspace};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The settling's parameters, resolved (see `case::PackingSpec`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settling {
    /// τ of the damping.
    pub damping_time: f64,
    /// The longest settling.
    pub max_time: f64,
    /// E_K ≤ tolerance × `energy_scale` ends it (after 2τ).
    pub tolerance: f64,
    /// M |g| D: the fluid's mass × gravity × its extent along gravity.
    pub energy_scale: f64,
    /// The largest displacement allowed, in Δx: the settling stops as soon as a particle has
    /// moved further (the caller refuses the start).
    pub max_displacement: f64,
}

/// What the packing did (summary.json's `packing`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PackingReport {
    pub steps: u64,
    /// Simulated time of the settling (the tank held at t = 0).
    pub settling_time: f64,
    pub wall_seconds: f64,
    /// E_K / (M |g| D) at the end of the settling.
    pub kinetic_ratio: f64,
    /// The largest displacement of a particle, in Δx.
    pub max_displacement: f64,
    /// Whether E_K met the tolerance before `max_time`.
    pub converged: bool,
}

/// Progress of the settling: simulated time, its limit and E_K/(M|g|D).
pub type SettlingProgress<'a> = &'a mut dyn FnMut(f64, f64, f64);

/// Settle `start` (its velocities are not used) with `scheme`; `dx` the spacing the
/// displacements are measured in. The state returned has the settled positions and densities,
/// zero velocities, internal energies and integrals, t = 0 and the structure of `start`.
pub fn settle(
    scheme: &Scheme,
    control: &TimeStepControl,
    start: &State,
    s: &Settling,
    dx: f64,
    progress: SettlingProgress,
) -> Result<(State, PackingReport), NeighbourError> {
    let (mut rk, mut ws) = (Rk4::new(false), Workspace::default());
    settle_on(start, s, dx, progress, |st| {
        Ok(rk.step(scheme, &mut ws, st, control, f64::INFINITY)?.dt)
    })
}

/// [`settle`] for the scheme in `D` dimensions ([`crate::scheme::nd`]).
pub fn settle_nd<const D: usize>(
    scheme: &SchemeNd<D>,
    control: &TimeStepControl,
    start: &State<D>,
    s: &Settling,
    dx: f64,
    progress: SettlingProgress,
) -> Result<(State<D>, PackingReport), NeighbourError> {
    let (mut ws, mut stages) = (WorkspaceNd::default(), nd::StagesNd::default());
    settle_on(start, s, dx, progress, |st| {
        Ok(nd::step(scheme, &mut ws, &mut stages, st, control, f64::INFINITY)?.dt)
    })
}

/// The settling of `start` in `D` dimensions, `step` advancing a state by one step of the
/// scheme and returning its Δt.
fn settle_on<const D: usize>(
    start: &State<D>,
    s: &Settling,
    dx: f64,
    progress: SettlingProgress,
    mut step: impl FnMut(&mut State<D>) -> Result<f64, NeighbourError>,
) -> Result<(State<D>, PackingReport), NeighbourError> {
    let clock = Instant::now();
    let mut st = start.clone();
    st.vel.iter_mut().for_each(|u| *u = [0.0; D]);
    let (mut t, mut steps, mut next_report) = (0.0, 0u64, 0.0);
    let (converged, ratio) = loop {
        let dt = step(&mut st)?;
        t += dt;
        steps += 1;
        // the tank and its structure held where they start: the settling has no time of its own
        (st.t, st.rig) = (start.t, start.rig);
        let damp = (-dt / s.damping_time).exp();
        for u in &mut st.vel {
            for x in u.iter_mut() {
                *x *= damp;
            }
        }
        let ratio = kinetic_energy(&st.vel, &st.mass) / s.energy_scale;
        if t >= next_report {
            progress(t, s.max_time, ratio);
            next_report = t + 0.05 * s.max_time;
            if displacement(&st, start, dx) > s.max_displacement {
                break (false, ratio);
            }
        }
        if ratio <= s.tolerance && t >= 2.0 * s.damping_time {
            break (true, ratio);
        }
        if t >= s.max_time {
            break (false, ratio);
        }
    };
    progress(t, s.max_time, ratio);
    let max_displacement = displacement(&st, start, dx);
    st.vel.iter_mut().for_each(|u| *u = [0.0; D]);
    st.e.iter_mut().for_each(|e| *e = 0.0);
    st.acc = Default::default();
    Ok((
        st,
        PackingReport {
            steps,
            settling_time: t,
            wall_seconds: clock.elapsed().as_secs_f64(),
            kinetic_ratio: ratio,
            max_displacement,
            converged,
        },
    ))
}

/// The largest displacement of a particle from `start`, in Δx.
fn displacement<const D: usize>(st: &State<D>, start: &State<D>, dx: f64) -> f64 {
    st.pos
        .iter()
        .zip(&start.pos)
        .map(|(p, q)| {
            // (hypot in 2D: the figure summary.json has always had)
            let d: [f64; D] = std::array::from_fn(|a| p[a] - q[a]);
            d[1..].iter().fold(d[0].abs(), |a, &b| a.hypot(b))
        })
        .fold(0.0, f64::max)
        / dx
}
