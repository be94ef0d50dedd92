//! End-to-end scenarios across urplan's crates live in `tests/tests/`; this
//! library holds what they share.

use urplan_core::collision::Scene;
use urplan_core::kinematics::pose_from_parts;
use urplan_core::plan::{GoalSet, GoalTurns, POSE_GOALS};
use urplan_core::scenes::SceneSpec;
use urplan_core::space::JointSpace;

/// A built-in scene and the goal set of its goal pose from its start (the
/// collision-free IK solutions nearest the start, then their turns).
///
/// # Panics
/// If the built-in scene does not build or its goal has no valid solution
/// (both would be bugs in the compiled-in data).
pub fn scene_and_goals(spec: &SceneSpec) -> (Scene<8>, GoalSet<6, POSE_GOALS>) {
    let scene: Scene<8> = Scene::from_spec(spec).expect("built-in scene");
    let goals = GoalSet::pose(
        &JointSpace::new(&scene),
        &pose_from_parts(spec.goal_position, spec.goal_rotation),
        &spec.start_q,
        None,
        GoalTurns::default(),
    )
    .expect("built-in goal");
    (scene, goals)
}
