//! The reverse interface: eight big-endian `i32` from the PC to the robot's
//! program (URCL's format). Word 0 is the read timeout for the *next*
//! message in ms, words 1–6 the joint targets × 1 000 000 (µrad, or µrad/s
//! in speed mode), word 7 the control mode.

use core::fmt;

use crate::msg::{DOF, MicroRad, rad_to_urad};

/// Bytes of one reverse-interface message.
pub const REVERSE_MSG_LEN: usize = 32;

/// Joint values are sent × this factor, rounded (URCL's `MULT_JOINTSTATE`).
pub const MULT_JOINT: f64 = 1_000_000.0;

/// Word 7 of a message: what the robot's program does with it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ControlMode {
    /// Stop now (`stopj`) and halt the program.
    Stopped,
    /// Not yet initialised (never sent by urplan).
    Uninit,
    /// No motion: urplan's program finishes normally.
    Idle,
    /// Words 1–6 are a joint position target for `servoj`.
    Servoj,
    /// Words 1–6 are joint speeds for `speedj` (not executed by urplan's program).
    Speedj,
    /// Trajectory forwarding on port 50003 (not done by urplan).
    Forward,
}

impl ControlMode {
    /// The value of word 7.
    pub const fn to_i32(self) -> i32 {
        match self {
            ControlMode::Stopped => -2,
            ControlMode::Uninit => -1,
            ControlMode::Idle => 0,
            ControlMode::Servoj => 1,
            ControlMode::Speedj => 2,
            ControlMode::Forward => 3,
        }
    }

    /// The mode of word 7's value, if it is one.
    pub const fn from_i32(v: i32) -> Option<Self> {
        Some(match v {
            -2 => ControlMode::Stopped,
            -1 => ControlMode::Uninit,
            0 => ControlMode::Idle,
            1 => ControlMode::Servoj,
            2 => ControlMode::Speedj,
            3 => ControlMode::Forward,
            _ => return None,
        })
    }

    /// Name as in URCL's `comm::ControlMode` (`"SERVOJ"` ...).
    pub const fn name(self) -> &'static str {
        match self {
            ControlMode::Stopped => "STOPPED",
            ControlMode::Uninit => "UNINIT",
            ControlMode::Idle => "IDLE",
            ControlMode::Servoj => "SERVOJ",
            ControlMode::Speedj => "SPEEDJ",
            ControlMode::Forward => "FORWARD",
        }
    }
}

/// One reverse-interface message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReverseMsg {
    /// The robot's read timeout for the next message, ms (word 0).
    pub timeout_ms: i32,
    /// Joint values × 10⁶, rounded: µrad (servoj) or µrad/s (speedj) (words 1–6).
    pub q: MicroRad,
    /// Control mode (word 7).
    pub mode: ControlMode,
}

/// A reverse-interface message could not be built or read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ReverseError {
    /// Fewer than 32 bytes were given; `got` is how many.
    Truncated {
        /// Bytes given.
        got: usize,
    },
    /// Word 7 (bytes 28–31) holds no known control mode.
    Mode {
        /// The word's value.
        value: i32,
    },
    /// Word 0 (bytes 0–3) is a negative timeout.
    Timeout {
        /// The word's value, ms.
        value: i32,
    },
    /// Joint `joint` (0-based; word `joint + 1`) is not finite or does not fit an `i32` × 10⁶.
    Joint {
        /// 0-based joint index.
        joint: usize,
    },
}

impl fmt::Display for ReverseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ReverseError::Truncated { got } => {
                write!(f, "reverse message: {got} bytes, need 32")
            }
            ReverseError::Mode { value } => write!(
                f,
                "reverse message bytes 28-31 (word 7, control mode): {value} is not a mode (-2..=3)"
            ),
            ReverseError::Timeout { value } => write!(
                f,
                "reverse message bytes 0-3 (word 0, timeout): {value} ms is negative"
            ),
            ReverseError::Joint { joint } => write!(
                f,
                "reverse message word {} (joint {}): not a finite value within ±2147 rad",
                joint + 1,
                joint + 1
            ),
        }
    }
}

impl core::error::Error for ReverseError {}

impl ReverseMsg {
    /// A `servoj` target from radians, rounded to the µrad.
    pub fn servoj(q: &[f32; DOF], timeout_ms: i32) -> Result<Self, ReverseError> {
        let mut w = [0i32; DOF];
        for (j, (&x, out)) in q.iter().zip(w.iter_mut()).enumerate() {
            *out = rad_to_urad(x).ok_or(ReverseError::Joint { joint: j })?;
        }
        if timeout_ms < 0 {
            return Err(ReverseError::Timeout { value: timeout_ms });
        }
        Ok(Self {
            timeout_ms,
            q: w,
            mode: ControlMode::Servoj,
        })
    }

    /// A message carrying only a mode (`STOPPED`, `IDLE`): joints hold `q`.
    pub const fn mode_only(mode: ControlMode, q: MicroRad, timeout_ms: i32) -> Self {
        Self {
            timeout_ms,
            q,
            mode,
        }
    }

    /// The 32 bytes on the wire.
    pub fn encode(&self) -> [u8; REVERSE_MSG_LEN] {
        let mut out = [0u8; REVERSE_MSG_LEN];
        out[0..4].copy_from_slice(&self.timeout_ms.to_be_bytes());
        for (j, &v) in self.q.iter().enumerate() {
            out[4 + 4 * j..8 + 4 * j].copy_from_slice(&v.to_be_bytes());
        }
        out[28..32].copy_from_slice(&self.mode.to_i32().to_be_bytes());
        out
    }

    /// Reads the first 32 bytes of `bytes` (more are ignored).
    pub fn decode(bytes: &[u8]) -> Result<Self, ReverseError> {
        let b: &[u8; REVERSE_MSG_LEN] = bytes
            .get(..REVERSE_MSG_LEN)
            .and_then(|s| s.try_into().ok())
            .ok_or(ReverseError::Truncated { got: bytes.len() })?;
        let word =
            |i: usize| i32::from_be_bytes([b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]]);
        let timeout_ms = word(0);
        if timeout_ms < 0 {
            return Err(ReverseError::Timeout { value: timeout_ms });
        }
        let mode_word = word(7);
        let mode =
            ControlMode::from_i32(mode_word).ok_or(ReverseError::Mode { value: mode_word })?;
        Ok(Self {
            timeout_ms,
            q: core::array::from_fn(|j| word(j + 1)),
            mode,
        })
    }

    /// Words 1–6 in radians (or rad/s).
    pub fn joints(&self) -> [f64; DOF] {
        self.q.map(|v| f64::from(v) / MULT_JOINT)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_are_big_endian_words_in_order() {
        let m = ReverseMsg::servoj(&[1.0, -0.5, 0.000_000_4, 0.0, 2.5, -3.0], 8).unwrap();
        let b = m.encode();
        assert_eq!(&b[0..4], &[0, 0, 0, 8]);
        assert_eq!(&b[4..8], &1_000_000i32.to_be_bytes());
        assert_eq!(&b[8..12], &(-500_000i32).to_be_bytes());
        assert_eq!(&b[12..16], &[0, 0, 0, 0]); // 0.4 µrad rounds to 0
        assert_eq!(&b[28..32], &[0, 0, 0, 1]);
        assert_eq!(ReverseMsg::decode(&b), Ok(m));
    }

    #[test]
    fn every_mode_round_trips_and_others_name_word_7() {
        for v in -2..=3 {
            let m = ControlMode::from_i32(v).unwrap();
            assert_eq!(m.to_i32(), v);
            let msg = ReverseMsg::mode_only(m, [7; 6], 200);
            assert_eq!(ReverseMsg::decode(&msg.encode()), Ok(msg));
        }
        let mut b = ReverseMsg::mode_only(ControlMode::Idle, [0; 6], 8).encode();
        b[31] = 9;
        assert_eq!(ReverseMsg::decode(&b), Err(ReverseError::Mode { value: 9 }));
        assert!(
            ReverseError::Mode { value: 9 }
                .to_string()
                .contains("bytes 28-31")
        );
    }

    #[test]
    fn short_input_negative_timeout_and_bad_joints_are_errors() {
        let b = ReverseMsg::mode_only(ControlMode::Idle, [0; 6], 8).encode();
        assert_eq!(
            ReverseMsg::decode(&b[..31]),
            Err(ReverseError::Truncated { got: 31 })
        );
        let mut n = b;
        n[0] = 0xff;
        assert!(matches!(
            ReverseMsg::decode(&n),
            Err(ReverseError::Timeout { .. })
        ));
        assert_eq!(
            ReverseMsg::servoj(&[0.0, 0.0, f32::NAN, 0.0, 0.0, 0.0], 8),
            Err(ReverseError::Joint { joint: 2 })
        );
        assert_eq!(
            ReverseMsg::servoj(&[0.0, 0.0, 0.0, 0.0, 0.0, 3000.0], 8),
            Err(ReverseError::Joint { joint: 5 })
        );
    }
}
