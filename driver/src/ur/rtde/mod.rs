//! RTDE (Real-Time Data Exchange, protocol version 2) packets, both
//! directions, as UR's RTDE guide describes them, laid out like smoltcp's
//! `wire/`: one file a concern, this module re-exports them.
//!
//! - [`frame`]: the header view [`Frame`] (size ‖ type ‖ payload) and its byte ranges;
//! - [`packet`]: [`Packet`], every message decoded, with `decode`/`encode`;
//! - [`field`]: the guide's field catalogue ([`Field`], [`FieldType`]) and [`Value`];
//! - [`recipe`]: setup lists, [`Recipe`], data packages through any field list;
//! - [`state`]: [`RobotState`], what urplan's client keeps, and the mode values;
//! - [`framer`]: [`RtdeFramer`], packets out of a byte stream;
//! - [`mod@error`], the one error type [`RtdeError`].
//!
//! Every packet is `u16` size (big-endian, header included) ‖ `u8` type ‖
//! payload. A request and its reply share the type byte, so decoding needs
//! to know who sent the packet ([`Origin`]). Data packages are decoded by a
//! list of fields: the ones the client asked for, each with the type UR's
//! guide gives its name.

pub mod error;
pub mod field;
pub mod frame;
pub mod framer;
pub mod packet;
pub mod recipe;
pub mod state;

pub use error::RtdeError;
pub use field::{Access, FIELD_COUNT, Field, FieldType, Value};
pub use frame::{Frame, packet_size};
pub use framer::RtdeFramer;
pub use packet::{Packet, Repr};
pub use recipe::{Recipe, data_len, emit_data, names_csv, parse_data, types_csv};
pub use state::*;

/// Bytes of the header: `u16` size, `u8` type.
pub const HEADER_LEN: usize = 3;
/// The buffer urplan's client reads packets into, bytes (a data package of
/// the 16 largest fields is 772 bytes; setup replies of 16 names fit
/// easily). The wire allows up to [`MAX_WIRE_PACKET`]; a larger packet than
/// a reader's buffer is its `BufferTooSmall`, not a bad packet.
pub const MAX_PACKET: usize = 4096;
/// The largest packet RTDE can carry: its size field is a `u16`.
pub const MAX_WIRE_PACKET: usize = u16::MAX as usize;
/// Most fields of one output recipe.
pub const MAX_FIELDS: usize = 16;
/// The protocol version urplan speaks.
pub const PROTOCOL_VERSION: u16 = 2;
/// The type name a setup reply gives for a field name the robot does not know.
pub const NOT_FOUND: &str = "NOT_FOUND";
/// The type name an input setup reply gives for a field another client writes.
pub const IN_USE: &str = "IN_USE";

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
        assert_eq!(core::mem::size_of::<Recipe>(), 48);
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
