//! Quadratic drag on the discrete rod (drag-muscle's `QuadraticDrag`, paper Section II-D).

use drag_muscle::QuadraticDrag;
use rod_core::params::{DragParams, RodParams};

/// Drag coefficients of each element with the node-average velocity map folded in.
///
/// The centreline velocity of element e is the node average v_e = (v_e + v_{e+1}) / 2, its
/// material components (v1, v2) = Q(theta_e)^T v_e; the element force
/// F_e = dl0 Q (-c1 |v1| v1, -c2 |v2| v2) (drag-muscle's law at r(s_e)) goes half to each of
/// its two nodes (the transpose of the averaging map, so that the drag power is
/// sum_e F_e . v_e = -3 sum_e D_e dl0 <= 0). With w = v_e + v_{e+1} = 2 v_e, the half force
/// is -(c dl0 / 8) |w_k| w_k per component: that factor [kg/m] is what is stored.
pub fn drag_half_coefficients(drag: &DragParams, rod: &RodParams, n: usize) -> [Vec<f64>; 2] {
    let law = QuadraticDrag {
        water_density: drag.water_density,
        c_tan: drag.c_tan,
        c_per: drag.c_per,
    };
    let dl0 = rod.length / n as f64;
    let mut c1 = Vec::with_capacity(n);
    let mut c2 = Vec::with_capacity(n);
    for e in 0..n {
        let c = law.coefficients(rod.radius((e as f64 + 0.5) * dl0));
        c1.push(c[0] * dl0 / 8.0);
        c2.push(c[1] * dl0 / 8.0);
    }
    [c1, c2]
}
