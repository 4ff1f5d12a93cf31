//! reachgrasp: an experiment and benchmark harness for RRT reach-to-grasp motion planning.
//!
//! The library follows the data's path through the pipeline, one module per stage, each
//! importing only the stages before it: [`base`] (errors, joint bounds, paths, TOML, seeds,
//! atomic files, the folder [`Layout`]) → [`store`] (typed rows to Parquet/CSV) → [`world`]
//! (maps, planar arms, scenes) → [`robot`] (kinematics) → [`collision`] (validity checking,
//! CD counting) → [`grasp`] (objects, grades, learned grasp models) → [`planner`] (RRT
//! variants and goal samplers behind one `plan`) → [`smoothing`] → [`metrics`] → [`runner`]
//! (the study seam: experiment files, seeded parallel sweeps, rows) → [`analysis`] (GLMs,
//! GLMMs, ANOVA, tests) → [`plots`] (charts) → [`report`] (analysis specs → tables and
//! figures, learning and benchmark reports) → [`hardware`] (the simulated UP6 controller,
//! its MotoROS client, and the hardware study kind) → [`regress`] (the regression check on
//! metric distributions over every kind) → [`calibrate`] (recorded searches for what the
//! thesis left open) → [`reproduce`] (every study, judged, in one report). The binary (`main.rs`, `cli.rs`) is a thin
//! CLI over it.

pub mod analysis;
pub mod base;
pub mod calibrate;
pub mod collision;
pub mod grasp;
pub mod hardware;
pub mod metrics;
pub mod planner;
pub mod plots;
pub mod regress;
pub mod report;
pub mod reproduce;
pub mod robot;
pub mod runner;
pub mod smoothing;
pub mod store;
pub mod world;

pub use base::{Error, InputError, Layout, Result};
