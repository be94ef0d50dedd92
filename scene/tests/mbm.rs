//! Real MotionBenchMaker problems (`tests/data/mbm/`, problem 1 of each of
//! the seven UR5 families; see `tests/data/SOURCE.md`) read by
//! `urplan_scene::moveit`, checked against the YAML read independently: the
//! file as a plain YAML tree, poses composed by quaternion products
//! (`q v q*`, not the reader's rotation matrices), box corners and cylinder
//! axis ends computed from those.

#![cfg(feature = "moveit")]

use std::path::{Path, PathBuf};

use serde_yaml_ng::Value;
use urplan_scene::moveit::{
    Goal, JointLimit, MotionPlanRequest, PlanningScene, Pose, RobotJoints, Shape,
};

const FAMILIES: [&str; 7] = [
    "bookshelf_small_ur5",
    "bookshelf_tall_ur5",
    "bookshelf_thin_ur5",
    "box_ur5",
    "cage_ur5",
    "table_pick_ur5",
    "table_under_pick_ur5",
];

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mbm")
}

type Quat = [f64; 4];

/// Hamilton product, `[x, y, z, w]`.
fn qmul(a: Quat, b: Quat) -> Quat {
    let (av, aw) = ([a[0], a[1], a[2]], a[3]);
    let (bv, bw) = ([b[0], b[1], b[2]], b[3]);
    let cross = [
        av[1] * bv[2] - av[2] * bv[1],
        av[2] * bv[0] - av[0] * bv[2],
        av[0] * bv[1] - av[1] * bv[0],
    ];
    let dot = av[0] * bv[0] + av[1] * bv[1] + av[2] * bv[2];
    [
        aw * bv[0] + bw * av[0] + cross[0],
        aw * bv[1] + bw * av[1] + cross[1],
        aw * bv[2] + bw * av[2] + cross[2],
        aw * bw - dot,
    ]
}

/// `v` turned by the unit quaternion `q`: the vector part of `q (v, 0) q*`.
fn rotate(q: Quat, v: [f64; 3]) -> [f64; 3] {
    let conj = [-q[0], -q[1], -q[2], q[3]];
    let r = qmul(qmul(q, [v[0], v[1], v[2], 0.0]), conj);
    [r[0], r[1], r[2]]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn nums<const N: usize>(v: &Value) -> [f64; N] {
    let s = v.as_sequence().expect("a list");
    assert_eq!(s.len(), N);
    std::array::from_fn(|i| s[i].as_f64().expect("a number"))
}

fn normalise(q: Quat) -> Quat {
    let n = (q.iter().map(|c| c * c).sum::<f64>()).sqrt();
    q.map(|c| c / n)
}

/// A pose from the plain tree: position, normalised quaternion.
fn pose(v: &Value) -> ([f64; 3], Quat) {
    (nums(&v["position"]), normalise(nums(&v["orientation"])))
}

/// The reader's pose applied to a local point, through its rotation matrix.
fn apply(p: &Pose, local: [f64; 3]) -> [f64; 3] {
    let r = p.rotation();
    let mut out = p.position;
    for (i, o) in out.iter_mut().enumerate() {
        *o += (0..3).map(|k| r[i][k] * local[k]).sum::<f64>();
    }
    out
}

fn near(a: [f64; 3], b: [f64; 3], what: &str) {
    for k in 0..3 {
        assert!((a[k] - b[k]).abs() < 1e-9, "{what}: {a:?} vs {b:?}");
    }
}

#[test]
fn obstacles_match_the_yaml() {
    let mut counts = [0usize; 3];
    for fam in FAMILIES {
        let path = data().join(fam).join("scene0001.yaml");
        let text = std::fs::read_to_string(&path).unwrap();
        let scene = PlanningScene::read(&path).unwrap_or_else(|e| panic!("{fam}: {e}"));
        let tree: Value = serde_yaml_ng::from_str(&text).unwrap();
        assert_eq!(scene.robot_model_name, "ur5_robotiq85");
        let objects = tree["world"]["collision_objects"].as_sequence().unwrap();
        let mut solids = scene.solids.iter();
        for o in objects {
            let id = o["id"].as_str().unwrap();
            let (op, oq) = match o.get("pose") {
                Some(p) => pose(p),
                None => ([0.0; 3], [0.0, 0.0, 0.0, 1.0]),
            };
            let prims = o["primitives"].as_sequence().unwrap();
            let poses = o["primitive_poses"].as_sequence().unwrap();
            assert_eq!(prims.len(), poses.len());
            for (p, pp) in prims.iter().zip(poses) {
                let s = solids
                    .next()
                    .unwrap_or_else(|| panic!("{fam}: {id} missing"));
                assert_eq!(s.object, id, "{fam}");
                let (lp, lq) = pose(pp);
                // World pose: object pose, then the primitive's in it.
                let c = add(op, rotate(oq, lp));
                let q = qmul(oq, lq);
                near(s.pose.position, c, &format!("{fam} {id} centre"));
                let dims: Vec<f64> = p["dimensions"]
                    .as_sequence()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                match (p["type"].as_str().unwrap(), s.shape) {
                    ("box", Shape::Box { size }) => {
                        counts[0] += 1;
                        assert_eq!(size.to_vec(), dims, "{fam} {id}");
                        for corner in 0..8 {
                            let h = [0, 1, 2].map(|k| {
                                let sign = if corner & (1 << k) != 0 { 0.5 } else { -0.5 };
                                sign * dims[k]
                            });
                            near(
                                apply(&s.pose, h),
                                add(c, rotate(q, h)),
                                &format!("{fam} {id} corner {corner}"),
                            );
                        }
                    }
                    ("cylinder", Shape::Cylinder { height, radius }) => {
                        counts[1] += 1;
                        assert_eq!([height, radius].to_vec(), dims, "{fam} {id}");
                        // The axis ends (MoveIt's axis is local z) and a rim point.
                        for local in [
                            [0.0, 0.0, 0.5 * height],
                            [0.0, 0.0, -0.5 * height],
                            [radius, 0.0, 0.5 * height],
                        ] {
                            near(
                                apply(&s.pose, local),
                                add(c, rotate(q, local)),
                                &format!("{fam} {id} cylinder point"),
                            );
                        }
                    }
                    ("sphere", Shape::Sphere { radius }) => {
                        counts[2] += 1;
                        assert_eq!(vec![radius], dims, "{fam} {id}");
                    }
                    (t, shape) => panic!("{fam} {id}: YAML type {t}, read as {shape:?}"),
                }
            }
        }
        assert!(solids.next().is_none(), "{fam}: solids left over");
    }
    // Problem 1 of the seven families: 7 + 15 + 21 + 7 + 8 + 12 + 12 objects
    // of one primitive each (counted with PyYAML apart).
    assert_eq!(counts, [55, 27, 0], "boxes, cylinders, spheres");
}

/// MotionBenchMaker's allowed collision matrices name robot links only
/// (and `box_link`, which the robot's URDF does not have): no world object,
/// so nothing is exempt and every pair is checked.
#[test]
fn the_acms_name_no_world_object() {
    let links = [
        "base_link",
        "shoulder_link",
        "upper_arm_link",
        "forearm_link",
        "wrist_1_link",
        "wrist_2_link",
        "wrist_3_link",
        "ee_link",
        "robotiq_85_base_link",
    ];
    for fam in FAMILIES {
        let scene = PlanningScene::read(&data().join(fam).join("scene0001.yaml")).unwrap();
        assert_eq!(scene.acm.names().len(), 20, "{fam}");
        assert!(scene.allowed_touches().is_empty(), "{fam}");
        assert!(
            scene.exempt_capsules(&links).iter().all(Vec::is_empty),
            "{fam}"
        );
        // The robot–robot entries are there (read, not applied).
        assert!(
            scene
                .allowed_robot_pairs()
                .contains(&("forearm_link", "upper_arm_link"))
        );
        assert!(!scene.acm.allowed("base_link", "wrist_3_link"));
    }
}

/// The URDF's joint limit as it writes it (not π: 3.6·10⁻⁹ below it).
#[allow(clippy::approx_constant)]
const PI: f64 = 3.14159265;

/// The `mbm-ur5` robot's joints (its URDF: ±3.14159265 on all six) and the
/// six gripper joints its model fixes at 0.
fn robot<'a>(arm: &'a [JointLimit<'a>], fixed: &'a [(&'a str, f64)]) -> RobotJoints<'a> {
    RobotJoints {
        group: "manipulator",
        arm,
        fixed,
    }
}

const ARM: [&str; 6] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
];

const GRIPPER: [&str; 6] = [
    "robotiq_85_left_inner_knuckle_joint",
    "robotiq_85_left_finger_tip_joint",
    "robotiq_85_left_knuckle_joint",
    "robotiq_85_right_inner_knuckle_joint",
    "robotiq_85_right_finger_tip_joint",
    "robotiq_85_right_knuckle_joint",
];

#[test]
fn requests_match_the_yaml() {
    let arm = ARM.map(|name| JointLimit {
        name,
        lower: -PI,
        upper: PI,
    });
    let fixed = GRIPPER.map(|n| (n, 0.0));
    for fam in FAMILIES {
        let path = data().join(fam).join("request0001.yaml");
        let req = MotionPlanRequest::read(&path).unwrap_or_else(|e| panic!("{fam}: {e}"));
        let tree: Value =
            serde_yaml_ng::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let res = req
            .resolve(&robot(&arm, &fixed))
            .unwrap_or_else(|e| panic!("{fam}: {e}"));
        let js = &tree["start_state"]["joint_state"];
        let names = js["name"].as_sequence().unwrap();
        let pos = js["position"].as_sequence().unwrap();
        for (k, want) in ARM.iter().enumerate() {
            let i = names.iter().position(|n| n.as_str() == Some(want)).unwrap();
            assert_eq!(res.start[k], pos[i].as_f64().unwrap(), "{fam} start {want}");
        }
        let goal = tree["goal_constraints"][0]["joint_constraints"]
            .as_sequence()
            .unwrap();
        let Goal::Joints(q) = &res.goals[0] else {
            panic!("{fam}: not a joint goal")
        };
        assert_eq!(res.goals.len(), 1);
        for (k, want) in ARM.iter().enumerate() {
            let c = goal
                .iter()
                .find(|c| c["joint_name"].as_str() == Some(want))
                .unwrap();
            assert_eq!(q[k], c["position"].as_f64().unwrap(), "{fam} goal {want}");
        }
        assert_eq!(req.group_name, "manipulator");
    }
}

/// Every problem of the shared set (`shared/benchmarks/mbm-ur5`, problems
/// 1–30 of each family, beside the repository on this machine and in CI)
/// reads: scenes and requests alike. Where the set is not beside the
/// repository, the fixtures above are the test, and this says so.
#[test]
fn the_shared_set_reads() {
    let Some(dir) = Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .map(|a| a.join("shared/benchmarks/mbm-ur5"))
        .find(|d| d.is_dir())
    else {
        eprintln!(
            "shared/benchmarks/mbm-ur5 not found beside the repository: only the fixtures were read"
        );
        return;
    };
    let arm = ARM.map(|name| JointLimit {
        name,
        lower: -PI,
        upper: PI,
    });
    let fixed = GRIPPER.map(|n| (n, 0.0));
    let (mut scenes, mut solids, mut cylinders) = (0, 0, 0);
    for fam in FAMILIES {
        for n in 1..=30 {
            let s = dir.join(fam).join(format!("scene{n:04}.yaml"));
            let r = dir.join(fam).join(format!("request{n:04}.yaml"));
            let scene = PlanningScene::read(&s).unwrap_or_else(|e| panic!("{}: {e}", s.display()));
            let req =
                MotionPlanRequest::read(&r).unwrap_or_else(|e| panic!("{}: {e}", r.display()));
            req.resolve(&robot(&arm, &fixed))
                .unwrap_or_else(|e| panic!("{}: {e}", r.display()));
            assert!(scene.allowed_touches().is_empty(), "{}", s.display());
            scenes += 1;
            solids += scene.solids.len();
            cylinders += scene
                .solids
                .iter()
                .filter(|s| matches!(s.shape, Shape::Cylinder { .. }))
                .count();
        }
    }
    assert_eq!((scenes, solids, cylinders), (210, 2460, 810));
}
