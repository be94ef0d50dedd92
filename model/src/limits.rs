//! Joint limits: ROS's `joint_limits.yaml` (UR's, with `!degrees` tags),
//! and the acceleration default.

use std::collections::HashMap;
use std::path::Path;

use serde_yaml_ng::Value;

use crate::Error;

/// The largest joint-limits YAML read, bytes.
pub const MAX_YAML_BYTES: usize = 1 << 20;

/// Acceleration limit given to every joint when the caller names none,
/// rad/s².
///
/// UR publishes no acceleration limits (every `joint_limits.yaml` says so).
/// 5 rad/s² is what core uses for the UR3 today
/// (`urplan_core::kinematics::UR_ACCELERATION_LIMIT`, the value
/// `ur_moveit_config` gives MoveIt's time parameterisation), and it is kept
/// for every model: the base of a UR20/UR30 then reaches its 120°/s in
/// 0.42 s, a UR3 wrist its 360°/s in 1.26 s. Conservative for the arm's
/// motors, not for a heavy payload: override it (`--acceleration`) then.
pub const DEFAULT_ACCELERATION: f64 = urplan_core::kinematics::UR_ACCELERATION_LIMIT as f64;

/// One joint's entry.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct JointEntry {
    /// `max_velocity`, rad/s.
    pub velocity: Option<f64>,
    /// `min_position`, `max_position`, rad (when `has_position_limits` is not false).
    pub position: Option<[f64; 2]>,
    /// `max_acceleration`, rad/s², when `has_acceleration_limits` is true.
    pub acceleration: Option<f64>,
}

/// A value in radians: a number, or a number tagged `!degrees` (UR's files).
fn radians(v: &Value) -> Option<f64> {
    match v {
        Value::Number(n) => n.as_f64(),
        Value::Tagged(t) if t.tag == "degrees" => match &t.value {
            Value::Number(n) => n.as_f64().map(f64::to_radians),
            _ => None,
        },
        _ => None,
    }
}

/// Parses the `joint_limits:` map of a ROS joint-limits YAML.
pub fn parse_yaml(text: &str) -> Result<HashMap<String, JointEntry>, String> {
    let doc: Value = serde_yaml_ng::from_str(text).map_err(|e| format!("not YAML: {e}"))?;
    let map = doc
        .get("joint_limits")
        .and_then(Value::as_mapping)
        .ok_or("no 'joint_limits' map")?;
    let mut out = HashMap::new();
    for (k, v) in map {
        let name = k
            .as_str()
            .ok_or("joint_limits: a key is not a joint name")?;
        let field = |f: &str| -> Result<Option<f64>, String> {
            match v.get(f) {
                None => Ok(None),
                Some(x) => {
                    let r = radians(x).ok_or(format!("joint_limits.{name}.{f}: not a number"))?;
                    if !r.is_finite() {
                        return Err(format!("joint_limits.{name}.{f}: not a finite number"));
                    }
                    Ok(Some(r))
                }
            }
        };
        let flag = |f: &str| v.get(f).and_then(Value::as_bool);
        let mut e = JointEntry::default();
        if flag("has_velocity_limits") != Some(false) {
            e.velocity = field("max_velocity")?;
            if let Some(x) = e.velocity
                && x <= 0.0
            {
                return Err(format!(
                    "joint_limits.{name}.max_velocity: {x} is not positive"
                ));
            }
        }
        if flag("has_position_limits") != Some(false)
            && let (Some(lo), Some(hi)) = (field("min_position")?, field("max_position")?)
        {
            if lo >= hi {
                return Err(format!(
                    "joint_limits.{name}: min_position {lo} is not below max_position {hi}"
                ));
            }
            e.position = Some([lo, hi]);
        }
        if flag("has_acceleration_limits") == Some(true) {
            e.acceleration = field("max_acceleration")?;
        }
        out.insert(name.to_string(), e);
    }
    Ok(out)
}

/// Reads a joint-limits YAML of at most [`MAX_YAML_BYTES`].
pub fn read_yaml(path: &Path) -> Result<HashMap<String, JointEntry>, Error> {
    let bytes = crate::read_capped(path, MAX_YAML_BYTES)?;
    let text = String::from_utf8(bytes).map_err(|e| Error::Limits {
        path: path.to_path_buf(),
        message: format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
    })?;
    parse_yaml(&text).map_err(|message| Error::Limits {
        path: path.to_path_buf(),
        message,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ur_yaml_with_degrees() {
        let t = "joint_limits:\n  a:\n    has_position_limits: true\n    max_position: !degrees  360.0\n    min_position: !degrees -360.0\n    max_velocity: !degrees  180.0\n  b:\n    has_position_limits: false\n    max_velocity: 2.5\n    has_acceleration_limits: false\n    max_acceleration: 9\n";
        let m = parse_yaml(t).unwrap();
        assert_eq!(
            m["a"].position,
            Some([-std::f64::consts::TAU, std::f64::consts::TAU])
        );
        assert_eq!(m["a"].velocity, Some(std::f64::consts::PI));
        assert_eq!(
            m["b"],
            JointEntry {
                velocity: Some(2.5),
                position: None,
                acceleration: None
            }
        );
        assert_eq!(
            parse_yaml("joint_limits:\n  a:\n    max_velocity: fast\n").unwrap_err(),
            "joint_limits.a.max_velocity: not a number"
        );
        assert_eq!(parse_yaml("x: 1").unwrap_err(), "no 'joint_limits' map");
    }
}
