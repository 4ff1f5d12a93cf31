//! The top stage. `reachgrasp reproduce` (`make reproduce`): every study run (or its results reused when
//! neither the binary nor any input file changed since they were made; `--fresh` forces a
//! rerun), analysed, its findings judged, and one report written: `results/report/report.md`
//! and a self-contained `results/report/index.html`. This file is the pipeline; the document
//! itself (its sections, the thesis's tables beside ours, Markdown to HTML) is
//! [`crate::report::document`].

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use crate::analysis::thesis::{load_errata, load_tables};
use crate::base::provenance::experiment_seed;
use crate::base::seed::fnv1a;
use crate::base::{write_bytes_atomically, Error, InputError, IoContext, Layout, Result};
pub use crate::report::document::{BeyondStudy, StudyRun, BEYOND, STUDIES};
use crate::report::document::{Document, Viewers};
use crate::report::findings;
use crate::runner::{OutputOptions, RunOptions};
use crate::store::Format;

/// Options of a reproduction.
#[derive(Debug, Clone, Default)]
pub struct ReproduceOptions {
    /// Rerun every study even when its results are current.
    pub fresh: bool,
    /// Worker threads.
    pub threads: Option<usize>,
    /// The study kinds the studies are run through (every kind of the harness: the CLI
    /// passes `crate::kinds::all()`).
    pub kinds: std::sync::Arc<crate::runner::kind::Kinds>,
    /// Replace results of another design found in a study's folder (a run with
    /// `--repetitions`, say); without it such a study is refused, as `run` refuses it.
    pub force: bool,
    /// Only these studies are run (or reused) and drawn; the report judges what results
    /// there are (empty: every study).
    pub only: Vec<String>,
}

/// Every study `reproduce` runs: the thesis's, then those beyond it.
pub fn study_names() -> Vec<&'static str> {
    STUDIES.iter().map(|s| s.0).chain(BEYOND.iter().map(|b| b.study)).collect()
}

impl ReproduceOptions {
    /// The studies to run, in report order; an unknown name in `only` is bad input.
    fn studies(&self) -> Result<Vec<&'static str>> {
        let all = study_names();
        if let Some(u) = self.only.iter().find(|o| !all.contains(&o.as_str())) {
            return Err(InputError::flag("--study", format!("unknown study `{u}` (known: {})", all.join(", "))).into());
        }
        Ok(all.into_iter().filter(|s| self.only.is_empty() || self.only.iter().any(|o| o == s)).collect())
    }
}

/// A key of everything a study's rows depend on: this binary's bytes and every file under
/// `experiments/` (paths and contents, in path order).
pub fn inputs_key(layout: &Layout) -> Result<String> {
    let exe = std::env::current_exe().map_err(|e| Error::io(PathBuf::from("/proc/self/exe"), e))?;
    let mut files = Vec::new();
    let mut stack = vec![layout.experiments()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).at(&d)?.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                files.push(p);
            }
        }
    }
    files.sort();
    // FNV-1a (the seeds' hash) of each file's bytes and of each path, then of those hashes:
    // the same key from any toolchain.
    let mut parts = vec![fnv1a(&std::fs::read(&exe).at(&exe)?)];
    for f in files {
        parts.push(fnv1a(f.strip_prefix(layout.root()).unwrap_or(&f).to_string_lossy().as_bytes()));
        parts.push(fnv1a(&std::fs::read(&f).at(&f)?));
    }
    let bytes: Vec<u8> = parts.iter().flat_map(|h| h.to_le_bytes()).collect();
    Ok(format!("{:016x}", fnv1a(&bytes)))
}

/// Runs (or reuses) every study, judges the findings and writes the report; returns the
/// report's path and a summary.
pub fn reproduce(layout: &Layout, opts: &ReproduceOptions) -> Result<(PathBuf, String)> {
    let studies = opts.studies()?;
    let key = inputs_key(layout)?;
    let mut runs = Vec::new();
    for study in studies.iter().copied() {
        let exp = layout.experiments().join(format!("{study}.toml"));
        let dir = layout.study_results(study);
        let stamp = dir.join(".reproduce-key");
        // The stamp names the inputs and the runs file it vouches for (its modification time),
        // so results rewritten by another command since (another design size, say) are rerun.
        let runs_path = layout.study_runs(study);
        let stamp_of = || std::fs::metadata(&runs_path).and_then(|m| m.modified()).ok().map(|t| format!("{key} {t:?}"));
        let reused = !opts.fresh && stamp_of().is_some_and(|s| std::fs::read_to_string(&stamp).is_ok_and(|k| k.trim() == s));
        let t0 = Instant::now();
        if !reused {
            crate::runner::run_experiment(
                &exp,
                &RunOptions { threads: opts.threads, repetitions: None, quiet: true, kinds: opts.kinds.clone(), ..Default::default() },
                &OutputOptions { replace: opts.force, ..OutputOptions::new(None, Format::Parquet) },
            )?;
            if let Some(s) = stamp_of() {
                write_bytes_atomically(&stamp, s.as_bytes())?;
            }
        }
        // A hardware study's account and figures come from the hardware report; a study with
        // an analysis spec gets its models (the thesis's hardware stage has none).
        let text = std::fs::read_to_string(&exp).at(&exp)?;
        if crate::runner::experiment::kind_of_text(&exp, &text)? == crate::runner::WorldKind::HARDWARE {
            crate::hardware::report::report(&exp, None)?;
        }
        if layout.analysis_spec(study).exists() {
            crate::report::analyze(layout, study, None, None)?;
        }
        let meta = crate::store::read_parquet_metadata(&layout.study_runs(study))?;
        let rows = meta.get("reachgrasp.design_trials").and_then(|v| v.parse().ok()).unwrap_or(0);
        let seed = meta.get("reachgrasp.experiment").and_then(|t| experiment_seed(&exp, t).ok()).map_or_else(String::new, |s| s.to_string());
        runs.push(StudyRun {
            study: study.into(),
            reused,
            seconds: t0.elapsed().as_secs_f64(),
            rows,
            commit: meta.get("reachgrasp.commit").cloned().unwrap_or_default(),
            seed,
        });
    }
    let file = findings::read_findings(&layout.experiments().join("thesis/findings.toml"))?;
    let judged = findings::judge(layout, &file);
    let tables = load_tables(&layout.experiments().join("thesis"))?;
    let errata = load_errata(&layout.experiments().join("thesis"))?;
    let out = layout.results().join("report");
    let viewers = Viewers::draw(layout, &opts.kinds, &studies);
    let doc = Document::build(layout, &runs, &judged, &tables, &errata, &viewers, crate::calibrate::sensitivity::section(layout))?;
    write_bytes_atomically(&out.join("findings.md"), findings::render(&judged).as_bytes())?;
    write_bytes_atomically(&out.join("report.md"), doc.markdown.as_bytes())?;
    write_bytes_atomically(&out.join("index.html"), doc.html.as_bytes())?;
    let mut summary = String::new();
    for r in &runs {
        let _ = writeln!(summary, "{}: {} rows, {} ({:.1} s)", r.study, r.rows, if r.reused { "reused" } else { "run" }, r.seconds);
    }
    let _ = writeln!(summary, "findings: {}\nwrote {} and {}", findings::counts(&judged), out.join("report.md").display(), out.join("index.html").display());
    Ok((out.join("index.html"), summary))
}
