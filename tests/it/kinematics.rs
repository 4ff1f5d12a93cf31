//! Forward and inverse kinematics of the orchard arm and the UP6: FK against published
//! points, FK(IK(T)) = T on random reachable poses, distinct solutions, unreachable poses and
//! singularities.

use nalgebra::{Isometry3, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use reachgrasp::robot::ik::IkSolver;
use reachgrasp::robot::{pose, SerialChain};

fn robot(name: &str) -> SerialChain {
    SerialChain::by_name(&reachgrasp::Layout::new(env!("CARGO_MANIFEST_DIR")), name).unwrap()
}

fn close_pose(a: &Isometry3<f64>, b: &Isometry3<f64>, pos_tol: f64) -> bool {
    (a.translation.vector - b.translation.vector).norm() < pos_tol && a.rotation.angle_to(&b.rotation) < 1e-9
}

#[test]
fn up6_forward_kinematics_matches_the_reference_point() {
    let r = robot("up6");
    let f = r.flange(&[0.0; 6]);
    assert!((f.translation.vector - Vector3::new(885.0, 0.0, 1150.0)).norm() < 1e-9, "{:?}", f.translation);
    let frames = r.frames(&[0.0; 6]);
    assert!((frames[5].translation.vector - Vector3::new(790.0, 0.0, 1150.0)).norm() < 1e-9, "wrist point {:?}", frames[5].translation);
}

#[test]
fn orchard_arm_forward_kinematics_by_hand() {
    // q = 0: shoulder at z = 50; the upper arm runs 60 along x (elbow (60, 0, 50)); θ3 = −π/2
    // turns the forearm up (wrist (60, 0, 110)); with α3 = −π/2, α4 = π/2, α5 = −π/2 the axis
    // z5 points along +x, so d6 = 50 puts the flange at (110, 0, 110).
    let r = robot("orchard-arm");
    let frames = r.frames(&[0.0; 6]);
    assert!((frames[2].translation.vector - Vector3::new(60.0, 0.0, 50.0)).norm() < 1e-9);
    assert!((frames[3].translation.vector - Vector3::new(60.0, 0.0, 110.0)).norm() < 1e-9);
    let p = r.tcp(&[0.0; 6]).translation.vector;
    assert!((p - Vector3::new(110.0, 0.0, 110.0)).norm() < 1e-9, "{p:?}");
}

fn round_trip(name: &str, samples: usize, seed: u64) {
    let r = robot(name);
    let ik = IkSolver::new(&r).unwrap();
    let scale = 1e-9 * r.file.dh.iter().map(|d| d.a.abs() + d.d.abs()).sum::<f64>();
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut counts = vec![0usize; 17];
    for _ in 0..samples {
        let q: Vec<f64> = r.limits().iter().map(|(lo, hi)| rng.random_range(*lo..*hi)).collect();
        let t = r.tcp(&q);
        let sols = ik.solve(&t);
        assert!(!sols.is_empty(), "{name}: no solution for a reachable pose from {q:?}");
        counts[sols.len().min(16)] += 1;
        for s in &sols {
            assert!(r.within_limits(s), "{name}: solution outside limits");
            assert!(close_pose(&r.tcp(s), &t, scale.max(1e-9)), "{name}: FK(IK(T)) != T for {s:?}");
        }
        for (i, a) in sols.iter().enumerate() {
            for b in &sols[i + 1..] {
                assert!(a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-6), "{name}: duplicate solutions");
            }
        }
        let found = sols.iter().any(|s| {
            s.iter().zip(&q).all(|(a, b)| {
                let d = (a - b).rem_euclid(std::f64::consts::TAU);
                !(1e-6..=std::f64::consts::TAU - 1e-6).contains(&d)
            })
        });
        assert!(found, "{name}: the generating configuration {q:?} is among the solutions {sols:?}");
    }
    eprintln!("{name}: solutions per pose histogram {counts:?}");
}

/// With the ±2π copies off, each pose's solutions are its solutions with copies, one per
/// distinct configuration modulo 2π; with them on the UP6's T axis (±360°) doubles or triples
/// some.
#[test]
fn ik_without_turn_copies_keeps_one_angle_per_joint() {
    let with = robot("up6");
    let mut without = with.clone();
    without.file.ik_turn_copies = false;
    let (a, b) = (IkSolver::new(&with).unwrap(), IkSolver::new(&without).unwrap());
    let mut rng = Pcg64::seed_from_u64(11);
    let (mut n_with, mut n_without) = (0, 0);
    let modulo = |s: &[f64]| s.iter().map(|v| (v.rem_euclid(std::f64::consts::TAU) * 1e6).round() as i64).collect::<Vec<_>>();
    for _ in 0..200 {
        let q: Vec<f64> = with.limits().iter().map(|(lo, hi)| rng.random_range(*lo..*hi)).collect();
        let t = with.tcp(&q);
        let (sa, sb) = (a.solve(&t), b.solve(&t));
        n_with += sa.len();
        n_without += sb.len();
        let mut classes: Vec<Vec<i64>> = sa.iter().map(|s| modulo(s)).collect();
        classes.sort();
        classes.dedup();
        assert_eq!(sb.len(), classes.len(), "one solution per class modulo 2π: {sb:?} vs {sa:?}");
        for s in &sb {
            assert!(sa.iter().any(|x| x.iter().zip(s).all(|(u, v)| (u - v).abs() < 1e-9)), "{s:?} is a solution with copies too");
        }
    }
    assert!(n_with > n_without && n_without > 0, "{n_with} with copies, {n_without} without");
}

#[test]
fn up6_ik_round_trips_on_random_poses() {
    round_trip("up6", 400, 1);
}

#[test]
fn orchard_arm_ik_round_trips_on_random_poses() {
    round_trip("orchard-arm", 400, 2);
}

#[test]
fn unreachable_poses_give_no_solution_not_nan() {
    for name in ["up6", "orchard-arm"] {
        let r = robot(name);
        let ik = IkSolver::new(&r).unwrap();
        let far = pose([1e5, 0.0, 0.0], [0.0, 0.0, 0.0]);
        assert!(ik.solve(&far).is_empty(), "{name}");
    }
}

#[test]
fn wrist_and_elbow_singularities_are_handled() {
    for name in ["up6", "orchard-arm"] {
        let r = robot(name);
        let ik = IkSolver::new(&r).unwrap();
        // Wrist singularity: q5 such that the wrist axes 4 and 6 align (θ5 = 0).
        let q = [0.3, 0.2, 0.1, 0.4, 0.0, -0.5];
        let t = r.tcp(&q);
        let sols = ik.solve(&t);
        assert!(!sols.is_empty(), "{name}: wrist singularity");
        for s in &sols {
            assert!(close_pose(&r.tcp(s), &t, 1e-6), "{name}: wrist-singular solution reaches the pose");
            assert!(s.iter().all(|v| v.is_finite()));
        }
        // Elbow singularity: search q3 for the stretched arm (largest wrist-centre distance).
        let best = (0..3600)
            .map(|k| -std::f64::consts::PI + k as f64 * std::f64::consts::TAU / 3600.0)
            .max_by(|a, b| {
                let d = |q3: f64| (r.frames(&[0.0, 0.0, q3, 0.0, 0.0, 0.0])[5].translation.vector - r.frames(&[0.0; 6])[1].translation.vector).norm();
                d(*a).total_cmp(&d(*b))
            })
            .unwrap();
        let q = [0.2, 0.1, best, 0.3, 0.7, 0.1];
        if r.within_limits(&q) {
            let t = r.tcp(&q);
            let sols = ik.solve(&t);
            assert!(!sols.is_empty(), "{name}: near-stretched arm");
            assert!(sols.iter().all(|s| close_pose(&r.tcp(s), &t, 1e-6)));
        }
    }
}

/// Franka's published table (modified DH: a_{i−1}, d_i, α_{i−1}, metres; the flange row last)
/// as plain 4×4 matrices, A_i = Rx(α)·Tx(a)·Rz(θ)·Tz(d): an independent forward kinematics.
fn franka_table_flange(q: &[f64]) -> [[f64; 4]; 4] {
    use std::f64::consts::FRAC_PI_2 as H;
    let rows = [(0.0, 0.333, 0.0), (0.0, 0.0, -H), (0.0, 0.316, H), (0.0825, 0.0, H), (-0.0825, 0.384, -H), (0.0, 0.0, H), (0.088, 0.0, H), (0.0, 0.107, 0.0)];
    let mul = |x: &[[f64; 4]; 4], y: &[[f64; 4]; 4]| {
        let mut m = [[0.0; 4]; 4];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (0..4).map(|k| x[i][k] * y[k][j]).sum();
            }
        }
        m
    };
    let mut t = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    for (i, (a, d, al)) in rows.iter().enumerate() {
        let th = q.get(i).copied().unwrap_or(0.0);
        let (ct, st, ca, sa) = (th.cos(), th.sin(), al.cos(), al.sin());
        // Craig's closed form of Rx(α)·Tx(a)·Rz(θ)·Tz(d).
        let m = [[ct, -st, 0.0, *a], [st * ca, ct * ca, -sa, -sa * d], [st * sa, ct * sa, ca, ca * d], [0.0, 0.0, 0.0, 1.0]];
        t = mul(&t, &m);
    }
    t
}

#[test]
fn panda_forward_kinematics_matches_franka_table_and_hand_computation() {
    let r = robot("panda");
    // By hand, q = 0: the shoulder at z = 333, the elbow 82.5 out at z = 649, the wrist back
    // over the base at z = 1033, and the flange 88 out along x, 107 down: (88, 0, 926), its z
    // axis pointing down.
    let f = r.flange(&[0.0; 7]);
    assert!((f.translation.vector - Vector3::new(88.0, 0.0, 926.0)).norm() < 1e-9, "{:?}", f.translation);
    assert!((f.rotation * Vector3::z() - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    let frames = r.frames(&[0.0; 7]);
    assert!((frames[4].translation.vector - Vector3::new(82.5, 0.0, 649.0)).norm() < 1e-9, "elbow {:?}", frames[4].translation);
    assert!((frames[5].translation.vector - Vector3::new(0.0, 0.0, 1033.0)).norm() < 1e-9, "wrist {:?}", frames[5].translation);
    // Random configurations against the table's plain matrices (metres → millimetres).
    let mut rng = Pcg64::seed_from_u64(29);
    for _ in 0..500 {
        let q: Vec<f64> = r.limits().iter().map(|(lo, hi)| rng.random_range(*lo..*hi)).collect();
        let (ours, table) = (r.flange(&q).to_homogeneous(), franka_table_flange(&q));
        for i in 0..3 {
            for j in 0..4 {
                let scale = if j == 3 { 1000.0 } else { 1.0 };
                assert!((ours[(i, j)] - scale * table[i][j]).abs() < 1e-9 * scale.max(1.0), "q {q:?}: ({i}, {j}) {} vs {}", ours[(i, j)], scale * table[i][j]);
            }
        }
    }
}

#[test]
fn panda_ik_with_q7_free_round_trips_within_limits() {
    // For a pose reached by a random configuration within limits, the solver given that
    // configuration's q7 returns it among its solutions; every solution reaches the pose to
    // 1e-9 (relative), lies within the limits and keeps the given q7.
    let mut r = robot("panda");
    r.tool = Isometry3::translation(0.0, 0.0, 103.4);
    let ik = IkSolver::new(&r).unwrap();
    let free = ik.redundancy().expect("the Panda is redundant");
    assert_eq!(free.joint, 6);
    let scale = 1e-9 * r.file.dh.iter().map(|d| d.a.abs() + d.d.abs()).sum::<f64>();
    let mut rng = Pcg64::seed_from_u64(7);
    let (mut found, mut counts) = (0usize, vec![0usize; 9]);
    let samples = 3000;
    for _ in 0..samples {
        let q: Vec<f64> = r.limits().iter().map(|(lo, hi)| rng.random_range(*lo..*hi)).collect();
        let t = r.tcp(&q);
        let sols = ik.solve_free(&t, q[6]);
        counts[sols.len().min(8)] += 1;
        for s in &sols {
            assert!(r.within_limits(s), "solution outside limits: {s:?}");
            assert_eq!(s[6], q[6], "q7 is the given one");
            assert!(close_pose(&r.tcp(s), &t, scale), "FK(IK(T)) != T for {s:?} (from {q:?})");
        }
        for (i, a) in sols.iter().enumerate() {
            for b in &sols[i + 1..] {
                assert!(a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-6), "duplicate solutions");
            }
        }
        found += usize::from(sols.iter().any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-6)));
    }
    assert_eq!(found, samples, "the generating configuration is always among the solutions; solution counts {counts:?}");
    // Without q7, the solver tries a grid of it.
    let t = r.tcp(&[0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5]);
    let sols = ik.solve(&t);
    assert!(sols.len() >= 8, "{} solutions over the q7 grid", sols.len());
    assert!(sols.iter().all(|s| close_pose(&r.tcp(s), &t, scale)));
}
