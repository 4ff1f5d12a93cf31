//! Path smoothing by vertex elimination: the classical divide-and-conquer method of Carpin &
//! Pillonetto (2005; thesis Fig. 14) and the thesis's triple smoothing (Appendix I, Fig. 34).
//!
//! Both run repeated passes until a pass removes no vertex. Triple smoothing keeps one
//! [`MemoryMatrix`] per run (thesis §3.3.2, "implemented … as part of the triple smoothing
//! method"), so no vertex pair's segment is validated twice; classical smoothing re-validates
//! pairs as Carpin & Pillonetto's method does, unless `memory_matrix = true` (an ablation).
//! Segments are checked through a [`MotionValidator`], so every sample is a counted CD call.

pub mod memory;

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::collision::{MotionValidator, ValidityChecker};
use crate::planner::Path;
pub use memory::MemoryMatrix;

/// The smoothing methods, by the names used in experiment files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Smoother {
    /// Classical divide and conquer (thesis Fig. 14).
    Classical,
    /// Triple smoothing (thesis Fig. 34).
    Triple,
}

impl Smoother {
    /// Every smoother.
    pub const ALL: [Smoother; 2] = [Smoother::Classical, Smoother::Triple];

    /// The name used in files and rows.
    pub fn name(self) -> &'static str {
        match self {
            Self::Classical => "classical",
            Self::Triple => "triple",
        }
    }

    /// Looks a smoother up by name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// Smoothing parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SmoothingSettings {
    /// Triple smoothing also tries the two shifted splits when a sub-path has fewer than `k`
    /// vertices (default 16; the thesis does not publish its k).
    pub triple_k: usize,
    /// Safety cap on passes; each pass that changes the path removes at least one vertex, so
    /// a path of n vertices converges in < n passes anyway (default 10,000).
    pub max_passes: usize,
    /// Classical smoothing uses the memory matrix too (default false: the thesis introduces
    /// it as part of triple smoothing; true is an ablation that isolates the split rule).
    pub memory_matrix: bool,
    /// Triple smoothing keeps its memory matrix (default true, thesis §3.3.2; false is an
    /// ablation, and one of the regression self-test's perturbations).
    #[serde(skip_serializing_if = "is_true")]
    pub triple_memory_matrix: bool,
    /// A cap on triple smoothing's passes below `max_passes` (default none; 1 stops it after
    /// its first pass, an ablation and a regression self-test perturbation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub triple_max_passes: Option<usize>,
}

// The defaults of the ablation switches are left out of the recorded settings, so results
// written before the switches existed keep their fingerprint.
fn is_true(b: &bool) -> bool {
    *b
}

impl Default for SmoothingSettings {
    fn default() -> Self {
        Self { triple_k: 16, max_passes: 10_000, memory_matrix: false, triple_memory_matrix: true, triple_max_passes: None }
    }
}

/// Result of smoothing one path.
#[derive(Debug, Clone)]
pub struct SmoothingOutcome {
    /// The smoothed path (a subsequence of the input's vertices, same endpoints).
    pub path: Path,
    /// CD calls spent on segment checks.
    pub cd_calls: u64,
    /// Wall-clock smoothing time, seconds.
    pub smoothing_time_s: f64,
    /// Segment validations actually performed (memory-matrix misses).
    pub pair_checks: u64,
    /// Passes run, including the final one that removed nothing.
    pub passes: usize,
}

/// Smooths `path` with `method`; the validator's checker counts the CD calls.
pub fn smooth<V: ValidityChecker + ?Sized>(method: Smoother, path: &Path, settings: &SmoothingSettings, motion: &MotionValidator<V>) -> SmoothingOutcome {
    let started = Instant::now();
    let calls0 = motion.checker().calls();
    let verts = path.vertices();
    let memoise = match method {
        Smoother::Triple => settings.triple_memory_matrix,
        Smoother::Classical => settings.memory_matrix,
    };
    let max_passes = match method {
        Smoother::Triple => settings.triple_max_passes.map_or(settings.max_passes, |n| n.min(settings.max_passes)),
        Smoother::Classical => settings.max_passes,
    };
    let mut memo = MemoryMatrix::new(if memoise { verts.len() } else { 0 });
    let mut ctx = Ctx { verts: &verts, memo: &mut memo, motion, k: settings.triple_k, memoise, unmemoised: 0 };
    let mut current: Vec<u32> = (0..verts.len() as u32).collect();
    let mut passes = 0;
    while passes < max_passes {
        passes += 1;
        let mut next = Vec::with_capacity(current.len());
        if !current.is_empty() {
            match method {
                Smoother::Classical => ctx.classical(&current, 0, current.len() - 1, &mut next),
                Smoother::Triple => next = ctx.triple(&current, 0, current.len() - 1),
            }
        }
        let removed = next.len() < current.len();
        current = next;
        if !removed {
            break;
        }
    }
    let unmemoised = ctx.unmemoised;
    let out: Vec<&[f64]> = current.iter().map(|&i| verts[i as usize]).collect();
    SmoothingOutcome {
        path: if out.is_empty() { path.clone() } else { Path::from_vertices(&out) },
        cd_calls: motion.checker().calls() - calls0,
        smoothing_time_s: started.elapsed().as_secs_f64(),
        pair_checks: memo.misses() + unmemoised,
        passes,
    }
}

struct Ctx<'a, 'm, 'v, 'c, 'b, V: ValidityChecker + ?Sized> {
    verts: &'a [&'a [f64]],
    memo: &'m mut MemoryMatrix,
    motion: &'v MotionValidator<'c, 'b, V>,
    k: usize,
    /// Whether pair verdicts are kept in `memo`.
    memoise: bool,
    /// Pair validations made without the memory matrix.
    unmemoised: u64,
}

/// Appends `v` unless it repeats the last vertex (adjacent halves share their split vertex).
fn push(out: &mut Vec<u32>, v: u32) {
    if out.last() != Some(&v) {
        out.push(v);
    }
}

impl<V: ValidityChecker + ?Sized> Ctx<'_, '_, '_, '_, '_, V> {
    /// Whether the straight segment between original vertices i and j is free (memoised
    /// when the method keeps a memory matrix).
    fn free(&mut self, i: u32, j: u32) -> bool {
        let (verts, motion) = (self.verts, self.motion);
        let check = || motion.check_motion(verts[i as usize], verts[j as usize]);
        if self.memoise {
            self.memo.get_or_check(i, j, check)
        } else {
            self.unmemoised += 1;
            check()
        }
    }

    /// SMOOTH(V, first, last, S) of thesis Fig. 14.
    fn classical(&mut self, v: &[u32], first: usize, last: usize, s: &mut Vec<u32>) {
        if first == last {
            push(s, v[first]);
        } else if first + 1 == last || self.free(v[first], v[last]) {
            push(s, v[first]);
            push(s, v[last]);
        } else {
            let mid = (first + last) / 2;
            self.classical(v, first, mid, s);
            self.classical(v, mid, last, s);
        }
    }

    /// TRIPLE_SMOOTH(V, first, last, S) of thesis Fig. 34. Shifted splits that would not lie
    /// strictly inside (first, last) are skipped, as they would not shrink the sub-problem.
    fn triple(&mut self, v: &[u32], first: usize, last: usize) -> Vec<u32> {
        if first == last {
            return vec![v[first]];
        }
        if first + 1 == last || self.free(v[first], v[last]) {
            return vec![v[first], v[last]];
        }
        let mid = (first + last) / 2;
        let mut best = self.split(v, first, mid, last);
        if last - first + 1 < self.k {
            for split in [mid - 1, mid + 1] {
                if split > first && split < last {
                    let cand = self.split(v, first, split, last);
                    if cand.len() < best.len() {
                        best = cand;
                    }
                }
            }
        }
        best
    }

    fn split(&mut self, v: &[u32], first: usize, split: usize, last: usize) -> Vec<u32> {
        let mut s = self.triple(v, first, split);
        for x in self.triple(v, split, last) {
            push(&mut s, x);
        }
        s
    }
}

#[cfg(test)]
mod tests;
