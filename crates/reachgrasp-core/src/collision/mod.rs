//! Collision detection behind one seam: a [`ValidityChecker`] says whether one configuration
//! is valid; [`CountingChecker`] wraps it and is the *only* place CD calls are counted (the
//! thesis's CD metric, Appendix I); [`MotionValidator`] checks straight C-space segments by
//! discretising them at a fixed resolution, one counted check per sample.
//!
//! Planners and smoothers see only these types, never bitmaps or point clouds (OMPL's seam).

pub mod cloud;
pub mod grid;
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
}

/// A checker shared between studies' trials (and threads) is still a checker.
impl<V: ValidityChecker + Send + ?Sized> ValidityChecker for std::sync::Arc<V> {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        (**self).is_valid(q)
    }
}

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
    /// no longer than the resolution costs no CD call, as in the thesis's ε-step EXTEND.
    pub fn check_motion(&self, a: &[f64], b: &[f64]) -> bool {
        let d = euclidean(a, b);
        let n = (d / self.resolution_deg).ceil() as usize;
        // On the stack for arms of up to 16 joints: no allocation per motion check.
        let mut stack = [0.0f64; 16];
        let mut heap = Vec::new();
        let q: &mut [f64] = if a.len() <= stack.len() {
            &mut stack[..a.len()]
        } else {
            heap.resize(a.len(), 0.0);
            &mut heap
        };
        for i in 1..n {
            let t = i as f64 / n as f64;
            for (k, qk) in q.iter_mut().enumerate() {
                *qk = a[k] + (b[k] - a[k]) * t;
            }
            if !self.checker.check(q) {
                return false;
            }
        }
        true
    }

    /// Checks a whole path: every vertex, then every segment's interior.
    pub fn check_path(&self, vertices: &[&[f64]]) -> bool {
        vertices.iter().all(|v| self.checker.check(v)) && vertices.windows(2).all(|w| self.check_motion(w[0], w[1]))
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
