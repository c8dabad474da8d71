//! Least-squares projection of a sampled curvature profile onto a curvature ansatz (the paper's
//! eq. fit-kappa): min_q sum_i w_i (kappa_i - phi(s_i; q))^2.

use crate::error::{FitError, NotABend};
use crate::lm::{self, Bounds, LmOptions, Problem, StopReason};
use crate::samples::Samples;
use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;
use rod_core::ansatz::{
    AffineCurvature, ConstantCurvature, CurvatureAnsatz, Lorentzian, LorentzianGain,
};

/// What the fit needs from an ansatz beyond [`CurvatureAnsatz`]: an automatic initial guess,
/// parameter bounds, and whether the family describes a single bend (which switches on the
/// shape checks of [`project`](fn@crate::project)).
///
/// Every method has a default, so any ansatz becomes fittable with `impl FitAnsatz<N> for
/// MyAnsatz {}` (initial guess q = 0, no bounds, no shape check); pass an explicit initial
/// guess to [`project`](fn@crate::project) when q = 0 is a poor start.
pub trait FitAnsatz<const N: usize>: CurvatureAnsatz<N> {
    /// A starting point for the solver from the samples (default: q = 0).
    fn initial_guess(&self, samples: &Samples) -> [f64; N] {
        let _ = samples;
        [0.0; N]
    }

    /// Box bounds (and log-scale flags) for the parameters (default: unbounded, linear).
    fn bounds(&self, samples: &Samples) -> Bounds<N> {
        let _ = samples;
        Bounds::unbounded()
    }

    /// True for single-bend families (positive, one maximum): [`project`](fn@crate::project) then refuses flat,
    /// non-positive and multi-peak profiles with [`FitError::NotABend`] (default false).
    fn single_bend(&self) -> bool {
        false
    }
}

/// Default bounds of the Lorentzian family on samples spanning [a, b], span l = b - a:
/// mu in [a - l, b + l] (for s in [0, L0]: [-L0, 2 L0]), eps in [0.01 / l, 1e4 / l] on a log
/// scale (a half-width 1/eps from 100 arm lengths down to 1e-4 arm length).
///
/// mu may leave [0, L0]: a bend centred just beyond the base or tip is seen on the arm as a
/// monotone tail, and this is a valid fit; the box only keeps the solver from running to
/// infinity where the problem degenerates. A result on a bound is flagged by
/// [`FitResult::at_bound`].
pub fn lorentz_mu_eps_bounds(samples: &Samples) -> ([f64; 2], [f64; 2]) {
    let a = samples.s()[0];
    let l = samples.span();
    let b = a + l;
    ([a - l, 0.01 / l], [b + l, 1e4 / l])
}

impl FitAnsatz<2> for Lorentzian {
    fn initial_guess(&self, samples: &Samples) -> [f64; 2] {
        let g = lorentz_guess(samples);
        [g.mu, g.eps]
    }

    fn bounds(&self, samples: &Samples) -> Bounds<2> {
        let (lo, hi) = lorentz_mu_eps_bounds(samples);
        Bounds {
            lower: lo,
            upper: hi,
            log: [false, true],
        }
    }

    fn single_bend(&self) -> bool {
        true
    }
}

impl FitAnsatz<3> for LorentzianGain {
    fn initial_guess(&self, samples: &Samples) -> [f64; 3] {
        let g = lorentz_guess(samples);
        [g.mu, g.eps, g.k]
    }

    /// mu and eps as for [`Lorentzian`], k in [1e-6, 1e6] on a log scale.
    fn bounds(&self, samples: &Samples) -> Bounds<3> {
        let (lo, hi) = lorentz_mu_eps_bounds(samples);
        Bounds {
            lower: [lo[0], lo[1], 1e-6],
            upper: [hi[0], hi[1], 1e6],
            log: [false, true, true],
        }
    }

    fn single_bend(&self) -> bool {
        true
    }
}

/// Linear in q: any start converges in one Gauss-Newton step.
impl FitAnsatz<2> for AffineCurvature {}

/// Linear in q: any start converges in one Gauss-Newton step.
impl FitAnsatz<1> for ConstantCurvature {}

/// Initial guess of the Lorentzian parameters read off the profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LorentzGuess {
    /// Bend centre \[m\].
    pub mu: f64,
    /// Bend sharpness [1/m] (1/eps is the half-width at half maximum).
    pub eps: f64,
    /// Gain [-] (peak = k eps).
    pub k: f64,
}

/// Automatic initial guess for phi = k eps / (1 + (eps (s - mu))^2).
///
/// 1/phi = (1 + eps^2 (s - mu)^2) / (k eps) is a parabola in s, so a weighted least-squares
/// parabola A + B x + C x^2 through 1/kappa on the samples around the maximum where kappa
/// exceeds half of it (at least 3 samples) gives, exactly for exact data,
/// mu = vertex, eps = sqrt(C / a), k = 1 / sqrt(a C) with a the vertex value. The weights
/// kappa^4 undo the noise amplification of 1/kappa (var 1/kappa ~ sigma^2 / kappa^4).
/// If the parabola is not convex with a positive vertex, falls back to the peak sample (the
/// first of equal maxima) for mu, the half width at half maximum (linear interpolation) for
/// 1/eps and peak / eps for k.
pub fn lorentz_guess(samples: &Samples) -> LorentzGuess {
    let s = samples.s();
    let kap = samples.kappa();
    let n = s.len();
    let span = samples.span();
    let (imax, kmax) =
        kap.iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |acc, (i, v)| if v > acc.1 { (i, v) } else { acc },
            );
    if kmax.is_nan() || kmax <= 0.0 {
        return LorentzGuess {
            mu: s[0] + 0.5 * span,
            eps: 1.0 / span,
            k: 1.0,
        };
    }
    let half = 0.5 * kmax;
    let (mut l, mut r) = (imax, imax);
    while l > 0 && kap[l - 1] > half {
        l -= 1;
    }
    while r + 1 < n && kap[r + 1] > half {
        r += 1;
    }
    while r - l + 1 < 3 {
        let left = if l > 0 { kap[l - 1] } else { f64::NEG_INFINITY };
        let right = if r + 1 < n {
            kap[r + 1]
        } else {
            f64::NEG_INFINITY
        };
        if left <= 0.0 && right <= 0.0 {
            break;
        }
        if left >= right {
            l -= 1;
        } else {
            r += 1;
        }
    }
    if r - l + 1 >= 3 {
        let sc = s[imax];
        let d = 0.5 * (s[r] - s[l]);
        let mut m = SMatrix::<f64, 3, 3>::zeros();
        let mut rhs = SVector::<f64, 3>::zeros();
        for i in l..=r {
            let x = (s[i] - sc) / d;
            let k2 = kap[i] * kap[i];
            let row = SVector::<f64, 3>::new(k2, k2 * x, k2 * x * x);
            m += row * row.transpose();
            rhs += row * kap[i];
        }
        if let Some(c) = m.cholesky() {
            let p = c.solve(&rhs);
            let (aa, bb, cc) = (p[0], p[1], p[2]);
            if cc > 0.0 {
                let xv = -bb / (2.0 * cc);
                let av = aa - bb * bb / (4.0 * cc);
                let cs = cc / (d * d);
                if av > 0.0 && xv.is_finite() {
                    let g = LorentzGuess {
                        mu: sc + d * xv,
                        eps: (cs / av).sqrt(),
                        k: 1.0 / (av * cs).sqrt(),
                    };
                    if g.mu.is_finite() && g.eps.is_finite() && g.k.is_finite() {
                        return g;
                    }
                }
            }
        }
    }
    // Fallback: half width at half maximum.
    let mut widths = Vec::with_capacity(2);
    if let Some(i) = (0..imax).rev().find(|&i| kap[i] <= half) {
        let t = (half - kap[i]) / (kap[i + 1] - kap[i]);
        widths.push(s[imax] - (s[i] + t * (s[i + 1] - s[i])));
    }
    if let Some(i) = (imax + 1..n).find(|&i| kap[i] <= half) {
        let t = (kap[i - 1] - half) / (kap[i - 1] - kap[i]);
        widths.push(s[i - 1] + t * (s[i] - s[i - 1]) - s[imax]);
    }
    let hw = if widths.is_empty() {
        span
    } else {
        widths.iter().sum::<f64>() / widths.len() as f64
    };
    let eps = 1.0 / hw.max(1e-12 * span);
    LorentzGuess {
        mu: s[imax],
        eps,
        k: kmax / eps,
    }
}

/// Options of [`project`](fn@crate::project).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectOptions {
    /// Solver tolerances.
    pub lm: LmOptions,
    /// Run the single-bend shape checks for single-bend families (default true).
    pub check_shape: bool,
    /// A profile with max |kappa| times the sampled length below this \[rad\] is flat (default
    /// 1e-6 rad).
    pub min_turning: f64,
    /// A local maximum is significant when its prominence exceeds this fraction of the highest
    /// sample (default 0.25).
    pub min_prominence: f64,
    /// The fit must explain at least this fraction of the weighted sum of squares of kappa
    /// (default 0.5).
    pub min_explained: f64,
}

impl Default for ProjectOptions {
    fn default() -> Self {
        Self {
            lm: LmOptions::default(),
            check_shape: true,
            min_turning: 1e-6,
            min_prominence: 0.25,
            min_explained: 0.5,
        }
    }
}

impl ProjectOptions {
    /// Refuses out-of-range options.
    pub fn validate(&self) -> Result<(), FitError> {
        self.lm.validate()?;
        for (field, v) in [
            ("min_turning", self.min_turning),
            ("min_prominence", self.min_prominence),
            ("min_explained", self.min_explained),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(FitError::BadOption {
                    field,
                    value: v,
                    reason: "must be finite and >= 0",
                });
            }
        }
        if self.min_prominence > 1.0 || self.min_explained > 1.0 {
            return Err(FitError::BadOption {
                field: "min_prominence/min_explained",
                value: self.min_prominence.max(self.min_explained),
                reason: "a fraction in [0, 1]",
            });
        }
        Ok(())
    }
}

/// The result of a projection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitResult<const N: usize> {
    /// Fitted parameters, in the order of [`CurvatureAnsatz::names`].
    pub params: [f64; N],
    /// sqrt(sum w r^2 / sum w) [1/m]: the RMS misfit over the arm (for i.i.d. noise of standard
    /// deviation sigma on every sample it estimates sigma (1 - N/n)^(1/2)).
    pub residual_rms: f64,
    /// Levenberg-Marquardt iterations (rejected steps included).
    pub iterations: usize,
    /// True when a tolerance was met (see [`FitResult::stop`]); false means the parameters are
    /// the best found, not a converged minimum.
    pub converged: bool,
    /// Why the solver stopped.
    pub stop: StopReason,
    /// F = 1/2 sum w r^2 [1/m].
    pub cost: f64,
    /// 1 - sum w r^2 / sum w kappa^2: the fraction of the profile's square norm explained.
    pub explained: f64,
    /// Per parameter: on (within 1e-9 of) a bound of the box.
    pub at_bound: [bool; N],
    /// J^T W J at the solution (J = dphi/dq at the samples). With i.i.d. noise of standard
    /// deviation sigma, the linearised covariance of the parameters is
    /// sigma^2 (J^T W J)^-1 (J^T W^2 J) (J^T W J)^-1; see [`parameter_covariance`].
    pub normal_matrix: [[f64; N]; N],
}

struct Projection<'a, A, const N: usize> {
    ansatz: &'a A,
    samples: &'a Samples,
    /// Instruction set the evaluation is compiled for (the best the CPU has; every variant
    /// gives the same bits: the same operations, no fused multiply-add).
    arch: pulp::Arch,
}

/// Points per block of [`Projection::eval`].
const BLOCK: usize = 16;

impl<A: CurvatureAnsatz<N>, const N: usize> Projection<'_, A, N> {
    /// The terms of points `i0..i0 + m` (m <= BLOCK) of the sums of [`Projection::eval`]:
    /// w r^2, (w g_p) r and (w g_p) g_c (c >= p), r = phi - kappa, g = dphi/dq.
    #[inline(always)]
    fn block_terms(
        &self,
        q: &[f64; N],
        i0: usize,
        m: usize,
        fr: &mut [f64; BLOCK],
        gr: &mut [[f64; BLOCK]; N],
        ac: &mut [[[f64; BLOCK]; N]; N],
    ) {
        let s = &self.samples.s()[i0..i0 + m];
        let k = &self.samples.kappa()[i0..i0 + m];
        let w = &self.samples.weights()[i0..i0 + m];
        for l in 0..m {
            let (v, g) = self.ansatz.value_grad(s[l], q);
            let r = v - k[l];
            let wi = w[l];
            fr[l] = wi * r * r;
            for p in 0..N {
                let wg = wi * g[p];
                gr[p][l] = wg * r;
                for c in p..N {
                    ac[p][c][l] = wg * g[c];
                }
            }
        }
    }
}

impl<A: CurvatureAnsatz<N>, const N: usize> Problem<N> for Projection<'_, A, N> {
    /// F = 1/2 sum_i w_i r_i^2, g = J^T W r, J^T W J, summed point by point in index order.
    /// The terms are computed a block of points at a time (a loop that vectorises) and then
    /// added in index order, so the sums are exactly those of the plain loop.
    #[inline]
    fn eval(
        &mut self,
        q: &[f64; N],
        jtj: &mut SMatrix<f64, N, N>,
        g: &mut SVector<f64, N>,
    ) -> Option<f64> {
        let arch = self.arch;
        arch.dispatch(EvalOp {
            proj: self,
            q,
            jtj,
            g,
        })
    }
}

/// [`Projection::eval`] as a [`pulp::WithSimd`] operation: its body is compiled once per
/// instruction set, so that the block loop vectorises with the widest registers.
struct EvalOp<'p, 'a, A, const N: usize> {
    proj: &'p Projection<'a, A, N>,
    q: &'p [f64; N],
    jtj: &'p mut SMatrix<f64, N, N>,
    g: &'p mut SVector<f64, N>,
}

impl<A: CurvatureAnsatz<N>, const N: usize> pulp::WithSimd for EvalOp<'_, '_, A, N> {
    type Output = Option<f64>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Option<f64> {
        self.proj.eval_body(self.q, self.jtj, self.g)
    }
}

impl<A: CurvatureAnsatz<N>, const N: usize> Projection<'_, A, N> {
    #[inline(always)]
    fn eval_body(
        &self,
        q: &[f64; N],
        jtj: &mut SMatrix<f64, N, N>,
        g: &mut SVector<f64, N>,
    ) -> Option<f64> {
        let mut a = [[0.0; N]; N];
        let mut gg = [0.0; N];
        let mut f = 0.0;
        let n = self.samples.len();
        let mut fr = [0.0; BLOCK];
        let mut gr = [[0.0; BLOCK]; N];
        let mut ac = [[[0.0; BLOCK]; N]; N];
        let mut i0 = 0;
        while i0 < n {
            let m = (n - i0).min(BLOCK);
            if m == BLOCK {
                self.block_terms(q, i0, BLOCK, &mut fr, &mut gr, &mut ac);
            } else {
                self.block_terms(q, i0, m, &mut fr, &mut gr, &mut ac);
            }
            for l in 0..m {
                f += fr[l];
                for p in 0..N {
                    gg[p] += gr[p][l];
                    for c in p..N {
                        a[p][c] += ac[p][c][l];
                    }
                }
            }
            i0 += m;
        }
        for p in 0..N {
            g[p] = gg[p];
            for c in p..N {
                jtj[(p, c)] = a[p][c];
                jtj[(c, p)] = a[p][c];
            }
        }
        let f = 0.5 * f;
        f.is_finite().then_some(f)
    }
}

/// Significant local maxima (s, kappa) of a profile: local maxima (the ends included when
/// higher than their neighbour) whose topographic prominence exceeds `min_prominence` times the
/// highest sample.
pub fn significant_peaks(samples: &Samples, min_prominence: f64) -> Vec<(f64, f64)> {
    let s = samples.s();
    let k = samples.kappa();
    let kmax = k.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut out = Vec::new();
    each_significant_peak(k, kmax, min_prominence, |i| {
        out.push((s[i], samples.kappa()[i]));
        true
    });
    out
}

/// Calls `visit(i)` for every significant peak i of `k` (see [`significant_peaks`]), in index
/// order, until it returns false; `kmax` is the largest sample of `k`.
fn each_significant_peak(
    k: &[f64],
    kmax: f64,
    min_prominence: f64,
    mut visit: impl FnMut(usize) -> bool,
) {
    let n = k.len();
    if kmax.is_nan() || kmax <= 0.0 {
        return;
    }
    for i in 0..n {
        let ki = k[i];
        // A local maximum, higher than at least one neighbour: not lower than the left one
        // and higher than the right one inside, higher than the only neighbour at an end.
        let is_max = if i == 0 {
            n > 1 && ki > k[1]
        } else if i + 1 == n {
            ki > k[i - 1]
        } else {
            ki >= k[i - 1] && ki > k[i + 1]
        };
        if !is_max {
            continue;
        }
        // Lowest value on each side before a higher sample (or the end), if any.
        let mut lmin: Option<f64> = None;
        for &kj in k[..i].iter().rev() {
            if kj > ki {
                break;
            }
            lmin = Some(lmin.map_or(kj, |x| x.min(kj)));
        }
        let mut rmin: Option<f64> = None;
        for &kj in &k[i + 1..] {
            if kj > ki {
                break;
            }
            rmin = Some(rmin.map_or(kj, |x| x.min(kj)));
        }
        let base = match (lmin, rmin) {
            (Some(a), Some(b)) => a.max(b),
            (Some(a), None) | (None, Some(a)) => a,
            (None, None) => continue,
        };
        if ki > 0.0 && ki - base >= min_prominence * kmax && !visit(i) {
            return;
        }
    }
}

/// Shape checks of a single-bend profile before fitting.
fn check_single_bend(samples: &Samples, opts: &ProjectOptions) -> Result<(), FitError> {
    let k = samples.kappa();
    // max |kappa| and max kappa in one pass (the samples are finite: plain comparisons).
    let (mut max_abs, mut kmax) = (0.0_f64, f64::NEG_INFINITY);
    for &v in k {
        let a = v.abs();
        if a > max_abs {
            max_abs = a;
        }
        if v > kmax {
            kmax = v;
        }
    }
    let turning = max_abs * samples.span();
    if turning < opts.min_turning {
        return Err(FitError::NotABend(NotABend::Flat {
            max_abs_kappa: max_abs,
            turning,
        }));
    }
    if kmax <= 0.0 {
        return Err(FitError::NotABend(NotABend::NonPositive {
            max_kappa: kmax,
        }));
    }
    // Count up to two significant peaks without allocating; list them only to refuse.
    let mut count = 0;
    each_significant_peak(k, kmax, opts.min_prominence, |_| {
        count += 1;
        count < 2
    });
    if count > 1 {
        let peaks = significant_peaks(samples, opts.min_prominence);
        return Err(FitError::NotABend(NotABend::MultiplePeaks { peaks }));
    }
    Ok(())
}

/// Projects a sampled curvature profile onto the ansatz: the weighted least-squares problem
/// min_q sum_i w_i (kappa_i - phi(s_i; q))^2, the discrete form of the paper's eq. fit-kappa
/// (min over (mu, eps) of int_0^L0 |kappa - phi|^2 ds) with the samples' quadrature weights,
/// solved by bounded Levenberg-Marquardt with the ansatz's analytic Jacobian dphi/dq
/// ([`CurvatureAnsatz::value_grad`]).
///
/// `initial`: a warm start (e.g. the previous frame); `None` uses
/// [`FitAnsatz::initial_guess`]. The bounds are [`FitAnsatz::bounds`].
///
/// Outcomes: `Ok` with `converged = true` at a minimum; `Ok` with `converged = false` when the
/// iteration limit was hit (best parameters so far, flagged); `Err(NotABend)` for single-bend
/// families when the profile is flat, non-positive, has two or more significant peaks, or the
/// best bend explains less than `min_explained` (see [`ProjectOptions`]); other errors for bad
/// input.
pub fn project<A: FitAnsatz<N>, const N: usize>(
    ansatz: &A,
    samples: &Samples,
    opts: &ProjectOptions,
    initial: Option<[f64; N]>,
) -> Result<FitResult<N>, FitError> {
    let bounds = ansatz.bounds(samples);
    project_with_bounds(ansatz, samples, opts, initial, &bounds)
}

/// [`project`](fn@crate::project) with explicit bounds.
pub fn project_with_bounds<A: FitAnsatz<N>, const N: usize>(
    ansatz: &A,
    samples: &Samples,
    opts: &ProjectOptions,
    initial: Option<[f64; N]>,
    bounds: &Bounds<N>,
) -> Result<FitResult<N>, FitError> {
    opts.validate()?;
    let names = ansatz.names();
    bounds.validate(&names)?;
    if samples.len() < N {
        return Err(FitError::TooFewPoints {
            what: "samples",
            got: samples.len(),
            need: N,
        });
    }
    let shape = opts.check_shape && ansatz.single_bend();
    if shape {
        check_single_bend(samples, opts)?;
    }
    let q0 = match initial {
        Some(q) => {
            for (i, v) in q.iter().enumerate() {
                if !v.is_finite() {
                    return Err(FitError::BadParameter {
                        name: names[i],
                        value: *v,
                        reason: "initial value must be finite",
                    });
                }
            }
            q
        }
        None => ansatz.initial_guess(samples),
    };
    let mut problem = Projection {
        ansatz,
        samples,
        arch: pulp::Arch::new(),
    };
    let out = lm::solve(&mut problem, &q0, bounds, &opts.lm)?;
    let sw = samples.total_weight();
    let ss0: f64 = samples
        .kappa()
        .iter()
        .zip(samples.weights())
        .map(|(k, w)| w * k * k)
        .sum();
    let explained = if ss0 > 0.0 {
        1.0 - 2.0 * out.cost / ss0
    } else {
        0.0
    };
    if shape && explained < opts.min_explained {
        return Err(FitError::NotABend(NotABend::Unexplained { explained }));
    }
    let mut nm = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            nm[i][j] = out.jtj[(i, j)];
        }
    }
    Ok(FitResult {
        params: out.q,
        residual_rms: (2.0 * out.cost / sw).sqrt(),
        iterations: out.iterations,
        converged: out.stop.converged(),
        stop: out.stop,
        cost: out.cost,
        explained,
        at_bound: bounds.active(&out.q),
        normal_matrix: nm,
    })
}

/// The warm start of the next frame of a time series of projections: the linear
/// extrapolation to the frame's time t of the last two converged frames (t1, q1), (t2, q2),
/// q2 + (t - t2) / (t2 - t1) (q2 - q1) — consecutive frames move along a smooth path, so the
/// start is closer and Levenberg-Marquardt needs fewer iterations; the minimum it converges
/// to does not depend on the start — or the last converged frame alone at the start of the
/// series and after a gap longer than 1.5 times the last spacing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WarmStart<const N: usize> {
    last: Option<(f64, [f64; N])>,
    before: Option<(f64, [f64; N])>,
}

impl<const N: usize> Default for WarmStart<N> {
    fn default() -> Self {
        Self {
            last: None,
            before: None,
        }
    }
}

impl<const N: usize> WarmStart<N> {
    /// The start of the frame at time `t` (None before any frame converged).
    pub fn guess(&self, t: f64) -> Option<[f64; N]> {
        match (self.before, self.last) {
            (Some((t1, q1)), Some((t2, q2))) if t2 > t1 && t - t2 <= 1.5 * (t2 - t1) => {
                let r = (t - t2) / (t2 - t1);
                Some(std::array::from_fn(|k| q2[k] + r * (q2[k] - q1[k])))
            }
            (_, l) => l.map(|(_, q)| q),
        }
    }

    /// Records the converged frame (t, q) (frames in increasing time).
    pub fn converged(&mut self, t: f64, q: [f64; N]) {
        self.before = self.last;
        self.last = Some((t, q));
    }
}

/// Projects a time series of equally spaced profiles in order, warm-starting each frame from
/// the previous frames' results ([`WarmStart`], the frame index as time; the full model is
/// projected at every output sample, where consecutive profiles differ little). A frame whose
/// warm-started fit does not converge, ends on a bound or explains less than
/// (1 + `min_explained`) / 2 of the profile is refitted from the automatic guess and the lower
/// cost kept; a frame that fails (e.g. not a bend) does not break the chain: the
/// next frame warm-starts from the last good results.
pub fn project_series<A: FitAnsatz<N>, const N: usize>(
    ansatz: &A,
    frames: &[Samples],
    opts: &ProjectOptions,
) -> Vec<Result<FitResult<N>, FitError>> {
    let mut warm = WarmStart::default();
    let mut out = Vec::with_capacity(frames.len());
    for (i, f) in frames.iter().enumerate() {
        let r = project_warm(ansatz, f, opts, warm.guess(i as f64));
        if let Ok(fr) = &r {
            if fr.converged {
                warm.converged(i as f64, fr.params);
            }
        }
        out.push(r);
    }
    out
}

/// One warm-started projection with a cold-start fallback (see [`project_series`]): the
/// profile is refitted from the automatic guess when the warm fit fails, does not converge,
/// ends on a bound or explains less than (1 + `min_explained`) / 2 of the profile (0.75 by
/// default), and the lower cost is kept.
pub fn project_warm<A: FitAnsatz<N>, const N: usize>(
    ansatz: &A,
    samples: &Samples,
    opts: &ProjectOptions,
    warm: Option<[f64; N]>,
) -> Result<FitResult<N>, FitError> {
    let Some(q) = warm else {
        return project(ansatz, samples, opts, None);
    };
    let r = project(ansatz, samples, opts, Some(q));
    // A warm fit that explains little more than the refusal threshold is suspect: a far warm
    // start can converge to a spike that explains half the profile (eps ~ 5000 1/m explaining
    // 0.50-0.57 of a 190 1/m bend). Below halfway between `min_explained` and 1 the cold
    // start is tried too (the built-in scenarios' full-run frames explain 0.86-0.99: none).
    let suspect = (1.0 + opts.min_explained) / 2.0;
    match &r {
        Ok(fr) if fr.converged && !fr.at_bound.iter().any(|&b| b) && fr.explained >= suspect => r,
        _ => {
            let cold = project(ansatz, samples, opts, None);
            match (&r, &cold) {
                (Ok(a), Ok(b)) => {
                    if b.cost < a.cost || (b.converged && !a.converged) {
                        cold
                    } else {
                        r
                    }
                }
                (Err(_), Ok(_)) => cold,
                _ => r,
            }
        }
    }
}

/// Projects many independent profiles in parallel (rayon), each from its automatic initial
/// guess. The result order matches `frames`; results do not depend on the thread count.
pub fn project_batch<A: FitAnsatz<N>, const N: usize>(
    ansatz: &A,
    frames: &[Samples],
    opts: &ProjectOptions,
) -> Vec<Result<FitResult<N>, FitError>> {
    frames
        .par_iter()
        .map(|f| project(ansatz, f, opts, None))
        .collect()
}

/// Linearised covariance of the fitted parameters for i.i.d. noise of standard deviation
/// `sigma` [1/m] on every sample: sigma^2 (J^T W J)^-1 (J^T W^2 J) (J^T W J)^-1 (the sandwich
/// form, because the quadrature weights are not inverse variances), J = dphi/dq at the
/// samples. None if J^T W J is singular.
pub fn parameter_covariance<A: CurvatureAnsatz<N>, const N: usize>(
    ansatz: &A,
    samples: &Samples,
    params: &[f64; N],
    sigma: f64,
) -> Option<[[f64; N]; N]> {
    let mut a = SMatrix::<f64, N, N>::zeros();
    let mut b = SMatrix::<f64, N, N>::zeros();
    for ((s, w), _) in samples
        .s()
        .iter()
        .zip(samples.weights())
        .zip(samples.kappa())
    {
        let (_, g) = ansatz.value_grad(*s, params);
        let gv = SVector::<f64, N>::from_column_slice(&g);
        let ggt = gv * gv.transpose();
        a += ggt * *w;
        b += ggt * (w * w);
    }
    let ai = a.try_inverse()?;
    let c = ai * b * ai * (sigma * sigma);
    let mut out = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            out[i][j] = c[(i, j)];
        }
    }
    Some(out)
}

#[cfg(test)]
// Exact comparisons are intended here (bit-for-bit comparisons).
#[allow(clippy::float_cmp)]
mod tests {
    use super::*;

    /// The plain one-pass loop the block evaluation replaced.
    fn reference_eval<A: CurvatureAnsatz<N>, const N: usize>(
        ansatz: &A,
        samples: &Samples,
        q: &[f64; N],
    ) -> (f64, [f64; N], [[f64; N]; N]) {
        let mut a = [[0.0; N]; N];
        let mut gg = [0.0; N];
        let mut f = 0.0;
        let (s, k, w) = (samples.s(), samples.kappa(), samples.weights());
        for i in 0..s.len() {
            let (v, gr) = ansatz.value_grad(s[i], q);
            let r = v - k[i];
            let wi = w[i];
            f += wi * r * r;
            for p in 0..N {
                let wg = wi * gr[p];
                gg[p] += wg * r;
                for c in p..N {
                    a[p][c] += wg * gr[c];
                }
            }
        }
        (0.5 * f, gg, a)
    }

    /// The side scans of the former significant_peaks, for comparison.
    fn reference_peaks(samples: &Samples, min_prominence: f64) -> Vec<(f64, f64)> {
        let (k, s) = (samples.kappa(), samples.s());
        let n = k.len();
        let kmax = k.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut out = Vec::new();
        if kmax.is_nan() || kmax <= 0.0 {
            return out;
        }
        for i in 0..n {
            let left_ok = i == 0 || k[i] >= k[i - 1];
            let right_ok = i + 1 == n || k[i] > k[i + 1];
            let strict = (i > 0 && k[i] > k[i - 1]) || (i + 1 < n && k[i] > k[i + 1]);
            if !(left_ok && right_ok && strict) {
                continue;
            }
            let side_min = |range: &mut dyn Iterator<Item = usize>| -> Option<f64> {
                let mut m: Option<f64> = None;
                for j in range {
                    if k[j] > k[i] {
                        break;
                    }
                    m = Some(m.map_or(k[j], |x: f64| x.min(k[j])));
                }
                m
            };
            let base = match (side_min(&mut (0..i).rev()), side_min(&mut (i + 1..n))) {
                (Some(a), Some(b)) => a.max(b),
                (Some(a), None) | (None, Some(a)) => a,
                (None, None) => continue,
            };
            if k[i] > 0.0 && k[i] - base >= min_prominence * kmax {
                out.push((s[i], k[i]));
            }
        }
        out
    }

    fn profile(n: usize, seed: f64) -> Samples {
        let s: Vec<f64> = (0..n).map(|i| 0.2 * i as f64 / (n - 1) as f64).collect();
        let kap = s
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                48.0 / (1.0 + (40.0 * (x - 0.1)).powi(2))
                    + 20.0 * (seed * i as f64).sin()
                    + 30.0 / (1.0 + (60.0 * (x - 0.05 - 0.1 * seed.fract())).powi(2))
            })
            .collect();
        Samples::new(s, kap).unwrap()
    }

    #[test]
    fn the_block_evaluation_is_the_plain_loop_bit_for_bit() {
        for n in [2, 3, 7, 8, 9, 16, 17, 99, 100, 101] {
            let smp = profile(n, 0.37 + n as f64);
            let lor = Lorentzian { k: 1.2 };
            let gain = LorentzianGain;
            for q in [[0.1, 40.0], [-0.05, 3.0], [0.31, 900.0]] {
                let mut p = Projection {
                    ansatz: &lor,
                    samples: &smp,
                    arch: pulp::Arch::new(),
                };
                let (mut jtj, mut g) = (SMatrix::<f64, 2, 2>::zeros(), SVector::<f64, 2>::zeros());
                let f = p.eval(&q, &mut jtj, &mut g).unwrap();
                let (f0, g0, a0) = reference_eval(&lor, &smp, &q);
                assert_eq!(f.to_bits(), f0.to_bits(), "n = {n}");
                for i in 0..2 {
                    assert_eq!(g[i].to_bits(), g0[i].to_bits());
                    for j in i..2 {
                        assert_eq!(jtj[(i, j)].to_bits(), a0[i][j].to_bits());
                        assert_eq!(jtj[(j, i)].to_bits(), a0[i][j].to_bits());
                    }
                }
                // The same on the portable path, and with the gain as a third parameter.
                p.arch = pulp::Arch::Scalar;
                let f_scalar = p.eval(&q, &mut jtj, &mut g).unwrap();
                assert_eq!(f_scalar.to_bits(), f0.to_bits());
                let q3 = [q[0], q[1], 1.3];
                let mut p3 = Projection {
                    ansatz: &gain,
                    samples: &smp,
                    arch: pulp::Arch::new(),
                };
                let (mut j3, mut g3) = (SMatrix::<f64, 3, 3>::zeros(), SVector::<f64, 3>::zeros());
                let f3 = p3.eval(&q3, &mut j3, &mut g3).unwrap();
                let (f30, g30, a30) = reference_eval(&gain, &smp, &q3);
                assert_eq!(f3.to_bits(), f30.to_bits());
                for i in 0..3 {
                    assert_eq!(g3[i].to_bits(), g30[i].to_bits());
                    for j in i..3 {
                        assert_eq!(j3[(i, j)].to_bits(), a30[i][j].to_bits());
                    }
                }
            }
        }
    }

    #[test]
    fn significant_peaks_are_those_of_the_former_scan() {
        for n in [2, 3, 5, 40, 99] {
            for seed in [0.0, 0.3, 1.7, 2.9, 5.5] {
                let smp = profile(n, seed);
                for prom in [0.0, 0.05, 0.25, 0.9] {
                    assert_eq!(
                        significant_peaks(&smp, prom),
                        reference_peaks(&smp, prom),
                        "n = {n}, seed = {seed}, prominence = {prom}"
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod warm_start_tests {
    use super::WarmStart;

    fn close(a: Option<[f64; 2]>, b: [f64; 2]) -> bool {
        a.is_some_and(|a| (0..2).all(|k| (a[k] - b[k]).abs() <= 1e-12 * b[k].abs().max(1.0)))
    }

    #[test]
    fn warm_start_extrapolates_the_last_two_frames() {
        let mut w = WarmStart::<2>::default();
        assert_eq!(w.guess(0.0), None);
        w.converged(1.0, [0.1, 10.0]);
        // One frame: itself.
        assert_eq!(w.guess(2.0), Some([0.1, 10.0]));
        w.converged(2.0, [0.3, 16.0]);
        // Spacing 1: at t = 3, q2 + (q2 - q1); at t = 2.5, half of that step (by hand).
        assert!(close(w.guess(3.0), [0.5, 22.0]));
        assert!(close(w.guess(2.5), [0.4, 19.0]));
        // r = 1.5 at the edge of the window.
        assert!(close(w.guess(3.5), [0.6, 25.0]));
        // A gap beyond 1.5 spacings: the last frame alone.
        assert_eq!(w.guess(3.6), Some([0.3, 16.0]));
        // Unequal spacing: the next frame at t = 4 after frames at 2 and 3.5 (r = 1/3).
        w.converged(3.5, [0.6, 25.0]);
        assert!(close(w.guess(4.0), [0.7, 28.0]));
    }
}
