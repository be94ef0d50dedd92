//! The planning problem: a scene, a start, a goal and the settings, and
//! one planning run of it. Every front end (`urplan plan`, `run`, `ur run`,
//! `bench`, `bench suite`, the plots, Python) builds a [`Problem`] and
//! calls [`Problem::plan`], so the same problem plans to the same goal set
//! and, for the same seed, the same path.

use core::fmt;
use std::time::Instant;

use serde::{Serialize, Serializer};
use urplan_core::collision::Obstacle;
use urplan_core::kinematics::{Joints, LimitError, UR3, check_rotation, pose_from_parts};
use urplan_core::plan::{
    Algorithm, Capacity, GoalSet, GoalTurns, Outcome, POSE_GOALS, Planner, Settings, Stats, Status,
};
use urplan_core::space::{Contact, GoalError as CoreGoalError, JointSpace, MOTION_EPS, PointSpace};

use crate::scene_file::LoadedScene;

/// Nodes per tree of the host planner.
pub const HOST_NODES: usize = 4096;
/// Waypoints of the host planner's paths.
pub const HOST_PATH: usize = 128;

/// The host planner for a space of dimension `D`.
pub type HostPlanner<const D: usize> = Planner<D, HOST_NODES, HOST_PATH>;

/// The goal set of a joint-space problem.
pub type JointGoals = GoalSet<6, POSE_GOALS>;

/// Which configuration space a problem is planned in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SpaceKind {
    /// The UR3's six joints, whole-arm collision checking.
    #[default]
    Joint,
    /// The flange point in 3-D among the boxes (the thesis's method).
    Point3d,
    /// The flange point in the top view (x, y) among the boxes spanning its height range.
    Point2d,
}

impl SpaceKind {
    /// Name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SpaceKind::Joint => "joint",
            SpaceKind::Point3d => "point3d",
            SpaceKind::Point2d => "point2d",
        }
    }
}

/// The name of an algorithm as on the command line: `rrt` or `connect`.
pub fn algorithm_name(a: Algorithm) -> &'static str {
    match a {
        Algorithm::Rrt => "rrt",
        Algorithm::RrtConnect => "connect",
    }
}

/// What a problem plans to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Goal {
    /// One joint configuration, radians (joint space only).
    Joints(Joints),
    /// A flange pose in the world: its IK solutions nearest the start (and
    /// their turns, see [`GoalTurns`]); `listed` is the configuration the
    /// problem gives for the pose (a suite problem's `goal_q`), tried first.
    /// Point spaces plan to its position.
    Pose {
        /// Flange position in the world, metres.
        position: [f32; 3],
        /// Flange rotation in the world, row-major.
        rotation: [[f32; 3]; 3],
        /// The problem's own configuration for the pose, if any.
        listed: Option<Joints>,
    },
}

/// How to take a scene's goal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SceneGoal {
    /// The scene's `goal_q` if it gives one, otherwise its goal pose.
    #[default]
    Default,
    /// The scene's `goal_q` alone (a joint goal).
    Joints,
    /// The scene's goal pose, with its `goal_q` (if any) listed first.
    Pose,
}

impl SceneGoal {
    /// The goal this choice takes from `loaded` for a problem in `space`
    /// (point spaces plan to the pose's position).
    pub fn goal(self, loaded: &LoadedScene, space: SpaceKind) -> Result<Goal, GoalError> {
        let pose = Goal::Pose {
            position: loaded.goal_position,
            rotation: loaded.goal_rotation,
            listed: loaded.goal_q,
        };
        match (self, loaded.goal_q) {
            (SceneGoal::Joints, None) => Err(GoalError::NoGoalQ),
            (SceneGoal::Joints, Some(q)) => Ok(Goal::Joints(q)),
            (SceneGoal::Default, Some(q)) if space == SpaceKind::Joint => Ok(Goal::Joints(q)),
            _ => Ok(pose),
        }
    }
}

/// How a problem is planned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanSettings {
    /// The planner.
    pub algorithm: Algorithm,
    /// The configuration space.
    pub space: SpaceKind,
    /// The planner's settings.
    pub planner: Settings,
    /// Whether a pose goal's solutions join turned by 2π, as a later stage.
    pub goal_turns: GoalTurns,
}

impl PlanSettings {
    /// RRT-Connect in `space` with the planner's defaults and staged turns;
    /// point spaces, in metres, step 0.05 m (the UR3 reaches 0.5 m).
    pub fn new(space: SpaceKind) -> Self {
        let mut planner = Settings::default();
        if space != SpaceKind::Joint {
            planner.step = 0.05;
        }
        Self {
            algorithm: Algorithm::RrtConnect,
            space,
            planner,
            goal_turns: GoalTurns::default(),
        }
    }
}

impl Default for PlanSettings {
    fn default() -> Self {
        Self::new(SpaceKind::Joint)
    }
}

/// Which robot part is closest to which obstacle, by name.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NamedContact {
    /// The robot's capsule (`elbow`, `wrist3`, ...).
    pub capsule: String,
    /// The obstacle: a box's name, `floor`, or a capsule (self-collision).
    pub obstacle: String,
}

impl fmt::Display for NamedContact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "capsule {} against {}", self.capsule, self.obstacle)
    }
}

/// Why a goal could not be planned to.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum GoalError {
    /// The goal set could not be built: no IK solution, a configuration
    /// out of the limits, no goal given, the set's capacity.
    Set(CoreGoalError),
    /// Every goal configuration collides: the best one's clearance and contact.
    InCollision {
        /// Its clearance, metres.
        clearance: f32,
        /// Where it is smallest.
        contact: NamedContact,
    },
    /// A goal rotation that is not a rotation.
    Rotation(urplan_core::kinematics::RotationError),
    /// A joint goal for a problem in a point space.
    JointsInPointSpace,
    /// The scene has no `goal_q` for a joint goal.
    NoGoalQ,
}

impl fmt::Display for GoalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GoalError::Set(e) => write!(f, "{e}"),
            GoalError::InCollision { clearance, contact } => write!(
                f,
                "every goal configuration collides; the best has clearance {clearance:.4} m, {contact}"
            ),
            GoalError::Rotation(e) => write!(f, "goal rotation: {e}"),
            GoalError::JointsInPointSpace => {
                f.write_str("a joint goal needs the joint space (--space joint)")
            }
            GoalError::NoGoalQ => f.write_str("the scene gives no goal_q for a joint goal"),
        }
    }
}

impl std::error::Error for GoalError {}

/// Why a start could not be planned from.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum StartError {
    /// The start breaks the joint limits.
    OutOfLimits(LimitError),
    /// The start is in collision, out of bounds or closer than
    /// [`MOTION_EPS`] to an obstacle: its clearance and (in joint space) contact.
    Invalid {
        /// Its clearance, metres.
        clearance: f32,
        /// Where it is smallest (joint space only).
        contact: Option<NamedContact>,
    },
}

impl fmt::Display for StartError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StartError::OutOfLimits(e) => write!(f, "start configuration: {e}"),
            StartError::Invalid {
                clearance,
                contact: Some(c),
            } => {
                write!(f, "start configuration: clearance {clearance:.4} m, {c}")?;
                if *clearance >= 0.0 {
                    write!(
                        f,
                        " (below MOTION_EPS = {MOTION_EPS} m: no certified motion can start there)"
                    )?;
                }
                Ok(())
            }
            StartError::Invalid {
                clearance,
                contact: None,
            } if (0.0..MOTION_EPS).contains(clearance) => write!(
                f,
                "the start's clearance {clearance:.6} m is below {MOTION_EPS} m (MOTION_EPS): no certified motion can start there"
            ),
            StartError::Invalid { clearance, .. } => write!(
                f,
                "the start is invalid: clearance {clearance:.4} m of the flange point"
            ),
        }
    }
}

impl std::error::Error for StartError {}

/// Why a planning run gave no path.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum PlanError {
    /// The goal.
    Goal(GoalError),
    /// The start.
    Start(StartError),
    /// The planner found every goal of the set invalid (in collision, out
    /// of bounds, or within [`MOTION_EPS`] of an obstacle).
    InvalidGoal {
        /// The best goal's clearance, metres (`-∞`: none in bounds).
        clearance: f32,
        /// Where it is smallest (joint space only).
        contact: Option<NamedContact>,
    },
    /// No path within this many samples.
    IterationLimit {
        /// Samples drawn.
        samples: u32,
    },
    /// A fixed capacity ran out first.
    Capacity(Capacity),
    /// A planner setting cannot work.
    Settings {
        /// The setting, e.g. `step`.
        field: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// The final guard refused an edge (a planner defect, never expected).
    Uncertified {
        /// 0-based index of the edge's first waypoint.
        edge: usize,
    },
}

impl fmt::Display for PlanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlanError::Goal(e) => write!(f, "{e}"),
            PlanError::Start(e) => write!(f, "{e}"),
            PlanError::InvalidGoal { clearance, .. } if (0.0..MOTION_EPS).contains(clearance) => {
                write!(
                    f,
                    "the best goal's clearance {clearance:.6} m is below {MOTION_EPS} m (MOTION_EPS): no certified motion can end there"
                )
            }
            PlanError::InvalidGoal {
                clearance,
                contact: Some(c),
            } if clearance.is_finite() => {
                write!(f, "the goal is invalid: clearance {clearance:.4} m, {c}")
            }
            PlanError::InvalidGoal { clearance, .. } if clearance.is_finite() => write!(
                f,
                "the goal is invalid: clearance {clearance:.4} m of the flange point"
            ),
            PlanError::InvalidGoal { .. } => {
                f.write_str("the goal is invalid (outside the bounds)")
            }
            PlanError::IterationLimit { samples } => write!(
                f,
                "no path within {samples} samples (raise --max-iterations)"
            ),
            PlanError::Capacity(c) => write!(
                f,
                "the planner ran out of {} before a path was found",
                match c {
                    Capacity::Tree => "tree nodes",
                    Capacity::Path => "path waypoints",
                    Capacity::Goals => "goal slots",
                }
            ),
            PlanError::Settings { field, reason } => write!(f, "invalid setting {field}: {reason}"),
            PlanError::Uncertified { edge } => write!(
                f,
                "edge {edge} of the path failed its final certification (a planner defect); no path returned"
            ),
        }
    }
}

impl std::error::Error for PlanError {}

/// Waypoints (or goals) in the problem's space: joint radians or point metres.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Waypoints {
    /// Joint configurations, radians.
    Joint(Vec<Joints>),
    /// Flange points in 3-D, metres.
    Point3(Vec<[f32; 3]>),
    /// Flange points in the top view, metres.
    Point2(Vec<[f32; 2]>),
}

impl Waypoints {
    /// Number of waypoints.
    pub fn len(&self) -> usize {
        match self {
            Waypoints::Joint(v) => v.len(),
            Waypoints::Point3(v) => v.len(),
            Waypoints::Point2(v) => v.len(),
        }
    }

    /// `true` when there is none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The joint configurations (`None` in a point space).
    pub fn joints(&self) -> Option<&[Joints]> {
        match self {
            Waypoints::Joint(v) => Some(v),
            _ => None,
        }
    }

    /// Each waypoint's coordinates.
    pub fn rows(&self) -> Vec<&[f32]> {
        match self {
            Waypoints::Joint(v) => v.iter().map(|q| &q[..]).collect(),
            Waypoints::Point3(v) => v.iter().map(|q| &q[..]).collect(),
            Waypoints::Point2(v) => v.iter().map(|q| &q[..]).collect(),
        }
    }
}

/// The goal set a run planned to.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GoalSetReport {
    /// How many of [`goals`](Self::goals) form the first stage.
    pub first_stage: usize,
    /// Every goal, the first stage first.
    pub goals: Waypoints,
}

/// The planner's statistics as the reports name them.
#[derive(Serialize)]
struct StatsJson {
    iterations: u32,
    nodes: [u32; 2],
    state_checks: u32,
    clearance_evals: u32,
    shortcut_evals: u32,
    path_length: f32,
    path_length_raw: f32,
}

fn outcome_fields<S: Serializer>(o: &Outcome, s: S) -> Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    struct OutcomeJson {
        status: &'static str,
        #[serde(flatten)]
        stats: StatsJson,
    }
    let Stats {
        iterations,
        nodes,
        state_checks,
        clearance_evals,
        shortcut_evals,
        path_length,
        path_length_raw,
    } = o.stats;
    OutcomeJson {
        status: o.status.name(),
        stats: StatsJson {
            iterations,
            nodes,
            state_checks,
            clearance_evals,
            shortcut_evals,
            path_length,
            path_length_raw,
        },
    }
    .serialize(s)
}

/// Serializes a value by its `Display` (errors and outcomes in reports).
pub fn display<T: fmt::Display, S: Serializer>(x: &T, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(x)
}

/// An optional value by its `Display` (`null` when none).
pub fn display_opt<T: fmt::Display, S: Serializer>(x: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
    match x {
        Some(x) => s.collect_str(x),
        None => s.serialize_none(),
    }
}

/// One planning run's result (`urplan plan --json` is this object).
#[derive(Clone, Debug, Serialize)]
pub struct PlanReport {
    /// Status and statistics (`status`, `iterations`, `nodes`, ...).
    #[serde(flatten, serialize_with = "outcome_fields")]
    pub outcome: Outcome,
    /// Why it gave no path (`None` when solved).
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "display_opt"
    )]
    pub error: Option<PlanError>,
    /// Wall-clock time of building the goal set (IK), planning and shortcutting, seconds.
    pub planning_time_s: f64,
    /// Bytes of the planner's state.
    pub planner_bytes: usize,
    /// The goal set planned to (empty when it could not be built).
    pub goal_set: GoalSetReport,
    /// The shortcut path.
    pub path: Waypoints,
    /// The path as found.
    pub path_raw: Waypoints,
}

impl PlanReport {
    /// `true` when the run found a path.
    pub fn solved(&self) -> bool {
        self.outcome.status == Status::Solved
    }

    /// The joint path of a solved joint-space run, or why there is none.
    pub fn joint_path(&self) -> Result<&[Joints], PlanError> {
        match (&self.error, self.path.joints()) {
            (Some(e), _) => Err(e.clone()),
            (None, Some(p)) => Ok(p),
            (None, None) => Err(PlanError::Goal(GoalError::JointsInPointSpace)),
        }
    }

    /// The one line of a run that gave no path, `plan: STATUS: why`, as the
    /// CLI and Python say it (`None` when solved).
    pub fn failure(&self) -> Option<Failure<'_>> {
        self.error.as_ref().map(|error| Failure {
            status: self.outcome.status,
            error,
        })
    }
}

/// `plan: InvalidGoal: every goal configuration collides; ...`.
#[derive(Clone, Copy, Debug)]
pub struct Failure<'a> {
    /// The run's status.
    pub status: Status,
    /// Why.
    pub error: &'a PlanError,
}

impl fmt::Display for Failure<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "plan: {}: {}", self.status.name(), self.error)
    }
}

/// Planner storage for every space, allocated once and reused across runs.
pub struct Planners {
    joint: Box<HostPlanner<6>>,
    point3: Box<HostPlanner<3>>,
    point2: Box<HostPlanner<2>>,
}

impl Planners {
    /// Allocates the planners.
    pub fn new() -> Self {
        Self {
            joint: Box::new(Planner::new()),
            point3: Box::new(Planner::new()),
            point2: Box::new(Planner::new()),
        }
    }

    /// The joint-space planner (its trees and paths from the last joint run).
    pub fn joint(&self) -> &HostPlanner<6> {
        &self.joint
    }

    /// The 3-D point-space planner.
    pub fn point3(&self) -> &HostPlanner<3> {
        &self.point3
    }

    /// The 2-D point-space planner.
    pub fn point2(&self) -> &HostPlanner<2> {
        &self.point2
    }
}

impl Default for Planners {
    fn default() -> Self {
        Self::new()
    }
}

/// A problem ready to plan, many times if need be.
#[derive(Clone, Debug)]
pub struct Problem {
    /// The scene as loaded.
    pub loaded: LoadedScene,
    /// The start configuration, radians (within the UR3's limits).
    pub start: Joints,
    /// The goal.
    pub goal: Goal,
    /// How to plan.
    pub settings: PlanSettings,
}

impl Problem {
    /// A problem of `loaded` from `start` to `goal`, checked: the start
    /// within the limits, a joint goal only in joint space, a goal rotation
    /// that is a rotation, planner settings that can work.
    pub fn new(
        loaded: LoadedScene,
        start: Joints,
        goal: Goal,
        settings: PlanSettings,
    ) -> Result<Self, PlanError> {
        loaded
            .scene
            .limits()
            .check(&start)
            .map_err(|e| PlanError::Start(StartError::OutOfLimits(e)))?;
        match goal {
            Goal::Joints(_) if settings.space != SpaceKind::Joint => {
                return Err(PlanError::Goal(GoalError::JointsInPointSpace));
            }
            Goal::Pose { rotation, .. } => {
                check_rotation(&rotation).map_err(|e| PlanError::Goal(GoalError::Rotation(e)))?;
            }
            Goal::Joints(_) => {}
        }
        let p = Self {
            loaded,
            start,
            goal,
            settings,
        };
        p.check_settings()?;
        Ok(p)
    }

    /// The scene's own problem: its start and its goal as `goal` takes it.
    pub fn of_scene(
        loaded: LoadedScene,
        goal: SceneGoal,
        settings: PlanSettings,
    ) -> Result<Self, PlanError> {
        let g = goal
            .goal(&loaded, settings.space)
            .map_err(PlanError::Goal)?;
        let start = loaded.start_q;
        Self::new(loaded, start, g, settings)
    }

    fn check_settings(&self) -> Result<(), PlanError> {
        let s = &self.settings.planner;
        let r = match self.settings.space {
            SpaceKind::Joint => s.check(&JointSpace::new(&self.loaded.scene)),
            SpaceKind::Point3d => s.check(&self.point3d()),
            SpaceKind::Point2d => s.check(&self.point2d()),
        };
        r.map_err(|status| match status {
            Status::InvalidSettings { field, reason } => PlanError::Settings { field, reason },
            _ => PlanError::Settings {
                field: "?",
                reason: "refused",
            },
        })
    }

    /// The goal set this problem plans to in joint space: a joint goal's
    /// configuration (checked), or a pose's goal set from the start
    /// ([`GoalSet::pose`]), with the settings' turns.
    pub fn goal_set(&self) -> Result<JointGoals, GoalError> {
        let space = JointSpace::new(&self.loaded.scene);
        let r = match self.goal {
            Goal::Joints(q) => JointGoals::joint(&space, &q),
            Goal::Pose {
                position,
                rotation,
                listed,
            } => JointGoals::pose(
                &space,
                &pose_from_parts(position, rotation),
                &self.start,
                listed.as_ref(),
                self.settings.goal_turns,
            ),
        };
        r.map_err(|e| match e {
            CoreGoalError::InCollision(c) => GoalError::InCollision {
                clearance: c.distance,
                contact: self.named(Some(c.capsule), Some(c.obstacle)),
            },
            other => GoalError::Set(other),
        })
    }

    /// The goal flange position in the world, metres.
    pub fn goal_point(&self) -> [f32; 3] {
        match self.goal {
            Goal::Pose { position, .. } => position,
            Goal::Joints(q) => self.flange(&q),
        }
    }

    /// The flange's start position in the world, metres.
    pub fn start_point(&self) -> [f32; 3] {
        self.flange(&self.start)
    }

    /// The flange position of `q` in the world, metres (FK through the
    /// scene's base pose).
    fn flange(&self, q: &Joints) -> [f32; 3] {
        urplan_core::collision::world_frames(&UR3.dh, self.loaded.scene.base(), q)[6]
            .origin
            .to_array()
    }

    /// Plans once with `seed` (Xoshiro256++) in `planners`' storage.
    pub fn plan(&self, seed: u64, planners: &mut Planners) -> PlanReport {
        let t0 = Instant::now();
        let mut rng = rng(seed);
        let settings = &self.settings.planner;
        let algo = self.settings.algorithm;
        let mut report = match self.settings.space {
            SpaceKind::Joint => return self.plan_in(seed, &mut planners.joint),
            SpaceKind::Point3d => {
                let space = self.point3d();
                let goal = self.goal_point();
                let p = &mut planners.point3;
                let start = self.start_point();
                let outcome = p.solve_to(&space, algo, &start, &goal, settings, &mut rng);
                let mut r = report(outcome, p.path(), p.raw_path(), HostPlanner::<3>::BYTES);
                r.goal_set = GoalSetReport {
                    first_stage: 1,
                    goals: Waypoints::Point3(vec![goal]),
                };
                r
            }
            SpaceKind::Point2d => {
                let space = self.point2d();
                let (s, g) = (self.start_point(), self.goal_point());
                let (start, goal) = ([s[0], s[1]], [g[0], g[1]]);
                let p = &mut planners.point2;
                let outcome = p.solve_to(&space, algo, &start, &goal, settings, &mut rng);
                let mut r = report(outcome, p.path(), p.raw_path(), HostPlanner::<2>::BYTES);
                r.goal_set = GoalSetReport {
                    first_stage: 1,
                    goals: Waypoints::Point2(vec![goal]),
                };
                r
            }
        };
        report.error = self.explain(&report.outcome.status, report.outcome.stats.iterations);
        report.planning_time_s = t0.elapsed().as_secs_f64();
        report
    }

    /// [`plan`](Self::plan) in joint space in a planner of any capacity
    /// (the suite's firmware capacities; `plan` passes the host's).
    pub fn plan_in<const N: usize, const P: usize>(
        &self,
        seed: u64,
        planner: &mut Planner<6, N, P>,
    ) -> PlanReport {
        let t0 = Instant::now();
        let mut rng = rng(seed);
        let space = JointSpace::new(&self.loaded.scene);
        let bytes = Planner::<6, N, P>::BYTES;
        let mut report = match self.goal_set() {
            Ok(goals) => {
                let algo = self.settings.algorithm;
                let settings = &self.settings.planner;
                let outcome = planner.solve(&space, algo, &self.start, &goals, settings, &mut rng);
                let mut r = report(outcome, planner.path(), planner.raw_path(), bytes);
                r.goal_set = GoalSetReport {
                    first_stage: goals.first_stage().len(),
                    goals: Waypoints::Joint(goals.all().to_vec()),
                };
                r.error = self.explain(&r.outcome.status, r.outcome.stats.iterations);
                r
            }
            Err(e) => {
                let outcome = Outcome {
                    status: Status::InvalidGoal {
                        clearance: f32::NEG_INFINITY,
                        contact: Contact::default(),
                    },
                    stats: Stats::default(),
                };
                let mut r = report::<6>(outcome, &[], &[], bytes);
                r.error = Some(PlanError::Goal(e));
                r
            }
        };
        report.planning_time_s = t0.elapsed().as_secs_f64();
        report
    }

    /// Why a run with `status` gave no path, with names (`None`: solved).
    fn explain(&self, status: &Status, iterations: u32) -> Option<PlanError> {
        let joint = self.settings.space == SpaceKind::Joint;
        let contact = |c: &Contact| joint.then(|| self.named(c.part, c.obstacle));
        Some(match *status {
            Status::Solved => return None,
            Status::InvalidStart {
                clearance,
                contact: c,
            } => PlanError::Start(StartError::Invalid {
                clearance,
                contact: contact(&c),
            }),
            Status::InvalidGoal {
                clearance,
                contact: c,
            } => PlanError::InvalidGoal {
                clearance,
                contact: contact(&c),
            },
            Status::IterationLimit => PlanError::IterationLimit {
                samples: iterations,
            },
            Status::CapacityExhausted(c) => PlanError::Capacity(c),
            Status::InvalidSettings { field, reason } => PlanError::Settings { field, reason },
            Status::Uncertified { edge } => PlanError::Uncertified { edge },
            _ => PlanError::Settings {
                field: "?",
                reason: "a status this build does not know",
            },
        })
    }

    /// The capsule and obstacle by name (`?` when unknown).
    fn named(&self, part: Option<usize>, obstacle: Option<Obstacle>) -> NamedContact {
        let scene = &self.loaded.scene;
        NamedContact {
            capsule: part
                .and_then(|c| scene.capsule_name(c))
                .unwrap_or("?")
                .into(),
            obstacle: obstacle.map_or("?", |o| scene.obstacle_name(o)).into(),
        }
    }

    /// Sampling bounds of the point spaces around the robot base, metres:
    /// ±0.7 m in x and y, 0 to 0.75 m above the base in z (the UR3 reaches
    /// 0.5 m from its shoulder).
    fn point_bounds(&self) -> [[f32; 2]; 3] {
        let b = self.loaded.scene.base().origin;
        [
            [b.x - 0.7, b.x + 0.7],
            [b.y - 0.7, b.y + 0.7],
            [0.0, b.z + 0.75],
        ]
    }

    /// The thesis's 3-D space: the flange point among the scene's boxes.
    pub fn point3d(&self) -> PointSpace<3> {
        let scene = &self.loaded.scene;
        let mut s = PointSpace::new(self.point_bounds(), scene.margin());
        // Oriented boxes and capsules enter as their world bounding boxes
        // (conservative: the point spaces hold axis-aligned boxes only).
        for i in 0..scene.box_count() {
            if let Some(b) = scene.solid(i).map(|o| o.bounding_aabb()) {
                let _ = s.add_box([[b.min.x, b.max.x], [b.min.y, b.max.y], [b.min.z, b.max.z]]);
            }
        }
        s
    }

    /// The top view: boxes whose height range overlaps the start-goal height range.
    pub fn point2d(&self) -> PointSpace<2> {
        let scene = &self.loaded.scene;
        let [bx, by, _] = self.point_bounds();
        let mut s = PointSpace::new([bx, by], scene.margin());
        let (z0, z1) = {
            let a = self.start_point()[2];
            let b = self.goal_point()[2];
            (a.min(b), a.max(b))
        };
        for i in 0..scene.box_count() {
            if let Some(b) = scene.solid(i).map(|o| o.bounding_aabb())
                && b.max.z >= z0
                && b.min.z <= z1
            {
                let _ = s.add_box([[b.min.x, b.max.x], [b.min.y, b.max.y]]);
            }
        }
        s
    }
}

/// The planner's random stream for `seed`.
fn rng(seed: u64) -> rand_xoshiro::Xoshiro256PlusPlus {
    use rand_core::SeedableRng;
    rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed)
}

/// A report of `outcome` with the paths of a `D`-dimensional planner.
fn report<const D: usize>(
    outcome: Outcome,
    path: &[[f32; D]],
    raw: &[[f32; D]],
    planner_bytes: usize,
) -> PlanReport
where
    [f32; D]: Row,
{
    PlanReport {
        outcome,
        error: None,
        planning_time_s: 0.0,
        planner_bytes,
        goal_set: GoalSetReport {
            first_stage: 0,
            goals: <[f32; D]>::waypoints(&[]),
        },
        path: <[f32; D]>::waypoints(path),
        path_raw: <[f32; D]>::waypoints(raw),
    }
}

/// A waypoint of one of the problem spaces.
trait Row: Sized {
    fn waypoints(rows: &[Self]) -> Waypoints;
}

impl Row for [f32; 6] {
    fn waypoints(rows: &[Self]) -> Waypoints {
        Waypoints::Joint(rows.to_vec())
    }
}

impl Row for [f32; 3] {
    fn waypoints(rows: &[Self]) -> Waypoints {
        Waypoints::Point3(rows.to_vec())
    }
}

impl Row for [f32; 2] {
    fn waypoints(rows: &[Self]) -> Waypoints {
        Waypoints::Point2(rows.to_vec())
    }
}
