//! Helpers shared by the driver's integration tests.
#![allow(dead_code)]

use std::f32::consts::PI;

use urplan_driver::frame::{Decoded, FrameDecoder, MAX_FRAME, encode};
use urplan_driver::msg::*;
use urplan_driver::{
    Executed, JointSetpoint, Receiver, ReceiverConfig, Sender, SenderConfig, SenderState, Transport,
};

/// UR3-like limits: ±2π, elbow ±π; 180°/s on the big joints, 360°/s on the wrists.
pub const POS: [[f32; 2]; DOF] = [
    [-2.0 * PI, 2.0 * PI],
    [-2.0 * PI, 2.0 * PI],
    [-PI, PI],
    [-2.0 * PI, 2.0 * PI],
    [-2.0 * PI, 2.0 * PI],
    [-2.0 * PI, 2.0 * PI],
];
pub const VEL: [f32; DOF] = [PI, PI, PI, 2.0 * PI, 2.0 * PI, 2.0 * PI];

pub fn box_cfg(rate: u16) -> ReceiverConfig {
    ReceiverConfig::new(POS, VEL, rate)
}

pub fn rx(rate: u16) -> Receiver<32> {
    Receiver::new(&box_cfg(rate)).unwrap()
}

pub fn host_cfg(rate: u16) -> SenderConfig {
    SenderConfig::new(POS, VEL, rate)
}

pub fn limits() -> WireLimits {
    WireLimits::from_si(&POS, &VEL).unwrap()
}

pub fn bytes(epoch: u16, seq: u16, msg: Msg) -> Vec<u8> {
    let f = Frame {
        header: Header {
            version: VERSION,
            epoch,
            seq,
            ack: 0,
        },
        msg,
    };
    let mut out = [0u8; MAX_FRAME];
    let n = encode(&f, &mut out).unwrap();
    out[..n].to_vec()
}

pub fn hello(epoch: u16, seq: u16, rate: u16) -> Vec<u8> {
    bytes(
        epoch,
        seq,
        Msg::Hello {
            rate_hz: rate,
            limits: limits(),
        },
    )
}

pub fn sp(q: MicroRad, duration_us: u32, last: bool) -> Msg {
    Msg::Setpoint(SetpointMsg {
        q,
        duration_us,
        last,
    })
}

/// Everything the box has to send now, decoded.
pub fn drain(r: &mut Receiver<32>, now: u64) -> Vec<Frame> {
    let mut out = Vec::new();
    let mut buf = [0u8; MAX_FRAME];
    while let Some(n) = r.next_output(now, &mut buf) {
        let mut d = FrameDecoder::new();
        for &b in &buf[..n] {
            if let Decoded::Frame(f) = d.push(b) {
                out.push(f);
            }
        }
    }
    out
}

pub fn naks(frames: &[Frame]) -> Vec<(u16, NakReason)> {
    frames
        .iter()
        .filter_map(|f| match f.msg {
            Msg::Nak { seq, reason } => Some((seq, reason)),
            _ => None,
        })
        .collect()
}

/// Runs `n` control ticks from `*now`, collecting executed setpoints.
pub fn ticks(r: &mut Receiver<32>, now: &mut u64, n: usize, log: &mut Vec<Executed>) {
    for _ in 0..n {
        *now += u64::from(r.period_us());
        r.control_tick(*now, &mut |e: &Executed| log.push(*e));
    }
}

/// A smooth synthetic motion within the limits: each joint a sine at 40 % of its speed limit.
pub fn motion(n: usize, rate: u16) -> Vec<JointSetpoint> {
    let dt = 1.0 / f64::from(rate);
    (0..n)
        .map(|k| {
            let t = (k + 1) as f64 * dt;
            let q = core::array::from_fn(|j| {
                let w = 0.8 + 0.1 * j as f64;
                let amp = 0.4 * f64::from(VEL[j]) / w;
                (amp * (w * t).sin()) as f32
            });
            JointSetpoint {
                q,
                duration_us: 1_000_000 / u32::from(rate),
            }
        })
        .collect()
}

pub fn terminal(s: SenderState) -> bool {
    !matches!(
        s,
        SenderState::Connecting | SenderState::Streaming | SenderState::Stopping
    )
}

/// Polls sender and box every `dt_us` until the sender is terminal (plus
/// `settle_us`) or `t_end_us`; returns the executed setpoints.
#[allow(clippy::too_many_arguments)]
pub fn run<A: Transport, B: Transport, I: Iterator<Item = JointSetpoint>>(
    s: &mut Sender<32>,
    r: &mut Receiver<32>,
    a: &mut A,
    b: &mut B,
    src: &mut I,
    now: &mut u64,
    dt_us: u64,
    t_end_us: u64,
) -> Vec<Executed> {
    let mut log = Vec::new();
    let mut settle: Option<u64> = None;
    while *now < t_end_us {
        let st = s.poll(*now, a, src).unwrap();
        r.poll(*now, b, |e| log.push(*e)).unwrap();
        if terminal(st) {
            let t = *settle.get_or_insert(*now + 300_000);
            if *now >= t {
                break;
            }
        } else {
            settle = None;
        }
        *now += dt_us;
    }
    log
}

/// Checks the executed log against what was streamed: strictly in order, each exactly as sent.
pub fn check_exact(log: &[Executed], sent: &[JointSetpoint]) -> usize {
    assert!(
        log.len() <= sent.len(),
        "{} executed, {} sent",
        log.len(),
        sent.len()
    );
    let mut prev: Option<u16> = None;
    for e in log {
        if let Some(p) = prev {
            assert_eq!(
                e.seq,
                p.wrapping_add(1),
                "executed out of order: {p} then {}",
                e.seq
            );
        }
        prev = Some(e.seq);
    }
    for (k, e) in log.iter().enumerate() {
        let want = sent[k];
        let q: MicroRad = core::array::from_fn(|j| rad_to_urad(want.q[j]).unwrap());
        assert_eq!(
            e.setpoint.q, q,
            "setpoint {k} executed differently from sent"
        );
        assert_eq!(e.setpoint.duration_us, want.duration_us);
    }
    log.len()
}
