//! The kick is compiled once per instruction set and picked at run time (`FullRod::set_simd`):
//! the vector and the portable variants must give the same bits, for both steppers and every
//! forcing on, with and without forcing plug-ins.

use cosserat_full::{FullModelConfig, FullRod, Gravity, StepperId, TipLoad};
use rod_core::integrate::SplitStepper;
use rod_core::params::DampingParams;

fn run(
    simd: bool,
    stepper: StepperId,
    damping: DampingParams,
    plug_ins: bool,
    steps: usize,
) -> Vec<u64> {
    let mut cfg = FullModelConfig::bend_propagation()
        .with_damping(damping)
        .with_stepper(stepper, 1e-5);
    if plug_ins {
        // The kick's variant with forcing plug-ins.
        cfg = cfg
            .with_forcing(Gravity::new([0.0, -9.81], 1022.0).unwrap())
            .with_forcing(TipLoad::new([1e-4, -1e-4]).unwrap());
    }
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
            &ledger.external_work,
        ])
        .map(|v| v.to_bits())
        .collect()
}

#[test]
fn vector_and_portable_kicks_give_the_same_bits() {
    for (stepper, damping, plug_ins) in [
        (
            StepperId::PositionVerlet,
            DampingParams::table_i_literal(),
            false,
        ),
        (StepperId::Pefrl, DampingParams::elastica_octopus(), false),
        (
            StepperId::PositionVerlet,
            DampingParams::table_i_literal(),
            true,
        ),
    ] {
        // 3000 steps = 30 ms: the wave, drag and damping all act, and the frames are
        // resynchronised twice (every 1024 drifts).
        let a = run(true, stepper, damping, plug_ins, 3000);
        let b = run(false, stepper, damping, plug_ins, 3000);
        assert_eq!(a.len(), b.len());
        let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        assert_eq!(
            differ, 0,
            "{stepper:?}, plug-ins {plug_ins}: {differ} values differ"
        );
    }
}
