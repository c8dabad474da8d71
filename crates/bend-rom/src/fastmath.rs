//! Batched sin/cos for the configuration sweep: one branch-free kernel over all nodes (the
//! compiler can keep it in registers and vectorise it), instead of one libm call per node.
//!
//! Method (fdlibm/musl): x = n pi/2 + z with n = round(2x/pi) (magic-number rounding) and a
//! four-part Cody-Waite reduction (the first three parts of pi/2 have 33 significant bits, so
//! n * part is exact for |n| < 2^20; the fourth keeps z accurate near the zeros), then the minimax kernels of musl's `__sin` / `__cos` on
//! |z| <= pi/4 (errors below 1 ulp) and the quadrant's swap and signs. Arguments outside
//! |x| <= [`FAST_LIMIT`] (and non-finite ones) go to `f64::sin_cos`. The result agrees with
//! `f64::sin_cos` to ~1 ulp (tested below), i.e. to round-off.
//!
//! The reduction constants and kernel coefficients are those of fdlibm (via musl's libm, MIT
//! licence), whose notice is preserved here: "Copyright (C) 1993 by Sun Microsystems, Inc. All
//! rights reserved. Developed at SunPro, a Sun Microsystems, Inc. business. Permission to use,
//! copy, modify, and distribute this software is freely granted, provided that this notice is
//! preserved."

/// Largest |x| [rad] handled by the fast reduction.
pub const FAST_LIMIT: f64 = 1.0e5;

const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
const MAGIC: f64 = 6755399441055744.0; // 1.5 * 2^52
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32;

const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// (sin x, cos x) for |x| <= FAST_LIMIT (branch-free).
#[inline(always)]
pub(crate) fn sin_cos_reduced(x: f64) -> (f64, f64) {
    let t = x * TWO_OVER_PI + MAGIC;
    let n = t.to_bits();
    let r = t - MAGIC;
    let z = (((x - r * PIO2_1) - r * PIO2_2) - r * PIO2_3) - r * PIO2_3T;
    let z2 = z * z;
    let w = z2 * z2;
    // musl __sin(z, 0, 0).
    let rs = S2 + z2 * (S3 + z2 * S4) + z2 * w * (S5 + z2 * S6);
    let s = z + z2 * z * (S1 + z2 * rs);
    // musl __cos(z, 0).
    let rc = z2 * (C1 + z2 * (C2 + z2 * C3)) + w * w * (C4 + z2 * (C5 + z2 * C6));
    let hz = 0.5 * z2;
    let one_m = 1.0 - hz;
    let c = one_m + (((1.0 - one_m) - hz) + z2 * rc);
    // Quadrant n mod 4: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s).
    let swap = n & 1 == 1;
    let (a, b) = if swap { (c, s) } else { (s, c) };
    let sign_s = (n & 2) << 62;
    let sign_c = (n.wrapping_add(1) & 2) << 62;
    (
        f64::from_bits(a.to_bits() ^ sign_s),
        f64::from_bits(b.to_bits() ^ sign_c),
    )
}

/// sn[j], cs[j] = sin x[j], cos x[j] for the first min(len) entries.
pub fn sin_cos_batch(x: &[f64], sn: &mut [f64], cs: &mut [f64]) {
    for ((&xj, s), c) in x.iter().zip(sn.iter_mut()).zip(cs.iter_mut()) {
        let (a, b) = sin_cos_reduced(xj);
        *s = a;
        *c = b;
    }
    for ((&xj, s), c) in x.iter().zip(sn.iter_mut()).zip(cs.iter_mut()) {
        if xj.is_nan() || xj.abs() > FAST_LIMIT {
            (*s, *c) = xj.sin_cos();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        // Distance in units of the spacing at the larger magnitude (floored at 2^-60 for values
        // near zero, which the absolute reduction error dominates).
        let m = a.abs().max(b.abs()).max(2f64.powi(-60));
        (a - b).abs() / (m * f64::EPSILON)
    }

    #[test]
    fn matches_libm_to_round_off() {
        let mut xs = Vec::new();
        // Dense sweep over the range a rod angle takes, plus quadrant boundaries and specials.
        for i in 0..200_001 {
            xs.push(-30.0 + 60.0 * i as f64 / 200_000.0);
        }
        for k in -40..=40 {
            let b = k as f64 * std::f64::consts::FRAC_PI_4;
            for d in [-1e-9, -1e-15, 0.0, 1e-15, 1e-9] {
                xs.push(b + d);
            }
        }
        xs.extend([0.0, -0.0, 1e-300, -1e-300, 9.9e4, -9.9e4, 3.0e5, 1e300]);
        let mut sn = vec![0.0; xs.len()];
        let mut cs = vec![0.0; xs.len()];
        sin_cos_batch(&xs, &mut sn, &mut cs);
        let mut worst: f64 = 0.0;
        let mut at = 0.0;
        for (j, &x) in xs.iter().enumerate() {
            let (s, c) = x.sin_cos();
            let e = ulps(sn[j], s).max(ulps(cs[j], c));
            if e > worst {
                worst = e;
                at = x;
            }
        }
        assert!(worst <= 1.5, "worst error {worst} ulp at x = {at:e}");
        let (s, c) = (f64::NAN, f64::INFINITY);
        let mut o = [0.0; 2];
        let mut p = [0.0; 2];
        sin_cos_batch(&[s, c], &mut o, &mut p);
        assert!(o.iter().chain(&p).all(|v| v.is_nan()));
    }
}
