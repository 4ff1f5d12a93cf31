//! `reachgrasp compare`: two result files compared column by column, exit 1 when they differ
//! ([`crate::store::compare`]).

use std::path::PathBuf;

use crate::store::compare;
use clap::Args;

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
    pub fn exec(self, _: &Globals) -> crate::Result<()> {
        let c = compare::compare_files(&self.before, &self.after)?;
        print!("{c}");
        c.failure(&self.before, &self.after).map_or(Ok(()), Err)
    }
}
