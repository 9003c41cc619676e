//! `sph-energy analyse DIR` of a 3D run: the decomposition recomputed from its VTU snapshots
//! (docs/theory.md §11): at each snapshot P_ω and P_B from the renormalised velocity gradient,
//! the free-surface term P_FS as the surface integral over Marrone's surface particles (the
//! walls' dummy particles of `DIR/case.toml` in the detector's cloud), its area and particle
//! count; ΔE_ω and ΔE_FS by the trapezoid rule over the snapshot times; ΔE_DB the run's own
//! (energy.csv's row at the snapshot time) and ΔE_FS^sub = ΔE_DB − ΔE_ω (eq. IV.37). The
//! masses come from the case by the snapshots' particle ids (they never change).

use super::{field, read_err};
use crate::case::three_d::Case3d;
use crate::diagnostics::enstrophy_nd::enstrophy_powers;
use crate::diagnostics::free_surface_nd::surface_term;
use crate::neighbours::CellList;
use crate::output::{atomic_write, format_f64, read_csv, read_pvd, read_vtu};
use crate::particles::Vector;
use crate::run::RunError;
use std::path::Path;

/// The columns of a 3D run's decomposition.csv.
pub const COLUMNS: [&str; 11] = [
    "t",
    "P_omega",
    "P_B",
    "P_FS",
    "FS_area",
    "n_surface",
    "dE_omega",
    "dE_FS",
    "dE_DB",
    "dE_FS_sub",
    "dE_B",
];

/// One snapshot's row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row3d {
    pub t: f64,
    pub p_omega: f64,
    pub p_b: f64,
    pub p_fs: f64,
    pub fs_area: f64,
    pub n_surface: usize,
    pub de_omega: f64,
    pub de_fs: f64,
    /// NaN where energy.csv has no row at the snapshot's time.
    pub de_db: f64,
    pub de_fs_sub: f64,
    pub de_b: f64,
}

impl Row3d {
    fn cells(&self) -> Vec<String> {
        [
            self.t,
            self.p_omega,
            self.p_b,
            self.p_fs,
            self.fs_area,
            self.n_surface as f64,
            self.de_omega,
            self.de_fs,
            self.de_db,
            self.de_fs_sub,
            self.de_b,
        ]
        .into_iter()
        .map(format_f64)
        .collect()
    }
}

/// Recompute the decomposition of the 3D run in `dir`; writes `dir/decomposition.csv`.
pub fn analyse_3d(dir: &Path) -> Result<Vec<Row3d>, RunError> {
    let case = Case3d::from_file(&dir.join("case.toml"))?;
    let setup = case.build()?;
    let scheme = &setup.scheme;
    let mass_of: std::collections::HashMap<u64, f64> = setup
        .state
        .id
        .iter()
        .copied()
        .zip(setup.state.mass.iter().copied())
        .collect();
    let pvd_path = dir.join("snapshots.pvd");
    let entries = read_pvd(&pvd_path).map_err(read_err(&pvd_path))?;
    let energy_path = dir.join("energy.csv");
    let (head, energy) = read_csv(&energy_path).map_err(read_err(&energy_path))?;
    let db_col = head.iter().position(|h| h == "dE_DB");
    let run_de_db = |t: f64| -> f64 {
        db_col
            .and_then(|c| {
                energy
                    .iter()
                    .find(|r| (r[0] - t).abs() <= 1e-9 * t.abs().max(1.0))
                    .map(|r| r[c])
            })
            .unwrap_or(f64::NAN)
    };
    let walls = scheme.walls.as_ref().map(|w| (&w.pos[..], &w.vol[..]));
    let (mut a, mut b) = (CellList::default(), CellList::default());
    let mut rows: Vec<Row3d> = Vec::new();
    for (t, file) in entries {
        let path = dir.join(&file);
        let data = read_vtu(&path).map_err(read_err(&path))?;
        let pts = field(&data, "Points", 3, &path)?;
        let vel = field(&data, "velocity", 3, &path)?;
        let rho = field(&data, "density", 1, &path)?;
        let ids = field(&data, "id", 1, &path)?;
        let vec3 = |v: &[f64]| -> Vec<Vector<3>> {
            v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
        };
        let (pos, vel) = (vec3(pts), vec3(vel));
        let mass = ids
            .iter()
            .map(|&id| {
                mass_of
                    .get(&(id as u64))
                    .copied()
                    .ok_or_else(|| RunError::Read {
                        path: path.display().to_string(),
                        source: std::io::Error::new(
                            std::io::ErrorKind::InvalidData,
                            format!("particle id {id} is not one of the case's"),
                        ),
                    })
            })
            .collect::<Result<Vec<f64>, RunError>>()?;
        let err = |source| RunError::Neighbours { step: 0, t, source };
        let mu = scheme.physics.mu;
        let (kernel, domain) = (&scheme.kernel, &scheme.domain);
        let (p_omega, p_b) =
            enstrophy_powers(&pos, &vel, rho, &mass, mu, kernel, domain, &mut a).map_err(err)?;
        let fs = surface_term(
            &pos,
            &vel,
            rho,
            &mass,
            walls,
            mu,
            kernel,
            domain,
            (&mut a, &mut b),
        )
        .map_err(err)?;
        let (de_omega, de_fs, de_b) = match rows.last() {
            Some(r) => {
                let half = 0.5 * (t - r.t);
                (
                    r.de_omega + half * (p_omega + r.p_omega),
                    r.de_fs + half * (fs.p_fs + r.p_fs),
                    r.de_b + half * (p_b + r.p_b),
                )
            }
            None => (0.0, 0.0, 0.0),
        };
        let de_db = run_de_db(t);
        rows.push(Row3d {
            t,
            p_omega,
            p_b,
            p_fs: fs.p_fs,
            fs_area: fs.area,
            n_surface: fs.surface_particles,
            de_omega,
            de_fs,
            de_db,
            de_fs_sub: de_db - de_omega,
            de_b,
        });
    }
    let mut text = COLUMNS.join(",");
    text.push('\n');
    for r in &rows {
        text.push_str(&r.cells().join(","));
        text.push('\n');
    }
    let out = dir.join("decomposition.csv");
    atomic_write(&out, text.as_bytes()).map_err(crate::run::io_err(&out))?;
    Ok(rows)
}
