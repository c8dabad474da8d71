//! Any damping profile runs on the full rod: a closure equal to a preset reproduces the preset
//! run bit for bit, a non-uniform custom profile closes the energy balance at the splitting's
//! order, and a profile with a negative or non-finite coefficient is refused at construction.

use cosserat_full::{simulate, FullError, FullModelConfig, FullRod, FullRun, StepperId};
use drag_muscle::{DampingLaw, FnDamping};
use rod_core::params::DampingParams;
use rod_core::run::{CancelToken, Never};
use rod_core::RodError;

fn run(cfg: &FullModelConfig) -> FullRun {
    let r = simulate(cfg, &mut Never, &CancelToken::new()).unwrap();
    assert_eq!(r.stop.id(), "completed", "{}", r.stop.detail());
    r
}

fn max_residual(r: &FullRun) -> f64 {
    let first = &r.samples[0];
    r.samples
        .iter()
        .map(|s| s.balance_residual(first).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_closure_equal_to_a_preset_reproduces_the_preset_run_bit_for_bit() {
    for preset in [
        DampingParams::table_i_literal(),
        DampingParams::elastica_octopus(),
    ] {
        let cfg = FullModelConfig::bend_propagation()
            .with_t_end(0.05)
            .with_damping(preset);
        let rod = cfg.rod;
        // c0 (r(s) / r_base)^p, written by a user with the same operations as the preset.
        let closure = FnDamping(move |s: f64| {
            let ratio = rod.radius_ratio(s);
            [
                preset.translational * ratio.powf(preset.translational_exponent),
                preset.rotational * ratio.powf(preset.rotational_exponent),
            ]
        });
        let custom = cfg.clone().with_damping(DampingLaw::custom(closure));
        let (a, b) = (run(&cfg), run(&custom));
        assert_eq!(a.samples, b.samples, "{preset:?}");
    }
}

#[test]
fn a_non_uniform_custom_profile_closes_the_energy_balance() {
    // Translational damping peaking mid-arm, rotational damping growing towards the tip
    // [kg/(m s)], [kg m/s].
    fn profile(s: f64) -> [f64; 2] {
        let bump = (-((s - 0.1) / 0.03).powi(2)).exp();
        [0.05 * bump + 0.005, 2e-6 * (1.0 + 4.0 * s / 0.2)]
    }
    let cfg = |dt| {
        FullModelConfig::bend_propagation()
            .with_damping(DampingLaw::custom(FnDamping(profile)))
            .with_stepper(StepperId::PositionVerlet, dt)
            .with_t_end(0.1)
    };
    let (r1, r2) = (run(&cfg(2e-5)), run(&cfg(1e-5)));
    let e0 = r2.samples[0].energy();
    let last = r2.samples.last().unwrap();
    let (res1, res2) = (max_residual(&r1), max_residual(&r2));
    let order = (res1 / res2).log2();
    println!(
        "custom damping: dissipated {:.3e} J (drag {:.3e} J), E0 {e0:.3e} J, residual {res1:.3e} / {res2:.3e} J: order {order:.2}",
        last.dissipated_damping, last.dissipated_drag
    );
    assert!(last.dissipated_damping > 1e-2 * e0);
    assert!(res2 < 1e-5 * e0);
    assert!((order - 2.0).abs() < 0.3, "order {order}");
}

#[test]
fn a_bad_custom_profile_is_refused_at_construction() {
    let negative = FullModelConfig::bend_propagation()
        .with_damping(DampingLaw::custom(FnDamping(|s: f64| [0.01 - s, 0.01])));
    match FullRod::new(&negative) {
        Err(FullError::Param(RodError::BadInput { field, reason })) => {
            assert_eq!(field, "damping.c_t(s)");
            assert!(reason.contains("at s = 0.011"), "{reason}");
        }
        other => panic!("expected a damping error, got {other:?}"),
    }
    let nan = FullModelConfig::bend_propagation()
        .with_damping(DampingLaw::custom(FnDamping(|_s: f64| [0.01, f64::NAN])));
    let e = simulate(&nan, &mut Never, &CancelToken::new()).unwrap_err();
    assert!(e.to_string().contains("damping.c_r(s)"), "{e}");
    // A bad power law is refused by the validation, naming its field.
    let mut bad = FullModelConfig::bend_propagation();
    bad.damping = DampingLaw::PowerLaw(DampingParams {
        translational: -1.0,
        ..DampingParams::table_i_literal()
    });
    assert!(matches!(bad.validate(), Err(FullError::Param(_))));
    // A custom profile is code, not data: writing it is refused with a message.
    let e = toml::to_string(&negative).unwrap_err().to_string();
    assert!(e.contains("custom damping"), "{e}");
}
