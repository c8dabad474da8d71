//! The (mu, eps) projection of a full-rod run: the least-squares fit of the paper's eq.
//! fit-kappa, min over q of int (kappa(s) - phi(s; q))^2 ds, at every output sample, for any
//! fittable curvature ansatz. This is the one implementation every command, test and example
//! uses.
//!
//! The discrete integral is the rod's: the curvature lives at the N - 1 internal nodes with
//! their Voronoi lengths as weights (the weights of the rod's own bending energy). Frames are
//! projected in time order, each warm-started from the last converged result (the rule of
//! [`fit::project_series`], on one reused profile whose curvature column is replaced frame by
//! frame); a frame that cannot be projected keeps NaN coordinates and is counted.

use cosserat_full::FullRun;
use fit::{FitAnsatz, ProjectOptions, Samples};
use std::time::Instant;

/// The projection of a run's samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Projection<const N: usize> {
    /// Fitted coordinates per sample (NaN where the projection failed), in the order of the
    /// ansatz's `names()`.
    pub q: Vec<[f64; N]>,
    /// RMS residual per sample [1/m] (NaN where it failed).
    pub residual_rms: Vec<f64>,
    /// Number of samples that could not be projected.
    pub failures: usize,
    /// Time of the first failure [s], if any.
    pub first_failure: Option<f64>,
    /// Wall time of the projection [s].
    pub seconds: f64,
    /// Samples projected before the cancellation token was found set (None: all of them;
    /// [`project_full_run_cancel`] reads it before every sample).
    pub cancelled_at: Option<usize>,
}

/// Projects every sample of `run` onto `ansatz` with the default options.
pub fn project_full_run<A: FitAnsatz<N>, const N: usize>(
    run: &FullRun,
    ansatz: &A,
) -> Projection<N> {
    project_full_run_with(run, ansatz, &ProjectOptions::default())
}

/// [`project_full_run`] with explicit least-squares options.
pub fn project_full_run_with<A: FitAnsatz<N>, const N: usize>(
    run: &FullRun,
    ansatz: &A,
    opts: &ProjectOptions,
) -> Projection<N> {
    project_full_run_cancel(run, ansatz, opts, &rod_core::run::CancelToken::new())
}

/// [`project_full_run_with`] that reads `cancel` before every sample (a projection takes
/// about 30 us a sample, so Ctrl-C and SIGTERM take effect within a millisecond); once it is
/// set the projection stops, `q` and `residual_rms` hold the samples done and
/// [`Projection::cancelled_at`] says how many.
pub fn project_full_run_cancel<A: FitAnsatz<N>, const N: usize>(
    run: &FullRun,
    ansatz: &A,
    opts: &ProjectOptions,
    cancel: &rod_core::run::CancelToken,
) -> Projection<N> {
    let mut cancelled_at = None;
    let t0 = Instant::now();
    let mut q = Vec::with_capacity(run.samples.len());
    let mut residual_rms = Vec::with_capacity(run.samples.len());
    let mut failures = 0;
    let mut first_failure = None;
    // One profile on the rod's grid, its curvature column replaced frame by frame (the grid
    // and weights are validated once).
    let zeros = vec![0.0; run.s_internal.len()];
    let mut profile =
        Samples::with_weights(run.s_internal.clone(), zeros, run.weights.clone()).ok();
    // Frames in time order, each warm-started from the last converged ones (fit::WarmStart,
    // as fit::project_series does, here with the sample times).
    let mut warm = fit::WarmStart::default();
    for (i, s) in run.samples.iter().enumerate() {
        if cancel.is_cancelled() {
            cancelled_at = Some(i);
            break;
        }
        let fit = profile.as_mut().and_then(|p| {
            p.set_kappa(&s.kappa).ok()?;
            let r = fit::project_warm(ansatz, p, opts, warm.guess(s.t));
            match r {
                Ok(fr) if fr.converged => {
                    warm.converged(s.t, fr.params);
                    Some((fr.params, fr.residual_rms))
                }
                _ => None,
            }
        });
        match fit {
            Some((p, r)) => {
                q.push(p);
                residual_rms.push(r);
            }
            None => {
                failures += 1;
                first_failure.get_or_insert(s.t);
                q.push([f64::NAN; N]);
                residual_rms.push(f64::NAN);
            }
        }
    }
    Projection {
        q,
        residual_rms,
        failures,
        first_failure,
        seconds: t0.elapsed().as_secs_f64(),
        cancelled_at,
    }
}
