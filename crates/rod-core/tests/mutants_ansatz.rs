//! Tests written against cargo-mutants survivors in `src/ansatz.rs` (a round-robin shard,
//! docs/reliability-testing.md): `Jet`'s `Channels` arithmetic and the adaptive jet quadrature
//! `integrate_jet_adaptive` (accuracy on an interval not starting at 0, the tolerance it is
//! given, the bisection depth cap), which the crate's other tests reach only through the
//! closed-form angle; and (eighth round) `check_ansatz`: agreement only when both sides are
//! exactly zero, entries a batched method leaves unwritten, the component a failure is filed
//! under.

// Exact comparisons are intended: the jets below hold exactly representable numbers.
#![allow(clippy::float_cmp)]

use rod_core::ansatz::{integrate_jet_adaptive, CurvatureAnsatz, Jet, Lorentzian};
use rod_core::quadrature::{Channels, CompositeGauss};
use std::cell::Cell;

fn jet(v: f64, g: [f64; 2], h: [[f64; 2]; 2]) -> Jet<2> {
    Jet {
        value: v,
        grad: g,
        hess: h,
    }
}

#[test]
fn jet_channels_add_and_scale_every_component() {
    let a = jet(1.0, [2.0, 3.0], [[4.0, 5.0], [6.0, 7.0]]);
    let b = jet(0.5, [0.25, -1.0], [[2.0, -3.0], [0.5, 8.0]]);
    let s = Channels::add(a, b);
    assert_eq!(s.value, 1.5);
    assert_eq!(s.grad, [2.25, 2.0]);
    assert_eq!(s.hess, [[6.0, 2.0], [6.5, 15.0]]);
    let c = Channels::scale(a, 0.5);
    assert_eq!(c.value, 0.5);
    assert_eq!(c.grad, [1.0, 1.5]);
    assert_eq!(c.hess, [[2.0, 2.5], [3.0, 3.5]]);
    let d = Channels::sub(a, b);
    assert_eq!(d.grad, [1.75, 4.0]);
    let e = Channels::add_scaled(a, 2.0, b);
    assert_eq!(e.grad, [2.5, 1.0]);
    assert_eq!(e.hess, [[8.0, -1.0], [7.0, 23.0]]);
}

/// The Lorentzian's curvature jet integrated from `a` to `b` against the difference of its
/// closed-form angle jets, relative to the size of each component.
fn lorentz_error(a: f64, b: f64, q: [f64; 2], tol: f64) -> (f64, usize) {
    let l = Lorentzian { k: 1.2 };
    let calls = Cell::new(0usize);
    let got = integrate_jet_adaptive(
        |s| {
            calls.set(calls.get() + 1);
            l.curvature_jet(s, &q)
        },
        a,
        b,
        tol,
    );
    let want = Jet::sub(&l.angle_jet(b, &q), &l.angle_jet(a, &q));
    let mut worst = (got.value - want.value).abs() / want.value.abs();
    for i in 0..2 {
        let sg = want.grad[i].abs().max(1e-300);
        worst = worst.max((got.grad[i] - want.grad[i]).abs() / sg);
        for k in 0..2 {
            let sh = want.hess[i][k].abs().max(1e-300);
            worst = worst.max((got.hess[i][k] - want.hess[i][k]).abs() / sh);
        }
    }
    (worst, calls.get())
}

#[test]
fn adaptive_jet_quadrature_matches_the_closed_form_off_zero() {
    // A sharp bend (half-width 0.5 mm) inside [0.03, 0.2]: the 16 initial panels must be
    // bisected where the peak is.
    let (err, calls) = lorentz_error(0.03, 0.2, [0.1137, 2000.0], 1e-12);
    assert!(err < 1e-9, "worst relative error {err:e}");
    assert!(
        calls > 16 * 8 * 3,
        "{calls} evaluations: no refinement happened"
    );
    // The reversed interval gives minus the integral.
    let (err, _) = lorentz_error(0.2, 0.03, [0.1137, 2000.0], 1e-12);
    assert!(err < 1e-9, "reversed: worst relative error {err:e}");
}

#[test]
fn a_looser_tolerance_takes_fewer_evaluations_and_stays_within_it() {
    let q = [0.0837, 800.0];
    let (err_loose, calls_loose) = lorentz_error(0.02, 0.19, q, 1e-4);
    let (err_tight, calls_tight) = lorentz_error(0.02, 0.19, q, 1e-12);
    assert!(calls_loose < calls_tight, "{calls_loose} vs {calls_tight}");
    assert!(err_loose < 1e-3, "{err_loose:e}");
    assert!(err_tight < 1e-9, "{err_tight:e}");
    // A non-positive or non-finite tolerance means the default (the tight one).
    for bad in [0.0, -1.0, f64::NAN] {
        let (_, calls) = lorentz_error(0.02, 0.19, q, bad);
        assert_eq!(calls, calls_tight, "tol {bad}");
    }
}

#[test]
fn bisection_stops_at_its_depth_cap() {
    // An integrable singularity 1/sqrt|s - x0| at an irrational point: the panel holding x0
    // never meets a tolerance of 1e-300 (its error falls like sqrt(h)), so it is bisected
    // until the depth cap of 30 levels.
    let calls = Cell::new(0usize);
    let x0 = std::f64::consts::FRAC_1_SQRT_2 / 10.0;
    let got = integrate_jet_adaptive(
        |s| {
            calls.set(calls.get() + 1);
            let v = 1.0 / (s - x0).abs().sqrt();
            jet(v, [0.0, 0.0], [[0.0, 0.0], [0.0, 0.0]])
        },
        0.0,
        0.2,
        1e-300,
    );
    let n = calls.get();
    let want = 2.0 * (x0.sqrt() + (0.2 - x0).sqrt());
    // 2976 evaluations here (16 panels, then a few panels per level around x0 for 30
    // levels); without the cap the bisection runs to the floating-point resolution of s,
    // lands on x0 (an infinite value) and costs ~25,000.
    assert!(n > 1_000 && n < 6_000, "{n} evaluations");
    assert!(
        got.value.is_finite() && (got.value - want).abs() < 1e-5 * want,
        "{} vs {want}",
        got.value
    );
}

/// int_a^b |f_c| for every component of the Lorentzian's curvature jet, by a fixed composite
/// Gauss rule of 20,000 panels (independent of the adaptive scheme).
fn abs_integrals(a: f64, b: f64, q: [f64; 2]) -> Jet<2> {
    let l = Lorentzian { k: 1.2 };
    let rule = CompositeGauss::new(a, b, 20_000, 8).unwrap();
    let mut out = Jet::<2>::ZERO;
    for (&s, &w) in rule.nodes().iter().zip(rule.weights()) {
        let j = l.curvature_jet(s, &q);
        out.value += w * j.value.abs();
        for i in 0..2 {
            out.grad[i] += w * j.grad[i].abs();
            for k in 0..2 {
                out.hess[i][k] += w * j.hess[i][k].abs();
            }
        }
    }
    out
}

#[test]
fn every_component_is_within_the_tolerance_of_its_absolute_integral() {
    // The documented criterion: each component's error below tol times int |f_c| (the
    // bisection's per-panel shares sum to that).
    let l = Lorentzian { k: 1.2 };
    for (a, b, q) in [(0.02, 0.19, [0.0837, 800.0]), (0.03, 0.2, [0.1137, 2000.0])] {
        let scale = abs_integrals(a, b, q);
        let want = Jet::sub(&l.angle_jet(b, &q), &l.angle_jet(a, &q));
        for tol in [1e-4, 1e-7, 1e-10] {
            let got = integrate_jet_adaptive(|s| l.curvature_jet(s, &q), a, b, tol);
            let mut worst = (got.value - want.value).abs() / scale.value;
            for i in 0..2 {
                worst = worst.max((got.grad[i] - want.grad[i]).abs() / scale.grad[i]);
                for k in 0..2 {
                    worst = worst.max((got.hess[i][k] - want.hess[i][k]).abs() / scale.hess[i][k]);
                }
            }
            assert!(
                worst <= tol,
                "[{a}, {b}], tol {tol:e}: error / int|f| = {worst:e}"
            );
        }
    }
}

// ---- `check_ansatz`, the checker a user runs on an ansatz of their own (eighth round) ----

use rod_core::ansatz::{check_ansatz, AffineCurvature, AnsatzRanges};

fn affine_box() -> AnsatzRanges<2> {
    AnsatzRanges::new([-10.0, -50.0], [10.0, 50.0], 0.2).unwrap()
}

/// The paper's Lorentzian (k = 1.2, closed-form angle) with a defect planted by a test:
/// `curv` and `angle` edit the single-point curvature and angle jets at s, `nodes` replaces
/// the batched `eval_nodes` (the Lorentzian's own when `None`).
#[derive(Default)]
struct Planted {
    curv: Option<fn(f64, &mut Jet<2>)>,
    angle: Option<fn(f64, &mut Jet<2>)>,
    nodes: Option<NodesFn>,
}

type NodesFn = fn(&[f64], &[f64; 2], &mut [Jet<2>], &mut [(f64, [f64; 2])]);

const LOR: Lorentzian = Lorentzian { k: 1.2 };

impl CurvatureAnsatz<2> for Planted {
    fn names(&self) -> [&'static str; 2] {
        LOR.names()
    }
    fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        let mut j = LOR.curvature_jet(s, q);
        if let Some(f) = self.curv {
            f(s, &mut j);
        }
        j
    }
    fn angle_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        let mut j = LOR.angle_jet(s, q);
        if let Some(f) = self.angle {
            f(s, &mut j);
        }
        j
    }
    fn has_closed_form_angle(&self) -> bool {
        true
    }
    fn eval_nodes(
        &self,
        s: &[f64],
        q: &[f64; 2],
        angle: &mut [Jet<2>],
        curv: &mut [(f64, [f64; 2])],
    ) {
        match self.nodes {
            Some(f) => f(s, q, angle, curv),
            None => LOR.eval_nodes(s, q, angle, curv),
        }
    }
}

/// A Lorentzian whose curvature gradient is wrong (by 10 % in eps) only on the last 5 % of
/// the 0.2 m arm.
fn wrong_near_the_tip() -> Planted {
    Planted {
        curv: Some(|s, j| {
            if s > 0.95 * 0.2 {
                j.grad[1] *= 1.1;
            }
        }),
        ..Planted::default()
    }
}

/// The affine family with a Hessian that claims d2 phi / d kappa0^2 = 1e-3 where the truth is
/// identically zero (the finite differences of its gradient are exactly 0).
struct WrongZeroHessian;
impl CurvatureAnsatz<2> for WrongZeroHessian {
    fn names(&self) -> [&'static str; 2] {
        AffineCurvature.names()
    }
    fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        let mut j = AffineCurvature.curvature_jet(s, q);
        j.hess[0][0] = 1e-3;
        j
    }
    fn angle_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        AffineCurvature.angle_jet(s, q)
    }
    fn has_closed_form_angle(&self) -> bool {
        true
    }
}

/// Only a value and its reference both exactly zero count as agreement: a nonzero Hessian
/// entry against an identically zero truth fails and is named, while the true affine family
/// (whose Hessians are exactly zero on both sides) passes and reports its closed-form angle
/// (cargo-mutants survivors: `e.got == 0.0` -> `!=` in `Comparison::finish`,
/// `AffineCurvature::has_closed_form_angle -> false`).
#[test]
fn a_nonzero_hessian_where_the_truth_is_zero_is_caught() {
    let r = check_ansatz(&WrongZeroHessian, &affine_box());
    let l = r
        .line("curvature: Hessian vs finite differences of the gradient")
        .unwrap();
    assert!(!l.passed, "{r}");
    assert_eq!(l.at.as_ref().unwrap().2, "phi_kappa0kappa0", "{r}");
    let ok = check_ansatz(&AffineCurvature, &affine_box());
    assert!(ok.passed(), "{ok}");
    assert!(ok.closed_form_angle && AffineCurvature.has_closed_form_angle());
}

/// A Lorentzian with a batched `eval_nodes` that fills at most 32 entries (a fixed-capacity
/// buffer): the checker's node set (2 x 13 nodes padded with s = 0 to a multiple of 8, plus 8:
/// 40 entries) reaches beyond it, and the unwritten entries stay NaN and fail (cargo-mutants
/// survivors: the padding `div_ceil(8) * 8 + 8` -> `div_ceil(8) + 8 + 8` and `* 8 - 8`, which
/// check fewer entries than the nodes themselves).
#[test]
fn batched_entries_left_unwritten_are_caught() {
    let b = AnsatzRanges::new([0.0, 5.0], [0.2, 300.0], 0.2).unwrap();
    assert_eq!(b.s_points, 13);
    let thirty_two_at_most = Planted {
        nodes: Some(|s, q, angle, curv| {
            let m = s.len().min(32);
            LOR.eval_nodes(&s[..m], q, &mut angle[..m], &mut curv[..m]);
        }),
        ..Planted::default()
    };
    let r = check_ansatz(&thirty_two_at_most, &b);
    let l = r
        .line("batched: eval_nodes vs single-point (shuffled, padded)")
        .unwrap();
    assert!(!l.passed, "{r}");
    // The same method on at most 32 nodes is right: the defect is only the capacity.
    let mut small = b.clone();
    small.s_points = 8;
    let r = check_ansatz(&thirty_two_at_most, &small);
    assert!(r.passed(), "{r}");
}

/// A wrong batched curvature gradient fails the batched line and the report names the
/// component, `phi_eps` (cargo-mutants survivor: its key `kphi + 1 + i` -> `kphi * 1 + i`,
/// which files it under `phi_mu`).
#[test]
fn a_wrong_batched_gradient_is_named() {
    let b = AnsatzRanges::new([0.0, 5.0], [0.2, 300.0], 0.2).unwrap();
    // The sign of d phi / d eps flipped in the batched `eval_nodes` only.
    let flipped = Planted {
        nodes: Some(|s, q, angle, curv| {
            LOR.eval_nodes(s, q, angle, curv);
            for c in curv.iter_mut() {
                c.1[1] = -c.1[1];
            }
        }),
        ..Planted::default()
    };
    let r = check_ansatz(&flipped, &b);
    let l = r
        .line("batched: eval_nodes vs single-point (shuffled, padded)")
        .unwrap();
    assert!(!l.passed, "{r}");
    assert_eq!(l.at.as_ref().unwrap().2, "phi_eps", "{r}");
    assert!(
        r.line("batched: eval_nodes_soa vs single-point (shuffled, padded)")
            .unwrap()
            .passed
    );
}

/// `NodeJets::new(n)` holds n zeroed nodes in every array; zero nodes is empty (cargo-mutants
/// survivor: `is_empty -> false`).
#[test]
fn node_jets_have_the_size_they_were_built_with() {
    let e = rod_core::ansatz::NodeJets::<2>::new(0);
    assert!(e.is_empty());
    assert_eq!(e.len(), 0);
    let j = rod_core::ansatz::NodeJets::<2>::new(5);
    assert!(!j.is_empty() && j.len() == 5);
    for v in [
        &j.theta,
        &j.phi,
        &j.theta_q[1],
        &j.phi_q[0],
        &j.theta_qq[0][1],
    ] {
        assert_eq!(v, &vec![0.0; 5]);
    }
}

/// The single-point checks run on s_points arc lengths spread over the whole of [0, L0], tip
/// included, so a defect confined to the tip is caught (cargo-mutants survivor: the grid
/// `L j / (n - 1)` -> `L j / (n + 1)`, which stops short of the tip).
#[test]
fn the_checks_reach_the_tip() {
    let b = AnsatzRanges::new([0.0, 5.0], [0.2, 300.0], 0.2).unwrap();
    let r = check_ansatz(&wrong_near_the_tip(), &b);
    let l = r
        .line("curvature: gradient vs finite differences of phi")
        .unwrap();
    assert!(!l.passed, "{r}");
    let (_, s, what) = l.at.as_ref().unwrap();
    assert!(*s > 0.95 * 0.2 && what == "phi_eps", "{r}");
}

/// The Lorentzian recording the parameter points its batched method is asked at (once per
/// checked point of the box).
struct Recording {
    seen: std::sync::Mutex<Vec<[f64; 2]>>,
    arcs: std::sync::Mutex<Vec<f64>>,
}
impl CurvatureAnsatz<2> for Recording {
    fn names(&self) -> [&'static str; 2] {
        ["mu", "eps"]
    }
    fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        Lorentzian { k: 1.2 }.curvature_jet(s, q)
    }
    fn angle_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        Lorentzian { k: 1.2 }.angle_jet(s, q)
    }
    fn has_closed_form_angle(&self) -> bool {
        true
    }
    fn eval_nodes(
        &self,
        s: &[f64],
        q: &[f64; 2],
        angle: &mut [Jet<2>],
        curv: &mut [(f64, [f64; 2])],
    ) {
        self.seen.lock().unwrap().push(*q);
        self.arcs.lock().unwrap().extend_from_slice(s);
        Lorentzian { k: 1.2 }.eval_nodes(s, q, angle, curv);
    }
}

/// The checked parameter points are q_points points of the box [q_min, q_max] (a Halton set
/// mapped onto it), spread over it, and every arc length checked lies on the arm [0, L0],
/// both ends included (cargo-mutants survivors: the map's `q_max - q_min` -> `q_max + q_min`,
/// which leaves the box; the grid's `L j` -> `L + j`, which leaves the arm).
#[test]
fn the_checked_points_fill_the_box() {
    let b = AnsatzRanges::new([0.02, 5.0], [0.2, 300.0], 0.2).unwrap();
    let a = Recording {
        seen: std::sync::Mutex::new(Vec::new()),
        arcs: std::sync::Mutex::new(Vec::new()),
    };
    assert!(check_ansatz(&a, &b).passed());
    let arcs = a.arcs.into_inner().unwrap();
    assert!(arcs.iter().all(|&s| (0.0..=0.2).contains(&s)), "{arcs:?}");
    assert!(arcs.contains(&0.0) && arcs.contains(&0.2));
    let seen = a.seen.into_inner().unwrap();
    assert_eq!(seen.len(), b.q_points);
    for d in 0..2 {
        let (lo, hi) = (b.q_min[d], b.q_max[d]);
        assert!(seen.iter().all(|q| q[d] >= lo && q[d] <= hi), "{seen:?}");
        // A Halton set of 12 points reaches both halves of every side.
        let mid = 0.5 * (lo + hi);
        assert!(seen.iter().any(|q| q[d] < mid) && seen.iter().any(|q| q[d] > mid));
    }
    // A point set, not a line: the two coordinates, mapped back to [0, 1], differ.
    let unit = |q: &[f64; 2], d: usize| (q[d] - b.q_min[d]) / (b.q_max[d] - b.q_min[d]);
    assert!(seen.iter().any(|q| (unit(q, 0) - unit(q, 1)).abs() > 0.1));
}

/// Non-finite bounds and an empty interval give the zero jet, as documented; b < a gives minus
/// the integral over [b, a] (cargo-mutants survivor: the guard's `||` -> `&&`).
#[test]
fn adaptive_jet_quadrature_of_degenerate_intervals() {
    let q = [0.1, 40.0];
    let f = |s: f64| Lorentzian { k: 1.2 }.curvature_jet(s, &q);
    for (a, b) in [
        (0.0, f64::INFINITY),
        (0.0, f64::NAN),
        (f64::NAN, 0.1),
        (f64::NEG_INFINITY, 0.1),
        (0.05, 0.05),
    ] {
        let j = integrate_jet_adaptive(f, a, b, 1e-10);
        assert_eq!(j.value, 0.0, "[{a}, {b}]");
        assert_eq!(j.grad, [0.0; 2], "[{a}, {b}]");
        assert_eq!(j.hess, [[0.0; 2]; 2], "[{a}, {b}]");
    }
    let fwd = integrate_jet_adaptive(f, 0.02, 0.15, 1e-10);
    let back = integrate_jet_adaptive(f, 0.15, 0.02, 1e-10);
    assert_eq!(back.value, -fwd.value);
    // Reversed onto 0 (the guard tests b - a, not b / a).
    let back0 = integrate_jet_adaptive(f, 0.15, 0.0, 1e-10);
    let fwd0 = integrate_jet_adaptive(f, 0.0, 0.15, 1e-10);
    assert!(fwd0.value > 1.0 && back0.value == -fwd0.value);
    // An interval symmetric about 0 is not empty (the guard tests b - a, not b + a): the
    // integral is the closed-form angle difference Theta(0.05) - Theta(-0.05).
    let l = Lorentzian { k: 1.2 };
    let g = |s: f64| l.curvature_jet(s, &[0.0, 40.0]);
    let want = l.angle(0.05, &[0.0, 40.0]) - l.angle(-0.05, &[0.0, 40.0]);
    let got = integrate_jet_adaptive(g, -0.05, 0.05, 1e-10).value;
    assert!(
        want > 1.0 && (got - want).abs() < 1e-9 * want,
        "{got} vs {want}"
    );
}

/// `failures` lists exactly the lines that failed; a box of zero width in a coordinate (a
/// fixed parameter) is a valid box (cargo-mutants survivors: `failures -> vec![]`, its `!`
/// deleted; `q_min > q_max` -> `>=` in `AnsatzRanges::validate`).
#[test]
fn failures_are_the_failed_lines_and_a_flat_box_is_valid() {
    let b = AnsatzRanges::new([0.0, 5.0], [0.2, 300.0], 0.2).unwrap();
    let r = check_ansatz(&wrong_near_the_tip(), &b);
    let failed: Vec<&str> = r.failures().iter().map(|l| l.name).collect();
    let want: Vec<&str> = r
        .lines
        .iter()
        .filter(|l| !l.passed)
        .map(|l| l.name)
        .collect();
    assert!(!want.is_empty() && want.len() < r.lines.len(), "{r}");
    assert_eq!(failed, want);
    let flat = AnsatzRanges::new([0.1, 40.0], [0.1, 40.0], 0.2).unwrap();
    let r = check_ansatz(&Lorentzian { k: 1.2 }, &flat);
    assert!(r.passed() && r.failures().is_empty(), "{r}");
}

/// The built-in families' parameter names (the labels of every report and CLI message), and
/// each has its angle in closed form (which routes the ROM to the closed-form Theta path).
#[test]
fn built_in_families_name_their_parameters() {
    use rod_core::ansatz::{ConstantCurvature, LorentzianGain};
    assert_eq!(Lorentzian { k: 1.2 }.names(), ["mu", "eps"]);
    assert_eq!(AffineCurvature.names(), ["kappa0", "kappa1"]);
    assert_eq!(ConstantCurvature.names(), ["kappa0"]);
    assert_eq!(LorentzianGain.names(), ["mu", "eps", "k"]);
    assert!(Lorentzian { k: 1.2 }.has_closed_form_angle());
    assert!(AffineCurvature.has_closed_form_angle());
    assert!(ConstantCurvature.has_closed_form_angle());
    assert!(LorentzianGain.has_closed_form_angle());
}

/// A derivative reported as exactly zero where the finite differences are not zero fails:
/// only both sides exactly zero is agreement (cargo-mutants survivor: the references' `r ==
/// 0.0` -> `r != 0.0` in `Comparison::finish`).
#[test]
fn a_derivative_left_out_is_caught() {
    let b = AnsatzRanges::new([0.0, 5.0], [0.2, 300.0], 0.2).unwrap();
    // d phi / d eps reported as exactly zero (a derivative left out).
    let missing = Planted {
        curv: Some(|_, j| j.grad[1] = 0.0),
        ..Planted::default()
    };
    let r = check_ansatz(&missing, &b);
    let l = r
        .line("curvature: gradient vs finite differences of phi")
        .unwrap();
    assert!(!l.passed && l.worst > 0.5, "{r}");
    assert_eq!(l.at.as_ref().unwrap().2, "phi_eps", "{r}");
}

/// The checker resolves a relative error of 1e-5 in any derivative it checks against finite
/// differences: the relative-error floors (1e-3 of a scale built from the value over the box
/// width) do not hide it (cargo-mutants survivors: the gradient floors' `value / width` ->
/// `value * width`, which for eps's box width of 295 1/m raises the floor 87,000-fold).
#[test]
fn a_relative_error_of_1e_5_in_a_derivative_is_resolved() {
    let b = AnsatzRanges::new([0.0, 5.0], [0.2, 300.0], 0.2).unwrap();
    let lines = [
        "curvature: gradient vs finite differences of phi",
        "curvature: Hessian vs finite differences of the gradient",
        "angle: gradient vs finite differences of Theta",
        "angle: Hessian vs finite differences of the gradient",
    ];
    // One derivative off by a relative 1e-5 (ten times the finite-difference tolerance 1e-6),
    // always its eps component.
    let off: [Planted; 4] = [
        Planted {
            curv: Some(|_, j| j.grad[1] *= 1.0 + 1e-5),
            ..Planted::default()
        },
        Planted {
            curv: Some(|_, j| j.hess[1][1] *= 1.0 + 1e-5),
            ..Planted::default()
        },
        Planted {
            angle: Some(|_, j| j.grad[1] *= 1.0 + 1e-5),
            ..Planted::default()
        },
        Planted {
            angle: Some(|_, j| j.hess[1][1] *= 1.0 + 1e-5),
            ..Planted::default()
        },
    ];
    for (which, name) in lines.iter().enumerate() {
        let r = check_ansatz(&off[which], &b);
        let l = r.line(name).unwrap();
        assert!(!l.passed, "{name}: {r}");
        let want = ["phi_eps", "phi_epseps", "Theta_eps", "Theta_epseps"][which];
        assert_eq!(l.at.as_ref().unwrap().2, want, "{name}: {r}");
        // The value checks pass (a wrong gradient also fails the Hessian line, whose
        // reference is the finite differences of that gradient).
        assert!(
            r.line("angle: Theta(s) vs adaptive quadrature of phi on [0, s]")
                .unwrap()
                .passed
        );
    }
}
