//! Compiles the reference data in `data/` (the UR3 capsule model and the
//! thesis's three scenes) into Rust constants, so that `core` carries them
//! without a parser and the JSON files stay the single source of truth.
//!
//! The files are parsed and checked by `urplan-scene`, the one definition of
//! both formats (host-sim reads scene files with it too); a bad file stops
//! the build with the error naming the field.

use std::fmt::Write as _;
use std::{env, fs, path::Path};

use urplan_scene::{BoxShape, RobotFile, SceneFile};

/// The built-in scenes, in the order of `scenes::ALL`.
const SCENES: [&str; 3] = ["exp1", "exp2", "exp3"];

type Result<T> = std::result::Result<T, String>;

fn f32_lit(x: f32) -> String {
    format!("{x:?}")
}

fn vec_lit(v: &[f32]) -> String {
    let items: Vec<String> = v.iter().map(|&x| f32_lit(x)).collect();
    format!("[{}]", items.join(", "))
}

fn watched(path: &Path) -> &Path {
    println!("cargo:rerun-if-changed={}", path.display());
    path
}

fn robot(data: &Path, out: &mut String) -> Result<()> {
    let path = data.join("ur3-capsules.json");
    let r = RobotFile::read(watched(&path)).map_err(|e| format!("{}: {e}", path.display()))?;
    writeln!(
        out,
        "/// The UR3 capsules of `data/ur3-capsules.json`, in file order."
    )
    .unwrap();
    writeln!(
        out,
        "pub const UR3_CAPSULES: [CapsuleSpec; {}] = [",
        r.capsules.len()
    )
    .unwrap();
    for c in &r.capsules {
        writeln!(
            out,
            "    CapsuleSpec {{ name: {:?}, frame: {}, p: {}, q: {}, radius: {} }},",
            c.name,
            c.frame,
            vec_lit(&c.p),
            vec_lit(&c.q),
            f32_lit(c.radius),
        )
        .unwrap();
    }
    writeln!(out, "];").unwrap();
    writeln!(
        out,
        "/// Capsule pairs (indices into [`UR3_CAPSULES`]) never checked for self-collision."
    )
    .unwrap();
    writeln!(
        out,
        "pub const UR3_IGNORED_PAIRS: [(u8, u8); {}] = [",
        r.ignore_pairs.len()
    )
    .unwrap();
    for &(i, j) in &r.ignore_pairs {
        writeln!(out, "    ({i}, {j}),").unwrap();
    }
    writeln!(out, "];").unwrap();
    writeln!(
        out,
        "/// The DH parameters the capsules were fitted with (d, a, alpha)."
    )
    .unwrap();
    writeln!(
        out,
        "pub const CAPSULE_FIT_DH: ([f32; 6], [f32; 6], [f32; 6]) = ({}, {}, {});",
        vec_lit(&r.dh.d),
        vec_lit(&r.dh.a),
        vec_lit(&r.dh.alpha)
    )
    .unwrap();
    Ok(())
}

fn scenes(data: &Path, out: &mut String) -> Result<()> {
    let mut all = Vec::new();
    for name in SCENES {
        let path = data.join("scenes").join(format!("{name}.json"));
        let s = SceneFile::read(watched(&path)).map_err(|e| format!("{}: {e}", path.display()))?;
        if s.name.as_deref() != Some(name) {
            return Err(format!(
                "{}: name: {:?}, expected \"{name}\"",
                path.display(),
                s.name
            ));
        }
        let konst = name.to_uppercase();
        let at = |field: &str, what: &str| format!("{}: {field}: {what}", path.display());
        // The compiled-in form (`SceneSpec`) holds what the thesis scenes use:
        // axis-aligned boxes, an unrotated base and a goal pose.
        if s.robot_base_rotation != urplan_scene::IDENTITY {
            return Err(at("robot_base_rotation", "built-in scenes have none"));
        }
        if !s.capsules.is_empty() || s.goal_q.is_some() {
            return Err(at("capsules/goal_q", "built-in scenes have none"));
        }
        let mut boxes = Vec::new();
        for (i, b) in s.boxes.iter().enumerate() {
            match b.shape() {
                Ok(BoxShape::Aligned { min, max }) => boxes.push(format!(
                    "BoxSpec {{ name: {:?}, min: {}, max: {} }}",
                    b.name,
                    vec_lit(&min),
                    vec_lit(&max)
                )),
                _ => {
                    return Err(at(
                        &format!("boxes[{i}]"),
                        "built-in scenes hold axis-aligned boxes only",
                    ));
                }
            }
        }
        let (Some(goal_position), Some(goal_rotation)) = (s.goal_position, s.goal_rotation) else {
            return Err(at("goal_position", "built-in scenes need a goal pose"));
        };
        let rot: Vec<String> = goal_rotation.iter().map(|r| vec_lit(r)).collect();
        let cands: Vec<String> = s.goal_q_candidates.iter().map(|q| vec_lit(q)).collect();
        writeln!(
            out,
            "/// The thesis's {name}, from `data/scenes/{name}.json`."
        )
        .unwrap();
        writeln!(
            out,
            "pub const {konst}: SceneSpec = SceneSpec {{ name: {:?}, robot_base: {}, margin: {}, \
             boxes: &[{}], start_q: {}, goal_position: {}, goal_rotation: [{}], goal_q_candidates: &[{}] }};",
            name,
            vec_lit(&s.robot_base),
            f32_lit(s.margin),
            boxes.join(", "),
            vec_lit(&s.start_q),
            vec_lit(&goal_position),
            rot.join(", "),
            cands.join(", ")
        )
        .unwrap();
        all.push(konst);
    }
    writeln!(out, "/// Every built-in scene, in order.").unwrap();
    writeln!(
        out,
        "pub const ALL: [&SceneSpec; {}] = [{}];",
        all.len(),
        all.iter()
            .map(|k| format!("&{k}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
    .unwrap();
    Ok(())
}

fn run() -> Result<()> {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    let out_dir = env::var("OUT_DIR").map_err(|e| format!("OUT_DIR: {e}"))?;
    let write = |file: &str, text: &str| {
        fs::write(Path::new(&out_dir).join(file), text).map_err(|e| format!("{file}: {e}"))
    };
    let mut r = String::new();
    robot(&data, &mut r)?;
    write("robot_data.rs", &r)?;
    let mut s = String::new();
    scenes(&data, &mut s)?;
    write("scene_data.rs", &s)
}

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
