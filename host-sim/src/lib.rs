//! The `urplan` command's library: scene files, the subcommands, the
//! simulated control box, benchmarks.

pub mod cli;
pub mod kin_cmd;
pub mod output;
pub mod traj_cmd;
