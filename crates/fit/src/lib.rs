//! fit (in progress).
