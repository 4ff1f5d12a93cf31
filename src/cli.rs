//! The command line: argument parsing and the commands, each a thin call into the library.
//! `main.rs` calls [`main_exit_code`]; bad input ends with one line on stderr and code 2.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Parser, Subcommand};

use crate::error::InputError;
use crate::runner::{self, Experiment, RunOptions};
use crate::store::{self, Format, RunRow};
use crate::world::{generate, MapFile};

const DEFAULT_EXPERIMENT: &str = "experiments/smoothing-study.toml";

/// reachgrasp: reproducible RRT reach-to-grasp planning experiments.
#[derive(Debug, Parser)]
#[command(name = "reachgrasp", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run an experiment file's full design and write results/<study>/runs.parquet.
    Run {
        /// The experiment file (TOML).
        experiment: PathBuf,
        /// Worker threads (default: one per core). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// Output folder (default: results/<study name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override every block's repetition count.
        #[arg(long)]
        repetitions: Option<u32>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Parquet)]
        format: Format,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
    },
    /// Generate or draw the planar maps.
    Maps {
        #[command(subcommand)]
        command: MapsCommand,
    },
    /// Fit one model (GLM, or OLS with a Type III ANOVA) on any Parquet or CSV table.
    Fit {
        /// The table (Parquet, or CSV by extension).
        #[arg(long)]
        data: PathBuf,
        /// Formula in R notation, e.g. "planning_time_s ~ algorithm * level".
        #[arg(long)]
        formula: String,
        /// Response family.
        #[arg(long, value_enum)]
        family: crate::analysis::Family,
        /// Link (default: identity for gaussian, log for gamma, logit for binomial).
        #[arg(long, value_enum)]
        link: Option<crate::analysis::Link>,
        /// Treat these numeric columns as factors (repeatable or comma-separated).
        #[arg(long, value_delimiter = ',')]
        factor: Vec<String>,
        /// Reference level of a factor, as `column=level` (repeatable).
        #[arg(long)]
        reference: Vec<String>,
        /// Row filter `column op value` (==, !=, <, <=, >, >=; repeatable).
        #[arg(long)]
        filter: Vec<String>,
        /// Coefficient contrasts.
        #[arg(long, value_enum, default_value_t = ContrastArg::Treatment)]
        contrasts: ContrastArg,
        /// Gauss–Hermite points for a mixed model (1 = Laplace, as lme4's nAGQ).
        #[arg(long, default_value_t = 1)]
        agq: usize,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Run a study's analysis spec (analysis/<study>.toml): tables to results/<study>/tables/.
    Analyze {
        /// Study name (or a spec file path ending in .toml).
        study: String,
        /// Data file (default: the spec's, else results/<study>/runs.parquet).
        #[arg(long)]
        data: Option<PathBuf>,
        /// Output folder (default: results/<study>/tables).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Inspect a robot: forward and inverse kinematics.
    Robot {
        #[command(subcommand)]
        command: RobotCommand,
    },
    /// Inspect a 3D scene.
    Scene {
        #[command(subcommand)]
        command: SceneCommand,
    },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        command: BenchCommand,
    },
    /// Learn an object's grasp knowledge: graspability map → regions → mixtures, plus WGRs.
    Learn {
        /// `apple`, `mug`, `pan` (experiments/objects/<name>.toml).
        object: String,
        /// Rebuild even when the cached model's inputs are unchanged.
        #[arg(long)]
        force: bool,
    },
    /// Print the summary of a runs.parquet file (smoothing or reach-to-grasp study).
    Summary {
        /// A runs.parquet written by `reachgrasp run`.
        runs: PathBuf,
    },
}

#[derive(Debug, Subcommand)]
enum RobotCommand {
    /// TCP pose for joint angles (degrees): position, then the rotation matrix row by row.
    Fk {
        /// `orchard-arm`, `up6`, or any experiments/robots/<name>.toml.
        robot: String,
        /// Joint angles, degrees.
        #[arg(allow_negative_numbers = true, num_args = 1..)]
        q: Vec<f64>,
    },
    /// Every IK solution within limits (degrees, one per line) for a TCP pose.
    ///
    /// The pose is x y z (robot units) and rx ry rz in degrees: extrinsic rotations about the
    /// fixed x, then y, then z axes (roll-pitch-yaw, R = Rz(rz)·Ry(ry)·Rx(rx)).
    Ik {
        /// `orchard-arm`, `up6`, or any experiments/robots/<name>.toml.
        robot: String,
        /// x y z rx ry rz.
        #[arg(allow_negative_numbers = true, num_args = 6)]
        pose: Vec<f64>,
    },
}

#[derive(Debug, Subcommand)]
enum SceneCommand {
    /// Write a PNG of the scene's cloud with the arm (three orthogonal views and one oblique).
    Render {
        /// A scene file (experiments/scenes/*.toml) or a scene name.
        scene: String,
        /// Arm configuration q1,...,q6 in degrees (default: the scene's q_init).
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
        config: Vec<f64>,
        /// Draw only this target (e.g. `location-5`, `mug`); default: all of them.
        #[arg(long)]
        target: Option<String>,
        /// Output PNG (default: results/scenes/<name>[-<target>].png).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Debug, Subcommand)]
enum BenchCommand {
    /// CD calls per second on random configurations: KD-tree against the naive scan.
    Cd {
        /// Scene files or names (default: orchard and home-1).
        scenes: Vec<String>,
        /// Random configurations per checker.
        #[arg(long, default_value_t = 20_000)]
        configs: usize,
        /// Configurations for the naive scan (it is slow).
        #[arg(long, default_value_t = 500)]
        naive_configs: usize,
    },
}

fn cmd_learn(name: &str, force: bool) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let fig_dir = PathBuf::from("results/grasp-models/figures");
    let model_path = PathBuf::from("results/grasp-models").join(format!("{name}.json"));
    // A cached model whose figures are already drawn needs neither its (large) map nor a redraw.
    let drawn = !force && crate::plots::grasp_figures::up_to_date(&fig_dir, name, &model_path);
    let crate::grasp::learn::Learned { object: obj, model, map, cached } = crate::grasp::learn::load_or_learn(Path::new("."), name, force, !drawn)?;
    if cached {
        println!("{name}: inputs unchanged, using {}", model_path.display());
    }
    if !(cached && drawn) {
        let (lo, hi) = obj.aabb();
        let cloud: Vec<nalgebra::Vector3<f64>> = obj.surface_cloud((hi - lo).max() / 40.0).into_iter().map(|(p, _)| p).collect();
        crate::plots::grasp_figures::write_all(&fig_dir, name, &obj.file.unit, &model, &map, &cloud)?;
    }
    let comps: Vec<usize> = model.regions.iter().map(|r| r.gmm.weights.len()).collect();
    println!(
        "{name}: map {} poses, {} successful ({:.1} %); {} grasp regions; GMM components per region {}; {} WGRs ({:.1} s)",
        model.map_size,
        model.map_successes,
        100.0 * model.map_successes as f64 / model.map_size.max(1) as f64,
        model.regions.len(),
        if comps.is_empty() { "-".to_string() } else { format!("{}–{}", comps.iter().min().unwrap_or(&0), comps.iter().max().unwrap_or(&0)) },
        model.wgrs.len(),
        started.elapsed().as_secs_f64()
    );
    let total: f64 = model.regions.iter().map(|r| r.weight()).sum();
    for (i, (r, ok)) in model.regions.iter().zip(crate::grasp::learn::region_success(&obj, &model, 500, 7)).enumerate() {
        println!("  region {:>2}: {:>6} poses, {:>2} components, drawn {:>5.1} % of the time, {:>5.1} % of its draws succeed", i + 1, r.n_poses, r.gmm.weights.len(), 100.0 * r.weight() / total, 100.0 * ok);
    }
    let (gr, wgr) = crate::grasp::learn::sampler_success(&obj, &model, 4000, 7);
    println!("{name}: of 4,000 seeded draws, {:.1} % from the grasp regions (GR-RRT) and {:.1} % from the WGRs (IKBiRRT) grade as successful grasps", 100.0 * gr, 100.0 * wgr);
    Ok(())
}

fn scene_path(s: &str) -> PathBuf {
    if s.ends_with(".toml") { PathBuf::from(s) } else { PathBuf::from("experiments/scenes").join(format!("{s}.toml")) }
}

fn cmd_robot(cmd: RobotCommand) -> anyhow::Result<()> {
    match cmd {
        RobotCommand::Fk { robot, q } => {
            let chain = crate::robot::SerialChain::by_name(Path::new("."), &robot)?;
            if q.len() != chain.dof() {
                return Err(InputError::flag("q", format!("{robot} has {} joints, got {} angles", chain.dof(), q.len())).into());
            }
            let qr: Vec<f64> = q.iter().map(|v| v.to_radians()).collect();
            let t = chain.tcp(&qr);
            let p = t.translation.vector;
            println!("{:.6} {:.6} {:.6}", p.x, p.y, p.z);
            for row in crate::robot::SerialChain::rotation_rows(&t) {
                println!("{:.9} {:.9} {:.9}", row[0], row[1], row[2]);
            }
            if !chain.within_limits(&qr) {
                eprintln!("note: the configuration is outside the joint limits");
            }
            Ok(())
        }
        RobotCommand::Ik { robot, pose } => {
            let chain = crate::robot::SerialChain::by_name(Path::new("."), &robot)?;
            let solver = crate::robot::ik::IkSolver::new(&chain).map_err(|e| InputError::flag("robot", e.to_string()))?;
            let t = crate::robot::pose([pose[0], pose[1], pose[2]], [pose[3].to_radians(), pose[4].to_radians(), pose[5].to_radians()]);
            let sols = solver.solve(&t);
            for s in &sols {
                println!("{}", s.iter().map(|v| format!("{:.6}", v.to_degrees())).collect::<Vec<_>>().join(" "));
            }
            eprintln!("{} solution(s) within limits", sols.len());
            Ok(())
        }
    }
}

fn cmd_scene(cmd: SceneCommand) -> anyhow::Result<()> {
    let SceneCommand::Render { scene, config, target, out } = cmd;
    let path = scene_path(&scene);
    let s = crate::world::scene::SceneFile::read(&path)?;
    let chain = s.arm(Path::new("."), &path)?;
    let q = if config.is_empty() { s.q_init_deg.clone() } else { config };
    if q.len() != chain.dof() {
        return Err(InputError::flag("--config", format!("needs {} joint angles, got {}", chain.dof(), q.len())).into());
    }
    let clouds = s.clouds(Path::new("."), &path)?;
    let arm = chain.polyline(&q);
    let chosen: Vec<usize> = match &target {
        None => (0..s.targets.len()).collect(),
        Some(t) => vec![s.targets.iter().position(|x| &x.name == t).ok_or_else(|| InputError::flag("--target", format!("no target `{t}` in {}", path.display())))?],
    };
    let targets: Vec<[f64; 3]> = chosen.iter().flat_map(|&i| clouds.targets[i].iter().copied()).collect();
    let stem = match &target {
        Some(t) => format!("{}-{t}", s.name),
        None => s.name.clone(),
    };
    let out = out.unwrap_or_else(|| PathBuf::from("results/scenes").join(format!("{stem}.png")));
    if let Some(d) = out.parent() {
        std::fs::create_dir_all(d)?;
    }
    let view = crate::plots::scene_render::SceneView {
        title: format!("{}{} — {} obstacle points, arm at [{}] deg", s.name, target.as_ref().map(|t| format!(" / {t}")).unwrap_or_default(), clouds.obstacles.len(), q.iter().map(|v| format!("{v:.0}")).collect::<Vec<_>>().join(", ")),
        obstacles: &clouds.obstacles,
        targets: &targets,
        arm,
        lo: s.workspace_min,
        hi: s.workspace_max,
        unit: s.unit.clone(),
        paths: Vec::new(),
        series_names: Vec::new(),
    };
    let tmp = out.with_extension("tmp.png");
    match crate::plots::scene_render::render_scene(&view, &tmp) {
        Ok(()) => std::fs::rename(&tmp, &out)?,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
    }
    println!("wrote {}", out.display());
    Ok(())
}

fn cmd_bench(cmd: BenchCommand) -> anyhow::Result<()> {
    use crate::collision::ValidityChecker;
    use rand::{Rng, SeedableRng};
    let BenchCommand::Cd { scenes, configs, naive_configs } = cmd;
    let list = if scenes.is_empty() { vec!["orchard".to_string(), "home-1".to_string()] } else { scenes };
    println!("{:<12} {:>9} {:>16} {:>16} {:>9}", "scene", "points", "KD-tree CD/s", "naive CD/s", "speed-up");
    for name in list {
        let path = scene_path(&name);
        let s = crate::world::scene::SceneFile::read(&path)?;
        let (kd, clouds) = s.checker(Path::new("."), &path, None)?;
        let naive = crate::collision::cloud::NaiveCloudChecker::new(kd.arm.clone(), &clouds.obstacles);
        let lims = kd.arm.chain.limits();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let qs: Vec<Vec<f64>> = (0..configs).map(|_| lims.iter().map(|(lo, hi)| rng.random_range(*lo..*hi).to_degrees()).collect()).collect();
        let t0 = std::time::Instant::now();
        let valid_kd = qs.iter().filter(|q| kd.is_valid(q)).count();
        let kd_rate = configs as f64 / t0.elapsed().as_secs_f64();
        let n = naive_configs.min(configs);
        let t1 = std::time::Instant::now();
        let valid_naive = qs[..n].iter().filter(|q| naive.is_valid(q)).count();
        let naive_rate = n as f64 / t1.elapsed().as_secs_f64();
        let agree = qs[..n].iter().filter(|q| kd.is_valid(q) == naive.is_valid(q)).count();
        println!("{:<12} {:>9} {:>16.0} {:>16.0} {:>8.0}x", s.name, clouds.obstacles.len(), kd_rate, naive_rate, kd_rate / naive_rate);
        println!("{:<12} valid {valid_kd}/{configs} (KD), {valid_naive}/{n} (naive); verdicts agree on {agree}/{n}", "");
    }
    Ok(())
}

/// Factor coding on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum ContrastArg {
    /// Treatment (reference-level) coding.
    Treatment,
    /// Sum-to-zero coding.
    Sum,
}

#[derive(Debug, Subcommand)]
enum MapsCommand {
    /// Write the twelve maps (PNG + TOML) deterministically from a seed.
    Generate {
        /// Master seed of the generator.
        #[arg(long)]
        seed: u64,
        /// Experiment file giving the arm and planner settings.
        #[arg(long, default_value = DEFAULT_EXPERIMENT)]
        experiment: PathBuf,
        /// Output folder (default: the experiment's maps folder).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Generate only these map numbers (default 1–12).
        #[arg(long, value_delimiter = ',')]
        only: Vec<i64>,
    },
    /// Draw maps with the arm at q_init (solid black) and q_goal (dashed red) as PNG.
    Render {
        /// Map TOML files (default: every map of the experiment).
        maps: Vec<PathBuf>,
        /// Experiment file giving the arm.
        #[arg(long, default_value = DEFAULT_EXPERIMENT)]
        experiment: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "results/maps")]
        out: PathBuf,
    },
}

/// Parses `args`, runs the command and returns the process exit code.
pub fn main_exit_code(args: Vec<String>) -> i32 {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand) {
                let _ = e.print();
                return 0;
            }
            let text = e.render().to_string();
            let first = text.lines().next().unwrap_or("invalid arguments").trim_start_matches("error: ");
            eprintln!("<command line>: {first} (see `reachgrasp --help`)");
            return 2;
        }
    };
    match dispatch(cli) {
        Ok(()) => 0,
        Err(e) => match e.downcast_ref::<InputError>() {
            Some(ie) => {
                eprintln!("{ie}");
                2
            }
            None => {
                eprintln!("error: {e:#}");
                1
            }
        },
    }
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run { experiment, threads, out, repetitions, format, quiet } => cmd_run(&experiment, threads, out, repetitions, format, quiet),
        Command::Maps { command: MapsCommand::Generate { seed, experiment, out, only } } => cmd_generate(seed, &experiment, out, &only),
        Command::Maps { command: MapsCommand::Render { maps, experiment, out } } => cmd_render(&maps, &experiment, &out),
        Command::Fit { data, formula, family, link, factor, reference, filter, contrasts, agq, json } => {
            if agq == 0 || agq > 50 {
                return Err(InputError::flag("--agq", "must be between 1 and 50").into());
            }
            let mut coding = crate::analysis::Coding { factors: factor.into_iter().collect(), ..Default::default() };
            for r in reference {
                let (k, v) = r.split_once('=').ok_or_else(|| InputError::flag("--reference", format!("`{r}` must be column=level")))?;
                coding.reference.insert(k.trim().to_string(), v.trim().to_string());
            }
            let contrasts = match contrasts {
                ContrastArg::Treatment => crate::analysis::Contrasts::Treatment,
                ContrastArg::Sum => crate::analysis::Contrasts::Sum,
            };
            let req = crate::analysis::fit::ModelRequest { formula, family, link, filters: filter, coding, contrasts, n_agq: agq };
            let report = crate::analysis::fit::fit_glm(&data, &req)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", crate::analysis::fit::render(&report));
            }
            Ok(())
        }
        Command::Analyze { study, data, out } => cmd_analyze(&study, data, out),
        Command::Robot { command } => cmd_robot(command),
        Command::Learn { object, force } => cmd_learn(&object, force),
        Command::Scene { command } => cmd_scene(command),
        Command::Bench { command } => cmd_bench(command),
        Command::Summary { runs } => {
            // A reach-to-grasp study's rows have their own schema (and summary): its Parquet
            // footer names the experiment, whose `world.kind` says which.
            let reach = runs.extension().is_some_and(|e| e == "parquet")
                && store::read_parquet_metadata(&runs).ok().and_then(|m| m.get("reachgrasp.experiment").map(|t| runner::reach::is_reach_file(t))).unwrap_or(false);
            if reach {
                let df = store::read_parquet(&runs).map_err(|e| InputError::new(&runs, "file", format!("not a readable Parquet file: {e}")))?;
                let rows = crate::store::ReachRow::from_dataframe(&df).map_err(|e| InputError::new(&runs, "columns", e.to_string()))?;
                let first = rows.first().map(|f| f.smoother.clone());
                let times: Vec<f64> = rows.iter().filter(|r| Some(&r.smoother) == first.as_ref()).map(|r| r.planning_time_s).collect();
                print!("{}", runner::summary::render_reach(&rows, &times));
                return Ok(());
            }
            let rows = read_runs(&runs)?;
            print!("{}", runner::summary::render(&rows));
            Ok(())
        }
    }
}

fn cmd_run(path: &Path, threads: Option<usize>, out: Option<PathBuf>, repetitions: Option<u32>, format: Format, quiet: bool) -> anyhow::Result<()> {
    if threads == Some(0) {
        return Err(InputError::flag("--threads", "must be at least 1").into());
    }
    if repetitions == Some(0) {
        return Err(InputError::flag("--repetitions", "must be at least 1").into());
    }
    let opts = RunOptions { threads, repetitions, quiet };
    if std::fs::read_to_string(path).is_ok_and(|t| runner::reach::is_reach_file(&t)) {
        return run_reach(path, &opts, out, format);
    }
    let exp = Experiment::load(path)?;
    let trials = runner::expand(&exp, repetitions).len();
    if !quiet {
        eprintln!("{}: {trials} trials × {} smoothers", exp.file.study.name, exp.smoothers.len());
    }
    let sweep = runner::run(&exp, &opts)?;
    let dir = out.unwrap_or_else(|| PathBuf::from("results").join(&exp.file.study.name));
    let meta = runner::metadata(&exp, &opts);
    let file = runner::write_results(&dir, format, &sweep, &meta, exp.file.world.arm.dof())?;
    println!("wrote {} rows to {} in {:.2} s", sweep.rows.len(), file.display(), sweep.wall_time_s);
    print!("{}", runner::summary::render(&sweep.rows));
    Ok(())
}

fn run_reach(path: &Path, opts: &RunOptions, out: Option<PathBuf>, format: Format) -> anyhow::Result<()> {
    let exp = runner::reach::ReachExperiment::load(path, opts.repetitions, opts.quiet)?;
    if !opts.quiet {
        eprintln!("{}: {} trials × {} smoothers", exp.file.study.name, exp.trials.len(), exp.smoothers.len());
    }
    let sweep = runner::reach::run(&exp, opts)?;
    let dir = out.unwrap_or_else(|| PathBuf::from("results").join(&exp.file.study.name));
    let meta = runner::reach::metadata(&exp, opts);
    let file = runner::reach::write_results(&dir, format, &sweep, &meta, exp.dof())?;
    let n = sweep.rows.len() / exp.smoothers.len().max(1);
    let times: Vec<f64> = sweep.rows.iter().step_by(exp.smoothers.len().max(1)).map(|r| r.planning_time_s).collect();
    println!("wrote {} rows to {} in {:.2} s ({n} plans)", sweep.rows.len(), file.display(), sweep.wall_time_s);
    print!("{}", runner::summary::render_reach(&sweep.rows, &times));
    Ok(())
}

fn cmd_generate(seed: u64, exp_path: &Path, out: Option<PathBuf>, only: &[i64]) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(exp_path).map_err(|e| InputError::new(exp_path, "file", format!("cannot read experiment file: {e}")))?;
    let file = runner::experiment::ExperimentFile::parse(exp_path, &text)?;
    runner::experiment::validate_arm(exp_path, &file.world.arm)?;
    runner::experiment::validate_planner(exp_path, &file.planner)?;
    let dir = out.unwrap_or_else(|| exp_path.parent().unwrap_or(Path::new(".")).join(&file.world.maps_dir));
    let ids: Vec<i64> = if only.is_empty() { (1..=12).collect() } else { only.to_vec() };
    if let Some(bad) = ids.iter().find(|i| !(1..=12).contains(*i)) {
        return Err(InputError::flag("--only", format!("map numbers run from 1 to 12, got {bad}")).into());
    }
    for id in ids {
        let g = generate::generate_map(seed, id, &file.world.arm, &file.planner).with_context(|| format!("no acceptable candidate for map {id}"))?;
        let png = dir.join(&g.spec.image);
        let toml_path = runner::experiment::map_path(&dir, id);
        let text = format!(
            "# Generated by `reachgrasp maps generate --seed {seed}` (reachgrasp {}).\n{}",
            env!("CARGO_PKG_VERSION"),
            toml::to_string(&g.spec)?
        );
        store::write_atomically(&png, |w| Ok(std::io::Write::write_all(w, &g.grid.to_png_bytes())?))?;
        store::write_atomically(&toml_path, |w| Ok(std::io::Write::write_all(w, text.as_bytes())?))?;
        println!(
            "map {id:>2} ({:<6}) density {:.3}, {} candidates, median CD calls RRT-Connect {}{}",
            g.spec.level.name(),
            g.spec.density,
            g.attempts,
            g.median_cd.0,
            if g.median_cd.1 > 0 { format!(", goal-biased RRT {}", g.median_cd.1) } else { String::new() }
        );
    }
    Ok(())
}

fn cmd_render(maps: &[PathBuf], exp_path: &Path, out: &Path) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(exp_path).map_err(|e| InputError::new(exp_path, "file", format!("cannot read experiment file: {e}")))?;
    let file = runner::experiment::ExperimentFile::parse(exp_path, &text)?;
    runner::experiment::validate_arm(exp_path, &file.world.arm)?;
    let list: Vec<PathBuf> = if maps.is_empty() {
        let dir = exp_path.parent().unwrap_or(Path::new(".")).join(&file.world.maps_dir);
        (1..=12).map(|i| runner::experiment::map_path(&dir, i)).filter(|p| p.exists()).collect()
    } else {
        maps.to_vec()
    };
    std::fs::create_dir_all(out)?;
    for mp in list {
        let m = MapFile::load(&mp)?;
        let checker = crate::collision::PlanarArmChecker::new(file.world.arm.clone(), m.grid.clone());
        runner::experiment::validate_endpoints(&m, &checker)?;
        let name = mp.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "map".into());
        let target = out.join(format!("{name}.png"));
        let tmp = out.join(format!(".{name}.tmp-{}.png", std::process::id()));
        let r = crate::plots::map_render::render_map(&m.grid, &file.world.arm, &m.spec.q_init_deg, &m.spec.q_goal_deg, &tmp);
        match r {
            Ok(()) => std::fs::rename(&tmp, &target)?,
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                return Err(e);
            }
        }
        println!("wrote {}", target.display());
    }
    Ok(())
}

fn cmd_analyze(study: &str, data: Option<PathBuf>, out: Option<PathBuf>) -> anyhow::Result<()> {
    use crate::analysis::spec::{self, AnalysisSpec};
    let spec_path = if study.ends_with(".toml") { PathBuf::from(study) } else { PathBuf::from("analysis").join(format!("{study}.toml")) };
    if !spec_path.exists() {
        return Err(InputError::new(&spec_path, "file", format!("no analysis spec for study `{study}`")).into());
    }
    let spec = AnalysisSpec::read(&spec_path)?;
    let data = data.unwrap_or_else(|| spec.data_path());
    let frame = crate::analysis::Frame::read(&data, None)?;
    let mut result = spec::run(&spec, &spec_path, &frame)?;
    let headline = match &spec.headlines {
        Some(h) => {
            let t = spec::headline_table(&frame.apply_filters(&spec.filters, &spec_path, "filters")?, h)?;
            result.tables.push(t.clone());
            Some(t)
        }
        None => None,
    };
    let dir = out.unwrap_or_else(|| PathBuf::from("results").join(&spec.study).join("tables"));
    let mut all = format!("# {} — tables\n\nData: `{}` ({} rows).\n\n", spec.study, data.display(), frame.len());
    for t in &result.tables {
        store::write_atomically(&dir.join(format!("{}.md", t.name)), |w| Ok(std::io::Write::write_all(w, t.markdown().as_bytes())?))?;
        store::write_atomically(&dir.join(format!("{}.csv", t.name)), |w| Ok(std::io::Write::write_all(w, t.csv().as_bytes())?))?;
        all += &t.markdown();
        all += "\n";
    }
    store::write_atomically(&dir.join("tables.md"), |w| Ok(std::io::Write::write_all(w, all.as_bytes())?))?;
    let json = serde_json::to_string_pretty(&result.models)?;
    store::write_atomically(&dir.join("models.json"), |w| Ok(std::io::Write::write_all(w, json.as_bytes())?))?;
    println!("wrote {} tables and models.json to {}", result.tables.len(), dir.display());
    if !spec.figures.is_empty() {
        let study_dir = data.parent().map(Path::to_path_buf).unwrap_or_default();
        let fig_dir = dir.parent().map(|p| p.join("figures")).unwrap_or_else(|| PathBuf::from("figures"));
        let base = frame.apply_filters(&spec.filters, &spec_path, "filters")?;
        let figs = crate::plots::figures::draw_all(&spec.figures, &spec_path, &base, &frame, &result.models, &study_dir, &fig_dir)?;
        println!("wrote {} figures to {}", figs.len(), fig_dir.display());
    }
    if let Some(t) = headline {
        print!("\n{}", t.markdown());
    }
    Ok(())
}

/// Reads a runs file (Parquet or CSV) back into rows.
pub fn read_runs(path: &Path) -> anyhow::Result<Vec<RunRow>> {
    if !path.exists() {
        return Err(InputError::new(path, "file", "does not exist").into());
    }
    if path.extension().is_some_and(|e| e == "csv") {
        let mut r = csv::Reader::from_path(path)?;
        return Ok(r.deserialize().collect::<Result<Vec<RunRow>, _>>()?);
    }
    let df = store::read_parquet(path).map_err(|e| InputError::new(path, "file", format!("not a readable Parquet file: {e}")))?;
    RunRow::from_dataframe(&df).map_err(|e| InputError::new(path, "columns", e.to_string()).into())
}
