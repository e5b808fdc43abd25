//! The `[radar]` table: the bounds of the radar's noise on the gap (m) and
//! on the predecessor's speed (m/s), the same for every car, and the seed of
//! the pseudo-random noise a simulation plays. Both bounds default to 0, the
//! exact radar.

use super::ctx::{Ctx, Num};
use super::raw::RawRadar;
use super::S;
use crate::error::ScenarioError;
use crate::model::RadarNoise;

pub(super) fn compile_radar(
    c: &Ctx,
    raw: &Option<S<RawRadar>>,
) -> Result<RadarNoise, ScenarioError> {
    let Some(r) = raw.as_ref().map(|r| r.get_ref()) else {
        return Ok(RadarNoise::default());
    };
    let bound = |v: &Option<S<f64>>, field: &str| -> Result<f64, ScenarioError> {
        let Some(v) = v else { return Ok(0.0) };
        let x = c.finite(v, field)?;
        if x < 0.0 {
            return Err(c.err(
                v.span(),
                field,
                format!(
                    "a noise bound is a magnitude: expected a number >= 0, found {}",
                    Num(x)
                ),
                Some(format!(
                    "write {field} = {} (the noise lies in [-bound, bound])",
                    Num(-x)
                )),
            ));
        }
        Ok(x)
    };
    let seed = match &r.seed {
        None => 0,
        Some(s) => u64::try_from(*s.get_ref()).map_err(|_| {
            c.err(
                s.span(),
                "radar.seed",
                format!("expected a whole number >= 0, found {}", s.get_ref()),
                None,
            )
        })?,
    };
    Ok(RadarNoise {
        gap: bound(&r.gap_noise, "radar.gap_noise")?,
        speed: bound(&r.speed_noise, "radar.speed_noise")?,
        seed,
        played: Vec::new(),
    })
}
