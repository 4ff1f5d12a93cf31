//! The sweep: every trial of a study on a rayon pool with a progress report, in a fixed
//! interleaved order, outputs back in design order; the crash-safe variant persists each
//! trial's output as it completes.

use std::collections::BTreeMap;
use std::path::Path;

use rayon::prelude::*;

use super::checkpoint;
use super::experiment::Trial;
use super::output::{Sweep, TrialOutput};
use super::progress::Progress;
use super::study::{OutputOptions, RunOptions, Study};
use crate::base::{Error, Result};

/// Runs every trial of `study` on a pool of `opts.threads` with a progress report, and
/// concatenates rows and paths in design order (so the output does not depend on the
/// thread count).
pub fn sweep<S: Study>(study: &S, opts: &RunOptions) -> Result<Sweep<S::Columns>> {
    let all: Vec<&Trial<S::Levels>> = study.trials().iter().collect();
    let started = std::time::Instant::now();
    let out = run_trials(study, opts, &all, 0, &|_| Ok(()), true)?;
    Ok(assemble(out, started))
}

/// Runs `trials` in parallel; `done` trials were finished before (the progress counts
/// them); `on_done` sees each output as it completes (checkpointing). Outputs come back in
/// the order of `trials`, without their paths unless `keep_paths` (a checkpointed sweep's
/// paths are in its parts, and the results stream them from there: an output kept whole
/// would make memory grow with the design).
fn run_trials<S: Study>(
    study: &S,
    opts: &RunOptions,
    trials: &[&Trial<S::Levels>],
    done: usize,
    on_done: &(dyn Fn(&TrialOutput<S::Columns>) -> Result<()> + Sync),
    keep_paths: bool,
) -> Result<Vec<TrialOutput<S::Columns>>> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = opts.threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build().map_err(|e| Error::failed(format!("cannot start {} worker threads: {e}", opts.threads.unwrap_or(0))))?;
    let progress = Progress::new(&study.experiment().file.study.name, (done + trials.len()) as u64, opts.quiet);
    progress.advance(done as u64);
    let failed: std::sync::Mutex<Option<Error>> = std::sync::Mutex::new(None);
    let order = execution_order(trials.len(), &study.experiment().file.study.name);
    let mut results: Vec<(usize, TrialOutput<S::Columns>)> = pool.install(|| {
        order
            .par_iter()
            .map(|&i| {
                let mut r = study.run_trial(trials[i]);
                if let Err(e) = on_done(&r) {
                    failed.lock().unwrap_or_else(|p| p.into_inner()).get_or_insert(e);
                }
                if !keep_paths {
                    r.paths = Vec::new();
                }
                progress.inc();
                (i, r)
            })
            .collect()
    });
    progress.finish();
    results.sort_unstable_by_key(|(i, _)| *i);
    match failed.into_inner().unwrap_or_else(|p| p.into_inner()) {
        Some(e) => Err(e),
        None => Ok(results.into_iter().map(|(_, r)| r).collect()),
    }
}

/// The order trials are run in: a fixed pseudo-random permutation of the design (seeded by
/// the study's name, so every run of a study uses the same one). Rows do not depend on it;
/// wall-clock columns do: run in design order, all of one algorithm's trials would share one
/// stretch of the run, and a machine that is busier for part of it (a shared 2-core machine
/// often is) would shift that algorithm's times against another's. Interleaved, every level
/// of every factor sees the same mix of the machine's moods.
pub fn execution_order(n: usize, study: &str) -> Vec<usize> {
    use rand::seq::SliceRandom;
    use rand::SeedableRng;
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut rand_pcg::Pcg64::seed_from_u64(crate::base::seed::fnv1a(study.as_bytes())));
    order
}

fn assemble<K>(outputs: Vec<TrialOutput<K>>, started: std::time::Instant) -> Sweep<K> {
    let (mut rows, mut paths, mut progress) = (Vec::new(), Vec::new(), Vec::new());
    for r in outputs {
        rows.extend(r.rows);
        paths.extend(r.paths);
        progress.extend(r.progress);
    }
    Sweep { rows, paths, progress, wall_time_s: started.elapsed().as_secs_f64() }
}

/// Whether a durable sweep's results take their paths from its parts
/// (`Checkpoint::stream_paths`, Parquet) rather than from memory (CSV).
pub(super) fn streams_paths(format: crate::store::Format) -> bool {
    format == crate::store::Format::Parquet
}

/// A crash-safe sweep into `dir`: the trials of `shard` not already in its parts, each
/// persisted as it completes (in parts of `every` trials, or every two seconds), then every
/// output of the shard in design order.
pub(super) fn sweep_durable<S: Study>(
    study: &S,
    opts: &RunOptions,
    output: &OutputOptions,
    dir: &Path,
    meta: &BTreeMap<String, String>,
) -> Result<(Sweep<S::Columns>, checkpoint::Checkpoint)> {
    let trials = study.trials();
    let fp = checkpoint::Fingerprint::of(meta, trials.len(), output.shard);
    let keep_paths = !streams_paths(output.format);
    let (ckpt, found) = checkpoint::Checkpoint::open::<S::Columns>(dir, &fp, output.resume, keep_paths)?;
    let keys: Vec<&str> = trials.iter().map(|t| t.key.as_str()).collect();
    let members = checkpoint::shard_members(&keys, output.shard);
    let mine: Vec<&Trial<S::Levels>> = trials.iter().zip(&members).filter(|(_, m)| **m).map(|(t, _)| t).collect();
    let mut done = found.done;
    done.retain(|k, _| mine.iter().any(|t| t.index == *k));
    let todo: Vec<&Trial<S::Levels>> = mine.iter().copied().filter(|t| !done.contains_key(&t.index)).collect();
    if let Some(m) = &found.message {
        eprintln!("{}: {m}; running the remaining {} of {}", study.experiment().file.study.name, todo.len(), mine.len());
    }
    // Parts are written by a thread of their own: never on a worker of the sweep's pool
    // (polars' writer schedules work on rayon, and a blocked pool would wait on itself).
    let every = output.checkpoint_every.unwrap_or(usize::MAX);
    let dim = study.dof();
    let (tx, rx) = std::sync::mpsc::channel::<TrialOutput<S::Columns>>();
    let started = std::time::Instant::now();
    let ckpt_ref = &ckpt;
    let (new, written) = std::thread::scope(|scope| {
        let (name, before, total) = (study.experiment().file.study.name.clone(), done.len(), mine.len());
        let writer = scope.spawn(move || -> Result<()> {
            let mut buf = Vec::new();
            let mut saved = 0usize;
            let mut last = std::time::Instant::now();
            loop {
                match rx.recv_timeout(std::time::Duration::from_millis(200)) {
                    Ok(o) => buf.push(o),
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
                }
                if !buf.is_empty() && (buf.len() >= every || last.elapsed() >= std::time::Duration::from_secs(2)) {
                    ckpt_ref.write(&buf, dim)?;
                    saved += buf.len();
                    buf.clear();
                    last = std::time::Instant::now();
                }
                if super::interrupt::requested() {
                    // Ctrl-C: what is done is saved, and the process ends here.
                    while let Ok(o) = rx.try_recv() {
                        buf.push(o);
                    }
                    ckpt_ref.write(&buf, dim)?;
                    saved += buf.len();
                    eprintln!(
                        "\n{name}: interrupted; {saved} trial(s) of this run saved in {} ({} of {total} done in all); run the same command again to resume",
                        ckpt_ref.dir().display(),
                        before + saved,
                    );
                    std::process::exit(130);
                }
            }
            // The last trials' part, so that a failure writing the results loses nothing.
            ckpt_ref.write(&buf, dim)
        });
        let send = std::sync::Mutex::new(tx);
        let new = run_trials(
            study,
            opts,
            &todo,
            done.len(),
            &|r| {
                // A writer that stopped (a failed write) reports its error below.
                let _ = send.lock().unwrap_or_else(|p| p.into_inner()).send(r.clone());
                Ok(())
            },
            keep_paths,
        );
        drop(send);
        (new, writer.join().unwrap_or_else(|_| Err(Error::failed("the part writer panicked"))))
    });
    written?;
    let new = new?;
    for (t, o) in todo.iter().zip(new) {
        done.insert(t.index, o);
    }
    // Parts are removed by the caller once the results are written.
    Ok((assemble(done.into_values().collect(), started), ckpt))
}
