//! Output writers: the CSV and JSON files of interface.md and whole run folders.
//!
//! Every file is written to a hidden temporary name in its own folder and renamed into place,
//! so a failed or interrupted write never leaves a half-written file.

use crate::error::{Result, ScenarioError};
use crate::run::{ModelRun, Sample};
use crate::schema::Scenario;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Header of states.csv (interface.md, exact).
pub const STATES_HEADER: &str =
    "t,mu,eps,peak_kappa,s_peak,tip_x,tip_y,kinetic,elastic,muscle,dissipated,muscle_work";
/// Header of curvature.csv.
pub const CURVATURE_HEADER: &str = "t,s,kappa";
/// Header of shape.csv.
pub const SHAPE_HEADER: &str = "t,s,x,y";
/// Header of phase.csv.
pub const PHASE_HEADER: &str = "v0_over_L0,beta0,min_eps,t_reached,stop_reason";
/// Header of the fit output.
pub const FIT_HEADER: &str = "t,mu,eps,k,residual_rms";

/// Temporary sibling name of `path` (hidden, unique per process).
pub fn temp_path(path: &Path, suffix: &str) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.tmp{}{suffix}", std::process::id()))
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| ScenarioError::io(dir, e))?;
        }
    }
    let tmp = temp_path(path, "");
    let res = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        Ok(())
    })();
    if let Err(e) = res {
        let _ = std::fs::remove_file(&tmp);
        return Err(ScenarioError::io(path, e));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        ScenarioError::io(path, e)
    })
}

/// Creates the output folder.
pub fn ensure_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| ScenarioError::io(dir, e))
}

/// A float as CSV text: the shortest round-trip representation (`NaN`, `inf` kept readable).
#[inline]
pub fn num(x: f64) -> String {
    format!("{x:?}")
}

fn push_row(out: &mut String, vals: &[f64]) {
    for (i, v) in vals.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push_str(&num(*v));
    }
    out.push('\n');
}

/// states.csv text of `samples`. A (mu, eps) that the projection could not determine (NaN)
/// is written as an empty field, never as `NaN` (the run's summary counts such samples).
pub fn states_csv(samples: &[Sample]) -> String {
    let mut o = String::with_capacity(samples.len() * 200 + 100);
    o.push_str(STATES_HEADER);
    o.push('\n');
    for s in samples {
        o.push_str(&num(s.t));
        for v in [s.mu, s.eps] {
            o.push(',');
            if v.is_finite() {
                o.push_str(&num(v));
            }
        }
        o.push(',');
        push_row(
            &mut o,
            &[
                s.peak_kappa,
                s.s_peak,
                s.tip_x,
                s.tip_y,
                s.kinetic,
                s.elastic,
                s.muscle,
                s.dissipated,
                s.muscle_work,
            ],
        );
    }
    o
}

/// curvature.csv text of the run's snapshots.
pub fn curvature_csv(run: &ModelRun) -> String {
    let mut o = String::new();
    o.push_str(CURVATURE_HEADER);
    o.push('\n');
    for snap in &run.snapshots {
        for (s, k) in snap.s_kappa.iter().zip(&snap.kappa) {
            push_row(&mut o, &[snap.t, *s, *k]);
        }
    }
    o
}

/// shape.csv text of the run's snapshots.
pub fn shape_csv(run: &ModelRun) -> String {
    let mut o = String::new();
    o.push_str(SHAPE_HEADER);
    o.push('\n');
    for snap in &run.snapshots {
        for ((s, x), y) in snap.s_shape.iter().zip(&snap.x).zip(&snap.y) {
            push_row(&mut o, &[snap.t, *s, *x, *y]);
        }
    }
    o
}

/// summary.json of a run (interface.md keys, plus model-specific extras).
pub fn summary_json(run: &ModelRun, output_seconds: f64) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    m.insert("model".into(), run.model.id().into());
    m.insert("scenario".into(), run.scenario.clone().into());
    m.insert("t_end".into(), json_num(run.t_end));
    m.insert("t_reached".into(), json_num(run.t_reached));
    m.insert("stop_reason".into(), run.stop.id().into());
    m.insert("stop_detail".into(), run.stop.detail().into());
    m.insert("steps".into(), run.stats.steps.into());
    m.insert("wall_seconds".into(), json_num(run.stats.wall_seconds));
    m.insert(
        "projection_seconds".into(),
        json_num(run.projection_seconds),
    );
    m.insert("output_seconds".into(), json_num(output_seconds));
    m.insert("max_peak_kappa".into(), json_num(run.max_peak_kappa()));
    m.insert("samples".into(), run.samples.len().into());
    for (k, v) in &run.extra {
        m.insert(k.clone(), v.clone());
    }
    serde_json::Value::Object(m)
}

/// A float as JSON (null when not finite).
pub fn json_num(x: f64) -> serde_json::Value {
    serde_json::Number::from_f64(x)
        .map(serde_json::Value::Number)
        .unwrap_or(serde_json::Value::Null)
}

/// Pretty JSON bytes with a trailing newline.
pub fn json_bytes(v: &serde_json::Value) -> Vec<u8> {
    let mut b = serde_json::to_vec_pretty(v).unwrap_or_default();
    b.push(b'\n');
    b
}

/// What [`write_run_dir`] writes besides the CSV and JSON files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WriteOptions {
    /// SVG figures (shape, curvature, states; needs the `figures` feature).
    pub figures: bool,
    /// PNG beside each SVG (needs the `png` feature).
    pub png: bool,
}

/// alpha(t) [m] of the scenario's activation at the run's sample times, if it has one.
pub fn alpha_series(sc: &Scenario, run: &ModelRun) -> Option<Vec<(f64, f64)>> {
    sc.activation.as_ref()?;
    Some(
        run.samples
            .iter()
            .filter_map(|s| sc.alpha(s.t).map(|a| (s.t, a)))
            .collect(),
    )
}

/// Writes a model folder: `states.csv`, `curvature.csv`, `shape.csv`, the resolved
/// `scenario.toml` it ran, figures if asked, and `summary.json` last (with the output time,
/// which is also returned [s]).
pub fn write_run_dir(dir: &Path, sc: &Scenario, run: &ModelRun, opts: WriteOptions) -> Result<f64> {
    let t0 = Instant::now();
    ensure_dir(dir)?;
    write_atomic(&dir.join("states.csv"), states_csv(&run.samples).as_bytes())?;
    write_atomic(&dir.join("curvature.csv"), curvature_csv(run).as_bytes())?;
    write_atomic(&dir.join("shape.csv"), shape_csv(run).as_bytes())?;
    write_atomic(&dir.join("scenario.toml"), sc.to_toml().as_bytes())?;
    if opts.figures {
        write_run_figures(dir, sc, run, opts.png)?;
    }
    let secs = t0.elapsed().as_secs_f64();
    write_atomic(
        &dir.join("summary.json"),
        &json_bytes(&summary_json(run, secs)),
    )?;
    Ok(secs)
}

#[cfg(feature = "figures")]
fn write_run_figures(dir: &Path, sc: &Scenario, run: &ModelRun, png: bool) -> Result<()> {
    crate::figures::write_run_figures(dir, sc, run, png)
}

#[cfg(not(feature = "figures"))]
fn write_run_figures(_dir: &Path, _sc: &Scenario, _run: &ModelRun, _png: bool) -> Result<()> {
    Err(ScenarioError::Failed(
        "figures need the `figures` feature of the scenario crate".into(),
    ))
}

/// Names bendprop writes into an output folder; a folder holding only these (and hidden
/// temporary files) is an earlier output that [`Staging`] may replace as a whole.
pub const KNOWN_OUTPUTS: &[&str] = &[
    "states.csv",
    "curvature.csv",
    "shape.csv",
    "summary.json",
    "scenario.toml",
    "comparison.json",
    "phase.csv",
    "fit.csv",
    "work_precision.csv",
    "controls.csv",
    "iterations.csv",
    "arm.gif",
    "rom",
    "full",
];

fn is_known_output(name: &str) -> bool {
    name.starts_with('.')
        || KNOWN_OUTPUTS.contains(&name)
        || name.ends_with(".svg")
        || name.ends_with(".png")
}

/// True when process `pid` runs (Linux `/proc`; elsewhere every process counts as running).
fn alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    !proc.is_dir() || proc.join(pid.to_string()).exists()
}

/// A whole output folder written into a hidden sibling and renamed into place at
/// [`Staging::commit`], so that a folder is always one run's complete output: never a new
/// `states.csv` beside an old `summary.json`, never a half-written file, and a kill at any
/// moment leaves either the earlier folder or the new one.
///
/// Policy for an existing `dir`: an empty folder or an earlier bendprop output (only names of
/// [`KNOWN_OUTPUTS`], figures and hidden temporaries) is replaced as a whole — files of the
/// earlier run that this one does not write are removed; a folder holding anything else, or
/// a file, is refused (before any computation, by [`Staging::begin`]). Stale temporaries of
/// killed runs into the same folder are removed.
#[derive(Debug)]
pub struct Staging {
    target: PathBuf,
    tmp: PathBuf,
    done: bool,
}

impl Staging {
    /// Checks that `dir` can be written (its parent created and writable, `dir` absent, empty
    /// or an earlier output) and creates the hidden staging folder beside it. Errors name the
    /// path: an existing file, a folder with foreign files, an unwritable parent.
    pub fn begin(dir: &Path) -> Result<Staging> {
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .filter(|n| n != "." && n != "..")
            .ok_or_else(|| {
                ScenarioError::field(
                    "--out",
                    format!(
                        "`{}` names no folder of its own; give e.g. out/run1",
                        dir.display()
                    ),
                )
            })?;
        let parent = match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if dir.exists() {
            if !dir.is_dir() {
                return Err(ScenarioError::field(
                    "--out",
                    format!("`{}` exists and is not a folder", dir.display()),
                ));
            }
            let rd = std::fs::read_dir(dir).map_err(|e| ScenarioError::io(dir, e))?;
            for entry in rd.flatten() {
                let n = entry.file_name().to_string_lossy().to_string();
                if !is_known_output(&n) {
                    return Err(ScenarioError::field(
                        "--out",
                        format!(
                            "`{}` holds `{n}`, which bendprop did not write; choose a new or empty folder (an earlier bendprop output there would be replaced as a whole)",
                            dir.display()
                        ),
                    ));
                }
            }
        }
        std::fs::create_dir_all(&parent).map_err(|e| {
            ScenarioError::field(
                "--out",
                format!("cannot create `{}`: {e}", parent.display()),
            )
        })?;
        // Stale staging folders of killed runs into the same folder.
        if let Ok(rd) = std::fs::read_dir(&parent) {
            let prefix = format!(".{name}.tmp-");
            let old = format!(".{name}.old-");
            for e in rd.flatten() {
                let n = e.file_name().to_string_lossy().to_string();
                let pid = n
                    .strip_prefix(&prefix)
                    .or_else(|| n.strip_prefix(&old))
                    .and_then(|p| p.parse::<u32>().ok());
                if let Some(pid) = pid {
                    if pid != std::process::id() && !alive(pid) {
                        let _ = std::fs::remove_dir_all(e.path());
                    }
                }
            }
        }
        let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&tmp);
        std::fs::create_dir(&tmp).map_err(|e| {
            ScenarioError::field(
                "--out",
                format!("cannot write in `{}`: {e}", parent.display()),
            )
        })?;
        Ok(Staging {
            target: dir.to_path_buf(),
            tmp,
            done: false,
        })
    }

    /// Where to write the folder's contents.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// The final folder.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves the staged folder into place (replacing an earlier output as a whole).
    pub fn commit(mut self) -> Result<()> {
        let t = &self.target;
        if t.exists() {
            let old = self.tmp.with_file_name(format!(
                ".{}.old-{}",
                t.file_name()
                    .map(|n| n.to_string_lossy())
                    .unwrap_or_default(),
                std::process::id()
            ));
            let _ = std::fs::remove_dir_all(&old);
            std::fs::rename(t, &old).map_err(|e| ScenarioError::io(t, e))?;
            if let Err(e) = std::fs::rename(&self.tmp, t) {
                let _ = std::fs::rename(&old, t);
                return Err(ScenarioError::io(t, e));
            }
            let _ = std::fs::remove_dir_all(&old);
        } else {
            std::fs::rename(&self.tmp, t).map_err(|e| ScenarioError::io(t, e))?;
        }
        self.done = true;
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

#[cfg(test)]
mod staging_tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let p =
            std::env::temp_dir().join(format!("bendprop-staging-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        p
    }

    #[test]
    fn a_folder_is_replaced_as_a_whole_and_foreign_folders_are_refused() {
        let root = scratch("replace");
        let out = root.join("run");
        // First run.
        let st = Staging::begin(&out).unwrap();
        std::fs::write(st.path().join("states.csv"), "a").unwrap();
        std::fs::write(st.path().join("phase.csv"), "old").unwrap();
        st.commit().unwrap();
        // Second run replaces it: its states.csv, and no phase.csv of the first.
        let st = Staging::begin(&out).unwrap();
        std::fs::write(st.path().join("states.csv"), "b").unwrap();
        st.commit().unwrap();
        assert_eq!(
            std::fs::read_to_string(out.join("states.csv")).unwrap(),
            "b"
        );
        assert!(!out.join("phase.csv").exists());
        // Nothing staged is left beside it.
        let names: Vec<String> = std::fs::read_dir(&root)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        assert_eq!(names, vec!["run".to_string()]);
        // A folder with a foreign file, a file, and "." are refused.
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        let e = Staging::begin(&out).unwrap_err().to_string();
        assert!(e.contains("notes.txt"), "{e}");
        let f = root.join("file");
        std::fs::write(&f, "x").unwrap();
        assert!(Staging::begin(&f)
            .unwrap_err()
            .to_string()
            .contains("not a folder"));
        assert!(Staging::begin(Path::new(".")).is_err());
        // An abandoned staging (dropped without commit) leaves nothing.
        let st = Staging::begin(&root.join("other")).unwrap();
        let tmp = st.path().to_path_buf();
        drop(st);
        assert!(!tmp.exists() && !root.join("other").exists());
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn a_failed_projection_is_an_empty_field_never_nan() {
        let ok = crate::run::Sample {
            t: 0.001,
            mu: 0.04,
            eps: 90.0,
            ..Default::default()
        };
        let failed = crate::run::Sample {
            t: 0.002,
            mu: f64::NAN,
            eps: f64::NAN,
            ..Default::default()
        };
        let text = states_csv(&[ok, failed]);
        let rows: Vec<&str> = text.lines().collect();
        assert_eq!(
            rows[1],
            "0.001,0.04,90.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0"
        );
        assert_eq!(rows[2], "0.002,,,0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0");
        assert!(!text.contains("NaN"));
    }

    #[test]
    fn stale_staging_folders_of_dead_processes_are_removed() {
        let root = scratch("stale");
        // PID 0 never names a user process (and /proc/0 does not exist).
        let stale = root.join(".run.tmp-4000000000");
        std::fs::create_dir_all(&stale).unwrap();
        std::fs::write(stale.join("states.csv"), "partial").unwrap();
        let st = Staging::begin(&root.join("run")).unwrap();
        if Path::new("/proc").is_dir() {
            assert!(!stale.exists());
        }
        st.commit().unwrap();
        let _ = std::fs::remove_dir_all(&root);
    }
}
