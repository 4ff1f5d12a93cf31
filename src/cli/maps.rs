//! `reachgrasp maps generate|render`: the twelve planar maps written from a seed, or drawn
//! with the arm ([`crate::runner::map_generation`], [`crate::ops::maps`]).

use std::path::PathBuf;

use crate::ops;
use crate::runner::map_generation;
use clap::{Args, Subcommand};

use super::Globals;

/// The subcommand of `reachgrasp maps`.
#[derive(Debug, Args)]
pub struct MapsArgs {
    #[command(subcommand)]
    command: MapsCommand,
}

#[derive(Debug, Subcommand)]
enum MapsCommand {
    /// Write the twelve maps (PNG + TOML) deterministically from a seed.
    Generate(GenerateArgs),
    /// Draw maps with the arm at q_init (solid black) and q_goal (dashed red) as PNG.
    Render(RenderArgs),
}

/// The flags of `reachgrasp maps generate`.
#[derive(Debug, Args)]
struct GenerateArgs {
    /// Master seed of the generator.
    #[arg(long)]
    seed: u64,
    /// Experiment file giving the arm and planner settings (default: the smoothing study).
    #[arg(long)]
    experiment: Option<PathBuf>,
    /// Output folder (default: the experiment's maps folder).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Generate only these map numbers (default 1–12).
    #[arg(long, value_delimiter = ',')]
    only: Vec<i64>,
}

/// The flags of `reachgrasp maps render`.
#[derive(Debug, Args)]
struct RenderArgs {
    /// Map TOML files (default: every map of the experiment).
    maps: Vec<PathBuf>,
    /// Experiment file giving the arm (default: the smoothing study).
    #[arg(long)]
    experiment: Option<PathBuf>,
    /// Output folder (default: results/maps).
    #[arg(long)]
    out: Option<PathBuf>,
}

impl MapsArgs {
    /// Runs the subcommand.
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        match self.command {
            MapsCommand::Generate(a) => a.exec(g),
            MapsCommand::Render(a) => a.exec(g),
        }
    }
}

impl GenerateArgs {
    /// Writes the maps; prints a line per map.
    fn exec(self, g: &Globals) -> crate::Result<()> {
        let exp = match self.experiment {
            Some(e) => e,
            None => g.tree()?.default_experiment(),
        };
        map_generation::generate_maps(self.seed, &exp, self.out, &self.only)?.iter().for_each(|l| println!("{l}"));
        Ok(())
    }
}

impl RenderArgs {
    /// Draws the maps; prints each file written.
    fn exec(self, g: &Globals) -> crate::Result<()> {
        let layout = g.tree()?;
        let exp = self.experiment.unwrap_or_else(|| layout.default_experiment());
        let out = self.out.unwrap_or_else(|| layout.map_renders());
        ops::maps::render_maps(&exp, &self.maps, &out)?.iter().for_each(|p| println!("wrote {}", p.display()));
        Ok(())
    }
}
