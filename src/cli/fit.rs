//! `reachgrasp fit`: one model (GLM, GLMM, or OLS with a Type III ANOVA) on any Parquet or
//! CSV table ([`crate::analysis::fit`]), printed as text or JSON.

use std::path::PathBuf;

use crate::analysis::{fit, Coding, Contrasts, Family, Link};
use clap::Args;

use super::Globals;

/// The flags of `reachgrasp fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// The table (Parquet, or CSV by extension).
    #[arg(long)]
    data: PathBuf,
    /// Formula in R notation, e.g. "planning_time_s ~ algorithm * level"; a random
    /// intercept makes it a mixed model (GLMM, as lme4's glmer), e.g.
    /// "grasp_success ~ algorithm + (1 | environment_id)".
    #[arg(long)]
    formula: String,
    /// Response family: gaussian, gamma or binomial.
    #[arg(long)]
    family: Family,
    /// Link: identity, log or logit (default: identity for gaussian, log for gamma, logit
    /// for binomial).
    #[arg(long)]
    link: Option<Link>,
    /// Treat these numeric columns as factors (repeatable or comma-separated).
    #[arg(long, value_delimiter = ',')]
    factor: Vec<String>,
    /// Reference level of a factor, as `column=level` (repeatable).
    #[arg(long)]
    reference: Vec<String>,
    /// Row filter `column op value` (==, !=, <, <=, >, >=; repeatable).
    #[arg(long)]
    filter: Vec<String>,
    /// Coefficient contrasts: treatment or sum.
    #[arg(long, default_value = "treatment")]
    contrasts: Contrasts,
    /// Gauss–Hermite points for a mixed model (1 = Laplace, as lme4's nAGQ).
    #[arg(long, default_value_t = 1)]
    agq: usize,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

impl FitArgs {
    /// Fits the model and prints its report.
    pub fn exec(self, _: &Globals) -> crate::Result<()> {
        let coding = Coding { factors: self.factor.into_iter().collect(), ..Default::default() };
        let req = fit::ModelRequest {
            formula: self.formula,
            family: self.family,
            link: self.link,
            filters: self.filter,
            coding,
            contrasts: self.contrasts,
            n_agq: self.agq,
        }
        .with_references(&self.reference)?;
        let report = fit::fit_glm(&self.data, &req)?;
        if self.json {
            println!("{}", serde_json::to_string_pretty(&report)?);
        } else {
            print!("{}", fit::render(&report));
        }
        Ok(())
    }
}
