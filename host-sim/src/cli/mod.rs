//! The `urplan` command: argument parsing (clap lives here and only
//! here), dispatch, and the text and JSON the user reads. Each subcommand's
//! arguments and code live in their own module; the work is the library's.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

pub mod args;
pub mod bench;
pub mod clearance;
pub mod frame;
pub mod kin;
pub mod link;
pub mod model;
pub mod output;
pub mod plan;
pub mod plot;
pub mod run;
pub mod suite;
pub mod ur;
pub mod ur_sim;

/// urplan: whole-arm motion planning for the UR3.
#[derive(Parser, Debug)]
#[command(name = "urplan", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Forward kinematics: the flange pose of a joint configuration.
    Fk(kin::FkArgs),
    /// The whole job: plan, time the path, stream it to the simulated control box, monitor it.
    Run(run::RunArgs),
    /// Plan a motion on a scene (joint space or the thesis's point spaces).
    Plan(plan::PlanArgs),
    /// Benchmarks: the thesis's planning protocol, the suite, or kinematics timings.
    Bench(bench::BenchArgs),
    /// Inverse kinematics: every joint configuration reaching a flange pose.
    Ik(kin::IkArgs),
    /// The robot model as compiled in: capsules, ignored pairs, joint limits, sweep radii.
    Model(model::ModelArgs),
    /// Clearance of a joint configuration in a scene (signed distance minus the margin).
    Clearance(clearance::ClearanceArgs),
    /// Stream a synthetic motion to the simulated control box over a pty pair.
    LinkTest(link::LinkTestArgs),
    /// Decode or encode one link frame.
    Frame(frame::FrameArgs),
    /// A real UR control box over Ethernet: URScript, the reverse interface, RTDE, a simulated UR.
    Ur(ur::UrArgs),
    /// Pictures of a plan: the scene in four views, the trees, the joint curves (SVG and PNG).
    Plot(plot::PlotArgs),
    /// A GIF of the arm executing the timed motion, with the clearance of every frame.
    Animate(plot::AnimateArgs),
    /// The MotionBenchMaker-style problem suite: `suite generate --out DIR`.
    Suite(suite::SuiteArgs),
}

/// Runs the command line; errors are one line on stderr and a nonzero exit.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Fk(a) => kin::fk(a),
        Command::Run(a) => run::run(a),
        Command::Plan(a) => plan::plan(a),
        Command::Bench(a) => bench::bench(a),
        Command::Suite(a) => suite::suite(a),
        Command::Ik(a) => kin::ik(a),
        Command::Model(a) => model::model(a),
        Command::Clearance(a) => clearance::clearance(a),
        Command::LinkTest(a) => link::link_test(a),
        Command::Frame(a) => frame::frame(a),
        Command::Ur(a) => ur::ur(a),
        Command::Plot(a) => plot::plot(a),
        Command::Animate(a) => plot::animate(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("urplan: {e}");
            ExitCode::FAILURE
        }
    }
}
