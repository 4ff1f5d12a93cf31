//! `reachgrasp controller serve`: the simulated robot controller of the hardware stage
//! ([`crate::hardware::serve`]).

use crate::hardware::serve::{self, ServeOptions};
use clap::{Args, Subcommand};

use super::Globals;

/// The subcommand of `reachgrasp controller`.
#[derive(Debug, Args)]
pub struct ControllerArgs {
    #[command(subcommand)]
    command: ControllerCommand,
}

#[derive(Debug, Subcommand)]
enum ControllerCommand {
    /// Serve the simulated controller (MotoROS simple_message) until SIGINT/SIGTERM.
    Serve(ServeArgs),
}

/// The flags of `reachgrasp controller serve`.
#[derive(Debug, Args)]
struct ServeArgs {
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
}

impl ControllerArgs {
    /// Runs the subcommand.
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        match self.command {
            ControllerCommand::Serve(a) => a.exec(g),
        }
    }
}

impl ServeArgs {
    /// Serves until stopped; its account goes to stderr.
    fn exec(self, g: &Globals) -> crate::Result<()> {
        let o = ServeOptions {
            bind: self.bind,
            motion_port: self.motion_port,
            state_port: self.state_port,
            robot: self.robot,
            speedup: self.speedup,
            step: self.step,
            scene: self.scene,
            target: self.target,
            seconds: self.seconds,
        };
        eprint!("{}", serve::serve(&g.tree()?, &o)?);
        Ok(())
    }
}
