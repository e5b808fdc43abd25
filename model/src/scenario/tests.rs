//! The loader's unit tests (the error catalogue is in `model/tests/scenario_errors.rs`).

use super::load;
use crate::attack::AttackKind;
use crate::error::{Origin, ScenarioError};
use crate::model::*;

pub(crate) const PAPER: &str = r#"
name = "t"
h = 0.1
T = 100
master = "jacobi"
precision = "f32-cacc"
[[car]]
x0 = 25
v0 = 5
[[car]]
x0 = 15
v0 = 5
[[car]]
x0 = 5
v0 = 5
[[attack]]
on = "car1.x -> cacc2.x_prec"
kind = "permanent"
attack_time = 10
value = -14
"#;

fn err(text: &str, sets: &[(&str, &str)]) -> ScenarioError {
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    load("s.toml", text, &sets).expect_err("should fail")
}

#[test]
fn paper_scenario_compiles_with_authors_gains() {
    let m = load("s.toml", PAPER, &[]).unwrap();
    assert_eq!(m.steps, 1000);
    assert_eq!(m.cars.len(), 3);
    assert_eq!(m.units(), 8);
    let g = *m.caccs[0].law.rajamani().expect("rajamani");
    // float32 wn = 0.2 promoted: a5 = -(wn*wn) in double.
    let wn = 0.2f32 as f64;
    assert_eq!(g.a, [0.5, 0.5, -1.5 * wn, -(0.5 * wn), -(wn * wn)]);
    let a = &m.attacks[0];
    assert_eq!(a.name, "attack1");
    assert_eq!(m.caccs[1].inputs[slot::X_PREC] as usize, m.layout.attack(0));
    assert_eq!(a.input as usize, m.layout.car_x(0));
    // other consumers of car1.x still see the truth
    assert_eq!(m.caccs[0].inputs[slot::X] as usize, m.layout.car_x(0));
    assert_eq!(a.schedule.as_ref().unwrap().first_active(), Some(101));
}

#[test]
fn overrides_apply_and_are_located() {
    let m = load(
        "s.toml",
        PAPER,
        &[
            ("attack1.value".into(), "14".into()),
            ("h".into(), "0.05".into()),
            ("car2.x0".into(), "16".into()),
        ],
    )
    .unwrap();
    assert_eq!(m.attacks[0].value, AttackValue::Const(Param::Point(14.0)));
    assert_eq!(m.steps, 2000);
    assert_eq!(m.cars[1].x0, Param::Point(16.0));
    let m = load(
        "s.toml",
        PAPER,
        &[
            ("attack1.kind".into(), "periodic".into()),
            ("attack1.period".into(), "1.5".into()),
        ],
    )
    .unwrap();
    assert_eq!(m.attacks[0].timing.kind, AttackKind::Periodic);
    let m = load(
        "s.toml",
        PAPER,
        &[("attack1.value".into(), "[0, 14]".into())],
    )
    .unwrap();
    assert_eq!(
        m.attacks[0].value,
        AttackValue::Const(Param::Range(0.0, 14.0))
    );
    let e = err(PAPER, &[("attack1.vaule", "3")]);
    assert_eq!(
        e.origin,
        Origin::Set {
            key: "attack1.vaule".into()
        }
    );
    assert!(e.to_string().contains("did you mean `value`"), "{e}");
    let e = err(PAPER, &[("h", "-1")]);
    assert_eq!(e.origin, Origin::Set { key: "h".into() });
    let e = err(PAPER, &[("attack2.value", "1")]);
    assert!(
        e.message
            .contains("no attack, link, detector or table is named `attack2`"),
        "{e}"
    );
    let e = err(PAPER, &[("car9.x0", "1")]);
    assert!(e.message.contains("car9 does not exist"), "{e}");
    let e = err(PAPER, &[("attack1.value", "[1, 2, 3]")]);
    assert_eq!(
        e.origin,
        Origin::Set {
            key: "attack1.value".into()
        }
    );
    let e = err(PAPER, &[("master", "jacobii")]);
    assert!(e.to_string().contains("did you mean `jacobi`"), "{e}");
}

#[test]
fn count_followers_and_set_materialises_cars() {
    let text = "[followers]\ncount = 4\n";
    let m = load("s.toml", text, &[]).unwrap();
    assert_eq!(m.cars.len(), 4);
    assert_eq!(m.cars[0].x0, Param::Point(40.0 - 19.0));
    assert_eq!(m.cars[3].x0, Param::Point(40.0 - 4.0 * 19.0));
    let m = load("s.toml", text, &[("car3.v0".into(), "7".into())]).unwrap();
    assert_eq!(m.cars[2].v0, Param::Point(7.0));
    assert_eq!(m.cars[1].v0, Param::Point(10.0));
}

#[test]
fn located_errors() {
    let e = err("h = 0.1\nT = 100.05\n[followers]\ncount = 3\n", &[]);
    assert_eq!(e.origin, Origin::File { line: 2, column: 5 });
    assert!(e.message.contains("not a whole number of steps"), "{e}");
    let e = err("[followers]\ncount = 0\n", &[]);
    assert!(e.message.contains("at least one follower"), "{e}");
    let e = err("", &[]);
    assert!(e.message.contains("no followers"), "{e}");
    let e = err("[followers]\ncount = 3\n[[attack]]\non = \"car1.x -> cacc3.x_prec\"\nattack_time = 10\nvalue = 1\n", &[]);
    assert!(e.message.contains("cacc3.x_prec is fed by car2.x"), "{e}");
    assert_eq!(e.origin, Origin::File { line: 4, column: 6 });
    let e = err("[followers]\ncount = 3\n[[attack]]\non = \"car1.x -> cacc2.x_perc\"\nattack_time = 10\nvalue = 1\n", &[]);
    assert!(e.to_string().contains("did you mean `cacc2.x_prec`"), "{e}");
    let e = err("[followers]\ncount = 3\n[[attack]]\non = \"car1.x -> cacc2.x_prec\"\nattack_time = 10.05\nvalue = 1\n", &[]);
    assert!(e.message.contains("not on the step grid"), "{e}");
    let e = err("[followers]\ncount = 3\n[[attack]]\non = \"car1.x -> cacc2.x_prec\"\nkind = \"periodic\"\nperiod = 0.01\nattack_time = 10\nvalue = 1\n", &[]);
    assert!(e.message.contains("shorter than one step"), "{e}");
    let e = err("connections = [\"car1.x -> cacc3.x_prec\", \"car2.x -> cacc3.x_prec\"]\n[followers]\ncount = 3\n", &[]);
    assert!(e.message.contains("already has a source"), "{e}");
    let e = err("h = nan\n[followers]\ncount = 3\n", &[]);
    assert!(e.message.contains("finite"), "{e}");
    let e = err("[followers]\ncount = 1000000\n", &[]);
    assert!(e.message.contains("at most 100000"), "{e}");
    let e = err("master = \"synchronous\"\nconnections = [\"cacc2.accdes -> cacc1.acc_prec\"]\n[followers]\ncount = 2\n", &[]);
    assert!(e.message.contains("algebraic loop"), "{e}");
}

#[test]
fn synchronous_order_is_topological() {
    let text = "master = \"synchronous\"\n[followers]\ncount = 3\n[[attack]]\non = \"cacc1.accdes -> cacc2.acc_prec\"\nattack_time = 10\nvalue = 1\n";
    let m = load("s.toml", text, &[]).unwrap();
    let pos = |u: Algebraic| m.order.iter().position(|&x| x == u).unwrap();
    assert!(pos(Algebraic::Cacc(0)) < pos(Algebraic::Attack(0)));
    assert!(pos(Algebraic::Attack(0)) < pos(Algebraic::Cacc(1)));
    assert!(pos(Algebraic::Cacc(1)) < pos(Algebraic::Cacc(2)));
}
