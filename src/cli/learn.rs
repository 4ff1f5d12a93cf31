//! `reachgrasp learn`: an object's grasp knowledge learned (or read from the cache)
//! ([`reachgrasp::report::learn`]).

use clap::Args;
use reachgrasp::report;

use super::Globals;

/// The flags of `reachgrasp learn`.
#[derive(Debug, Args)]
pub struct LearnArgs {
    /// `apple`, `mug`, `pan` (experiments/objects/<name>.toml).
    object: String,
    /// Rebuild even when the cached model's inputs are unchanged.
    #[arg(long)]
    force: bool,
}

impl LearnArgs {
    /// Learns the object; prints the report.
    pub fn exec(self, g: &Globals) -> reachgrasp::Result<()> {
        print!("{}", report::learn::learn_object(&g.tree()?, &self.object, self.force)?);
        Ok(())
    }
}
