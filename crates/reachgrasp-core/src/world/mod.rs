//! The world a planner works in: occupancy bitmaps, planar arms and the map files that
//! pair a bitmap with a start and goal (thesis Appendix I, "Simulation Environment"), 3D
//! scene files, and MoveIt planning scenes and motion plan requests ([`moveit`]), with the solid
//! primitives URDF and MoveIt share ([`solid`]).
//!
//! Nothing here counts collision checks or knows about planners; see [`crate::collision`].

pub mod bitmap;
pub mod map_file;
pub mod moveit;
pub mod planar_arm;
pub mod scene;
pub mod solid;

pub use bitmap::OccupancyMap;
pub use map_file::{DensityLevel, MapFile};
pub use planar_arm::PlanarArm;
