//! Shared basics at the bottom of the pipeline: typed errors, joint bounds, configuration
//! paths and distances, TOML parsing that names file and field, per-trial seeds, atomic
//! file writes, and the [`Layout`] of a reachgrasp tree. Nothing here imports another stage.

pub mod bounds;
pub mod error;
pub mod fs;
pub mod geometry;
pub mod layout;
pub mod path;
pub mod provenance;
pub mod seed;
pub mod stats;
pub mod toml;

pub use bounds::JointBounds;
pub use error::{Error, InputError, IoContext, Result};
pub use fs::{write_atomically, write_bytes_atomically};
pub use geometry::{euclidean, segment_distance};
pub use layout::Layout;

pub use toml::{parse_toml, read_toml};

/// `n` and the noun, singular for one: `plural(1, "grasp region")` is "1 grasp region",
/// `plural(3, "grasp region")` "3 grasp regions".
pub fn plural(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// Implements `FromStr` for enums through their serde names, so the command line accepts
/// exactly what the files do and the names live in one place (the `#[serde(rename…)]`):
/// `from_str_by_serde!(Format, Family);`. The error lists the known names.
#[macro_export]
macro_rules! from_str_by_serde {
    ($($t:ty),+ $(,)?) => {$(
        impl std::str::FromStr for $t {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                use serde::de::IntoDeserializer;
                <$t as serde::Deserialize>::deserialize(s.into_deserializer()).map_err(|e: serde::de::value::Error| e.to_string())
            }
        }
    )+};
}

#[cfg(test)]
mod tests {
    #[test]
    fn one_noun_is_singular() {
        assert_eq!(super::plural(1, "grasp region"), "1 grasp region");
        assert_eq!(super::plural(0, "smoother"), "0 smoothers");
        assert_eq!(super::plural(96, "GMM component"), "96 GMM components");
    }
}
