//! Target trajectories (t, mu, eps) with optional weights: the CSV file of `control track` and
//! `control mpc` (header `t,mu,eps`, optional `w_mu,w_eps`), validated.

use crate::error::{ControlError, Result};
use scenario::csv::Table;
use scenario::ScenarioError;
use std::path::Path;

/// A target trajectory: strictly increasing times [s], mu [m], eps [1/m] and weights.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// Times [s], strictly increasing, >= 0.
    pub t: Vec<f64>,
    /// Bend position mu [m].
    pub mu: Vec<f64>,
    /// Bend sharpness eps [1/m], > 0.
    pub eps: Vec<f64>,
    /// Weights of the mu residuals [1/m^2] (None: dimensionless residuals, mu / L0).
    pub w_mu: Option<Vec<f64>>,
    /// Weights of the eps residuals [m^2] (None: eps / mean target eps).
    pub w_eps: Option<Vec<f64>>,
}

impl Target {
    /// A target without weights, validated ([`Target::validate`] with an infinite horizon).
    pub fn new(t: Vec<f64>, mu: Vec<f64>, eps: Vec<f64>) -> Result<Self> {
        let tg = Self {
            t,
            mu,
            eps,
            w_mu: None,
            w_eps: None,
        };
        tg.validate(f64::INFINITY)?;
        Ok(tg)
    }

    /// Checks equal lengths, at least one row, finite values, t >= 0 strictly increasing,
    /// t <= horizon, eps > 0, both weight columns or neither, weights finite and >= 0.
    pub fn validate(&self, horizon: f64) -> Result<()> {
        let n = self.t.len();
        if n == 0 {
            return Err(ControlError::bad("target", "no rows"));
        }
        if self.mu.len() != n || self.eps.len() != n {
            return Err(ControlError::bad("target", "columns of unequal length"));
        }
        for i in 0..n {
            let (t, mu, eps) = (self.t[i], self.mu[i], self.eps[i]);
            if !(t.is_finite() && mu.is_finite() && eps.is_finite()) {
                return Err(ControlError::bad(
                    "target",
                    format!("row {i}: non-finite value (t {t}, mu {mu}, eps {eps})"),
                ));
            }
            if t < 0.0 {
                return Err(ControlError::bad("t", format!("row {i}: t = {t} < 0")));
            }
            if i > 0 && !(t > self.t[i - 1]) {
                return Err(ControlError::bad(
                    "t",
                    format!(
                        "row {i}: times must increase strictly ({} then {t})",
                        self.t[i - 1]
                    ),
                ));
            }
            if t > horizon {
                return Err(ControlError::bad(
                    "t",
                    format!("row {i}: t = {t} s is past the horizon {horizon} s"),
                ));
            }
            if !(eps > 0.0) {
                return Err(ControlError::bad(
                    "eps",
                    format!("row {i}: eps = {eps} must be > 0"),
                ));
            }
        }
        if self.w_mu.is_some() != self.w_eps.is_some() {
            return Err(ControlError::bad(
                "target",
                "give both weight columns w_mu and w_eps, or neither",
            ));
        }
        for (name, w) in [("w_mu", &self.w_mu), ("w_eps", &self.w_eps)] {
            if let Some(w) = w {
                if w.len() != n {
                    return Err(ControlError::bad(name, "column of unequal length"));
                }
                if let Some(i) = w.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
                    return Err(ControlError::bad(
                        name,
                        format!("row {i}: weight {} must be finite and >= 0", w[i]),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Reads a target CSV (header `t,mu,eps`, optional `w_mu,w_eps`; both weight columns or
    /// none). Errors name the file, line and column (scenario's CSV reader), then the
    /// checks of [`Target::validate`] against `horizon` with the file's line numbers.
    pub fn read(path: &Path, horizon: f64) -> std::result::Result<Self, ScenarioError> {
        let tab = Table::read(path)?;
        let ct = tab.require("t")?;
        let cm = tab.require("mu")?;
        let ce = tab.require("eps")?;
        let wm = tab.index("w_mu");
        let we = tab.index("w_eps");
        if wm.is_some() != we.is_some() {
            return Err(tab.err(
                0,
                None,
                "give both weight columns w_mu and w_eps, or neither",
            ));
        }
        let mut tg = Target {
            t: Vec::new(),
            mu: Vec::new(),
            eps: Vec::new(),
            w_mu: wm.map(|_| Vec::new()),
            w_eps: we.map(|_| Vec::new()),
        };
        if tab.rows.is_empty() {
            return Err(tab.err(0, None, "no data rows"));
        }
        for r in 0..tab.rows.len() {
            let t = tab.num(r, ct)?;
            let mu = tab.num(r, cm)?;
            let eps = tab.num(r, ce)?;
            if t < 0.0 {
                return Err(tab.err(r, Some(ct), format!("t = {t} < 0")));
            }
            if let Some(&prev) = tg.t.last() {
                if !(t > prev) {
                    return Err(tab.err(
                        r,
                        Some(ct),
                        format!("times must increase strictly ({prev} then {t})"),
                    ));
                }
            }
            if t > horizon {
                return Err(tab.err(
                    r,
                    Some(ct),
                    format!("t = {t} s is past the horizon {horizon} s"),
                ));
            }
            if !(eps > 0.0) {
                return Err(tab.err(r, Some(ce), format!("eps = {eps} must be > 0")));
            }
            tg.t.push(t);
            tg.mu.push(mu);
            tg.eps.push(eps);
            for (c, col) in [(wm, &mut tg.w_mu), (we, &mut tg.w_eps)] {
                if let (Some(c), Some(col)) = (c, col.as_mut()) {
                    let w = tab.num(r, c)?;
                    if w < 0.0 {
                        return Err(tab.err(r, Some(c), format!("weight {w} < 0")));
                    }
                    col.push(w);
                }
            }
        }
        tg.validate(horizon)
            .map_err(|e| ScenarioError::input(Some(path), None, None, e.to_string()))?;
        Ok(tg)
    }

    /// The residual factors: r_mu,k = c_mu,k (mu_k - target), r_eps,k = c_eps,k (eps_k -
    /// target), c = sqrt(w) with weights, else 1/L0 and 1/mean(target eps).
    pub fn factors(&self, length: f64) -> (Vec<f64>, Vec<f64>) {
        let n = self.t.len();
        match (&self.w_mu, &self.w_eps) {
            (Some(a), Some(b)) => (
                a.iter().map(|w| w.sqrt()).collect(),
                b.iter().map(|w| w.sqrt()).collect(),
            ),
            _ => {
                let mean = self.eps.iter().sum::<f64>() / n as f64;
                (vec![1.0 / length; n], vec![1.0 / mean; n])
            }
        }
    }

    /// The target as CSV text (header `t,mu,eps`).
    pub fn to_csv(&self) -> String {
        let mut s = String::from("t,mu,eps\n");
        for i in 0..self.t.len() {
            s.push_str(&format!(
                "{},{},{}\n",
                scenario::write::num(self.t[i]),
                scenario::write::num(self.mu[i]),
                scenario::write::num(self.eps[i])
            ));
        }
        s
    }
}
