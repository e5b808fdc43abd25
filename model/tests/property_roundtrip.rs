//! Printing round-trips (random ASTs -> print -> parse -> equal) and parser
//! fuzzing: random and mutated strings never panic, errors point inside the text.

use platoon_model::property::*;
use proptest::prelude::*;

const SIGNALS: [&str; 9] = [
    "car1.x",
    "car2.v",
    "gap.car2",
    "spacing.car10",
    "speed-attack.output",
    "leader.a",
    "cacc3.accdes",
    "x_1",
    "not.output",
];
const NAMES: [&str; 5] = ["no-collision", "safe-distance", "my_prop", "p-1", "a"];

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => prop::sample::select(vec![0.0, 1.0, -1.0, 0.5, -2.0, 10.05, 1e-7, 4.0, 1e300]),
        2 => -1e6f64..1e6,
        1 => any::<f64>().prop_filter("finite", |x| x.is_finite()),
    ]
}

fn time() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::sample::select(vec![0.0, 0.1, 1.5, 10.05, 100.0]),
        0.0f64..1e4,
        (0.0f64..1.0).prop_map(|x| x * 1e-12),
    ]
}

fn linear() -> impl Strategy<Value = Linear> {
    (
        prop::sample::subsequence(SIGNALS.to_vec(), 0..=3).prop_shuffle(),
        prop::collection::vec(number(), 3),
        number(),
    )
        .prop_map(|(sigs, coefs, constant)| Linear {
            terms: sigs
                .into_iter()
                .zip(coefs)
                .map(|(s, coef)| Term {
                    coef,
                    signal: s.to_string(),
                    pos: Pos(0),
                })
                .collect(),
            constant,
        })
}

fn comparison() -> impl Strategy<Value = Formula> {
    (
        linear(),
        linear(),
        0..3u8,
        prop::sample::select(vec![CmpOp::Gt, CmpOp::Ge, CmpOp::Lt, CmpOp::Le]),
    )
        .prop_map(|(l, r, abs, op)| {
            let (lhs, rhs) = match abs {
                0 => (Side::Lin(l), Side::Lin(r)),
                1 => (Side::Abs(l), Side::Lin(r)),
                _ => (Side::Lin(l), Side::Abs(r)),
            };
            Formula::Cmp(Comparison {
                lhs,
                op,
                rhs,
                pos: Pos(0),
            })
        })
}

fn window() -> impl Strategy<Value = Option<Window>> {
    prop::option::of(
        (time(), prop::option::of(time())).prop_map(|(from, d)| Window {
            from,
            to: d.map(|d| from + d),
            pos: Pos(0),
        }),
    )
}

fn formula() -> impl Strategy<Value = Formula> {
    let leaf = prop_oneof![
        Just(Formula::True),
        Just(Formula::False),
        prop::sample::select(NAMES.to_vec()).prop_map(|n| Formula::Name(n.into(), Pos(0))),
        comparison(),
    ];
    leaf.prop_recursive(5, 40, 4, |inner| {
        prop_oneof![
            inner.clone().prop_map(|f| Formula::Not(Box::new(f))),
            prop::collection::vec(inner.clone(), 2..4).prop_map(Formula::And),
            prop::collection::vec(inner.clone(), 2..4).prop_map(Formula::Or),
            (inner.clone(), inner.clone())
                .prop_map(|(a, b)| Formula::Implies(Box::new(a), Box::new(b))),
            (window(), inner.clone()).prop_map(|(w, f)| Formula::Always(w, Box::new(f))),
            (window(), inner).prop_map(|(w, f)| Formula::Eventually(w, Box::new(f))),
        ]
    })
}

const VALID: [&str; 8] = [
    "always gap.car2 > 0",
    "always[0, 10] (car1.x - car2.x >= 4 and abs(spacing.car3) <= 1)",
    "2*car1.v - 0.5*leader.v < 3",
    "no-collision and safe-distance implies platoon-intact",
    "eventually[1.5,] (attack1.output > 1e-3 or not car2.v <= 40)",
    "(car1.x - car2.x) / 2 >= -4.5e0",
    "always (abs(car1.v - car2.v) > 0.25 implies eventually[0, 2] headway.car2 >= 10)",
    "not (true or false) and always[10.05, 20.05] 1 >= abs(spacing.car1)",
];

fn model() -> &'static platoon_model::Model {
    static M: std::sync::OnceLock<platoon_model::Model> = std::sync::OnceLock::new();
    M.get_or_init(|| {
        platoon_model::load(
            "short.toml",
            "h = 0.1\nT = 1\n[followers]\ncount = 3\n",
            &[],
        )
        .unwrap()
    })
}

/// An error must point inside the text or just past its end; a formula that
/// parses prints back to itself, and compiles and evaluates without panicking.
fn check_parse(s: &str) -> Result<(), TestCaseError> {
    match parse(s) {
        Ok(f) => {
            let m = model();
            match resolve(s, m) {
                Ok(p) => {
                    let o = vec![0.5; m.layout.len()];
                    let t = AtomTrace::from_outputs(&p, m, [o.as_slice(), o.as_slice()]);
                    let _ = p.evaluate(&t);
                    let _ = p.three_valued(&t);
                }
                Err(e) => {
                    prop_assert!(e.column >= 1, "{}", e);
                    let _ = e.to_string();
                }
            }
            let printed = f.to_string();
            let back =
                parse(&printed).map_err(|e| TestCaseError::fail(format!("{printed:?}: {e}")))?;
            prop_assert_eq!(back, f, "{:?} printed as {:?}", s, printed);
        }
        Err(e) => {
            prop_assert!(
                e.column >= 1 && e.column <= s.chars().count() + 1,
                "{:?}: {}",
                s,
                e
            );
            prop_assert!(!e.message.is_empty());
            let _ = e.to_string();
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::with_cases(1500)
    })]

    #[test]
    fn printed_formulas_parse_back_to_the_same_ast(f in formula()) {
        let printed = f.to_string();
        let back = parse(&printed).map_err(|e| TestCaseError::fail(format!("{e}")))?;
        prop_assert_eq!(back, f, "{}", printed);
    }

    #[test]
    fn numbers_print_exactly(x in any::<f64>().prop_filter("finite", |x| x.is_finite())) {
        let s = fmt_num(x);
        prop_assert_eq!(s.parse::<f64>().ok(), Some(x), "{}", s);
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::with_cases(3000)
    })]

    #[test]
    fn random_strings_never_panic(s in "\\PC{0,40}") {
        check_parse(&s)?;
    }

    #[test]
    fn random_token_soup_never_panics(
        toks in prop::collection::vec(prop::sample::select(vec![
            "always", "eventually", "not", "and", "or", "implies", "true", "false", "abs",
            "(", ")", "[", "]", ",", ".", "-", "+", "*", "/", ">", ">=", "<", "<=", "=", "->",
            "car1", "x", "gap", "car2", "v", "1", "0.5", "1e3", "no-collision", " ", "  ",
        ]), 0..30)
    ) {
        check_parse(&toks.concat())?;
    }

    #[test]
    fn mutated_formulas_never_panic(
        base in prop::sample::select(VALID.to_vec()),
        edits in prop::collection::vec((any::<prop::sample::Index>(), 0..3u8, prop::char::range(' ', '~')), 1..4),
    ) {
        let mut chars: Vec<char> = base.chars().collect();
        for (at, kind, c) in edits {
            let i = at.index(chars.len() + 1);
            match kind {
                0 => chars.insert(i, c),
                1 if i < chars.len() => { chars.remove(i); }
                _ if i < chars.len() => chars[i] = c,
                _ => chars.push(c),
            }
        }
        let s: String = chars.into_iter().collect();
        check_parse(&s)?;
    }
}

#[test]
fn valid_examples_parse() {
    for s in VALID {
        parse(s).unwrap_or_else(|e| panic!("{e}"));
    }
}
