//! Muscle activation u(s, t) in [0, 1] and the paper's stiffening wave (eq. stiffening_wave):
//!
//! u(s, t) = beta(t) (1 - 1 / (1 + exp(-a (s - alpha(t))))) = beta(t) / (1 + exp(a (s - alpha(t))))
//!
//! with front position alpha(t) [m], magnitude beta(t) [-] and steepness a [1/m] (paper: 200).
//!
//! Models do not evaluate a law node by node: they hold an [`ActivationLaw`] (none, the
//! built-in wave, or any user [`Activation`]) and sample it at their fixed nodes through a
//! [`NodeActivation`], which precomputes what does not change in time. For the wave that is
//! exp(a (s_j - c_k)) at each node s_j for a reference point c_k within 600 / a of it, so one
//! exp per reference point and time gives u and du/dt at every node exactly, for any steepness
//! up to [`MAX_STEEPNESS`] (one reference point, c = 0, for the paper's a L0 = 40).

use crate::error::LawError;
use rod_core::error::{finite, non_negative, positive};
use rod_core::RodError;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// A distributed activation u(s, t) in [0, 1].
///
/// Required: [`Activation::u`] and [`Activation::du_dt`]. Optional:
/// [`Activation::eval_nodes`] (batched evaluation, default: the two pointwise methods per
/// node) and [`Activation::breakpoints`] (times where u is not smooth in t, so that an
/// integrator can land on them; default: none). Any implementation runs in both models
/// (through [`ActivationLaw::custom`]).
pub trait Activation: Send + Sync {
    /// u(s, t) [-] at arc length s [m] and time t [s].
    fn u(&self, s: f64, t: f64) -> f64;
    /// du/dt(s, t) [1/s] (the rate that makes the muscle work dV^r/dt at fixed q).
    fn du_dt(&self, s: f64, t: f64) -> f64;
    /// u(s_j, t) and du/dt(s_j, t) for every node: `u[j]`, `du[j]` for j < min of the three
    /// lengths. Default: [`Activation::u`] and [`Activation::du_dt`] per node.
    fn eval_nodes(&self, s: &[f64], t: f64, u: &mut [f64], du: &mut [f64]) {
        for ((&x, u), du) in s.iter().zip(u.iter_mut()).zip(du.iter_mut()) {
            *u = self.u(x, t);
            *du = self.du_dt(x, t);
        }
    }
    /// Times [s] at which u or du/dt has a kink or a jump in t (the knots of a table
    /// schedule), increasing. Default: none.
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }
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
    /// A bell-shaped rate: df/dt = peak_rate exp(-(t - peak_time)^2 / (2 width^2)), f(0) =
    /// start, so f(t) = start + peak_rate width sqrt(pi/2) [erf((t - peak_time) / (sqrt 2
    /// width)) + erf(peak_time / (sqrt 2 width))]. For alpha(t): a front whose speed rises and
    /// falls like the bend velocity profiles reported in octopus reaching (paper Sec. V).
    Bell {
        /// f(0) [unit].
        start: f64,
        /// Largest rate [unit/s], reached at `peak_time`.
        peak_rate: f64,
        /// Time of the largest rate [s].
        peak_time: f64,
        /// Width (standard deviation) of the bell [s], > 0.
        width: f64,
    },
}

impl Schedule {
    /// f(t).
    pub fn eval(&self, t: f64) -> f64 {
        match self {
            Schedule::Constant { value } => *value,
            Schedule::Affine { intercept, slope } => intercept + slope * t,
            Schedule::Bell {
                start,
                peak_rate,
                peak_time,
                width,
            } => {
                let r = std::f64::consts::SQRT_2 * width;
                let scale = peak_rate * width * (0.5 * std::f64::consts::PI).sqrt();
                start + scale * (libm::erf((t - peak_time) / r) + libm::erf(peak_time / r))
            }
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
            Schedule::Bell {
                peak_rate,
                peak_time,
                width,
                ..
            } => {
                let z = (t - peak_time) / width;
                peak_rate * (-0.5 * z * z).exp()
            }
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

    /// Times where the schedule's rate jumps (the inner and end knots of a table; none for the
    /// smooth kinds), increasing.
    pub fn kinks(&self) -> Vec<f64> {
        match self {
            Schedule::Table { t, .. } => t.clone(),
            _ => Vec::new(),
        }
    }

    /// Checks finiteness, and for a table equal lengths, at least one point and strictly
    /// increasing times, and for a bell a positive width.
    pub fn validate(&self, field: &'static str) -> Result<(), LawError> {
        match self {
            Schedule::Constant { value } => {
                finite(field, *value)?;
            }
            Schedule::Bell {
                start,
                peak_rate,
                peak_time,
                width,
            } => {
                finite(field, *start)?;
                finite(field, *peak_rate)?;
                finite(field, *peak_time)?;
                positive(field, *width)?;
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

/// Largest steepness a [1/m] that validation accepts: a front 1 um wide. [`NodeActivation`]
/// represents any steepness up to it exactly (one reference point per 1200 / a of arc length).
pub const MAX_STEEPNESS: f64 = 1e6;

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

    /// See [`StiffeningWave::new`]; the steepness must lie in [0, [`MAX_STEEPNESS`]].
    pub fn validate(&self) -> Result<(), LawError> {
        self.alpha.validate("alpha")?;
        self.beta.validate("beta")?;
        non_negative("steepness", self.steepness)?;
        if self.steepness > MAX_STEEPNESS {
            return Err(RodError::OutOfRange {
                field: "steepness",
                value: self.steepness,
                range: "[0, 1e6] 1/m (a front narrower than 1 um is not representable)",
            }
            .into());
        }
        Ok(())
    }

    /// The per-time factors of the wave at time t [s] (see [`WaveSnapshot`]).
    #[inline]
    pub fn snapshot(&self, t: f64) -> WaveSnapshot {
        let braw = self.beta.eval(t);
        let dbeta = if (0.0..=1.0).contains(&braw) {
            self.beta.rate(t)
        } else {
            0.0
        };
        WaveSnapshot {
            alpha: self.alpha.eval(t),
            beta: braw.clamp(0.0, 1.0),
            dbeta,
            a_dalpha: self.steepness * self.alpha.rate(t),
        }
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

/// The factors of the stiffening wave that depend only on time, from
/// [`StiffeningWave::snapshot`]: with f = 1 / (1 + exp(a (s - alpha))),
/// u = beta f and du/dt = dbeta f + beta (a dalpha/dt) f (1 - f) ([`WaveSnapshot::u_du`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WaveSnapshot {
    /// Front position alpha(t) [m].
    pub alpha: f64,
    /// Magnitude beta(t) clamped into [0, 1] [-].
    pub beta: f64,
    /// dbeta/dt [1/s] (0 where beta is clamped).
    pub dbeta: f64,
    /// a dalpha/dt [1/s].
    pub a_dalpha: f64,
}

impl WaveSnapshot {
    /// (u, du/dt) from e = exp(a (s - alpha)) >= 0 (+inf ahead of a far front gives f = 0):
    /// f = 1 / (1 + e), u = beta f, du/dt = dbeta f + beta a alpha' f (1 - f). The one formula
    /// both models' node loops use. e must not be NaN; [`WaveNodes::exp_at`] never is (see
    /// [`NodeActivation`]), so the loops carry no guard.
    #[inline(always)]
    pub fn u_du_from_exp(&self, e: f64) -> (f64, f64) {
        let f = 1.0 / (1.0 + e);
        (
            self.beta * f,
            self.dbeta * f + self.beta * self.a_dalpha * f * (1.0 - f),
        )
    }
}

impl Activation for StiffeningWave {
    #[inline]
    fn u(&self, s: f64, t: f64) -> f64 {
        let x = self.steepness * (s - self.alpha.eval(t));
        self.magnitude(t) * Self::switch(x)
    }

    fn breakpoints(&self) -> Vec<f64> {
        let mut b = self.alpha.kinks();
        b.extend(self.beta.kinks());
        b.sort_by(f64::total_cmp);
        b.dedup();
        b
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

/// The activation a model runs with: none, the paper's stiffening wave (the fast path of both
/// models), or any user law.
///
/// ```
/// use drag_muscle::{Activation, ActivationLaw, StiffeningWave};
/// struct Uniform(f64);
/// impl Activation for Uniform {
///     fn u(&self, _s: f64, _t: f64) -> f64 { self.0 }
///     fn du_dt(&self, _s: f64, _t: f64) -> f64 { 0.0 }
/// }
/// let custom = ActivationLaw::custom(Uniform(0.3));
/// assert_eq!(custom.u(0.1, 2.0), 0.3);
/// let wave = ActivationLaw::from(StiffeningWave::paper_bend_propagation(0.2));
/// assert!(wave.as_wave().is_some());
/// ```
#[derive(Clone, Default)]
pub enum ActivationLaw {
    /// u = 0.
    #[default]
    None,
    /// The stiffening wave u = beta(t) / (1 + exp(a (s - alpha(t)))).
    Wave(StiffeningWave),
    /// Any activation (evaluated through [`Activation::eval_nodes`] at each stage: the slow
    /// path).
    Custom(Arc<dyn Activation>),
}

impl std::fmt::Debug for ActivationLaw {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ActivationLaw::None => write!(f, "ActivationLaw::None"),
            ActivationLaw::Wave(w) => f.debug_tuple("ActivationLaw::Wave").field(w).finish(),
            ActivationLaw::Custom(_) => write!(f, "ActivationLaw::Custom(..)"),
        }
    }
}

impl PartialEq for ActivationLaw {
    /// Equal kinds with equal waves; two custom laws are equal only when they are the same
    /// object.
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (ActivationLaw::None, ActivationLaw::None) => true,
            (ActivationLaw::Wave(a), ActivationLaw::Wave(b)) => a == b,
            (ActivationLaw::Custom(a), ActivationLaw::Custom(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}

impl From<StiffeningWave> for ActivationLaw {
    fn from(w: StiffeningWave) -> Self {
        ActivationLaw::Wave(w)
    }
}

impl From<Option<StiffeningWave>> for ActivationLaw {
    fn from(w: Option<StiffeningWave>) -> Self {
        w.map_or(ActivationLaw::None, ActivationLaw::Wave)
    }
}

impl From<Arc<dyn Activation>> for ActivationLaw {
    fn from(a: Arc<dyn Activation>) -> Self {
        ActivationLaw::Custom(a)
    }
}

impl ActivationLaw {
    /// Any user law.
    pub fn custom(a: impl Activation + 'static) -> Self {
        ActivationLaw::Custom(Arc::new(a))
    }

    /// True for u = 0.
    pub fn is_none(&self) -> bool {
        matches!(self, ActivationLaw::None)
    }

    /// The wave, if this is one.
    pub fn as_wave(&self) -> Option<&StiffeningWave> {
        match self {
            ActivationLaw::Wave(w) => Some(w),
            _ => None,
        }
    }

    /// Validates a wave ([`StiffeningWave::validate`]); none and custom laws are accepted as
    /// they are.
    pub fn validate(&self) -> Result<(), LawError> {
        match self {
            ActivationLaw::Wave(w) => w.validate(),
            _ => Ok(()),
        }
    }
}

impl Activation for ActivationLaw {
    fn u(&self, s: f64, t: f64) -> f64 {
        match self {
            ActivationLaw::None => 0.0,
            ActivationLaw::Wave(w) => w.u(s, t),
            ActivationLaw::Custom(a) => a.u(s, t),
        }
    }
    fn du_dt(&self, s: f64, t: f64) -> f64 {
        match self {
            ActivationLaw::None => 0.0,
            ActivationLaw::Wave(w) => w.du_dt(s, t),
            ActivationLaw::Custom(a) => a.du_dt(s, t),
        }
    }
    fn eval_nodes(&self, s: &[f64], t: f64, u: &mut [f64], du: &mut [f64]) {
        match self {
            ActivationLaw::None => {
                u.iter_mut().for_each(|x| *x = 0.0);
                du.iter_mut().for_each(|x| *x = 0.0);
            }
            ActivationLaw::Wave(w) => w.eval_nodes(s, t, u, du),
            ActivationLaw::Custom(a) => a.eval_nodes(s, t, u, du),
        }
    }
    fn breakpoints(&self) -> Vec<f64> {
        match self {
            ActivationLaw::None => Vec::new(),
            ActivationLaw::Wave(w) => w.breakpoints(),
            ActivationLaw::Custom(a) => a.breakpoints(),
        }
    }
}

/// Half-width bound R of the wave cache: |a (s_j - c_k)| <= R for every node and its reference
/// point, so exp(+-R) is far inside f64's range and the products stay exact (see
/// [`NodeActivation`]).
const CACHE_HALF_RANGE: f64 = 600.0;
/// A single reference point c = 0 serves while a max|s_j| <= this (exp(700) = 1e304).
const CACHE_SINGLE_RANGE: f64 = 700.0;

/// The wave's time-independent part at a fixed set of nodes.
#[derive(Debug, Clone, PartialEq)]
struct WaveCache {
    steepness: f64,
    /// Reference points c_k [m].
    refs: Vec<f64>,
    /// exp(a (s_j - c_k(j))) per node.
    e_node: Vec<f64>,
    /// k(j) per node.
    ref_of: Vec<usize>,
    /// exp(a (c_k - alpha(t))) per reference point (scratch).
    g: Vec<f64>,
}

impl WaveCache {
    /// Every node its own reference point: e_node = 1, one exp per node and time.
    fn per_node(steepness: f64, s: &[f64]) -> Self {
        Self {
            steepness,
            refs: s.to_vec(),
            e_node: vec![1.0; s.len()],
            ref_of: (0..s.len()).collect(),
            g: vec![0.0; s.len()],
        }
    }

    fn new(steepness: f64, s: &[f64]) -> Self {
        let a = steepness;
        let smax = s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let (refs, ref_of): (Vec<f64>, Vec<usize>) = if a * smax <= CACHE_SINGLE_RANGE {
            (vec![0.0], vec![0; s.len()])
        } else {
            let lo = s.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = s.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let span = (hi - lo).max(0.0);
            let m = ((a * span) / (2.0 * CACHE_HALF_RANGE)).ceil().max(1.0);
            if m > s.len() as f64 {
                // More bins than nodes (a front narrow against a huge arm): one reference
                // point per node, c_j = s_j (exact, and no allocation sized by a L).
                return Self::per_node(steepness, s);
            }
            let m = m as usize;
            let width = span / m as f64;
            let refs = (0..m).map(|k| lo + (k as f64 + 0.5) * width).collect();
            let ref_of = s
                .iter()
                .map(|&x| {
                    if width > 0.0 {
                        (((x - lo) / width) as usize).min(m - 1)
                    } else {
                        0
                    }
                })
                .collect();
            (refs, ref_of)
        };
        let e_node = s
            .iter()
            .zip(&ref_of)
            .map(|(&x, &k)| {
                if refs[k] == 0.0 {
                    (a * x).exp()
                } else {
                    (a * (x - refs[k])).exp()
                }
            })
            .collect();
        let g = vec![0.0; refs.len()];
        Self {
            steepness,
            refs,
            e_node,
            ref_of,
            g,
        }
    }
}

/// Exactly what the wave's node loops need at one time: the snapshot and exp(a (s_j -
/// alpha(t))) for node j as the product `e_node[j] * g[ref_of[j]]` (see [`NodeActivation`]).
#[derive(Debug, Clone, Copy)]
pub struct WaveNodes<'a> {
    /// The per-time factors.
    pub snap: WaveSnapshot,
    /// exp(a (s_j - c_k(j))) per node.
    pub e_node: &'a [f64],
    /// Reference point of each node.
    pub ref_of: &'a [usize],
    /// exp(a (c_k - alpha(t))) per reference point.
    pub g: &'a [f64],
}

impl WaveNodes<'_> {
    /// exp(a (s_j - alpha(t))) at node j (+inf ahead of a front far away, 0 behind it; never
    /// NaN).
    #[inline(always)]
    pub fn exp_at(&self, j: usize) -> f64 {
        self.e_node[j] * self.g[self.ref_of[j]]
    }
}

/// An [`ActivationLaw`] sampled at a fixed set of nodes s_j [m] (a model's quadrature nodes,
/// element centres or internal nodes, in whatever order the model keeps them).
///
/// For the stiffening wave, exp(a (s_j - alpha)) = exp(a (s_j - c_k)) exp(a (c_k - alpha)) with
/// reference points c_k chosen so that |a (s_j - c_k)| <= 600 (one point, c = 0, when
/// a max|s_j| <= 700, e.g. the paper's a = 200 1/m on L0 = 0.2 m): the first factor is cached
/// per node, the second costs one exp per reference point and time. Either factor may
/// overflow to +inf or underflow to 0 only when the other is within e^600 of 1, where the true
/// exponent is beyond +-100 and the switching value is exactly 0 or 1 in f64: so the product
/// gives u and du/dt to round-off for every steepness up to [`MAX_STEEPNESS`], never NaN.
/// Custom laws go through [`Activation::eval_nodes`].
///
/// ```
/// use drag_muscle::{Activation, ActivationLaw, NodeActivation, Schedule, StiffeningWave};
/// let wave = StiffeningWave::new(
///     Schedule::Affine { intercept: 0.1, slope: 0.05 },
///     Schedule::Constant { value: 0.5 },
///     4000.0,
/// ).unwrap();
/// let s = [0.0, 0.05, 0.1, 0.15, 0.2];
/// let mut na = NodeActivation::new(ActivationLaw::from(wave.clone()), &s);
/// let (u, du) = na.sample(1.0);
/// for j in 0..s.len() {
///     assert!((u[j] - wave.u(s[j], 1.0)).abs() < 1e-15);
///     assert!((du[j] - wave.du_dt(s[j], 1.0)).abs() < 1e-9);
/// }
/// ```
#[derive(Debug, Clone)]
pub struct NodeActivation {
    law: ActivationLaw,
    s: Vec<f64>,
    cache: Option<WaveCache>,
    u: Vec<f64>,
    du: Vec<f64>,
    last_t: f64,
}

impl NodeActivation {
    /// The law at the nodes `s` [m].
    pub fn new(law: ActivationLaw, s: &[f64]) -> Self {
        let cache = law.as_wave().map(|w| WaveCache::new(w.steepness, s));
        Self {
            law,
            s: s.to_vec(),
            cache,
            u: vec![0.0; s.len()],
            du: vec![0.0; s.len()],
            last_t: f64::NAN,
        }
    }

    /// The law.
    pub fn law(&self) -> &ActivationLaw {
        &self.law
    }

    /// The nodes [m].
    pub fn nodes(&self) -> &[f64] {
        &self.s
    }

    /// True for u = 0.
    pub fn is_none(&self) -> bool {
        self.law.is_none()
    }

    /// Number of reference points of the wave cache (0 for other laws).
    pub fn reference_points(&self) -> usize {
        self.cache.as_ref().map_or(0, |c| c.refs.len())
    }

    /// The wave's factors at time t [s] for a node loop that forms u and du/dt itself
    /// ([`WaveNodes::exp_at`] and [`WaveSnapshot::u_du_from_exp`]); None unless the law is
    /// the stiffening wave.
    pub fn wave_nodes(&mut self, t: f64) -> Option<WaveNodes<'_>> {
        let ActivationLaw::Wave(w) = &self.law else {
            return None;
        };
        let c = self.cache.as_mut()?;
        let a = c.steepness;
        let alpha = w.alpha.eval(t);
        for (g, &ck) in c.g.iter_mut().zip(&c.refs) {
            *g = if ck == 0.0 {
                (-a * alpha).exp()
            } else {
                (a * (ck - alpha)).exp()
            };
        }
        Some(WaveNodes {
            snap: w.snapshot(t),
            e_node: &c.e_node,
            ref_of: &c.ref_of,
            g: &c.g,
        })
    }

    /// u(s_j, t) and du/dt(s_j, t) [1/s] at every node (no work when `t` is the time of the
    /// last call).
    pub fn sample(&mut self, t: f64) -> (&[f64], &[f64]) {
        if t.to_bits() != self.last_t.to_bits() {
            self.last_t = t;
            self.refill(t);
        }
        (&self.u, &self.du)
    }

    fn refill(&mut self, t: f64) {
        if self.cache.is_some() {
            let (mut u, mut du) = (std::mem::take(&mut self.u), std::mem::take(&mut self.du));
            if let Some(w) = self.wave_nodes(t) {
                for j in 0..u.len() {
                    let (a, b) = w.snap.u_du_from_exp(w.exp_at(j));
                    u[j] = a;
                    du[j] = b;
                }
            }
            self.u = u;
            self.du = du;
            return;
        }
        self.law.eval_nodes(&self.s, t, &mut self.u, &mut self.du);
    }
}

/// Serde form of an [`ActivationLaw`] field: the optional [`StiffeningWave`] table (absent or
/// `null` for none). A custom law cannot be written (serialisation fails with a message);
/// use with `#[serde(default, with = "drag_muscle::activation::serde_law", skip_serializing_if
/// = "ActivationLaw::is_none")]`.
pub mod serde_law {
    use super::{ActivationLaw, StiffeningWave};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Writes none as `None`, the wave as its table; refuses a custom law.
    pub fn serialize<S: Serializer>(law: &ActivationLaw, ser: S) -> Result<S::Ok, S::Error> {
        match law {
            ActivationLaw::None => Option::<StiffeningWave>::None.serialize(ser),
            ActivationLaw::Wave(w) => Some(w).serialize(ser),
            ActivationLaw::Custom(_) => Err(serde::ser::Error::custom(
                "a custom activation law cannot be serialised (only the stiffening wave can)",
            )),
        }
    }

    /// Reads an optional stiffening wave.
    pub fn deserialize<'de, D: Deserializer<'de>>(de: D) -> Result<ActivationLaw, D::Error> {
        Ok(ActivationLaw::from(Option::<StiffeningWave>::deserialize(
            de,
        )?))
    }
}
