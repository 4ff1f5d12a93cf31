//! The study-kind registry, at the top of the stage table: every kind the harness has (the
//! runner's `planar-arm` and `reach-to-grasp`, the hardware stage's `hardware`), so that no
//! stage dispatches for the others. Commands run, sweep and summarise any experiment or runs
//! file through [`all`]; a kind of one's own is one more [`Kinds::register`] call (or one line
//! here, for the harness's own).

use std::sync::Arc;

use crate::hardware::study::HardwareStudy;
pub use crate::runner::kind::{KindOf, Kinds, StudyKind};
use crate::runner::RunOptions;

/// Every study kind of the harness.
pub fn all() -> Kinds {
    let mut k = crate::runner::kind::runner();
    k.register(KindOf::<HardwareStudy>::boxed());
    k
}

/// `opts` with every study kind of the harness (the CLI's options).
pub fn with_all(opts: RunOptions) -> RunOptions {
    RunOptions { kinds: Arc::new(all()), ..opts }
}

/// The columns of every kind's runs files: the Markdown section of docs/RESULTS.md, or one
/// `column type` line per column (the kind's name before its own).
pub fn schema(markdown: bool) -> String {
    if markdown {
        return all().schema_markdown();
    }
    all()
        .schema_markdown()
        .lines()
        .filter_map(|l| {
            if let Some(h) = l.strip_prefix("### ") {
                return Some(h.to_string());
            }
            let cells: Vec<&str> = l.strip_prefix("| ")?.split(" | ").collect();
            (cells.len() >= 2 && cells[0] != "column" && cells[0] != "---").then(|| format!("  {} {}", cells[0], cells[1]))
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}
