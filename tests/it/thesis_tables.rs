//! The thesis's tables as data (experiments/thesis/): every table loads and matches its
//! index, and the headline figures the analysis specs compare against are the ones the
//! tables' coefficients give.

use std::path::Path;

use reachgrasp::analysis::thesis::{load_tables, ThesisTable};

fn tables() -> Vec<ThesisTable> {
    load_tables(&Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/thesis")).expect("the thesis tables load")
}

fn table(all: &[ThesisTable], n: u32) -> &ThesisTable {
    all.iter().find(|t| t.entry.number == n).expect("table present")
}

fn logistic(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// The thesis headline value of `algorithm`'s `field` for a study, as its analysis spec reads it.
fn headline(spec: &str, algorithm: &str, field: &str) -> f64 {
    let spec = reachgrasp::report::spec::AnalysisSpec::read(&Path::new(env!("CARGO_MANIFEST_DIR")).join("analysis").join(spec)).unwrap();
    let h = spec.headlines.expect("the spec has headlines");
    let row = h.thesis.iter().find(|r| r.algorithm == algorithm).unwrap();
    match field {
        "grasp_success" => row.grasp_success,
        "planning_time_s" => row.planning_time_s,
        _ => row.path_success,
    }
}

#[test]
fn nineteen_tables_load_with_their_index() {
    let all = tables();
    assert_eq!(all.iter().map(|t| t.entry.number).collect::<Vec<_>>(), (1..=19).collect::<Vec<_>>());
    for t in &all {
        let w = t.cells[0].len();
        assert!(t.cells.iter().all(|r| r.len() == w), "table {} has ragged rows", t.entry.number);
        assert!(["home-env", "smoothing-study", "apple-harvest"].contains(&t.entry.study.as_str()));
    }
    // Spot checks against the thesis's pages: Table 4's N and means, Table 16's DH row 3.
    let t4 = table(&all, 4);
    assert_eq!(t4.cells[2][1..5], ["Goal-Biased", "220", ".93", ".253"]);
    assert_eq!(table(&all, 16).row("3").unwrap()[1..4], ["60", "$-\\pi/2$", "0"]);
}

#[test]
fn home_headlines_are_what_tables_1_and_2_give() {
    let all = tables();
    let (t1, t2) = (table(&all, 1), table(&all, 2));
    let b0 = t1.coef("Intercept").unwrap().estimate;
    let gr = t1.coef("Algorithm = GR-RRT").unwrap();
    assert_eq!((b0, gr.estimate, gr.se, gr.stars), (-5.116, 6.890, Some(0.418), 3));
    assert!((logistic(b0) - headline("home-env.toml", "ikbirrt", "grasp_success")).abs() < 5e-4);
    assert!((logistic(b0 + gr.estimate) - headline("home-env.toml", "gr-rrt", "grasp_success")).abs() < 5e-4);
    // Mean planning time over mug and pan, from the gamma GLM's log-link coefficients.
    let c = |l: &str| t2.coef(l).unwrap().estimate;
    let (i, g, p, gp) = (c("Intercept [sec.]"), c("Algorithm = GR-RRT"), c("Object = Pan"), c("[Algorithm = GR-RRT] * [Object=Pan]"));
    let ik = (i.exp() + (i + p).exp()) / 2.0;
    let grt = ((i + g).exp() + (i + g + p + gp).exp()) / 2.0;
    assert!((ik - headline("home-env.toml", "ikbirrt", "planning_time_s")).abs() < 5e-3, "{ik}");
    assert!((grt - headline("home-env.toml", "gr-rrt", "planning_time_s")).abs() < 5e-3, "{grt}");
}

#[test]
fn apple_headlines_are_what_tables_17_and_18_give() {
    let all = tables();
    let (t17, t18) = (table(&all, 17), table(&all, 18));
    let c17 = |l: &str| t17.coef(l).unwrap().estimate;
    let b0 = c17("Intercept");
    for (alg, term) in [
        ("gr-rrt", None),
        ("ikbirrt-bounded", Some("Algorithm= <i>IKBiRRT</i> _{Bounded}")),
        ("ikbirrt-bounding", Some("Algorithm= <i>IKBiRRT</i> _{Bounding}")),
    ] {
        let p = logistic(b0 + term.map_or(0.0, c17));
        assert!((p - headline("apple-harvest.toml", alg, "grasp_success")).abs() < 5e-4, "{alg}: {p}");
    }
    // Mean over the three reachability levels (level 3, the difficult one, is the reference).
    let c18 = |l: &str| t18.coef(l).unwrap().estimate;
    let level = (c18("Intercept [sec.]").exp() / 3.0) * (1.0 + c18("Level=1").exp() + c18("Level=2").exp());
    for (alg, term) in
        [("gr-rrt", None), ("ikbirrt-bounded", Some("Algorithm= $IKBiRRT _{Bounded}$")), ("ikbirrt-bounding", Some("Algorithm= $IKBiRRT _{Bounding}$"))]
    {
        let t = level * term.map_or(0.0, c18).exp();
        assert!((t - headline("apple-harvest.toml", alg, "planning_time_s")).abs() < 0.02, "{alg}: {t}");
    }
}

#[test]
fn the_seventeen_findings_read_and_every_check_has_a_rule() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/thesis/findings.toml");
    let f = reachgrasp::report::findings::read_findings(&path).expect("findings.toml is valid");
    assert_eq!(f.findings.iter().map(|x| x.id.clone()).collect::<Vec<_>>(), (1..=17).map(|i| format!("F{i}")).collect::<Vec<_>>());
    assert!(f.findings.iter().all(|x| !x.checks.is_empty()));
    // With no results at all, every finding is "not run", never a verdict without data. The
    // grasp models come from the model cache, which `REACHGRASP_MODEL_CACHE` may keep outside
    // the tree (with its models in it, the findings that read only models are judged).
    let empty = reachgrasp::Layout::new(std::env::temp_dir().join("reachgrasp-no-results-here"));
    let judged = reachgrasp::report::findings::judge(&empty, &f);
    let outside_cache = std::env::var_os("REACHGRASP_MODEL_CACHE").is_some_and(|d| !d.is_empty());
    let mut not_run = 0;
    for j in &judged {
        let models_only = j.finding.checks.iter().all(|c| c.study.is_none());
        if outside_cache && models_only {
            continue;
        }
        assert_eq!(j.verdict, reachgrasp::report::findings::Verdict::NotRun, "{} without results", j.finding.id);
        not_run += 1;
    }
    assert!(not_run >= 15, "{not_run} findings checked");
}

#[test]
fn checks_whose_thesis_number_a_choice_was_calibrated_to_say_so() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let f = reachgrasp::report::findings::read_findings(&root.join("experiments/thesis/findings.toml")).unwrap();
    // The choices documented as calibrated on a thesis number, and the checks that read it:
    // the iteration limit on goal-biased RRT's 93 %, the home compositions on the IsLOS
    // figures, the apple's friction on Table 17's rates (and so its odds ratios), the apple's
    // lattice on its map size.
    let want = [
        ("F1", "goal-biased RRT success rate", "Iteration limit"),
        ("F9", "IsLOS rate", "Home scene"),
        ("F9", "environment 1: every path line of sight", "Home scene"),
        ("F9", "environment 3: every path line of sight", "Home scene"),
        ("F13", "odds ratio GR-RRT / IKBiRRT|Bounded", "Apple"),
        ("F13", "odds ratio GR-RRT / IKBiRRT|Bounding", "Apple"),
        ("F16", "apple map size", "Apple map"),
    ];
    let recon = std::fs::read_to_string(root.join("docs/RECONSTRUCTION.md")).unwrap();
    let rows: Vec<&str> = recon.lines().filter_map(|l| l.strip_prefix("| ")).filter_map(|l| l.split(" | ").next()).collect();
    let mut labelled = Vec::new();
    for fd in &f.findings {
        for c in &fd.checks {
            if let Some(choice) = &c.calibrated_by {
                assert!(rows.contains(&choice.as_str()), "{}: `{}` names no docs/RECONSTRUCTION.md row `{choice}`", fd.id, c.label);
                labelled.push((fd.id.as_str(), c.label.as_str(), choice.as_str()));
            }
        }
    }
    for w in want {
        assert!(labelled.contains(&w), "{} `{}` is calibrated on {} and must say so (calibrated_by)", w.0, w.1, w.2);
    }
    assert_eq!(labelled.len(), want.len(), "a new calibrated check joins the list above: {labelled:?}");
}

#[test]
fn the_errata_hold_on_the_printed_numbers() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/thesis");
    let errata = reachgrasp::analysis::thesis::load_errata(&dir).unwrap();
    assert_eq!(errata.iter().map(|e| e.table).collect::<Vec<_>>(), [13, 6, 1, 19]);
    let all = tables();
    // Table 13: swapping the interaction rows reproduces Table 7's Bi-Directional means;
    // as printed they do not.
    let (t7, t13) = (table(&all, 7), table(&all, 13));
    let c = |l: &str| t13.coef(l).unwrap().estimate;
    let (b0, l2, l3, bi) = (c("Intercept [sec.]"), c("Level = 2"), c("Level = 3"), c("Algorithm = Bi-Directional"));
    let (i2, i3) = (c("[Level = 2] * [Algorithm = GR-RRT]"), c("[Level = 3] * [Algorithm = GR-RRT]"));
    let mean = |r: usize| reachgrasp::analysis::thesis::number(&t7.cells[r][2]).unwrap();
    assert!(((b0 + l2 + bi + i3).exp() - mean(5)).abs() < 0.002, "level 2 with level 3's row");
    assert!(((b0 + l3 + bi + i2).exp() - mean(7)).abs() < 0.002, "level 3 with level 2's row");
    assert!(((b0 + l2 + bi + i2).exp() - mean(5)).abs() > 0.5, "as printed, level 2 is off");
    assert!(((b0 + bi).exp() - mean(3)).abs() < 0.002 && ((b0 + l3).exp() - mean(6)).abs() < 0.05);
    // Table 6: the Bi-Directional + Triple block's Total exceeds each of its level means.
    let t6 = table(&all, 6);
    let block: Vec<f64> = t6
        .cells
        .iter()
        .skip_while(|r| !r[0].contains("Bi-Directional RRT + Triple"))
        .take(4)
        .map(|r| reachgrasp::analysis::thesis::number(&r[2]).unwrap())
        .collect();
    assert!(block[3] > block[0] && block[3] > block[1] && block[3] > block[2], "{block:?}");
    // Table 1: exp(6.890) and its CI are the printed numbers, as multipliers (read as printed).
    let t1 = table(&all, 1);
    let row = t1.row("Algorithm = GR-RRT").unwrap();
    let printed: Vec<f64> = row[2..5].iter().map(|c| reachgrasp::analysis::thesis::number(c).unwrap()).collect();
    let (b, se) = (6.890f64, 0.418);
    assert!(
        (b.exp() - printed[1]).abs() / printed[1] < 0.002
            && ((b - 1.96 * se).exp() - printed[0]).abs() < 0.5
            && ((b + 1.96 * se).exp() - printed[2]).abs() < 3.0
    );
    // Table 19: the Bounded row's lower bound should be exp(0.040 - 1.96 · 0.048), not 97.74 %.
    let t19 = table(&all, 19);
    let bounded = t19.cells.iter().find(|r| r[0].contains("Bounded") && !r[0].contains("Level")).unwrap();
    let printed_lo = reachgrasp::analysis::thesis::number(&bounded[2]).unwrap() / 100.0;
    let printed_hi = reachgrasp::analysis::thesis::number(&bounded[4]).unwrap() / 100.0;
    assert!(((0.040f64 + 1.96 * 0.048).exp() - printed_hi).abs() < 0.002, "the upper bound is right");
    assert!(((0.040f64 - 1.96 * 0.048).exp() - 0.947).abs() < 0.001 && (printed_lo - 0.947).abs() > 0.02, "the lower bound is not");
}

fn findings() -> reachgrasp::report::findings::FindingsFile {
    reachgrasp::report::findings::read_findings(&Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/thesis/findings.toml")).unwrap()
}

/// The check of finding `id` whose label starts with `label`.
fn finding_check<'a>(f: &'a reachgrasp::report::findings::FindingsFile, id: &str, label: &str) -> &'a reachgrasp::report::findings::Check {
    let fd = f.findings.iter().find(|x| x.id == id).unwrap();
    fd.checks.iter().find(|c| c.label.starts_with(label)).unwrap_or_else(|| panic!("{id}: no check `{label}`"))
}

#[test]
fn every_judged_check_names_where_its_band_comes_from() {
    let f = findings();
    let numbers: Vec<u32> = tables().iter().map(|t| t.entry.number).collect();
    let mut ours = Vec::new();
    for fd in &f.findings {
        for c in fd.checks.iter().filter(|c| c.judged) {
            let source = c.band_source.as_deref().unwrap_or_else(|| panic!("{} `{}` names no band_source", fd.id, c.label));
            if c.band_is_ours() {
                let why = source.strip_prefix("ours: ").unwrap_or_else(|| panic!("{}: `{source}` reads `ours: <why>`", fd.id));
                assert!(why.len() >= 10, "{} `{}`: ours, and why: `{source}`", fd.id, c.label);
                ours.push(fd.id.as_str());
            } else {
                // A citation: the table (one the transcriptions hold) or the text line.
                let table = source.strip_prefix("Table ").and_then(|r| r.split(|ch: char| !ch.is_ascii_digit()).next()).and_then(|n| n.parse::<u32>().ok());
                assert!(
                    table.is_some_and(|n| numbers.contains(&n)) || source.starts_with("line ") || source.starts_with("Appendix"),
                    "{} `{}`: `{source}` cites no table, line or appendix",
                    fd.id,
                    c.label
                );
            }
        }
    }
    // The bands the thesis prints no interval for: F2's trend and F5's map 6 (directions),
    // the 100 % rates without an N (F6, F12), the IsLOS rate and mean ND (F9, F10), counts
    // (F11, F16 but its one region) and chapter 5's hypotheses (F17).
    ours.dedup();
    assert_eq!(ours, ["F2", "F5", "F6", "F9", "F10", "F11", "F12", "F16", "F17"]);
}

#[test]
fn bands_from_the_thesis_are_the_intervals_its_tables_give() {
    let (all, f) = (tables(), findings());
    let num = |t: u32, r: usize, c: usize| reachgrasp::analysis::thesis::number(&table(&all, t).cells[r][c]).unwrap();
    let close = |a: f64, b: f64, what: &str| assert!((a - b).abs() < 1.5e-3, "{what}: {a} against {b}");
    let within = |id: &str, label: &str| finding_check(&f, id, label).within.unwrap_or_else(|| panic!("{id} `{label}` has no `within`"));
    // F1: Table 4's SD over √N, ± 1.96 SE; RRT-Connect's SD .000 gives a band of 1 alone.
    let se = num(4, 2, 4) / num(4, 2, 2).sqrt();
    close(finding_check(&f, "F1", "goal-biased").tolerance.unwrap(), 1.96 * se, "F1 goal-biased");
    assert_eq!((num(4, 3, 4), finding_check(&f, "F1", "RRT-Connect").tolerance), (0.0, Some(0.0)));
    // F2: Table 7's ratio of means, its interval by the delta method on the log ratio.
    for (level, row) in [(1, 2), (2, 4), (3, 6)] {
        let (m1, n1, s1) = (num(7, row, 2), num(7, row, 3), num(7, row, 4));
        let (m2, n2, s2) = (num(7, row + 1, 2), num(7, row + 1, 3), num(7, row + 1, 4));
        let (r, se) = (m1 / m2, ((s1 / m1).powi(2) / n1 + (s2 / m2).powi(2) / n2).sqrt());
        let [lo, hi] = within("F2", &format!("total planning time goal-biased / RRT-Connect, level {level}"));
        close(lo, r * (-1.96 * se).exp(), &format!("F2 level {level} low"));
        close(hi, r * (1.96 * se).exp(), &format!("F2 level {level} high"));
        assert!(hi / r - 1.0 < 0.36 && 1.0 - lo / r < 0.26, "about ± 26-30 %, not ± 50 %: {lo} {r} {hi}");
    }
    // F4: Table 9's classical / triple means, their SEs taken as independent.
    for level in 1..=3 {
        let (a, sa, b, sb) = (num(9, 2 + level, 2), num(9, 2 + level, 3), num(9, 5 + level, 2), num(9, 5 + level, 3));
        let (r, se) = (a / b, ((sa / a).powi(2) + (sb / b).powi(2)).sqrt());
        let [lo, hi] = within("F4", &format!("RRT-Connect, level {level}"));
        close(lo, r * (-1.96 * se).exp(), "F4 low");
        close(hi, r * (1.96 * se).exp(), "F4 high");
    }
    // F7: Table 1's b0 and b1 with their SEs; b0 + b1's SE as sqrt(se1² − se0²), at the
    // widest the printed SEs' rounding allows.
    let (b0, b1) = (table(&all, 1).coef("Intercept").unwrap(), table(&all, 1).coef("Algorithm = GR-RRT").unwrap());
    let (se0, se1) = (b0.se.unwrap(), b1.se.unwrap());
    let [lo, hi] = within("F7", "IKBiRRT");
    close(lo, logistic(b0.estimate - 1.96 * se0), "F7 b0 low");
    close(hi, logistic(b0.estimate + 1.96 * se0), "F7 b0 high");
    let se = ((se1 + 0.0005).powi(2) - (se0 - 0.0005).powi(2)).sqrt();
    let [lo, hi] = within("F7", "GR-RRT: predicted");
    close(lo, logistic(b0.estimate + b1.estimate - 1.96 * se), "F7 b0 + b1 low");
    close(hi, logistic(b0.estimate + b1.estimate + 1.96 * se), "F7 b0 + b1 high");
    assert!(hi - lo < 0.03, "about ± 0.01-0.02, not ± 0.05: [{lo}, {hi}]");
    let [lo, hi] = within("F7", "GR-RRT's coefficient");
    close(lo, b1.estimate - 1.96 * se1, "F7 b1 low");
    close(hi, b1.estimate + 1.96 * se1, "F7 b1 high");
    // F8 and F14: the printed intervals of exp(b).
    let printed = |t: u32, label: &str| {
        let r = table(&all, t).row(label).unwrap();
        [2, 3, 4].map(|c| reachgrasp::analysis::thesis::number(&r[c]).unwrap() / 100.0)
    };
    let [lo, _, hi] = printed(2, "[Algorithm = GR-RRT] * [Object=Pan]");
    let [wlo, whi] = within("F8", "planning-time ratio");
    close(wlo, lo, "F8 low");
    close(whi, hi, "F8 high");
    for (label, row) in [
        ("planning-time ratio IKBiRRT|Bounding", "Algorithm= $IKBiRRT _{Bounding}$"),
        ("planning-time ratio IKBiRRT|Bounded", "Algorithm= $IKBiRRT _{Bounded}$"),
    ] {
        let [lo, mid, hi] = printed(18, row);
        let c = finding_check(&f, "F14", label);
        let ([wlo, whi], t) = (c.within.unwrap(), c.thesis.unwrap());
        close(wlo, lo, label);
        close(whi, hi, label);
        close(t, mid, label);
    }
    // F13: ln OR ± 1.96 SE of Table 17.
    for (label, row) in [
        ("odds ratio GR-RRT / IKBiRRT|Bounded", "Algorithm= <i>IKBiRRT</i> _{Bounded}"),
        ("odds ratio GR-RRT / IKBiRRT|Bounding", "Algorithm= <i>IKBiRRT</i> _{Bounding}"),
    ] {
        let b = table(&all, 17).coef(row).unwrap();
        close(finding_check(&f, "F13", label).log_tolerance.unwrap(), 1.96 * b.se.unwrap(), label);
    }
    // F15: exp(b ± 1.96 SE) at level 1; at levels 2 and 3 the main effect plus the
    // interaction, whose SE in the saturated model is sqrt(se_i² − se_a²).
    let t19 = table(&all, 19);
    let row19 = |needle: &[&str]| {
        let r = t19.cells.iter().find(|r| needle.iter().all(|n| r[0].contains(n)) && (needle.len() > 1 || !r[0].contains("Level"))).unwrap();
        reachgrasp::analysis::thesis::Coef::parse(&r[1]).unwrap()
    };
    for alg in ["Bounded", "Bounding"] {
        let a = row19(&[alg]);
        let [lo, hi] = within("F15", &format!("level 1: path length IKBiRRT|{alg}"));
        close(lo, (a.estimate - 1.96 * a.se.unwrap()).exp(), "F15 level 1 low");
        close(hi, (a.estimate + 1.96 * a.se.unwrap()).exp(), "F15 level 1 high");
        for level in [2, 3] {
            let i = row19(&[&format!("[Level={level}]"), alg]);
            let (b, se) = (a.estimate + i.estimate, (i.se.unwrap().powi(2) - a.se.unwrap().powi(2)).sqrt());
            let [lo, hi] = within("F15", &format!("level {level}: path length IKBiRRT|{alg}"));
            close(lo, (b - 1.96 * se).exp(), &format!("F15 level {level} {alg} low"));
            close(hi, (b + 1.96 * se).exp(), &format!("F15 level {level} {alg} high"));
        }
    }
}

#[test]
fn f14_reads_exp_b_of_our_table_18_model_not_a_ratio_of_means() {
    use reachgrasp::report::findings::{judge, Kind, Verdict};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let f = findings();
    let f14 = f.findings.iter().find(|x| x.id == "F14").unwrap();
    let judged: Vec<_> = f14.checks.iter().filter(|c| c.judged).collect();
    assert_eq!(judged.len(), 2);
    for c in &judged {
        assert_eq!(
            (c.kind, c.study.as_deref(), c.table.as_deref(), c.transform.as_deref()),
            (Kind::Coef, Some("apple-harvest"), Some("18"), Some("exp")),
            "{}",
            c.label
        );
        assert!(c.terms.len() == 1 && c.terms[0].starts_with("algorithmikbirrt-"), "{:?}", c.terms);
    }
    // Our Table 18 is the planning-time model with the thesis's reference levels: GR-RRT and
    // the difficult level 3, against which Table 18's level rows are printed.
    let spec = std::fs::read_to_string(root.join("analysis/apple-harvest.toml")).unwrap();
    let spec: toml::Value = toml::from_str(&spec).unwrap();
    let m18 = spec["models"].as_array().unwrap().iter().find(|m| m["table"].as_str() == Some("18")).unwrap();
    assert!(m18["formula"].as_str().unwrap().starts_with("planning_time_s ~ level * algorithm"));
    assert_eq!((spec["reference"]["algorithm"].as_str(), m18["reference"]["level"].as_str()), (Some("gr-rrt"), Some("3")));
    // Judged on a fitted model alone (no rows: the pooled means are not run): the
    // coefficients decide, by the share of their normal sampling distribution (timing).
    let dir = std::env::temp_dir().join(format!("reachgrasp-f14-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("analysis")).unwrap();
    std::fs::create_dir_all(dir.join("results/apple-harvest/tables")).unwrap();
    std::fs::copy(root.join("analysis/apple-harvest.toml"), dir.join("analysis/apple-harvest.toml")).unwrap();
    let layout = reachgrasp::Layout::new(&dir);
    let verdicts = |bounding: f64, bounded: f64| {
        let coef = |term: &str, ratio: f64| serde_json::json!({"term": term, "estimate": ratio.ln(), "std_error": 0.03, "ci_low": ratio.ln() - 0.0588, "ci_high": ratio.ln() + 0.0588});
        let models = serde_json::json!([{"table": "18", "stage": "full", "error": null, "report": {"coefficients": [
            coef("algorithmikbirrt-bounding", bounding), coef("algorithmikbirrt-bounded", bounded)]}}]);
        std::fs::write(dir.join("results/apple-harvest/tables/models.json"), models.to_string()).unwrap();
        let one = reachgrasp::report::findings::FindingsFile { findings: vec![f14.clone()] };
        let j = judge(&layout, &one).remove(0);
        assert!(j.checks[0].timing && j.checks[1].timing, "a model of planning time is timing");
        (j.verdict, j.checks[0].verdict, j.checks[1].verdict, j.checks[0].shown.clone())
    };
    // The thesis's own numbers: reproduced.
    let (v, a, b, shown) = verdicts(0.8171, 0.9213);
    assert_eq!((v, a, b), (Verdict::Reproduced, Verdict::Reproduced, Verdict::Reproduced), "{shown}");
    assert!(shown.starts_with("0.817 [") && shown.ends_with("]; 100 % in band"), "{shown}");
    // Bounding no faster (exp(b) 1.08, as our pooled means say): not reproduced, the
    // finding partly.
    let (v, a, b, shown) = verdicts(1.08, 0.9213);
    assert_eq!((v, a, b), (Verdict::Partly, Verdict::NotReproduced, Verdict::Reproduced), "{shown}");
    // On the band's edge: half the distribution in it, undecided, and so is the finding.
    let (v, a, _, shown) = verdicts(0.9158, 0.9213);
    assert_eq!((v, a), (Verdict::Undecided, Verdict::Undecided), "{shown}");
    assert!(shown.contains("; 50 % in band"), "{shown}");
    let _ = std::fs::remove_dir_all(&dir);
}
