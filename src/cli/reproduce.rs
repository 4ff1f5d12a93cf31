//! `reachgrasp reproduce`: every study run (or reused), analysed and judged in one report
//! ([`reachgrasp::reproduce`]).

use std::sync::Arc;

use clap::Args;
use reachgrasp::reproduce::{self, ReproduceOptions};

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
}

impl ReproduceArgs {
    /// Reproduces every study with every study kind of the harness; prints the summary.
    pub fn exec(self, g: &Globals) -> reachgrasp::Result<()> {
        let o = ReproduceOptions { fresh: self.fresh, threads: self.threads, kinds: Arc::new(reachgrasp::kinds::all()) };
        let (_, summary) = reproduce::reproduce(&g.tree()?, &o)?;
        print!("{summary}");
        Ok(())
    }
}
