//! Numbers as documents and reports show them to people.

/// A number for people: 6 decimals at most, scientific when huge.
pub fn num(x: f64) -> String {
    if x.is_finite() && x.abs() >= 1e6 {
        format!("{x:.3e}")
    } else if x.is_finite() {
        format!("{x:.6}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        x.to_string()
    }
}
