//! What every front end of platoon (the `platoon` binary, the Python
//! package) prints and resolves, so that each concept has one JSON shape and
//! one set of rules whichever front end asks: the bundled scenarios, the
//! documents of the commands, and the helpers that choose what a question
//! is about (the attack of a threshold, the paper's cells, the properties of
//! a run). Front ends add only their own spelling (flags, exit codes, replay
//! commands); no CLI parsing lives here.

// The bundled scenarios and the front ends' spelling of options.
pub mod front;
pub mod specs;

// What a question is about, and why one is refused.
pub mod error;
pub mod properties;
pub mod question;

// The documents, one module per command (`cex`: the counterexample in all of them).
pub mod cex;
pub mod linear;
pub mod paper;
pub mod simulate;
pub mod threshold;
pub mod verify;
pub mod worst;

pub mod numbers;

pub use error::ReportError;
pub use front::Front;
