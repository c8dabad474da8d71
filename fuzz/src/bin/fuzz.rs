//! The fuzzing driver (stable toolchain).
//!
//! ```text
//! bendprop-fuzz TARGET [--secs N] [--seed S] [--max-len BYTES] [--hang-secs N]
//! bendprop-fuzz make-seeds [TARGET]
//! bendprop-fuzz show TARGET FILE...
//! ```
//!
//! Loads `fuzz/corpus/TARGET/`, then loops: pick an entry, mutate it, run the target under
//! `catch_unwind` with a watchdog. Inputs with a new outcome signature join the working corpus
//! and are saved under `fuzz/found/TARGET/`; panics are saved as
//! `fuzz/artifacts/TARGET/crash-HASH`, inputs that run longer than `--hang-secs` as
//! `hang-HASH` (the process then exits 3). Prints progress every 10 s and a final JSON line.
//! Exit code: 0 without findings, 1 with crashes, 3 on a hang, 2 for bad arguments.

use bendprop_fuzz::mutate::{mutate, Rng};
use bendprop_fuzz::{corpus_files, crate_dir, fnv1a, run_target, Outcome, TARGETS};
use std::collections::{BTreeMap, HashSet};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

struct Args {
    target: String,
    secs: f64,
    seed: u64,
    max_len: usize,
    hang_secs: f64,
}

fn usage() -> ! {
    eprintln!(
        "usage: bendprop-fuzz TARGET [--secs N] [--seed S] [--max-len BYTES] [--hang-secs N]\n       \
         bendprop-fuzz make-seeds [TARGET]\ntargets: {}",
        TARGETS.join(", ")
    );
    std::process::exit(2)
}

fn parse_args() -> Args {
    let mut it = std::env::args().skip(1);
    let target = it.next().unwrap_or_else(|| usage());
    let mut a = Args {
        target,
        secs: 60.0,
        seed: 1,
        max_len: 8192,
        hang_secs: 20.0,
    };
    while let Some(flag) = it.next() {
        let v = it.next().unwrap_or_else(|| usage());
        match flag.as_str() {
            "--secs" => a.secs = v.parse().unwrap_or_else(|_| usage()),
            "--seed" => a.seed = v.parse().unwrap_or_else(|_| usage()),
            "--max-len" => a.max_len = v.parse().unwrap_or_else(|_| usage()),
            "--hang-secs" => a.hang_secs = v.parse().unwrap_or_else(|_| usage()),
            _ => usage(),
        }
    }
    a
}

fn peak_rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

fn save(dir: &Path, prefix: &str, data: &[u8]) -> PathBuf {
    std::fs::create_dir_all(dir).expect("create output folder");
    let p = dir.join(format!("{prefix}{:016x}", fnv1a(data)));
    std::fs::write(&p, data).expect("save input");
    p
}

fn main() {
    if std::env::args().nth(1).as_deref() == Some("show") {
        show();
        return;
    }
    if std::env::args().nth(1).as_deref() == Some("make-seeds") {
        if let Some(t) = std::env::args().nth(2) {
            if !TARGETS.contains(&t.as_str()) {
                usage();
            }
            make_seeds(Some(&t));
            return;
        }
    }
    let a = parse_args();
    if a.target == "make-seeds" {
        make_seeds(None);
        return;
    }

    if !TARGETS.contains(&a.target.as_str()) {
        usage();
    }
    let scratch =
        std::env::temp_dir().join(format!("bendprop-fuzz-{}-{}", std::process::id(), a.target));
    let found_dir = crate_dir().join("found").join(&a.target);
    let art_dir = crate_dir().join("artifacts").join(&a.target);

    // Panics are findings: record the message instead of printing every one.
    let last_panic = Arc::new(Mutex::new(String::new()));
    {
        let lp = last_panic.clone();
        std::panic::set_hook(Box::new(move |info| {
            *lp.lock().unwrap_or_else(|e| e.into_inner()) = info.to_string();
        }));
    }

    // Watchdog: the input being run and since when.
    let current: Arc<Mutex<(Instant, Vec<u8>, bool)>> =
        Arc::new(Mutex::new((Instant::now(), Vec::new(), false)));
    {
        let cur = current.clone();
        let hang = Duration::from_secs_f64(a.hang_secs);
        let art = art_dir.clone();
        std::thread::spawn(move || loop {
            std::thread::sleep(Duration::from_millis(200));
            let g = cur.lock().unwrap_or_else(|e| e.into_inner());
            if g.2 && g.0.elapsed() > hang {
                let p = save(&art, "hang-", &g.1);
                eprintln!(
                    "HANG: input ran longer than {} s, saved as {}",
                    hang.as_secs_f64(),
                    p.display()
                );
                std::process::exit(3);
            }
        });
    }

    let mut corpus: Vec<Vec<u8>> = corpus_files(&a.target)
        .iter()
        .filter_map(|p| std::fs::read(p).ok())
        .collect();
    if corpus.is_empty() {
        corpus.push(Vec::new());
    }
    let mut sigs: HashSet<String> = HashSet::new();
    let mut skipped: BTreeMap<&'static str, u64> = BTreeMap::new();
    let mut crashes = 0u64;
    let mut crash_sigs: HashSet<String> = HashSet::new();
    let mut execs = 0u64;
    let mut rng = Rng::new(a.seed);

    let mut exec = |data: &[u8],
                    sigs: &mut HashSet<String>,
                    skipped: &mut BTreeMap<&'static str, u64>,
                    crashes: &mut u64|
     -> bool {
        {
            let mut g = current.lock().unwrap_or_else(|e| e.into_inner());
            *g = (Instant::now(), data.to_vec(), true);
        }
        let r = catch_unwind(AssertUnwindSafe(|| run_target(&a.target, data, &scratch)));
        current.lock().unwrap_or_else(|e| e.into_inner()).2 = false;
        match r {
            Ok(Some(Outcome::Seen(sig))) => sigs.insert(sig),
            Ok(Some(Outcome::Skipped(why))) => {
                *skipped.entry(why).or_default() += 1;
                false
            }
            Ok(None) => unreachable!("target checked above"),
            Err(_) => {
                *crashes += 1;
                let msg = last_panic.lock().unwrap_or_else(|e| e.into_inner()).clone();
                let key = bendprop_fuzz::shape_of(&msg);
                if crash_sigs.insert(key) {
                    let p = save(&art_dir, "crash-", data);
                    eprintln!("CRASH: {msg}\n  input saved as {}", p.display());
                }
                false
            }
        }
    };

    let t0 = Instant::now();
    for c in corpus.clone() {
        exec(&c, &mut sigs, &mut skipped, &mut crashes);
        execs += 1;
    }
    let seeds = corpus.len();
    let mut last_report = Instant::now();
    let mut new_inputs = 0u64;
    while t0.elapsed().as_secs_f64() < a.secs {
        let i = rng.below(corpus.len());
        let j = rng.below(corpus.len());
        let input = mutate(&corpus[i], &corpus[j], &mut rng, a.max_len);
        let new = exec(&input, &mut sigs, &mut skipped, &mut crashes);
        execs += 1;
        if new {
            new_inputs += 1;
            save(&found_dir, "", &input);
            corpus.push(input);
        }
        if last_report.elapsed() > Duration::from_secs(10) {
            last_report = Instant::now();
            eprintln!(
                "[{:>6.0} s] execs {execs} ({:.0}/s), corpus {}, signatures {}, crashes {crashes}",
                t0.elapsed().as_secs_f64(),
                execs as f64 / t0.elapsed().as_secs_f64(),
                corpus.len(),
                sigs.len()
            );
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    let secs = t0.elapsed().as_secs_f64();
    let skipped_json: serde_json::Map<String, serde_json::Value> = skipped
        .iter()
        .map(|(k, v)| ((*k).to_string(), serde_json::json!(v)))
        .collect();
    println!(
        "{}",
        serde_json::json!({
            "target": a.target,
            "seed": a.seed,
            "seconds": (secs * 10.0).round() / 10.0,
            "execs": execs,
            "execs_per_second": (execs as f64 / secs).round(),
            "seed_inputs": seeds,
            "new_inputs": new_inputs,
            "signatures": sigs.len(),
            "skipped": skipped_json,
            "crashes": crashes,
            "distinct_crashes": crash_sigs.len(),
            "hangs": 0,
            "peak_rss_mib": peak_rss_kib() / 1024,
        })
    );
    std::process::exit(if crashes > 0 { 1 } else { 0 });
}

/// `bendprop-fuzz show TARGET FILE...`: the outcome of each file (for triage).
fn show() {
    let args: Vec<String> = std::env::args().skip(2).collect();
    let Some((target, files)) = args.split_first() else {
        usage()
    };
    let scratch = std::env::temp_dir().join(format!("bendprop-fuzz-show-{}", std::process::id()));
    for f in files {
        let data = std::fs::read(f).unwrap_or_default();
        let t0 = Instant::now();
        let out = run_target(target, &data, &scratch);
        println!("{f}: {out:?} ({:.3} s)", t0.elapsed().as_secs_f64());
    }
    let _ = std::fs::remove_dir_all(&scratch);
}

/// Writes the seed inputs of every target (or of `only`) into `fuzz/corpus/` (built-in
/// scenarios, small synthetic profiles, labelled points, DeepLabCut files, and two shards of a
/// tiny sweep).
fn make_seeds(only: Option<&str>) {
    let root = crate_dir().join("corpus");
    let put = |target: &str, name: &str, data: &[u8]| {
        if only.is_some_and(|o| o != target) {
            return;
        }
        let d = root.join(target);
        std::fs::create_dir_all(&d).expect("corpus folder");
        std::fs::write(d.join(name), data).expect("write seed");
    };
    for name in scenario::BUILTIN_NAMES {
        let sc = scenario::Scenario::builtin(name).expect("built-in scenario");
        let text = sc.to_toml();
        put("toml", &format!("seed-{name}.toml"), text.as_bytes());
        put("run", &format!("seed-{name}.toml"), text.as_bytes());
    }
    // Curvature profiles: phi = k eps / (1 + eps^2 (s - mu)^2) on 13 samples of [0, 0.2].
    let prof = |mu: f64, eps: f64| -> Vec<(f64, f64)> {
        (0..13)
            .map(|i| {
                let s = 0.2 * i as f64 / 12.0;
                let x = eps * (s - mu);
                (s, 1.2 * eps / (1.0 + x * x))
            })
            .collect()
    };
    let mut one = String::from("s,kappa\n");
    for (s, k) in prof(0.08, 40.0) {
        one.push_str(&format!("{s},{k}\n"));
    }
    put("fit_curvature", "seed-single.csv", one.as_bytes());
    let mut series = String::from("t,s,kappa\n");
    for (t, mu) in [(0.0, 0.06), (0.01, 0.09)] {
        for (s, k) in prof(mu, 30.0) {
            series.push_str(&format!("{t},{s},{k}\n"));
        }
    }
    put("fit_curvature", "seed-series.csv", series.as_bytes());
    let mut pts = String::from("t,x,y\n");
    for (t, mu, seed) in [(0.0, 0.08, 1u64), (0.04, 0.11, 2)] {
        let p = fit::synthetic::labeled_points(mu, 40.0, 1.2, 0.0, 0.2, 10, 1e-4, seed)
            .expect("synthetic points");
        for (x, y) in p {
            pts.push_str(&format!("{t},{x},{y}\n"));
        }
    }
    put("fit_points", "seed-two-frames.csv", pts.as_bytes());
    dlc_seeds(&put);
    if only.is_some_and(|o| o != "shard") {
        eprintln!("seeds written under {}", root.display());
        return;
    }
    // Two shards of a 2 x 2 map over a tiny horizon.
    let sc = scenario::Scenario::builtin(scenario::BUILTIN_NAMES[0]).expect("built-in");
    let tmp = std::env::temp_dir().join(format!("bendprop-fuzz-seeds-{}", std::process::id()));
    let mut text = String::new();
    for (k, dir) in ["a", "b"].iter().enumerate() {
        let spec = scenario::sweep::SweepSpec {
            v0: scenario::sweep::Grid {
                a: 0.5,
                b: 1.0,
                n: 2,
            },
            beta0: scenario::sweep::Grid {
                a: 0.2,
                b: 0.4,
                n: 2,
            },
            t_end: Some(0.01),
            shard: (k, 2),
            jobs: Some(1),
        };
        let map =
            scenario::sweep::sweep(&sc, &spec, &rod_core::run::CancelToken::new(), &|_, _| {})
                .expect("tiny sweep");
        let d = tmp.join(dir);
        map.write(&d, 57.0, false, false).expect("write shard");
        for f in ["summary.json", "phase.csv", "scenario.toml"] {
            let body = std::fs::read_to_string(d.join(f)).expect("read shard file");
            text.push_str(&format!("=== {dir}/{f}\n{body}"));
            if !body.ends_with('\n') {
                text.push('\n');
            }
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    put("shard", "seed-two-shards.txt", text.as_bytes());
    eprintln!("seeds written under {}", root.display());
}

/// DeepLabCut seeds (`dlc` target, pixels at the target's default 1e-3 m/px, image y down):
/// a single-animal video file (one index column, likelihoods, one low-likelihood point and one
/// frame with its base dropped), a multi-animal labelled-data file (three index columns,
/// `individuals`, likelihoods) read for its second individual and a chosen body-part order
/// through the options line, and a labelled-data file without likelihoods with quoted index
/// cells, CRLF and a byte-order mark.
fn dlc_seeds(put: &dyn Fn(&str, &str, &[u8])) {
    use scenario::dlc::DlcWriter;
    // One frame of an arm (mu, eps, seed) as (x, y, likelihood) pixels.
    let arm = |mu: f64, eps: f64, n: usize, seed: u64| -> Vec<[f64; 3]> {
        fit::synthetic::labeled_points(mu, eps, 1.2, 0.3, 0.2, n, 1e-4, seed)
            .expect("synthetic points")
            .into_iter()
            .map(|(x, y)| {
                let r = |v: f64| (v * 10.0).round() / 10.0;
                [r(320.0 + x / 1e-3), r(240.0 - y / 1e-3), 0.98]
            })
            .collect()
    };
    let parts = |n: usize| -> Vec<String> {
        (0..n)
            .map(|i| match i {
                0 => "base".to_string(),
                i if i + 1 == n => "tip".to_string(),
                i => format!("p{i}"),
            })
            .collect()
    };
    // Single animal, one index column.
    let mut frames: Vec<Vec<[f64; 3]>> = (0..3)
        .map(|f| arm(0.06 + 0.02 * f as f64, 35.0, 8, 11 + f as u64))
        .collect();
    frames[1][4][2] = 0.2;
    frames[2][0][2] = 0.1;
    let w = DlcWriter {
        scorer: "DLC_resnet50_armDec17shuffle1_100000".into(),
        individuals: Vec::new(),
        bodyparts: parts(8),
    };
    put("dlc", "seed-single-animal.csv", w.csv(&frames).as_bytes());

    // Multi-animal, three index columns (labelled data: `labeled-data,VIDEO,IMAGE`).
    let w = DlcWriter {
        scorer: "DLC_dlcrnetms5_armsDec17shuffle1_50000".into(),
        individuals: vec!["arm1".into(), "arm2".into()],
        bodyparts: parts(6),
    };
    let frames: Vec<Vec<[f64; 3]>> = (0..2)
        .map(|f| {
            let mut v = arm(0.05 + 0.03 * f as f64, 30.0, 6, 21 + f as u64);
            v.extend(arm(0.12 - 0.02 * f as f64, 45.0, 6, 31 + f as u64));
            v
        })
        .collect();
    let three = |csv: String| -> String {
        let mut out = String::new();
        for (i, line) in csv.lines().enumerate() {
            let (head, rest) = line.split_once(',').expect("a CSV line");
            if i < 4 && !head.chars().all(|c| c.is_ascii_digit()) {
                out.push_str(&format!("{head},,,{rest}\n"));
            } else {
                out.push_str(&format!(
                    "labeled-data,arms_0{head},img{head:0>4}.png,{rest}\n"
                ));
            }
        }
        out
    };
    let multi = three(w.csv(&frames));
    put("dlc", "seed-multi-animal-3-index.csv", multi.as_bytes());
    let chosen = format!(
        "#dlc individual=arm2 bodyparts=base,p1,p2,p4,tip likelihood=0.5 min_points=4 fps=25\n{multi}"
    );
    put(
        "dlc",
        "seed-multi-animal-arm2-options.csv",
        chosen.as_bytes(),
    );

    // Labelled data without likelihood columns, quoted cells, CRLF, BOM; one label missing.
    let pts = arm(0.09, 40.0, 5, 41);
    let mut t = String::from("\u{feff}scorer,,,\"annotator\"");
    for _ in 0..2 * pts.len() - 1 {
        t.push_str(",annotator");
    }
    t.push_str("\r\nbodyparts,,");
    for b in parts(pts.len()) {
        t.push_str(&format!(",{b},{b}"));
    }
    t.push_str("\r\ncoords,,");
    for _ in &pts {
        t.push_str(",x,y");
    }
    t.push_str("\r\n");
    for (k, missing) in [(0, None), (1, Some(2))] {
        t.push_str(&format!("labeled-data,\"arm, take 1\",img{k:03}.png"));
        for (i, p) in pts.iter().enumerate() {
            if Some(i) == missing {
                t.push_str(",,");
            } else {
                t.push_str(&format!(",{},{}", p[0] + k as f64, p[1]));
            }
        }
        t.push_str("\r\n");
    }
    put("dlc", "seed-labelled-no-likelihood.csv", t.as_bytes());
}
