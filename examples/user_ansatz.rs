//! A user curvature ansatz written with only the required methods (`names`, `curvature_jet`),
//! checked with `check_ansatz` and run through the ROM: a Gaussian bend
//! phi(s; mu, eps) = k eps exp(-(eps (s - mu))^2).
//!
//! `cargo run --release --example user_ansatz`

use bendprop::bend_rom::{simulate, RomConfig};
use bendprop::rod_core::ansatz::{check_ansatz, AnsatzRanges, CurvatureAnsatz, Jet};
use bendprop::rod_core::run::{CancelToken, Never};
use std::error::Error;

/// phi = k eps exp(-x^2), x = eps (s - mu), with q = (mu [m], eps [1/m]).
#[derive(Clone)]
struct Gaussian {
    k: f64,
}

impl CurvatureAnsatz<2> for Gaussian {
    fn names(&self) -> [&'static str; 2] {
        ["mu", "eps"]
    }

    /// phi and its (mu, eps) gradient and Hessian in closed form: with d = s - mu,
    /// x = eps d, g = exp(-x^2), phi = k eps g.
    fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        let (mu, eps, k) = (q[0], q[1], self.k);
        let d = s - mu;
        let x = eps * d;
        let g = (-x * x).exp();
        let phi = k * eps * g;
        // dphi/dmu = 2 k eps^2 x g, dphi/deps = k g (1 - 2 x^2).
        let p_mu = 2.0 * k * eps * eps * x * g;
        let p_eps = k * g * (1.0 - 2.0 * x * x);
        let p_mumu = 2.0 * k * eps.powi(3) * g * (2.0 * x * x - 1.0);
        let p_mueps = 2.0 * k * eps * x * g * (3.0 - 2.0 * x * x);
        let p_epseps = 2.0 * k * d * x * g * (2.0 * x * x - 3.0);
        Jet {
            value: phi,
            grad: [p_mu, p_eps],
            hess: [[p_mumu, p_mueps], [p_mueps, p_epseps]],
        }
    }

    fn check(&self, q: &[f64; 2]) -> Result<(), bendprop::rod_core::RodError> {
        bendprop::rod_core::error::finite("mu", q[0])?;
        bendprop::rod_core::error::positive("eps", q[1])?;
        Ok(())
    }
}

fn run(t_end: f64) -> Result<(), Box<dyn Error>> {
    let ansatz = Gaussian { k: 1.0 };
    // Every derivative against finite differences, the batched paths against the pointwise
    // ones, over a box of (mu, eps) and s in [0, 0.2].
    let report = check_ansatz(&ansatz, &AnsatzRanges::new([0.0, 20.0], [0.2, 150.0], 0.2)?);
    println!("{report}");
    assert!(report.passed());

    let mut cfg = RomConfig::paper_bend_propagation();
    cfg.t_end = t_end;
    let run = simulate(ansatz, &cfg, &mut Never, &CancelToken::new())?;
    let last = run.samples.last().ok_or("no samples")?;
    println!(
        "Gaussian bend: {} at t = {} s ({} steps, {} rhs, {:.1} ms); mu = {:.4} m, eps = {:.2} 1/m",
        run.stop.id(),
        run.t_reached,
        run.stats.steps,
        run.stats.rhs_evals,
        1e3 * run.stats.wall_seconds,
        last.q[0],
        last.q[1]
    );
    assert!(run.stop.is_normal_end());
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    run(1.25)
}

#[test]
fn user_ansatz_passes_the_checker_and_runs() {
    run(0.2).unwrap();
}
