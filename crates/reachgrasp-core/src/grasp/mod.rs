//! Grasp knowledge (thesis §2.6–2.8, §3.2, Appendix III): object models and grippers
//! (`object`), the FCA/SD grasp grade (`quality`), graspability maps, grasp regions and the
//! shape-based WGRs (`learn`, stored as a `model`, kept on disk by the harness, `reachgrasp::store::models`), minimum-volume boxes and their fit-and-split
//! decomposition (`mvbb`), EM/BIC Gaussian mixtures with truncated sampling (`gmm`), and the
//! goal samplers of GR-RRT and IKBiRRT (`sampler`).

pub mod gmm;
pub mod learn;
pub mod model;
pub mod mvbb;
pub mod object;
pub mod quality;
pub mod sampler;
