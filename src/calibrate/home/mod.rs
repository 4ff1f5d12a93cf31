//! The home compositions (thesis §4.3, Fig. 22) and the arm's initial configuration, searched
//! so the home study meets the thesis's *calibration targets* (§4.6): 45.5 % line-of-sight
//! paths overall with compositions #1 and #3 all line of sight, and mean ND_e and ND_cb of
//! about 0.66 over all paths. The thesis publishes neither the layouts nor q_init; it says a
//! table, wooden cubes, the mug and the pan in one pose per composition, #1 without obstacles,
//! #3 with the handle towards a cube, and "diverse reachability".
//!
//! The search (`experiments/calibration/home-difficulty.toml`, `reachgrasp calibrate home`):
//! for each of `q_init_candidates` seeded initial configurations, `candidates` seeded
//! compositions per composition slot (the objects' shared pose on the table; towers of cubes
//! around it, or the cube at the handle for #3), each planned `repetitions` times per
//! algorithm and object by the home study's own machinery on a calibration seed set; per
//! q_init the combination of one candidate per slot closest to the targets; the best q_init
//! overall. Candidates are built by rules (cubes on the table, clear of the objects and of
//! each other, the arm free at q_init), never filtered by an outcome the search does not
//! score: path success, grasp success and planning time (held-out findings F6–F8, Tables
//! 1–3) are recorded but not read. Every candidate and its scores go to
//! `results/calibration/<name>/candidates.csv`, the chosen compositions to `chosen/`, and
//! `--write` puts them into `experiments/scenes/` with a header naming the run.

pub mod geometry;
pub mod hardest;
pub mod output;
pub mod schema;
pub mod scoring;

use std::collections::BTreeMap;
use std::path::Path;

use crate::base::seed::{fnv1a, splitmix64};
use crate::base::{write_bytes_atomically, InputError, IoContext, Layout, Result};
use crate::collision::ValidityChecker;
use crate::runner::experiment::Experiment;
use crate::runner::reach::{ReachRow, ReachStudy};
use crate::runner::scene::PlanningScene;
use crate::runner::{self, RunOptions, Study};
pub use geometry::{Candidate, HomeSearch, Stack};
use output::{candidates_csv, fmt_q, render, write_scene};
use rand::SeedableRng;
use rand_pcg::Pcg64;
pub use schema::{Composition, CubeRanges, ObjectRanges, QInitRanges, SearchFile, SearchSection, Targets};
pub use scoring::{choose, objective, scores, Pick, Scores, SearchRun};

/// Plans every scene of `scenes_dir` named in `names` with the home study's experiment
/// (its algorithms and targets), `reps` times each, master seed `seed`; rows by scene.
fn plan_scenes(search: &HomeSearch, names: &[String], scenes_dir: &Path, reps: u32, seed: u64, opts: &RunOptions) -> Result<BTreeMap<String, Vec<ReachRow>>> {
    let study = home_study(search, names, scenes_dir, reps, seed, opts)?;
    let sweep = runner::sweep(&study, opts)?;
    let mut by: BTreeMap<String, Vec<ReachRow>> = BTreeMap::new();
    for r in sweep.rows {
        by.entry(r.core.environment.clone()).or_default().push(r);
    }
    Ok(by)
}

/// Per scene of `names`: the least share, over its algorithms × objects, of the `draws` seeded
/// goal draws with an IK solution within the joint limits that also have a collision-free one
/// (what the planner would take as goal roots): how much of the reachable grasping the cubes
/// leave. Nothing is planned.
fn reachability(
    search: &HomeSearch,
    names: &[String],
    scenes_dir: &Path,
    draws: u32,
    seed: u64,
    opts: &RunOptions,
) -> Result<BTreeMap<String, BTreeMap<String, f64>>> {
    let study = home_study(search, names, scenes_dir, 1, seed, opts)?;
    let res = &study.res;
    let mut shares: BTreeMap<String, BTreeMap<String, f64>> = BTreeMap::new();
    for trial in &study.trials {
        let t = &trial.levels;
        let learned = &res.models[&t.object];
        let approach = if res.grasp.final_approach { learned.object.gripper.approach_offset() } else { 0.0 };
        let object_pose = res.scenes[&t.scene.0].scene.file.targets[t.target].object_pose();
        let mut sampler = crate::planner::pose_goals::PoseGoalSampler {
            source: t.pose_source(&learned.model),
            object_pose,
            ik: res.solver(t),
            approach_offset: approach,
            approach_check: None,
            grader: None,
        };
        let checker = res.checker(t);
        let mut rng = Pcg64::seed_from_u64(trial.seed);
        let mut out = Vec::new();
        let (mut hit, mut solvable) = (0u32, 0u32);
        for _ in 0..draws {
            out.clear();
            crate::planner::GoalSampler::sample_goals(&mut sampler, &mut rng, &mut out);
            if !out.is_empty() {
                solvable += 1;
                if out.iter().any(|q| checker.is_valid(q)) {
                    hit += 1;
                }
            }
        }
        let share = if solvable == 0 { 0.0 } else { hit as f64 / solvable as f64 };
        shares.entry(t.scene.0.clone()).or_default().insert(format!("{} x {}", t.algorithm.name(), t.object), share);
    }
    Ok(shares)
}

/// The least over a scene's algorithms × objects of its share, or of its share relative to
/// `bare`'s (the same pose without cubes; a pair the bare table already blocks entirely
/// counts as kept).
fn least_share(scene: Option<&BTreeMap<String, f64>>, bare: Option<&BTreeMap<String, f64>>) -> f64 {
    let Some(scene) = scene else { return 0.0 };
    scene
        .iter()
        .map(|(k, &v)| match bare {
            None => v,
            Some(b) => match b.get(k).copied() {
                Some(r) if r > 0.0 => v / r,
                Some(_) => 1.0,
                None => 0.0,
            },
        })
        .fold(1.0, f64::min)
}

/// The home study's experiment over the scenes `names` of `scenes_dir`, one block of `reps`.
fn home_study(search: &HomeSearch, names: &[String], scenes_dir: &Path, reps: u32, seed: u64, opts: &RunOptions) -> Result<ReachStudy> {
    let exp_path = search.path.parent().unwrap_or(Path::new(".")).join(&search.file.search.experiment);
    let mut doc: toml::Table = crate::base::read_toml(&exp_path, "experiment file")?;
    let first = doc.get("blocks").and_then(|b| b.as_array()).and_then(|b| b.first()).and_then(|b| b.get("factors")).cloned();
    let factors = first.and_then(|f| f.as_table().cloned()).ok_or_else(|| InputError::new(&exp_path, "blocks[0].factors", "the home study needs a block"))?;
    let mut block = toml::Table::new();
    block.insert("name".into(), "calibration".into());
    block.insert("repetitions".into(), (reps as i64).into());
    let mut f = toml::Table::new();
    f.insert("algorithm".into(), factors.get("algorithm").cloned().unwrap_or(toml::Value::Array(Vec::new())));
    f.insert("scene".into(), toml::Value::Array(names.iter().map(|n| n.clone().into()).collect()));
    f.insert("target".into(), factors.get("target").cloned().unwrap_or(toml::Value::Array(Vec::new())));
    block.insert("factors".into(), f.into());
    doc.insert("blocks".into(), toml::Value::Array(vec![block.into()]));
    if let Some(st) = doc.get_mut("study").and_then(|s| s.as_table_mut()) {
        st.insert("master_seed".into(), ((seed >> 1) as i64).into());
        st.insert("name".into(), format!("{}-calibration", search.file.search.name).into());
    }
    let abs = std::fs::canonicalize(scenes_dir).at(scenes_dir)?;
    if let Some(w) = doc.get_mut("world").and_then(|s| s.as_table_mut()) {
        w.insert("scenes_dir".into(), abs.display().to_string().into());
    }
    let text = toml::to_string(&doc).map_err(|e| InputError::new(&exp_path, "file", e.to_string()))?;
    runner::resolve(Experiment::parse(&exp_path, text, ReachStudy::FACTORS)?, opts)
}

/// Runs the search at `path`; with `write`, puts the chosen compositions into
/// `experiments/scenes/`.
pub fn run(layout: &Layout, path: &Path, write: bool, opts: &RunOptions) -> Result<(SearchRun, String)> {
    let search = HomeSearch::load(layout, path)?;
    let s = &search.file.search;
    let out = search.out_dir(layout);
    let work = out.join("candidates");
    if work.exists() {
        std::fs::remove_dir_all(&work).at(&work)?;
    }
    std::fs::create_dir_all(&work).at(&work)?;
    let quiet = RunOptions { quiet: true, ..opts.clone() };
    let started = std::time::Instant::now();
    let mut candidates: Vec<(Candidate, Scores)> = Vec::new();
    let mut per_q = Vec::new();
    let base_scene = {
        let file = work.join("base.toml");
        write_scene(&file, "", &search.base)?;
        PlanningScene::load(layout, &file)?
    };
    for q in 0..s.q_init_candidates {
        let q_init = search.q_init(q);
        if !search.start_free(&base_scene, &q_init)? {
            if !opts.quiet {
                eprintln!(
                    "{}: q_init {}/{} [{}]: the arm collides with the table or leaves its limits; skipped",
                    s.name,
                    q + 1,
                    s.q_init_candidates,
                    fmt_q(&q_init)
                );
            }
            per_q.push((q_init, None));
            continue;
        }
        // Candidates by the rules, with the arm free at q_init in each.
        let mut mine: Vec<Vec<Candidate>> = vec![Vec::new(); search.file.compositions.len()];
        let dir = work.join(format!("q{q:02}"));
        std::fs::create_dir_all(&dir).at(&dir)?;
        for (slot, c) in search.file.compositions.iter().enumerate() {
            let n = if c.all_los { s.open_candidates } else { s.candidates };
            for i in 0..n {
                let Some(cand) = search.candidate(q, slot, i) else { continue };
                let scene = search.scene(&cand, &cand.id, &q_init);
                let file = dir.join(format!("{}.toml", cand.id));
                write_scene(&file, "", &scene)?;
                let ps = PlanningScene::load(layout, &file)?;
                if search.start_free(&ps, &q_init)? {
                    mine[slot].push(cand);
                }
            }
        }
        let mut unreachable = 0;
        if s.min_reachable > 0.0 {
            let all: Vec<String> = mine.iter().flatten().map(|c| c.id.clone()).collect();
            if !all.is_empty() {
                let seed = splitmix64(s.seed ^ fnv1a(b"reach") ^ q as u64);
                let mut share = reachability(&search, &all, &dir, s.reachability_draws, seed, &quiet)?;
                if s.reachable_relative_to_table {
                    // The pose on the bare table beside each candidate that misses the absolute
                    // share (one that meets it meets the relative one: the bare share is ≤ 1).
                    let mut bare_names = Vec::new();
                    for c in mine.iter().flatten().filter(|c| least_share(share.get(&c.id), None) < s.min_reachable) {
                        let bare = Candidate { towers: Vec::new(), ..c.clone() };
                        let name = format!("{}-bare", c.id);
                        write_scene(&dir.join(format!("{name}.toml")), "", &search.scene(&bare, &name, &q_init))?;
                        bare_names.push(name);
                    }
                    if !bare_names.is_empty() {
                        share.extend(reachability(&search, &bare_names, &dir, s.reachability_draws, seed, &quiet)?);
                    }
                }
                for slot in mine.iter_mut() {
                    let before = slot.len();
                    slot.retain(|c| {
                        let bare = s.reachable_relative_to_table.then(|| share.get(&format!("{}-bare", c.id))).flatten();
                        least_share(share.get(&c.id), bare) >= s.min_reachable
                    });
                    unreachable += before - slot.len();
                }
            }
        }
        let names: Vec<String> = mine.iter().flatten().map(|c| c.id.clone()).collect();
        if let Some(empty) = mine.iter().position(Vec::is_empty) {
            if !opts.quiet {
                eprintln!(
                    "{}: q_init {}/{}: no candidate of {} meets the rules (the arm free at q_init, the cubes placeable)",
                    s.name,
                    q + 1,
                    s.q_init_candidates,
                    search.file.compositions[empty].name
                );
            }
            per_q.push((q_init, None));
            continue;
        }
        let rows = plan_scenes(&search, &names, &dir, s.repetitions, splitmix64(s.seed ^ (q as u64 + 1)), &quiet)?;
        let mut scored: Vec<Vec<Scores>> = Vec::new();
        let base = candidates.len();
        let mut offsets = Vec::new();
        for slot_cands in &mine {
            offsets.push(candidates.len());
            let mut v = Vec::new();
            for c in slot_cands {
                let r: Vec<&ReachRow> = rows.get(&c.id).map(|v| v.iter().collect::<Vec<_>>()).unwrap_or_default();
                let sc = scores(&r);
                v.push(sc);
                candidates.push((c.clone(), sc));
            }
            scored.push(v);
        }
        let _ = base;
        let choice = choose(&search.file.targets, &search.file.compositions, &scored)
            .map(|(pick, j)| (pick.iter().enumerate().map(|(s, i)| offsets[s] + i).collect(), j));
        if !opts.quiet {
            let j = choice.as_ref().map_or("no all-line-of-sight candidate".to_string(), |(_, j): &(Vec<usize>, f64)| format!("objective {j:.3}"));
            eprintln!(
                "{}: q_init {}/{} [{}]: {} candidates ({unreachable} more left out: the cubes block more than {:.0} % of an algorithm's reachable goal draws), {j} ({:.0} s)",
                s.name,
                q + 1,
                s.q_init_candidates,
                fmt_q(&q_init),
                names.len(),
                100.0 * (1.0 - s.min_reachable),
                started.elapsed().as_secs_f64()
            );
        }
        per_q.push((q_init, choice));
    }
    let best_q = (0..per_q.len())
        .filter(|&q| per_q[q].1.is_some())
        .min_by(|&a, &b| per_q[a].1.as_ref().map(|c| c.1).unwrap_or(f64::INFINITY).total_cmp(&per_q[b].1.as_ref().map(|c| c.1).unwrap_or(f64::INFINITY)));
    let chosen: Pick = if s.q_init_per_composition {
        // One candidate per slot from every initial configuration's candidates.
        let slots = search.file.compositions.len();
        let by_slot: Vec<Vec<usize>> = (0..slots).map(|slot| (0..candidates.len()).filter(|&i| candidates[i].0.slot == slot).collect()).collect();
        let scored: Vec<Vec<Scores>> = by_slot.iter().map(|v| v.iter().map(|&i| candidates[i].1).collect()).collect();
        choose(&search.file.targets, &search.file.compositions, &scored)
            .map(|(pick, j)| (pick.iter().enumerate().map(|(slot, &i)| by_slot[slot][i]).collect(), j))
    } else {
        best_q.and_then(|bq| per_q[bq].1.clone())
    };
    let chosen_dir = out.join("chosen");
    let mut recheck = None;
    if let Some((picks, _)) = &chosen {
        std::fs::create_dir_all(&chosen_dir).at(&chosen_dir)?;
        let mut names = Vec::new();
        for (slot, &ci) in picks.iter().enumerate() {
            let c = &candidates[ci].0;
            let header = format!(
                "# Built by the calibration search {} (seed {}, initial configuration {}, commit {}): reachgrasp calibrate home.\n# Candidates and scores: results/calibration/{}/candidates.csv. docs/RECONSTRUCTION.md.\n",
                path.display(),
                s.seed,
                c.q,
                crate::runner::checkpoint::COMMIT,
                s.name
            );
            let name = search.file.compositions[slot].name.clone();
            let origin = format!("# Composition {}: candidate {} of the search.\n", name, c.id);
            write_scene(&chosen_dir.join(format!("{name}.toml")), &format!("{header}{origin}"), &search.scene(c, &name, &search.q_init(c.q)))?;
            names.push(name);
        }
        let rows = plan_scenes(&search, &names, &chosen_dir, s.final_repetitions, s.final_seed, &quiet)?;
        let per: Vec<Scores> = names.iter().map(|n| scores(&rows.get(n).map(|v| v.iter().collect::<Vec<_>>()).unwrap_or_default())).collect();
        let all: Vec<&ReachRow> = rows.values().flatten().collect();
        recheck = Some((per, scores(&all)));
        if write {
            for n in &names {
                let from = chosen_dir.join(format!("{n}.toml"));
                let to = layout.experiments().join("scenes").join(format!("{n}.toml"));
                let text = std::fs::read_to_string(&from).at(&from)?;
                write_bytes_atomically(&to, text.as_bytes())?;
            }
        }
    }
    let run = SearchRun { candidates, per_q, best_q, chosen, recheck, chosen_dir };
    let report = render(&search, &run, write, started.elapsed().as_secs_f64());
    write_bytes_atomically(&out.join("candidates.csv"), candidates_csv(&search, &run).as_bytes())?;
    write_bytes_atomically(&out.join("report.md"), report.as_bytes())?;
    Ok((run, report))
}
