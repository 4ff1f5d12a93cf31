//! Study figures declared in the analysis spec (`[[figures]]`): means with 95 % CIs by
//! category and series (thesis Figs 38, 43, 44), marginal means of a fitted model (Figs
//! 45–46), and paths in a 3-joint configuration space with colliding configurations near the
//! goal shaded (Figs 39–41).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

use crate::analysis::fit::ModelRecord;
use crate::analysis::frame::{Col, Frame};
use crate::base::{InputError, Layout, Result};
use crate::collision::ValidityChecker;
use crate::plots::charts::{self, CSpaceChart, CategoricalChart, Estimate};
use crate::plots::scene_render;
use crate::runner::experiment::{read_as, WorldKind};
use crate::runner::planar::{load_map, map_path, maps_dir, read_planar};
use crate::runner::reach::{ReachStudy, ReachWorld};
use crate::runner::scene::PlanningScene;
use crate::runner::Study;

/// One figure of an analysis spec.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureSpec {
    /// Thesis figure number(s), e.g. "43".
    pub figure: String,
    /// Caption.
    pub title: String,
    /// What is drawn.
    pub kind: FigureKind,
    /// Column summarised (`means`).
    #[serde(default)]
    pub response: Option<String>,
    /// Category column on the x axis (`means`, `emm`).
    #[serde(default)]
    pub x: Option<String>,
    /// Columns whose combinations form the series (`means`, `emm`).
    #[serde(default)]
    pub series: Vec<String>,
    /// Extra filters.
    #[serde(default)]
    pub filters: Vec<String>,
    /// Whether the spec's global filters apply (default true).
    #[serde(default = "yes")]
    pub global_filters: bool,
    /// Bars (default) or connected points.
    #[serde(default = "yes")]
    pub bars: bool,
    /// x-axis title.
    #[serde(default)]
    pub x_label: Option<String>,
    /// y-axis title with unit.
    #[serde(default)]
    pub y_label: Option<String>,
    /// Table number of the model whose marginal means are drawn (`emm`).
    #[serde(default)]
    pub model: Option<String>,
    /// Map number (`cspace`).
    #[serde(default)]
    pub map: Option<i64>,
    /// Design block whose paths are drawn (`cspace`).
    #[serde(default)]
    pub block: Option<String>,
    /// Which path: `raw` or a smoother name (`cspace`, default `triple`).
    #[serde(default)]
    pub path: Option<String>,
    /// Experiment file giving the world (`cspace`, `scene-paths`, `solutions`), relative to
    /// the tree's root.
    #[serde(default)]
    pub experiment: Option<String>,
    /// Half-width of the shaded box around the goal, degrees (`cspace`, default 40).
    #[serde(default)]
    pub shade_radius_deg: Option<f64>,
    /// Scene of a reach-to-grasp study (`scene-paths`, `solutions`).
    #[serde(default)]
    pub scene: Option<String>,
    /// Target in that scene (`scene-paths`, `solutions`).
    #[serde(default)]
    pub target: Option<String>,
    /// Paths drawn per series (`scene-paths`, default 10).
    #[serde(default)]
    pub max_paths: Option<usize>,
    /// A runs column drawn as a level line (its median) for the series that recorded no
    /// progress (`progress`: GR-RRT + triple beside the anytime planner's curves).
    #[serde(default)]
    pub reference: Option<String>,
}

fn yes() -> bool {
    true
}

/// The figure kinds of an analysis spec.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FigureKind {
    /// Means with 95 % CIs by category and series.
    Means,
    /// Estimated marginal means of a fitted model.
    Emm,
    /// Paths in a 3-joint configuration space.
    Cspace,
    /// Box plots by category and series.
    Boxplot,
    /// TCP traces of solved paths in a 3D scene.
    ScenePaths,
    /// The most and least convoluted solutions in a 3D scene.
    Solutions,
    /// An anytime planner's progress (a column of progress.parquet) against time: the median
    /// over each series' runs of the best value reached by then, from the time every run
    /// holds a path.
    Progress,
}

impl FigureKind {
    /// The name in spec files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Means => "means",
            Self::Emm => "emm",
            Self::Cspace => "cspace",
            Self::Boxplot => "boxplot",
            Self::ScenePaths => "scene-paths",
            Self::Solutions => "solutions",
            Self::Progress => "progress",
        }
    }
}

fn sorted_levels(labels: impl Iterator<Item = String>) -> Vec<String> {
    let set: BTreeSet<String> = labels.collect();
    let mut v: Vec<String> = set.into_iter().collect();
    if v.iter().all(|l| l.parse::<f64>().is_ok()) {
        v.sort_by(|a, b| a.parse::<f64>().unwrap_or(0.0).total_cmp(&b.parse::<f64>().unwrap_or(0.0)));
    }
    v
}

fn mean_ci(v: &[f64]) -> Estimate {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return Estimate { mean: m, lo: m, hi: m };
    }
    let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    // n ≥ 2 here, so the t distribution exists; NaN bounds if statrs ever refused it.
    let q = StudentsT::new(0.0, 1.0, n - 1.0).map_or(f64::NAN, |t| t.inverse_cdf(0.975));
    Estimate { mean: m, lo: m - q * sd / n.sqrt(), hi: m + q * sd / n.sqrt() }
}

/// Values of `resp` grouped by (series label, x label); rows with a missing value skipped.
fn cells(f: &Frame, resp: &str, x: &str, series: &[String]) -> Result<BTreeMap<(String, String), Vec<f64>>, InputError> {
    let y = f.num(resp)?;
    let xc = f.col(x)?;
    let sc: Vec<&Col> = series.iter().map(|s| f.col(s)).collect::<Result<_, _>>()?;
    let mut cells: BTreeMap<(String, String), Vec<f64>> = BTreeMap::new();
    for (i, v) in y.iter().enumerate() {
        let (Some(v), Some(xl)) = (v, xc.label(i)) else { continue };
        let Some(sl) = sc.iter().map(|c| c.label(i)).collect::<Option<Vec<_>>>() else { continue };
        cells.entry((sl.join(" + "), xl)).or_default().push(*v);
    }
    Ok(cells)
}

fn means_chart(f: &Frame, spec: &FigureSpec, path: &Path) -> Result<CategoricalChart, InputError> {
    let field = |k: &str| format!("figures[{}].{k}", spec.figure);
    let resp = spec.response.as_ref().ok_or_else(|| InputError::new(path, field("response"), "is required for kind = \"means\""))?;
    let x = spec.x.as_ref().ok_or_else(|| InputError::new(path, field("x"), "is required"))?;
    let cells = cells(f, resp, x, &spec.series)?;
    let cats = sorted_levels(cells.keys().map(|k| k.1.clone()));
    let names = sorted_levels(cells.keys().map(|k| k.0.clone()));
    let series = names.iter().map(|n| (n.clone(), cats.iter().map(|c| cells.get(&(n.clone(), c.clone())).map(|v| mean_ci(v))).collect())).collect();
    Ok(CategoricalChart {
        title: format!("Fig. {} - {}", spec.figure, spec.title),
        x_label: spec.x_label.clone().unwrap_or_else(|| x.clone()),
        y_label: spec.y_label.clone().unwrap_or_else(|| resp.clone()),
        categories: cats,
        series,
        bars: spec.bars,
        from_zero: spec.bars,
    })
}

fn emm_chart(models: &[ModelRecord], spec: &FigureSpec, path: &Path) -> Result<CategoricalChart, InputError> {
    let field = |k: &str| format!("figures[{}].{k}", spec.figure);
    let t = spec.model.as_ref().ok_or_else(|| InputError::new(path, field("model"), "is required for kind = \"emm\""))?;
    let emm = models
        .iter()
        .filter(|m| &m.table == t)
        .find_map(|m| m.emm.as_ref())
        .ok_or_else(|| InputError::new(path, field("model"), format!("no model for table {t} with marginal means")))?;
    let x = spec.x.clone().ok_or_else(|| InputError::new(path, field("x"), "is required"))?;
    let level = |e: &crate::analysis::lm::Emm, f: &str| e.cell.iter().find(|(k, _)| k == f).map(|(_, l)| l.clone()).unwrap_or_default();
    let cats = sorted_levels(emm.iter().map(|e| level(e, &x)));
    let key = |e: &crate::analysis::lm::Emm| spec.series.iter().map(|s| level(e, s)).collect::<Vec<_>>().join(" + ");
    let names = sorted_levels(emm.iter().map(key));
    let series = names
        .iter()
        .map(|n| {
            (
                n.clone(),
                cats.iter()
                    .map(|c| emm.iter().find(|e| &key(e) == n && &level(e, &x) == c).map(|e| Estimate { mean: e.mean, lo: e.ci_low, hi: e.ci_high }))
                    .collect(),
            )
        })
        .collect();
    Ok(CategoricalChart {
        title: format!("Fig. {} - {}", spec.figure, spec.title),
        x_label: spec.x_label.clone().unwrap_or(x),
        y_label: spec.y_label.clone().unwrap_or_else(|| "estimated marginal mean".into()),
        categories: cats,
        series,
        bars: false,
        from_zero: false,
    })
}

fn cspace_chart(layout: &Layout, runs: &Frame, spec: &FigureSpec, spec_path: &Path, paths_file: &Path) -> Result<CSpaceChart> {
    let field = |k: &str| format!("figures[{}].{k}", spec.figure);
    let map = spec.map.ok_or_else(|| InputError::new(spec_path, field("map"), "is required for kind = \"cspace\""))?;
    let exp_path = layout.at(spec.experiment.as_deref().ok_or_else(|| InputError::new(spec_path, field("experiment"), "is required for kind = \"cspace\""))?);
    // Only this map is needed, not the whole study.
    let exp = read_planar(&exp_path)?;
    let mp = map_path(&maps_dir(&exp_path, &exp.file.world), map);
    if !mp.exists() {
        return Err(InputError::new(spec_path, field("map"), format!("map {map} is not in {}", exp_path.display())).into());
    }
    let (loaded, checker) = load_map(&mp, &exp.file.world.arm)?;
    if checker.dim() != 3 {
        return Err(InputError::new(spec_path, field("map"), "C-space figures need a 3-joint arm").into());
    }
    let which = spec.path.clone().unwrap_or_else(|| "triple".into());
    // Trials of this map (and block) with their algorithm.
    let (Col::Num(trial), Col::Num(env)) = (runs.col("trial")?, runs.col("environment_id")?) else {
        return Err(InputError::new(&runs.source, "trial", "trial and environment_id must be numeric").into());
    };
    let alg = runs.col("algorithm")?;
    let block = runs.col("block")?;
    let mut algo_of: BTreeMap<u64, String> = BTreeMap::new();
    for i in 0..runs.len() {
        if env[i] == Some(map as f64) && spec.block.as_ref().is_none_or(|b| block.label(i).as_ref() == Some(b)) {
            if let (Some(t), Some(a)) = (trial[i], alg.label(i)) {
                algo_of.insert(t as u64, a);
            }
        }
    }
    let names: Vec<String> = sorted_levels(algo_of.values().cloned());
    let by_trial = read_paths(paths_file, &algo_of.keys().copied().collect(), &which)?;
    let paths: Vec<(usize, Vec<[f64; 3]>)> = by_trial
        .into_iter()
        .map(|(t, v)| {
            (names.iter().position(|n| *n == algo_of[&t]).unwrap_or(0), v.iter().filter_map(|q| Some([*q.first()?, *q.get(1)?, *q.get(2)?])).collect())
        })
        .collect();
    let m = &loaded.spec;
    let (start, goal) = ([m.q_init_deg[0], m.q_init_deg[1], m.q_init_deg[2]], [m.q_goal_deg[0], m.q_goal_deg[1], m.q_goal_deg[2]]);
    let r = spec.shade_radius_deg.unwrap_or(40.0);
    let step = r / 10.0;
    let mut shaded = Vec::new();
    for i in -10..=10 {
        for j in -10..=10 {
            for k in -10..=10 {
                let q = [goal[0] + i as f64 * step, goal[1] + j as f64 * step, goal[2] + k as f64 * step];
                if !checker.is_valid(&q) {
                    shaded.push(q);
                }
            }
        }
    }
    let b = exp.file.world.arm.bounds();
    Ok(CSpaceChart {
        title: format!("Fig. {} - {}", spec.figure, spec.title),
        ranges: [(b.lo[0], b.hi[0]), (b.lo[1], b.hi[1]), (b.lo[2], b.hi[2])],
        paths,
        series_names: names,
        shaded,
        endpoints: (start, goal),
    })
}

fn box_chart(f: &Frame, spec: &FigureSpec, path: &Path) -> Result<charts::BoxChart, InputError> {
    let field = |k: &str| format!("figures[{}].{k}", spec.figure);
    let resp = spec.response.as_ref().ok_or_else(|| InputError::new(path, field("response"), "is required for kind = \"boxplot\""))?;
    let x = spec.x.as_ref().ok_or_else(|| InputError::new(path, field("x"), "is required"))?;
    let cells = cells(f, resp, x, &spec.series)?;
    let cats = sorted_levels(cells.keys().map(|k| k.1.clone()));
    let names = sorted_levels(cells.keys().map(|k| k.0.clone()));
    let series =
        names.iter().map(|n| (n.clone(), cats.iter().map(|c| cells.get(&(n.clone(), c.clone())).and_then(|v| charts::BoxStats::of(v))).collect())).collect();
    Ok(charts::BoxChart {
        title: format!("Fig. {} - {}", spec.figure, spec.title),
        x_label: spec.x_label.clone().unwrap_or_else(|| x.clone()),
        y_label: spec.y_label.clone().unwrap_or_else(|| resp.clone()),
        categories: cats,
        series,
    })
}

/// Time points of the progress curves: 60, log-spaced from 1 ms to the longest run.
fn time_grid(t_max: f64) -> Vec<f64> {
    let (a, b) = (1e-3f64.ln(), t_max.max(2e-3).ln());
    (0..60).map(|i| (a + (b - a) * i as f64 / 59.0).exp()).collect()
}

fn progress_chart(f: &Frame, spec: &FigureSpec, spec_path: &Path, paths_file: &Path) -> Result<charts::LineChart> {
    use crate::base::stats::median;
    let field = |k: &str| format!("figures[{}].{k}", spec.figure);
    let resp = spec.response.as_ref().ok_or_else(|| InputError::new(spec_path, field("response"), "is required for kind = \"progress\""))?;
    let ext = paths_file.extension().and_then(|e| e.to_str()).unwrap_or("parquet");
    let pfile = paths_file.with_file_name(format!("progress.{ext}"));
    if !pfile.exists() {
        return Err(InputError::new(&pfile, "file", "no progress table beside the runs (a study without an anytime planner)").into());
    }
    let pf = Frame::read(&pfile, None)?;
    let (pt, time, value) = (pf.num("trial")?, pf.num("time_s")?, pf.num(resp)?);
    let mut runs: BTreeMap<u64, Vec<(f64, f64)>> = BTreeMap::new();
    for i in 0..pf.len() {
        if let (Some(t), Some(s), Some(v)) = (pt[i], time[i], value[i]) {
            runs.entry(t as u64).or_default().push((s, v));
        }
    }
    // The series' trials, from the (filtered) runs.
    let trial = f.num("trial")?;
    let labels: Vec<&crate::analysis::frame::Col> = spec.series.iter().map(|c| f.col(c)).collect::<Result<_, _>>()?;
    let mut series: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for i in 0..f.len() {
        let name = labels.iter().map(|c| c.label(i).unwrap_or_default()).collect::<Vec<_>>().join(" ");
        series.entry(name).or_default().push(i);
    }
    let t_max = runs.values().flat_map(|v| v.iter().map(|s| s.0)).fold(0.0, f64::max);
    let grid = time_grid(t_max);
    let reference = spec.reference.as_ref().map(|c| f.num(c)).transpose()?;
    let mut lines = Vec::new();
    for (name, rows) in &series {
        let samples: Vec<&Vec<(f64, f64)>> = rows.iter().filter_map(|&i| trial[i].and_then(|t| runs.get(&(t as u64)))).collect();
        let points: Vec<(f64, f64)> = if samples.is_empty() {
            // No progress: the reference column's median as a level line.
            let Some(r) = reference else { continue };
            let m = median(&rows.iter().filter_map(|&i| r[i]).collect::<Vec<f64>>());
            if !m.is_finite() {
                continue;
            }
            vec![(grid[0], m), (grid[grid.len() - 1], m)]
        } else {
            // The best value each run had reached by t, from the time every run holds a path
            // (earlier, the runs solved first would stand for all).
            grid.iter()
                .filter_map(|&t| {
                    let at: Vec<f64> = samples.iter().filter_map(|s| s.iter().rev().find(|p| p.0 <= t).map(|p| p.1)).collect();
                    (at.len() == samples.len()).then(|| (t, median(&at)))
                })
                .collect()
        };
        let label = if samples.is_empty() { format!("{name} ({})", spec.reference.as_deref().unwrap_or_default()) } else { name.clone() };
        lines.push((label, points));
    }
    Ok(charts::LineChart {
        title: format!("Fig. {} - {}", spec.figure, spec.title),
        x_label: spec.x_label.clone().unwrap_or_else(|| "Planning time [s] (log)".into()),
        y_label: spec.y_label.clone().unwrap_or_else(|| resp.clone()),
        lines,
    })
}

/// Joint paths of `trials` (path kind `which`) from the study's paths file (paths.parquet,
/// or paths.csv beside a CSV run), in vertex order.
fn read_paths(paths_file: &Path, trials: &BTreeSet<u64>, which: &str) -> Result<BTreeMap<u64, Vec<Vec<f64>>>> {
    let pf = Frame::read(paths_file, None)?;
    let pt = pf.num("trial")?;
    let kind = pf.col("path")?;
    let mut qs: Vec<&Vec<Option<f64>>> = Vec::new();
    for j in 1.. {
        match pf.col(&format!("q{j}")) {
            Ok(Col::Num(v)) => qs.push(v),
            _ => break,
        }
    }
    let mut out: BTreeMap<u64, Vec<Vec<f64>>> = BTreeMap::new();
    for i in 0..pf.len() {
        let Some(t) = pt[i].map(|t| t as u64) else { continue };
        if trials.contains(&t) && kind.label(i).as_deref() == Some(which) {
            out.entry(t).or_default().push(qs.iter().map(|c| c[i].unwrap_or(0.0)).collect());
        }
    }
    Ok(out)
}

/// What a 3D figure needs of one scene: the loaded scene, the arm carrying the target's
/// gripper as its tool, and the target's index.
struct FigureScene {
    scene: PlanningScene,
    chain: crate::robot::SerialChain,
    target: usize,
}

fn scene_of(layout: &Layout, spec: &FigureSpec, spec_path: &Path) -> Result<(FigureScene, String, String)> {
    let field = |k: &str| format!("figures[{}].{k}", spec.figure);
    let need =
        |v: &Option<String>, k: &str| v.clone().ok_or_else(|| InputError::new(spec_path, field(k), format!("is required for kind = \"{}\"", spec.kind.name())));
    let (exp, scene, target) = (need(&spec.experiment, "experiment")?, need(&spec.scene, "scene")?, need(&spec.target, "target")?);
    let exp = read_as::<ReachWorld>(&layout.at(&exp), &WorldKind::REACH_TO_GRASP, ReachStudy::FACTORS)?;
    let layout = &exp.layout;
    let ps = PlanningScene::load(layout, &exp.scene_path(&scene))?;
    let ti = ps.target(&target)?;
    let obj = crate::grasp::object::GraspObject::load(layout, ps.file.targets[ti].object.as_deref().unwrap_or_default())?;
    let mut chain = ps.arm.clone();
    chain.tool = obj.gripper.tool_transform();
    Ok((FigureScene { scene: ps, chain, target: ti }, scene, target))
}

/// Rows of `f` in `scene` and `target` that found a path: (trial, algorithm, row index).
fn reach_trials(f: &Frame, scene: &str, target: &str) -> Result<Vec<(u64, String, usize)>> {
    let trial = f.num("trial")?;
    let (sc, tc, alg, ok) = (f.col("scene")?, f.col("target")?, f.col("algorithm")?, f.num("success")?);
    let mut out = Vec::new();
    for i in 0..f.len() {
        if sc.label(i).as_deref() == Some(scene) && tc.label(i).as_deref() == Some(target) && ok[i] == Some(1.0) {
            if let (Some(t), Some(a)) = (trial[i], alg.label(i)) {
                out.push((t as u64, a, i));
            }
        }
    }
    Ok(out)
}

fn scene_paths(layout: &Layout, f: &Frame, spec: &FigureSpec, spec_path: &Path, paths_file: &Path, out: &Path) -> Result<()> {
    let (fs, scene, target) = scene_of(layout, spec, spec_path)?;
    let which = spec.path.clone().unwrap_or_else(|| "triple".into());
    let rows = reach_trials(f, &scene, &target)?;
    let names = sorted_levels(rows.iter().map(|r| r.1.clone()));
    let k = spec.max_paths.unwrap_or(10);
    let mut chosen: BTreeMap<u64, usize> = BTreeMap::new();
    for (ni, n) in names.iter().enumerate() {
        for (t, _, _) in rows.iter().filter(|r| &r.1 == n).take(k) {
            chosen.insert(*t, ni);
        }
    }
    let paths = read_paths(paths_file, &chosen.keys().copied().collect(), &which)?;
    let traces: Vec<(usize, Vec<nalgebra::Vector3<f64>>)> = paths.iter().map(|(t, q)| (chosen[t], fs.chain.tcp_trace(q, 2.0))).collect();
    let (file, clouds) = (&fs.scene.file, &fs.scene.clouds);
    let view = scene_render::SceneView {
        title: format!("Fig. {} - {} ({} paths per algorithm, {which})", spec.figure, spec.title, k),
        obstacles: &clouds.obstacles,
        targets: &clouds.targets[fs.target],
        arm: fs.chain.polyline(&file.q_init_deg),
        lo: file.workspace_min,
        hi: file.workspace_max,
        unit: file.unit.clone(),
        paths: traces,
        series_names: names,
    };
    crate::base::fs::produce_atomically(&out.with_extension("png"), |p| scene_render::render_scene(&view, p))?;
    crate::base::fs::produce_atomically(&out.with_extension("svg"), |p| scene_render::render_scene_svg(&view, p))
}

fn solutions(layout: &Layout, f: &Frame, spec: &FigureSpec, spec_path: &Path, paths_file: &Path, out: &Path) -> Result<()> {
    let (fs, scene, target) = scene_of(layout, spec, spec_path)?;
    let which = spec.path.clone().unwrap_or_else(|| "triple".into());
    let rows = reach_trials(f, &scene, &target)?;
    let (nde, ndcb) = (f.num("nd_e")?, f.num("nd_cb")?);
    // The most and the least convoluted solutions, as the thesis's two examples.
    let scored: Vec<(u64, f64, f64)> = rows.iter().filter_map(|(t, _, i)| Some((*t, nde[*i]?, ndcb[*i]?))).collect();
    let hi = scored.iter().max_by(|a, b| a.1.total_cmp(&b.1));
    let lo = scored.iter().filter(|s| s.1 > 0.0).min_by(|a, b| a.1.total_cmp(&b.1)).or_else(|| scored.iter().min_by(|a, b| a.1.total_cmp(&b.1)));
    let picks: Vec<&(u64, f64, f64)> = [hi, lo].into_iter().flatten().collect();
    let paths = read_paths(paths_file, &picks.iter().map(|p| p.0).collect(), &which)?;
    let sols: Vec<scene_render::Solution> = picks
        .iter()
        .filter_map(|p| {
            let q = paths.get(&p.0)?;
            Some(scene_render::Solution {
                label: format!("trial {}: ND_e = {:.2}, ND_cb = {:.2}", p.0, p.1, p.2),
                tcp: fs.chain.tcp_trace(q, 2.0),
                arm: fs.chain.polyline(q.last()?),
                q: q.clone(),
            })
        })
        .collect();
    if sols.is_empty() {
        return Err(InputError::new(spec_path, format!("figures[{}]", spec.figure), format!("no solved path in scene `{scene}` for target `{target}`")).into());
    }
    let title = format!("Fig. {} - {}", spec.figure, spec.title);
    let (obstacles, targets) = (&fs.scene.clouds.obstacles, &fs.scene.clouds.targets[fs.target]);
    crate::base::fs::produce_atomically(&out.with_extension("png"), |p| scene_render::render_solutions(&title, &sols, obstacles, targets, p))?;
    crate::base::fs::produce_atomically(&out.with_extension("svg"), |p| scene_render::render_solutions_svg(&title, &sols, obstacles, targets, p))
}

/// Draws every figure into `out`; of the frames `(base, all)`, `base` has the spec's global
/// filters applied, `all` not. Returns the stems written.
pub fn draw_all(
    layout: &Layout,
    specs: &[FigureSpec],
    spec_path: &Path,
    (base, all): (&Frame, &Frame),
    models: &[ModelRecord],
    paths_file: &Path,
    out: &Path,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out).map_err(|e| InputError::new(out, "output", format!("cannot write here: {e}")))?;
    let mut written = Vec::new();
    for s in specs {
        let stem = out.join(format!("fig_{}", s.figure.replace([' ', '/', ','], "_")));
        let frame = if s.global_filters { base } else { all };
        let f = frame.apply_filters(&s.filters, spec_path, &format!("figures[{}].filters", s.figure))?;
        match s.kind {
            FigureKind::Means => charts::write_categorical(&stem, &means_chart(&f, s, spec_path)?)?,
            FigureKind::Emm => charts::write_categorical(&stem, &emm_chart(models, s, spec_path)?)?,
            FigureKind::Cspace => charts::write_cspace(&stem, &cspace_chart(layout, &f, s, spec_path, paths_file)?)?,
            FigureKind::Boxplot => charts::write_boxes(&stem, &box_chart(&f, s, spec_path)?)?,
            FigureKind::ScenePaths => scene_paths(layout, &f, s, spec_path, paths_file, &stem)?,
            FigureKind::Solutions => solutions(layout, &f, s, spec_path, paths_file, &stem)?,
            FigureKind::Progress => charts::write_lines(&stem, &progress_chart(&f, s, spec_path, paths_file)?)?,
        }
        written.push(stem);
    }
    Ok(written)
}
