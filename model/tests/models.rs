//! The built-in models and the fit, end to end, on real files.
//!
//! The UR meshes and URDFs live in `../shared/robots` (found by
//! `builtin::shared_robots`); without them these tests fail, naming where
//! they looked. Regenerating every model takes minutes, so two are
//! regenerated here byte for byte (ur3 and ur5e) and the rest by
//! `cargo run --release -p urplan-model --bin urplan-model-fit -- builtin --check`.

use std::path::{Path, PathBuf};

use urplan_model::builtin::{BUILTINS, generate, model_path, shared_robots};
use urplan_model::{FitOptions, fit};
use urplan_scene::RobotFile;

fn robots() -> PathBuf {
    shared_robots().unwrap_or_else(|e| panic!("{e}"))
}

fn committed(id: &str) -> String {
    std::fs::read_to_string(model_path(id))
        .unwrap_or_else(|e| panic!("{}: {e}", model_path(id).display()))
}

#[test]
fn ur3_is_todays_model_with_the_new_fields() {
    let (text, report) = generate("ur3", &robots()).unwrap();
    assert_eq!(
        text,
        committed("ur3"),
        "core/data/models/ur3.json is not what the generator writes"
    );
    let file = RobotFile::parse(&text).unwrap();
    let core = &urplan_core::collision::UR3_CAPSULES;
    assert_eq!(file.capsules.len(), core.len());
    for (f, c) in file.capsules.iter().zip(core) {
        assert_eq!(
            (f.name.as_str(), f.frame, f.p, f.q),
            (c.name, c.frame, c.p, c.q)
        );
        assert_eq!(f.radius.to_bits(), c.radius.to_bits(), "{}", c.name);
    }
    let ignored: Vec<(u8, u8)> = file
        .ignore_pairs
        .iter()
        .map(|&(i, j)| (i as u8, j as u8))
        .collect();
    assert_eq!(ignored, urplan_core::collision::UR3_IGNORED_PAIRS);
    let ur3 = urplan_core::kinematics::UR3;
    let dh = urplan_core::kinematics::DhParams::new(file.dh.d, file.dh.a, file.dh.alpha).unwrap();
    assert_eq!(dh, ur3.dh);
    let limits = file.limits.unwrap();
    for j in 0..6 {
        assert_eq!(
            limits.position[j].map(f32::to_bits),
            ur3.limits.position[j].map(f32::to_bits),
            "position {j}"
        );
        assert_eq!(
            limits.velocity[j].to_bits(),
            ur3.limits.velocity[j].to_bits(),
            "velocity {j}"
        );
        assert_eq!(
            limits.acceleration[j].to_bits(),
            ur3.limits.acceleration[j].to_bits(),
            "acceleration {j}"
        );
    }
    assert_eq!(file.joints.unwrap()[5], "wrist_3_joint");
    let r = report.unwrap();
    assert!(r.fk.max_position_m < 1e-6 && r.fk.max_rotation_rad < 1e-6);
}

#[test]
fn ur5e_regenerates_byte_for_byte() {
    let (text, report) = generate("ur5e", &robots()).unwrap();
    assert_eq!(
        text,
        committed("ur5e"),
        "core/data/models/ur5e.json is not what the generator writes"
    );
    let r = report.unwrap();
    assert!(r.max_outside_m <= 0.0, "{}", r.max_outside_m);
    assert!(r.fk.max_position_m < 1e-6 && r.fk.max_rotation_rad < 1e-6);
    assert!(r.fk.core_f32_position_m < 1e-5);
    // The sweep radii are core's, from these capsules.
    let file = RobotFile::parse(&text).unwrap();
    let dh = urplan_core::kinematics::DhParams::new(file.dh.d, file.dh.a, file.dh.alpha).unwrap();
    let specs: Vec<urplan_core::collision::CapsuleSpec> = file
        .capsules
        .iter()
        .map(|c| urplan_core::collision::CapsuleSpec {
            name: "",
            frame: c.frame,
            p: c.p,
            q: c.q,
            radius: c.radius,
        })
        .collect();
    assert_eq!(
        r.sweep_radii,
        urplan_core::collision::sweep_radii(&dh, &specs, None)
    );
}

#[test]
fn every_builtin_parses_and_matches_core() {
    for b in BUILTINS {
        let text = committed(b.id);
        let f = RobotFile::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", b.id));
        assert_eq!(f.model.as_deref(), Some(b.id));
        let n = f.capsules.len() + f.tool.as_ref().map_or(0, |t| t.capsules.len());
        assert!(n <= 24, "{}: {n} capsules", b.id);
        let dh = urplan_core::kinematics::DhParams::new(f.dh.d, f.dh.a, f.dh.alpha).unwrap();
        // Core's constants, where it has the model, are the URDF's DH.
        for m in urplan_core::kinematics::ALL_MODELS {
            if m.name.to_lowercase() == b.id {
                assert_eq!(dh, m.dh, "{}", b.id);
            }
        }
        let l = f.limits.unwrap();
        assert!(
            l.velocity.iter().all(|&v| v > 0.5),
            "{}: {:?}",
            b.id,
            l.velocity
        );
        assert_eq!(l.acceleration, [5.0; 6]);
        assert!(f.mount.is_some() && f.joints.is_some());
    }
    // MotionBenchMaker's robot: its offset, its gripper, the real UR5 speeds.
    let f = RobotFile::parse(&committed("mbm-ur5")).unwrap();
    let m = f.mount.unwrap();
    assert!((m.position[2] - 0.9144).abs() < 1e-6, "{:?}", m.position);
    // offset_link turns the old UR5 base_link by 1.57 rad; the DH base is
    // that base_link turned pi more (the old URDF's base_link faces +x).
    let a = 1.57f32 + std::f32::consts::PI;
    assert!(
        (m.rotation[0][0] - a.cos()).abs() < 1e-6 && (m.rotation[1][0] - a.sin()).abs() < 1e-6,
        "{:?}",
        m.rotation
    );
    // MotionBenchMaker's URDF writes the limits as 3.14159265, not pi.
    let urdf_pi = "3.14159265".parse::<f64>().unwrap() as f32;
    assert_eq!(f.limits.unwrap().position[0], [-urdf_pi, urdf_pi]);
    let tool = f.tool.unwrap();
    assert_eq!(tool.name, "robotiq_2f85");
    assert!(tool.capsules.iter().all(|c| c.frame == 6));
}

/// A small UR5e-shaped URDF with box, cylinder and sphere geometry and a
/// tool, to run the whole fit in a second.
fn small_urdf(dir: &Path, patch: &dyn Fn(String) -> String) -> PathBuf {
    let text = r#"<robot name="small">
  <link name="world"/><link name="base_link_inertia"><collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.07" length="0.1"/></geometry></collision></link>
  <link name="shoulder_link"><collision><geometry><sphere radius="0.06"/></geometry></collision></link>
  <link name="upper_arm_link"><collision><origin xyz="-0.21 0 0.13"/><geometry><box size="0.5 0.08 0.08"/></geometry></collision></link>
  <link name="forearm_link"><collision><geometry><mesh filename="meshes/rod.stl"/></geometry></collision></link>
  <link name="wrist_1_link"/><link name="wrist_2_link"/><link name="wrist_3_link"/><link name="tool0"/>
  <link name="finger"><collision><origin xyz="0.02 0 0.06"/><geometry><box size="0.01 0.02 0.05"/></geometry></collision></link>
  <joint name="base" type="fixed"><parent link="world"/><child link="base_link_inertia"/><origin rpy="0 0 3.141592653589793"/></joint>
  <joint name="shoulder_pan_joint" type="revolute"><parent link="base_link_inertia"/><child link="shoulder_link"/><origin xyz="0 0 0.1625"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" velocity="3.14"/></joint>
  <joint name="shoulder_lift_joint" type="revolute"><parent link="shoulder_link"/><child link="upper_arm_link"/><origin rpy="1.570796327 0 0"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" velocity="3.14"/></joint>
  <joint name="elbow_joint" type="revolute"><parent link="upper_arm_link"/><child link="forearm_link"/><origin xyz="-0.425 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" velocity="3.14"/></joint>
  <joint name="wrist_1_joint" type="revolute"><parent link="forearm_link"/><child link="wrist_1_link"/><origin xyz="-0.3922 0 0.1333"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" velocity="3.14"/></joint>
  <joint name="wrist_2_joint" type="revolute"><parent link="wrist_1_link"/><child link="wrist_2_link"/><origin rpy="1.570796327 0 0" xyz="0 -0.0997 0"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" velocity="3.14"/></joint>
  <joint name="wrist_3_joint" type="revolute"><parent link="wrist_2_link"/><child link="wrist_3_link"/><origin rpy="1.570796326589793 3.141592653589793 3.141592653589793" xyz="0 0.0996 0"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" velocity="3.14"/></joint>
  <joint name="tool0_joint" type="fixed"><parent link="wrist_3_link"/><child link="tool0"/><origin rpy="0 0 0"/></joint>
  <joint name="finger_joint" type="fixed"><parent link="tool0"/><child link="finger"/></joint>
</robot>"#
    .to_string();
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    // A binary STL: a 0.3 m triangular rod along x.
    let mut stl = vec![0u8; 80];
    let tris: [[[f32; 3]; 3]; 2] = [
        [[-0.35, 0.0, 0.0], [0.0, 0.03, 0.0], [0.0, 0.0, 0.03]],
        [[-0.35, 0.0, 0.0], [-0.05, 0.03, 0.03], [0.0, -0.03, 0.0]],
    ];
    stl.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        stl.extend_from_slice(&[0u8; 12]);
        for v in t {
            for x in v {
                stl.extend_from_slice(&x.to_le_bytes());
            }
        }
        stl.extend_from_slice(&[0, 0]);
    }
    std::fs::write(dir.join("meshes/rod.stl"), &stl).unwrap();
    let path = dir.join("small.urdf");
    std::fs::write(&path, patch(text)).unwrap();
    path
}

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("urplan-model-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_small_urdf_fits_end_to_end() {
    let dir = tempdir("small");
    let urdf = small_urdf(&dir, &|t| t);
    let mut o = FitOptions::new(&urdf);
    o.tool_name = "gripper".into();
    o.pair_samples = 2000;
    let (model, report) = fit(&o).unwrap();
    let file = RobotFile::parse(&model.to_json()).unwrap();
    assert_eq!(file.model.as_deref(), Some("small"));
    assert_eq!(file.tool.as_ref().unwrap().name, "gripper");
    assert!(report.max_outside_m <= 0.0);
    assert_eq!(report.units.len(), 5);
    // Frame 0 first; each unit on its link's frame.
    assert_eq!(file.capsules[0].frame, 0);
    let frames: Vec<u8> = file.capsules.iter().map(|c| c.frame).collect();
    assert!(frames.windows(2).all(|w| w[0] <= w[1]), "{frames:?}");
    assert_eq!(
        report.pairs.kept
            + report.pairs.ignored_same_body
            + report.pairs.ignored_adjacent
            + report.pairs.ignored_always_in_contact,
        report.pairs.total
    );
    // The base (frame 0) and the forearm (frame 3) are neither one body nor adjacent: checked.
    let m = file.capsules.len() + file.tool.as_ref().unwrap().capsules.len();
    assert!(report.pairs.kept > 0 && report.pairs.total == m * (m - 1) / 2);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_is_one_line_naming_the_element() {
    let dir = tempdir("bad");
    type Patch = Box<dyn Fn(String) -> String>;
    let cases: Vec<(&str, Patch, &str)> = vec![
        (
            "missing mesh",
            Box::new(|t: String| t.replace("meshes/rod.stl", "meshes/none.stl")),
            "link 'forearm_link': 'meshes/none.stl': no file at",
        ),
        (
            "NaN origin",
            Box::new(|t: String| t.replace("xyz=\"-0.425 0 0\"", "xyz=\"-0.425 NaN 0\"")),
            "joint 'elbow_joint' <origin>: xyz: 'NaN' is not a finite number",
        ),
        (
            "infinite origin",
            Box::new(|t: String| t.replace("xyz=\"-0.425 0 0\"", "xyz=\"-0.425 0 inf\"")),
            "joint 'elbow_joint' <origin>: xyz: 'inf' is not a finite number",
        ),
        (
            "prismatic",
            Box::new(|t: String| {
                t.replace(
                    "name=\"elbow_joint\" type=\"revolute\"",
                    "name=\"elbow_joint\" type=\"prismatic\"",
                )
            }),
            "joint 'elbow_joint' is prismatic: the joints of a UR arm are revolute",
        ),
        (
            "continuous",
            Box::new(|t: String| {
                t.replace(
                    "name=\"elbow_joint\" type=\"revolute\"",
                    "name=\"elbow_joint\" type=\"continuous\"",
                )
            }),
            "joint 'elbow_joint' is continuous: an arm joint needs position limits",
        ),
        (
            "not UR-shaped",
            Box::new(|t: String| {
                t.replace("xyz=\"-0.3922 0 0.1333\"", "xyz=\"-0.3922 0.05 0.1333\"")
            }),
            "not a UR-shaped chain at joint 'wrist_1_joint'",
        ),
        (
            "moving tool",
            Box::new(|t: String| {
                t.replace(
                    "name=\"finger_joint\" type=\"fixed\"",
                    "name=\"finger_joint\" type=\"revolute\"",
                )
            }),
            "joint 'finger_joint' is revolute: it moves link 'finger' off the chain",
        ),
    ];
    for (what, patch, want) in &cases {
        let urdf = small_urdf(&dir, patch.as_ref());
        let e = fit(&FitOptions::new(&urdf))
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{what}: {e:?} does not contain {want:?}");
        assert!(!e.contains('\n'), "{what}: {e:?}");
    }
    // A truncated binary STL and an empty one: the file and the byte.
    let urdf = small_urdf(&dir, &|t| t);
    let stl = dir.join("meshes/rod.stl");
    let bytes = std::fs::read(&stl).unwrap();
    std::fs::write(&stl, &bytes[..bytes.len() - 7]).unwrap();
    let e = fit(&FitOptions::new(&urdf))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("rod.stl: truncated binary STL: the header says 2 triangles (184 bytes), the file has 177; triangle 1 at byte 134 is cut short"), "{e}");
    let mut empty = bytes[..84].to_vec();
    empty[80..84].copy_from_slice(&0u32.to_le_bytes());
    std::fs::write(&stl, &empty).unwrap();
    let e = fit(&FitOptions::new(&urdf))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("rod.stl: the mesh has no triangles") && e.contains("link 'forearm_link'"),
        "{e}"
    );
    // A URDF of many megabytes is refused before it is parsed.
    let big = dir.join("big.urdf");
    std::fs::write(&big, vec![b' '; 5 << 20]).unwrap();
    let e = fit(&FitOptions::new(&big))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.ends_with("larger than 4 MiB, the most read"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
