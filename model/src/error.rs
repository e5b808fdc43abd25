//! Located input errors: every message names where the bad input came from
//! (file, line and column, or the `--set` key) and how to fix it.

use core::fmt;
use core::ops::Range;

/// Where a piece of scenario input came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Origin {
    File { line: usize, column: usize },
    Set { key: String },
    Nowhere,
}

/// A scenario that cannot be loaded.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct ScenarioError {
    pub source_name: String,
    pub origin: Origin,
    /// The field, as a dotted path (`attack[0].period`), when one is to blame.
    pub field: Option<String>,
    pub message: String,
    pub help: Option<String>,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.origin {
            Origin::File { line, column } => write!(f, "{}:{line}:{column}: ", self.source_name)?,
            Origin::Set { key } => write!(f, "--set {key}: ")?,
            Origin::Nowhere => write!(f, "{}: ", self.source_name)?,
        }
        // `--set attack1.value=x` blames the field it set: say the key once.
        let field = self.field.as_ref().filter(|field| match &self.origin {
            Origin::Set { key } => key != *field,
            _ => true,
        });
        if let Some(field) = field {
            write!(f, "{field}: ")?;
        }
        write!(f, "{}", self.message)?;
        if let Some(help) = &self.help {
            write!(f, "\n  help: {help}")?;
        }
        Ok(())
    }
}

/// The text a scenario was read from, plus the `--set` overrides spliced into it.
///
/// Override values are parsed at virtual offsets past the end of the file, so
/// any span (from the TOML deserializer or a `Spanned` field) maps back to
/// either a file position or an override key.
#[derive(Clone, Debug)]
pub struct SourceMap {
    pub name: String,
    text: String,
    overrides: Vec<(Range<usize>, String)>,
}

impl SourceMap {
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        SourceMap {
            name: name.into(),
            text: text.into(),
            overrides: Vec::new(),
        }
    }

    pub fn text(&self) -> &str {
        &self.text
    }

    /// Reserves a virtual range for an override value of `len` bytes, returning its start.
    pub fn add_override(&mut self, key: &str, len: usize) -> usize {
        let start = self
            .overrides
            .last()
            .map_or(self.text.len() + 1, |(r, _)| r.end + 1);
        self.overrides.push((start..start + len, key.to_string()));
        start
    }

    pub fn origin(&self, span: Option<Range<usize>>) -> Origin {
        let Some(span) = span else {
            return Origin::Nowhere;
        };
        if span.start <= self.text.len() {
            // A span may start inside a multi-byte character: count from its first byte.
            let mut start = span.start;
            while !self.text.is_char_boundary(start) {
                start -= 1;
            }
            let upto = &self.text[..start];
            let line = upto.matches('\n').count() + 1;
            let column = upto.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            return Origin::File { line, column };
        }
        for (r, key) in &self.overrides {
            if span.start >= r.start && span.start <= r.end {
                return Origin::Set { key: key.clone() };
            }
        }
        Origin::Nowhere
    }

    pub fn error(
        &self,
        span: Option<Range<usize>>,
        field: impl Into<Option<String>>,
        message: impl Into<String>,
        help: impl Into<Option<String>>,
    ) -> ScenarioError {
        ScenarioError {
            source_name: self.name.clone(),
            origin: self.origin(span),
            field: field.into(),
            message: message.into(),
            help: help.into(),
        }
    }
}

/// The closest of `candidates` to `word`, if it is close enough to be a typo.
pub fn did_you_mean<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let mut best: Option<(usize, &str)> = None;
    let limit = 2.max(word.len() / 3);
    let lower = word.to_lowercase();
    let chars = lower.chars().count();
    for c in candidates {
        let c_lower = c.to_lowercase();
        // The distance is at least the difference in length: skip hopeless (and costly) pairs.
        if c_lower.chars().count().abs_diff(chars) > limit {
            continue;
        }
        let d = edit_distance(&lower, &c_lower);
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_map_to_lines_and_overrides() {
        let mut m = SourceMap::new("s.toml", "a = 1\nbb = 2\n");
        assert_eq!(m.origin(Some(6..7)), Origin::File { line: 2, column: 1 });
        assert_eq!(m.origin(Some(11..12)), Origin::File { line: 2, column: 6 });
        let start = m.add_override("attack1.value", 2);
        assert_eq!(
            m.origin(Some(start..start + 2)),
            Origin::Set {
                key: "attack1.value".into()
            }
        );
        let start2 = m.add_override("h", 3);
        assert!(start2 > start + 2);
        assert_eq!(
            m.origin(Some(start2 + 1..start2 + 2)),
            Origin::Set { key: "h".into() }
        );
    }

    #[test]
    fn a_span_inside_a_character_counts_from_its_first_byte() {
        // Byte 1 is inside `é` (2 bytes): slicing there used to panic.
        let m = SourceMap::new("s.toml", "é = 1\nñ = 2\n");
        assert_eq!(m.origin(Some(1..2)), Origin::File { line: 1, column: 1 });
        assert_eq!(m.origin(Some(8..9)), Origin::File { line: 2, column: 1 });
        assert_eq!(m.origin(Some(4..5)), Origin::File { line: 1, column: 4 });
    }

    #[test]
    fn a_set_key_that_is_the_field_is_printed_once() {
        let e = |key: &str, field: &str| ScenarioError {
            source_name: "s.toml".into(),
            origin: Origin::Set { key: key.into() },
            field: Some(field.into()),
            message: "bad".into(),
            help: None,
        };
        assert_eq!(e("h", "h").to_string(), "--set h: bad");
        assert_eq!(
            e("attack1.start", "attack1.attack_time").to_string(),
            "--set attack1.start: attack1.attack_time: bad"
        );
    }

    #[test]
    fn suggestions() {
        assert_eq!(
            did_you_mean("vaule", ["value", "kind", "name"]),
            Some("value")
        );
        assert_eq!(did_you_mean("zzzzzz", ["value", "kind"]), None);
        // Too far in length to be within the edit distance: skipped, not compared.
        assert_eq!(did_you_mean(&"v".repeat(10_000), ["value"]), None);
        assert_eq!(
            did_you_mean("valu", ["value", "values_and_more"]),
            Some("value")
        );
        assert_eq!(
            did_you_mean("x_perc", ["x_prec", "x", "v_prec"]),
            Some("x_prec")
        );
    }
}
