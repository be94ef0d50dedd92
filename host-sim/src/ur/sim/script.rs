//! What the simulated robot makes of URScript text sent to its primary or
//! secondary interface: it recognises a program by what it does, not by
//! its bytes, and runs its own model of it.
//!
//! - Text is read statement by statement: `#` comments (outside string
//!   literals), indentation, trailing whitespace and blank lines do not
//!   count, and whitespace between tokens is ignored.
//! - **urplan's program** (`urplan ur script`): the `URPLAN_*` constants
//!   are its parameters (host, port, period, servoj lookahead and gain, the
//!   first read timeout, the multiplier, the speed slack and the joint
//!   limits it checks), and every statement the sim models must be there
//!   (the socket, the 8-integer read, the mode tests, the limit tests, the
//!   `servoj`, the `stopj`, the call). It may call only the functions the
//!   generated program calls; anything else (a `movej`, a `set_digital_out`)
//!   is refused, because the sim would not do it.
//! - **URCL's `external_control.urscript`**, as URCL's driver delivers it
//!   (placeholders filled, `{% if %}` blocks resolved, in headless mode
//!   wrapped in `def externalControl():`): recognised by its structure
//!   (the data dimensions and control modes, the servo/speed/trajectory/
//!   script-command threads, the reverse-socket read), with its parameters
//!   read from the text (the PC's address and three ports, the multipliers,
//!   servoj's lookahead and gain, the ignore speed, stopj's acceleration).
//! - **A setup program** (`sec …():`/`def …():` whose body only calls
//!   `set_payload`, `set_tool_voltage`, `zero_ftsensor`, `set_tcp`,
//!   `set_gravity` with literal arguments): URCL sends these when its
//!   script-command socket is not connected.
//! - Primary-interface commands, as leading lines: `power on`, `power off`,
//!   `set robotmode run` (release the brakes), `set unlock protective stop`,
//!   `stop program`, `pause program`, `resume program` (URCL's primary
//!   client sends these; its headless driver sends `stop program` before its
//!   program).
//!
//! Anything else is refused with a one-line reason.

use urplan_driver::msg::DOF;

/// A program the sim runs, with the parameters it read from the text.
#[derive(Clone, Debug, PartialEq)]
pub enum Program {
    /// urplan's servoj program.
    Urplan(UrplanProgram),
    /// URCL's external-control program.
    ExternalControl(ExternalControl),
    /// A program of setup calls only.
    Setup(Vec<SetupCall>),
}

impl Program {
    /// A short name for messages: `"urplan's program"`, …
    pub fn describe(&self) -> &'static str {
        match self {
            Program::Urplan(_) => "urplan's program",
            Program::ExternalControl(_) => "URCL's external_control program",
            Program::Setup(_) => "a setup program",
        }
    }
}

/// The parameters of urplan's program, as its `URPLAN_*` constants give them.
#[derive(Clone, Debug, PartialEq)]
pub struct UrplanProgram {
    /// The PC's address.
    pub host: String,
    /// The PC's reverse port.
    pub port: u16,
    /// The control period it was written for, s (`URPLAN_PERIOD`).
    pub period: f64,
    /// servoj lookahead_time, s.
    pub lookahead: f64,
    /// servoj gain.
    pub gain: f64,
    /// The first read's timeout, s.
    pub first_timeout: f64,
    /// Joint words are divided by this (`URPLAN_MULT`).
    pub mult: f64,
    /// Allowance of the speed check, rad.
    pub slack: f64,
    /// Lower joint limits it checks, rad.
    pub qmin: [f64; DOF],
    /// Upper joint limits it checks, rad.
    pub qmax: [f64; DOF],
    /// Joint speed limits it checks, rad/s.
    pub vmax: [f64; DOF],
}

impl UrplanProgram {
    /// The controller rate the period implies, Hz: 125 or 500.
    pub fn rate(&self) -> Option<u32> {
        if self.period == 1.0 / 125.0 {
            Some(125)
        } else if self.period == 1.0 / 500.0 {
            Some(500)
        } else {
            None
        }
    }
}

/// The parameters of URCL's external-control program.
#[derive(Clone, Debug, PartialEq)]
pub struct ExternalControl {
    /// The PC's address (`{{SERVER_IP_REPLACE}}`).
    pub host: String,
    /// The reverse interface's port (`{{SERVER_PORT_REPLACE}}`).
    pub reverse_port: u16,
    /// The trajectory-point interface's port.
    pub trajectory_port: u16,
    /// The script-command interface's port.
    pub script_command_port: u16,
    /// `MULT_jointstate`: joint words are divided by it.
    pub mult_jointstate: f64,
    /// `MULT_time`: time words are divided by it.
    pub mult_time: f64,
    /// servoj lookahead_time, s (`{{SERVO_J_REPLACE}}`).
    pub lookahead: f64,
    /// servoj gain.
    pub gain: f64,
    /// Setpoints implying more than this joint speed are ignored, rad/s.
    pub joint_ignore_speed: f64,
    /// stopj's deceleration, rad/s².
    pub stopj_acceleration: f64,
    /// speedj's acceleration, rad/s².
    pub speedj_acceleration: f64,
    /// The tool voltage a `set_tool_voltage(V)` before the program sets, if any.
    pub tool_voltage: Option<f64>,
    /// The program asks for tool communication (`set_tool_communication`), which the sim lacks.
    pub tool_communication: bool,
}

/// One call of a setup program.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SetupCall {
    /// `set_payload(m, [x, y, z])`.
    Payload {
        /// kg.
        mass: f64,
        /// Centre of gravity, flange frame, m.
        cog: [f64; 3],
    },
    /// `set_tool_voltage(v)`.
    ToolVoltage(f64),
    /// `zero_ftsensor()`.
    ZeroFtSensor,
    /// `set_tcp(p[x, y, z, rx, ry, rz])`.
    Tcp([f64; 6]),
    /// `set_gravity([x, y, z])`.
    Gravity([f64; 3]),
}

/// A primary-interface command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    /// `power on`.
    PowerOn,
    /// `power off`.
    PowerOff,
    /// `set robotmode run`: release the brakes.
    BrakeRelease,
    /// `set unlock protective stop`.
    UnlockProtectiveStop,
    /// `stop program`.
    StopProgram,
    /// `pause program`.
    PauseProgram,
    /// `resume program`.
    ResumeProgram,
}

impl Command {
    fn parse(squeezed: &str) -> Option<Self> {
        Some(match squeezed {
            "poweron" => Command::PowerOn,
            "poweroff" => Command::PowerOff,
            "setrobotmoderun" => Command::BrakeRelease,
            "setunlockprotectivestop" => Command::UnlockProtectiveStop,
            "stopprogram" => Command::StopProgram,
            "pauseprogram" => Command::PauseProgram,
            "resumeprogram" => Command::ResumeProgram,
            _ => return None,
        })
    }
}

/// What a text asks of the robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Received {
    /// Leading primary-interface commands, in order, to apply first.
    pub commands: Vec<Command>,
    /// The program after them, or why there is none that the sim runs
    /// (`None`: the text held only commands).
    pub program: Option<Result<Program, String>>,
}

/// Strips a `#` comment that is outside a string literal.
fn strip_comment(line: &str) -> &str {
    let mut in_string = false;
    for (i, c) in line.char_indices() {
        match c {
            '"' => in_string = !in_string,
            '#' if !in_string => return &line[..i],
            _ => {}
        }
    }
    line
}

/// The text's statements: comment-free, trimmed, non-empty lines.
fn statements(text: &str) -> Vec<&str> {
    text.lines()
        .map(|l| strip_comment(l).trim())
        .filter(|l| !l.is_empty())
        .collect()
}

/// A statement with the whitespace outside string literals removed.
fn squeeze(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut in_string = false;
    for c in s.chars() {
        if c == '"' {
            in_string = !in_string;
        }
        if in_string || !c.is_whitespace() {
            out.push(c);
        }
    }
    out
}

/// The names of the functions a statement calls: identifiers followed by
/// `(` (spaces allowed between), outside string literals, keywords excepted.
fn calls(st: &str) -> Vec<&str> {
    const KEYWORDS: [&str; 7] = ["if", "elif", "while", "not", "and", "or", "return"];
    let b = st.as_bytes();
    let mut out = Vec::new();
    let mut in_string = false;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'"' {
            in_string = !in_string;
            i += 1;
            continue;
        }
        if in_string || !(c.is_ascii_alphabetic() || c == b'_') {
            i += 1;
            continue;
        }
        let start = i;
        while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
            i += 1;
        }
        let name = &st[start..i];
        let mut k = i;
        while k < b.len() && b[k] == b' ' {
            k += 1;
        }
        if k < b.len() && b[k] == b'(' && !KEYWORDS.contains(&name) {
            out.push(name);
        }
    }
    out
}

/// Statements as squeezed strings, and a lookup of `NAME=value` assignments.
struct Text<'a> {
    raw: Vec<&'a str>,
    squeezed: Vec<String>,
}

impl<'a> Text<'a> {
    fn new(stmts: &[&'a str]) -> Self {
        Self {
            raw: stmts.to_vec(),
            squeezed: stmts.iter().map(|s| squeeze(s)).collect(),
        }
    }

    fn has(&self, s: &str) -> bool {
        let want = squeeze(s);
        self.squeezed.contains(&want)
    }

    /// The value of the first assignment `name = …` (a `global` or `local` prefix allowed).
    fn value(&self, name: &str) -> Option<&str> {
        self.squeezed.iter().find_map(|s| {
            let s = s
                .strip_prefix("global")
                .or_else(|| s.strip_prefix("local"))
                .filter(|r| r.starts_with(name))
                .unwrap_or(s);
            s.strip_prefix(name)?.strip_prefix('=')
        })
    }

    fn number(&self, name: &str) -> Result<f64, String> {
        let v = self
            .value(name)
            .ok_or_else(|| format!("no {name} assignment"))?;
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("{name}: '{v}' is not a number"))
    }

    fn list6(&self, name: &str) -> Result<[f64; DOF], String> {
        let v = self
            .value(name)
            .ok_or_else(|| format!("no {name} assignment"))?;
        numbers(
            v.strip_prefix('[')
                .and_then(|r| r.strip_suffix(']'))
                .unwrap_or("?"),
        )
        .and_then(|xs| <[f64; DOF]>::try_from(xs).ok())
        .ok_or_else(|| format!("{name}: '{v}' is not a list of 6 numbers"))
    }
}

/// Comma-separated finite numbers.
fn numbers(s: &str) -> Option<Vec<f64>> {
    s.split(',')
        .map(|x| x.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect()
}

/// Reads a text sent to the robot.
pub fn recognise(text: &str) -> Received {
    let mut stmts = statements(text);
    let mut commands = Vec::new();
    while let Some(c) = stmts.first().and_then(|s| Command::parse(&squeeze(s))) {
        commands.push(c);
        stmts.remove(0);
    }
    if stmts.is_empty() {
        return Received {
            program: commands
                .is_empty()
                .then(|| Err("the text holds no program".into())),
            commands,
        };
    }
    if let Some(bad) = stmts.iter().find(|s| s.contains("{{") || s.contains("{%")) {
        let t: String = bad.chars().take(60).collect();
        return Received {
            commands,
            program: Some(Err(format!(
                "the program has an unfilled template placeholder or tag: '{t}'"
            ))),
        };
    }
    let t = Text::new(&stmts);
    let program = if t.value("URPLAN_HOST").is_some() || t.has("def urplan_servo():") {
        urplan(&t).map(Program::Urplan)
    } else if t.has("REVERSE_INTERFACE_DATA_DIMENSION = 8") {
        external_control(&t).map(Program::ExternalControl)
    } else if let Some(calls) = setup(&t) {
        Ok(Program::Setup(calls))
    } else {
        Err(
            "not a program the sim runs: it runs urplan's program (`urplan ur script`), \
             URCL's external_control program and setup programs (set_payload, set_tool_voltage, \
             zero_ftsensor, set_tcp, set_gravity)"
                .into(),
        )
    };
    Received {
        commands,
        program: Some(program),
    }
}

/// The statements of urplan's program that the sim models; all must be present.
const URPLAN_STATEMENTS: [&str; 14] = [
    "def urplan_servo():",
    r#"if not socket_open(URPLAN_HOST, URPLAN_PORT, "urplan_reverse"):"#,
    "prev = get_actual_joint_positions()",
    "timeout = URPLAN_FIRST_TIMEOUT",
    r#"msg = socket_read_binary_integer(8, "urplan_reverse", timeout)"#,
    "if msg[0] != 8:",
    "elif msg[8] == -2:",
    "elif msg[8] == 0:",
    "elif msg[8] != 1:",
    "timeout = msg[1] / 1000.0",
    "q = [msg[2] / URPLAN_MULT, msg[3] / URPLAN_MULT, msg[4] / URPLAN_MULT, msg[5] / URPLAN_MULT, msg[6] / URPLAN_MULT, msg[7] / URPLAN_MULT]",
    "if q[j] < URPLAN_QMIN[j] or q[j] > URPLAN_QMAX[j]:",
    "elif norm(q[j] - prev[j]) > URPLAN_VMAX[j] * URPLAN_PERIOD + URPLAN_SLACK:",
    "servoj(q, t=URPLAN_PERIOD, lookahead_time=URPLAN_LOOKAHEAD, gain=URPLAN_GAIN)",
];

/// The functions urplan's program calls; the sim models every one.
const URPLAN_CALLS: [&str; 12] = [
    "textmsg",
    "str_cat",
    "to_str",
    "socket_open",
    "popup",
    "get_actual_joint_positions",
    "socket_read_binary_integer",
    "norm",
    "servoj",
    "stopj",
    "socket_close",
    "urplan_servo",
];

fn urplan(t: &Text) -> Result<UrplanProgram, String> {
    let why = |e: String| format!("urplan's program: {e}");
    for s in URPLAN_STATEMENTS
        .iter()
        .chain(["stopj(4.0)", "urplan_servo()"].iter())
    {
        if !t.has(s) {
            return Err(why(format!("the statement '{s}' is missing or changed")));
        }
    }
    for st in &t.raw {
        if let Some(c) = calls(st).into_iter().find(|c| !URPLAN_CALLS.contains(c)) {
            return Err(why(format!(
                "it calls {c}(), which the sim does not model in this program"
            )));
        }
    }
    let host = t.value("URPLAN_HOST").unwrap_or("");
    let host = host
        .strip_prefix('"')
        .and_then(|h| h.strip_suffix('"'))
        .filter(|h| !h.is_empty())
        .ok_or_else(|| why(format!("URPLAN_HOST: {host} is not a quoted address")))?
        .to_string();
    let port = t.value("URPLAN_PORT").unwrap_or("");
    let port = port
        .parse::<u16>()
        .map_err(|_| why(format!("URPLAN_PORT: '{port}' is not a port")))?;
    let p = UrplanProgram {
        host,
        port,
        period: t.number("URPLAN_PERIOD").map_err(why)?,
        lookahead: t.number("URPLAN_LOOKAHEAD").map_err(why)?,
        gain: t.number("URPLAN_GAIN").map_err(why)?,
        first_timeout: t.number("URPLAN_FIRST_TIMEOUT").map_err(why)?,
        mult: t.number("URPLAN_MULT").map_err(why)?,
        slack: t.number("URPLAN_SLACK").map_err(why)?,
        qmin: t.list6("URPLAN_QMIN").map_err(why)?,
        qmax: t.list6("URPLAN_QMAX").map_err(why)?,
        vmax: t.list6("URPLAN_VMAX").map_err(why)?,
    };
    if p.rate().is_none() {
        return Err(why(format!(
            "URPLAN_PERIOD: {} s is neither 0.008 nor 0.002",
            p.period
        )));
    }
    if !(0.03..=0.2).contains(&p.lookahead) {
        return Err(why(format!(
            "lookahead {} s: servoj takes [0.03, 0.2]",
            p.lookahead
        )));
    }
    if !(100.0..=2000.0).contains(&p.gain) {
        return Err(why(format!("gain {}: servoj takes [100, 2000]", p.gain)));
    }
    if p.mult <= 0.0 || p.first_timeout <= 0.0 || p.slack < 0.0 {
        return Err(why(
            "URPLAN_MULT and URPLAN_FIRST_TIMEOUT must be positive, URPLAN_SLACK not negative"
                .into(),
        ));
    }
    Ok(p)
}

/// The structure by which URCL's program is recognised.
const URCL_STATEMENTS: [&str; 13] = [
    "REVERSE_INTERFACE_DATA_DIMENSION = 8",
    "TRAJECTORY_DATA_DIMENSION = 3 * 6 + 1",
    "SCRIPT_COMMAND_DATA_DIMENSION = 28",
    "MODE_STOPPED = -2",
    "MODE_IDLE = 0",
    "MODE_SERVOJ = 1",
    "MODE_SPEEDJ = 2",
    "MODE_FORWARD = 3",
    "thread servoThread():",
    "thread speedThread():",
    "thread trajectoryThread():",
    "thread script_commands():",
    r#"params_mult = socket_read_binary_integer(REVERSE_INTERFACE_DATA_DIMENSION, "reverse_socket", read_timeout)"#,
];

/// The arguments of the first call of `name(` in a squeezed statement.
fn args<'s>(sq: &'s str, name: &str) -> Option<Vec<&'s str>> {
    let at = sq.find(&format!("{name}("))? + name.len() + 1;
    let end = at + sq[at..].rfind(')')?;
    Some(sq[at..end].split(',').collect())
}

/// Host and port of the socket URCL's program opens under `socket`.
fn socket_of(t: &Text, socket: &str) -> Result<(String, u16), String> {
    let quoted = format!("\"{socket}\")");
    let sq = t
        .squeezed
        .iter()
        .find(|s| {
            s.contains(&quoted)
                && (s.contains("socket_open(") || s.contains("connect_socket_with_retry("))
        })
        .ok_or_else(|| format!("no connection of {socket}"))?;
    let a = args(sq, "connect_socket_with_retry")
        .or_else(|| args(sq, "socket_open"))
        .filter(|a| a.len() >= 3)
        .ok_or_else(|| format!("{socket}: cannot read the call '{sq}'"))?;
    let host = a[0]
        .strip_prefix('"')
        .and_then(|h| h.strip_suffix('"'))
        .filter(|h| !h.is_empty())
        .ok_or_else(|| format!("{socket}: host {} is not a quoted address", a[0]))?;
    let port = a[1]
        .parse::<u16>()
        .map_err(|_| format!("{socket}: port '{}' is not a port", a[1]))?;
    Ok((host.to_string(), port))
}

fn external_control(t: &Text) -> Result<ExternalControl, String> {
    let why = |e: String| format!("URCL's external_control program: {e}");
    for s in URCL_STATEMENTS {
        if !t.has(s) {
            return Err(why(format!("the statement '{s}' is missing or changed")));
        }
    }
    let (host, reverse_port) = socket_of(t, "reverse_socket").map_err(why)?;
    let (th, trajectory_port) = socket_of(t, "trajectory_socket").map_err(why)?;
    let (sh, script_command_port) = socket_of(t, "script_command_socket").map_err(why)?;
    if th != host || sh != host {
        return Err(why(format!(
            "its sockets go to different hosts ({host}, {th}, {sh})"
        )));
    }
    let servo = t
        .squeezed
        .iter()
        .find_map(|s| args(s, "servoj").filter(|a| a.first() == Some(&"q")))
        .ok_or_else(|| why("no servoj(q, …) call".into()))?;
    let kw = |name: &str| -> Result<f64, String> {
        servo
            .iter()
            .find_map(|a| a.strip_prefix(name)?.strip_prefix('='))
            .and_then(|v| v.parse::<f64>().ok())
            .ok_or_else(|| why(format!("servoj has no numeric {name}=")))
    };
    let speedj_acceleration = t
        .squeezed
        .iter()
        .find_map(|s| args(s, "speedj").filter(|a| a.first() == Some(&"qd")))
        .and_then(|a| a.get(1)?.parse::<f64>().ok())
        .ok_or_else(|| why("no speedj(qd, a, …) call".into()))?;
    let tool_voltage = t.squeezed.iter().find_map(|s| {
        args(s, "set_tool_voltage")
            .filter(|_| s.starts_with("set_tool_voltage("))
            .and_then(|a| a.first()?.parse::<f64>().ok())
    });
    let p = ExternalControl {
        host,
        reverse_port,
        trajectory_port,
        script_command_port,
        mult_jointstate: t.number("MULT_jointstate").map_err(why)?,
        mult_time: t.number("MULT_time").map_err(why)?,
        lookahead: kw("lookahead_time")?,
        gain: kw("gain")?,
        joint_ignore_speed: t.number("JOINT_IGNORE_SPEED").map_err(why)?,
        stopj_acceleration: t.number("STOPJ_ACCELERATION").map_err(why)?,
        speedj_acceleration,
        tool_voltage,
        tool_communication: t
            .squeezed
            .iter()
            .any(|s| s.starts_with("set_tool_communication(")),
    };
    if p.mult_jointstate <= 0.0 || p.mult_time <= 0.0 {
        return Err(why("MULT_jointstate and MULT_time must be positive".into()));
    }
    if !(0.03..=0.2).contains(&p.lookahead) || !(100.0..=2000.0).contains(&p.gain) {
        return Err(why(format!(
            "servoj lookahead_time {} s / gain {} outside [0.03, 0.2] / [100, 2000]",
            p.lookahead, p.gain
        )));
    }
    Ok(p)
}

/// A `sec`/`def` block of setup calls only (literal arguments); `None` if the text is not one.
fn setup(t: &Text) -> Option<Vec<SetupCall>> {
    let s = &t.squeezed;
    let head = s.first()?;
    let is_block = (head.starts_with("sec") || head.starts_with("def")) && head.ends_with("():");
    if !is_block || s.last()? != "end" || s.len() < 3 {
        return None;
    }
    let lit = |v: &str| v.parse::<f64>().ok().filter(|x| x.is_finite());
    let vec = |v: &str, prefix: &str| -> Option<Vec<f64>> {
        numbers(v.strip_prefix(prefix)?.strip_suffix(']')?)
    };
    let mut out = Vec::new();
    for st in &s[1..s.len() - 1] {
        let call = if let Some(a) = st
            .strip_prefix("set_payload(")
            .and_then(|r| r.strip_suffix(')'))
        {
            a.split_once(',').and_then(|(m, cog)| {
                Some(SetupCall::Payload {
                    mass: lit(m)?,
                    cog: vec(cog, "[")?.try_into().ok()?,
                })
            })
        } else if let Some(a) = st
            .strip_prefix("set_tool_voltage(")
            .and_then(|r| r.strip_suffix(')'))
        {
            lit(a).map(SetupCall::ToolVoltage)
        } else if st == "zero_ftsensor()" {
            Some(SetupCall::ZeroFtSensor)
        } else if let Some(a) = st
            .strip_prefix("set_tcp(")
            .and_then(|r| r.strip_suffix(')'))
        {
            vec(a, "p[")
                .and_then(|v| v.try_into().ok())
                .map(SetupCall::Tcp)
        } else if let Some(a) = st
            .strip_prefix("set_gravity(")
            .and_then(|r| r.strip_suffix(')'))
        {
            vec(a, "[")
                .and_then(|v| v.try_into().ok())
                .map(SetupCall::Gravity)
        } else {
            None
        };
        // A statement that is no setup call: not a setup program.
        out.push(call?);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ur::script::{ScriptParams, program};

    fn params() -> ScriptParams {
        ScriptParams {
            host: "127.0.0.1".into(),
            port: 50001,
            rate: 500,
            lookahead: 0.05,
            gain: 1000.0,
        }
    }

    fn urplan_of(text: &str) -> Result<UrplanProgram, String> {
        match recognise(text).program {
            Some(Ok(Program::Urplan(p))) => Ok(p),
            Some(Ok(other)) => Err(format!("{other:?}")),
            Some(Err(e)) => Err(e),
            None => Err("nothing".into()),
        }
    }

    #[test]
    fn urplans_program_is_recognised_by_meaning() {
        let text = program(&params()).unwrap();
        let p = urplan_of(&text).unwrap();
        assert_eq!(
            (p.host.as_str(), p.port, p.rate()),
            ("127.0.0.1", 50001, Some(500))
        );
        assert_eq!((p.lookahead, p.gain, p.first_timeout), (0.05, 1000.0, 2.0));
        // The program prints π to six decimals.
        assert_eq!(p.qmax[2], (std::f64::consts::PI * 1e6).round() / 1e6);
        // Trailing whitespace, comments, other indentation, CRLF: the same program.
        let mut noisy = text.replace("\n", "   # a comment\r\n").replace("  ", "\t");
        noisy.push_str("\n\n# sent with nc\n");
        assert_eq!(urplan_of(&noisy), Ok(p.clone()));
        assert_eq!(urplan_of(&format!("{text}\n")), Ok(p));
    }

    #[test]
    fn an_edited_urplan_program_is_refused_by_name() {
        let text = program(&params()).unwrap();
        let e = urplan_of(&text.replace("stopj(4.0)", "sleep(10)")).unwrap_err();
        assert!(e.contains("'stopj(4.0)' is missing"), "{e}");
        let e = urplan_of(&text.replace("  end\n  stopj", "  movej(prev)\n  end\n  stopj"))
            .unwrap_err();
        assert!(e.contains("movej()"), "{e}");
        let e = urplan_of(&text.replace("elif msg[8] == -2:", "elif msg[8] == 5:")).unwrap_err();
        assert!(e.contains("msg[8] == -2"), "{e}");
        let e = urplan_of(&text.replace("URPLAN_GAIN = 1000", "URPLAN_GAIN = 5000")).unwrap_err();
        assert!(e.contains("gain 5000"), "{e}");
        let e =
            urplan_of(&text.replace("URPLAN_PERIOD = 0.002", "URPLAN_PERIOD = 0.004")).unwrap_err();
        assert!(e.contains("neither"), "{e}");
    }

    #[test]
    fn other_texts_are_refused_or_are_setup_programs() {
        let r = recognise("def prog():\n  movej([0,0,0,0,0,0])\nend\n");
        assert!(
            matches!(r.program, Some(Err(ref e)) if e.contains("not a program the sim runs")),
            "{r:?}"
        );
        let r = recognise("stop program\n");
        assert_eq!(
            r,
            Received {
                commands: vec![Command::StopProgram],
                program: None
            }
        );
        let r = recognise("power on\n  set robotmode run  # release\n");
        assert_eq!(r.commands, vec![Command::PowerOn, Command::BrakeRelease]);
        assert_eq!(r.program, None);
        let r = recognise(
            "sec setup():\n set_payload(1.5, [0, 0.01, 0.02])\n set_tool_voltage(24)\nend\n",
        );
        assert_eq!(
            r.program,
            Some(Ok(Program::Setup(vec![
                SetupCall::Payload {
                    mass: 1.5,
                    cog: [0.0, 0.01, 0.02]
                },
                SetupCall::ToolVoltage(24.0)
            ])))
        );
        let r = recognise("x = {{SERVER_IP_REPLACE}}\n");
        assert!(
            matches!(r.program, Some(Err(ref e)) if e.contains("placeholder")),
            "{r:?}"
        );
        assert!(
            statements("a = \"# not a comment\"  # a comment").contains(&"a = \"# not a comment\"")
        );
    }
}
