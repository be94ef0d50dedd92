//! The host's sender must never panic on whatever the box (or the line) sends back.
#![no_main]

use libfuzzer_sys::fuzz_target;
use urplan_driver::frame::{MAX_FRAME, encode};
use urplan_driver::msg::{DOF, Frame};
use urplan_driver::{Duplex, JointSetpoint, Sender, SenderConfig, Transport};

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
    let Ok(mut s) = Sender::<32>::new(&SenderConfig::new(POS, VEL, 125), 0) else {
        return;
    };
    let link: Duplex<4096> = Duplex::new();
    let (mut host, mut bx) = link.ends();
    let mut src = (0..200u32).map(|k| JointSetpoint {
        q: [k as f32 * 1e-3; DOF],
        duration_us: 8000,
    });
    let mut now = 0u64;
    let mut rest = data;
    let mut out = [0u8; MAX_FRAME];
    let mut sink = [0u8; 256];
    while let Some((&op, tail)) = rest.split_first() {
        rest = tail;
        match op % 4 {
            0 => {
                let n = usize::from(op >> 2).min(rest.len());
                let (chunk, tail) = rest.split_at(n);
                let _ = bx.write(chunk);
                rest = tail;
            }
            1 => match postcard::take_from_bytes::<Frame>(rest) {
                Ok((f, tail)) => {
                    rest = tail;
                    if let Ok(n) = encode(&f, &mut out) {
                        let _ = bx.write(&out[..n]);
                    }
                }
                Err(_) => rest = rest.get(1..).unwrap_or(&[]),
            },
            2 => now += u64::from(op) * 256,
            _ => {
                if op & 0x80 != 0 {
                    s.stop();
                } else if op & 0x40 != 0 {
                    s.rearm();
                } else if op & 0x20 != 0 {
                    s.reconnect();
                }
            }
        }
        let _ = s.poll(now, &mut host, &mut src);
        while bx.read(&mut sink).unwrap_or(0) > 0 {}
    }
});
