//! `reachgrasp hardware report`: the hardware study's account table and figures
//! ([`crate::hardware::report`]); `reachgrasp hardware send`: one planned trial executed on a
//! running controller ([`crate::hardware::send`]).

use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::Globals;

/// The subcommand of `reachgrasp hardware`.
#[derive(Debug, Args)]
pub struct HardwareArgs {
    #[command(subcommand)]
    command: HardwareCommand,
}

#[derive(Debug, Subcommand)]
enum HardwareCommand {
    /// The account table and the figures of a hardware study's rows.
    Report(ReportArgs),
    /// Execute one planned trial of a runs file on a running controller (`reachgrasp
    /// controller serve --scene <its scene> --target <its target>`, or a real one through
    /// MotoROS), in real time.
    Send(SendArgs),
}

/// The flags of `reachgrasp hardware send`.
#[derive(Debug, Args)]
struct SendArgs {
    /// A runs.parquet (or runs.csv) of a reach-to-grasp or hardware study; its paths file
    /// beside it holds the trial's path.
    runs: PathBuf,
    /// The trial's key (its trial_key column).
    #[arg(long, value_name = "KEY")]
    trial: String,
    /// Which path: a smoother's name or `raw` (default: the trial's first row's smoother).
    #[arg(long)]
    path: Option<String>,
    /// The controller's host.
    #[arg(long, default_value = "127.0.0.1")]
    host: std::net::IpAddr,
    /// Its motion port.
    #[arg(long, default_value_t = 50240)]
    motion_port: u16,
    /// Its state port.
    #[arg(long, default_value_t = 50241)]
    state_port: u16,
    /// The robot whose maximum speeds time the path (experiments/robots/<name>.toml).
    #[arg(long, default_value = "up6")]
    robot: String,
    /// Share of each axis's maximum speed, in (0, 1].
    #[arg(long, default_value_t = 0.25)]
    speed_scale: f64,
}

impl SendArgs {
    fn exec(self, g: &Globals) -> crate::Result<()> {
        let o = crate::hardware::send::SendOptions {
            trial: self.trial,
            path: self.path,
            motion: (self.host, self.motion_port).into(),
            state: (self.host, self.state_port).into(),
            robot: self.robot,
            speed_scale: self.speed_scale,
        };
        print!("{}", crate::hardware::send::send(&g.tree()?, &self.runs, &o)?);
        Ok(())
    }
}

/// The flags of `reachgrasp hardware report`.
#[derive(Debug, Args)]
struct ReportArgs {
    /// The experiment file the rows came from (default: experiments/hardware.toml of the
    /// tree).
    #[arg(long)]
    experiment: Option<PathBuf>,
    /// The results folder (default: results/<study>/).
    #[arg(long)]
    results: Option<PathBuf>,
}

impl HardwareArgs {
    /// Runs the subcommand.
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        match self.command {
            HardwareCommand::Report(a) => a.exec(g),
            HardwareCommand::Send(a) => a.exec(g),
        }
    }
}

impl ReportArgs {
    /// Writes the report; prints what it wrote.
    fn exec(self, g: &Globals) -> crate::Result<()> {
        let experiment = match self.experiment {
            Some(e) => e,
            None => g.tree()?.experiments().join("hardware.toml"),
        };
        print!("{}", crate::hardware::report::report(&experiment, self.results)?);
        Ok(())
    }
}
