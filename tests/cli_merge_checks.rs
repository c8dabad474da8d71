//! sweep-merge refuses shards it must refuse (issue 13): shards of scenarios that differ in
//! any parameter (named in the message), unknown stop reasons, min_eps that no run can give,
//! t_reached outside [0, horizon].

mod cli_support;

use cli_support::*;

fn shard(s: &Scratch, k: usize, config: Option<&str>) {
    let shard = format!("{k}/2");
    let out = format!("shard{k}");
    let mut args = vec![
        "sweep",
        "--v0",
        "0.5:1.0:2",
        "--beta0",
        "0.5:0.5:1",
        "--shard",
        &shard,
        "--out",
        &out,
    ];
    if let Some(c) = config {
        args.extend(["--config", c]);
    }
    expect_code(&run_in(&s.0, &args), 0);
}

#[test]
fn shards_of_different_scenarios_are_refused_naming_the_field() {
    let s = Scratch::new("merge-scenario");
    let text = stdout(&run_in(&s.0, &["scenario", "show", "bend-propagation"]));
    s.write("a.toml", &text);
    s.write("b.toml", &text.replace("rtol = 1e-8", "rtol = 1e-7"));
    shard(&s, 0, Some("a.toml"));
    shard(&s, 1, Some("b.toml"));
    let o = run_in(&s.0, &["sweep-merge", "shard0", "shard1", "--out", "m"]);
    expect_code(&o, 2);
    let e = stderr(&o);
    assert!(
        e.contains("numerics.rtol") && e.contains("1e-8") && e.contains("1e-7"),
        "{e}"
    );
    assert!(!e.contains("{\""), "no JSON dump: {e}");
    assert!(!s.join("m").exists());
}

#[test]
fn tampered_cells_are_refused_with_line_and_field() {
    let s = Scratch::new("merge-cells");
    shard(&s, 0, None);
    shard(&s, 1, None);
    let p = s.join("shard1/phase.csv");
    let good = std::fs::read_to_string(&p).unwrap();
    let row = good.lines().nth(1).unwrap().to_string();
    let f: Vec<&str> = row.split(',').collect();
    for (tampered, field) in [
        (
            format!("{},{},{},{},finished", f[0], f[1], f[2], f[3]),
            "stop_reason",
        ),
        (
            format!("{},{},-inf,{},{}", f[0], f[1], f[3], f[4]),
            "min_eps",
        ),
        (
            format!("{},{},-3.0,{},{}", f[0], f[1], f[3], f[4]),
            "min_eps",
        ),
        (
            format!("{},{},{},99.0,{}", f[0], f[1], f[2], f[4]),
            "t_reached",
        ),
        (
            format!("{},{},{},-1.0,{}", f[0], f[1], f[2], f[4]),
            "t_reached",
        ),
    ] {
        std::fs::write(&p, good.replace(&row, &tampered)).unwrap();
        let o = run_in(&s.0, &["sweep-merge", "shard0", "shard1", "--out", "m"]);
        expect_code(&o, 2);
        let e = stderr(&o);
        assert!(e.contains("line 2") && e.contains(field), "{tampered}: {e}");
    }
    std::fs::write(&p, good).unwrap();
    expect_code(
        &run_in(&s.0, &["sweep-merge", "shard0", "shard1", "--out", "m"]),
        0,
    );
    assert!(s.join("m/scenario.toml").exists());
}

/// A shard whose summary.json records a grid of 2^32 points (both shards agreeing) is refused
/// naming the file and the field, exit 2, no output folder. Before the fix `sweep-merge`
/// allocated the grid's 2^32 values and aborted (exit 134; found by the `shard` fuzz target).
#[test]
fn shard_grids_beyond_the_cell_limit_are_refused() {
    let s = Scratch::new("merge-grid");
    shard(&s, 0, None);
    shard(&s, 1, None);
    for k in 0..2 {
        let p = s.join(&format!("shard{k}/summary.json"));
        let text = std::fs::read_to_string(&p).unwrap();
        let at = text
            .find("\"beta0\"")
            .expect("a beta0 grid in summary.json");
        let n_at = at + text[at..].find("\"n\"").expect("its n");
        let colon = n_at + text[n_at..].find(':').unwrap() + 1;
        let end = colon + text[colon..].find([',', '}', '\n']).unwrap();
        assert_eq!(text[colon..end].trim(), "1", "the beta0 grid has one point");
        let bad = format!("{} 4294967296{}", &text[..colon], &text[end..]);
        std::fs::write(&p, bad).unwrap();
    }
    let o = run_in(&s.0, &["sweep-merge", "shard0", "shard1", "--out", "m"]);
    expect_code(&o, 2);
    let e = stderr(&o);
    assert!(
        e.contains("summary.json") && e.contains("beta0") && e.contains("1000000"),
        "{e}"
    );
    assert!(!s.join("m").exists());
}
