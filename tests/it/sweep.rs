//! The runner end to end: design expansion, thread-count independence, Parquet round trip.

use crate::common;
use std::path::Path;
use std::process::Command;

use reachgrasp::runner::planar::PlanarStudy;
use reachgrasp::runner::planar::{PlanarColumns, RunRow};
use reachgrasp::runner::{self, RunOptions};
use reachgrasp::store::{self, Columns, CoreRow};

fn opts(threads: usize) -> RunOptions {
    RunOptions { threads: Some(threads), repetitions: None, quiet: true, ..Default::default() }
}

/// Rows with the wall-clock columns blanked (the only columns that may differ between runs).
fn without_times(rows: &[RunRow]) -> Vec<RunRow> {
    rows.iter()
        .map(|r| RunRow {
            core: CoreRow {
                planning_time_s: 0.0,
                smoothing_time_s: r.smoothing_time_s.map(|_| 0.0),
                total_time_s: r.total_time_s.map(|_| 0.0),
                ..r.core.clone()
            },
            kind: r.kind.clone(),
        })
        .collect()
}

#[test]
fn same_rows_with_one_and_two_threads() {
    let dir = common::tempdir();
    let study: PlanarStudy = runner::load(&common::small_study(dir.path(), 3), &opts(1)).unwrap();
    let a = runner::sweep(&study, &opts(1)).unwrap();
    let b = runner::sweep(&study, &opts(2)).unwrap();
    assert_eq!(a.rows.len(), 2 * 2 * 3 * 2, "2 algorithms × 2 maps × 3 reps × 2 smoothers");
    assert_eq!(without_times(&a.rows), without_times(&b.rows));
    let bits = |p: &[reachgrasp::store::PathRow]| {
        p.iter().map(|r| (r.trial, r.path.clone(), r.q_deg.iter().map(|v| v.to_bits()).collect::<Vec<_>>())).collect::<Vec<_>>()
    };
    assert_eq!(bits(&a.paths), bits(&b.paths), "paths identical bit for bit");
    // Design order and keys: the independent design (the default) makes the smoother a
    // factor, innermost before the repetition; every row is its own plan.
    assert_eq!(a.rows[0].trial_key, "block=main;algorithm=goal-biased-rrt;map=1;smoother=classical;rep=1");
    assert_eq!(a.rows[3].trial_key, "block=main;algorithm=goal-biased-rrt;map=1;smoother=triple;rep=1");
    assert!(a.rows.iter().enumerate().all(|(i, r)| r.trial == i as u64), "one row per trial");
    assert!(a.rows.iter().all(|r| r.success), "both planners solve the tiny maps");
    let seeds: std::collections::BTreeSet<u64> = a.rows.iter().map(|r| r.seed).collect();
    assert_eq!(seeds.len(), a.rows.len(), "each row planned from its own seed");
    // The paired design: one raw path per trial, smoothed by both methods.
    let paired_file = common::small_study(dir.path(), 3);
    let text = std::fs::read_to_string(&paired_file).unwrap().replace("triple_k = 16", "triple_k = 16\npairing = \"paired\"");
    std::fs::write(&paired_file, text).unwrap();
    let paired = runner::sweep(&runner::load::<PlanarStudy>(&paired_file, &opts(1)).unwrap(), &opts(2)).unwrap();
    assert_eq!(paired.rows.len(), a.rows.len());
    assert_eq!(paired.rows[0].trial_key, "block=main;algorithm=goal-biased-rrt;map=1;rep=1");
    // The two smoother rows of a paired trial share the raw path and planning counters.
    for pair in paired.rows.chunks(2) {
        assert_eq!(pair[0].trial, pair[1].trial);
        assert_eq!((pair[0].smoother.as_str(), pair[1].smoother.as_str()), ("classical", "triple"));
        assert_eq!(pair[0].cd_calls_planning, pair[1].cd_calls_planning);
        assert_eq!(pair[0].raw.length_deg, pair[1].raw.length_deg);
        for r in pair {
            let (pic, jaic) = (r.smoothed.pic.unwrap(), r.smoothed.jaic.unwrap());
            assert!(pic > 0.0 && pic <= 1.0 && jaic > 0.0 && jaic <= 1.0);
            assert!(r.smoothed.length_deg.unwrap() <= r.raw.length_deg.unwrap() + 1e-9, "smoothing never lengthens");
            assert!(r.smoothed.vertices.unwrap() <= r.raw.vertices.unwrap());
        }
    }
    // On the empty map (1) both smoothers reach the straight line.
    assert!(a.rows.iter().filter(|r| r.environment_id == 1).all(|r| r.smoothed.is_los == Some(true)));
}

#[test]
fn parquet_round_trip_with_metadata() {
    let dir = common::tempdir();
    let study: PlanarStudy = runner::load(&common::small_study(dir.path(), 1), &opts(2)).unwrap();
    let sweep = runner::sweep(&study, &opts(2)).unwrap();
    let out = dir.path().join("out");
    let meta = runner::metadata(&study, &opts(2));
    let file = runner::write_results(&out, store::Format::Parquet, &sweep, &meta, 3).unwrap();
    let df = store::read_parquet(&file).unwrap();
    let names: Vec<String> = df.get_column_names().iter().map(|s| s.to_string()).collect();
    assert_eq!(names, RunRow::names());
    assert_eq!(&names[..3], ["study", "block", "trial"]);
    let back = RunRow::from_dataframe(&df).unwrap();
    assert_eq!(back, sweep.rows);
    // A file from before an optional column existed reads back with nulls there; a missing
    // required column is an error naming it.
    let older = RunRow::from_dataframe(&df.drop("raw_nd_e").unwrap()).unwrap();
    assert!(older.iter().all(|r| r.raw.nd_e.is_none()) && older.iter().zip(&back).all(|(o, b)| o.smoothed.pic == b.smoothed.pic));
    let e = RunRow::from_dataframe(&df.drop("environment").unwrap()).unwrap_err();
    assert!(e.to_string().contains("environment"), "{e}");
    let md = store::read_parquet_metadata(&file).unwrap();
    assert_eq!(md["reachgrasp.version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(md["reachgrasp.kind"], "planar-arm");
    assert!(md["reachgrasp.experiment"].contains("tiny-study"));
    assert!(md["reachgrasp.resolved_settings"].contains("\"epsilon_deg\":10.0"));
    let paths = store::read_parquet(&out.join("paths.parquet")).unwrap();
    assert_eq!(paths.height(), sweep.paths.len());
    assert!(paths.column("q3").is_ok());
    // Nothing temporary is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&out).unwrap().filter_map(|e| e.ok()).filter(|e| e.file_name().to_string_lossy().starts_with('.')).collect();
    assert!(leftovers.is_empty());
}

#[test]
fn binary_runs_a_small_experiment_and_writes_readable_output() {
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 2);
    let out = dir.path().join("res");
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .args(["run", study.to_str().unwrap(), "--threads", "2", "--quiet", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("wrote 16 rows"), "{stdout}");
    assert!(stdout.contains("rrt-connect") && stdout.contains("PIC"), "{stdout}");
    let rows = runner::read_rows::<PlanarColumns>(&out.join("runs.parquet")).unwrap();
    assert_eq!(rows.len(), 16);
    // Another design into the same folder is refused before it starts, naming the
    // difference and the flags; the results stay as they were.
    let a = dir.path().join("res/tables");
    std::fs::create_dir_all(&a).unwrap();
    std::fs::write(a.join("tables.md"), "made from the 16 rows").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .args(["run", study.to_str().unwrap(), "--quiet", "--repetitions", "1", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("runs.parquet: reachgrasp.experiment: holds the results of another design (resolved.repetitions_override: null then, 1 now)")
            && err.contains("--out DIR")
            && err.contains("--force"),
        "{err}"
    );
    assert_eq!(runner::read_rows::<PlanarColumns>(&out.join("runs.parquet")).unwrap().len(), 16);
    assert!(a.join("tables.md").exists());
    // With --force it replaces them, and removes the tables made from the old rows.
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .args(["run", study.to_str().unwrap(), "--repetitions", "1", "--force", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("removed what described the replaced rows"), "{}", String::from_utf8_lossy(&o.stdout));
    assert!(!a.exists(), "the stale tables are gone");
    assert_eq!(runner::read_rows::<PlanarColumns>(&out.join("runs.parquet")).unwrap().len(), 8);
    // The same design again is a rerun, not refused.
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .args(["run", study.to_str().unwrap(), "--quiet", "--repetitions", "1", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // --repetitions and --format csv, beside them.
    let out = dir.path().join("res-csv");
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .args(["run", study.to_str().unwrap(), "--quiet", "--repetitions", "1", "--format", "csv", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv_rows = runner::read_rows::<PlanarColumns>(&out.join("runs.csv")).unwrap();
    assert_eq!(csv_rows.len(), 8);
    // The CSV rows read back equal the Parquet rows of the same trials (repetition 1).
    let parquet_rep1: Vec<&RunRow> = rows.iter().filter(|r| r.repetition == 1).collect();
    assert_eq!(parquet_rep1.len(), 8);
    for (c, p) in csv_rows.iter().zip(&parquet_rep1) {
        assert_eq!(
            (c.trial_key.as_str(), c.cd_calls_planning, c.smoothed.pic, c.smoothed.is_los),
            (p.trial_key.as_str(), p.cd_calls_planning, p.smoothed.pic, p.smoothed.is_los)
        );
    }
    assert!(out.join("runs.meta.json").exists() && out.join("paths.csv").exists());
    let parquet = dir.path().join("res/runs.parquet");
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp")).args(["summary", parquet.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("goal-biased-rrt"));
    // compare and export read CSV too: the CSV rows against the Parquet rows of the same
    // design (repetition 1 only, wall clock aside) are equal.
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .args(["compare", out.join("runs.csv").to_str().unwrap(), out.join("runs.csv").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let log = dir.path().join("csv.log");
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .args(["export", "ompl-log", out.join("runs.csv").to_str().unwrap(), "--out", log.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plog = dir.path().join("parquet.log");
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .args(["export", "ompl-log", parquet.to_str().unwrap(), "--out", plog.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The same 8 runs in both logs, the timing values and the date aside.
    let body = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .filter(|l| !l.contains("time") && !l.contains("date") && !l.starts_with("Experiment"))
            .map(str::to_string)
            .collect()
    };
    let (c, p) = (body(&log), body(&plog));
    let runs = |v: &[String]| v.iter().filter(|l| l.ends_with(" runs")).cloned().collect::<Vec<_>>();
    assert_eq!(runs(&c), runs(&p));
    assert_eq!(runs(&c).iter().map(|l| l.trim_end_matches(" runs").parse::<usize>().unwrap()).sum::<usize>(), 8, "{c:?}");
    assert_eq!(c.len(), p.len());
    // A paths file given where a runs file is wanted says so.
    let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp")).args(["summary", dir.path().join("res/paths.parquet").to_str().unwrap()]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("paths.parquet: file: holds the paths (one row per path vertex), not the runs: give the runs file beside it"), "{err}");
}

#[test]
fn trials_run_in_a_fixed_interleaved_order_and_rows_come_back_in_design_order() {
    let order = runner::execution_order(480, "smoothing-study");
    assert_eq!(order, runner::execution_order(480, "smoothing-study"), "the same order every run");
    let mut sorted = order.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, (0..480).collect::<Vec<_>>(), "a permutation");
    // Interleaved: the first tenth of the run holds trials from all over the design (here the
    // 480 trials are 2 planners × 2 smoothers in blocks of 120), not one block.
    let blocks: std::collections::BTreeSet<usize> = order[..48].iter().map(|i| i / 120).collect();
    assert_eq!(blocks.len(), 4, "{blocks:?}");
    assert_ne!(order, runner::execution_order(480, "home-env"));
    // The sweep's rows are in design order whatever the execution order.
    let dir = common::tempdir();
    let study = common::small_study(dir.path(), 3);
    let exp: PlanarStudy = runner::load(&study, &opts(2)).unwrap();
    let sweep = runner::sweep(&exp, &opts(2)).unwrap();
    let trials: Vec<u64> = sweep.rows.iter().map(|r| r.core.trial).collect();
    let mut sorted = trials.clone();
    sorted.sort_unstable();
    assert_eq!(trials, sorted);
}
