//! The command line: flags parsed with clap, then one library call per command. Bad input
//! (a [`reachgrasp::Error::Input`]) ends with one line on stderr and exit code 2; any other
//! failure with exit code 1.

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use reachgrasp::analysis::{fit, Coding, Contrasts, Family, Link};
use reachgrasp::runner::{self, OutputOptions, RunOptions};
use reachgrasp::store::Format;
use reachgrasp::{report, Layout};

/// reachgrasp: reproducible RRT reach-to-grasp planning experiments.
#[derive(Debug, Parser)]
#[command(name = "reachgrasp", version, about, long_about = None)]
pub struct Cli {
    /// The reachgrasp tree to work in (default: the nearest folder at or above the working
    /// directory that holds experiments/; or the REACHGRASP_ROOT environment variable).
    #[arg(long, global = true, value_name = "DIR")]
    root: Option<PathBuf>,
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
        /// Output format: parquet or csv.
        #[arg(long, default_value = "parquet")]
        format: Format,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
        /// Continue the partial results in the output folder (a plain rerun does too).
        #[arg(long, conflicts_with = "restart")]
        resume: bool,
        /// Discard partial results found in the output folder.
        #[arg(long)]
        restart: bool,
        /// Run only shard i of n (e.g. 2/4), into results/<study>/shard-i-of-n/.
        #[arg(long)]
        shard: Option<reachgrasp::runner::checkpoint::Shard>,
        /// Persist completed trials in parts of this many (default: every two seconds).
        #[arg(long)]
        checkpoint_every: Option<usize>,
    },
    /// Write (and with --submit, submit) a Slurm job array running the shards of an
    /// experiment, and a merge job after it.
    Slurm {
        /// The experiment file.
        experiment: PathBuf,
        /// Shards, one array task each.
        #[arg(long)]
        shards: u32,
        /// Partition.
        #[arg(long)]
        partition: Option<String>,
        /// Time limit per task (e.g. 01:00:00).
        #[arg(long)]
        time: Option<String>,
        /// CPUs per task (the sweep's threads).
        #[arg(long, default_value_t = 1)]
        cpus_per_task: u32,
        /// Results folder (default: results/<study>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Submit with sbatch.
        #[arg(long)]
        submit: bool,
    },
    /// Merge shard folders into the results an unsharded run writes.
    Merge {
        /// Shard folders (each with runs.parquet and paths.parquet).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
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
        /// Response family: gaussian, gamma or binomial.
        #[arg(long)]
        family: Family,
        /// Link: identity, log or logit (default: identity for gaussian, log for gamma, logit
        /// for binomial).
        #[arg(long)]
        link: Option<Link>,
        /// Treat these numeric columns as factors (repeatable or comma-separated).
        #[arg(long, value_delimiter = ',')]
        factor: Vec<String>,
        /// Reference level of a factor, as `column=level` (repeatable).
        #[arg(long)]
        reference: Vec<String>,
        /// Row filter `column op value` (==, !=, <, <=, >, >=; repeatable).
        #[arg(long)]
        filter: Vec<String>,
        /// Coefficient contrasts: treatment or sum.
        #[arg(long, default_value = "treatment")]
        contrasts: Contrasts,
        /// Gauss–Hermite points for a mixed model (1 = Laplace, as lme4's nAGQ).
        #[arg(long, default_value_t = 1)]
        agq: usize,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Run a study's analysis spec (analysis/<study>.toml): tables to results/<study>/tables/,
    /// figures to results/<study>/figures/.
    Analyze {
        /// Study name (or a spec file path ending in .toml).
        study: String,
        /// Data file (default: the spec's, else results/<study>/runs.parquet, or runs.csv
        /// when the run wrote CSV); the paths file is read from beside it.
        #[arg(long)]
        data: Option<PathBuf>,
        /// Output folder: tables go to DIR/tables/, figures to DIR/figures/ (default:
        /// results/<study>).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Inspect a robot: forward and inverse kinematics.
    Robot {
        #[command(subcommand)]
        command: RobotCommand,
    },
    /// Draw a 3D scene's cloud with the arm (three orthogonal views and one oblique) as PNG.
    Scene {
        #[command(subcommand)]
        command: SceneCommand,
    },
    /// Every study run (or reused when nothing changed), analysed and judged: the report
    /// results/report/index.html and report.md.
    Reproduce {
        /// Rerun every study even when its results are current.
        #[arg(long)]
        fresh: bool,
        /// Worker threads.
        #[arg(long)]
        threads: Option<usize>,
    },
    /// The thesis's findings (experiments/thesis/findings.toml) judged on our results.
    Findings {
        /// The findings file.
        #[arg(long)]
        file: Option<PathBuf>,
        /// Where to write the Markdown (default: results/report/findings.md).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Write results in other tools' formats.
    Export {
        #[command(subcommand)]
        command: ExportCommand,
    },
    /// Benchmarks: CD calls per second of the distance grid, the KD-tree and the naive scan
    /// (`bench cd`), and OMPL's planners beside ours (`bench ompl`).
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
    /// The simulated robot controller of the hardware stage.
    Controller {
        #[command(subcommand)]
        command: ControllerCommand,
    },
    /// The hardware stage's report (account table and figures).
    Hardware {
        #[command(subcommand)]
        command: HardwareCommand,
    },
    /// Print the summary of a runs file written by `reachgrasp run` (any study kind).
    Summary {
        /// A runs.parquet (or runs.csv).
        runs: PathBuf,
    },
    /// Print the columns of every study kind's runs files, from the row declarations (with
    /// --markdown: the tables of docs/RESULTS.md, which a test keeps equal to them).
    Schema {
        /// Markdown tables (default: one `column type` line per column).
        #[arg(long)]
        markdown: bool,
    },
    /// The regression check on metric distributions: rerun each study's reduced design
    /// (tests/baselines/regress.toml) with another master seed and compare every metric per
    /// cell with the committed baseline; exit 1 naming what shifted.
    Regress {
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
        set: Vec<reachgrasp::regress::Override>,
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
    },
    /// Calibration searches for what the thesis left open, scored on named targets only
    /// (files under experiments/calibration/; results under results/calibration/<name>/).
    Calibrate {
        #[command(subcommand)]
        command: CalibrateCommand,
    },
    /// Every finding's verdict with each unpublished choice of experiments/sensitivity.toml
    /// at the ends of its range (results/sensitivity/; about 15 minutes).
    Sensitivity {
        /// The sensitivity file (default: experiments/sensitivity.toml).
        file: Option<PathBuf>,
        /// Worker threads (default: one per core). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
    },
    /// Compare two Parquet result files column by column (wall-clock columns aside); exit 1
    /// when they differ.
    Compare {
        /// The reference file.
        before: PathBuf,
        /// The file to check.
        after: PathBuf,
    },
}

#[derive(Debug, Subcommand)]
enum CalibrateCommand {
    /// k of triple smoothing, from a sweep of its smoothing CD calls and kept vertices
    /// against classical smoothing.
    Smoothing {
        /// The sweep file (default: experiments/calibration/triple-k.toml).
        file: Option<PathBuf>,
        /// Write the chosen k into the experiment files the sweep names.
        #[arg(long)]
        write: bool,
        /// Worker threads (default: one per core). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
    },
    /// One grasp parameter of the home objects (the pads' friction), swept so uniform WGR
    /// draws succeed as the thesis's IKBiRRT does (Table 1), region draws above their floors.
    Grasp {
        /// The sweep file (default: experiments/calibration/home-grasp.toml).
        file: Option<PathBuf>,
        /// Write the chosen value into the object files.
        #[arg(long)]
        write: bool,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
    },
    /// The home compositions and the arm's initial configuration, searched so the home study
    /// meets the thesis's line-of-sight rate and ND (§4.6).
    Home {
        /// The search file (default: experiments/calibration/home-difficulty.toml).
        file: Option<PathBuf>,
        /// Write the chosen compositions into experiments/scenes/.
        #[arg(long)]
        write: bool,
        /// Worker threads (default: one per core). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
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
enum ControllerCommand {
    /// Serve the simulated controller (MotoROS simple_message) until SIGINT/SIGTERM.
    Serve {
        /// Address to bind.
        #[arg(long, default_value = "127.0.0.1")]
        bind: std::net::IpAddr,
        /// Motion port (one connection at a time).
        #[arg(long, default_value_t = 50240)]
        motion_port: u16,
        /// State port (up to four connections).
        #[arg(long, default_value_t = 50241)]
        state_port: u16,
        /// Robot (experiments/robots/<name>.toml).
        #[arg(long, default_value = "up6")]
        robot: String,
        /// Simulated seconds per wall second.
        #[arg(long, default_value_t = 1.0)]
        speedup: f64,
        /// Step mode: time moves only on `step <seconds>` / `feedback` lines on stdin.
        #[arg(long)]
        step: bool,
        /// Check contacts against this scene (and start at its q_init).
        #[arg(long)]
        scene: Option<String>,
        /// The scene's target object the gripper reaches for (its gripper, and the object as
        /// a solid).
        #[arg(long)]
        target: Option<String>,
        /// Stop after this many wall seconds.
        #[arg(long)]
        seconds: Option<f64>,
    },
}

#[derive(Debug, Subcommand)]
enum HardwareCommand {
    /// The account table and the figures of a hardware study's rows.
    Report {
        /// The experiment file the rows came from (default: experiments/hardware.toml of the
        /// tree).
        #[arg(long)]
        experiment: Option<PathBuf>,
        /// The results folder (default: results/<study>/).
        #[arg(long)]
        results: Option<PathBuf>,
    },
}

#[derive(Debug, Subcommand)]
enum SceneCommand {
    /// Write a PNG of the scene's cloud with the arm.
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
    /// CD calls per second on random configurations: the distance grid (the checker the
    /// studies use), the KD-tree alone and the naive scan, with their verdicts compared.
    Cd {
        /// Scene files or names (default: orchard and home-1).
        scenes: Vec<String>,
        /// Random configurations per checker.
        #[arg(long, default_value_t = 20_000, value_parser = clap::value_parser!(u64).range(1..))]
        configs: u64,
        /// Configurations for the naive scan (it is slow).
        #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u64).range(1..))]
        naive_configs: u64,
    },
    /// OMPL's RRTConnect and RRT beside ours on the twelve planar maps (`make bench-ompl`
    /// builds the C++ driver against libompl-dev).
    Ompl {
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
        /// Folder for the problem files and report.md (default: results/bench/ompl).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Debug, Subcommand)]
enum ExportCommand {
    /// OMPL's benchmark log (read by ompl_benchmark_statistics.py into Planner Arena's
    /// database): one planner per algorithm × smoother, one run per row.
    OmplLog {
        /// A runs table (results/<study>/runs.parquet).
        runs: PathBuf,
        /// The log file to write.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Debug, Subcommand)]
enum MapsCommand {
    /// Write the twelve maps (PNG + TOML) deterministically from a seed.
    Generate {
        /// Master seed of the generator.
        #[arg(long)]
        seed: u64,
        /// Experiment file giving the arm and planner settings (default: the smoothing study).
        #[arg(long)]
        experiment: Option<PathBuf>,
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
        /// Experiment file giving the arm (default: the smoothing study).
        #[arg(long)]
        experiment: Option<PathBuf>,
        /// Output folder (default: results/maps).
        #[arg(long)]
        out: Option<PathBuf>,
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
            eprintln!("{}", one_line(&e.render().to_string()));
            return 2;
        }
    };
    match dispatch(cli) {
        Ok(()) => 0,
        Err(e @ reachgrasp::Error::Input(_)) => {
            eprintln!("{e}");
            e.exit_code()
        }
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    }
}

/// clap's whole message on one line: what is wrong, its tips ("a similar argument exists",
/// the missing argument's name), the usage of the command at hand, and a pointer to that
/// command's help (`reachgrasp run --help`, not the top level's).
pub fn one_line(rendered: &str) -> String {
    let mut parts = Vec::new();
    let mut usage = None;
    for line in rendered.lines().map(str::trim).filter(|l| !l.is_empty()) {
        if line.starts_with("For more information") {
            continue;
        }
        if let Some(u) = line.strip_prefix("Usage: ") {
            usage = Some(u.to_string());
        }
        parts.push(line.trim_start_matches("error: ").to_string());
    }
    let mut text = String::new();
    for p in parts {
        if !text.is_empty() {
            text.push_str(if text.ends_with(':') { " " } else { "; " });
        }
        text.push_str(&p);
    }
    // The command at hand: the usage line's words before its first argument.
    let command: Vec<&str> = usage.as_deref().unwrap_or("reachgrasp").split_whitespace().take_while(|w| !w.starts_with(['[', '<', '-'])).collect();
    format!("<command line>: {text} (see `{} --help`)", command.join(" "))
}

fn dispatch(cli: Cli) -> reachgrasp::Result<()> {
    let root = cli.root.clone();
    // Found only by the commands that read the tree (fit, compare, merge, summary and export
    // work on the files they are given, from anywhere).
    let tree = || Layout::discover(root.as_deref());
    match cli.command {
        Command::Run { experiment, threads, out, repetitions, format, quiet, resume, restart, shard, checkpoint_every } => {
            use reachgrasp::runner::checkpoint::ResumeMode;
            if checkpoint_every == Some(0) {
                return Err(reachgrasp::InputError::flag("--checkpoint-every", "must be at least 1").into());
            }
            let resume = if restart {
                ResumeMode::Restart
            } else if resume {
                ResumeMode::Resume
            } else {
                ResumeMode::Auto
            };
            let output = OutputOptions { out, format, resume, shard, checkpoint_every };
            print!("{}", reachgrasp::runner::run_experiment(&experiment, &run_options(threads, repetitions, quiet), &output)?);
        }
        Command::Slurm { experiment, shards, partition, time, cpus_per_task, out, submit } => {
            let o = reachgrasp::runner::slurm::SlurmOptions { shards, partition, time, cpus_per_task, submit };
            print!("{}", reachgrasp::runner::slurm::write_jobs(&experiment, out, &o)?);
        }
        Command::Merge { dirs, out } => print!("{}", runner::merge(&dirs, &out)?),
        Command::Maps { command: MapsCommand::Generate { seed, experiment, out, only } } => {
            let exp = match experiment {
                Some(e) => e,
                None => tree()?.default_experiment(),
            };
            runner::map_generation::generate_maps(seed, &exp, out, &only)?.iter().for_each(|l| println!("{l}"));
        }
        Command::Maps { command: MapsCommand::Render { maps, experiment, out } } => {
            let layout = tree()?;
            let exp = experiment.unwrap_or_else(|| layout.default_experiment());
            let out = out.unwrap_or_else(|| layout.map_renders());
            report::render::render_maps(&exp, &maps, &out)?.iter().for_each(|p| println!("wrote {}", p.display()));
        }
        Command::Fit { data, formula, family, link, factor, reference, filter, contrasts, agq, json } => {
            let coding = Coding { factors: factor.into_iter().collect(), ..Default::default() };
            let req = fit::ModelRequest { formula, family, link, filters: filter, coding, contrasts, n_agq: agq }.with_references(&reference)?;
            let report = fit::fit_glm(&data, &req)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", fit::render(&report));
            }
        }
        Command::Analyze { study, data, out } => {
            // A spec given by path needs no tree (its data and output may be anywhere).
            let layout = match tree() {
                Err(_) if study.ends_with(".toml") => Layout::default(),
                other => other?,
            };
            print!("{}", report::analyze(&layout, &study, data, out)?)
        }
        Command::Robot { command: RobotCommand::Fk { robot, q } } => report::kinematics::forward_kinematics(&tree()?, &robot, &q)?.print(),
        Command::Robot { command: RobotCommand::Ik { robot, pose } } => report::kinematics::inverse_kinematics(&tree()?, &robot, &pose)?.print(),
        Command::Learn { object, force } => print!("{}", report::learn::learn_object(&tree()?, &object, force)?),
        Command::Scene { command: SceneCommand::Render { scene, config, target, out } } => {
            println!("wrote {}", report::render::render_scene_file(&tree()?, &scene, &config, target.as_deref(), out)?.display());
        }
        Command::Bench { command: BenchCommand::Cd { scenes, configs, naive_configs } } => {
            print!("{}", report::bench::render_cd(&report::bench::bench_cd(&tree()?, &scenes, configs as usize, naive_configs as usize)?));
        }
        Command::Reproduce { fresh, threads } => {
            let (_, summary) = reachgrasp::reproduce::reproduce(
                &tree()?,
                &reachgrasp::reproduce::ReproduceOptions { fresh, threads, kinds: std::sync::Arc::new(reachgrasp::kinds::all()) },
            )?;
            print!("{summary}");
        }
        Command::Findings { file, out } => {
            let layout = tree()?;
            let file = file.unwrap_or_else(|| layout.experiments().join("thesis/findings.toml"));
            let findings = report::findings::read_findings(&file)?;
            let text = report::findings::render(&report::findings::judge(&layout, &findings));
            let out = out.unwrap_or_else(|| layout.results().join("report/findings.md"));
            reachgrasp::base::write_bytes_atomically(&out, text.as_bytes())?;
            print!("{text}");
        }
        Command::Export { command: ExportCommand::OmplLog { runs, out } } => {
            println!("wrote {} runs to {}", reachgrasp::store::ompl_log::export(&runs, &out)?, out.display());
        }
        Command::Bench { command: BenchCommand::Ompl { driver, runs, configs, seed, time_limit, out } } => {
            if !(time_limit.is_finite() && time_limit > 0.0) {
                return Err(reachgrasp::InputError::flag("--time-limit", format!("must be a positive number of seconds, got {time_limit}")).into());
            }
            // Before any problem file is written.
            if !driver.is_file() {
                return Err(reachgrasp::InputError::flag("--driver", format!("no such file: {} (make bench-ompl builds it)", driver.display())).into());
            }
            let layout = tree()?;
            let out = out.unwrap_or_else(|| layout.results().join("bench/ompl"));
            let s = report::ompl::OmplBenchSettings { driver, runs: runs as usize, configs: configs as usize, seed, time_limit_s: time_limit, out };
            let text = report::ompl::render_ompl(&report::ompl::bench_ompl(&layout, &s)?, &s);
            print!("{text}");
            reachgrasp::base::write_bytes_atomically(&s.out.join("report.md"), text.as_bytes())?;
        }
        Command::Controller { command: ControllerCommand::Serve { bind, motion_port, state_port, robot, speedup, step, scene, target, seconds } } => {
            let o = reachgrasp::hardware::serve::ServeOptions { bind, motion_port, state_port, robot, speedup, step, scene, target, seconds };
            eprint!("{}", reachgrasp::hardware::serve::serve(&tree()?, &o)?);
        }
        Command::Hardware { command: HardwareCommand::Report { experiment, results } } => {
            let experiment = match experiment {
                Some(e) => e,
                None => tree()?.experiments().join("hardware.toml"),
            };
            print!("{}", reachgrasp::hardware::report::report(&experiment, results)?);
        }
        Command::Summary { runs } => print!("{}", reachgrasp::kinds::all().summarize_file(&runs)?),
        Command::Schema { markdown } => print!("{}", reachgrasp::kinds::schema(markdown)),
        Command::Regress { update_baseline, studies, seed, set, perturb, selftest, config, perturbations, out, threads, quiet } => {
            use reachgrasp::regress;
            let run = run_options(threads, None, quiet);
            run.validate()?;
            let layout = tree()?;
            let config = config.unwrap_or_else(|| layout.at(regress::CONFIG));
            let perturbations = perturbations.unwrap_or_else(|| layout.at(regress::selftest::PERTURBATIONS));
            let out = out.unwrap_or_else(|| layout.results().join("regress"));
            if update_baseline {
                for p in regress::update_baselines(layout.root(), &config, &studies, &run)? {
                    let file = regress::baseline_path(config.parent().unwrap_or(std::path::Path::new(".")), &p.study);
                    println!("{}: baseline of {} rows (seed {}, commit {}) in {}", p.study, p.rows, p.master_seed, p.commit, file.display());
                }
                return Ok(());
            }
            let (mut overrides, mut studies) = (set, studies);
            if let Some(name) = &perturb {
                let cfg = regress::Config::load(&config)?;
                let all = regress::selftest::Perturbations::load(&perturbations, &cfg)?;
                let p = all.get(name)?;
                overrides.extend(p.overrides());
                // A perturbation is applied to the studies it lists (its settings may not
                // exist in the others' experiments), unless --study names some.
                if studies.is_empty() {
                    studies = p.studies.clone();
                }
            }
            let o = regress::CheckOptions { root: layout.root().to_path_buf(), config, only: studies, seed, overrides, out, run };
            if selftest {
                let t = regress::selftest::run(&o, &perturbations)?;
                print!("{}", t.markdown());
                println!("(written to {})", o.out.join("selftest.md").display());
                if let Some(e) = regress::selftest::failure(&t) {
                    return Err(e);
                }
                return Ok(());
            }
            let reports = regress::check(&o)?;
            for r in &reports {
                println!("{}", r.terminal(8));
            }
            println!("(full tables in {}/<study>.md and .json)", o.out.display());
            if let Some(e) = regress::failure(&reports) {
                return Err(e);
            }
        }
        Command::Calibrate { command: CalibrateCommand::Smoothing { file, write, threads, quiet } } => {
            let layout = tree()?;
            let run = run_options(threads, None, quiet);
            run.validate()?;
            let file = file.unwrap_or_else(|| layout.experiments().join("calibration/triple-k.toml"));
            let (_, _, report) = reachgrasp::calibrate::smoothing::run(&layout, &file, write, &run)?;
            print!("{report}");
        }
        Command::Calibrate { command: CalibrateCommand::Grasp { file, write, quiet } } => {
            let layout = tree()?;
            let file = file.unwrap_or_else(|| layout.experiments().join("calibration/home-grasp.toml"));
            let (_, _, report) = reachgrasp::calibrate::grasp::run(&layout, &file, write, quiet)?;
            print!("{report}");
        }
        Command::Calibrate { command: CalibrateCommand::Home { file, write, threads, quiet } } => {
            let layout = tree()?;
            let run = run_options(threads, None, quiet);
            run.validate()?;
            let file = file.unwrap_or_else(|| layout.experiments().join("calibration/home-difficulty.toml"));
            let (_, report) = reachgrasp::calibrate::home::run(&layout, &file, write, &run)?;
            print!("{report}");
        }
        Command::Sensitivity { file, threads, quiet } => {
            let layout = tree()?;
            let run = run_options(threads, None, quiet);
            run.validate()?;
            let file = file.unwrap_or_else(|| layout.experiments().join("sensitivity.toml"));
            let (_, table) = reachgrasp::calibrate::sensitivity::run(&layout, &file, &run)?;
            print!("{table}");
        }
        Command::Compare { before, after } => {
            let c = reachgrasp::store::compare::compare_files(&before, &after)?;
            print!("{c}");
            if !c.identical() {
                return Err(reachgrasp::Error::Failed(format!("{} and {} differ", before.display(), after.display())));
            }
        }
    }
    Ok(())
}

/// The options of a sweep from the flags, with every study kind of the harness.
fn run_options(threads: Option<usize>, repetitions: Option<u32>, quiet: bool) -> RunOptions {
    reachgrasp::kinds::with_all(RunOptions { threads, repetitions, quiet, ..Default::default() })
}

#[cfg(test)]
mod tests {
    use super::one_line;

    #[test]
    fn clap_messages_become_one_line_with_their_tips_and_the_subcommands_help() {
        let rendered = "error: unexpected argument '--thread' found\n\n  tip: a similar argument exists: '--threads'\n\nUsage: reachgrasp run --threads <THREADS> <EXPERIMENT>\n\nFor more information, try '--help'.\n";
        assert_eq!(
            one_line(rendered),
            "<command line>: unexpected argument '--thread' found; tip: a similar argument exists: '--threads'; Usage: reachgrasp run --threads <THREADS> <EXPERIMENT> (see `reachgrasp run --help`)"
        );
        let missing = "error: the following required arguments were not provided:\n  <EXPERIMENT>\n\nUsage: reachgrasp run <EXPERIMENT>\n\nFor more information, try '--help'.\n";
        assert_eq!(
            one_line(missing),
            "<command line>: the following required arguments were not provided: <EXPERIMENT>; Usage: reachgrasp run <EXPERIMENT> (see `reachgrasp run --help`)"
        );
        assert_eq!(one_line("error: bad\n"), "<command line>: bad (see `reachgrasp --help`)");
    }
}
