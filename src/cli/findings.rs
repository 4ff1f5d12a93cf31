//! `reachgrasp findings`: the thesis's findings judged on our results, written as Markdown
//! ([`crate::report::findings::write_judged`]).

use std::path::PathBuf;

use crate::report::findings;
use clap::Args;

use super::Globals;

/// The flags of `reachgrasp findings`.
#[derive(Debug, Args)]
pub struct FindingsArgs {
    /// The findings file.
    #[arg(long)]
    file: Option<PathBuf>,
    /// Where to write the Markdown (default: results/report/findings.md).
    #[arg(long)]
    out: Option<PathBuf>,
}

impl FindingsArgs {
    /// Judges the findings, writes the Markdown and prints it.
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        print!("{}", findings::write_judged(&g.tree()?, self.file.as_deref(), self.out.as_deref())?);
        Ok(())
    }
}
