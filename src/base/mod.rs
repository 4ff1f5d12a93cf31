//! Shared basics at the bottom of the pipeline: typed errors, joint bounds, configuration
//! paths and distances, TOML parsing that names file and field, per-trial seeds, atomic
//! file writes, and the [`Layout`] of a reachgrasp tree. Nothing here imports another stage.

pub mod bounds;
pub mod error;
pub mod fs;
pub mod geometry;
pub mod layout;
pub mod path;
pub mod seed;
pub mod toml;

pub use bounds::JointBounds;
pub use error::{Error, FitError, InputError, IoContext, Result};
pub use fs::{write_atomically, write_bytes_atomically};
pub use geometry::{euclidean, segment_distance};
pub use layout::Layout;

pub use toml::parse_toml;

/// Implements `FromStr` for a fieldless enum from its names, with an error that lists them:
/// `named_enum!(Format, "format", ["parquet" => Format::Parquet, "csv" => Format::Csv]);`.
#[macro_export]
macro_rules! named_enum {
    ($t:ty, $what:literal, [$($name:literal => $v:expr),+ $(,)?]) => {
        impl std::str::FromStr for $t {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                match s {
                    $($name => Ok($v),)+
                    _ => Err(format!("unknown {} `{}` (known: {})", $what, s, [$($name),+].join(", "))),
                }
            }
        }
    };
}
