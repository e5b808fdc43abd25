//! `verify`'s text report: the headline per property, the box, the details.

use super::*;

/// The first line about one property: the verdict in capitals, then the gist.
pub(super) fn headline(model: &Model, v: &Verified) -> String {
    let r = &v.report;
    let name = &r.covers.property;
    match r.outcome {
        Outcome::Proved => format!(
            "PROVED   {name}: holds for every run of the box, certified margin {}",
            r.margin.map_or("-".to_string(), num)
        ),
        Outcome::Refuted => {
            let Some(c) = &r.counterexample else {
                return format!("REFUTED  {name}");
            };
            let who = c
                .involved(model, &v.property)
                .map(|s| format!("{s} "))
                .unwrap_or_else(|| "violated ".to_string());
            let after = c
                .after_attack
                .map(|x| format!(" ({})", export::since_attack(x)))
                .unwrap_or_default();
            let point: Vec<String> = c.point.iter().map(|(n, x)| format!("{n} = {x}")).collect();
            let with = match (point.is_empty(), c.each_step.is_empty()) {
                (false, _) => format!(" with {}", point.join(", ")),
                (true, false) => " with the each-step values in the details".to_string(),
                (true, true) => String::new(),
            };
            format!(
                "REFUTED  {name}: {who}at t = {} s{after}{with}",
                clean_time(c.time)
            )
        }
        Outcome::Unknown => {
            let wrapped = r.covers.method.kind() == DomainKind::Interval
                && v.smallest_bound().is_some_and(|u| {
                    u.margin.is_nan() || u.margin <= -platoon_reach::verify::WRAPPING_BOUND
                });
            let why = match r.stop {
                _ if wrapped => {
                    "the interval enclosure diverges (wrapping effect; try --domain affine)"
                        .to_string()
                }
                s => stop_hint(s),
            };
            let bound = v
                .smallest_bound()
                .map(|u| {
                    format!(
                        "; smallest certified bound {}{}{}",
                        num(u.margin),
                        atom_text(&v.property, u.atom)
                            .map(|t| format!(" ({t})"))
                            .unwrap_or_default(),
                        u.time
                            .map(|t| format!(" at t = {} s", clean_time(t)))
                            .unwrap_or_default()
                    )
                })
                .unwrap_or_default();
            format!("UNKNOWN  {name}: {why}{bound}")
        }
    }
}

pub(crate) fn box_lines(o: &mut String, b: &BoxDoc) {
    if b.degenerate {
        let _ = writeln!(
            o,
            "box        none: no parameter is uncertain, so the box is one point and the verdict is about one run (enclosed soundly all the same)"
        );
        return;
    }
    let mut first = true;
    let mut line = |o: &mut String, s: String| {
        let _ = writeln!(o, "{} {s}", if first { "box       " } else { "          " });
        first = false;
    };
    for d in &b.parameters {
        line(o, format!("{} in [{}, {}]", d.name, d.lo, d.hi));
    }
    for e in &b.each_step {
        line(o, each_step_line(e));
    }
    for n in &b.radar_noise {
        line(
            o,
            format!(
                "{} noise in [-{b}, {b}], fresh at every step (radar)",
                n.name,
                b = n.bound
            ),
        );
    }
    for s in &b.attack_times {
        let text = match s.of {
            StartOf::Phase => format!(
                "{}.phase in [{}, {}]: every phase on the grid in it, {} phases, each verified",
                s.attack, s.lo, s.hi, s.schedules
            ),
            StartOf::AttackTime => format!(
                "{}.attack_time in [{}, {}]: every start in it, {} distinct schedules, each verified",
                s.attack, s.lo, s.hi, s.schedules
            ),
        };
        line(o, text);
    }
}

pub(super) fn details(o: &mut String, a: &VerifyArgs, model: &Model, v: &Verified) {
    let r = &v.report;
    let _ = writeln!(o);
    let _ = writeln!(o, "property   {}", r.covers.property);
    let _ = writeln!(o, "formula    {}", r.covers.formula);
    match r.outcome {
        Outcome::Proved => proved_lines(o, v),
        Outcome::Refuted => refuted_lines(o, a, model, v),
        Outcome::Unknown => unknown_lines(o, model, v),
    }
    let _ = writeln!(
        o,
        "search     {} split{}, {} box{} proved, {:.2} s",
        r.splits,
        if r.splits == 1 { "" } else { "s" },
        r.boxes_proved,
        if r.boxes_proved == 1 { "" } else { "es" },
        r.elapsed_ms / 1e3
    );
}

fn proved_lines(o: &mut String, v: &Verified) {
    let r = &v.report;
    let _ = writeln!(
        o,
        "verdict    PROVED: every run of the box satisfies it (certified enclosure, {} domain)",
        r.covers.method.name()
    );
    if let Some(m) = r.margin {
        let at = r
            .margin_at
            .and_then(|(a, t)| {
                atom_text(&v.property, Some(a))
                    .map(|x| format!(", attained by `{x}` at t = {} s", clean_time(t)))
            })
            .unwrap_or_default();
        let _ = writeln!(
                o,
                "margin     {} (certified lower bound of the robustness over the box, in the atoms' units: m for gaps{at})",
                num(m)
            );
    }
}

fn refuted_lines(o: &mut String, a: &VerifyArgs, model: &Model, v: &Verified) {
    let (r, p) = (&v.report, &v.property);
    let _ = writeln!(
            o,
            "verdict    REFUTED: a run of the box violates it (counterexample replayed by the simulator)"
        );
    if let Some(c) = &r.counterexample {
        for (n, x) in &c.point {
            let _ = writeln!(o, "  point    {n} = {x}");
        }
        for (n, s) in &c.each_step {
            played_line(o, model, n, s);
        }
        let after = c
            .after_attack
            .map(|x| format!(", {}", export::since_attack(x)))
            .unwrap_or_default();
        let _ = writeln!(
            o,
            "  at       t = {} s (step {}){after}",
            clean_time(c.time),
            c.step
        );
        if let Some(who) = c.involved(model, p) {
            let _ = writeln!(o, "  cars     {who}");
        }
        if let Some(t) = atom_text(p, c.atom) {
            let _ = writeln!(o, "  atom     {t}: value {}", num(c.value));
        }
        if let Some(cmd) = replay_command(&a.scenario, c) {
            let _ = writeln!(o, "  replay   {cmd}");
        }
    }
}

/// What an each-step attacker played, in one line (every value is in the JSON).
fn played_line(o: &mut String, model: &Model, n: &str, s: &[(f64, f64)]) {
    let pl = Played::new(n, s);
    let noise = model
        .noisy_channels()
        .into_iter()
        .find(|&(i, c)| model.noise_name(i, c) == n)
        .map(|(_, c)| (-model.radar.bound(c), model.radar.bound(c)));
    let lo_hi = model
        .attacks
        .iter()
        .find(|x| x.name == n)
        .and_then(|x| match x.value {
            platoon_model::AttackValue::EachStep(lo, hi) => Some((lo, hi)),
            _ => None,
        })
        .or(noise);
    let at = |b: f64| s.iter().filter(|p| p.1 == b).count();
    let ends = lo_hi
        .map(|(lo, hi)| {
            format!(
                ", {} at the low bound, {} at the high bound",
                at(lo),
                at(hi)
            )
        })
        .unwrap_or_default();
    let _ = writeln!(
            o,
            "  played   {n}: {} active steps{}, values in [{}, {}], mean {}{ends} (every value: --format json)",
            pl.active_steps,
            match (pl.from, pl.to) {
                (Some(f), Some(t)) => format!(" from t = {} s to {} s", clean_time(f), clean_time(t)),
                _ => String::new(),
            },
            pl.min.map_or("-".into(), num),
            pl.max.map_or("-".into(), num),
            pl.mean.map_or("-".into(), num),
        );
}

fn unknown_lines(o: &mut String, model: &Model, v: &Verified) {
    let (r, p) = (&v.report, &v.property);
    let _ = writeln!(
        o,
        "verdict    UNKNOWN: neither proved nor refuted (stop: {})",
        r.stop.name()
    );
    if let Some(reason) = &r.reason {
        let _ = writeln!(o, "reason     {reason}");
    }
    if let Some(u) = v.smallest_bound() {
        let _ = writeln!(
                o,
                "closest    certified bound {}{}{} (negative: the enclosure reaches the violation there)",
                num(u.margin),
                atom_text(p, u.atom)
                    .map(|t| format!(" of {t}"))
                    .unwrap_or_default(),
                u.time
                    .map(|t| format!(" at t = {} s", clean_time(t)))
                    .unwrap_or_default()
            );
    }
    let n = r.undecided.len();
    let _ = writeln!(
        o,
        "undecided  {n} sub-box{}{}",
        if n == 1 { "" } else { "es" },
        if n > TEXT_UNDECIDED {
            format!(" (first {TEXT_UNDECIDED} shown; --format json lists all)")
        } else {
            String::new()
        }
    );
    for u in r.undecided.iter().take(TEXT_UNDECIDED) {
        undecided_line(o, model, u);
    }
}

/// One undecided sub-box: its ranges and starts, and its bound.
fn undecided_line(o: &mut String, model: &Model, u: &Undecided) {
    let mut parts: Vec<String> = u
        .subbox
        .dims
        .iter()
        .map(|d| format!("{} in [{}, {}]", d.name, d.lo, d.hi))
        .collect();
    parts.extend(
        u.subbox
            .starts
            .iter()
            .map(|&(j, t)| format!("{} starts at {} s", model.attacks[j].name, t)),
    );
    if parts.is_empty() {
        parts.push("the whole box".into());
    }
    let bound = if u.atom.is_some() {
        format!(
            "bound {}{}",
            num(u.margin),
            u.time
                .map(|t| format!(" at t = {} s", clean_time(t)))
                .unwrap_or_default()
        )
    } else {
        "not analysed (timeout)".to_string()
    };
    let _ = writeln!(o, "  {}: {bound}", parts.join(", "));
}

pub(super) fn text_report(
    a: &VerifyArgs,
    model: &Model,
    results: &[Verified],
    files: &[FileDoc],
    elapsed: f64,
) -> String {
    let mut o = String::new();
    for v in results {
        let _ = writeln!(o, "{}", headline(model, v));
    }
    let _ = writeln!(o);
    let _ = writeln!(o, "scenario   {} ({})", model.name, model.source);
    let _ = writeln!(o, "semantics  {}", model.semantics_line());
    let _ = writeln!(
        o,
        "horizon    {} s, {} steps of h = {} s",
        model.horizon(),
        model.steps,
        model.h
    );
    if let Some(first) = results.first() {
        box_lines(&mut o, &BoxDoc::of(&first.report.covers));
    }
    let _ = writeln!(
        o,
        "domain     {} (max {} splits per property{})",
        a.domain
            .to_possible_value()
            .map_or("?".into(), |v| v.get_name().to_string()),
        a.max_splits,
        a.timeout
            .map(|t| format!(", timeout {t} s per property"))
            .unwrap_or_default()
    );
    for v in results {
        details(&mut o, a, model, v);
    }
    if !files.is_empty() {
        let _ = writeln!(o);
        for f in files {
            let what = if f.written { "written" } else { "not written" };
            let note = f
                .note
                .as_deref()
                .map(|n| format!(": {n}"))
                .unwrap_or_default();
            let _ = writeln!(o, "{:<12}{} {what}{note}", f.flag, f.path);
        }
    }
    if results.len() > 1 {
        let _ = writeln!(o, "elapsed    {:.2} s in all", elapsed);
    }
    o
}

// ---- files ---------------------------------------------------------------

/// An each-step attacker's line of the box: what it chooses, and in what.
fn each_step_line(e: &EachStepDoc) -> String {
    match e.chooses {
        Chooses::Value => format!(
            "{}.value chosen afresh at every active step in [{}, {}] (each-step attacker)",
            e.attack, e.lo, e.hi
        ),
        Chooses::Lag => format!(
            "{}.lag chosen afresh at every active step in [{}, {}] s (a delay of chosen lag)",
            e.attack, e.lo, e.hi
        ),
        Chooses::Jam => format!(
            "{} jams or delivers, chosen afresh at every active step (a chosen jam, within its bounds)",
            e.attack
        ),
        Chooses::Loss => format!(
            "{}.loss: the network down or up at every step as it chooses, within the loss bounds (1 loses, 0 delivers)",
            e.attack
        ),
    }
}
