//! Per-study analysis specs (`analysis/<study>.toml`): which descriptives, two-sample tests
//! and models reproduce which thesis tables, with their filters, reference levels and
//! optional backward elimination; `run` fits them all and returns the tables and a JSON-able
//! record of every model.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::analysis::design::{Coding, Contrasts};
use crate::analysis::fit::{fit_frame, prepare_frame, random_intercept_test, FitReport, ModelRecord, ModelRequest};
use crate::analysis::formula::Formula;
use crate::analysis::frame::Frame;
use crate::analysis::glm::{Family, Link};
use crate::analysis::lm;
use crate::analysis::tables::{self, Table};
use crate::analysis::twosample;
use crate::base::fs::read_input;
use crate::base::{parse_toml, Error, FitError, InputError, Layout, Result};

/// A descriptive table (thesis Tables 4–7).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DescriptiveSpec {
    /// Thesis table number.
    pub table: String,
    /// Title.
    pub title: String,
    /// Numeric column summarised.
    pub response: String,
    /// Grouping columns, outermost first.
    pub by: Vec<String>,
    /// Extra filters.
    #[serde(default)]
    pub filters: Vec<String>,
}

/// Levene + Student + Welch between the two levels of `by` (thesis Table 10).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TwoSampleSpec {
    /// Thesis table number.
    pub table: String,
    /// Title.
    pub title: String,
    /// Numeric (or 0/1) column compared.
    pub response: String,
    /// Column with exactly two levels.
    pub by: String,
    /// Extra filters.
    #[serde(default)]
    pub filters: Vec<String>,
}

/// How a separated binomial model is fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SeparationRule {
    /// Firth's penalised likelihood.
    Firth,
}

/// A model (GLM, GLMM, or a Type III ANOVA/ANCOVA).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// Thesis table number.
    pub table: String,
    /// Title.
    pub title: String,
    /// `glm` (GLM, or GLMM when the formula has `(1 | g)`) or `anova` (Type III, sum contrasts).
    pub kind: ModelKind,
    /// R/lme4 formula.
    pub formula: String,
    /// Family (`gaussian`, `gamma`, `binomial`); default gaussian.
    #[serde(default)]
    pub family: Option<Family>,
    /// Link; default the family's.
    #[serde(default)]
    pub link: Option<Link>,
    /// Extra filters.
    #[serde(default)]
    pub filters: Vec<String>,
    /// Drop non-significant highest-order terms (Wald p > 0.05), keeping marginality.
    #[serde(default)]
    pub eliminate: bool,
    /// What a binomial model does when the data are separated and its estimates do not
    /// exist: `firth` refits it by Firth's penalised likelihood (fixed effects only); by
    /// default the separation is recorded as the result.
    #[serde(default)]
    pub separation: Option<SeparationRule>,
    /// Test the `(1 | g)` random intercept first (likelihood ratio against the GLM,
    /// boundary-corrected) and drop it when not significant (p > 0.05).
    #[serde(default)]
    pub test_random: bool,
    /// Reference levels for this model only, over the spec's `[reference]`.
    #[serde(default)]
    pub reference: BTreeMap<String, String>,
    /// Quadrature points for a GLMM (1 = Laplace).
    #[serde(default = "one")]
    pub n_agq: usize,
    /// Factors of an estimated-marginal-means table (anova kind).
    #[serde(default)]
    pub emm: Vec<String>,
    /// Thesis table number of the marginal means.
    #[serde(default)]
    pub emm_table: Option<String>,
    /// Title of the marginal-means table.
    #[serde(default)]
    pub emm_title: Option<String>,
}

fn one() -> usize {
    1
}

/// What a model item fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// A GLM, or a GLMM when the formula has `(1 | g)`.
    Glm,
    /// Type III ANOVA/ANCOVA with sum contrasts.
    Anova,
}

/// One algorithm's headline figures as the thesis reports them.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThesisHeadline {
    /// Our algorithm name (the `algorithm` column).
    pub algorithm: String,
    /// The thesis's name for it.
    pub label: String,
    /// Path success rate, [0, 1].
    pub path_success: f64,
    /// Grasp success rate, [0, 1].
    pub grasp_success: f64,
    /// Mean planning time, seconds (thesis machine: MATLAB on an i7-3770K).
    pub planning_time_s: f64,
}

/// `[headlines]`: our path success, grasp success and mean planning time by algorithm beside
/// the thesis's; printed at the end of `analyze`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadlineSpec {
    /// Title.
    pub title: String,
    /// Where the thesis numbers come from.
    pub source: String,
    /// The thesis's figures per algorithm (read from `thesis_file` when that is given).
    #[serde(default)]
    pub thesis: Vec<ThesisHeadline>,
    /// A file of thesis headline figures (relative to the repository root) whose `[[<study>]]`
    /// rows are the thesis's figures: `experiments/thesis/headlines.toml`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thesis_file: Option<String>,
}

/// An analysis spec file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    /// Study name.
    pub study: String,
    /// Data file, relative to the repository root (default `results/<study>/runs.parquet`).
    #[serde(default)]
    pub data: Option<String>,
    /// Numeric columns treated as factors everywhere.
    #[serde(default)]
    pub factors: Vec<String>,
    /// Reference levels.
    #[serde(default)]
    pub reference: BTreeMap<String, String>,
    /// Filters applied before everything else.
    #[serde(default)]
    pub filters: Vec<String>,
    /// Descriptive tables.
    #[serde(default)]
    pub descriptives: Vec<DescriptiveSpec>,
    /// Two-sample tests.
    #[serde(default)]
    pub two_sample: Vec<TwoSampleSpec>,
    /// Models.
    #[serde(default)]
    pub models: Vec<ModelSpec>,
    /// Figures.
    #[serde(default)]
    pub figures: Vec<super::figures::FigureSpec>,
    /// Headline comparison with the thesis.
    #[serde(default)]
    pub headlines: Option<HeadlineSpec>,
}

/// Everything an analysis produced.
pub struct AnalysisOutput {
    /// Tables in spec order.
    pub tables: Vec<Table>,
    /// Model records.
    pub models: Vec<ModelRecord>,
}

impl AnalysisSpec {
    /// Reads a spec file.
    pub fn read(path: &Path) -> Result<Self, InputError> {
        let text = read_input(path, "analysis spec")?;
        let mut spec: Self = parse_toml(path, &text)?;
        if let Some(h) = spec.headlines.as_mut() {
            if let Some(rel) = &h.thesis_file {
                // Specs live in <root>/analysis/.
                let root = path.parent().and_then(Path::parent).unwrap_or(Path::new("."));
                let file = root.join(rel);
                let text = read_input(&file, "thesis headlines")?;
                let mut all: BTreeMap<String, Vec<ThesisHeadline>> = parse_toml(&file, &text)?;
                h.thesis = all.remove(&spec.study).ok_or_else(|| InputError::new(&file, &spec.study, "no headline figures for this study"))?;
            }
            if h.thesis.is_empty() {
                return Err(InputError::new(path, "headlines.thesis", "needs the thesis's figures (thesis = [...] or thesis_file)"));
            }
        }
        spec.validate(path)?;
        Ok(spec)
    }

    /// The numbers a spec gives must be in range: quadrature points 1–50, positive shading
    /// radii and path counts, thesis rates in [0, 1] and times positive.
    fn validate(&self, path: &Path) -> Result<(), InputError> {
        for m in &self.models {
            if !(1..=50).contains(&m.n_agq) {
                return Err(InputError::new(path, format!("models[{}].n_agq", m.table), format!("must be between 1 and 50, got {}", m.n_agq)));
            }
        }
        for f in &self.figures {
            if f.shade_radius_deg.is_some_and(|r| r <= 0.0) || f.max_paths == Some(0) {
                return Err(InputError::new(path, format!("figures[{}]", f.figure), "shade_radius_deg and max_paths must be positive"));
            }
        }
        for (i, t) in self.headlines.iter().flat_map(|h| &h.thesis).enumerate() {
            let rate = |v: f64| (0.0..=1.0).contains(&v);
            if !(rate(t.path_success) && rate(t.grasp_success) && t.planning_time_s > 0.0) {
                return Err(InputError::new(path, format!("headlines.thesis[{i}]"), "rates lie in [0, 1] and the planning time is positive"));
            }
        }
        Ok(())
    }

    /// The data path (default `results/<study>/runs.parquet`).
    pub fn data_path(&self, layout: &Layout) -> PathBuf {
        self.data.as_ref().map(|d| layout.at(d)).unwrap_or_else(|| {
            // A run written with `--format csv` has runs.csv instead.
            let parquet = layout.study_runs(&self.study);
            let csv = parquet.with_extension("csv");
            if !parquet.exists() && csv.exists() {
                csv
            } else {
                parquet
            }
        })
    }

    fn coding(&self) -> Coding {
        Coding { factors: self.factors.iter().cloned().collect(), reference: self.reference.clone() }
    }
}

fn table_name(t: &str) -> String {
    format!("table_{}", t.replace([' ', '/'], "_"))
}

/// Wald p-value of each term that no other term contains (candidates for elimination).
fn droppable_pvalues(rep: &FitReport, formula: &Formula) -> Vec<(Vec<String>, f64)> {
    formula
        .terms
        .iter()
        .filter(|t| !formula.terms.iter().any(|o| o.len() > t.len() && t.iter().all(|v| o.contains(v))))
        .filter_map(|t| rep.term_tests.iter().find(|x| x.term == t.join(":")).map(|x| (t.clone(), x.p_value)))
        .collect()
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
                let mut stage = "full";
                // The thesis dropped a random intercept whose variance was not significant.
                let random_test = match (m.test_random, &formula.random_intercept) {
                    (true, Some(_)) => {
                        req.formula = formula.to_r();
                        let t = random_intercept_test(&f, &req)?;
                        if t.p_value > 0.05 {
                            formula.random_intercept = None;
                        }
                        Some(t)
                    }
                    _ => None,
                };
                let test_note = random_test.as_ref().map(|t| {
                    format!(
                        "Random intercept ({}) {}: LR = {:.3}, p = {:.3} (boundary-corrected, ½ χ²₁)",
                        t.group,
                        if t.p_value > 0.05 { "dropped, not significant" } else { "kept" },
                        t.lr,
                        t.p_value
                    )
                });
                let mut firth = false;
                loop {
                    req.formula = formula.to_r();
                    let fitted = if firth { crate::analysis::fit::fit_firth(&f, &req) } else { fit_frame(&f, &req) };
                    let fitted = match fitted {
                        Err(Error::Fit { source: FitError::Separation, .. }) if m.separation == Some(SeparationRule::Firth) => {
                            firth = true;
                            crate::analysis::fit::fit_firth(&f, &req)
                        }
                        other => other,
                    };
                    let rep = match fitted {
                        Ok(r) => r,
                        // Separation or non-convergence: a result, recorded, not an abort.
                        Err(Error::Fit { source: e @ (FitError::Separation | FitError::NotConverged(_)), .. }) => {
                            models.push(ModelRecord {
                                table: m.table.clone(),
                                title: m.title.clone(),
                                stage: stage.into(),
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
                            break;
                        }
                        Err(e) => return Err(e),
                    };
                    let drop = if m.eliminate {
                        droppable_pvalues(&rep, &formula).into_iter().filter(|(_, p)| *p > 0.05).max_by(|a, b| a.1.total_cmp(&b.1))
                    } else {
                        None
                    };
                    let ratio = rep.link != Link::Identity;
                    let mut notes = vec![format!("Model: {}; n = {}; AIC {:.3}", rep.formula, rep.n, rep.aic)];
                    if firth {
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
                    let is_final = drop.is_none();
                    let (name, t) = if is_final {
                        (table_name(&m.table), title.clone())
                    } else {
                        (format!("{}_full", table_name(&m.table)), format!("{title} (full model)"))
                    };
                    if is_final || stage == "full" {
                        tables.push(tables::coefficient_table(&name, &t, &rep.coefficients, ratio, notes));
                    }
                    models.push(ModelRecord {
                        table: m.table.clone(),
                        title: m.title.clone(),
                        stage: if is_final && stage != "full" { "final".into() } else { stage.into() },
                        report: Some(rep),
                        anova: None,
                        emm: None,
                        error: None,
                        random_test: random_test.clone(),
                    });
                    match drop {
                        Some((term, _)) => {
                            formula = formula.without(&term);
                            stage = "step";
                        }
                        None => break,
                    }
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
    for t in &h.thesis {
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
        rows.push(vec![
            format!("{} ({})", t.label, t.algorithm),
            idx.len().to_string(),
            format!("{:.1} %", 100.0 * mean(ok)),
            format!("{:.1} %", 100.0 * t.path_success),
            format!("{:.1} %", 100.0 * mean(grasp)),
            format!("{:.1} %", 100.0 * t.grasp_success),
            significant(1e3 * ours_s),
            significant(1e3 * thesis_s),
            format!("{:.2}", ours_s / r_ours),
            format!("{:.2}", thesis_s / r_thesis),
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
        ],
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
