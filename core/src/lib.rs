//! # urplan-core
//!
//! A `no_std`, heap-free motion-planning core for the Universal Robots UR3:
//! kinematics (forward and closed-form inverse), a capsule/AABB collision
//! model, fixed-capacity RRT and RRT-Connect planners with certified edge
//! checks, path shortcutting, and time parameterisation into joint setpoints.
//!
//! Nothing here allocates, reads a clock or owns a random generator: storage
//! capacities are const generics, randomness is a `rand_core` generator the
//! caller passes in, and all arithmetic is `f32` through `libm`, so the same
//! seed gives the same plan on x86 and on a Cortex-M.
//!
//! ```
//! use urplan_core::kinematics::{forward, UR3};
//!
//! // The UR3 stretched straight up: the flange sits on the base's z axis.
//! let q = [0.0, -core::f32::consts::FRAC_PI_2, 0.0, -core::f32::consts::FRAC_PI_2, 0.0, 0.0];
//! let flange = forward(&UR3.dh, &q);
//! let z = flange.translation.vector.z;
//! assert!((z - (0.1519 + 0.24365 + 0.21325 + 0.08535)).abs() < 1e-5);
//! ```
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
// `!(x >= 0.0)` is how this crate says "not a valid number, or NaN": the
// negation is what makes NaN fail the test.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod collision;
pub mod geometry;
pub mod kinematics;
pub mod math;
pub mod plan;
pub mod scenes;
pub mod space;
pub mod traj;
