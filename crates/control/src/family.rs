//! Parametrised stiffening waves: the control families.
//!
//! Every family is the paper's wave u(s, t) = beta(t) / (1 + exp(a (s - alpha(t)))) with
//! alpha and beta as [`drag_muscle::Schedule`]s, so every control is a
//! [`drag_muscle::StiffeningWave`]: it runs unchanged in the ROM and the full rod, and the
//! scenario TOML carries it (`kind = "table"`, `"affine"`, `"constant"`, `"bell"`).
//!
//! | family | parameters p | alpha(t) [m] | beta(t) [-] |
//! |---|---|---|---|
//! | `pwl` | A_0..A_{K-1}, B_0..B_{K-1} | piecewise linear through (t_k, A_k) | piecewise linear through (t_k, B_k) |
//! | `constant` | alpha0, v0, beta0 | alpha0 + v0 t | beta0 |
//! | `bell` | alpha0, v_peak, t_peak, width, beta0 | alpha0 + v_peak int_0^t exp(-(tau - t_peak)^2 / (2 width^2)) dtau | beta0 |
//!
//! The optimisers see the feasible set through [`Controls::feasible_set`]: the pwl family is
//! optimised in z = (A_0, A_1 - A_0, ..., A_{K-1} - A_{K-2}, B_0, ..., B_{K-1}), where the
//! bounds are a box (0 <= A_0 <= alpha_max, 0 <= A_k - A_{k-1} <= v_max (t_k - t_{k-1}),
//! 0 <= B_k <= 1) plus one half-space (A_{K-1} = sum of the alpha entries of z <= alpha_max);
//! the other families are optimised in p with a box. See [`FeasibleSet::project`].

use crate::error::{ControlError, Result};
use drag_muscle::activation::PAPER_STEEPNESS;
use drag_muscle::{Schedule, StiffeningWave};
use std::f64::consts::{PI, SQRT_2};

/// Which family and its fixed structure (the knot times of `pwl`).
#[derive(Debug, Clone, PartialEq)]
pub enum Family {
    /// Piecewise-linear alpha and beta on the same K knot times [s] (strictly increasing).
    Pwl {
        /// Knot times t_0 < ... < t_{K-1} [s].
        knots: Vec<f64>,
    },
    /// The constant-speed wave alpha = alpha0 + v0 t, beta = beta0 (the control map's wave
    /// for alpha0 = 0).
    Constant,
    /// A bell-shaped front speed ([`Schedule::Bell`]) with constant beta.
    Bell,
}

impl Family {
    /// The family id: `pwl`, `constant`, `bell`.
    pub fn id(&self) -> &'static str {
        match self {
            Family::Pwl { .. } => "pwl",
            Family::Constant => "constant",
            Family::Bell => "bell",
        }
    }

    /// `K` knots uniform over [0, horizon] (K >= 2, horizon > 0 finite).
    pub fn pwl_uniform(k: usize, horizon: f64) -> Result<Family> {
        if !(2..=200).contains(&k) {
            return Err(ControlError::bad(
                "knots",
                format!("need 2 to 200 knots, got {k}"),
            ));
        }
        if !(horizon.is_finite() && horizon > 0.0) {
            return Err(ControlError::bad(
                "horizon",
                format!("need a finite horizon > 0 s, got {horizon}"),
            ));
        }
        let knots = (0..k)
            .map(|i| horizon * i as f64 / (k - 1) as f64)
            .collect();
        Ok(Family::Pwl { knots })
    }

    /// The family named `id` (`pwl` with `k` knots uniform over [0, horizon], `constant`,
    /// `bell`).
    pub fn from_id(id: &str, k: usize, horizon: f64) -> Result<Family> {
        match id {
            "pwl" => Family::pwl_uniform(k, horizon),
            "constant" => Ok(Family::Constant),
            "bell" => Ok(Family::Bell),
            other => Err(ControlError::bad(
                "family",
                format!("unknown family `{other}` (pwl, constant, bell)"),
            )),
        }
    }

    /// Number of parameters P (2K, 3, 5).
    pub fn n_params(&self) -> usize {
        match self {
            Family::Pwl { knots } => 2 * knots.len(),
            Family::Constant => 3,
            Family::Bell => 5,
        }
    }

    /// Parameter names, e.g. `alpha_3`, `beta_0`, `v0`.
    pub fn param_names(&self) -> Vec<String> {
        match self {
            Family::Pwl { knots } => (0..knots.len())
                .map(|k| format!("alpha_{k}"))
                .chain((0..knots.len()).map(|k| format!("beta_{k}")))
                .collect(),
            Family::Constant => vec!["alpha0".into(), "v0".into(), "beta0".into()],
            Family::Bell => vec![
                "alpha0".into(),
                "v_peak".into(),
                "t_peak".into(),
                "width".into(),
                "beta0".into(),
            ],
        }
    }
}

/// The bounds of the controls (interface.md defaults: front speed in [0, 1] m/s, alpha in
/// [0, L0 + 0.05 m], beta in [0, 1]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Largest front speed v_max [m/s].
    pub v_max: f64,
    /// Largest front position alpha_max [m] (pwl: alpha(t); constant and bell: alpha0).
    pub alpha_max: f64,
    /// Control horizon T [s] (bell: t_peak in [0, T], width in [T / 100, T]).
    pub horizon: f64,
}

impl Limits {
    /// The defaults for an arm of length `length` [m] over `horizon` [s]: v_max = 1 m/s,
    /// alpha_max = length + 0.05 m.
    pub fn defaults(length: f64, horizon: f64) -> Self {
        Self {
            v_max: 1.0,
            alpha_max: length + 0.05,
            horizon,
        }
    }

    /// Finite positive values.
    pub fn validate(&self) -> Result<()> {
        for (f, v) in [
            ("v_max", self.v_max),
            ("alpha_max", self.alpha_max),
            ("horizon", self.horizon),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ControlError::bad(
                    f,
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// A control: a family and its parameter vector p, and the wave's steepness a [1/m].
#[derive(Debug, Clone, PartialEq)]
pub struct Controls {
    /// The family.
    pub family: Family,
    /// Its parameters (see the module table; SI units).
    pub p: Vec<f64>,
    /// Steepness a [1/m] of the wave's front (paper: 200).
    pub steepness: f64,
}

/// d(alpha, alpha', beta, beta')/dp_j at one time: one `[f64; 4]` per parameter.
pub type InputDerivative = [f64; 4];

impl Controls {
    /// A control of `family` with parameters `p` (length checked, values finite, pwl knots
    /// strictly increasing, bell width > 0) and the paper's steepness.
    pub fn new(family: Family, p: Vec<f64>) -> Result<Self> {
        let c = Self {
            family,
            p,
            steepness: PAPER_STEEPNESS,
        };
        c.validate()?;
        Ok(c)
    }

    /// See [`Controls::new`].
    pub fn validate(&self) -> Result<()> {
        let n = self.family.n_params();
        if self.p.len() != n {
            return Err(ControlError::bad(
                "p",
                format!(
                    "family {} needs {n} parameters, got {}",
                    self.family.id(),
                    self.p.len()
                ),
            ));
        }
        if let Some(i) = self.p.iter().position(|v| !v.is_finite()) {
            return Err(ControlError::bad(
                self.family.param_names()[i].clone(),
                format!("not finite: {}", self.p[i]),
            ));
        }
        if let Family::Pwl { knots } = &self.family {
            if knots.len() < 2 || knots.windows(2).any(|w| !(w[1] > w[0])) {
                return Err(ControlError::bad(
                    "knots",
                    format!("need >= 2 strictly increasing knot times, got {knots:?}"),
                ));
            }
        }
        if let Family::Bell = self.family {
            if !(self.p[3] > 0.0) {
                return Err(ControlError::bad(
                    "width",
                    format!("bell width must be > 0 s, got {}", self.p[3]),
                ));
            }
        }
        if !(self.steepness.is_finite() && self.steepness >= 0.0) {
            return Err(ControlError::bad(
                "steepness",
                format!("must be finite and >= 0, got {}", self.steepness),
            ));
        }
        Ok(())
    }

    /// The control as the paper's stiffening wave (validated by drag-muscle).
    pub fn wave(&self) -> Result<StiffeningWave> {
        let (alpha, beta) = match &self.family {
            Family::Pwl { knots } => {
                let k = knots.len();
                (
                    Schedule::Table {
                        t: knots.clone(),
                        value: self.p[..k].to_vec(),
                    },
                    Schedule::Table {
                        t: knots.clone(),
                        value: self.p[k..].to_vec(),
                    },
                )
            }
            Family::Constant => (
                Schedule::Affine {
                    intercept: self.p[0],
                    slope: self.p[1],
                },
                Schedule::Constant { value: self.p[2] },
            ),
            Family::Bell => (
                Schedule::Bell {
                    start: self.p[0],
                    peak_rate: self.p[1],
                    peak_time: self.p[2],
                    width: self.p[3],
                },
                Schedule::Constant { value: self.p[4] },
            ),
        };
        Ok(StiffeningWave::new(alpha, beta, self.steepness)?)
    }

    /// Times where alpha or beta has a kink (the pwl knots; none for the smooth families):
    /// the integrators land on them.
    pub fn breakpoints(&self) -> Vec<f64> {
        match &self.family {
            Family::Pwl { knots } => knots.clone(),
            _ => Vec::new(),
        }
    }

    /// (alpha, alpha', beta, beta') at t, exactly as the wave's schedules evaluate them (beta
    /// unclamped).
    pub fn inputs(&self, t: f64) -> [f64; 4] {
        match self.wave() {
            Ok(w) => [
                w.alpha.eval(t),
                w.alpha.rate(t),
                w.beta.eval(t),
                w.beta.rate(t),
            ],
            Err(_) => [f64::NAN; 4],
        }
    }

    /// d(alpha(t), alpha'(t), beta(t), beta'(t))/dp_j into `out[j]` (length P), the derivative
    /// of what [`drag_muscle::Schedule::eval`] and [`drag_muscle::Schedule::rate`] compute
    /// (pwl: the hat functions of t's segment, one-sided at the knots as the table's rate is;
    /// bell: the closed forms in the module docs of [`crate::family`]).
    pub fn input_derivative(&self, t: f64, out: &mut [InputDerivative]) {
        for o in out.iter_mut() {
            *o = [0.0; 4];
        }
        match &self.family {
            Family::Pwl { knots } => {
                let k = knots.len();
                let (i, w, rate_on) = segment(knots, t);
                // Value: (1 - w) at i - 1 and w at i; rate: -1/dt, 1/dt when inside.
                let dt = knots[i] - knots[i - 1];
                let (rv0, rv1) = if rate_on {
                    (-1.0 / dt, 1.0 / dt)
                } else {
                    (0.0, 0.0)
                };
                out[i - 1][0] = 1.0 - w;
                out[i][0] = w;
                out[i - 1][1] = rv0;
                out[i][1] = rv1;
                out[k + i - 1][2] = 1.0 - w;
                out[k + i][2] = w;
                out[k + i - 1][3] = rv0;
                out[k + i][3] = rv1;
            }
            Family::Constant => {
                out[0] = [1.0, 0.0, 0.0, 0.0];
                out[1] = [t, 1.0, 0.0, 0.0];
                out[2] = [0.0, 0.0, 1.0, 0.0];
            }
            Family::Bell => {
                let (vp, tp, wd) = (self.p[1], self.p[2], self.p[3]);
                let z1 = (t - tp) / wd;
                let z0 = -tp / wd;
                let g1 = (-0.5 * z1 * z1).exp();
                let g0 = (-0.5 * z0 * z0).exp();
                let erfsum = libm::erf(z1 / SQRT_2) - libm::erf(z0 / SQRT_2);
                let c = (0.5 * PI).sqrt();
                // alpha - alpha0 = v_p w c [erf(z1/sqrt2) - erf(z0/sqrt2)] = v_p int_0^t G.
                let int_g = wd * c * erfsum;
                // int_0^t G (tau - tp)^2 / w^3 dtau = -z1 G1 + z0 G0 + c erfsum.
                let int_gz2 = -z1 * g1 + z0 * g0 + c * erfsum;
                out[0] = [1.0, 0.0, 0.0, 0.0];
                out[1] = [int_g, g1, 0.0, 0.0];
                out[2] = [vp * (g0 - g1), vp * g1 * z1 / wd, 0.0, 0.0];
                out[3] = [vp * int_gz2, vp * g1 * z1 * z1 / wd, 0.0, 0.0];
                out[4] = [0.0, 0.0, 1.0, 0.0];
            }
        }
    }

    /// A characteristic size of each parameter (its unit's natural scale on an arm of length
    /// `length` [m] over `horizon` [s]): scales the sensitivities' absolute tolerance and the
    /// optimisers' finite-difference checks.
    pub fn param_scales(&self, length: f64, horizon: f64) -> Vec<f64> {
        match &self.family {
            Family::Pwl { knots } => {
                let k = knots.len();
                (0..2 * k)
                    .map(|j| if j < k { length } else { 1.0 })
                    .collect()
            }
            Family::Constant => vec![length, length / horizon, 1.0],
            Family::Bell => vec![length, length / horizon, horizon, horizon, 1.0],
        }
    }

    /// The control of `family` closest to a given wave (the scenario's, as a starting
    /// point): pwl samples alpha and beta at the knots; constant takes alpha(0), alpha'(0),
    /// beta(0); bell puts its peak at horizon / 2 with width horizon / 4 and the same travel
    /// alpha(T) - alpha(0). Without a wave: alpha = 0.5 L0 t / T, beta = 0.5. The result is
    /// projected onto the feasible set of `lim`.
    pub fn from_wave(
        family: Family,
        wave: Option<&StiffeningWave>,
        length: f64,
        lim: &Limits,
    ) -> Result<Controls> {
        let t_end = lim.horizon;
        let alpha = |t: f64| wave.map_or(0.5 * length * t / t_end, |w| w.alpha.eval(t));
        let rate = |t: f64| wave.map_or(0.5 * length / t_end, |w| w.alpha.rate(t));
        let beta = |t: f64| wave.map_or(0.5, |w| w.beta.eval(t).clamp(0.0, 1.0));
        let p = match &family {
            Family::Pwl { knots } => knots
                .iter()
                .map(|&t| alpha(t))
                .chain(knots.iter().map(|&t| beta(t)))
                .collect(),
            Family::Constant => vec![alpha(0.0), rate(0.0), beta(0.0)],
            Family::Bell => {
                let w = 0.25 * t_end;
                let travel = (alpha(t_end) - alpha(0.0)).max(0.0);
                // int_0^T G = w sqrt(pi/2) [erf(T/2 / (sqrt2 w)) * 2].
                let int_g = w * (0.5 * PI).sqrt() * 2.0 * libm::erf(0.5 * t_end / (SQRT_2 * w));
                vec![alpha(0.0), travel / int_g, 0.5 * t_end, w, beta(0.0)]
            }
        };
        let mut c = Controls {
            family,
            p,
            steepness: wave.map_or(PAPER_STEEPNESS, |w| w.steepness),
        };
        let set = c.feasible_set(lim);
        c = c.with_z(&set.project(&c.to_z()));
        c.validate()?;
        Ok(c)
    }

    /// The feasible set of the optimisers in their variables z (see the module docs and
    /// [`FeasibleSet`]).
    pub fn feasible_set(&self, lim: &Limits) -> FeasibleSet {
        match &self.family {
            Family::Pwl { knots } => {
                let k = knots.len();
                let mut lo = vec![0.0; 2 * k];
                let mut hi = vec![0.0; 2 * k];
                hi[0] = lim.alpha_max;
                for j in 1..k {
                    hi[j] = lim.v_max * (knots[j] - knots[j - 1]);
                }
                for j in k..2 * k {
                    lo[j] = 0.0;
                    hi[j] = 1.0;
                }
                FeasibleSet {
                    lower: lo,
                    upper: hi,
                    sum_cap: Some((k, lim.alpha_max)),
                }
            }
            Family::Constant => FeasibleSet {
                lower: vec![0.0, 0.0, 0.0],
                upper: vec![lim.alpha_max, lim.v_max, 1.0],
                sum_cap: None,
            },
            Family::Bell => FeasibleSet {
                lower: vec![0.0, 0.0, 0.0, lim.horizon / 100.0, 0.0],
                upper: vec![lim.alpha_max, lim.v_max, lim.horizon, lim.horizon, 1.0],
                sum_cap: None,
            },
        }
    }

    /// The optimiser's variables z of this control (pwl: increments of alpha; otherwise p).
    pub fn to_z(&self) -> Vec<f64> {
        match &self.family {
            Family::Pwl { knots } => {
                let k = knots.len();
                let mut z = self.p.clone();
                for j in (1..k).rev() {
                    z[j] = self.p[j] - self.p[j - 1];
                }
                z
            }
            _ => self.p.clone(),
        }
    }

    /// The control of variables z (the inverse of [`Controls::to_z`]).
    pub fn with_z(&self, z: &[f64]) -> Controls {
        let mut c = self.clone();
        c.p = z.to_vec();
        if let Family::Pwl { knots } = &self.family {
            for j in 1..knots.len() {
                c.p[j] = c.p[j - 1] + z[j];
            }
        }
        c
    }

    /// dp/dz applied to a row vector: given g_p = dF/dp, returns dF/dz (pwl: suffix sums over
    /// the alpha entries, dF/dz_j = sum_{k >= j} dF/dA_k; otherwise the identity).
    pub fn grad_p_to_z(&self, gp: &[f64]) -> Vec<f64> {
        let mut g = gp.to_vec();
        if let Family::Pwl { knots } = &self.family {
            for j in (0..knots.len() - 1).rev() {
                g[j] += g[j + 1];
            }
        }
        g
    }
}

/// The segment of t among the knots: (i, w, rate_on) with t between knots[i - 1] and
/// knots[i] at fraction w (clamped to [0, 1]: constant extrapolation), and whether the
/// table's rate is the segment's slope there (t_0 <= t < t_{K-1}), as
/// [`drag_muscle::Schedule`] evaluates a table.
fn segment(knots: &[f64], t: f64) -> (usize, f64, bool) {
    let n = knots.len();
    if t <= knots[0] {
        return (1, 0.0, t >= knots[0]);
    }
    if t >= knots[n - 1] {
        return (n - 1, 1.0, false);
    }
    let i = knots.partition_point(|&x| x <= t).clamp(1, n - 1);
    let w = (t - knots[i - 1]) / (knots[i] - knots[i - 1]);
    (i, w, true)
}

/// The feasible set of the optimisers: a box lower <= z <= upper and, optionally, one
/// half-space sum_{j < m} z_j <= cap (`sum_cap = Some((m, cap))`: the pwl front's end
/// position A_{K-1} <= alpha_max).
#[derive(Debug, Clone, PartialEq)]
pub struct FeasibleSet {
    /// Lower bounds (equal to `upper` for a fixed variable).
    pub lower: Vec<f64>,
    /// Upper bounds.
    pub upper: Vec<f64>,
    /// The half-space over the first m variables, if any.
    pub sum_cap: Option<(usize, f64)>,
}

impl FeasibleSet {
    /// Fixes variable j at `value` (lower = upper = value).
    pub fn fix(&mut self, j: usize, value: f64) {
        if j < self.lower.len() {
            self.lower[j] = value;
            self.upper[j] = value;
        }
    }

    /// The Euclidean projection onto the set: clamp(z - lambda a, lower, upper), a the
    /// indicator of the capped variables, lambda >= 0 the smallest value that meets the cap
    /// (found by bisection on the monotone sum; lambda = 0 when the clamp alone is feasible).
    pub fn project(&self, z: &[f64]) -> Vec<f64> {
        let clampv = |lam: f64, m: usize| -> Vec<f64> {
            z.iter()
                .enumerate()
                .map(|(j, &v)| {
                    let shift = if j < m { lam } else { 0.0 };
                    (v - shift).clamp(self.lower[j], self.upper[j].max(self.lower[j]))
                })
                .collect()
        };
        let Some((m, cap)) = self.sum_cap else {
            return clampv(0.0, 0);
        };
        let sum = |x: &[f64]| x[..m].iter().sum::<f64>();
        let x0 = clampv(0.0, m);
        if sum(&x0) <= cap {
            return x0;
        }
        let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
        while sum(&clampv(hi, m)) > cap && hi < 1e12 {
            hi *= 2.0;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if sum(&clampv(mid, m)) > cap {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-16 * hi.max(1.0) {
                break;
            }
        }
        clampv(hi, m)
    }

    /// Whether z lies in the set (to `tol` in each bound).
    pub fn contains(&self, z: &[f64], tol: f64) -> bool {
        let boxed = z
            .iter()
            .zip(self.lower.iter().zip(&self.upper))
            .all(|(&v, (&l, &u))| v >= l - tol && v <= u + tol);
        boxed
            && self
                .sum_cap
                .is_none_or(|(m, cap)| z[..m].iter().sum::<f64>() <= cap + tol)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pwl_derivative_matches_differences_of_the_schedules() {
        let fam = Family::pwl_uniform(5, 1.0).unwrap();
        let p = vec![0.02, 0.05, 0.09, 0.12, 0.2, 0.3, 0.5, 0.4, 0.9, 1.0];
        let c = Controls::new(fam, p).unwrap();
        let mut d = vec![[0.0; 4]; 10];
        for &t in &[0.0, 0.1, 0.25, 0.3, 0.77, 0.999] {
            c.input_derivative(t, &mut d);
            for j in 0..10 {
                let h = 1e-6;
                let mut cp = c.clone();
                cp.p[j] += h;
                let mut cm = c.clone();
                cm.p[j] -= h;
                let (a, b) = (cp.inputs(t), cm.inputs(t));
                for r in 0..4 {
                    let fd = (a[r] - b[r]) / (2.0 * h);
                    assert!(
                        (fd - d[j][r]).abs() < 1e-8,
                        "t {t} j {j} r {r}: {fd} vs {}",
                        d[j][r]
                    );
                }
            }
        }
    }

    #[test]
    fn bell_derivative_matches_differences_of_the_schedule() {
        let c = Controls::new(Family::Bell, vec![0.03, 0.4, 0.35, 0.12, 0.6]).unwrap();
        let mut d = vec![[0.0; 4]; 5];
        for &t in &[0.0, 0.1, 0.35, 0.6, 1.2] {
            c.input_derivative(t, &mut d);
            for j in 0..5 {
                let h = 1e-6 * c.p[j].abs().max(1e-3);
                let mut cp = c.clone();
                cp.p[j] += h;
                let mut cm = c.clone();
                cm.p[j] -= h;
                let (a, b) = (cp.inputs(t), cm.inputs(t));
                for r in 0..4 {
                    let fd = (a[r] - b[r]) / (2.0 * h);
                    let scale = fd.abs().max(d[j][r].abs()).max(1e-3);
                    assert!(
                        (fd - d[j][r]).abs() < 1e-7 * scale,
                        "t {t} j {j} r {r}: {fd} vs {}",
                        d[j][r]
                    );
                }
            }
        }
    }

    #[test]
    fn z_round_trip_and_projection() {
        let fam = Family::pwl_uniform(4, 1.2).unwrap();
        let c = Controls::new(fam, vec![0.01, 0.05, 0.1, 0.2, 0.5, 0.5, 0.6, 0.7]).unwrap();
        let z = c.to_z();
        let back = c.with_z(&z);
        for (a, b) in back.p.iter().zip(&c.p) {
            assert!((a - b).abs() < 1e-15);
        }
        let lim = Limits::defaults(0.2, 1.2);
        let set = c.feasible_set(&lim);
        // Increments past v_max dt and an end beyond alpha_max are projected back.
        let wild = vec![0.3, 0.9, -0.1, 0.9, 1.5, -2.0, 0.5, 0.5];
        let pz = set.project(&wild);
        assert!(set.contains(&pz, 1e-12), "{pz:?}");
        let end: f64 = pz[..4].iter().sum();
        assert!((end - lim.alpha_max).abs() < 1e-12, "cap active: {end}");
        // A feasible point is its own projection.
        assert_eq!(set.project(&z), z);
    }
}
