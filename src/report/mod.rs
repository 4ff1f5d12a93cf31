//! The report stage: what a study's results say. An analysis spec turns a study's rows into
//! the thesis's tables, models and figures ([`analyze`]); the findings are judged against
//! the thesis ([`findings`]); the grasp samplers' draws are compared ([`draws`]); and the
//! reproduction's document is built from all of them ([`document`], with its 3D
//! [`viewer`]). The commands that only compute and print (benchmarks, kinematics, drawings,
//! learning) live in `crate::ops`.

pub mod document;
pub mod draws;
pub mod figures;
pub mod findings;
pub mod run;
pub mod spec;
pub mod viewer;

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

/// The tree [`analyze`] works in for `study`: the one `root` names or the one found from the
/// working directory ([`Layout::discover`]), except that a spec given by path (`study` ending
/// in `.toml`) needs none (its data and output may be anywhere): then the working directory's.
pub fn analysis_layout(root: Option<&Path>, study: &str) -> Result<Layout, InputError> {
    match Layout::discover(root) {
        Err(_) if study.ends_with(".toml") => Ok(Layout::default()),
        other => other,
    }
}

/// Runs a study's analysis spec (`analysis/<study>.toml`, or a spec file path): the spec's
/// filters once, then descriptives, tests and models → Markdown and CSV tables plus
/// `models.json` in `out/tables/` and the figures in `out/figures/` (`out` defaults to
/// `results/<study>/`), and the headline table. The rows are read in the format the run
/// wrote (`runs.parquet`, else `runs.csv`, with the paths file beside them). Everything is
/// written into a staging folder first and moved into place only when all of it was made,
/// so bad input leaves nothing behind.
pub fn analyze(layout: &Layout, study: &str, data: Option<PathBuf>, out: Option<PathBuf>) -> Result<AnalysisReport> {
    let spec_path = layout.analysis_spec(study);
    if !spec_path.exists() {
        let known = Layout::names_in(&layout.at("analysis"));
        return Err(InputError::new(&spec_path, "file", format!("no analysis spec for study `{study}` (known: {})", known.join(", "))).into());
    }
    let spec = AnalysisSpec::read(&spec_path)?;
    let data = data.unwrap_or_else(|| spec.data_path(layout));
    let frame = Frame::read(&data, None)?;
    // Rows of another study may still fit this spec (a copy of a study under a new name);
    // when they do not, say whose rows they are before what failed.
    let studies: std::collections::BTreeSet<String> = frame.col("study").map(|c| (0..frame.len()).filter_map(|i| c.label(i)).collect()).unwrap_or_default();
    let other_study = |e: crate::base::Error| -> crate::base::Error {
        if studies.is_empty() || studies.contains(&spec.study) {
            return e;
        }
        let held = studies.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(", ");
        let why = format!(
            "holds rows of study {held}, but {} analyses study `{}` (`reachgrasp analyze <study>` with that study's spec, or a spec of its own); the spec then failed: {e}",
            spec_path.display(),
            spec.study
        );
        InputError::new(&data, "study", why).into()
    };
    let base = frame.apply_filters(&spec.filters, &spec_path, "filters").map_err(|e| other_study(e.into()))?;
    let mut result = run::run(&spec, &spec_path, &base).map_err(other_study)?;
    let headline = match &spec.headlines {
        Some(h) => {
            let t = run::headline_table(&base, h).map_err(|e| other_study(e.into()))?;
            result.tables.push(t.clone());
            Some(t)
        }
        None => None,
    };
    let provenance = Provenance::of(&data, &frame, base.len(), &spec_path)?;
    if let Some(b) = &spec.beside {
        let path = spec::study_rows(layout, &b.study);
        if !path.exists() {
            let why = format!("no rows of study `{}` at {} (run `reachgrasp run experiments/{}.toml` first)", b.study, path.display(), b.study);
            return Err(InputError::new(&spec_path, "beside.study", why).into());
        }
        let other = Frame::read(&path, None)?.apply_filters(&b.filters, &spec_path, "beside.filters")?;
        // First: what the study is for.
        result.tables.insert(0, run::beside_table(&base, &other, b)?);
    }
    let dir = out.unwrap_or_else(|| layout.study_results(&spec.study));
    let created = !dir.exists();
    let staging = dir.join(format!(".analyze-partial-{}", std::process::id()));
    let made = (|| -> Result<Option<usize>> {
        let tables = staging.join("tables");
        let mut all = format!("# {} — tables\n\n{}\n\n", spec.study, provenance.markdown());
        write_bytes_atomically(&tables.join("provenance.json"), serde_json::to_string_pretty(&provenance)?.as_bytes())?;
        for t in &result.tables {
            write_bytes_atomically(&tables.join(format!("{}.md", t.name)), t.markdown().as_bytes())?;
            write_bytes_atomically(&tables.join(format!("{}.csv", t.name)), t.csv().as_bytes())?;
            all += &t.markdown();
            all += "\n";
        }
        write_bytes_atomically(&tables.join("tables.md"), all.as_bytes())?;
        write_bytes_atomically(&tables.join("models.json"), serde_json::to_string_pretty(&result.models)?.as_bytes())?;
        if spec.figures.is_empty() {
            return Ok(None);
        }
        let ext = data.extension().and_then(|e| e.to_str()).filter(|e| *e == "csv").unwrap_or("parquet");
        let paths_file = data.with_file_name(format!("paths.{ext}"));
        let figs = figures::draw_all(layout, &spec.figures, &spec_path, (&base, &frame), &result.models, &paths_file, &staging.join("figures"))
            .map_err(other_study)?;
        write_bytes_atomically(&staging.join("figures/provenance.json"), serde_json::to_string_pretty(&provenance)?.as_bytes())?;
        Ok(Some(figs.len()))
    })();
    let moved = made.and_then(|n| {
        for sub in ["tables", "figures"] {
            move_files(&staging.join(sub), &dir.join(sub))?;
        }
        Ok(n)
    });
    let _ = std::fs::remove_dir_all(&staging);
    let n_figures = match moved {
        Ok(n) => n,
        Err(e) => {
            if created {
                let _ = std::fs::remove_dir_all(&dir);
            }
            return Err(e);
        }
    };
    let figures = n_figures.map(|n| (n, dir.join("figures")));
    Ok(AnalysisReport { tables: result.tables.len(), tables_dir: dir.join("tables"), figures, headline })
}

/// What a set of tables and figures was made from: the runs file by its SHA-256 (so that
/// `sha256sum runs.parquet` tells whether they still describe the file beside them), its
/// rows before and after the spec's filters, and the spec by its SHA-256. Written as
/// `provenance.json` into `tables/` and `figures/`, and at the head of `tables.md`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Provenance {
    /// The runs file read.
    pub data: String,
    /// Its SHA-256, hex.
    pub data_sha256: String,
    /// Its rows.
    pub rows: usize,
    /// Rows left after the spec's global filters (what the tables without filters of their
    /// own describe).
    pub rows_after_filters: usize,
    /// The analysis spec.
    pub spec: String,
    /// Its SHA-256, hex.
    pub spec_sha256: String,
    /// The build that analysed them.
    pub reachgrasp: String,
}

impl Provenance {
    fn of(data: &Path, frame: &Frame, rows_after_filters: usize, spec: &Path) -> Result<Self> {
        use crate::base::IoContext;
        use sha2::Digest;
        let sha = |p: &Path| -> Result<String> {
            let bytes = std::fs::read(p).at(p)?;
            Ok(sha2::Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect())
        };
        Ok(Self {
            data: data.display().to_string(),
            data_sha256: sha(data)?,
            rows: frame.len(),
            rows_after_filters,
            spec: spec.display().to_string(),
            spec_sha256: sha(spec)?,
            reachgrasp: format!("{} ({})", env!("CARGO_PKG_VERSION"), crate::runner::checkpoint::COMMIT),
        })
    }

    /// The lines at the head of `tables.md`.
    pub fn markdown(&self) -> String {
        let filtered = if self.rows_after_filters == self.rows {
            String::new()
        } else {
            format!("; {} after the spec's filters, fewer in tables with filters of their own", self.rows_after_filters)
        };
        format!(
            "Data: `{}` ({} rows{filtered}), SHA-256 `{}`.\nSpec: `{}`, SHA-256 `{}`; analysed by reachgrasp {}.",
            self.data, self.rows, self.data_sha256, self.spec, self.spec_sha256, self.reachgrasp
        )
    }
}

/// Moves every file of `from` (when it exists) into `to`, replacing files of the same name.
fn move_files(from: &Path, to: &Path) -> Result<()> {
    use crate::base::IoContext;
    let Ok(entries) = std::fs::read_dir(from) else { return Ok(()) };
    std::fs::create_dir_all(to).map_err(|e| InputError::new(to, "output", format!("cannot write here: {e}")))?;
    for e in entries {
        let e = e.at(from)?;
        std::fs::rename(e.path(), to.join(e.file_name())).at(to)?;
    }
    Ok(())
}
