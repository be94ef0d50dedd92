//! Workcells: the thesis scenes moved rigidly (the whole world rotated about
//! z, and hung upside down from a ceiling) give the same clearances and
//! still plan; every plan is re-checked densely with the scene's clearance
//! at 2 mrad steps (not the planner's certifier).

use serde_json::{Value, json};
use urplan_core::kinematics::Joints;
use urplan_host_sim::problem::{Goal, PlanSettings, Planners, Problem, SceneGoal};
use urplan_host_sim::scene_file::{self, LoadedScene};

type M3 = [[f64; 3]; 3];

fn mul(r: &M3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|k| r[i][k] * v[k]).sum())
}

fn matmul(a: &M3, b: &M3) -> M3 {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

fn arr3(v: &Value) -> [f64; 3] {
    [0, 1, 2].map(|i| v[i].as_f64().unwrap())
}

/// The thesis scene `name` with every world quantity moved by `x ↦ R x + t`:
/// the base (position and `robot_base_rotation`), every box (as an oriented
/// box), the goal pose. Joint values are unchanged.
fn moved(name: &str, r: &M3, t: [f64; 3]) -> LoadedScene {
    let path = format!(
        "{}/../core/data/scenes/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let place = |p: [f64; 3]| {
        let q = mul(r, p);
        json!([q[0] + t[0], q[1] + t[1], q[2] + t[2]])
    };
    let flat: Vec<f64> = r.iter().flatten().copied().collect();
    v["robot_base"] = place(arr3(&v["robot_base"]));
    v["robot_base_rotation"] = json!(flat);
    let boxes: Vec<Value> = v["boxes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            let (lo, hi) = (arr3(&b["min"]), arr3(&b["max"]));
            let c = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
            json!({"name": b["name"], "center": place(c),
                   "size": [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]], "rotation": flat})
        })
        .collect();
    v["boxes"] = json!(boxes);
    v["goal_position"] = place(arr3(&v["goal_position"]));
    let g: M3 = [0, 1, 2].map(|i| arr3(&v["goal_rotation"][i]));
    v["goal_rotation"] = json!(matmul(r, &g));
    v.as_object_mut().unwrap().remove("notes");
    scene_file::parse(&v.to_string(), name).unwrap()
}

/// Plans `loaded` and checks the path densely: every 2 mrad (largest joint
/// step) along every segment, the scene's clearance is >= 0.
fn plans_densely(loaded: LoadedScene) {
    let name = loaded.name.clone();
    let problem = Problem::of_scene(loaded, SceneGoal::Default, PlanSettings::default()).unwrap();
    let r = problem.plan(1, &mut Planners::new());
    assert_eq!(r.outcome.status.name(), "Solved", "{name}: {:?}", r.error);
    let scene = &problem.loaded.scene;
    let path = r.joint_path().unwrap();
    assert!(path.len() >= 2);
    for w in path.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let len = (0..6).map(|i| (b[i] - a[i]).abs()).fold(0.0f32, f32::max);
        let n = (len / 0.002).ceil().max(1.0) as usize;
        for k in 0..=n {
            let s = k as f32 / n as f32;
            let q: Joints = [0, 1, 2, 3, 4, 5].map(|i| a[i] + (b[i] - a[i]) * s);
            let c = scene.clearance(&q);
            assert!(
                c.distance >= 0.0,
                "{name}: {q:?} has clearance {}",
                c.distance
            );
        }
    }
}

fn samples(n: usize) -> Vec<Joints> {
    // A fixed LCG: the same configurations every run.
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n)
        .map(|_| {
            let mut q = [0.0; 6];
            for (i, v) in q.iter_mut().enumerate() {
                let span = if i == 2 { 3.1 } else { 6.2 };
                *v = (next() * 2.0 - 1.0) * span;
            }
            q
        })
        .collect()
}

#[test]
fn rotating_the_world_about_z_changes_no_clearance_and_still_plans() {
    for (name, angle) in [("exp1", 0.7f64), ("exp2", -2.1), ("exp3", 2.9)] {
        let (c, s) = (angle.cos(), angle.sin());
        let rz = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let orig = scene_file::load(name).unwrap();
        let rot = moved(name, &rz, [0.0; 3]);
        let mut qs = samples(300);
        qs.push(orig.start_q);
        qs.extend(orig.goal_q_candidates.iter().copied());
        let mut worst = 0.0f32;
        for q in &qs {
            let (a, b) = (orig.scene.clearance(q), rot.scene.clearance(q));
            worst = worst.max((a.distance - b.distance).abs());
            assert!(
                (a.distance - b.distance).abs() <= 1e-5,
                "{name} {q:?}: {} vs rotated {}",
                a.distance,
                b.distance
            );
        }
        eprintln!(
            "{name}: largest clearance change {worst:e} m over {} configurations",
            qs.len()
        );
        plans_densely(rot);
    }
}

#[test]
fn a_robot_hung_upside_down_plans_the_thesis_problem() {
    // Rotation π about x, about the line z = 0.9 m: z ↦ 1.8 − z, y ↦ −y. The
    // base hangs at z = 1.4 m; the floor z = 0 stays where it is (far below).
    let rx = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]];
    for name in ["exp1", "exp2"] {
        let orig = scene_file::load(name).unwrap();
        let up = moved(name, &rx, [0.0, 0.0, 1.8]);
        assert!(
            (up.scene.base().z.z + 1.0).abs() < 1e-6,
            "the base's z axis points down"
        );
        for q in samples(300) {
            let (a, b) = (orig.scene.clearance(&q), up.scene.clearance(&q));
            // Without the original floor (now an absent ceiling) the clearance
            // can only grow; where the floor was not the minimum it is the same.
            assert!(b.distance >= a.distance - 1e-5, "{name} {q:?}");
            if a.obstacle != urplan_core::collision::Obstacle::Floor && a.distance.is_finite() {
                assert!((a.distance - b.distance).abs() <= 1e-5, "{name} {q:?}");
            }
        }
        plans_densely(up);
    }
}

#[test]
fn goal_q_and_capsules_from_a_file() {
    let text = r#"{"robot_base":[0,0,0.4],"margin":0.01,
        "robot_base_rotation":[0,-1,0, 1,0,0, 0,0,1],
        "boxes":[{"name":"b","center":[0.3,0,0.3],"size":[0.1,0.2,0.6],
                  "rotation":[[0.8,-0.6,0],[0.6,0.8,0],[0,0,1]]}],
        "capsules":[{"name":"post","p":[-0.3,0.2,0],"q":[-0.3,0.2,0.9],"radius":0.03}],
        "start_q":[0,-1.57,0,-1.57,0,0],"goal_q":[1.0,-1.2,0.5,-1.57,0,0]}"#;
    let s = scene_file::parse(text, "t").unwrap();
    assert_eq!(s.scene.box_count(), 2);
    assert_eq!(
        s.scene
            .obstacle_name(urplan_core::collision::Obstacle::Box(1)),
        "post"
    );
    assert_eq!(s.goal_q, Some([1.0, -1.2, 0.5, -1.57, 0.0, 0.0]));
    // The goal pose is FK of goal_q in the world (base rotated 90° about z).
    let f = urplan_core::collision::world_frames(
        &urplan_core::kinematics::UR3.dh,
        s.scene.base(),
        &s.goal_q.unwrap(),
    )[6];
    assert_eq!(s.goal_position, f.origin.to_array());
    let problem = Problem::of_scene(s, SceneGoal::Default, PlanSettings::default()).unwrap();
    assert_eq!(
        problem.goal,
        Goal::Joints([1.0, -1.2, 0.5, -1.57, 0.0, 0.0])
    );
    let bad = text.replace("[0.6,0.8,0]", "[0.6,0.9,0]");
    let e = scene_file::parse(&bad, "t").unwrap_err().to_string();
    assert!(e.starts_with("boxes[0].rotation: not a rotation"), "{e}");
    let bad = text.replace("0,0,1],\n        \"boxes", "0,0,2],\n        \"boxes");
    let e = scene_file::parse(&bad, "t").unwrap_err().to_string();
    assert!(e.starts_with("robot_base_rotation: not a rotation"), "{e}");
    let bad = text.replace("\"goal_q\":[1.0,", "\"goal_q\":[9.0,");
    let e = scene_file::parse(&bad, "t").unwrap_err().to_string();
    assert!(e.starts_with("goal_q: joint 1"), "{e}");
}
