//! How a front end spells an option in a message: the same refusal reads
//! `--eps 1e-15: ...` on the command line and `eps 1e-15: ...` in Python,
//! and the option to give is `--attack` there and `attack=` here.

/// The front end a question comes from (it only changes how options are named).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Front {
    /// The `platoon` binary: options are flags (`--eps`).
    Cli,
    /// The Python package: options are keyword arguments (`eps=`).
    Python,
}

impl Front {
    /// The option as the value it holds is named: `--eps` / `eps`.
    pub fn option(self, name: &str) -> String {
        match self {
            Front::Cli => format!("--{name}"),
            Front::Python => name.to_string(),
        }
    }

    /// The option as the user is told to give it: `--attack` / `attack=`.
    pub fn give(self, name: &str) -> String {
        match self {
            Front::Cli => format!("--{name}"),
            Front::Python => format!("{name}="),
        }
    }
}
