//! Detectors' alarms at the exact steps their checks fail, on both masters,
//! and a fallback that switches the car to ACC on its radar from the alarm on.

use platoon_model::Model;

/// The leader speeds up by 0.25 m/s per step exactly (0.5 m/s^2, h = 0.5 s)
/// from 10 m/s; one follower, with the detector `table`.
fn run(master: &str, table: &str) -> (Model, platoon_sim::Trace) {
    let text = format!(
        "h = 0.5\nT = 10\nmaster = \"{master}\"\nprecision = \"f64\"\n[leader]\nx0 = 30\nv0 = 10\nprofile = {{ kind = \"sine\", amplitude = 0, frequency = 0.05, offset = 0.5 }}\n[[car]]\nx0 = 10\nv0 = 10\n[[detector]]\nname = \"d\"\n{table}"
    );
    let m = platoon_model::load("d.toml", &text, &[]).expect("loads");
    let (t, _) = platoon_sim::record(&m, false).expect("runs");
    (m, t)
}

fn first_alarm(t: &platoon_sim::Trace) -> Option<usize> {
    t.column("alarm.d").unwrap().iter().position(|&a| a > 0.5)
}

#[test]
fn a_range_check_fires_at_the_first_value_above_its_bound_and_stays() {
    // v_leader at step k is 10 + 0.25 k: above 12 from step 9 (12.25).
    let table = "on = \"cacc1.v_leader\"\nkind = \"range\"\nhi = 12\n";
    let (_, t) = run("synchronous", table);
    assert_eq!(first_alarm(&t), Some(9), "read at the step it is sent");
    assert!(
        t.column("alarm.d").unwrap()[9..].iter().all(|&a| a == 1.0),
        "latched"
    );
    let (_, t) = run("jacobi", table);
    assert_eq!(first_alarm(&t), Some(10), "read one step later");
}

#[test]
fn a_rate_check_compares_with_the_previous_message() {
    // Every step changes v_leader by exactly 0.25: silent at 0.25, fires at 0.2
    // from the first step with a previous message (1 synchronous, 3 Jacobi).
    let (_, t) = run(
        "synchronous",
        "on = \"cacc1.v_leader\"\nkind = \"rate\"\ntolerance = 0.25\n",
    );
    assert_eq!(first_alarm(&t), None);
    let (_, t) = run(
        "synchronous",
        "on = \"cacc1.v_leader\"\nkind = \"rate\"\ntolerance = 0.2\n",
    );
    assert_eq!(first_alarm(&t), Some(1));
    assert_eq!(t.column("d.last").unwrap()[4], 11.0);
    let (_, t) = run(
        "jacobi",
        "on = \"cacc1.v_leader\"\nkind = \"rate\"\ntolerance = 0.2\n",
    );
    assert_eq!(first_alarm(&t), Some(3));
}

#[test]
fn honest_messages_keep_the_radar_and_sanity_checks_silent() {
    for kind in [
        "kind = \"radar-gap\"\ntolerance = 0\n",
        "kind = \"radar-speed\"\ntolerance = 0\n",
        "kind = \"sanity\"\n",
    ] {
        let (_, t) = run("synchronous", &format!("on = \"car1\"\n{kind}"));
        assert_eq!(first_alarm(&t), None, "{kind}");
    }
}

#[test]
fn a_fallback_runs_acc_on_the_radar_from_the_alarm_on() {
    let table = "on = \"cacc1.v_leader\"\nkind = \"range\"\nhi = 12\nresponse = \"fallback\"\n";
    let (m, t) = run("synchronous", table);
    let (u, x0, v0, x1, v1) = (
        t.column("cacc1.accdes").unwrap(),
        t.column("leader.x").unwrap(),
        t.column("leader.v").unwrap(),
        t.column("car1.x").unwrap(),
        t.column("car1.v").unwrap(),
    );
    // Plexe's ACC: u = -(1/T_h) (v - v_prec + lambda (-gap + T_h v + 2)), T_h 1.5, lambda 0.1.
    for k in 9..=m.steps {
        let gap = (x0[k] - 4.0) - x1[k];
        let acc = -(1.0 / 1.5) * (v1[k] - v0[k] + 0.1 * (-gap + 1.5 * v1[k] + 2.0));
        assert!((u[k] - acc).abs() < 1e-12, "step {k}: {} vs {acc}", u[k]);
    }
    // Before the alarm, the CACC of the platoon without a detector.
    let (_, plain) = run("synchronous", "on = \"car1\"\nkind = \"sanity\"\n");
    let cacc = plain.column("cacc1.accdes").unwrap();
    assert_eq!(&u[..9], &cacc[..9]);
    assert_ne!(u[9], cacc[9]);
}
