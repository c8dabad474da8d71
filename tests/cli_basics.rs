//! `--help` on every subcommand, usage errors, `scenario list|show`.

mod cli_support;
use cli_support::*;

#[test]
fn help_on_every_subcommand() {
    let s = Scratch::new("help");
    let cmds: &[&[&str]] = &[
        &[],
        &["demo"],
        &["simulate"],
        &["compare"],
        &["sweep"],
        &["sweep-merge"],
        &["fit"],
        &["fit", "curvature"],
        &["fit", "points"],
        &["scenario"],
        &["scenario", "list"],
        &["scenario", "show"],
        &["work-precision"],
    ];
    for c in cmds {
        let mut args: Vec<&str> = c.to_vec();
        args.push("--help");
        let o = run_in(&s.0, &args);
        expect_code(&o, 0);
        assert!(stdout(&o).contains("Usage"), "{args:?}: {}", stdout(&o));
    }
}

#[test]
fn usage_errors_exit_2() {
    let s = Scratch::new("usage");
    for args in [
        vec!["simulate", "--model", "rom"],
        vec![
            "simulate",
            "--model",
            "rom",
            "--scenario",
            "unfolding",
            "--config",
            "x.toml",
        ],
        vec![
            "simulate",
            "--model",
            "rom",
            "--scenario",
            "no-such-scenario",
        ],
        vec!["simulate", "--model", "banana", "--scenario", "unfolding"],
        vec![
            "simulate",
            "--model",
            "rom",
            "--scenario",
            "unfolding",
            "--t-end",
            "-1",
        ],
        vec!["sweep", "--v0", "1:2"],
        vec!["sweep", "--beta0", "0:1:x"],
        vec!["sweep", "--shard", "3/3"],
        vec!["scenario", "show", "nope"],
        vec!["fit", "points", "x.csv", "--length", "-0.2"],
    ] {
        let o = run_in(&s.0, &args);
        expect_code(&o, 2);
        assert!(!stderr(&o).is_empty(), "{args:?}: no message");
    }
    // Nothing was written by refused commands.
    assert!(entries(&s.0).is_empty(), "{:?}", entries(&s.0));
}

#[test]
fn unknown_scenario_names_the_flag() {
    let s = Scratch::new("unknown-scenario");
    let o = run_in(&s.0, &["simulate", "--model", "rom", "--scenario", "nope"]);
    expect_code(&o, 2);
    let e = stderr(&o);
    assert!(
        e.contains("--scenario") && e.contains("nope") && e.contains("bend-propagation"),
        "{e}"
    );
}

#[test]
fn scenario_list_names_all_builtins() {
    let s = Scratch::new("list");
    let o = run_in(&s.0, &["scenario", "list"]);
    expect_code(&o, 0);
    let out = stdout(&o);
    for n in [
        "unfolding",
        "bend-propagation",
        "experiment-case-1",
        "experiment-case-2",
    ] {
        assert!(out.contains(n), "{out}");
    }
}

#[test]
fn scenario_show_prints_every_table() {
    let s = Scratch::new("show");
    for n in [
        "unfolding",
        "bend-propagation",
        "experiment-case-1",
        "experiment-case-2",
    ] {
        let o = run_in(&s.0, &["scenario", "show", n]);
        expect_code(&o, 0);
        let t = stdout(&o);
        for table in [
            "[rod]",
            "[drag]",
            "[damping]",
            "[muscle]",
            "[numerics]",
            "[initial]",
        ] {
            assert!(t.contains(table), "{n}: {table} missing");
        }
        assert!(t.contains("preset = \"table-i-literal\""), "{n}");
        assert!(t.contains("snapshot_times"), "{n}");
        assert_eq!(t.contains("\n[activation]\n"), n != "unfolding", "{n}");
    }
}

#[test]
fn png_needs_the_cargo_feature() {
    let s = Scratch::new("png");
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
            "--png",
            "--out",
            "p",
        ],
    );
    if cfg!(feature = "png") {
        expect_code(&o, 0);
        for f in ["shape.png", "curvature.png", "states.png"] {
            assert!(s.join("p").join(f).is_file(), "{f}");
        }
    } else {
        expect_code(&o, 2);
        assert!(stderr(&o).contains("--features png"), "{}", stderr(&o));
        assert!(!s.join("p").exists());
    }
}
