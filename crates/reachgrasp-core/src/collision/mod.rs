//! Collision detection behind one seam: a [`ValidityChecker`] says whether one configuration
//! is valid; [`CountingChecker`] wraps it and is the *only* place CD calls are counted (the
//! thesis's CD metric, Appendix I); [`MotionValidator`] checks straight C-space segments by
//! discretising them at a fixed resolution, one counted check per sample.
//!
//! Motions are checked in *lanes* (VAMP's batched motion checks): the validator hands a
//! checker up to [`LANES`] consecutive configurations at once through
//! [`ValidityChecker::first_invalid`], which a checker may decide together (the point-cloud
//! checker computes their forward kinematics side by side, see [`lanes`]). The answer is the
//! index of the first invalid configuration in the sequential order, so the CD count is
//! exactly what checking them one after another would count: the configurations up to and
//! including the first invalid one. A lane decided past it is not counted.
//!
//! Planners and smoothers see only these types, never bitmaps or point clouds (OMPL's seam).

pub mod cloud;
pub mod grid;
pub mod lanes;
pub mod planar;
pub mod solid;

use std::cell::Cell;

pub use crate::base::euclidean;

pub use planar::PlanarArmChecker;

/// Whether a single configuration is collision-free and inside the joint limits.
pub trait ValidityChecker: Sync {
    /// Dimension of the configuration space.
    fn dim(&self) -> usize;
    /// True when `q` (degrees) is valid. Implementations must be pure: same `q`, same answer.
    fn is_valid(&self, q: &[f64]) -> bool;

    /// The index of the first invalid configuration of `qs` (consecutive configurations of
    /// [`Self::dim`] values each, in the order they would be checked), or `None` when all are
    /// valid. A checker may decide several at once (lanes) but must give the answer of
    /// [`Self::is_valid`] taken in order; the default does exactly that.
    fn first_invalid(&self, qs: &[f64]) -> Option<usize> {
        qs.chunks_exact(self.dim().max(1)).position(|q| !self.is_valid(q))
    }
}

/// A checker shared between studies' trials (and threads) is still a checker.
impl<V: ValidityChecker + Send + ?Sized> ValidityChecker for std::sync::Arc<V> {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        (**self).is_valid(q)
    }
    fn first_invalid(&self, qs: &[f64]) -> Option<usize> {
        (**self).first_invalid(qs)
    }
}

/// Most configurations a [`MotionValidator`] hands a checker at once.
pub const LANES: usize = 8;

/// Counts every configuration check made through it: one call of [`Self::check`] is one CD call.
///
/// One per run (it is not `Sync`); the wrapped checker is shared between threads.
pub struct CountingChecker<'a, V: ValidityChecker + ?Sized> {
    inner: &'a V,
    calls: Cell<u64>,
}

impl<'a, V: ValidityChecker + ?Sized> CountingChecker<'a, V> {
    /// Wraps `inner` with a zeroed counter.
    pub fn new(inner: &'a V) -> Self {
        Self { inner, calls: Cell::new(0) }
    }

    /// Checks `q`, counting one CD call.
    #[inline]
    pub fn check(&self, q: &[f64]) -> bool {
        self.calls.set(self.calls.get() + 1);
        self.inner.is_valid(q)
    }

    /// Checks the configurations of `qs` (consecutive, [`Self::dim`] values each) in order as
    /// one batch; returns the index of the first invalid one. Counts what checking them one by
    /// one would: up to and including the first invalid configuration, or all of them.
    #[inline]
    pub fn check_lanes(&self, qs: &[f64]) -> Option<usize> {
        let n = qs.len() / self.inner.dim().max(1);
        // One configuration is no batch: the plain check skips the lanes' set-up.
        let first = if n == 1 { (!self.inner.is_valid(qs)).then_some(0) } else { self.inner.first_invalid(qs) };
        self.calls.set(self.calls.get() + first.map_or(n as u64, |i| i as u64 + 1));
        first
    }

    /// CD calls counted so far.
    pub fn calls(&self) -> u64 {
        self.calls.get()
    }

    /// Dimension of the configuration space.
    pub fn dim(&self) -> usize {
        self.inner.dim()
    }
}

/// Validates straight C-space segments by sampling them at spacing ≤ `resolution_deg`.
pub struct MotionValidator<'c, 'a, V: ValidityChecker + ?Sized> {
    checker: &'c CountingChecker<'a, V>,
    resolution_deg: f64,
}

impl<'c, 'a, V: ValidityChecker + ?Sized> MotionValidator<'c, 'a, V> {
    /// A validator sampling at `resolution_deg` (> 0), counting through `checker`.
    pub fn new(checker: &'c CountingChecker<'a, V>, resolution_deg: f64) -> Self {
        assert!(resolution_deg > 0.0, "resolution must be positive (validated on input)");
        Self { checker, resolution_deg }
    }

    /// The counting checker behind this validator.
    pub fn checker(&self) -> &CountingChecker<'a, V> {
        self.checker
    }

    /// Checks the *interior* of segment a→b: samples at i/n for i in 1..n, n = ⌈|b−a| / res⌉.
    ///
    /// Both endpoints are assumed already valid (they are tree or path vertices), so a segment
    /// no longer than the resolution costs no CD call, as in the thesis's ε-step EXTEND. The
    /// samples go to the checker [`LANES`] at a time, in order.
    pub fn check_motion(&self, a: &[f64], b: &[f64]) -> bool {
        self.check_samples(None, a, b)
    }

    /// The end `b` of an EXTEND step, then the step's interior from `a` (as
    /// `checker().check(b) && check_motion(a, b)`, the same CD calls), in one batch of lanes.
    pub fn check_step(&self, a: &[f64], b: &[f64]) -> bool {
        self.check_samples(Some(b), a, b)
    }

    /// `first` (if any), then the interior samples of a→b, in batches of at most [`LANES`].
    fn check_samples(&self, first: Option<&[f64]>, a: &[f64], b: &[f64]) -> bool {
        let d = euclidean(a, b);
        let n = (d / self.resolution_deg).ceil() as usize;
        let dim = a.len();
        // On the stack for arms of up to 16 joints: no allocation per motion check.
        let mut stack = [0.0f64; LANES * 16];
        let mut heap = Vec::new();
        let buf: &mut [f64] = if dim <= 16 {
            &mut stack[..LANES * dim]
        } else {
            heap.resize(LANES * dim, 0.0);
            &mut heap
        };
        let mut m = 0;
        if let Some(f) = first {
            buf[..dim].copy_from_slice(f);
            m = 1;
        }
        for i in 1..n {
            let t = i as f64 / n as f64;
            for (k, qk) in buf[m * dim..(m + 1) * dim].iter_mut().enumerate() {
                *qk = a[k] + (b[k] - a[k]) * t;
            }
            m += 1;
            if m == LANES {
                if self.checker.check_lanes(buf).is_some() {
                    return false;
                }
                m = 0;
            }
        }
        m == 0 || self.checker.check_lanes(&buf[..m * dim]).is_none()
    }

    /// Checks a whole path: every vertex, then every segment's interior.
    pub fn check_path(&self, vertices: &[&[f64]]) -> bool {
        let dim = vertices.first().map_or(0, |v| v.len());
        let mut buf = Vec::with_capacity(LANES * dim);
        for chunk in vertices.chunks(LANES) {
            buf.clear();
            chunk.iter().for_each(|v| buf.extend_from_slice(v));
            if self.checker.check_lanes(&buf).is_some() {
                return false;
            }
        }
        vertices.windows(2).all(|w| self.check_motion(w[0], w[1]))
    }

    /// The sequential definition of [`Self::check_motion`]: one counted check per sample, in
    /// order (the reference the lanes are tested and benchmarked against).
    pub fn check_motion_one_by_one(&self, a: &[f64], b: &[f64]) -> bool {
        let n = (euclidean(a, b) / self.resolution_deg).ceil() as usize;
        let mut q = vec![0.0; a.len()];
        for i in 1..n {
            let t = i as f64 / n as f64;
            for (k, qk) in q.iter_mut().enumerate() {
                *qk = a[k] + (b[k] - a[k]) * t;
            }
            if !self.checker.check(&q) {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Valid everywhere except inside the slab 4 < q0 < 6.
    struct Slab;
    impl ValidityChecker for Slab {
        fn dim(&self) -> usize {
            2
        }
        fn is_valid(&self, q: &[f64]) -> bool {
            !(q[0] > 4.0 && q[0] < 6.0)
        }
    }

    #[test]
    fn motion_check_counts_interior_samples() {
        let c = CountingChecker::new(&Slab);
        let mv = MotionValidator::new(&c, 1.0);
        // Length 3 → n = 3 → interior samples at 1/3 and 2/3: two calls.
        assert!(mv.check_motion(&[0.0, 0.0], &[3.0, 0.0]));
        assert_eq!(c.calls(), 2);
        // Crosses the slab at q0 = 5.
        assert!(!mv.check_motion(&[0.0, 0.0], &[10.0, 0.0]));
        assert_eq!(c.calls(), 2 + 5, "stops at the first invalid sample, q0 = 5");
        // A segment no longer than the resolution costs nothing.
        assert!(mv.check_motion(&[0.0, 0.0], &[0.5, 0.5]));
        assert_eq!(c.calls(), 7);
    }
}
