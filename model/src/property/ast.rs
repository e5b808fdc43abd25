//! The syntax tree of a property, and a printer whose output parses back to
//! the same tree.

use core::fmt;

/// A 1-based character column in the formula text, kept for error messages.
///
/// Positions take no part in equality, so a formula equals its reprint.
#[derive(Clone, Copy, Debug, Default)]
pub struct Pos(pub usize);

impl PartialEq for Pos {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// `coef * signal`, where `signal` is the name as written (`gap.car2`, `car1.v`).
#[derive(Clone, Debug, PartialEq)]
pub struct Term {
    pub coef: f64,
    pub signal: String,
    pub pos: Pos,
}

/// `Σ coef * signal + constant`, folded at parse time: one term per signal, in
/// order of first appearance, and one constant.
#[derive(Clone, Debug, PartialEq)]
pub struct Linear {
    pub terms: Vec<Term>,
    pub constant: f64,
}

/// One side of a comparison: a linear expression or `abs` of one.
#[derive(Clone, Debug, PartialEq)]
pub enum Side {
    Lin(Linear),
    Abs(Linear),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CmpOp {
    Gt,
    Ge,
    Lt,
    Le,
}

impl CmpOp {
    pub fn symbol(self) -> &'static str {
        match self {
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
        }
    }

    /// The operator of the same comparison written the other way round (`a < b` = `b > a`).
    pub fn flipped(self) -> CmpOp {
        match self {
            CmpOp::Gt => CmpOp::Lt,
            CmpOp::Ge => CmpOp::Le,
            CmpOp::Lt => CmpOp::Gt,
            CmpOp::Le => CmpOp::Ge,
        }
    }
}

/// `lhs op rhs`; at most one side is an `abs`.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    pub lhs: Side,
    pub op: CmpOp,
    pub rhs: Side,
    pub pos: Pos,
}

/// Time bounds `[from, to]` in seconds, relative to the current step; `to = None`
/// (written `[from,]`) lasts to the end of the run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    pub from: f64,
    pub to: Option<f64>,
    pub pos: Pos,
}

/// A property formula. `And`/`Or` hold at least two operands: a chain
/// `a and b and c` is one node, a parenthesised operand stays nested.
#[derive(Clone, Debug, PartialEq)]
pub enum Formula {
    True,
    False,
    Cmp(Comparison),
    /// A built-in or named property.
    Name(String, Pos),
    Not(Box<Formula>),
    And(Vec<Formula>),
    Or(Vec<Formula>),
    Implies(Box<Formula>, Box<Formula>),
    /// `None` = the whole run (from the current step to the end).
    Always(Option<Window>, Box<Formula>),
    Eventually(Option<Window>, Box<Formula>),
}

/// Shortest text that reads back as the same f64 (no exponent for ordinary
/// magnitudes, so `0.5` stays `0.5`).
pub fn fmt_num(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

impl fmt::Display for Linear {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, t) in self.terms.iter().enumerate() {
            let neg = t.coef.is_sign_negative();
            let mag = t.coef.abs();
            if i == 0 {
                if neg {
                    f.write_str("-")?;
                }
            } else {
                f.write_str(if neg { " - " } else { " + " })?;
            }
            if mag != 1.0 {
                write!(f, "{}*", fmt_num(mag))?;
            }
            f.write_str(&t.signal)?;
        }
        if self.terms.is_empty() {
            f.write_str(&fmt_num(self.constant))?;
        } else if self.constant != 0.0 {
            let sign = if self.constant < 0.0 { " - " } else { " + " };
            write!(f, "{sign}{}", fmt_num(self.constant.abs()))?;
        }
        Ok(())
    }
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Side::Lin(l) => write!(f, "{l}"),
            Side::Abs(l) => write!(f, "abs({l})"),
        }
    }
}

impl fmt::Display for Comparison {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {} {}", self.lhs, self.op.symbol(), self.rhs)
    }
}

impl fmt::Display for Window {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.to {
            Some(to) => write!(f, "[{}, {}]", fmt_num(self.from), fmt_num(to)),
            None => write!(f, "[{},]", fmt_num(self.from)),
        }
    }
}

impl Formula {
    /// Binds less tightly than a prefix operator's operand.
    fn is_binary(&self) -> bool {
        matches!(
            self,
            Formula::And(_) | Formula::Or(_) | Formula::Implies(..)
        )
    }

    fn fmt_operand(&self, f: &mut fmt::Formatter<'_>, parens: bool) -> fmt::Result {
        if parens {
            write!(f, "({self})")
        } else {
            write!(f, "{self}")
        }
    }

    fn fmt_prefix(
        f: &mut fmt::Formatter<'_>,
        op: &str,
        w: &Option<Window>,
        body: &Formula,
    ) -> fmt::Result {
        f.write_str(op)?;
        if let Some(w) = w {
            write!(f, "{w}")?;
        }
        f.write_str(" ")?;
        // Comparisons are parenthesised for the reader: `not (x > 0)`, not `not x > 0`.
        body.fmt_operand(f, body.is_binary() || matches!(body, Formula::Cmp(_)))
    }
}

impl fmt::Display for Formula {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Formula::True => f.write_str("true"),
            Formula::False => f.write_str("false"),
            Formula::Cmp(c) => write!(f, "{c}"),
            Formula::Name(n, _) => f.write_str(n),
            Formula::Not(b) => Formula::fmt_prefix(f, "not", &None, b),
            Formula::Always(w, b) => Formula::fmt_prefix(f, "always", w, b),
            Formula::Eventually(w, b) => Formula::fmt_prefix(f, "eventually", w, b),
            Formula::And(cs) => {
                for (i, c) in cs.iter().enumerate() {
                    if i > 0 {
                        f.write_str(" and ")?;
                    }
                    c.fmt_operand(f, c.is_binary())?;
                }
                Ok(())
            }
            Formula::Or(cs) => {
                for (i, c) in cs.iter().enumerate() {
                    if i > 0 {
                        f.write_str(" or ")?;
                    }
                    c.fmt_operand(f, matches!(c, Formula::Or(_) | Formula::Implies(..)))?;
                }
                Ok(())
            }
            Formula::Implies(a, b) => {
                a.fmt_operand(f, matches!(**a, Formula::Implies(..)))?;
                f.write_str(" implies ")?;
                b.fmt_operand(f, false)
            }
        }
    }
}
