//! Sampled curvature profiles with quadrature weights.

use crate::error::FitError;
use rod_core::quadrature::trapezoid_weights;

/// A sampled curvature profile (s_i \[m\], kappa_i [1/m]) with quadrature weights w_i \[m\], so that
/// sum_i w_i f(s_i) approximates int f ds over the sampled arm (the paper's eq. fit-kappa in
/// discrete form).
///
/// Built by [`Samples::new`] (trapezoid weights from the s column, for uniform or Voronoi
/// grids) or [`Samples::with_weights`] (weights of the grid the samples came from, e.g. Gauss
/// nodes of a composite rule). Both validate the input.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    s: Vec<f64>,
    kappa: Vec<f64>,
    weights: Vec<f64>,
}

impl Samples {
    /// Samples with trapezoid weights (rod_core::quadrature::trapezoid_weights) computed from
    /// `s`. Refuses mismatched lengths, fewer than 2 samples, non-finite values, and `s` that
    /// does not increase strictly (unsorted or repeated).
    pub fn new(s: Vec<f64>, kappa: Vec<f64>) -> Result<Self, FitError> {
        check_columns(&s, &kappa)?;
        let weights = trapezoid_weights(&s);
        Ok(Self { s, kappa, weights })
    }

    /// Samples with given quadrature weights \[m\] (finite, >= 0, not all zero).
    pub fn with_weights(s: Vec<f64>, kappa: Vec<f64>, weights: Vec<f64>) -> Result<Self, FitError> {
        check_columns(&s, &kappa)?;
        if weights.len() != s.len() {
            return Err(FitError::LengthMismatch {
                a: "s",
                len_a: s.len(),
                b: "weights",
                len_b: weights.len(),
            });
        }
        for (i, &w) in weights.iter().enumerate() {
            if !w.is_finite() || w < 0.0 {
                return Err(FitError::BadWeight { index: i, value: w });
            }
        }
        if weights.iter().all(|&w| w == 0.0) {
            return Err(FitError::BadWeight {
                index: 0,
                value: 0.0,
            });
        }
        Ok(Self { s, kappa, weights })
    }

    /// Arc lengths \[m\], strictly increasing.
    pub fn s(&self) -> &[f64] {
        &self.s
    }

    /// Curvatures [1/m].
    pub fn kappa(&self) -> &[f64] {
        &self.kappa
    }

    /// Quadrature weights \[m\].
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.s.len()
    }

    /// Never true for validated samples (at least 2).
    pub fn is_empty(&self) -> bool {
        self.s.is_empty()
    }

    /// The sampled span s_last - s_first \[m\] (> 0).
    pub fn span(&self) -> f64 {
        self.s[self.s.len() - 1] - self.s[0]
    }

    /// sum_i w_i \[m\]: the length the quadrature integrates over.
    pub fn total_weight(&self) -> f64 {
        self.weights.iter().sum()
    }

    /// Replaces the curvature column (same length, finite), keeping s and the weights: for a
    /// time series on a fixed grid.
    pub fn set_kappa(&mut self, kappa: &[f64]) -> Result<(), FitError> {
        if kappa.len() != self.s.len() {
            return Err(FitError::LengthMismatch {
                a: "s",
                len_a: self.s.len(),
                b: "kappa",
                len_b: kappa.len(),
            });
        }
        for (i, &k) in kappa.iter().enumerate() {
            if !k.is_finite() {
                return Err(FitError::NotFinite {
                    field: "kappa",
                    index: i,
                    value: k,
                });
            }
        }
        self.kappa.copy_from_slice(kappa);
        Ok(())
    }
}

fn check_columns(s: &[f64], kappa: &[f64]) -> Result<(), FitError> {
    if s.len() != kappa.len() {
        return Err(FitError::LengthMismatch {
            a: "s",
            len_a: s.len(),
            b: "kappa",
            len_b: kappa.len(),
        });
    }
    if s.len() < 2 {
        return Err(FitError::TooFewPoints {
            what: "samples",
            got: s.len(),
            need: 2,
        });
    }
    for (field, col) in [("s", s), ("kappa", kappa)] {
        for (i, &v) in col.iter().enumerate() {
            if !v.is_finite() {
                return Err(FitError::NotFinite {
                    field,
                    index: i,
                    value: v,
                });
            }
        }
    }
    for i in 1..s.len() {
        if s[i] <= s[i - 1] {
            return Err(FitError::NotIncreasing {
                index: i,
                value: s[i],
                previous: s[i - 1],
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A zero weight is a valid weight (only all-zero is refused); the accessors report the
    /// validated columns (cargo-mutants survivors: `w < 0` -> `<=`, `is_empty -> true`,
    /// `span -> 1.0`).
    #[test]
    fn zero_weights_are_allowed_and_the_span_is_last_minus_first() {
        let s = Samples::with_weights(
            vec![0.05, 0.1, 0.25],
            vec![1.0, 2.0, 3.0],
            vec![0.0, 0.1, 0.05],
        )
        .unwrap();
        assert!(!s.is_empty());
        assert_eq!(s.len(), 3);
        assert!((s.span() - 0.2).abs() < 1e-15, "{}", s.span());
        assert!((s.total_weight() - 0.15).abs() < 1e-15);
        let e =
            Samples::with_weights(vec![0.0, 0.1], vec![1.0, 2.0], vec![0.0, -1e-300]).unwrap_err();
        assert!(matches!(e, FitError::BadWeight { index: 1, .. }), "{e:?}");
    }

    /// A repeated or decreasing s is refused naming the entry, its value and the one before it
    /// (cargo-mutants survivor: `previous: s[i - 1]` -> `s[i / 1]`).
    #[test]
    #[allow(clippy::float_cmp)]
    fn a_non_increasing_s_names_the_entry_and_its_predecessor() {
        let e = Samples::new(vec![0.0, 0.1, 0.3, 0.2], vec![1.0; 4]).unwrap_err();
        match e {
            FitError::NotIncreasing {
                index,
                value,
                previous,
            } => {
                assert_eq!(index, 3);
                assert!(value == 0.2 && previous == 0.3, "{value} {previous}");
            }
            other => panic!("{other:?}"),
        }
        let e = Samples::new(vec![0.0, 0.1, 0.1], vec![1.0; 3]).unwrap_err();
        assert!(
            matches!(e, FitError::NotIncreasing { index: 2, .. }),
            "{e:?}"
        );
    }
}
