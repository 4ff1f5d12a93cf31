//! `reachgrasp hardware report`: the hardware study's account table and figures
//! ([`reachgrasp::hardware::report`]).

use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::Globals;

/// The subcommand of `reachgrasp hardware`.
#[derive(Debug, Args)]
pub struct HardwareArgs {
    #[command(subcommand)]
    command: HardwareCommand,
}

#[derive(Debug, Subcommand)]
enum HardwareCommand {
    /// The account table and the figures of a hardware study's rows.
    Report(ReportArgs),
}

/// The flags of `reachgrasp hardware report`.
#[derive(Debug, Args)]
struct ReportArgs {
    /// The experiment file the rows came from (default: experiments/hardware.toml of the
    /// tree).
    #[arg(long)]
    experiment: Option<PathBuf>,
    /// The results folder (default: results/<study>/).
    #[arg(long)]
    results: Option<PathBuf>,
}

impl HardwareArgs {
    /// Runs the subcommand.
    pub fn exec(self, g: &Globals) -> reachgrasp::Result<()> {
        match self.command {
            HardwareCommand::Report(a) => a.exec(g),
        }
    }
}

impl ReportArgs {
    /// Writes the report; prints what it wrote.
    fn exec(self, g: &Globals) -> reachgrasp::Result<()> {
        let experiment = match self.experiment {
            Some(e) => e,
            None => g.tree()?.experiments().join("hardware.toml"),
        };
        print!("{}", reachgrasp::hardware::report::report(&experiment, self.results)?);
        Ok(())
    }
}
