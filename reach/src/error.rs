//! Why a verification or a threshold search could not run, or must not be believed.

use thiserror::Error;

/// A reach failure. [`ReachError::is_input`] tells a problem of the question
/// (too many start schedules, an attack that never acts) from a defect of the
/// tool (a sampled run outside its own enclosure).
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ReachError {
    #[error("{attack}.attack_time in [{lo}, {hi}] has more than {limit} distinct schedules to enumerate; narrow the range")]
    TooManyStarts {
        attack: String,
        lo: f64,
        hi: f64,
        limit: usize,
    },
    #[error("the uncertain attack starts give more than {limit} combinations of schedules; narrow the attack_time ranges")]
    TooManyStartCombinations { limit: usize },
    #[error("no attack number {0} in the scenario")]
    NoSuchAttack(usize),
    #[error("{0} is of kind \"none\": it never alters its input")]
    NeverActive(String),
    #[error("{0}: a replayed sequence of values has no threshold; give `value` as a number or {{ each_step = [lo, hi] }}")]
    SequenceValue(String),
    #[error("{0} is a jam: it has no value to search; its threshold is over its duration (verify a window: kind = \"window\", end = ...)")]
    JamHasNoValue(String),
    #[error("{0} is a {1}: it has no value to search; its threshold is over its lag (the largest harmless one, every shorter one proved)")]
    LagHasNoValue(String, &'static str),
    #[error("{0}.attack_time is a range: a jam's certified duration is from one start (a window's end is a time, so later starts would be checked with shorter jams); give a point start, or verify the window")]
    JamDurationNeedsStart(String),
    #[error("no detector number {0} in the scenario")]
    NoSuchDetector(usize),
    #[error("detector {0} has no tolerance to search (a range or sanity check has fixed bounds)")]
    NoTolerance(String),
    #[error("{0}: the car's law has no such gain (a range may be searched for its headway, lambda, spacing, kp, kd, ka, kv or d, as its kind has them)")]
    NoSuchGain(String),
    #[error("{0}: precision = \"f32-cacc\" rounds Rajamani's gains to float32 before the law; search it with precision = \"f64\"")]
    GainInFloat32(String),
    #[error("{0} is already a range: its threshold is searched from its scenario value; give it a number")]
    GainIsRange(String),
    #[error("the search runs from the gain's scenario value {base} to --max, the far end, which must be another finite number, found {to}")]
    BadGainEnd { base: f64, to: f64 },
    #[error("{0} is a jam whose steps the attacker chooses: it has no duration to search; verify it (every choice of steps within its activity)")]
    ChosenJamHasNoDuration(String),
    #[error("{0} is a link's beacon without a loss: it has no burst of loss to search; give it a loss (loss = {{ max_burst = ... }}) or verify it")]
    NoLossToSearch(String),
    #[error("{0} is not an invariant: a worst case brackets `always` of atoms joined by `and` (e.g. no-collision, or always (gap.car2 >= 3))")]
    NotAnInvariant(String),
    #[error("eps must be a positive number, found {0}")]
    BadEps(f64),
    #[error("the search maximum must be a positive number, found {0}")]
    BadMax(f64),
    #[error(transparent)]
    Escape(Box<Escape>),
    #[error("internal error: {0}; please report this bug")]
    Internal(&'static str),
}

impl ReachError {
    /// Whether the question, not the tool, is at fault (a usage or input error).
    pub fn is_input(&self) -> bool {
        !matches!(self, ReachError::Escape(_) | ReachError::Internal(_))
    }
}

/// A simulated run of a box that leaves the box's enclosure: a soundness bug.
/// Reported instead of any verdict, since a verdict from that enclosure is void.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("internal error: the simulated run at the {sample} of a box leaves the enclosure: atom {atom} ({formula}) = {value} at t = {time} s, outside [{lo}, {hi}] (point: {point}); no verdict is given; please report this soundness bug")]
pub struct Escape {
    pub sample: String,
    pub formula: String,
    pub atom: usize,
    pub time: f64,
    pub value: f64,
    pub lo: f64,
    pub hi: f64,
    /// The sampled point, as `name = value` pairs.
    pub point: String,
}
