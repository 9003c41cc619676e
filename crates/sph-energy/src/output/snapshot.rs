//! The VTU snapshot of a particle state: positions wrapped into the periodic box, the state's
//! fields and, when the decomposition has been evaluated for this state, its per-particle fields.

use super::atomic::atomic_write;
use super::vtu::{PointField, vtu_string};
use crate::diagnostics::dissipation::ParticleFields;
use crate::domain::Domain;
use crate::particles::{State, Vec2};
use crate::scheme::Physics;
use std::path::Path;

/// Write one VTU snapshot of `state` to `path` (atomically), with the decomposition's fields
/// (vorticity, div u, λ, the free-surface flag and normal) when `diag` holds them, and each
/// particle's share of the scheme's P_{D+B} when its slice is not empty.
pub fn write_snapshot(
    path: &Path,
    domain: &Domain,
    physics: &Physics,
    state: &State,
    diag: Option<(&ParticleFields, &[f64])>,
) -> std::io::Result<()> {
    let pos: Vec<Vec2> = state.pos.iter().map(|&p| domain.wrap(p)).collect();
    let p: Vec<f64> = state.rho.iter().map(|&r| physics.pressure(r)).collect();
    let mut fields = vec![
        PointField::Vector("velocity", &state.vel),
        PointField::Scalar("pressure", &p),
        PointField::Scalar("density", &state.rho),
        PointField::Scalar("internal_energy", &state.e),
        PointField::Scalar("mass", &state.mass),
        PointField::Id("id", &state.id),
    ];
    let (vort, div, lambda): (Vec<f64>, Vec<f64>, Vec<f64>);
    let (flag, normal): (Vec<u8>, Vec<Vec2>);
    let vort_q: Vec<f64>;
    if let Some((f, p_db)) = diag {
        vort = f.gradient.iter().map(|g| g.vorticity).collect();
        div = f.gradient.iter().map(|g| g.div).collect();
        lambda = f.surface.iter().map(|s| s.lambda).collect();
        flag = f.surface.iter().map(|s| s.is_surface() as u8).collect();
        normal = f.surface.iter().map(|s| s.normal).collect();
        fields.push(PointField::Scalar("vorticity", &vort));
        fields.push(PointField::Scalar("div_u", &div));
        fields.push(PointField::Scalar("lambda", &lambda));
        fields.push(PointField::Flag("free_surface", &flag));
        fields.push(PointField::Vector("normal", &normal));
        vort_q = (f.gradient_q.iter().zip(&f.gradient))
            .map(|(w, g)| w.map_or(g.vorticity, |w| w[0]))
            .collect();
        fields.push(PointField::Scalar("vorticity_q", &vort_q));
        // each surface particle's share of P_FS^MLS and P_FS^Q (zero elsewhere)
        fields.push(PointField::Scalar("p_fs_mls", &f.p_fs_mls));
        fields.push(PointField::Scalar("p_fs_q", &f.p_fs_q));
        // each particle's share of the continuum dissipation P_DB^Q of the resolved field
        fields.push(PointField::Scalar("p_db_q", &f.p_db_q));
        if p_db.len() == state.len() {
            fields.push(PointField::Scalar("p_db", p_db));
        }
    }
    let xml = vtu_string(&pos, &fields);
    atomic_write(path, xml.as_bytes())
}

/// The file of the dummy wall particles beside the snapshots (listed in snapshots.pvd as part 1
/// of every timestep, so that ParaView shows the geometry with the flow).
pub const WALLS_FILE: &str = "walls.vtu";

/// The dummy wall particles as a VTU: which wall each belongs to (`wall`: 0–3 the box's
/// x_min, x_max, z_min, z_max sides, 4 + k solid k), whether it is no-slip and its volume.
pub fn write_walls(path: &Path, walls: &crate::boundary::dummy::DummyWalls) -> std::io::Result<()> {
    let wall: Vec<u64> = walls.wall.iter().map(|&w| w as u64).collect();
    let no_slip: Vec<u8> = walls.no_slip.iter().map(|&b| b as u8).collect();
    let fields = [
        PointField::Id("wall", &wall),
        PointField::Flag("no_slip", &no_slip),
        PointField::Scalar("volume", &walls.vol),
    ];
    atomic_write(path, vtu_string(&walls.pos, &fields).as_bytes())
}
