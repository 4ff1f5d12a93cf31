use std::path::Path;

use super::compute::{compute, model_record, term_p, Computed, Scale, Sources, Spread};
use super::judge::{bands, judge_check, shares};
use super::render::shown;
use super::*;
use crate::analysis::frame::{Col, Frame};

fn check(toml_text: &str) -> Check {
    toml::from_str(toml_text).unwrap()
}

fn sources<'a>(layout: &'a Layout, frame: Option<Frame>, models: Option<serde_json::Value>) -> Sources<'a> {
    let mut s = Sources::new(layout);
    if let Some(f) = frame {
        s.frames.insert("s".to_string(), Ok(f));
    }
    if let Some(m) = models {
        s.models.insert("s".to_string(), Ok(m));
    }
    s
}

#[test]
fn calibrated_checks_are_their_own_class_and_stay_out_of_the_finding_verdict() {
    use Verdict::*;
    assert_eq!(combine(&[Calibrated, Reproduced]), Reproduced);
    assert_eq!(combine(&[Calibrated, NotReproduced, Reproduced]), Partly);
    assert_eq!(combine(&[Calibrated, Calibrated]), Calibrated);
    assert_eq!(combine(&[Calibrated, Context, NotRun]), Calibrated);
    assert_eq!(combine(&[Calibrated, Undecided]), Undecided);
    assert_eq!(combine(&[NotRun, Context]), NotRun);
    assert_eq!(Calibrated.name(), "calibrated");
    let c = check("label = 'x'\nkind = 'mean'\nstudy = 's'\ncolumn = 'c'\nthesis = 0.93\ntolerance = 0.05\ncalibrated_by = 'Iteration limit'");
    assert_eq!(c.calibrated_by.as_deref(), Some("Iteration limit"));
}

#[test]
fn rules_give_reproduced_partly_or_not() {
    let c = check("label = 'x'\nkind = 'mean'\nstudy = 's'\ncolumn = 'c'\nthesis = 0.855\ntolerance = 0.05\npartly = [0.5, 1.0]");
    assert_eq!(judge_value(&c, 0.83), Verdict::Reproduced);
    assert_eq!(judge_value(&c, 0.6), Verdict::Partly);
    assert_eq!(judge_value(&c, 0.287), Verdict::NotReproduced);
    let r = check("label = 'x'\nkind = 'ratio'\nstudy = 's'\ncolumn = 'c'\nthesis = 10.0\nrel_tolerance = 0.5");
    assert_eq!((judge_value(&r, 14.9), judge_value(&r, 15.1)), (Verdict::Reproduced, Verdict::NotReproduced));
    let a = check("label = 'x'\nkind = 'share'\nstudy = 's'\ncolumn = 'c'\nequals = 'w'\nat_most = 0.0");
    assert_eq!((judge_value(&a, 0.0), judge_value(&a, 0.01)), (Verdict::Reproduced, Verdict::NotReproduced));
    assert_eq!(rule_text(&c), "thesis 0.855 ± 0.050; partly in [0.500, 1]");
    // Small rates keep two significant digits.
    let w = check("label = 'x'\nkind = 'coef'\nstudy = 's'\ntable = '1'\nterms = ['b']\nthesis = 0.006\nwithin = [0.00265, 0.0134]");
    assert_eq!(rule_text(&w), "thesis 0.0060, within [0.0027, 0.013]");
}

#[test]
fn findings_combine_their_checks() {
    use Verdict::*;
    assert_eq!(combine(&[Reproduced, Reproduced]), Reproduced);
    assert_eq!(combine(&[Reproduced, NotReproduced]), Partly);
    assert_eq!(combine(&[Partly, Partly]), Partly);
    assert_eq!(combine(&[NotReproduced, NotRun]), NotReproduced);
    assert_eq!(combine(&[NotRun, NotRun]), NotRun);
    // Undecided checks: the finding is decided only when they cannot change it.
    assert_eq!(combine(&[Undecided]), Undecided);
    assert_eq!(combine(&[Reproduced, Undecided]), Undecided, "reproduced or partly");
    assert_eq!(combine(&[NotReproduced, Undecided]), Undecided, "partly or not reproduced");
    assert_eq!(combine(&[Partly, Undecided]), Partly);
    assert_eq!(combine(&[Reproduced, NotReproduced, Undecided]), Partly);
    assert_eq!(combine(&[Undecided, Undecided, Context]), Undecided);
}

#[test]
fn checks_compute_on_rows() {
    // A tree with no results: only the frame given here exists.
    let dir = std::env::temp_dir().join("reachgrasp-findings-no-such-tree");
    let mut f = Frame::new(&dir.join("results/s/runs.parquet"));
    f.insert("algorithm", Col::Str(["a", "a", "b", "b"].iter().map(|s| Some(s.to_string())).collect()));
    f.insert("ok", Col::Num(vec![Some(1.0), Some(1.0), Some(1.0), Some(0.0)]));
    f.insert("level", Col::Num(vec![Some(1.0), Some(2.0), Some(1.0), Some(2.0)]));
    let layout = Layout::new(&dir);
    let mut src = sources(&layout, Some(f), None);
    let mean = check("label = 'x'\nkind = 'mean'\nstudy = 's'\ncolumn = 'ok'\nwhere = { algorithm = 'b' }\nthesis = 0.5\ntolerance = 0.0");
    assert_eq!(compute(&mean, &mut src).map(|c| c.value), Ok(0.5));
    let ratio = check("label = 'x'\nkind = 'ratio'\nstudy = 's'\ncolumn = 'ok'\nnumerator = { algorithm = 'a' }\ndenominator = { algorithm = 'b', level = [1, 2] }\nthesis = 2.0\ntolerance = 0.0");
    assert_eq!(compute(&ratio, &mut src).map(|c| c.value), Ok(2.0));
    let all = check("label = 'x'\nkind = 'all'\nstudy = 's'\ncolumn = 'ok'\nwhere = { level = 1 }\nequals = true\nthesis = 1.0\ntolerance = 0.0");
    assert_eq!(compute(&all, &mut src).map(|c| c.value), Ok(1.0));
    let share = check("label = 'x'\nkind = 'share'\nstudy = 's'\ncolumn = 'algorithm'\nequals = 'a'\nat_least = 0.5");
    let v = compute(&share, &mut src).unwrap();
    assert_eq!(v.value, 0.5);
    // Every row statistic carries its bootstrap interval, timing or not.
    let (lo, hi) = v.interval.unwrap();
    assert!((0.0..=0.5).contains(&lo) && (0.5..=1.0).contains(&hi), "{lo} {hi}");
    let missing = check("label = 'x'\nkind = 'mean'\nstudy = 'other'\ncolumn = 'ok'\nthesis = 1.0\ntolerance = 0.0");
    assert!(compute(&missing, &mut src).unwrap_err().contains("missing"));
    let bad = check("label = 'x'\nkind = 'mean'\nstudy = 's'\ncolumn = 'ok'\nwhere = { nope = 1 }\nthesis = 1.0\ntolerance = 0.0");
    assert_eq!(compute(&bad, &mut src).map(|c| c.value), Err("no column `nope`".to_string()));
}

/// Planning times of two algorithms whose ratio of means is about 4: `noise` scales a
/// few trials (a preempted plan) as another run of the same commit would.
fn timing_frame(dir: &Path, noise: f64) -> Frame {
    let mut f = Frame::new(&dir.join("results/s/runs.parquet"));
    let mut alg = Vec::new();
    let mut t = Vec::new();
    for i in 0..100 {
        let wobble = if i % 17 == 0 { noise } else { 1.0 };
        alg.push(Some("slow".to_string()));
        t.push(Some(4e-4 * (1.0 + 0.5 * ((i * 7 % 11) as f64 / 11.0)) * wobble));
        alg.push(Some("fast".to_string()));
        t.push(Some(1e-4 * (1.0 + 0.5 * ((i * 5 % 13) as f64 / 13.0))));
    }
    f.insert("algorithm", Col::Str(alg));
    f.insert("planning_time_s", Col::Num(t));
    f
}

const TIMING_RATIO: &str = "label = 't'\nkind = 'ratio'\nstudy = 's'\ncolumn = 'planning_time_s'\nnumerator = { algorithm = 'slow' }\ndenominator = { algorithm = 'fast' }\npartly = [1.0, 1e9]\nband_source = 'ours: a test'\n";

#[test]
fn timing_checks_are_judged_by_their_share_in_the_band_so_run_to_run_noise_keeps_the_verdict() {
    let dir = std::env::temp_dir().join("reachgrasp-findings-timing");
    let layout = Layout::new(&dir);
    let c = check(&format!("{TIMING_RATIO}thesis = 6.2\nwithin = [4.4, 8.0]"));
    let judged = |c: &Check, noise: f64| {
        let mut src = sources(&layout, Some(timing_frame(&dir, noise)), None);
        assert!(src.is_timing(c), "a planning-time column is timing");
        (compute(c, &mut src).unwrap().value, judge_check(c, &mut src))
    };
    // Two runs: the same few trials preempted, 2.5× slower in the first, 3× in the second.
    // The point estimates fall on either side of the band's lower edge (4.4): judged by
    // the point they would flip; by the share in the band both are undecided, the share
    // printed, and the interval (shown) reaches the band in both.
    let (quiet, a) = judged(&c, 2.5);
    let (noisy, b) = judged(&c, 3.0);
    assert!(quiet < 4.4 && noisy > 4.4, "{quiet} {noisy}");
    assert_eq!((judge_value(&c, quiet), judge_value(&c, noisy)), (Verdict::Partly, Verdict::Reproduced), "point estimates flip");
    assert_eq!((a.verdict, b.verdict), (Verdict::Undecided, Verdict::Undecided), "{} / {}", a.shown, b.shown);
    let (sa, sb) = (a.shares.unwrap().band, b.shares.unwrap().band);
    assert!(sa > 0.2 && sa < 0.45 && sb > 0.45 && sb < 0.8, "{sa} {sb}");
    assert!(a.shown.contains('[') && a.shown.contains("% in band") && a.timing, "{}", a.shown);
    let (lo, hi) = a.interval.unwrap();
    assert!(lo < quiet && quiet < hi && hi >= 4.4, "{lo} {quiet} {hi}");
    // The same rows, judged again: the same interval and share to the bit.
    let again = judged(&c, 2.5).1;
    assert_eq!((again.interval, again.shares), (a.interval, a.shares));
    // A band the resamples clear: reproduced in both runs; one they miss: partly in both.
    let wide = check(&format!("{TIMING_RATIO}thesis = 4.5\nrel_tolerance = 0.5"));
    assert_eq!((judged(&wide, 2.5).1.verdict, judged(&wide, 3.0).1.verdict), (Verdict::Reproduced, Verdict::Reproduced));
    let far = check(&format!("{TIMING_RATIO}thesis = 25.0\nrel_tolerance = 0.3"));
    let (f2, f8) = (judged(&far, 2.5).1, judged(&far, 3.0).1);
    assert_eq!((f2.verdict, f8.verdict), (Verdict::Partly, Verdict::Partly), "{}", f2.shown);
    assert!(f2.shown.contains("0 % in band, 100 % in band or partly range"), "{}", f2.shown);
    // A timing term: borderline p-values are partly, clear ones decide.
    let term = check("label = 'x'\nkind = 'term'\nstudy = 's'\ntable = '2'\nterm = 'algorithm'\nthesis = 0.0\ntolerance = 0.0");
    assert_eq!(judge_timing_term(&term, 0.9), Verdict::Reproduced);
    assert_eq!(judge_timing_term(&term, 0.07), Verdict::Reproduced);
    assert_eq!(judge_timing_term(&term, 0.04), Verdict::Partly);
    assert_eq!(judge_timing_term(&term, 1e-4), Verdict::NotReproduced);
    let sig = check("label = 'x'\nkind = 'term'\nstudy = 's'\ntable = '2'\nterm = 'algorithm'\nthesis = 1.0\ntolerance = 0.0");
    assert_eq!(judge_timing_term(&sig, 1e-5), Verdict::Reproduced);
    assert_eq!(judge_timing_term(&sig, 0.002), Verdict::Partly);
    assert_eq!(judge_timing_term(&sig, 0.3), Verdict::Partly);
    assert_eq!(judge_timing_term(&sig, 0.7), Verdict::NotReproduced);
    let p = Computed { p_value: Some(0.003), ..Computed::of(1.0) };
    assert_eq!(shown(&p, None), "p = 0.003: significant");
}

#[test]
fn the_share_rule_decides_at_80_and_20_percent() {
    let c = check("label = 't'\nkind = 'ratio'\nstudy = 's'\ncolumn = 'c'\nnumerator = { a = 1 }\ndenominator = { a = 2 }\nthesis = 1.0\nwithin = [0.9, 1.1]\npartly = [1.1, 1e9]");
    let s = |band: f64, partly: f64| Shares { band, partly: Some(partly) };
    // In the band (point 1.0): 80 % and above reproduced, 20–80 % undecided.
    assert_eq!(judge_shares(&c, 1.0, s(1.0, 1.0)), Verdict::Reproduced);
    assert_eq!(judge_shares(&c, 1.0, s(0.8, 0.9)), Verdict::Reproduced);
    assert_eq!(judge_shares(&c, 1.0, s(0.7995, 0.9)), Verdict::Undecided);
    assert_eq!(judge_shares(&c, 1.0, s(0.5, 0.9)), Verdict::Undecided);
    assert_eq!(judge_shares(&c, 1.0, s(0.2005, 0.9)), Verdict::Undecided);
    // Outside both (point 0.5): at most 20 % in the band, and at most 20 % in the partly
    // range too, is not reproduced; 80 % in the band or the range is partly.
    assert_eq!(judge_shares(&c, 0.5, s(0.2, 0.2)), Verdict::NotReproduced);
    assert_eq!(judge_shares(&c, 0.5, s(0.0, 0.0)), Verdict::NotReproduced);
    assert_eq!(judge_shares(&c, 0.5, s(0.2, 0.5)), Verdict::Undecided);
    assert_eq!(judge_shares(&c, 1.5, s(0.2, 0.8)), Verdict::Partly);
    assert_eq!(judge_shares(&c, 1.5, s(0.0, 0.7995)), Verdict::Undecided);
    // The point estimate must agree with the share: in the band but 20 % of the resamples
    // is undecided, never not reproduced; outside it and 80 % is undecided, never reproduced.
    assert_eq!(judge_shares(&c, 1.0, s(0.1, 0.1)), Verdict::Undecided);
    assert_eq!(judge_shares(&c, 1.2, s(0.85, 0.99)), Verdict::Undecided);
    assert_eq!(judge_shares(&c, 0.5, s(0.05, 0.9)), Verdict::Undecided, "partly range share without the point in it");
    // Without a partly range, at most 20 % is not reproduced.
    let bare =
        check("label = 't'\nkind = 'ratio'\nstudy = 's'\ncolumn = 'c'\nnumerator = { a = 1 }\ndenominator = { a = 2 }\nthesis = 1.0\nwithin = [0.9, 1.1]");
    assert_eq!(judge_shares(&bare, 1.5, Shares { band: 0.2, partly: None }), Verdict::NotReproduced);
    // The shares of real resamples at the boundaries: 1,600 and 400 of 2,000 in the band.
    let resamples = |inside: usize| Spread::Resamples((0..BOOTSTRAP_RESAMPLES).map(|i| if i < inside { 1.0 } else { 2.0 }).collect());
    let at = |inside: usize, point: f64| {
        let sh = shares(&c, &resamples(inside));
        (sh.band, judge_shares(&c, point, sh))
    };
    assert_eq!(at(1600, 1.0), (0.8, Verdict::Reproduced));
    assert_eq!(at(1599, 1.0), (0.7995, Verdict::Undecided));
    assert_eq!(at(1000, 1.0), (0.5, Verdict::Undecided));
    assert_eq!(at(401, 2.0), (0.2005, Verdict::Undecided));
    // 2.0 lies in the partly range: 400 in the band and the other 1,600 in the range.
    assert_eq!(at(400, 2.0), (0.2, Verdict::Partly));
    assert_eq!(judge_shares(&bare, 2.0, shares(&bare, &resamples(400))), Verdict::NotReproduced);
}

#[test]
fn no_check_is_reproduced_with_its_point_estimate_outside_its_band() {
    // A sweep of point estimates and shares over every rule kind: wherever the point lies
    // outside the band, the verdict is anything but reproduced.
    let rules = [
        "thesis = 1.0\ntolerance = 0.1",
        "thesis = 1.0\nrel_tolerance = 0.2",
        "at_least = 1.0",
        "at_most = 1.0",
        "thesis = 1.0\nwithin = [0.9, 1.2]",
        "thesis = 1.0\nlog_tolerance = 0.1",
    ];
    for r in rules {
        let c = check(&format!("label = 't'\nkind = 'mean'\nstudy = 's'\ncolumn = 'c'\n{r}\npartly = [0.0, 1e9]"));
        let ((lo, hi), _) = bands(&c);
        for k in 0..=60 {
            let point = 0.5 + k as f64 * 0.025;
            let outside = point < lo || point > hi;
            assert_eq!(judge_value(&c, point) == Verdict::Reproduced, !outside, "{r}: {point}");
            for s in 0..=20 {
                let share = s as f64 / 20.0;
                let v = judge_shares(&c, point, Shares { band: share, partly: Some(1.0) });
                assert!(!outside || v != Verdict::Reproduced, "{r}: point {point}, share {share}: {v:?}");
                assert!(outside || v != Verdict::NotReproduced, "{r}: point {point}, share {share}: {v:?}");
            }
        }
    }
    // The case an interval rule let through: a timing ratio whose interval reaches the band
    // while its point estimate (about 4.2) lies below it.
    let dir = std::env::temp_dir().join("reachgrasp-findings-outside");
    let layout = Layout::new(&dir);
    let mut src = sources(&layout, Some(timing_frame(&dir, 2.0)), None);
    let c = check(&format!("{TIMING_RATIO}thesis = 4.9\nwithin = [4.4, 5.4]"));
    let j = judge_check(&c, &mut src);
    let (ours, (_, hi)) = (j.ours.unwrap(), j.interval.unwrap());
    assert!(ours < 4.4 && hi >= 4.4, "the interval reaches the band: {}", j.shown);
    assert_ne!(j.verdict, Verdict::Reproduced, "{}", j.shown);
    // And a non-timing check with the same numbers: by its point, partly.
    let plain = check(&format!("{TIMING_RATIO}thesis = 4.9\nwithin = [4.4, 5.4]\ntiming = false"));
    let j = judge_check(&plain, &mut src);
    assert_eq!((j.verdict, j.shares), (Verdict::Partly, None), "{}", j.shown);
    assert!(j.shown.contains('['), "the interval is shown beside the value: {}", j.shown);
}

#[test]
fn model_estimates_are_normal_on_their_scale() {
    // Standard normal: 95 % within ± 1.96.
    let n = Spread::Normal { mean: 0.0, sd: 1.0, scale: Scale::Identity };
    assert!((n.share_in(&[(-1.96, 1.96)]) - 0.95).abs() < 1e-3);
    assert!((n.share_in(&[(-1.96, 0.0), (-1.0, 1.96)]) - 0.95).abs() < 1e-3, "overlapping parts count once");
    // exp(b), b ~ N(ln 0.9, 0.1): half below 0.9, and a band ending below 0 is all of it.
    let e = Spread::Normal { mean: 0.9f64.ln(), sd: 0.1, scale: Scale::Log };
    assert!((e.share_in(&[(0.0, 0.9)]) - 0.5).abs() < 1e-9);
    assert!((e.share_in(&[(-1.0, 1e9)]) - 1.0).abs() < 1e-9);
    // logistic(b): the band [0, 1] holds all of it.
    let l = Spread::Normal { mean: 1.774, sd: 0.2, scale: Scale::Logit };
    assert!((l.share_in(&[(0.0, 1.0)]) - 1.0).abs() < 1e-12);
    let zero = Spread::Normal { mean: 1.0, sd: 0.0, scale: Scale::Identity };
    assert_eq!((zero.share_in(&[(0.5, 1.5)]), zero.share_in(&[(2.0, 3.0)])), (1.0, 0.0));
}

#[test]
fn model_coefficients_marginal_means_trends_and_interval_rules() {
    let dir = std::env::temp_dir().join("reachgrasp-findings-kinds");
    let layout = Layout::new(&dir);
    let models = serde_json::json!([
        {"table": "1", "stage": "final", "error": null, "report": {"coefficients": [
            {"term": "(Intercept)", "estimate": -5.0, "std_error": 0.5, "ci_low": -6.0, "ci_high": -4.0},
            {"term": "g", "estimate": 7.0, "std_error": 0.5, "ci_low": 6.0, "ci_high": 8.0}]}},
        {"table": "9", "stage": "anova", "error": null, "emm": [
            {"cell": [["smoother", "classical"], ["level", "1"]], "mean": 1.04, "std_error": 0.0},
            {"cell": [["smoother", "triple"], ["level", "1"]], "mean": 1.0, "std_error": 0.0}]}
    ]);
    let mut f = Frame::new(&dir.join("results/s/runs.parquet"));
    let (mut alg, mut lvl, mut t) = (Vec::new(), Vec::new(), Vec::new());
    for l in 1..=3 {
        for i in 0..40 {
            for (a, base) in [("slow", 2.0 * l as f64), ("fast", 1.0)] {
                alg.push(Some(a.to_string()));
                lvl.push(Some(l as f64));
                t.push(Some(base * (1.0 + 0.1 * ((i * 7 % 5) as f64))));
            }
        }
    }
    f.insert("algorithm", Col::Str(alg));
    f.insert("level", Col::Num(lvl));
    f.insert("t", Col::Num(t));
    let mut src = sources(&layout, Some(f), Some(models));
    // logistic(b0 + b1): no interval or sampling distribution without the covariance.
    let p =
        check("label = 'p'\nkind = 'coef'\nstudy = 's'\ntable = '1'\nterms = ['(Intercept)', 'g']\ntransform = 'logistic'\nthesis = 0.88\ntolerance = 0.01");
    let v = compute(&p, &mut src).unwrap();
    assert!((v.value - 1.0 / (1.0 + (-2.0f64).exp())).abs() < 1e-12 && v.interval.is_none() && v.spread.is_none());
    // exp(b1) with its interval, normal on the log scale.
    let e = check("label = 'e'\nkind = 'coef'\nstudy = 's'\ntable = '1'\nterms = ['g']\ntransform = 'exp'\nthesis = 1000.0\nwithin = [500.0, 2000.0]");
    let v = compute(&e, &mut src).unwrap();
    assert!((v.value - 7f64.exp()).abs() < 1e-9 && (v.interval.unwrap().0 - 6f64.exp()).abs() < 1e-9);
    assert_eq!(v.spread, Some(Spread::Normal { mean: 7.0, sd: 0.5, scale: Scale::Log }));
    assert_eq!(judge_value(&e, v.value), Verdict::Reproduced, "exp(7) = 1097 within [500, 2000]");
    assert_eq!(judge_value(&e, 2500.0), Verdict::NotReproduced);
    // [500, 2000] is b in [6.215, 7.601]: Φ(1.202) − Φ(−1.571) = 0.827 of N(7, 0.5).
    let sh = shares(&e, v.spread.as_ref().unwrap());
    assert!((sh.band - 0.8272).abs() < 1e-3, "{sh:?}");
    assert_eq!(judge_shares(&e, v.value, sh), Verdict::Reproduced);
    // The ratio of two marginal means.
    let m = check("label = 'm'\nkind = 'emm_ratio'\nstudy = 's'\ntable = '9'\nnumerator = { smoother = 'classical', level = 1 }\ndenominator = { smoother = 'triple', level = 1 }\nthesis = 1.04\ntolerance = 0.03");
    assert!((compute(&m, &mut src).unwrap().value - 1.04).abs() < 1e-12);
    // A ratio growing along the levels (2, 4, 6 here): increasing, in every resample.
    let r = check("label = 'r'\nkind = 'ratio_trend'\nstudy = 's'\ncolumn = 't'\nby = 'level'\nnumerator = { algorithm = 'slow' }\ndenominator = { algorithm = 'fast' }\ntiming = true\nband_source = 'ours: a test'");
    let v = compute(&r, &mut src).unwrap();
    assert_eq!(v.value, 1.0);
    assert_eq!(shares(&r, v.spread.as_ref().unwrap()).band, 1.0);
    let j = judge_check(&r, &mut src);
    assert_eq!(j.verdict, Verdict::Reproduced);
    assert_eq!(j.shown, "increasing (level 1, 2, 3: 2, 4, 6); 100 % in band");
    assert_eq!(j.rule, "increases from each level to the next");
    // A log-scale tolerance: 93.6 · e^±0.392.
    let o = check("label = 'o'\nkind = 'mean'\nstudy = 's'\ncolumn = 't'\nthesis = 93.6\nlog_tolerance = 0.392");
    assert_eq!(
        (judge_value(&o, 130.0), judge_value(&o, 150.0), judge_value(&o, 64.0), judge_value(&o, 60.0)),
        (Verdict::Reproduced, Verdict::NotReproduced, Verdict::Reproduced, Verdict::NotReproduced)
    );
    // Context checks are shown, not counted.
    let c = check("label = 'c'\nkind = 'mean'\nstudy = 's'\ncolumn = 't'\njudged = false");
    assert_eq!(judge_check(&c, &mut src).verdict, Verdict::Context);
    assert_eq!(combine(&[Verdict::Reproduced, Verdict::Context]), Verdict::Reproduced);
}

#[test]
fn the_final_stage_is_a_tables_last_fit() {
    let m = serde_json::json!([
        {"table": "18", "stage": "full", "error": null, "report": {"coefficients": [{"term": "a", "estimate": 1.0}]}},
        {"table": "1", "stage": "full", "error": null, "report": {"coefficients": [{"term": "a", "estimate": 2.0}]}},
        {"table": "1", "stage": "final", "error": null, "report": {"coefficients": [{"term": "a", "estimate": 3.0}]}},
        {"table": "11", "stage": "anova", "error": null}
    ]);
    let est = |table: &str, stage: &str| model_record(&m, table, stage).map(|r| r["report"]["coefficients"][0]["estimate"].as_f64().unwrap());
    assert_eq!(est("18", "final"), Ok(1.0), "fitted once: its full fit is its final one");
    assert_eq!((est("1", "final"), est("1", "full")), (Ok(3.0), Ok(2.0)));
    assert!(model_record(&m, "11", "final").is_err(), "an ANOVA is no fit of a final model");
    assert!(est("18", "step").is_err());
}

#[test]
fn a_coefficient_the_elimination_dropped_is_read_from_the_last_fit_that_held_it() {
    let dir = std::env::temp_dir().join("reachgrasp-findings-dropped");
    let layout = Layout::new(&dir);
    let coef = |t: &str, b: f64| serde_json::json!({"term": t, "estimate": b, "std_error": 0.1, "ci_low": b - 0.2, "ci_high": b + 0.2});
    let models = serde_json::json!([
        {"table": "18", "stage": "full", "error": null, "report": {"coefficients": [coef("(Intercept)", -6.0), coef("a", -0.3), coef("l:a", 0.1)]}},
        {"table": "18", "stage": "step", "error": null, "report": {"coefficients": [coef("(Intercept)", -6.0), coef("a", -0.2)]}},
        {"table": "18", "stage": "final", "error": null, "report": {"coefficients": [coef("(Intercept)", -6.1)]}}
    ]);
    let mut src = sources(&layout, None, Some(models));
    let a = check("label = 'a'\nkind = 'coef'\nstudy = 's'\ntable = '18'\nterms = ['a']\ntransform = 'exp'\nthesis = 0.8\nwithin = [0.7, 0.9]");
    let v = compute(&a, &mut src).unwrap();
    assert!((v.value - (-0.2f64).exp()).abs() < 1e-12, "the step fit's estimate, not the full one's: {}", v.value);
    assert_eq!(v.from_stage.as_deref(), Some("step"));
    assert!(shown(&v, None).ends_with("(the `step` fit: the final model dropped the term)"), "{}", render::shown(&v, None));
    // A term the final model keeps is read there, and one no fit holds is an error.
    let i = check("label = 'i'\nkind = 'coef'\nstudy = 's'\ntable = '18'\nterms = ['(Intercept)']\ntransform = 'exp'\nthesis = 0.002\nwithin = [0.001, 0.003]");
    let v = compute(&i, &mut src).unwrap();
    assert!((v.value - (-6.1f64).exp()).abs() < 1e-15 && v.from_stage.is_none());
    let z = check("label = 'z'\nkind = 'coef'\nstudy = 's'\ntable = '18'\nterms = ['zz']\nthesis = 1.0\ntolerance = 0.1");
    assert!(compute(&z, &mut src).is_err());
}

#[test]
fn findings_tables_escape_bars_in_cells() {
    let c = check("label = 'IKBiRRT|Bounded / GR-RRT'\nkind = 'mean'\nstudy = 's'\ncolumn = 'c'\nthesis = 1.0\ntolerance = 0.1\nband_source = 'ours: a test'");
    let f = Finding { id: "F14".into(), claim: "IKBiRRT|Bounded no different".into(), source: "Table 18".into(), checks: vec![c.clone()], why: None };
    let j = JudgedFinding {
        finding: f,
        checks: vec![Judged {
            label: c.label.clone(),
            ours: Some(1.0),
            shown: "1".into(),
            interval: None,
            shares: None,
            timing: false,
            rule: rule_text(&c),
            band_source: "ours: a test".into(),
            verdict: Verdict::Reproduced,
            note: None,
        }],
        verdict: Verdict::Reproduced,
    };
    let mut partly = j.clone();
    let md = render(&[j]);
    assert!(md.contains("IKBiRRT\\|Bounded no different"), "{md}");
    for line in md.lines().filter(|l| l.starts_with('|')) {
        let cells = line.replace("\\|", "").matches('|').count();
        assert!(cells == 5 || cells == 7, "{line}");
    }
    assert!(md.contains("| band from |") && md.contains("| ours: a test |"), "{md}");
    assert!(md.contains("1 findings: 1 reproduced, 0 calibrated, 0 partly, 0 undecided, 0 not reproduced, 0 not run."), "{md}");
    // A reason is shown only where the verdict is not `reproduced`.
    partly.finding.why = Some("the sensitivity table: k".into());
    assert!(!render(std::slice::from_ref(&partly)).contains("Why a finding"));
    partly.verdict = Verdict::Partly;
    assert!(render(&[partly]).contains("- **F14** (partly): the sensitivity table: k"));
}

#[test]
fn model_terms_come_from_anova_tests_or_coefficients() {
    let m: serde_json::Value = serde_json::json!([
        {"table": "11", "stage": "anova", "error": null, "anova": [{"source": "level", "p_value": 0.001}], "report": null},
        {"table": "2", "stage": "full", "error": null, "anova": null, "report": {"term_tests": [{"term": "algorithm", "p_value": 0.2}], "coefficients": [{"term": "objectpan", "p_value": 0.03}]}},
        {"table": "1", "stage": "full", "error": "perfect separation", "anova": null, "report": null}
    ]);
    assert_eq!(term_p(&m, "11", "anova", "level"), Ok(0.001));
    assert_eq!(term_p(&m, "2", "full", "algorithm"), Ok(0.2));
    assert_eq!(term_p(&m, "2", "full", "objectpan"), Ok(0.03));
    assert!(term_p(&m, "1", "full", "algorithm").unwrap_err().contains("not fitted"));
    assert!(term_p(&m, "9", "full", "x").unwrap_err().contains("no model"));
}

#[test]
fn a_judged_check_names_its_band_source_and_a_trend_takes_no_rule() {
    let dir = std::env::temp_dir().join(format!("reachgrasp-findings-read-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("findings.toml");
    let head = "[[findings]]\nid = 'F1'\nclaim = 'c'\nsource = 's'\n[[findings.checks]]\nlabel = 'x'\nkind = 'mean'\nstudy = 's'\ncolumn = 'c'\nthesis = 1.0\ntolerance = 0.1\n";
    let read = |extra: &str| {
        std::fs::write(&path, format!("{head}{extra}")).unwrap();
        read_findings(&path).map(|_| ()).map_err(|e| e.to_string())
    };
    assert_eq!(read("band_source = 'Table 4: SE .017; ± 1.96 SE'\n"), Ok(()));
    assert_eq!(read("band_source = 'ours: no SE printed'\n"), Ok(()));
    for bad in ["", "band_source = ''\n", "band_source = 'ours'\n", "band_source = 'ours: '\n"] {
        let e = read(bad).unwrap_err();
        assert!(e.contains("findings.toml") && e.contains("findings[0].checks[0].band_source"), "{bad:?}: {e}");
    }
    let e = read("band_source = 'ours: x'\nband_sorce = 'typo'\n").unwrap_err();
    assert!(e.contains("band_sorce"), "{e}");
    let trend = "[[findings]]\nid = 'F2'\nclaim = 'c'\nsource = 's'\n[[findings.checks]]\nlabel = 'x'\nkind = 'ratio_trend'\nstudy = 's'\ncolumn = 'c'\nby = 'level'\nnumerator = { a = 1 }\ndenominator = { a = 2 }\nband_source = 'ours: the claim'\n";
    std::fs::write(&path, trend).unwrap();
    assert!(read_findings(&path).is_ok());
    std::fs::write(&path, format!("{trend}at_least = 0.95\n")).unwrap();
    let e = read_findings(&path).unwrap_err().to_string();
    assert!(e.contains("findings[0].checks[0].at_least"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
