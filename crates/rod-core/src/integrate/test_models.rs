//! Test models with closed-form solutions (to be completed).
