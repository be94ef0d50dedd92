//! Compiles the reference data in `data/` (the UR3 capsule model and the
//! thesis's three scenes) into Rust constants, so that `core` carries them
//! without a parser and the JSON files stay the single source of truth.

use serde_json::Value;
use std::fmt::Write as _;
use std::{env, fs, path::Path};

fn f32_lit(v: &Value, what: &str) -> String {
    let x = v
        .as_f64()
        .unwrap_or_else(|| panic!("{what}: expected a number, got {v}"));
    format!("{:?}", x as f32)
}

fn vec_lit(v: &Value, n: usize, what: &str) -> String {
    let a = v
        .as_array()
        .unwrap_or_else(|| panic!("{what}: expected an array"));
    assert_eq!(a.len(), n, "{what}: expected {n} numbers");
    let items: Vec<String> = a.iter().map(|x| f32_lit(x, what)).collect();
    format!("[{}]", items.join(", "))
}

fn read(path: &Path) -> Value {
    println!("cargo:rerun-if-changed={}", path.display());
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn robot(data: &Path, out: &mut String) {
    let v = read(&data.join("ur3-capsules.json"));
    let caps = v["capsules"].as_array().expect("capsules");
    let names: Vec<&str> = caps
        .iter()
        .map(|c| c["name"].as_str().expect("name"))
        .collect();
    writeln!(
        out,
        "/// The UR3 capsules of `data/ur3-capsules.json`, in file order."
    )
    .unwrap();
    writeln!(
        out,
        "pub const UR3_CAPSULES: [CapsuleSpec; {}] = [",
        caps.len()
    )
    .unwrap();
    for c in caps {
        writeln!(
            out,
            "    CapsuleSpec {{ name: {:?}, frame: {}, p: {}, q: {}, radius: {} }},",
            c["name"].as_str().unwrap(),
            c["frame"].as_u64().expect("frame"),
            vec_lit(&c["p"], 3, "p"),
            vec_lit(&c["q"], 3, "q"),
            f32_lit(&c["radius"], "radius"),
        )
        .unwrap();
    }
    writeln!(out, "];").unwrap();
    let pairs = v["ignore_pairs"].as_array().expect("ignore_pairs");
    writeln!(
        out,
        "/// Capsule pairs (indices into [`UR3_CAPSULES`]) never checked for self-collision."
    )
    .unwrap();
    writeln!(
        out,
        "pub const UR3_IGNORED_PAIRS: [(u8, u8); {}] = [",
        pairs.len()
    )
    .unwrap();
    for p in pairs {
        let idx = |k: usize| {
            let n = p[k].as_str().expect("pair name");
            names
                .iter()
                .position(|m| *m == n)
                .unwrap_or_else(|| panic!("unknown capsule {n}"))
        };
        writeln!(out, "    ({}, {}),", idx(0), idx(1)).unwrap();
    }
    writeln!(out, "];").unwrap();
    let dh = &v["dh"];
    writeln!(
        out,
        "/// The DH parameters the capsules were fitted with (d, a, alpha)."
    )
    .unwrap();
    writeln!(
        out,
        "pub const CAPSULE_FIT_DH: ([f32; 6], [f32; 6], [f32; 6]) = ({}, {}, {});",
        vec_lit(&dh["d"], 6, "d"),
        vec_lit(&dh["a"], 6, "a"),
        vec_lit(&dh["alpha"], 6, "alpha")
    )
    .unwrap();
}

fn scenes(data: &Path, out: &mut String) {
    let mut all = Vec::new();
    for name in ["exp1", "exp2", "exp3"] {
        let v = read(&data.join("scenes").join(format!("{name}.json")));
        let konst = name.to_uppercase();
        let boxes: Vec<String> = v["boxes"]
            .as_array()
            .expect("boxes")
            .iter()
            .map(|b| {
                format!(
                    "BoxSpec {{ name: {:?}, min: {}, max: {} }}",
                    b["name"].as_str().expect("box name"),
                    vec_lit(&b["min"], 3, "min"),
                    vec_lit(&b["max"], 3, "max")
                )
            })
            .collect();
        let rot: Vec<String> = v["goal_rotation"]
            .as_array()
            .expect("goal_rotation")
            .iter()
            .map(|r| vec_lit(r, 3, "goal_rotation row"))
            .collect();
        let cands: Vec<String> = v["goal_q_candidates"]
            .as_array()
            .expect("goal_q_candidates")
            .iter()
            .map(|q| vec_lit(q, 6, "goal_q_candidates"))
            .collect();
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
            vec_lit(&v["robot_base"], 3, "robot_base"),
            f32_lit(&v["margin"], "margin"),
            boxes.join(", "),
            vec_lit(&v["start_q"], 6, "start_q"),
            vec_lit(&v["goal_position"], 3, "goal_position"),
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
}

fn main() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    let out_dir = env::var("OUT_DIR").expect("OUT_DIR");
    let mut r = String::new();
    robot(&data, &mut r);
    fs::write(Path::new(&out_dir).join("robot_data.rs"), r).expect("write robot_data.rs");
    let mut s = String::new();
    scenes(&data, &mut s);
    fs::write(Path::new(&out_dir).join("scene_data.rs"), s).expect("write scene_data.rs");
}
