//! Closed-form inverse kinematics of the UR family.
