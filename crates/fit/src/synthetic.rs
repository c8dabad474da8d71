//! Synthetic labeled arms, for demos, figures and tests of [`fit_points`](crate::fit_points).

use crate::error::FitError;
use rod_core::ansatz::{CurvatureAnsatz, Lorentzian};
use rod_core::kinematics::centreline_from_curvature;

/// Labeled points of a synthetic arm of length `length` \[m\] holding the bend
/// phi(s; mu, eps) with gain k and base angle `theta0` \[rad\], base at the origin: the base plus
/// `n - 1` unevenly spaced points (arc lengths jittered by +-17.5 % of the spacing, the last at
/// the tip), positions from rod-core's centreline (paper eq. pos-orien), plus Gaussian noise of
/// standard deviation `sigma` \[m\] on every coordinate (seeded SplitMix64 + Box-Muller, so the
/// same seed gives the same points everywhere).
pub fn labeled_points(
    mu: f64,
    eps: f64,
    k: f64,
    theta0: f64,
    length: f64,
    n: usize,
    sigma: f64,
    seed: u64,
) -> Result<Vec<(f64, f64)>, FitError> {
    if n < 2 {
        return Err(FitError::TooFewPoints {
            what: "points",
            got: n,
            need: 2,
        });
    }
    if !(length.is_finite() && length > 0.0) {
        return Err(FitError::ZeroLength {
            what: "length",
            value: length,
        });
    }
    if !(sigma.is_finite() && sigma >= 0.0) {
        return Err(FitError::BadOption {
            field: "sigma",
            value: sigma,
            reason: "finite and >= 0",
        });
    }
    let a = Lorentzian::new(k)?;
    let q = [mu, eps];
    a.check(&q)?;
    let mut rng = SplitMix(seed);
    let mut s: Vec<f64> = (1..n)
        .map(|i| length * (i as f64 + 0.35 * (rng.uniform() - 0.5)) / (n - 1) as f64)
        .collect();
    s.insert(0, 0.0);
    s[n - 1] = length;
    let angle = |x: f64| a.angle(x, &q);
    let c = centreline_from_curvature(|x| a.value(x, &q), Some(&angle), theta0, &s)?;
    Ok(c.x
        .iter()
        .zip(&c.y)
        .map(|(x, y)| (x + sigma * rng.normal(), y + sigma * rng.normal()))
        .collect())
}

/// SplitMix64 with Box-Muller normals.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let u1 = self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}
