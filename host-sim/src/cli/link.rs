//! `urplan link-test`: the driver's sender streaming a synthetic motion to
//! the simulated control box over a real pseudo-terminal pair, paced to a
//! baud rate and through the seeded fault injector, in simulated time
//! ([`crate::link`]).

use clap::Args;
use serde::Serialize;

use super::args::LineArgs;
use super::output::{CliResult, err, print_json, progress_bar};
use crate::link::{LinkOutcome, LinkReport, line_load, stream_over_pty, synthetic_motion};
use crate::trajectory::Rate;

/// Most setpoints `link-test` streams in one run.
pub const MAX_SETPOINTS: u32 = 1_000_000;

/// Arguments of `urplan link-test`.
#[derive(Args, Debug)]
pub struct LinkTestArgs {
    /// Setpoints to stream, 1 to 1 000 000.
    #[arg(long, default_value_t = 10_000)]
    pub setpoints: u32,
    /// The line.
    #[command(flatten)]
    pub line: LineArgs,
    /// Seed of the fault injectors.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `urplan link-test --json`.
#[derive(Serialize)]
struct LinkTestReport<'a> {
    #[serde(flatten)]
    report: &'a LinkReport,
    rate_hz: Rate,
    baud: u32,
    line_load: f64,
}

/// Runs one link test, telling `progress` the setpoints executed: the
/// report and the line rate.
pub fn run_link_test(
    a: &LinkTestArgs,
    progress: Option<&dyn Fn(u64)>,
) -> Result<(LinkReport, u32), crate::link::LinkError> {
    let line = a.line.settings();
    line.check()?;
    let motion = synthetic_motion(a.setpoints, line.rate_hz());
    let baud = line.baud_for(&motion);
    let setup = line.setup(a.seed, [0.0; 6], baud);
    stream_over_pty(&motion, &setup, progress).map(|(report, _)| (report, baud))
}

/// Runs `urplan link-test`: fails unless every setpoint was executed, in
/// order and unchanged.
pub fn link_test(a: LinkTestArgs) -> CliResult {
    if a.setpoints == 0 || a.setpoints > MAX_SETPOINTS {
        return Err(err(format!(
            "--setpoints: {} is outside 1..={MAX_SETPOINTS}",
            a.setpoints
        )));
    }
    let bar = progress_bar(u64::from(a.setpoints), "setpoints executed", a.json);
    let tell = |n: u64| {
        if let Some(b) = &bar {
            b.set_position(n);
        }
    };
    let result = run_link_test(&a, Some(&tell));
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let (r, baud) = result?;
    let rate = a.line.rate;
    let load = line_load(r.bytes_per_setpoint, rate.hz() as u16, baud);
    if a.json {
        print_json(&LinkTestReport {
            report: &r,
            rate_hz: rate,
            baud,
            line_load: load,
        });
    } else {
        println!(
            "link test      {} setpoints at {} Hz, {} baud, drop {} corrupt {} (per byte), seed {}",
            a.setpoints, rate, baud, a.line.fault_drop, a.line.fault_corrupt, a.seed
        );
        println!("outcome        {}", r.outcome);
        println!(
            "sent           {:>8}   accepted {:>8}   executed {:>8}",
            r.sent, r.accepted, r.executed
        );
        println!(
            "rejected       {:>8} CRC, {} other",
            r.rejected_crc, r.rejected_other
        );
        println!(
            "ahead of order {:>8} (kept aside), {} duplicates",
            r.gaps, r.duplicates
        );
        println!(
            "resent         {:>8}   holds {} (control periods held mid-motion)",
            r.resent, r.holds
        );
        println!(
            "order/content  {} out of order, {} mismatched",
            r.out_of_order_executed, r.mismatched
        );
        println!(
            "frame          {:.2} bytes a setpoint; line load {:.1} %",
            r.bytes_per_setpoint,
            100.0 * load
        );
        println!(
            "pace           {:.3} (1.000: executed at the control rate); executed in {:.3} s",
            r.pace, r.executed_s
        );
        println!(
            "time           {:.3} s simulated, {:.3} s wall, {:.0} frames/s through the pty",
            r.sim_s, r.wall_s, r.frames_per_s
        );
    }
    if r.out_of_order_executed > 0 || r.mismatched > 0 {
        return Err(err(format!(
            "link broke its guarantees: {} executed out of order, {} mismatched",
            r.out_of_order_executed, r.mismatched
        )));
    }
    if r.outcome != LinkOutcome::Completed {
        return Err(err(format!(
            "link-test: the stream did not complete ({} of {} setpoints executed): {}",
            r.executed, a.setpoints, r.outcome
        )));
    }
    Ok(())
}
