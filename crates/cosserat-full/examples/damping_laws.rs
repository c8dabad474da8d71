//! Literal against scaled damping on the paper's bend-propagation run (dt = 1e-5, N = 100):
//! `cargo run --release -p cosserat-full --example damping_laws`. Prints, per law, (mu, eps)
//! from the fit crate's projection (k = 1.2) at a few times, the largest peak curvature after
//! the initial transient (t >= 0.2 s), where the bend stops (largest mu reached) and when the
//! curvature peak first reaches 0.95 L0.

use cosserat_full::{simulate, FullModelConfig};
use fit::{project_series, ProjectOptions, Samples};
use rod_core::ansatz::Lorentzian;
use rod_core::params::DampingParams;
use rod_core::run::{CancelToken, Never};

fn main() {
    let rod = FullModelConfig::bend_propagation().rod;
    let nu = 0.01 / rod.rho_a(0.0);
    let laws = [
        ("table-i-literal", DampingParams::table_i_literal()),
        ("elastica-octopus", DampingParams::elastica_octopus()),
        (
            "mass-proportional nu=0.0306",
            DampingParams::mass_proportional(nu, &rod),
        ),
    ];
    let ansatz = Lorentzian::new(1.2).expect("k > 0");
    for (name, d) in laws {
        let cfg = FullModelConfig::bend_propagation().with_damping(d);
        let r = simulate(&cfg, &mut Never, &CancelToken::new()).expect("valid");
        let frames: Vec<Samples> = r
            .samples
            .iter()
            .map(|s| {
                Samples::with_weights(r.s_internal.clone(), s.kappa.clone(), r.weights.clone())
            })
            .collect::<Result<_, _>>()
            .expect("finite samples");
        let fits = project_series(&ansatz, &frames, &ProjectOptions::default());
        let l0 = cfg.rod.length;
        let mut mu_max: f64 = 0.0;
        let mut peak_after: f64 = 0.0;
        let mut t_tip = None;
        print!(
            "{name}: stop {} wall {:.2} s;",
            r.stop.id(),
            r.stats.wall_seconds
        );
        for (s, f) in r.samples.iter().zip(&fits) {
            if let Ok(f) = f {
                mu_max = mu_max.max(f.params[0]);
                let show = [0.25, 0.5, 0.75, 1.0, 1.25]
                    .iter()
                    .any(|t| (s.t - t).abs() < 1e-9);
                if show {
                    print!(
                        " t={:.2}: mu={:.4} eps={:.1} peak={:.1}@{:.3};",
                        s.t, f.params[0], f.params[1], s.peak_kappa, s.s_peak
                    );
                }
            }
            if s.t >= 0.2 {
                peak_after = peak_after.max(s.peak_kappa);
            }
            if t_tip.is_none() && s.s_peak >= 0.95 * l0 {
                t_tip = Some(s.t);
            }
        }
        println!();
        println!(
            "  max peak kappa (t >= 0.2 s) = {peak_after:.1} 1/m, largest mu = {mu_max:.4} m, \
             peak reaches 0.95 L0 at {}",
            t_tip.map_or("never".to_string(), |t| format!("t = {t:.3} s"))
        );
    }
}
