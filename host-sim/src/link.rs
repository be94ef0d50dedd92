//! The serial link to the simulated control box: the driver's sender
//! streaming setpoints over a real pseudo-terminal pair, paced to a baud
//! rate and through the seeded fault injector, in simulated time
//! (`urplan run`, `urplan link-test`).

use core::fmt;
use std::time::Instant;

use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::SeedableRng;
use serde::Serialize;
use urplan_core::kinematics::UR3;
use urplan_driver::frame::{MAX_FRAME, encode};
use urplan_driver::msg::{
    BoxState, Frame, Header, Msg, NakReason, SetpointMsg, VERSION, rad_to_urad,
};
use urplan_driver::{
    ConfigError, Executed, FaultConfig, FaultInjector, JointSetpoint, Paced, Sender, SenderConfig,
    SenderState,
};

use crate::control_box::{ControlBox, fault_text, ur3_config};
use crate::problem::display;
use crate::trajectory::Rate;

/// The standard line rates the default baud is chosen from, slowest first.
pub const STANDARD_BAUDS: [u32; 4] = [115_200, 230_400, 460_800, 921_600];

/// Largest line load the default baud rate is allowed: the setpoint stream
/// may fill at most 80 % (20 % margin for heartbeats and resends).
pub const DEFAULT_MAX_LOAD: f64 = 0.8;

/// The line to the control box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineSettings {
    /// The control rate.
    pub rate: Rate,
    /// Line rate, baud (8N1, 10 bits a byte); 0 for unlimited; `None`: the
    /// slowest of [`STANDARD_BAUDS`] the stream fills to at most [`DEFAULT_MAX_LOAD`].
    pub baud: Option<u32>,
    /// Chance that a byte is dropped, each direction, 0..1.
    pub fault_drop: f64,
    /// Chance that a byte has a bit flipped, each direction, 0..1.
    pub fault_corrupt: f64,
}

impl Default for LineSettings {
    /// 125 Hz, the default baud, no faults.
    fn default() -> Self {
        Self {
            rate: Rate::Cb3,
            baud: None,
            fault_drop: 0.0,
            fault_corrupt: 0.0,
        }
    }
}

impl LineSettings {
    /// Checks the fault probabilities.
    pub fn check(&self) -> Result<(), LinkError> {
        for (option, p) in [
            ("--fault-drop", self.fault_drop),
            ("--fault-corrupt", self.fault_corrupt),
        ] {
            if !(p.is_finite() && (0.0..=1.0).contains(&p)) {
                return Err(LinkError::Probability { option, value: p });
            }
        }
        Ok(())
    }

    /// The control rate, Hz, as the link's configuration takes it.
    pub fn rate_hz(&self) -> u16 {
        self.rate.hz() as u16
    }

    /// The line rate for streaming `motion`: the one given, or the slowest
    /// standard rate the stream fills to at most [`DEFAULT_MAX_LOAD`].
    pub fn baud_for(&self, motion: &[JointSetpoint]) -> u32 {
        if let Some(b) = self.baud {
            return b;
        }
        let bytes = setpoint_frame_bytes(motion);
        STANDARD_BAUDS
            .into_iter()
            .find(|&b| line_load(bytes, self.rate_hz(), b) <= DEFAULT_MAX_LOAD)
            .unwrap_or(STANDARD_BAUDS[STANDARD_BAUDS.len() - 1])
    }

    /// The stream set-up for this line, a seed, the robot's position and the line rate.
    pub fn setup(&self, seed: u64, initial_q: [f32; 6], baud: u32) -> StreamSetup {
        StreamSetup {
            rate: self.rate_hz(),
            baud,
            fault_drop: self.fault_drop,
            fault_corrupt: self.fault_corrupt,
            seed,
            initial_q,
        }
    }
}

/// Why a stream could not run.
#[derive(Debug)]
#[non_exhaustive]
pub enum LinkError {
    /// A fault probability outside `[0, 1]`.
    Probability {
        /// The option.
        option: &'static str,
        /// The value given.
        value: f64,
    },
    /// No pseudo-terminal pair.
    Pty(serialport::Error),
    /// The sender refused its limits.
    Sender(urplan_driver::limits::LimitsError),
    /// The simulated box refused its configuration.
    Box(ConfigError),
    /// Reading or writing the host's end of the pty.
    HostIo(std::io::Error),
    /// Reading or writing the box's end of the pty.
    BoxIo(std::io::Error),
}

impl fmt::Display for LinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LinkError::Probability { option, value } => {
                write!(f, "{option}: {value} is not a probability in [0, 1]")
            }
            LinkError::Pty(e) => write!(f, "pseudo-terminal pair: {e}"),
            LinkError::Sender(e) => write!(f, "sender: {e}"),
            LinkError::Box(e) => write!(f, "control box: {e}"),
            LinkError::HostIo(e) => write!(f, "host pty: {e}"),
            LinkError::BoxIo(e) => write!(f, "box pty: {e}"),
        }
    }
}

impl std::error::Error for LinkError {}

/// How a stream ended.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum LinkOutcome {
    /// Every setpoint executed.
    Completed,
    /// The box stopped itself (watchdog, a limit).
    ControlledStop(String),
    /// The sender gave up.
    Aborted(String),
    /// Neither: where the sender and the box were left.
    Ended {
        /// The sender's state.
        sender: SenderState,
        /// The box's state.
        box_state: BoxState,
    },
}

impl fmt::Display for LinkOutcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LinkOutcome::Completed => f.write_str("completed"),
            LinkOutcome::ControlledStop(reason) => write!(f, "controlled stop: {reason}"),
            LinkOutcome::Aborted(e) => write!(f, "aborted: {e}"),
            LinkOutcome::Ended { sender, box_state } => write!(
                f,
                "ended with the {} and the box {}",
                sender_text(*sender),
                box_text(*box_state)
            ),
        }
    }
}

/// Mean bytes on the wire of the setpoint frames of `motion`, counted as the
/// sender frames them but with every header field at its longest varint
/// (epoch, sequence and ack 3 bytes each), so the figure is an upper bound
/// of the stream's first transmissions.
pub fn setpoint_frame_bytes(motion: &[JointSetpoint]) -> f64 {
    if motion.is_empty() {
        return 0.0;
    }
    let mut buf = [0u8; MAX_FRAME];
    let total: usize = motion
        .iter()
        .enumerate()
        .map(|(k, sp)| {
            let q = sp.q.map(|x| rad_to_urad(x).unwrap_or(i32::MAX));
            let frame = Frame {
                header: Header {
                    version: VERSION,
                    epoch: u16::MAX,
                    seq: u16::MAX,
                    ack: u16::MAX,
                },
                msg: Msg::Setpoint(SetpointMsg {
                    q,
                    duration_us: sp.duration_us,
                    last: k + 1 == motion.len(),
                }),
            };
            encode(&frame, &mut buf).unwrap_or(MAX_FRAME)
        })
        .sum();
    total as f64 / motion.len() as f64
}

/// Fraction of a line of `baud` (8N1: 10 bits a byte) that `bytes` a
/// setpoint at `rate_hz` fill; 0 for an unlimited line (`baud` 0).
pub fn line_load(bytes: f64, rate_hz: u16, baud: u32) -> f64 {
    if baud == 0 {
        0.0
    } else {
        bytes * 10.0 * f64::from(rate_hz) / f64::from(baud)
    }
}

/// A smooth motion within the UR3's limits: joint j follows a sine at 40 %
/// of its speed limit, one setpoint per control period, starting at zero.
pub fn synthetic_motion(n: u32, rate_hz: u16) -> Vec<JointSetpoint> {
    let dt = 1.0 / f64::from(rate_hz);
    let v = UR3.limits.velocity;
    (1..=n)
        .map(|k| {
            let t = f64::from(k) * dt;
            let q = std::array::from_fn(|j| {
                let w = 0.8 + 0.1 * j as f64;
                (0.4 * f64::from(v[j]) / w * (w * t).sin()) as f32
            });
            JointSetpoint {
                q,
                duration_us: 1_000_000 / u32::from(rate_hz),
            }
        })
        .collect()
}

/// What a stream measured.
#[derive(Clone, Debug, Serialize)]
pub struct LinkReport {
    /// Setpoints sent (first transmissions).
    pub sent: u64,
    /// Setpoints the box accepted.
    pub accepted: u64,
    /// Setpoints executed.
    pub executed: u64,
    /// Frames the box rejected for their CRC.
    pub rejected_crc: u64,
    /// Frames the box rejected otherwise (COBS, size, version, payload, trailing, stale).
    pub rejected_other: u64,
    /// Duplicate setpoints the box dropped.
    pub duplicates: u64,
    /// Setpoints that reached the box ahead of order (a gap before them), kept aside.
    pub gaps: u64,
    /// Executed setpoints whose sequence did not follow the previous one.
    pub out_of_order_executed: u64,
    /// Executed setpoints that differ from the one streamed at that place.
    pub mismatched: u64,
    /// How it ended.
    #[serde(serialize_with = "display")]
    pub outcome: LinkOutcome,
    /// Mean bytes on the wire of a setpoint frame.
    pub bytes_per_setpoint: f64,
    /// Control periods the box held position mid-motion for want of a setpoint.
    pub holds: u64,
    /// Setpoint frames sent again (go-back-N) or repeated after a loss.
    pub resent: u64,
    /// Simulated duration, s.
    pub sim_s: f64,
    /// Time from the first executed setpoint's control tick to the end of
    /// the last one's period, s (0 when nothing was executed).
    #[serde(rename = "executed_duration_s")]
    pub executed_s: f64,
    /// Nominal duration of the executed setpoints (count × period) over
    /// [`Self::executed_s`]: 1.0 when the box kept the control rate, 0 when
    /// nothing was executed.
    pub pace: f64,
    /// Wall-clock time, s.
    pub wall_s: f64,
    /// Host → box frames written to the pty per wall-clock second.
    pub frames_per_s: f64,
}

fn exact(e: &Executed, want: &JointSetpoint) -> bool {
    let q: Option<Vec<i32>> = want.q.iter().map(|&x| rad_to_urad(x)).collect();
    q.is_some_and(|q| q[..] == e.setpoint.q[..]) && e.setpoint.duration_us == want.duration_us
}

/// How to stream: the line and its faults, and where the robot stands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StreamSetup {
    /// Control rate, Hz.
    pub rate: u16,
    /// Simulated line rate, baud; 0 for unlimited.
    pub baud: u32,
    /// Chance that a byte is dropped, each direction.
    pub fault_drop: f64,
    /// Chance that a byte has a bit flipped, each direction.
    pub fault_corrupt: f64,
    /// Seed of the fault injectors and the session epoch.
    pub seed: u64,
    /// Joint positions of the robot when the stream starts, rad.
    pub initial_q: [f32; 6],
}

/// Streams `motion` with the driver's sender through a real pty pair, paced
/// to the baud rate and through the fault injectors, to the simulated
/// control box, in simulated time; returns what was measured and every
/// setpoint the box executed. `progress` is told the setpoints executed
/// so far, every 0.1 s of simulated time.
pub fn stream_over_pty(
    motion: &[JointSetpoint],
    a: &StreamSetup,
    progress: Option<&dyn Fn(u64)>,
) -> Result<(LinkReport, Vec<Executed>), LinkError> {
    let (host, bx) = urplan_driver::serial::pty_pair().map_err(LinkError::Pty)?;
    let faults = FaultConfig {
        drop: a.fault_drop as f32,
        corrupt: a.fault_corrupt as f32,
        ..Default::default()
    };
    let host_rng = Xoshiro256PlusPlus::seed_from_u64(a.seed);
    let box_rng = Xoshiro256PlusPlus::seed_from_u64(a.seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut host = Paced::new(
        FaultInjector::<_, _, 1024>::new(host, host_rng, faults),
        a.baud,
    );
    let bx = Paced::new(
        FaultInjector::<_, _, 1024>::new(bx, box_rng, faults),
        a.baud,
    );
    let scfg = SenderConfig::new(UR3.limits.position, UR3.limits.velocity, a.rate);
    let mut sender: Sender<64> =
        Sender::new(&scfg, (a.seed & 0xffff) as u16).map_err(LinkError::Sender)?;
    let mut box_cfg = ur3_config(a.rate);
    box_cfg.initial_q = a.initial_q;
    let mut cb = ControlBox::new(bx, &box_cfg).map_err(LinkError::Box)?;
    let mut src = motion.iter().copied();
    let period = 1_000_000 / u64::from(a.rate);
    let nominal = motion.len() as u64 * period;
    let t_end = 10 * nominal + 10_000_000;
    let dt = 100;
    let wall = Instant::now();
    let mut now = 0u64;
    let mut settle: Option<u64> = None;
    while now < t_end {
        let st = sender
            .poll(now, &mut host, &mut src)
            .map_err(LinkError::HostIo)?;
        cb.poll(now).map_err(LinkError::BoxIo)?;
        if !matches!(
            st,
            SenderState::Connecting | SenderState::Streaming | SenderState::Stopping
        ) {
            if now >= *settle.get_or_insert(now + 300_000) {
                break;
            }
        } else {
            settle = None;
        }
        if let Some(tell) = progress
            && now.is_multiple_of(100_000)
        {
            tell(cb.executed().len() as u64);
        }
        now += dt;
    }
    if let Some(tell) = progress {
        tell(cb.executed().len() as u64);
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let log = cb.executed();
    let mut out_of_order = 0;
    for w in log.windows(2) {
        if w[1].seq != w[0].seq.wrapping_add(1) {
            out_of_order += 1;
        }
    }
    let mismatched = log
        .iter()
        .enumerate()
        .filter(|(k, e)| motion.get(*k).is_none_or(|m| !exact(e, m)))
        .count();
    let c = *cb.counters();
    let sc = *sender.counters();
    let outcome = match (sender.state(), fault_text(cb.fault())) {
        (SenderState::Done, _) if log.len() == motion.len() => LinkOutcome::Completed,
        (_, Some(reason)) => LinkOutcome::ControlledStop(reason),
        (SenderState::Aborted(e), None) => LinkOutcome::Aborted(e.to_string()),
        (sender, None) => LinkOutcome::Ended {
            sender,
            box_state: cb.state(),
        },
    };
    // From the first executed tick to the end of the last executed period.
    let span = match (log.first(), log.last()) {
        (Some(f), Some(l)) => (l.at_us - f.at_us + period) as f64,
        _ => 0.0,
    };
    let nominal_span = (log.len() as u64 * period) as f64;
    let report = LinkReport {
        sent: sc.setpoints,
        accepted: c.accepted,
        executed: log.len() as u64,
        rejected_crc: c.crc,
        rejected_other: c.rejected_other(),
        duplicates: c.duplicates,
        gaps: c.gaps,
        out_of_order_executed: out_of_order,
        mismatched: mismatched as u64,
        outcome,
        bytes_per_setpoint: if sc.setpoints > 0 {
            sc.setpoint_bytes as f64 / sc.setpoints as f64
        } else {
            0.0
        },
        holds: c.underruns,
        resent: sc.retransmitted + sc.repeated,
        sim_s: now as f64 * 1e-6,
        executed_s: span * 1e-6,
        pace: if span > 0.0 { nominal_span / span } else { 0.0 },
        wall_s,
        frames_per_s: if wall_s > 0.0 {
            sc.frames as f64 / wall_s
        } else {
            0.0
        },
    };
    Ok((report, cb.executed().to_vec()))
}

/// The sender's state in words.
pub fn sender_text(s: SenderState) -> String {
    match s {
        SenderState::Connecting => "sender still connecting".into(),
        SenderState::Streaming => "sender still streaming".into(),
        SenderState::Done => "stream done".into(),
        SenderState::Stopping => "sender stopping".into(),
        SenderState::Stopped => "box stopped at the sender's request".into(),
        SenderState::Faulted(code) => format!(
            "box reporting a fault ({})",
            fault_text(code).unwrap_or_else(|| "no code".into())
        ),
        SenderState::Refused(r) => format!("session refused by the box ({})", nak_text(r)),
        SenderState::Aborted(e) => format!("stream aborted ({e})"),
        SenderState::LinkLost => "link lost (no frame from the box within the timeout)".into(),
    }
}

fn nak_text(r: NakReason) -> String {
    match r {
        NakReason::Gap => "sequence gap".into(),
        NakReason::BufferFull => "buffer full".into(),
        NakReason::NoSession => "no session".into(),
        NakReason::Stopped => "stopped".into(),
        NakReason::Faulted => "faulted".into(),
        NakReason::PositionLimit { joint } => format!("joint {} position limit", joint + 1),
        NakReason::VelocityLimit { joint } => format!("joint {} speed limit", joint + 1),
        NakReason::RateMismatch => "control rate not supported".into(),
        NakReason::LimitsExceedBox { joint } => {
            format!("joint {} limits wider than the box's", joint + 1)
        }
        NakReason::BadStop => "stop without deceleration".into(),
    }
}

/// The control box's state in words.
pub fn box_text(s: BoxState) -> &'static str {
    match s {
        BoxState::Idle => "idle (no session)",
        BoxState::Ready => "ready, at rest",
        BoxState::Running => "running",
        BoxState::Holding => "holding position mid-motion",
        BoxState::Stopping => "stopping",
        BoxState::Stopped => "stopped on request",
        BoxState::Faulted => "faulted",
    }
}
