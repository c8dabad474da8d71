//! Bogacki-Shampine 3(2): an FSAL embedded pair of orders 3 and 2 with four stages (three
//! evaluations per step), with the cubic Hermite interpolant as dense output. Cheap at loose
//! tolerances (MATLAB's `ode23`).
//!
//! Source: P. Bogacki and L. F. Shampine, "A 3(2) pair of Runge-Kutta formulas", *Applied
//! Mathematics Letters* 2 (1989) 321-325 (the coefficients [`C`], [`A`], [`B`], [`E`]).
//!
//! ```text
//! k1 = f(t, y)                               (the previous step's k4)
//! k2 = f(t + h/2, y + h/2 k1)
//! k3 = f(t + 3h/4, y + 3h/4 k2)
//! y_new = y + h (2/9 k1 + 1/3 k2 + 4/9 k3)   (third order)
//! k4 = f(t + h, y_new)
//! b_hat = (7/24, 1/4, 1/3, 1/8)              (second order), e = b - b_hat
//! ```
//!
//! Dense output: the cubic Hermite interpolant through (y, h k1) and (y_new, h k4), third
//! order (local error O(h^4)), consistent with the method. Step control: PI controller with
//! error exponent 1/3 and beta = 0.2/3 (the DOPRI5 weighting beta k = 0.2), step ratio in
//! [0.2, 10], see [`super::adaptive`].

use super::adaptive::{adaptive_method, AdaptiveOptions, Controller};
use super::rk4::hermite;
use super::tableau::{fsal_pair, FsalWork, Tableau};
use crate::error::RodError;

/// Nodes c_i.
pub const C: [f64; 4] = [0.0, 0.5, 0.75, 1.0];

/// Coefficients a_ij (row i = stage, strictly lower triangular).
pub const A: [[f64; 4]; 4] = [
    [0.0; 4],
    [0.5, 0.0, 0.0, 0.0],
    [0.0, 0.75, 0.0, 0.0],
    [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0],
];

/// Third-order weights b_i (the last row of [`A`]).
pub const B: [f64; 4] = [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0];

/// Error weights e_i = b_i - b_hat_i, b_hat = (7/24, 1/4, 1/3, 1/8).
pub const E: [f64; 4] = [-5.0 / 72.0, 1.0 / 12.0, 1.0 / 9.0, -1.0 / 8.0];

/// The Bogacki-Shampine 3(2) pair as a [`Tableau`].
pub const TABLEAU: Tableau<4> = Tableau {
    c: C,
    a: A,
    b: B,
    e: E,
    order: 3,
    embedded_order: 2,
    fsal: true,
};

/// The step controller of `bs3`: exponent 1/3, beta = 0.2/3.
pub const CONTROL: Controller = Controller {
    inv_k: 1.0 / 3.0,
    beta: 0.2 / 3.0,
    safety: 0.9,
    fac_min: 0.2,
    fac_max: 10.0,
};

/// Adaptive Bogacki-Shampine 3(2) (`Default`: [`AdaptiveOptions::default`]), id `bs3`: 3 rhs
/// evaluations per step (FSAL). Stops as for [`super::Dopri5`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Bs3 {
    /// Options.
    pub opts: AdaptiveOptions,
}

impl Bs3 {
    /// Bs3 with the given tolerances and the other options at their defaults.
    pub fn new(rtol: f64, atol: f64) -> Result<Self, RodError> {
        Ok(Self {
            opts: AdaptiveOptions::with_tolerances(rtol, atol)?,
        })
    }

    /// Bs3 with validated options (see [`AdaptiveOptions::validate`]).
    pub fn with_options(opts: AdaptiveOptions) -> Result<Self, RodError> {
        opts.validate()?;
        Ok(Self { opts })
    }
}

fn prepare_dense(_w: &mut FsalWork<4, 0>, _h: f64, _y: &[f64], _y_new: &[f64]) {}

#[inline]
fn dense(w: &FsalWork<4, 0>, t: f64, h: f64, y: &[f64], y_new: &[f64], s: f64, o: &mut [f64]) {
    hermite(t, h, y, &w.k[0], y_new, &w.k[3], s, o);
}

fsal_pair!(Bs3, 4, 0, TABLEAU, 3, CONTROL, prepare_dense, dense);
adaptive_method!(Bs3, FsalWork<4, 0>, "bs3", 3);
