//! Scene files: the JSON format of `core/data/scenes/*.json` (defined,
//! parsed and checked by `urplan_scene::SceneFile`, the same parser core's
//! build script compiles the built-in scenes with), turned into a core
//! [`Scene`] plus the start and goal of the planning problem.
//!
//! Files are read with a cap of [`urplan_scene::MAX_FILE_BYTES`] (1 MiB).
//! On top of the format's own checks, this module checks what needs the
//! robot: `start_q` and `goal_q` within the UR3 limits, `goal_rotation`,
//! `robot_base_rotation` and every oriented box's `rotation` rotations (by
//! `urplan_core::kinematics::check_rotation`, the one check), the obstacle
//! capacity [`MAX_BOXES`] (all obstacles together), name lengths, and
//! every cylinder's `rotation`.
//!
//! The robot base is placed with its rotation (`robot_base_rotation`), so
//! FK in the world, goal poses and the floor check follow it. A file with
//! `goal_q` and no goal pose gets the pose by FK of `goal_q` in the world.
//!
//! The built-in names `exp1`, `exp2`, `exp3` resolve to the scenes compiled
//! into `urplan_core::scenes` (the same files, without their `notes`).

use core::fmt;
use std::path::Path;

use serde_json::Value;
use urplan_core::collision::{NAME_LEN, Scene, SceneError as CoreSceneError, world_frames};
use urplan_core::kinematics::{
    Joints, LimitError, RotationError, UR3, check_rotation, pose_from_parts,
};
use urplan_core::scenes::{self, SceneSpec};
use urplan_scene::{BoxShape, SceneFile};

/// Most obstacles (all kinds together) a scene file may hold.
pub const MAX_BOXES: usize = 32;

/// A scene loaded from a file or a built-in name.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    /// The scene's name (`"exp1"`, or the file's `name` or stem).
    pub name: String,
    /// Boxes, floor, robot base and margin, ready for clearance queries.
    pub scene: Scene<MAX_BOXES>,
    /// Start configuration, radians (within the UR3 limits).
    pub start_q: Joints,
    /// Goal flange position in the world frame, metres.
    pub goal_position: [f32; 3],
    /// Goal flange rotation in the world frame, row-major (a rotation within
    /// `urplan_core::kinematics::ROTATION_TOLERANCE`).
    pub goal_rotation: [[f32; 3]; 3],
    /// The file's goal configuration (`goal_q`), if it gives one (within the UR3 limits).
    pub goal_q: Option<Joints>,
    /// Goal configurations listed by the scene's author (may be empty).
    pub goal_q_candidates: Vec<Joints>,
    /// The file's `notes` object, if any (built-in scenes: `None`).
    pub notes: Option<Value>,
}

/// Why a scene could not be loaded.
#[derive(Debug)]
#[non_exhaustive]
pub enum SceneError {
    /// Neither a built-in scene's name nor an existing file.
    Unknown {
        /// The name or path given.
        name: String,
    },
    /// The file could not be read, or is not a scene file by the format's
    /// own checks (`urplan_scene`): the field and why.
    File {
        /// The file (or built-in name) it came from; `None` for text.
        origin: Option<String>,
        /// The format's error.
        error: urplan_scene::Error,
    },
    /// A well-formed scene that the robot or the scene's capacity refuses.
    Check {
        /// The file (or built-in name) it came from; `None` for text.
        origin: Option<String>,
        /// What is wrong.
        error: SceneCheck,
    },
}

/// What the robot or the capacity refuses in a scene file (see the module docs).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum SceneCheck {
    /// The base or margin (`Scene::new`), or a built-in scene (`Scene::from_spec`).
    Scene(CoreSceneError),
    /// `robot_base_rotation` is not a rotation.
    BaseRotation(RotationError),
    /// The base pose could not be set.
    BasePose(CoreSceneError),
    /// `boxes[index]` has no usable shape.
    BoxShape {
        /// Index in `boxes`.
        index: usize,
        /// The format's reason.
        reason: String,
    },
    /// `boxes[index].rotation` is not a rotation.
    BoxRotation {
        /// Index in `boxes`.
        index: usize,
        /// The box's name.
        name: String,
        /// Why.
        error: RotationError,
    },
    /// A box the scene refuses (extent, name length, capacity).
    Box {
        /// The box's name.
        name: String,
        /// Why.
        error: CoreSceneError,
    },
    /// `list[index].name` (`capsules`, `cylinders`, `spheres`) is longer than the scene stores.
    Name {
        /// The file's list.
        list: &'static str,
        /// Index in it.
        index: usize,
        /// Its length, bytes.
        bytes: usize,
    },
    /// `list[index].rotation` is not a rotation.
    ObstacleRotation {
        /// The file's list.
        list: &'static str,
        /// Index in it.
        index: usize,
        /// The obstacle's name.
        name: String,
        /// Why.
        error: RotationError,
    },
    /// An obstacle of `list` (`capsules`, `cylinders`, `spheres`) the scene refuses.
    Obstacle {
        /// The file's list.
        list: &'static str,
        /// Index in it.
        index: usize,
        /// The obstacle's name.
        name: String,
        /// Why.
        error: CoreSceneError,
    },
    /// `start_q` breaks the joint limits.
    Start(LimitError),
    /// `goal_q` breaks the joint limits.
    GoalQ(LimitError),
    /// `goal_rotation` is not a rotation.
    GoalRotation(RotationError),
    /// Neither a goal pose nor `goal_q`.
    NoGoal,
}

impl fmt::Display for SceneCheck {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneCheck::Scene(e) => write!(f, "{e}"),
            SceneCheck::BaseRotation(e) => write!(f, "robot_base_rotation: {e}"),
            SceneCheck::BasePose(e) => write!(f, "robot_base_rotation: {e}"),
            SceneCheck::BoxShape { index, reason } => write!(f, "boxes[{index}]: {reason}"),
            SceneCheck::BoxRotation { index, name, error } => {
                write!(f, "boxes[{index}].rotation: {error} ('{name}')")
            }
            SceneCheck::Box { name, error } => write!(f, "{error} ('{name}')"),
            SceneCheck::Name { list, index, bytes } => write!(
                f,
                "{list}[{index}].name: {bytes} bytes, at most {NAME_LEN} allowed"
            ),
            SceneCheck::ObstacleRotation {
                list,
                index,
                name,
                error,
            } => write!(f, "{list}[{index}].rotation: {error} ('{name}')"),
            SceneCheck::Obstacle {
                list,
                index,
                name,
                error,
            } => write!(f, "{list}[{index}]: {error} ('{name}')"),
            SceneCheck::Start(e) => write!(f, "start_q: {e}"),
            SceneCheck::GoalQ(e) => write!(f, "goal_q: {e}"),
            SceneCheck::GoalRotation(e) => write!(f, "goal_rotation: {e}"),
            SceneCheck::NoGoal => {
                f.write_str("no goal: give goal_position and goal_rotation, or goal_q")
            }
        }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneError::Unknown { name } => {
                let names: Vec<&str> = scenes::ALL.iter().map(|s| s.name).collect();
                write!(
                    f,
                    "unknown scene '{name}': not a built-in scene ({}) and no such file",
                    names.join(", ")
                )
            }
            SceneError::File { origin, error } => match origin {
                Some(o) => write!(f, "{o}: {error}"),
                None => write!(f, "{error}"),
            },
            SceneError::Check { origin, error } => match origin {
                Some(o) => write!(f, "{o}: {error}"),
                None => write!(f, "{error}"),
            },
        }
    }
}

impl std::error::Error for SceneError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SceneError::File { error, .. } => Some(error),
            _ => None,
        }
    }
}

impl SceneError {
    /// The same error, said to come from `origin` (a file or a built-in name).
    fn with_origin(self, origin: &str) -> Self {
        match self {
            SceneError::File { error, .. } => SceneError::File {
                origin: Some(origin.into()),
                error,
            },
            SceneError::Check { error, .. } => SceneError::Check {
                origin: Some(origin.into()),
                error,
            },
            other => other,
        }
    }
}

impl From<SceneCheck> for SceneError {
    fn from(error: SceneCheck) -> Self {
        SceneError::Check {
            origin: None,
            error,
        }
    }
}

/// Loads a built-in scene (`exp1`, `exp2`, `exp3`) or a scene file.
pub fn load(name_or_path: &str) -> Result<LoadedScene, SceneError> {
    if let Some(spec) = scenes::by_name(name_or_path) {
        return from_spec(spec);
    }
    let path = Path::new(name_or_path);
    if !path.exists() {
        return Err(SceneError::Unknown {
            name: name_or_path.into(),
        });
    }
    let text = urplan_scene::read_text(path).map_err(|error| SceneError::File {
        origin: Some(name_or_path.into()),
        error,
    })?;
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(name_or_path);
    parse(&text, stem).map_err(|e| e.with_origin(name_or_path))
}

/// A built-in scene as a [`LoadedScene`].
pub fn from_spec(spec: &SceneSpec) -> Result<LoadedScene, SceneError> {
    let scene = Scene::from_spec(spec).map_err(|e| SceneError::Check {
        origin: Some(spec.name.into()),
        error: SceneCheck::Scene(e),
    })?;
    Ok(LoadedScene {
        name: spec.name.to_string(),
        scene,
        start_q: spec.start_q,
        goal_position: spec.goal_position,
        goal_rotation: spec.goal_rotation,
        goal_q: None,
        goal_q_candidates: spec.goal_q_candidates.to_vec(),
        notes: None,
    })
}

/// Parses the text of a scene file; `default_name` names it when it has no
/// `name`. Errors name the field (`boxes[2].min[1]: ...`), not the file.
pub fn parse(text: &str, default_name: &str) -> Result<LoadedScene, SceneError> {
    let file = SceneFile::parse(text).map_err(|error| SceneError::File {
        origin: None,
        error,
    })?;
    from_file(file, default_name)
}

/// A parsed scene file as a [`LoadedScene`], with the checks that need the
/// robot (see the module docs).
pub fn from_file(file: SceneFile, default_name: &str) -> Result<LoadedScene, SceneError> {
    let mut scene: Scene<MAX_BOXES> =
        Scene::new(file.robot_base, file.margin).map_err(SceneCheck::Scene)?;
    check_rotation(&file.robot_base_rotation).map_err(SceneCheck::BaseRotation)?;
    if file.robot_base_rotation != urplan_scene::IDENTITY {
        scene
            .set_base_pose(&pose_from_parts(file.robot_base, file.robot_base_rotation))
            .map_err(SceneCheck::BasePose)?;
    }
    for (index, b) in file.boxes.iter().enumerate() {
        // The format checked that the shape is one of the two (validate).
        let shape = b
            .shape()
            .map_err(|reason| SceneCheck::BoxShape { index, reason })?;
        match shape {
            BoxShape::Aligned { min, max } => scene.add_box(&b.name, min, max),
            BoxShape::Oriented {
                center,
                size,
                rotation,
            } => {
                check_rotation(&rotation).map_err(|error| SceneCheck::BoxRotation {
                    index,
                    name: b.name.clone(),
                    error,
                })?;
                scene.add_oriented_box(&b.name, center, size, &rotation)
            }
        }
        .map_err(|error| SceneCheck::Box {
            name: b.name.clone(),
            error,
        })?;
    }
    for (index, c) in file.capsules.iter().enumerate() {
        name_fits(&c.name, "capsules", index)?;
        scene
            .add_capsule(&c.name, c.p, c.q, c.radius)
            .map_err(|error| SceneCheck::Obstacle {
                list: "capsules",
                index,
                name: c.name.clone(),
                error,
            })?;
    }
    for (index, c) in file.cylinders.iter().enumerate() {
        name_fits(&c.name, "cylinders", index)?;
        check_rotation(&c.rotation).map_err(|error| SceneCheck::ObstacleRotation {
            list: "cylinders",
            index,
            name: c.name.clone(),
            error,
        })?;
        scene
            .add_cylinder(&c.name, c.center, c.height, c.radius, &c.rotation)
            .map_err(|error| SceneCheck::Obstacle {
                list: "cylinders",
                index,
                name: c.name.clone(),
                error,
            })?;
    }
    for (index, c) in file.spheres.iter().enumerate() {
        name_fits(&c.name, "spheres", index)?;
        scene
            .add_sphere(&c.name, c.center, c.radius)
            .map_err(|error| SceneCheck::Obstacle {
                list: "spheres",
                index,
                name: c.name.clone(),
                error,
            })?;
    }
    UR3.limits.check(&file.start_q).map_err(SceneCheck::Start)?;
    if let Some(q) = &file.goal_q {
        UR3.limits.check(q).map_err(SceneCheck::GoalQ)?;
    }
    let (goal_position, goal_rotation) = match (file.goal_position, file.goal_rotation, file.goal_q)
    {
        (Some(p), Some(r), _) => {
            check_rotation(&r).map_err(SceneCheck::GoalRotation)?;
            (p, r)
        }
        (_, _, Some(q)) => {
            let f = world_frames(&UR3.dh, scene.base(), &q)[6];
            let ax = [f.x, f.y, f.z];
            (
                f.origin.to_array(),
                [0, 1, 2].map(|i| [0, 1, 2].map(|j| ax[j].get(i))),
            )
        }
        // `SceneFile::validate` refuses a file with neither.
        _ => return Err(SceneCheck::NoGoal.into()),
    };
    Ok(LoadedScene {
        name: file.name.unwrap_or_else(|| default_name.to_string()),
        scene,
        start_q: file.start_q,
        goal_position,
        goal_rotation,
        goal_q: file.goal_q,
        goal_q_candidates: file.goal_q_candidates,
        notes: file.notes,
    })
}

fn name_fits(name: &str, list: &'static str, index: usize) -> Result<(), SceneCheck> {
    if name.len() > NAME_LEN {
        return Err(SceneCheck::Name {
            list,
            index,
            bytes: name.len(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use urplan_core::collision::Obstacle;

    fn data(name: &str) -> String {
        format!(
            "{}/../core/data/scenes/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        )
    }

    const MINIMAL: &str = r#"{"robot_base":[0,0,0.4],"margin":0.01,
        "boxes":[{"name":"b","min":[0.3,-0.1,0],"max":[0.4,0.1,0.5]}],
        "start_q":[0,-1.57,0,-1.57,0,0],"goal_position":[0.3,0,0.5],
        "goal_rotation":[[1,0,0],[0,1,0],[0,0,1]]}"#;

    #[test]
    fn built_in_and_file_agree() {
        for name in ["exp1", "exp2", "exp3"] {
            let built = load(name).unwrap();
            let file = load(&data(name)).unwrap();
            assert_eq!(built.name, file.name);
            assert_eq!(built.start_q, file.start_q);
            assert_eq!(built.goal_q_candidates, file.goal_q_candidates);
            assert_eq!(built.scene.box_count(), file.scene.box_count());
            assert_eq!(
                built.scene.clearance(&built.start_q),
                file.scene.clearance(&file.start_q)
            );
            assert!(file.notes.is_some() && built.notes.is_none());
        }
    }

    #[test]
    fn minimal_file_parses() {
        let s = parse(MINIMAL, "mini").unwrap();
        assert_eq!(s.name, "mini");
        assert_eq!(s.scene.box_name(0), Some("b"));
        assert!(s.goal_q_candidates.is_empty());
    }

    /// Cylinders and spheres enter the core scene after the boxes and
    /// capsules, in file order, as the solids the file describes.
    #[test]
    fn cylinders_and_spheres_enter_the_scene() {
        use urplan_core::collision::Solid;
        use urplan_core::geometry::Vec3;
        let text = MINIMAL.replace(
            "\"margin\"",
            r#""capsules":[{"name":"pipe","p":[0,0.5,0],"q":[0,0.5,1],"radius":0.02}],
               "cylinders":[{"name":"can","center":[0.35,0,0.56],"height":0.12,"radius":0.03},
                 {"name":"log","center":[-0.4,0,0.1],"height":0.6,"radius":0.1,
                  "rotation":[[0,0,1],[0,1,0],[-1,0,0]]}],
               "spheres":[{"name":"ball","center":[0,-0.5,0.3],"radius":0.1}],"margin""#,
        );
        let s = parse(&text, "t").unwrap().scene;
        let names: Vec<&str> = (0..s.box_count()).filter_map(|i| s.box_name(i)).collect();
        assert_eq!(names, ["b", "pipe", "can", "log", "ball"]);
        let Some(Solid::Cylinder(can)) = s.solid(2) else {
            panic!("can is not a cylinder")
        };
        assert_eq!((can.half_height, can.radius), (0.06, 0.03));
        assert_eq!(can.axes[2], Vec3::new(0.0, 0.0, 1.0));
        // The log lies along x: its axis is the rotation's third column.
        let Some(Solid::Cylinder(log)) = s.solid(3) else {
            panic!("log is not a cylinder")
        };
        assert_eq!(log.axes[2], Vec3::new(1.0, 0.0, 0.0));
        assert!(
            (s.solid(3)
                .unwrap()
                .signed_distance_to_point(Vec3::new(0.1, 0.0, 0.1))
                - 0.2)
                .abs()
                < 1e-6
        );
        // The ball: 0.1 from its centre is its surface.
        let ball = s.solid(4).unwrap();
        assert!(
            ball.signed_distance_to_point(Vec3::new(0.0, -0.5, 0.4))
                .abs()
                < 1e-6
        );
    }

    /// The format's own errors are `urplan_scene`'s (tested there); these are
    /// the ones that need the robot, and that both kinds reach the user.
    #[test]
    fn bad_input_names_the_field() {
        let cases: &[(&str, &str)] = &[
            ("{", "not valid JSON"),
            (
                &MINIMAL.replace("\"margin\":0.01,", ""),
                "missing field `margin`",
            ),
            (
                &MINIMAL.replace("[0.3,-0.1,0]", "[0.5,-0.1,0]"),
                "boxes[0]: min.x 0.5 > max.x 0.4 ('b')",
            ),
            (
                &MINIMAL.replace("[0.3,-0.1,0]", "[0.3,1e39,0]"),
                "boxes[0].min[1]: 1000000000000000000000000000000000000000 is not a finite",
            ),
            (
                &MINIMAL.replace(
                    "\"name\":\"b\"",
                    &format!("\"name\":\"{}\"", "n".repeat(40)),
                ),
                "boxes[0].name: 40 bytes, at most 32 allowed",
            ),
            (
                &MINIMAL.replace("[0,-1.57,0,-1.57,0,0]", "[0,-1.57,4,-1.57,0,0]"),
                "start_q: joint 3 at 4 rad is outside",
            ),
            (
                &MINIMAL.replace("[[1,0,0],[0,1,0],[0,0,1]]", "[[1,0,0],[0,1,0],[0,0,2]]"),
                "goal_rotation: not a rotation",
            ),
            (
                &MINIMAL.replace("[[1,0,0],[0,1,0],[0,0,1]]", "[[1,0,0],[0,1,0],[0,0,-1]]"),
                "goal_rotation: not a rotation",
            ),
            (
                &MINIMAL.replace("[0.3,0,0.5]", "[0.3,null,0.5]"),
                "goal_position[1]: invalid type: null",
            ),
        ];
        for (text, want) in cases {
            let e = parse(text, "t").unwrap_err().to_string();
            assert!(e.contains(want), "{e:?} does not contain {want:?}");
        }
        let many: Vec<String> = (0..=MAX_BOXES)
            .map(|i| format!(r#"{{"name":"b{i}","min":[0,0,0],"max":[1,1,1]}}"#))
            .collect();
        let text = MINIMAL.replace(
            r#"{"name":"b","min":[0.3,-0.1,0],"max":[0.4,0.1,0.5]}"#,
            &many.join(","),
        );
        assert!(
            parse(&text, "t")
                .unwrap_err()
                .to_string()
                .contains("more than 32 obstacles (all kinds together), the scene's capacity")
        );
        let with = |extra: &str| MINIMAL.replace("\"margin\"", &format!("{extra},\"margin\""));
        for (extra, want) in [
            (
                r#""cylinders":[{"name":"can","center":[0.3,0,0.1],"height":0.1,"radius":0.03,"rotation":[1,0,0,0,1,0,0,0,2]}]"#,
                "cylinders[0].rotation: not a rotation",
            ),
            (
                r#""cylinders":[{"name":"can","center":[0.3,0,0.1],"height":-0.1,"radius":0.03}]"#,
                "cylinders[0].height: -0.1 m is negative ('can')",
            ),
            (
                &format!(
                    r#""spheres":[{{"name":"{}","center":[0,0,1],"radius":0.1}}]"#,
                    "n".repeat(40)
                ),
                "spheres[0].name: 40 bytes, at most 32 allowed",
            ),
        ] {
            let e = parse(&with(extra), "t").unwrap_err().to_string();
            assert!(e.contains(want), "{e:?} does not contain {want:?}");
        }
        let e = load("no-such-scene").unwrap_err().to_string();
        assert!(
            e.contains("unknown scene 'no-such-scene'") && e.contains("exp1, exp2, exp3"),
            "{e}"
        );
    }

    /// The scene files' `notes` hold the author's clearance figures for the
    /// start and for all eight IK solutions of the goal. They are the raw
    /// signed distance (NOT minus the margin; `valid` there means
    /// `clearance >= margin`), so ours plus the margin must match them, with
    /// the same worst pair.
    #[test]
    fn clearance_matches_the_scene_authors_figures() {
        for name in ["exp1", "exp2", "exp3"] {
            let s = load(&data(name)).unwrap();
            let notes = s.notes.as_ref().unwrap();
            let margin = s.scene.margin();
            let mut checks: Vec<(Joints, f64, Vec<String>, Option<bool>)> = Vec::new();
            let pair = |v: &Value| -> Vec<String> {
                v.as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_str().unwrap().to_string())
                    .collect()
            };
            checks.push((
                s.start_q,
                notes["start_clearance"].as_f64().unwrap(),
                pair(&notes["start_worst_pair"]),
                None,
            ));
            for sol in notes["ik_solutions"].as_array().unwrap() {
                let q: Joints = serde_json::from_value(sol["q"].clone()).unwrap();
                checks.push((
                    q,
                    sol["clearance"].as_f64().unwrap(),
                    pair(&sol["worst"]),
                    sol["valid"].as_bool(),
                ));
            }
            assert_eq!(checks.len(), 9);
            for (q, want, worst, valid) in checks {
                let c = s.scene.clearance(&q);
                let got = (c.distance + margin) as f64;
                assert!(
                    (got - want).abs() < 1e-4,
                    "{name} {q:?}: ours {got} (+margin) vs reference {want}"
                );
                let ours = [
                    s.scene.capsule_name(c.capsule).unwrap().to_string(),
                    s.scene.obstacle_name(c.obstacle).to_string(),
                ];
                assert_eq!(ours.to_vec(), worst, "{name} {q:?}");
                if let Some(v) = valid {
                    assert_eq!(s.scene.is_valid(&q), v, "{name} {q:?} validity");
                }
                assert!(!matches!(c.obstacle, Obstacle::InvalidJoint(_)));
            }
        }
    }
}
