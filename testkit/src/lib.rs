//! Helpers shared by the numeric tests of the workspace (dev-dependency only).
//!
//! `compare`: every numeric conformance test compares through it, so a NaN or an
//! infinity in a compared column fails the test instead of slipping through
//! `e > worst` or `f64::max` (both ignore NaN).
//! `dyadic`: fast exact arithmetic on f64 values (sums, products), for the oracles
//! of the rounding bounds; `exact`: general rationals (quotients, e.g. t / h).

pub mod compare;
pub mod dyadic;
pub mod exact;
