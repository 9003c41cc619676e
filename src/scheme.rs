//! Right-hand side of the WCSPH scheme (paper eq. IV.24–IV.25 with the corrections of spec
//! `methods.md` §0, as written out in spec §2), and the exact power bookkeeping of spec §3.2/§5.
//!
//! The scheme knows nothing of output: it maps a state to rates and powers.

use crate::boundary::{DIM, Domain, GhostParams, Ghosts, Vec2, Wall, build_ghosts};
use crate::kernel::WendlandC2;
use crate::neighbours::{CellList, NeighbourError};
use rayon::prelude::*;

/// Physical constants of the scheme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Physics {
    pub rho0: f64,
    pub c0: f64,
    /// Dynamic viscosity μ = ρ0 ν.
    pub mu: f64,
    pub gravity: Vec2,
}

impl Physics {
    /// Linear state equation p = c0² (ρ - ρ0)   (paper eq. II.2).
    #[inline]
    pub fn pressure(&self, rho: f64) -> f64 {
        self.c0 * self.c0 * (rho - self.rho0)
    }
}

/// Monaghan–Cleary constant K = 2(n + 2)   (paper eq. IV.25).
pub const K_VISC: f64 = 2.0 * (DIM as f64 + 2.0);

/// Rates of one fluid particle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ParticleRates {
    /// Dρ/Dt (fluid and ghost neighbours).
    pub drho: f64,
    /// Du/Dt including gravity.
    pub acc: Vec2,
    /// De/Dt.
    pub de: f64,
    /// m (p/ρ²) Dρ/Dt: contribution to P_C (eq. IV.28, spec §5.1).
    pub p_c: f64,
    /// Contribution to the fluid-fluid P_{D+B} (spec §0.2), ≤ 0.
    pub p_db_fluid: f64,
    /// m u·a^{visc,ghost}: viscous power at the walls, ≤ 0 (spec §3.2, P_visc,wall).
    pub p_visc_wall: f64,
    /// m [u·a^{p,ghost} + (p/ρ²)(Dρ/Dt)^{ghost}]: ghost pressure power (spec §3.2, P_wall,p).
    pub p_wall_p: f64,
}

/// Summed powers of one right-hand-side evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Powers {
    /// P_C^SPH = Σ m (p/ρ²) Dρ/Dt   (eq. IV.28, corrected; spec §5.1).
    pub p_c: f64,
    /// P_{D+B}^SPH including the wall viscous part (spec §5.1), ≤ 0.
    pub p_db: f64,
    /// The wall part of P_{D+B} (P_visc,wall, spec §3.2), ≤ 0.
    pub p_visc_wall: f64,
    /// P_wall,p (spec §3.2).
    pub p_wall: f64,
    /// Power of gravity Σ m g·u = -dE_P/dt.
    pub p_gravity: f64,
    /// Σ m u·a (= dE_K/dt).
    pub dek_dt: f64,
    /// Σ m ė (= dE_I/dt).
    pub dei_dt: f64,
    /// max |u| over fluid particles.
    pub max_speed: f64,
    /// max |a| over fluid particles.
    pub max_acc: f64,
    /// Number of ordered (fluid, neighbour) pairs inside the support, neighbour ≠ self.
    pub pairs: u64,
}

impl Powers {
    /// Sums of the powers and counts, maxima of the speeds.
    fn add(mut self, o: &Powers) -> Powers {
        self.p_c += o.p_c;
        self.p_db += o.p_db;
        self.p_visc_wall += o.p_visc_wall;
        self.p_wall += o.p_wall;
        self.p_gravity += o.p_gravity;
        self.dek_dt += o.dek_dt;
        self.dei_dt += o.dei_dt;
        self.max_speed = self.max_speed.max(o.max_speed);
        self.max_acc = self.max_acc.max(o.max_acc);
        self.pairs += o.pairs;
        self
    }
}

/// Reusable storage for right-hand-side evaluations (no allocation once warmed up).
#[derive(Debug, Default)]
pub struct Workspace {
    pub ghosts: Ghosts,
    pub cells: CellList,
    /// All points: fluid first, then ghosts.
    pos: Vec<Vec2>,
    vel_mirror: Vec<Vec2>,
    vel_viscous: Vec<Vec2>,
    rho: Vec<f64>,
    p: Vec<f64>,
    mass: Vec<f64>,
    fluid_p: Vec<f64>,
    /// Rates of the last evaluation, per fluid particle.
    pub rates: Vec<ParticleRates>,
    pair_counts: Vec<u32>,
    /// Point data in cell order (structure of arrays) for the pair loop.
    sorted: Sorted,
    /// Cell-ordered indices of the fluid points, and their rates in that order.
    targets: Vec<usize>,
    target_rates: Vec<(ParticleRates, u32)>,
}

/// Point data in cell order.
#[derive(Debug, Default)]
struct Sorted {
    x: Vec<f64>,
    z: Vec<f64>,
    umx: Vec<f64>,
    umz: Vec<f64>,
    uvx: Vec<f64>,
    uvz: Vec<f64>,
    rho: Vec<f64>,
    p: Vec<f64>,
    vol: Vec<f64>,
    mass: Vec<f64>,
    ghost: Vec<bool>,
}

/// How the per-particle powers are summed into the totals of [`Powers`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reduction {
    /// Serially in particle order: bitwise the same for any thread count (the default).
    #[default]
    Ordered,
    /// A parallel tree reduction (rayon fold/reduce): the grouping of the sums depends on the
    /// thread count and on work stealing, so totals may differ in the last bits between runs.
    /// Kept to measure what determinism costs (`sph-energy bench --determinism`).
    Unordered,
}

/// The scheme: kernel, physics and boundaries.
#[derive(Debug, Clone)]
pub struct Scheme {
    pub kernel: WendlandC2,
    pub physics: Physics,
    pub domain: Domain,
    pub reduction: Reduction,
    walls: Vec<Wall>,
}

impl Scheme {
    pub fn new(kernel: WendlandC2, physics: Physics, domain: Domain) -> Self {
        let walls = domain.walls();
        Self {
            kernel,
            physics,
            domain,
            reduction: Reduction::Ordered,
            walls,
        }
    }

    /// Evaluate the rates of all fluid particles (stored in `ws.rates`) and the summed powers.
    pub fn rhs(
        &self,
        ws: &mut Workspace,
        pos: &[Vec2],
        vel: &[Vec2],
        rho: &[f64],
        mass: &[f64],
    ) -> Result<Powers, NeighbourError> {
        let n = pos.len();
        let ph = self.physics;
        ws.fluid_p.clear();
        ws.fluid_p.extend(rho.iter().map(|&r| ph.pressure(r)));
        build_ghosts(
            &self.walls,
            &GhostParams {
                support: self.kernel.support(),
                rho0: ph.rho0,
                c0: ph.c0,
                gravity: ph.gravity,
            },
            pos,
            vel,
            &ws.fluid_p,
            mass,
            &mut ws.ghosts,
        );
        let g = &ws.ghosts;
        ws.pos.clear();
        ws.pos.extend_from_slice(pos);
        ws.pos.extend_from_slice(&g.pos);
        ws.vel_mirror.clear();
        ws.vel_mirror.extend_from_slice(vel);
        ws.vel_mirror.extend_from_slice(&g.vel_mirror);
        ws.vel_viscous.clear();
        ws.vel_viscous.extend_from_slice(vel);
        ws.vel_viscous.extend_from_slice(&g.vel_viscous);
        ws.rho.clear();
        ws.rho.extend_from_slice(rho);
        ws.rho.extend_from_slice(&g.rho);
        ws.p.clear();
        ws.p.extend_from_slice(&ws.fluid_p);
        ws.p.extend_from_slice(&g.p);
        ws.mass.clear();
        ws.mass.extend_from_slice(mass);
        ws.mass.extend_from_slice(&g.mass);
        ws.cells
            .build(&ws.pos, &self.domain, self.kernel.support())?;

        // Gather the point data in cell order so that the pair loop reads contiguous memory.
        let order = ws.cells.order();
        let spos = ws.cells.sorted_positions();
        let ntot = order.len();
        let so = &mut ws.sorted;
        for v in [
            &mut so.x,
            &mut so.z,
            &mut so.umx,
            &mut so.umz,
            &mut so.uvx,
            &mut so.uvz,
            &mut so.rho,
            &mut so.p,
            &mut so.vol,
            &mut so.mass,
        ] {
            v.clear();
        }
        so.ghost.clear();
        ws.targets.clear();
        for (k, &j) in order.iter().enumerate() {
            so.x.push(spos[k][0]);
            so.z.push(spos[k][1]);
            so.umx.push(ws.vel_mirror[j][0]);
            so.umz.push(ws.vel_mirror[j][1]);
            so.uvx.push(ws.vel_viscous[j][0]);
            so.uvz.push(ws.vel_viscous[j][1]);
            so.rho.push(ws.rho[j]);
            so.p.push(ws.p[j]);
            so.vol.push(ws.mass[j] / ws.rho[j]);
            so.mass.push(ws.mass[j]);
            so.ghost.push(j >= n);
            if j < n {
                ws.targets.push(k);
            }
        }
        debug_assert_eq!(ntot, ws.pos.len());
        let cells = &ws.cells;
        let kernel = &self.kernel;
        let so = &ws.sorted;
        ws.targets
            .par_iter()
            .with_min_len(64)
            .map(|&k| particle_rates(k, so, cells, kernel, &ph))
            .collect_into_vec(&mut ws.target_rates);
        let mut rates = std::mem::take(&mut ws.rates);
        let mut counts = std::mem::take(&mut ws.pair_counts);
        rates.resize(n, ParticleRates::default());
        counts.resize(n, 0);
        for (t, &k) in ws.targets.iter().enumerate() {
            let i = order[k];
            rates[i] = ws.target_rates[t].0;
            counts[i] = ws.target_rates[t].1;
        }
        let g = ph.gravity;
        let term = |i: usize| {
            let r = &rates[i];
            let u = vel[i];
            Powers {
                p_c: r.p_c,
                p_db: r.p_db_fluid + r.p_visc_wall,
                p_visc_wall: r.p_visc_wall,
                p_wall: r.p_wall_p,
                p_gravity: mass[i] * (g[0] * u[0] + g[1] * u[1]),
                dek_dt: mass[i] * (u[0] * r.acc[0] + u[1] * r.acc[1]),
                dei_dt: mass[i] * r.de,
                max_speed: (u[0] * u[0] + u[1] * u[1]).sqrt(),
                max_acc: (r.acc[0] * r.acc[0] + r.acc[1] * r.acc[1]).sqrt(),
                pairs: counts[i] as u64,
            }
        };
        let pw = match self.reduction {
            // Deterministic serial reduction in particle order.
            Reduction::Ordered => (0..n).fold(Powers::default(), |a, i| a.add(&term(i))),
            Reduction::Unordered => (0..n)
                .into_par_iter()
                .fold(Powers::default, |a, i| a.add(&term(i)))
                .reduce(Powers::default, |a, b| a.add(&b)),
        };
        ws.rates = rates;
        ws.pair_counts = counts;
        Ok(pw)
    }
}

/// Pair sums of spec §2 for the fluid point `k` (cell order); ghost points are flagged.
#[inline]
fn particle_rates(
    k: usize,
    so: &Sorted,
    cells: &CellList,
    kernel: &WendlandC2,
    ph: &Physics,
) -> (ParticleRates, u32) {
    let ui = [so.umx[k], so.umz[k]];
    let rho_i = so.rho[k];
    let inv_rho_i = 1.0 / rho_i;
    let p_i = so.p[k];
    let m_i = so.mass[k];
    let mu = ph.mu;
    let support2 = cells.support2();
    let mut drho_f = 0.0;
    let mut drho_g = 0.0;
    let mut a_f = [0.0; DIM];
    let mut a_pg = [0.0; DIM];
    let mut a_vg = [0.0; DIM];
    let mut heat_f = 0.0;
    let mut pairs = 0u32;
    cells.for_each_cell([so.x[k], so.z[k]], |range, shift| {
        let (px, pz) = (so.x[k] - shift[0], so.z[k] - shift[1]);
        for j in range {
            let rij = [px - so.x[j], pz - so.z[j]];
            let r2 = rij[0] * rij[0] + rij[1] * rij[1];
            if r2 >= support2 || j == k || r2 == 0.0 {
                continue;
            }
            pairs += 1;
            // ∇_iW_ij = F(r) r_ij   (spec §1)
            let f = kernel.grad_factor(r2.sqrt());
            let v_j = so.vol[j];
            // m_j/(ρ_iρ_j) = V_j/ρ_i
            let coef = v_j * inv_rho_i;
            // continuity: -ρ_i V_j u_ji·∇_iW_ij   (spec §2)
            let uji_r = (so.umx[j] - ui[0]) * rij[0] + (so.umz[j] - ui[1]) * rij[1];
            let drho = -rho_i * v_j * f * uji_r;
            // pressure: -m_j/(ρ_iρ_j) (p_i + p_j) ∇_iW_ij   (spec §2)
            let cp = -coef * (p_i + so.p[j]) * f;
            // viscous: π_ij = K u_ji·r_ji/|r_ji|² = -K u_ji·r_ij/r²   (eq. IV.25)
            let uvji_r = (so.uvx[j] - ui[0]) * rij[0] + (so.uvz[j] - ui[1]) * rij[1];
            let pi_ij = -K_VISC * uvji_r / r2;
            // μ m_j/(ρ_iρ_j) π_ij ∇_iW_ij   (spec §2)
            let cv = mu * coef * pi_ij * f;
            if !so.ghost[j] {
                drho_f += drho;
                a_f[0] += (cp + cv) * rij[0];
                a_f[1] += (cp + cv) * rij[1];
                // viscous heating (μ/2) m_j/(ρ_iρ_j) π_ij u_ji·∇_iW_ij ≥ 0   (spec §0.2)
                heat_f += 0.5 * cv * uvji_r;
            } else {
                drho_g += drho;
                a_pg[0] += cp * rij[0];
                a_pg[1] += cp * rij[1];
                a_vg[0] += cv * rij[0];
                a_vg[1] += cv * rij[1];
            }
        }
    });
    let drho = drho_f + drho_g;
    let acc = [
        a_f[0] + a_pg[0] + a_vg[0] + ph.gravity[0],
        a_f[1] + a_pg[1] + a_vg[1] + ph.gravity[1],
    ];
    let p_rho2 = p_i * inv_rho_i * inv_rho_i;
    // wall viscous work goes into heat: ė_i += -u_i·a_i^{visc,ghost}   (spec §3.2)
    let u_avg = ui[0] * a_vg[0] + ui[1] * a_vg[1];
    // De/Dt = (p_i/ρ_i²) Dρ_i/Dt + viscous heating   (spec §0.1, §2)
    let de = p_rho2 * drho + heat_f - u_avg;
    let u_apg = ui[0] * a_pg[0] + ui[1] * a_pg[1];
    (
        ParticleRates {
            drho,
            acc,
            de,
            p_c: m_i * p_rho2 * drho,
            p_db_fluid: -m_i * heat_f,
            p_visc_wall: m_i * u_avg,
            p_wall_p: m_i * (u_apg + p_rho2 * drho_g),
        },
        pairs,
    )
}
