//! Pictures of a plan, drawn by urplan itself: `urplan plot` (the scene in
//! four views, the planner's trees, the joint curves; SVG and PNG),
//! `urplan animate` (a GIF of the timed motion) and `urplan run --plot DIR`
//! (the same of what the simulated control box executed).
//!
//! Every figure is drawn once against [`canvas::Canvas`]; the SVG writer and
//! the tiny-skia raster (encoded as PNG) render the same calls. No system
//! font is used (the raster's text is embedded-graphics' bitmap fonts), no
//! clock or random number enters a picture: the same input gives the same
//! bytes. Geometry comes from the core: the capsules at a configuration
//! from `Scene::capsules`, the flange from `collision::world_frames`.

pub mod anim;
pub mod camera;
pub mod canvas;
pub mod figures;
pub mod files;
pub mod joints;
pub mod world;

use core::fmt;
use std::path::PathBuf;

/// Why a picture could not be drawn or written.
#[derive(Debug)]
#[non_exhaustive]
pub enum PlotError {
    /// A picture or frame of this size cannot be drawn (0, or beyond the
    /// raster's or the GIF's 65 535 pixels).
    Picture {
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
    },
    /// The encoder failed.
    Encode {
        /// `PNG` or `GIF`.
        format: &'static str,
        /// The encoder's message.
        message: String,
    },
    /// A camera view that cannot be parsed.
    View {
        /// What was given.
        given: String,
        /// Why it is refused.
        reason: String,
    },
    /// A file or directory could not be written.
    Io {
        /// The path.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// The path could not be timed for its joint curves or animation.
    Trajectory(crate::trajectory::TrajectoryError),
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::Picture { width, height } => {
                write!(f, "cannot draw a {width}x{height} picture")
            }
            PlotError::Encode { format, message } => write!(f, "{format} encoding: {message}"),
            PlotError::View { given, reason } => write!(f, "--view {given}: {reason}"),
            PlotError::Io { path, error } => write!(f, "{}: {error}", path.display()),
            PlotError::Trajectory(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for PlotError {}
