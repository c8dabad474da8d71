//! Every Appendix derivative against finite differences of what it differentiates, the
//! Rayleigh identities, SPD of M, and an independent check of the equations of motion
//! (a Lagrangian assembled from T, V, D by finite differences).

mod common;

use bend_rom::{EquationForm, RomConfig, RomModel, RomSystem};
use common::{affine_state, d1, d1v, gain_state, lorentz_state, with, Reference};
use proptest::prelude::*;
use rod_core::ansatz::{
    AffineCurvature, ConstantCurvature, CurvatureAnsatz, Lorentzian, LorentzianGain,
};
use rod_core::integrate::OdeSystem;

fn config() -> RomConfig {
    RomConfig::paper_bend_propagation()
}

/// The paper's configuration with q0 = `q` (a model checks q0 against its ansatz's N).
fn config_at<const N: usize>(q: &[f64; N]) -> RomConfig {
    let mut c = config();
    c.q0 = q.to_vec();
    c.qdot0 = vec![];
    c
}

/// FD steps of the gain family: the Lorentzian's in (mu, eps), 2e-3 of k in k.
fn gain_steps(q: &[f64; 3]) -> [f64; 3] {
    [2e-3 / q[1], 2e-3 * q[1], 2e-3 * q[2]]
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(f64::MIN_POSITIVE)
}

fn lorentz_steps(q: &[f64; 2]) -> [f64; 2] {
    [2e-3 / q[1], 2e-3 * q[1]]
}

fn mat_max<const N: usize>(m: &nalgebra::SMatrix<f64, N, N>) -> f64 {
    m.iter().fold(0.0f64, |a, b| a.max(b.abs()))
}

/// M(q) of the model against M from FD Jacobians of an independently integrated centreline.
fn check_mass<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    a: A,
    q: [f64; N],
    qd: [f64; N],
    steps: [f64; N],
) -> Result<(), TestCaseError> {
    let c = config_at(&q);
    let mut model = RomModel::new(a.clone(), &c).unwrap();
    let r = Reference::new(&a, &c, steps);
    let m = model.mass_matrix(&q);
    let mr = r.mass(&q);
    let scale = mat_max(&m);
    for i in 0..N {
        for j in 0..N {
            prop_assert!(
                rel(m[(i, j)], mr[i][j], scale) < 1e-8,
                "M[{i}{j}] {} vs FD {}",
                m[(i, j)],
                mr[i][j]
            );
            prop_assert_eq!(m[(i, j)].to_bits(), m[(j, i)].to_bits());
        }
    }
    // T from the velocity sweep equals 1/2 qd^T M qd.
    let _ = model.configuration_pass(0.0, &q);
    let v = model.velocity_pass(&qd);
    let mut t = 0.0;
    for i in 0..N {
        for j in 0..N {
            t += 0.5 * qd[i] * m[(i, j)] * qd[j];
        }
    }
    prop_assert!(rel(v.kinetic, t, t.abs()) < 1e-11);
    Ok(())
}

/// dM/dq_k against sixth-order FD of the model's M.
fn check_mass_derivative<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    a: A,
    q: [f64; N],
    steps: [f64; N],
) -> Result<(), TestCaseError> {
    let c = config_at(&q);
    let mut model = RomModel::new(a.clone(), &c).unwrap();
    let dm = model.mass_matrix_derivative(&q);
    let m_max = mat_max(&model.mass_matrix(&q));
    for k in 0..N {
        // The FD's own round-off, ~2e-16 (sum of |stencil weights| / 60) |M| / h, bounds what
        // it can resolve: a derivative far below |M| / h (near a stationary point of M in q_k)
        // is compared on that absolute floor (1e-8 x scale >= 5e-15 |M| / h).
        let scale = mat_max(&dm[k]).max(5e-7 * m_max / steps[k]).max(1e-300);
        for i in 0..N {
            for j in 0..N {
                let fd = d1(
                    |x| {
                        let mut m2 = RomModel::new(a.clone(), &c).unwrap();
                        m2.mass_matrix(&with(&q, k, x))[(i, j)]
                    },
                    q[k],
                    steps[k],
                );
                prop_assert!(
                    rel(dm[k][(i, j)], fd, scale) < 1e-8,
                    "dM/dq{k}[{i}{j}] {} vs FD {}",
                    dm[k][(i, j)],
                    fd
                );
            }
        }
    }
    Ok(())
}

/// V^e, V^r and their gradients and the muscle power against the reference potential (with
/// drag-muscle's activation law) and its FD derivatives in q and t.
fn check_potential<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    a: A,
    q: [f64; N],
    t: f64,
    steps: [f64; N],
) -> Result<(), TestCaseError> {
    let c = config_at(&q);
    let mut model = RomModel::new(a.clone(), &c).unwrap();
    let r = Reference::new(&a, &c, steps);
    let cfg = model.configuration_pass(t, &q);
    let v = cfg.elastic + cfg.muscle;
    prop_assert!(rel(v, r.potential(t, &q), v) < 1e-12);
    for i in 0..N {
        let g = cfg.grad_elastic[i] + cfg.grad_muscle[i];
        let fd = d1(|x| r.potential(t, &with(&q, i, x)), q[i], steps[i]);
        let scale = g.abs().max(fd.abs()).max(v / steps[i] * 1e-6);
        prop_assert!(rel(g, fd, scale) < 1e-8, "dV/dq{i} {g} vs FD {fd}");
    }
    let fd_t = d1(|tt| r.muscle_potential(tt, &q), t, 1e-4);
    // The FD's round-off is ~1e-16 V^r / h ~ 1e-12 V^r [1/s] (h = 1e-4 s): powers below
    // 1e-3 V^r [1/s] (the front off the rod) are compared in that absolute unit.
    let scale = cfg
        .muscle_power
        .abs()
        .max(fd_t.abs())
        .max(1e-3 * cfg.muscle);
    prop_assert!(
        rel(cfg.muscle_power, fd_t, scale) < 1e-7,
        "dV^r/dt {} vs FD {}",
        cfg.muscle_power,
        fd_t
    );
    Ok(())
}

/// Drag and damping forces against FD in qdot of the model's own Rayleigh functions; the
/// Rayleigh functions against the laws' densities; and the Rayleigh identities.
fn check_dissipation<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    a: A,
    q: [f64; N],
    qd: [f64; N],
    steps: [f64; N],
) -> Result<(), TestCaseError> {
    let c = config_at(&q);
    let mut model = RomModel::new(a.clone(), &c).unwrap();
    let r = Reference::new(&a, &c, steps);
    let _ = model.configuration_pass(0.0, &q);
    let v = model.velocity_pass(&qd);
    let (dd, dl) = r.rayleigh(&q, &qd);
    prop_assert!(rel(v.drag_rayleigh, dd, dd.abs()) < 1e-8);
    prop_assert!(rel(v.damping_rayleigh, dl, dl.abs()) < 1e-8);
    // Rayleigh identities: homogeneity of degree 3 (drag) and 2 (damping).
    let pd: f64 = (0..N).map(|i| v.drag_force[i] * qd[i]).sum();
    let pl: f64 = (0..N).map(|i| v.damping_force[i] * qd[i]).sum();
    prop_assert!(rel(pd, 3.0 * v.drag_rayleigh, pd.abs()) < 1e-12);
    prop_assert!(rel(pl, 2.0 * v.damping_rayleigh, pl.abs()) < 1e-12);
    prop_assert!(rel(v.dissipated_power, pd + pl, pd + pl) < 1e-12);
    let hs = r.velocity_steps(&qd);
    let (g, th) = r.jac(&q);
    let drag_abs = r.drag_force_abs(&q, &qd, &g, &th);
    for i in 0..N {
        let h = hs[i];
        let mut rayleigh = |x: f64| {
            let _ = model.configuration_pass(0.0, &q);
            let w = model.velocity_pass(&with(&qd, i, x));
            [w.drag_rayleigh, w.damping_rayleigh]
        };
        // Drag: small step (kinks of |v|^3); damping is quadratic in qd, so a large step is
        // exact up to round-off.
        let fd = [
            d1v(&mut rayleigh, qd[i], h)[0],
            d1v(&mut rayleigh, qd[i], 1e3 * h)[1],
        ];
        // Natural force scale of component i: D / (velocity scale of i).
        let vi = 1e5 * h;
        // Drag: at the kinks of |v|^3 every stencil is only O(h^2), and node contributions of
        // opposite sign can cancel, so the error is measured against sum_j |contribution_j|.
        let sd = v.drag_force[i]
            .abs()
            .max(3.0 * v.drag_rayleigh / vi * 1e-6)
            .max(drag_abs[i]);
        // Damping: the large step makes the FD exact but for its round-off, ~2e-16 D / H
        // (H = 1e3 h): a component far below D / H is compared on that floor (1e-8 x scale
        // >= 5e-15 D / H).
        let sl = v.damping_force[i]
            .abs()
            .max(2.0 * v.damping_rayleigh / vi * 1e-6)
            .max(5e-7 * v.damping_rayleigh / (1e3 * h));
        prop_assert!(
            rel(v.drag_force[i], fd[0], sd) < 1e-7,
            "dD_d/dqd{i} {} vs FD {}",
            v.drag_force[i],
            fd[0]
        );
        prop_assert!(
            rel(v.damping_force[i], fd[1], sl) < 1e-8,
            "dD_l/dqd{i} {} vs FD {}",
            v.damping_force[i],
            fd[1]
        );
    }
    Ok(())
}

/// The fused Coriolis vector h and dT/dq against their Appendix forms built from dM/dq:
/// h_i = sum_k (M_k qd)_i qd_k - 1/2 qd^T M_i qd, dT/dq_k = 1/2 qd^T M_k qd.
fn check_coriolis<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    a: A,
    q: [f64; N],
    qd: [f64; N],
) -> Result<(), TestCaseError> {
    let c = config_at(&q);
    let mut model = RomModel::new(a, &c).unwrap();
    let dm = model.mass_matrix_derivative(&q);
    let _ = model.configuration_pass(0.0, &q);
    let vl = model.velocity_pass(&qd);
    let vh = model.velocity_pass_hamiltonian(&qd);
    for i in 0..N {
        let mut mdot_qd = 0.0;
        let mut quad_i = 0.0;
        // The largest single term of quad_i: its terms can cancel (a CI-seeded run drew the
        // gain family at eps = 205 1/m, where quad_1 = -5.2e-12 came out 1.9e-10 apart
        // between the two paths, relative to itself), and each path is accurate relative to
        // them.
        let mut quad_terms = 0.0f64;
        for k in 0..N {
            for j in 0..N {
                mdot_qd += dm[k][(i, j)] * qd[j] * qd[k];
                let x = 0.5 * qd[k] * dm[i][(k, j)] * qd[j];
                quad_i += x;
                quad_terms = quad_terms.max(x.abs());
            }
        }
        let h = mdot_qd - quad_i;
        let scale = mdot_qd.abs().max(quad_i.abs()).max(1e-300);
        prop_assert!(
            rel(vl.coriolis[i], h, scale) < 1e-10,
            "h{i} {} vs {}",
            vl.coriolis[i],
            h
        );
        prop_assert!(
            rel(
                vh.dt_dq[i],
                quad_i,
                quad_i.abs().max(quad_terms).max(1e-300)
            ) < 1e-10,
            "dT/dq{i} {} vs {}",
            vh.dt_dq[i],
            quad_i
        );
    }
    Ok(())
}

/// The independent EOM check: with M, T, V, D assembled by the reference (FD Jacobians of an
/// independently integrated centreline, drag-muscle's laws), the Euler-Lagrange residual
/// d/dt (M qd) - dT/dq + dV/dq + dD/dqd, with qdd from the model's right-hand side and every
/// derivative by sixth-order FD, vanishes to 1e-8 relative to its largest term (each product
/// M_ij qdd_j counted as a term of its own).
fn check_eom<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    a: A,
    q: [f64; N],
    qd: [f64; N],
    t: f64,
    steps: [f64; N],
) -> Result<(), TestCaseError> {
    let c = config_at(&q);
    let model = RomModel::new(a.clone(), &c).unwrap();
    let mut sys = RomSystem::new(model, EquationForm::EulerLagrange, 1.0);
    let mut y = vec![0.0; 2 * N + 2];
    y[..N].copy_from_slice(&q);
    y[N..2 * N].copy_from_slice(&qd);
    let mut dy = vec![0.0; 2 * N + 2];
    sys.rhs(t, &y, &mut dy);
    let qdd: Vec<f64> = dy[N..2 * N].to_vec();
    prop_assert!(qdd.iter().all(|x| x.is_finite()));

    // Inner FD steps (the Jacobians of the centreline) 2x the given ones, outer ones 2x those:
    // a scan of both on a sharp bend (eps = 235 1/m near the tip) put this pair in the window
    // between round-off (smaller steps) and sixth-order truncation (larger), at ~7e-10.
    let steps: [f64; N] = std::array::from_fn(|i| 2.0 * steps[i]);
    let r = Reference::new(&a, &c, steps);
    let m = r.mass(&q);
    let outer: [f64; N] = std::array::from_fn(|i| 2.0 * steps[i]);
    // Directional derivative of M along qd: d/dtau M(q + tau qd).
    let tau = 1.0
        / (0..N)
            .map(|i| qd[i].abs() / outer[i])
            .fold(f64::MIN_POSITIVE, f64::max);
    let along = |x: f64| {
        let mut qq = q;
        for i in 0..N {
            qq[i] += x * qd[i];
        }
        let mm = r.mass(&qq);
        let mut out = [0.0; N];
        for i in 0..N {
            for j in 0..N {
                out[i] += mm[i][j] * qd[j];
            }
        }
        out
    };
    let mdot_qd = d1v(along, 0.0, tau);
    let (g, th) = r.jac(&q);
    let drag_abs = r.drag_force_abs(&q, &qd, &g, &th);
    for i in 0..N {
        let m_qdd: f64 = (0..N).map(|j| m[i][j] * qdd[j]).sum();
        // The products M_ij qdd_j can cancel (a CI run drew the gain family at eps = 250 1/m,
        // where the eps row's products are 8e-4 and their sum 1.1e-7): the FD M is accurate
        // relative to them, so they join the scale.
        let m_parts = (0..N).fold(0.0f64, |s, j| s.max((m[i][j] * qdd[j]).abs()));
        let dt_dq = d1(|x| r.kinetic(&with(&q, i, x), &qd), q[i], outer[i]);
        let dv_dq = d1(|x| r.potential(t, &with(&q, i, x)), q[i], steps[i]);
        let hq = r.velocity_steps(&qd)[i];
        let mut ray = |x: f64| {
            let (a1, a2) = r.rayleigh_with(&q, &with(&qd, i, x), &g, &th);
            [a1, a2]
        };
        let dd = d1v(&mut ray, qd[i], hq)[0] + d1v(&mut ray, qd[i], 1e3 * hq)[1];
        let res = m_qdd + mdot_qd[i] - dt_dq + dv_dq + dd;
        let scale = [m_qdd, m_parts, mdot_qd[i], dt_dq, dv_dq, dd, drag_abs[i]]
            .iter()
            .fold(0.0f64, |s, x| s.max(x.abs()));
        prop_assert!(
            res.abs() <= 1e-8 * scale,
            "EL residual {i}: {res:e} (scale {scale:e}): M qdd {m_qdd:e}, Mdot qd {:e}, dT/dq {dt_dq:e}, dV/dq {dv_dq:e}, dD/dqd {dd:e}",
            mdot_qd[i]
        );
    }
    Ok(())
}

/// The Hamiltonian right-hand side against the Euler-Lagrange one at the same state:
/// qdot_H = M^{-1} p = qd and pdot_H = d/dt (M qd) = M qdd + sum_k qd_k (dM/dq_k) qd.
fn check_forms<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    a: A,
    q: [f64; N],
    qd: [f64; N],
    t: f64,
) -> Result<(), TestCaseError> {
    let c = config_at(&q);
    let mut el = RomSystem::new(
        RomModel::new(a.clone(), &c).unwrap(),
        EquationForm::EulerLagrange,
        1.0,
    );
    let mut ha = RomSystem::new(
        RomModel::new(a.clone(), &c).unwrap(),
        EquationForm::Hamiltonian,
        1.0,
    );
    let y = el.initial_state(&q, &qd);
    let yh = ha.initial_state(&q, &qd);
    let mut dy = vec![0.0; 2 * N + 2];
    let mut dyh = vec![0.0; 2 * N + 2];
    el.rhs(t, &y, &mut dy);
    ha.rhs(t, &yh, &mut dyh);
    let mut model = RomModel::new(a, &c).unwrap();
    let m = model.mass_matrix(&q);
    let dm = model.mass_matrix_derivative(&q);
    for i in 0..N {
        prop_assert!(rel(dyh[i], qd[i], qd.iter().fold(0.0f64, |a, b| a.max(b.abs()))) < 1e-9);
        let mut pdot = 0.0;
        let mut sc = 0.0f64;
        for j in 0..N {
            pdot += m[(i, j)] * dy[N + j];
            sc = sc.max((m[(i, j)] * dy[N + j]).abs());
            for k in 0..N {
                let x = qd[k] * dm[k][(i, j)] * qd[j];
                pdot += x;
                sc = sc.max(x.abs());
            }
        }
        prop_assert!(
            rel(dyh[N + i], pdot, sc.max(dyh[N + i].abs())) < 1e-9,
            "pdot{i} {} vs {}",
            dyh[N + i],
            pdot
        );
    }
    for k in 2 * N..2 * N + 2 {
        prop_assert!(rel(dy[k], dyh[k], dy[k].abs().max(1e-300)) < 1e-9);
    }
    Ok(())
}

const AFFINE_STEPS: [f64; 2] = [2e-3, 1e-2];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn lorentzian_mass_matches_fd_centreline((q, qd, _t) in lorentz_state()) {
        check_mass(Lorentzian::new(1.2).unwrap(), q, qd, lorentz_steps(&q))?;
    }

    #[test]
    fn affine_mass_matches_fd_centreline((q, qd, _t) in affine_state()) {
        check_mass(AffineCurvature, q, qd, AFFINE_STEPS)?;
    }

    #[test]
    fn lorentzian_mass_derivative_matches_fd((q, _qd, _t) in lorentz_state()) {
        check_mass_derivative(Lorentzian::new(1.2).unwrap(), q, lorentz_steps(&q))?;
    }

    #[test]
    fn affine_mass_derivative_matches_fd((q, _qd, _t) in affine_state()) {
        check_mass_derivative(AffineCurvature, q, AFFINE_STEPS)?;
    }

    #[test]
    fn lorentzian_potential_gradients_match_fd((q, _qd, t) in lorentz_state()) {
        check_potential(Lorentzian::new(1.2).unwrap(), q, t, lorentz_steps(&q))?;
    }

    #[test]
    fn affine_potential_gradients_match_fd((q, _qd, t) in affine_state()) {
        check_potential(AffineCurvature, q, t, AFFINE_STEPS)?;
    }

    #[test]
    fn lorentzian_dissipation_matches_fd((q, qd, _t) in lorentz_state()) {
        check_dissipation(Lorentzian::new(1.2).unwrap(), q, qd, lorentz_steps(&q))?;
    }

    #[test]
    fn affine_dissipation_matches_fd((q, qd, _t) in affine_state()) {
        check_dissipation(AffineCurvature, q, qd, AFFINE_STEPS)?;
    }

    #[test]
    fn lorentzian_coriolis_matches_appendix_form((q, qd, _t) in lorentz_state()) {
        check_coriolis(Lorentzian::new(1.2).unwrap(), q, qd)?;
    }

    #[test]
    fn affine_coriolis_matches_appendix_form((q, qd, _t) in affine_state()) {
        check_coriolis(AffineCurvature, q, qd)?;
    }

    #[test]
    fn lorentzian_eom_matches_fd_lagrangian((q, qd, t) in lorentz_state()) {
        check_eom(Lorentzian::new(1.2).unwrap(), q, qd, t, lorentz_steps(&q))?;
    }

    #[test]
    fn affine_eom_matches_fd_lagrangian((q, qd, t) in affine_state()) {
        check_eom(AffineCurvature, q, qd, t, AFFINE_STEPS)?;
    }

    #[test]
    fn lorentzian_hamiltonian_rhs_matches_lagrange((q, qd, t) in lorentz_state()) {
        check_forms(Lorentzian::new(1.2).unwrap(), q, qd, t)?;
    }

    #[test]
    fn affine_hamiltonian_rhs_matches_lagrange((q, qd, t) in affine_state()) {
        check_forms(AffineCurvature, q, qd, t)?;
    }

    // The Lorentzian with its gain as a third coordinate, q = (mu, eps, k): every identity
    // the 2-coordinate model has.

    #[test]
    fn gain_mass_matches_fd_centreline((q, qd, _t) in gain_state()) {
        check_mass(LorentzianGain, q, qd, gain_steps(&q))?;
    }

    #[test]
    fn gain_mass_derivative_matches_fd((q, _qd, _t) in gain_state()) {
        check_mass_derivative(LorentzianGain, q, gain_steps(&q))?;
    }

    #[test]
    fn gain_potential_gradients_match_fd((q, _qd, t) in gain_state()) {
        check_potential(LorentzianGain, q, t, gain_steps(&q))?;
    }

    /// Includes the Rayleigh identities dD/dqdot . qdot = n D (n = 3 drag, 2 damping).
    #[test]
    fn gain_dissipation_matches_fd((q, qd, _t) in gain_state()) {
        check_dissipation(LorentzianGain, q, qd, gain_steps(&q))?;
    }

    #[test]
    fn gain_coriolis_matches_appendix_form((q, qd, _t) in gain_state()) {
        check_coriolis(LorentzianGain, q, qd)?;
    }

    #[test]
    fn gain_eom_matches_fd_lagrangian((q, qd, t) in gain_state()) {
        check_eom(LorentzianGain, q, qd, t, gain_steps(&q))?;
    }

    #[test]
    fn gain_hamiltonian_rhs_matches_lagrange((q, qd, t) in gain_state()) {
        check_forms(LorentzianGain, q, qd, t)?;
    }

    /// M is symmetric positive definite (its Cholesky factor exists) wherever det M exceeds
    /// the paper's threshold, over a wide range of bends including sharp ones near the base.
    #[test]
    fn mass_matrix_spd_above_threshold(mu in -0.05f64..0.25, eps in 0.5f64..800.0) {
        let c = config();
        let mut model = RomModel::new(Lorentzian::new(1.2).unwrap(), &c).unwrap();
        let m = model.mass_matrix(&[mu, eps]);
        let det = bend_rom::linalg::determinant(&m);
        if det > c.det_threshold {
            prop_assert!(m.cholesky().is_some(), "det {det:e} but not SPD: {m}");
            prop_assert!(m[(0, 0)] > 0.0 && m[(1, 1)] > 0.0);
        }
    }
}

/// The one-parameter constant-curvature family runs through the same checks (N = 1).
#[test]
fn constant_curvature_identities() {
    for (k0, kd, t) in [(3.0, 2.0, 0.1), (-12.0, 40.0, 0.7), (25.0, -5.0, 1.2)] {
        let steps = [1e-3];
        check_mass(ConstantCurvature, [k0], [kd], steps).unwrap();
        check_mass_derivative(ConstantCurvature, [k0], steps).unwrap();
        check_potential(ConstantCurvature, [k0], t, steps).unwrap();
        check_dissipation(ConstantCurvature, [k0], [kd], steps).unwrap();
        check_coriolis(ConstantCurvature, [k0], [kd]).unwrap();
        check_eom(ConstantCurvature, [k0], [kd], t, steps).unwrap();
        check_forms(ConstantCurvature, [k0], [kd], t).unwrap();
    }
}

/// The model's activation equals drag-muscle's pointwise law u(s, t) and du/dt at every node,
/// for steepness from the paper's 200 1/m up to 1e5 1/m (a front 10 um wide, where a single
/// cached exp(a s) would overflow), fronts anywhere on and off the rod and a time-varying
/// magnitude: u to 1e-14, du/dt to 1e-10 of its scale beta a alpha'.
#[test]
fn activation_matches_law() {
    use drag_muscle::{Activation, Schedule, StiffeningWave};
    let mut c = config();
    let l0 = c.rod.length;
    for a in [200.0, 3e3, 1e4, 1e5] {
        for (intercept, slope) in [(0.2 * l0, 0.8 * l0), (-0.05, 0.3), (0.0, 1.5)] {
            let wave = StiffeningWave::new(
                Schedule::Affine { intercept, slope },
                Schedule::Affine {
                    intercept: 0.2,
                    slope: 0.5,
                },
                a,
            )
            .unwrap();
            c.activation = wave.clone().into();
            let mut model = RomModel::new(Lorentzian::new(1.2).unwrap(), &c).unwrap();
            for t in [0.0, 0.1, 0.3, 0.77, 1.2, 3.0] {
                let scale = wave.magnitude(t) * a * slope.abs() + 1.0;
                for (s, u, ut) in model.activation_profile(t) {
                    let (ul, utl) = (wave.u(s, t), wave.du_dt(s, t));
                    assert!(
                        (u - ul).abs() < 1e-14,
                        "u at a={a} s={s} t={t}: {u} vs {ul}"
                    );
                    assert!(
                        (ut - utl).abs() < 1e-10 * scale,
                        "du/dt at a={a} s={s} t={t}: {ut} vs {utl}"
                    );
                }
            }
            // Far behind the front u = beta: the steep wave does not drop to 0 there.
            let (_, u_base, _) = model.activation_profile(3.0)[0];
            if intercept + slope * 3.0 > 0.05 {
                assert!(
                    (u_base - wave.magnitude(3.0)).abs() < 1e-14,
                    "a={a}: {u_base}"
                );
            }
        }
    }
}
