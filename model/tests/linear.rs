//! Linear hybrid scenarios: the rigorous zero-order hold against an exact
//! rational Taylor series, and located loading errors.

// Matrices are indexed by (row, column): index loops say so best.
#![allow(clippy::needless_range_loop)]
use platoon_model::linear::{discretise, load_linear, Switching, SwitchingError};
use platoon_testkit::exact::{abs, inside, pow2, q, Q};

const PLAD01: &str = include_str!("../../specs/arch/plad01-bnd42.toml");
const PLAA01: &str = include_str!("../../specs/arch/plaa01-bnd42.toml");
const PLAN01: &str = include_str!("../../specs/arch/plan01-bnd50.toml");

/// `exp(M)` for an exact rational matrix by `TERMS` Taylor terms (Horner), and a tail bound.
fn exact_expm(m: &[Vec<Q>]) -> (Vec<Vec<Q>>, Q) {
    const TERMS: u32 = 40;
    let n = m.len();
    let id: Vec<Vec<Q>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if i == j { q(1.0) } else { q(0.0) })
                .collect()
        })
        .collect();
    let mut acc = id.clone();
    for k in (1..=TERMS).rev() {
        let kq = Q::from_integer(k.into());
        let mut next = id.clone();
        for i in 0..n {
            for j in 0..n {
                let mut s = q(0.0);
                for (l, row) in acc.iter().enumerate() {
                    if m[i][l] != q(0.0) {
                        s += &m[i][l] * &row[j];
                    }
                }
                next[i][j] += s / &kq;
            }
        }
        acc = next;
    }
    // ‖M‖∞ <= 2 here: the tail is below 2 * 2^41 / 41! < 6.7e-38 < 2^-123 in every entry.
    let norm = m
        .iter()
        .map(|r| r.iter().map(abs).fold(q(0.0), |a, b| a + b))
        .fold(q(0.0), |a, b| if b > a { b } else { a });
    assert!(norm <= q(2.0));
    (acc, pow2(-123))
}

#[test]
fn the_hold_encloses_the_exact_exponential_tightly() {
    let sys = load_linear("plad01", PLAD01, &[]).unwrap();
    let (n, p) = (sys.n(), sys.p());
    for mode in &sys.modes {
        let d = discretise(&mode.a, &mode.b, n, p, sys.h);
        // The f64 values themselves lie in the enclosure's decimal widening, so
        // exp(q(A h)) for the parsed A and h must be inside.
        let h = q(sys.h);
        let mut m = vec![vec![q(0.0); n + p]; n + p];
        for i in 0..n {
            for j in 0..n {
                m[i][j] = q(mode.a[i * n + j]) * &h;
            }
            for j in 0..p {
                m[i][n + j] = q(mode.b[i * p + j]) * &h;
            }
        }
        let (e, tail) = exact_expm(&m);
        for i in 0..n {
            for j in 0..n + p {
                let iv = if j < n {
                    d.phi.get(i, j)
                } else {
                    d.gamma.get(i, j - n)
                };
                let v = &e[i][j];
                let lo = v.clone() - &tail;
                let hi = v.clone() + &tail;
                assert!(
                    inside(&lo, iv.inf(), iv.sup()) && inside(&hi, iv.inf(), iv.sup()),
                    "{}: entry ({i}, {j}) = {} not in [{}, {}]",
                    mode.name,
                    v,
                    iv.inf(),
                    iv.sup()
                );
            }
        }
        assert!(d.phi.max_width() < 1e-12, "Φ width {}", d.phi.max_width());
        assert!(
            d.gamma.max_width() < 1e-12,
            "Γ width {}",
            d.gamma.max_width()
        );
    }
}

#[test]
fn specs_load_with_their_switching() {
    let sys = load_linear("plad01", PLAD01, &[]).unwrap();
    assert_eq!(sys.states.len(), 9);
    assert_eq!(sys.steps, 200);
    assert_eq!(
        sys.switching,
        Switching::Fixed(vec![(0, 0), (50, 1), (100, 0), (150, 1)])
    );
    assert_eq!(sys.fixed_mode(49), Some(0));
    assert_eq!(sys.fixed_mode(50), Some(1));
    let fine = load_linear("plad01", PLAD01, &[("h".into(), "0.02".into())]).unwrap();
    assert_eq!(fine.steps, 1000);
    assert_eq!(
        fine.switching,
        Switching::Fixed(vec![(0, 0), (250, 1), (500, 0), (750, 1)])
    );
    let any = load_linear("plaa01", PLAA01, &[]).unwrap();
    assert_eq!(
        any.switching,
        Switching::Any {
            initial: None,
            min_dwell: vec![0, 0]
        }
    );
    assert!(any.admissible(&[1; 200]).is_ok());
    assert!(sys.admissible(&[0; 200]).is_err());
    // PLAN01: the loss only after 10 s connected, reconnection at any time.
    let plan = load_linear("plan01", PLAN01, &[]).unwrap();
    assert_eq!(
        plan.switching,
        Switching::Any {
            initial: Some(0),
            min_dwell: vec![100, 0]
        }
    );
    let mut m = vec![0; 200];
    m[99..].fill(1);
    let e = plan.admissible(&m).unwrap_err();
    assert_eq!(
        e,
        SwitchingError::Dwell {
            step: 99,
            mode: 0,
            kept: 99,
            need: 100
        }
    );
    assert!(e.to_string().contains("leaves mode 0 after 99 steps"));
    m[99] = 0;
    m[101..].fill(0);
    assert!(
        plan.admissible(&m).is_ok(),
        "one step disconnected is allowed"
    );
    assert_eq!(
        plan.admissible(&[1; 200]),
        Err(SwitchingError::NotInitial),
        "connected first"
    );
}

#[test]
fn errors_are_located() {
    let bad = PLAD01.replacen(
        "  [0, 0, -1, 0, 0, 0, 0, 0, 0],",
        "  [0, 0, -1, 0, 0, 0, 0, 0],",
        1,
    );
    let e = load_linear("plad01.toml", &bad, &[])
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("plad01.toml:20:"), "{e}");
    assert!(
        e.contains("mode[1].A: row 2 has 8 entries, expected 9"),
        "{e}"
    );
    let e = load_linear("plad01.toml", PLAD01, &[("h".into(), "0.3".into())])
        .unwrap_err()
        .to_string();
    assert!(e.contains("not on the step grid"), "{e}");
    let bad = PLAD01.replacen(
        "modes = [\"connected\", \"disconnected\"",
        "modes = [\"conected\", \"disconnected\"",
        1,
    );
    let e = load_linear("plad01.toml", &bad, &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no mode `conected`") && e.contains("did you mean `connected`?"),
        "{e}"
    );
    let e = load_linear("x.toml", "kind = \"linear\"\nT = 1\nstates = [\"x\"]\ninput = []\nmode = []\nswitching = { kind = \"any\" }\nextra = 1\n", &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `extra`"), "{e}");
}
