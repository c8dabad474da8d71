//! # rod-core
//!
//! The shared base of the bendprop workspace (the equation -> code map is `docs/model.md` in the
//! repository):
//!
//! - [`params`]: plain, validated parameter structs in SI units, with the paper's Table I as
//!   [`params::PaperParams::paper`];
//! - [`geometry`]: the tapered arm, r(s) = r_tip s/L0 + r_base (1 - s/L0), A = pi r^2,
//!   I = A^2 / (4 pi), the rigidities EA, GA, EI, the shear modulus G = (4/3) E / (2 (1 + nu))
//!   and the elastic energy density W^e = 1/2 (EA (nu1 - 1)^2 + GA nu2^2 + EI kappa^2);
//! - [`frame`], [`kinematics`]: the planar material frame Q(theta) = [a b], material-frame
//!   velocity components, curvature -> angle -> centreline (paper eq. pos-orien) and the inverse
//!   map from a discrete centreline to strains (nu1, nu2, kappa);
//! - [`ansatz`]: the [`ansatz::CurvatureAnsatz`] trait for an N-parameter curvature family and
//!   the paper's Lorentzian phi(s; mu, eps) = k eps / (1 + (eps (s - mu))^2);
//! - [`fastmath`]: a branch-free atan for vectorised node loops;
//! - [`quadrature`]: composite Gauss-Legendre rules and cumulative integrals on [0, L0];
//! - [`integrate`]: the traits that separate models from integrators, the steppers (position
//!   Verlet, PEFRL, RK4, the adaptive pairs Dormand-Prince 5(4) and 8(5,3), Tsitouras 5(4),
//!   Bogacki-Shampine 3(2)), the stepping [`integrate::Solver`] with events and breakpoints,
//!   the split-system driver and the work-precision harness;
//! - [`run`]: the run vocabulary both models share: stop reasons, run statistics, the
//!   cancellation token and the observer shape.

pub mod ansatz;
pub mod error;
pub mod fastmath;
pub mod frame;
pub mod geometry;
pub mod integrate;
pub mod kinematics;
pub mod params;
pub mod quadrature;
pub mod run;

pub use error::RodError;
