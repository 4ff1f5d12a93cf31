//! `reachgrasp slurm`: the Slurm job array of an experiment's shards and the merge job after
//! it ([`crate::runner::slurm`]).

use std::path::PathBuf;

use crate::runner::slurm::{self, SlurmOptions};
use clap::Args;

use super::Globals;

/// The flags of `reachgrasp slurm`.
#[derive(Debug, Args)]
pub struct SlurmArgs {
    /// The experiment file.
    experiment: PathBuf,
    /// Shards, one array task each.
    #[arg(long)]
    shards: u32,
    /// Partition.
    #[arg(long)]
    partition: Option<String>,
    /// Time limit per task (e.g. 01:00:00).
    #[arg(long)]
    time: Option<String>,
    /// CPUs per task (the sweep's threads).
    #[arg(long, default_value_t = 1)]
    cpus_per_task: u32,
    /// Results folder (default: results/<study>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Submit with sbatch.
    #[arg(long)]
    submit: bool,
}

impl SlurmArgs {
    /// Writes (and with `--submit`, submits) the jobs; prints what was done.
    pub fn exec(self, _: &Globals) -> crate::Result<()> {
        let o = SlurmOptions { shards: self.shards, partition: self.partition, time: self.time, cpus_per_task: self.cpus_per_task, submit: self.submit };
        print!("{}", slurm::write_jobs(&self.experiment, self.out, &o)?);
        Ok(())
    }
}
