//! An RTDE client over std TCP: the handshake (protocol 2, controller
//! version, output recipe, start) and reading every data package.

use serde_json::{Value, json};
use std::fmt;
use std::io::{self, ErrorKind, Read, Write};
use std::net::{IpAddr, SocketAddr, TcpStream, ToSocketAddrs};
use std::time::Duration;
use urplan_driver::ur::rtde::{
    Field, MAX_PACKET, Origin, PROTOCOL_VERSION, Packet, Recipe, RobotState, RtdeError, names_csv,
    packet_size,
};

/// A socket error as the client keeps it: its kind and the system's
/// sentence (an `io::Error` is neither `Clone` nor `PartialEq`, and the
/// error travels in `ur run`'s reports, which are both).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct IoFailure {
    /// The error's kind.
    pub kind: ErrorKind,
    /// The error's text.
    pub message: String,
}

impl From<io::Error> for IoFailure {
    fn from(e: io::Error) -> Self {
        Self {
            kind: e.kind(),
            message: e.to_string(),
        }
    }
}

impl fmt::Display for IoFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// Why an address or the RTDE client failed. Its one line names the
/// address, the packet byte or the reply that was wrong.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum RtdeClientError {
    /// `host:port` did not resolve (`None`: to no address at all).
    Resolve {
        /// The `host:port` asked for.
        addr: String,
        /// The resolver's error.
        error: Option<IoFailure>,
    },
    /// The TCP connection could not be made.
    Connect {
        /// The robot's RTDE address.
        addr: SocketAddr,
        /// Why.
        error: IoFailure,
    },
    /// A socket operation failed after connecting.
    Io {
        /// What was being done (`"read"`, `"send"`, `"set the read timeout"`, ...).
        during: &'static str,
        /// Why.
        error: IoFailure,
    },
    /// The robot closed the connection between packets.
    Closed,
    /// The connection closed inside a packet.
    Truncated {
        /// Bytes of the packet read.
        got: usize,
        /// Its size.
        total: usize,
    },
    /// No byte arrived within the read timeout.
    Timeout {
        /// Bytes of the packet read.
        got: usize,
        /// Its size (3 while the header is awaited).
        total: usize,
    },
    /// A packet's size (bytes 0-1) exceeds the client's buffer.
    TooLarge {
        /// The size the header gives.
        size: usize,
    },
    /// A packet broke the RTDE protocol (the driver's decoder names the byte).
    Protocol(RtdeError),
    /// The robot refused protocol version 2.
    VersionRefused,
    /// The robot refused to start streaming.
    StartRefused,
    /// The thread reading the connection ended without saying why.
    ReaderStopped,
    /// A packet of another type came where a reply was expected.
    Unexpected {
        /// The type expected (`b'V'`, `b'v'`, `b'O'`, `b'S'`, or `b'U'` for a data package).
        expected: u8,
        /// The type that came.
        got: u8,
    },
}

impl fmt::Display for RtdeClientError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Resolve {
                addr,
                error: Some(e),
            } => write!(f, "{addr}: {e}"),
            Self::Resolve { addr, error: None } => write!(f, "{addr}: no address"),
            Self::Connect { addr, error } => write!(f, "RTDE: cannot connect to {addr}: {error}"),
            Self::Io { during, error } => write!(f, "RTDE: {during}: {error}"),
            Self::Closed => f.write_str("RTDE: the robot closed the connection"),
            Self::Truncated { got, total } => write!(
                f,
                "RTDE: truncated packet: the connection closed after {got} of {total} bytes"
            ),
            Self::Timeout { got, total } => write!(
                f,
                "RTDE: no data for the read timeout ({got} of {total} bytes of a packet)"
            ),
            Self::TooLarge { size } => write!(
                f,
                "RTDE bytes 0-1 (size): {size} exceeds this client's {MAX_PACKET}-byte buffer"
            ),
            Self::Protocol(e) => write!(f, "{e}"),
            Self::VersionRefused => f.write_str("RTDE: the robot refused protocol version 2"),
            Self::StartRefused => f.write_str("RTDE: the robot refused to start streaming"),
            Self::ReaderStopped => f.write_str("RTDE: the reader stopped"),
            Self::Unexpected {
                expected: b'U',
                got,
            } => write!(
                f,
                "RTDE: expected a data package, got a packet of type '{}'",
                *got as char
            ),
            Self::Unexpected { expected, got } => write!(
                f,
                "RTDE: expected the reply '{}', got a packet of type '{}'",
                *expected as char, *got as char
            ),
        }
    }
}

impl std::error::Error for RtdeClientError {}

impl From<RtdeError> for RtdeClientError {
    fn from(e: RtdeError) -> Self {
        Self::Protocol(e)
    }
}

/// Resolves `host:port` to the first address.
pub fn resolve(host: &str, port: u16) -> Result<SocketAddr, RtdeClientError> {
    let addr = || format!("{host}:{port}");
    (host, port)
        .to_socket_addrs()
        .map_err(|e| RtdeClientError::Resolve {
            addr: addr(),
            error: Some(e.into()),
        })?
        .next()
        .ok_or_else(|| RtdeClientError::Resolve {
            addr: addr(),
            error: None,
        })
}

/// Reads one whole packet into `buf`; returns its size. Names what was
/// short or bad: a closed connection, a truncated packet, the size or type byte.
pub fn read_packet(
    stream: &mut impl Read,
    buf: &mut [u8; MAX_PACKET],
) -> Result<usize, RtdeClientError> {
    read_full(stream, &mut buf[..3], 0, 3)?;
    let size = packet_size(&buf[..3])?;
    if size > buf.len() {
        return Err(RtdeClientError::TooLarge { size });
    }
    read_full(stream, &mut buf[3..size], 3, size)?;
    Ok(size)
}

fn read_full(
    stream: &mut impl Read,
    out: &mut [u8],
    before: usize,
    total: usize,
) -> Result<(), RtdeClientError> {
    let mut got = 0;
    while got < out.len() {
        match stream.read(&mut out[got..]) {
            Ok(0) if before + got == 0 => return Err(RtdeClientError::Closed),
            Ok(0) => {
                return Err(RtdeClientError::Truncated {
                    got: before + got,
                    total,
                });
            }
            Ok(n) => got += n,
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                return Err(RtdeClientError::Timeout {
                    got: before + got,
                    total,
                });
            }
            Err(e) => {
                return Err(RtdeClientError::Io {
                    during: "read",
                    error: e.into(),
                });
            }
        }
    }
    Ok(())
}

/// A subscribed RTDE connection.
pub struct RtdeClient {
    stream: TcpStream,
    recipe: Recipe,
    state: RobotState,
    buf: Box<[u8; MAX_PACKET]>,
    /// The controller version (major, minor, bugfix, build).
    pub controller: [u32; 4],
    /// Text messages the robot sent, in order.
    pub messages: Vec<String>,
}

impl RtdeClient {
    /// Connects to `addr`, negotiates protocol 2 and subscribes to
    /// [`Field::STATE`] at `frequency` Hz; `timeout` bounds every read.
    pub fn connect(
        addr: SocketAddr,
        frequency: f64,
        timeout: Duration,
    ) -> Result<Self, RtdeClientError> {
        let stream =
            TcpStream::connect_timeout(&addr, timeout).map_err(|e| RtdeClientError::Connect {
                addr,
                error: e.into(),
            })?;
        stream
            .set_read_timeout(Some(timeout))
            .map_err(|e| RtdeClientError::Io {
                during: "set the read timeout",
                error: e.into(),
            })?;
        let _ = stream.set_nodelay(true);
        let mut c = Self {
            stream,
            recipe: Recipe {
                id: 0,
                fields: heapless::Vec::new(),
            },
            state: RobotState::default(),
            buf: Box::new([0; MAX_PACKET]),
            controller: [0; 4],
            messages: Vec::new(),
        };
        c.send(&Packet::RequestProtocolVersion {
            version: PROTOCOL_VERSION,
        })?;
        match c.reply(b'V')? {
            (Some(true), _) => {}
            _ => return Err(RtdeClientError::VersionRefused),
        }
        c.send(&Packet::GetControllerVersion)?;
        c.reply(b'v')?;
        let mut names = [0u8; 256];
        let names = names_csv(&Field::STATE, &mut names)?;
        c.send(&Packet::SetupOutputs { frequency, names })?;
        c.reply(b'O')?;
        c.send(&Packet::Start)?;
        match c.reply(b'S')? {
            (Some(true), _) => {}
            _ => return Err(RtdeClientError::StartRefused),
        }
        Ok(c)
    }

    /// Bytes of one data package of the subscribed recipe (header, recipe id, fields).
    pub fn package_len(&self) -> usize {
        4 + self.recipe.data_len()
    }

    /// The local address of the connection (the PC's address as the robot sees it).
    pub fn local_ip(&self) -> Result<IpAddr, RtdeClientError> {
        self.stream
            .local_addr()
            .map(|a| a.ip())
            .map_err(|e| RtdeClientError::Io {
                during: "local address",
                error: e.into(),
            })
    }

    fn send(&mut self, p: &Packet<'_>) -> Result<(), RtdeClientError> {
        let mut out = [0u8; 512];
        let n = p.encode(&mut out)?;
        self.stream
            .write_all(&out[..n])
            .map_err(|e| RtdeClientError::Io {
                during: "send",
                error: e.into(),
            })
    }

    /// Waits for the reply of type `kind`, keeping text messages; returns the
    /// accepted flag where the reply has one.
    fn reply(&mut self, kind: u8) -> Result<(Option<bool>, ()), RtdeClientError> {
        loop {
            let n = read_packet(&mut self.stream, &mut self.buf)?;
            let p = Packet::decode(&self.buf[..n], Origin::Robot)?;
            match p {
                Packet::TextMessage { message, .. } => self.messages.push(message.to_string()),
                Packet::ProtocolVersionReply { accepted } if kind == b'V' => {
                    return Ok((Some(accepted), ()));
                }
                Packet::ControllerVersion {
                    major,
                    minor,
                    bugfix,
                    build,
                } if kind == b'v' => {
                    self.controller = [major, minor, bugfix, build];
                    return Ok((None, ()));
                }
                Packet::SetupOutputsReply { recipe, types } if kind == b'O' => {
                    self.recipe = Recipe::from_reply(recipe, types, &Field::STATE)?;
                    return Ok((None, ()));
                }
                Packet::StartReply { accepted } if kind == b'S' => {
                    return Ok((Some(accepted), ()));
                }
                _ => {
                    return Err(RtdeClientError::Unexpected {
                        expected: kind,
                        got: self.buf[2],
                    });
                }
            }
        }
    }

    /// Reads packets up to the next data package and returns the state it gives.
    pub fn next_state(&mut self) -> Result<RobotState, RtdeClientError> {
        loop {
            let n = read_packet(&mut self.stream, &mut self.buf)?;
            match Packet::decode(&self.buf[..n], Origin::Robot)? {
                Packet::DataPackage { recipe, data } => {
                    self.state.update(&self.recipe, recipe, data)?;
                    return Ok(self.state);
                }
                Packet::TextMessage { message, .. } => self.messages.push(message.to_string()),
                _ => {
                    return Err(RtdeClientError::Unexpected {
                        expected: b'U',
                        got: self.buf[2],
                    });
                }
            }
        }
    }
}

/// A state as the JSON object `urplan ur state` prints.
pub fn state_json(s: &RobotState) -> Value {
    json!({
        "timestamp": s.timestamp,
        "actual_q": s.actual_q,
        "actual_qd": s.actual_qd,
        "target_q": s.target_q,
        "robot_mode": s.robot_mode,
        "safety_mode": s.safety_mode,
        "runtime_state": s.runtime_state,
    })
}
