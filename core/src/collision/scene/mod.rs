//! `Scene<B>`: obstacles (axis-aligned boxes, oriented boxes, capsules,
//! solid cylinders, spheres), the floor, the robot's base pose, a safety
//! margin and an optional tool. This file builds and describes a scene; the pruned
//! clearance query of a joint configuration is in `clearance.rs`.

use core::fmt;

use super::robot::{
    TOOL_NAME, Tool, UR3_CAPSULE_COUNT, UR3_CAPSULES, UR3_CHECKED_PAIR_COUNT, UR3_CHECKED_PAIRS,
    UR3_FRAME6_AXIAL, spec_points,
};
use super::sweep::{max_over_frames, sweep_radii_by_frame};
mod clearance;

use crate::geometry::{
    Aabb, Capsule, Cylinder, Frame, Obb, Vec3, point_aabb_distance_squared,
    point_segment_distance_squared, segment_aabb_signed_distance, segment_cylinder_signed_distance,
    segment_obb_signed_distance, segment_segment_distance,
};
use crate::kinematics::{DOF, JointLimits, Pose, UR3, check_rotation};
use crate::scenes::SceneSpec;
use clearance::BOUND_SLACK;
pub use clearance::Clearance;

/// Longest box name a [`Scene`] stores, bytes.
pub const NAME_LEN: usize = 32;

/// Most capsules an arm has: the UR3's ten plus the tool.
pub const MAX_CAPSULES: usize = UR3_CAPSULE_COUNT + 1;

/// Index of the tool capsule in [`Clearance::capsule`] and [`Obstacle::Capsule`].
pub const TOOL_INDEX: usize = UR3_CAPSULE_COUNT;

/// Name of the floor plane in reports.
pub const FLOOR_NAME: &str = "floor_plane";

/// Name reported for a configuration rejected before any geometry (see [`Obstacle::InvalidJoint`]).
pub const INVALID_JOINT_NAME: &str = "joint_limits";

const MAX_PAIRS: usize = UR3_CHECKED_PAIR_COUNT + UR3_CAPSULE_COUNT;

/// A set of arm capsules: bit `c` for capsule `c` (an index of
/// [`Scene::capsule_name`]; the tool is bit [`TOOL_INDEX`]).
pub type CapsuleMask = u16;

// `group_movers` and `CapsuleMask` hold one bit per capsule.
const _: () = assert!(MAX_CAPSULES <= 16);
// `pair_order` and `group_pairs` hold pair indices as `u8`.
const _: () = assert!(MAX_PAIRS <= 255);

use crate::space::MAX_GROUPS;

/// What a capsule's clearance was measured against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Obstacle {
    /// Obstacle `i` of the scene, in insertion order: an axis-aligned box,
    /// an oriented box, a capsule, a cylinder or a sphere (see [`Scene::solid`]).
    Box(usize),
    /// The floor plane z = 0 of the world.
    Floor,
    /// Capsule `j` of the arm (self-collision; `j` > the reporting capsule).
    Capsule(usize),
    /// Joint `j` (0-based) is NaN, infinite or outside the scene's joint
    /// limits; no geometry was computed and the distance is `-∞`.
    InvalidJoint(usize),
}

/// A scene that could not be built: the field and the problem.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SceneError {
    /// `robot_base` (its position or rotation) has a NaN or infinite entry.
    BaseNotFinite,
    /// The base pose's rotation is not orthonormal with determinant +1
    /// (within [`ROTATION_TOLERANCE`](crate::kinematics::ROTATION_TOLERANCE), by
    /// [`check_rotation`](crate::kinematics::check_rotation)).
    BaseNotRigid,
    /// `margin` is NaN, infinite or negative.
    BadMargin {
        /// The value given, metres.
        margin: f32,
    },
    /// Box `index` has a NaN or infinite corner coordinate.
    BoxNotFinite {
        /// 0-based box index.
        index: usize,
    },
    /// Box `index` has `min > max` on `axis` (0 = x, 1 = y, 2 = z).
    BoxInverted {
        /// 0-based box index.
        index: usize,
        /// 0 = x, 1 = y, 2 = z.
        axis: usize,
    },
    /// Box `index`'s name is longer than [`NAME_LEN`] bytes.
    BoxNameTooLong {
        /// 0-based box index.
        index: usize,
        /// Its length, bytes.
        len: usize,
    },
    /// Oriented box `index` has a rotation that is not orthonormal with
    /// determinant +1 (by [`check_rotation`](crate::kinematics::check_rotation)),
    /// or a non-finite or negative size.
    BoxNotRigid {
        /// 0-based obstacle index.
        index: usize,
    },
    /// Capsule obstacle `index` has a non-finite end or a radius that is
    /// not a finite number `>= 0`.
    BadCapsule {
        /// 0-based obstacle index.
        index: usize,
    },
    /// Cylinder obstacle `index` has a non-finite centre, a rotation that
    /// is not orthonormal with determinant +1, or a height or radius that is
    /// not a finite number `>= 0`.
    BadCylinder {
        /// 0-based obstacle index.
        index: usize,
    },
    /// Sphere obstacle `index` has a non-finite centre or a radius that is
    /// not a finite number `>= 0`.
    BadSphere {
        /// 0-based obstacle index.
        index: usize,
    },
    /// [`Scene::set_exempt`] named an obstacle that does not exist, or a
    /// capsule at or beyond [`MAX_CAPSULES`].
    BadExemption {
        /// The obstacle index given.
        index: usize,
        /// The capsule mask given.
        capsules: CapsuleMask,
    },
    /// The scene already holds its capacity of obstacles (all kinds together).
    TooManyBoxes {
        /// The capacity `B`.
        capacity: usize,
    },
    /// The tool's `field` (`"length"` or `"radius"`) is NaN, infinite or negative.
    BadTool {
        /// `"length"` or `"radius"`.
        field: &'static str,
        /// The value given, metres.
        value: f32,
    },
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const AXES: [&str; 3] = ["x", "y", "z"];
        match *self {
            SceneError::BaseNotFinite => write!(f, "robot_base: not a finite number"),
            SceneError::BaseNotRigid => {
                write!(f, "robot_base: rotation is not a proper rotation matrix")
            }
            SceneError::BadMargin { margin } => {
                write!(f, "margin: {margin} m is not a finite number >= 0")
            }
            SceneError::BoxNotFinite { index } => {
                write!(f, "boxes[{index}]: min/max is not a finite number")
            }
            SceneError::BoxInverted { index, axis } => {
                write!(
                    f,
                    "boxes[{index}]: min.{0} > max.{0}",
                    AXES.get(axis).copied().unwrap_or("?")
                )
            }
            SceneError::BoxNameTooLong { index, len } => {
                write!(
                    f,
                    "boxes[{index}].name: {len} bytes, at most {NAME_LEN} allowed"
                )
            }
            SceneError::BoxNotRigid { index } => write!(
                f,
                "obstacle {index}: rotation is not a proper rotation matrix or size is negative"
            ),
            SceneError::BadCapsule { index } => write!(
                f,
                "obstacle {index}: capsule ends or radius not finite, or radius negative"
            ),
            SceneError::BadCylinder { index } => write!(
                f,
                "obstacle {index}: cylinder centre not finite, rotation not a proper rotation matrix, or height or radius not a finite number >= 0"
            ),
            SceneError::BadSphere { index } => write!(
                f,
                "obstacle {index}: sphere centre not finite, or radius not a finite number >= 0"
            ),
            SceneError::BadExemption { index, capsules } => write!(
                f,
                "exemption of obstacle {index} for capsules {capsules:#06x}: no such obstacle, or a capsule beyond the arm's {MAX_CAPSULES}"
            ),
            SceneError::TooManyBoxes { capacity } => write!(
                f,
                "more than {capacity} obstacles (all kinds together), the scene's capacity"
            ),
            SceneError::BadTool { field, value } => {
                write!(f, "tool.{field}: {value} m is not a finite number >= 0")
            }
        }
    }
}

impl core::error::Error for SceneError {}

/// One obstacle of a [`Scene`], world frame, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Solid {
    /// An axis-aligned box: the fast path (no change of frame).
    Aabb(Aabb),
    /// An oriented box: queries are put in its frame, then as [`Solid::Aabb`].
    Obb(Obb),
    /// A capsule obstacle (a post, pipe or cable bundle); a sphere is one
    /// with both ends at its centre ([`Scene::add_sphere`]).
    Capsule(Capsule),
    /// A solid cylinder (a can, a post with flat ends). Its distance to a
    /// segment is a bound, never above the exact value and at most ~5 µm
    /// below it ([`segment_cylinder_signed_distance`]).
    Cylinder(Cylinder),
}

impl Solid {
    /// The smallest axis-aligned box holding the solid (world frame).
    pub fn bounding_aabb(&self) -> Aabb {
        match self {
            Solid::Aabb(b) => *b,
            Solid::Obb(b) => b.bounding_aabb(),
            Solid::Capsule(c) => {
                let r = Vec3::new(c.radius, c.radius, c.radius);
                Aabb::new(c.a.min(c.b) - r, c.a.max(c.b) + r)
            }
            Solid::Cylinder(c) => c.bounding_aabb(),
        }
    }

    /// Signed distance of a point to the solid, metres (negative inside).
    #[inline]
    pub fn signed_distance_to_point(&self, p: Vec3) -> f32 {
        match self {
            Solid::Aabb(b) => b.signed_distance_to_point(p),
            Solid::Obb(b) => b.signed_distance_to_point(p),
            Solid::Capsule(c) => {
                crate::math::sqrt(point_segment_distance_squared(p, c.a, c.b)) - c.radius
            }
            Solid::Cylinder(c) => c.signed_distance_to_point(p),
        }
    }

    /// Signed distance of segment `a`–`b` to the solid, metres: exact
    /// (segment–box in the box's frame for boxes, segment–segment for
    /// capsules and spheres) but for cylinders, whose distance is never
    /// above the exact value and at most ~5 µm below it
    /// ([`segment_cylinder_signed_distance`]).
    #[inline]
    pub fn segment_signed_distance(&self, a: Vec3, b: Vec3) -> f32 {
        match self {
            Solid::Aabb(bx) => segment_aabb_signed_distance(a, b, bx),
            Solid::Obb(bx) => segment_obb_signed_distance(a, b, bx),
            Solid::Capsule(c) => segment_segment_distance(a, b, c.a, c.b) - c.radius,
            Solid::Cylinder(c) => segment_cylinder_signed_distance(a, b, c),
        }
    }

    /// `true` when `p`'s signed distance to the solid is at least `t`
    /// (with `t` possibly `<= 0`), decided without a square root where possible.
    #[inline]
    fn point_at_least(&self, p: Vec3, t: f32) -> bool {
        match self {
            Solid::Aabb(bx) => {
                let sq = point_aabb_distance_squared(p, bx);
                sq > 0.0 && (t <= 0.0 || sq >= t * t)
            }
            Solid::Obb(bx) => {
                let sq = point_aabb_distance_squared(bx.to_local(p), &bx.local_box());
                sq > 0.0 && (t <= 0.0 || sq >= t * t)
            }
            Solid::Capsule(c) => {
                let sq = point_segment_distance_squared(p, c.a, c.b);
                let tt = t + c.radius;
                tt <= 0.0 || sq >= tt * tt
            }
            Solid::Cylinder(c) => c.signed_distance_to_point(p) >= t,
        }
    }
}

/// A planning scene for the UR3: up to `B` named obstacles (axis-aligned
/// boxes, oriented boxes, capsules, solid cylinders and spheres, one
/// capacity for all), the floor plane z = 0, the robot base pose in the
/// world, a safety margin and an optional tool capsule on the flange.
///
/// Capsules fixed to DH frame 0 (the static base, resting on its pedestal)
/// are checked for self-collision only, never against boxes or the floor.
/// A (capsule, obstacle) pair can be exempted from checking
/// ([`Scene::set_exempt`]: what MoveIt's allowed collision matrix says of a
/// link and a world object).
///
/// Size: about `B · (124 + NAME_LEN + 8)` bytes for the obstacles (a [`Solid`] is
/// 64 bytes: an oriented box's centre, axes and half sizes; an axis-aligned box is
/// also kept apart with its index, 28 bytes, for the fast path, and any other
/// solid's bounding box with its index and exempt capsules, 32 bytes, for the
/// first test) and their names plus ~600 bytes of fixed data, ~250 of them the
/// clearance groups' tables (`core::mem::size_of::<Scene<16>>()`
/// is checked in the tests).
#[derive(Clone, Debug)]
pub struct Scene<const B: usize> {
    boxes: heapless::Vec<Solid, B>,
    /// The axis-aligned boxes again, with their obstacle index: the
    /// clearance query's fast path walks these without a match on the kind.
    aabbs: heapless::Vec<(Aabb, u16), B>,
    /// The other obstacles (and the axis-aligned boxes with exempt
    /// capsules), in obstacle order: each one's axis-aligned bounding box
    /// ([`Solid::bounding_aabb`]) with its obstacle index and the capsules
    /// exempt from it. The box is the queries' cheap first test: a point
    /// that far from it is at least that far from the solid inside it.
    others: heapless::Vec<(Aabb, u16, CapsuleMask), B>,
    names: heapless::Vec<heapless::String<NAME_LEN>, B>,
    base: Frame,
    margin: f32,
    tool: Option<Tool>,
    limits: JointLimits,
    /// Self-collision pairs checked, `(i, j)` with `i < j`, tool pairs last.
    pairs: heapless::Vec<(u8, u8), MAX_PAIRS>,
    /// Half the segment length of each capsule (for the bounding-sphere bounds).
    half: [f32; MAX_CAPSULES],
    /// Per capsule, radius + half length + the bounds' rounding allowance:
    /// what [`Scene::group_clearances`] adds to a wanted distance to get the
    /// centre distance beyond which an obstacle cannot matter.
    env_pad: [f32; MAX_CAPSULES],
    /// The same per self pair (index into `pairs`): both radii and both half lengths.
    pair_pad: [f32; MAX_PAIRS],
    sweep: [f32; DOF],
    /// The clearance groups (see [`Scene::group_radii`]): how many, the
    /// group of each capsule's obstacle pairs and floor, of each self pair
    /// (index into `pairs`), and each group's per-joint radii.
    groups: u8,
    env_group: [u8; MAX_CAPSULES],
    pair_group: [u8; MAX_PAIRS],
    group_radii: [[f32; DOF]; MAX_GROUPS],
    /// Per group, the capsules (bit `c`) whose motion moves its distances
    /// (for the capsule–world groups the group's capsules, for the self
    /// pairs the outer capsule of each), and the first joint that moves
    /// them relative to the group's inner frame (0 against the world).
    group_movers: [u16; MAX_GROUPS],
    group_first: [u8; MAX_GROUPS],
    /// Per capsule, one past the last joint that turns it (its frame, at
    /// most the last joint that moves a distance).
    mover_end: [u8; MAX_CAPSULES],
    /// The self pairs (indices into `pairs`) ordered by group, and each
    /// group's range in that order: the group query skips a group not
    /// asked for without reading its pairs.
    pair_order: [u8; MAX_PAIRS],
    group_pairs: [[u8; 2]; MAX_GROUPS],
}

impl<const B: usize> Scene<B> {
    /// An empty scene (floor only, no tool, UR3 joint limits) with the robot
    /// base at `robot_base` in the world (identity rotation), metres, and a
    /// safety margin, metres.
    pub fn new(robot_base: [f32; 3], margin: f32) -> Result<Self, SceneError> {
        let base = Vec3::from_array(robot_base);
        if !base.is_finite() {
            return Err(SceneError::BaseNotFinite);
        }
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(SceneError::BadMargin { margin });
        }
        let mut half = [0.0; MAX_CAPSULES];
        for (h, c) in half.iter_mut().zip(UR3_CAPSULES.iter()) {
            let (p, q) = spec_points(c);
            *h = 0.5 * (q - p).norm();
        }
        let mut s = Scene {
            boxes: heapless::Vec::new(),
            aabbs: heapless::Vec::new(),
            others: heapless::Vec::new(),
            names: heapless::Vec::new(),
            base: Frame::translation(base),
            margin,
            tool: None,
            limits: UR3.limits,
            pairs: heapless::Vec::new(),
            half,
            env_pad: [0.0; MAX_CAPSULES],
            pair_pad: [0.0; MAX_PAIRS],
            sweep: [0.0; DOF],
            groups: 0,
            env_group: [0; MAX_CAPSULES],
            pair_group: [0; MAX_PAIRS],
            group_radii: [[0.0; DOF]; MAX_GROUPS],
            group_movers: [0; MAX_GROUPS],
            group_first: [0; MAX_GROUPS],
            mover_end: [0; MAX_CAPSULES],
            pair_order: [0; MAX_PAIRS],
            group_pairs: [[0; 2]; MAX_GROUPS],
        };
        s.set_tool(None)?;
        Ok(s)
    }

    /// The scene of a built-in scene description (`scenes::EXP1`...).
    pub fn from_spec(spec: &SceneSpec) -> Result<Self, SceneError> {
        let mut s = Self::new(spec.robot_base, spec.margin)?;
        for b in spec.boxes {
            s.add_box(b.name, b.min, b.max)?;
        }
        Ok(s)
    }

    /// Adds an axis-aligned box with corners `min`, `max` (world frame,
    /// metres); returns its obstacle index.
    pub fn add_box(
        &mut self,
        name: &str,
        min: [f32; 3],
        max: [f32; 3],
    ) -> Result<usize, SceneError> {
        let index = self.boxes.len();
        let bx = Aabb::new(Vec3::from_array(min), Vec3::from_array(max));
        if !(bx.min.is_finite() && bx.max.is_finite()) {
            return Err(SceneError::BoxNotFinite { index });
        }
        if let Some(axis) = (0..3).find(|&k| min[k] > max[k]) {
            return Err(SceneError::BoxInverted { index, axis });
        }
        self.push(name, Solid::Aabb(bx))
    }

    /// Adds an oriented box: centre (world, metres), full edge lengths
    /// `size` (`>= 0`) and `rotation` box → world, row-major (checked by
    /// [`check_rotation`]); returns its obstacle index.
    pub fn add_oriented_box(
        &mut self,
        name: &str,
        center: [f32; 3],
        size: [f32; 3],
        rotation: &[[f32; 3]; 3],
    ) -> Result<usize, SceneError> {
        let index = self.boxes.len();
        let (c, sz) = (Vec3::from_array(center), Vec3::from_array(size));
        if !(c.is_finite() && sz.is_finite()) {
            return Err(SceneError::BoxNotFinite { index });
        }
        if size.iter().any(|&x| x < 0.0) || check_rotation(rotation).is_err() {
            return Err(SceneError::BoxNotRigid { index });
        }
        self.push(name, Solid::Obb(Obb::new(c, sz, rotation)))
    }

    /// Adds a solid cylinder: centre (world, metres), full `height` along
    /// its axis and `radius` (both `>= 0`), and `rotation` cylinder → world,
    /// row-major (checked by [`check_rotation`]), whose third column is the
    /// axis (MoveIt's cylinder frame); returns its obstacle index.
    pub fn add_cylinder(
        &mut self,
        name: &str,
        center: [f32; 3],
        height: f32,
        radius: f32,
        rotation: &[[f32; 3]; 3],
    ) -> Result<usize, SceneError> {
        let index = self.boxes.len();
        let c = Vec3::from_array(center);
        let ok = |x: f32| x.is_finite() && x >= 0.0;
        if !(c.is_finite() && ok(height) && ok(radius)) || check_rotation(rotation).is_err() {
            return Err(SceneError::BadCylinder { index });
        }
        self.push(
            name,
            Solid::Cylinder(Cylinder::new(c, height, radius, rotation)),
        )
    }

    /// Adds a sphere: every point within `radius` (`>= 0`) of `center`
    /// (world, metres), kept as a capsule with both ends at the centre (the
    /// segment–point distance is exact); returns its obstacle index.
    pub fn add_sphere(
        &mut self,
        name: &str,
        center: [f32; 3],
        radius: f32,
    ) -> Result<usize, SceneError> {
        let index = self.boxes.len();
        let c = Vec3::from_array(center);
        if !(c.is_finite() && radius.is_finite() && radius >= 0.0) {
            return Err(SceneError::BadSphere { index });
        }
        self.push(name, Solid::Capsule(Capsule::new(c, c, radius)))
    }

    /// Exempts the capsules of `capsules` from obstacle `obstacle`: those
    /// pairs are not checked (an allowed collision, as MoveIt's allowed
    /// collision matrix lets a link touch a world object), by every query
    /// alike; `0` checks every pair again. Replaces the obstacle's earlier
    /// exemption. An axis-aligned box with exempt capsules leaves the fast
    /// path for the general one (the same distances, with the mask tested).
    pub fn set_exempt(&mut self, obstacle: usize, capsules: CapsuleMask) -> Result<(), SceneError> {
        let bad = SceneError::BadExemption {
            index: obstacle,
            capsules,
        };
        if obstacle >= self.boxes.len() || u32::from(capsules) >> MAX_CAPSULES != 0 {
            return Err(bad);
        }
        let Ok(ix) = u16::try_from(obstacle) else {
            return Err(bad);
        };
        if let Some(o) = self.others.iter_mut().find(|o| o.1 == ix) {
            o.2 = capsules;
            return Ok(());
        }
        if capsules == 0 {
            return Ok(());
        }
        // An axis-aligned box: out of the fast path, into `others` at its
        // place in obstacle order (the lists share the capacity B, so it fits).
        let Some(at) = self.aabbs.iter().position(|b| b.1 == ix) else {
            return Err(bad);
        };
        let (bx, _) = self.aabbs.remove(at);
        let pos = self
            .others
            .iter()
            .position(|o| o.1 > ix)
            .unwrap_or(self.others.len());
        self.others
            .insert(pos, (bx, ix, capsules))
            .map_err(|_| SceneError::TooManyBoxes { capacity: B })?;
        Ok(())
    }

    /// The capsules exempt from obstacle `obstacle` (see [`Scene::set_exempt`]; 0 for none).
    pub fn exempt(&self, obstacle: usize) -> CapsuleMask {
        self.others
            .iter()
            .find(|o| usize::from(o.1) == obstacle)
            .map_or(0, |o| o.2)
    }

    /// `true` when the pair (arm capsule `capsule`, obstacle `obstacle`)
    /// is checked: not exempt ([`Scene::set_exempt`]). Every query skips
    /// the exempt pairs; a reference computation must too.
    pub fn is_checked(&self, capsule: usize, obstacle: usize) -> bool {
        capsule >= 16 || self.exempt(obstacle) & (1 << capsule) == 0
    }

    /// Adds a capsule obstacle: every point within `radius` (`>= 0`) of the
    /// segment `p`–`q` (world, metres); returns its obstacle index.
    pub fn add_capsule(
        &mut self,
        name: &str,
        p: [f32; 3],
        q: [f32; 3],
        radius: f32,
    ) -> Result<usize, SceneError> {
        let index = self.boxes.len();
        let c = Capsule::new(Vec3::from_array(p), Vec3::from_array(q), radius);
        if !(c.a.is_finite() && c.b.is_finite() && radius.is_finite() && radius >= 0.0) {
            return Err(SceneError::BadCapsule { index });
        }
        self.push(name, Solid::Capsule(c))
    }

    fn push(&mut self, name: &str, solid: Solid) -> Result<usize, SceneError> {
        let index = self.boxes.len();
        let bx = solid;
        let mut n = heapless::String::new();
        n.push_str(name).map_err(|_| SceneError::BoxNameTooLong {
            index,
            len: name.len(),
        })?;
        if self.boxes.is_full() {
            return Err(SceneError::TooManyBoxes { capacity: B });
        }
        // All have room: `boxes` and `names` have the same length, and
        // `aabbs` and `others` share it out (index < B ≤ u16::MAX in practice;
        // a larger B is refused here rather than truncated).
        let Ok(ix) = u16::try_from(index) else {
            return Err(SceneError::TooManyBoxes { capacity: B });
        };
        match bx {
            Solid::Aabb(b) => {
                let _ = self.aabbs.push((b, ix));
            }
            _ => {
                let _ = self.others.push((bx.bounding_aabb(), ix, 0));
            }
        }
        let _ = self.boxes.push(bx);
        let _ = self.names.push(n);
        Ok(index)
    }

    /// Sets (or with `None` removes) the tool capsule on the flange and
    /// updates the self-collision pairs and the sweep radii.
    pub fn set_tool(&mut self, tool: Option<Tool>) -> Result<(), SceneError> {
        if let Some(t) = tool {
            for (field, value) in [("length", t.length), ("radius", t.radius)] {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(SceneError::BadTool { field, value });
                }
            }
        }
        self.tool = tool;
        self.pairs.clear();
        // Capacity MAX_PAIRS covers every arm pair plus one tool pair per capsule.
        for &p in &UR3_CHECKED_PAIRS {
            let _ = self.pairs.push(p);
        }
        if let Some(t) = tool {
            for (i, c) in UR3_CAPSULES.iter().enumerate() {
                if Tool::checks_against(c) {
                    let _ = self.pairs.push((i as u8, TOOL_INDEX as u8));
                }
            }
            self.half[TOOL_INDEX] = 0.5 * t.length;
        }
        self.set_pads();
        let by_frame = sweep_radii_by_frame(&UR3.dh, &UR3_CAPSULES, self.tool.as_ref());
        self.sweep = max_over_frames(&by_frame);
        self.assign_groups(&by_frame);
        Ok(())
    }

    /// Fills `env_pad` and `pair_pad` from the capsules' radii and half
    /// lengths (the tool's when there is one).
    fn set_pads(&mut self) {
        let radius = |i: usize| match (i, &self.tool) {
            (TOOL_INDEX, Some(t)) => t.radius,
            (i, _) => UR3_CAPSULES.get(i).map_or(0.0, |c| c.radius),
        };
        let mut env = [0.0; MAX_CAPSULES];
        for (i, e) in env.iter_mut().enumerate() {
            *e = radius(i) + self.half[i] + BOUND_SLACK;
        }
        let mut pair = [0.0; MAX_PAIRS];
        for (p, &(i, j)) in pair.iter_mut().zip(self.pairs.iter()) {
            let (i, j) = (i as usize, j as usize);
            *p = radius(i) + radius(j) + self.half[i] + self.half[j] + BOUND_SLACK;
        }
        self.env_pad = env;
        self.pair_pad = pair;
    }

    /// Shares the obstacle pairs out into clearance groups (see
    /// [`Scene::group_radii`]): one per moving DH frame for its capsules
    /// against the obstacles and the floor, joined by its self pairs with a
    /// frame-0 capsule (the same joints move them); one per inner frame
    /// `e ≥ 1` for the self pairs between frame `e` and an outer frame.
    /// Groups beyond [`MAX_GROUPS`] share the last one.
    fn assign_groups(&mut self, by_frame: &[[f32; DOF]; DOF + 1]) {
        // Key: frame f for "frame f against the world", DOF + 1 + e for
        // "self pairs whose inner frame is e".
        let mut keys: heapless::Vec<u8, MAX_GROUPS> = heapless::Vec::new();
        let mut radii = [[0.0f32; DOF]; MAX_GROUPS];
        let mut movers = [0u16; MAX_GROUPS];
        let mut first = [u8::MAX; MAX_GROUPS];
        let mut join = |key: u8, inner: usize, outer: usize, mover: usize| -> u8 {
            let g = match keys.iter().position(|&k| k == key) {
                Some(g) => g,
                None if keys.push(key).is_ok() => keys.len() - 1,
                None => MAX_GROUPS - 1,
            };
            // Joints inner+1..=outer (0-based inner..outer) move the outer
            // frame relative to the inner one, each by its frame radius;
            // joint 6 moves no distance when the frame-6 capsules lie on its
            // axis (UR3_FRAME6_AXIAL: each is turned onto itself, and the
            // clearance query does not even read q6).
            for k in inner..outer.min(DOF) {
                if k == DOF - 1 && UR3_FRAME6_AXIAL {
                    continue;
                }
                radii[g][k] = radii[g][k].max(by_frame[outer][k]);
            }
            movers[g] |= 1 << mover;
            first[g] = first[g].min(inner as u8);
            g as u8
        };
        let frame = |c: usize| -> usize {
            if c == TOOL_INDEX {
                DOF
            } else {
                UR3_CAPSULES[c].frame as usize
            }
        };
        let mut env_group = [0u8; MAX_CAPSULES];
        for (c, g) in env_group.iter_mut().enumerate().take(self.capsule_count()) {
            let f = frame(c);
            if f != 0 {
                *g = join(f as u8, 0, f, c);
            }
        }
        let mut pair_group = [0u8; MAX_PAIRS];
        for (n, &(i, j)) in self.pairs.iter().enumerate() {
            let (a, b) = (frame(i as usize), frame(j as usize));
            let (e, f) = (a.min(b), a.max(b));
            let outer = if a <= b { j } else { i };
            let key = if e == 0 { f } else { DOF + 1 + e };
            pair_group[n] = join(key as u8, e, f, outer as usize);
        }
        self.groups = keys.len() as u8;
        self.env_group = env_group;
        self.pair_group = pair_group;
        self.group_radii = radii;
        self.group_movers = movers;
        self.group_first = first;
        let mut k = 0;
        for g in 0..MAX_GROUPS {
            let start = k;
            for n in 0..self.pairs.len() {
                if self.pair_group[n] as usize == g {
                    self.pair_order[k] = n as u8;
                    k += 1;
                }
            }
            self.group_pairs[g] = [start as u8, k as u8];
        }
        let last = if UR3_FRAME6_AXIAL { DOF - 1 } else { DOF };
        for (c, e) in self.mover_end.iter_mut().enumerate() {
            *e = frame(c).min(last) as u8;
        }
    }

    /// Places the robot base (DH frame 0) at `pose` in the world: a rotation
    /// and a translation, metres. Scene files only use a translation.
    pub fn set_base_pose(&mut self, pose: &Pose) -> Result<(), SceneError> {
        let f = Frame::from_pose(pose);
        if !(f.x.is_finite() && f.y.is_finite() && f.z.is_finite() && f.origin.is_finite()) {
            return Err(SceneError::BaseNotFinite);
        }
        let r = pose.rotation.matrix();
        let rows = [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]);
        if check_rotation(&rows).is_err() {
            return Err(SceneError::BaseNotRigid);
        }
        self.base = f;
        Ok(())
    }

    /// Replaces the joint limits outside which [`clearance`](Self::clearance)
    /// reports [`Obstacle::InvalidJoint`] (default: `UR3.limits`).
    pub fn set_limits(&mut self, limits: JointLimits) {
        self.limits = limits;
    }

    /// The joint limits configurations are checked against.
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// The safety margin, metres.
    pub fn margin(&self) -> f32 {
        self.margin
    }

    /// The robot base (DH frame 0) in the world.
    pub fn base(&self) -> &Frame {
        &self.base
    }

    /// The tool, if any.
    pub fn tool(&self) -> Option<&Tool> {
        self.tool.as_ref()
    }

    /// Number of obstacles (all kinds).
    pub fn box_count(&self) -> usize {
        self.boxes.len()
    }

    /// Obstacle `i` if it is an axis-aligned box (world frame); `None` for
    /// any other kind or an index that does not exist (see [`Scene::solid`]).
    pub fn box_at(&self, i: usize) -> Option<&Aabb> {
        match self.boxes.get(i) {
            Some(Solid::Aabb(b)) => Some(b),
            _ => None,
        }
    }

    /// Obstacle `i` of any kind, if it exists.
    pub fn solid(&self, i: usize) -> Option<&Solid> {
        self.boxes.get(i)
    }

    /// Name of obstacle `i`, if it exists.
    pub fn box_name(&self, i: usize) -> Option<&str> {
        self.names.get(i).map(|n| n.as_str())
    }

    /// Number of arm capsules: the UR3's ten, plus one with a tool.
    pub fn capsule_count(&self) -> usize {
        UR3_CAPSULE_COUNT + usize::from(self.tool.is_some())
    }

    /// Name of capsule `i` (`"tool"` for [`TOOL_INDEX`]), if it exists.
    pub fn capsule_name(&self, i: usize) -> Option<&'static str> {
        match i {
            _ if i < UR3_CAPSULE_COUNT => Some(UR3_CAPSULES[i].name),
            TOOL_INDEX if self.tool.is_some() => Some(TOOL_NAME),
            _ => None,
        }
    }

    /// Name of an obstacle of this scene for reports (`"?"` for an index that does not exist).
    pub fn obstacle_name(&self, o: Obstacle) -> &str {
        match o {
            Obstacle::Box(i) => self.box_name(i).unwrap_or("?"),
            Obstacle::Floor => FLOOR_NAME,
            Obstacle::Capsule(j) => self.capsule_name(j).unwrap_or("?"),
            Obstacle::InvalidJoint(_) => INVALID_JOINT_NAME,
        }
    }

    /// The self-collision pairs checked, `(i, j)` capsule indices with `i < j`.
    pub fn self_pairs(&self) -> &[(u8, u8)] {
        &self.pairs
    }

    /// Per-joint sweep radii, metres: see [`sweep_radii`](crate::collision::sweep_radii)
    /// (computed for the UR3 capsules and this scene's tool).
    pub fn sweep_radii(&self) -> [f32; DOF] {
        self.sweep
    }

    /// The clearance groups of [`Scene::group_clearances`]: each group's
    /// per-joint radii `Rg[i]`, metres, for the groups `0..n` (`n ≤`
    /// [`MAX_GROUPS`], the slice's length).
    ///
    /// A group is a set of obstacle pairs (capsule–obstacle, capsule–floor,
    /// capsule–capsule); its clearance is their smallest distance minus the
    /// margin, and the minimum over the groups is
    /// [`clearance`](Self::clearance). Along a joint step `Δq` no distance
    /// of group `g` changes by more than `Σᵢ Rg[i]·|Δqᵢ|`: for a capsule on
    /// frame `f` against the world, only joints `1..=f` move it, joint `i`
    /// by at most [`sweep_radii_by_frame`](crate::collision::sweep_radii_by_frame)
    /// `R[f][i]·|Δqᵢ|`; for a self pair on frames `e < f`, in frame `e` only
    /// joints `e+1..=f` move the outer capsule, each by at most
    /// `R[f][i]·|Δqᵢ|`. `Rg` is the componentwise maximum of these over the
    /// group's pairs, so it bounds each of them. `Rg ≤` [`sweep_radii`](Self::sweep_radii).
    /// Joint 6 gets `Rg[5] = 0` in every group when the frame-6 capsules
    /// and the tool lie on its axis (the UR3's do): turning a capsule about
    /// its own axis maps it onto itself, so no distance changes (and the
    /// clearance query computes the arm's pose without `q6`).
    pub fn group_radii(&self) -> &[[f32; DOF]] {
        &self.group_radii[..self.groups as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenes::{ALL, EXP1};

    #[test]
    fn base_pose_moves_the_arm() {
        let q = crate::kinematics::UPRIGHT;
        let low: Scene<1> = Scene::new([0.0, 0.0, -0.12], 0.0).unwrap();
        let high: Scene<1> = Scene::new([0.0, 0.0, 1.0], 0.0).unwrap();
        // Sunk 12 cm into the floor, the shoulder (0.152 m up, radius 0.047 m) dips below z = 0.
        let c = low.clearance(&q);
        assert_eq!(c.obstacle, Obstacle::Floor);
        assert!(c.distance < 0.0);
        let lifted = high.clearance(&q);
        assert_ne!(lifted.obstacle, Obstacle::Floor);
        // A rotated base: the same arm turned by 90° about z has the same clearance.
        let mut turned: Scene<1> = Scene::new([0.0, 0.0, 1.0], 0.0).unwrap();
        let rot = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), 1.0);
        turned
            .set_base_pose(&Pose::from_parts(
                nalgebra::Translation3::new(0.0, 0.0, 1.0),
                rot,
            ))
            .unwrap();
        assert!((turned.clearance(&q).distance - lifted.distance).abs() < 1e-6);
        let skew = nalgebra::Matrix3::new(1.0, 0.1, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        let bad = Pose::from_parts(
            nalgebra::Translation3::new(0.0, 0.0, 1.0),
            nalgebra::Rotation3::from_matrix_unchecked(skew),
        );
        assert_eq!(turned.set_base_pose(&bad), Err(SceneError::BaseNotRigid));
    }

    #[test]
    fn input_errors_name_the_field() {
        assert_eq!(
            Scene::<1>::new([f32::NAN, 0.0, 0.0], 0.0).unwrap_err(),
            SceneError::BaseNotFinite
        );
        assert_eq!(
            Scene::<1>::new([0.0; 3], -0.01).unwrap_err(),
            SceneError::BadMargin { margin: -0.01 }
        );
        assert!(matches!(
            Scene::<1>::new([0.0; 3], f32::NAN),
            Err(SceneError::BadMargin { .. })
        ));
        let mut s: Scene<2> = Scene::new([0.0; 3], 0.0).unwrap();
        assert_eq!(
            s.add_box("a", [0.0, 1.0, 0.0], [1.0, 0.5, 1.0]),
            Err(SceneError::BoxInverted { index: 0, axis: 1 })
        );
        assert_eq!(
            s.add_box("a", [0.0, f32::NAN, 0.0], [1.0; 3]),
            Err(SceneError::BoxNotFinite { index: 0 })
        );
        let long = "x".repeat(NAME_LEN + 1);
        assert_eq!(
            s.add_box(&long, [0.0; 3], [1.0; 3]),
            Err(SceneError::BoxNameTooLong {
                index: 0,
                len: NAME_LEN + 1
            })
        );
        assert_eq!(s.add_box("a", [0.0; 3], [1.0; 3]), Ok(0));
        assert_eq!(s.add_box("b", [0.0; 3], [1.0; 3]), Ok(1));
        assert_eq!(
            s.add_box("c", [0.0; 3], [1.0; 3]),
            Err(SceneError::TooManyBoxes { capacity: 2 })
        );
        assert_eq!(s.box_count(), 2);
        let e = s
            .set_tool(Some(Tool {
                length: 0.1,
                radius: -1.0,
            }))
            .unwrap_err();
        assert_eq!(
            e,
            SceneError::BadTool {
                field: "radius",
                value: -1.0
            }
        );
        assert_eq!(
            std::format!("{e}"),
            "tool.radius: -1 m is not a finite number >= 0"
        );
        assert_eq!(
            std::format!("{}", SceneError::BoxInverted { index: 3, axis: 2 }),
            "boxes[3]: min.z > max.z"
        );
        assert!(s.tool().is_none());
    }

    #[test]
    fn oriented_boxes_and_capsules_share_the_capacity_and_are_checked() {
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut s: Scene<3> = Scene::new([0.0; 3], 0.0).unwrap();
        assert_eq!(s.add_box("a", [0.0; 3], [1.0; 3]), Ok(0));
        let skew = [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(
            s.add_oriented_box("o", [0.0; 3], [0.1; 3], &skew),
            Err(SceneError::BoxNotRigid { index: 1 })
        );
        assert_eq!(
            s.add_oriented_box("o", [0.0; 3], [0.1, -0.1, 0.1], &id),
            Err(SceneError::BoxNotRigid { index: 1 })
        );
        assert_eq!(s.add_oriented_box("o", [0.0; 3], [0.1; 3], &id), Ok(1));
        assert_eq!(
            s.add_capsule("c", [0.0; 3], [0.0, 0.0, 1.0], -0.01),
            Err(SceneError::BadCapsule { index: 2 })
        );
        assert_eq!(s.add_capsule("c", [0.0; 3], [0.0, 0.0, 1.0], 0.01), Ok(2));
        let e = s
            .add_capsule("d", [0.0; 3], [0.0, 0.0, 1.0], 0.01)
            .unwrap_err();
        assert_eq!(e, SceneError::TooManyBoxes { capacity: 3 });
        assert_eq!(
            std::format!("{e}"),
            "more than 3 obstacles (all kinds together), the scene's capacity"
        );
        assert!(s.box_at(0).is_some() && s.box_at(1).is_none() && s.box_at(2).is_none());
        assert!(matches!(s.solid(1), Some(Solid::Obb(_))));
        assert!(matches!(s.solid(2), Some(Solid::Capsule(_))));
        assert_eq!(s.box_name(2), Some("c"));
    }

    #[test]
    fn cylinders_and_spheres_are_checked_and_share_the_capacity() {
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut s: Scene<3> = Scene::new([0.0; 3], 0.0).unwrap();
        for (h, r) in [
            (-0.1, 0.1),
            (0.1, -0.1),
            (f32::NAN, 0.1),
            (0.1, f32::INFINITY),
        ] {
            assert_eq!(
                s.add_cylinder("c", [0.0; 3], h, r, &id),
                Err(SceneError::BadCylinder { index: 0 })
            );
        }
        let skew = [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(
            s.add_cylinder("c", [0.0; 3], 0.1, 0.1, &skew),
            Err(SceneError::BadCylinder { index: 0 })
        );
        assert_eq!(
            s.add_cylinder("c", [f32::NAN, 0.0, 0.0], 0.1, 0.1, &id),
            Err(SceneError::BadCylinder { index: 0 })
        );
        assert_eq!(s.add_cylinder("c", [0.5, 0.0, 0.3], 0.2, 0.05, &id), Ok(0));
        assert_eq!(
            s.add_sphere("s", [0.0; 3], -0.1),
            Err(SceneError::BadSphere { index: 1 })
        );
        assert_eq!(
            s.add_sphere("s", [0.0, f32::NAN, 0.0], 0.1),
            Err(SceneError::BadSphere { index: 1 })
        );
        assert_eq!(s.add_sphere("s", [0.0, 0.5, 0.3], 0.05), Ok(1));
        assert!(matches!(s.solid(0), Some(Solid::Cylinder(_))));
        // A sphere is a capsule with both ends at its centre.
        assert!(matches!(s.solid(1), Some(Solid::Capsule(c)) if c.a == c.b && c.radius == 0.05));
        assert_eq!(s.add_box("b", [0.0; 3], [0.1; 3]), Ok(2));
        assert_eq!(
            s.add_sphere("t", [0.0; 3], 0.1),
            Err(SceneError::TooManyBoxes { capacity: 3 })
        );
        assert_eq!(
            std::format!("{}", SceneError::BadCylinder { index: 4 }),
            "obstacle 4: cylinder centre not finite, rotation not a proper rotation matrix, or height or radius not a finite number >= 0"
        );
        // Point queries: the cylinder's centre is inside, 0.05 deep (its radius).
        let c = s.solid(0).unwrap();
        assert!((c.signed_distance_to_point(Vec3::new(0.5, 0.0, 0.3)) + 0.05).abs() < 1e-6);
        assert!((c.signed_distance_to_point(Vec3::new(0.5, 0.0, 0.6)) - 0.2).abs() < 1e-6);
        let bb = c.bounding_aabb();
        assert!((bb.max.z - 0.4).abs() < 1e-6 && (bb.min.x - 0.45).abs() < 1e-6);
    }

    /// A can and a ball in the arm's way: the clearance reports them, with
    /// the distance their solids give.
    #[test]
    fn a_can_and_a_ball_are_obstacles() {
        let q = crate::kinematics::UPRIGHT;
        let free: Scene<2> = Scene::new([0.0; 3], 0.0).unwrap();
        let caps = free.capsules(&q).unwrap();
        // The upright arm's top capsule end, and a can and a ball just beside it.
        let top = caps
            .iter()
            .map(|c| if c.a.z > c.b.z { c.a } else { c.b })
            .fold(Vec3::ZERO, |m, p| if p.z > m.z { p } else { m });
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut s: Scene<2> = Scene::new([0.0; 3], 0.0).unwrap();
        s.add_cylinder("can", [top.x, top.y, top.z + 0.12], 0.2, 0.03, &id)
            .unwrap();
        let c = s.clearance(&q);
        assert_eq!(s.obstacle_name(c.obstacle), "can");
        let cap = caps[c.capsule];
        let want = s.solid(0).unwrap().segment_signed_distance(cap.a, cap.b) - cap.radius;
        assert_eq!(c.distance, want);
        let mut b: Scene<2> = Scene::new([0.0; 3], 0.0).unwrap();
        b.add_sphere("ball", [top.x, top.y, top.z + 0.05], 0.02)
            .unwrap();
        let c = b.clearance(&q);
        assert_eq!(b.obstacle_name(c.obstacle), "ball");
        let cap = caps[c.capsule];
        let want = segment_segment_distance(
            cap.a,
            cap.b,
            Vec3::new(top.x, top.y, top.z + 0.05),
            Vec3::new(top.x, top.y, top.z + 0.05),
        );
        assert!((c.distance - (want - cap.radius - 0.02)).abs() < 1e-6);
    }

    /// An exempt (capsule, obstacle) pair is not checked by any query: the
    /// box the arm stands in stops counting for the exempt capsules only.
    #[test]
    fn exempt_pairs_are_not_checked() {
        let q = crate::kinematics::UPRIGHT;
        let mut s: Scene<3> = Scene::new([0.0; 3], 0.0).unwrap();
        s.add_box("far", [2.0; 3], [2.5; 3]).unwrap();
        // A box around the whole upright arm.
        s.add_box("around", [-0.3, -0.3, 0.0], [0.3, 0.3, 1.0])
            .unwrap();
        let c = s.clearance(&q);
        assert_eq!(c.obstacle, Obstacle::Box(1));
        assert!(c.distance < 0.0 && !s.is_valid(&q));
        assert_eq!(s.exempt(1), 0);
        // Every moving capsule may touch it: only the floor and the self
        // pairs remain, as without the box.
        let all: CapsuleMask = (1 << UR3_CAPSULE_COUNT) - 1;
        s.set_exempt(1, all).unwrap();
        assert_eq!(s.exempt(1), all);
        assert!(!s.is_checked(4, 1) && s.is_checked(4, 0));
        let without: Scene<3> = {
            let mut w = Scene::new([0.0; 3], 0.0).unwrap();
            w.add_box("far", [2.0; 3], [2.5; 3]).unwrap();
            w
        };
        assert_eq!(s.clearance(&q), without.clearance(&q));
        assert!(s.is_valid(&q));
        let inf = [f32::INFINITY; MAX_GROUPS];
        assert_eq!(
            s.group_clearances(&q, &inf, f32::NEG_INFINITY),
            without.group_clearances(&q, &inf, f32::NEG_INFINITY)
        );
        assert!(!s.world_closer_than(&q, 0.0));
        // All but the shoulder: the shoulder is in the box again.
        let shoulder = (0..UR3_CAPSULE_COUNT)
            .find(|&i| s.capsule_name(i) == Some("shoulder"))
            .unwrap();
        s.set_exempt(1, all & !(1 << shoulder)).unwrap();
        let c = s.clearance(&q);
        assert_eq!((c.capsule, c.obstacle), (shoulder, Obstacle::Box(1)));
        assert!(s.world_closer_than(&q, 0.0));
        // Back to none: as at first (the box now takes the general path).
        s.set_exempt(1, 0).unwrap();
        assert_eq!(s.clearance(&q).obstacle, Obstacle::Box(1));
        assert_eq!(
            s.set_exempt(3, 1),
            Err(SceneError::BadExemption {
                index: 3,
                capsules: 1
            })
        );
        assert_eq!(
            s.set_exempt(0, 1 << MAX_CAPSULES),
            Err(SceneError::BadExemption {
                index: 0,
                capsules: 1 << MAX_CAPSULES
            })
        );
        // A box added after an exemption keeps the obstacle order.
        s.set_exempt(0, 1).unwrap();
        assert_eq!(s.add_box("late", [-2.0; 3], [-1.5; 3]), Ok(2));
        assert_eq!((s.exempt(0), s.exempt(1), s.exempt(2)), (1, 0, 0));
    }

    #[test]
    fn tool_adds_pairs_and_radii() {
        let mut s: Scene<4> = Scene::from_spec(&EXP1).unwrap();
        let before = s.sweep_radii();
        assert_eq!(s.self_pairs().len(), UR3_CHECKED_PAIR_COUNT);
        assert_eq!(s.capsule_name(TOOL_INDEX), None);
        s.set_tool(Some(Tool {
            length: 0.2,
            radius: 0.02,
        }))
        .unwrap();
        assert_eq!(
            s.self_pairs().len(),
            UR3_CHECKED_PAIR_COUNT + UR3_CAPSULE_COUNT - 2
        );
        assert_eq!(s.capsule_name(TOOL_INDEX), Some(TOOL_NAME));
        assert!(s.sweep_radii()[0] > before[0] + 0.15);
    }

    #[test]
    fn built_in_scenes_build() {
        for spec in ALL {
            let s: Scene<4> = Scene::from_spec(spec).unwrap();
            assert_eq!(s.box_count(), spec.boxes.len());
            assert!(s.is_valid(&spec.start_q), "{}", spec.name);
            for q in spec.goal_q_candidates {
                assert!(s.is_valid(q), "{} goal candidate {q:?}", spec.name);
            }
        }
        assert!(Scene::<3>::from_spec(&EXP1).is_err());
    }

    #[test]
    fn size() {
        std::println!(
            "size_of::<Scene<16>>() = {}",
            core::mem::size_of::<Scene<16>>()
        );
        // 600 bytes of fixed state, the query's pads (one `f32` per
        // capsule and per self pair), each group's movers, first joint and
        // pair range (a `u16` and three `u8`), each capsule's last joint and
        // the pairs' order (a `u8` each).
        let pads = 4 * (MAX_CAPSULES + MAX_PAIRS);
        let movers = 5 * MAX_GROUPS + MAX_CAPSULES + MAX_PAIRS;
        assert!(
            core::mem::size_of::<Scene<16>>() <= 16 * (124 + NAME_LEN + 8) + 600 + pads + movers
        );
    }
}
