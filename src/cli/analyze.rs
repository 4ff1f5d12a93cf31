//! `reachgrasp analyze`: a study's analysis spec run into tables and figures
//! ([`crate::report::analyze`]).

use std::path::PathBuf;

use crate::report;
use clap::Args;

use super::Globals;

/// The flags of `reachgrasp analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// Study name (or a spec file path ending in .toml).
    study: String,
    /// Data file (default: the spec's, else results/<study>/runs.parquet, or runs.csv
    /// when the run wrote CSV); the paths file is read from beside it.
    #[arg(long)]
    data: Option<PathBuf>,
    /// Output folder: tables go to DIR/tables/, figures to DIR/figures/ (default:
    /// results/<study>).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

impl AnalyzeArgs {
    /// Runs the spec and prints what was written (and the headline table).
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        let layout = report::analysis_layout(g.root(), &self.study)?;
        print!("{}", report::analyze(&layout, &self.study, self.data, self.out)?);
        Ok(())
    }
}
