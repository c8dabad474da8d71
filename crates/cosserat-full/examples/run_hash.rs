//! Bit fingerprints of full-rod runs, to show that a change of the run loop or of the sampling
//! leaves the results unchanged: `cargo run --release -p cosserat-full --example run_hash`.
//!
//! For each run, an FNV-1a hash over the bits of every sample (t, the energies and the ledger,
//! peak curvature and its arc length, the tip, then kappa, x and y), the step and kick counts,
//! t_reached and the stop id. Runs: the paper's bend propagation and unfolding (whole
//! horizons, dt = 1e-5), and short runs over the loop's corner cases: PEFRL with the octopus
//! damping, a forcing plug-in, a step that does not divide the output interval nor the
//! horizon, a diverging step, an observer stop and a cancelled run.

use cosserat_full::{simulate, FullModelConfig, FullRun, FullSample, Gravity, StepperId};
use rod_core::params::DampingParams;
use rod_core::run::{CancelToken, Never, Observe};
use std::ops::ControlFlow;

struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn u64(&mut self, v: u64) {
        for b in v.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn f(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn all(&mut self, v: &[f64]) {
        for &x in v {
            self.f(x);
        }
    }
}

fn hash(r: &FullRun) -> u64 {
    let mut h = Fnv::new();
    for s in &r.samples {
        for v in [
            s.t,
            s.kinetic,
            s.elastic,
            s.muscle,
            s.dissipated,
            s.dissipated_damping,
            s.dissipated_drag,
            s.muscle_work,
            s.external_work,
            s.peak_kappa,
            s.s_peak,
            s.tip[0],
            s.tip[1],
        ] {
            h.f(v);
        }
        h.all(&s.kappa);
        h.all(&s.x);
        h.all(&s.y);
    }
    h.u64(r.stats.steps);
    h.u64(r.stats.kicks);
    h.f(r.t_reached);
    for b in r.stop.id().bytes() {
        h.u64(u64::from(b));
    }
    h.0
}

fn go(name: &str, cfg: &FullModelConfig, obs: &mut dyn Observe<FullSample>, cancel: &CancelToken) {
    let r = simulate(cfg, obs, cancel).expect("valid configuration");
    println!(
        "{name:<34} {:016x}  samples {:>5}  steps {:>6}  stop {}",
        hash(&r),
        r.samples.len(),
        r.stats.steps,
        r.stop.id()
    );
}

fn main() {
    let bp = FullModelConfig::bend_propagation();
    let none = CancelToken::new();
    go("bend-propagation", &bp, &mut Never, &none);
    go(
        "unfolding",
        &FullModelConfig::unfolding(),
        &mut Never,
        &none,
    );
    go(
        "bp pefrl octopus 0.1 s",
        &bp.clone()
            .with_damping(DampingParams::elastica_octopus())
            .with_stepper(StepperId::Pefrl, 1e-5)
            .with_t_end(0.1),
        &mut Never,
        &none,
    );
    go(
        "bp gravity 0.1 s",
        &bp.clone()
            .with_forcing(Gravity::new([0.0, -9.81], 1022.0).expect("valid"))
            .with_t_end(0.1),
        &mut Never,
        &none,
    );
    go(
        "bp dt 3.7e-5, t_end 0.1234 s",
        &bp.clone()
            .with_stepper(StepperId::PositionVerlet, 3.7e-5)
            .with_t_end(0.1234),
        &mut Never,
        &none,
    );
    go(
        "bp dt 1e-3 (diverges)",
        &bp.clone()
            .with_stepper(StepperId::PositionVerlet, 1e-3)
            .with_t_end(0.5),
        &mut Never,
        &none,
    );
    let mut n = 0;
    go(
        "bp observer stop at sample 17",
        &bp.clone().with_t_end(0.1),
        &mut |_: &FullSample| {
            n += 1;
            if n > 17 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
        &none,
    );
    let token = CancelToken::new();
    let t2 = token.clone();
    let mut m = 0;
    go(
        "bp cancelled after sample 9",
        &bp.with_t_end(0.1),
        &mut |_: &FullSample| {
            m += 1;
            if m > 9 {
                t2.cancel();
            }
            ControlFlow::Continue(())
        },
        &token,
    );
}
