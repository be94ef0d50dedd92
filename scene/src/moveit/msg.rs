//! The `moveit_msgs` messages as serde reads them from YAML: every field
//! the messages define (so that a misspelt key is an error, not ignored),
//! numbers as `f64`, vectors and quaternions either as lists (`[x, y, z]`,
//! the MotionBenchMaker/robowflex style) or as maps (`{x: .., y: ..}`, the
//! `rostopic echo` style). Nothing here is checked beyond types: `mod.rs`
//! and `request.rs` check values and refuse what is not supported, naming
//! the element.
//!
//! Fields that urplan does not use are read as [`Value`] and are refused by
//! the checks when they hold anything (see `is_empty`), or are documented
//! as ignored where they cannot change a plan (colours, timestamps).

use serde::Deserialize;
use serde::de::{self, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde_yaml_ng::Value;
use std::fmt;

/// `std_msgs/Header`: only `frame_id` is used; `seq` and `stamp` are ignored.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Header {
    #[serde(default)]
    pub frame_id: String,
    #[serde(default)]
    #[allow(dead_code)]
    seq: IgnoredAny,
    #[serde(default)]
    #[allow(dead_code)]
    stamp: IgnoredAny,
}

/// `N` numbers, written `[a, b, ..]` or as a map with the keys `names`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Numbers<const N: usize>(pub [f64; N]);

struct NumbersVisitor<const N: usize>(&'static [&'static str; N]);

impl<'de, const N: usize> Visitor<'de> for NumbersVisitor<N> {
    type Value = Numbers<N>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "a list of {N} numbers or a map with the keys {}",
            self.0.join(", ")
        )
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut out = [0.0; N];
        for (i, o) in out.iter_mut().enumerate() {
            *o = seq
                .next_element::<f64>()?
                .ok_or_else(|| de::Error::custom(format!("expected {N} numbers, got {i}")))?;
        }
        if seq.next_element::<IgnoredAny>()?.is_some() {
            return Err(de::Error::custom(format!("expected {N} numbers, got more")));
        }
        Ok(Numbers(out))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut out = [None; N];
        while let Some(key) = map.next_key::<String>()? {
            let Some(i) = self.0.iter().position(|k| *k == key) else {
                return Err(de::Error::unknown_field(&key, self.0));
            };
            if out[i].is_some() {
                return Err(de::Error::custom(format!("duplicate key `{key}`")));
            }
            out[i] = Some(map.next_value::<f64>()?);
        }
        let mut v = [0.0; N];
        for (i, o) in out.iter().enumerate() {
            v[i] = o.ok_or_else(|| de::Error::missing_field(self.0[i]))?;
        }
        Ok(Numbers(v))
    }
}

const XYZ: [&str; 3] = ["x", "y", "z"];
const XYZW: [&str; 4] = ["x", "y", "z", "w"];

/// A `geometry_msgs/Point` or `Vector3`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Vec3(pub [f64; 3]);

impl<'de> Deserialize<'de> for Vec3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NumbersVisitor(&XYZ)).map(|n| Vec3(n.0))
    }
}

impl Default for Vec3 {
    fn default() -> Self {
        Vec3([0.0; 3])
    }
}

/// A `geometry_msgs/Quaternion`, `[x, y, z, w]` (not yet checked for unit length).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Quat(pub [f64; 4]);

impl<'de> Deserialize<'de> for Quat {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NumbersVisitor(&XYZW)).map(|n| Quat(n.0))
    }
}

impl Default for Quat {
    fn default() -> Self {
        Quat([0.0, 0.0, 0.0, 1.0])
    }
}

/// `geometry_msgs/Pose`.
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PoseMsg {
    #[serde(default)]
    pub position: Vec3,
    #[serde(default)]
    pub orientation: Quat,
}

/// `geometry_msgs/Transform`.
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct TransformMsg {
    #[serde(default)]
    pub translation: Vec3,
    #[serde(default)]
    pub rotation: Quat,
}

/// `geometry_msgs/TransformStamped`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct TransformStamped {
    #[serde(default)]
    pub header: Header,
    pub child_frame_id: String,
    #[serde(default)]
    pub transform: TransformMsg,
}

/// `shape_msgs/SolidPrimitive`'s `type`: a name (`box`, as MotionBenchMaker
/// writes it) or the message's code (`1` = BOX, 2 = SPHERE, 3 = CYLINDER, 4 = CONE).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PrimitiveType {
    Box,
    Sphere,
    Cylinder,
    Cone,
}

impl<'de> Deserialize<'de> for PrimitiveType {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        const NAMES: &[&str] = &["box", "sphere", "cylinder", "cone"];
        impl Visitor<'_> for V {
            type Value = PrimitiveType;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("box, sphere, cylinder, cone, or their codes 1 to 4")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Self::Value, E> {
                match s.to_ascii_lowercase().as_str() {
                    "box" => Ok(PrimitiveType::Box),
                    "sphere" => Ok(PrimitiveType::Sphere),
                    "cylinder" => Ok(PrimitiveType::Cylinder),
                    "cone" => Ok(PrimitiveType::Cone),
                    _ => Err(E::unknown_variant(s, NAMES)),
                }
            }
            fn visit_u64<E: de::Error>(self, n: u64) -> Result<Self::Value, E> {
                match n {
                    1 => Ok(PrimitiveType::Box),
                    2 => Ok(PrimitiveType::Sphere),
                    3 => Ok(PrimitiveType::Cylinder),
                    4 => Ok(PrimitiveType::Cone),
                    _ => Err(E::custom(format!(
                        "primitive type {n} is not one of 1 (box) to 4 (cone)"
                    ))),
                }
            }
            fn visit_i64<E: de::Error>(self, n: i64) -> Result<Self::Value, E> {
                match u64::try_from(n) {
                    Ok(n) => self.visit_u64(n),
                    Err(_) => Err(E::custom(format!(
                        "primitive type {n} is not one of 1 (box) to 4 (cone)"
                    ))),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// `shape_msgs/SolidPrimitive`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Primitive {
    #[serde(rename = "type")]
    pub kind: PrimitiveType,
    #[serde(default)]
    pub dimensions: Vec<f64>,
    /// ROS 2's prism outline: refused when not empty.
    #[serde(default)]
    pub polygon: Value,
}

/// `moveit_msgs/CollisionObject`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct CollisionObject {
    #[serde(default)]
    pub header: Header,
    /// The object's frame (MoveIt 1.1 and later); primitive poses are in it.
    #[serde(default)]
    pub pose: Option<PoseMsg>,
    pub id: String,
    /// `object_recognition_msgs/ObjectType`: a database key, ignored.
    #[serde(default, rename = "type")]
    #[allow(dead_code)]
    pub object_type: IgnoredAny,
    #[serde(default)]
    pub primitives: Vec<Primitive>,
    #[serde(default)]
    pub primitive_poses: Vec<PoseMsg>,
    #[serde(default)]
    pub meshes: Value,
    #[serde(default)]
    pub mesh_poses: Value,
    #[serde(default)]
    pub planes: Value,
    #[serde(default)]
    pub plane_poses: Value,
    /// Named frames on the object, for references to them: ignored (a
    /// reference to one is an unknown frame, an error).
    #[serde(default)]
    #[allow(dead_code)]
    pub subframe_names: IgnoredAny,
    #[serde(default)]
    #[allow(dead_code)]
    pub subframe_poses: IgnoredAny,
    /// 0 (ADD, the default) or `add`; anything else is refused.
    #[serde(default)]
    pub operation: Value,
}

/// `moveit_msgs/PlanningSceneWorld`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct World {
    #[serde(default)]
    pub collision_objects: Vec<CollisionObject>,
    #[serde(default)]
    pub octomap: Value,
}

/// `sensor_msgs/JointState`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct JointState {
    #[serde(default)]
    #[allow(dead_code)]
    pub header: Header,
    #[serde(default)]
    pub name: Vec<String>,
    #[serde(default)]
    pub position: Vec<f64>,
    #[serde(default)]
    pub velocity: Vec<f64>,
    /// Ignored: forces do not change a path.
    #[serde(default)]
    #[allow(dead_code)]
    pub effort: IgnoredAny,
}

/// `moveit_msgs/RobotState`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RobotState {
    #[serde(default)]
    pub joint_state: JointState,
    #[serde(default)]
    pub multi_dof_joint_state: Value,
    #[serde(default)]
    pub attached_collision_objects: Value,
    /// Read and not needed: a start must give every planned joint whether
    /// it is a diff or not (a missing one is an error).
    #[serde(default)]
    #[allow(dead_code)]
    pub is_diff: IgnoredAny,
}

/// One row of `moveit_msgs/AllowedCollisionMatrix`'s `entry_values`:
/// `[true, false, ..]` or the message's `{enabled: [..]}`.
#[derive(Clone, Debug)]
pub(crate) struct AcmRow(pub Vec<bool>);

impl<'de> Deserialize<'de> for AcmRow {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Row {
            List(Vec<bool>),
            Entry {
                #[serde(default)]
                enabled: Vec<bool>,
            },
        }
        match Row::deserialize(d).map_err(|_| {
            de::Error::custom("expected a list of booleans or a map {enabled: [booleans]}")
        })? {
            Row::List(v) | Row::Entry { enabled: v } => Ok(AcmRow(v)),
        }
    }
}

/// `moveit_msgs/AllowedCollisionMatrix`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Acm {
    #[serde(default)]
    pub entry_names: Vec<String>,
    #[serde(default)]
    pub entry_values: Vec<AcmRow>,
    #[serde(default)]
    pub default_entry_names: Vec<String>,
    #[serde(default)]
    pub default_entry_values: Vec<bool>,
}

/// `moveit_msgs/LinkPadding`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct LinkPadding {
    pub link_name: String,
    #[serde(default)]
    pub padding: f64,
}

/// `moveit_msgs/LinkScale`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct LinkScale {
    pub link_name: String,
    #[serde(default = "one")]
    pub scale: f64,
}

fn one() -> f64 {
    1.0
}

/// `moveit_msgs/PlanningScene`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PlanningSceneMsg {
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub robot_state: RobotState,
    #[serde(default)]
    pub robot_model_name: String,
    #[serde(default)]
    pub fixed_frame_transforms: Vec<TransformStamped>,
    #[serde(default)]
    pub allowed_collision_matrix: Acm,
    #[serde(default)]
    pub link_padding: Vec<LinkPadding>,
    #[serde(default)]
    pub link_scale: Vec<LinkScale>,
    /// Display colours: ignored.
    #[serde(default)]
    #[allow(dead_code)]
    pub object_colors: IgnoredAny,
    #[serde(default)]
    pub world: World,
    #[serde(default)]
    pub is_diff: bool,
}

/// `moveit_msgs/JointConstraint`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct JointConstraintMsg {
    pub joint_name: String,
    pub position: f64,
    #[serde(default)]
    pub tolerance_above: f64,
    #[serde(default)]
    pub tolerance_below: f64,
    /// Weights rank constraints for optimising planners: ignored.
    #[serde(default)]
    #[allow(dead_code)]
    pub weight: IgnoredAny,
}

/// `moveit_msgs/BoundingVolume`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct BoundingVolume {
    #[serde(default)]
    pub primitives: Vec<Primitive>,
    #[serde(default)]
    pub primitive_poses: Vec<PoseMsg>,
    #[serde(default)]
    pub meshes: Value,
    #[serde(default)]
    pub mesh_poses: Value,
}

/// `moveit_msgs/PositionConstraint`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PositionConstraintMsg {
    #[serde(default)]
    pub header: Header,
    pub link_name: String,
    #[serde(default)]
    pub target_point_offset: Vec3,
    #[serde(default)]
    pub constraint_region: BoundingVolume,
    #[serde(default)]
    #[allow(dead_code)]
    pub weight: IgnoredAny,
}

/// `moveit_msgs/OrientationConstraint`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct OrientationConstraintMsg {
    #[serde(default)]
    pub header: Header,
    pub orientation: Quat,
    pub link_name: String,
    #[serde(default)]
    pub absolute_x_axis_tolerance: f64,
    #[serde(default)]
    pub absolute_y_axis_tolerance: f64,
    #[serde(default)]
    pub absolute_z_axis_tolerance: f64,
    /// 0 (Euler angles, the default) or 1 (rotation vector): how the
    /// tolerances are read; recorded, not interpreted (the goal is the pose itself).
    #[serde(default)]
    pub parameterization: u8,
    #[serde(default)]
    #[allow(dead_code)]
    pub weight: IgnoredAny,
}

/// `moveit_msgs/Constraints`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ConstraintsMsg {
    #[serde(default)]
    #[allow(dead_code)]
    pub name: String,
    #[serde(default)]
    pub joint_constraints: Vec<JointConstraintMsg>,
    #[serde(default)]
    pub position_constraints: Vec<PositionConstraintMsg>,
    #[serde(default)]
    pub orientation_constraints: Vec<OrientationConstraintMsg>,
    #[serde(default)]
    pub visibility_constraints: Value,
}

/// `moveit_msgs/WorkspaceParameters`: the bounds of a mobile base, which an
/// arm on a fixed base does not have; read and ignored.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct WorkspaceParameters {
    #[serde(default)]
    #[allow(dead_code)]
    pub header: Header,
    #[serde(default)]
    #[allow(dead_code)]
    pub min_corner: Vec3,
    #[serde(default)]
    #[allow(dead_code)]
    pub max_corner: Vec3,
}

/// `moveit_msgs/MotionPlanRequest`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MotionPlanRequestMsg {
    #[serde(default)]
    #[allow(dead_code)]
    pub workspace_parameters: WorkspaceParameters,
    #[serde(default)]
    pub start_state: RobotState,
    #[serde(default)]
    pub goal_constraints: Vec<ConstraintsMsg>,
    #[serde(default)]
    pub path_constraints: ConstraintsMsg,
    #[serde(default)]
    pub trajectory_constraints: Value,
    #[serde(default)]
    pub reference_trajectories: Value,
    #[serde(default)]
    pub pipeline_id: String,
    #[serde(default)]
    pub planner_id: String,
    #[serde(default)]
    pub group_name: String,
    #[serde(default)]
    pub num_planning_attempts: u32,
    #[serde(default)]
    pub allowed_planning_time: f64,
    #[serde(default)]
    pub max_velocity_scaling_factor: f64,
    #[serde(default)]
    pub max_acceleration_scaling_factor: f64,
    #[serde(default)]
    pub cartesian_speed_end_effector_link: String,
    #[serde(default)]
    pub cartesian_speed_limited_link: String,
    #[serde(default)]
    pub max_cartesian_speed: f64,
}

/// `true` when a value read as [`Value`] holds nothing: null, `false`, 0,
/// an empty string or list, or a map whose values (other than `header`,
/// which MoveIt fills in even for an empty message) are all empty.
pub(crate) fn is_empty(v: &Value) -> bool {
    match v {
        Value::Null => true,
        Value::Bool(b) => !b,
        Value::Number(n) => n.as_f64() == Some(0.0),
        Value::String(s) => s.is_empty(),
        Value::Sequence(s) => s.is_empty(),
        Value::Mapping(m) => m
            .iter()
            .all(|(k, v)| k.as_str() == Some("header") || is_empty(v)),
        Value::Tagged(t) => is_empty(&t.value),
    }
}
