//! Command-line parsing and dispatch. Each subcommand's arguments and code
//! live in its own module; this file only lists them.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

use crate::kin_cmd;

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
    Fk(kin_cmd::FkArgs),
    /// Inverse kinematics: every joint configuration reaching a flange pose.
    Ik(kin_cmd::IkArgs),
}

/// Runs the command line; errors are one line on stderr and a nonzero exit.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Fk(a) => kin_cmd::fk(a),
        Command::Ik(a) => kin_cmd::ik(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("urplan: {e}");
            ExitCode::FAILURE
        }
    }
}
