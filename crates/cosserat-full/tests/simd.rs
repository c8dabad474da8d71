//! The kick is compiled once per instruction set and picked at run time (`FullRod::set_simd`):
//! the vector and the portable variants must give the same bits, for both steppers and every
//! forcing on.

use cosserat_full::{FullModelConfig, FullRod, StepperId};
use rod_core::integrate::SplitStepper;
use rod_core::params::DampingParams;

fn run(simd: bool, stepper: StepperId, damping: DampingParams, steps: usize) -> Vec<u64> {
    let cfg = FullModelConfig::bend_propagation()
        .with_damping(damping)
        .with_stepper(stepper, 1e-5);
    let mut rod = FullRod::new(&cfg).unwrap();
    rod.set_simd(simd);
    let split = stepper.splitting();
    for k in 0..steps {
        split.step(&mut rod, k as f64 * cfg.dt, cfg.dt);
    }
    let ledger = rod.ledger();
    let st = rod.state();
    st.x.iter()
        .chain(&st.y)
        .chain(&st.vx)
        .chain(&st.vy)
        .chain(&st.theta)
        .chain(&st.omega)
        .chain([
            &ledger.dissipated_drag,
            &ledger.dissipated_damping,
            &ledger.muscle_work,
        ])
        .map(|v| v.to_bits())
        .collect()
}

#[test]
fn vector_and_portable_kicks_give_the_same_bits() {
    for (stepper, damping) in [
        (StepperId::PositionVerlet, DampingParams::table_i_literal()),
        (StepperId::Pefrl, DampingParams::elastica_octopus()),
    ] {
        // 3000 steps = 30 ms: the wave, drag and damping all act, and the frames are
        // resynchronised twice (every 1024 drifts).
        let a = run(true, stepper, damping, 3000);
        let b = run(false, stepper, damping, 3000);
        assert_eq!(a.len(), b.len());
        let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        assert_eq!(differ, 0, "{stepper:?}: {differ} values differ");
    }
}
