//! Forward kinematics of several configurations side by side, in struct-of-arrays form
//! (VAMP's "raked" motion checks): every quantity of a serial chain's frames is an array of
//! [`WIDTH`] lanes, one configuration each, so the quaternion products and vector rotations of
//! all lanes run as the same arithmetic over arrays, which the compiler turns into SIMD
//! instructions (two lanes per SSE2 register on plain x86-64, four per AVX2 register where
//! [`segments`] dispatches to it at run time).
//!
//! The arithmetic is nalgebra's, operation for operation and in the same order
//! (`UnitQuaternion` products, `transform_vector`, `Isometry3 *=`), so every lane's link
//! segments are bit for bit those of [`SerialChain::frames_with`] and
//! [`SerialChain::link_segments_into`] for its configuration (test
//! `lanes_give_frames_with_bit_for_bit`): a checker built on them gives the sequential
//! verdicts. Rust never contracts `a * b + c` into a fused multiply-add, so the AVX2 path
//! rounds as the SSE2 one does.

use nalgebra::{Isometry3, Vector3};

use crate::robot::{DhConvention, SerialChain};

/// Configurations computed side by side.
pub const WIDTH: usize = 4;

/// Most joints the lanes handle (longer chains are checked one configuration at a time).
pub const MAX_JOINTS: usize = 8;

/// Most tool-body segments whose ends stay on the stack.
const MAX_TOOL: usize = 8;

/// One value per lane.
type L = [f64; WIDTH];

/// A link segment (start, end, radius), as the checkers take them.
pub type Segment = (Vector3<f64>, Vector3<f64>, f64);

#[derive(Clone, Copy)]
struct V {
    x: L,
    y: L,
    z: L,
}

/// A unit quaternion per lane, nalgebra's coordinates (i, j, k, w).
#[derive(Clone, Copy)]
struct Q {
    x: L,
    y: L,
    z: L,
    w: L,
}

#[inline(always)]
fn lanes(f: impl Fn(usize) -> f64) -> L {
    std::array::from_fn(f)
}

#[inline(always)]
fn splat_v(v: &Vector3<f64>) -> V {
    V { x: [v.x; WIDTH], y: [v.y; WIDTH], z: [v.z; WIDTH] }
}

#[inline(always)]
fn splat_q(q: &nalgebra::UnitQuaternion<f64>) -> Q {
    let c = &q.as_ref().coords;
    Q { x: [c[0]; WIDTH], y: [c[1]; WIDTH], z: [c[2]; WIDTH], w: [c[3]; WIDTH] }
}

/// `Vector3::cross`: (a.y·b.z − a.z·b.y, a.z·b.x − a.x·b.z, a.x·b.y − a.y·b.x).
#[inline(always)]
fn cross(a: &V, b: &V) -> V {
    V { x: lanes(|l| a.y[l] * b.z[l] - a.z[l] * b.y[l]), y: lanes(|l| a.z[l] * b.x[l] - a.x[l] * b.z[l]), z: lanes(|l| a.x[l] * b.y[l] - a.y[l] * b.x[l]) }
}

#[inline(always)]
fn add(a: &V, b: &V) -> V {
    V { x: lanes(|l| a.x[l] + b.x[l]), y: lanes(|l| a.y[l] + b.y[l]), z: lanes(|l| a.z[l] + b.z[l]) }
}

/// `UnitQuaternion * Vector3`: t = 2 (v × p); t·w + v × t + p.
#[inline(always)]
fn rotate(q: &Q, p: &V) -> V {
    let v = V { x: q.x, y: q.y, z: q.z };
    let c = cross(&v, p);
    let t = V { x: lanes(|l| c.x[l] * 2.0), y: lanes(|l| c.y[l] * 2.0), z: lanes(|l| c.z[l] * 2.0) };
    let u = cross(&v, &t);
    V { x: lanes(|l| t.x[l] * q.w[l] + u.x[l] + p.x[l]), y: lanes(|l| t.y[l] * q.w[l] + u.y[l] + p.y[l]), z: lanes(|l| t.z[l] * q.w[l] + u.z[l] + p.z[l]) }
}

/// `Quaternion * Quaternion`, nalgebra's formula term by term.
#[inline(always)]
fn qmul(a: &Q, b: &Q) -> Q {
    Q {
        w: lanes(|l| a.w[l] * b.w[l] - a.x[l] * b.x[l] - a.y[l] * b.y[l] - a.z[l] * b.z[l]),
        x: lanes(|l| a.w[l] * b.x[l] + a.x[l] * b.w[l] + a.y[l] * b.z[l] - a.z[l] * b.y[l]),
        y: lanes(|l| a.w[l] * b.y[l] - a.x[l] * b.z[l] + a.y[l] * b.w[l] + a.z[l] * b.x[l]),
        z: lanes(|l| a.w[l] * b.z[l] + a.x[l] * b.y[l] - a.y[l] * b.x[l] + a.z[l] * b.w[l]),
    }
}

/// An isometry per lane: translation and rotation.
#[derive(Clone, Copy)]
struct Iso {
    t: V,
    r: Q,
}

/// `a * b` for isometries: (a.t + a.r·b.t, a.r·b.r).
#[inline(always)]
fn imul(a: &Iso, b: &Iso) -> Iso {
    Iso { t: add(&a.t, &rotate(&a.r, &b.t)), r: qmul(&a.r, &b.r) }
}

/// `a * p` for a point: a.r·p + a.t.
#[inline(always)]
fn ipoint(a: &Iso, p: &V) -> V {
    add(&rotate(&a.r, p), &a.t)
}

/// Per lane, the link segments of the configuration in `q_rad` (joint j of lane l at
/// `q_rad[j][l]`, radians) whose length exceeds 1e-9 (as the checker keeps them), into
/// `out[l]` for the first `m` lanes. `constants` are the chain's [`SerialChain::dh_constants`].
pub fn segments(chain: &SerialChain, constants: &[Isometry3<f64>], q_rad: &[L], m: usize, out: &mut [Vec<Segment>; WIDTH]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above); the function uses no other feature.
            unsafe { segments_avx2(chain, constants, q_rad, m, out) };
            return;
        }
    }
    segments_lanes(chain, constants, q_rad, m, out)
}

/// [`segments_lanes`] compiled for AVX2 (four f64 lanes per register, no FMA).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn segments_avx2(chain: &SerialChain, constants: &[Isometry3<f64>], q_rad: &[L], m: usize, out: &mut [Vec<Segment>; WIDTH]) {
    segments_lanes(chain, constants, q_rad, m, out)
}

#[inline(always)]
fn segments_lanes(chain: &SerialChain, constants: &[Isometry3<f64>], q_rad: &[L], m: usize, out: &mut [Vec<Segment>; WIDTH]) {
    let rows = &chain.file.dh;
    debug_assert!(rows.len() <= MAX_JOINTS && q_rad.len() >= rows.len());
    let modified = chain.file.convention == DhConvention::Modified;
    // frames[0] is the base; frames[i + 1] the frame after row i.
    let base = Iso { t: splat_v(&chain.base.translation.vector), r: splat_q(&chain.base.rotation) };
    let mut frames = [base; MAX_JOINTS + 1];
    for (i, (r, c)) in rows.iter().zip(constants).enumerate() {
        // dh_joint: Tz(d)·Rz(θ), θ = q + offset, the quaternion (0·s, 0·s, 1·s, c) of θ/2.
        let (mut s, mut co) = ([0.0; WIDTH], [0.0; WIDTH]);
        // The only libm calls: for the lanes in use.
        for l in 0..m {
            (s[l], co[l]) = ((q_rad[i][l] + r.offset) / 2.0).sin_cos();
        }
        let joint = Iso {
            t: V { x: [0.0; WIDTH], y: [0.0; WIDTH], z: [r.d; WIDTH] },
            r: Q { x: lanes(|l| 0.0 * s[l]), y: lanes(|l| 0.0 * s[l]), z: lanes(|l| 1.0 * s[l]), w: co },
        };
        let c = Iso { t: splat_v(&c.translation.vector), r: splat_q(&c.rotation) };
        let step = if modified { imul(&c, &joint) } else { imul(&joint, &c) };
        // `t *= step`: the translation first (with the old rotation), then the rotation.
        frames[i + 1] = imul(&frames[i], &step);
    }
    let n = rows.len();
    // The tool body's ends in every lane, on the stack for up to MAX_TOOL segments (a heap
    // buffer per batch otherwise).
    let zero = V { x: [0.0; WIDTH], y: [0.0; WIDTH], z: [0.0; WIDTH] };
    let mut stack = [zero; 2 * MAX_TOOL];
    let mut heap = Vec::new();
    let ends: &mut [V] = if chain.tool_body.len() <= MAX_TOOL {
        &mut stack[..2 * chain.tool_body.len()]
    } else {
        heap.resize(2 * chain.tool_body.len(), zero);
        &mut heap
    };
    for (k, (a, b, _)) in chain.tool_body.iter().enumerate() {
        ends[2 * k] = ipoint(&frames[n], &splat_v(a));
        ends[2 * k + 1] = ipoint(&frames[n], &splat_v(b));
    }
    for (l, segs) in out.iter_mut().enumerate().take(m) {
        segs.clear();
        let at = |v: &V| Vector3::new(v.x[l], v.y[l], v.z[l]);
        let mut push = |a: Vector3<f64>, b: Vector3<f64>, r: f64| {
            if (b - a).norm() > 1e-9 {
                segs.push((a, b, r));
            }
        };
        for (i, r) in rows.iter().enumerate() {
            let first =
                if modified { V { x: [r.a; WIDTH], y: [0.0; WIDTH], z: [0.0; WIDTH] } } else { V { x: [0.0; WIDTH], y: [0.0; WIDTH], z: [r.d; WIDTH] } };
            let (a, b, c) = (at(&frames[i].t), at(&ipoint(&frames[i], &first)), at(&frames[i + 1].t));
            let radius = chain.file.link_radius[i];
            push(a, b, radius);
            push(b, c, radius);
        }
        for (k, (_, _, r)) in chain.tool_body.iter().enumerate() {
            push(at(&ends[2 * k]), at(&ends[2 * k + 1]), *r);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base::Layout;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn chains() -> Vec<SerialChain> {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let layout = Layout::new(&root);
        ["up6", "panda", "orchard-arm"].iter().map(|n| SerialChain::by_name(&layout, n).expect("robot file loads")).collect()
    }

    #[test]
    fn lanes_give_frames_with_bit_for_bit() {
        let mut rng = Pcg64::seed_from_u64(11);
        for mut chain in chains() {
            chain.base = crate::robot::pose([120.0, -40.0, 15.0], [0.1, -0.2, 0.7]);
            chain.tool_body = vec![(Vector3::new(0.0, 0.0, 10.0), Vector3::new(0.0, 30.0, 90.0), 12.0)];
            let constants = chain.dh_constants();
            let dof = chain.dof();
            let lims = chain.limits();
            for _ in 0..500 {
                let m = rng.random_range(1..=WIDTH);
                let q: Vec<L> = (0..dof).map(|j| std::array::from_fn(|_| rng.random_range(lims[j].0..lims[j].1))).collect();
                let mut out: [Vec<Segment>; WIDTH] = Default::default();
                segments(&chain, &constants, &q, m, &mut out);
                for (l, got) in out.iter().enumerate().take(m) {
                    let ql: Vec<f64> = (0..dof).map(|j| q[j][l]).collect();
                    let mut frames = Vec::new();
                    chain.frames_with(&constants, &ql, &mut frames);
                    let mut want = Vec::new();
                    chain.link_segments_into(&frames, &mut want);
                    want.retain(|(a, b, _)| (b - a).norm() > 1e-9);
                    assert_eq!(got.len(), want.len(), "{}: segments kept", chain.file.name);
                    for (g, w) in got.iter().zip(&want) {
                        // Bits, not a tolerance (±0 compare equal, as every later comparison does).
                        assert!(g.0 == w.0 && g.1 == w.1 && g.2 == w.2, "{}: lane {l} {g:?} vs {w:?}", chain.file.name);
                    }
                }
            }
        }
    }
}
