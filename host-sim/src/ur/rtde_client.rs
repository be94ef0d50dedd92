//! An RTDE client over std TCP: the handshake (protocol 2, controller
//! version, output recipe, start) and reading every data package.

use serde_json::{Value, json};
use std::io::{ErrorKind, Read, Write};
use std::net::{IpAddr, SocketAddr, TcpStream, ToSocketAddrs};
use std::time::Duration;
use urplan_driver::ur::rtde::{
    Field, MAX_PACKET, Origin, PROTOCOL_VERSION, Packet, Recipe, RobotState, names_csv, packet_size,
};

/// Resolves `host:port` to the first address.
pub fn resolve(host: &str, port: u16) -> Result<SocketAddr, String> {
    (host, port)
        .to_socket_addrs()
        .map_err(|e| format!("{host}:{port}: {e}"))?
        .next()
        .ok_or_else(|| format!("{host}:{port}: no address"))
}

/// Reads one whole packet into `buf`; returns its size. Names what was
/// short or bad: a closed connection, a truncated packet, the size or type byte.
pub fn read_packet(stream: &mut impl Read, buf: &mut [u8; MAX_PACKET]) -> Result<usize, String> {
    read_full(stream, &mut buf[..3], 0, 3)?;
    let size = packet_size(&buf[..3]).map_err(|e| e.to_string())?;
    if size > buf.len() {
        return Err(format!(
            "RTDE bytes 0-1 (size): {size} exceeds this client's {MAX_PACKET}-byte buffer"
        ));
    }
    read_full(stream, &mut buf[3..size], 3, size)?;
    Ok(size)
}

fn read_full(
    stream: &mut impl Read,
    out: &mut [u8],
    before: usize,
    total: usize,
) -> Result<(), String> {
    let mut got = 0;
    while got < out.len() {
        match stream.read(&mut out[got..]) {
            Ok(0) if before + got == 0 => {
                return Err("RTDE: the robot closed the connection".into());
            }
            Ok(0) => {
                return Err(format!(
                    "RTDE: truncated packet: the connection closed after {} of {total} bytes",
                    before + got
                ));
            }
            Ok(n) => got += n,
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                return Err(format!(
                    "RTDE: no data for the read timeout ({} of {total} bytes of a packet)",
                    before + got
                ));
            }
            Err(e) => return Err(format!("RTDE: {e}")),
        }
    }
    Ok(())
}

/// A subscribed RTDE connection.
pub struct RtdeClient {
    stream: TcpStream,
    recipe: Recipe,
    state: RobotState,
    buf: Box<[u8; MAX_PACKET]>,
    /// The controller version (major, minor, bugfix, build).
    pub controller: [u32; 4],
    /// Text messages the robot sent, in order.
    pub messages: Vec<String>,
}

impl RtdeClient {
    /// Connects to `addr`, negotiates protocol 2 and subscribes to
    /// [`Field::STATE`] at `frequency` Hz; `timeout` bounds every read.
    pub fn connect(addr: SocketAddr, frequency: f64, timeout: Duration) -> Result<Self, String> {
        let stream = TcpStream::connect_timeout(&addr, timeout)
            .map_err(|e| format!("RTDE: cannot connect to {addr}: {e}"))?;
        stream
            .set_read_timeout(Some(timeout))
            .map_err(|e| format!("RTDE: {e}"))?;
        let _ = stream.set_nodelay(true);
        let mut c = Self {
            stream,
            recipe: Recipe {
                id: 0,
                fields: heapless::Vec::new(),
            },
            state: RobotState::default(),
            buf: Box::new([0; MAX_PACKET]),
            controller: [0; 4],
            messages: Vec::new(),
        };
        c.send(&Packet::RequestProtocolVersion {
            version: PROTOCOL_VERSION,
        })?;
        match c.reply(b'V')? {
            (Some(true), _) => {}
            _ => return Err("RTDE: the robot refused protocol version 2".into()),
        }
        c.send(&Packet::GetControllerVersion)?;
        c.reply(b'v')?;
        let mut names = [0u8; 256];
        let names = names_csv(&Field::STATE, &mut names).map_err(|e| e.to_string())?;
        c.send(&Packet::SetupOutputs { frequency, names })?;
        c.reply(b'O')?;
        c.send(&Packet::Start)?;
        match c.reply(b'S')? {
            (Some(true), _) => {}
            _ => return Err("RTDE: the robot refused to start streaming".into()),
        }
        Ok(c)
    }

    /// Bytes of one data package of the subscribed recipe (header, recipe id, fields).
    pub fn package_len(&self) -> usize {
        4 + self.recipe.data_len()
    }

    /// The local address of the connection (the PC's address as the robot sees it).
    pub fn local_ip(&self) -> Result<IpAddr, String> {
        self.stream
            .local_addr()
            .map(|a| a.ip())
            .map_err(|e| format!("RTDE: {e}"))
    }

    fn send(&mut self, p: &Packet<'_>) -> Result<(), String> {
        let mut out = [0u8; 512];
        let n = p.encode(&mut out).map_err(|e| e.to_string())?;
        self.stream
            .write_all(&out[..n])
            .map_err(|e| format!("RTDE: send: {e}"))
    }

    /// Waits for the reply of type `kind`, keeping text messages; returns the
    /// accepted flag where the reply has one.
    fn reply(&mut self, kind: u8) -> Result<(Option<bool>, ()), String> {
        loop {
            let n = read_packet(&mut self.stream, &mut self.buf)?;
            let p = Packet::decode(&self.buf[..n], Origin::Robot).map_err(|e| e.to_string())?;
            match p {
                Packet::TextMessage { message, .. } => self.messages.push(message.to_string()),
                Packet::ProtocolVersionReply { accepted } if kind == b'V' => {
                    return Ok((Some(accepted), ()));
                }
                Packet::ControllerVersion {
                    major,
                    minor,
                    bugfix,
                    build,
                } if kind == b'v' => {
                    self.controller = [major, minor, bugfix, build];
                    return Ok((None, ()));
                }
                Packet::SetupOutputsReply { recipe, types } if kind == b'O' => {
                    self.recipe = Recipe::from_reply(recipe, types, &Field::STATE)
                        .map_err(|e| e.to_string())?;
                    return Ok((None, ()));
                }
                Packet::StartReply { accepted } if kind == b'S' => {
                    return Ok((Some(accepted), ()));
                }
                _ => {
                    return Err(format!(
                        "RTDE: expected the reply '{}', got a packet of type '{}'",
                        kind as char, self.buf[2] as char
                    ));
                }
            }
        }
    }

    /// Reads packets up to the next data package and returns the state it gives.
    pub fn next_state(&mut self) -> Result<RobotState, String> {
        loop {
            let n = read_packet(&mut self.stream, &mut self.buf)?;
            match Packet::decode(&self.buf[..n], Origin::Robot).map_err(|e| e.to_string())? {
                Packet::DataPackage { recipe, data } => {
                    self.state
                        .update(&self.recipe, recipe, data)
                        .map_err(|e| e.to_string())?;
                    return Ok(self.state);
                }
                Packet::TextMessage { message, .. } => self.messages.push(message.to_string()),
                _ => {
                    return Err(format!(
                        "RTDE: expected a data package, got a packet of type '{}'",
                        self.buf[2] as char
                    ));
                }
            }
        }
    }
}

/// A state as the JSON object `urplan ur state` prints.
pub fn state_json(s: &RobotState) -> Value {
    json!({
        "timestamp": s.timestamp,
        "actual_q": s.actual_q,
        "actual_qd": s.actual_qd,
        "target_q": s.target_q,
        "robot_mode": s.robot_mode,
        "safety_mode": s.safety_mode,
        "runtime_state": s.runtime_state,
    })
}
