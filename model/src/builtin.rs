//! The built-in models: `core/data/models/<id>.json`, generated from the
//! URDFs in `../shared/robots` (UR's ROS 2 description and
//! MotionBenchMaker's UR5) by [`generate`], and checked byte for byte by
//! the tests (`urplan-model-fit builtin --check` for all of them).
//!
//! `ur3` is today's hand-fitted UR3 model (`core/data/ur3-capsules.json`)
//! unchanged: its capsules, ignored pairs and notes are copied (as the
//! decimal text they are written in, so every f32 is the same), and only
//! the new fields are added from UR's URDF: the joint names, the limits
//! and the mount. Its DH, derived from the URDF, must equal the file's.

use std::path::{Path, PathBuf};

use crate::Error;
use crate::capsules::Stored;
use crate::model::{FitOptions, Model, ModelCapsule, PAIRS_RULE, fit};
use crate::report::FitReport;

/// One built-in model.
#[derive(Clone, Copy, Debug)]
pub struct Builtin {
    /// Id (`--robot NAME`, the file name).
    pub id: &'static str,
    /// Display name.
    pub name: &'static str,
    /// The URDF, relative to `shared/robots`.
    pub urdf: &'static str,
    /// The package root, relative to `shared/robots`.
    pub package_root: &'static str,
    /// The joint-limits YAML (velocity), relative to `shared/robots`.
    pub joint_limits: &'static str,
    /// UR's URDFs make the UR3/UR3e wrist 3 continuous (it turns without end
    /// stop); urplan gives it ±2π, as core's UR3 has today.
    pub continuous: bool,
    /// The tool's name, for a URDF with links fixed to the flange.
    pub tool: &'static str,
}

const fn ur(
    id: &'static str,
    name: &'static str,
    urdf: &'static str,
    limits: &'static str,
    continuous: bool,
) -> Builtin {
    Builtin {
        id,
        name,
        urdf,
        package_root: "ur-description",
        joint_limits: limits,
        continuous,
        tool: "tool",
    }
}

/// Every built-in model, in the order `--robot` lists them.
pub const BUILTINS: [Builtin; 10] = [
    ur(
        "ur3",
        "UR3 (CB3)",
        "ur-description/urdf/ur3.urdf",
        "ur-description/config/ur3/joint_limits.yaml",
        true,
    ),
    ur(
        "ur3e",
        "UR3e",
        "ur-description/urdf/ur3e.urdf",
        "ur-description/config/ur3e/joint_limits.yaml",
        true,
    ),
    ur(
        "ur5",
        "UR5 (CB3)",
        "ur-description/urdf/ur5.urdf",
        "ur-description/config/ur5/joint_limits.yaml",
        false,
    ),
    ur(
        "ur5e",
        "UR5e",
        "ur-description/urdf/ur5e.urdf",
        "ur-description/config/ur5e/joint_limits.yaml",
        false,
    ),
    ur(
        "ur10",
        "UR10 (CB3)",
        "ur-description/urdf/ur10.urdf",
        "ur-description/config/ur10/joint_limits.yaml",
        false,
    ),
    ur(
        "ur10e",
        "UR10e",
        "ur-description/urdf/ur10e.urdf",
        "ur-description/config/ur10e/joint_limits.yaml",
        false,
    ),
    ur(
        "ur16e",
        "UR16e",
        "ur-description/urdf/ur16e.urdf",
        "ur-description/config/ur16e/joint_limits.yaml",
        false,
    ),
    ur(
        "ur20",
        "UR20",
        "ur-description/urdf/ur20.urdf",
        "ur-description/config/ur20/joint_limits.yaml",
        false,
    ),
    ur(
        "ur30",
        "UR30",
        "ur-description/urdf/ur30.urdf",
        "ur-description/config/ur30/joint_limits.yaml",
        false,
    ),
    Builtin {
        id: "mbm-ur5",
        name: "MotionBenchMaker UR5 + Robotiq FT300 + 2F-85",
        urdf: "mbm-ur5/ur5.urdf",
        package_root: "mbm-ur5",
        // The benchmark's URDF caps every joint at 0.5 rad/s; the arm is a
        // UR5, whose real limits UR's description gives.
        joint_limits: "ur-description/config/ur5/joint_limits.yaml",
        continuous: false,
        tool: "robotiq_2f85",
    },
];

/// The repository root (where `core/` is).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// Where the built-in model `id` is committed.
pub fn model_path(id: &str) -> PathBuf {
    repo_root()
        .join("core/data/models")
        .join(format!("{id}.json"))
}

/// `shared/robots`: `$URPLAN_ROBOTS`, else the first `shared/robots` beside
/// the repository or any folder above it (a clone has `../shared`, a
/// worktree in a subfolder finds it further up).
pub fn shared_robots() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("URPLAN_ROBOTS") {
        return Ok(PathBuf::from(p));
    }
    let root = repo_root();
    for dir in root.ancestors() {
        let cand = dir.join("shared/robots");
        if cand.join("ur-description").is_dir() {
            return Ok(cand);
        }
    }
    Err(format!(
        "no shared/robots with ur-description beside {} or above it (set URPLAN_ROBOTS)",
        root.display()
    ))
}

/// The fit options of a built-in model.
pub fn options(b: &Builtin, robots: &Path) -> FitOptions {
    let mut o = FitOptions::new(robots.join(b.urdf));
    o.package_root = Some(robots.join(b.package_root));
    o.joint_limits = Some(robots.join(b.joint_limits));
    o.continuous_limit = b.continuous.then_some(std::f64::consts::TAU);
    o.id = Some(b.id.into());
    o.name = Some(b.name.into());
    o.tool_name = b.tool.into();
    o
}

/// Generates the model file of built-in `id`: its text, and the fit report.
pub fn generate(id: &str, robots: &Path) -> Result<(String, Option<FitReport>), Error> {
    let b = BUILTINS
        .iter()
        .find(|b| b.id == id)
        .ok_or_else(|| Error::Fit {
            message: format!(
                "no built-in model '{id}' (there are {})",
                BUILTINS.map(|b| b.id).join(", ")
            ),
        })?;
    let opts = options(b, robots);
    if id == "ur3" {
        let (m, r) = ur3(&opts)?;
        return Ok((m.to_json(), Some(r)));
    }
    let (mut model, report) = fit(&opts)?;
    model.source = format!(
        "fitted by urplan-model (urplan-model-fit builtin {id}) from shared/robots/{} (tip 'tool0'): capsules enclosing every point of each link's collision geometry, endpoints on a 0.1 mm grid, radii rounded up to 0.1 mm and to f32",
        b.urdf
    );
    model.limits_note = model.limits_note.replace(
        &format!(
            "{} (max_velocity)",
            Path::new(b.joint_limits)
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default()
        ),
        &format!("shared/robots/{} (max_velocity)", b.joint_limits),
    );
    Ok((model.to_json(), Some(report)))
}

/// Today's UR3 file, parsed as JSON so numbers keep their decimal text.
fn ur3(opts: &FitOptions) -> Result<(Model, FitReport), Error> {
    let path = repo_root().join("core/data/ur3-capsules.json");
    let text = String::from_utf8(crate::read_capped(&path, 1 << 20)?).map_err(|e| Error::File {
        path: path.clone(),
        message: e.to_string(),
    })?;
    let bad = |m: &str| Error::File {
        path: path.clone(),
        message: m.to_string(),
    };
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(&e.to_string()))?;
    let (mut model, prepared) = crate::model::prepare_chain_model(opts)?;
    let num3 = |x: &serde_json::Value| -> Option<[f64; 3]> {
        let a = x.as_array()?;
        Some([
            a.first()?.as_f64()?,
            a.get(1)?.as_f64()?,
            a.get(2)?.as_f64()?,
        ])
    };
    let mut caps = Vec::new();
    for c in v["capsules"].as_array().ok_or_else(|| bad("no capsules"))? {
        let frame = c["frame"].as_u64().ok_or_else(|| bad("capsule frame"))? as usize;
        let link = prepared
            .chain
            .path_links
            .iter()
            .find(|l| prepared.chain.body.get(*l) == Some(&frame) && prepared.has_geometry(l))
            .cloned()
            .unwrap_or_default();
        caps.push(ModelCapsule {
            name: c["name"]
                .as_str()
                .ok_or_else(|| bad("capsule name"))?
                .to_string(),
            frame,
            link,
            stored: Stored {
                p: num3(&c["p"]).ok_or_else(|| bad("capsule p"))?,
                q: num3(&c["q"]).ok_or_else(|| bad("capsule q"))?,
                radius: c["radius"].as_f64().ok_or_else(|| bad("capsule radius"))?,
            },
        });
    }
    let dh = &v["dh"];
    for (field, ours) in [
        ("d", model.dh.d),
        ("a", model.dh.a),
        ("alpha", model.dh.alpha),
    ] {
        let theirs: Vec<f64> = dh[field]
            .as_array()
            .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
            .unwrap_or_default();
        if theirs != ours {
            return Err(bad(&format!(
                "dh.{field} {theirs:?} is not the DH of UR's ur3.urdf, {ours:?}"
            )));
        }
    }
    model.name = v["robot"].as_str().unwrap_or("UR3").to_string();
    model.source = v["source"].as_str().unwrap_or_default().to_string();
    model.capsules = caps;
    model.ignore_pairs = v["ignore_pairs"]
        .as_array()
        .ok_or_else(|| bad("no ignore_pairs"))?
        .iter()
        .filter_map(|p| Some([p[0].as_str()?.to_string(), p[1].as_str()?.to_string()]))
        .collect();
    model.ignore_pairs_rule = v["ignore_pairs_rule"]
        .as_str()
        .unwrap_or(PAIRS_RULE)
        .to_string();
    for key in ["frame0_capsules", "joint_limits_note"] {
        if let Some(s) = v[key].as_str() {
            model.notes.push((key.to_string(), s.to_string()));
        }
    }
    model.limits_note = format!(
        "{}; the UR3's wrist 3 turns without end stop (continuous in UR's URDF) and gets +-2pi",
        model.limits_note.replace(
            "joint_limits.yaml (max_velocity)",
            "shared/robots/ur-description/config/ur3/joint_limits.yaml (max_velocity)"
        )
    );
    let report = crate::model::measure_model(&model, &prepared)?;
    Ok((model, report))
}
