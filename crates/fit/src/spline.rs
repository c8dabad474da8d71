//! Cubic smoothing splines (Reinsch) with the smoothing parameter chosen by generalised
//! cross-validation (GCV), for the `spline` route of [`fit_points`](crate::fit_points).
//!
//! For knots t_1 < ... < t_n and data y, the natural cubic spline g minimising
//! sum_i (y_i - g(t_i))^2 + lambda int g''^2 dt has values g = y - lambda Q gamma at the knots and
//! second derivatives gamma at the interior knots, (R + lambda Q^T Q) gamma = Q^T y, with the
//! banded Q (n x (n-2)) and R ((n-2) x (n-2)) of Green & Silverman (1994), Sec. 2.3. The
//! influence matrix is A = (I + lambda K)^-1, K = Q R^-1 Q^T; with K = U diag(d) U^T once, GCV
//! V(lambda) = (RSS / n) / (1 - tr A / n)^2 costs O(n) per lambda.

use crate::error::FitError;
use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// A natural cubic spline given by its knots, values and second derivatives at the knots.
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    t: Vec<f64>,
    g: Vec<f64>,
    m: Vec<f64>,
}

impl CubicSpline {
    /// Knots.
    pub fn knots(&self) -> &[f64] {
        &self.t
    }

    /// Values at the knots.
    pub fn values(&self) -> &[f64] {
        &self.g
    }

    fn interval(&self, x: f64) -> usize {
        let n = self.t.len();
        match self.t.binary_search_by(|v| v.total_cmp(&x)) {
            Ok(i) => i.min(n - 2),
            Err(i) => i.saturating_sub(1).min(n - 2),
        }
    }

    /// (g, g', g'') at x (linear extrapolation beyond the end knots, as a natural spline).
    pub fn eval(&self, x: f64) -> (f64, f64, f64) {
        let i = self.interval(x);
        let (a, b) = (self.t[i], self.t[i + 1]);
        let h = b - a;
        let (mi, mj) = (self.m[i], self.m[i + 1]);
        let (gi, gj) = (self.g[i], self.g[i + 1]);
        let (u, v) = (b - x, x - a);
        let ci = gi / h - mi * h / 6.0;
        let cj = gj / h - mj * h / 6.0;
        let g = mi * u * u * u / (6.0 * h) + mj * v * v * v / (6.0 * h) + ci * u + cj * v;
        let d1 = -mi * u * u / (2.0 * h) + mj * v * v / (2.0 * h) - ci + cj;
        let d2 = (mi * u + mj * v) / h;
        (g, d1, d2)
    }
}

/// A smoother for several data columns on shared knots: the eigen-decomposition of K.
#[derive(Debug, Clone)]
pub struct SmoothingSpline {
    t: Vec<f64>,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    eig: SymmetricEigen<f64, nalgebra::Dyn>,
}

impl SmoothingSpline {
    /// Prepares the smoother for strictly increasing knots `t` (at least 3).
    pub fn new(t: &[f64]) -> Result<Self, FitError> {
        let n = t.len();
        if n < 3 {
            return Err(FitError::TooFewPoints {
                what: "spline knots",
                got: n,
                need: 3,
            });
        }
        for (i, v) in t.iter().enumerate() {
            if !v.is_finite() {
                return Err(FitError::NotFinite {
                    field: "knots",
                    index: i,
                    value: *v,
                });
            }
        }
        for i in 1..n {
            if t[i] <= t[i - 1] {
                return Err(FitError::NotIncreasing {
                    index: i,
                    value: t[i],
                    previous: t[i - 1],
                });
            }
        }
        let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        let mut q = DMatrix::<f64>::zeros(n, n - 2);
        let mut r = DMatrix::<f64>::zeros(n - 2, n - 2);
        for j in 0..n - 2 {
            // interior knot i = j + 1
            q[(j, j)] = 1.0 / h[j];
            q[(j + 1, j)] = -1.0 / h[j] - 1.0 / h[j + 1];
            q[(j + 2, j)] = 1.0 / h[j + 1];
            r[(j, j)] = (h[j] + h[j + 1]) / 3.0;
            if j + 1 < n - 2 {
                r[(j, j + 1)] = h[j + 1] / 6.0;
                r[(j + 1, j)] = h[j + 1] / 6.0;
            }
        }
        let rinv_qt = r
            .clone()
            .cholesky()
            .ok_or(FitError::BadOption {
                field: "knots",
                value: n as f64,
                reason: "spline matrix R not positive definite",
            })?
            .solve(&q.transpose());
        let k = &q * rinv_qt;
        let k = (&k + k.transpose()) * 0.5;
        let eig = SymmetricEigen::new(k);
        Ok(Self {
            t: t.to_vec(),
            q,
            r,
            eig,
        })
    }

    /// GCV score (RSS / n) / (1 - tr A / n)^2 summed over the columns, at lambda.
    pub fn gcv(&self, cols: &[&[f64]], lambda: f64) -> f64 {
        let n = self.t.len() as f64;
        let d = &self.eig.eigenvalues;
        let tr: f64 = d.iter().map(|&dk| 1.0 / (1.0 + lambda * dk.max(0.0))).sum();
        let mut rss = 0.0;
        for y in cols {
            let z = self.eig.eigenvectors.transpose() * DVector::from_column_slice(y);
            for (zk, &dk) in z.iter().zip(d.iter()) {
                let f = lambda * dk.max(0.0) / (1.0 + lambda * dk.max(0.0));
                rss += (f * zk) * (f * zk);
            }
        }
        let den = 1.0 - tr / n;
        (rss / n) / (den * den)
    }

    /// The smoothing parameter minimising the summed GCV score: a log grid over the range set
    /// by the eigenvalues of K, refined by golden-section search.
    pub fn gcv_lambda(&self, cols: &[&[f64]]) -> f64 {
        let d = &self.eig.eigenvalues;
        let dmax = d.iter().copied().fold(0.0, f64::max).max(1e-300);
        let dmin = d
            .iter()
            .copied()
            .filter(|&v| v > 1e-9 * dmax)
            .fold(f64::INFINITY, f64::min);
        let lo = (1e-4 / dmax).log10();
        let hi = (1e4 / dmin.min(dmax)).log10();
        let n = 120;
        let mut best = (lo, f64::INFINITY);
        for i in 0..=n {
            let x = lo + (hi - lo) * i as f64 / n as f64;
            let v = self.gcv(cols, 10f64.powf(x));
            if v < best.1 {
                best = (x, v);
            }
        }
        let step = (hi - lo) / n as f64;
        let (mut a, mut b) = (best.0 - step, best.0 + step);
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..40 {
            let c = b - phi * (b - a);
            let e = a + phi * (b - a);
            if self.gcv(cols, 10f64.powf(c)) < self.gcv(cols, 10f64.powf(e)) {
                b = e;
            } else {
                a = c;
            }
        }
        10f64.powf(0.5 * (a + b))
    }

    /// The smoothing spline of `y` at smoothing parameter `lambda` (>= 0).
    pub fn fit(&self, y: &[f64], lambda: f64) -> Result<CubicSpline, FitError> {
        let n = self.t.len();
        if y.len() != n {
            return Err(FitError::LengthMismatch {
                a: "knots",
                len_a: n,
                b: "values",
                len_b: y.len(),
            });
        }
        let yv = DVector::from_column_slice(y);
        let m = &self.r + self.q.transpose() * &self.q * lambda;
        let gamma = m
            .cholesky()
            .ok_or(FitError::BadOption {
                field: "lambda",
                value: lambda,
                reason: "smoothing system not positive definite",
            })?
            .solve(&(self.q.transpose() * &yv));
        let g = &yv - &self.q * &gamma * lambda;
        let mut mm = vec![0.0; n];
        mm[1..n - 1].copy_from_slice(gamma.as_slice());
        Ok(CubicSpline {
            t: self.t.clone(),
            g: g.as_slice().to_vec(),
            m: mm,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Data with nothing to smooth but a line (a line plus the alternating, roughest pattern):
    /// the GCV score falls towards the linear fit, so `gcv_lambda` returns the top of its
    /// documented search range, 1e4 / d_min with d_min the smallest eigenvalue of K above
    /// 1e-9 d_max (within the refinement's bracket of one grid step), and the score there is
    /// below the score anywhere lower in the range (cargo-mutants survivors: the range's upper
    /// end and the eigenvalue floor).
    #[test]
    fn gcv_lambda_of_a_line_plus_roughness_is_the_top_of_its_range() {
        let t = knots();
        let sm = SmoothingSpline::new(&t).unwrap();
        let y: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(i, x)| 0.3 - 2.0 * x + if i % 2 == 0 { 1e-3 } else { -1e-3 })
            .collect();
        let d = &sm.eig.eigenvalues;
        let dmax = d.iter().copied().fold(0.0, f64::max);
        let dmin = d
            .iter()
            .copied()
            .filter(|&v| v > 1e-9 * dmax)
            .fold(f64::INFINITY, f64::min);
        // K = Q R^-1 Q^T has the line's two-dimensional null space: exactly two eigenvalues
        // at round-off, the rest well above the floor.
        let floor = d.iter().filter(|&&v| v <= 1e-9 * dmax).count();
        assert_eq!(floor, 2, "{d}");
        let (lo, hi) = ((1e-4 / dmax).log10(), (1e4 / dmin).log10());
        let step = (hi - lo) / 120.0;
        let lam = sm.gcv_lambda(&[&y]);
        let x = lam.log10();
        assert!(
            x >= hi - step && x <= hi + step,
            "log10 lambda {x}, range [{lo}, {hi}], step {step}"
        );
        let g = sm.gcv(&[&y], lam);
        for i in 0..=119 {
            let xi = lo + (hi - lo) * i as f64 / 120.0;
            assert!(sm.gcv(&[&y], 10f64.powf(xi)) > g, "at 10^{xi}");
        }
    }

    fn knots() -> Vec<f64> {
        (0..15)
            .map(|i| 0.2 * (i as f64 + 0.3 * (i as f64 * 1.3).sin()) / 14.0)
            .collect()
    }

    /// The GCV score against its definition computed from fits: RSS from the fitted values
    /// at the knots, tr A from the fits of the unit vectors (A's diagonal), and the knots
    /// reported as given (cargo-mutants: the trace's `1 + lambda d` -> `1 - lambda d` and
    /// `knots -> [..]` survived).
    #[test]
    fn gcv_is_its_definition_and_the_knots_are_the_given_ones() {
        let t = knots();
        let n = t.len();
        let sm = SmoothingSpline::new(&t).unwrap();
        let y1: Vec<f64> = t
            .iter()
            .map(|x| (30.0 * x).sin() + 0.1 * (97.0 * x).cos())
            .collect();
        let y2: Vec<f64> = t.iter().map(|x| x * x - 0.05 * (61.0 * x).sin()).collect();
        for lambda in [1e-8, 1e-6, 1e-4] {
            let mut tr = 0.0;
            for k in 0..n {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                tr += sm.fit(&e, lambda).unwrap().values()[k];
            }
            let mut rss = 0.0;
            for y in [&y1, &y2] {
                let f = sm.fit(y, lambda).unwrap();
                assert_eq!(f.knots(), &t[..]);
                rss += y
                    .iter()
                    .zip(f.values())
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>();
            }
            let den = 1.0 - tr / n as f64;
            let want = (rss / n as f64) / (den * den);
            let got = sm.gcv(&[&y1, &y2], lambda);
            assert!(
                (got - want).abs() <= 1e-8 * want,
                "lambda {lambda}: {got} vs {want}"
            );
        }
    }

    /// Straight lines are in the null space of the penalty: reproduced for every lambda, with
    /// g'' = 0.
    #[test]
    fn lines_are_reproduced() {
        let t = knots();
        let y: Vec<f64> = t.iter().map(|x| 0.3 - 2.0 * x).collect();
        let sm = SmoothingSpline::new(&t).unwrap();
        for lambda in [0.0, 1e-6, 1.0, 1e6] {
            let f = sm.fit(&y, lambda).unwrap();
            for x in [0.0, 0.031, 0.1, 0.17] {
                let (g, d1, d2) = f.eval(x);
                assert!((g - (0.3 - 2.0 * x)).abs() < 1e-9, "{lambda}: {g}");
                assert!((d1 + 2.0).abs() < 1e-7 && d2.abs() < 1e-5, "{d1} {d2}");
            }
        }
    }

    /// lambda -> 0 interpolates; the values, first and second derivatives are continuous at
    /// the knots, and g'' = 0 at the ends (natural spline).
    #[test]
    fn small_lambda_interpolates_and_is_c2() {
        let t = knots();
        let y: Vec<f64> = t.iter().map(|x| (20.0 * x).sin()).collect();
        let sm = SmoothingSpline::new(&t).unwrap();
        let f = sm.fit(&y, 1e-14).unwrap();
        for (i, &ti) in t.iter().enumerate() {
            assert!((f.eval(ti).0 - y[i]).abs() < 1e-8);
        }
        for &ti in &t[1..t.len() - 1] {
            let (a, b) = (f.eval(ti - 1e-9), f.eval(ti + 1e-9));
            assert!(
                (a.0 - b.0).abs() < 1e-7 && (a.1 - b.1).abs() < 1e-5 && (a.2 - b.2).abs() < 1e-3
            );
        }
        assert!(f.eval(t[0]).2.abs() < 1e-9 && f.eval(t[t.len() - 1]).2.abs() < 1e-9);
    }

    /// lambda -> infinity gives the least-squares straight line.
    #[test]
    fn large_lambda_is_regression_line() {
        let t = knots();
        let y: Vec<f64> = t.iter().map(|x| (20.0 * x).sin()).collect();
        let n = t.len() as f64;
        let (mt, my) = (t.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
        let sxy: f64 = t.iter().zip(&y).map(|(a, b)| (a - mt) * (b - my)).sum();
        let sxx: f64 = t.iter().map(|a| (a - mt) * (a - mt)).sum();
        let slope = sxy / sxx;
        let f = SmoothingSpline::new(&t).unwrap().fit(&y, 1e12).unwrap();
        for &x in &t {
            assert!((f.eval(x).0 - (my + slope * (x - mt))).abs() < 1e-6);
        }
    }
}
