//! Grammar, precedence, printing and every parse error of the property language.

use platoon_model::property::*;

mod support;
use support::check_error;

fn p(s: &str) -> Formula {
    parse(s).unwrap_or_else(|e| panic!("{s:?} should parse:\n{e}"))
}

fn name(n: &str) -> Formula {
    Formula::Name(n.into(), Pos(0))
}

fn lin(terms: &[(f64, &str)], constant: f64) -> Linear {
    Linear {
        terms: terms
            .iter()
            .map(|&(coef, s)| Term {
                coef,
                signal: s.into(),
                pos: Pos(0),
            })
            .collect(),
        constant,
    }
}

fn cmp(l: Side, op: CmpOp, r: Side) -> Formula {
    Formula::Cmp(Comparison {
        lhs: l,
        op,
        rhs: r,
        pos: Pos(0),
    })
}

fn gt0(s: &str) -> Formula {
    cmp(
        Side::Lin(lin(&[(1.0, s)], 0.0)),
        CmpOp::Gt,
        Side::Lin(lin(&[], 0.0)),
    )
}

fn err(s: &str) -> PropertyError {
    match parse(s) {
        Ok(f) => panic!("{s:?} should not parse, got {f}"),
        Err(e) => e,
    }
}

/// The error at `column` says `message` (a substring) and, if given, `help`.
fn check(s: &str, column: usize, message: &str, help: Option<&str>) {
    let e = err(s);
    check_error(s, &e, column, message, help);
    assert_eq!(e.formula, s);
}

#[test]
fn prefix_operators_bind_tightest() {
    assert_eq!(
        p("always gap.car1 > 0 and gap.car2 > 0"),
        Formula::And(vec![
            Formula::Always(None, Box::new(gt0("gap.car1"))),
            gt0("gap.car2")
        ])
    );
    assert_eq!(
        p("not a and b"),
        Formula::And(vec![Formula::Not(Box::new(name("a"))), name("b")])
    );
    assert_eq!(
        p("not always[0, 1] eventually a"),
        Formula::Not(Box::new(Formula::Always(
            Some(Window {
                from: 0.0,
                to: Some(1.0),
                pos: Pos(0)
            }),
            Box::new(Formula::Eventually(None, Box::new(name("a"))))
        )))
    );
    assert_eq!(
        p("always (a and b)"),
        Formula::Always(None, Box::new(Formula::And(vec![name("a"), name("b")])))
    );
}

#[test]
fn and_over_or_over_implies_right_associative() {
    assert_eq!(
        p("a or b and c implies d or e"),
        Formula::Implies(
            Box::new(Formula::Or(vec![
                name("a"),
                Formula::And(vec![name("b"), name("c")])
            ])),
            Box::new(Formula::Or(vec![name("d"), name("e")]))
        )
    );
    assert_eq!(
        p("a implies b implies c"),
        Formula::Implies(
            Box::new(name("a")),
            Box::new(Formula::Implies(Box::new(name("b")), Box::new(name("c"))))
        )
    );
    assert_eq!(
        p("(a implies b) implies c"),
        Formula::Implies(
            Box::new(Formula::Implies(Box::new(name("a")), Box::new(name("b")))),
            Box::new(name("c"))
        )
    );
    // A chain is one node; parentheses keep their nesting.
    assert_eq!(
        p("a and b and c"),
        Formula::And(vec![name("a"), name("b"), name("c")])
    );
    assert_eq!(
        p("a and (b and c)"),
        Formula::And(vec![name("a"), Formula::And(vec![name("b"), name("c")])])
    );
    assert_eq!(
        p("true or false and not true"),
        Formula::Or(vec![
            Formula::True,
            Formula::And(vec![Formula::False, Formula::Not(Box::new(Formula::True))])
        ])
    );
}

#[test]
fn linear_expressions_fold_to_one_coefficient_per_signal() {
    let f = p("2*(car1.x - 3) + car1.x/4 - 1 >= car2.v");
    assert_eq!(
        f,
        cmp(
            Side::Lin(lin(&[(2.25, "car1.x")], -7.0)),
            CmpOp::Ge,
            Side::Lin(lin(&[(1.0, "car2.v")], 0.0))
        )
    );
    assert_eq!(
        p("2*car1.v - 0.5*leader.v < 3"),
        cmp(
            Side::Lin(lin(&[(2.0, "car1.v"), (-0.5, "leader.v")], 0.0)),
            CmpOp::Lt,
            Side::Lin(lin(&[], 3.0))
        )
    );
    assert_eq!(
        p("-(-car1.v) * -2 > -.5e1"),
        cmp(
            Side::Lin(lin(&[(-2.0, "car1.v")], 0.0)),
            CmpOp::Gt,
            Side::Lin(lin(&[], -5.0))
        )
    );
    assert_eq!(
        p("abs(spacing.car3) <= 1"),
        cmp(
            Side::Abs(lin(&[(1.0, "spacing.car3")], 0.0)),
            CmpOp::Le,
            Side::Lin(lin(&[], 1.0))
        )
    );
    assert_eq!(
        p("1 >= abs(car1.v - car2.v)"),
        cmp(
            Side::Lin(lin(&[], 1.0)),
            CmpOp::Ge,
            Side::Abs(lin(&[(1.0, "car1.v"), (-1.0, "car2.v")], 0.0))
        )
    );
    for (s, x) in [("2.5E+2", 250.0), ("1e-3", 0.001), (".5", 0.5), ("4", 4.0)] {
        assert_eq!(
            p(&format!("car1.v > {s}")),
            cmp(
                Side::Lin(lin(&[(1.0, "car1.v")], 0.0)),
                CmpOp::Gt,
                Side::Lin(lin(&[], x))
            )
        );
    }
}

#[test]
fn signals_names_and_dashes() {
    // A port has no dash: this is a difference.
    assert_eq!(
        p("car1.x-car2.x > 0"),
        cmp(
            Side::Lin(lin(&[(1.0, "car1.x"), (-1.0, "car2.x")], 0.0)),
            CmpOp::Gt,
            Side::Lin(lin(&[], 0.0))
        )
    );
    assert_eq!(p("speed-attack.output > 0"), gt0("speed-attack.output"));
    assert_eq!(
        p("no-collision and my_prop-2"),
        Formula::And(vec![name("no-collision"), name("my_prop-2")])
    );
    // A keyword as a unit name is still a signal.
    assert_eq!(p("not.output > 0"), gt0("not.output"));
    // `(` opens an arithmetic group when `)` is followed by an operator.
    assert_eq!(
        p("(car1.x - car2.x) >= 4"),
        cmp(
            Side::Lin(lin(&[(1.0, "car1.x"), (-1.0, "car2.x")], 0.0)),
            CmpOp::Ge,
            Side::Lin(lin(&[], 4.0))
        )
    );
    assert_eq!(p("((gap.car1 > 0))"), gt0("gap.car1"));
    assert_eq!(
        p("(car1.v) * 2 > 0"),
        cmp(
            Side::Lin(lin(&[(2.0, "car1.v")], 0.0)),
            CmpOp::Gt,
            Side::Lin(lin(&[], 0.0))
        )
    );
}

#[test]
fn windows() {
    let w = |f: &Formula| match f {
        Formula::Always(w, _) | Formula::Eventually(w, _) => *w,
        _ => panic!("{f}"),
    };
    assert_eq!(w(&p("always a")), None);
    assert_eq!(
        w(&p("always[10.05, 20] a")),
        Some(Window {
            from: 10.05,
            to: Some(20.0),
            pos: Pos(0)
        })
    );
    assert_eq!(
        w(&p("eventually [1.5,] a")),
        Some(Window {
            from: 1.5,
            to: None,
            pos: Pos(0)
        })
    );
    assert_eq!(
        w(&p("always[3, 3] a")),
        Some(Window {
            from: 3.0,
            to: Some(3.0),
            pos: Pos(0)
        })
    );
}

#[test]
fn printing_is_canonical_and_parses_back() {
    for (src, printed) in [
        ("always gap.car2 > 0", "always (gap.car2 > 0)"),
        (
            "always[0,10] (car1.x - car2.x >= 4 and abs(spacing.car3) <= 1)",
            "always[0, 10] (car1.x - car2.x >= 4 and abs(spacing.car3) <= 1)",
        ),
        (
            "eventually[1.5,] x.output > 1e-3",
            "eventually[1.5,] (x.output > 0.001)",
        ),
        ("a and (b or c)", "a and (b or c)"),
        ("(a and b) or c", "a and b or c"),
        ("a implies (b implies c)", "a implies b implies c"),
        ("(a implies b) implies c", "(a implies b) implies c"),
        ("not (a or b)", "not (a or b)"),
        (
            "-car1.v + 3 < 0.5*car2.v - 1e-7",
            "-car1.v + 3 < 0.5*car2.v - 1e-7",
        ),
        ("car1.x > 1e300", "car1.x > 1e300"),
        ("3 > car1.x", "3 > car1.x"),
    ] {
        let f = p(src);
        assert_eq!(f.to_string(), printed, "{src}");
        assert_eq!(p(printed), f);
    }
}

#[test]
fn error_display_draws_a_caret() {
    let e = err("always gap.car1 >> 0");
    assert_eq!(e.column, 18);
    assert_eq!(
        e.to_string(),
        "column 18: expected a number, a signal or `(`, found `>`\n    always gap.car1 >> 0\n                     ^"
    );
    let mut e = err("a\tand\n#");
    e.property = Some("p".into());
    assert_eq!(
        e.to_string(),
        "in property `p`: column 7: unexpected character `#`\n    a and #\n          ^"
    );
    let e = err("a &&& b");
    assert!(e.to_string().ends_with("\n  help: write `and`"), "{e}");
}

#[test]
fn lexical_errors() {
    check(
        "car1.v > 2x",
        10,
        "malformed number `2x`",
        Some("a product needs `*`"),
    );
    check(
        "car1.v > 4.",
        10,
        "malformed number `4.`",
        Some("numbers are written like"),
    );
    check(
        "car1.v > 1.5e",
        10,
        "malformed number `1.5e`",
        None.or(Some("1e-3")),
    );
    check(
        "car1.v > 1e999",
        10,
        "the number `1e999` is too large",
        Some("64-bit float"),
    );
    check(
        "car1.v == 1",
        8,
        "`==` is not a comparison operator",
        Some("abs(e) <= tolerance"),
    );
    check(
        "car1.v = 1",
        8,
        "`=` is not a comparison operator",
        Some("not robust"),
    );
    check(
        "car1.v != 1",
        8,
        "`!=` is not a comparison operator",
        Some("<, <=, > or >="),
    );
    check("a && b", 3, "unexpected character `&`", Some("write `and`"));
    check("a || b", 3, "unexpected character `|`", Some("write `or`"));
    check("!a", 1, "unexpected character `!`", Some("write `not`"));
    check(
        "car1.v ≥ 1",
        8,
        "unexpected character `≥`",
        Some("write `>=`"),
    );
    check("a # b", 3, "unexpected character `#`", None);
    check("", 1, "the formula is empty", Some("no-collision"));
    check(
        "   \n ",
        1,
        "the formula is empty",
        Some("always gap.car2 > 0"),
    );
}

#[test]
fn structural_errors() {
    let deep = format!("{}a{}", "(".repeat(200), ")".repeat(200));
    check(
        &deep,
        129,
        "nests deeper than 128 levels",
        Some("named [[property]]"),
    );
    let deep = format!("{}a", "not ".repeat(200));
    check(&deep, 513, "nests deeper than 128 levels", Some("split it"));
    let deep = format!("{}car1.v > 0", "-".repeat(300));
    check(
        &deep,
        129,
        "nests deeper than 128 levels",
        None.or(Some("split")),
    );
    check("and a", 1, "expected a formula, found `and`", None);
    check(
        "not",
        4,
        "expected a formula, found the end of the formula",
        None,
    );
    check("a or )", 6, "expected a formula, found `)`", None);
    check(
        "-> a",
        1,
        "expected a formula, found `->`",
        Some("written `implies`"),
    );
    check(
        "(a",
        3,
        "expected `)` to close the `(` at column 1, found the end of the formula",
        None,
    );
    check(
        "(a b)",
        4,
        "expected `and`, `or`, `implies`, `)` or the end of the formula, found `b`",
        Some("the `(` at column 1 is still open"),
    );
    check(
        "a b",
        3,
        "expected `and`, `or`, `implies` or the end of the formula, found `b`",
        None,
    );
    check(
        "a => b",
        3,
        "expected `and`, `or`, `implies` or the end of the formula, found `=>`",
        Some("written `implies`"),
    );
    check(
        "a AND b",
        3,
        "found `AND`",
        Some("keywords are lowercase: `and`"),
    );
    check(
        "a Implies b",
        3,
        "found `Implies`",
        Some("keywords are lowercase: `implies`"),
    );
    check("G[0, 1] a", 2, "found `[`", Some("always[a, b] φ"));
    check("a)", 2, "found `)`", Some("no matching `(`"));
    check(
        "x > 0 > 1",
        7,
        "found `>`",
        Some("comparisons do not chain"),
    );
}

#[test]
fn window_errors() {
    check(
        "always[1 2] a",
        10,
        "expected `,` after the window's start, found the number `2`",
        Some("[a,] for a window"),
    );
    check(
        "always[1] a",
        9,
        "expected `,` after the window's start, found `]`",
        Some("write [a, b]"),
    );
    check(
        "always[1, 2 a",
        13,
        "expected `]` to close the window, found `a`",
        None,
    );
    check(
        "always[5, 2] a",
        7,
        "the window [5, 2] ends before it starts",
        None,
    );
    check(
        "always[-1, 2] a",
        8,
        "time bounds cannot be negative",
        Some("like [0, 10]"),
    );
    check(
        "always[0, -2] a",
        11,
        "time bounds cannot be negative",
        Some("seconds from the current step"),
    );
    check(
        "always[, 2] a",
        8,
        "a window needs a start time",
        Some("write [0, b]"),
    );
    check(
        "always[a, 2] a",
        8,
        "expected a time in seconds, found `a`",
        None,
    );
    check(
        "always[1, b] a",
        11,
        "expected a time in seconds or `]`, found `b`",
        None,
    );
}

#[test]
fn expression_errors() {
    check("car1.v", 7, "expected a comparison operator (<, <=, > or >=) after `car1.v`, found the end of the formula", Some("an expression is not a formula"));
    check(
        "car1.v + 1 and a",
        12,
        "expected a comparison operator (<, <=, > or >=) after `car1.v + 1`, found `and`",
        None,
    );
    check(
        "abs(car1.v) < abs(car2.v)",
        1,
        "abs(...) on both sides of a comparison is not linear",
        Some("compare abs(...) with a linear expression"),
    );
    check(
        "abs car1.v < 1",
        5,
        "expected `(` after `abs`, found `car1`",
        None,
    );
    check(
        "abs(car1.v) + 1 < 2",
        1,
        "abs(...) must be a whole side of a comparison",
        Some("abs(spacing.car1) <= 1"),
    );
    check(
        "2*abs(car1.v) < 2",
        3,
        "abs(...) must be a whole side of a comparison",
        Some("abs(car1.v - car2.v) < 2"),
    );
    check(
        "abs(car1.v < 1",
        12,
        "expected `)` to close the `(` at column 4, found `<`",
        None,
    );
    check(
        "(car1.v + 1 > 0) * 2 > 1",
        13,
        "expected `)` to close the `(` at column 1, found `>`",
        None,
    );
    check(
        "(car1.v + 1 > 0",
        16,
        "expected `)` to close the `(` at column 1, found the end of the formula",
        None,
    );
    check(
        "1e300*1e300*car1.v > 0",
        6,
        "this expression overflows a 64-bit float",
        Some("smaller coefficients"),
    );
    check(
        "car1.v + 1e308 + 1e308 > 0",
        16,
        "this expression overflows a 64-bit float",
        None.or(Some("smaller")),
    );
    check(
        "car1.x * car2.x > 0",
        8,
        "`(car1.x) * (car2.x)` is not linear",
        Some("a number on one side"),
    );
    check(
        "1 / car1.x > 0",
        3,
        "division by a signal is not linear",
        Some("divide by a number only"),
    );
    check("car1.x / (2 - 2) > 0", 8, "division by zero", None);
    check(
        "car1.v + or > 0",
        10,
        "expected a number, a signal or `(`, found the keyword `or`",
        None,
    );
    check(
        "car1.v > *",
        10,
        "expected a number, a signal or `(`, found `*`",
        None,
    );
    check(
        "car1. > 0",
        7,
        "expected a port name after `car1.`, found `>`",
        Some("unit.port"),
    );
    check(
        "car1.x.y > 0",
        7,
        "`car1.x.` is not a signal: a signal has one `.`",
        Some("e.g. car1.v or gap.car2"),
    );
}
