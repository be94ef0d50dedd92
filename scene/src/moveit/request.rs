//! `moveit_msgs/MotionPlanRequest`: the start state, the goals, the planner
//! settings; and, given a robot's joints, the start and joint goals as
//! positions in the robot's joint order.

use super::msg::{ConstraintsMsg, MotionPlanRequestMsg, RobotState};
use super::pose::Pose;
use super::{REQUEST, Shape, finite, pose_of, quaternion, refuse_content, shape_of};
use crate::Error;

/// How far, radians, a joint the robot model fixes may be from its fixed
/// value in a start state (MotionBenchMaker's gripper joints are at 0, as
/// the model fixes them).
pub const FIXED_JOINT_TOLERANCE: f64 = 1e-6;

/// A joint position given by name, radians (metres for a prismatic joint).
#[derive(Clone, Debug, PartialEq)]
pub struct NamedJoint {
    /// The joint's name.
    pub name: String,
    /// Its position.
    pub position: f64,
}

/// One `moveit_msgs/JointConstraint` of a goal.
#[derive(Clone, Debug, PartialEq)]
pub struct JointGoal {
    /// The joint's name.
    pub name: String,
    /// The goal position, radians.
    pub position: f64,
    /// How far above `position` the joint may end, radians (`>= 0`).
    pub tolerance_above: f64,
    /// How far below `position` the joint may end, radians (`>= 0`).
    pub tolerance_below: f64,
}

/// A pose goal: a position constraint and an orientation constraint on one link.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseGoal {
    /// The constrained link.
    pub link: String,
    /// The frame both constraints are given in (`""`: the planning frame);
    /// see [`PlanningScene::frame`](super::PlanningScene::frame).
    pub frame: String,
    /// The link's origin and orientation in `frame`: the orientation
    /// constraint's quaternion, and the position region's centre less the
    /// `target_point_offset` turned by that orientation.
    pub pose: Pose,
    /// The region the target point must reach (the position tolerance),
    /// centred on `region_pose`.
    pub region: Shape,
    /// The region's pose in `frame`.
    pub region_pose: Pose,
    /// The orientation tolerances about x, y, z, radians (`>= 0`).
    pub orientation_tolerance: [f64; 3],
    /// How the tolerances are read: 0 Euler angles, 1 rotation vector.
    pub parameterization: u8,
}

/// One entry of `goal_constraints`, as the file gives it.
#[derive(Clone, Debug, PartialEq)]
pub enum GoalSpec {
    /// Joint constraints, by joint name.
    Joints(Vec<JointGoal>),
    /// A pose of a link.
    Pose(PoseGoal),
}

/// A `moveit_msgs/MotionPlanRequest`, read and checked (see the
/// `moveit` module docs for what is refused).
#[derive(Clone, Debug, PartialEq)]
pub struct MotionPlanRequest {
    /// The planning group (`manipulator`).
    pub group_name: String,
    /// The planner MoveIt was asked for (recorded, not used).
    pub planner_id: String,
    /// The planning pipeline (recorded, not used).
    pub pipeline_id: String,
    /// Attempts MoveIt was asked to make (recorded, not used).
    pub num_planning_attempts: u32,
    /// Seconds MoveIt was given (`>= 0`).
    pub allowed_planning_time: f64,
    /// Fraction of the velocity limits, `0..=1` (0: MoveIt's default, 1).
    pub max_velocity_scaling_factor: f64,
    /// Fraction of the acceleration limits, `0..=1` (0: MoveIt's default, 1).
    pub max_acceleration_scaling_factor: f64,
    /// `start_state.joint_state`, in file order.
    pub start: Vec<NamedJoint>,
    /// `goal_constraints`, one goal per entry (MoveIt: any of them).
    pub goals: Vec<GoalSpec>,
}

/// A joint of the robot model: its name and position limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimit<'a> {
    /// The joint's name (as in the URDF).
    pub name: &'a str,
    /// Lowest position, radians.
    pub lower: f64,
    /// Highest position, radians.
    pub upper: f64,
}

/// The joints of a robot model, for [`MotionPlanRequest::resolve`].
#[derive(Clone, Copy, Debug)]
pub struct RobotJoints<'a> {
    /// The planning group's name (`""`: not checked).
    pub group: &'a str,
    /// The planned joints, in the model's order.
    pub arm: &'a [JointLimit<'a>],
    /// Joints the model holds fixed, with their values (a gripper's).
    pub fixed: &'a [(&'a str, f64)],
}

/// A goal in the robot's terms.
#[derive(Clone, Debug, PartialEq)]
pub enum Goal {
    /// Joint positions in the robot's [`arm`](RobotJoints::arm) order, within its limits.
    Joints(Vec<f64>),
    /// A link pose (unchanged from the file: the IK goal set turns it into joints).
    Pose(PoseGoal),
}

/// A request in the robot's terms: see [`MotionPlanRequest::resolve`].
#[derive(Clone, Debug, PartialEq)]
pub struct Resolved {
    /// Start positions in the robot's arm order, within its limits.
    pub start: Vec<f64>,
    /// The goals, in file order.
    pub goals: Vec<Goal>,
}

/// A robot state's joints by name, checked: no attached objects, no
/// multi-DOF joints, one position per name, names not repeated, finite
/// positions; with `at_rest`, velocities all 0.
pub(crate) fn named_joints(
    rs: &RobotState,
    at: &str,
    at_rest: bool,
) -> Result<Vec<NamedJoint>, Error> {
    refuse_content(
        &rs.attached_collision_objects,
        &format!("{at}.attached_collision_objects"),
        "attached objects are not supported",
    )?;
    refuse_content(
        &rs.multi_dof_joint_state,
        &format!("{at}.multi_dof_joint_state"),
        "multi-DOF joints are not supported",
    )?;
    let js = &rs.joint_state;
    let at = format!("{at}.joint_state");
    if js.position.len() != js.name.len() {
        return Err(Error::field(
            format!("{at}.position"),
            format!(
                "{} positions for {} names",
                js.position.len(),
                js.name.len()
            ),
        ));
    }
    if !js.velocity.is_empty() && js.velocity.len() != js.name.len() {
        return Err(Error::field(
            format!("{at}.velocity"),
            format!(
                "{} velocities for {} names",
                js.velocity.len(),
                js.name.len()
            ),
        ));
    }
    let mut out: Vec<NamedJoint> = Vec::with_capacity(js.name.len());
    for (i, (name, &p)) in js.name.iter().zip(&js.position).enumerate() {
        if out.iter().any(|j| &j.name == name) {
            return Err(Error::field(
                format!("{at}.name[{i}]"),
                format!("joint '{name}' is given twice"),
            ));
        }
        let position = finite(p, || format!("{at}.position[{i}]"))?;
        if at_rest && js.velocity.get(i).is_some_and(|&v| v != 0.0) {
            return Err(Error::field(
                format!("{at}.velocity[{i}]"),
                format!(
                    "{} rad/s on '{name}': a moving start is not supported (paths start at rest)",
                    js.velocity[i]
                ),
            ));
        }
        out.push(NamedJoint {
            name: name.clone(),
            position,
        });
    }
    Ok(out)
}

impl MotionPlanRequest {
    /// Parses and checks the YAML text of a `moveit_msgs/MotionPlanRequest`.
    pub fn parse(text: &str) -> Result<Self, Error> {
        let m: MotionPlanRequestMsg = super::from_yaml(text, REQUEST)?;
        build(m)
    }

    /// Reads (at most [`MAX_FILE_BYTES`](crate::MAX_FILE_BYTES)), parses and checks a file.
    pub fn read(path: &std::path::Path) -> Result<Self, Error> {
        Self::parse(&crate::read_text(path)?)
    }

    /// The start and the goals in `robot`'s terms: every start joint known
    /// to the robot (a planned joint within its limits, or a fixed joint at
    /// its value within [`FIXED_JOINT_TOLERANCE`]), every planned joint given;
    /// every joint goal constrains every planned joint, within its limits
    /// (a fixed joint's constraint must hold its fixed value); the group,
    /// if `robot.group` is not empty, is the request's. Errors name the element.
    pub fn resolve(&self, robot: &RobotJoints) -> Result<Resolved, Error> {
        if !robot.group.is_empty() && !self.group_name.is_empty() && self.group_name != robot.group
        {
            return Err(Error::field(
                "group_name",
                format!(
                    "'{}', but the robot model plans the group '{}'",
                    self.group_name, robot.group
                ),
            ));
        }
        let at = "start_state.joint_state";
        let mut start: Vec<Option<f64>> = vec![None; robot.arm.len()];
        for (i, j) in self.start.iter().enumerate() {
            match joint_of(robot, &j.name) {
                Some(Known::Arm(k)) => {
                    within(&robot.arm[k], j.position, || format!("{at}.position[{i}]"))?;
                    start[k] = Some(j.position);
                }
                Some(Known::Fixed(v)) => {
                    if (j.position - v).abs() > FIXED_JOINT_TOLERANCE {
                        return Err(Error::field(
                            format!("{at}.position[{i}]"),
                            format!(
                                "{} on '{}', which the robot model fixes at {v}",
                                j.position, j.name
                            ),
                        ));
                    }
                }
                None => return Err(unknown_joint(&format!("{at}.name[{i}]"), &j.name, robot)),
            }
        }
        let start = complete(start, robot, |name| {
            Error::field(at, format!("no position for joint '{name}'"))
        })?;
        let mut goals = Vec::with_capacity(self.goals.len());
        for (g, spec) in self.goals.iter().enumerate() {
            goals.push(match spec {
                GoalSpec::Pose(p) => Goal::Pose(p.clone()),
                GoalSpec::Joints(js) => {
                    let at = format!("goal_constraints[{g}].joint_constraints");
                    let mut q: Vec<Option<f64>> = vec![None; robot.arm.len()];
                    for (i, j) in js.iter().enumerate() {
                        match joint_of(robot, &j.name) {
                            Some(Known::Arm(k)) => {
                                within(&robot.arm[k], j.position, || {
                                    format!("{at}[{i}].position")
                                })?;
                                q[k] = Some(j.position);
                            }
                            Some(Known::Fixed(v)) => {
                                let slack = FIXED_JOINT_TOLERANCE;
                                if v < j.position - j.tolerance_below - slack
                                    || v > j.position + j.tolerance_above + slack
                                {
                                    return Err(Error::field(
                                        format!("{at}[{i}]"),
                                        format!(
                                            "asks {} for '{}', which the robot model fixes at {v}",
                                            j.position, j.name
                                        ),
                                    ));
                                }
                            }
                            None => {
                                return Err(unknown_joint(
                                    &format!("{at}[{i}].joint_name"),
                                    &j.name,
                                    robot,
                                ));
                            }
                        }
                    }
                    Goal::Joints(complete(q, robot, |name| {
                        Error::field(
                            format!("goal_constraints[{g}]"),
                            format!(
                                "no constraint on joint '{name}' (a joint goal must give every planned joint)"
                            ),
                        )
                    })?)
                }
            });
        }
        Ok(Resolved { start, goals })
    }
}

enum Known {
    Arm(usize),
    Fixed(f64),
}

fn joint_of(robot: &RobotJoints, name: &str) -> Option<Known> {
    if let Some(k) = robot.arm.iter().position(|j| j.name == name) {
        return Some(Known::Arm(k));
    }
    robot
        .fixed
        .iter()
        .find(|f| f.0 == name)
        .map(|f| Known::Fixed(f.1))
}

fn unknown_joint(at: &str, name: &str, robot: &RobotJoints) -> Error {
    let arm: Vec<&str> = robot.arm.iter().map(|j| j.name).collect();
    let mut known = arm.join(", ");
    if !robot.fixed.is_empty() {
        let fixed: Vec<&str> = robot.fixed.iter().map(|f| f.0).collect();
        known = format!("{known}; fixed: {}", fixed.join(", "));
    }
    Error::field(
        at,
        format!("unknown joint '{name}' (the robot's joints: {known})"),
    )
}

fn within(j: &JointLimit, x: f64, at: impl FnOnce() -> String) -> Result<(), Error> {
    if x >= j.lower && x <= j.upper {
        Ok(())
    } else {
        Err(Error::field(
            at(),
            format!(
                "{x} rad is outside the limits of '{}', [{}, {}]",
                j.name, j.lower, j.upper
            ),
        ))
    }
}

fn complete(
    q: Vec<Option<f64>>,
    robot: &RobotJoints,
    missing: impl FnOnce(&str) -> Error,
) -> Result<Vec<f64>, Error> {
    if let Some(k) = q.iter().position(Option::is_none) {
        return Err(missing(robot.arm[k].name));
    }
    Ok(q.into_iter().flatten().collect())
}

fn build(m: MotionPlanRequestMsg) -> Result<MotionPlanRequest, Error> {
    let start = named_joints(&m.start_state, "start_state", true)?;
    if !constraints_empty(&m.path_constraints) {
        return Err(Error::field(
            "path_constraints",
            "path constraints are not supported",
        ));
    }
    refuse_content(
        &m.trajectory_constraints,
        "trajectory_constraints",
        "trajectory constraints are not supported",
    )?;
    refuse_content(
        &m.reference_trajectories,
        "reference_trajectories",
        "reference trajectories are not supported",
    )?;
    if !m.cartesian_speed_end_effector_link.is_empty()
        || !m.cartesian_speed_limited_link.is_empty()
        || m.max_cartesian_speed != 0.0
    {
        return Err(Error::field(
            "max_cartesian_speed",
            "Cartesian speed limits are not supported",
        ));
    }
    let allowed_planning_time = finite(m.allowed_planning_time, || {
        "allowed_planning_time".to_string()
    })?;
    if allowed_planning_time < 0.0 {
        return Err(Error::field(
            "allowed_planning_time",
            format!("{allowed_planning_time} s is negative"),
        ));
    }
    for (name, x) in [
        ("max_velocity_scaling_factor", m.max_velocity_scaling_factor),
        (
            "max_acceleration_scaling_factor",
            m.max_acceleration_scaling_factor,
        ),
    ] {
        if !(0.0..=1.0).contains(&x) {
            return Err(Error::field(name, format!("{x} is not within 0..=1")));
        }
    }
    if m.goal_constraints.is_empty() {
        return Err(Error::field("goal_constraints", "empty: no goal"));
    }
    let goals = m
        .goal_constraints
        .iter()
        .enumerate()
        .map(|(g, c)| goal(c, &format!("goal_constraints[{g}]")))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(MotionPlanRequest {
        group_name: m.group_name,
        planner_id: m.planner_id,
        pipeline_id: m.pipeline_id,
        num_planning_attempts: m.num_planning_attempts,
        allowed_planning_time,
        max_velocity_scaling_factor: m.max_velocity_scaling_factor,
        max_acceleration_scaling_factor: m.max_acceleration_scaling_factor,
        start,
        goals,
    })
}

fn constraints_empty(c: &ConstraintsMsg) -> bool {
    c.joint_constraints.is_empty()
        && c.position_constraints.is_empty()
        && c.orientation_constraints.is_empty()
        && super::msg::is_empty(&c.visibility_constraints)
}

fn tolerance(x: f64, at: impl Fn() -> String) -> Result<f64, Error> {
    let x = finite(x, &at)?;
    if x < 0.0 {
        return Err(Error::field(at(), format!("{x} is negative")));
    }
    Ok(x)
}

fn goal(c: &ConstraintsMsg, at: &str) -> Result<GoalSpec, Error> {
    refuse_content(
        &c.visibility_constraints,
        &format!("{at}.visibility_constraints"),
        "visibility constraints are not supported",
    )?;
    let (nj, np, no) = (
        c.joint_constraints.len(),
        c.position_constraints.len(),
        c.orientation_constraints.len(),
    );
    if nj > 0 {
        if np + no > 0 {
            return Err(Error::field(
                at,
                "joint constraints together with position or orientation constraints are not supported",
            ));
        }
        let mut out: Vec<JointGoal> = Vec::with_capacity(nj);
        for (i, j) in c.joint_constraints.iter().enumerate() {
            let ja = format!("{at}.joint_constraints[{i}]");
            if out.iter().any(|o| o.name == j.joint_name) {
                return Err(Error::field(
                    format!("{ja}.joint_name"),
                    format!("joint '{}' is constrained twice", j.joint_name),
                ));
            }
            out.push(JointGoal {
                name: j.joint_name.clone(),
                position: finite(j.position, || format!("{ja}.position"))?,
                tolerance_above: tolerance(j.tolerance_above, || format!("{ja}.tolerance_above"))?,
                tolerance_below: tolerance(j.tolerance_below, || format!("{ja}.tolerance_below"))?,
            });
        }
        return Ok(GoalSpec::Joints(out));
    }
    match (np, no) {
        (0, 0) => Err(Error::field(at, "no constraint: an empty goal")),
        (1, 1) => pose_goal(c, at),
        (1, 0) => Err(Error::field(
            at,
            "a position constraint without an orientation constraint is not supported (a pose goal needs both)",
        )),
        (0, 1) => Err(Error::field(
            at,
            "an orientation constraint without a position constraint is not supported (a pose goal needs both)",
        )),
        _ => Err(Error::field(
            at,
            format!(
                "{np} position and {no} orientation constraints: one of each (one link's pose) is supported"
            ),
        )),
    }
}

fn pose_goal(c: &ConstraintsMsg, at: &str) -> Result<GoalSpec, Error> {
    let p = &c.position_constraints[0];
    let o = &c.orientation_constraints[0];
    let pa = format!("{at}.position_constraints[0]");
    let oa = format!("{at}.orientation_constraints[0]");
    if p.link_name.is_empty() {
        return Err(Error::field(format!("{pa}.link_name"), "empty"));
    }
    if o.link_name != p.link_name {
        return Err(Error::field(
            format!("{oa}.link_name"),
            format!(
                "'{}', but the position constraint is on '{}': one link's pose is supported",
                o.link_name, p.link_name
            ),
        ));
    }
    if o.header.frame_id != p.header.frame_id {
        return Err(Error::field(
            format!("{oa}.header.frame_id"),
            format!(
                "'{}', but the position constraint is in '{}': both must be in one frame",
                o.header.frame_id, p.header.frame_id
            ),
        ));
    }
    let whose = format!(" (link '{}')", p.link_name);
    let region = &p.constraint_region;
    let ra = format!("{pa}.constraint_region");
    refuse_content(
        &region.meshes,
        &format!("{ra}.meshes"),
        &format!("mesh regions are not supported{whose}"),
    )?;
    refuse_content(
        &region.mesh_poses,
        &format!("{ra}.mesh_poses"),
        &format!("mesh regions are not supported{whose}"),
    )?;
    if region.primitives.len() != 1 || region.primitive_poses.len() != 1 {
        return Err(Error::field(
            format!("{ra}.primitives"),
            format!(
                "{} primitives with {} poses: one region (one primitive and its pose) is supported{whose}",
                region.primitives.len(),
                region.primitive_poses.len()
            ),
        ));
    }
    let shape = shape_of(
        &region.primitives[0],
        &format!("{ra}.primitives[0]"),
        &whose,
    )?;
    let region_pose = pose_of(
        &region.primitive_poses[0],
        &format!("{ra}.primitive_poses[0]"),
        &whose,
    )?;
    let orientation = quaternion(o.orientation.0, &format!("{oa}.orientation"), &whose)?;
    let mut offset = [0.0; 3];
    for (k, (d, &x)) in offset.iter_mut().zip(&p.target_point_offset.0).enumerate() {
        *d = finite(x, || format!("{pa}.target_point_offset[{k}]"))?;
    }
    // The target point is the link's point at `offset`: the link's origin is
    // the region's centre less the offset turned by the link's orientation.
    let turned = Pose {
        position: [0.0; 3],
        orientation,
    }
    .transform_point(offset);
    let mut position = [0.0; 3];
    for (k, p) in position.iter_mut().enumerate() {
        *p = finite(region_pose.position[k] - turned[k], || {
            format!("{pa}.target_point_offset[{k}] (the link's origin)")
        })?;
    }
    let mut tol = [0.0; 3];
    for (k, (t, x)) in tol
        .iter_mut()
        .zip([
            o.absolute_x_axis_tolerance,
            o.absolute_y_axis_tolerance,
            o.absolute_z_axis_tolerance,
        ])
        .enumerate()
    {
        let axis = ["x", "y", "z"][k];
        *t = tolerance(x, || format!("{oa}.absolute_{axis}_axis_tolerance"))?;
    }
    if o.parameterization > 1 {
        return Err(Error::field(
            format!("{oa}.parameterization"),
            format!(
                "{} is not 0 (Euler angles) or 1 (rotation vector)",
                o.parameterization
            ),
        ));
    }
    Ok(GoalSpec::Pose(PoseGoal {
        link: p.link_name.clone(),
        frame: p.header.frame_id.clone(),
        pose: Pose {
            position,
            orientation,
        },
        region: shape,
        region_pose,
        orientation_tolerance: tol,
        parameterization: o.parameterization,
    }))
}
