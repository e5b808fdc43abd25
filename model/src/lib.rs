//! The platoon model (../shared/docs/model.md): units, connections, scenarios,
//! the CACC control law, attack automata, properties, and one step function
//! written over a numeric [`Domain`] so that simulation and reachability run
//! the very same model code.

pub mod attack;
pub mod choice;
pub mod control;
pub mod detector;
pub mod domain;
pub mod error;
pub mod linear;
pub mod model;
pub mod property;
pub mod radar;
pub mod rigorous;
pub mod scenario;
pub mod step;
pub mod vehicle;

pub use attack::{AttackKind, AttackSemantics, Schedule, Timing};
pub use choice::{ChoiceError, JamBounds};
pub use domain::Domain;
pub use error::{Origin, ScenarioError};
pub use model::*;
pub use scenario::load;
pub use step::{Drive, Instance};
