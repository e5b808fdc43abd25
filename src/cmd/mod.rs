//! One module per subcommand; shared loading, errors and output helpers here.

use crate::cli::{Cli, Command, ScenarioArgs};
use platoon_model::Model;

pub mod cex;
pub mod cosim;
pub mod fmu;
pub mod outputs;
pub mod paper;
pub mod simulate;
pub mod specs;
pub mod stability;
pub mod sweep;
pub mod threshold;
pub mod verify;
pub mod worst;
pub mod worst_linear;

pub const EXIT_OK: i32 = 0;
pub const EXIT_FAILURE: i32 = 1;
pub const EXIT_INPUT: i32 = 2;
pub const EXIT_UNKNOWN: i32 = 5;
pub const EXIT_VIOLATED: i32 = 10;

/// A failure with the exit code it maps to.
#[derive(Debug)]
pub struct CliError {
    pub code: i32,
    pub message: String,
    pub help: Option<String>,
}

impl CliError {
    pub fn input(message: impl Into<String>, help: impl Into<Option<String>>) -> Self {
        CliError {
            code: EXIT_INPUT,
            message: message.into(),
            help: help.into(),
        }
    }
    pub fn other(message: impl Into<String>) -> Self {
        CliError {
            code: EXIT_FAILURE,
            message: message.into(),
            help: None,
        }
    }
}

impl From<platoon_model::ScenarioError> for CliError {
    fn from(e: platoon_model::ScenarioError) -> Self {
        let mut help = e.help.clone();
        let mut e = e;
        e.help = None;
        let mut message = e.to_string();
        // A huge `--set` key is shown shortened, not echoed in full.
        if let platoon_model::Origin::Set { key } = &e.origin {
            let parts = std::iter::once(key.as_str()).chain(key.split('.'));
            for long in parts.filter(|p| p.chars().count() > MAX_ECHO) {
                let short = shorten(long);
                message = message.replace(long, &short);
                help = help.map(|h| h.replace(long, &short));
            }
        }
        CliError::input(message, help)
    }
}

/// Longest user text echoed in full in a message.
const MAX_ECHO: usize = 60;

/// `aaaa…(100000 characters)`: the start of a long text and its length.
pub fn shorten(s: &str) -> String {
    let n = s.chars().count();
    if n <= MAX_ECHO {
        return s.to_string();
    }
    let head: String = s.chars().take(40).collect();
    format!("{head}…({n} characters)")
}

impl From<platoon_sim::SimError> for CliError {
    fn from(e: platoon_sim::SimError) -> Self {
        let code = match e {
            platoon_sim::SimError::Diverged { .. } => EXIT_FAILURE,
            _ => EXIT_INPUT,
        };
        CliError {
            code,
            help: e.help(),
            message: e.to_string(),
        }
    }
}

impl From<platoon_reach::ReachError> for CliError {
    /// A question the engine cannot take is an input error; a defect of the
    /// engine (a sampled run outside its own enclosure) is another failure.
    fn from(e: platoon_reach::ReachError) -> Self {
        CliError {
            code: if e.is_input() {
                EXIT_INPUT
            } else {
                EXIT_FAILURE
            },
            help: e.help(),
            message: e.to_string(),
        }
    }
}

impl CliError {
    /// The same error, its message prefixed with what was being done.
    pub fn context(self, what: impl std::fmt::Display) -> Self {
        CliError {
            message: format!("{what}: {}", self.message),
            ..self
        }
    }
}

pub type CliResult = Result<i32, CliError>;

/// Prints to stdout; a closed pipe (`| head`, `| true`) ends the output
/// quietly (the command still exits with its verdict) instead of panicking.
pub fn print_stdout(text: &str) -> Result<(), CliError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(CliError::other(format!("cannot write to stdout: {e}")))
        }
        _ => Ok(()),
    }
}

/// One line for [`outln!`]: a closed stdout is quiet, another failure is said on stderr.
pub fn print_line(line: &str) {
    if let Err(e) = print_stdout(&format!("{line}\n")) {
        eprintln!("error: {}", e.message);
    }
}

/// `println!` for commands: quiet when stdout is closed, never a panic.
/// (`use crate::outln as println;` makes a module's `println!` this one.)
#[macro_export]
macro_rules! outln {
    () => {
        $crate::cmd::print_line("")
    };
    ($($t:tt)*) => {
        $crate::cmd::print_line(&format!($($t)*))
    };
}

pub fn run(cli: Cli) -> CliResult {
    match cli.command {
        Command::Simulate(a) => simulate::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Verify(a) => verify::run(a),
        Command::Threshold(a) => threshold::run(a),
        Command::Paper(a) => paper::run(a),
        Command::Fmu(a) => fmu::run(a),
        Command::Cosim(a) => cosim::run(a),
        Command::Specs(a) => specs::run(a),
        Command::Stability(a) => stability::run(a),
        Command::Worst(a) => worst::run(a),
    }
}

/// Refuses a property whose window reaches past the horizon (it would be cut silently).
pub fn refuse_cut_windows(p: &platoon_model::property::Property) -> Result<(), CliError> {
    Ok(platoon_report::properties::refuse_cut_windows(p)?)
}

impl From<platoon_report::ReportError> for CliError {
    /// The report's refusals are input errors, but for a bundled scenario
    /// missing from the binary (a defect of the build).
    fn from(e: platoon_report::ReportError) -> Self {
        use platoon_report::ReportError as R;
        match e {
            R::Scenario(e) => e.into(),
            // The error's own help is in its display.
            R::Property(e) => CliError::input(e.to_string(), None),
            R::CutWindow(mut e) => {
                let help = e.help.take();
                // A named property says its name itself ("in property `close`: ...").
                let message = match e.property {
                    Some(_) => e.to_string(),
                    None => format!("--property: {e}"),
                };
                CliError::input(message, help)
            }
            R::MissingBundled(_) => CliError::other(e.to_string()),
            e => CliError::input(e.to_string(), e.help()),
        }
    }
}

/// With `--stealthy`, the properties restricted to the stealthy runs and the
/// model their analysis runs on (a run in which some detector raises its
/// alarm satisfies them: a counterexample keeps every detector silent to
/// the horizon); without it, the properties as they are.
pub fn stealthy_if(
    on: bool,
    props: Vec<platoon_model::property::Property>,
    m: &platoon_model::Model,
    lib: &[platoon_model::PropertySource],
) -> Result<
    (
        Vec<platoon_model::property::Property>,
        Option<platoon_model::Model>,
    ),
    CliError,
> {
    if !on {
        return Ok((props, None));
    }
    match platoon_model::property::stealthy_question(&props, m, lib) {
        Some(r) => r
            .map(|(p, m)| (p, Some(m)))
            .map_err(|e| CliError::input(format!("--stealthy: {e}"), None)),
        None => Err(CliError::input(
            format!("--stealthy: scenario `{}` has no detector to stay below", m.name),
            Some("add a [[detector]] table (kind = \"sanity\", \"range\", \"rate\", \"kinematic\", \"radar-gap\" or \"radar-speed\"), or drop --stealthy".into()),
        )),
    }
}

/// Splits `--set KEY=VALUE` arguments.
pub fn parse_sets(sets: &[String]) -> Result<Vec<(String, String)>, CliError> {
    sets.iter()
        .map(|s| match s.split_once('=') {
            Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.to_string())),
            _ => Err(CliError::input(
                format!("--set {}: expected KEY=VALUE", shorten(s)),
                Some("e.g. --set attack1.value=14".to_string()),
            )),
        })
        .collect()
}

/// The scenario argument as an input file (None for a bundled scenario).
pub fn scenario_file(arg: &str) -> Option<&std::path::Path> {
    let path = std::path::Path::new(arg);
    path.is_file().then_some(path)
}

/// The text of a scenario argument: a file, or a bundled spec.
pub fn scenario_text(arg: &str) -> Result<(String, String), CliError> {
    let path = std::path::Path::new(arg);
    if path.is_dir() {
        return Err(CliError::input(
            format!("{arg}: is a directory, not a scenario file"),
            Some(format!(
                "give a TOML file in it (e.g. {}/scenario.toml), or a bundled scenario (`platoon specs` lists them)",
                arg.trim_end_matches('/')
            )),
        ));
    }
    if path.is_file() {
        return std::fs::read_to_string(path)
            .map(|t| (arg.to_string(), t))
            .map_err(|e| CliError::input(format!("{arg}: cannot read: {e}"), None));
    }
    if let Some((name, text)) = platoon_report::specs::bundled(arg) {
        return Ok((format!("bundled:{name}"), text.to_string()));
    }
    let names: Vec<&str> = platoon_report::specs::BUNDLED
        .iter()
        .map(|(n, _)| *n)
        .collect();
    let help = platoon_model::error::did_you_mean(arg, names.iter().copied())
        .map(|c| format!("did you mean the bundled scenario `{c}`?"))
        .unwrap_or_else(|| {
            "give a TOML file, or a bundled scenario (`platoon specs` lists them)".to_string()
        });
    Err(CliError::input(
        format!("{arg}: no such file or bundled scenario"),
        Some(help),
    ))
}

/// Loads a scenario argument with its `--set` overrides (plus extra ones).
pub fn load(args: &ScenarioArgs, extra: &[(String, String)]) -> Result<Model, CliError> {
    let (name, text) = scenario_text(&args.scenario)?;
    let mut sets = parse_sets(&args.set)?;
    sets.extend_from_slice(extra);
    Ok(platoon_model::load(&name, &text, &sets)?)
}
