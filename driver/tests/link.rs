//! Sender and box together over an in-memory link, with and without faults.

mod common;

use common::*;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::SeedableRng;
use urplan_driver::msg::*;
use urplan_driver::{
    Duplex, FaultConfig, FaultInjector, JointSetpoint, Paced, Sender, SenderState, SetpointError,
};

fn sender(rate: u16) -> Sender<32> {
    Sender::new(&host_cfg(rate), 1).unwrap()
}

#[test]
fn a_clean_link_completes_the_stream_exactly() {
    for rate in [125, 500] {
        let d: Duplex<4096> = Duplex::new();
        let (mut a, mut b) = d.ends();
        let (mut s, mut r) = (sender(rate), rx(rate));
        let sent = motion(1000, rate);
        let mut now = 0;
        let log = run(
            &mut s,
            &mut r,
            &mut a,
            &mut b,
            &mut sent.iter().copied(),
            &mut now,
            250,
            60_000_000,
        );
        assert_eq!(s.state(), SenderState::Done, "rate {rate}");
        assert_eq!(check_exact(&log, &sent), 1000);
        assert_eq!(r.state(), BoxState::Ready);
        assert_eq!(
            r.counters().underruns,
            0,
            "rate {rate}: the buffer never ran dry"
        );
        assert_eq!(s.counters().retransmitted, 0);
        // Executed one per control period.
        let period = u64::from(r.period_us());
        assert!(log.windows(2).all(|w| w[1].at_us - w[0].at_us == period));
    }
}

#[test]
fn flow_control_never_overflows_the_box() {
    let d: Duplex<65536> = Duplex::new();
    let (mut a, mut b) = d.ends();
    let (mut s, mut r) = (sender(125), rx(125));
    let sent = motion(500, 125);
    let mut now = 0;
    // The sender is polled far more often than the box consumes.
    run(
        &mut s,
        &mut r,
        &mut a,
        &mut b,
        &mut sent.iter().copied(),
        &mut now,
        50,
        60_000_000,
    );
    assert_eq!(s.state(), SenderState::Done);
    assert_eq!(r.counters().buffer_full, 0);
}

#[test]
fn faults_on_both_directions_never_break_order_or_content() {
    for seed in 0..6u64 {
        let d: Duplex<65536> = Duplex::new();
        let (a, b) = d.ends();
        let cfg = FaultConfig {
            drop: 0.01,
            duplicate: 0.01,
            corrupt: 0.005,
            split: 0.3,
            delay: 0.05,
            max_delay_us: 3000,
        };
        let mut a: FaultInjector<_, _, 1024> =
            FaultInjector::new(a, Xoshiro256PlusPlus::seed_from_u64(seed), cfg);
        let mut b: FaultInjector<_, _, 1024> =
            FaultInjector::new(b, Xoshiro256PlusPlus::seed_from_u64(seed + 100), cfg);
        let (mut s, mut r) = (sender(125), rx(125));
        let sent = motion(2000, 125);
        let mut now = 0;
        let log = run(
            &mut s,
            &mut r,
            &mut a,
            &mut b,
            &mut sent.iter().copied(),
            &mut now,
            250,
            120_000_000,
        );
        check_exact(&log, &sent);
        let st = s.state();
        eprintln!(
            "seed {seed}: {st:?}, {} executed, {:?}, box {:?}",
            log.len(),
            s.counters(),
            r.counters()
        );
        match st {
            SenderState::Done => assert_eq!(log.len(), 2000),
            SenderState::Faulted(FaultCode::Watchdog) => assert_eq!(r.state(), BoxState::Faulted),
            other => panic!(
                "seed {seed}: ended {other:?} at {now} µs, {} executed\n{:?}\n{:?}\n{:?}",
                log.len(),
                s.counters(),
                r.counters(),
                r.state()
            ),
        }
        assert!(
            s.counters().retransmitted > 0,
            "seed {seed}: faults forced retransmissions"
        );
        assert!(r.counters().crc + r.counters().rejected_other() > 0);
    }
}

#[test]
fn stop_mid_stream_ends_in_a_controlled_stop() {
    let d: Duplex<4096> = Duplex::new();
    let (mut a, mut b) = d.ends();
    let (mut s, mut r) = (sender(125), rx(125));
    let sent = motion(1000, 125);
    let mut src = sent.iter().copied();
    let mut now = 0;
    let mut log = Vec::new();
    while log.len() < 100 {
        s.poll(now, &mut a, &mut src).unwrap();
        r.poll(now, &mut b, |e| log.push(*e)).unwrap();
        now += 250;
    }
    s.stop();
    let end = now + 5_000_000;
    let rest = run(&mut s, &mut r, &mut a, &mut b, &mut src, &mut now, 250, end);
    assert!(
        rest.len() < 5,
        "at most what was in flight before the Stop ran: {}",
        rest.len()
    );
    assert_eq!(s.state(), SenderState::Stopped);
    assert_eq!(r.state(), BoxState::Stopped);
    log.extend(rest);
    check_exact(&log, &sent);
}

#[test]
fn a_silent_box_is_noticed_and_a_silent_host_faults_the_box() {
    let d: Duplex<4096> = Duplex::new();
    let (mut a, mut b) = d.ends();
    let (mut s, mut r) = (sender(125), rx(125));
    let sent = motion(1000, 125);
    let mut src = sent.iter().copied();
    let mut now = 0;
    let mut log = Vec::new();
    while log.len() < 50 {
        s.poll(now, &mut a, &mut src).unwrap();
        r.poll(now, &mut b, |e| log.push(*e)).unwrap();
        now += 250;
    }
    // Cut the wire both ways: each end polls a dead transport.
    let (dead_a, dead_b): (Duplex<16>, Duplex<16>) = (Duplex::new(), Duplex::new());
    let (mut da, _) = dead_a.ends();
    let (_, mut db) = dead_b.ends();
    let t0 = now;
    while now < t0 + 1_000_000 {
        s.poll(now, &mut da, &mut src).unwrap();
        r.poll(now, &mut db, |e| log.push(*e)).unwrap();
        now += 250;
    }
    assert_eq!(s.state(), SenderState::LinkLost);
    assert_eq!(r.state(), BoxState::Faulted);
    assert_eq!(r.fault(), FaultCode::Watchdog);
    check_exact(&log, &sent);
    // Reconnect with a new epoch and re-arm: the box then takes a new stream from where it is.
    s.reconnect();
    assert_eq!(s.epoch(), 2);
    s.rearm();
    let q0 = r.q();
    let back: Vec<JointSetpoint> = (0..50)
        .map(|_| JointSetpoint {
            q: q0,
            duration_us: 8000,
        })
        .collect();
    let end = now + 10_000_000;
    let log2 = run(
        &mut s,
        &mut r,
        &mut a,
        &mut b,
        &mut back.iter().copied(),
        &mut now,
        250,
        end,
    );
    assert_eq!(s.state(), SenderState::Done);
    assert_eq!(log2.len(), 50);
}

#[test]
fn the_sender_refuses_setpoints_outside_the_limits_naming_the_joint() {
    let cases: [(usize, f32, u32); 2] = [(2, 3.3, 1_000_000), (1, 0.05, 8000)];
    for (joint, value, dur) in cases {
        let d: Duplex<4096> = Duplex::new();
        let (mut a, mut b) = d.ends();
        let (mut s, mut r) = (sender(125), rx(125));
        let mut q = [0.0; 6];
        q[joint] = value;
        let src = vec![
            JointSetpoint {
                q: [0.0; 6],
                duration_us: 8000,
            },
            JointSetpoint {
                q,
                duration_us: dur,
            },
        ];
        let mut now = 0;
        let log = run(
            &mut s,
            &mut r,
            &mut a,
            &mut b,
            &mut src.into_iter(),
            &mut now,
            250,
            5_000_000,
        );
        match s.state() {
            SenderState::Aborted(SetpointError::OutOfRange {
                index: 1, joint: j, ..
            }) if joint == 2 => {
                assert_eq!(j, 2)
            }
            SenderState::Aborted(SetpointError::TooFast {
                index: 1,
                joint: j,
                speed,
                limit,
            }) if joint == 1 => {
                assert_eq!(j, 1);
                assert!((speed - 6.25).abs() < 1e-3 && limit == VEL[1]);
            }
            other => panic!("joint {joint}: {other:?}"),
        }
        assert!(
            log.is_empty(),
            "the first setpoint waits for its successor and is dropped with it"
        );
        assert_eq!(
            r.counters().limit_rejections,
            0,
            "nothing invalid reached the box"
        );
    }
}

#[test]
fn sequence_wrap_around_in_a_stream() {
    let d: Duplex<4096> = Duplex::new();
    let (mut a, mut b) = d.ends();
    let mut cfg = host_cfg(500);
    cfg.base_seq = 65_400;
    let mut s: Sender<32> = Sender::new(&cfg, 3).unwrap();
    let mut r = rx(500);
    let sent = motion(400, 500);
    let mut now = 0;
    let log = run(
        &mut s,
        &mut r,
        &mut a,
        &mut b,
        &mut sent.iter().copied(),
        &mut now,
        250,
        30_000_000,
    );
    assert_eq!(s.state(), SenderState::Done);
    assert_eq!(check_exact(&log, &sent), 400);
    assert_eq!(log.last().unwrap().seq, 65_400u16.wrapping_add(400));
}

#[test]
fn a_stream_faster_than_the_line_underruns_and_holds_but_completes() {
    // 500 Hz of 40-byte frames needs 200 kbit/s: at 115 200 baud the box runs dry and holds.
    let d: Duplex<4096> = Duplex::new();
    let (a, b) = d.ends();
    let mut a = Paced::new(a, 115_200);
    let mut b = Paced::new(b, 115_200);
    let (mut s, mut r) = (sender(500), rx(500));
    let sent = motion(1000, 500);
    let mut now = 0;
    let log = run(
        &mut s,
        &mut r,
        &mut a,
        &mut b,
        &mut sent.iter().copied(),
        &mut now,
        100,
        60_000_000,
    );
    assert_eq!(s.state(), SenderState::Done);
    assert_eq!(check_exact(&log, &sent), 1000);
    assert!(r.counters().underruns > 0);
    let span = log.last().unwrap().at_us - log[0].at_us;
    // About 40 bytes × 10 bits / 115 200 baud = 3.5 ms a setpoint, not 2 ms.
    assert!(span > 3_000_000, "span {span} µs");
}

#[test]
fn the_box_refuses_a_host_with_wider_limits() {
    let d: Duplex<4096> = Duplex::new();
    let (mut a, mut b) = d.ends();
    let mut cfg = host_cfg(125);
    cfg.velocity_limits[4] = 7.0;
    let mut s: Sender<32> = Sender::new(&cfg, 1).unwrap();
    let mut r = rx(125);
    let mut now = 0;
    run(
        &mut s,
        &mut r,
        &mut a,
        &mut b,
        &mut core::iter::empty(),
        &mut now,
        250,
        2_000_000,
    );
    assert_eq!(
        s.state(),
        SenderState::Refused(NakReason::LimitsExceedBox { joint: 4 })
    );
}

#[test]
fn an_empty_stream_is_done_after_the_handshake() {
    let d: Duplex<4096> = Duplex::new();
    let (mut a, mut b) = d.ends();
    let (mut s, mut r) = (sender(125), rx(125));
    let mut now = 0;
    run(
        &mut s,
        &mut r,
        &mut a,
        &mut b,
        &mut core::iter::empty(),
        &mut now,
        250,
        2_000_000,
    );
    assert_eq!(s.state(), SenderState::Done);
    assert_eq!(r.state(), BoxState::Ready);
}

/// Streams `n` setpoints at `rate` over a 115 200-baud line (each direction
/// through its own seeded fault injector); returns the sender's end state,
/// the box and the executed log.
fn faulty_stream(
    n: usize,
    rate: u16,
    baud: u32,
    drop: f32,
    corrupt: f32,
    seed: u64,
) -> (
    SenderState,
    Sender<32>,
    urplan_driver::Receiver<32>,
    Vec<urplan_driver::Executed>,
    Vec<JointSetpoint>,
) {
    let d: Duplex<65536> = Duplex::new();
    let (a, b) = d.ends();
    let cfg = FaultConfig {
        drop,
        corrupt,
        ..Default::default()
    };
    let a: FaultInjector<_, _, 1024> =
        FaultInjector::new(a, Xoshiro256PlusPlus::seed_from_u64(seed), cfg);
    let b: FaultInjector<_, _, 1024> =
        FaultInjector::new(b, Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5eed), cfg);
    let mut a = Paced::new(a, baud);
    let mut b = Paced::new(b, baud);
    let (mut s, mut r) = (sender(rate), rx(rate));
    let sent = motion(n, rate);
    let mut now = 0;
    let period = 1_000_000 / u64::from(rate);
    let log = run(
        &mut s,
        &mut r,
        &mut a,
        &mut b,
        &mut sent.iter().copied(),
        &mut now,
        100,
        3 * n as u64 * period + 10_000_000,
    );
    (s.state(), s, r, log, sent)
}

#[test]
fn realistic_byte_faults_never_stop_a_long_stream() {
    // 0.1 % of bytes dropped and 0.05 % corrupted, each way: a 36-byte frame
    // is lost about once in 19. Every seed must deliver all 10 000
    // setpoints, in order, unchanged, at the control rate.
    for (rate, baud) in [(125u16, 115_200u32), (500, 460_800)] {
        for seed in 0..4u64 {
            let (st, s, r, log, sent) = faulty_stream(10_000, rate, baud, 0.001, 0.0005, seed);
            assert_eq!(
                st,
                SenderState::Done,
                "{rate} Hz seed {seed}: {} executed, {:?}, box {:?}",
                log.len(),
                s.counters(),
                r.counters()
            );
            assert_eq!(check_exact(&log, &sent), 10_000, "{rate} Hz seed {seed}");
            assert_eq!(r.counters().watchdog_stops, 0);
            assert!(
                r.counters().crc + r.counters().rejected_other() > 0,
                "{rate} Hz seed {seed}: the faults did hit frames"
            );
            assert_eq!(
                r.counters().underruns,
                0,
                "{rate} Hz seed {seed}: the box never held mid-motion"
            );
        }
    }
}

#[test]
fn extreme_byte_faults_end_in_a_safe_stop() {
    // 5 % of bytes dropped and 1 % corrupted each way lose ~9 frames in 10;
    // 30 % dropped loses all of them. The stream cannot complete: the link
    // must end in a watchdog stop (or never start), with nothing executed
    // out of order or changed.
    for (drop, corrupt) in [(0.05f32, 0.01f32), (0.3, 0.0)] {
        for seed in 0..4u64 {
            let (st, _s, r, log, sent) = faulty_stream(10_000, 125, 115_200, drop, corrupt, seed);
            check_exact(&log, &sent);
            assert!(log.len() < 10_000, "drop {drop} seed {seed}: completed");
            assert_ne!(st, SenderState::Done);
            match r.state() {
                BoxState::Faulted => assert_eq!(r.fault(), FaultCode::Watchdog),
                // Never got a session, or never a setpoint: it never moved.
                BoxState::Idle | BoxState::Ready => assert!(log.is_empty()),
                other => panic!("drop {drop} seed {seed}: box {other:?}, sender {st:?}"),
            }
        }
    }
}
