//! `urplan run`: the whole job on a scene. Plan in joint space, time the
//! path into setpoints, stream them with the driver's sender over a real
//! pseudo-terminal to the simulated control box, and watch what the box
//! executes with the independent collision monitor ([`crate::monitor`]).

use clap::Args;
use serde_json::{Value, json};
use std::time::Instant;
use urplan_core::kinematics::Joints;
use urplan_core::plan::Status;
use urplan_core::space::JointSpace;
use urplan_driver::JointSetpoint;
use urplan_driver::msg::urad_to_rad;

use crate::link_cmd::{
    DEFAULT_MAX_LOAD, LineArgs, STANDARD_BAUDS, line_load, setpoint_frame_bytes, stream_over_pty,
};
use crate::monitor;
use crate::output::{CliResult, at, err, num, nums, print_json, text_at};
use crate::plan_cmd::{Planners, Problem, ProblemArgs, SpaceArg, report_json};
use crate::traj_cmd::{self};

/// Arguments of `urplan run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// The problem (planned in joint space: the robot moves its joints).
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
    a.line.validate()?;
    // The robot moves its joints: run plans in joint space whatever the
    // (CLI-hidden) space field of the problem says.
    let problem = Problem::new(&ProblemArgs {
        space: SpaceArg::Joint,
        ..a.problem.clone()
    })?;
    let mut planners = Planners::new();
    let plan = problem.run(a.seed, &mut planners);
    let mut out = serde_json::Map::new();
    out.insert("scene".into(), json!(problem.loaded.name));
    out.insert("seed".into(), json!(a.seed));
    out.insert("plan".into(), Value::Object(report_json(&plan)));
    if plan.outcome.status != Status::Solved {
        let why = problem.why_unsolved(&plan);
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
    let traj =
        traj_cmd::time_path(&path, scene, &settings).map_err(|e| err(format!("run: {e}")))?;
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
    let bytes = setpoint_frame_bytes(&motion);
    let baud = a.line.baud_for(&motion);
    let load = line_load(bytes, a.line.rate, baud);
    out.insert("line_load".into(), json!((load * 1000.0).round() / 1000.0));
    if load > 1.0 {
        let fits = STANDARD_BAUDS
            .into_iter()
            .find(|&b| line_load(bytes, a.line.rate, b) <= DEFAULT_MAX_LOAD)
            .map_or(String::new(), |b| {
                format!("; {b} baud carries it with margin (the default)")
            });
        let why = format!(
            "--baud {baud} is too slow for {} Hz: the setpoint stream ({bytes:.1} bytes a frame, upper bound) needs {:.0} % of the line{fits}",
            a.line.rate,
            100.0 * load
        );
        out.insert("outcome".into(), json!(format!("not streamed: {why}")));
        *report = Some(out);
        return Err(err(format!("run: {why}")));
    }
    let setup = a.line.setup(a.seed, problem.loaded.start_q, baud);
    let (link, executed) =
        stream_over_pty(&motion, &setup).map_err(|e| err(format!("run: link: {e}")))?;

    // Independent monitor: every executed configuration and chord, certified
    // against the scene, and compared with the plan (crate::monitor).
    let sent: Vec<Joints> = motion.iter().map(|m| m.q).collect();
    let executed_q: Vec<[i32; 6]> = executed.iter().map(|e| e.setpoint.q).collect();
    let mon = monitor::check(&JointSpace::new(scene), &sent, &executed_q);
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
            "bytes_per_setpoint": (link.bytes_per_setpoint * 1000.0).round() / 1000.0,
            "baud": baud,
            "executed_duration_s": (link.executed_s * 1e6).round() / 1e6,
            "holds": link.holds,
            "sim_s": link.sim_s,
            "wall_s": link.wall_s,
        }),
    );
    out.insert(
        "monitor".into(),
        json!({
            "min_clearance_m": num(mon.min_clearance),
            "unsafe_steps": mon.unsafe_steps,
            "chord_floor_m": num(mon.floor),
            "deviating_setpoints": mon.deviating,
            "final_q": final_q.map(|q| nums(&q)),
        }),
    );
    let safe = mon.safe();
    let late = if link.holds > 0 {
        format!(
            "; late: the box held {} control periods mid-motion ({:.3} s executed for a {:.3} s trajectory)",
            link.holds,
            link.executed_s,
            traj.duration()
        )
    } else {
        String::new()
    };
    let outcome = match (completed, safe) {
        (true, true) => {
            format!("completed: goal reached, every executed step collision-free{late}")
        }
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
    let get = |path: &[&str]| text_at(out, path);
    println!(
        "urplan run: scene {}, seed {}",
        get(&["scene"]),
        get(&["seed"])
    );
    let f = |path: &[&str], digits: usize| -> String {
        at(out, path)
            .and_then(Value::as_f64)
            .map_or("-".into(), |x| format!("{x:.digits$}"))
    };
    println!(
        "plan        {} in {} iterations, {:.3} ms; path {} rad over {} waypoints",
        get(&["plan", "status"]),
        get(&["plan", "iterations"]),
        out.get("plan")
            .and_then(|p| p.get("planning_time_s"))
            .and_then(Value::as_f64)
            .unwrap_or(0.0)
            * 1e3,
        f(&["plan", "path_length"], 4),
        out.get("plan")
            .and_then(|p| p.get("path"))
            .and_then(Value::as_array)
            .map_or(0, Vec::len),
    );
    if out.contains_key("trajectory") {
        println!(
            "trajectory  {} s blended ({} s stop-and-go), {} setpoints at {} Hz",
            f(&["trajectory", "duration_s"], 3),
            f(&["trajectory", "duration_stop_and_go_s"], 3),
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
            "execution   {} s from the first executed setpoint to the last, {} holds (control periods held mid-motion), line load {} %",
            f(&["link", "executed_duration_s"], 3),
            get(&["link", "holds"]),
            out.get("line_load")
                .and_then(Value::as_f64)
                .map_or("-".into(), |l| format!("{:.1}", 100.0 * l)),
        );
        println!(
            "monitor     min clearance {} m over the executed motion, {} unsafe steps, {} deviating setpoints",
            f(&["monitor", "min_clearance_m"], 6),
            get(&["monitor", "unsafe_steps"]),
            get(&["monitor", "deviating_setpoints"])
        );
    }
    println!("outcome     {}", get(&["outcome"]));
}
