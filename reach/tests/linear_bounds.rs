//! `LinearEnclosure::bounds` (the threshold search's per-sub-box bounds, plain f64)
//! against exact dyadic arithmetic: for symbols in [e0, e1] ∩ [-1, 1] the value
//! c + Σ g_j ε_j ± rest ranges exactly over [c + P e0 + N e1 - rest,
//! c + P e1 + N e0 + rest] (P, N the sums of the positive and negative g_j). The
//! f64 bounds must contain that range, and be no wider than their slack.

mod oracle;

use oracle::{value, Rng, SCALES};
use platoon_reach::engine::LinearEnclosure as Linear;
use platoon_testkit::dyadic::Dy;

/// The exact range of `l` for symbols in [e0, e1] (already within [-1, 1]).
fn exact(l: &Linear, e0: f64, e1: f64) -> (Dy, Dy) {
    let d = Dy::of;
    let (c, p, n, r) = (d(l.c), d(l.gpos), d(l.gneg), d(l.rest));
    let lo = &(&(&c + &(&p * &d(e0))) + &(&n * &d(e1))) - &r;
    let hi = &(&(&c + &(&p * &d(e1))) + &(&n * &d(e0))) + &r;
    (lo, hi)
}

/// Contains the exact range, and exceeds it by at most twice the documented slack.
fn check(l: &Linear, e0: f64, e1: f64) {
    let (lo, hi) = l.bounds(e0, e1);
    let (a, b) = (e0.max(-1.0), e1.min(1.0));
    let (xl, xh) = exact(l, a, b);
    assert!(
        Dy::of(lo) <= xl,
        "{l:?} on [{e0}, {e1}]: lo {lo} above the exact {}",
        xl.approx()
    );
    assert!(
        Dy::of(hi) >= xh,
        "{l:?} on [{e0}, {e1}]: hi {hi} below the exact {}",
        xh.approx()
    );
    let size = l.c.abs() + (l.gpos - l.gneg) * a.abs().max(b.abs()) + l.rest;
    let room = Dy::of(8.0 * f64::EPSILON * size + 2.0 * f64::MIN_POSITIVE);
    assert!(
        &xl - &Dy::of(lo) <= room,
        "{l:?} on [{e0}, {e1}]: lo {lo} too low"
    );
    assert!(
        &Dy::of(hi) - &xh <= room,
        "{l:?} on [{e0}, {e1}]: hi {hi} too high"
    );
}

fn linear(c: f64, gpos: f64, gneg: f64, rest: f64) -> Linear {
    Linear {
        c,
        gpos,
        gneg,
        rest,
    }
}

/// One rounding of c + P e0 swallows P e0 (below half an ulp of c): without the
/// slack the lower bound would be c itself, above the exact c - 3e-17.
#[test]
fn rounding_of_the_centre_is_covered() {
    check(&linear(1.0, 3e-17, 0.0, 0.0), -1.0, 1.0);
    check(&linear(1.0, 0.0, -3e-17, 0.0), -1.0, 1.0);
    check(&linear(-1.0, 3e-17, -3e-17, 0.0), -1.0, 1.0);
    check(&linear(1e16, 0.3, -0.3, 0.1), -0.7, 0.9);
}

/// Underflow: the smallest subnormal times 0.6 rounds up to itself (2.96e-324 ->
/// 4.94e-324) and the relative slack of a subnormal size is 0: only the absolute
/// term keeps the lower bound below the exact value.
#[test]
fn underflow_is_covered() {
    let tiny = f64::from_bits(1);
    check(&linear(0.0, tiny, 0.0, 0.0), 0.6, 1.0);
    check(&linear(0.0, 0.0, -tiny, 0.0), -1.0, -0.6);
}

/// Sub-boxes outside [-1, 1] are clipped to it (no wider than the exact range).
#[test]
fn symbols_are_clipped_to_their_range() {
    let l = linear(2.0, 1.5, -0.5, 0.25);
    check(&l, -3.0, 0.5);
    check(&l, -0.5, 7.0);
    let (lo, hi) = l.bounds(-5.0, 5.0);
    assert_eq!((lo, hi), l.bounds(-1.0, 1.0));
}

/// The rest counts in the size the slack is relative to: c + rest = 1 + 3e-17
/// rounds to 1, below the exact upper end, and c alone is far too small to cover it.
#[test]
fn the_rest_is_part_of_the_size() {
    check(&linear(3e-17, 0.0, 0.0, 1.0), -1.0, 1.0);
    check(&linear(-3e-17, 0.0, 0.0, 1.0), -1.0, 1.0);
}

/// A NaN anywhere makes the bounds the whole line (never a NaN bound).
#[test]
fn nan_gives_no_information() {
    // inf * 0 is NaN in the lower bound only; the upper one is +inf.
    let l = linear(0.0, f64::INFINITY, 0.0, 0.0);
    assert_eq!(l.bounds(0.0, 1.0), (f64::NEG_INFINITY, f64::INFINITY));
    let l = linear(0.0, 0.0, f64::NEG_INFINITY, 0.0);
    assert_eq!(l.bounds(0.0, 1.0), (f64::NEG_INFINITY, f64::INFINITY));
    let l = linear(f64::NAN, 1.0, 0.0, 0.0);
    assert_eq!(l.bounds(-1.0, 1.0), (f64::NEG_INFINITY, f64::INFINITY));
    let l = linear(0.0, 0.0, 0.0, f64::NAN);
    assert_eq!(l.bounds(-1.0, 1.0), (f64::NEG_INFINITY, f64::INFINITY));
}

/// Random adversarial forms and sub-boxes (binade edges, huge, tiny, cancellation).
#[test]
fn random_adversarial_forms() {
    let mut r = Rng::new(21);
    for _ in 0..5000 {
        let k = r.pick(&SCALES).clamp(-1000, 900);
        let c = value(&mut r, k);
        let (dp, dn) = (r.below(60) as i32, r.below(60) as i32);
        let gpos = value(&mut r, k - dp).abs();
        let gneg = -value(&mut r, k - dn).abs();
        let rest = if r.below(3) == 0 {
            0.0
        } else {
            value(&mut r, k - 40).abs()
        };
        let a = r.pick(&[-1.0, -0.5, 0.0, 0.3, 1.0 / 3.0, 0.6]);
        let b = a + (1.0 - a) * r.unit();
        check(&linear(c, gpos, gneg, rest), a, b);
    }
}
