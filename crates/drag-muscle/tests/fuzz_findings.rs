//! Regressions found by the `run` fuzz target (docs/reliability-testing.md).

use drag_muscle::{Activation, ActivationLaw, NodeActivation, Schedule, StiffeningWave};

/// A valid wave (a = 200 1/m) on an arm 1e132 m long asked the node cache for a L / 1200 =
/// 1.7e131 reference points: `capacity overflow` panic. With more bins than nodes every node
/// is now its own reference point, and the cached u, du/dt equal the pointwise law.
#[test]
fn wave_cache_on_a_huge_arm() {
    let w = StiffeningWave::new(
        Schedule::Affine {
            intercept: 0.01,
            slope: 0.05,
        },
        Schedule::Constant { value: 0.5 },
        200.0,
    )
    .unwrap();
    let s = [0.0, 0.005, 0.0125, 0.02, 1e3, 0.5e132, 1e132];
    let mut na = NodeActivation::new(ActivationLaw::from(w.clone()), &s);
    assert_eq!(na.reference_points(), s.len());
    for t in [0.0, 0.1, 1.0] {
        let (u, du) = na.sample(t);
        for j in 0..s.len() {
            let (eu, edu) = (w.u(s[j], t), w.du_dt(s[j], t));
            assert!(
                (u[j] - eu).abs() <= 1e-15,
                "u at s = {}: {} vs {eu}",
                s[j],
                u[j]
            );
            assert!(
                (du[j] - edu).abs() <= 1e-12 * edu.abs().max(1.0),
                "du/dt at s = {}: {} vs {edu}",
                s[j],
                du[j]
            );
        }
    }
}
