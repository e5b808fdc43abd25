//! One test per kind of input error the issue lists: each checks the exact
//! origin (line and column, or the `--set` key), that the message says what
//! was expected and what was found, and the help where the fix is obvious.

use platoon_model::scenario::{MAX_ATTACK_STEPS, MAX_FOLLOWERS, MAX_STEPS};
use platoon_model::{load, Origin, ScenarioError};

/// Three followers with the authors' wiring and one attack on car1.x -> cacc2.x_prec.
const BASE: &str = "h = 0.1
T = 100
[followers]
count = 3
[[attack]]
on = \"car1.x -> cacc2.x_prec\"
attack_time = 10
value = -14
";

fn err(text: &str, sets: &[(&str, &str)]) -> ScenarioError {
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    match load("s.toml", text, &sets) {
        Ok(_) => panic!("loaded:\n{text}\nwith {sets:?}"),
        Err(e) => e,
    }
}

#[track_caller]
fn at(e: &ScenarioError, line: usize, column: usize) {
    assert_eq!(e.origin, Origin::File { line, column }, "{e}");
    assert!(
        e.to_string()
            .starts_with(&format!("s.toml:{line}:{column}: ")),
        "{e}"
    );
}

#[track_caller]
fn set(e: &ScenarioError, key: &str) {
    assert_eq!(e.origin, Origin::Set { key: key.into() }, "{e}");
}

#[track_caller]
fn says(e: &ScenarioError, parts: &[&str]) {
    for p in parts {
        assert!(e.message.contains(p), "{p:?} not in {:?}", e.message);
    }
}

#[track_caller]
fn helps(e: &ScenarioError, text: &str) {
    let h = e.help.as_deref().unwrap_or_else(|| panic!("no help: {e}"));
    assert!(h.contains(text), "{text:?} not in help {h:?}");
}

#[test]
fn misspelt_fields_are_located_with_a_suggestion() {
    let e = err(&BASE.replace("value = -14", "vaule = -14"), &[]);
    at(&e, 8, 1);
    says(&e, &["unknown field `vaule`", "expected one of", "`value`"]);
    helps(&e, "did you mean `value`?");
    // A field no table has: the help lists the allowed ones.
    let e = err(&format!("{BASE}[broken]\nzzzzzz = 1\n"), &[]);
    at(&e, 10, 1);
    says(&e, &["unknown field `zzzzzz`"]);
    helps(&e, "the fields allowed here are: window, tolerance");
    // The same through --set.
    let e = err(BASE, &[("attack1.vaule", "3")]);
    set(&e, "attack1.vaule");
    helps(&e, "did you mean `value`?");
    let e = err(BASE, &[("master", "jacobii")]);
    set(&e, "master");
    says(
        &e,
        &["unknown variant `jacobii`", "`jacobi`", "`synchronous`"],
    );
    helps(&e, "did you mean `jacobi`?");
}

#[test]
fn misspelt_ports_are_located_with_a_suggestion() {
    let e = err(&BASE.replace("x_prec", "x_perc"), &[]);
    at(&e, 6, 6);
    says(&e, &["cacc2 has no input `x_perc`"]);
    helps(&e, "did you mean `cacc2.x_prec`?");
    let e = err(&BASE.replace("car1.x ->", "car1.speed ->"), &[]);
    at(&e, 6, 6);
    says(&e, &["car1 has no output `speed`"]);
    helps(&e, "the outputs of car1 are: x, v");
    // An input where an output belongs.
    let e = err(&BASE.replace("car1.x ->", "car1.accel ->"), &[]);
    says(
        &e,
        &["`car1.accel` is an input", "from an output to an input"],
    );
}

#[test]
fn wrong_types_say_what_was_expected_and_found() {
    let e = err("h = \"fast\"\n[followers]\ncount = 3\n", &[]);
    at(&e, 1, 5);
    assert_eq!(
        e.message,
        "invalid type: string \"fast\", expected a number"
    );
    let e = err("[followers]\ncount = 1.5\n", &[]);
    at(&e, 2, 9);
    assert_eq!(
        e.message,
        "invalid type: floating point `1.5`, expected an integer"
    );
    let e = err("leader = [1, 2]\n[followers]\ncount = 3\n", &[]);
    at(&e, 1, 10);
    assert_eq!(e.message, "expected a table, found an array");
    helps(&e, "write a [leader] table");
    let e = err("master = 3\n[followers]\ncount = 3\n", &[]);
    at(&e, 1, 10);
    assert_eq!(e.message, "invalid type: integer `3`, expected a string");
    let e = err("car = 3\n", &[]);
    at(&e, 1, 7);
    says(&e, &["expected [[car]] tables", "found an integer"]);
    let e = err("h = 99999999999999999999\n[followers]\ncount = 3\n", &[]);
    at(&e, 1, 5);
    says(&e, &["expected a number", "99999999999999999999", "64-bit"]);
    let e = err(BASE, &[("attack1.value", "periodic")]);
    set(&e, "attack1.value");
    says(&e, &["string \"periodic\"", "expected a number"]);
}

#[test]
fn non_finite_numbers_are_rejected() {
    let e = err("h = nan\n[followers]\ncount = 3\n", &[]);
    at(&e, 1, 5);
    assert_eq!(e.message, "expected a finite number, found NaN");
    let e = err(&BASE.replace("value = -14", "value = [0, inf]"), &[]);
    at(&e, 8, 9);
    assert_eq!(e.message, "expected finite bounds, found [0, inf]");
    let e = err(BASE, &[("car2.x0", "-inf")]);
    set(&e, "car2.x0");
    assert_eq!(e.message, "expected a finite number, found -inf");
    // The key is said once: the field is the key.
    assert_eq!(
        e.to_string(),
        "--set car2.x0: expected a finite number, found -inf"
    );
    // Rust's spelling of NaN is read as a number, then refused for what it is.
    let e = err(BASE, &[("attack1.attack_time", "NaN")]);
    assert_eq!(
        e.to_string(),
        "--set attack1.attack_time: expected a finite number, found NaN"
    );
}

#[test]
fn step_size_must_be_positive() {
    for (h, found) in [("0", "0"), ("-0.1", "-0.1"), ("-0.0", "-0")] {
        let e = err(&BASE.replace("h = 0.1", &format!("h = {h}")), &[]);
        at(&e, 1, 5);
        assert_eq!(e.message, format!("expected a number > 0, found {found}"));
        assert_eq!(e.field.as_deref(), Some("h"));
    }
    let e = err(BASE, &[("h", "0")]);
    set(&e, "h");
    assert_eq!(e.to_string(), "--set h: expected a number > 0, found 0");
}

#[test]
fn horizon_must_be_a_whole_number_of_steps() {
    let e = err(&BASE.replace("T = 100", "T = 100.05"), &[]);
    at(&e, 2, 5);
    says(
        &e,
        &["T = 100.05 s", "not a whole number of steps of h = 0.1 s"],
    );
    helps(&e, "use T = 100 or T = 100.1");
    // With T not given, the h that breaks the default T = 100 is to blame.
    let e = err("h = 0.3\n[followers]\ncount = 3\n", &[]);
    at(&e, 1, 5);
    assert_eq!(e.field.as_deref(), Some("h"));
    helps(&e, "use T = 99.9 or T = 100.2");
    let e = err(BASE, &[("T", "0.05")]);
    set(&e, "T");
    helps(&e, "use T = 0.1");
}

#[test]
fn attack_times_must_be_on_the_step_grid() {
    let e = err(
        &BASE.replace("attack_time = 10", "attack_time = 10.55"),
        &[],
    );
    at(&e, 7, 15);
    assert_eq!(e.message, "10.55 s is not on the step grid of h = 0.1 s");
    // Clean grid times, not 10.600000000000001.
    assert_eq!(
        e.help.as_deref(),
        Some("use a multiple of h, e.g. 10.5 or 10.6")
    );
    let e = err(BASE, &[("attack1.attack_time", "[10, 12.35]")]);
    set(&e, "attack1.attack_time");
    assert_eq!(
        e.help.as_deref(),
        Some("use a multiple of h, e.g. 12.3 or 12.4")
    );
    let e = err(BASE, &[("attack1.attack_time", "-1")]);
    assert_eq!(
        e.to_string(),
        "--set attack1.attack_time: expected a time >= 0, found -1"
    );
    let e = err(BASE, &[("attack1.attack_time", "100.1")]);
    says(&e, &["starts at 100.1 s, after the horizon T = 100 s"]);
}

#[test]
fn a_period_shorter_than_one_step_is_rejected() {
    let text = BASE.replace(
        "value = -14",
        "value = -14\nkind = \"periodic\"\nperiod = 0.05",
    );
    let e = err(&text, &[]);
    at(&e, 10, 10);
    assert_eq!(
        e.message,
        "a period of 0.05 s is shorter than one step h = 0.1 s"
    );
    let e = err(
        BASE,
        &[("attack1.kind", "periodic"), ("attack1.period", "0")],
    );
    set(&e, "attack1.period");
    says(&e, &["a period of 0 s is shorter than one step h = 0.1 s"]);
    // Missing where needed: located at the attack, with the authors' value as the fix.
    let e = err(BASE, &[("attack1.kind", "periodic")]);
    says(&e, &["a periodic attack needs `period`"]);
    helps(&e, "period = 1.5");
}

#[test]
fn a_platoon_needs_followers() {
    let e = err("[followers]\ncount = 0\n", &[]);
    at(&e, 2, 9);
    assert_eq!(e.message, "a platoon needs at least one follower, found 0");
    let e = err("h = 0.1\n", &[]);
    at(&e, 1, 1);
    says(
        &e,
        &[
            "no followers",
            "expected [followers] count = N or [[car]] tables",
        ],
    );
    helps(&e, "add [followers] count = N");
    let e = err("h = 0.1\n[followers]\nlength = 4\n", &[]);
    at(&e, 2, 1);
    let e = err("[followers]\ncount = 3\n", &[("followers.count", "-2")]);
    set(&e, "followers.count");
    says(&e, &["at least one follower, found -2"]);
}

#[test]
fn connections_must_name_existing_ports() {
    let e = err(
        "connections = [\"car99.x -> cacc1.x_prec\"]\n[followers]\ncount = 3\n",
        &[],
    );
    at(&e, 1, 16);
    assert_eq!(
        e.message,
        "there is no unit `car99`: the platoon has 3 followers"
    );
    helps(&e, "the units are: leader, car1..car3, cacc1..cacc3");
    let e = err(
        "connections = [\"leader.x -> cacc1.x_lead\"]\n[followers]\ncount = 3\n",
        &[],
    );
    at(&e, 1, 16);
    says(&e, &["cacc1 has no input `x_lead`"]);
    helps(&e, "did you mean `cacc1.x_leader`?");
    let e = err(
        "connections = [\"car1.x cacc2.x_prec\"]\n[followers]\ncount = 3\n",
        &[],
    );
    says(&e, &["`car1.x cacc2.x_prec` is not a connection"]);
    helps(&e, "unit.port -> unit.port");
    // Regression: `car0` underflowed the car index (a debug-build panic).
    let e = err(
        "connections = [\"car0.x -> cacc1.x\"]\n[followers]\ncount = 1\n",
        &[],
    );
    at(&e, 1, 16);
    assert_eq!(
        e.message,
        "there is no unit `car0`: cars and controllers are numbered from 1"
    );
    let e = err(
        "connections = [\"car1.x -> cacc0.x\"]\n[followers]\ncount = 1\n",
        &[],
    );
    says(&e, &["no unit `cacc0`"]);
}

#[test]
fn an_input_takes_one_connection() {
    let text = "connections = [\n  \"car1.x -> cacc3.x_prec\",\n  \"car2.x -> cacc3.x_prec\",\n]\n[followers]\ncount = 3\n";
    let e = err(text, &[]);
    at(&e, 3, 3);
    assert_eq!(
        e.message,
        "cacc3.x_prec already has a source: an earlier connection (line 2) feeds it"
    );
    helps(&e, "remove one of them");
    // With wiring = "none", unconnected inputs are listed.
    let e = err("wiring = \"none\"\n[followers]\ncount = 1\n", &[]);
    at(&e, 1, 10);
    says(
        &e,
        &["9 inputs have no source: car1.accel, cacc1.acc_leader"],
    );
    helps(&e, "connect them in `connections`");
}

#[test]
fn an_attack_must_sit_on_an_existing_connection() {
    let e = err(&BASE.replace("cacc2.x_prec", "cacc3.x_prec"), &[]);
    at(&e, 6, 6);
    assert_eq!(
        e.message,
        "there is no connection car1.x -> cacc3.x_prec: cacc3.x_prec is fed by car2.x"
    );
    helps(&e, "on = \"car2.x -> cacc3.x_prec\"");
    let e = err(BASE, &[("attack1.on", "leader.v -> cacc2.v_prec")]);
    set(&e, "attack1.on");
    says(
        &e,
        &[
            "there is no connection leader.v -> cacc2.v_prec",
            "fed by car1.v",
        ],
    );
    let e = err(BASE, &[("attack2.value", "1")]);
    set(&e, "attack2.value");
    says(
        &e,
        &["no attack, link, detector or table is named `attack2`"],
    );
    helps(&e, "did you mean `attack1`?");
}

#[test]
fn scenarios_too_large_to_hold_name_the_limit() {
    let e = err("[followers]\ncount = 1000000\n", &[]);
    at(&e, 2, 9);
    assert_eq!(
        e.message,
        format!("1000000 followers is more than this tool holds (at most {MAX_FOLLOWERS})")
    );
    let e = err(BASE, &[("h", "1e-7")]);
    set(&e, "h");
    assert_eq!(
        e.message,
        format!(
            "T / h = 1000000000 steps is more than this tool holds (at most {MAX_STEPS} steps)"
        )
    );
    helps(&e, "increase h or shorten T");
    let e = err(BASE, &[("T", "1e300"), ("h", "1e-300")]);
    set(&e, "T");
    says(&e, &["inf steps is more than this tool holds"]);
    // Schedules are built at load time: steps x attacks is bounded, before any is built.
    let mut text = String::from("h = 1e-6\n[followers]\ncount = 3\n");
    for _ in 0..3 {
        text.push_str("[[attack]]\non = \"car1.x -> cacc2.x_prec\"\nattack_time = 10\nvalue = 1\n");
    }
    let e = err(&text, &[]);
    at(&e, 8, 1);
    assert_eq!(
        e.message,
        format!("3 attacks over 100000000 steps is more than this tool holds (steps x attacks at most {MAX_ATTACK_STEPS}, so at most 1 at this h and T)")
    );
    helps(&e, "increase h, shorten T, or use fewer attacks");
    let mut text = String::from("[followers]\ncount = 3\n");
    for _ in 0..1001 {
        text.push_str("[[attack]]\non = \"car1.x -> cacc2.x_prec\"\nattack_time = 10\nvalue = 1\n");
    }
    let e = err(&text, &[]);
    at(&e, 3 + 4 * 1000, 1);
    says(
        &e,
        &["1001 attacks is more than this tool holds (at most 1000)"],
    );
}

#[test]
fn set_errors_print_the_key_once() {
    let e = err(BASE, &[("attack1.attack_time", "10.05")]);
    let shown = e.to_string();
    assert!(
        shown.starts_with("--set attack1.attack_time: 10.05 s is not on the step grid"),
        "{shown}"
    );
    assert_eq!(shown.matches("attack1.attack_time").count(), 1, "{shown}");
    // A key other than the field still names both (an alias here).
    let e = err(BASE, &[("attack1.start", "10.05")]);
    assert!(
        e.to_string()
            .starts_with("--set attack1.start: attack1.attack_time: 10.05 s"),
        "{e}"
    );
    // A file error names file position and field.
    let e = err(
        &BASE.replace("attack_time = 10", "attack_time = 10.05"),
        &[],
    );
    assert!(
        e.to_string()
            .starts_with("s.toml:7:15: attack1.attack_time: 10.05 s is not on the step grid"),
        "{e}"
    );
}

#[test]
fn property_formulas_are_parsed_at_load() {
    let text = format!("{BASE}[[property]]\nname = \"close\"\nformula = \"always gap.car1 >\"\n");
    let e = err(&text, &[]);
    at(&e, 11, 11);
    assert_eq!(e.field.as_deref(), Some("property[1].formula"));
    assert!(
        e.message
            .starts_with("the formula of `close` does not parse: column 18: "),
        "{e}"
    );
    let pe = platoon_model::property::parse("always gap.car1 >").unwrap_err();
    assert!(e.message.ends_with(&pe.message), "{e}");
    assert_eq!(e.help, pe.help);
    // A good formula loads and is kept as written.
    let text = format!("{BASE}[[property]]\nname = \"close\"\nformula = \"always gap.car1 > 2\"\n");
    let m = load("s.toml", &text, &[]).unwrap();
    assert_eq!(m.properties[0].formula, "always gap.car1 > 2");
}

#[test]
fn property_names_must_be_names_and_not_built_ins() {
    let prop = |name: &str| format!("{BASE}[[property]]\nname = \"{name}\"\nformula = \"true\"\n");
    let e = err(&prop("no-collision"), &[]);
    at(&e, 10, 8);
    assert_eq!(
        e.message,
        "`no-collision` is the name of a built-in property; a scenario property cannot shadow it"
    );
    helps(&e, "another name");
    for b in platoon_model::property::BUILTINS {
        err(&prop(b.0), &[]);
    }
    let e = err(&prop("always"), &[]);
    at(&e, 10, 8);
    assert_eq!(
        e.message,
        "expected a property name, found the keyword `always`"
    );
    let e = err(&prop("2fast"), &[]);
    assert_eq!(e.message, "expected a property name, found `2fast`");
    helps(&e, "starting with a letter or _");
    let e = err(&prop("a--b"), &[]);
    says(&e, &["found `a--b`"]);
    let text = format!("{BASE}[[property]]\nname = \"p\"\nformula = \"true\"\n[[property]]\nname = \"p\"\nformula = \"false\"\n");
    let e = err(&text, &[]);
    at(&e, 13, 8);
    assert_eq!(e.message, "two properties are named `p`");
}

#[test]
fn derived_values_that_overflow_are_rejected() {
    // Default positions: leader.x0 - spacing per car.
    let e = err(
        "[followers]\ncount = 3\nspacing = 1e308\n[leader]\nx0 = -1e308\n",
        &[],
    );
    at(&e, 3, 11);
    says(&e, &["car1's default position", "is not a finite number"]);
    helps(&e, "give car1.x0");
    // The float32 controller cannot hold a gain beyond float32's range.
    let e = err(
        "precision = \"f32-cacc\"\n[gains]\nC1 = 1e39\n[followers]\ncount = 1\n",
        &[],
    );
    at(&e, 3, 6);
    assert_eq!(e.field.as_deref(), Some("gains.C1"));
    assert_eq!(
        e.message,
        "expected a number within float32's range (|x| <= 3.4028235e38), found 1e39"
    );
    // Gains derived from huge parameters are not finite.
    let e = err("[gains]\nxi = 1e200\n[followers]\ncount = 1\n", &[]);
    at(&e, 2, 6);
    says(&e, &["give gains that are not finite numbers"]);
    // A car's own gains are blamed on the car.
    let e = err("[[car]]\nx0 = 20\n[car.gains]\nxi = 0.5\n", &[]);
    at(&e, 4, 6);
    assert_eq!(e.field.as_deref(), Some("car1.gains.xi"));
}

#[test]
fn overrides_that_build_nothing_useful_are_rejected() {
    let e = err(BASE, &[("a.b.c.d.e.f.g.h.i", "1")]);
    set(&e, "a.b.c.d.e.f.g.h.i");
    says(&e, &["has 9 parts; no scenario key has more than 8"]);
    let e = err(BASE, &[("car9.x0", "1")]);
    set(&e, "car9.x0");
    assert_eq!(
        e.message,
        "car9 does not exist: the scenario has 3 followers"
    );
    helps(&e, "use car1..car3");
    // Meant as TOML (it opens an array), so its TOML error shows, not "found a string".
    let e = err(BASE, &[("attack1.value", "[1, 2")]);
    set(&e, "attack1.value");
    assert!(e.message.starts_with("not a TOML value: "), "{e}");
    let e = err(BASE, &[("h", "")]);
    set(&e, "h");
    assert_eq!(e.message, "the value is empty");
    // A bare word is a string, escaped as TOML escapes (Rust's `\u{301}` is not TOML).
    let e = err(BASE, &[("h", "e\u{301}\u{7}")]);
    set(&e, "h");
    // serde quotes the string it found as Rust's Debug does.
    assert_eq!(
        e.message,
        format!(
            "invalid type: string {:?}, expected a number",
            "e\u{301}\u{7}"
        )
    );
    let m = load("s.toml", BASE, &[("name".into(), "e\u{301}\u{7}".into())]).unwrap();
    assert_eq!(m.name, "e\u{301}\u{7}");
}

#[test]
fn a_period_longer_than_the_horizon_is_rejected() {
    // Regression: the paper listing's period arithmetic overflowed (a debug-build
    // panic in Schedule::build) for a period of 1e300 s.
    for semantics in ["paper-listing", "authors-fmu"] {
        let text = BASE.replace(
            "value = -14",
            &format!(
                "value = -14\nkind = \"periodic\"\nsemantics = \"{semantics}\"\nperiod = 1e300"
            ),
        );
        let e = err(&text, &[]);
        at(&e, 11, 10);
        assert_eq!(
            e.message,
            "a period of 1e300 s is longer than the horizon T = 100 s"
        );
        helps(&e, "kind = \"permanent\"");
    }
    // The horizon itself is a period.
    let m = load(
        "s.toml",
        BASE,
        &[
            ("attack1.kind".into(), "periodic".into()),
            ("attack1.period".into(), "100".into()),
        ],
    )
    .unwrap();
    assert_eq!(m.attacks[0].timing.period, 100.0);
}

const PLEXE: &str = "master = \"synchronous\"\n[engine]\ntau = 0.5\n[[car]]\nx0 = 20\n";

#[test]
fn controller_gains_of_another_kind_are_refused() {
    let e = err(
        &format!("{PLEXE}[controller]\nkind = \"acc\"\nkd = 0.7\n"),
        &[],
    );
    assert_eq!(e.field.as_deref(), Some("controller.kd"));
    assert!(e.message.contains("acc has no gain `kd`"), "{e}");
    assert!(e.help.as_deref().unwrap_or("").contains("headway"), "{e}");
    at(&e, 8, 6);
}

#[test]
fn ploeg_on_point_mass_cars_asks_for_an_engine() {
    let e = err("[[car]]\nx0 = 20\ncontroller = { kind = \"ploeg\" }\n", &[]);
    assert_eq!(e.field.as_deref(), Some("car1.controller.kind"));
    assert!(e.message.contains("actual acceleration"), "{e}");
    assert!(e.help.as_deref().unwrap_or("").contains("[engine]"), "{e}");
}

#[test]
fn an_unknown_controller_kind_lists_the_kinds() {
    let e = err(&format!("{PLEXE}[controller]\nkind = \"plog\"\n"), &[]);
    assert_eq!(e.field.as_deref(), Some("controller.kind"));
    assert!(e.message.contains("ploeg"), "{e}");
}

#[test]
fn engine_bounds_and_point_mass_options_are_checked() {
    let e = err(PLEXE, &[("engine.u_min", "3"), ("engine.u_max", "1")]);
    assert!(e.message.contains("u_min <= u_max"), "{e}");
    let e = err(PLEXE, &[("engine.decel", "-1")]);
    assert_eq!(e.field.as_deref(), Some("engine.decel"));
    let e = err(&format!("{PLEXE}[limits]\naccel_max = 2\n"), &[]);
    assert_eq!(e.field.as_deref(), Some("limits"));
    assert!(
        e.help.as_deref().unwrap_or("").contains("engine.accel"),
        "{e}"
    );
    let e = err(&format!("integrator = \"zoh\"\n{PLEXE}"), &[]);
    assert_eq!(e.field.as_deref(), Some("integrator"));
    let e = err("[[car]]\nx0 = 20\na0 = 1\n", &[]);
    assert!(e.message.contains("no engine"), "{e}");
}

#[test]
fn the_float32_controller_is_rajamanis_only() {
    let e = err(
        &format!("precision = \"f32-cacc\"\n{PLEXE}[controller]\nkind = \"cacc-plexe\"\n"),
        &[],
    );
    assert_eq!(e.field.as_deref(), Some("precision"));
    at(&e, 1, 13);
}

#[test]
fn plexe_gains_are_settable_and_per_car() {
    let text = format!("{PLEXE}[[car]]\nx0 = 10\ncontroller = {{ kind = \"flatbed\", kp = 3 }}\n[controller]\nkind = \"ploeg\"\n");
    let sets = [("controller.kp".to_string(), "0.4".to_string())];
    let m = load("s.toml", &text, &sets).expect("load");
    match (&m.caccs[0].law, &m.caccs[1].law) {
        (platoon_model::Law::Ploeg(p), platoon_model::Law::Flatbed(f)) => {
            assert_eq!((p.kp, p.kd, p.headway), (0.4, 0.7, 0.5));
            assert_eq!((f.kp, f.ka), (3.0, 2.4));
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(m.time_gap, vec![0.5, 0.0]);
    assert!(m.layout.engine);
    assert_eq!(m.output_name(m.layout.car_u(1)), "car2.u");
}

#[test]
fn fallback_tables_are_checked_like_controller_tables() {
    let text =
        format!("{PLEXE}[controller]\nkind = \"cacc-plexe\"\nfallback = {{ at = 10, kd = 1 }}\n");
    let e = err(&text, &[]);
    assert_eq!(e.field.as_deref(), Some("controller.fallback.kd"));
    assert!(e.message.contains("acc has no gain `kd`"), "{e}");
    let text = format!("{PLEXE}[controller]\nkind = \"cacc-plexe\"\nstale = 0.5\n");
    let e = err(&text, &[]);
    assert_eq!(e.field.as_deref(), Some("controller.stale"));
    assert!(
        e.help
            .as_deref()
            .unwrap_or("")
            .contains("fallback = { stale"),
        "{e}"
    );
    let text =
        format!("{PLEXE}[controller]\nkind = \"cacc-plexe\"\nfallback = {{ headway = 1 }}\n");
    let e = err(&text, &[]);
    assert!(e.message.contains("`at` (a time) or `stale`"), "{e}");
    let text = format!("{PLEXE}[controller]\nfallback = {{ at = 1, kind = \"ploeg\" }}\n");
    let e = err(&text, &[]);
    assert_eq!(e.field.as_deref(), Some("controller.fallback.kind"));
}
