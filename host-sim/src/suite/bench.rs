//! `urplan bench suite`: RRT-Connect in joint space on the suite's
//! problems, per family, with the planner's default settings and the host's
//! capacities (or the firmware's, `--firmware-capacities`).

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use serde_json::{Value, json};
use urplan_core::kinematics::{Joints, UPRIGHT, pose_from_parts};
use urplan_core::plan::{Algorithm, GoalSet, POSE_GOALS, Planner, Settings, Stats, Status};
use urplan_core::space::JointSpace;

use super::families::FAMILIES;
use crate::output::{CliError, CliResult, err, print_json, progress_bar};
use crate::plan_cmd::{HOST_NODES, HOST_PATH};
use crate::scene_file::{self, LoadedScene};

/// The firmware's tree capacity (nodes a tree) and path capacity.
pub const FIRMWARE_NODES: usize = 1024;
/// The firmware's path capacity, waypoints.
pub const FIRMWARE_PATH: usize = 64;

/// Arguments of `urplan bench suite`.
#[derive(Args, Debug, Clone)]
pub struct SuiteBenchArgs {
    /// A directory of suite problems (`FAMILY/*.json`, as `suite generate`
    /// writes); default: the 700-problem suite (seed 1), generated in memory.
    #[arg(long, conflicts_with = "family")]
    pub dir: Option<PathBuf>,
    /// Only this family of the generated suite.
    #[arg(long)]
    pub family: Option<String>,
    /// Problems a family when generating in memory.
    #[arg(long, default_value_t = 100)]
    pub per_family: usize,
    /// Planner runs per problem (seeds 0 .. K-1).
    #[arg(long, default_value_t = 1)]
    pub runs_per_problem: u64,
    /// The goal: `q`, the problem's `goal_q` alone (MotionBenchMaker's joint
    /// goal), or `pose`, the grasp pose: the goal tree is rooted at `goal_q`
    /// and at every other valid IK solution of the same flange pose, and if
    /// that fails within 20 000 samples, also at their base and shoulder
    /// turns (see [`run_with`]).
    #[arg(long, value_enum, default_value = "pose")]
    pub goal: GoalKind,
    /// The start: `problem`, the problem's `start_q` (another member's grasp
    /// configuration), or `home`, the UR3's upright home [0, -π/2, 0, -π/2,
    /// 0, 0], as MotionBenchMaker starts from the robot's default state.
    #[arg(long, value_enum, default_value = "problem")]
    pub start: StartKind,
    /// Plan with the firmware's capacities (1024 nodes a tree, 64 waypoints)
    /// instead of the host's (4096, 128).
    #[arg(long)]
    pub firmware_capacities: bool,
}

/// What a suite problem's goal is (see [`SuiteBenchArgs::goal`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum GoalKind {
    /// `goal_q` only.
    Q,
    /// `goal_q` and the other valid IK solutions of the grasp pose, then
    /// their base and shoulder turns.
    Pose,
}

/// Where a suite run starts (see [`SuiteBenchArgs::start`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum StartKind {
    /// The problem's `start_q`.
    Problem,
    /// The upright home, [`UPRIGHT`].
    Home,
}

/// Samples the first stage of a suite run may draw, planning to the goals
/// nearest the start alone, before the other turns join the goal set.
pub const NEAR_STAGE: u32 = 20_000;

/// The goal set of a suite problem, in the order a run tries it.
#[derive(Clone, Debug)]
pub struct Goals {
    /// `goal_q`, then (for [`GoalKind::Pose`]) every other collision-free IK
    /// solution of the goal pose, nearest-equivalent to the start, then the
    /// other turns of the base and shoulder joints of each within the joint
    /// limits ([`urplan_core::kinematics::JointLimits::for_each_turn`]): the
    /// base turned the other way round, the shoulder over the top instead
    /// of under: the same grasp in the world, reached by other motions.
    pub all: Vec<Joints>,
    /// How many of [`all`](Self::all) come before the turns.
    pub near: usize,
}

impl Goals {
    /// `true` when `q` is one of the goals.
    pub fn contains(&self, q: &Joints) -> bool {
        self.all.contains(q)
    }
}

/// The goal set of a suite problem (see [`Goals`]; for [`GoalKind::Q`],
/// `goal_q` alone and no turns).
pub fn goals(loaded: &LoadedScene, kind: GoalKind) -> Result<Goals, String> {
    let goal = loaded.goal_q.ok_or("the problem has no goal_q")?;
    let mut all = vec![goal];
    if kind == GoalKind::Q {
        return Ok(Goals { all, near: 1 });
    }
    let new = |all: &[Joints], q: &Joints| {
        all.iter()
            .all(|g| (0..6).map(|i| (q[i] - g[i]).abs()).fold(0.0f32, f32::max) > 1e-3)
    };
    let world = pose_from_parts(loaded.goal_position, loaded.goal_rotation);
    let space = JointSpace::new(&loaded.scene);
    if let Ok(sols) = space.goal_configurations(&world, &loaded.start_q) {
        for q in sols {
            if new(&all, &q) {
                all.push(q);
            }
        }
    }
    let near = all.len();
    let limits = loaded.scene.limits();
    for q in all.clone() {
        limits.for_each_turn(&q, [true, true, false, false, false, false], &mut |v| {
            if new(&all, v) {
                all.push(*v);
            }
        });
    }
    Ok(Goals { all, near })
}

/// One planning run on a suite problem.
#[derive(Clone, Debug)]
pub struct Run {
    /// How it ended.
    pub status: Status,
    /// The planner's statistics (both stages' samples and evaluations
    /// summed; the trees and lengths of the last).
    pub stats: Stats,
    /// Planning and shortcutting time, seconds.
    pub time_s: f64,
    /// The shortcut path, joint radians.
    pub path: Vec<Joints>,
}

/// Plans `loaded` from `start_q` to `goals` with RRT-Connect and default
/// settings in `planner`, seeded with `seed`.
pub fn run_one<const N: usize, const P: usize>(
    planner: &mut Planner<6, N, P>,
    loaded: &LoadedScene,
    goals: &Goals,
    seed: u64,
) -> Result<Run, String> {
    run_with(planner, loaded, goals, seed, &Settings::default())
}

/// [`run_one`] with other settings, in two stages: RRT-Connect to the goals
/// before the turns ([`Goals::near`]) for up to [`NEAR_STAGE`] samples;
/// if that runs out of samples or tree capacity, a fresh RRT-Connect to
/// every goal with the rest of `settings.max_iterations`, drawing on the
/// same random stream. A problem solved within [`NEAR_STAGE`] samples
/// gets the same path as without the turns; one whose goal set has no
/// turns (`--goal q`) has one stage with the whole budget. Measured
/// (`urplan bench suite --runs-per-problem 3`, 700 problems, 200 000
/// samples): 2 050 of 2 100 runs solved without the turns, 2 066 with them
/// in the second stage, 2 066 with them from the first sample, whose paths
/// are longer (median 5.03 rad against 4.93 for seed 0; bookshelf_small
/// 6.71 against 5.20), because a turned goal is further from the start.
pub fn run_with<const N: usize, const P: usize>(
    planner: &mut Planner<6, N, P>,
    loaded: &LoadedScene,
    goals: &Goals,
    seed: u64,
    settings: &Settings,
) -> Result<Run, String> {
    use rand_core::SeedableRng;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let space = JointSpace::new(&loaded.scene);
    let mut set: GoalSet<6, POSE_GOALS> = GoalSet::new();
    for (i, q) in goals.all.iter().enumerate() {
        let pushed = if i < goals.near {
            set.push(*q)
        } else {
            set.push_later(*q)
        };
        pushed.map_err(|_| "more goals than the goal set holds".to_string())?;
    }
    let settings = Settings {
        first_stage_iterations: NEAR_STAGE,
        ..*settings
    };
    let t0 = Instant::now();
    let out = planner.solve(
        &space,
        Algorithm::RrtConnect,
        &loaded.start_q,
        &set,
        &settings,
        &mut rng,
    );
    let time_s = t0.elapsed().as_secs_f64();
    Ok(Run {
        status: out.status,
        stats: out.stats,
        time_s,
        path: planner.path().to_vec(),
    })
}

fn load_problems(a: &SuiteBenchArgs) -> Result<Vec<(String, String, LoadedScene)>, CliError> {
    let mut out = Vec::new();
    if let Some(dir) = &a.dir {
        for fam in FAMILIES {
            let d = dir.join(fam);
            let Ok(rd) = std::fs::read_dir(&d) else {
                continue;
            };
            let mut files: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
            files.retain(|p| p.extension().is_some_and(|x| x == "json"));
            files.sort();
            for f in files {
                let s = f.to_string_lossy().to_string();
                let l = scene_file::load(&s)?;
                out.push((fam.to_string(), l.name.clone(), l));
            }
        }
        if out.is_empty() {
            return Err(err(format!(
                "--dir {}: no FAMILY/*.json problem files",
                dir.display()
            )));
        }
        return Ok(out);
    }
    let fams: Vec<usize> = match &a.family {
        Some(f) => vec![
            FAMILIES
                .iter()
                .position(|x| x == f)
                .ok_or_else(|| err(format!("--family {f}: not one of {}", FAMILIES.join(", "))))?,
        ],
        None => (0..FAMILIES.len()).collect(),
    };
    for f in fams {
        for i in 0..a.per_family {
            let g = super::generate(f, i, 1).map_err(err)?;
            let l = scene_file::parse(&g.text, &g.name).map_err(err)?;
            out.push((FAMILIES[f].to_string(), g.name, l));
        }
    }
    Ok(out)
}

fn stats(xs: &[f64]) -> Value {
    if xs.is_empty() {
        return json!(null);
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    let p95 = v[((0.95 * n as f64).ceil() as usize).clamp(1, n) - 1];
    json!({
        "mean": v.iter().sum::<f64>() / n as f64,
        "median": median,
        "p95": p95,
        "max": v[n - 1],
    })
}

#[derive(Default)]
struct Acc {
    problems: usize,
    runs: usize,
    solved: usize,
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

impl Acc {
    fn add(&mut self, r: &Run) {
        self.runs += 1;
        self.evals_all.push(r.stats.clearance_evals as f64);
        self.iters_all.push(r.stats.iterations as f64);
        self.time_all.push(r.time_s);
        if r.status == Status::Solved {
            self.solved += 1;
            self.time.push(r.time_s);
            self.iters.push(r.stats.iterations as f64);
            self.nodes
                .push((r.stats.nodes[0] + r.stats.nodes[1]) as f64);
            self.raw.push(r.stats.path_length_raw as f64);
            self.short.push(r.stats.path_length as f64);
            self.shortcut_evals.push(r.stats.shortcut_evals as f64);
        }
    }

    fn json(&self) -> Value {
        let med = |v: &[f64]| stats(v).get("median").cloned().unwrap_or(json!(null));
        json!({
            "problems": self.problems,
            "runs": self.runs,
            "solved": self.solved,
            "success_rate": self.solved as f64 / self.runs.max(1) as f64,
            "time_s": stats(&self.time),
            "iterations": stats(&self.iters),
            "tree_nodes_median": med(&self.nodes),
            "path_length_raw_median": med(&self.raw),
            "path_length_median": med(&self.short),
            "shortcut_evals": stats(&self.shortcut_evals),
            "all_runs": {
                "clearance_evals": stats(&self.evals_all),
                "iterations": stats(&self.iters_all),
                "time_s": stats(&self.time_all),
                "us_per_clearance_eval": 1e6 * self.time_all.iter().sum::<f64>()
                    / self.evals_all.iter().sum::<f64>().max(1.0),
            },
        })
    }
}

/// Runs `urplan bench suite`.
///
/// `step` and `max_iterations` are `bench`'s `--step` and
/// `--max-iterations` (default: the planner's defaults).
pub fn bench_suite(
    a: &SuiteBenchArgs,
    step: Option<f32>,
    max_iterations: Option<u32>,
    json_out: bool,
) -> CliResult {
    if !(1..=1000).contains(&a.runs_per_problem) {
        return Err(err(format!(
            "--runs-per-problem: {} is outside 1..=1000",
            a.runs_per_problem
        )));
    }
    let problems = load_problems(a)?;
    let mut settings = Settings::default();
    if let Some(n) = max_iterations {
        settings.max_iterations = n;
    }
    if let Some(s) = step {
        if !(s > 0.0 && s.is_finite()) {
            return Err(err(format!("--step must be a positive number, got {s}")));
        }
        settings.step = s;
    }
    let mut host: Box<Planner<6, HOST_NODES, HOST_PATH>> = Box::new(Planner::new());
    let mut fw: Box<Planner<6, FIRMWARE_NODES, FIRMWARE_PATH>> = Box::new(Planner::new());
    let mut all = Acc::default();
    let mut fams: Vec<(String, Acc)> = Vec::new();
    let mut failures: Vec<Value> = Vec::new();
    let mut by_status: std::collections::BTreeMap<&'static str, usize> = Default::default();
    let mut i = 0;
    while i < problems.len() {
        let fam = problems[i].0.clone();
        let n = problems[i..].iter().take_while(|p| p.0 == fam).count();
        let bar = progress_bar(
            n as u64 * a.runs_per_problem,
            &format!("runs of {fam}"),
            json_out,
        );
        let mut acc = Acc {
            problems: n,
            ..Default::default()
        };
        for (_, name, loaded) in &problems[i..i + n] {
            let home;
            let loaded = match a.start {
                StartKind::Problem => loaded,
                StartKind::Home => {
                    home = LoadedScene {
                        start_q: UPRIGHT,
                        ..loaded.clone()
                    };
                    &home
                }
            };
            let g = goals(loaded, a.goal).map_err(|e| err(format!("{name}: {e}")))?;
            for seed in 0..a.runs_per_problem {
                let r = if a.firmware_capacities {
                    run_with(&mut fw, loaded, &g, seed, &settings)
                } else {
                    run_with(&mut host, loaded, &g, seed, &settings)
                }
                .map_err(|e| err(format!("{name}: {e}")))?;
                acc.add(&r);
                all.add(&r);
                if r.status != Status::Solved {
                    *by_status.entry(r.status.name()).or_default() += 1;
                    failures.push(
                        json!({"problem": name, "seed": seed, "status": r.status.name(),
                        "detail": r.status.to_string(), "iterations": r.stats.iterations}),
                    );
                }
                if let Some(b) = &bar {
                    b.inc(1);
                }
            }
        }
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        all.problems += n;
        fams.push((fam, acc));
        i += n;
    }
    let (nodes, path) = if a.firmware_capacities {
        (FIRMWARE_NODES, FIRMWARE_PATH)
    } else {
        (HOST_NODES, HOST_PATH)
    };
    if json_out {
        let mut v = all.json();
        let mut f = serde_json::Map::new();
        for (name, acc) in &fams {
            f.insert(name.clone(), acc.json());
        }
        v["families"] = Value::Object(f);
        v["failures"] = json!(failures);
        v["failures_by_status"] = json!(by_status);
        v["capacities"] = json!({"tree_nodes": nodes, "path_points": path});
        v["algorithm"] = json!("RrtConnect");
        v["goal"] = json!(match a.goal {
            GoalKind::Q => "goal_q",
            GoalKind::Pose =>
                "every valid IK solution of the goal pose; then their base and shoulder turns",
        });
        v["start"] = json!(match a.start {
            StartKind::Problem => "start_q",
            StartKind::Home => "home",
        });
        print_json(&v);
        return Ok(());
    }
    println!(
        "RRT-Connect, joint space, default settings, {nodes} nodes a tree, {} run(s) a problem, start: {}, goal: {}",
        a.runs_per_problem,
        match a.start {
            StartKind::Problem => "start_q",
            StartKind::Home => "the upright home",
        },
        match a.goal {
            GoalKind::Q => "goal_q",
            GoalKind::Pose =>
                "goal_q and the other valid IK solutions of the grasp pose, then their base and shoulder turns",
        }
    );
    println!(
        "{:<18} {:>8} {:>9} {:>11} {:>11} {:>7} {:>8} {:>8}",
        "family", "solved", "success", "median ms", "p95 ms", "nodes", "len raw", "len"
    );
    let row = |name: &str, acc: &Acc| {
        let s = stats(&acc.time);
        let ms = |k: &str| {
            s.get(k)
                .and_then(Value::as_f64)
                .map_or(f64::NAN, |x| x * 1e3)
        };
        let med = |v: &[f64]| {
            stats(v)
                .get("median")
                .and_then(Value::as_f64)
                .unwrap_or(f64::NAN)
        };
        println!(
            "{:<18} {:>8} {:>8.1}% {:>11.3} {:>11.3} {:>7.0} {:>8.2} {:>8.2}",
            name,
            format!("{}/{}", acc.solved, acc.runs),
            100.0 * acc.solved as f64 / acc.runs.max(1) as f64,
            ms("median"),
            ms("p95"),
            med(&acc.nodes),
            med(&acc.raw),
            med(&acc.short)
        );
    };
    for (name, acc) in &fams {
        row(name, acc);
    }
    row("all", &all);
    for f in &failures {
        println!(
            "unsolved: {} seed {}: {} ({})",
            f["problem"].as_str().unwrap_or("?"),
            f["seed"],
            f["status"].as_str().unwrap_or("?"),
            f["detail"].as_str().unwrap_or("")
        );
    }
    Ok(())
}
