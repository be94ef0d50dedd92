//! MoveIt's planning problems as YAML: `moveit_msgs/PlanningScene` and
//! `moveit_msgs/MotionPlanRequest`, as MotionBenchMaker stores them (and as
//! `rostopic echo` prints them), read with serde (`serde_yaml_ng`) into
//! typed values that do not depend on a robot model.
//!
//! - [`PlanningScene`]: the world's obstacles as solids in the planning
//!   frame, each with a name (box, cylinder, sphere); the allowed collision
//!   matrix; the fixed frames; the robot model's name.
//! - [`MotionPlanRequest`] (in `request.rs`): the start joints by name, the
//!   goals (a joint goal, or a pose goal from a position and an orientation
//!   constraint), the planner settings.
//!
//! Turning these into a core scene for a robot model is the caller's step:
//! [`MotionPlanRequest::resolve`] takes the model's joints (names and
//! limits) and [`PlanningScene::exempt_capsules`] the link of each of the
//! model's capsules. The format is described in `docs/moveit.md`.
//!
//! # What is read, and what is refused
//!
//! Every field of the two messages is known; any other key is an error.
//! What urplan does not support is an error that names the element, never
//! silently dropped: mesh and plane objects, cones, ROS 2 prisms, octomaps,
//! attached objects, multi-DOF joints, link padding other than 0 and link
//! scale other than 1, scene diffs (`is_diff`, operations other than ADD),
//! path and trajectory constraints, reference trajectories, visibility
//! constraints, Cartesian speed limits, a moving start, frames other than
//! the planning frame and the fixed frames. Ignored because they cannot
//! change a path: headers' stamps, object colours and types, subframes,
//! constraint weights, joint efforts, the workspace bounds (a mobile base's).
//!
//! Values are checked: dimensions finite and `>= 0` (a box's full edge
//! lengths; a cylinder's `[height, radius]`, axis along its local z; a
//! sphere's `[radius]`), quaternions `[x, y, z, w]` of norm 1 within
//! [`QUATERNION_TOLERANCE`] (normalised; beyond it refused, naming the
//! object), every position finite as `f32`. Files are capped at
//! [`MAX_FILE_BYTES`](crate::MAX_FILE_BYTES).

mod acm;
mod msg;
mod pose;
mod request;

pub use acm::CollisionMatrix;
pub use pose::{Pose, QUATERNION_TOLERANCE};
pub use request::{
    FIXED_JOINT_TOLERANCE, Goal, GoalSpec, JointGoal, JointLimit, MotionPlanRequest, NamedJoint,
    PoseGoal, Resolved, RobotJoints,
};

use msg::{PlanningSceneMsg, PoseMsg, Primitive, PrimitiveType, is_empty};
use serde_yaml_ng::Value;

use crate::Error;

/// The shape of a solid, in its own frame, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A box centred on its frame's origin: full edge lengths along x, y, z.
    Box {
        /// Full edge lengths, metres (`>= 0`).
        size: [f64; 3],
    },
    /// A solid cylinder centred on its frame's origin, its axis along z.
    Cylinder {
        /// Length along the axis, metres (`>= 0`).
        height: f64,
        /// Radius, metres (`>= 0`).
        radius: f64,
    },
    /// A ball centred on its frame's origin.
    Sphere {
        /// Radius, metres (`>= 0`).
        radius: f64,
    },
}

/// One primitive of a world collision object, in the planning frame.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldSolid {
    /// The collision object's `id` (what the allowed collision matrix names).
    pub object: String,
    /// The solid's name in reports: the `id`, or `id[k]` for primitive `k`
    /// of an object with several.
    pub name: String,
    /// Its shape.
    pub shape: Shape,
    /// Its frame in the planning frame (header frame ∘ object pose ∘ primitive pose).
    pub pose: Pose,
}

/// A `moveit_msgs/PlanningScene`, read and checked (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct PlanningScene {
    /// The scene's `name` (often empty).
    pub name: String,
    /// `robot_model_name`: the robot the scene was made for.
    pub robot_model_name: String,
    /// The world's solids, object by object, primitive by primitive.
    pub solids: Vec<WorldSolid>,
    /// The allowed collision matrix.
    pub acm: CollisionMatrix,
    /// `fixed_frame_transforms`: each frame's pose in the planning frame.
    pub frames: Vec<(String, Pose)>,
    /// `robot_state.joint_state`: the scene's robot state by joint name
    /// (the request's start state is the start; this is kept for reports).
    pub robot_state: Vec<NamedJoint>,
}

/// The messages [`parse`](PlanningScene::parse) tells apart by their keys.
const SCENE: &str = "moveit_msgs/PlanningScene";
const REQUEST: &str = "moveit_msgs/MotionPlanRequest";
const TRAJECTORY: &str = "moveit_msgs/RobotTrajectory";

/// Which message a YAML map looks like, from keys only one of them has.
fn message_kind(v: &Value) -> Option<&'static str> {
    let m = v.as_mapping()?;
    let has = |keys: &[&str]| keys.iter().any(|k| m.contains_key(*k));
    if has(&[
        "world",
        "robot_model_name",
        "allowed_collision_matrix",
        "fixed_frame_transforms",
    ]) {
        Some(SCENE)
    } else if has(&[
        "goal_constraints",
        "start_state",
        "workspace_parameters",
        "group_name",
    ]) {
        Some(REQUEST)
    } else if has(&["joint_trajectory", "multi_dof_joint_trajectory"]) {
        Some(TRAJECTORY)
    } else {
        None
    }
}

/// Parses YAML text as message `T`, after checking it is a map and not
/// (by its keys) another message than `expected`.
pub(crate) fn from_yaml<T: serde::de::DeserializeOwned>(
    text: &str,
    expected: &'static str,
) -> Result<T, Error> {
    if text.len() as u64 > crate::MAX_FILE_BYTES {
        return Err(Error::TooLarge {
            limit: crate::MAX_FILE_BYTES,
        });
    }
    let yaml = |e: serde_yaml_ng::Error| Error::Yaml {
        message: e.to_string(),
    };
    let v: Value = serde_yaml_ng::from_str(text).map_err(yaml)?;
    if !v.is_mapping() {
        return Err(Error::field(
            "",
            format!("expected a {expected} (a YAML map), found {}", kind_of(&v)),
        ));
    }
    if let Some(found) = message_kind(&v)
        && found != expected
    {
        return Err(Error::WrongMessage { expected, found });
    }
    serde_yaml_ng::from_str(text).map_err(yaml)
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "nothing",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Sequence(_) => "a list",
        Value::Mapping(_) => "a map",
        Value::Tagged(_) => "a tagged value",
    }
}

/// `Err(field: message)` when `v` holds anything (see `msg::is_empty`).
pub(crate) fn refuse_content(v: &Value, field: &str, message: &str) -> Result<(), Error> {
    if is_empty(v) {
        Ok(())
    } else {
        Err(Error::field(field, message))
    }
}

/// A finite number, as `f32` too (what core computes in).
pub(crate) fn finite(x: f64, field: impl FnOnce() -> String) -> Result<f64, Error> {
    if x.is_finite() && (x as f32).is_finite() {
        Ok(x)
    } else {
        Err(Error::field(
            field(),
            format!("{x} is not a finite 32-bit number"),
        ))
    }
}

/// A pose message checked: finite position, quaternion normalised within
/// [`QUATERNION_TOLERANCE`]. `at` names the pose, `whose` the object.
pub(crate) fn pose_of(p: &PoseMsg, at: &str, whose: &str) -> Result<Pose, Error> {
    let mut position = [0.0; 3];
    for (k, (o, &x)) in position.iter_mut().zip(p.position.0.iter()).enumerate() {
        *o = finite(x, || format!("{at}.position[{k}]"))?;
    }
    Ok(Pose {
        position,
        orientation: quaternion(p.orientation.0, &format!("{at}.orientation"), whose)?,
    })
}

pub(crate) fn quaternion(q: [f64; 4], at: &str, whose: &str) -> Result<[f64; 4], Error> {
    pose::unit_quaternion(q).map_err(|n| {
        Error::field(
            at,
            format!("norm {n} is not 1 within {QUATERNION_TOLERANCE}: not a rotation{whose}"),
        )
    })
}

/// A primitive's shape, its dimensions checked. `whose` names the object
/// for messages (` (object 'Can1')`).
pub(crate) fn shape_of(p: &Primitive, at: &str, whose: &str) -> Result<Shape, Error> {
    refuse_content(
        &p.polygon,
        &format!("{at}.polygon"),
        &format!("prism primitives are not supported{whose}"),
    )?;
    let (want, names) = match p.kind {
        PrimitiveType::Box => (3, "[x, y, z]"),
        PrimitiveType::Cylinder => (2, "[height, radius]"),
        PrimitiveType::Sphere => (1, "[radius]"),
        PrimitiveType::Cone => {
            return Err(Error::field(
                format!("{at}.type"),
                format!("cones are not supported (box, cylinder and sphere are){whose}"),
            ));
        }
    };
    if p.dimensions.len() != want {
        return Err(Error::field(
            format!("{at}.dimensions"),
            format!(
                "expected {want} numbers {names}, got {}{whose}",
                p.dimensions.len()
            ),
        ));
    }
    let mut d = [0.0; 3];
    for (k, &x) in p.dimensions.iter().enumerate() {
        let x = finite(x, || format!("{at}.dimensions[{k}]"))?;
        if x < 0.0 {
            return Err(Error::field(
                format!("{at}.dimensions[{k}]"),
                format!("{x} m is negative{whose}"),
            ));
        }
        d[k] = x;
    }
    Ok(match p.kind {
        PrimitiveType::Box => Shape::Box { size: d },
        PrimitiveType::Cylinder => Shape::Cylinder {
            height: d[0],
            radius: d[1],
        },
        _ => Shape::Sphere { radius: d[0] },
    })
}

impl PlanningScene {
    /// Parses and checks the YAML text of a `moveit_msgs/PlanningScene`.
    /// Frames: an empty `frame_id` is the planning frame; so is any frame
    /// of `fixed_frame_transforms` (at its transform).
    pub fn parse(text: &str) -> Result<Self, Error> {
        Self::parse_in(text, None)
    }

    /// [`parse`](Self::parse), with `planning_frame` (the robot model's root
    /// link, MoveIt's planning frame) also accepted as a `frame_id`.
    pub fn parse_in(text: &str, planning_frame: Option<&str>) -> Result<Self, Error> {
        let m: PlanningSceneMsg = from_yaml(text, SCENE)?;
        build(m, planning_frame)
    }

    /// Reads (at most [`MAX_FILE_BYTES`](crate::MAX_FILE_BYTES)), parses and checks a file.
    pub fn read(path: &std::path::Path) -> Result<Self, Error> {
        Self::parse(&crate::read_text(path)?)
    }

    /// The pose of frame `name` in the planning frame: identity for `""`
    /// (and `planning_frame`), a fixed frame's transform, or `None`.
    pub fn frame(&self, name: &str, planning_frame: Option<&str>) -> Option<Pose> {
        if name.is_empty() || Some(name) == planning_frame {
            return Some(Pose::IDENTITY);
        }
        self.frames.iter().find(|f| f.0 == name).map(|f| f.1)
    }

    /// `Ok` when `robot_model_name` is `robot` (or empty, as a scene made
    /// by hand may leave it); otherwise an error naming both.
    pub fn check_robot(&self, robot: &str) -> Result<(), Error> {
        if self.robot_model_name.is_empty() || self.robot_model_name == robot {
            Ok(())
        } else {
            Err(Error::field(
                "robot_model_name",
                format!(
                    "the scene is for '{}', not for the robot '{robot}'",
                    self.robot_model_name
                ),
            ))
        }
    }

    /// Per solid (in [`solids`](Self::solids) order), the indices into
    /// `capsule_links` (the robot link of each of the model's capsules)
    /// whose link the allowed collision matrix lets touch the solid's
    /// object: those (capsule, solid) pairs are not checked, as MoveIt
    /// does not check them. Robot–robot entries are not used here (urplan's
    /// self-collision pairs are the model's own).
    pub fn exempt_capsules(&self, capsule_links: &[&str]) -> Vec<Vec<usize>> {
        self.solids
            .iter()
            .map(|s| {
                (0..capsule_links.len())
                    .filter(|&c| self.acm.allowed(capsule_links[c], &s.object))
                    .collect()
            })
            .collect()
    }

    /// The matrix's allowed pairs of a name that is not a world object
    /// (a robot link) with one that is: `(link, object)`.
    pub fn allowed_touches(&self) -> Vec<(&str, &str)> {
        self.acm
            .allowed_entries()
            .into_iter()
            .filter_map(|(a, b)| match (self.is_object(a), self.is_object(b)) {
                (false, true) => Some((a, b)),
                (true, false) => Some((b, a)),
                _ => None,
            })
            .collect()
    }

    /// The matrix's allowed pairs of two names that are not world objects
    /// (robot–robot): read, reported, not applied (see [`exempt_capsules`](Self::exempt_capsules)).
    pub fn allowed_robot_pairs(&self) -> Vec<(&str, &str)> {
        self.acm
            .allowed_entries()
            .into_iter()
            .filter(|(a, b)| !self.is_object(a) && !self.is_object(b))
            .collect()
    }

    fn is_object(&self, name: &str) -> bool {
        self.solids.iter().any(|s| s.object == name)
    }
}

fn build(m: PlanningSceneMsg, planning_frame: Option<&str>) -> Result<PlanningScene, Error> {
    if m.is_diff {
        return Err(Error::field(
            "is_diff",
            "a scene diff (is_diff: true) needs the scene it applies to: not supported",
        ));
    }
    let robot_state = request::named_joints(&m.robot_state, "robot_state", false)?;
    for (i, lp) in m.link_padding.iter().enumerate() {
        if lp.padding != 0.0 {
            return Err(Error::field(
                format!("link_padding[{i}]"),
                format!(
                    "padding {} m on '{}' not supported (the margin applies to every link)",
                    lp.padding, lp.link_name
                ),
            ));
        }
    }
    for (i, ls) in m.link_scale.iter().enumerate() {
        if ls.scale != 1.0 {
            return Err(Error::field(
                format!("link_scale[{i}]"),
                format!("scale {} on '{}' not supported", ls.scale, ls.link_name),
            ));
        }
    }
    let mut frames: Vec<(String, Pose)> = Vec::new();
    for (i, t) in m.fixed_frame_transforms.iter().enumerate() {
        let at = format!("fixed_frame_transforms[{i}]");
        if t.child_frame_id.is_empty() {
            return Err(Error::field(format!("{at}.child_frame_id"), "empty"));
        }
        if frames.iter().any(|f| f.0 == t.child_frame_id) {
            return Err(Error::field(
                format!("{at}.child_frame_id"),
                format!("'{}' is given twice", t.child_frame_id),
            ));
        }
        let parent = resolve(&t.header.frame_id, &frames, planning_frame)
            .ok_or_else(|| unknown_frame(&format!("{at}.header.frame_id"), &t.header.frame_id))?;
        let local = pose_of(
            &PoseMsg {
                position: t.transform.translation,
                orientation: t.transform.rotation,
            },
            &format!("{at}.transform"),
            &format!(" (frame '{}')", t.child_frame_id),
        )?;
        frames.push((t.child_frame_id.clone(), parent.compose(&local)));
    }
    refuse_octomap(&m.world.octomap)?;
    let mut solids = Vec::new();
    for (i, o) in m.world.collision_objects.iter().enumerate() {
        let at = format!("world.collision_objects[{i}]");
        if o.id.is_empty() {
            return Err(Error::field(format!("{at}.id"), "empty"));
        }
        let whose = format!(" (object '{}')", o.id);
        if solids.iter().any(|s: &WorldSolid| s.object == o.id) {
            return Err(Error::field(
                format!("{at}.id"),
                format!("'{}' is given twice", o.id),
            ));
        }
        match &o.operation {
            Value::Null => {}
            Value::Number(n) if n.as_u64() == Some(0) => {}
            Value::String(s) if s.eq_ignore_ascii_case("add") => {}
            v => {
                return Err(Error::field(
                    format!("{at}.operation"),
                    format!(
                        "{} not supported: only ADD (0), a diff needs the scene it applies to{whose}",
                        serde_yaml_ng::to_string(v).unwrap_or_default().trim()
                    ),
                ));
            }
        }
        for (field, v, what) in [
            ("meshes", &o.meshes, "mesh objects"),
            ("mesh_poses", &o.mesh_poses, "mesh objects"),
            ("planes", &o.planes, "plane objects"),
            ("plane_poses", &o.plane_poses, "plane objects"),
        ] {
            refuse_content(
                v,
                &format!("{at}.{field}"),
                &format!(
                    "{what} are not supported (box, cylinder and sphere primitives are){whose}"
                ),
            )?;
        }
        if o.primitives.is_empty() {
            return Err(Error::field(
                format!("{at}.primitives"),
                format!("empty: an object with no shape{whose}"),
            ));
        }
        if o.primitive_poses.len() != o.primitives.len() {
            return Err(Error::field(
                format!("{at}.primitive_poses"),
                format!(
                    "{} poses for {} primitives{whose}",
                    o.primitive_poses.len(),
                    o.primitives.len()
                ),
            ));
        }
        let header = resolve(&o.header.frame_id, &frames, planning_frame)
            .ok_or_else(|| unknown_frame(&format!("{at}.header.frame_id"), &o.header.frame_id))?;
        let object = match &o.pose {
            Some(p) => header.compose(&pose_of(p, &format!("{at}.pose"), &whose)?),
            None => header,
        };
        let several = o.primitives.len() > 1;
        for (k, (p, pp)) in o.primitives.iter().zip(&o.primitive_poses).enumerate() {
            let shape = shape_of(p, &format!("{at}.primitives[{k}]"), &whose)?;
            let local = pose_of(pp, &format!("{at}.primitive_poses[{k}]"), &whose)?;
            let pose = object.compose(&local);
            for (c, &x) in pose.position.iter().enumerate() {
                finite(x, || {
                    format!("{at}.primitive_poses[{k}].position[{c}] (in the world)")
                })?;
            }
            solids.push(WorldSolid {
                object: o.id.clone(),
                name: if several {
                    format!("{}[{k}]", o.id)
                } else {
                    o.id.clone()
                },
                shape,
                pose,
            });
        }
    }
    Ok(PlanningScene {
        name: m.name,
        robot_model_name: m.robot_model_name,
        solids,
        acm: CollisionMatrix::from_msg(m.allowed_collision_matrix)?,
        frames,
        robot_state,
    })
}

/// An octomap with occupied cells is refused; an empty one (as MoveIt
/// writes it for a scene without one) is fine.
fn refuse_octomap(v: &Value) -> Result<(), Error> {
    let data = v
        .get("octomap")
        .and_then(|o| o.get("data"))
        .and_then(Value::as_sequence);
    let present = match data {
        Some(d) => !d.is_empty(),
        None => !is_empty(v),
    };
    if present {
        return Err(Error::field(
            "world.octomap",
            "octomaps are not supported (box, cylinder and sphere primitives are)",
        ));
    }
    Ok(())
}

pub(crate) fn resolve(
    frame: &str,
    frames: &[(String, Pose)],
    planning_frame: Option<&str>,
) -> Option<Pose> {
    if frame.is_empty() || Some(frame) == planning_frame {
        return Some(Pose::IDENTITY);
    }
    frames.iter().find(|f| f.0 == frame).map(|f| f.1)
}

fn unknown_frame(at: &str, frame: &str) -> Error {
    Error::field(
        at,
        format!(
            "frame '{frame}' is neither the planning frame nor one of fixed_frame_transforms (frames on the robot are not supported)"
        ),
    )
}

#[cfg(test)]
mod tests;
