//! `reachgrasp run`: an experiment file's full design swept and written, resumable and
//! shardable; the sweep itself is [`reachgrasp::runner::run_experiment`].

use std::path::PathBuf;

use clap::Args;
use reachgrasp::runner::checkpoint::{ResumeMode, Shard};
use reachgrasp::runner::{self, OutputOptions};
use reachgrasp::store::Format;

use super::{run_options, Globals};

/// The flags of `reachgrasp run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The experiment file (TOML).
    experiment: PathBuf,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Output folder (default: results/<study name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override every block's repetition count.
    #[arg(long)]
    repetitions: Option<u32>,
    /// Output format: parquet or csv.
    #[arg(long, default_value = "parquet")]
    format: Format,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    resume: ResumeArgs,
    /// Run only shard i of n (e.g. 2/4), into results/<study>/shard-i-of-n/.
    #[arg(long)]
    shard: Option<Shard>,
    /// Persist completed trials in parts of this many (default: every two seconds).
    #[arg(long)]
    checkpoint_every: Option<usize>,
}

/// What to do with partial results in the output folder: one clap group, so `--resume` and
/// `--restart` exclude each other.
#[derive(Debug, Args)]
#[group(id = "resume-mode", multiple = false)]
pub struct ResumeArgs {
    /// Continue the partial results in the output folder (a plain rerun does too).
    #[arg(long)]
    resume: bool,
    /// Discard partial results found in the output folder.
    #[arg(long)]
    restart: bool,
}

impl ResumeArgs {
    /// The mode the flags ask for (neither: [`ResumeMode::Auto`]).
    fn mode(&self) -> ResumeMode {
        match (self.resume, self.restart) {
            (_, true) => ResumeMode::Restart,
            (true, false) => ResumeMode::Resume,
            (false, false) => ResumeMode::Auto,
        }
    }
}

impl RunArgs {
    /// Runs the experiment and prints its report (the flags are checked by the runner first).
    pub fn exec(self, _: &Globals) -> reachgrasp::Result<()> {
        let output =
            OutputOptions { out: self.out, format: self.format, resume: self.resume.mode(), shard: self.shard, checkpoint_every: self.checkpoint_every };
        print!("{}", runner::run_experiment(&self.experiment, &run_options(self.threads, self.repetitions, self.quiet), &output)?);
        Ok(())
    }
}
