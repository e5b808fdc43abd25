//! What a verdict is about: a property over atoms (linear inequalities over
//! the outputs), decided three-valued on a tube or boolean on a trace.

use platoon_model::{step, Domain, Model};

/// Per (step, atom) enclosures `[lo, hi]` of the atoms' expressions, for the
/// first `steps` steps (the rest is unknown).
#[derive(Clone, Debug, PartialEq)]
pub struct Tube {
    pub atoms: usize,
    pub steps: usize,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

impl Tube {
    pub fn new(atoms: usize) -> Tube {
        Tube {
            atoms,
            steps: 0,
            lo: Vec::new(),
            hi: Vec::new(),
        }
    }

    pub fn push_step(&mut self, bounds: impl IntoIterator<Item = (f64, f64)>) {
        for (lo, hi) in bounds {
            self.lo.push(lo);
            self.hi.push(hi);
        }
        self.steps += 1;
        debug_assert_eq!(self.lo.len(), self.steps * self.atoms);
    }

    #[inline]
    pub fn get(&self, k: usize, a: usize) -> (f64, f64) {
        let i = k * self.atoms + a;
        (self.lo[i], self.hi[i])
    }
}

/// Kleene truth value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Truth {
    True,
    False,
    Unknown,
}

/// A three-valued verdict on a tube.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Check {
    pub truth: Truth,
    /// (atom, step) whose value most likely falsifies the property, to be minimised.
    pub critical: Option<(usize, usize)>,
    /// The smallest lower bound among the deciding atoms (> 0 when proved).
    pub margin: f64,
}

/// A property the engines can decide.
pub trait Spec: Sync {
    fn name(&self) -> String;
    /// The formula as the user can read it.
    fn formula(&self) -> String;
    fn atoms(&self) -> usize;
    /// The value of an atom's expression (the atom holds when it is > 0).
    fn atom_value<D: Domain>(&self, m: &Model, atom: usize, outputs: &[D]) -> D;
    /// Three-valued verdict on a tube.
    fn check(&self, tube: &Tube) -> Check;
    /// On a point trace (lo == hi): the first step at which the property is violated, if any.
    fn violated_at(&self, trace: &Tube) -> Option<usize>;
    /// Vehicles involved in a violation of `atom` (front, rear), for reports.
    fn vehicles(&self, atom: usize) -> Option<(usize, usize)>;
}

/// `always (gap.car1 > 0 and ... and gap.carN > 0)`: no car ever touches the one in front.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoCollision {
    pub followers: usize,
}

impl Spec for NoCollision {
    fn name(&self) -> String {
        "no-collision".into()
    }
    fn formula(&self) -> String {
        let atoms: Vec<String> = (1..=self.followers)
            .map(|i| format!("gap.car{i} > 0"))
            .collect();
        format!("always ({})", atoms.join(" and "))
    }
    fn atoms(&self) -> usize {
        self.followers
    }
    #[inline]
    fn atom_value<D: Domain>(&self, m: &Model, atom: usize, outputs: &[D]) -> D {
        step::gap(m, outputs, atom)
    }
    fn check(&self, tube: &Tube) -> Check {
        let mut margin = f64::INFINITY;
        let mut critical = None;
        let mut truth = Truth::True;
        for k in 0..tube.steps {
            for a in 0..tube.atoms {
                let (lo, hi) = tube.get(k, a);
                if lo < margin {
                    margin = lo;
                    critical = Some((a, k));
                }
                if hi <= 0.0 {
                    truth = Truth::False;
                } else if lo <= 0.0 && truth == Truth::True {
                    truth = Truth::Unknown;
                }
            }
        }
        if tube.steps == 0 {
            truth = Truth::Unknown;
        }
        Check {
            truth,
            critical: if truth == Truth::True { None } else { critical },
            margin,
        }
    }
    fn violated_at(&self, trace: &Tube) -> Option<usize> {
        (0..trace.steps).find(|&k| (0..trace.atoms).any(|a| trace.get(k, a).0 <= 0.0))
    }
    fn vehicles(&self, atom: usize) -> Option<(usize, usize)> {
        Some((atom, atom + 1))
    }
}
