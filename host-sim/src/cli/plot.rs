//! `urplan plot`, `urplan animate` and the `run --plot DIR` hook: plan with
//! the same code as `urplan plan`, time with the same code as
//! `plan --trajectory`, and write the pictures ([`crate::plot`]).

use std::path::{Path, PathBuf};

use clap::Args;
use urplan_core::kinematics::{Joints, UR3};

use super::args::{ProblemArgs, SpaceArg, SpaceChoice};
use super::output::{CliError, CliResult, err};
use crate::plot::camera::{DEFAULT_VIEW, parse_view};
use crate::plot::canvas::Line;
use crate::plot::files::{Written, picture, write_gif, write_pair};
use crate::plot::joints::{self, Motion};
use crate::plot::world::{self, EXECUTED_PATH, SHORTCUT_PATH, Track};
use crate::plot::{PlotError, figures};
use crate::problem::{PlanReport, Planners, Problem};
use crate::trajectory::{Rate, Timed, TrajSettings};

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
    #[arg(long, default_value = "125")]
    pub rate: Rate,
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
    #[arg(long, default_value = "125")]
    pub rate: Rate,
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

/// The timed trajectory of a joint path at `rate`, as `plan --trajectory` makes it.
fn timed(problem: &Problem, path: &[Joints], rate: Rate) -> Result<Timed, PlotError> {
    let settings = TrajSettings {
        rate,
        ..TrajSettings::default()
    };
    Timed::new(path, &problem.loaded.scene, &settings).map_err(PlotError::Trajectory)
}

fn print_written(files: &[Written]) {
    for f in files {
        println!("{:<16} {:>9} bytes  {:>8.1} ms", f.name, f.bytes, f.ms);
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
    let view = parse_view(&a.view)?;
    let problem = a.problem.problem()?;
    create_dir(&a.out)?;
    let mut planners = Planners::new();
    let report = problem.plan(a.seed, &mut planners);
    let pic = picture(&problem, &report, &planners, a.seed, view, None);
    let mut files = Vec::new();
    files.extend(write_pair(&a.out, "scene", size, &|c| {
        figures::scene(c, &pic)
    })?);
    files.extend(write_pair(&a.out, "trees", size, &|c| {
        figures::trees(c, &pic)
    })?);
    let solved = report.solved();
    if let (true, Some(path)) = (solved, report.path.joints()) {
        let sp = timed(&problem, path, a.rate)?.setpoints;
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
    if let Some(why) = &report.error {
        return Err(err(format!(
            "plot: planning failed ({why}); wrote scene and trees only"
        )));
    }
    if a.problem.space != SpaceArg::Joint {
        println!("joints: not drawn (point spaces have no joint trajectory)");
    }
    Ok(())
}

/// Runs `urplan animate`.
pub fn animate(a: AnimateArgs) -> CliResult {
    let size = parse_size(&a.size)?;
    let view = parse_view(&a.view)?;
    if !(1..=100).contains(&a.fps) {
        return Err(err(format!("--fps {}: must be within 1..100", a.fps)));
    }
    if a.problem.space != SpaceArg::Joint {
        return Err(err(
            "animate: --space must be joint (the arm moves its joints)",
        ));
    }
    let problem = a.problem.problem()?;
    let mut planners = Planners::new();
    let report = problem.plan(a.seed, &mut planners);
    let path = report
        .joint_path()
        .map_err(|why| err(format!("animate: planning failed: {why}")))?;
    let q = timed(&problem, path, a.rate)?.positions();
    let period = a.rate.period();
    let scene = &problem.loaded.scene;
    let track = Track {
        label: "planned".into(),
        points: world::flange_track(scene, path, 16),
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
        Some(v) => parse_view(v)?,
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
