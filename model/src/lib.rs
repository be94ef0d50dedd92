//! Robot models from URDF: the fitting tool behind `urplan model fit` and
//! the generator of the built-in models.
//!
//! [`fit`] reads a URDF ([`urdf`]) and its collision meshes ([`mesh`]),
//! checks that the chain from the root to the tip is a UR-shaped 6R arm and
//! derives its DH parameters ([`chain`]), fits capsules to every link
//! ([`capsules`]), chooses the self-collision pairs ([`pairs`]) and returns
//! the model ([`model::Model`], written as the robot file `urplan-scene`
//! parses) with a [`report::FitReport`].
//!
//! Nothing here is `no_std`: the models it writes are data that core's
//! build script compiles in.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

use std::fmt;
use std::io::Read;
use std::path::{Path, PathBuf};

pub mod builtin;
pub mod capsules;
pub mod chain;
pub mod geom;
pub mod limits;
pub mod mesh;
pub mod model;
pub mod pairs;
pub mod report;
pub mod urdf;

pub use model::{FitOptions, Model, fit};
pub use report::FitReport;

/// Why a model could not be fitted. The message is one line naming the
/// file and the element.
#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read, or is too large.
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The URDF is malformed.
    Urdf {
        /// The URDF file.
        path: PathBuf,
        /// Where and what.
        error: urdf::UrdfError,
    },
    /// An STL is malformed.
    Stl {
        /// The mesh file.
        path: PathBuf,
        /// What.
        error: mesh::StlError,
    },
    /// The URDF's tree is not a UR-shaped arm.
    Chain(chain::ChainError),
    /// A link's collision geometry could not be read.
    Link {
        /// The link.
        link: String,
        /// Where its element starts in the URDF.
        at: urdf::Pos,
        /// What.
        message: String,
    },
    /// The joint-limits YAML is malformed.
    Limits {
        /// The YAML file.
        path: PathBuf,
        /// What.
        message: String,
    },
    /// The fit could not meet its guarantee or its budget.
    Fit {
        /// What.
        message: String,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::File { path, message } => write!(f, "{}: {message}", path.display()),
            Error::Urdf { path, error } => write!(f, "{}: {error}", path.display()),
            Error::Stl { path, error } => write!(f, "{}: {error}", path.display()),
            Error::Chain(e) => write!(f, "{e}"),
            Error::Link { link, at, message } => write!(f, "URDF {at}: link '{link}': {message}"),
            Error::Limits { path, message } => write!(f, "{}: {message}", path.display()),
            Error::Fit { message } => f.write_str(message),
        }
    }
}

impl std::error::Error for Error {}

impl From<chain::ChainError> for Error {
    fn from(e: chain::ChainError) -> Self {
        Error::Chain(e)
    }
}

/// Reads at most `cap` bytes of a file; a longer one (or an endless one
/// like `/dev/zero`) is an error after reading one byte past the cap.
pub fn read_capped(path: &Path, cap: usize) -> Result<Vec<u8>, Error> {
    let file = std::fs::File::open(path).map_err(|e| Error::File {
        path: path.to_path_buf(),
        message: format!("cannot read: {e}"),
    })?;
    let mut buf = Vec::new();
    file.take(cap as u64 + 1)
        .read_to_end(&mut buf)
        .map_err(|e| Error::File {
            path: path.to_path_buf(),
            message: format!("cannot read: {e}"),
        })?;
    if buf.len() > cap {
        return Err(Error::File {
            path: path.to_path_buf(),
            message: format!("larger than {} MiB, the most read", cap >> 20),
        });
    }
    Ok(buf)
}
