//! Every affine-form operation against exact (dyadic) arithmetic.
//!
//! Soundness of an affine result `r` of an operation on forms `x`, `y` (shared
//! symbols ε, independent errors δ): for every ε ∈ [-1, 1]^n and every |δx| <=
//! x.e, |δy| <= y.e, both the exact result and the simulator's f64 result on
//! f64 points of the operands lie in `r(ε) ± r.e`, with `r(ε) = r.c + Σ r.g_j ε_j`
//! computed exactly. Operands are adversarial (binade edges, float32 ties,
//! huge, tiny and subnormal magnitudes, cancellation), so a weakened rounding
//! bound (say 2u instead of 4u per operation) is caught, not only a wrong formula.

mod oracle;

use oracle::{apply, assignments, exact, factor, value, Op, Rng, SCALES};
use platoon_model::Domain;
use platoon_reach::Affine;
use platoon_testkit::dyadic::Dy;
use std::sync::Arc;

/// The form `c + Σ g_j ε_j ± e` (with its coefficient sum as the engine computes it).
fn form(c: f64, g: &[f64], e: f64) -> Affine {
    Affine {
        c,
        g: Arc::from(g),
        s: Affine::sum_abs(g),
        e,
    }
}

/// `a.c + Σ a.g_j ε_j` in exact arithmetic (symbols past `eps` are 0).
fn centre_at(a: &Affine, eps: &[f64]) -> Dy {
    let mut v = Dy::of(a.c);
    for (g, e) in a.g.iter().zip(eps) {
        v = &v + &(&Dy::of(*g) * &Dy::of(*e));
    }
    v
}

/// Whether the exact value `v` is within `e` of the exact centre `at`.
fn within(at: &Dy, e: f64, v: &Dy) -> bool {
    e == f64::INFINITY || (v - at).abs() <= Dy::of(e)
}

/// The exact value `centre + σ e`.
fn shifted(centre: &Dy, e: f64, sigma: i32) -> Dy {
    centre + &Dy::of(e * f64::from(sigma))
}

/// An f64 value of a form at ε (centre `at`, error `e`) near `at + σ e`, if one exists.
fn point(at: &Dy, e: f64, sigma: i32) -> Option<f64> {
    let p = shifted(at, e, sigma).approx();
    [p, p.next_down(), p.next_up(), at.approx()]
        .into_iter()
        .find(|p| p.is_finite() && within(at, e, &Dy::of(*p)))
}

/// Checks `op` on (x, y) at every assignment and error corner; returns the number
/// of simulator points checked (those where both operands have an f64 point).
fn check(op: Op, x: &Affine, y: &Affine, r: &mut Rng) -> usize {
    // Shared coefficients (a clone) take the copying path, a fresh form the in-place one.
    let shared = check_result(op, x, y, apply(op, x, y), r);
    let unique = check_result(op, x, y, apply_owned(op, fresh(x), y), r);
    shared + unique
}

/// `op` with `x` moved in (its coefficients unshared), for the operations that take self.
fn apply_owned(op: Op, x: Affine, y: &Affine) -> Affine {
    match op {
        Op::AddConst(k) => x.add_const(k),
        Op::Scale(k) => x.scale(k),
        Op::Axpy(a) => x.axpy(a, y),
        Op::RoundF32 => x.round_f32(),
        Op::Clamp(lo, hi) => x.clamp(lo, hi),
        _ => apply(op, &x, y),
    }
}

/// A copy of `a` whose coefficients nothing else shares (so updates happen in place).
fn fresh(a: &Affine) -> Affine {
    Affine {
        g: Arc::from(&a.g[..]),
        ..a.clone()
    }
}

/// `check` for one computed result `res` of `op` on (x, y).
fn check_result(op: Op, x: &Affine, y: &Affine, res: Affine, r: &mut Rng) -> usize {
    assert_tight(op, x, y, &res);
    assert_clamp_tight(op, x, &res);
    assert_bounds_enclose(&res);
    if res.e == f64::INFINITY {
        return 0; // the form claims nothing
    }
    assert!(
        res.c.is_finite() && res.g.iter().all(|g| g.is_finite()) && res.e.is_finite(),
        "{op:?}: a bounded form with a non-finite part\n x {x:?}\n y {y:?}\n = {res:?}"
    );
    let n = x.g.len().max(y.g.len());
    let mut sims = 0;
    for eps in assignments(r, n) {
        let (xc, yc, rc) = (
            centre_at(x, &eps),
            centre_at(y, &eps),
            centre_at(&res, &eps),
        );
        for sx in -1..=1 {
            for sy in -1..=1 {
                let (xv, yv) = (shifted(&xc, x.e, sx), shifted(&yc, y.e, sy));
                let v = exact(op, &xv, &yv);
                assert!(
                    within(&rc, res.e, &v),
                    "{op:?} exact at {eps:?} ({sx},{sy})\n x {x:?}\n y {y:?}\n = {res:?}\n v {}",
                    v.approx()
                );
                let (Some(xp), Some(yp)) = (point(&xc, x.e, sx), point(&yc, y.e, sy)) else {
                    continue;
                };
                let s: f64 = apply(op, &xp, &yp);
                if s.is_finite() {
                    assert!(
                        within(&rc, res.e, &Dy::of(s)),
                        "{op:?} sim {xp} {yp} -> {s} at {eps:?}\n x {x:?}\n y {y:?}\n = {res:?}"
                    );
                    sims += 1;
                } else {
                    panic!(
                        "{op:?}: the simulator overflows ({xp} {yp}), the form is bounded: {res:?}"
                    );
                }
            }
        }
    }
    sims
}

/// u (1 + 2^-28): the module docs' unit of charge (4 of them per rounded product
/// and sum, 2 when a factor is ±1 and the product is exact).
const U: f64 = (1.0 + 1.0 / (1u64 << 28) as f64) / (1u64 << 53) as f64;

fn mag(a: &Affine) -> f64 {
    a.c.abs() + a.s + a.e
}

/// The charge for an operand scaled by `f`: 2u when exact (|f| = 1), else 4u.
fn charge(f: f64, m: f64) -> f64 {
    let f = f.abs();
    (if f == 1.0 { 2.0 } else { 4.0 }) * U * f * m
}

/// The error radius the module docs promise for `op` (propagated errors plus the
/// charges), or None where the docs give no closed form (clamp's chords).
fn documented(op: Op, x: &Affine, y: &Affine) -> Option<f64> {
    let (mx, my) = (mag(x), mag(y));
    let konst = |a: &Affine| a.g.is_empty() && a.e == 0.0;
    Some(match op {
        Op::Add | Op::Sub => x.e + y.e + charge(1.0, mx) + charge(1.0, my),
        Op::AddConst(k) => x.e + 2.0 * U * (mx + k.abs()),
        Op::Scale(k) => k.abs() * x.e + 2.0 * U * k.abs() * mx,
        Op::Axpy(a) => x.e + a.abs() * y.e + charge(1.0, mx) + charge(a, my),
        Op::Lin2(a, b) => a.abs() * x.e + b.abs() * y.e + charge(a, mx) + charge(b, my),
        Op::Mul if konst(x) => x.c.abs() * y.e + 2.0 * U * x.c.abs() * my,
        Op::Mul if konst(y) => y.c.abs() * x.e + 2.0 * U * y.c.abs() * mx,
        Op::Mul => {
            let (cx, cy) = (x.c.abs(), y.c.abs());
            cx * y.e + cy * x.e + x.radius() * y.radius() + 4.0 * U * (cx * my + cy * mx + mx * my)
        }
        Op::RoundF32 => {
            let (lo, hi) = x.bounds();
            let m = lo.abs().max(hi.abs()) as f32;
            let binade = f64::from(f32::from_bits(m.to_bits() & 0x7f80_0000));
            x.e + binade * 2f64.powi(-24) + 2f64.powi(-148)
        }
        Op::Clamp(..) => return None,
    })
}

/// A one-sided clamp of a form straddling its bound is the secant chord: slope
/// λ = (f(zh) - f(zl)) / (zh - zl) over the form's bounds [zl, zh], coefficients
/// λ g_j, and an error radius of λ e plus half the spread of f(z) - λ z, which is
/// (hi - zl)(zh - hi) / (zh - zl) for min(z, hi) (and alike for max(z, lo)).
fn assert_clamp_tight(op: Op, x: &Affine, res: &Affine) {
    let (zl, zh) = x.bounds();
    let (b, upper) = match op {
        Op::Clamp(lo, hi) if lo == f64::NEG_INFINITY => (hi, true),
        Op::Clamp(lo, hi) if hi == f64::INFINITY => (lo, false),
        _ => return,
    };
    if !(zl < b && b < zh && zl.is_finite() && zh.is_finite()) {
        return;
    }
    let f = |z: f64| if upper { z.min(b) } else { z.max(b) };
    let lambda = (f(zh) - f(zl)) / (zh - zl);
    let spread = (b - zl) * ((zh - b) / (zh - zl)); // (no underflow of the product)
                                                    // Relative roundings, and the underflow allowance 2^-1000 per coefficient.
    let tol = 1e-12 * (x.mag() + b.abs()) + (x.g.len() as f64 + 8.0) * 8.0 * 2f64.powi(-1000);
    for (j, g) in x.g.iter().enumerate() {
        let want = lambda * g;
        assert!(
            (res.coefficient(j) - want).abs() <= 1e-12 * g.abs() + 1e-300,
            "{op:?}: slope of {x:?} -> {res:?}, λ = {lambda}"
        );
    }
    assert!(
        res.e <= lambda * x.e + spread / 2.0 + tol,
        "{op:?}: radius {} > {} for {x:?}",
        res.e,
        lambda * x.e + spread / 2.0
    );
}

/// The radius is no larger than documented: a few f64 roundings of the bound
/// itself, and the underflow allowance (a multiple of 2^-1000 per coefficient).
fn assert_tight(op: Op, x: &Affine, y: &Affine, res: &Affine) {
    let Some(doc) = documented(op, x, y) else {
        return;
    };
    let n = x.g.len().max(y.g.len()) as f64;
    let allowed = doc * (1.0 + 2f64.powi(-40)) + (n + 4.0) * 4.0 * 2f64.powi(-1000);
    assert!(
        res.e <= allowed,
        "{op:?}: radius {} > documented {doc}\n x {x:?}\n y {y:?}",
        res.e
    );
}

/// `bounds()` contains c ± (the exact Σ|g_j| + e), and is at most a few
/// roundings wider (the slack of `radius` covers an f64 sum `s` below the exact one).
fn assert_bounds_enclose(a: &Affine) {
    let (lo, hi) = a.bounds();
    // The Domain view of the same bounds (what the engine's atoms read).
    assert_eq!((Domain::inf(a), Domain::sup(a)), (lo, hi), "{a:?}");
    if !(a.c.is_finite() && a.e.is_finite() && a.g.iter().all(|g| g.is_finite())) {
        return; // unbounded forms: `unbounded_forms_have_unbounded_bounds`
    }
    let mut r = Dy::of(a.e);
    for g in a.g.iter() {
        r = &r + &Dy::of(g.abs());
    }
    let c = Dy::of(a.c);
    let (xl, xh) = (&c - &r, &c + &r);
    assert!(
        Dy::of(lo) <= xl && xh <= Dy::of(hi),
        "bounds {lo}, {hi} of {a:?}"
    );
    let n = a.g.len() as f64;
    // radius' slack (n + 2) 2u, up() (4u and 2^-1000, the underflow allowance), the
    // outward steps of `bounds`, and an f64 sum s up to (n - 1) u above the exact one.
    let u = f64::EPSILON / 2.0;
    let room =
        Dy::of(((n + 2.0) * f64::EPSILON + (n + 16.0) * u) * a.mag() + 4.0 * 2f64.powi(-1000));
    if lo.is_finite() && hi.is_finite() {
        assert!(
            &xl - &Dy::of(lo) <= room && &Dy::of(hi) - &xh <= room,
            "bounds {lo}, {hi} too wide for {a:?}"
        );
    }
}

/// An adversarial operand with `n` symbols at binary scale `k`.
fn operand(r: &mut Rng, n: usize, k: i32) -> Affine {
    let c = if r.below(6) == 0 { 0.0 } else { value(r, k) };
    let g: Vec<f64> = (0..n)
        .map(|_| {
            let d = r.below(3) as i32 * 26;
            value(r, k - d)
        })
        .collect();
    let e = match r.below(4) {
        0 => 0.0,
        1 => value(r, k - 50).abs(),
        2 => value(r, k - 20).abs(),
        _ => value(r, k - 1000).abs(),
    };
    form(c, &g, e)
}

/// A second operand: independent, or nearly cancelling the first (same symbols, negated).
/// Or independent with as many symbols, or with another number of them.
fn partner(r: &mut Rng, x: &Affine, n: usize, k: i32) -> Affine {
    if r.below(3) == 0 {
        let nudge = |v: f64| -v * (1.0 + (r_small(v)));
        let g: Vec<f64> = x.g.iter().map(|&v| nudge(v)).collect();
        form(nudge(x.c), &g, x.e)
    } else if r.below(2) == 0 {
        operand(r, n, k)
    } else {
        let other = r.pick(&[0, 1, 2, 5, 9]);
        operand(r, other, k)
    }
}

fn r_small(v: f64) -> f64 {
    if v.to_bits() % 3 == 0 {
        0.0
    } else {
        f64::EPSILON
    }
}

/// Runs `cases` random adversarial cases of the operation `make` builds.
fn run(seed: u64, cases: usize, make: impl Fn(&mut Rng, &Affine) -> Op) -> usize {
    let mut r = Rng::new(seed);
    let mut sims = 0;
    for _ in 0..cases {
        let n = r.pick(&[0, 1, 2, 3, 5, 9]);
        let k = r.pick(&SCALES);
        let x = operand(&mut r, n, k);
        let y = partner(&mut r, &x, n, k);
        let op = make(&mut r, &x);
        sims += check(op, &x, &y, &mut r);
    }
    sims
}

#[test]
fn add_and_sub() {
    assert!(run(1, 700, |_, _| Op::Add) > 2000);
    assert!(run(2, 700, |_, _| Op::Sub) > 2000);
}

#[test]
fn add_const_and_scale() {
    assert!(run(3, 700, |r, x| Op::AddConst(factor(r) * x.c)) > 2000);
    assert!(run(4, 700, |r, _| Op::Scale(factor(r))) > 2000);
}

#[test]
fn axpy_and_lin2() {
    assert!(run(5, 700, |r, _| Op::Axpy(factor(r))) > 2000);
    assert!(run(6, 700, |r, _| Op::Lin2(factor(r), factor(r))) > 2000);
}

#[test]
fn mul() {
    assert!(run(7, 700, |_, _| Op::Mul) > 1000);
}

#[test]
fn round_f32() {
    // Within the float32 range (beyond it the form is unbounded, checked by `check`).
    let mut r = Rng::new(8);
    let mut sims = 0;
    for _ in 0..700 {
        let n = r.pick(&[0, 1, 2, 3, 9]);
        // 128: some forms reach past the float32 range (then unbounded).
        let k = r.pick(&[0, 0, 5, -20, -126, -140, 100, 128]);
        let x = operand(&mut r, n, k);
        sims += check(Op::RoundF32, &x, &x, &mut r);
    }
    assert!(sims > 2000, "{sims}");
}

#[test]
fn clamp() {
    assert!(
        run(9, 700, |r, x| {
            let (lo, hi) = x.bounds();
            let t = |r: &mut Rng| {
                if lo.is_finite() && hi.is_finite() {
                    lo + (hi - lo) * r.unit()
                } else {
                    0.0
                }
            };
            let (a, b) = (t(r), t(r));
            match r.below(3) {
                0 => Op::Clamp(a.min(b), a.max(b)),
                1 => Op::Clamp(f64::NEG_INFINITY, a),
                _ => Op::Clamp(a, f64::INFINITY),
            }
        }) > 2000
    );
}

/// round_f32 adds half a float32 ulp to the error radius: `e + 2^-24` must be
/// rounded up. Here it is a tie that rounds down in f64 (e = 2^-24 + 2^-76), and
/// the exact value c + g + e sits 2^-77 above a float32 midpoint, so its float32
/// is 2^-23 + 2^-77 from the form's centre: outside a radius of fl(e + 2^-24) = 2^-23.
#[test]
fn round_f32_rounds_its_new_radius_up() {
    let two = |k: i32| 2f64.powi(k);
    let x = form(1.0 + two(-23), &[-two(-77)], two(-24) + two(-76));
    let mut r = Rng::new(10);
    check(Op::RoundF32, &x, &x, &mut r);
    let v = &centre_at(&x, &[1.0]) + &Dy::of(x.e);
    let rounded = platoon_testkit::dyadic::rn32(&v);
    assert_eq!(rounded, 1.0 + 2.0 * two(-23));
    let res = x.round_f32();
    assert!(res.e > two(-23), "{res:?}");
}

/// The pinned worst case of a search: the simulator's rounding and the form's own
/// (centre and coefficient) add up to 1.87 times 2u T, so a charge of 2u per
/// operand (half the bound of the module docs) leaves the f64 result outside.
#[test]
fn add_charges_both_roundings() {
    let x = form(-0.5, &[-1.0000000000000018], 0.0);
    let y = form(-0.21746354288107383, &[-15.406200272076283], 0.0);
    let mut r = Rng::new(11);
    assert!(check(Op::Add, &x, &y, &mut r) > 0);
}

/// 1 followed by 99 coefficients 2^-53 (in one lane of `sum_abs`) sums to 1 in
/// f64, 99u below the exact sum: `radius` must still cover the exact one.
fn deficient_sum() -> Affine {
    let m = 100;
    let mut g = vec![0.0; 8 * m];
    g[0] = 1.0;
    for k in 1..m {
        g[8 * k] = 2f64.powi(-53);
    }
    form(0.0, &g, 0.0)
}

#[test]
fn bounds_cover_an_f64_sum_below_the_exact_one() {
    let x = deficient_sum();
    assert_eq!(x.s, 1.0, "the f64 sum rounds every 2^-53 away");
    assert_bounds_enclose(&x);
}

/// mul bounded the product of the two noise parts by (x.s + x.e)(y.s + y.e), with
/// s the f64 sum of |g_j|, which may lie below the exact sum (here 1 + 99u summed
/// as 1: every 2^-53 added to 1 is a tie that rounds to even). The exact square at
/// ε = 1 was then (1 + 99u)^2 = 1 + 198u, far above the radius 1 + 12u; it now
/// takes the rigorous radii (`radius()`, with the summation slack).
#[test]
fn mul_bounds_the_exact_sum_of_coefficients() {
    let x = deficient_sum();
    let eps = vec![1.0; x.g.len()];
    let res = x.mul(&x);
    let xv = centre_at(&x, &eps);
    let v = &xv * &xv;
    assert!(
        within(&centre_at(&res, &eps), res.e, &v),
        "x^2 = {:e} + 1 not within ± {}",
        (&v - &Dy::of(1.0)).approx(),
        res.e
    );
}

/// A symbol's form covers exactly [lo, hi] (centre and radius rounded outward).
#[test]
fn symbols_cover_their_range() {
    for (id, lo, hi) in [
        (0, 1.0, 3.0),
        (3, -0.1, 0.7),
        (1, 1e300, 1.5e300),
        (2, 5e-324, 1e-323),
        (0, -14.0, 0.0),
    ] {
        let a = Affine::symbol(id, lo, hi);
        assert_eq!(a.g.len(), id + 1);
        assert!(a.g[..id].iter().all(|g| *g == 0.0));
        assert_eq!((a.s, a.e), (a.g[id], 0.0));
        for (eps, end) in [(-1.0, lo), (1.0, hi)] {
            let v = &Dy::of(a.c) + &(&Dy::of(a.g[id]) * &Dy::of(eps));
            let ok = if eps < 0.0 {
                v <= Dy::of(end)
            } else {
                v >= Dy::of(end)
            };
            assert!(ok, "symbol({id}, {lo}, {hi}) = {a:?} misses {end}");
        }
        let (bl, bh) = a.bounds();
        assert!(bl <= lo && hi <= bh && bh - bl <= (hi - lo) * (1.0 + 1e-12) + 1e-300);
    }
}

/// `sum_abs` (8 lanes, then the rest) is Σ|g_j| within n u of the exact sum, for every length.
#[test]
fn sum_abs_is_the_sum_of_magnitudes() {
    let mut r = Rng::new(12);
    for n in 0..40 {
        let g: Vec<f64> = (0..n).map(|_| value(&mut r, 0)).collect();
        let mut exact = Dy::zero();
        for x in &g {
            exact = &exact + &Dy::of(x.abs());
        }
        let s = Affine::sum_abs(&g);
        let err = (&Dy::of(s) - &exact).abs();
        let tol = Dy::of((n as f64 + 1.0) * f64::EPSILON * exact.approx());
        assert!(err <= tol, "n = {n}: {s} vs {}", exact.approx());
    }
}

/// An unbounded form's bounds are the whole line, even when c + r is NaN.
#[test]
fn unbounded_forms_have_unbounded_bounds() {
    let a = form(f64::INFINITY, &[], f64::INFINITY);
    assert_eq!(a.bounds(), (f64::NEG_INFINITY, f64::INFINITY));
    let a = form(f64::NEG_INFINITY, &[1.0], f64::INFINITY);
    assert_eq!(a.bounds(), (f64::NEG_INFINITY, f64::INFINITY));
}

/// `centre_radius(lo, hi)`: [lo, hi] within c ± r exactly, r at most an ulp over half
/// the width, 0 for a point, and (0, inf) for an unbounded range.
#[test]
fn centre_radius_encloses_tightly() {
    use platoon_reach::affine::centre_radius;
    let mut r = Rng::new(13);
    for _ in 0..3000 {
        let k = r.pick(&SCALES).clamp(-1070, 1000);
        let a = value(&mut r, k);
        let d = r.below(60) as i32;
        let b = a + value(&mut r, k - d).abs();
        let (lo, hi) = (a.min(b), a.max(b));
        let (c, rad) = centre_radius(lo, hi);
        let (cq, rq) = (Dy::of(c), Dy::of(rad));
        assert!(
            &cq - &rq <= Dy::of(lo) && Dy::of(hi) <= &cq + &rq,
            "[{lo}, {hi}] -> {c} ± {rad}"
        );
        let half = (&Dy::of(hi) - &Dy::of(lo)).approx() / 2.0;
        let room =
            half * 4.0 * f64::EPSILON + 4.0 * c.abs() * f64::EPSILON + 2.0 * f64::from_bits(1);
        assert!(rad <= half + room, "[{lo}, {hi}]: radius {rad} vs {half}");
    }
    assert_eq!(centre_radius(2.5, 2.5), (2.5, 0.0));
    assert_eq!(centre_radius(f64::NEG_INFINITY, 1.0), (0.0, f64::INFINITY));
    assert_eq!(centre_radius(0.0, f64::NAN), (0.0, f64::INFINITY));
}

/// A form whose lower bound overflows to -inf (but not its upper one) clamps to
/// an unbounded form with a number for a centre, never a NaN.
#[test]
fn clamps_of_half_unbounded_forms_are_unbounded() {
    let x = form(-1.7e308, &[1e308], 0.0);
    let (lo, hi) = x.bounds();
    assert!(lo == f64::NEG_INFINITY && hi.is_finite(), "{lo} {hi}");
    // Both bounds straddle -1e308: a chord over an infinite range is no chord.
    for res in [
        x.clone().clamp(f64::NEG_INFINITY, -1e308),
        x.clamp(-1e308, f64::INFINITY),
    ] {
        assert!(
            !res.c.is_nan() && res.g.iter().all(|g| !g.is_nan()),
            "{res:?}"
        );
        assert_eq!(res.bounds(), (f64::NEG_INFINITY, f64::INFINITY), "{res:?}");
    }
    let y = form(1.7e308, &[1e308], 0.0);
    for res in [
        y.clone().clamp(f64::NEG_INFINITY, 1e308),
        y.clamp(1e308, f64::INFINITY),
    ] {
        assert!(!res.c.is_nan(), "{res:?}");
        assert_eq!(res.bounds(), (f64::NEG_INFINITY, f64::INFINITY), "{res:?}");
    }
}
