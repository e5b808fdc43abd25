//! Models and assertions shared by the model/tests files (one copy each, so a
//! fixture or an error check cannot drift between files). Each test file uses
//! a subset.
#![allow(dead_code)]

use platoon_model::property::PropertyError;
use platoon_model::Model;

/// The paper's nominal 4-car platoon (no attack).
pub fn nominal() -> Model {
    let text = include_str!("../../../specs/paper/nominal.toml");
    platoon_model::load("nominal.toml", text, &[]).unwrap()
}

/// The paper's position +40 m permanent cell.
pub fn attacked() -> Model {
    let text = include_str!("../../../specs/paper/position-plus-permanent.toml");
    platoon_model::load("position-plus-permanent.toml", text, &[]).unwrap()
}

/// 3 followers, h = 0.1, T = 1 s: 11 steps.
pub fn short() -> Model {
    platoon_model::load(
        "short.toml",
        "h = 0.1\nT = 1\n[followers]\ncount = 3\n",
        &[],
    )
    .unwrap()
}

/// The error of formula `s` is at `column`, says `message` (a substring) and,
/// if given, `help` (a substring; None: no help at all).
pub fn check_error(s: &str, e: &PropertyError, column: usize, message: &str, help: Option<&str>) {
    assert_eq!(e.column, column, "{s:?}: {e}");
    assert!(e.message.contains(message), "{s:?}: {e}");
    match help {
        Some(h) => assert!(
            e.help.as_deref().is_some_and(|x| x.contains(h)),
            "{s:?}: {e}"
        ),
        None => assert_eq!(e.help, None, "{s:?}: {e}"),
    }
}
