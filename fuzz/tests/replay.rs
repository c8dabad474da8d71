//! Replays the regression corpus `fuzz/corpus/TARGET/*` through every target (cheap: a few
//! hundred small inputs, the `run` target with its tiny horizon). Each input must finish
//! without a panic and without breaking the target's invariants (the targets assert them);
//! the seeds of every target (`seed-*`) must be accepted (an outcome other than a refusal), so
//! that a corpus that silently stops reaching the code past the readers fails here, and the
//! `refused-*` inputs (the classes validation now refuses: a fixed step beyond the horizon,
//! a huge theta0, quadrature or element counts beyond memory, ...) must be refused with an
//! input error naming the field, not skipped.

use bendprop_fuzz::{corpus_files, run_target, Outcome};

fn replay(target: &str) {
    let files = corpus_files(target);
    assert!(!files.is_empty(), "no corpus for {target}");
    let scratch = std::env::temp_dir().join(format!(
        "bendprop-fuzz-replay-{}-{target}",
        std::process::id()
    ));
    let mut accepted = 0;
    for f in &files {
        let data = std::fs::read(f).unwrap();
        let out = run_target(target, &data, &scratch).unwrap();
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        if let Outcome::Seen(sig) = &out {
            if sig.contains(":ok") {
                accepted += 1;
                assert!(
                    !name.starts_with("refused-"),
                    "{target}: {name} must be refused, got {sig}"
                );
            } else if name.starts_with("seed-") {
                panic!("{target}: seed {name} is refused: {sig}");
            } else if name.starts_with("refused-") {
                // A clean refusal: an input error that names a known field.
                assert!(
                    sig.contains(":err:input:") && !sig.contains(":err:input:?:"),
                    "{target}: {name} is not refused with a named field: {sig}"
                );
            }
        } else if name.starts_with("seed-") || name.starts_with("refused-") {
            panic!("{target}: {name} is skipped: {out:?}");
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    assert!(accepted > 0, "{target}: no corpus input is accepted");
    eprintln!("{target}: {} inputs, {accepted} accepted", files.len());
}

#[test]
fn replay_toml() {
    replay("toml");
}

#[test]
fn replay_fit_curvature() {
    replay("fit_curvature");
}

#[test]
fn replay_fit_points() {
    replay("fit_points");
}

#[test]
fn replay_dlc() {
    replay("dlc");
}

#[test]
fn replay_shard() {
    replay("shard");
}

#[test]
fn replay_run() {
    replay("run");
}
