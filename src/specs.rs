//! Scenarios bundled into the binary, so the main job runs from any directory.

/// (name, TOML text) of every file under specs/.
pub const BUNDLED: &[(&str, &str)] = &[
    (
        "attacks/delay-position",
        include_str!("../specs/attacks/delay-position.toml"),
    ),
    (
        "attacks/delay-speed",
        include_str!("../specs/attacks/delay-speed.toml"),
    ),
    (
        "attacks/replay-position",
        include_str!("../specs/attacks/replay-position.toml"),
    ),
    (
        "arch/plad01-bnd42",
        include_str!("../specs/arch/plad01-bnd42.toml"),
    ),
    (
        "arch/plad01-bnd30",
        include_str!("../specs/arch/plad01-bnd30.toml"),
    ),
    (
        "arch/plaa01-bnd42",
        include_str!("../specs/arch/plaa01-bnd42.toml"),
    ),
    (
        "arch/plaa01-bnd50",
        include_str!("../specs/arch/plaa01-bnd50.toml"),
    ),
    (
        "arch/plan01-bnd50",
        include_str!("../specs/arch/plan01-bnd50.toml"),
    ),
    (
        "links/latency-car2",
        include_str!("../specs/links/latency-car2.toml"),
    ),
    (
        "paper/acceleration-minus-periodic",
        include_str!("../specs/paper/acceleration-minus-periodic.toml"),
    ),
    (
        "paper/acceleration-minus-permanent",
        include_str!("../specs/paper/acceleration-minus-permanent.toml"),
    ),
    (
        "paper/acceleration-plus-periodic",
        include_str!("../specs/paper/acceleration-plus-periodic.toml"),
    ),
    (
        "paper/acceleration-plus-permanent",
        include_str!("../specs/paper/acceleration-plus-permanent.toml"),
    ),
    ("paper/nominal", include_str!("../specs/paper/nominal.toml")),
    (
        "paper/position-minus-periodic",
        include_str!("../specs/paper/position-minus-periodic.toml"),
    ),
    (
        "paper/position-minus-permanent",
        include_str!("../specs/paper/position-minus-permanent.toml"),
    ),
    (
        "paper/position-plus-periodic",
        include_str!("../specs/paper/position-plus-periodic.toml"),
    ),
    (
        "paper/position-plus-permanent",
        include_str!("../specs/paper/position-plus-permanent.toml"),
    ),
    (
        "paper/speed-minus-periodic",
        include_str!("../specs/paper/speed-minus-periodic.toml"),
    ),
    (
        "paper/speed-minus-permanent",
        include_str!("../specs/paper/speed-minus-permanent.toml"),
    ),
    (
        "paper/speed-plus-periodic",
        include_str!("../specs/paper/speed-plus-periodic.toml"),
    ),
    (
        "paper/speed-plus-permanent",
        include_str!("../specs/paper/speed-plus-permanent.toml"),
    ),
    (
        "conformance/acc_C1C2_inf",
        include_str!("../specs/conformance/acc_C1C2_inf.toml"),
    ),
    (
        "conformance/acc_C1C2_period",
        include_str!("../specs/conformance/acc_C1C2_period.toml"),
    ),
    (
        "conformance/acc_LC_period",
        include_str!("../specs/conformance/acc_LC_period.toml"),
    ),
    (
        "conformance/acc_SC_inf",
        include_str!("../specs/conformance/acc_SC_inf.toml"),
    ),
    (
        "conformance/acc_SC_period",
        include_str!("../specs/conformance/acc_SC_period.toml"),
    ),
    (
        "conformance/standardplatooning",
        include_str!("../specs/conformance/standardplatooning.toml"),
    ),
    (
        "conformance/xprec_LC_period",
        include_str!("../specs/conformance/xprec_LC_period.toml"),
    ),
    (
        "conformance/xprec_SC_inf",
        include_str!("../specs/conformance/xprec_SC_inf.toml"),
    ),
    (
        "detectors/position-sanity",
        include_str!("../specs/detectors/position-sanity.toml"),
    ),
    (
        "detectors/speed-ramp-rate",
        include_str!("../specs/detectors/speed-ramp-rate.toml"),
    ),
    (
        "detectors/speed-rate-radar",
        include_str!("../specs/detectors/speed-rate-radar.toml"),
    ),
    (
        "detectors/position-radar-fallback",
        include_str!("../specs/detectors/position-radar-fallback.toml"),
    ),
    (
        "detectors/each-step-radar",
        include_str!("../specs/detectors/each-step-radar.toml"),
    ),
    (
        "detectors/each-step-radar-noise",
        include_str!("../specs/detectors/each-step-radar-noise.toml"),
    ),
    ("plexe/acc", include_str!("../specs/plexe/acc.toml")),
    (
        "plexe/acc-radar-noise",
        include_str!("../specs/plexe/acc-radar-noise.toml"),
    ),
    ("plexe/cacc", include_str!("../specs/plexe/cacc.toml")),
    (
        "plexe/cacc-jam-fallback",
        include_str!("../specs/plexe/cacc-jam-fallback.toml"),
    ),
    ("plexe/flatbed", include_str!("../specs/plexe/flatbed.toml")),
    ("plexe/ploeg", include_str!("../specs/plexe/ploeg.toml")),
];

/// The bundled scenario called `name` (`paper/nominal`, `paper/nominal.toml`, `specs/paper/nominal.toml`).
pub fn bundled(name: &str) -> Option<(&'static str, &'static str)> {
    let n = name.trim_start_matches("./");
    let n = n.strip_prefix("specs/").unwrap_or(n);
    let n = n.strip_suffix(".toml").unwrap_or(n);
    BUNDLED.iter().find(|(k, _)| *k == n).copied()
}
