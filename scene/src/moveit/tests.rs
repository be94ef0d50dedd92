//! The MoveIt reader on small hand-written messages: what it reads, and
//! that every refusal is one line naming the element. The real
//! MotionBenchMaker files are read in `scene/tests/mbm.rs`.

use super::*;

const SCENE: &str = r#"
name: test
robot_model_name: ur5_robotiq85
fixed_frame_transforms:
  - child_frame_id: world
    transform: {translation: [0, 0, 0], rotation: [0, 0, 0, 1]}
  - header: {frame_id: world}
    child_frame_id: table
    transform:
      translation: {x: 1, y: 0, z: 0.5}
      rotation: {x: 0, y: 0, z: 0.7071067811865476, w: 0.7071067811865476}
world:
  collision_objects:
    - id: shelf
      primitives:
        - type: box
          dimensions: [0.4, 0.2, 0.02]
      primitive_poses:
        - position: [0.5, 0.1, 0.8]
          orientation: [0, 0, 0, 1]
    - id: can
      header: {frame_id: table}
      pose:
        position: [0.1, 0, 0]
        orientation: [0, 0, 0, 1]
      primitives:
        - type: cylinder
          dimensions: [0.12, 0.03]
        - {type: sphere, dimensions: [0.05]}
      primitive_poses:
        - position: [0, 0, 0.06]
          orientation: [0, 0, 0, 1]
        - position: {x: 0, y: 0, z: 0.2}
          orientation: {x: 0, y: 0, z: 0, w: 1}
robot_state:
  joint_state:
    name: [a, b]
    position: [0, 0.5]
allowed_collision_matrix:
  entry_names: [base_link, wrist_3_link, can]
  entry_values:
    - [false, true, false]
    - [true, false, true]
    - [false, true, false]
"#;

const REQUEST: &str = r#"
group_name: manipulator
planner_id: RRTConnect
allowed_planning_time: 60
num_planning_attempts: 2
start_state:
  joint_state:
    name: [j1, j2, finger]
    position: [0.1, -0.2, 0]
goal_constraints:
  - joint_constraints:
      - {joint_name: j1, position: 1.0}
      - {joint_name: j2, position: -1.0, tolerance_above: 0.01, tolerance_below: 0.01}
"#;

fn close(a: [f64; 3], b: [f64; 3]) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() < 1e-9)
}

#[test]
fn a_scene_reads_into_world_solids() {
    let s = PlanningScene::parse(SCENE).unwrap();
    assert_eq!(
        (s.name.as_str(), s.robot_model_name.as_str()),
        ("test", "ur5_robotiq85")
    );
    let names: Vec<&str> = s.solids.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["shelf", "can[0]", "can[1]"]);
    assert_eq!(
        s.solids[0].shape,
        Shape::Box {
            size: [0.4, 0.2, 0.02]
        }
    );
    assert!(close(s.solids[0].pose.position, [0.5, 0.1, 0.8]));
    assert_eq!(
        s.solids[1].shape,
        Shape::Cylinder {
            height: 0.12,
            radius: 0.03
        }
    );
    assert_eq!(s.solids[2].shape, Shape::Sphere { radius: 0.05 });
    // The can's frame: the table frame (1, 0, 0.5), turned 90° about z,
    // then the object pose 0.1 along the table's x (the world's y).
    assert!(close(s.solids[1].pose.position, [1.0, 0.1, 0.56]));
    assert!(close(s.solids[2].pose.position, [1.0, 0.1, 0.7]));
    let r = s.solids[1].pose.rotation();
    assert!(close([r[0][0], r[1][0], r[2][0]], [0.0, 1.0, 0.0]));
    assert_eq!(s.solids[1].object, "can");
    assert_eq!(s.frames.len(), 2);
    assert!(close(
        s.frame("table", None).unwrap().position,
        [1.0, 0.0, 0.5]
    ));
    assert_eq!(s.frame("", None), Some(Pose::IDENTITY));
    assert_eq!(
        s.frame("base_link", Some("base_link")),
        Some(Pose::IDENTITY)
    );
    assert_eq!(s.frame("nowhere", None), None);
    assert_eq!(s.robot_state.len(), 2);
    assert!(s.check_robot("ur5_robotiq85").is_ok());
    assert_eq!(
        s.check_robot("ur3").unwrap_err().to_string(),
        "robot_model_name: the scene is for 'ur5_robotiq85', not for the robot 'ur3'"
    );
}

#[test]
fn the_acm_exempts_link_object_pairs_and_reports_robot_pairs() {
    let s = PlanningScene::parse(SCENE).unwrap();
    // Capsules on base_link, wrist_3_link (two) and a link the ACM does not name.
    let links = ["base_link", "wrist_3_link", "wrist_3_link", "tool0"];
    let ex = s.exempt_capsules(&links);
    assert_eq!(ex, vec![vec![], vec![1, 2], vec![1, 2]]);
    assert_eq!(s.allowed_touches(), vec![("wrist_3_link", "can")]);
    assert_eq!(s.allowed_robot_pairs(), vec![("base_link", "wrist_3_link")]);
    // A default entry lets every link touch the shelf.
    let with_default = SCENE.replace(
        "  entry_names:",
        "  default_entry_names: [shelf]\n  default_entry_values: [true]\n  entry_names:",
    );
    let s = PlanningScene::parse(&with_default).unwrap();
    assert_eq!(s.exempt_capsules(&links)[0], vec![0, 1, 2, 3]);
}

#[test]
fn near_unit_quaternions_are_normalised() {
    let text = SCENE.replace(
        "orientation: [0, 0, 0, 1]\n    - id: can",
        "orientation: [0, 0, 0, 1.0009]\n    - id: can",
    );
    let s = PlanningScene::parse(&text).unwrap();
    assert_eq!(s.solids[0].pose.orientation, [0.0, 0.0, 0.0, 1.0]);
}

/// Each refusal: one line, naming the element (and the object), as the
/// issue asks for bad input.
#[test]
fn bad_scenes_name_the_element() {
    let cases: &[(String, &str)] = &[
        (
            REQUEST.to_string(),
            "not a moveit_msgs/PlanningScene: its keys are those of a moveit_msgs/MotionPlanRequest",
        ),
        (
            "joint_trajectory: {joint_names: [a]}".into(),
            "not a moveit_msgs/PlanningScene: its keys are those of a moveit_msgs/RobotTrajectory",
        ),
        (
            "- a\n- b\n".into(),
            "expected a moveit_msgs/PlanningScene (a YAML map), found a list",
        ),
        ("".into(), "expected a moveit_msgs/PlanningScene (a YAML map), found nothing"),
        ("world: [unclosed".into(), "YAML: did not find expected"),
        (
            SCENE.replace("name: test", "nmae: test"),
            "YAML: unknown field `nmae`, expected one of",
        ),
        (
            SCENE.replace("dimensions: [0.4, 0.2, 0.02]", "dimensions: [0.4, -0.2, 0.02]"),
            "world.collision_objects[0].primitives[0].dimensions[1]: -0.2 m is negative (object 'shelf')",
        ),
        (
            SCENE.replace("dimensions: [0.12, 0.03]", "dimensions: [0.12, -0.03]"),
            "world.collision_objects[1].primitives[0].dimensions[1]: -0.03 m is negative (object 'can')",
        ),
        (
            SCENE.replace("dimensions: [0.05]", "dimensions: [-0.05]"),
            "world.collision_objects[1].primitives[1].dimensions[0]: -0.05 m is negative (object 'can')",
        ),
        (
            SCENE.replace("dimensions: [0.12, 0.03]", "dimensions: [0.12]"),
            "world.collision_objects[1].primitives[0].dimensions: expected 2 numbers [height, radius], got 1 (object 'can')",
        ),
        (
            SCENE.replace("dimensions: [0.4, 0.2, 0.02]", "dimensions: [0.4, .nan, 0.02]"),
            "world.collision_objects[0].primitives[0].dimensions[1]: NaN is not a finite 32-bit number",
        ),
        (
            SCENE.replace("position: [0.5, 0.1, 0.8]", "position: [0.5, 1e39, 0.8]"),
            "world.collision_objects[0].primitive_poses[0].position[1]: 1000000000000000000000000000000000000000 is not a finite 32-bit number",
        ),
        (
            SCENE.replace(
                "orientation: [0, 0, 0, 1]\n    - id: can",
                "orientation: [0, 0, 0, 0.5]\n    - id: can",
            ),
            "world.collision_objects[0].primitive_poses[0].orientation: norm 0.5 is not 1 within 0.001: not a rotation (object 'shelf')",
        ),
        (
            SCENE.replace(
                "orientation: [0, 0, 0, 1]\n    - id: can",
                "orientation: [0, 0, 0, 1.002]\n    - id: can",
            ),
            "world.collision_objects[0].primitive_poses[0].orientation: norm 1.002 is not 1 within 0.001",
        ),
        (
            SCENE.replace(
                "rotation: {x: 0, y: 0, z: 0.7071067811865476, w: 0.7071067811865476}",
                "rotation: {x: 0, y: 0, z: 0, w: 2}",
            ),
            "fixed_frame_transforms[1].transform.orientation: norm 2 is not 1 within 0.001: not a rotation (frame 'table')",
        ),
        (
            SCENE.replace("orientation: [0, 0, 0, 1]\n    - id: can", "orientation: [0, 0, 1]\n    - id: can"),
            "YAML: world.collision_objects[0].primitive_poses[0].orientation: expected 4 numbers, got 3",
        ),
        (
            SCENE.replace("type: cylinder", "type: cone"),
            "world.collision_objects[1].primitives[0].type: cones are not supported (box, cylinder and sphere are) (object 'can')",
        ),
        (
            SCENE.replace("type: cylinder", "type: 7"),
            "YAML: world.collision_objects[1].primitives[0].type: primitive type 7 is not one of 1 (box) to 4 (cone)",
        ),
        (
            SCENE.replace(
                "    - id: can\n",
                "    - id: can\n      meshes: [{triangles: [[0, 1, 2]], vertices: [[0, 0, 0], [1, 0, 0], [0, 1, 0]]}]\n",
            ),
            "world.collision_objects[1].meshes: mesh objects are not supported (box, cylinder and sphere primitives are) (object 'can')",
        ),
        (
            SCENE.replace("    - id: can\n", "    - id: can\n      planes: [{coef: [0, 0, 1, 0]}]\n"),
            "world.collision_objects[1].planes: plane objects are not supported",
        ),
        (
            SCENE.replace("    - id: can\n", "    - id: can\n      operation: 1\n"),
            "world.collision_objects[1].operation: 1 not supported: only ADD (0)",
        ),
        (
            SCENE.replace("    - id: can\n", "    - id: shelf\n"),
            "world.collision_objects[1].id: 'shelf' is given twice",
        ),
        (
            SCENE.replace("header: {frame_id: table}", "header: {frame_id: wrist_3_link}"),
            "world.collision_objects[1].header.frame_id: frame 'wrist_3_link' is neither the planning frame nor one of fixed_frame_transforms",
        ),
        (
            SCENE.replace("        - {type: sphere, dimensions: [0.05]}\n", ""),
            "world.collision_objects[1].primitive_poses: 2 poses for 1 primitives (object 'can')",
        ),
        (
            SCENE.replace(
                "robot_state:\n",
                "robot_state:\n  attached_collision_objects: [{link_name: wrist_3_link, object: {id: tool}}]\n",
            ),
            "robot_state.attached_collision_objects: attached objects are not supported",
        ),
        (
            SCENE.replace("name: test", "name: test\nis_diff: true"),
            "is_diff: a scene diff (is_diff: true) needs the scene it applies to: not supported",
        ),
        (
            SCENE.replace("name: test", "name: test\nlink_padding: [{link_name: ee_link, padding: 0.01}]"),
            "link_padding[0]: padding 0.01 m on 'ee_link' not supported",
        ),
        (
            SCENE.replace("name: test", "name: test\nlink_scale: [{link_name: ee_link, scale: 1.1}]"),
            "link_scale[0]: scale 1.1 on 'ee_link' not supported",
        ),
        (
            SCENE.replace("world:\n", "world:\n  octomap: {octomap: {data: [1, 2, 3]}}\n"),
            "world.octomap: octomaps are not supported",
        ),
        (
            SCENE.replace("    - [false, true, false]\n    - [true, false, true]", "    - [false, false, false]\n    - [true, false, true]"),
            "allowed_collision_matrix.entry_values[0][1]: false but [1][0] is true: the matrix must be symmetric ('base_link', 'wrist_3_link')",
        ),
    ];
    for (text, want) in cases {
        let e = PlanningScene::parse(text)
            .map(|_| panic!("{want}: parsed"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(want), "{e:?} does not start with {want:?}");
        assert!(!e.contains('\n'), "{e:?} is not one line");
    }
}

#[test]
fn empty_unsupported_elements_are_accepted() {
    // What `rostopic echo` writes for a scene without them.
    let text = SCENE.replace(
        "world:\n",
        "link_padding: [{link_name: ee_link, padding: 0}]\nobject_colors: [{id: can, color: {r: 1, g: 0, b: 0, a: 1}}]\nworld:\n  octomap:\n    header: {frame_id: world}\n    origin: {position: [0, 0, 0], orientation: [0, 0, 0, 1]}\n    octomap: {binary: false, id: '', resolution: 0.05, data: []}\n",
    ).replace(
        "robot_state:\n",
        "robot_state:\n  multi_dof_joint_state: {header: {frame_id: world}, joint_names: [], transforms: []}\n  attached_collision_objects: []\n  is_diff: false\n",
    );
    let s = PlanningScene::parse(&text).unwrap();
    assert_eq!(s.solids.len(), 3);
}

#[test]
fn oversized_and_hostile_inputs_are_refused() {
    let big = format!("name: {}\n", "x".repeat(crate::MAX_FILE_BYTES as usize));
    assert!(matches!(
        PlanningScene::parse(&big),
        Err(Error::TooLarge { .. })
    ));
    assert!(matches!(
        MotionPlanRequest::parse(&big),
        Err(Error::TooLarge { .. })
    ));
    // A billion laughs: serde_yaml_ng's alias budget refuses it at once.
    let mut bomb = String::from("a: &a [x, x, x, x, x, x, x, x, x, x]\n");
    for i in 0..12 {
        let prev = if i == 0 {
            "a".to_string()
        } else {
            format!("b{}", i - 1)
        };
        bomb.push_str(&format!(
            "b{i}: &b{i} [*{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}]\n"
        ));
    }
    let t = std::time::Instant::now();
    let e = PlanningScene::parse(&bomb).unwrap_err().to_string();
    assert!(e.starts_with("YAML: "), "{e}");
    assert!(t.elapsed().as_secs() < 5);
    // Deep nesting: the recursion limit.
    let deep = format!("name: {}{}", "[".repeat(10_000), "]".repeat(10_000));
    assert!(PlanningScene::parse(&deep).is_err());
}

fn robot<'a>(arm: &'a [JointLimit<'a>], fixed: &'a [(&'a str, f64)]) -> RobotJoints<'a> {
    RobotJoints {
        group: "manipulator",
        arm,
        fixed,
    }
}

/// The URDF's joint limit as it writes it (not π: 3.6·10⁻⁹ below it).
#[allow(clippy::approx_constant)]
const PI: f64 = 3.14159265;

fn joints() -> [JointLimit<'static>; 2] {
    [
        JointLimit {
            name: "j1",
            lower: -PI,
            upper: PI,
        },
        JointLimit {
            name: "j2",
            lower: -PI,
            upper: PI,
        },
    ]
}

#[test]
fn a_request_resolves_against_the_robots_joints() {
    let r = MotionPlanRequest::parse(REQUEST).unwrap();
    assert_eq!(r.group_name, "manipulator");
    assert_eq!(r.planner_id, "RRTConnect");
    assert_eq!(
        (r.allowed_planning_time, r.num_planning_attempts),
        (60.0, 2)
    );
    assert_eq!(r.start.len(), 3);
    let GoalSpec::Joints(g) = &r.goals[0] else {
        panic!("not a joint goal")
    };
    assert_eq!(g[1].tolerance_below, 0.01);
    let arm = joints();
    let fixed = [("finger", 0.0)];
    let res = r.resolve(&robot(&arm, &fixed)).unwrap();
    assert_eq!(res.start, vec![0.1, -0.2]);
    assert_eq!(res.goals, vec![Goal::Joints(vec![1.0, -1.0])]);
    // The joints in another order in the model: positions follow the model.
    let swapped = [arm[1], arm[0]];
    let res = r.resolve(&robot(&swapped, &fixed)).unwrap();
    assert_eq!(res.start, vec![-0.2, 0.1]);
}

#[test]
fn bad_requests_name_the_element() {
    let arm = joints();
    let fixed = [("finger", 0.0)];
    let rb = robot(&arm, &fixed);
    let parse_cases: &[(String, &str)] = &[
        (
            SCENE.to_string(),
            "not a moveit_msgs/MotionPlanRequest: its keys are those of a moveit_msgs/PlanningScene",
        ),
        (
            REQUEST.replace("goal_constraints:", "goal_constraints: []\nx:"),
            "YAML: ",
        ),
        (
            REQUEST.replace("planner_id: RRTConnect", "planner_id: RRTConnect\npath_constraints: {joint_constraints: [{joint_name: j1, position: 0}]}"),
            "path_constraints: path constraints are not supported",
        ),
        (
            REQUEST.replace("planner_id: RRTConnect", "planner_id: RRTConnect\ntrajectory_constraints: {constraints: [{name: c}]}"),
            "trajectory_constraints: trajectory constraints are not supported",
        ),
        (
            REQUEST.replace("planner_id: RRTConnect", "planner_id: RRTConnect\nmax_cartesian_speed: 0.1"),
            "max_cartesian_speed: Cartesian speed limits are not supported",
        ),
        (
            REQUEST.replace("    position: [0.1, -0.2, 0]", "    position: [0.1, -0.2, 0]\n  attached_collision_objects: [{link_name: ee_link}]"),
            "start_state.attached_collision_objects: attached objects are not supported",
        ),
        (
            REQUEST.replace("    position: [0.1, -0.2, 0]", "    position: [0.1, -0.2, 0]\n    velocity: [0, 0.5, 0]"),
            "start_state.joint_state.velocity[1]: 0.5 rad/s on 'j2': a moving start is not supported",
        ),
        (
            REQUEST.replace("position: [0.1, -0.2, 0]", "position: [0.1, -0.2]"),
            "start_state.joint_state.position: 2 positions for 3 names",
        ),
        (
            REQUEST.replace("name: [j1, j2, finger]", "name: [j1, j1, finger]"),
            "start_state.joint_state.name[1]: joint 'j1' is given twice",
        ),
        (
            REQUEST.replace("{joint_name: j2, position: -1.0,", "{joint_name: j1, position: -1.0,"),
            "goal_constraints[0].joint_constraints[1].joint_name: joint 'j1' is constrained twice",
        ),
        (
            REQUEST.replace("tolerance_above: 0.01", "tolerance_above: -0.01"),
            "goal_constraints[0].joint_constraints[1].tolerance_above: -0.01 is negative",
        ),
        (
            REQUEST.replace("goal_constraints:\n  - joint_constraints:\n      - {joint_name: j1, position: 1.0}\n      - {joint_name: j2, position: -1.0, tolerance_above: 0.01, tolerance_below: 0.01}\n", "goal_constraints: []\n"),
            "goal_constraints: empty: no goal",
        ),
        (
            REQUEST.replace("  - joint_constraints:", "  - position_constraints: [{link_name: ee_link, constraint_region: {primitives: [{type: sphere, dimensions: [0.01]}], primitive_poses: [{position: [0, 0, 1]}]}}]\n    joint_constraints:"),
            "goal_constraints[0]: joint constraints together with position or orientation constraints are not supported",
        ),
    ];
    for (text, want) in parse_cases {
        let e = MotionPlanRequest::parse(text)
            .map(|_| panic!("{want}: parsed"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(want), "{e:?} does not start with {want:?}");
        assert!(!e.contains('\n'), "{e:?} is not one line");
    }
    let resolve_cases: &[(String, &str)] = &[
        (
            REQUEST.replace("name: [j1, j2, finger]", "name: [j1, j9, finger]"),
            "start_state.joint_state.name[1]: unknown joint 'j9' (the robot's joints: j1, j2; fixed: finger)",
        ),
        (
            REQUEST
                .replace("name: [j1, j2, finger]", "name: [j1, finger, j3]")
                .replace("position: [0.1, -0.2, 0]", "position: [0.1, 0, 0]"),
            "start_state.joint_state.name[2]: unknown joint 'j3'",
        ),
        (
            REQUEST
                .replace("name: [j1, j2, finger]", "name: [j1, finger]")
                .replace("position: [0.1, -0.2, 0]", "position: [0.1, 0]"),
            "start_state.joint_state: no position for joint 'j2'",
        ),
        (
            REQUEST.replace("position: [0.1, -0.2, 0]", "position: [0.1, -3.5, 0]"),
            "start_state.joint_state.position[1]: -3.5 rad is outside the limits of 'j2', [-3.14159265, 3.14159265]",
        ),
        (
            REQUEST.replace("position: [0.1, -0.2, 0]", "position: [0.1, -0.2, 0.3]"),
            "start_state.joint_state.position[2]: 0.3 on 'finger', which the robot model fixes at 0",
        ),
        (
            REQUEST.replace(
                "{joint_name: j1, position: 1.0}",
                "{joint_name: j1, position: 3.2}",
            ),
            "goal_constraints[0].joint_constraints[0].position: 3.2 rad is outside the limits of 'j1', [-3.14159265, 3.14159265]",
        ),
        (
            REQUEST.replace(
                "{joint_name: j1, position: 1.0}",
                "{joint_name: jx, position: 1.0}",
            ),
            "goal_constraints[0].joint_constraints[0].joint_name: unknown joint 'jx'",
        ),
        (
            REQUEST.replace(
                "{joint_name: j1, position: 1.0}",
                "{joint_name: finger, position: 0.4}",
            ),
            "goal_constraints[0].joint_constraints[0]: asks 0.4 for 'finger', which the robot model fixes at 0",
        ),
        (
            REQUEST.replace("      - {joint_name: j1, position: 1.0}\n", ""),
            "goal_constraints[0]: no constraint on joint 'j1' (a joint goal must give every planned joint)",
        ),
        (
            REQUEST.replace("group_name: manipulator", "group_name: gripper"),
            "group_name: 'gripper', but the robot model plans the group 'manipulator'",
        ),
    ];
    for (text, want) in resolve_cases {
        let r = MotionPlanRequest::parse(text).unwrap();
        let e = r
            .resolve(&rb)
            .map(|_| panic!("{want}: resolved"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(want), "{e:?} does not start with {want:?}");
    }
    // A fixed joint constrained within its tolerance of its value is fine.
    let ok = REQUEST.replace(
        "{joint_name: j1, position: 1.0}",
        "{joint_name: j1, position: 1.0}\n      - {joint_name: finger, position: 0.01, tolerance_below: 0.02}",
    );
    assert!(MotionPlanRequest::parse(&ok).unwrap().resolve(&rb).is_ok());
}

const POSE_GOAL: &str = r#"
group_name: manipulator
start_state:
  joint_state: {name: [j1, j2], position: [0, 0]}
goal_constraints:
  - position_constraints:
      - header: {frame_id: world}
        link_name: ee_link
        target_point_offset: [0, 0, 0.1]
        constraint_region:
          primitives: [{type: sphere, dimensions: [0.001]}]
          primitive_poses: [{position: [0.5, 0.2, 1.0], orientation: [0, 0, 0, 1]}]
        weight: 1
    orientation_constraints:
      - header: {frame_id: world}
        link_name: ee_link
        orientation: [0.7071067811865476, 0, 0, 0.7071067811865476]
        absolute_x_axis_tolerance: 0.01
        absolute_y_axis_tolerance: 0.01
        absolute_z_axis_tolerance: 0.01
        weight: 1
"#;

#[test]
fn position_and_orientation_constraints_are_a_pose_goal() {
    let r = MotionPlanRequest::parse(POSE_GOAL).unwrap();
    let GoalSpec::Pose(p) = &r.goals[0] else {
        panic!("not a pose goal")
    };
    assert_eq!((p.link.as_str(), p.frame.as_str()), ("ee_link", "world"));
    // 90° about x turns the link's z offset (0, 0, 0.1) onto (0, −0.1, 0):
    // the link's origin is the region's centre less that.
    assert!(close(p.pose.position, [0.5, 0.3, 1.0]));
    assert_eq!(p.region, Shape::Sphere { radius: 0.001 });
    assert_eq!(p.orientation_tolerance, [0.01; 3]);
    let arm = joints();
    let res = r.resolve(&robot(&arm, &[])).unwrap();
    assert!(matches!(&res.goals[0], Goal::Pose(q) if q == p));
    let cases: &[(String, &str)] = &[
        (
            POSE_GOAL.replace("    orientation_constraints:", "    x_constraints:"),
            "YAML: goal_constraints[0]: unknown field `x_constraints`",
        ),
        (
            POSE_GOAL.replace("        link_name: ee_link\n        orientation:", "        link_name: tool0\n        orientation:"),
            "goal_constraints[0].orientation_constraints[0].link_name: 'tool0', but the position constraint is on 'ee_link'",
        ),
        (
            POSE_GOAL.replace("orientation: [0.7071067811865476, 0, 0, 0.7071067811865476]", "orientation: [0.5, 0, 0, 0.5]"),
            "goal_constraints[0].orientation_constraints[0].orientation: norm 0.7071067811865476 is not 1 within 0.001: not a rotation (link 'ee_link')",
        ),
        (
            POSE_GOAL.replace("[{type: sphere, dimensions: [0.001]}]", "[{type: sphere, dimensions: [0.001]}, {type: box, dimensions: [1, 1, 1]}]"),
            "goal_constraints[0].position_constraints[0].constraint_region.primitives: 2 primitives with 1 poses",
        ),
        (
            POSE_GOAL.replace("          primitives: [{type: sphere, dimensions: [0.001]}]", "          meshes: [{vertices: [[0, 0, 0]]}]\n          primitives: [{type: sphere, dimensions: [0.001]}]"),
            "goal_constraints[0].position_constraints[0].constraint_region.meshes: mesh regions are not supported (link 'ee_link')",
        ),
        (
            POSE_GOAL.replace("header: {frame_id: world}\n        link_name: ee_link\n        orientation", "header: {frame_id: table}\n        link_name: ee_link\n        orientation"),
            "goal_constraints[0].orientation_constraints[0].header.frame_id: 'table', but the position constraint is in 'world'",
        ),
    ];
    for (text, want) in cases {
        let e = MotionPlanRequest::parse(text)
            .map(|_| panic!("{want}: parsed"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(want), "{e:?} does not start with {want:?}");
    }
    // Only a position: not a pose goal.
    let start = POSE_GOAL.find("    orientation_constraints:").unwrap();
    let only_position = &POSE_GOAL[..start];
    assert_eq!(
        MotionPlanRequest::parse(only_position)
            .unwrap_err()
            .to_string(),
        "goal_constraints[0]: a position constraint without an orientation constraint is not supported (a pose goal needs both)"
    );
}
