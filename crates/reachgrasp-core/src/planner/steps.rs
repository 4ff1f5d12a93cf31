//! The steps every tree planner here is made of (thesis Figs 12–13): SAMPLE a configuration
//! uniformly in the joint ranges, EXTEND a tree one step ε towards it, CONNECT a tree by
//! extending until it reaches the target or is trapped. Goal-biased RRT extends one tree;
//! RRT-Connect and the goal-region engine extend one tree and connect the other
//! ([`super::iterate`]); a planner of one's own calls the same functions
//! (docs/EXTENDING.md), so its CD calls count as the thesis's do.

use rand::Rng;

use super::nn::NearestNeighbors;
use super::tree::Tree;
use crate::base::JointBounds;
use crate::collision::{euclidean, MotionValidator, ValidityChecker};

/// Result of one EXTEND (thesis Fig. 12).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extend {
    /// `q` itself was added (or was already a node).
    Reached(u32),
    /// A node ε towards `q` was added.
    Advanced(u32),
    /// The step collided; nothing was added.
    Trapped,
}

/// EXTEND(τ, q): step ε from the nearest node towards `q`.
///
/// As in the thesis, q_new costs one CD call. When the segment resolution is finer than ε,
/// the step's interior is checked at that resolution too, so every tree edge passes the
/// final path check; at the default resolution (= ε) that adds no CD call.
pub fn extend<N: NearestNeighbors, V: ValidityChecker + ?Sized>(
    tree: &mut Tree<N>,
    q: &[f64],
    epsilon: f64,
    motion: &MotionValidator<V>,
    scratch: &mut Vec<f64>,
) -> Extend {
    let near = tree.nearest(q);
    let qn = tree.config(near);
    let d = euclidean(qn, q);
    if d == 0.0 {
        return Extend::Reached(near);
    }
    scratch.clear();
    let reached = d <= epsilon;
    if reached {
        scratch.extend_from_slice(q);
    } else {
        let s = epsilon / d;
        scratch.extend(qn.iter().zip(q).map(|(a, b)| a + (b - a) * s));
    }
    if !motion.check_step(qn, scratch) {
        return Extend::Trapped;
    }
    let idx = tree.add(scratch, near);
    if reached {
        Extend::Reached(idx)
    } else {
        Extend::Advanced(idx)
    }
}

/// A uniform sample inside `bounds`.
pub fn sample_uniform<R: Rng>(bounds: &JointBounds, rng: &mut R, out: &mut Vec<f64>) {
    out.clear();
    out.extend(bounds.lo.iter().zip(&bounds.hi).map(|(l, h)| l + (h - l) * rng.random::<f64>()));
}

/// CONNECT(τ, q): EXTEND repeatedly until Reached or Trapped (thesis Fig. 13). A building
/// block of any bidirectional planner: GR-RRT's and IKBiRRT's engine and RRT-Connect use it
/// through [`super::iterate`].
pub fn connect<N: NearestNeighbors, V: ValidityChecker + ?Sized>(
    tree: &mut Tree<N>,
    q: &[f64],
    eps: f64,
    motion: &MotionValidator<V>,
    scratch: &mut Vec<f64>,
) -> Extend {
    loop {
        match extend(tree, q, eps, motion, scratch) {
            Extend::Advanced(_) => continue,
            other => return other,
        }
    }
}
