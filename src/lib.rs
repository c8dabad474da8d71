//! # bendprop
//!
//! Control-oriented modelling of bend propagation in an octopus arm: the facade of the
//! workspace, re-exporting its crates.
//!
//! | crate | what it holds |
//! |---|---|
//! | [`rod_core`] | parameters, geometry, kinematics, the ansatz trait, quadrature, integrators, the run vocabulary |
//! | [`drag_muscle`] | the pointwise laws: activation, rigidity, drag, damping |
//! | [`cosserat_full`] | the full-order Cosserat rod |
//! | [`bend_rom`] | the reduced-order model and the control map |
//! | [`fit`] | least-squares projection onto an ansatz, arm reconstruction from points |
//! | [`scenario`] | scenarios (TOML), running either model, projection, comparison, writers, figures |
//! | [`control`] | parametrised activations, exact ROM run gradients, trajectory tracking |
//!
//! As a dependency without the command line: `bendprop = { version = "0.1", default-features
//! = false }` builds the crates above without clap, plotters or ctrlc; the default features
//! `cli` and `figures` build the `bendprop` binary and the SVG figures.

pub use bend_rom;
pub use control;
pub use cosserat_full;
pub use drag_muscle;
pub use fit;
pub use rod_core;
pub use scenario;
