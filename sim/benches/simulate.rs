//! Simulation throughput in unit-steps per second (divan's item/s counter with
//! items = units * steps): the paper's scenarios, and platoons of 4 to 1024
//! followers, with and without recording a trace. Target: >= 2e7 unit-steps/s
//! on one core, cost linear in the number of followers.
//!
//! `cargo bench -p platoon-sim` (add `-- --threads 1` to pin to one thread;
//! divan runs benchmarks on one thread by default).

use divan::counter::ItemsCount;
use divan::{black_box, Bencher};
use platoon_model::Model;
use platoon_sim::batch::{LaneRuns, LANES};

fn main() {
    divan::main();
}

const NOMINAL: &str = include_str!("../../specs/paper/nominal.toml");
const ATTACKED: &str = include_str!("../../specs/paper/acceleration-minus-permanent.toml");
const POSITION: &str = include_str!("../../specs/paper/position-plus-permanent.toml");

/// The paper's semantics and settings with `n` followers and one attack.
fn platoon_text(n: usize) -> String {
    format!(
        r#"name = "bench-{n}"
h = 0.1
T = 100
master = "jacobi"
integrator = "euler"
precision = "f32-cacc"

[leader]
x0 = 40.0
v0 = 10.0
length = 4.0
profile = {{ kind = "sine", amplitude = 1.2, frequency = 0.05, phase = 0.0, offset = -0.01 }}

[gains]
C1 = 0.5
xi = 1.0
wn = 0.2
d = 15.0

[followers]
count = {n}

[[attack]]
name = "attack1"
on = "cacc1.accdes -> cacc2.acc_prec"
kind = "permanent"
semantics = "authors-fmu"
attack_time = 10.0
value = -9.0
"#
    )
}

fn load(name: &str, text: &str) -> Model {
    platoon_model::load(name, text, &[]).expect("bench scenarios load")
}

fn unit_steps(m: &Model) -> ItemsCount {
    ItemsCount::new(m.units() * m.steps)
}

#[divan::bench(args = ["nominal", "acceleration-minus-permanent"])]
fn paper_summarize(bencher: Bencher, cell: &str) {
    let m = load(cell, if cell == "nominal" { NOMINAL } else { ATTACKED });
    bencher
        .counter(unit_steps(&m))
        .bench(|| platoon_sim::summarize(black_box(&m), false));
}

#[divan::bench(args = ["nominal", "acceleration-minus-permanent"])]
fn paper_record(bencher: Bencher, cell: &str) {
    let m = load(cell, if cell == "nominal" { NOMINAL } else { ATTACKED });
    bencher
        .counter(unit_steps(&m))
        .bench(|| platoon_sim::record(black_box(&m), false));
}

const FOLLOWERS: [usize; 5] = [4, 16, 64, 256, 1024];

#[divan::bench(args = FOLLOWERS)]
fn followers_summarize(bencher: Bencher, n: usize) {
    let m = load("bench", &platoon_text(n));
    bencher
        .counter(unit_steps(&m))
        .bench(|| platoon_sim::summarize(black_box(&m), false));
}

#[divan::bench(args = FOLLOWERS, sample_count = 30)]
fn followers_record(bencher: Bencher, n: usize) {
    let m = load("bench", &platoon_text(n));
    bencher
        .counter(unit_steps(&m))
        .bench(|| platoon_sim::record(black_box(&m), false));
}

/// Plexe's platoons as SUMO runs them (4 vehicles, 1 200 steps of 0.1 s):
/// SUMO steps per second, the figure to put beside SUMO's own (README).
#[divan::bench(args = ["acc", "cacc", "ploeg", "flatbed"])]
fn plexe_steps(bencher: Bencher, controller: &str) {
    let text = match controller {
        "acc" => include_str!("../../specs/plexe/acc.toml"),
        "cacc" => include_str!("../../specs/plexe/cacc.toml"),
        "ploeg" => include_str!("../../specs/plexe/ploeg.toml"),
        _ => include_str!("../../specs/plexe/flatbed.toml"),
    };
    let m = load(controller, text);
    bencher
        .counter(ItemsCount::new(m.steps))
        .bench(|| platoon_sim::summarize(black_box(&m), false));
}

/// Plexe's PLOEG platoon with 4 and 64 followers (120 s of 0.1 s):
/// unit-steps per second, beside the point-mass platoons'.
#[divan::bench(args = [4, 64])]
fn ploeg_followers(bencher: Bencher, n: usize) {
    let text = include_str!("../../specs/plexe/ploeg.toml");
    let set = [("followers.count".to_string(), n.to_string())];
    let m = platoon_model::load("ploeg", text, &set).expect("loads");
    bencher
        .counter(unit_steps(&m))
        .bench(|| platoon_sim::summarize(black_box(&m), false));
}

/// A batch of runs of the attacked cell (values -9, -8, ...): one by one,
/// and as one batch of lanes (`platoon_sim::batch`), same summaries. Counter: runs.
fn batch_runs() -> Vec<Model> {
    (0..LANES)
        .map(|l| {
            let sets = [("attack1.value".to_string(), format!("{}", l as f64 - 9.0))];
            platoon_model::load("attacked", ATTACKED, &sets).expect("bench scenarios load")
        })
        .collect()
}

#[divan::bench]
fn batch_runs_one_by_one(bencher: Bencher) {
    let models = batch_runs();
    bencher.counter(ItemsCount::new(LANES)).bench(|| {
        models
            .iter()
            .map(|m| platoon_sim::summarize(black_box(m), false))
            .collect::<Vec<_>>()
    });
}

#[divan::bench]
fn batch_runs_batched(bencher: Bencher) {
    let models = batch_runs();
    let refs: Vec<&Model> = models.iter().collect();
    bencher
        .counter(ItemsCount::new(LANES))
        .bench(|| platoon_sim::batch::summarize_lanes(black_box(&refs), false));
}

/// The sweep's inner loop: 64 attack values of `paper/position-plus-permanent`
/// through [`LaneRuns`] (one model, no model per point). Counter: runs.
#[divan::bench]
fn sweep_runs(bencher: Bencher) {
    bench_sweep(bencher, false);
}

/// [`sweep_runs`] with the batches' steps compiled ([`LaneRuns::compiled`],
/// as `platoon sweep` runs more than 4 batches): what is the same in every
/// lane (the leader, car 1 and its controller) computed once per step for
/// all batches. Counter: runs.
#[divan::bench]
fn sweep_runs_compiled(bencher: Bencher) {
    bench_sweep(bencher, true);
}

fn bench_sweep(bencher: Bencher, compiled: bool) {
    let m = load("position", POSITION);
    let ids = vec![platoon_model::ParamId::AttackValue(0)];
    let mut runs = LaneRuns::new(&m, ids, false)
        .expect("the cell runs")
        .expect("attack values are lane parameters");
    if compiled {
        runs = runs.compiled();
        assert!(runs.compiled_steps().is_some(), "the cell's steps compile");
    }
    let values: Vec<[f64; 1]> = (0..64).map(|i| [i as f64 * 0.5]).collect();
    let points: Vec<&[f64]> = values.iter().map(|v| &v[..]).collect();
    bencher
        .counter(ItemsCount::new(points.len()))
        .bench(|| runs.summarize(black_box(&points)));
}
