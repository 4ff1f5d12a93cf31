//! `reachgrasp bench cd`: CD calls per second on seeded random configurations, the KD-tree
//! checker against the naive scan, with the share of verdicts on which they agree.

use rand::{Rng, SeedableRng};

use crate::base::{Layout, Result};
use crate::collision::cloud::NaiveCloudChecker;
use crate::collision::ValidityChecker;
use crate::runner::scene::PlanningScene;

/// Seed of the random configurations.
pub const CONFIG_SEED: u64 = 7;

/// One scene's measurement.
#[derive(Debug, Clone)]
pub struct CdBench {
    /// Scene name.
    pub scene: String,
    /// Obstacle points.
    pub points: usize,
    /// KD-tree checks per second.
    pub kd_rate: f64,
    /// Naive checks per second.
    pub naive_rate: f64,
    /// Valid configurations (KD-tree) of `configs`.
    pub valid_kd: usize,
    /// Configurations checked by the KD-tree.
    pub configs: usize,
    /// Valid configurations (naive) of `naive_configs`.
    pub valid_naive: usize,
    /// Configurations checked by both.
    pub naive_configs: usize,
    /// Verdicts that agree, of `naive_configs`.
    pub agree: usize,
}

/// Measures the scenes (names or files; default orchard and home-1).
pub fn bench_cd(layout: &Layout, scenes: &[String], configs: usize, naive_configs: usize) -> Result<Vec<CdBench>> {
    let list = if scenes.is_empty() { vec!["orchard".to_string(), "home-1".to_string()] } else { scenes.to_vec() };
    let mut out = Vec::new();
    for name in list {
        let ps = PlanningScene::load(layout, &layout.scene(&name))?;
        let kd = ps.checker(None)?;
        let naive = NaiveCloudChecker::new(kd.arm.clone(), &ps.clouds.obstacles);
        let lims = kd.arm.chain.limits();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(CONFIG_SEED);
        let qs: Vec<Vec<f64>> = (0..configs).map(|_| lims.iter().map(|(lo, hi)| rng.random_range(*lo..*hi).to_degrees()).collect()).collect();
        let t0 = std::time::Instant::now();
        let valid_kd = qs.iter().filter(|q| kd.is_valid(q)).count();
        let kd_rate = configs as f64 / t0.elapsed().as_secs_f64();
        let n = naive_configs.min(configs);
        let t1 = std::time::Instant::now();
        let valid_naive = qs[..n].iter().filter(|q| naive.is_valid(q)).count();
        let naive_rate = n as f64 / t1.elapsed().as_secs_f64();
        let agree = qs[..n].iter().filter(|q| kd.is_valid(q) == naive.is_valid(q)).count();
        out.push(CdBench {
            scene: ps.file.name.clone(),
            points: ps.clouds.obstacles.len(),
            kd_rate,
            naive_rate,
            valid_kd,
            configs,
            valid_naive,
            naive_configs: n,
            agree,
        });
    }
    Ok(out)
}

/// The table `bench cd` prints.
pub fn render_cd(rows: &[CdBench]) -> String {
    let mut s = format!("{:<12} {:>9} {:>16} {:>16} {:>9}\n", "scene", "points", "KD-tree CD/s", "naive CD/s", "speed-up");
    for r in rows {
        s += &format!("{:<12} {:>9} {:>16.0} {:>16.0} {:>8.0}x\n", r.scene, r.points, r.kd_rate, r.naive_rate, r.kd_rate / r.naive_rate);
        s += &format!(
            "{:<12} valid {}/{} (KD), {}/{} (naive); verdicts agree on {}/{}\n",
            "", r.valid_kd, r.configs, r.valid_naive, r.naive_configs, r.agree, r.naive_configs
        );
    }
    s
}
