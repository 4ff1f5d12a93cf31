//! `reachgrasp robot fk|ik`: a robot's forward and inverse kinematics
//! ([`crate::ops::robot`]).

use crate::ops::robot;
use clap::{Args, Subcommand};

use super::Globals;

/// The subcommand of `reachgrasp robot`.
#[derive(Debug, Args)]
pub struct RobotArgs {
    #[command(subcommand)]
    command: RobotCommand,
}

#[derive(Debug, Subcommand)]
enum RobotCommand {
    /// TCP pose for joint angles (degrees): position, then the rotation matrix row by row.
    Fk(FkArgs),
    /// Every IK solution within limits (degrees, one per line) for a TCP pose.
    ///
    /// The pose is x y z (robot units) and rx ry rz in degrees: extrinsic rotations about the
    /// fixed x, then y, then z axes (roll-pitch-yaw, R = Rz(rz)·Ry(ry)·Rx(rx)).
    Ik(IkArgs),
}

/// The flags of `reachgrasp robot fk`.
#[derive(Debug, Args)]
struct FkArgs {
    /// `orchard-arm`, `up6`, `panda`, or any experiments/robots/<name>.toml.
    robot: String,
    /// Joint angles, degrees.
    #[arg(allow_negative_numbers = true, num_args = 1..)]
    q: Vec<f64>,
}

/// The flags of `reachgrasp robot ik`.
#[derive(Debug, Args)]
struct IkArgs {
    /// `orchard-arm`, `up6`, `panda`, or any experiments/robots/<name>.toml.
    robot: String,
    /// x y z rx ry rz.
    #[arg(allow_negative_numbers = true, num_args = 6)]
    pose: Vec<f64>,
    /// A redundant arm's free joint (q7 of the Panda), degrees; without it the solver tries
    /// 16 values spread over the joint's range.
    #[arg(long, allow_negative_numbers = true)]
    free: Option<f64>,
}

impl RobotArgs {
    /// Runs the subcommand.
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        match self.command {
            RobotCommand::Fk(a) => a.exec(g),
            RobotCommand::Ik(a) => a.exec(g),
        }
    }
}

impl FkArgs {
    /// Prints the TCP pose.
    fn exec(self, g: &Globals) -> crate::Result<()> {
        robot::forward_kinematics(&g.tree()?, &self.robot, &self.q)?.print();
        Ok(())
    }
}

impl IkArgs {
    /// Prints every solution.
    fn exec(self, g: &Globals) -> crate::Result<()> {
        robot::inverse_kinematics(&g.tree()?, &self.robot, &self.pose, self.free)?.print();
        Ok(())
    }
}
