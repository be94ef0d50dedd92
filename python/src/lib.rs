//! Python bindings of urplan (`import urplan`).
//!
//! A thin layer over urplan's library (`urplan-host-sim`, not its CLI):
//! scenes come from its one scene loader, plans from its one [`Problem`]
//! (the same goal set and path as `urplan plan` for the same seed),
//! trajectories from its [`Timed`]. The library's typed errors become
//! exception classes here ([`plan_error`]), with the CLI's one-line
//! messages. Nothing here re-implements geometry, certification or planning.

use std::cell::RefCell;

use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike2};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use urplan_core::kinematics::{IkOptions, Joints, Pose, UR3, forward, inverse, pose_from_parts};
use urplan_core::plan::{Algorithm, GoalTurns};
use urplan_core::scenes;
use urplan_core::space::{Counters, JointSpace, Space};
use urplan_host_sim::input::{InputError, parse_finite, parse_joints, parse_rotation};
use urplan_host_sim::problem::{
    Goal, PlanError, PlanReport, PlanSettings, Planners, Problem, SceneGoal, SpaceKind,
};
use urplan_host_sim::scene_file::{self, LoadedScene, SceneError as LibSceneError};
use urplan_host_sim::trajectory::{Rate, Timed, TrajSettings};

create_exception!(
    urplan,
    PlanningError,
    PyException,
    "A planning problem that has no solution as posed; the message is the CLI's. Subclasses say which part failed."
);
create_exception!(
    urplan,
    GoalError,
    PlanningError,
    "No valid goal: no IK solution, every goal configuration in collision or out of bounds."
);
create_exception!(
    urplan,
    StartError,
    PlanningError,
    "The start is in collision, out of the limits or too close to an obstacle to move from."
);
create_exception!(
    urplan,
    SearchError,
    PlanningError,
    "No path within the sample budget or the planner's capacity."
);
create_exception!(
    urplan,
    SceneError,
    PyValueError,
    "A scene that cannot be read or that the robot refuses (a ValueError)."
);
create_exception!(
    urplan,
    TrajectoryError,
    PyValueError,
    "A path or settings the time parameterisation refuses (a ValueError)."
);

fn value_error(e: InputError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn scene_error(e: LibSceneError) -> PyErr {
    SceneError::new_err(e.to_string())
}

/// The exception class of a planning error, with `message`: bad settings
/// are a ValueError; the goal, the start and the search have their classes.
fn plan_error(e: &PlanError, message: String) -> PyErr {
    match e {
        PlanError::Goal(_) | PlanError::InvalidGoal { .. } => GoalError::new_err(message),
        PlanError::Start(_) => StartError::new_err(message),
        PlanError::Settings { .. } => PyValueError::new_err(message),
        _ => SearchError::new_err(message),
    }
}

/// Six joint angles (radians) from a sequence or 1-D array, with the CLI's
/// checks. (A `Vec<f64>` argument takes lists, tuples and numpy arrays alike,
/// and costs far less per call than a numpy conversion: the OMPL comparison
/// calls it from every validity check.)
fn joints(what: &str, q: &[f64]) -> PyResult<Joints> {
    parse_joints(what, q, false).map_err(value_error)
}

/// Six joint angles within the UR3's limits.
fn joints_in_limits(what: &str, scene: &LoadedScene, q: &[f64]) -> PyResult<Joints> {
    let q = joints(what, q)?;
    scene
        .scene
        .limits()
        .check(&q)
        .map_err(|e| PyValueError::new_err(format!("{what}: {e}")))?;
    Ok(q)
}

/// A 4×4 homogeneous pose as (position, rotation), finite, named `what`.
fn pose_parts(
    what: &str,
    m: &PyArrayLike2<'_, f64, AllowTypeChange>,
) -> PyResult<([f32; 3], [[f32; 3]; 3])> {
    let a = m.as_array();
    if a.shape() != [4, 4] {
        return Err(PyValueError::new_err(format!(
            "{what}: expected a 4x4 homogeneous matrix, got shape {:?}",
            a.shape()
        )));
    }
    let p = parse_finite(what, ["x", "y", "z"], &[a[[0, 3]], a[[1, 3]], a[[2, 3]]])
        .map_err(value_error)?;
    let r: Vec<f64> = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| a[[i, j]])
        .collect();
    let r = parse_rotation(what, &r).map_err(value_error)?;
    Ok((p, r))
}

fn homogeneous<'py>(py: Python<'py>, t: &Pose) -> Bound<'py, PyArray2<f64>> {
    let h = t.to_homogeneous();
    Array2::from_shape_fn((4, 4), |(i, j)| f64::from(h[(i, j)])).into_pyarray(py)
}

fn rows<'py>(py: Python<'py>, path: &[Joints]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((path.len(), 6), |(i, j)| f64::from(path[i][j])).into_pyarray(py)
}

fn joints_array<'py>(py: Python<'py>, q: &Joints) -> Bound<'py, PyArray1<f64>> {
    q.iter()
        .map(|&x| f64::from(x))
        .collect::<Vec<_>>()
        .into_pyarray(py)
}

/// A planning scene: boxes, floor, robot base, safety margin, and the
/// scene's start configuration and goal pose.
#[pyclass(frozen, module = "urplan")]
struct Scene {
    loaded: LoadedScene,
}

/// Which robot part is closest to which obstacle, and the clearance there.
#[pyclass(frozen, get_all, module = "urplan")]
struct Contact {
    /// The robot's capsule (`"forearm"`, `"wrist3"`, ...).
    capsule: String,
    /// The obstacle: a box's name, `"floor"`, or a capsule (self-collision).
    obstacle: String,
    /// Clearance, metres: the distance minus the scene's margin (negative: in collision).
    clearance: f64,
}

#[pymethods]
impl Contact {
    fn __repr__(&self) -> String {
        format!(
            "Contact(capsule={:?}, obstacle={:?}, clearance={})",
            self.capsule, self.obstacle, self.clearance
        )
    }
}

#[pymethods]
impl Scene {
    /// A built-in scene: "exp1", "exp2" or "exp3".
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        let spec = scenes::by_name(name).ok_or_else(|| {
            let names: Vec<&str> = scenes::ALL.iter().map(|s| s.name).collect();
            PyValueError::new_err(format!(
                "unknown built-in scene '{name}' (built-in: {})",
                names.join(", ")
            ))
        })?;
        Ok(Self {
            loaded: scene_file::from_spec(spec).map_err(scene_error)?,
        })
    }

    /// A scene file (JSON, the format of core/data/scenes/), or a built-in
    /// name, exactly as the CLI's `--scene` reads it.
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<Self> {
        let s = path.to_string_lossy();
        Ok(Self {
            loaded: scene_file::load(&s).map_err(scene_error)?,
        })
    }

    /// The scene's name.
    #[getter]
    fn name(&self) -> &str {
        &self.loaded.name
    }

    /// Safety margin, metres.
    #[getter]
    fn margin(&self) -> f64 {
        f64::from(self.loaded.scene.margin())
    }

    /// The scene's start configuration, radians (6,).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        joints_array(py, &self.loaded.start_q)
    }

    /// The scene's goal flange pose in the world, 4×4.
    #[getter]
    fn goal_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let t = pose_from_parts(self.loaded.goal_position, self.loaded.goal_rotation);
        homogeneous(py, &t)
    }

    /// Clearance of configuration `q` (radians), metres: the smallest
    /// distance from the arm to any box, the floor or itself, minus the margin.
    fn clearance(&self, py: Python<'_>, q: Vec<f64>) -> PyResult<f64> {
        let q = joints_in_limits("clearance", &self.loaded, &q)?;
        let scene = &self.loaded.scene;
        Ok(py.detach(|| f64::from(scene.clearance(&q).distance)))
    }

    /// The closest capsule and obstacle at `q`, by name, with the clearance.
    fn contact(&self, q: Vec<f64>) -> PyResult<Contact> {
        let q = joints_in_limits("contact", &self.loaded, &q)?;
        let scene = &self.loaded.scene;
        let c = scene.clearance(&q);
        Ok(Contact {
            capsule: scene.capsule_name(c.capsule).unwrap_or("?").to_string(),
            obstacle: scene.obstacle_name(c.obstacle).to_string(),
            clearance: f64::from(c.distance),
        })
    }

    /// Whether the straight joint motion from `qa` to `qb` is certified
    /// collision-free: the planner's own check (`Space::motion_valid`), no
    /// sampling. Every point of a valid motion keeps a clearance >= 0.05 mm.
    fn motion_valid(&self, py: Python<'_>, qa: Vec<f64>, qb: Vec<f64>) -> PyResult<bool> {
        let a = joints_in_limits("motion_valid: qa", &self.loaded, &qa)?;
        let b = joints_in_limits("motion_valid: qb", &self.loaded, &qb)?;
        let space = JointSpace::new(&self.loaded.scene);
        Ok(py.detach(|| {
            let ca = space.clearance(&a);
            let cb = space.clearance(&b);
            space.motion_valid(&a, ca, &b, cb, &mut Counters::default())
        }))
    }

    /// Joint position limits, radians: shape (6, 2), [lower, upper] per joint.
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let l = &self.loaded.scene.limits().position;
        Array2::from_shape_fn((6, 2), |(i, j)| f64::from(l[i][j])).into_pyarray(py)
    }

    /// The collision-free IK solutions of a flange pose in the world
    /// (default: the scene's goal), each the 2π-equivalent nearest to `near`
    /// (default: the scene's start): the goal configurations the planner
    /// itself plans to.
    #[pyo3(signature = (goal_pose=None, near=None))]
    fn goal_configurations<'py>(
        &self,
        py: Python<'py>,
        goal_pose: Option<PyArrayLike2<'py, f64, AllowTypeChange>>,
        near: Option<Vec<f64>>,
    ) -> PyResult<Vec<Bound<'py, PyArray1<f64>>>> {
        let (p, r) = match &goal_pose {
            Some(m) => pose_parts("goal_pose", m)?,
            None => (self.loaded.goal_position, self.loaded.goal_rotation),
        };
        let near = match &near {
            Some(q) => joints("near", q)?,
            None => self.loaded.start_q,
        };
        let goal = Goal::Pose {
            position: p,
            rotation: r,
            listed: None,
        };
        let settings = PlanSettings {
            goal_turns: GoalTurns::Off,
            ..PlanSettings::default()
        };
        let problem = Problem::new(self.loaded.clone(), near, goal, settings)
            .map_err(|e| plan_error(&e, format!("goal_configurations: {e}")))?;
        let goals = py
            .detach(|| problem.goal_set())
            .map_err(|e| GoalError::new_err(format!("goal_configurations: {e}")))?;
        Ok(goals.all().iter().map(|q| joints_array(py, q)).collect())
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}, {} boxes, margin {} m)",
            self.loaded.name,
            self.loaded.scene.box_count(),
            self.loaded.scene.margin()
        )
    }
}

/// One planning run's result.
#[pyclass(frozen, get_all, module = "urplan")]
struct Plan {
    /// "Solved", "InvalidStart", "InvalidGoal", "IterationLimit", ...
    status: String,
    /// Why it did not solve (the CLI's one line), or None.
    error: Option<String>,
    /// The shortcut path, radians, N×6.
    path: Py<PyArray2<f64>>,
    /// The path as the planner found it, before shortcutting, N×6.
    path_raw: Py<PyArray2<f64>>,
    /// Samples drawn.
    iterations: u32,
    /// Nodes in the start and goal trees.
    nodes: (u32, u32),
    /// Configurations checked as candidate nodes or path points.
    state_checks: u64,
    /// Clearance evaluations of any kind.
    clearance_evals: u64,
    /// Wall-clock seconds of goal IK, planning and shortcutting (the CLI's figure).
    planning_time_s: f64,
    /// Length of `path`, radians (Euclidean in joint space).
    path_length: f64,
    /// Length of `path_raw`, radians.
    path_length_raw: f64,
    /// The goal set planned to, M×6: the first stage, then the later one.
    goal_set: Py<PyArray2<f64>>,
    /// How many rows of `goal_set` form the first stage.
    first_stage: usize,
}

#[pymethods]
impl Plan {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "Plan(status={:?}, waypoints={}, path_length={:.4}, planning_time_s={:.6})",
            self.status,
            self.path.bind(py).len().unwrap_or(0),
            self.path_length,
            self.planning_time_s
        )
    }
}

thread_local! {
    // ~0.5 MB of planner storage per thread, allocated once, as the CLI's bench does.
    static PLANNERS: RefCell<Planners> = RefCell::new(Planners::new());
}

/// The UR3's flange pose in its base frame at `q` (radians): a 4×4 matrix.
#[pyfunction]
fn fk<'py>(py: Python<'py>, q: Vec<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let q = joints("fk", &q)?;
    Ok(homogeneous(py, &forward(&UR3.dh, &q)))
}

/// Every IK solution (at most 8) of a flange pose in the UR3's base frame,
/// within the joint limits; each as the 2π-equivalent nearest to `near`.
#[pyfunction]
#[pyo3(signature = (pose, near=None))]
fn ik<'py>(
    py: Python<'py>,
    pose: PyArrayLike2<'py, f64, AllowTypeChange>,
    near: Option<Vec<f64>>,
) -> PyResult<Vec<Bound<'py, PyArray1<f64>>>> {
    let (p, r) = pose_parts("pose", &pose)?;
    let near = near.map(|n| joints("near", &n)).transpose()?;
    let opts = IkOptions {
        near,
        free_q6: near.map_or(0.0, |q| q[5]),
    };
    let sols = inverse(&UR3.dh, &UR3.limits, &pose_from_parts(p, r), &opts)
        .map_err(|e| GoalError::new_err(format!("ik: {e}")))?;
    Ok(sols.iter().map(|q| joints_array(py, q)).collect())
}

/// Plans a collision-free joint path with the CLI's planner and defaults.
#[pyfunction]
#[pyo3(signature = (
    scene, start=None, goal_pose=None, goal_q=None, goal=None, goal_turns="staged",
    algo="connect", seed=1, shortcut=true, step=None, max_iterations=None, goal_bias=None,
    raise_on_failure=true
))]
#[allow(clippy::too_many_arguments)]
fn plan(
    py: Python<'_>,
    scene: &Scene,
    start: Option<Vec<f64>>,
    goal_pose: Option<PyArrayLike2<'_, f64, AllowTypeChange>>,
    goal_q: Option<Vec<f64>>,
    goal: Option<&str>,
    goal_turns: &str,
    algo: &str,
    seed: u64,
    shortcut: bool,
    step: Option<f32>,
    max_iterations: Option<u32>,
    goal_bias: Option<f32>,
    raise_on_failure: bool,
) -> PyResult<Plan> {
    let mut settings = PlanSettings::new(SpaceKind::Joint);
    settings.algorithm = match algo {
        "connect" => Algorithm::RrtConnect,
        "rrt" => Algorithm::Rrt,
        other => {
            return Err(PyValueError::new_err(format!(
                "algo: expected 'connect' or 'rrt', got '{other}'"
            )));
        }
    };
    settings.goal_turns = match goal_turns {
        "staged" => GoalTurns::Staged,
        "off" => GoalTurns::Off,
        other => {
            return Err(PyValueError::new_err(format!(
                "goal_turns: expected 'staged' or 'off', got '{other}'"
            )));
        }
    };
    let p = &mut settings.planner;
    if let Some(s) = step {
        p.step = s;
    }
    if let Some(n) = max_iterations {
        p.max_iterations = n;
    }
    if let Some(b) = goal_bias {
        p.goal_bias = b;
    }
    if !shortcut {
        p.greedy_shortcut = false;
        p.shortcut_attempts = 0;
    }
    let given = [goal_pose.is_some(), goal_q.is_some(), goal.is_some()];
    if given.iter().filter(|&&g| g).count() > 1 {
        return Err(PyValueError::new_err(
            "give one of goal_pose, goal_q and goal",
        ));
    }
    let loaded = scene.loaded.clone();
    let start = match &start {
        Some(s) => joints_in_limits("start", &scene.loaded, s)?,
        None => loaded.start_q,
    };
    let goal = if let Some(m) = &goal_pose {
        let (position, rotation) = pose_parts("goal_pose", m)?;
        Goal::Pose {
            position,
            rotation,
            listed: None,
        }
    } else if let Some(q) = &goal_q {
        Goal::Joints(joints("goal_q", q)?)
    } else {
        let choice = match goal {
            None => SceneGoal::Default,
            Some("q") => SceneGoal::Joints,
            Some("pose") => SceneGoal::Pose,
            Some(other) => {
                return Err(PyValueError::new_err(format!(
                    "goal: expected 'q' or 'pose', got '{other}'"
                )));
            }
        };
        choice
            .goal(&loaded, SpaceKind::Joint)
            .map_err(|e| GoalError::new_err(e.to_string()))?
    };
    let problem =
        Problem::new(loaded, start, goal, settings).map_err(|e| plan_error(&e, e.to_string()))?;
    let r = py.detach(|| PLANNERS.with(|p| problem.plan(seed, &mut p.borrow_mut())));
    let error = r.failure().map(|f| f.to_string());
    if raise_on_failure && let (Some(e), Some(message)) = (&r.error, &error) {
        return Err(plan_error(e, message.clone()));
    }
    Ok(plan_object(py, &r, error))
}

fn plan_object(py: Python<'_>, r: &PlanReport, error: Option<String>) -> Plan {
    let s = &r.outcome.stats;
    let none: &[Joints] = &[];
    Plan {
        status: r.outcome.status.name().to_string(),
        error,
        path: rows(py, r.path.joints().unwrap_or(none)).unbind(),
        path_raw: rows(py, r.path_raw.joints().unwrap_or(none)).unbind(),
        iterations: s.iterations,
        nodes: (s.nodes[0], s.nodes[1]),
        state_checks: u64::from(s.state_checks),
        clearance_evals: u64::from(s.clearance_evals),
        planning_time_s: r.planning_time_s,
        path_length: f64::from(s.path_length),
        path_length_raw: f64::from(s.path_length_raw),
        goal_set: rows(py, r.goal_set.goals.joints().unwrap_or(none)).unbind(),
        first_stage: r.goal_set.first_stage,
    }
}

/// Times a joint path into setpoints at the controller rate (125 Hz CB3 or
/// 500 Hz e-Series): returns (t, q, qd) with shapes (M,), (M, 6), (M, 6).
#[pyfunction]
#[pyo3(signature = (scene, path, rate=125, speed=1.0, blend_tolerance=0.05, jerk=0.0))]
#[allow(clippy::type_complexity)]
fn trajectory<'py>(
    py: Python<'py>,
    scene: &Scene,
    path: PyArrayLike2<'py, f64, AllowTypeChange>,
    rate: u32,
    speed: f32,
    blend_tolerance: f32,
    jerk: f32,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
)> {
    let a = path.as_array();
    if a.ndim() != 2 || a.shape()[1] != 6 {
        return Err(PyValueError::new_err(format!(
            "trajectory: path must be N×6 joint angles, got shape {:?}",
            a.shape()
        )));
    }
    let mut waypoints: Vec<Joints> = Vec::with_capacity(a.shape()[0]);
    for (i, row) in a.outer_iter().enumerate() {
        let v: Vec<f64> = row.iter().copied().collect();
        waypoints
            .push(parse_joints(&format!("trajectory: path[{i}]"), &v, false).map_err(value_error)?);
    }
    let rate = Rate::from_hz(rate).map_err(|e| PyValueError::new_err(format!("rate: {e}")))?;
    let settings = TrajSettings {
        rate,
        speed,
        blend_tolerance,
        jerk,
    };
    let model = &scene.loaded.scene;
    let timed = py
        .detach(|| Timed::new(&waypoints, model, &settings))
        .map_err(|e| TrajectoryError::new_err(e.to_string()))?;
    let n = timed.setpoints.len();
    let (mut t, mut q, mut qd) = (
        Vec::with_capacity(n),
        Vec::with_capacity(6 * n),
        Vec::with_capacity(6 * n),
    );
    for p in &timed.setpoints {
        t.push(f64::from(p.t));
        q.extend(p.q.iter().map(|&x| f64::from(x)));
        qd.extend(p.qd.iter().map(|&x| f64::from(x)));
    }
    let m = t.len();
    let shape = |v: Vec<f64>| Array2::from_shape_vec((m, 6), v).map(|a| a.into_pyarray(py));
    Ok((
        t.into_pyarray(py),
        shape(q).map_err(|e| PyValueError::new_err(e.to_string()))?,
        shape(qd).map_err(|e| PyValueError::new_err(e.to_string()))?,
    ))
}

/// urplan: whole-arm motion planning for the UR3 (see urplan.pyi).
#[pymodule]
fn urplan(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Scene>()?;
    m.add_class::<Contact>()?;
    m.add_class::<Plan>()?;
    m.add_function(wrap_pyfunction!(fk, m)?)?;
    m.add_function(wrap_pyfunction!(ik, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory, m)?)?;
    m.add("PlanningError", m.py().get_type::<PlanningError>())?;
    m.add("GoalError", m.py().get_type::<GoalError>())?;
    m.add("StartError", m.py().get_type::<StartError>())?;
    m.add("SearchError", m.py().get_type::<SearchError>())?;
    m.add("SceneError", m.py().get_type::<SceneError>())?;
    m.add("TrajectoryError", m.py().get_type::<TrajectoryError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
