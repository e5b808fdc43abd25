//! `verify`'s files: the counterexample's trace and the box's enclosure (CSV, SVG).

use super::*;

pub(super) fn cex_files(
    a: &VerifyArgs,
    results: &[Verified],
    files: &mut Vec<FileDoc>,
) -> Result<(), CliError> {
    if a.cex_csv.is_none() && a.cex_plot.is_none() {
        return Ok(());
    }
    let refuted = results
        .iter()
        .find_map(|v| v.report.counterexample.as_ref().map(|c| (v, c)));
    let several = results
        .iter()
        .filter(|v| v.report.counterexample.is_some())
        .count()
        > 1;
    let note = |v: &Verified| {
        several.then(|| {
            format!(
                "the counterexample of `{}`, the first refuted property",
                v.report.covers.property
            )
        })
    };
    // Each counterexample file: written from the first refuted property, or said absent.
    let mut cex_file = |flag: &'static str,
                        path: &Option<PathBuf>,
                        write: &dyn Fn(&Path, &Counterexample) -> Result<(), CliError>|
     -> Result<(), CliError> {
        let Some(p) = path else { return Ok(()) };
        let (written, note) = match refuted {
            Some((v, c)) => {
                write(p, c)?;
                (true, note(v))
            }
            None => (
                false,
                Some("no property was refuted, so there is no counterexample".into()),
            ),
        };
        files.push(FileDoc {
            flag,
            path: p.display().to_string(),
            written,
            note,
        });
        Ok(())
    };
    cex_file("--cex-csv", &a.cex_csv, &|p, c| {
        written(export::write_atomic_with(p, |w| {
            export::write_trace_csv(&c.trace, w)
        }))
    })?;
    cex_file("--cex-plot", &a.cex_plot, &|p, c| {
        let summary = platoon_sim::summarize(&c.model, false)?;
        let svg = platoon_sim::plot::trace_svg(&c.model, &c.trace, &summary)
            .map_err(|e| CliError::other(format!("{}: {e}", p.display())))?;
        written(export::write_atomic(p, svg.as_bytes()))
    })?;
    Ok(())
}

/// The enclosure files. Simulated points of the box are checked against the
/// enclosure: one outside it would be a soundness bug, reported as a failure.
pub(super) fn tube_files(
    a: &VerifyArgs,
    model: &Model,
    results: &[Verified],
    opts: &VerifyOptions,
    files: &mut Vec<FileDoc>,
) -> Result<(), CliError> {
    if a.tube_csv.is_none() && a.tube_plot.is_none() {
        return Ok(());
    }
    let props: Vec<&Property> = results.iter().map(|v| &v.property).collect();
    let table = TubeTable::compute(model, &props, opts)?;
    let samples: Vec<(String, platoon_sim::Trace)> =
        platoon_reach::plot::samples(model, SAMPLES, 1)
            .into_iter()
            .filter_map(|s| {
                platoon_sim::record(&s.model, false)
                    .ok()
                    .map(|(t, _)| (s.label, t))
            })
            .collect();
    for (label, trace) in &samples {
        if let Some(out) = table.first_outside(model, trace) {
            return Err(CliError::other(format!(
                "internal error: the simulated run at the {label} of the box leaves the enclosure: {} = {} at t = {} s, outside [{}, {}]; please report this soundness bug",
                out.column,
                out.value,
                clean_time(model.time(out.step)),
                out.lo,
                out.hi
            )));
        }
    }
    if let Some(p) = &a.tube_csv {
        let mut preamble = vec![
            "platoon verify --tube-csv: certified enclosure [lo, hi] of every output, gap and property atom over the whole parameter box".to_string(),
            format!("scenario: {} ({})", model.name, model.source),
            format!("semantics: {}", model.semantics_line()),
            format!(
                "domain: {}; {} reachability run(s) joined (one per attack-start choice)",
                table.domain, table.runs
            ),
        ];
        if let Some(first) = results.first() {
            let b = BoxDoc::of(&first.report.covers);
            let mut parts: Vec<String> = b
                .parameters
                .iter()
                .map(|d| format!("{} in [{}, {}]", d.name, d.lo, d.hi))
                .collect();
            parts.extend(b.each_step.iter().map(|e| {
                format!(
                    "{}.{} each step in [{}, {}]",
                    e.attack,
                    e.chooses.name(),
                    e.lo,
                    e.hi
                )
            }));
            parts.extend(
                b.attack_times
                    .iter()
                    .map(|s| format!("{}.{} in [{}, {}]", s.attack, s.of.key(), s.lo, s.hi)),
            );
            preamble.push(format!(
                "box: {}",
                if parts.is_empty() {
                    "one point (no uncertain parameter)".to_string()
                } else {
                    parts.join("; ")
                }
            ));
        }
        for v in results {
            preamble.push(format!(
                "property {}: {}",
                v.report.covers.property, v.report.covers.formula
            ));
        }
        written(export::write_atomic_with(p, |w| {
            table.write_csv(&preamble, w)
        }))?;
        files.push(FileDoc {
            flag: "--tube-csv",
            path: p.display().to_string(),
            written: true,
            note: None,
        });
    }
    if let Some(p) = &a.tube_plot {
        let verdicts: Vec<String> = results
            .iter()
            .map(|v| format!("{} {}", v.report.covers.property, v.report.outcome.name()))
            .collect();
        let headline = format!(
            "{}: enclosure of every run of the box ({}); {}",
            model.name,
            table.domain,
            verdicts.join(", ")
        );
        let svg = platoon_reach::plot::tube_svg(model, &table, &samples, &headline)
            .map_err(|e| CliError::other(format!("{}: {e}", p.display())))?;
        written(export::write_atomic(p, svg.as_bytes()))?;
        files.push(FileDoc {
            flag: "--tube-plot",
            path: p.display().to_string(),
            written: true,
            note: Some(format!(
                "{} simulated runs drawn on the bands",
                samples.len()
            )),
        });
    }
    Ok(())
}
