//! Deterministic generator of the smoothing study's twelve maps (thesis Appendix I,
//! Figs 35–37): rectangular obstacles at three densities, a start and a goal per map, and
//! map 6 built as a "bug trap" (thesis Fig. 42).
//!
//! Every accepted map is *proved* solvable: RRT-Connect must solve it from every one of
//! [`PROOF_SEEDS`] seeds within a small fraction of the study's iteration limit, otherwise
//! the map is discarded and the next candidate drawn. The bug trap is additionally required
//! to cost the goal-biased RRT many times the CD calls RRT-Connect needs. Of several
//! start/goal pairs per layout, the one RRT-Connect finds hardest is kept, so that no map
//! is a near-straight-line problem.

use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rayon::prelude::*;

use crate::base::seed::trial_seed;
use crate::base::{euclidean, write_bytes_atomically, Error, InputError, Result};
use crate::collision::{CountingChecker, MotionValidator, PlanarArmChecker, ValidityChecker};
use crate::planner::{self, GoalBiasedRrt, OwnSettings, Planner, PlannerSettings, Problem, RrtConnect, RrtSettings, Status};
use crate::world::bitmap::{OccupancyMap, Rect};
use crate::world::map_file::{DensityLevel, MapFile};
use crate::world::PlanarArm;

/// Map side, pixels (thesis: 1000 × 1000).
pub const MAP_SIZE: u32 = 1000;
/// Seeds of the solvability proof.
pub const PROOF_SEEDS: u64 = 12;
/// RRT-Connect must solve each proof run within this many iterations (a tenth of what the
/// study allows, so the study's RRT-Connect runs have a wide margin).
pub const PROOF_ITERATIONS: u64 = 2_500;
/// Iteration budget of the goal-biased runs that measure the bug trap.
pub const BUG_TRAP_ITERATIONS: u64 = 50_000;
/// Start/goal pairs drawn per candidate layout; the hardest solvable one is kept.
pub const PAIRS: usize = 8;
/// The bug trap must cost the goal-biased RRT at least this many times RRT-Connect's median CD calls.
pub const BUG_TRAP_MIN_CD_RATIO: f64 = 8.0;

/// One generated map: its file contents and bitmap.
pub struct GeneratedMap {
    /// The TOML contents (image name `map_NN.png`).
    pub spec: MapFile,
    /// The bitmap.
    pub grid: OccupancyMap,
    /// Candidates drawn before this one was accepted (including it).
    pub attempts: u32,
    /// Median CD calls of the proof runs: (RRT-Connect, goal-biased RRT or 0 when not measured).
    pub median_cd: (u64, u64),
}

/// Density level of map `id` (1–4 low, 5–8 medium, 9–12 high).
pub fn level_of(id: i64) -> DensityLevel {
    match id {
        ..=4 => DensityLevel::Low,
        5..=8 => DensityLevel::Medium,
        _ => DensityLevel::High,
    }
}

/// Map number of the bug trap.
pub const BUG_TRAP_MAP: i64 = 6;

fn rect_count(level: DensityLevel, rng: &mut Pcg64) -> usize {
    match level {
        DensityLevel::Low => rng.random_range(9..=11),
        DensityLevel::Medium => rng.random_range(18..=22),
        DensityLevel::High => rng.random_range(30..=36),
    }
}

/// A random rectangle whose centre lies in the arm's annulus and which keeps clear of the base.
fn random_rect(arm: &PlanarArm, rng: &mut Pcg64, keep_out: &[Rect]) -> Option<Rect> {
    let reach: f64 = arm.link_lengths.iter().sum();
    for _ in 0..200 {
        let r = rng.random_range(0.3 * reach..1.05 * reach);
        let t = rng.random_range(0.0..std::f64::consts::TAU);
        let (w, h) = (rng.random_range(30.0..150.0), rng.random_range(30.0..150.0));
        let (cx, cy) = (arm.base[0] + r * t.cos(), arm.base[1] + r * t.sin());
        let x0 = (cx - w / 2.0).clamp(0.0, MAP_SIZE as f64) as u32;
        let y0 = (cy - h / 2.0).clamp(0.0, MAP_SIZE as f64) as u32;
        let x1 = (cx + w / 2.0).clamp(0.0, MAP_SIZE as f64) as u32;
        let y1 = (cy + h / 2.0).clamp(0.0, MAP_SIZE as f64) as u32;
        if x1 <= x0 + 5 || y1 <= y0 + 5 {
            continue;
        }
        let rect = Rect { x0, y0, x1, y1 };
        // Keep a disc of 0.3 × reach around the base free, so link 1 can always turn somewhat.
        let nx = arm.base[0].clamp(x0 as f64, x1 as f64);
        let ny = arm.base[1].clamp(y0 as f64, y1 as f64);
        if ((nx - arm.base[0]).powi(2) + (ny - arm.base[1]).powi(2)).sqrt() < 0.3 * reach {
            continue;
        }
        if keep_out.iter().any(|k| overlaps(k, &rect)) {
            continue;
        }
        return Some(rect);
    }
    None
}

fn overlaps(a: &Rect, b: &Rect) -> bool {
    a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1
}

fn random_valid(checker: &PlanarArmChecker, rng: &mut Pcg64) -> Option<Vec<f64>> {
    let b = checker.arm().bounds();
    (0..5000).find_map(|_| {
        let q: Vec<f64> = b.lo.iter().zip(&b.hi).map(|(l, h)| rng.random_range(*l..*h).round()).collect();
        checker.is_valid(&q).then_some(q)
    })
}

/// Median CD calls of `algorithm` over the proof seeds, or `None` when a run failed
/// (only a failure of RRT-Connect rejects a map).
fn proof_runs(checker: &PlanarArmChecker, problem: &Problem, settings: &PlannerSettings, algorithm: &dyn Planner, seed: u64) -> (Vec<u64>, usize) {
    let results: Vec<(Status, u64)> = (0..PROOF_SEEDS)
        .into_par_iter()
        .map(|k| {
            let mut rng = Pcg64::seed_from_u64(trial_seed(seed, &format!("proof={k}")));
            let o = planner::plan_to(algorithm, problem, settings, checker, &mut rng);
            (o.status, o.stats.cd_calls)
        })
        .collect();
    let fails = results.iter().filter(|r| r.0 != Status::Solved).count();
    let mut cds: Vec<u64> = results.iter().map(|r| r.1).collect();
    cds.sort_unstable();
    (cds, fails)
}

/// The upper median of sorted CD counts: the generator's recorded rule (the committed maps
/// were chosen by it; `crate::base::stats::median` would pick other maps).
fn median(v: &[u64]) -> u64 {
    v[v.len() / 2]
}

/// Adds the bug-trap cup around the distal link of `q_goal`: two walls beside the last link
/// and a floor under its tip, open only on the side the link enters from.
fn cup_for(arm: &PlanarArm, q_goal: &[f64]) -> Vec<Rect> {
    let pts = arm.forward(q_goal);
    let tip = pts[pts.len() - 1];
    let (gap, wall, depth, floor_gap) = (34.0, 14.0, 70.0, 10.0);
    let r = |x0: f64, y0: f64, x1: f64, y1: f64| Rect {
        x0: x0.max(0.0) as u32,
        y0: y0.max(0.0) as u32,
        x1: x1.min(MAP_SIZE as f64) as u32,
        y1: y1.min(MAP_SIZE as f64) as u32,
    };
    let (xl, xr) = (tip[0] - gap / 2.0, tip[0] + gap / 2.0);
    let yb = tip[1] - floor_gap;
    vec![r(xl - wall, yb - wall, xl, tip[1] + depth), r(xr, yb - wall, xr + wall, tip[1] + depth), r(xl - wall, yb - wall, xr + wall, yb)]
}

/// A goal whose distal link points straight down (−y), so the cup walls are axis-aligned.
fn bug_trap_goal(arm: &PlanarArm, rng: &mut Pcg64) -> Option<Vec<f64>> {
    let b = arm.bounds();
    for _ in 0..1000 {
        let q1: f64 = rng.random_range(b.lo[0]..b.hi[0]).round();
        let q2: f64 = rng.random_range(b.lo[1]..b.hi[1]).round();
        let mut q3 = -90.0 - q1 - q2;
        while q3 > 180.0 {
            q3 -= 360.0;
        }
        while q3 < -180.0 {
            q3 += 360.0;
        }
        let q = vec![q1, q2, q3];
        if !b.contains(&q) {
            continue;
        }
        let pts = arm.forward(&q);
        let tip = pts[3];
        // Tip well inside the map, and the wrist above the cup (link 2 must not dive into it).
        if tip[0] < 60.0 || tip[0] > 940.0 || tip[1] < 60.0 || tip[1] > 860.0 || pts[1][1] < tip[1] + 120.0 {
            continue;
        }
        return Some(q);
    }
    None
}

/// Generates map `id` from `seed`.
pub fn generate_map(seed: u64, id: i64, arm: &PlanarArm, settings: &PlannerSettings) -> Option<GeneratedMap> {
    let level = if id == BUG_TRAP_MAP { DensityLevel::Medium } else { level_of(id) };
    let mut proof = settings.clone();
    proof.time_limit_s = f64::INFINITY;
    let proof_limit = PROOF_ITERATIONS;
    let mut best_trap: Option<(f64, GeneratedMap)> = None;
    for attempt in 1..=400u32 {
        let mut rng = Pcg64::seed_from_u64(trial_seed(seed, &format!("map={id};attempt={attempt}")));
        let mut grid = OccupancyMap::empty(MAP_SIZE, MAP_SIZE);
        let mut rects = Vec::new();
        let mut q_goal_fixed = None;
        if id == BUG_TRAP_MAP {
            let Some(q) = bug_trap_goal(arm, &mut rng) else { continue };
            rects.extend(cup_for(arm, &q));
            q_goal_fixed = Some(q);
        }
        let keep_out: Vec<Rect> =
            rects.iter().map(|r| Rect { x0: r.x0.saturating_sub(60), y0: r.y0.saturating_sub(60), x1: r.x1 + 60, y1: r.y1 + 60 }).collect();
        for _ in 0..rect_count(level, &mut rng) {
            if let Some(r) = random_rect(arm, &mut rng, &keep_out) {
                rects.push(r);
            }
        }
        for r in &rects {
            grid.fill_rect(*r);
        }
        let checker = PlanarArmChecker::new(arm.clone(), grid.clone());
        let mut p = proof.clone();
        p.max_iterations = proof_limit;
        // Draw up to PAIRS start/goal pairs; keep the hardest (highest median CD calls) that
        // RRT-Connect solves from every proof seed.
        let mut best: Option<(Vec<f64>, Vec<f64>, Vec<u64>)> = None;
        for pair in 0..PAIRS {
            let q_goal = match &q_goal_fixed {
                Some(q) if checker.is_valid(q) => q.clone(),
                Some(_) => break,
                None => match random_valid(&checker, &mut rng) {
                    Some(q) => q,
                    None => break,
                },
            };
            let Some(q_init) = (0..200).find_map(|_| {
                let q = random_valid(&checker, &mut rng)?;
                let c = CountingChecker::new(&checker);
                let far = euclidean(&q, &q_goal) >= 150.0;
                // Blocked both at 1° and at the study's own segment resolution, so that no map
                // is solved by the straight line.
                let blocked =
                    !MotionValidator::new(&c, 1.0).check_motion(&q, &q_goal) && !MotionValidator::new(&c, settings.resolution()).check_motion(&q, &q_goal);
                (far && blocked).then_some(q)
            }) else {
                continue;
            };
            let problem = Problem { start: q_init.clone(), goal: q_goal.clone(), bounds: arm.bounds() };
            let (cds, fails) = proof_runs(&checker, &problem, &p, &RrtConnect, trial_seed(seed, &format!("map={id};proof;pair={pair}")));
            if fails == 0 && best.as_ref().is_none_or(|b| median(&cds) > median(&b.2)) {
                best = Some((q_init, q_goal, cds));
            }
            if id == BUG_TRAP_MAP && best.is_some() {
                break;
            }
        }
        let Some((q_init, q_goal, cd_connect)) = best else { continue };
        let problem = Problem { start: q_init.clone(), goal: q_goal.clone(), bounds: arm.bounds() };
        let mut spec = MapFile {
            id,
            level,
            image: format!("map_{id:02}.png"),
            q_init_deg: q_init,
            q_goal_deg: q_goal,
            density: (grid.density() * 1e4).round() / 1e4,
            bug_trap: id == BUG_TRAP_MAP,
            note: String::new(),
            obstacles: rects,
        };
        if id != BUG_TRAP_MAP {
            spec.note = format!("RRT-Connect solved all {PROOF_SEEDS} proof runs within {proof_limit} iterations; median {} CD calls", median(&cd_connect));
            return Some(GeneratedMap { spec, grid, attempts: attempt, median_cd: (median(&cd_connect), 0) });
        }
        let mut gb = proof.clone();
        gb.max_iterations = BUG_TRAP_ITERATIONS;
        let (cd_gb, gb_fails) = proof_runs(
            &checker,
            &problem,
            &gb,
            &GoalBiasedRrt(RrtSettings::from_table(&gb.own).unwrap_or_default()),
            trial_seed(seed, &format!("map={id};trap")),
        );
        let ratio = median(&cd_gb) as f64 / median(&cd_connect).max(1) as f64;
        spec.note = format!(
            "bug trap: goal inside a cup open towards +y; over {PROOF_SEEDS} seeds RRT-Connect median {} CD calls (all solved), goal-biased RRT median {} ({gb_fails} failed at {} iterations), ratio {ratio:.1}",
            median(&cd_connect),
            median(&cd_gb),
            gb.max_iterations
        );
        let g = GeneratedMap { spec, grid, attempts: attempt, median_cd: (median(&cd_connect), median(&cd_gb)) };
        if ratio >= BUG_TRAP_MIN_CD_RATIO {
            return Some(g);
        }
        if best_trap.as_ref().is_none_or(|(r, _)| ratio > *r) {
            best_trap = Some((ratio, g));
        }
        if attempt >= 60 {
            break;
        }
    }
    best_trap.map(|(_, g)| g)
}

/// Writes maps `only` (default 1–12) of the experiment at `exp_path`, generated from `seed`,
/// as PNG + TOML into `out` (default the experiment's maps folder); returns one line per map.
pub fn generate_maps(seed: u64, exp_path: &Path, out: Option<PathBuf>, only: &[i64]) -> Result<Vec<String>> {
    let exp = super::planar::read_planar(exp_path)?;
    // The proofs run the thesis's planners: their settings must be valid ones.
    crate::planner::Registry::builtin()
        .check_settings(&exp.file.planner.own)
        .map_err(|e| InputError::new(exp_path, format!("planner.{}", e.key), e.message))?;
    let world = &exp.file.world;
    let dir = out.unwrap_or_else(|| super::planar::maps_dir(exp_path, world));
    let ids: Vec<i64> = if only.is_empty() { (1..=12).collect() } else { only.to_vec() };
    if let Some(bad) = ids.iter().find(|i| !(1..=12).contains(*i)) {
        return Err(InputError::flag("--only", format!("map numbers run from 1 to 12, got {bad}")).into());
    }
    let mut lines = Vec::new();
    for id in ids {
        let g = generate_map(seed, id, &world.arm, &exp.file.planner).ok_or_else(|| Error::failed(format!("no acceptable candidate for map {id}")))?;
        let png = dir.join(&g.spec.image);
        let toml_path = super::planar::map_path(&dir, id);
        let text = format!(
            "# Generated by `reachgrasp maps generate --seed {seed}` (reachgrasp {}).\n{}",
            env!("CARGO_PKG_VERSION"),
            toml::to_string(&g.spec).map_err(|e| Error::failed(e.to_string()))?
        );
        write_bytes_atomically(&png, &g.grid.to_png_bytes())?;
        write_bytes_atomically(&toml_path, text.as_bytes())?;
        lines.push(format!(
            "map {id:>2} ({:<6}) density {:.3}, {} candidates, median CD calls RRT-Connect {}{}",
            g.spec.level.name(),
            g.spec.density,
            g.attempts,
            g.median_cd.0,
            if g.median_cd.1 > 0 { format!(", goal-biased RRT {}", g.median_cd.1) } else { String::new() }
        ));
    }
    Ok(lines)
}
