//! What every front end of platoon (the `platoon` binary, the Python
//! package) prints and resolves, so that each concept has one JSON shape and
//! one set of rules whichever front end asks: the bundled scenarios, the
//! documents of the commands, and the helpers that choose what a question
//! is about (the attack of a threshold, the paper's cells, the properties of
//! a run). Front ends add only their own spelling (flags, exit codes, replay
//! commands); no CLI parsing lives here.

pub mod error;
pub mod front;
pub mod paper;
pub mod properties;
pub mod question;
pub mod simulate;
pub mod specs;

pub use error::ReportError;
pub use front::Front;
pub mod cex;
pub mod linear;
pub mod numbers;
pub mod threshold;
pub mod verify;
pub mod worst;
