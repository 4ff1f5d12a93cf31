//! Figures, drawn with plotters. So far: maps with the arm at its start and goal.

pub mod map_render;
