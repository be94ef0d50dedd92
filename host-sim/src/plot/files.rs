//! The pictures of a planning run as files: the scene and trees figure
//! ([`picture`]), SVG and PNG pairs ([`write_pair`]), and GIF animations
//! ([`write_gif`]). Shared by `urplan plot`, `animate` and `run --plot`.

use std::path::Path;
use std::time::Instant;

use urplan_core::geometry::Vec3;
use urplan_core::kinematics::Joints;
use urplan_core::plan::Tree;

use super::PlotError;
use super::anim::{self, Animation, Timed};
use super::canvas::{Canvas, Line, Raster, Rgba, Svg};
use super::figures::Picture;
use super::world::{
    self, EXECUTED_PATH, GOAL_TREE, RAW_PATH, SHORTCUT_PATH, START_TREE, Track, TreeDraw,
};
use crate::problem::{PlanReport, Planners, Problem, SpaceKind, Waypoints, algorithm_name};

/// One file written: name, bytes, milliseconds to draw and encode it.
pub struct Written {
    /// File name.
    pub name: String,
    /// Size, bytes.
    pub bytes: usize,
    /// Time to draw, encode and write, milliseconds.
    pub ms: f64,
}

fn write_file(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), PlotError> {
    let path = dir.join(name);
    std::fs::write(&path, bytes).map_err(|error| PlotError::Io { path, error })
}

/// Draws `draw` as `<stem>.svg` and `<stem>.png` in `dir`.
pub fn write_pair(
    dir: &Path,
    stem: &str,
    (w, h): (u32, u32),
    draw: &dyn Fn(&mut dyn Canvas),
) -> Result<[Written; 2], PlotError> {
    let t0 = Instant::now();
    let mut svg = Svg::new(w, h);
    draw(&mut svg);
    let text = svg.finish();
    write_file(dir, &format!("{stem}.svg"), text.as_bytes())?;
    let svg_ms = t0.elapsed().as_secs_f64() * 1e3;
    let t1 = Instant::now();
    let mut r = Raster::new(w, h, true)?;
    draw(&mut r);
    let png = r.png()?;
    write_file(dir, &format!("{stem}.png"), &png)?;
    let png_ms = t1.elapsed().as_secs_f64() * 1e3;
    Ok([
        Written {
            name: format!("{stem}.svg"),
            bytes: text.len(),
            ms: svg_ms,
        },
        Written {
            name: format!("{stem}.png"),
            bytes: png.len(),
            ms: png_ms,
        },
    ])
}

fn tree_draw<const D: usize, const N: usize>(
    t: &Tree<D, N>,
    label: &str,
    color: Rgba,
    point: impl Fn(&[f32; D]) -> Vec3,
) -> TreeDraw {
    let n = t.len();
    TreeDraw {
        label: label.into(),
        nodes: (0..n).map(|i| point(t.node(i as u16))).collect(),
        parent: (0..n).map(|i| t.parent(i as u16) as usize).collect(),
        color,
    }
}

fn trees_of<const D: usize, const N: usize, const P: usize>(
    p: &urplan_core::plan::Planner<D, N, P>,
    point: impl Fn(&[f32; D]) -> Vec3 + Copy,
) -> Vec<TreeDraw> {
    [(0, "start tree", START_TREE), (1, "goal tree", GOAL_TREE)]
        .into_iter()
        .filter_map(|(i, label, col)| {
            p.tree(i)
                .filter(|t| !t.is_empty())
                .map(|t| tree_draw(t, label, col, point))
        })
        .collect()
}

/// The picture of one planning run (and, from `run`, of what was executed).
pub fn picture<'a>(
    problem: &'a Problem,
    report: &PlanReport,
    planners: &Planners,
    seed: u64,
    view: (f32, f32),
    executed: Option<&[Joints]>,
) -> Picture<'a> {
    let loaded = &problem.loaded;
    let scene = &loaded.scene;
    let settings = &problem.settings;
    let title = format!(
        "{}: {} in {} space, seed {}: {}",
        loaded.name,
        algorithm_name(settings.algorithm),
        settings.space.name(),
        seed,
        report.outcome.status.name()
    );
    let goal_point = Vec3::from_array(problem.goal_point());
    let mut pic = Picture {
        scene,
        title,
        start: problem.start,
        goal_q: None,
        goal_point,
        waypoints: Vec::new(),
        tracks: Vec::new(),
        trees: Vec::new(),
        note: None,
        view,
    };
    let raw_line = Line::dashed(RAW_PATH, 1.6);
    let short_line = Line::solid(SHORTCUT_PATH, 2.2);
    let mut track = |label: &str, points: Vec<Vec3>, line: Line| {
        pic.tracks.push(Track {
            label: label.into(),
            points,
            line,
        });
    };
    let z = problem.start_point()[2];
    let points = |w: &Waypoints| -> Vec<Vec3> {
        match w {
            Waypoints::Joint(q) => world::flange_track(scene, q, 16),
            Waypoints::Point3(p) => p.iter().map(|p| Vec3::new(p[0], p[1], p[2])).collect(),
            Waypoints::Point2(p) => p.iter().map(|p| Vec3::new(p[0], p[1], z)).collect(),
        }
    };
    // Point spaces draw even an empty track (the legend keeps its rows).
    let joint = settings.space == SpaceKind::Joint;
    if !joint || !report.path_raw.is_empty() {
        track("flange path, raw", points(&report.path_raw), raw_line);
    }
    if !joint || !report.path.is_empty() {
        track("flange path, shortcut", points(&report.path), short_line);
    }
    match settings.space {
        SpaceKind::Joint => {
            if let Some(path) = report.path.joints() {
                pic.goal_q = path.last().copied();
                if path.len() > 2 {
                    pic.waypoints = path[1..path.len() - 1].to_vec();
                }
            }
            pic.trees = trees_of(planners.joint(), |q| world::flange(scene, q));
            pic.note = Some("trees: flange (FK) of every node, edges straight".into());
        }
        SpaceKind::Point3d => {
            pic.trees = trees_of(planners.point3(), |p| Vec3::new(p[0], p[1], p[2]));
            pic.note = Some("point space: the flange point alone".into());
        }
        SpaceKind::Point2d => {
            pic.trees = trees_of(planners.point2(), |p| Vec3::new(p[0], p[1], z));
            pic.note = Some(format!(
                "2-D space (x, y), drawn at the start height z = {z:.3} m"
            ));
        }
    }
    if let Some(ex) = executed {
        pic.tracks.push(Track {
            label: "flange path, executed".into(),
            points: ex.iter().map(|q| world::flange(scene, q)).collect(),
            line: Line::solid(EXECUTED_PATH, 1.4),
        });
    }
    pic
}

/// Writes the animation of `q` (one configuration a `period`) to `file`;
/// returns the frame count and the smallest frame clearance.
#[allow(clippy::too_many_arguments)]
pub fn write_gif(
    file: &Path,
    problem: &Problem,
    q: &[Joints],
    period: f32,
    title: String,
    track: Option<Track>,
    fps: u32,
    view: (f32, f32),
    (w, h): (u32, u32),
) -> Result<(Written, usize, f32), PlotError> {
    let t0 = Instant::now();
    let a = Animation {
        loaded: &problem.loaded,
        motion: Timed { q, period },
        title,
        track,
        goal_point: Vec3::from_array(problem.goal_point()),
        fps,
        view,
    };
    let (bytes, clearances) = anim::gif(&a, w, h)?;
    std::fs::write(file, &bytes).map_err(|error| PlotError::Io {
        path: file.to_path_buf(),
        error,
    })?;
    let name = file.file_name().map_or_else(
        || file.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let min = clearances.iter().copied().fold(f32::INFINITY, f32::min);
    Ok((
        Written {
            name,
            bytes: bytes.len(),
            ms: t0.elapsed().as_secs_f64() * 1e3,
        },
        clearances.len(),
        min,
    ))
}
