//! The health checks run after every step: non-finite values (always fatal) and the limits of the
//! case's `[health]` table (Mach number, density deviation, particles leaving the box), each
//! with the action the case sets.

use crate::boundary::{Domain, Vec2, WallModel};
use crate::case::{Action, HealthSpec};
use crate::particles::State;
use crate::scheme::{Physics, Scheme};
use serde::{Deserialize, Serialize};

/// The monitored maxima of a state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub(super) struct Monitors {
    pub(super) max_mach: f64,
    pub(super) max_rho_dev: f64,
    /// Fluid particles outside the fluid domain (beyond a wall or open side, inside a solid).
    pub(super) escaped: u64,
}

/// max|u|/c0, max|ρ - ρ0|/ρ0 and the escaped particles of `state`.
pub(super) fn monitors(state: &State, scheme: &Scheme) -> Monitors {
    let ph = &scheme.physics;
    let mut m = Monitors::default();
    for (u, &r) in state.vel.iter().zip(&state.rho) {
        m.max_mach = m.max_mach.max((u[0] * u[0] + u[1] * u[1]).sqrt() / ph.c0);
        m.max_rho_dev = m.max_rho_dev.max(((r - ph.rho0) / ph.rho0).abs());
    }
    m.escaped = count_escaped(&state.pos, &scheme.domain, scheme.walls()) as u64;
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

/// Whether the point `p` is outside the fluid domain, and if so how far and where: beyond side
/// `2 axis + side` of the box along an axis that is not periodic, or (`4 + k`) inside solid k,
/// with the depth to its boundary.
pub fn escape_of(p: Vec2, dom: &Domain, walls: &WallModel) -> Option<(f64, usize)> {
    let mut worst: Option<(f64, usize)> = None;
    for a in 0..2 {
        if dom.periodic(a) {
            continue;
        }
        let (below, above) = (dom.lo[a] - p[a], p[a] - dom.hi[a]);
        let out = below.max(above);
        if out > 0.0 && worst.is_none_or(|(w, _)| out > w) {
            worst = Some((out, 2 * a + usize::from(above > below)));
        }
    }
    if worst.is_none()
        && let WallModel::Dummy(dw) = walls
        && let Some(k) = dw.solid_at(p)
    {
        worst = Some((dw.solids[k].polygon.distance(p), 4 + k));
    }
    worst
}

/// The number of fluid particles outside the fluid domain (see [`escape_of`]).
pub fn count_escaped(pos: &[Vec2], dom: &Domain, walls: &WallModel) -> usize {
    pos.iter()
        .filter(|&&p| escape_of(p, dom, walls).is_some())
        .count()
}

/// Where an escaped particle is, in words (see [`escape_of`]).
pub fn describe_escape(dom: &Domain, walls: &WallModel, p: Vec2, w: usize) -> String {
    match (w, walls) {
        (0..=3, _) => escape_place(dom, w / 2, w % 2, p[w / 2]),
        (_, WallModel::Dummy(dw)) => format!(
            ": at (x, z) = ({:.6e}, {:.6e}), inside solid `{}`",
            p[0],
            p[1],
            dw.solids[w - 4].name
        ),
        _ => String::new(),
    }
}

/// The crossed limits of the case's `[health]` table, the worst particle of each.
pub(super) fn violations(
    state: &State,
    ph: &Physics,
    dom: &Domain,
    walls: &WallModel,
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
        if hl.on_escape != Action::Ignore
            && let Some((out, w)) = escape_of(state.pos[i], dom, walls)
        {
            note(Check::Escape, i, out, w);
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
                    describe_escape(dom, walls, state.pos[index], w)
                } else {
                    String::new()
                },
            })
        })
        .collect()
}
