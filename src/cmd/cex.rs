//! Counterexamples as the binary replays them: the `platoon simulate`
//! command of one (the document itself is `platoon_report::cex`).

use crate::cli::ScenarioArgs;
use platoon_model::property::Property;
use platoon_model::Model;
use platoon_reach::verify::Counterexample;
pub use platoon_report::cex::{atom_text, CexDoc, Played};

/// The counterexample's document, its replay the `platoon simulate` command.
pub fn cex_doc(model: &Model, p: &Property, c: &Counterexample, scenario: &ScenarioArgs) -> CexDoc {
    CexDoc::new(model, p, c, replay_command(scenario, c))
}

/// `platoon simulate` with the user's scenario and overrides, the point's values replacing theirs.
pub fn replay_command(a: &ScenarioArgs, c: &Counterexample) -> Option<String> {
    if !c.each_step.is_empty() {
        return None;
    }
    let mut words = vec!["platoon".to_string(), "simulate".into(), quote(&a.scenario)];
    for s in &a.set {
        let key = s.split_once('=').map_or(s.as_str(), |(k, _)| k.trim());
        if !c.point.iter().any(|(n, _)| n == key) {
            words.push("--set".into());
            words.push(quote(s));
        }
    }
    for (n, v) in &c.point {
        words.push("--set".into());
        words.push(quote(&format!("{n}={v}")));
    }
    Some(words.join(" "))
}

/// Single-quoted for a POSIX shell when needed.
fn quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}
