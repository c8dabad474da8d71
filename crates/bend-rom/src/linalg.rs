//! Small dense N x N helpers for const-generic N (nalgebra's LU and determinant need typenum
//! dimensions, which a const-generic N does not provide).

use nalgebra::{SMatrix, SVector};

/// Determinant by Gaussian elimination with partial pivoting (no allocation).
pub fn determinant<const N: usize>(m: &SMatrix<f64, N, N>) -> f64 {
    let mut a = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            a[i][j] = m[(i, j)];
        }
    }
    let mut det = 1.0;
    for k in 0..N {
        let mut p = k;
        for i in k + 1..N {
            if a[i][k].abs() > a[p][k].abs() {
                p = i;
            }
        }
        if a[p][k] == 0.0 {
            return 0.0;
        }
        if p != k {
            a.swap(p, k);
            det = -det;
        }
        det *= a[k][k];
        for i in k + 1..N {
            let f = a[i][k] / a[k][k];
            for j in k..N {
                a[i][j] -= f * a[k][j];
            }
        }
    }
    det
}

/// Solves M x = b by Gaussian elimination with partial pivoting; None if a pivot vanishes.
pub fn solve_lu<const N: usize>(m: &SMatrix<f64, N, N>, b: &[f64; N]) -> Option<[f64; N]> {
    let mut a = [[0.0; N]; N];
    let mut x = *b;
    for i in 0..N {
        for j in 0..N {
            a[i][j] = m[(i, j)];
        }
    }
    for k in 0..N {
        let mut p = k;
        for i in k + 1..N {
            if a[i][k].abs() > a[p][k].abs() {
                p = i;
            }
        }
        if a[p][k] == 0.0 {
            return None;
        }
        a.swap(p, k);
        x.swap(p, k);
        for i in k + 1..N {
            let f = a[i][k] / a[k][k];
            for j in k..N {
                a[i][j] -= f * a[k][j];
            }
            x[i] -= f * x[k];
        }
    }
    for k in (0..N).rev() {
        let mut s = x[k];
        for j in k + 1..N {
            s -= a[k][j] * x[j];
        }
        x[k] = s / a[k][k];
    }
    Some(x)
}

/// Solves M x = b: Cholesky (M is SPD wherever det M is above the threshold), Gaussian
/// elimination as fallback; None if singular or the result is not finite.
#[inline]
pub fn solve<const N: usize>(m: &SMatrix<f64, N, N>, b: &[f64; N]) -> Option<[f64; N]> {
    let out = match m.cholesky() {
        Some(ch) => {
            let x = ch.solve(&SVector::<f64, N>::from_column_slice(b));
            let mut out = [0.0; N];
            for i in 0..N {
                out[i] = x[i];
            }
            out
        }
        None => solve_lu(m, b)?,
    };
    if out.iter().all(|v: &f64| v.is_finite()) {
        Some(out)
    } else {
        None
    }
}
