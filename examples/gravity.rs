//! Gravity (with buoyancy) and a point load on the full rod, with the energy ledger closing:
//! E(t) - E(0) = W_muscle + W_ext - D, to the splitting's order (the residual shrinks 4x when
//! dt halves).
//!
//! `cargo run --release --example gravity`

use bendprop::cosserat_full::{simulate, FullModelConfig, FullSample, Gravity, TipLoad};
use bendprop::rod_core::run::{CancelToken, Never};
use std::error::Error;

fn residual(dt: f64, t_end: f64) -> Result<(f64, f64, f64), Box<dyn Error>> {
    let cfg = FullModelConfig::unfolding()
        .with_t_end(t_end)
        .with_stepper(bendprop::cosserat_full::StepperId::PositionVerlet, dt)
        // An arm of density 1042 kg/m^3 in sea water (1022 kg/m^3) sinks slowly.
        .with_forcing(Gravity::new([0.0, -9.81], 1022.0)?)
        .with_forcing(TipLoad::new([0.0, 2e-4])?);
    let r = simulate(&cfg, &mut Never, &CancelToken::new())?;
    let first: &FullSample = &r.samples[0];
    let worst = r
        .samples
        .iter()
        .map(|s| s.balance_residual(first).abs())
        .fold(0.0f64, f64::max);
    let last = r.samples.last().ok_or("no samples")?;
    Ok((worst, last.external_work, first.energy()))
}

fn run(t_end: f64) -> Result<(), Box<dyn Error>> {
    let (r1, w, e0) = residual(1e-5, t_end)?;
    let (r2, _, _) = residual(5e-6, t_end)?;
    println!("over {t_end} s: external work {w:.3e} J, E0 = {e0:.3e} J");
    println!(
        "worst balance residual: dt 1e-5 s {r1:.3e} J, dt 5e-6 s {r2:.3e} J (ratio {:.2})",
        r1 / r2
    );
    assert!(w != 0.0);
    assert!(r1 < 1e-6 * e0, "{r1}");
    assert!(r1 / r2 > 3.0, "second order: ratio {}", r1 / r2);
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    run(0.5)
}

#[test]
fn gravity_closes_the_ledger() {
    run(0.05).unwrap();
}
