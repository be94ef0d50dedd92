//! The robot file: an arm's capsule model (`core/data/ur3-capsules.json`).
//!
//! ```json
//! { "robot": "UR3 (CB3)",
//!   "dh": {"d": [6 numbers], "a": [6 numbers], "alpha": [6 numbers]},   m, m, rad
//!   "capsules": [{"name": "base", "frame": 0, "p": [x, y, z], "q": [x, y, z], "radius": r}, ...],
//!   "ignore_pairs": [["base", "shoulder"], ...],
//!   ... }                                  other keys are documentation, ignored
//! ```
//!
//! `frame` is the standard DH frame (0 = robot base, 6 = flange) the
//! segment `p`–`q` is given in, metres; `ignore_pairs` names capsule pairs
//! never checked for self-collision.

use serde::Deserialize;

use crate::Error;
use crate::num::{number, vector};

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
}

#[derive(Deserialize)]
struct Raw {
    robot: String,
    dh: DhFile,
    capsules: Vec<CapsuleFile>,
    ignore_pairs: Vec<[String; 2]>,
}

/// A robot file, parsed and checked.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotFile {
    /// The robot's name.
    pub robot: String,
    /// The DH parameters the capsules were fitted with.
    pub dh: DhFile,
    /// The capsules, in file order.
    pub capsules: Vec<CapsuleFile>,
    /// Pairs never checked for self-collision, as indices into `capsules`, in file order.
    pub ignore_pairs: Vec<(usize, usize)>,
}

impl RobotFile {
    /// Parses and checks the text of a robot file: capsule names are unique
    /// and non-empty, frames are 0..=6, radii `>= 0`, and every ignored pair
    /// names two different capsules of the file.
    pub fn parse(text: &str) -> Result<Self, Error> {
        let raw: Raw = crate::from_json(text)?;
        for (i, c) in raw.capsules.iter().enumerate() {
            if c.name.is_empty() {
                return Err(Error::field(format!("capsules[{i}].name"), "empty"));
            }
            if raw.capsules[..i].iter().any(|o| o.name == c.name) {
                return Err(Error::field(
                    format!("capsules[{i}].name"),
                    format!("'{}' is used twice", c.name),
                ));
            }
            if c.frame > 6 {
                return Err(Error::field(
                    format!("capsules[{i}].frame"),
                    format!("{} is not a DH frame 0..=6", c.frame),
                ));
            }
            if c.radius < 0.0 {
                return Err(Error::field(
                    format!("capsules[{i}].radius"),
                    format!("{} m is negative", c.radius),
                ));
            }
        }
        let mut ignore_pairs = Vec::with_capacity(raw.ignore_pairs.len());
        for (n, pair) in raw.ignore_pairs.iter().enumerate() {
            let mut idx = [0; 2];
            for (k, name) in pair.iter().enumerate() {
                idx[k] = raw
                    .capsules
                    .iter()
                    .position(|c| c.name == *name)
                    .ok_or_else(|| {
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
            dh: raw.dh,
            capsules: raw.capsules,
            ignore_pairs,
        })
    }

    /// Reads (at most [`MAX_FILE_BYTES`](crate::MAX_FILE_BYTES)), parses and checks a robot file.
    pub fn read(path: &std::path::Path) -> Result<Self, Error> {
        Self::parse(&crate::read_text(path)?)
    }

    /// Number of capsule pairs checked for self-collision: every pair
    /// except the ignored ones (an ignored pair listed twice counts once).
    pub fn checked_pair_count(&self) -> usize {
        let n = self.capsules.len();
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

    #[test]
    fn the_ur3_file_parses() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../core/data/ur3-capsules.json");
        let r = RobotFile::read(&path).unwrap();
        assert_eq!(r.capsules.len(), 10);
        assert!(r.checked_pair_count() > 0);
    }
}
