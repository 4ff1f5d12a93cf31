//! The commands' back-ends that are not a stage's own work (cargo's `ops`): each
//! `src/cli/<command>.rs` parses its flags and calls the function here that does the job,
//! over the stages below. `bench cd` ([`bench`]) and `bench ompl` ([`ompl`]), `learn`
//! ([`learn`]), `robot fk | ik` ([`robot`]), `scene render` ([`scene`]) and `maps render`
//! ([`maps`]).

pub mod bench;
pub mod learn;
pub mod maps;
pub mod ompl;
pub mod robot;
pub mod scene;
