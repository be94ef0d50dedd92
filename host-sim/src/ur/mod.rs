//! `urplan ur`: a real UR control box over Ethernet. The project's URScript
//! program ([`script`]), standalone exports ([`export`]), RTDE state
//! ([`state`]), the whole job against a robot ([`run`]) and a simulated UR
//! robot over real TCP ([`sim`]). The wire formats are `urplan_driver::ur`'s;
//! this module owns the sockets. `driver/UR.md` documents all of it.

use clap::{Args, Subcommand};
use urplan_core::kinematics::{Joints, UR3};
use urplan_core::space::JointSpace;
use urplan_driver::msg::{DOF, WireLimits};

use crate::output::{CliError, CliResult, err};
use crate::scene_file::MAX_BOXES;

pub mod export;
pub mod rtde_client;
pub mod run;
pub mod script;
pub mod sim;
pub mod state;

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
    Script(script::ScriptArgs),
    /// Write the planned motion as a standalone URScript program or a ROS 2 JointTrajectory YAML.
    Export(export::ExportArgs),
    /// Read the robot's state over RTDE (one sample, or a stream).
    State(state::StateArgs),
    /// Plan from the robot's actual joints, send the program, stream the motion, watch it.
    Run(run::UrRunArgs),
    /// A simulated UR robot over real TCP: RTDE, the secondary interface, servoj execution.
    Sim(sim::SimArgs),
}

/// Runs `urplan ur ...`.
pub fn ur(a: UrArgs) -> CliResult {
    match a.command {
        UrCommand::Script(a) => script::script(a),
        UrCommand::Export(a) => export::export(a),
        UrCommand::State(a) => state::state(a),
        UrCommand::Run(a) => run::run(a),
        UrCommand::Sim(a) => sim::sim(a),
    }
}

/// The controller rate and the `servoj` parameters, as `ur script`,
/// `ur export` and `ur run` take them.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct ServoArgs {
    /// Controller rate, Hz: 125 (CB3) or 500 (e-Series).
    #[arg(long, default_value = "125", value_parser = parse_rate)]
    pub rate: u32,
    /// servoj lookahead_time, seconds, in [0.03, 0.2].
    #[arg(long, default_value_t = 0.03)]
    pub lookahead: f64,
    /// servoj gain, in [100, 2000].
    #[arg(long, default_value_t = 2000.0)]
    pub gain: f64,
}

/// The controller rate, Hz, on the command line: 125 (CB3) or 500 (e-Series).
pub fn parse_rate(s: &str) -> Result<u32, String> {
    match s {
        "125" => Ok(125),
        "500" => Ok(500),
        _ => Err(format!(
            "{s} Hz: the rate must be 125 (CB3) or 500 (e-Series)"
        )),
    }
}

/// The control period of `rate_hz`, µs.
pub fn period_us(rate_hz: u32) -> u32 {
    1_000_000 / rate_hz
}

/// The UR3's joint limits in the driver's integer units.
pub fn wire_limits() -> Result<WireLimits, CliError> {
    WireLimits::from_si(&UR3.limits.position, &UR3.limits.velocity)
        .map_err(|e| err(format!("UR3 limits: {e}")))
}

/// The bound `ur run` holds the executed motion to, per joint, radians:
/// `B_j = v_j·(lookahead + 3·T + 0.02 s)`.
///
/// Why: servoj lags its target by about the lookahead time (UR's manual;
/// the simulator's first-order model has `|x − q| ≤ v·τ` for an input
/// moving at most `v`, `τ` = lookahead at gain 2000); on top of that the
/// comparison is against the last setpoint *sent*, which the robot reads up
/// to one period later, the RTDE sample is up to one period old, and the
/// streamer's pacing adds up to one period; 20 ms cover network and
/// scheduling delay. `v_j` is the joint's speed limit, which no setpoint
/// exceeds.
pub fn tracking_bound(lookahead_s: f64, rate_hz: u32) -> [f64; DOF] {
    let t = 1.0 / f64::from(rate_hz);
    UR3.limits
        .velocity
        .map(|v| f64::from(v) * (lookahead_s + 3.0 * t + 0.02))
}

/// What the collision monitor says about an executed motion.
#[derive(Clone, Debug, PartialEq)]
pub struct Executed {
    /// Configurations checked.
    pub configurations: usize,
    /// Smallest clearance (signed distance minus the margin) of any, metres.
    pub min_clearance: f32,
    /// Consecutive pairs whose straight motion the certifier rejects.
    pub unsafe_steps: usize,
    /// Index of the first rejected configuration or step, if any.
    pub first_unsafe: Option<usize>,
}

impl Executed {
    /// Every configuration and every step between them is collision-free.
    pub fn safe(&self) -> bool {
        self.unsafe_steps == 0 && self.min_clearance >= 0.0
    }
}

/// Checks executed configurations (RTDE samples, or the simulator's
/// executed periods) with the run monitor's walk, [`crate::monitor::chords`]:
/// the clearance of each and the planner's certifier on each chord between
/// consecutive ones, at the monitor's floor.
pub fn check_executed(scene: &urplan_core::collision::Scene<MAX_BOXES>, qs: &[Joints]) -> Executed {
    let space = JointSpace::new(scene);
    let walk = crate::monitor::chords(&space, qs.iter().copied(), crate::monitor::floor(&space));
    Executed {
        configurations: walk.configurations,
        min_clearance: walk.min_clearance,
        unsafe_steps: walk.unsafe_steps,
        first_unsafe: walk.first_unsafe,
    }
}

/// Radians from `f64` to the planner's `f32`.
pub fn to_joints(q: &[f64; DOF]) -> Joints {
    q.map(|x| x as f32)
}
