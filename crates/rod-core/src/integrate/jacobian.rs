//! Jacobian storage for the implicit methods: dense for small systems, banded for large ones
//! whose unknowns couple only to their neighbours (the full rod as a first-order system: each
//! node's state depends on a few neighbouring nodes), and the finite-difference Jacobian used
//! when a system does not supply its own ([`super::OdeSystem::jacobian`]).
//!
//! Banded storage keeps, for each row i, the columns i - lower ..= i + upper
//! (`lower + upper + 1` numbers per row, row-major), so a 600-unknown system with bandwidths
//! (6, 6) stores 7,800 numbers instead of 360,000, and its finite-difference Jacobian costs
//! `lower + upper + 1` right-hand sides instead of n (Curtis, Powell and Reid, "On the
//! estimation of sparse Jacobian matrices", *J. Inst. Maths Applics* 13 (1974) 117-119:
//! columns j and j + w, w = lower + upper + 1, touch disjoint rows and are differenced
//! together).

use super::OdeSystem;

/// How a Jacobian df/dy is stored (see [`super::OdeSystem::jacobian_structure`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JacobianStructure {
    /// Every entry may be nonzero (n x n, row-major).
    #[default]
    Dense,
    /// df_i/dy_j = 0 unless i - lower <= j <= i + upper. Bandwidths of n or more are read as
    /// n - 1 (a full band).
    Banded {
        /// Number of subdiagonals (entries below the diagonal in each column).
        lower: usize,
        /// Number of superdiagonals.
        upper: usize,
    },
}

/// A Jacobian df/dy of an n-dimensional system in the storage of a [`JacobianStructure`].
///
/// Entries outside the band of a banded matrix are structural zeros: [`JacobianMatrix::get`]
/// returns 0 there, and [`JacobianMatrix::set`] / [`JacobianMatrix::add`] of a nonzero value
/// there is a logic error of the caller (a debug assertion; ignored in release builds).
#[derive(Debug, Clone, PartialEq)]
pub struct JacobianMatrix {
    n: usize,
    lower: usize,
    upper: usize,
    banded: bool,
    /// Row-major: n x n (dense) or n x (lower + upper + 1) (banded, column j of row i at
    /// index j + lower - i).
    data: Vec<f64>,
}

impl JacobianMatrix {
    /// A zero n x n Jacobian in the given storage (bandwidths clamped to n - 1).
    pub fn new(n: usize, structure: JacobianStructure) -> Self {
        match structure {
            JacobianStructure::Dense => Self {
                n,
                lower: n.saturating_sub(1),
                upper: n.saturating_sub(1),
                banded: false,
                data: vec![0.0; n * n],
            },
            JacobianStructure::Banded { lower, upper } => {
                let lower = lower.min(n.saturating_sub(1));
                let upper = upper.min(n.saturating_sub(1));
                Self {
                    n,
                    lower,
                    upper,
                    banded: true,
                    data: vec![0.0; n * (lower + upper + 1)],
                }
            }
        }
    }

    /// A zero dense n x n Jacobian.
    pub fn dense(n: usize) -> Self {
        Self::new(n, JacobianStructure::Dense)
    }

    /// A zero banded n x n Jacobian with `lower` sub- and `upper` superdiagonals.
    pub fn banded(n: usize, lower: usize, upper: usize) -> Self {
        Self::new(n, JacobianStructure::Banded { lower, upper })
    }

    /// Dimension n.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The storage ([`JacobianStructure::Banded`] with the clamped bandwidths, or dense).
    pub fn structure(&self) -> JacobianStructure {
        if self.banded {
            JacobianStructure::Banded {
                lower: self.lower,
                upper: self.upper,
            }
        } else {
            JacobianStructure::Dense
        }
    }

    /// (lower, upper) bandwidths (n - 1 each for a dense matrix).
    pub fn bandwidths(&self) -> (usize, usize) {
        (self.lower, self.upper)
    }

    /// True when entry (i, j) is stored (inside the band; always for dense storage).
    #[inline]
    pub fn in_band(&self, i: usize, j: usize) -> bool {
        i < self.n && j < self.n && j + self.lower >= i && j <= i + self.upper
    }

    #[inline]
    fn index(&self, i: usize, j: usize) -> usize {
        if self.banded {
            i * (self.lower + self.upper + 1) + (j + self.lower - i)
        } else {
            i * self.n + j
        }
    }

    /// Entry (i, j) = df_i/dy_j (0 outside the band). Panics if i or j >= n.
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        assert!(
            i < self.n && j < self.n,
            "({i}, {j}) outside {0} x {0}",
            self.n
        );
        if self.in_band(i, j) {
            self.data[self.index(i, j)]
        } else {
            0.0
        }
    }

    /// Sets entry (i, j) (see the type docs for entries outside the band).
    #[inline]
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        if self.in_band(i, j) {
            let k = self.index(i, j);
            self.data[k] = v;
        } else {
            debug_assert!(v == 0.0, "({i}, {j}) = {v} outside the band");
        }
    }

    /// Adds `v` to entry (i, j) (see the type docs for entries outside the band).
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        if self.in_band(i, j) {
            let k = self.index(i, j);
            self.data[k] += v;
        } else {
            debug_assert!(v == 0.0, "({i}, {j}) += {v} outside the band");
        }
    }

    /// Sets every entry to zero.
    pub fn fill_zero(&mut self) {
        self.data.iter_mut().for_each(|v| *v = 0.0);
    }

    /// The columns j of row i that are stored: max(0, i - lower) ..= min(n - 1, i + upper).
    #[inline]
    pub fn row_range(&self, i: usize) -> std::ops::RangeInclusive<usize> {
        i.saturating_sub(self.lower)..=(i + self.upper).min(self.n.saturating_sub(1))
    }

    /// out = J x.
    pub fn mul_vec(&self, x: &[f64], out: &mut [f64]) {
        for i in 0..self.n {
            let mut s = 0.0;
            for j in self.row_range(i) {
                s += self.data[self.index(i, j)] * x[j];
            }
            out[i] = s;
        }
    }

    /// True when every stored entry is finite.
    pub fn is_finite(&self) -> bool {
        self.data.iter().all(|v| v.is_finite())
    }

    /// The largest |entry| over each row, summed: the infinity norm max_i sum_j |J_ij|.
    pub fn norm_inf(&self) -> f64 {
        (0..self.n)
            .map(|i| {
                self.row_range(i)
                    .map(|j| self.data[self.index(i, j)].abs())
                    .sum::<f64>()
            })
            .fold(0.0, f64::max)
    }
}

/// Scratch buffers of [`finite_difference`] (allocated once per run).
#[derive(Debug, Clone)]
pub(crate) struct FdWork {
    y: Vec<f64>,
    f1: Vec<f64>,
    delta: Vec<f64>,
}

impl FdWork {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            y: vec![0.0; n],
            f1: vec![0.0; n],
            delta: vec![0.0; n],
        }
    }
}

/// Forward-difference Jacobian of `sys` at (t, y) with f0 = f(t, y) into `jac` (zeroed here):
/// column j from the step delta_j = sqrt(u max(1e-5, |y_j|)) (u the unit round-off, RADAU5's
/// choice), columns j, j + w, j + 2w, ... together for a banded matrix with
/// w = lower + upper + 1 (they touch disjoint rows). Returns the number of right-hand sides
/// evaluated: n for dense storage, min(n, w) for banded.
pub(crate) fn finite_difference<S: OdeSystem + ?Sized>(
    sys: &mut S,
    t: f64,
    y: &[f64],
    f0: &[f64],
    jac: &mut JacobianMatrix,
    work: &mut FdWork,
) -> usize {
    let n = y.len();
    jac.fill_zero();
    let (lower, upper) = jac.bandwidths();
    let groups = if jac.banded {
        (lower + upper + 1).min(n)
    } else {
        n
    };
    for (d, &v) in work.delta.iter_mut().zip(y) {
        *d = (f64::EPSILON * v.abs().max(1e-5)).sqrt();
    }
    for g in 0..groups {
        work.y.copy_from_slice(y);
        let mut j = g;
        while j < n {
            work.y[j] = y[j] + work.delta[j];
            j += groups;
        }
        sys.rhs(t, &work.y, &mut work.f1);
        let mut j = g;
        while j < n {
            // Rows i with j in row_range(i): j - upper ..= j + lower.
            let lo = j.saturating_sub(upper);
            let hi = (j + lower).min(n - 1);
            let inv = 1.0 / (work.y[j] - y[j]);
            for i in lo..=hi {
                jac.set(i, j, (work.f1[i] - f0[i]) * inv);
            }
            j += groups;
        }
    }
    groups
}

#[cfg(test)]
mod tests {
    // Exact entries are set and read back: exact comparisons are the point.
    #![allow(clippy::float_cmp)]
    use super::*;

    /// A tridiagonal linear system dy_i = sum_j a_ij y_j + y_i^2 / 2 (nonlinear diagonal).
    struct Tri(usize);
    impl OdeSystem for Tri {
        fn dim(&self) -> usize {
            self.0
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            let n = self.0;
            for i in 0..n {
                let l = if i > 0 { y[i - 1] } else { 0.0 };
                let r = if i + 1 < n { 2.0 * y[i + 1] } else { 0.0 };
                dy[i] = l - 3.0 * y[i] + r + 0.5 * y[i] * y[i];
            }
        }
    }

    #[test]
    fn banded_storage_round_trips_and_clamps() {
        let mut j = JacobianMatrix::banded(5, 1, 2);
        assert_eq!(j.bandwidths(), (1, 2));
        j.set(2, 1, 3.0);
        j.set(2, 4, -1.0);
        j.add(2, 4, 0.5);
        assert_eq!(j.get(2, 1), 3.0);
        assert_eq!(j.get(2, 4), -0.5);
        assert_eq!(j.get(2, 0), 0.0);
        assert!(!j.in_band(4, 2));
        assert_eq!(j.row_range(0), 0..=2);
        assert_eq!(j.row_range(4), 3..=4);
        let big = JacobianMatrix::banded(3, 10, 10);
        assert_eq!(big.bandwidths(), (2, 2));
        let mut x = [0.0; 5];
        j.mul_vec(&[1.0, 1.0, 1.0, 1.0, 1.0], &mut x);
        assert_eq!(x[2], 2.5);
    }

    #[test]
    fn grouped_differences_equal_column_differences() {
        let n = 9;
        let y: Vec<f64> = (0..n).map(|i| 0.3 + 0.1 * i as f64).collect();
        let mut sys = Tri(n);
        let mut f0 = vec![0.0; n];
        sys.rhs(0.0, &y, &mut f0);
        let mut w = FdWork::new(n);
        let mut dense = JacobianMatrix::dense(n);
        let mut band = JacobianMatrix::banded(n, 1, 1);
        assert_eq!(
            finite_difference(&mut sys, 0.0, &y, &f0, &mut dense, &mut w),
            n
        );
        assert_eq!(
            finite_difference(&mut sys, 0.0, &y, &f0, &mut band, &mut w),
            3
        );
        for i in 0..n {
            for j in 0..n {
                assert_eq!(
                    dense.get(i, j).to_bits(),
                    band.get(i, j).to_bits(),
                    "({i}, {j})"
                );
                let exact = if i == j {
                    -3.0 + y[i]
                } else if j + 1 == i {
                    1.0
                } else if j == i + 1 {
                    2.0
                } else {
                    0.0
                };
                assert!((dense.get(i, j) - exact).abs() < 1e-7, "({i}, {j})");
            }
        }
    }
}
