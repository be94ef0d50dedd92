//! `urplan run`: the whole job on a scene. Plan in joint space, time the
//! path into setpoints, stream them with the driver's sender over a real
//! pseudo-terminal to the simulated control box, and watch what the box
//! executes with an independent collision monitor.

use clap::Args;
use serde_json::{Value, json};
use std::time::Instant;
use urplan_core::kinematics::{Joints, UR3};
use urplan_core::plan::Status;
use urplan_core::space::{Counters, JointSpace, Space};
use urplan_core::traj::Trajectory;
use urplan_driver::JointSetpoint;
use urplan_driver::msg::urad_to_rad;

use crate::link_cmd::{LineArgs, stream_over_pty};
use crate::output::{CliResult, err, num, nums, print_json};
use crate::plan_cmd::{Planners, Problem, ProblemArgs, SpaceArg, report_json};
use crate::traj_cmd::{self, TRAJ_CAPACITY};

/// Arguments of `urplan run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// The problem (joint space only).
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Random seed of the planner (Xoshiro256++).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Fraction of the joint speed limits to use, 0 < S ≤ 1.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f32,
    /// The line to the control box.
    #[command(flatten)]
    pub line: LineArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Pictures of the executed motion (`--plot DIR`, `--view`).
    #[command(flatten)]
    pub plot: crate::plot::PlotHook,
}

/// What the independent monitor saw of the executed motion.
struct Monitor {
    /// Smallest clearance (minus margin) over every executed setpoint, metres.
    min_clearance: f32,
    /// Executed steps (consecutive setpoints) that the certified check rejects.
    unsafe_steps: usize,
    /// Executed setpoints that differ from the trajectory's by more than the µrad quantisation.
    deviating: usize,
}

/// Runs `urplan run`: prints the report, fails unless the motion completed safely.
pub fn run(a: RunArgs) -> CliResult {
    let (out, result) = execute(&a);
    if let Some(out) = out {
        emit(&a, &out);
    }
    result
}

/// The whole job without printing: the report (when planning got that far)
/// and whether the motion completed safely.
pub fn execute(a: &RunArgs) -> (Option<serde_json::Map<String, Value>>, CliResult) {
    let mut report = None;
    let result = execute_into(a, &mut report);
    (report, result)
}

fn execute_into(a: &RunArgs, report: &mut Option<serde_json::Map<String, Value>>) -> CliResult {
    if a.problem.space != SpaceArg::Joint {
        return Err(err(
            "run: --space must be joint (the robot moves its joints)",
        ));
    }
    a.line.validate()?;
    let problem = Problem::new(&a.problem)?;
    let mut planners = Planners::new();
    let plan = problem.run(a.seed, &mut planners);
    let mut out = serde_json::Map::new();
    out.insert("scene".into(), json!(problem.loaded.name));
    out.insert("seed".into(), json!(a.seed));
    out.insert("plan".into(), Value::Object(report_json(&plan)));
    if plan.outcome.status != Status::Solved {
        let why = plan
            .goal_error
            .clone()
            .or(plan.start_error.clone())
            .unwrap_or_else(|| plan.outcome.status.name().into());
        out.insert("outcome".into(), json!(format!("not planned: {why}")));
        *report = Some(out);
        return Err(err(format!("run: planning failed: {why}")));
    }
    let path: Vec<Joints> = plan
        .path
        .iter()
        .map(|q| [q[0], q[1], q[2], q[3], q[4], q[5]])
        .collect();

    // Time parameterisation.
    let traj_args = traj_cmd::TrajArgs {
        trajectory: true,
        rate: u32::from(a.line.rate),
        speed: a.speed,
        ..traj_cmd::TrajArgs::default()
    };
    let settings = traj_cmd::settings(&traj_args)?;
    let scene = &problem.loaded.scene;
    let t0 = Instant::now();
    let traj = Trajectory::<TRAJ_CAPACITY>::new(&path, &UR3.limits, &settings, scene)
        .map_err(|e| err(format!("run: trajectory: {e}")))?;
    let setpoints: Vec<_> = traj.setpoints().collect();
    let traj_s = t0.elapsed().as_secs_f64();
    out.insert(
        "trajectory".into(),
        json!({
            "duration_s": num(traj.duration()),
            "duration_stop_and_go_s": num(traj.stop_and_go_duration()),
            "setpoints": setpoints.len(),
            "rate_hz": a.line.rate,
            "generation_time_s": traj_s,
        }),
    );

    // Stream to the simulated control box over a real pty.
    let period_us = 1_000_000 / u32::from(a.line.rate);
    let motion: Vec<JointSetpoint> = setpoints
        .iter()
        .map(|s| JointSetpoint {
            q: s.q,
            duration_us: period_us,
        })
        .collect();
    let setup = a.line.setup(a.seed, problem.loaded.start_q);
    let (link, executed) =
        stream_over_pty(&motion, &setup).map_err(|e| err(format!("run: link: {e}")))?;

    // Independent monitor: every executed configuration and every executed
    // step, certified against the scene, and compared with the plan.
    let space = JointSpace::new(scene);
    let mut mon = Monitor {
        min_clearance: f32::INFINITY,
        unsafe_steps: 0,
        deviating: 0,
    };
    let mut counters = Counters::default();
    let mut prev: Option<(Joints, f32)> = None;
    for (k, e) in executed.iter().enumerate() {
        let q: Joints = core::array::from_fn(|j| urad_to_rad(e.setpoint.q[j]));
        let c = space.clearance(&q);
        mon.min_clearance = mon.min_clearance.min(c);
        if let Some((p, cp)) = prev
            && !space.motion_valid(&p, cp, &q, c, &mut counters)
            && p != q
        {
            mon.unsafe_steps += 1;
        }
        prev = Some((q, c));
        if motion
            .get(k)
            .is_none_or(|m| m.q.iter().zip(&q).any(|(x, y)| (x - y).abs() > 1e-6))
        {
            mon.deviating += 1;
        }
    }
    let completed = link.outcome == "completed" && executed.len() == motion.len();
    let final_q: Option<Joints> = executed
        .last()
        .map(|e| core::array::from_fn(|j| urad_to_rad(e.setpoint.q[j])));
    out.insert(
        "link".into(),
        json!({
            "outcome": link.outcome,
            "sent": link.sent,
            "accepted": link.accepted,
            "executed": link.executed,
            "rejected_crc": link.rejected_crc,
            "rejected_other": link.rejected_other,
            "duplicates": link.duplicates,
            "gaps": link.gaps,
            "out_of_order_executed": link.out_of_order_executed,
            "mismatched": link.mismatched,
            "bytes_per_setpoint": link.bytes_per_setpoint,
            "baud": a.line.baud,
            "sim_s": link.sim_s,
            "wall_s": link.wall_s,
        }),
    );
    out.insert(
        "monitor".into(),
        json!({
            "min_clearance_m": num(mon.min_clearance),
            "unsafe_steps": mon.unsafe_steps,
            "deviating_setpoints": mon.deviating,
            "final_q": final_q.map(|q| nums(&q)),
        }),
    );
    let safe = mon.unsafe_steps == 0 && mon.min_clearance >= 0.0 && mon.deviating == 0;
    let outcome = match (completed, safe) {
        (true, true) => "completed: goal reached, every executed step collision-free".to_string(),
        (false, true) => format!("stopped safely: {}", link.outcome),
        (_, false) => "UNSAFE: the executed motion left the certified path".to_string(),
    };
    out.insert("outcome".into(), json!(outcome));
    *report = Some(out);
    let executed_q: Vec<Joints> = executed
        .iter()
        .map(|e| core::array::from_fn(|j| urad_to_rad(e.setpoint.q[j])))
        .collect();
    let (pl, ex) = (&planners, &executed_q);
    crate::plot::write_run(&a.plot, &problem, &plan, pl, a.seed, ex, traj.period())?;
    if !safe {
        return Err(err(
            "run: the monitor saw an unsafe or deviating executed motion",
        ));
    }
    if !completed {
        return Err(err(format!(
            "run: the stream did not complete: {}",
            link.outcome
        )));
    }
    Ok(())
}

fn emit(a: &RunArgs, out: &serde_json::Map<String, Value>) {
    if a.json {
        print_json(&Value::Object(out.clone()));
        return;
    }
    let get = |path: &[&str]| -> String {
        let mut v = out.get(path[0]);
        for p in &path[1..] {
            v = v.and_then(|x| x.get(*p));
        }
        match v {
            Some(Value::String(s)) => s.clone(),
            Some(other) => other.to_string(),
            None => "-".into(),
        }
    };
    println!(
        "urplan run: scene {}, seed {}",
        get(&["scene"]),
        get(&["seed"])
    );
    println!(
        "plan        {} in {} iterations, {:.3} ms; path {} rad over {} waypoints",
        get(&["plan", "status"]),
        get(&["plan", "iterations"]),
        out.get("plan")
            .and_then(|p| p.get("planning_time_s"))
            .and_then(Value::as_f64)
            .unwrap_or(0.0)
            * 1e3,
        get(&["plan", "path_length"]),
        out.get("plan")
            .and_then(|p| p.get("path"))
            .and_then(Value::as_array)
            .map_or(0, Vec::len),
    );
    if out.contains_key("trajectory") {
        println!(
            "trajectory  {} s blended ({} s stop-and-go), {} setpoints at {} Hz",
            get(&["trajectory", "duration_s"]),
            get(&["trajectory", "duration_stop_and_go_s"]),
            get(&["trajectory", "setpoints"]),
            get(&["trajectory", "rate_hz"])
        );
    }
    if out.contains_key("link") {
        println!(
            "link        {}: {} sent, {} executed, {} CRC rejects, {} other rejects, {:.1} bytes a setpoint at {} baud",
            get(&["link", "outcome"]),
            get(&["link", "sent"]),
            get(&["link", "executed"]),
            get(&["link", "rejected_crc"]),
            get(&["link", "rejected_other"]),
            out.get("link")
                .and_then(|l| l.get("bytes_per_setpoint"))
                .and_then(Value::as_f64)
                .unwrap_or(0.0),
            get(&["link", "baud"])
        );
        println!(
            "monitor     min clearance {} m over the executed motion, {} unsafe steps, {} deviating setpoints",
            get(&["monitor", "min_clearance_m"]),
            get(&["monitor", "unsafe_steps"]),
            get(&["monitor", "deviating_setpoints"])
        );
    }
    println!("outcome     {}", get(&["outcome"]));
}
