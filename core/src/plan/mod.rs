//! Fixed-capacity trees, RRT, RRT-Connect, path shortcutting, goal sets.
//!
//! All planner state lives in one caller-owned [`Planner`] whose size is a
//! compile-time constant ([`Planner::BYTES`]); nothing grows. Running out of
//! tree or path capacity, or of iterations, is a normal [`Status`]. The
//! planner plans to a [`GoalSet`] (a joint goal, or a pose's IK solutions
//! and, as a later stage, their turns); [`Planner::solve_to`] is the one-goal call.
//!
//! ```
//! use rand_core::SeedableRng;
//! use urplan_core::plan::{Algorithm, Planner, Settings, Status};
//! use urplan_core::space::PointSpace;
//!
//! // The thesis's 2-D demo: a point around a wall with one gap.
//! let mut space = PointSpace::<2>::new([[0.0, 1.0], [0.0, 1.0]], 0.01);
//! space.add_box([[0.45, 0.55], [0.0, 0.45]]).unwrap();
//! space.add_box([[0.45, 0.55], [0.55, 1.0]]).unwrap();
//! let mut planner: Planner<2, 512, 64> = Planner::new();
//! let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
//! let settings = Settings { step: 0.05, ..Settings::default() };
//! let out = planner.solve_to(&space, Algorithm::RrtConnect, &[0.1, 0.1], &[0.9, 0.9], &settings, &mut rng);
//! assert_eq!(out.status, Status::Solved);
//! assert_eq!(planner.path().first(), Some(&[0.1, 0.1]));
//! assert_eq!(planner.path().last(), Some(&[0.9, 0.9]));
//! ```

mod goals;
mod planner;
mod shortcut;
mod tree;

pub use crate::space::Contact;
pub use goals::{GoalSet, GoalTurns, POSE_GOALS, SAME_GOAL_RAD, TURNED_JOINTS};
pub use planner::Planner;
pub use shortcut::path_length;
pub use tree::{NodeId, Tree};

/// Which planner to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Algorithm {
    /// RRT (LaValle 1998) with goal bias.
    Rrt,
    /// RRT-Connect (Kuffner & LaValle 2000): two trees, EXTEND / CONNECT,
    /// the smaller extending towards each sample ([`Settings::balance_trees`]);
    /// the goal tree is rooted at every goal.
    RrtConnect,
}

/// Planner settings. Lengths are in the space's units (radians for the
/// joint space, metres for point spaces).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Longest extension of a tree towards a sample.
    pub step: f32,
    /// RRT only: probability of sampling a goal configuration instead of a
    /// uniform sample.
    pub goal_bias: f32,
    /// RRT only: a new node within this distance of its nearest goal tries
    /// to connect to it by a straight motion. Default ∞: every new node
    /// tries, which is cheap because the certified check measures midpoints
    /// first and rejects a blocked motion after a few evaluations.
    pub goal_radius: f32,
    /// Samples drawn before giving up ([`Status::IterationLimit`]), over
    /// every stage of the goal set.
    ///
    /// Default 200 000: a plan solved within fewer samples is the same plan
    /// under any larger budget, so the budget decides only how long a hard
    /// or impossible problem is tried (a fraction of a second on the host).
    pub max_iterations: u32,
    /// Samples the first stage of a goal set with a later stage may draw
    /// before the later goals join ([`Planner::solve`]). Default 20 000:
    /// every thesis scene and most workcell problems solve within it, so
    /// they keep the path they get to the near goals alone.
    pub first_stage_iterations: u32,
    /// RRT-Connect only: the trees take turns extending towards the
    /// samples, except that a tree holding more than twice the other's
    /// nodes plus 8 waits (the smaller extends) until they are back within
    /// that ratio: LaValle's balanced bidirectional search, applied only
    /// when the trees are far apart in size. When one end sits in a narrow
    /// pocket (a grasp inside a cage), its tree is trapped on most samples;
    /// taking turns lets the free tree fill its capacity meanwhile,
    /// balancing gives the trapped tree the samples until it gets out. In
    /// open scenes the trees stay within the ratio and take turns.
    /// `false`: strict turns, as in Kuffner & LaValle.
    pub balance_trees: bool,
    /// Run the thesis's greedy shortcut pass on the solution. Either way
    /// every edge of the path as found that the result keeps is
    /// re-certified first: inside the pass, or (off) every edge of it, in
    /// path order, before the random attempts.
    pub greedy_shortcut: bool,
    /// The greedy pass jumps between the points that cut each edge of the
    /// path as found into this many equal pieces (1: its waypoints only; 0
    /// is taken as 1; fewer on a path as found of more than 10 edges: at
    /// most 64 points). More pieces let it cut corners the waypoints cannot;
    /// if the result would outgrow the path's capacity, the pass over the
    /// waypoints is taken instead.
    pub greedy_pieces: u32,
    /// Randomized shortcut attempts after the greedy pass.
    pub shortcut_attempts: u32,
    /// Random pairs drawn per shortcut attempt: the attempt tries only the
    /// pair that would save the most path length (at least 1).
    pub shortcut_candidates: u32,
    /// A shortcut that would save less path length than this (space units)
    /// is not tried, and costs no clearance evaluation.
    pub shortcut_min_gain: f32,
}

/// Default [`Settings::shortcut_attempts`]: with [`PIECES`], [`CANDIDATES`]
/// and [`MIN_GAIN`], the shortcut settings that spend the fewest clearance
/// evaluations after the path is found on exp1–3 (`urplan bench`, 150
/// seeds, both planners) while the median shortcut path gets no longer
/// (the rounds that chose them: `docs/experiment-log.md`).
const ATTEMPTS: u32 = 12;
/// Default [`Settings::greedy_pieces`] (see [`ATTEMPTS`]).
const PIECES: u32 = 6;
/// Default [`Settings::shortcut_candidates`] (see [`ATTEMPTS`]).
const CANDIDATES: u32 = 4;
/// Default [`Settings::shortcut_min_gain`], radians in the joint space (see [`ATTEMPTS`]).
const MIN_GAIN: f32 = 5e-3;
/// Default [`Settings::first_stage_iterations`].
const FIRST_STAGE: u32 = 20_000;

impl Default for Settings {
    /// Joint-space defaults: 0.5 rad steps, 5 % goal bias, every new RRT node
    /// tries the goal, 200 000 samples (the first 20 000 to a goal set's
    /// first stage alone), RRT-Connect trees balanced when far apart, greedy
    /// pass over sixths of the edges plus 12 random shortcut attempts, each
    /// the best of 4 drawn pairs that saves at least 5 mrad.
    fn default() -> Self {
        Self {
            step: 0.5,
            goal_bias: 0.05,
            goal_radius: f32::INFINITY,
            max_iterations: 200_000,
            first_stage_iterations: FIRST_STAGE,
            balance_trees: true,
            greedy_shortcut: true,
            greedy_pieces: PIECES,
            shortcut_attempts: ATTEMPTS,
            shortcut_candidates: CANDIDATES,
            shortcut_min_gain: MIN_GAIN,
        }
    }
}

impl Settings {
    /// The check [`Planner::solve`] makes before planning: a step that is
    /// finite, positive and large enough to move a state in `space` by an
    /// `f32` ulp, a goal bias in `[0, 1]`, a non-negative goal radius and
    /// shortcut gain, candidates for the shortcut attempts. The error is
    /// [`Status::InvalidSettings`] naming the field.
    pub fn check<const D: usize, S: crate::space::Space<D>>(
        &self,
        space: &S,
    ) -> Result<(), Status> {
        planner::check_settings(space, self)
    }
}

/// Which fixed capacity ran out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Capacity {
    /// A tree is full (`N` nodes).
    Tree,
    /// The solution has more waypoints than the path holds (`P`).
    Path,
    /// More goal configurations than the goal tree holds.
    Goals,
}

/// How a planning run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Status {
    /// A path was found and [`Planner::path`] holds it shortcut: every edge
    /// of it was certified in path order, from freshly measured waypoints,
    /// when it entered the path, and every edge of the path as found that it
    /// keeps was certified again then (the final guard, built into the
    /// shortcutting; see [`Settings::greedy_shortcut`]).
    Solved,
    /// The start is in collision, outside the bounds, or closer than
    /// [`MOTION_EPS`](crate::space::MOTION_EPS) to an obstacle (so no
    /// certified motion can start there): its clearance and which capsule
    /// is closest to what (in joint space).
    InvalidStart {
        /// Clearance of the start, metres (negative, or `-∞` outside the bounds).
        clearance: f32,
        /// Which part of the robot is closest to which obstacle.
        contact: Contact,
    },
    /// No goal configuration is valid (none given, or all in collision, out
    /// of bounds, or closer than [`MOTION_EPS`](crate::space::MOTION_EPS)
    /// to an obstacle, where no certified motion can end): the best
    /// clearance among them and its contact.
    InvalidGoal {
        /// Best clearance among the goals, metres (`-∞` if none was given).
        clearance: f32,
        /// Which part of the robot is closest to which obstacle at that goal.
        contact: Contact,
    },
    /// `max_iterations` samples were drawn without a solution.
    IterationLimit,
    /// A fixed capacity ran out before a solution was found.
    CapacityExhausted(Capacity),
    /// A setting cannot work (checked before planning, and again when a
    /// step rounds back to the node it started from).
    InvalidSettings {
        /// The [`Settings`] field, e.g. `"step"`.
        field: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The final guard found an edge of the path as found that does not
    /// certify where the result would keep it (a planner defect, never
    /// expected): no path is returned.
    Uncertified {
        /// 0-based index of the edge's first waypoint.
        edge: usize,
    },
}

impl Status {
    /// Short name, as in the JSON reports: `Solved`, `InvalidStart`, ...
    pub fn name(&self) -> &'static str {
        match self {
            Status::Solved => "Solved",
            Status::InvalidStart { .. } => "InvalidStart",
            Status::InvalidGoal { .. } => "InvalidGoal",
            Status::IterationLimit => "IterationLimit",
            Status::CapacityExhausted(_) => "CapacityExhausted",
            Status::InvalidSettings { .. } => "InvalidSettings",
            Status::Uncertified { .. } => "Uncertified",
        }
    }
}

impl core::fmt::Display for Status {
    /// One line for people: the name and, where there is one, the detail.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let eps = crate::space::MOTION_EPS;
        match *self {
            Status::InvalidStart { clearance, .. } if clearance >= 0.0 => write!(
                f,
                "the start's clearance {clearance:.6} m is below {eps} m (MOTION_EPS): no certified motion can start there"
            ),
            Status::InvalidStart { clearance, .. } => {
                write!(
                    f,
                    "the start is in collision or out of bounds (clearance {clearance:.4} m)"
                )
            }
            Status::InvalidGoal { clearance, .. } if clearance >= 0.0 => write!(
                f,
                "the best goal's clearance {clearance:.6} m is below {eps} m (MOTION_EPS): no certified motion can end there"
            ),
            Status::InvalidGoal { clearance, .. } if clearance > f32::NEG_INFINITY => write!(
                f,
                "every goal is in collision or out of bounds (best clearance {clearance:.4} m)"
            ),
            Status::InvalidGoal { .. } => f.write_str("no valid goal configuration"),
            Status::CapacityExhausted(c) => f.write_str(match c {
                Capacity::Tree => "capacity exhausted: a tree is full",
                Capacity::Path => "capacity exhausted: the path has more waypoints than it holds",
                Capacity::Goals => {
                    "capacity exhausted: more goal configurations than the goal tree holds"
                }
            }),
            Status::InvalidSettings { field, reason } => {
                write!(f, "invalid setting {field}: {reason}")
            }
            Status::Uncertified { edge } => write!(
                f,
                "edge {edge} of the path failed its final certification (a planner defect); no path returned"
            ),
            _ => f.write_str(self.name()),
        }
    }
}

/// What a planning run did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Samples drawn (the thesis's iteration count).
    pub iterations: u32,
    /// Nodes in the start tree and the goal tree (RRT: the goal roots).
    pub nodes: [u32; 2],
    /// Configurations checked as candidate nodes or path points.
    pub state_checks: u32,
    /// Clearance evaluations of any kind, including motion certification.
    pub clearance_evals: u32,
    /// Of [`clearance_evals`](Self::clearance_evals), those spent after the
    /// path was found: shortcutting and the final guard.
    pub shortcut_evals: u32,
    /// Length of the path as found, in the space's units (0 if unsolved).
    pub path_length_raw: f32,
    /// Length after shortcutting.
    pub path_length: f32,
}

/// Status and statistics of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// How it ended.
    pub status: Status,
    /// What it did.
    pub stats: Stats,
}

#[cfg(test)]
mod tests;
