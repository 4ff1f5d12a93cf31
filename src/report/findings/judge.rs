//! How a check's number becomes a verdict: its band, the point-estimate rule, the share rule
//! of timing checks, the p-value rule of timing terms, and a finding's verdict from its
//! checks', and the findings judged on a tree's results.

use super::compute::{compute, Sources, Spread};
use super::render::{fmt_value, shown};
use super::spec::{Check, FindingsFile, Judged, JudgedFinding, Kind, Shares, Verdict, SHARE_RULE, TIMING_P_BAND};
use crate::base::Layout;

/// The band of values that pass `c`'s rule, and its `partly` range. A trend's band is the
/// increase itself: its value is 1 when the ratio increases.
pub(super) fn bands(c: &Check) -> ((f64, f64), Option<(f64, f64)>) {
    if c.kind == Kind::RatioTrend {
        return ((1.0, 1.0), None);
    }
    let pass = match (c.tolerance, c.rel_tolerance, c.at_least, c.at_most, c.thesis) {
        (Some(tol), _, _, _, Some(t)) => (t - tol - 1e-12, t + tol + 1e-12),
        (_, Some(r), _, _, Some(t)) => (t - r * t.abs() - 1e-12, t + r * t.abs() + 1e-12),
        (_, _, Some(lo), _, _) => (lo, f64::INFINITY),
        (_, _, _, Some(hi), _) => (f64::NEG_INFINITY, hi),
        _ => match (c.within, c.log_tolerance, c.thesis) {
            (Some([lo, hi]), _, _) => (lo - 1e-12, hi + 1e-12),
            (_, Some(l), Some(t)) => (t * (-l).exp(), t * l.exp()),
            _ => (f64::NAN, f64::NAN),
        },
    };
    (pass, c.partly.map(|[lo, hi]| (lo, hi)))
}

fn inside((lo, hi): (f64, f64), v: f64) -> bool {
    v >= lo && v <= hi
}

/// The verdict of value `v` under `c`'s rule: reproduced in the band, partly in the `partly`
/// range, else not reproduced.
pub fn judge_value(c: &Check, v: f64) -> Verdict {
    let (pass, partly) = bands(c);
    if inside(pass, v) {
        Verdict::Reproduced
    } else if partly.is_some_and(|p| inside(p, v)) {
        Verdict::Partly
    } else {
        Verdict::NotReproduced
    }
}

/// The shares of `spread` in `c`'s band and in its band or `partly` range.
pub(super) fn shares(c: &Check, spread: &Spread) -> Shares {
    let (pass, partly) = bands(c);
    Shares { band: spread.share_in(&[pass]), partly: partly.map(|p| spread.share_in(&[pass, p])) }
}

/// The verdict of a timing check with point estimate `point` and shares `s` of its sampling
/// distribution ([`SHARE_RULE`]): reproduced when at least 80 % lie in the band, not
/// reproduced when at most 20 % do, undecided in between; below 20 %, partly when at least
/// 80 % lie in the band or the `partly` range (undecided when 20–80 % do). The point
/// estimate must agree: reproduced (or partly) only with it in the band (or the range), not
/// reproduced only with it outside; where they disagree, undecided.
pub fn judge_shares(c: &Check, point: f64, s: Shares) -> Verdict {
    let (no, yes) = SHARE_RULE;
    let (pass, partly) = bands(c);
    let in_band = inside(pass, point);
    if s.band >= yes {
        return if in_band { Verdict::Reproduced } else { Verdict::Undecided };
    }
    if s.band > no || in_band {
        return Verdict::Undecided;
    }
    match (partly, s.partly) {
        (Some(range), Some(share)) => {
            let in_range = inside(range, point);
            if share >= yes && in_range {
                Verdict::Partly
            } else if share > no || in_range {
                Verdict::Undecided
            } else {
                Verdict::NotReproduced
            }
        }
        _ => Verdict::NotReproduced,
    }
}

/// The verdict of a timing term check with p-value `p`. A claim of significance is
/// reproduced on strong evidence (p < 0.0005), partly up to p = 0.5, not reproduced above; a
/// claim of no significance is reproduced without evidence of an effect at 5 %, partly down
/// to p = 0.0005, not reproduced on strong evidence. A run of the same commit can then move
/// such a p-value by a factor of ten without changing the verdict, unless it crosses a line
/// that far from the usual 0.05.
pub fn judge_timing_term(c: &Check, p: f64) -> Verdict {
    let (strong, none) = TIMING_P_BAND;
    match c.thesis {
        Some(t) if t >= 0.5 => {
            if p < strong {
                Verdict::Reproduced
            } else if p <= none {
                Verdict::Partly
            } else {
                Verdict::NotReproduced
            }
        }
        Some(_) => {
            if p < strong {
                Verdict::NotReproduced
            } else if p < 0.05 {
                Verdict::Partly
            } else {
                Verdict::Reproduced
            }
        }
        None => judge_value(c, (p < 0.05) as u8 as f64),
    }
}

/// Reproduced when every verdict is, not reproduced when every one is not, else partly.
fn decided(v: &[Verdict]) -> Verdict {
    if v.iter().all(|v| *v == Verdict::Reproduced) {
        Verdict::Reproduced
    } else if v.iter().all(|v| *v == Verdict::NotReproduced) {
        Verdict::NotReproduced
    } else {
        Verdict::Partly
    }
}

/// A finding's verdict from its checks': calibrated checks are left out, as context is (a
/// finding whose judged checks are all calibrated is itself `calibrated`). Undecided checks
/// are tried both ways: a finding with the same verdict whether they all come out reproduced
/// or all not has that verdict, else it is undecided. (Those two cover every mix: one
/// reproduced and one not reproduced give partly, as a decided check of either kind does.)
pub fn combine(v: &[Verdict]) -> Verdict {
    let judged: Vec<Verdict> = v.iter().copied().filter(|v| !matches!(v, Verdict::NotRun | Verdict::Context | Verdict::Calibrated)).collect();
    if judged.is_empty() {
        return if v.contains(&Verdict::Calibrated) { Verdict::Calibrated } else { Verdict::NotRun };
    }
    let resolved = |to: Verdict| decided(&judged.iter().map(|v| if *v == Verdict::Undecided { to } else { *v }).collect::<Vec<_>>());
    let (up, down) = (resolved(Verdict::Reproduced), resolved(Verdict::NotReproduced));
    if up == down {
        up
    } else {
        Verdict::Undecided
    }
}

/// The rule of `c` in words.
pub fn rule_text(c: &Check) -> String {
    let t = c.thesis.map(fmt_value).unwrap_or_default();
    let mut s = match (c.tolerance, c.rel_tolerance, c.at_least, c.at_most) {
        _ if c.kind == Kind::RatioTrend => format!("increases from each {} to the next", c.by.as_deref().unwrap_or("level")),
        (Some(tol), _, _, _) => format!("thesis {t} ± {}", fmt_value(tol)),
        (_, Some(r), _, _) => format!("thesis {t} ± {:.0} %", r * 100.0),
        (_, _, Some(lo), _) => format!("≥ {}", fmt_value(lo)),
        (_, _, _, Some(hi)) => format!("≤ {}", fmt_value(hi)),
        _ => match (c.within, c.log_tolerance) {
            (Some([lo, hi]), _) if c.thesis.is_some() => format!("thesis {t}, within [{}, {}]", fmt_value(lo), fmt_value(hi)),
            (Some([lo, hi]), _) => format!("within [{}, {}]", fmt_value(lo), fmt_value(hi)),
            (_, Some(l)) => format!("thesis {t}, ln ± {}", fmt_value(l)),
            _ if !c.judged => "context (not judged)".to_string(),
            _ => String::new(),
        },
    };
    if let Some([lo, hi]) = c.partly {
        s += &format!("; partly in [{}, {}]", fmt_value(lo), if hi >= 1e9 { "∞".into() } else { fmt_value(hi) });
    }
    s
}

/// Judges every finding of `file` on the results under `layout`.
pub fn judge(layout: &Layout, file: &FindingsFile) -> Vec<JudgedFinding> {
    let mut src = Sources::new(layout);
    file.findings
        .iter()
        .map(|fd| {
            let checks: Vec<Judged> = fd.checks.iter().map(|c| judge_check(c, &mut src)).collect();
            let verdict = combine(&checks.iter().map(|c| c.verdict).collect::<Vec<_>>());
            JudgedFinding { finding: fd.clone(), checks, verdict }
        })
        .collect()
}

/// One check judged: its point estimate against the band, or for a timing check the share
/// of its sampling distribution in the band ([`judge_shares`]) or its term's p-value.
pub(super) fn judge_check(c: &Check, src: &mut Sources) -> Judged {
    let timing = src.is_timing(c);
    let base = Judged {
        label: c.label.clone(),
        ours: None,
        shown: String::new(),
        interval: None,
        shares: None,
        timing,
        rule: rule_text(c),
        band_source: c.band_source.clone().unwrap_or_default(),
        verdict: Verdict::NotRun,
        note: None,
    };
    let not_run = |note: String| Judged { shown: format!("— ({note})"), note: Some(note), ..base.clone() };
    match compute(c, src) {
        Ok(v) if v.value.is_finite() => {
            let shares = match (&v.spread, timing && c.judged && v.p_value.is_none()) {
                (Some(s), true) => Some(shares(c, s)),
                _ => None,
            };
            let verdict = match (c.judged, timing, v.p_value, shares) {
                (false, ..) => Verdict::Context,
                (_, true, Some(p), _) => judge_timing_term(c, p),
                (_, true, None, Some(s)) => judge_shares(c, v.value, s),
                // A timing check without a sampling distribution (a count, a coefficient sum
                // whose covariance models.json does not hold) is judged by its value.
                _ => judge_value(c, v.value),
            };
            let shown = shown(&v, shares);
            let ours = Some(v.p_value.unwrap_or(v.value));
            match (&c.calibrated_by, verdict) {
                (Some(choice), Verdict::Reproduced | Verdict::Partly | Verdict::NotReproduced | Verdict::Undecided) => Judged {
                    ours,
                    shown: format!("{shown} (band: {})", verdict.name()),
                    interval: v.interval,
                    shares,
                    verdict: Verdict::Calibrated,
                    note: Some(format!("calibrated: the reconstruction's \"{choice}\" was chosen on this number")),
                    ..base.clone()
                },
                _ => Judged { ours, shown, interval: v.interval, shares, verdict, ..base.clone() },
            }
        }
        Ok(v) => not_run(format!("not a number ({})", v.value)),
        Err(why) => not_run(why),
    }
}
