//! The rates pass: the ghost pairs of each fluid particle (gathered) and its rates from those and
//! the fluid-fluid sums, with the powers of the energy budget (docs/theory.md §3.2, §5) summed in
//! a fixed order.

use super::equations::p_over_rho2;
use super::ghost_pairs::{GhostPairs, Point};
use super::workspace::{FluidSorted, PairSums, Workspace};
use super::{ParticleRates, Physics, Powers, Reduction};
use crate::boundary::dummy::Contact;
use crate::domain::geometry::Occluders;
use crate::kernel::WendlandC2;
use crate::ledger::Budget;
use crate::parallel;
use crate::particles::DIM;
use rayon::prelude::*;

/// Points per chunk of the rates pass (chunks are cut into the threads' runs by the work of the
/// last evaluation: the ghost pairs make the bottom rows the heaviest).
const RATES_CHUNK: usize = 512;

/// The rates of every fluid particle (kept in cell order in the workspace) and the summed powers.
#[allow(clippy::too_many_arguments)]
pub(super) fn pass(
    ws: &mut Workspace,
    kernel: &WendlandC2,
    ph: &Physics,
    reduction: Reduction,
    contact: Option<&Contact>,
    occ: Option<&Occluders>,
    avx2: bool,
    faces: Option<f64>,
) -> Powers {
    let n = ws.fluid_cells.len();
    let fs = &ws.fluid;
    // Ghost pairs (gathered) and the rates of every fluid particle, in cell order.
    let (acc, acc_up, gs, gc) = (&ws.acc, &ws.acc_up, &ws.ghost, &ws.ghost_cells);
    let (delta, sgs, delta_factor) = (&ws.delta_drho, &ws.sgs, ws.delta_factor);
    let with_ghosts = !gs.x.is_empty();
    let gp = GhostPairs::new(gs, gc, &ws.ghost_reach, kernel, ph.mu, occ, avx2);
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
                *o = finish_rates(k, &fl, fs, &gp, with_ghosts, ph, contact);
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
                if let Some(lambda) = faces {
                    // the front and back faces' friction −λu, its work into heat (§3.6); a
                    // force of the tank on the liquid, so in the loads on the tank too
                    let r = &mut o.0;
                    let u = [fs.ux[k], fs.uz[k]];
                    r.acc[0] -= lambda * u[0];
                    r.acc[1] -= lambda * u[1];
                    let q = lambda * (u[0] * u[0] + u[1] * u[1]);
                    r.de += q;
                    r.p_faces = -fs.mass[k] * q;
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
            faces: r.p_faces,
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
    gp: &GhostPairs,
    with_ghosts: bool,
    ph: &Physics,
    contact: Option<&Contact>,
) -> (ParticleRates, u32) {
    let ui = [fs.ux[k], fs.uz[k]];
    let (rho_i, inv_rho_i, p_i, m_i) = (fs.rho[k], fs.inv_rho[k], fs.p[k], fs.mass[k]);
    // a dummy wall only pushes: a fluid particle in tension is not pulled into it
    // (docs/theory.md §3.3); the mirrored ghosts keep the paper's p_i
    let p_wall_i = if gp.gs.push_only { p_i.max(0.0) } else { p_i };
    let mut pairs = fl.pairs;
    let (mut drho_g, mut a_pg, mut a_vg) = (0.0, [0.0; DIM], [0.0; DIM]);
    if with_ghosts {
        let pt = Point {
            k,
            u: ui,
            inv_rho: inv_rho_i,
            p_wall: p_wall_i,
        };
        let g = gp.sums(fs, pt);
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
    let c = gp.kernel.grad_constants().0;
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
            p_faces: 0.0,
        },
        pairs,
    )
}
