//! Why a question cannot be asked as it stands. Each variant carries what
//! went wrong (the values, the names to suggest); front ends turn it into
//! their own errors (an exit code, a Python exception) with the same text.

use crate::front::Front;
use platoon_model::error::{did_you_mean, ScenarioError};
use platoon_model::property::PropertyError;

/// A question a front end refuses before any engine runs.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ReportError {
    /// An option that must be a positive, finite number.
    #[error("{} {value}: expected a number > 0", .front.option(.option))]
    NotPositive {
        front: Front,
        option: &'static str,
        value: f64,
    },
    /// A bracket width bisection in f64 cannot reach over the search range.
    #[error("{} {eps:e}: f64 arithmetic cannot separate values that close over the search range [0, {max}] (the search would not end); the smallest accepted is {smallest:.2e}", .front.option("eps"))]
    EpsTooSmall {
        front: Front,
        eps: f64,
        max: f64,
        /// The floor rounded up to three digits, so that the value printed is accepted.
        smallest: f64,
        /// Whether the front end can narrow the range (an option `max`).
        narrow: bool,
    },
    /// The attack named is not in the scenario.
    #[error("{} {name}: the scenario has no such attack", .front.option("attack"))]
    NoSuchAttack {
        front: Front,
        name: String,
        /// Every attack of the scenario (the proper ones and the links').
        names: Vec<String>,
    },
    /// A threshold without an attack named, in a scenario without one.
    #[error("{scenario}: the scenario has no [[attack]]")]
    NoAttack { scenario: String },
    /// A threshold without an attack named, in a scenario with several.
    #[error("the scenario has {count} attacks; say which with {}", .front.give("attack"))]
    WhichAttack {
        front: Front,
        count: usize,
        names: Vec<String>,
    },
    /// A bundled scenario the paper's study needs is not compiled in.
    #[error("bundled scenario {0} is missing")]
    MissingBundled(String),
    /// A bundled scenario that does not load.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A property that does not resolve against the model.
    #[error(transparent)]
    Property(PropertyError),
    /// A property whose window reaches past the horizon (it would be cut silently).
    #[error("{0}")]
    CutWindow(PropertyError),
}

impl ReportError {
    /// The hint a front end prints under the message, if any.
    pub fn help(&self) -> Option<String> {
        match self {
            ReportError::EpsTooSmall {
                front,
                smallest,
                narrow,
                ..
            } => {
                let narrow = match narrow {
                    true => format!(", or narrow the range with {}", front.give("max")),
                    false => String::new(),
                };
                Some(format!(
                    "give {} {smallest:.2e} or more{narrow}",
                    front.option("eps")
                ))
            }
            ReportError::NoSuchAttack { name, names, .. } => Some(
                did_you_mean(name, names.iter().map(String::as_str))
                    .map(|c| format!("did you mean `{c}`?"))
                    .unwrap_or_else(|| format!("the attacks are: {}", names.join(", "))),
            ),
            ReportError::NoAttack { .. } => Some(
                "add an [[attack]] table, or name a [[link]] (the threshold of its latency)"
                    .to_string(),
            ),
            ReportError::WhichAttack { names, .. } => {
                Some(format!("the attacks are: {}", names.join(", ")))
            }
            ReportError::Scenario(e) => e.help.clone(),
            ReportError::Property(e) | ReportError::CutWindow(e) => e.help.clone(),
            ReportError::NotPositive { .. } | ReportError::MissingBundled(_) => None,
        }
    }
}
