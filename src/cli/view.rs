//! `reachgrasp view`: chosen trials of a runs file re-run with their trees recorded and drawn
//! in a self-contained HTML page (three.js inlined), or written as JSON for other viewers.

use std::path::PathBuf;

use crate::report::viewer::{self, Chosen, ThreeJs};
use crate::InputError;
use clap::Args;

use super::Globals;

/// The flags of `reachgrasp view`.
#[derive(Debug, Args)]
pub struct ViewArgs {
    /// A runs.parquet (or runs.csv) written by `reachgrasp run`.
    runs: PathBuf,
    /// A trial's key (its trial_key column), repeatable; default: the study's chosen trials
    /// (the median and the slowest plan, one per hardware outcome, Fig. 29's two solutions).
    #[arg(long = "trial", value_name = "KEY")]
    trials: Vec<String>,
    /// The page (default: view.html beside the runs file); with --json, the JSON file.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Write the drawn trials as JSON (src/runner/view.rs's TrialView) instead of a page.
    #[arg(long)]
    json: bool,
}

impl ViewArgs {
    /// Re-runs the trials, draws them and writes the page.
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        // The tree is needed only when the experiment file is not where the run recorded it.
        let layout = g.tree().ok();
        let chosen: Vec<Chosen> = if self.trials.is_empty() {
            viewer::choose(&self.runs)?
        } else {
            self.trials.iter().map(|k| Chosen { key: k.clone(), label: String::new(), smoother: None }).collect()
        };
        if chosen.is_empty() {
            return Err(InputError::new(&self.runs, "trial_key", "holds no trial").into());
        }
        let opts = g.run_options(None, None, true);
        let views = viewer::draw_chosen(layout.as_ref(), &self.runs, &chosen, &opts)?;
        for v in &views {
            if !v.rerun_differs.is_empty() {
                eprintln!(
                    "view: {}: the re-run differs from the stored row (a planner stopped by the clock plans differently each run; otherwise the results came from another version): {}",
                    v.key,
                    v.rerun_differs.join("; ")
                );
            }
        }
        let default = if self.json { "view.json" } else { "view.html" };
        let out = self.out.unwrap_or_else(|| self.runs.with_file_name(default));
        let bytes = if self.json {
            serde_json::to_vec(&views)?
        } else {
            let study = views.first().map(|v| v.study.clone()).unwrap_or_default();
            viewer::page(&format!("reachgrasp view: {study}, {} trial(s)", views.len()), &views, &ThreeJs::locate_or_install()?)?.into_bytes()
        };
        crate::base::write_bytes_atomically(&out, &bytes)?;
        println!("{} ({} trial(s), {:.2} MB)", out.display(), views.len(), bytes.len() as f64 / 1e6);
        Ok(())
    }
}
