//! Bad input at the box, each with its expected outcome.

mod common;

use common::*;
use urplan_driver::frame::{CRC, MAX_FRAME};
use urplan_driver::msg::*;

const E: u16 = 5;

fn open(rate: u16) -> (urplan_driver::Receiver<32>, u64) {
    let mut r = rx(rate);
    r.receive(0, &hello(E, 100, rate));
    assert_eq!(r.state(), BoxState::Ready);
    (r, 0)
}

fn cobs_frame(payload: &[u8]) -> Vec<u8> {
    let mut out = vec![0u8; payload.len() + payload.len() / 254 + 2];
    let n = cobs::encode(payload, &mut out);
    out.truncate(n);
    out.push(0);
    out
}

fn with_crc(body: &[u8]) -> Vec<u8> {
    let mut p = body.to_vec();
    p.extend_from_slice(&CRC.checksum(body).to_le_bytes());
    p
}

#[test]
fn empty_frames_and_repeated_zeros_are_ignored() {
    let (mut r, _) = open(125);
    r.receive(1, &[0, 0, 0, 0]);
    let c = *r.counters();
    assert_eq!(c.empty, 4);
    assert_eq!(c.crc + c.rejected_other(), 0);
    r.receive(2, &bytes(E, 101, sp([0; 6], 8000, false)));
    assert_eq!(r.counters().accepted, 1);
}

#[test]
fn garbage_before_the_first_frame_costs_one_rejection_then_resyncs() {
    let mut r = rx(125);
    let mut b = vec![0x13, 0x37, 0xde, 0xad, 0xbe, 0xef];
    b.extend(hello(E, 100, 125));
    r.receive(0, &b);
    let c = *r.counters();
    // The garbage and the Hello share one frame (no 0x00 between): rejected once.
    assert_eq!(c.crc + c.cobs + c.too_short, 1);
    assert_eq!(r.state(), BoxState::Idle);
    r.receive(1, &hello(E, 100, 125));
    assert_eq!(r.state(), BoxState::Ready);
    // With a 0x00 before the frame, only the garbage is lost.
    let mut r = rx(125);
    let mut b = vec![0x13, 0x37, 0xde, 0xad, 0];
    b.extend(hello(E, 100, 125));
    r.receive(0, &b);
    assert_eq!(r.state(), BoxState::Ready);
}

#[test]
fn truncated_frames_are_rejected() {
    let (mut r, _) = open(125);
    let f = bytes(E, 101, sp([1000; 6], 8000, false));
    for cut in 1..f.len() - 1 {
        let mut t = f[..cut].to_vec();
        t.push(0);
        r.receive(1, &t);
    }
    let c = *r.counters();
    assert_eq!(c.accepted, 0);
    assert_eq!(c.crc + c.cobs + c.too_short, (f.len() - 2) as u64);
}

#[test]
fn an_oversize_frame_is_counted_once_and_its_tail_skipped() {
    let (mut r, _) = open(125);
    let mut b = vec![0x41u8; 3 * MAX_FRAME];
    // A valid frame glued to the oversize one's tail is part of it, and lost.
    b.extend(bytes(E, 101, sp([0; 6], 8000, false)));
    // The next frame after the 0x00 is accepted.
    b.extend(bytes(E, 101, sp([0; 6], 8000, false)));
    r.receive(1, &b);
    let c = *r.counters();
    assert_eq!(c.oversize, 1);
    assert_eq!(c.crc + c.cobs, 0);
    assert_eq!(c.accepted, 1);
}

#[test]
fn good_crc_over_a_bad_payload_is_malformed() {
    let (mut r, _) = open(125);
    // Version 1, epoch, seq, ack, then message tag 200: no such message.
    r.receive(1, &cobs_frame(&with_crc(&[VERSION, 5, 1, 0, 200])));
    // A Setpoint cut short.
    r.receive(1, &cobs_frame(&with_crc(&[VERSION, 5, 1, 0, 1, 3])));
    assert_eq!(r.counters().malformed, 2);
    assert_eq!(r.counters().accepted, 0);
}

#[test]
fn trailing_bytes_after_a_good_frame_are_rejected() {
    let (mut r, _) = open(125);
    let f = Frame {
        header: Header {
            version: VERSION,
            epoch: E,
            seq: 101,
            ack: 0,
        },
        msg: sp([0; 6], 8000, false),
    };
    let mut raw = [0u8; 128];
    let mut body = postcard::to_slice(&f, &mut raw).unwrap().to_vec();
    body.push(0x7f);
    r.receive(1, &cobs_frame(&with_crc(&body)));
    assert_eq!(r.counters().trailing, 1);
    assert_eq!(r.counters().accepted, 0);
}

#[test]
fn an_unknown_version_is_rejected() {
    let (mut r, _) = open(125);
    r.receive(1, &cobs_frame(&with_crc(&[2, 5, 1, 0, 3])));
    assert_eq!(r.counters().version, 1);
}

#[test]
fn a_bad_crc_is_rejected() {
    let (mut r, _) = open(125);
    let f = Frame {
        header: Header {
            version: VERSION,
            epoch: E,
            seq: 101,
            ack: 0,
        },
        msg: sp([0; 6], 8000, false),
    };
    let mut raw = [0u8; 128];
    let mut p = with_crc(postcard::to_slice(&f, &mut raw).unwrap());
    p[6] ^= 0x10;
    r.receive(1, &cobs_frame(&p));
    assert_eq!(r.counters().crc, 1);
}

#[test]
fn an_out_of_range_setpoint_makes_a_protective_stop_naming_the_joint() {
    let (mut r, mut now) = open(125);
    let mut q = [0; 6];
    q[2] = 3_200_000; // elbow limit is ±π
    r.receive(1, &bytes(E, 101, sp(q, 1_000_000, false)));
    let out = drain(&mut r, 1);
    assert!(naks(&out).contains(&(101, NakReason::PositionLimit { joint: 2 })));
    assert!(out.iter().any(|f| f.msg
        == Msg::Fault {
            code: FaultCode::PositionLimit { joint: 2 }
        }));
    assert_eq!(r.fault(), FaultCode::PositionLimit { joint: 2 });
    let mut log = Vec::new();
    ticks(&mut r, &mut now, 3, &mut log);
    assert_eq!(r.state(), BoxState::Faulted);
    assert!(log.is_empty());
}

#[test]
fn a_too_fast_setpoint_makes_a_protective_stop_naming_the_joint() {
    let (mut r, mut now) = open(125);
    // Joint 4 (index 3) may do 2π rad/s: 8 ms allow 50 265 µrad, plus 1 µrad
    // of rounding slack; 50 267 is too far.
    let mut q = [0; 6];
    q[3] = 50_000;
    r.receive(1, &bytes(E, 101, sp(q, 8000, false)));
    q[3] = 100_267;
    r.receive(2, &bytes(E, 102, sp(q, 8000, false)));
    assert_eq!(r.counters().accepted, 1);
    assert_eq!(r.counters().limit_rejections, 1);
    assert_eq!(r.fault(), FaultCode::VelocityLimit { joint: 3 });
    let mut log = Vec::new();
    ticks(&mut r, &mut now, 10, &mut log);
    assert_eq!(r.state(), BoxState::Faulted);
    assert!(
        log.is_empty(),
        "the buffered setpoint is discarded by the stop"
    );
}

#[test]
fn a_nan_setpoint_cannot_leave_the_sender() {
    // NaN has no µrad encoding: the sender refuses it, naming the joint.
    use urplan_driver::{Duplex, JointSetpoint, Sender, SenderState, SetpointError};
    let d: Duplex<4096> = Duplex::new();
    let (mut a, mut b) = d.ends();
    let mut s: Sender<32> = Sender::new(&host_cfg(125), 9).unwrap();
    let mut r = rx(125);
    let mut q = [0.0; 6];
    q[4] = f32::NAN;
    let mut src = vec![
        JointSetpoint {
            q: [0.0; 6],
            duration_us: 8000,
        },
        JointSetpoint {
            q,
            duration_us: 8000,
        },
    ]
    .into_iter();
    let mut now = 0;
    run(
        &mut s, &mut r, &mut a, &mut b, &mut src, &mut now, 1000, 2_000_000,
    );
    assert_eq!(
        s.state(),
        SenderState::Aborted(SetpointError::NotFinite { index: 1, joint: 4 })
    );
    assert_eq!(r.counters().limit_rejections, 0);
    assert_eq!(r.state(), BoxState::Stopped);
}

#[test]
fn duplicates_reordering_and_gaps() {
    let (mut r, mut now) = open(125);
    let f = |seq: u16, x: i32| bytes(E, seq, sp([x; 6], 8000, false));
    r.receive(1, &f(101, 1000));
    r.receive(1, &f(101, 1000)); // duplicate
    r.receive(1, &f(103, 3000)); // ahead: 102 missing; kept aside, not executed
    let out = drain(&mut r, 1);
    assert_eq!(naks(&out), vec![(102, NakReason::Gap)]);
    assert_eq!(r.counters().accepted, 1);
    r.receive(1, &f(102, 2000)); // the missing one: 102 and the kept 103 go in, in order
    assert_eq!(r.counters().accepted, 3);
    r.receive(1, &f(103, 3000)); // resent: now a duplicate
    r.receive(1, &f(100, 0)); // stale (the Hello's sequence)
    let c = *r.counters();
    assert_eq!((c.accepted, c.duplicates, c.gaps), (3, 3, 1));
    // Ahead beyond the free slots: refused as overflow, not kept.
    r.receive(1, &f(103 + 40, 0));
    assert_eq!(r.counters().buffer_full, 1);
    let mut log = Vec::new();
    ticks(&mut r, &mut now, 5, &mut log);
    let seqs: Vec<u16> = log.iter().map(|e| e.seq).collect();
    assert_eq!(seqs, vec![101, 102, 103]);
    assert_eq!(log[2].setpoint.q, [3000; 6]);
}

#[test]
fn sequence_numbers_wrap_around() {
    let mut r = rx(125);
    r.receive(0, &hello(E, 65534, 125));
    for (k, seq) in [65535u16, 0, 1, 2].into_iter().enumerate() {
        r.receive(1, &bytes(E, seq, sp([k as i32 * 100; 6], 8000, false)));
    }
    assert_eq!(r.counters().accepted, 4);
    assert_eq!(r.counters().gaps + r.counters().duplicates, 0);
    let mut now = 0;
    let mut log = Vec::new();
    ticks(&mut r, &mut now, 6, &mut log);
    let seqs: Vec<u16> = log.iter().map(|e| e.seq).collect();
    assert_eq!(seqs, vec![65535, 0, 1, 2]);
}

#[test]
fn a_new_epoch_opens_a_new_session_and_old_frames_are_stale() {
    let (mut r, mut now) = open(125);
    r.receive(1, &bytes(E, 101, sp([1000; 6], 8000, false)));
    r.receive(1, &hello(E + 1, 7, 125));
    assert_eq!(r.session_epoch(), Some(E + 1));
    // The old stream was running: the box stops it, then is ready for the new session.
    let mut log = Vec::new();
    ticks(&mut r, &mut now, 3, &mut log);
    assert_eq!(r.state(), BoxState::Ready);
    r.receive(2, &bytes(E, 102, sp([1000; 6], 8000, false)));
    assert_eq!(r.counters().stale_epoch, 1);
    r.receive(2, &bytes(E + 1, 8, sp(r.q_urad(), 8000, true)));
    ticks(&mut r, &mut now, 2, &mut log);
    assert_eq!(log.last().map(|e| e.seq), Some(8));
}

#[test]
fn silence_mid_motion_holds_then_stops_then_faults_until_rearmed() {
    let (mut r, mut now) = open(125);
    for k in 0..3u16 {
        r.receive(
            now,
            &bytes(E, 101 + k, sp([(k as i32 + 1) * 1000; 6], 8000, false)),
        );
    }
    let mut log = Vec::new();
    ticks(&mut r, &mut now, 4, &mut log);
    assert_eq!(log.len(), 3);
    assert_eq!(r.state(), BoxState::Holding);
    // Watchdog: 100 ms = 12.5 periods at 125 Hz.
    let mut seen = Vec::new();
    for _ in 0..20 {
        ticks(&mut r, &mut now, 1, &mut log);
        if seen.last() != Some(&r.state()) {
            seen.push(r.state());
        }
    }
    assert_eq!(
        seen,
        vec![BoxState::Holding, BoxState::Stopping, BoxState::Faulted]
    );
    assert_eq!(r.fault(), FaultCode::Watchdog);
    assert_eq!(r.counters().watchdog_stops, 1);
    // Setpoints are refused until re-armed.
    r.receive(now, &bytes(E, 104, sp([3000; 6], 8000, false)));
    assert!(naks(&drain(&mut r, now)).contains(&(104, NakReason::Faulted)));
    r.receive(now, &bytes(E, 103, Msg::Rearm));
    assert_eq!(r.state(), BoxState::Ready);
    assert_eq!(r.fault(), FaultCode::None);
    r.receive(now, &bytes(E, 104, sp([3000; 6], 8000, true)));
    ticks(&mut r, &mut now, 2, &mut log);
    assert_eq!(log.last().map(|e| e.seq), Some(104));
}

#[test]
fn stop_in_the_middle_of_a_stream() {
    let (mut r, mut now) = open(500);
    let mut log = Vec::new();
    // Moving joint 1 at 1 rad/s: 2000 µrad per 2 ms.
    for k in 0..10u16 {
        r.receive(
            now,
            &bytes(
                E,
                101 + k,
                sp([(k as i32 + 1) * 2000, 0, 0, 0, 0, 0], 2000, false),
            ),
        );
    }
    ticks(&mut r, &mut now, 4, &mut log);
    assert_eq!(log.len(), 4);
    let q_at_stop = r.q_urad()[0];
    // Stop at 5 rad/s²: from 1 rad/s, 0.2 s and 0.1 rad more.
    r.receive(now, &bytes(E, 110, Msg::Stop { decel: 5_000_000 }));
    assert_eq!(r.state(), BoxState::Stopping);
    ticks(&mut r, &mut now, 200, &mut log);
    assert_eq!(r.state(), BoxState::Stopped);
    assert_eq!(log.len(), 4, "nothing buffered runs after a stop");
    let travelled = r.q_urad()[0] - q_at_stop;
    assert!(
        (99_000..=101_000).contains(&travelled),
        "{travelled} µrad while stopping"
    );
    r.receive(now, &bytes(E, 111, sp([0; 6], 2000, false)));
    assert!(naks(&drain(&mut r, now)).contains(&(111, NakReason::Stopped)));
}

#[test]
fn hello_outside_the_box_limits_or_rate_is_refused() {
    let mut r = rx(125);
    let mut l = limits();
    l.velocity[5] += 1;
    r.receive(
        0,
        &bytes(
            E,
            0,
            Msg::Hello {
                rate_hz: 125,
                limits: l,
            },
        ),
    );
    r.receive(0, &hello(E, 0, 500));
    assert_eq!(r.state(), BoxState::Idle);
    assert_eq!(r.counters().hello_refused, 2);
}

#[test]
fn frames_without_a_session_are_stale() {
    let mut r = rx(125);
    r.receive(0, &bytes(E, 1, sp([0; 6], 8000, false)));
    r.receive(0, &bytes(E, 1, Msg::Heartbeat));
    assert_eq!(r.counters().stale_epoch, 2);
    assert_eq!(r.counters().accepted, 0);
}

#[test]
fn box_messages_sent_to_the_box_are_unexpected() {
    let (mut r, _) = open(125);
    r.receive(
        1,
        &bytes(
            E,
            1,
            Msg::Fault {
                code: FaultCode::Watchdog,
            },
        ),
    );
    assert_eq!(r.counters().unexpected, 1);
}

#[test]
fn heartbeats_do_not_feed_the_setpoint_watchdog() {
    let (mut r, mut now) = open(125);
    r.receive(now, &bytes(E, 101, sp([1000; 6], 8000, false)));
    let mut log = Vec::new();
    for _ in 0..30 {
        ticks(&mut r, &mut now, 1, &mut log);
        r.receive(now, &bytes(E, 101, Msg::Heartbeat));
    }
    assert_eq!(log.len(), 1);
    assert_eq!(r.state(), BoxState::Faulted);
    assert_eq!(r.fault(), FaultCode::Watchdog);
    // The session itself is alive: the box still answers.
    assert_eq!(r.session_epoch(), Some(E));
}

#[test]
fn a_motion_ended_by_its_last_setpoint_has_no_watchdog_but_the_next_one_does() {
    let (mut r, mut now) = open(125);
    r.receive(now, &bytes(E, 101, sp([1000; 6], 8000, true)));
    let mut log = Vec::new();
    ticks(&mut r, &mut now, 50, &mut log);
    assert_eq!((log.len(), r.state()), (1, BoxState::Ready));
    r.receive(now, &bytes(E, 102, sp([2000; 6], 8000, false)));
    ticks(&mut r, &mut now, 50, &mut log);
    assert_eq!(r.fault(), FaultCode::Watchdog);
}

#[test]
fn extreme_times_do_not_panic() {
    use urplan_driver::{Duplex, Sender};
    let d: Duplex<4096> = Duplex::new();
    let (mut a, mut b) = d.ends();
    let mut s: Sender<32> = Sender::new(&host_cfg(125), 1).unwrap();
    let mut r = rx(125);
    let sent = motion(100, 125);
    let mut src = sent.iter().copied();
    for now in [
        0,
        1,
        u64::MAX / 2,
        u64::MAX - 10_000,
        u64::MAX - 1,
        u64::MAX,
        u64::MAX,
    ] {
        s.poll(now, &mut a, &mut src).unwrap();
        r.poll(now, &mut b, |_| {}).unwrap();
    }
    // Time going backwards is the caller's bug, but must not panic either.
    for now in [5, 0] {
        s.poll(now, &mut a, &mut src).unwrap();
        r.poll(now, &mut b, |_| {}).unwrap();
    }
}
