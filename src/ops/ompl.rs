//! `reachgrasp bench ompl` (`make bench-ompl`): OMPL's RRTConnect and RRT beside ours on the
//! smoothing study's twelve planar maps, measured in one run.
//!
//! The OMPL side is a small C++ driver (`benches/ompl/bench_ompl.cpp`, built against
//! Debian's libompl-dev by the Makefile) with our collision model ported line for line: the
//! same arm, joint ranges, exact grid traversal, link-crossing rule, ε and segment
//! resolution. This module writes the problems (PBM bitmaps, start and goal, the arm and the
//! settings), runs the driver, then plans the same problems with our planners in the same
//! process, one plan at a time on one thread, and sets the two side by side. Both sides
//! first check the same seeded random configurations: the verdicts must be equal (else the
//! comparison is refused) and their timing gives each checker's cost per CD call, so a
//! comparison where the C++ checker is the slower one shows as such.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_pcg::Pcg64;

use super::bench::fastest_of;
use crate::analysis::twosample::median;
use crate::base::fs::write_bytes_atomically;
use crate::base::seed::trial_seed;
use crate::base::{Error, InputError, Layout, Result};
use crate::collision::{PlanarArmChecker, ValidityChecker};
use crate::planner::{self, sample_uniform, GoalBiasedRrt, OwnSettings, Planner, PlannerSettings, Problem, RrtConnect, RrtSettings, Status};

/// The two planners OMPL and we both have (OMPL's RRTConnect and RRT), as the driver's lines
/// name them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Algorithm {
    /// RRT-Connect.
    RrtConnect,
    /// Goal-biased RRT.
    GoalBiasedRrt,
}

impl Algorithm {
    /// The registry's (and the driver's) name.
    pub fn name(self) -> &'static str {
        match self {
            Self::RrtConnect => "rrt-connect",
            Self::GoalBiasedRrt => "goal-biased-rrt",
        }
    }

    /// The planner of a driver line's name.
    pub fn from_name(s: &str) -> Option<Self> {
        [Self::RrtConnect, Self::GoalBiasedRrt].into_iter().find(|a| a.name() == s)
    }

    /// Our planner, with the study's settings.
    fn planner(self, rrt: &RrtSettings) -> Box<dyn Planner> {
        match self {
            Self::RrtConnect => Box::new(RrtConnect),
            Self::GoalBiasedRrt => Box::new(GoalBiasedRrt(rrt.clone())),
        }
    }
}
use crate::runner::planar::PlanarStudy;
use crate::runner::{self, RunOptions};

/// Bench settings.
#[derive(Debug, Clone)]
pub struct OmplBenchSettings {
    /// The compiled driver.
    pub driver: PathBuf,
    /// Plans per map and planner on each side.
    pub runs: usize,
    /// Random configurations per map for the checker comparison.
    pub configs: usize,
    /// Seed of our plans, OMPL's RNG and the configurations.
    pub seed: u64,
    /// Wall-clock limit per plan, seconds (both sides; no iteration limit on either).
    pub time_limit_s: f64,
    /// OMPL's RRTstar beside our rrt-star for this budget, seconds (`None`: not run).
    pub star_budget_s: Option<f64>,
    /// Folder for the problem files and the report.
    pub out: PathBuf,
}

/// One side's plans of one (map, planner).
#[derive(Debug, Clone, Default)]
pub struct Side {
    /// Plans solved, of `times.len()`.
    pub solved: usize,
    /// Planning time per plan, seconds.
    pub times: Vec<f64>,
    /// CD calls per plan.
    pub cd_calls: Vec<f64>,
}

impl Side {
    /// Median planning time, seconds.
    pub fn median_time(&self) -> f64 {
        median(&self.times)
    }
    /// Median CD calls.
    pub fn median_cd(&self) -> f64 {
        median(&self.cd_calls)
    }
    /// Median planning time per CD call, seconds (the planner's cost at equal CD-call counts).
    pub fn median_time_per_cd(&self) -> f64 {
        median(&self.times.iter().zip(&self.cd_calls).map(|(t, c)| t / c.max(1.0)).collect::<Vec<_>>())
    }
}

/// A side's own work per CD call: its median time per CD call less its checker's cost per
/// call, seconds (floored at 1 ns: a side cannot do less than nothing).
pub fn own_work_per_cd(side: &Side, check_cost: f64) -> f64 {
    (side.median_time_per_cd() - check_cost).max(1e-9)
}

/// One map's comparison.
#[derive(Debug, Clone)]
pub struct MapBench {
    /// Map number.
    pub map: i64,
    /// Configurations both checkers judged, and how many verdicts agree.
    pub configs: usize,
    /// Verdicts equal on both sides.
    pub agree: usize,
    /// Checker cost per call, seconds: OMPL's driver, ours, ours by the exact traversal alone
    /// (the checker before the clearance walk).
    pub check_cost: (f64, f64, f64),
    /// Per planner (rrt-connect, goal-biased-rrt): OMPL's plans, ours.
    pub planners: Vec<(Algorithm, Side, Side)>,
    /// RRT* at the budget: OMPL's final path lengths, ours (degrees; unsolved runs left out),
    /// and the solved counts of each.
    pub star: Option<(Vec<f64>, Vec<f64>, usize, usize)>,
}

/// Seeded uniform configurations inside the arm's joint ranges, degrees.
pub fn random_configs(study: &PlanarStudy, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let b = study.exp.file.world.arm.bounds();
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut q = Vec::with_capacity(b.lo.len());
            sample_uniform(&b, &mut rng, &mut q);
            q
        })
        .collect()
}

/// The driver's output: per map the checker line (seconds, verdicts) and the plans.
#[derive(Debug, Default)]
pub struct DriverOutput {
    /// (map, configurations, seconds, verdicts as '0'/'1').
    pub checks: Vec<(i64, usize, f64, String)>,
    /// (map, planner, solved, seconds, CD calls).
    pub plans: Vec<(i64, Algorithm, bool, f64, u64)>,
    /// RRT* runs: (map, solved, final path length in degrees).
    pub stars: Vec<(i64, bool, f64)>,
}

/// Parses the driver's CSV lines (`check,...` and `plan,...`).
pub fn parse_driver_output(text: &str) -> std::result::Result<DriverOutput, String> {
    let mut out = DriverOutput::default();
    for (i, line) in text.lines().enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let bad = || format!("line {}: cannot read `{}`", i + 1, line.chars().take(80).collect::<String>());
        match f.first().copied() {
            Some("check") if f.len() == 5 => {
                out.checks.push((f[1].parse().map_err(|_| bad())?, f[2].parse().map_err(|_| bad())?, f[3].parse().map_err(|_| bad())?, f[4].to_string()))
            }
            Some("plan") if f.len() == 7 => out.plans.push((
                f[1].parse().map_err(|_| bad())?,
                Algorithm::from_name(f[2]).ok_or_else(bad)?,
                f[4] == "1",
                f[5].parse().map_err(|_| bad())?,
                f[6].parse().map_err(|_| bad())?,
            )),
            Some("star") if f.len() == 7 => out.stars.push((f[1].parse().map_err(|_| bad())?, f[3] == "1", f[4].parse().map_err(|_| bad())?)),
            Some("") | None => {}
            _ => return Err(bad()),
        }
    }
    Ok(out)
}

/// The verdicts as '0'/'1' and the fastest of three passes' seconds (the first warms the
/// caches, as planning does; the driver times its checker the same way).
fn verdicts(valid: impl Fn(&[f64]) -> bool, qs: &[Vec<f64>]) -> (String, f64) {
    fastest_of(3, || qs.iter().map(|q| if valid(q) { '1' } else { '0' }).collect())
}

/// Checks the settings that can be wrong before anything is written (bad input, naming the
/// flags): a finite, positive time limit (and RRT* budget), and a driver that exists (`make bench-ompl` builds
/// it).
pub fn check_flags(driver: &Path, time_limit_s: f64, star_budget_s: Option<f64>) -> Result<(), InputError> {
    if !(time_limit_s.is_finite() && time_limit_s > 0.0) {
        return Err(InputError::flag("--time-limit", format!("must be a positive number of seconds, got {time_limit_s}")));
    }
    if let Some(b) = star_budget_s.filter(|b| !(b.is_finite() && *b > 0.0)) {
        return Err(InputError::flag("--star-budget", format!("must be a positive number of seconds, got {b}")));
    }
    if !driver.is_file() {
        return Err(InputError::flag("--driver", format!("no such file: {} (make bench-ompl builds it)", driver.display())));
    }
    Ok(())
}

/// `reachgrasp bench ompl` end to end: the comparison ([`bench_ompl`]) and its report
/// ([`render_ompl`]), written to `<out>/report.md`; returns the report.
pub fn bench_and_report(layout: &Layout, s: &OmplBenchSettings) -> Result<String> {
    let text = render_ompl(&bench_ompl(layout, s)?, s);
    write_bytes_atomically(&s.out.join("report.md"), text.as_bytes())?;
    Ok(text)
}

/// Runs the comparison: problem files, the driver, our plans (after [`check_flags`], so bad
/// settings leave no problem file behind).
pub fn bench_ompl(layout: &Layout, s: &OmplBenchSettings) -> Result<Vec<MapBench>> {
    check_flags(&s.driver, s.time_limit_s, s.star_budget_s)?;
    let exp_path = layout.experiments().join("smoothing-study.toml");
    let study: PlanarStudy = runner::load(&exp_path, &RunOptions { quiet: true, ..Default::default() })?;
    let arm = &study.exp.file.world.arm;
    let ps: &PlannerSettings = &study.exp.file.planner;
    let settings = PlannerSettings { max_iterations: u64::MAX, time_limit_s: s.time_limit_s, ..ps.clone() };
    let rrt = RrtSettings::from_table(&settings.own).map_err(|e| InputError::new(&exp_path, format!("planner.{}", e.key), e.message))?;
    std::fs::create_dir_all(&s.out).map_err(|e| Error::io(s.out.clone(), e))?;
    let mut problem = String::from("# written by `reachgrasp bench ompl`: the smoothing study's arm, settings and maps\n");
    let _ = writeln!(problem, "base {:?} {:?}", arm.base[0], arm.base[1]);
    for (l, r) in arm.link_lengths.iter().zip(&arm.joint_ranges_deg) {
        let _ = writeln!(problem, "link {l:?} {:?} {:?}", r[0], r[1]);
    }
    let _ = writeln!(
        problem,
        "epsilon {:?}\nresolution {:?}\ngoal_bias {:?}\ntime_limit {:?}",
        settings.epsilon_deg,
        settings.resolution(),
        rrt.goal_bias,
        s.time_limit_s
    );
    if let Some(b) = s.star_budget_s {
        let _ = writeln!(problem, "star_budget {b:?}");
    }
    let mut configs = Vec::new();
    for (&id, map) in &study.maps {
        let pbm = s.out.join(format!("map_{id:02}.pbm"));
        write_bytes_atomically(&pbm, &map.grid.to_pbm_bytes())?;
        let qs = random_configs(&study, s.configs, trial_seed(s.seed, &format!("ompl-bench/map-{id}/configs")));
        let cpath = s.out.join(format!("configs_{id:02}.txt"));
        let text: String = qs.iter().map(|q| q.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(" ") + "\n").collect();
        write_bytes_atomically(&cpath, text.as_bytes())?;
        let join = |q: &[f64]| q.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(" ");
        let _ = writeln!(problem, "map {id} {} {} {} {}", pbm.display(), cpath.display(), join(&map.spec.q_init_deg), join(&map.spec.q_goal_deg));
        configs.push((id, qs));
    }
    let problem_path = s.out.join("problem.txt");
    write_bytes_atomically(&problem_path, problem.as_bytes())?;

    // OMPL first, then ours, one after the other on the same machine.
    let out = std::process::Command::new(&s.driver)
        .arg(&problem_path)
        .arg(s.runs.to_string())
        .arg(s.seed.to_string())
        .output()
        .map_err(|e| Error::io(s.driver.clone(), e))?;
    if !out.status.success() {
        return Err(Error::failed(format!("{}: {}", s.driver.display(), String::from_utf8_lossy(&out.stderr).trim())));
    }
    let driver = parse_driver_output(&String::from_utf8_lossy(&out.stdout)).map_err(|e| Error::failed(format!("{}: {e}", s.driver.display())))?;

    let mut rows = Vec::new();
    for (id, qs) in &configs {
        let checker: &PlanarArmChecker = &study.checkers[id];
        let (ours, secs) = verdicts(|q| checker.is_valid(q), qs);
        let (by_traversal, traversal_secs) = verdicts(|q| checker.is_valid_by_traversal(q), qs);
        if by_traversal != ours {
            return Err(Error::failed(format!("map {id}: the clearance walk and the traversal disagree")));
        }
        let (n, ompl_secs, theirs) = driver
            .checks
            .iter()
            .find(|c| c.0 == *id)
            .map(|c| (c.1, c.2, c.3.as_str()))
            .ok_or_else(|| Error::failed(format!("{}: no check line for map {id}", s.driver.display())))?;
        let agree = ours.bytes().zip(theirs.bytes()).filter(|(a, b)| a == b).count();
        if n != qs.len() || agree != qs.len() {
            return Err(Error::failed(format!(
                "map {id}: the C++ checker agrees with ours on {agree} of {} configurations ({n} checked): not the same collision model",
                qs.len()
            )));
        }
        let map = &study.maps[id];
        let problem = Problem { start: map.spec.q_init_deg.clone(), goal: map.spec.q_goal_deg.clone(), bounds: arm.bounds() };
        let mut planners = Vec::new();
        for algorithm in [Algorithm::RrtConnect, Algorithm::GoalBiasedRrt] {
            let mut theirs = Side::default();
            for p in driver.plans.iter().filter(|p| p.0 == *id && p.1 == algorithm) {
                theirs.solved += p.2 as usize;
                theirs.times.push(p.3);
                theirs.cd_calls.push(p.4 as f64);
            }
            let mut ours = Side::default();
            let ours_planner = algorithm.planner(&rrt);
            for run in 0..s.runs {
                let mut rng = Pcg64::seed_from_u64(trial_seed(s.seed, &format!("ompl-bench/map-{id}/run-{run}/{}", ours_planner.name())));
                let o = planner::plan_to(ours_planner.as_ref(), &problem, &settings, checker, &mut rng);
                ours.solved += (o.status == Status::Solved) as usize;
                ours.times.push(o.stats.planning_time_s);
                ours.cd_calls.push(o.stats.cd_calls as f64);
            }
            planners.push((algorithm, theirs, ours));
        }
        // RRT* for the budget on each side: OMPL's RRTstar, our rrt-star (RRT-Connect's first
        // path, then RRT* on length), both on path length.
        let star = match s.star_budget_s {
            None => None,
            Some(b) => {
                let theirs: Vec<f64> = driver.stars.iter().filter(|p| p.0 == *id && p.1).map(|p| p.2).collect();
                let solved = theirs.len();
                let star = crate::planner::Registry::builtin()
                    .resolve("rrt-star", crate::planner::GoalKind::Config, &toml::Table::new())
                    .map_err(|_| Error::failed("the registry has no rrt-star"))?;
                let budget = PlannerSettings { time_limit_s: b, ..settings.clone() };
                let mut ours = Vec::new();
                for run in 0..s.runs {
                    // Each run's stream is keyed by map, run and planner, as a trial's is.
                    let mut rng = Pcg64::seed_from_u64(trial_seed(s.seed, &format!("ompl-bench/map-{id}/run-{run}/rrt-star")));
                    let o = planner::plan_to(star.as_ref(), &problem, &budget, checker, &mut rng);
                    if let Some(p) = o.path.filter(|_| o.status == Status::Solved) {
                        ours.push(crate::metrics::PathMetrics::of(&p).length_deg);
                    }
                }
                let n = ours.len();
                Some((theirs, ours, solved, n))
            }
        };
        rows.push(MapBench {
            star,
            map: *id,
            configs: qs.len(),
            agree,
            check_cost: (ompl_secs / n.max(1) as f64, secs / qs.len().max(1) as f64, traversal_secs / qs.len().max(1) as f64),
            planners,
        });
    }
    Ok(rows)
}

fn geo_mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.filter(|x| x.is_finite() && *x > 0.0).fold((0.0, 0usize), |(s, n), x| (s + x.ln(), n + 1));
    if n == 0 {
        f64::NAN
    } else {
        (s / n as f64).exp()
    }
}

/// The report: per planner a table of maps, the geometric-mean ratios, the checkers' costs.
pub fn render_ompl(rows: &[MapBench], s: &OmplBenchSettings) -> String {
    let mut out = format!(
        "OMPL 1.5 (Debian libompl-dev) vs reachgrasp {}, {} plans per map and planner on each side, one at a time on one thread; time limit {} s, no iteration limit; {}\n\n",
        env!("CARGO_PKG_VERSION"),
        s.runs,
        s.time_limit_s,
        crate::base::provenance::cpu_description()
    );
    for (k, algorithm) in [Algorithm::RrtConnect, Algorithm::GoalBiasedRrt].into_iter().enumerate() {
        let _ = writeln!(out, "{}", if k == 0 { "RRT-Connect (OMPL RRTConnect)" } else { "goal-biased RRT, bias 0.1 (OMPL RRT)" });
        let _ = writeln!(
            out,
            "| map | OMPL median ms | OMPL median CD | OMPL µs/CD | ours median ms | ours median CD | ours µs/CD | time OMPL/ours | per CD OMPL/ours | per CD bound | OMPL own µs/CD | ours own µs/CD | own ours/OMPL | solved OMPL/ours |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
        let mut ratios = Vec::new();
        for r in rows {
            let Some((_, o, u)) = r.planners.iter().find(|p| p.0 == algorithm) else { continue };
            let (rt, rc) = (o.median_time() / u.median_time(), o.median_time_per_cd() / u.median_time_per_cd());
            // The per-CD ratio ours would reach if it did nothing but its CD calls, each at
            // the C++ checker's cost: with one checker on both sides, no planner beats it.
            let bound = o.median_time_per_cd() / r.check_cost.0;
            // The planners' own work per CD call: time per CD call less the side's checker
            // cost per call (both measured on the same seeded configurations).
            let (own_o, own_u) = (own_work_per_cd(o, r.check_cost.0), own_work_per_cd(u, r.check_cost.1));
            ratios.push((rt, rc, bound, own_u / own_o));
            let _ = writeln!(
                out,
                "| {} | {:.3} | {:.0} | {:.2} | {:.3} | {:.0} | {:.2} | {:.2}× | {:.2}× | {:.2}× | {:.3} | {:.3} | {:.3} | {}/{} · {}/{} |",
                r.map,
                o.median_time() * 1e3,
                o.median_cd(),
                o.median_time_per_cd() * 1e6,
                u.median_time() * 1e3,
                u.median_cd(),
                u.median_time_per_cd() * 1e6,
                rt,
                rc,
                bound,
                own_o * 1e6,
                own_u * 1e6,
                own_u / own_o,
                o.solved,
                o.times.len(),
                u.solved,
                u.times.len()
            );
        }
        let _ = writeln!(
            out,
            "\ngeometric mean over maps: time OMPL/ours {:.2}×, time per CD call OMPL/ours {:.2}× (bound {:.2}×: OMPL's time per CD call over the C++ checker's cost per call, the ratio a planner of ours doing nothing but its CD calls would reach)\n",
            geo_mean(ratios.iter().map(|r| r.0)),
            geo_mean(ratios.iter().map(|r| r.1)),
            geo_mean(ratios.iter().map(|r| r.2))
        );
        let own = geo_mean(ratios.iter().map(|r| r.3));
        let _ = writeln!(
            out,
            "planners' own work per CD call (time per CD call less the side's checker cost per call), geometric mean over maps: ours/OMPL {own:.3} ({})\n",
            if own <= 1.0 / 3.0 { "at most a third" } else { "above a third" }
        );
    }
    if let Some(b) = s.star_budget_s {
        let _ = writeln!(
            out,
            "RRT* on path length, {b} s per plan (OMPL RRTstar, goal bias 0.05, k-nearest; ours: rrt-star, RRT-Connect's first path then RRT* with OMPL's k): final path length, degrees\n"
        );
        let _ = writeln!(out, "| map | OMPL median length | ours median length | OMPL/ours | solved OMPL/ours |\n|---|---|---|---|---|");
        let mut ratios = Vec::new();
        for r in rows {
            let Some((t, u, ts, us)) = &r.star else { continue };
            let (a, c) = (median(t), median(u));
            ratios.push(a / c);
            let _ = writeln!(out, "| {} | {a:.1} | {c:.1} | {:.3}× | {ts}/{} · {us}/{} |", r.map, a / c, s.runs, s.runs);
        }
        let _ = writeln!(
            out,
            "\ngeometric mean over maps of OMPL's median final length over ours: {:.3}× (above 1: ours ends shorter)\n",
            geo_mean(ratios.into_iter())
        );
    }
    let _ = writeln!(out, "Checkers alone, the same {} seeded configurations per map:", rows.first().map_or(0, |r| r.configs));
    let _ = writeln!(
        out,
        "| map | verdicts equal | C++ ns/CD | ours ns/CD | C++/ours | ours, traversal only, ns/CD | clearance walk speed-up |\n|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {}/{} | {:.1} | {:.1} | {:.2}× | {:.1} | {:.2}× |",
            r.map,
            r.agree,
            r.configs,
            r.check_cost.0 * 1e9,
            r.check_cost.1 * 1e9,
            r.check_cost.0 / r.check_cost.1,
            r.check_cost.2 * 1e9,
            r.check_cost.2 / r.check_cost.1
        );
    }
    let cost = geo_mean(rows.iter().map(|r| r.check_cost.0 / r.check_cost.1));
    let verdict = if cost <= 1.0 {
        "at most 1: the C++ checker is the cheaper, so the comparison favours OMPL if anything"
    } else {
        "above 1: the C++ checker is the dearer per call, which favours ours"
    };
    let _ = writeln!(
        out,
        "\ngeometric mean C++/ours cost per CD call: {cost:.2}× ({verdict}); clearance walk over the traversal alone: {:.2}×",
        geo_mean(rows.iter().map(|r| r.check_cost.2 / r.check_cost.1))
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn driver_lines_parse_and_bad_ones_are_refused() {
        let text = "check,6,3,0.5,101\nplan,6,rrt-connect,0,1,0.001,120\nplan,6,goal-biased-rrt,1,0,5.0,9000\n";
        let d = parse_driver_output(text).unwrap();
        assert_eq!(d.checks, vec![(6, 3, 0.5, "101".to_string())]);
        assert_eq!(d.plans.len(), 2);
        assert_eq!(d.plans[0], (6, Algorithm::RrtConnect, true, 0.001, 120));
        assert_eq!(d.plans[1].1, Algorithm::GoalBiasedRrt);
        assert!(!d.plans[1].2);
        assert!(parse_driver_output("plan,6,prm,0,1,0.1,3\n").unwrap_err().contains("line 1"));
        let d = parse_driver_output("star,3,0,1,412.5,0.5,9000\nstar,3,1,0,nan,0.5,8000\n").unwrap();
        assert_eq!(d.stars.len(), 2);
        assert_eq!((d.stars[0].0, d.stars[0].1, d.stars[0].2), (3, true, 412.5));
        assert!(!d.stars[1].1 && d.stars[1].2.is_nan());
        assert!(parse_driver_output("check,x,3,0.5,101\n").is_err());
    }

    #[test]
    fn bad_time_limits_and_a_missing_driver_are_flag_errors() {
        let driver = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
        assert!(check_flags(&driver, 5.0, None).is_ok());
        for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = check_flags(&driver, t, None).unwrap_err().to_string();
            assert!(e.contains("--time-limit: must be a positive number of seconds"), "{e}");
        }
        // A folder is no driver.
        let e = check_flags(Path::new(env!("CARGO_MANIFEST_DIR")), 5.0, None).unwrap_err().to_string();
        assert!(e.contains("--driver: no such file") && e.contains("make bench-ompl"), "{e}");
    }

    #[test]
    fn time_per_cd_call_and_geometric_mean() {
        let s = Side { solved: 3, times: vec![1.0, 4.0, 9.0], cd_calls: vec![10.0, 10.0, 10.0] };
        assert_eq!(s.median_time(), 4.0);
        assert_eq!(s.median_time_per_cd(), 0.4);
        assert!((geo_mean([2.0, 8.0].into_iter()) - 4.0).abs() < 1e-12);
        // Own work: 0.4 s per CD call less a checker cost of 0.1 s.
        assert!((own_work_per_cd(&s, 0.1) - 0.3).abs() < 1e-12);
        assert_eq!(own_work_per_cd(&s, 0.5), 1e-9, "floored, never negative");
    }

    #[test]
    fn the_report_gives_each_sides_own_work_per_cd_call() {
        let side = |t: f64| Side { solved: 1, times: vec![t], cd_calls: vec![100.0] };
        // OMPL: 1 ms over 100 calls = 10 µs/CD, checker 4 µs: own 6 µs. Ours: 0.5 ms = 5 µs/CD,
        // checker 3 µs: own 2 µs, a third of OMPL's.
        let row = MapBench {
            map: 1,
            configs: 10,
            agree: 10,
            check_cost: (4e-6, 3e-6, 6e-6),
            planners: vec![(Algorithm::RrtConnect, side(1e-3), side(0.5e-3)), (Algorithm::GoalBiasedRrt, side(1e-3), side(0.7e-3))],
            star: None,
        };
        let settings = OmplBenchSettings { driver: PathBuf::new(), runs: 1, configs: 10, seed: 1, time_limit_s: 1.0, star_budget_s: None, out: PathBuf::new() };
        let text = render_ompl(&[row], &settings);
        assert!(text.contains("| 6.000 | 2.000 | 0.333 |"), "{text}");
        assert!(text.contains("ours/OMPL 0.333 (at most a third)"), "{text}");
        assert!(text.contains("| 6.000 | 4.000 | 0.667 |") && text.contains("ours/OMPL 0.667 (above a third)"), "{text}");
    }
}
