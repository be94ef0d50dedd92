//! UR kinematics: model data, forward kinematics of the standard DH chain,
//! and the closed-form inverse kinematics of the UR family.

mod fk;
mod ik;
mod model;

pub use fk::{forward, forward_all, link_transform, pose_from_parts, Pose};
pub use ik::*;
pub use model::*;
