//! Shape and curvature snapshots of a reduced-order state, for any curvature ansatz: the
//! curvature phi(s; q) and the inextensible, unshearable centreline it bends into (paper eq.
//! pos-orien), through the [`CurvatureAnsatz`] trait only.

use crate::run::Snapshot;
use rod_core::ansatz::CurvatureAnsatz;

/// Number of intervals of the uniform snapshot grid on [0, L0] (201 points).
pub const SNAPSHOT_POINTS: usize = 200;

/// The snapshot of the state q of `ansatz` at time `t` [s]: phi(s; q) and the centreline
/// r(s) = int_0^s (cos theta, sin theta), theta = theta0 + Theta(s; q), on `n + 1` uniform
/// points of [0, `length`] [m]; a centreline that cannot be integrated (q outside the
/// ansatz's domain) is NaN.
pub fn ansatz_snapshot<A: CurvatureAnsatz<N>, const N: usize>(
    ansatz: &A,
    q: &[f64; N],
    length: f64,
    theta0: f64,
    t: f64,
    n: usize,
) -> Snapshot {
    let n = n.max(1);
    let s: Vec<f64> = (0..=n).map(|i| length * i as f64 / n as f64).collect();
    let kappa: Vec<f64> = s.iter().map(|&x| ansatz.value(x, q)).collect();
    let ang = |x: f64| ansatz.angle(x, q);
    let (x, y) = match rod_core::kinematics::centreline_from_curvature(
        |x| ansatz.value(x, q),
        Some(&ang),
        theta0,
        &s,
    ) {
        Ok(c) => (c.x, c.y),
        Err(_) => (vec![f64::NAN; s.len()], vec![f64::NAN; s.len()]),
    };
    Snapshot {
        t,
        s_kappa: s.clone(),
        kappa,
        s_shape: s,
        x,
        y,
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp)]
mod tests {
    use super::*;
    use rod_core::ansatz::{ConstantCurvature, Lorentzian};

    /// A constant curvature bends into a circular arc of radius 1/kappa.
    #[test]
    fn constant_curvature_is_a_circle() {
        let s = ansatz_snapshot(&ConstantCurvature, &[10.0], 0.2, 0.0, 0.0, 40);
        for i in 0..s.x.len() {
            let (x, y) = (s.x[i], s.y[i]);
            // Centre at (0, 0.1): |r - c| = 0.1.
            let d = (x * x + (y - 0.1) * (y - 0.1)).sqrt();
            assert!((d - 0.1).abs() < 1e-10, "{d}");
            assert_eq!(s.kappa[i], 10.0);
        }
    }

    #[test]
    fn lorentzian_snapshot_has_the_papers_profile() {
        let a = Lorentzian::new(1.2).unwrap();
        let snap = ansatz_snapshot(&a, &[0.04, 100.0], 0.2, 0.5, 0.1, 200);
        assert_eq!(snap.s_kappa.len(), 201);
        let i = 40; // s = 0.04 = mu: the peak k eps.
        assert!((snap.kappa[i] - 120.0).abs() < 1e-9);
        assert!(snap.x.iter().chain(&snap.y).all(|v| v.is_finite()));
        let len: f64 = (1..201)
            .map(|j| {
                ((snap.x[j] - snap.x[j - 1]).powi(2) + (snap.y[j] - snap.y[j - 1]).powi(2)).sqrt()
            })
            .sum();
        assert!((len - 0.2).abs() < 1e-3, "{len}");
    }
}
