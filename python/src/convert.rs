//! Python values <-> TOML values (the scenario's serde form), and the one-line TOML text of a
//! value (for the document `Scenario.replace` builds and parses back).

use crate::errors::input_error;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use toml::Value;

/// A Python value as TOML (`None` -> `Ok(None)`: remove the key). `key` names the field in
/// errors.
pub fn to_toml(py: Python<'_>, v: &Bound<'_, PyAny>, key: &str) -> PyResult<Option<Value>> {
    if v.is_none() {
        return Ok(None);
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Some(Value::Boolean(v.extract()?)));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v
            .extract()
            .map_err(|_| input_error(py, key, "integer out of range"))?;
        return Ok(Some(Value::Integer(i)));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(Some(Value::Float(v.extract()?)));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Some(Value::String(v.extract()?)));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::map::Map::new();
        for (k, x) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| input_error(py, key, "table keys must be strings"))?;
            let sub = format!("{key}.{k}");
            if let Some(val) = to_toml(py, &x, &sub)? {
                t.insert(k, val);
            }
        }
        return Ok(Some(Value::Table(t)));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for (i, x) in v.try_iter()?.enumerate() {
            let x = x?;
            match to_toml(py, &x, &format!("{key}[{i}]"))? {
                Some(val) => a.push(val),
                None => return Err(input_error(py, key, format!("entry {i} is None"))),
            }
        }
        return Ok(Some(Value::Array(a)));
    }
    // numpy arrays and scalars: through their Python form.
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) {
            return to_toml(py, &plain, key);
        }
    }
    Err(input_error(
        py,
        key,
        format!(
            "a {} cannot be a scenario value (use numbers, strings, lists or dicts)",
            v.get_type().name()?
        ),
    ))
}

/// A TOML value as a Python object (tables as dicts, arrays as lists).
pub fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(f) => f.into_pyobject(py)?.into_any(),
        Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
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

fn fmt_string(s: &str) -> String {
    // serde_json's string escaping is valid TOML basic-string escaping.
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into())
}

/// One value on one line (tables inline), floats in shortest round-trip form.
pub fn fmt_inline(v: &Value) -> String {
    match v {
        Value::String(s) => fmt_string(s),
        Value::Integer(i) => i.to_string(),
        Value::Float(f) => {
            if f.is_nan() {
                "nan".into()
            } else if f.is_infinite() {
                if *f > 0.0 { "inf" } else { "-inf" }.into()
            } else {
                format!("{f:?}")
            }
        }
        Value::Boolean(b) => b.to_string(),
        Value::Datetime(d) => d.to_string(),
        Value::Array(a) => format!(
            "[{}]",
            a.iter().map(fmt_inline).collect::<Vec<_>>().join(", ")
        ),
        Value::Table(t) => format!(
            "{{ {} }}",
            t.iter()
                .map(|(k, x)| format!("{} = {}", fmt_key(k), fmt_inline(x)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A document: the top-level scalars first, then one `[table]` per table with its keys one
/// per line (nested tables inline), so that the parser's errors name `table.key`.
pub fn fmt_document(root: &toml::map::Map<String, Value>) -> String {
    let mut out = String::new();
    for (k, v) in root {
        if !matches!(v, Value::Table(_)) {
            out.push_str(&format!("{} = {}\n", fmt_key(k), fmt_inline(v)));
        }
    }
    for (k, v) in root {
        if let Value::Table(t) = v {
            out.push_str(&format!("\n[{}]\n", fmt_key(k)));
            for (kk, x) in t {
                out.push_str(&format!("{} = {}\n", fmt_key(kk), fmt_inline(x)));
            }
        }
    }
    out
}
