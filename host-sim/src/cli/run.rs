//! `urplan run`: the whole job on a scene ([`crate::pipeline::run`]): plan
//! in joint space, time the path into setpoints, stream them with the
//! driver's sender over a real pseudo-terminal to the simulated control
//! box, and watch what the box executes with the independent monitor.

use clap::Args;

use super::args::{LineArgs, ProblemArgs, SpaceArg};
use super::output::{CliError, CliResult, err, opt, print_json};
use crate::pipeline::{Run, RunReport, RunSettings, run as run_pipeline};
use crate::problem::Planners;

/// Arguments of `urplan run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// The problem (planned in joint space: the robot moves its joints).
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Random seed of the planner (Xoshiro256++).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Fraction of the joint speed limits to use, 0 < S ≤ 1.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f32,
    /// The line to the control box.
    #[command(flatten)]
    pub line: LineArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Pictures of the executed motion (`--plot DIR`, `--view`).
    #[command(flatten)]
    pub plot: super::plot::PlotHook,
}

/// Runs `urplan run`: prints the report, fails unless the motion completed safely.
pub fn run(a: RunArgs) -> CliResult {
    let done = execute(&a)?;
    if a.json {
        print_json(&done.report);
    } else {
        emit(&done.report);
    }
    done.result().map_err(|e| err(format!("run: {e}")))
}

/// The whole job without printing (the `--plot` pictures are written):
/// the run, whatever its outcome; an error only when it could not run.
pub fn execute(a: &RunArgs) -> Result<Run, CliError> {
    // The robot moves its joints: run plans in joint space whatever the
    // (CLI-hidden) space field of the problem says.
    let mut args = a.problem.clone();
    args.space = SpaceArg::Joint;
    let problem = args.problem()?;
    let mut planners = Planners::new();
    let settings = RunSettings {
        speed: a.speed,
        line: a.line.settings(),
    };
    let done = run_pipeline(&problem, a.seed, &mut planners, &settings)
        .map_err(|e| err(format!("run: {e}")))?;
    if !done.executed.is_empty() {
        let (pl, ex) = (&planners, &done.executed);
        let plan = &done.report.plan;
        super::plot::write_run(&a.plot, &problem, plan, pl, a.seed, ex, done.period)?;
    }
    Ok(done)
}

fn emit(r: &RunReport) {
    println!("urplan run: scene {}, seed {}", r.scene, r.seed);
    let p = &r.plan;
    println!(
        "plan        {} in {} iterations, {:.3} ms; path {:.4} rad over {} waypoints",
        p.outcome.status.name(),
        p.outcome.stats.iterations,
        p.planning_time_s * 1e3,
        p.outcome.stats.path_length,
        p.path.len(),
    );
    if let Some(t) = &r.trajectory {
        println!(
            "trajectory  {:.3} s blended ({:.3} s stop-and-go), {} setpoints at {} Hz",
            t.duration_s, t.duration_stop_and_go_s, t.setpoints, t.rate_hz
        );
    }
    if let Some(l) = &r.link {
        let k = &l.report;
        println!(
            "link        {}: {} sent, {} executed, {} CRC rejects, {} other rejects, {:.1} bytes a setpoint at {} baud",
            k.outcome,
            k.sent,
            k.executed,
            k.rejected_crc,
            k.rejected_other,
            k.bytes_per_setpoint,
            l.baud
        );
        println!(
            "execution   {:.3} s from the first executed setpoint to the last, {} holds (control periods held mid-motion), line load {} %",
            k.executed_s,
            k.holds,
            opt(r.line_load.map(|x| 100.0 * x), 1),
        );
    }
    if let Some(m) = &r.monitor {
        println!(
            "monitor     min clearance {:.6} m over the executed motion, {} unsafe steps, {} deviating setpoints",
            m.min_clearance_m, m.unsafe_steps, m.deviating_setpoints
        );
    }
    println!("outcome     {}", r.outcome);
}
