//! urplan's URScript program (`urplan ur script`) with an owned host name.
//!
//! The text is written by the one generator, `urplan_driver::ur::script`
//! (no_std: the firmware's Ethernet application sends the same program);
//! this module holds its parameters with an owned host name and its typed
//! error. The program connects back to the PC, then loops: read 8 integers
//! with the timeout the previous message gave, check the mode, check the
//! target against the joint limits, `servoj` it. A read timeout, `STOPPED`,
//! a limit violation or an unknown mode stop the arm (`stopj`), show a popup
//! naming the reason and halt; `IDLE` ends the program normally. The
//! simulated robot recognises the program by its meaning
//! (`ur::sim::script`), not by these bytes.

use urplan_core::kinematics::UR3;
use urplan_driver::ur::script as urs;

pub use urs::{FIRST_TIMEOUT_S, MARKER, SPEED_SLACK_RAD};

/// The parameters of one program.
#[derive(Clone, Debug, PartialEq)]
pub struct ScriptParams {
    /// The PC's address (IP or name) as the robot reaches it.
    pub host: String,
    /// The PC's reverse-interface port.
    pub port: u16,
    /// Controller rate, Hz (125 or 500).
    pub rate: u32,
    /// servoj lookahead_time, s.
    pub lookahead: f64,
    /// servoj gain.
    pub gain: f64,
}

/// A program parameter servoj or the controller does not take, or a host
/// name the program cannot carry.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ScriptError {
    /// The generator's own check (rate, lookahead, gain, digits).
    Parameter(urs::ScriptError),
    /// Not an IP address or a host name.
    Host(String),
}

impl core::fmt::Display for ScriptError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ScriptError::Parameter(e) => write!(f, "{e}"),
            ScriptError::Host(h) => write!(f, "host '{h}': must be an IP address or a host name"),
        }
    }
}

impl std::error::Error for ScriptError {}

/// The joint limits the program checks: the UR3's.
pub fn limits() -> urs::ScriptLimits {
    urs::ScriptLimits {
        position: UR3.limits.position,
        velocity: UR3.limits.velocity,
    }
}

impl ScriptParams {
    fn borrowed(&self) -> urs::ScriptParams<'_> {
        urs::ScriptParams {
            host: &self.host,
            port: self.port,
            rate: self.rate,
            lookahead: self.lookahead,
            gain: self.gain,
        }
    }

    fn error(&self, e: urs::ScriptError) -> ScriptError {
        match e {
            urs::ScriptError::Host => ScriptError::Host(self.host.clone()),
            e => ScriptError::Parameter(e),
        }
    }

    /// Checks the ranges servoj and the controller accept.
    pub fn validate(&self) -> Result<(), ScriptError> {
        self.borrowed().validate().map_err(|e| self.error(e))
    }

    /// The control period, s.
    pub fn period(&self) -> f64 {
        1.0 / f64::from(self.rate)
    }
}

/// urplan's URScript program for `p`; refuses parameters the generator
/// cannot write (as [`ScriptParams::validate`] does).
pub fn program(p: &ScriptParams) -> Result<String, ScriptError> {
    let mut s = String::with_capacity(4096);
    urs::write_program(&p.borrowed(), &limits(), &mut s).map_err(|e| p.error(e))?;
    Ok(s)
}

/// Reads the parameters back from a program, refusing anything that is not
/// exactly [`program`] of them.
pub fn parse(text: &str) -> Result<ScriptParams, urs::ParseError<'_>> {
    let p = urs::parse(text, &limits())?;
    Ok(ScriptParams {
        host: p.host.to_string(),
        port: p.port,
        rate: p.rate,
        lookahead: p.lookahead,
        gain: p.gain,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> ScriptParams {
        ScriptParams {
            host: "127.0.0.2".into(),
            port: 50001,
            rate: 500,
            lookahead: 0.05,
            gain: 1000.0,
        }
    }

    #[test]
    fn the_program_parses_back_to_its_parameters() {
        let p = params();
        let text = program(&p).unwrap();
        assert_eq!(parse(&text), Ok(p.clone()));
        assert!(text.contains("servoj(q, t=URPLAN_PERIOD, lookahead_time=URPLAN_LOOKAHEAD"));
        assert!(text.contains("URPLAN_PERIOD = 0.002\n"));
        let cb3 = ScriptParams { rate: 125, ..p };
        let cb3_text = program(&cb3).unwrap();
        assert!(cb3_text.contains("URPLAN_PERIOD = 0.008\n"));
        assert_eq!(parse(&cb3_text).unwrap().rate, 125);
    }

    #[test]
    fn other_scripts_are_refused_with_a_reason() {
        let text = program(&params()).unwrap();
        let why = |t: &str| parse(t).unwrap_err().to_string();
        assert!(why("def f():\n  movej([0,0,0,0,0,0])\nend\n").contains("first line"));
        assert!(why(&text.replace("stopj(4.0)", "sleep(10)")).contains("edited"));
        assert!(
            why(&text.replace("URPLAN_GAIN = 1000", "URPLAN_GAIN = 5000")).contains("gain 5000")
        );
        assert!(why(&text.replace("  URPLAN_PORT = 50001\n", "")).contains("URPLAN_PORT"));
    }

    #[test]
    fn bad_parameters_are_refused() {
        let mut p = params();
        p.lookahead = 0.01;
        assert!(p.validate().unwrap_err().to_string().contains("lookahead"));
        assert!(program(&p).is_err());
        p.lookahead = 0.1;
        p.host = "x\"; halt; \"".into();
        assert!(p.validate().unwrap_err().to_string().contains("host"));
    }
}
