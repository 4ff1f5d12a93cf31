//! Runs an analysis spec ([`super::spec`]): every descriptive table, two-sample test and
//! model of the file on a study's rows, in spec order; model selection is
//! [`crate::analysis::select`]'s backward elimination.

use std::collections::BTreeMap;
use std::path::Path;

use super::spec::{AnalysisSpec, BesideSpec, HeadlineSpec, ModelKind, SeparationRule, ThesisHeadline, TwoSampleSpec};
use crate::analysis::design::Contrasts;
use crate::analysis::fit::{fit_firth, fit_frame, prepare_frame, random_intercept_test, ModelRecord, ModelRequest};
use crate::analysis::formula::Formula;
use crate::analysis::frame::Frame;
use crate::analysis::glm::{Family, Link};
use crate::analysis::lm;
use crate::analysis::select;
use crate::analysis::tables::{self, Table};
use crate::analysis::twosample;
use crate::base::{Error, FitError, InputError, Result};

/// The significance level of the thesis's tests: a random intercept and a model term are
/// dropped above it.
pub const ALPHA: f64 = 0.05;

/// Everything an analysis produced.
pub struct AnalysisOutput {
    /// Tables in spec order.
    pub tables: Vec<Table>,
    /// Model records.
    pub models: Vec<ModelRecord>,
}

fn table_name(t: &str) -> String {
    format!("table_{}", t.replace([' ', '/'], "_"))
}

/// Runs every item of `spec` on `frame`.
pub fn run(spec: &AnalysisSpec, spec_path: &Path, base: &Frame) -> Result<AnalysisOutput> {
    let mut tables = Vec::new();
    let mut models = Vec::new();
    for d in &spec.descriptives {
        let f = base.apply_filters(&d.filters, spec_path, &format!("descriptives[{}].filters", d.table))?;
        let rows = tables::descriptives(&f, &d.response, &d.by)?;
        tables.push(tables::descriptive_table(&table_name(&d.table), &format!("Table {} - {}", d.table, d.title), &d.by, &rows));
    }
    for t in &spec.two_sample {
        let f = base.apply_filters(&t.filters, spec_path, &format!("two_sample[{}].filters", t.table))?;
        tables.push(two_sample_table(&f, t)?);
    }
    for m in &spec.models {
        let f = base.apply_filters(&m.filters, spec_path, &format!("models[{}].filters", m.table))?;
        let family = m.family.unwrap_or(Family::Gaussian);
        let mut coding = spec.coding();
        coding.reference.extend(m.reference.iter().map(|(k, v)| (k.clone(), v.clone())));
        let mut req =
            ModelRequest { formula: m.formula.clone(), family, link: m.link, filters: vec![], coding, contrasts: Contrasts::Treatment, n_agq: m.n_agq };
        let title = format!("Table {} - {}", m.table, m.title);
        match m.kind {
            ModelKind::Anova => {
                let (_, d) = prepare_frame(&f, &req, Contrasts::Sum, &format!("models[{}].formula", m.table))?;
                let fit = lm::ols(&d).map_err(|e| InputError::new(spec_path, format!("models[{}]", m.table), e.to_string()))?;
                let rows = lm::anova_type3(&d, &fit);
                tables.push(tables::anova_table(&table_name(&m.table), &title, &rows));
                let emm = if m.emm.is_empty() {
                    None
                } else {
                    Some(
                        lm::marginal_means(&d, &fit, &m.emm, Contrasts::Sum)
                            .map_err(|f| InputError::new(spec_path, format!("models[{}].emm", m.table), format!("`{f}` is not a factor of the model")))?,
                    )
                };
                if let (Some(e), Some(t)) = (&emm, &m.emm_table) {
                    let et = m.emm_title.clone().unwrap_or_else(|| format!("Estimated marginal means of {}", m.title));
                    tables.push(tables::emm_table(&table_name(t), &format!("Table {t} - {et}"), e));
                }
                models.push(ModelRecord {
                    table: m.table.clone(),
                    title: m.title.clone(),
                    stage: "anova".into(),
                    report: None,
                    anova: Some(rows),
                    emm,
                    error: None,
                    random_test: None,
                });
            }
            ModelKind::Glm => {
                let mut formula = Formula::parse(&m.formula, spec_path, &format!("models[{}].formula", m.table))?;
                // The thesis dropped a random intercept whose variance was not significant.
                let random_test = match (m.test_random, &formula.random_intercept) {
                    (true, Some(_)) => {
                        req.formula = formula.to_r();
                        match random_intercept_test(&f, &req) {
                            Ok(t) => {
                                if t.p_value > ALPHA {
                                    formula.random_intercept = None;
                                }
                                Some(t)
                            }
                            // A model the data separate cannot be tested either: the fits
                            // below meet the same separation and record it (or refit by
                            // Firth's likelihood where the spec says so), as a result of this
                            // model, so the spec's other models are still fitted.
                            Err(Error::Fit { source: FitError::Separation | FitError::NotConverged(_), .. }) => None,
                            Err(e) => return Err(e),
                        }
                    }
                    _ => None,
                };
                let test_note = random_test.as_ref().map(|t| {
                    format!(
                        "Random intercept ({}) {}: LR = {:.3}, p = {:.3} (boundary-corrected, ½ χ²₁)",
                        t.group,
                        if t.p_value > ALPHA { "dropped, not significant" } else { "kept" },
                        t.lr,
                        t.p_value
                    )
                });
                // A separated binomial model is refitted by Firth's likelihood when the spec
                // says so, and every later step of its elimination with it.
                let mut firth = false;
                let elimination = select::backward_eliminate(formula, m.eliminate.then_some(ALPHA), |fm| {
                    let req = ModelRequest { formula: fm.to_r(), ..req.clone() };
                    match if firth { fit_firth(&f, &req) } else { fit_frame(&f, &req) } {
                        Err(Error::Fit { source: FitError::Separation, .. }) if m.separation == Some(SeparationRule::Firth) => {
                            firth = true;
                            fit_firth(&f, &req)
                        }
                        other => other,
                    }
                });
                let fits = elimination.steps.len();
                for (i, step) in elimination.steps.into_iter().enumerate() {
                    let rep = step.report;
                    let is_final = step.dropped.is_none();
                    let stage = if i == 0 {
                        "full"
                    } else if is_final {
                        "final"
                    } else {
                        "step"
                    };
                    let ratio = rep.link != Link::Identity;
                    let mut notes = vec![format!("Model: {}; n = {}; AIC {:.3}", rep.formula, rep.n, rep.aic)];
                    if rep.method.as_deref() == Some("firth") {
                        notes.push(format!("Perfect separation of `{}`: fitted by Firth's penalised likelihood (fixed effects only, the random intercept dropped; p-values from penalised likelihood-ratio tests, intervals Wald's).", m.formula));
                    }
                    notes.extend(test_note.clone());
                    if let Some(re) = &rep.random_effects {
                        for r in re {
                            notes.push(format!(
                                "Random intercept ({}): variance {:.4}, {} groups; {} (nAGQ = {})",
                                r.group,
                                r.variance,
                                r.n_groups,
                                rep.method.clone().unwrap_or_default(),
                                rep.n_agq.unwrap_or(1)
                            ));
                        }
                    }
                    // The final model is the thesis's table; the full one is kept beside it.
                    if is_final {
                        tables.push(tables::coefficient_table(&table_name(&m.table), &title, &rep.coefficients, ratio, notes));
                    } else if i == 0 {
                        tables.push(tables::coefficient_table(
                            &format!("{}_full", table_name(&m.table)),
                            &format!("{title} (full model)"),
                            &rep.coefficients,
                            ratio,
                            notes,
                        ));
                    }
                    models.push(ModelRecord {
                        table: m.table.clone(),
                        title: m.title.clone(),
                        stage: stage.into(),
                        report: Some(rep),
                        anova: None,
                        emm: None,
                        error: None,
                        random_test: random_test.clone(),
                    });
                }
                match elimination.error {
                    None => {}
                    // Separation or non-convergence: a result, recorded, not an abort.
                    Some(Error::Fit { source: e @ (FitError::Separation | FitError::NotConverged(_)), .. }) => {
                        models.push(ModelRecord {
                            table: m.table.clone(),
                            title: m.title.clone(),
                            stage: if fits == 0 { "full" } else { "step" }.into(),
                            report: None,
                            anova: None,
                            emm: None,
                            error: Some(e.to_string()),
                            random_test: random_test.clone(),
                        });
                        tables.push(Table {
                            name: table_name(&m.table),
                            title: title.clone(),
                            header: vec!["Note".into()],
                            rows: vec![vec![format!("no estimates: {e}")]],
                            notes: vec![],
                        });
                    }
                    Some(e) => return Err(e),
                }
            }
        }
    }
    Ok(AnalysisOutput { tables, models })
}

/// Our headline figures by algorithm (each row one plan) beside the thesis's.
pub fn headline_table(f: &Frame, h: &HeadlineSpec) -> Result<Table, InputError> {
    let alg = f.col("algorithm")?;
    let (ok, grasp, time) = (f.num("success")?, f.num("grasp_success")?, f.num("planning_time_s")?);
    let mut rows = Vec::new();
    let mut reference: Option<(f64, f64)> = None;
    // Every planner of the rows is listed: the thesis's first, in its order, then the others
    // (a planner of one's own beside them) by their first row, with no thesis figures.
    let mut others: Vec<String> = Vec::new();
    for i in 0..f.len() {
        if let Some(a) = alg.label(i) {
            if !h.thesis.iter().any(|t| t.algorithm == a) && !others.contains(&a) {
                others.push(a);
            }
        }
    }
    let unpublished =
        |a: &String| ThesisHeadline { algorithm: a.clone(), label: a.clone(), path_success: f64::NAN, grasp_success: f64::NAN, planning_time_s: f64::NAN };
    let listed: Vec<ThesisHeadline> = h.thesis.iter().cloned().chain(others.iter().map(unpublished)).collect();
    for t in &listed {
        let idx: Vec<usize> = (0..f.len()).filter(|&i| alg.label(i).as_deref() == Some(t.algorithm.as_str())).collect();
        let mean = |v: &[Option<f64>]| {
            let xs: Vec<f64> = idx.iter().filter_map(|&i| v[i]).collect();
            if xs.is_empty() {
                f64::NAN
            } else {
                xs.iter().sum::<f64>() / xs.len() as f64
            }
        };
        let (ours_s, thesis_s) = (mean(time), t.planning_time_s);
        // Times compare machines (thesis: MATLAB on an i7-3770K); the ratio to the first
        // algorithm's compares the algorithms, on each side.
        let (r_ours, r_thesis) = *reference.get_or_insert((ours_s, thesis_s));
        let thesis = |v: f64, text: String| if v.is_nan() { "—".to_string() } else { text };
        rows.push(vec![
            if t.label == t.algorithm { t.algorithm.clone() } else { format!("{} ({})", t.label, t.algorithm) },
            idx.len().to_string(),
            format!("{:.1} %", 100.0 * mean(ok)),
            thesis(t.path_success, format!("{:.1} %", 100.0 * t.path_success)),
            format!("{:.1} %", 100.0 * mean(grasp)),
            thesis(t.grasp_success, format!("{:.1} %", 100.0 * t.grasp_success)),
            significant(1e3 * ours_s),
            thesis(thesis_s, significant(1e3 * thesis_s)),
            format!("{:.2}", ours_s / r_ours),
            thesis(thesis_s, format!("{:.2}", thesis_s / r_thesis)),
        ]);
    }
    let first = h.thesis.first().map(|t| t.label.clone()).unwrap_or_default();
    Ok(Table {
        name: "headlines".into(),
        title: h.title.clone(),
        header: vec![
            "Algorithm".into(),
            "Plans".into(),
            "Path success".into(),
            "Thesis".into(),
            "Grasp success".into(),
            "Thesis".into(),
            "Mean planning time [ms]".into(),
            "Thesis [ms]".into(),
            format!("Time / {first}'s"),
            "Thesis".into(),
        ],
        rows,
        notes: vec![
            format!("Thesis values: {}", h.source),
            "Planning times are not comparable across machines and implementations (thesis: MATLAB, i7-3770K); the time ratios between algorithms are.".into(),
        ]
        .into_iter()
        .chain((!others.is_empty()).then(|| format!("Not in the thesis (—): {}.", others.join(", "))))
        .collect(),
    })
}

/// `[beside]`: per algorithm and object of `this`, its path and grasp success, median planning
/// time, median iterations and mean ND_e (of the solved plans) beside `other`'s for the object
/// it stands for.
pub fn beside_table(this: &Frame, other: &Frame, b: &BesideSpec) -> Result<Table, InputError> {
    use crate::base::stats::{mean, median};
    struct Cols<'a> {
        alg: &'a crate::analysis::frame::Col,
        obj: &'a crate::analysis::frame::Col,
        ok: &'a [Option<f64>],
        grasp: &'a [Option<f64>],
        time: &'a [Option<f64>],
        iters: &'a [Option<f64>],
        nd: &'a [Option<f64>],
    }
    fn cols(f: &Frame) -> Result<Cols<'_>, InputError> {
        Ok(Cols {
            alg: f.col("algorithm")?,
            obj: f.col("object")?,
            ok: f.num("success")?,
            grasp: f.num("grasp_success")?,
            time: f.num("planning_time_s")?,
            iters: f.num("iterations")?,
            nd: f.num("nd_e")?,
        })
    }
    let (a, o) = (cols(this)?, cols(other)?);
    // The figures of one cell: plans, path success, grasp success, median planning time [ms],
    // median iterations, mean ND_e of the solved.
    let cell = |c: &Cols, n: usize, alg: &str, obj: &str| -> [f64; 6] {
        let idx: Vec<usize> = (0..n).filter(|&i| c.alg.label(i).as_deref() == Some(alg) && c.obj.label(i).as_deref() == Some(obj)).collect();
        let solved: Vec<usize> = idx.iter().copied().filter(|&i| c.ok[i] == Some(1.0)).collect();
        let of = |v: &[Option<f64>], rows: &[usize]| -> Vec<f64> { rows.iter().filter_map(|&i| v[i]).collect() };
        [
            idx.len() as f64,
            mean(&of(c.ok, &idx)),
            mean(&of(c.grasp, &idx)),
            1e3 * median(&of(c.time, &solved)),
            median(&of(c.iters, &solved)),
            mean(&of(c.nd, &solved)),
        ]
    };
    let mut algs: Vec<String> = Vec::new();
    let mut objs: Vec<String> = Vec::new();
    for i in 0..this.len() {
        for (v, list) in [(a.alg.label(i), &mut algs), (a.obj.label(i), &mut objs)] {
            if let Some(v) = v.filter(|v| !list.contains(v)) {
                list.push(v);
            }
        }
    }
    let pct = |x: f64| if x.is_finite() { format!("{:.1} %", 100.0 * x) } else { "—".into() };
    let mut rows = Vec::new();
    for alg in &algs {
        for obj in &objs {
            let theirs = b.objects.get(obj).unwrap_or(obj);
            let (x, y) = (cell(&a, this.len(), alg, obj), cell(&o, other.len(), alg, theirs));
            rows.push(vec![
                alg.clone(),
                format!("{obj} / {theirs}"),
                format!("{} / {}", x[0], y[0]),
                pct(x[1]),
                pct(y[1]),
                pct(x[2]),
                pct(y[2]),
                significant(x[3]),
                significant(y[3]),
                significant(x[4]),
                significant(y[4]),
                significant(x[5]),
                significant(y[5]),
            ]);
        }
    }
    let (l, r) = (&b.label, &b.other_label);
    let header = ["Algorithm".to_string(), "Object".into(), "Plans".into()]
        .into_iter()
        .chain(
            ["Path success", "Grasp success", "Median planning time [ms]", "Median iterations", "Mean ND_e"]
                .iter()
                .flat_map(|m| [format!("{m}: {l}"), r.clone()]),
        )
        .collect();
    Ok(Table {
        name: "beside".into(),
        title: b.title.clone(),
        header,
        rows,
        notes: vec![format!("{r}: study `{}` of ours; the times and iterations are of the solved plans, ND_e their mean.", b.study)],
    })
}

/// Three significant figures (no value prints as 0.000): 1656, 15.7, 0.482, 0.00123.
pub fn significant(x: f64) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.digits$}")
}

fn two_sample_table(f: &Frame, t: &TwoSampleSpec) -> Result<Table, InputError> {
    let y = f.num(&t.response)?;
    let g = f.col(&t.by)?;
    let mut groups: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for (i, v) in y.iter().enumerate() {
        if let (Some(v), Some(l)) = (v, g.label(i)) {
            groups.entry(l).or_default().push(*v);
        }
    }
    if groups.len() != 2 {
        return Err(InputError::new(&f.source, &t.by, format!("needs exactly two groups, found {}", groups.len())));
    }
    let gs: Vec<(&String, &Vec<f64>)> = groups.iter().collect();
    let (a, b) = (gs[0].1, gs[1].1);
    let lev = twosample::levene(&[a, b], twosample::LeveneCenter::Mean);
    let student = twosample::t_test(a, b, true);
    let welch = twosample::t_test(a, b, false);
    let row = |label: &str, lev: Option<&twosample::Levene>, tt: &Option<twosample::TTest>| {
        let Some(tt) = tt else {
            return vec![
                label.to_string(),
                lev.map_or(String::new(), |l| format!("{:.3}", l.f)),
                "undefined: no variance in either group".into(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
            ];
        };
        vec![
            label.to_string(),
            lev.map_or(String::new(), |l| format!("{:.3}{}", l.f, crate::analysis::fit::stars(l.p_value))),
            format!("{:.3}", tt.t),
            format!("{:.3}", tt.df),
            format!("{:.3e}", tt.p_value),
            format!("{:.3} ({:.3}){}", tt.mean_difference, tt.std_error, crate::analysis::fit::stars(tt.p_value)),
            format!("{:.3}", tt.ci_low),
            format!("{:.3}", tt.ci_high),
        ]
    };
    Ok(Table {
        name: table_name(&t.table),
        title: format!("Table {} - {}", t.table, t.title),
        header: ["", "Levene's F", "t", "df", "p", "Mean Difference (Std. Error)", "95% CI Lower", "95% CI Upper"].map(String::from).to_vec(),
        rows: vec![row("Equal variances assumed", lev.as_ref(), &student), row("Equal variances not assumed", None, &welch)],
        notes: vec![format!("{} minus {}; Levene's test centred on the mean (as SPSS).", gs[0].0, gs[1].0), tables::STARS_NOTE.into()],
    })
}
