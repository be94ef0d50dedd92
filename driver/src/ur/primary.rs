//! The primary and secondary interfaces' packages (ports 30001 / 30002),
//! as UR's "Client Interfaces" document lays them out and URCL's primary
//! parser reads them: the version message a client gets on connect, and
//! the robot-state package with the sub-packages clients read (robot mode,
//! joints, Cartesian info, kinematics info).
//!
//! Every package is `i32` size (big-endian, header included) ‖ `u8` type ‖
//! payload ([`Package`] views it, [`field`] gives the ranges). A robot
//! state's payload is a run of sub-packages, each `u32` size (its 5-byte
//! header included) ‖ `u8` type ‖ payload. A robot message's payload is
//! `u64` timestamp ‖ `i8` source ‖ `u8` message type ‖ the message.

use core::fmt;

use crate::msg::DOF;

/// Package type byte: robot state (a run of sub-packages).
pub const ROBOT_STATE: u8 = 16;
/// Package type byte: robot message (version, text, error code, …).
pub const ROBOT_MESSAGE: u8 = 20;
/// Robot message type: text.
pub const MESSAGE_TEXT: u8 = 0;
/// Robot message type: version.
pub const MESSAGE_VERSION: u8 = 3;
/// Robot message source of the version message (the controller).
pub const SOURCE_CONTROLLER: i8 = -2;
/// Sub-package type: robot mode data.
pub const ROBOT_MODE_DATA: u8 = 0;
/// Sub-package type: joint data.
pub const JOINT_DATA: u8 = 1;
/// Sub-package type: Cartesian info.
pub const CARTESIAN_INFO: u8 = 4;
/// Sub-package type: kinematics info (URCL's calibration check reads it).
pub const KINEMATICS_INFO: u8 = 5;
/// Bytes of a package header (`i32` size, `u8` type) and of a sub-package header.
pub const HEADER_LEN: usize = 5;

/// Byte ranges of a package (and of a sub-package, which has the same shape).
pub mod field {
    use core::ops::{Range, RangeFrom};

    /// Bytes 0–3: the size, big-endian, header included.
    pub const SIZE: Range<usize> = 0..4;
    /// Byte 4: the type.
    pub const KIND: usize = 4;
    /// Bytes 5..size: the payload.
    pub const PAYLOAD: RangeFrom<usize> = 5..;
}

/// A primary-interface package could not be built or read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum PrimaryError {
    /// Fewer bytes than the package needs: `need`, `got`.
    Truncated {
        /// Bytes needed.
        need: usize,
        /// Bytes given.
        got: usize,
    },
    /// Bytes 0–3 hold a size below the 5-byte header.
    Size {
        /// The size field's value.
        size: i64,
    },
    /// The output buffer is too small: `need` bytes.
    BufferTooSmall {
        /// Bytes needed.
        need: usize,
    },
    /// A text does not fit its length byte (project name: 127 bytes).
    TextTooLong {
        /// Its length, bytes.
        len: usize,
    },
}

impl fmt::Display for PrimaryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            PrimaryError::Truncated { need, got } => {
                write!(f, "primary package truncated: {got} bytes of {need}")
            }
            PrimaryError::Size { size } => {
                write!(f, "primary package bytes 0-3 (size): {size} is below 5")
            }
            PrimaryError::BufferTooSmall { need } => {
                write!(f, "primary package buffer too small: need {need} bytes")
            }
            PrimaryError::TextTooLong { len } => {
                write!(
                    f,
                    "primary package text of {len} bytes does not fit its length byte"
                )
            }
        }
    }
}

impl core::error::Error for PrimaryError {}

/// A view of one package (or sub-package) in a buffer that may be longer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Package<T: AsRef<[u8]>> {
    buffer: T,
}

impl<T: AsRef<[u8]>> Package<T> {
    /// A view without checks.
    pub const fn new_unchecked(buffer: T) -> Self {
        Self { buffer }
    }

    /// A view whose header and whole length are checked.
    pub fn new_checked(buffer: T) -> Result<Self, PrimaryError> {
        let b = buffer.as_ref();
        if b.len() < HEADER_LEN {
            return Err(PrimaryError::Truncated {
                need: HEADER_LEN,
                got: b.len(),
            });
        }
        let size = i64::from(u32::from_be_bytes([b[0], b[1], b[2], b[3]]));
        if size < HEADER_LEN as i64 {
            return Err(PrimaryError::Size { size });
        }
        if (b.len() as i64) < size {
            return Err(PrimaryError::Truncated {
                need: size as usize,
                got: b.len(),
            });
        }
        Ok(Self { buffer })
    }

    /// Bytes 0–3.
    pub fn size(&self) -> usize {
        let b = self.buffer.as_ref();
        u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as usize
    }

    /// Byte 4.
    pub fn kind(&self) -> u8 {
        self.buffer.as_ref()[field::KIND]
    }

    /// The payload.
    pub fn payload(&self) -> &[u8] {
        &self.buffer.as_ref()[field::PAYLOAD.start..self.size()]
    }
}

/// Writes packages into a caller's buffer.
struct Writer<'b> {
    buf: &'b mut [u8],
    n: usize,
}

impl<'b> Writer<'b> {
    fn new(buf: &'b mut [u8]) -> Self {
        Self { buf, n: 0 }
    }
    fn put(&mut self, b: &[u8]) -> Result<(), PrimaryError> {
        let end = self.n + b.len();
        self.buf
            .get_mut(self.n..end)
            .ok_or(PrimaryError::BufferTooSmall { need: end })?
            .copy_from_slice(b);
        self.n = end;
        Ok(())
    }
    /// Starts a (sub-)package of `kind`; returns where its size goes.
    fn open(&mut self, kind: u8) -> Result<usize, PrimaryError> {
        let at = self.n;
        self.put(&[0, 0, 0, 0, kind])?;
        Ok(at)
    }
    /// Fills in the size of the (sub-)package opened at `at`.
    fn close(&mut self, at: usize) {
        let size = (self.n - at) as u32;
        self.buf[at..at + 4].copy_from_slice(&size.to_be_bytes());
    }
    fn f64s(&mut self, v: &[f64]) -> Result<(), PrimaryError> {
        v.iter().try_for_each(|x| self.put(&x.to_be_bytes()))
    }
}

/// The version message (robot message type 3) a client receives on connect.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VersionMessage<'a> {
    /// Controller time, µs (robot message header).
    pub timestamp: u64,
    /// The project name, e.g. `"URControl"`.
    pub project_name: &'a str,
    /// Major version (3 CB3, 5 e-Series).
    pub major: u8,
    /// Minor version.
    pub minor: u8,
    /// Bug-fix version (URCL: "svn revision").
    pub bugfix: i32,
    /// Build number.
    pub build: i32,
    /// Build date, free text.
    pub build_date: &'a str,
}

impl<'a> VersionMessage<'a> {
    /// Writes the whole package into `out`; returns its size.
    pub fn emit(&self, out: &mut [u8]) -> Result<usize, PrimaryError> {
        let name_len =
            i8::try_from(self.project_name.len()).map_err(|_| PrimaryError::TextTooLong {
                len: self.project_name.len(),
            })?;
        let mut w = Writer::new(out);
        let at = w.open(ROBOT_MESSAGE)?;
        w.put(&self.timestamp.to_be_bytes())?;
        w.put(&SOURCE_CONTROLLER.to_be_bytes())?;
        w.put(&[MESSAGE_VERSION])?;
        w.put(&name_len.to_be_bytes())?;
        w.put(self.project_name.as_bytes())?;
        w.put(&[self.major, self.minor])?;
        w.put(&self.bugfix.to_be_bytes())?;
        w.put(&self.build.to_be_bytes())?;
        w.put(self.build_date.as_bytes())?;
        w.close(at);
        Ok(w.n)
    }

    /// Reads a robot-message package's payload as a version message, if it is one.
    pub fn parse(payload: &'a [u8]) -> Option<Self> {
        let timestamp = u64::from_be_bytes(payload.get(..8)?.try_into().ok()?);
        if *payload.get(9)? != MESSAGE_VERSION {
            return None;
        }
        let n = usize::try_from(i8::from_be_bytes([*payload.get(10)?])).ok()?;
        let name = core::str::from_utf8(payload.get(11..11 + n)?).ok()?;
        let rest = payload.get(11 + n..)?;
        let word = |at: usize| -> Option<i32> {
            Some(i32::from_be_bytes(rest.get(at..at + 4)?.try_into().ok()?))
        };
        Some(Self {
            timestamp,
            project_name: name,
            major: *rest.first()?,
            minor: *rest.get(1)?,
            bugfix: word(2)?,
            build: word(6)?,
            build_date: core::str::from_utf8(rest.get(10..)?).ok()?,
        })
    }
}

/// Writes a text robot message (type 0) into `out`; returns its size.
pub fn emit_text(
    timestamp: u64,
    source: i8,
    text: &str,
    out: &mut [u8],
) -> Result<usize, PrimaryError> {
    let mut w = Writer::new(out);
    let at = w.open(ROBOT_MESSAGE)?;
    w.put(&timestamp.to_be_bytes())?;
    w.put(&source.to_be_bytes())?;
    w.put(&[MESSAGE_TEXT])?;
    w.put(text.as_bytes())?;
    w.close(at);
    Ok(w.n)
}

/// Robot mode data (sub-package 0), e-Series layout (47 bytes with its header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotModeData {
    /// Controller time, µs.
    pub timestamp: u64,
    /// A real robot is connected (the sim: false).
    pub real_robot_connected: bool,
    /// The real robot is enabled.
    pub real_robot_enabled: bool,
    /// The arm has power.
    pub robot_power_on: bool,
    /// An emergency stop is active.
    pub emergency_stopped: bool,
    /// A protective stop is active.
    pub protective_stopped: bool,
    /// A program runs.
    pub program_running: bool,
    /// The program is paused.
    pub program_paused: bool,
    /// Robot mode, as RTDE's `robot_mode` (3 POWER_OFF … 7 RUNNING).
    pub robot_mode: u8,
    /// Control mode: 0 position, 1 teach, 2 force, 3 torque.
    pub control_mode: u8,
    /// The speed slider, 0..1.
    pub target_speed_fraction: f64,
    /// The speed scaling in force, 0..1.
    pub speed_scaling: f64,
    /// The slider's upper limit, 0..1.
    pub target_speed_fraction_limit: f64,
}

/// One joint of joint data (sub-package 1): 41 bytes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointState {
    /// Actual position, rad.
    pub q_actual: f64,
    /// Target position, rad.
    pub q_target: f64,
    /// Actual speed, rad/s.
    pub qd_actual: f64,
    /// Actual current, A.
    pub current: f32,
    /// Voltage, V.
    pub voltage: f32,
    /// Motor temperature, °C.
    pub motor_temperature: f32,
    /// Micro-controller temperature, °C (deprecated by UR).
    pub micro_temperature: f32,
    /// Joint mode, as RTDE's `joint_mode` (253 RUNNING, 255 IDLE, 239 POWER_OFF).
    pub mode: u8,
}

/// Kinematics info (sub-package 5): the DH parameters the controller uses.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KinematicsInfo {
    /// Per-joint calibration checksums.
    pub checksum: [u32; DOF],
    /// θ offsets, rad.
    pub dh_theta: [f64; DOF],
    /// a, m.
    pub dh_a: [f64; DOF],
    /// d, m.
    pub dh_d: [f64; DOF],
    /// α, rad.
    pub dh_alpha: [f64; DOF],
    /// Calibration status.
    pub calibration_status: u32,
}

/// One robot-state package's contents, as the sim reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotStateRepr {
    /// Sub-package 0.
    pub mode: RobotModeData,
    /// Sub-package 1.
    pub joints: [JointState; DOF],
    /// Sub-package 4: TCP pose (x, y, z, rx, ry, rz), base frame.
    pub tcp_pose: [f64; 6],
    /// Sub-package 4: the TCP offset, flange frame.
    pub tcp_offset: [f64; 6],
    /// Sub-package 5.
    pub kinematics: KinematicsInfo,
}

impl RobotStateRepr {
    /// Bytes of the package: 5 + 47 + 251 + 101 + 225.
    pub const LEN: usize = HEADER_LEN + 47 + 251 + 101 + 225;

    /// Writes the package (sub-packages 0, 1, 4, 5 in that order) into `out`; returns its size.
    pub fn emit(&self, out: &mut [u8]) -> Result<usize, PrimaryError> {
        let mut w = Writer::new(out);
        let all = w.open(ROBOT_STATE)?;
        let m = &self.mode;
        let at = w.open(ROBOT_MODE_DATA)?;
        w.put(&m.timestamp.to_be_bytes())?;
        for b in [
            m.real_robot_connected,
            m.real_robot_enabled,
            m.robot_power_on,
            m.emergency_stopped,
            m.protective_stopped,
            m.program_running,
            m.program_paused,
        ] {
            w.put(&[u8::from(b)])?;
        }
        w.put(&[m.robot_mode, m.control_mode])?;
        w.f64s(&[
            m.target_speed_fraction,
            m.speed_scaling,
            m.target_speed_fraction_limit,
        ])?;
        w.put(&[0])?; // reserved
        w.close(at);
        let at = w.open(JOINT_DATA)?;
        for j in &self.joints {
            w.f64s(&[j.q_actual, j.q_target, j.qd_actual])?;
            for x in [
                j.current,
                j.voltage,
                j.motor_temperature,
                j.micro_temperature,
            ] {
                w.put(&x.to_be_bytes())?;
            }
            w.put(&[j.mode])?;
        }
        w.close(at);
        let at = w.open(CARTESIAN_INFO)?;
        w.f64s(&self.tcp_pose)?;
        w.f64s(&self.tcp_offset)?;
        w.close(at);
        let k = &self.kinematics;
        let at = w.open(KINEMATICS_INFO)?;
        for c in k.checksum {
            w.put(&c.to_be_bytes())?;
        }
        w.f64s(&k.dh_theta)?;
        w.f64s(&k.dh_a)?;
        w.f64s(&k.dh_d)?;
        w.f64s(&k.dh_alpha)?;
        w.put(&k.calibration_status.to_be_bytes())?;
        w.close(at);
        w.close(all);
        Ok(w.n)
    }
}

/// The sub-packages of a robot-state payload, in order: `(type, payload)`.
/// Stops at the first sub-package whose size does not fit.
pub fn sub_packages(payload: &[u8]) -> impl Iterator<Item = (u8, &[u8])> {
    let mut rest = payload;
    core::iter::from_fn(move || {
        let p = Package::new_checked(rest).ok()?;
        let size = p.size();
        let item = (p.kind(), &rest[HEADER_LEN..size]);
        rest = &rest[size..];
        Some(item)
    })
}

impl KinematicsInfo {
    /// Reads sub-package 5's payload (220 bytes).
    pub fn parse(p: &[u8]) -> Option<Self> {
        if p.len() < 220 {
            return None;
        }
        let u = |at: usize| u32::from_be_bytes([p[at], p[at + 1], p[at + 2], p[at + 3]]);
        let f = |at: usize| {
            let mut w = [0u8; 8];
            w.copy_from_slice(&p[at..at + 8]);
            f64::from_be_bytes(w)
        };
        let v = |base: usize| core::array::from_fn(|j| f(base + 8 * j));
        Some(Self {
            checksum: core::array::from_fn(|j| u(4 * j)),
            dh_theta: v(24),
            dh_a: v(72),
            dh_d: v(120),
            dh_alpha: v(168),
            calibration_status: u(216),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_version_message_fixture() {
        let v = VersionMessage {
            timestamp: 1,
            project_name: "URControl",
            major: 5,
            minor: 11,
            bugfix: 1,
            build: 108_318,
            build_date: "04-11-2021, 10:00:00",
        };
        let mut b = [0u8; 128];
        let n = v.emit(&mut b).unwrap();
        // size (i32), 20, timestamp (u64), source -2, type 3, name length 9, "URControl", 5, 11, ...
        assert_eq!(&b[..5], &[0, 0, 0, n as u8, ROBOT_MESSAGE]);
        assert_eq!(&b[5..13], &[0, 0, 0, 0, 0, 0, 0, 1]);
        assert_eq!(&b[13..16], &[0xfe, 3, 9]);
        assert_eq!(&b[16..25], b"URControl");
        assert_eq!(&b[25..27], &[5, 11]);
        assert_eq!(&b[27..35], &[0, 0, 0, 1, 0, 1, 0xa7, 0x1e]);
        let p = Package::new_checked(&b[..n]).unwrap();
        assert_eq!(VersionMessage::parse(p.payload()), Some(v));
    }

    #[test]
    fn the_robot_state_has_the_documented_sizes_and_parses_back() {
        let s = RobotStateRepr {
            mode: RobotModeData {
                timestamp: 7,
                real_robot_connected: false,
                real_robot_enabled: true,
                robot_power_on: true,
                emergency_stopped: false,
                protective_stopped: false,
                program_running: true,
                program_paused: false,
                robot_mode: 7,
                control_mode: 0,
                target_speed_fraction: 1.0,
                speed_scaling: 1.0,
                target_speed_fraction_limit: 1.0,
            },
            joints: [JointState {
                mode: 253,
                ..JointState::default()
            }; DOF],
            tcp_pose: [0.1; 6],
            tcp_offset: [0.0; 6],
            kinematics: KinematicsInfo {
                dh_d: [0.1519, 0.0, 0.0, 0.11235, 0.08535, 0.0819],
                ..KinematicsInfo::default()
            },
        };
        let mut b = [0u8; 1024];
        let n = s.emit(&mut b).unwrap();
        assert_eq!(n, RobotStateRepr::LEN);
        let p = Package::new_checked(&b[..n]).unwrap();
        assert_eq!(p.kind(), ROBOT_STATE);
        let subs: Vec<(u8, usize)> = sub_packages(p.payload())
            .map(|(k, x)| (k, x.len()))
            .collect();
        assert_eq!(subs, vec![(0, 42), (1, 246), (4, 96), (5, 220)]);
        let (_, kin) = sub_packages(p.payload())
            .find(|(k, _)| *k == KINEMATICS_INFO)
            .unwrap();
        assert_eq!(KinematicsInfo::parse(kin), Some(s.kinematics));
        assert!(matches!(
            Package::new_checked(&b[..n - 1]),
            Err(PrimaryError::Truncated { .. })
        ));
        assert_eq!(
            Package::new_checked(&[0u8, 0, 0, 4, 16][..]),
            Err(PrimaryError::Size { size: 4 })
        );
        assert!(s.emit(&mut b[..100]).is_err());
    }
}
