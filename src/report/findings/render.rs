//! The findings as the reports print them: a value with its interval and share, the
//! Markdown tables, the summary line.

use super::compute::Computed;
use super::spec::{JudgedFinding, Shares, Verdict, SHARE_RULE};

/// How a judged value reads: `p = 0.003: significant`, `7.30 [5.12, 9.81]`, `0.855`, with a
/// timing check's share in its band (`; 62 % in band`), a trend's ratios.
pub(super) fn shown(v: &Computed, shares: Option<Shares>) -> String {
    let mut s = match (v.p_value, v.interval, &v.trend) {
        (Some(p), ..) => format!("p = {}: {}", fmt_p(p), if p < 0.05 { "significant" } else { "not significant" }),
        (None, _, Some(t)) => format!(
            "{} ({} {}: {})",
            if v.value >= 1.0 { "increasing" } else { "not increasing" },
            t.by,
            t.levels.join(", "),
            t.ratios.iter().map(|r| fmt_value(*r)).collect::<Vec<_>>().join(", ")
        ),
        (None, Some((lo, hi)), None) if lo.is_finite() && hi.is_finite() => format!("{} [{}, {}]", fmt_value(v.value), fmt_value(lo), fmt_value(hi)),
        _ => fmt_value(v.value),
    };
    if let Some(stage) = &v.from_stage {
        s += &format!(" (the `{stage}` fit: the final model dropped the term)");
    }
    if let Some(sh) = shares {
        s += &format!("; {} in band", pct(sh.band));
        if let (Some(p), true) = (sh.partly, sh.band <= SHARE_RULE.0) {
            s += &format!(", {} in band or partly range", pct(p));
        }
    }
    s
}

fn pct(x: f64) -> String {
    format!("{:.0} %", 100.0 * x)
}

fn fmt_p(p: f64) -> String {
    if p < 0.001 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

/// The explanation of every finding judged other than reproduced that has one: (id, why).
pub fn whys(judged: &[JudgedFinding]) -> Vec<(String, String)> {
    judged
        .iter()
        .filter(|j| !matches!(j.verdict, Verdict::Reproduced))
        .filter_map(|j| j.finding.why.as_ref().map(|w| (j.finding.id.clone(), w.clone())))
        .collect()
}

/// The count of findings by verdict, as the summary lines print it: `7 reproduced, 2
/// calibrated, 6 partly, 1 undecided, 1 not reproduced, 0 not run`.
pub fn counts(judged: &[JudgedFinding]) -> String {
    let count = |v: Verdict| judged.iter().filter(|j| j.verdict == v).count();
    [Verdict::Reproduced, Verdict::Calibrated, Verdict::Partly, Verdict::Undecided, Verdict::NotReproduced, Verdict::NotRun]
        .iter()
        .map(|v| format!("{} {}", count(*v), v.name()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The findings as Markdown: a summary table, then every check (cells escaped by the one
/// table renderer, so `IKBiRRT|Bounded` stays one cell) with where its band comes from.
pub fn render(judged: &[JudgedFinding]) -> String {
    use crate::analysis::tables::Table;
    let table = |header: &[&str], rows: Vec<Vec<String>>| {
        Table { name: String::new(), title: String::new(), header: header.iter().map(|h| h.to_string()).collect(), rows, notes: Vec::new() }.markdown_table()
    };
    let summary: Vec<Vec<String>> = judged
        .iter()
        .map(|j| {
            let passed = j.checks.iter().filter(|c| c.verdict == Verdict::Reproduced).count();
            vec![
                j.display_id(),
                format!("{} ({})", j.finding.claim, j.finding.source),
                format!("**{}**", j.verdict.name()),
                format!("{passed}/{}", j.checks.iter().filter(|c| !matches!(c.verdict, Verdict::Context | Verdict::Calibrated)).count()),
            ]
        })
        .collect();
    let mut s = table(&["finding", "claim (thesis)", "verdict", "checks passed"], summary);
    s += &format!("\n{} findings: {}.\n", judged.len(), counts(judged));
    s += &format!("\n{VERDICT_NOTE}\n");
    let whys = whys(judged);
    if !whys.is_empty() {
        s += "\nWhy a finding is not (fully) reproduced:\n\n";
        for (id, why) in &whys {
            s += &format!("- **{id}** ({}): {why}\n", judged.iter().find(|j| &j.finding.id == id).map_or("", |j| j.verdict.name()));
        }
    }
    let every: Vec<Vec<String>> = judged
        .iter()
        .flat_map(|j| {
            j.checks.iter().map(move |c| {
                let label = if c.timing { format!("{} (timing)", c.label) } else { c.label.clone() };
                vec![j.finding.id.clone(), label, c.shown.clone(), c.rule.clone(), c.band_source.clone(), c.verdict.name().to_string()]
            })
        })
        .collect();
    s += "\n";
    s += &table(&["finding", "check", "ours", "rule", "band from", "verdict"], every);
    s
}

/// How verdicts are reached, for the note under the findings table.
pub const VERDICT_NOTE: &str = "Every check is judged by its point estimate against its band (the thesis's own SE or interval where it prints one, else ours, as the band column says); the 95 % interval beside it is shown, not judged. (timing): the finding reads wall-clock times, which differ from run to run of the same commit and seed. Its means, ratios and model estimates are judged by the share of their sampling distribution inside the band (2,000 seeded bootstrap resamples over trials, or the model estimate's normal distribution): at least 80 % reproduced, at most 20 % not reproduced (partly when at least 80 % lie in the band or the partly range), in between undecided; never reproduced with the point estimate outside the band. Its model terms are judged by the p-value: a claim of significance needs p < 0.0005 (partly up to 0.5), a claim of none holds at p >= 0.05 (partly down to 0.0005). A finding is undecided when its verdict turns on undecided checks. Trials run in an interleaved order, so a machine busier for a while slows every algorithm alike.";

/// A number as the findings print it: integers whole, large numbers to one decimal, else three.
pub(super) fn fmt_value(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e9 {
        format!("{}", x as i64)
    } else if x.abs() >= 100.0 {
        format!("{x:.1}")
    } else if x.abs() < 0.01 && x != 0.0 {
        // Small rates (a 0.6 % prediction, its band) keep two significant digits.
        format!("{x:.*}", (1 - x.abs().log10().floor() as i32).max(3) as usize)
    } else {
        format!("{x:.3}")
    }
}
