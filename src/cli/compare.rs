//! `reachgrasp compare`: two result files compared column by column, exit 1 when they differ
//! ([`reachgrasp::store::compare`]).

use std::path::PathBuf;

use clap::Args;
use reachgrasp::store::compare;

use super::Globals;

/// The flags of `reachgrasp compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The reference file.
    before: PathBuf,
    /// The file to check.
    after: PathBuf,
}

impl CompareArgs {
    /// Prints the comparison; fails when the files differ.
    pub fn exec(self, _: &Globals) -> reachgrasp::Result<()> {
        let c = compare::compare_files(&self.before, &self.after)?;
        print!("{c}");
        c.failure(&self.before, &self.after).map_or(Ok(()), Err)
    }
}
