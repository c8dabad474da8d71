//! Muscle activation u(s, t) in [0, 1] and the paper's stiffening wave (eq. stiffening_wave):
//!
//! u(s, t) = beta(t) (1 - 1 / (1 + exp(-a (s - alpha(t))))) = beta(t) / (1 + exp(a (s - alpha(t))))
//!
//! with front position alpha(t) [m], magnitude beta(t) [-] and steepness a [1/m] (paper: 200).

use crate::error::LawError;
use rod_core::error::{finite, non_negative};
use serde::{Deserialize, Serialize};

/// A distributed activation u(s, t) in [0, 1].
pub trait Activation: Send + Sync {
    /// u(s, t) [-] at arc length s [m] and time t [s].
    fn u(&self, s: f64, t: f64) -> f64;
    /// du/dt(s, t) [1/s] (the rate that makes the muscle work dV^r/dt at fixed q).
    fn du_dt(&self, s: f64, t: f64) -> f64;
}

/// No activation: u = 0.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct NoActivation;

impl Activation for NoActivation {
    fn u(&self, _s: f64, _t: f64) -> f64 {
        0.0
    }
    fn du_dt(&self, _s: f64, _t: f64) -> f64 {
        0.0
    }
}

/// A scalar function of time: constant, affine a + b t, or a piecewise-linear table (held
/// constant outside its range).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Schedule {
    /// f(t) = value.
    Constant {
        /// The value.
        value: f64,
    },
    /// f(t) = intercept + slope t.
    Affine {
        /// f(0).
        intercept: f64,
        /// df/dt [unit/s].
        slope: f64,
    },
    /// Piecewise-linear interpolation of (t_i, value_i), t strictly increasing; constant
    /// extrapolation.
    Table {
        /// Times [s], strictly increasing.
        t: Vec<f64>,
        /// Values at those times.
        value: Vec<f64>,
    },
}

impl Schedule {
    /// f(t).
    pub fn eval(&self, t: f64) -> f64 {
        match self {
            Schedule::Constant { value } => *value,
            Schedule::Affine { intercept, slope } => intercept + slope * t,
            Schedule::Table { t: ts, value } => {
                // A validated table has equal lengths; an unvalidated one is read up to the
                // shorter of the two (never an out-of-bounds panic).
                let n = ts.len().min(value.len());
                let ts = &ts[..n];
                if n == 0 {
                    return 0.0;
                }
                if t <= ts[0] {
                    return value[0];
                }
                if t >= ts[n - 1] {
                    return value[n - 1];
                }
                let i = ts.partition_point(|&x| x <= t).clamp(1, n - 1);
                let w = (t - ts[i - 1]) / (ts[i] - ts[i - 1]);
                value[i - 1] + w * (value[i] - value[i - 1])
            }
        }
    }

    /// df/dt (the one-sided slope of the segment containing t for a table; 0 outside it).
    pub fn rate(&self, t: f64) -> f64 {
        match self {
            Schedule::Constant { .. } => 0.0,
            Schedule::Affine { slope, .. } => *slope,
            Schedule::Table { t: ts, value } => {
                let n = ts.len().min(value.len());
                let ts = &ts[..n];
                if n < 2 || t < ts[0] || t >= ts[n - 1] {
                    return 0.0;
                }
                let i = ts.partition_point(|&x| x <= t).clamp(1, n - 1);
                (value[i] - value[i - 1]) / (ts[i] - ts[i - 1])
            }
        }
    }

    /// Checks finiteness, and for a table equal lengths, at least one point and strictly
    /// increasing times.
    pub fn validate(&self, field: &'static str) -> Result<(), LawError> {
        match self {
            Schedule::Constant { value } => {
                finite(field, *value)?;
            }
            Schedule::Affine { intercept, slope } => {
                finite(field, *intercept)?;
                finite(field, *slope)?;
            }
            Schedule::Table { t, value } => {
                if t.is_empty() || t.len() != value.len() {
                    return Err(LawError::BadTable {
                        field,
                        reason: format!(
                            "need equally long non-empty t and value, got {} and {}",
                            t.len(),
                            value.len()
                        ),
                    });
                }
                for (i, (a, b)) in t.iter().zip(value).enumerate() {
                    if !a.is_finite() || !b.is_finite() {
                        return Err(LawError::BadTable {
                            field,
                            reason: format!("row {i}: non-finite entry ({a}, {b})"),
                        });
                    }
                }
                for (i, w) in t.windows(2).enumerate() {
                    if w[1] <= w[0] {
                        return Err(LawError::BadTable {
                            field,
                            reason: format!(
                                "times must increase strictly: t[{}] = {} then t[{}] = {}",
                                i,
                                w[0],
                                i + 1,
                                w[1]
                            ),
                        });
                    }
                }
            }
        }
        Ok(())
    }
}

/// The paper's stiffening wave u(s, t) = beta(t) / (1 + exp(a (s - alpha(t)))).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StiffeningWave {
    /// Front position alpha(t) [m].
    pub alpha: Schedule,
    /// Magnitude beta(t) [-]; u is clamped into [0, 1].
    pub beta: Schedule,
    /// Steepness a [1/m] (paper: 200).
    pub steepness: f64,
}

/// The paper's steepness a = 200 1/m.
pub const PAPER_STEEPNESS: f64 = 200.0;

impl StiffeningWave {
    /// Validated constructor: schedules finite and well formed, steepness finite and >= 0.
    pub fn new(alpha: Schedule, beta: Schedule, steepness: f64) -> Result<Self, LawError> {
        let w = Self {
            alpha,
            beta,
            steepness,
        };
        w.validate()?;
        Ok(w)
    }

    /// The paper's bend-propagation wave: alpha = (0.2 + 0.8 t) L0, beta = 0.5, a = 200.
    pub fn paper_bend_propagation(length: f64) -> Self {
        Self {
            alpha: Schedule::Affine {
                intercept: 0.2 * length,
                slope: 0.8 * length,
            },
            beta: Schedule::Constant { value: 0.5 },
            steepness: PAPER_STEEPNESS,
        }
    }

    /// The control-map wave: alpha = v0 t, beta = beta0, a = 200.
    pub fn constant_speed(v0: f64, beta0: f64) -> Self {
        Self {
            alpha: Schedule::Affine {
                intercept: 0.0,
                slope: v0,
            },
            beta: Schedule::Constant { value: beta0 },
            steepness: PAPER_STEEPNESS,
        }
    }

    /// See [`StiffeningWave::new`].
    pub fn validate(&self) -> Result<(), LawError> {
        self.alpha.validate("alpha")?;
        self.beta.validate("beta")?;
        non_negative("steepness", self.steepness)?;
        Ok(())
    }

    /// beta(t) clamped into [0, 1].
    #[inline]
    pub fn magnitude(&self, t: f64) -> f64 {
        self.beta.eval(t).clamp(0.0, 1.0)
    }

    /// The switching profile f(x) = 1 / (1 + exp(x)), x = a (s - alpha), evaluated without
    /// overflow for any x (f -> 0 for x -> +inf, f -> 1 for x -> -inf).
    #[inline]
    pub fn switch(x: f64) -> f64 {
        if x > 0.0 {
            let e = (-x).exp();
            e / (1.0 + e)
        } else {
            1.0 / (1.0 + x.exp())
        }
    }

    /// -f'(x) = f(x) (1 - f(x)) = e^{-|x|} / (1 + e^{-|x|})^2 for f = [`StiffeningWave::switch`],
    /// evaluated without overflow for any x (in [0, 1/4], -> 0 for |x| -> inf).
    #[inline]
    pub fn switch_slope(x: f64) -> f64 {
        let e = (-x.abs()).exp();
        let d = 1.0 + e;
        e / (d * d)
    }
}

impl Activation for StiffeningWave {
    #[inline]
    fn u(&self, s: f64, t: f64) -> f64 {
        let x = self.steepness * (s - self.alpha.eval(t));
        self.magnitude(t) * Self::switch(x)
    }

    /// du/dt = beta' f + beta a alpha' f (1 - f), f = 1/(1 + exp(a (s - alpha))); beta' is 0
    /// where beta is clamped. a f (1 - f) is formed first, so a huge steepness gives 0 away from
    /// the front rather than inf * 0 = NaN.
    #[inline]
    fn du_dt(&self, s: f64, t: f64) -> f64 {
        let x = self.steepness * (s - self.alpha.eval(t));
        let f = Self::switch(x);
        let braw = self.beta.eval(t);
        let db = if (0.0..=1.0).contains(&braw) {
            self.beta.rate(t)
        } else {
            0.0
        };
        let front = self.steepness * Self::switch_slope(x);
        db * f + self.magnitude(t) * self.alpha.rate(t) * front
    }
}
