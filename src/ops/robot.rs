//! `reachgrasp robot fk | ik`: a robot's forward and inverse kinematics as text.

use crate::base::{InputError, Layout, Result};
use crate::robot::ik::IkSolver;
use crate::robot::{pose, SerialChain};

/// Output for standard output and notes for standard error.
#[derive(Debug, Clone, Default)]
pub struct Printed {
    /// The result lines.
    pub out: String,
    /// Notes about them.
    pub err: String,
}

impl Printed {
    /// Prints both streams.
    pub fn print(&self) {
        print!("{}", self.out);
        eprint!("{}", self.err);
    }
}

fn finite(flag: &str, v: &[f64]) -> Result<(), InputError> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(bad) => Err(InputError::flag(flag, format!("values must be finite, got {bad}"))),
        None => Ok(()),
    }
}

/// TCP pose of `robot` at joint angles `q` (degrees): position, then the rotation matrix
/// row by row; a note when `q` is outside the joint limits.
pub fn forward_kinematics(layout: &Layout, robot: &str, q: &[f64]) -> Result<Printed> {
    let chain = SerialChain::by_name(layout, robot)?;
    if q.len() != chain.dof() {
        return Err(InputError::flag("q", format!("{robot} has {} joints, got {} angles", chain.dof(), q.len())).into());
    }
    finite("q", q)?;
    let qr: Vec<f64> = q.iter().map(|v| v.to_radians()).collect();
    let t = chain.tcp(&qr);
    let p = t.translation.vector;
    let mut out = format!("{:.6} {:.6} {:.6}\n", p.x, p.y, p.z);
    for row in SerialChain::rotation_rows(&t) {
        out += &format!("{:.9} {:.9} {:.9}\n", row[0], row[1], row[2]);
    }
    let err = if chain.within_limits(&qr) { String::new() } else { "note: the configuration is outside the joint limits\n".into() };
    Ok(Printed { out, err })
}

/// Every IK solution of `robot` within its limits (degrees, one per line) for the TCP pose
/// x y z rx ry rz (degrees; extrinsic roll-pitch-yaw). On a redundant arm `free` fixes the
/// free joint (degrees; q7 of the Panda), else the solver tries a grid of it.
pub fn inverse_kinematics(layout: &Layout, robot: &str, p: &[f64], free: Option<f64>) -> Result<Printed> {
    let chain = SerialChain::by_name(layout, robot)?;
    if p.len() != 6 {
        return Err(InputError::flag("pose", format!("needs x y z rx ry rz, got {} values", p.len())).into());
    }
    finite("pose", p)?;
    let solver = IkSolver::new(&chain).map_err(|e| InputError::flag("robot", e.to_string()))?;
    let t = pose([p[0], p[1], p[2]], [p[3].to_radians(), p[4].to_radians(), p[5].to_radians()]);
    let sols = match (free, solver.redundancy()) {
        (None, _) => solver.solve(&t),
        (Some(_), None) => return Err(InputError::flag("free", format!("{robot} has no free joint (it is not redundant)")).into()),
        (Some(v), Some(f)) => {
            finite("free", &[v])?;
            if !(f.lo..=f.hi).contains(&v.to_radians()) {
                let msg = format!("joint {} of {robot} must lie in [{:.4}, {:.4}] degrees, got {v}", f.joint + 1, f.lo.to_degrees(), f.hi.to_degrees());
                return Err(InputError::flag("free", msg).into());
            }
            solver.solve_free(&t, v.to_radians())
        }
    };
    let mut out = String::new();
    for s in &sols {
        out += &s.iter().map(|v| format!("{:.6}", v.to_degrees())).collect::<Vec<_>>().join(" ");
        out += "\n";
    }
    Ok(Printed { out, err: format!("{} solution(s) within limits\n", sols.len()) })
}
