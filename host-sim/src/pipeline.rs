//! The way a problem becomes a motion: plan → time → stream → monitor.
//!
//! [`plan_and_time`] is the first half for every front end that moves a
//! robot (`urplan run`, `urplan ur run`, `ur export`, the plots); [`run`]
//! is the whole job on the simulated control box: the setpoints streamed
//! with the driver's sender over a real pseudo-terminal pair, and what the
//! box executed checked by the independent monitor ([`crate::monitor`]).

use core::fmt;

use serde::Serialize;
use urplan_core::kinematics::Joints;
use urplan_core::space::JointSpace;
use urplan_driver::JointSetpoint;
use urplan_driver::msg::urad_to_rad;

use crate::link::{
    DEFAULT_MAX_LOAD, LineSettings, LinkError, LinkOutcome, LinkReport, STANDARD_BAUDS, line_load,
    setpoint_frame_bytes, stream_over_pty,
};
use crate::monitor;
use crate::problem::{PlanError, PlanReport, Planners, Problem, display};
use crate::trajectory::{Rate, Timed, TimedReport, TrajSettings, TrajectoryError};

/// Why a problem gave no timed motion.
#[derive(Debug)]
#[non_exhaustive]
pub enum MotionError {
    /// Planning gave no path.
    Plan(PlanError),
    /// The path could not be timed.
    Trajectory(TrajectoryError),
}

impl fmt::Display for MotionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MotionError::Plan(e) => write!(f, "planning failed: {e}"),
            MotionError::Trajectory(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for MotionError {}

/// Plans `problem` with `seed` in `planners` and times the path with
/// `traj`: the plan's report always, the timed motion when both worked.
pub fn plan_and_time(
    problem: &Problem,
    seed: u64,
    planners: &mut Planners,
    traj: &TrajSettings,
) -> (PlanReport, Result<Timed, MotionError>) {
    let plan = problem.plan(seed, planners);
    let timed = match plan.joint_path() {
        Ok(path) => Timed::new(path, &problem.loaded.scene, traj).map_err(MotionError::Trajectory),
        Err(e) => Err(MotionError::Plan(e)),
    };
    (plan, timed)
}

/// A line too slow for the setpoint stream (refused before streaming).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineTooSlow {
    /// The line rate, baud.
    pub baud: u32,
    /// The control rate.
    pub rate: Rate,
    /// Bytes a setpoint frame (an upper bound).
    pub bytes: f64,
    /// The fraction of the line the stream needs.
    pub load: f64,
    /// The slowest standard rate that carries it with margin, if any.
    pub fits: Option<u32>,
}

impl fmt::Display for LineTooSlow {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "--baud {} is too slow for {} Hz: the setpoint stream ({:.1} bytes a frame, upper bound) needs {:.0} % of the line",
            self.baud,
            self.rate,
            self.bytes,
            100.0 * self.load
        )?;
        if let Some(b) = self.fits {
            write!(f, "; {b} baud carries it with margin (the default)")?;
        }
        Ok(())
    }
}

/// How `run` moves the robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSettings {
    /// Fraction of the joint speed limits, 0 < S ≤ 1.
    pub speed: f32,
    /// The line to the box (its rate is the trajectory's).
    pub line: LineSettings,
}

/// How a run ended.
#[derive(Debug)]
#[non_exhaustive]
pub enum RunOutcome {
    /// No timed motion.
    NotPlanned(MotionError),
    /// The line is too slow: nothing was streamed.
    NotStreamed(LineTooSlow),
    /// Every setpoint executed, every executed step collision-free.
    Completed {
        /// Control periods the box held position mid-motion.
        holds: u64,
        /// Seconds from the first executed setpoint to the end of the last.
        executed_s: f64,
        /// The trajectory's duration, seconds.
        duration: f32,
    },
    /// The stream stopped short, safely.
    StoppedSafely(LinkOutcome),
    /// The monitor saw an uncertified chord, a setpoint in collision, or one
    /// that deviates from what was sent.
    Unsafe,
}

impl fmt::Display for RunOutcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunOutcome::NotPlanned(MotionError::Plan(e)) => write!(f, "not planned: {e}"),
            RunOutcome::NotPlanned(e) => write!(f, "not timed: {e}"),
            RunOutcome::NotStreamed(e) => write!(f, "not streamed: {e}"),
            RunOutcome::Completed {
                holds,
                executed_s,
                duration,
            } => {
                f.write_str("completed: goal reached, every executed step collision-free")?;
                if *holds > 0 {
                    write!(
                        f,
                        "; late: the box held {holds} control periods mid-motion ({executed_s:.3} s executed for a {duration:.3} s trajectory)"
                    )?;
                }
                Ok(())
            }
            RunOutcome::StoppedSafely(o) => write!(f, "stopped safely: {o}"),
            RunOutcome::Unsafe => {
                f.write_str("UNSAFE: the executed motion left the certified path")
            }
        }
    }
}

/// Why a run failed.
#[derive(Debug)]
#[non_exhaustive]
pub enum RunError {
    /// No timed motion.
    Motion(MotionError),
    /// The line is too slow for the stream.
    LineTooSlow(LineTooSlow),
    /// The link could not be set up or broke.
    Link(LinkError),
    /// The monitor saw an unsafe or deviating executed motion.
    Unsafe,
    /// The stream stopped short.
    NotCompleted(LinkOutcome),
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Motion(e) => write!(f, "{e}"),
            RunError::LineTooSlow(e) => write!(f, "{e}"),
            RunError::Link(e) => write!(f, "link: {e}"),
            RunError::Unsafe => {
                f.write_str("the monitor saw an unsafe or deviating executed motion")
            }
            RunError::NotCompleted(o) => write!(f, "the stream did not complete: {o}"),
        }
    }
}

impl std::error::Error for RunError {}

/// What the link did, and on which line rate.
#[derive(Clone, Debug, Serialize)]
pub struct LinkSummary {
    /// The stream's figures.
    #[serde(flatten)]
    pub report: LinkReport,
    /// The line rate, baud.
    pub baud: u32,
}

/// What the monitor saw of the executed motion.
#[derive(Clone, Debug, Serialize)]
pub struct MonitorSummary {
    /// Smallest clearance over every executed setpoint, metres.
    pub min_clearance_m: f32,
    /// Executed chords not certified at the monitor's floor.
    pub unsafe_steps: usize,
    /// The floor, metres.
    pub chord_floor_m: f32,
    /// Executed setpoints that differ from the ones sent.
    pub deviating_setpoints: usize,
    /// The last executed configuration, radians.
    pub final_q: Option<Joints>,
}

/// The report of `urplan run` (`--json` is this object).
#[derive(Debug, Serialize)]
pub struct RunReport {
    /// The scene's name.
    pub scene: String,
    /// The planner's seed.
    pub seed: u64,
    /// The plan.
    pub plan: PlanReport,
    /// The timed motion.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<TimedReport>,
    /// Fraction of the line the setpoint stream fills.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub line_load: Option<f64>,
    /// The stream.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link: Option<LinkSummary>,
    /// The monitor.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub monitor: Option<MonitorSummary>,
    /// How it ended.
    #[serde(serialize_with = "display")]
    pub outcome: RunOutcome,
}

/// A run: its report, and what the box executed.
#[derive(Debug)]
pub struct Run {
    /// The report.
    pub report: RunReport,
    /// Every executed setpoint, radians, in execution order.
    pub executed: Vec<Joints>,
    /// The control period, seconds.
    pub period: f32,
}

impl Run {
    /// `Ok` when the motion completed safely, otherwise why not.
    pub fn result(self) -> Result<(), RunError> {
        match self.report.outcome {
            RunOutcome::Completed { .. } => Ok(()),
            RunOutcome::NotPlanned(e) => Err(RunError::Motion(e)),
            RunOutcome::NotStreamed(e) => Err(RunError::LineTooSlow(e)),
            RunOutcome::StoppedSafely(o) => Err(RunError::NotCompleted(o)),
            RunOutcome::Unsafe => Err(RunError::Unsafe),
        }
    }
}

/// The whole job on the simulated control box: plans `problem` with
/// `seed` (in joint space), times the path at the line's rate, streams it
/// over a real pty and monitors what the box executed. An `Err` is a link
/// that could not be set up or broke; every other ending is the report's
/// [`RunOutcome`].
pub fn run(
    problem: &Problem,
    seed: u64,
    planners: &mut Planners,
    settings: &RunSettings,
) -> Result<Run, RunError> {
    settings.line.check().map_err(RunError::Link)?;
    let rate = settings.line.rate;
    let traj = TrajSettings {
        rate,
        speed: settings.speed,
        ..TrajSettings::default()
    };
    let (plan, timed) = plan_and_time(problem, seed, planners, &traj);
    let mut report = RunReport {
        scene: problem.loaded.name.clone(),
        seed,
        plan,
        trajectory: None,
        line_load: None,
        link: None,
        monitor: None,
        outcome: RunOutcome::Unsafe,
    };
    let period = rate.period();
    let timed = match timed {
        Ok(t) => t,
        Err(e) => {
            report.outcome = RunOutcome::NotPlanned(e);
            return Ok(Run {
                report,
                executed: Vec::new(),
                period,
            });
        }
    };
    report.trajectory = Some(timed.report());

    let motion: Vec<JointSetpoint> = timed
        .setpoints
        .iter()
        .map(|s| JointSetpoint {
            q: s.q,
            duration_us: rate.period_us(),
        })
        .collect();
    let bytes = setpoint_frame_bytes(&motion);
    let baud = settings.line.baud_for(&motion);
    let rate_hz = settings.line.rate_hz();
    let load = line_load(bytes, rate_hz, baud);
    report.line_load = Some(load);
    if load > 1.0 {
        let fits = STANDARD_BAUDS
            .into_iter()
            .find(|&b| line_load(bytes, rate_hz, b) <= DEFAULT_MAX_LOAD);
        report.outcome = RunOutcome::NotStreamed(LineTooSlow {
            baud,
            rate,
            bytes,
            load,
            fits,
        });
        return Ok(Run {
            report,
            executed: Vec::new(),
            period,
        });
    }
    let setup = settings.line.setup(seed, problem.start, baud);
    let (link, executed) = stream_over_pty(&motion, &setup, None).map_err(RunError::Link)?;

    // The independent monitor: every executed configuration and chord,
    // certified against the scene, and compared with what was sent.
    let sent: Vec<Joints> = motion.iter().map(|m| m.q).collect();
    let executed_q: Vec<[i32; 6]> = executed.iter().map(|e| e.setpoint.q).collect();
    let mon = monitor::check(&JointSpace::new(&problem.loaded.scene), &sent, &executed_q);
    let executed: Vec<Joints> = executed_q
        .iter()
        .map(|q| core::array::from_fn(|j| urad_to_rad(q[j])))
        .collect();
    let completed = link.outcome == LinkOutcome::Completed && executed.len() == motion.len();
    report.outcome = match (completed, mon.safe()) {
        (true, true) => RunOutcome::Completed {
            holds: link.holds,
            executed_s: link.executed_s,
            duration: timed.duration,
        },
        (false, true) => RunOutcome::StoppedSafely(link.outcome.clone()),
        (_, false) => RunOutcome::Unsafe,
    };
    report.monitor = Some(MonitorSummary {
        min_clearance_m: mon.min_clearance,
        unsafe_steps: mon.unsafe_steps,
        chord_floor_m: mon.floor,
        deviating_setpoints: mon.deviating,
        final_q: executed.last().copied(),
    });
    report.link = Some(LinkSummary { report: link, baud });
    Ok(Run {
        report,
        executed,
        period,
    })
}
