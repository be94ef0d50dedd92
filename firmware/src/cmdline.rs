//! The firmware's arguments: the semihosting command line
//! (`SYS_GET_CMDLINE`; QEMU gives it the `-semihosting-config arg=...`
//! words joined by spaces). The first word names the program; `ethernet`
//! selects the Ethernet application, whose settings follow as `key=value`
//! words (see [`EthConfig`]); anything else, or no command line, runs the
//! UART application.

use core::sync::atomic::{AtomicBool, Ordering};

use smoltcp::wire::Ipv4Address;

/// Bytes of command line kept.
const CMDLINE_BYTES: usize = 384;

static mut CMDLINE: [u8; CMDLINE_BYTES] = [0; CMDLINE_BYTES];
static TAKEN: AtomicBool = AtomicBool::new(false);

/// The command line, or `None` if the host gave none (or it was read already).
pub fn read() -> Option<&'static str> {
    if TAKEN.swap(true, Ordering::AcqRel) {
        return None;
    }
    let buf = &raw mut CMDLINE;
    // SAFETY: the flag lets this line run once: the only reference to CMDLINE.
    let buf: &'static mut [u8; CMDLINE_BYTES] = unsafe { &mut *buf };
    let block = [buf.as_mut_ptr() as usize, CMDLINE_BYTES];
    // SAFETY: SYS_GET_CMDLINE writes at most `block[1]` bytes to `block[0]`
    // (our buffer) and the length it wrote to `block[1]`.
    let r = unsafe { cortex_m_semihosting::syscall(cortex_m_semihosting::nr::GET_CMDLINE, &block) };
    if r != 0 {
        return None;
    }
    let n = block[1].min(CMDLINE_BYTES);
    core::str::from_utf8(&buf[..n])
        .ok()
        .map(|s| s.trim_end_matches('\0').trim())
}

/// What the Ethernet application is told (every word `key=value`; the defaults in brackets).
#[derive(Clone, Copy, Debug)]
pub struct EthConfig<'a> {
    /// `rate=`: the controller rate, Hz: 125 or 500 [125].
    pub rate: u32,
    /// `ip=`: this board's address on a /24 [10.0.2.15, QEMU's user network].
    pub ip: Ipv4Address,
    /// `gateway=` [10.0.2.2].
    pub gateway: Ipv4Address,
    /// `robot=`: the robot's address [10.0.2.2: QEMU's user network's host].
    pub robot: Ipv4Address,
    /// `rtde=`: its RTDE port [30004].
    pub rtde_port: u16,
    /// `secondary=`: its secondary-interface port [30002].
    pub secondary_port: u16,
    /// `reverse=`: the port this board serves the reverse interface on [50001].
    pub reverse_port: u16,
    /// `program_host=`: the address the robot's program must dial to reach
    /// the reverse port [this board's `ip`]; behind QEMU's user network, the
    /// host side of the port forward.
    pub program_host: &'a str,
    /// `program_port=`: the port it must dial [`reverse`]; behind the user
    /// network, the forwarded one.
    pub program_port: u16,
    /// `timeout_ms=`: the program's read timeout for each next message [100].
    pub timeout_ms: i32,
    /// `overrun_us=`: a message later than this after its due time is a
    /// period the board could not keep: it stops the robot [one period].
    pub overrun_us: u32,
}

/// A word of the command line that is not a setting, or a bad value: the word.
#[derive(Clone, Copy, Debug)]
pub struct BadArg<'a>(pub &'a str);

fn ip(v: &str) -> Option<Ipv4Address> {
    let mut o = [0u8; 4];
    let mut it = v.split('.');
    for b in &mut o {
        *b = it.next()?.parse().ok()?;
    }
    it.next()
        .is_none()
        .then(|| Ipv4Address::new(o[0], o[1], o[2], o[3]))
}

impl<'a> EthConfig<'a> {
    /// The settings from the words after `ethernet`.
    pub fn parse(words: impl Iterator<Item = &'a str>) -> Result<Self, BadArg<'a>> {
        let mut c = EthConfig {
            rate: 125,
            ip: Ipv4Address::new(10, 0, 2, 15),
            gateway: Ipv4Address::new(10, 0, 2, 2),
            robot: Ipv4Address::new(10, 0, 2, 2),
            rtde_port: urplan_driver::ur::RTDE_PORT,
            secondary_port: urplan_driver::ur::SECONDARY_PORT,
            reverse_port: urplan_driver::ur::REVERSE_PORT,
            program_host: "",
            program_port: 0,
            timeout_ms: 100,
            overrun_us: 0,
        };
        for w in words {
            let (k, v) = w.split_once('=').ok_or(BadArg(w))?;
            let bad = || BadArg(w);
            match k {
                "rate" => {
                    c.rate = v
                        .parse()
                        .ok()
                        .filter(|r| *r == 125 || *r == 500)
                        .ok_or_else(bad)?
                }
                "ip" => c.ip = ip(v).ok_or_else(bad)?,
                "gateway" => c.gateway = ip(v).ok_or_else(bad)?,
                "robot" => c.robot = ip(v).ok_or_else(bad)?,
                "rtde" => c.rtde_port = v.parse().map_err(|_| bad())?,
                "secondary" => c.secondary_port = v.parse().map_err(|_| bad())?,
                "reverse" => c.reverse_port = v.parse().map_err(|_| bad())?,
                "program_host" => c.program_host = v,
                "program_port" => c.program_port = v.parse().map_err(|_| bad())?,
                "timeout_ms" => c.timeout_ms = v.parse().map_err(|_| bad())?,
                "overrun_us" => c.overrun_us = v.parse().map_err(|_| bad())?,
                _ => return Err(bad()),
            }
        }
        if c.program_port == 0 {
            c.program_port = c.reverse_port;
        }
        if c.overrun_us == 0 {
            c.overrun_us = 1_000_000 / c.rate;
        }
        Ok(c)
    }

    /// The control period, µs.
    pub fn period_us(&self) -> u32 {
        1_000_000 / self.rate
    }
}
