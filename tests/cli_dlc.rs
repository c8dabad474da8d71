//! `fit points --format dlc` on DeepLabCut files written here: single-animal (one index
//! column), multi-animal (an `individuals` row), labelled data (three index columns, no
//! likelihood), drop-outs and odd headers; known (mu, eps) recovered through a rotated, y-down
//! camera; bad files refused with line and column (exit 2, no output folder).

mod cli_support;
use bendprop::fit::synthetic::labeled_points;
use bendprop::scenario::dlc::DlcWriter;
use cli_support::*;

/// Metres per pixel of the synthetic camera.
const SCALE: f64 = 2.5e-4;
/// Camera rotation [rad] (the reconstruction's free base angle absorbs it).
const ROT: f64 = 0.3;
/// Gain of the ansatz used to render and to fit.
const K: f64 = 1.2;

/// The 10 labelled points of an arm with (mu, eps), in pixels of a rotated camera with the y
/// axis down, base at (320, 610) px; likelihood 0.98.
fn arm_px(mu: f64, eps: f64, seed: u64) -> Vec<[f64; 3]> {
    let pts = labeled_points(mu, eps, K, 0.4, 0.2, 10, 0.0, seed).unwrap();
    let (c, s) = (ROT.cos(), ROT.sin());
    pts.iter()
        .map(|&(x, y)| {
            let (xr, yr) = (c * x - s * y, s * x + c * y);
            [320.0 + xr / SCALE, 610.0 - yr / SCALE, 0.98]
        })
        .collect()
}

/// Body parts p0 (base) ... p9 (tip).
fn parts() -> Vec<String> {
    (0..10).map(|j| format!("p{j}")).collect()
}

/// (mu, eps) of frame i of the single-animal file.
fn truth(i: usize) -> (f64, f64) {
    (0.06 + 0.01 * i as f64, 60.0 - 4.0 * i as f64)
}

/// Six frames: 0 clean, 1 two interior drop-outs, 2 its base dropped, 3 seven points dropped
/// (3 left), 4 the tip dropped, 5 clean.
fn single_file() -> String {
    let mut frames = Vec::new();
    for i in 0..6 {
        let (mu, eps) = truth(i);
        let mut f = arm_px(mu, eps, i as u64);
        match i {
            1 => {
                f[3][2] = 0.3;
                f[6] = [f64::NAN, f64::NAN, 0.0];
            }
            2 => f[0][2] = 0.1,
            3 => (2..9).for_each(|j| f[j][2] = 0.05),
            4 => f[9][2] = 0.59,
            _ => {}
        }
        frames.push(f);
    }
    DlcWriter {
        scorer: "DLC_resnet50_armDec17shuffle1_100000".into(),
        individuals: vec![],
        bodyparts: parts(),
    }
    .csv(&frames)
}

fn fit_rows(path: &std::path::Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn num(s: &str) -> f64 {
    s.parse().unwrap()
}

#[test]
fn single_animal_frames_kept_skipped_and_recovered() {
    let s = Scratch::new("dlc-single");
    let f = s.write("arm.csv", &single_file());
    let scale = SCALE.to_string();
    let o = run_in(
        &s.0,
        &[
            "fit",
            "points",
            f.to_str().unwrap(),
            "--format",
            "dlc",
            "--scale",
            &scale,
            "--k",
            "1.2",
            "--out",
            "o",
        ],
    );
    expect_code(&o, 0);
    let err = stderr(&o);
    assert!(
        err.contains("4 of 6 frames kept") && err.contains("skipped frames 2, 3"),
        "{err}"
    );
    assert_eq!(header(&s.join("o/fit.csv")), "t,mu,eps,k,residual_rms");
    let rows = fit_rows(&s.join("o/fit.csv"));
    let frames: Vec<usize> = rows
        .iter()
        .map(|r| (num(&r[0]) * 30.0).round() as usize)
        .collect();
    assert_eq!(frames, [0, 1, 4, 5]);
    for r in &rows {
        let i = (num(&r[0]) * 30.0).round() as usize;
        assert_eq!(
            num(&r[0]).to_bits(),
            (i as f64 / 30.0).to_bits(),
            "t = frame / fps"
        );
        let (mu, eps) = truth(i);
        // Noise-free points: only the optimiser's tolerance separates fit and truth.
        assert!((num(&r[1]) - mu).abs() < 1e-6, "frame {i}: {r:?}");
        assert!((num(&r[2]) - eps).abs() < 1e-4 * eps, "frame {i}: {r:?}");
        assert!(num(&r[4]) < 1e-6, "residual of frame {i}: {r:?}");
    }
    for f in ["curvature.csv", "shape.csv"] {
        assert!(s.join("o").join(f).is_file(), "{f}");
    }

    // Two calibration points 400 px apart for 0.1 m give the same scale and the same file.
    let o = run_in(
        &s.0,
        &[
            "fit",
            "points",
            f.to_str().unwrap(),
            "--format",
            "dlc",
            "--calibrate",
            "10,20,10,420,0.1",
            "--k",
            "1.2",
            "--out",
            "c",
        ],
    );
    expect_code(&o, 0);
    assert_eq!(
        std::fs::read(s.join("o/fit.csv")).unwrap(),
        std::fs::read(s.join("c/fit.csv")).unwrap()
    );

    // A lower threshold keeps frame 4's tip (0.59) and frame 3 still has too few points at
    // 0.5; --fps sets the time base; --min-points 10 keeps only the complete frames.
    let o = run_in(
        &s.0,
        &[
            "fit",
            "points",
            f.to_str().unwrap(),
            "--format",
            "dlc",
            "--scale",
            &scale,
            "--k",
            "1.2",
            "--fps",
            "10",
            "--min-points",
            "10",
            "--likelihood",
            "0.5",
            "--out",
            "m",
        ],
    );
    expect_code(&o, 0);
    let t: Vec<f64> = fit_rows(&s.join("m/fit.csv"))
        .into_iter()
        .map(|r| num(&r[0]))
        .collect();
    assert_eq!(t, [0.0, 0.4, 0.5]);
}

#[test]
fn multi_animal_individual_column_and_choice() {
    let s = Scratch::new("dlc-multi");
    let (a, b) = ((0.08, 50.0), (0.12, 30.0));
    let frames: Vec<Vec<[f64; 3]>> = (0..3)
        .map(|i| {
            let mut f = arm_px(a.0, a.1, i);
            f.extend(arm_px(b.0, b.1, 10 + i));
            f
        })
        .collect();
    let text = DlcWriter {
        scorer: "DLC_dlcrnetms5_armsDec17shuffle1_200000".into(),
        individuals: vec!["arm1".into(), "arm2".into()],
        bodyparts: parts(),
    }
    .csv(&frames);
    let f = s.write("arms.csv", &text);
    let scale = SCALE.to_string();
    for (who, want) in [(None, ("arm1", a)), (Some("arm2"), ("arm2", b))] {
        let mut args = vec![
            "fit",
            "points",
            f.to_str().unwrap(),
            "--format",
            "dlc",
            "--scale",
            &scale,
            "--k",
            "1.2",
            "--out",
            want.0,
        ];
        if let Some(w) = who {
            args.extend(["--individual", w]);
        }
        let o = run_in(&s.0, &args);
        expect_code(&o, 0);
        let fit = s.join(want.0).join("fit.csv");
        assert_eq!(header(&fit), "t,mu,eps,k,residual_rms,individual");
        let rows = fit_rows(&fit);
        assert_eq!(rows.len(), 3);
        for r in rows {
            assert_eq!(r[5], want.0);
            assert!((num(&r[1]) - want.1 .0).abs() < 1e-6, "{r:?}");
            assert!((num(&r[2]) - want.1 .1).abs() < 1e-4 * want.1 .1, "{r:?}");
        }
    }
    let o = run_in(
        &s.0,
        &[
            "fit",
            "points",
            f.to_str().unwrap(),
            "--format",
            "dlc",
            "--scale",
            &scale,
            "--individual",
            "arm3",
            "--out",
            "x",
        ],
    );
    expect_code(&o, 2);
    assert!(stderr(&o).contains("arm1, arm2"), "{}", stderr(&o));
    assert!(!s.join("x").exists());
}

#[test]
fn labelled_data_three_index_columns_bodyparts_and_y_up() {
    let s = Scratch::new("dlc-labelled");
    // Manual labels in a y-up frame, three index columns, no likelihood, the tip first in the
    // file: --bodyparts puts it last. An index-names row under `coords` (pandas with a named
    // index) and CRLF endings.
    let (mu, eps) = (0.1, 45.0);
    let pts = labeled_points(mu, eps, K, -0.2, 0.2, 8, 0.0, 5).unwrap();
    let order = [7usize, 0, 1, 2, 3, 4, 5, 6];
    let names: Vec<String> = order.iter().map(|j| format!("b{j}")).collect();
    let mut t = String::from("scorer,,");
    for _ in &order {
        t.push_str(",annotator,annotator");
    }
    t.push_str("\r\nbodyparts,,");
    for n in &names {
        t.push_str(&format!(",{n},{n}"));
    }
    t.push_str("\r\ncoords,,");
    for _ in &order {
        t.push_str(",x,y");
    }
    t.push_str("\r\n,,");
    for _ in &order {
        t.push_str(",,");
    }
    for img in 0..2 {
        t.push_str(&format!(
            "\r\nlabeled-data,\"arm, video 1\",img{img:03}.png"
        ));
        for &j in &order {
            let (x, y) = pts[j];
            t.push_str(&format!(",{},{}", x / SCALE + 100.0, y / SCALE + 50.0));
        }
    }
    t.push_str("\r\n");
    let f = s.write("CollectedData_annotator.csv", &t);
    let bp: Vec<String> = (0..8).map(|j| format!("b{j}")).collect();
    let bp = bp.join(",");
    let scale = SCALE.to_string();
    let o = run_in(
        &s.0,
        &[
            "fit",
            "points",
            f.to_str().unwrap(),
            "--format",
            "dlc",
            "--bodyparts",
            &bp,
            "--scale",
            &scale,
            "--y-up",
            "--k",
            "1.2",
            "--out",
            "o",
        ],
    );
    expect_code(&o, 0);
    assert!(
        stderr(&o).contains("every labelled point kept"),
        "{}",
        stderr(&o)
    );
    let rows = fit_rows(&s.join("o/fit.csv"));
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert!((num(&r[1]) - mu).abs() < 1e-6, "{r:?}");
        assert!((num(&r[2]) - eps).abs() < 1e-4 * eps, "{r:?}");
    }
    // In file order the tip comes first: the base is b7, a different arm.
    let o = run_in(
        &s.0,
        &[
            "fit",
            "points",
            f.to_str().unwrap(),
            "--format",
            "dlc",
            "--scale",
            &scale,
            "--y-up",
            "--k",
            "1.2",
            "--out",
            "file-order",
        ],
    );
    expect_code(&o, 0);
    let r = &fit_rows(&s.join("file-order/fit.csv"))[0];
    assert!(
        (num(&r[1]) - mu).abs() > 1e-3 || num(&r[4]) > 1e-4,
        "a different point order describes a different arm: {r:?}"
    );
}

/// Runs `fit points FILE --format dlc --scale 1e-3 [extra]` and expects exit 2, a message
/// holding every needle, and no output folder.
fn refused(name: &str, text: &str, extra: &[&str], needles: &[&str]) {
    let s = Scratch::new(&format!("dlc-bad-{name}"));
    let f = s.write("bad.csv", text);
    let mut args = vec![
        "fit",
        "points",
        f.to_str().unwrap(),
        "--format",
        "dlc",
        "--scale",
        "1e-3",
        "--out",
        "o",
    ];
    args.extend(extra);
    let o = run_in(&s.0, &args);
    expect_code(&o, 2);
    let e = stderr(&o);
    for n in needles {
        assert!(e.contains(n), "`{n}` missing in: {e}");
    }
    assert!(!s.join("o").exists(), "no output folder after a refusal");
}

const GOOD: &str = "scorer,S,S,S,S,S,S,S,S,S,S,S,S\n\
    bodyparts,base,base,base,a,a,a,b,b,b,tip,tip,tip\n\
    coords,x,y,likelihood,x,y,likelihood,x,y,likelihood,x,y,likelihood\n\
    0,100,200,0.99,150,190,0.9,200,170,0.95,240,130,0.97\n\
    1,100,200,0.99,150,190,0.8,200,170,0.95,240,130,0.97\n";

#[test]
fn bad_files_are_refused_with_line_and_column() {
    refused(
        "long",
        "t,x,y\n0,0,0\n",
        &[],
        &["bad.csv", "line 1", "scorer", "--format long"],
    );
    refused(
        "rows",
        &GOOD.replace("bodyparts,", "bodypart,"),
        &[],
        &["line 2", "column 1 (A)", "bodyparts"],
    );
    refused(
        "twice",
        &GOOD.replace("tip,tip,tip", "a,a,a"),
        &[],
        &["line 2", "named twice", "column 11 (K"],
    );
    refused(
        "no-likelihood",
        "scorer,S,S,S,S,S,S,S,S,S,S,S\nbodyparts,a,a,a,b,b,c,c,c,d,d,d\n\
         coords,x,y,likelihood,x,y,x,y,likelihood,x,y,likelihood\n0,1,1,1,2,2,3,3,1,4,4,1\n",
        &[],
        &["line 3", "column 5 (E)", "`b` has no `likelihood`"],
    );
    refused(
        "cell",
        &GOOD.replace("1,100,200,0.99,150", "1,100,200,0.99,1x0"),
        &[],
        &["line 5", "column 5 (E: a/x)", "`1x0`"],
    );
    refused(
        "width",
        &GOOD.replace("0.97\n1,", "0.97,5\n1,"),
        &[],
        &["line 4", "found 14"],
    );
    refused(
        "none-left",
        GOOD,
        &["--likelihood", "0.999"],
        &["no frame left", "`base`", "likelihood"],
    );
    refused(
        "too-few-parts",
        GOOD,
        &["--min-points", "5"],
        &["--min-points"],
    );
    refused("part", GOOD, &["--bodyparts", "base,a,b,nose"], &["nose"]);
    refused(
        "single",
        GOOD,
        &["--individual", "arm1"],
        &["--individual", "single-animal"],
    );
    refused(
        "threshold",
        GOOD,
        &["--likelihood", "1.5"],
        &["--likelihood"],
    );
    refused("fps", GOOD, &["--fps", "0"], &["--fps"]);
}

#[test]
fn flags_need_the_dlc_format_and_a_scale() {
    let s = Scratch::new("dlc-flags");
    let f = s.write("arm.csv", GOOD);
    let o = run_in(
        &s.0,
        &["fit", "points", f.to_str().unwrap(), "--format", "dlc"],
    );
    expect_code(&o, 2);
    assert!(stderr(&o).contains("--scale"), "{}", stderr(&o));
    let long = s.write("long.csv", "t,x,y\n0,0,0\n0,1,0\n0,2,0\n0,3,0\n");
    let o = run_in(
        &s.0,
        &["fit", "points", long.to_str().unwrap(), "--scale", "1e-3"],
    );
    expect_code(&o, 2);
    assert!(stderr(&o).contains("--format dlc"), "{}", stderr(&o));
    let o = run_in(
        &s.0,
        &[
            "fit",
            "points",
            f.to_str().unwrap(),
            "--format",
            "dlc",
            "--calibrate",
            "1,2,3",
        ],
    );
    expect_code(&o, 2);
    assert!(stderr(&o).contains("--calibrate"), "{}", stderr(&o));
    let o = run_in(
        &s.0,
        &[
            "fit",
            "points",
            f.to_str().unwrap(),
            "--format",
            "dlc",
            "--scale",
            "1e-3",
            "--calibrate",
            "0,0,1,1,0.1",
        ],
    );
    expect_code(&o, 2);
}
