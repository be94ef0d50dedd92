//! `urplan ur sim`: the command around [`crate::ur::sim`], its arguments
//! and its stdout/stderr report. The simulator itself is library code.

use clap::Args;
use serde_json::json;
use std::io::{self, Write};
use std::net::IpAddr;
use std::path::PathBuf;
use std::thread;
use std::time::Duration;
use urplan_core::kinematics::UR3;

use crate::input::parse_joints;
use crate::ur::parse_rate;
use crate::ur::sim::faults::{self, Faults};
use crate::ur::sim::{ProgramSource, SimConfig, start};

use super::output::{CliResult, err};

/// Arguments of `urplan ur sim`.
#[derive(Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct SimArgs {
    /// Controller rate, Hz: 125 (CB3) or 500 (e-Series).
    #[arg(long, default_value = "125", value_parser = parse_rate)]
    pub rate: u32,
    /// RTDE port (0: any free port; the ports are printed on stdout).
    #[arg(long, default_value_t = urplan_driver::ur::RTDE_PORT)]
    pub rtde_port: u16,
    /// Secondary-interface port (0: any free port).
    #[arg(long, default_value_t = urplan_driver::ur::SECONDARY_PORT)]
    pub secondary_port: u16,
    /// Primary-interface port (0: any free port).
    #[arg(long, default_value_t = urplan_driver::ur::PRIMARY_PORT)]
    pub primary_port: u16,
    /// Dashboard-server port (0: any free port).
    #[arg(long, default_value_t = urplan_driver::ur::DASHBOARD_PORT)]
    pub dashboard_port: u16,
    /// Address to listen on.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Joint positions at power-on, radians (default: exp1's start).
    #[arg(long, num_args = 6, value_name = "Q")]
    pub start_q: Option<Vec<f64>>,
    /// Start powered off with the brakes on, as a robot after boot (default: running).
    #[arg(long)]
    pub power_off: bool,
    /// Refuse programs on the primary/secondary interfaces (e-Series local control).
    #[arg(long)]
    pub local_control: bool,
    /// Provide the dashboard program `external_control.urp`, which fetches its
    /// script from URCL's script sender at HOST:PORT, as UR's External Control URCap does.
    #[arg(long, value_name = "HOST:PORT")]
    pub external_control: Option<String>,
    /// A dashboard program: NAME.urp=FILE, whose URScript text `play` runs.
    #[arg(long, value_name = "NAME=FILE")]
    pub program: Vec<String>,
    /// Write every executed control period as CSV `t,q1..q6`.
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// Test hook: close the reverse socket after N targets (ends the program).
    #[arg(long, value_name = "N")]
    pub fault_close_reverse_after: Option<u64>,
    /// Test hook: a protective stop after N targets (RTDE safety_mode 3, the arm halts).
    #[arg(long, value_name = "N")]
    pub fault_protective_stop_after: Option<u64>,
}

/// Parses `--program NAME=FILE`.
fn parse_program(s: &str) -> Result<(String, ProgramSource), String> {
    let (name, file) = s
        .split_once('=')
        .filter(|(n, f)| !n.is_empty() && !f.is_empty())
        .ok_or_else(|| format!("--program {s}: expected NAME.urp=FILE"))?;
    Ok((name.to_string(), ProgramSource::File(PathBuf::from(file))))
}

/// Runs `urplan ur sim` until it is killed or the dashboard shuts it down.
pub fn sim(a: SimArgs) -> CliResult {
    let start_q = match &a.start_q {
        Some(v) => parse_joints("--start-q", v, false)?,
        None => urplan_core::scenes::EXP1.start_q,
    };
    UR3.limits
        .check(&start_q)
        .map_err(|e| err(format!("--start-q: {e}")))?;
    let mut programs = Vec::new();
    for p in &a.program {
        programs.push(parse_program(p).map_err(err)?);
    }
    if let Some(addr) = &a.external_control {
        programs.push((
            "external_control.urp".to_string(),
            ProgramSource::ExternalControl(addr.clone()),
        ));
    }
    let cfg = SimConfig {
        rate: a.rate,
        bind: a.bind,
        rtde_port: a.rtde_port,
        secondary_port: a.secondary_port,
        primary_port: a.primary_port,
        dashboard_port: a.dashboard_port,
        start_q: start_q.map(f64::from),
        power_off: a.power_off,
        remote_control: !a.local_control,
        programs,
        log: a.log.clone(),
        faults: Faults {
            close_reverse_after: a.fault_close_reverse_after,
            protective_stop_after: a.fault_protective_stop_after,
        },
    };
    let h = start(cfg).map_err(|e| err(format!("ur sim: {e}")))?;
    println!(
        "{}",
        json!({
            "rtde_port": h.rtde_addr.port(),
            "secondary_port": h.secondary_addr.port(),
            "primary_port": h.primary_addr.port(),
            "dashboard_port": h.dashboard_addr.port(),
            "rate_hz": a.rate,
        })
    );
    let _ = io::stdout().flush();
    let mut seen = 0;
    while !h.shut_down() {
        thread::sleep(Duration::from_millis(20));
        let p = h.programs();
        for r in &p[seen..] {
            eprintln!(
                "ur sim: program ended: {:?} after {} periods ({} targets, largest tracking error {:.6} rad)",
                r.end,
                r.periods,
                r.targets.len(),
                r.max_model_error
            );
            faults::print_program_end(r, a.rate);
        }
        seen = p.len();
    }
    eprintln!("ur sim: shut down by the dashboard");
    h.shutdown();
    Ok(())
}
