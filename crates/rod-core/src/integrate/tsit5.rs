//! Tsitouras 5(4): an FSAL embedded pair of orders 5 and 4 with seven stages, tuned to
//! smaller error constants than Dormand-Prince, with a fourth-order continuous extension.
//!
//! Source: Ch. Tsitouras, "Runge-Kutta pairs of order 5(4) satisfying only the first column
//! simplifying assumption", *Computers & Mathematics with Applications* 62 (2011) 770-775:
//! its table of coefficients ([`C`], [`A`], [`B`], [`E`]) and its fourth-order continuous
//! extension, the polynomials b_i(theta) given in the paper ([`dense_weights`]). The
//! coefficients are the paper's 16-digit decimals; they satisfy the order conditions to about
//! 5e-14 (tested with every rooted tree up to order 5, and order 4 for b_hat and b(theta)).
//!
//! One step (the engine of [`super::tableau`]): k_1 = f(t, y) (the previous k_7), stages
//! k_i = f(t + c_i h, y + h sum_j a_ij k_j), i = 2..7, y_new = y + h sum_i b_i k_i (b = a_7j,
//! c_7 = 1), error estimate h sum_i e_i k_i. Dense output on theta = (s - t)/h:
//!
//! ```text
//! y(s) = y + h sum_i b_i(theta) k_i,   b_i(1) = b_i
//! b_1(theta) = -1.0530884977290216 theta (theta - 1.3299890189751412)
//!                  (theta^2 - 1.4364028541716351 theta + 0.7139816917074209)
//! b_2(theta) = 0.1017 theta^2 (theta^2 - 2.1966568338249754 theta + 1.2949852507374631)
//! b_3(theta) = 2.490627285651252793 theta^2 (theta^2 - 2.38535645472061657 theta + 1.57803468208092486)
//! b_4(theta) = -16.54810288924490272 (theta - 1.21712927295533244) (theta - 0.61620406037800089) theta^2
//! b_5(theta) = 47.37952196281928122 (theta - 1.203071208372362603) (theta - 0.658047292653547382) theta^2
//! b_6(theta) = -34.87065786149660974 (theta - 1.2) (theta - 2/3) theta^2
//! b_7(theta) = 2.5 (theta - 1) (theta - 0.6) theta^2
//! ```
//!
//! Step control: the PI controller of DOPRI5 (error exponent 1/5, beta = 0.04), see
//! [`super::adaptive`].

use super::adaptive::{adaptive_method, AdaptiveOptions, Controller};
use super::tableau::{fsal_pair, FsalWork, Tableau};
use crate::error::RodError;

/// Nodes c_i.
pub const C: [f64; 7] = [0.0, 0.161, 0.327, 0.9, 0.980_025_540_904_509_7, 1.0, 1.0];

/// Coefficients a_ij (row i = stage, strictly lower triangular).
pub const A: [[f64; 7]; 7] = [
    [0.0; 7],
    [0.161, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [
        -0.008_480_655_492_356_989,
        0.335_480_655_492_357,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        2.897_153_057_105_493,
        -6.359_448_489_975_075,
        4.362_295_432_869_581_5,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        5.325_864_828_439_257,
        -11.748_883_564_062_828,
        7.495_539_342_889_836_5,
        -0.092_495_066_361_755_25,
        0.0,
        0.0,
        0.0,
    ],
    [
        5.861_455_442_946_42,
        -12.920_969_317_847_11,
        8.159_367_898_576_159,
        -0.071_584_973_281_401,
        -0.028_269_050_394_068_383,
        0.0,
        0.0,
    ],
    [
        0.096_460_766_818_065_23,
        0.01,
        0.479_889_650_414_499_6,
        1.379_008_574_103_742,
        -3.290_069_515_436_081,
        2.324_710_524_099_774,
        0.0,
    ],
];

/// Fifth-order weights b_i (the last row of [`A`]: first same as last).
pub const B: [f64; 7] = [
    0.096_460_766_818_065_23,
    0.01,
    0.479_889_650_414_499_6,
    1.379_008_574_103_742,
    -3.290_069_515_436_081,
    2.324_710_524_099_774,
    0.0,
];

/// Error weights e_i = b_i - b_hat_i (b_hat the embedded fourth-order weights).
pub const E: [f64; 7] = [
    0.001_780_011_052_225_777,
    0.000_816_434_459_656_746_9,
    -0.007_880_878_010_261_995,
    0.144_711_007_173_262_9,
    -0.582_357_165_452_555_2,
    0.458_082_105_929_186_97,
    -1.0 / 66.0,
];

/// The Tsitouras 5(4) pair as a [`Tableau`].
pub const TABLEAU: Tableau<7> = Tableau {
    c: C,
    a: A,
    b: B,
    e: E,
    order: 5,
    embedded_order: 4,
    fsal: true,
};

/// Weights b_i(theta) of the fourth-order continuous extension at theta in [0, 1] (module
/// docs): y(t + theta h) = y + h sum_i b_i(theta) k_i.
#[inline]
pub fn dense_weights(theta: f64) -> [f64; 7] {
    let t = theta;
    let t2 = t * t;
    [
        -1.053_088_497_729_021_6
            * t
            * (t - 1.329_989_018_975_141_2)
            * (t2 - 1.436_402_854_171_635_1 * t + 0.713_981_691_707_420_9),
        0.1017 * t2 * (t2 - 2.196_656_833_824_975_4 * t + 1.294_985_250_737_463_1),
        2.490_627_285_651_252_793
            * t2
            * (t2 - 2.385_356_454_720_616_57 * t + 1.578_034_682_080_924_86),
        -16.548_102_889_244_902_72
            * (t - 1.217_129_272_955_332_44)
            * (t - 0.616_204_060_378_000_89)
            * t2,
        47.379_521_962_819_281_22
            * (t - 1.203_071_208_372_362_603)
            * (t - 0.658_047_292_653_547_382)
            * t2,
        -34.870_657_861_496_609_74 * (t - 1.2) * (t - 2.0 / 3.0) * t2,
        2.5 * (t - 1.0) * (t - 0.6) * t2,
    ]
}

/// Adaptive Tsitouras 5(4) (`Default`: [`AdaptiveOptions::default`]), id `tsit5`: 6 rhs
/// evaluations per step (FSAL), fourth-order dense output without extra evaluations. Stops as
/// for [`super::Dopri5`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tsit5 {
    /// Options.
    pub opts: AdaptiveOptions,
}

impl Tsit5 {
    /// Tsit5 with the given tolerances and the other options at their defaults.
    pub fn new(rtol: f64, atol: f64) -> Result<Self, RodError> {
        Ok(Self {
            opts: AdaptiveOptions::with_tolerances(rtol, atol)?,
        })
    }

    /// Tsit5 with validated options (see [`AdaptiveOptions::validate`]).
    pub fn with_options(opts: AdaptiveOptions) -> Result<Self, RodError> {
        opts.validate()?;
        Ok(Self { opts })
    }
}

fn prepare_dense(_w: &mut FsalWork<7, 0>, _h: f64, _y: &[f64], _y_new: &[f64]) {}

#[inline]
fn dense(w: &FsalWork<7, 0>, t: f64, h: f64, y: &[f64], _y_new: &[f64], s: f64, o: &mut [f64]) {
    let bt = dense_weights((s - t) / h);
    let n = o.len();
    let y = &y[..n];
    let k: [&[f64]; 7] = std::array::from_fn(|j| &w.k[j][..n]);
    for i in 0..n {
        let mut acc = 0.0;
        for j in 0..7 {
            acc += bt[j] * k[j][i];
        }
        o[i] = y[i] + h * acc;
    }
}

fsal_pair!(
    Tsit5,
    7,
    0,
    TABLEAU,
    5,
    Controller::DOPRI5,
    prepare_dense,
    dense
);
adaptive_method!(Tsit5, FsalWork<7, 0>, "tsit5", 5);
