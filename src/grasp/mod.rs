//! Grasp knowledge (thesis §2.6–2.8, §3.2, Appendix III). So far: Gaussian mixtures fitted by
//! EM with the number of components chosen by BIC and sampled within a region's box (the
//! model GR-RRT samples grasp poses from), and minimum-volume bounding boxes with the
//! hierarchical fit-and-split decomposition that turns successful grasps into regions.

pub mod gmm;
pub mod learn;
pub mod mvbb;
pub mod object;
pub mod quality;
pub mod sampler;
