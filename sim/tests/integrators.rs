//! The two integrators of model.md against their closed forms, on a leader with
//! a constant acceleration a (profile amplitude 0, offset a):
//! zero-order hold is exact for it, x_k = x0 + v0 t + a t^2 / 2; forward Euler
//! gives v_k = v0 + a h k and x_k = x0 + h (k v0 + a h k (k - 1) / 2).

use platoon_sim::record;

const A: f64 = 0.5;

/// The leader's x column of a 60-step run under `master` and `integrator`.
fn leader_x(master: &str, integrator: &str) -> Vec<f64> {
    let text = format!(
        "h = 0.1\nT = 6\nmaster = \"{master}\"\nintegrator = \"{integrator}\"\n\
         [leader]\nx0 = 40.0\nv0 = 10.0\nlength = 4.0\n\
         profile = {{ kind = \"sine\", amplitude = 0.0, frequency = 0.05, phase = 0.0, offset = {A:?} }}\n\
         [followers]\ncount = 1\n"
    );
    let m = platoon_model::load("t.toml", &text, &[]).unwrap();
    let (trace, _) = record(&m, false).unwrap();
    trace.column("leader.x").expect("leader.x")
}

fn close(what: &str, got: &[f64], want: impl Fn(f64) -> f64) {
    assert_eq!(got.len(), 61, "{what}");
    let want: Vec<f64> = (0..got.len()).map(|k| want(k as f64)).collect();
    platoon_testkit::compare::assert_close(what, got, &want, 1e-9);
}

#[test]
fn zero_order_hold_is_exact_for_constant_acceleration() {
    let h = 0.1;
    close("zoh", &leader_x("synchronous", "zoh"), |k| {
        let t = k * h;
        40.0 + 10.0 * t + A * t * t / 2.0
    });
}

#[test]
fn forward_euler_lags_by_its_known_error() {
    let h = 0.1;
    let euler = |k: f64| 40.0 + h * (k * 10.0 + A * h * k * (k - 1.0) / 2.0);
    close(
        "synchronous euler",
        &leader_x("synchronous", "euler"),
        euler,
    );
    close("jacobi euler", &leader_x("jacobi", "euler"), euler);
}
