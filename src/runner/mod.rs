//! The study seam: one path from an experiment file to result rows for every study kind.
//!
//! A kind implements [`Study`]: it names its `[world]` table and factors, resolves design
//! points into trials (loading its maps or scenes), and runs one trial. Everything else is
//! shared: parsing and validation ([`experiment`]), the factorial expansion with per-trial
//! seeds, the parallel [`sweep`] (rayon, progress, design order at any thread count), the
//! smoothing of each raw path with every smoother and the row core ([`record_trial`]), the
//! writer, the metadata and the summary. One file per job: the seam ([`study`]), the row
//! core ([`row`]), the sweep ([`sweep()`], [`mod@sweep`]), result I/O ([`results`]); the
//! study-kind registry ([`kind`]) dispatches on `world.kind`. The planar smoothing study
//! ([`planar`]) and the reach-to-grasp studies ([`reach`]) are the runner's two kinds.

pub mod checkpoint;
pub mod experiment;
pub mod interrupt;
pub mod kind;
pub mod map_generation;
pub mod output;
pub mod planar;
pub mod progress;
pub mod reach;
pub mod results;
pub mod row;
pub mod scene;
pub mod slurm;
pub mod study;
pub mod summary;
pub mod sweep;
pub mod view;

pub use experiment::{DesignPoint, Experiment, Factor, FactorValues, Trial, WorldKind};
pub use output::{Sweep, TrialOutput};
pub use results::{metadata, read_meta, read_rows, run_experiment, run_study, write_results};
pub use row::{progress_rows, record_trial, Identity};
pub use study::{load, resolve, OutputOptions, RunOptions, RunReport, Study};
pub use sweep::{execution_order, sweep};

pub use checkpoint::merge;
