//! End-to-end scenarios across urplan's crates live in `tests/tests/`; this
//! library holds what they share.

use urplan_core::collision::Scene;
use urplan_core::kinematics::{Joints, pose_from_parts};
use urplan_core::scenes::SceneSpec;
use urplan_core::space::JointSpace;

/// A built-in scene and the collision-free IK solutions of its goal pose,
/// each nearest to its start.
///
/// # Panics
/// If the built-in scene does not build or its goal has no valid solution
/// (both would be bugs in the compiled-in data).
pub fn scene_and_goals(spec: &SceneSpec) -> (Scene<8>, heapless::Vec<Joints, 8>) {
    let scene: Scene<8> = Scene::from_spec(spec).expect("built-in scene");
    let goals = JointSpace::new(&scene)
        .goal_configurations(
            &pose_from_parts(spec.goal_position, spec.goal_rotation),
            &spec.start_q,
        )
        .expect("built-in goal");
    (scene, goals)
}
