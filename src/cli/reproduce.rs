//! `reachgrasp reproduce`: every study run (or reused), analysed and judged in one report
//! ([`crate::reproduce`]).

use crate::reproduce::{self, ReproduceOptions};
use clap::Args;

use super::Globals;

/// The flags of `reachgrasp reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Rerun every study even when its results are current.
    #[arg(long)]
    fresh: bool,
    /// Worker threads.
    #[arg(long)]
    threads: Option<usize>,
    /// Replace results of another design in a study's folder (from a `run --repetitions`,
    /// say); without it reproduce stops at such a folder and names the difference.
    #[arg(long)]
    force: bool,
    /// Only this study (repeatable; default: every one): it is run or reused and drawn, and
    /// the report judges the results there are.
    #[arg(long = "study", value_name = "NAME")]
    only: Vec<String>,
}

impl ReproduceArgs {
    /// Reproduces every study with every study kind of the harness; prints the summary.
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        let o = ReproduceOptions { fresh: self.fresh, threads: self.threads, kinds: g.kinds().clone(), force: self.force, only: self.only };
        crate::runner::interrupt::install();
        let (_, summary) = reproduce::reproduce(&g.tree()?, &o)?;
        print!("{summary}");
        Ok(())
    }
}
