//! A custom activation in both models: a stiffening band with two fronts (the arm is stiff
//! between a trailing and a leading front that travel together), run through the ROM and the
//! full rod on the bend-propagation scenario and compared; and a user law written with the
//! paper's formula, which reproduces the built-in wave's run.
//!
//! `cargo run --release --example custom_activation`

use bendprop::drag_muscle::{Activation, ActivationLaw, StiffeningWave};
use bendprop::scenario::{compare, run_rom, RunOptions, Scenario};
use std::error::Error;

/// u(s, t) = beta (f(a (s - alpha_lead)) - f(a (s - alpha_trail))), f(x) = 1 / (1 + e^x): 1 in
/// the band between the fronts, 0 outside; both fronts move at speed v [m/s].
struct TwoFronts {
    beta: f64,
    steepness: f64,
    lead0: f64,
    width: f64,
    v: f64,
}

impl Activation for TwoFronts {
    fn u(&self, s: f64, t: f64) -> f64 {
        let lead = self.lead0 + self.v * t;
        let f = |x: f64| StiffeningWave::switch(self.steepness * x);
        self.beta * (f(s - lead) - f(s - (lead - self.width)))
    }
    fn du_dt(&self, s: f64, t: f64) -> f64 {
        // d/dt f(a (s - alpha(t))) = a alpha' f (1 - f) for each front.
        let lead = self.lead0 + self.v * t;
        let g = |x: f64| self.steepness * self.v * StiffeningWave::switch_slope(self.steepness * x);
        self.beta * (g(s - lead) - g(s - (lead - self.width)))
    }
}

/// The paper's wave written as a user law: u = beta / (1 + exp(a (s - alpha(t)))).
struct PaperWave(StiffeningWave);

impl Activation for PaperWave {
    fn u(&self, s: f64, t: f64) -> f64 {
        let w = &self.0;
        w.magnitude(t) / (1.0 + (w.steepness * (s - w.alpha.eval(t))).exp())
    }
    fn du_dt(&self, s: f64, t: f64) -> f64 {
        self.0.du_dt(s, t)
    }
}

fn run(t_end: f64) -> Result<(), Box<dyn Error>> {
    let mut sc = Scenario::builtin("bend-propagation")?;
    sc.set_t_end(t_end)?;

    // 1. The band in both models and their comparison.
    let band = ActivationLaw::custom(TwoFronts {
        beta: 0.5,
        steepness: 200.0,
        lead0: 0.06,
        width: 0.05,
        v: 0.16,
    });
    let opts = RunOptions {
        activation: Some(band),
        ..RunOptions::default()
    };
    let c = compare(&sc, &opts)?;
    println!(
        "two-front band: ROM {} / full {} at t = {} s; mu RMS {:.2} mm, eps RMS {:.2} 1/m over {} samples",
        c.rom.stop.id(),
        c.full.stop.id(),
        c.rom.t_reached,
        1e3 * c.diff.mu_rms,
        c.diff.eps_rms,
        c.diff.n
    );
    assert!(c.rom.stop.is_normal_end() && c.full.stop.is_normal_end());
    // The energy balance of each model closes with the user law's muscle work.
    for run in [&c.rom, &c.full] {
        let (a, b) = (&run.samples[0], run.samples.last().ok_or("no samples")?);
        let bal = |s: &bendprop::scenario::Sample| {
            s.kinetic + s.elastic + s.muscle + s.dissipated - s.muscle_work
        };
        let drift = (bal(b) - bal(a)).abs() / bal(a);
        println!(
            "  {}: energy balance drift {drift:.2e} of E0",
            run.model.id()
        );
        assert!(drift < 1e-4, "{drift}");
    }

    // 2. A user law equal to the built-in wave reproduces the built-in run.
    let wave = sc.activation.clone().ok_or("the scenario has a wave")?;
    let builtin = run_rom(&sc, &RunOptions::default())?;
    let user = run_rom(
        &sc,
        &RunOptions {
            activation: Some(ActivationLaw::custom(PaperWave(wave))),
            ..RunOptions::default()
        },
    )?;
    let worst = builtin
        .samples
        .iter()
        .zip(&user.samples)
        .map(|(a, b)| {
            ((a.mu - b.mu) / a.mu)
                .abs()
                .max(((a.eps - b.eps) / a.eps).abs())
        })
        .fold(0.0f64, f64::max);
    println!("user law with the paper's formula vs the built-in wave: {worst:.1e} relative");
    assert!(worst < 1e-10, "{worst}");
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    run(1.25)
}

#[test]
fn custom_activation_runs_in_both_models() {
    run(0.1).unwrap();
}
