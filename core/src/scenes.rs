//! The thesis's three experiments (`data/scenes/exp1..3.json`), compiled in
//! as constant data so that firmware can plan them without a file system.
//!
//! World frame: z up, floor at z = 0, metres. Poses (`goal_position`,
//! `goal_rotation`) are of the flange in the world frame; the robot base
//! (DH frame 0) stands at `robot_base` with identity rotation.

/// An axis-aligned box obstacle as written in a scene file (world frame, metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxSpec {
    /// The obstacle's name, used in clearance reports.
    pub name: &'static str,
    /// Minimum corner (x, y, z), metres.
    pub min: [f32; 3],
    /// Maximum corner (x, y, z), metres.
    pub max: [f32; 3],
}

/// A planning problem as written in a scene file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneSpec {
    /// Short name (`exp1`, ...).
    pub name: &'static str,
    /// Position of the robot base (DH frame 0) in the world, metres; rotation is identity.
    pub robot_base: [f32; 3],
    /// Safety margin subtracted from every distance, metres (the thesis's `security_offset`).
    pub margin: f32,
    /// The obstacles.
    pub boxes: &'static [BoxSpec],
    /// Start joint configuration, radians.
    pub start_q: [f32; 6],
    /// Goal flange position in the world frame, metres.
    pub goal_position: [f32; 3],
    /// Goal flange rotation in the world frame, row-major.
    pub goal_rotation: [[f32; 3]; 3],
    /// Valid IK solutions of the goal pose listed by the scene's author
    /// (for cross-checking; planners compute their own).
    pub goal_q_candidates: &'static [[f32; 6]],
}

include!(concat!(env!("OUT_DIR"), "/scene_data.rs"));

/// Looks a built-in scene up by name (`exp1`, `exp2`, `exp3`).
pub fn by_name(name: &str) -> Option<&'static SceneSpec> {
    ALL.iter().copied().find(|s| s.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{IkOptions, UR3, inverse, pose_from_parts};

    #[test]
    fn goal_candidates_are_ik_solutions_of_the_goal_pose() {
        for spec in ALL {
            let p = spec.goal_position;
            let b = spec.robot_base;
            let goal = pose_from_parts([p[0] - b[0], p[1] - b[1], p[2] - b[2]], spec.goal_rotation);
            let opts = IkOptions {
                near: Some(spec.start_q),
                free_q6: 0.0,
            };
            let sols = inverse(&UR3.dh, &UR3.limits, &goal, &opts).unwrap();
            assert_eq!(sols.len(), 8, "{}", spec.name);
            for cand in spec.goal_q_candidates {
                let found = sols
                    .iter()
                    .any(|s| s.iter().zip(cand).all(|(a, b)| (a - b).abs() < 1e-4));
                assert!(
                    found,
                    "{}: candidate {cand:?} not among {:?}",
                    spec.name, sols.solutions
                );
            }
        }
    }

    #[test]
    fn goal_rotations_are_rotations() {
        for spec in ALL {
            crate::kinematics::check_rotation(&spec.goal_rotation)
                .unwrap_or_else(|e| panic!("{}: goal_rotation: {e}", spec.name));
        }
    }

    #[test]
    fn lookup_by_name() {
        assert_eq!(by_name("exp2").map(|s| s.name), Some("exp2"));
        assert!(by_name("exp4").is_none());
    }
}
