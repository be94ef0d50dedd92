//! urplan's URScript program: the one generator (`urplan ur script`, `ur run`
//! and the firmware's Ethernet application all send its text) and its parser
//! (the simulator runs only this program, with any parameters).
//!
//! The program connects back to the PC, then loops: read 8 integers with
//! the timeout the previous message gave, check the mode, check the target
//! against the joint limits, `servoj` it. A read timeout, `STOPPED`, a
//! limit violation or an unknown mode stop the arm (`stopj`), show a popup
//! naming the reason and halt; `IDLE` ends the program normally.
//!
//! No allocation and no float formatting: the text is written into a
//! caller's [`core::fmt::Write`], and every number is printed from its exact
//! binary value with integer arithmetic (the firmware links none of core's
//! float formatting). The numbers read as Rust's `{}` (shortest round trip)
//! and `{:.6}` (the joint limits) print them, so the text is byte for byte
//! what the host printed with `format!` before the generator moved here
//! (checked against `format!` in the tests).

use core::fmt::{self, Write};

use crate::msg::DOF;

/// The first line of urplan's program; the simulator looks for it.
pub const MARKER: &str = "# urplan-ur-script 1";
/// Seconds the program waits for the first message after connecting.
pub const FIRST_TIMEOUT_S: f64 = 2.0;
/// Speed check allowance, rad: both positions are rounded to the µrad.
pub const SPEED_SLACK_RAD: f64 = 0.000_002;

/// The parameters of one program.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScriptParams<'a> {
    /// The PC's address (IP or name) as the robot reaches it.
    pub host: &'a str,
    /// The PC's reverse-interface port.
    pub port: u16,
    /// Controller rate, Hz (125 or 500).
    pub rate: u32,
    /// servoj lookahead_time, s, in [0.03, 0.2].
    pub lookahead: f64,
    /// servoj gain, in [100, 2000].
    pub gain: f64,
}

/// The joint limits the program checks every target against: position
/// `[lower, upper]` (rad) and speed (rad/s) per joint (the UR3's, from
/// `urplan_core::kinematics::UR3.limits`, on every caller today).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScriptLimits {
    /// `[lower, upper]` per joint, rad.
    pub position: [[f32; 2]; DOF],
    /// Speed limit per joint, rad/s.
    pub velocity: [f32; DOF],
}

/// Parameters a program cannot be made of.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ScriptError {
    /// The rate is neither 125 nor 500 Hz.
    Rate {
        /// The rate given, Hz.
        rate: u32,
    },
    /// The lookahead is outside servoj's [0.03, 0.2] s.
    Lookahead {
        /// The value given, s.
        lookahead: f64,
    },
    /// The gain is outside servoj's [100, 2000].
    Gain {
        /// The value given.
        gain: f64,
    },
    /// A parameter has more than 15 significant digits (the generator prints
    /// at most that many): `"lookahead"` or `"gain"`.
    Digits {
        /// The parameter.
        parameter: &'static str,
    },
    /// The host is empty or has a character other than ASCII letters,
    /// digits, `.`, `-` and `:` (it is written into a URScript string).
    Host,
    /// The text did not fit the caller's writer.
    Write,
}

impl fmt::Display for ScriptError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ScriptError::Rate { rate } => write!(f, "rate {rate} Hz: must be 125 or 500"),
            ScriptError::Lookahead { lookahead } => {
                write!(f, "lookahead {lookahead} s: servoj takes [0.03, 0.2]")
            }
            ScriptError::Gain { gain } => write!(f, "gain {gain}: servoj takes [100, 2000]"),
            ScriptError::Digits { parameter } => {
                write!(f, "{parameter}: more than 15 significant digits")
            }
            ScriptError::Host => f.write_str(
                "host: must be an IP address or a host name (letters, digits, '.', '-', ':')",
            ),
            ScriptError::Write => f.write_str("the program did not fit the output"),
        }
    }
}

impl core::error::Error for ScriptError {}

impl ScriptParams<'_> {
    /// Checks the ranges servoj and the controller accept, and that the host
    /// can be written into the program's string.
    pub fn validate(&self) -> Result<(), ScriptError> {
        if self.rate != 125 && self.rate != 500 {
            return Err(ScriptError::Rate { rate: self.rate });
        }
        if !(0.03..=0.2).contains(&self.lookahead) {
            return Err(ScriptError::Lookahead {
                lookahead: self.lookahead,
            });
        }
        if !(100.0..=2000.0).contains(&self.gain) {
            return Err(ScriptError::Gain { gain: self.gain });
        }
        for (parameter, v) in [("lookahead", self.lookahead), ("gain", self.gain)] {
            if shortest(v).is_none() {
                return Err(ScriptError::Digits { parameter });
            }
        }
        if self.host.is_empty()
            || !self
                .host
                .bytes()
                .all(|c| c.is_ascii_alphanumeric() || b".-:".contains(&c))
        {
            return Err(ScriptError::Host);
        }
        Ok(())
    }

    /// The control period, s.
    pub fn period(&self) -> f64 {
        1.0 / f64::from(self.rate)
    }
}

/// A number as Rust's `{}` prints an `f64`: the shortest decimal that reads
/// back as the same `f64` (of those, the nearest), never an exponent.
struct Shortest(f64);

impl fmt::Display for Shortest {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (negative, n, decimals) = shortest(self.0).ok_or(fmt::Error)?;
        write_decimal(f, negative, n, decimals)
    }
}

/// A number as Rust's `{:.6}` prints an `f64`: its exact value rounded to 6
/// decimals, ties to even.
struct Fixed6(f64);

impl fmt::Display for Fixed6 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (negative, n) = rounded(self.0, 6).ok_or(fmt::Error)?;
        write_decimal(f, negative, n, 6)
    }
}

/// `n / 10^decimals` with exactly `decimals` digits after the point (`n`
/// below 2^64: `u64` arithmetic only, which is cheap on a 32-bit MCU).
fn write_decimal(f: &mut impl Write, negative: bool, n: u128, decimals: u32) -> fmt::Result {
    let n = u64::try_from(n).map_err(|_| fmt::Error)?;
    let scale = 10u64.checked_pow(decimals).ok_or(fmt::Error)?;
    if negative {
        f.write_char('-')?;
    }
    write!(f, "{}", n / scale)?;
    if decimals > 0 {
        let mut frac = n % scale;
        f.write_char('.')?;
        let mut digits = [b'0'; 20];
        for d in digits[..decimals as usize].iter_mut().rev() {
            *d = b'0' + (frac % 10) as u8;
            frac /= 10;
        }
        for &d in &digits[..decimals as usize] {
            f.write_char(char::from(d))?;
        }
    }
    Ok(())
}

/// `x = ±m·2^e` with an integer `m < 2^53`; `None` unless finite.
fn parts(x: f64) -> Option<(bool, u64, i32)> {
    if !x.is_finite() {
        return None;
    }
    let bits = x.to_bits();
    let negative = bits >> 63 == 1;
    let exp = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    Some(if exp == 0 {
        (negative, frac, -1074)
    } else {
        (negative, frac | (1u64 << 52), exp - 1075)
    })
}

/// `|x|·10^decimals` rounded to an integer, ties to even, from the exact value
/// of `x` (sign apart); `None` if it does not fit the integer arithmetic
/// (|x| beyond about 2^60, more than 20 decimals) or `x` is not finite.
fn rounded(x: f64, decimals: u32) -> Option<(bool, u128)> {
    let (negative, m, e) = parts(x)?;
    let scaled = u128::from(m).checked_mul(10u128.checked_pow(decimals)?)?;
    if e >= 0 {
        let n = scaled.checked_shl(e as u32)?;
        return (n >> e == scaled).then_some((negative, n));
    }
    let k = (-e) as u32;
    if k >= 128 {
        // |x|·10^decimals < 2^120 / 2^128: rounds to 0.
        return Some((negative, 0));
    }
    let q = scaled >> k;
    let r = scaled & ((1u128 << k) - 1);
    let half = 1u128 << (k - 1);
    let up = r > half || (r == half && q & 1 == 1);
    Some((negative, q + u128::from(up)))
}

/// Whether `c / 10^decimals` reads back as `x = ±m·2^e` (round to nearest,
/// ties to even, as every correct decimal-to-binary conversion does).
fn reads_back(m: u64, e: i32, c: u128, decimals: u32) -> Option<bool> {
    let p = 10u128.checked_pow(decimals)?;
    // Compare c / p with m·2^e, both scaled to integers.
    let (a, b, unit) = if e >= 0 {
        // c vs m·2^e·p; a neighbour is 2^e·p away.
        let mp = u128::from(m).checked_mul(p)?;
        (
            c,
            mp.checked_shl(e as u32)?,
            1u128.checked_shl(e as u32)?.checked_mul(p)?,
        )
    } else {
        // c·2^k vs m·p; a neighbour is p away.
        let k = (-e) as u32;
        let a = c.checked_shl(k)?;
        if a >> k != c {
            return None;
        }
        (a, u128::from(m).checked_mul(p)?, p)
    };
    let diff = a.abs_diff(b);
    // Below a power of two (not the smallest normal), the lower neighbour is
    // half as far.
    let narrow_below = m == 1u64 << 52 && e > -1074;
    let factor = if b > a && narrow_below { 4 } else { 2 };
    let twice = diff.checked_mul(factor)?;
    Some(twice < unit || (twice == unit && m & 1 == 0))
}

/// The shortest decimal that reads back as `x`: `(negative, n, decimals)`
/// for `±n / 10^decimals`, with at most 15 significant digits; `None` when
/// `x` needs more (or is not finite, or is out of the arithmetic's range).
fn shortest(x: f64) -> Option<(bool, u128, u32)> {
    let (negative, m, e) = parts(x)?;
    if m == 0 {
        return Some((negative, 0, 0));
    }
    for decimals in 0..=19u32 {
        let (_, near) = rounded(x, decimals)?;
        if near >= 1_000_000_000_000_000 {
            // 16 or more significant digits.
            return None;
        }
        // The nearest candidate first, then its other neighbour.
        let scaled_floor = floor_scaled(m, e, decimals)?;
        let other = if near == scaled_floor {
            near + 1
        } else {
            scaled_floor
        };
        for c in [near, other] {
            if c > 0 && reads_back(m, e, c, decimals)? {
                return Some((negative, c, decimals));
            }
        }
    }
    None
}

/// `⌊m·2^e·10^decimals⌋`.
fn floor_scaled(m: u64, e: i32, decimals: u32) -> Option<u128> {
    let scaled = u128::from(m).checked_mul(10u128.checked_pow(decimals)?)?;
    if e >= 0 {
        let n = scaled.checked_shl(e as u32)?;
        return (n >> e == scaled).then_some(n);
    }
    let k = (-e) as u32;
    if k >= 128 {
        return Some(0);
    }
    Some(scaled >> k)
}

/// `[a, b, c]` of the limits, each `{:.6}`.
struct List<'a, T: Fn(usize) -> f64>(&'a T);

impl<T: Fn(usize) -> f64> fmt::Display for List<'_, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_char('[')?;
        for j in 0..DOF {
            if j > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{}", Fixed6((self.0)(j)))?;
        }
        f.write_char(']')
    }
}

/// The program's body after the parameters: fixed text.
const BODY: &str = r#"  textmsg(str_cat("urplan: connecting to ", str_cat(URPLAN_HOST, str_cat(":", to_str(URPLAN_PORT)))))
  if not socket_open(URPLAN_HOST, URPLAN_PORT, "urplan_reverse"):
    popup("urplan: cannot connect to the PC", "urplan", error=True)
    halt
  end
  prev = get_actual_joint_positions()
  timeout = URPLAN_FIRST_TIMEOUT
  reason = ""
  done = False
  while not done:
    msg = socket_read_binary_integer(8, "urplan_reverse", timeout)
    if msg[0] != 8:
      reason = "no setpoint within the read timeout"
      done = True
    elif msg[8] == -2:
      reason = "stopped by the PC"
      done = True
    elif msg[8] == 0:
      done = True
    elif msg[8] != 1:
      reason = str_cat("unsupported control mode ", to_str(msg[8]))
      done = True
    else:
      timeout = msg[1] / 1000.0
      q = [msg[2] / URPLAN_MULT, msg[3] / URPLAN_MULT, msg[4] / URPLAN_MULT, msg[5] / URPLAN_MULT, msg[6] / URPLAN_MULT, msg[7] / URPLAN_MULT]
      j = 0
      while j < 6:
        if q[j] < URPLAN_QMIN[j] or q[j] > URPLAN_QMAX[j]:
          reason = str_cat("position limit of joint ", to_str(j + 1))
          done = True
        elif norm(q[j] - prev[j]) > URPLAN_VMAX[j] * URPLAN_PERIOD + URPLAN_SLACK:
          reason = str_cat("speed limit of joint ", to_str(j + 1))
          done = True
        end
        j = j + 1
      end
      if not done:
        servoj(q, t=URPLAN_PERIOD, lookahead_time=URPLAN_LOOKAHEAD, gain=URPLAN_GAIN)
        prev = q
      end
    end
  end
  stopj(4.0)
  socket_close("urplan_reverse")
  if reason != "":
    textmsg(str_cat("urplan: stopped: ", reason))
    popup(str_cat("urplan: stopped: ", reason), "urplan", error=True)
    halt
  end
  textmsg("urplan: motion complete")
end
urplan_servo()
"#;

/// Writes urplan's URScript program for `p` and `limits` into `out`
/// (`p` is validated first).
pub fn write_program<W: Write>(
    p: &ScriptParams<'_>,
    limits: &ScriptLimits,
    out: &mut W,
) -> Result<(), ScriptError> {
    p.validate()?;
    write_unchecked(p, limits, out).map_err(|_| ScriptError::Write)
}

fn write_unchecked<W: Write>(p: &ScriptParams<'_>, lim: &ScriptLimits, s: &mut W) -> fmt::Result {
    let qmin = |j: usize| f64::from(lim.position[j][0]);
    let qmax = |j: usize| f64::from(lim.position[j][1]);
    let vmax = |j: usize| f64::from(lim.velocity[j]);
    writeln!(s, "{MARKER}")?;
    writeln!(
        s,
        "# Generated by `urplan ur script`; the bytes and the timing are in driver/UR.md."
    )?;
    writeln!(s, "def urplan_servo():")?;
    writeln!(s, "  URPLAN_HOST = \"{}\"", p.host)?;
    writeln!(s, "  URPLAN_PORT = {}", p.port)?;
    writeln!(s, "  URPLAN_PERIOD = {}", Shortest(p.period()))?;
    writeln!(s, "  URPLAN_LOOKAHEAD = {}", Shortest(p.lookahead))?;
    writeln!(s, "  URPLAN_GAIN = {}", Shortest(p.gain))?;
    writeln!(s, "  URPLAN_FIRST_TIMEOUT = {}", Shortest(FIRST_TIMEOUT_S))?;
    writeln!(s, "  URPLAN_MULT = 1000000.0")?;
    writeln!(s, "  URPLAN_SLACK = {}", Shortest(SPEED_SLACK_RAD))?;
    writeln!(s, "  URPLAN_QMIN = {}", List(&qmin))?;
    writeln!(s, "  URPLAN_QMAX = {}", List(&qmax))?;
    writeln!(s, "  URPLAN_VMAX = {}", List(&vmax))?;
    s.write_str(BODY)
}

/// Bytes of the program for `p` and `limits`.
pub fn program_len(p: &ScriptParams<'_>, limits: &ScriptLimits) -> Result<usize, ScriptError> {
    struct Count(usize);
    impl Write for Count {
        fn write_str(&mut self, s: &str) -> fmt::Result {
            self.0 += s.len();
            Ok(())
        }
    }
    let mut c = Count(0);
    write_program(p, limits, &mut c)?;
    Ok(c.0)
}

/// Why a text is not urplan's program.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ParseError<'a> {
    /// The first line is not [`MARKER`].
    Marker,
    /// No `  NAME = ` line for this parameter.
    Missing {
        /// The parameter, e.g. `"URPLAN_PORT"`.
        name: &'static str,
    },
    /// `URPLAN_HOST`'s value is not a quoted string.
    HostNotQuoted {
        /// The value.
        value: &'a str,
    },
    /// A number parameter's value is not a number.
    NotNumber {
        /// The parameter.
        name: &'static str,
        /// The value.
        value: &'a str,
    },
    /// `URPLAN_PORT`'s value is not a port.
    NotPort {
        /// The value.
        value: &'a str,
    },
    /// `URPLAN_PERIOD` is neither 0.008 nor 0.002 s.
    Period {
        /// The value, s.
        period: f64,
    },
    /// The parameters are not ones a program is made of.
    Params(ScriptError),
    /// The text is not [`write_program`]'s for its own parameters.
    Edited,
}

impl fmt::Display for ParseError<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ParseError::Marker => write!(
                f,
                "not urplan's program: the first line is not '{MARKER}'"
            ),
            ParseError::Missing { name } => write!(f, "urplan's program without a {name} line"),
            ParseError::HostNotQuoted { value } => {
                write!(f, "URPLAN_HOST: {value} is not a quoted string")
            }
            ParseError::NotNumber { name, value } => {
                write!(f, "{name}: '{value}' is not a number")
            }
            ParseError::NotPort { value } => write!(f, "URPLAN_PORT: '{value}' is not a port"),
            ParseError::Period { period } => {
                write!(f, "URPLAN_PERIOD: {period} s is neither 0.008 nor 0.002")
            }
            ParseError::Params(e) => write!(f, "{e}"),
            ParseError::Edited => f.write_str(
                "urplan's program has been edited (it differs from `urplan ur script` with the same parameters)",
            ),
        }
    }
}

impl core::error::Error for ParseError<'_> {}

/// Reads the parameters back from a program, refusing anything that is not
/// exactly [`write_program`] of them and `limits` (so a simulator executes
/// only what it models). The host borrows `text`.
pub fn parse<'a>(text: &'a str, limits: &ScriptLimits) -> Result<ScriptParams<'a>, ParseError<'a>> {
    let mut lines = text.lines();
    if lines.next().map(str::trim_end) != Some(MARKER) {
        return Err(ParseError::Marker);
    }
    let value = |name: &'static str| -> Result<&'a str, ParseError<'a>> {
        text.lines()
            .find_map(|l| {
                l.strip_prefix("  ")
                    .and_then(|l| l.strip_prefix(name))
                    .and_then(|l| l.strip_prefix(" = "))
            })
            .map(str::trim_end)
            .ok_or(ParseError::Missing { name })
    };
    let host = value("URPLAN_HOST")?;
    let host = host
        .strip_prefix('"')
        .and_then(|h| h.strip_suffix('"'))
        .ok_or(ParseError::HostNotQuoted { value: host })?;
    let num = |name: &'static str| -> Result<f64, ParseError<'a>> {
        let v = value(name)?;
        v.parse::<f64>()
            .map_err(|_| ParseError::NotNumber { name, value: v })
    };
    let port = value("URPLAN_PORT")?;
    let port = port
        .parse::<u16>()
        .map_err(|_| ParseError::NotPort { value: port })?;
    let period = num("URPLAN_PERIOD")?;
    let rate = match period {
        p if p == 1.0 / 125.0 => 125,
        p if p == 1.0 / 500.0 => 500,
        p => return Err(ParseError::Period { period: p }),
    };
    let p = ScriptParams {
        host,
        port,
        rate,
        lookahead: num("URPLAN_LOOKAHEAD")?,
        gain: num("URPLAN_GAIN")?,
    };
    p.validate().map_err(ParseError::Params)?;
    let mut same = Same { rest: text };
    match write_unchecked(&p, limits, &mut same) {
        Ok(()) if same.rest.is_empty() => Ok(p),
        _ => Err(ParseError::Edited),
    }
}

/// A writer that checks what is written against a text, consuming it.
struct Same<'t> {
    rest: &'t str,
}

impl Write for Same<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        match self.rest.strip_prefix(s) {
            Some(r) => {
                self.rest = r;
                Ok(())
            }
            None => Err(fmt::Error),
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::format;
    use std::string::String;

    use core::f32::consts::{PI, TAU};

    const UR3: ScriptLimits = ScriptLimits {
        position: [[-TAU, TAU]; DOF],
        velocity: [PI, PI, PI, TAU, TAU, TAU],
    };

    fn params() -> ScriptParams<'static> {
        ScriptParams {
            host: "127.0.0.2",
            port: 50001,
            rate: 500,
            lookahead: 0.05,
            gain: 1000.0,
        }
    }

    fn program(p: &ScriptParams<'_>) -> String {
        let mut s = String::new();
        write_program(p, &UR3, &mut s).unwrap();
        s
    }

    /// The generator as it was on the host (`format!` of every number):
    /// the text must not change by the move.
    fn program_by_format(p: &ScriptParams<'_>, lim: &ScriptLimits) -> String {
        let list = |xs: [f64; DOF]| {
            let v: std::vec::Vec<String> = xs.iter().map(|x| format!("{x:.6}")).collect();
            format!("[{}]", v.join(", "))
        };
        let mut s = String::new();
        s += &format!(
            "{MARKER}\n# Generated by `urplan ur script`; the bytes and the timing are in driver/UR.md.\ndef urplan_servo():\n"
        );
        s += &format!(
            "  URPLAN_HOST = \"{}\"\n  URPLAN_PORT = {}\n",
            p.host, p.port
        );
        s += &format!(
            "  URPLAN_PERIOD = {}\n  URPLAN_LOOKAHEAD = {}\n  URPLAN_GAIN = {}\n",
            p.period(),
            p.lookahead,
            p.gain
        );
        s += &format!(
            "  URPLAN_FIRST_TIMEOUT = {FIRST_TIMEOUT_S}\n  URPLAN_MULT = 1000000.0\n  URPLAN_SLACK = {SPEED_SLACK_RAD}\n"
        );
        s += &format!(
            "  URPLAN_QMIN = {}\n  URPLAN_QMAX = {}\n  URPLAN_VMAX = {}\n",
            list(core::array::from_fn(|j| f64::from(lim.position[j][0]))),
            list(core::array::from_fn(|j| f64::from(lim.position[j][1]))),
            list(core::array::from_fn(|j| f64::from(lim.velocity[j]))),
        );
        s + BODY
    }

    #[test]
    fn the_text_is_what_format_printed() {
        for rate in [125, 500] {
            for (lookahead, gain) in [
                (0.03, 2000.0),
                (0.05, 1000.0),
                (0.2, 100.0),
                (0.125, 1234.5),
            ] {
                let p = ScriptParams {
                    rate,
                    lookahead,
                    gain,
                    ..params()
                };
                assert_eq!(program(&p), program_by_format(&p, &UR3));
            }
        }
        let odd = ScriptLimits {
            position: [
                [-0.007_812_5, 1e-9],
                [-1e-9, 0.5],
                [2.5e-7, 3.5e-7],
                [-3.0, 3.0],
                [0.0, -0.0],
                [-6.2, 6.2],
            ],
            velocity: [0.000_000_5, 1.0, 2.0, 3.0, 4.0, 1e-12],
        };
        assert_eq!(program(&params()), program_by_format(&params(), &UR3));
        let mut s = String::new();
        write_program(&params(), &odd, &mut s).unwrap();
        assert_eq!(s, program_by_format(&params(), &odd));
        assert_eq!(
            program_len(&params(), &UR3).unwrap(),
            program(&params()).len()
        );
    }

    #[test]
    fn numbers_print_as_format_prints_them() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for _ in 0..20_000 {
            let r = next();
            // Decimals as a user types them, and arbitrary doubles in the ranges.
            let typed = (r % 2_000_000) as f64 / 10f64.powi((r >> 40) as i32 % 7);
            let lookahead = 0.03 + (r >> 11) as f64 / (1u64 << 53) as f64 * 0.17;
            let wide = f64::from_bits(r >> 2);
            for (v, must) in [
                (typed, true),
                (-typed, true),
                (lookahead, false),
                (wide, false),
            ] {
                if v.abs() < 1e12 {
                    assert_eq!(format!("{}", Fixed6(v)), format!("{v:.6}"), "{v:e}");
                }
                match shortest(v) {
                    Some((neg, n, d)) => {
                        let mut s = String::new();
                        write_decimal(&mut s, neg, n, d).unwrap();
                        assert_eq!(s, format!("{v}"), "{v:e}");
                    }
                    None => assert!(!must, "{v:e} was refused"),
                }
            }
        }
        for v in [
            0.0f64, -0.0, 2.0, 0.000_002, 0.008, 0.002, 2000.0, 0.5, 0.0625, 1e-7, 4.0, 8.5,
        ] {
            let (neg, n, d) = shortest(v).unwrap();
            let mut s = String::new();
            write_decimal(&mut s, neg, n, d).unwrap();
            assert_eq!(s, format!("{v}"));
        }
        for v in [
            0.007_812_5f64,
            0.000_000_5,
            -0.000_000_5,
            2.5e-7,
            3.5e-7,
            1.5e-6,
            -1e-9,
            6.283_185_482_025_146_5,
        ] {
            assert_eq!(format!("{}", Fixed6(v)), format!("{v:.6}"), "{v:e}");
        }
        assert!(shortest(0.1 + 0.2).is_none());
        assert!(shortest(f64::NAN).is_none());
    }

    #[test]
    fn the_program_parses_back_to_its_parameters() {
        let p = params();
        let text = program(&p);
        assert_eq!(parse(&text, &UR3), Ok(p));
        assert!(text.contains("servoj(q, t=URPLAN_PERIOD, lookahead_time=URPLAN_LOOKAHEAD"));
        assert!(text.contains("URPLAN_PERIOD = 0.002\n"));
        let cb3 = ScriptParams { rate: 125, ..p };
        assert!(program(&cb3).contains("URPLAN_PERIOD = 0.008\n"));
        assert_eq!(parse(&program(&cb3), &UR3).unwrap().rate, 125);
    }

    #[test]
    fn other_texts_are_refused_with_a_reason() {
        let text = program(&params());
        assert_eq!(
            parse("def f():\n  movej([0,0,0,0,0,0])\nend\n", &UR3),
            Err(ParseError::Marker)
        );
        let edited = text.replace("stopj(4.0)", "sleep(10)");
        assert_eq!(parse(&edited, &UR3), Err(ParseError::Edited));
        let longer = format!("{text}halt\n");
        assert_eq!(parse(&longer, &UR3), Err(ParseError::Edited));
        let bad_gain = text.replace("URPLAN_GAIN = 1000", "URPLAN_GAIN = 5000");
        let e = parse(&bad_gain, &UR3).unwrap_err();
        assert!(format!("{e}").contains("gain 5000"), "{e}");
        let no_port = text.replace("  URPLAN_PORT = 50001\n", "");
        assert_eq!(
            parse(&no_port, &UR3),
            Err(ParseError::Missing {
                name: "URPLAN_PORT"
            })
        );
    }

    #[test]
    fn bad_parameters_are_refused() {
        let mut p = params();
        p.lookahead = 0.01;
        assert!(matches!(p.validate(), Err(ScriptError::Lookahead { .. })));
        p.lookahead = 0.1;
        p.host = "x\"; halt; \"";
        assert_eq!(p.validate(), Err(ScriptError::Host));
        p.host = "10.0.2.2";
        p.rate = 250;
        assert_eq!(p.validate(), Err(ScriptError::Rate { rate: 250 }));
        let mut s = String::new();
        assert_eq!(
            write_program(&p, &UR3, &mut s),
            Err(ScriptError::Rate { rate: 250 })
        );
    }
}
