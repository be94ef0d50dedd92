//! The firmware's text for what went wrong, without formatting a float.
//!
//! The core and driver errors' `Display` (and their derived `Debug`) print `f32` values
//! in decimal, and one such call links all of core's float formatting (`flt2dec`: Grisu
//! and Dragon, shortest and exact, about 18 KiB of the firmware's flash). Here each error
//! is written as its variant's name and fields, integers in decimal and every `f32` as
//! its IEEE-754 bit pattern, `f32:0x3f800000` (exact: `f32::from_bits` gives it back;
//! the host, which plans bit-identically, prints the same failure in words).

use core::fmt::{self, Display, Formatter};

use urplan_core::collision::{Clearance, SceneError};
use urplan_core::kinematics::{IkError, LimitError};
use urplan_core::space::GoalError;
use urplan_core::traj::TrajError;
use urplan_driver::ur::script::ScriptError;
use urplan_driver::{SenderState, SetpointError};

/// An `f32` shown as its bits, `f32:0x........`.
pub struct Bits(pub f32);

impl Display for Bits {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        write!(f, "f32:{:#010x}", self.0.to_bits())
    }
}

/// A scene error.
pub struct Scene<'a>(pub &'a SceneError);

impl Display for Scene<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        match *self.0 {
            SceneError::BaseNotFinite => f.write_str("BaseNotFinite"),
            SceneError::BaseNotRigid => f.write_str("BaseNotRigid"),
            SceneError::BadMargin { margin } => write!(f, "BadMargin margin={}", Bits(margin)),
            SceneError::BoxNotFinite { index } => write!(f, "BoxNotFinite index={index}"),
            SceneError::BoxInverted { index, axis } => {
                write!(f, "BoxInverted index={index} axis={axis}")
            }
            SceneError::BoxNameTooLong { index, len } => {
                write!(f, "BoxNameTooLong index={index} len={len}")
            }
            SceneError::BoxNotRigid { index } => write!(f, "BoxNotRigid index={index}"),
            SceneError::BadCapsule { index } => write!(f, "BadCapsule index={index}"),
            SceneError::TooManyBoxes { capacity } => {
                write!(f, "TooManyBoxes capacity={capacity}")
            }
            SceneError::BadTool { field, value } => {
                write!(f, "BadTool field={field} value={}", Bits(value))
            }
            _ => f.write_str("(a SceneError variant this firmware does not know)"),
        }
    }
}

/// A clearance: distance, capsule, obstacle.
struct ClearanceText<'a>(&'a Clearance);

impl Display for ClearanceText<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        // `Obstacle`'s derived Debug holds integers only.
        write!(
            f,
            "distance={} capsule={} obstacle={:?}",
            Bits(self.0.distance),
            self.0.capsule,
            self.0.obstacle
        )
    }
}

/// A goal error (IK, collision, limits).
pub struct Goal<'a>(pub &'a GoalError);

impl Display for Goal<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        match self.0 {
            GoalError::Ik(e) => {
                f.write_str("Ik ")?;
                match *e {
                    IkError::NotFinite { element } => write!(f, "NotFinite element={element}"),
                    IkError::NotRotation { deviation } => {
                        write!(f, "NotRotation deviation={}", Bits(deviation))
                    }
                    IkError::ShoulderSingularity { distance } => {
                        write!(f, "ShoulderSingularity distance={}", Bits(distance))
                    }
                    IkError::InsideShoulderCylinder { by } => {
                        write!(f, "InsideShoulderCylinder by={}", Bits(by))
                    }
                    IkError::OutOfReach { by } => write!(f, "OutOfReach by={}", Bits(by)),
                    IkError::OutOfLimits { joint } => write!(f, "OutOfLimits joint={joint}"),
                    _ => f.write_str("(an IkError variant this firmware does not know)"),
                }
            }
            GoalError::InCollision(c) => write!(f, "InCollision {}", ClearanceText(c)),
            GoalError::OutOfLimits(e) => {
                f.write_str("OutOfLimits ")?;
                match *e {
                    LimitError::NotFinite { joint } => write!(f, "NotFinite joint={joint}"),
                    LimitError::OutOfRange {
                        joint,
                        value,
                        lower,
                        upper,
                    } => write!(
                        f,
                        "OutOfRange joint={joint} value={} lower={} upper={}",
                        Bits(value),
                        Bits(lower),
                        Bits(upper)
                    ),
                    _ => f.write_str("(a LimitError variant this firmware does not know)"),
                }
            }
            GoalError::Empty => f.write_str("Empty"),
            GoalError::Capacity { capacity } => write!(f, "Capacity {capacity}"),
            _ => f.write_str("(a GoalError variant this firmware does not know)"),
        }
    }
}

/// A trajectory error.
pub struct Traj<'a>(pub &'a TrajError);

impl Display for Traj<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        match *self.0 {
            TrajError::InvalidSpeed { speed } => write!(f, "InvalidSpeed speed={}", Bits(speed)),
            TrajError::InvalidPeriod { period } => {
                write!(f, "InvalidPeriod period={}", Bits(period))
            }
            TrajError::InvalidJerk { jerk } => write!(f, "InvalidJerk jerk={}", Bits(jerk)),
            TrajError::InvalidTolerance { tolerance } => {
                write!(f, "InvalidTolerance tolerance={}", Bits(tolerance))
            }
            TrajError::InvalidLimit { joint } => write!(f, "InvalidLimit joint={joint}"),
            TrajError::EmptyPath => f.write_str("EmptyPath"),
            TrajError::NotFinite { waypoint, joint } => {
                write!(f, "NotFinite waypoint={waypoint} joint={joint}")
            }
            TrajError::OutOfLimits {
                waypoint,
                joint,
                value,
                lower,
                upper,
            } => write!(
                f,
                "OutOfLimits waypoint={waypoint} joint={joint} value={} lower={} upper={}",
                Bits(value),
                Bits(lower),
                Bits(upper)
            ),
            TrajError::TooManyWaypoints {
                waypoints,
                capacity,
            } => write!(
                f,
                "TooManyWaypoints waypoints={waypoints} capacity={capacity}"
            ),
            TrajError::WaypointInCollision {
                waypoint,
                clearance,
            } => write!(
                f,
                "WaypointInCollision waypoint={waypoint} clearance={}",
                Bits(clearance)
            ),
            TrajError::SegmentNotCertified { from, to } => {
                write!(f, "SegmentNotCertified from={from} to={to}")
            }
            TrajError::DegenerateSegment { from, to } => {
                write!(f, "DegenerateSegment from={from} to={to}")
            }
            TrajError::TooLong { duration } => write!(f, "TooLong duration={}", Bits(duration)),
            _ => f.write_str("(a TrajError variant this firmware does not know)"),
        }
    }
}

/// The sender's state as its derived `Debug` writes it, except that a refused
/// setpoint's floats are bits: `Done`, `Faulted(Watchdog)`, `Aborted(TooFast index=..)`.
pub struct Sender(pub SenderState);

impl Display for Sender {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        match self.0 {
            SenderState::Aborted(e) => {
                f.write_str("Aborted(")?;
                match e {
                    SetpointError::NotFinite { index, joint } => {
                        write!(f, "NotFinite index={index} joint={joint}")
                    }
                    SetpointError::OutOfRange {
                        index,
                        joint,
                        value,
                        lower,
                        upper,
                    } => write!(
                        f,
                        "OutOfRange index={index} joint={joint} value={} lower={} upper={}",
                        Bits(value),
                        Bits(lower),
                        Bits(upper)
                    ),
                    SetpointError::TooFast {
                        index,
                        joint,
                        speed,
                        limit,
                    } => write!(
                        f,
                        "TooFast index={index} joint={joint} speed={} limit={}",
                        Bits(speed),
                        Bits(limit)
                    ),
                    _ => f.write_str("(a SetpointError variant this firmware does not know)"),
                }?;
                f.write_str(")")
            }
            // Not the derived Debug of the whole enum: it would format `Aborted`'s floats.
            SenderState::Connecting => f.write_str("Connecting"),
            SenderState::Streaming => f.write_str("Streaming"),
            SenderState::Done => f.write_str("Done"),
            SenderState::Stopping => f.write_str("Stopping"),
            SenderState::Stopped => f.write_str("Stopped"),
            // `FaultCode`'s and `NakReason`'s derived Debug hold integers only.
            SenderState::Faulted(c) => write!(f, "Faulted({c:?})"),
            SenderState::Refused(r) => write!(f, "Refused({r:?})"),
            SenderState::LinkLost => f.write_str("LinkLost"),
        }
    }
}

/// An optional sender state as `Option`'s Debug writes it: `None` or `Some(Done)`.
pub struct MaybeSender(pub Option<SenderState>);

impl Display for MaybeSender {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(s) => write!(f, "Some({})", Sender(s)),
            None => f.write_str("None"),
        }
    }
}

/// A URScript parameter error, floats as bits.
pub struct Script(pub ScriptError);

impl Display for Script {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        match self.0 {
            ScriptError::Rate { rate } => write!(f, "Rate rate={rate}"),
            ScriptError::Lookahead { lookahead } => {
                write!(f, "Lookahead lookahead=f64:{:#018x}", lookahead.to_bits())
            }
            ScriptError::Gain { gain } => write!(f, "Gain gain=f64:{:#018x}", gain.to_bits()),
            ScriptError::Digits { parameter } => write!(f, "Digits parameter={parameter}"),
            ScriptError::Host => f.write_str("Host"),
            ScriptError::Write => f.write_str("Write"),
            _ => f.write_str("(a ScriptError variant this firmware does not know)"),
        }
    }
}
