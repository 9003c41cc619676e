//! The health checks run after every step: non-finite values (always fatal) and the limits of the
//! case's `[health]` table (Mach number, density deviation, particles leaving the box), each
//! with the action the case sets.

use crate::boundary::Domain;
use crate::case::{Action, HealthSpec};
use crate::particles::State;
use crate::scheme::Physics;
use serde::{Deserialize, Serialize};

/// The monitored maxima of a state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub(super) struct Monitors {
    pub(super) max_mach: f64,
    pub(super) max_rho_dev: f64,
}

/// max|u|/c0 and max|ρ - ρ0|/ρ0 of `state`.
pub(super) fn monitors(state: &State, ph: &Physics) -> Monitors {
    let mut m = Monitors::default();
    for (u, &r) in state.vel.iter().zip(&state.rho) {
        m.max_mach = m.max_mach.max((u[0] * u[0] + u[1] * u[1]).sqrt() / ph.c0);
        m.max_rho_dev = m.max_rho_dev.max(((r - ph.rho0) / ph.rho0).abs());
    }
    m
}

/// The first non-finite (or non-positive density) value of `state`: (index, field, value).
pub(super) fn first_non_finite(state: &State) -> Option<(usize, &'static str, f64)> {
    for i in 0..state.len() {
        let (p, u) = (state.pos[i], state.vel[i]);
        for v in p {
            if !v.is_finite() {
                return Some((i, "position", v));
            }
        }
        for v in u {
            if !v.is_finite() {
                return Some((i, "velocity", v));
            }
        }
        if !state.rho[i].is_finite() || state.rho[i] <= 0.0 {
            return Some((i, "density", state.rho[i]));
        }
        if !state.e[i].is_finite() {
            return Some((i, "internal energy", state.e[i]));
        }
    }
    None
}

/// A limit of the `[health]` table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Check {
    Mach,
    Density,
    Escape,
}

impl Check {
    pub(super) const ALL: [Check; 3] = [Check::Mach, Check::Density, Check::Escape];

    /// Index into per-check tables.
    pub(super) fn index(self) -> usize {
        self as usize
    }

    /// What is measured.
    pub(super) fn what(self) -> &'static str {
        match self {
            Check::Mach => "Mach number",
            Check::Density => "density deviation |ρ-ρ0|/ρ0",
            Check::Escape => "position outside the box",
        }
    }

    /// The action the case sets for this check.
    pub(super) fn action(self, hl: &HealthSpec) -> Action {
        match self {
            Check::Mach => hl.on_mach,
            Check::Density => hl.on_density,
            Check::Escape => hl.on_escape,
        }
    }

    /// The limit crossed, as the message names it.
    pub(super) fn limit(self, hl: &HealthSpec) -> String {
        match self {
            Check::Mach => format!("health.max_mach = {}", hl.max_mach),
            Check::Density => format!(
                "health.max_density_deviation = {}",
                hl.max_density_deviation
            ),
            Check::Escape => "the box (set health.on_escape)".to_string(),
        }
    }
}

/// A crossed health limit: the check, the worst particle, its value and, for an escape, where
/// (which side of the box, the particle's coordinate).
pub(super) struct Violation {
    pub(super) check: Check,
    pub(super) index: usize,
    pub(super) value: f64,
    pub(super) place: String,
}

/// Where an escaped particle is: its coordinate beyond side `side` (0 min, 1 max) of `axis`.
fn escape_place(dom: &Domain, axis: usize, side: usize, x: f64) -> String {
    let name = ["x", "z"][axis];
    let (end, edge) = if side == 0 {
        ("min", dom.lo[axis])
    } else {
        ("max", dom.hi[axis])
    };
    let what = match dom.sides[axis][side] {
        crate::boundary::Side::NoSlip => "a no-slip wall",
        crate::boundary::Side::FreeSlip => "a free-slip wall",
        _ => "an open side",
    };
    let dir = if side == 0 { "below" } else { "above" };
    format!(": {name} = {x:.6e}, {dir} the {name}_{end} side at {name} = {edge} ({what})")
}

/// The crossed limits of the case's `[health]` table, the worst particle of each.
pub(super) fn violations(
    state: &State,
    ph: &Physics,
    dom: &Domain,
    hl: &HealthSpec,
) -> Vec<Violation> {
    let mut worst: [Option<(usize, f64, usize)>; 3] = [None; 3];
    let mut note = |c: Check, i: usize, v: f64, where_: usize| {
        let w = &mut worst[c.index()];
        if w.is_none_or(|(_, x, _)| v > x) {
            *w = Some((i, v, where_));
        }
    };
    for i in 0..state.len() {
        let u = state.vel[i];
        let mach = (u[0] * u[0] + u[1] * u[1]).sqrt() / ph.c0;
        if hl.on_mach != Action::Ignore && mach > hl.max_mach {
            note(Check::Mach, i, mach, 0);
        }
        let dev = ((state.rho[i] - ph.rho0) / ph.rho0).abs();
        if hl.on_density != Action::Ignore && dev > hl.max_density_deviation {
            note(Check::Density, i, dev, 0);
        }
        if hl.on_escape != Action::Ignore {
            for a in 0..2 {
                if dom.periodic(a) {
                    continue;
                }
                let x = state.pos[i][a];
                let (below, above) = (dom.lo[a] - x, x - dom.hi[a]);
                let out = below.max(above);
                if out > 0.0 {
                    note(Check::Escape, i, out, 2 * a + usize::from(above > below));
                }
            }
        }
    }
    Check::ALL
        .iter()
        .filter_map(|&check| {
            worst[check.index()].map(|(index, value, w)| Violation {
                check,
                index,
                value,
                place: if check == Check::Escape {
                    escape_place(dom, w / 2, w % 2, state.pos[index][w / 2])
                } else {
                    String::new()
                },
            })
        })
        .collect()
}
