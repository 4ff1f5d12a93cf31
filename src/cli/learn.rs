//! `reachgrasp learn`: an object's grasp knowledge learned (or read from the cache)
//! ([`crate::ops::learn`]).

use crate::ops;
use clap::Args;

use super::Globals;

/// The flags of `reachgrasp learn`.
#[derive(Debug, Args)]
pub struct LearnArgs {
    /// An object of experiments/objects/<name>.toml (the tree's are listed below).
    #[arg(help = object_help())]
    object: String,
    /// Rebuild even when the cached model's inputs are unchanged.
    #[arg(long)]
    force: bool,
}

/// The objects of the tree the command runs in (`--root` is not parsed yet when the help is
/// made: REACHGRASP_ROOT or the working folder's tree).
fn object_help() -> String {
    let names = crate::Layout::discover(None).map(|l| crate::Layout::names_in(&l.experiments().join("objects"))).unwrap_or_default();
    if names.is_empty() {
        "An object of experiments/objects/<name>.toml".into()
    } else {
        format!("An object of experiments/objects/<name>.toml: {}", names.join(", "))
    }
}

impl LearnArgs {
    /// Learns the object; prints the report.
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        print!("{}", ops::learn::learn_object(&g.tree()?, &self.object, self.force)?);
        Ok(())
    }
}
