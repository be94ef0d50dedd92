//! `urplan ur script`: urplan's URScript program, and its parser (the
//! simulator accepts only this program, with any parameters).
//!
//! The text is written by the one generator, `urplan_driver::ur::script`
//! (no_std: the firmware's Ethernet application sends the same program);
//! this module holds its parameters with an owned host name and its errors
//! as the CLI's one-line strings. The program connects back to the PC, then
//! loops: read 8 integers with the timeout the previous message gave, check
//! the mode, check the target against the joint limits, `servoj` it. A read
//! timeout, `STOPPED`, a limit violation or an unknown mode stop the arm
//! (`stopj`), show a popup naming the reason and halt; `IDLE` ends the
//! program normally.

use clap::Args;
use urplan_core::kinematics::UR3;
use urplan_driver::ur::script as urs;

use super::ServoArgs;
use crate::output::{CliError, CliResult, err};

pub use urs::{FIRST_TIMEOUT_S, MARKER, SPEED_SLACK_RAD};

/// Arguments of `urplan ur script`.
#[derive(Args, Debug, Clone)]
pub struct ScriptArgs {
    /// The PC's address as the robot reaches it.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// The reverse-interface port the PC listens on.
    #[arg(long, default_value_t = urplan_driver::ur::REVERSE_PORT)]
    pub port: u16,
    /// The controller rate and servoj's parameters.
    #[command(flatten)]
    pub servo: ServoArgs,
}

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

    /// Checks the ranges servoj and the controller accept.
    pub fn validate(&self) -> Result<(), CliError> {
        self.borrowed().validate().map_err(|e| self.error(e))
    }

    fn error(&self, e: urs::ScriptError) -> CliError {
        match e {
            urs::ScriptError::Host => err(format!(
                "host '{}': must be an IP address or a host name",
                self.host
            )),
            e => err(e.to_string()),
        }
    }

    /// The control period, s.
    pub fn period(&self) -> f64 {
        1.0 / f64::from(self.rate)
    }
}

/// urplan's URScript program for `p` (validated: the generator refuses
/// parameters it cannot write; every caller validates them first).
pub fn program(p: &ScriptParams) -> String {
    let mut s = String::with_capacity(4096);
    if let Err(e) = urs::write_program(&p.borrowed(), &limits(), &mut s) {
        // Writing into a String cannot fail, so this is a parameter error.
        panic!("urplan ur script: {}", p.error(e).0);
    }
    s
}

/// Reads the parameters back from a program, refusing anything that is not
/// exactly [`program`] of them (so a simulator executes only what it models).
pub fn parse(text: &str) -> Result<ScriptParams, String> {
    let p = urs::parse(text, &limits()).map_err(|e| e.to_string())?;
    Ok(ScriptParams {
        host: p.host.to_string(),
        port: p.port,
        rate: p.rate,
        lookahead: p.lookahead,
        gain: p.gain,
    })
}

/// Runs `urplan ur script`: prints the program.
pub fn script(a: ScriptArgs) -> CliResult {
    let p = ScriptParams {
        host: a.host,
        port: a.port,
        rate: a.servo.rate,
        lookahead: a.servo.lookahead,
        gain: a.servo.gain,
    };
    p.validate()?;
    print!("{}", program(&p));
    Ok(())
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
        let text = program(&p);
        assert_eq!(parse(&text), Ok(p.clone()));
        assert!(text.contains("servoj(q, t=URPLAN_PERIOD, lookahead_time=URPLAN_LOOKAHEAD"));
        assert!(text.contains("URPLAN_PERIOD = 0.002\n"));
        let cb3 = ScriptParams { rate: 125, ..p };
        assert!(program(&cb3).contains("URPLAN_PERIOD = 0.008\n"));
        assert_eq!(parse(&program(&cb3)).unwrap().rate, 125);
    }

    #[test]
    fn other_scripts_are_refused_with_a_reason() {
        let text = program(&params());
        assert!(
            parse("def f():\n  movej([0,0,0,0,0,0])\nend\n")
                .unwrap_err()
                .contains("first line")
        );
        let edited = text.replace("stopj(4.0)", "sleep(10)");
        assert!(parse(&edited).unwrap_err().contains("edited"));
        let bad_gain = text.replace("URPLAN_GAIN = 1000", "URPLAN_GAIN = 5000");
        assert!(parse(&bad_gain).unwrap_err().contains("gain 5000"));
        let no_port = text.replace("  URPLAN_PORT = 50001\n", "");
        assert!(parse(&no_port).unwrap_err().contains("URPLAN_PORT"));
    }

    #[test]
    fn bad_parameters_are_refused() {
        let mut p = params();
        p.lookahead = 0.01;
        assert!(p.validate().unwrap_err().0.contains("lookahead"));
        p.lookahead = 0.1;
        p.host = "x\"; halt; \"".into();
        assert!(p.validate().unwrap_err().0.contains("host"));
    }
}
