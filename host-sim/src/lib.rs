//! The `urplan` command's library: scene files, the subcommands, the
//! simulated control box, benchmarks.

pub mod bench;
pub mod clearance_cmd;
pub mod cli;
pub mod control_box;
pub mod frame_cmd;
pub mod kin_cmd;
pub mod link_cmd;
pub mod model_cmd;
pub mod monitor;
pub mod output;
pub mod plan_cmd;
pub mod plot;
pub mod run;
pub mod scene_file;
pub mod suite;
pub mod traj_cmd;
pub mod ur;
