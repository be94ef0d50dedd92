//! `urplan bench suite`'s runs: each suite problem as a [`Problem`] (the
//! same goal set and planner as `urplan plan`), planned with the host's
//! capacities or the firmware's, and the statistics per family.

use std::path::{Path, PathBuf};

use serde::Serialize;
use urplan_core::kinematics::UPRIGHT;
use urplan_core::plan::{Planner, Status};

use super::SuiteError;
use super::families::FAMILIES;
use crate::problem::{PlanError, PlanReport, PlanSettings, Planners, Problem, SceneGoal};
use crate::scene_file::{self, LoadedScene};
use crate::stats::Summary;

/// The firmware's tree capacity (nodes a tree).
pub const FIRMWARE_NODES: usize = 1024;
/// The firmware's path capacity, waypoints.
pub const FIRMWARE_PATH: usize = 64;

/// Where a suite run starts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SuiteStart {
    /// The UR3's upright home, [`UPRIGHT`], as MotionBenchMaker starts from
    /// the robot's default state.
    #[default]
    Home,
    /// The problem's `start_q`: another member's grasp configuration (the
    /// hard variant).
    Member,
}

impl SuiteStart {
    /// The report's name: `home` or `member`.
    pub fn name(self) -> &'static str {
        match self {
            SuiteStart::Home => "home",
            SuiteStart::Member => "member",
        }
    }
}

/// How the suite is planned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SuiteSettings {
    /// The planner (RRT-Connect in joint space by default).
    pub plan: PlanSettings,
    /// The goal: the problem's pose (its `goal_q` first) or `goal_q` alone.
    pub goal: SceneGoal,
    /// The start.
    pub start: SuiteStart,
    /// Planner runs per problem (seeds 0 .. K-1).
    pub runs_per_problem: u64,
    /// Plan with the firmware's capacities instead of the host's.
    pub firmware_capacities: bool,
}

impl Default for SuiteSettings {
    /// RRT-Connect, default settings, staged turns, pose goal, home start,
    /// one run a problem, host capacities.
    fn default() -> Self {
        Self {
            plan: PlanSettings::default(),
            goal: SceneGoal::Pose,
            start: SuiteStart::Home,
            runs_per_problem: 1,
            firmware_capacities: false,
        }
    }
}

/// The problem a suite file poses under `settings`.
pub fn problem(loaded: &LoadedScene, settings: &SuiteSettings) -> Result<Problem, PlanError> {
    let goal = settings
        .goal
        .goal(loaded, settings.plan.space)
        .map_err(PlanError::Goal)?;
    let start = match settings.start {
        SuiteStart::Home => UPRIGHT,
        SuiteStart::Member => loaded.start_q,
    };
    Problem::new(loaded.clone(), start, goal, settings.plan)
}

/// A suite problem: its family, name and scene.
#[derive(Clone, Debug)]
pub struct SuiteProblem {
    /// The family.
    pub family: String,
    /// `FAMILY_NNN`.
    pub name: String,
    /// The scene.
    pub loaded: LoadedScene,
}

/// Which problems: a directory as `suite generate` writes it, or the
/// generated suite (seed 1), all families or one.
#[derive(Clone, Debug, PartialEq)]
pub enum Problems {
    /// `DIR/FAMILY/*.json`.
    Dir(PathBuf),
    /// Generated in memory.
    Generated {
        /// Only this family.
        family: Option<String>,
        /// Problems a family.
        per_family: usize,
    },
}

/// The problems, family by family.
pub fn load(which: &Problems) -> Result<Vec<SuiteProblem>, SuiteError> {
    let mut out = Vec::new();
    match which {
        Problems::Dir(dir) => {
            for fam in FAMILIES {
                let Ok(rd) = std::fs::read_dir(dir.join(fam)) else {
                    continue;
                };
                let mut files: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
                files.retain(|p| p.extension().is_some_and(|x| x == "json"));
                files.sort();
                for f in files {
                    let loaded = load_file(&f)?;
                    out.push(SuiteProblem {
                        family: fam.to_string(),
                        name: loaded.name.clone(),
                        loaded,
                    });
                }
            }
            if out.is_empty() {
                return Err(SuiteError::NoProblems { dir: dir.clone() });
            }
        }
        Problems::Generated { family, per_family } => {
            let fams: Vec<usize> = match family {
                Some(f) => vec![
                    FAMILIES
                        .iter()
                        .position(|x| x == f)
                        .ok_or_else(|| SuiteError::UnknownFamily { name: f.clone() })?,
                ],
                None => (0..FAMILIES.len()).collect(),
            };
            for f in fams {
                for i in 0..*per_family {
                    let g = super::generate(f, i, 1)?;
                    let loaded = scene_file::parse(&g.text, &g.name).map_err(SuiteError::Scene)?;
                    out.push(SuiteProblem {
                        family: FAMILIES[f].to_string(),
                        name: g.name,
                        loaded,
                    });
                }
            }
        }
    }
    Ok(out)
}

fn load_file(f: &Path) -> Result<LoadedScene, SuiteError> {
    scene_file::load(&f.to_string_lossy()).map_err(SuiteError::Scene)
}

/// Planner storage for the suite: the host's planners, and the firmware's
/// capacities in a planner of their own.
pub struct SuitePlanners {
    host: Planners,
    firmware: Box<Planner<6, FIRMWARE_NODES, FIRMWARE_PATH>>,
}

impl Default for SuitePlanners {
    fn default() -> Self {
        Self {
            host: Planners::new(),
            firmware: Box::new(Planner::new()),
        }
    }
}

/// Plans `problem` once with `seed`, in the capacities `settings` asks for.
pub fn run(
    problem: &Problem,
    seed: u64,
    settings: &SuiteSettings,
    planners: &mut SuitePlanners,
) -> PlanReport {
    if settings.firmware_capacities {
        problem.plan_in(seed, &mut planners.firmware)
    } else {
        problem.plan(seed, &mut planners.host)
    }
}

/// Statistics of many runs (a family, or all).
#[derive(Clone, Debug, Default)]
pub struct Tally {
    /// Problems.
    pub problems: usize,
    /// Runs.
    pub runs: usize,
    /// Solved runs.
    pub solved: usize,
    time: Vec<f64>,
    iters: Vec<f64>,
    nodes: Vec<f64>,
    raw: Vec<f64>,
    short: Vec<f64>,
    /// Clearance evaluations and iterations of every run, solved or not.
    evals_all: Vec<f64>,
    /// Of those, the evaluations after the path was found (solved runs).
    shortcut_evals: Vec<f64>,
    iters_all: Vec<f64>,
    time_all: Vec<f64>,
}

/// Every run of a tally, solved or not.
#[derive(Clone, Debug, Serialize)]
pub struct AllRuns {
    /// Clearance evaluations.
    pub clearance_evals: Option<Summary>,
    /// Samples drawn.
    pub iterations: Option<Summary>,
    /// Planning time, seconds.
    pub time_s: Option<Summary>,
    /// Planning time over clearance evaluations, µs.
    pub us_per_clearance_eval: f64,
}

/// A tally as the report gives it.
#[derive(Clone, Debug, Serialize)]
pub struct TallyReport {
    /// Problems.
    pub problems: usize,
    /// Runs.
    pub runs: usize,
    /// Solved runs.
    pub solved: usize,
    /// Solved over runs.
    pub success_rate: f64,
    /// Planning time of the solved runs, seconds.
    pub time_s: Option<Summary>,
    /// Samples of the solved runs.
    pub iterations: Option<Summary>,
    /// Median nodes in both trees, solved runs.
    pub tree_nodes_median: Option<f64>,
    /// Median path length as found, radians.
    pub path_length_raw_median: Option<f64>,
    /// Median shortcut path length, radians.
    pub path_length_median: Option<f64>,
    /// Clearance evaluations after the path was found, solved runs.
    pub shortcut_evals: Option<Summary>,
    /// Every run.
    pub all_runs: AllRuns,
}

impl Tally {
    /// An empty tally of `problems` problems.
    pub fn new(problems: usize) -> Self {
        Self {
            problems,
            ..Self::default()
        }
    }

    /// Adds a run.
    pub fn add(&mut self, r: &PlanReport) {
        let s = &r.outcome.stats;
        self.runs += 1;
        self.evals_all.push(f64::from(s.clearance_evals));
        self.iters_all.push(f64::from(s.iterations));
        self.time_all.push(r.planning_time_s);
        if r.outcome.status == Status::Solved {
            self.solved += 1;
            self.time.push(r.planning_time_s);
            self.iters.push(f64::from(s.iterations));
            self.nodes.push(f64::from(s.nodes[0] + s.nodes[1]));
            self.raw.push(f64::from(s.path_length_raw));
            self.short.push(f64::from(s.path_length));
            self.shortcut_evals.push(f64::from(s.shortcut_evals));
        }
    }

    /// The report.
    pub fn report(&self) -> TallyReport {
        let med = |v: &[f64]| Summary::of(v).map(|s| s.median);
        TallyReport {
            problems: self.problems,
            runs: self.runs,
            solved: self.solved,
            success_rate: self.solved as f64 / self.runs.max(1) as f64,
            time_s: Summary::of(&self.time),
            iterations: Summary::of(&self.iters),
            tree_nodes_median: med(&self.nodes),
            path_length_raw_median: med(&self.raw),
            path_length_median: med(&self.short),
            shortcut_evals: Summary::of(&self.shortcut_evals),
            all_runs: AllRuns {
                clearance_evals: Summary::of(&self.evals_all),
                iterations: Summary::of(&self.iters_all),
                time_s: Summary::of(&self.time_all),
                us_per_clearance_eval: 1e6 * self.time_all.iter().sum::<f64>()
                    / self.evals_all.iter().sum::<f64>().max(1.0),
            },
        }
    }
}
