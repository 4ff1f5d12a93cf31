//! The report stage, at the top of the pipeline: what the commands show a person. An
//! analysis spec turns a study's rows into the thesis's tables, models and figures
//! ([`analyze`]); the grasp-learning report ([`learn`]), the CD benchmark ([`bench`]), the
//! scene and map drawings ([`render`]) and the kinematics output ([`kinematics`]) live here
//! too, so the CLI only parses flags.

pub mod bench;
pub mod figures;
pub mod findings;
pub mod kinematics;
pub mod learn;
pub mod ompl;
pub mod render;
pub mod spec;

use std::path::{Path, PathBuf};

use crate::analysis::tables::Table;
use crate::analysis::Frame;
use crate::base::{write_bytes_atomically, InputError, Layout, Result};
use spec::AnalysisSpec;

/// What [`analyze`] wrote.
#[derive(Debug, Clone)]
pub struct AnalysisReport {
    /// Tables written.
    pub tables: usize,
    /// Their folder.
    pub tables_dir: PathBuf,
    /// Figures written (stems) and their folder.
    pub figures: Option<(usize, PathBuf)>,
    /// The headline comparison with the thesis, if the spec has one.
    pub headline: Option<Table>,
}

impl std::fmt::Display for AnalysisReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "wrote {} tables and models.json to {}", self.tables, self.tables_dir.display())?;
        if let Some((n, dir)) = &self.figures {
            writeln!(f, "wrote {n} figures to {}", dir.display())?;
        }
        if let Some(t) = &self.headline {
            write!(f, "\n{}", t.markdown())?;
        }
        Ok(())
    }
}

/// Runs a study's analysis spec (`analysis/<study>.toml`, or a spec file path): the spec's
/// filters once, then descriptives, tests and models → Markdown and CSV tables plus
/// `models.json` in `out` (default `results/<study>/tables/`), the figures beside them, and
/// the headline table.
pub fn analyze(layout: &Layout, study: &str, data: Option<PathBuf>, out: Option<PathBuf>) -> Result<AnalysisReport> {
    let spec_path = layout.analysis_spec(study);
    if !spec_path.exists() {
        return Err(InputError::new(&spec_path, "file", format!("no analysis spec for study `{study}`")).into());
    }
    let spec = AnalysisSpec::read(&spec_path)?;
    let data = data.unwrap_or_else(|| spec.data_path(layout));
    let frame = Frame::read(&data, None)?;
    let base = frame.apply_filters(&spec.filters, &spec_path, "filters")?;
    let mut result = spec::run(&spec, &spec_path, &base)?;
    let headline = match &spec.headlines {
        Some(h) => {
            let t = spec::headline_table(&base, h)?;
            result.tables.push(t.clone());
            Some(t)
        }
        None => None,
    };
    let dir = out.unwrap_or_else(|| layout.study_results(&spec.study).join("tables"));
    let mut all = format!("# {} — tables\n\nData: `{}` ({} rows).\n\n", spec.study, data.display(), frame.len());
    for t in &result.tables {
        write_bytes_atomically(&dir.join(format!("{}.md", t.name)), t.markdown().as_bytes())?;
        write_bytes_atomically(&dir.join(format!("{}.csv", t.name)), t.csv().as_bytes())?;
        all += &t.markdown();
        all += "\n";
    }
    write_bytes_atomically(&dir.join("tables.md"), all.as_bytes())?;
    write_bytes_atomically(&dir.join("models.json"), serde_json::to_string_pretty(&result.models)?.as_bytes())?;
    let figures = if spec.figures.is_empty() {
        None
    } else {
        let study_dir = data.parent().map(Path::to_path_buf).unwrap_or_default();
        let fig_dir = dir.parent().map(|p| p.join("figures")).unwrap_or_else(|| PathBuf::from("figures"));
        let figs = figures::draw_all(&spec.figures, &spec_path, &base, &frame, &result.models, &study_dir, &fig_dir)?;
        Some((figs.len(), fig_dir))
    };
    Ok(AnalysisReport { tables: result.tables.len(), tables_dir: dir, figures, headline })
}
