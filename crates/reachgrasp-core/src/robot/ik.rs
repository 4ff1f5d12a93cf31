//! Closed-form inverse kinematics for 6-joint arms with a spherical wrist and a planar
//! (ortho-parallel) arm: every solution within joint limits for a TCP pose, polished by a few
//! Gauss–Newton steps so FK(IK(T)) = T to ~1e-12.
//!
//! Requirements on the DH rows (checked by [`IkSolver::new`]): α1 = ±π/2; α2 ∈ {0, π} with
//! d2 = 0; the wrist centre in frame 2 lies in the arm plane (d3 + d4·cos α3 = 0); a4 = a5 =
//! d5 = 0, a6 = 0 and α4 = −α5 = ±π/2. Both the thesis's orchard arm (Table 16) and the UP6
//! meet them. Solutions: 2 shoulder (θ1, θ1 + π) × 2 elbow × 2 wrist (θ5, −θ5) = up to 8; at
//! the wrist singularity (sin θ5 ≈ 0) θ4 = 0 and θ6 takes the remaining rotation.
//!
//! A redundant 7-joint arm of the Franka Panda's design (modified DH, beyond the thesis, its
//! ch. 6) is solved geometrically with its last joint q7 as the free parameter
//! ([`IkSolver::solve_free`]; the method of He & Liu 2021, derived again in
//! [`IkSolver::solve_panda`]): for a given q7 the wrist point and frame 6 are known, the
//! shoulder–elbow–wrist triangle has fixed sides, and its plane holds joint 5's axis, which
//! fixes q6 (2 ways), then q5 (2), q4 (1) and the spherical shoulder q1–q3 (2): up to 8
//! candidates, each checked and polished like the 6-joint ones.

use nalgebra::{Isometry3, Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

use super::SerialChain;

/// Why a chain has no closed-form IK.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("closed-form IK needs {0}")]
pub struct IkUnsupported(pub &'static str);

/// A closed-form solver for one chain (it keeps its own copy, so a study can hold one solver
/// per arm and tool without borrowing).
#[derive(Debug, Clone)]
pub struct IkSolver {
    chain: SerialChain,
    kind: Kind,
}

/// Which closed form a chain has.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    /// Six joints, a spherical wrist and a planar arm.
    Spherical,
    /// Seven joints in the Panda's design (modified DH), q7 free.
    Panda,
}

/// The free joint of a redundant arm: its index and range (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Redundancy {
    /// Index of the free joint (6: q7 of a 7-joint arm).
    pub joint: usize,
    /// Its lower limit.
    pub lo: f64,
    /// Its upper limit.
    pub hi: f64,
}

/// Values of the free joint [`IkSolver::solve`] tries on a redundant arm, evenly over its range.
pub const FREE_JOINT_GRID: usize = 16;

fn wrap(a: f64) -> f64 {
    let mut x = (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if x <= -std::f64::consts::PI {
        x += std::f64::consts::TAU;
    }
    x
}

fn rx(a: f64) -> Matrix3<f64> {
    *UnitQuaternion::from_axis_angle(&Vector3::x_axis(), a).to_rotation_matrix().matrix()
}

fn rz(a: f64) -> Matrix3<f64> {
    *UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a).to_rotation_matrix().matrix()
}

/// Pose error (position, rotation vector) of `a` relative to `b`.
fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> SVector<f64, 6> {
    let dp = a.translation.vector - b.translation.vector;
    let dr = (a.rotation * b.rotation.inverse()).scaled_axis();
    SVector::<f64, 6>::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

impl IkSolver {
    /// Checks that `chain` has the structure a closed form needs: the 6-joint one, or the
    /// Panda's ([`Self::check_panda`]) for a modified-DH chain.
    pub fn new(chain: &SerialChain) -> Result<Self, IkUnsupported> {
        if chain.file.convention == super::DhConvention::Modified {
            Self::check_panda(chain)?;
            return Ok(Self { chain: chain.clone(), kind: Kind::Panda });
        }
        let r = &chain.file.dh;
        let eps = 1e-9;
        if r.len() != 6 {
            return Err(IkUnsupported("exactly 6 joints"));
        }
        if (r[0].alpha.abs() - std::f64::consts::FRAC_PI_2).abs() > eps {
            return Err(IkUnsupported("α1 = ±π/2"));
        }
        if r[1].alpha.sin().abs() > eps || r[1].d.abs() > eps {
            return Err(IkUnsupported("α2 ∈ {0, π} and d2 = 0"));
        }
        if (r[2].d + r[3].d * r[2].alpha.cos()).abs() > eps {
            return Err(IkUnsupported("a planar arm (d3 + d4·cos α3 = 0)"));
        }
        if r[3].a.abs() > eps || r[4].a.abs() > eps || r[4].d.abs() > eps || r[5].a.abs() > eps {
            return Err(IkUnsupported("a spherical wrist (a4 = a5 = d5 = a6 = 0)"));
        }
        if r[3].alpha.cos().abs() > eps || r[4].alpha.cos().abs() > eps || (r[3].alpha + r[4].alpha).abs() > eps {
            return Err(IkUnsupported("α4 = −α5 = ±π/2"));
        }
        Ok(Self { chain: chain.clone(), kind: Kind::Spherical })
    }

    /// The Panda's design in modified DH (rows i = 1…7 hold a_{i−1}, α_{i−1}, d_i): α = 0,
    /// −π/2, π/2, π/2, −π/2, π/2, π/2; a_0 = a_1 = a_2 = a_5 = 0 (rows 1, 2, 3, 6); d_2 = d_4
    /// = d_6 = 0. The shoulder axes 1–3 then meet in one point, joints 5 and 6 in another (the
    /// wrist point), and the offsets a_3, a_4 and a_6 and the link lengths d_1, d_3, d_5, d_7
    /// are free.
    fn check_panda(chain: &SerialChain) -> Result<(), IkUnsupported> {
        use std::f64::consts::FRAC_PI_2 as H;
        let r = &chain.file.dh;
        if r.len() != 7 {
            return Err(IkUnsupported("exactly 7 joints for a modified-DH chain (the Panda's design)"));
        }
        let eps = 1e-9;
        let alphas = [0.0, -H, H, H, -H, H, H];
        if r.iter().zip(alphas).any(|(row, a)| (row.alpha - a).abs() > eps) {
            return Err(IkUnsupported("the Panda's twists α = 0, −π/2, π/2, π/2, −π/2, π/2, π/2"));
        }
        if [0, 1, 2, 5].iter().any(|&i| r[i].a.abs() > eps) || [1, 3, 5].iter().any(|&i| r[i].d.abs() > eps) {
            return Err(IkUnsupported("the Panda's zero offsets (a in rows 1, 2, 3, 6; d in rows 2, 4, 6)"));
        }
        if r[2].d.hypot(r[3].a) < eps || r[4].d.hypot(r[4].a) < eps {
            return Err(IkUnsupported("non-zero upper arm and forearm"));
        }
        Ok(())
    }

    /// The free joint, for a redundant arm.
    pub fn redundancy(&self) -> Option<Redundancy> {
        (self.kind == Kind::Panda).then(|| {
            let l = self.chain.file.limits_deg[6];
            Redundancy { joint: 6, lo: l[0].to_radians(), hi: l[1].to_radians() }
        })
    }

    /// Every distinct solution (radians) within joint limits for the TCP pose `tcp` with the
    /// free joint at `free` (radians); on an arm without redundancy, [`Self::solve`].
    pub fn solve_free(&self, tcp: &Isometry3<f64>, free: f64) -> Vec<Vec<f64>> {
        match self.kind {
            Kind::Spherical => self.solve(tcp),
            Kind::Panda => self.solve_panda(tcp, free),
        }
    }

    /// The chain solved for (base, DH rows and tool).
    pub fn chain(&self) -> &SerialChain {
        &self.chain
    }

    /// Every distinct solution (radians) within joint limits for the TCP pose `tcp` (world).
    /// On a redundant arm: those with the free joint at each of [`FREE_JOINT_GRID`] values
    /// spread evenly over its range (cell centres).
    pub fn solve(&self, tcp: &Isometry3<f64>) -> Vec<Vec<f64>> {
        if let Some(f) = self.redundancy() {
            let n = FREE_JOINT_GRID as f64;
            return (0..FREE_JOINT_GRID).flat_map(|k| self.solve_panda(tcp, f.lo + (f.hi - f.lo) * (k as f64 + 0.5) / n)).collect();
        }
        let c = &self.chain;
        let r = &c.file.dh;
        // Flange pose in the base frame.
        let flange = c.base.inverse() * tcp * c.tool.inverse();
        let r06 = *flange.rotation.to_rotation_matrix().matrix();
        let z5 = r06 * Vector3::new(0.0, r[5].alpha.sin(), r[5].alpha.cos());
        let w = flange.translation.vector - z5 * r[5].d;
        // Arm-plane geometry: W1 = Rz(θ2)·((a2, 0) + Rz(s·θ3)·c'), c' = Rx(α2)·c.
        let s = r[1].alpha.cos().signum();
        let cvec = Vector3::new(r[2].a, -r[3].d * r[2].alpha.sin(), 0.0);
        let cp = rx(r[1].alpha) * cvec;
        let (l, psi) = (cp.xy().norm(), cp.y.atan2(cp.x));
        let a2 = r[1].a;
        let mut out: Vec<Vec<f64>> = Vec::new();
        let base_th1 = if w.x.abs() < 1e-12 && w.y.abs() < 1e-12 { 0.0 } else { w.y.atan2(w.x) };
        for th1 in [base_th1, base_th1 + std::f64::consts::PI] {
            let t01 = super::dh_transform(&r[0], th1);
            let w1 = t01.inverse_transform_point(&w.into()).coords;
            let d2 = w1.x * w1.x + w1.y * w1.y;
            let dd = (d2 - a2 * a2 - l * l) / (2.0 * a2 * l);
            if !dd.is_finite() || dd.abs() > 1.0 + 1e-10 {
                continue;
            }
            let acos = dd.clamp(-1.0, 1.0).acos();
            for e in [acos, -acos] {
                let phi = e - psi; // φ = s·θ3
                let th3 = s * phi;
                let k = phi + psi;
                let th2 = w1.y.atan2(w1.x) - (l * k.sin()).atan2(a2 + l * k.cos());
                // Orientation of frame 3, then the wrist angles.
                let r03 = *(super::dh_transform(&r[0], th1) * super::dh_transform(&r[1], th2) * super::dh_transform(&r[2], th3))
                    .rotation
                    .to_rotation_matrix()
                    .matrix();
                let m = r03.transpose() * r06 * rx(r[5].alpha).transpose();
                let (sa4, sa5) = (r[3].alpha.sin(), r[4].alpha.sin());
                let c5 = (-m[(2, 2)] / (sa4 * sa5)).clamp(-1.0, 1.0);
                let s5 = (1.0 - c5 * c5).max(0.0).sqrt();
                for sign in [1.0, -1.0] {
                    let s5 = sign * s5;
                    let th5 = s5.atan2(c5);
                    let (th4, th6) = if s5.abs() < 1e-9 {
                        let n = (rz(0.0) * rx(r[3].alpha) * rz(th5) * rx(r[4].alpha)).transpose() * m;
                        (0.0, n[(1, 0)].atan2(n[(0, 0)]))
                    } else {
                        let k4 = (sa5 * s5).signum();
                        let k6 = (sa4 * s5).signum();
                        ((m[(1, 2)] * k4).atan2(m[(0, 2)] * k4), (-m[(2, 1)] * k6).atan2(m[(2, 0)] * k6))
                    };
                    let theta = [th1, th2, th3, th4, th5, th6];
                    let q: Vec<f64> = theta.iter().zip(r.iter()).map(|(t, row)| wrap(t - row.offset)).collect();
                    if let Some(q) = self.polish(q, tcp) {
                        for cand in self.wraps_within_limits(&q) {
                            if !out.iter().any(|o| o.iter().zip(&cand).all(|(a, b)| (a - b).abs() < 1e-6)) {
                                out.push(cand);
                            }
                        }
                    }
                }
            }
        }
        out
    }

    /// The Panda's solutions (see the module's documentation) for `tcp` with q7 = `q7`.
    ///
    /// With θ_i = q_i + offset_i, frame 7 is the flange, frame 6 = frame 7 · A_7(θ7)⁻¹, and the
    /// wrist point W is frame 6's origin (= frame 5's). The shoulder point S = (0, 0, d_1)
    /// (frames 1 and 2). The elbow O_4 keeps |O_4 − S| = √(d_3² + a_3²) and |W − O_4| =
    /// √(d_5² + a_4²), so the triangle S–O_4–W has known sides; its normal is joint 4's axis
    /// z_4, and z_5 = y_4 lies in it at a known angle to W → O_4 (cos = −d_5/|W − O_4|). In
    /// frame 6, z_5 = (sin θ6, cos θ6, 0), so p·z_5 = |p| cos(angle) with p = S − W in frame 6
    /// gives θ6 (two ways, for each of the two in-plane angles); z_4 ⊥ p then gives θ5 (and
    /// θ5 + π); frame 4 and O_4 follow, θ4 from O_4 − S in frame 4, and frame 3's rotation
    /// Rz(θ1)·Ry(θ2)·Rz(θ3) gives the shoulder (θ2 and −θ2).
    fn solve_panda(&self, tcp: &Isometry3<f64>, q7: f64) -> Vec<Vec<f64>> {
        let c = &self.chain;
        let r = &c.file.dh;
        let (d1, d3, a3, a4, d5) = (r[0].d, r[2].d, r[3].a, r[4].a, r[4].d);
        let flange = c.base.inverse() * tcp * c.tool.inverse();
        let th7 = q7 + r[6].offset;
        let t6 = flange * (super::dh_constant(&r[6]) * super::dh_joint(&r[6], th7)).inverse();
        let r6 = *t6.rotation.to_rotation_matrix().matrix();
        let w = t6.translation.vector;
        let shoulder = Vector3::new(0.0, 0.0, d1);
        let p = r6.transpose() * (shoulder - w);
        let len = p.norm();
        let (l24, l46) = (d3.hypot(a3), d5.hypot(a4));
        let cos_w = (l46 * l46 + len * len - l24 * l24) / (2.0 * l46 * len);
        if !cos_w.is_finite() || cos_w.abs() > 1.0 + 1e-12 {
            return Vec::new();
        }
        let at_w = cos_w.clamp(-1.0, 1.0).acos();
        let alpha0 = (-d5 / l46).clamp(-1.0, 1.0).acos();
        let (rho, phi) = (p.x.hypot(p.y), p.y.atan2(p.x));
        let mut out: Vec<Vec<f64>> = Vec::new();
        for in_plane in [alpha0 + at_w, alpha0 - at_w] {
            let sin_sum = len * in_plane.cos() / rho;
            if !sin_sum.is_finite() || sin_sum.abs() > 1.0 + 1e-12 {
                continue;
            }
            let asin = sin_sum.clamp(-1.0, 1.0).asin();
            for th6 in [asin - phi, std::f64::consts::PI - asin - phi] {
                let (s6, c6) = th6.sin_cos();
                let den = c6 * p.x - s6 * p.y;
                if den.abs() < 1e-12 && p.z.abs() < 1e-12 {
                    continue;
                }
                let base5 = p.z.atan2(den);
                for th5 in [base5, base5 + std::f64::consts::PI] {
                    // R5 = R6·Rz(−θ6)·Rx(−π/2); R4 = R5·Rz(−θ5)·Rx(π/2).
                    let half = std::f64::consts::FRAC_PI_2;
                    let r4 = r6 * rz(-th6) * rx(-half) * rz(-th5) * rx(half);
                    let o4 = w - r4 * Vector3::new(a4, d5, 0.0);
                    let e = r4.transpose() * (o4 - shoulder);
                    let n = a3 * a3 + d3 * d3;
                    let th4 = ((d3 * e.x - a3 * e.y) / n).atan2((a3 * e.x + d3 * e.y) / n);
                    let r3 = r4 * rz(-th4) * rx(-half);
                    let c2 = r3[(2, 2)].clamp(-1.0, 1.0);
                    for th2 in [c2.acos(), -c2.acos()] {
                        let s2 = th2.sin();
                        let (th1, th3) = if s2.abs() < 1e-9 {
                            (r3[(1, 0)].atan2(r3[(0, 0)]), 0.0)
                        } else {
                            ((r3[(1, 2)] / s2).atan2(r3[(0, 2)] / s2), (r3[(2, 1)] / s2).atan2(-r3[(2, 0)] / s2))
                        };
                        let theta = [th1, th2, th3, th4, th5, th6];
                        let mut q: Vec<f64> = theta.iter().zip(r.iter()).map(|(t, row)| wrap(t - row.offset)).collect();
                        q.push(q7);
                        let Some(q) = self.polish(q, tcp) else { continue };
                        for cand in self.wraps_within_limits(&q) {
                            // q7 is the caller's: only its own value counts, not a 2π copy.
                            if (cand[6] - q7).abs() < 1e-9 && !out.iter().any(|o| o.iter().zip(&cand).all(|(a, b)| (a - b).abs() < 1e-6)) {
                                out.push(cand);
                            }
                        }
                    }
                }
            }
        }
        out
    }

    /// Gauss–Newton on the pose error over the first six joints (a seventh stays where it
    /// is); `None` when the candidate does not reach the pose.
    fn polish(&self, mut q: Vec<f64>, target: &Isometry3<f64>) -> Option<Vec<f64>> {
        let scale = self.chain.file.dh.iter().map(|r| r.a.abs() + r.d.abs()).sum::<f64>().max(1.0);
        for _ in 0..6 {
            let e = pose_error(&self.chain.tcp(&q), target);
            if e.fixed_rows::<3>(0).norm() < 1e-12 * scale && e.fixed_rows::<3>(3).norm() < 1e-13 {
                break;
            }
            let mut j = SMatrix::<f64, 6, 6>::zeros();
            for k in 0..6 {
                let mut qp = q.clone();
                qp[k] += 1e-7;
                let col = (pose_error(&self.chain.tcp(&qp), target) - e) / 1e-7;
                j.set_column(k, &col);
            }
            let Some(step) = j.lu().solve(&e) else { break };
            if step.iter().any(|v| !v.is_finite()) {
                break;
            }
            for k in 0..6 {
                q[k] -= step[k];
            }
        }
        let e = pose_error(&self.chain.tcp(&q), target);
        (q.iter().all(|v| v.is_finite()) && e.fixed_rows::<3>(0).norm() < 1e-9 * scale && e.fixed_rows::<3>(3).norm() < 1e-9).then(|| {
            // A free joint keeps its value as given (its limits need not lie in (−π, π]).
            let free = self.redundancy().map(|f| f.joint);
            q.into_iter().enumerate().map(|(i, v)| if Some(i) == free { v } else { wrap(v) }).collect()
        })
    }

    /// The solution and its ±2π copies that lie within the joint limits (if the robot file
    /// turns the copies off, per joint the first of v, v − 2π, v + 2π within them).
    fn wraps_within_limits(&self, q: &[f64]) -> Vec<Vec<f64>> {
        let lims = self.chain.limits();
        let copies = self.chain.file.ik_turn_copies;
        let mut sets: Vec<Vec<f64>> = vec![vec![]];
        for (v, (lo, hi)) in q.iter().zip(lims) {
            let within = |x: &f64| *x >= lo - 1e-9 && *x <= hi + 1e-9;
            let opts: Vec<f64> = if copies {
                [v - std::f64::consts::TAU, *v, v + std::f64::consts::TAU].into_iter().filter(within).collect()
            } else {
                [*v, v - std::f64::consts::TAU, v + std::f64::consts::TAU].into_iter().find(within).into_iter().collect()
            };
            sets = sets.into_iter().flat_map(|s| opts.iter().map(move |o| s.iter().copied().chain(std::iter::once(*o)).collect::<Vec<f64>>())).collect();
        }
        sets
    }
}
