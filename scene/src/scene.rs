//! The scene file: a planning problem for the UR3 in a world of boxes,
//! capsules, cylinders and spheres.
//!
//! ```json
//! { "name": "exp1",                       (optional; the caller picks a default)
//!   "description": "...",                 (optional)
//!   "robot_base": [x, y, z],              robot base (DH frame 0) in the world, m
//!   "robot_base_rotation": [r11, .., r33],   (optional, default identity) base → world, row-major
//!   "margin": m,                          safety margin, m (>= 0)
//!   "boxes": [{"name": "...", "min": [x, y, z], "max": [x, y, z]},          axis-aligned
//!             {"name": "...", "center": [x, y, z], "size": [sx, sy, sz],    oriented: full edge
//!              "rotation": [r11, .., r33]}, ...],                           lengths; box → world
//!   "capsules": [{"name": "...", "p": [x, y, z], "q": [x, y, z], "radius": r}, ...],  (optional)
//!   "cylinders": [{"name": "...", "center": [x, y, z], "height": h, "radius": r,       (optional)
//!                  "rotation": [r11, .., r33]}, ...],   (optional, default identity) solid;
//!                                                        its axis is its local z (MoveIt's)
//!   "spheres": [{"name": "...", "center": [x, y, z], "radius": r}, ...],              (optional)
//!   "start_q": [q1, .., q6],              rad
//!   "goal_q": [q1, .., q6],               (optional) a goal configuration, rad
//!   "goal_position": [x, y, z],           flange, world frame, m   } optional when
//!   "goal_rotation": [[r11, r12, r13], [..], [..]],   row-major    } goal_q is given
//!   "goal_q_candidates": [[q1, .., q6], ...],          (optional)
//!   "notes": {...} }                      (optional, kept as is)
//! ```
//!
//! Rotations (`rotation`, `robot_base_rotation`) may be written as 9
//! numbers, row-major, or as 3 rows of 3; `goal_rotation` as 3 rows. A box
//! has either `min` and `max` or `center`, `size` and `rotation`. A
//! cylinder is solid: the points within `radius` of its axis and within
//! `height / 2` of its centre along it; its axis is the third column of
//! `rotation` (cylinder → world), vertical by default. The obstacles enter
//! the scene in the order boxes, capsules, cylinders, spheres; their
//! capacity counts all four kinds together (the caller's).
//!
//! World frame: z up, the floor plane at z = 0, metres. Any other key is an
//! error (a misspelt optional key would otherwise be silently ignored).
//!
//! To add a field: add it to [`SceneFile`] (with `#[serde(default)]` if it
//! is optional, and a `deserialize_with` from `num` for numbers), check its
//! values in [`SceneFile::validate`], and document it in the block above.

use serde::Deserialize;

use crate::Error;
use crate::num::{number, opt_matrix3, opt_rotation, opt_vector, rotation, vector, vectors};

/// A box obstacle, world frame, metres: axis-aligned (`min`, `max`) or
/// oriented (`center`, `size`, `rotation`); [`BoxFile::shape`] says which.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxFile {
    /// The obstacle's name, used in clearance reports.
    pub name: String,
    /// Minimum corner (x, y, z), metres (axis-aligned boxes).
    #[serde(default, deserialize_with = "opt_vector")]
    pub min: Option<[f32; 3]>,
    /// Maximum corner (x, y, z), metres; `>= min` on every axis (axis-aligned boxes).
    #[serde(default, deserialize_with = "opt_vector")]
    pub max: Option<[f32; 3]>,
    /// Centre (x, y, z), metres (oriented boxes).
    #[serde(default, deserialize_with = "opt_vector")]
    pub center: Option<[f32; 3]>,
    /// Full edge lengths along the box's own axes, metres, `>= 0` (oriented boxes).
    #[serde(default, deserialize_with = "opt_vector")]
    pub size: Option<[f32; 3]>,
    /// Rotation box → world, row-major (oriented boxes; not checked here for
    /// being a rotation: see the crate docs).
    #[serde(default, deserialize_with = "opt_rotation")]
    pub rotation: Option<[[f32; 3]; 3]>,
}

/// The two kinds of box a [`BoxFile`] describes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BoxShape {
    /// Axis-aligned, by its corners.
    Aligned {
        /// Minimum corner, metres.
        min: [f32; 3],
        /// Maximum corner, metres.
        max: [f32; 3],
    },
    /// Oriented, by its centre, full edge lengths and rotation box → world (row-major).
    Oriented {
        /// Centre, metres.
        center: [f32; 3],
        /// Full edge lengths, metres.
        size: [f32; 3],
        /// Rotation box → world, row-major.
        rotation: [[f32; 3]; 3],
    },
}

impl BoxFile {
    /// The box's kind and its numbers; an error naming the fields when they
    /// mix the two kinds or miss one (field paths relative to the box).
    pub fn shape(&self) -> Result<BoxShape, String> {
        match (self.min, self.max, self.center, self.size, self.rotation) {
            (Some(min), Some(max), None, None, None) => Ok(BoxShape::Aligned { min, max }),
            (None, None, Some(center), Some(size), Some(rotation)) => Ok(BoxShape::Oriented {
                center,
                size,
                rotation,
            }),
            _ => Err("expected either `min` and `max`, or `center`, `size` and `rotation`".into()),
        }
    }
}

/// A capsule obstacle (a post, pipe or cable bundle): every point within
/// `radius` of the segment `p`–`q`, world frame, metres.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CapsuleObstacleFile {
    /// The obstacle's name, used in clearance reports.
    pub name: String,
    /// One end of the axis, metres.
    #[serde(deserialize_with = "vector")]
    pub p: [f32; 3],
    /// The other end of the axis, metres.
    #[serde(deserialize_with = "vector")]
    pub q: [f32; 3],
    /// Radius, metres (`>= 0`).
    #[serde(deserialize_with = "number")]
    pub radius: f32,
}

/// A solid cylinder obstacle (a can, a post, a pipe with flat ends), world
/// frame, metres: the points within `radius` of its axis and within
/// `height / 2` of `center` along it.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderFile {
    /// The obstacle's name, used in clearance reports.
    pub name: String,
    /// Centre, metres.
    #[serde(deserialize_with = "vector")]
    pub center: [f32; 3],
    /// Length along the axis, metres (`>= 0`).
    #[serde(deserialize_with = "number")]
    pub height: f32,
    /// Radius, metres (`>= 0`).
    #[serde(deserialize_with = "number")]
    pub radius: f32,
    /// Rotation cylinder → world, row-major; the axis is its third column
    /// (default identity: a vertical axis; not checked here for being a
    /// rotation: see the crate docs).
    #[serde(default = "identity", deserialize_with = "rotation")]
    pub rotation: [[f32; 3]; 3],
}

/// A ball obstacle, world frame, metres.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereFile {
    /// The obstacle's name, used in clearance reports.
    pub name: String,
    /// Centre, metres.
    #[serde(deserialize_with = "vector")]
    pub center: [f32; 3],
    /// Radius, metres (`>= 0`).
    #[serde(deserialize_with = "number")]
    pub radius: f32,
}

/// The identity rotation, the default of `robot_base_rotation`.
pub const IDENTITY: [[f32; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn identity() -> [[f32; 3]; 3] {
    IDENTITY
}

/// A scene file, parsed and checked (see the module docs for the format).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// The scene's name, if the file gives one.
    #[serde(default)]
    pub name: Option<String>,
    /// A description for people, if any.
    #[serde(default)]
    pub description: Option<String>,
    /// Position of the robot base (DH frame 0) in the world, metres.
    #[serde(deserialize_with = "vector")]
    pub robot_base: [f32; 3],
    /// Rotation of the robot base, base → world, row-major (default
    /// identity; not checked here for being a rotation: see the crate docs).
    #[serde(default = "identity", deserialize_with = "rotation")]
    pub robot_base_rotation: [[f32; 3]; 3],
    /// Safety margin subtracted from every distance, metres (`>= 0`).
    #[serde(deserialize_with = "number")]
    pub margin: f32,
    /// The box obstacles, in file order.
    pub boxes: Vec<BoxFile>,
    /// The capsule obstacles, in file order (after the boxes in the scene).
    #[serde(default)]
    pub capsules: Vec<CapsuleObstacleFile>,
    /// The cylinder obstacles, in file order (after the capsules in the scene).
    #[serde(default)]
    pub cylinders: Vec<CylinderFile>,
    /// The sphere obstacles, in file order (after the cylinders in the scene).
    #[serde(default)]
    pub spheres: Vec<SphereFile>,
    /// Start joint configuration, radians.
    #[serde(deserialize_with = "vector")]
    pub start_q: [f32; 6],
    /// A goal configuration, radians (optional; replaces the goal pose).
    #[serde(default, deserialize_with = "opt_vector")]
    pub goal_q: Option<[f32; 6]>,
    /// Goal flange position in the world frame, metres (required without `goal_q`).
    #[serde(default, deserialize_with = "opt_vector")]
    pub goal_position: Option<[f32; 3]>,
    /// Goal flange rotation in the world frame, row-major (required without
    /// `goal_q`; not checked here for being a rotation: see the crate docs).
    #[serde(default, deserialize_with = "opt_matrix3")]
    pub goal_rotation: Option<[[f32; 3]; 3]>,
    /// Goal configurations listed by the scene's author (may be empty), radians.
    #[serde(default, deserialize_with = "vectors")]
    pub goal_q_candidates: Vec<[f32; 6]>,
    /// The file's `notes` object, kept as is.
    #[serde(default)]
    pub notes: Option<serde_json::Value>,
}

impl SceneFile {
    /// Parses and checks the text of a scene file.
    pub fn parse(text: &str) -> Result<Self, Error> {
        let s: SceneFile = crate::from_json(text)?;
        s.validate()?;
        Ok(s)
    }

    /// Reads (at most [`MAX_FILE_BYTES`](crate::MAX_FILE_BYTES)), parses and checks a scene file.
    pub fn read(path: &std::path::Path) -> Result<Self, Error> {
        Self::parse(&crate::read_text(path)?)
    }

    /// The checks that types alone do not make: the margin is `>= 0`; every
    /// box has a name and is either axis-aligned with `min <= max` on every
    /// axis or oriented with `size >= 0`; every capsule has a name and a
    /// radius `>= 0`; a goal pose (both `goal_position` and `goal_rotation`)
    /// or `goal_q` is given, and the pose's two fields come together.
    pub fn validate(&self) -> Result<(), Error> {
        if self.margin < 0.0 {
            return Err(Error::field(
                "margin",
                format!("{} m is negative", self.margin),
            ));
        }
        for (i, b) in self.boxes.iter().enumerate() {
            if b.name.is_empty() {
                return Err(Error::field(format!("boxes[{i}].name"), "empty"));
            }
            match b
                .shape()
                .map_err(|e| Error::field(format!("boxes[{i}]"), e))?
            {
                BoxShape::Aligned { min, max } => {
                    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                        if min[k] > max[k] {
                            return Err(Error::field(
                                format!("boxes[{i}]"),
                                format!(
                                    "min.{axis} {} > max.{axis} {} ('{}')",
                                    min[k], max[k], b.name
                                ),
                            ));
                        }
                    }
                }
                BoxShape::Oriented { size, .. } => {
                    if let Some(k) = (0..3).find(|&k| size[k] < 0.0) {
                        return Err(Error::field(
                            format!("boxes[{i}].size[{k}]"),
                            format!("{} m is negative ('{}')", size[k], b.name),
                        ));
                    }
                }
            }
        }
        for (i, c) in self.capsules.iter().enumerate() {
            if c.name.is_empty() {
                return Err(Error::field(format!("capsules[{i}].name"), "empty"));
            }
            if c.radius < 0.0 {
                return Err(Error::field(
                    format!("capsules[{i}].radius"),
                    format!("{} m is negative ('{}')", c.radius, c.name),
                ));
            }
        }
        for (i, c) in self.cylinders.iter().enumerate() {
            if c.name.is_empty() {
                return Err(Error::field(format!("cylinders[{i}].name"), "empty"));
            }
            for (field, v) in [("height", c.height), ("radius", c.radius)] {
                if v < 0.0 {
                    return Err(Error::field(
                        format!("cylinders[{i}].{field}"),
                        format!("{v} m is negative ('{}')", c.name),
                    ));
                }
            }
        }
        for (i, c) in self.spheres.iter().enumerate() {
            if c.name.is_empty() {
                return Err(Error::field(format!("spheres[{i}].name"), "empty"));
            }
            if c.radius < 0.0 {
                return Err(Error::field(
                    format!("spheres[{i}].radius"),
                    format!("{} m is negative ('{}')", c.radius, c.name),
                ));
            }
        }
        match (self.goal_position.is_some(), self.goal_rotation.is_some()) {
            (true, false) => {
                return Err(Error::field(
                    "goal_rotation",
                    "missing (goal_position is given)",
                ));
            }
            (false, true) => {
                return Err(Error::field(
                    "goal_position",
                    "missing (goal_rotation is given)",
                ));
            }
            (false, false) if self.goal_q.is_none() => {
                return Err(Error::field(
                    "",
                    "no goal: give goal_position and goal_rotation, or goal_q",
                ));
            }
            _ => {}
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"{"robot_base":[0,0,0.4],"margin":0.01,
        "boxes":[{"name":"b","min":[0.3,-0.1,0],"max":[0.4,0.1,0.5]}],
        "start_q":[0,-1.57,0,-1.57,0,0],
        "goal_position":[0.3,0,0.5],"goal_rotation":[[1,0,0],[0,1,0],[0,0,1]]}"#;

    #[test]
    fn minimal_file_parses() {
        let s = SceneFile::parse(MINIMAL).unwrap();
        assert_eq!(s.name, None);
        assert_eq!(s.margin, 0.01);
        assert_eq!(s.boxes[0].min, Some([0.3, -0.1, 0.0]));
        assert_eq!(s.goal_rotation.unwrap()[2], [0.0, 0.0, 1.0]);
        assert_eq!(s.robot_base_rotation, IDENTITY);
        assert!(s.capsules.is_empty() && s.goal_q.is_none());
        assert!(s.cylinders.is_empty() && s.spheres.is_empty());
        assert!(s.goal_q_candidates.is_empty() && s.notes.is_none());
    }

    #[test]
    fn cylinders_and_spheres_parse() {
        let text = MINIMAL.replace(
            "\"margin\"",
            r#""cylinders":[{"name":"can","center":[0.5,0,0.3],"height":0.12,"radius":0.03},
                {"name":"pipe","center":[0,0.5,0.3],"height":1,"radius":0.05,
                 "rotation":[[1,0,0],[0,0,-1],[0,1,0]]}],
               "spheres":[{"name":"ball","center":[0.2,0.2,0.9],"radius":0.1}],"margin""#,
        );
        let s = SceneFile::parse(&text).unwrap();
        assert_eq!(s.cylinders.len(), 2);
        assert_eq!(s.cylinders[0].rotation, IDENTITY);
        assert_eq!(s.cylinders[1].rotation[1], [0.0, 0.0, -1.0]);
        assert_eq!((s.cylinders[0].height, s.cylinders[0].radius), (0.12, 0.03));
        assert_eq!(s.spheres[0].center, [0.2, 0.2, 0.9]);
        assert_eq!(s.spheres[0].radius, 0.1);
    }

    #[test]
    fn numbers_round_like_the_f64_cast() {
        let text = MINIMAL.replace("0.01", "0.1234567890123456789");
        let s = SceneFile::parse(&text).unwrap();
        assert_eq!(s.margin, 0.123_456_789_012_345_68_f64 as f32);
    }

    #[test]
    fn bad_input_names_the_field() {
        let cases: &[(&str, &str)] = &[
            ("{", "not valid JSON: EOF while parsing"),
            (
                "\"x\"",
                "invalid type: string \"x\", expected struct SceneFile",
            ),
            (
                &format!("{MINIMAL} x"),
                "not valid JSON: trailing characters",
            ),
            (
                &MINIMAL.replace("\"margin\":0.01,", ""),
                "missing field `margin`",
            ),
            (
                &MINIMAL.replace("\"margin\":0.01", "\"margin\":\"x\""),
                "margin: invalid type: string \"x\", expected f64",
            ),
            (
                &MINIMAL.replace("\"margin\":0.01", "\"margin\":-1"),
                "margin: -1 m is negative",
            ),
            (
                &MINIMAL.replace("\"margin\":0.01", "\"margn\":0.01"),
                "margn: unknown field `margn`, expected one of",
            ),
            (
                &MINIMAL.replace("[0.3,-0.1,0]", "[0.3,-0.1]"),
                "boxes[0].min: expected 3 numbers, got 2",
            ),
            (
                &MINIMAL.replace("[0.3,-0.1,0]", "[0.5,-0.1,0]"),
                "boxes[0]: min.x 0.5 > max.x 0.4 ('b')",
            ),
            (
                &MINIMAL.replace("[0.3,-0.1,0]", "[0.3,1e39,0]"),
                "boxes[0].min[1]: 1000000000000000000000000000000000000000 is not a finite 32-bit number",
            ),
            (
                &MINIMAL.replace("\"name\":\"b\",", ""),
                "boxes[0]: missing field `name`",
            ),
            (
                &MINIMAL.replace("\"name\":\"b\"", "\"name\":\"\""),
                "boxes[0].name: empty",
            ),
            (
                &MINIMAL.replace("\"min\":[0.3,-0.1,0],", ""),
                "boxes[0]: expected either `min` and `max`, or `center`, `size` and `rotation`",
            ),
            (
                &MINIMAL.replace(
                    "\"min\":[0.3,-0.1,0],\"max\":[0.4,0.1,0.5]",
                    "\"center\":[0.3,0,0.2],\"size\":[0.1,-0.2,0.1],\"rotation\":[1,0,0,0,1,0,0,0,1]",
                ),
                "boxes[0].size[1]: -0.2 m is negative ('b')",
            ),
            (
                &MINIMAL.replace(
                    "\"min\":[0.3,-0.1,0],\"max\":[0.4,0.1,0.5]",
                    "\"center\":[0.3,0,0.2],\"size\":[0.1,0.2,0.1],\"rotation\":[1,0,0,0,1,0,0,0]",
                ),
                "boxes[0].rotation: expected 9 numbers (row-major) or 3 rows of 3 numbers",
            ),
            (
                &MINIMAL.replace(
                    "\"margin\"",
                    "\"robot_base_rotation\":[[1,0,0],[0,1,0],[0,0]],\"margin\"",
                ),
                "robot_base_rotation: row 2: expected 3 numbers, got 2",
            ),
            (
                &MINIMAL.replace(
                    "\"margin\"",
                    "\"capsules\":[{\"name\":\"post\",\"p\":[0,0,0],\"q\":[0,0,1],\"radius\":-0.1}],\"margin\"",
                ),
                "capsules[0].radius: -0.1 m is negative ('post')",
            ),
            (
                &MINIMAL.replace(
                    "\"margin\"",
                    "\"capsules\":[{\"name\":\"post\",\"p\":[0,0],\"q\":[0,0,1],\"radius\":0.1}],\"margin\"",
                ),
                "capsules[0].p: expected 3 numbers, got 2",
            ),
            (
                &MINIMAL.replace(
                    "\"margin\"",
                    "\"cylinders\":[{\"name\":\"can\",\"center\":[0,0,0],\"height\":-0.1,\"radius\":0.1}],\"margin\"",
                ),
                "cylinders[0].height: -0.1 m is negative ('can')",
            ),
            (
                &MINIMAL.replace(
                    "\"margin\"",
                    "\"cylinders\":[{\"name\":\"can\",\"center\":[0,0,0],\"height\":0.1,\"radius\":-0.1}],\"margin\"",
                ),
                "cylinders[0].radius: -0.1 m is negative ('can')",
            ),
            (
                &MINIMAL.replace(
                    "\"margin\"",
                    "\"cylinders\":[{\"name\":\"can\",\"center\":[0,0,0],\"height\":0.1,\"radius\":0.1,\"axis\":[0,0,1]}],\"margin\"",
                ),
                "cylinders[0].axis: unknown field `axis`",
            ),
            (
                &MINIMAL.replace(
                    "\"margin\"",
                    "\"cylinders\":[{\"name\":\"can\",\"center\":[0,0,0],\"height\":0.1,\"radius\":0.1,\"rotation\":[1,0,0]}],\"margin\"",
                ),
                "cylinders[0].rotation: expected 9 numbers (row-major) or 3 rows of 3 numbers",
            ),
            (
                &MINIMAL.replace(
                    "\"margin\"",
                    "\"spheres\":[{\"name\":\"ball\",\"center\":[0,0,0],\"radius\":-0.2}],\"margin\"",
                ),
                "spheres[0].radius: -0.2 m is negative ('ball')",
            ),
            (
                &MINIMAL.replace(
                    "\"margin\"",
                    "\"spheres\":[{\"name\":\"\",\"center\":[0,0,0],\"radius\":0.2}],\"margin\"",
                ),
                "spheres[0].name: empty",
            ),
            (
                &MINIMAL.replace(",\"goal_rotation\":[[1,0,0],[0,1,0],[0,0,1]]", ""),
                "goal_rotation: missing (goal_position is given)",
            ),
            (
                &MINIMAL.replace(
                    "\"goal_position\":[0.3,0,0.5],\"goal_rotation\":[[1,0,0],[0,1,0],[0,0,1]]",
                    "\"goal_q\":[0,0,0,0,0]",
                ),
                "goal_q: expected 6 numbers, got 5",
            ),
            (
                &MINIMAL.replace(
                    "\"goal_position\":[0.3,0,0.5],\"goal_rotation\":[[1,0,0],[0,1,0],[0,0,1]]",
                    "\"description\":\"x\"",
                ),
                "no goal: give goal_position and goal_rotation, or goal_q",
            ),
            (
                &MINIMAL.replace("[0,-1.57,0,-1.57,0,0]", "[0,-1.57,0,-1.57,0]"),
                "start_q: expected 6 numbers, got 5",
            ),
            (
                &MINIMAL.replace("[[1,0,0],[0,1,0],[0,0,1]]", "[[1,0,0],[0,1,0]]"),
                "goal_rotation: expected 3 rows of 3 numbers, got 2 rows",
            ),
            (
                &MINIMAL.replace("[[1,0,0],[0,1,0],[0,0,1]]", "[[1,0,0],[0,1,0],[0,0]]"),
                "goal_rotation[2]: expected 3 numbers, got 2",
            ),
            (
                &MINIMAL.replace("[0.3,0,0.5]", "[0.3,null,0.5]"),
                "goal_position[1]: invalid type: null, expected f64",
            ),
            (
                &MINIMAL.replace(
                    "[0,0,1]]}",
                    "[0,0,1]], \"goal_q_candidates\": [[0,0,0,0,0,0],[1]]}",
                ),
                "goal_q_candidates[1]: expected 6 numbers, got 1",
            ),
        ];
        for (text, want) in cases {
            let e = SceneFile::parse(text)
                .map(|_| panic!("{want}: parsed"))
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(want), "{e:?} does not start with {want:?}");
        }
    }

    #[test]
    fn the_built_in_files_parse() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../core/data/scenes");
        for name in ["exp1", "exp2", "exp3"] {
            let s = SceneFile::read(&dir.join(format!("{name}.json"))).unwrap();
            assert_eq!(s.name.as_deref(), Some(name));
            assert!(!s.boxes.is_empty() && !s.goal_q_candidates.is_empty());
            assert!(s.notes.is_some());
        }
    }
}
