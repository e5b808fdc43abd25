//! The enclosure of a whole parameter box as a table: per step, `[lo, hi]` of
//! every output, every gap and every property atom, for `verify --tube-csv`
//! and `--tube-plot`.
//!
//! One reachability run per attack-start choice (a single run when no start is
//! uncertain) over the same domain the verdict used, with the gaps and the
//! properties' atoms evaluated on the enclosed outputs exactly as the
//! simulator and the verifier evaluate them; runs are joined by their hull,
//! which stays an enclosure of every run of the box.

use crate::engine::{shape_table, Capture, Flowpipe, RunOptions};
use crate::error::ReachError;
use crate::method::{Algorithm, Problem};
use crate::selfcheck::alarmed_under_stealth;
use crate::spec::{Check, Spec, Tube};
use crate::verify::{root_boxes, VerifyOptions};
use platoon_model::property::{fmt_num, Property};
use platoon_model::{step, Domain, Model};
use platoon_sim::Trace;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::io::{self, Write};

/// Per-step enclosures of named signals (row-major: `steps x columns`).
#[derive(Clone, Debug, PartialEq)]
pub struct TubeTable {
    /// Signal names: every output port, `gap.car1..N`, then `atom0..`.
    pub columns: Vec<String>,
    pub outputs: usize,
    pub gaps: usize,
    /// For each atom column: what it encloses.
    pub atoms: Vec<AtomColumn>,
    pub times: Vec<f64>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    pub domain: &'static str,
    /// Reachability runs joined (one per attack-start choice).
    pub runs: usize,
}

/// An atom column: the property it belongs to, the atom as written, and the
/// expression `e` over the outputs whose enclosure the column holds (the atom
/// holds when `e > 0`, or `e >= 0` when not strict).
#[derive(Clone, Debug, PartialEq)]
pub struct AtomColumn {
    pub property: String,
    pub text: String,
    pub expression: String,
    pub strict: bool,
}

impl AtomColumn {
    fn new(property: &Property, atom: &platoon_model::property::Atom, m: &Model) -> Self {
        let mut e = String::new();
        for &(c, o) in atom.terms() {
            let name = m.output_name(o);
            let sign = if c < 0.0 { "-" } else { "+" };
            let mag = c.abs();
            if e.is_empty() {
                e.push_str(if c < 0.0 { "-" } else { "" });
            } else {
                let _ = write!(e, " {sign} ");
            }
            if mag == 1.0 {
                e.push_str(&name);
            } else {
                let _ = write!(e, "{}*{name}", fmt_num(mag));
            }
        }
        let k = atom.constant();
        if e.is_empty() {
            e = fmt_num(k);
        } else if k != 0.0 {
            let _ = write!(
                e,
                " {} {}",
                if k < 0.0 { "-" } else { "+" },
                fmt_num(k.abs())
            );
        }
        AtomColumn {
            property: property.name().unwrap_or("formula").to_string(),
            text: atom.text().to_string(),
            expression: e,
            strict: atom.strict(),
        }
    }
}

/// A value that leaves the enclosure: a soundness bug if it ever happens.
#[derive(Clone, Debug, PartialEq)]
pub struct Outside {
    pub step: usize,
    pub column: String,
    pub value: f64,
    pub lo: f64,
    pub hi: f64,
}

/// The atoms of several properties followed by every gap, as one spec for the engine.
struct Joint<'a> {
    properties: &'a [&'a Property],
    offsets: Vec<usize>,
    total: usize,
    gaps: usize,
}

impl<'a> Joint<'a> {
    fn new(properties: &'a [&'a Property], gaps: usize) -> Self {
        let mut offsets = Vec::with_capacity(properties.len());
        let mut total = 0;
        for p in properties {
            offsets.push(total);
            total += p.atoms().len();
        }
        Joint {
            properties,
            offsets,
            total,
            gaps,
        }
    }

    /// (property, atom within it) of a joint atom below `total`.
    fn locate(&self, atom: usize) -> (usize, usize) {
        let p = self.offsets.partition_point(|&o| o <= atom) - 1;
        (p, atom - self.offsets[p])
    }
}

impl Spec for Joint<'_> {
    fn name(&self) -> String {
        "tube".into()
    }
    fn formula(&self) -> String {
        "true".into()
    }
    fn atoms(&self) -> usize {
        self.total + self.gaps
    }
    fn atom_value<D: Domain>(&self, m: &Model, atom: usize, outputs: &[D]) -> D {
        if atom >= self.total {
            return step::gap(m, outputs, atom - self.total);
        }
        let (p, a) = self.locate(atom);
        self.properties[p].atom_value(a, m, outputs)
    }
    // The table only records enclosures; nothing is decided on the joint spec.
    fn check(&self, _tube: &Tube) -> Check {
        Check {
            truth: platoon_model::property::Truth::Unknown,
            critical: None,
            minimize: true,
            margin: f64::NEG_INFINITY,
        }
    }
    fn violated_at(&self, _trace: &Tube) -> Option<usize> {
        None
    }
    fn vehicles(&self, _atom: usize, _m: &Model) -> Option<(usize, usize)> {
        None
    }
}

/// NaN bounds say nothing: they widen to the whole line.
fn bound(lo: f64, hi: f64) -> (f64, f64) {
    (
        if lo.is_nan() { f64::NEG_INFINITY } else { lo },
        if hi.is_nan() { f64::INFINITY } else { hi },
    )
}

impl TubeTable {
    /// Encloses every run of `model`'s box with `opts.method`.
    pub fn compute(
        model: &Model,
        properties: &[&Property],
        opts: &VerifyOptions,
    ) -> Result<TubeTable, ReachError> {
        let roots = root_boxes(model)?;
        let shapes = shape_table(model);
        let joint = Joint::new(properties, model.cars.len());
        let n_out = model.layout.outputs();
        let mut columns: Vec<String> = (0..n_out).map(|o| model.output_name(o)).collect();
        columns.extend((1..=model.cars.len()).map(|i| format!("gap.car{i}")));
        let mut atoms = Vec::new();
        for p in properties {
            for a in p.atoms() {
                columns.push(format!("atom{}", atoms.len()));
                atoms.push(AtomColumn::new(p, a, model));
            }
        }
        let width = columns.len();
        let rows = model.steps + 1;
        let one = |fp: Flowpipe| -> (Vec<f64>, Vec<f64>) {
            let mut lo = Vec::with_capacity(rows * width);
            let mut hi = Vec::with_capacity(rows * width);
            for k in 0..rows.min(fp.atoms.steps()) {
                let mut push = |(l, h): (f64, f64)| {
                    let (l, h) = bound(l, h);
                    lo.push(l);
                    hi.push(h);
                };
                for o in 0..n_out {
                    push(fp.output(k, o));
                }
                for i in 0..joint.gaps {
                    push(fp.atoms.get(k, joint.total + i));
                }
                for a in 0..joint.total {
                    push(fp.atoms.get(k, a));
                }
            }
            // Steps a run did not reach are unknown.
            lo.resize(rows * width, f64::NEG_INFINITY);
            hi.resize(rows * width, f64::INFINITY);
            (lo, hi)
        };
        let ro = RunOptions {
            record_outputs: true,
            capture: Capture::None,
        };
        let hull = roots
            .par_iter()
            .map(|b| {
                let mb = b.apply(model);
                one(opts
                    .method
                    .flowpipe(&Problem::new(&mb, &joint, &shapes), ro))
            })
            .reduce_with(|(mut lo, mut hi), (l2, h2)| {
                for (a, b) in lo.iter_mut().zip(l2) {
                    *a = a.min(b);
                }
                for (a, b) in hi.iter_mut().zip(h2) {
                    *a = a.max(b);
                }
                (lo, hi)
            });
        let (lo, hi) = hull.ok_or(ReachError::Internal("the parameter box has no start"))?;
        Ok(TubeTable {
            columns,
            outputs: n_out,
            gaps: model.cars.len(),
            atoms,
            times: (0..rows).map(|k| model.time(k)).collect(),
            lo,
            hi,
            domain: opts.method.name(),
            runs: roots.len(),
        })
    }

    pub fn steps(&self) -> usize {
        self.times.len()
    }

    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    #[inline]
    pub fn get(&self, k: usize, c: usize) -> (f64, f64) {
        let i = k * self.columns.len() + c;
        (self.lo[i], self.hi[i])
    }

    /// The bounds of column `c` at every step.
    pub fn series(&self, c: usize) -> (Vec<f64>, Vec<f64>) {
        (0..self.steps()).map(|k| self.get(k, c)).unzip()
    }

    /// The first value of a simulated trace (of a point of `m`'s box) outside
    /// the enclosure, comparing every column the two share. When `m` assumes
    /// stealth the enclosure covers a run up to its first alarm only, and so
    /// does the comparison.
    pub fn first_outside(&self, m: &Model, trace: &Trace) -> Option<Outside> {
        let outputs = m.layout.outputs();
        let covered = (0..trace.rows())
            .find(|&r| {
                let row = trace.row(r);
                row.len() > outputs && alarmed_under_stealth(m, &row[1..1 + outputs])
            })
            .unwrap_or(trace.rows());
        let shared: Vec<(usize, usize)> = self
            .columns
            .iter()
            .enumerate()
            .filter_map(|(c, name)| trace.column_index(name).map(|t| (c, t)))
            .collect();
        for r in 0..covered.min(self.steps()) {
            let row = trace.row(r);
            for &(c, t) in &shared {
                let (lo, hi) = self.get(r, c);
                let v = row[t];
                if !(lo <= v && v <= hi) {
                    return Some(Outside {
                        step: r,
                        column: self.columns[c].clone(),
                        value: v,
                        lo,
                        hi,
                    });
                }
            }
        }
        None
    }

    /// CSV: `#` comment lines (`preamble`, then what each atom column means),
    /// a header `time,<signal>.lo,<signal>.hi,...`, one row per step. Numbers use
    /// the shortest round-trip form; unbounded sides are `-inf`/`inf`.
    pub fn write_csv(&self, preamble: &[String], w: &mut dyn Write) -> io::Result<()> {
        for line in preamble {
            for l in line.lines() {
                writeln!(w, "# {l}")?;
            }
        }
        for (i, a) in self.atoms.iter().enumerate() {
            writeln!(
                w,
                "# atom{i} (property {}): {}  <=>  e {} 0, the columns enclosing e = {}",
                a.property,
                a.text,
                if a.strict { ">" } else { ">=" },
                a.expression
            )?;
        }
        let mut header = String::from("time");
        for c in &self.columns {
            let c = csv_name(c);
            let _ = write!(header, ",{c}.lo,{c}.hi");
        }
        writeln!(w, "{header}")?;
        let mut line = String::new();
        for k in 0..self.steps() {
            line.clear();
            let _ = write!(line, "{}", self.times[k]);
            for c in 0..self.columns.len() {
                let (lo, hi) = self.get(k, c);
                let _ = write!(line, ",{lo},{hi}");
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    }
}

/// A column name safe in a CSV header (names come from the scenario).
fn csv_name(s: &str) -> String {
    s.chars()
        .map(|c| {
            if matches!(c, ',' | '"' | '\n' | '\r') {
                '_'
            } else {
                c
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::speed_plus_permanent as model;
    use platoon_model::property::resolve;

    #[test]
    fn table_encloses_simulations_of_the_box() {
        let m = model(&[("T", "20"), ("attack1.value", "[0, 14]")]);
        let p = resolve("safe-distance", &m).unwrap();
        let t = TubeTable::compute(&m, &[&p], &VerifyOptions::default()).unwrap();
        assert_eq!(t.steps(), m.steps + 1);
        assert_eq!(t.columns.len(), m.layout.len() + 3 + p.atoms().len());
        assert_eq!(t.atoms.len(), 3);
        for v in [0.0, 3.5, 14.0] {
            let mut c = m.clone();
            c.set_param(
                platoon_model::ParamId::AttackValue(0),
                platoon_model::Param::Point(v),
            );
            let (trace, _) = platoon_sim::record(&c, false).unwrap();
            assert_eq!(t.first_outside(&c, &trace), None, "value {v}");
        }
        // The enclosure is not trivially wide: the gap of car1 stays within metres.
        let g = t.column("gap.car1").unwrap();
        let (lo, hi) = t.get(200, g);
        assert!(hi - lo < 50.0 && hi - lo > 0.0, "{lo} {hi}");
    }

    #[test]
    fn uncertain_starts_are_hulled() {
        let m = model(&[("T", "20"), ("attack1.attack_time", "[10, 10.5]")]);
        let p = resolve("no-collision", &m).unwrap();
        let t = TubeTable::compute(&m, &[&p], &VerifyOptions::default()).unwrap();
        assert_eq!(t.runs, 6);
        for s in ["10", "10.3", "10.5"] {
            let c = model(&[("T", "20"), ("attack1.attack_time", s)]);
            let (trace, _) = platoon_sim::record(&c, false).unwrap();
            assert_eq!(t.first_outside(&c, &trace), None, "start {s}");
        }
    }

    #[test]
    fn csv_has_two_columns_per_signal() {
        let m = model(&[("T", "12")]);
        let p = resolve("no-collision", &m).unwrap();
        let t = TubeTable::compute(&m, &[&p], &VerifyOptions::default()).unwrap();
        let mut out = Vec::new();
        t.write_csv(&["hello".into()], &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let mut lines = text.lines().filter(|l| !l.starts_with('#'));
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header.len(), 1 + 2 * t.columns.len());
        assert_eq!(header[1], "leader.x.lo");
        assert_eq!(lines.count(), m.steps + 1);
        assert!(text.starts_with("# hello\n"));
        assert!(text.contains("# atom0 (property no-collision): gap.car1 > 0  <=>  e > 0, the columns enclosing e = leader.x - car1.x - 4"), "{text}");
    }
}
