//! The RTDE messages, decoded: [`Packet`] (smoltcp's `Repr`) parses a
//! [`Frame`] sent by one side and emits itself into a buffer.

use super::frame::{Frame, field};
use super::{Origin, RtdeError, kind};

/// smoltcp's name for a decoded message.
pub type Repr<'a> = Packet<'a>;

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
        Self::parse(&Frame::new_checked(bytes)?, from)
    }

    /// Parses a checked [`Frame`] sent by `from`.
    pub fn parse(frame: &Frame<&'a [u8]>, from: Origin) -> Result<Self, RtdeError> {
        frame.check_len()?;
        let k = frame.kind();
        let p: &'a [u8] = {
            let all: &'a [u8] = frame.into_inner();
            &all[field::PAYLOAD.start..usize::from(frame.size())]
        };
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
pub(super) struct Writer<'b> {
    buf: &'b mut [u8],
    n: usize,
}

impl<'b> Writer<'b> {
    pub(super) fn new(buf: &'b mut [u8]) -> Self {
        Self { buf, n: 0 }
    }
    pub(super) fn put(&mut self, b: &[u8]) -> Result<(), RtdeError> {
        let end = self.n + b.len();
        let dst = self
            .buf
            .get_mut(self.n..end)
            .ok_or(RtdeError::BufferTooSmall { need: end })?;
        dst.copy_from_slice(b);
        self.n = end;
        Ok(())
    }
    pub(super) fn start(&mut self, kind: u8) -> Result<(), RtdeError> {
        self.put(&[0, 0, kind])
    }
    pub(super) fn finish(self) -> Result<usize, RtdeError> {
        let size = u16::try_from(self.n).map_err(|_| RtdeError::PacketTooLong { len: self.n })?;
        self.buf[..2].copy_from_slice(&size.to_be_bytes());
        Ok(self.n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each message as bytes written out by hand from the RTDE guide, decoded
    /// and encoded back.
    #[test]
    fn byte_fixtures_decode_and_encode() {
        let frequency = 125.0f64.to_be_bytes();
        let mut setup = [0u8; 20];
        setup[..3].copy_from_slice(&[0, 20, b'O']);
        setup[3..11].copy_from_slice(&frequency);
        setup[11..].copy_from_slice(b"timestamp");
        let cases: [(&[u8], Origin, Packet<'_>); 11] = [
            (
                &[0, 5, b'V', 0, 2],
                Origin::Client,
                Packet::RequestProtocolVersion { version: 2 },
            ),
            (
                &[0, 4, b'V', 1],
                Origin::Robot,
                Packet::ProtocolVersionReply { accepted: true },
            ),
            (&[0, 3, b'v'], Origin::Client, Packet::GetControllerVersion),
            (
                &[
                    0, 19, b'v', 0, 0, 0, 5, 0, 0, 0, 11, 0, 0, 0, 1, 0, 1, 0xa6, 0x6e,
                ],
                Origin::Robot,
                Packet::ControllerVersion {
                    major: 5,
                    minor: 11,
                    bugfix: 1,
                    build: 108_142,
                },
            ),
            (
                &setup,
                Origin::Client,
                Packet::SetupOutputs {
                    frequency: 125.0,
                    names: "timestamp",
                },
            ),
            (
                b"\x00\x0aO\x01DOUBLE",
                Origin::Robot,
                Packet::SetupOutputsReply {
                    recipe: 1,
                    types: "DOUBLE",
                },
            ),
            (
                b"\x00\x14Ispeed_slider_mask",
                Origin::Client,
                Packet::SetupInputs {
                    names: "speed_slider_mask",
                },
            ),
            (
                b"\x00\x0bI\x00IN_USE,",
                Origin::Robot,
                Packet::SetupInputsReply {
                    recipe: 0,
                    types: "IN_USE,",
                },
            ),
            (&[0, 3, b'S'], Origin::Client, Packet::Start),
            (
                &[0, 5, b'U', 1, 0xab],
                Origin::Robot,
                Packet::DataPackage {
                    recipe: 1,
                    data: &[0xab],
                },
            ),
            (
                &[0, 9, b'M', 2, b'h', b'i', 1, b'x', 3],
                Origin::Robot,
                Packet::TextMessage {
                    message: "hi",
                    source: "x",
                    level: 3,
                },
            ),
        ];
        for (bytes, from, want) in cases {
            let got = Packet::decode(bytes, from);
            assert_eq!(got, Ok(want), "{bytes:?}");
            let mut out = [0u8; 64];
            let n = want.encode(&mut out).unwrap();
            assert_eq!(&out[..n], bytes);
        }
    }

    #[test]
    fn payload_lengths_are_checked_per_type() {
        assert_eq!(
            Packet::decode(&[0, 4, b'v', 0], Origin::Robot),
            Err(RtdeError::PayloadLength {
                kind: b'v',
                expected: 16,
                got: 1
            })
        );
        assert_eq!(
            Packet::decode(&[0, 4, b'S', 0], Origin::Client),
            Err(RtdeError::PayloadLength {
                kind: b'S',
                expected: 0,
                got: 1
            })
        );
        assert_eq!(
            Packet::decode(&[0, 6, b'O', 0, 0, 0], Origin::Client),
            Err(RtdeError::PayloadLength {
                kind: b'O',
                expected: 8,
                got: 3
            })
        );
    }
}
