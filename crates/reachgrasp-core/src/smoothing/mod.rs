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

/// When triple smoothing tries its two shifted splits (thesis Fig. 34, step 4.3). The thesis's
/// prose and its pseudo-code differ, and neither is what this crate first did, so all three
/// are kept and a study names the one it uses (`smoothing.triple_reading`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TripleReading {
    /// The sub-path [first, last] has fewer than k vertices (`last - first + 1 < k`): this
    /// crate's first reading, the default so that recorded results keep their meaning. A
    /// shifted split must lie strictly inside the sub-path, so with k <= 4 none ever runs.
    #[default]
    SubPathBelowK,
    /// The prose of Appendix I: "the subset of nodes V contains up to k nodes", the sub-path
    /// [first, last] holding at most k vertices (`last - first + 1 <= k`).
    SubPathUpToK,
    /// The pseudo-code taken literally: `|V| < k`, with V the whole path being smoothed in
    /// this pass (not the sub-path), so the shifted splits run everywhere or nowhere.
    PathBelowK,
}

impl TripleReading {
    /// Whether the shifted splits are tried on the sub-path [first, last] of a pass over a
    /// path of `path_len` vertices.
    pub fn tries_shifted(self, k: usize, first: usize, last: usize, path_len: usize) -> bool {
        match self {
            Self::SubPathBelowK => last - first + 1 < k,
            Self::SubPathUpToK => last - first < k,
            Self::PathBelowK => path_len < k,
        }
    }
}

/// Smoothing parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SmoothingSettings {
    /// Triple smoothing's k: it also tries the two shifted splits on sub-paths this small, as
    /// `triple_reading` reads "small" (default 16; the thesis does not publish its k).
    pub triple_k: usize,
    /// When the shifted splits are tried against `triple_k` (default the sub-path below k;
    /// [`TripleReading`]).
    #[serde(skip_serializing_if = "is_default_reading")]
    pub triple_reading: TripleReading,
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

fn is_default_reading(r: &TripleReading) -> bool {
    *r == TripleReading::default()
}

impl Default for SmoothingSettings {
    fn default() -> Self {
        Self {
            triple_k: 16,
            triple_reading: TripleReading::default(),
            max_passes: 10_000,
            memory_matrix: false,
            triple_memory_matrix: true,
            triple_max_passes: None,
        }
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
    /// Triple smoothing: shifted-split alternatives evaluated (0 for classical smoothing).
    pub shifted_tried: u64,
    /// Triple smoothing: shifted splits that replaced the best split so far (fewer vertices).
    pub shifted_won: u64,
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
    let mut ctx = Ctx {
        verts: &verts,
        memo: &mut memo,
        motion,
        k: settings.triple_k,
        reading: settings.triple_reading,
        memoise,
        unmemoised: 0,
        shifted_tried: 0,
        shifted_won: 0,
    };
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
    let (unmemoised, shifted_tried, shifted_won) = (ctx.unmemoised, ctx.shifted_tried, ctx.shifted_won);
    let out: Vec<&[f64]> = current.iter().map(|&i| verts[i as usize]).collect();
    SmoothingOutcome {
        path: if out.is_empty() { path.clone() } else { Path::from_vertices(&out) },
        cd_calls: motion.checker().calls() - calls0,
        smoothing_time_s: started.elapsed().as_secs_f64(),
        pair_checks: memo.misses() + unmemoised,
        passes,
        shifted_tried,
        shifted_won,
    }
}

struct Ctx<'a, 'm, 'v, 'c, 'b, V: ValidityChecker + ?Sized> {
    verts: &'a [&'a [f64]],
    memo: &'m mut MemoryMatrix,
    motion: &'v MotionValidator<'c, 'b, V>,
    k: usize,
    reading: TripleReading,
    /// Whether pair verdicts are kept in `memo`.
    memoise: bool,
    /// Pair validations made without the memory matrix.
    unmemoised: u64,
    /// Shifted splits evaluated, and those that won.
    shifted_tried: u64,
    shifted_won: u64,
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
        if self.reading.tries_shifted(self.k, first, last, v.len()) {
            for split in [mid - 1, mid + 1] {
                if split > first && split < last {
                    self.shifted_tried += 1;
                    let cand = self.split(v, first, split, last);
                    if cand.len() < best.len() {
                        self.shifted_won += 1;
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
