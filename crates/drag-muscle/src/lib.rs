//! drag-muscle (in progress).
