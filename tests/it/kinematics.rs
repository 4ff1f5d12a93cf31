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
