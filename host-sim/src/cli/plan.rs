//! `urplan plan`: one planning run on a scene, in joint space or in the
//! thesis's point spaces.

use clap::Args;
use serde::Serialize;

use super::args::{ProblemArgs, SpaceChoice, TrajArgs};
use super::output::{CliResult, err, print_json};
use crate::problem::{PlanReport, Planners, Problem, SpaceKind, algorithm_name};
use crate::trajectory::{TrajReport, report};
use urplan_core::space::JointSpace;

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

/// `urplan plan --json`: the plan's report, and the trajectory's beside it.
#[derive(Serialize)]
struct PlanOutput<'a> {
    #[serde(flatten)]
    plan: &'a PlanReport,
    #[serde(flatten)]
    trajectory: Option<&'a TrajReport>,
}

/// Runs `urplan plan`.
pub fn plan(mut a: PlanArgs) -> CliResult {
    a.problem.space = a.space.space;
    if a.traj.trajectory && a.problem.space.kind() != SpaceKind::Joint {
        return Err(err("--trajectory needs --space joint"));
    }
    let problem = a.problem.problem()?;
    let mut planners = Planners::new();
    let r = problem.plan(a.seed, &mut planners);
    let mut traj_error = None;
    let mut traj = None;
    if a.traj.trajectory
        && let Ok(path) = r.joint_path()
    {
        let space = JointSpace::new(&problem.loaded.scene);
        match report(path, &space, &a.traj.settings(), a.traj.csv.as_deref()) {
            Ok(t) => traj = Some(t),
            Err(e) => traj_error = Some(e),
        }
    }
    if a.json {
        print_json(&PlanOutput {
            plan: &r,
            trajectory: traj.as_ref(),
        });
    } else {
        print_table(&problem, &r, traj.as_ref());
    }
    if let Some(e) = traj_error {
        return Err(e.into());
    }
    match r.failure() {
        Some(f) => Err(err(f.to_string())),
        None => Ok(()),
    }
}

fn print_table(problem: &Problem, r: &PlanReport, traj: Option<&TrajReport>) {
    let s = &r.outcome.stats;
    let unit = if problem.settings.space == SpaceKind::Joint {
        "rad"
    } else {
        "m"
    };
    println!(
        "scene {}  algo {}  space {}",
        problem.loaded.name,
        algorithm_name(problem.settings.algorithm),
        problem.settings.space.name()
    );
    println!("status            {}", r.outcome.status.name());
    println!("iterations        {}", s.iterations);
    println!("nodes             {} + {}", s.nodes[0], s.nodes[1]);
    println!("state checks      {}", s.state_checks);
    println!("clearance evals   {}", s.clearance_evals);
    println!(
        "goal set          {} goals, {} in the first stage",
        r.goal_set.goals.len(),
        r.goal_set.first_stage
    );
    println!("planning time     {:.3} ms", r.planning_time_s * 1e3);
    println!("planner memory    {} bytes", r.planner_bytes);
    println!(
        "path length       {:.4} {unit} (raw {:.4} {unit}, {} -> {} waypoints)",
        s.path_length,
        s.path_length_raw,
        r.path_raw.len(),
        r.path.len()
    );
    for (i, q) in r.path.rows().iter().enumerate() {
        let cells: Vec<String> = q.iter().map(|x| format!("{x:>9.4}")).collect();
        println!("  {i:>3} {}", cells.join(" "));
    }
    if let Some(t) = traj {
        println!(
            "trajectory        {} setpoints at {} Hz, speed {}",
            t.setpoints, t.rate_hz, t.speed
        );
        println!(
            "duration          {:.3} s blended, {:.3} s stop-and-go",
            t.duration_s, t.duration_stop_and_go_s
        );
        println!(
            "corners           {} blended, {} stops, {} shrinks",
            t.blends, t.stops, t.blend_shrinks
        );
        println!(
            "ratio to limits   velocity {:.4}, acceleration {:.4} (f32 rounding alone: {:.1e})",
            t.max_velocity_ratio, t.max_acceleration_ratio, t.acceleration_ratio_rounding_floor
        );
        println!(
            "jerk              max {:.1} rad/s^3 (limit {}, window {:.4} s)",
            t.max_jerk_rad_s3, t.jerk_limit_rad_s3, t.jerk_window_s
        );
        println!(
            "time              build {:.3} ms, whole stream {:.3} ms",
            t.trajectory_build_ms, t.stream_generation_ms
        );
        if let Some(csv) = &t.csv {
            println!("csv               {csv}");
        }
    }
    if let Some(e) = &r.error {
        println!("error             {e}");
    }
}
