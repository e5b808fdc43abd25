//! Where the results go, row by row: Maestro's CSV ([`CsvSink`]) or memory
//! ([`Table`]).

use super::fmu::VarKind;
use crate::Error;
use std::io::Write;

/// A column of the results.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    pub name: String,
    pub kind: VarKind,
}

/// Receives the results row by row (as Maestro writes its CSV).
pub trait Sink {
    fn header(&mut self, columns: &[Column]) -> Result<(), Error>;
    fn row(&mut self, t: f64, step: f64, values: &[f64]) -> Result<(), Error>;
}

/// Writes Maestro's CSV: `time,step-size,{FMU}.instance.port,...`.
pub struct CsvSink<W: Write> {
    out: W,
    kinds: Vec<VarKind>,
    line: String,
}

impl<W: Write> CsvSink<W> {
    pub fn new(out: W) -> Self {
        CsvSink {
            out,
            kinds: vec![],
            line: String::new(),
        }
    }
    pub fn into_inner(self) -> W {
        self.out
    }
    pub fn flush(&mut self) -> Result<(), Error> {
        self.out
            .flush()
            .map_err(|e| Error::new(format!("cannot write the CSV: {e}"), None))
    }
}

/// A double as Maestro (Java) prints it: shortest round-trip, always with a point.
pub fn fmt_real(x: f64) -> String {
    format!("{x:?}")
}

impl<W: Write> Sink for CsvSink<W> {
    fn header(&mut self, columns: &[Column]) -> Result<(), Error> {
        self.kinds = columns.iter().map(|c| c.kind).collect();
        let names: Vec<&str> = columns.iter().map(|c| c.name.as_str()).collect();
        writeln!(self.out, "time,step-size,{}", names.join(","))
            .map_err(|e| Error::new(format!("cannot write the CSV: {e}"), None))
    }
    fn row(&mut self, t: f64, step: f64, values: &[f64]) -> Result<(), Error> {
        use std::fmt::Write as _;
        self.line.clear();
        let _ = write!(self.line, "{},{}", fmt_real(t), fmt_real(step));
        for (v, k) in values.iter().zip(&self.kinds) {
            let _ = match k {
                VarKind::Boolean => write!(self.line, ",{}", *v != 0.0),
                VarKind::Integer | VarKind::Enumeration => write!(self.line, ",{}", *v as i64),
                _ => write!(self.line, ",{}", fmt_real(*v)),
            };
        }
        self.line.push('\n');
        self.out
            .write_all(self.line.as_bytes())
            .map_err(|e| Error::new(format!("cannot write the CSV: {e}"), None))
    }
}

/// Collects the results in memory.
#[derive(Default)]
pub struct Table {
    pub columns: Vec<Column>,
    /// Per row: time, step size, values.
    pub rows: Vec<(f64, f64, Vec<f64>)>,
}

impl Sink for Table {
    fn header(&mut self, columns: &[Column]) -> Result<(), Error> {
        self.columns = columns.to_vec();
        Ok(())
    }
    fn row(&mut self, t: f64, step: f64, values: &[f64]) -> Result<(), Error> {
        self.rows.push((t, step, values.to_vec()));
        Ok(())
    }
}
