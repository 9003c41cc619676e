//! The domain decomposition ([`sph_energy::integrator::dist`]) gives the bits of one process:
//! SPHERIC test 2's dam break (walls, the box, δ-SPH) stepped on 1, 2, 3 and 4 ranks (threads of
//! this process as ranks) against the single-process backend, state, integrals and step lengths
//! compared bit for bit, with particles crossing between slabs and the slabs cut again.

use common::over_ranks;
use sph_energy::apps::spheric2::Spheric2;
use sph_energy::comm::{Comm, Threads};

mod common;
use sph_energy::integrator::dist::Dist;
use sph_energy::integrator::nd::{self as ind, StagesNd};
use sph_energy::particles::State;
use sph_energy::scheme::nd::{SchemeNd, WorkspaceNd};

fn bits(s: &State<3>) -> (String, Vec<u64>, u64) {
    (
        s.digest(),
        s.acc.values().iter().map(|x| x.to_bits()).collect(),
        s.t.to_bits(),
    )
}

/// `steps` steps of one process: the states after each step's end (every `every` steps) and the
/// step lengths.
fn one_process(
    scheme: &SchemeNd<3>,
    start: &State<3>,
    steps: usize,
    every: usize,
) -> (Vec<State<3>>, Vec<u64>) {
    let ctl = ind::control_of(scheme);
    let (mut ws, mut stages) = (WorkspaceNd::default(), StagesNd::default());
    let mut s = start.clone();
    let (mut out, mut dts) = (Vec::new(), Vec::new());
    for k in 1..=steps {
        let info = ind::step(scheme, &mut ws, &mut stages, &mut s, &ctl, f64::INFINITY).unwrap();
        dts.push(info.dt.to_bits());
        if k % every == 0 {
            out.push(s.clone());
        }
    }
    (out, dts)
}

/// The same on `n` thread ranks: the whole gathered on rank 0 every `every` steps, the step
/// lengths, the repartitions and the largest halo seen.
fn ranks(
    scheme: &SchemeNd<3>,
    start: &State<3>,
    n: usize,
    steps: usize,
    every: usize,
    threshold: f64,
) -> (Vec<State<3>>, Vec<u64>, u64, usize) {
    let comms = Threads::ranks(n);
    let mut got: Vec<_> = std::thread::scope(|sc| {
        let hs: Vec<_> = comms
            .into_iter()
            .map(|c| {
                sc.spawn(move || {
                    let ctl = ind::control_of(scheme);
                    let (mut d, mut local) = Dist::new(scheme.clone(), &c, start);
                    d.threshold = threshold;
                    let (mut out, mut dts, mut halo) = (Vec::new(), Vec::new(), 0);
                    let mut whole = start.clone();
                    for k in 1..=steps {
                        let (info, bad) = d.step(&mut local, &ctl, f64::INFINITY).unwrap();
                        assert!(bad.is_none());
                        dts.push(info.dt.to_bits());
                        halo = halo.max(d.report.halo_particles);
                        if k % every == 0 {
                            d.gather(&local, (c.rank() == 0).then_some(&mut whole));
                            out.push(whole.clone());
                        }
                    }
                    (c.rank(), out, dts, d.report.repartitions, halo)
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    got.sort_by_key(|g| g.0);
    let halo = got.iter().map(|g| g.4).max().unwrap();
    let (_, out, dts, rep, _) = got.swap_remove(0);
    (out, dts, rep, halo)
}

#[test]
fn on_1_to_4_ranks_a_3d_dam_break_keeps_the_bits_of_one_process() {
    let case = Spheric2 {
        per_column: 5,
        ..Spheric2::default()
    }
    .case();
    let setup = case.build().unwrap();
    let (scheme, start) = (setup.scheme, setup.state);
    assert!(scheme.walls.is_some() && scheme.delta > 0.0);
    let (steps, every) = (60, 20);
    let (want, dts) = one_process(&scheme, &start, steps, every);
    // the column has collapsed some way: particles have crossed the slabs' boundaries
    let moved = want
        .last()
        .unwrap()
        .pos
        .iter()
        .zip(&start.pos)
        .map(|(a, b)| (a[0] - b[0]).abs())
        .fold(0.0, f64::max);
    assert!(moved > 0.05, "{moved}");
    for (n, threshold) in [(1, 0.1), (2, 0.1), (3, 0.0), (4, 0.1)] {
        let (got, gdts, rep, halo) = ranks(&scheme, &start, n, steps, every, threshold);
        assert_eq!(gdts, dts, "step lengths on {n} ranks");
        for (k, (a, b)) in got.iter().zip(&want).enumerate() {
            assert_eq!(
                bits(a),
                bits(b),
                "{n} ranks, after step {}",
                (k + 1) * every
            );
        }
        if n > 1 {
            assert!(halo > 0, "{n} ranks hold a halo");
        }
        if threshold == 0.0 {
            // cut again at every step where the counts differ at all
            assert!(rep > 0, "{n} ranks: {rep} repartitions");
        }
    }
}

/// A 3D run (case file, rows, gauges, snapshots, checkpoints) on 2 and 3 thread ranks writes
/// the files of one process byte for byte; a run stopped on 3 ranks resumes on 2 to the same
/// bytes; summary.json tells the decomposition.
#[test]
fn a_3d_run_over_ranks_writes_one_process_s_files_and_resumes_on_another_count() {
    use sph_energy::run::CheckpointEvery;
    use sph_energy::run::three_d::{Options3d, Run3d, resume_3d_on, run_3d, run_3d_on};
    use std::sync::Arc;
    use std::sync::atomic::AtomicBool;
    let dir = std::env::temp_dir().join(format!("sph-energy-ranks3d-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let case = Spheric2 {
        per_column: 4,
        ..Spheric2::default()
    }
    .case();
    let spec = |t_end| Run3d {
        t_end,
        energy_interval: 0.01,
        gauge_interval: 0.004,
        snapshot_interval: 0.02,
        ..Run3d::default()
    };
    let quiet = Options3d::default();
    let whole = dir.join("one");
    let one = run_3d(&case, &spec(0.06), &whole, &quiet, &mut |_| {}).unwrap();
    let mut files = vec![
        "case.toml".to_string(),
        "energy.csv".into(),
        "gauges.csv".into(),
        "snapshots.pvd".into(),
        "snapshots/walls.vtu".into(),
    ];
    for k in 0..4 {
        files.push(format!("snapshots/{k:05}.vtu"));
    }
    let same = |other: &std::path::Path| {
        for f in &files {
            let (a, b) = (whole.join(f), other.join(f));
            assert_eq!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap(), "{f}");
        }
    };
    for n in [2, 3] {
        let out = dir.join(format!("ranks{n}"));
        let (s, ok) = over_ranks(n, |c| {
            run_3d_on(&case, &spec(0.06), &out, &quiet, Some(c), &mut |_| {})
        });
        let s = s.unwrap();
        assert!(ok);
        same(&out);
        assert_eq!((s.steps, s.pairs), (one.steps, one.pairs));
        assert_eq!(s.end, one.end);
        let d = s.ranks.unwrap();
        assert_eq!(d.ranks, n);
        assert!(d.halo_particles > 0 && d.own_particles < s.particles);
        let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
        assert!(text.contains("\"ranks\"") && text.contains("comm_seconds"));
    }
    // stopped after its first step on 3 ranks, resumed on 2 with its end time raised
    let parts = dir.join("parts");
    let stop = Options3d {
        interrupt: Some(Arc::new(AtomicBool::new(true))),
        ..Options3d::default()
    };
    let (e, ok) = over_ranks(3, |c| {
        run_3d_on(&case, &spec(0.04), &parts, &stop, Some(c), &mut |_| {})
    });
    assert!(e.unwrap_err().to_string().contains("sph-energy resume") && ok);
    let path = parts.join("case.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, text.replace("t_end = 0.04", "t_end = 0.06")).unwrap();
    let every = Options3d {
        checkpoint_every: Some(CheckpointEvery::Simulated(0.02)),
        ..Options3d::default()
    };
    let (r, ok) = over_ranks(2, |c| resume_3d_on(&parts, &every, Some(c), &mut |_| {}));
    r.unwrap();
    assert!(ok);
    same(&parts);
    // a run whose case a rank refuses stops every rank, rank 0 saying which and why
    let (e, ok) = over_ranks(2, |c| {
        run_3d_on(
            &case,
            &spec(-1.0),
            &dir.join("bad"),
            &quiet,
            Some(c),
            &mut |_| {},
        )
    });
    let e = e.unwrap_err().to_string();
    assert!(
        e.contains("rank 1 could not set the run up") && e.contains("t_end"),
        "{e}"
    );
    assert!(!ok);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every file under `dir` (relative paths), sorted.
fn files_under(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// An empty folder of the temporary directory for the test `tag`.
fn fresh_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("sph-energy-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The case file `name` at `coarsen` times its Δx, run to `t_end` with two snapshots.
fn coarse(name: &str, coarsen: f64, t_end: f64) -> sph_energy::case::Case {
    let mut case = common::load_case(name);
    case.particles.dx *= coarsen;
    case.time.t_end = t_end;
    case.time.snapshot_interval = t_end / 2.0;
    case
}

/// A 2D run's summary without its wall-clock figures and the ranks' report.
fn timeless(s: &sph_energy::records::Summary) -> sph_energy::records::Summary {
    let mut s = s.clone();
    (
        s.wall_seconds,
        s.particle_steps_per_second,
        s.pair_interactions_per_second,
    ) = (0.0, 0.0, 0.0);
    s.ranks = None;
    s
}

/// The files under `a` (but summary.json) the same bytes as under `b`.
fn same_files(files: &[std::path::PathBuf], a: &std::path::Path, b: &std::path::Path) {
    for f in files.iter().filter(|f| !f.ends_with("summary.json")) {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(x == y, "{f:?} differs between {a:?} and {b:?}");
    }
}

/// `case` run in the plain form on one process under `dir`/one, then on each of `counts`
/// thread ranks (with its imbalance threshold): every file the same bytes, the same summary.
/// The one process's summary, its files, and each count's ranks report.
fn ranks_write_one_process_s_files(
    case: &sph_energy::case::Case,
    dir: &std::path::Path,
    counts: &[(usize, Option<f64>)],
) -> (
    sph_energy::records::Summary,
    Vec<std::path::PathBuf>,
    Vec<sph_energy::integrator::dist::DecompositionReport>,
) {
    use sph_energy::run::{Quiet, RunConfig, run_on};
    let one_cfg = RunConfig {
        plain: true,
        ..RunConfig::new(dir.join("one"))
    };
    let one = run_on(case, &one_cfg, &mut Quiet, None).unwrap();
    let files = files_under(&dir.join("one"));
    assert!(files.iter().any(|f| f.ends_with("energy.csv")));
    let mut reports = Vec::new();
    for &(n, imbalance) in counts {
        let c = RunConfig {
            imbalance,
            plain: true,
            ..RunConfig::new(dir.join(format!("ranks{n}")))
        };
        let (s, ok) = over_ranks(n, |comm| run_on(case, &c, &mut Quiet, Some(comm)));
        let s = s.unwrap();
        assert!(ok);
        assert_eq!(files_under(&c.out_dir), files);
        same_files(&files, &dir.join("one"), &c.out_dir);
        assert_eq!(timeless(&s), timeless(&one));
        let r = s.ranks.unwrap();
        assert!(r.ranks == n && (n == 1 || r.halo_particles > 0) && r.max_imbalance >= 0.0);
        reports.push(r);
    }
    (one, files, reports)
}

/// `case` stopped after its first step on `first` thread ranks, resumed on `then`: the files
/// of one process under `dir`/one and its summary `one`.
fn resumed_on_another_count(
    case: &sph_energy::case::Case,
    dir: &std::path::Path,
    (first, then): (usize, usize),
    every: f64,
    one: &sph_energy::records::Summary,
    files: &[std::path::PathBuf],
) {
    use sph_energy::run::{CheckpointEvery, Quiet, RunConfig, run_on};
    let again = RunConfig {
        checkpoint_every: Some(CheckpointEvery::Simulated(every)),
        plain: true,
        ..RunConfig::new(dir.join("parts"))
    };
    let parts = RunConfig {
        interrupt: Some(std::sync::Arc::new(std::sync::atomic::AtomicBool::new(
            true,
        ))),
        ..again.clone()
    };
    let (e, ok) = over_ranks(first, |comm| run_on(case, &parts, &mut Quiet, Some(comm)));
    assert!(e.is_err() && ok, "{e:?}");
    let (s, ok) = over_ranks(then, |comm| {
        sph_energy::run::resume_on(&again.out_dir, &again, &mut Quiet, Some(comm))
    });
    assert!(ok);
    assert_eq!(timeless(&s.unwrap()), timeless(one));
    same_files(files, &dir.join("one"), &again.out_dir);
}

/// The dam break of cases/dam_break.toml (dummy walls, δ-SPH; at H/Δx 20, to t = 1.2) on 1, 2
/// and 3 thread ranks writes every file the plain form writes on one process, byte for byte
/// (summary.json but for its wall-clock figures and the ranks' report), and resumed on another
/// count.
#[test]
fn on_1_2_and_3_ranks_the_2d_dam_break_writes_one_process_s_files() {
    let dir = fresh_dir("ranks2d");
    let mut case = coarse("dam_break.toml", 2.0, 1.2);
    case.time.snapshot_interval = 0.4;
    let counts = [(1, None), (2, None), (3, Some(0.02))];
    let (one, files, reports) = ranks_write_one_process_s_files(&case, &dir, &counts);
    // the flow has moved: the front crossed slabs
    assert!(one.steps > 100, "{}", one.steps);
    let vtu = files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "vtu"));
    assert!(vtu.count() >= 3);
    for (&(n, imbalance), r) in counts.iter().zip(&reports) {
        // the collapsing column moves the particles along x: the balance holds, the slabs cut
        // again past the threshold
        assert!(r.max_imbalance < 0.2, "{n} ranks: {r:?}");
        if imbalance.is_some() {
            assert!(r.repartitions > 0, "{n} ranks: {r:?}");
        }
    }
    resumed_on_another_count(&case, &dir, (3, 2), 0.3, &one, &files);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The sloshing dampers over ranks: the tank of cases/tld_sway.toml on its sway rig (the
/// structure driven by the whole fluid's load, summed over the ranks) and the forced roll of
/// cases/sloshing_forced_roll.toml, at depth/Δx 20, write on 1, 2 and 3 thread ranks every
/// file the plain form writes on one process; the rig resumed on another count.
#[test]
fn moving_tanks_over_ranks_write_one_process_s_files() {
    let dir = fresh_dir("ranks-tank");
    for name in ["tld_sway.toml", "sloshing_forced_roll.toml"] {
        let case = coarse(name, 2.5, 1.0);
        let here = dir.join(name);
        let counts = [(1, None), (2, None), (3, None)];
        let (one, files, _) = ranks_write_one_process_s_files(&case, &here, &counts);
        assert!(one.steps > 50, "{name}: {}", one.steps);
        // the tank's motion is in the energy rows the ranks wrote alike: it moved
        let (head, rows) = sph_energy::output::read_csv(&here.join("one/energy.csv")).unwrap();
        let col = |c: &str| head.iter().position(|h| h == c).unwrap();
        let (x, theta) = (col("tank_x"), col("tank_theta"));
        let moved = rows.iter().map(|v| v[x].abs().max(v[theta].abs()));
        assert!(
            moved.fold(0.0, f64::max) > 0.0,
            "{name}: the tank stands still"
        );
        if name == "tld_sway.toml" {
            resumed_on_another_count(&case, &here, (3, 2), 0.25, &one, &files);
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The dam break against the obstacle of cases/dam_break_obstacle.toml (a rectangular solid on
/// the floor, its dummy particles split by slab like the box's), at H/Δx 20 to t = 1.6, past
/// the front's impact: on 2 and 3 thread ranks every file of the plain one-process run.
#[test]
fn the_dam_break_on_an_obstacle_over_ranks_writes_one_process_s_files() {
    let dir = fresh_dir("ranks-obst");
    let case = coarse("dam_break_obstacle.toml", 2.0, 1.6);
    let (one, _, _) = ranks_write_one_process_s_files(&case, &dir, &[(2, None), (3, None)]);
    assert!(one.steps > 200, "{}", one.steps);
    // the front has met the obstacle: the probe on its upstream face reads the impact
    let (head, rows) = sph_energy::output::read_csv(&dir.join("one/probes.csv")).unwrap();
    let face = head.iter().position(|h| h.starts_with("face")).unwrap();
    let peak = rows.iter().map(|r| r[face]).fold(0.0, f64::max);
    assert!(
        peak > 0.1,
        "the face probe's largest pressure {peak} (ρ g H units)"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A channel periodic along x (cases/poiseuille.toml with dummy walls: no-slip below and
/// above, a body force along x) is cut along z, the first axis that is not periodic: on 1, 2 and 3 thread
/// ranks it writes every file of the plain one-process run. A box periodic along every axis
/// (cases/taylor_green.toml) is refused on every rank, saying why.
#[test]
fn a_periodic_channel_is_cut_along_z_and_a_periodic_box_is_refused() {
    use sph_energy::run::{Quiet, RunConfig, run_on};
    let dir = fresh_dir("ranks-pois");
    let cases = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases");
    // (with dummy walls, the plain form's)
    let text = std::fs::read_to_string(cases.join("poiseuille.toml")).unwrap();
    let text = text.replace("[fluid]", "[walls]\nmodel = \"dummy\"\n\n[fluid]");
    let mut case = sph_energy::case::Case::from_toml(&text).unwrap();
    case.time.t_end = 2.0;
    case.time.snapshot_interval = 1.0;
    let counts = [(1, None), (2, None), (3, None)];
    let (one, _, reports) = ranks_write_one_process_s_files(&case, &dir, &counts);
    assert!(one.steps > 100, "{}", one.steps);
    // the walls bound z: every rank beyond the first holds a halo from its neighbour in z
    assert!(reports.iter().all(|r| r.ranks == 1 || r.halo_particles > 0));
    let mut tg = common::load_case("taylor_green.toml");
    tg.time.t_end = 0.01;
    let c = RunConfig {
        plain: true,
        ..RunConfig::new(dir.join("tg"))
    };
    let (e, _) = over_ranks(2, |comm| run_on(&tg, &c, &mut Quiet, Some(comm)));
    let e = e.unwrap_err().to_string();
    assert!(e.contains("every axis of the box is periodic"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// SPHERIC 2 at 4 per column: its scheme, start and the particle farthest along x (the last
/// rank's).
fn spheric2_and_its_farthest() -> (SchemeNd<3>, State<3>, usize) {
    let setup = Spheric2 {
        per_column: 4,
        ..Spheric2::default()
    }
    .case()
    .build()
    .unwrap();
    let start = setup.state;
    let far = (0..start.len())
        .max_by(|&a, &b| start.pos[a][0].total_cmp(&start.pos[b][0]))
        .unwrap();
    (setup.scheme, start, far)
}

/// A position that is not finite on one rank stops every rank at the same step with the same
/// error, naming the particle by its index in the whole (as one process names it).
#[test]
fn a_bad_particle_on_one_rank_stops_every_rank_with_one_process_s_error() {
    let (scheme, mut start, far) = spheric2_and_its_farthest();
    // the particle farthest along x (the last rank's) carried off to no position at all
    start.vel[far] = [f64::NAN, 0.0, 0.0];
    let ctl = ind::control_of(&scheme);
    let (mut ws, mut st) = (WorkspaceNd::default(), StagesNd::default());
    let mut one = start.clone();
    let want = (0..3)
        .find_map(|_| ind::step(&scheme, &mut ws, &mut st, &mut one, &ctl, f64::INFINITY).err())
        .expect("one process stops");
    let got: Vec<_> = std::thread::scope(|sc| {
        let hs: Vec<_> = Threads::ranks(2)
            .into_iter()
            .map(|c| {
                let (scheme, start) = (&scheme, &start);
                sc.spawn(move || {
                    let (mut d, mut local) = Dist::new(scheme.clone(), &c, start);
                    (0..3)
                        .find_map(|_| d.step(&mut local, &ctl, f64::INFINITY).err())
                        .expect("every rank stops")
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for e in &got {
        match (e, &want) {
            (
                sph_energy::neighbours::NeighbourError::NonFinite { index: a, .. },
                sph_energy::neighbours::NeighbourError::NonFinite { index: b, .. },
            ) => assert_eq!(a, b),
            _ => panic!("{e:?} against {want:?}"),
        }
    }
}

/// A particle thrown far above the tank makes the cell list of its rank alone too large: that
/// rank's error stops every rank at the same evaluation (the others name it), no rank is left
/// waiting for another.
#[test]
fn a_list_one_rank_cannot_build_stops_every_rank() {
    let (scheme, mut start, far) = spheric2_and_its_farthest();
    start.pos[far][2] += 1000.0;
    let ctl = ind::control_of(&scheme);
    let (mut ws, mut st) = (WorkspaceNd::default(), StagesNd::default());
    let mut one = start.clone();
    let e = ind::step(&scheme, &mut ws, &mut st, &mut one, &ctl, f64::INFINITY).unwrap_err();
    assert!(e.to_string().contains("escaped"), "{e}");
    let got: Vec<_> = std::thread::scope(|sc| {
        let hs: Vec<_> = Threads::ranks(2)
            .into_iter()
            .map(|c| {
                let (scheme, start) = (&scheme, &start);
                sc.spawn(move || {
                    let (mut d, mut local) = Dist::new(scheme.clone(), &c, start);
                    d.step(&mut local, &ctl, f64::INFINITY).unwrap_err()
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(
        got.iter().all(|e| e.to_string().contains("escaped")),
        "{got:?}"
    );
}
