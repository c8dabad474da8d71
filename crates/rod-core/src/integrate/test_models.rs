//! Test models with closed forms, shared by the integrator tests and the work-precision
//! benchmark (issue 7).
//!
//! Every model of [`TestModel`] is a two-dimensional mechanical system per unit mass with
//! state (q, p) = (position or angle, velocity). It carries its own state for the
//! [`SplitSystem`] steppers (drift/kick act on the fields) and is also an [`OdeSystem`] with
//! y = [q, p] for the first-order steppers (the `rhs` ignores the fields). Times are measured
//! from t = 0, where the model is in its initial state.
//!
//! - [`HarmonicOscillator`]: q'' = -omega^2 q, exact solution and energy;
//! - [`DampedOscillator`]: q'' = -c q' - omega^2 q (underdamped), whose kick integrates the
//!   damping exactly with [`phi1`] and books the dissipated energy; exact solution;
//! - [`Pendulum`]: theta'' = -omega0^2 sin theta, energy and exact period (so the exact state
//!   is known at every multiple of the period).
//!
//! Further [`OdeSystem`]s serve the stop and event tests: [`FallingBody`] (event g = height,
//! exact impact time), [`BlowUp`] (y' = y^2, finite-time blow-up) and [`VanDerPol`] (a limit
//! cycle of known period, with a non-terminal rising event at each upward zero crossing).

use super::{phi1, EventAction, EventDirection, OdeSystem, SplitSystem};
use crate::error::{finite, positive, RodError};
use std::f64::consts::PI;

/// A two-dimensional test model usable by every stepper (see the module docs).
pub trait TestModel: SplitSystem + OdeSystem {
    /// Short name, e.g. `oscillator` (as in `bendprop work-precision --model`).
    fn name(&self) -> &'static str;
    /// The state at t = 0, [q, p].
    fn initial_state(&self) -> [f64; 2];
    /// The current state of the split-system fields, [q, p].
    fn state(&self) -> [f64; 2];
    /// Puts the model back in its initial state (and zeroes any energy booking).
    fn reset(&mut self);
    /// Mechanical energy per unit mass [J/kg] of the state y = [q, p].
    fn energy(&self, y: [f64; 2]) -> f64;
    /// The exact state at time t [s], where known in closed form.
    fn exact(&self, t: f64) -> Option<[f64; 2]>;
    /// Period [s] of the undamped motion (the damped oscillator: 2 pi / omega_d).
    fn period(&self) -> f64;
}

fn check_state(q: f64, p: f64) -> Result<(), RodError> {
    finite("q0", q)?;
    finite("p0", p)?;
    Ok(())
}

/// Harmonic oscillator q'' = -omega^2 q (per unit mass), energy E = p^2/2 + omega^2 q^2/2,
/// exact solution q = q0 cos(omega t) + p0/omega sin(omega t).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicOscillator {
    /// Angular frequency omega [rad/s].
    pub omega: f64,
    /// Position q [m].
    pub q: f64,
    /// Velocity p = q' [m/s].
    pub p: f64,
    q0: f64,
    p0: f64,
}

impl HarmonicOscillator {
    /// Oscillator with `omega` > 0 [rad/s] started at (q0 [m], p0 [m/s]).
    pub fn new(omega: f64, q0: f64, p0: f64) -> Result<Self, RodError> {
        positive("omega", omega)?;
        check_state(q0, p0)?;
        Ok(Self {
            omega,
            q: q0,
            p: p0,
            q0,
            p0,
        })
    }
}

impl SplitSystem for HarmonicOscillator {
    fn drift(&mut self, h: f64) {
        self.q += h * self.p;
    }
    fn kick(&mut self, _t: f64, h: f64) {
        self.p -= h * self.omega * self.omega * self.q;
    }
}

impl OdeSystem for HarmonicOscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -self.omega * self.omega * y[0];
    }
}

impl TestModel for HarmonicOscillator {
    fn name(&self) -> &'static str {
        "oscillator"
    }
    fn initial_state(&self) -> [f64; 2] {
        [self.q0, self.p0]
    }
    fn state(&self) -> [f64; 2] {
        [self.q, self.p]
    }
    fn reset(&mut self) {
        self.q = self.q0;
        self.p = self.p0;
    }
    fn energy(&self, y: [f64; 2]) -> f64 {
        0.5 * y[1] * y[1] + 0.5 * self.omega * self.omega * y[0] * y[0]
    }
    fn exact(&self, t: f64) -> Option<[f64; 2]> {
        let w = self.omega;
        let (s, c) = (w * t).sin_cos();
        Some([
            self.q0 * c + self.p0 / w * s,
            -self.q0 * w * s + self.p0 * c,
        ])
    }
    fn period(&self) -> f64 {
        2.0 * PI / self.omega
    }
}

/// sum_{k>=k0} (-1)^k (2^k - m) z^(k - 1) / (k + 1)!, the series of psi (k0 = 2, m = 2) and
/// of -chi (k0 = 1, m = 1), summed to 30 terms (|z| < 1: truncation below 1e-25).
fn phi_series(z: f64, k0: u32, m: f64) -> f64 {
    let mut sum = 0.0;
    let mut zk = z.powi(k0 as i32 - 1);
    let mut fact: f64 = (1..=k0 + 1).map(f64::from).product();
    let mut pow2 = 2f64.powi(k0 as i32);
    for k in k0..k0 + 30 {
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        sum += sign * (pow2 - m) / fact * zk;
        zk *= z;
        fact *= f64::from(k + 2);
        pow2 *= 2.0;
    }
    sum
}

/// psi(z) = (1 - 2 phi1(z) + phi1(2 z)) / z (>= 0 for z >= 0), by its series for |z| < 1.
fn psi(z: f64) -> f64 {
    if z.abs() < 1.0 {
        phi_series(z, 2, 2.0)
    } else {
        (1.0 - 2.0 * phi1(z) + phi1(2.0 * z)) / z
    }
}

/// chi(z) = (phi1(z) - phi1(2 z)) / z, by its series for |z| < 1.
fn chi(z: f64) -> f64 {
    if z.abs() < 1.0 {
        -phi_series(z, 1, 1.0)
    } else {
        (phi1(z) - phi1(2.0 * z)) / z
    }
}

/// Damped oscillator q'' = -c q' - omega^2 q (per unit mass), underdamped (0 <= c < 2 omega).
///
/// Its kick solves v' = -c v + a, a = -omega^2 q (q frozen), exactly over the sub-step h:
/// v <- exp(-c h) v + phi1(c h) h a, and adds the energy dissipated in that sub-step,
/// D_h = int_0^h c v(tau)^2 dtau
///     = c h v0^2 phi1(2ch) + 2 v0 a h^2 c chi(ch) + a^2 h^2 psi(ch),
/// chi(z) = (phi1(z) - phi1(2z))/z, psi(z) = (1 - 2 phi1(z) + phi1(2z))/z (both by their
/// series for z < 1, so the booking is accurate to round-off relative to D_h), to [`DampedOscillator::dissipated`]. So
/// E(t) - E(0) = -dissipated holds to the splitting's order.
///
/// Exact solution (gamma = c/2, omega_d = sqrt(omega^2 - gamma^2)):
/// q = exp(-gamma t) (q0 cos omega_d t + (p0 + gamma q0)/omega_d sin omega_d t).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DampedOscillator {
    /// Angular frequency omega [rad/s].
    pub omega: f64,
    /// Damping rate c [1/s].
    pub c: f64,
    /// Position q [m].
    pub q: f64,
    /// Velocity p [m/s].
    pub p: f64,
    /// Energy per unit mass dissipated by the kicks so far [J/kg].
    pub dissipated: f64,
    q0: f64,
    p0: f64,
}

impl DampedOscillator {
    /// Damped oscillator with `omega` > 0 [rad/s], damping rate 0 <= `c` < 2 omega [1/s],
    /// started at (q0 [m], p0 [m/s]).
    pub fn new(omega: f64, c: f64, q0: f64, p0: f64) -> Result<Self, RodError> {
        positive("omega", omega)?;
        crate::error::non_negative("c", c)?;
        if c >= 2.0 * omega {
            return Err(RodError::OutOfRange {
                field: "c",
                value: c,
                range: "[0, 2 omega) (underdamped)",
            });
        }
        check_state(q0, p0)?;
        Ok(Self {
            omega,
            c,
            q: q0,
            p: p0,
            dissipated: 0.0,
            q0,
            p0,
        })
    }

    /// Damped angular frequency omega_d = sqrt(omega^2 - c^2/4) [rad/s].
    pub fn omega_d(&self) -> f64 {
        (self.omega * self.omega - 0.25 * self.c * self.c).sqrt()
    }
}

impl SplitSystem for DampedOscillator {
    fn drift(&mut self, h: f64) {
        self.q += h * self.p;
    }
    fn kick(&mut self, _t: f64, h: f64) {
        let a = -self.omega * self.omega * self.q;
        let v0 = self.p;
        let z = self.c * h;
        self.dissipated +=
            z * v0 * v0 * phi1(2.0 * z) + 2.0 * v0 * a * h * z * chi(z) + a * a * h * h * psi(z);
        self.p = (-z).exp() * v0 + phi1(z) * h * a;
    }
}

impl OdeSystem for DampedOscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -self.c * y[1] - self.omega * self.omega * y[0];
    }
}

impl TestModel for DampedOscillator {
    fn name(&self) -> &'static str {
        "damped-oscillator"
    }
    fn initial_state(&self) -> [f64; 2] {
        [self.q0, self.p0]
    }
    fn state(&self) -> [f64; 2] {
        [self.q, self.p]
    }
    fn reset(&mut self) {
        self.q = self.q0;
        self.p = self.p0;
        self.dissipated = 0.0;
    }
    fn energy(&self, y: [f64; 2]) -> f64 {
        0.5 * y[1] * y[1] + 0.5 * self.omega * self.omega * y[0] * y[0]
    }
    fn exact(&self, t: f64) -> Option<[f64; 2]> {
        let g = 0.5 * self.c;
        let wd = self.omega_d();
        let (s, co) = (wd * t).sin_cos();
        let e = (-g * t).exp();
        let b = (self.p0 + g * self.q0) / wd;
        Some([
            e * (self.q0 * co + b * s),
            e * (self.p0 * co - (g * b + wd * self.q0) * s),
        ])
    }
    fn period(&self) -> f64 {
        2.0 * PI / self.omega_d()
    }
}

/// Complete elliptic integral of the first kind K(k) = pi / (2 AGM(1, sqrt(1 - k^2))),
/// modulus 0 <= k < 1.
pub fn elliptic_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0, (1.0 - k * k).sqrt());
    for _ in 0..60 {
        if (a - b).abs() <= 1e-16 * a {
            break;
        }
        let an = 0.5 * (a + b);
        b = (a * b).sqrt();
        a = an;
    }
    PI / (a + b)
}

/// Nonlinear pendulum theta'' = -omega0^2 sin theta (omega0^2 = g/l), energy
/// E = p^2/2 + omega0^2 (1 - cos theta) [J/kg per unit m l^2], librating (E < 2 omega0^2).
///
/// No closed-form trajectory is provided, but the period is exact:
/// T = 4 K(k) / omega0 with k = sin(theta_max/2), cos theta_max = 1 - E/omega0^2, so the state
/// at every multiple of T equals the initial state ([`TestModel::exact`] returns it there and
/// `None` elsewhere).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pendulum {
    /// omega0 = sqrt(g/l) [rad/s].
    pub omega0: f64,
    /// Angle from the downward vertical theta [rad].
    pub theta: f64,
    /// Angular velocity p = theta' [rad/s].
    pub p: f64,
    theta0: f64,
    p0: f64,
}

impl Pendulum {
    /// Pendulum with `omega0` > 0 [rad/s] started at (theta0 [rad], p0 [rad/s]); the energy
    /// must be below the separatrix, E < 2 omega0^2.
    pub fn new(omega0: f64, theta0: f64, p0: f64) -> Result<Self, RodError> {
        positive("omega0", omega0)?;
        check_state(theta0, p0)?;
        let s = Self {
            omega0,
            theta: theta0,
            p: p0,
            theta0,
            p0,
        };
        let e = s.energy([theta0, p0]);
        if e >= 2.0 * omega0 * omega0 {
            return Err(RodError::OutOfRange {
                field: "energy",
                value: e,
                range: "[0, 2 omega0^2) (libration)",
            });
        }
        Ok(s)
    }

    /// Amplitude theta_max [rad] of the libration.
    pub fn amplitude(&self) -> f64 {
        let e = self.energy([self.theta0, self.p0]);
        (1.0 - e / (self.omega0 * self.omega0))
            .clamp(-1.0, 1.0)
            .acos()
    }
}

impl SplitSystem for Pendulum {
    fn drift(&mut self, h: f64) {
        self.theta += h * self.p;
    }
    fn kick(&mut self, _t: f64, h: f64) {
        self.p -= h * self.omega0 * self.omega0 * self.theta.sin();
    }
}

impl OdeSystem for Pendulum {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -self.omega0 * self.omega0 * y[0].sin();
    }
}

impl TestModel for Pendulum {
    fn name(&self) -> &'static str {
        "pendulum"
    }
    fn initial_state(&self) -> [f64; 2] {
        [self.theta0, self.p0]
    }
    fn state(&self) -> [f64; 2] {
        [self.theta, self.p]
    }
    fn reset(&mut self) {
        self.theta = self.theta0;
        self.p = self.p0;
    }
    fn energy(&self, y: [f64; 2]) -> f64 {
        0.5 * y[1] * y[1] + self.omega0 * self.omega0 * (1.0 - y[0].cos())
    }
    fn exact(&self, t: f64) -> Option<[f64; 2]> {
        let n = t / self.period();
        if (n - n.round()).abs() < 1e-12 {
            Some(self.initial_state())
        } else {
            None
        }
    }
    fn period(&self) -> f64 {
        4.0 * elliptic_k((0.5 * self.amplitude()).sin()) / self.omega0
    }
}

/// A body falling under constant gravity, y = [height, velocity], y'' = -g, with one event
/// g_0 = height (impact). Exact impact time t* = (v0 + sqrt(v0^2 + 2 g h0)) / g.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FallingBody {
    /// Gravitational acceleration g [m/s^2].
    pub g: f64,
}

impl FallingBody {
    /// Falling body with `g` > 0 [m/s^2].
    pub fn new(g: f64) -> Result<Self, RodError> {
        Ok(Self {
            g: positive("g", g)?,
        })
    }

    /// Exact impact time [s] from height `h0` > 0 [m] and upward velocity `v0` [m/s].
    pub fn impact_time(&self, h0: f64, v0: f64) -> f64 {
        (v0 + (v0 * v0 + 2.0 * self.g * h0).sqrt()) / self.g
    }
}

impl OdeSystem for FallingBody {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -self.g;
    }
    fn n_events(&self) -> usize {
        1
    }
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0];
    }
}

/// y' = y^2 (1-D), exact y = y0 / (1 - y0 t), which blows up at t = 1/y0 for y0 > 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BlowUp;

impl BlowUp {
    /// Exact solution at t [s] from y(0) = `y0`.
    pub fn exact(y0: f64, t: f64) -> f64 {
        y0 / (1.0 - y0 * t)
    }
}

impl OdeSystem for BlowUp {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[0] * y[0];
    }
}

/// Period of the Van der Pol limit cycle for mu = 1 [s] (the reference value of the
/// literature, 6.6632868593231301896996820305...).
pub const VAN_DER_POL_PERIOD_MU_1: f64 = 6.663_286_859_323_130_189_699_682;

/// The Van der Pol oscillator x'' = mu (1 - x^2) x' - x, y = [x, x'], with one event function
/// g_0 = x, [`EventDirection::Rising`] and [`EventAction::NonTerminal`]: each upward zero
/// crossing is reported and the integration goes on, so the period of the limit cycle is the
/// difference of successive event times ([`VAN_DER_POL_PERIOD_MU_1`] for mu = 1). Stiff for
/// large mu.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VanDerPol {
    /// Damping parameter mu >= 0 [-].
    pub mu: f64,
}

impl VanDerPol {
    /// Van der Pol oscillator with `mu` >= 0 (finite).
    pub fn new(mu: f64) -> Result<Self, RodError> {
        Ok(Self {
            mu: crate::error::non_negative("mu", mu)?,
        })
    }
}

impl OdeSystem for VanDerPol {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = self.mu * (1.0 - y[0] * y[0]) * y[1] - y[0];
    }
    fn n_events(&self) -> usize {
        1
    }
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0];
    }
    fn event_direction(&self, _k: usize) -> EventDirection {
        EventDirection::Rising
    }
    fn event_action(&self, _k: usize) -> EventAction {
        EventAction::NonTerminal
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn psi_series_matches_direct_formula_at_the_switch() {
        let z = 1.0;
        let direct = (1.0 - 2.0 * phi1(z) + phi1(2.0 * z)) / z;
        let series = psi(1.0 - 1e-12);
        assert!((direct - series).abs() < 1e-12, "{direct} {series}");
        // Two series terms; the third, 7 z^3 / 60, is 1.2e-19.
        assert!((psi(1e-6) - (1e-6 / 3.0 - 1e-12 / 4.0)).abs() < 1e-18);
        let direct = (phi1(z) - phi1(2.0 * z)) / z;
        assert!((direct - chi(1.0 - 1e-12)).abs() < 1e-12);
        assert!((chi(1e-9) - 0.5).abs() < 1e-9);
    }

    #[test]
    fn small_amplitude_pendulum_period_tends_to_linear() {
        let p = Pendulum::new(2.0, 1e-4, 0.0).unwrap();
        assert!((p.period() - PI).abs() < 1e-8);
        // K(sin 45 deg) = 1.854074677301372 (Abramowitz & Stegun Table 17.1).
        assert!((elliptic_k(0.5f64.sqrt()) - 1.854_074_677_301_372).abs() < 1e-14);
    }
}
