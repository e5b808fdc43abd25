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
    #[error("{}", combinations_text(*.limit, .factors))]
    TooManyStartCombinations {
        limit: usize,
        /// The enumerated ranges multiplied, each with its choices.
        factors: Vec<Enumerated>,
    },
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
    /// How to fix the question, where the message alone does not say.
    pub fn help(&self) -> Option<String> {
        match self {
            ReachError::TooManyStartCombinations { factors, .. } => {
                Some(combinations_help(factors))
            }
            _ => None,
        }
    }

    /// Whether the question, not the tool, is at fault (a usage or input error).
    pub fn is_input(&self) -> bool {
        !matches!(self, ReachError::Escape(_) | ReachError::Internal(_))
    }
}

/// One range a verification enumerates, a root per choice: its parameter
/// (`attack1.attack_time`, `acc.phase`, `attack1.lag`), how many choices
/// it has, what they are, and whether `[network]` wrote it (its range is
/// then every generated link's).
#[derive(Clone, Debug, PartialEq)]
pub struct Enumerated {
    pub name: String,
    pub count: usize,
    pub of: Enumerates,
    pub network: bool,
}

/// What an enumerated range's choices are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Enumerates {
    /// An attack's starts, one per distinct schedule of its `attack_time`.
    Start,
    /// A link beacon's phases on the grid of its `phase`.
    Phase,
    /// A fixed but unknown lag's lags on the grid.
    Lag,
}

impl Enumerates {
    fn plural(self) -> &'static str {
        match self {
            Enumerates::Start => "starts",
            Enumerates::Phase => "phases",
            Enumerates::Lag => "lags",
        }
    }
}

/// The most factors [`ReachError::TooManyStartCombinations`] lists.
const LISTED: usize = 4;

/// What multiplied past `limit`: each range of more than one choice, the
/// `[network]` links' phases said once (the same range on each).
fn combinations_text(limit: usize, factors: &[Enumerated]) -> String {
    let many = || factors.iter().filter(|f| f.count > 1);
    let network: Vec<&Enumerated> = many().filter(|f| f.network).collect();
    let mut product: Vec<String> = Vec::new();
    if let Some(f) = network.first() {
        product.push(format!(
            "network.phase ({} {} on each of {} links)",
            f.count,
            f.of.plural(),
            network.len()
        ));
    }
    let own: Vec<&Enumerated> = many().filter(|f| !f.network).collect();
    product.extend(
        own.iter()
            .take(LISTED)
            .map(|f| format!("{} ({} {})", f.name, f.count, f.of.plural())),
    );
    if own.len() > LISTED {
        product.push(format!("{} more", own.len() - LISTED));
    }
    format!(
        "the enumerated ranges give more than {limit} combinations of schedules: {}",
        product.join(" x ")
    )
}

/// How to bring the combinations of `factors` under the limit: narrow the
/// kinds of range that multiplied.
fn combinations_help(factors: &[Enumerated]) -> String {
    let has = |of: Enumerates, network: bool| {
        factors
            .iter()
            .any(|f| f.count > 1 && f.of == of && f.network == network)
    };
    let mut fix = Vec::new();
    if has(Enumerates::Start, false) {
        fix.push("narrow the attack_time ranges (or give points)");
    }
    if has(Enumerates::Phase, false) {
        fix.push("narrow the [[link]] phase ranges (or give points)");
    }
    if has(Enumerates::Phase, true) {
        fix.push("give [network] a point phase (its range is every generated link's), and a connection whose phase must range a [[link]] of its own");
    }
    if has(Enumerates::Lag, false) || has(Enumerates::Lag, true) {
        fix.push("narrow the lag ranges (or give points)");
    }
    fix.join("; ")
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
