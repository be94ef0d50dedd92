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
pub mod cmd;
pub mod figures;
pub mod joints;
pub mod world;

pub use cmd::{AnimateArgs, PlotArgs, PlotHook, animate, plot, write_run};
