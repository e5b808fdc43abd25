//! Fuzzing the scenario loader (issue: "no input may make it panic"): random
//! bytes and unicode, random documents over the scenario vocabulary, mutated
//! bundled specs, and random `--set` overrides. Every case must load or fail
//! with a non-empty message located in the text or at a `--set` key it was
//! given; a loaded model must be well-formed. 12 500 cases in all.
//!
//! `FUZZ_SCALE=N` multiplies every case count (for long local runs).

use platoon_model::scenario::MAX_STEPS;
use platoon_model::{load, Model, Origin, Param};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestError, TestRunner};
use std::cell::Cell;

// ---------------------------------------------------------------- harness

/// Loads `text` with `sets`: Ok(true) for a model, Ok(false) for a well-formed error.
fn check(text: &str, sets: &[(String, String)]) -> Result<bool, TestCaseError> {
    match load("fuzz.toml", text, sets) {
        Ok(m) => {
            well_formed(&m)?;
            Ok(true)
        }
        Err(e) => {
            prop_assert!(!e.message.trim().is_empty(), "empty message: {e:?}");
            let shown = e.to_string();
            match &e.origin {
                Origin::File { line, column } => {
                    let lines: Vec<&str> = text.split('\n').collect();
                    prop_assert!(
                        *line >= 1 && *line <= lines.len(),
                        "line {line} outside the text ({} lines): {shown}",
                        lines.len()
                    );
                    let width = lines[line - 1].chars().count();
                    prop_assert!(
                        *column >= 1 && *column <= width + 1,
                        "column {column} outside line {line} ({width} characters): {shown}"
                    );
                    let prefix = format!("fuzz.toml:{line}:{column}: ");
                    prop_assert!(shown.starts_with(&prefix), "{}", shown);
                }
                Origin::Set { key } => {
                    prop_assert!(
                        sets.iter().any(|(k, _)| k == key),
                        "--set {key} was not given: {shown}"
                    );
                    let prefix = format!("--set {key}: ");
                    prop_assert!(shown.starts_with(&prefix), "{}", shown);
                }
                Origin::Nowhere => {
                    return Err(TestCaseError::fail(format!("unlocated error: {shown}")))
                }
            }
            Ok(false)
        }
    }
}

/// What every consumer of a loaded model relies on.
fn well_formed(m: &Model) -> Result<(), TestCaseError> {
    prop_assert!(m.h.is_finite() && m.h > 0.0, "h = {}", m.h);
    prop_assert!((1..=MAX_STEPS).contains(&m.steps), "steps = {}", m.steps);
    prop_assert!(!m.cars.is_empty());
    prop_assert_eq!(m.caccs.len(), m.cars.len());
    prop_assert_eq!(m.car_accel.len(), m.cars.len());
    prop_assert_eq!(m.target_spacing.len(), m.cars.len());
    prop_assert_eq!(m.layout.followers, m.cars.len());
    prop_assert_eq!(m.layout.attacks, m.attacks.len());
    let finite = |p: Param| p.lo().is_finite() && p.hi().is_finite() && p.lo() <= p.hi();
    prop_assert!(finite(m.leader.x0) && finite(m.leader.v0));
    prop_assert!(m.leader.length.is_finite() && m.leader.length > 0.0);
    for (i, c) in m.cars.iter().enumerate() {
        prop_assert!(finite(c.x0) && finite(c.v0), "car{}: {c:?}", i + 1);
        prop_assert!(c.length.is_finite() && c.length > 0.0);
        prop_assert!(m.target_spacing[i].is_finite(), "{:?}", m.target_spacing);
    }
    let outputs = m.layout.len() as u32;
    for c in &m.caccs {
        if let Some(g) = c.law.rajamani() {
            prop_assert!(
                g.a.iter().all(|a| a.is_finite()) && g.len.is_finite() && g.d.is_finite(),
                "{:?}",
                g
            );
        }
        prop_assert!(c.inputs.iter().all(|&s| s < outputs));
    }
    prop_assert!(m.car_accel.iter().all(|&s| s < outputs));
    // What the step function relies on (it would panic otherwise).
    for c in &m.caccs {
        prop_assert!(!c.law.needs_engine() || m.layout.engine, "{:?}", c.law);
    }
    let engines = std::iter::once(m.leader.engine)
        .chain(m.cars.iter().map(|c| c.engine))
        .filter(Option::is_some)
        .count();
    prop_assert_eq!(engines, if m.layout.engine { m.cars.len() + 1 } else { 0 });
    for a in &m.attacks {
        prop_assert!(a.input < outputs);
        if let Some(s) = &a.schedule {
            prop_assert_eq!(s.len(), m.steps + 1);
        }
    }
    prop_assert!(m.broken.window > 0.0 && m.broken.window <= m.horizon() * (1.0 + 1e-12));
    prop_assert!(m.broken.tolerance.is_finite() && m.broken.tolerance > 0.0);
    prop_assert!(m.broken_window_start() <= m.steps);
    Ok(())
}

fn scale() -> u32 {
    std::env::var("FUZZ_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
}

/// Runs `cases` cases of `strategy`, returning how many loaded.
fn fuzz<S: Strategy>(
    cases: u32,
    strategy: S,
    run: impl Fn(&S::Value) -> Result<bool, TestCaseError>,
) -> usize {
    let cases = cases * scale();
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        // Every case is a different input: no global rejection budget needed.
        max_shrink_iters: 2_000,
        ..Config::default()
    });
    let loaded = Cell::new(0usize);
    let result = runner.run(&strategy, |v| {
        if run(&v)? {
            loaded.set(loaded.get() + 1);
        }
        Ok(())
    });
    match result {
        Ok(()) => loaded.get(),
        Err(TestError::Fail(why, input)) => panic!("{why}\nminimal input: {input:#?}"),
        Err(e) => panic!("{e}"),
    }
}

// ---------------------------------------------------------------- values

/// A float moved out of the band that gives legal but huge step counts
/// (h ~ 1e-6 s or T ~ 1e7 s): loading a 1e8-step scenario is legitimate
/// and takes seconds in a debug build.
fn tame(x: f64) -> f64 {
    let a = x.abs();
    if (1e-7..1e-3).contains(&a) || (1e4..1e9).contains(&a) {
        x * 1e30
    } else {
        x
    }
}

/// A float as TOML writes it.
fn toml_float(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        let s = format!("{x:?}");
        if s.contains(['.', 'e', 'E']) {
            s
        } else {
            format!("{s}.0")
        }
    }
}

/// A TOML basic string holding `s`.
fn toml_str(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn number() -> BoxedStrategy<String> {
    prop_oneof![
        3 => prop::sample::select(vec![
            "0", "1", "-1", "2", "3", "4", "10", "15", "25", "100", "0.1", "0.05", "0.2", "0.3",
            "1.5", "10.05", "-14", "14", "-0.0", "0.0", "nan", "-nan", "inf", "-inf", "+inf",
            "1e308", "-1e308", "1.7976931348623157e308", "5e-324", "1e-300", "1e300",
            "9223372036854775807", "-9223372036854775808", "9223372036854775808",
            "99999999999999999999", "0x7f", "0o17", "0b101", "1_000", "1e", "1.", ".5", "--1",
            "0.30000000000000004", "1e15", "-1e15", "4.9e-324",
        ])
        .prop_map(String::from),
        2 => (-1000i64..1000).prop_map(|i| i.to_string()),
        2 => (-200.0f64..200.0).prop_map(toml_float),
        1 => any::<i64>().prop_map(|i| i.to_string()),
        1 => any::<f64>().prop_map(|x| toml_float(tame(x))),
    ]
    .boxed()
}

fn interval() -> BoxedStrategy<String> {
    prop_oneof![
        (number(), number()).prop_map(|(a, b)| format!("[{a}, {b}]")),
        prop::collection::vec(number(), 0..4).prop_map(|v| format!("[{}]", v.join(", "))),
        (number(), number()).prop_map(|(a, b)| format!("{{ each_step = [{a}, {b}] }}")),
        (word(), number()).prop_map(|(k, a)| format!("{{ {k} = [{a}, 1] }}")),
    ]
    .boxed()
}

const CONNECTIONS: [&str; 24] = [
    "car1.x -> cacc2.x_prec",
    "leader.v -> cacc1.v_leader",
    "cacc1.accdes -> cacc2.acc_prec",
    "cacc1.accdes -> car1.accel",
    "leader.a -> cacc1.acc_leader",
    "leader.x -> cacc1.x_prec",
    "car2.x -> cacc3.x_prec",
    "car2.v -> cacc3.v_prec",
    "car1.v -> cacc1.v_me",
    "attack1.output -> cacc1.x",
    "car99.x -> cacc1.x_prec",
    "car1.x -> cacc99.x_prec",
    "car1.x -> cacc2.x_perc",
    "car1.accel -> cacc2.x_prec",
    "car1.x -> car2.x",
    "leader.q -> cacc1.x",
    "car0.x -> cacc1.x",
    "car1.x->cacc2.x_prec",
    "car1.x -> ",
    " -> cacc1.x",
    "->",
    "car1.x",
    "a.b.c -> d.e",
    "car18446744073709551616.x -> cacc1.x",
];

const WORDS: [&str; 40] = [
    "jacobi",
    "synchronous",
    "jacobii",
    "euler",
    "zoh",
    "f64",
    "f32-cacc",
    "authors",
    "none",
    "sine",
    "constant",
    "piecewise",
    "permanent",
    "periodic",
    "window",
    "paper-listing",
    "authors-fmu",
    "attack1",
    "attack2",
    "leader",
    "car1",
    "cacc1",
    "gap",
    "no-collision",
    "platoon-intact",
    "always",
    "my-prop",
    "p_1",
    "-bad",
    "a--b",
    "",
    " ",
    "ünïcødé",
    "名前",
    "x\u{0}y",
    "tab\there",
    "new\nline",
    "quote\"d",
    "back\\slash",
    "🚗",
];

const FORMULAS: [&str; 14] = [
    "always gap.car1 > 0",
    "no-collision",
    "always (gap.car1 > 0 and gap.car2 > 0)",
    "eventually[0, 5] car1.v >= 0",
    "always[10,] abs(spacing.car1) <= 1",
    "always (",
    "always gap.car1 >",
    "",
    "car1.x - car2.x >= 4",
    "my-prop",
    "always[1e308, 1e309] true",
    "((((((((((true))))))))))",
    "not not not false",
    "always gap.car99 > 0 or",
];

fn word() -> BoxedStrategy<String> {
    prop_oneof![
        prop::sample::select(WORDS.to_vec()).prop_map(String::from),
        prop::sample::select(ALL_KEYS.to_vec()).prop_map(String::from),
        "[a-z_][a-z0-9_-]{0,12}",
        any::<String>(),
    ]
    .boxed()
}

fn string() -> BoxedStrategy<String> {
    prop_oneof![
        4 => word().prop_map(|s| toml_str(&s)),
        3 => prop::sample::select(CONNECTIONS.to_vec()).prop_map(toml_str),
        2 => prop::sample::select(FORMULAS.to_vec()).prop_map(toml_str),
        1 => prop::sample::select(vec![
            "'literal'", "'''multi\nline'''", "\"\"\"multi\nline\"\"\"", "\"\\u00e9\"",
            "\"\\uD800\"", "\"unterminated", "'", "\"\\q\"",
        ])
        .prop_map(String::from),
    ]
    .boxed()
}

fn scalar() -> BoxedStrategy<String> {
    prop_oneof![
        4 => number(),
        3 => string(),
        1 => prop::sample::select(vec![
            "true", "false", "1979-05-27", "1979-05-27T07:32:00Z", "07:32:00", "[]", "{}",
        ])
        .prop_map(String::from),
    ]
    .boxed()
}

/// Any TOML value text (and some that are not TOML).
fn value() -> BoxedStrategy<String> {
    scalar()
        .prop_recursive(3, 24, 4, |inner| {
            prop_oneof![
                prop::collection::vec(inner.clone(), 0..4)
                    .prop_map(|v| format!("[{}]", v.join(", "))),
                prop::collection::vec((word(), inner), 0..4).prop_map(|kv| {
                    let kv: Vec<String> = kv
                        .into_iter()
                        .map(|(k, v)| format!("{} = {v}", toml_str(&k)))
                        .collect();
                    format!("{{ {} }}", kv.join(", "))
                }),
            ]
        })
        .boxed()
}

// ---------------------------------------------------------------- documents

const TOP: [&str; 12] = [
    "topology",
    "name",
    "description",
    "h",
    "T",
    "horizon",
    "master",
    "integrator",
    "precision",
    "wiring",
    "connections",
    "attack_time",
];
const LEADER: [&str; 5] = ["x0", "v0", "length", "profile", "kind"];
const PROFILE: [&str; 8] = [
    "kind",
    "amplitude",
    "frequency",
    "phase",
    "offset",
    "accel",
    "times",
    "x0",
];
const FOLLOWERS: [&str; 6] = ["count", "x0", "spacing", "v0", "length", "cars"];
const CAR: [&str; 9] = [
    "x0",
    "v0",
    "length",
    "gains",
    "count",
    "controller",
    "engine",
    "a0",
    "u0",
];
const ENGINE: [&str; 6] = ["tau", "accel", "decel", "u_min", "u_max", "lag"];
const CONTROLLER: [&str; 12] = [
    "kind",
    "headway",
    "lambda",
    "cruise_speed",
    "C1",
    "xi",
    "wn",
    "spacing",
    "kp",
    "kd",
    "ka",
    "fallback",
];
const GAINS: [&str; 12] = [
    "C1", "c1", "xi", "wn", "a1", "a2", "a3", "a4", "a5", "d", "len", "K1",
];
const LIMITS: [&str; 3] = ["accel_min", "accel_max", "accel"];
const ATTACK: [&str; 13] = [
    "shape",
    "cap",
    "delay",
    "name",
    "on",
    "kind",
    "semantics",
    "attack_time",
    "start",
    "period",
    "end",
    "value",
    "vaule",
];
const LINK: [&str; 7] = ["name", "on", "latency", "delay", "beacon", "phase", "loss"];
const NETWORK: [&str; 5] = ["latency", "beacon", "phase", "loss", "on"];
const BROKEN: [&str; 3] = ["window", "tolerance", "windows"];
const PROPERTY: [&str; 3] = ["name", "formula", "formulas"];
const ALL_KEYS: [&str; 23] = [
    "h",
    "T",
    "master",
    "leader",
    "followers",
    "car",
    "gains",
    "limits",
    "attack",
    "broken",
    "property",
    "x0",
    "v0",
    "count",
    "kind",
    "on",
    "value",
    "period",
    "profile",
    "times",
    "accel",
    "formula",
    "window",
];

/// A value shaped for `key` most of the time, anything otherwise.
fn value_for(key: &str) -> BoxedStrategy<String> {
    let q = |v: &[&'static str]| prop::sample::select(v.to_vec()).prop_map(toml_str).boxed();
    let n = |v: &[&'static str]| {
        prop::sample::select(v.to_vec())
            .prop_map(String::from)
            .boxed()
    };
    let typed: BoxedStrategy<String> = match key {
        "h" => n(&["0.1", "0.05", "0.2", "0.3", "1", "0.5", "0.01"]),
        "T" | "horizon" => n(&["100", "10", "20.0", "1", "0.5", "50", "100.05", "3"]),
        "master" => q(&["jacobi", "synchronous"]),
        "integrator" => q(&["euler", "zoh"]),
        "precision" => q(&["f64", "f32-cacc"]),
        "wiring" => q(&["authors", "none"]),
        "connections" => prop::collection::vec(prop::sample::select(CONNECTIONS.to_vec()), 0..4)
            .prop_map(|v| {
                let v: Vec<String> = v.into_iter().map(toml_str).collect();
                format!("[{}]", v.join(", "))
            })
            .boxed(),
        "kind" => q(&[
            "acc",
            "cacc-plexe",
            "ploeg",
            "flatbed",
            "rajamani",
            "sine",
            "constant",
            "piecewise",
            "permanent",
            "periodic",
            "window",
            "none",
        ]),
        "semantics" => q(&["paper-listing", "authors-fmu"]),
        "shape" => q(&["offset", "ramp", "jam", "delay", "replay", "drift"]),
        "topology" => q(&[
            "leader-predecessor",
            "predecessor",
            "two-predecessor",
            "ring",
        ]),
        "controller" => q(&["ploeg"])
            .prop_map(|k| format!("{{ kind = {k} }}"))
            .boxed(),
        "engine" => n(&["{ tau = 0.3 }", "{ tau = -1 }", "{ accel = 0 }", "{}"]),
        "loss" => n(&[
            "{}",
            "{ max_burst = 0.3 }",
            "{ max_burst = 0.3, max_lost = 2, min_dwell = 0.1 }",
            "{ max_burst = 0.1, min_dwell = 0.5 }",
            "{ max_burst = -1 }",
            "{ burst = 1 }",
            "0.5",
        ]),
        "phase" => prop_oneof![number(), interval()].boxed(),
        "fallback" => n(&[
            "{ at = 10 }",
            "{ stale = 0.5 }",
            "{ at = 1, stale = 1 }",
            "{ kd = 1 }",
            "{}",
        ]),
        "on" => prop::sample::select(CONNECTIONS.to_vec())
            .prop_map(toml_str)
            .boxed(),
        "count" => n(&["1", "2", "3", "4", "0", "-1", "100001", "1.5", "\"3\""]),
        "value" | "x0" | "v0" | "amplitude" | "offset" | "attack_time" | "start" => {
            prop_oneof![number(), interval()].boxed()
        }
        "times" | "accel" => prop_oneof![
            prop::collection::vec(number(), 0..5).prop_map(|v| format!("[{}]", v.join(", "))),
            n(&["[0, 20, 40]", "[0.5, 0, -0.5]", "[0]", "1"]),
        ]
        .boxed(),
        "formula" => prop::sample::select(FORMULAS.to_vec())
            .prop_map(toml_str)
            .boxed(),
        "name" => word().prop_map(|s| toml_str(&s)).boxed(),
        "profile" | "gains" => prop::collection::vec(
            (
                prop::sample::select([&PROFILE[..], &GAINS[..]].concat()),
                number(),
            ),
            0..4,
        )
        .prop_map(|kv| {
            let kv: Vec<String> = kv.into_iter().map(|(k, v)| format!("{k} = {v}")).collect();
            format!("{{ kind = \"sine\", {} }}", kv.join(", "))
        })
        .boxed(),
        _ => number(),
    };
    prop_oneof![3 => typed, 1 => value()].boxed()
}

/// `k = v` lines for a table whose keys are `keys`.
fn entries(keys: &'static [&'static str]) -> BoxedStrategy<String> {
    prop::collection::vec(
        prop_oneof![
            8 => prop::sample::select(keys.to_vec()).prop_map(String::from),
            1 => prop::sample::select(ALL_KEYS.to_vec()).prop_map(String::from),
            1 => word().prop_map(|w| toml_str(&w)),
        ]
        .prop_flat_map(|k| {
            let bare = k.trim_matches('"').to_string();
            value_for(&bare).prop_map(move |v| format!("{k} = {v}\n"))
        }),
        0..6,
    )
    .prop_map(|v| v.concat())
    .boxed()
}

fn section() -> BoxedStrategy<String> {
    let with = |header: &'static str, keys: &'static [&'static str]| {
        entries(keys).prop_map(move |e| format!("{header}\n{e}"))
    };
    prop_oneof![
        1 => with("[leader]", &LEADER),
        1 => with("[leader.profile]", &PROFILE),
        3 => with("[followers]", &FOLLOWERS),
        2 => with("[[car]]", &CAR),
        1 => with("[car.gains]", &GAINS),
        1 => with("[gains]", &GAINS),
        1 => with("[limits]", &LIMITS),
        3 => with("[[attack]]", &ATTACK),
        1 => with("[[link]]", &LINK),
        1 => with("[network]", &NETWORK),
        2 => with("[engine]", &ENGINE),
        2 => with("[controller]", &CONTROLLER),
        1 => with("[broken]", &BROKEN),
        1 => with("[[property]]", &PROPERTY),
        1 => with("[[followers]]", &FOLLOWERS),
        1 => with("[attack]", &ATTACK),
        1 => word().prop_flat_map(|w| entries(&TOP).prop_map(move |e| format!("[{}]\n{e}", toml_str(&w)))),
    ]
    .boxed()
}

/// A random document over the scenario vocabulary: top-level keys, then tables.
fn document() -> BoxedStrategy<String> {
    (
        entries(&TOP),
        prop::option::weighted(
            0.7,
            (1u32..5).prop_map(|n| format!("[followers]\ncount = {n}\n")),
        ),
        prop::collection::vec(section(), 0..7),
    )
        .prop_map(|(top, followers, sections)| {
            let mut doc = top;
            if let Some(f) = followers {
                doc.push_str(&f);
            }
            for s in sections {
                doc.push_str(&s);
            }
            doc
        })
        .boxed()
}

// ---------------------------------------------------------------- specs

macro_rules! specs {
    ($($p:literal),* $(,)?) => { [$(include_str!(concat!("../../specs/", $p))),*] };
}

const SPECS: [&str; 21] = specs![
    "paper/acceleration-minus-periodic.toml",
    "paper/acceleration-minus-permanent.toml",
    "paper/acceleration-plus-periodic.toml",
    "paper/acceleration-plus-permanent.toml",
    "paper/nominal.toml",
    "paper/position-minus-periodic.toml",
    "paper/position-minus-permanent.toml",
    "paper/position-plus-periodic.toml",
    "paper/position-plus-permanent.toml",
    "paper/speed-minus-periodic.toml",
    "paper/speed-minus-permanent.toml",
    "paper/speed-plus-periodic.toml",
    "paper/speed-plus-permanent.toml",
    "conformance/acc_C1C2_inf.toml",
    "conformance/acc_C1C2_period.toml",
    "conformance/acc_LC_period.toml",
    "conformance/acc_SC_inf.toml",
    "conformance/acc_SC_period.toml",
    "conformance/standardplatooning.toml",
    "conformance/xprec_LC_period.toml",
    "conformance/xprec_SC_inf.toml",
];

/// The tables the bundled specs do not use: counted followers, explicit wiring,
/// limits, the broken window, properties, every attack kind, per-car gains.
const RICH: &str = r#"name = "rich"
h = 0.05
T = 20
master = "synchronous"
integrator = "zoh"
wiring = "authors"
connections = ["car1.v -> cacc2.v_prec"]

[leader]
x0 = [38, 42]
profile = { kind = "piecewise", times = [0, 5, 10], accel = [0.5, 0, -0.5] }

[followers]
count = 3
spacing = 20
length = 4.5

[gains]
a1 = 0.5
a2 = 0.5
a3 = 0
a4 = -0.1
a5 = -0.04

[limits]
accel_min = -9
accel_max = 3

[[attack]]
name = "speed-attack"
on = "leader.v -> cacc1.v_leader"
kind = "window"
semantics = "paper-listing"
start = 2
end = 4.5
value = { each_step = [-1, 1] }

[[attack]]
on = "speed-attack.output -> cacc1.v_leader"
kind = "periodic"
attack_time = [1, 2]
period = 0.5
value = [0, 14]

[[attack]]
on = "car2.x -> cacc3.x_prec"
kind = "none"

[broken]
window = 5
tolerance = 0.5

[[property]]
name = "close"
formula = "always[0, 10] abs(spacing.car1) <= 30"

[[property]]
name = "both"
formula = "close and no-collision"
"#;

/// Counted followers, and the paper listing's periodic automaton (integer step arithmetic).
const COUNTED: &str = "[followers]\ncount = 4\n[[attack]]\non = \"cacc1.accdes -> cacc2.acc_prec\"\nkind = \"periodic\"\nsemantics = \"paper-listing\"\nattack_time = 10\nperiod = 1.5\nvalue = 2.5\n";

fn spec() -> BoxedStrategy<&'static str> {
    prop_oneof![
        4 => prop::sample::select(SPECS.to_vec()),
        1 => Just(RICH),
        1 => Just(COUNTED),
    ]
    .boxed()
}

#[derive(Clone, Debug)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    MoveLine(usize, usize),
    ReplaceChar(usize, char),
    InsertChar(usize, char),
    DeleteChar(usize),
    Truncate(usize),
    ReplaceNumber(usize, String),
    InsertLine(usize, String),
}

fn odd_char() -> BoxedStrategy<char> {
    prop_oneof![
        3 => prop::sample::select(
            "[]{}=\"'.,#\n\r\t 0123456789-+_eE\\xazT".chars().collect::<Vec<_>>()
        ),
        1 => prop::sample::select(vec!['é', '名', '🚗', '\u{0}', '\u{feff}', '\u{301}', '\u{7f}']),
        1 => any::<char>(),
    ]
    .boxed()
}

fn mutation() -> BoxedStrategy<Mutation> {
    let i = || any::<prop::sample::Index>();
    prop_oneof![
        2 => i().prop_map(|a| Mutation::DeleteLine(a.index(1 << 16))),
        1 => i().prop_map(|a| Mutation::DuplicateLine(a.index(1 << 16))),
        1 => (i(), i()).prop_map(|(a, b)| Mutation::SwapLines(a.index(1 << 16), b.index(1 << 16))),
        1 => (i(), i()).prop_map(|(a, b)| Mutation::MoveLine(a.index(1 << 16), b.index(1 << 16))),
        2 => (i(), odd_char()).prop_map(|(a, c)| Mutation::ReplaceChar(a.index(1 << 16), c)),
        1 => (i(), odd_char()).prop_map(|(a, c)| Mutation::InsertChar(a.index(1 << 16), c)),
        1 => i().prop_map(|a| Mutation::DeleteChar(a.index(1 << 16))),
        1 => i().prop_map(|a| Mutation::Truncate(a.index(1 << 16))),
        4 => (i(), number()).prop_map(|(a, n)| Mutation::ReplaceNumber(a.index(1 << 16), n)),
        2 => (i(), section()).prop_map(|(a, s)| Mutation::InsertLine(a.index(1 << 16), s)),
    ]
    .boxed()
}

/// Byte ranges of the number-like tokens of `text`.
fn numbers(text: &str) -> Vec<std::ops::Range<usize>> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut k = 0;
    while k < b.len() {
        let starts =
            b[k].is_ascii_digit() || (b[k] == b'-' && b.get(k + 1).is_some_and(u8::is_ascii_digit));
        if starts && (k == 0 || !b[k - 1].is_ascii_alphanumeric() && b[k - 1] != b'_') {
            let s = k;
            k += 1;
            while k < b.len() && (b[k].is_ascii_digit() || b"._eE+-".contains(&b[k])) {
                k += 1;
            }
            out.push(s..k);
        } else {
            k += 1;
        }
    }
    out
}

fn mutate(text: &str, muts: &[Mutation]) -> String {
    let mut t = text.to_string();
    for m in muts {
        let mut lines: Vec<String> = t.split('\n').map(String::from).collect();
        let nl = lines.len();
        let chars: Vec<char> = t.chars().collect();
        let nc = chars.len().max(1);
        match m {
            Mutation::DeleteLine(a) => {
                lines.remove(a % nl);
            }
            Mutation::DuplicateLine(a) => {
                let l = lines[a % nl].clone();
                lines.insert(a % nl, l);
            }
            Mutation::SwapLines(a, b) => lines.swap(a % nl, b % nl),
            Mutation::MoveLine(a, b) => {
                let l = lines.remove(a % nl);
                lines.insert(b % nl, l);
            }
            Mutation::InsertLine(a, s) => lines.insert(a % (nl + 1), s.clone()),
            Mutation::ReplaceChar(a, c) | Mutation::InsertChar(a, c) => {
                let mut cs = chars.clone();
                let at = a % nc;
                if matches!(m, Mutation::ReplaceChar(..)) && at < cs.len() {
                    cs[at] = *c;
                } else {
                    cs.insert(at.min(cs.len()), *c);
                }
                t = cs.into_iter().collect();
                continue;
            }
            Mutation::DeleteChar(a) => {
                let mut cs = chars.clone();
                if !cs.is_empty() {
                    cs.remove(a % cs.len());
                }
                t = cs.into_iter().collect();
                continue;
            }
            Mutation::Truncate(a) => {
                t = chars[..a % nc.min(chars.len() + 1)].iter().collect();
                continue;
            }
            Mutation::ReplaceNumber(a, n) => {
                let nums = numbers(&t);
                if !nums.is_empty() {
                    let r = nums[a % nums.len()].clone();
                    t.replace_range(r, n);
                }
                continue;
            }
        }
        t = lines.join("\n");
    }
    t
}

// ---------------------------------------------------------------- overrides

fn set_key() -> BoxedStrategy<String> {
    let field = prop::sample::select(
        [
            &TOP[..],
            &ATTACK[..],
            &CAR[..],
            &["gains.C1", "gains.a1", "gains.d", "gains.xi", "x0.lo"],
        ]
        .concat(),
    );
    prop_oneof![
        3 => prop::sample::select(TOP.to_vec()).prop_map(String::from),
        3 => (
            prop::sample::select(vec!["attack1", "attack2", "speed-attack", "attackX"]),
            prop::sample::select(ATTACK.to_vec()),
        )
            .prop_map(|(a, f)| format!("{a}.{f}")),
        3 => (
            prop::sample::select(vec!["car1", "car2", "car3", "car4", "car5", "car0", "car99",
                "car18446744073709551616", "car-1", "car01"]),
            field,
        )
            .prop_map(|(c, f)| format!("{c}.{f}")),
        2 => (
            prop::sample::select(vec!["leader", "leader.profile", "followers", "gains", "limits", "broken"]),
            prop::sample::select([&LEADER[..], &PROFILE[..], &FOLLOWERS[..], &GAINS[..], &LIMITS[..], &BROKEN[..]].concat()),
        )
            .prop_map(|(t, f)| format!("{t}.{f}")),
        1 => prop::sample::select(vec![
            "", ".", "..", "h.", ".h", "a..b", "car1", "attack1", "leader", "car", "attack",
            "property.name", "car1.gains", "car1.x0.lo.hi", "attack1.value.each_step",
            "a.b.c.d.e.f.g.h.i.j.k.l.m.n.o.p.q.r.s.t.u.v.w.x.y.z",
        ])
        .prop_map(String::from),
        1 => "[a-z0-9_.-]{0,20}",
        1 => any::<String>(),
    ]
    .boxed()
}

fn set_value() -> BoxedStrategy<String> {
    prop_oneof![
        4 => number(),
        2 => prop::sample::select(vec![
            "periodic", "permanent", "window", "none", "jacobi", "synchronous", "zoh", ".5",
            "-.5", "[0, 14]", "[14, 0]", "[1, 2, 3]", "[]", "NaN", "nan", "inf", "Infinity",
            "1e400", "-1e400", "", " ", "\"x\"", "'x'", "{ each_step = [0, 1] }", "[[1]]",
            "1979-05-27", "true", "car1.x -> cacc2.x_prec", "car99.x -> cacc1.x", "=", "a=b",
            "\"unterminated", "0.1\nT = 5", "# comment", "{", "}", "\\", "😀",
        ])
        .prop_map(String::from),
        1 => value(),
        1 => any::<String>(),
    ]
    .boxed()
}

/// Overrides that often fit a bundled spec, with shaped but random values.
fn plausible_set() -> BoxedStrategy<(String, String)> {
    let pick = |keys: &[&'static str], values: &[&'static str]| {
        (
            prop::sample::select(keys.to_vec()),
            prop_oneof![4 => prop::sample::select(values.to_vec()).prop_map(String::from), 1 => number()],
        )
            .prop_map(|(k, v)| (k.to_string(), v))
            .boxed()
    };
    prop_oneof![
        pick(
            &[
                "attack1.value",
                "car2.x0",
                "car1.v0",
                "leader.x0",
                "leader.v0",
                "attack1.attack_time"
            ],
            &["14", "-9", "2.5", "[0, 14]", "16", "10", "20", ".5", "0"]
        ),
        pick(&["h"], &["0.05", "0.1", "0.2", "0.5", "1"]),
        pick(&["T", "horizon"], &["50", "100", "20", "10"]),
        pick(
            &["attack1.kind"],
            &["periodic", "permanent", "window", "none"]
        ),
        pick(
            &["attack1.period", "attack1.end"],
            &["1.5", "0.5", "50", "100"]
        ),
        pick(&["attack1.semantics"], &["paper-listing", "authors-fmu"]),
        pick(
            &["master", "integrator", "precision"],
            &["synchronous", "jacobi", "zoh", "euler", "f64", "f32-cacc"]
        ),
        pick(
            &[
                "gains.C1",
                "car1.gains.wn",
                "car2.gains.xi",
                "gains.d",
                "car3.gains.len"
            ],
            &["0.6", "0.3", "1.2", "15", "4"]
        ),
        pick(
            &[
                "leader.profile.amplitude",
                "leader.profile.frequency",
                "leader.profile.offset"
            ],
            &["1.0", "0.1", "0", "[1, 1.5]"]
        ),
        pick(
            &[
                "followers.count",
                "followers.spacing",
                "broken.window",
                "broken.tolerance",
                "limits.accel_min",
                "limits.accel_max"
            ],
            &["3", "5", "-9", "2", "0.5", "20"]
        ),
    ]
    .boxed()
}

// ---------------------------------------------------------------- tests

#[test]
fn random_bytes_and_unicode_never_panic() {
    fuzz(1_500, prop::collection::vec(any::<u8>(), 0..300), |b| {
        check(&String::from_utf8_lossy(b), &[])
    });
    fuzz(1_000, any::<String>(), |s| check(s, &[]));
    let soup = prop::collection::vec(
        prop_oneof![
            prop::sample::select(vec![
                "[",
                "]",
                "[[",
                "]]",
                "{",
                "}",
                "=",
                "\"",
                "'",
                ".",
                ",",
                "\n",
                " ",
                "#",
                "-> ",
                "car1",
                "attack",
                "h",
                "T",
                "followers",
                "count",
                "x0",
                "on",
                "1",
                "0.1",
                "nan",
                "-",
                "e",
                "\"\"\"",
                "\\",
            ])
            .prop_map(String::from),
            odd_char().prop_map(String::from),
        ],
        0..60,
    )
    .prop_map(|v| v.concat());
    fuzz(1_000, soup, |s| check(s, &[]));
}

#[test]
fn random_scenario_documents_never_panic() {
    let loaded = fuzz(3_000, document(), |d| check(d, &[]));
    // The generator must reach the compiler, not only the TOML parser.
    assert!(loaded >= 30, "only {loaded} of 3000 documents loaded");
}

#[test]
fn mutated_specs_never_panic() {
    let strategy =
        (spec(), prop::collection::vec(mutation(), 1..5)).prop_map(|(s, muts)| mutate(s, &muts));
    let loaded = fuzz(3_000, strategy, |t| check(t, &[]));
    assert!(loaded >= 100, "only {loaded} of 3000 mutated specs loaded");
}

#[test]
fn random_overrides_never_panic() {
    let strategy = (
        spec(),
        prop::collection::vec(
            prop_oneof![1 => (set_key(), set_value()), 1 => plausible_set()],
            1..4,
        ),
    );
    let loaded = fuzz(3_000, strategy, |(s, sets)| check(s, sets));
    assert!(
        loaded >= 100,
        "only {loaded} of 3000 overridden specs loaded"
    );
}

#[test]
fn the_specs_themselves_load() {
    for (i, s) in SPECS.iter().chain([&RICH, &COUNTED]).enumerate() {
        assert!(check(s, &[]).unwrap(), "spec {i} does not load");
    }
    assert_eq!(
        numbers("h = 0.1\nT = -1e3\nx1 = 5"),
        vec![4..7, 12..16, 22..23]
    );
}
