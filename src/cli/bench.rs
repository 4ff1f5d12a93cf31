//! `reachgrasp bench cd|ompl`: the collision checkers' speed, and OMPL's planners beside ours
//! ([`crate::ops::bench`], [`crate::ops::ompl`]).

use std::path::PathBuf;

use crate::ops::{bench, ompl};
use clap::{Args, Subcommand};

use super::Globals;

/// The subcommand of `reachgrasp bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    command: BenchCommand,
}

#[derive(Debug, Subcommand)]
enum BenchCommand {
    /// CD calls per second on random configurations: the distance grid (the checker the
    /// studies use), the KD-tree alone and the naive scan, with their verdicts compared.
    Cd(CdArgs),
    /// OMPL's RRTConnect and RRT beside ours on the twelve planar maps (`make bench-ompl`
    /// builds the C++ driver against libompl-dev).
    Ompl(OmplArgs),
}

/// The flags of `reachgrasp bench cd`.
#[derive(Debug, Args)]
struct CdArgs {
    /// Scene files or names (default: orchard and home-1).
    scenes: Vec<String>,
    /// Random configurations per checker.
    #[arg(long, default_value_t = 20_000, value_parser = clap::value_parser!(u64).range(1..))]
    configs: u64,
    /// Configurations for the naive scan (it is slow).
    #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u64).range(1..))]
    naive_configs: u64,
}

/// The flags of `reachgrasp bench ompl`.
#[derive(Debug, Args)]
struct OmplArgs {
    /// The compiled driver (benches/ompl/bench_ompl.cpp).
    #[arg(long)]
    driver: PathBuf,
    /// Plans per map and planner on each side.
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u64).range(1..))]
    runs: u64,
    /// Seeded random configurations per map for the checkers' comparison.
    #[arg(long, default_value_t = 20_000, value_parser = clap::value_parser!(u64).range(1..))]
    configs: u64,
    /// Seed of the plans and configurations.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Wall-clock limit per plan, seconds.
    #[arg(long, default_value_t = 5.0)]
    time_limit: f64,
    /// Also OMPL's RRTstar beside our rrt-star, each planning for this many seconds on path
    /// length; their final lengths compared (off by default).
    #[arg(long)]
    star_budget: Option<f64>,
    /// Folder for the problem files and report.md (default: results/bench/ompl).
    #[arg(long)]
    out: Option<PathBuf>,
}

impl BenchArgs {
    /// Runs the subcommand.
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        match self.command {
            BenchCommand::Cd(a) => a.exec(g),
            BenchCommand::Ompl(a) => a.exec(g),
        }
    }
}

impl CdArgs {
    /// Benchmarks the checkers; prints the table.
    fn exec(self, g: &Globals) -> crate::Result<()> {
        print!("{}", bench::render_cd(&bench::bench_cd(&g.tree()?, &self.scenes, self.configs as usize, self.naive_configs as usize)?));
        Ok(())
    }
}

impl OmplArgs {
    /// Runs the comparison; prints the report (also written to `<out>/report.md`).
    fn exec(self, g: &Globals) -> crate::Result<()> {
        // Bad flags are refused before the tree is looked for (and before any file is written).
        ompl::check_flags(&self.driver, self.time_limit, self.star_budget)?;
        let layout = g.tree()?;
        let out = self.out.unwrap_or_else(|| layout.results().join("bench/ompl"));
        let s = ompl::OmplBenchSettings {
            driver: self.driver,
            runs: self.runs as usize,
            configs: self.configs as usize,
            seed: self.seed,
            time_limit_s: self.time_limit,
            star_budget_s: self.star_budget,
            out,
        };
        print!("{}", ompl::bench_and_report(&layout, &s)?);
        Ok(())
    }
}
