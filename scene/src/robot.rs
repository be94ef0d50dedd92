//! The robot file: an arm's model (`core/data/ur3-capsules.json`, and the
//! built-in models `core/data/models/<id>.json` that `urplan-model` fits).
//!
//! ```json
//! { "robot": "UR3 (CB3)",                display name
//!   "model": "ur3",                      (optional) id, what --robot names
//!   "dh": {"d": [6 numbers], "a": [6 numbers], "alpha": [6 numbers]},   m, m, rad
//!   "joints": ["shoulder_pan_joint", ...],   (optional) the URDF's 6 arm joints
//!   "limits": {"position": [[lo, hi] x 6], "velocity": [6], "acceleration": [6]},
//!                                        (optional) rad, rad/s, rad/s^2
//!   "mount": {"position": [x, y, z], "rotation": [[r11, r12, r13], [..], [..]]},
//!                                        (optional) DH frame 0 in the URDF's root frame
//!   "capsules": [{"name": "base", "frame": 0, "link": "base_link",
//!                 "p": [x, y, z], "q": [x, y, z], "radius": r}, ...],   link optional
//!   "tool": {"name": "robotiq_2f85", "capsules": [... every one on frame 6]},  (optional)
//!   "ignore_pairs": [["base", "shoulder"], ...],
//!   ... }                                  other keys are documentation, ignored
//! ```
//!
//! `frame` is the standard DH frame (0 = robot base, 6 = flange) the
//! segment `p`–`q` is given in, metres; `ignore_pairs` names capsule pairs
//! (arm or tool) never checked for self-collision. The optional keys came
//! with the fitted models; a file without them (today's UR3 file) reads as
//! before, with `None` for each.

use serde::Deserialize;

use crate::Error;
use crate::num::{number, rotation, vector};

/// The DH parameters a capsule model was fitted with.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhFile {
    /// Link offsets `d_i`, metres.
    #[serde(deserialize_with = "vector")]
    pub d: [f32; 6],
    /// Link lengths `a_i`, metres.
    #[serde(deserialize_with = "vector")]
    pub a: [f32; 6],
    /// Link twists `α_i`, radians.
    #[serde(deserialize_with = "vector")]
    pub alpha: [f32; 6],
}

/// One capsule of the arm, fixed to a DH frame.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CapsuleFile {
    /// Name used in clearance reports and in `ignore_pairs`.
    pub name: String,
    /// DH frame the segment is given in, 0 (base) to 6 (flange).
    pub frame: u8,
    /// One end of the segment in that frame, metres.
    #[serde(deserialize_with = "vector")]
    pub p: [f32; 3],
    /// The other end, metres.
    #[serde(deserialize_with = "vector")]
    pub q: [f32; 3],
    /// Radius, metres (`>= 0`).
    #[serde(deserialize_with = "number")]
    pub radius: f32,
    /// The URDF link(s) it was fitted to (documentation; optional).
    #[serde(default)]
    pub link: Option<String>,
}

/// Joint limits of a model.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsFile {
    /// `[lower, upper]` per joint, radians; `lower < upper`.
    #[serde(deserialize_with = "ranges")]
    pub position: [[f32; 2]; 6],
    /// Per joint, rad/s, `> 0`.
    #[serde(deserialize_with = "vector")]
    pub velocity: [f32; 6],
    /// Per joint, rad/s², `> 0`.
    #[serde(deserialize_with = "vector")]
    pub acceleration: [f32; 6],
}

/// Where the robot base (DH frame 0) sits in the URDF's root frame.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountFile {
    /// Position, metres.
    #[serde(deserialize_with = "vector")]
    pub position: [f32; 3],
    /// Rotation base → root, row-major (9 numbers or 3 rows; whether it is
    /// a rotation is checked by the caller, like the scene's).
    #[serde(deserialize_with = "rotation")]
    pub rotation: [[f32; 3]; 3],
}

/// A tool on the flange: its capsules, every one on DH frame 6.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolFile {
    /// The tool's name.
    pub name: String,
    /// Its capsules.
    pub capsules: Vec<CapsuleFile>,
}

fn ranges<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[[f32; 2]; 6], D::Error> {
    use serde::de::Error as _;
    let v = crate::num::vectors::<D, 2>(d)?;
    if v.len() != 6 {
        return Err(D::Error::custom(format!(
            "expected 6 [lower, upper] pairs, got {}",
            v.len()
        )));
    }
    Ok([v[0], v[1], v[2], v[3], v[4], v[5]])
}

#[derive(Deserialize)]
struct Raw {
    robot: String,
    #[serde(default)]
    model: Option<String>,
    dh: DhFile,
    #[serde(default)]
    joints: Option<[String; 6]>,
    #[serde(default)]
    limits: Option<LimitsFile>,
    #[serde(default)]
    mount: Option<MountFile>,
    capsules: Vec<CapsuleFile>,
    #[serde(default)]
    tool: Option<ToolFile>,
    ignore_pairs: Vec<[String; 2]>,
}

/// A robot file, parsed and checked.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotFile {
    /// The robot's name.
    pub robot: String,
    /// The DH parameters the capsules were fitted with.
    pub dh: DhFile,
    /// The model's id (`"model"`), if the file has one.
    pub model: Option<String>,
    /// The URDF's arm joint names, base first.
    pub joints: Option<[String; 6]>,
    /// Joint limits.
    pub limits: Option<LimitsFile>,
    /// DH frame 0 in the URDF's root frame.
    pub mount: Option<MountFile>,
    /// The capsules, in file order.
    pub capsules: Vec<CapsuleFile>,
    /// The tool on the flange.
    pub tool: Option<ToolFile>,
    /// Pairs never checked for self-collision, as indices into `capsules`
    /// followed by the tool's capsules (arm capsule count + k for the
    /// tool's k-th), in file order.
    pub ignore_pairs: Vec<(usize, usize)>,
}

impl RobotFile {
    /// Parses and checks the text of a robot file: capsule names are unique
    /// and non-empty, frames are 0..=6, radii `>= 0`, and every ignored pair
    /// names two different capsules of the file.
    pub fn parse(text: &str) -> Result<Self, Error> {
        let raw: Raw = crate::from_json(text)?;
        let tool_caps: &[CapsuleFile] = raw.tool.as_ref().map_or(&[], |t| &t.capsules);
        let all: Vec<(String, &CapsuleFile)> = raw
            .capsules
            .iter()
            .enumerate()
            .map(|(i, c)| (format!("capsules[{i}]"), c))
            .chain(
                tool_caps
                    .iter()
                    .enumerate()
                    .map(|(i, c)| (format!("tool.capsules[{i}]"), c)),
            )
            .collect();
        for (i, (at, c)) in all.iter().enumerate() {
            if c.name.is_empty() {
                return Err(Error::field(format!("{at}.name"), "empty"));
            }
            if all[..i].iter().any(|o| o.1.name == c.name) {
                return Err(Error::field(
                    format!("{at}.name"),
                    format!("'{}' is used twice", c.name),
                ));
            }
            if c.frame > 6 {
                return Err(Error::field(
                    format!("{at}.frame"),
                    format!("{} is not a DH frame 0..=6", c.frame),
                ));
            }
            if at.starts_with("tool") && c.frame != 6 {
                return Err(Error::field(
                    format!("{at}.frame"),
                    format!("{}: a tool's capsules are on the flange, frame 6", c.frame),
                ));
            }
            if c.radius < 0.0 {
                return Err(Error::field(
                    format!("{at}.radius"),
                    format!("{} m is negative", c.radius),
                ));
            }
        }
        if let Some(l) = &raw.limits {
            for (j, r) in l.position.iter().enumerate() {
                if r[0] >= r[1] {
                    return Err(Error::field(
                        format!("limits.position[{j}]"),
                        format!("lower {} is not below upper {}", r[0], r[1]),
                    ));
                }
            }
            for (field, v) in [("velocity", &l.velocity), ("acceleration", &l.acceleration)] {
                if let Some(j) = v.iter().position(|&x| x <= 0.0) {
                    return Err(Error::field(
                        format!("limits.{field}[{j}]"),
                        format!("{} is not positive", v[j]),
                    ));
                }
            }
        }
        let mut ignore_pairs = Vec::with_capacity(raw.ignore_pairs.len());
        for (n, pair) in raw.ignore_pairs.iter().enumerate() {
            let mut idx = [0; 2];
            for (k, name) in pair.iter().enumerate() {
                idx[k] = all.iter().position(|c| c.1.name == *name).ok_or_else(|| {
                    Error::field(
                        format!("ignore_pairs[{n}][{k}]"),
                        format!("no capsule named '{name}'"),
                    )
                })?;
            }
            if idx[0] == idx[1] {
                return Err(Error::field(
                    format!("ignore_pairs[{n}]"),
                    format!("pairs '{}' with itself", pair[0]),
                ));
            }
            ignore_pairs.push((idx[0], idx[1]));
        }
        Ok(RobotFile {
            robot: raw.robot,
            model: raw.model,
            dh: raw.dh,
            joints: raw.joints,
            limits: raw.limits,
            mount: raw.mount,
            capsules: raw.capsules,
            tool: raw.tool,
            ignore_pairs,
        })
    }

    /// Reads (at most [`MAX_FILE_BYTES`](crate::MAX_FILE_BYTES)), parses and checks a robot file.
    pub fn read(path: &std::path::Path) -> Result<Self, Error> {
        Self::parse(&crate::read_text(path)?)
    }

    /// Number of capsule pairs (arm and tool) checked for self-collision:
    /// every pair except the ignored ones (an ignored pair listed twice counts once).
    pub fn checked_pair_count(&self) -> usize {
        let n = self.capsules.len() + self.tool.as_ref().map_or(0, |t| t.capsules.len());
        let mut ignored: Vec<(usize, usize)> = self
            .ignore_pairs
            .iter()
            .map(|&(i, j)| (i.min(j), i.max(j)))
            .collect();
        ignored.sort_unstable();
        ignored.dedup();
        n * (n - 1) / 2 - ignored.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = r#"{"robot":"r","dh":{"d":[0,0,0,0,0,0],"a":[0,0,0,0,0,0],"alpha":[0,0,0,0,0,0]},
        "capsules":[{"name":"a","frame":0,"p":[0,0,0],"q":[0,0,1],"radius":0.1},
                    {"name":"b","frame":1,"p":[0,0,0],"q":[0,0,1],"radius":0.1},
                    {"name":"c","frame":2,"p":[0,0,0],"q":[0,0,1],"radius":0.1}],
        "ignore_pairs":[["a","b"],["c","b"]], "note":"ignored"}"#;

    #[test]
    fn small_file_parses() {
        let r = RobotFile::parse(SMALL).unwrap();
        assert_eq!(r.ignore_pairs, [(0, 1), (2, 1)]);
        assert_eq!(r.checked_pair_count(), 1);
    }

    #[test]
    fn bad_input_names_the_field() {
        let cases: &[(&str, &str)] = &[
            (
                &SMALL.replace("[\"c\",\"b\"]", "[\"c\",\"x\"]"),
                "ignore_pairs[1][1]: no capsule named 'x'",
            ),
            (
                &SMALL.replace("[\"c\",\"b\"]", "[\"c\",\"c\"]"),
                "ignore_pairs[1]: pairs 'c' with itself",
            ),
            (
                &SMALL.replace("\"frame\":2", "\"frame\":7"),
                "capsules[2].frame: 7 is not a DH frame 0..=6",
            ),
            (
                &SMALL.replace("\"name\":\"c\"", "\"name\":\"a\""),
                "capsules[2].name: 'a' is used twice",
            ),
            (
                &SMALL.replace("\"radius\":0.1}]", "\"radius\":-0.1}]"),
                "capsules[2].radius: -0.1 m is negative",
            ),
            (
                &SMALL.replace("\"alpha\":[0,0,0,0,0,0]", "\"alpha\":[0,0,0]"),
                "dh.alpha: expected 6 numbers, got 3",
            ),
        ];
        for (text, want) in cases {
            let e = RobotFile::parse(text).unwrap_err().to_string();
            assert!(e.starts_with(want), "{e:?} does not start with {want:?}");
        }
    }

    const FULL: &str = r#"{"robot":"R","model":"r","dh":{"d":[0,0,0,0,0,0],"a":[0,0,0,0,0,0],"alpha":[0,0,0,0,0,0]},
        "joints":["j1","j2","j3","j4","j5","j6"],
        "limits":{"position":[[-1,1],[-1,1],[-1,1],[-1,1],[-1,1],[-1,1]],"velocity":[1,1,1,1,1,1],"acceleration":[5,5,5,5,5,5]},
        "mount":{"position":[0,0,0.9],"rotation":[[0,-1,0],[1,0,0],[0,0,1]]},
        "capsules":[{"name":"a","frame":0,"link":"base","p":[0,0,0],"q":[0,0,1],"radius":0.1},
                    {"name":"b","frame":6,"p":[0,0,0],"q":[0,0,1],"radius":0.1}],
        "tool":{"name":"g","capsules":[{"name":"t","frame":6,"link":"finger","p":[0,0,0],"q":[0,0,0.1],"radius":0.01}]},
        "ignore_pairs":[["b","t"]]}"#;

    #[test]
    fn the_new_fields_parse() {
        let r = RobotFile::parse(FULL).unwrap();
        assert_eq!(r.model.as_deref(), Some("r"));
        assert_eq!(r.limits.as_ref().unwrap().acceleration, [5.0; 6]);
        assert_eq!(r.mount.as_ref().unwrap().rotation[0], [0.0, -1.0, 0.0]);
        assert_eq!(r.capsules[0].link.as_deref(), Some("base"));
        assert_eq!(r.tool.as_ref().unwrap().capsules.len(), 1);
        // Tool capsules follow the arm's in the pair indices.
        assert_eq!(r.ignore_pairs, [(1, 2)]);
        assert_eq!(r.checked_pair_count(), 2);
        let cases: &[(&str, &str)] = &[
            (
                "\"frame\":6,\"link\":\"finger\"",
                "\"frame\":5,\"link\":\"finger\"",
            ),
            ("[[-1,1],[-1,1],[-1,1]", "[[-1,1],[1,1],[-1,1]"),
            ("\"velocity\":[1,1,1", "\"velocity\":[1,0,1"),
            ("\"name\":\"t\"", "\"name\":\"a\""),
        ];
        let want = [
            "tool.capsules[0].frame: 5: a tool's capsules are on the flange, frame 6",
            "limits.position[1]: lower 1 is not below upper 1",
            "limits.velocity[1]: 0 is not positive",
            "tool.capsules[0].name: 'a' is used twice",
        ];
        for ((from, to), want) in cases.iter().zip(want) {
            let e = RobotFile::parse(&FULL.replace(from, to))
                .unwrap_err()
                .to_string();
            assert_eq!(e, want);
        }
    }

    #[test]
    fn the_ur3_file_parses() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../core/data/ur3-capsules.json");
        let r = RobotFile::read(&path).unwrap();
        assert_eq!(r.capsules.len(), 10);
        assert!(r.checked_pair_count() > 0);
    }
}
