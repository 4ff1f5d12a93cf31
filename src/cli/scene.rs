//! `reachgrasp scene render`: a 3D scene's cloud drawn with the arm as PNG
//! ([`crate::ops::scene`]).

use std::path::PathBuf;

use crate::ops;
use clap::{Args, Subcommand};

use super::Globals;

/// The subcommand of `reachgrasp scene`.
#[derive(Debug, Args)]
pub struct SceneArgs {
    #[command(subcommand)]
    command: SceneCommand,
}

#[derive(Debug, Subcommand)]
enum SceneCommand {
    /// Write a PNG of the scene's cloud with the arm.
    Render(RenderArgs),
}

/// The flags of `reachgrasp scene render`.
#[derive(Debug, Args)]
struct RenderArgs {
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
}

impl SceneArgs {
    /// Runs the subcommand.
    pub fn exec(self, g: &Globals) -> crate::Result<()> {
        match self.command {
            SceneCommand::Render(a) => a.exec(g),
        }
    }
}

impl RenderArgs {
    /// Draws the scene; prints the file written.
    fn exec(self, g: &Globals) -> crate::Result<()> {
        let file = ops::scene::render_scene_file(&g.tree()?, &self.scene, &self.config, self.target.as_deref(), self.out)?;
        println!("wrote {}", file.display());
        Ok(())
    }
}
