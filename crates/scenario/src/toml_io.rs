//! The scenario's TOML form: [`Scenario::to_toml`] writes the commented document that
//! `bendprop scenario show` prints, [`Scenario::from_toml`] reads one back (unknown keys
//! refused; errors name the line and the key).
//!
//! The writer walks the scenario's own serde form: a layout table (`LAYOUT` in the source) only orders
//! the keys and adds the comments, so a field added to the schema is printed without touching
//! this file (after the listed keys of its table, uncommented). Values are written in their
//! shortest round-trip form (floats always with a decimal point or an exponent), one
//! `key = value` per line from column 0 (comments after the value), schedules as inline
//! tables; so the printed text parses back to exactly the same scenario, bit for bit.

use crate::error::{Result, ScenarioError};
use crate::schema::Scenario;
use std::fmt::Write as _;
use std::path::Path;
use toml::Value;

/// A comment of a key: fixed text, or computed from the scenario.
#[derive(Clone, Copy)]
enum Note {
    None,
    Fixed(&'static str),
    Computed(fn(&Scenario) -> String),
}

/// One key of a table: comment lines above it and a comment after its value.
struct Key {
    name: &'static str,
    above: &'static [&'static str],
    after: Note,
}

/// One table of the document (`""` is the top level).
struct Table {
    name: &'static str,
    /// Comment lines above the table header.
    above: &'static [&'static str],
    keys: &'static [Key],
    /// Comment lines after the table's keys (computed).
    after: Option<fn(&Scenario) -> Vec<String>>,
    /// Comment lines printed instead of the table when it is absent.
    absent: &'static [&'static str],
}

const fn key(name: &'static str, after: &'static str) -> Key {
    Key {
        name,
        above: &[],
        after: if after.is_empty() {
            Note::None
        } else {
            Note::Fixed(after)
        },
    }
}

/// Keys and comments of the printed document, in order.
const LAYOUT: &[Table] = &[
    Table {
        name: "",
        above: &[
            "bendprop scenario (SI units: s, m, 1/m, kg, N, J).",
            "Edit and run with: bendprop simulate --model full|rom --config FILE.toml",
        ],
        keys: &[
            key("name", ""),
            key("description", ""),
            Key {
                name: "t_end",
                above: &["simulated horizon [s]"],
                after: Note::None,
            },
            Key {
                name: "output_interval",
                above: &["interval between rows of states.csv [s]"],
                after: Note::None,
            },
            Key {
                name: "snapshot_times",
                above: &["times of the curvature.csv / shape.csv snapshots [s]"],
                after: Note::None,
            },
        ],
        after: None,
        absent: &[],
    },
    Table {
        name: "rod",
        above: &["Table I, rod model; radius r(s) = r_tip s/L0 + r_base (1 - s/L0)"],
        keys: &[
            key("length", "L0 [m]"),
            key("base_radius", "r_base [m]"),
            key("tip_radius", "r_tip [m]"),
            key("density", "rho [kg/m^3]"),
            key("youngs_modulus", "E [Pa]"),
            key("poisson_ratio", "[-], G = (4/3) E / (2 (1 + nu))"),
        ],
        after: None,
        absent: &[],
    },
    Table {
        name: "drag",
        above: &["Table I, drag model (quadratic drag)"],
        keys: &[
            key("water_density", "rho_w [kg/m^3]"),
            key("c_tan", "tangential coefficient [-]"),
            key("c_per", "normal coefficient [-]"),
        ],
        after: None,
        absent: &[],
    },
    Table {
        name: "damping",
        above: &[
            "Linear damping c_t(s) = c_t0 (r/r_base)^p_t on forces, c_r(s) = c_r0 (r/r_base)^p_r on couples.",
            "preset: \"table-i-literal\" (Table I: 0.01 for all s), \"elastica-octopus\" (0.01 (r/r_base)^2,",
            "0.01 (r/r_base)^4), \"mass-proportional\" (nu rho A, needs nu [1/s]) or \"custom\" with",
            "translational [kg/(m s)], translational_exponent, rotational [kg m/s], rotational_exponent.",
        ],
        keys: &[
            key("preset", ""),
            key("nu", ""),
            key("translational", ""),
            key("translational_exponent", ""),
            key("rotational", ""),
            key("rotational_exponent", ""),
        ],
        after: Some(damping_resolved),
        absent: &[],
    },
    Table {
        name: "muscle",
        above: &["Table I, muscle model: EA_eff = EA (1 + zeta1 u), EI_eff = EI (1 + zeta2 u)"],
        keys: &[key("zeta1", ""), key("zeta2", "")],
        after: None,
        absent: &[],
    },
    Table {
        name: "numerics",
        above: &["Numerics (Table I: N = 100, dt = 1e-5 s full, 1e-3 s reduced)"],
        keys: &[
            key("n_elements", "N elements of the full rod"),
            key("dt_full", "full-model time step [s] or \"auto\""),
            key("full_stepper", "\"position-verlet\" | \"pefrl\""),
            key(
                "rom_integrator",
                "\"dopri5\" (adaptive, dense output) | \"rk4\" (fixed dt_rom)",
            ),
            key("dt_rom", "ROM step of rk4 [s]"),
            key("rtol", "dopri5 relative tolerance"),
            key("atol", "dopri5 absolute tolerance"),
            key("det_threshold", "ROM stops when det M(q) <= this"),
            key(
                "rom_panels",
                "ROM quadrature: panels of composite Gauss-Legendre on [0, L0]",
            ),
            key("rom_order", "ROM quadrature: nodes per panel"),
        ],
        after: None,
        absent: &[],
    },
    Table {
        name: "initial",
        above: &[
            "Initial curvature phi(s; mu0, eps0) = k eps0 / (1 + (eps0 (s - mu0))^2), at rest",
        ],
        keys: &[
            key("k", "gain [-]"),
            Key {
                name: "mu0",
                above: &[],
                after: Note::Computed(|sc| {
                    format!(
                        "bend centre [m] (= {} L0)",
                        fmt_short(sc.initial.mu0 / sc.rod.length)
                    )
                }),
            },
            Key {
                name: "eps0",
                above: &[],
                after: Note::Computed(|sc| {
                    format!(
                        "bend sharpness [1/m] (= {} / L0)",
                        fmt_short(sc.initial.eps0 * sc.rod.length)
                    )
                }),
            },
            key("theta0", "clamped base angle [rad]"),
        ],
        after: None,
        absent: &[],
    },
    Table {
        name: "activation",
        above: &[
            "Stiffening wave u(s, t) = beta(t) / (1 + exp(steepness (s - alpha(t))))",
            "schedules: { kind = \"constant\", value }, { kind = \"affine\", intercept, slope },",
            "{ kind = \"table\", t = [..], value = [..] }, { kind = \"bell\", start, peak_rate, peak_time,",
            "width } (rate peak_rate exp(-(t - peak_time)^2 / (2 width^2))); alpha in [m], beta in [0, 1]",
        ],
        keys: &[key("alpha", ""), key("beta", ""), key("steepness", "[1/m]")],
        after: None,
        absent: &[
            "No [activation] table: the muscle is passive (u = 0).",
            "To activate, add e.g.:",
            "[activation]",
            "alpha = { kind = \"affine\", intercept = 0.04, slope = 0.16 }",
            "beta = { kind = \"constant\", value = 0.5 }",
            "steepness = 200.0",
        ],
    },
];

fn damping_resolved(sc: &Scenario) -> Vec<String> {
    match sc.damping.resolve(&sc.rod) {
        Ok(p) => vec![format!(
            "resolved: translational = {}, translational_exponent = {}, rotational = {}, rotational_exponent = {}",
            fmt_float(p.translational),
            fmt_float(p.translational_exponent),
            fmt_float(p.rotational),
            fmt_float(p.rotational_exponent)
        )],
        Err(_) => Vec::new(),
    }
}

/// A float in TOML: the shortest text that parses back to the same value, always with a
/// decimal point or an exponent (`0.04`, `100.0`, `1e-5`, `1.5e300`); `inf`, `-inf`, `nan`.
pub fn fmt_float(x: f64) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    // `{:?}` of f64 is the shortest round-trip text, with an exponent below 1e-5 and from
    // 1e16 on, and always a `.` or an `e`.
    format!("{x:?}")
}

fn fmt_short(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    if s.is_empty() || s == "-0" {
        "0".into()
    } else {
        s
    }
}

fn fmt_string(s: &str) -> String {
    // serde_json's string escaping is valid TOML basic-string escaping.
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".to_string())
}

/// A value on one line: scalars, arrays inline, tables as inline tables (in field order).
pub(crate) fn fmt_value(v: &Value) -> String {
    match v {
        Value::String(s) => fmt_string(s),
        Value::Integer(i) => i.to_string(),
        Value::Float(f) => fmt_float(*f),
        Value::Boolean(b) => b.to_string(),
        Value::Datetime(d) => d.to_string(),
        Value::Array(a) => format!(
            "[{}]",
            a.iter().map(fmt_value).collect::<Vec<_>>().join(", ")
        ),
        Value::Table(t) => format!(
            "{{ {} }}",
            t.iter()
                .map(|(k, v)| format!("{} = {}", fmt_key(k), fmt_value(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

fn fmt_key(k: &str) -> String {
    if !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        k.to_string()
    } else {
        fmt_string(k)
    }
}

fn comment_lines(out: &mut String, lines: &[&str]) {
    for l in lines {
        let _ = writeln!(out, "# {l}");
    }
}

fn write_keys(
    out: &mut String,
    sc: &Scenario,
    spec: &Table,
    table: &toml::map::Map<String, Value>,
) {
    let mut listed = Vec::new();
    for k in spec.keys {
        listed.push(k.name);
        let Some(v) = table.get(k.name) else {
            continue;
        };
        comment_lines(out, k.above);
        let note = match k.after {
            Note::None => String::new(),
            Note::Fixed(s) => format!("  # {s}"),
            Note::Computed(f) => format!("  # {}", f(sc)),
        };
        let _ = writeln!(out, "{} = {}{note}", fmt_key(k.name), fmt_value(v));
    }
    // Keys the layout does not list yet (new schema fields): after the listed ones. Nested
    // tables of the top level are sections of their own, printed by their own spec.
    for (k, v) in table {
        let is_section = spec.name.is_empty() && matches!(v, Value::Table(_));
        if !listed.contains(&k.as_str()) && !is_section {
            let _ = writeln!(out, "{} = {}", fmt_key(k), fmt_value(v));
        }
    }
}

impl Scenario {
    /// The scenario as commented TOML (what `bendprop scenario show` prints); parses back to
    /// `self` exactly ([`Scenario::from_toml`]).
    ///
    /// ```
    /// use scenario::Scenario;
    /// let sc = Scenario::builtin("bend-propagation").unwrap();
    /// let text = sc.to_toml();
    /// assert!(text.contains("[activation]\nalpha = { kind = \"affine\", intercept = 0.04, slope = 0.16 }"));
    /// assert_eq!(Scenario::from_toml(&text).unwrap(), sc);
    /// ```
    pub fn to_toml(&self) -> String {
        let value = match Value::try_from(self) {
            Ok(Value::Table(t)) => t,
            // A scenario always serialises to a table (no NaN keys, no unsupported types).
            _ => toml::map::Map::new(),
        };
        let mut out = String::new();
        for spec in LAYOUT {
            if spec.name.is_empty() {
                comment_lines(&mut out, spec.above);
                write_keys(&mut out, self, spec, &value);
                continue;
            }
            out.push('\n');
            match value.get(spec.name) {
                Some(Value::Table(t)) => {
                    comment_lines(&mut out, spec.above);
                    let _ = writeln!(out, "[{}]", spec.name);
                    write_keys(&mut out, self, spec, t);
                    if let Some(f) = spec.after {
                        for l in f(self) {
                            let _ = writeln!(out, "# {l}");
                        }
                    }
                }
                _ => comment_lines(&mut out, spec.absent),
            }
        }
        // Tables the layout does not list yet.
        for (k, v) in &value {
            if let Value::Table(t) = v {
                if !LAYOUT.iter().any(|s| s.name == k) {
                    let _ = writeln!(out, "\n[{}]", fmt_key(k));
                    let spec = Table {
                        name: "other",
                        above: &[],
                        keys: &[],
                        after: None,
                        absent: &[],
                    };
                    write_keys(&mut out, self, &spec, t);
                }
            }
        }
        out
    }

    /// Parses and validates a scenario document; errors name the line and the key (`file` is
    /// left empty; [`Scenario::load`] fills it).
    pub fn from_toml(text: &str) -> Result<Scenario> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let sc: Scenario = toml::from_str(text).map_err(|e| {
            let (line, field) = match e.span() {
                Some(span) => {
                    let line = line_of(text, span.start);
                    match key_at_line(text, line) {
                        Some(k) => (Some(line), Some(k)),
                        // A syntax error on a line without a key still has its line.
                        None if span.start > 0 || !text.trim().is_empty() => {
                            if is_document_level(&e) {
                                (None, None)
                            } else {
                                (Some(line), None)
                            }
                        }
                        None => (None, None),
                    }
                }
                None => (None, None),
            };
            ScenarioError::input(None, line, field.as_deref(), e.message().trim().to_string())
        })?;
        if let Err(ScenarioError::Input { field, msg, .. }) = sc.validate() {
            let line = field.as_deref().and_then(|f| find_key_line(text, f));
            return Err(ScenarioError::Input {
                file: None,
                line,
                field,
                msg,
            });
        }
        Ok(sc)
    }

    /// Reads and parses a scenario file; errors name the file, the line and the key.
    pub fn load(path: &Path) -> Result<Scenario> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            ScenarioError::input(
                Some(path),
                None,
                None,
                format!("cannot read scenario file: {e}"),
            )
        })?;
        Scenario::from_toml(&text).map_err(|e| e.in_file(path))
    }
}

/// A missing top-level key is reported at the start of the document: no useful line.
fn is_document_level(e: &toml::de::Error) -> bool {
    e.span().is_some_and(|s| s.start == 0) && e.message().contains("missing field")
}

fn line_of(text: &str, byte: usize) -> usize {
    text[..byte.min(text.len())].matches('\n').count() + 1
}

/// The dotted key defined on 1-based `line` (with its enclosing table), if the line is `k = v`
/// or a table header.
fn key_at_line(text: &str, line: usize) -> Option<String> {
    let mut table = String::new();
    for (i, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.starts_with('[') {
            table = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
            if i + 1 == line {
                return Some(table);
            }
        }
        if i + 1 == line {
            if t.is_empty() || t.starts_with('#') || !t.contains('=') {
                return None;
            }
            let key = t.split('=').next()?.trim();
            if key.is_empty() {
                return None;
            }
            return Some(if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            });
        }
    }
    None
}

/// 1-based line where the dotted `field` (`table.key` or a top-level `key`) is set; the table
/// header's line when the key itself is absent.
fn find_key_line(text: &str, field: &str) -> Option<usize> {
    let (table, key) = match field.split_once('.') {
        Some((t, k)) if LAYOUT.iter().any(|s| s.name == t) => (t, k),
        _ => ("", field),
    };
    let key = key.split('.').next().unwrap_or(key);
    let mut cur = String::new();
    let mut table_line = None;
    for (i, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.starts_with('[') {
            cur = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
            if cur == table {
                table_line = Some(i + 1);
            }
            continue;
        }
        if cur == table {
            if let Some(k) = t.split('=').next() {
                if k.trim() == key {
                    return Some(i + 1);
                }
            }
        }
    }
    table_line
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::BUILTIN_NAMES;

    #[test]
    fn printed_toml_parses_back_exactly() {
        for n in BUILTIN_NAMES {
            let sc = Scenario::builtin(n).unwrap();
            sc.validate().unwrap();
            let text = sc.to_toml();
            let back = Scenario::from_toml(&text).unwrap();
            assert_eq!(back, sc, "{n}:\n{text}");
        }
    }

    #[test]
    fn unknown_key_names_line_and_field() {
        let sc = Scenario::builtin("bend-propagation").unwrap();
        let text = sc.to_toml().replace("zeta2 = 15.0", "zeta3 = 15.0");
        let e = Scenario::from_toml(&text).unwrap_err().to_string();
        assert!(e.contains("zeta3"), "{e}");
        assert!(e.contains("line"), "{e}");
    }

    #[test]
    fn invalid_value_names_its_line() {
        let sc = Scenario::builtin("unfolding").unwrap();
        let text = sc.to_toml().replace("rtol = 1e-8", "rtol = -1.0");
        let e = Scenario::from_toml(&text).unwrap_err();
        let ScenarioError::Input { line, field, .. } = &e else {
            panic!("{e}");
        };
        assert_eq!(field.as_deref(), Some("numerics.rtol"));
        let l = text.lines().position(|l| l.starts_with("rtol")).unwrap() + 1;
        assert_eq!(*line, Some(l));
    }

    #[test]
    fn floats_always_read_as_floats() {
        for x in [0.04, 100.0, 1e-5, 1.5e300, -2.0, 0.0, 1e16] {
            let s = fmt_float(x);
            let v: toml::Value = toml::from_str(&format!("x = {s}")).unwrap();
            assert_eq!(v["x"].as_float(), Some(x), "{s}");
        }
        assert_eq!(fmt_float(1e300), "1e300");
    }

    #[test]
    fn a_byte_order_mark_is_accepted() {
        let sc = Scenario::builtin("unfolding").unwrap();
        let text = format!("\u{feff}{}", sc.to_toml());
        assert_eq!(Scenario::from_toml(&text).unwrap(), sc);
    }
}
