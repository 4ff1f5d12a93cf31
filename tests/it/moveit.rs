//! MoveIt planning scenes and motion plan requests: MotionBenchMaker's seven Panda sets (from
//! `.ci/fetch-vamp`) read whole, their requests turned into configurations of the spherized
//! Panda's chain; bad input named by field.

use std::collections::BTreeMap;
use std::path::Path;

use reachgrasp::robot::urdf::UrdfRobot;
use reachgrasp::world::moveit::{MotionRequest, PlanningScene};
use reachgrasp::world::solid::Solid;

const SETS: [&str; 7] = ["bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage", "table_pick", "table_under_pick"];

#[test]
fn motionbenchmaker_s_seven_panda_sets_read_whole() {
    let dir = crate::common::vamp_dir();
    let problems = dir.join("problems");
    assert!(problems.is_dir(), "{} is missing: run .ci/fetch-vamp (make test and .ci/run do)", problems.display());
    let panda = UrdfRobot::load(&dir.join("panda_spherized.urdf"), "panda_link0", "panda_link8").unwrap();
    let chain: Vec<String> = panda.joints.iter().map(|j| j.name.clone()).collect();
    let known: Vec<String> = panda.links.iter().filter(|l| !l.joint.is_empty()).map(|l| l.joint.clone()).collect();
    let mut kinds: BTreeMap<&str, usize> = BTreeMap::new();
    let mut outside_limits = 0;
    for set in SETS {
        let folder = problems.join(format!("{set}_panda"));
        for k in 1..=100 {
            let scene = PlanningScene::load(&folder.join(format!("scene{k:04}.yaml"))).unwrap();
            assert!(!scene.obstacles.is_empty(), "{set} {k}");
            for o in &scene.obstacles {
                *kinds
                    .entry(match o.shape {
                        Solid::Cuboid { .. } => "box",
                        Solid::Sphere { .. } => "sphere",
                        Solid::Cylinder { .. } => "cylinder",
                        Solid::Capsule { .. } => "capsule",
                    })
                    .or_default() += 1;
            }
            // The allowed collision matrix allows the hand and its fingers to touch.
            assert!(scene.allowed.iter().any(|(a, b)| (a, b) == (&"panda_hand".to_string(), &"panda_leftfinger".to_string())), "{set} {k}");
            let path = folder.join(format!("request{k:04}.yaml"));
            let req = MotionRequest::load(&path).unwrap();
            assert_eq!(req.group, "panda_arm");
            let (start, goal) = req.configurations(&path, &chain, &known).unwrap();
            assert_eq!((start.len(), goal.len()), (7, 7));
            outside_limits += goal.iter().zip(&panda.joints).filter(|(v, j)| **v < j.lower || **v > j.upper).count();
        }
    }
    // Boxes in every set, cylinders in the cans' and the bookshelves' sets.
    assert!(kinds["box"] > 700 && kinds.get("cylinder").copied().unwrap_or(0) > 0, "{kinds:?}");
    assert!(!kinds.contains_key("capsule"), "MoveIt scenes have no capsules: {kinds:?}");
    assert_eq!(outside_limits, 0, "goal joint positions outside the URDF's limits");
}

#[test]
fn a_scene_and_a_request_read_as_written() {
    let scene = r#"
name: test
world:
  collision_objects:
    - id: can
      primitives:
        - type: cylinder
          dimensions: [0.2, 0.05]
      primitive_poses:
        - position: [1, 2, 3]
          orientation: [0, 0, 0.7071067811865476, 0.7071067811865476]
    - id: shelf
      pose:
        position: [0, 0, 1]
        orientation: [0, 0, 0, 1]
      primitives:
        - type: box
          dimensions: [0.4, 0.2, 0.1]
        - type: sphere
          dimensions: [0.3]
      primitive_poses:
        - position: [0.5, 0, 0]
          orientation: [0, 0, 0, 1]
        - position: [0, 0, 0]
          orientation: [0, 0, 0, 1]
allowed_collision_matrix:
  entry_names: [a, b, c]
  entry_values:
    - [false, true, false]
    - [true, false, false]
    - [false, false, false]
"#;
    let s = PlanningScene::parse(Path::new("s.yaml"), scene).unwrap();
    assert_eq!(s.name, "test");
    assert_eq!(s.obstacles.len(), 3);
    assert_eq!(s.obstacles[0].shape, Solid::Cylinder { radius: 0.05, length: 0.2 });
    // A quarter turn about z: the can's x axis is the scene's y.
    let x = s.obstacles[0].pose.rotation * nalgebra::Vector3::x();
    assert!((x - nalgebra::Vector3::y()).norm() < 1e-12 && (s.obstacles[0].pose.translation.vector - nalgebra::Vector3::new(1.0, 2.0, 3.0)).norm() < 1e-12);
    assert_eq!(s.obstacles[1].shape, Solid::Cuboid { half: [0.2, 0.1, 0.05] });
    // The object's pose composed with the primitive's.
    assert!((s.obstacles[1].pose.translation.vector - nalgebra::Vector3::new(0.5, 0.0, 1.0)).norm() < 1e-12);
    assert_eq!(s.obstacles[2].shape, Solid::Sphere { radius: 0.3 });
    assert_eq!(s.allowed, [("a".to_string(), "b".to_string())]);

    let request = r#"
group_name: arm
start_state:
  joint_state:
    name: [j1, j2, finger]
    position: [0.1, 0.2, 0.04]
goal_constraints:
  - joint_constraints:
      - joint_name: j2
        position: -0.5
      - joint_name: j1
        position: 0.5
"#;
    let r = MotionRequest::parse(Path::new("r.yaml"), request).unwrap();
    let names = vec!["j1".to_string(), "j2".to_string()];
    let known = vec!["j1".to_string(), "j2".to_string(), "finger".to_string()];
    assert_eq!(r.configurations(Path::new("r.yaml"), &names, &known).unwrap(), (vec![0.1, 0.2], vec![0.5, -0.5]));
    let e = r.configurations(Path::new("r.yaml"), &names, &names).unwrap_err();
    assert_eq!(e.field, "start_state.joint_state.name");
    assert!(e.message.contains("unknown joint `finger`"), "{}", e.message);
}

#[test]
fn unsupported_scene_and_request_parts_are_bad_input_naming_the_field() {
    let scene = |prim: &str| {
        format!("world:\n  collision_objects:\n    - id: o\n      primitives:\n        - {prim}\n      primitive_poses:\n        - position: [0, 0, 0]\n          orientation: [0, 0, 0, 1]\n")
    };
    let err = |text: &str| PlanningScene::parse(Path::new("s.yaml"), text).unwrap_err();
    let e = err(&scene("{type: cone, dimensions: [0.2, 0.1]}"));
    assert_eq!((e.field.as_str(), e.file.as_path()), ("world.collision_objects[0].primitives[0].type", Path::new("s.yaml")));
    assert!(e.message.contains("`cone`"), "{}", e.message);
    assert_eq!(err(&scene("{type: box, dimensions: [0.2, 0.1]}")).field, "world.collision_objects[0].primitives[0].dimensions");
    assert_eq!(err(&scene("{type: sphere, dimensions: [-1]}")).field, "world.collision_objects[0].primitives[0].dimensions");
    let mesh = "world:\n  collision_objects:\n    - id: m\n      meshes:\n        - {vertices: []}\n";
    assert_eq!(err(mesh).field, "world.collision_objects[0].meshes");
    let unposed = "world:\n  collision_objects:\n    - id: o\n      primitives:\n        - {type: sphere, dimensions: [1]}\n";
    assert_eq!(err(unposed).field, "world.collision_objects[0].primitive_poses");
    let typed = "world:\n  collision_objects:\n    - id: o\n      primitives:\n        - {type: sphere, dimensions: [one]}\n      primitive_poses: []\n";
    assert!(err(typed).field.starts_with("world.collision_objects[0].primitives[0].dimensions"), "{}", err(typed).field);

    let rerr = |text: &str| MotionRequest::parse(Path::new("r.yaml"), text).unwrap_err();
    let start = "start_state:\n  joint_state:\n    name: [j1]\n    position: [0]\n";
    assert_eq!(rerr(&format!("{start}goal_constraints: []\n")).field, "goal_constraints");
    let pose_goal = format!("{start}goal_constraints:\n  - position_constraints:\n      - {{link_name: tool}}\n");
    assert_eq!(rerr(&pose_goal).field, "goal_constraints[0].position_constraints");
    let twice = format!("{start}goal_constraints:\n  - joint_constraints:\n      - {{joint_name: j1, position: 0}}\n      - {{joint_name: j1, position: 1}}\n");
    assert_eq!(rerr(&twice).field, "goal_constraints[0].joint_constraints[1].joint_name");
    let short = "start_state:\n  joint_state:\n    name: [j1, j2]\n    position: [0]\ngoal_constraints:\n  - joint_constraints:\n      - {joint_name: j1, position: 0}\n";
    assert_eq!(rerr(short).field, "start_state.joint_state.position");
    assert_eq!(rerr("start_state: {}\n").field, "start_state");
}
