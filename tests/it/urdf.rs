//! Robots from URDF: the tree from joint origins and axes, checked against kinematics written
//! out by hand; bad input named by link and joint; and the Franka Panda of VAMP's spherized
//! URDF (downloaded by `.ci/fetch-vamp`) against our DH Panda in the flange frame.

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use reachgrasp::robot::urdf::{parse_srdf_disabled, UrdfRobot};
use reachgrasp::robot::SerialChain;
use reachgrasp::world::solid::Solid;

/// A base, two revolute joints (about z, then about y), a prismatic one along x, a fixed tool
/// and a fixed finger on a branch off the chain; shapes of every supported kind.
const ARM: &str = r#"<robot name="test-arm">
  <link name="base"><collision><geometry><box size="0.4 0.2 0.1"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.2"/></geometry></collision></link>
  <link name="l2"><collision><geometry><capsule radius="0.04" length="0.3"/></geometry></collision></link>
  <link name="l3"><collision><geometry><sphere radius="0.03"/></geometry></collision></link>
  <link name="tool"/>
  <link name="finger"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.5" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/><origin xyz="0.2 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.1" effort="1" velocity="1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="l3"/><child link="tool"/><origin xyz="0 0 0.05" rpy="1.5707963267948966 0 0"/></joint>
  <joint name="finger_joint" type="prismatic"><parent link="l2"/><child link="finger"/><origin xyz="0 0.1 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="0.02" upper="0.04" effort="1" velocity="1"/></joint>
</robot>"#;

fn rz(a: f64) -> Matrix3<f64> {
    Matrix3::new(a.cos(), -a.sin(), 0.0, a.sin(), a.cos(), 0.0, 0.0, 0.0, 1.0)
}

fn ry(a: f64) -> Matrix3<f64> {
    Matrix3::new(a.cos(), 0.0, a.sin(), 0.0, 1.0, 0.0, -a.sin(), 0.0, a.cos())
}

fn rx(a: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, a.cos(), -a.sin(), 0.0, a.sin(), a.cos())
}

#[test]
fn a_urdf_chain_moves_as_its_joint_origins_and_axes_say() {
    let r = UrdfRobot::parse(Path::new("arm.urdf"), ARM, "base", "tool").unwrap();
    assert_eq!(r.name, "test-arm");
    assert_eq!(r.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>(), ["j1", "j2", "j3"]);
    assert_eq!((r.joints[2].lower, r.joints[2].upper, r.joints[2].prismatic), (0.0, 0.1, true));
    assert_eq!(r.shape_counts(), [2, 1, 1, 1]);
    let base = r.link("base").unwrap();
    assert!(matches!(r.links[base].collision[0].shape, Solid::Cuboid { half } if half == [0.2, 0.1, 0.05]));
    let mut rng = Pcg64::seed_from_u64(11);
    for _ in 0..100 {
        let q = [rng.random_range(-3.0..3.0), rng.random_range(-2.0..2.0), rng.random_range(0.0..0.1)];
        // Written out: p = [0, 0, .5] + Rz(q1)·([.3, 0, 0] + Ry(q2)·([.2 + q3, 0, 0] + [0, 0, .05])),
        // the tool's frame turned by Rx(π/2) after Rz(q1)·Ry(q2).
        let r12 = rz(q[0]) * ry(q[1]);
        let p = Vector3::new(0.0, 0.0, 0.5) + rz(q[0]) * (Vector3::new(0.3, 0.0, 0.0) + ry(q[1]) * Vector3::new(0.2 + q[2], 0.0, 0.05));
        let t = r.tip_pose(&q);
        assert!((t.translation.vector - p).norm() < 1e-12, "{q:?}: {} vs {p}", t.translation.vector);
        let want = r12 * rx(std::f64::consts::FRAC_PI_2);
        assert!((t.rotation.to_rotation_matrix().matrix() - want).norm() < 1e-12, "{q:?}");
        // The finger, off the chain, is held at the limit nearest zero (0.02 m along l2's y).
        let f = r.link_frames(&q)[r.link("finger").unwrap()];
        let pf = Vector3::new(0.0, 0.0, 0.5) + rz(q[0]) * (Vector3::new(0.3, 0.0, 0.0) + ry(q[1]) * Vector3::new(0.0, 0.12, 0.0));
        assert!((f.translation.vector - pf).norm() < 1e-12, "{q:?}");
    }
    // The chain may start above the root: from l1 to l3 it is j2 and j3.
    let sub = UrdfRobot::parse(Path::new("arm.urdf"), ARM, "l1", "l3").unwrap();
    assert_eq!(sub.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>(), ["j2", "j3"]);
    let t = sub.tip_pose(&[0.5, 0.05]);
    let p = Vector3::new(0.3, 0.0, 0.0) + ry(0.5) * Vector3::new(0.25, 0.0, 0.0);
    assert!((t.translation.vector - p).norm() < 1e-12);
}

#[test]
fn bad_urdf_input_names_the_link_or_joint() {
    let err = |text: &str, base: &str, tip: &str| {
        let e = UrdfRobot::parse(Path::new("x.urdf"), text, base, tip).unwrap_err();
        assert_eq!(e.file, PathBuf::from("x.urdf"));
        (e.field, e.message)
    };
    let mesh = ARM.replace(r#"<sphere radius="0.03"/>"#, r#"<mesh filename="package://arm/l3.stl"/>"#);
    let (field, message) = err(&mesh, "base", "tool");
    assert_eq!(field, "links[l3].collision[0].geometry");
    assert!(message.contains("mesh") && message.contains("l3.stl"), "{message}");
    let floating = ARM.replace(r#"name="j2" type="revolute""#, r#"name="j2" type="floating""#);
    assert_eq!(err(&floating, "base", "tool").0, "joints[j2].type");
    assert_eq!(err(ARM, "base", "hand"), ("tip".to_string(), "no link `hand` in the file".to_string()));
    assert_eq!(err(ARM, "palm", "tool").0, "base");
    assert_eq!(err(ARM, "finger", "tool"), ("tip".to_string(), "link `tool` is not below link `finger`".to_string()));
    let zero = ARM.replace(r#"<sphere radius="0.03"/>"#, r#"<sphere radius="0"/>"#);
    assert_eq!(err(&zero, "base", "tool").0, "links[l3].collision[0].geometry");
    assert_eq!(err("<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/></robot>", "a", "b").0, "links");
    assert_eq!(err("not xml at all", "a", "b").0, "file");
}

#[test]
fn self_collision_pairs_leave_out_adjacent_links_and_the_srdf_s_disabled_ones() {
    let r = UrdfRobot::parse(Path::new("arm.urdf"), ARM, "base", "tool").unwrap();
    let name = |(i, j): (usize, usize)| (r.links[i].name.clone(), r.links[j].name.clone());
    let pairs = |disabled: &[(String, String)]| {
        let mut p: Vec<(String, String)> = r.self_collision_pairs(disabled).into_iter().map(name).collect();
        p.sort();
        p
    };
    let s = |a: &str, b: &str| (a.to_string(), b.to_string());
    // Links with geometry: base, l1, l2, l3, finger; joints join base-l1, l1-l2, l2-l3, l2-finger.
    assert_eq!(pairs(&[]), [s("base", "finger"), s("base", "l2"), s("base", "l3"), s("l1", "finger"), s("l1", "l3"), s("l3", "finger")]);
    let srdf = r#"<robot name="test-arm">
  <group name="arm"><chain base_link="base" tip_link="tool"/></group>
  <disable_collisions link1="l3" link2="finger" reason="Never"/>
  <group_state name="home" group="arm"><joint name="j1" value="0"/></group_state>
  <disable_collisions link1="base" link2="l2" reason="Never"/>
</robot>"#;
    let off = parse_srdf_disabled(Path::new("arm.srdf"), srdf, &r).unwrap();
    assert_eq!(off, [s("l3", "finger"), s("base", "l2")]);
    assert_eq!(pairs(&off), [s("base", "finger"), s("base", "l3"), s("l1", "finger"), s("l1", "l3")]);
    let bad = srdf.replace(r#"link2="finger""#, r#"link2="thumb""#);
    let e = parse_srdf_disabled(Path::new("arm.srdf"), &bad, &r).unwrap_err();
    assert_eq!((e.field.as_str(), e.message.as_str()), ("disable_collisions[0].link2", "no link `thumb` in robot `test-arm`"));
}

#[test]
fn the_spherized_panda_matches_our_dh_panda_in_the_flange_frame() {
    let urdf = crate::common::vamp_dir().join("panda_spherized.urdf");
    assert!(urdf.exists(), "{} is missing: run .ci/fetch-vamp (make test and .ci/run do)", urdf.display());
    let panda = UrdfRobot::load(&urdf, "panda_link0", "panda_link8").unwrap();
    assert_eq!(panda.dof(), 7);
    assert_eq!(panda.shape_counts(), [59, 0, 0, 0], "VAMP's Panda is 59 spheres");
    let dh = SerialChain::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/robots/panda.toml")).unwrap();
    // The fixed transform between the two flange frames: the identity. Franka's modified DH
    // with d7 = 107 mm folded into joint 7's row puts frame 7 where the URDF's fixed
    // panda_joint8 (107 mm along z, no rotation) puts panda_link8; only the unit differs
    // (mm against m).
    let mut rng = Pcg64::seed_from_u64(2024);
    for _ in 0..500 {
        let q: Vec<f64> = panda.joints.iter().map(|j| rng.random_range(j.lower..j.upper)).collect();
        let u = panda.tip_pose(&q);
        let d = dh.base.inverse() * dh.flange(&q);
        let dp = (u.translation.vector - d.translation.vector / 1000.0).norm();
        let dr = (u.rotation.to_rotation_matrix().matrix() - d.rotation.to_rotation_matrix().matrix()).norm();
        assert!(dp < 1e-6 && dr < 1e-6, "q = {q:?}: {dp} m, rotation {dr}");
    }
}
