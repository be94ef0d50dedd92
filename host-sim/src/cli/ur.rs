//! `urplan ur`: a real UR control box over Ethernet ([`crate::ur`]): the
//! program, exports, RTDE state, the whole job, and the simulated UR.

use std::net::IpAddr;
use std::path::PathBuf;
use std::time::Duration;

use clap::{Args, Subcommand, ValueEnum};
use serde::Serialize;
use urplan_core::kinematics::Joints;

use super::args::{ProblemArgs, SpaceArg, check_speed};
use super::output::{CliError, CliResult, err, fixed, opt, print_json};
use crate::pipeline::plan_and_time;
use crate::problem::{PlanReport, Planners};
use crate::trajectory::{Rate, TimedReport, TrajSettings};
use crate::ur::export::{joint_trajectory_yaml, movej_program, servoj_program};
use crate::ur::rtde_client::{RtdeClient, resolve, state_json};
use crate::ur::run::{ServoSettings, UrRunReport, UrRunSettings, run as run_job, streamed_targets};
use crate::ur::script::{self, ScriptParams};

/// Arguments of `urplan ur`.
#[derive(Args, Debug)]
pub struct UrArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: UrCommand,
}

/// The `urplan ur` subcommands.
#[derive(Subcommand, Debug)]
pub enum UrCommand {
    /// Print urplan's URScript program (connects back, streams servoj, stops on a timeout).
    Script(ScriptArgs),
    /// Write the planned motion as a standalone URScript program or a ROS 2 JointTrajectory YAML.
    Export(ExportArgs),
    /// Read the robot's state over RTDE (one sample, or a stream).
    State(StateArgs),
    /// Plan from the robot's actual joints, send the program, stream the motion, watch it.
    Run(UrRunArgs),
    /// A simulated UR robot over real TCP: RTDE, the secondary interface, servoj execution.
    Sim(super::ur_sim::SimArgs),
}

/// Runs `urplan ur ...`.
pub fn ur(a: UrArgs) -> CliResult {
    match a.command {
        UrCommand::Script(a) => script_cmd(a),
        UrCommand::Export(a) => export(a),
        UrCommand::State(a) => state(a),
        UrCommand::Run(a) => run(a),
        UrCommand::Sim(a) => super::ur_sim::sim(a),
    }
}

/// The controller rate and the `servoj` parameters, as `ur script`,
/// `ur export` and `ur run` take them.
#[derive(Args, Debug, Clone, Copy)]
pub struct ServoArgs {
    /// Controller rate, Hz: 125 (CB3) or 500 (e-Series).
    #[arg(long, default_value = "125")]
    pub rate: Rate,
    /// servoj lookahead_time, seconds, in [0.03, 0.2].
    #[arg(long, default_value_t = 0.03)]
    pub lookahead: f64,
    /// servoj gain, in [100, 2000].
    #[arg(long, default_value_t = 2000.0)]
    pub gain: f64,
}

impl ServoArgs {
    /// The library's settings.
    pub fn settings(&self) -> ServoSettings {
        ServoSettings {
            rate: self.rate,
            lookahead: self.lookahead,
            gain: self.gain,
        }
    }
}

/// Arguments of `urplan ur script`.
#[derive(Args, Debug, Clone)]
pub struct ScriptArgs {
    /// The PC's address as the robot reaches it.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// The reverse-interface port the PC listens on.
    #[arg(long, default_value_t = urplan_driver::ur::REVERSE_PORT)]
    pub port: u16,
    /// The controller rate and servoj's parameters.
    #[command(flatten)]
    pub servo: ServoArgs,
}

/// Runs `urplan ur script`: prints the program.
fn script_cmd(a: ScriptArgs) -> CliResult {
    let p: ScriptParams = a.servo.settings().script(&a.host, a.port)?;
    print!("{}", script::program(&p)?);
    Ok(())
}

/// Arguments of `urplan ur state`.
#[derive(Args, Debug, Clone)]
pub struct StateArgs {
    /// The robot's address.
    #[arg(long)]
    pub robot: String,
    /// The robot's RTDE port.
    #[arg(long, default_value_t = urplan_driver::ur::RTDE_PORT)]
    pub rtde_port: u16,
    /// Sample rate asked for, Hz: 125 (CB3) or 500 (e-Series).
    #[arg(long, default_value = "125")]
    pub rate: Rate,
    /// Print every sample until the connection ends.
    #[arg(long)]
    pub follow: bool,
    /// Print JSON (one object a line).
    #[arg(long)]
    pub json: bool,
}

/// Runs `urplan ur state`.
fn state(a: StateArgs) -> CliResult {
    let addr = resolve(&a.robot, a.rtde_port)?;
    let mut c = RtdeClient::connect(addr, f64::from(a.rate.hz()), Duration::from_secs(2))?;
    loop {
        let s = c.next_state()?;
        if a.json {
            print_json(&state_json(&s));
        } else {
            println!(
                "t {:.3} s  actual_q {} rad  robot_mode {}  safety_mode {}  runtime_state {}",
                s.timestamp,
                fixed(&s.actual_q, 6),
                s.robot_mode,
                s.safety_mode,
                s.runtime_state
            );
        }
        for m in c.messages.drain(..) {
            eprintln!("robot: {m}");
        }
        if !a.follow {
            return Ok(());
        }
    }
}

/// How the exported program moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ExportMode {
    /// One `servoj` per control period: exactly the streamed setpoints.
    Servoj,
    /// `movej` through the waypoints, blended within the blend tolerance.
    Movej,
}

/// Arguments of `urplan ur export`.
#[derive(Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct ExportArgs {
    /// The problem (from the scene's start).
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Random seed of the planner (Xoshiro256++).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Fraction of the joint speed limits to use, 0 < S ≤ 1.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f32,
    /// The controller rate and servoj's parameters.
    #[command(flatten)]
    pub servo: ServoArgs,
    /// Write a standalone URScript program here.
    #[arg(long, value_name = "FILE")]
    pub urscript: Option<PathBuf>,
    /// How the program moves.
    #[arg(long, value_enum, default_value = "servoj")]
    pub mode: ExportMode,
    /// Write a ROS 2 trajectory_msgs/JointTrajectory YAML here.
    #[arg(long, value_name = "FILE.yaml")]
    pub joint_trajectory: Option<PathBuf>,
    /// Print a JSON summary.
    #[arg(long)]
    pub json: bool,
}

/// `urplan ur export --json`.
#[derive(Serialize)]
struct ExportReport {
    scene: String,
    seed: u64,
    start_q: Joints,
    plan: PlanReport,
    #[serde(skip_serializing_if = "Option::is_none")]
    trajectory: Option<TimedReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    urscript: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    urscript_lines: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    joint_trajectory: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    points: Option<usize>,
}

fn write(path: &std::path::Path, text: &str) -> Result<(), CliError> {
    std::fs::write(path, text).map_err(|e| err(format!("{}: {e}", path.display())))
}

/// Runs `urplan ur export`.
fn export(a: ExportArgs) -> CliResult {
    if a.urscript.is_none() && a.joint_trajectory.is_none() {
        return Err(err(
            "ur export: give --urscript FILE and/or --joint-trajectory FILE.yaml",
        ));
    }
    check_speed(a.speed)?;
    let servo = a.servo.settings();
    servo.script("localhost", 1)?;
    let mut args = a.problem.clone();
    args.space = SpaceArg::Joint;
    let problem = args.problem()?;
    let traj = TrajSettings {
        rate: servo.rate,
        speed: a.speed,
        ..TrajSettings::default()
    };
    let (plan, timed) = plan_and_time(&problem, a.seed, &mut Planners::new(), &traj);
    let timed = timed?;
    let mut out = ExportReport {
        scene: problem.loaded.name.clone(),
        seed: a.seed,
        start_q: problem.start,
        trajectory: Some(timed.report()),
        urscript: None,
        urscript_lines: None,
        joint_trajectory: None,
        points: None,
        plan,
    };
    if let Some(path) = &a.urscript {
        let text = match a.mode {
            ExportMode::Servoj => {
                let targets = streamed_targets(servo.rate, 100, &timed.setpoints)?;
                servoj_program(
                    &targets,
                    servo.rate.hz(),
                    servo.lookahead,
                    servo.gain,
                    &problem.start,
                )
            }
            ExportMode::Movej => {
                let path = out.plan.joint_path()?;
                movej_program(path, traj.blend_tolerance, a.speed)
            }
        };
        write(path, &text)?;
        out.urscript = Some(path.display().to_string());
        out.urscript_lines = Some(text.lines().count());
    }
    if let Some(path) = &a.joint_trajectory {
        let text = joint_trajectory_yaml(&timed.setpoints, f64::from(servo.rate.period()));
        write(path, &text)?;
        out.joint_trajectory = Some(path.display().to_string());
        out.points = Some(timed.setpoints.len());
    }
    if a.json {
        print_json(&out);
    } else {
        println!("scene        {}", out.scene);
        println!("seed         {}", out.seed);
        println!("start_q      {} rad", fixed(&out.start_q, 4));
        if let Some(t) = &out.trajectory {
            println!(
                "trajectory   {:.3} s, {} setpoints at {} Hz",
                t.duration_s, t.setpoints, t.rate_hz
            );
        }
        if let (Some(f), Some(n)) = (&out.urscript, out.urscript_lines) {
            println!("urscript     {f} ({n} lines)");
        }
        if let (Some(f), Some(n)) = (&out.joint_trajectory, out.points) {
            println!("trajectory   {f} ({n} points)");
        }
    }
    Ok(())
}

/// Arguments of `urplan ur run`.
#[derive(Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct UrRunArgs {
    /// The robot's address.
    #[arg(long)]
    pub robot: String,
    /// The problem (the start is the robot's actual joints).
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Random seed of the planner (Xoshiro256++).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Fraction of the joint speed limits to use, 0 < S ≤ 1.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f32,
    /// The controller rate and servoj's parameters.
    #[command(flatten)]
    pub servo: ServoArgs,
    /// Port the PC serves the reverse interface on (0: any free port).
    #[arg(long, default_value_t = urplan_driver::ur::REVERSE_PORT)]
    pub reverse_port: u16,
    /// The robot's secondary-interface port.
    #[arg(long, default_value_t = urplan_driver::ur::SECONDARY_PORT)]
    pub secondary_port: u16,
    /// The robot's RTDE port.
    #[arg(long, default_value_t = urplan_driver::ur::RTDE_PORT)]
    pub rtde_port: u16,
    /// The PC's address as the robot reaches it (default: this end of the RTDE connection).
    #[arg(long)]
    pub local_host: Option<IpAddr>,
    /// The robot's read timeout for each next message, ms, in [period, 200].
    #[arg(long, default_value_t = 100)]
    pub timeout_ms: i32,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

impl UrRunArgs {
    /// The library's settings.
    pub fn settings(&self) -> UrRunSettings {
        UrRunSettings {
            robot: self.robot.clone(),
            rtde_port: self.rtde_port,
            secondary_port: self.secondary_port,
            reverse_port: self.reverse_port,
            local_host: self.local_host,
            timeout_ms: self.timeout_ms,
            servo: self.servo.settings(),
            speed: self.speed,
            seed: self.seed,
        }
    }
}

/// The whole job without printing: `report` is filled as far as it got.
pub fn execute(a: &UrRunArgs, report: &mut UrRunReport) -> CliResult {
    check_speed(a.speed)?;
    let mut args = a.problem.clone();
    args.space = SpaceArg::Joint;
    let problem = args.problem()?;
    run_job(&problem, &a.settings(), report)?;
    Ok(())
}

/// `ur run --json`: the report, and why it failed when it did not get to an outcome.
#[derive(Serialize)]
struct UrRunOutput<'a> {
    #[serde(flatten)]
    report: &'a UrRunReport,
    #[serde(skip_serializing_if = "Option::is_none")]
    outcome: Option<String>,
}

/// Runs `urplan ur run`: prints the report; fails unless the motion completed safely at the goal.
fn run(a: UrRunArgs) -> CliResult {
    let mut report = UrRunReport::default();
    let r = execute(&a, &mut report);
    let failed = match (&r, &report.outcome) {
        (Err(e), None) => Some(format!("failed: {e}")),
        _ => None,
    };
    if a.json {
        print_json(&UrRunOutput {
            report: &report,
            outcome: failed,
        });
    } else {
        emit_text(&report, failed.as_deref());
    }
    r
}

fn emit_text(r: &UrRunReport, failed: Option<&str>) {
    println!(
        "urplan ur run: robot {}, controller {}, {} Hz, scene {}, seed {}",
        r.robot,
        r.controller_version.map_or("-".into(), |v| format!(
            "{}.{}.{}.{}",
            v[0], v[1], v[2], v[3]
        )),
        r.rate_hz.map_or("-".into(), |x| x.to_string()),
        r.scene.as_deref().unwrap_or("-"),
        r.seed.map_or("-".into(), |s| s.to_string()),
    );
    if let Some(q) = &r.start_q {
        println!("start       {} rad (RTDE actual_q)", fixed(q, 4));
    }
    if let Some(p) = &r.plan {
        println!(
            "plan        {} in {} iterations; trajectory {} s, {} setpoints",
            p.outcome.status.name(),
            p.outcome.stats.iterations,
            opt(r.trajectory.as_ref().map(|t| t.duration_s), 3),
            r.trajectory
                .as_ref()
                .map_or("-".into(), |t| t.setpoints.to_string()),
        );
    }
    if let Some(s) = &r.stream {
        println!(
            "stream      {} messages ({} targets) of {} bytes to {}, timeout {} ms, {:.3} s",
            s.messages_sent, s.targets_sent, s.bytes_per_message, s.reverse, s.timeout_ms, s.wall_s
        );
    }
    if let Some(t) = &r.tracking {
        println!(
            "tracking    max error {} rad, bound {} rad, lag {}",
            fixed(&t.max_error_rad, 4),
            fixed(&t.bound_rad, 4),
            t.setpoint_to_execution_lag_s
                .map_or("-".into(), |l| format!(
                    "{:.3} s (rms {:.4} rad)",
                    l.lag_s, l.rms_error_rad
                )),
        );
    }
    if let Some(m) = &r.monitor {
        println!(
            "monitor     {} RTDE samples, min clearance {:.4} m, {} unsafe steps, {} rad from the goal",
            m.configurations,
            m.min_clearance_m,
            m.unsafe_steps,
            opt(m.goal_error_rad, 5)
        );
    }
    if !r.robot_messages.is_empty() {
        println!("robot said  {}", r.robot_messages.join(" | "));
    }
    match (&r.outcome, failed) {
        (Some(o), _) => println!("outcome     {o}"),
        (None, Some(f)) => println!("outcome     {f}"),
        (None, None) => {}
    }
}
