//! The documents of `verify` and `worst` on a `kind = "linear"` scenario
//! (the ARCH-COMP platoon and other linear hybrid systems): the zonotope
//! reach's verdicts and the certified worst value of every atom.

pub mod verify;
pub mod worst;

use crate::numbers::num;
use platoon_model::linear::LinearSystem;
use std::fmt::Write as _;

/// The atom's expression over the states, as written (`e1`, `2*x - y`).
pub fn expression(sys: &LinearSystem, terms: &[(f64, usize)]) -> String {
    let mut s = String::new();
    for (k, &(c, i)) in terms.iter().enumerate() {
        let sign = if c < 0.0 {
            "-"
        } else if k > 0 {
            "+"
        } else {
            ""
        };
        let sep = if k > 0 { " " } else { "" };
        let coef = if c.abs() == 1.0 {
            String::new()
        } else {
            format!("{}*", num(c.abs()))
        };
        let _ = write!(
            s,
            "{sep}{sign}{}{coef}{}",
            if k > 0 { " " } else { "" },
            sys.states[i]
        );
    }
    s
}
