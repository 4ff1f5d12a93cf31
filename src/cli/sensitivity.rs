//! `reachgrasp sensitivity`: every finding's verdict at the ends of each unpublished choice's
//! range ([`crate::calibrate::sensitivity`]).

use std::path::PathBuf;

use clap::Args;

use super::Globals;

/// The flags of `reachgrasp sensitivity`.
#[derive(Debug, Args)]
pub struct SensitivityArgs {
    /// The sensitivity file (default: experiments/sensitivity.toml).
    file: Option<PathBuf>,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
}

impl SensitivityArgs {
    /// Runs the analysis; prints its table.
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        let layout = g.tree()?;
        let run = g.run_options(self.threads, None, self.quiet);
        run.validate()?;
        let file = self.file.unwrap_or_else(|| layout.experiments().join("sensitivity.toml"));
        let (_, table) = crate::calibrate::sensitivity::run(&layout, &file, &run)?;
        print!("{table}");
        Ok(())
    }
}
