//! # bendprop
//!
//! Facade of the bendprop workspace: re-exports the crates.

pub use bend_rom;
pub use cosserat_full;
pub use drag_muscle;
pub use fit;
pub use rod_core;
