//! `reachgrasp findings` (`make findings`): the thesis's findings
//! (`experiments/thesis/findings.toml`) judged on our results. Each check computes one
//! number ([`compute`]: a mean, a share, a ratio, an odds ratio, an all-rows test, a model
//! term's significance, a fitted coefficient or marginal-mean ratio, a grasp model's count)
//! and compares it with a *band* ([`judge`]; the file and its fields in [`spec`]): the
//! values that say what the thesis says. A band comes from the thesis's own standard errors
//! or confidence intervals where it prints them, and is labelled ours (`band_source =
//! "ours: …"`) where it does not; every judged check names its source. The reports print
//! them through [`render`].
//!
//! A check is judged by its point estimate against the band. Its 95 % interval (a seeded
//! bootstrap over trials, or the fitted model's) is shown beside it and never widens the
//! band. Checks that read wall-clock columns (planning, smoothing and total time, or a model
//! of one) are *timing* checks: their numbers move from run to run of the same commit and
//! seed, so a point estimate near a band's edge would give verdicts that flip. A timing
//! check's verdict comes from the share of its sampling distribution that lies in the band:
//! the bootstrap resamples of a row statistic, or the normal distribution of a model's
//! estimate (its estimate ± SE on the model's scale, computed exactly). At least
//! [`SHARE_RULE`]`.1` (80 %) is reproduced, at most `.0` (20 %) is not reproduced (partly when
//! at least 80 % lie in the band or the `partly` range), and in between the check is
//! **undecided**, its share printed. No check is reproduced with its point estimate outside
//! its band, and none is not reproduced with it inside. A finding reproduced or partly
//! whichever way its undecided checks go has that verdict; otherwise it is undecided too.
//!
//! A timing model term is judged by its p-value against [`TIMING_P_BAND`], since such
//! p-values move across 0.05 between runs of the same commit (measured in four runs: the
//! smoother term of Table 15 at 0.002–0.026, home-env's object term at 0.003–0.025, Table
//! 14's smoother term at 0.14–0.97): a claim of significance is reproduced at p < 0.0005,
//! partly up to 0.5, not reproduced above; a claim of no significance is reproduced at p ≥
//! 0.05, partly down to 0.0005, not reproduced below. (The sweep runs trials in an
//! interleaved order, `runner::execution_order`, so a machine that is busier for a while
//! slows every algorithm alike; in design order the same p-values ranged over 0.004–0.97.)

mod compute;
mod judge;
mod render;
mod spec;
#[cfg(test)]
mod tests;

use std::path::Path;

use crate::base::{Layout, Result};

pub use crate::analysis::bootstrap::{bootstrap_interval, bootstrap_share, BOOTSTRAP_RESAMPLES};
pub use judge::{combine, judge, judge_shares, judge_timing_term, judge_value, rule_text};
pub use render::{counts, render, whys, VERDICT_NOTE};
pub use spec::{read_findings, Check, Finding, FindingsFile, Judged, JudgedFinding, Kind, Shares, Verdict, SHARE_RULE, TIMING_P_BAND};

/// `reachgrasp findings`: judges the findings file at `file` (default:
/// `experiments/thesis/findings.toml` of the tree) on the results under `layout`, writes the
/// Markdown to `out` (default: `results/report/findings.md`) atomically and returns it.
pub fn write_judged(layout: &Layout, file: Option<&Path>, out: Option<&Path>) -> Result<String> {
    let file = file.map_or_else(|| layout.experiments().join("thesis/findings.toml"), Path::to_path_buf);
    let text = render(&judge(layout, &read_findings(&file)?));
    let out = out.map_or_else(|| layout.results().join("report/findings.md"), Path::to_path_buf);
    crate::base::write_bytes_atomically(&out, text.as_bytes())?;
    Ok(text)
}
