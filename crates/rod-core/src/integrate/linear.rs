//! LU factorisations of the implicit methods' Newton matrices E = c I - J, with c real
//! (Radau IIA's real eigenvalue) or complex (its complex pair), for the dense and the banded
//! [`JacobianMatrix`] storage.
//!
//! Gaussian elimination with partial pivoting, in the order of LAPACK's `getf2` / `gbtf2`
//! (Anderson et al., *LAPACK Users' Guide*, 3rd ed., SIAM 1999): at step k the row of the
//! largest |pivot| (|re| + |im| for complex entries, LAPACK's `cabs1`) among rows k..k + lower
//! is swapped into place in columns k.., the multipliers are stored below the diagonal and
//! are not permuted by later swaps, so a solve applies swap k and elimination k in turn. A
//! banded matrix keeps `lower` extra superdiagonals for the fill-in of the swaps (storage
//! n x (2 lower + upper + 1)); the factorisation costs O(n lower (lower + upper)) and a solve
//! O(n (2 lower + upper)), against O(n^3) and O(n^2) dense. Nothing is allocated after
//! [`Lu::new`].
//!
//! (faer has dense and sparse LU but no band storage; for the systems here — n <= 10 dense,
//! banded rods of a few hundred unknowns — the hand loops are the right size.)

use super::jacobian::{JacobianMatrix, JacobianStructure};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A complex number re + i im (only what the factorisation needs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct C64 {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl C64 {
    /// re + i im.
    pub const fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }
}

impl Add for C64 {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.im + o.im)
    }
}
impl Sub for C64 {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.im - o.im)
    }
}
impl Mul for C64 {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Self::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
}
impl Div for C64 {
    type Output = Self;
    /// Smith's algorithm (no overflow for large components).
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        if o.re.abs() >= o.im.abs() {
            let r = o.im / o.re;
            let d = o.re + o.im * r;
            Self::new((self.re + self.im * r) / d, (self.im - self.re * r) / d)
        } else {
            let r = o.re / o.im;
            let d = o.re * r + o.im;
            Self::new((self.re * r + self.im) / d, (self.im * r - self.re) / d)
        }
    }
}
impl Neg for C64 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.re, -self.im)
    }
}

/// The scalars the factorisation runs on: f64 and [`C64`].
pub trait Field:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// 0.
    const ZERO: Self;
    /// A real number.
    fn from_re(x: f64) -> Self;
    /// The pivoting magnitude (|x|; |re| + |im| for complex numbers).
    fn mag(self) -> f64;
}

impl Field for f64 {
    const ZERO: Self = 0.0;
    #[inline(always)]
    fn from_re(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn mag(self) -> f64 {
        self.abs()
    }
}

impl Field for C64 {
    const ZERO: Self = C64::new(0.0, 0.0);
    #[inline(always)]
    fn from_re(x: f64) -> Self {
        C64::new(x, 0.0)
    }
    #[inline(always)]
    fn mag(self) -> f64 {
        self.re.abs() + self.im.abs()
    }
}

/// The factorisation failed: a zero (or non-finite) pivot in column `column`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Singular {
    /// The column whose pivot vanished.
    pub column: usize,
}

/// P E = L U of E = c I - J, dense or banded (see the module docs).
#[derive(Debug, Clone)]
pub struct Lu<T> {
    n: usize,
    /// Band: (lower, upper) of J; dense: None.
    band: Option<(usize, usize)>,
    /// Dense: n x n row-major. Band: column-major LAPACK band storage with leading dimension
    /// ld = 2 lower + upper + 1, entry (i, j) at (lower + upper + i - j) + j ld.
    a: Vec<T>,
    piv: Vec<usize>,
}

impl<T: Field> Lu<T> {
    /// Buffers for an n x n matrix in the storage of `structure`.
    pub fn new(n: usize, structure: JacobianStructure) -> Self {
        let probe = JacobianMatrix::new(n, structure);
        match probe.structure() {
            JacobianStructure::Dense => Self {
                n,
                band: None,
                a: vec![T::ZERO; n * n],
                piv: vec![0; n],
            },
            JacobianStructure::Banded { lower, upper } => Self {
                n,
                band: Some((lower, upper)),
                a: vec![T::ZERO; n * (2 * lower + upper + 1)],
                piv: vec![0; n],
            },
        }
    }

    /// Dimension n.
    pub fn dim(&self) -> usize {
        self.n
    }

    #[inline(always)]
    fn at(&self, i: usize, j: usize) -> usize {
        match self.band {
            None => i * self.n + j,
            Some((kl, ku)) => (kl + ku + i - j) + j * (2 * kl + ku + 1),
        }
    }

    /// Factorises E = c I - J (`jac` in the storage this was made for).
    pub fn factor(&mut self, c: T, jac: &JacobianMatrix) -> Result<(), Singular> {
        debug_assert_eq!(jac.dim(), self.n);
        self.a.iter_mut().for_each(|v| *v = T::ZERO);
        for i in 0..self.n {
            for j in jac.row_range(i) {
                let k = self.at(i, j);
                self.a[k] = -T::from_re(jac.get(i, j));
            }
            let k = self.at(i, i);
            self.a[k] = self.a[k] + c;
        }
        match self.band {
            None => self.factor_dense(),
            Some((kl, ku)) => self.factor_band(kl, ku),
        }
    }

    fn factor_dense(&mut self) -> Result<(), Singular> {
        let n = self.n;
        let a = &mut self.a;
        for k in 0..n {
            let mut p = k;
            let mut best = a[k * n + k].mag();
            for i in k + 1..n {
                let m = a[i * n + k].mag();
                if m > best {
                    best = m;
                    p = i;
                }
            }
            self.piv[k] = p;
            if !(best > 0.0 && best.is_finite()) {
                return Err(Singular { column: k });
            }
            if p != k {
                for j in k..n {
                    a.swap(k * n + j, p * n + j);
                }
            }
            let d = a[k * n + k];
            for i in k + 1..n {
                let l = a[i * n + k] / d;
                a[i * n + k] = l;
                for j in k + 1..n {
                    a[i * n + j] = a[i * n + j] - l * a[k * n + j];
                }
            }
        }
        Ok(())
    }

    fn factor_band(&mut self, kl: usize, ku: usize) -> Result<(), Singular> {
        let n = self.n;
        for k in 0..n {
            let last_row = (k + kl).min(n - 1);
            let mut p = k;
            let mut best = self.a[self.at(k, k)].mag();
            for i in k + 1..=last_row {
                let m = self.a[self.at(i, k)].mag();
                if m > best {
                    best = m;
                    p = i;
                }
            }
            self.piv[k] = p;
            if !(best > 0.0 && best.is_finite()) {
                return Err(Singular { column: k });
            }
            // U of row k reaches column k + kl + ku after the swaps.
            let last_col = (k + kl + ku).min(n - 1);
            if p != k {
                for j in k..=last_col {
                    let (x, y) = (self.at(k, j), self.at(p, j));
                    self.a.swap(x, y);
                }
            }
            let d = self.a[self.at(k, k)];
            for i in k + 1..=last_row {
                let ik = self.at(i, k);
                let l = self.a[ik] / d;
                self.a[ik] = l;
                for j in k + 1..=last_col {
                    let (ij, kj) = (self.at(i, j), self.at(k, j));
                    self.a[ij] = self.a[ij] - l * self.a[kj];
                }
            }
        }
        Ok(())
    }

    /// Solves E x = b in place (after a successful [`Lu::factor`]).
    pub fn solve(&self, b: &mut [T]) {
        let n = self.n;
        let (kl, reach) = match self.band {
            None => (n.saturating_sub(1), n.saturating_sub(1)),
            Some((kl, ku)) => (kl, kl + ku),
        };
        for k in 0..n {
            let p = self.piv[k];
            if p != k {
                b.swap(k, p);
            }
            let bk = b[k];
            for i in k + 1..=(k + kl).min(n - 1) {
                b[i] = b[i] - self.a[self.at(i, k)] * bk;
            }
        }
        for k in (0..n).rev() {
            let mut s = b[k];
            for j in k + 1..=(k + reach).min(n - 1) {
                s = s - self.a[self.at(k, j)] * b[j];
            }
            b[k] = s / self.a[self.at(k, k)];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// C64's arithmetic against products and quotients worked by hand, both branches of
    /// Smith's division (|re| >= |im| of the divisor and the other way round).
    #[test]
    #[allow(clippy::float_cmp)] // small integers and halves: exact in binary
    fn complex_arithmetic_by_hand() {
        let (a, b) = (C64::new(1.0, 2.0), C64::new(3.0, -1.0));
        let eq = |z: C64, re: f64, im: f64| assert_eq!((z.re, z.im), (re, im), "{z:?}");
        eq(a + b, 4.0, 1.0);
        eq(a - b, -2.0, 3.0);
        eq(a * b, 5.0, 5.0);
        eq(-a, -1.0, -2.0);
        // Division rounds (Smith's ratio r = im / re of the divisor): to a few ulps.
        let near = |z: C64, re: f64, im: f64| {
            assert!(
                (z.re - re).abs() < 1e-15 && (z.im - im).abs() < 1e-15,
                "{z:?}"
            );
        };
        // (5 + 5i) / (3 - i) = 1 + 2i; (5 + 5i) / (1 + 2i) = 3 - i (|im| > |re|).
        near((a * b) / b, 1.0, 2.0);
        near((a * b) / a, 3.0, -1.0);
        // (2 + 4i) / (2 + 2i) = 1.5 + 0.5i (|re| = |im|).
        eq(C64::new(2.0, 4.0) / C64::new(2.0, 2.0), 1.5, 0.5);
    }

    fn pseudo(i: usize, j: usize) -> f64 {
        let x = ((i * 7919 + j * 104_729) % 1000) as f64 / 1000.0;
        x - 0.5
    }

    fn check<T: Field + std::fmt::Debug>(
        structure: JacobianStructure,
        n: usize,
        c: T,
        to: impl Fn(T) -> (f64, f64),
    ) {
        let mut j = JacobianMatrix::new(n, structure);
        for i in 0..n {
            for k in j.row_range(i) {
                j.set(i, k, pseudo(i, k) * if i == k { 0.1 } else { 3.0 });
            }
        }
        let mut lu = Lu::<T>::new(n, structure);
        lu.factor(c, &j).unwrap();
        // The band solve against the dense one on the same matrix (an independent code
        // path), and the residual at round-off relative to |E| |x|.
        let b: Vec<T> = (0..n).map(|i| T::from_re(1.0 + i as f64)).collect();
        let mut x = b.clone();
        lu.solve(&mut x);
        let mut full = JacobianMatrix::dense(n);
        for i in 0..n {
            for k in j.row_range(i) {
                full.set(i, k, j.get(i, k));
            }
        }
        let mut dense = Lu::<T>::new(n, JacobianStructure::Dense);
        dense.factor(c, &full).unwrap();
        let mut xd = b.clone();
        dense.solve(&mut xd);
        let xmax = xd.iter().map(|v| v.mag()).fold(0.0, f64::max);
        for i in 0..n {
            let (re, im) = to(x[i] - xd[i]);
            assert!(
                re.abs() + im.abs() <= 1e-12 * xmax,
                "{structure:?} x[{i}]: {:?} vs {:?}",
                x[i],
                xd[i]
            );
            let mut r = c * x[i] - b[i];
            let mut scale = c.mag() * x[i].mag();
            for k in j.row_range(i) {
                r = r - T::from_re(j.get(i, k)) * x[k];
                scale += j.get(i, k).abs() * x[k].mag();
            }
            let (re, im) = to(r);
            // With a small shift the pivot growth is large (a check of band vs dense only).
            if c.mag() >= 1.0 {
                assert!(
                    re.abs() + im.abs() <= 1e-13 * scale,
                    "{structure:?} row {i}: {r:?}"
                );
            }
        }
    }

    #[test]
    fn dense_and_banded_solves_reproduce_the_right_hand_side() {
        for s in [
            JacobianStructure::Dense,
            JacobianStructure::Banded { lower: 1, upper: 1 },
            JacobianStructure::Banded { lower: 3, upper: 1 },
            JacobianStructure::Banded { lower: 0, upper: 2 },
            JacobianStructure::Banded { lower: 2, upper: 0 },
        ] {
            // A small shift makes pivoting necessary (the diagonal is not dominant).
            check(s, 17, 0.05, |v: f64| (v, 0.0));
            check(s, 17, C64::new(0.05, 0.7), |v: C64| (v.re, v.im));
            check(s, 17, 5.0, |v: f64| (v, 0.0));
            check(s, 17, C64::new(3.0, 4.0), |v: C64| (v.re, v.im));
            check(s, 1, 2.0, |v: f64| (v, 0.0));
        }
    }

    #[test]
    fn singular_matrix_is_reported() {
        let j = JacobianMatrix::dense(2);
        let mut lu = Lu::<f64>::new(2, JacobianStructure::Dense);
        assert_eq!(lu.factor(0.0, &j), Err(Singular { column: 0 }));
    }

    #[test]
    fn complex_division_is_exact_on_simple_values() {
        let z = C64::new(1.0, 2.0) / C64::new(3.0, -4.0);
        assert!((z.re - -0.2).abs() < 1e-16 && (z.im - 0.4).abs() < 1e-16);
    }
}
