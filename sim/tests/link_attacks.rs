//! Attacks on a link beyond offsets: a ramp (the offset grows at `value` per
//! second from the first active step, capped at `cap`) and a jam (nothing is
//! delivered while active: the receiver holds the last value it got).

fn ramp_trace(sets: &[(&str, &str)]) -> (platoon_model::Model, platoon_sim::Trace) {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../specs/paper/speed-plus-permanent.toml"
    ))
    .unwrap();
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let m = platoon_model::load("ramp", &text, &sets).expect("loads");
    let (t, _) = platoon_sim::record(&m, false).expect("runs");
    (m, t)
}

#[test]
fn the_offset_grows_at_the_rate_and_stops_at_the_cap() {
    let (m, t) = ramp_trace(&[
        ("attack1.shape", "\"ramp\""),
        ("attack1.value", "0.5"),
        ("attack1.cap", "2"),
    ]);
    let first = m.attacks[0]
        .schedule
        .as_ref()
        .unwrap()
        .first_active()
        .unwrap();
    let out = t.column("attack1.output").unwrap();
    let input = t.column("leader.v").unwrap();
    // Jacobi: the attack unit's output at k + 1 is its input at k, altered at step k.
    let offset = |k: usize| out[k + 1] - input[k];
    assert_eq!(offset(first - 1), 0.0);
    assert_eq!(offset(first), 0.0, "no drift yet at the first active step");
    assert!(
        (offset(first + 10) - 0.5).abs() < 1e-12,
        "{}",
        offset(first + 10)
    );
    assert!(
        (offset(first + 30) - 1.5).abs() < 1e-12,
        "{}",
        offset(first + 30)
    );
    assert!(
        (offset(first + 100) - 2.0).abs() < 1e-12,
        "capped: {}",
        offset(first + 100)
    );
    assert!(m.semantics_line().contains("ramp (value = rate, cap 2)"));
}

#[test]
fn a_cap_without_a_ramp_and_a_ramp_per_step_are_refused() {
    let text = include_str!("../../specs/paper/speed-plus-permanent.toml");
    let e = platoon_model::load("r", text, &[("attack1.cap".into(), "2".into())]).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("attack1.cap"));
    let sets = [
        ("attack1.shape".to_string(), "\"ramp\"".to_string()),
        (
            "attack1.value".to_string(),
            "{ each_step = [0, 1] }".to_string(),
        ),
    ];
    let e = platoon_model::load("r", text, &sets).unwrap_err();
    assert!(e.message.contains("one rate"), "{e}");
}

#[test]
fn a_jam_holds_the_last_delivered_value_on_both_masters() {
    for master in ["\"jacobi\"", "\"synchronous\""] {
        let (m, t) = ramp_trace(&[
            ("master", master),
            ("attack1.shape", "\"jam\""),
            ("attack1.value", "0"),
            ("attack1.kind", "\"window\""),
            ("attack1.end", "20"),
        ]);
        let s = m.attacks[0].schedule.clone().unwrap();
        let out = t.column("attack1.output").unwrap();
        let input = t.column("leader.v").unwrap();
        let jacobi = master.contains("jacobi");
        let mut held = 0;
        for k in 1..out.len() - 1 {
            // Jacobi: output k + 1 from step k; synchronous: output k from step k.
            let (o, i, prev) = if jacobi {
                (out[k + 1], input[k], out[k])
            } else {
                (out[k], input[k], out[k - 1])
            };
            if s.active(k) {
                assert_eq!(o.to_bits(), prev.to_bits(), "{master}: held at step {k}");
                held += 1;
            } else {
                assert_eq!(o.to_bits(), i.to_bits(), "{master}: delivered at step {k}");
            }
        }
        assert!(held >= 99, "{master}: jammed for 10 s, {held} steps");
        assert!(m.semantics_line().contains("jam"));
    }
}

/// A fallback on stale data acts once a jam has withheld the data for more
/// than its `stale` time: with 0.5 s at h = 0.1 on the synchronous master, at
/// the jam's sixth active step, and never before.
#[test]
fn a_stale_data_fallback_acts_after_its_timeout() {
    let text = include_str!("../../specs/plexe/cacc.toml").to_string()
        + "\n[[attack]]\nname = \"jam\"\non = \"car1.u -> cacc2.acc_prec\"\nshape = \"jam\"\nkind = \"window\"\nattack_time = 30.0\nend = 35.0\n";
    let load = |sets: &[(&str, &str)]| {
        let sets: Vec<(String, String)> = sets
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        platoon_model::load("stale", &text, &sets).expect("loads")
    };
    let plain = load(&[]);
    let fallback = load(&[("car2.controller.fallback", "{ stale = 0.5 }")]);
    let first = plain.attacks[0]
        .schedule
        .as_ref()
        .unwrap()
        .first_active()
        .unwrap();
    let a = platoon_sim::record(&plain, false)
        .unwrap()
        .0
        .column("cacc2.accdes")
        .unwrap();
    let b = platoon_sim::record(&fallback, false)
        .unwrap()
        .0
        .column("cacc2.accdes")
        .unwrap();
    let differs = (0..a.len()).find(|&k| a[k].to_bits() != b[k].to_bits());
    assert_eq!(
        differs,
        Some(first + 5),
        "the fallback acts at the sixth jammed step"
    );
}

/// A delay makes data stale when it is longer than the fallback's timeout
/// (a late message is that old), from the same step as a jam would; a delay
/// within the timeout and a replay (which forges fresh data) never do.
#[test]
fn a_stale_data_fallback_sees_long_delays_not_short_ones_nor_replays() {
    let text = |shape: &str, delay: &str| {
        include_str!("../../specs/plexe/cacc.toml").to_string()
            + &format!("\n[[attack]]\nname = \"lag\"\non = \"car1.u -> cacc2.acc_prec\"\nshape = \"{shape}\"\ndelay = {delay}\nkind = \"window\"\nattack_time = 30.0\nend = 35.0\n")
    };
    let accdes = |shape: &str, delay: &str, fallback: bool| {
        let sets: Vec<(String, String)> = if fallback {
            vec![("car2.controller.fallback".into(), "{ stale = 0.5 }".into())]
        } else {
            vec![]
        };
        let m = platoon_model::load("stale", &text(shape, delay), &sets).expect("loads");
        let first = m.attacks[0]
            .schedule
            .as_ref()
            .unwrap()
            .first_active()
            .unwrap();
        let t = platoon_sim::record(&m, false).unwrap().0;
        (first, t.column("cacc2.accdes").unwrap())
    };
    let differs = |shape: &str, delay: &str| {
        let (first, a) = accdes(shape, delay, false);
        let (_, b) = accdes(shape, delay, true);
        let k = (0..a.len()).find(|&k| a[k].to_bits() != b[k].to_bits());
        k.map(|k| k - first)
    };
    assert_eq!(differs("delay", "1.0"), Some(5), "the sixth delayed step");
    assert_eq!(
        differs("delay", "0.5"),
        None,
        "five steps old is not older than 0.5 s"
    );
    assert_eq!(differs("replay", "3.0"), None, "a replay looks fresh");
}
