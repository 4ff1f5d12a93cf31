//! Grasp knowledge (thesis §2.6–2.8, §3.2, Appendix III): object models and grippers
//! (`object`), the FCA/SD grasp grade (`quality`), graspability maps, grasp regions and the
//! shape-based WGRs (`learn`, stored as a `model`, kept on disk by the harness, `reachgrasp::store::models`), minimum-volume boxes and their fit-and-split
//! decomposition (`mvbb`), EM/BIC Gaussian mixtures with truncated sampling (`gmm`), and the
//! goal samplers of GR-RRT and IKBiRRT (`sampler`), and GR-RRT-all's draws against the whole
//! map, failures included (`informed`, over the map indexed by region, `map_index`; beyond the
//! thesis).

pub mod gmm;
pub mod informed;
pub mod learn;
pub mod map_index;
pub mod model;
pub mod mvbb;
pub mod object;
pub mod quality;
pub mod sampler;
