//! Curvature ansatz: every closed-form derivative against central finite differences, the angle
//! jet against quadrature of the curvature jet, and the Appendix ("Rod model") formulas written
//! out explicitly.
//!
//! Finite-difference tolerance. For a quantity g with natural variation scale sigma in the
//! parameter q_i (sigma = 1/eps for mu: the bend width; sigma = eps for eps; sigma = max(k, 1)
//! for k) the central difference with step h = 1e-6 sigma has truncation error
//! ~ (h / sigma)^2 |g| / sigma = 1e-12 |g| / sigma and round-off error ~ EPS |g| / h
//! = 2.2e-10 |g| / sigma. We accept |FD - exact| <= 1e-7 (|exact| + max |g(q +- h)| / sigma),
//! about 450 times the round-off bound and far below the size of any sign or factor error.

// Exact comparisons are intended where a value is an input (Table I) or exactly representable.
#![allow(clippy::float_cmp)]

use proptest::prelude::*;
use rod_core::ansatz::{
    integrate_jet, AffineCurvature, ConstantCurvature, CurvatureAnsatz, Jet, Lorentzian,
    LorentzianGain,
};
use rod_core::quadrature::CompositeGauss;

const L0: f64 = 0.2;
const REL: f64 = 1e-6;
const TOL: f64 = 1e-7;

/// Variation scale of each parameter of the Lorentzian families at q.
fn scales<const N: usize>(q: &[f64; N]) -> [f64; N] {
    let mut sc = [0.0; N];
    sc[0] = 1.0 / q[1];
    sc[1] = q[1];
    if N > 2 {
        sc[2] = q[2].abs().max(1.0);
    }
    sc
}

fn plus_minus<const N: usize>(q: &[f64; N], i: usize, h: f64) -> ([f64; N], [f64; N]) {
    let (mut qp, mut qm) = (*q, *q);
    qp[i] += h;
    qm[i] -= h;
    (qp, qm)
}

/// Magnitudes of the terms whose sum is the value and the gradient of a jet: the round-off of a
/// finite difference is EPS times these, not EPS times the (possibly cancelled) sum.
type Terms<const N: usize> = (f64, [f64; N]);

/// No cancellation: the terms are the value and gradient themselves.
fn own_terms<const N: usize>(j: &Jet<N>) -> Terms<N> {
    (j.value.abs(), j.grad.map(f64::abs))
}

/// Theta = F(s) - F(0), F = k atan(eps (sigma - mu)): the terms are F(s), F(0) and their
/// gradients (F_mu = -phi, F_eps = phi (sigma - mu) / eps, F_k = atan(..)).
fn angle_terms<const N: usize>(s: f64, q: &[f64; N], k: f64) -> Terms<N> {
    let (mu, eps) = (q[0], q[1]);
    let at = |x: f64| (eps * (x - mu)).atan().abs();
    let phi = |x: f64| k * eps / (1.0 + (eps * (x - mu)).powi(2));
    let mut g = [0.0; N];
    g[0] = phi(s) + phi(0.0);
    g[1] = (phi(s) * (s - mu).abs() + phi(0.0) * mu.abs()) / eps;
    if N > 2 {
        g[2] = at(s) + at(0.0);
    }
    (k * (at(s) + at(0.0)), g)
}

/// Checks grad and Hessian of `jet(q)` against central differences of value and grad;
/// `terms(q)` bounds the round-off (see [`Terms`]).
fn check_jet_fd<const N: usize>(
    what: &str,
    jet: impl Fn(&[f64; N]) -> Jet<N>,
    terms: impl Fn(&[f64; N]) -> Terms<N>,
    q: &[f64; N],
    sc: &[f64; N],
) -> Result<(), TestCaseError> {
    let j0 = jet(q);
    prop_assert!(j0.value.is_finite(), "{what}: value {}", j0.value);
    for i in 0..N {
        let h = REL * sc[i];
        let (qp, qm) = plus_minus(q, i, h);
        let (jp, jm) = (jet(&qp), jet(&qm));
        let (tp, tm) = (terms(&qp), terms(&qm));
        let fd = (jp.value - jm.value) / (2.0 * h);
        let tol = TOL * (j0.grad[i].abs() + tp.0.max(tm.0) / sc[i]);
        prop_assert!(
            (fd - j0.grad[i]).abs() <= tol,
            "{what}: d/dq{i} exact {} fd {} (tol {tol}) at q = {q:?}",
            j0.grad[i],
            fd
        );
        for k in 0..N {
            let fd2 = (jp.grad[k] - jm.grad[k]) / (2.0 * h);
            let tol2 = TOL * (j0.hess[k][i].abs() + tp.1[k].max(tm.1[k]) / sc[i]);
            prop_assert!(
                (fd2 - j0.hess[k][i]).abs() <= tol2,
                "{what}: d2/dq{k}dq{i} exact {} fd {} (tol {tol2}) at q = {q:?}",
                j0.hess[k][i],
                fd2
            );
            prop_assert!(
                (j0.hess[k][i] - j0.hess[i][k]).abs() <= 1e-14 * j0.hess[k][i].abs().max(1e-300),
                "{what}: Hessian not symmetric"
            );
        }
    }
    Ok(())
}

/// Checks the angle jet at s against a fine composite Gauss rule of the curvature jet on [0, s].
fn check_angle_vs_quadrature<const N: usize, A: CurvatureAnsatz<N>>(
    what: &str,
    a: &A,
    s: f64,
    q: &[f64; N],
) -> Result<(), TestCaseError> {
    let closed = a.angle_jet(s, q);
    if s <= 0.0 {
        prop_assert!(
            closed.value.abs() <= 1e-15,
            "{what}: Theta(0) = {}",
            closed.value
        );
        return Ok(());
    }
    // 400 panels x 8 nodes: panel width <= 0.5 mm, four times narrower than the sharpest bend
    // (1/eps = 2 mm), so the rule is accurate to round-off.
    let quad = integrate_jet(|x| a.curvature_jet(x, q), 0.0, s, 400);
    let tol_of = |x: f64| 1e-10 * (1.0 + x.abs());
    prop_assert!(
        (closed.value - quad.value).abs() <= tol_of(quad.value),
        "{what}: Theta {} vs quadrature {}",
        closed.value,
        quad.value
    );
    // Scale-aware: Theta_q has size |Theta| / sigma_q.
    let sc = scales(q);
    for i in 0..N {
        let t = 1e-10 * (quad.grad[i].abs() + 1.0 / sc[i]);
        prop_assert!(
            (closed.grad[i] - quad.grad[i]).abs() <= t,
            "{what}: Theta_q{i} {} vs quadrature {}",
            closed.grad[i],
            quad.grad[i]
        );
        for k in 0..N {
            let t2 = 1e-10 * (quad.hess[i][k].abs() + 1.0 / (sc[i] * sc[k]));
            prop_assert!(
                (closed.hess[i][k] - quad.hess[i][k]).abs() <= t2,
                "{what}: Theta_q{i}q{k} {} vs quadrature {}",
                closed.hess[i][k],
                quad.hess[i][k]
            );
        }
    }
    Ok(())
}

/// (mu, eps, s): mu in (0, L0), eps log-uniform in (1, 500) 1/m, s either anywhere in [0, L0] or
/// within a few bend widths of mu (where the derivatives are largest).
fn mu_eps_s() -> impl Strategy<Value = (f64, f64, f64)> {
    (
        1e-4..L0 - 1e-4,
        0.0..(500f64).ln(),
        0.0..=1.0f64,
        -6.0..6.0f64,
        any::<bool>(),
    )
        .prop_map(|(mu, le, u, t, near)| {
            let eps = le.exp().clamp(1.0 + 1e-9, 500.0);
            let s = if near {
                (mu + t / eps).clamp(0.0, L0)
            } else {
                u * L0
            };
            (mu, eps, s)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn lorentzian_curvature_jet_matches_fd((mu, eps, s) in mu_eps_s(), k in 0.5..3.0f64) {
        let a = Lorentzian::new(k).unwrap();
        let q = [mu, eps];
        check_jet_fd("phi", |q| a.curvature_jet(s, q), |q| own_terms(&a.curvature_jet(s, q)), &q, &scales(&q))?;
    }

    #[test]
    fn lorentzian_angle_jet_matches_fd((mu, eps, s) in mu_eps_s(), k in 0.5..3.0f64) {
        let a = Lorentzian::new(k).unwrap();
        let q = [mu, eps];
        check_jet_fd("Theta", |q| a.angle_jet(s, q), |q| angle_terms(s, q, k), &q, &scales(&q))?;
    }

    #[test]
    fn lorentzian_angle_jet_is_integral_of_curvature_jet(
        (mu, eps, s) in mu_eps_s(), k in 0.5..3.0f64,
    ) {
        let a = Lorentzian::new(k).unwrap();
        check_angle_vs_quadrature("Lorentzian", &a, s, &[mu, eps])?;
    }

    #[test]
    fn lorentzian_fast_paths_agree_with_jets((mu, eps, s) in mu_eps_s(), k in 0.5..3.0f64) {
        let a = Lorentzian::new(k).unwrap();
        let q = [mu, eps];
        let cj = a.curvature_jet(s, &q);
        let (v, g) = a.value_grad(s, &q);
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-14 * (x.abs() + y.abs()) + 1e-300;
        prop_assert!(close(a.value(s, &q), cj.value));
        prop_assert!(close(v, cj.value));
        prop_assert!(close(g[0], cj.grad[0]) && close(g[1], cj.grad[1]), "{g:?} vs {:?}", cj.grad);
        let aj = a.angle_jet(s, &q);
        prop_assert!((a.angle(s, &q) - aj.value).abs() <= 1e-14 * (1.0 + aj.value.abs()));
    }

    /// The Appendix formulas, written exactly as the paper prints them, in terms of phi.
    #[test]
    fn lorentzian_matches_appendix_formulas((mu, eps, s) in mu_eps_s(), k in 0.5..3.0f64) {
        let a = Lorentzian::new(k).unwrap();
        let q = [mu, eps];
        let phi = |x: f64| k * eps / (1.0 + (eps * (x - mu)).powi(2));
        let phi_mu = |x: f64| phi(x).powi(2) * 2.0 * eps * (x - mu) / k;
        let phi_eps = |x: f64| phi(x) / eps - phi(x).powi(2) * 2.0 * (x - mu).powi(2) / k;
        let cj = a.curvature_jet(s, &q);
        let close = |x: f64, y: f64, scale: f64| (x - y).abs() <= 1e-12 * scale;
        let ps = k * eps; // the peak curvature: scale of phi
        prop_assert!(close(cj.value, phi(s), ps));
        prop_assert!(close(cj.grad[0], phi_mu(s), ps * eps), "{} {}", cj.grad[0], phi_mu(s));
        prop_assert!(close(cj.grad[1], phi_eps(s), k), "{} {}", cj.grad[1], phi_eps(s));
        // Theta = k atan(eps (sigma - mu)) |_0^s and its derivatives |_0^s.
        let range = |f: &dyn Fn(f64) -> f64| f(s) - f(0.0);
        let th = range(&|x| k * (eps * (x - mu)).atan());
        let th_mu = range(&|x| -phi(x));
        let th_eps = range(&|x| phi(x) * (x - mu) / eps);
        let th_mumu = range(&|x| -phi_mu(x));
        let th_mueps = range(&|x| -phi_eps(x));
        let th_epsmu = range(&|x| phi_mu(x) * (x - mu) / eps - phi(x) / eps);
        let th_epseps = range(&|x| phi_eps(x) * (x - mu) / eps - phi(x) * (x - mu) / eps.powi(2));
        let aj = a.angle_jet(s, &q);
        prop_assert!(close(aj.value, th, k));
        prop_assert!(close(aj.grad[0], th_mu, ps), "{} {}", aj.grad[0], th_mu);
        prop_assert!(close(aj.grad[1], th_eps, k / eps), "{} {}", aj.grad[1], th_eps);
        prop_assert!(close(aj.hess[0][0], th_mumu, ps * eps), "{} {}", aj.hess[0][0], th_mumu);
        prop_assert!(close(aj.hess[0][1], th_mueps, k), "{} {}", aj.hess[0][1], th_mueps);
        prop_assert!(close(aj.hess[1][0], th_epsmu, k), "{} {}", aj.hess[1][0], th_epsmu);
        prop_assert!(close(aj.hess[1][1], th_epseps, k / (eps * eps)), "{} {}", aj.hess[1][1], th_epseps);
    }

    #[test]
    fn lorentzian_gain_jets_match_fd((mu, eps, s) in mu_eps_s(), k in 0.5..3.0f64) {
        let a = LorentzianGain;
        let q = [mu, eps, k];
        check_jet_fd("phi(k)", |q| a.curvature_jet(s, q), |q| own_terms(&a.curvature_jet(s, q)), &q, &scales(&q))?;
        check_jet_fd("Theta(k)", |q| a.angle_jet(s, q), |q| angle_terms(s, q, q[2]), &q, &scales(&q))?;
        check_angle_vs_quadrature("LorentzianGain", &a, s, &q)?;
    }

    /// The 3-parameter family restricted to fixed k is the 2-parameter one.
    #[test]
    fn lorentzian_gain_restricts_to_lorentzian((mu, eps, s) in mu_eps_s(), k in 0.5..3.0f64) {
        let g = LorentzianGain.angle_jet(s, &[mu, eps, k]);
        let l = Lorentzian::new(k).unwrap().angle_jet(s, &[mu, eps]);
        let c3 = LorentzianGain.curvature_jet(s, &[mu, eps, k]);
        let c2 = Lorentzian::new(k).unwrap().curvature_jet(s, &[mu, eps]);
        // Natural magnitudes: phi ~ k eps, d/dmu ~ eps, d/deps ~ 1/eps.
        let m = [eps, 1.0 / eps];
        let close = |x: f64, y: f64, scale: f64| (x - y).abs() <= 1e-14 * scale;
        prop_assert!(close(g.value, l.value, k) && close(c3.value, c2.value, k * eps));
        for i in 0..2 {
            prop_assert!(close(g.grad[i], l.grad[i], k * m[i]));
            prop_assert!(close(c3.grad[i], c2.grad[i], k * eps * m[i]));
            for j in 0..2 {
                prop_assert!(close(g.hess[i][j], l.hess[i][j], k * m[i] * m[j]));
                prop_assert!(close(c3.hess[i][j], c2.hess[i][j], k * eps * m[i] * m[j]));
            }
        }
        // Linear in k: phi_k = phi / k, phi_kk = 0.
        prop_assert!(close(c3.grad[2], c3.value / k, eps));
        prop_assert!(c3.hess[2][2] == 0.0 && g.hess[2][2] == 0.0);
    }
}

/// Wraps a family and forwards only the curvature jet, so the trait's default (quadrature)
/// angle jet is used.
struct QuadratureOnly<A>(A);

impl<const N: usize, A: CurvatureAnsatz<N>> CurvatureAnsatz<N> for QuadratureOnly<A> {
    fn names(&self) -> [&'static str; N] {
        self.0.names()
    }
    fn curvature_jet(&self, s: f64, q: &[f64; N]) -> Jet<N> {
        self.0.curvature_jet(s, q)
    }
}

fn assert_jets_close<const N: usize>(a: &Jet<N>, b: &Jet<N>, tol: f64) {
    assert!(
        (a.value - b.value).abs() <= tol,
        "{} vs {}",
        a.value,
        b.value
    );
    for i in 0..N {
        assert!(
            (a.grad[i] - b.grad[i]).abs() <= tol,
            "{:?} vs {:?}",
            a.grad,
            b.grad
        );
        for k in 0..N {
            assert!(
                (a.hess[i][k] - b.hess[i][k]).abs() <= tol,
                "{:?} vs {:?}",
                a.hess,
                b.hess
            );
        }
    }
}

proptest! {
    #[test]
    fn affine_default_angle_jet_equals_closed_form(
        k0 in -50.0..50.0f64, k1 in -500.0..500.0f64, s in 0.0..=L0,
    ) {
        let q = [k0, k1];
        let quad = QuadratureOnly(AffineCurvature).angle_jet(s, &q);
        let closed = AffineCurvature.angle_jet(s, &q);
        // Gauss is exact for the linear integrand: only round-off remains.
        assert_jets_close(&quad, &closed, 1e-13 * (1.0 + k0.abs() + k1.abs()));
        prop_assert!((closed.value - (k0 * s + 0.5 * k1 * s * s)).abs() <= 1e-14 * (1.0 + k0.abs() + k1.abs()));
        prop_assert!(closed.grad == [s, 0.5 * s * s]);
        // Curvature jet by FD (linear in q: exact up to round-off).
        let h = 1e-6;
        let c = AffineCurvature.curvature_jet(s, &q);
        prop_assert!(((AffineCurvature.value(s, &[k0 + h, k1]) - AffineCurvature.value(s, &[k0 - h, k1])) / (2.0 * h) - c.grad[0]).abs() < 1e-6);
        prop_assert!(((AffineCurvature.value(s, &[k0, k1 + h]) - AffineCurvature.value(s, &[k0, k1 - h])) / (2.0 * h) - c.grad[1]).abs() < 1e-6);
    }

    #[test]
    fn constant_default_angle_jet_equals_closed_form(k0 in -50.0..50.0f64, s in 0.0..=L0) {
        let q = [k0];
        let quad = QuadratureOnly(ConstantCurvature).angle_jet(s, &q);
        let closed = ConstantCurvature.angle_jet(s, &q);
        assert_jets_close(&quad, &closed, 1e-13 * (1.0 + k0.abs()));
        prop_assert!((closed.value - k0 * s).abs() <= 1e-15 * (1.0 + k0.abs()));
        prop_assert!(closed.grad == [s]);
    }
}

/// The default (adaptive quadrature) angle jet reproduces the closed form of a Lorentzian up to
/// the sharpest bend of the physical range (eps = 500 1/m), each component to 1e-10 of its
/// natural magnitude k eps^a (a = 0, +-1, +-2).
#[test]
fn default_angle_jet_reproduces_sharp_lorentzian() {
    let k = 1.2;
    let l = Lorentzian::new(k).unwrap();
    for &(mu, eps) in &[(0.04, 100.0), (0.1, 500.0), (0.15, 20.0), (0.001, 300.0)] {
        let m = [eps, 1.0 / eps];
        for i in 0..=20 {
            let s = L0 * i as f64 / 20.0;
            let q = [mu, eps];
            let quad = QuadratureOnly(l).angle_jet(s, &q);
            let c = l.angle_jet(s, &q);
            let tol = 1e-10 * k;
            assert!(
                (quad.value - c.value).abs() <= tol,
                "{} {}",
                quad.value,
                c.value
            );
            for a in 0..2 {
                assert!(
                    (quad.grad[a] - c.grad[a]).abs() <= tol * m[a],
                    "{:?} {:?}",
                    quad.grad,
                    c.grad
                );
                for b in 0..2 {
                    assert!(
                        (quad.hess[a][b] - c.hess[a][b]).abs() <= tol * m[a] * m[b],
                        "eps {eps} s {s}: {:?} {:?}",
                        quad.hess,
                        c.hess
                    );
                }
            }
        }
    }
}

#[test]
fn domain_checks_refuse_bad_parameters() {
    let l = Lorentzian::new(1.2).unwrap();
    assert!(l.check(&[0.1, 50.0]).is_ok());
    assert!(l.check(&[0.1, 0.0]).is_err());
    assert!(l.check(&[0.1, -1.0]).is_err());
    assert!(l.check(&[f64::NAN, 50.0]).is_err());
    assert!(l.check(&[0.1, f64::INFINITY]).is_err());
    let e = l.check(&[0.1, -1.0]).unwrap_err().to_string();
    assert!(e.contains("eps"), "{e}");
    assert!(Lorentzian::new(0.0).is_err());
    assert!(Lorentzian::new(-1.0).is_err());
    assert!(Lorentzian::new(f64::NAN).is_err());
    assert!(Lorentzian::new(1.65).is_ok());
    assert!(LorentzianGain.check(&[0.1, 50.0, 1.2]).is_ok());
    let e = LorentzianGain
        .check(&[0.1, 50.0, 0.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains('k'), "{e}");
    assert!(AffineCurvature.check(&[f64::NAN, 0.0]).is_err());
    assert!(ConstantCurvature.check(&[1.0]).is_ok());
    assert_eq!(l.names(), ["mu", "eps"]);
    assert_eq!(LorentzianGain.names(), ["mu", "eps", "k"]);
}

/// A composite rule of the angle: Theta(L0) from a CompositeGauss rule matches the closed form
/// (sanity link between the quadrature module and the ansatz).
#[test]
fn total_turning_angle_matches_closed_form() {
    let l = Lorentzian::new(1.2).unwrap();
    let q = [0.04, 100.0];
    let rule = CompositeGauss::new(0.0, L0, 64, 10).unwrap();
    let quad = rule.integrate(|s| l.value(s, &q));
    let closed = 1.2 * ((100.0 * (L0 - 0.04)).atan() + (100.0f64 * 0.04).atan());
    assert!((quad - closed).abs() < 1e-12, "{quad} vs {closed}");
    assert!((l.angle(L0, &q) - closed).abs() < 1e-14);
}

mod checker {
    //! `check_ansatz` passes the built-in families and catches deliberately wrong
    //! implementations: a sign error in a derivative, a batched override that assumes sorted
    //! nodes, an angle without its s = 0 term.

    use rod_core::ansatz::{
        check_ansatz, AffineCurvature, AnsatzRanges, ConstantCurvature, CurvatureAnsatz, Jet,
        Lorentzian, LorentzianGain, NodeJets,
    };

    fn lorentz_box() -> AnsatzRanges<2> {
        AnsatzRanges::new([0.0, 5.0], [0.2, 300.0], 0.2).unwrap()
    }

    #[test]
    fn built_in_families_pass() {
        let r = check_ansatz(&Lorentzian::new(1.2).unwrap(), &lorentz_box());
        assert!(r.passed(), "{r}");
        assert!(r.closed_form_angle);
        let g = AnsatzRanges::new([0.0, 5.0, 0.5], [0.2, 300.0, 2.0], 0.2).unwrap();
        let r = check_ansatz(&LorentzianGain, &g);
        assert!(r.passed(), "{r}");
        let r = check_ansatz(
            &AffineCurvature,
            &AnsatzRanges::new([-30.0, -150.0], [30.0, 150.0], 0.2).unwrap(),
        );
        assert!(r.passed(), "{r}");
        let r = check_ansatz(
            &ConstantCurvature,
            &AnsatzRanges::new([-40.0], [40.0], 0.2).unwrap(),
        );
        assert!(r.passed(), "{r}");
        // Every comparison looked at values, and the report prints one line per check.
        assert!(r.lines.iter().all(|l| l.compared > 0));
        let text = r.to_string();
        assert!(text.contains("overall: PASS"), "{text}");
        assert_eq!(text.lines().count(), r.lines.len() + 3);
    }

    /// The Lorentzian written by a user with only the two required methods (quadrature angle,
    /// default batched methods): passes too.
    #[derive(Clone)]
    struct Minimal;
    impl CurvatureAnsatz<2> for Minimal {
        fn names(&self) -> [&'static str; 2] {
            ["mu", "eps"]
        }
        fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
            Lorentzian { k: 1.2 }.curvature_jet(s, q)
        }
        fn check(&self, q: &[f64; 2]) -> Result<(), rod_core::RodError> {
            Lorentzian { k: 1.2 }.check(q)
        }
    }

    /// The Lorentzian with a planted closed-form peak: `shift` moves s* off mu, `scale`
    /// misreports phi there.
    struct WrongPeak {
        shift: f64,
        scale: f64,
    }
    impl CurvatureAnsatz<2> for WrongPeak {
        fn names(&self) -> [&'static str; 2] {
            ["mu", "eps"]
        }
        fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
            Lorentzian { k: 1.2 }.curvature_jet(s, q)
        }
        fn check(&self, q: &[f64; 2]) -> Result<(), rod_core::RodError> {
            Lorentzian { k: 1.2 }.check(q)
        }
        fn closed_form_peak(&self, q: &[f64; 2], _length: f64) -> Option<(f64, f64)> {
            let s = q[0] + self.shift;
            Some((self.scale * self.value(s, q), s))
        }
    }

    /// The peak line: reported for the families with a closed-form peak (the built-in
    /// Lorentzians pass it), absent for the others, and failed by a peak that is not the
    /// maximum, a value that is not phi there, or a point off the arm.
    #[test]
    fn closed_form_peak_is_checked() {
        let name = "peak: closed_form_peak vs phi(s*) and the largest |phi| on the arc grid";
        let r = check_ansatz(&Lorentzian::new(1.2).unwrap(), &lorentz_box());
        let line = r.line(name).expect("the peak line");
        assert!(line.passed && line.compared > 0, "{r}");
        let g = AnsatzRanges::new([0.0, 5.0, -2.0], [0.2, 300.0, 2.0], 0.2).unwrap();
        let r = check_ansatz(&LorentzianGain, &g);
        let line = r.line(name).expect("the gain Lorentzian's peak line");
        assert!(line.passed && line.compared > 0, "{r}");
        let r = check_ansatz(&Minimal, &lorentz_box());
        assert!(r.line(name).is_none(), "{r}");
        // mu in [0.05, 0.15]: a shift of 5 mm keeps s* on the arm, but nodes near mu beat it.
        let mut b = lorentz_box();
        b.q_min = [0.05, 50.0];
        b.q_max = [0.15, 300.0];
        for (shift, scale) in [(5e-3, 1.0), (0.0, 1.0 + 1e-6), (0.0, -1.0), (0.3, 1.0)] {
            let r = check_ansatz(&WrongPeak { shift, scale }, &b);
            let line = r.line(name).expect("the peak line");
            assert!(!line.passed, "shift {shift}, scale {scale}: {r}");
            assert!(!r.passed());
        }
        let r = check_ansatz(
            &WrongPeak {
                shift: 0.0,
                scale: 1.0,
            },
            &b,
        );
        assert!(r.passed(), "{r}");
    }

    #[test]
    fn minimal_user_ansatz_passes() {
        let mut b = lorentz_box();
        b.q_points = 6;
        b.s_points = 7;
        let r = check_ansatz(&Minimal, &b);
        assert!(r.passed(), "{r}");
        assert!(!r.closed_form_angle);
    }

    /// The paper's Lorentzian with the sign of dphi/dmu flipped in its curvature jet.
    struct WrongSign;
    impl CurvatureAnsatz<2> for WrongSign {
        fn names(&self) -> [&'static str; 2] {
            ["mu", "eps"]
        }
        fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
            let mut j = Lorentzian { k: 1.2 }.curvature_jet(s, q);
            j.grad[0] = -j.grad[0];
            j
        }
        fn angle_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
            Lorentzian { k: 1.2 }.angle_jet(s, q)
        }
        fn has_closed_form_angle(&self) -> bool {
            true
        }
    }

    #[test]
    fn wrong_sign_in_a_derivative_is_caught() {
        let r = check_ansatz(&WrongSign, &lorentz_box());
        assert!(!r.passed());
        let l = r
            .line("curvature: gradient vs finite differences of phi")
            .unwrap();
        assert!(!l.passed && l.worst > 0.5, "{r}");
        assert!(l.at.as_ref().unwrap().2.contains("mu"), "{r}");
        // value_grad (the default, from the jet) is consistent with the jet; the Hessian
        // fails too (against finite differences of the wrong gradient).
        assert!(
            r.line("curvature: value_grad() = curvature_jet() (value, gradient)")
                .unwrap()
                .passed
        );
        assert!(r.to_string().contains("FAIL"));
    }

    /// A structure-of-arrays override that assumes its nodes arrive sorted (it sorts them and
    /// writes the k-th smallest node's values to entry k): right on a sorted grid, wrong on the
    /// fused kernel's permuted, padded layout.
    struct SortedSoa;
    impl CurvatureAnsatz<2> for SortedSoa {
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
        fn eval_nodes_soa(&self, s: &[f64], q: &[f64; 2], out: &mut NodeJets<2>) {
            let mut sorted = s.to_vec();
            sorted.sort_by(f64::total_cmp);
            Lorentzian { k: 1.2 }.eval_nodes_soa(&sorted, q, out);
        }
    }

    #[test]
    fn sorted_order_soa_override_is_caught() {
        let r = check_ansatz(&SortedSoa, &lorentz_box());
        let l = r
            .line("batched: eval_nodes_soa vs single-point (shuffled, padded)")
            .unwrap();
        assert!(!l.passed && l.worst > 1e-2, "{r}");
        // The array-of-structures method (the default) is fine.
        assert!(
            r.line("batched: eval_nodes vs single-point (shuffled, padded)")
                .unwrap()
                .passed
        );
        assert!(!r.passed());
    }

    /// An angle that forgets the s = 0 term of its antiderivative: Theta(0) != 0.
    struct NoBaseAngle;
    impl CurvatureAnsatz<2> for NoBaseAngle {
        fn names(&self) -> [&'static str; 2] {
            ["mu", "eps"]
        }
        fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
            Lorentzian { k: 1.2 }.curvature_jet(s, q)
        }
        fn angle_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
            let j = Lorentzian { k: 1.2 }.angle_jet(s, q);
            let mut out = j;
            out.value = 1.2 * (q[1] * (s - q[0])).atan();
            out
        }
        fn has_closed_form_angle(&self) -> bool {
            true
        }
    }

    #[test]
    fn angle_inconsistent_with_curvature_is_caught() {
        let r = check_ansatz(&NoBaseAngle, &lorentz_box());
        let l = r
            .line("angle: Theta(s) vs adaptive quadrature of phi on [0, s]")
            .unwrap();
        assert!(!l.passed && l.worst > 1e-3, "{r}");
    }

    #[test]
    fn bad_ranges_are_refused() {
        assert!(AnsatzRanges::new([1.0, 0.0], [0.0, 1.0], 0.2).is_err());
        assert!(AnsatzRanges::new([0.0], [f64::NAN], 0.2).is_err());
        assert!(AnsatzRanges::new([0.0], [1.0], 0.0).is_err());
        // A box entirely outside the domain: no panic, a failing report that says so.
        let r = check_ansatz(
            &Lorentzian::new(1.2).unwrap(),
            &AnsatzRanges::new([0.0, -10.0], [0.2, -1.0], 0.2).unwrap(),
        );
        assert!(!r.passed());
        assert_eq!(r.q_outside, r.q_points);
        assert!(r.to_string().contains("no point of the box"));
    }
}
