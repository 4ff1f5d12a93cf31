//! `reachgrasp export ompl-log`: a runs table in OMPL's benchmark-log format
//! ([`crate::store::ompl_log`]).

use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::Globals;

/// The subcommand of `reachgrasp export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    #[command(subcommand)]
    command: ExportCommand,
}

#[derive(Debug, Subcommand)]
enum ExportCommand {
    /// OMPL's benchmark log (read by ompl_benchmark_statistics.py into Planner Arena's
    /// database): one planner per algorithm × smoother, one run per row.
    OmplLog(OmplLogArgs),
}

/// The flags of `reachgrasp export ompl-log`.
#[derive(Debug, Args)]
struct OmplLogArgs {
    /// A runs table (results/<study>/runs.parquet).
    runs: PathBuf,
    /// The log file to write.
    #[arg(long)]
    out: PathBuf,
}

impl ExportArgs {
    /// Runs the subcommand.
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        match self.command {
            ExportCommand::OmplLog(a) => a.exec(g),
        }
    }
}

impl OmplLogArgs {
    /// Writes the log; prints how many runs went into it.
    fn exec(self, _: &Globals) -> crate::Result<()> {
        println!("wrote {} runs to {}", crate::store::ompl_log::export(&self.runs, &self.out)?, self.out.display());
        Ok(())
    }
}
