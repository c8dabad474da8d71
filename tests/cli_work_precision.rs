//! `work-precision`: the exact CSV header, one row per (stepper, setting) with the interface
//! stepper ids, finite errors that fall with the setting, and the SVG figure; bad usage is
//! exit 2. (The ROM and full-rod suites take seconds; their problems are unit-tested in
//! src/work_precision.rs on tiny horizons.)

mod cli_support;
use cli_support::*;

fn check_model(model: &str) {
    let s = Scratch::new(&format!("wp-{model}"));
    let o = run_in(&s.0, &["work-precision", "--model", model, "--out", "wp"]);
    expect_code(&o, 0);
    let csv = std::fs::read_to_string(s.join("wp/work_precision.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "model,stepper,setting,error,rhs_evals,steps,wall_seconds"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert!(rows.len() >= 20, "{} rows", rows.len());
    let mut ids: Vec<&str> = Vec::new();
    for r in &rows {
        assert_eq!(r.len(), 7, "{r:?}");
        assert_eq!(r[0], model);
        if !ids.contains(&r[1].as_str()) {
            ids.push(&r[1]);
        }
        let setting: f64 = r[2].parse().unwrap();
        let error: f64 = r[3].parse().unwrap();
        let rhs: usize = r[4].parse().unwrap();
        let steps: usize = r[5].parse().unwrap();
        let wall: f64 = r[6].parse().unwrap();
        assert!(setting > 0.0 && error.is_finite() && error > 0.0, "{r:?}");
        assert!(rhs >= steps && steps > 0 && wall >= 0.0, "{r:?}");
    }
    assert_eq!(
        ids,
        [
            "position-verlet",
            "pefrl",
            "rk4",
            "dopri5",
            "dop853",
            "tsit5",
            "bs3",
            "radau5"
        ]
    );
    // Within each stepper, the finest setting gives the smallest error.
    for id in ids {
        let mut pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r[1] == id)
            .map(|r| (r[2].parse().unwrap(), r[3].parse().unwrap()))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let min = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        assert_eq!(pts[0].1.to_bits(), min.to_bits(), "{id}: {pts:?}");
    }
    let svg = std::fs::read_to_string(s.join("wp/work_precision.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("dopri5") && svg.contains("wall time"));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("reference:") && out.contains("passed"),
        "{out}"
    );
    // No temporary file left behind.
    let names: Vec<String> = std::fs::read_dir(s.join("wp"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
}

#[test]
fn oscillator_suite_writes_csv_and_figure() {
    check_model("oscillator");
}

#[test]
fn pendulum_suite_writes_csv_and_figure() {
    check_model("pendulum");
}

#[test]
fn unknown_model_is_bad_usage() {
    let s = Scratch::new("wp-bad");
    let o = run_in(&s.0, &["work-precision", "--model", "nope"]);
    expect_code(&o, 2);
    let o = run_in(&s.0, &["work-precision"]);
    expect_code(&o, 2);
}
