//! The shared compile context: located errors ([`Ctx`]), checked numbers,
//! the step grid, and numbers as messages and TOML write them.

use super::diagnostics::suggestion;
use super::raw::RawParam;
use super::S;
use crate::error::{ScenarioError, SourceMap};
use crate::model::Param;
use crate::property::fmt_num;
use serde::de;
use std::ops::Range;

/// A float as TOML writes it (`nan`, `inf`, `-inf`; Rust prints `NaN`).
pub(crate) fn format_float(x: f64) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.into();
    }
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') {
        s
    } else {
        format!("{s}.0")
    }
}

/// A number in a message: `1e300`, not three hundred digits ([`fmt_num`]).
pub(crate) struct Num(pub(crate) f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&fmt_num(self.0))
    }
}

/// Locations of the pieces being compiled, for error messages.
pub(crate) struct Ctx<'a> {
    pub(crate) map: &'a SourceMap,
}

impl Ctx<'_> {
    pub(crate) fn err(
        &self,
        span: Range<usize>,
        field: &str,
        msg: impl Into<String>,
        help: impl Into<Option<String>>,
    ) -> ScenarioError {
        self.map
            .error(Some(span), Some(field.to_string()), msg, help)
    }

    pub(crate) fn finite(&self, v: &S<f64>, field: &str) -> Result<f64, ScenarioError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                field,
                format!("expected a finite number, found {}", Num(x)),
                None,
            ))
        }
    }

    pub(crate) fn positive(&self, v: &S<f64>, field: &str) -> Result<f64, ScenarioError> {
        let x = self.finite(v, field)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                field,
                format!("expected a number > 0, found {}", Num(x)),
                None,
            ))
        }
    }

    /// One of an enum's kebab-case names, or `default` when not given.
    pub(crate) fn choice<T: serde::de::DeserializeOwned>(
        &self,
        v: &Option<S<String>>,
        field: &str,
        default: T,
    ) -> Result<T, ScenarioError> {
        use serde::de::IntoDeserializer;
        let Some(v) = v else { return Ok(default) };
        let d: de::value::StrDeserializer<'_, de::value::Error> =
            v.get_ref().as_str().into_deserializer();
        T::deserialize(d).map_err(|e| {
            let msg = e.to_string();
            let help = suggestion(&msg);
            self.err(v.span(), field, msg, help)
        })
    }

    pub(super) fn param(&self, v: &S<RawParam>, field: &str) -> Result<Param, ScenarioError> {
        self.checked_param(v.get_ref().0, v.span(), field)
    }

    /// `p` if [`check_param`] admits it, else its error at `span`.
    pub(crate) fn checked_param(
        &self,
        p: Param,
        span: Range<usize>,
        field: &str,
    ) -> Result<Param, ScenarioError> {
        check_param(p).map_err(|e| self.err(span, field, e.to_string(), None))
    }
}

/// Why a number or an interval of a scenario is refused.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub(crate) enum ParamError {
    #[error("expected a finite number, found {}", Num(*.0))]
    NotFinite(f64),
    #[error("expected finite bounds, found [{}, {}]", Num(*.0), Num(*.1))]
    BoundsNotFinite(f64, f64),
    #[error("an interval needs lo <= hi, found [{}, {}]", Num(*.0), Num(*.1))]
    Reversed(f64, f64),
}

/// A point must be finite; an interval's bounds finite and ordered.
pub(crate) fn check_param(p: Param) -> Result<Param, ParamError> {
    match p {
        Param::Point(x) if !x.is_finite() => Err(ParamError::NotFinite(x)),
        Param::Range(lo, hi) if !lo.is_finite() || !hi.is_finite() => {
            Err(ParamError::BoundsNotFinite(lo, hi))
        }
        Param::Range(lo, hi) if lo > hi => Err(ParamError::Reversed(lo, hi)),
        p => Ok(p),
    }
}

pub(crate) fn opt_f64(
    c: &Ctx,
    v: &Option<S<f64>>,
    field: &str,
    default: f64,
) -> Result<f64, ScenarioError> {
    v.as_ref().map_or(Ok(default), |v| c.finite(v, field))
}

pub(crate) fn on_grid(
    c: &Ctx,
    v: f64,
    h: f64,
    span: Range<usize>,
    field: &str,
) -> Result<u64, ScenarioError> {
    let n = v / h;
    if v < 0.0 {
        return Err(c.err(
            span,
            field,
            format!("expected a time >= 0, found {}", Num(v)),
            None,
        ));
    }
    if (n - n.round()).abs() > 1e-9 * n.abs().max(1.0) {
        return Err(c.err(
            span,
            field,
            format!("{} s is not on the step grid of h = {} s", Num(v), Num(h)),
            Some(format!(
                "use a multiple of h, e.g. {} or {}",
                grid_time(n.floor(), h),
                grid_time(n.ceil(), h)
            )),
        ));
    }
    Ok(n.round() as u64)
}

/// Step `k`'s time k h as the shortest decimal that is still on the grid
/// (10.6, not 10.600000000000001), for hints a user can paste back.
pub(crate) fn grid_time(k: f64, h: f64) -> String {
    let t = k * h;
    for digits in 0..=17 {
        let s = format!("{t:.digits$}");
        let back: f64 = s.parse().unwrap_or(f64::NAN);
        if ((back / h) - k).abs() <= 1e-9 * k.abs().max(1.0) {
            return s;
        }
    }
    Num(t).to_string()
}

/// Where whole-scenario errors with nothing more precise to blame point: the file's start.
pub(crate) const WHOLE: Range<usize> = 0..0;
