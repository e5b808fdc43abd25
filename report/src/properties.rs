//! Properties as every front end resolves them: a built-in, a `[[property]]`
//! of the scenario or a formula, refused when its window reaches past the
//! horizon (the analysis would cut it silently).

use crate::error::ReportError;
use platoon_model::property::{self, Property};
use platoon_model::Model;

/// One property resolved against the model, its windows within the horizon.
pub fn resolve(text: &str, model: &Model) -> Result<Property, ReportError> {
    let p = property::resolve(text, model).map_err(ReportError::Property)?;
    refuse_cut_windows(&p)?;
    Ok(p)
}

/// Every property named, resolved as [`resolve`] does.
pub fn resolve_all(names: &[String], model: &Model) -> Result<Vec<Property>, ReportError> {
    names.iter().map(|n| resolve(n, model)).collect()
}

/// The names of the scenario's own `[[property]]` entries.
pub fn scenario_names(model: &Model) -> Vec<String> {
    model.properties.iter().map(|p| p.name.clone()).collect()
}

/// Refuses a property whose window reaches past the horizon.
pub fn refuse_cut_windows(p: &Property) -> Result<(), ReportError> {
    match p.cut_windows().first() {
        None => Ok(()),
        Some(e) => Err(ReportError::CutWindow(e.clone())),
    }
}
