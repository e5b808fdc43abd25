//! Boolean and quantitative (robustness) semantics on a simulated trace.

use super::compile::{Node, Property};
use crate::model::Model;
use std::collections::VecDeque;

/// Atom values per step of one run: `value(atom, step)`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AtomTrace {
    atoms: usize,
    steps: usize,
    values: Vec<f64>,
}

impl AtomTrace {
    /// An empty trace for `p`'s atoms, to be fed step by step with [`AtomTrace::push`].
    pub fn new(p: &Property) -> Self {
        Self::with_atoms(p.atoms().len())
    }

    pub fn with_atoms(atoms: usize) -> Self {
        AtomTrace {
            atoms,
            steps: 0,
            values: Vec::new(),
        }
    }

    /// Evaluates every atom of `p` on each step's outputs (step 0 first).
    pub fn from_outputs<'o>(
        p: &Property,
        m: &Model,
        outputs: impl IntoIterator<Item = &'o [f64]>,
    ) -> Self {
        let mut t = Self::new(p);
        for o in outputs {
            t.push(p, m, o);
        }
        t
    }

    /// Appends the next step, evaluating `p`'s atoms on its outputs.
    pub fn push(&mut self, p: &Property, m: &Model, outputs: &[f64]) {
        assert_eq!(p.atoms().len(), self.atoms, "trace of another property");
        for a in 0..self.atoms {
            self.values.push(p.atom_value(a, m, outputs));
        }
        self.steps += 1;
    }

    /// Appends the next step's atom values (one per atom).
    pub fn push_values(&mut self, values: &[f64]) {
        assert_eq!(values.len(), self.atoms, "one value per atom");
        self.values.extend_from_slice(values);
        self.steps += 1;
    }

    /// Number of steps held.
    pub fn len(&self) -> usize {
        self.steps
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn atoms(&self) -> usize {
        self.atoms
    }

    pub fn value(&self, atom: usize, step: usize) -> f64 {
        self.values[step * self.atoms + atom]
    }

    /// The atom values of one step.
    pub fn step(&self, step: usize) -> &[f64] {
        &self.values[step * self.atoms..(step + 1) * self.atoms]
    }
}

/// The verdict of a property on a trace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    /// Boolean satisfaction at step 0.
    pub satisfied: bool,
    /// Discrete-time STL robustness at step 0: positive when satisfied, negative
    /// when violated (0 is either); NaN if an atom value involved is NaN or the trace is empty.
    pub robustness: f64,
    /// The step whose value decides the verdict: for a violated `always`, its first
    /// violating step; for a satisfied `eventually`, its first satisfying step.
    pub decided_at: usize,
    /// The atom whose value at `decided_at` decides it; `None` when a constant or
    /// an empty window does.
    pub atom: Option<usize>,
    /// Whether the trace reaches the horizon the property was compiled for. On a
    /// shorter trace windows are cut at its end: use [`Property::three_valued`] to
    /// know whether such a prefix already decides the property.
    pub complete: bool,
}

/// Sentinel for "no atom" in a compact decision.
const NO_ATOM: u32 = u32::MAX;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Dec {
    step: u32,
    atom: u32,
}

impl Dec {
    fn at(k: usize) -> Dec {
        Dec {
            step: k as u32,
            atom: NO_ATOM,
        }
    }
}

#[derive(Default)]
struct Vals {
    rob: Vec<f64>,
    sat: Vec<bool>,
    dec: Vec<Dec>,
}

/// `min` that propagates NaN (`f64::min` would hide an undefined value).
pub(crate) fn nan_min(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.min(b)
    }
}

pub(crate) fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// For every `k` in `0..n_out`, the index of the best key in the window
/// `[k + a, min(k + b, end)]` (the earliest among equals), or `None` if the
/// window is empty. `better(x, y)` is a strict order. O(len) with a monotone deque.
pub(crate) fn sliding<K>(
    keys: &[K],
    n_out: usize,
    a: usize,
    b: Option<usize>,
    end: usize,
    better: impl Fn(&K, &K) -> bool,
) -> Vec<Option<usize>> {
    let mut out = vec![None; n_out];
    // Indices in increasing order; keys strictly improve towards the back.
    let mut dq: VecDeque<usize> = VecDeque::new();
    let mut lowest: Option<usize> = None;
    for k in (0..n_out).rev() {
        let lo = k + a;
        if lo > end {
            continue;
        }
        let hi = b.map_or(end, |b| (k + b).min(end));
        let top = lowest.map_or(hi, |l| l - 1);
        for i in (lo..=top).rev() {
            while let Some(&f) = dq.front() {
                if better(&keys[f], &keys[i]) {
                    break;
                }
                dq.pop_front();
            }
            dq.push_front(i);
        }
        lowest = Some(lo);
        while dq.back().is_some_and(|&x| x > hi) {
            dq.pop_back();
        }
        out[k] = dq.back().copied();
    }
    out
}

/// Window bounds `[k + a, min(k + b, end)]`, or `None` when empty.
pub(crate) fn window(k: usize, a: usize, b: Option<usize>, end: usize) -> Option<(usize, usize)> {
    let lo = k + a;
    (lo <= end).then(|| (lo, b.map_or(end, |b| (k + b).min(end))))
}

pub(crate) fn prefix_count<T>(xs: &[T], f: impl Fn(&T) -> bool) -> Vec<u32> {
    let mut p = Vec::with_capacity(xs.len() + 1);
    p.push(0);
    let mut c = 0;
    for x in xs {
        c += u32::from(f(x));
        p.push(c);
    }
    p
}

impl Property {
    /// Last step each node needs, for a root evaluated at step 0 on steps `0..=end`.
    pub(crate) fn needs(&self, end: usize) -> Vec<usize> {
        let mut need = vec![0usize; self.nodes.len()];
        for i in (0..self.nodes.len()).rev() {
            let me = need[i];
            match &self.nodes[i] {
                Node::And(cs) | Node::Or(cs) => {
                    for &c in cs {
                        need[c] = need[c].max(me);
                    }
                }
                Node::Always { b, body, .. } | Node::Eventually { b, body, .. } => {
                    let n = b.map_or(end, |b| me.saturating_add(b).min(end));
                    need[*body] = need[*body].max(n);
                }
                Node::Const(_) | Node::Leaf { .. } => {}
            }
        }
        need
    }

    /// Boolean verdict, robustness and deciding step at step 0 of `trace`.
    pub fn evaluate(&self, trace: &AtomTrace) -> Evaluation {
        let complete = trace.len() > self.steps;
        if trace.is_empty() {
            return Evaluation {
                satisfied: false,
                robustness: f64::NAN,
                decided_at: 0,
                atom: None,
                complete,
            };
        }
        let end = trace.len() - 1;
        let need = self.needs(end);
        let mut vals: Vec<Vals> = Vec::with_capacity(self.nodes.len());
        for (i, node) in self.nodes.iter().enumerate() {
            let n = need[i] + 1;
            let v = match node {
                Node::Const(c) => Vals {
                    rob: vec![if *c { f64::INFINITY } else { f64::NEG_INFINITY }; n],
                    sat: vec![*c; n],
                    dec: (0..n).map(Dec::at).collect(),
                },
                &Node::Leaf { atom, positive } => {
                    let strict = self.atoms[atom].strict();
                    let mut v = Vals::default();
                    for k in 0..n {
                        let x = trace.value(atom, k);
                        let holds = if strict { x > 0.0 } else { x >= 0.0 };
                        v.rob.push(if positive { x } else { -x });
                        v.sat.push(holds == positive);
                        v.dec.push(Dec {
                            step: k as u32,
                            atom: atom as u32,
                        });
                    }
                    v
                }
                Node::And(cs) | Node::Or(cs) => {
                    let and = matches!(node, Node::And(_));
                    let kids: Vec<Vals> =
                        cs.iter().map(|&c| std::mem::take(&mut vals[c])).collect();
                    let mut v = Vals::default();
                    for k in 0..n {
                        let mut rob = if and {
                            f64::INFINITY
                        } else {
                            f64::NEG_INFINITY
                        };
                        let mut sat = and;
                        for c in &kids {
                            rob = if and {
                                nan_min(rob, c.rob[k])
                            } else {
                                nan_max(rob, c.rob[k])
                            };
                            sat = if and {
                                sat && c.sat[k]
                            } else {
                                sat || c.sat[k]
                            };
                        }
                        // Needing all operands: the last one decides; one is enough: the first.
                        let all = sat == and;
                        let mut best: Option<Dec> = None;
                        for c in &kids {
                            if !all && c.sat[k] != sat {
                                continue;
                            }
                            let d = c.dec[k];
                            let take = match best {
                                None => true,
                                Some(b) => {
                                    if all {
                                        d.step > b.step
                                    } else {
                                        d.step < b.step
                                    }
                                }
                            };
                            if take {
                                best = Some(d);
                            }
                        }
                        v.rob.push(rob);
                        v.sat.push(sat);
                        v.dec.push(best.unwrap_or(Dec::at(k)));
                    }
                    v
                }
                &Node::Always { a, b, body } | &Node::Eventually { a, b, body } => {
                    let always = matches!(node, Node::Always { .. });
                    let c = std::mem::take(&mut vals[body]);
                    temporal(&c, n, a, b, end, always)
                }
            };
            vals.push(v);
        }
        let root = vals.pop().unwrap_or_default();
        let d = root.dec.first().copied().unwrap_or(Dec::at(0));
        Evaluation {
            satisfied: root.sat.first().copied().unwrap_or(false),
            robustness: root.rob.first().copied().unwrap_or(f64::NAN),
            decided_at: d.step as usize,
            atom: (d.atom != NO_ATOM).then_some(d.atom as usize),
            complete,
        }
    }

    /// Robustness at step 0 (see [`Evaluation::robustness`]).
    pub fn robustness(&self, trace: &AtomTrace) -> f64 {
        self.evaluate(trace).robustness
    }

    /// Boolean satisfaction at step 0.
    pub fn satisfied(&self, trace: &AtomTrace) -> bool {
        self.evaluate(trace).satisfied
    }
}

/// `always` (or `eventually`) over windows `[k + a, k + b]` of the body's values.
fn temporal(c: &Vals, n: usize, a: usize, b: Option<usize>, end: usize, always: bool) -> Vals {
    let nan = prefix_count(&c.rob, |x| x.is_nan());
    // The operand value that makes the window fail (always: false) or succeed.
    let pivot = !always;
    let hits = prefix_count(&c.sat, |&s| s == pivot);
    let rob_best = if always {
        sliding(&c.rob, n, a, b, end, |x, y| x < y)
    } else {
        sliding(&c.rob, n, a, b, end, |x, y| x > y)
    };
    // Decided by the earliest pivot step, or else by the latest step of the window.
    let pivot_keys: Vec<u32> = (0..c.sat.len())
        .map(|j| {
            if c.sat[j] == pivot {
                c.dec[j].step
            } else {
                u32::MAX
            }
        })
        .collect();
    let earliest = sliding(&pivot_keys, n, a, b, end, |x, y| x < y);
    let latest = sliding(&c.dec, n, a, b, end, |x, y| x.step > y.step);
    let mut v = Vals::default();
    for k in 0..n {
        match window(k, a, b, end) {
            None => {
                v.rob.push(if always {
                    f64::INFINITY
                } else {
                    f64::NEG_INFINITY
                });
                v.sat.push(always);
                v.dec.push(Dec::at(k));
            }
            Some((lo, hi)) => {
                let any_nan = nan[hi + 1] > nan[lo];
                let any_pivot = hits[hi + 1] > hits[lo];
                v.rob.push(if any_nan {
                    f64::NAN
                } else {
                    rob_best[k].map_or(f64::NAN, |j| c.rob[j])
                });
                v.sat.push(if any_pivot { pivot } else { always });
                let j = if any_pivot { earliest[k] } else { latest[k] };
                v.dec.push(j.map_or(Dec::at(k), |j| c.dec[j]));
            }
        }
    }
    v
}
