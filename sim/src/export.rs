//! Results as files and text: atomic writes, the trace as CSV and JSON, and the
//! human-readable summary of a run.
//!
//! Numbers in CSV are printed with Rust's shortest round-trip `{}` formatting
//! of f64 and in JSON with serde_json's (also shortest round-trip), so a value
//! read back is bit-identical to the one simulated.

use crate::metrics::{Collision, Summary};
use crate::trace::Trace;
use platoon_model::Model;
use serde::ser::{SerializeSeq, Serializer};
use serde::Serialize;
use std::fmt::Write as _;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

/// An f64 as its `Display` prints it (the shortest digits that read back
/// to the same bits, never an exponent), by zmij where that prints the
/// same: several times faster, for the many numbers of a sweep's CSV and
/// table. Shortest digits of at most 15 significant figures are unique
/// (DBL_DIG = 15: two decimals of 15 digits never read as one f64), so
/// every shortest printer gives them; with 16 or 17 there may be two, and
/// zmij and `Display` do not always pick the same. Those go to `Display`,
/// as do exponents (zmij's `1e-7`), non-finite values, widths and
/// precisions; zmij's integers (`5.0`) lose their `.0`.
/// `tests::shortest_is_display` compares them on 400 000 bit patterns.
#[derive(Clone, Copy)]
pub struct Shortest(pub f64);

impl std::fmt::Display for Shortest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut buffer = zmij::Buffer::new();
        match self.by_zmij(&mut buffer) {
            Some(s) if f.width().is_none() && f.precision().is_none() => f.write_str(s),
            _ => self.0.fmt(f),
        }
    }
}

impl Shortest {
    /// Appends the digits to `o`, without the formatting machinery.
    #[inline]
    pub fn push_to(self, o: &mut String) {
        let mut buffer = zmij::Buffer::new();
        match self.by_zmij(&mut buffer) {
            Some(s) => o.push_str(s),
            None => {
                let _ = write!(o, "{}", self.0);
            }
        }
    }

    /// zmij's digits where they are `Display`'s (see the type's doc).
    #[inline]
    fn by_zmij(self, buffer: &mut zmij::Buffer) -> Option<&str> {
        if !self.0.is_finite() {
            return None;
        }
        let s = buffer.format_finite(self.0);
        if s.contains('e') || significant_digits(s) > 15 {
            return None;
        }
        Some(s.strip_suffix(".0").unwrap_or(s))
    }
}

/// An f64 with `places` decimals as `{:.places$}` prints it (the exact
/// binary value rounded half to even), by integer arithmetic where it fits
/// in 128 bits (places <= 8, magnitudes below 2^93): `Display`'s exact
/// mode falls back to a big-number algorithm on most values, the slowest
/// part of a large sweep's table. Others go to `Display`.
/// `tests::fixed_is_display` compares them.
#[derive(Clone, Copy)]
pub struct Fixed(pub f64, pub usize);

impl std::fmt::Display for Fixed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (v, places) = (self.0, self.1);
        if f.width().is_some() {
            return f.pad(&format!("{v:.places$}"));
        }
        let Some(q) = fixed_digits(v, places) else {
            return write!(f, "{v:.places$}");
        };
        let scale = 10u128.pow(places as u32);
        let sign = if v.is_sign_negative() { "-" } else { "" };
        match places {
            0 => write!(f, "{sign}{q}"),
            _ => write!(f, "{sign}{}.{:0places$}", q / scale, q % scale),
        }
    }
}

/// |v| times 10^places, rounded half to even, or none where it would not
/// fit (or v is not finite).
fn fixed_digits(v: f64, places: usize) -> Option<u128> {
    if !v.is_finite() || places > 8 {
        return None;
    }
    let bits = v.to_bits();
    let (exp, frac) = ((bits >> 52) & 0x7ff, bits & ((1 << 52) - 1));
    // |v| = m 2^e exactly.
    let (m, e) = match exp {
        0 => (frac, -1074),
        _ => (frac | 1 << 52, exp as i32 - 1075),
    };
    let p = u128::from(m) * 10u128.pow(places as u32);
    if e >= 0 {
        return (e <= 40).then(|| p << e);
    }
    let s = (-e) as u32;
    if s >= 100 {
        // p < 2^80 <= half of 2^s: rounds to 0.
        return Some(0);
    }
    let (q, r, half) = (p >> s, p & ((1 << s) - 1), 1u128 << (s - 1));
    Some(q + u128::from(r > half || (r == half && q & 1 == 1)))
}

/// The significant figures of a decimal without exponent.
fn significant_digits(s: &str) -> usize {
    let digits = s.bytes().filter(u8::is_ascii_digit);
    let (mut leading, mut count, mut zeros) = (true, 0, 0);
    for d in digits {
        leading &= d == b'0';
        if !leading {
            count += 1;
            zeros = if d == b'0' { zeros + 1 } else { 0 };
        }
    }
    count - zeros
}

/// A file that could not be written; the message names the file.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {source}", path.display())]
pub struct WriteError {
    pub path: PathBuf,
    #[source]
    pub source: io::Error,
}

/// Writes `bytes` to `path` atomically: readers see the old file or the whole new one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Like [`write_atomic`], streaming: `fill` writes the content (buffered) to a
/// temporary file in the same directory, which gets the mode of the file it
/// replaces, is synced and then renamed over `path`. On any error the
/// temporary file is removed and `path` is untouched. Where no temporary file
/// can be made (a writable file in a folder that is not), the file is written
/// in place instead, which is not atomic.
pub fn write_atomic_with<F>(path: &Path, fill: F) -> Result<(), WriteError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let err = |source| WriteError {
        path: path.to_path_buf(),
        source,
    };
    if path.is_dir() {
        return Err(err(io::Error::new(
            io::ErrorKind::IsADirectory,
            "it is a directory",
        )));
    }
    // Never replace what is not a plain file: a device or pipe such as
    // /dev/stdout is written in place, and a symlink stays a link (its target
    // is replaced atomically when it resolves to a regular file).
    let is_link = fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink());
    let resolved;
    let existing = fs::metadata(path);
    let path = match &existing {
        Ok(m) if !m.is_file() => return write_in_place(path, false, fill).map_err(err),
        Ok(_) if is_link => match fs::canonicalize(path) {
            Ok(real) => {
                resolved = real;
                resolved.as_path()
            }
            Err(_) => return write_in_place(path, true, fill).map_err(err),
        },
        Err(_) if is_link => return write_in_place(path, true, fill).map_err(err),
        _ => path,
    };
    let Some(name) = path.file_name() else {
        return Err(err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "not a file name",
        )));
    };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let (tmp, file) = match create_temp(dir, &name.to_string_lossy()) {
        Ok(t) => t,
        // The folder takes no new file: an existing file is still written.
        Err(_) if existing.is_ok() => return write_in_place(path, true, fill).map_err(err),
        Err(e) => return Err(err(e)),
    };
    let result = (|| {
        if let Ok(m) = &existing {
            file.set_permissions(m.permissions())?;
        }
        let mut w = BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp.0, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp.0);
        return Err(err(e));
    }
    Ok(())
}

/// Writes through an existing path (a device, a pipe, an unresolvable link) without replacing it.
fn write_in_place<F>(path: &Path, create: bool, fill: F) -> io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let f = OpenOptions::new()
        .write(true)
        .create(create)
        .truncate(create)
        .open(path)?;
    let mut w = BufWriter::new(f);
    fill(&mut w)?;
    w.flush()
}

/// Temporary files being written, removed by [`remove_temporaries_and_exit`] when the
/// process is interrupted.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// A temporary file registered for removal on interruption; unregistered when dropped.
#[derive(Debug)]
pub struct TempGuard(PathBuf);

impl Drop for TempGuard {
    fn drop(&mut self) {
        let mut l = live();
        if let Some(i) = l.iter().position(|p| *p == self.0) {
            l.swap_remove(i);
        }
    }
}

/// Registers a temporary file that another writer makes (e.g. `FILE.partial`),
/// so that an interruption removes it; keep the guard while the file is temporary.
pub fn track_temp(path: &Path) -> TempGuard {
    live().push(path.to_path_buf());
    TempGuard(path.to_path_buf())
}

/// Removes every temporary file still being written and ends the process
/// with `code`, the registry still locked so that no new temporary file
/// appears meanwhile. For SIGINT/SIGTERM.
pub fn remove_temporaries_and_exit(code: i32) -> ! {
    let l = live();
    for p in l.iter() {
        let _ = fs::remove_file(p);
    }
    std::process::exit(code)
}

/// A new file `.NAME.PID.N.tmp` next to the target (same file system, so the
/// rename is atomic), registered for removal on interruption.
fn create_temp(dir: &Path, name: &str) -> io::Result<(TempGuard, File)> {
    static SEQ: AtomicU64 = AtomicU64::new(0);
    let pid = std::process::id();
    let mut last = None;
    for _ in 0..100 {
        let n = SEQ.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.{pid}.{n}.tmp"));
        // Created and registered under the lock: an interruption sees every temporary file.
        let mut l = live();
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => {
                l.push(tmp.clone());
                return Ok((TempGuard(tmp), f));
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| io::Error::other("no free temporary file name")))
}

/// A CSV field, quoted only when it has to be (names come from the scenario).
fn csv_field(s: &str) -> std::borrow::Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"")).into()
    } else {
        s.into()
    }
}

/// The trace as CSV: the header is [`Trace::columns`], then one row per step.
pub fn write_trace_csv(trace: &Trace, w: &mut dyn Write) -> io::Result<()> {
    let header: Vec<_> = trace.columns.iter().map(|c| csv_field(c)).collect();
    writeln!(w, "{}", header.join(","))?;
    let mut line = String::new();
    for r in 0..trace.rows() {
        line.clear();
        for (i, v) in trace.row(r).iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            // Writing into a String cannot fail.
            let _ = write!(line, "{v}");
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// [`write_trace_csv`] into a string.
pub fn trace_csv(trace: &Trace) -> String {
    let mut out = Vec::new();
    // Writing into a Vec cannot fail.
    let _ = write_trace_csv(trace, &mut out);
    String::from_utf8_lossy(&out).into_owned()
}

/// The rows of a trace as a JSON array of arrays, without copying them.
struct Rows<'a>(&'a Trace);

impl Serialize for Rows<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let t = self.0;
        let mut seq = s.serialize_seq(Some(t.rows()))?;
        for r in 0..t.rows() {
            seq.serialize_element(t.row(r))?;
        }
        seq.end()
    }
}

/// The `--json` document of a run:
///
/// ```json
/// { "scenario": "paper-nominal",            // the scenario's name
///   "source": "bundled:paper/nominal",      // the file it was read from
///   "semantics": "master jacobi, ...",      // Model::semantics_line
///   "summary": { "collision": ..., ... },   // crate::Summary
///   "columns": ["time", "leader.x", ...],   // Trace::columns_of
///   "rows": [[0.0, 40.0, ...], ...] }       // one array per step
/// ```
/// Non-finite numbers (which a finished run does not contain) would be `null`.
#[derive(Serialize)]
pub struct TraceDocument<'a> {
    pub scenario: &'a str,
    pub source: &'a str,
    pub semantics: String,
    pub summary: &'a Summary,
    pub columns: &'a [String],
    #[serde(serialize_with = "rows")]
    pub rows: &'a Trace,
}

fn rows<S: Serializer>(t: &&Trace, s: S) -> Result<S::Ok, S::Error> {
    Rows(t).serialize(s)
}

impl<'a> TraceDocument<'a> {
    pub fn new(model: &'a Model, trace: &'a Trace, summary: &'a Summary) -> Self {
        TraceDocument {
            scenario: &model.name,
            source: &model.source,
            semantics: model.semantics_line(),
            summary,
            columns: &trace.columns,
            rows: trace,
        }
    }
}

/// Writes [`TraceDocument`] as compact JSON.
pub fn write_trace_json(
    model: &Model,
    trace: &Trace,
    summary: &Summary,
    w: &mut dyn Write,
) -> io::Result<()> {
    serde_json::to_writer(&mut *w, &TraceDocument::new(model, trace, summary))?;
    w.write_all(b"\n")
}

/// The summary printed by `simulate --format json`: the run's identity and its [`Summary`].
#[derive(Serialize)]
pub struct SummaryDocument<'a> {
    pub scenario: &'a str,
    pub source: &'a str,
    pub semantics: String,
    /// "car2 hit car1", or null.
    pub collision_text: Option<String>,
    pub summary: &'a Summary,
}

impl<'a> SummaryDocument<'a> {
    pub fn new(model: &'a Model, summary: &'a Summary) -> Self {
        SummaryDocument {
            scenario: &model.name,
            source: &model.source,
            semantics: model.semantics_line(),
            collision_text: summary.collision.as_ref().map(hit_text),
            summary,
        }
    }
}

/// Vehicle `v` as users name it: 0 is the leader, i is car i.
pub fn vehicle_name(v: usize) -> String {
    Vehicle(v).to_string()
}

/// A vehicle's name as [`vehicle_name`] writes it, without a `String`
/// (tables of many rows write it in place).
#[derive(Clone, Copy, Debug)]
pub struct Vehicle(pub usize);

impl std::fmt::Display for Vehicle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            0 => f.write_str("leader"),
            v => write!(f, "car{v}"),
        }
    }
}

impl Vehicle {
    /// Appends the name to `o`, without the formatting machinery.
    pub fn push_to(self, o: &mut String) {
        match self.0 {
            0 => o.push_str("leader"),
            v => {
                o.push_str("car");
                o.push_str(itoa::Buffer::new().format(v));
            }
        }
    }
}

/// "car2 hit car1": the rear vehicle ran into the front one.
pub fn hit_text(c: &Collision) -> String {
    format!("{} hit {}", vehicle_name(c.rear), vehicle_name(c.front))
}

/// "car1-car2": a pair of consecutive vehicles, front first.
pub fn pair_text(front: usize, rear: usize) -> String {
    format!("{}-{}", vehicle_name(front), vehicle_name(rear))
}

/// A time without binary representation noise (8.399999999999999 -> 8.4).
pub fn clean_time(t: f64) -> f64 {
    let r = (t * 1e9).round() / 1e9;
    if r.is_finite() {
        r + 0.0
    } else {
        t
    }
}

/// "8.4 s after the attack started", or "10 s before the attack started" for a
/// negative time after the attack (never a negative time).
pub fn since_attack(after: f64) -> String {
    if after >= 0.0 {
        format!("{} s after the attack started", clean_time(after))
    } else {
        format!("{} s before the attack started", clean_time(-after))
    }
}

/// The human-readable summary of a run (`simulate` without `--format json`).
pub fn summary_text(model: &Model, s: &Summary) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "scenario   {} ({})", model.name, model.source);
    let _ = writeln!(o, "semantics  {}", model.semantics_line());
    let ran = clean_time(model.time(s.last_step));
    if s.stopped_at_collision {
        let _ = writeln!(
            o,
            "run        stopped at the collision, t = {ran} s (step {} of {})",
            s.last_step, model.steps
        );
    } else {
        let _ = writeln!(o, "run        0 to {ran} s, {} steps", s.last_step);
    }
    if let Some(d) = &s.diverged {
        let _ = writeln!(
            o,
            "diverged   at t = {} s ({} = {}): the model left the range of f64 there, so the run ends at that step",
            clean_time(d.time),
            d.signal,
            d.value
        );
    }
    match &s.collision {
        Some(c) => {
            let after = c
                .after_attack
                .map(|a| format!(", {}", since_attack(a)))
                .unwrap_or_default();
            let _ = writeln!(
                o,
                "collision  YES at t = {} s (step {}){after}: {} (gap {:.4} m)",
                clean_time(c.time),
                c.step,
                hit_text(c),
                c.gap
            );
        }
        None => {
            let _ = writeln!(o, "collision  no");
        }
    }
    let _ = writeln!(o, "minimum gap (bumper to bumper)");
    for g in &s.min_gaps {
        let _ = writeln!(
            o,
            "  {:<14} {:>12.4} m at t = {} s",
            pair_text(g.front, g.rear),
            g.gap,
            clean_time(g.time)
        );
    }
    let target = if model.time_gap.iter().any(|&t| t != 0.0) {
        "len + d + T_h v"
    } else {
        "len + d"
    };
    let _ = writeln!(
        o,
        "final spacing error (x_prec - x - ({target})), t = {ran} s"
    );
    for (i, e) in s.final_spacing.iter().enumerate() {
        let _ = writeln!(o, "  {:<14} {:>12.4} m", vehicle_name(i + 1), e);
    }
    let broken = match s.broken {
        None => "unknown (the run stopped before the final window)".to_string(),
        Some(false) => format!(
            "no (every spacing error is within ±{} m somewhere in the final {} s)",
            model.broken.tolerance, model.broken.window
        ),
        Some(true) => {
            let cars: Vec<String> = s.broken_cars.iter().map(|&c| vehicle_name(c)).collect();
            format!(
                "YES: {} (spacing error outside ±{} m over the final {} s)",
                cars.join(", "),
                model.broken.tolerance,
                model.broken.window
            )
        }
    };
    let _ = writeln!(o, "broken     {broken}");
    let authors = match &s.authors_accident {
        Some(c) => format!(
            "accident at t = {} s: {} (x_prec - x = {:.4} m)",
            clean_time(c.time),
            hit_text(c),
            c.gap
        ),
        None => "no accident".into(),
    };
    let _ = writeln!(o, "authors' accident metric (x_prec - x <= 0): {authors}");
    if !s.alarms.is_empty() {
        let _ = writeln!(o, "detectors (first alarm)");
    }
    for (a, d) in s.alarms.iter().zip(&model.detectors) {
        let when = match a.time {
            Some(t) => format!(
                "ALARM at t = {} s (step {})",
                clean_time(t),
                a.step.unwrap_or(0)
            ),
            None => "silent".into(),
        };
        let what = format!("{} on car{}", d.check.kind_name(), d.car + 1);
        let _ = writeln!(o, "  {:<14} {:<22} {when}", a.detector, what);
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Marsaglia's xorshift64 from `seed`: bit patterns of every exponent.
    fn xorshift(mut x: u64) -> impl Iterator<Item = u64> {
        std::iter::repeat_with(move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        })
    }

    #[test]
    fn fixed_is_display() {
        let mut odd = vec![
            0.0, -0.0, 0.5, 1.5, 2.5, -2.5, 0.03125, 0.09375, -0.03125, 1e-5,
        ];
        odd.extend([
            5e-5,
            -5e-5,
            4.99999e-5,
            123456.78905,
            9.5e15,
            1e20,
            1.2e12,
            2f64.powi(93),
        ]);
        odd.extend([
            f64::MIN_POSITIVE,
            f64::MAX,
            5e-324,
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
        ]);
        // Ties at every place: k / 2^j.
        odd.extend((1..2_000).map(|k| k as f64 / 1024.0 - 1.0));
        odd.extend((0..4_000).map(|k| (k as f64 * 0.1 - 200.0) * 1.000_000_1));
        for x in xorshift(0x2545_F491_4F6C_DD1D).take(30_000) {
            // Bit patterns, and values of a table's magnitudes.
            odd.extend([
                f64::from_bits(x),
                (x % 100_000_000) as f64 * 1e-4 - 5e3,
                (x >> 11) as f64 * 2f64.powi(-40),
            ]);
        }
        for v in odd {
            for p in 0..=9 {
                assert_eq!(Fixed(v, p).to_string(), format!("{v:.p$}"), "{v:e} {p}");
            }
        }
        assert_eq!(format!("{:>8}", Fixed(1.25, 1)), "     1.2");
    }

    #[test]
    fn shortest_is_display() {
        let mut odd = vec![
            0.0, -0.0, 5.0, -5.0, 0.1, 0.3, 1e-5, 1e-7, 1e15, 1e16, 1e21, 123456.75,
        ];
        odd.extend([f64::MIN_POSITIVE, f64::MAX, f64::MIN, 5e-324, f64::EPSILON]);
        odd.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
        // A sweep's axis values, times and gaps.
        odd.extend((0..20_000).map(|i| i as f64 * 0.005));
        odd.extend((0..2_000).map(|k| k as f64 * 0.1));
        odd.extend((0..2_000).map(|k| (k as f64 * 0.1 - 10.0) * 1.000_000_1));
        // Every exponent: a xorshift's bit patterns.
        odd.extend(
            xorshift(0x9E37_79B9_7F4A_7C15)
                .take(400_000)
                .map(f64::from_bits),
        );
        for v in odd {
            let mut pushed = String::new();
            Shortest(v).push_to(&mut pushed);
            assert_eq!(Shortest(v).to_string(), v.to_string(), "{:#x}", v.to_bits());
            assert_eq!(pushed, v.to_string(), "{:#x}", v.to_bits());
        }
        for v in [0, 1, 12, 1000] {
            let mut pushed = String::new();
            Vehicle(v).push_to(&mut pushed);
            assert_eq!(pushed, Vehicle(v).to_string());
        }
        assert_eq!(significant_digits("-0.00120"), 2);
        assert_eq!(significant_digits("1200.0"), 2);
        assert_eq!(significant_digits("0.0"), 0);
        assert_eq!(
            format!("{:>6}|{:.2}", Shortest(1.5), Shortest(1.0 / 3.0)),
            "   1.5|0.33"
        );
    }

    fn trace() -> Trace {
        Trace {
            columns: vec!["time".into(), "a,b".into(), "c".into()],
            values: vec![0.0, 0.1 + 0.2, -1e-300, 0.1, f64::MAX, 1.0 / 3.0],
        }
    }

    #[test]
    fn csv_round_trips_bit_exactly() {
        let t = trace();
        let csv = trace_csv(&t);
        let mut lines = csv.lines();
        assert_eq!(lines.next(), Some("time,\"a,b\",c"));
        let row0 = lines.next().unwrap();
        assert!(row0.starts_with("0,0.30000000000000004,-0.000"), "{row0}");
        assert_eq!(lines.next().map(|l| l.split(',').count()), Some(3));
        let back: Vec<f64> = csv
            .lines()
            .skip(1)
            .flat_map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()))
            .collect();
        assert_eq!(back.len(), t.values.len());
        for (a, b) in back.iter().zip(&t.values) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    #[test]
    fn json_rows_round_trip() {
        let t = trace();
        let v = serde_json::to_value(Rows(&t)).unwrap();
        let rows = v.as_array().unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[1][2].as_f64().unwrap(), 1.0 / 3.0);
        assert_eq!(rows[0][1].as_f64().unwrap(), 0.1 + 0.2);
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = std::env::temp_dir().join(format!("platoon-export-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("out.csv");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "two");
        // A failing writer leaves the old content and no temporary file.
        let e = write_atomic_with(&p, |w| {
            w.write_all(b"partial")?;
            Err(io::Error::other("boom"))
        })
        .unwrap_err();
        assert!(e.to_string().contains("out.csv"), "{e}");
        assert_eq!(fs::read_to_string(&p).unwrap(), "two");
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("out.csv")]);
        // A missing directory is an error naming the file.
        let e = write_atomic(&dir.join("no/such/dir/x.csv"), b"x").unwrap_err();
        assert!(e.to_string().contains("no/such/dir/x.csv"), "{e}");
        let e = write_atomic(&dir, b"x").unwrap_err();
        assert!(e.to_string().contains("directory"), "{e}");
        // Devices are written in place, not replaced.
        #[cfg(unix)]
        {
            write_atomic(Path::new("/dev/null"), b"x").unwrap();
            assert!(!fs::metadata("/dev/null").unwrap().is_file());
            // A symlink stays a link; its target gets the content.
            let link = dir.join("link.csv");
            std::os::unix::fs::symlink(&p, &link).unwrap();
            write_atomic(&link, b"three").unwrap();
            assert!(fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink());
            assert_eq!(fs::read_to_string(&p).unwrap(), "three");
            // A link to a device (like /dev/stdout) is written through, never replaced.
            let dev = dir.join("dev-link");
            std::os::unix::fs::symlink("/dev/null", &dev).unwrap();
            write_atomic(&dev, b"x").unwrap();
            assert!(fs::symlink_metadata(&dev).unwrap().file_type().is_symlink());
            fs::remove_file(&dev).unwrap();
        }
        fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn atomic_write_keeps_the_mode_and_registers_its_temporary() {
        use std::os::unix::fs::PermissionsExt;
        let dir = std::env::temp_dir().join(format!("platoon-mode-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("secret.csv");
        fs::write(&p, "old").unwrap();
        fs::set_permissions(&p, fs::Permissions::from_mode(0o600)).unwrap();
        write_atomic_with(&p, |w| {
            // While it is written, the temporary file is registered for interruptions.
            let n = live().iter().filter(|t| t.starts_with(&dir)).count();
            assert_eq!(n, 1);
            w.write_all(b"new")
        })
        .unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "new");
        let mode = fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        assert!(live().iter().all(|t| !t.starts_with(&dir)));
        {
            let _g = track_temp(&dir.join("x.partial"));
            assert!(live().contains(&dir.join("x.partial")));
        }
        assert!(!live().contains(&dir.join("x.partial")));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn names_and_times() {
        let c = Collision {
            step: 182,
            time: 18.2,
            front: 1,
            rear: 2,
            gap: -0.1,
            after_attack: Some(8.399999999999999),
        };
        assert_eq!(hit_text(&c), "car2 hit car1");
        assert_eq!(pair_text(0, 1), "leader-car1");
        assert_eq!(clean_time(8.399999999999999), 8.4);
        assert_eq!(clean_time(-1e-12).to_bits(), 0.0f64.to_bits());
    }
}
