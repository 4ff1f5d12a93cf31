//! The reach-to-grasp analysis pieces: a random intercept estimated at the boundary, the
//! headline comparison table, box-plot statistics, and a regression guard on the apple
//! study's grasp-success distribution.

use std::path::Path;

use reachgrasp::analysis::design::{Coding, Contrasts};
use reachgrasp::analysis::fit::{fit_frame, ModelRequest};
use reachgrasp::analysis::frame::{Col, Frame};
use reachgrasp::analysis::glm::Family;
use reachgrasp::plots::charts::BoxStats;
use reachgrasp::report::run::headline_table;
use reachgrasp::report::spec::{HeadlineSpec, ThesisHeadline};

/// Six groups with identical data: the between-group variance is exactly zero.
fn identical_groups() -> Frame {
    let mut f = Frame::new(Path::new("synthetic.csv"));
    let (mut y, mut x, mut g) = (Vec::new(), Vec::new(), Vec::new());
    for grp in 0..6 {
        for i in 0..40 {
            let a = if i % 2 == 0 { "gr-rrt" } else { "ikbirrt" };
            // gr-rrt succeeds 15 of 20 times, ikbirrt 3 of 20, the same in every group.
            let ok = if a == "gr-rrt" { i % 8 != 0 } else { i % 13 == 1 || i % 13 == 3 };
            y.push(Some(ok as u8 as f64));
            x.push(Some(a.to_string()));
            g.push(Some(format!("{grp}")));
        }
    }
    f.insert("y", Col::Num(y));
    f.insert("algorithm", Col::Str(x));
    f.insert("g", Col::Str(g));
    f
}

fn request(formula: &str) -> ModelRequest {
    ModelRequest {
        formula: formula.into(),
        family: Family::Binomial,
        link: None,
        filters: vec![],
        coding: Coding::default(),
        contrasts: Contrasts::Treatment,
        n_agq: 1,
    }
}

#[test]
fn a_zero_group_variance_is_a_singular_fit_with_the_glm_coefficients() {
    let f = identical_groups();
    let mixed = fit_frame(&f, &request("y ~ algorithm + (1 | g)")).unwrap();
    let plain = fit_frame(&f, &request("y ~ algorithm")).unwrap();
    let re = mixed.random_effects.as_ref().unwrap();
    assert!(re[0].variance < 1e-8, "variance at the boundary: {}", re[0].variance);
    for (a, b) in mixed.coefficients.iter().zip(&plain.coefficients) {
        assert!((a.estimate - b.estimate).abs() < 1e-4, "{} {} vs {}", a.term, a.estimate, b.estimate);
        assert!((a.std_error - b.std_error).abs() < 1e-3, "{} se {} vs {}", a.term, a.std_error, b.std_error);
    }
    // The treatment coefficient is the log odds ratio of the two algorithms' counts.
    let (Col::Num(y), Col::Str(x)) = (f.col("y").unwrap(), f.col("algorithm").unwrap()) else { unreachable!() };
    let log_odds = |a: &str| {
        let rows: Vec<f64> = y.iter().zip(x).filter(|(_, l)| l.as_deref() == Some(a)).map(|(v, _)| v.unwrap()).collect();
        let ok: f64 = rows.iter().sum();
        (ok / (rows.len() as f64 - ok)).ln()
    };
    let ik = plain.coefficients.iter().find(|c| c.term.contains("ikbirrt")).unwrap();
    assert!((ik.estimate - (log_odds("ikbirrt") - log_odds("gr-rrt"))).abs() < 1e-6, "{}", ik.estimate);
}

#[test]
fn the_random_intercept_test_drops_a_null_variance_and_keeps_a_real_one() {
    use reachgrasp::analysis::fit::random_intercept_test;
    // No group effect: the variance sits at 0, LR = 0, p = 1.
    let t = random_intercept_test(&identical_groups(), &request("y ~ algorithm + (1 | g)")).unwrap();
    assert_eq!((t.group.as_str(), t.lr, t.p_value), ("g", 0.0, 1.0));
    // Groups 0–2 succeed almost always, 3–5 almost never: a large, significant variance.
    let mut f = Frame::new(Path::new("synthetic.csv"));
    let (mut y, mut x, mut g) = (Vec::new(), Vec::new(), Vec::new());
    for grp in 0..6 {
        for i in 0..40 {
            let p_ok = if grp < 3 { i % 10 != 0 } else { i % 10 == 0 };
            y.push(Some(p_ok as u8 as f64));
            x.push(Some(if i % 2 == 0 { "gr-rrt" } else { "ikbirrt" }.to_string()));
            g.push(Some(format!("{grp}")));
        }
    }
    f.insert("y", Col::Num(y));
    f.insert("algorithm", Col::Str(x));
    f.insert("g", Col::Str(g));
    let t = random_intercept_test(&f, &request("y ~ algorithm + (1 | g)")).unwrap();
    assert!(t.lr > 50.0 && t.p_value < 1e-10, "{t:?}");
    // LR is twice the log-likelihood gain, p half the χ²₁ tail (the boundary correction).
    assert!((t.lr - 2.0 * (t.log_likelihood_mixed - t.log_likelihood_glm)).abs() < 1e-9, "{t:?}");
    let tail = statrs::distribution::ContinuousCDF::sf(&statrs::distribution::ChiSquared::new(1.0).unwrap(), t.lr);
    assert!((t.p_value - 0.5 * tail).abs() < 1e-15);
    // A formula without a random term is bad input.
    assert!(random_intercept_test(&f, &request("y ~ algorithm")).is_err());
}

#[test]
fn headline_table_sets_our_rates_beside_the_thesis() {
    let mut f = Frame::new(Path::new("runs.parquet"));
    f.insert("algorithm", Col::Str(["gr-rrt", "gr-rrt", "ikbirrt", "ikbirrt"].map(|s| Some(s.to_string())).to_vec()));
    f.insert("success", Col::Num(vec![Some(1.0), Some(1.0), Some(1.0), Some(0.0)]));
    f.insert("grasp_success", Col::Num(vec![Some(1.0), Some(0.0), Some(0.0), Some(0.0)]));
    f.insert("planning_time_s", Col::Num(vec![Some(0.2), Some(0.4), Some(1.0), Some(2.0)]));
    let h = HeadlineSpec {
        title: "t".into(),
        source: "s".into(),
        thesis: vec![
            ThesisHeadline { algorithm: "gr-rrt".into(), label: "GR-RRT".into(), path_success: 1.0, grasp_success: 0.855, planning_time_s: 1.656 },
            ThesisHeadline { algorithm: "ikbirrt".into(), label: "IKBiRRT".into(), path_success: 1.0, grasp_success: 0.006, planning_time_s: 1.569 },
        ],
        thesis_file: None,
    };
    let t = headline_table(&f, &h).unwrap();
    // Times in milliseconds (three significant figures), then each algorithm's time over the
    // first one's, ours and the thesis's.
    assert_eq!(t.rows[0][1..].to_vec(), ["2", "100.0 %", "100.0 %", "50.0 %", "85.5 %", "300", "1656", "1.00", "1.00"]);
    assert_eq!(t.rows[1][1..].to_vec(), ["2", "50.0 %", "100.0 %", "0.0 %", "0.6 %", "1500", "1569", "5.00", "0.95"]);
    assert_eq!(t.header[8], "Time / GR-RRT's");
    assert_eq!(t.rows.len(), 2);
    assert!(!t.notes.iter().any(|n| n.starts_with("Not in the thesis")));
    // A planner the thesis does not have (one's own beside them) is listed after its
    // planners, with no thesis figures, and named in a note.
    f.insert("algorithm", Col::Str(["gr-rrt", "own", "ikbirrt", "ikbirrt"].map(|s| Some(s.to_string())).to_vec()));
    let t = headline_table(&f, &h).unwrap();
    assert_eq!(t.rows.iter().map(|r| r[0].as_str()).collect::<Vec<_>>(), ["GR-RRT (gr-rrt)", "IKBiRRT (ikbirrt)", "own"]);
    assert_eq!(t.rows[2][1..].to_vec(), ["1", "100.0 %", "—", "0.0 %", "—", "400", "—", "2.00", "—"]);
    assert_eq!(t.notes.last().map(String::as_str), Some("Not in the thesis (—): own."));
    use reachgrasp::report::run::significant;
    assert_eq!([significant(0.482), significant(0.00123), significant(15.66), significant(0.0)], ["0.482", "0.00123", "15.7", "0"]);
}

#[test]
fn box_statistics_follow_r_quantile_type_7_and_tukey_whiskers() {
    let v: Vec<f64> = (1..=9).map(f64::from).chain([100.0]).collect();
    let b = BoxStats::of(&v).unwrap();
    // R: quantile(c(1:9, 100)) = 1, 3.25, 5.5, 7.75, 100.
    assert!((b.q1 - 3.25).abs() < 1e-12 && (b.median - 5.5).abs() < 1e-12 && (b.q3 - 7.75).abs() < 1e-12, "{b:?}");
    assert_eq!((b.whisker_lo, b.whisker_hi), (1.0, 9.0), "100 lies beyond q3 + 1.5 IQR");
    assert!(BoxStats::of(&[]).is_none());
}

#[test]
fn beside_table_sets_a_study_beside_another_per_algorithm_and_mapped_object() {
    use reachgrasp::report::run::beside_table;
    use reachgrasp::report::spec::BesideSpec;
    let frame = |obj: &str, ok: [f64; 4], grasp: [f64; 4], time: [f64; 4]| {
        let mut f = Frame::new(Path::new("runs.parquet"));
        f.insert("algorithm", Col::Str(["gr-rrt", "gr-rrt", "gr-rrt", "ikbirrt"].map(|s| Some(s.to_string())).to_vec()));
        f.insert("object", Col::Str([obj; 4].map(|s| Some(s.to_string())).to_vec()));
        f.insert("success", Col::Num(ok.map(Some).to_vec()));
        f.insert("grasp_success", Col::Num(grasp.map(Some).to_vec()));
        f.insert("planning_time_s", Col::Num(time.map(Some).to_vec()));
        f.insert("iterations", Col::Num(vec![Some(3.0), Some(5.0), Some(100.0), Some(8.0)]));
        f.insert("nd_e", Col::Num(vec![Some(0.1), Some(0.3), None, Some(0.0)]));
        f
    };
    let panda = frame("mug-franka", [1.0, 1.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0], [0.001, 0.003, 0.5, 0.002]);
    let up6 = frame("mug", [1.0; 4], [1.0, 1.0, 0.0, 0.0], [0.01, 0.02, 0.03, 0.04]);
    let b = BesideSpec {
        title: "t".into(),
        study: "home-env".into(),
        label: "Panda".into(),
        other_label: "UP6".into(),
        objects: [("mug-franka".to_string(), "mug".to_string())].into(),
        filters: vec![],
    };
    let t = beside_table(&panda, &up6, &b).unwrap();
    assert_eq!(t.header[3..5].to_vec(), ["Path success: Panda", "UP6"]);
    // GR-RRT: 2 of 3 solved beside 3 of 3; grasps 1 of 3 beside 2 of 3; the medians of the
    // solved plans only (the unsolved 0.5 s and 100 iterations left out).
    assert_eq!(t.rows[0], ["gr-rrt", "mug-franka / mug", "3 / 3", "66.7 %", "100.0 %", "33.3 %", "66.7 %", "2.00", "20.0", "4.00", "5.00", "0.200", "0.200"]);
    assert_eq!(t.rows[1][..9].to_vec(), ["ikbirrt", "mug-franka / mug", "1 / 1", "100.0 %", "100.0 %", "0.0 %", "0.0 %", "2.00", "40.0"]);
}
