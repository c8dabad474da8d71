//! The error type of the fit crate.

use rod_core::RodError;
use thiserror::Error;

/// Why a curvature profile is refused as "not a single bend" by the Lorentzian projection.
///
/// The ansatz phi(s; mu, eps) = k eps / (1 + (eps (s - mu))^2) is positive with one maximum, so
/// a profile without a positive bump, or with several, has no meaningful projection: the fit
/// returns [`FitError::NotABend`] with one of these reasons instead of a silently wrong answer.
/// The shape check can be switched off with
/// [`ProjectOptions::check_shape`](crate::ProjectOptions::check_shape).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum NotABend {
    /// The profile is flat: max |kappa| (L0 the sampled length) turns the arm by less than the
    /// tolerance `min_turning` \[rad\].
    Flat {
        /// max_i |kappa_i| [1/m].
        max_abs_kappa: f64,
        /// max_i |kappa_i| times the sampled length \[rad\].
        turning: f64,
    },
    /// No sample is positive (an all-negative bend: fit -kappa, i.e. flip the arm's side).
    NonPositive {
        /// max_i kappa_i [1/m] (<= 0).
        max_kappa: f64,
    },
    /// More than one significant local maximum (prominence above `min_prominence` of the
    /// highest peak): a two-bump profile.
    MultiplePeaks {
        /// (s \[m\], kappa [1/m]) of each significant peak, ascending in s.
        peaks: Vec<(f64, f64)>,
    },
    /// The fitted bend explains less than `min_explained` of the weighted sum of squares of
    /// kappa (1 - SSR / SS0): the profile is mostly something else (noise, a constant...).
    Unexplained {
        /// 1 - SSR / SS0 of the best fit.
        explained: f64,
    },
}

impl std::fmt::Display for NotABend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NotABend::Flat {
                max_abs_kappa,
                turning,
            } => write!(
                f,
                "flat profile: max |kappa| = {max_abs_kappa:e} 1/m turns the arm by only {turning:e} rad"
            ),
            NotABend::NonPositive { max_kappa } => write!(
                f,
                "no positive curvature (max kappa = {max_kappa:e} 1/m); the ansatz is positive, \
                 fit -kappa for a bend to the other side"
            ),
            NotABend::MultiplePeaks { peaks } => {
                write!(f, "{} significant peaks (s, kappa):", peaks.len())?;
                for (s, k) in peaks {
                    write!(f, " ({s:.4} m, {k:.4} 1/m)")?;
                }
                Ok(())
            }
            NotABend::Unexplained { explained } => write!(
                f,
                "the best single bend explains only {:.1} % of the profile",
                100.0 * explained
            ),
        }
    }
}

/// Errors of the fit crate: each variant names what is wrong, with the index and value.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum FitError {
    /// Fewer samples than the fit needs.
    #[error("too few {what}: got {got}, need at least {need}")]
    TooFewPoints {
        /// What is counted ("samples", "points").
        what: &'static str,
        /// How many were given.
        got: usize,
        /// How many are needed.
        need: usize,
    },
    /// Two input columns differ in length.
    #[error("length mismatch: `{a}` has {len_a} entries, `{b}` has {len_b}")]
    LengthMismatch {
        /// First column.
        a: &'static str,
        /// Its length.
        len_a: usize,
        /// Second column.
        b: &'static str,
        /// Its length.
        len_b: usize,
    },
    /// An input value is NaN or infinite.
    #[error("`{field}`[{index}] must be finite, got {value}")]
    NotFinite {
        /// Column name.
        field: &'static str,
        /// Index of the offending entry (0-based).
        index: usize,
        /// The value.
        value: f64,
    },
    /// Arc lengths do not increase strictly (unsorted or repeated).
    #[error("`s` must increase strictly: s[{index}] = {value} after s[{}] = {previous}", index - 1)]
    NotIncreasing {
        /// Index of the offending entry (0-based, >= 1).
        index: usize,
        /// s\[index\].
        value: f64,
        /// s\[index - 1\].
        previous: f64,
    },
    /// A quadrature weight is negative, non-finite, or all weights are zero.
    #[error("weight w[{index}] = {value} is invalid (weights must be finite, >= 0, not all 0)")]
    BadWeight {
        /// Index of the offending weight.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The samples span no length (first and last arc length equal), or the arm length is not
    /// positive.
    #[error("zero or negative length: {what} = {value} m")]
    ZeroLength {
        /// What length ("s range", "length").
        what: &'static str,
        /// The value \[m\].
        value: f64,
    },
    /// Two consecutive labeled points coincide (zero chord).
    #[error("labeled points {index} and {} coincide at ({x}, {y})", index + 1)]
    RepeatedPoint {
        /// Index of the first of the two points.
        index: usize,
        /// x \[m\].
        x: f64,
        /// y \[m\].
        y: f64,
    },
    /// An option is out of range.
    #[error("option `{field}` = {value} is invalid: {reason}")]
    BadOption {
        /// Option name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// Why.
        reason: &'static str,
    },
    /// A parameter bound or initial value is invalid.
    #[error("parameter `{name}` = {value} is invalid: {reason}")]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Why.
        reason: &'static str,
    },
    /// The model is not finite at the starting point of the solver.
    #[error("the model is not finite at the initial parameters {params:?}")]
    NonFiniteModel {
        /// The initial parameters.
        params: Vec<f64>,
    },
    /// The profile is not a single bend (see [`NotABend`]).
    #[error("not a single bend: {0}")]
    NotABend(NotABend),
    /// An error of rod-core (kinematics, ansatz).
    #[error(transparent)]
    Rod(#[from] RodError),
}
