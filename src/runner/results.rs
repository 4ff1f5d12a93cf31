//! Result I/O: the metadata of a run, writing runs and paths (Parquet or CSV), reading them
//! back, and [`run_study`]: sweep, write, summarise.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::checkpoint;
use super::output::Sweep;
use super::study::{OutputOptions, RunOptions, RunReport, Study};
use super::sweep::{streams_paths, sweep_durable};
use crate::base::{write_bytes_atomically, InputError, Result};
use crate::store::{self, Columns, Format, PathRow, ProgressRow, Row};

/// Metadata stored with the results: version, study, the experiment's path and text, and
/// the resolved settings (shared ones, then the kind's).
pub fn metadata<S: Study>(study: &S, opts: &RunOptions) -> BTreeMap<String, String> {
    let exp = study.experiment();
    let mut resolved = serde_json::Map::new();
    let mut put = |k: &str, v: serde_json::Result<serde_json::Value>| {
        resolved.insert(k.to_string(), v.unwrap_or_else(|e| serde_json::json!({ "error": e.to_string() })));
    };
    put("planner", serde_json::to_value(&exp.file.planner));
    put("resolution_deg", serde_json::to_value(exp.file.planner.resolution()));
    put("smoothing", serde_json::to_value(&exp.file.smoothing.settings));
    put("smoothers", serde_json::to_value(exp.smoothers.iter().map(|s| s.name()).collect::<Vec<_>>()));
    put("pairing", serde_json::to_value(exp.file.smoothing.pairing));
    put("repetitions_override", serde_json::to_value(opts.repetitions));
    resolved.extend(study.extra_settings());
    BTreeMap::from([
        ("reachgrasp.version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
        ("reachgrasp.commit".to_string(), checkpoint::COMMIT.to_string()),
        ("reachgrasp.design_trials".to_string(), study.trials().len().to_string()),
        ("reachgrasp.study".to_string(), exp.file.study.name.clone()),
        ("reachgrasp.kind".to_string(), S::KIND.name().to_string()),
        ("reachgrasp.experiment_file".to_string(), exp.path.display().to_string()),
        ("reachgrasp.experiment".to_string(), exp.source.clone()),
        ("reachgrasp.resolved_settings".to_string(), serde_json::Value::Object(resolved).to_string()),
    ])
}

/// Writes `runs.<ext>` and `paths.<ext>` into `dir` (Parquet with the metadata in the
/// footer, or CSV with a `runs.meta.json` beside it), and `progress.<ext>` when an anytime
/// planner recorded progress; returns the runs file's path.
/// Writes a sweep's results into `dir`: runs, paths and (for anytime planners) progress.
pub fn write_results<K: Columns>(dir: &Path, format: Format, sweep: &Sweep<K>, meta: &BTreeMap<String, String>, dim: usize) -> Result<PathBuf> {
    write_results_with(dir, format, sweep, meta, dim, None)
}

/// [`write_results`]; with `streamed` (the checkpoint of a Parquet run) the paths come from
/// its parts, not from `sweep` (whose outputs dropped them).
fn write_results_with<K: Columns>(
    dir: &Path,
    format: Format,
    sweep: &Sweep<K>,
    meta: &BTreeMap<String, String>,
    dim: usize,
    streamed: Option<&super::checkpoint::Checkpoint>,
) -> Result<PathBuf> {
    let runs = dir.join(format!("runs.{}", format.extension()));
    let paths = dir.join(format!("paths.{}", format.extension()));
    let progress = dir.join(format!("progress.{}", format.extension()));
    if sweep.progress.is_empty() {
        // A stale table of an earlier run of another design must not pass for this one's.
        let _ = std::fs::remove_file(&progress);
    } else {
        match format {
            Format::Parquet => store::write_parquet(&progress, &mut ProgressRow::to_dataframe(&sweep.progress)?, meta)?,
            Format::Csv => store::write_records(&progress, &ProgressRow::csv_records(&sweep.progress))?,
        }
    }
    match format {
        Format::Parquet => {
            store::write_parquet(&runs, &mut Row::to_dataframe(&sweep.rows)?, meta)?;
            match streamed {
                Some(c) => {
                    let trials: std::collections::BTreeSet<u64> = sweep.rows.iter().map(|r| r.core.trial).collect();
                    c.stream_paths(&paths, dim, meta, &|t| trials.contains(&t))?
                }
                None => store::write_parquet(&paths, &mut PathRow::to_dataframe(&sweep.paths, dim)?, meta)?,
            }
        }
        Format::Csv => {
            let mut recs = vec![Row::<K>::names().into_iter().map(str::to_string).collect::<Vec<_>>()];
            recs.extend(sweep.rows.iter().map(|r| {
                let mut f = Vec::new();
                r.csv_fields(&mut f);
                f
            }));
            store::write_records(&runs, &recs)?;
            store::write_records(&paths, &PathRow::csv_records(&sweep.paths, dim))?;
            let json = serde_json::to_string_pretty(meta)?;
            write_bytes_atomically(&dir.join("runs.meta.json"), json.as_bytes())?;
        }
    }
    Ok(runs)
}

/// Runs the experiment file at `path` end to end through the study kinds of `opts`
/// ([`kind::Kinds::run_experiment`]).
pub fn run_experiment(path: &Path, opts: &RunOptions, output: &OutputOptions) -> Result<RunReport> {
    opts.kinds.run_experiment(path, opts, output)
}

/// Sweeps a resolved study and writes its results.
pub fn run_study<S: Study>(study: &S, opts: &RunOptions, output: &OutputOptions) -> Result<RunReport> {
    let exp = study.experiment();
    if !opts.quiet {
        let per =
            if exp.smoother_is_factor() { "one smoother each".to_string() } else { format!("{} each", crate::base::plural(exp.smoothers.len(), "smoother")) };
        eprintln!("{}: {}, {per}", exp.file.study.name, crate::base::plural(study.trials().len(), "trial"));
    }
    let dir = output.out.clone().unwrap_or_else(|| {
        let d = exp.layout.study_results(&exp.file.study.name);
        match output.shard {
            Some(s) => d.join(format!("shard-{}-of-{}", s.index, s.count)),
            None => d,
        }
    });
    // An unusable output folder is bad input: say so before the sweep, not after it.
    crate::base::fs::check_writable(&dir)?;
    let mut meta = metadata(study, opts);
    if let Some(s) = output.shard {
        meta.insert("reachgrasp.shard".into(), s.to_string());
        // So that a merge can name the trials a missing shard would have held.
        meta.insert("reachgrasp.design_keys".into(), study.trials().iter().map(|t| t.key.as_str()).collect::<Vec<_>>().join("\n"));
    }
    guard_finished(&dir, &meta, study.trials().len(), output.replace)?;
    let (sweep, ckpt) = sweep_durable(study, opts, output, &dir, &meta)?;
    let writing = std::time::Instant::now();
    let file = write_results_with(&dir, output.format, &sweep, &meta, study.dof(), streams_paths(output.format).then_some(&ckpt))?;
    ckpt.finish();
    let cleared = clear_derived(&dir)?;
    let write_time_s = writing.elapsed().as_secs_f64();
    Ok(RunReport {
        study: exp.file.study.name.clone(),
        rows: sweep.rows.len(),
        trials: study.trials().len(),
        file,
        wall_time_s: sweep.wall_time_s,
        write_time_s,
        summary: S::summary(&sweep.rows),
        cleared,
    })
}

/// Finished results in `dir` (`runs.parquet` or `runs.csv`) must be of the design about to
/// run (study, kind, settings, design size and shard; a rerun of the same design by another
/// build is fine): otherwise the run is refused before it starts, naming the first
/// difference and the flags that write beside the results or replace them.
fn guard_finished(dir: &Path, meta: &BTreeMap<String, String>, design_trials: usize, replace: bool) -> Result<()> {
    if replace {
        return Ok(());
    }
    for ext in ["parquet", "csv"] {
        let file = dir.join(format!("runs.{ext}"));
        if !file.is_file() {
            continue;
        }
        let old = read_meta(&file)?;
        let recorded = old.get("reachgrasp.design_trials").and_then(|v| v.parse().ok()).unwrap_or(0);
        let shard = |m: &BTreeMap<String, String>| m.get("reachgrasp.shard").cloned().unwrap_or_else(|| "none".into());
        let difference = if old.is_empty() {
            Some("its design is not recorded".to_string())
        } else {
            checkpoint::Fingerprint::of(&old, recorded, None)
                .design_difference(&checkpoint::Fingerprint::of(meta, design_trials, None))
                .or_else(|| (shard(&old) != shard(meta)).then(|| format!("shard: {} then, {} now", shard(&old), shard(meta))))
        };
        if let Some(d) = difference {
            let why = format!("holds the results of another design ({d}); write beside them with --out DIR, or replace them with --force");
            return Err(InputError::new(&file, "reachgrasp.experiment", why).into());
        }
    }
    Ok(())
}

/// Removes from `dir` what was made from the rows just replaced: `tables/`, `figures/` and
/// the viewer's `view.html`/`view.json`. Returns what it removed.
fn clear_derived(dir: &Path) -> Result<Vec<PathBuf>> {
    use crate::base::IoContext;
    let mut out = Vec::new();
    for name in ["tables", "figures", "view.html", "view.json"] {
        let p = dir.join(name);
        if p.is_dir() {
            std::fs::remove_dir_all(&p).at(&p)?;
        } else if p.is_file() {
            std::fs::remove_file(&p).at(&p)?;
        } else {
            continue;
        }
        out.push(p);
    }
    Ok(out)
}

/// Reads a runs file (Parquet or CSV) back into rows of kind `K`.
pub fn read_rows<K: Columns>(path: &Path) -> Result<Vec<Row<K>>> {
    if !path.exists() {
        return Err(InputError::new(path, "file", "does not exist").into());
    }
    if path.extension().is_some_and(|e| e == "csv") {
        let mut r = csv::Reader::from_path(path).map_err(|e| InputError::new(path, "file", e.to_string()))?;
        let headers = r.headers().map_err(|e| InputError::new(path, "file", e.to_string()))?.clone();
        return r.records().map(|rec| Ok(Row::<K>::from_csv(&headers, &rec?).map_err(|e| InputError::new(path, "columns", e.to_string()))?)).collect();
    }
    let df = store::read_parquet(path).map_err(|e| InputError::new(path, "file", format!("not a readable Parquet file: {e}")))?;
    Row::<K>::from_dataframe(&df).map_err(|e| InputError::new(path, "columns", e.to_string()).into())
}

/// The metadata of a runs file: the Parquet footer, or the `runs.meta.json` beside a CSV file
/// (empty when there is none).
pub fn read_meta(path: &Path) -> Result<BTreeMap<String, String>> {
    if !path.exists() {
        return Err(InputError::new(path, "file", "does not exist").into());
    }
    Ok(if path.extension().is_some_and(|e| e == "parquet") {
        store::read_parquet_metadata(path).map_err(|e| InputError::new(path, "file", format!("not a readable Parquet file: {e}")))?
    } else {
        let m = path.with_file_name("runs.meta.json");
        std::fs::read_to_string(&m).ok().and_then(|t| serde_json::from_str(&t).ok()).unwrap_or_default()
    })
}
