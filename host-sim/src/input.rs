//! Numbers from outside (the command line, Python) into the planner's
//! types, checked: joint angles within the UR3's limits, finite `f32`
//! coordinates, rotation matrices. Each error names what was given (`what`,
//! e.g. `--goal-joints` or `start`) and the bad joint or coordinate.

use core::fmt;

use urplan_core::kinematics::{Joints, UR3};

/// Why numbers from outside were refused.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum InputError {
    /// Not the number of values asked for.
    Count {
        /// What was given (`--goal-position`, `start`).
        what: String,
        /// How many were expected.
        expected: usize,
        /// How many were given.
        got: usize,
        /// `true` for joint angles (the message says so).
        joints: bool,
    },
    /// A value is NaN or infinite.
    NotFinite {
        /// What was given.
        what: String,
        /// Which value: `joint 3`, `x`, `r21`.
        name: String,
        /// The value.
        value: f64,
    },
    /// A finite value beyond the range of `f32`.
    TooLarge {
        /// What was given.
        what: String,
        /// Which value.
        name: String,
        /// The value.
        value: f64,
    },
    /// A joint angle outside the UR3's position limits (refused, not
    /// wrapped: the robot cannot take it).
    OutOfLimits {
        /// What was given.
        what: String,
        /// 1-based joint number.
        joint: usize,
        /// The value, in `unit`.
        value: f64,
        /// `rad` or `deg`.
        unit: &'static str,
        /// The joint's limits, in `unit`.
        limits: [f64; 2],
    },
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InputError::Count {
                what,
                expected,
                got,
                joints: true,
            } => write!(f, "{what}: expected {expected} joint angles, got {got}"),
            InputError::Count {
                what,
                expected,
                got,
                ..
            } => write!(f, "{what}: expected {expected} numbers, got {got}"),
            InputError::NotFinite { what, name, value } => {
                write!(f, "{what}: {name} is not a finite number ({value})")
            }
            InputError::TooLarge { what, name, value } => write!(
                f,
                "{what}: {name} = {} is too large (a 32-bit float holds at most 3.4e38)",
                show(*value)
            ),
            InputError::OutOfLimits {
                what,
                joint,
                value,
                unit,
                limits: [lo, hi],
            } => write!(
                f,
                "{what}: joint {joint} at {} {unit} is outside its limits [{lo:.4}, {hi:.4}] {unit}",
                show(*value)
            ),
        }
    }
}

impl std::error::Error for InputError {}

/// A number as a person would write it back: plain for 0 and magnitudes in
/// 1e-4 .. 1e6 (`0.25`, `1000`), scientific otherwise (`1e9`, `1e308`).
pub fn show(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e6).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Six joint angles, in radians (`deg`: given in degrees): each finite and
/// within the UR3's position limits (±2π, the elbow ±π), naming the first
/// bad joint.
pub fn parse_joints(what: &str, values: &[f64], deg: bool) -> Result<Joints, InputError> {
    if values.len() != 6 {
        return Err(InputError::Count {
            what: what.into(),
            expected: 6,
            got: values.len(),
            joints: true,
        });
    }
    let unit = if deg { "deg" } else { "rad" };
    let mut q = [0.0f32; 6];
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(InputError::NotFinite {
                what: what.into(),
                name: format!("joint {}", i + 1),
                value: v,
            });
        }
        let x = if deg { v.to_radians() } else { v } as f32;
        let [lo, hi] = UR3.limits.position[i];
        if !(lo..=hi).contains(&x) {
            let limits = [f64::from(lo), f64::from(hi)];
            return Err(InputError::OutOfLimits {
                what: what.into(),
                joint: i + 1,
                value: v,
                unit,
                limits: if deg {
                    limits.map(f64::to_degrees)
                } else {
                    limits
                },
            });
        }
        q[i] = x;
    }
    Ok(q)
}

/// `N` finite numbers as `f32`, naming the first bad one (not a number,
/// or too large for `f32`) by `names`.
pub fn parse_finite<const N: usize>(
    what: &str,
    names: [&str; N],
    values: &[f64],
) -> Result<[f32; N], InputError> {
    if values.len() != N {
        return Err(InputError::Count {
            what: what.into(),
            expected: N,
            got: values.len(),
            joints: false,
        });
    }
    let mut out = [0.0f32; N];
    for (i, &v) in values.iter().enumerate() {
        let name = names[i].to_string();
        if !v.is_finite() {
            return Err(InputError::NotFinite {
                what: what.into(),
                name,
                value: v,
            });
        }
        let x = v as f32;
        if !x.is_finite() {
            return Err(InputError::TooLarge {
                what: what.into(),
                name,
                value: v,
            });
        }
        out[i] = x;
    }
    Ok(out)
}

/// A rotation matrix, row-major, from nine numbers (checked finite here;
/// whether it is a rotation is the problem's check).
pub fn parse_rotation(what: &str, values: &[f64]) -> Result<[[f32; 3]; 3], InputError> {
    let r = parse_finite(
        what,
        [
            "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33",
        ],
        values,
    )?;
    Ok([[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_value() {
        let e = parse_joints("fk", &[0.0, 0.0, 4.0, 0.0, 0.0, 0.0], false).unwrap_err();
        assert_eq!(
            e.to_string(),
            "fk: joint 3 at 4 rad is outside its limits [-3.1416, 3.1416] rad"
        );
        let e = parse_joints("q", &[0.0; 5], false).unwrap_err();
        assert_eq!(e.to_string(), "q: expected 6 joint angles, got 5");
        let e = parse_finite("--goal-position", ["x", "y", "z"], &[0.0, 1e39, 0.0]).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--goal-position: y = 1e39 is too large")
        );
        let e = parse_rotation("r", &[f64::NAN; 9]).unwrap_err();
        assert_eq!(e.to_string(), "r: r11 is not a finite number (NaN)");
        assert_eq!(show(1e9), "1e9");
        assert_eq!(show(0.25), "0.25");
    }
}
