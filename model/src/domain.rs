//! The numeric domain the one step function is written over.
//!
//! Every operation names its f64 evaluation order exactly, because the f64
//! interpretation *is* the simulator and must agree bit for bit with the
//! authors' C code. Sound domains (intervals, affine forms) must enclose both
//! the exact-arithmetic result and the f64 result of the same operation on any
//! values inside their operands, so that a simulated trajectory always lies in
//! the reach tube.

use inari::Interval;

/// A value of the model in some interpretation: a float, an interval, an affine form.
pub trait Domain: Clone + core::fmt::Debug + Send + Sync + 'static {
    /// The exact constant `c`.
    fn constant(c: f64) -> Self;
    /// A value the f64 simulator computes as `sim` and exact arithmetic places in `exact`
    /// (e.g. a sine). `exact` must be rigorous.
    fn enclosing(sim: f64, exact: Interval) -> Self;
    /// `self + rhs`.
    fn add(&self, rhs: &Self) -> Self;
    /// `self - rhs`.
    fn sub(&self, rhs: &Self) -> Self;
    /// `self + c`.
    fn add_const(self, c: f64) -> Self;
    /// `c * self`.
    fn scale(self, c: f64) -> Self;
    /// `self + a * x`, evaluated as `fl(self + fl(a * x))`.
    fn axpy(self, a: f64, x: &Self) -> Self;
    /// `a * x + b * y`, evaluated as `fl(fl(a * x) + fl(b * y))`.
    fn lin2(a: f64, x: &Self, b: f64, y: &Self) -> Self;
    /// `self * rhs` (the only product of two model values: amplitude times shape).
    fn mul(&self, rhs: &Self) -> Self;
    /// Round to the nearest float32, as `(x as f32) as f64`.
    fn round_f32(self) -> Self;
    /// `self.clamp(lo, hi)`, with `lo <= hi`.
    fn clamp(self, lo: f64, hi: f64) -> Self;
    /// `self / c`, evaluated as `fl(self / c)` (not `self * (1 / c)`: SUMO
    /// recovers an acceleration from a speed by dividing by the step).
    fn div_const(self, c: f64) -> Self;
    /// `(new - old) / h`, evaluated as `fl(fl(new - old) / h)`, where `new` is
    /// `old.axpy(h, rate)` as computed (no clamp in between): a rate recovered
    /// from the increment it made (SUMO's accelerations from speeds). Exactly
    /// `rate` in real arithmetic; sound domains enclose it as `rate` widened by
    /// the rounding bound, which keeps its correlations (the difference of two
    /// independent radii, divided by h, would multiply them by 2 / h).
    fn recovered_rate(new: &Self, old: &Self, h: f64, rate: &Self) -> Self;
    /// `min(self, rhs)`: `self` when `self < rhs`, else `rhs` (C++'s
    /// `std::min(rhs, self)`, exact in f64).
    fn min(&self, rhs: &Self) -> Self;
    /// `then` where `self > threshold`, else `otherwise`: a branch on a model
    /// value (a radar's range). Sound domains join both where `self` may lie on
    /// either side.
    fn select_gt(&self, threshold: f64, then: Self, otherwise: Self) -> Self;
    /// A message as the analysis of stealthy runs sees it: `residual` is what
    /// a detector checks of it, `kept` that residual brought within the
    /// detector's tolerance. On a run the detector does not alarm, `kept` is
    /// `residual` and the message is itself: that is the f64 interpretation
    /// (the simulator runs the real model). Sound domains return
    /// `msg - residual + kept`, which equals `msg` on those runs and keeps the
    /// residual within tolerance on the others: an enclosure of every
    /// stealthy run, used only when the analysis asks about stealthy runs
    /// alone ([`crate::Model::assume_stealthy`]).
    fn on_stealthy_run(msg: &Self, residual: &Self, kept: &Self) -> Self {
        msg.sub(residual).add(kept)
    }
    /// `max(min(self, hi), lo)`, either side absent: a residual brought into
    /// a detector's band, for the analysis of stealthy runs. Evaluated with
    /// [`Domain::min`] (see [`kept_by_mins`]); a sound domain may return any
    /// other enclosure of it, e.g. its bounds alone when the band cuts most
    /// of the residual's range (a chord of `min` then doubles the width and
    /// the correlation it keeps is worth little).
    fn kept_in(&self, lo: Option<&Self>, hi: Option<&Self>) -> Self {
        kept_by_mins(self, lo, hi)
    }
    /// Greatest lower bound of the values this can take.
    fn inf(&self) -> f64;
    /// Least upper bound of the values this can take.
    fn sup(&self) -> f64;
}

/// `max(min(r, hi), lo)` by [`Domain::min`] alone (see [`max_by_mins`]).
pub fn kept_by_mins<D: Domain>(r: &D, lo: Option<&D>, hi: Option<&D>) -> D {
    let below = hi.map_or_else(|| r.clone(), |hi| r.min(hi));
    match lo {
        Some(lo) => max_by_mins([&below, lo]),
        None => below,
    }
}

/// The greatest of `items` (at least one) by [`Domain::min`] alone:
/// `-min(-a, -b, ...)`, each item negated once and the least negated back.
pub fn max_by_mins<'a, D: Domain + 'a>(items: impl IntoIterator<Item = &'a D>) -> D {
    let neg = |x: &D| x.clone().scale(-1.0);
    let mut items = items.into_iter();
    let first = neg(items.next().expect("max_by_mins of at least one value"));
    items.fold(first, |a, x| a.min(&neg(x))).scale(-1.0)
}

impl Domain for f64 {
    #[inline(always)]
    fn on_stealthy_run(msg: &Self, _residual: &Self, _kept: &Self) -> Self {
        *msg
    }
    #[inline(always)]
    fn constant(c: f64) -> Self {
        c
    }
    #[inline(always)]
    fn enclosing(sim: f64, _exact: Interval) -> Self {
        sim
    }
    #[inline(always)]
    fn add(&self, rhs: &Self) -> Self {
        self + rhs
    }
    #[inline(always)]
    fn sub(&self, rhs: &Self) -> Self {
        self - rhs
    }
    #[inline(always)]
    fn add_const(self, c: f64) -> Self {
        self + c
    }
    #[inline(always)]
    fn scale(self, c: f64) -> Self {
        c * self
    }
    #[inline(always)]
    fn axpy(self, a: f64, x: &Self) -> Self {
        self + a * x
    }
    #[inline(always)]
    fn lin2(a: f64, x: &Self, b: f64, y: &Self) -> Self {
        a * x + b * y
    }
    #[inline(always)]
    fn mul(&self, rhs: &Self) -> Self {
        self * rhs
    }
    #[inline(always)]
    fn round_f32(self) -> Self {
        self as f32 as f64
    }
    #[inline(always)]
    fn clamp(self, lo: f64, hi: f64) -> Self {
        // Not `f64::clamp` (panics on bad bounds) nor `max/min` (would swallow a NaN).
        if self < lo {
            lo
        } else if self > hi {
            hi
        } else {
            self
        }
    }
    #[inline(always)]
    fn div_const(self, c: f64) -> Self {
        self / c
    }
    #[inline(always)]
    fn recovered_rate(new: &Self, old: &Self, h: f64, _rate: &Self) -> Self {
        (new - old) / h
    }
    #[inline(always)]
    fn min(&self, rhs: &Self) -> Self {
        if *self < *rhs {
            *self
        } else {
            *rhs
        }
    }
    #[inline(always)]
    fn select_gt(&self, threshold: f64, then: Self, otherwise: Self) -> Self {
        if *self > threshold {
            then
        } else {
            otherwise
        }
    }
    #[inline(always)]
    fn inf(&self) -> f64 {
        *self
    }
    #[inline(always)]
    fn sup(&self) -> f64 {
        *self
    }
}
