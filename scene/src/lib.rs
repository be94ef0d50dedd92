//! The JSON formats of urplan, parsed and validated in one place:
//!
//! - [`SceneFile`]: a planning problem (`core/data/scenes/*.json`, and the
//!   files `urplan --scene FILE` reads);
//! - [`RobotFile`]: a capsule model of an arm (`core/data/ur3-capsules.json`);
//! - [`moveit`] (feature `moveit`, on by default): MoveIt's YAML messages
//!   `moveit_msgs/PlanningScene` and `moveit_msgs/MotionPlanRequest`, as
//!   MotionBenchMaker stores its problems.
//!
//! Both `urplan-core`'s build script (which compiles the built-in scenes and
//! the UR3 capsules into constants, so that `core` itself needs no parser)
//! and `urplan-host-sim` (scene files given on the command line) use this
//! crate, so the format has one definition.
//!
//! Every number is read as a JSON number and converted to `f32` (the type
//! `core` computes in); a value that is not finite as `f32` is an error.
//! Errors name the field down to the element: `boxes[2].min[1]: ...`.
//!
//! What this crate does not check, because it needs the robot: joint limits
//! of `start_q` and `goal_q`, whether `goal_rotation`, `robot_base_rotation`
//! and each oriented box's `rotation` are rotations (one check, in
//! `urplan_core::kinematics::check_rotation`), and scene capacities. The
//! caller that turns a file into a core scene checks those.
//!
//! Files are read with a size cap, [`MAX_FILE_BYTES`] (1 MiB), so that a
//! path like `/dev/zero` gives an error instead of filling memory.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

use std::fmt;
use std::io::Read;
use std::path::Path;

#[cfg(feature = "moveit")]
pub mod moveit;
mod num;
mod robot;
mod scene;

pub use robot::{CapsuleFile, DhFile, LimitsFile, MountFile, RobotFile, ToolFile};
pub use scene::{
    BoxFile, BoxShape, CapsuleObstacleFile, CylinderFile, IDENTITY, SceneFile, SphereFile,
};

/// The largest scene or robot file read, bytes (1 MiB). The built-in scenes
/// are about 8 KiB each, notes included.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// Why a file could not be read or parsed.
#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// The file could not be opened or read.
    Io(std::io::Error),
    /// The file is larger than [`MAX_FILE_BYTES`].
    TooLarge {
        /// The cap, bytes.
        limit: u64,
    },
    /// The file is not UTF-8 text.
    NotUtf8 {
        /// Offset of the first byte that is not valid UTF-8.
        byte: usize,
    },
    /// The text is not JSON.
    Syntax {
        /// serde_json's description, with line and column.
        message: String,
    },
    /// The text is not YAML, or a YAML field is missing or has the wrong
    /// type (`serde_yaml_ng`'s description: the field's path, line and column).
    Yaml {
        /// The description.
        message: String,
    },
    /// A YAML file holds another MoveIt message than the one asked for.
    WrongMessage {
        /// The message asked for (`moveit_msgs/PlanningScene`).
        expected: &'static str,
        /// The message its keys are those of.
        found: &'static str,
    },
    /// A field is missing, has the wrong type or a value out of range.
    Field {
        /// Where: `margin`, `boxes[2].min[1]`, `ignore_pairs[3][0]`; empty at the top level.
        field: String,
        /// What is wrong with it.
        message: String,
    },
}

impl Error {
    pub(crate) fn field(field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Field {
            field: field.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io(e) => write!(f, "cannot read: {e}"),
            Error::TooLarge { limit } => write!(
                f,
                "larger than {} KiB, the most a scene or robot file may hold",
                limit / 1024
            ),
            Error::NotUtf8 { byte } => write!(f, "not UTF-8 text (byte {byte})"),
            Error::Syntax { message } => write!(f, "not valid JSON: {message}"),
            Error::Yaml { message } => write!(f, "YAML: {message}"),
            Error::WrongMessage { expected, found } => {
                write!(f, "not a {expected}: its keys are those of a {found}")
            }
            Error::Field { field, message } if field.is_empty() => f.write_str(message),
            Error::Field { field, message } => write!(f, "{field}: {message}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io(e) => Some(e),
            _ => None,
        }
    }
}

/// Reads a file of at most [`MAX_FILE_BYTES`] as text; a longer file (or an
/// endless one such as `/dev/zero`) is an error after reading one byte past the cap.
pub fn read_text(path: &Path) -> Result<String, Error> {
    let file = std::fs::File::open(path).map_err(Error::Io)?;
    read_text_from(file)
}

/// [`read_text`] from any reader.
pub fn read_text_from(r: impl Read) -> Result<String, Error> {
    let mut buf = Vec::new();
    r.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut buf)
        .map_err(Error::Io)?;
    if buf.len() as u64 > MAX_FILE_BYTES {
        return Err(Error::TooLarge {
            limit: MAX_FILE_BYTES,
        });
    }
    String::from_utf8(buf).map_err(|e| Error::NotUtf8 {
        byte: e.utf8_error().valid_up_to(),
    })
}

/// Deserializes `T` from JSON text, with the path of the field that failed.
pub(crate) fn from_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, Error> {
    let mut de = serde_json::Deserializer::from_str(text);
    let out = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        if inner.is_data() {
            let field = if path == "." { String::new() } else { path };
            Error::field(field, inner.to_string())
        } else {
            Error::Syntax {
                message: inner.to_string(),
            }
        }
    })?;
    de.end().map_err(|e| Error::Syntax {
        message: e.to_string(),
    })?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endless_and_large_inputs_are_refused() {
        let t = std::time::Instant::now();
        let e = read_text(Path::new("/dev/zero")).unwrap_err();
        assert!(
            matches!(
                e,
                Error::TooLarge {
                    limit: MAX_FILE_BYTES
                }
            ),
            "{e}"
        );
        assert!(t.elapsed().as_secs_f32() < 5.0);
        assert_eq!(
            e.to_string(),
            "larger than 1024 KiB, the most a scene or robot file may hold"
        );
        let exact = vec![b' '; MAX_FILE_BYTES as usize];
        assert_eq!(read_text_from(&exact[..]).unwrap().len(), exact.len());
        let over = vec![b' '; MAX_FILE_BYTES as usize + 1];
        assert!(matches!(
            read_text_from(&over[..]),
            Err(Error::TooLarge { .. })
        ));
        let e = read_text_from(&b"{\"a\": \xff}"[..]).unwrap_err();
        assert_eq!(e.to_string(), "not UTF-8 text (byte 6)");
        let e = read_text(Path::new("/no/such/file")).unwrap_err();
        assert!(e.to_string().starts_with("cannot read: "), "{e}");
    }
}
