//! The paper's Lorentzian with a fixed or fitted gain behind one call: what `bendprop fit
//! curvature` and the full model's (mu, eps) projection need.

use crate::error::FitError;
use crate::points::Gain;
use crate::project::{project_warm, FitResult, ProjectOptions};
use crate::samples::Samples;
use crate::StopReason;
use rod_core::ansatz::{Lorentzian, LorentzianGain};

/// A projection onto phi(s; mu, eps) = k eps / (1 + (eps (s - mu))^2) with k fixed or fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LorentzFit {
    /// Bend centre mu \[m\].
    pub mu: f64,
    /// Bend sharpness eps [1/m].
    pub eps: f64,
    /// Gain k [-] (the fixed one, or fitted).
    pub k: f64,
    /// sqrt(sum w r^2 / sum w) [1/m].
    pub residual_rms: f64,
    /// Solver iterations.
    pub iterations: usize,
    /// Whether a tolerance was met.
    pub converged: bool,
    /// Why the solver stopped.
    pub stop: StopReason,
    /// Fraction of the profile's weighted square norm explained.
    pub explained: f64,
    /// Any parameter on a bound of its box (see
    /// [`lorentz_mu_eps_bounds`](crate::project::lorentz_mu_eps_bounds)).
    pub at_bound: bool,
}

impl LorentzFit {
    fn from_result<const N: usize>(r: &FitResult<N>, k: f64) -> Self {
        Self {
            mu: r.params[0],
            eps: r.params[1],
            k: if N == 3 { r.params[2] } else { k },
            residual_rms: r.residual_rms,
            iterations: r.iterations,
            converged: r.converged,
            stop: r.stop,
            explained: r.explained,
            at_bound: r.at_bound.iter().any(|&b| b),
        }
    }
}

/// Projects one profile onto the Lorentzian with `gain` fixed or fitted, warm-started from
/// `warm` = (mu, eps, k) when given (k is ignored for a fixed gain), with the cold-start
/// fallback of [`project_warm`]. Errors as [`project`](fn@crate::project), and
/// [`FitError::BadOption`] for a fixed gain that is not finite and > 0.
pub fn project_lorentz(
    samples: &Samples,
    gain: Gain,
    opts: &ProjectOptions,
    warm: Option<[f64; 3]>,
) -> Result<LorentzFit, FitError> {
    match gain {
        Gain::Fixed(k) => {
            let a = Lorentzian::new(k).map_err(|_| FitError::BadOption {
                field: "k",
                value: k,
                reason: "the gain must be finite and > 0",
            })?;
            let r = project_warm(&a, samples, opts, warm.map(|w| [w[0], w[1]]))?;
            Ok(LorentzFit::from_result(&r, k))
        }
        Gain::Fit => {
            let r = project_warm(&LorentzianGain, samples, opts, warm)?;
            Ok(LorentzFit::from_result(&r, f64::NAN))
        }
    }
}

/// A time series of profiles, each warm-started from the last converged frame (see
/// [`project_series`](crate::project_series)). One result per frame, in order.
pub fn project_lorentz_series(
    frames: &[Samples],
    gain: Gain,
    opts: &ProjectOptions,
) -> Vec<Result<LorentzFit, FitError>> {
    let mut prev: Option<[f64; 3]> = None;
    frames
        .iter()
        .map(|f| {
            let r = project_lorentz(f, gain, opts, prev);
            if let Ok(lf) = &r {
                if lf.converged {
                    prev = Some([lf.mu, lf.eps, lf.k]);
                }
            }
            r
        })
        .collect()
}
