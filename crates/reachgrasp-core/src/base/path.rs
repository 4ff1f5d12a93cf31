//! Configuration-space paths: what planners return, smoothers rewrite and metrics measure.

/// A path in configuration space: vertices of `dim` joints in one buffer, degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    dim: usize,
    data: Vec<f64>,
}

impl Path {
    /// A path from a flat buffer of `dim`-joint vertices.
    pub fn from_flat(dim: usize, data: Vec<f64>) -> Self {
        assert!(dim > 0 && data.len().is_multiple_of(dim), "flat buffer must hold whole vertices");
        Self { dim, data }
    }

    /// A path from vertex slices.
    pub fn from_vertices(vertices: &[&[f64]]) -> Self {
        let dim = vertices.first().map_or(1, |v| v.len());
        Self::from_flat(dim, vertices.iter().flat_map(|v| v.iter().copied()).collect())
    }

    /// Joints per vertex.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.data.len() / self.dim
    }

    /// Whether the path has no vertices.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Vertex `i`.
    pub fn vertex(&self, i: usize) -> &[f64] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }

    /// All vertices as slices.
    pub fn vertices(&self) -> Vec<&[f64]> {
        self.data.chunks_exact(self.dim).collect()
    }

    /// The flat buffer.
    pub fn as_flat(&self) -> &[f64] {
        &self.data
    }
}
