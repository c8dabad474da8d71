//! The bad-input suite of issue 13 (docs/reliability.md): every numeric parameter has a
//! valid range that validation enforces (exit 2 naming the field, the value and the range,
//! before any output folder is created), beta outside [0, 1] is refused, snapshot times off
//! the output grid are sampled exactly, sample times are i x interval on any dt, `compare`
//! refuses to claim agreement from too few samples, `fit points` refuses impossible lengths,
//! start-up failures name their field. Every run here is a few milliseconds of simulated time.

mod cli_support;

use cli_support::*;

/// The built-in bend-propagation scenario as TOML, with `edits` (line prefix -> new line)
/// applied to the lines starting with the prefix.
fn scenario_with(edits: &[(&str, &str)]) -> String {
    let o = bin()
        .args(["scenario", "show", "bend-propagation"])
        .output()
        .expect("run");
    let text = stdout(&o);
    let mut out = String::new();
    let mut used = vec![false; edits.len()];
    for l in text.lines() {
        match edits.iter().position(|(p, _)| l.starts_with(p)) {
            Some(i) => {
                used[i] = true;
                out.push_str(edits[i].1);
            }
            None => out.push_str(l),
        }
        out.push('\n');
    }
    assert!(
        used.iter().all(|&u| u),
        "an edit matched no line: {edits:?}"
    );
    out
}

/// Runs `simulate --model MODEL --config` on `toml` with `extra` flags into `out`.
fn simulate(s: &Scratch, model: &str, toml: &str, extra: &[&str]) -> std::process::Output {
    let p = s.write("sc.toml", toml);
    let mut args = vec![
        "simulate",
        "--model",
        model,
        "--config",
        p.to_str().unwrap(),
        "--out",
        "run",
    ];
    args.extend_from_slice(extra);
    run_in(&s.0, &args)
}

/// One bad-input case: (edits, model, needles that stderr must contain).
type Case<'a> = (&'a [(&'a str, &'a str)], &'a str, &'a [&'a str]);

/// Each case exits 2 and writes nothing.
#[test]
fn out_of_range_values_exit_2_naming_field_value_and_range() {
    let s = Scratch::new("rel-ranges");
    let cases: &[Case] = &[
        // Hangs of issue 13 item 1.
        (
            &[("dt_full =", "dt_full = 1e300")],
            "full",
            &["numerics.dt_full", "1e300", "(0, t_end"],
        ),
        (
            &[("output_interval =", "output_interval = 1e-300")],
            "rom",
            &["output_interval", "1e-300", "valid range", "samples"],
        ),
        (
            &[("output_interval =", "output_interval = 1e-300")],
            "full",
            &["output_interval", "1e-300", "valid range"],
        ),
        (
            &[
                ("rom_integrator =", "rom_integrator = \"rk4\""),
                ("dt_rom =", "dt_rom = 1e-300"),
            ],
            "rom",
            &["numerics.dt_rom", "1e-300", "steps"],
        ),
        (
            &[("rom_order =", "rom_order = 1000")],
            "rom",
            &["numerics.rom_order", "1000", "[1, 64]"],
        ),
        // Allocation aborts of item 3.
        (
            &[("rom_panels =", "rom_panels = 1000000000")],
            "rom",
            &["numerics.rom_panels", "1000000000", "[1, 1024]"],
        ),
        (
            &[("n_elements =", "n_elements = 1000000000000")],
            "full",
            &["numerics.n_elements", "1000000000000", "[2, 20000]"],
        ),
        (
            &[
                ("rom_panels =", "rom_panels = 1024"),
                ("rom_order =", "rom_order = 64"),
            ],
            "rom",
            &["numerics.rom_panels", "65536 nodes"],
        ),
        // Item 12.
        (
            &[("rtol =", "rtol = 1e-16")],
            "rom",
            &["numerics.rtol", "1e-16", "[1e-15, 0.1]"],
        ),
        // Unrepresentable inputs of items 10 and 11.
        (
            &[("k =", "k = 1e-9")],
            "full",
            &["initial.k", "1e-9", "valid range"],
        ),
        (
            &[("k =", "k = 1e300")],
            "rom",
            &["initial.k", "1e300", "valid range"],
        ),
        (
            &[("length =", "length = 1e300")],
            "rom",
            &["rod.length", "1e300", "valid range"],
        ),
        (
            &[("eps0 =", "eps0 = 1e300")],
            "full",
            &["initial.eps0", "1e300", "valid range"],
        ),
        (
            &[("mu0 =", "mu0 = -1")],
            "rom",
            &["initial.mu0", "-1.0", "det M", "cannot start"],
        ),
        (
            &[("mu0 =", "mu0 = -3")],
            "full",
            &["initial.mu0", "-3.0", "valid range"],
        ),
        (
            &[("mu0 =", "mu0 = -0.1")],
            "rom",
            &["initial.mu0", "det M", "numerics.det_threshold"],
        ),
        // Item 6.
        (
            &[("theta0 =", "theta0 = 1e12")],
            "rom",
            &["initial.theta0", "1e12", "valid range"],
        ),
        // Item 4.
        (
            &[("beta =", "beta = { kind = \"constant\", value = 1.5 }")],
            "rom",
            &["activation.beta", "1.5", "[0, 1]"],
        ),
        (
            &[("beta =", "beta = { kind = \"constant\", value = -0.5 }")],
            "full",
            &["activation.beta", "-0.5", "[0, 1]"],
        ),
        (
            &[(
                "beta =",
                "beta = { kind = \"affine\", intercept = 0.5, slope = 1.0 }",
            )],
            "rom",
            &["activation.beta", "1.75", "[0, 1]"],
        ),
        (
            &[(
                "beta =",
                "beta = { kind = \"table\", t = [0.0, 0.5], value = [0.2, 1.01] }",
            )],
            "rom",
            &["activation.beta", "1.01", "[0, 1]"],
        ),
    ];
    for (edits, model, needles) in cases {
        let o = simulate(&s, model, &scenario_with(edits), &[]);
        let err = stderr(&o);
        assert_eq!(code(&o), Some(2), "{edits:?} ({model}): {err}");
        for n in *needles {
            assert!(
                err.contains(n),
                "{edits:?} ({model}): `{n}` missing in: {err}"
            );
        }
        // No 300-digit numbers, and nothing written.
        assert!(
            !err.contains("00000000000000000000"),
            "{edits:?}: huge number printed in full: {err}"
        );
        assert!(!s.join("run").exists(), "{edits:?}: output written");
    }
}

#[test]
fn the_ranges_accept_the_sizes_the_issue_names() {
    // 64 x 16 ROM nodes and 2000 elements run (tiny horizons); a step count of 1e7 and 1e6
    // samples pass validation (checked by the library tests, too long to run here).
    let s = Scratch::new("rel-accept");
    let toml = scenario_with(&[
        ("rom_panels =", "rom_panels = 16"),
        ("rom_order =", "rom_order = 64"),
    ]);
    let o = simulate(&s, "rom", &toml, &["--t-end", "0.002"]);
    expect_code(&o, 0);
    let toml = scenario_with(&[
        ("n_elements =", "n_elements = 2000"),
        ("dt_full =", "dt_full = 1e-8"),
    ]);
    std::fs::remove_dir_all(s.join("run")).unwrap();
    let o = simulate(&s, "full", &toml, &["--t-end", "1e-6"]);
    expect_code(&o, 0);
}

#[test]
fn sweep_grids_are_bounded_and_beta0_stays_in_0_1() {
    let s = Scratch::new("rel-sweep");
    for (flag, val, needles) in [
        (
            "--v0",
            "1:2:100000000000",
            &["--v0", "100000000000", "[1, 1000000]"][..],
        ),
        ("--v0", "1:2:100000", &["--v0/--beta0", "2100000 cells"][..]),
        ("--beta0", "0:1.5:3", &["--beta0", "[0, 1]"][..]),
        ("--beta0", "-0.5:1:3", &["--beta0", "[0, 1]"][..]),
    ] {
        let o = run_in(&s.0, &["sweep", flag, val, "--out", "map"]);
        let err = stderr(&o);
        assert_eq!(code(&o), Some(2), "{flag} {val}: {err}");
        for n in needles {
            assert!(err.contains(n), "{flag} {val}: `{n}` missing in {err}");
        }
        assert!(!s.join("map").exists());
    }
}

/// The rows of the block of `t` of a long-format CSV (first column t), as text.
fn block(text: &str, t: &str) -> Vec<String> {
    text.lines()
        .skip(1)
        .filter(|l| l.split(',').next() == Some(t))
        .map(|l| l.to_string())
        .collect()
}

#[test]
fn snapshot_times_off_the_output_grid_are_sampled_exactly() {
    let s = Scratch::new("rel-snap");
    let times = "snapshot_times = [0.0, 0.0005, 0.0123456, 0.03333333333333333, 0.04]";
    let toml = scenario_with(&[("snapshot_times =", times)]);
    for model in ["full", "rom"] {
        let _ = std::fs::remove_dir_all(s.join("run"));
        let o = simulate(&s, model, &toml, &["--t-end", "0.04"]);
        expect_code(&o, 0);
        let curv = std::fs::read_to_string(s.join("run/curvature.csv")).unwrap();
        let mut ts: Vec<&str> = curv
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap())
            .collect();
        ts.dedup();
        assert_eq!(
            ts,
            ["0.0", "0.0005", "0.0123456", "0.03333333333333333", "0.04"],
            "{model}"
        );
    }
    // The full rod's snapshot at 0.0123456 is the state there: the same as the last snapshot
    // of a run that ends at 0.0123456 (the same steps, the last one cut there), bit for bit.
    let _ = std::fs::remove_dir_all(s.join("run"));
    let o = simulate(&s, "full", &toml, &["--t-end", "0.04"]);
    expect_code(&o, 0);
    let long = std::fs::read_to_string(s.join("run/shape.csv")).unwrap();
    std::fs::rename(s.join("run"), s.join("long")).unwrap();
    let o = simulate(&s, "full", &toml, &["--t-end", "0.0123456"]);
    expect_code(&o, 0);
    let short = std::fs::read_to_string(s.join("run/shape.csv")).unwrap();
    let a = block(&long, "0.0123456");
    assert_eq!(a.len(), 101);
    assert_eq!(a, block(&short, "0.0123456"));
    // The ROM's: within the integrator's tolerance of the run that ends there.
    let kappa_at = |dir: &str, t: &str| -> Vec<f64> {
        let text = std::fs::read_to_string(s.join(dir).join("curvature.csv")).unwrap();
        block(&text, t)
            .iter()
            .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
            .collect()
    };
    for d in ["run", "long"] {
        std::fs::remove_dir_all(s.join(d)).unwrap();
    }
    expect_code(&simulate(&s, "rom", &toml, &["--t-end", "0.04"]), 0);
    std::fs::rename(s.join("run"), s.join("long")).unwrap();
    expect_code(&simulate(&s, "rom", &toml, &["--t-end", "0.0123456"]), 0);
    let (a, b) = (kappa_at("long", "0.0123456"), kappa_at("run", "0.0123456"));
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let worst = a
        .iter()
        .zip(&b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(
        worst <= 1e-5 * scale,
        "ROM snapshot differs by {worst} (scale {scale})"
    );
}

#[test]
fn sample_times_are_i_times_the_interval_whatever_dt() {
    let s = Scratch::new("rel-grid");
    let toml = scenario_with(&[("dt_full =", "dt_full = 3e-5")]);
    let o = simulate(&s, "full", &toml, &["--t-end", "0.01"]);
    expect_code(&o, 0);
    let text = std::fs::read_to_string(s.join("run/states.csv")).unwrap();
    let ts: Vec<String> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().to_string())
        .collect();
    let want: Vec<String> = (0..=10).map(|i| format!("{:?}", i as f64 * 1e-3)).collect();
    assert_eq!(ts, want);
    // The default step: the last row of a 5 s run is 4.999 (i x 1e-3), not k x 1e-5 noise;
    // here the same on a short horizon: every t is i x 1e-3 printed shortest round-trip.
    let toml = scenario_with(&[]);
    std::fs::remove_dir_all(s.join("run")).unwrap();
    let o = simulate(&s, "full", &toml, &["--t-end", "0.76"]);
    expect_code(&o, 0);
    let text = std::fs::read_to_string(s.join("run/states.csv")).unwrap();
    for (i, l) in text.lines().skip(1).enumerate() {
        let t = l.split(',').next().unwrap();
        assert_eq!(t, format!("{:?}", i as f64 * 1e-3), "row {i}");
    }
}

#[test]
fn theta0_turns_do_not_change_mu_and_eps() {
    // theta0 and theta0 + 2 pi n: the same (mu, eps) rows; the model sees the reduced angle.
    let s = Scratch::new("rel-theta");
    let base = std::f64::consts::FRAC_PI_6;
    let turned = base + std::f64::consts::TAU * 100_000.0;
    let mut rows = Vec::new();
    for th in [base, turned] {
        let _ = std::fs::remove_dir_all(s.join("run"));
        let toml = scenario_with(&[("theta0 =", &format!("theta0 = {th:?}"))]);
        let o = simulate(&s, "rom", &toml, &["--t-end", "0.05"]);
        expect_code(&o, 0);
        let text = std::fs::read_to_string(s.join("run/states.csv")).unwrap();
        let v: Vec<(f64, f64)> = text
            .lines()
            .skip(1)
            .map(|l| {
                let f: Vec<f64> = l.split(',').take(3).map(|x| x.parse().unwrap()).collect();
                (f[1], f[2])
            })
            .collect();
        rows.push(v);
    }
    assert_eq!(rows[0].len(), rows[1].len());
    for (a, b) in rows[0].iter().zip(&rows[1]) {
        assert!((a.0 - b.0).abs() <= 1e-9 * a.0.abs(), "mu {a:?} vs {b:?}");
        assert!((a.1 - b.1).abs() <= 1e-9 * a.1.abs(), "eps {a:?} vs {b:?}");
    }
}

#[test]
fn compare_states_no_agreement_from_too_few_samples() {
    let s = Scratch::new("rel-compare");
    let o = run_in(
        &s.0,
        &[
            "compare",
            "--scenario",
            "bend-propagation",
            "--t-end",
            "0.004",
            "--out",
            "c",
        ],
    );
    expect_code(&o, 0);
    let err = stderr(&o);
    assert!(
        err.contains("no agreement claimed") && err.contains("5 common samples"),
        "{err}"
    );
    let j = json(&s.join("c/comparison.json"));
    assert_eq!(j["samples_compared"], 5);
    assert_eq!(j["agreement"], false);
    let o = run_in(
        &s.0,
        &[
            "compare",
            "--scenario",
            "bend-propagation",
            "--t-end",
            "0.02",
            "--out",
            "d",
        ],
    );
    expect_code(&o, 0);
    let err = stderr(&o);
    assert!(
        err.contains("(21 samples)") && err.contains("mu RMS"),
        "{err}"
    );
    assert_eq!(json(&s.join("d/comparison.json"))["agreement"], true);
}

#[test]
fn fit_points_refuses_lengths_that_cannot_carry_the_points() {
    let s = Scratch::new("rel-length");
    // Six points on a gentle arc of about 0.1 m.
    let mut text = String::from("t,x,y\n");
    for i in 0..6 {
        let a = 0.2 * i as f64 / 5.0;
        text.push_str(&format!(
            "0,{:?},{:?}\n",
            0.5 * a.sin(),
            0.5 * (1.0 - a.cos())
        ));
    }
    let p = s.write("pts.csv", &text);
    for (len, why) in [
        ("1e-300", "farther than twice"),
        ("1e300", "1000 times"),
        ("0.01", "farther than twice"),
    ] {
        let o = run_in(
            &s.0,
            &[
                "fit",
                "points",
                p.to_str().unwrap(),
                "--length",
                len,
                "--out",
                "rec",
            ],
        );
        let err = stderr(&o);
        assert_eq!(code(&o), Some(2), "{len}: {err}");
        assert!(
            err.contains("--length") && err.contains(why) && err.contains(len),
            "{len}: {err}"
        );
        assert!(!s.join("rec").exists());
    }
    let o = run_in(
        &s.0,
        &[
            "fit",
            "points",
            p.to_str().unwrap(),
            "--length",
            "0.2",
            "--out",
            "rec",
        ],
    );
    expect_code(&o, 0);
}
