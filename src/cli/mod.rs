//! The command line, as a library entry point: flags parsed with clap, then one library call
//! per command, each command a module of its own (its args struct and one `exec`). Bad input
//! (a [`crate::Error::is_input`] one) ends with one line on stderr and exit code 2; any other failure
//! with exit code 1.
//!
//! The `reachgrasp` binary is [`main`]. A crate of one's own gets the same command line with
//! its own planners and study kinds through [`main_with`]: every command that runs, re-runs
//! or checks a study (`run`, `view`, `regress`, `calibrate`, `sensitivity`, `summary`) then
//! knows them (docs/EXTENDING.md, examples/own_home_planner.rs).

mod analyze;
mod bench;
mod calibrate;
mod compare;
mod controller;
mod export;
mod findings;
mod fit;
mod hardware;
mod learn;
mod maps;
mod merge;
mod regress;
mod reproduce;
mod robot;
mod run;
mod scene;
mod schema;
mod sensitivity;
mod slurm;
mod summary;
mod view;

use std::path::{Path, PathBuf};

use std::sync::Arc;

use clap::{Parser, Subcommand};

use crate::planner::Registry;
use crate::runner::kind::Kinds;
use crate::runner::RunOptions;
use crate::{InputError, Layout};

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
    Run(run::RunArgs),
    /// Write (and with --submit, submit) a Slurm job array running the shards of an
    /// experiment, and a merge job after it.
    Slurm(slurm::SlurmArgs),
    /// Merge shard folders into the results an unsharded run writes.
    Merge(merge::MergeArgs),
    /// Generate or draw the planar maps.
    Maps(maps::MapsArgs),
    /// Fit one model (GLM, or OLS with a Type III ANOVA) on any Parquet or CSV table.
    Fit(fit::FitArgs),
    /// Run a study's analysis spec (analysis/<study>.toml): tables to results/<study>/tables/,
    /// figures to results/<study>/figures/.
    Analyze(analyze::AnalyzeArgs),
    /// Inspect a robot: forward and inverse kinematics.
    Robot(robot::RobotArgs),
    /// Draw a 3D scene's cloud with the arm (three orthogonal views and one oblique) as PNG.
    Scene(scene::SceneArgs),
    /// Every study run (or reused when nothing changed), analysed and judged: the report
    /// results/report/index.html and report.md.
    Reproduce(reproduce::ReproduceArgs),
    /// The thesis's findings (experiments/thesis/findings.toml) judged on our results.
    Findings(findings::FindingsArgs),
    /// Write results in other tools' formats.
    Export(export::ExportArgs),
    /// Benchmarks: CD calls per second of the distance grid, the KD-tree and the naive scan
    /// (`bench cd`), and OMPL's planners beside ours (`bench ompl`).
    Bench(bench::BenchArgs),
    /// Learn an object's grasp knowledge: graspability map → regions → mixtures, plus WGRs.
    Learn(learn::LearnArgs),
    /// The simulated robot controller of the hardware stage.
    Controller(controller::ControllerArgs),
    /// The hardware stage's report (account table and figures).
    Hardware(hardware::HardwareArgs),
    /// Print the summary of a runs file written by `reachgrasp run` (any study kind).
    Summary(summary::SummaryArgs),
    /// Print the columns of every study kind's runs files, from the row declarations (with
    /// --markdown: the tables of docs/RESULTS.md, which a test keeps equal to them).
    Schema(schema::SchemaArgs),
    /// The regression check on metric distributions: rerun each study's reduced design
    /// (tests/baselines/regress.toml) with another master seed and compare every metric per
    /// cell with the committed baseline; exit 1 naming what shifted.
    Regress(regress::RegressArgs),
    /// Calibration searches for what the thesis left open, scored on named targets only
    /// (files under experiments/calibration/; results under results/calibration/<name>/).
    Calibrate(calibrate::CalibrateArgs),
    /// Every finding's verdict with each unpublished choice of experiments/sensitivity.toml
    /// at the ends of its range (results/sensitivity/; about 6 minutes with the grasp models cached).
    Sensitivity(sensitivity::SensitivityArgs),
    /// Compare two Parquet result files column by column (wall-clock columns aside); exit 1
    /// when they differ.
    Compare(compare::CompareArgs),
    /// Watch trials move: chosen trials of a runs file re-run (their trees recorded) and
    /// drawn in a self-contained 3D page (three.js inlined; planar studies from above).
    View(view::ViewArgs),
}

/// What the command line knows beyond its flags: the planners experiment files may name and
/// the study kinds they may be. [`Extensions::default`] is the harness's own (the built-in
/// planners, every study kind); one's own adds to them before [`main_with`].
pub struct Extensions {
    /// The planners (`factors.algorithm`).
    pub planners: Registry,
    /// The study kinds (`world.kind`).
    pub kinds: Kinds,
}

impl Default for Extensions {
    fn default() -> Self {
        Self { planners: Registry::builtin(), kinds: crate::kinds::all() }
    }
}

/// What every command's `exec` gets besides its own flags: the global `--root`, and the
/// planners and study kinds of this command line.
pub struct Globals {
    root: Option<PathBuf>,
    planners: Arc<Registry>,
    kinds: Arc<Kinds>,
}

impl Globals {
    /// The tree to work in ([`Layout::discover`] from `--root`), looked for only by the
    /// commands that read it (fit, compare, merge, summary and export work on the files they
    /// are given, from anywhere).
    pub fn tree(&self) -> Result<Layout, InputError> {
        Layout::discover(self.root())
    }

    /// The `--root` flag, if given.
    pub fn root(&self) -> Option<&Path> {
        self.root.as_deref()
    }

    /// The options of a sweep from the flags, with this command line's planners and kinds.
    pub fn run_options(&self, threads: Option<usize>, repetitions: Option<u32>, quiet: bool) -> RunOptions {
        RunOptions { threads, repetitions, quiet, planners: self.planners.clone(), kinds: self.kinds.clone() }
    }

    /// This command line's study kinds.
    pub fn kinds(&self) -> &Arc<Kinds> {
        &self.kinds
    }
}

/// The `reachgrasp` binary: [`main_with`] the harness's own planners and kinds.
pub fn main() -> ! {
    main_with(Extensions::default())
}

/// The command line over `ext`'s planners and study kinds, on the process's arguments; exits
/// with the command's code (0, 1 for a failure, 2 for bad input).
pub fn main_with(ext: Extensions) -> ! {
    // Like any Unix filter: a closed pipe (`reachgrasp learn mug | head`) ends the process
    // quietly instead of panicking inside `println!`.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    std::process::exit(exit_code_with(std::env::args().collect(), ext))
}

/// Parses `args` (the program name first), runs the command with the harness's own planners
/// and kinds and returns the process exit code.
pub fn main_exit_code(args: Vec<String>) -> i32 {
    exit_code_with(args, Extensions::default())
}

/// Parses `args` (the program name first), runs the command over `ext` and returns the
/// process exit code; what a test of one's own command line calls.
pub fn exit_code_with(args: Vec<String>, ext: Extensions) -> i32 {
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
    let g = Globals { root: cli.root, planners: Arc::new(ext.planners), kinds: Arc::new(ext.kinds) };
    match dispatch(cli.command, &g) {
        Ok(()) => 0,
        Err(e) if e.is_input() => {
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

/// Runs the parsed command.
fn dispatch(command: Command, g: &Globals) -> crate::Result<()> {
    match command {
        Command::Run(a) => a.exec(g),
        Command::Slurm(a) => a.exec(g),
        Command::Merge(a) => a.exec(g),
        Command::Maps(a) => a.exec(g),
        Command::Fit(a) => a.exec(g),
        Command::Analyze(a) => a.exec(g),
        Command::Robot(a) => a.exec(g),
        Command::Scene(a) => a.exec(g),
        Command::Reproduce(a) => a.exec(g),
        Command::Findings(a) => a.exec(g),
        Command::Export(a) => a.exec(g),
        Command::Bench(a) => a.exec(g),
        Command::Learn(a) => a.exec(g),
        Command::Controller(a) => a.exec(g),
        Command::Hardware(a) => a.exec(g),
        Command::Summary(a) => a.exec(g),
        Command::Schema(a) => a.exec(g),
        Command::Regress(a) => a.exec(g),
        Command::Calibrate(a) => a.exec(g),
        Command::Sensitivity(a) => a.exec(g),
        Command::Compare(a) => a.exec(g),
        Command::View(a) => a.exec(g),
    }
}

#[cfg(test)]
mod tests {
    use super::{one_line, Cli};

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

    /// clap's own consistency checks of the whole command tree (names, groups, conflicts).
    #[test]
    fn the_command_tree_is_consistent() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }

    /// `--resume` and `--restart` are one group: either alone parses, both together are
    /// refused, whatever their order.
    #[test]
    fn resume_and_restart_exclude_each_other() {
        use clap::Parser;
        for ok in [&["reachgrasp", "run", "x.toml", "--resume"][..], &["reachgrasp", "run", "x.toml", "--restart"], &["reachgrasp", "run", "x.toml"]] {
            assert!(Cli::try_parse_from(ok).is_ok(), "{ok:?}");
        }
        for both in [["reachgrasp", "run", "x.toml", "--resume", "--restart"], ["reachgrasp", "run", "x.toml", "--restart", "--resume"]] {
            let e = Cli::try_parse_from(both).unwrap_err();
            assert_eq!(e.kind(), clap::error::ErrorKind::ArgumentConflict, "{both:?}");
        }
    }
}
