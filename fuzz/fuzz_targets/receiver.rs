//! The box's receiver must never panic, whatever bytes and timing it gets.
//!
//! The input is a script of operations, so the fuzzer reaches deep states:
//! raw bytes, well-formed frames (any `Frame` postcard can decode from the
//! input, encoded with a correct CRC), time steps and control ticks.
#![no_main]

use libfuzzer_sys::fuzz_target;
use urplan_driver::frame::{MAX_FRAME, encode};
use urplan_driver::msg::{DOF, Frame};
use urplan_driver::{Receiver, ReceiverConfig};

const POS: [[f32; 2]; DOF] = [
    [-6.2, 6.2],
    [-6.2, 6.2],
    [-3.1, 3.1],
    [-6.2, 6.2],
    [-6.2, 6.2],
    [-6.2, 6.2],
];
const VEL: [f32; DOF] = [3.1, 3.1, 3.1, 6.2, 6.2, 6.2];

fuzz_target!(|data: &[u8]| {
    let rate = if data.first().is_some_and(|b| b & 1 == 1) {
        500
    } else {
        125
    };
    let Ok(mut r) = Receiver::<32>::new(&ReceiverConfig::new(POS, VEL, rate)) else {
        return;
    };
    let mut now: u64 = 0;
    let mut rest = data.get(1..).unwrap_or(&[]);
    let mut out = [0u8; MAX_FRAME];
    while let Some((&op, tail)) = rest.split_first() {
        rest = tail;
        match op % 5 {
            // Raw bytes: up to 64 of them.
            0 => {
                let n = usize::from(op >> 2).min(rest.len());
                let (chunk, tail) = rest.split_at(n);
                r.receive(now, chunk);
                rest = tail;
            }
            // A well-formed frame built from the input.
            1 => match postcard::take_from_bytes::<Frame>(rest) {
                Ok((f, tail)) => {
                    rest = tail;
                    if let Ok(n) = encode(&f, &mut out) {
                        let bytes = out;
                        r.receive(now, &bytes[..n]);
                    }
                }
                Err(_) => {
                    // Skip a byte so the script moves on.
                    rest = rest.get(1..).unwrap_or(&[]);
                }
            },
            // Time passes: up to ~16 ms.
            2 => now += u64::from(op) * 64,
            // A control tick.
            3 => {
                now += u64::from(r.period_us());
                r.control_tick(now, &mut |_| {});
            }
            // The box sends what it has.
            _ => while r.next_output(now, &mut out).is_some() {},
        }
    }
    // A long silence afterwards: the watchdog and stops run to the end.
    for _ in 0..200 {
        now += u64::from(r.period_us());
        r.control_tick(now, &mut |_| {});
    }
    while r.next_output(now, &mut out).is_some() {}
});
