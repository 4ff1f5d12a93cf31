//! reachgrasp: an experiment and benchmark harness for RRT reach-to-grasp motion planning.
//!
//! The library follows the data's path through the pipeline, one module per stage:
//! [`world`] (maps, arms) → [`collision`] (validity checking, CD counting) → [`planner`]
//! (RRT variants) → [`smoothing`] → [`metrics`] → [`runner`] (seeded parallel sweeps) →
//! [`store`] (Parquet/CSV rows) → [`plots`]. The binary in `main.rs` is a thin CLI over it.

pub mod analysis;
pub mod cli;
pub mod collision;
pub mod error;
pub mod grasp;
pub mod metrics;
pub mod planner;
pub mod plots;
pub mod robot;
pub mod runner;
pub mod smoothing;
pub mod store;
pub mod world;

pub use error::InputError;
