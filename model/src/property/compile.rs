//! Resolution of names and signals against a [`Model`], and compilation of a
//! formula into atoms over output indices plus a negation-free operator tree.

use super::ast::*;
use super::parse::{parse, PropertyError};
use crate::domain::Domain;
use crate::error::did_you_mean;
use crate::model::{Layout, Model, PropertySource};

/// Tolerance, in steps, against representation noise when time bounds become steps.
pub const STEP_TOLERANCE: f64 = 1e-9;

/// The built-in properties: name and meaning.
pub const BUILTINS: [(&str, &str); 4] = [
    (
        "no-collision",
        "always: every bumper gap is positive (gap.carN > 0 for every N)",
    ),
    (
        "authors-accident",
        "always: every x_prec - x > 0 (headway.carN > 0, the authors' Accident.py metric, lengths ignored)",
    ),
    (
        "safe-distance",
        "always: every gap is at least half a second of the car's own speed (gap.carN - 0.5*carN.v >= 0)",
    ),
    (
        "platoon-intact",
        "over the final broken.window seconds every spacing error is within broken.tolerance (always[T-window, T] abs(spacing.carN) <= tolerance)",
    ),
];

/// A linear inequality `Σ c_i * outputs[s_i] + constant (> | >=) 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct Atom {
    terms: Vec<(f64, usize)>,
    constant: f64,
    strict: bool,
    text: String,
    /// Evaluation plan: `(plus, minus, scale)` differences first (one `sub` each),
    /// then the constant, then the remaining single terms.
    pairs: Vec<(usize, usize, f64)>,
    singles: Vec<(f64, usize)>,
}

impl Atom {
    fn new(terms: Vec<(f64, usize)>, constant: f64, strict: bool, text: String) -> Atom {
        let mut used = vec![false; terms.len()];
        let mut pairs = Vec::new();
        let mut singles = Vec::new();
        for i in 0..terms.len() {
            if used[i] {
                continue;
            }
            used[i] = true;
            let (c, s) = terms[i];
            let partner = (i + 1..terms.len()).find(|&j| !used[j] && terms[j].0 == -c);
            match partner {
                Some(j) => {
                    used[j] = true;
                    let (plus, minus) = if c > 0.0 {
                        (s, terms[j].1)
                    } else {
                        (terms[j].1, s)
                    };
                    pairs.push((plus, minus, c.abs()));
                }
                None => singles.push((c, s)),
            }
        }
        Atom {
            terms,
            constant,
            strict,
            text,
            pairs,
            singles,
        }
    }

    /// `(coefficient, output index)` of every signal, one per output, none zero.
    pub fn terms(&self) -> &[(f64, usize)] {
        &self.terms
    }

    pub fn constant(&self) -> f64 {
        self.constant
    }

    /// `> 0` (true) or `>= 0` (false).
    pub fn strict(&self) -> bool {
        self.strict
    }

    /// The inequality as written in the formula (an `abs` contributes two atoms).
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The atom's expression on one step's outputs, with Domain operations only:
    /// `x_prec - x` is one `sub`, then the constant is added, exactly as
    /// [`crate::step::gap`] computes it.
    pub fn value<D: Domain>(&self, outputs: &[D]) -> D {
        let scaled = |c: f64, s: usize| {
            if c == 1.0 {
                outputs[s].clone()
            } else {
                outputs[s].clone().scale(c)
            }
        };
        let mut acc: Option<D> = None;
        for &(p, n, c) in &self.pairs {
            let d = outputs[p].sub(&outputs[n]);
            let d = if c == 1.0 { d } else { d.scale(c) };
            acc = Some(match acc {
                None => d,
                Some(a) => a.add(&d),
            });
        }
        let mut singles = self.singles.iter();
        if acc.is_none() {
            acc = singles.next().map(|&(c, s)| scaled(c, s));
        }
        let Some(mut acc) = acc else {
            return D::constant(self.constant);
        };
        if self.constant != 0.0 {
            acc = acc.add_const(self.constant);
        }
        for &(c, s) in singles {
            acc = acc.axpy(c, &outputs[s]);
        }
        acc
    }
}

/// The compiled operator tree: negations pushed to the leaves.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Node {
    Const(bool),
    /// An atom, or its negation when `positive` is false.
    Leaf {
        atom: usize,
        positive: bool,
    },
    And(Vec<usize>),
    Or(Vec<usize>),
    /// Window `[k + a, k + b]` in steps; `b = None` to the end.
    Always {
        a: usize,
        b: Option<usize>,
        body: usize,
    },
    Eventually {
        a: usize,
        b: Option<usize>,
        body: usize,
    },
}

/// A formula compiled against a model: atoms over output indices and the
/// operator tree over them, with time bounds as step windows.
#[derive(Clone, Debug)]
pub struct Property {
    name: Option<String>,
    text: String,
    formula: Formula,
    pub(crate) atoms: Vec<Atom>,
    /// Children before parents; the root is last.
    pub(crate) nodes: Vec<Node>,
    pub(crate) h: f64,
    pub(crate) steps: usize,
    outputs: usize,
    cut: Vec<PropertyError>,
}

impl Property {
    /// The built-in or scenario name it was resolved from; `None` for an inline formula.
    pub fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    /// The formula text (for a built-in, its expansion for this model).
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The parsed formula (named references unexpanded).
    pub fn formula(&self) -> &Formula {
        &self.formula
    }

    pub fn atoms(&self) -> &[Atom] {
        &self.atoms
    }

    /// Windows that reach past the horizon and are cut there, located like
    /// errors (`always[0, 1000]` on a 100 s run). The semantics cuts them; a
    /// caller that takes formulas from users should refuse them.
    pub fn cut_windows(&self) -> &[PropertyError] {
        &self.cut
    }

    /// Steps of the run the windows were compiled for (the model's `steps`).
    pub fn steps(&self) -> usize {
        self.steps
    }

    pub fn h(&self) -> f64 {
        self.h
    }

    /// The value of atom `atom`'s expression on one step's outputs (see [`Atom::value`]).
    pub fn atom_value<D: Domain>(&self, atom: usize, m: &Model, outputs: &[D]) -> D {
        // A run's whole state, or a trace row (the outputs without history).
        debug_assert!((m.layout.outputs()..=m.layout.len()).contains(&outputs.len()));
        debug_assert!(outputs.len() >= self.outputs);
        self.atoms[atom].value(outputs)
    }

    /// Every atom's value on one step's outputs.
    pub fn atom_values<D: Domain>(&self, m: &Model, outputs: &[D]) -> Vec<D> {
        (0..self.atoms.len())
            .map(|a| self.atom_value(a, m, outputs))
            .collect()
    }

    /// The property as an invariant, when it is one: `always` (over a window
    /// from the run's start, or the whole run) of one atom or a conjunction of
    /// atoms. Its robustness on a run is then the smallest value of those atoms
    /// over the window's steps, which is what a worst case brackets.
    pub fn invariant(&self) -> Option<Invariant> {
        let Some(Node::Always { a, b, body }) = self.nodes.last() else {
            return None;
        };
        let mut atoms = Vec::new();
        self.conjoined_atoms(*body, &mut atoms)?;
        Some(Invariant {
            atoms,
            first: *a,
            last: b.unwrap_or(self.steps).min(self.steps),
        })
    }

    /// Whether the property is `always` over the whole run (from step 0 to
    /// the last) of a propositional body (atoms, their negations, `and`,
    /// `or`, constants; no temporal operator inside). Its truth at every
    /// instant then follows from the body's three-valued truth on bounds that
    /// hold over each instant (dense-time verdicts, `reach::linear::dense`).
    pub fn is_global_invariant(&self) -> bool {
        let Some(Node::Always { a: 0, b, body }) = self.nodes.last() else {
            return false;
        };
        b.is_none_or(|b| b >= self.steps) && self.propositional(*body)
    }

    fn propositional(&self, n: usize) -> bool {
        match &self.nodes[n] {
            Node::Const(_) | Node::Leaf { .. } => true,
            Node::And(cs) | Node::Or(cs) => cs.iter().all(|&c| self.propositional(c)),
            Node::Always { .. } | Node::Eventually { .. } => false,
        }
    }

    /// The atoms of node `n` when it is an atom or a conjunction of them
    /// (nested, as `abs(x) <= c` compiles), else `None`.
    fn conjoined_atoms(&self, n: usize, atoms: &mut Vec<usize>) -> Option<()> {
        match &self.nodes[n] {
            Node::Leaf {
                atom,
                positive: true,
            } => atoms.push(*atom),
            Node::And(cs) => {
                for &c in cs {
                    self.conjoined_atoms(c, atoms)?;
                }
            }
            _ => return None,
        }
        Some(())
    }

    /// Name and formula for reports: `no-collision: always (...)`.
    pub fn describe(&self) -> String {
        match &self.name {
            Some(n) if *n != self.text => format!("{n}: {}", self.text),
            _ => self.text.clone(),
        }
    }
}

/// `always[first, last] (atom and atom ...)` in steps: see [`Property::invariant`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Invariant {
    pub atoms: Vec<usize>,
    pub first: usize,
    pub last: usize,
}

/// The built-in `name` expanded for model `m`, if `name` is a built-in.
pub fn builtin(name: &str, m: &Model) -> Option<Formula> {
    let n = m.cars.len();
    let sig = |s: String, coef: f64| Term {
        coef,
        signal: s,
        pos: Pos(0),
    };
    let cmp = |lhs: Side, op: CmpOp, c: f64| {
        Formula::Cmp(Comparison {
            lhs,
            op,
            rhs: Side::Lin(Linear {
                terms: vec![],
                constant: c,
            }),
            pos: Pos(0),
        })
    };
    let lin = |terms: Vec<Term>| Linear {
        terms,
        constant: 0.0,
    };
    let all = |f: &dyn Fn(usize) -> Formula| {
        let mut cs: Vec<Formula> = (1..=n).map(f).collect();
        if cs.len() == 1 {
            cs.pop().unwrap_or(Formula::True)
        } else {
            Formula::And(cs)
        }
    };
    let body = match name {
        "no-collision" => all(&|i| {
            cmp(
                Side::Lin(lin(vec![sig(format!("gap.car{i}"), 1.0)])),
                CmpOp::Gt,
                0.0,
            )
        }),
        "authors-accident" => all(&|i| {
            cmp(
                Side::Lin(lin(vec![sig(format!("headway.car{i}"), 1.0)])),
                CmpOp::Gt,
                0.0,
            )
        }),
        "safe-distance" => all(&|i| {
            cmp(
                Side::Lin(lin(vec![
                    sig(format!("gap.car{i}"), 1.0),
                    sig(format!("car{i}.v"), -0.5),
                ])),
                CmpOp::Ge,
                0.0,
            )
        }),
        "platoon-intact" => {
            let tol = m.broken.tolerance;
            let body = all(&|i| {
                cmp(
                    Side::Abs(lin(vec![sig(format!("spacing.car{i}"), 1.0)])),
                    CmpOp::Le,
                    tol,
                )
            });
            let t = m.time(m.steps);
            let w = Window {
                from: (t - m.broken.window).max(0.0),
                to: Some(t),
                pos: Pos(0),
            };
            return Some(Formula::Always(Some(w), Box::new(body)));
        }
        _ => return None,
    };
    Some(Formula::Always(None, Box::new(body)))
}

/// Resolves a built-in name, the name of a scenario `[[property]]`, or a formula.
pub fn resolve(name_or_formula: &str, m: &Model) -> Result<Property, PropertyError> {
    resolve_in(name_or_formula, m, &m.properties)
}

/// Like [`resolve`], with named properties looked up in `library` (e.g. the
/// scenario's properties followed by those of a property file).
/// Built-in names take precedence over library names.
pub fn resolve_in(
    name_or_formula: &str,
    m: &Model,
    library: &[PropertySource],
) -> Result<Property, PropertyError> {
    let key = name_or_formula.trim();
    if let Some(f) = builtin(key, m) {
        let text = f.to_string();
        return compile(Some(key.to_string()), text, f, m, library);
    }
    if let Some(p) = library.iter().find(|p| p.name == key) {
        let f = parse(&p.formula).map_err(|mut e| {
            e.property = Some(p.name.clone());
            e
        })?;
        return compile(Some(p.name.clone()), p.formula.clone(), f, m, library);
    }
    let f = parse(name_or_formula)?;
    compile(None, name_or_formula.to_string(), f, m, library)
}

/// Compiles a formula built in code (its positions, if any, refer to its own `Display`).
pub fn compile_formula(
    formula: &Formula,
    m: &Model,
    library: &[PropertySource],
) -> Result<Property, PropertyError> {
    compile(None, formula.to_string(), formula.clone(), m, library)
}

fn compile(
    name: Option<String>,
    text: String,
    formula: Formula,
    m: &Model,
    library: &[PropertySource],
) -> Result<Property, PropertyError> {
    compile_in(name, text, formula, Scope::Platoon(m), library)
}

fn compile_in(
    name: Option<String>,
    text: String,
    formula: Formula,
    scope: Scope,
    library: &[PropertySource],
) -> Result<Property, PropertyError> {
    let mut c = Compiler {
        scope,
        library,
        atoms: Vec::new(),
        nodes: Vec::new(),
        stack: name.iter().cloned().collect(),
        text: text.clone(),
        prop: name.clone(),
        offset: Some(0.0),
        cut: Vec::new(),
    };
    c.compile(&formula, true)?;
    Ok(Property {
        name,
        text,
        formula,
        atoms: c.atoms,
        nodes: c.nodes,
        h: scope.h(),
        steps: scope.steps(),
        outputs: scope.outputs(),
        cut: c.cut,
    })
}

/// A linear expression over output indices.
#[derive(Clone, Debug, Default)]
struct OutLin {
    terms: Vec<(f64, usize)>,
    constant: f64,
}

impl OutLin {
    fn add(&mut self, c: f64, rhs: &OutLin) {
        for &(k, o) in &rhs.terms {
            match self.terms.iter_mut().find(|t| t.1 == o) {
                Some(t) => t.0 += c * k,
                None => self.terms.push((c * k, o)),
            }
        }
        self.constant += c * rhs.constant;
    }
}

struct Compiler<'a> {
    scope: Scope<'a>,
    library: &'a [PropertySource],
    atoms: Vec<Atom>,
    nodes: Vec<Node>,
    /// Names being expanded, to report cycles.
    stack: Vec<String>,
    /// The text positions refer to, and whose property it is.
    text: String,
    prop: Option<String>,
    /// Latest time (s) at which the formula being compiled is evaluated: the
    /// sum of the enclosing windows' ends; None inside an unbounded window
    /// (`always φ` runs to the end of the trace: windows in it are cut there by design).
    offset: Option<f64>,
    /// Windows cut at the horizon (see [`Property::cut_windows`]).
    cut: Vec<PropertyError>,
}

type Help = (String, Option<String>);

impl Compiler<'_> {
    fn err(&self, pos: Pos, (message, help): Help) -> PropertyError {
        PropertyError {
            formula: self.text.clone(),
            column: pos.0.max(1),
            message,
            help,
            property: self.prop.clone(),
        }
    }

    fn push(&mut self, n: Node) -> usize {
        self.nodes.push(n);
        self.nodes.len() - 1
    }

    fn compile(&mut self, f: &Formula, positive: bool) -> Result<usize, PropertyError> {
        Ok(match f {
            Formula::True => self.push(Node::Const(positive)),
            Formula::False => self.push(Node::Const(!positive)),
            Formula::Not(b) => self.compile(b, !positive)?,
            Formula::And(cs) | Formula::Or(cs) => {
                let ids = cs
                    .iter()
                    .map(|c| self.compile(c, positive))
                    .collect::<Result<Vec<_>, _>>()?;
                if matches!(f, Formula::And(_)) == positive {
                    self.push(Node::And(ids))
                } else {
                    self.push(Node::Or(ids))
                }
            }
            Formula::Implies(a, b) => {
                let a = self.compile(a, !positive)?;
                let b = self.compile(b, positive)?;
                self.push(if positive {
                    Node::Or(vec![a, b])
                } else {
                    Node::And(vec![a, b])
                })
            }
            Formula::Always(w, b) | Formula::Eventually(w, b) => {
                let (a, bb) = self.window(w)?;
                self.note_cut(w);
                let saved = self.offset;
                self.offset = match (self.offset, w) {
                    (Some(o), Some(Window { to: Some(to), .. })) => Some(o + to),
                    _ => None,
                };
                let body = self.compile(b, positive);
                self.offset = saved;
                let body = body?;
                if matches!(f, Formula::Always(..)) == positive {
                    self.push(Node::Always { a, b: bb, body })
                } else {
                    self.push(Node::Eventually { a, b: bb, body })
                }
            }
            Formula::Cmp(c) => self.comparison(c, positive)?,
            Formula::Name(n, pos) => self.reference(n, *pos, positive)?,
        })
    }

    /// Records a window that reaches past the horizon from the latest step it
    /// is evaluated at.
    fn note_cut(&mut self, w: &Option<Window>) {
        let (Some(w), Some(offset)) = (w, self.offset) else {
            return;
        };
        let Some(to) = w.to else { return };
        let horizon = self.scope.horizon();
        let end = offset + to;
        if end <= horizon + STEP_TOLERANCE * self.scope.h() {
            return;
        }
        let within = horizon - offset;
        let message = if offset > 0.0 {
            format!(
                "the window {w}, inside windows that reach {} s, ends at {} s, past the horizon T = {} s (it would be cut there)",
                fmt_num(offset),
                fmt_num(end),
                fmt_num(horizon)
            )
        } else {
            format!(
                "the window {w} ends past the horizon T = {} s (it would be cut there)",
                fmt_num(horizon)
            )
        };
        let help = if within >= w.from {
            format!(
                "end it at {} s at most, e.g. [{}, {}], or lengthen the run (--set T=...)",
                fmt_num(within),
                fmt_num(w.from),
                fmt_num(within)
            )
        } else {
            "the enclosing windows end too late for it; shorten them, or lengthen the run (--set T=...)".to_string()
        };
        let e = self.err(w.pos, (message, Some(help)));
        self.cut.push(e);
    }

    /// A step window `[a, b]`: the grid steps whose time lies in `[from, to]`.
    fn window(&self, w: &Option<Window>) -> Result<(usize, Option<usize>), PropertyError> {
        let Some(w) = w else { return Ok((0, None)) };
        let (h, n) = (self.scope.h(), self.scope.steps() as f64);
        let a = (w.from / h - STEP_TOLERANCE).ceil().max(0.0);
        if a > n {
            return Err(self.err(
                w.pos,
                (
                    format!(
                        "the window {w} starts after the horizon T = {} s",
                        fmt_num(self.scope.horizon())
                    ),
                    Some(
                        "bounds are seconds from the current step; the run has no step that late"
                            .into(),
                    ),
                ),
            ));
        }
        let b = match w.to {
            None => None,
            Some(to) => {
                let b = (to / h + STEP_TOLERANCE).floor();
                if b < a {
                    return Err(self.err(
                        w.pos,
                        (
                            format!("the window {w} contains no step of h = {} s", fmt_num(h)),
                            Some(format!(
                                "steps are at multiples of {} s; widen the window",
                                fmt_num(h)
                            )),
                        ),
                    ));
                }
                Some(b.min(n) as usize)
            }
        };
        Ok((a as usize, b))
    }

    fn reference(&mut self, name: &str, pos: Pos, positive: bool) -> Result<usize, PropertyError> {
        if self.stack.iter().any(|s| s == name) {
            let mut cycle = self.stack.clone();
            cycle.push(name.to_string());
            let from = cycle.iter().position(|s| s == name).unwrap_or(0);
            return Err(self.err(
                pos,
                (
                    format!(
                        "property `{name}` refers to itself: {}",
                        cycle[from..].join(" -> ")
                    ),
                    None,
                ),
            ));
        }
        let builtin = match self.scope {
            Scope::Platoon(m) => builtin(name, m),
            Scope::States(_) => None,
        };
        let (text, formula) = if let Some(f) = builtin {
            (f.to_string(), f)
        } else if let Some(p) = self.library.iter().find(|p| p.name == name) {
            let f = parse(&p.formula).map_err(|mut e| {
                e.property = Some(p.name.clone());
                e
            })?;
            (p.formula.clone(), f)
        } else {
            let names: Vec<&str> = BUILTINS
                .iter()
                .map(|b| b.0)
                .chain(self.library.iter().map(|p| p.name.as_str()))
                .collect();
            let help = match did_you_mean(name, names.iter().copied()) {
                Some(c) => format!("did you mean `{c}`?"),
                None => format!("the properties are: {}", names.join(", ")),
            };
            return Err(self.err(pos, (format!("unknown property `{name}`"), Some(help))));
        };
        let saved_text = std::mem::replace(&mut self.text, text);
        let saved_prop = self.prop.replace(name.to_string());
        self.stack.push(name.to_string());
        let r = self.compile(&formula, positive);
        self.stack.pop();
        self.text = saved_text;
        self.prop = saved_prop;
        r
    }

    fn linear(&self, l: &Linear) -> Result<OutLin, PropertyError> {
        let mut out = OutLin {
            terms: vec![],
            constant: l.constant,
        };
        for t in &l.terms {
            let s = self.signal(&t.signal).map_err(|e| self.err(t.pos, e))?;
            out.add(t.coef, &s);
        }
        Ok(out)
    }

    /// `lhs - rhs (> | >=) 0`, or `rhs - lhs` for `<` and `<=`.
    fn atom(&mut self, lhs: &OutLin, op: CmpOp, rhs: &OutLin, text: String) -> usize {
        let (a, b) = match op {
            CmpOp::Gt | CmpOp::Ge => (lhs, rhs),
            CmpOp::Lt | CmpOp::Le => (rhs, lhs),
        };
        let mut e = OutLin::default();
        e.add(1.0, a);
        e.add(-1.0, b);
        e.terms.retain(|t| t.0 != 0.0);
        let strict = matches!(op, CmpOp::Gt | CmpOp::Lt);
        let atom = Atom::new(e.terms, e.constant, strict, text);
        match self.atoms.iter().position(|x| {
            x.terms == atom.terms && x.constant == atom.constant && x.strict == strict
        }) {
            Some(i) => i,
            None => {
                self.atoms.push(atom);
                self.atoms.len() - 1
            }
        }
    }

    fn comparison(&mut self, c: &Comparison, positive: bool) -> Result<usize, PropertyError> {
        // Put the abs (if any) on the left.
        let (inner, op, other) = match (&c.lhs, &c.rhs) {
            (Side::Abs(l), Side::Lin(r)) => (l, c.op, r),
            (Side::Lin(l), Side::Abs(r)) => (r, c.op.flipped(), l),
            (Side::Lin(l), Side::Lin(r)) => {
                let (a, b) = (self.linear(l)?, self.linear(r)?);
                let atom = self.atom(&a, c.op, &b, c.to_string());
                return Ok(self.push(Node::Leaf { atom, positive }));
            }
            (Side::Abs(_), Side::Abs(_)) => {
                return Err(self.err(
                    c.pos,
                    (
                        "abs(...) on both sides of a comparison is not linear".into(),
                        None,
                    ),
                ))
            }
        };
        let e = self.linear(inner)?;
        let r = self.linear(other)?;
        let mut neg = OutLin::default();
        neg.add(-1.0, &e);
        let neg_ast = Linear {
            terms: inner
                .terms
                .iter()
                .map(|t| Term {
                    coef: -t.coef,
                    ..t.clone()
                })
                .collect(),
            constant: -inner.constant,
        };
        let t1 = format!("{inner} {} {other}", op.symbol());
        let t2 = format!("{neg_ast} {} {other}", op.symbol());
        let a1 = self.atom(&e, op, &r, t1);
        let a2 = self.atom(&neg, op, &r, t2);
        let l1 = self.push(Node::Leaf { atom: a1, positive });
        let l2 = self.push(Node::Leaf { atom: a2, positive });
        // |e| <= r is (e <= r and -e <= r); |e| >= r is (e >= r or -e >= r).
        let conj = matches!(op, CmpOp::Lt | CmpOp::Le);
        Ok(self.push(if conj == positive {
            Node::And(vec![l1, l2])
        } else {
            Node::Or(vec![l1, l2])
        }))
    }

    /// The outputs and constant a signal name stands for.
    fn signal(&self, name: &str) -> Result<OutLin, Help> {
        match self.scope {
            Scope::Platoon(m) => self.platoon_signal(m, name),
            Scope::States(s) => state_signal(s, name),
        }
    }

    fn platoon_signal(&self, m: &Model, name: &str) -> Result<OutLin, Help> {
        let l = m.layout;
        let n = m.cars.len();
        let one = |o: usize| OutLin {
            terms: vec![(1.0, o)],
            constant: 0.0,
        };
        let Some((unit, port)) = name.split_once('.') else {
            return Err(self.unknown(m, name));
        };
        let car = |s: &str, prefix: &str| -> Option<Result<usize, Help>> {
            let digits = s.strip_prefix(prefix)?;
            if digits.is_empty() || !digits.chars().all(|c| c.is_ascii_digit()) {
                return None;
            }
            Some(match digits.parse::<usize>() {
                Ok(0) => Err((
                    format!("there is no {s}: cars are numbered from 1 (car1 follows the leader)"),
                    None,
                )),
                Ok(i) if i <= n => Ok(i - 1),
                _ => Err((
                    format!("there is no {s}: the platoon has {n} followers"),
                    Some(format!("cars are car1 .. car{n}")),
                )),
            })
        };
        let bad_port = |ports: &[&str]| -> Help {
            let help = match did_you_mean(port, ports.iter().copied()) {
                Some(p) => format!("did you mean `{unit}.{p}`?"),
                None => format!("the outputs of {unit} are: {}", ports.join(", ")),
            };
            (format!("`{unit}` has no output `{port}`"), Some(help))
        };
        match unit {
            "leader" => {
                return match port {
                    "x" => Ok(one(Layout::LEADER_X)),
                    "v" => Ok(one(Layout::LEADER_V)),
                    "a" => Ok(one(Layout::LEADER_A)),
                    "u" if l.engine => Ok(one(l.leader_u())),
                    _ if l.engine => Err(bad_port(&["x", "v", "a", "u"])),
                    _ => Err(bad_port(&["x", "v", "a"])),
                }
            }
            "gap" | "spacing" | "headway" => {
                let i = match car(port, "car") {
                    Some(r) => r?,
                    None => {
                        let cands: Vec<String> =
                            (1..=n.min(64)).map(|i| format!("car{i}")).collect();
                        let help = match did_you_mean(port, cands.iter().map(String::as_str)) {
                            Some(c) => format!("did you mean `{unit}.{c}`?"),
                            None => format!("write {unit}.carN, N = 1 .. {n}"),
                        };
                        return Err((format!("`{name}` is not a signal"), Some(help)));
                    }
                };
                if let Some((g, p)) = (unit == "spacing")
                    .then(|| m.caccs[i].ranges.iter().find(|r| r.0.sets_spacing()))
                    .flatten()
                {
                    return Err((
                        format!(
                            "`{name}` subtracts the spacing car{} keeps, and its {} is a range [{}, {}]",
                            i + 1,
                            g.name(),
                            p.lo(),
                            p.hi()
                        ),
                        Some(format!(
                            "use gap.car{} (the bumper gap), or give car{}'s {} a number",
                            i + 1,
                            i + 1,
                            g.name()
                        )),
                    ));
                }
                let mut s = OutLin {
                    terms: vec![(1.0, l.vehicle_x(i)), (-1.0, l.car_x(i))],
                    constant: 0.0,
                };
                s.constant = match unit {
                    "gap" => -m.vehicle_length(i),
                    "spacing" => -m.target_spacing[i],
                    _ => 0.0,
                };
                if unit == "spacing" && m.time_gap[i] != 0.0 {
                    s.terms.push((-m.time_gap[i], l.car_v(i)));
                }
                return Ok(s);
            }
            _ => {}
        }
        if let Some(r) = car(unit, "car") {
            let i = r?;
            return match port {
                "x" => Ok(one(l.car_x(i))),
                "v" => Ok(one(l.car_v(i))),
                "a" if l.engine => Ok(one(l.car_a(i))),
                "u" if l.engine => Ok(one(l.car_u(i))),
                _ if l.engine => Err(bad_port(&["x", "v", "a", "u"])),
                "a" | "accel" => Err((
                    format!("`{unit}` has no output `{port}`"),
                    Some(format!(
                        "the outputs of {unit} are: x, v; its commanded acceleration is cacc{}.accdes",
                        i + 1
                    )),
                )),
                _ => Err(bad_port(&["x", "v"])),
            };
        }
        if let Some(r) = car(unit, "cacc") {
            let i = r?;
            return match port {
                "accdes" => Ok(one(l.accdes(i))),
                _ => Err(bad_port(&["accdes"])),
            };
        }
        if unit == "alarm" {
            return match m.detector_index(port) {
                Some(d) => Ok(one(l.alarm(d))),
                None => Err(self.unknown(m, name)),
            };
        }
        if let Some(d) = m.detector_index(unit) {
            return match crate::detector::DETECTOR_MEMORY
                .iter()
                .position(|&p| p == port)
            {
                Some(n) => Ok(one(l.detector_memory(d, n))),
                None => Err(bad_port(&crate::detector::DETECTOR_MEMORY)),
            };
        }
        if let Some(j) = m.attack_index(unit) {
            return match port {
                "output" => Ok(one(l.attack(j))),
                _ => Err(bad_port(&["output"])),
            };
        }
        Err(self.unknown(m, name))
    }

    fn unknown(&self, m: &Model, name: &str) -> Help {
        let n = m.cars.len();
        let mut cands: Vec<String> = (0..m.layout.outputs())
            .map(|o| m.output_name(o))
            .take(3 + 3 * 64)
            .collect();
        for i in 1..=n.min(64) {
            for u in ["gap", "spacing", "headway"] {
                cands.push(format!("{u}.car{i}"));
            }
        }
        cands.extend(m.attacks.iter().map(|a| format!("{}.output", a.name)));
        cands.extend(m.detectors.iter().map(|d| format!("alarm.{}", d.name)));
        let help = match did_you_mean(name, cands.iter().map(String::as_str)) {
            Some(c) => format!("did you mean `{c}`?"),
            None => {
                let attacks = if m.attacks.is_empty() {
                    String::new()
                } else {
                    let names: Vec<&str> = m.attacks.iter().map(|a| a.name.as_str()).collect();
                    format!(", <attack>.output ({})", names.join(", "))
                };
                format!(
                    "signals are leader.x|v|a, carN.x|v, caccN.accdes, gap.carN, spacing.carN, headway.carN (N = 1 .. {n}){attacks}"
                )
            }
        };
        (format!("unknown signal `{name}`"), Some(help))
    }
}

/// What a formula's signals and windows are resolved against: the platoon's
/// outputs, or the named states of a linear system (`e1`, `de1`, ...).
#[derive(Clone, Copy)]
enum Scope<'a> {
    Platoon(&'a Model),
    States(&'a StateScope<'a>),
}

impl Scope<'_> {
    fn h(&self) -> f64 {
        match self {
            Scope::Platoon(m) => m.h,
            Scope::States(s) => s.h,
        }
    }

    fn steps(&self) -> usize {
        match self {
            Scope::Platoon(m) => m.steps,
            Scope::States(s) => s.steps,
        }
    }

    fn horizon(&self) -> f64 {
        match self {
            Scope::Platoon(m) => m.time(m.steps),
            Scope::States(s) => crate::model::round_time(s.steps as f64 * s.h, s.h),
        }
    }

    fn outputs(&self) -> usize {
        match self {
            Scope::Platoon(m) => m.layout.outputs(),
            Scope::States(s) => s.names.len(),
        }
    }
}

/// The states of a linear system as signals: atom terms index `names`, so an
/// atom's value on a state vector is [`Atom::value`] of that vector.
#[derive(Clone, Copy, Debug)]
pub struct StateScope<'a> {
    pub names: &'a [String],
    pub h: f64,
    pub steps: usize,
}

fn state_signal(s: &StateScope, name: &str) -> Result<OutLin, Help> {
    if let Some(i) = s.names.iter().position(|n| n == name) {
        return Ok(OutLin {
            terms: vec![(1.0, i)],
            constant: 0.0,
        });
    }
    let help = match did_you_mean(name, s.names.iter().map(String::as_str)) {
        Some(c) => format!("did you mean `{c}`?"),
        None => format!("the states are: {}", s.names.join(", ")),
    };
    Err((format!("unknown signal `{name}`"), Some(help)))
}

/// Resolves a formula, or the name of one of `library`, over a linear
/// system's states (there are no built-ins: they speak of cars).
pub fn resolve_states(
    name_or_formula: &str,
    scope: &StateScope,
    library: &[PropertySource],
) -> Result<Property, PropertyError> {
    let key = name_or_formula.trim();
    let scope = Scope::States(scope);
    if let Some(p) = library.iter().find(|p| p.name == key) {
        let f = parse(&p.formula).map_err(|mut e| {
            e.property = Some(p.name.clone());
            e
        })?;
        return compile_in(Some(p.name.clone()), p.formula.clone(), f, scope, library);
    }
    let f = parse(name_or_formula)?;
    compile_in(None, name_or_formula.to_string(), f, scope, library)
}

/// `p` over the stealthy runs only: `(p) or eventually (alarm.a > 0.5 or
/// ...)` over every detector of `m`. A run during which some detector raises
/// its alarm is not stealthy and satisfies it, so a counterexample is a run
/// that violates `p` with every detector silent to the horizon. `None` when
/// the model has no detector (there is nothing to stay below).
pub fn stealthy(
    p: &Property,
    m: &Model,
    library: &[PropertySource],
) -> Option<Result<Property, PropertyError>> {
    if m.detectors.is_empty() {
        return None;
    }
    let alarm = |name: &str| {
        let signal = Linear {
            terms: vec![Term {
                coef: 1.0,
                signal: format!("alarm.{name}"),
                pos: Pos(0),
            }],
            constant: 0.0,
        };
        let half = Linear {
            terms: vec![],
            constant: 0.5,
        };
        Formula::Cmp(Comparison {
            lhs: Side::Lin(signal),
            op: CmpOp::Gt,
            rhs: Side::Lin(half),
            pos: Pos(0),
        })
    };
    let mut alarms: Vec<Formula> = m.detectors.iter().map(|d| alarm(&d.name)).collect();
    let any = match alarms.len() {
        1 => alarms.remove(0),
        _ => Formula::Or(alarms),
    };
    let formula = Formula::Or(vec![
        p.formula.clone(),
        Formula::Eventually(None, Box::new(any)),
    ]);
    let text = formula.to_string();
    let name = p.name.as_ref().map(|n| format!("{n} (stealthy)"));
    Some(compile(name, text, formula, m, library))
}

/// The question "does each of `props` hold on every stealthy run?": the
/// properties restricted to stealthy runs ([`stealthy`]) and the model their
/// analysis runs on (`assume_stealthy`, sound only together with them).
/// `None` when the model has no detector.
pub fn stealthy_question(
    props: &[Property],
    m: &Model,
    library: &[PropertySource],
) -> Option<Result<(Vec<Property>, Model), PropertyError>> {
    if m.detectors.is_empty() {
        return None;
    }
    let wrapped = props
        .iter()
        .filter_map(|p| stealthy(p, m, library))
        .collect::<Result<Vec<_>, _>>();
    let model = Model {
        assume_stealthy: true,
        ..m.clone()
    };
    Some(wrapped.map(|w| (w, model)))
}
