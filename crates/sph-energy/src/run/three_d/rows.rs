//! What a 3D run writes besides its books: the rows of energy.csv and gauges.csv, and the VTU
//! snapshots with the walls beside them.

use super::super::RunError;
use super::io;
use crate::case::three_d::Gauge3d;
use crate::diagnostics::energy::Energies;
use crate::diagnostics::gauges_nd;
use crate::kernel::WendlandC2;
use crate::ledger::Budget;
use crate::neighbours::CellList;
use crate::output::{Collection as Pvd, PointField, atomic_write, format_f64, vtu_string};
use crate::particles::State;
use crate::scheme::nd::SchemeNd;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The dummy wall particles' file in snapshots/ (they never move: written once).
pub(super) const WALLS_FILE: &str = "walls.vtu";

/// The columns of energy.csv: the energies, each ledger term's integral, the closures, and the
/// decomposition: the enstrophy and bulk powers with ΔE_ω (trapezoid over the rows),
/// ΔE_FS^sub = ΔE_DB − ΔE_ω (eq. IV.37), and the free-surface term as the surface integral
/// (III.22) with its ΔE_FS and the free surface's area.
pub(super) fn energy_header(moving: bool, rig: bool) -> Vec<&'static str> {
    let mut h = vec!["t", "E_K", "dE_P", "dE_C", "E_I"];
    h.extend(Budget::TERMS.iter().map(|t| t.energy));
    h.extend([
        "residual",
        "residual_internal",
        "P_omega",
        "P_B",
        "dE_omega",
        "dE_FS_sub",
        "P_FS",
        "dE_FS",
        "FS_area",
    ]);
    if moving {
        h.extend(["E_K_lab", "dE_M_lab", "residual_lab"]);
    }
    if rig {
        h.extend(["rig_x", "rig_v"]);
    }
    h
}

/// Whether `scheme`'s tank moves, and whether it rides a rig: energy.csv's column groups.
pub(super) fn groups(scheme: &SchemeNd<3>) -> (bool, bool) {
    let rig = scheme.planar.as_ref().is_some_and(|t| t.rig().is_some());
    (scheme.motion.is_some() || scheme.planar.is_some(), rig)
}

/// A moving tank's lab-frame energies of `state`: (E_K, E_M = E_K − Σ m g·r), lab velocities
/// u + V_O + Ω × ρ and positions r_O + x_O + R ρ (docs/theory.md §11).
pub(super) fn lab_energies(scheme: &SchemeNd<3>, state: &State<3>) -> Option<(f64, f64)> {
    let g = scheme.physics.gravity;
    if let Some(tank) = &scheme.planar {
        // a tank in its x–z plane: the 2D tank's carried velocity and lab position
        let k = tank.wall_kinematics(state.t, state.rig);
        let (mut ek, mut ep) = (0.0, 0.0);
        for i in 0..state.len() {
            let (r, u) = (state.pos[i], state.vel[i]);
            let c = tank.carried_velocity(&k, [r[0], r[2]]);
            let v = (u[0] + c[0]).powi(2) + u[1] * u[1] + (u[2] + c[1]).powi(2);
            let q = tank.lab_position(&k, [r[0], r[2]]);
            ek += 0.5 * state.mass[i] * v;
            ep -= state.mass[i] * (g[0] * q[0] + g[1] * r[1] + g[2] * q[1]);
        }
        return Some((ek, ek + ep));
    }
    let m = scheme.motion.as_ref()?;
    let (k, f) = (m.kinematics(state.t), m.frame(state.t, g));
    let (mut ek, mut ep) = (0.0, 0.0);
    for i in 0..state.len() {
        let (r, u) = (state.pos[i], state.vel[i]);
        let c = f.carried(r);
        let v: f64 = (0..3).map(|a| (u[a] + c[a]).powi(2)).sum();
        let rl = m.lab_position(&k, r);
        ek += 0.5 * state.mass[i] * v;
        ep -= state.mass[i] * (0..3).map(|a| g[a] * rl[a]).sum::<f64>();
    }
    Some((ek, ek + ep))
}

/// The lab frame's columns of a moving tank: E_K, ΔE_M and the closure's residual
/// ΔE_M,lab − (ΔE_M − ΔE_ext + W_tank), over `scale` (docs/theory.md §11).
pub(super) fn lab_cells(
    lab: (f64, f64),
    e_m0_lab: f64,
    e: &Energies,
    e_m0: f64,
    scale: f64,
) -> [f64; 3] {
    let de_m_lab = lab.1 - e_m0_lab;
    let de_m = e.e_k - e_m0 + e.e_p;
    let residual = (de_m_lab - (de_m - e.budget.ext + e.budget.tank)) / scale;
    [lab.0, de_m_lab, residual]
}

/// The decomposition's running state: the last row's time, P_ω and P_FS, ΔE_ω and ΔE_FS.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub(super) struct Enstrophy {
    pub(super) t: f64,
    pub(super) p_omega: f64,
    pub(super) de_omega: f64,
    pub(super) p_fs: f64,
    pub(super) de_fs: f64,
}

pub(super) fn energy_row(
    e: &Energies,
    d: &Enstrophy,
    p_b: f64,
    area: f64,
    lab: Option<[f64; 3]>,
    rig: Option<[f64; 2]>,
) -> Vec<String> {
    let mut r: Vec<f64> = vec![e.t, e.e_k, e.e_p, e.e_c, e.e_i];
    r.extend(e.budget.values());
    r.extend([
        e.residual,
        e.residual_internal,
        d.p_omega,
        p_b,
        d.de_omega,
        crate::diagnostics::dissipation::fs_by_subtraction(e.budget.db, d.de_omega),
        d.p_fs,
        d.de_fs,
        area,
    ]);
    r.extend(lab.into_iter().flatten());
    r.extend(rig.into_iter().flatten());
    r.into_iter().map(format_f64).collect()
}

/// The header of gauges.csv: t, each gauge, the front's x.
pub(super) fn gauge_header(gauges: &[Gauge3d]) -> Vec<String> {
    let mut gh: Vec<String> = vec!["t".into()];
    gh.extend(gauges.iter().map(|g| g.name().to_string()));
    gh.push("front_x".into());
    gh
}

/// The gauges' readings of `state`, then the front's x.
pub(super) fn gauge_row(
    scheme: &SchemeNd<3>,
    gauges: &[Gauge3d],
    state: &State<3>,
    cells: &mut CellList<3>,
    kernel: &WendlandC2,
) -> Result<Vec<f64>, RunError> {
    cells
        .build(&state.pos, &scheme.domain, kernel.support())
        .map_err(|source| RunError::Neighbours {
            step: 0,
            t: state.t,
            source,
        })?;
    let vol: Vec<f64> = state
        .mass
        .iter()
        .zip(&state.rho)
        .map(|(m, r)| m / r)
        .collect();
    let p: Vec<f64> = state
        .rho
        .iter()
        .map(|&r| scheme.physics.pressure(r))
        .collect();
    let step = 0.25 * kernel.h;
    let frame = scheme.frame_at(state.t, state.rig);
    let mut row: Vec<f64> = gauges
        .iter()
        .map(|gauge| match gauge {
            Gauge3d::Height {
                x, y, floor, top, ..
            } => gauges_nd::water_height([*x, *y, *floor], *top, step, cells, kernel, &vol),
            Gauge3d::Pressure { at, .. } => {
                let g = scheme.apparent_gravity(frame.as_ref(), *at);
                gauges_nd::wall_pressure(*at, g, cells, kernel, &vol, &p, &state.rho)
            }
            Gauge3d::Patch { points, .. } => {
                let sum: f64 = points
                    .iter()
                    .map(|&at| {
                        let g = scheme.apparent_gravity(frame.as_ref(), at);
                        gauges_nd::wall_pressure(at, g, cells, kernel, &vol, &p, &state.rho)
                    })
                    .sum();
                sum / points.len() as f64
            }
        })
        .collect();
    // the front: the smallest x a fluid particle has reached (the flow runs towards x = 0)
    row.push(state.pos.iter().map(|r| r[0]).fold(f64::INFINITY, f64::min));
    Ok(row)
}

/// The static blocks of snapshots.pvd: the walls' file, where there are walls.
fn statics(scheme: &SchemeNd<3>) -> Vec<String> {
    match &scheme.walls {
        Some(w) if !w.is_empty() => vec![format!("snapshots/{WALLS_FILE}")],
        _ => Vec::new(),
    }
}

/// snapshots/walls.vtu: the dummy particles with their wall's index and no-slip flag.
pub(super) fn write_walls(scheme: &SchemeNd<3>, snap_dir: &Path) -> Result<(), RunError> {
    let Some(w) = scheme.walls.as_ref().filter(|w| !w.is_empty()) else {
        return Ok(());
    };
    let wall: Vec<f64> = w.wall.iter().map(|&k| f64::from(k)).collect();
    let no_slip: Vec<f64> = w.no_slip.iter().map(|&b| f64::from(u8::from(b))).collect();
    let text = vtu_string(
        &w.pos,
        &[
            PointField::Scalar("wall", &wall),
            PointField::Scalar("no_slip", &no_slip),
            PointField::Scalar("volume", &w.vol),
        ],
    );
    let path = snap_dir.join(WALLS_FILE);
    atomic_write(&path, text.as_bytes()).map_err(io(&path))
}

/// snapshots.pvd as `pvd` lists it, with the walls.
pub(super) fn write_pvd(scheme: &SchemeNd<3>, pvd: &Pvd, out: &Path) -> Result<(), RunError> {
    let pp = out.join("snapshots.pvd");
    pvd.write(&pp, &statics(scheme)).map_err(io(&pp))
}

/// snapshots/NNNNN.vtu of the fluid (velocity, pressure, density, id) and the PVD beside it.
pub(super) fn write_snapshot(
    scheme: &SchemeNd<3>,
    state: &State<3>,
    snap_dir: &Path,
    pvd: &mut Pvd,
    out: &Path,
) -> Result<(), RunError> {
    let p: Vec<f64> = state
        .rho
        .iter()
        .map(|&r| scheme.physics.pressure(r))
        .collect();
    let name = format!("{:05}.vtu", pvd.entries().len());
    let text = vtu_string(
        &state.pos,
        &[
            PointField::Vector3("velocity", &state.vel),
            PointField::Scalar("pressure", &p),
            PointField::Scalar("density", &state.rho),
            PointField::Id("id", &state.id),
        ],
    );
    let path = snap_dir.join(&name);
    atomic_write(&path, text.as_bytes()).map_err(io(&path))?;
    pvd.push(state.t, format!("snapshots/{name}"));
    write_pvd(scheme, pvd, out)
}
