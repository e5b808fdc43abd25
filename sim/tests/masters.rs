//! The two masters of model.md, checked on a recorded trace against the CACC
//! law computed here from model.md's formula (gains (0.5, 0.5, -0.3, -0.1,
//! -0.04), len 4, d 15), in f64 precision:
//! - jacobi: accdes_{k+1} = law(outputs_k), accdes_0 = 0; car v_{k+1} = v_k + h accdes_k.
//! - synchronous: accdes_k = law(outputs_k) (cacc2's acc_prec is cacc1's accdes of the
//!   same step), applied by the car during [t_k, t_k+1]: v_{k+1} = v_k + h accdes_k.

use platoon_sim::{record, Trace};

const H: f64 = 0.1;

fn trace(master: &str) -> Trace {
    trace_with(master, "")
}

/// The two-car platoon under `master`, with `extra` scenario text appended.
fn trace_with(master: &str, extra: &str) -> Trace {
    let text = format!(
        "h = {H}\nT = 5\nmaster = \"{master}\"\nintegrator = \"euler\"\nprecision = \"f64\"\n\
         [leader]\nx0 = 40.0\nv0 = 10.0\nlength = 4.0\n\
         [gains]\nC1 = 0.5\nxi = 1.0\nwn = 0.2\nd = 15.0\n\
         [[car]]\nx0 = 25.0\nv0 = 5.0\n[[car]]\nx0 = 15.0\nv0 = 7.0\n{extra}"
    );
    let m = platoon_model::load("t.toml", &text, &[]).unwrap();
    record(&m, false).unwrap().0
}

fn col(t: &Trace, name: &str) -> Vec<f64> {
    t.column(name).unwrap_or_else(|| panic!("no column {name}"))
}

/// model.md's law for car `i` (1-based) at row `k`, with `acc_prec` given.
fn law(t: &Trace, i: usize, k: usize, acc_prec: f64) -> f64 {
    let prec = if i == 1 {
        "leader".into()
    } else {
        format!("car{}", i - 1)
    };
    let me = format!("car{i}");
    let v = |s: &str| col(t, s)[k];
    let (x, v_me) = (v(&format!("{me}.x")), v(&format!("{me}.v")));
    let (x_prec, v_prec) = (v(&format!("{prec}.x")), v(&format!("{prec}.v")));
    let (acc_leader, v_leader) = (v("leader.a"), v("leader.v"));
    0.5 * acc_prec + 0.5 * acc_leader
        - 0.3 * (v_me - v_prec)
        - 0.1 * (v_me - v_leader)
        - 0.04 * (x - x_prec + 4.0 + 15.0)
}

fn near(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
        "{what}: {got} vs {want}"
    );
}

#[test]
fn jacobi_delays_every_connection_by_one_step() {
    let t = trace("jacobi");
    let (a1, a2) = (col(&t, "cacc1.accdes"), col(&t, "cacc2.accdes"));
    assert_eq!((a1[0], a2[0]), (0.0, 0.0));
    for k in 0..t.rows() - 1 {
        let lead_a = col(&t, "leader.a")[k];
        near(&format!("cacc1 k={k}"), a1[k + 1], law(&t, 1, k, lead_a));
        near(&format!("cacc2 k={k}"), a2[k + 1], law(&t, 2, k, a1[k]));
        near(
            &format!("car1.v k={k}"),
            col(&t, "car1.v")[k + 1],
            col(&t, "car1.v")[k] + H * a1[k],
        );
    }
}

#[test]
fn synchronous_applies_this_steps_command() {
    let t = trace("synchronous");
    let (a1, a2) = (col(&t, "cacc1.accdes"), col(&t, "cacc2.accdes"));
    // Step 0 already has its command (not the jacobi 0).
    assert!(a1[0].abs() > 0.1, "{}", a1[0]);
    for k in 0..t.rows() {
        let lead_a = col(&t, "leader.a")[k];
        near(&format!("cacc1 k={k}"), a1[k], law(&t, 1, k, lead_a));
        near(&format!("cacc2 k={k}"), a2[k], law(&t, 2, k, a1[k]));
        if k + 1 < t.rows() {
            near(
                &format!("car2.v k={k}"),
                col(&t, "car2.v")[k + 1],
                col(&t, "car2.v")[k] + H * a2[k],
            );
        }
    }
}

/// An attack unit of the synchronous master alters its input of the same step:
/// permanent from 1.0 s (step 10, paper listing), output_k = leader.v_k + 2 from k = 10.
/// Under jacobi it is output_{k+1} = input_k (+ 2 if active at k).
#[test]
fn attack_units_follow_the_master() {
    let attack =
        "[[attack]]\non = \"leader.v -> cacc1.v_leader\"\nattack_time = 1.0\nvalue = 2.0\n\
                  semantics = \"paper-listing\"\n";
    let t = trace_with("synchronous", attack);
    let (out, v) = (col(&t, "attack1.output"), col(&t, "leader.v"));
    for k in 0..t.rows() {
        let want = if k >= 10 { v[k] + 2.0 } else { v[k] };
        assert_eq!(out[k], want, "synchronous step {k}");
    }
    let t = trace_with("jacobi", attack);
    let (out, v) = (col(&t, "attack1.output"), col(&t, "leader.v"));
    assert_eq!(out[0], 0.0);
    for k in 0..t.rows() - 1 {
        let want = if k >= 10 { v[k] + 2.0 } else { v[k] };
        assert_eq!(out[k + 1], want, "jacobi step {k}");
    }
}
