//! Forcing plug-ins: gravity (with buoyancy), a tip load and a user-written spring act on the
//! rod, their work is booked in the ledger so that E(t) - E(0) = W_muscle + W_ext - D closes at
//! the splitting's order (position Verlet: 2), and the booked work equals the drop of the
//! load's potential to that order. A neutrally buoyant arm runs exactly as one without
//! forcing (the kick with forcings against the kick without), and bad parameters are refused.

use cosserat_full::{
    simulate, simulate_rod, Forcing, FullError, FullModelConfig, FullRod, FullRun, Gravity, Loads,
    RodView, StepperId, TipLoad,
};
use rod_core::run::{CancelToken, Never};
use std::sync::Arc;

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

/// The paper's unfolding (drag, literal damping, no activation) over 0.1 s with `forcing`, at
/// dt and dt/2: returns (residuals, largest |W_ext - W_exact| of each run, final W_ext, E0),
/// W_exact(sample) the exact work of the load along the sampled trajectory.
fn ledger_study(
    forcing: impl Forcing + Clone + 'static,
    exact_work: impl Fn(&FullRun, usize) -> f64,
) -> ([f64; 2], [f64; 2], f64, f64) {
    let mut residual = [0.0; 2];
    let mut work_error = [0.0; 2];
    let mut w_final = 0.0;
    let mut e0 = 0.0;
    for (k, dt) in [2e-5, 1e-5].into_iter().enumerate() {
        let cfg = FullModelConfig::unfolding()
            .with_stepper(StepperId::PositionVerlet, dt)
            .with_t_end(0.1)
            .with_forcing(forcing.clone());
        let r = run(&cfg);
        residual[k] = max_residual(&r);
        work_error[k] = (0..r.samples.len())
            .map(|j| (r.samples[j].external_work - exact_work(&r, j)).abs())
            .fold(0.0, f64::max);
        w_final = r.samples.last().unwrap().external_work;
        e0 = r.samples[0].energy();
    }
    (residual, work_error, w_final, e0)
}

fn check_study(name: &str, (res, werr, w, e0): ([f64; 2], [f64; 2], f64, f64)) {
    let order = (res[0] / res[1]).log2();
    let worder = (werr[0] / werr[1]).log2();
    println!(
        "{name}: W_ext {w:.3e} J, E0 {e0:.3e} J; residual {:.3e} / {:.3e} J (order {order:.2}); \
         |W_ext - W_exact| {:.3e} / {:.3e} J (order {worder:.2})",
        res[0], res[1], werr[0], werr[1]
    );
    // The load's work is resolved far above the splitting's energy error, and both the balance
    // residual and the booked work's error shrink 4x per halving of dt.
    assert!(w.abs() > 1e-3 * e0, "{name}: the load does work");
    assert!(res[1] < 1e-3 * w.abs(), "{name}: residual");
    assert!((order - 2.0).abs() < 0.3, "{name}: residual order {order}");
    assert!(werr[1] < 1e-4 * w.abs(), "{name}: booked work");
    assert!((worder - 2.0).abs() < 0.3, "{name}: work order {worder}");
}

#[test]
fn gravity_work_closes_the_ledger_at_second_order() {
    // In air (no buoyancy), so that the weight does work of the order of E0 in 0.1 s.
    let g = Gravity::new([0.0, -9.81], 0.0).unwrap();
    let masses = FullRod::new(&FullModelConfig::unfolding())
        .unwrap()
        .node_masses()
        .to_vec();
    let study = ledger_study(g, |r, j| {
        let (s, s0) = (&r.samples[j], &r.samples[0]);
        // W = sum_i m_i g . (r_i(t) - r_i(0)).
        (0..masses.len())
            .map(|i| masses[i] * (g.g[0] * (s.x[i] - s0.x[i]) + g.g[1] * (s.y[i] - s0.y[i])))
            .sum()
    });
    check_study("gravity", study);
}

#[test]
fn tip_load_work_closes_the_ledger_at_second_order() {
    // 2 mN on a tip of radius 1 mm (GA = 0.01 N there): a shear strain of 0.2.
    let load = TipLoad::new([0.0, 2e-3]).unwrap();
    let study = ledger_study(load, |r, j| {
        let (s, s0) = (&r.samples[j], &r.samples[0]);
        load.force[0] * (s.tip[0] - s0.tip[0]) + load.force[1] * (s.tip[1] - s0.tip[1])
    });
    check_study("tip load", study);
}

/// A user forcing: a linear spring of stiffness `k` [N/m] pulling the tip towards `anchor`.
#[derive(Clone)]
struct TipSpring {
    k: f64,
    anchor: [f64; 2],
}

impl TipSpring {
    /// Spring energy 1/2 k |r - anchor|^2 [J].
    fn energy(&self, tip: [f64; 2]) -> f64 {
        let (dx, dy) = (tip[0] - self.anchor[0], tip[1] - self.anchor[1]);
        0.5 * self.k * (dx * dx + dy * dy)
    }
}

impl Forcing for TipSpring {
    fn apply(&self, _t: f64, rod: &RodView<'_>, loads: &mut Loads<'_>) {
        let [x, y] = rod.tip();
        let f = [
            -self.k * (x - self.anchor[0]),
            -self.k * (y - self.anchor[1]),
        ];
        loads.add_force(rod.n_elements(), f);
    }

    fn validate(&self) -> Result<(), FullError> {
        if self.k.is_finite() && self.k >= 0.0 {
            Ok(())
        } else {
            Err(FullError::Forcing {
                forcing: self.name(),
                reason: format!("stiffness k must be finite and >= 0, got {}", self.k),
            })
        }
    }
}

#[test]
fn a_user_spring_on_the_tip_closes_its_ledger() {
    // About 2 mN at the start, like the tip load.
    let spring = TipSpring {
        k: 0.02,
        anchor: [0.0, 0.0],
    };
    let sp = spring.clone();
    let study = ledger_study(spring, move |r, j| {
        sp.energy(r.samples[0].tip) - sp.energy(r.samples[j].tip)
    });
    check_study("tip spring", study);
}

#[test]
fn a_neutrally_buoyant_arm_runs_exactly_as_without_forcing() {
    // rho_w = rho: the net weight is exactly zero, so the kick with forcings must reproduce
    // the kick without them (same trajectory, no external work).
    let plain = FullModelConfig::bend_propagation().with_t_end(0.02);
    let rho = plain.rod.density;
    let buoyant = plain
        .clone()
        .with_forcing(Gravity::new([0.0, -9.81], rho).unwrap());
    let (a, b) = (run(&plain), run(&buoyant));
    assert_eq!(a.samples, b.samples);
    // And a forcing added to a built rod acts from the next kick on.
    let mut rod = FullRod::new(&plain).unwrap();
    rod.add_forcing(Arc::new(TipLoad::new([0.0, -1e-3]).unwrap()))
        .unwrap();
    assert_eq!(rod.forcings().len(), 1);
    let c = simulate_rod(rod, &plain, &mut Never, &CancelToken::new()).unwrap();
    assert!(c.samples.last().unwrap().external_work > 0.0);
    assert_ne!(a.samples.last(), c.samples.last());
}

#[test]
fn bad_forcing_parameters_are_refused_with_field_and_value() {
    let e = Gravity::new([f64::NAN, -9.81], 1022.0).unwrap_err();
    assert!(matches!(
        e,
        FullError::BadSetting {
            field: "gravity.g[0]",
            ..
        }
    ));
    let e = Gravity::new([0.0, -9.81], -1.0).unwrap_err().to_string();
    assert!(
        e.contains("gravity.water_density") && e.contains("-1"),
        "{e}"
    );
    let e = TipLoad::new([0.0, f64::INFINITY]).unwrap_err().to_string();
    assert!(e.contains("tip_load.force[1]") && e.contains("inf"), "{e}");
    // Public fields set by hand are caught by the configuration's validation.
    let cfg = FullModelConfig::unfolding().with_forcing(Gravity {
        g: [0.0, -9.81],
        water_density: f64::NAN,
    });
    assert!(matches!(
        FullRod::new(&cfg),
        Err(FullError::BadSetting {
            field: "gravity.water_density",
            ..
        })
    ));
    let cfg = FullModelConfig::unfolding().with_forcing(TipSpring {
        k: -1.0,
        anchor: [0.0, 0.0],
    });
    let e = simulate(&cfg, &mut Never, &CancelToken::new()).unwrap_err();
    assert!(
        e.to_string().contains("TipSpring") && e.to_string().contains("-1"),
        "{e}"
    );
    let mut rod = FullRod::new(&FullModelConfig::unfolding()).unwrap();
    assert!(rod
        .add_forcing(Arc::new(TipLoad {
            force: [f64::NAN, 0.0]
        }))
        .is_err());
    assert!(rod.forcings().is_empty());
}

#[test]
fn forcings_are_code_not_data_in_the_serde_form() {
    let cfg = FullModelConfig::bend_propagation()
        .with_forcing(Gravity::new([0.0, -9.81], 1022.0).unwrap());
    let text = toml::to_string(&cfg).unwrap();
    assert!(
        !text.contains("gravity") && !text.contains("forcings"),
        "{text}"
    );
    let back: FullModelConfig = toml::from_str(&text).unwrap();
    assert!(back.forcings.is_empty());
    assert_eq!(back, FullModelConfig::bend_propagation());
    // Forcings compare by identity; Debug names them.
    assert_ne!(cfg, FullModelConfig::bend_propagation());
    assert_eq!(cfg, cfg.clone());
    assert!(format!("{cfg:?}").contains("Forcing(gravity)"));
}
