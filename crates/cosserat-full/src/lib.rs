//! cosserat-full (in progress).
