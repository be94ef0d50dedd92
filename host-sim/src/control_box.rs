//! A simulated UR control box: the driver's [`Receiver`] over any transport,
//! executing accepted setpoints at the control rate (125 Hz CB3, 500 Hz
//! e-Series), tracking the executed joint positions, reporting `Status`,
//! and enforcing the watchdog and the joint limits (protective stop naming
//! the joint).
//!
//! ```no_run
//! # use urplan_host_sim::control_box::{ControlBox, ur3_config};
//! # fn demo<T: urplan_driver::Transport>(link: T) {
//! let mut cb = ControlBox::new(link, &ur3_config(500)).unwrap();
//! let mut now_us = 0;
//! loop {
//!     cb.poll(now_us).unwrap();
//!     now_us += 250;
//! #   break;
//! }
//! println!("{} setpoints executed, state {:?}", cb.executed().len(), cb.state());
//! # }
//! ```

use urplan_core::kinematics::UR3;
use urplan_driver::msg::{BoxState, FaultCode};
use urplan_driver::{ConfigError, Executed, Receiver, ReceiverConfig, RxCounters, Transport};

/// Setpoint buffer capacity of the simulated box (the slots it may announce).
pub const BOX_SLOTS: usize = 64;

/// A box configuration with the UR3's joint limits at `rate_hz`, otherwise
/// [`ReceiverConfig::new`]'s defaults (32 slots, 100 ms watchdog).
pub fn ur3_config(rate_hz: u16) -> ReceiverConfig {
    ReceiverConfig::new(UR3.limits.position, UR3.limits.velocity, rate_hz)
}

/// The simulated control box.
pub struct ControlBox<T: Transport> {
    link: T,
    rx: Receiver<BOX_SLOTS>,
    executed: Vec<Executed>,
}

impl<T: Transport> ControlBox<T> {
    /// A box at rest, waiting for `Hello` on `link`.
    pub fn new(link: T, cfg: &ReceiverConfig) -> Result<Self, ConfigError> {
        Ok(Self {
            link,
            rx: Receiver::new(cfg)?,
            executed: Vec::new(),
        })
    }

    /// Reads the link, runs the control ticks due by `now_us` (µs, never
    /// decreasing), answers. Executed setpoints are appended to [`Self::executed`].
    pub fn poll(&mut self, now_us: u64) -> Result<(), T::Error> {
        let log = &mut self.executed;
        self.rx.poll(now_us, &mut self.link, |e| log.push(*e))
    }

    /// Every setpoint executed so far, in execution order.
    pub fn executed(&self) -> &[Executed] {
        &self.executed
    }

    /// Forgets the executed log (keeps everything else).
    pub fn clear_executed(&mut self) {
        self.executed.clear();
    }

    /// State.
    pub fn state(&self) -> BoxState {
        self.rx.state()
    }

    /// Why the box stopped on its own ([`FaultCode::None`] if it did not).
    pub fn fault(&self) -> FaultCode {
        self.rx.fault()
    }

    /// The fault as one line of text, `None` without one.
    pub fn fault_reason(&self) -> Option<String> {
        fault_text(self.rx.fault())
    }

    /// Executed joint positions, rad.
    pub fn q(&self) -> [f32; 6] {
        self.rx.q()
    }

    /// What the receiver counted.
    pub fn counters(&self) -> &RxCounters {
        self.rx.counters()
    }

    /// Operator re-arm after a fault or a stop.
    pub fn rearm(&mut self) {
        self.rx.rearm()
    }

    /// The receiver.
    pub fn receiver(&self) -> &Receiver<BOX_SLOTS> {
        &self.rx
    }

    /// The link.
    pub fn link(&mut self) -> &mut T {
        &mut self.link
    }
}

/// A fault code as text: "watchdog", "protective stop: joint 3 position limit", ...
pub fn fault_text(code: FaultCode) -> Option<String> {
    match code {
        FaultCode::None => None,
        FaultCode::Watchdog => Some("watchdog: no setpoint within the timeout".into()),
        FaultCode::PositionLimit { joint } => Some(format!(
            "protective stop: joint {} position limit",
            u32::from(joint) + 1
        )),
        FaultCode::VelocityLimit { joint } => Some(format!(
            "protective stop: joint {} speed limit",
            u32::from(joint) + 1
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use urplan_driver::{Duplex, JointSetpoint, Sender, SenderConfig, SenderState};

    #[test]
    fn executes_a_stream_at_the_control_rate() {
        let d: Duplex<8192> = Duplex::new();
        let (mut host, bx) = d.ends();
        let mut cb = ControlBox::new(bx, &ur3_config(500)).unwrap();
        let scfg = SenderConfig::new(UR3.limits.position, UR3.limits.velocity, 500);
        let mut s: Sender<32> = Sender::new(&scfg, 1).unwrap();
        let sp: Vec<JointSetpoint> = (1..=200)
            .map(|k| JointSetpoint {
                q: [k as f32 * 1e-3; 6],
                duration_us: 2000,
            })
            .collect();
        let mut src = sp.iter().copied();
        let mut now = 0;
        while s.state() != SenderState::Done && now < 5_000_000 {
            s.poll(now, &mut host, &mut src).unwrap();
            cb.poll(now).unwrap();
            now += 250;
        }
        assert_eq!(s.state(), SenderState::Done);
        assert_eq!(cb.executed().len(), 200);
        assert!(
            cb.executed()
                .windows(2)
                .all(|w| w[1].at_us - w[0].at_us == 2000)
        );
        assert!((cb.q()[0] - 0.2).abs() < 1e-6);
        assert_eq!(cb.state(), BoxState::Ready);
        assert_eq!(cb.fault_reason(), None);
    }
}
