//! `urplan ur state`: one RTDE sample of the robot (or a stream of them).

use clap::Args;
use std::time::Duration;

use super::parse_rate;
use super::rtde_client::{RtdeClient, resolve, state_json};
use crate::output::{CliResult, err, print_json};

/// Arguments of `urplan ur state`.
#[derive(Args, Debug, Clone)]
pub struct StateArgs {
    /// The robot's address.
    #[arg(long)]
    pub robot: String,
    /// The robot's RTDE port.
    #[arg(long, default_value_t = urplan_driver::ur::RTDE_PORT)]
    pub rtde_port: u16,
    /// Sample rate asked for, Hz: 125 (CB3) or 500 (e-Series).
    #[arg(long, default_value = "125", value_parser = parse_rate)]
    pub rate: u32,
    /// Print every sample until the connection ends.
    #[arg(long)]
    pub follow: bool,
    /// Print JSON (one object a line).
    #[arg(long)]
    pub json: bool,
}

/// Runs `urplan ur state`.
pub fn state(a: StateArgs) -> CliResult {
    let addr = resolve(&a.robot, a.rtde_port).map_err(err)?;
    let mut c =
        RtdeClient::connect(addr, f64::from(a.rate), Duration::from_secs(2)).map_err(err)?;
    loop {
        let s = c.next_state().map_err(err)?;
        if a.json {
            print_json(&state_json(&s));
        } else {
            let q: Vec<String> = s.actual_q.iter().map(|x| format!("{x:.6}")).collect();
            println!(
                "t {:.3} s  actual_q [{}] rad  robot_mode {}  safety_mode {}  runtime_state {}",
                s.timestamp,
                q.join(", "),
                s.robot_mode,
                s.safety_mode,
                s.runtime_state
            );
        }
        for m in c.messages.drain(..) {
            eprintln!("robot: {m}");
        }
        if !a.follow {
            return Ok(());
        }
    }
}
