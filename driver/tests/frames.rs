//! Frame format: round trips, bit flips, splits, sizes.

use proptest::prelude::*;
use urplan_driver::frame::{Decoded, FrameDecoder, MAX_FRAME, MAX_PAYLOAD, encode};
use urplan_driver::msg::*;

fn arb_q() -> impl Strategy<Value = MicroRad> {
    proptest::array::uniform6(any::<i32>())
}

fn arb_fault() -> impl Strategy<Value = FaultCode> {
    prop_oneof![
        Just(FaultCode::None),
        Just(FaultCode::Watchdog),
        any::<u8>().prop_map(|joint| FaultCode::PositionLimit { joint }),
        any::<u8>().prop_map(|joint| FaultCode::VelocityLimit { joint }),
    ]
}

fn arb_state() -> impl Strategy<Value = BoxState> {
    prop_oneof![
        Just(BoxState::Idle),
        Just(BoxState::Ready),
        Just(BoxState::Running),
        Just(BoxState::Holding),
        Just(BoxState::Stopping),
        Just(BoxState::Stopped),
        Just(BoxState::Faulted),
    ]
}

fn arb_reason() -> impl Strategy<Value = NakReason> {
    prop_oneof![
        Just(NakReason::Gap),
        Just(NakReason::BufferFull),
        Just(NakReason::NoSession),
        Just(NakReason::Stopped),
        Just(NakReason::Faulted),
        any::<u8>().prop_map(|joint| NakReason::PositionLimit { joint }),
        any::<u8>().prop_map(|joint| NakReason::VelocityLimit { joint }),
        Just(NakReason::RateMismatch),
        any::<u8>().prop_map(|joint| NakReason::LimitsExceedBox { joint }),
        Just(NakReason::BadStop),
    ]
}

fn arb_msg() -> impl Strategy<Value = Msg> {
    prop_oneof![
        (
            any::<u16>(),
            proptest::array::uniform6(any::<[i32; 2]>()),
            proptest::array::uniform6(any::<u32>())
        )
            .prop_map(|(rate_hz, position, velocity)| Msg::Hello {
                rate_hz,
                limits: WireLimits { position, velocity }
            }),
        (arb_q(), any::<u32>(), any::<bool>()).prop_map(|(q, duration_us, last)| Msg::Setpoint(
            SetpointMsg {
                q,
                duration_us,
                last
            }
        )),
        any::<u32>().prop_map(|decel| Msg::Stop { decel }),
        Just(Msg::Heartbeat),
        Just(Msg::Rearm),
        (any::<u16>(), any::<u8>(), any::<u32>(), arb_q()).prop_map(
            |(rate_hz, slots, watchdog_us, q)| Msg::HelloAck {
                rate_hz,
                slots,
                watchdog_us,
                q
            }
        ),
        (arb_state(), arb_fault(), any::<u8>(), any::<u16>(), arb_q()).prop_map(
            |(state, fault, free_slots, last_executed, q)| Msg::Status(StatusMsg {
                state,
                fault,
                free_slots,
                last_executed,
                q
            })
        ),
        (any::<u16>(), arb_reason()).prop_map(|(seq, reason)| Msg::Nak { seq, reason }),
        arb_fault().prop_map(|code| Msg::Fault { code }),
    ]
}

fn arb_frame() -> impl Strategy<Value = Frame> {
    (any::<u16>(), any::<u16>(), any::<u16>(), arb_msg()).prop_map(|(epoch, seq, ack, msg)| Frame {
        header: Header {
            version: VERSION,
            epoch,
            seq,
            ack,
        },
        msg,
    })
}

fn enc(f: &Frame) -> Vec<u8> {
    let mut out = [0u8; MAX_FRAME];
    let n = encode(f, &mut out).expect("every frame fits MAX_FRAME");
    out[..n].to_vec()
}

/// Feeds `bytes` in the given chunk sizes; returns every non-pending outcome.
fn decode_chunked(bytes: &[u8], cuts: &[usize]) -> Vec<Decoded> {
    let mut d = FrameDecoder::new();
    let mut out = Vec::new();
    let mut rest = bytes;
    let mut i = 0;
    while !rest.is_empty() {
        let k = if cuts.is_empty() {
            rest.len()
        } else {
            cuts[i % cuts.len()].clamp(1, rest.len())
        };
        i += 1;
        let (chunk, tail) = rest.split_at(k);
        for &b in chunk {
            let r = d.push(b);
            if r != Decoded::Pending {
                out.push(r);
            }
        }
        rest = tail;
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn every_message_round_trips(f in arb_frame()) {
        let bytes = enc(&f);
        prop_assert!(bytes.len() <= MAX_FRAME);
        prop_assert_eq!(*bytes.last().unwrap(), 0);
        prop_assert!(bytes[..bytes.len() - 1].iter().all(|&b| b != 0));
        prop_assert_eq!(decode_chunked(&bytes, &[]), vec![Decoded::Frame(f)]);
    }

    #[test]
    fn any_split_of_a_stream_decodes_the_same(
        frames in proptest::collection::vec(arb_frame(), 1..8),
        cuts in proptest::collection::vec(1usize..40, 1..10),
    ) {
        let stream: Vec<u8> = frames.iter().flat_map(enc).collect();
        let whole = decode_chunked(&stream, &[]);
        let split = decode_chunked(&stream, &cuts);
        let want: Vec<Decoded> = frames.iter().map(|&f| Decoded::Frame(f)).collect();
        prop_assert_eq!(&whole, &want);
        prop_assert_eq!(&split, &want);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// Every single-bit flip of a frame is rejected: no frame is accepted,
    /// whether the flip lands in a data byte (the CRC sees it), a COBS code
    /// byte (the block structure or the CRC), or the delimiter (the merged
    /// frame has trailing bytes). A 0x00 after the frame flushes it.
    #[test]
    fn every_single_bit_flip_is_rejected(f in arb_frame()) {
        let bytes = enc(&f);
        for i in 0..bytes.len() {
            for bit in 0..8 {
                let mut b = bytes.clone();
                b[i] ^= 1 << bit;
                b.push(0);
                let out = decode_chunked(&b, &[]);
                prop_assert!(
                    !out.iter().any(|d| matches!(d, Decoded::Frame(_))),
                    "flip of bit {} of byte {} accepted: {:?}", bit, i, out
                );
            }
        }
    }
}

/// The widest value of every message: all varints at their longest.
fn widest() -> Vec<Frame> {
    let h = Header {
        version: VERSION,
        epoch: u16::MAX,
        seq: u16::MAX,
        ack: u16::MAX,
    };
    let q = [i32::MIN; DOF];
    let msgs = [
        Msg::Hello {
            rate_hz: u16::MAX,
            limits: WireLimits {
                position: [[i32::MIN; 2]; DOF],
                velocity: [u32::MAX; DOF],
            },
        },
        Msg::Setpoint(SetpointMsg {
            q,
            duration_us: u32::MAX,
            last: true,
        }),
        Msg::Stop { decel: u32::MAX },
        Msg::Heartbeat,
        Msg::Rearm,
        Msg::HelloAck {
            rate_hz: u16::MAX,
            slots: u8::MAX,
            watchdog_us: u32::MAX,
            q,
        },
        Msg::Status(StatusMsg {
            state: BoxState::Faulted,
            fault: FaultCode::VelocityLimit { joint: u8::MAX },
            free_slots: u8::MAX,
            last_executed: u16::MAX,
            q,
        }),
        Msg::Nak {
            seq: u16::MAX,
            reason: NakReason::LimitsExceedBox { joint: u8::MAX },
        },
        Msg::Fault {
            code: FaultCode::PositionLimit { joint: u8::MAX },
        },
    ];
    msgs.iter().map(|&msg| Frame { header: h, msg }).collect()
}

#[test]
fn the_largest_frame_fits_the_encode_buffer() {
    let mut largest = 0;
    for f in widest() {
        let mut buf = [0u8; 256];
        let raw = postcard::to_slice(&f, &mut buf).unwrap().len();
        assert!(raw + 2 <= MAX_PAYLOAD, "{:?}: {} bytes", f.msg, raw + 2);
        let n = enc(&f).len();
        assert!(n <= MAX_FRAME);
        largest = largest.max(n);
    }
    // Hello at its widest: 106 payload bytes, 108 on the wire.
    assert_eq!(largest, 108);
}

#[test]
fn bytes_per_setpoint_frame() {
    // A typical setpoint: UR3 joints within ±2π (4-byte varints), 8 ms, seq and ack past 16 383.
    let f = Frame {
        header: Header {
            version: VERSION,
            epoch: 1234,
            seq: 40_000,
            ack: 20_000,
        },
        msg: Msg::Setpoint(SetpointMsg {
            q: [
                1_570_796, -2_094_395, 1_047_197, -3_141_592, 6_283_185, -6_283_185,
            ],
            duration_us: 8000,
            last: false,
        }),
    };
    let n = enc(&f).len();
    assert_eq!(n, 40, "a typical setpoint frame is 40 bytes");
    // The widest possible setpoint frame.
    let w = enc(&widest()[1]).len();
    assert_eq!(w, 51);
}
