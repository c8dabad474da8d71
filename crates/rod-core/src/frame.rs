//! The planar material frame: Q(theta) = [a b], a = (cos theta, sin theta),
//! b = (-sin theta, cos theta) (paper Section II-B).

/// A planar frame stored as the unit complex number (cos theta, sin theta).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// cos theta.
    pub c: f64,
    /// sin theta.
    pub s: f64,
}

impl Frame {
    /// The frame at angle `theta` [rad].
    #[inline]
    pub fn from_angle(theta: f64) -> Self {
        let (s, c) = theta.sin_cos();
        Self { c, s }
    }

    /// The angle theta in (-pi, pi] [rad].
    #[inline]
    pub fn angle(&self) -> f64 {
        self.s.atan2(self.c)
    }

    /// Director a = (cos theta, sin theta), normal to the cross section.
    #[inline]
    pub fn a(&self) -> [f64; 2] {
        [self.c, self.s]
    }

    /// Director b = (-sin theta, cos theta).
    #[inline]
    pub fn b(&self) -> [f64; 2] {
        [-self.s, self.c]
    }

    /// Material components of a lab vector: (v1, v2) = Q^T v, so that v = v1 a + v2 b.
    #[inline]
    pub fn to_material(&self, v: [f64; 2]) -> [f64; 2] {
        [
            self.c * v[0] + self.s * v[1],
            -self.s * v[0] + self.c * v[1],
        ]
    }

    /// Lab vector from material components: v = Q (v1, v2) = v1 a + v2 b.
    #[inline]
    pub fn to_lab(&self, m: [f64; 2]) -> [f64; 2] {
        [self.c * m[0] - self.s * m[1], self.s * m[0] + self.c * m[1]]
    }

    /// The frame rotated by the further angle `dtheta`.
    #[inline]
    pub fn rotated(&self, dtheta: f64) -> Self {
        let (s, c) = dtheta.sin_cos();
        Self {
            c: self.c * c - self.s * s,
            s: self.s * c + self.c * s,
        }
    }
}
