//! `FullRod::survey`, the one pass a sample and the divergence check read, gives the values of
//! the separate accessors bit for bit (mid-run, with forcings, after a state edit, and on a
//! non-finite state).

// Exact comparisons are intended here (bit-for-bit equal values).
#![allow(clippy::float_cmp)]

use cosserat_full::{FullModelConfig, FullRod, Gravity};
use rod_core::integrate::SplitStepper;

fn bits(v: f64) -> u64 {
    v.to_bits()
}

fn same(rod: &mut FullRod, t: f64) {
    let s = rod.survey(t, true);
    let e = rod.energies(t);
    let l = rod.ledger();
    let x = rod.strain_extremes();
    assert_eq!(s.finite, rod.state().is_finite());
    for (a, b) in s.extremes.iter().zip(x) {
        assert_eq!(bits(*a), bits(b));
    }
    for (a, b) in [
        (s.energies.kinetic, e.kinetic),
        (s.energies.elastic, e.elastic),
        (s.energies.muscle, e.muscle),
        (s.ledger.dissipated_damping, l.dissipated_damping),
        (s.ledger.dissipated_drag, l.dissipated_drag),
        (s.ledger.muscle_work, l.muscle_work),
        (s.ledger.external_work, l.external_work),
    ] {
        assert_eq!(bits(a), bits(b), "t = {t}");
    }
    let quick = rod.survey(t, false);
    assert_eq!(quick.finite, s.finite);
    assert_eq!(quick.extremes.map(bits), s.extremes.map(bits));
}

#[test]
fn the_survey_is_the_separate_accessors_bit_for_bit() {
    let cfg = FullModelConfig::bend_propagation()
        .with_forcing(Gravity::new([0.0, -9.81], 1022.0).unwrap());
    let mut rod = FullRod::new(&cfg).unwrap();
    let split = cfg.stepper.splitting();
    same(&mut rod, 0.0);
    for k in 0..3000 {
        split.step(&mut rod, k as f64 * 1e-5, 1e-5);
        if k % 500 == 499 {
            // Mid-step time: the energies use u(t) at the survey time.
            same(&mut rod, (k + 1) as f64 * 1e-5);
            same(&mut rod, (k as f64 + 0.37) * 1e-5);
        }
    }
    rod.state_mut().vx[40] += 0.01;
    same(&mut rod, 0.03);
    rod.state_mut().omega[70] = f64::INFINITY;
    let s = rod.survey(0.03, true);
    assert!(!s.finite && !rod.state().is_finite());
    rod.state_mut().omega[70] = 0.0;
    rod.state_mut().y[100] = f64::NAN;
    assert!(!rod.survey(0.03, false).finite);
}
