//! `reachgrasp merge`: shard folders merged into the results an unsharded run writes
//! ([`crate::runner::merge`]).

use std::path::PathBuf;

use clap::Args;

use super::Globals;

/// The flags of `reachgrasp merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Shard folders (each with runs.parquet and paths.parquet).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
}

impl MergeArgs {
    /// Merges the shards and prints what was written.
    pub fn exec(self, _: &Globals) -> crate::Result<()> {
        print!("{}", crate::runner::merge(&self.dirs, &self.out)?);
        Ok(())
    }
}
