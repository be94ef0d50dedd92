//! # urplan-driver
//!
//! The link between the planner and the robot's control box (work in progress).
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
