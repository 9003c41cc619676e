//! The scheme in any dimension (`scheme::nd`): in 2D it gives the vectorised scheme's rates and
//! powers (the same equations, summed in another order); in 3D still water stays still and the
//! energy budget closes through a dam break.

use sph_energy::boundary::walls_nd::WallsNd;
use sph_energy::boundary::{DIM, WallModel};
use sph_energy::diagnostics::energy::{EnergyOrigin, EnergyScale};
use sph_energy::diagnostics::enstrophy_nd::enstrophy_powers;
use sph_energy::diagnostics::free_surface_nd::surface_term;
use sph_energy::domain::{Domain, Side};
use sph_energy::integrator::{Rk4, nd as ind};
use sph_energy::kernel::WendlandC2;
use sph_energy::ledger::Budget;
use sph_energy::neighbours::CellList;
use sph_energy::packing::{self, Settling};
use sph_energy::particles::{State, Vector};
use sph_energy::scheme::nd::{SchemeNd, WorkspaceNd};
use sph_energy::scheme::{Physics, Workspace};
use std::sync::Arc;

mod common;

/// The largest |a − b| over the pairs, divided by the largest |a|.
fn rel_gap(a: impl Iterator<Item = (f64, f64)>) -> f64 {
    let (mut gap, mut top) = (0.0f64, 0.0f64);
    for (x, y) in a {
        gap = gap.max((x - y).abs());
        top = top.max(x.abs());
    }
    gap / top
}

/// The vectorised passes' rates `ws` and powers `pw` against the plain form's `wn` and `pn`
/// over `n` particles: each rate within 1e-10 of its largest value, each budget term within
/// 1e-10 of the larger of dE_K/dt and P_gravity (that scale returned).
fn assert_rates_agree(
    name: &str,
    n: usize,
    (ws, pw): (&Workspace, &sph_energy::scheme::Powers),
    (wn, pn): (&WorkspaceNd<2>, &sph_energy::scheme::Powers),
) -> f64 {
    let vec = |f: &dyn Fn(usize) -> (f64, f64)| rel_gap((0..n).map(f));
    let drho = vec(&|i| (ws.rate(i).drho, wn.rates[i].drho));
    let ax = vec(&|i| (ws.rate(i).acc[0], wn.rates[i].acc[0]));
    let az = vec(&|i| (ws.rate(i).acc[1], wn.rates[i].acc[1]));
    let de = vec(&|i| (ws.rate(i).de, wn.rates[i].de));
    for (what, g) in [("Dρ/Dt", drho), ("a_x", ax), ("a_z", az), ("De/Dt", de)] {
        assert!(g < 1e-10, "{name}: {what}: {g:e} of its largest value");
    }
    let scale = pw.dek_dt.abs().max(pw.p_gravity.abs());
    for (t, (a, b)) in Budget::TERMS
        .iter()
        .zip(pw.budget.values().into_iter().zip(pn.budget.values()))
    {
        assert!((a - b).abs() <= 1e-10 * scale, "{name}: {}: {a} {b}", t.key);
    }
    scale
}

#[test]
fn in_2d_the_plain_scheme_gives_the_vectorised_scheme_s_rates_and_powers() {
    // the dam break with dummy walls and δ-SPH, 30 steps in so that the flow is under way
    let mut case = common::load_case("dam_break.toml");
    case.particles.dx *= 2.0;
    let setup = case.build().expect("the case builds");
    let (scheme, mut state) = (setup.scheme, setup.state);
    let (mut rk, mut ws) = (Rk4::new(false), Workspace::default());
    for _ in 0..30 {
        rk.step(&scheme, &mut ws, &mut state, &setup.control, f64::INFINITY)
            .unwrap();
    }
    let WallModel::Dummy(dw) = scheme.walls() else {
        panic!("dummy walls")
    };
    // the layers the case laid: the first count that gives as many wall particles
    let nd_walls = {
        let mut l = 1;
        loop {
            let w = WallsNd::<DIM>::for_box(&scheme.domain, dw.dx, l);
            if w.len() >= dw.pos.len() {
                break w;
            }
            l += 1;
        }
    };
    assert_eq!(nd_walls.pos, dw.pos, "the same wall particles");
    let nd = SchemeNd {
        delta: scheme.delta,
        walls: Some(Arc::new(nd_walls)),
        ..SchemeNd::new(scheme.kernel, scheme.physics, scheme.domain.clone())
    };
    assert!(nd.delta > 0.0);
    let s = &state;
    let (pw, _) = sph_energy::integrator::evaluate(
        &scheme, &mut ws, &s.pos, &s.vel, &s.rho, &s.mass, s.t, s.rig,
    )
    .unwrap();
    let mut wn = WorkspaceNd::default();
    let pn = nd
        .rhs(&mut wn, s.t, &s.pos, &s.vel, &s.rho, &s.mass)
        .unwrap();
    assert_rates_agree("dam break", s.len(), (&ws, &pw), (&wn, &pn));
    assert_eq!(pw.pairs, pn.pairs);
    assert!(pw.budget.delta != 0.0 && pw.budget.wall != 0.0);
    for (a, b) in [
        (pw.dek_dt, pn.dek_dt),
        (pw.dei_dt, pn.dei_dt),
        (pw.p_gravity, pn.p_gravity),
        (pw.max_speed, pn.max_speed),
        (pw.max_acc, pn.max_acc),
        (pw.max_approach, pn.max_approach),
    ] {
        assert!((a - b).abs() <= 1e-10 * a.abs().max(1e-300), "{a} {b}");
    }
}

/// The moving tanks of the sloshing cases, prescribed (roll, surge) and on a structure (the
/// sway rig, the roll rig of SPHERIC 9), and a channel periodic along x: the plain form of the
/// scheme (`SchemeNd::plain_of`, what they run with over ranks) gives the vectorised passes'
/// rates, budget and the tank's load, P_ext, P_tank and the rig's acceleration, to round-off.
#[test]
fn moving_tanks_and_a_periodic_channel_in_the_plain_form_give_the_vectorised_rates() {
    let poiseuille = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/poiseuille.toml"),
    )
    .unwrap()
    .replace("[fluid]", "[walls]\nmodel = \"dummy\"\n\n[fluid]");
    for (name, coarsen, steps) in [
        ("sloshing_forced_roll.toml", 5.0, 30),
        ("sloshing_forced_sway.toml", 5.0, 30),
        ("tld_sway.toml", 5.0, 30),
        ("spheric9_water.toml", 1.0, 30),
        ("poiseuille.toml", 1.0, 30),
        ("dam_break_obstacle.toml", 2.0, 700),
    ] {
        let mut case = match name {
            "poiseuille.toml" => sph_energy::case::Case::from_toml(&poiseuille).unwrap(),
            _ => common::load_case(name),
        };
        case.particles.dx *= coarsen;
        let moving = case.tank.is_some();
        let setup = case.build().expect("the case builds");
        let (scheme, mut state) = (setup.scheme, setup.state);
        let (mut rk, mut ws) = (Rk4::new(false), Workspace::default());
        for _ in 0..steps {
            rk.step(&scheme, &mut ws, &mut state, &setup.control, f64::INFINITY)
                .unwrap();
        }
        let nd = SchemeNd::plain_of(&scheme).expect("a plain form");
        if let Some(obstacle) = nd.walls.as_ref().and_then(|w| w.solids.first()) {
            // the front has reached the obstacle: its wall particles are in the sums
            let reach = scheme.kernel.support();
            let (lo, hi) = obstacle.shape.bounds();
            let near = state
                .pos
                .iter()
                .filter(|&&p| (0..2).all(|a| p[a] > lo[a] - reach && p[a] < hi[a] + reach));
            assert!(near.count() > 10, "{name}: the flow meets the obstacle");
        }
        assert_eq!(nd.planar.is_some(), moving, "{name}: the tank moves");
        let s = &state;
        let (pw, sv) = sph_energy::integrator::evaluate(
            &scheme, &mut ws, &s.pos, &s.vel, &s.rho, &s.mass, s.t, s.rig,
        )
        .unwrap();
        let mut wn = WorkspaceNd::default();
        let (pn, sn) = nd
            .rhs_rig(&mut wn, s.t, s.rig, &s.pos, &s.vel, &s.rho, &s.mass)
            .unwrap();
        let scale = assert_rates_agree(name, s.len(), (&ws, &pw), (&wn, &pn));
        if !moving {
            assert!(sv.is_none() && sn.is_none() && pw.budget.wall != 0.0);
            continue;
        }
        assert!(pw.budget.ext != 0.0, "{name}: the frame's body force works");
        let (sv, sn) = (sv.unwrap(), sn.unwrap());
        let f = sv.force[0].abs().max(sv.force[1].abs());
        for (what, a, b, top) in [
            ("F_x", sv.force[0], sn.force[0], f),
            ("F_z", sv.force[1], sn.force[1], f),
            ("M", sv.moment, sn.moment, sv.moment.abs()),
            ("P_ext", sv.p_ext, sn.p_ext, scale),
            ("P_tank", sv.p_tank, sn.p_tank, scale),
            ("P_rig", sv.p_rig, sn.p_rig, scale),
            ("rig a", sv.rig_a, sn.rig_a, sv.rig_a.abs()),
            ("max|a|", pw.max_acc, pn.max_acc, pw.max_acc),
        ] {
            assert!((a - b).abs() <= 1e-10 * top, "{name}: {what}: {a} {b}");
        }
        let rig = name == "tld_sway.toml" || name == "spheric9_water.toml";
        assert_eq!(sv.rig_a != 0.0, rig, "{name}: the structure moves");
    }
}

/// A tank [0, l] with dummy no-slip walls, open at the top, water at rest to `depth` on a
/// lattice of spacing `dx` over a fraction `block` of the tank along x, h = `hdx` Δx, the
/// compressible hydrostatic density (docs/theory.md §4.4), masses ρ Δx^D.
fn tank<const D: usize>(
    l: Vector<D>,
    (depth, block): (f64, f64),
    dx: f64,
    hdx: f64,
    delta: f64,
) -> (SchemeNd<D>, State<D>) {
    let (rho0, c0, g) = (1000.0, 20.0, 9.81);
    let h = hdx * dx;
    let mut sides = [[Side::NoSlip; 2]; D];
    sides[D - 1][1] = Side::Open;
    let domain = Domain {
        lo: [0.0; D],
        hi: l,
        sides,
    };
    let kernel = WendlandC2::new(h, D);
    let walls = WallsNd::for_box(&domain, dx, WallsNd::<D>::layers_for(kernel.support(), dx));
    let mut gravity = [0.0; D];
    gravity[D - 1] = -g;
    let scheme = SchemeNd {
        delta,
        walls: Some(Arc::new(walls)),
        ..SchemeNd::new(kernel, Physics::new(rho0, c0, 1e-6, gravity), domain)
    };
    let n: [usize; D] = std::array::from_fn(|a| {
        let len = match a {
            0 => block * l[0],
            a if a == D - 1 => depth,
            a => l[a],
        };
        (len / dx).round() as usize
    });
    let mut st = State::<D> {
        pos: vec![],
        vel: vec![],
        rho: vec![],
        e: vec![],
        mass: vec![],
        id: vec![],
        t: 0.0,
        acc: Budget::default(),
        rig: Default::default(),
    };
    let total: usize = n.iter().product();
    for q in 0..total {
        let mut rest = q;
        let mut r = [0.0; D];
        for a in (0..D).rev() {
            r[a] = ((rest % n[a]) as f64 + 0.5) * dx;
            rest /= n[a];
        }
        // p = ρ0 c0² (exp(−g (z − d)/c0²) − 1): the compressible hydrostatic state
        let p = rho0 * c0 * c0 * ((-g * (r[D - 1] - depth) / (c0 * c0)).exp() - 1.0);
        let rho = sph_energy::physics::density(c0, rho0, p);
        st.id.push(q as u64);
        st.pos.push(r);
        st.vel.push([0.0; D]);
        st.rho.push(rho);
        st.e.push(0.0);
        st.mass.push(rho * dx.powi(D as i32));
    }
    (scheme, st)
}

/// What a run showed: the largest |residual| of the two closures (IV.32–33) over the steps,
/// divided by the scale and absolute, the largest kinetic energy, the energies at the end.
struct Ran {
    residual: f64,
    residual_abs: f64,
    e_k_max: f64,
    end: sph_energy::diagnostics::energy::Energies,
}

/// Run `state` to `t_end` at the acoustic Courant number `c_a`.
fn run<const D: usize>(scheme: &SchemeNd<D>, state: &mut State<D>, t_end: f64, c_a: f64) -> Ran {
    let (mut ws, mut st) = (WorkspaceNd::default(), ind::StagesNd::default());
    let mut ctl = ind::control_of(scheme);
    ctl.courant_acoustic = c_a;
    let origin = EnergyOrigin::new(state, &scheme.physics);
    let mut scale = EnergyScale::new(origin.e_m0);
    let mut e = origin.frame_energies(state, &scheme.physics, &mut scale);
    let (mut residual, mut residual_abs, mut e_k_max) = (0.0f64, 0.0f64, 0.0f64);
    while state.t < t_end - 1e-12 {
        ind::step(scheme, &mut ws, &mut st, state, &ctl, t_end - state.t).unwrap();
        e = origin.frame_energies(state, &scheme.physics, &mut scale);
        let r = e.residual.abs().max(e.residual_internal.abs());
        residual = residual.max(r);
        residual_abs = residual_abs.max(r * scale.value());
        e_k_max = e_k_max.max(e.e_k);
    }
    Ran {
        residual,
        residual_abs,
        e_k_max,
        end: e,
    }
}

/// The damped settling of the case format's `[packing]` defaults (docs/theory.md §4.4) for
/// water `depth` deep.
fn settled<const D: usize>(
    scheme: &SchemeNd<D>,
    start: &State<D>,
    depth: f64,
    dx: f64,
) -> State<D> {
    let t_g = (depth / 9.81f64).sqrt();
    let m: f64 = start.mass.iter().sum();
    let s = Settling {
        damping_time: 0.5 * t_g,
        max_time: 40.0 * t_g,
        // (the case format's default is 1e-8: 1e-7 halves this test's settling)
        tolerance: 1e-7,
        energy_scale: m * 9.81 * depth,
        max_displacement: 1.0,
    };
    let (st, report) = packing::settle_nd(
        scheme,
        &ind::control_of(scheme),
        start,
        &s,
        dx,
        &mut |_, _, _| {},
    )
    .unwrap();
    assert!(report.converged, "{report:?}");
    st
}

/// Still water settled in a 3D tank stays still: over 0.5 s (≈ 4.5 √(d/g), 42 acoustic
/// periods 2d/c0) the kinetic energy stays below 2e-5 of m g d (the 2D still tank's bound,
/// tests/walls.rs), the particles move less than Δx/10, the floor's pressure is hydrostatic
/// and the budget closes.
#[test]
fn still_water_in_a_3d_tank_stays_still() {
    // h = 2Δx: at 1.3Δx the cubic lattice does not settle (particles at the tank's vertical
    // edges creep up; 1.1Δx moved after 2.3 s of settling), at 2Δx it does
    let (depth, dx) = (0.12, 0.02);
    let (scheme, start) = tank([0.2, 0.12, 0.2], (depth, 1.0), dx, 2.0, 0.1);
    let mut state = settled(&scheme, &start, depth, dx);
    let at_rest = state.clone();
    let mgd = state.mass.iter().sum::<f64>() * 9.81 * depth;
    let ran = run(&scheme, &mut state, 0.5, 1.5);
    assert!(
        ran.e_k_max < 2e-5 * mgd,
        "max E_K {:.3e} of m g d",
        ran.e_k_max / mgd
    );
    let shift = state
        .pos
        .iter()
        .zip(&at_rest.pos)
        .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    assert!(shift < 0.1 * dx, "largest displacement {shift}");
    // the hydrostatic law: the layers' mean pressure falls at ρ0 g with height (a straight-line
    // fit over the layers below the surface layer)
    let layers = (depth / dx).round() as usize;
    let (mut zs, mut ps) = (vec![0.0; layers], vec![0.0; layers]);
    let mut count = vec![0usize; layers];
    for i in 0..state.len() {
        let k = ((state.pos[i][2] / dx) as usize).min(layers - 1);
        zs[k] += state.pos[i][2];
        ps[k] += scheme.physics.pressure(state.rho[i]);
        count[k] += 1;
    }
    let pts: Vec<(f64, f64)> = (0..layers - 1)
        .map(|k| (zs[k] / count[k] as f64, ps[k] / count[k] as f64))
        .collect();
    let (mz, mp) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mz, mp) = (mz / pts.len() as f64, mp / pts.len() as f64);
    let slope = pts.iter().map(|p| (p.0 - mz) * (p.1 - mp)).sum::<f64>()
        / pts.iter().map(|p| (p.0 - mz).powi(2)).sum::<f64>();
    assert!(
        (slope / (-1000.0 * 9.81) - 1.0).abs() < 0.02,
        "dp/dz {slope}"
    );
    let res = ran.residual_abs / mgd;
    assert!(res < 1e-7, "closure residual {res:e} of m g d");
}

#[test]
fn the_budget_closes_through_a_3d_dam_break() {
    // a column 0.2 × 0.1 × 0.2 at the end of a 0.5 × 0.1 × 0.3 tank, Δx 0.0125, to 0.3 s
    // (the front reaches the far wall at ≈ 0.2 s)
    let (scheme, mut state) = tank([0.5, 0.1, 0.3], (0.2, 0.4), 0.0125, 1.3, 0.1);
    let e_p0 = 0.0;
    // at C_a = 0.5: the impact's residual at the default 1.5 is 1e-2, an RK4 error (1.5e-4 at
    // 0.5, the Δt⁴ of the method)
    let ran = run(&scheme, &mut state, 0.3, 0.5);
    let (res, e) = (ran.residual, ran.end);
    let released = -(e.e_p - e_p0);
    assert!(
        released > 0.0 && e.e_k > 0.2 * released,
        "{released} {}",
        e.e_k
    );
    // what the potential energy became: the motion, the losses and the compression
    let lost = -(e.budget.db + e.budget.wall + e.budget.delta);
    assert!(lost > 0.0 && e.budget.db < 0.0 && e.budget.delta < 0.0);
    assert!(
        res < 2e-3,
        "closure residual {res:e} of the energy exchanged"
    );
    let reached = state.pos.iter().map(|p| p[0]).fold(0.0, f64::max);
    assert!(reached > 0.45, "the front at x = {reached}");
}

/// The 2D state `s` extruded `ny` layers of spacing `dx` along y (axis 1): each particle
/// repeated at y = (j + ½)Δx with mass m Δx (a 2D mass is per unit width) and no velocity
/// across.
fn extruded(s: &State<2>, ny: usize, dx: f64) -> State<3> {
    let mut out = State::<3> {
        pos: vec![],
        vel: vec![],
        rho: vec![],
        e: vec![],
        mass: vec![],
        id: vec![],
        t: s.t,
        acc: Budget::default(),
        rig: Default::default(),
    };
    for j in 0..ny {
        let y = (j as f64 + 0.5) * dx;
        for i in 0..s.len() {
            out.pos.push([s.pos[i][0], y, s.pos[i][1]]);
            out.vel.push([s.vel[i][0], 0.0, s.vel[i][1]]);
            out.rho.push(s.rho[i]);
            out.e.push(s.e[i]);
            out.mass.push(s.mass[i] * dx);
            out.id.push((j * s.len() + i) as u64);
        }
    }
    out
}

/// The paper's standing wave (Re 125, ε 0.1, kH = 2π, periodic in x, no-slip dummy floor) at
/// H/Δx = `n` and h = 2Δx in the plain 2D scheme, its energies per unit width every `every`
/// up to `t_end` (E_K/E_M0, ΔE_DB/E_M0); extruded in y over `ny` layers with periodic sides in
/// the 3D scheme when `ny` > 0.
/// (t, E_K/E_M0, ΔE_DB/E_M0, ΔE_ω/E_M0, ΔE_FS/E_M0) of a standing wave's row.
type Row = (f64, f64, f64, f64, f64);

fn standing_wave(n: usize, ny: usize, t_end: f64, every: f64) -> Vec<Row> {
    let mut sw = sph_energy::apps::standing_wave::StandingWave::new(125.0, 0.1, n);
    sw.h_over_dx = 2.0;
    let case = sw.case().unwrap();
    let setup = case.build().unwrap();
    let (sc, st) = (setup.scheme, setup.state);
    let dx = case.particles.dx;
    let mut d2 = sc.domain.clone();
    d2.sides[1][0] = Side::NoSlip;
    let layers = WallsNd::<2>::layers_for(sc.kernel.support(), dx);
    if ny == 0 {
        let scheme = SchemeNd {
            walls: Some(Arc::new(WallsNd::for_box(&d2, dx, layers))),
            ..SchemeNd::new(sc.kernel, sc.physics, d2)
        };
        energy_rows(&scheme, st, t_end, every)
    } else {
        let width = ny as f64 * dx;
        let d3 = Domain {
            lo: [d2.lo[0], 0.0, d2.lo[1]],
            hi: [d2.hi[0], width, d2.hi[1]],
            sides: [d2.sides[0], [Side::Periodic; 2], d2.sides[1]],
        };
        let ph = sc.physics;
        let scheme = SchemeNd {
            walls: Some(Arc::new(WallsNd::for_box(&d3, dx, layers))),
            ..SchemeNd::new(
                WendlandC2::new(sc.kernel.h, 3),
                Physics::new(ph.rho0, ph.c0, ph.nu(), [0.0, 0.0, ph.gravity[1]]),
                d3,
            )
        };
        energy_rows(&scheme, extruded(&st, ny, dx), t_end, every)
    }
}

/// `state` run to `t_end` with rows every `every`: (t, E_K/E_M0, ΔE_DB/E_M0, ΔE_ω/E_M0,
/// ΔE_FS/E_M0), ΔE_ω and ΔE_FS (the surface integral) by the trapezoid rule over the rows.
fn energy_rows<const D: usize>(
    scheme: &SchemeNd<D>,
    mut state: State<D>,
    t_end: f64,
    every: f64,
) -> Vec<Row> {
    let (mut cells, mut cloud) = (CellList::default(), CellList::default());
    let (mut ws, mut stg) = (WorkspaceNd::default(), ind::StagesNd::default());
    let ctl = ind::control_of(scheme);
    let origin = EnergyOrigin::new(&state, &scheme.physics);
    let mut scale = EnergyScale::new(origin.e_m0);
    let mut out: Vec<Row> = vec![];
    let (mut t, mut last) = (0.0, (0.0, 0.0));
    while t <= t_end + 1e-9 {
        while state.t < t - 1e-12 {
            let left = t - state.t;
            ind::step(scheme, &mut ws, &mut stg, &mut state, &ctl, left).unwrap();
        }
        let e = origin.frame_energies(&state, &scheme.physics, &mut scale);
        let (p_omega, _) = enstrophy_powers(
            &state.pos,
            &state.vel,
            &state.rho,
            &state.mass,
            scheme.physics.mu,
            &scheme.kernel,
            &scheme.domain,
            &mut cells,
        )
        .unwrap();
        let w = scheme.walls.as_ref().unwrap();
        let fs = surface_term(
            &state.pos,
            &state.vel,
            &state.rho,
            &state.mass,
            Some((&w.pos, &w.vol)),
            scheme.physics.mu,
            &scheme.kernel,
            &scheme.domain,
            (&mut cloud, &mut cells),
        )
        .unwrap();
        let p = (p_omega / origin.e_m0, fs.p_fs / origin.e_m0);
        let (de, de_fs) = out.last().map_or((0.0, 0.0), |r| {
            (
                r.3 + 0.5 * every * (p.0 + last.0),
                r.4 + 0.5 * every * (p.1 + last.1),
            )
        });
        out.push((t, e.e_k / origin.e_m0, e.budget.db / origin.e_m0, de, de_fs));
        last = p;
        t += every;
    }
    out
}

/// The standing wave extruded in y with periodic sides gives the 2D result per unit width:
/// over 1.6 √(H/g) (a swing of E_K from its start to its next peak, 0.66 T_lin), E_K/E_M0 and
/// ΔE_DB/E_M0 of the 3D run at H/Δx 20 differ from the 2D run's at 20 by less than half of what
/// doubling the 2D resolution changes (the discretisation error: measured 0.17 and 0.10 of it;
/// ΔE_ω 0.13), and the free-surface term's surface integral ΔE_FS less than that change
/// (measured 0.50 of it). ΔE_ω + ΔE_FS is 0.85 of ΔE_DB at H/Δx 20 and 0.97 at 40 (the rest:
/// the floor's boundary layer and the bulk term).
#[test]
fn the_standing_wave_extruded_in_y_gives_the_2d_result_per_unit_width() {
    let t_end = 1.6;
    let (a, b, c) = (
        standing_wave(20, 0, t_end, 0.1),
        standing_wave(40, 0, t_end, 0.1),
        standing_wave(20, 12, t_end, 0.1),
    );
    let gap = |f: fn(&Row) -> f64, x: &[Row], y: &[Row]| {
        x.iter()
            .zip(y)
            .map(|(p, q)| (f(p) - f(q)).abs())
            .fold(0.0, f64::max)
    };
    for (what, f) in [
        ("E_K", (|r: &Row| r.1) as fn(&Row) -> f64),
        ("dE_DB", |r: &Row| r.2),
        ("dE_omega", |r: &Row| r.3),
        ("dE_FS", |r: &Row| r.4),
    ] {
        let (extruded, resolution) = (gap(f, &c, &a), gap(f, &b, &a));
        // the surface integral's elements are a plane's density in 3D, a line's in 2D: a
        // quadrature of its own, held to the discretisation error itself
        let share = if what == "dE_FS" { 1.0 } else { 0.5 };
        assert!(
            extruded < share * resolution,
            "{what}: 3D against 2D {extruded:.4}, 2D at 40 against 20 {resolution:.4}"
        );
    }
    // and the wave did swing: E_K fell below 0.1 and rose past 0.25 of E_M0; the enstrophy
    // term is a part of the viscous loss
    assert!(a.iter().any(|r| r.1 < 0.1) && a.iter().skip(8).any(|r| r.1 > 0.25));
    let last = (a.last().unwrap(), c.last().unwrap());
    eprintln!(
        "dE_omega/dE_DB: 2D {:.3}, 3D {:.3}; dE_FS/dE_DB: 2D {:.3}, 3D {:.3}; 2D at 40: {:.3} {:.3}",
        last.0.3 / last.0.2,
        last.1.3 / last.1.2,
        last.0.4 / last.0.2,
        last.1.4 / last.1.2,
        b.last().unwrap().3 / b.last().unwrap().2,
        b.last().unwrap().4 / b.last().unwrap().2,
    );
    assert!(last.0.3 < 0.0 && last.0.3 > last.0.2);
}
