//! `sweep` and `sweep-merge`: exact header, shards K/3 merged equal the unsharded map, the
//! result does not depend on --jobs, overlapping or missing shards are refused.

mod cli_support;
use cli_support::*;

const GRID: [&str; 6] = ["--v0", "0.5:2.0:4", "--beta0", "0:1:3", "--t-end", "0.25"];

fn sweep(s: &Scratch, out: &str, extra: &[&str]) {
    let mut args = vec!["sweep"];
    args.extend_from_slice(&GRID);
    args.extend_from_slice(&["--out", out]);
    args.extend_from_slice(extra);
    let o = run_in(&s.0, &args);
    expect_code(&o, 0);
}

fn phase(s: &Scratch, dir: &str) -> String {
    std::fs::read_to_string(s.join(dir).join("phase.csv")).unwrap()
}

#[test]
fn shards_merge_to_the_unsharded_map() {
    let s = Scratch::new("sweep-shards");
    sweep(&s, "all", &["--jobs", "2"]);
    let all = phase(&s, "all");
    assert_eq!(
        header(&s.join("all/phase.csv")),
        "v0_over_L0,beta0,min_eps,t_reached,stop_reason"
    );
    assert_eq!(all.lines().count(), 1 + 4 * 3);
    assert!(s.join("all/phase.svg").is_file());
    for k in 0..3 {
        sweep(
            &s,
            &format!("s{k}"),
            &["--shard", &format!("{k}/3"), "--jobs", "1"],
        );
        // Shard k holds exactly the cells with index % 3 == k.
        assert_eq!(phase(&s, &format!("s{k}")).lines().count() - 1, 4);
    }
    let o = run_in(&s.0, &["sweep-merge", "s0", "s1", "s2", "--out", "merged"]);
    expect_code(&o, 0);
    assert_eq!(
        phase(&s, "merged"),
        all,
        "merged shards differ from the unsharded map"
    );
    assert!(s.join("merged/phase.svg").is_file());
    // Each row: finite min eps, a known stop reason, min eps <= eps(0) = 100.
    for l in all.lines().skip(1) {
        let c: Vec<&str> = l.split(',').collect();
        let me: f64 = c[2].parse().unwrap();
        assert!(me.is_finite() && me > 0.0 && me <= 100.0, "{l}");
        assert!(
            ["completed", "mass_matrix_singular", "diverged"].contains(&c[4]),
            "{l}"
        );
    }
}

#[test]
fn jobs_do_not_change_results() {
    let s = Scratch::new("sweep-jobs");
    sweep(&s, "j1", &["--jobs", "1"]);
    sweep(&s, "j2", &["--jobs", "2"]);
    assert_eq!(phase(&s, "j1"), phase(&s, "j2"));
}

#[test]
fn merge_refuses_missing_and_overlapping_shards() {
    let s = Scratch::new("sweep-merge-bad");
    for k in 0..3 {
        sweep(&s, &format!("s{k}"), &["--shard", &format!("{k}/3")]);
    }
    let o = run_in(&s.0, &["sweep-merge", "s0", "s2", "--out", "m1"]);
    expect_code(&o, 2);
    assert!(stderr(&o).contains("missing"), "{}", stderr(&o));
    assert!(!s.join("m1/phase.csv").exists());
    let o = run_in(
        &s.0,
        &["sweep-merge", "s0", "s1", "s2", "s1", "--out", "m2"],
    );
    expect_code(&o, 2);
    assert!(stderr(&o).contains("overlapping"), "{}", stderr(&o));
    assert!(!s.join("m2/phase.csv").exists());
    // A shard of another grid is refused.
    let o = run_in(
        &s.0,
        &[
            "sweep",
            "--v0",
            "0.5:2.0:5",
            "--beta0",
            "0:1:3",
            "--t-end",
            "0.25",
            "--shard",
            "0/3",
            "--out",
            "other",
        ],
    );
    expect_code(&o, 0);
    let o = run_in(&s.0, &["sweep-merge", "s0", "s1", "other", "--out", "m3"]);
    expect_code(&o, 2);
    assert!(!s.join("m3/phase.csv").exists());
}

#[test]
fn default_horizon_is_front_at_tip() {
    let s = Scratch::new("sweep-horizon");
    let o = run_in(
        &s.0,
        &[
            "sweep",
            "--v0",
            "4:8:2",
            "--beta0",
            "0.5:0.5:1",
            "--out",
            "h",
        ],
    );
    expect_code(&o, 0);
    for l in phase(&s, "h").lines().skip(1) {
        let c: Vec<&str> = l.split(',').collect();
        let v: f64 = c[0].parse().unwrap();
        let t: f64 = c[3].parse().unwrap();
        if c[4] == "completed" {
            assert!((t - 1.0 / v).abs() < 1e-9, "horizon L0/v0: {l}");
        } else {
            assert!(t <= 1.0 / v + 1e-9, "{l}");
        }
    }
}

// Sends SIGINT with `kill -INT`, as a terminal does on Ctrl-C.
#[cfg(unix)]
#[test]
fn ctrl_c_keeps_every_row_and_exits_130() {
    let s = Scratch::new("sweep-interrupt");
    // The default 420-cell map takes well over a second; interrupt it early.
    let child = bin()
        .args(["sweep", "--jobs", "1", "--out", "int"])
        .current_dir(&s.0)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    std::thread::sleep(std::time::Duration::from_millis(700));
    let st = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(st.success());
    let o = child.wait_with_output().expect("wait");
    expect_code(&o, 130);
    let text = phase(&s, "int");
    assert_eq!(text.lines().count(), 1 + 420, "every cell keeps its row");
    assert!(
        text.contains(",interrupted"),
        "interrupted cells are marked"
    );
    assert_eq!(json(&s.join("int/summary.json"))["interrupted"], true);
    assert_no_temp_files(&s.join("int"));
}
