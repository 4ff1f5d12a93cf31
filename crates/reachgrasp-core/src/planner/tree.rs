//! A flat, index-based search tree: configurations in one contiguous buffer, parents as
//! `u32` indices, and a nearest-neighbour structure over the nodes (VAMP/kiddo style).

use super::nn::NearestNeighbors;

/// Parent index of a root node.
pub const NO_PARENT: u32 = u32::MAX;

/// A tree as it stood when its planner stopped, for drawing (`reachgrasp view`): every
/// node's configuration (degrees, `dim` values each, in the order they were added) and its
/// parent's index ([`NO_PARENT`] for a root).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TreeSnapshot {
    /// What the tree grew from: `start`, `goal` (the goal configuration or the goal roots)
    /// or `refinement` (the anytime planner's).
    pub role: String,
    /// Values per configuration.
    pub dim: usize,
    /// Configurations, node after node.
    pub configs: Vec<f64>,
    /// Parent of each node.
    pub parents: Vec<u32>,
}

impl TreeSnapshot {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.parents.len()
    }

    /// Whether it holds no node.
    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    /// Configuration of node `i`.
    pub fn config(&self, i: usize) -> &[f64] {
        &self.configs[i * self.dim..(i + 1) * self.dim]
    }
}

/// Where a planner leaves its trees when they are recorded ([`super::plan_recording`]):
/// `None` in a sweep, so recording costs a sweep nothing.
pub type TreeSink<'r> = Option<&'r mut Vec<TreeSnapshot>>;

/// Copies `trees` into `sink` when there is one.
pub fn keep<N: NearestNeighbors>(sink: &mut TreeSink<'_>, trees: &[(&str, &Tree<N>)]) {
    if let Some(out) = sink.as_deref_mut() {
        out.extend(trees.iter().map(|(role, t)| t.snapshot(role)));
    }
}

/// An RRT: nodes with parents, plus a nearest-neighbour index over them.
pub struct Tree<N: NearestNeighbors> {
    dim: usize,
    configs: Vec<f64>,
    parents: Vec<u32>,
    nn: N,
}

impl<N: NearestNeighbors> Tree<N> {
    /// A tree with the single root `root`.
    pub fn new(root: &[f64]) -> Self {
        let mut t = Self::empty(root.len());
        t.add_root(root);
        t
    }

    /// A tree with no node yet (a goal tree whose roots arrive during planning).
    pub fn empty(dim: usize) -> Self {
        Self { dim, configs: Vec::with_capacity(dim * 1024), parents: Vec::with_capacity(1024), nn: N::with_dim(dim) }
    }

    /// Adds `q` as a further root (IKBiRRT's goal tree) and returns its index.
    pub fn add_root(&mut self, q: &[f64]) -> u32 {
        self.add(q, NO_PARENT)
    }

    /// Adds `q` as a child of `parent` ([`NO_PARENT`] for a root) and returns its index.
    pub fn add(&mut self, q: &[f64], parent: u32) -> u32 {
        let idx = self.parents.len() as u32;
        self.configs.extend_from_slice(q);
        self.parents.push(parent);
        self.nn.add(q, idx);
        idx
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.parents.len()
    }

    /// Whether the tree has no nodes (never true after [`Tree::new`]).
    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    /// Configuration of node `i`.
    #[inline]
    pub fn config(&self, i: u32) -> &[f64] {
        let s = i as usize * self.dim;
        &self.configs[s..s + self.dim]
    }

    /// Parent of node `i` ([`NO_PARENT`] for the root).
    pub fn parent(&self, i: u32) -> u32 {
        self.parents[i as usize]
    }

    /// Index of the node nearest `q`. Panics on an empty tree (planners grow only trees that
    /// hold a root).
    #[inline]
    pub fn nearest(&self, q: &[f64]) -> u32 {
        self.nn.nearest(q).expect("a tree grown by a planner holds a root")
    }

    /// Node indices from the root down to `i`.
    pub fn branch_to(&self, i: u32) -> Vec<u32> {
        let mut out = vec![i];
        let mut cur = i;
        while self.parents[cur as usize] != NO_PARENT {
            cur = self.parents[cur as usize];
            out.push(cur);
        }
        out.reverse();
        out
    }

    /// The nodes and parents, without the nearest-neighbour index.
    pub fn snapshot(&self, role: &str) -> TreeSnapshot {
        TreeSnapshot { role: role.to_string(), dim: self.dim, configs: self.configs.clone(), parents: self.parents.clone() }
    }

    /// Structural check used by tests: every parent precedes its child, node 0 is a root, and
    /// at most `max_roots` roots.
    pub fn well_formed_with_roots(&self, max_roots: usize) -> bool {
        let roots = self.parents.iter().filter(|&&p| p == NO_PARENT).count();
        (self.parents.is_empty() || self.parents[0] == NO_PARENT)
            && roots <= max_roots
            && self.parents.iter().enumerate().all(|(i, &p)| p == NO_PARENT || (p as usize) < i)
            && self.configs.len() == self.parents.len() * self.dim
            && self.nn.len() == self.parents.len()
    }

    /// Structural check used by tests: every parent precedes its child, one root.
    pub fn well_formed(&self) -> bool {
        !self.is_empty() && self.well_formed_with_roots(1)
    }
}
