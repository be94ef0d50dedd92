//! Goal sets: what [`Planner::solve`](super::Planner::solve) plans to.
//!
//! A goal is a set of configurations with a const capacity, in one or two
//! stages (OMPL's `GoalStates`, VAMP's vector of goals). A joint goal is one
//! configuration. A pose goal is every collision-free IK solution of the
//! flange pose, each at its 2π-equivalent nearest the start (after the
//! configuration the problem lists for it, if any); with
//! [`GoalTurns::Staged`] the other turns of their base and shoulder join as
//! a later stage: the same grasp in the world, reached by other motions,
//! tried only when the near goals fail (see [`Settings::first_stage_iterations`]).

use heapless::Vec;

use super::Capacity;
#[cfg(doc)]
use super::Settings;
use crate::kinematics::{DOF, Joints, Pose};
use crate::space::{GoalError, JointSpace};

/// Whether a pose goal's solutions also join the goal set turned by 2π.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GoalTurns {
    /// The solutions nearest the start only: one stage.
    Off,
    /// Then, as a later stage, every other turn of their base and shoulder
    /// within the joint limits ([`TURNED_JOINTS`]).
    #[default]
    Staged,
}

impl GoalTurns {
    /// The name on the command line: `off` or `staged`.
    pub fn name(self) -> &'static str {
        match self {
            GoalTurns::Off => "off",
            GoalTurns::Staged => "staged",
        }
    }
}

/// The joints whose 2π turns join a staged pose goal: the base and the
/// shoulder. Their turns change how the arm gets to the grasp (the base
/// round the other way, the shoulder over the top instead of under); the
/// wrists' turns only spin the tool on the way.
pub const TURNED_JOINTS: [bool; DOF] = [true, true, false, false, false, false];

/// Goals a pose goal set needs at most: a listed configuration and 8 IK
/// solutions, each with at most 3 × 3 turns of base and shoulder within ±2π.
pub const POSE_GOALS: usize = 81;

/// Two goals closer than this on every joint are one goal, radians.
pub const SAME_GOAL_RAD: f32 = 1e-3;

/// Up to `G` goal configurations of dimension `D`: the first stage, then
/// the later one. The planner roots its goal tree at the first stage's
/// goals, and at every goal when the first stage fails.
///
/// Size: `G·4·D` bytes plus two words; [`POSE_GOALS`] joint goals take 1 944 bytes.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalSet<const D: usize, const G: usize> {
    goals: Vec<[f32; D], G>,
    first: usize,
}

impl<const D: usize, const G: usize> Default for GoalSet<D, G> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const D: usize, const G: usize> GoalSet<D, G> {
    /// An empty goal set (the planner reports `InvalidGoal` for it).
    pub const fn new() -> Self {
        Self {
            goals: Vec::new(),
            first: 0,
        }
    }

    /// The goal set of one configuration.
    pub fn one(q: [f32; D]) -> Self {
        const { assert!(G >= 1, "a goal set of one needs capacity 1") };
        let mut s = Self::new();
        let _ = s.goals.push(q); // G ≥ 1
        s.first = 1;
        s
    }

    /// One stage of `goals`, in order; `Capacity::Goals` when they do not fit.
    pub fn from_slice(goals: &[[f32; D]]) -> Result<Self, Capacity> {
        let goals = Vec::from_slice(goals).map_err(|_| Capacity::Goals)?;
        let first = goals.len();
        Ok(Self { goals, first })
    }

    /// Adds `q` to the end of the first stage; gives it back when full.
    pub fn push(&mut self, q: [f32; D]) -> Result<(), [f32; D]> {
        self.goals.insert(self.first, q)?;
        self.first += 1;
        Ok(())
    }

    /// Adds `q` to the end of the later stage; gives it back when full.
    pub fn push_later(&mut self, q: [f32; D]) -> Result<(), [f32; D]> {
        self.goals.push(q)
    }

    /// Every goal: the first stage, then the later one.
    pub fn all(&self) -> &[[f32; D]] {
        &self.goals
    }

    /// The goals of the first stage.
    pub fn first_stage(&self) -> &[[f32; D]] {
        &self.goals[..self.first]
    }

    /// The goals of the later stage (empty for one stage).
    pub fn later(&self) -> &[[f32; D]] {
        &self.goals[self.first..]
    }

    /// Number of goals.
    pub fn len(&self) -> usize {
        self.goals.len()
    }

    /// `true` when the set holds no goal.
    pub fn is_empty(&self) -> bool {
        self.goals.is_empty()
    }

    /// `true` when `q` is one of the goals (exactly).
    pub fn contains(&self, q: &[f32; D]) -> bool {
        self.goals.contains(q)
    }

    /// `true` unless a goal is within [`SAME_GOAL_RAD`] of `q` on every coordinate.
    fn is_new(&self, q: &[f32; D]) -> bool {
        self.goals.iter().all(|g| {
            (0..D)
                .map(|i| (q[i] - g[i]).abs())
                .fold(0.0f32, |m, x| if x > m { x } else { m })
                > SAME_GOAL_RAD
        })
    }
}

impl<const G: usize> GoalSet<DOF, G> {
    /// The goal set of one joint configuration, checked by
    /// [`JointSpace::check_goal`] (within the limits, collision-free).
    pub fn joint<const B: usize>(space: &JointSpace<'_, B>, q: &Joints) -> Result<Self, GoalError> {
        space.check_goal(q)?;
        Ok(Self::one(*q))
    }

    /// The goal set of a flange pose in the world, planned from `start`:
    ///
    /// 1. `listed`, the configuration the problem gives for the pose (a
    ///    MotionBenchMaker problem's `goal_q`), if any, within the limits;
    /// 2. every collision-free IK solution at its 2π-equivalent nearest
    ///    `start` ([`JointSpace::goal_configurations`]) that is not within
    ///    [`SAME_GOAL_RAD`] of a goal before it;
    /// 3. with [`GoalTurns::Staged`], as the later stage: every turn of the
    ///    [`TURNED_JOINTS`] of those within the limits
    ///    ([`JointLimits::for_each_turn`](crate::kinematics::JointLimits::for_each_turn)),
    ///    each not within [`SAME_GOAL_RAD`] of a goal before it. A 2π turn
    ///    leaves every link where it was, so the turns are as collision-free
    ///    as the goals they come from.
    ///
    /// With a listed configuration, an IK failure leaves the listed one alone
    /// (the planner checks its clearance); without one it is the error.
    /// [`GoalError::Capacity`] when `G` is too small ([`POSE_GOALS`] never is).
    pub fn pose<const B: usize>(
        space: &JointSpace<'_, B>,
        world: &Pose,
        start: &Joints,
        listed: Option<&Joints>,
        turns: GoalTurns,
    ) -> Result<Self, GoalError> {
        let full = GoalError::Capacity { capacity: G };
        let limits = space.scene().limits();
        let mut set = Self::new();
        if let Some(q) = listed {
            limits.check(q).map_err(GoalError::OutOfLimits)?;
            set.push(*q).map_err(|_| full)?;
        }
        match space.goal_configurations(world, start) {
            Ok(solutions) => {
                for q in &solutions {
                    if set.is_new(q) {
                        set.push(*q).map_err(|_| full)?;
                    }
                }
            }
            Err(e) if listed.is_none() => return Err(e),
            Err(_) => {}
        }
        if turns == GoalTurns::Staged {
            let mut overflow = false;
            for i in 0..set.first {
                let q = set.goals[i];
                limits.for_each_turn(&q, TURNED_JOINTS, &mut |v| {
                    if set.is_new(v) && set.push_later(*v).is_err() {
                        overflow = true;
                    }
                });
            }
            if overflow {
                return Err(full);
            }
        }
        Ok(set)
    }
}
