//! The simulated robot's RTDE server (protocol version 2), one thread a client.
//!
//! - Version 2 only (`V` with another version is refused); controller version
//!   5.11.1 at 500 Hz, 3.15.7 at 125 Hz.
//! - Outputs: one recipe a connection (a new setup replaces it while paused),
//!   any readable field of the guide's catalogue, at 1 Hz up to the robot's
//!   rate. A name the catalogue lacks or cannot read is `NOT_FOUND`; then,
//!   as for a frequency out of range or a package above the 65 535 bytes a
//!   packet can carry, the recipe id is 0 and a text message says why.
//! - Inputs: any number of recipes (ids 1, 2, …), which may share fields; a
//!   field another client writes is `IN_USE`, a name the catalogue lacks or cannot write
//!   `NOT_FOUND`, and such a recipe gets id 0. A data package on an input
//!   recipe takes effect at once (the robot's [`Robot::apply_inputs`]);
//!   the fields are released when the client disconnects.
//! - A trailing comma after the last name adds no field (ur_rtde sends one).
//! - Start needs at least one recipe; pause stops the outputs. The robot's
//!   text messages go to every started client.

use std::io::{ErrorKind, Read};
use std::net::TcpStream;
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};
use urplan_driver::ur::rtde::{
    Field, IN_USE, MAX_WIRE_PACKET, NOT_FOUND, Origin, PROTOCOL_VERSION, Packet, RtdeFramer, Value,
    data_len, emit_data, parse_data,
};

use super::robot::Robot;
use super::{Shared, lock, write_all_nb};

/// What the server locks per input field: the field itself.
pub type InputKey = Field;

/// One client's recipes.
struct Session {
    id: u64,
    outputs: Option<Vec<Field>>,
    period: Duration,
    inputs: Vec<Vec<Field>>,
    streaming: bool,
}

/// The reply to a setup request: recipe id, per-name types, and why it failed.
fn setup_types(
    names: &str,
    ok: impl Fn(Field) -> Result<(), &'static str>,
) -> (Vec<Option<Field>>, String, Option<String>) {
    let mut fields = Vec::new();
    let mut types = Vec::new();
    let mut why = None;
    // A trailing comma adds no field: SDU's ur_rtde sends one, and robots accept it.
    let names = names.strip_suffix(',').unwrap_or(names);
    for n in names.split(',') {
        match Field::from_name(n).map(|f| (f, ok(f))) {
            Some((f, Ok(()))) => {
                fields.push(Some(f));
                types.push(f.ty().name());
            }
            Some((_, Err(t))) => {
                fields.push(None);
                types.push(t);
                why.get_or_insert_with(|| format!("'{n}' is {t}"));
            }
            None => {
                fields.push(None);
                types.push(NOT_FOUND);
                why.get_or_insert_with(|| format!("'{n}' is not an RTDE field"));
            }
        }
    }
    (fields, types.join(","), why)
}

fn send(s: &mut TcpStream, p: &Packet<'_>) -> bool {
    let mut out = vec![0u8; MAX_WIRE_PACKET];
    match p.encode(&mut out) {
        Ok(n) => write_all_nb(s, &out[..n]),
        Err(_) => false,
    }
}

fn send_text(s: &mut TcpStream, m: &str) -> bool {
    let msg: String = m.chars().take(200).collect();
    send(
        s,
        &Packet::TextMessage {
            message: &msg,
            source: "urplan sim",
            level: 3,
        },
    )
}

impl Session {
    /// Handles one client packet; `false` ends the connection.
    fn handle(&mut self, p: &Packet<'_>, s: &mut TcpStream, shared: &Shared) -> bool {
        let rate = shared.cfg().rate;
        match *p {
            Packet::RequestProtocolVersion { version } => send(
                s,
                &Packet::ProtocolVersionReply {
                    accepted: version == PROTOCOL_VERSION,
                },
            ),
            Packet::GetControllerVersion => {
                let [major, minor, bugfix, build] = shared.cfg().version();
                send(
                    s,
                    &Packet::ControllerVersion {
                        major,
                        minor,
                        bugfix,
                        build,
                    },
                )
            }
            Packet::SetupOutputs { frequency, names } => {
                let (fields, types, mut why) =
                    setup_types(
                        names,
                        |f| {
                            if f.readable() { Ok(()) } else { Err(NOT_FOUND) }
                        },
                    );
                let all: Option<Vec<Field>> = fields.iter().copied().collect();
                if !(1.0..=f64::from(rate)).contains(&frequency) {
                    why = Some(format!(
                        "frequency {frequency} Hz is outside [1, {rate}] Hz"
                    ));
                }
                if self.streaming {
                    why = Some("outputs cannot be set up while streaming: pause first".into());
                }
                let mut id = 0;
                match (all, why.as_ref()) {
                    (Some(fs), None) if 4 + data_len(&fs) > MAX_WIRE_PACKET => {
                        why = Some(format!(
                            "a data package of these {} fields is {} bytes, above RTDE's {MAX_WIRE_PACKET}",
                            fs.len(),
                            4 + data_len(&fs)
                        ));
                    }
                    (Some(fs), None) => {
                        self.outputs = Some(fs);
                        self.period = Duration::from_secs_f64(1.0 / frequency);
                        id = 1;
                    }
                    _ => {}
                }
                if let Some(w) = &why {
                    send_text(s, &format!("urplan sim: RTDE output setup refused: {w}"));
                }
                send(
                    s,
                    &Packet::SetupOutputsReply {
                        recipe: id,
                        types: &types,
                    },
                )
            }
            Packet::SetupInputs { names } => {
                // A field another client writes is IN_USE; this client's own
                // recipes may share fields (ur_rtde's do).
                let me = self.id;
                let taken: Vec<Field> = lock(&shared.inputs_in_use)
                    .iter()
                    .filter(|(_, owner)| *owner != me)
                    .map(|(f, _)| *f)
                    .collect();
                let (fields, types, why) = setup_types(names, |f| {
                    if !f.writable() {
                        Err(NOT_FOUND)
                    } else if taken.contains(&f) {
                        Err(IN_USE)
                    } else {
                        Ok(())
                    }
                });
                let all: Option<Vec<Field>> = fields.iter().copied().collect();
                let mut id = 0;
                if let (Some(fs), None) = (all, &why) {
                    let mut in_use = lock(&shared.inputs_in_use);
                    // Claimed by another client between the check and now: refuse.
                    if fs
                        .iter()
                        .all(|f| !in_use.iter().any(|(k, o)| k == f && *o != me))
                    {
                        for f in &fs {
                            if !in_use.iter().any(|(k, _)| k == f) {
                                in_use.push((*f, me));
                            }
                        }
                        self.inputs.push(fs);
                        id = u8::try_from(self.inputs.len()).unwrap_or(0);
                    }
                }
                if let Some(w) = &why {
                    send_text(s, &format!("urplan sim: RTDE input setup refused: {w}"));
                }
                send(
                    s,
                    &Packet::SetupInputsReply {
                        recipe: id,
                        types: &types,
                    },
                )
            }
            Packet::Start => {
                self.streaming = self.outputs.is_some() || !self.inputs.is_empty();
                send(
                    s,
                    &Packet::StartReply {
                        accepted: self.streaming,
                    },
                )
            }
            Packet::Pause => {
                self.streaming = false;
                send(s, &Packet::PauseReply { accepted: true })
            }
            Packet::DataPackage { recipe, data } => {
                let Some(fields) = usize::from(recipe)
                    .checked_sub(1)
                    .and_then(|i| self.inputs.get(i))
                else {
                    return send_text(
                        s,
                        &format!(
                            "urplan sim: RTDE: data package for input recipe {recipe}, which is not set up"
                        ),
                    );
                };
                let mut values: Vec<(Field, Value)> = Vec::with_capacity(fields.len());
                match parse_data(fields, data, |f, v| values.push((f, v))) {
                    Ok(()) => {
                        shared.robot().apply_inputs(&values);
                        true
                    }
                    Err(e) => {
                        send_text(s, &format!("urplan sim: RTDE: input recipe {recipe}: {e}"))
                    }
                }
            }
            Packet::TextMessage { message, .. } => {
                shared.say(format!("RTDE client: {message}"));
                true
            }
            _ => send_text(s, "urplan sim: RTDE: a robot's packet sent to the robot"),
        }
    }
}

/// Serves one RTDE client until it disconnects or the sim shuts down.
pub fn serve(mut s: TcpStream, shared: Arc<Shared>) {
    let _ = s.set_nodelay(true);
    let mut session = Session {
        id: shared.connection_id(),
        outputs: None,
        period: Duration::from_secs_f64(1.0 / f64::from(shared.cfg().rate)),
        inputs: Vec::new(),
        streaming: false,
    };
    run(&mut s, &shared, &mut session);
    lock(&shared.inputs_in_use).retain(|(_, owner)| *owner != session.id);
}

fn run(s: &mut TcpStream, shared: &Shared, session: &mut Session) {
    let mut framer = Box::new(RtdeFramer::<MAX_WIRE_PACKET>::new());
    let mut out = vec![0u8; MAX_WIRE_PACKET];
    let mut next = Instant::now();
    let mut said = lock(&shared.messages).len();
    let mut chunk = [0u8; 4096];
    // Non-blocking reads and a high-resolution sleep: a socket read timeout
    // (SO_RCVTIMEO) is rounded to the kernel's tick, too coarse for 2 ms.
    if s.set_nonblocking(true).is_err() {
        return;
    }
    while !shared.shutting_down() {
        let wait = if session.streaming {
            next.saturating_duration_since(Instant::now())
                .min(Duration::from_millis(1))
        } else {
            Duration::from_millis(1)
        };
        match s.read(&mut chunk) {
            Ok(0) => return,
            Ok(n) => {
                let mut rest = &chunk[..n];
                while !rest.is_empty() {
                    let took = framer.push(rest);
                    rest = &rest[took..];
                    loop {
                        let size = match framer.ready() {
                            Ok(Some(size)) => size,
                            Ok(None) => break,
                            Err(e) => {
                                send_text(s, &format!("urplan sim: RTDE: {e}"));
                                return;
                            }
                        };
                        let was = session.streaming;
                        let ok = match Packet::decode(&framer.packet()[..size], Origin::Client) {
                            Ok(p) => session.handle(&p, s, shared),
                            Err(e) => {
                                send_text(s, &format!("urplan sim: RTDE: {e}"));
                                false
                            }
                        };
                        framer.consume(size);
                        if !ok {
                            return;
                        }
                        if session.streaming && !was {
                            next = Instant::now();
                            said = lock(&shared.messages).len();
                        }
                    }
                    if took == 0 {
                        break;
                    }
                }
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => thread::sleep(wait),
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(_) => return,
        }
        if session.streaming {
            let new: Vec<String> = lock(&shared.messages)[said..].to_vec();
            said += new.len();
            for m in new {
                if !send_text(s, &m) {
                    return;
                }
            }
        }
        if let (true, Some(fields)) = (session.streaming, &session.outputs)
            && Instant::now() >= next
        {
            let n = {
                let r: std::sync::MutexGuard<'_, Robot> = shared.robot();
                emit_data(1, fields, |f| r.output(f), &mut out)
            };
            match n {
                Ok(n) if write_all_nb(s, &out[..n]) => {}
                _ => return,
            }
            next += session.period;
            if Instant::now() > next + Duration::from_secs(1) {
                next = Instant::now();
            }
        }
    }
}
