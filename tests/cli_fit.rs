//! `fit curvature` and `fit points` on synthetic files: recovery of known parameters, exact
//! headers, and every bad input refused with file, line and field (exit 2, no output file).

mod cli_support;
use cli_support::*;

fn phi(k: f64, mu: f64, eps: f64, s: f64) -> f64 {
    k * eps / (1.0 + (eps * (s - mu)).powi(2))
}

fn profile_csv(with_t: bool) -> String {
    let mut o = String::from(if with_t { "t,s,kappa\n" } else { "s,kappa\n" });
    let frames: &[(f64, f64, f64)] = if with_t {
        &[(0.0, 0.06, 80.0), (0.1, 0.08, 70.0), (0.2, 0.1, 60.0)]
    } else {
        &[(0.0, 0.06, 80.0)]
    };
    for &(t, mu, eps) in frames {
        for i in 0..=99 {
            let s = 0.2 * i as f64 / 99.0;
            let k = phi(1.2, mu, eps, s);
            if with_t {
                o.push_str(&format!("{t},{s},{k}\n"));
            } else {
                o.push_str(&format!("{s},{k}\n"));
            }
        }
    }
    o
}

fn rows(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn fit_curvature_recovers_parameters() {
    let s = Scratch::new("fit-curv");
    let f = s.write("one.csv", &profile_csv(false));
    let o = run_in(&s.0, &["fit", "curvature", f.to_str().unwrap()]);
    expect_code(&o, 0);
    let out = stdout(&o);
    assert_eq!(out.lines().next().unwrap(), "t,mu,eps,k,residual_rms");
    let r = &rows(&out)[0];
    assert_eq!(r[0], "", "t is empty for a single profile");
    let (mu, eps): (f64, f64) = (r[1].parse().unwrap(), r[2].parse().unwrap());
    assert!(
        (mu - 0.06).abs() < 1e-8 && (eps - 80.0).abs() < 1e-6,
        "{r:?}"
    );
    assert_eq!(r[3], "1.2", "the fixed gain is reported as given");

    let f = s.write("many.csv", &profile_csv(true));
    let o = run_in(
        &s.0,
        &[
            "fit",
            "curvature",
            f.to_str().unwrap(),
            "--fit-k",
            "--out",
            "fit.csv",
        ],
    );
    expect_code(&o, 0);
    let text = std::fs::read_to_string(s.join("fit.csv")).unwrap();
    let rs = rows(&text);
    assert_eq!(rs.len(), 3);
    for (r, (mu0, eps0)) in rs.iter().zip([(0.06, 80.0), (0.08, 70.0), (0.1, 60.0)]) {
        let (mu, eps, k): (f64, f64, f64) = (
            r[1].parse().unwrap(),
            r[2].parse().unwrap(),
            r[3].parse().unwrap(),
        );
        assert!(
            (mu - mu0).abs() < 1e-7 && (eps / eps0 - 1.0).abs() < 1e-6,
            "{r:?}"
        );
        assert!((k - 1.2).abs() < 1e-6, "{r:?}");
    }
}

fn refused(s: &Scratch, name: &str, text: &str, needles: &[&str]) {
    let f = s.write(name, text);
    let out = format!("{name}.out.csv");
    let o = run_in(
        &s.0,
        &["fit", "curvature", f.to_str().unwrap(), "--out", &out],
    );
    expect_code(&o, 2);
    let e = stderr(&o);
    assert!(e.contains(name), "{name}: message must name the file: {e}");
    for n in needles {
        assert!(e.contains(n), "{name}: message must contain `{n}`: {e}");
    }
    assert!(
        !s.join(&out).exists(),
        "{name}: no output file for refused input"
    );
    assert_no_temp_files(&s.0);
}

#[test]
fn fit_curvature_refuses_bad_input() {
    let s = Scratch::new("fit-bad");
    refused(
        &s,
        "missing-column.csv",
        "s,curv\n0,1\n0.1,2\n",
        &["kappa", "line 1"],
    );
    refused(
        &s,
        "non-numeric.csv",
        "s,kappa\n0,1\n0.05,2\n0.1,abc\n0.15,1\n0.2,0.5\n",
        &["line 4", "kappa", "abc"],
    );
    refused(
        &s,
        "nan.csv",
        "s,kappa\n0,1\n0.05,NaN\n0.1,3\n0.15,1\n0.2,0.5\n",
        &["line 3", "kappa"],
    );
    refused(
        &s,
        "too-few.csv",
        "s,kappa\n0,1\n0.1,2\n",
        &["too few", "line 2"],
    );
    refused(
        &s,
        "unsorted.csv",
        "s,kappa\n0,1\n0.1,2\n0.05,3\n0.15,1\n0.2,0.5\n",
        &["line 4", "field `s`", "increase"],
    );
    refused(&s, "ragged.csv", "s,kappa\n0,1\n0.1\n", &["line 3"]);
    let o = run_in(&s.0, &["fit", "curvature", "does-not-exist.csv"]);
    expect_code(&o, 2);
    let o = run_in(&s.0, &["fit", "curvature", "x.csv", "--k", "-1"]);
    expect_code(&o, 2);
    assert!(stderr(&o).contains("--k"));
}

#[test]
fn fit_points_reconstructs_a_synthetic_arm() {
    let s = Scratch::new("fit-points");
    // Points on the centreline of phi(s; 0.1, 60) with k = 1.2, base angle 0.3, 24 points.
    let (k, mu, eps, th0) = (1.2, 0.1, 60.0, 0.3);
    let mut text = String::from("t,x,y\n");
    for (t, dmu) in [(0.0, 0.0), (0.5, 0.01)] {
        let n = 2000;
        let h = 0.2 / n as f64;
        let (mut x, mut y) = (0.0, 0.0);
        let mut pts = vec![(0.0, 0.0)];
        for i in 0..n {
            let sm = (i as f64 + 0.5) * h;
            let th = th0 + k * ((eps * (sm - mu - dmu)).atan() - (eps * (-mu - dmu)).atan());
            x += h * th.cos();
            y += h * th.sin();
            if (i + 1) % (n / 23) == 0 {
                pts.push((x, y));
            }
        }
        for (px, py) in pts {
            text.push_str(&format!("{t},{px},{py}\n"));
        }
    }
    let f = s.write("points.csv", &text);
    let o = run_in(
        &s.0,
        &["fit", "points", f.to_str().unwrap(), "--out", "rec"],
    );
    expect_code(&o, 0);
    assert_eq!(header(&s.join("rec/fit.csv")), "t,mu,eps,k,residual_rms");
    assert_eq!(header(&s.join("rec/curvature.csv")), "t,s,kappa");
    assert_eq!(header(&s.join("rec/shape.csv")), "t,s,x,y");
    let rs = rows(&std::fs::read_to_string(s.join("rec/fit.csv")).unwrap());
    assert_eq!(rs.len(), 2);
    for (r, m) in rs.iter().zip([mu, mu + 0.01]) {
        let (fm, fe): (f64, f64) = (r[1].parse().unwrap(), r[2].parse().unwrap());
        assert!((fm / m - 1.0).abs() < 0.05, "mu {fm} vs {m}");
        assert!((fe / eps - 1.0).abs() < 0.08, "eps {fe} vs {eps}");
    }
    // Bad input.
    let bad = s.write("bad-points.csv", "t,x\n0,0\n");
    let o = run_in(
        &s.0,
        &["fit", "points", bad.to_str().unwrap(), "--out", "rec2"],
    );
    expect_code(&o, 2);
    assert!(
        stderr(&o).contains("bad-points.csv") && stderr(&o).contains("`y`"),
        "{}",
        stderr(&o)
    );
    assert!(!s.join("rec2").exists());
    let few = s.write("few-points.csv", "t,x,y\n0,0,0\n0,0.01,0\n0,0.02,0.001\n");
    let o = run_in(
        &s.0,
        &["fit", "points", few.to_str().unwrap(), "--out", "rec3"],
    );
    expect_code(&o, 2);
    assert!(stderr(&o).contains("too few"), "{}", stderr(&o));
    let o = run_in(
        &s.0,
        &[
            "fit",
            "points",
            f.to_str().unwrap(),
            "--length",
            "-1",
            "--out",
            "rec4",
        ],
    );
    expect_code(&o, 2);
    assert!(stderr(&o).contains("--length"));
    assert!(!s.join("rec4").exists());
}

#[test]
fn fit_curvature_flags_a_profile_that_is_not_a_bend() {
    let s = Scratch::new("fit-flat");
    // Frame 0 is a bend, frame 1 is flat (kappa = 0): the flat one gets NaN and a warning.
    let mut text = String::from("t,s,kappa\n");
    for i in 0..=50 {
        let x = 0.2 * i as f64 / 50.0;
        text.push_str(&format!("0,{x},{}\n", phi(1.2, 0.1, 50.0, x)));
    }
    for i in 0..=50 {
        let x = 0.2 * i as f64 / 50.0;
        text.push_str(&format!("1,{x},0\n"));
    }
    let f = s.write("flat.csv", &text);
    let o = run_in(&s.0, &["fit", "curvature", f.to_str().unwrap()]);
    expect_code(&o, 0);
    let rs = rows(&stdout(&o));
    assert_eq!(rs.len(), 2);
    assert!(rs[0][1].parse::<f64>().unwrap().is_finite());
    assert_eq!(rs[1][1], "NaN");
    assert!(stderr(&o).contains("t = 1"), "{}", stderr(&o));
    // Only flat profiles: nothing can be fitted, exit 1.
    let flat_only: String = text
        .lines()
        .filter(|l| !l.starts_with("0,"))
        .collect::<Vec<_>>()
        .join("\n");
    let f = s.write("flat-only.csv", &flat_only);
    let o = run_in(
        &s.0,
        &["fit", "curvature", f.to_str().unwrap(), "--out", "x.csv"],
    );
    expect_code(&o, 1);
    assert!(
        !s.join("x.csv").exists(),
        "no output when nothing could be fitted"
    );
}

/// `t,x,y` text of frames `(t, mu)` of the arm phi(s; mu, 60) with k = 1.2, base angle 0.3,
/// 24 points each (midpoint-rule centreline, 2000 steps).
fn arm_frames_csv(frames: &[(f64, f64)]) -> String {
    let (k, eps, th0) = (1.2, 60.0, 0.3);
    let mut text = String::from("t,x,y\n");
    for &(t, mu) in frames {
        let n = 2000;
        let h = 0.2 / n as f64;
        let (mut x, mut y) = (0.0, 0.0);
        text.push_str(&format!("{t},0,0\n"));
        for i in 0..n {
            let sm = (i as f64 + 0.5) * h;
            let th = th0 + k * ((eps * (sm - mu)).atan() - (eps * (-mu)).atan());
            x += h * th.cos();
            y += h * th.sin();
            if (i + 1) % (n / 23) == 0 {
                text.push_str(&format!("{t},{x},{y}\n"));
            }
        }
    }
    text
}

#[test]
fn fit_points_writes_the_reconstruction_figure() {
    let s = Scratch::new("fit-points-fig");
    // Six frames: the figure shows four, evenly chosen (indices 0, 2, 3, 5), and says so.
    let frames: Vec<(f64, f64)> = (0..6)
        .map(|i| (i as f64 / 10.0, 0.08 + 0.01 * i as f64))
        .collect();
    let f = s.write("points.csv", &arm_frames_csv(&frames));
    for method in ["model", "spline"] {
        let o = run_in(
            &s.0,
            &[
                "fit",
                "points",
                f.to_str().unwrap(),
                "--method",
                method,
                "--out",
                method,
            ],
        );
        expect_code(&o, 0);
        let svg = std::fs::read_to_string(s.join(&format!("{method}/reconstruction.svg")))
            .expect("reconstruction.svg written");
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(
            svg.contains(&format!("{method} method")),
            "method in the title"
        );
        assert!(
            svg.contains("4 of 6 reconstructed frames, evenly chosen"),
            "the title says which frames are shown"
        );
        for t in ["0", "0.2", "0.3", "0.5"] {
            assert!(svg.contains(&format!("t = {t} s:")), "frame t = {t} shown");
        }
        for t in ["0.1", "0.4"] {
            assert!(
                !svg.contains(&format!("t = {t} s")),
                "frame t = {t} left out"
            );
        }
        assert!(svg.contains("mu = ") && svg.contains("eps = ") && svg.contains("residual = "));
        assert!(!s.join(&format!("{method}/reconstruction.png")).exists());
    }
    // The legend carries the fitted numbers of fit.csv (frame t = 0: mu in the 4-decimal form).
    let rs = rows(&std::fs::read_to_string(s.join("model/fit.csv")).unwrap());
    let mu0: f64 = rs[0][1].parse().unwrap();
    let svg = std::fs::read_to_string(s.join("model/reconstruction.svg")).unwrap();
    assert!(svg.contains(&format!("mu = {mu0:.4} m")), "mu {mu0}");
    // A single frame: no "evenly chosen".
    let one = s.write("one.csv", &arm_frames_csv(&[(0.0, 0.1)]));
    let o = run_in(
        &s.0,
        &["fit", "points", one.to_str().unwrap(), "--out", "one"],
    );
    expect_code(&o, 0);
    let svg = std::fs::read_to_string(s.join("one/reconstruction.svg")).unwrap();
    assert!(svg.contains("1 frame") && !svg.contains("evenly chosen"));
    // --png: PNG beside the SVG with the cargo feature, a usage error (exit 2, nothing
    // written) without it.
    let o = run_in(
        &s.0,
        &[
            "fit",
            "points",
            one.to_str().unwrap(),
            "--png",
            "--out",
            "png",
        ],
    );
    if cfg!(feature = "png") {
        expect_code(&o, 0);
        assert!(s.join("png/reconstruction.png").exists());
        assert!(s.join("png/reconstruction.svg").exists());
    } else {
        expect_code(&o, 2);
        assert!(stderr(&o).contains("--features png"), "{}", stderr(&o));
        assert!(!s.join("png").exists());
    }
}
