//! Pictures of a 3D run's particles (`plot RUN_DIR` of a 3D run): at the picked snapshots, a side
//! view (x–z, seen from −y) and a plan view (x–y, seen from above), coloured by the speed |u|
//! on one scale for all, the nearer particles drawn over the farther, the box's walls and the
//! solids' outlines drawn in.

use crate::plots::{ScatterPlot, scatter_plot, with_suffix};
use crate::run_data::{ReportError, input};
use crate::run_plots::pick;
use sph_energy::boundary::walls_nd::Shape;
use sph_energy::case::three_d::Case3d;
use sph_energy::output::{read_pvd, read_vtu};
use std::path::{Path, PathBuf};

/// Side (x–z) and plan (x–y) pictures of the snapshots nearest `at` (or evenly spaced).
pub fn particle_pictures_3d(
    dir: &Path,
    out: &Path,
    at: &[f64],
) -> Result<Vec<PathBuf>, ReportError> {
    let Ok(entries) = read_pvd(&dir.join("snapshots.pvd")) else {
        return Ok(Vec::new());
    };
    let case_path = dir.join("case.toml");
    let case = Case3d::from_file(&case_path).map_err(|e| input(&case_path, e))?;
    let d = &case.domain;
    // (t, [x, y, z, |u|] per particle) of each picked snapshot
    let mut frames = Vec::new();
    for i in pick(&entries, None, at) {
        let (t, file) = &entries[i];
        let path = dir.join(file);
        let data = read_vtu(&path).map_err(|e| input(&path, e))?;
        let (Some((_, pts)), Some((_, u))) = (data.get("Points"), data.get("velocity")) else {
            continue;
        };
        let p: Vec<[f64; 4]> = pts
            .chunks(3)
            .zip(u.chunks(3))
            .map(|(r, v)| {
                [
                    r[0],
                    r[1],
                    r[2],
                    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt(),
                ]
            })
            .collect();
        frames.push((i, *t, p));
    }
    let mut speeds: Vec<f64> = frames
        .iter()
        .flat_map(|f| f.2.iter().map(|p| p[3]))
        .collect();
    if speeds.is_empty() {
        return Ok(Vec::new());
    }
    speeds.sort_by(f64::total_cmp);
    let vmax = speeds[(0.99 * (speeds.len() - 1) as f64) as usize].max(1e-12);
    let outlines = |side: bool| -> Vec<Vec<(f64, f64)>> {
        let (a, b) = if side { (0, 2) } else { (0, 1) };
        let setup = case.build();
        let Ok(setup) = setup else { return Vec::new() };
        let Some(w) = setup.scheme.walls.as_ref() else {
            return Vec::new();
        };
        w.solids
            .iter()
            .map(|s| match &s.shape {
                Shape::Cylinder {
                    axis,
                    centre,
                    radius,
                    ..
                } if !side && *axis == 2 => (0..=48)
                    .map(|k| {
                        let f = k as f64 / 48.0 * std::f64::consts::TAU;
                        (centre[0] + radius * f.cos(), centre[1] + radius * f.sin())
                    })
                    .collect(),
                shape => {
                    let (lo, hi) = shape.bounds();
                    vec![
                        (lo[a], lo[b]),
                        (hi[a], lo[b]),
                        (hi[a], hi[b]),
                        (lo[a], hi[b]),
                        (lo[a], lo[b]),
                    ]
                }
            })
            .collect()
    };
    // the box's wall sides seen in each view (an open or periodic side is not drawn)
    let walls = |side: bool| -> Vec<[(f64, f64); 2]> {
        let (xr, yr) = if side { (d.x, d.z) } else { (d.x, d.y) };
        let (lo, hi) = if side {
            (d.z_min, d.z_max)
        } else {
            (d.y_min, d.y_max)
        };
        [
            (d.x_min, [(xr[0], yr[0]), (xr[0], yr[1])]),
            (d.x_max, [(xr[1], yr[0]), (xr[1], yr[1])]),
            (lo, [(xr[0], yr[0]), (xr[1], yr[0])]),
            (hi, [(xr[0], yr[1]), (xr[1], yr[1])]),
        ]
        .into_iter()
        .filter(|(s, _)| s.is_wall())
        .map(|(_, seg)| seg)
        .collect()
    };
    let (side_solids, plan_solids) = (outlines(true), outlines(false));
    let mut files = Vec::new();
    for (i, t, mut p) in frames {
        for side in [true, false] {
            // far to near: from −y for the side view, from above for the plan
            if side {
                p.sort_by(|a, b| b[1].total_cmp(&a[1]));
            } else {
                p.sort_by(|a, b| a[2].total_cmp(&b[2]));
            }
            let (k, view) = if side { (2, "side") } else { (1, "plan") };
            let stem = out.join(format!("{view}_{i:03}"));
            let plot = ScatterPlot {
                title: format!("Speed of {}, t = {:.3} s ({view} view)", case.name, t),
                points: p.iter().map(|q| (q[0], q[k], q[3])).collect(),
                vmax,
                symmetric: false,
                label: "|u| (m/s)".into(),
                x_label: "x (m)".into(),
                y_label: if side { "z (m)".into() } else { "y (m)".into() },
                x_range: (d.x[0], d.x[1]),
                y_range: if side {
                    (d.z[0], d.z[1])
                } else {
                    (d.y[0], d.y[1])
                },
                dx: case.particles.dx,
                walls: if side { walls(true) } else { walls(false) },
                solids: if side {
                    side_solids.clone()
                } else {
                    plan_solids.clone()
                },
            };
            scatter_plot(&stem, &plot).map_err(|message| ReportError::Plot {
                path: stem.display().to_string(),
                message,
            })?;
            files.push(with_suffix(&stem, "png"));
        }
    }
    Ok(files)
}
