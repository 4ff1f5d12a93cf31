//! `reachgrasp summary`: the summary of a runs file of any study kind
//! ([`crate::kinds::all`]).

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
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        print!("{}", crate::runner::kind::summarize_file(g.kinds(), &self.runs)?);
        Ok(())
    }
}
