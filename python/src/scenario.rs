//! `bendprop.Scenario`: every parameter of a run (what `bendprop scenario show` prints), its
//! TOML form, and edits from Python validated with the CLI's messages.

use crate::convert::{fmt_document, to_py, to_toml};
use crate::errors::{input_error, scenario_err};
use bendprop::scenario::{Scenario, BUILTIN_NAMES};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use toml::Value;

/// A complete run description in SI units (s, m, 1/m, kg, N, J): the rod (Table I), drag,
/// damping, muscle, numerics of both models, the initial bend phi(s; mu0, eps0) and the
/// stiffening wave. Immutable: `replace` returns an edited copy.
///
/// >>> sc = Scenario.builtin("bend-propagation")
/// >>> sc2 = sc.replace(damping={"preset": "elastica-octopus"}, t_end=0.5)
/// >>> Scenario.from_toml(sc2.to_toml()) == sc2
/// True
#[pyclass(name = "Scenario", module = "bendprop", frozen)]
#[derive(Clone)]
pub struct PyScenario {
    pub inner: Scenario,
}

/// The scenario of `obj` (a `bendprop.Scenario`, or a built-in name).
pub fn scenario_arg(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    if let Ok(s) = obj.cast::<PyScenario>() {
        return Ok(s.get().inner.clone());
    }
    if let Ok(name) = obj.extract::<String>() {
        return Scenario::builtin(&name).map_err(|e| scenario_err(py, e, false));
    }
    Err(input_error(
        py,
        "scenario",
        "must be a bendprop.Scenario or the name of a built-in scenario",
    ))
}

fn serde_table(py: Python<'_>, sc: &Scenario) -> PyResult<toml::map::Map<String, Value>> {
    match Value::try_from(sc) {
        Ok(Value::Table(t)) => Ok(t),
        _ => Err(input_error(py, "scenario", "cannot be written as TOML")),
    }
}

#[pymethods]
impl PyScenario {
    /// A built-in scenario of the paper: "unfolding", "bend-propagation",
    /// "experiment-case-1", "experiment-case-2" (`Scenario.builtin_names()`).
    /// Raises InputError (field `scenario`) for an unknown name.
    #[staticmethod]
    fn builtin(py: Python<'_>, name: &str) -> PyResult<Self> {
        Scenario::builtin(name)
            .map(|inner| Self { inner })
            .map_err(|e| scenario_err(py, e, false))
    }

    /// The names of the built-in scenarios.
    #[staticmethod]
    fn builtin_names() -> Vec<&'static str> {
        BUILTIN_NAMES.to_vec()
    }

    /// A scenario from TOML text (the schema `bendprop scenario show NAME` prints) or from a
    /// path to such a file (str or os.PathLike). Unknown keys and bad values raise
    /// InputError naming the key (`numerics.rtol`), the line and, for a file, the file.
    #[staticmethod]
    fn from_toml(py: Python<'_>, text_or_path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let load = |p: PathBuf| {
            Scenario::load(&p)
                .map(|inner| Self { inner })
                .map_err(|e| scenario_err(py, e, false))
        };
        if let Ok(text) = text_or_path.extract::<String>() {
            let one_line = !text.contains('\n');
            if one_line && (std::path::Path::new(&text).is_file() || !text.contains('=')) {
                return load(PathBuf::from(text));
            }
            return Scenario::from_toml(&text)
                .map(|inner| Self { inner })
                .map_err(|e| scenario_err(py, e, false));
        }
        match text_or_path.extract::<PathBuf>() {
            Ok(p) => load(p),
            Err(_) => Err(input_error(
                py,
                "text_or_path",
                "must be TOML text or a path to a .toml file",
            )),
        }
    }

    /// The scenario as commented TOML, exactly what `bendprop scenario show` prints; it parses
    /// back to an equal scenario (bit for bit) and runs in `bendprop simulate --config`.
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// The scenario as nested dicts (the TOML tables: rod, drag, damping, muscle, numerics,
    /// initial, activation; top-level keys name, description, t_end [s], output_interval [s],
    /// snapshot_times [s]).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &Value::Table(serde_table(py, &self.inner)?))
    }

    /// An edited copy. Each keyword is a top-level key or a table of the TOML form:
    /// a dict for a table updates the keys it names (a key set to None is removed), any other
    /// value replaces the entry (None removes it: `activation=None` makes the run passive).
    /// Dotted keywords set one key: `replace(**{"numerics.rtol": 1e-8})`. The result is
    /// validated like a TOML file; errors are InputError naming the key.
    ///
    /// >>> sc.replace(damping={"preset": "mass-proportional", "nu": 2.0},
    /// ...            numerics={"n_elements": 50}, activation={"beta": {"kind": "constant", "value": 0.3}})
    ///
    /// Note: `t_end` set here does not trim `snapshot_times` (a snapshot beyond t_end is an
    /// error); `with_t_end(t)` and `simulate(..., t_end=t)` do.
    #[pyo3(signature = (**sections))]
    fn replace(&self, py: Python<'_>, sections: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut root = serde_table(py, &self.inner)?;
        if let Some(kw) = sections {
            for (k, v) in kw.iter() {
                let key: String = k.extract()?;
                let parts: Vec<&str> = key.split('.').collect();
                if parts.len() == 1 {
                    let new = to_toml(py, &v, &key)?;
                    match (root.get_mut(&key), new) {
                        (Some(Value::Table(old)), Some(Value::Table(upd)))
                            if v.cast::<PyDict>().is_ok() =>
                        {
                            for (kk, x) in upd {
                                old.insert(kk, x);
                            }
                            // Keys given as None are removed.
                            let d = v.cast::<PyDict>()?;
                            for (kk, x) in d.iter() {
                                if x.is_none() {
                                    old.remove(&kk.extract::<String>()?);
                                }
                            }
                        }
                        (_, Some(val)) => {
                            root.insert(key, val);
                        }
                        (_, None) => {
                            root.remove(&key);
                        }
                    }
                } else {
                    let mut table = &mut root;
                    for p in &parts[..parts.len() - 1] {
                        table = match table.get_mut(*p) {
                            Some(Value::Table(t)) => t,
                            _ => {
                                return Err(input_error(
                                    py,
                                    &key,
                                    format!("`{p}` is not a table of the scenario"),
                                ))
                            }
                        };
                    }
                    let last = parts[parts.len() - 1].to_string();
                    match to_toml(py, &v, &key)? {
                        Some(val) => {
                            table.insert(last, val);
                        }
                        None => {
                            table.remove(&last);
                        }
                    }
                }
            }
        }
        let text = fmt_document(&root);
        Scenario::from_toml(&text)
            .map(|inner| Self { inner })
            .map_err(|e| scenario_err(py, e, true))
    }

    /// A copy with the horizon t [s] (> 0): snapshot times beyond it are dropped and t is
    /// added as the last snapshot (what `--t-end` does).
    fn with_t_end(&self, py: Python<'_>, t: f64) -> PyResult<Self> {
        let mut inner = self.inner.clone();
        inner.set_t_end(t).map_err(|e| scenario_err(py, e, false))?;
        Ok(Self { inner })
    }

    /// Checks every value (as a TOML file is checked); raises InputError naming the key.
    fn validate(&self, py: Python<'_>) -> PyResult<()> {
        self.inner
            .validate()
            .map_err(|e| scenario_err(py, e, false))
    }

    /// Scenario name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// One-line description.
    #[getter]
    fn description(&self) -> String {
        self.inner.description.clone()
    }

    /// Simulated horizon [s].
    #[getter]
    fn t_end(&self) -> f64 {
        self.inner.t_end
    }

    /// Interval between output samples (rows of `states`) [s].
    #[getter]
    fn output_interval(&self) -> f64 {
        self.inner.output_interval
    }

    /// Times of the curvature/shape snapshots [s].
    #[getter]
    fn snapshot_times(&self) -> Vec<f64> {
        self.inner.snapshot_times.clone()
    }

    /// Arm length L0 [m].
    #[getter]
    fn length(&self) -> f64 {
        self.inner.rod.length
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyScenario>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, t_end={}, damping={:?}, activation={})",
            self.inner.name,
            self.inner.t_end,
            self.inner.damping.preset.id(),
            if self.inner.activation.is_some() {
                "wave"
            } else {
                "none"
            }
        )
    }

    /// Pickling and copying: through the TOML form.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let ctor = slf.get_type().getattr("from_toml")?;
        Ok((ctor, (slf.get().inner.to_toml(),)))
    }
}
