//! A real UR control box over Ethernet: the project's URScript program
//! ([`script`]), standalone exports ([`export`]), the whole job against a
//! robot ([`run`]) and a simulated UR robot over real TCP ([`sim`]). The
//! wire formats are `urplan_driver::ur`'s; this module owns the sockets.
//! `driver/UR.md` documents all of it; the commands are `crate::cli::ur`.

use urplan_core::kinematics::{Joints, UR3};
use urplan_driver::limits::LimitsError;
use urplan_driver::msg::{DOF, WireLimits};

use crate::trajectory::{Rate, RateError};

pub mod export;
pub mod rtde_client;
pub mod run;
pub mod script;
pub mod sim;

pub use run::UrError;

/// The controller rate, Hz, as `ur sim`'s `--rate` takes it: [`Rate`]'s
/// parser, as a number.
pub fn parse_rate(s: &str) -> Result<u32, RateError> {
    s.parse::<Rate>().map(Rate::hz)
}

/// The control period of `rate_hz`, µs.
pub fn period_us(rate_hz: u32) -> u32 {
    1_000_000 / rate_hz
}

/// The UR3's joint limits in the driver's integer units.
pub fn wire_limits() -> Result<WireLimits, LimitsError> {
    WireLimits::from_si(&UR3.limits.position, &UR3.limits.velocity)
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

/// Radians from `f64` to the planner's `f32`.
pub fn to_joints(q: &[f64; DOF]) -> Joints {
    q.map(|x| x as f32)
}
