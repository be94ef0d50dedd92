//! Arguments several subcommands share, and their translation into the
//! library's types: the problem ([`ProblemArgs`] → [`Problem`]), the
//! trajectory ([`TrajArgs`] → [`TrajSettings`]), the line ([`LineArgs`] →
//! [`LineSettings`]).

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use urplan_core::plan::{Algorithm, GoalTurns};

use super::output::{CliError, err};
use crate::input::{parse_finite, parse_joints, parse_rotation};
use crate::link::LineSettings;
use crate::problem::{Goal, PlanSettings, Problem, SceneGoal, SpaceKind};
use crate::scene_file::{LoadedScene, load};
use crate::trajectory::{Rate, TrajSettings};

/// Which planner, on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum AlgoArg {
    /// RRT with goal bias.
    Rrt,
    /// RRT-Connect.
    Connect,
}

impl AlgoArg {
    /// The core algorithm.
    pub fn algorithm(self) -> Algorithm {
        match self {
            AlgoArg::Rrt => Algorithm::Rrt,
            AlgoArg::Connect => Algorithm::RrtConnect,
        }
    }
}

/// Which configuration space, on the command line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum SpaceArg {
    /// The UR3's six joints, whole-arm collision checking.
    #[default]
    Joint,
    /// The flange point in 3-D among the boxes (the thesis's method).
    Point3d,
    /// The flange point in the top view (x, y) among the boxes spanning its height range.
    Point2d,
}

impl SpaceArg {
    /// The library's space.
    pub fn kind(self) -> SpaceKind {
        match self {
            SpaceArg::Joint => SpaceKind::Joint,
            SpaceArg::Point3d => SpaceKind::Point3d,
            SpaceArg::Point2d => SpaceKind::Point2d,
        }
    }
}

/// Which goal of a scene, on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum GoalArg {
    /// The scene's `goal_q` alone (MotionBenchMaker's joint goal).
    Q,
    /// The scene's goal pose: its `goal_q` first, then every other valid IK
    /// solution, then (with `--goal-turns staged`) their base and shoulder turns.
    Pose,
}

/// Whether the turns join a pose goal, on the command line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum TurnsArg {
    /// The IK solutions nearest the start only.
    Off,
    /// Then, if planning to those fails within 20 000 samples, also their
    /// base and shoulder turned by ±2π.
    #[default]
    Staged,
}

impl TurnsArg {
    /// The core's choice.
    pub fn turns(self) -> GoalTurns {
        match self {
            TurnsArg::Off => GoalTurns::Off,
            TurnsArg::Staged => GoalTurns::Staged,
        }
    }
}

/// What to plan, shared by `plan`, `run`, `bench`, `plot`, `animate`, `ur`.
#[derive(Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct ProblemArgs {
    /// Built-in scene (exp1, exp2, exp3) or a scene file (JSON).
    #[arg(long, default_value = "exp1")]
    pub scene: String,
    /// Planner.
    #[arg(long, value_enum, default_value = "connect")]
    pub algo: AlgoArg,
    /// Configuration space: set from [`SpaceChoice`] by `plan` and `bench`;
    /// `run` plans in joint space only, so it offers no choice.
    #[arg(skip)]
    pub space: SpaceArg,
    /// The scene's goal: `q`, its goal_q alone, or `pose`, its goal pose
    /// (goal_q first, then the other IK solutions). Default: goal_q if the
    /// scene gives one, else the pose (`bench suite`: pose).
    #[arg(long, value_enum)]
    pub goal: Option<GoalArg>,
    /// Goal flange position X Y Z in the world, metres (default: the scene's).
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"])]
    pub goal_position: Option<Vec<f64>>,
    /// Goal flange rotation in the world, row-major R11 .. R33 (default: the scene's).
    #[arg(long, num_args = 9, value_name = "R")]
    pub goal_rotation: Option<Vec<f64>>,
    /// Goal joint configuration, radians (joint space; instead of a pose).
    #[arg(long, num_args = 6, value_name = "Q", conflicts_with_all = ["goal_position", "goal_rotation", "goal"])]
    pub goal_joints: Option<Vec<f64>>,
    /// A pose goal's 2π turns of base and shoulder: `staged` (tried when the
    /// nearest solutions fail within 20 000 samples) or `off`.
    #[arg(long, value_enum, default_value = "staged")]
    pub goal_turns: TurnsArg,
    /// Skip path shortcutting.
    #[arg(long)]
    pub no_shortcut: bool,
    /// Longest tree extension (radians in joint space, metres in point spaces).
    #[arg(long)]
    pub step: Option<f32>,
    /// Iteration (sample) limit.
    #[arg(long)]
    pub max_iterations: Option<u32>,
    /// RRT: probability of sampling a goal, 0..1.
    #[arg(long)]
    pub goal_bias: Option<f32>,
    /// RRT-Connect: the two trees strictly take turns (Kuffner & LaValle, as
    /// the thesis did), even when one holds more than twice the other's
    /// nodes (by default the smaller then extends until they are back).
    #[arg(long)]
    pub alternate_trees: bool,
}

impl ProblemArgs {
    /// `urplan plan --scene SCENE` with no other option: RRT-Connect in
    /// joint space to the scene's goal, the CLI's defaults.
    pub fn joint(scene: &str) -> Self {
        Self {
            scene: scene.to_string(),
            algo: AlgoArg::Connect,
            space: SpaceArg::Joint,
            goal: None,
            goal_position: None,
            goal_rotation: None,
            goal_joints: None,
            goal_turns: TurnsArg::Staged,
            no_shortcut: false,
            step: None,
            max_iterations: None,
            goal_bias: None,
            alternate_trees: false,
        }
    }

    /// The planner settings these arguments ask for.
    pub fn settings(&self) -> PlanSettings {
        let mut s = PlanSettings::new(self.space.kind());
        s.algorithm = self.algo.algorithm();
        s.goal_turns = self.goal_turns.turns();
        let p = &mut s.planner;
        if let Some(step) = self.step {
            p.step = step;
        }
        if let Some(n) = self.max_iterations {
            p.max_iterations = n;
        }
        if let Some(b) = self.goal_bias {
            p.goal_bias = b;
        }
        if self.alternate_trees {
            p.balance_trees = false;
        }
        if self.no_shortcut {
            p.greedy_shortcut = false;
            p.shortcut_attempts = 0;
        }
        s
    }

    /// The goal these arguments ask for in `loaded`: `--goal-joints`, a
    /// pose from `--goal-position`/`--goal-rotation` (the scene's for the
    /// one not given), or the scene's goal as `--goal` takes it (`default`
    /// when not given).
    pub fn goal_in(&self, loaded: &LoadedScene, default: SceneGoal) -> Result<Goal, CliError> {
        if let Some(v) = &self.goal_joints {
            return Ok(Goal::Joints(parse_joints("--goal-joints", v, false)?));
        }
        if self.goal_position.is_some() || self.goal_rotation.is_some() {
            let position = match &self.goal_position {
                Some(v) => parse_finite("--goal-position", ["x", "y", "z"], v)?,
                None => loaded.goal_position,
            };
            let rotation = match &self.goal_rotation {
                Some(v) => parse_rotation("--goal-rotation", v)?,
                None => loaded.goal_rotation,
            };
            return Ok(Goal::Pose {
                position,
                rotation,
                listed: None,
            });
        }
        let choice = match self.goal {
            Some(GoalArg::Q) => SceneGoal::Joints,
            Some(GoalArg::Pose) => SceneGoal::Pose,
            None => default,
        };
        Ok(choice.goal(loaded, self.space.kind())?)
    }

    /// The problem in `loaded` (its `--scene` is not read), from its start.
    pub fn problem_in(&self, loaded: LoadedScene) -> Result<Problem, CliError> {
        let goal = self.goal_in(&loaded, SceneGoal::Default)?;
        let start = loaded.start_q;
        Ok(Problem::new(loaded, start, goal, self.settings())?)
    }

    /// Loads `--scene` and builds the problem.
    pub fn problem(&self) -> Result<Problem, CliError> {
        self.problem_in(load(&self.scene)?)
    }
}

/// The `--space` option of `plan` and `bench`.
#[derive(Args, Debug, Clone, Copy)]
pub struct SpaceChoice {
    /// Configuration space.
    #[arg(long, value_enum, default_value = "joint")]
    pub space: SpaceArg,
}

/// Trajectory options of `urplan plan` (flattened into its arguments).
#[derive(Args, Debug, Clone, PartialEq)]
pub struct TrajArgs {
    /// Time-parameterise the path into joint setpoints (adds durations and limit ratios to the output).
    #[arg(long)]
    pub trajectory: bool,
    /// Controller rate, Hz: 125 (CB3) or 500 (e-Series).
    #[arg(long, default_value = "125", requires = "trajectory")]
    pub rate: Rate,
    /// Fraction of the joint limits to use, 0 < S <= 1 (velocity x S, acceleration x S²).
    #[arg(long, default_value_t = 1.0, value_name = "S", requires = "trajectory")]
    pub speed: f32,
    /// Largest deviation of a corner blend from its waypoint, radians per joint (0: stop at every corner).
    #[arg(
        long,
        default_value_t = 0.05,
        value_name = "RAD",
        requires = "trajectory"
    )]
    pub blend_tolerance: f32,
    /// Jerk limit, rad/s³ on every joint (scaled by S³); 0: none.
    #[arg(long, default_value_t = 0.0, value_name = "J", requires = "trajectory")]
    pub jerk: f32,
    /// Write one row per setpoint: t,q1..q6,qd1..qd6 (seconds, radians, rad/s).
    #[arg(long, value_name = "FILE", requires = "trajectory")]
    pub csv: Option<PathBuf>,
}

impl TrajArgs {
    /// The trajectory settings these arguments ask for.
    pub fn settings(&self) -> TrajSettings {
        TrajSettings {
            rate: self.rate,
            speed: self.speed,
            blend_tolerance: self.blend_tolerance,
            jerk: self.jerk,
        }
    }
}

/// The line to the control box, shared by `link-test` and `run`.
#[derive(Args, Debug, Clone, Copy)]
pub struct LineArgs {
    /// Control rate, Hz: 125 (CB3) or 500 (e-Series).
    #[arg(long, default_value = "125")]
    pub rate: Rate,
    /// Simulated line rate, baud (8N1, 10 bits a byte); 0 for unlimited.
    /// Default: the slowest of 115200, 230400, 460800, 921600 that the
    /// setpoint stream fills to at most 80 % (115200 at 125 Hz, 460800 at 500 Hz).
    #[arg(long)]
    pub baud: Option<u32>,
    /// Chance that a byte is dropped, each direction, 0..1.
    #[arg(long, default_value_t = 0.0)]
    pub fault_drop: f64,
    /// Chance that a byte has a bit flipped, each direction, 0..1.
    #[arg(long, default_value_t = 0.0)]
    pub fault_corrupt: f64,
}

impl LineArgs {
    /// The line these arguments ask for.
    pub fn settings(&self) -> LineSettings {
        LineSettings {
            rate: self.rate,
            baud: self.baud,
            fault_drop: self.fault_drop,
            fault_corrupt: self.fault_corrupt,
        }
    }
}

/// The one `--speed` check of the commands that move a robot.
pub fn check_speed(speed: f32) -> Result<(), CliError> {
    if speed > 0.0 && speed <= 1.0 {
        Ok(())
    } else {
        Err(err(format!("--speed {speed}: must be in (0, 1]")))
    }
}
