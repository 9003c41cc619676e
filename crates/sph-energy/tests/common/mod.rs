//! Helpers shared by the integration tests.

// each test crate uses some of them
#![allow(dead_code)]

/// A small linear congruential generator: reproducible pseudo-random inputs without a dependency.
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in [0, 1).
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A case file of the repository's `cases/` folder.
pub fn load_case(name: &str) -> sph_energy::case::Case {
    sph_energy::case::Case::from_file(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../cases")
            .join(name),
    )
    .unwrap()
}

/// The head of a still-water case with dummy walls (a tank 2 × 1.5, water at rest to z = 1): a
/// test adds its solids and regions.
pub const STILL_HEAD: &str = r#"
name = "still"
[domain]
x = [0.0, 2.0]
z = [0.0, 1.5]
x_min = "no-slip"
x_max = "no-slip"
z_min = "no-slip"
z_max = "open"
[walls]
model = "dummy"
[fluid]
rho0 = 1.0
c0 = 15.0
nu = 0.01
gravity = [0.0, -1.0]
[initial]
p = "rho0*c0^2*(exp(-g*(z - 1)/c0^2) - 1)"
[time]
t_end = 3.0
energy_interval = 0.05
[health]
on_escape = "warn"
"#;

/// Particles of unit density, mass Δx² and zero internal energy at `pos` with `vel`, at t = 0.
pub fn unit_state(
    pos: Vec<sph_energy::particles::Vec2>,
    vel: Vec<sph_energy::particles::Vec2>,
    dx: f64,
) -> sph_energy::particles::State {
    let n = pos.len();
    sph_energy::particles::State {
        pos,
        vel,
        rho: vec![1.0; n],
        e: vec![0.0; n],
        mass: vec![dx * dx; n],
        id: (0..n as u64).collect(),
        t: 0.0,
        acc: Default::default(),
        rig: Default::default(),
    }
}

/// Run `case` quietly in a fresh temporary directory named by `tag` (no snapshots; the
/// decomposition as asked): the directory, for its other files (the caller removes it), the
/// summary and the energy rows.
pub fn run_in_dir(
    case: &sph_energy::case::Case,
    tag: &str,
    decomposition: bool,
) -> (
    std::path::PathBuf,
    sph_energy::records::Summary,
    Vec<sph_energy::records::EnergyRow>,
) {
    let dir = std::env::temp_dir().join(format!("sph-energy-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = sph_energy::run::RunConfig {
        snapshots: false,
        decomposition,
        ..sph_energy::run::RunConfig::new(&dir)
    };
    let s = sph_energy::run::run(case, &cfg, &mut sph_energy::run::Quiet).unwrap();
    let rows = sph_energy::records::EnergyRow::read(&dir.join("energy.csv")).unwrap();
    (dir, s, rows)
}

/// [`run_in_dir`] with the directory removed: the summary and the energy rows.
pub fn run_rows(
    case: &sph_energy::case::Case,
    tag: &str,
    decomposition: bool,
) -> (
    sph_energy::records::Summary,
    Vec<sph_energy::records::EnergyRow>,
) {
    let (dir, s, rows) = run_in_dir(case, tag, decomposition);
    let _ = std::fs::remove_dir_all(dir);
    (s, rows)
}

/// A disc of `rings` rings of spacing `dx` about the origin, each ring's points staggered by half
/// a spacing from the last: the positions and each point's ring (0 the centre).
pub fn disc(rings: usize, dx: f64) -> (Vec<sph_energy::particles::Vec2>, Vec<usize>) {
    use std::f64::consts::PI;
    let (mut pos, mut ring_of) = (vec![[0.0, 0.0]], vec![0]);
    for k in 1..=rings {
        let r = k as f64 * dx;
        let m = (2.0 * PI * r / dx).round() as usize;
        for j in 0..m {
            let a = 2.0 * PI * (j as f64 + 0.5 * (k % 2) as f64) / m as f64;
            pos.push([r * a.cos(), r * a.sin()]);
            ring_of.push(k);
        }
    }
    (pos, ring_of)
}

/// `f` as rank 0 of `n` thread ranks, the others following it: rank 0's result, and whether
/// every other rank ended well.
pub fn over_ranks<T: Send>(
    n: usize,
    f: impl FnOnce(&dyn sph_energy::comm::Comm) -> T + Send,
) -> (T, bool) {
    use sph_energy::run::three_d::follow;
    let mut comms = sph_energy::comm::Threads::ranks(n).into_iter();
    let root = comms.next().unwrap();
    std::thread::scope(|sc| {
        let others: Vec<_> = comms.map(|c| sc.spawn(move || follow(&c))).collect();
        let r = f(&root);
        let ok = others.into_iter().all(|h| h.join().unwrap().is_ok());
        (r, ok)
    })
}
