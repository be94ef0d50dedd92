//! `urplan plan`: one planning run on a scene, in joint space or in the
//! thesis's point spaces.

use clap::{Args, ValueEnum};
use serde_json::{Map, Value, json};
use std::time::Instant;
use urplan_core::kinematics::{Joints, UR3, pose_from_parts};
use urplan_core::plan::{Algorithm, GoalSet, Outcome, Planner, Settings, Status};
use urplan_core::space::{JointSpace, PointSpace};

use crate::kin_cmd::{parse_finite, parse_joints, parse_rotation};
use crate::output::{CliError, CliResult, err, num, nums, print_json};
use crate::scene_file::{LoadedScene, load};
use crate::traj_cmd::{self, TrajArgs};

/// Nodes per tree of the host planner.
pub const HOST_NODES: usize = 4096;
/// Waypoints of the host planner's paths.
pub const HOST_PATH: usize = 128;

/// The host planner for a space of dimension `D`.
pub type HostPlanner<const D: usize> = Planner<D, HOST_NODES, HOST_PATH>;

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
    /// Name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            AlgoArg::Rrt => "rrt",
            AlgoArg::Connect => "connect",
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
    /// Name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SpaceArg::Joint => "joint",
            SpaceArg::Point3d => "point3d",
            SpaceArg::Point2d => "point2d",
        }
    }
}

/// What to plan, shared by `plan`, `bench` and `run`.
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
    /// Goal flange position X Y Z in the world, metres (default: the scene's).
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"])]
    pub goal_position: Option<Vec<f64>>,
    /// Goal flange rotation in the world, row-major R11 .. R33 (default: the scene's).
    #[arg(long, num_args = 9, value_name = "R")]
    pub goal_rotation: Option<Vec<f64>>,
    /// Goal joint configuration, radians (joint space; instead of a pose).
    #[arg(long, num_args = 6, value_name = "Q", conflicts_with_all = ["goal_position", "goal_rotation"])]
    pub goal_joints: Option<Vec<f64>>,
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
            goal_position: None,
            goal_rotation: None,
            goal_joints: None,
            no_shortcut: false,
            step: None,
            max_iterations: None,
            goal_bias: None,
            alternate_trees: false,
        }
    }
}

/// The `--space` option of `plan` and `bench`.
#[derive(Args, Debug, Clone, Copy)]
pub struct SpaceChoice {
    /// Configuration space.
    #[arg(long, value_enum, default_value = "joint")]
    pub space: SpaceArg,
}

/// Arguments of `urplan plan`.
#[derive(Args, Debug)]
pub struct PlanArgs {
    /// The problem.
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// The space.
    #[command(flatten)]
    pub space: SpaceChoice,
    /// Random seed (Xoshiro256++).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Time parameterisation of the path.
    #[command(flatten)]
    pub traj: TrajArgs,
}

/// A problem ready to run many times.
pub struct Problem {
    /// The scene as loaded.
    pub loaded: LoadedScene,
    /// The arguments.
    pub args: ProblemArgs,
    goal_position: [f32; 3],
    goal_rotation: [[f32; 3]; 3],
    goal_joints: Option<Joints>,
}

/// One planning run's result.
pub struct PlanReport {
    /// Status and statistics.
    pub outcome: Outcome,
    /// Why the goal was invalid, when IK or the goal check said so.
    pub goal_error: Option<String>,
    /// Why the start was invalid: the capsule and obstacle.
    pub start_error: Option<String>,
    /// Wall-clock time of goal resolution (IK) plus planning and shortcutting, seconds.
    pub planning_time_s: f64,
    /// Bytes of the planner's state.
    pub planner_bytes: usize,
    /// The shortcut path (joint radians or point metres).
    pub path: Vec<Vec<f32>>,
    /// The path as found.
    pub path_raw: Vec<Vec<f32>>,
}

impl Problem {
    /// Loads the scene and checks the goal arguments.
    pub fn new(args: &ProblemArgs) -> Result<Self, CliError> {
        Self::with_scene(load(&args.scene)?, args)
    }

    /// Checks the goal arguments against a scene already loaded (`args.scene`
    /// is not read): the one place that turns arguments into a problem, for
    /// the CLI and the Python bindings alike.
    pub fn with_scene(loaded: LoadedScene, args: &ProblemArgs) -> Result<Self, CliError> {
        let goal_position = match &args.goal_position {
            Some(v) => parse_finite("--goal-position", ["x", "y", "z"], v)?,
            None => loaded.goal_position,
        };
        let goal_rotation = match &args.goal_rotation {
            Some(v) => parse_rotation("--goal-rotation", v)?,
            None => loaded.goal_rotation,
        };
        let goal_joints = match &args.goal_joints {
            Some(v) => Some(parse_joints("--goal-joints", v, false)?),
            // The scene's goal_q, unless a goal pose is given on the command
            // line or the space is a point space (which plans to the pose).
            None if args.goal_position.is_none()
                && args.goal_rotation.is_none()
                && args.space == SpaceArg::Joint =>
            {
                loaded.goal_q
            }
            None => None,
        };
        if let Some(b) = args.goal_bias
            && !(0.0..=1.0).contains(&b)
        {
            return Err(err(format!(
                "--goal-bias must be a probability in [0, 1], got {b}"
            )));
        }
        if goal_joints.is_some() && args.space != SpaceArg::Joint {
            return Err(err("--goal-joints needs --space joint"));
        }
        if let Some(s) = args.step
            && !(s > 0.0 && s.is_finite())
        {
            return Err(err(format!("--step must be a positive number, got {s}")));
        }
        Ok(Self {
            loaded,
            args: args.clone(),
            goal_position,
            goal_rotation,
            goal_joints,
        })
    }

    /// Planner settings for this problem's space.
    pub fn settings(&self) -> Settings {
        let mut s = Settings::default();
        if self.args.space != SpaceArg::Joint {
            // Point spaces are in metres: the UR3 reaches 0.5 m.
            s.step = 0.05;
        }
        if let Some(step) = self.args.step {
            s.step = step;
        }
        if let Some(n) = self.args.max_iterations {
            s.max_iterations = n;
        }
        if let Some(b) = self.args.goal_bias {
            s.goal_bias = b;
        }
        if self.args.alternate_trees {
            s.balance_trees = false;
        }
        if self.args.no_shortcut {
            s.greedy_shortcut = false;
            s.shortcut_attempts = 0;
        }
        s
    }

    /// The goal configuration planned to, if one is given (`--goal-joints`
    /// or the scene's `goal_q`) instead of a pose.
    pub fn goal_joints(&self) -> Option<Joints> {
        self.goal_joints
    }

    /// The goal flange position in the world, metres (the scene's or `--goal-position`).
    pub fn goal_point(&self) -> [f32; 3] {
        self.goal_position
    }

    /// The flange's start position in the world, metres.
    pub fn start_point(&self) -> [f32; 3] {
        // FK in the world through the scene's base pose (translation and rotation).
        urplan_core::collision::world_frames(
            &UR3.dh,
            self.loaded.scene.base(),
            &self.loaded.start_q,
        )[6]
        .origin
        .to_array()
    }

    /// Runs the planner once with `seed` into `planner` storage.
    pub fn run(&self, seed: u64, planners: &mut Planners) -> PlanReport {
        use rand_core::SeedableRng;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let settings = self.settings();
        let algo = self.args.algo.algorithm();
        match self.args.space {
            SpaceArg::Joint => {
                let t0 = Instant::now();
                let space = JointSpace::new(&self.loaded.scene);
                let start = self.loaded.start_q;
                let goals: Result<heapless::Vec<Joints, 8>, String> = match self.goal_joints {
                    Some(q) => space
                        .check_goal(&q)
                        .map(|()| heapless::Vec::from_slice(&[q]).unwrap_or_default())
                        .map_err(|e| self.describe_goal(e)),
                    None => {
                        let world = pose_from_parts(self.goal_position, self.goal_rotation);
                        space
                            .goal_configurations(&world, &start)
                            .map_err(|e| self.describe_goal(e))
                    }
                };
                let mut report = match goals {
                    Ok(goals) => {
                        let p = &mut planners.joint;
                        let goals = GoalSet::<6, 8>::from_slice(&goals).unwrap_or_default();
                        let outcome = p.solve(&space, algo, &start, &goals, &settings, &mut rng);
                        finish(outcome, p.path(), p.raw_path(), HostPlanner::<6>::BYTES)
                    }
                    Err(why) => {
                        let mut r = finish(
                            Outcome {
                                status: Status::InvalidGoal {
                                    clearance: f32::NEG_INFINITY,
                                    contact: Default::default(),
                                },
                                stats: Default::default(),
                            },
                            &[] as &[[f32; 6]],
                            &[],
                            HostPlanner::<6>::BYTES,
                        );
                        r.goal_error = Some(why);
                        r
                    }
                };
                report.planning_time_s = t0.elapsed().as_secs_f64();
                if let Status::InvalidStart { clearance, contact } = report.outcome.status {
                    report.start_error = Some(format!(
                        "start configuration: {}{}",
                        self.describe_contact(clearance, contact.part, contact.obstacle),
                        if clearance >= 0.0 {
                            " (below MOTION_EPS = 0.0001 m: no certified motion can start there)"
                        } else {
                            ""
                        }
                    ));
                }
                report
            }
            SpaceArg::Point3d => {
                let space = self.point3d();
                let t0 = Instant::now();
                let p = &mut planners.point3;
                let outcome = p.solve_to(
                    &space,
                    algo,
                    &self.start_point(),
                    &self.goal_position,
                    &settings,
                    &mut rng,
                );
                let mut r = finish(outcome, p.path(), p.raw_path(), HostPlanner::<3>::BYTES);
                r.planning_time_s = t0.elapsed().as_secs_f64();
                r
            }
            SpaceArg::Point2d => {
                let space = self.point2d();
                let s = self.start_point();
                let g = self.goal_position;
                let t0 = Instant::now();
                let p = &mut planners.point2;
                let outcome = p.solve_to(
                    &space,
                    algo,
                    &[s[0], s[1]],
                    &[g[0], g[1]],
                    &settings,
                    &mut rng,
                );
                let mut r = finish(outcome, p.path(), p.raw_path(), HostPlanner::<2>::BYTES);
                r.planning_time_s = t0.elapsed().as_secs_f64();
                r
            }
        }
    }

    /// The CLI's one line for a goal error, naming the contact of the best IK solution.
    pub fn describe_goal(&self, e: urplan_core::space::GoalError) -> String {
        match e {
            urplan_core::space::GoalError::InCollision(c) => format!(
                "every goal configuration collides; the best has {}",
                self.describe_contact(c.distance, Some(c.capsule), Some(c.obstacle))
            ),
            other => other.to_string(),
        }
    }

    /// Why a run was not solved, in words: the goal or start error when
    /// there is one, otherwise the status with the figures that explain it.
    pub fn why_unsolved(&self, r: &PlanReport) -> String {
        if let Some(e) = r.goal_error.as_ref().or(r.start_error.as_ref()) {
            return e.clone();
        }
        let point = self.args.space != SpaceArg::Joint;
        let contact = |clearance: f32, c: urplan_core::space::Contact| {
            if point {
                // Point spaces index their own boxes (point2d keeps a subset),
                // so only the clearance is reported.
                format!("clearance {clearance:.4} m of the flange point")
            } else {
                self.describe_contact(clearance, c.part, c.obstacle)
            }
        };
        let eps = urplan_core::space::MOTION_EPS;
        match r.outcome.status {
            Status::Solved => "solved".into(),
            // Outside the margin but within MOTION_EPS of it: core's text says why
            // that still cannot be planned from or to.
            Status::InvalidStart { clearance, .. } | Status::InvalidGoal { clearance, .. }
                if (0.0..eps).contains(&clearance) =>
            {
                r.outcome.status.to_string()
            }
            Status::InvalidStart {
                clearance,
                contact: c,
            } => {
                format!("the start is invalid: {}", contact(clearance, c))
            }
            Status::InvalidGoal {
                clearance,
                contact: c,
            } if clearance.is_finite() => {
                format!("the goal is invalid: {}", contact(clearance, c))
            }
            Status::InvalidGoal { .. } => "the goal is invalid (outside the bounds)".into(),
            Status::IterationLimit => format!(
                "no path within {} samples (raise --max-iterations)",
                r.outcome.stats.iterations
            ),
            Status::CapacityExhausted(c) => format!(
                "the planner ran out of {} before a path was found",
                match c {
                    urplan_core::plan::Capacity::Tree => "tree nodes",
                    urplan_core::plan::Capacity::Path => "path waypoints",
                    urplan_core::plan::Capacity::Goals => "goal slots",
                }
            ),
            other => other.to_string(),
        }
    }

    /// "clearance -0.0068 m, capsule elbow against slab_B", by name.
    fn describe_contact(
        &self,
        clearance: f32,
        part: Option<usize>,
        obstacle: Option<urplan_core::collision::Obstacle>,
    ) -> String {
        let scene = &self.loaded.scene;
        format!(
            "clearance {clearance:.4} m, capsule {} against {}",
            part.and_then(|c| scene.capsule_name(c)).unwrap_or("?"),
            obstacle.map_or("?", |o| scene.obstacle_name(o))
        )
    }

    /// Sampling bounds of the point spaces around the robot base, metres:
    /// ±0.7 m in x and y, 0 to 0.75 m above the base in z (the UR3 reaches 0.5 m
    /// from its shoulder).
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
            let b = self.goal_position[2];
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
}

impl Planners {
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

fn finish<const D: usize>(
    outcome: Outcome,
    path: &[[f32; D]],
    raw: &[[f32; D]],
    bytes: usize,
) -> PlanReport {
    PlanReport {
        outcome,
        goal_error: None,
        start_error: None,
        planning_time_s: 0.0,
        planner_bytes: bytes,
        path: path.iter().map(|q| q.to_vec()).collect(),
        path_raw: raw.iter().map(|q| q.to_vec()).collect(),
    }
}

/// The JSON object of a report.
pub fn report_json(r: &PlanReport) -> Map<String, Value> {
    let s = &r.outcome.stats;
    let mut m = Map::new();
    m.insert("status".into(), json!(r.outcome.status.name()));
    if let Some(e) = r.goal_error.as_ref().or(r.start_error.as_ref()) {
        m.insert("error".into(), json!(e));
    }
    m.insert("iterations".into(), json!(s.iterations));
    m.insert("nodes".into(), json!(s.nodes));
    m.insert("state_checks".into(), json!(s.state_checks));
    m.insert("clearance_evals".into(), json!(s.clearance_evals));
    m.insert("shortcut_evals".into(), json!(s.shortcut_evals));
    m.insert("planning_time_s".into(), json!(r.planning_time_s));
    m.insert("planner_bytes".into(), json!(r.planner_bytes));
    m.insert(
        "path".into(),
        Value::Array(r.path.iter().map(|q| nums(q)).collect()),
    );
    m.insert(
        "path_raw".into(),
        Value::Array(r.path_raw.iter().map(|q| nums(q)).collect()),
    );
    m.insert("path_length".into(), num(s.path_length));
    m.insert("path_length_raw".into(), num(s.path_length_raw));
    m
}

/// Runs `urplan plan`.
pub fn plan(mut a: PlanArgs) -> CliResult {
    a.problem.space = a.space.space;
    let problem = Problem::new(&a.problem)?;
    let mut planners = Planners::new();
    let r = problem.run(a.seed, &mut planners);
    let mut m = report_json(&r);
    let solved = r.outcome.status == Status::Solved;
    let mut traj_error = None;
    if a.traj.trajectory {
        if a.problem.space != SpaceArg::Joint {
            return Err(err("--trajectory needs --space joint"));
        }
        if solved {
            let path: Vec<Joints> = r
                .path
                .iter()
                .map(|q| [q[0], q[1], q[2], q[3], q[4], q[5]])
                .collect();
            match traj_cmd::report(&path, &JointSpace::new(&problem.loaded.scene), &a.traj) {
                Ok(t) => m.extend(t),
                Err(e) => traj_error = Some(e),
            }
        }
    }
    if a.json {
        print_json(&Value::Object(m.clone()));
    } else {
        print_table(&problem, &r, &m);
    }
    if let Some(e) = traj_error {
        return Err(e);
    }
    match failure(&problem, &r) {
        Some(why) => Err(err(why)),
        None => Ok(()),
    }
}

/// The one-line error of a run that did not solve (`plan: InvalidGoal: ...`),
/// `None` for a solved one; the CLI's and the Python bindings' message.
pub fn failure(problem: &Problem, r: &PlanReport) -> Option<String> {
    if r.outcome.status == Status::Solved {
        return None;
    }
    Some(format!(
        "plan: {}: {}",
        r.outcome.status.name(),
        problem.why_unsolved(r)
    ))
}

fn print_table(problem: &Problem, r: &PlanReport, m: &Map<String, Value>) {
    let s = &r.outcome.stats;
    let unit = if problem.args.space == SpaceArg::Joint {
        "rad"
    } else {
        "m"
    };
    println!(
        "scene {}  algo {}  space {}",
        problem.loaded.name,
        problem.args.algo.name(),
        problem.args.space.name()
    );
    println!("status            {}", r.outcome.status.name());
    println!("iterations        {}", s.iterations);
    println!("nodes             {} + {}", s.nodes[0], s.nodes[1]);
    println!("state checks      {}", s.state_checks);
    println!("clearance evals   {}", s.clearance_evals);
    println!("planning time     {:.3} ms", r.planning_time_s * 1e3);
    println!("planner memory    {} bytes", r.planner_bytes);
    println!(
        "path length       {:.4} {unit} (raw {:.4} {unit}, {} -> {} waypoints)",
        s.path_length,
        s.path_length_raw,
        r.path_raw.len(),
        r.path.len()
    );
    for (i, q) in r.path.iter().enumerate() {
        let cells: Vec<String> = q.iter().map(|x| format!("{x:>9.4}")).collect();
        println!("  {i:>3} {}", cells.join(" "));
    }
    for key in [
        "duration_s",
        "duration_stop_and_go_s",
        "setpoints",
        "max_velocity_ratio",
        "max_acceleration_ratio",
    ] {
        if let Some(v) = m.get(key) {
            println!("{key:<22} {v}");
        }
    }
    if let Some(Value::String(e)) = m.get("error") {
        println!("error             {e}");
    }
}
