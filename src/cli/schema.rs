//! `reachgrasp schema`: the columns of every study kind's runs files, from the row
//! declarations ([`crate::kinds::schema`]).

use clap::Args;

use super::Globals;

/// The flags of `reachgrasp schema`.
#[derive(Debug, Args)]
pub struct SchemaArgs {
    /// Markdown tables (default: one `column type` line per column).
    #[arg(long)]
    markdown: bool,
}

impl SchemaArgs {
    /// Prints the columns.
    pub fn exec(self, _: &Globals) -> crate::Result<()> {
        print!("{}", crate::kinds::schema(self.markdown));
        Ok(())
    }
}
