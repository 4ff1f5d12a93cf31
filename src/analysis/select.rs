//! Backward elimination of a model's fixed-effect terms, keeping marginality: fit, drop the
//! term with the largest Wald p-value above α among the terms no other term contains (an
//! interaction before its main effects), refit, and stop when every such term is
//! significant. This is how the thesis reduced the models of Tables 1 and 17–19 ("non-
//! significant ... removed", §4.3). The fitting is the caller's (a GLM, a GLMM, Firth's), so
//! the same procedure serves every family; `tests/it/stats_vs_r.rs` checks it step by step
//! against a reference elimination (fixture from statsmodels, script beside it).

use super::fit::FitReport;
use super::formula::Formula;

/// A term dropped after a fit, with the Wald p-value that dropped it.
#[derive(Debug, Clone, PartialEq)]
pub struct Dropped {
    /// The term's variables (`["algorithm", "object"]` for `algorithm:object`).
    pub term: Vec<String>,
    /// Its Wald test's p-value in the fit.
    pub p_value: f64,
}

/// One fit of an elimination.
#[derive(Debug, Clone)]
pub struct Step {
    /// The formula fitted.
    pub formula: Formula,
    /// The fit.
    pub report: FitReport,
    /// The term dropped after it; `None` for the last fit (the final model).
    pub dropped: Option<Dropped>,
}

/// An elimination's fits, in order, and the error that ended it early, if one did (the
/// failed fit's formula is the last step's without its dropped term).
#[derive(Debug)]
pub struct Elimination<E> {
    /// The fits that succeeded.
    pub steps: Vec<Step>,
    /// The failed fit's error (`None`: the last step is the final model).
    pub error: Option<E>,
}

/// The Wald p-value of each term of `formula` that no other term contains: the candidates
/// for dropping, in formula order. A term without a test in `report` is not a candidate.
pub fn droppable(report: &FitReport, formula: &Formula) -> Vec<Dropped> {
    formula
        .terms
        .iter()
        .filter(|t| !formula.terms.iter().any(|o| o.len() > t.len() && t.iter().all(|v| o.contains(v))))
        .filter_map(|t| report.term_tests.iter().find(|x| x.term == t.join(":")).map(|x| Dropped { term: t.clone(), p_value: x.p_value }))
        .collect()
}

/// The term to drop after `report`: the candidate with the largest p-value above `alpha`
/// (the last in formula order of equal ones), or none.
pub fn next_drop(report: &FitReport, formula: &Formula, alpha: f64) -> Option<Dropped> {
    droppable(report, formula).into_iter().filter(|d| d.p_value > alpha).max_by(|a, b| a.p_value.total_cmp(&b.p_value))
}

/// Fits `formula` with `fit`, then, with `alpha` given, drops terms one at a time as the
/// module says and refits until none is dropped. Without `alpha` it is the one fit.
pub fn backward_eliminate<E>(formula: Formula, alpha: Option<f64>, mut fit: impl FnMut(&Formula) -> Result<FitReport, E>) -> Elimination<E> {
    let mut steps = Vec::new();
    let mut formula = formula;
    loop {
        let report = match fit(&formula) {
            Ok(r) => r,
            Err(e) => return Elimination { steps, error: Some(e) },
        };
        let dropped = alpha.and_then(|a| next_drop(&report, &formula, a));
        let next = dropped.as_ref().map(|d| formula.without(&d.term));
        steps.push(Step { formula, report, dropped });
        match next {
            Some(f) => formula = f,
            None => return Elimination { steps, error: None },
        }
    }
}
