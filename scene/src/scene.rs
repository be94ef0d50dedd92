//! The scene file: a planning problem for the UR3 in a world of boxes.
//!
//! ```json
//! { "name": "exp1",                       (optional; the caller picks a default)
//!   "description": "...",                 (optional)
//!   "robot_base": [x, y, z],              robot base (DH frame 0) in the world, m
//!   "margin": m,                          safety margin, m (>= 0)
//!   "boxes": [{"name": "...", "min": [x, y, z], "max": [x, y, z]}, ...],
//!   "start_q": [q1, .., q6],              rad
//!   "goal_position": [x, y, z],           flange, world frame, m
//!   "goal_rotation": [[r11, r12, r13], [..], [..]],   flange, world frame, row-major
//!   "goal_q_candidates": [[q1, .., q6], ...],          (optional)
//!   "notes": {...} }                      (optional, kept as is)
//! ```
//!
//! World frame: z up, the floor plane at z = 0, metres. Any other key is an
//! error (a misspelt optional key would otherwise be silently ignored).
//!
//! To add a field: add it to [`SceneFile`] (with `#[serde(default)]` if it
//! is optional, and a `deserialize_with` from `num` for numbers), check its
//! values in [`SceneFile::validate`], and document it in the block above.

use serde::Deserialize;

use crate::Error;
use crate::num::{matrix3, number, vector, vectors};

/// An axis-aligned box obstacle, world frame, metres.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxFile {
    /// The obstacle's name, used in clearance reports.
    pub name: String,
    /// Minimum corner (x, y, z), metres.
    #[serde(deserialize_with = "vector")]
    pub min: [f32; 3],
    /// Maximum corner (x, y, z), metres; `>= min` on every axis.
    #[serde(deserialize_with = "vector")]
    pub max: [f32; 3],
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
    /// Position of the robot base (DH frame 0) in the world, metres; its rotation is identity.
    #[serde(deserialize_with = "vector")]
    pub robot_base: [f32; 3],
    /// Safety margin subtracted from every distance, metres (`>= 0`).
    #[serde(deserialize_with = "number")]
    pub margin: f32,
    /// The obstacles, in file order.
    pub boxes: Vec<BoxFile>,
    /// Start joint configuration, radians.
    #[serde(deserialize_with = "vector")]
    pub start_q: [f32; 6],
    /// Goal flange position in the world frame, metres.
    #[serde(deserialize_with = "vector")]
    pub goal_position: [f32; 3],
    /// Goal flange rotation in the world frame, row-major (not checked here
    /// for being a rotation: see the crate docs).
    #[serde(deserialize_with = "matrix3")]
    pub goal_rotation: [[f32; 3]; 3],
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

    /// The checks that types alone do not make: the margin is `>= 0`, every
    /// box has a name and `min <= max` on every axis.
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
            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                if b.min[k] > b.max[k] {
                    return Err(Error::field(
                        format!("boxes[{i}]"),
                        format!(
                            "min.{axis} {} > max.{axis} {} ('{}')",
                            b.min[k], b.max[k], b.name
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"{"robot_base":[0,0,0.4],"margin":0.01,
        "boxes":[{"name":"b","min":[0.3,-0.1,0],"max":[0.4,0.1,0.5]}],
        "start_q":[0,-1.57,0,-1.57,0,0],"goal_position":[0.3,0,0.5],
        "goal_rotation":[[1,0,0],[0,1,0],[0,0,1]]}"#;

    #[test]
    fn minimal_file_parses() {
        let s = SceneFile::parse(MINIMAL).unwrap();
        assert_eq!(s.name, None);
        assert_eq!(s.margin, 0.01);
        assert_eq!(s.boxes[0].min, [0.3, -0.1, 0.0]);
        assert_eq!(s.goal_rotation[2], [0.0, 0.0, 1.0]);
        assert!(s.goal_q_candidates.is_empty() && s.notes.is_none());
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
            let e = SceneFile::parse(text).unwrap_err().to_string();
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
