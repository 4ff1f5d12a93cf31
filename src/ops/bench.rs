//! `reachgrasp bench cd`: CD calls per second on seeded random configurations: the grid
//! checker (distance grid in front of the KD-tree), the KD-tree alone and the naive scan,
//! with the verdicts on which they agree, on random configurations and on configurations
//! near contact (bisected to within 0.01° of the boundary between a valid and an invalid
//! one).

use rand::{Rng, SeedableRng};

use crate::base::{Layout, Result};
use crate::collision::cloud::{CloudChecker, NaiveCloudChecker};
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
    /// Grid checks per second.
    pub grid_rate: f64,
    /// Seconds to build the grid.
    pub grid_build_s: f64,
    /// Grid cells and bytes.
    pub grid_cells: (usize, usize),
    /// Grid cell size.
    pub grid_cell: f64,
    /// Grid verdicts equal to the KD-tree's, of `configs`.
    pub grid_agree_kd: usize,
    /// Grid verdicts equal to the naive scan's, of `naive_configs`.
    pub grid_agree_naive: usize,
    /// Near-contact configurations, and on how many grid, KD-tree and naive verdicts all agree.
    pub near: (usize, usize),
}

/// Configurations near contact: for up to `pairs` pairs (valid, invalid) of `qs` under `kd`,
/// the valid end of the segment between them after bisecting to 0.01°, then the invalid end.
pub fn near_contact(kd: &CloudChecker, qs: &[Vec<f64>], pairs: usize) -> Vec<Vec<f64>> {
    let (valid, invalid): (Vec<&Vec<f64>>, Vec<&Vec<f64>>) = qs.iter().partition(|q| kd.is_valid(q));
    let mut out = Vec::new();
    for (a, b) in valid.iter().zip(invalid.iter()).take(pairs) {
        let (mut lo, mut hi) = ((*a).clone(), (*b).clone());
        while lo.iter().zip(&hi).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) > 0.01 {
            let mid: Vec<f64> = lo.iter().zip(&hi).map(|(x, y)| 0.5 * (x + y)).collect();
            if kd.is_valid(&mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        out.push(lo);
        out.push(hi);
    }
    out
}

/// Timed passes over the configurations for the KD-tree and the grid (the fastest counts:
/// one pass of the grid takes a few tens of milliseconds, where a busy shared machine or the
/// caches the naive scan just emptied weigh on a single pass; the naive scan runs once).
const PASSES: usize = 3;

/// `pass`'s result and the seconds of the fastest of `passes` runs of it (at least one).
pub(super) fn fastest_of<T>(passes: usize, mut pass: impl FnMut() -> T) -> (T, f64) {
    let t = std::time::Instant::now();
    let out = pass();
    let mut best = t.elapsed().as_secs_f64();
    for _ in 1..passes {
        let t = std::time::Instant::now();
        std::hint::black_box(pass());
        best = best.min(t.elapsed().as_secs_f64());
    }
    (out, best)
}

/// Measures the scenes (names or files; default orchard and home-1).
pub fn bench_cd(layout: &Layout, scenes: &[String], configs: usize, naive_configs: usize) -> Result<Vec<CdBench>> {
    let list = if scenes.is_empty() { vec!["orchard".to_string(), "home-1".to_string()] } else { scenes.to_vec() };
    let mut out = Vec::new();
    for name in list {
        let ps = PlanningScene::load(layout, &layout.scene(&name))?;
        let kd = CloudChecker::new(ps.arm_in_scene(ps.arm.clone(), ps.file.d_min), &ps.clouds.obstacles);
        let tb = std::time::Instant::now();
        let grid = CloudChecker::with_grid(kd.arm.clone(), &ps.clouds.obstacles, ps.file.grid_cell());
        let grid_build_s = tb.elapsed().as_secs_f64();
        let naive = NaiveCloudChecker::new(kd.arm.clone(), &ps.clouds.obstacles);
        let lims = kd.arm.chain.limits();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(CONFIG_SEED);
        let qs: Vec<Vec<f64>> = (0..configs).map(|_| lims.iter().map(|(lo, hi)| rng.random_range(*lo..*hi).to_degrees()).collect()).collect();
        let (valid_kd, kd_secs) = fastest_of(PASSES, || qs.iter().filter(|q| kd.is_valid(q)).count());
        let kd_rate = configs as f64 / kd_secs;
        let n = naive_configs.min(configs);
        let t1 = std::time::Instant::now();
        let valid_naive = qs[..n].iter().filter(|q| naive.is_valid(q)).count();
        let naive_rate = n as f64 / t1.elapsed().as_secs_f64();
        let agree = qs[..n].iter().filter(|q| kd.is_valid(q) == naive.is_valid(q)).count();
        let (grid_verdicts, grid_secs) = fastest_of(PASSES, || qs.iter().map(|q| grid.is_valid(q)).collect::<Vec<bool>>());
        let grid_rate = configs as f64 / grid_secs;
        let grid_agree_kd = qs.iter().zip(&grid_verdicts).filter(|(q, g)| kd.is_valid(q) == **g).count();
        let grid_agree_naive = qs[..n].iter().zip(&grid_verdicts).filter(|(q, g)| naive.is_valid(q) == **g).count();
        let near = near_contact(&kd, &qs, n / 2);
        let near_agree = near.iter().filter(|q| {
            let g = grid.is_valid(q);
            g == kd.is_valid(q) && g == naive.is_valid(q)
        });
        let near_agree = near_agree.count();
        let g = grid.grid();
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
            grid_rate,
            grid_build_s,
            grid_cells: g.map_or((0, 0), |g| (g.cells(), g.bytes())),
            grid_cell: g.map_or(0.0, |g| g.cell()),
            grid_agree_kd,
            grid_agree_naive,
            near: (near.len(), near_agree),
        });
    }
    Ok(out)
}

/// The table `bench cd` prints.
pub fn render_cd(rows: &[CdBench]) -> String {
    let mut s =
        format!("{:<12} {:>9} {:>14} {:>14} {:>12} {:>10} {:>10}\n", "scene", "points", "grid CD/s", "KD-tree CD/s", "naive CD/s", "grid/KD", "KD/naive");
    for r in rows {
        s += &format!(
            "{:<12} {:>9} {:>14.0} {:>14.0} {:>12.0} {:>9.1}x {:>9.0}x\n",
            r.scene,
            r.points,
            r.grid_rate,
            r.kd_rate,
            r.naive_rate,
            r.grid_rate / r.kd_rate,
            r.kd_rate / r.naive_rate
        );
        s += &format!(
            "{:<12} valid {}/{} (KD), {}/{} (naive); KD and naive agree on {}/{}; grid agrees with KD on {}/{}, with naive on {}/{}, all three on {}/{} near contact\n",
            "", r.valid_kd, r.configs, r.valid_naive, r.naive_configs, r.agree, r.naive_configs, r.grid_agree_kd, r.configs, r.grid_agree_naive, r.naive_configs, r.near.1, r.near.0
        );
        s += &format!(
            "{:<12} grid: cell {:.3}, {} cells, {:.1} MiB, built in {:.3} s\n",
            "",
            r.grid_cell,
            r.grid_cells.0,
            r.grid_cells.1 as f64 / (1u64 << 20) as f64,
            r.grid_build_s
        );
    }
    s
}
