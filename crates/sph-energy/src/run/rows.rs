//! The rows a run writes from its books: the energy row of `energy.csv` and the decomposition's
//! part of `summary.json`.

use super::health::Monitors;
use crate::case::TankSpec;
use crate::diagnostics::dissipation::Dec;
use crate::diagnostics::dissipation::{fs_by_subtraction, fs_by_subtraction_q, fs_closure};
use crate::diagnostics::energy::Energies;
use crate::ledger::{Budget, Class};
use crate::motion::TankSample;
use crate::records::{
    CycleSummary, DecompositionRow, DecompositionSummary, EnergyRow, ExtrasRow, FacesRow, Groups,
    HeldRow, LesRow, TankRow, TankSummary,
};
use crate::scheme::Powers;

/// The energy row of `e` with the powers `p` (evaluated at its time), the monitors and the
/// decomposition sample.
pub(super) fn energy_row(
    e: &Energies,
    p: &Powers,
    mon: &Monitors,
    dec: Option<&Dec>,
    g: Groups,
    tank: Option<&TankSample>,
) -> EnergyRow {
    EnergyRow {
        t: e.t,
        e_k: e.e_k,
        e_p: e.e_p,
        e_c: e.e_c,
        e_i: e.e_i,
        de_db: e.budget.db,
        de_wall: e.budget.wall,
        residual: e.residual,
        e_m: e.e_k + e.e_p,
        residual_internal: e.residual_internal,
        de_visc_wall: e.budget.visc_wall,
        de_c_int: e.budget.c,
        p_db: p.budget.db,
        p_c: p.budget.c,
        p_wall: p.budget.wall,
        max_mach: mon.max_mach,
        max_density_deviation: mon.max_rho_dev,
        extras: g.extras.then_some(ExtrasRow {
            de_delta: e.budget.delta,
            p_delta: p.budget.delta,
            escaped: mon.escaped as usize,
            p_visc_wall: p.budget.visc_wall,
        }),
        tank: tank.map(|s| {
            let (k, te) = (&s.kin, e.tank.unwrap_or_default());
            TankRow {
                x: k.x[0],
                z: k.x[1],
                theta: k.theta,
                u: k.v[0],
                w: k.v[1],
                omega: k.omega,
                a_x: k.a[0],
                a_z: k.a[1],
                f_x: s.force[0],
                f_z: s.force[1],
                moment: s.moment,
                p_ext: s.p_ext,
                de_ext: e.budget.ext,
                p_tank: s.p_tank,
                w_tank: te.w_tank,
                de_rig: te.de_rig,
                w_rig: te.w_rig,
                de_m_lab: te.de_m_lab,
                residual_lab: te.residual_lab,
                p_rig: s.p_rig,
            }
        }),
        decomposition: dec.map(|s| DecompositionRow::new(p.budget.db, e.budget.db, s)),
        held: g.held.then_some(HeldRow { de_w: e.e_w }),
        faces: g.faces.then_some(FacesRow {
            de_faces: e.budget.faces,
            p_faces: p.budget.faces,
        }),
        les: g.les.then_some(LesRow {
            de_sgs: e.budget.sgs,
            p_sgs: p.budget.sgs,
        }),
    }
}

/// The decomposition at the end of a run, from the last energy row's energies and sample.
pub(super) fn decomposition_summary(last: &Energies, s: &Dec) -> DecompositionSummary {
    let de_db = last.budget.db;
    let de_fs_sub = fs_by_subtraction(de_db, s.de_omega);
    let de_fs_sub_q = fs_by_subtraction_q(de_db, s.de_omega_q, s.de_b_q);
    DecompositionSummary {
        de_omega: s.de_omega,
        de_fs_mls: s.de_fs_mls,
        de_fs_sub,
        enstrophy_share: s.de_omega / de_db,
        fs_mismatch: (s.de_fs_mls - de_fs_sub).abs() / de_fs_sub.abs(),
        de_omega_q: s.de_omega_q,
        de_fs_q: s.de_fs_q,
        de_fs_sub_q,
        de_b_q: s.de_b_q,
        enstrophy_share_q: s.de_omega_q / de_db,
        fs_mismatch_q: (s.de_fs_q - de_fs_sub_q).abs() / de_fs_sub_q.abs(),
        de_db_q: s.de_db_q,
        dissipation_excess_q: (s.de_db_q - de_db) / s.de_db_q.abs(),
        fs_closure_q: fs_closure(s.de_fs_q, s.de_db_q, s.de_omega_q, s.de_b_q),
    }
}

/// Energy rows per drive period that `last_cycle` needs (docs/robustness.md): with fewer the
/// period is not resolved and the cycle is not reported.
pub const CYCLE_ROWS: f64 = 20.0;

/// The tank's part of summary.json from the rows of energy.csv: the totals, the worst lab-frame
/// closure, and for a harmonic drive its last whole period (the energy put in per cycle, what
/// the liquid dissipated, the equivalent damper c_eq = W/(π ω A²)).
pub(super) fn tank_summary(spec: &TankSpec, rows: &[EnergyRow]) -> Option<TankSummary> {
    let last = rows.last()?;
    let tk = last.tank?;
    let max_abs_residual_lab = rows
        .iter()
        .filter_map(|r| r.tank.map(|t| t.residual_lab.abs()))
        .fold(0.0, f64::max);
    let harmonic = spec.harmonic_drive();
    let last_cycle = harmonic.and_then(|(dof, amp, period)| {
        let t_start = last.t - period;
        // a whole period needs rows that resolve it (at least CYCLE_ROWS to the period): the
        // window's start is then interpolated between the two rows about it
        let dt_rows = rows.windows(2).map(|w| w[1].t - w[0].t).fold(0.0, f64::max);
        if t_start < 0.0 || !(dt_rows > 0.0 && dt_rows * CYCLE_ROWS <= period * (1.0 + 1e-9)) {
            return None;
        }
        let k = rows.iter().rposition(|r| r.t <= t_start + 1e-9 * period)?;
        let (r0, r1) = (&rows[k], rows.get(k + 1).unwrap_or(&rows[k]));
        let w = if r1.t > r0.t {
            ((t_start - r0.t) / (r1.t - r0.t)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        // a cumulative quantity at t_start, linear between the rows (second order in dt_rows)
        let at = |f: &dyn Fn(&EnergyRow) -> f64| f(r0) + w * (f(r1) - f(r0));
        // what the liquid lost: −Σ of the ledger's losses (ΔE_{D+B}, ΔE_wall, ΔE_δ)
        // (with conserving walls, what they hold is not lost: their term net of ΔE_w)
        let lost = |r: &EnergyRow| -r.budget_not_held().less(0.0, |t| t.is_loss());
        let w_tank = |r: &EnergyRow| r.tank.map_or(0.0, |t| t.w_tank);
        let m_lab = |r: &EnergyRow| r.tank.map_or(0.0, |t| t.de_m_lab);
        let work_in = tk.w_tank - at(&w_tank);
        let omega = 2.0 * std::f64::consts::PI / period;
        // the period's change of each cumulative term: physical −ΔE_D+B, numerical the gross
        // ΔE_δ, ΔE_wall and residual energy E_K + E_P + E_C − Σ ΔE_X (eq. IV.33; docs/theory.md
        // §5.6)
        let change = |f: &dyn Fn(&EnergyRow) -> f64| f(last) - at(f);
        let of_class = |c: Class| {
            move |r: &EnergyRow| -> f64 {
                let b = r.budget_not_held();
                Budget::TERMS
                    .iter()
                    .zip(b.values())
                    .filter(|(t, _)| t.class == c)
                    .map(|(_, v)| v)
                    .sum()
            }
        };
        // the modelled sub-grid dissipation counts with the physics (docs/theory.md §5.6)
        let physical = -change(&of_class(Class::Physical)) - change(&of_class(Class::Modelled));
        let residual_energy =
            |r: &EnergyRow| r.e_k + r.e_p + r.e_c + r.budget().less(0.0, |t| t.mechanical);
        let numerical = Budget::TERMS
            .iter()
            .enumerate()
            .filter(|(_, t)| t.class == Class::Numerical)
            .map(|(k, _)| change(&|r: &EnergyRow| r.budget_not_held().values()[k]).abs())
            .sum::<f64>()
            + change(&residual_energy).abs();
        Some(CycleSummary {
            dof: dof.to_string(),
            t_start,
            t_end: last.t,
            work_in,
            dissipated: -(lost(last) - at(&lost)),
            stored: (tk.de_m_lab - at(&m_lab))
                + (last.e_c - at(&|r: &EnergyRow| r.e_c))
                + change(&|r: &EnergyRow| r.held.map_or(0.0, |h| h.de_w)),
            physical,
            numerical,
            numerical_share: crate::records::share(numerical, physical),
            c_eq: work_in / (std::f64::consts::PI * omega * amp * amp),
        })
    });
    Some(TankSummary {
        w_tank: tk.w_tank,
        de_ext: tk.de_ext,
        de_rig: tk.de_rig,
        w_rig: tk.w_rig,
        max_abs_residual_lab,
        last_cycle,
    })
}
