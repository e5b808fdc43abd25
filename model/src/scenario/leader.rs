//! The leader: its initial state, length and acceleration profile.

use super::ctx::{opt_f64, Ctx, Num};
use super::raw::{ProfileKind, RawAccel, RawLeader, RawProfile};
use super::S;
use crate::error::ScenarioError;
use crate::model::{Leader, Param, Profile, Shape};
use std::ops::Range;

/// The leader; what is not given is the authors' (model.md).
pub(super) fn compile_leader(c: &Ctx, raw: &Option<S<RawLeader>>) -> Result<Leader, ScenarioError> {
    match raw {
        None => Ok(Leader {
            x0: Param::Point(40.0),
            v0: Param::Point(10.0),
            length: 4.0,
            profile: default_profile(),
            engine: None,
            a0: 0.0,
            u0: 0.0,
        }),
        Some(l) => {
            let l = l.get_ref();
            let profile = match &l.profile {
                None => default_profile(),
                Some(p) => compile_profile(c, p)?,
            };
            Ok(Leader {
                x0: l
                    .x0
                    .as_ref()
                    .map_or(Ok(Param::Point(40.0)), |v| c.param(v, "leader.x0"))?,
                v0: l
                    .v0
                    .as_ref()
                    .map_or(Ok(Param::Point(10.0)), |v| c.param(v, "leader.v0"))?,
                length: l
                    .length
                    .as_ref()
                    .map_or(Ok(4.0), |v| c.positive(v, "leader.length"))?,
                profile,
                engine: None,
                a0: 0.0,
                u0: 0.0,
            })
        }
    }
}

/// Authors' leader (model.md).
fn default_profile() -> Profile {
    Profile {
        shape: Shape::Sine {
            frequency: 0.05,
            phase: 0.0,
        },
        amplitude: Param::Point(1.2),
        offset: Param::Point(-0.01),
    }
}

fn compile_profile(c: &Ctx, p: &S<RawProfile>) -> Result<Profile, ScenarioError> {
    let span = p.span();
    let p = p.get_ref();
    let kind: ProfileKind = c.choice(
        &Some(p.kind.clone()),
        "leader.profile.kind",
        ProfileKind::Sine,
    )?;
    match kind {
        ProfileKind::Sine => sine(c, p, span),
        ProfileKind::Constant => constant(c, p, span),
        ProfileKind::Piecewise => piecewise(c, p, span),
    }
}

/// A field the profile's kind does not take, when present.
fn reject_field(
    c: &Ctx,
    kind: ProfileKind,
    present: bool,
    name: &str,
    s: Range<usize>,
) -> Result<(), ScenarioError> {
    if present {
        Err(c.err(
            s,
            &format!("leader.profile.{name}"),
            format!("a {kind:?} profile has no `{name}`").to_lowercase(),
            None,
        ))
    } else {
        Ok(())
    }
}

fn sine(c: &Ctx, p: &RawProfile, span: Range<usize>) -> Result<Profile, ScenarioError> {
    let reject = |present: bool, name: &str, s: Range<usize>| {
        reject_field(c, ProfileKind::Sine, present, name, s)
    };
    let sp = |o: &Option<S<f64>>| o.as_ref().map_or(span.clone(), |v| v.span());
    reject(
        p.accel.is_some(),
        "accel",
        p.accel.as_ref().map_or(span.clone(), |v| v.span()),
    )?;
    reject(
        p.times.is_some(),
        "times",
        p.times.as_ref().map_or(span.clone(), |v| v.span()),
    )?;
    let frequency = opt_f64(c, &p.frequency, "leader.profile.frequency", 0.05)?;
    if frequency < 0.0 {
        return Err(c.err(
            sp(&p.frequency),
            "leader.profile.frequency",
            format!("expected a frequency >= 0 Hz, found {}", Num(frequency)),
            None,
        ));
    }
    Ok(Profile {
        shape: Shape::Sine {
            frequency,
            phase: opt_f64(c, &p.phase, "leader.profile.phase", 0.0)?,
        },
        amplitude: p.amplitude.as_ref().map_or(Ok(Param::Point(1.2)), |v| {
            c.param(v, "leader.profile.amplitude")
        })?,
        offset: p.offset.as_ref().map_or(Ok(Param::Point(-0.01)), |v| {
            c.param(v, "leader.profile.offset")
        })?,
    })
}

fn constant(c: &Ctx, p: &RawProfile, span: Range<usize>) -> Result<Profile, ScenarioError> {
    let reject = |present: bool, name: &str, s: Range<usize>| {
        reject_field(c, ProfileKind::Constant, present, name, s)
    };
    for (present, name, s) in [
        (
            p.amplitude.is_some(),
            "amplitude",
            p.amplitude.as_ref().map(|v| v.span()),
        ),
        (
            p.frequency.is_some(),
            "frequency",
            p.frequency.as_ref().map(|v| v.span()),
        ),
        (
            p.phase.is_some(),
            "phase",
            p.phase.as_ref().map(|v| v.span()),
        ),
        (
            p.offset.is_some(),
            "offset",
            p.offset.as_ref().map(|v| v.span()),
        ),
        (
            p.times.is_some(),
            "times",
            p.times.as_ref().map(|v| v.span()),
        ),
    ] {
        reject(present, name, s.unwrap_or(span.clone()))?;
    }
    let accel = match &p.accel {
        None => Param::Point(0.0),
        Some(a) => match a.get_ref() {
            RawAccel::One(x) => c.checked_param(*x, a.span(), "leader.profile.accel")?,
            RawAccel::Many(_) => {
                return Err(c.err(
                    a.span(),
                    "leader.profile.accel",
                    "a constant profile takes one number",
                    Some("use kind = \"piecewise\" with times = [...] for a list".into()),
                ))
            }
        },
    };
    Ok(Profile {
        shape: Shape::Zero,
        amplitude: Param::Point(0.0),
        offset: accel,
    })
}

fn piecewise(c: &Ctx, p: &RawProfile, span: Range<usize>) -> Result<Profile, ScenarioError> {
    let reject = |present: bool, name: &str, s: Range<usize>| {
        reject_field(c, ProfileKind::Piecewise, present, name, s)
    };
    for (present, name, s) in [
        (
            p.frequency.is_some(),
            "frequency",
            p.frequency.as_ref().map(|v| v.span()),
        ),
        (
            p.phase.is_some(),
            "phase",
            p.phase.as_ref().map(|v| v.span()),
        ),
    ] {
        reject(present, name, s.unwrap_or(span.clone()))?;
    }
    let Some(times) = &p.times else {
        return Err(c.err(
            span,
            "leader.profile",
            "a piecewise profile needs `times` and `accel`",
            Some("e.g. times = [0, 20, 40], accel = [0.5, 0, -0.5]".into()),
        ));
    };
    let accel = match &p.accel {
        Some(a) => match a.get_ref() {
            RawAccel::Many(v) => v.clone(),
            RawAccel::One(_) => {
                return Err(c.err(
                    a.span(),
                    "leader.profile.accel",
                    "a piecewise profile takes a list of accelerations",
                    None,
                ))
            }
        },
        None => {
            return Err(c.err(
                span,
                "leader.profile",
                "a piecewise profile needs `accel`",
                None,
            ))
        }
    };
    let t = times.get_ref();
    if t.len() != accel.len() || t.is_empty() {
        return Err(c.err(
            times.span(),
            "leader.profile.times",
            format!(
                "{} times but {} accelerations: give one acceleration per segment start",
                t.len(),
                accel.len()
            ),
            None,
        ));
    }
    if t[0] != 0.0 {
        return Err(c.err(
            times.span(),
            "leader.profile.times",
            format!("the first segment must start at 0, found {}", Num(t[0])),
            None,
        ));
    }
    if t.iter().chain(&accel).any(|x| !x.is_finite()) || t.windows(2).any(|w| w[1] <= w[0]) {
        return Err(c.err(
            times.span(),
            "leader.profile.times",
            "times must be finite and strictly increasing, accelerations finite",
            None,
        ));
    }
    Ok(Profile {
        shape: Shape::Piecewise {
            times: t.clone(),
            accel,
        },
        amplitude: p.amplitude.as_ref().map_or(Ok(Param::Point(1.0)), |v| {
            c.param(v, "leader.profile.amplitude")
        })?,
        offset: p.offset.as_ref().map_or(Ok(Param::Point(0.0)), |v| {
            c.param(v, "leader.profile.offset")
        })?,
    })
}
