//! Pressure and velocity gauges (`[[probes]]`, written to probes.csv at every energy row): a
//! point, or a wall segment whose pressure is the mean over points along it, as a pressure
//! transducer of finite size reads (docs/theory.md §7.1).
//!
//! The pressure at a gauge point r_g is the one the dummy walls read (Adami, Hu & Adams 2012,
//! JCP 231, eq. 27, at rest):
//!
//!   p_g = Σ_j [p_j + ρ_j g·(r_g − r_j)] V_j W(r_gj) / Σ_j V_j W(r_gj),
//!
//! exact for a hydrostatic field also where the support is cut by a wall or the free surface;
//! the velocity is the Shepard mean Σ_j u_j V_j W / Σ_j V_j W. The gauge is dry (p = 0, u and w
//! not a number) where the fluid fills less than `DRY_FILL` of its support: Σ_j V_j W < 0.1.

use crate::kernel::WendlandC2;
use crate::motion::ApparentGravity;
use crate::neighbours::CellList;
use crate::particles::{State, Vec2};

/// Below this Shepard sum Σ V_j W a gauge reads dry (a full support gives 1, a flat wall or a
/// flat free surface 1/2).
pub const DRY_FILL: f64 = 0.1;

/// A gauge: its name and its sampling points (one for a point gauge).
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    pub name: String,
    pub points: Vec<Vec2>,
    /// A point gauge (pressure and velocity) or a segment (mean pressure).
    pub is_point: bool,
}

impl Probe {
    /// A point gauge at `at`.
    pub fn point(name: &str, at: Vec2) -> Self {
        Self {
            name: name.into(),
            points: vec![at],
            is_point: true,
        }
    }

    /// A segment gauge from `a` to `b` sampled at points no farther apart than `spacing` (both
    /// ends included).
    pub fn segment(name: &str, a: Vec2, b: Vec2, spacing: f64) -> Self {
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let n = ((len / spacing).ceil() as usize).max(1);
        let points = (0..=n)
            .map(|k| {
                let s = k as f64 / n as f64;
                [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]
            })
            .collect();
        Self {
            name: name.into(),
            points,
            is_point: false,
        }
    }

    /// Its columns in probes.csv.
    pub fn columns(&self) -> Vec<String> {
        let n = &self.name;
        if self.is_point {
            vec![
                format!("{n}_p"),
                format!("{n}_u"),
                format!("{n}_w"),
                format!("{n}_fill"),
            ]
        } else {
            vec![format!("{n}_p"), format!("{n}_fill")]
        }
    }
}

/// What a gauge reads: pressure, velocity (NaN when dry or for a segment) and the fill Σ V_j W
/// (the mean over a segment's points).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    pub p: f64,
    pub u: Vec2,
    pub fill: f64,
}

impl Reading {
    /// The cells of its columns (in [`Probe::columns`] order).
    pub fn values(&self, is_point: bool) -> Vec<f64> {
        if is_point {
            vec![self.p, self.u[0], self.u[1], self.fill]
        } else {
            vec![self.p, self.fill]
        }
    }
}

/// One gauge point: (p_g, u_g, fill) by the formulas of the module, over the fluid of `cells`
/// (built on `state.pos`).
fn read_point(
    at: Vec2,
    state: &State,
    pressure: impl Fn(f64) -> f64,
    gravity: ApparentGravity,
    kernel: &WendlandC2,
    cells: &CellList,
) -> Reading {
    // the apparent gravity of the tank frame at the gauge (docs/theory.md §10.1)
    let gravity = gravity.at(at);
    let (mut sw, mut sp, mut su) = (0.0, 0.0, [0.0; 2]);
    cells.for_each_neighbour(at, |j, d, r2| {
        // d = r_g − r_j (minimum image)
        let vw = state.mass[j] / state.rho[j] * kernel.w_r2(r2);
        sw += vw;
        sp +=
            (pressure(state.rho[j]) + state.rho[j] * (gravity[0] * d[0] + gravity[1] * d[1])) * vw;
        su[0] += state.vel[j][0] * vw;
        su[1] += state.vel[j][1] * vw;
    });
    if sw < DRY_FILL {
        return Reading {
            p: 0.0,
            u: [f64::NAN; 2],
            fill: sw,
        };
    }
    Reading {
        p: sp / sw,
        u: [su[0] / sw, su[1] / sw],
        fill: sw,
    }
}

/// What every gauge reads in `state` (`cells` built on its positions with the kernel support).
pub fn read(
    probes: &[Probe],
    state: &State,
    pressure: impl Fn(f64) -> f64 + Copy,
    gravity: ApparentGravity,
    kernel: &WendlandC2,
    cells: &CellList,
) -> Vec<Reading> {
    probes
        .iter()
        .map(|pr| {
            let r: Vec<Reading> = pr
                .points
                .iter()
                .map(|&q| read_point(q, state, pressure, gravity, kernel, cells))
                .collect();
            if pr.is_point {
                return r[0];
            }
            let n = r.len() as f64;
            Reading {
                p: r.iter().map(|x| x.p).sum::<f64>() / n,
                u: [f64::NAN; 2],
                fill: r.iter().map(|x| x.fill).sum::<f64>() / n,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_is_sampled_end_to_end_no_coarser_than_asked() {
        let s = Probe::segment("P1", [1.0, 0.0], [1.0, 0.1], 0.03);
        assert_eq!(s.points.len(), 5);
        assert_eq!(s.points[0], [1.0, 0.0]);
        assert!((s.points[4][1] - 0.1).abs() < 1e-15);
        assert_eq!(s.columns(), vec!["P1_p", "P1_fill"]);
        assert_eq!(
            Probe::point("g", [0.0, 0.0]).columns(),
            vec!["g_p", "g_u", "g_w", "g_fill"]
        );
    }
}
