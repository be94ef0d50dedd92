//! urplan's host library and the `urplan` command.
//!
//! The library (no clap): the problem and one planning run of it
//! ([`problem`]), the pipeline plan → time → stream → monitor
//! ([`pipeline`], [`trajectory`], [`link`], [`control_box`], [`monitor`]),
//! scene files ([`scene_file`]), the suite ([`suite`]), pictures
//! ([`plot`]), a real or simulated UR over Ethernet ([`ur`]). Reports are
//! `serde::Serialize`, errors are enums per operation. The command
//! ([`cli`]) parses arguments, calls the library and prints; nothing
//! outside `cli` imports it (`tests/layers.rs` checks).

pub mod control_box;
pub mod input;
pub mod link;
pub mod monitor;
pub mod pipeline;
pub mod plot;
pub mod problem;
pub mod scene_file;
pub mod stats;
pub mod suite;
pub mod trajectory;
pub mod ur;

pub mod cli;

/// `ur::sim`'s imports from before the library/CLI split: it defines the
/// `ur sim` command beside the simulator (its split is the UR rework's).
#[doc(hidden)]
pub mod kin_cmd {
    pub use crate::input::parse_joints;
}
#[doc(hidden)]
pub use cli::output;
