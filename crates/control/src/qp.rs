//! Dense convex quadratic programs, the subproblems of [`crate::deliver`]'s SQP method:
//!
//! ```text
//! min_x  1/2 x^T P x + q^T x
//! s.t.   G x <= h          (general rows, multipliers lambda >= 0)
//!        lo <= x <= hi     (bounds, lo_j <= hi_j; infinite entries are no bound)
//! ```
//!
//! solved by the interior-point method of the `clarabel` crate (Goulart and Chen, 2024) with
//! every row of G and every finite bound one component of a nonnegative cone. The sizes this
//! crate meets are small and dense (tens of variables, hundreds of rows), so the matrices are
//! passed as dense `nalgebra` matrices and copied into clarabel's compressed columns here.
//!
//! The multipliers satisfy the QP's stationarity P x + q + G^T lambda + nu_hi - nu_lo = 0
//! (to clarabel's tolerances, about 1e-8 relative), which the tests check.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};

/// The solution of a [`solve`] call.
#[derive(Debug, Clone)]
pub struct QpSolution {
    /// The minimiser x.
    pub x: DVector<f64>,
    /// Multipliers lambda >= 0 of the rows of G.
    pub lambda: DVector<f64>,
    /// Multipliers of the bounds, nu_hi - nu_lo per variable (positive where the upper bound
    /// holds x back, negative at the lower bound, zero for free variables).
    pub bound_multiplier: DVector<f64>,
}

/// Why [`solve`] found no minimiser.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum QpFailure {
    /// The constraints have no common point (clarabel's certificate of primal infeasibility).
    Infeasible,
    /// Anything else (bad sizes or values, dual infeasibility, iteration limit, numerical
    /// trouble); the text says which.
    Other(String),
}

/// Solves the QP of the module docs. `p` must be symmetric positive semidefinite (only its
/// upper triangle is read), `g` has `q.len()` columns and `h.len()` rows, `lo` and `hi` have
/// `q.len()` entries. Errors: [`QpFailure`]. Never panics on bad sizes or values.
pub fn solve(
    p: &DMatrix<f64>,
    q: &DVector<f64>,
    g: &DMatrix<f64>,
    h: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
) -> Result<QpSolution, QpFailure> {
    let n = q.len();
    let m = h.len();
    if p.nrows() != n
        || p.ncols() != n
        || g.ncols() != n
        || g.nrows() != m
        || lo.len() != n
        || hi.len() != n
    {
        return Err(QpFailure::Other("inconsistent sizes".into()));
    }
    let finite = p.iter().chain(q.iter()).chain(g.iter()).chain(h.iter());
    if !finite.copied().all(f64::is_finite) || lo.iter().chain(hi).any(|v| v.is_nan()) {
        return Err(QpFailure::Other("a non-finite entry".into()));
    }
    if lo.iter().zip(hi).any(|(a, b)| a > b) {
        return Err(QpFailure::Infeasible);
    }
    // Rows of the cone constraint A x + s = b, s >= 0: G, then x_j <= hi_j, then -x_j <= -lo_j.
    let up: Vec<usize> = (0..n).filter(|&j| hi[j].is_finite()).collect();
    let dn: Vec<usize> = (0..n).filter(|&j| lo[j].is_finite()).collect();
    let rows = m + up.len() + dn.len();
    let mut b = Vec::with_capacity(rows);
    b.extend(h.iter());
    b.extend(up.iter().map(|&j| hi[j]));
    b.extend(dn.iter().map(|&j| -lo[j]));
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..m {
            if g[(i, j)] != 0.0 {
                rowval.push(i);
                nzval.push(g[(i, j)]);
            }
        }
        if let Ok(k) = up.binary_search(&j) {
            rowval.push(m + k);
            nzval.push(1.0);
        }
        if let Ok(k) = dn.binary_search(&j) {
            rowval.push(m + up.len() + k);
            nzval.push(-1.0);
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(rows, n, colptr, rowval, nzval);
    let (mut pc, mut pr, mut pv) = (vec![0usize], Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..=j {
            let v = 0.5 * (p[(i, j)] + p[(j, i)]);
            if v != 0.0 {
                pr.push(i);
                pv.push(v);
            }
        }
        pc.push(pr.len());
    }
    let pm = CscMatrix::new(n, n, pc, pr, pv);
    let cones: [SupportedConeT<f64>; 1] = [NonnegativeConeT(rows)];
    let settings = DefaultSettings::<f64> {
        verbose: false,
        ..DefaultSettings::default()
    };
    let qv: Vec<f64> = q.iter().copied().collect();
    let mut solver = DefaultSolver::new(&pm, &qv, &a, &b, &cones, settings)
        .map_err(|e| QpFailure::Other(format!("{e:?}")))?;
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return Err(QpFailure::Infeasible)
        }
        s => return Err(QpFailure::Other(format!("{s:?}"))),
    }
    let z = &sol.z;
    let mut nu = DVector::zeros(n);
    for (k, &j) in up.iter().enumerate() {
        nu[j] += z[m + k];
    }
    for (k, &j) in dn.iter().enumerate() {
        nu[j] -= z[m + up.len() + k];
    }
    Ok(QpSolution {
        x: DVector::from_column_slice(&sol.x),
        lambda: DVector::from_column_slice(&z[..m]),
        bound_multiplier: nu,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn residual(
        p: &DMatrix<f64>,
        q: &DVector<f64>,
        g: &DMatrix<f64>,
        s: &QpSolution,
    ) -> DVector<f64> {
        p * &s.x + q + g.transpose() * &s.lambda + &s.bound_multiplier
    }

    #[test]
    fn unconstrained_minimum_is_the_newton_point() {
        let p = DMatrix::from_row_slice(2, 2, &[4.0, 1.0, 1.0, 3.0]);
        let q = DVector::from_column_slice(&[1.0, 2.0]);
        let g = DMatrix::zeros(0, 2);
        let h = DVector::zeros(0);
        let inf = f64::INFINITY;
        let s = solve(&p, &q, &g, &h, &[-inf; 2], &[inf; 2]).unwrap();
        let x = p.clone().lu().solve(&(-&q)).unwrap();
        assert!((&s.x - &x).norm() < 1e-8, "{} vs {}", s.x, x);
        assert!(s.bound_multiplier.norm() == 0.0);
    }

    #[test]
    fn active_row_and_bound_have_the_kkt_multipliers() {
        // min 1/2 (x0^2 + x1^2) - 2 x0 - 2 x1 s.t. x0 + x1 <= 1, x1 <= 0.25:
        // unconstrained (2, 2); on x0 + x1 = 1 with x1 at its bound 0.25: x = (0.75, 0.25),
        // stationarity x0 - 2 + lambda = 0 -> lambda = 1.25; x1 - 2 + lambda + nu = 0 -> nu = 0.5.
        let p = DMatrix::identity(2, 2);
        let q = DVector::from_column_slice(&[-2.0, -2.0]);
        let g = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        let h = DVector::from_column_slice(&[1.0]);
        let s = solve(&p, &q, &g, &h, &[-10.0, -10.0], &[10.0, 0.25]).unwrap();
        assert!(
            (s.x[0] - 0.75).abs() < 1e-7 && (s.x[1] - 0.25).abs() < 1e-7,
            "{}",
            s.x
        );
        assert!((s.lambda[0] - 1.25).abs() < 1e-6, "{}", s.lambda);
        assert!((s.bound_multiplier[1] - 0.5).abs() < 1e-6);
        assert!(s.bound_multiplier[0].abs() < 1e-6);
        assert!(residual(&p, &q, &g, &s).norm() < 1e-7);
    }

    #[test]
    fn lower_bounds_give_negative_bound_multipliers() {
        // min 1/2 x^2 + 3 x s.t. x >= -1: x = -1, x + 3 - nu_lo = 0 -> nu_lo = 2.
        let p = DMatrix::identity(1, 1);
        let q = DVector::from_column_slice(&[3.0]);
        let g = DMatrix::zeros(0, 1);
        let h = DVector::zeros(0);
        let s = solve(&p, &q, &g, &h, &[-1.0], &[f64::INFINITY]).unwrap();
        assert!((s.x[0] + 1.0).abs() < 1e-7);
        assert!((s.bound_multiplier[0] + 2.0).abs() < 1e-6);
    }

    #[test]
    fn linear_program_with_a_semidefinite_p() {
        // P = 0: min -x0 - x1 s.t. x0 + 2 x1 <= 4, 3 x0 + x1 <= 6, x >= 0: vertex (1.6, 1.2).
        let p = DMatrix::zeros(2, 2);
        let q = DVector::from_column_slice(&[-1.0, -1.0]);
        let g = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 3.0, 1.0]);
        let h = DVector::from_column_slice(&[4.0, 6.0]);
        let inf = f64::INFINITY;
        let s = solve(&p, &q, &g, &h, &[0.0, 0.0], &[inf, inf]).unwrap();
        assert!(
            (s.x[0] - 1.6).abs() < 1e-6 && (s.x[1] - 1.2).abs() < 1e-6,
            "{}",
            s.x
        );
        assert!(residual(&p, &q, &g, &s).norm() < 1e-6);
        assert!(s.lambda.iter().all(|&l| l > 0.0));
    }

    #[test]
    fn infeasible_and_malformed_problems_are_errors() {
        let p = DMatrix::identity(1, 1);
        let q = DVector::from_column_slice(&[0.0]);
        // x <= -1 and x >= 0.
        let g = DMatrix::from_row_slice(1, 1, &[1.0]);
        let h = DVector::from_column_slice(&[-1.0]);
        let inf = f64::INFINITY;
        assert_eq!(
            solve(&p, &q, &g, &h, &[0.0], &[inf]).unwrap_err(),
            QpFailure::Infeasible
        );
        assert_eq!(
            solve(&p, &q, &g, &h, &[1.0], &[0.0]).unwrap_err(),
            QpFailure::Infeasible
        );
        let bad = DVector::from_column_slice(&[f64::NAN]);
        assert!(matches!(
            solve(&p, &bad, &g, &h, &[0.0], &[inf]),
            Err(QpFailure::Other(_))
        ));
        assert!(matches!(
            solve(&p, &q, &g, &h, &[0.0, 0.0], &[inf]),
            Err(QpFailure::Other(_))
        ));
        // Every size checked on its own, and a NaN bound.
        let other = |r: Result<QpSolution, QpFailure>| matches!(r, Err(QpFailure::Other(_)));
        let p2 = DMatrix::identity(2, 2);
        let p21 = DMatrix::zeros(2, 1);
        let g12 = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        let g21 = DMatrix::from_row_slice(2, 1, &[1.0, 1.0]);
        assert!(other(solve(&p2, &q, &g, &h, &[0.0], &[inf])));
        assert!(other(solve(&p21, &q, &g, &h, &[0.0], &[inf])));
        assert!(other(solve(&p, &q, &g12, &h, &[0.0], &[inf])));
        assert!(other(solve(&p, &q, &g21, &h, &[0.0], &[inf])));
        assert!(other(solve(&p, &q, &g, &h, &[0.0], &[inf, inf])));
        assert!(other(solve(&p, &q, &g, &h, &[f64::NAN], &[inf])));
        assert!(other(solve(&p, &q, &g, &h, &[0.0], &[f64::NAN])));
    }

    #[test]
    fn a_variable_fixed_by_equal_bounds_is_solved() {
        // min 1/2 (x0^2 + x1^2) - x0 with x1 in [0.5, 0.5]: x = (1, 0.5), nu_1 = -0.5.
        let p = DMatrix::identity(2, 2);
        let q = DVector::from_column_slice(&[-1.0, 0.0]);
        let g = DMatrix::zeros(0, 2);
        let h = DVector::zeros(0);
        let s = solve(&p, &q, &g, &h, &[-5.0, 0.5], &[5.0, 0.5]).unwrap();
        assert!(
            (s.x[0] - 1.0).abs() < 1e-6 && (s.x[1] - 0.5).abs() < 1e-6,
            "{}",
            s.x
        );
        assert!(
            (s.bound_multiplier[1] + 0.5).abs() < 1e-5,
            "{}",
            s.bound_multiplier
        );
    }
}
