//! A property test of an energy identity written against the public API only: for random
//! waves (speed, magnitude, steepness) and random initial bends, the ROM's energy balance
//! T + V^e + V^r + D - W_muscle stays at its initial value to the integrator's tolerance (1e-7
//! of E0 at rtol = atol = 1e-10), and
//! the dissipated energy never decreases.
//!
//! `cargo test --release --example energy_property` (or `cargo run --example energy_property`
//! for one case with its numbers).

use bendprop::bend_rom::{simulate, RomConfig};
use bendprop::drag_muscle::{Schedule, StiffeningWave};
use bendprop::rod_core::ansatz::Lorentzian;
use bendprop::rod_core::run::{CancelToken, Never};

/// Largest |balance(t) - balance(0)| / balance(0) and whether D(t) is non-decreasing.
fn balance_drift(v0: f64, beta0: f64, steep: f64, mu0: f64, eps0: f64) -> (f64, bool) {
    let mut cfg = RomConfig::paper_bend_propagation();
    cfg.t_end = 0.3;
    cfg.q0 = vec![mu0, eps0];
    // A tight tolerance: the identity then holds to ~1e-8 of E0 (at the default 1e-6 a
    // steep wave's muscle-power pulse leaves ~2e-5).
    cfg.integrator = bendprop::bend_rom::IntegratorConfig::dopri5(1e-10, 1e-10);
    cfg.activation = StiffeningWave::new(
        Schedule::Affine {
            intercept: 0.0,
            slope: v0,
        },
        Schedule::Constant { value: beta0 },
        steep,
    )
    .expect("valid wave")
    .into();
    let run = simulate(
        Lorentzian::new(1.2).expect("gain"),
        &cfg,
        &mut Never,
        &CancelToken::new(),
    )
    .expect("run");
    let b0 = run.samples[0].balance();
    let drift = run
        .samples
        .iter()
        .map(|s| ((s.balance() - b0) / b0).abs())
        .fold(0.0, f64::max);
    let monotone = run
        .samples
        .windows(2)
        .all(|w| w[1].dissipated >= w[0].dissipated - 1e-18);
    (drift, monotone)
}

fn main() {
    let (d, m) = balance_drift(0.16, 0.5, 200.0, 0.04, 100.0);
    println!("paper wave: energy balance drift {d:.2e} of E0, dissipation monotone: {m}");
}

#[cfg(test)]
mod tests {
    use super::balance_drift;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(12))]
        #[test]
        fn the_rom_energy_balance_closes(
            v0 in 0.02..0.4f64, beta0 in 0.0..=1.0f64, steep in 50.0..2000.0f64,
            mu0 in 0.02..0.12f64, eps0 in 40.0..120.0f64,
        ) {
            let (drift, monotone) = balance_drift(v0, beta0, steep, mu0, eps0);
            prop_assert!(drift < 1e-7, "drift {drift}");
            prop_assert!(monotone);
        }
    }
}
