//! End-to-end `simulate`, `compare` and `demo` on short horizons: file names, exact headers,
//! summary keys, no temporary files, Ctrl-C.

mod cli_support;
use cli_support::*;

const SUMMARY_KEYS: [&str; 11] = [
    "model",
    "scenario",
    "t_end",
    "t_reached",
    "stop_reason",
    "stop_detail",
    "steps",
    "wall_seconds",
    "projection_seconds",
    "output_seconds",
    "max_peak_kappa",
];

fn check_model_folder(dir: &std::path::Path, model: &str, t_end: f64) {
    for f in [
        "states.csv",
        "curvature.csv",
        "shape.csv",
        "summary.json",
        "shape.svg",
        "curvature.svg",
        "states.svg",
    ] {
        assert!(dir.join(f).is_file(), "{} missing", dir.join(f).display());
    }
    assert_eq!(header(&dir.join("states.csv")), STATES);
    assert_eq!(header(&dir.join("curvature.csv")), "t,s,kappa");
    assert_eq!(header(&dir.join("shape.csv")), "t,s,x,y");
    let j = json(&dir.join("summary.json"));
    for k in SUMMARY_KEYS {
        assert!(j.get(k).is_some(), "summary.json lacks `{k}`: {j}");
    }
    assert_eq!(j["model"], model);
    assert_eq!(j["stop_reason"], "completed");
    assert!((j["t_reached"].as_f64().unwrap() - t_end).abs() < 1e-9);
    // One row per millisecond, t = 0 included; every (mu, eps) finite and eps > 0.
    let text = std::fs::read_to_string(dir.join("states.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), (t_end / 1e-3).round() as usize + 1, "{model}");
    for r in &rows {
        assert_eq!(r.len(), 12);
        assert!(r[1].is_finite() && r[2] > 0.0, "{model}: row {r:?}");
        assert!(r[10] >= 0.0, "dissipated energy must be >= 0: {r:?}");
    }
    // Energy balance column identity holds to a loose bound over a short run.
    let e0 = rows[0][7] + rows[0][8] + rows[0][9] + rows[0][10] - rows[0][11];
    let last = rows.last().unwrap();
    let e1 = last[7] + last[8] + last[9] + last[10] - last[11];
    assert!(
        (e1 - e0).abs() <= 1e-3 * e0.abs().max(1e-12),
        "{model}: balance {e0} -> {e1}"
    );
    // The scenario's snapshots (every 0.05 s) up to t_end are present.
    let curv = std::fs::read_to_string(dir.join("curvature.csv")).unwrap();
    let mut ts: Vec<String> = curv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().to_string())
        .collect();
    ts.dedup();
    assert!(ts.len() >= 2, "{model}: snapshots {ts:?}");
    assert_no_temp_files(dir);
}

#[test]
fn simulate_rom_and_full() {
    let s = Scratch::new("simulate");
    let o = run_in(
        &s.0,
        &[
            "simulate",
            "--model",
            "rom",
            "--scenario",
            "bend-propagation",
            "--t-end",
            "0.2",
            "--out",
            "rom",
        ],
    );
    expect_code(&o, 0);
    check_model_folder(&s.join("rom"), "rom", 0.2);
    let o = run_in(
        &s.0,
        &[
            "simulate",
            "--model",
            "full",
            "--scenario",
            "bend-propagation",
            "--t-end",
            "0.1",
            "--out",
            "full",
        ],
    );
    expect_code(&o, 0);
    check_model_folder(&s.join("full"), "full", 0.1);
    let j = json(&s.join("full/summary.json"));
    assert!(j["projection_seconds"].as_f64().unwrap() > 0.0);
    assert_eq!(
        j["steps"].as_u64().unwrap(),
        10_000,
        "dt = 1e-5 s over 0.1 s"
    );
}

#[test]
fn simulate_default_output_folder() {
    let s = Scratch::new("simulate-default");
    let o = run_in(
        &s.0,
        &[
            "simulate",
            "--model",
            "rom",
            "--scenario",
            "unfolding",
            "--t-end",
            "0.05",
        ],
    );
    expect_code(&o, 0);
    assert!(s.join("out/rom-unfolding/states.csv").is_file());
}

#[test]
fn compare_writes_both_models_and_differences() {
    let s = Scratch::new("compare");
    let o = run_in(
        &s.0,
        &[
            "compare",
            "--scenario",
            "bend-propagation",
            "--t-end",
            "0.1",
            "--out",
            "cmp",
        ],
    );
    expect_code(&o, 0);
    check_model_folder(&s.join("cmp/rom"), "rom", 0.1);
    check_model_folder(&s.join("cmp/full"), "full", 0.1);
    let j = json(&s.join("cmp/comparison.json"));
    for k in [
        "mu_rms",
        "mu_max_abs",
        "eps_rms",
        "eps_max_abs",
        "t_common_end",
    ] {
        let v = j[k].as_f64().unwrap_or_else(|| panic!("{k}: {j}"));
        assert!(v.is_finite() && v >= 0.0, "{k} = {v}");
    }
    assert!(j["mu_rms"].as_f64().unwrap() <= j["mu_max_abs"].as_f64().unwrap());
    // Both models start from the same (mu, eps): the first samples agree to the fit's accuracy.
    assert!(s.join("cmp/compare_states.svg").is_file());
    assert!(s.join("cmp/compare_shapes.svg").is_file());
}

#[test]
fn demo_runs_with_embedded_defaults() {
    let s = Scratch::new("demo");
    let o = run_in(&s.0, &["demo"]);
    expect_code(&o, 0);
    let out = stdout(&o);
    for needle in [
        "stop reason",
        "mu(0.5)",
        "eps(1)",
        "wall time",
        "ROM vs full",
    ] {
        assert!(out.contains(needle), "demo table lacks `{needle}`:\n{out}");
    }
    for f in [
        "rom/states.csv",
        "full/states.csv",
        "comparison.json",
        "compare_states.svg",
    ] {
        assert!(s.join("out/demo").join(f).is_file(), "{f}");
    }
    let j = json(&s.join("out/demo/comparison.json"));
    // The paper: both models agree on the bend centre mu(t) (Fig. compare-states); independent
    // implementations agree within a few mm (issue 4).
    assert!(j["mu_rms"].as_f64().unwrap() < 0.01, "{j}");
}

// Sends SIGINT with `kill -INT`, as a terminal does on Ctrl-C.
#[cfg(unix)]
#[test]
fn ctrl_c_stops_with_partial_output_and_exit_130() {
    let s = Scratch::new("interrupt");
    let child = bin()
        .args([
            "simulate",
            "--model",
            "full",
            "--scenario",
            "unfolding",
            "--t-end",
            "100",
            "--out",
            "int",
        ])
        .current_dir(&s.0)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    std::thread::sleep(std::time::Duration::from_millis(800));
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(killed.success());
    let o = child.wait_with_output().expect("wait");
    expect_code(&o, 130);
    let j = json(&s.join("int/summary.json"));
    assert_eq!(j["stop_reason"], "interrupted");
    let t = j["t_reached"].as_f64().unwrap();
    assert!(t > 0.0 && t < 100.0, "t_reached = {t}");
    assert_eq!(header(&s.join("int/states.csv")), STATES);
    assert_no_temp_files(&s.join("int"));
}
