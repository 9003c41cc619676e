//! `Case::build`: the validated [`Setup`] (scheme, initial state and time-step rule) from the
//! lattice's particles, and the wall model of the case.

use super::lattice::OUTLINE_TOLERANCE;
use super::{Case, CaseError, Setup, invalid};
use super::{WallModelKind, WallPressure};
use crate::boundary::WallModel;
use crate::boundary::conserving::WallFill;
use crate::boundary::dummy::{DummyWalls, Solid};
use crate::domain::Side;
use crate::domain::geometry::Polygon;
use crate::integrator::TimeStepControl;
use crate::kernel::WendlandC2;
use crate::ledger::Budget;
use crate::particles::{State, Vec2};
use crate::scheme::{Physics, Scheme};
use std::sync::Arc;

impl Case {
    /// Validate and build the scheme and the initial particles.
    pub fn build(&self) -> Result<Setup, CaseError> {
        self.validate()?;
        let f = &self.fluid;
        let p = &self.particles;
        let n = self.particle_count();
        let mut pos: Vec<Vec2> = Vec::with_capacity(n);
        let mut vel: Vec<Vec2> = Vec::with_capacity(n);
        let mut rho = Vec::with_capacity(n);
        let mut mass = Vec::with_capacity(n);
        let vol = p.dx * p.dx;
        self.particle_fields(|x, z, u, w, pr| {
            // m = ρ Δx² (docs/theory.md §8)
            let r = crate::physics::density(f.c0, f.rho0, pr);
            pos.push([x, z]);
            vel.push([u, w]);
            rho.push(r);
            mass.push(r * vol);
        })?;
        // the lattice points actually placed (a polygon's count is only estimated beforehand)
        let n = pos.len();
        let mut state = State {
            id: (0..n as u64).collect(),
            e: vec![0.0; n],
            pos,
            vel,
            rho,
            mass,
            t: 0.0,
            acc: Budget::default(),
            rig: self.initial_rig(),
        };
        let (scheme, control) = self.scheme_of_valid()?;
        if let Some(rig) = scheme.tank.as_ref().and_then(|t| t.rig()) {
            // the walls' first apparent gravity: the structure's Ẍ(0) with the liquid at rest,
            // whose hydrostatic force on the tank has no sway part
            state.rig.a = rig.acceleration(0.0, state.rig, [0.0; 2], 0.0);
        }
        Ok(Setup {
            scheme,
            state,
            control,
        })
    }

    /// The scheme and time-step control of the case without its particles: what a rank of a
    /// run over MPI builds, the particles coming from rank 0.
    pub fn scheme(&self) -> Result<(Scheme, TimeStepControl), CaseError> {
        self.validate()?;
        self.scheme_of_valid()
    }

    /// [`Case::scheme`] of a validated case.
    fn scheme_of_valid(&self) -> Result<(Scheme, TimeStepControl), CaseError> {
        let f = &self.fluid;
        let physics = Physics::new(f.rho0, f.c0, f.nu, f.gravity);
        let kernel = WendlandC2::new(self.h(), 2);
        let walls = self.wall_model(kernel.support())?;
        let mut scheme = Scheme::with_walls(kernel, physics, self.domain(), walls);
        scheme.delta = self.delta_sph.map_or(0.0, |d| d.delta);
        scheme.les = self.les.map(|l| crate::scheme::Les {
            c_s: l.c_s,
            c_delta: l.c_delta,
            filter: l.filter,
            cap: l.cap,
        });
        scheme.faces = self
            .faces
            .map(|fc| crate::scheme::faces::drag(f.nu, fc.gap, fc.omega));
        let g = f.gravity[0].hypot(f.gravity[1]);
        scheme.tank = self.tank.as_ref().map(|t| t.build(g)).transpose()?;
        let control = self.time_step_control(scheme.tank.as_ref());
        Ok((scheme, control))
    }

    /// The structure's state at t = 0: a sway rig's X(0), Ẋ(0) or a roll rig's θ(0), θ'(0).
    fn initial_rig(&self) -> crate::particles::RigState {
        let tank = self.tank.as_ref();
        let (x, v) = match (
            tank.and_then(|t| t.rig.as_ref()),
            tank.and_then(|t| t.roll_rig.as_ref()),
        ) {
            (Some(r), _) => (r.x0, r.v0),
            (None, Some(r)) => (r.theta0, r.omega0),
            (None, None) => (0.0, 0.0),
        };
        crate::particles::RigState { x, v, a: 0.0 }
    }

    /// The packing's settling of `state` (docs/theory.md §4.4), with the `[packing]` table's
    /// values or their defaults; None without the table.
    pub fn settling(&self, state: &State) -> Option<crate::packing::Settling> {
        let spec = self.packing?;
        let g = self.fluid.gravity;
        let gn = g[0].hypot(g[1]);
        // the fluid's extent along gravity
        let (lo, hi) = state
            .pos
            .iter()
            .map(|p| (p[0] * g[0] + p[1] * g[1]) / gn)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
                (a.min(s), b.max(s))
            });
        let depth = (hi - lo).max(self.particles.dx);
        let t_g = (depth / gn).sqrt();
        let mass: f64 = state.mass.iter().sum();
        Some(crate::packing::Settling {
            damping_time: spec.damping_time.unwrap_or(0.5 * t_g),
            max_time: spec.max_time.unwrap_or(40.0 * t_g),
            tolerance: spec.tolerance,
            energy_scale: mass * gn * depth,
            max_displacement: spec.max_displacement,
        })
    }

    /// The time-step rule of the case (docs/theory.md §4.3): its Courant numbers and the fixed
    /// limits of a moving tank's motion (`Tank::max_dt`), δ-SPH's diffusion, C_δ h/(δ c0), and
    /// δ-LES-SPH's diffusion and eddy viscosity at their caps, and the faces' friction,
    /// Δt ≤ C_F/λ (docs/theory.md §3.6).
    pub(super) fn time_step_control(&self, tank: Option<&crate::motion::Tank>) -> TimeStepControl {
        let motion = tank.map_or(f64::INFINITY, crate::motion::Tank::max_dt);
        let delta = self.delta_sph.map_or(f64::INFINITY, |d| {
            crate::integrator::COURANT_DELTA * self.h() / (d.delta * self.fluid.c0)
        });
        // δ-LES-SPH: its diffusion at δ_i's cap, its eddy viscosity at ν_T's (§0.5)
        let les = self.les.map_or(f64::INFINITY, |l| {
            let (h, c0) = (self.h(), self.fluid.c0);
            let nu = self.fluid.nu + l.cap * c0 * h / crate::scheme::K_VISC;
            (crate::integrator::COURANT_DELTA * h / (l.cap * c0))
                .min(self.time.courant_viscous * h * h / nu)
        });
        let faces = self.faces.map_or(f64::INFINITY, |fc| {
            crate::integrator::COURANT_FACES
                / crate::scheme::faces::drag(self.fluid.nu, fc.gap, fc.omega)
        });
        let t = &self.time;
        TimeStepControl {
            courant_acoustic: t.courant_acoustic,
            courant_viscous: t.courant_viscous,
            courant_force: t.courant_force,
            max_dt: motion.min(delta).min(les).min(faces),
        }
    }

    /// The wall model of the case: the mirrored ghosts of the box's walls, or dummy particles
    /// behind the box's walls and inside every solid.
    pub fn wall_model(&self, support: f64) -> Result<WallModel, CaseError> {
        let model = self.walls.as_ref().map(|w| w.model).unwrap_or_default();
        let domain = self.domain();
        Ok(match model {
            WallModelKind::Mirror => WallModel::Mirror(domain.walls()),
            WallModelKind::Dummy => {
                let dx = self.particles.dx;
                let layers = self
                    .walls
                    .as_ref()
                    .and_then(|w| w.layers)
                    .unwrap_or_else(|| DummyWalls::layers_for(support, dx));
                let mut dw = DummyWalls::for_box(&domain, dx, layers);
                for ((name, polygon), spec) in self.solid_polygons()?.into_iter().zip(&self.solids)
                {
                    let solid = Solid {
                        name: name.to_string(),
                        polygon,
                        no_slip: spec.wall == Side::NoSlip,
                    };
                    dw.add_solid(solid, &domain, dx, layers);
                }
                for p in &self.plates {
                    dw.add_plate(
                        crate::boundary::dummy::PlateWall {
                            name: p.name.clone(),
                            plate: crate::domain::geometry::Plate::new(p.from, p.to),
                            no_slip: p.wall == Side::NoSlip,
                        },
                        &domain,
                        dx,
                        layers,
                    );
                }
                if self.walls.as_ref().map(|w| w.pressure) == Some(WallPressure::Conserving) {
                    let kernel = crate::kernel::WendlandC2::new(0.5 * support, 2);
                    dw.conserving = Some(WallFill::new(&dw, &kernel, &domain));
                }
                WallModel::Dummy(Arc::new(dw))
            }
        })
    }

    /// What the set-up did to the outlines: one line per solid or region polygon whose vertices
    /// were thinned to [`OUTLINE_TOLERANCE`] (for the run's log).
    pub fn outline_notes(&self) -> Vec<String> {
        let dx = self.particles.dx;
        let named =
            self.solids
                .iter()
                .map(|s| (format!("solid `{}`", s.name), &s.polygon))
                .chain(
                    self.regions.iter().enumerate().filter_map(|(k, r)| {
                        r.polygon.as_ref().map(|p| (format!("regions[{k}]"), p))
                    }),
                );
        named
            .filter_map(|(what, pts)| {
                let poly = Polygon::new(pts).ok()?;
                let kept = poly.simplified(OUTLINE_TOLERANCE * dx).edges();
                (kept < poly.edges()).then(|| {
                    format!(
                        "{what}: {} vertices thinned to {kept} (outline kept to within Δx/{:.0})",
                        poly.edges(),
                        1.0 / OUTLINE_TOLERANCE
                    )
                })
            })
            .collect()
    }

    /// The solids' names and polygons.
    pub(super) fn solid_polygons(&self) -> Result<Vec<(&str, Polygon)>, CaseError> {
        self.solids
            .iter()
            .enumerate()
            .map(|(k, s)| {
                Polygon::new(&s.polygon)
                    .map(|p| {
                        let p = p.simplified(OUTLINE_TOLERANCE * self.particles.dx);
                        (s.name.as_str(), p)
                    })
                    .map_err(|e| {
                        invalid(
                            &format!("solids[{k}].polygon"),
                            format!("(solid `{}`)", s.name),
                            e.to_string(),
                        )
                    })
            })
            .collect()
    }
}
