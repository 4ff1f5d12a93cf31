//! OMPL's benchmark log format (the text `ompl::tools::Benchmark::saveResultsToFile` writes
//! and `ompl_benchmark_statistics.py` reads into the SQLite database Planner Arena shows),
//! from a results table: one planner section per algorithm × smoother, one run per row.
//!
//! The layout follows the format's grammar in OMPL's benchmarking documentation: a preamble
//! (library version, experiment, host, date, setup, CPU, seed, time and memory limits, total
//! time, enum types, planner count), then per planner its name, its common properties
//! (`name = value`), its run properties (`name TYPE`), the runs (`value; ` each) and `.`.
//! Columns map to properties by type: booleans to BOOLEAN (0/1), integers to INTEGER (an
//! unsigned value above 2⁶³ − 1, such as a trial seed, to `VARCHAR(24)`, which SQLite keeps
//! as text instead of rounding it to a REAL), floats to REAL (missing → `nan`), text to an
//! ENUM declared in the preamble (the run holds its index). `planning_time_s` is also written
//! as OMPL's `time`, `success` as `solved`, `nodes` as `graph states`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use polars::prelude::*;

use crate::base::provenance::{cpu_description, experiment_seed, hostname, utc_date};
use crate::base::{write_bytes_atomically, Error, InputError, Result};

/// The log's preamble facts that are not in the table.
#[derive(Debug, Clone)]
pub struct LogContext {
    /// Host the runs were made on.
    pub hostname: String,
    /// CPU description.
    pub cpu: String,
    /// When the runs were made (UTC date).
    pub date: String,
}

/// Columns that name the planner section rather than a run property, or are constant.
const SECTION: [&str; 2] = ["algorithm", "smoother"];
const SKIP: [&str; 2] = ["study", "trial_key"];

/// OMPL's names for our columns (written in addition to ours).
const ALIASES: [(&str, &str, &str); 3] = [("planning_time_s", "time", "REAL"), ("success", "solved", "BOOLEAN"), ("nodes", "graph states", "INTEGER")];

enum Values {
    Bool(Vec<Option<bool>>),
    Int(Vec<Option<i64>>),
    /// Unsigned integers above i64::MAX, written as text (SQLite would round them to REAL).
    Unsigned(Vec<Option<u64>>),
    Real(Vec<Option<f64>>),
    /// Index into the enum's names.
    Enum(Vec<Option<usize>>, Vec<String>),
}

fn bad(column: &str, e: impl std::fmt::Display) -> Error {
    Error::failed(format!("column `{column}`: {e}"))
}

fn values(c: &Column) -> Result<Values> {
    let name = c.name().as_str();
    Ok(match c.dtype() {
        DataType::Boolean => Values::Bool(c.bool().map_err(|e| bad(name, e))?.iter().collect()),
        DataType::UInt64 => {
            let v: Vec<Option<u64>> = c.u64().map_err(|e| bad(name, e))?.iter().collect();
            if v.iter().flatten().all(|x| *x <= i64::MAX as u64) {
                Values::Int(v.iter().map(|x| x.map(|x| x as i64)).collect())
            } else {
                Values::Unsigned(v)
            }
        }
        d if d.is_integer() => Values::Int(c.cast(&DataType::Int64).map_err(|e| bad(name, e))?.i64().map_err(|e| bad(name, e))?.iter().collect()),
        d if d.is_float() => Values::Real(c.cast(&DataType::Float64).map_err(|e| bad(name, e))?.f64().map_err(|e| bad(name, e))?.iter().collect()),
        _ => {
            let s = c.cast(&DataType::String).map_err(|e| bad(name, e))?;
            let text: Vec<Option<String>> = s.str().map_err(|e| bad(name, e))?.iter().map(|v| v.map(|t| t.replace(['|', '\n', ';'], "_"))).collect();
            let mut names: Vec<String> = text.iter().flatten().cloned().collect();
            names.sort();
            names.dedup();
            let index = text.iter().map(|v| v.as_ref().and_then(|t| names.binary_search(t).ok())).collect();
            Values::Enum(index, names)
        }
    })
}

impl Values {
    fn type_name(&self) -> &'static str {
        match self {
            Values::Bool(_) => "BOOLEAN",
            Values::Int(_) => "INTEGER",
            Values::Unsigned(_) => "VARCHAR(24)",
            Values::Real(_) => "REAL",
            Values::Enum(..) => "ENUM",
        }
    }

    fn cell(&self, i: usize) -> String {
        match self {
            Values::Bool(v) => v[i].map_or(String::new(), |b| (b as u8).to_string()),
            Values::Int(v) => v[i].map_or(String::new(), |x| x.to_string()),
            Values::Unsigned(v) => v[i].map_or(String::new(), |x| x.to_string()),
            Values::Real(v) => v[i].map_or("nan".into(), |x| {
                if x.is_finite() {
                    format!("{x:?}")
                } else if x.is_nan() {
                    "nan".into()
                } else {
                    "inf".into()
                }
            }),
            Values::Enum(v, _) => v[i].map_or(String::new(), |x| x.to_string()),
        }
    }
}

/// A number or setting from the table's resolved settings (JSON), flattened `a.b = v`.
fn flatten(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, String)>) {
    match v {
        serde_json::Value::Object(m) => m.iter().for_each(|(k, v)| flatten(&if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") }, v, out)),
        _ if prefix.is_empty() => {}
        other => out.push((prefix.to_string(), other.to_string().replace('\n', " "))),
    }
}

/// The log text of the results table `df` (with the Parquet key-value metadata `meta`).
pub fn to_ompl_log(df: &DataFrame, meta: &BTreeMap<String, String>, ctx: &LogContext) -> Result<String> {
    to_ompl_log_with_progress(df, None, meta, ctx)
}

/// OMPL's progress properties, in the order its log lists them (by name, as OMPL's map of
/// them iterates), with the progress table's column each comes from.
const PROGRESS: [(&str, &str, &str); 5] = [
    ("best cost", "REAL", "best_cost"),
    ("best grade", "REAL", "best_grade"),
    ("best length", "REAL", "best_length_deg"),
    ("iterations", "INTEGER", "iterations"),
    ("time", "REAL", "time_s"),
];

/// Each trial's progress samples as OMPL writes a run's progress: per sample its values
/// (PROGRESS order) each followed by `,`, the sample followed by `;`.
fn progress_lines(progress: &DataFrame) -> Result<BTreeMap<u64, String>> {
    let bad = |e: PolarsError| Error::failed(format!("progress table: {e}"));
    let trial = progress.column("trial").map_err(bad)?.cast(&DataType::UInt64).map_err(bad)?;
    let trial: Vec<Option<u64>> = trial.u64().map_err(bad)?.iter().collect();
    let cols: Vec<Values> = PROGRESS.iter().map(|(_, _, c)| progress.column(c).map_err(bad).and_then(values)).collect::<Result<_>>()?;
    let mut out: BTreeMap<u64, String> = BTreeMap::new();
    for (i, t) in trial.iter().enumerate() {
        let Some(t) = t else { continue };
        let line = out.entry(*t).or_default();
        for v in &cols {
            *line += &v.cell(i);
            *line += ",";
        }
        *line += ";";
    }
    Ok(out)
}

/// [`to_ompl_log`] with an anytime planner's progress table (`progress.parquet`): each
/// planner section whose runs recorded progress gets OMPL's progress properties (best cost,
/// best grade, best length, iterations, time) and one line of samples per run, which
/// `ompl_benchmark_statistics.py` reads into Planner Arena's progress plots.
pub fn to_ompl_log_with_progress(df: &DataFrame, progress: Option<&DataFrame>, meta: &BTreeMap<String, String>, ctx: &LogContext) -> Result<String> {
    let samples = progress.map(progress_lines).transpose()?.unwrap_or_default();
    let trial_of: Vec<Option<u64>> = match df.column("trial").ok().map(values).transpose()? {
        Some(Values::Int(v)) => v.iter().map(|x| x.map(|x| x as u64)).collect(),
        Some(Values::Unsigned(v)) => v,
        _ => vec![None; df.height()],
    };
    let col = |n: &str| df.column(n).map_err(|_| Error::failed(format!("no `{n}` column: not a reachgrasp runs table")));
    let algorithm = values(col("algorithm")?)?;
    let smoother = values(col("smoother")?)?;
    let (Values::Enum(alg, alg_names), Values::Enum(sm, sm_names)) = (&algorithm, &smoother) else {
        return Err(Error::failed("`algorithm` and `smoother` must be text columns"));
    };
    let mut props: Vec<(String, Values)> = Vec::new();
    for c in df.columns() {
        let name = c.name().as_str();
        if SECTION.contains(&name) || SKIP.contains(&name) {
            continue;
        }
        if let Some((_, alias, _)) = ALIASES.iter().find(|a| a.0 == name) {
            props.push((alias.to_string(), values(c)?));
        }
        props.push((name.to_string(), values(c)?));
    }
    let study = meta.get("reachgrasp.study").cloned().unwrap_or_else(|| "reachgrasp".into()).replace(char::is_whitespace, "_");
    let settings: serde_json::Value = meta.get("reachgrasp.resolved_settings").and_then(|s| serde_json::from_str(s).ok()).unwrap_or(serde_json::Value::Null);
    let mut common = Vec::new();
    flatten("", &settings, &mut common);
    let seed = meta.get("reachgrasp.experiment").and_then(|t| experiment_seed(Path::new("reachgrasp.experiment"), t).ok()).unwrap_or(0);
    let time_limit = settings.pointer("/planner/time_limit_s").and_then(|v| v.as_f64()).unwrap_or(0.0);
    let total: f64 = match df.column("total_time_s").ok().map(values).transpose()? {
        Some(Values::Real(v)) => v.iter().flatten().sum(),
        _ => 0.0,
    };

    let mut out = String::new();
    let _ = writeln!(out, "reachgrasp version {}", meta.get("reachgrasp.version").map_or(env!("CARGO_PKG_VERSION"), |v| v.as_str()));
    let _ = writeln!(out, "Experiment {study}");
    let trials = meta.get("reachgrasp.design_trials").and_then(|v| v.parse::<i64>().ok());
    let _ = writeln!(out, "{} experiment properties", trials.is_some() as usize);
    if let Some(n) = trials {
        let _ = writeln!(out, "design_trials INTEGER = {n}");
    }
    let _ = writeln!(out, "Running on {}", ctx.hostname.replace(char::is_whitespace, "_"));
    let _ = writeln!(out, "Starting at {}", ctx.date);
    let multiline = |text: &str| {
        let body: String = text.lines().map(|l| if l.starts_with("|>>>") { format!(" {l}\n") } else { format!("{l}\n") }).collect();
        format!("<<<|\n{body}|>>>\n")
    };
    out += &multiline(meta.get("reachgrasp.experiment").map_or("", |s| s.as_str()));
    out += &multiline(&ctx.cpu);
    let _ = writeln!(out, "{seed} is the random seed");
    let _ = writeln!(out, "{time_limit:?} seconds per run");
    let _ = writeln!(out, "0 MB per run");
    let _ = writeln!(out, "{total:?} seconds spent to collect the data");
    let enums: Vec<(&String, &Vec<String>)> = props.iter().filter_map(|(n, v)| if let Values::Enum(_, names) = v { Some((n, names)) } else { None }).collect();
    let _ = writeln!(out, "{} enum types", enums.len());
    for (n, names) in &enums {
        let _ = writeln!(out, "{n}|{}", names.join("|"));
    }
    // One section per (algorithm, smoother) present, in name order.
    let mut sections: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
    for i in 0..df.height() {
        if let (Some(a), Some(s)) = (alg[i], sm[i]) {
            sections.entry((a, s)).or_default().push(i);
        }
    }
    let _ = writeln!(out, "{} planners", sections.len());
    for ((a, s), rows) in &sections {
        let _ = writeln!(out, "reachgrasp_{}_{}", alg_names[*a], sm_names[*s]);
        let _ = writeln!(out, "{} common properties", common.len() + 2);
        let _ = writeln!(out, "algorithm = {}\nsmoother = {}", alg_names[*a], sm_names[*s]);
        for (k, v) in &common {
            let _ = writeln!(out, "{k} = {v}");
        }
        let _ = writeln!(out, "{} properties for each run", props.len());
        for (n, v) in &props {
            let _ = writeln!(out, "{n} {}", v.type_name());
        }
        let _ = writeln!(out, "{} runs", rows.len());
        for &i in rows {
            for (_, v) in &props {
                out += &v.cell(i);
                out += "; ";
            }
            out += "\n";
        }
        if rows.iter().any(|&i| trial_of[i].is_some_and(|t| samples.contains_key(&t))) {
            let _ = writeln!(out, "{} progress properties for each run", PROGRESS.len());
            for (name, ty, _) in PROGRESS {
                let _ = writeln!(out, "{name} {ty}");
            }
            let _ = writeln!(out, "{} runs", rows.len());
            for &i in rows {
                out += trial_of[i].and_then(|t| samples.get(&t)).map_or("", |l| l.as_str());
                out += "\n";
            }
        }
        out += ".\n";
    }
    Ok(out)
}

/// Writes the runs table at `runs` as an OMPL benchmark log at `out` (host and CPU of this
/// machine, the table file's modification date); returns the number of runs. A file that
/// is not a runs table is bad input naming it.
pub fn export(runs: &Path, out: &Path) -> Result<usize> {
    if !runs.exists() {
        return Err(InputError::new(runs, "file", "does not exist").into());
    }
    let df = super::read_table(runs).map_err(|e| match e.into_input() {
        Ok(i) => i,
        Err(e) => InputError::new(runs, "file", format!("not a readable results file: {e}")),
    })?;
    let meta = super::read_table_metadata(runs)?;
    let made = std::fs::metadata(runs).and_then(|m| m.modified()).unwrap_or_else(|_| std::time::SystemTime::now());
    let ctx = LogContext { hostname: hostname(), cpu: cpu_description(), date: utc_date(made) };
    // An anytime planner's progress table beside the runs.
    let ext = runs.extension().and_then(|e| e.to_str()).unwrap_or("parquet");
    let pf = runs.with_file_name(format!("progress.{ext}"));
    let progress =
        if pf.exists() { Some(super::read_table(&pf).map_err(|e| InputError::new(&pf, "file", format!("not a readable results file: {e}")))?) } else { None };
    let text = to_ompl_log_with_progress(&df, progress.as_ref(), &meta, &ctx).map_err(|e| InputError::new(runs, "columns", e.to_string()))?;
    write_bytes_atomically(out, text.as_bytes())?;
    Ok(df.height())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> DataFrame {
        df!(
            "study" => ["s", "s", "s"],
            "algorithm" => ["rrt-connect", "goal-biased-rrt", "rrt-connect"],
            "smoother" => ["triple", "triple", "triple"],
            "environment" => ["map-01", "map-02", "map-02"],
            "seed" => [1u64, u64::MAX, 3],
            "success" => [true, false, true],
            "planning_time_s" => [0.5, f64::NAN, 0.25],
            "nodes" => [10u64, 20, 30]
        )
        .unwrap()
    }

    #[test]
    fn sections_properties_and_runs_follow_the_grammar() {
        let meta = BTreeMap::from([("reachgrasp.study".to_string(), "my study".to_string())]);
        let ctx = LogContext { hostname: "box".into(), cpu: "cpu".into(), date: "2026-12-17".into() };
        let log = to_ompl_log(&table(), &meta, &ctx).unwrap();
        let lines: Vec<&str> = log.lines().collect();
        assert_eq!(lines[1], "Experiment my_study");
        assert!(log.contains("\n1 enum types\nenvironment|map-01|map-02\n2 planners\nreachgrasp_goal-biased-rrt_triple\n"), "{log}");
        // Properties: environment ENUM, seed as text (a value above 2^63 - 1), solved and
        // success, time and planning_time_s, graph states and nodes.
        assert!(log.contains("8 properties for each run\nenvironment ENUM\nseed VARCHAR(24)\nsolved BOOLEAN\nsuccess BOOLEAN\ntime REAL\nplanning_time_s REAL\ngraph states INTEGER\nnodes INTEGER\n1 runs\n1; 18446744073709551615; 0; 0; nan; nan; 20; 20; \n.\n"), "{log}");
        assert!(log.contains("reachgrasp_rrt-connect_triple\n2 common properties\nalgorithm = rrt-connect\nsmoother = triple\n"));
        assert!(log.contains("2 runs\n0; 1; 1; 1; 0.5; 0.5; 10; 10; \n1; 3; 1; 1; 0.25; 0.25; 30; 30; \n.\n"), "{log}");
        assert!(log.ends_with(".\n"));
    }

    #[test]
    fn progress_samples_follow_the_runs_of_the_planners_that_recorded_them() {
        // Trials 0 and 2 (rrt-connect) recorded progress, trial 1 (goal-biased-rrt) none.
        let mut runs = table();
        runs.with_column(Column::new("trial".into(), [0u64, 1, 2])).unwrap();
        let progress = df!(
            "trial" => [0u64, 0, 2],
            "sample" => [0u64, 1, 0],
            "time_s" => [0.1, 0.2, 0.3],
            "iterations" => [5u64, 9, 4],
            "best_cost" => [30.0, 20.0, 40.0],
            "best_grade" => [Some(0.8), Some(0.9), None],
            "best_length_deg" => [10.0, 15.0, 40.0]
        )
        .unwrap();
        let ctx = LogContext { hostname: "h".into(), cpu: "c".into(), date: "d".into() };
        let log = to_ompl_log_with_progress(&runs, Some(&progress), &BTreeMap::new(), &ctx).unwrap();
        let block = "5 progress properties for each run\nbest cost REAL\nbest grade REAL\nbest length REAL\niterations INTEGER\ntime REAL\n2 runs\n";
        assert!(log.contains(&format!("{block}30.0,0.8,10.0,5,0.1,;20.0,0.9,15.0,9,0.2,;\n40.0,nan,40.0,4,0.3,;\n.\n")), "{log}");
        assert_eq!(log.matches("progress properties").count(), 1, "goal-biased-rrt recorded none: {log}");
    }

    #[test]
    fn a_table_without_planner_columns_is_refused() {
        let df = df!("x" => [1.0]).unwrap();
        let ctx = LogContext { hostname: "h".into(), cpu: "c".into(), date: "d".into() };
        assert!(to_ompl_log(&df, &BTreeMap::new(), &ctx).unwrap_err().to_string().contains("algorithm"));
    }
}
