//! A Python callable as an activation law of both models (the slow path).
//!
//! The callable is `u(s, t)` with `s` a float64 numpy array of arc lengths [m] and `t` the
//! time [s]; it returns `u` (an array of the same length, or a scalar for a uniform u) in
//! [0, 1], or a pair `(u, du_dt)` with du/dt [1/s]. The models evaluate an activation once per
//! evaluation time with the whole node array (`Activation::eval_nodes`: the full rod's
//! elements and nodes, the ROM's quadrature nodes), so the callable is called once per stage
//! with all nodes: three times when it returns only u, because du/dt is then taken by central
//! differences (u(t + h) - u(t - h)) / (2 h), h = `fd_step` (default 1e-6 s, error about
//! h^2/6 |d^3u/dt^3| plus 1e-16 |u| / h).
//!
//! A Python exception (or a bad return value) cannot unwind through the integrator: it is
//! stored, the run's cancellation token is set (the run stops at its next step), the
//! remaining evaluations return u = 0, and the caller raises the stored exception.

use crate::errors::input_error;
use bendprop::drag_muscle::Activation;
use bendprop::rod_core::run::CancelToken;
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// What the callable and the run share: the first error, the token to stop the run, the
/// number of calls.
#[derive(Debug, Default)]
pub struct CallbackState {
    error: Mutex<Option<PyErr>>,
    cancel: CancelToken,
    calls: AtomicU64,
}

impl CallbackState {
    /// A state that stops `cancel`'s run on error.
    pub fn new(cancel: CancelToken) -> Arc<Self> {
        Arc::new(Self {
            error: Mutex::new(None),
            cancel,
            calls: AtomicU64::new(0),
        })
    }

    /// The stored error, if any (taken).
    pub fn take_error(&self) -> Option<PyErr> {
        self.error.lock().ok().and_then(|mut e| e.take())
    }

    /// Calls of the Python function so far.
    pub fn calls(&self) -> u64 {
        self.calls.load(Ordering::Relaxed)
    }

    fn failed(&self) -> bool {
        self.error.lock().map(|e| e.is_some()).unwrap_or(true)
    }

    fn fail(&self, e: PyErr) {
        if let Ok(mut slot) = self.error.lock() {
            if slot.is_none() {
                *slot = Some(e);
            }
        }
        self.cancel.cancel();
    }
}

/// A Python callable u(s, t) as a [`bendprop::drag_muscle::Activation`].
pub struct PyActivation {
    func: Py<PyAny>,
    fd_step: f64,
    breakpoints: Vec<f64>,
    state: Arc<CallbackState>,
}

impl PyActivation {
    /// Wraps `func`; `fd_step` [s] > 0 is the central-difference step for du/dt,
    /// `breakpoints` [s] the increasing times where u has a kink in t.
    pub fn new(
        py: Python<'_>,
        func: Py<PyAny>,
        fd_step: f64,
        breakpoints: Vec<f64>,
        state: Arc<CallbackState>,
    ) -> PyResult<Self> {
        if !func.bind(py).is_callable() {
            return Err(input_error(
                py,
                "activation",
                "must be a callable u(s, t) returning u or (u, du_dt)",
            ));
        }
        if !(fd_step.is_finite() && fd_step > 0.0) {
            return Err(input_error(
                py,
                "fd_step",
                format!("must be finite and > 0 s, got {fd_step}"),
            ));
        }
        for (i, w) in breakpoints.windows(2).enumerate() {
            if w[1] <= w[0] || w[1].is_nan() {
                return Err(input_error(
                    py,
                    "breakpoints",
                    format!("times must increase: entry {i} = {} then {}", w[0], w[1]),
                ));
            }
        }
        if let Some(b) = breakpoints.iter().find(|b| !b.is_finite()) {
            return Err(input_error(
                py,
                "breakpoints",
                format!("times must be finite, got {b}"),
            ));
        }
        Ok(Self {
            func,
            fd_step,
            breakpoints,
            state,
        })
    }

    /// One call: u (and du/dt if the callable returned it) at the nodes `s`, time `t`.
    fn call(
        &self,
        py: Python<'_>,
        s: &Bound<'_, PyArray1<f64>>,
        t: f64,
        u: &mut [f64],
        du: Option<&mut [f64]>,
    ) -> PyResult<bool> {
        self.state.calls.fetch_add(1, Ordering::Relaxed);
        let r = self.func.bind(py).call1((s, t))?;
        if let Ok(tup) = r.cast::<PyTuple>() {
            if tup.len() != 2 {
                return Err(input_error(
                    py,
                    "activation",
                    format!(
                        "returned a tuple of {} items; return u or (u, du_dt)",
                        tup.len()
                    ),
                ));
            }
            fill(py, &tup.get_item(0)?, u, "u", t)?;
            if let Some(du) = du {
                fill(py, &tup.get_item(1)?, du, "du_dt", t)?;
            }
            return Ok(true);
        }
        fill(py, &r, u, "u", t)?;
        Ok(false)
    }

    fn eval(
        &self,
        py: Python<'_>,
        s: &[f64],
        t: f64,
        u: &mut [f64],
        du: &mut [f64],
    ) -> PyResult<()> {
        let arr = PyArray1::from_slice(py, s);
        if self.call(py, &arr, t, u, Some(du))? {
            check_u(py, s, u, t)?;
            return Ok(());
        }
        check_u(py, s, u, t)?;
        // du/dt by central differences.
        let h = self.fd_step;
        let mut up = vec![0.0; u.len()];
        let mut um = vec![0.0; u.len()];
        self.call(py, &arr, t + h, &mut up, None)?;
        self.call(py, &arr, t - h, &mut um, None)?;
        for ((d, a), b) in du.iter_mut().zip(&up).zip(&um) {
            *d = (a - b) / (2.0 * h);
        }
        Ok(())
    }
}

/// Copies a returned value (a scalar, broadcast, or an array-like of the node count) into
/// `out`, refusing non-finite values.
fn fill(py: Python<'_>, v: &Bound<'_, PyAny>, out: &mut [f64], what: &str, t: f64) -> PyResult<()> {
    if let Ok(x) = v.extract::<f64>() {
        out.iter_mut().for_each(|o| *o = x);
    } else {
        let np = py.import("numpy")?;
        let a = np.call_method1("asarray", (v, "float64"))?;
        let a = a.cast::<PyArray1<f64>>().map_err(|_| {
            input_error(
                py,
                "activation",
                format!("{what} at t = {t} s must be a scalar or a 1-D array"),
            )
        })?;
        if a.len() != out.len() {
            return Err(input_error(
                py,
                "activation",
                format!(
                    "{what} at t = {t} s has {} values for {} nodes",
                    a.len(),
                    out.len()
                ),
            ));
        }
        let ro = a.readonly();
        match ro.as_slice() {
            Ok(sl) => out.copy_from_slice(sl),
            Err(_) => {
                for (o, x) in out.iter_mut().zip(ro.as_array().iter()) {
                    *o = *x;
                }
            }
        }
    }
    if let Some((i, x)) = out.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(input_error(
            py,
            "activation",
            format!("{what} at t = {t} s, node {i}, is {x} (must be finite)"),
        ));
    }
    Ok(())
}

fn check_u(py: Python<'_>, s: &[f64], u: &[f64], t: f64) -> PyResult<()> {
    if let Some((i, x)) = u
        .iter()
        .enumerate()
        .find(|(_, x)| !(0.0..=1.0).contains(*x))
    {
        return Err(input_error(
            py,
            "activation",
            format!("u(s = {} m, t = {t} s) = {x} is outside [0, 1]", s[i]),
        ));
    }
    Ok(())
}

impl Activation for PyActivation {
    fn u(&self, s: f64, t: f64) -> f64 {
        let (mut u, mut du) = ([0.0], [0.0]);
        self.eval_nodes(&[s], t, &mut u, &mut du);
        u[0]
    }

    fn du_dt(&self, s: f64, t: f64) -> f64 {
        let (mut u, mut du) = ([0.0], [0.0]);
        self.eval_nodes(&[s], t, &mut u, &mut du);
        du[0]
    }

    /// One call of the Python function with every node (three without du/dt).
    fn eval_nodes(&self, s: &[f64], t: f64, u: &mut [f64], du: &mut [f64]) {
        let n = s.len().min(u.len()).min(du.len());
        let (s, u, du) = (&s[..n], &mut u[..n], &mut du[..n]);
        if !self.state.failed() {
            let r = Python::attach(|py| self.eval(py, s, t, u, du));
            match r {
                Ok(()) => return,
                Err(e) => self.state.fail(e),
            }
        }
        u.iter_mut().for_each(|x| *x = 0.0);
        du.iter_mut().for_each(|x| *x = 0.0);
    }

    fn breakpoints(&self) -> Vec<f64> {
        self.breakpoints.clone()
    }
}
