//! MoveIt planning scenes and motion plan requests, as YAML files (what MoveIt's
//! `moveit_msgs/PlanningScene` and `MotionPlanRequest` messages serialise to, and the form
//! MotionBenchMaker's problem sets come in).
//!
//! A scene gives the world's collision objects: box, sphere and cylinder primitives placed by
//! their poses (the object's pose, when given, composed with each primitive's), and the
//! allowed collision matrix between the robot's links. A request gives the start state (joint
//! names and positions) and goals as joint constraints: a goal configuration. Other parts of
//! the messages (workspace bounds, planner ids, scaling factors, octomaps' absence) are not
//! read.
//!
//! The YAML is read with `serde-saphyr` (maintained, panic-free, a serde deserializer on the
//! saphyr parser; serde_yaml is archived), through `serde_path_to_error` so bad input names
//! the field it sits at. Not supported, each bad input naming its field: cones, meshes and
//! planes (`world.collision_objects[i].primitives[j].type`, `…meshes`, `…planes`), a primitive
//! without its pose, dimensions that are not positive, pose constraints in a request
//! (`goal_constraints[i].position_constraints`; goals are joint constraints here).

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::Deserialize;

use crate::base::fs::read_input;
use crate::base::InputError;
use crate::world::solid::Solid;

/// One primitive of a collision object, placed in the scene's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// The collision object's id (several primitives may share it).
    pub id: String,
    /// The primitive's pose in the scene's frame.
    pub pose: Isometry3<f64>,
    /// The primitive.
    pub shape: Solid,
}

/// A planning scene.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanningScene {
    /// Its name (may be empty).
    pub name: String,
    /// Every primitive of every collision object.
    pub obstacles: Vec<Obstacle>,
    /// The pairs of links the allowed collision matrix allows to touch (by name, each pair
    /// once, in the matrix's order).
    pub allowed: Vec<(String, String)>,
}

/// A motion plan request to a goal configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionRequest {
    /// The planning group (`panda_arm`).
    pub group: String,
    /// The start state: joint name → position (radians, metres).
    pub start: BTreeMap<String, f64>,
    /// The goal: joint name → position, from the first goal's joint constraints.
    pub goal: BTreeMap<String, f64>,
}

impl MotionRequest {
    /// The start and the goal as configurations of the joints `names`, in their order. A
    /// joint of `names` the start state does not give is bad input (`start_state.joint_state`),
    /// one the goal does not constrain too (`goal_constraints[0].joint_constraints`); a joint
    /// the request names that is not in `known` (the robot's joints) is bad input naming it.
    pub fn configurations(&self, path: &Path, names: &[String], known: &[String]) -> Result<(Vec<f64>, Vec<f64>), InputError> {
        for (field, map) in [("start_state.joint_state.name", &self.start), ("goal_constraints[0].joint_constraints", &self.goal)] {
            if let Some(j) = map.keys().find(|j| !known.contains(j)) {
                return Err(InputError::new(path, field, format!("unknown joint `{j}` (the robot's: {})", known.join(", "))));
            }
        }
        let pick = |map: &BTreeMap<String, f64>, field: &str| -> Result<Vec<f64>, InputError> {
            names.iter().map(|n| map.get(n).copied().ok_or_else(|| InputError::new(path, field, format!("no position for joint `{n}`")))).collect()
        };
        Ok((pick(&self.start, "start_state.joint_state")?, pick(&self.goal, "goal_constraints[0].joint_constraints")?))
    }
}

#[derive(Deserialize)]
struct SceneFile {
    #[serde(default)]
    name: String,
    #[serde(default)]
    world: World,
    #[serde(default)]
    allowed_collision_matrix: Option<Acm>,
}

#[derive(Deserialize, Default)]
struct World {
    #[serde(default)]
    collision_objects: Vec<CollisionObject>,
}

#[derive(Deserialize)]
struct CollisionObject {
    #[serde(default)]
    id: String,
    #[serde(default)]
    pose: Option<PoseMsg>,
    #[serde(default)]
    primitives: Vec<SolidPrimitive>,
    #[serde(default)]
    primitive_poses: Vec<PoseMsg>,
    #[serde(default)]
    meshes: Vec<serde::de::IgnoredAny>,
    #[serde(default)]
    planes: Vec<serde::de::IgnoredAny>,
}

#[derive(Deserialize)]
struct SolidPrimitive {
    #[serde(rename = "type")]
    kind: String,
    #[serde(default)]
    dimensions: Vec<f64>,
}

#[derive(Deserialize, Clone, Copy)]
struct PoseMsg {
    position: [f64; 3],
    /// x, y, z, w.
    orientation: [f64; 4],
}

#[derive(Deserialize)]
struct Acm {
    #[serde(default)]
    entry_names: Vec<String>,
    #[serde(default)]
    entry_values: Vec<Vec<bool>>,
}

#[derive(Deserialize)]
struct RequestFile {
    #[serde(default)]
    group_name: String,
    start_state: RobotState,
    goal_constraints: Vec<Constraints>,
}

#[derive(Deserialize)]
struct RobotState {
    joint_state: JointState,
}

#[derive(Deserialize)]
struct JointState {
    name: Vec<String>,
    position: Vec<f64>,
}

#[derive(Deserialize)]
struct Constraints {
    #[serde(default)]
    joint_constraints: Vec<JointConstraint>,
    #[serde(default)]
    position_constraints: Vec<serde::de::IgnoredAny>,
    #[serde(default)]
    orientation_constraints: Vec<serde::de::IgnoredAny>,
}

#[derive(Deserialize)]
struct JointConstraint {
    joint_name: String,
    position: f64,
}

/// Reads YAML at `path` into `T`, bad input naming the field (its path in the document).
fn read_yaml<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T, InputError> {
    let mut at = String::new();
    serde_saphyr::with_deserializer_from_str(text, |de| {
        serde_path_to_error::deserialize::<_, T>(de).map_err(|e| {
            at = e.path().to_string();
            e.into_inner()
        })
    })
    .map_err(|e| {
        let field = if at.is_empty() || at == "." { "yaml".to_string() } else { at };
        InputError::new(path, field, e.to_string().lines().next().unwrap_or("").to_string())
    })
}

fn isometry(p: &PoseMsg) -> Isometry3<f64> {
    let [x, y, z, w] = p.orientation;
    Isometry3::from_parts(Translation3::new(p.position[0], p.position[1], p.position[2]), UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)))
}

impl PlanningScene {
    /// Reads the planning scene at `path`.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let text = read_input(path, "a planning scene")?;
        Self::parse(path, &text)
    }

    /// [`Self::load`] of a file's text (`path` names it in errors).
    pub fn parse(path: &Path, text: &str) -> Result<Self, InputError> {
        let f: SceneFile = read_yaml(path, text)?;
        let mut obstacles = Vec::new();
        for (i, o) in f.world.collision_objects.iter().enumerate() {
            let at = |field: &str| format!("world.collision_objects[{i}].{field}");
            if !o.meshes.is_empty() {
                return Err(InputError::new(
                    path,
                    at("meshes"),
                    format!("object `{}`: mesh collision objects are not supported (box, sphere, cylinder)", o.id),
                ));
            }
            if !o.planes.is_empty() {
                return Err(InputError::new(path, at("planes"), format!("object `{}`: planes are not supported (box, sphere, cylinder)", o.id)));
            }
            if o.primitive_poses.len() != o.primitives.len() {
                return Err(InputError::new(path, at("primitive_poses"), format!("{} poses for {} primitives", o.primitive_poses.len(), o.primitives.len())));
            }
            let base = o.pose.as_ref().map_or(Isometry3::identity(), isometry);
            for (j, (p, pose)) in o.primitives.iter().zip(&o.primitive_poses).enumerate() {
                let field = format!("world.collision_objects[{i}].primitives[{j}]");
                let q = pose.orientation;
                let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
                let unit = norm.is_finite() && (norm - 1.0).abs() < 1e-3;
                if !unit || pose.position.iter().any(|v| !v.is_finite()) {
                    return Err(InputError::new(
                        path,
                        at(&format!("primitive_poses[{j}]")),
                        format!("a finite position and a unit quaternion, got |q| = {norm}"),
                    ));
                }
                let dims = |n: usize| -> Result<&[f64], InputError> {
                    if p.dimensions.len() == n && p.dimensions.iter().all(|d| d.is_finite() && *d > 0.0) {
                        Ok(&p.dimensions)
                    } else {
                        Err(InputError::new(path, format!("{field}.dimensions"), format!("a {} needs {n} positive dimensions, got {:?}", p.kind, p.dimensions)))
                    }
                };
                let shape = match p.kind.to_ascii_lowercase().as_str() {
                    "box" => {
                        let d = dims(3)?;
                        Solid::Cuboid { half: [d[0] / 2.0, d[1] / 2.0, d[2] / 2.0] }
                    }
                    "sphere" => Solid::Sphere { radius: dims(1)?[0] },
                    // MoveIt's order: height, then radius.
                    "cylinder" => {
                        let d = dims(2)?;
                        Solid::Cylinder { radius: d[1], length: d[0] }
                    }
                    other => {
                        return Err(InputError::new(path, format!("{field}.type"), format!("`{other}` primitives are not supported (box, sphere, cylinder)")))
                    }
                };
                obstacles.push(Obstacle { id: o.id.clone(), pose: base * isometry(pose), shape });
            }
        }
        let mut allowed = Vec::new();
        if let Some(acm) = &f.allowed_collision_matrix {
            let n = acm.entry_names.len();
            if acm.entry_values.len() != n || acm.entry_values.iter().any(|r| r.len() != n) {
                return Err(InputError::new(path, "allowed_collision_matrix.entry_values", format!("a {n} × {n} matrix for {n} entry names")));
            }
            for i in 0..n {
                for j in i + 1..n {
                    if acm.entry_values[i][j] != acm.entry_values[j][i] {
                        return Err(InputError::new(path, format!("allowed_collision_matrix.entry_values[{i}][{j}]"), "the matrix is not symmetric"));
                    }
                    if acm.entry_values[i][j] {
                        allowed.push((acm.entry_names[i].clone(), acm.entry_names[j].clone()));
                    }
                }
            }
        }
        Ok(Self { name: f.name, obstacles, allowed })
    }
}

impl MotionRequest {
    /// Reads the motion plan request at `path`.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let text = read_input(path, "a motion plan request")?;
        Self::parse(path, &text)
    }

    /// [`Self::load`] of a file's text (`path` names it in errors).
    pub fn parse(path: &Path, text: &str) -> Result<Self, InputError> {
        let f: RequestFile = read_yaml(path, text)?;
        let js = &f.start_state.joint_state;
        if js.name.len() != js.position.len() {
            return Err(InputError::new(
                path,
                "start_state.joint_state.position",
                format!("{} positions for {} joint names", js.position.len(), js.name.len()),
            ));
        }
        if let Some(v) = js.position.iter().find(|v| !v.is_finite()) {
            return Err(InputError::new(path, "start_state.joint_state.position", format!("must be finite, got {v}")));
        }
        let start: BTreeMap<String, f64> = js.name.iter().cloned().zip(js.position.iter().copied()).collect();
        let Some(first) = f.goal_constraints.first() else {
            return Err(InputError::new(path, "goal_constraints", "no goal"));
        };
        if !first.position_constraints.is_empty() || !first.orientation_constraints.is_empty() {
            return Err(InputError::new(path, "goal_constraints[0].position_constraints", "pose goals are not supported here: give joint constraints"));
        }
        if first.joint_constraints.is_empty() {
            return Err(InputError::new(path, "goal_constraints[0].joint_constraints", "no joint constraint"));
        }
        let mut goal = BTreeMap::new();
        for (i, c) in first.joint_constraints.iter().enumerate() {
            if !c.position.is_finite() {
                return Err(InputError::new(
                    path,
                    format!("goal_constraints[0].joint_constraints[{i}].position"),
                    format!("must be finite, got {}", c.position),
                ));
            }
            if goal.insert(c.joint_name.clone(), c.position).is_some() {
                return Err(InputError::new(
                    path,
                    format!("goal_constraints[0].joint_constraints[{i}].joint_name"),
                    format!("joint `{}` constrained twice", c.joint_name),
                ));
            }
        }
        Ok(Self { group: f.group_name, start, goal })
    }
}
