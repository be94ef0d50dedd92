//! The fit end to end ([`fit`]), and the model it produces ([`Model`]),
//! written as the robot file `urplan-scene` parses ([`Model::to_json`]).

use std::collections::HashMap;
use std::path::PathBuf;
use std::time::Instant;

use nalgebra::{Isometry3, Point3, Vector3};
use serde::Serialize;
use serde::ser::{SerializeMap, Serializer};

use crate::Error;
use crate::capsules::{
    LinkFit, LinkGeometry, Stored, fit_links, hull_volume, outside, union_volume,
};
use crate::chain::{Chain, DOF, Dh};
use crate::geom::Capsule;
use crate::mesh::{MeshPaths, Triangle, collision_triangles};
use crate::pairs::{Ignored, Placed, ignored_pairs};
use crate::report::{Coverage, FitReport, FkReport, PairsReport, UnitReport};
use crate::urdf::Urdf;

/// What to fit and how.
#[derive(Clone, Debug)]
pub struct FitOptions {
    /// The URDF file.
    pub urdf: PathBuf,
    /// The folder `package://` paths resolve in (default: the URDF's folder).
    pub package_root: Option<PathBuf>,
    /// The tip link: DH frame 6 (the flange). Default `tool0`.
    pub tip: String,
    /// The model's id (`--robot NAME`); default the URDF's robot name.
    pub id: Option<String>,
    /// The model's display name; default the id.
    pub name: Option<String>,
    /// A ROS joint-limits YAML (UR's `joint_limits.yaml`): velocity (and
    /// acceleration where it has one) per joint, by joint name.
    pub joint_limits: Option<PathBuf>,
    /// Position range ± this (rad) for `continuous` arm joints; without it they are refused.
    pub continuous_limit: Option<f64>,
    /// Acceleration limit for every joint, rad/s² (default
    /// [`crate::limits::DEFAULT_ACCELERATION`], or the YAML's).
    pub acceleration: Option<f64>,
    /// The tool's name (the links fixed to the flange off the chain).
    pub tool_name: String,
    /// Most capsules on the arm.
    pub arm_capsules: usize,
    /// Most capsules on the tool.
    pub tool_capsules: usize,
    /// A split is taken while it saves at least this share of its link's hull volume (arm).
    pub arm_min_gain: f64,
    /// The same for the tool.
    pub tool_min_gain: f64,
    /// Configurations for the FK agreement check.
    pub fk_samples: usize,
    /// Configurations for the always-in-contact pairs.
    pub pair_samples: usize,
}

impl FitOptions {
    /// The defaults for a URDF.
    pub fn new(urdf: impl Into<PathBuf>) -> Self {
        Self {
            urdf: urdf.into(),
            package_root: None,
            tip: "tool0".into(),
            id: None,
            name: None,
            joint_limits: None,
            continuous_limit: None,
            acceleration: None,
            tool_name: "tool".into(),
            arm_capsules: 12,
            tool_capsules: 12,
            arm_min_gain: 0.15,
            tool_min_gain: 0.02,
            fk_samples: 1000,
            pair_samples: 20_000,
        }
    }
}

/// One capsule of the model.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelCapsule {
    /// Unique name.
    pub name: String,
    /// DH frame 0..=6.
    pub frame: usize,
    /// The URDF link (or links, for the tool) it was fitted to.
    pub link: String,
    /// The stored values.
    pub stored: Stored,
}

/// Joint limits as the model file stores them.
#[derive(Clone, Debug, PartialEq)]
pub struct Limits {
    /// Per joint `[lower, upper]`, rad.
    pub position: [[f64; 2]; DOF],
    /// Per joint, rad/s.
    pub velocity: [f64; DOF],
    /// Per joint, rad/s².
    pub acceleration: [f64; DOF],
}

/// A robot model: what the model file holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Display name (`"robot"` in the file).
    pub name: String,
    /// Id (`"model"`).
    pub id: String,
    /// Where it came from.
    pub source: String,
    /// DH parameters.
    pub dh: Dh,
    /// The URDF's arm joint names, base first.
    pub joints: [String; DOF],
    /// Limits.
    pub limits: Limits,
    /// How the limits were chosen.
    pub limits_note: String,
    /// DH frame 0 in the URDF root frame.
    pub mount: Isometry3<f64>,
    /// The URDF root link the mount is given in.
    pub mount_root: String,
    /// The arm's capsules, frame-0 ones first.
    pub capsules: Vec<ModelCapsule>,
    /// The tool: name and capsules (all on frame 6).
    pub tool: Option<(String, Vec<ModelCapsule>)>,
    /// Pairs not checked, by capsule name.
    pub ignore_pairs: Vec<[String; 2]>,
    /// The rule they follow.
    pub ignore_pairs_rule: String,
    /// Further documentation keys written at the end, in order.
    pub notes: Vec<(String, String)>,
}

/// Rounds to 1e-12 (mount entries: 1e-17 noise from the rotation) with -0 as 0.
fn round12(x: f64) -> f64 {
    let y = (x * 1e12).round() / 1e12;
    if y == 0.0 { 0.0 } else { y }
}

/// JSON built in the order it is written (serde_json's own `Value` sorts keys).
enum J {
    S(String),
    N(f64),
    U(u64),
    A(Vec<J>),
    O(Vec<(&'static str, J)>),
}

impl Serialize for J {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            J::S(x) => s.serialize_str(x),
            J::N(x) => s.serialize_f64(*x),
            J::U(x) => s.serialize_u64(*x),
            J::A(v) => v.serialize(s),
            J::O(kv) => {
                let mut m = s.serialize_map(Some(kv.len()))?;
                for (k, v) in kv {
                    m.serialize_entry(k, v)?;
                }
                m.end()
            }
        }
    }
}

/// The file's top level: the fixed keys, then the notes.
struct Top<'a> {
    kv: Vec<(&'static str, J)>,
    notes: &'a [(String, String)],
}

impl Serialize for Top<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.kv.len() + self.notes.len()))?;
        for (k, v) in &self.kv {
            m.serialize_entry(k, v)?;
        }
        for (k, v) in self.notes {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// A number as written: -0 as 0.
fn num(x: f64) -> J {
    J::N(if x == 0.0 { 0.0 } else { x })
}

fn nums(v: &[f64]) -> J {
    J::A(v.iter().map(|&x| num(x)).collect())
}

fn capsule_json(c: &ModelCapsule) -> J {
    J::O(vec![
        ("name", J::S(c.name.clone())),
        ("frame", J::U(c.frame as u64)),
        ("link", J::S(c.link.clone())),
        ("p", nums(&c.stored.p)),
        ("q", nums(&c.stored.q)),
        ("radius", num(c.stored.radius)),
    ])
}

/// The note every model file carries on its frames.
pub const FRAMES_NOTE: &str = "frame k = standard DH frame after joint k (0 = robot base, 6 = tool flange); p and q are the capsule segment's endpoints in frame k, metres";

impl Model {
    /// The model file's text: 1-space indented JSON, keys in a fixed
    /// order, numbers in their shortest round-trip form.
    pub fn to_json(&self) -> String {
        let caps = |v: &[ModelCapsule]| J::A(v.iter().map(capsule_json).collect());
        let strs = |v: &[String]| J::A(v.iter().map(|x| J::S(x.clone())).collect());
        let r = self.mount.rotation.to_rotation_matrix();
        let m = r.matrix();
        let rows = J::A(
            (0..3)
                .map(|i| nums(&[m[(i, 0)], m[(i, 1)], m[(i, 2)]].map(round12)))
                .collect(),
        );
        let t = self.mount.translation.vector;
        let mut kv: Vec<(&'static str, J)> = vec![
            ("robot", J::S(self.name.clone())),
            ("model", J::S(self.id.clone())),
            ("source", J::S(self.source.clone())),
            (
                "dh",
                J::O(vec![
                    ("d", nums(&self.dh.d)),
                    ("a", nums(&self.dh.a)),
                    ("alpha", nums(&self.dh.alpha)),
                ]),
            ),
            ("joints", strs(&self.joints)),
            (
                "limits",
                J::O(vec![
                    (
                        "position",
                        J::A(self.limits.position.iter().map(|r| nums(r)).collect()),
                    ),
                    ("velocity", nums(&self.limits.velocity)),
                    ("acceleration", nums(&self.limits.acceleration)),
                ]),
            ),
            ("limits_note", J::S(self.limits_note.clone())),
            (
                "mount",
                J::O(vec![
                    ("position", nums(&[t.x, t.y, t.z].map(round12))),
                    ("rotation", rows),
                ]),
            ),
            (
                "mount_note",
                J::S(format!(
                    "DH frame 0 (the robot base) in the URDF's root frame '{}': position, m, and rotation (base -> root, row-major); a scene that places the URDF's root places the robot base at root * mount",
                    self.mount_root
                )),
            ),
            ("frames", J::S(FRAMES_NOTE.into())),
            ("capsules", caps(&self.capsules)),
        ];
        if let Some((name, tool)) = &self.tool {
            kv.push((
                "tool",
                J::O(vec![("name", J::S(name.clone())), ("capsules", caps(tool))]),
            ));
        }
        kv.push((
            "ignore_pairs",
            J::A(self.ignore_pairs.iter().map(|p| strs(p)).collect()),
        ));
        kv.push(("ignore_pairs_rule", J::S(self.ignore_pairs_rule.clone())));
        let mut out = Vec::new();
        let fmt = serde_json::ser::PrettyFormatter::with_indent(b" ");
        let mut ser = serde_json::Serializer::with_formatter(&mut out, fmt);
        // Serializing into a Vec cannot fail.
        let _ = Top {
            kv,
            notes: &self.notes,
        }
        .serialize(&mut ser);
        let mut s = String::from_utf8(out).unwrap_or_default();
        s.push('\n');
        s
    }

    /// All capsules, arm then tool, with frames, as placed for pair and sweep checks.
    pub fn placed(&self) -> Vec<Placed> {
        self.capsules
            .iter()
            .chain(self.tool.iter().flat_map(|t| t.1.iter()))
            .map(|c| Placed {
                frame: c.frame,
                capsule: c.stored.as_f32(),
            })
            .collect()
    }

    /// Core's capsule specs (names left empty: core's are `&'static`).
    pub fn core_specs(&self) -> Vec<urplan_core::collision::CapsuleSpec> {
        self.capsules
            .iter()
            .chain(self.tool.iter().flat_map(|t| t.1.iter()))
            .map(|c| urplan_core::collision::CapsuleSpec {
                name: "",
                frame: c.frame as u8,
                p: c.stored.p.map(|x| x as f32),
                q: c.stored.q.map(|x| x as f32),
                radius: c.stored.radius as f32,
            })
            .collect()
    }
}

/// The rule the fitted models' ignored pairs follow.
pub const PAIRS_RULE: &str = "capsule pairs NOT checked for self-collision: both on one DH frame (one rigid body: their distance never changes), on adjacent DH frames (the links either side of one joint), or overlapping at every one of the sampled configurations (joints uniform within the position limits); every other pair is checked. No pair is dropped because sampling never saw it collide";

/// A link's (or the tool's) geometry in its body frame.
struct Unit {
    name: String,
    part: &'static str,
    frame: usize,
    on_path: bool,
    links: Vec<String>,
    tris: Vec<Triangle>,
    per_link: Vec<(String, Vec<Triangle>)>,
}

fn stem(link: &str) -> String {
    let s = link.strip_suffix("_link").unwrap_or(link);
    if s.is_empty() {
        link.to_string()
    } else {
        s.to_string()
    }
}

/// A URDF read and checked: the chain, its FK agreement, the limits, and
/// the geometry of every link in its body's DH frame, grouped in the units
/// the fit works on.
pub struct Prepared {
    /// The URDF.
    pub urdf: Urdf,
    /// Its arm.
    pub chain: Chain,
    fk: FkReport,
    units: Vec<Unit>,
    pair_samples: usize,
    t0: Instant,
}

impl Prepared {
    fn pair_samples(&self) -> usize {
        self.pair_samples
    }

    /// Whether `link` has collision geometry.
    pub fn has_geometry(&self, link: &str) -> bool {
        self.units.iter().any(|u| u.links.iter().any(|l| l == link))
    }
}

/// Reads the URDF and its meshes, checks the chain and derives the DH:
/// the model without capsules or pairs, and what the fit needs.
pub fn prepare_chain_model(opts: &FitOptions) -> Result<(Model, Prepared), Error> {
    let t0 = Instant::now();
    let urdf = Urdf::read(&opts.urdf)?;
    let chain = Chain::new(&urdf, &opts.tip, opts.continuous_limit)?;
    let (fk_p, fk_r) = chain.check_fk(&urdf, opts.fk_samples, 1e-6, 1e-6)?;
    let (core_p, core_r) = chain
        .core_fk_deviation(&urdf, opts.fk_samples)
        .ok_or_else(|| Error::Fit {
            message: "the derived DH parameters are not finite as f32".into(),
        })?;
    let fk = FkReport {
        samples: opts.fk_samples,
        max_position_m: fk_p,
        max_rotation_rad: fk_r,
        core_f32_position_m: core_p,
        core_f32_rotation_rad: core_r,
    };
    let joints: [String; DOF] = chain.joints.map(|k| urdf.joints[k].name.clone());
    let limits = joint_limits(opts, &urdf, &chain)?;
    // Geometry, per link, in its body's DH frame.
    let urdf_dir = opts
        .urdf
        .parent()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("."));
    let paths = MeshPaths {
        package_root: opts
            .package_root
            .clone()
            .unwrap_or_else(|| urdf_dir.clone()),
        urdf_dir,
    };
    let on_path = |l: &str| chain.path_links.iter().any(|p| p == l);
    let mut units = Vec::new();
    let mut tool = Unit {
        name: opts.tool_name.clone(),
        part: "tool",
        frame: DOF,
        on_path: false,
        links: Vec::new(),
        tris: Vec::new(),
        per_link: Vec::new(),
    };
    for link in &urdf.links {
        if link.collisions.is_empty() {
            continue;
        }
        let (Some(&frame), Some(to_frame)) =
            (chain.body.get(&link.name), chain.in_body_frame(&link.name))
        else {
            continue;
        };
        let mut tris = Vec::new();
        for c in &link.collisions {
            let t = collision_triangles(&c.geometry, &c.origin, &paths).map_err(|message| {
                Error::Link {
                    link: link.name.clone(),
                    at: c.at,
                    message,
                }
            })?;
            tris.extend(t.into_iter().map(|t| t.map(|v| to_frame * v)));
        }
        // The links fixed to frame 6 off the chain together make the tool.
        if frame == DOF && !on_path(&link.name) {
            tool.links.push(link.name.clone());
            tool.tris.extend_from_slice(&tris);
            tool.per_link.push((link.name.clone(), tris));
        } else {
            units.push(Unit {
                name: stem(&link.name),
                part: "arm",
                frame,
                on_path: on_path(&link.name),
                links: vec![link.name.clone()],
                per_link: vec![(link.name.clone(), tris.clone())],
                tris,
            });
        }
    }
    if !tool.tris.is_empty() {
        units.push(tool);
    }
    let id = opts.id.clone().unwrap_or_else(|| urdf.name.clone());
    let model = Model {
        name: opts.name.clone().unwrap_or_else(|| id.clone()),
        id,
        source: format!(
            "fitted by urplan-model from {} (tip '{}'): capsules enclosing every point of each link's collision geometry, endpoints on a 0.1 mm grid, radii rounded up to 0.1 mm and to f32",
            opts.urdf
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default(),
            opts.tip
        ),
        dh: chain.dh,
        joints,
        limits: limits.0,
        limits_note: limits.1,
        mount: chain.mount,
        mount_root: chain.root.clone(),
        capsules: Vec::new(),
        tool: None,
        ignore_pairs: Vec::new(),
        ignore_pairs_rule: PAIRS_RULE.into(),
        notes: Vec::new(),
    };
    Ok((
        model,
        Prepared {
            urdf,
            chain,
            fk,
            units,
            pair_samples: opts.pair_samples,
            t0,
        },
    ))
}

/// Reads the URDF and its meshes and fits the model. See the crate docs.
pub fn fit(opts: &FitOptions) -> Result<(Model, FitReport), Error> {
    let (mut model, prep) = prepare_chain_model(opts)?;
    let units = &prep.units;
    if std::env::var_os("URPLAN_FIT_DEBUG").is_some() {
        eprintln!("prepared at {:.2} s", prep.t0.elapsed().as_secs_f64());
    }
    // Arm links on the chain first; the off-chain arm links next, unless
    // the capsules of their body already hold them; the tool last.
    let mut fits: Vec<(usize, LinkFit)> = Vec::new(); // (unit index, fit)
    let first: Vec<usize> = (0..units.len())
        .filter(|&k| units[k].part == "arm" && units[k].on_path)
        .collect();
    let extra: Vec<usize> = (0..units.len())
        .filter(|&k| units[k].part == "arm" && !units[k].on_path)
        .collect();
    let geo = |ks: &[usize]| -> Vec<LinkGeometry> {
        ks.iter()
            .map(|&k| LinkGeometry {
                link: units[k].name.clone(),
                tris: units[k].tris.clone(),
            })
            .collect()
    };
    let budget = opts
        .arm_capsules
        .saturating_sub(extra.len())
        .max(first.len());
    for (&k, f) in first
        .iter()
        .zip(fit_links(&geo(&first), budget, opts.arm_min_gain, 0.1))
    {
        fits.push((k, f));
    }
    let mut covered: HashMap<usize, String> = HashMap::new();
    let mut later = Vec::new();
    for &k in &extra {
        let caps: Vec<(String, Capsule)> = fits
            .iter()
            .filter(|(u, _)| units[*u].frame == units[k].frame)
            .flat_map(|(u, f)| {
                f.capsules
                    .iter()
                    .map(move |c| (units[*u].name.clone(), c.as_f32()))
            })
            .collect();
        let mut who: Vec<String> = Vec::new();
        let held = units[k].tris.iter().all(|t| {
            match caps
                .iter()
                .find(|(_, c)| t.iter().all(|v| c.signed_distance(v) <= 0.0))
            {
                Some((n, _)) => {
                    if !who.contains(n) {
                        who.push(n.clone());
                    }
                    true
                }
                None => false,
            }
        });
        if held {
            covered.insert(k, who.join(", "));
        } else {
            later.push(k);
        }
    }
    if !later.is_empty() {
        let used: usize = fits.iter().map(|(_, f)| f.capsules.len()).sum();
        let budget = opts.arm_capsules.saturating_sub(used).max(later.len());
        for (&k, f) in later
            .iter()
            .zip(fit_links(&geo(&later), budget, opts.arm_min_gain, 0.1))
        {
            fits.push((k, f));
        }
    }
    if let Some(k) = units.iter().position(|u| u.part == "tool") {
        let f = fit_links(
            &geo(&[k]),
            opts.tool_capsules.max(1),
            opts.tool_min_gain,
            0.025,
        )
        .remove(0);
        fits.push((k, f));
    }
    // Names and order: frame-0 capsules first (core's convention), then by frame.
    let mut tool_caps: Vec<ModelCapsule> = Vec::new();
    fits.sort_by_key(|(u, _)| (units[*u].frame, *u));
    for (u, f) in &fits {
        let unit = &units[*u];
        for (k, c) in f.capsules.iter().enumerate() {
            let name = if k == 0 {
                unit.name.clone()
            } else {
                format!("{}_{}", unit.name, k + 1)
            };
            let mc = ModelCapsule {
                name,
                frame: unit.frame,
                link: unit.links.join(", "),
                stored: *c,
            };
            if unit.part == "tool" {
                tool_caps.push(mc)
            } else {
                model.capsules.push(mc)
            }
        }
    }
    if !tool_caps.is_empty() {
        model.tool = Some((opts.tool_name.clone(), tool_caps));
    }
    if std::env::var_os("URPLAN_FIT_DEBUG").is_some() {
        eprintln!(
            "capsules fitted at {:.2} s",
            prep.t0.elapsed().as_secs_f64()
        );
    }
    let (pairs, _) = choose_pairs(&prep.chain, &model, opts.pair_samples);
    model.ignore_pairs = pairs;
    let mut report = measure_model(&model, &prep)?;
    for (k, who) in covered {
        report.units[k].covered_by = Some(who);
    }
    if report.max_outside_m > 0.0 {
        return Err(Error::Fit {
            message: format!(
                "a point lies {:.3e} m outside the capsules (a bug in the fit)",
                report.max_outside_m
            ),
        });
    }
    Ok((model, report))
}

/// The ignored pairs by name, and their counts.
pub fn choose_pairs(
    chain: &Chain,
    model: &Model,
    samples: usize,
) -> (Vec<[String; 2]>, PairsReport) {
    let placed = model.placed();
    let names: Vec<&String> = model
        .capsules
        .iter()
        .chain(model.tool.iter().flat_map(|t| t.1.iter()))
        .map(|c| &c.name)
        .collect();
    let ig = ignored_pairs(chain, &placed, samples);
    let n = placed.len();
    let count = |w: Ignored| ig.iter().filter(|x| x.2 == w).count();
    let report = PairsReport {
        total: n * (n - 1) / 2,
        kept: n * (n - 1) / 2 - ig.len(),
        ignored_same_body: count(Ignored::SameBody),
        ignored_adjacent: count(Ignored::Adjacent),
        ignored_always_in_contact: count(Ignored::AlwaysInContact),
        ignored_other: 0,
        samples,
    };
    (
        ig.iter()
            .map(|&(i, j, _)| [names[i].clone(), names[j].clone()])
            .collect(),
        report,
    )
}

fn joint_limits(opts: &FitOptions, urdf: &Urdf, chain: &Chain) -> Result<(Limits, String), Error> {
    let yaml = match &opts.joint_limits {
        Some(p) => Some((p, crate::limits::read_yaml(p)?)),
        None => None,
    };
    let mut velocity = [0.0; DOF];
    let mut acceleration = [opts
        .acceleration
        .unwrap_or(crate::limits::DEFAULT_ACCELERATION); DOF];
    for (i, &k) in chain.joints.iter().enumerate() {
        let j = &urdf.joints[k];
        let from_yaml = yaml.as_ref().and_then(|(_, m)| m.get(&j.name));
        if let Some((p, _)) = &yaml
            && from_yaml.is_none()
        {
            return Err(Error::Limits {
                path: (*p).clone(),
                message: format!("joint_limits has no entry for arm joint '{}'", j.name),
            });
        }
        velocity[i] = match from_yaml
            .and_then(|e| e.velocity)
            .or(j.limit.and_then(|l| l.velocity))
        {
            Some(v) if v > 0.0 => v,
            _ => {
                return Err(Error::Link {
                    link: j.child.clone(),
                    at: j.at,
                    message: format!(
                        "joint '{}' has no velocity limit (URDF <limit velocity> or --joint-limits)",
                        j.name
                    ),
                });
            }
        };
        if opts.acceleration.is_none()
            && let Some(a) = from_yaml.and_then(|e| e.acceleration)
        {
            acceleration[i] = a;
        }
    }
    let note = format!(
        "position: the URDF's <limit lower upper>{}; velocity: {}; acceleration: {} (UR publishes none; see urplan_model::limits::DEFAULT_ACCELERATION)",
        match opts.continuous_limit {
            Some(c) => format!(", continuous joints +-{c} rad"),
            None => String::new(),
        },
        match &yaml {
            Some((p, _)) => format!(
                "{} (max_velocity)",
                p.file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default()
            ),
            None => "the URDF's <limit velocity>".into(),
        },
        match opts.acceleration {
            Some(a) => format!("{a} rad/s^2 as given"),
            None => format!(
                "{} rad/s^2 on every joint",
                crate::limits::DEFAULT_ACCELERATION
            ),
        }
    );
    Ok((
        Limits {
            position: chain.position_limits,
            velocity,
            acceleration,
        },
        note,
    ))
}

/// Points on a capsule's surface about `spacing` apart.
fn capsule_surface(c: &Capsule, spacing: f64, out: &mut Vec<Point3<f64>>) {
    let axis = c.q - c.p;
    let len = axis.norm();
    let d = if len > 1e-12 {
        axis / len
    } else {
        Vector3::z()
    };
    let a = if d.x.abs() < 0.6 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = d.cross(&a).normalize();
    let e2 = d.cross(&e1);
    let r = c.radius;
    let nring = ((std::f64::consts::TAU * r / spacing).ceil() as usize).max(8);
    let nlen = (len / spacing).ceil() as usize;
    for i in 0..=nlen {
        let s = if nlen == 0 {
            0.0
        } else {
            i as f64 / nlen as f64
        };
        for k in 0..nring {
            let ang = std::f64::consts::TAU * k as f64 / nring as f64;
            out.push(c.p + d * (len * s) + (e1 * ang.cos() + e2 * ang.sin()) * r);
        }
    }
    // Hemispheres: a Fibonacci lattice on the sphere, each half at its end.
    let nsph = ((4.0 * std::f64::consts::PI * r * r) / (spacing * spacing)).ceil() as usize;
    let nsph = nsph.max(16);
    let ga = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for k in 0..nsph {
        let z = 1.0 - 2.0 * (k as f64 + 0.5) / nsph as f64;
        let rr = (1.0 - z * z).sqrt();
        let ang = ga * k as f64;
        let v = d * z + (e1 * ang.cos() + e2 * ang.sin()) * rr;
        let end = if z >= 0.0 { c.q } else { c.p };
        out.push(end + v * r);
    }
}

fn trimesh(tris: &[Triangle]) -> Option<parry3d_f64::shape::TriMesh> {
    use parry3d_f64::math::Vector;
    let verts: Vec<Vector> = tris
        .iter()
        .flat_map(|t| t.iter().map(|v| Vector::new(v.x, v.y, v.z)))
        .collect();
    let idx: Vec<[u32; 3]> = (0..tris.len() as u32)
        .map(|k| [3 * k, 3 * k + 1, 3 * k + 2])
        .collect();
    parry3d_f64::shape::TriMesh::new(verts, idx).ok()
}

/// Measures a model against the geometry it stands for: every unit's
/// outside distance and volume ratio, every link's over-coverage, the
/// pairs (classified by the policy), and core's sweep radii.
///
/// A link on frame k counts as held by the capsules on frame k, by the
/// capsules of frame k − 1 that lie on joint k's axis (z of frame k − 1)
/// and by those of frame k + 1 on joint k + 1's axis (z of frame k): those
/// hold it at every angle of that joint if they hold it at one (today's
/// hand-fitted UR3 model covers the wrist 1 and wrist 2 links so). The
/// fitted models put every link's capsules on its own frame.
pub fn measure_model(model: &Model, prep: &Prepared) -> Result<FitReport, Error> {
    let chain = &prep.chain;
    let units = &prep.units;
    let mut unit_caps: HashMap<usize, Vec<String>> = HashMap::new();
    for c in model
        .capsules
        .iter()
        .chain(model.tool.iter().flat_map(|t| t.1.iter()))
    {
        let u = units
            .iter()
            .position(|u| u.links.join(", ") == c.link)
            .or_else(|| units.iter().position(|u| u.frame == c.frame));
        if let Some(u) = u {
            unit_caps.entry(u).or_default().push(c.name.clone());
        }
    }
    let (_, policy) = choose_pairs(chain, model, prep.pair_samples());
    let n = model.placed().len();
    let mut pairs = policy;
    pairs.kept = n * (n - 1) / 2 - model.ignore_pairs.len();
    pairs.ignored_other = model.ignore_pairs.len() as isize
        - (pairs.ignored_same_body + pairs.ignored_adjacent + pairs.ignored_always_in_contact)
            as isize;
    let covered = HashMap::new();
    measure(
        model,
        chain,
        units,
        &unit_caps,
        &covered,
        prep.fk.clone(),
        pairs,
        prep.t0,
    )
}

#[allow(clippy::too_many_arguments)]
fn measure(
    model: &Model,
    chain: &Chain,
    units: &[Unit],
    unit_caps: &HashMap<usize, Vec<String>>,
    covered: &HashMap<usize, String>,
    fk: FkReport,
    pairs: PairsReport,
    t0: Instant,
) -> Result<FitReport, Error> {
    use parry3d_f64::query::PointQuery;
    let all: Vec<&ModelCapsule> = model
        .capsules
        .iter()
        .chain(model.tool.iter().flat_map(|t| t.1.iter()))
        .collect();
    let dh0 = chain.dh.frames(&[0.0; DOF]);
    let own_caps = |frame: usize| -> Vec<Capsule> {
        all.iter()
            .filter(|c| c.frame == frame)
            .map(|c| c.stored.as_f32())
            .collect()
    };
    let body_caps = |frame: usize| -> Vec<Capsule> {
        let mut v = own_caps(frame);
        let on_z = |p: &Point3<f64>| p.x.abs() < 1e-9 && p.y.abs() < 1e-9;
        if frame > 0 {
            // Frame k-1's capsules on joint k's axis (z of frame k-1), in frame k.
            let to_k = dh0[frame].inverse() * dh0[frame - 1];
            for c in all.iter().filter(|c| c.frame == frame - 1) {
                let f = c.stored.as_f32();
                if on_z(&f.p) && on_z(&f.q) {
                    v.push(Capsule {
                        p: to_k * f.p,
                        q: to_k * f.q,
                        radius: f.radius,
                    });
                }
            }
        }
        if frame < DOF {
            // Frame k+1's capsules on joint k+1's axis (z of frame k), in frame k.
            let to_k = dh0[frame].inverse() * dh0[frame + 1];
            for c in all.iter().filter(|c| c.frame == frame + 1) {
                let f = c.stored.as_f32();
                let (p, q) = (to_k * f.p, to_k * f.q);
                if on_z(&p) && on_z(&q) {
                    v.push(Capsule {
                        p,
                        q,
                        radius: f.radius,
                    });
                }
            }
        }
        v
    };
    let by_name: HashMap<&str, Capsule> = all
        .iter()
        .map(|c| (c.name.as_str(), c.stored.as_f32()))
        .collect();
    let debug = std::env::var_os("URPLAN_FIT_DEBUG").is_some();
    if debug {
        eprintln!("measure starts at {:.2} s", t0.elapsed().as_secs_f64());
    }
    let mut reports = Vec::new();
    let mut worst = f64::NEG_INFINITY;
    for (k, u) in units.iter().enumerate() {
        let caps = body_caps(u.frame);
        let (out, n) = outside(&caps, &u.tris, 0.001);
        worst = worst.max(out);
        let names = unit_caps.get(&k).cloned().unwrap_or_default();
        let own: Vec<Capsule> = names
            .iter()
            .filter_map(|n| by_name.get(n.as_str()).copied())
            .collect();
        let pts: Vec<Point3<f64>> = u.tris.iter().flat_map(|t| t.iter().copied()).collect();
        let hv = hull_volume(&pts);
        let cv = union_volume(&own, 200_000);
        reports.push(UnitReport {
            name: u.name.clone(),
            part: u.part,
            frame: u.frame,
            links: u.links.clone(),
            triangles: u.tris.len(),
            capsules: names,
            covered_by: covered.get(&k).cloned(),
            max_outside_m: out,
            outside_samples: n,
            hull_volume_m3: hv,
            capsule_volume_m3: cv,
            volume_ratio: if hv > 0.0 { cv / hv } else { f64::INFINITY },
        });
    }
    if debug {
        eprintln!(
            "outside and volumes done at {:.2} s",
            t0.elapsed().as_secs_f64()
        );
    }
    // Over-coverage: the body's union surface, to the nearest link geometry.
    let mut coverage = Vec::new();
    for frame in 0..=DOF {
        let caps = own_caps(frame);
        let links: Vec<(&String, &Vec<Triangle>)> = units
            .iter()
            .filter(|u| u.frame == frame)
            .flat_map(|u| u.per_link.iter().map(|(n, t)| (n, t)))
            .collect();
        if caps.is_empty() || links.is_empty() {
            continue;
        }
        let meshes: Vec<Option<parry3d_f64::shape::TriMesh>> =
            links.iter().map(|(_, t)| trimesh(t)).collect();
        let mut acc: Vec<(f64, f64, usize)> = vec![(0.0, 0.0, 0); links.len()];
        let mut pts = Vec::new();
        for (i, c) in caps.iter().enumerate() {
            pts.clear();
            let area = std::f64::consts::TAU * c.radius * (c.q - c.p).norm()
                + 4.0 * std::f64::consts::PI * c.radius * c.radius;
            capsule_surface(c, (area / 6000.0).sqrt().max(2e-4), &mut pts);
            for x in &pts {
                if caps
                    .iter()
                    .enumerate()
                    .any(|(j, o)| j != i && o.signed_distance(x) < -1e-9)
                {
                    continue;
                }
                let v = parry3d_f64::math::Vector::new(x.x, x.y, x.z);
                let mut best = (f64::INFINITY, usize::MAX);
                for (l, m) in meshes.iter().enumerate() {
                    if let Some(m) = m {
                        let d = m.distance_to_local_point(v, false);
                        if d < best.0 {
                            best = (d, l);
                        }
                    }
                }
                if best.1 != usize::MAX {
                    let a = &mut acc[best.1];
                    a.0 = a.0.max(best.0);
                    a.1 += best.0;
                    a.2 += 1;
                }
            }
        }
        for ((name, _), (mx, sum, n)) in links.iter().zip(acc) {
            coverage.push(Coverage {
                link: (*name).clone(),
                frame,
                max_m: mx,
                mean_m: if n > 0 { sum / n as f64 } else { 0.0 },
                samples: n,
            });
        }
    }
    if debug {
        eprintln!("over-coverage done at {:.2} s", t0.elapsed().as_secs_f64());
    }
    let dh = chain.dh.to_core().map_err(|e| Error::Fit {
        message: e.to_string(),
    })?;
    let specs = model.core_specs();
    let by_frame = urplan_core::collision::sweep_radii_by_frame(&dh, &specs, None);
    let radii = urplan_core::collision::sweep_radii(&dh, &specs, None);
    let tool_n = model.tool.as_ref().map_or(0, |t| t.1.len());
    Ok(FitReport {
        model: model.id.clone(),
        tip: chain.tip.clone(),
        fk,
        arm_capsules: model.capsules.len(),
        tool_capsules: tool_n,
        units: reports,
        over_coverage: coverage,
        max_outside_m: worst,
        pairs,
        sweep_radii: radii,
        sweep_radii_by_frame: by_frame,
        seconds: t0.elapsed().as_secs_f64(),
    })
}
