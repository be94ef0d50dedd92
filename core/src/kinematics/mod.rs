//! UR kinematics: model data, forward kinematics of the standard DH chain,
//! and the closed-form inverse kinematics of the UR family.

mod fk;
mod ik;
mod model;
mod rotation;

pub use fk::{Pose, forward, forward_all, link_transform, pose_from_parts};
pub use ik::*;
pub use model::*;
pub use rotation::{ROTATION_TOLERANCE, RotationError, check_rotation, rotation_deviation};
