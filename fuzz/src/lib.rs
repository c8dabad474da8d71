//! # bendprop-fuzz
//!
//! Fuzzing of bendprop's input paths on the stable toolchain (issue 13): a seeded,
//! feedback-driven text mutator ([`mutate`]), six targets ([`targets`]) and a driver
//! (`src/bin/fuzz.rs`). No nightly, no sanitizer, no C++ fuzzing engine: the feedback is the
//! *outcome signature* of each input (which reader or validator refused it and with which
//! message, numbers stripped, or the shape of what it accepted), so inputs that reach a new
//! check or a new refusal are kept and mutated further. It finds what the targets' oracles
//! define as a failure:
//!
//! - a panic (caught, the input saved under `fuzz/artifacts/TARGET/`),
//! - a hang (the driver's watchdog: an input running longer than `--hang-secs`),
//! - a broken invariant (an accepted scenario that does not survive `to_toml` -> `from_toml`,
//!   a profile with decreasing `s`, a run with samples outside `[0, t_end]`, ...), raised as a
//!   panic by the target.
//!
//! Out-of-memory is caught by running the driver under `ulimit -v` (docs/reliability-testing.md).
//! The regression corpus under `fuzz/corpus/TARGET/` is replayed by `cargo test -p
//! bendprop-fuzz` (and so by `cargo test --workspace`).

pub mod mutate;
pub mod targets;

use std::path::{Path, PathBuf};

/// The targets by name (the `fuzz/corpus/` folder names).
pub const TARGETS: &[&str] = &["toml", "fit_curvature", "fit_points", "dlc", "shard", "run"];

/// What a target made of one input: the signature (the fuzzer's feedback; inputs with a new
/// signature are kept) or a skip (input outside what the target exercises).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// Accepted or refused, with a signature of how.
    Seen(String),
    /// Not exercised (e.g. not UTF-8 where text is required, or over the fuzzing budget); the
    /// reason is a short fixed string.
    Skipped(&'static str),
}

/// Runs target `name` on `data` in the scratch folder `scratch` (targets that read files write
/// them there). Panics on an oracle violation; None for an unknown target.
pub fn run_target(name: &str, data: &[u8], scratch: &Path) -> Option<Outcome> {
    Some(match name {
        "toml" => targets::toml(data),
        "fit_curvature" => targets::fit_curvature(data, scratch),
        "fit_points" => targets::fit_points(data, scratch),
        "dlc" => targets::dlc(data, scratch),
        "shard" => targets::shard(data, scratch),
        "run" => targets::run(data, &targets::RunLimits::default()),
        _ => return None,
    })
}

/// `fuzz/` of this crate (the corpus and artifact folders are below it).
pub fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The files of `fuzz/corpus/TARGET/`, sorted by name.
pub fn corpus_files(target: &str) -> Vec<PathBuf> {
    let dir = crate_dir().join("corpus").join(target);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// The part of an error message that names the check, not the value: the text before the
/// first quote (backtick, double quote or parenthesis: what follows usually echoes the input),
/// every run of digits as `#`, at most 60 characters. Used as fuzzing feedback, so it must be
/// coarse: a message that repeats the offending input would make every input "new".
pub fn shape_of(msg: &str) -> String {
    let mut out = String::with_capacity(64);
    let mut in_digits = false;
    for c in msg.chars() {
        if matches!(c, '`' | '"' | '(') {
            out.push('_');
            break;
        }
        if c.is_ascii_digit() {
            if !in_digits {
                out.push('#');
            }
            in_digits = true;
        } else {
            in_digits = false;
            out.push(c);
        }
        if out.chars().count() >= 60 {
            break;
        }
    }
    out
}

/// FNV-1a (64 bit) of bytes: artifact and corpus file names.
pub fn fnv1a(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in data {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}
