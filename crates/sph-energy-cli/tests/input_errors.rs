//! Bad input: the table of bad case files and their messages (with file positions and key
//! suggestions), the binary refusing bad input before writing anything, and property tests that
//! mutated case files never panic.

mod common;

use common::{bin, line_of, still_tank, tmp};
use proptest::prelude::*;
use sph_energy::case::Case;

/// Every error path of the case checks, each with the message fragments a user needs: the
/// field, the value or allowed range, and the file position of the offending key.
#[test]
fn bad_case_files_give_messages_with_field_range_and_position() {
    let good = still_tank();
    assert!(Case::from_toml(&good).unwrap().build().is_ok());
    // (replace this, by this, fragments the message must hold, key whose line is reported)
    let table: &[(&str, &str, &[&str], &str)] = &[
        (
            "dx = 0.025",
            "dx = -0.025",
            &["particles.dx", "-0.025", "positive"],
            "dx = -0.025",
        ),
        (
            "dx = 0.025",
            "dx = 0.03",
            &["particles.block_x", "whole number", "0.03"],
            "block_x",
        ),
        (
            "dx = 0.025",
            "dx = 0.00001",
            &["particles.dx", "20000000", "limit"],
            "dx =",
        ),
        ("c0 = 10.0", "c0 = 0.0", &["fluid.c0", "positive"], "c0 ="),
        ("c0 = 10.0", "c0 = nan", &["fluid.c0", "NaN"], "c0 ="),
        (
            "c0 = 10.0",
            "c0 = 5.0",
            &[
                "fluid.c0",
                "1 % density rule",
                "at least 10",
                "check_sound_speed",
            ],
            "c0 =",
        ),
        ("nu = 0.01", "nu = -1.0", &["fluid.nu", "≥ 0"], "nu ="),
        (
            "h_over_dx = 2.8",
            "h_over_dx = 9.0",
            &["particles.h_over_dx", "9", "[1, 5]"],
            "h_over_dx",
        ),
        (
            "x_max = \"no-slip\"",
            "x_max = \"periodic\"",
            &["domain.x_min/x_max", "periodic on both sides"],
            "x_min",
        ),
        (
            "block_z = [-1.0, 0.0]",
            "block_z = [-1.5, 0.0]",
            &["particles.block_z", "crosses the wall at z = -1"],
            "block_z",
        ),
        (
            "block_z = [-1.0, 0.0]",
            "block_z = [-1.0, 0.75]",
            &[
                "particles.block_z",
                "outside the box domain.z = [-1.0, 0.5]",
            ],
            "block_z",
        ),
        (
            "block_z = [-1.0, 0.0]",
            "block_z = [0.0, -1.0]",
            &["particles.block_z", "min < max"],
            "block_z",
        ),
        (
            "t_end = 5.0",
            "t_end = 1e9",
            &["time.t_end", "steps", "floor"],
            "t_end",
        ),
        (
            "energy_interval = 0.05",
            "energy_interval = 1e-9",
            &["time.energy_interval", "energy rows"],
            "energy_interval",
        ),
        (
            "snapshot_interval = 1.0",
            "snapshot_interval = -1.0",
            &["time.snapshot_interval", "≥ 0"],
            "snapshot_interval",
        ),
        (
            "snapshot_interval = 1.0",
            "snapshot_interval = 1.0\ncourant_acoustic = 3.0",
            &["time.courant_acoustic", "(0, 2.4]", "RK4"],
            "courant_acoustic",
        ),
        (
            "p = \"rho0",
            "p = \"rho0*q + rho0",
            &["initial.p", "unknown name `q`", "[initial.constants]"],
            "p = ",
        ),
        (
            "p = \"rho0",
            "p = \"(rho0",
            &["initial.p", "cannot parse formula"],
            "p = ",
        ),
        (
            "u = \"0\"",
            "u = \"foo(x)\"",
            &["initial.u", "unknown name `foo`"],
            "u = \"foo",
        ),
        (
            "w = \"0\"",
            "w = \"e\"\nconstants = { e = 0.001 }",
            &["initial.constants.e", "reserved name"],
            "constants = { e",
        ),
        (
            "u = \"0\"",
            "u = \"sqrt(z)\"",
            &["initial.u", "sqrt(z)", "(x, z) = ("],
            "u = \"sqrt",
        ),
        (
            "p = \"rho0",
            "p = \"-2*rho0*c0^2 + 0*rho0",
            &["initial.p", "non-positive density"],
            "p = ",
        ),
        (
            "nu = 0.01",
            "nu = 0.01\nrho = 3",
            &["unknown field `rho`", "did you mean `rho0`?"],
            "rho = 3",
        ),
        (
            "z_min = \"no-slip\"",
            "z_min = \"no_slip\"",
            &["unknown variant `no_slip`", "did you mean `no-slip`?"],
            "z_min",
        ),
        (
            "snapshot_interval = 1.0",
            "snapshot_interval = 1.0\n\n[health]\nmax_mac = 0.2",
            &["unknown field `max_mac`", "did you mean `max_mach`?"],
            "max_mac",
        ),
        (
            "snapshot_interval = 1.0",
            "snapshot_interval = 1.0\n\n[health]\nmax_mach = -0.1",
            &["health.max_mach", "positive"],
            "max_mach",
        ),
        (
            "snapshot_interval = 1.0",
            "snapshot_interval = 1.0\n\n[health]\non_numerical = \"stop\"",
            &[
                "health.on_numerical",
                "at the end of the run",
                "\"warn\" or \"ignore\"",
            ],
            "on_numerical",
        ),
        (
            "snapshot_interval = 1.0",
            "snapshot_interval = 1.0\n\n[health]\nmax_numerical_share = 1.5",
            &["health.max_numerical_share", "(0, 1]"],
            "max_numerical_share",
        ),
        (
            "[fluid]",
            "[fluid]\nrho0 = 1.0",
            &["duplicate key"],
            "rho0 = 1.0\nrho0",
        ),
        (
            "dx = 0.025",
            "dx = \"0.025\"",
            &["invalid type", "expected f64"],
            "dx =",
        ),
        (
            "name = \"still-tank\"",
            "name = \"a/b\"",
            &["name", "path separators"],
            "name =",
        ),
        (
            "nu = 0.01",
            "nu = 0.01 extra",
            &["string values must be quoted"],
            "nu = 0.01 extra",
        ),
        (
            "snapshot_interval = 1.0",
            "snapshot_interval = 1.0\n\n[tank.surge]\namplitude = 0.01\nperiod = -1.0",
            &["tank.surge.period", "-1", "positive"],
            "period = -1.0",
        ),
        (
            "snapshot_interval = 1.0",
            "snapshot_interval = 1.0\n\n[tank.surge]\namplitude = 0.01",
            &["tank.surge", "`amplitude` and `period`, or `series`"],
            "[tank.surge]",
        ),
        (
            "snapshot_interval = 1.0",
            "snapshot_interval = 1.0\n\n[tank.heave]\nseries = [[0.0, 0.0], [0.5, 0.1]]",
            &["tank.heave.series", "from t ≤ 0 to t ≥ t_end"],
            "series =",
        ),
        (
            "snapshot_interval = 1.0",
            "snapshot_interval = 1.0\n\n[tank.surge]\namplitude = 0.01\nperiod = 1.0\n\n[tank.rig]\nmass = 1.0\nstiffness = 1.0",
            &["tank.rig", "either [tank.rig] or surge/heave/roll"],
            "[tank.rig]",
        ),
    ];
    for &(from, to, fragments, key) in table {
        assert!(good.contains(from), "{from}");
        let text = good.replacen(from, to, 1);
        let msg = match Case::from_toml(&text) {
            Ok(c) => match c.build() {
                Ok(_) => panic!("accepted a broken case ({to})"),
                Err(e) => panic!("{to}: found only by build(), not when read: {e}"),
            },
            Err(e) => e.to_string(),
        };
        for f in fragments {
            assert!(msg.contains(f), "{to}: message «{msg}» lacks «{f}»");
        }
        let line = if key.contains('\n') {
            // the duplicate key: the second occurrence
            line_of(&text, "[fluid]") + 2
        } else {
            line_of(&text, key)
        };
        let at = format!("<text>:{line}:");
        assert!(
            msg.starts_with(&at),
            "{to}: message «{msg}» lacks the position {at}"
        );
    }
}

/// Through the binary: a bad case exits non-zero with the file position on stderr and creates
/// no output; a bad CLI value names the option.
#[test]
fn the_binary_refuses_bad_input_before_writing_anything() {
    let dir = tmp("bad");
    let f = dir.join("bad.toml");
    std::fs::write(&f, still_tank().replacen("c0 = 10.0", "c0 = -1.0", 1)).unwrap();
    let o = bin()
        .arg("run")
        .arg(&f)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    let line = line_of(&still_tank(), "c0 =");
    assert!(
        err.contains(&format!("bad.toml:{line}:1: `fluid.c0` = -1")),
        "{err}"
    );
    assert!(!dir.join("out").exists());
    for (args, fragment) in [
        (
            vec!["--re", "-5", "--eps", "0.1", "--resolution", "20"],
            "--re",
        ),
        (
            vec!["--re", "125", "--eps", "3", "--resolution", "20"],
            "--eps",
        ),
        (
            vec!["--re", "125", "--eps", "0.1", "--resolution", "5"],
            "--resolution",
        ),
        (
            vec![
                "--re",
                "125",
                "--eps",
                "0.1",
                "--resolution",
                "20",
                "--c0",
                "2",
            ],
            "`--c0` = 2: too small for the 1 % density rule",
        ),
        (
            vec![
                "--re",
                "125",
                "--eps",
                "0.1",
                "--resolution",
                "20",
                "--checkpoint-every",
                "5 weeks",
            ],
            "--checkpoint-every",
        ),
    ] {
        let o = bin()
            .arg("standing-wave")
            .args(&args)
            .arg("--out")
            .arg(dir.join("sw"))
            .output()
            .unwrap();
        assert!(!o.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(fragment),
            "{args:?}: «{err}» lacks «{fragment}»"
        );
        assert!(!dir.join("sw").exists());
        // the advice names what this command can set
        assert!(
            !err.contains("health.check_sound_speed = false` to run"),
            "{err}"
        );
    }
    // a matrix file's errors name its keys, not the flags
    let m = dir.join("matrix.toml");
    std::fs::write(
        &m,
        "re = [125.0]\neps = [0.1, 3.0]\nresolution = 20\ninit = \"normal-mode\"\nsnapshot_every = 0.25\n",
    )
    .unwrap();
    let o = bin()
        .args(["sweep", "--matrix"])
        .arg(&m)
        .arg("--out")
        .arg(dir.join("sweep"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("matrix file") && err.contains("`eps` = 3") && !err.contains("--eps"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// Numbers that break things when they replace a number of the case file.
fn nasty_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("1e308".to_string()),
        Just("1e-308".to_string()),
        Just("18446744073709551616".to_string()),
        Just("\"text\"".to_string()),
        Just("[]".to_string()),
        Just("true".to_string()),
        (-1e3f64..1e3).prop_map(|v| format!("{v:?}")),
        (-30i32..30).prop_map(|e| format!("1e{e}")),
    ]
}

/// Keys of the still-tank case that a mutation may drop or rename.
fn any_line() -> impl Strategy<Value = usize> {
    0usize..40
}

/// Read `text` as a case: an error must say where (`<text>:LINE:COLUMN:`, the line inside the
/// text); an accepted case must meet the rules the validation promises, and one small enough to
/// build must build into finite particles inside its box.
fn check_never_panics(text: &str) {
    let c = match Case::from_toml(text) {
        Err(e) => {
            let msg = e.to_string();
            let mut parts = msg.splitn(4, ':');
            let (file, line, col) = (parts.next(), parts.next(), parts.next());
            let line: Option<usize> = line.and_then(|l| l.parse().ok());
            assert!(
                file == Some("<text>")
                    && line.is_some_and(|l| l >= 1 && l <= text.lines().count().max(1))
                    && col.and_then(|c| c.parse::<usize>().ok()).is_some(),
                "an error without its position: {msg}"
            );
            return;
        }
        Ok(c) => c,
    };
    let (d, f, p, t) = (&c.domain, &c.fluid, &c.particles, &c.time);
    let finite_pos = |v: f64| v.is_finite() && v > 0.0;
    assert!(d.x[0] < d.x[1] && d.z[0] < d.z[1], "{:?} {:?}", d.x, d.z);
    assert!(
        finite_pos(p.dx) && finite_pos(p.h_over_dx),
        "dx {} h/dx {}",
        p.dx,
        p.h_over_dx
    );
    assert!(finite_pos(f.rho0) && finite_pos(f.c0) && f.nu >= 0.0 && f.nu.is_finite());
    assert!(f.gravity.iter().all(|g| g.is_finite()));
    assert!(finite_pos(t.t_end) && finite_pos(t.energy_interval));
    // reading checks everything; build only small lattices (the test must stay fast)
    if c.particle_count() <= 20_000 {
        let setup = c.build().expect("a case that reads builds");
        let st = &setup.state;
        assert!(!st.pos.is_empty());
        for (i, q) in st.pos.iter().enumerate() {
            assert!(
                q[0] >= d.x[0] && q[0] <= d.x[1] && q[1] >= d.z[0] && q[1] <= d.z[1],
                "particle {i} at {q:?} outside the box"
            );
            assert!(
                st.rho[i].is_finite() && st.rho[i] > 0.0 && st.vel[i].iter().all(|v| v.is_finite())
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 192, ..ProptestConfig::default() })]

    /// Any number of the case replaced by a nasty value: an error or a case, never a panic.
    #[test]
    fn a_case_with_a_nasty_number_never_panics(which in 0usize..24, value in nasty_number()) {
        let good = still_tank();
        let mut count = 0;
        let mut out = String::new();
        for line in good.lines() {
            let mut l = line.to_string();
            if let Some(eq) = line.find(" = ") {
                let v = &line[eq + 3..];
                if v.starts_with(|c: char| c.is_ascii_digit() || c == '-' || c == '[') {
                    if count == which {
                        l = format!("{}{}", &line[..eq + 3], value);
                    }
                    count += 1;
                }
            }
            out.push_str(&l);
            out.push('\n');
        }
        check_never_panics(&out);
    }

    /// Random formulas in the initial fields: never a panic.
    #[test]
    fn random_formulas_never_panic(f in "[-+*/^()xz0-9.a-z ]{0,24}", field in 0usize..3) {
        let key = ["u = \"0\"", "w = \"0\"", "p = \"rho0"][field];
        let text = still_tank().replacen(key, &format!("{} = \"{f}\" #\"", &key[..1]), 1);
        check_never_panics(&text);
    }

    /// A line deleted, duplicated or cut at random: never a panic.
    #[test]
    fn a_mangled_case_never_panics(line in any_line(), cut in 0usize..40, mode in 0usize..3) {
        let good = still_tank();
        let lines: Vec<&str> = good.lines().collect();
        let k = line % lines.len();
        let mut out: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        match mode {
            0 => { out.remove(k); }
            1 => { let l = out[k].clone(); out.insert(k, l); }
            _ => { let l = &lines[k]; let c = cut.min(l.len()); out[k] = l[..l.floor_char_boundary(c)].to_string(); }
        }
        check_never_panics(&out.join("\n"));
    }

    /// Arbitrary bytes as a case file: never a panic.
    #[test]
    fn garbage_never_panics(s in "\\PC{0,200}") {
        check_never_panics(&s);
    }
}
