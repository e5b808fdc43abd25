//! `verify --format json`: the document is `platoon_report::verify`'s; the
//! binary adds the `platoon simulate` command that replays a counterexample.

use super::*;

pub(crate) use platoon_report::verify::BoxDoc;
pub(super) use platoon_report::verify::{Budget, Document, EachStepDoc, FileDoc, ResultDoc};

pub(super) fn result_doc(a: &VerifyArgs, model: &Model, v: &Verified) -> ResultDoc {
    let r = &v.report;
    let counterexample =
        (r.counterexample.as_ref()).map(|c| cex_doc(model, &v.property, c, &a.scenario));
    ResultDoc::new(model, &v.property, r, counterexample)
}
