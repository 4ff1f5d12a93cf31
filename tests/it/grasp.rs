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
