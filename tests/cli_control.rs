//! `control track` end to end: a target made by the ROM from known constant-speed controls
//! over a short horizon is fitted (exit 0, every file of interface.md with its header); a
//! run stopped after one iteration exits 1 with the best iterate written; bad targets exit 2
//! naming the file, line and field, leaving no output folder.

mod cli_support;
use cli_support::*;
use control::family::{Controls, Family};
use control::sensitivity::{Integration, RomProblem};

const T_END: f64 = 0.1;

/// The bend-propagation scenario cut to 0.1 s, as a TOML file.
fn config(s: &Scratch) -> std::path::PathBuf {
    let mut sc = scenario::Scenario::builtin("bend-propagation").unwrap();
    sc.set_t_end(T_END).unwrap();
    sc.snapshot_times = vec![0.0, 0.05, 0.1];
    s.write("short.toml", &sc.to_toml())
}

/// mu, eps of the ROM with alpha = 0.035 + 0.2 t, beta = 0.6 every 5 ms.
fn target_csv() -> String {
    let mut sc = scenario::Scenario::builtin("bend-propagation").unwrap();
    sc.set_t_end(T_END).unwrap();
    let prob = RomProblem::new(sc.ansatz().unwrap(), &sc.rom_config().unwrap()).unwrap();
    let c = Controls::new(Family::Constant, vec![0.035, 0.2, 0.6]).unwrap();
    let times: Vec<f64> = (1..=20).map(|k| 0.005 * k as f64).collect();
    let ev = prob
        .run(&c, &times, T_END, false, &Integration::at(1e-10))
        .unwrap();
    let mut o = String::from("t,mu,eps\n");
    for (k, t) in times.iter().enumerate() {
        o.push_str(&format!("{t},{},{}\n", ev.y_at(k, 0), ev.y_at(k, 1)));
    }
    o
}

#[test]
fn track_fits_a_rom_target_and_writes_every_file() {
    let s = Scratch::new("control-track");
    let cfg = config(&s);
    s.write("target.csv", &target_csv());
    let o = run_in(
        &s.0,
        &[
            "control",
            "track",
            "--target",
            "target.csv",
            "--config",
            cfg.to_str().unwrap(),
            "--family",
            "constant",
            "--out",
            "res",
        ],
    );
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("iteration   0"), "progress lines: {err}");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.starts_with("[activation]\nalpha = { kind = \"affine\""),
        "{out}"
    );
    let read = |p: &str| std::fs::read_to_string(s.join(p)).unwrap();
    assert!(read("res/controls.csv").starts_with("t,alpha,beta\n"));
    assert!(read("res/iterations.csv")
        .starts_with("iteration,objective,gradient_norm,constraint_violation,step\n"));
    for f in [
        "rom/states.csv",
        "full/states.csv",
        "rom/summary.json",
        "full/summary.json",
        "scenario.toml",
    ] {
        assert!(s.join(&format!("res/{f}")).exists(), "{f} missing");
    }
    let j: serde_json::Value = serde_json::from_str(&read("res/summary.json")).unwrap();
    for k in [
        "problem",
        "family",
        "knots",
        "objective",
        "iterations",
        "converged",
        "reason",
        "wall_seconds",
        "rom_outcome",
        "full_outcome",
    ] {
        assert!(j.get(k).is_some(), "summary.json lacks {k}");
    }
    assert_eq!(j["converged"], true);
    let p = &j["parameters"];
    for (name, v) in [("alpha0", 0.035), ("v0", 0.2), ("beta0", 0.6)] {
        let got = p[name].as_f64().unwrap();
        assert!((got - v).abs() < 1e-5 * v, "{name}: {got}");
    }
    // The ROM run of the optimised controls tracks its own target closely.
    let rom_rms = j["rom_outcome"]["tracking_rms_mu"].as_f64().unwrap();
    assert!(rom_rms < 1e-6, "ROM mu RMS {rom_rms}");
    assert!(j["full_outcome"]["tracking_rms_mu"]
        .as_f64()
        .unwrap()
        .is_finite());
    // The printed activation block runs through simulate --config.
    let sc_text = read("res/scenario.toml");
    assert!(sc_text.contains(out.lines().nth(1).unwrap()));
}

#[test]
fn track_that_does_not_converge_exits_1_with_its_best_iterate() {
    let s = Scratch::new("control-track-noconv");
    let cfg = config(&s);
    s.write("target.csv", &target_csv());
    let o = run_in(
        &s.0,
        &[
            "control",
            "track",
            "--target",
            "target.csv",
            "--config",
            cfg.to_str().unwrap(),
            "--family",
            "constant",
            "--max-iter",
            "1",
            "--out",
            "res",
        ],
    );
    assert_eq!(code(&o), Some(1), "{}", stderr(&o));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(s.join("res/summary.json")).unwrap())
            .unwrap();
    assert_eq!(j["converged"], false);
    assert_eq!(j["reason"], "max iterations");
    assert!(s.join("res/controls.csv").exists());
}

#[test]
fn bad_targets_exit_2_naming_line_and_field() {
    let s = Scratch::new("control-track-bad");
    let cfg = config(&s);
    let cases = [
        (
            "unsorted",
            "t,mu,eps\n0.02,0.05,20\n0.01,0.05,20\n",
            "line 3",
        ),
        (
            "duplicate",
            "t,mu,eps\n0.02,0.05,20\n0.02,0.05,20\n",
            "increase strictly",
        ),
        ("nan", "t,mu,eps\n0.02,NaN,20\n", "line 2"),
        ("negative_eps", "t,mu,eps\n0.02,0.05,-3\n", "eps"),
        ("past_horizon", "t,mu,eps\n0.5,0.05,20\n", "horizon"),
        ("missing_column", "t,mu\n0.02,0.05\n", "eps"),
    ];
    for (name, text, needle) in cases {
        let f = s.write(&format!("{name}.csv"), text);
        let o = run_in(
            &s.0,
            &[
                "control",
                "track",
                "--target",
                f.to_str().unwrap(),
                "--config",
                cfg.to_str().unwrap(),
                "--out",
                name,
            ],
        );
        assert_eq!(code(&o), Some(2), "{name}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains(needle) && e.contains(&format!("{name}.csv")),
            "{name}: {e}"
        );
        assert!(!s.join(name).exists(), "{name}: output folder left behind");
    }
}

/// `bendprop control deliver --config CFG --s-target ST --t-final TF --eps-min EM EXTRA...`
/// run in the scratch folder.
fn deliver_in(
    s: &Scratch,
    cfg: &std::path::Path,
    [st, tf, em]: [&str; 3],
    extra: &[&str],
) -> std::process::Output {
    let mut args = vec![
        "control",
        "deliver",
        "--config",
        cfg.to_str().unwrap(),
        "--s-target",
        st,
        "--t-final",
        tf,
        "--eps-min",
        em,
    ];
    args.extend_from_slice(extra);
    run_in(&s.0, &args)
}

/// `control deliver` with the constant family on the short scenario: exit 0 (its KKT test
/// met), every file of interface.md, the delivery met by the ROM run of the optimised
/// controls, the activation block on stdout.
#[test]
fn deliver_meets_a_small_delivery_and_writes_every_file() {
    let s = Scratch::new("control-deliver");
    let cfg = config(&s);
    let o = deliver_in(
        &s,
        &cfg,
        ["0.045", "0.08", "57"],
        &["--family", "constant", "--out", "res"],
    );
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("control deliver: iteration   0"));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.starts_with("[activation]\nalpha = { kind = \"affine\""),
        "{out}"
    );
    let read = |p: &str| std::fs::read_to_string(s.join(p)).unwrap();
    assert!(read("res/controls.csv").starts_with("t,alpha,beta\n"));
    assert!(read("res/iterations.csv")
        .starts_with("iteration,objective,gradient_norm,constraint_violation,step\n"));
    for f in [
        "rom/states.csv",
        "full/states.csv",
        "full/summary.json",
        "scenario.toml",
    ] {
        assert!(s.join(&format!("res/{f}")).exists(), "{f} missing");
    }
    let j: serde_json::Value = serde_json::from_str(&read("res/summary.json")).unwrap();
    for k in [
        "problem",
        "family",
        "knots",
        "objective",
        "iterations",
        "converged",
        "reason",
        "wall_seconds",
        "rom_outcome",
        "full_outcome",
    ] {
        assert!(j.get(k).is_some(), "summary.json lacks {k}");
    }
    assert_eq!(j["problem"], "deliver");
    assert_eq!(j["converged"], true);
    assert_eq!(j["method"], "sqp");
    assert!(j["gradients"].as_u64().unwrap() > 0);
    // The scenario run to t_f = 0.08 s: the ROM's final mu within the 1e-4 L0 tolerance.
    let mu = j["rom_outcome"]["mu_final"].as_f64().unwrap();
    assert!(mu >= 0.045 - 1e-4 * 0.2, "ROM mu_final {mu}");
    assert!(j["rom_outcome"]["eps_min"].as_f64().unwrap() >= 57.0 * (1.0 - 1e-4));
    assert!(j["full_outcome"]["mu_final"].as_f64().unwrap().is_finite());
    assert!(read("res/scenario.toml").contains("t_end = 0.08"));
}

/// A budget of one iteration: exit 1, the best iterate written.
#[test]
fn deliver_that_does_not_converge_exits_1_with_its_best_iterate() {
    let s = Scratch::new("control-deliver-noconv");
    let cfg = config(&s);
    let o = deliver_in(
        &s,
        &cfg,
        ["0.045", "0.05", "57"],
        &["--family", "constant", "--max-iter", "1", "--out", "res"],
    );
    assert_eq!(code(&o), Some(1), "{}", stderr(&o));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(s.join("res/summary.json")).unwrap())
            .unwrap();
    assert_eq!(j["converged"], false);
    assert_eq!(j["reason"], "max iterations");
    assert!(s.join("res/controls.csv").exists());
}

/// Infeasible requests exit 2 naming the value, before any folder exists.
#[test]
fn deliver_refuses_infeasible_requests_with_exit_2() {
    let s = Scratch::new("control-deliver-bad");
    let cfg = config(&s);
    let cases = [
        ("beyond_tip", "0.3", "0.05", "57", "s_target"),
        ("zero_target", "0", "0.05", "57", "s_target"),
        ("zero_time", "0.05", "0", "57", "t_final"),
        ("negative_time", "0.05", "-1", "57", "t_final"),
        ("past_limits", "0.05", "1e9", "57", "horizon limits"),
        ("negative_eps", "0.05", "0.05", "-1", "eps_min"),
        ("above_eps0", "0.05", "0.05", "150", "initial sharpness"),
    ];
    for (name, st, tf, em, needle) in cases {
        let o = deliver_in(&s, &cfg, [st, tf, em], &["--out", name]);
        assert_eq!(code(&o), Some(2), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{name}: {}", stderr(&o));
        assert!(!s.join(name).exists(), "{name}: output folder left behind");
    }
}

/// An unknown `--method` is refused by the flag parser (exit 2, naming the flag and the
/// methods), before any folder exists.
#[test]
fn deliver_refuses_an_unknown_method() {
    let s = Scratch::new("control-deliver-method");
    let cfg = config(&s);
    let o = deliver_in(
        &s,
        &cfg,
        ["0.045", "0.05", "57"],
        &["--method", "newton", "--out", "res"],
    );
    assert_eq!(code(&o), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("--method") && e.contains("sqp") && e.contains("al"),
        "{e}"
    );
    assert!(!s.join("res").exists());
}

/// The projection of a hidden full-rod run (alpha = (0.2 + 0.5 t) L0, beta = 0.8) every
/// 10 ms over 0.1 s: a target the full rod can reach.
fn full_rod_target_csv() -> String {
    let mut sc = scenario::Scenario::builtin("bend-propagation").unwrap();
    sc.set_t_end(T_END).unwrap();
    let l0 = sc.rod.length;
    sc.activation = Some(
        drag_muscle::StiffeningWave::new(
            drag_muscle::Schedule::Affine {
                intercept: 0.2 * l0,
                slope: 0.5 * l0,
            },
            drag_muscle::Schedule::Constant { value: 0.8 },
            200.0,
        )
        .unwrap(),
    );
    let run = scenario::run_full(&sc, &scenario::RunOptions::default()).unwrap();
    let mut o = String::from("t,mu,eps\n");
    for s in run.samples.iter().skip(10).step_by(10) {
        o.push_str(&format!("{},{},{}\n", s.t, s.mu, s.eps));
    }
    o
}

#[test]
fn mpc_runs_the_closed_loop_and_writes_every_file() {
    let s = Scratch::new("control-mpc");
    let cfg = config(&s);
    s.write("target.csv", &full_rod_target_csv());
    let o = run_in(
        &s.0,
        &[
            "control",
            "mpc",
            "--target",
            "target.csv",
            "--config",
            cfg.to_str().unwrap(),
            "--interval",
            "0.05",
            "--horizon",
            "0.1",
            "--knots",
            "3",
            "--out",
            "res",
        ],
    );
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(
        err.matches("control mpc: t ").count(),
        2,
        "progress lines: {err}"
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.starts_with("[activation]\n"), "{out}");
    let read = |p: &str| std::fs::read_to_string(s.join(p)).unwrap();
    assert!(read("res/controls.csv").starts_with("t,alpha,beta\n"));
    assert_eq!(read("res/iterations.csv").lines().count(), 3);
    assert_eq!(read("res/mpc.csv").lines().count(), 3);
    for f in ["rom/states.csv", "full/states.csv", "scenario.toml"] {
        assert!(s.join(&format!("res/{f}")).exists(), "{f} missing");
    }
    let j: serde_json::Value = serde_json::from_str(&read("res/summary.json")).unwrap();
    assert_eq!(j["problem"], "mpc");
    assert_eq!(j["converged"], true);
    for m in ["rom_outcome", "full_outcome"] {
        for k in ["mu_final", "eps_min", "tracking_rms_mu", "tracking_rms_eps"] {
            assert!(j[m][k].as_f64().is_some_and(f64::is_finite), "{m}.{k}: {j}");
        }
    }
    // The closed loop's full/ is the applied history's run: simulate --config scenario.toml
    // reproduces its states.csv.
    let o2 = run_in(
        &s.0,
        &[
            "simulate",
            "--model",
            "full",
            "--config",
            "res/scenario.toml",
            "--out",
            "again",
        ],
    );
    assert_eq!(code(&o2), Some(0), "{}", stderr(&o2));
    assert_eq!(read("again/states.csv"), read("res/full/states.csv"));
}

#[test]
fn mpc_bad_input_exits_2_before_any_folder() {
    let s = Scratch::new("control-mpc-bad");
    let cfg = config(&s);
    s.write("target.csv", "t,mu,eps\n0.05,0.05,90\n");
    s.write("bad.csv", "t,mu,eps\n0.05,0.05,-3\n");
    let cases: [(&str, &[&str], &str); 5] = [
        (
            "zero_interval",
            &["--interval", "0", "--target", "target.csv"],
            "--interval",
        ),
        (
            "interval_gt_h",
            &[
                "--interval",
                "0.08",
                "--horizon",
                "0.05",
                "--target",
                "target.csv",
            ],
            "--interval",
        ),
        (
            "h_past_end",
            &["--horizon", "0.5", "--target", "target.csv"],
            "--horizon",
        ),
        (
            "off_grid",
            &[
                "--interval",
                "0.0505",
                "--horizon",
                "0.1",
                "--target",
                "target.csv",
            ],
            "output interval",
        ),
        (
            "bad_target",
            &[
                "--interval",
                "0.05",
                "--horizon",
                "0.1",
                "--target",
                "bad.csv",
            ],
            "bad.csv",
        ),
    ];
    for (name, extra, needle) in cases {
        let mut args = vec![
            "control",
            "mpc",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            name,
        ];
        args.extend_from_slice(extra);
        let o = run_in(&s.0, &args);
        assert_eq!(code(&o), Some(2), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{name}: {}", stderr(&o));
        assert!(!s.join(name).exists(), "{name}: output folder left behind");
    }
}
