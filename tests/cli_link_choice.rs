//! The attacker's choices on a link through the built binary: a delay whose
//! lag is chosen at every step or fixed but unknown (`lag = [lo, hi]`), and
//! a chosen jam with bounds (`max_burst`, `max_jammed`, `min_dwell`): the
//! verdicts and margins on the paper's position cell, the witnesses replayed
//! by `simulate --sequence` within their bounds, and the located errors.

mod common;
use common::*;
use serde_json::Value;

const CELL: &str = "paper/position-plus-permanent";

/// `verify CELL` with car1's position for car2 a delay of chosen lag in `lag`.
fn chosen_lag(lag: &str, format: &[&'static str]) -> Out {
    let lag = format!("attack1.lag={lag}");
    let mut args = vec![
        "verify",
        CELL,
        "--set",
        "attack1.shape=\"delay\"",
        "--set",
        "attack1.value=0",
        "--set",
        &lag,
        "--set",
        "attack1.chosen=true",
    ];
    args.extend(format);
    platoon(&args)
}

/// The arguments of a chosen jam of car1's position for car2, with `extra`.
fn jam_args(extra: &[String]) -> Vec<String> {
    let mut v: Vec<String> = [
        "--set",
        "attack1.shape=\"jam\"",
        "--set",
        "attack1.value=0",
        "--set",
        "attack1.chosen=true",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for e in extra {
        v.push("--set".into());
        v.push(e.clone());
    }
    v
}

fn run(cmd: &str, scenario: &str, args: &[String], tail: &[&str]) -> Out {
    let mut a: Vec<&str> = vec![cmd, scenario];
    a.extend(args.iter().map(|s| s.as_str()));
    a.extend(tail);
    platoon(&a)
}

/// The sequence file of a counterexample's each-step values (one line per
/// step 0..=N, 0 at the inactive steps), for `simulate --sequence`.
fn sequence_file(dir: &std::path::Path, cex: &Value, steps: usize, h: f64) -> std::path::PathBuf {
    let mut v = vec![0.0; steps + 1];
    for p in cex["each_step"][0]["values"].as_array().unwrap() {
        let k = (p[0].as_f64().unwrap() / h).round() as usize;
        v[k] = p[1].as_f64().unwrap();
    }
    let f = dir.join("seq.txt");
    let text: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    std::fs::write(&f, text.join("\n") + "\n").unwrap();
    f
}

#[test]
fn a_lag_chosen_per_step_on_the_position_cell_is_proved_up_to_0_7_s() {
    let o = chosen_lag("[0.1, 0.7]", &[]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.starts_with(
            "PROVED   no-collision: holds for every run of the box, certified margin 0.02934"
        ),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout
            .contains("delay (a lag in [0.1, 0.7] s, chosen at every active step;"),
        "{}",
        o.stdout
    );
    // The box says what is chosen: the lag, not a value.
    assert!(
        o.stdout.contains(
            "box        attack1.lag chosen afresh at every active step in [0.1, 0.7] s (a delay of chosen lag)"
        ),
        "{}",
        o.stdout
    );
    // Up to 0.5 s the margin is 4.98 m; up to 0.8 s the enclosure reaches
    // a collision no sampled choice makes: UNKNOWN, with the reason.
    let o = chosen_lag("[0.1, 0.5]", &[]);
    assert_eq!(o.code, 0);
    assert!(
        o.stdout.contains("certified margin 4.979045"),
        "{}",
        o.stdout
    );
    let o = chosen_lag("[0.1, 0.8]", &[]);
    assert_eq!(o.code, 5, "{}", o.stdout);
    assert!(
        o.stdout.starts_with("UNKNOWN  no-collision: the enclosure reaches the violation but no simulated point violates it"),
        "{}",
        o.stdout
    );
}

#[test]
fn a_chosen_lag_up_to_9_s_is_refuted_and_its_lags_replay() {
    let o = chosen_lag("[0.1, 9]", &["--format", "json"]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    let j = json(&o);
    let c = &j["results"][0]["counterexample"];
    assert_eq!(c["time"], 22.4);
    let played = &c["each_step"][0];
    assert_eq!(played["active_steps"], 900);
    assert_eq!(played["min"], 9.0);
    assert_eq!(played["max"], 9.0);
    // The lags, one per step, through the simulator: the same collision.
    let dir = tempfile::tempdir().unwrap();
    let f = sequence_file(dir.path(), c, 1000, 0.1);
    let seq = format!("attack1={}", f.display());
    let o = platoon(&[
        "simulate",
        CELL,
        "--set",
        "attack1.shape=\"delay\"",
        "--set",
        "attack1.value=0",
        "--set",
        "attack1.lag=[0.1, 9]",
        "--set",
        "attack1.chosen=true",
        "--sequence",
        &seq,
    ]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout
            .contains("collision  YES at t = 22.4 s (step 224), 12.4 s after the attack started: car3 hit car2"),
        "{}",
        o.stdout
    );
}

#[test]
fn one_unknown_lag_is_every_lag_of_its_range() {
    // The certified delay threshold is [8.8, 8.9] s: every lag up to 8.8 s
    // is PROVED, and a range reaching 8.9 s is REFUTED there.
    let o = platoon(&[
        "verify",
        "attacks/delay-position",
        "--set",
        "attack1.lag=[1, 8.8]",
    ]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.starts_with(
            "PROVED   no-collision: holds for every run of the box, certified margin 0.119484"
        ),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout.contains("box        attack1.lag in [1, 8.8]"),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout.contains("fixed but unknown, every lag verified"),
        "{}",
        o.stdout
    );
    let o = platoon(&[
        "verify",
        "attacks/delay-position",
        "--set",
        "attack1.lag=[8, 9]",
    ]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.starts_with(
            "REFUTED  no-collision: car3 hit car2 at t = 22.8 s (12.8 s after the attack started) with attack1.lag = 8.9"
        ),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout
            .contains("replay   platoon simulate attacks/delay-position --set attack1.lag=8.9"),
        "{}",
        o.stdout
    );
    let o = platoon(&[
        "simulate",
        "attacks/delay-position",
        "--set",
        "attack1.lag=8.9",
    ]);
    assert_eq!(o.code, 10, "{}", o.stderr);
    assert!(
        o.stdout.contains("collision  YES at t = 22.8 s"),
        "{}",
        o.stdout
    );
}

#[test]
fn a_bounded_chosen_jam_is_refuted_within_its_bound_and_proved_for_a_tighter_one() {
    // Bursts of at most 11 s: jamming 11 s, then letting one message
    // through, and so on, car3 hits car2 at 21.6 s.
    let args = jam_args(&["attack1.max_burst=11".into()]);
    let o = run("verify", CELL, &args, &["--format", "json"]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    let j = json(&o);
    assert!(
        j["semantics"]
            .as_str()
            .unwrap()
            .contains("at the active steps the attacker chooses (at most 11 s in a row)"),
        "{j}"
    );
    assert_eq!(j["box"]["each_step"][0]["chooses"], "jam");
    assert_eq!(j["box"]["each_step"][0]["hi"], 1.0);
    let c = &j["results"][0]["counterexample"];
    assert_eq!(c["time"], 21.6);
    let values: Vec<f64> = c["each_step"][0]["values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[1].as_f64().unwrap())
        .collect();
    let longest = values
        .split(|&v| v < 0.5)
        .map(|run| run.len())
        .max()
        .unwrap();
    assert_eq!(longest, 110, "the witness keeps its bound");
    assert!(values.iter().any(|&v| v < 0.5), "and delivers in between");
    let dir = tempfile::tempdir().unwrap();
    let f = sequence_file(dir.path(), c, 1000, 0.1);
    let seq = format!("attack1={}", f.display());
    let o = run("simulate", CELL, &args, &["--sequence", &seq]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout
            .contains("collision  YES at t = 21.6 s (step 216), 11.6 s after the attack started: car3 hit car2"),
        "{}",
        o.stdout
    );
    // The same witness breaks a tighter bound: the simulator refuses it at
    // the step where its first burst goes over.
    let tight = jam_args(&["attack1.max_burst=10".into()]);
    let o = run("simulate", CELL, &tight, &["--sequence", &seq]);
    assert_eq!(o.code, 2, "{}", o.stdout);
    assert!(
        o.stderr.contains("line 202 (step 201): attack1: the jam at steps 101..=210 (t = 10.1 to 21 s) lasts 110 steps, more than max_burst = 10 s (100 steps)"),
        "{}",
        o.stderr
    );
    // Bursts of at most 0.6 s are PROVED harmless (margin 0.09 m); between
    // 0.7 and 10.9 s the enclosure cannot decide and no bounded witness is
    // found: UNKNOWN, never PROVED from the search.
    let o = run(
        "verify",
        CELL,
        &jam_args(&["attack1.max_burst=0.6".into()]),
        &[],
    );
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.starts_with(
            "PROVED   no-collision: holds for every run of the box, certified margin 0.092197"
        ),
        "{}",
        o.stdout
    );
    assert!(
        o.stdout.contains(
            "box        attack1 jams or delivers, chosen afresh at every active step (a chosen jam, within its bounds)"
        ),
        "{}",
        o.stdout
    );
    let o = run(
        "verify",
        CELL,
        &jam_args(&["attack1.max_burst=10.9".into()]),
        &[],
    );
    assert_eq!(o.code, 5, "{}", o.stdout);
    // Unbounded, jamming throughout: 21.5 s.
    let o = run("verify", CELL, &jam_args(&[]), &[]);
    assert_eq!(o.code, 10, "{}", o.stdout);
}

#[test]
fn bounds_in_all_and_between_switches_are_kept_by_the_witness() {
    // At most 11 s jammed in all, switching after at least 1 s.
    let args = jam_args(&["attack1.max_jammed=11".into(), "attack1.min_dwell=1".into()]);
    let o = run("verify", CELL, &args, &["--format", "json"]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    let j = json(&o);
    let c = &j["results"][0]["counterexample"];
    let values: Vec<f64> = c["each_step"][0]["values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[1].as_f64().unwrap())
        .collect();
    assert_eq!(values.iter().filter(|&&v| v > 0.5).count(), 110);
    let dir = tempfile::tempdir().unwrap();
    let f = sequence_file(dir.path(), c, 1000, 0.1);
    let seq = format!("attack1={}", f.display());
    let o = run("simulate", CELL, &args, &["--sequence", &seq]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    // A jam of 0.5 s ended by the attacker breaks a dwell of 1 s.
    let mut v = vec!["0"; 1001];
    v[150..155].fill("1");
    let g = dir.path().join("short.txt");
    std::fs::write(&g, v.join("\n")).unwrap();
    let short = format!("attack1={}", g.display());
    let o = run("simulate", CELL, &args, &["--sequence", &short]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains("line 156 (step 155): attack1: the jam ends at step 155 (t = 15.5 s) after 5 steps jammed, fewer than min_dwell = 1 s (10 steps)"),
        "{}",
        o.stderr
    );
    // Jammed 12.1 s in all (steps 150 to 270) breaks the 11 s, at the 111th.
    let mut v = vec!["0"; 1001];
    v[150..=270].fill("1");
    std::fs::write(&g, v.join("\n")).unwrap();
    let o = run("simulate", CELL, &args, &["--sequence", &short]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains("line 261 (step 260): attack1: the sequence jams 121 steps (the 111th at step 260, t = 26 s), more than max_jammed = 11 s (110 steps)"),
        "{}",
        o.stderr
    );
    assert!(o.stderr.contains("max_jammed, min_dwell"), "{}", o.stderr);
}

#[test]
fn bad_lags_bounds_and_sequences_are_located() {
    let lag = |extra: &[&str]| {
        let mut a = vec![
            "verify",
            CELL,
            "--set",
            "attack1.shape=\"delay\"",
            "--set",
            "attack1.value=0",
        ];
        a.extend(extra);
        platoon(&a)
    };
    // A lag range off the grid.
    let o = lag(&[
        "--set",
        "attack1.lag=[0.15, 0.5]",
        "--set",
        "attack1.chosen=true",
    ]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains(
            "--set attack1.lag: attack1.delay: 0.15 s is not on the step grid of h = 0.1 s"
        ),
        "{}",
        o.stderr
    );
    assert!(
        o.stderr.contains("use a multiple of h, e.g. 0.1 or 0.2"),
        "{}",
        o.stderr
    );
    // `chosen` on a delay with one lag.
    let o = platoon(&[
        "verify",
        "attacks/delay-position",
        "--set",
        "attack1.chosen=true",
    ]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains("`chosen` lets the attacker pick a delay's lag at every step from a range; this delay has one lag (9 s)"),
        "{}",
        o.stderr
    );
    assert!(o.stderr.contains("lag = [0.1, 9]"), "{}", o.stderr);
    // A bound on a jam that is not chosen, and on an offset.
    let o = platoon(&[
        "verify",
        CELL,
        "--set",
        "attack1.shape=\"jam\"",
        "--set",
        "attack1.value=0",
        "--set",
        "attack1.max_burst=1",
    ]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains("--set attack1.max_burst: `max_burst` bounds the steps the attacker chooses to jam; this jam jams every active step"),
        "{}",
        o.stderr
    );
    assert!(o.stderr.contains("add chosen = true"), "{}", o.stderr);
    let o = platoon(&["verify", CELL, "--set", "attack1.min_dwell=1"]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr
            .contains("`min_dwell` bounds a chosen jam's steps; this attack is no jam"),
        "{}",
        o.stderr
    );
    // A bound off the grid; a range of lags on a replay.
    let o = run(
        "verify",
        CELL,
        &jam_args(&["attack1.max_jammed=0.15".into()]),
        &[],
    );
    assert_eq!(o.code, 2);
    assert!(
        o.stderr
            .contains("attack1.max_jammed: 0.15 s is not on the step grid"),
        "{}",
        o.stderr
    );
    let o = platoon(&[
        "verify",
        "attacks/replay-position",
        "--set",
        "attack1.lag=[1, 2]",
    ]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr
            .contains("a replay reaches back one lag, not a range of them"),
        "{}",
        o.stderr
    );
    // Both names of the lag in one file.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("both.toml");
    std::fs::write(
        &f,
        "[[attack]]\non = \"car1.x -> cacc2.x_prec\"\nattack_time = 10\nshape = \"delay\"\ndelay = 1\nlag = [1, 2]\n",
    )
    .unwrap();
    let o = platoon(&["verify", path_arg(&f)]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains(
            "both.toml:6:1: both `attack.delay` (line 5) and `attack.lag` (line 6) are given"
        ),
        "{}",
        o.stderr
    );
    // Sequences: a lag off the grid, a lag out of its range.
    let chosen = [
        "--set",
        "attack1.shape=\"delay\"",
        "--set",
        "attack1.value=0",
        "--set",
        "attack1.lag=[0.1, 0.5]",
        "--set",
        "attack1.chosen=true",
    ];
    for (bad, want) in [
        ("0.25", "line 151 (step 150): attack1: the lag at step 150 (t = 15 s) is 0.25 s, not a whole number of steps of h = 0.1 s"),
        ("0.9", "line 151 (step 150): attack1: the lag at step 150 (t = 15 s) is 0.9 s, outside the lag's range [0.1, 0.5] s"),
    ] {
        let mut v = vec!["0.3"; 1001];
        v[150] = bad;
        let g = dir.path().join("lags.txt");
        std::fs::write(&g, v.join("\n")).unwrap();
        let seq = format!("attack1={}", g.display());
        let mut a = vec!["simulate", CELL];
        a.extend(chosen);
        a.extend(["--sequence", &seq]);
        let o = platoon(&a);
        assert_eq!(o.code, 2, "{}", o.stdout);
        assert!(o.stderr.contains(want), "{}", o.stderr);
        assert!(
            o.stderr.contains("one lag per step in seconds, a whole number of steps within [0.1, 0.5]"),
            "{}",
            o.stderr
        );
    }
    // A car that falls back on stale data cannot read a lag that varies
    // (the data's age would follow it), as it cannot a chosen jam.
    let o = platoon(&[
        "verify",
        "plexe/cacc-jam-fallback",
        "--set",
        "jam_acc.shape=\"delay\"",
        "--set",
        "jam_acc.lag=[0.1, 1]",
    ]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains("car2 falls back on stale data, whose age under a delay whose lag varies depends on the lag"),
        "{}",
        o.stderr
    );
    // `chosen = false` on a delay of one lag says nothing new.
    let o = platoon(&[
        "verify",
        "attacks/delay-position",
        "--set",
        "attack1.chosen=false",
    ]);
    assert_eq!(o.code, 10, "{}", o.stderr);
    // Without a sequence, a chosen lag is no one run.
    let mut a = vec!["simulate", CELL];
    a.extend(chosen);
    let o = platoon(&a);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr
            .contains("attack1.lag is chosen afresh at every active step in [0.1, 0.5] s"),
        "{}",
        o.stderr
    );
}
