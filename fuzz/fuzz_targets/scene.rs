//! The scene readers must never panic, whatever bytes they get, and what
//! they accept must keep their promises: the JSON scene and robot files,
//! MoveIt's PlanningScene and MotionPlanRequest (every position finite as
//! `f32`, every quaternion unit, every dimension `>= 0`), and the questions
//! a read scene or request is asked next (exemptions, the robot's joints).
#![no_main]

use libfuzzer_sys::fuzz_target;
use urplan_scene::moveit::{
    Goal, JointLimit, MotionPlanRequest, PlanningScene, Pose, RobotJoints, Shape,
};
use urplan_scene::{RobotFile, SceneFile};

fn unit(p: &Pose) {
    let q = p.orientation;
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    assert!((n - 1.0).abs() < 1e-9, "quaternion {q:?}");
    assert!(p.position_f32().iter().all(|x| x.is_finite()), "position {:?}", p.position);
    assert!(p.rotation_f32().iter().flatten().all(|x| x.is_finite()));
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = SceneFile::parse(text);
    let _ = RobotFile::parse(text);
    if let Ok(s) = PlanningScene::parse_in(text, Some("base_link")) {
        let links = ["base_link", "wrist_3_link", "ee_link", ""];
        let exempt = s.exempt_capsules(&links);
        assert_eq!(exempt.len(), s.solids.len());
        assert!(exempt.iter().flatten().all(|&c| c < links.len()));
        let _ = (s.allowed_touches(), s.allowed_robot_pairs(), s.check_robot("ur5"));
        for solid in &s.solids {
            unit(&solid.pose);
            let ok = |x: f64| x.is_finite() && x >= 0.0 && (x as f32).is_finite();
            match solid.shape {
                Shape::Box { size } => assert!(size.iter().all(|&x| ok(x))),
                Shape::Cylinder { height, radius } => assert!(ok(height) && ok(radius)),
                Shape::Sphere { radius } => assert!(ok(radius)),
            }
        }
        for (_, f) in &s.frames {
            unit(f);
        }
    }
    if let Ok(r) = MotionPlanRequest::parse(text) {
        let arm = ["j1", "j2", "shoulder_pan_joint"].map(|name| JointLimit {
            name,
            lower: -3.2,
            upper: 3.2,
        });
        let robot = RobotJoints {
            group: "manipulator",
            arm: &arm,
            fixed: &[("finger", 0.0)],
        };
        if let Ok(res) = r.resolve(&robot) {
            assert_eq!(res.start.len(), arm.len());
            assert_eq!(res.goals.len(), r.goals.len());
            for g in &res.goals {
                match g {
                    Goal::Joints(q) => {
                        assert_eq!(q.len(), arm.len());
                        assert!(q.iter().all(|x| (-3.2..=3.2).contains(x)));
                    }
                    Goal::Pose(p) => unit(&p.pose),
                }
            }
        }
    }
});
