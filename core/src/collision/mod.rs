//! The robot's capsule model, scenes of boxes, and clearance queries.
//!
//! The UR3 is a set of capsules, each fixed to one DH frame
//! ([`UR3_CAPSULES`], compiled from `data/ur3-capsules.json`), plus an
//! optional [`Tool`] capsule on the flange. A [`Scene`] holds boxes, the floor
//! plane z = 0, the robot base pose and a safety margin, and answers
//! [`Scene::clearance`]: the smallest signed distance from the arm to the
//! scene and to itself, minus the margin. [`sweep_radii`] bounds how far each
//! joint can move the capsules it carries, for the planner's certified edges.
//!
//! ```
//! use urplan_core::collision::{Obstacle, Scene};
//! use urplan_core::scenes::EXP1;
//!
//! let scene: Scene<8> = Scene::from_spec(&EXP1).unwrap();
//! let c = scene.clearance(&EXP1.start_q);
//! assert!(c.distance > 0.0 && scene.is_valid(&EXP1.start_q));
//! assert_eq!(scene.capsule_name(c.capsule), Some("forearm"));
//! assert_eq!(scene.obstacle_name(c.obstacle), "wrist3");
//! assert!(matches!(c.obstacle, Obstacle::Capsule(_)));
//! ```

mod robot;
mod scene;
mod sweep;

pub use robot::{
    CAPSULE_FIT_DH, CapsuleSpec, TOOL_NAME, Tool, UR3_CAPSULE_COUNT, UR3_CAPSULES,
    UR3_CHECKED_PAIR_COUNT, UR3_CHECKED_PAIRS, UR3_IGNORED_PAIRS, UR3_STATIC_CAPSULES,
    world_frames,
};
pub use scene::{
    Clearance, FLOOR_NAME, INVALID_JOINT_NAME, MAX_CAPSULES, NAME_LEN, Obstacle, Scene, SceneError,
    Solid, TOOL_INDEX,
};
pub use sweep::{sweep_radii, sweep_radii_by_frame};
