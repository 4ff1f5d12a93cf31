//! reachgrasp-core: the planning core of reachgrasp, without its table (polars) and plotting
//! (plotters) stack.
//!
//! One module per stage, each importing only the stages before it: [`base`] (errors, joint
//! bounds, paths, TOML, seeds, atomic files, the folder [`Layout`]) → [`world`] (maps, planar
//! arms, scenes) → [`robot`] (kinematics) → [`collision`] (validity checking, CD counting) →
//! [`grasp`] (objects, grades, learned grasp models, pose sources) → [`planner`] (the
//! [`Planner`](planner::Planner) trait, its registry and the RRT variants) → [`smoothing`] →
//! [`metrics`]. The harness crate (`reachgrasp`) runs studies of these planners, writes their
//! rows, fits the thesis's models and reports; a planner of one's own needs only this crate
//! (docs/EXTENDING.md).

#![warn(missing_docs)]

pub mod base;
pub mod collision;
pub mod grasp;
pub mod metrics;
pub mod planner;
pub mod robot;
pub mod smoothing;
pub mod world;

pub use base::{Error, InputError, Layout, Result};
