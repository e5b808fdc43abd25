//! Compilation against a model: signals, atoms, bit-exact evaluation, windows,
//! name resolution, and every compile error.

use platoon_model::property::*;
use platoon_model::{step, Layout, Model, PropertySource};
use proptest::prelude::*;

mod support;
use support::{attacked, check_error, nominal};

fn res(s: &str, m: &Model) -> Property {
    resolve(s, m).unwrap_or_else(|e| panic!("{s:?}:\n{e}"))
}

fn err(s: &str, m: &Model) -> PropertyError {
    match resolve(s, m) {
        Ok(p) => panic!("{s:?} should not compile, got {}", p.text()),
        Err(e) => e,
    }
}

fn check(s: &str, m: &Model, column: usize, message: &str, help: Option<&str>) {
    check_error(s, &err(s, m), column, message, help);
}

#[test]
fn atoms_expand_derived_signals() {
    let m = nominal();
    let l = m.layout;
    let p = res("gap.car2 > 0", &m);
    assert_eq!(p.atoms().len(), 1);
    let a = &p.atoms()[0];
    assert_eq!(a.terms(), &[(1.0, l.car_x(0)), (-1.0, l.car_x(1))]);
    assert_eq!(a.constant(), -4.0);
    assert!(a.strict());
    assert_eq!(a.text(), "gap.car2 > 0");

    let a = res("car2.v <= 40", &m).atoms()[0].clone();
    assert_eq!(a.terms(), &[(-1.0, l.car_v(1))]);
    assert_eq!(a.constant(), 40.0);
    assert!(!a.strict());

    let a = res("headway.car1 >= 2*leader.v", &m).atoms()[0].clone();
    assert_eq!(
        a.terms(),
        &[
            (1.0, Layout::LEADER_X),
            (-1.0, l.car_x(0)),
            (-2.0, Layout::LEADER_V)
        ]
    );
    assert_eq!(a.constant(), 0.0);

    // spacing.car3 = x2 - x3 - (4 + 15); abs(.) <= 1 is two atoms.
    let p = res("abs(spacing.car3) <= 1", &m);
    let texts: Vec<&str> = p.atoms().iter().map(|a| a.text()).collect();
    assert_eq!(texts, ["spacing.car3 <= 1", "-spacing.car3 <= 1"]);
    assert_eq!(
        p.atoms()[0].terms(),
        &[(-1.0, l.car_x(1)), (1.0, l.car_x(2))]
    );
    assert_eq!(p.atoms()[0].constant(), 20.0);
    assert_eq!(
        p.atoms()[1].terms(),
        &[(1.0, l.car_x(1)), (-1.0, l.car_x(2))]
    );
    assert_eq!(p.atoms()[1].constant(), -18.0);

    // Terms that cancel disappear; identical atoms are shared.
    let a = res("car1.x - car1.x + car2.v > 1", &m).atoms()[0].clone();
    assert_eq!(a.terms(), &[(1.0, l.car_v(1))]);
    assert_eq!(a.constant(), -1.0);
    assert_eq!(
        res("gap.car1 > 0 and always gap.car1 > 0", &m)
            .atoms()
            .len(),
        1
    );
    assert_eq!(res("gap.car1 > 0 and gap.car1 >= 0", &m).atoms().len(), 2);
    // cacc and attack outputs
    let a = res("cacc3.accdes > -9", &m).atoms()[0].clone();
    assert_eq!(a.terms(), &[(1.0, l.accdes(2))]);
    let m2 = attacked();
    let a = res("attack1.output < car1.x + 50", &m2).atoms()[0].clone();
    assert_eq!(
        a.terms(),
        &[(1.0, m2.layout.car_x(0)), (-1.0, m2.layout.attack(0))]
    );
    assert_eq!(a.constant(), 50.0);
}

proptest! {
    #![proptest_config(ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::with_cases(300)
    })]

    /// The f64 value of `gap.carN > 0` is step::gap's, bit for bit (and so for
    /// spacing and headway).
    #[test]
    fn derived_atoms_equal_step_helpers_bit_for_bit(
        o in prop::collection::vec(-1e4f64..1e4, 12),
        i in 0usize..3,
    ) {
        let m = nominal();
        prop_assert_eq!(o.len(), m.layout.len());
        let n = i + 1;
        let g = res(&format!("gap.car{n} > 0"), &m);
        prop_assert_eq!(g.atom_value(0, &m, &o).to_bits(), step::gap(&m, &o, i).to_bits());
        let s = res(&format!("spacing.car{n} > 0"), &m);
        prop_assert_eq!(s.atom_value(0, &m, &o).to_bits(), step::spacing(&m, &o, i).to_bits());
        let h = res(&format!("headway.car{n} > 0"), &m);
        prop_assert_eq!(h.atom_value(0, &m, &o).to_bits(), step::headway(&m, &o, i).to_bits());
        // A general atom: value = Σ c_i s_i + c0 up to rounding.
        let p = res("2*car1.v - 0.5*leader.v + car3.x < 3", &m);
        let l = m.layout;
        let exact = 3.0 - (2.0 * o[l.car_v(0)] - 0.5 * o[Layout::LEADER_V] + o[l.car_x(2)]);
        prop_assert!((p.atom_value(0, &m, &o) - exact).abs() <= 1e-9 * (1.0 + exact.abs()));
    }
}

#[test]
fn resolution_of_names_and_formulas() {
    let mut m = nominal();
    m.properties = vec![
        PropertySource {
            name: "close".into(),
            formula: "always gap.car1 < 30".into(),
        },
        PropertySource {
            name: "no-collision".into(),
            formula: "false".into(),
        },
    ];
    let p = res("  no-collision ", &m);
    assert_eq!(p.name(), Some("no-collision"));
    // Built-ins take precedence over scenario names.
    assert_eq!(p.atoms().len(), 3);
    assert_eq!(
        p.describe(),
        "no-collision: always (gap.car1 > 0 and gap.car2 > 0 and gap.car3 > 0)"
    );
    let p = res("close", &m);
    assert_eq!(p.name(), Some("close"));
    assert_eq!(p.text(), "always gap.car1 < 30");
    let p = res("close and no-collision", &m);
    assert_eq!(p.name(), None);
    assert_eq!(p.atoms().len(), 4);
    assert_eq!(p.steps(), 1000);
    assert_eq!(p.h(), 0.1);
    // A library beyond the scenario's properties.
    let lib = vec![PropertySource {
        name: "fast".into(),
        formula: "eventually car3.v > 12".into(),
    }];
    let p = resolve_in("fast implies no-collision", &m, &lib).unwrap();
    assert_eq!(p.atoms()[0].text(), "car3.v > 12");
    assert!(resolve_in("close", &m, &lib).is_err());
    // Built-in texts for this model.
    assert_eq!(
        res("safe-distance", &m).text(),
        "always (gap.car1 - 0.5*car1.v >= 0 and gap.car2 - 0.5*car2.v >= 0 and gap.car3 - 0.5*car3.v >= 0)"
    );
    assert_eq!(
        res("authors-accident", &m).text(),
        "always (headway.car1 > 0 and headway.car2 > 0 and headway.car3 > 0)"
    );
    assert_eq!(
        res("platoon-intact", &m).text(),
        "always[90, 100] (abs(spacing.car1) <= 1 and abs(spacing.car2) <= 1 and abs(spacing.car3) <= 1)"
    );
    assert_eq!(BUILTINS.len(), 4);
    for (name, _) in BUILTINS {
        assert!(builtin(name, &m).is_some());
    }
    assert!(builtin("nope", &m).is_none());
}

#[test]
fn signal_errors() {
    let m = nominal();
    check(
        "always gap.car9 > 0",
        &m,
        8,
        "there is no car9: the platoon has 3 followers",
        Some("cars are car1 .. car3"),
    );
    check(
        "car9.v > 0",
        &m,
        1,
        "there is no car9: the platoon has 3 followers",
        Some("car1 .. car3"),
    );
    check(
        "cacc4.accdes > 0",
        &m,
        1,
        "there is no cacc4: the platoon has 3 followers",
        Some("car1 .. car3"),
    );
    check(
        "car0.x > 0",
        &m,
        1,
        "there is no car0: cars are numbered from 1",
        None,
    );
    check(
        "gap.car0 > 0",
        &m,
        1,
        "there is no car0: cars are numbered from 1 (car1 follows the leader)",
        None,
    );
    check(
        "car1.a > 0",
        &m,
        1,
        "`car1` has no output `a`",
        Some("its commanded acceleration is cacc1.accdes"),
    );
    check(
        "car1.vv > 0",
        &m,
        1,
        "`car1` has no output `vv`",
        Some("did you mean `car1.v`?"),
    );
    check(
        "car1.position > 0",
        &m,
        1,
        "`car1` has no output `position`",
        Some("the outputs of car1 are: x, v"),
    );
    check(
        "1 < leader.speed",
        &m,
        5,
        "`leader` has no output `speed`",
        Some("the outputs of leader are: x, v, a"),
    );
    check(
        "cacc1.acc > 0",
        &m,
        1,
        "`cacc1` has no output `acc`",
        Some("the outputs of cacc1 are: accdes"),
    );
    check(
        "gap.cr2 > 0",
        &m,
        1,
        "`gap.cr2` is not a signal",
        Some("did you mean `gap.car2`?"),
    );
    check(
        "spacing.leader > 0",
        &m,
        1,
        "`spacing.leader` is not a signal",
        Some("write spacing.carN, N = 1 .. 3"),
    );
    check(
        "leadr.x > 0",
        &m,
        1,
        "unknown signal `leadr.x`",
        Some("did you mean `leader.x`?"),
    );
    check("x > 0", &m, 1, "unknown signal `x`", Some("signals are leader.x|v|a, carN.x|v, caccN.accdes, gap.carN, spacing.carN, headway.carN (N = 1 .. 3)"));
    let a = attacked();
    check(
        "attack1.input > 0",
        &a,
        1,
        "`attack1` has no output `input`",
        Some("the outputs of attack1 are: output"),
    );
    check(
        "atack1.output > 0",
        &a,
        1,
        "unknown signal `atack1.output`",
        Some("did you mean `attack1.output`?"),
    );
    check(
        "zzz.qqq > 0",
        &a,
        1,
        "unknown signal `zzz.qqq`",
        Some("<attack>.output (attack1)"),
    );
}

#[test]
fn name_errors() {
    let mut m = nominal();
    check(
        "no-colision",
        &m,
        1,
        "unknown property `no-colision`",
        Some("did you mean `no-collision`?"),
    );
    check(
        "true and zebra",
        &m,
        10,
        "unknown property `zebra`",
        Some("the properties are: no-collision, authors-accident, safe-distance, platoon-intact"),
    );
    m.properties = vec![
        PropertySource {
            name: "a".into(),
            formula: "true and b".into(),
        },
        PropertySource {
            name: "b".into(),
            formula: "always a".into(),
        },
        PropertySource {
            name: "bad".into(),
            formula: "always gap.car7 > 0".into(),
        },
        PropertySource {
            name: "broken-syntax".into(),
            formula: "always (".into(),
        },
    ];
    let e = err("a", &m);
    assert_eq!(e.message, "property `a` refers to itself: a -> b -> a");
    assert_eq!(e.property.as_deref(), Some("b"));
    assert_eq!(e.formula, "always a");
    assert_eq!(e.column, 8);
    let e = err("not b", &m);
    assert_eq!(e.message, "property `b` refers to itself: b -> a -> b");
    let e = err("true or bad", &m);
    assert_eq!(e.property.as_deref(), Some("bad"));
    assert_eq!(e.column, 8);
    assert!(
        e.to_string()
            .starts_with("in property `bad`: column 8: there is no car7"),
        "{e}"
    );
    let e = err("broken-syntax and true", &m);
    assert_eq!(e.property.as_deref(), Some("broken-syntax"));
    assert_eq!(e.column, 9);
    assert!(
        e.message
            .contains("expected a formula, found the end of the formula"),
        "{e}"
    );
    let e = err("broken-syntax", &m);
    assert_eq!(e.property.as_deref(), Some("broken-syntax"));
    check(
        "badd",
        &m,
        1,
        "unknown property `badd`",
        Some("did you mean `bad`?"),
    );
}

#[test]
fn window_steps_and_errors() {
    let m = nominal(); // h = 0.1, T = 100
    check(
        "always[10.01, 10.05] true",
        &m,
        7,
        "the window [10.01, 10.05] contains no step of h = 0.1 s",
        Some("steps are at multiples of 0.1 s"),
    );
    check(
        "eventually[100.05,] true",
        &m,
        11,
        "the window [100.05,] starts after the horizon T = 100 s",
        Some("no step that late"),
    );
    check(
        "always[200, 300] true",
        &m,
        7,
        "starts after the horizon",
        Some("seconds from the current step"),
    );
    // Bounds on the grid are kept, ends past the horizon are cut.
    assert!(resolve("always[100, 100] true", &m).is_ok());
    assert!(resolve("always[99.95, 1e9] true", &m).is_ok());
    // abs on both sides, from a formula built in code.
    let f = Formula::Cmp(Comparison {
        lhs: Side::Abs(Linear {
            terms: vec![],
            constant: 1.0,
        }),
        op: CmpOp::Lt,
        rhs: Side::Abs(Linear {
            terms: vec![],
            constant: 2.0,
        }),
        pos: Pos(1),
    });
    let e = compile_formula(&f, &m, &[]).unwrap_err();
    assert_eq!(
        e.message,
        "abs(...) on both sides of a comparison is not linear"
    );
    assert_eq!(e.formula, "abs(1) < abs(2)");
    let ok = compile_formula(&parse("always gap.car1 > 0").unwrap(), &m, &[]).unwrap();
    assert_eq!(ok.text(), "always (gap.car1 > 0)");
}
