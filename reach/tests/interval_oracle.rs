//! Every interval operation against exact dyadic arithmetic: the result must
//! contain the exact result and the simulator's f64 result for every operand
//! value (extremes of these monotone or bilinear operations are at corners, so
//! corners and a few interior points are checked), and be no wider than the
//! outward rounding of the exact range (a few ulps of the operands' size).

mod oracle;

use inari::Interval;
use oracle::{apply, exact, factor, value, Op, Rng, SCALES};
use platoon_model::Domain;
use platoon_reach::Iv;
use platoon_testkit::dyadic::Dy;

/// Points of an interval: both ends, the midpoint, a random point.
fn points(r: &mut Rng, x: &Iv) -> Vec<f64> {
    let (lo, hi) = (x.inf(), x.sup());
    vec![lo, hi, lo + (hi - lo) / 2.0, lo + (hi - lo) * r.unit()]
        .into_iter()
        .filter(|p| p.is_finite() && lo <= *p && *p <= hi)
        .collect()
}

/// The magnitude the rounding of `op` is relative to.
fn size(op: Op, x: &Iv, y: &Iv) -> f64 {
    let m = |v: &Iv| v.inf().abs().max(v.sup().abs());
    match op {
        Op::Add | Op::Sub => m(x) + m(y),
        Op::AddConst(k) => m(x) + k.abs(),
        Op::Scale(k) => k.abs() * m(x),
        Op::Axpy(a) => m(x) + a.abs() * m(y),
        Op::Lin2(a, b) => a.abs() * m(x) + b.abs() * m(y),
        Op::Mul => m(x) * m(y),
        // Half a float32 ulp, and outward rounding of the rounded ends.
        Op::RoundF32 => m(x) * 2f64.powi(-23),
        Op::Clamp(..) => m(x),
    }
}

/// Checks `op` on the boxes x, y: contains every exact and f64 result at the
/// sampled points, and is within a few roundings of the exact range at the corners.
fn check(op: Op, x: &Iv, y: &Iv, r: &mut Rng) {
    let res = apply(op, x, y);
    let (lo, hi) = (Dy::of(res.inf()), Dy::of(res.sup()));
    let (mut xl, mut xh): (Option<Dy>, Option<Dy>) = (None, None);
    for a in points(r, x) {
        for b in points(r, y) {
            let v = exact(op, &Dy::of(a), &Dy::of(b));
            assert!(
                lo <= v && v <= hi,
                "{op:?}({a}, {b}) = {} not in {res:?}",
                v.approx()
            );
            let s: f64 = apply(op, &a, &b);
            let sv = Dy::of(s);
            assert!(lo <= sv && sv <= hi, "{op:?}: f64 {s} not in {res:?}");
            xl = Some(xl.map_or(v.clone(), |m| m.min(v.clone())));
            xh = Some(xh.map_or(v.clone(), |m| m.max(v.clone())));
        }
    }
    let (Some(xl), Some(xh)) = (xl, xh) else {
        return;
    };
    let room = Dy::of(4.0 * f64::EPSILON * size(op, x, y) + 4.0 * f64::MIN_POSITIVE);
    assert!(
        &xl - &lo <= room,
        "{op:?}: {res:?} wider than needed below ({})",
        xl.approx()
    );
    assert!(
        &hi - &xh <= room,
        "{op:?}: {res:?} wider than needed above ({})",
        xh.approx()
    );
}

/// An adversarial box at binary scale `k` (a point box one time in four).
fn operand(r: &mut Rng, k: i32) -> Iv {
    let a = value(r, k);
    if r.below(4) == 0 {
        return Iv::new(a, a);
    }
    let d = r.below(40) as i32;
    let b = a + value(r, k - d).abs();
    Iv::new(a.min(b), a.max(b))
}

fn run(seed: u64, make: impl Fn(&mut Rng, &Iv) -> Op) {
    let mut r = Rng::new(seed);
    for _ in 0..1500 {
        let k = r.pick(&SCALES).clamp(-1060, 500);
        let x = operand(&mut r, k);
        let y = operand(&mut r, k);
        let op = make(&mut r, &x);
        check(op, &x, &y, &mut r);
    }
}

#[test]
fn linear_operations() {
    run(31, |_, _| Op::Add);
    run(32, |_, _| Op::Sub);
    run(33, |r, x| Op::AddConst(factor(r) * x.sup()));
    run(34, |r, _| Op::Scale(factor(r)));
    run(35, |r, _| Op::Axpy(factor(r)));
    run(36, |r, _| Op::Lin2(factor(r), factor(r)));
}

#[test]
fn mul() {
    run(37, |_, _| Op::Mul);
}

#[test]
fn round_f32_and_clamp() {
    let mut r = Rng::new(38);
    for _ in 0..1500 {
        let k = r.pick(&[0, 0, 5, -20, -126, -140, 100]);
        let x = operand(&mut r, k);
        check(Op::RoundF32, &x, &x, &mut r);
    }
    run(39, |r, x| {
        let t = x.inf() + (x.sup() - x.inf()) * r.unit();
        match r.below(3) {
            0 => Op::Clamp(x.inf() - 1.0, t),
            1 => Op::Clamp(t, f64::INFINITY),
            _ => Op::Clamp(f64::NEG_INFINITY, t),
        }
    });
}

/// The empty interval stays empty through rounding and clamping (no spurious values).
#[test]
fn empty_stays_empty() {
    let e = Iv(Interval::EMPTY);
    assert!(e.round_f32().0.is_empty());
    assert!(e.clamp(-1.0, 1.0).0.is_empty());
    // Reversed or NaN ends give the whole line, never a narrower box.
    assert_eq!(Iv::new(2.0, 1.0).0, Interval::ENTIRE);
    assert_eq!(Iv::new(f64::NAN, 1.0).0, Interval::ENTIRE);
    // Outside the float32 range a value rounds to infinity: the box says so.
    let big = Iv::new(1e39, 2e39).round_f32();
    assert_eq!(big.sup(), f64::INFINITY);
}
