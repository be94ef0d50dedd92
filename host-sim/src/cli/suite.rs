//! `urplan suite generate` and `urplan bench suite`: the suite's files, and
//! the planner on them per family ([`crate::suite`]).

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use serde::Serialize;

use super::args::{GoalArg, ProblemArgs};
use super::output::{CliError, CliResult, err, print_json, progress_bar};
use crate::problem::{GoalSetReport, HOST_NODES, HOST_PATH, SceneGoal, Waypoints, algorithm_name};
use crate::suite::bench::{
    FIRMWARE_NODES, FIRMWARE_PATH, Problems, SuitePlanners, SuiteSettings, SuiteStart, Tally,
    TallyReport, load, problem, run,
};
use crate::suite::write_suite;

/// Arguments of `urplan suite generate`.
#[derive(Args, Debug)]
pub struct GenerateArgs {
    /// Directory to write `FAMILY/FAMILY_NNN.json` into (created).
    #[arg(long)]
    pub out: PathBuf,
    /// Problems per family.
    #[arg(long, default_value_t = 100)]
    pub per_family: usize,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// `urplan suite ...`.
#[derive(clap::Subcommand, Debug)]
pub enum SuiteCommand {
    /// Write the suite's problem files.
    Generate(GenerateArgs),
}

/// Arguments of `urplan suite`.
#[derive(Args, Debug)]
pub struct SuiteArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: SuiteCommand,
}

/// Runs `urplan suite`.
pub fn suite(a: SuiteArgs) -> Result<(), CliError> {
    match a.command {
        SuiteCommand::Generate(g) => {
            let n = write_suite(&g.out, g.per_family, g.seed)?;
            println!("wrote {n} problems to {}", g.out.display());
            Ok(())
        }
    }
}

/// Where a suite run starts, on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StartArg {
    /// The UR3's upright home [0, -π/2, 0, -π/2, 0, 0], MotionBenchMaker's start.
    Home,
    /// The problem's `start_q`, another member's grasp configuration (the hard variant).
    Member,
}

/// Arguments of `urplan bench suite` (with `bench`'s problem options:
/// `--goal q|pose` (default pose), `--goal-turns`, `--step`, `--max-iterations`, ...).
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
    /// The start: `home`, the upright home, or `member`, the problem's
    /// `start_q` (another member's grasp configuration).
    #[arg(long, value_enum, default_value = "home")]
    pub start: StartArg,
    /// Plan with the firmware's capacities (1024 nodes a tree, 64 waypoints)
    /// instead of the host's (4096, 128).
    #[arg(long)]
    pub firmware_capacities: bool,
    /// With --json: every run's goal set and path too (`paths`), to compare
    /// with `urplan plan` on the same problem.
    #[arg(long)]
    pub paths: bool,
}

impl SuiteBenchArgs {
    /// The suite's settings, with `problem`'s planner options.
    pub fn settings(&self, problem: &ProblemArgs) -> SuiteSettings {
        SuiteSettings {
            plan: problem.settings(),
            goal: match problem.goal {
                Some(GoalArg::Q) => SceneGoal::Joints,
                Some(GoalArg::Pose) | None => SceneGoal::Pose,
            },
            start: match self.start {
                StartArg::Home => SuiteStart::Home,
                StartArg::Member => SuiteStart::Member,
            },
            runs_per_problem: self.runs_per_problem,
            firmware_capacities: self.firmware_capacities,
        }
    }

    /// Which problems.
    pub fn problems(&self) -> Problems {
        match &self.dir {
            Some(d) => Problems::Dir(d.clone()),
            None => Problems::Generated {
                family: self.family.clone(),
                per_family: self.per_family,
            },
        }
    }
}

/// One unsolved run.
#[derive(Serialize)]
struct SuiteFailure {
    problem: String,
    seed: u64,
    status: &'static str,
    detail: String,
    iterations: u32,
}

/// One run's goal set and path (`--paths`).
#[derive(Serialize)]
struct SuiteRun {
    problem: String,
    seed: u64,
    status: &'static str,
    iterations: u32,
    goal_set: GoalSetReport,
    path: Waypoints,
}

/// Tree and path capacities.
#[derive(Serialize)]
struct Capacities {
    tree_nodes: usize,
    path_points: usize,
}

/// `urplan bench suite --json`.
#[derive(Serialize)]
struct SuiteReport {
    #[serde(flatten)]
    all: TallyReport,
    families: BTreeMap<String, TallyReport>,
    failures: Vec<SuiteFailure>,
    failures_by_status: BTreeMap<&'static str, usize>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    paths: Vec<SuiteRun>,
    capacities: Capacities,
    algorithm: &'static str,
    goal: &'static str,
    goal_turns: &'static str,
    start: &'static str,
}

/// Runs `urplan bench suite` with `bench`'s problem options `p`.
pub fn bench_suite(a: &SuiteBenchArgs, p: &ProblemArgs, json_out: bool) -> CliResult {
    if !(1..=1000).contains(&a.runs_per_problem) {
        return Err(err(format!(
            "--runs-per-problem: {} is outside 1..=1000",
            a.runs_per_problem
        )));
    }
    let settings = a.settings(p);
    let problems = load(&a.problems())?;
    let mut planners = SuitePlanners::default();
    let mut all = Tally::default();
    let mut fams: Vec<(String, Tally)> = Vec::new();
    let mut failures: Vec<SuiteFailure> = Vec::new();
    let mut by_status: BTreeMap<&'static str, usize> = BTreeMap::new();
    let mut runs: Vec<SuiteRun> = Vec::new();
    let mut i = 0;
    while i < problems.len() {
        let fam = problems[i].family.clone();
        let n = problems[i..].iter().take_while(|p| p.family == fam).count();
        let bar = progress_bar(
            n as u64 * a.runs_per_problem,
            &format!("runs of {fam}"),
            json_out,
        );
        let mut tally = Tally::new(n);
        for sp in &problems[i..i + n] {
            let pr =
                problem(&sp.loaded, &settings).map_err(|e| err(format!("{}: {e}", sp.name)))?;
            for seed in 0..a.runs_per_problem {
                let r = run(&pr, seed, &settings, &mut planners);
                tally.add(&r);
                all.add(&r);
                if let Some(e) = &r.error {
                    let status = r.outcome.status.name();
                    *by_status.entry(status).or_default() += 1;
                    failures.push(SuiteFailure {
                        problem: sp.name.clone(),
                        seed,
                        status,
                        detail: e.to_string(),
                        iterations: r.outcome.stats.iterations,
                    });
                }
                if a.paths && json_out {
                    runs.push(SuiteRun {
                        problem: sp.name.clone(),
                        seed,
                        status: r.outcome.status.name(),
                        iterations: r.outcome.stats.iterations,
                        goal_set: r.goal_set.clone(),
                        path: r.path.clone(),
                    });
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
        fams.push((fam, tally));
        i += n;
    }
    let (nodes, path) = if a.firmware_capacities {
        (FIRMWARE_NODES, FIRMWARE_PATH)
    } else {
        (HOST_NODES, HOST_PATH)
    };
    let goal = match settings.goal {
        SceneGoal::Joints => "goal_q",
        _ => "goal_q, then every other valid IK solution of the goal pose",
    };
    let turns = settings.plan.goal_turns.name();
    if json_out {
        print_json(&SuiteReport {
            all: all.report(),
            families: fams.iter().map(|(f, t)| (f.clone(), t.report())).collect(),
            failures,
            failures_by_status: by_status,
            paths: runs,
            capacities: Capacities {
                tree_nodes: nodes,
                path_points: path,
            },
            algorithm: algorithm_name(settings.plan.algorithm),
            goal,
            goal_turns: turns,
            start: settings.start.name(),
        });
        return Ok(());
    }
    println!(
        "{}, joint space, {nodes} nodes a tree, {} run(s) a problem, start: {}, goal: {goal}, turns: {turns}",
        algorithm_name(settings.plan.algorithm),
        a.runs_per_problem,
        match settings.start {
            SuiteStart::Home => "the upright home",
            SuiteStart::Member => "the problem's start_q (another member's grasp)",
        },
    );
    println!(
        "{:<18} {:>8} {:>9} {:>11} {:>11} {:>7} {:>8} {:>8}",
        "family", "solved", "success", "median ms", "p95 ms", "nodes", "len raw", "len"
    );
    let row = |name: &str, t: &Tally| {
        let r = t.report();
        let ms = |s: Option<f64>| s.map_or(f64::NAN, |x| x * 1e3);
        let or_nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
        println!(
            "{:<18} {:>8} {:>8.1}% {:>11.3} {:>11.3} {:>7.0} {:>8.2} {:>8.2}",
            name,
            format!("{}/{}", r.solved, r.runs),
            100.0 * r.success_rate,
            ms(r.time_s.map(|s| s.median)),
            ms(r.time_s.map(|s| s.p95)),
            or_nan(r.tree_nodes_median),
            or_nan(r.path_length_raw_median),
            or_nan(r.path_length_median)
        );
    };
    for (name, t) in &fams {
        row(name, t);
    }
    row("all", &all);
    for f in &failures {
        println!(
            "unsolved: {} seed {}: {} ({})",
            f.problem, f.seed, f.status, f.detail
        );
    }
    Ok(())
}
