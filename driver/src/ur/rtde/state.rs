//! [`RobotState`]: the fields urplan's client keeps from data packages, and
//! the values of UR's mode fields.

use super::recipe::{emit_data, parse_data};
use super::{Field, Recipe, RtdeError, Value};
use crate::msg::DOF;

/// The robot's state as urplan reads it. Fields a recipe does not carry keep
/// their value; fields outside this struct are read past.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobotState {
    /// `timestamp`, s.
    pub timestamp: f64,
    /// `actual_q`, rad.
    pub actual_q: [f64; DOF],
    /// `actual_qd`, rad/s.
    pub actual_qd: [f64; DOF],
    /// `target_q`, rad.
    pub target_q: [f64; DOF],
    /// `target_qd`, rad/s.
    pub target_qd: [f64; DOF],
    /// `actual_TCP_pose`, m and rad (axis-angle).
    pub actual_tcp_pose: [f64; DOF],
    /// `robot_mode`.
    pub robot_mode: i32,
    /// `safety_mode`.
    pub safety_mode: i32,
    /// `runtime_state`.
    pub runtime_state: u32,
    /// `speed_scaling`.
    pub speed_scaling: f64,
}

/// `robot_mode` NO_CONTROLLER.
pub const ROBOT_MODE_NO_CONTROLLER: i32 = -1;
/// `robot_mode` DISCONNECTED.
pub const ROBOT_MODE_DISCONNECTED: i32 = 0;
/// `robot_mode` CONFIRM_SAFETY.
pub const ROBOT_MODE_CONFIRM_SAFETY: i32 = 1;
/// `robot_mode` BOOTING.
pub const ROBOT_MODE_BOOTING: i32 = 2;
/// `robot_mode` POWER_OFF: the arm is unpowered.
pub const ROBOT_MODE_POWER_OFF: i32 = 3;
/// `robot_mode` POWER_ON: the arm is powering up.
pub const ROBOT_MODE_POWER_ON: i32 = 4;
/// `robot_mode` IDLE: powered, brakes engaged.
pub const ROBOT_MODE_IDLE: i32 = 5;
/// `robot_mode` BACKDRIVE.
pub const ROBOT_MODE_BACKDRIVE: i32 = 6;
/// `robot_mode` RUNNING: powered, brakes released, ready to move.
pub const ROBOT_MODE_RUNNING: i32 = 7;
/// `safety_mode` NORMAL.
pub const SAFETY_MODE_NORMAL: i32 = 1;
/// `safety_mode` REDUCED.
pub const SAFETY_MODE_REDUCED: i32 = 2;
/// `safety_mode` PROTECTIVE_STOP.
pub const SAFETY_MODE_PROTECTIVE_STOP: i32 = 3;
/// `runtime_state` STOPPING.
pub const RUNTIME_STOPPING: u32 = 0;
/// `runtime_state` STOPPED.
pub const RUNTIME_STOPPED: u32 = 1;
/// `runtime_state` PLAYING.
pub const RUNTIME_PLAYING: u32 = 2;
/// `runtime_state` PAUSING.
pub const RUNTIME_PAUSING: u32 = 3;
/// `runtime_state` PAUSED.
pub const RUNTIME_PAUSED: u32 = 4;
/// `runtime_state` RESUMING.
pub const RUNTIME_RESUMING: u32 = 5;

impl RobotState {
    /// The value of `f`, if this struct holds it.
    pub fn value(&self, f: Field) -> Option<Value> {
        Some(match f {
            Field::Timestamp => Value::Double(self.timestamp),
            Field::SpeedScaling => Value::Double(self.speed_scaling),
            Field::ActualQ => Value::Vector6d(self.actual_q),
            Field::ActualQd => Value::Vector6d(self.actual_qd),
            Field::TargetQ => Value::Vector6d(self.target_q),
            Field::TargetQd => Value::Vector6d(self.target_qd),
            Field::ActualTcpPose => Value::Vector6d(self.actual_tcp_pose),
            Field::RobotMode => Value::Int32(self.robot_mode),
            Field::SafetyMode => Value::Int32(self.safety_mode),
            Field::RuntimeState => Value::Uint32(self.runtime_state),
            _ => return None,
        })
    }

    /// Sets field `f` from `v` if this struct holds it and `v` has its type.
    pub fn set(&mut self, f: Field, v: Value) {
        match (f, v) {
            (Field::Timestamp, Value::Double(x)) => self.timestamp = x,
            (Field::SpeedScaling, Value::Double(x)) => self.speed_scaling = x,
            (Field::ActualQ, Value::Vector6d(x)) => self.actual_q = x,
            (Field::ActualQd, Value::Vector6d(x)) => self.actual_qd = x,
            (Field::TargetQ, Value::Vector6d(x)) => self.target_q = x,
            (Field::TargetQd, Value::Vector6d(x)) => self.target_qd = x,
            (Field::ActualTcpPose, Value::Vector6d(x)) => self.actual_tcp_pose = x,
            (Field::RobotMode, Value::Int32(x)) => self.robot_mode = x,
            (Field::SafetyMode, Value::Int32(x)) => self.safety_mode = x,
            (Field::RuntimeState, Value::Uint32(x)) => self.runtime_state = x,
            _ => {}
        }
    }

    /// Updates the fields of `recipe` from a data package's `recipe_id` and bytes.
    pub fn update(&mut self, recipe: &Recipe, recipe_id: u8, data: &[u8]) -> Result<(), RtdeError> {
        if recipe_id != recipe.id {
            return Err(RtdeError::Recipe {
                expected: recipe.id,
                got: recipe_id,
            });
        }
        parse_data(&recipe.fields, data, |f, v| self.set(f, v))
    }

    /// Writes a whole data package of `recipe` into `out`; returns its size.
    /// A field this struct does not hold is [`RtdeError::NotHeld`].
    pub fn encode(&self, recipe: &Recipe, out: &mut [u8]) -> Result<usize, RtdeError> {
        emit_data(recipe.id, &recipe.fields, |f| self.value(f), out)
    }
}
