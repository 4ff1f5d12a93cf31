//! Closed-form inverse kinematics for 6-joint arms with a spherical wrist and a planar
//! (ortho-parallel) arm: every solution within joint limits for a TCP pose, polished by a few
//! Gauss–Newton steps so FK(IK(T)) = T to ~1e-12.
//!
//! Requirements on the DH rows (checked by [`IkSolver::new`]): α1 = ±π/2; α2 ∈ {0, π} with
//! d2 = 0; the wrist centre in frame 2 lies in the arm plane (d3 + d4·cos α3 = 0); a4 = a5 =
//! d5 = 0, a6 = 0 and α4 = −α5 = ±π/2. Both the thesis's orchard arm (Table 16) and the UP6
//! meet them. Solutions: 2 shoulder (θ1, θ1 + π) × 2 elbow × 2 wrist (θ5, −θ5) = up to 8; at
//! the wrist singularity (sin θ5 ≈ 0) θ4 = 0 and θ6 takes the remaining rotation.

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
}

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
    /// Checks that `chain` has the structure the closed form needs.
    pub fn new(chain: &SerialChain) -> Result<Self, IkUnsupported> {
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
        Ok(Self { chain: chain.clone() })
    }

    /// The chain solved for (base, DH rows and tool).
    pub fn chain(&self) -> &SerialChain {
        &self.chain
    }

    /// Every distinct solution (radians) within joint limits for the TCP pose `tcp` (world).
    pub fn solve(&self, tcp: &Isometry3<f64>) -> Vec<Vec<f64>> {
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

    /// Gauss–Newton on the pose error; `None` when the candidate does not reach the pose.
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
        (q.iter().all(|v| v.is_finite()) && e.fixed_rows::<3>(0).norm() < 1e-9 * scale && e.fixed_rows::<3>(3).norm() < 1e-9)
            .then(|| q.into_iter().map(wrap).collect())
    }

    /// The solution and its ±2π copies that lie within the joint limits.
    fn wraps_within_limits(&self, q: &[f64]) -> Vec<Vec<f64>> {
        let lims = self.chain.limits();
        let mut sets: Vec<Vec<f64>> = vec![vec![]];
        for (v, (lo, hi)) in q.iter().zip(lims) {
            let opts: Vec<f64> =
                [v - std::f64::consts::TAU, *v, v + std::f64::consts::TAU].into_iter().filter(|x| *x >= lo - 1e-9 && *x <= hi + 1e-9).collect();
            sets = sets.into_iter().flat_map(|s| opts.iter().map(move |o| s.iter().copied().chain(std::iter::once(*o)).collect::<Vec<f64>>())).collect();
        }
        sets
    }
}
