//! `urplan frame decode HEX`, `urplan frame encode setpoint --seq N Q1..Q6`:
//! the link's frames by hand.

use clap::{Args, Subcommand};
use serde_json::{Value, json};
use urplan_driver::frame::{MAX_FRAME, decode_cobs, encode};
use urplan_driver::msg::{Frame, Header, Msg, SetpointMsg, VERSION, rad_to_urad, urad_to_rad};

use super::output::{CliError, CliResult, err, num, print_json};

/// Arguments of `urplan frame`.
#[derive(Args, Debug)]
pub struct FrameArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: FrameAction,
}

/// `urplan frame` subcommands.
#[derive(Subcommand, Debug)]
pub enum FrameAction {
    /// Decode one frame's bytes (hex, as on the wire; the trailing 00 may be left out).
    Decode(DecodeArgs),
    /// Encode a frame and print its bytes in hex.
    Encode(EncodeArgs),
}

/// Arguments of `urplan frame decode`.
#[derive(Args, Debug)]
pub struct DecodeArgs {
    /// The frame's bytes in hex; spaces, `:` and `-` between bytes are ignored.
    #[arg(value_name = "HEX", num_args = 1.., required = true)]
    pub hex: Vec<String>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `urplan frame encode`.
#[derive(Args, Debug)]
pub struct EncodeArgs {
    /// Which message.
    #[command(subcommand)]
    pub msg: EncodeMsg,
}

/// Messages `urplan frame encode` can build.
#[derive(Subcommand, Debug)]
pub enum EncodeMsg {
    /// A `Setpoint` frame.
    Setpoint(SetpointArgs),
}

/// Arguments of `urplan frame encode setpoint`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct SetpointArgs {
    /// Sequence number, 0..=65535.
    #[arg(long)]
    pub seq: u16,
    /// Session epoch, 0..=65535.
    #[arg(long, default_value_t = 0)]
    pub epoch: u16,
    /// Last box sequence received, 0..=65535.
    #[arg(long, default_value_t = 0)]
    pub ack: u16,
    /// Time from the previous setpoint, µs.
    #[arg(long, default_value_t = 8000)]
    pub duration_us: u32,
    /// Mark it the last setpoint of the motion.
    #[arg(long)]
    pub last: bool,
    /// Six joint positions, radians.
    #[arg(value_name = "Q", num_args = 6, required = true)]
    pub q: Vec<f64>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `urplan frame`.
pub fn frame(a: FrameArgs) -> CliResult {
    match a.action {
        FrameAction::Decode(d) => decode(d),
        FrameAction::Encode(EncodeArgs {
            msg: EncodeMsg::Setpoint(s),
        }) => encode_setpoint(s),
    }
}

/// Parses hex bytes, ignoring separators; errors name the offending character.
pub fn parse_hex(parts: &[String]) -> Result<Vec<u8>, CliError> {
    let mut digits = Vec::new();
    for (pos, c) in parts.join(" ").chars().enumerate() {
        if c.is_ascii_whitespace() || c == ':' || c == '-' {
            continue;
        }
        match c.to_digit(16) {
            Some(d) => digits.push(d as u8),
            None => {
                return Err(err(format!(
                    "hex: '{c}' at character {} is not a hex digit",
                    pos + 1
                )));
            }
        }
    }
    if digits.is_empty() {
        return Err(err("hex: no bytes given"));
    }
    if digits.len() % 2 == 1 {
        return Err(err(format!(
            "hex: odd number of digits ({}): the last byte is incomplete",
            digits.len()
        )));
    }
    Ok(digits.chunks(2).map(|p| p[0] << 4 | p[1]).collect())
}

/// Decodes exactly one frame from its wire bytes (trailing 0x00 optional).
pub fn decode_wire(bytes: &[u8]) -> Result<Frame, CliError> {
    let body = bytes.strip_suffix(&[0]).unwrap_or(bytes);
    if let Some(i) = body.iter().position(|&b| b == 0) {
        return Err(err(format!(
            "0x00 at byte {} ends the frame early: {} byte(s) follow it (one frame at a time)",
            i + 1,
            bytes.len() - i - 1
        )));
    }
    if body.is_empty() {
        return Err(err("empty frame: no bytes before the 0x00"));
    }
    if body.len() > MAX_FRAME - 1 {
        return Err(err(format!(
            "oversize frame: {} bytes before the 0x00, at most {}",
            body.len(),
            MAX_FRAME - 1
        )));
    }
    let mut buf = body.to_vec();
    decode_cobs(&mut buf).map_err(|e| err(format!("rejected: {e}")))
}

fn msg_json(m: &Msg) -> Value {
    let q = |q: &[i32; 6]| Value::Array(q.iter().map(|&x| num(urad_to_rad(x))).collect());
    let qu = |q: &[i32; 6]| json!(q.to_vec());
    match m {
        Msg::Hello { rate_hz, limits } => json!({"type": "Hello", "rate_hz": rate_hz,
            "position_limits_urad": limits.position.to_vec(), "velocity_limits_urad_s": limits.velocity.to_vec()}),
        Msg::Setpoint(s) => json!({"type": "Setpoint", "q_rad": q(&s.q), "q_urad": qu(&s.q),
            "duration_us": s.duration_us, "last": s.last}),
        Msg::Stop { decel } => json!({"type": "Stop", "decel_urad_s2": decel}),
        Msg::Heartbeat => json!({"type": "Heartbeat"}),
        Msg::Rearm => json!({"type": "Rearm"}),
        Msg::HelloAck {
            rate_hz,
            slots,
            watchdog_us,
            q: qq,
        } => json!({"type": "HelloAck", "rate_hz": rate_hz,
            "slots": slots, "watchdog_us": watchdog_us, "q_rad": q(qq), "q_urad": qu(qq)}),
        Msg::Status(s) => json!({"type": "Status", "state": format!("{:?}", s.state),
            "fault": format!("{:?}", s.fault), "free_slots": s.free_slots,
            "last_executed": s.last_executed, "q_rad": q(&s.q), "q_urad": qu(&s.q)}),
        Msg::Nak { seq, reason } => {
            json!({"type": "Nak", "seq": seq, "reason": format!("{reason:?}")})
        }
        Msg::Fault { code } => json!({"type": "Fault", "code": format!("{code:?}")}),
    }
}

fn decode(a: DecodeArgs) -> CliResult {
    let bytes = parse_hex(&a.hex)?;
    let f = decode_wire(&bytes)?;
    let h = f.header;
    if a.json {
        print_json(&json!({
            "bytes": bytes.len() + usize::from(bytes.last() != Some(&0)),
            "header": {"version": h.version, "epoch": h.epoch, "seq": h.seq, "ack": h.ack},
            "message": msg_json(&f.msg),
        }));
    } else {
        println!(
            "frame     {} bytes with the 0x00",
            bytes.len() + usize::from(bytes.last() != Some(&0))
        );
        println!(
            "header    version {}  epoch {}  seq {}  ack {}",
            h.version, h.epoch, h.seq, h.ack
        );
        match f.msg {
            Msg::Setpoint(s) => {
                println!(
                    "message   Setpoint  duration {} µs{}",
                    s.duration_us,
                    if s.last { "  (last)" } else { "" }
                );
                for (j, &x) in s.q.iter().enumerate() {
                    println!("  q{}      {:+.6} rad  ({x} µrad)", j + 1, urad_to_rad(x));
                }
            }
            m => println!("message   {m:?}"),
        }
    }
    Ok(())
}

fn encode_setpoint(a: SetpointArgs) -> CliResult {
    let mut q = [0i32; 6];
    for (j, &x) in a.q.iter().enumerate() {
        if !x.is_finite() {
            return Err(err(format!("joint {}: {x} is not a finite number", j + 1)));
        }
        q[j] = rad_to_urad(x as f32).ok_or_else(|| {
            err(format!(
                "joint {}: {x} rad does not fit the wire's i32 µrad (±2147 rad)",
                j + 1
            ))
        })?;
    }
    let f = Frame {
        header: Header {
            version: VERSION,
            epoch: a.epoch,
            seq: a.seq,
            ack: a.ack,
        },
        msg: Msg::Setpoint(SetpointMsg {
            q,
            duration_us: a.duration_us,
            last: a.last,
        }),
    };
    let mut out = [0u8; MAX_FRAME];
    let n = encode(&f, &mut out).map_err(|e| err(format!("encode: {e}")))?;
    let hex: String = out[..n].iter().map(|b| format!("{b:02x}")).collect();
    if a.json {
        print_json(&json!({"hex": hex, "bytes": n}));
    } else {
        println!("{hex}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encode_then_decode_round_trips() {
        let f = Frame {
            header: Header {
                version: VERSION,
                epoch: 3,
                seq: 9,
                ack: 1,
            },
            msg: Msg::Setpoint(SetpointMsg {
                q: [1, 2, 3, 4, 5, -6],
                duration_us: 2000,
                last: false,
            }),
        };
        let mut out = [0u8; MAX_FRAME];
        let n = encode(&f, &mut out).unwrap();
        let hex: String = out[..n].iter().map(|b| format!("{b:02x} ")).collect();
        let bytes = parse_hex(&[hex]).unwrap();
        assert_eq!(decode_wire(&bytes).unwrap(), f);
        assert_eq!(decode_wire(&bytes[..n - 1]).unwrap(), f);
    }

    #[test]
    fn bad_input_names_the_problem() {
        assert!(
            parse_hex(&["0g".into()])
                .unwrap_err()
                .0
                .contains("'g' at character 2")
        );
        assert!(
            parse_hex(&["abc".into()])
                .unwrap_err()
                .0
                .contains("odd number")
        );
        assert!(decode_wire(&[0]).unwrap_err().0.contains("empty"));
        assert!(
            decode_wire(&[1, 0, 1, 0])
                .unwrap_err()
                .0
                .contains("0x00 at byte 2")
        );
        assert!(
            decode_wire(&[5, 1, 2, 3, 4, 0])
                .unwrap_err()
                .0
                .starts_with("rejected: CRC mismatch")
        );
    }
}
