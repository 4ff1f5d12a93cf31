//! reachgrasp: an experiment and benchmark harness for RRT reach-to-grasp motion planning.
//!
//! The planning core is its own crate, [`reachgrasp_core`] (base, world, robot, collision,
//! grasp, planner, smoothing, metrics: no polars, no plotters); this crate re-exports its
//! stages under the same paths and adds the harness on top, one module per stage, each
//! importing only the stages before it: [`error`] (the core's errors plus the harness's) →
//! [`store`] (typed rows to Parquet/CSV, the grasp-model
//! cache) → [`runner`] (the study seam: experiment files, seeded parallel sweeps, rows) →
//! [`analysis`] (GLMs, GLMMs, ANOVA, tests) → [`plots`] (charts) → [`report`] (analysis specs →
//! tables and figures, learning and benchmark reports) → [`hardware`] (the simulated UP6
//! controller, its MotoROS client, and the hardware study kind) → [`regress`] (the regression
//! check on metric distributions over every kind) → [`calibrate`] (recorded searches for what
//! the thesis left open) → [`reproduce`] (every study, judged, in one report) → [`kinds`] (the
//! study-kind registry) → [`cli`] (the command line, a thin layer over the rest; the binary
//! `main.rs` calls it, and a crate of one's own can call it with its own planners).

pub use reachgrasp_core::{collision, grasp, metrics, planner, robot, smoothing, world};

/// The core's [`reachgrasp_core::base`], with the harness's [`Error`](crate::error::Error)
/// (the core's wrapped whole, plus tables, CSV, figures and fits) in place of the core's.
pub mod base {
    pub use crate::error::{Error, FitError, Result};
    pub use reachgrasp_core::base::*;
}

pub mod error;

pub use reachgrasp_core::from_str_by_serde;

pub mod analysis;
pub mod calibrate;
pub mod cli;
pub mod hardware;
pub mod kinds;
pub mod ops;
pub mod plots;
pub mod regress;
pub mod report;
pub mod reproduce;
pub mod runner;
pub mod store;

pub use base::{Error, InputError, Layout, Result};
