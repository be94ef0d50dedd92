//! The robot's capsule model, scenes of boxes, and clearance queries.
