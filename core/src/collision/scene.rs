//! `Scene<B>`: boxes, the floor, the robot's base pose, a safety margin and
//! an optional tool; clearance queries of a joint configuration.

use core::fmt;

use super::robot::{
    TOOL_NAME, Tool, UR3_CAPSULE_COUNT, UR3_CAPSULES, UR3_CHECKED_PAIR_COUNT, UR3_CHECKED_PAIRS,
    UR3_FRAME6_AXIAL, UR3_STATIC_CAPSULES, chain, spec_points,
};
use super::sweep::sweep_radii;
use crate::geometry::{
    Aabb, Capsule, Frame, Vec3, fmin, point_aabb_distance_squared, segment_aabb_signed_distance,
    segment_segment_distance,
};
use crate::kinematics::{DOF, JointLimits, Joints, Pose, UR3, check_rotation};
use crate::scenes::SceneSpec;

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

/// Rounding allowance, metres, added to the lower bounds that skip exact
/// distance computations, so that a skipped pair can never have been the minimum.
const BOUND_SLACK: f32 = 1e-5;

/// What a capsule's clearance was measured against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Obstacle {
    /// Box `i` of the scene, in insertion order.
    Box(usize),
    /// The floor plane z = 0 of the world.
    Floor,
    /// Capsule `j` of the arm (self-collision; `j` > the reporting capsule).
    Capsule(usize),
    /// Joint `j` (0-based) is NaN, infinite or outside the scene's joint
    /// limits; no geometry was computed and the distance is `-∞`.
    InvalidJoint(usize),
}

/// The clearance of a configuration and where it is smallest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// Smallest signed distance over all checked capsule–obstacle pairs,
    /// minus the scene's margin, metres; negative means a collision or a
    /// margin violation; `-∞` for an invalid configuration.
    pub distance: f32,
    /// The capsule that gave it: an index into [`UR3_CAPSULES`], or
    /// [`TOOL_INDEX`] (0 for [`Obstacle::InvalidJoint`]).
    pub capsule: usize,
    /// What it was measured against.
    pub obstacle: Obstacle,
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
    /// The scene already holds its capacity of boxes.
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
            SceneError::TooManyBoxes { capacity } => write!(f, "boxes: more than {capacity} boxes"),
            SceneError::BadTool { field, value } => {
                write!(f, "tool.{field}: {value} m is not a finite number >= 0")
            }
        }
    }
}

impl core::error::Error for SceneError {}

/// A planning scene for the UR3: up to `B` named axis-aligned boxes, the
/// floor plane z = 0, the robot base pose in the world, a safety margin and
/// an optional tool capsule on the flange.
///
/// Capsules fixed to DH frame 0 (the static base, resting on its pedestal)
/// are checked for self-collision only, never against boxes or the floor.
///
/// Size: about `B · (24 + NAME_LEN + 8)` bytes for the boxes and their
/// names plus ~350 bytes of fixed data (`core::mem::size_of::<Scene<16>>()`
/// is checked in the tests).
#[derive(Clone, Debug)]
pub struct Scene<const B: usize> {
    boxes: heapless::Vec<Aabb, B>,
    names: heapless::Vec<heapless::String<NAME_LEN>, B>,
    base: Frame,
    margin: f32,
    tool: Option<Tool>,
    limits: JointLimits,
    /// Self-collision pairs checked, `(i, j)` with `i < j`, tool pairs last.
    pairs: heapless::Vec<(u8, u8), MAX_PAIRS>,
    /// Half the segment length of each capsule (for the bounding-sphere bounds).
    half: [f32; MAX_CAPSULES],
    sweep: [f32; DOF],
}

/// Arm capsules in the world at one configuration, with their segment midpoints.
struct Posed {
    caps: [Capsule; MAX_CAPSULES],
    center: [Vec3; MAX_CAPSULES],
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
            names: heapless::Vec::new(),
            base: Frame::translation(base),
            margin,
            tool: None,
            limits: UR3.limits,
            pairs: heapless::Vec::new(),
            half,
            sweep: [0.0; DOF],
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

    /// Adds a box with corners `min`, `max` (world frame, metres); returns its index.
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
        let mut n = heapless::String::new();
        n.push_str(name).map_err(|_| SceneError::BoxNameTooLong {
            index,
            len: name.len(),
        })?;
        if self.boxes.is_full() {
            return Err(SceneError::TooManyBoxes { capacity: B });
        }
        // Both have room: `boxes` and `names` always have the same length.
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
        self.sweep = sweep_radii(&UR3.dh, &UR3_CAPSULES, self.tool.as_ref());
        Ok(())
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

    /// Number of boxes.
    pub fn box_count(&self) -> usize {
        self.boxes.len()
    }

    /// Box `i` (world frame), if it exists.
    pub fn box_at(&self, i: usize) -> Option<&Aabb> {
        self.boxes.get(i)
    }

    /// Name of box `i`, if it exists.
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

    /// The arm's capsules in the world at configuration `q` (UR3 order, then
    /// the tool), or the first invalid joint (see [`Obstacle::InvalidJoint`]).
    pub fn capsules(&self, q: &Joints) -> Result<heapless::Vec<Capsule, MAX_CAPSULES>, usize> {
        self.check_joints(q)?;
        let posed = self.pose(q);
        Ok(posed.caps[..self.capsule_count()].iter().copied().collect())
    }

    /// The clearance of configuration `q`: the smallest signed distance,
    /// minus the margin, metres, from any arm capsule (frames 1–6 and the
    /// tool) to any box and to the floor plane, and between the capsules of
    /// every checked self-collision pair; with the capsule and the obstacle
    /// that gave it.
    ///
    /// Signed distances: capsule–box as [`Capsule::signed_distance_to_aabb`]
    /// (negative inside), capsule–floor as [`Capsule::signed_distance_to_floor`],
    /// capsule–capsule as [`Capsule::signed_distance_to_capsule`]. On an
    /// exact tie, which of the tied pairs is reported depends on the bounds
    /// (deterministically).
    ///
    /// A configuration with a NaN, infinite or out-of-limits joint gives
    /// `distance = -∞` with [`Obstacle::InvalidJoint`], so it is never valid.
    ///
    /// Cost: one FK chain (six `math::sincos`), then bounding-sphere lower bounds
    /// skip every exact distance that cannot be the minimum.
    pub fn clearance(&self, q: &Joints) -> Clearance {
        self.evaluate(q, None)
    }

    /// `true` when `clearance(q).distance >= threshold` (exactly the same
    /// comparison), but stops at the first pair below the threshold and skips
    /// every pair whose lower bound is above it: the cheap test for state validity.
    pub fn clearance_at_least(&self, q: &Joints, threshold: f32) -> bool {
        self.evaluate(q, Some(threshold)).distance >= threshold
    }

    /// `clearance(q).distance >= 0`: collision-free with the margin, and within the limits.
    pub fn is_valid(&self, q: &Joints) -> bool {
        self.clearance_at_least(q, 0.0)
    }

    fn check_joints(&self, q: &Joints) -> Result<(), usize> {
        for (j, (&v, &[lo, hi])) in q.iter().zip(self.limits.position.iter()).enumerate() {
            // Written so that NaN fails too.
            if !(v >= lo && v <= hi) {
                return Err(j);
            }
        }
        Ok(())
    }

    #[inline]
    fn pose(&self, q: &Joints) -> Posed {
        let f = chain(
            &UR3.dh,
            &self.base,
            q,
            if UR3_FRAME6_AXIAL { DOF - 1 } else { DOF },
        );
        // Only the nonzero coordinates of the (constant) capsule endpoints
        // cost arithmetic: most endpoints lie on a frame axis.
        #[inline(always)]
        fn sparse(fr: &Frame, p: [f32; 3]) -> Vec3 {
            let mut v = fr.origin;
            if p[0] != 0.0 {
                v += fr.x * p[0];
            }
            if p[1] != 0.0 {
                v += fr.y * p[1];
            }
            if p[2] != 0.0 {
                v += fr.z * p[2];
            }
            v
        }
        let zero = Capsule::new(Vec3::ZERO, Vec3::ZERO, 0.0);
        let mut caps = [zero; MAX_CAPSULES];
        for (c, s) in caps.iter_mut().zip(UR3_CAPSULES.iter()) {
            let fr = &f[s.frame as usize];
            *c = Capsule::new(sparse(fr, s.p), sparse(fr, s.q), s.radius);
        }
        if let Some(t) = &self.tool {
            caps[TOOL_INDEX] =
                Capsule::new(f[DOF].origin, f[DOF].origin + f[DOF].z * t.length, t.radius);
        }
        let mut center = [Vec3::ZERO; MAX_CAPSULES];
        for i in 0..MAX_CAPSULES {
            center[i] = (caps[i].a + caps[i].b) * 0.5;
        }
        Posed { caps, center }
    }

    /// The minimum (`threshold = None`), or with `Some(t)` any result whose
    /// `distance < t` as soon as one is found, else the exact minimum.
    ///
    /// Three passes. (1) Every pair gets a lower bound from bounding spheres
    /// (segment midpoint, half length + radius): the signed distance to a box
    /// and between segments is 1-Lipschitz along a segment, so
    /// `d ≥ d(centre) − bound`; the same centre distances give an upper
    /// bound `d ≤ d(centre) − radius`. (2) The pair with the smallest lower
    /// bound is computed exactly. (3) Every other pair is computed exactly
    /// unless its lower bound is at least the best exact value so far or the
    /// smallest upper bound (plus [`BOUND_SLACK`] for rounding), so a skipped
    /// pair can never be smaller than the result.
    #[inline]
    fn evaluate(&self, q: &Joints, threshold: Option<f32>) -> Clearance {
        if let Err(j) = self.check_joints(q) {
            return Clearance {
                distance: f32::NEG_INFINITY,
                capsule: 0,
                obstacle: Obstacle::InvalidJoint(j),
            };
        }
        let m = self.margin;
        // Pairs whose lower bound (raw distance) is at least `cut` cannot matter.
        let cut = match threshold {
            Some(t) => t + m,
            None => f32::INFINITY,
        };
        let stop = threshold.unwrap_or(f32::NEG_INFINITY);
        let p = self.pose(q);
        // Capsules 0..UR3_STATIC_CAPSULES sit on frame 0: self-collision only.
        let moving = UR3_STATIC_CAPSULES..self.capsule_count();

        // The floor: exact and cheap.
        let mut floor = f32::INFINITY;
        let mut floor_cap = 0;
        for i in moving.clone() {
            let d = p.caps[i].signed_distance_to_floor();
            if d < floor {
                floor = d;
                floor_cap = i;
            }
        }
        if floor - m < stop {
            return Clearance {
                distance: floor - m,
                capsule: floor_cap,
                obstacle: Obstacle::Floor,
            };
        }

        // Pass 1: bounds. A pair whose lower bound is not below the smallest
        // upper bound so far can never be the minimum and is dropped (lower
        // bound +∞) without a square root; `seed` is the pair with the
        // smallest lower bound.
        let mut upper = floor;
        let mut seed_lb = floor;
        let mut seed = (floor_cap, Obstacle::Floor);
        let mut self_lb = [f32::INFINITY; MAX_PAIRS];
        for (n, &(i, j)) in self.pairs.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            let sq = (p.center[i] - p.center[j]).norm_squared();
            let (ri, hi) = (
                p.caps[i].radius + p.caps[j].radius,
                self.half[i] + self.half[j],
            );
            let t = fmin(upper, cut) + ri + hi + BOUND_SLACK;
            if t <= 0.0 || sq >= t * t {
                continue;
            }
            let dc = libm::sqrtf(sq) - ri;
            upper = fmin(upper, dc);
            self_lb[n] = dc - hi;
            if dc - hi < seed_lb {
                seed_lb = dc - hi;
                seed = (i, Obstacle::Capsule(j));
            }
        }
        let mut box_lb = [[f32::INFINITY; B]; MAX_CAPSULES];
        for i in moving.clone() {
            let (ctr, r, h) = (p.center[i], p.caps[i].radius, self.half[i]);
            for (k, bx) in self.boxes.iter().enumerate() {
                let sq = point_aabb_distance_squared(ctr, bx);
                let t = fmin(upper, cut) + r + h + BOUND_SLACK;
                if sq > 0.0 && (t <= 0.0 || sq >= t * t) {
                    continue;
                }
                let dc = bx.signed_distance_to_point(ctr) - r;
                upper = fmin(upper, dc);
                box_lb[i][k] = dc - h;
                if dc - h < seed_lb {
                    seed_lb = dc - h;
                    seed = (i, Obstacle::Box(k));
                }
            }
        }

        // Pass 2: the most promising pair, exactly.
        let exact = |i: usize, o: Obstacle| -> f32 {
            let c = &p.caps[i];
            match o {
                Obstacle::Box(k) => {
                    segment_aabb_signed_distance(c.a, c.b, &self.boxes[k]) - c.radius
                }
                Obstacle::Capsule(j) => {
                    let o = &p.caps[j];
                    segment_segment_distance(c.a, c.b, o.a, o.b) - c.radius - o.radius
                }
                _ => floor,
            }
        };
        let mut best = exact(seed.0, seed.1);
        let mut out = Clearance {
            distance: best - m,
            capsule: seed.0,
            obstacle: seed.1,
        };
        if best - m < stop {
            return out;
        }
        macro_rules! offer {
            ($d:expr, $c:expr, $o:expr) => {{
                let d = $d;
                if d < best {
                    best = d;
                    out.capsule = $c;
                    out.obstacle = $o;
                    if d - m < stop {
                        out.distance = d - m;
                        return out;
                    }
                }
            }};
        }

        // Pass 3: the rest, where the bounds allow a smaller value.
        match seed.1 {
            Obstacle::Box(k) => box_lb[seed.0][k] = f32::INFINITY,
            Obstacle::Capsule(j) => {
                if let Some(n) = self
                    .pairs
                    .iter()
                    .position(|&pr| pr == (seed.0 as u8, j as u8))
                {
                    self_lb[n] = f32::INFINITY;
                }
            }
            _ => {}
        }
        for (n, &(i, j)) in self.pairs.iter().enumerate() {
            if self_lb[n] < fmin(fmin(best, upper), cut) + BOUND_SLACK {
                let (i, j) = (i as usize, j as usize);
                offer!(exact(i, Obstacle::Capsule(j)), i, Obstacle::Capsule(j));
            }
        }
        for i in moving.clone() {
            for (k, &lb) in box_lb[i].iter().enumerate().take(self.boxes.len()) {
                if lb < fmin(fmin(best, upper), cut) + BOUND_SLACK {
                    offer!(exact(i, Obstacle::Box(k)), i, Obstacle::Box(k));
                }
            }
        }
        if seed.1 != Obstacle::Floor {
            offer!(floor, floor_cap, Obstacle::Floor);
        }
        out.distance = best - m;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::segment_segment_distance;
    use crate::scenes::{ALL, EXP1};
    use proptest::prelude::*;

    /// Every checked pair, exactly, no pruning: the reference for `clearance`.
    fn brute<const B: usize>(s: &Scene<B>, q: &Joints) -> f32 {
        let caps = s.capsules(q).unwrap();
        let mut best = f32::INFINITY;
        for (i, c) in caps.iter().enumerate().skip(UR3_STATIC_CAPSULES) {
            for k in 0..s.box_count() {
                best = best.min(c.signed_distance_to_aabb(s.box_at(k).unwrap()));
            }
            best = best.min(c.signed_distance_to_floor());
            let _ = i;
        }
        for &(i, j) in s.self_pairs() {
            let (a, b) = (caps[i as usize], caps[j as usize]);
            best = best.min(segment_segment_distance(a.a, a.b, b.a, b.b) - a.radius - b.radius);
        }
        best - s.margin()
    }

    /// The distance of the reported pair, recomputed.
    fn reported<const B: usize>(s: &Scene<B>, q: &Joints, c: &Clearance) -> f32 {
        let caps = s.capsules(q).unwrap();
        let a = caps[c.capsule];
        let d = match c.obstacle {
            Obstacle::Box(k) => a.signed_distance_to_aabb(s.box_at(k).unwrap()),
            Obstacle::Floor => a.signed_distance_to_floor(),
            Obstacle::Capsule(j) => a.signed_distance_to_capsule(&caps[j]),
            Obstacle::InvalidJoint(_) => f32::NEG_INFINITY,
        };
        d - s.margin()
    }

    fn cluttered() -> Scene<16> {
        let mut s: Scene<16> = Scene::from_spec(&EXP1).unwrap();
        s.add_box("shelf", [0.1, 0.1, 0.55], [0.5, 0.4, 0.6])
            .unwrap();
        s.add_box("post", [-0.3, -0.05, 0.0], [-0.25, 0.05, 0.9])
            .unwrap();
        s.add_box("overhead", [-0.4, -0.4, 0.95], [0.4, 0.4, 1.0])
            .unwrap();
        s.set_tool(Some(Tool {
            length: 0.12,
            radius: 0.025,
        }))
        .unwrap();
        s
    }

    fn joints() -> impl Strategy<Value = Joints> {
        let t = core::f32::consts::TAU;
        let pi = core::f32::consts::PI;
        [-t..t, -t..t, -pi..pi, -t..t, -t..t, -t..t]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        #[test]
        fn clearance_is_the_exact_minimum(q in joints()) {
            for s in [Scene::<16>::from_spec(&EXP1).unwrap(), cluttered()] {
                let c = s.clearance(&q);
                let b = brute(&s, &q);
                prop_assert!((c.distance - b).abs() < 1e-6, "pruned {} vs brute {}", c.distance, b);
                prop_assert!((reported(&s, &q, &c) - c.distance).abs() < 1e-6, "reported pair does not give the distance");
            }
        }

        #[test]
        fn clearance_at_least_agrees(q in joints(), t in -0.1f32..0.2) {
            let s = cluttered();
            let c = s.clearance(&q);
            prop_assert_eq!(s.clearance_at_least(&q, t), c.distance >= t);
            prop_assert_eq!(s.clearance_at_least(&q, c.distance), true);
            prop_assert_eq!(s.is_valid(&q), c.distance >= 0.0);
        }
    }

    #[test]
    fn invalid_joints_are_never_valid() {
        let s: Scene<8> = Scene::from_spec(&EXP1).unwrap();
        for (j, v) in [(0, f32::NAN), (2, 3.5), (4, f32::INFINITY), (5, -7.0)] {
            let mut q = EXP1.start_q;
            q[j] = v;
            let c = s.clearance(&q);
            assert_eq!(c.obstacle, Obstacle::InvalidJoint(j));
            assert_eq!(c.distance, f32::NEG_INFINITY);
            assert!(!s.is_valid(&q) && !s.clearance_at_least(&q, -1e30));
            assert_eq!(s.capsules(&q), Err(j));
        }
    }

    #[test]
    fn base_capsules_are_not_checked_against_boxes_or_floor() {
        // A box around the static base only, and the robot base below the floor plane.
        let mut s: Scene<2> = Scene::new([0.0, 0.0, 0.02], 0.0).unwrap();
        s.add_box("around_base", [-0.1, -0.1, 0.0], [0.1, 0.12, 0.06])
            .unwrap();
        let q = [
            0.0,
            -core::f32::consts::FRAC_PI_2,
            0.0,
            -core::f32::consts::FRAC_PI_2,
            0.0,
            0.0,
        ];
        let c = s.clearance(&q);
        assert!(c.capsule >= UR3_STATIC_CAPSULES);
        // The shoulder (frame 1) does reach into that box.
        assert_eq!(c.obstacle, Obstacle::Box(0));
        assert_eq!(s.capsule_name(c.capsule), Some("shoulder"));
    }

    #[test]
    fn base_pose_moves_the_arm() {
        let q = [
            0.0,
            -core::f32::consts::FRAC_PI_2,
            0.0,
            -core::f32::consts::FRAC_PI_2,
            0.0,
            0.0,
        ];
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
        assert!(core::mem::size_of::<Scene<16>>() <= 16 * (24 + NAME_LEN + 8) + 350);
    }
}
