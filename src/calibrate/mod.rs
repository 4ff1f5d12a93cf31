//! Calibration of what the thesis left open, against *named* targets only, by recorded
//! searches. Each search is a data file under `experiments/calibration/`; running
//! it writes every candidate with its score and the chosen values under
//! `results/calibration/<name>/`, so the choice committed as data can be traced to the run
//! that made it. Held-out figures (findings the search does not score) are never read here.
//!
//! - [`home`]: the home compositions and the arm's initial configuration, searched so the
//!   home study's line-of-sight rate and path-length measures meet the thesis's (§4.6); its
//!   [`home::hardest`] candidates are the high end of the sensitivity choice "composition
//!   difficulty".
//! - [`grasp`]: one grasp parameter of the home objects (the pads' friction), swept so
//!   IKBiRRT's uniform WGR draws succeed as the thesis's IKBiRRT does (Table 1).
//! - [`smoothing`]: k of triple smoothing, from its smoothing CD calls and kept vertices
//!   against classical smoothing.
//! - [`sensitivity`]: every finding's verdict with each unpublished choice at the ends of its
//!   range.

pub mod grasp;
pub mod home;
pub mod sensitivity;
pub mod smoothing;
