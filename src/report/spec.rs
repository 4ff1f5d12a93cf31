//! Per-study analysis specs (`analysis/<study>.toml`): which descriptives, two-sample tests
//! and models reproduce which thesis tables, with their filters, reference levels and
//! optional backward elimination. This module is the file's schema and its checks;
//! [`super::run`] executes a spec.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::analysis::design::Coding;
use crate::analysis::glm::{Family, Link};
use crate::base::fs::read_input;
use crate::base::{parse_toml, InputError, Layout};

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

/// `[beside]`: this study's headline figures beside another study's of ours, per algorithm
/// and object (the Panda's home study beside the UP6's, say); printed at the end of `analyze`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BesideSpec {
    /// Title.
    pub title: String,
    /// The other study: its rows are read from `results/<study>/runs.parquet` (or `runs.csv`).
    pub study: String,
    /// This study's column label (e.g. "Panda").
    pub label: String,
    /// The other study's column label (e.g. "UP6").
    pub other_label: String,
    /// This study's objects and the other study's object each stands for; an object left out
    /// has the same name in both.
    #[serde(default)]
    pub objects: BTreeMap<String, String>,
    /// Filters applied to the other study's rows (this study's are the spec's own).
    #[serde(default)]
    pub filters: Vec<String>,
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
    /// This study beside another study of ours.
    #[serde(default)]
    pub beside: Option<BesideSpec>,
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
        for d in &self.descriptives {
            if d.by.is_empty() {
                return Err(InputError::new(path, format!("descriptives[{}].by", d.table), "needs at least one grouping column"));
            }
        }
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
        self.data.as_ref().map(|d| layout.at(d)).unwrap_or_else(|| study_rows(layout, &self.study))
    }

    /// The spec's factor coding: its numeric factors and reference levels.
    pub fn coding(&self) -> Coding {
        Coding { factors: self.factors.iter().cloned().collect(), reference: self.reference.clone() }
    }
}

/// A study's rows: `results/<study>/runs.parquet`, or `runs.csv` when the run wrote CSV.
pub fn study_rows(layout: &Layout, study: &str) -> PathBuf {
    let parquet = layout.study_runs(study);
    let csv = parquet.with_extension("csv");
    if !parquet.exists() && csv.exists() {
        csv
    } else {
        parquet
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_descriptive_table_without_grouping_columns_is_bad_input_naming_it() {
        let dir = std::env::temp_dir().join(format!("reachgrasp-spec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("s.toml");
        let text = "study = \"s\"\n[[descriptives]]\ntable = \"4\"\ntitle = \"t\"\nresponse = \"success\"\nby = []\n";
        std::fs::write(&p, text).unwrap();
        let e = AnalysisSpec::read(&p).unwrap_err();
        assert_eq!((e.field.as_str(), e.message.as_str()), ("descriptives[4].by", "needs at least one grouping column"));
        std::fs::write(&p, text.replace("by = []", "by = [\"algorithm\"]")).unwrap();
        assert_eq!(AnalysisSpec::read(&p).unwrap().descriptives[0].by, ["algorithm"]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
