//! Scene files: the JSON format of `core/data/scenes/*.json`, parsed into a
//! core [`Scene`] plus the start and goal of the planning problem.
//!
//! ```json
//! { "name": "exp1",                       (optional; default: the file stem)
//!   "robot_base": [x, y, z],              robot base (DH frame 0) in the world, m
//!   "margin": m,                          safety margin, m (>= 0)
//!   "boxes": [{"name": "...", "min": [x, y, z], "max": [x, y, z]}, ...],
//!   "start_q": [q1, .., q6],              rad, within the UR3 limits
//!   "goal_position": [x, y, z],           flange, world frame, m
//!   "goal_rotation": [[r11, r12, r13], [..], [..]],   flange, world frame
//!   "goal_q_candidates": [[q1, .., q6], ...],          (optional)
//!   "notes": {...} }                      (optional, kept as is)
//! ```
//!
//! The built-in names `exp1`, `exp2`, `exp3` resolve to the scenes compiled
//! into `urplan_core::scenes` (the same files, without their `notes`).

use std::path::Path;

use serde_json::Value;
use urplan_core::collision::Scene;
use urplan_core::kinematics::{Joints, UR3};
use urplan_core::scenes::{self, SceneSpec};

use crate::output::{CliError, err};

/// Most boxes a scene file may hold.
pub const MAX_BOXES: usize = 16;

/// A scene loaded from a file or a built-in name.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    /// The scene's name (`"exp1"`, or the file's `name` or stem).
    pub name: String,
    /// Boxes, floor, robot base and margin, ready for clearance queries.
    pub scene: Scene<MAX_BOXES>,
    /// Start configuration, radians (within the UR3 limits).
    pub start_q: Joints,
    /// Goal flange position in the world frame, metres.
    pub goal_position: [f32; 3],
    /// Goal flange rotation in the world frame, row-major (orthonormal to 1e-3).
    pub goal_rotation: [[f32; 3]; 3],
    /// Goal configurations listed by the scene's author (may be empty).
    pub goal_q_candidates: Vec<Joints>,
    /// The file's `notes` object, if any (built-in scenes: `None`).
    pub notes: Option<Value>,
}

/// Loads a built-in scene (`exp1`, `exp2`, `exp3`) or a scene file.
pub fn load(name_or_path: &str) -> Result<LoadedScene, CliError> {
    if let Some(spec) = scenes::by_name(name_or_path) {
        return from_spec(spec);
    }
    let path = Path::new(name_or_path);
    if !path.exists() {
        let names: Vec<&str> = scenes::ALL.iter().map(|s| s.name).collect();
        return Err(err(format!(
            "unknown scene '{name_or_path}': not a built-in scene ({}) and no such file",
            names.join(", ")
        )));
    }
    let text = std::fs::read_to_string(path).map_err(|e| err(format!("{name_or_path}: {e}")))?;
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(name_or_path);
    parse(&text, stem).map_err(|e| err(format!("{name_or_path}: {e}")))
}

/// A built-in scene as a [`LoadedScene`].
pub fn from_spec(spec: &SceneSpec) -> Result<LoadedScene, CliError> {
    let scene = Scene::from_spec(spec).map_err(|e| err(format!("{}: {e}", spec.name)))?;
    Ok(LoadedScene {
        name: spec.name.to_string(),
        scene,
        start_q: spec.start_q,
        goal_position: spec.goal_position,
        goal_rotation: spec.goal_rotation,
        goal_q_candidates: spec.goal_q_candidates.to_vec(),
        notes: None,
    })
}

/// Parses the text of a scene file; `default_name` names it when it has no
/// `name`. Errors name the field (`boxes[2].min[1]: ...`), not the file.
pub fn parse(text: &str, default_name: &str) -> Result<LoadedScene, String> {
    let v: Value = serde_json::from_str(text).map_err(|e| format!("not valid JSON: {e}"))?;
    let obj = v
        .as_object()
        .ok_or("expected a JSON object at the top level")?;
    let field = |k: &str| obj.get(k).ok_or_else(|| format!("missing field '{k}'"));

    let name = match obj.get("name") {
        None => default_name.to_string(),
        Some(n) => n.as_str().ok_or("name: expected a string")?.to_string(),
    };
    let robot_base = vec_n::<3>(field("robot_base")?, "robot_base")?;
    let margin = number(field("margin")?, "margin")?;
    let mut scene: Scene<MAX_BOXES> = Scene::new(robot_base, margin).map_err(|e| e.to_string())?;

    let boxes = field("boxes")?
        .as_array()
        .ok_or("boxes: expected an array")?;
    for (i, b) in boxes.iter().enumerate() {
        let what = format!("boxes[{i}]");
        let bo = b
            .as_object()
            .ok_or_else(|| format!("{what}: expected an object"))?;
        let get = |k: &str| {
            bo.get(k)
                .ok_or_else(|| format!("{what}: missing field '{k}'"))
        };
        let bname = get("name")?
            .as_str()
            .ok_or_else(|| format!("{what}.name: expected a string"))?;
        let min = vec_n::<3>(get("min")?, &format!("{what}.min"))?;
        let max = vec_n::<3>(get("max")?, &format!("{what}.max"))?;
        scene
            .add_box(bname, min, max)
            .map_err(|e| format!("{e} ('{bname}')"))?;
    }

    let start_q = vec_n::<6>(field("start_q")?, "start_q")?;
    UR3.limits
        .check(&start_q)
        .map_err(|e| format!("start_q: {e}"))?;
    let goal_position = vec_n::<3>(field("goal_position")?, "goal_position")?;
    let goal_rotation = rotation(field("goal_rotation")?, "goal_rotation")?;

    let mut goal_q_candidates = Vec::new();
    if let Some(c) = obj.get("goal_q_candidates") {
        let list = c.as_array().ok_or("goal_q_candidates: expected an array")?;
        for (i, q) in list.iter().enumerate() {
            goal_q_candidates.push(vec_n::<6>(q, &format!("goal_q_candidates[{i}]"))?);
        }
    }
    Ok(LoadedScene {
        name,
        scene,
        start_q,
        goal_position,
        goal_rotation,
        goal_q_candidates,
        notes: obj.get("notes").cloned(),
    })
}

/// A finite `f32` from a JSON number.
fn number(v: &Value, what: &str) -> Result<f32, String> {
    let x = v
        .as_f64()
        .ok_or_else(|| format!("{what}: expected a number, got {v}"))?;
    let y = x as f32;
    if !y.is_finite() {
        return Err(format!("{what}: {x} is not a finite 32-bit number"));
    }
    Ok(y)
}

/// An array of exactly `N` finite numbers.
fn vec_n<const N: usize>(v: &Value, what: &str) -> Result<[f32; N], String> {
    let a = v
        .as_array()
        .ok_or_else(|| format!("{what}: expected an array of {N} numbers"))?;
    if a.len() != N {
        return Err(format!("{what}: expected {N} numbers, got {}", a.len()));
    }
    let mut out = [0.0f32; N];
    for (i, x) in a.iter().enumerate() {
        out[i] = number(x, &format!("{what}[{i}]"))?;
    }
    Ok(out)
}

/// A row-major 3×3 rotation matrix, orthonormal with determinant +1 to 1e-3.
fn rotation(v: &Value, what: &str) -> Result<[[f32; 3]; 3], String> {
    let rows = v
        .as_array()
        .ok_or_else(|| format!("{what}: expected 3 rows of 3 numbers"))?;
    if rows.len() != 3 {
        return Err(format!("{what}: expected 3 rows, got {}", rows.len()));
    }
    let mut r = [[0.0f32; 3]; 3];
    for (i, row) in rows.iter().enumerate() {
        r[i] = vec_n::<3>(row, &format!("{what}[{i}]"))?;
    }
    let m = nalgebra::Matrix3::from_fn(|i, j| r[i][j]);
    let off = (m.transpose() * m - nalgebra::Matrix3::identity())
        .abs()
        .max();
    if off > 1e-3 || m.determinant() < 0.0 {
        return Err(format!(
            "{what}: not a rotation matrix (|RᵀR − I| = {off:.2e}, det = {:.4})",
            m.determinant()
        ));
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use urplan_core::collision::Obstacle;

    fn data(name: &str) -> String {
        format!(
            "{}/../core/data/scenes/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        )
    }

    const MINIMAL: &str = r#"{"robot_base":[0,0,0.4],"margin":0.01,
        "boxes":[{"name":"b","min":[0.3,-0.1,0],"max":[0.4,0.1,0.5]}],
        "start_q":[0,-1.57,0,-1.57,0,0],"goal_position":[0.3,0,0.5],
        "goal_rotation":[[1,0,0],[0,1,0],[0,0,1]]}"#;

    #[test]
    fn built_in_and_file_agree() {
        for name in ["exp1", "exp2", "exp3"] {
            let built = load(name).unwrap();
            let file = load(&data(name)).unwrap();
            assert_eq!(built.name, file.name);
            assert_eq!(built.start_q, file.start_q);
            assert_eq!(built.goal_q_candidates, file.goal_q_candidates);
            assert_eq!(built.scene.box_count(), file.scene.box_count());
            assert_eq!(
                built.scene.clearance(&built.start_q),
                file.scene.clearance(&file.start_q)
            );
            assert!(file.notes.is_some() && built.notes.is_none());
        }
    }

    #[test]
    fn minimal_file_parses() {
        let s = parse(MINIMAL, "mini").unwrap();
        assert_eq!(s.name, "mini");
        assert_eq!(s.scene.box_name(0), Some("b"));
        assert!(s.goal_q_candidates.is_empty());
    }

    #[test]
    fn bad_input_names_the_field() {
        let cases: &[(&str, &str)] = &[
            ("{", "not valid JSON"),
            ("[1]", "expected a JSON object"),
            (
                &MINIMAL.replace("\"margin\":0.01,", ""),
                "missing field 'margin'",
            ),
            (
                &MINIMAL.replace("\"margin\":0.01", "\"margin\":\"x\""),
                "margin: expected a number",
            ),
            (
                &MINIMAL.replace("\"margin\":0.01", "\"margin\":-1"),
                "margin: -1 m is not a finite number >= 0",
            ),
            (
                &MINIMAL.replace("[0.3,-0.1,0]", "[0.3,-0.1]"),
                "boxes[0].min: expected 3 numbers, got 2",
            ),
            (
                &MINIMAL.replace("[0.3,-0.1,0]", "[0.5,-0.1,0]"),
                "boxes[0]: min.x > max.x ('b')",
            ),
            (
                &MINIMAL.replace("[0.3,-0.1,0]", "[0.3,1e39,0]"),
                "boxes[0].min[1]: 1000000000000000000000000000000000000000 is not a finite",
            ),
            (
                &MINIMAL.replace("\"name\":\"b\",", ""),
                "boxes[0]: missing field 'name'",
            ),
            (
                &MINIMAL.replace("[0,-1.57,0,-1.57,0,0]", "[0,-1.57,4,-1.57,0,0]"),
                "start_q: joint 3 at 4 rad is outside",
            ),
            (
                &MINIMAL.replace("[0,-1.57,0,-1.57,0,0]", "[0,-1.57,0,-1.57,0]"),
                "start_q: expected 6 numbers, got 5",
            ),
            (
                &MINIMAL.replace("[[1,0,0],[0,1,0],[0,0,1]]", "[[1,0,0],[0,1,0],[0,0,2]]"),
                "goal_rotation: not a rotation matrix",
            ),
            (
                &MINIMAL.replace("[[1,0,0],[0,1,0],[0,0,1]]", "[[1,0,0],[0,1,0],[0,0,-1]]"),
                "goal_rotation: not a rotation matrix",
            ),
            (
                &MINIMAL.replace("[0.3,0,0.5]", "[0.3,null,0.5]"),
                "goal_position[1]: expected a number, got null",
            ),
        ];
        for (text, want) in cases {
            let e = parse(text, "t").unwrap_err();
            assert!(e.contains(want), "{e:?} does not contain {want:?}");
        }
        let many: Vec<String> = (0..=MAX_BOXES)
            .map(|i| format!(r#"{{"name":"b{i}","min":[0,0,0],"max":[1,1,1]}}"#))
            .collect();
        let text = MINIMAL.replace(
            r#"{"name":"b","min":[0.3,-0.1,0],"max":[0.4,0.1,0.5]}"#,
            &many.join(","),
        );
        assert!(
            parse(&text, "t")
                .unwrap_err()
                .contains("more than 16 boxes")
        );
        let e = load("no-such-scene").unwrap_err().to_string();
        assert!(
            e.contains("unknown scene 'no-such-scene'") && e.contains("exp1, exp2, exp3"),
            "{e}"
        );
    }

    /// The scene files' `notes` hold the author's clearance figures for the
    /// start and for all eight IK solutions of the goal. They are the raw
    /// signed distance (NOT minus the margin; `valid` there means
    /// `clearance >= margin`), so ours plus the margin must match them, with
    /// the same worst pair.
    #[test]
    fn clearance_matches_the_scene_authors_figures() {
        for name in ["exp1", "exp2", "exp3"] {
            let s = load(&data(name)).unwrap();
            let notes = s.notes.as_ref().unwrap();
            let margin = s.scene.margin();
            let mut checks: Vec<(Joints, f64, Vec<String>, Option<bool>)> = Vec::new();
            let pair = |v: &Value| -> Vec<String> {
                v.as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_str().unwrap().to_string())
                    .collect()
            };
            checks.push((
                s.start_q,
                notes["start_clearance"].as_f64().unwrap(),
                pair(&notes["start_worst_pair"]),
                None,
            ));
            for sol in notes["ik_solutions"].as_array().unwrap() {
                let q = vec_n::<6>(&sol["q"], "q").unwrap();
                checks.push((
                    q,
                    sol["clearance"].as_f64().unwrap(),
                    pair(&sol["worst"]),
                    sol["valid"].as_bool(),
                ));
            }
            assert_eq!(checks.len(), 9);
            for (q, want, worst, valid) in checks {
                let c = s.scene.clearance(&q);
                let got = (c.distance + margin) as f64;
                assert!(
                    (got - want).abs() < 1e-4,
                    "{name} {q:?}: ours {got} (+margin) vs reference {want}"
                );
                let ours = [
                    s.scene.capsule_name(c.capsule).unwrap().to_string(),
                    s.scene.obstacle_name(c.obstacle).to_string(),
                ];
                assert_eq!(ours.to_vec(), worst, "{name} {q:?}");
                if let Some(v) = valid {
                    assert_eq!(s.scene.is_valid(&q), v, "{name} {q:?} validity");
                }
                assert!(!matches!(c.obstacle, Obstacle::InvalidJoint(_)));
            }
        }
    }
}
