//! Control-parameter maps (in progress).
