//! Joint limits: the box every planner samples in and every checker enforces.

use serde::{Deserialize, Serialize};

/// Per-joint lower and upper limits, degrees.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointBounds {
    /// Lower limit of each joint, degrees.
    pub lo: Vec<f64>,
    /// Upper limit of each joint, degrees.
    pub hi: Vec<f64>,
}

impl JointBounds {
    /// Number of joints.
    pub fn dim(&self) -> usize {
        self.lo.len()
    }

    /// Whether `q` lies inside the limits (inclusive).
    pub fn contains(&self, q: &[f64]) -> bool {
        q.len() == self.dim() && q.iter().zip(self.lo.iter().zip(&self.hi)).all(|(v, (l, h))| *v >= *l && *v <= *h)
    }
}
