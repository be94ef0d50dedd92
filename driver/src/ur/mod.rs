//! The UR control box's own interfaces, sans-I/O: the reverse interface
//! that streams joint targets to urplan's URScript program
//! ([`reverse`]), the RTDE packets the robot reports its state with
//! ([`rtde`]), the primary/secondary interfaces' packages ([`primary`]),
//! the [`ServoStreamer`] that turns a setpoint stream into reverse-interface
//! messages at the robot's period ([`streamer`]), and urplan's URScript
//! program that the robot runs ([`script`]).
//!
//! Nothing here opens a socket or reads a clock: callers hand in bytes and
//! the time in µs, as with [`crate::Receiver`]. `driver/UR.md` gives every
//! byte. No buffer is allocated: encoders write into a slice the caller
//! owns, decoders borrow the bytes they parse.
//!
//! | item | size |
//! |---|---|
//! | [`reverse::ReverseMsg`] on the wire | 32 bytes |
//! | [`ServoStreamer`] | 168 bytes |
//! | [`rtde::RtdeFramer<N>`] | `N` + 8 bytes (`N` ≥ the largest packet expected; urplan's client uses [`rtde::MAX_PACKET`] = 4096, the wire allows [`rtde::MAX_WIRE_PACKET`] = 65 535) |
//! | [`rtde::Recipe`] | 48 bytes (up to [`rtde::MAX_FIELDS`] = 16 fields of 2 bytes) |

pub mod primary;
pub mod reverse;
pub mod rtde;
pub mod script;
pub mod streamer;

pub use reverse::{ControlMode, REVERSE_MSG_LEN, ReverseError, ReverseMsg};
pub use rtde::{Field, Packet, Recipe, RobotState, RtdeError, RtdeFramer};
pub use streamer::{Emit, ServoStreamer, StreamError, StreamerConfig, StreamerError};

/// The UR joint names as ROS 2 and URCL spell them, joints 1..6.
pub const JOINT_NAMES: [&str; 6] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
];

/// Default port of the reverse interface (the PC serves it).
pub const REVERSE_PORT: u16 = 50001;
/// Port of RTDE (the robot serves it).
pub const RTDE_PORT: u16 = 30004;
/// Port of the secondary interface (the robot serves it; takes URScript text).
pub const SECONDARY_PORT: u16 = 30002;
/// Port of the primary interface (the robot serves it: version, robot state, URScript text).
pub const PRIMARY_PORT: u16 = 30001;
/// Port of the dashboard server (the robot serves it: power, brakes, play/stop).
pub const DASHBOARD_PORT: u16 = 29999;
