//! Adaptive Dormand-Prince 5(4) with dense output and events (to be completed).

/// Tolerances and step controls of [`Dopri5`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5Options {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Initial step [s] (None: automatic).
    pub h_init: Option<f64>,
    /// Step-size floor [s]: a smaller step stops with `StepSizeFloor`.
    pub h_min: f64,
    /// Largest step [s].
    pub h_max: f64,
    /// Maximum number of accepted + rejected steps.
    pub max_steps: usize,
}

/// Adaptive Dormand-Prince 5(4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5 {
    /// Options.
    pub opts: Dopri5Options,
}
