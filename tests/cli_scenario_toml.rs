//! The TOML that `scenario show` prints reproduces `--scenario NAME` bit for bit; bad TOML is
//! refused with file, line and field (exit 2).

mod cli_support;
use cli_support::*;

fn show(s: &Scratch, name: &str) -> String {
    let o = run_in(&s.0, &["scenario", "show", name]);
    expect_code(&o, 0);
    stdout(&o)
}

#[test]
fn shown_toml_reproduces_builtin_runs_bit_for_bit() {
    let s = Scratch::new("toml-repro");
    for (name, model, t_end) in [
        ("bend-propagation", "rom", "0.3"),
        ("unfolding", "rom", "0.3"),
        ("experiment-case-1", "rom", "0.2"),
        ("experiment-case-2", "rom", "0.2"),
        ("bend-propagation", "full", "0.02"),
        ("unfolding", "full", "0.02"),
        ("experiment-case-1", "full", "0.02"),
        ("experiment-case-2", "full", "0.02"),
    ] {
        let toml = s.write(&format!("{name}.toml"), &show(&s, name));
        let a = format!("a-{name}-{model}");
        let b = format!("b-{name}-{model}");
        let o = run_in(
            &s.0,
            &[
                "simulate",
                "--model",
                model,
                "--scenario",
                name,
                "--t-end",
                t_end,
                "--out",
                &a,
            ],
        );
        expect_code(&o, 0);
        let o = run_in(
            &s.0,
            &[
                "simulate",
                "--model",
                model,
                "--config",
                toml.to_str().unwrap(),
                "--t-end",
                t_end,
                "--out",
                &b,
            ],
        );
        expect_code(&o, 0);
        for f in ["states.csv", "curvature.csv", "shape.csv"] {
            let x = std::fs::read(s.join(&a).join(f)).unwrap();
            let y = std::fs::read(s.join(&b).join(f)).unwrap();
            assert!(
                x == y,
                "{name} {model}: {f} differs between --scenario and --config"
            );
        }
        let ja = json(&s.join(&a).join("summary.json"));
        let jb = json(&s.join(&b).join("summary.json"));
        for k in [
            "scenario",
            "t_reached",
            "stop_reason",
            "steps",
            "max_peak_kappa",
        ] {
            assert_eq!(ja[k], jb[k], "{name} {model}: summary {k}");
        }
    }
}

fn refused(s: &Scratch, toml_text: &str, file: &str, needles: &[&str]) {
    let p = s.write(file, toml_text);
    let out = format!("out-{file}");
    let o = run_in(
        &s.0,
        &[
            "simulate",
            "--model",
            "rom",
            "--config",
            p.to_str().unwrap(),
            "--out",
            &out,
        ],
    );
    expect_code(&o, 2);
    let e = stderr(&o);
    assert!(e.contains(file), "message must name the file: {e}");
    for n in needles {
        assert!(e.contains(n), "message must contain `{n}`: {e}");
    }
    assert!(
        !s.join(&out).exists(),
        "no output may be written for refused input"
    );
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.starts_with(needle))
        .expect("needle")
        + 1
}

#[test]
fn bad_toml_is_refused_with_file_line_and_field() {
    let s = Scratch::new("toml-bad");
    let base = show(&s, "bend-propagation");

    let t = base.replace("zeta2 = 15.0", "zeta3 = 15.0");
    let l = line_of(&t, "zeta3");
    refused(&s, &t, "unknown-key.toml", &["zeta3", &format!("line {l}")]);

    let t = base.replace("length = 0.2", "length = -0.2");
    let l = line_of(&t, "length = -0.2");
    refused(
        &s,
        &t,
        "negative-length.toml",
        &["rod.length", &format!("line {l}")],
    );

    let t = base.replace("eps0 = 100.0", "eps0 = 0.0");
    let l = line_of(&t, "eps0");
    refused(
        &s,
        &t,
        "eps-zero.toml",
        &["initial.eps0", &format!("line {l}")],
    );

    let t = base.replace("density = 1042.0", "density = \"heavy\"");
    let l = line_of(&t, "density");
    refused(
        &s,
        &t,
        "non-numeric.toml",
        &["density", &format!("line {l}")],
    );

    let t = base.replace("preset = \"table-i-literal\"", "preset = \"table-ii\"");
    let l = line_of(&t, "preset");
    refused(&s, &t, "bad-preset.toml", &["preset", &format!("line {l}")]);

    let t = base.replace(
        "preset = \"table-i-literal\"",
        "preset = \"table-i-literal\"\nrotational = 0.0",
    );
    refused(
        &s,
        &t,
        "preset-and-coefficients.toml",
        &["damping.rotational", "custom"],
    );

    let t = base.replace("t_end = 1.25", "t_end = nan");
    refused(&s, &t, "nan.toml", &["t_end"]);

    let t: String = base
        .lines()
        .filter(|l| !l.starts_with("zeta1"))
        .map(|l| format!("{l}\n"))
        .collect();
    let l = line_of(&t, "[muscle]");
    refused(
        &s,
        &t,
        "missing-key.toml",
        &["zeta1", "missing", &format!("line {l}")],
    );

    let t = base.replace("[numerics]\n", "[numerics]\nbogus = 1\n");
    let l = line_of(&t, "bogus");
    refused(
        &s,
        &t,
        "unknown-numerics.toml",
        &["bogus", &format!("line {l}")],
    );
}

#[test]
fn edited_damping_preset_runs() {
    let s = Scratch::new("toml-preset");
    let base = show(&s, "bend-propagation");
    for (i, repl) in [
        "preset = \"elastica-octopus\"",
        "preset = \"mass-proportional\"\nnu = 2.0",
        "preset = \"custom\"\ntranslational = 0.01\ntranslational_exponent = 0.0\nrotational = 0.0\nrotational_exponent = 0.0",
    ]
    .iter()
    .enumerate()
    {
        let t = base.replace("preset = \"table-i-literal\"", repl);
        let p = s.write(&format!("p{i}.toml"), &t);
        let out = format!("o{i}");
        let o = run_in(
            &s.0,
            &["simulate", "--model", "rom", "--config", p.to_str().unwrap(), "--t-end", "0.1", "--out", &out],
        );
        expect_code(&o, 0);
    }
}
