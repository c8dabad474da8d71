//! Branch-free elementary functions for batched node loops.
//!
//! A libm call per element stops the compiler from vectorising a loop; these kernels are plain
//! arithmetic and selects, so a loop over the quadrature nodes that calls them stays one
//! vector loop (and runs at the SIMD width of whatever target the caller is compiled for).
//!
//! [`atan`]: with a = |x|, the range is reduced to |z| <= tan(pi/8) by
//!
//! - a <= tan(pi/8): z = a, atan a = atan z;
//! - tan(pi/8) < a <= tan(3 pi/8): z = (a - 1)/(a + 1), atan a = pi/4 + atan z;
//! - a > tan(3 pi/8): z = -1/a, atan a = pi/2 + atan z;
//!
//! (one division for all three: z = num/den with the numerator and denominator selected), then
//! atan z = z + z^3 P(z^2) with P of degree 10. The coefficients of P are ours: a weighted
//! least-squares fit of (atan z - z)/z^3 in 60-digit arithmetic on 400 Chebyshev points of
//! z^2 in [0, tan^2(pi/8)], weight z^2 (so the *relative* error of atan is minimised); with the
//! coefficients rounded to double, the truncation error is 6.4e-18 relative (0.06 ulp). The
//! constants pi/4 and pi/2 are added as a (hi, lo) pair. The sign is restored by
//! `copysign`, so atan(-0) = -0 and NaN stays NaN. Measured against `f64::atan`: at most
//! 2 ulp apart (tested below).

/// tan(pi/8) = sqrt(2) - 1.
const TAN_PI_8: f64 = 0.414_213_562_373_095_03;
/// tan(3 pi/8) = sqrt(2) + 1.
const TAN_3PI_8: f64 = 2.414_213_562_373_095;
/// pi/4 as hi + lo.
const PIO4_HI: f64 = std::f64::consts::FRAC_PI_4;
const PIO4_LO: f64 = 3.061_616_997_868_383e-17;
/// pi/2 as hi + lo.
const PIO2_HI: f64 = std::f64::consts::FRAC_PI_2;
const PIO2_LO: f64 = 6.123_233_995_736_766e-17;

/// P(t), t = z^2, lowest degree first (see the module docs for how they were obtained).
const P: [f64; 11] = [
    -0.333_333_333_333_331_87,
    0.199_999_999_999_518_15,
    -0.142_857_142_800_440_26,
    0.111_111_107_767_594_47,
    -0.090_908_975_854_146_95,
    0.076_920_574_399_884_56,
    -0.066_630_752_295_866_49,
    0.058_476_963_231_656_07,
    -0.050_384_998_945_369_94,
    0.038_045_548_928_565_84,
    -0.017_887_779_925_664_465,
];

/// atan(x) [rad] without branches or libm calls (to 2 ulp of `f64::atan`; see the module
/// docs). Inline it into a loop over many arguments so that the loop vectorises.
#[inline(always)]
pub fn atan(x: f64) -> f64 {
    let a = x.abs();
    let big = a > TAN_3PI_8;
    let mid = a > TAN_PI_8;
    let num = if big {
        -1.0
    } else if mid {
        a - 1.0
    } else {
        a
    };
    let den = if big {
        a
    } else if mid {
        a + 1.0
    } else {
        1.0
    };
    let (hi, lo) = if big {
        (PIO2_HI, PIO2_LO)
    } else if mid {
        (PIO4_HI, PIO4_LO)
    } else {
        (0.0, 0.0)
    };
    let z = num / den;
    let t = z * z;
    // P(t) by Estrin's scheme (a dependency chain of depth 5 instead of Horner's 10, so that
    // many arguments in flight overlap).
    let t2 = t * t;
    let t4 = t2 * t2;
    let t8 = t4 * t4;
    let q0 = (P[0] + P[1] * t) + (P[2] + P[3] * t) * t2;
    let q1 = (P[4] + P[5] * t) + (P[6] + P[7] * t) * t2;
    let q2 = (P[8] + P[9] * t) + P[10] * t2;
    let p = (q0 + q1 * t4) + q2 * t8;
    let r = hi + (z + (z * t * p + lo));
    r.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn ulps(a: f64, b: f64) -> f64 {
        let m = a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
        (a - b).abs() / (m * f64::EPSILON)
    }

    #[test]
    fn atan_matches_libm_on_a_dense_sweep_and_at_the_reduction_boundaries() {
        let mut xs: Vec<f64> = (0..400_001)
            .map(|i| -200.0 + 400.0 * i as f64 / 400_000.0)
            .collect();
        for b in [TAN_PI_8, TAN_3PI_8, 1.0, 0.5, 2.0] {
            for d in [-1e-12, -1e-15, 0.0, 1e-15, 1e-12] {
                xs.push(b + d);
                xs.push(-(b + d));
            }
        }
        xs.extend([1e-300, 1e-20, 1e-8, 1e8, 1e20, 1e300, f64::MAX, 5e-324]);
        let mut worst: f64 = 0.0;
        let mut at = 0.0;
        for &x in &xs {
            let e = ulps(atan(x), x.atan());
            if e > worst {
                worst = e;
                at = x;
            }
        }
        assert!(worst <= 2.0, "worst {worst} ulp at x = {x:e}", x = at);
    }

    #[test]
    fn atan_special_values() {
        assert_eq!(atan(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(atan(-0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(
            atan(f64::INFINITY).to_bits(),
            std::f64::consts::FRAC_PI_2.to_bits()
        );
        assert_eq!(
            atan(f64::NEG_INFINITY).to_bits(),
            (-std::f64::consts::FRAC_PI_2).to_bits()
        );
        assert!(atan(f64::NAN).is_nan());
    }

    proptest! {
        #[test]
        fn atan_within_2_ulp_of_libm(x in -1e6f64..1e6) {
            prop_assert!(ulps(atan(x), x.atan()) <= 2.0);
        }

        #[test]
        fn atan_is_odd(x in -1e3f64..1e3) {
            prop_assert_eq!(atan(-x).to_bits(), (-atan(x)).to_bits());
        }
    }
}
