//! `reachgrasp regress`: the regression check on metric distributions, its self-test, and the
//! rewriting of its baselines ([`crate::regress`]).

use std::path::{Path, PathBuf};

use crate::regress::{self, selftest, CheckOptions, Override};
use clap::Args;

use super::Globals;

/// The flags of `reachgrasp regress`.
#[derive(Debug, Args)]
pub struct RegressArgs {
    /// Rerun with the experiments' own seeds and rewrite the baselines instead.
    #[arg(long, conflicts_with_all = ["seed", "set", "perturb", "selftest"])]
    update_baseline: bool,
    /// Only these studies (repeatable; default: all of the configuration's).
    #[arg(long = "study")]
    studies: Vec<String>,
    /// Master seed of the rerun (default: the configuration's check_seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Change a setting of every checked experiment, `key=value` (repeatable), e.g.
    /// `planner.goal_bias=0.3`.
    #[arg(long = "set")]
    set: Vec<Override>,
    /// Apply a named perturbation of the perturbations file (to the studies it lists,
    /// unless --study is given).
    #[arg(long)]
    perturb: Option<String>,
    /// Both error rates: false alarms over many seeds, and every perturbation caught.
    #[arg(long)]
    selftest: bool,
    /// The configuration (default: tests/baselines/regress.toml of the tree).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The perturbations file (default: tests/baselines/perturbations.toml of the tree).
    #[arg(long)]
    perturbations: Option<PathBuf>,
    /// Folder of the reports (default: results/regress of the tree).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
}

impl RegressArgs {
    /// Rewrites the baselines, runs the self-test, or checks (the default); exit 1 when the
    /// check or the self-test fails.
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        let run = g.run_options(self.threads, None, self.quiet);
        run.validate()?;
        let layout = g.tree()?;
        let config = self.config.unwrap_or_else(|| layout.at(regress::CONFIG));
        let perturbations = self.perturbations.unwrap_or_else(|| layout.at(crate::regress::config::PERTURBATIONS));
        let out = self.out.unwrap_or_else(|| layout.results().join("regress"));
        if self.update_baseline {
            for p in regress::update_baselines(layout.root(), &config, &self.studies, &run)? {
                let file = regress::baseline_path(config.parent().unwrap_or(Path::new(".")), &p.study);
                println!("{}: baseline of {} rows (seed {}, commit {}) in {}", p.study, p.rows, p.master_seed, p.commit, file.display());
            }
            return Ok(());
        }
        let mut o = CheckOptions { root: layout.root().to_path_buf(), config, only: self.studies, seed: self.seed, overrides: self.set, out, run };
        if let Some(name) = &self.perturb {
            o = o.perturbed(&perturbations, name)?;
        }
        if self.selftest {
            let t = selftest::run(&o, &perturbations)?;
            print!("{}", t.markdown());
            println!("(written to {})", o.out.join("selftest.md").display());
            return selftest::failure(&t).map_or(Ok(()), Err);
        }
        let reports = regress::check(&o)?;
        for r in &reports {
            println!("{}", r.terminal(8));
        }
        println!("(full tables in {}/<study>.md and .json)", o.out.display());
        regress::failure(&reports).map_or(Ok(()), Err)
    }
}
