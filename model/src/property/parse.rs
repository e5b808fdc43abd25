//! Lexer and recursive-descent parser for property formulas.
//!
//! Never panics: every input string yields a formula or a [`PropertyError`]
//! pointing at a column. Nesting is bounded ([`MAX_DEPTH`]) so that no input
//! can overflow the stack of the parser, the printer or the compiler.

use super::ast::*;
use core::fmt;

/// Deepest nesting of parentheses and prefix operators accepted.
pub const MAX_DEPTH: usize = 128;

/// A formula that cannot be parsed or compiled, with the column to blame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PropertyError {
    /// The text `column` refers to.
    pub formula: String,
    /// 1-based character column; one past the end for "found the end of the formula".
    pub column: usize,
    pub message: String,
    pub help: Option<String>,
    /// The named property whose formula this is, when the error is inside a reference.
    pub property: Option<String>,
}

impl std::error::Error for PropertyError {}

impl fmt::Display for PropertyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(p) = &self.property {
            write!(f, "in property `{p}`: ")?;
        }
        write!(f, "column {}: {}", self.column, self.message)?;
        // One character per column: newlines and tabs become spaces so the caret lines up.
        let line: String = self
            .formula
            .chars()
            .map(|c| if c.is_whitespace() { ' ' } else { c })
            .collect();
        write!(
            f,
            "\n    {line}\n    {}^",
            " ".repeat(self.column.saturating_sub(1))
        )?;
        if let Some(h) = &self.help {
            write!(f, "\n  help: {h}")?;
        }
        Ok(())
    }
}

impl PropertyError {
    pub fn new(formula: &str, column: usize, message: impl Into<String>) -> Self {
        PropertyError {
            formula: formula.to_string(),
            column,
            message: message.into(),
            help: None,
            property: None,
        }
    }

    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Word(String),
    Dot,
    Plus,
    Minus,
    Star,
    Slash,
    LParen,
    RParen,
    LBracket,
    RBracket,
    Comma,
    Gt,
    Ge,
    Lt,
    Le,
    /// `->` or `=>`, only to explain that implication is written `implies`.
    Arrow(&'static str),
    Eof,
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    /// Character index of the first and one past the last character.
    start: usize,
    end: usize,
    /// The text as written.
    text: String,
}

/// Words that cannot name a property or stand alone as a signal.
pub(crate) const KEYWORDS: [&str; 9] = [
    "not",
    "and",
    "or",
    "implies",
    "always",
    "eventually",
    "true",
    "false",
    "abs",
];

fn is_word_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

fn lex(src: &str) -> Result<Vec<Token>, PropertyError> {
    let chars: Vec<char> = src.chars().collect();
    let n = chars.len();
    let mut toks: Vec<Token> = Vec::new();
    let mut i = 0;
    let err = |at: usize, msg: String| PropertyError::new(src, at + 1, msg);
    while i < n {
        let c = chars[i];
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        let prev_adjacent_word = toks
            .last()
            .is_some_and(|t| t.end == i && matches!(t.tok, Tok::Word(_)));
        let prev_adjacent_dot = toks.last().is_some_and(|t| t.end == i && t.tok == Tok::Dot);
        let tok = if c.is_ascii_alphabetic() || c == '_' || (prev_adjacent_dot && is_word_char(c)) {
            // After `unit.` comes a port: a plain word, so `car1.x-car2.x` is a difference.
            // Elsewhere a word may contain dashes (`no-collision`, `speed-attack.output`).
            i += 1;
            while i < n {
                if is_word_char(chars[i]) {
                    i += 1;
                } else if !prev_adjacent_dot
                    && chars[i] == '-'
                    && i + 1 < n
                    && is_word_char(chars[i + 1])
                {
                    i += 2;
                } else {
                    break;
                }
            }
            Tok::Word(chars[start..i].iter().collect())
        } else if c.is_ascii_digit()
            || (c == '.'
                && !prev_adjacent_word
                && chars.get(i + 1).is_some_and(|d| d.is_ascii_digit()))
        {
            while i < n && chars[i].is_ascii_digit() {
                i += 1;
            }
            if i < n && chars[i] == '.' && chars.get(i + 1).is_some_and(|d| d.is_ascii_digit()) {
                i += 1;
                while i < n && chars[i].is_ascii_digit() {
                    i += 1;
                }
            }
            if i < n && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < n && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < n && chars[j].is_ascii_digit() {
                    while j < n && chars[j].is_ascii_digit() {
                        j += 1;
                    }
                    i = j;
                }
            }
            if i < n && (is_word_char(chars[i]) || chars[i] == '.') {
                let mut j = i;
                while j < n && (is_word_char(chars[j]) || chars[j] == '.') {
                    j += 1;
                }
                let s: String = chars[start..j].iter().collect();
                return Err(err(start, format!("malformed number `{s}`")).with_help(
                    "numbers are written like 4, 0.5 or 1e-3; a product needs `*`, e.g. 2*car1.v",
                ));
            }
            let s: String = chars[start..i].iter().collect();
            match s.parse::<f64>() {
                Ok(x) if x.is_finite() => Tok::Num(x),
                _ => {
                    return Err(err(start, format!("the number `{s}` is too large"))).map_err(|e| {
                        e.with_help("numbers must fit in a 64-bit float (|x| < 1.8e308)")
                    })
                }
            }
        } else {
            let next = chars.get(i + 1).copied();
            let (tok, len) = match (c, next) {
                ('.', _) => (Tok::Dot, 1),
                ('+', _) => (Tok::Plus, 1),
                ('-', Some('>')) => (Tok::Arrow("->"), 2),
                ('=', Some('>')) => (Tok::Arrow("=>"), 2),
                ('-', _) => (Tok::Minus, 1),
                ('*', _) => (Tok::Star, 1),
                ('/', _) => (Tok::Slash, 1),
                ('(', _) => (Tok::LParen, 1),
                (')', _) => (Tok::RParen, 1),
                ('[', _) => (Tok::LBracket, 1),
                (']', _) => (Tok::RBracket, 1),
                (',', _) => (Tok::Comma, 1),
                ('>', Some('=')) => (Tok::Ge, 2),
                ('<', Some('=')) => (Tok::Le, 2),
                ('>', _) => (Tok::Gt, 1),
                ('<', _) => (Tok::Lt, 1),
                ('=', _) | ('!', Some('=')) => {
                    let op = if next == Some('=') {
                        format!("{c}=")
                    } else {
                        "=".into()
                    };
                    return Err(err(start, format!("`{op}` is not a comparison operator")).with_help(
                        "compare with <, <=, > or >=; equality of real signals is not robust: write abs(e) <= tolerance",
                    ));
                }
                _ => {
                    let hint = match c {
                        '&' => Some("and"),
                        '|' => Some("or"),
                        '!' | '~' | '¬' => Some("not"),
                        '∧' => Some("and"),
                        '∨' => Some("or"),
                        '→' | '⇒' => Some("implies"),
                        '≤' => Some("<="),
                        '≥' => Some(">="),
                        '□' => Some("always"),
                        '◇' => Some("eventually"),
                        _ => None,
                    };
                    let e = err(start, format!("unexpected character `{c}`"));
                    return Err(match hint {
                        Some(h) => e.with_help(format!("write `{h}`")),
                        None => e,
                    });
                }
            };
            i += len;
            tok
        };
        toks.push(Token {
            tok,
            start,
            end: i,
            text: chars[start..i].iter().collect(),
        });
    }
    toks.push(Token {
        tok: Tok::Eof,
        start: n,
        end: n,
        text: String::new(),
    });
    Ok(toks)
}

/// Parses a formula (syntax only: signals and names are checked when compiling).
pub fn parse(src: &str) -> Result<Formula, PropertyError> {
    let toks = lex(src)?;
    if toks.len() == 1 {
        return Err(PropertyError::new(src, 1, "the formula is empty")
            .with_help("write e.g. `always gap.car2 > 0` or a built-in such as `no-collision`"));
    }
    let mut p = Parser {
        src,
        toks,
        at: 0,
        depth: 0,
    };
    let f = p.formula()?;
    let t = p.peek();
    if t.tok != Tok::Eof {
        return Err(p.expected_connective(&f));
    }
    Ok(f)
}

struct Parser<'s> {
    src: &'s str,
    toks: Vec<Token>,
    at: usize,
    depth: usize,
}

fn describe(t: &Token) -> String {
    match &t.tok {
        Tok::Eof => "the end of the formula".into(),
        Tok::Num(_) => format!("the number `{}`", t.text),
        _ => format!("`{}`", t.text),
    }
}

fn is_cmp(t: &Tok) -> bool {
    matches!(t, Tok::Gt | Tok::Ge | Tok::Lt | Tok::Le)
}

fn is_arith(t: &Tok) -> bool {
    matches!(t, Tok::Plus | Tok::Minus | Tok::Star | Tok::Slash)
}

impl<'s> Parser<'s> {
    fn peek(&self) -> &Token {
        &self.toks[self.at]
    }

    fn peek_at(&self, k: usize) -> &Token {
        &self.toks[(self.at + k).min(self.toks.len() - 1)]
    }

    fn bump(&mut self) -> Token {
        let t = self.toks[self.at].clone();
        if self.at + 1 < self.toks.len() {
            self.at += 1;
        }
        t
    }

    fn col(t: &Token) -> usize {
        t.start + 1
    }

    fn err(&self, t: &Token, msg: impl Into<String>) -> PropertyError {
        PropertyError::new(self.src, Self::col(t), msg)
    }

    fn is_keyword(&self, k: usize, kw: &str) -> bool {
        let t = self.peek_at(k);
        matches!(&t.tok, Tok::Word(w) if w == kw) && !self.dot_follows(k)
    }

    /// Whether token `k` ahead is a word immediately followed by `.` (so a signal's unit).
    fn dot_follows(&self, k: usize) -> bool {
        let t = self.peek_at(k);
        let d = self.peek_at(k + 1);
        d.tok == Tok::Dot && d.start == t.end
    }

    /// One more level of nesting, opened by token `at`.
    fn enter(&mut self, at: &Token) -> Result<(), PropertyError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self
                .err(
                    at,
                    format!("the formula nests deeper than {MAX_DEPTH} levels"),
                )
                .with_help("split it into named [[property]] entries that refer to each other"));
        }
        Ok(())
    }

    fn leave(&mut self) {
        self.depth -= 1;
    }

    fn formula(&mut self) -> Result<Formula, PropertyError> {
        // implies is right-associative: a implies b implies c = a implies (b implies c).
        let mut chain = vec![self.or()?];
        while self.is_keyword(0, "implies") {
            let t = self.bump();
            self.enter(&t)?;
            chain.push(self.or()?);
        }
        let n = chain.len();
        let mut f = chain.pop().unwrap_or(Formula::True);
        while let Some(a) = chain.pop() {
            f = Formula::Implies(Box::new(a), Box::new(f));
        }
        for _ in 1..n {
            self.leave();
        }
        Ok(f)
    }

    fn or(&mut self) -> Result<Formula, PropertyError> {
        let mut cs = vec![self.and()?];
        while self.is_keyword(0, "or") {
            self.bump();
            cs.push(self.and()?);
        }
        Ok(if cs.len() == 1 {
            cs.pop().unwrap_or(Formula::True)
        } else {
            Formula::Or(cs)
        })
    }

    fn and(&mut self) -> Result<Formula, PropertyError> {
        let mut cs = vec![self.unary()?];
        while self.is_keyword(0, "and") {
            self.bump();
            cs.push(self.unary()?);
        }
        Ok(if cs.len() == 1 {
            cs.pop().unwrap_or(Formula::True)
        } else {
            Formula::And(cs)
        })
    }

    fn unary(&mut self) -> Result<Formula, PropertyError> {
        for (kw, temporal) in [("not", false), ("always", true), ("eventually", true)] {
            if self.is_keyword(0, kw) {
                let t = self.bump();
                self.enter(&t)?;
                let w = if temporal && self.peek().tok == Tok::LBracket {
                    Some(self.window()?)
                } else {
                    None
                };
                let body = Box::new(self.unary()?);
                self.leave();
                return Ok(match kw {
                    "not" => Formula::Not(body),
                    "always" => Formula::Always(w, body),
                    _ => Formula::Eventually(w, body),
                });
            }
        }
        self.primary()
    }

    fn window(&mut self) -> Result<Window, PropertyError> {
        let open = self.bump();
        let pos = Pos(Self::col(&open));
        let from = self.bound(true)?;
        let t = self.peek().clone();
        if t.tok != Tok::Comma {
            return Err(self
                .err(
                    &t,
                    format!(
                        "expected `,` after the window's start, found {}",
                        describe(&t)
                    ),
                )
                .with_help("write [a, b], or [a,] for a window that lasts to the end of the run"));
        }
        self.bump();
        let to = if self.peek().tok == Tok::RBracket {
            None
        } else {
            Some(self.bound(false)?)
        };
        let t = self.peek().clone();
        if t.tok != Tok::RBracket {
            return Err(self.err(
                &t,
                format!("expected `]` to close the window, found {}", describe(&t)),
            ));
        }
        self.bump();
        if let Some(to) = to {
            if to < from {
                return Err(PropertyError::new(
                    self.src,
                    pos.0,
                    format!(
                        "the window [{}, {}] ends before it starts",
                        fmt_num(from),
                        fmt_num(to)
                    ),
                ));
            }
        }
        Ok(Window { from, to, pos })
    }

    fn bound(&mut self, first: bool) -> Result<f64, PropertyError> {
        let t = self.peek().clone();
        match t.tok {
            Tok::Num(x) => {
                self.bump();
                Ok(x)
            }
            Tok::Minus => Err(self
                .err(&t, "time bounds cannot be negative")
                .with_help("bounds are seconds from the current step, like [0, 10]")),
            Tok::Comma if first => Err(self
                .err(&t, "a window needs a start time")
                .with_help("write [0, b] for the first b seconds")),
            _ => Err(self.err(
                &t,
                format!(
                    "expected a time in seconds{}, found {}",
                    if first { "" } else { " or `]`" },
                    describe(&t)
                ),
            )),
        }
    }

    /// Index of the token after the `)` matching the `(` at `self.at`, if any.
    fn after_matching_paren(&self) -> Option<usize> {
        let mut depth = 0usize;
        for (k, t) in self.toks.iter().enumerate().skip(self.at) {
            match t.tok {
                Tok::LParen => depth += 1,
                Tok::RParen => {
                    depth -= 1;
                    if depth == 0 {
                        return Some(k + 1);
                    }
                }
                Tok::Eof => return None,
                _ => {}
            }
        }
        None
    }

    fn primary(&mut self) -> Result<Formula, PropertyError> {
        let t = self.peek().clone();
        match &t.tok {
            Tok::Word(w) if !self.dot_follows(0) && KEYWORDS.contains(&w.as_str()) => {
                match w.as_str() {
                    "true" => {
                        self.bump();
                        Ok(Formula::True)
                    }
                    "false" => {
                        self.bump();
                        Ok(Formula::False)
                    }
                    "abs" => Ok(Formula::Cmp(self.comparison()?)),
                    _ => Err(self.err(&t, format!("expected a formula, found {}", describe(&t)))),
                }
            }
            Tok::Word(w) => {
                let next = &self.peek_at(1).tok;
                if self.dot_follows(0) || is_cmp(next) || is_arith(next) {
                    Ok(Formula::Cmp(self.comparison()?))
                } else {
                    let w = w.clone();
                    self.bump();
                    Ok(Formula::Name(w, Pos(Self::col(&t))))
                }
            }
            Tok::Num(_) | Tok::Minus | Tok::Plus => Ok(Formula::Cmp(self.comparison()?)),
            Tok::LParen => {
                let after = self.after_matching_paren();
                let arith = after.is_some_and(|k| {
                    let tok = &self.toks[k.min(self.toks.len() - 1)].tok;
                    is_cmp(tok) || is_arith(tok)
                });
                if arith {
                    return Ok(Formula::Cmp(self.comparison()?));
                }
                let t = self.bump();
                self.enter(&t)?;
                let f = self.formula()?;
                let c = self.peek().clone();
                if c.tok != Tok::RParen {
                    if c.tok == Tok::Eof {
                        return Err(self.err(
                            &c,
                            format!(
                                "expected `)` to close the `(` at column {}, found {}",
                                Self::col(&t),
                                describe(&c)
                            ),
                        ));
                    }
                    let e = self.expected_connective(&f);
                    let open = format!("the `(` at column {} is still open", Self::col(&t));
                    return Err(if e.help.is_none() {
                        e.with_help(open)
                    } else {
                        e
                    });
                }
                self.leave();
                self.bump();
                Ok(f)
            }
            Tok::Arrow(a) => Err(self
                .err(&t, format!("expected a formula, found `{a}`"))
                .with_help("implication is written `implies`")),
            _ => Err(self.err(&t, format!("expected a formula, found {}", describe(&t)))),
        }
    }

    /// The error for a token that cannot follow the formula `f`.
    fn expected_connective(&self, f: &Formula) -> PropertyError {
        let t = self.peek();
        let e = self.err(
            t,
            format!(
                "expected `and`, `or`, `implies`{} or the end of the formula, found {}",
                if self.depth > 0 { ", `)`" } else { "" },
                describe(t)
            ),
        );
        match &t.tok {
            Tok::Arrow(_) => e.with_help("implication is written `implies`"),
            Tok::Word(w) if ["and", "or", "implies"].contains(&w.to_lowercase().as_str()) => {
                e.with_help(format!("keywords are lowercase: `{}`", w.to_lowercase()))
            }
            Tok::LBracket if matches!(f, Formula::Name(..)) => {
                e.with_help("temporal operators are written always[a, b] φ and eventually[a, b] φ")
            }
            Tok::RParen => e.with_help("this `)` has no matching `(`"),
            t if is_cmp(t) && matches!(f, Formula::Cmp(_)) => {
                e.with_help("comparisons do not chain: write `a < b and b < c`")
            }
            _ => e,
        }
    }

    fn comparison(&mut self) -> Result<Comparison, PropertyError> {
        let start = self.peek().clone();
        let lhs = self.side()?;
        let t = self.peek().clone();
        let op = match t.tok {
            Tok::Gt => CmpOp::Gt,
            Tok::Ge => CmpOp::Ge,
            Tok::Lt => CmpOp::Lt,
            Tok::Le => CmpOp::Le,
            _ => {
                let e = self.err(
                    &t,
                    format!(
                        "expected a comparison operator (<, <=, > or >=) after `{lhs}`, found {}",
                        describe(&t)
                    ),
                );
                return Err(match lhs {
                    Side::Lin(ref l) if l.terms.len() == 1 && l.constant == 0.0 => e.with_help(
                        "an expression is not a formula: compare it, e.g. `gap.car2 > 0`; a named property has no `.`",
                    ),
                    _ => e,
                });
            }
        };
        self.bump();
        let rhs = self.side()?;
        if matches!(lhs, Side::Abs(_)) && matches!(rhs, Side::Abs(_)) {
            return Err(self
                .err(
                    &start,
                    "abs(...) on both sides of a comparison is not linear",
                )
                .with_help(
                    "compare abs(...) with a linear expression, e.g. abs(spacing.car1) <= 1",
                ));
        }
        Ok(Comparison {
            lhs,
            op,
            rhs,
            pos: Pos(Self::col(&start)),
        })
    }

    fn side(&mut self) -> Result<Side, PropertyError> {
        if self.is_keyword(0, "abs") {
            let t = self.bump();
            let open = self.peek().clone();
            if open.tok != Tok::LParen {
                return Err(self.err(
                    &open,
                    format!("expected `(` after `abs`, found {}", describe(&open)),
                ));
            }
            let paren = self.bump();
            self.enter(&paren)?;
            let l = self.linear()?;
            self.leave();
            self.close(&open)?;
            let next = self.peek().clone();
            if is_arith(&next.tok) {
                return Err(self
                    .err(&t, "abs(...) must be a whole side of a comparison")
                    .with_help("write e.g. abs(spacing.car1) <= 1 or abs(car1.v - car2.v) < 2"));
            }
            Ok(Side::Abs(l))
        } else {
            Ok(Side::Lin(self.linear()?))
        }
    }

    fn close(&mut self, open: &Token) -> Result<(), PropertyError> {
        let c = self.peek().clone();
        if c.tok != Tok::RParen {
            return Err(self.err(
                &c,
                format!(
                    "expected `)` to close the `(` at column {}, found {}",
                    Self::col(open),
                    describe(&c)
                ),
            ));
        }
        self.bump();
        Ok(())
    }

    fn overflow(&self, t: &Token) -> PropertyError {
        self.err(t, "this expression overflows a 64-bit float")
            .with_help("use smaller coefficients and constants")
    }

    fn linear(&mut self) -> Result<Linear, PropertyError> {
        let mut acc = self.product()?;
        loop {
            let t = self.peek().clone();
            let sign = match t.tok {
                Tok::Plus => 1.0,
                Tok::Minus => -1.0,
                _ => return Ok(acc),
            };
            self.bump();
            let rhs = self.product()?;
            add_scaled(&mut acc, &rhs, sign);
            if !finite(&acc) {
                return Err(self.overflow(&t));
            }
        }
    }

    fn product(&mut self) -> Result<Linear, PropertyError> {
        let mut acc = self.factor()?;
        loop {
            let t = self.peek().clone();
            match t.tok {
                Tok::Star => {
                    self.bump();
                    let rhs = self.factor()?;
                    acc = if acc.terms.is_empty() {
                        scaled(&rhs, acc.constant)
                    } else if rhs.terms.is_empty() {
                        scaled(&acc, rhs.constant)
                    } else {
                        return Err(self
                            .err(&t, format!("`({acc}) * ({rhs})` is not linear"))
                            .with_help("a product needs a number on one side, e.g. 0.5*car1.v"));
                    };
                }
                Tok::Slash => {
                    self.bump();
                    let rhs = self.factor()?;
                    if !rhs.terms.is_empty() {
                        return Err(self
                            .err(&t, "division by a signal is not linear")
                            .with_help("divide by a number only, e.g. car1.x / 2"));
                    }
                    if rhs.constant == 0.0 {
                        return Err(self.err(&t, "division by zero"));
                    }
                    let d = rhs.constant;
                    acc = Linear {
                        terms: acc
                            .terms
                            .iter()
                            .map(|x| Term {
                                coef: x.coef / d,
                                ..x.clone()
                            })
                            .collect(),
                        constant: acc.constant / d,
                    };
                }
                _ => return Ok(acc),
            }
            if !finite(&acc) {
                return Err(self.overflow(&t));
            }
        }
    }

    fn factor(&mut self) -> Result<Linear, PropertyError> {
        let t = self.peek().clone();
        match &t.tok {
            Tok::Num(x) => {
                self.bump();
                Ok(Linear {
                    terms: vec![],
                    constant: *x,
                })
            }
            Tok::Minus | Tok::Plus => {
                let t = self.bump();
                self.enter(&t)?;
                let f = self.factor()?;
                self.leave();
                Ok(if t.tok == Tok::Minus {
                    scaled(&f, -1.0)
                } else {
                    f
                })
            }
            Tok::LParen => {
                let t = self.bump();
                self.enter(&t)?;
                let l = self.linear()?;
                self.leave();
                self.close(&t)?;
                Ok(l)
            }
            Tok::Word(w) if w == "abs" && !self.dot_follows(0) => Err(self
                .err(&t, "abs(...) must be a whole side of a comparison")
                .with_help("write e.g. abs(spacing.car1) <= 1 or abs(car1.v - car2.v) < 2")),
            Tok::Word(w) if KEYWORDS.contains(&w.as_str()) && !self.dot_follows(0) => Err(self
                .err(
                    &t,
                    format!("expected a number, a signal or `(`, found the keyword `{w}`"),
                )),
            Tok::Word(w) => {
                let mut name = w.clone();
                self.bump();
                if self.peek().tok == Tok::Dot && self.peek().start == t.end {
                    let dot = self.bump();
                    let port = self.peek().clone();
                    match &port.tok {
                        Tok::Word(p) if port.start == dot.end => {
                            self.bump();
                            name.push('.');
                            name.push_str(p);
                        }
                        _ => {
                            return Err(self
                                .err(
                                    &port,
                                    format!(
                                        "expected a port name after `{name}.`, found {}",
                                        describe(&port)
                                    ),
                                )
                                .with_help(
                                    "a signal is written unit.port, e.g. car1.v or gap.car2",
                                ))
                        }
                    }
                    let more = self.peek().clone();
                    if more.tok == Tok::Dot && more.start == port.end {
                        return Err(self
                            .err(
                                &more,
                                format!("`{name}.` is not a signal: a signal has one `.`"),
                            )
                            .with_help("a signal is written unit.port, e.g. car1.v or gap.car2"));
                    }
                }
                Ok(Linear {
                    terms: vec![Term {
                        coef: 1.0,
                        signal: name,
                        pos: Pos(Self::col(&t)),
                    }],
                    constant: 0.0,
                })
            }
            _ => Err(self.err(
                &t,
                format!("expected a number, a signal or `(`, found {}", describe(&t)),
            )),
        }
    }
}

fn finite(l: &Linear) -> bool {
    l.constant.is_finite() && l.terms.iter().all(|t| t.coef.is_finite())
}

fn scaled(l: &Linear, c: f64) -> Linear {
    Linear {
        terms: l
            .terms
            .iter()
            .map(|t| Term {
                coef: c * t.coef,
                ..t.clone()
            })
            .collect(),
        constant: c * l.constant,
    }
}

/// `acc += sign * rhs`, merging terms of the same signal.
pub(crate) fn add_scaled(acc: &mut Linear, rhs: &Linear, sign: f64) {
    for t in &rhs.terms {
        match acc.terms.iter_mut().find(|a| a.signal == t.signal) {
            Some(a) => a.coef += sign * t.coef,
            None => acc.terms.push(Term {
                coef: sign * t.coef,
                ..t.clone()
            }),
        }
    }
    acc.constant += sign * rhs.constant;
}
