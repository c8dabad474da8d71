//! What a ROM run's wall time is made of: the integration alone (no samples built), the whole
//! `simulate` (samples included, as `RomRun::stats.wall_seconds` reports it), and one sample by
//! the fast path against the plain reference path (`sample_state`).
//!
//! `cargo run --release -p bend-rom --example sample_cost [-- ROUNDS [RTOL [METHOD]]]`
//! (METHOD `dopri5` or `dop853`; defaults 20 rounds, rtol = atol = 1e-6, dopri5). Prints the
//! medians.

use bend_rom::simulate::{build_system, integrate_system, sample_state, Sampler};
use bend_rom::{simulate, IntegratorConfig, RomConfig};
use rod_core::ansatz::Lorentzian;
use rod_core::run::{CancelToken, Never};
use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let rounds: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20);
    let rtol: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1e-6);
    let method = args.get(3).map(String::as_str).unwrap_or("dopri5");
    let lz = Lorentzian::new(1.2).unwrap();
    let mut cfg = RomConfig::paper_bend_propagation();
    cfg.integrator = match method {
        "dop853" => IntegratorConfig::dop853(rtol, rtol),
        _ => IntegratorConfig::dopri5(rtol, rtol),
    };
    let cancel = CancelToken::new();
    let (mut integ, mut whole, mut fast, mut reference) = (vec![], vec![], vec![], vec![]);
    let mut states: Vec<(f64, Vec<f64>)> = Vec::new();
    for round in 0..rounds {
        let (mut sys, y0) = build_system(lz, &cfg).unwrap();
        let raw = integrate_system(
            &mut sys,
            &y0,
            &cfg.integrator,
            cfg.t_end,
            cfg.output_interval,
            &cancel,
            &mut |t, y| {
                if round == 0 {
                    states.push((t, y.to_vec()));
                }
                ControlFlow::Continue(())
            },
        )
        .unwrap();
        integ.push(raw.stats.wall_seconds);
        let run = simulate(lz, &cfg, &mut Never, &cancel).unwrap();
        whole.push(run.stats.wall_seconds);
        let (mut plain, _) = build_system(lz, &cfg).unwrap();
        let mut sampler = Sampler::new(plain.clone());
        let t0 = Instant::now();
        for (t, y) in &states {
            black_box(sampler.sample(*t, y));
        }
        fast.push(t0.elapsed().as_secs_f64() / states.len() as f64);
        let t0 = Instant::now();
        for (t, y) in &states {
            black_box(sample_state(&mut plain, *t, y));
        }
        reference.push(t0.elapsed().as_secs_f64() / states.len() as f64);
        if round == 0 {
            println!(
                "{method} rtol {rtol:e}: {} steps, {} rhs, {} samples",
                run.stats.steps,
                run.stats.rhs_evals,
                run.samples.len()
            );
        }
    }
    println!(
        "medians of {rounds}: integration alone {:.3} ms, simulate (samples included) {:.3} ms; \
         one sample {:.2} us (reference path {:.2} us)",
        1e3 * median(integ),
        1e3 * median(whole),
        1e6 * median(fast),
        1e6 * median(reference)
    );
}
