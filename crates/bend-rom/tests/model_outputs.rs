//! `RomModel`'s output helpers against closed forms: the peak of the curvature, the
//! curvature and activation at the nodes, the accessors, and the constructor's refusals
//! (written with cargo-mutants over `model.rs`).

#![allow(clippy::float_cmp)] // values copied from the configuration or recomputed by the same call

use bend_rom::{RomConfig, RomModel};
use drag_muscle::Activation;
use rod_core::ansatz::{CurvatureAnsatz, Lorentzian};

fn config() -> RomConfig {
    RomConfig::paper_bend_propagation()
}

fn model() -> RomModel<Lorentzian, 2> {
    RomModel::new(Lorentzian { k: 1.2 }, &config()).unwrap()
}

/// The Lorentzian's peak is k eps at s = mu inside the arm; with mu beyond either end the
/// largest |phi| over [0, L0] is at that end. Both paths: the closed form the model uses for
/// the Lorentzian (`peak_curvature`, exact) and the search it uses for any other ansatz
/// (`peak_curvature_search`), which resolves s_peak to 1e-10 L0 or, for a broad peak, to
/// what the rounding of phi allows near a maximum (|phi| falls as (eps (s - mu))^2 there:
/// sqrt(machine epsilon) / eps), wherever mu sits between nodes.
#[test]
fn peak_curvature_of_the_lorentzian() {
    let m = model();
    let l = config().rod.length;
    let a = Lorentzian { k: 1.2 };
    for mu in [0.013, 0.05, 0.1, 0.1234567, 0.19] {
        for eps in [5.0, 40.0, 300.0] {
            assert_eq!(m.peak_curvature(&[mu, eps]), (1.2 * eps, mu));
            let (peak, s) = m.peak_curvature_search(&[mu, eps]);
            let tol = 1e-10 * l + 2.0 * f64::EPSILON.sqrt() / eps;
            assert!((s - mu).abs() < tol, "mu {mu} eps {eps}: s_peak {s}");
            assert!(
                (peak - 1.2 * eps).abs() < 1e-9 * 1.2 * eps,
                "mu {mu} eps {eps}: peak {peak}"
            );
        }
    }
    for (mu, end) in [(-0.05, 0.0), (l + 0.05, l)] {
        for (peak, s) in [
            m.peak_curvature(&[mu, 40.0]),
            m.peak_curvature_search(&[mu, 40.0]),
        ] {
            assert_eq!(s, end, "mu {mu}");
            assert_eq!(peak, a.value(end, &[mu, 40.0]));
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    /// The closed-form peak of both Lorentzian families equals the search over the nodes to
    /// the search's resolution, with mu inside and beyond the arm and the gain of either sign.
    #[test]
    fn closed_form_peaks_match_the_search(
        mu in -0.1f64..0.3,
        eps in 2.0f64..400.0,
        k in proptest::prop_oneof![-3.0f64..-0.1, 0.1f64..3.0],
    ) {
        let c = config();
        let l = c.rod.length;
        let tol_s = 1e-10 * l + 2.0 * f64::EPSILON.sqrt() / eps;
        let lz = RomModel::new(Lorentzian { k: k.abs() }, &c).unwrap();
        let mut cg = c.clone();
        cg.q0 = vec![cg.q0[0], cg.q0[1], 1.2];
        cg.qdot0 = vec![];
        let gain = RomModel::new(rod_core::ansatz::LorentzianGain, &cg).unwrap();
        for ((p, s), (ps, ss)) in [
            (lz.peak_curvature(&[mu, eps]), lz.peak_curvature_search(&[mu, eps])),
            (
                gain.peak_curvature(&[mu, eps, k]),
                gain.peak_curvature_search(&[mu, eps, k]),
            ),
        ] {
            proptest::prop_assert!((0.0..=l).contains(&s), "s_peak {} off the arm", s);
            proptest::prop_assert!((s - ss).abs() <= tol_s, "closed {} search {}", s, ss);
            // The closed form is the maximum: the search never beats it (beyond rounding).
            proptest::prop_assert!(ps.abs() <= p.abs() * (1.0 + 4.0 * f64::EPSILON));
            proptest::prop_assert!((p - ps).abs() <= 1e-9 * p.abs(), "closed {} search {}", p, ps);
        }
    }
}

/// The paper's Lorentzian inside the arm and a curvature that grows without bound outside it
/// (|s| beyond [0, L0] times 1e6 1/m^2): what an ansatz does off the arm must not move the
/// peak, which is searched over [0, L0] only.
#[derive(Debug, Clone, Copy)]
struct SteepOutside {
    l0: f64,
}

impl CurvatureAnsatz<2> for SteepOutside {
    fn names(&self) -> [&'static str; 2] {
        ["mu", "eps"]
    }
    fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> rod_core::ansatz::Jet<2> {
        let mut j = Lorentzian { k: 1.2 }.curvature_jet(s, q);
        j.value += 1e6 * ((-s).max(0.0) + (s - self.l0).max(0.0));
        j
    }
    fn check(&self, q: &[f64; 2]) -> Result<(), rod_core::RodError> {
        Lorentzian { k: 1.2 }.check(q)
    }
}

/// The golden-section refinement stays inside the best bracket of the node scan, so s_peak is
/// the Lorentzian's mu even when a user ansatz's curvature beyond the arm's ends is far
/// larger (a first interior point `hi - g (hi + lo)`, which probes s < 0, fails here).
#[test]
fn the_peak_search_stays_on_the_arm() {
    let c = config();
    let l = c.rod.length;
    let m = RomModel::new(SteepOutside { l0: l }, &c).unwrap();
    for mu in [0.05, 0.1234567, 0.17] {
        let eps = 40.0;
        let (peak, s) = m.peak_curvature(&[mu, eps]);
        assert!((0.0..=l).contains(&s), "mu {mu}: s_peak {s} off the arm");
        let tol = 1e-10 * l + 2.0 * f64::EPSILON.sqrt() / eps;
        assert!((s - mu).abs() < tol, "mu {mu}: s_peak {s}");
        assert!(
            (peak - 1.2 * eps).abs() < 1e-9 * 1.2 * eps,
            "mu {mu}: {peak}"
        );
    }
}

/// `curvature_at_nodes` is (s_j, phi(s_j)) at the rule's nodes, in order.
#[test]
fn curvature_at_nodes_is_the_ansatz_at_the_rule() {
    let m = model();
    let q = [0.08, 30.0];
    let c = m.curvature_at_nodes(&q);
    let nodes = m.quadrature().nodes();
    assert_eq!(c.len(), m.n_nodes());
    assert_eq!(
        m.n_nodes(),
        config().quadrature.panels * config().quadrature.order
    );
    for ((s, phi), x) in c.iter().zip(nodes) {
        assert_eq!(s, x);
        assert_eq!(*phi, Lorentzian { k: 1.2 }.value(*x, &q));
    }
}

/// `activation_profile` is the law's own u and du/dt at every node (the wave at a time
/// when its front is inside the arm, so that both vary along it).
#[test]
fn activation_profile_is_the_law_at_the_nodes() {
    let c = config();
    let wave = c
        .activation
        .as_wave()
        .expect("the paper's scenario has a wave")
        .clone();
    let mut m = model();
    for t in [0.0, 0.3, 0.9] {
        let prof = m.activation_profile(t);
        assert_eq!(prof.len(), m.n_nodes());
        let mut varies = false;
        for &(s, u, du) in &prof {
            let (ue, due) = (wave.u(s, t), wave.du_dt(s, t));
            assert!((u - ue).abs() < 1e-12, "t {t} s {s}: u {u} vs {ue}");
            assert!(
                (du - due).abs() < 1e-9 * due.abs().max(1.0),
                "t {t} s {s}: du {du} vs {due}"
            );
            varies |= (u - prof[0].1).abs() > 1e-3;
        }
        if t > 0.0 {
            assert!(varies, "t {t}: the wave should vary along the arm");
        }
    }
}

/// The accessors return what the model was built from.
#[test]
fn accessors_return_the_configuration() {
    let c = config();
    let m = model();
    assert_eq!(m.det_threshold(), c.det_threshold);
    assert!(m.closed_form_angle());
    assert_eq!(m.physics().theta0, c.theta0);
    assert_eq!(m.physics().zeta2, c.muscle.zeta2);
    assert_eq!(m.ansatz().k, 1.2);
    assert_eq!(m.quadrature().len(), m.n_nodes());
}

/// The constructor refuses a non-finite base angle, a negative zeta2 or det threshold, each
/// naming the field.
#[test]
fn constructor_refusals_name_the_field() {
    let named = |c: RomConfig, field: &str| {
        let e = RomModel::new(Lorentzian { k: 1.2 }, &c)
            .unwrap_err()
            .to_string();
        assert!(e.contains(field), "{field}: {e}");
    };
    let mut c = config();
    c.theta0 = f64::NAN;
    named(c, "theta0");
    let mut c = config();
    c.muscle.zeta2 = -1.0;
    named(c, "zeta2");
    let mut c = config();
    c.det_threshold = -1e-16;
    named(c, "det_threshold");
    let mut c = config();
    c.quadrature.panels = 0;
    assert!(RomModel::new(Lorentzian { k: 1.2 }, &c).is_err());
}

/// The Hamiltonian velocity pass computes the kinetic energy, the drag and damping forces
/// and their Rayleigh functions by its own per-node loop: they equal the Euler-Lagrange
/// pass's (the same integrals on the same nodes), and T = 1/2 qdot^T M qdot.
#[test]
fn both_velocity_passes_agree_on_their_shared_integrals() {
    let mut m = model();
    for (q, qd) in [([0.08, 30.0], [0.4, -20.0]), ([0.15, 80.0], [-0.9, 150.0])] {
        let mass = m.configuration_pass(0.3, &q).mass;
        let lag = m.velocity_pass(&qd);
        let _ = m.configuration_pass(0.3, &q);
        let ham = m.velocity_pass_hamiltonian(&qd);
        let t = 0.5
            * (0..2)
                .map(|i| (0..2).map(|j| qd[i] * mass[(i, j)] * qd[j]).sum::<f64>())
                .sum::<f64>();
        let close = |a: f64, b: f64, what: &str| {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1e-300),
                "{what}: {a} vs {b}"
            );
        };
        close(ham.kinetic, lag.kinetic, "kinetic");
        close(ham.kinetic, t, "kinetic vs M");
        close(ham.drag_rayleigh, lag.drag_rayleigh, "drag Rayleigh");
        close(
            ham.damping_rayleigh,
            lag.damping_rayleigh,
            "damping Rayleigh",
        );
        close(
            ham.dissipated_power,
            lag.dissipated_power,
            "dissipated power",
        );
        for i in 0..2 {
            close(ham.drag_force[i], lag.drag_force[i], "drag force");
            close(ham.damping_force[i], lag.damping_force[i], "damping force");
        }
    }
}

/// `sample_state` is public: a state shorter than (q, qdot) gives a NaN sample, never a
/// panic, in both forms and for 2 and 3 coordinates (a guard of `2 / N` or `2 + N` instead of
/// `2 N` would slice past the end: y of length 3 for N = 2, 5 for N = 3). A whole state gives
/// the finite sample, with q and qdot copied from it.
#[test]
fn sample_state_of_a_short_state_is_a_nan_sample() {
    use bend_rom::simulate::sample_state;
    use bend_rom::{EquationForm, RomSystem};
    use rod_core::ansatz::LorentzianGain;
    fn check<A: CurvatureAnsatz<N> + Clone, const N: usize>(a: A, whole: &[f64]) {
        for form in [EquationForm::EulerLagrange, EquationForm::Hamiltonian] {
            let mut c = config();
            c.q0 = whole[..N].to_vec();
            c.qdot0 = whole[N..2 * N].to_vec();
            let model = RomModel::new(a.clone(), &c).unwrap();
            let mut sys = RomSystem::new(model, form, 1.0);
            for len in 0..2 * N {
                let y = &whole[..len];
                let s = sample_state(&mut sys, 0.3, y);
                assert_eq!(s.t, 0.3);
                assert_eq!(s.q, y.iter().take(N).copied().collect::<Vec<_>>());
                assert!(s.qdot.len() == N && s.qdot.iter().all(|v| v.is_nan()));
                assert!(s.kinetic.is_nan() && s.elastic.is_nan() && s.muscle.is_nan());
                assert!(s.peak_kappa.is_nan() && s.s_peak.is_nan());
                assert!(s.dissipated.is_nan() && s.muscle_work.is_nan());
            }
            let s = sample_state(&mut sys, 0.3, whole);
            assert_eq!(s.q, whole[..N].to_vec());
            assert!(s.kinetic.is_finite() && s.elastic > 0.0 && s.det_mass > 0.0);
            assert!(s.tip.iter().all(|x| x.is_finite()));
            assert_eq!(
                (s.dissipated, s.muscle_work),
                (whole[2 * N], whole[2 * N + 1])
            );
            if form == EquationForm::EulerLagrange {
                assert_eq!(s.qdot, whole[N..2 * N].to_vec());
            }
        }
    }
    check(Lorentzian { k: 1.2 }, &[0.08, 30.0, 0.1, -2.0, 0.25, 0.5]);
    check(
        LorentzianGain,
        &[0.08, 30.0, 1.1, 0.1, -2.0, 0.01, 0.25, 0.5],
    );
}
