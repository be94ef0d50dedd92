//! `urplan plot`, `urplan animate` and the `run --plot DIR` hook: plan with
//! the same code as `urplan plan`, time with the same code as
//! `plan --trajectory`, and write the pictures.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use urplan_core::geometry::Vec3;
use urplan_core::kinematics::{Joints, UR3};
use urplan_core::plan::{Status, Tree};
use urplan_core::traj::Setpoint;

use super::anim::{self, Animation, Timed};
use super::camera::{DEFAULT_VIEW, parse_view};
use super::canvas::{Canvas, Line, Raster, Rgba, Svg};
use super::figures::{self, Picture};
use super::joints::{self, Motion};
use super::world::{
    self, EXECUTED_PATH, GOAL_TREE, RAW_PATH, SHORTCUT_PATH, START_TREE, Track, TreeDraw,
};
use crate::output::{CliError, CliResult, err};
use crate::plan_cmd::{PlanReport, Planners, Problem, ProblemArgs, SpaceArg, SpaceChoice};
use crate::traj_cmd::{self, TrajArgs};

/// Arguments of `urplan plot`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct PlotArgs {
    /// The problem.
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// The space.
    #[command(flatten)]
    pub space: SpaceChoice,
    /// Random seed of the planner (Xoshiro256++).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Controller rate of the timed trajectory in joints.svg, Hz: 125 or 500.
    #[arg(long, default_value_t = 125)]
    pub rate: u32,
    /// Directory for scene, trees and joints (.svg and .png); created if missing.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Picture size, pixels.
    #[arg(long, default_value = "1200x900", value_name = "WxH")]
    pub size: String,
    /// Perspective camera: azimuth,elevation in degrees.
    #[arg(
        long,
        default_value = "-50,30",
        value_name = "AZ,EL",
        allow_hyphen_values = true
    )]
    pub view: String,
}

/// Arguments of `urplan animate`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct AnimateArgs {
    /// The problem (joint space).
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// Random seed of the planner (Xoshiro256++).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Controller rate, Hz: 125 (CB3) or 500 (e-Series).
    #[arg(long, default_value_t = 125)]
    pub rate: u32,
    /// The GIF file to write.
    #[arg(long, value_name = "FILE.gif")]
    pub out: PathBuf,
    /// Frames per second (1..=100).
    #[arg(long, default_value_t = 25)]
    pub fps: u32,
    /// Frame size, pixels.
    #[arg(long, default_value = "800x400", value_name = "WxH")]
    pub size: String,
    /// Perspective camera: azimuth,elevation in degrees.
    #[arg(
        long,
        default_value = "-50,30",
        value_name = "AZ,EL",
        allow_hyphen_values = true
    )]
    pub view: String,
}

/// `urplan run`'s picture options.
#[derive(Args, Debug, Clone, Default)]
#[command(allow_negative_numbers = true)]
pub struct PlotHook {
    /// Write scene, trees and joints (.svg, .png) and animation.gif of the
    /// executed setpoints to DIR.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Perspective camera of --plot: azimuth,elevation in degrees.
    #[arg(
        long,
        value_name = "AZ,EL",
        requires = "plot",
        allow_hyphen_values = true
    )]
    pub view: Option<String>,
}

/// Parses `--size WxH` (16..=8192 pixels each way).
pub fn parse_size(s: &str) -> Result<(u32, u32), CliError> {
    let bad = || {
        err(format!(
            "--size {s}: expected WIDTHxHEIGHT in pixels, e.g. 1200x900"
        ))
    };
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    for (name, v) in [("width", w), ("height", h)] {
        if !(16..=8192).contains(&v) {
            return Err(err(format!(
                "--size {s}: {name} {v} is not within 16..8192 pixels"
            )));
        }
    }
    Ok((w, h))
}

/// One file written: name, bytes, milliseconds to draw and encode it.
pub struct Written {
    /// File name.
    pub name: String,
    /// Size, bytes.
    pub bytes: usize,
    /// Time to draw, encode and write, milliseconds.
    pub ms: f64,
}

fn write_file(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), CliError> {
    let path = dir.join(name);
    std::fs::write(&path, bytes).map_err(|e| err(format!("{}: {e}", path.display())))
}

/// Draws `draw` as `<stem>.svg` and `<stem>.png` in `dir`.
pub fn write_pair(
    dir: &Path,
    stem: &str,
    (w, h): (u32, u32),
    draw: &dyn Fn(&mut dyn Canvas),
) -> Result<[Written; 2], CliError> {
    let t0 = Instant::now();
    let mut svg = Svg::new(w, h);
    draw(&mut svg);
    let text = svg.finish();
    write_file(dir, &format!("{stem}.svg"), text.as_bytes())?;
    let svg_ms = t0.elapsed().as_secs_f64() * 1e3;
    let t1 = Instant::now();
    let mut r = Raster::new(w, h, true).map_err(err)?;
    draw(&mut r);
    let png = r.png().map_err(err)?;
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

fn joints6(v: &[Vec<f32>]) -> Vec<Joints> {
    v.iter()
        .filter(|q| q.len() == 6)
        .map(|q| [q[0], q[1], q[2], q[3], q[4], q[5]])
        .collect()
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
    let args = &problem.args;
    let title = format!(
        "{}: {} in {} space, seed {}: {}",
        loaded.name,
        args.algo.name(),
        args.space.name(),
        seed,
        report.outcome.status.name()
    );
    let goal_point = Vec3::from_array(problem.goal_point());
    let mut pic = Picture {
        scene,
        title,
        start: loaded.start_q,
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
    match args.space {
        SpaceArg::Joint => {
            let path = joints6(&report.path);
            let raw = joints6(&report.path_raw);
            pic.goal_q = path.last().copied();
            if path.len() > 2 {
                pic.waypoints = path[1..path.len() - 1].to_vec();
            }
            if !raw.is_empty() {
                pic.tracks.push(Track {
                    label: "flange path, raw".into(),
                    points: world::flange_track(scene, &raw, 16),
                    line: raw_line,
                });
            }
            if !path.is_empty() {
                pic.tracks.push(Track {
                    label: "flange path, shortcut".into(),
                    points: world::flange_track(scene, &path, 16),
                    line: short_line,
                });
            }
            pic.trees = trees_of(planners.joint(), |q| world::flange(scene, q));
            pic.note = Some("trees: flange (FK) of every node, edges straight".into());
        }
        SpaceArg::Point3d => {
            let v = |p: &Vec<f32>| Vec3::new(p[0], p[1], p[2]);
            pic.tracks.push(Track {
                label: "flange path, raw".into(),
                points: report.path_raw.iter().map(v).collect(),
                line: raw_line,
            });
            pic.tracks.push(Track {
                label: "flange path, shortcut".into(),
                points: report.path.iter().map(v).collect(),
                line: short_line,
            });
            pic.trees = trees_of(planners.point3(), |p| Vec3::new(p[0], p[1], p[2]));
            pic.note = Some("point space: the flange point alone".into());
        }
        SpaceArg::Point2d => {
            let z = problem.start_point()[2];
            let v = |p: &Vec<f32>| Vec3::new(p[0], p[1], z);
            pic.tracks.push(Track {
                label: "flange path, raw".into(),
                points: report.path_raw.iter().map(v).collect(),
                line: raw_line,
            });
            pic.tracks.push(Track {
                label: "flange path, shortcut".into(),
                points: report.path.iter().map(v).collect(),
                line: short_line,
            });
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

/// The timed trajectory of a joint path at `rate` Hz, as `plan --trajectory` makes it.
pub fn setpoints(
    problem: &Problem,
    path: &[Joints],
    rate: u32,
) -> Result<(Vec<Setpoint>, f32), CliError> {
    let settings = traj_cmd::settings(&TrajArgs {
        rate,
        ..TrajArgs::default()
    })?;
    let traj = traj_cmd::time_path(path, &problem.loaded.scene, &settings).map_err(err)?;
    Ok((traj.setpoints().collect(), traj.period()))
}

fn print_written(files: &[Written]) {
    for f in files {
        println!("{:<16} {:>9} bytes  {:>8.1} ms", f.name, f.bytes, f.ms);
    }
}

fn check_rate(rate: u32) -> Result<(), CliError> {
    if rate == 125 || rate == 500 {
        Ok(())
    } else {
        Err(err(format!(
            "--rate {rate}: must be 125 (CB3) or 500 (e-Series)"
        )))
    }
}

fn create_dir(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| err(format!("--out {}: {e}", dir.display())))
}

/// Runs `urplan plot`. Scene and trees are written even when planning
/// fails (then the command fails after writing them); joints only for a
/// solved joint-space plan.
pub fn plot(mut a: PlotArgs) -> CliResult {
    a.problem.space = a.space.space;
    let size = parse_size(&a.size)?;
    let view = parse_view(&a.view).map_err(err)?;
    check_rate(a.rate)?;
    let problem = Problem::new(&a.problem)?;
    create_dir(&a.out)?;
    let mut planners = Planners::new();
    let report = problem.run(a.seed, &mut planners);
    let pic = picture(&problem, &report, &planners, a.seed, view, None);
    let mut files = Vec::new();
    files.extend(write_pair(&a.out, "scene", size, &|c| {
        figures::scene(c, &pic)
    })?);
    files.extend(write_pair(&a.out, "trees", size, &|c| {
        figures::trees(c, &pic)
    })?);
    let solved = report.outcome.status == Status::Solved;
    if solved && a.problem.space == SpaceArg::Joint {
        let path = joints6(&report.path);
        let (sp, _) = setpoints(&problem, &path, a.rate)?;
        let motion = Motion::from_setpoints(&sp);
        let title = format!(
            "{}: planned trajectory at {} Hz, {:.3} s",
            problem.loaded.name,
            a.rate,
            sp.last().map_or(0.0, |s| s.t)
        );
        files.extend(write_pair(&a.out, "joints", size, &|c| {
            joints::figure(c, &motion, &UR3.limits, &title)
        })?);
    }
    print_written(&files);
    if !solved {
        let why = report
            .goal_error
            .or(report.start_error)
            .unwrap_or_else(|| report.outcome.status.name().into());
        return Err(err(format!(
            "plot: planning failed ({why}); wrote scene and trees only"
        )));
    }
    if a.problem.space != SpaceArg::Joint {
        println!("joints: not drawn (point spaces have no joint trajectory)");
    }
    Ok(())
}

/// Writes the animation of `q` (one configuration a `period`) to `file`;
/// returns the frame count and the smallest frame clearance.
#[allow(clippy::too_many_arguments)]
fn write_gif(
    file: &Path,
    problem: &Problem,
    q: &[Joints],
    period: f32,
    title: String,
    track: Option<Track>,
    fps: u32,
    view: (f32, f32),
    (w, h): (u32, u32),
) -> Result<(Written, usize, f32), CliError> {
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
    let (bytes, clearances) = anim::gif(&a, w, h).map_err(err)?;
    std::fs::write(file, &bytes).map_err(|e| err(format!("{}: {e}", file.display())))?;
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

/// Runs `urplan animate`.
pub fn animate(a: AnimateArgs) -> CliResult {
    let size = parse_size(&a.size)?;
    let view = parse_view(&a.view).map_err(err)?;
    check_rate(a.rate)?;
    if !(1..=100).contains(&a.fps) {
        return Err(err(format!("--fps {}: must be within 1..100", a.fps)));
    }
    if a.problem.space != SpaceArg::Joint {
        return Err(err(
            "animate: --space must be joint (the arm moves its joints)",
        ));
    }
    let problem = Problem::new(&a.problem)?;
    let mut planners = Planners::new();
    let report = problem.run(a.seed, &mut planners);
    if report.outcome.status != Status::Solved {
        let why = report
            .goal_error
            .or(report.start_error)
            .unwrap_or_else(|| report.outcome.status.name().into());
        return Err(err(format!("animate: planning failed: {why}")));
    }
    let path = joints6(&report.path);
    let (sp, period) = setpoints(&problem, &path, a.rate)?;
    let q: Vec<Joints> = sp.iter().map(|s| s.q).collect();
    let scene = &problem.loaded.scene;
    let track = Track {
        label: "planned".into(),
        points: world::flange_track(scene, &path, 16),
        line: Line::solid(SHORTCUT_PATH.alpha(160), 1.5),
    };
    let title = format!(
        "{}: planned motion, seed {}, {} Hz",
        problem.loaded.name, a.seed, a.rate
    );
    let (wr, frames, min) = write_gif(
        &a.out,
        &problem,
        &q,
        period,
        title,
        Some(track),
        a.fps,
        view,
        size,
    )?;
    let duration = (q.len().saturating_sub(1)) as f32 * period;
    println!(
        "{:<16} {:>9} bytes  {:>8.1} ms  {frames} frames at {} fps, {duration:.3} s, min clearance {min:.4} m",
        wr.name, wr.bytes, wr.ms, a.fps
    );
    Ok(())
}

/// The `run --plot DIR` hook: the plan's figures with the executed flange
/// track, `joints` of the executed setpoints (q̇, q̈ by differences), and
/// `animation.gif` of the executed setpoints, one every `period` seconds.
pub fn write_run(
    hook: &PlotHook,
    problem: &Problem,
    report: &PlanReport,
    planners: &Planners,
    seed: u64,
    executed: &[Joints],
    period: f32,
) -> CliResult {
    let Some(dir) = &hook.plot else {
        return Ok(());
    };
    let view = match &hook.view {
        Some(v) => parse_view(v).map_err(err)?,
        None => DEFAULT_VIEW,
    };
    create_dir(dir)?;
    let size = (1200, 900);
    let pic = picture(problem, report, planners, seed, view, Some(executed));
    let mut files = Vec::new();
    files.extend(write_pair(dir, "scene", size, &|c| {
        figures::scene(c, &pic)
    })?);
    files.extend(write_pair(dir, "trees", size, &|c| {
        figures::trees(c, &pic)
    })?);
    let motion = Motion::from_positions(executed, period);
    let title = format!(
        "{}: executed by the simulated box, {} setpoints",
        problem.loaded.name,
        executed.len()
    );
    files.extend(write_pair(dir, "joints", size, &|c| {
        joints::figure(c, &motion, &UR3.limits, &title)
    })?);
    let scene = &problem.loaded.scene;
    let track = Track {
        label: "executed".into(),
        points: executed.iter().map(|q| world::flange(scene, q)).collect(),
        line: Line::solid(EXECUTED_PATH.alpha(160), 1.5),
    };
    let title = format!(
        "{}: executed by the simulated box, seed {seed}",
        problem.loaded.name
    );
    let (wr, ..) = write_gif(
        &dir.join("animation.gif"),
        problem,
        executed,
        period,
        title,
        Some(track),
        25,
        view,
        (800, 400),
    )?;
    files.push(wr);
    for f in &files {
        eprintln!(
            "plot: {} ({} bytes, {:.1} ms)",
            dir.join(&f.name).display(),
            f.bytes,
            f.ms
        );
    }
    Ok(())
}
