//! # scenario
//!
//! The pipeline layer of bendprop, between the models (`cosserat-full`, `bend-rom`, `fit`)
//! and their users (the `bendprop` command line, the Python bindings, a researcher's own
//! crate):
//!
//! - [`Scenario`]: every parameter of a run as one plain serde struct with its TOML form
//!   ([`Scenario::to_toml`], [`Scenario::from_toml`], [`Scenario::load`]) and the built-in
//!   scenarios of the paper ([`Scenario::builtin`], written once in [`builtin`]);
//! - [`Scenario::rom_config`], [`Scenario::full_config`]: the model configurations;
//! - [`run()`], [`run_rom`], [`run_full`]: one model on a scenario, into a model-agnostic
//!   [`ModelRun`] (rows of states.csv, snapshots, the stop reason, statistics);
//! - [`project::project_full_run`]: the (mu, eps) projection of a full run (eq. fit-kappa);
//! - [`compare()`]: both models and their differences;
//! - [`snapshot::ansatz_snapshot`]: shape and curvature of a reduced state of any ansatz;
//! - [`write`]: the CSV/JSON files of interface.md and whole run folders, atomically;
//! - `figures` (cargo feature `figures`): the SVG figures.
//!
//! ```no_run
//! use scenario::{compare, RunOptions, Scenario};
//! let mut sc = Scenario::builtin("bend-propagation")?;
//! sc.damping = scenario::schema::DampingSpec::preset(scenario::schema::DampingPreset::ElasticaOctopus);
//! let c = compare(&sc, &RunOptions::default())?;
//! println!("mu RMS {:.2} mm", 1e3 * c.diff.mu_rms);
//! # Ok::<(), scenario::ScenarioError>(())
//! ```

#[cfg(feature = "figures")]
pub mod animate;
pub mod builtin;
pub mod compare;
pub mod csv;
pub mod dlc;
pub mod error;
#[cfg(feature = "figures")]
pub mod figures;
pub mod fit_io;
pub mod project;
pub mod run;
pub mod schema;
pub mod snapshot;
pub mod sweep;
pub mod toml_io;
pub mod work_precision;
pub mod write;

pub use builtin::BUILTIN_NAMES;
pub use compare::{compare, Comparison, Diff};
pub use error::ScenarioError;
pub use run::{run, run_full, run_rom, Model, ModelRun, RunOptions, Sample, Snapshot};
pub use schema::Scenario;
