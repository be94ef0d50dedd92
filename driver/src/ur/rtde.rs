//! RTDE (Real-Time Data Exchange, protocol version 2) packets, both
//! directions, as UR's RTDE guide describes them.
//!
//! Every packet is `u16` size (big-endian, header included) ‖ `u8` type ‖
//! payload. A request and its reply share the type byte, so decoding needs
//! to know who sent the packet ([`Origin`]). Data packages are decoded by a
//! [`Recipe`]: the fields the client asked for, each with the type UR's
//! guide gives its standard name.

use core::fmt;

use crate::msg::DOF;

/// Bytes of the header: `u16` size, `u8` type.
pub const HEADER_LEN: usize = 3;
/// Largest packet urplan builds or accepts, bytes (a data package of all
/// [`Field`]s is 343 bytes; setup replies of 16 names fit easily).
pub const MAX_PACKET: usize = 4096;
/// Most fields of one output recipe.
pub const MAX_FIELDS: usize = 16;
/// The protocol version urplan speaks.
pub const PROTOCOL_VERSION: u16 = 2;
/// The type name a setup reply gives for a field name the robot does not know.
pub const NOT_FOUND: &str = "NOT_FOUND";

/// Packet type bytes (byte 2 of every packet).
pub mod kind {
    /// `V`: request protocol version / its reply.
    pub const REQUEST_PROTOCOL_VERSION: u8 = b'V';
    /// `v`: get controller version / its reply.
    pub const GET_URCONTROL_VERSION: u8 = b'v';
    /// `M`: text message.
    pub const TEXT_MESSAGE: u8 = b'M';
    /// `U`: data package.
    pub const DATA_PACKAGE: u8 = b'U';
    /// `O`: set up outputs / its reply.
    pub const SETUP_OUTPUTS: u8 = b'O';
    /// `I`: set up inputs / its reply.
    pub const SETUP_INPUTS: u8 = b'I';
    /// `S`: start / its reply.
    pub const START: u8 = b'S';
    /// `P`: pause / its reply.
    pub const PAUSE: u8 = b'P';
}

/// Who sent a packet: requests and replies share their type byte.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Origin {
    /// The PC (RTDE client).
    Client,
    /// The controller (RTDE server).
    Robot,
}

/// An RTDE data type, by the name the setup reply gives it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum FieldType {
    /// `BOOL`, 1 byte.
    Bool,
    /// `UINT8`, 1 byte.
    Uint8,
    /// `UINT32`, 4 bytes.
    Uint32,
    /// `UINT64`, 8 bytes.
    Uint64,
    /// `INT32`, 4 bytes.
    Int32,
    /// `DOUBLE`, 8 bytes.
    Double,
    /// `VECTOR3D`, 3 × `f64`.
    Vector3d,
    /// `VECTOR6D`, 6 × `f64`.
    Vector6d,
    /// `VECTOR6INT32`, 6 × `i32`.
    Vector6Int32,
    /// `VECTOR6UINT32`, 6 × `u32`.
    Vector6Uint32,
}

impl FieldType {
    const ALL: [FieldType; 10] = [
        FieldType::Bool,
        FieldType::Uint8,
        FieldType::Uint32,
        FieldType::Uint64,
        FieldType::Int32,
        FieldType::Double,
        FieldType::Vector3d,
        FieldType::Vector6d,
        FieldType::Vector6Int32,
        FieldType::Vector6Uint32,
    ];

    /// The name in setup replies, e.g. `"VECTOR6D"`.
    pub const fn name(self) -> &'static str {
        match self {
            FieldType::Bool => "BOOL",
            FieldType::Uint8 => "UINT8",
            FieldType::Uint32 => "UINT32",
            FieldType::Uint64 => "UINT64",
            FieldType::Int32 => "INT32",
            FieldType::Double => "DOUBLE",
            FieldType::Vector3d => "VECTOR3D",
            FieldType::Vector6d => "VECTOR6D",
            FieldType::Vector6Int32 => "VECTOR6INT32",
            FieldType::Vector6Uint32 => "VECTOR6UINT32",
        }
    }

    /// Bytes in a data package.
    pub const fn size(self) -> usize {
        match self {
            FieldType::Bool | FieldType::Uint8 => 1,
            FieldType::Uint32 | FieldType::Int32 => 4,
            FieldType::Uint64 | FieldType::Double => 8,
            FieldType::Vector3d => 24,
            FieldType::Vector6d => 48,
            FieldType::Vector6Int32 | FieldType::Vector6Uint32 => 24,
        }
    }

    /// The type named `s`, if any.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == s)
    }
}

/// The output fields urplan knows, with their types from UR's RTDE guide.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Field {
    /// `timestamp`, DOUBLE: seconds since the controller started.
    Timestamp,
    /// `actual_q`, VECTOR6D: measured joint positions, rad.
    ActualQ,
    /// `actual_qd`, VECTOR6D: measured joint speeds, rad/s.
    ActualQd,
    /// `target_q`, VECTOR6D: the controller's joint position targets, rad.
    TargetQ,
    /// `target_qd`, VECTOR6D: the controller's joint speed targets, rad/s.
    TargetQd,
    /// `actual_TCP_pose`, VECTOR6D: tool pose (x, y, z, rx, ry, rz), m and rad.
    ActualTcpPose,
    /// `robot_mode`, INT32 (7 = RUNNING).
    RobotMode,
    /// `safety_mode`, INT32 (1 = NORMAL, 3 = PROTECTIVE_STOP).
    SafetyMode,
    /// `runtime_state`, UINT32 (1 = STOPPED, 2 = PLAYING).
    RuntimeState,
    /// `speed_scaling`, DOUBLE: the speed slider × scaling, 0..1.
    SpeedScaling,
}

impl Field {
    /// Every field urplan knows.
    pub const ALL: [Field; 10] = [
        Field::Timestamp,
        Field::ActualQ,
        Field::ActualQd,
        Field::TargetQ,
        Field::TargetQd,
        Field::ActualTcpPose,
        Field::RobotMode,
        Field::SafetyMode,
        Field::RuntimeState,
        Field::SpeedScaling,
    ];

    /// The fields `urplan ur state` and `ur run` subscribe to, in this order.
    pub const STATE: [Field; 7] = [
        Field::Timestamp,
        Field::ActualQ,
        Field::ActualQd,
        Field::TargetQ,
        Field::RobotMode,
        Field::SafetyMode,
        Field::RuntimeState,
    ];

    /// The name in setup requests, e.g. `"actual_q"`.
    pub const fn name(self) -> &'static str {
        match self {
            Field::Timestamp => "timestamp",
            Field::ActualQ => "actual_q",
            Field::ActualQd => "actual_qd",
            Field::TargetQ => "target_q",
            Field::TargetQd => "target_qd",
            Field::ActualTcpPose => "actual_TCP_pose",
            Field::RobotMode => "robot_mode",
            Field::SafetyMode => "safety_mode",
            Field::RuntimeState => "runtime_state",
            Field::SpeedScaling => "speed_scaling",
        }
    }

    /// Its type, as UR's RTDE guide lists it.
    pub const fn ty(self) -> FieldType {
        match self {
            Field::Timestamp | Field::SpeedScaling => FieldType::Double,
            Field::ActualQ
            | Field::ActualQd
            | Field::TargetQ
            | Field::TargetQd
            | Field::ActualTcpPose => FieldType::Vector6d,
            Field::RobotMode | Field::SafetyMode => FieldType::Int32,
            Field::RuntimeState => FieldType::Uint32,
        }
    }

    /// The field named `s`, if urplan knows it.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == s)
    }
}

/// An RTDE packet could not be built or read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum RtdeError {
    /// Fewer bytes than the packet needs: `need` bytes, `got` given.
    Truncated {
        /// Bytes needed.
        need: usize,
        /// Bytes given.
        got: usize,
    },
    /// Bytes 0–1 (size) hold `size`: below the 3-byte header or above [`MAX_PACKET`].
    Size {
        /// The size field's value.
        size: u16,
    },
    /// Byte 2 (type) is not a packet type.
    UnknownType {
        /// The type byte.
        byte: u8,
    },
    /// A packet of type `kind` has `got` payload bytes where it needs `expected`.
    PayloadLength {
        /// The type byte.
        kind: u8,
        /// Payload bytes expected (exactly, or at least for variable packets).
        expected: usize,
        /// Payload bytes found.
        got: usize,
    },
    /// The text starting at byte `offset` is not UTF-8.
    NotUtf8 {
        /// Byte offset in the packet.
        offset: usize,
    },
    /// A text does not fit its `u8` length (text messages: 255 bytes).
    TextTooLong {
        /// Its length, bytes.
        len: usize,
    },
    /// The setup reply lists `NOT_FOUND` for field `index` (0-based) of the request.
    NotFound {
        /// 0-based index in the requested list.
        index: usize,
    },
    /// The setup reply gives field `index` a type that is not its standard one (or no known type).
    TypeMismatch {
        /// 0-based index in the requested list.
        index: usize,
        /// The type the field must have.
        expected: FieldType,
    },
    /// The setup reply lists `got` types for `expected` requested names.
    FieldCount {
        /// Names requested.
        expected: usize,
        /// Types in the reply.
        got: usize,
    },
    /// More than [`MAX_FIELDS`] fields in one recipe.
    TooManyFields,
    /// A field name in a setup request is empty or has a comma.
    BadName {
        /// 0-based index of the name.
        index: usize,
    },
    /// A data package (byte 3) carries recipe `got`, not the subscribed `expected`.
    Recipe {
        /// The recipe id subscribed.
        expected: u8,
        /// The recipe id in the package.
        got: u8,
    },
    /// The robot refused the request of type `kind` (its reply's accepted byte is 0).
    Refused {
        /// The type byte.
        kind: u8,
    },
    /// The output buffer is too small: `need` bytes.
    BufferTooSmall {
        /// Bytes needed.
        need: usize,
    },
}

impl fmt::Display for RtdeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            RtdeError::Truncated { need, got } => {
                write!(f, "RTDE packet truncated: {got} bytes of {need}")
            }
            RtdeError::Size { size } => write!(
                f,
                "RTDE bytes 0-1 (size): {size} is outside [3, {MAX_PACKET}]"
            ),
            RtdeError::UnknownType { byte } => {
                write!(f, "RTDE byte 2 (type): 0x{byte:02x} is no packet type")
            }
            RtdeError::PayloadLength {
                kind,
                expected,
                got,
            } => write!(
                f,
                "RTDE packet '{}': payload of {got} bytes, expected {expected}",
                kind as char
            ),
            RtdeError::NotUtf8 { offset } => {
                write!(f, "RTDE text at byte {offset} is not UTF-8")
            }
            RtdeError::TextTooLong { len } => {
                write!(f, "RTDE text of {len} bytes does not fit its u8 length")
            }
            RtdeError::NotFound { index } => write!(
                f,
                "RTDE setup reply: field {} of the request is NOT_FOUND",
                index + 1
            ),
            RtdeError::TypeMismatch { index, expected } => write!(
                f,
                "RTDE setup reply: field {} should be {}",
                index + 1,
                expected.name()
            ),
            RtdeError::FieldCount { expected, got } => {
                write!(f, "RTDE setup reply lists {got} types for {expected} names")
            }
            RtdeError::TooManyFields => write!(f, "more than {MAX_FIELDS} RTDE fields"),
            RtdeError::BadName { index } => {
                write!(f, "RTDE field name {} is empty or has a comma", index + 1)
            }
            RtdeError::Recipe { expected, got } => write!(
                f,
                "RTDE data package byte 3 (recipe id): {got}, subscribed {expected}"
            ),
            RtdeError::Refused { kind } => {
                write!(f, "the robot refused the RTDE request '{}'", kind as char)
            }
            RtdeError::BufferTooSmall { need } => {
                write!(f, "RTDE output buffer too small: need {need} bytes")
            }
        }
    }
}

impl core::error::Error for RtdeError {}

/// One decoded packet; texts and data payloads borrow the input.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Packet<'a> {
    /// Client: request protocol `version` (`u16`).
    RequestProtocolVersion {
        /// The version asked for.
        version: u16,
    },
    /// Robot: whether the version was accepted (`u8`).
    ProtocolVersionReply {
        /// Accepted.
        accepted: bool,
    },
    /// Client: ask for the controller version (no payload).
    GetControllerVersion,
    /// Robot: the controller version, 4 × `u32`.
    ControllerVersion {
        /// Major version (3 CB3, 5 e-Series).
        major: u32,
        /// Minor version.
        minor: u32,
        /// Bug-fix version.
        bugfix: u32,
        /// Build number.
        build: u32,
    },
    /// Client: subscribe to outputs: `f64` frequency (Hz) ‖ comma-separated names.
    SetupOutputs {
        /// Hz.
        frequency: f64,
        /// Comma-separated field names.
        names: &'a str,
    },
    /// Robot: `u8` recipe id ‖ comma-separated types (`NOT_FOUND` for unknown names).
    SetupOutputsReply {
        /// Recipe id (0: refused).
        recipe: u8,
        /// Comma-separated type names.
        types: &'a str,
    },
    /// Client: set up inputs: comma-separated names.
    SetupInputs {
        /// Comma-separated field names.
        names: &'a str,
    },
    /// Robot: `u8` recipe id ‖ comma-separated types (`IN_USE`, `NOT_FOUND` possible).
    SetupInputsReply {
        /// Recipe id (0: refused).
        recipe: u8,
        /// Comma-separated type names.
        types: &'a str,
    },
    /// Client: start streaming (no payload).
    Start,
    /// Robot: whether streaming started (`u8`).
    StartReply {
        /// Accepted.
        accepted: bool,
    },
    /// Client: pause streaming (no payload).
    Pause,
    /// Robot: whether streaming paused (`u8`).
    PauseReply {
        /// Accepted.
        accepted: bool,
    },
    /// Data package: `u8` recipe id ‖ the recipe's fields, big-endian.
    DataPackage {
        /// Recipe id.
        recipe: u8,
        /// The field bytes after the recipe id.
        data: &'a [u8],
    },
    /// Text message: `u8` length ‖ message ‖ `u8` length ‖ source ‖ `u8` level.
    TextMessage {
        /// The message.
        message: &'a str,
        /// Its source.
        source: &'a str,
        /// 0 exception, 1 error, 2 warning, 3 info.
        level: u8,
    },
}

/// The size of the packet whose first three bytes are `header`: bytes 0–1, checked.
pub fn packet_size(header: &[u8]) -> Result<usize, RtdeError> {
    let (a, b, t) = match header {
        [a, b, t, ..] => (*a, *b, *t),
        _ => {
            return Err(RtdeError::Truncated {
                need: HEADER_LEN,
                got: header.len(),
            });
        }
    };
    let size = u16::from_be_bytes([a, b]);
    if usize::from(size) < HEADER_LEN || usize::from(size) > MAX_PACKET {
        return Err(RtdeError::Size { size });
    }
    if !matches!(t, b'V' | b'v' | b'M' | b'U' | b'O' | b'I' | b'S' | b'P') {
        return Err(RtdeError::UnknownType { byte: t });
    }
    Ok(usize::from(size))
}

fn text(bytes: &[u8], offset: usize) -> Result<&str, RtdeError> {
    core::str::from_utf8(bytes).map_err(|_| RtdeError::NotUtf8 { offset })
}

fn exact(kind: u8, p: &[u8], n: usize) -> Result<(), RtdeError> {
    if p.len() == n {
        Ok(())
    } else {
        Err(RtdeError::PayloadLength {
            kind,
            expected: n,
            got: p.len(),
        })
    }
}

fn be_u32(p: &[u8], at: usize) -> u32 {
    let mut w = [0u8; 4];
    w.copy_from_slice(&p[at..at + 4]);
    u32::from_be_bytes(w)
}

impl<'a> Packet<'a> {
    /// Decodes one whole packet (`bytes` may be longer: the size field says
    /// where it ends) sent by `from`.
    pub fn decode(bytes: &'a [u8], from: Origin) -> Result<Self, RtdeError> {
        let size = packet_size(bytes)?;
        let all = bytes.get(..size).ok_or(RtdeError::Truncated {
            need: size,
            got: bytes.len(),
        })?;
        let k = all[2];
        let p = &all[HEADER_LEN..];
        let at_least = |n: usize| {
            if p.len() >= n {
                Ok(())
            } else {
                Err(RtdeError::PayloadLength {
                    kind: k,
                    expected: n,
                    got: p.len(),
                })
            }
        };
        Ok(match (k, from) {
            (kind::REQUEST_PROTOCOL_VERSION, Origin::Client) => {
                exact(k, p, 2)?;
                Packet::RequestProtocolVersion {
                    version: u16::from_be_bytes([p[0], p[1]]),
                }
            }
            (kind::REQUEST_PROTOCOL_VERSION, Origin::Robot) => {
                exact(k, p, 1)?;
                Packet::ProtocolVersionReply {
                    accepted: p[0] != 0,
                }
            }
            (kind::GET_URCONTROL_VERSION, Origin::Client) => {
                exact(k, p, 0)?;
                Packet::GetControllerVersion
            }
            (kind::GET_URCONTROL_VERSION, Origin::Robot) => {
                exact(k, p, 16)?;
                Packet::ControllerVersion {
                    major: be_u32(p, 0),
                    minor: be_u32(p, 4),
                    bugfix: be_u32(p, 8),
                    build: be_u32(p, 12),
                }
            }
            (kind::SETUP_OUTPUTS, Origin::Client) => {
                at_least(8)?;
                let mut f = [0u8; 8];
                f.copy_from_slice(&p[..8]);
                Packet::SetupOutputs {
                    frequency: f64::from_be_bytes(f),
                    names: text(&p[8..], 11)?,
                }
            }
            (kind::SETUP_OUTPUTS, Origin::Robot) => {
                at_least(1)?;
                Packet::SetupOutputsReply {
                    recipe: p[0],
                    types: text(&p[1..], 4)?,
                }
            }
            (kind::SETUP_INPUTS, Origin::Client) => Packet::SetupInputs { names: text(p, 3)? },
            (kind::SETUP_INPUTS, Origin::Robot) => {
                at_least(1)?;
                Packet::SetupInputsReply {
                    recipe: p[0],
                    types: text(&p[1..], 4)?,
                }
            }
            (kind::START, Origin::Client) => {
                exact(k, p, 0)?;
                Packet::Start
            }
            (kind::START, Origin::Robot) => {
                exact(k, p, 1)?;
                Packet::StartReply {
                    accepted: p[0] != 0,
                }
            }
            (kind::PAUSE, Origin::Client) => {
                exact(k, p, 0)?;
                Packet::Pause
            }
            (kind::PAUSE, Origin::Robot) => {
                exact(k, p, 1)?;
                Packet::PauseReply {
                    accepted: p[0] != 0,
                }
            }
            (kind::DATA_PACKAGE, _) => {
                at_least(1)?;
                Packet::DataPackage {
                    recipe: p[0],
                    data: &p[1..],
                }
            }
            (kind::TEXT_MESSAGE, _) => {
                at_least(1)?;
                let ml = usize::from(p[0]);
                at_least(1 + ml + 1)?;
                let message = text(&p[1..1 + ml], 4)?;
                let sl = usize::from(p[1 + ml]);
                exact(k, p, 1 + ml + 1 + sl + 1)?;
                let source = text(&p[2 + ml..2 + ml + sl], 5 + ml)?;
                Packet::TextMessage {
                    message,
                    source,
                    level: p[2 + ml + sl],
                }
            }
            (byte, _) => return Err(RtdeError::UnknownType { byte }),
        })
    }

    /// Writes the packet into `out`; returns its size.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, RtdeError> {
        let mut w = Writer::new(out);
        match *self {
            Packet::RequestProtocolVersion { version } => {
                w.start(kind::REQUEST_PROTOCOL_VERSION)?;
                w.put(&version.to_be_bytes())?;
            }
            Packet::ProtocolVersionReply { accepted } => {
                w.start(kind::REQUEST_PROTOCOL_VERSION)?;
                w.put(&[u8::from(accepted)])?;
            }
            Packet::GetControllerVersion => w.start(kind::GET_URCONTROL_VERSION)?,
            Packet::ControllerVersion {
                major,
                minor,
                bugfix,
                build,
            } => {
                w.start(kind::GET_URCONTROL_VERSION)?;
                for v in [major, minor, bugfix, build] {
                    w.put(&v.to_be_bytes())?;
                }
            }
            Packet::SetupOutputs { frequency, names } => {
                w.start(kind::SETUP_OUTPUTS)?;
                w.put(&frequency.to_be_bytes())?;
                w.put(names.as_bytes())?;
            }
            Packet::SetupOutputsReply { recipe, types } => {
                w.start(kind::SETUP_OUTPUTS)?;
                w.put(&[recipe])?;
                w.put(types.as_bytes())?;
            }
            Packet::SetupInputs { names } => {
                w.start(kind::SETUP_INPUTS)?;
                w.put(names.as_bytes())?;
            }
            Packet::SetupInputsReply { recipe, types } => {
                w.start(kind::SETUP_INPUTS)?;
                w.put(&[recipe])?;
                w.put(types.as_bytes())?;
            }
            Packet::Start => w.start(kind::START)?,
            Packet::StartReply { accepted } => {
                w.start(kind::START)?;
                w.put(&[u8::from(accepted)])?;
            }
            Packet::Pause => w.start(kind::PAUSE)?,
            Packet::PauseReply { accepted } => {
                w.start(kind::PAUSE)?;
                w.put(&[u8::from(accepted)])?;
            }
            Packet::DataPackage { recipe, data } => {
                w.start(kind::DATA_PACKAGE)?;
                w.put(&[recipe])?;
                w.put(data)?;
            }
            Packet::TextMessage {
                message,
                source,
                level,
            } => {
                w.start(kind::TEXT_MESSAGE)?;
                for t in [message, source] {
                    let n = u8::try_from(t.len())
                        .map_err(|_| RtdeError::TextTooLong { len: t.len() })?;
                    w.put(&[n])?;
                    w.put(t.as_bytes())?;
                }
                w.put(&[level])?;
            }
        }
        w.finish()
    }
}

/// Builds a packet in a caller's buffer, filling in the size at the end.
struct Writer<'b> {
    buf: &'b mut [u8],
    n: usize,
}

impl<'b> Writer<'b> {
    fn new(buf: &'b mut [u8]) -> Self {
        Self { buf, n: 0 }
    }
    fn put(&mut self, b: &[u8]) -> Result<(), RtdeError> {
        let end = self.n + b.len();
        let dst = self
            .buf
            .get_mut(self.n..end)
            .ok_or(RtdeError::BufferTooSmall { need: end })?;
        dst.copy_from_slice(b);
        self.n = end;
        Ok(())
    }
    fn start(&mut self, kind: u8) -> Result<(), RtdeError> {
        self.put(&[0, 0, kind])
    }
    fn finish(self) -> Result<usize, RtdeError> {
        let size = u16::try_from(self.n)
            .ok()
            .filter(|&s| usize::from(s) <= MAX_PACKET)
            .ok_or(RtdeError::Size { size: u16::MAX })?;
        self.buf[..2].copy_from_slice(&size.to_be_bytes());
        Ok(self.n)
    }
}

/// Writes the comma-separated names of `fields` into `out`; returns them.
pub fn names_csv<'o>(fields: &[Field], out: &'o mut [u8]) -> Result<&'o str, RtdeError> {
    join(fields.iter().map(|f| f.name()), out)
}

/// Writes the comma-separated type names of a setup reply (`None`: `NOT_FOUND`).
pub fn types_csv<'o>(types: &[Option<FieldType>], out: &'o mut [u8]) -> Result<&'o str, RtdeError> {
    join(types.iter().map(|t| t.map_or(NOT_FOUND, |t| t.name())), out)
}

fn join<'o, 'n>(
    items: impl Iterator<Item = &'n str>,
    out: &'o mut [u8],
) -> Result<&'o str, RtdeError> {
    let mut n = 0;
    for (i, s) in items.enumerate() {
        let sep = usize::from(i > 0);
        let end = n + sep + s.len();
        let dst = out
            .get_mut(n..end)
            .ok_or(RtdeError::BufferTooSmall { need: end })?;
        if sep == 1 {
            dst[0] = b',';
        }
        dst[sep..].copy_from_slice(s.as_bytes());
        n = end;
    }
    // Only whole `str`s were copied, so this cannot fail; map it anyway.
    core::str::from_utf8(&out[..n]).map_err(|_| RtdeError::NotUtf8 { offset: 0 })
}

/// An output subscription: its id and fields, in the order of a data package.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Recipe {
    /// Recipe id the robot gave.
    pub id: u8,
    /// The fields, in order.
    pub fields: heapless::Vec<Field, MAX_FIELDS>,
}

impl Recipe {
    /// Checks the robot's setup reply against the `requested` fields: one
    /// type per name, none `NOT_FOUND`, each the standard type; recipe 0 is
    /// a refusal.
    pub fn from_reply(recipe: u8, types: &str, requested: &[Field]) -> Result<Self, RtdeError> {
        if recipe == 0 {
            return Err(RtdeError::Refused {
                kind: kind::SETUP_OUTPUTS,
            });
        }
        let got = types.split(',').count();
        if got != requested.len() {
            return Err(RtdeError::FieldCount {
                expected: requested.len(),
                got,
            });
        }
        let mut fields = heapless::Vec::new();
        for (index, (t, f)) in types.split(',').zip(requested).enumerate() {
            if t == NOT_FOUND {
                return Err(RtdeError::NotFound { index });
            }
            if FieldType::from_name(t) != Some(f.ty()) {
                return Err(RtdeError::TypeMismatch {
                    index,
                    expected: f.ty(),
                });
            }
            fields.push(*f).map_err(|_| RtdeError::TooManyFields)?;
        }
        Ok(Self { id: recipe, fields })
    }

    /// Bytes of a data package's fields (after the recipe id).
    pub fn data_len(&self) -> usize {
        self.fields.iter().map(|f| f.ty().size()).sum()
    }
}

/// The robot's state as urplan reads it. Fields a recipe does not carry keep their value.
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

/// `robot_mode` RUNNING.
pub const ROBOT_MODE_RUNNING: i32 = 7;
/// `safety_mode` NORMAL.
pub const SAFETY_MODE_NORMAL: i32 = 1;
/// `safety_mode` PROTECTIVE_STOP.
pub const SAFETY_MODE_PROTECTIVE_STOP: i32 = 3;
/// `runtime_state` STOPPED.
pub const RUNTIME_STOPPED: u32 = 1;
/// `runtime_state` PLAYING.
pub const RUNTIME_PLAYING: u32 = 2;

fn f64_at(d: &[u8], at: usize) -> f64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&d[at..at + 8]);
    f64::from_be_bytes(w)
}

fn vec6_at(d: &[u8], at: usize) -> [f64; DOF] {
    core::array::from_fn(|j| f64_at(d, at + 8 * j))
}

impl RobotState {
    /// Updates the fields of `recipe` from a data package's `recipe_id` and bytes.
    pub fn update(&mut self, recipe: &Recipe, recipe_id: u8, data: &[u8]) -> Result<(), RtdeError> {
        if recipe_id != recipe.id {
            return Err(RtdeError::Recipe {
                expected: recipe.id,
                got: recipe_id,
            });
        }
        let need = recipe.data_len();
        if data.len() != need {
            return Err(RtdeError::PayloadLength {
                kind: kind::DATA_PACKAGE,
                expected: need + 1,
                got: data.len() + 1,
            });
        }
        let mut at = 0;
        for f in &recipe.fields {
            match f {
                Field::Timestamp => self.timestamp = f64_at(data, at),
                Field::SpeedScaling => self.speed_scaling = f64_at(data, at),
                Field::ActualQ => self.actual_q = vec6_at(data, at),
                Field::ActualQd => self.actual_qd = vec6_at(data, at),
                Field::TargetQ => self.target_q = vec6_at(data, at),
                Field::TargetQd => self.target_qd = vec6_at(data, at),
                Field::ActualTcpPose => self.actual_tcp_pose = vec6_at(data, at),
                Field::RobotMode => self.robot_mode = be_u32(data, at) as i32,
                Field::SafetyMode => self.safety_mode = be_u32(data, at) as i32,
                Field::RuntimeState => self.runtime_state = be_u32(data, at),
            }
            at += f.ty().size();
        }
        Ok(())
    }

    /// Writes a whole data package of `recipe` into `out`; returns its size.
    pub fn encode(&self, recipe: &Recipe, out: &mut [u8]) -> Result<usize, RtdeError> {
        let mut w = Writer::new(out);
        w.start(kind::DATA_PACKAGE)?;
        w.put(&[recipe.id])?;
        for f in &recipe.fields {
            match f {
                Field::Timestamp => w.put(&self.timestamp.to_be_bytes())?,
                Field::SpeedScaling => w.put(&self.speed_scaling.to_be_bytes())?,
                Field::ActualQ
                | Field::ActualQd
                | Field::TargetQ
                | Field::TargetQd
                | Field::ActualTcpPose => {
                    let v = match f {
                        Field::ActualQ => &self.actual_q,
                        Field::ActualQd => &self.actual_qd,
                        Field::TargetQ => &self.target_q,
                        Field::TargetQd => &self.target_qd,
                        _ => &self.actual_tcp_pose,
                    };
                    for x in v {
                        w.put(&x.to_be_bytes())?;
                    }
                }
                Field::RobotMode => w.put(&self.robot_mode.to_be_bytes())?,
                Field::SafetyMode => w.put(&self.safety_mode.to_be_bytes())?,
                Field::RuntimeState => w.put(&self.runtime_state.to_be_bytes())?,
            }
        }
        w.finish()
    }
}

/// Reassembles packets from a TCP byte stream in a fixed buffer of `N` bytes.
///
/// [`push`](Self::push) bytes in; while [`ready`](Self::ready) returns a
/// size, [`packet`](Self::packet) is one whole packet and
/// [`consume`](Self::consume) drops it. A bad size or type byte is an error
/// and clears the buffer: RTDE has no resynchronisation, so the caller
/// should close the connection.
#[derive(Clone, Debug)]
pub struct RtdeFramer<const N: usize> {
    buf: [u8; N],
    len: usize,
}

impl<const N: usize> Default for RtdeFramer<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> RtdeFramer<N> {
    const FITS: () = assert!(N >= HEADER_LEN, "RtdeFramer needs at least 3 bytes");

    /// An empty framer.
    pub const fn new() -> Self {
        let () = Self::FITS;
        Self {
            buf: [0; N],
            len: 0,
        }
    }

    /// Copies as many of `bytes` as fit; returns how many.
    pub fn push(&mut self, bytes: &[u8]) -> usize {
        let n = bytes.len().min(N - self.len);
        self.buf[self.len..self.len + n].copy_from_slice(&bytes[..n]);
        self.len += n;
        n
    }

    /// The size of the whole packet at the front, once all of it is here.
    pub fn ready(&mut self) -> Result<Option<usize>, RtdeError> {
        if self.len < HEADER_LEN {
            return Ok(None);
        }
        match packet_size(&self.buf[..self.len]) {
            Ok(size) if size > N => {
                self.len = 0;
                Err(RtdeError::BufferTooSmall { need: size })
            }
            Ok(size) => Ok((self.len >= size).then_some(size)),
            Err(e) => {
                self.len = 0;
                Err(e)
            }
        }
    }

    /// The bytes at the front (one whole packet after [`ready`](Self::ready) gave its size).
    pub fn packet(&self) -> &[u8] {
        &self.buf[..self.len]
    }

    /// Drops the first `size` bytes.
    pub fn consume(&mut self, size: usize) {
        let size = size.min(self.len);
        self.buf.copy_within(size..self.len, 0);
        self.len -= size;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(p: Packet<'_>, from: Origin) {
        let mut b = [0u8; 512];
        let n = p.encode(&mut b).unwrap();
        assert_eq!(usize::from(u16::from_be_bytes([b[0], b[1]])), n);
        assert_eq!(Packet::decode(&b[..n], from), Ok(p));
        // Every strict prefix is an error, never a panic.
        for k in 0..n {
            assert!(
                Packet::decode(&b[..k], from).is_err(),
                "prefix {k} of {p:?}"
            );
        }
    }

    #[test]
    fn every_packet_round_trips_and_every_prefix_fails() {
        use Origin::*;
        round_trip(Packet::RequestProtocolVersion { version: 2 }, Client);
        round_trip(Packet::ProtocolVersionReply { accepted: true }, Robot);
        round_trip(Packet::GetControllerVersion, Client);
        round_trip(
            Packet::ControllerVersion {
                major: 5,
                minor: 11,
                bugfix: 0,
                build: 108_249,
            },
            Robot,
        );
        round_trip(
            Packet::SetupOutputs {
                frequency: 500.0,
                names: "timestamp,actual_q",
            },
            Client,
        );
        round_trip(
            Packet::SetupOutputsReply {
                recipe: 1,
                types: "DOUBLE,VECTOR6D",
            },
            Robot,
        );
        round_trip(
            Packet::SetupInputs {
                names: "speed_slider_mask",
            },
            Client,
        );
        round_trip(
            Packet::SetupInputsReply {
                recipe: 2,
                types: "UINT32",
            },
            Robot,
        );
        round_trip(Packet::Start, Client);
        round_trip(Packet::StartReply { accepted: true }, Robot);
        round_trip(Packet::Pause, Client);
        round_trip(Packet::PauseReply { accepted: false }, Robot);
        round_trip(
            Packet::DataPackage {
                recipe: 1,
                data: &[1, 2, 3],
            },
            Robot,
        );
        round_trip(
            Packet::TextMessage {
                message: "joint 3 speed",
                source: "urplan",
                level: 1,
            },
            Robot,
        );
    }

    #[test]
    fn request_bytes_are_as_the_guide_says() {
        let mut b = [0u8; 64];
        let n = Packet::RequestProtocolVersion { version: 2 }
            .encode(&mut b)
            .unwrap();
        assert_eq!(&b[..n], &[0, 5, b'V', 0, 2]);
        let n = Packet::Start.encode(&mut b).unwrap();
        assert_eq!(&b[..n], &[0, 3, b'S']);
        let mut names = [0u8; 128];
        let csv = names_csv(&Field::STATE, &mut names).unwrap();
        assert_eq!(
            csv,
            "timestamp,actual_q,actual_qd,target_q,robot_mode,safety_mode,runtime_state"
        );
        let n = Packet::SetupOutputs {
            frequency: 125.0,
            names: csv,
        }
        .encode(&mut b)
        .unwrap_err();
        assert_eq!(
            n,
            RtdeError::BufferTooSmall {
                need: 11 + csv.len()
            }
        );
    }

    #[test]
    fn a_state_package_round_trips_and_has_the_documented_size() {
        let mut t = [0u8; 256];
        let types = types_csv(&Field::STATE.map(|f| Some(f.ty())), &mut t).unwrap();
        let recipe = Recipe::from_reply(1, types, &Field::STATE).unwrap();
        // 8 + 3·48 + 3·4 = 164 bytes of fields, + 3 header + 1 recipe id.
        assert_eq!(recipe.data_len(), 164);
        let s = RobotState {
            timestamp: 12.5,
            actual_q: [0.1, -0.2, 0.3, -0.4, 0.5, -0.6],
            actual_qd: [1.0; 6],
            target_q: [0.7; 6],
            robot_mode: ROBOT_MODE_RUNNING,
            safety_mode: SAFETY_MODE_PROTECTIVE_STOP,
            runtime_state: RUNTIME_PLAYING,
            ..RobotState::default()
        };
        let mut b = [0u8; MAX_PACKET];
        let n = s.encode(&recipe, &mut b).unwrap();
        assert_eq!(n, 168);
        let Packet::DataPackage { recipe: id, data } =
            Packet::decode(&b[..n], Origin::Robot).unwrap()
        else {
            panic!("not a data package")
        };
        let mut got = RobotState::default();
        got.update(&recipe, id, data).unwrap();
        assert_eq!(got, s);
        assert_eq!(
            got.update(&recipe, 2, data),
            Err(RtdeError::Recipe {
                expected: 1,
                got: 2
            })
        );
        assert!(matches!(
            got.update(&recipe, 1, &data[..data.len() - 1]),
            Err(RtdeError::PayloadLength { .. })
        ));
    }

    #[test]
    fn setup_replies_name_the_bad_field() {
        let req = [Field::Timestamp, Field::ActualQ, Field::RobotMode];
        assert_eq!(
            Recipe::from_reply(1, "DOUBLE,NOT_FOUND,INT32", &req),
            Err(RtdeError::NotFound { index: 1 })
        );
        assert_eq!(
            Recipe::from_reply(1, "DOUBLE,VECTOR6D,UINT32", &req),
            Err(RtdeError::TypeMismatch {
                index: 2,
                expected: FieldType::Int32
            })
        );
        assert_eq!(
            Recipe::from_reply(1, "DOUBLE,VECTOR6D", &req),
            Err(RtdeError::FieldCount {
                expected: 3,
                got: 2
            })
        );
        assert!(matches!(
            Recipe::from_reply(0, "DOUBLE,VECTOR6D,INT32", &req),
            Err(RtdeError::Refused { .. })
        ));
    }

    #[test]
    fn garbage_headers_name_the_byte() {
        assert_eq!(
            Packet::decode(&[0, 2, b'V'], Origin::Robot),
            Err(RtdeError::Size { size: 2 })
        );
        assert_eq!(
            Packet::decode(&[0, 3, b'x'], Origin::Robot),
            Err(RtdeError::UnknownType { byte: b'x' })
        );
        assert_eq!(
            Packet::decode(&[0, 4, b'S', 1, 9], Origin::Robot),
            Ok(Packet::StartReply { accepted: true })
        );
        assert!(matches!(
            Packet::decode(&[0, 5, b'M', 9, 0], Origin::Robot),
            Err(RtdeError::PayloadLength { .. })
        ));
        assert_eq!(
            Packet::decode(&[0, 7, b'O', 1, b'D', 0xff, b'E'], Origin::Robot),
            Err(RtdeError::NotUtf8 { offset: 4 })
        );
    }

    #[test]
    fn the_documented_sizes_hold() {
        assert_eq!(core::mem::size_of::<Recipe>(), 32);
        assert_eq!(core::mem::size_of::<RtdeFramer<4096>>(), 4096 + 8);
    }

    #[test]
    fn the_framer_splits_a_stream_cut_anywhere() {
        let mut stream = [0u8; 64];
        let a = Packet::StartReply { accepted: true }
            .encode(&mut stream)
            .unwrap();
        let b = Packet::TextMessage {
            message: "hi",
            source: "x",
            level: 3,
        }
        .encode(&mut stream[a..])
        .unwrap();
        let all = &stream[..a + b];
        for cut in 0..all.len() {
            let mut f = RtdeFramer::<32>::new();
            let mut got = 0;
            for chunk in [&all[..cut], &all[cut..]] {
                f.push(chunk);
                while let Some(n) = f.ready().unwrap() {
                    assert!(Packet::decode(&f.packet()[..n], Origin::Robot).is_ok());
                    f.consume(n);
                    got += 1;
                }
            }
            assert_eq!(got, 2, "cut at {cut}");
        }
        let mut f = RtdeFramer::<8>::new();
        f.push(&[0, 100, b'U']);
        assert_eq!(f.ready(), Err(RtdeError::BufferTooSmall { need: 100 }));
        f.push(&[0, 3, b'?']);
        assert_eq!(f.ready(), Err(RtdeError::UnknownType { byte: b'?' }));
    }

    proptest::proptest! {
        /// Any bytes, and any single-byte corruption of a valid state package:
        /// errors, never a panic; what decodes re-encodes to what decodes the same.
        #[test]
        fn decoding_never_panics(bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..400),
                                 at in 0usize..168, val in proptest::num::u8::ANY) {
            let mut t = [0u8; 256];
            let types = types_csv(&Field::STATE.map(|f| Some(f.ty())), &mut t).unwrap();
            let recipe = Recipe::from_reply(1, types, &Field::STATE).unwrap();
            let mut good = [0u8; MAX_PACKET];
            let n = RobotState::default().encode(&recipe, &mut good).unwrap();
            good[at % n] = val;
            for input in [&bytes[..], &good[..n]] {
                for from in [Origin::Client, Origin::Robot] {
                    if let Ok(p) = Packet::decode(input, from) {
                        let mut out = [0u8; MAX_PACKET];
                        if let Ok(m) = p.encode(&mut out) {
                            proptest::prop_assert_eq!(Packet::decode(&out[..m], from), Ok(p));
                        }
                        if let Packet::DataPackage { recipe: id, data } = p {
                            let _ = RobotState::default().update(&recipe, id, data);
                        }
                        if let Packet::SetupOutputsReply { recipe: id, types } = p {
                            let _ = Recipe::from_reply(id, types, &Field::STATE);
                        }
                    }
                }
                let mut f = RtdeFramer::<256>::new();
                let mut rest = input;
                while !rest.is_empty() {
                    let took = f.push(&rest[..rest.len().min(37)]);
                    rest = &rest[took..];
                    match f.ready() {
                        Ok(Some(size)) => f.consume(size),
                        Ok(None) if took == 0 => break,
                        Ok(None) => {}
                        Err(_) => {}
                    }
                }
                let _ = crate::ur::ReverseMsg::decode(input);
            }
        }
    }
}
