//! [`RtdeError`]: why an RTDE packet, recipe or data package could not be
//! built or read, naming the byte or the field.

use core::fmt;

use super::{FieldType, MAX_FIELDS};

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
    /// Bytes 0–1 (size) hold `size`: below the 3-byte header.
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
    /// An input setup reply lists `IN_USE` for field `index`: another client writes it.
    InUse {
        /// 0-based index in the requested list.
        index: usize,
    },
    /// Field `index` of a recipe has no value in what is being encoded.
    NotHeld {
        /// 0-based index in the recipe.
        index: usize,
    },
    /// A packet of `len` bytes does not fit the `u16` size of bytes 0–1.
    PacketTooLong {
        /// Its length, bytes.
        len: usize,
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
                "RTDE bytes 0-1 (size): {size} is below the 3-byte header"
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
            RtdeError::InUse { index } => write!(
                f,
                "RTDE input setup reply: field {} of the request is IN_USE by another client",
                index + 1
            ),
            RtdeError::NotHeld { index } => {
                write!(f, "RTDE recipe field {} has no value to encode", index + 1)
            }
            RtdeError::PacketTooLong { len } => {
                write!(
                    f,
                    "RTDE packet of {len} bytes does not fit bytes 0-1 (size)"
                )
            }
            RtdeError::BufferTooSmall { need } => {
                write!(f, "RTDE output buffer too small: need {need} bytes")
            }
        }
    }
}

impl core::error::Error for RtdeError {}
