//! The rest of `model::attack`'s public surface: the names printed in reports
//! and scenario files, and `Schedule`'s accessors at their edges.

use platoon_model::attack::{AttackKind, AttackSemantics, Schedule, Timing};

/// The names reports print are the names scenario files use (serde's kebab-case).
#[test]
fn names_are_the_scenario_spellings() {
    for k in [
        AttackKind::Permanent,
        AttackKind::Periodic,
        AttackKind::Window,
        AttackKind::None,
    ] {
        let v = toml::Value::try_from(k).unwrap();
        assert_eq!(v.as_str(), Some(k.name()), "{k:?}");
    }
    for s in [AttackSemantics::PaperListing, AttackSemantics::AuthorsFmu] {
        let v = toml::Value::try_from(s).unwrap();
        assert_eq!(v.as_str(), Some(s.name()), "{s:?}");
    }
    assert_eq!(AttackKind::Periodic.name(), "periodic");
    assert_eq!(AttackSemantics::AuthorsFmu.name(), "authors-fmu");
}

fn permanent_from_0(steps: usize) -> Schedule {
    let t = Timing {
        kind: AttackKind::Permanent,
        semantics: AttackSemantics::PaperListing,
        attack_time: 0.0,
        period: 1.0,
        end: 0.0,
        h: 0.1,
    };
    Schedule::build(t, steps)
}

/// Steps past the end are inactive (and never index past the bits: 64 steps
/// exactly fill one word, so step 64 is the first of a word that does not exist).
#[test]
fn steps_past_the_end_are_inactive() {
    let s = permanent_from_0(63);
    assert_eq!(s.len(), 64);
    assert!(s.active(63));
    assert!(!s.active(64));
    assert!(!s.active(1000));
    assert_eq!(s.active_steps(), 64);
}

/// A built schedule has steps 0..=steps, so it is never empty; one read back
/// from a file with no steps is.
#[test]
fn emptiness() {
    let s = permanent_from_0(0);
    assert_eq!(s.len(), 1);
    assert!(!s.is_empty());
    let empty: Schedule = toml::from_str("bits = []\nlen = 0").unwrap();
    assert!(empty.is_empty());
    assert_eq!(empty.first_active(), None);
}
