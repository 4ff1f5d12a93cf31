//! Figures, drawn with plotters: map renders, and the study figures (categorical charts with
//! confidence intervals, C-space paths).

pub mod charts;
pub mod grasp_figures;
pub mod hardware_figures;
pub mod map_render;
pub mod scene_render;
