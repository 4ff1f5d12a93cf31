//! Grasp knowledge (thesis §2.6–2.8, §3.2, Appendix III). So far: Gaussian mixtures fitted by
//! EM with the number of components chosen by BIC, and sampling truncated to a region's box —
//! the model GR-RRT samples grasp poses from.

pub mod gmm;
