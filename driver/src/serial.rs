//! The serial-port transport (feature `std`): any `std::io::Read + Write`
//! port, such as a `serialport` port or a pseudo-terminal from
//! `serialport::TTYPort::pair()`, as a non-blocking [`Transport`].

use std::io::{ErrorKind, Read, Write};

use crate::transport::Transport;

/// Wraps a port whose reads time out (serialport ports do): a timeout or
/// `WouldBlock` reads as "nothing now" (`Ok(0)`), `Interrupted` is retried.
/// Set the port's timeout short (e.g. 0–1 ms) so a poll does not stall.
pub struct SerialTransport<P> {
    port: P,
}

impl<P: Read + Write> SerialTransport<P> {
    /// Wraps `port`.
    pub fn new(port: P) -> Self {
        Self { port }
    }
    /// The wrapped port.
    pub fn port(&mut self) -> &mut P {
        &mut self.port
    }
    /// Unwraps the port.
    pub fn into_inner(self) -> P {
        self.port
    }
}

/// Opens the serial device at `path` at `baud` with a 1 ms read timeout.
pub fn open(
    path: &str,
    baud: u32,
) -> Result<SerialTransport<Box<dyn serialport::SerialPort>>, serialport::Error> {
    let port = serialport::new(path, baud)
        .timeout(std::time::Duration::from_millis(1))
        .open()?;
    Ok(SerialTransport::new(port))
}

fn idle(e: &std::io::Error) -> bool {
    matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::WouldBlock)
}

impl<P: Read + Write> Transport for SerialTransport<P> {
    type Error = std::io::Error;

    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        loop {
            match self.port.write(buf) {
                Ok(n) => return Ok(n),
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(e) if idle(&e) => return Ok(0),
                Err(e) => return Err(e),
            }
        }
    }

    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        loop {
            match self.port.read(buf) {
                Ok(n) => return Ok(n),
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(e) if idle(&e) => return Ok(0),
                Err(e) => return Err(e),
            }
        }
    }
}

/// One end of a pseudo-terminal pair made by [`pty_pair`], for simulations
/// in simulated time: it counts what it writes and reads only what the other
/// end has written (blocking up to the port timeout until the kernel hands
/// it over), so a simulation never races the kernel's buffering.
pub struct PtyEnd {
    port: serialport::TTYPort,
    written: std::rc::Rc<std::cell::Cell<u64>>,
    peer_written: std::rc::Rc<std::cell::Cell<u64>>,
    read: u64,
}

impl Transport for PtyEnd {
    type Error = std::io::Error;

    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        let n = self.port.write(buf)?;
        self.written.set(self.written.get() + n as u64);
        Ok(n)
    }

    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        let outstanding = self.peer_written.get() - self.read;
        if outstanding == 0 {
            return Ok(0);
        }
        let k = buf
            .len()
            .min(usize::try_from(outstanding).unwrap_or(usize::MAX));
        let n = self.port.read(&mut buf[..k])?;
        self.read += n as u64;
        Ok(n)
    }
}

/// A connected pseudo-terminal pair (`serialport::TTYPort::pair()`), each
/// end with a 2 s read timeout, as [`PtyEnd`]s: (host end, box end).
pub fn pty_pair() -> Result<(PtyEnd, PtyEnd), serialport::Error> {
    use serialport::SerialPort;
    let (mut a, mut b) = serialport::TTYPort::pair()?;
    a.set_timeout(std::time::Duration::from_secs(2))?;
    b.set_timeout(std::time::Duration::from_secs(2))?;
    let (aw, bw) = (
        std::rc::Rc::new(std::cell::Cell::new(0)),
        std::rc::Rc::new(std::cell::Cell::new(0)),
    );
    Ok((
        PtyEnd {
            port: a,
            written: aw.clone(),
            peer_written: bw.clone(),
            read: 0,
        },
        PtyEnd {
            port: b,
            written: bw,
            peer_written: aw,
            read: 0,
        },
    ))
}
