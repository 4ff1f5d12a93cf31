//! `reachgrasp calibrate smoothing|grasp|home`: the recorded searches for what the thesis left
//! open ([`crate::calibrate`]); each file defaults to its experiments/calibration/ one.

use std::path::PathBuf;

use crate::calibrate;
use clap::{Args, Subcommand};

use super::Globals;

/// The subcommand of `reachgrasp calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    #[command(subcommand)]
    command: CalibrateCommand,
}

#[derive(Debug, Subcommand)]
enum CalibrateCommand {
    /// k of triple smoothing and the reading of Fig. 34 it is used with: the smallest k at
    /// which shifted splits run on most of the paths smoothing splits, in every study swept.
    Smoothing(SmoothingArgs),
    /// One grasp parameter of the home objects (the pads' friction), swept so uniform WGR
    /// draws succeed as the thesis's IKBiRRT does (Table 1), region draws above their floors.
    Grasp(GraspArgs),
    /// The home compositions and the arm's initial configuration, searched so the home study
    /// meets the thesis's line-of-sight rate and ND (§4.6).
    Home(HomeArgs),
}

/// The flags of `reachgrasp calibrate smoothing`.
#[derive(Debug, Args)]
struct SmoothingArgs {
    /// The sweep file (default: experiments/calibration/triple-k.toml).
    file: Option<PathBuf>,
    /// Write the chosen k into the experiment files the sweep names.
    #[arg(long)]
    write: bool,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
}

/// The flags of `reachgrasp calibrate grasp`.
#[derive(Debug, Args)]
struct GraspArgs {
    /// The sweep file (default: experiments/calibration/home-grasp.toml).
    file: Option<PathBuf>,
    /// Write the chosen value into the object files.
    #[arg(long)]
    write: bool,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
}

/// The flags of `reachgrasp calibrate home`.
#[derive(Debug, Args)]
struct HomeArgs {
    /// The search file (default: experiments/calibration/home-difficulty.toml).
    file: Option<PathBuf>,
    /// Write the chosen compositions into experiments/scenes/.
    #[arg(long)]
    write: bool,
    /// Search nothing: from this candidates.csv of a search run, write per slot with cubes the
    /// candidate of the largest mean ND (the all-line-of-sight slots as chosen) into
    /// experiments/calibration/home-hard/, the high end of `composition difficulty`.
    #[arg(long, value_name = "CSV", conflicts_with = "write")]
    hardest_from: Option<PathBuf>,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
}

impl CalibrateArgs {
    /// Runs the subcommand.
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        match self.command {
            CalibrateCommand::Smoothing(a) => a.exec(g),
            CalibrateCommand::Grasp(a) => a.exec(g),
            CalibrateCommand::Home(a) => a.exec(g),
        }
    }
}

impl SmoothingArgs {
    /// Runs the sweep; prints its report.
    fn exec(self, g: &Globals) -> crate::Result<()> {
        let layout = g.tree()?;
        let run = g.run_options(self.threads, None, self.quiet);
        run.validate()?;
        let file = self.file.unwrap_or_else(|| layout.experiments().join("calibration/triple-k.toml"));
        let (_, _, report) = calibrate::smoothing::run(&layout, &file, self.write, &run)?;
        print!("{report}");
        Ok(())
    }
}

impl GraspArgs {
    /// Runs the sweep; prints its report.
    fn exec(self, g: &Globals) -> crate::Result<()> {
        let layout = g.tree()?;
        let file = self.file.unwrap_or_else(|| layout.experiments().join("calibration/home-grasp.toml"));
        let (_, _, report) = calibrate::grasp::run(&layout, &file, self.write, self.quiet)?;
        print!("{report}");
        Ok(())
    }
}

impl HomeArgs {
    /// Runs the search; prints its report.
    fn exec(self, g: &Globals) -> crate::Result<()> {
        let layout = g.tree()?;
        let run = g.run_options(self.threads, None, self.quiet);
        run.validate()?;
        let file = self.file.unwrap_or_else(|| layout.experiments().join("calibration/home-difficulty.toml"));
        if let Some(csv) = self.hardest_from {
            let search = calibrate::home::HomeSearch::load(&layout, &file)?;
            let out = layout.experiments().join("calibration/home-hard");
            print!("{}", calibrate::home::hardest::write(&layout, &search, &csv, &out)?);
            return Ok(());
        }
        let (_, report) = calibrate::home::run(&layout, &file, self.write, &run)?;
        print!("{report}");
        Ok(())
    }
}
