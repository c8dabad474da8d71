//! `bendprop animate` on short runs: one GIF frame per shape snapshot at the playback rate,
//! the SVG beside it with one frame group per snapshot, the compare pair's default output in
//! the parent folder, bad folders and flags refused (exit 2).

mod cli_support;
use bendprop::scenario::animate::gif_info;
use cli_support::*;
use std::path::Path;

/// Distinct snapshot times of a run folder's shape.csv.
fn snapshot_count(dir: &Path) -> usize {
    let text = std::fs::read_to_string(dir.join("shape.csv")).unwrap();
    let mut t: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    t.dedup();
    t.len()
}

#[test]
fn one_run_gif_and_svg() {
    let s = Scratch::new("animate-one");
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
            "r",
        ],
    );
    expect_code(&o, 0);
    let n = snapshot_count(&s.join("r"));
    assert_eq!(n, 5, "snapshots every 0.05 s up to 0.2 s");
    let o = run_in(&s.0, &["animate", "r", "--svg"]);
    expect_code(&o, 0);
    let g = gif_info(&std::fs::read(s.join("r/arm.gif")).unwrap()).unwrap();
    assert_eq!(g.frames, n);
    assert!(g.delays.iter().all(|&d| d == 5), "20 fps: {:?}", g.delays);
    let svg = std::fs::read_to_string(s.join("r/arm.svg")).unwrap();
    assert_eq!(svg.matches("<g class=\"frame\"").count(), n);
    assert!(svg.contains("repeatCount=\"indefinite\""));

    let o = run_in(&s.0, &["animate", "r", "--fps", "4", "--out", "slow.gif"]);
    expect_code(&o, 0);
    let g = gif_info(&std::fs::read(s.join("slow.gif")).unwrap()).unwrap();
    assert!(g.delays.iter().all(|&d| d == 25), "{:?}", g.delays);
    assert!(!s.join("slow.svg").exists());
}

#[test]
fn compare_pair_overlaid_in_the_parent_folder() {
    let s = Scratch::new("animate-pair");
    let o = run_in(
        &s.0,
        &[
            "compare",
            "--scenario",
            "bend-propagation",
            "--t-end",
            "0.1",
            "--out",
            "c",
        ],
    );
    expect_code(&o, 0);
    let o = run_in(&s.0, &["animate", "c/rom", "c/full"]);
    expect_code(&o, 0);
    let g = gif_info(&std::fs::read(s.join("c/arm.gif")).unwrap()).unwrap();
    assert_eq!(g.frames, snapshot_count(&s.join("c/full")));
}

#[test]
fn bad_folders_and_flags_are_refused() {
    let s = Scratch::new("animate-bad");
    std::fs::create_dir_all(s.join("empty")).unwrap();
    for (args, needle) in [
        (vec!["animate", "nope"], "no such folder"),
        (vec!["animate", "empty"], "no shape.csv"),
        (vec!["animate", "empty", "--fps", "0"], "--fps"),
        (vec!["animate", "empty", "--fps", "80"], "--fps"),
        (vec!["animate", "a", "b", "c"], ""),
    ] {
        let o = run_in(&s.0, &args);
        expect_code(&o, 2);
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
    assert!(!s.join("empty/arm.gif").exists());
}
