//! NaN-safe comparison of numeric series.
//!
//! `a > b` and `f64::max` are false/ignoring for NaN, so a worst-error fold over
//! a column that is NaN reports 0 and passes. These helpers assert that every
//! compared value is finite and test a tolerance as `!(e <= tol)`, which is true
//! for a NaN error.

/// The largest absolute difference found, and where (row index).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Worst {
    pub diff: f64,
    pub row: usize,
}

/// Panics unless every value of `xs` is finite (names the first offender).
pub fn assert_finite(what: &str, xs: &[f64]) {
    if let Some((r, x)) = xs.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        panic!("{what}: row {r} is {x}, not a finite number");
    }
}

/// Largest |a - b| over two equally long, all-finite series.
///
/// Panics on a length mismatch or a non-finite value on either side; an error
/// that is not `<=` the running worst (a NaN) can therefore never be skipped.
// `!(e <= worst)` on purpose: unlike `e > worst` it is true for a NaN error.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn max_abs_diff(what: &str, a: &[f64], b: &[f64]) -> Worst {
    assert_eq!(a.len(), b.len(), "{what}: {} vs {} rows", a.len(), b.len());
    assert_finite(&format!("{what} (left)"), a);
    assert_finite(&format!("{what} (right)"), b);
    let mut worst = Worst { diff: 0.0, row: 0 };
    for (row, (x, y)) in a.iter().zip(b).enumerate() {
        let e = (x - y).abs();
        if !(e <= worst.diff) {
            worst = Worst { diff: e, row };
        }
    }
    worst
}

/// Whether `e` is within `tol`: false for a NaN `e` (unlike `!(e > tol)`).
pub fn within(e: f64, tol: f64) -> bool {
    e <= tol
}

/// Panics unless |a - b| <= tol for every row, both sides finite.
pub fn assert_close(what: &str, a: &[f64], b: &[f64], tol: f64) {
    let w = max_abs_diff(what, a, b);
    assert!(
        within(w.diff, tol),
        "{what}: differs by {:e} > {tol:e} at row {} ({} vs {})",
        w.diff,
        w.row,
        a[w.row],
        b[w.row]
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_worst_row() {
        let w = max_abs_diff("x", &[1.0, 2.0, 3.0], &[1.0, 2.5, 2.0]);
        assert_eq!(w, Worst { diff: 1.0, row: 2 });
        assert_close("x", &[1.0, 2.0], &[1.0, 2.0 + 1e-12], 1e-11);
    }

    #[test]
    #[should_panic(expected = "row 1 is NaN")]
    fn a_nan_column_fails() {
        let nan = [0.0, f64::NAN, 0.0];
        max_abs_diff("nan column", &nan, &[0.0, 0.0, 0.0]);
    }

    #[test]
    #[should_panic(expected = "row 0 is NaN")]
    fn an_all_nan_column_fails_even_against_itself() {
        let nan = [f64::NAN; 4];
        max_abs_diff("all NaN", &nan, &nan);
    }

    #[test]
    #[should_panic(expected = "not a finite number")]
    fn an_infinite_value_fails() {
        assert_close("inf", &[f64::INFINITY], &[f64::INFINITY], 1.0);
    }

    #[test]
    #[should_panic(expected = "differs by")]
    fn a_difference_over_the_tolerance_fails() {
        assert_close("x", &[1.0], &[1.1], 1e-3);
    }

    #[test]
    fn within_rejects_nan() {
        assert!(within(0.0, 0.0));
        assert!(!within(f64::NAN, 1.0));
        assert!(!within(1.0, f64::NAN));
    }
}
