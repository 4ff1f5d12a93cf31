//! Sweeps that survive kill -9 and resume to the same rows; shards and their merge.

use crate::common;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use reachgrasp::runner::checkpoint::{shard_members, Shard};
use reachgrasp::runner::planar::RunRow;
use reachgrasp::store::{CoreRow, PathRow};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
}

fn rows(dir: &Path) -> Vec<RunRow> {
    let mut r = reachgrasp::runner::read_rows::<reachgrasp::runner::planar::PlanarColumns>(&dir.join("runs.parquet")).unwrap();
    for x in &mut r {
        x.core =
            CoreRow { planning_time_s: 0.0, smoothing_time_s: x.smoothing_time_s.map(|_| 0.0), total_time_s: x.total_time_s.map(|_| 0.0), ..x.core.clone() };
    }
    r
}

fn paths(dir: &Path) -> Vec<PathRow> {
    PathRow::from_dataframe(&reachgrasp::store::read_parquet(&dir.join("paths.parquet")).unwrap()).unwrap()
}

fn run(exp: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    bin().arg("run").arg(exp).arg("--quiet").arg("--out").arg(out).args(extra).output().unwrap()
}

fn parts(out: &Path) -> usize {
    std::fs::read_dir(out.join(".parts"))
        .map(|d| d.filter_map(|e| e.ok()).filter(|e| e.file_name().to_string_lossy().ends_with(".runs.parquet")).count())
        .unwrap_or(0)
}

#[test]
fn a_sweep_killed_with_sigkill_resumes_to_the_rows_of_an_uninterrupted_run() {
    let dir = common::tempdir();
    let exp = common::small_study(dir.path(), 150);
    let full = dir.path().join("full");
    assert!(run(&exp, &full, &["--threads", "2"]).status.success());
    // Kill once some trials are durable (parts on disk), not after a blind sleep.
    let out = dir.path().join("killed");
    let mut child = bin()
        .arg("run")
        .arg(&exp)
        .args(["--quiet", "--threads", "1", "--checkpoint-every", "1", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let until = Instant::now() + Duration::from_secs(60);
    while parts(&out) < 10 && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(1));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let durable = parts(&out);
    assert!(durable >= 10 && !out.join("runs.parquet").exists(), "killed part way ({durable} parts)");
    // A changed experiment is refused, naming the difference.
    let changed = dir.path().join("changed.toml");
    std::fs::write(&changed, std::fs::read_to_string(&exp).unwrap().replace("master_seed = 42", "master_seed = 43")).unwrap();
    std::fs::create_dir_all(dir.path().join("maps2")).unwrap();
    let o = run(&changed, &out, &["--resume"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("another run") && e.contains("--restart"), "{e}");
    assert!(e.contains("study.master_seed: 42 then, 43 now"), "names the setting that changed: {e}");
    // The same experiment resumes, says what it found, and writes the uninterrupted rows.
    let o = run(&exp, &out, &["--resume", "--threads", "2"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("completed trials in") && e.contains("running the remaining"), "{e}");
    assert_eq!(rows(&out), rows(&full), "same rows, same order, none lost or duplicated");
    assert_eq!(paths(&out), paths(&full));
    assert!(!out.join(".parts").exists(), "parts removed once the results are written");
}

#[test]
fn shards_partition_the_design_and_merge_into_the_unsharded_run() {
    let keys: Vec<String> = (0..2).flat_map(|a| (0..10).map(move |r| format!("block=main;algorithm={a};map=1;rep={r}"))).collect();
    let k: Vec<&str> = keys.iter().map(String::as_str).collect();
    let mut owner = vec![0u32; k.len()];
    for i in 1..=3 {
        for (j, m) in shard_members(&k, Some(Shard { index: i, count: 3 })).into_iter().enumerate() {
            if m {
                owner[j] += i;
            }
        }
    }
    // Each trial has exactly one shard; each algorithm's 10 trials split 4/3/3.
    assert!(owner.iter().all(|o| (1..=3).contains(o)));
    assert_eq!((0..10).filter(|j| owner[*j] == 1).count(), 4);
    assert_eq!((10..20).filter(|j| owner[*j] == 3).count(), 3);
    assert!("0/2".parse::<Shard>().is_err() && "3/2".parse::<Shard>().is_err() && "2-4".parse::<Shard>().is_err());

    let dir = common::tempdir();
    let exp = common::small_study(dir.path(), 3);
    let full = dir.path().join("full");
    assert!(run(&exp, &full, &[]).status.success());
    for n in [1u32, 2, 4] {
        let shards: Vec<_> = (1..=n).map(|i| dir.path().join(format!("s{n}-{i}"))).collect();
        for (i, s) in shards.iter().enumerate() {
            let o = run(&exp, s, &["--shard", &format!("{}/{n}", i + 1), "--threads", if i % 2 == 0 { "1" } else { "2" }]);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        }
        let merged = dir.path().join(format!("merged-{n}"));
        let o = bin().arg("merge").args(&shards).arg("--out").arg(&merged).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(rows(&merged), rows(&full), "{n} shards");
        assert_eq!(paths(&merged), paths(&full), "{n} shards");
    }
    // A missing and a duplicated shard are errors naming trials.
    let s = |i: u32| dir.path().join(format!("s4-{i}"));
    for (set, word) in [(vec![s(1), s(2), s(4)], "missing"), (vec![s(1), s(2), s(3), s(4), s(4)], "duplicated")] {
        let out = dir.path().join(format!("bad-{word}"));
        let o = bin().arg("merge").args(&set).arg("--out").arg(&out).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(word) && e.contains("block=main;algorithm="), "{e}");
        assert!(!out.join("runs.parquet").exists());
    }
}

#[test]
fn the_slurm_command_writes_an_array_and_a_dependent_merge() {
    let dir = common::tempdir();
    let exp = common::small_study(dir.path(), 1);
    let out = dir.path().join("res");
    let o = bin()
        .arg("slurm")
        .arg(&exp)
        .args(["--shards", "3", "--cpus-per-task", "2", "--time", "00:10:00", "--partition", "short", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let array = std::fs::read_to_string(out.join("slurm/array.sbatch")).unwrap();
    for want in [
        "#SBATCH --array=1-3",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --time=00:10:00",
        "#SBATCH --partition=short",
        "--shard \"$SLURM_ARRAY_TASK_ID/3\"",
        "--threads 2",
        "\"shard-$SLURM_ARRAY_TASK_ID-of-3\"",
    ] {
        assert!(array.contains(want), "array.sbatch lacks `{want}`:\n{array}");
    }
    let merge = std::fs::read_to_string(out.join("slurm/merge.sbatch")).unwrap();
    assert!(merge.contains(" merge ") && merge.contains("shard-1-of-3") && merge.contains("shard-3-of-3"), "{merge}");
    // Both jobs run a pinned copy of the binary that wrote them, kept beside them.
    let pinned: Vec<_> = std::fs::read_dir(out.join("slurm"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("reachgrasp-"))
        .collect();
    assert_eq!(pinned.len(), 1, "{pinned:?}");
    let name = pinned[0].file_name().unwrap().to_string_lossy().into_owned();
    assert!(array.contains(&name) && merge.contains(&name), "{array}");
    assert_eq!(std::fs::read(&pinned[0]).unwrap(), std::fs::read(env!("CARGO_BIN_EXE_reachgrasp")).unwrap());
    // Task 1 of the array, run as Slurm would (bash with the task id set): its shard.
    let task = Command::new("bash").arg(out.join("slurm/array.sbatch")).env("SLURM_ARRAY_TASK_ID", "1").output().unwrap();
    assert!(task.status.success(), "{}", String::from_utf8_lossy(&task.stderr));
    assert!(out.join("shard-1-of-3/runs.parquet").exists());
    // What the array task runs, run by hand, then the merge: the unsharded rows.
    for k in 1..=3 {
        let o = run(&exp, &out.join(format!("shard-{k}-of-3")), &["--shard", &format!("{k}/3")]);
        assert!(o.status.success());
    }
    let o = bin().arg("merge").args((1..=3).map(|k| out.join(format!("shard-{k}-of-3")))).arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let full = dir.path().join("full");
    assert!(run(&exp, &full, &[]).status.success());
    assert_eq!(rows(&out), rows(&full));
    let o = bin().arg("slurm").arg(&exp).args(["--shards", "0"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    // A job whose pinned binary is gone refuses to run, saying so.
    std::fs::remove_file(&pinned[0]).unwrap();
    let task = Command::new("bash").arg(out.join("slurm/array.sbatch")).env("SLURM_ARRAY_TASK_ID", "2").output().unwrap();
    let e = String::from_utf8_lossy(&task.stderr);
    assert_eq!(task.status.code(), Some(2), "{e}");
    assert!(e.contains("pinned binary") && e.contains("missing"), "{e}");
}

/// The paths a Parquet run writes are gathered from its parts (each in trial order), a batch
/// of trials at a time: in every batch size they are the in-memory sweep's paths, in the same
/// order; only the trials asked for are written; and a trial found in two parts keeps the
/// first part's paths.
#[test]
fn paths_streamed_from_the_parts_are_the_sweeps_paths_in_order() {
    use reachgrasp::runner::checkpoint::{Checkpoint, Fingerprint, ResumeMode};
    use reachgrasp::runner::planar::{PlanarColumns, PlanarStudy};
    use reachgrasp::runner::{self, RunOptions, TrialOutput};
    use std::collections::BTreeMap;
    let dir = common::tempdir();
    let opts = RunOptions { quiet: true, threads: Some(2), ..Default::default() };
    let study: PlanarStudy = runner::load(&common::small_study(dir.path(), 6), &opts).unwrap();
    let sweep = runner::sweep(&study, &opts).unwrap();
    let mut outputs: BTreeMap<u64, TrialOutput<PlanarColumns>> = BTreeMap::new();
    for r in &sweep.rows {
        outputs.entry(r.core.trial).or_insert_with(|| TrialOutput { rows: Vec::new(), paths: Vec::new(), progress: Vec::new() }).rows.push(r.clone());
    }
    for p in &sweep.paths {
        outputs.get_mut(&p.trial).unwrap().paths.push(p.clone());
    }
    let n = outputs.len();
    assert!(n >= 12 && sweep.paths.len() > 10 * n, "{n} trials, {} path vertices", sweep.paths.len());
    // Parts of five trials, completed out of order as a parallel sweep completes them.
    let mut list: Vec<TrialOutput<PlanarColumns>> = outputs.into_values().collect();
    list.rotate_left(n / 3);
    list.swap(0, n - 1);
    let meta = runner::metadata(&study, &opts);
    let out = dir.path().join("streamed");
    let (ckpt, _) = Checkpoint::open::<PlanarColumns>(&out, &Fingerprint::of(&meta, n, None), ResumeMode::Restart, false).unwrap();
    for chunk in list.chunks(5) {
        ckpt.write(chunk, 3).unwrap();
    }
    let read = |f: &Path| PathRow::from_dataframe(&reachgrasp::store::read_parquet(f).unwrap()).unwrap();
    for batch in [1, 4, 4096] {
        let f = dir.path().join(format!("paths-{batch}.parquet"));
        ckpt.stream_paths_batched(&f, 3, &meta, &|_| true, batch).unwrap();
        assert!(read(&f) == sweep.paths, "batches of {batch}: the sweep's paths in its order");
        assert_eq!(reachgrasp::store::read_parquet_metadata(&f).unwrap().get("reachgrasp.study").map(String::as_str), Some("tiny-study"));
    }
    let even = dir.path().join("even.parquet");
    ckpt.stream_paths_batched(&even, 3, &meta, &|t| t % 2 == 0, 3).unwrap();
    let want: Vec<PathRow> = sweep.paths.iter().filter(|p| p.trial % 2 == 0).cloned().collect();
    assert!(read(&even) == want && !want.is_empty(), "only the trials asked for");
    // A later part holding trial 0 again, with other paths: the first part's paths stay.
    let mut again = list.iter().find(|o| o.rows[0].core.trial == 0).unwrap().clone();
    again.paths.iter_mut().for_each(|p| p.q_deg.iter_mut().for_each(|q| *q += 1.0));
    ckpt.write(std::slice::from_ref(&again), 3).unwrap();
    let f = dir.path().join("dup.parquet");
    ckpt.stream_paths_batched(&f, 3, &meta, &|_| true, 4).unwrap();
    assert!(read(&f) == sweep.paths, "the first part's paths of a trial written twice");
    // Resuming from the same parts: trial 0 once, with the first part's rows and paths.
    let (_, found) = Checkpoint::open::<PlanarColumns>(&out, &Fingerprint::of(&meta, n, None), ResumeMode::Resume, true).unwrap();
    assert_eq!(found.done.len(), n);
    let first = list.iter().find(|o| o.rows[0].core.trial == 0).unwrap();
    let got = &found.done[&0];
    assert_eq!(got.rows.len(), first.rows.len(), "a trial in two parts is counted once");
    assert!(got.paths == first.paths && got.paths != again.paths, "the first part's paths");
    let total: usize = found.done.values().map(|o| o.rows.len()).sum();
    assert_eq!(total, sweep.rows.len(), "every row once");
}
