//! Three-valued (Kleene) semantics on a reach tube: per atom and step an
//! enclosure `[lo, hi]` of the atom's expression, for a prefix of the steps.

use super::compile::{Node, Property};
use super::eval::{sliding, window, AtomTrace};
use crate::domain::Domain;
use crate::model::Model;

/// Kleene truth values, ordered `False < Unknown < True` (so `and` = min, `or` = max).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Truth {
    False,
    Unknown,
    True,
}

impl Truth {
    pub fn name(self) -> &'static str {
        match self {
            Truth::False => "false",
            Truth::Unknown => "unknown",
            Truth::True => "true",
        }
    }
}

/// Which way to push an atom's expression to falsify the property.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Direction {
    /// The atom occurs positively: make its expression small (≤ 0).
    Minimize,
    /// The atom occurs under a negation: make its expression large.
    Maximize,
}

/// Where a counterexample is most likely: atom `atom` at step `step`, pushed in `direction`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Target {
    pub atom: usize,
    pub step: usize,
    pub direction: Direction,
}

/// The three-valued verdict at step 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TubeVerdict {
    pub truth: Truth,
    /// When not TRUE: the atom and step whose bound attains the robustness lower
    /// bound among the operands that keep the property from being TRUE. `None`
    /// when only steps missing from the tube do.
    pub target: Option<Target>,
    /// When TRUE: a lower bound of the robustness of every trace in the tube
    /// (for `always` of atoms, the smallest lower bound over its atoms and steps).
    pub margin: Option<f64>,
}

/// Enclosures of atom expressions for a prefix of the steps; steps past
/// [`AtomBounds::len`] are unknown.
pub trait AtomBounds {
    fn atoms(&self) -> usize;
    /// Steps available (0 .. len).
    fn len(&self) -> usize;
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// `[lo, hi]` of atom `atom` at step `step < len()`.
    fn bounds(&self, atom: usize, step: usize) -> (f64, f64);
}

/// Per (atom, step) enclosures, fed step by step by a reach engine.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AtomTube {
    atoms: usize,
    steps: usize,
    bounds: Vec<(f64, f64)>,
}

impl AtomTube {
    pub fn new(p: &Property) -> Self {
        Self::with_atoms(p.atoms().len())
    }

    pub fn with_atoms(atoms: usize) -> Self {
        AtomTube {
            atoms,
            steps: 0,
            bounds: Vec::new(),
        }
    }

    /// Appends the next step: every atom of `p` evaluated in domain `D` on that
    /// step's enclosed outputs, kept as `[inf, sup]`.
    pub fn push<D: Domain>(&mut self, p: &Property, m: &Model, outputs: &[D]) {
        assert_eq!(p.atoms().len(), self.atoms, "tube of another property");
        for a in 0..self.atoms {
            let v = p.atom_value(a, m, outputs);
            self.bounds.push((v.inf(), v.sup()));
        }
        self.steps += 1;
    }

    /// Appends the next step's bounds, one `(lo, hi)` per atom, from an iterator.
    pub fn push_step(&mut self, bounds: impl IntoIterator<Item = (f64, f64)>) {
        let before = self.bounds.len();
        self.bounds.extend(bounds);
        assert_eq!(
            self.bounds.len() - before,
            self.atoms,
            "one (lo, hi) per atom"
        );
        self.steps += 1;
    }

    /// `[lo, hi]` of atom `atom` at step `step`.
    #[inline]
    pub fn get(&self, step: usize, atom: usize) -> (f64, f64) {
        self.bounds[step * self.atoms + atom]
    }

    /// Steps held.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Appends the next step's bounds, one `(lo, hi)` per atom.
    pub fn push_bounds(&mut self, bounds: &[(f64, f64)]) {
        assert_eq!(bounds.len(), self.atoms, "one (lo, hi) per atom");
        self.bounds.extend_from_slice(bounds);
        self.steps += 1;
    }
}

impl AtomBounds for AtomTube {
    fn atoms(&self) -> usize {
        self.atoms
    }
    fn len(&self) -> usize {
        self.steps
    }
    fn bounds(&self, atom: usize, step: usize) -> (f64, f64) {
        self.bounds[step * self.atoms + atom]
    }
}

/// A simulated trace is a tube of points: its three-valued verdict says whether
/// a prefix (a run stopped early) already decides the property.
impl AtomBounds for AtomTrace {
    fn atoms(&self) -> usize {
        AtomTrace::atoms(self)
    }
    fn len(&self) -> usize {
        AtomTrace::len(self)
    }
    fn bounds(&self, atom: usize, step: usize) -> (f64, f64) {
        let v = self.value(atom, step);
        (v, v)
    }
}

/// A candidate target with its key (the robustness lower bound it attains).
#[derive(Clone, Copy, Debug)]
struct Cand {
    key: f64,
    target: Target,
}

#[derive(Default)]
struct TVals {
    truth: Vec<Truth>,
    /// Robustness lower bound.
    rl: Vec<f64>,
    cand: Vec<Option<Cand>>,
}

fn lower(c: &Option<Cand>, d: &Option<Cand>) -> bool {
    match (c, d) {
        (Some(c), Some(d)) => c.key < d.key,
        (Some(_), None) => true,
        _ => false,
    }
}

fn higher(c: &Option<Cand>, d: &Option<Cand>) -> bool {
    match (c, d) {
        (Some(c), Some(d)) => c.key > d.key,
        (Some(_), None) => true,
        _ => false,
    }
}

impl Property {
    /// Kleene verdict at step 0 on enclosures `tube`, with windows cut at the
    /// horizon and the steps the tube does not reach UNKNOWN.
    ///
    /// `e > 0` is TRUE if lo > 0, FALSE if hi <= 0; `e >= 0` TRUE if lo >= 0,
    /// FALSE if hi < 0; otherwise (and for NaN bounds) UNKNOWN.
    pub fn three_valued<B: AtomBounds + ?Sized>(&self, tube: &B) -> TubeVerdict {
        let end = self.steps;
        let avail = tube.len();
        let need = self.needs(end);
        let mut vals: Vec<TVals> = Vec::with_capacity(self.nodes.len());
        for (i, node) in self.nodes.iter().enumerate() {
            let n = need[i] + 1;
            let v = match node {
                Node::Const(c) => TVals {
                    truth: vec![if *c { Truth::True } else { Truth::False }; n],
                    rl: vec![if *c { f64::INFINITY } else { f64::NEG_INFINITY }; n],
                    cand: vec![None; n],
                },
                &Node::Leaf { atom, positive } => {
                    let strict = self.atoms[atom].strict();
                    let mut v = TVals::default();
                    for k in 0..n {
                        if k >= avail {
                            v.truth.push(Truth::Unknown);
                            v.rl.push(f64::NEG_INFINITY);
                            v.cand.push(None);
                            continue;
                        }
                        let (lo, hi) = tube.bounds(atom, k);
                        let lo = if lo.is_nan() { f64::NEG_INFINITY } else { lo };
                        let hi = if hi.is_nan() { f64::INFINITY } else { hi };
                        let t = if (strict && lo > 0.0) || (!strict && lo >= 0.0) {
                            Truth::True
                        } else if (strict && hi <= 0.0) || (!strict && hi < 0.0) {
                            Truth::False
                        } else {
                            Truth::Unknown
                        };
                        let (t, rl, direction) = if positive {
                            (t, lo, Direction::Minimize)
                        } else {
                            (not(t), -hi, Direction::Maximize)
                        };
                        v.truth.push(t);
                        v.rl.push(rl);
                        v.cand.push((t != Truth::True).then_some(Cand {
                            key: rl,
                            target: Target {
                                atom,
                                step: k,
                                direction,
                            },
                        }));
                    }
                    v
                }
                Node::And(cs) | Node::Or(cs) => {
                    let and = matches!(node, Node::And(_));
                    let kids: Vec<TVals> =
                        cs.iter().map(|&c| std::mem::take(&mut vals[c])).collect();
                    let mut v = TVals::default();
                    for k in 0..n {
                        let mut t = if and { Truth::True } else { Truth::False };
                        let mut rl = if and {
                            f64::INFINITY
                        } else {
                            f64::NEG_INFINITY
                        };
                        let mut cand: Option<Cand> = None;
                        for c in &kids {
                            t = if and {
                                t.min(c.truth[k])
                            } else {
                                t.max(c.truth[k])
                            };
                            rl = if and {
                                rl.min(c.rl[k])
                            } else {
                                rl.max(c.rl[k])
                            };
                            let better = if and { lower } else { higher };
                            if better(&c.cand[k], &cand) {
                                cand = c.cand[k];
                            }
                        }
                        v.truth.push(t);
                        v.rl.push(rl);
                        v.cand.push(if t == Truth::True { None } else { cand });
                    }
                    v
                }
                &Node::Always { a, b, body } | &Node::Eventually { a, b, body } => {
                    let always = matches!(node, Node::Always { .. });
                    let c = std::mem::take(&mut vals[body]);
                    let (tb, rb, cb) = if always {
                        (
                            sliding(&c.truth, n, a, b, end, |x, y| x < y),
                            sliding(&c.rl, n, a, b, end, |x, y| x < y),
                            sliding(&c.cand, n, a, b, end, lower),
                        )
                    } else {
                        (
                            sliding(&c.truth, n, a, b, end, |x, y| x > y),
                            sliding(&c.rl, n, a, b, end, |x, y| x > y),
                            sliding(&c.cand, n, a, b, end, higher),
                        )
                    };
                    let mut v = TVals::default();
                    for k in 0..n {
                        if window(k, a, b, end).is_none() {
                            v.truth
                                .push(if always { Truth::True } else { Truth::False });
                            v.rl.push(if always {
                                f64::INFINITY
                            } else {
                                f64::NEG_INFINITY
                            });
                            v.cand.push(None);
                            continue;
                        }
                        let t = tb[k].map_or(Truth::Unknown, |j| c.truth[j]);
                        v.truth.push(t);
                        v.rl.push(rb[k].map_or(f64::NEG_INFINITY, |j| c.rl[j]));
                        v.cand.push(if t == Truth::True {
                            None
                        } else {
                            cb[k].and_then(|j| c.cand[j])
                        });
                    }
                    v
                }
            };
            vals.push(v);
        }
        let root = vals.pop().unwrap_or_default();
        let truth = root.truth.first().copied().unwrap_or(Truth::Unknown);
        TubeVerdict {
            truth,
            target: root.cand.first().copied().flatten().map(|c| c.target),
            margin: (truth == Truth::True).then(|| root.rl.first().copied().unwrap_or(f64::NAN)),
        }
    }
}

fn not(t: Truth) -> Truth {
    match t {
        Truth::True => Truth::False,
        Truth::False => Truth::True,
        Truth::Unknown => Truth::Unknown,
    }
}
