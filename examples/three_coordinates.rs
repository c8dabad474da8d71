//! The Lorentzian with its gain as a third coordinate, q = (mu, eps, k), through the ROM's
//! public run path (any ansatz of any N): the 2- and 3-coordinate models on the paper's bend
//! propagation, side by side, with their energy balance.
//!
//! `cargo run --release --example three_coordinates`

use bendprop::bend_rom::{simulate, RomConfig, RomRun};
use bendprop::rod_core::ansatz::{Lorentzian, LorentzianGain};
use bendprop::rod_core::run::{CancelToken, Never};
use std::error::Error;

fn drift(r: &RomRun) -> f64 {
    let b0 = r.samples[0].balance();
    r.samples
        .iter()
        .map(|s| ((s.balance() - b0) / b0).abs())
        .fold(0.0, f64::max)
}

fn run(t_end: f64) -> Result<(), Box<dyn Error>> {
    let mut cfg = RomConfig::paper_bend_propagation();
    cfg.t_end = t_end;
    let two = simulate(Lorentzian::new(1.2)?, &cfg, &mut Never, &CancelToken::new())?;
    // The third coordinate starts at the paper's gain; det M(q) is now a 3 x 3 determinant in
    // other units, so the paper's threshold 1e-16 (set for (mu, eps)) is switched off.
    let mut cfg3 = cfg.clone();
    cfg3.q0 = vec![cfg.q0[0], cfg.q0[1], 1.2];
    cfg3.qdot0 = vec![0.0; 3];
    cfg3.det_threshold = 0.0;
    let three = simulate(LorentzianGain, &cfg3, &mut Never, &CancelToken::new())?;
    println!("coordinates: {:?} and {:?}", two.names, three.names);
    for t in [0.25, 0.5, 1.0].into_iter().filter(|&t| t <= t_end) {
        let (a, b) = (
            two.sample_near(t).ok_or("sample")?,
            three.sample_near(t).ok_or("sample")?,
        );
        println!(
            "t = {t}: 2-coord mu {:.4} eps {:.2} | 3-coord mu {:.4} eps {:.2} k {:.3}",
            a.q[0], a.q[1], b.q[0], b.q[1], b.q[2]
        );
    }
    let (d2, d3) = (drift(&two), drift(&three));
    println!("energy balance drift: {d2:.1e} / {d3:.1e} of E0");
    assert!(two.stop.is_normal_end() && three.stop.is_normal_end());
    assert!(d2 < 1e-5 && d3 < 1e-5, "{d2} {d3}");
    assert_eq!(three.samples[0].q.len(), 3);
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    run(1.25)
}

#[test]
fn three_coordinates_runs() {
    run(0.2).unwrap();
}
