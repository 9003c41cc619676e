//! The rates pass: the ghost pairs of each fluid particle (gathered) and its rates from those and
//! the fluid-fluid sums, with the powers of the energy budget (docs/theory.md §3.2, §5) summed in
//! a fixed order.

use super::equations::{self, p_over_rho2};
use super::workspace::{FluidSorted, GhostSorted, PairSums, Workspace};
use super::{ParticleRates, Physics, Powers, Reduction};
use crate::boundary::dummy::Contact;
use crate::domain::geometry::Occluders;
use crate::kernel::WendlandC2;
use crate::ledger::Budget;
use crate::neighbours::CellList;
use crate::parallel;
use crate::particles::DIM;
use rayon::prelude::*;

/// Points per chunk of the rates pass (chunks are cut into the threads' runs by the work of the
/// last evaluation: the ghost pairs make the bottom rows the heaviest).
const RATES_CHUNK: usize = 512;

/// The rates of every fluid particle (kept in cell order in the workspace) and the summed powers.
pub(super) fn pass(
    ws: &mut Workspace,
    kernel: &WendlandC2,
    ph: &Physics,
    reduction: Reduction,
    contact: Option<&Contact>,
    occ: Option<&Occluders>,
) -> Powers {
    let n = ws.fluid_cells.len();
    let fs = &ws.fluid;
    // Ghost pairs (gathered) and the rates of every fluid particle, in cell order.
    let (acc, acc_up, gs, gc) = (&ws.acc, &ws.acc_up, &ws.ghost, &ws.ghost_cells);
    let (delta, sgs, delta_factor) = (&ws.delta_drho, &ws.sgs, ws.delta_factor);
    let with_ghosts = !gs.x.is_empty();
    // One parallel pass over fixed chunks of the cell order, written in place: the rates of
    // every particle and, for the ordered reduction, each chunk's powers summed in order (then
    // the chunks' sums in order below): bitwise the same for any thread count. The chunks are
    // cut into the threads' runs by the work each did in the last evaluation (points + ghost
    // pairs; on the first, points).
    let g = ph.gravity;
    let term = |k: usize, o: &(ParticleRates, u32)| particle_powers(k, o, fs, g, contact);
    let ordered = reduction == Reduction::Ordered;
    ws.sorted_rates.resize(n, Default::default());
    ws.partials
        .resize(n.div_ceil(RATES_CHUNK), Powers::default());
    let chunks = n.div_ceil(RATES_CHUNK);
    if ws.rates_work.len() != chunks {
        ws.rates_work.clear();
        ws.rates_work.resize(chunks, RATES_CHUNK);
    }
    let items: Vec<_> = ws
        .sorted_rates
        .chunks_mut(RATES_CHUNK)
        .zip(ws.partials.iter_mut())
        .zip(ws.rates_work.iter_mut())
        .enumerate()
        .collect();
    parallel::for_each_balanced(
        items,
        |(_, (_, work))| **work,
        |(c, ((out, partial), work))| {
            let mut sum = Powers::default();
            let mut ghost_pairs = 0;
            for (t, o) in out.iter_mut().enumerate() {
                let k = c * RATES_CHUNK + t;
                let fl = acc.at(k, acc_up);
                *o = finish_rates(k, &fl, fs, gs, gc, with_ghosts, kernel, ph, contact, occ);
                // δ-SPH's D_i: from the pair sums, or (δ-LES-SPH) its own pass
                let d = match delta_factor {
                    Some(f) => Some(f * fl.diff / fs.vol[k]),
                    None => delta.get(k).copied(),
                };
                if let Some(d) = d {
                    // δ-SPH: D_i joins Dρ/Dt, and with it the compressible power and the heating
                    // (docs/theory.md §0.4)
                    let r = &mut o.0;
                    let (p_i, inv_rho) = (fs.p[k], fs.inv_rho[k]);
                    let p_rho2 = super::equations::p_over_rho2(p_i, inv_rho);
                    r.drho += d;
                    r.de += p_rho2 * d;
                    r.p_c += fs.mass[k] * p_rho2 * d;
                    r.p_delta = fs.mass[k] * p_rho2 * d;
                }
                if let Some(&[ax, az, heat]) = sgs.get(k) {
                    // δ-LES-SPH's eddy viscosity: its acceleration, its work into heat (§0.5)
                    let r = &mut o.0;
                    r.acc[0] += ax;
                    r.acc[1] += az;
                    r.de += heat;
                    r.p_sgs = fs.mass[k] * (fs.ux[k] * ax + fs.uz[k] * az);
                }
                ghost_pairs += (o.1 - fl.pairs) as usize;
                if ordered {
                    sum = sum.add(&term(k, o));
                }
            }
            *partial = sum;
            *work = out.len() + ghost_pairs;
        },
    );
    let sorted = &ws.sorted_rates;
    let mut pw = match reduction {
        Reduction::Ordered => ws.partials.iter().fold(Powers::default(), |a, b| a.add(b)),
        Reduction::Unordered => (0..n)
            .into_par_iter()
            .fold(Powers::default, |a, k| a.add(&term(k, &sorted[k])))
            .reduce(Powers::default, |a, b| a.add(&b)),
    };
    pw.max_speed = pw.max_speed.sqrt();
    pw.max_acc = pw.max_acc.sqrt();
    pw
}

/// The terms of one particle in the summed [`Powers`] (inlined: returned through the stack, its
/// fields were stored one by one and read back in pairs, a stalled store forward per field).
#[inline(always)]
fn particle_powers(
    k: usize,
    (r, pairs): &(ParticleRates, u32),
    fs: &FluidSorted,
    g: [f64; DIM],
    contact: Option<&Contact>,
) -> Powers {
    let (u, m) = ([fs.ux[k], fs.uz[k]], fs.mass[k]);
    Powers {
        budget: Budget {
            c: r.p_c,
            db: r.p_db_fluid + r.p_visc_wall,
            visc_wall: r.p_visc_wall,
            wall: r.p_wall_p,
            delta: r.p_delta,
            sgs: r.p_sgs,
            ..Budget::default()
        },
        p_gravity: m * (g[0] * u[0] + g[1] * u[1]),
        dek_dt: m * (u[0] * r.acc[0] + u[1] * r.acc[1]),
        dei_dt: m * r.de,
        // squared here, the square root of the maxima taken once below (the same value:
        // √ is monotone)
        max_speed: u[0] * u[0] + u[1] * u[1],
        max_acc: r.acc[0] * r.acc[0] + r.acc[1] * r.acc[1],
        max_approach: contact.map_or(0.0, |c| c.approach_rate([fs.x[k], fs.z[k]], u)),
        pairs: *pairs as u64,
        // before any body force of a moving tank (added by `body::pass`): a − g is what the
        // pairs and the walls give
        wall_force: [m * (r.acc[0] - g[0]), m * (r.acc[1] - g[1])],
        wall_moment: m * (fs.x[k] * (r.acc[1] - g[1]) - fs.z[k] * (r.acc[0] - g[0])),
    }
}

/// The ghost-pair sums (the equations of [`super::equations`], with the ghost velocities of the
/// wall model, docs/theory.md §3.2) for the fluid point `k` (cell order), gathered, and its rates
/// from those and the fluid-fluid sums `fl`.
#[allow(clippy::too_many_arguments)]
#[inline]
fn finish_rates(
    k: usize,
    fl: &PairSums,
    fs: &FluidSorted,
    gs: &GhostSorted,
    gc: &CellList,
    with_ghosts: bool,
    kernel: &WendlandC2,
    ph: &Physics,
    contact: Option<&Contact>,
    occ: Option<&Occluders>,
) -> (ParticleRates, u32) {
    let ui = [fs.ux[k], fs.uz[k]];
    let (rho_i, inv_rho_i, p_i, m_i) = (fs.rho[k], fs.inv_rho[k], fs.p[k], fs.mass[k]);
    let mu = ph.mu;
    // a dummy wall only pushes: a fluid particle in tension is not pulled into it
    // (docs/theory.md §3.3); the mirrored ghosts keep the paper's p_i
    let p_wall_i = if gs.push_only { p_i.max(0.0) } else { p_i };
    let mut pairs = fl.pairs;
    let (mut drho_g, mut a_pg, mut a_vg) = (0.0, [0.0; DIM], [0.0; DIM]);
    if with_ghosts {
        let g = ghost_sums(k, ui, inv_rho_i, p_wall_i, fs, gs, gc, kernel, mu, occ);
        (drho_g, a_pg, a_vg) = (g.drho, g.a_p, g.a_v);
        pairs += g.pairs;
    }
    if let Some(c) = contact {
        // the wall's contact repulsion, a normal wall force: its work is part of P_wall,p
        let a = c.acceleration([fs.x[k], fs.z[k]]);
        a_pg[0] += a[0];
        a_pg[1] += a[1];
    }
    // the fluid-fluid sums, weighted by V_i V_j, without the kernel constant c of
    // F = c (1 - r/2h)³ and the ½ of the heating (see `fluid_pairs`): ×ρ_i²/m_i and ×1/m_i
    let c = kernel.grad_constants().0;
    let inv_m = 1.0 / m_i;
    let (drho_f, a_f, heat_f) = (
        rho_i * rho_i * inv_m * (c * fl.drho),
        [inv_m * (c * fl.a[0]), inv_m * (c * fl.a[1])],
        inv_m * (0.5 * c * fl.heat),
    );
    let drho = drho_f + drho_g;
    let acc = [
        a_f[0] + a_pg[0] + a_vg[0] + ph.gravity[0],
        a_f[1] + a_pg[1] + a_vg[1] + ph.gravity[1],
    ];
    let p_rho2 = p_over_rho2(p_i, inv_rho_i);
    // wall viscous work goes into heat: ė_i += -u_i·a_i^{visc,ghost}   (docs/theory.md §3.2)
    let u_avg = ui[0] * a_vg[0] + ui[1] * a_vg[1];
    // De/Dt = (p_i/ρ_i²) Dρ_i/Dt + viscous heating   (IV.24 corrected, docs/theory.md §0)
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
            p_delta: 0.0,
            p_sgs: 0.0,
        },
        pairs,
    )
}

/// Particle k's sums over the wall's ghosts: the continuity term and the pressure and viscous
/// accelerations (Dρ_i/Dt and a_i of IV.24 with the ghosts' fields), and the pairs visited.
struct GhostSums {
    drho: f64,
    a_p: [f64; DIM],
    a_v: [f64; DIM],
    pairs: u32,
}

#[allow(clippy::too_many_arguments)]
fn ghost_sums(
    k: usize,
    ui: [f64; DIM],
    inv_rho_i: f64,
    p_wall_i: f64,
    fs: &FluidSorted,
    gs: &GhostSorted,
    gc: &CellList,
    kernel: &WendlandC2,
    mu: f64,
    occ: Option<&Occluders>,
) -> GhostSums {
    let rho_i = fs.rho[k];
    let (mut drho_g, mut a_pg, mut a_vg, mut pairs) = (0.0, [0.0; DIM], [0.0; DIM], 0u32);
    let support2 = gc.support2();
    // with plates: the point's view is cut by them
    let occ = occ.filter(|o| !gs.face.is_empty() && o.near([fs.x[k], fs.z[k]]));
    let conserving = gs.conserving;
    gc.for_each_cell([fs.x[k], fs.z[k]], |range, shift| {
        let (px, pz) = (fs.x[k] - shift[0], fs.z[k] - shift[1]);
        for j in range {
            let rij = [px - gs.x[j], pz - gs.z[j]];
            let r2 = rij[0] * rij[0] + rij[1] * rij[1];
            if r2 >= support2 || r2 == 0.0 {
                continue;
            }
            // a plate's wall particle is seen from its own face's side of the plate's strip
            // only, any other if no plate separates it (§3.4)
            if let Some(o) = occ {
                let q = [gs.x[j], gs.z[j]];
                let visible = match gs.face[j] {
                    0 => !o.blocked([px, pz], q),
                    tag => o.plates[((tag - 1) / 2) as usize].shows((tag - 1) % 2, [px, pz]),
                };
                if !visible {
                    continue;
                }
            }
            pairs += 1;
            let f = kernel.grad_factor(r2.sqrt());
            let v_j = gs.vol[j];
            // m_j/(ρ_iρ_j) = V_j/ρ_i
            let coef = v_j * inv_rho_i;
            if conserving {
                // the conserving pair (§3.5): continuity with the wall at rest, the fluid
                // particle's own p_i with V_j/ρ_i, the wall's q_j (a function of its fill) with
                // the nominal V_j/ρ0
                let uji_r = equations::uji_dot_rij(ui, [gs.umx[j], gs.umz[j]], rij);
                drho_g += equations::continuity(rho_i, v_j, f, uji_r);
                let cp = equations::pressure_factor(coef, p_wall_i, 0.0, f)
                    + equations::pressure_factor(v_j * gs.inv_rho0, 0.0, gs.p[j], f);
                a_pg[0] += cp * rij[0];
                a_pg[1] += cp * rij[1];
            } else {
                // continuity and pressure with the mirrored velocity
                let uji_r = equations::uji_dot_rij(ui, [gs.umx[j], gs.umz[j]], rij);
                drho_g += equations::continuity(rho_i, v_j, f, uji_r);
                let cp = equations::pressure_factor(coef, p_wall_i, gs.p[j], f);
                a_pg[0] += cp * rij[0];
                a_pg[1] += cp * rij[1];
            }
            // viscous with the ghost's viscous velocity (-u at a no-slip wall)
            let uvji_r = equations::uji_dot_rij(ui, [gs.uvx[j], gs.uvz[j]], rij);
            let pi_ij = equations::pi_ij(uvji_r, r2);
            let cv = equations::viscous_factor(mu, coef, pi_ij, f);
            a_vg[0] += cv * rij[0];
            a_vg[1] += cv * rij[1];
        }
    });
    GhostSums {
        drho: drho_g,
        a_p: a_pg,
        a_v: a_vg,
        pairs,
    }
}
