//! # urplan-driver
//!
//! The link between the planner and the robot's control box: frames
//! (`COBS(postcard(frame) ‖ CRC-16/MCRF4XX) 0x00`, see `PROTOCOL.md`), the
//! host's [`Sender`] and the box's [`Receiver`] state machines (no clocks:
//! the caller passes the time in µs), a small [`Transport`] trait with an
//! in-memory [`Duplex`], a baud-rate [`Paced`] wrapper, a seeded
//! [`FaultInjector`], and (feature `std`) a serial-port transport.
//!
//! | capacity | default | memory |
//! |---|---|---|
//! | [`frame::MAX_FRAME`] | 114 bytes | one decoder buffer, one transmit buffer per end |
//! | `Receiver<N>` setpoint buffer | 32 | 68 bytes a slot (3 704 bytes in all for 32) |
//! | `Sender<W>` retransmit window | 32 | 48 bytes a slot (2 400 bytes in all for 32) |
//! | `FaultInjector<_, _, Q>` queue | 256 | 16 bytes a byte |
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod fault;
pub mod frame;
pub mod limits;
pub mod msg;
pub mod receiver;
pub mod sender;
#[cfg(feature = "std")]
pub mod serial;
pub mod transport;
pub mod ur;

pub use fault::{FaultConfig, FaultInjector, FaultStats};
pub use frame::{DecodeError, Decoded, EncodeError, FrameDecoder, decode_payload, encode};
pub use msg::{
    BoxState, FaultCode, Frame, Header, Msg, NakReason, SetpointMsg, StatusMsg, VERSION, WireLimits,
};
pub use receiver::{ConfigError, Executed, Receiver, ReceiverConfig, RxCounters};
pub use sender::{
    BoxInfo, JointSetpoint, Sender, SenderConfig, SenderCounters, SenderState, SetpointError,
};
pub use transport::{Duplex, DuplexEnd, Paced, Transport};
