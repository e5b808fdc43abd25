//! What a threshold question is about and how finely it may be answered:
//! the attack searched, the checks of `eps` and `max`, the decimals a
//! bracket needs. Every front end asks through these, so a refusal reads the
//! same everywhere (up to the option's spelling, [`Front`]).

use crate::error::ReportError;
use crate::front::Front;
use platoon_model::Model;

/// Refuses an option that is not a positive, finite number.
pub fn check_positive(front: Front, option: &'static str, value: f64) -> Result<(), ReportError> {
    if value > 0.0 && value.is_finite() {
        return Ok(());
    }
    Err(ReportError::NotPositive {
        front,
        option,
        value,
    })
}

/// The attack a threshold searches: the one named, else the scenario's only one.
pub fn attack_index(front: Front, m: &Model, name: Option<&str>) -> Result<usize, ReportError> {
    let names = || m.attacks.iter().map(|a| a.name.clone()).collect();
    let proper = m.attacks_proper();
    match name {
        Some(n) => m.attack_index(n).ok_or_else(|| ReportError::NoSuchAttack {
            front,
            name: n.to_string(),
            names: names(),
        }),
        None if proper.len() == 1 => Ok(proper[0]),
        None if proper.is_empty() => Err(ReportError::NoAttack {
            scenario: m.source.clone(),
        }),
        None => Err(ReportError::WhichAttack {
            front,
            count: proper.len(),
            names: names(),
        }),
    }
}

/// The smallest bracket width f64 bisection can reach over `[0, max]`: 64 ulps
/// of `max` (below it, midpoints stop moving and the search would not end).
pub fn min_eps(max: f64) -> f64 {
    64.0 * f64::EPSILON * max
}

/// `x` rounded up to three significant digits (so that the printed smallest
/// accepted value is accepted).
fn round_up(x: f64) -> f64 {
    let d = 10f64.powf(x.log10().floor() - 2.0);
    (x / d).ceil() * d
}

/// Refuses an eps the arithmetic cannot separate over the search range `[0, max]`;
/// `narrow` says whether the front end can narrow the range (its option `max`).
pub fn check_eps(front: Front, eps: f64, max: f64, narrow: bool) -> Result<(), ReportError> {
    let min = min_eps(max);
    if eps >= min {
        return Ok(());
    }
    Err(ReportError::EpsTooSmall {
        front,
        eps,
        max,
        smallest: round_up(min),
        narrow,
    })
}

/// Decimals that show a bracket of width `eps` (at least 4, the paper's).
pub fn decimals(eps: f64) -> usize {
    let d = (-eps.log10()).ceil() + 1.0;
    if d.is_finite() {
        (d.max(4.0) as usize).min(17)
    } else {
        4
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_eps_floor_is_64_ulps_of_the_range_and_its_printed_value_is_accepted() {
        assert_eq!(min_eps(10.0), 64.0 * f64::EPSILON * 10.0);
        for max in [1.0, 10.0, 50.0, 100.0, 1e6] {
            let shown: f64 = format!("{:.2e}", round_up(min_eps(max))).parse().unwrap();
            assert!(
                check_eps(Front::Cli, shown, max, false).is_ok(),
                "{max}: {shown}"
            );
            assert!(check_eps(Front::Cli, min_eps(max) / 2.0, max, false).is_err());
        }
        let e = check_eps(Front::Cli, 1e-15, 10.0, true).unwrap_err();
        assert!(e.to_string().starts_with("--eps 1e-15: "), "{e}");
        assert!(e.to_string().contains("1.43e-13"), "{e}");
        let help = e.help().unwrap_or_default();
        assert_eq!(
            help,
            "give --eps 1.43e-13 or more, or narrow the range with --max"
        );
        let e = check_eps(Front::Python, 1e-15, 10.0, true).unwrap_err();
        assert_eq!(
            e.help().unwrap_or_default(),
            "give eps 1.43e-13 or more, or narrow the range with max="
        );
    }

    fn bundled(name: &str) -> Model {
        let (_, text) = crate::specs::bundled(name).expect("bundled");
        platoon_model::load(&format!("bundled:{name}"), text, &[]).expect("loads")
    }

    #[test]
    fn each_front_end_names_the_attack_option_its_own_way() {
        let m = bundled("paper/speed-plus-permanent");
        assert_eq!(attack_index(Front::Cli, &m, None).ok(), Some(0));
        let e = attack_index(Front::Cli, &m, Some("attack2")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--attack attack2: the scenario has no such attack"
        );
        assert_eq!(e.help().as_deref(), Some("did you mean `attack1`?"));
        let e = attack_index(Front::Python, &m, Some("attack2")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "attack attack2: the scenario has no such attack"
        );
        let e = attack_index(Front::Python, &bundled("paper/nominal"), None).unwrap_err();
        assert!(
            e.to_string().ends_with(": the scenario has no [[attack]]"),
            "{e}"
        );
    }

    #[test]
    fn brackets_get_the_decimals_their_width_needs() {
        assert_eq!(decimals(1e-3), 4);
        assert_eq!(decimals(1e-9), 10);
        assert_eq!(decimals(0.5), 4);
        assert_eq!(decimals(1e-30), 17);
    }
}
