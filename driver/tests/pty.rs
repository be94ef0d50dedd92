//! 10 000 setpoints through a real pseudo-terminal pair, with the fault
//! injector dropping 5 % and corrupting 1 % of the bytes each way.
//!
//! Time is simulated (250 µs steps); each end reads exactly the bytes the
//! other end has written so far, so a run is reproducible from its seeds.
#![cfg(unix)]

mod common;

use std::time::Duration;

use common::*;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::SeedableRng;
use serialport::{SerialPort, TTYPort};
use urplan_driver::msg::*;
use urplan_driver::serial::PtyEnd;
use urplan_driver::{FaultConfig, FaultInjector, Paced, Sender, SenderState, Transport};

fn pty_pair() -> (PtyEnd, PtyEnd) {
    urplan_driver::serial::pty_pair().expect("a pseudo-terminal pair")
}

#[test]
fn ten_thousand_setpoints_through_a_lossy_pty() {
    let (host, bx) = pty_pair();
    let faults = FaultConfig {
        drop: 0.05,
        corrupt: 0.01,
        ..Default::default()
    };
    let mut a = Paced::new(
        FaultInjector::<_, _, 1024>::new(host, Xoshiro256PlusPlus::seed_from_u64(1), faults),
        1_000_000,
    );
    let mut b = Paced::new(
        FaultInjector::<_, _, 1024>::new(bx, Xoshiro256PlusPlus::seed_from_u64(2), faults),
        1_000_000,
    );
    let rate = 125;
    let mut s: Sender<32> = Sender::new(&host_cfg(rate), 77).unwrap();
    let mut r = rx(rate);
    let sent = motion(10_000, rate);
    let mut now = 0;
    let log = run(
        &mut s,
        &mut r,
        &mut a,
        &mut b,
        &mut sent.iter().copied(),
        &mut now,
        250,
        400_000_000,
    );
    // Nothing out of order, every executed setpoint exactly as sent.
    let executed = check_exact(&log, &sent);
    let inj = (a.inner().stats(), b.inner().stats());
    eprintln!(
        "pty: {:?} after {} simulated s, {executed} executed; host {:?}; box {:?}; faults {:?}",
        s.state(),
        now as f64 * 1e-6,
        s.counters(),
        r.counters(),
        inj
    );
    assert!(inj.0.dropped > 0 && inj.0.corrupted > 0 && inj.1.dropped > 0);
    assert!(r.counters().crc > 0 && r.counters().rejected_other() > 0);
    match s.state() {
        SenderState::Done => {
            assert_eq!(executed, 10_000);
            assert_eq!(r.state(), BoxState::Ready);
        }
        // Otherwise a controlled stop with its reason.
        other => {
            assert_eq!(r.state(), BoxState::Faulted, "host ended {other:?}");
            assert_ne!(r.fault(), FaultCode::None);
        }
    }
}

#[test]
fn serial_transport_over_a_pty_reads_nothing_as_zero_and_carries_frames() {
    use urplan_driver::frame::{Decoded, FrameDecoder, MAX_FRAME, encode};
    use urplan_driver::serial::SerialTransport;
    let (mut a, mut b) = TTYPort::pair().expect("a pseudo-terminal pair");
    a.set_timeout(Duration::from_millis(1)).unwrap();
    b.set_timeout(Duration::from_millis(1)).unwrap();
    let (mut a, mut b) = (SerialTransport::new(a), SerialTransport::new(b));
    let mut buf = [0u8; 256];
    // Nothing sent: a timeout reads as "nothing now".
    assert_eq!(b.read(&mut buf).unwrap(), 0);
    let f = Frame {
        header: Header {
            version: VERSION,
            epoch: 1,
            seq: 2,
            ack: 3,
        },
        msg: Msg::Heartbeat,
    };
    let mut out = [0u8; MAX_FRAME];
    let n = encode(&f, &mut out).unwrap();
    for _ in 0..3 {
        assert_eq!(a.write(&out[..n]).unwrap(), n);
    }
    let mut d = FrameDecoder::new();
    let mut got = 0;
    for _ in 0..1000 {
        let k = b.read(&mut buf).unwrap();
        for &x in &buf[..k] {
            if let Decoded::Frame(g) = d.push(x) {
                assert_eq!(g, f);
                got += 1;
            }
        }
        if got == 3 {
            break;
        }
    }
    assert_eq!(got, 3);
}
