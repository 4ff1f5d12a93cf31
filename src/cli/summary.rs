//! `reachgrasp summary`: the summary of a runs file of any study kind
//! ([`reachgrasp::kinds::all`]).

use std::path::PathBuf;

use clap::Args;

use super::Globals;

/// The flags of `reachgrasp summary`.
#[derive(Debug, Args)]
pub struct SummaryArgs {
    /// A runs.parquet (or runs.csv).
    runs: PathBuf,
}

impl SummaryArgs {
    /// Prints the summary, its kind read from the file's metadata.
    pub fn exec(self, _: &Globals) -> reachgrasp::Result<()> {
        print!("{}", reachgrasp::kinds::all().summarize_file(&self.runs)?);
        Ok(())
    }
}
