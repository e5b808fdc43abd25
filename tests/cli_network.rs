//! `[network]` through the built binary: the bundled `links/network-latency`
//! (the paper's platoon, every V2V message link 0.5 s late): simulate's
//! semantics line and the generated links' columns, verify's verdicts (a
//! uniform latency PROVED, one connection's own `[[link]]` far later
//! REFUTED), `--set network.latency=`, a threshold on one generated link,
//! and the located errors (exit 2).

mod common;
use common::*;

const NET: &str = "links/network-latency";

#[test]
fn simulate_says_the_network_once_and_shows_each_link() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("t.csv");
    let o = platoon(&["simulate", NET, "--csv", path_arg(&csv)]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.contains(
            "links: network: every V2V message link (18 of them, net.caccI.<input>) 0.5 s late"
        ),
        "{}",
        o.stdout
    );
    assert!(o.stdout.contains("collision  no"), "{}", o.stdout);
    let (head, rows) = read_csv(&csv);
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    assert!(
        !head.iter().any(|h| h == "net.cacc2.x.output"),
        "own x on board"
    );
    assert!(!head.iter().any(|h| h == "net.cacc2.v_me.output"));
    let (late, x1) = (col("net.cacc2.x_prec.output"), col("car1.x"));
    // Jacobi: the link's output at k + 1 is car1.x at k - 4 (5 steps late).
    for k in 5..rows.len() - 1 {
        assert_eq!(
            rows[k + 1][late].to_bits(),
            rows[k - 5][x1].to_bits(),
            "step {k}"
        );
    }
}

#[test]
fn a_uniform_latency_is_proved_and_one_later_link_refuted() {
    let o = platoon(&["verify", NET]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.starts_with(
            "PROVED   no-collision: holds for every run of the box, certified margin 5.969287"
        ),
        "{}",
        o.stdout
    );
    let o = platoon(&["verify", NET, "--set", "network.latency=5"]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(o.stdout.contains("margin 5.922944"), "{}", o.stdout);
    assert!(o
        .stdout
        .contains("every V2V message link (18 of them, net.caccI.<input>) 5 s late"));
    // The position link of its own, 9.3 s late, the other 17 at the default.
    let text = include_str!("../specs/links/network-latency.toml").to_string()
        + "\n[[link]]\nname = \"position\"\non = \"car1.x -> cacc2.x_prec\"\nlatency = 9.3\n";
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.toml");
    std::fs::write(&f, text).unwrap();
    let o = platoon(&["verify", path_arg(&f)]);
    assert_eq!(o.code, 10, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout
            .starts_with("REFUTED  no-collision: car3 hit car2 at t = 18 s"),
        "{}",
        o.stdout
    );
    assert!(o.stdout.contains("(17 of them, net.caccI.<input>; 1 more has a [[link]] of its own) 0.5 s late; position car1.x -> cacc2.x_prec 9.3 s late"), "{}", o.stdout);
}

#[test]
fn a_threshold_on_one_generated_link() {
    let o = platoon(&[
        "threshold",
        NET,
        "--attack",
        "net.cacc2.x_prec",
        "--max",
        "20",
    ]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.starts_with(
            "CERTIFIED threshold of net.cacc2.x_prec's latency (s): between 9.200000 and 9.300000"
        ),
        "{}",
        o.stdout
    );
}

#[test]
fn network_errors_are_located() {
    let o = platoon(&["simulate", NET, "--set", "network.latency=0.05"]);
    assert_eq!(o.code, 2, "{}", o.stdout);
    assert!(
        o.stderr.contains(
            "--set network.latency: a latency of 0.05 s is shorter than one step h = 0.1 s"
        ),
        "{}",
        o.stderr
    );
    let o = platoon(&["simulate", NET, "--set", "network.phase=0.2"]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr
            .contains("--set network.phase: a phase places a beacon's messages"),
        "{}",
        o.stderr
    );
    let text = include_str!("../specs/links/network-latency.toml")
        .replace("latency = 0.5", "latncy = 0.5");
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("bad.toml");
    std::fs::write(&f, &text).unwrap();
    let o = platoon(&["simulate", path_arg(&f)]);
    assert_eq!(o.code, 2, "{}", o.stdout);
    let line = text.lines().position(|l| l.starts_with("latncy")).unwrap() + 1;
    assert!(
        o.stderr.contains(&format!(":{line}:1: unknown field `latncy`, expected one of `latency`, `beacon`, `phase`, `loss`")),
        "{}",
        o.stderr
    );
    assert!(o.stderr.contains("did you mean `latency`?"), "{}", o.stderr);
    std::fs::write(&f, text.replace("latncy = 0.5", "")).unwrap();
    let o = platoon(&["simulate", path_arg(&f)]);
    assert_eq!(o.code, 2, "{}", o.stdout);
    assert!(
        o.stderr
            .contains("network: [network] needs `latency`, `beacon` or `loss`"),
        "{}",
        o.stderr
    );
    // A unit may not take the network's names.
    std::fs::write(
        &f,
        include_str!("../specs/links/latency-car2.toml")
            .replace("name = \"position\"", "name = \"net\""),
    )
    .unwrap();
    let o = platoon(&["simulate", path_arg(&f)]);
    assert_eq!(o.code, 2, "{}", o.stdout);
    assert!(
        o.stderr.contains("the name `net` is already taken"),
        "{}",
        o.stderr
    );
}

#[test]
fn a_bad_value_reads_the_same_in_network_and_in_a_link() {
    // The spec's head (h = 0.1, three cars), then `fields` in `[network]`
    // or in a `[[link]]` of its own: the same check, so the same words
    // after the field, each blamed at its own table's line.
    let head = include_str!("../specs/links/network-latency.toml")
        .split("[network]")
        .next()
        .unwrap()
        .to_string();
    let dir = tempfile::tempdir().unwrap();
    let run = |table: &str, fields: &str| {
        let text = format!("{head}{table}\n{fields}\n");
        let f = dir.path().join("bad.toml");
        std::fs::write(&f, &text).unwrap();
        let o = platoon(&["simulate", path_arg(&f)]);
        assert_eq!(o.code, 2, "{table} {fields}: {}{}", o.stdout, o.stderr);
        let table_line = head.lines().count() + 1;
        (o.stderr, table_line)
    };
    let link = "[[link]]\non = \"car1.x -> cacc2.x_prec\"";
    for (fields, key, says) in [
        (
            "beacon = 0.15",
            "beacon",
            "0.15 s is not on the step grid of h = 0.1 s\n  help: use a multiple of h, e.g. 0.1 or 0.2",
        ),
        (
            "latency = -1",
            "latency",
            "a latency of -1 s reaches no earlier message\n  help: use at least one step, latency = 0.1",
        ),
        (
            "latency = 0.25",
            "latency",
            "0.25 s is not on the step grid of h = 0.1 s\n  help: use a multiple of h, e.g. 0.2 or 0.3",
        ),
    ] {
        let (net, at) = run("[network]", fields);
        let want = format!("bad.toml:{}:", at + 1);
        assert!(net.contains(&want), "{fields}: {net}");
        assert!(
            net.contains(&format!(": network.{key}: {says}")),
            "{fields}: {net}"
        );
        let (own, at) = run(link, fields);
        let want = format!("bad.toml:{}:", at + 2);
        assert!(own.contains(&want), "{fields}: {own}");
        assert!(
            own.contains(&format!(": link1.{key}: {says}")),
            "{fields}: {own}"
        );
    }
    // Nothing given: each table named, the same help.
    let help = "help: e.g. latency = 1 (s late), beacon = 1 (a message every 1 s) or loss = { max_burst = 0.3 }";
    let (net, _) = run("[network]", "");
    assert!(
        net.contains("network: [network] needs `latency`, `beacon` or `loss`"),
        "{net}"
    );
    assert!(net.contains(help), "{net}");
    let (own, _) = run(link, "");
    assert!(
        own.contains("link1: a link needs `latency`, `beacon` or `loss`"),
        "{own}"
    );
    assert!(own.contains(help), "{own}");
}

#[test]
fn a_network_phase_range_over_the_cap_says_so_and_how_to_fix_it() {
    // A phase in [0, 0.4] (5 phases) on each of the 18 generated links:
    // 5^18 combinations, far over the 100000 verify enumerates.
    let text = include_str!("../specs/links/network-latency.toml").replace(
        "[network]\nlatency = 0.5",
        "[network]\nbeacon = 0.5\nphase = [0, 0.4]",
    );
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("phases.toml");
    std::fs::write(&f, text).unwrap();
    let o = platoon(&["verify", path_arg(&f)]);
    assert_eq!(o.code, 2, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stderr.contains(
            "the enumerated ranges give more than 100000 combinations of schedules: network.phase (5 phases on each of 18 links)\n"
        ),
        "{}",
        o.stderr
    );
    assert!(
        o.stderr.contains("  help: give [network] a point phase (its range is every generated link's), and a connection whose phase must range a [[link]] of its own"),
        "{}",
        o.stderr
    );
    assert!(!o.stderr.contains("attack_time"), "{}", o.stderr);
}
