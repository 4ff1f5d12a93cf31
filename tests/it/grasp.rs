//! Grasp quality, maps, regions and WGRs on the committed objects.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use reachgrasp::grasp::learn::{self, LearnSettings};
use reachgrasp::grasp::object::GraspObject;
use reachgrasp::grasp::quality::{evaluate, GraspVerdict};

fn apple() -> GraspObject {
    GraspObject::load(&reachgrasp::Layout::new(env!("CARGO_MANIFEST_DIR")), "apple").unwrap()
}

#[test]
fn antipodal_grasp_through_the_centre_gets_the_top_grade() {
    let a = apple();
    assert!(a.com.norm() < 1e-9);
    let q = evaluate(&a, &Isometry3::identity());
    assert_eq!(q.verdict, GraspVerdict::Graded);
    assert!((q.grade - 1.0).abs() < 1e-9, "{q:?}");
    assert!(q.success());
    // Any approach direction through the centre is as good (a sphere).
    let tilted = Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_euler_angles(0.4, -1.1, 2.0));
    let t = evaluate(&a, &tilted);
    assert!((t.grade - 1.0).abs() < 1e-6, "{t:?}");
}

#[test]
fn off_centre_grasps_grade_lower_and_penetration_scores_zero() {
    let a = apple();
    let w = a.gripper.finger_width;
    // The grasp line misses the centre of mass by more than the finger width.
    let off = evaluate(&a, &Isometry3::translation(0.0, 1.05 * w, 0.0));
    assert!(off.grade < 0.7, "{off:?}");
    let slightly = evaluate(&a, &Isometry3::translation(0.0, 0.5, 0.0));
    assert!(slightly.grade < 1.0 && slightly.grade > off.grade, "{slightly:?} vs {off:?}");
    // A finger inside the apple.
    let pen = evaluate(&a, &Isometry3::translation(3.0, 0.0, 0.0));
    assert_eq!((pen.verdict, pen.grade), (GraspVerdict::Penetration, 0.0));
    // Nothing between the fingers.
    let empty = evaluate(&a, &Isometry3::translation(0.0, 0.0, 30.0));
    assert_eq!((empty.verdict, empty.grade), (GraspVerdict::Empty, 0.0));
}

#[test]
#[ignore = "full suite (make test-full, CI): learns the apple's grasp model, about 100 s of CPU"]
fn apple_map_regions_and_wgrs() {
    let a = apple();
    let map = learn::graspability_map(&a);
    assert_eq!(map.len(), 125 * 133 * 2, "the thesis's apple map had 33,240 poses");
    let ok = map.iter().filter(|r| r.success).count();
    assert!(ok > map.len() / 20, "{ok} successes");
    // Deterministic.
    let again = learn::graspability_map(&a);
    assert_eq!(map, again);
    let model = learn::learn(&a, &map, &LearnSettings::default(), "test".into());
    assert!(!model.regions.is_empty());
    assert_eq!(model.map_successes, ok);
    // The cache keeps every bit: a model read back from its JSON writes the same JSON (a
    // float parsed one ulp off would print differently), so cached runs equal fresh ones.
    let json = serde_json::to_string(&model).unwrap();
    let back: reachgrasp::grasp::model::GraspModel = serde_json::from_str(&json).unwrap();
    assert_eq!(serde_json::to_string(&back).unwrap(), json);
    // Region sampling never leaves the region's 6D bounds.
    let mut rng = Pcg64::seed_from_u64(1);
    for r in &model.regions {
        for _ in 0..500 {
            let x = r.gmm.sample_truncated(&r.lo, &r.hi, 100, &mut rng);
            assert!((0..6).all(|k| x[k] >= r.lo[k] - 1e-12 && x[k] <= r.hi[k] + 1e-12));
        }
    }
    assert!(model.sample(&mut rng).is_some());
    // The point of GR-RRT: draws from the grasp region grade as successful far more often
    // than uniform draws from the shape-based WGRs (thesis Table 17: 89 % against 8 % / 1.5 %).
    let (gr, wgr) = learn::sampler_success(&a, &model, 1000, 3);
    assert!(gr > 0.7 && gr > 3.0 * wgr, "grasp-region draws {gr}, WGR draws {wgr}");
    // Bounding and Bounded WGRs: the apple's box and the largest box inside it.
    let names: Vec<&str> = model.wgrs.iter().map(|w| w.name.as_str()).collect();
    assert_eq!(names, ["bounding", "bounded"]);
    let (vb, vi) = (model.wgrs[0].volume(), model.wgrs[1].volume());
    assert!((vb - 512.0).abs() < 1e-9 && (vi - 8.0 * 4f64.powi(3) / (3.0 * 3f64.sqrt())).abs() < 1e-9);
    let s = model.wgrs[1].sample(&mut rng);
    assert!(s.translation.vector.norm() <= 4.0 + 1e-9, "a Bounded WGR sample lies inside the apple");
}

#[test]
fn mug_and_pan_load_with_shape_based_wgrs() {
    for name in ["mug", "pan"] {
        let o = GraspObject::load(&reachgrasp::Layout::new(env!("CARGO_MANIFEST_DIR")), name).unwrap();
        let cloud = o.surface_cloud(8.0);
        assert!(cloud.len() > 500, "{name}: {} surface points", cloud.len());
        assert!(cloud.iter().all(|(_, n)| (n.norm() - 1.0).abs() < 1e-6));
        let wgrs = learn::shape_wgrs(&o, &LearnSettings::default());
        assert!(!wgrs.is_empty(), "{name}");
    }
}

#[test]
fn a_closing_line_off_the_centre_along_the_approach_axis_loses_grade() {
    // The contacts are where the pads' centres meet the object, on the TCP's closing line:
    // moving the TCP along the closing axis keeps that line through the centre, moving it
    // along the approach axis (the TCP backed off: the apple held towards the fingertips) does
    // not. (Pushed in by more than 1, the palm touches the apple.)
    let a = apple();
    let along_closing = evaluate(&a, &Isometry3::translation(1.2, 0.0, 0.0));
    assert_eq!(along_closing.verdict, GraspVerdict::Graded);
    assert!((along_closing.grade - 1.0).abs() < 1e-9, "{along_closing:?}");
    let mut last = 1.0 + 1e-9;
    for dz in [0.2, 0.4, 0.6, 0.8] {
        let q = evaluate(&a, &Isometry3::translation(0.0, 0.0, -dz));
        assert_eq!(q.verdict, GraspVerdict::Graded, "{dz}");
        // SD is the distance from the centre to the closing line (reported per finger width).
        assert!((q.stability * a.gripper.finger_width - dz).abs() < 1e-9, "{dz}: {q:?}");
        assert!(q.grade < last, "{dz}: {q:?}");
        last = q.grade;
    }
    assert!(evaluate(&a, &Isometry3::translation(0.0, 0.0, -0.3)).success());
    assert!(!evaluate(&a, &Isometry3::translation(0.0, 0.0, -1.2)).success(), "1.2 of a radius-4 apple off the line: outside the friction cone");
    assert_eq!(evaluate(&a, &Isometry3::translation(0.0, 0.0, 1.2)).verdict, GraspVerdict::Penetration, "the palm");
    // Further along, the pad's centre no longer reaches the apple before an edge of the pad
    // does: it closes on nothing at its centre.
    assert_eq!(evaluate(&a, &Isometry3::translation(0.0, 0.0, -3.0)).verdict, GraspVerdict::Empty);
}

#[test]
fn a_finger_below_the_surface_a_mug_stands_on_is_a_penetration() {
    let m = GraspObject::load(&reachgrasp::Layout::new(env!("CARGO_MANIFEST_DIR")), "mug").unwrap();
    assert!(m.file.on_surface);
    // Closing horizontally across the body at mid-height, approaching from the side (TCP
    // backed off 10 mm so the palm clears the body): graded.
    let side = Isometry3::from_parts(Translation3::new(0.0, -10.0, 45.0), UnitQuaternion::from_euler_angles(-std::f64::consts::FRAC_PI_2, 0.0, 0.0));
    assert_eq!(evaluate(&m, &side).verdict, GraspVerdict::Graded, "{:?}", evaluate(&m, &side));
    // The same grasp 30 mm lower puts the pads' lower edges (11 mm below the TCP) under the base.
    let low = Isometry3::from_parts(Translation3::new(0.0, -10.0, 8.0), side.rotation);
    assert_eq!(evaluate(&m, &low).verdict, GraspVerdict::Penetration);
    let mut free = m.clone();
    free.file.on_surface = false;
    assert_ne!(evaluate(&free, &low).verdict, GraspVerdict::Penetration, "only the support is in the way");
}

#[test]
fn contact_poses_close_on_the_scanned_points() {
    // A sphere's normals all pass through its centre: every contact pose at depth 0 has its
    // TCP at the centre and grades 1 unless the open gripper penetrates it.
    let mut a = apple();
    a.file.map = reachgrasp::grasp::object::MapKind::Contacts;
    a.file.map_spacing = 1.5;
    a.file.map_rolls = 4;
    a.file.map_depths = vec![0.0, 1.0];
    let poses = learn::map_poses(&a);
    assert!(poses.len() > 100 && poses.len().is_multiple_of(8), "{} poses", poses.len());
    for pair in poses.chunks(2) {
        assert!(pair[0].translation.vector.norm() < 1e-6, "{:?}", pair[0].translation);
        // The second depth moves the TCP 1 along its approach axis.
        let z = pair[1].rotation * nalgebra::Vector3::z();
        assert!((pair[1].translation.vector - z).norm() < 1e-6);
        let q = evaluate(&a, &pair[0]);
        assert!(q.verdict == GraspVerdict::Penetration || (q.grade - 1.0).abs() < 1e-6, "{q:?}");
    }
}

#[test]
fn region_charts_keep_a_cluster_across_the_angle_cut_together() {
    use reachgrasp::grasp::model::{chart_frame, chart_origin, wrap_angle};
    use std::f64::consts::PI;
    // Angles on both sides of ±π: the chart is centred there, so they are contiguous.
    let a = [PI - 0.1, -PI + 0.05, PI - 0.2, -PI + 0.15];
    let o = chart_origin(&a);
    assert!((wrap_angle(o, PI)).abs() < 0.1, "origin {o}");
    let w: Vec<f64> = a.iter().map(|v| wrap_angle(*v, o)).collect();
    let (lo, hi) = w.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |s, v| (s.0.min(*v), s.1.max(*v)));
    assert!(hi - lo < 0.36, "{w:?}");
    // Closing axes all vertical (pitch ±π/2 in plain roll-pitch-yaw, the gimbal lock): in the
    // region's chart they lie on the chart's x axis, pitch 0.
    let rots: Vec<UnitQuaternion<f64>> =
        (0..8).map(|k| UnitQuaternion::from_euler_angles(0.0, -PI / 2.0, 0.0) * UnitQuaternion::from_euler_angles(0.3 * k as f64, 0.0, 0.0)).collect();
    let q = chart_frame(&rots);
    for r in &rots {
        let (_, pitch, _) = (q.inverse() * r).euler_angles();
        assert!(pitch.abs() < 1e-6, "pitch {pitch}");
    }
}

#[test]
fn an_object_its_gripper_cannot_grasp_learns_no_regions_and_still_gets_its_figures() {
    // A ball wider than the home gripper's 140 mm opening: no map pose succeeds, so the model
    // has no grasp regions. `learn` reports it and draws every figure (empty axes where there
    // is nothing to draw) instead of building an axis over an infinite range.
    let dir = crate::common::tempdir();
    let e = dir.path().join("experiments");
    for sub in ["grippers", "objects"] {
        std::fs::create_dir_all(e.join(sub)).unwrap();
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::copy(root.join("experiments/grippers/home.toml"), e.join("grippers/home.toml")).unwrap();
    let ball = "name = \"ball\"\nunit = \"mm\"\ngripper = \"home\"\nfriction = 0.5\nparts = [{ kind = \"sphere\", center = [0.0, 0.0, 0.0], radius = 100.0 }]\nmap = \"contacts\"\nmap_spacing = 40.0\nmap_rolls = 6\nmap_depths = [0.0]\n";
    std::fs::write(e.join("objects/ball.toml"), ball).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_reachgrasp")).args(["learn", "ball", "--root"]).arg(dir.path()).output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("0 successful (0.0 %); 0 grasp regions"), "{out}");
    assert!(out.contains("ball: no grasp regions, so no region draws to weigh against the map"), "{out}");
    assert!(!out.contains("NaN"), "{out}");
    for stem in ["map", "regions", "gmm", "bic", "wgr", "draws"] {
        assert!(dir.path().join(format!("results/grasp-models/figures/ball_{stem}.png")).exists(), "ball_{stem}.png");
    }
}

#[test]
fn a_tcp_near_the_fingertips_moves_the_pads_and_palm_back_and_lets_the_palm_clear_a_side_grasp() {
    use reachgrasp::grasp::quality::gripper_parts;
    let layout = reachgrasp::Layout::new(env!("CARGO_MANIFEST_DIR"));
    let mug = GraspObject::load(&layout, "mug-franka").unwrap();
    let g = mug.gripper.clone();
    assert_eq!((g.finger_length, g.tcp_to_tip, g.palm_depth), (54.0, Some(9.0), 25.0));
    // The pads' centre 18 mm behind the TCP (9 − 54/2), the palm's 27 + 12.5 behind that.
    let z: Vec<f64> = gripper_parts(&g, &Isometry3::identity()).iter().map(|(_, p, _)| p.translation.vector.z).collect();
    assert_eq!(z, vec![-18.0, -18.0, -57.5]);
    // Without the field the TCP is at the pads' centre, the thesis's grippers' layout: the same
    // parts as an explicit half length.
    let (mut centred, mut half) = (g.clone(), g.clone());
    centred.tcp_to_tip = None;
    half.tcp_to_tip = Some(27.0);
    let zc: Vec<f64> = gripper_parts(&centred, &Isometry3::identity()).iter().map(|(_, p, _)| p.translation.vector.z).collect();
    assert_eq!(zc, vec![0.0, 0.0, -39.5]);
    assert_eq!(gripper_parts(&centred, &Isometry3::identity()).map(|p| p.1), gripper_parts(&half, &Isometry3::identity()).map(|p| p.1));
    // A side grasp through the 60 mm body's axis at mid-height, approaching along +y from the
    // side away from the handle: with the TCP near the tips the palm stands 45 mm behind the
    // closing line, clear of the 30 mm radius, and the grasp grades as successful; with the
    // TCP at the 54 mm pads' centre the palm (27 mm behind) enters the body.
    let side = Isometry3::from_parts(Translation3::new(0.0, 0.0, 45.0), UnitQuaternion::from_euler_angles(-std::f64::consts::FRAC_PI_2, 0.0, 0.0));
    let q = evaluate(&mug, &side);
    assert!(q.success(), "{q:?}");
    let mut at_centre = mug.clone();
    at_centre.gripper.tcp_to_tip = None;
    assert_eq!(evaluate(&at_centre, &side).verdict, GraspVerdict::Penetration);
}

#[test]
fn a_tcp_off_the_pads_is_bad_input_naming_the_field() {
    let dir = crate::common::tempdir();
    let e = dir.path().join("experiments");
    for sub in ["grippers", "objects"] {
        std::fs::create_dir_all(e.join(sub)).unwrap();
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let hand = std::fs::read_to_string(root.join("experiments/grippers/franka-hand.toml")).unwrap().replace("tcp_to_tip = 9.0", "tcp_to_tip = 60.0");
    std::fs::write(e.join("grippers/franka-hand.toml"), hand).unwrap();
    std::fs::copy(root.join("experiments/objects/mug-franka.toml"), e.join("objects/mug-franka.toml")).unwrap();
    let Err(err) = GraspObject::load(&reachgrasp::Layout::new(dir.path()), "mug-franka") else { panic!("a TCP beyond the tips must not load") };
    let err = err.to_string();
    assert!(err.contains("franka-hand.toml") && err.contains("tcp_to_tip") && err.contains("got 60"), "{err}");
}
