//! The commands written in README.md and docs/*.md stay true: every example command line
//! parses (the real binary with `BENDPROP_PARSE_ONLY=1`, which checks the arguments and exits
//! without running), and every flag named in a synopsis line exists in that subcommand's
//! `--help`. So renaming a flag or a subcommand cannot silently make a page wrong.

mod cli_support;

use cli_support::bin;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A command found in a page: the file, the 1-based line and the text.
#[derive(Debug, Clone)]
struct Found {
    file: PathBuf,
    line: usize,
    text: String,
}

fn pages() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut v = vec![root.join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    v.extend(docs);
    v
}

/// Lines of fenced code blocks (not `text`, `toml`, `rust`, `python` blocks), with backslash
/// continuations joined, that run `bendprop` or `cargo run --release --`.
fn commands() -> Vec<Found> {
    let mut out = Vec::new();
    for file in pages() {
        let text = std::fs::read_to_string(&file).expect("page");
        let mut in_block = false;
        let mut skip_block = false;
        let mut pending: Option<(usize, String)> = None;
        for (i, raw) in text.lines().enumerate() {
            let t = raw.trim();
            if let Some(lang) = t.strip_prefix("```") {
                in_block = !in_block;
                skip_block = in_block && matches!(lang.trim(), "text" | "toml" | "rust" | "python");
                continue;
            }
            if !in_block || skip_block {
                continue;
            }
            let (start, mut line) = match pending.take() {
                Some((s, l)) => (s, format!("{l} {t}")),
                None => (i + 1, t.to_string()),
            };
            if line.ends_with('\\') {
                line.pop();
                pending = Some((start, line));
                continue;
            }
            if line.starts_with("bendprop ") || line.starts_with("cargo run --release -- ") {
                out.push(Found {
                    file: file.clone(),
                    line: start,
                    text: line,
                });
            }
        }
    }
    out
}

/// Drops a trailing `# comment`.
fn strip_comment(s: &str) -> &str {
    match s.find(" #") {
        Some(i) => s[..i].trim_end(),
        None => s.trim_end(),
    }
}

/// A synopsis line (placeholders and alternatives) rather than a runnable example.
fn is_synopsis(s: &str) -> bool {
    s.contains('[')
        || s.contains('(')
        || s.contains("...")
        || s.split_whitespace().any(|w| {
            (w.contains('|') && w.len() > 1)
                || (w.len() >= 2
                    && w.chars().next().is_some_and(|c| c.is_ascii_uppercase())
                    && w.chars()
                        .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_'))
        })
}

/// The `bendprop` argument lists of a runnable line: one per command of a `&&` / `;` / `|`
/// chain, redirections dropped.
fn runnable_args(s: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for seg in s
        .split(" && ")
        .flat_map(|p| p.split(';'))
        .flat_map(|p| p.split(" | "))
    {
        let seg = seg.trim();
        let rest = if let Some(r) = seg.strip_prefix("cargo run --release -- ") {
            r
        } else if let Some(r) = seg.strip_prefix("bendprop ") {
            r
        } else {
            continue;
        };
        let mut args = Vec::new();
        let mut words = rest.split_whitespace().peekable();
        while let Some(w) = words.next() {
            if matches!(w, ">" | "2>" | "<" | ">>") {
                words.next();
                continue;
            }
            // Shell variables of batch-array examples (`${SLURM_ARRAY_TASK_ID}`) stand for a
            // number.
            let mut a = w.trim_matches('"').to_string();
            while let (Some(i), Some(j)) = (a.find("${"), a.find('}')) {
                if j < i {
                    break;
                }
                a.replace_range(i..=j, "1");
            }
            args.push(a);
        }
        out.push(args);
    }
    out
}

#[test]
fn every_documented_example_parses() {
    let found = commands();
    assert!(found.len() >= 20, "found only {} commands", found.len());
    let mut failures = Vec::new();
    let mut checked = 0;
    for f in &found {
        let text = strip_comment(&f.text);
        if is_synopsis(text) {
            continue;
        }
        for args in runnable_args(text) {
            checked += 1;
            let o = bin()
                .args(&args)
                .env("BENDPROP_PARSE_ONLY", "1")
                .output()
                .expect("run bendprop");
            if !o.status.success() {
                failures.push(format!(
                    "{}:{}: `bendprop {}`: {}",
                    f.file.display(),
                    f.line,
                    args.join(" "),
                    String::from_utf8_lossy(&o.stderr)
                        .lines()
                        .next()
                        .unwrap_or("")
                ));
            }
        }
    }
    assert!(checked >= 15, "checked only {checked} commands");
    assert!(
        failures.is_empty(),
        "documented commands that do not parse:\n{}",
        failures.join("\n")
    );
}

#[test]
fn every_synopsis_flag_exists() {
    let mut helps: BTreeMap<String, String> = BTreeMap::new();
    let mut failures = Vec::new();
    let mut checked = 0;
    for f in commands() {
        let text = strip_comment(&f.text);
        if !is_synopsis(text) {
            continue;
        }
        let rest = text
            .strip_prefix("bendprop ")
            .or_else(|| text.strip_prefix("cargo run --release -- "))
            .unwrap_or(text);
        // The subcommand words: leading lowercase words before the first flag or placeholder.
        let sub: Vec<&str> = rest
            .split_whitespace()
            .take_while(|w| {
                w.chars().all(|c| c.is_ascii_lowercase() || c == '-') && !w.starts_with('-')
            })
            .collect();
        let key = sub.join(" ");
        let help = helps.entry(key.clone()).or_insert_with(|| {
            let o = bin().args(&sub).arg("--help").output().expect("help");
            String::from_utf8_lossy(&o.stdout).into_owned()
        });
        for w in rest.split(|c: char| c.is_whitespace() || "[]()|".contains(c)) {
            if let Some(flag) = w.strip_prefix("--") {
                let flag = format!("--{}", flag.split('=').next().unwrap_or(flag));
                checked += 1;
                if !help.contains(&flag) {
                    failures.push(format!(
                        "{}:{}: `bendprop {key}` has no flag {flag}",
                        f.file.display(),
                        f.line
                    ));
                }
            }
        }
    }
    assert!(checked >= 20, "checked only {checked} flags");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
