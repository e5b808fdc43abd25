//! Helpers shared by the numeric tests of the workspace (dev-dependency only).
//!
//! `compare`: every numeric conformance test compares through it, so a NaN or an
//! infinity in a compared column fails the test instead of slipping through
//! `e > worst` or `f64::max` (both ignore NaN).
//! `exact`: f64 values as exact rationals, for oracles of the rounding bounds.

pub mod compare;
pub mod exact;
