//! Classical fixed-step Runge-Kutta 4 (to be completed: see the integrate issue).

/// Fixed-step RK4 with step `dt` [s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk4 {
    /// Step size [s].
    pub dt: f64,
}
