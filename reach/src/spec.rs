//! What a verdict is about: a property over atoms (linear inequalities over
//! the outputs), decided three-valued on a tube or boolean on a trace.

use platoon_model::property::{AtomBounds, AtomTrace, AtomTube, Direction, Property};
use platoon_model::{Domain, Model};

/// Per (step, atom) enclosures `[lo, hi]` of the atoms' expressions, for the
/// first steps (the rest is unknown): the property language's own tube.
pub type Tube = AtomTube;

pub use platoon_model::property::Truth;

/// A three-valued verdict on a tube.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Check {
    pub truth: Truth,
    /// (atom, step) whose value most likely falsifies the property.
    pub critical: Option<(usize, usize)>,
    /// Whether falsifying means making that atom small (else large).
    pub minimize: bool,
    /// The certified lower bound of the robustness (> 0 when proved).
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
    fn vehicles(&self, atom: usize, m: &Model) -> Option<(usize, usize)>;
}

/// Properties of the property language: the one semantics, for every engine.
impl Spec for Property {
    fn name(&self) -> String {
        Property::name(self).unwrap_or("formula").to_string()
    }
    fn formula(&self) -> String {
        self.text().to_string()
    }
    fn atoms(&self) -> usize {
        Property::atoms(self).len()
    }
    #[inline]
    fn atom_value<D: Domain>(&self, m: &Model, atom: usize, outputs: &[D]) -> D {
        Property::atom_value(self, atom, m, outputs)
    }
    fn check(&self, tube: &Tube) -> Check {
        let v = self.three_valued(tube);
        let (critical, minimize) = match v.target {
            Some(t) => (Some((t.atom, t.step)), t.direction == Direction::Minimize),
            None => (None, true),
        };
        Check {
            truth: v.truth,
            critical,
            minimize,
            margin: v.margin.unwrap_or(f64::NEG_INFINITY),
        }
    }
    fn violated_at(&self, trace: &Tube) -> Option<usize> {
        let mut t = AtomTrace::with_atoms(trace.atoms());
        for k in 0..trace.steps() {
            let row: Vec<f64> = (0..trace.atoms()).map(|a| trace.get(k, a).0).collect();
            t.push_values(&row);
        }
        let e = self.evaluate(&t);
        (!e.satisfied).then_some(e.decided_at)
    }
    fn vehicles(&self, atom: usize, m: &Model) -> Option<(usize, usize)> {
        // The vehicles whose positions the atom compares (a gap, spacing or headway).
        let l = m.layout;
        let mut v: Vec<usize> = Property::atoms(self)[atom]
            .terms()
            .iter()
            .filter_map(|&(_, o)| (0..=m.cars.len()).find(|&i| l.vehicle_x(i) == o))
            .collect();
        v.sort_unstable();
        v.dedup();
        match v[..] {
            [a, b] => Some((a, b)),
            _ => None,
        }
    }
}
