//! Files and signals (issue 13): SIGTERM is handled like Ctrl-C (exit 143, what was computed is
//! written, `interrupted`); run folders are staged and appear complete or not at all; an
//! unusable `--out` is refused before any computation; a scenario name cannot move the
//! default folder out of `out/`; `sweep-merge` refuses to overwrite one of its shards.

mod cli_support;

use cli_support::*;
use std::process::Stdio;
use std::time::{Duration, Instant};

/// A 5 s full-rod run (about 2 s of wall time), stopped by `signal` after 0.6 s.
#[cfg(unix)]
fn stopped_run(s: &Scratch, signal: &str) -> (Option<i32>, String) {
    let child = bin()
        .args([
            "simulate",
            "--model",
            "full",
            "--scenario",
            "experiment-case-1",
            "--out",
            "run",
        ])
        .current_dir(&s.0)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    std::thread::sleep(Duration::from_millis(600));
    let st = std::process::Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(st.success());
    let out = child.wait_with_output().expect("wait");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[cfg(unix)]
#[test]
fn sigterm_writes_what_was_computed_and_exits_143() {
    let s = Scratch::new("sigterm");
    let (code, err) = stopped_run(&s, "-TERM");
    assert_eq!(code, Some(143), "{err}");
    let dir = s.join("run");
    let j = json(&dir.join("summary.json"));
    assert_eq!(j["stop_reason"], "interrupted", "{err}");
    let t = j["t_reached"].as_f64().unwrap();
    assert!(t > 0.0 && t < 5.0, "{t}");
    // The folder is one run's complete output, with no staging left beside it.
    for f in [
        "states.csv",
        "curvature.csv",
        "shape.csv",
        "scenario.toml",
        "summary.json",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    assert_eq!(header(&dir.join("states.csv")), STATES);
    assert_eq!(entries(&s.0), vec!["run".to_string()]);
    assert_no_temp_files(&s.0);
}

#[cfg(unix)]
#[test]
fn sigint_exits_130() {
    let s = Scratch::new("sigint");
    let (code, err) = stopped_run(&s, "-INT");
    assert_eq!(code, Some(130), "{err}");
    assert_eq!(
        json(&s.join("run/summary.json"))["stop_reason"],
        "interrupted"
    );
}

/// A kill -9 during a run leaves the earlier folder untouched (the new one is staged beside
/// it, hidden) and the next run cleans the stale staging up.
#[cfg(unix)]
#[test]
fn sigkill_leaves_the_earlier_folder_and_the_next_run_cleans_up() {
    let s = Scratch::new("sigkill");
    let o = run_in(
        &s.0,
        &[
            "simulate",
            "--model",
            "rom",
            "--scenario",
            "unfolding",
            "--out",
            "run",
            "--t-end",
            "0.2",
        ],
    );
    expect_code(&o, 0);
    let before = std::fs::read_to_string(s.join("run/states.csv")).unwrap();
    let (code, _) = stopped_run(&s, "-KILL");
    assert_eq!(code, None, "killed by the signal");
    // The earlier output is intact and complete.
    assert_eq!(
        std::fs::read_to_string(s.join("run/states.csv")).unwrap(),
        before
    );
    assert_eq!(json(&s.join("run/summary.json"))["model"], "rom");
    let o = run_in(
        &s.0,
        &[
            "simulate",
            "--model",
            "rom",
            "--scenario",
            "unfolding",
            "--out",
            "run",
            "--t-end",
            "0.1",
        ],
    );
    expect_code(&o, 0);
    assert_eq!(entries(&s.0), vec!["run".to_string()]);
    assert_no_temp_files(&s.0);
}

#[test]
fn an_unusable_out_is_refused_before_computing() {
    let s = Scratch::new("badout");
    let file = s.write("afile", "x");
    for out in [file.to_str().unwrap(), "/proc/bendprop-cannot-write-here/x"] {
        let t0 = Instant::now();
        let o = run_in(
            &s.0,
            &[
                "simulate",
                "--model",
                "full",
                "--scenario",
                "unfolding",
                "--out",
                out,
            ],
        );
        expect_code(&o, 2);
        assert!(stderr(&o).contains("--out"), "{}", stderr(&o));
        // The 5 s full run (2 s of wall time) was not started.
        assert!(
            t0.elapsed() < Duration::from_millis(1500),
            "{:?}",
            t0.elapsed()
        );
    }
    // A folder holding files bendprop did not write is not replaced.
    std::fs::create_dir_all(s.join("mine")).unwrap();
    s.write("mine/thesis.tex", "x");
    let o = run_in(
        &s.0,
        &[
            "simulate",
            "--model",
            "rom",
            "--scenario",
            "unfolding",
            "--out",
            "mine",
        ],
    );
    expect_code(&o, 2);
    assert!(stderr(&o).contains("thesis.tex"), "{}", stderr(&o));
    assert!(s.join("mine/thesis.tex").exists());
}

#[test]
fn a_scenario_name_cannot_leave_out() {
    let s = Scratch::new("name");
    let text = std::fs::read_to_string(s.write(
        "x.toml",
        &String::from_utf8(run_in(&s.0, &["scenario", "show", "unfolding"]).stdout).unwrap(),
    ))
    .unwrap()
    .replace("name = \"unfolding\"", "name = \"../../x\"")
    .replace("t_end = 5.0", "t_end = 0.05")
    .replace("snapshot_times = [0.0, 0.25", "snapshot_times = [0.0");
    let text = text
        .lines()
        .map(|l| {
            if l.starts_with("snapshot_times") {
                "snapshot_times = [0.0, 0.05]".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    s.write("x.toml", &text);
    let o = run_in(&s.0, &["simulate", "--model", "rom", "--config", "x.toml"]);
    expect_code(&o, 0);
    let out = entries(&s.join("out"));
    assert_eq!(out.len(), 1, "{out:?}");
    assert!(
        out[0].starts_with("rom-") && !out[0].contains('/'),
        "{out:?}"
    );
    assert!(s.join("out").join(&out[0]).join("states.csv").exists());
}

#[test]
fn sweep_merge_refuses_to_overwrite_a_shard() {
    let s = Scratch::new("mergeout");
    for k in 0..2 {
        let o = run_in(
            &s.0,
            &[
                "sweep",
                "--v0",
                "0.5:1.0:2",
                "--beta0",
                "0.5:0.5:1",
                "--shard",
                &format!("{k}/2"),
                "--out",
                &format!("shard{k}"),
            ],
        );
        expect_code(&o, 0);
    }
    let before = std::fs::read_to_string(s.join("shard0/phase.csv")).unwrap();
    let o = run_in(
        &s.0,
        &["sweep-merge", "shard0", "shard1", "--out", "shard0"],
    );
    expect_code(&o, 2);
    assert!(stderr(&o).contains("shard"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(s.join("shard0/phase.csv")).unwrap(),
        before
    );
    let o = run_in(
        &s.0,
        &["sweep-merge", "shard0", "shard1", "--out", "merged"],
    );
    expect_code(&o, 0);
    assert_no_temp_files(&s.0);
}
