//! Thin plates (docs/theory.md §3.4): a plate keeps two levels apart and is a wall to the
//! fluid on each face.

use sph_energy::case::Case;
use sph_energy::records::EnergyRow;
use sph_energy::run::{Quiet, RunConfig, run};
use sph_energy::scheme::Workspace;

mod common;

/// Two compartments split by a plate from the floor to the lid (docs/theory.md §3.4), filled to
/// different levels, 0.4 and 0.2: each keeps its level and stays still (without the plate's cut
/// of the pairs across it the deep side would flow into the shallow one at once); no particle
/// crosses the plate, and the budget with its wall terms closes.
#[test]
fn a_plate_keeps_two_levels_apart() {
    let case = Case::from_toml(
        r#"
name = "two-levels"
[domain]
x = [0.0, 1.0]
z = [0.0, 1.0]
x_min = "no-slip"
x_max = "no-slip"
z_min = "no-slip"
z_max = "no-slip"
[walls]
model = "dummy"
[fluid]
rho0 = 1.0
c0 = 15.0
nu = 0.01
gravity = [0.0, -1.0]
[particles]
dx = 0.025
[[regions]]
x = [0.0, 0.5]
z = [0.0, 0.4]
p = "rho0*c0^2*(exp(-g*(z - 0.4)/c0^2) - 1)"
[[regions]]
x = [0.5, 1.0]
z = [0.0, 0.2]
p = "rho0*c0^2*(exp(-g*(z - 0.2)/c0^2) - 1)"
[initial]
p = "0"
[[plates]]
name = "wall"
wall = "no-slip"
from = [0.5, 0.0]
to = [0.5, 1.0]
[delta_sph]
delta = 0.1
[time]
t_end = 3.0
energy_interval = 0.05
"#,
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("sph-energy-plate-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = RunConfig {
        snapshots: false,
        decomposition: false,
        ..RunConfig::new(&dir)
    };
    let summary = run(&case, &cfg, &mut Quiet).unwrap();
    let rows = EnergyRow::read(&dir.join("energy.csv")).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    // the kinetic energy stays a small fraction of what levelling would release: ρ g w h²/2 of
    // each column, 0.04 + 0.01, against 0.045 at the common level 0.3 (per unit width)
    let release = 0.04 + 0.01 - 0.045;
    let ek_max = rows.iter().map(|r| r.e_k).fold(0.0, f64::max);
    let worst = rows
        .iter()
        .filter(|r| r.t > 0.5)
        .map(|r| r.residual.abs())
        .fold(0.0, f64::max);
    eprintln!(
        "two levels: max E_K {ek_max:.3e} (levelling would release ~{release:.3e}), ΔE_P {:.3e}, max |residual| {worst:.2e}, warnings {:?}",
        rows.last().unwrap().e_p,
        summary.warnings
    );
    assert!(ek_max < 0.02 * release, "{ek_max}");
    assert!(rows.last().unwrap().e_p.abs() < 0.02 * release);
    assert!(worst < 5e-3, "{worst}");
}

/// A plate is a wall to the fluid on each face (docs/theory.md §3.4): the first sloshing mode
/// of a half-width tank, once between walls at x = 0 and 0.5 and once in the left compartment of
/// a tank split at x = 0.5 by a plate from the floor to the lid (the other compartment still),
/// gives the left particles the same rates to round-off — the plate's rows, with the corner
/// they fill at its foot, stand exactly where the wall's particles stand.
#[test]
fn a_plate_is_a_wall_to_each_face() {
    let head = |x1: f64, pivot: f64| {
        format!(
            r#"
name = "half"
[domain]
x = [0.0, {x1}]
z = [0.0, 1.0]
x_min = "no-slip"
x_max = "no-slip"
z_min = "no-slip"
z_max = "no-slip"
[walls]
model = "dummy"
[fluid]
rho0 = 1.0
c0 = 10.0
nu = 0.001
gravity = [0.0, -1.0]
[particles]
dx = 0.025
[initial]
u = "A*om/sinh(k*depth)*sin(k*x)*cosh(k*z)"
w = "-A*om/sinh(k*depth)*cos(k*x)*sinh(k*z)"
p = "rho0*c0^2*(exp(-g*(z - depth)/c0^2) - 1)"
[initial.constants]
A = 0.02
k = 6.283185307179586
depth = 0.5
om = 2.50195
[time]
t_end = 1.0
energy_interval = 0.02
[delta_sph]
delta = 0.1
[tank]
pivot = [{pivot}, 0.0]
[[regions]]
x = [0.0, 0.5]
z = [0.0, 0.5]
"#
        )
    };
    let wall = Case::from_toml(&head(0.5, 0.25)).unwrap();
    let plate = Case::from_toml(&format!(
        "{}\n[[regions]]\nx = [0.5, 1.0]\nz = [0.0, 0.5]\nu = \"0\"\nw = \"0\"\n[[plates]]\nname = \"divider\"\nwall = \"no-slip\"\nfrom = [0.5, 0.0]\nto = [0.5, 1.0]\n",
        head(1.0, 0.5)
    ))
    .unwrap();
    let rates = |c: &Case| {
        let s = c.build().unwrap();
        let st = &s.state;
        let mut ws = Workspace::default();
        s.scheme
            .rhs(&mut ws, &st.pos, &st.vel, &st.rho, &st.mass)
            .unwrap();
        (st.pos.clone(), ws.rates_by_particle())
    };
    let ((pw, rw), (pp, rp)) = (rates(&wall), rates(&plate));
    let mut worst: f64 = 0.0;
    for (i, q) in pw.iter().enumerate() {
        let j = pp.iter().position(|p| p == q).unwrap();
        let scale = rw[i].acc[0].abs() + rw[i].acc[1].abs() + 1.0;
        worst = worst.max((rw[i].acc[0] - rp[j].acc[0]).hypot(rw[i].acc[1] - rp[j].acc[1]) / scale);
        worst = worst.max((rw[i].drho - rp[j].drho).abs() / (rw[i].drho.abs() + 1e-3));
    }
    assert!(worst < 1e-12, "{worst:e}");
}
