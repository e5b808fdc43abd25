//! The exact worst search's bound of `(p - q)ᵀ x` over a step's set
//! (`linear/costate.rs`, `Reduced::min`) against exact dyadic arithmetic: for
//! a zonotope `{c + G s} ⊕ [-E, E]` and any reduction of it to g generators,
//! the f64 bound is at most the exact minimum over the original set (so over
//! every state it contains, sampled ones included) and at least the exact
//! minimum over the set's box (the bound the search used before), less the
//! rounding room of the two.

// The oracle's sums run over several arrays by one index, as the formulas read.
#![allow(clippy::needless_range_loop)]

mod oracle;

use oracle::Rng;
use platoon_reach::linear::costate::Reduced;
use platoon_reach::linear::Zonotope;
use platoon_testkit::dyadic::Dy;

fn random_zonotope(r: &mut Rng) -> Zonotope {
    let n = 1 + r.below(6) as usize;
    let m = r.below(40) as usize;
    let scale = r.pick(&[1e-3, 1.0, 1.0, 30.0, 1e4]);
    let val = |r: &mut Rng| (2.0 * r.unit() - 1.0) * scale;
    let mut z = Zonotope {
        n,
        center: (0..n).map(|_| val(r)).collect(),
        rows: vec![Vec::new(); n],
        err: (0..n)
            .map(|_| {
                if r.below(3) == 0 {
                    0.0
                } else {
                    val(r).abs() * 0.1
                }
            })
            .collect(),
    };
    for _ in 0..m {
        // Some generators along one axis, some sparse, most dense.
        let axis = r.below(n as u64) as usize;
        let kind = r.below(4);
        let g: Vec<f64> = (0..n)
            .map(|i| match kind {
                0 if i != axis => 0.0,
                1 if r.below(2) == 0 => 0.0,
                _ => val(r),
            })
            .collect();
        z.push(&g);
    }
    z
}

/// `δᵀ x` exactly at the point `c + G s + e` of the set.
fn at(z: &Zonotope, d: &[Dy], s: &[f64], e: &[f64]) -> Dy {
    let mut v = Dy::zero();
    for i in 0..z.n {
        let mut x = &Dy::of(z.center[i]) + &(&Dy::of(z.err[i]) * &Dy::of(e[i]));
        for (j, sj) in s.iter().enumerate() {
            x = &x + &(&Dy::of(z.rows[i][j]) * &Dy::of(*sj));
        }
        v = &v + &(&d[i] * &x);
    }
    v
}

#[test]
fn the_zonotope_bound_lies_between_the_box_bound_and_the_exact_minimum() {
    let mut rng = Rng::new(7);
    let mut above_box = 0;
    for case in 0..400 {
        let z = random_zonotope(&mut rng);
        let (n, m) = (z.n, z.count());
        let p: Vec<f64> = (0..n).map(|_| 2.0 * rng.unit() - 1.0).collect();
        let q: Option<Vec<f64>> = (rng.below(2) == 0).then(|| {
            p.iter()
                .map(|x| x + (2.0 * rng.unit() - 1.0) * 1e-3)
                .collect()
        });
        let d: Vec<Dy> = (0..n)
            .map(|i| &Dy::of(p[i]) - &q.as_ref().map_or(Dy::zero(), |q| Dy::of(q[i])))
            .collect();
        // The exact minimum over the original set: δᵀ c - Σ_j |δᵀ g_j| - Σ_i |δ_i| E_i.
        let mut exact = Dy::zero();
        for i in 0..n {
            exact = &exact + &(&d[i] * &Dy::of(z.center[i]));
            exact = &exact - &(&d[i].abs() * &Dy::of(z.err[i]));
        }
        for j in 0..m {
            let mut t = Dy::zero();
            for i in 0..n {
                t = &t + &(&d[i] * &Dy::of(z.rows[i][j]));
            }
            exact = &exact - &t.abs();
        }
        // The exact minimum over the set's box (its range per state, as the search's box).
        let mut boxed = Dy::zero();
        for i in 0..n {
            let (lo, hi) = z.range(&[(1.0, i)], 0.0);
            let (a, b) = (&d[i] * &Dy::of(lo), &d[i] * &Dy::of(hi));
            boxed = &boxed + if a < b { &a } else { &b };
        }
        // Sampled states: vertices and interior points.
        let samples: Vec<(Vec<f64>, Vec<f64>)> = (0..8)
            .map(|k| {
                let s = (0..m)
                    .map(|_| {
                        if k < 4 {
                            rng.pick(&[-1.0, 1.0])
                        } else {
                            2.0 * rng.unit() - 1.0
                        }
                    })
                    .collect();
                let e = (0..n).map(|_| rng.pick(&[-1.0, 1.0, 0.5])).collect();
                (s, e)
            })
            .collect();
        let size: f64 = (0..n)
            .map(|i| {
                d[i].approx().abs()
                    * (z.center[i].abs()
                        + z.err[i]
                        + z.rows[i].iter().map(|x| x.abs()).sum::<f64>())
            })
            .sum();
        let room = Dy::of(1e-13 * size + 1e-300);
        for g in [1, 2, n, 9, m / 2, m, 1000] {
            if g == 0 {
                continue;
            }
            let r = Reduced::of(&z, g);
            assert!(
                r.count() <= g && r.count() <= m,
                "case {case}: {} generators for g = {g}",
                r.count()
            );
            let v = Dy::of(r.min(&p, q.as_deref()));
            assert!(
                v <= exact,
                "case {case}, g = {g}: {} above the exact minimum {}",
                v.approx(),
                exact.approx()
            );
            for (s, e) in &samples {
                assert!(
                    v <= at(&z, &d, s, e),
                    "case {case}, g = {g}: above a sampled state"
                );
            }
            assert!(
                &v + &room >= boxed,
                "case {case}, g = {g}: {} below the box's {}",
                v.approx(),
                boxed.approx()
            );
            if q.is_none() {
                // The cut's form: c + min pᵀ x, or none exactly when that is below the cutoff.
                let c = 2.0 * rng.unit() - 1.0;
                let full = r.bound(&p, c, f64::NEG_INFINITY, f64::INFINITY).unwrap();
                let sound = &exact + &Dy::of(c);
                assert!(
                    Dy::of(full) <= sound,
                    "case {case}, g = {g}: bound above the exact"
                );
                for below in [f64::NEG_INFINITY, full - 1.0, full, full + 1e-9, full + 1.0] {
                    for above in [f64::NEG_INFINITY, full - 1.0, full, f64::INFINITY] {
                        match r.bound(&p, c, below, above) {
                            Some(x) => {
                                assert!(
                                    Dy::of(x) <= sound,
                                    "case {case}, g = {g}: early bound above the exact"
                                );
                                assert!(
                                    x == full || x >= above,
                                    "case {case}, g = {g}: stopped at {x} < {above}"
                                );
                            }
                            None => assert!(
                                full < below,
                                "case {case}, g = {g}: none for {full} >= {below}"
                            ),
                        }
                    }
                }
            }
            if g >= m && v > &boxed + &room {
                above_box += 1;
            }
        }
    }
    // The zonotope is strictly tighter than its box in most random directions.
    assert!(above_box > 100, "{above_box}");
}
