//! The integration tests, one binary so the suite links polars once.

mod common;

mod analyze;
mod anywhere;
mod cli_errors;
mod extending;
mod grasp;
mod hardware;
mod kinematics;
mod layering;
mod maps;
mod moveit;
mod newcomer;
mod planners;
mod reach;
mod reach_stats;
mod regress;
mod resume;
mod scenes;
mod shift_vs_scipy;
mod stats_vs_r;
mod sweep;
mod thesis_tables;
mod triple;
mod urdf;
mod view;
