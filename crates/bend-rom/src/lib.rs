//! bend-rom (in progress).
