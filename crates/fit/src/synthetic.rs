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

#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64 against the reference code's output (Vigna's splitmix64.c) for the seed
    /// 0x1a2b3c4d5e6f7531, as published with Apache Commons RNG's `SplitMix64Test`.
    #[test]
    fn splitmix_is_the_reference_generator() {
        let mut r = SplitMix(0x1a2b_3c4d_5e6f_7531);
        let want: [u64; 4] = [
            0x4141_3027_68c9_e9d0,
            0x64df_48c4_eab5_1b1a,
            0x4e72_3b53_dbd9_01b3,
            0xead8_3944_09dd_6454,
        ];
        for w in want {
            assert_eq!(r.next_u64(), w);
        }
    }

    /// The documented spacing: arc lengths jittered by +-17.5 % of L / (n - 1), so consecutive
    /// noise-free points are at most 1.35 spacings apart along the arm (a chord is at most
    /// its arc) and the last point is the tip.
    #[test]
    fn points_are_jittered_within_the_documented_band() {
        let (l, n) = (0.2, 24);
        let h = l / (n - 1) as f64;
        for seed in 0..20 {
            let p = labeled_points(0.1, 5.0, 1.0, 0.3, l, n, 0.0, seed).unwrap();
            assert_eq!(p.len(), n);
            assert_eq!(p[0], (0.0, 0.0));
            let mut arc_max: f64 = 0.0;
            for w in p.windows(2) {
                let d = ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt();
                assert!(
                    d > 0.0 && d <= 1.35 * h * (1.0 + 1e-12),
                    "seed {seed}: {d} vs {h}"
                );
                arc_max = arc_max.max(d);
            }
            assert!(
                arc_max > 1.05 * h,
                "seed {seed}: no jitter seen ({arc_max} vs {h})"
            );
            // The tip at arc length L: the centreline of a gentle bend ends within L of the base
            // and further than 0.9 L.
            let (x, y) = p[n - 1];
            let r = (x * x + y * y).sqrt();
            assert!(r <= l && r > 0.9 * l, "seed {seed}: tip at {r}");
        }
    }

    /// The generator's uniforms lie in (0, 1) with mean 1/2 and variance 1/12, and its
    /// Box-Muller normals have mean 0, variance 1 and the normal's fourth moment 3, to within
    /// about five standard errors of 40,000 draws (cargo-mutants survivors: `+ 0.5` -> `* 0.5`
    /// in `uniform`, `2 pi u2` -> `2 + pi u2` in `normal`).
    #[test]
    fn uniforms_and_normals_have_their_moments() {
        let m = 40_000;
        let mut r = SplitMix(7);
        let u: Vec<f64> = (0..m).map(|_| r.uniform()).collect();
        assert!(u.iter().all(|&x| x > 0.0 && x < 1.0));
        let mean = u.iter().sum::<f64>() / m as f64;
        let var = u.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / m as f64;
        // Standard errors: sqrt(1/12 / m) = 1.4e-3 for the mean, ~4e-4 for the variance.
        assert!((mean - 0.5).abs() < 7e-3, "uniform mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 2e-3, "uniform variance {var}");
        let z: Vec<f64> = (0..m).map(|_| r.normal()).collect();
        let mean = z.iter().sum::<f64>() / m as f64;
        let var = z.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / m as f64;
        let kurt = z.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / m as f64 / (var * var);
        // Standard errors: 5e-3 (mean), 7e-3 (variance), 2.4e-2 (kurtosis).
        assert!(mean.abs() < 2.5e-2, "normal mean {mean}");
        assert!((var - 1.0).abs() < 3.5e-2, "normal variance {var}");
        assert!((kurt - 3.0).abs() < 0.15, "normal kurtosis {kurt}");
    }

    /// The noise on the points has standard deviation sigma: the points of one arm with and
    /// without noise differ by sigma-sized Gaussian offsets (same seed, so the same arc lengths).
    #[test]
    fn the_noise_has_standard_deviation_sigma() {
        let (l, n, sigma) = (0.2, 2_000, 1e-3);
        let clean = labeled_points(0.1, 20.0, 1.65, 0.3, l, n, 0.0, 3).unwrap();
        let noisy = labeled_points(0.1, 20.0, 1.65, 0.3, l, n, sigma, 3).unwrap();
        let d: Vec<f64> = clean
            .iter()
            .zip(&noisy)
            .flat_map(|(a, b)| [b.0 - a.0, b.1 - a.1])
            .collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
        // 4,000 offsets: standard errors 1.6e-5 (mean) and 1.1e-5 (sd).
        assert!(mean.abs() < 8e-5, "{mean}");
        assert!((sd / sigma - 1.0).abs() < 0.06, "{sd}");
    }

    /// Two points (the base and the tip) are the fewest accepted; fewer points, a length that
    /// is not finite and positive, and a noise level that is not finite and >= 0 are refused
    /// naming the value.
    #[test]
    fn the_inputs_are_validated_at_their_edges() {
        let two = labeled_points(0.1, 5.0, 1.0, 0.0, 0.2, 2, 0.0, 1).unwrap();
        assert_eq!(two.len(), 2);
        assert_eq!(two[0], (0.0, 0.0));
        for n in [0, 1] {
            let e = labeled_points(0.1, 5.0, 1.0, 0.0, 0.2, n, 0.0, 1).unwrap_err();
            assert!(
                matches!(e, FitError::TooFewPoints { got, need: 2, .. } if got == n),
                "{e:?}"
            );
        }
        for l in [0.0, -0.2, f64::NAN, f64::INFINITY] {
            let e = labeled_points(0.1, 5.0, 1.0, 0.0, l, 8, 0.0, 1).unwrap_err();
            assert!(matches!(e, FitError::ZeroLength { .. }), "{l}: {e:?}");
        }
        for s in [-1e-3, f64::NAN, f64::INFINITY] {
            let e = labeled_points(0.1, 5.0, 1.0, 0.0, 0.2, 8, s, 1).unwrap_err();
            assert!(
                matches!(e, FitError::BadOption { field: "sigma", .. }),
                "{s}: {e:?}"
            );
        }
        assert!(labeled_points(0.1, 5.0, 1.0, 0.0, 0.2, 8, 0.0, 1).is_ok());
    }
}
