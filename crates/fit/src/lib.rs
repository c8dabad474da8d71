//! # fit
//!
//! Least-squares projection of curvature profiles onto a curvature ansatz (the paper's eq.
//! fit-kappa) and reconstruction of an arm from labeled centreline points (the paper's Fig.
//! reconstruct).
//!
//! - [`Samples`]: a sampled profile (s_i, kappa_i) with quadrature weights w_i (trapezoid from
//!   the s column, or given, e.g. Gauss weights), validated;
//! - [`project`](fn@crate::project): min_q sum_i w_i (kappa_i - phi(s_i; q))^2 for any [`FitAnsatz`] (any
//!   `rod_core` [`CurvatureAnsatz`](rod_core::ansatz::CurvatureAnsatz) with an initial guess
//!   and bounds), by bounded Levenberg-Marquardt with the analytic Jacobian;
//!   [`project_series`] warm-starts a time series, [`project_batch`] runs frames in parallel;
//! - [`fit_points`]: (mu, eps[, k]) and a smooth centreline from 8-40 labeled points, by fitting
//!   the ansatz's centreline to the points ([`Method::Model`], default) or through a smoothing
//!   spline and its curvature ([`Method::Spline`]);
//! - [`project_lorentz`] / [`project_lorentz_series`]: the paper's Lorentzian with a fixed or
//!   fitted gain ([`Gain`]) behind one call (what `bendprop fit curvature` needs);
//! - [`synthetic::labeled_points`]: seeded synthetic labeled arms for demos and figures.
//!
//! Depends on rod-core only.

pub mod error;
pub mod lm;
pub mod lorentz;
pub mod points;
pub mod project;
pub mod samples;
pub mod spline;
pub mod synthetic;

pub use error::{FitError, NotABend};
pub use lm::{Bounds, LmOptions, StopReason};
pub use lorentz::{project_lorentz, project_lorentz_series, LorentzFit};
pub use points::{fit_points, points_misfit, Gain, Method, PointsFit, PointsOptions};
pub use project::{
    lorentz_guess, parameter_covariance, project, project_batch, project_series, project_warm,
    project_with_bounds, FitAnsatz, FitResult, LorentzGuess, ProjectOptions, WarmStart,
};
pub use samples::Samples;
