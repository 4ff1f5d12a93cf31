//! Map files: one TOML per map naming its bitmap, density level, start and goal.
//!
//! The PNG beside it is authoritative for the obstacles; the TOML's rectangle list records
//! how the generator drew them, for people reading the file.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::bitmap::{OccupancyMap, Rect};
use crate::base::{parse_toml, InputError};

/// Obstacle-density level of a map (thesis Appendix I: Low 1–4, Medium 5–8, High 9–12).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DensityLevel {
    /// Low density (level 1).
    Low,
    /// Medium density (level 2).
    Medium,
    /// High density (level 3).
    High,
}

impl DensityLevel {
    /// The thesis's numeric level, 1–3.
    pub fn number(self) -> i64 {
        match self {
            Self::Low => 1,
            Self::Medium => 2,
            Self::High => 3,
        }
    }

    /// The lower-case name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Low => "low",
            Self::Medium => "medium",
            Self::High => "high",
        }
    }
}

/// The contents of one map TOML.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapFile {
    /// Map number, 1–12 in the smoothing study.
    pub id: i64,
    /// Density level.
    pub level: DensityLevel,
    /// The bitmap, relative to this file's folder.
    pub image: String,
    /// Start configuration, degrees.
    pub q_init_deg: Vec<f64>,
    /// Goal configuration, degrees.
    pub q_goal_deg: Vec<f64>,
    /// Occupied fraction of the bitmap (informational).
    #[serde(default)]
    pub density: f64,
    /// True for the "bug trap" map (thesis Fig. 42).
    #[serde(default)]
    pub bug_trap: bool,
    /// Free-text note from the generator.
    #[serde(default)]
    pub note: String,
    /// The rectangles the generator drew (informational; the image is authoritative).
    #[serde(default)]
    pub obstacles: Vec<Rect>,
}

/// A map file together with its loaded bitmap.
#[derive(Debug, Clone)]
pub struct LoadedMap {
    /// Where the TOML was read from.
    pub path: PathBuf,
    /// The parsed TOML.
    pub spec: MapFile,
    /// The bitmap.
    pub grid: OccupancyMap,
}

impl MapFile {
    /// Reads and parses a map TOML (syntax and types only).
    pub fn read(path: &Path) -> Result<Self, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| InputError::new(path, "file", format!("cannot read map file: {e}")))?;
        parse_toml(path, &text)
    }

    /// Reads the TOML and the bitmap it names.
    pub fn load(path: &Path) -> Result<LoadedMap, InputError> {
        let spec = Self::read(path)?;
        let img = path.parent().unwrap_or(Path::new(".")).join(&spec.image);
        if !img.exists() {
            return Err(InputError::new(path, "image", format!("{} does not exist", img.display())));
        }
        let grid = OccupancyMap::load_png(&img)?;
        spec.check_against(path, &grid)?;
        Ok(LoadedMap { path: path.to_path_buf(), spec, grid })
    }

    /// The file must not contradict its image: the rectangles it lists (when it lists any)
    /// draw exactly the image's obstacles, and a density it states is the image's (to the
    /// four decimals the generator writes).
    pub fn check_against(&self, path: &Path, grid: &OccupancyMap) -> Result<(), InputError> {
        if !self.obstacles.is_empty() {
            let mut drawn = OccupancyMap::empty(grid.width(), grid.height());
            for r in &self.obstacles {
                drawn.fill_rect(*r);
            }
            if &drawn != grid {
                return Err(InputError::new(
                    path,
                    "obstacles",
                    format!("the rectangles do not draw {} (the image is authoritative; fix or drop the list)", self.image),
                ));
            }
        }
        if self.density != 0.0 && (self.density - grid.density()).abs() > 1e-4 {
            return Err(InputError::new(path, "density", format!("says {} but {} has {:.4}", self.density, self.image, grid.density())));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_field_is_named() {
        let p = std::env::temp_dir().join(format!("reachgrasp-unit-{}-m.toml", std::process::id()));
        std::fs::write(&p, "id = 1\nlevel = \"low\"\nimage = \"m.png\"\nq_init_deg = [0.0, 0.0, 0.0]\n").unwrap();
        let e = MapFile::read(&p).unwrap_err();
        std::fs::remove_file(&p).unwrap();
        assert_eq!(e.field, "q_goal_deg");
        assert!(e.to_string().contains("m.toml"));
    }
}
