//! The Lorentzian with its gain as a third coordinate, q = (mu, eps, k), against the paper's
//! 2-coordinate model (k = 1.2 fixed), both tracking the full Cosserat rod on the paper's bend
//! propagation: the full rod's curvature is projected onto each family at every 1 ms sample
//! (`fit::project_series`, Voronoi weights), and each ROM's (mu, eps) is compared with the
//! projection of its own family (and the 3-coordinate ROM also with the 2-coordinate
//! projection). A measurement, not a tuning: both ROMs run the paper's Table I parameters.
//!
//! `cargo run --release -p bend-rom --example gain_coordinate`

use bend_rom::{simulate, RomConfig, RomRun};
use cosserat_full::config::FullModelConfig;
use cosserat_full::simulate::simulate as simulate_full;
use fit::{project_series, ProjectOptions, Samples};
use rod_core::ansatz::{Lorentzian, LorentzianGain};
use rod_core::run::{CancelToken, Never};

/// RMS over the common samples of (mu_rom - mu_full) [m] and (eps_rom - eps_full) [1/m].
fn rms(rom: &RomRun, full: &[Option<(f64, [f64; 3])>], t_max: f64) -> (f64, f64, usize) {
    let (mut sm, mut se, mut n) = (0.0, 0.0, 0usize);
    for (s, f) in rom.samples.iter().zip(full) {
        if let Some((t, q)) = f {
            if *t > t_max + 1e-12 || (s.t - t).abs() > 1e-9 {
                continue;
            }
            sm += (s.q[0] - q[0]).powi(2);
            se += (s.q[1] - q[1]).powi(2);
            n += 1;
        }
    }
    let n1 = n.max(1) as f64;
    ((sm / n1).sqrt(), (se / n1).sqrt(), n)
}

fn main() {
    let full = simulate_full(
        &FullModelConfig::bend_propagation(),
        &mut rod_core::run::Never,
        &rod_core::run::CancelToken::new(),
    )
    .expect("full run");
    let frames: Vec<Samples> = full
        .samples
        .iter()
        .map(|s| {
            Samples::with_weights(
                full.s_internal.clone(),
                s.kappa.clone(),
                full.weights.clone(),
            )
            .expect("samples")
        })
        .collect();
    let opts = ProjectOptions::default();
    let lz = Lorentzian::new(1.2).expect("k");
    let p2: Vec<Option<(f64, [f64; 3])>> = project_series(&lz, &frames, &opts)
        .iter()
        .zip(&full.samples)
        .map(|(r, s)| {
            r.as_ref()
                .ok()
                .map(|f| (s.t, [f.params[0], f.params[1], 1.2]))
        })
        .collect();
    let p3: Vec<Option<(f64, [f64; 3])>> = project_series(&LorentzianGain, &frames, &opts)
        .iter()
        .zip(&full.samples)
        .map(|(r, s)| r.as_ref().ok().map(|f| (s.t, f.params)))
        .collect();

    let cfg2 = RomConfig::paper_bend_propagation();
    let mut cfg3 = cfg2.clone();
    cfg3.q0 = vec![cfg2.q0[0], cfg2.q0[1], 1.2];
    cfg3.qdot0 = vec![];
    // det M is in other units with a dimensionless third coordinate: no threshold.
    cfg3.det_threshold = 0.0;
    let cancel = CancelToken::new();
    let rom2 = simulate(lz, &cfg2, &mut Never, &cancel).expect("2-coordinate ROM");
    let rom3 = simulate(LorentzianGain, &cfg3, &mut Never, &cancel).expect("3-coordinate ROM");
    let t_max = full.t_reached.min(rom2.t_reached).min(rom3.t_reached);
    println!(
        "full rod: {} samples to t = {} s; failed projections: {} (2 coordinates), {} (3)",
        full.samples.len(),
        full.t_reached,
        p2.iter().filter(|p| p.is_none()).count(),
        p3.iter().filter(|p| p.is_none()).count()
    );
    println!(
        "ROM 2 coordinates: {} at {} s; ROM 3 coordinates: {} at {} s",
        rom2.stop, rom2.t_reached, rom3.stop, rom3.t_reached
    );
    println!("\n| t [s] | mu full (2) | mu ROM 2 | mu full (3) | mu ROM 3 | eps full (2) | eps ROM 2 | eps full (3) | eps ROM 3 | k full (3) | k ROM 3 |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for t in [0.0, 0.25, 0.5, 0.75, 1.0, 1.25] {
        if t > t_max + 1e-12 {
            continue;
        }
        let i = (t / cfg2.output_interval).round() as usize;
        let (Some(Some((_, f2))), Some(Some((_, f3)))) = (p2.get(i), p3.get(i)) else {
            continue;
        };
        let (a, b) = (&rom2.samples[i], &rom3.samples[i]);
        println!(
            "| {t} | {:.4} | {:.4} | {:.4} | {:.4} | {:.2} | {:.2} | {:.2} | {:.2} | {:.3} | {:.3} |",
            f2[0], a.q[0], f3[0], b.q[0], f2[1], a.q[1], f3[1], b.q[1], f3[2], b.q[2]
        );
    }
    let (m2, e2, n2) = rms(&rom2, &p2, t_max);
    let (m3, e3, n3) = rms(&rom3, &p3, t_max);
    let (m32, e32, n32) = rms(&rom3, &p2, t_max);
    println!("\nRMS over t in [0, {t_max}] s (1 ms samples):");
    println!("| ROM | against | samples | RMS mu [mm] | RMS eps [1/m] |");
    println!("|---|---|---|---|---|");
    println!(
        "| 2 coordinates (k = 1.2) | full projected, k = 1.2 | {n2} | {:.3} | {e2:.3} |",
        m2 * 1e3
    );
    println!(
        "| 3 coordinates (k free) | full projected, k free | {n3} | {:.3} | {e3:.3} |",
        m3 * 1e3
    );
    println!(
        "| 3 coordinates (k free) | full projected, k = 1.2 | {n32} | {:.3} | {e32:.3} |",
        m32 * 1e3
    );
    println!(
        "ratios 3 / 2 (own projections): mu {:.2}, eps {:.2}",
        m3 / m2,
        e3 / e2
    );
}
