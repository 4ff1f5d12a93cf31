//! A study kind written outside the harness, with only its public API: a point robot in the
//! unit square among discs (`world.kind = "point-discs"`), planned by any registered
//! configuration planner, with one column of its own, `min_clearance` (the raw path's least
//! distance to a disc edge). Registered beside the runner's kinds and run through the same
//! sweep, rows, metadata and Parquet writer as the thesis's studies.
//!
//! ```sh
//! cargo run --release --example own_kind      # writes results/point-discs/runs.parquet
//! ```
//!
//! docs/EXTENDING.md walks through it; `tests/it/extending.rs` runs it in `make test`.

use std::path::Path;
use std::sync::Arc;

use rand::SeedableRng;
use rand_pcg::Pcg64;
use reachgrasp::base::JointBounds;
use reachgrasp::collision::ValidityChecker;
use reachgrasp::planner::{self, GoalKind, Planner, Problem};
use reachgrasp::runner::experiment::{check_no_grasp, PlannerCache};
use reachgrasp::runner::kind::{KindOf, Kinds};
use reachgrasp::runner::{
    record_trial, DesignPoint, Experiment, Factor, FactorValues, Identity, OutputOptions, RunOptions, RunReport, Study, Trial, TrialOutput, WorldKind,
};
use reachgrasp::store::{Format, Row};
use serde::{Deserialize, Serialize};

reachgrasp::row_schema! {
    /// The point-discs kind's own column.
    pub struct PointColumns {
        /// Least distance of the raw path's vertices to a disc edge (null without a path or without discs).
        pub min_clearance: Option<f64>,
    }
}

/// `[world]` of a point-discs study.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointWorld {
    /// `point-discs`.
    pub kind: WorldKind,
    /// Disc centres and radii, `[x, y, r]`, in the unit square (scaled to 0–100 degrees of
    /// "joint" range, so the shared ε of 10 is a tenth of the square).
    pub discs: Vec<[f64; 3]>,
}

/// The checker: a configuration is valid outside every disc.
pub struct Discs(Vec<[f64; 3]>);

impl ValidityChecker for Discs {
    fn dim(&self) -> usize {
        2
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        self.0.iter().all(|d| (q[0] - d[0]).hypot(q[1] - d[1]) > d[2])
    }
}

/// A resolved point-discs study: its planners (by the `algorithm` factor) and the number of
/// discs each trial keeps (the `discs` factor: the first n of the list).
pub struct PointStudy {
    exp: Experiment<PointWorld>,
    trials: Vec<Trial<(Arc<dyn Planner>, usize)>>,
}

impl Study for PointStudy {
    type World = PointWorld;
    type Levels = (Arc<dyn Planner>, usize);
    type Columns = PointColumns;
    const KIND: WorldKind = WorldKind(std::borrow::Cow::Borrowed("point-discs"));
    const FACTORS: &'static [Factor] = &[Factor { name: "algorithm", values: FactorValues::Names }, Factor { name: "discs", values: FactorValues::Numbers }];

    fn resolve(exp: Experiment<PointWorld>, design: Vec<DesignPoint>, opts: &RunOptions) -> reachgrasp::Result<Self> {
        check_no_grasp(&exp)?;
        let mut planners = PlannerCache::new(&exp, &opts.planners, GoalKind::Config)?;
        let mut trials = Vec::new();
        for p in &design {
            let planner = planners.get(&exp, &opts.planners, p)?;
            let n: usize = p.levels[1].0.parse().unwrap_or(usize::MAX);
            if n > exp.file.world.discs.len() {
                let field = format!("blocks[{}].factors.discs", p.block);
                return Err(reachgrasp::InputError::new(&exp.path, field, format!("the world has {} discs", exp.file.world.discs.len())).into());
            }
            trials.push(exp.trial(p, (planner, n)));
        }
        Ok(Self { exp, trials })
    }
    fn experiment(&self) -> &Experiment<PointWorld> {
        &self.exp
    }
    fn trials(&self) -> &[Trial<Self::Levels>] {
        &self.trials
    }
    fn run_trial(&self, trial: &Trial<Self::Levels>) -> TrialOutput<PointColumns> {
        let (planner, n) = &trial.levels;
        let discs = Discs(self.exp.file.world.discs[..*n].to_vec());
        let bounds = JointBounds { lo: vec![0.0, 0.0], hi: vec![100.0, 100.0] };
        let problem = Problem { start: vec![5.0, 5.0], goal: vec![95.0, 95.0], bounds };
        let mut rng = Pcg64::seed_from_u64(trial.seed);
        let outcome = planner::plan_to(planner.as_ref(), &problem, &self.exp.file.planner, &discs, &mut rng);
        let min_clearance = outcome
            .path
            .as_ref()
            .filter(|_| *n > 0)
            .map(|p| p.vertices().iter().flat_map(|v| discs.0.iter().map(move |d| (v[0] - d[0]).hypot(v[1] - d[1]) - d[2])).fold(f64::INFINITY, f64::min));
        let id = Identity { algorithm: planner.name(), environment: format!("discs-{n}"), environment_id: *n as i64, level: 0, level_name: String::new() };
        record_trial(&self.exp, trial, &id, &outcome, &discs, PointColumns { min_clearance })
    }
    fn dof(&self) -> usize {
        2
    }
    fn summary(rows: &[Row<PointColumns>]) -> String {
        let solved = rows.iter().filter(|r| r.core.success).count();
        format!("point-discs: {solved} of {} rows solved\n", rows.len())
    }
}

/// The runner's kinds plus `point-discs`.
pub fn kinds() -> Kinds {
    let mut k = reachgrasp::runner::kind::runner();
    k.register(KindOf::<PointStudy>::boxed());
    k
}

/// Writes a point-discs experiment (RRT-Connect and goal-biased RRT, 0 to 3 discs, `reps`
/// repetitions) into `out` and runs it there: `out/runs.parquet`.
pub fn run(out: &Path, reps: u32, quiet: bool) -> reachgrasp::Result<RunReport> {
    std::fs::create_dir_all(out).map_err(|e| reachgrasp::Error::io(out, e))?;
    let exp = out.join("point-discs.toml");
    let text = format!(
        r#"[study]
name = "point-discs"
master_seed = 7

[world]
kind = "point-discs"
discs = [[50.0, 50.0, 20.0], [25.0, 70.0, 12.0], [70.0, 25.0, 12.0]]

[planner]
epsilon_deg = 5.0
max_iterations = 5000

[smoothing]
methods = ["triple"]

[[blocks]]
name = "main"
repetitions = {reps}
factors.algorithm = ["rrt-connect", "goal-biased-rrt"]
factors.discs = [0, 1, 2, 3]
"#
    );
    std::fs::write(&exp, text).map_err(|e| reachgrasp::Error::io(&exp, e))?;
    let kinds = Arc::new(kinds());
    let opts = RunOptions { quiet, kinds: kinds.clone(), ..Default::default() };
    kinds.run_experiment(&exp, &opts, &OutputOptions::new(Some(out.to_path_buf()), Format::Parquet))
}

#[allow(dead_code)]
fn main() -> reachgrasp::Result<()> {
    let report = run(Path::new("results/point-discs"), 5, false)?;
    println!("{} rows in {}\n{}", report.rows, report.file.display(), report.summary);
    Ok(())
}
