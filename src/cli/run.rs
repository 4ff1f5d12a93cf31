//! `reachgrasp run`: an experiment file's full design swept and written, resumable and
//! shardable; the sweep itself is [`crate::runner::run_experiment`].

use std::path::PathBuf;

use crate::runner::checkpoint::{ResumeMode, Shard};
use crate::runner::{self, OutputOptions};
use crate::store::Format;
use clap::Args;

use super::Globals;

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
    /// Override every block's repetition count (at least 1).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_repetitions)]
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
    /// Replace finished results of another design in the output folder (without it such a
    /// run is refused; --out DIR writes beside them instead).
    #[arg(long)]
    force: bool,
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

/// `--repetitions N`: a whole number of at least 1; a negative one (`-1`) is read as a value
/// and refused with that, not taken for a flag.
fn parse_repetitions(s: &str) -> Result<u32, String> {
    match s.trim().parse::<i64>() {
        Ok(n) if n >= 1 && n <= i64::from(u32::MAX) => Ok(n as u32),
        _ => Err(format!("must be a whole number from 1 to {}, got `{s}`", u32::MAX)),
    }
}

impl RunArgs {
    /// Runs the experiment and prints its report (the flags are checked by the runner first).
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        let output = OutputOptions {
            out: self.out,
            format: self.format,
            resume: self.resume.mode(),
            shard: self.shard,
            checkpoint_every: self.checkpoint_every,
            replace: self.force,
        };
        runner::interrupt::install();
        print!("{}", runner::run_experiment(&self.experiment, &g.run_options(self.threads, self.repetitions, self.quiet), &output)?);
        Ok(())
    }
}
