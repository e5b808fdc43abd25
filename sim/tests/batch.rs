//! Batched simulation: every lane is bit for bit its scalar run.

use platoon_model::Model;
use platoon_sim::batch::{batchable, summarize_lanes, Lanes, LANES};
use platoon_sim::summarize;

fn load(name: &str, sets: &[(&str, String)]) -> Model {
    let text = std::fs::read_to_string(format!(
        "{}/../specs/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    platoon_model::load(name, &text, &sets).unwrap()
}

/// Runs of a cell that differ in attack value and initial states.
fn lanes_of(name: &str, values: &[f64]) -> Vec<Model> {
    values
        .iter()
        .enumerate()
        .map(|(l, v)| {
            load(
                name,
                &[
                    ("attack1.value", format!("{v}")),
                    ("car2.v0", format!("{}", 5.0 + l as f64 * 0.25)),
                    ("leader.x0", format!("{}", 40.0 + l as f64)),
                ],
            )
        })
        .collect()
}

#[test]
fn lanes_are_the_scalar_runs() {
    let cells = [
        ("paper/speed-plus-permanent", [0.0, 5.8, 5.9, 14.0]),
        ("paper/speed-minus-periodic", [-3.0, -8.0, -20.0, -45.6]),
        ("paper/acceleration-plus-periodic", [0.5, 2.0, 4.0, 9.0]),
        (
            "paper/position-minus-permanent",
            [-1.0, -10.0, -30.0, -60.0],
        ),
        ("conformance/xprec_SC_inf", [-14.0, -1.0, 0.0, 3.0]),
    ];
    for (name, values) in cells {
        let models = lanes_of(name, &values);
        let refs: Vec<&Model> = models.iter().collect();
        for stop in [false, true] {
            let batched = summarize_lanes(&refs, stop);
            assert_eq!(batched.len(), values.len());
            for (m, b) in models.iter().zip(&batched) {
                let s = summarize(m, stop).unwrap();
                // `==` on f64 fields: every gap, time and spacing bit for bit (no NaN here).
                assert_eq!(b.as_ref().unwrap(), &s, "{name}, stop {stop}");
            }
        }
    }
}

#[test]
fn the_lanes_differ_as_their_scalar_runs_do() {
    let models: Vec<Model> = [0.0, 5.8, 5.9, 14.0]
        .iter()
        .map(|v| {
            load(
                "paper/speed-plus-permanent",
                &[("attack1.value", format!("{v}"))],
            )
        })
        .collect();
    let refs: Vec<&Model> = models.iter().collect();
    assert!(refs[1..].iter().all(|m| batchable(refs[0], m)));
    let s = summarize_lanes(&refs, false);
    let gaps: Vec<f64> = s
        .iter()
        .map(|s| s.as_ref().unwrap().min_gaps[0].gap)
        .collect();
    // Below the certified threshold [5.8824, 5.8826] no collision, above it one.
    assert!(
        gaps[0] > 0.0 && gaps[1] > 0.0 && gaps[2] < 0.0 && gaps[3] < 0.0,
        "{gaps:?}"
    );
    assert_eq!(gaps[0], 11.0);
    assert!(s[1].as_ref().unwrap().collision.is_none());
    assert!(gaps.windows(2).all(|w| w[0] > w[1]), "{gaps:?}");
    let c = s[3].as_ref().unwrap().collision.as_ref().unwrap();
    assert_eq!((c.step, c.front, c.rear), (182, 0, 1));
}

#[test]
fn other_schedules_or_gains_are_not_batched_but_answered_alike() {
    let a = load("paper/speed-plus-permanent", &[]);
    let later = load(
        "paper/speed-plus-permanent",
        &[("attack1.attack_time", "20".into())],
    );
    let gains = load("paper/speed-plus-permanent", &[("gains.wn", "0.3".into())]);
    assert!(!batchable(&a, &later));
    assert!(!batchable(&a, &gains));
    let models = [&a, &later, &gains, &a];
    let s = summarize_lanes(&models, false);
    for (m, b) in models.iter().zip(&s) {
        assert_eq!(b.as_ref().unwrap(), &summarize(m, false).unwrap());
    }
    // Fewer than LANES runs.
    let s = summarize_lanes(&models[..2], false);
    assert_eq!(s.len(), 2);
    assert_eq!(s[1].as_ref().unwrap(), &summarize(&later, false).unwrap());
}

#[test]
fn a_lane_that_cannot_run_gets_its_scalar_error() {
    let ok = load("paper/speed-plus-permanent", &[]);
    let uncertain = load(
        "paper/speed-plus-permanent",
        &[("attack1.value", "[0, 5]".into())],
    );
    let s = summarize_lanes(&[&ok, &ok, &uncertain, &ok], false);
    assert_eq!(
        s[2].as_ref().unwrap_err(),
        &summarize(&uncertain, false).unwrap_err()
    );
    assert_eq!(s[0].as_ref().unwrap(), &summarize(&ok, false).unwrap());
}

#[test]
fn the_domain_is_f64_lane_by_lane() {
    use platoon_model::Domain;
    let x = Lanes([1.0, -2.5, 1e300, 0.1]);
    let y = Lanes([3.0, 0.5, 1e300, 0.2]);
    assert_eq!(x.add(&y).0, [4.0, -2.0, 2e300, 0.1 + 0.2]);
    assert_eq!(
        x.axpy(0.1, &y).0,
        [
            1.0 + 0.1 * 3.0,
            -2.5 + 0.1 * 0.5,
            1e300 + 0.1 * 1e300,
            0.1 + 0.1 * 0.2
        ]
    );
    assert_eq!(Lanes::lin2(0.3, &x, 0.7, &y).0[3], 0.3 * 0.1 + 0.7 * 0.2);
    assert_eq!(x.round_f32().0, [1.0, -2.5, f64::INFINITY, 0.1f32 as f64]);
    assert_eq!(x.clamp(-1.0, 2.0).0, [1.0, -1.0, 2.0, 0.1]);
    assert_eq!((x.inf(), x.sup()), (-2.5, 1e300));
    assert!(Lanes([1.0, f64::NAN, 0.0, 0.0]).inf().is_nan());
}

#[test]
fn a_batched_sweep_is_the_scalar_sweep() {
    use platoon_sim::sweep::{run_grid, run_grid_batched, Grid};
    let text = std::fs::read_to_string(format!(
        "{}/../specs/paper/speed-plus-periodic.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let load = |extra: &[(String, String)]| platoon_model::load("s", &text, extra);
    // Values batch; attack times change the schedule (not batched); 7 x 3 = 21 runs, 5 batches, one short.
    let grid = Grid::parse(&[
        "attack1.attack_time=10,20,30".to_string(),
        "attack1.value=0:18:3".to_string(),
    ])
    .unwrap();
    for stop in [false, true] {
        let scalar = run_grid(&grid, |o| summarize(&load(o).unwrap(), stop), || {}).unwrap();
        let batched = run_grid_batched(
            &grid,
            |o| Ok::<_, platoon_sim::SimError>(load(o).unwrap()),
            stop,
            || {},
        )
        .unwrap();
        assert_eq!(batched, scalar);
        assert_eq!(batched.rows.len(), 21);
        assert!(
            batched.rows.iter().any(|r| r.collision) && batched.rows.iter().any(|r| !r.collision)
        );
    }
}

#[test]
fn a_batched_sweep_reports_the_first_failing_point() {
    use platoon_sim::sweep::{run_grid_batched, Grid};
    let text = std::fs::read_to_string(format!(
        "{}/../specs/paper/speed-plus-permanent.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let grid = Grid::parse(&["attack1.value=0:9:1".to_string()]).unwrap();
    let r = run_grid_batched(
        &grid,
        |o: &[(String, String)]| {
            if o[0].1 == "6" {
                Err(platoon_sim::SimError::ShortSequence {
                    name: "x".into(),
                    len: 0,
                    steps: 1,
                })
            } else {
                Ok(platoon_model::load("s", &text, o).unwrap())
            }
        },
        false,
        || {},
    );
    assert_eq!(r.unwrap_err().0, 6);
}

#[test]
fn attack_value_grids_skip_the_parsing_and_give_the_loaded_models() {
    use platoon_sim::sweep::{Grid, PointModels};
    let text = std::fs::read_to_string(format!(
        "{}/../specs/paper/position-plus-permanent.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let load = |o: &[(String, String)]| platoon_model::load("s", &text, o);
    let grid = Grid::parse(&["attack1.value=0:99.5:0.5".to_string()]).unwrap();
    let models = PointModels::new(&grid, load);
    assert!(models.is_shortcut());
    for i in 0..grid.len() {
        let o = grid.overrides(i);
        assert_eq!(models.model(&o).unwrap(), load(&o).unwrap(), "{o:?}");
    }
    // Another key (gains are compiled from the text): every point is loaded.
    for vary in [
        "gains.wn=0.1,0.2",
        "attack1.attack_time=10,20",
        "attack1.valu=1,2",
    ] {
        let grid = Grid::parse(&[vary.to_string()]).unwrap();
        let models = PointModels::new(&grid, load);
        assert!(!models.is_shortcut(), "{vary}");
        let o = grid.overrides(1);
        assert_eq!(models.model(&o).ok(), load(&o).ok());
    }
}

/// Plexe's vehicles: lanes where SUMO's clamps bind and lanes where they do
/// not, in one batch (the step function's branches on bounds see all four).
#[test]
fn plexe_lanes_are_the_scalar_runs() {
    for name in ["plexe/acc", "plexe/cacc", "plexe/ploeg", "plexe/flatbed"] {
        let models: Vec<Model> = [25.0, 5.0, 0.0, 40.0]
            .iter()
            .map(|v0| {
                load(
                    name,
                    &[
                        ("car2.v0", format!("{v0}")),
                        ("T", "70".into()),
                        ("leader.profile.times", "[0, 2, 6, 10, 14]".into()),
                        ("leader.profile.accel", "[0, 3.0, 0, -9.0, 0]".into()),
                    ],
                )
            })
            .collect();
        let refs: Vec<&Model> = models.iter().collect();
        assert!(
            refs.iter().all(|m| batchable(refs[0], m)),
            "{name}: one batch"
        );
        let batched = summarize_lanes(&refs, false);
        for (m, b) in models.iter().zip(&batched) {
            assert_eq!(b.as_ref().unwrap(), &summarize(m, false).unwrap(), "{name}");
        }
    }
}

/// A delay's and a replay's history slots go through the lanes like any state.
#[test]
fn lanes_of_delays_and_replays_are_the_scalar_runs() {
    for name in ["attacks/delay-position", "attacks/replay-position"] {
        let models = lanes_of(name, &[0.0; LANES]);
        assert!(models[0].layout.history > 0, "{name} keeps a history");
        let refs: Vec<&Model> = models.iter().collect();
        assert!(refs[1..].iter().all(|m| batchable(refs[0], m)));
        let batched = summarize_lanes(&refs, false);
        for (m, b) in models.iter().zip(&batched) {
            let s = summarize(m, false).unwrap();
            assert_eq!(b.as_ref().unwrap(), &s, "{name}");
        }
    }
}

/// A sweep of attack values through [`run_sweep`] (one model, the points'
/// values in the lanes) is the sweep of loaded models run one by one, row
/// for row and byte for byte in its CSV: on a paper cell (hundreds of
/// points, collisions in some lanes of a batch only) and on Plexe platoons
/// whose engines' clamps bind in some lanes only (speeds, decelerations).
#[test]
fn a_lane_sweep_is_the_one_by_one_sweep() {
    use platoon_sim::sweep::{run_grid, run_sweep, Grid, PointModels};
    let spec = |name: &str| {
        std::fs::read_to_string(format!(
            "{}/../specs/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap()
    };
    let speed_attack = "\n[[attack]]\nname = \"attack1\"\non = \"car1.v -> cacc2.v_prec\"\nkind = \"permanent\"\nattack_time = 8\nvalue = 0\n";
    let accel_attack = "\n[[attack]]\nname = \"attack1\"\non = \"car1.u -> cacc2.acc_prec\"\nkind = \"permanent\"\nattack_time = 8\nvalue = 0\n";
    let cases = [
        (
            spec("paper/position-plus-permanent"),
            vec!["attack1.value=-40:99:0.5".to_string()],
        ),
        (
            spec("plexe/cacc") + speed_attack,
            vec!["attack1.value=-30:30:0.5".to_string()],
        ),
        (
            // PLOEG reads its predecessor's speed from the radar: attack what
            // it reads over V2V, the predecessor's commanded acceleration.
            spec("plexe/ploeg") + accel_attack,
            vec!["attack1.value=-30:30:1.5".to_string()],
        ),
    ];
    /// A point that does not load or does not run.
    #[derive(Debug)]
    #[allow(dead_code)]
    enum Failed {
        Load(platoon_model::ScenarioError),
        Run(platoon_sim::SimError),
    }
    impl From<platoon_sim::SimError> for Failed {
        fn from(e: platoon_sim::SimError) -> Self {
            Failed::Run(e)
        }
    }
    for (text, vary) in cases {
        let load = |o: &[(String, String)]| platoon_model::load("s", &text, o);
        let grid = Grid::parse(&vary).unwrap();
        let models = PointModels::new(&grid, |o: &[(String, String)]| {
            load(o).map_err(Failed::Load)
        });
        assert!(models.is_shortcut(), "{vary:?}");
        for stop in [false, true] {
            let lanes = run_sweep(&grid, &models, stop, || {}).unwrap();
            let scalar = run_grid(&grid, |o| summarize(&load(o).unwrap(), stop), || {}).unwrap();
            assert_eq!(lanes, scalar, "{vary:?}, stop {stop}");
            assert_eq!(lanes.csv(), scalar.csv(), "{vary:?}, stop {stop}");
            let hits = lanes.rows.iter().filter(|r| r.collision).count();
            assert!(hits > 0 && hits < grid.len(), "{vary:?}: {hits} collisions");
        }
    }
}

/// A sweep of attack values runs the steps before the attack once
/// ([`LaneRuns::shared_steps`]), and every batch goes on from there: each
/// lane is still bit for bit its value's scalar run, on the Jacobi and the
/// synchronous master, stopping at collisions or not, and when the attack
/// starts at step 0 (nothing shared) or never (everything shared).
#[test]
fn shared_steps_change_no_lane() {
    use platoon_model::ParamId;
    use platoon_sim::batch::LaneRuns;
    // (cell, its settings, the steps shared)
    type Case<'a> = (&'a str, &'a [(&'a str, String)], usize);
    let cases: [Case; 5] = [
        // The authors' FMU first alters step 101 of an attack from 10 s (h = 0.1).
        ("paper/position-plus-permanent", &[], 101),
        // Synchronous: step k computes the attack outputs of step k + 1.
        ("plexe/ploeg-gain-margin", &[], 100),
        (
            "paper/speed-plus-periodic",
            &[("attack1.attack_time", "0".into())],
            0,
        ),
        (
            "paper/speed-plus-permanent",
            &[("attack1.attack_time", "100".into())],
            1001,
        ),
        (
            "paper/acceleration-minus-permanent",
            &[("attack1.attack_time", "18".into())],
            181,
        ),
    ];
    let values: Vec<[f64; 1]> = (0..LANES + 3).map(|l| [l as f64 * 2.5 - 20.0]).collect();
    let points: Vec<&[f64]> = values.iter().map(|v| &v[..]).collect();
    for (name, sets, shared) in cases {
        let m = load(name, sets);
        for stop in [false, true] {
            let runs = LaneRuns::new(&m, vec![ParamId::AttackValue(0)], stop)
                .unwrap()
                .unwrap();
            assert_eq!(runs.shared_steps(), shared, "{name}");
            let batched = runs.summarize(&points);
            for (v, b) in values.iter().zip(&batched) {
                let mut all: Vec<(&str, String)> = sets.to_vec();
                all.push(("attack1.value", format!("{}", v[0])));
                let s = summarize(&load(name, &all), stop).unwrap();
                assert_eq!(
                    b.as_ref().unwrap(),
                    &s,
                    "{name}, value {}, stop {stop}",
                    v[0]
                );
            }
        }
    }
}

/// Batches whose steps are compiled ([`LaneRuns::compiled`]) give every
/// lane its scalar run, bit for bit: on both masters, both integrators and
/// precisions, with delays' and replays' histories, jams, links with
/// latencies, a fallback controller, a ramp (too many distinct steps: not
/// compiled) and a detector (not traceable), varying an offset's value
/// alone (the cars ahead of it uniform) or initial states too (less
/// uniform), stopping at collisions or not.
#[test]
fn compiled_lanes_are_the_scalar_runs() {
    use platoon_model::ParamId;
    use platoon_sim::batch::LaneRuns;
    // (cell, settings, whether attack1 has a value, whether its steps compile)
    type Case<'a> = (&'a str, &'a [(&'a str, &'a str)], bool, bool);
    let cases: [Case; 11] = [
        ("paper/position-plus-permanent", &[], true, true),
        (
            "paper/speed-minus-periodic",
            &[("master", "synchronous")],
            true,
            true,
        ),
        (
            "paper/acceleration-plus-periodic",
            &[("precision", "f64"), ("integrator", "zoh")],
            true,
            true,
        ),
        ("attacks/delay-position", &[], false, true),
        ("attacks/replay-position", &[], false, true),
        ("attacks/jam-position", &[], false, true),
        ("links/latency-car2", &[], false, true),
        ("links/network-latency", &[], false, true),
        (
            "plexe/cacc-jam-fallback",
            &[
                ("jam_acc.attack_time", "10"),
                ("jam_speed.attack_time", "10.5"),
            ],
            false,
            false,
        ),
        ("attacks/ramp-speed", &[], true, false),
        ("detectors/position-sanity", &[], true, false),
    ];
    for (name, sets, valued, compiles) in cases {
        let sets: Vec<(&str, String)> = sets.iter().map(|(k, v)| (*k, v.to_string())).collect();
        let m = load(name, &sets);
        let last = m.cars.len() - 1;
        let v0 = format!("car{}.v0", last + 1);
        let mut id_sets = vec![vec![ParamId::CarV0(last), ParamId::LeaderX0]];
        if valued {
            id_sets.push(vec![ParamId::AttackValue(0)]);
            id_sets.push(vec![ParamId::AttackValue(0), ParamId::CarV0(last)]);
        }
        for ids in id_sets {
            // A point's value at each id, and its settings.
            let point = |l: usize| -> Vec<(f64, (&str, String))> {
                ids.iter()
                    .map(|id| {
                        let (x, key) = match id {
                            ParamId::AttackValue(_) => (l as f64 * 1.75 - 30.0, "attack1.value"),
                            ParamId::LeaderX0 => (40.0 + l as f64 * 0.5, "leader.x0"),
                            _ => (4.0 + l as f64 * 0.125, v0.as_str()),
                        };
                        (x, (key, format!("{x}")))
                    })
                    .collect()
            };
            let points: Vec<Vec<f64>> = (0..LANES + 5)
                .map(|l| point(l).into_iter().map(|p| p.0).collect())
                .collect();
            let refs: Vec<&[f64]> = points.iter().map(Vec::as_slice).collect();
            for stop in [false, true] {
                let runs = LaneRuns::new(&m, ids.clone(), stop).unwrap().unwrap();
                let runs = runs.compiled();
                assert_eq!(runs.compiled_steps().is_some(), compiles, "{name}");
                for (l, b) in runs.summarize(&refs).into_iter().enumerate() {
                    let mut all = sets.clone();
                    all.extend(point(l).into_iter().map(|p| p.1));
                    let s = summarize(&load(name, &all), stop).unwrap();
                    assert_eq!(b.unwrap(), s, "{name}, {ids:?}, lane {l}, stop {stop}");
                }
            }
        }
    }
}

/// Lanes that leave the range of f64 stop there; the cars every lane shares
/// (car 1, before the attacked car 2) are still observed for the others,
/// and each stopped lane keeps what it saw up to its stop (a collision and
/// a divergence at once, or a divergence alone: no answer).
#[test]
fn compiled_lanes_that_diverge_keep_their_own_steps() {
    use platoon_model::ParamId;
    use platoon_sim::batch::LaneRuns;
    let m = load("paper/position-plus-permanent", &[]);
    let values: Vec<f64> = (0..LANES * 5)
        .map(|l| match l % 7 {
            0 => 1e308,
            3 => -1e308,
            5 => f64::MAX,
            _ => l as f64 * 0.5,
        })
        .collect();
    let points: Vec<[f64; 1]> = values.iter().map(|&v| [v]).collect();
    let refs: Vec<&[f64]> = points.iter().map(|p| p.as_slice()).collect();
    let mut diverged = 0;
    for stop in [false, true] {
        let runs = LaneRuns::new(&m, vec![ParamId::AttackValue(0)], stop)
            .unwrap()
            .unwrap()
            .compiled();
        assert!(runs.compiled_steps().is_some());
        for (l, b) in runs.summarize(&refs).into_iter().enumerate() {
            let one = load(
                "paper/position-plus-permanent",
                &[("attack1.value", format!("{:e}", values[l]))],
            );
            let s = summarize(&one, stop);
            diverged += matches!(&s, Ok(s) if s.diverged.is_some()) as usize;
            diverged += s.is_err() as usize;
            assert_eq!(b, s, "lane {l} ({}), stop {stop}", values[l]);
        }
    }
    assert!(diverged > 0, "no lane diverged: the test tests nothing");
}

/// Every lane collides and has its accident by the authors' metric before
/// a second attack (1e300 m on car 3's view of car 2, from 80 s) makes every
/// lane diverge: the divergence is still seen once nothing else is looked for.
#[test]
fn compiled_lanes_diverge_after_every_collision() {
    use platoon_model::ParamId;
    use platoon_sim::batch::LaneRuns;
    let path = format!(
        "{}/../specs/paper/position-plus-permanent.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(path).unwrap()
        + "[[attack]]\nname = \"attack2\"\non = \"car2.x -> cacc3.x_prec\"\nkind = \"permanent\"\n\
           semantics = \"authors-fmu\"\nattack_time = 80.0\nvalue = 1e300\n";
    let load = |sets: &[(String, String)]| platoon_model::load("div.toml", &text, sets).unwrap();
    let m = load(&[]);
    let values: Vec<[f64; 1]> = (0..LANES * 5).map(|l| [40.0 + l as f64 * 0.25]).collect();
    let refs: Vec<&[f64]> = values.iter().map(|p| p.as_slice()).collect();
    let runs = LaneRuns::new(&m, vec![ParamId::AttackValue(0)], false)
        .unwrap()
        .unwrap()
        .compiled();
    assert!(runs.compiled_steps().is_some());
    for (l, b) in runs.summarize(&refs).into_iter().enumerate() {
        let s = platoon_sim::summarize(
            &load(&[("attack1.value".into(), format!("{}", values[l][0]))]),
            false,
        );
        let one = s.as_ref().unwrap();
        assert!(
            one.collision.is_some() && one.authors_accident.is_some(),
            "lane {l}"
        );
        assert_eq!(
            one.diverged.as_ref().map(|d| d.time),
            Some(80.5),
            "lane {l}"
        );
        // Debug, not ==: the diverged value is NaN.
        assert_eq!(format!("{b:?}"), format!("{s:?}"), "lane {l}");
    }
}

/// A platoon of `cars` followers with `attacks` (TOML `[[attack]]` tables)
/// on the given master, integrator and precision.
fn platoon(cars: usize, setting: (&str, &str, &str), attacks: &str) -> String {
    let (master, integrator, precision) = setting;
    let mut t = format!(
        "h = 0.1\nT = 30\nmaster = \"{master}\"\nintegrator = \"{integrator}\"\nprecision = \"{precision}\"\n\
         [leader]\nx0 = {x0}\nv0 = 10.0\nlength = 4.0\n\
         profile = {{ kind = \"sine\", amplitude = 1.2, frequency = 0.05, phase = 0.0, offset = -0.01 }}\n\
         [gains]\nC1 = 0.5\nxi = 1.0\nwn = 0.2\nd = 15.0\n",
        x0 = 10.0 * (cars + 1) as f64
    );
    for i in 0..cars {
        t += &format!(
            "[[car]]\nx0 = {}\nv0 = 5.0\n",
            10.0 * (cars - i) as f64 - 5.0
        );
    }
    t + attacks
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// Compiled batches of generated platoons under one or two attacks of
    /// every shape (offsets permanent or periodic, delays, replays, jams,
    /// link latencies), on both masters, integrators and precisions, with
    /// an offset's value and a car's initial speed varied in the lanes:
    /// every lane is its scalar run, bit for bit.
    #[test]
    fn compiled_batches_of_generated_platoons_are_their_scalar_runs(
        cars in 2usize..5,
        setting in proptest::sample::select(vec![
            ("jacobi", "euler", "f32-cacc"),
            ("synchronous", "euler", "f64"),
            ("jacobi", "zoh", "f64"),
            ("synchronous", "zoh", "f32-cacc"),
        ]),
        shape in proptest::sample::select(vec!["permanent", "periodic", "delay", "replay", "jam", "latency"]),
        to in 2usize..4,
        signal in proptest::sample::select(vec![("x", "x_prec"), ("v", "v_prec")]),
        start in 0u32..120,
        second in proptest::bool::ANY,
        stop in proptest::bool::ANY,
    ) {
        use platoon_model::ParamId;
        use platoon_sim::batch::LaneRuns;
        let to = to.min(cars);
        let on = format!("car{}.{} -> cacc{to}.{}", to - 1, signal.0, signal.1);
        let at = f64::from(start) / 10.0;
        let first = match shape {
            "permanent" => format!(
                "[[attack]]\nname = \"attack1\"\non = \"{on}\"\nkind = \"permanent\"\nattack_time = {at}\nvalue = 0.0\n"
            ),
            "periodic" => format!(
                "[[attack]]\nname = \"attack1\"\non = \"{on}\"\nkind = \"periodic\"\nperiod = 1.5\nattack_time = {at}\nvalue = 0.0\n"
            ),
            "latency" => format!("[[link]]\nname = \"attack1\"\non = \"{on}\"\nlatency = 0.3\n"),
            "jam" => format!(
                "[[attack]]\nname = \"attack1\"\non = \"{on}\"\nkind = \"permanent\"\nattack_time = {at}\nshape = \"jam\"\n"
            ),
            s => format!(
                "[[attack]]\nname = \"attack1\"\non = \"{on}\"\nkind = \"permanent\"\nattack_time = {at}\nshape = \"{s}\"\ndelay = 2.0\n"
            ),
        };
        // A second attack, an offset on the leader's speed seen by cacc1.
        let other = "[[attack]]\nname = \"attack2\"\non = \"leader.v -> cacc1.v_leader\"\nkind = \"permanent\"\nattack_time = 5.0\nvalue = -1.5\n";
        let text = platoon(cars, setting, &(first + if second { other } else { "" }));
        let m = platoon_model::load("gen", &text, &[]).unwrap();
        let valued = matches!(shape, "permanent" | "periodic");
        let mut ids = vec![ParamId::CarV0(cars - 1)];
        let mut keys = vec![format!("car{cars}.v0")];
        if valued {
            ids.push(ParamId::AttackValue(0));
            keys.push("attack1.value".into());
        }
        let points: Vec<Vec<f64>> = (0..LANES + 3)
            .map(|l| vec![4.0 + l as f64 * 0.125, l as f64 * 2.5 - 40.0][..ids.len()].to_vec())
            .collect();
        let refs: Vec<&[f64]> = points.iter().map(Vec::as_slice).collect();
        let runs = LaneRuns::new(&m, ids, stop).unwrap().unwrap().compiled();
        proptest::prop_assert!(runs.compiled_steps().is_some(), "{text}");
        for (p, b) in points.iter().zip(runs.summarize(&refs)) {
            let sets: Vec<(String, String)> = keys.iter().cloned().zip(p.iter().map(|v| format!("{v}"))).collect();
            let s = summarize(&platoon_model::load("gen", &text, &sets).unwrap(), stop).unwrap();
            proptest::prop_assert_eq!(b.unwrap(), s, "{}\n{:?}", text, p);
        }
    }
}
