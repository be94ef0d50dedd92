//! `urplan plot`, `urplan animate` and `run --plot`: every file decodes
//! (PNG and GIF with their decoder crates, SVG as XML), sizes and frame
//! counts are as asked, pixels land where the projection says, the joint
//! curves stay inside their limit lines, and the bytes are the same twice.

use std::path::{Path, PathBuf};

use clap::Parser;
use serde_json::json;
use urplan_core::geometry::Vec3;
use urplan_host_sim::cli::plot;
use urplan_host_sim::cli::{Cli, Command};
use urplan_host_sim::plot::{anim, files, world};
use urplan_host_sim::problem::Planners;
use urplan_host_sim::trajectory::{Rate, Timed, TrajSettings};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("urplan-plot-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn parse(argv: &[&str]) -> Command {
    let mut v = vec!["urplan"];
    v.extend_from_slice(argv);
    Cli::try_parse_from(v).expect("arguments").command
}

fn run_plot(argv: &[&str]) -> Result<(), String> {
    match parse(argv) {
        Command::Plot(a) => plot::plot(a).map_err(|e| e.to_string()),
        other => panic!("{other:?}"),
    }
}

fn run_animate(argv: &[&str]) -> Result<(), String> {
    match parse(argv) {
        Command::Animate(a) => plot::animate(a).map_err(|e| e.to_string()),
        other => panic!("{other:?}"),
    }
}

/// Width, height and RGBA pixels of a PNG file, decoded by the `png` crate.
fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let f = std::fs::File::open(path).unwrap();
    let mut dec = png::Decoder::new(std::io::BufReader::new(f));
    dec.set_transformations(png::Transformations::EXPAND);
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let rgba = match info.color_type {
        png::ColorType::Rgba => buf,
        png::ColorType::Rgb => buf
            .chunks(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect(),
        other => panic!("{path:?}: colour type {other:?}"),
    };
    (info.width, info.height, rgba)
}

fn pixel(img: &(u32, u32, Vec<u8>), x: f32, y: f32) -> [u8; 3] {
    let (x, y) = (x.round() as usize, y.round() as usize);
    let i = 4 * (y * img.0 as usize + x);
    [img.2[i], img.2[i + 1], img.2[i + 2]]
}

/// Width and height attributes of an SVG file, parsed as XML.
fn svg_size(text: &str) -> (u32, u32) {
    let doc = roxmltree::Document::parse(text).expect("SVG is well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    let n = |a: &str| root.attribute(a).unwrap().parse().unwrap();
    (n("width"), n("height"))
}

/// Frames and their delays (centiseconds) of a GIF, decoded by the `gif` crate.
fn decode_gif(path: &Path) -> (u16, u16, Vec<u16>) {
    let f = std::fs::File::open(path).unwrap();
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(std::io::BufReader::new(f)).unwrap();
    let (w, h) = (dec.width(), dec.height());
    let mut delays = Vec::new();
    while let Some(frame) = dec.read_next_frame().unwrap() {
        // The first frame is whole; later ones hold the rectangle that changed.
        if delays.is_empty() {
            assert_eq!(
                (frame.left, frame.top, frame.width, frame.height),
                (0, 0, w, h)
            );
        }
        assert!(frame.left + frame.width <= w && frame.top + frame.height <= h);
        delays.push(frame.delay);
    }
    (w, h, delays)
}

#[test]
fn plot_files_decode_with_the_size_asked_and_the_same_bytes_twice() {
    let (a, b) = (tmp("twice-a"), tmp("twice-b"));
    for d in [&a, &b] {
        let out = d.to_str().unwrap();
        run_plot(&[
            "plot", "--scene", "exp2", "--seed", "3", "--out", out, "--size", "640x480", "--view",
            "-30,20",
        ])
        .unwrap();
    }
    for stem in ["scene", "trees", "joints"] {
        let png = decode_png(&a.join(format!("{stem}.png")));
        assert_eq!((png.0, png.1), (640, 480), "{stem}.png");
        let svg = std::fs::read_to_string(a.join(format!("{stem}.svg"))).unwrap();
        assert_eq!(svg_size(&svg), (640, 480), "{stem}.svg");
        for ext in ["svg", "png"] {
            let f = format!("{stem}.{ext}");
            assert_eq!(
                std::fs::read(a.join(&f)).unwrap(),
                std::fs::read(b.join(&f)).unwrap(),
                "{f} differs between two runs"
            );
        }
    }
    // The four views are there, by name.
    let svg = std::fs::read_to_string(a.join("scene.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    for v in ["top", "front", "side", "perspective"] {
        assert!(
            doc.descendants()
                .any(|n| n.attribute("id") == Some(&format!("view-{v}"))),
            "view {v}"
        );
    }
    assert!(svg.contains("azimuth -30, elevation 20"));
    for d in [a, b] {
        std::fs::remove_dir_all(d).ok();
    }
}

#[test]
fn point_space_plots_have_scene_and_trees() {
    let d = tmp("point3d");
    run_plot(&[
        "plot",
        "--scene",
        "exp1",
        "--space",
        "point3d",
        "--out",
        d.to_str().unwrap(),
        "--size",
        "400x300",
    ])
    .unwrap();
    for f in ["scene.png", "trees.png"] {
        let png = decode_png(&d.join(f));
        assert_eq!((png.0, png.1), (400, 300));
    }
    assert!(!d.join("joints.png").exists());
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn bad_arguments_are_one_line_errors() {
    let d = tmp("bad");
    let out = d.to_str().unwrap();
    let e = run_plot(&["plot", "--out", out, "--size", "10x10"]).unwrap_err();
    assert_eq!(e, "--size 10x10: width 10 is not within 16..8192 pixels");
    let e = run_plot(&["plot", "--out", out, "--size", "big"]).unwrap_err();
    assert!(e.contains("expected WIDTHxHEIGHT"), "{e}");
    let e = run_plot(&["plot", "--out", out, "--view", "30"]).unwrap_err();
    assert!(e.contains("AZIMUTH,ELEVATION"), "{e}");
    let gif = d.join("a.gif");
    let e = run_animate(&["animate", "--out", gif.to_str().unwrap(), "--fps", "0"]).unwrap_err();
    assert!(e.contains("--fps 0"), "{e}");
    std::fs::remove_dir_all(d).ok();
}

/// A scene with one box only, at a known place away from the arm's motion.
fn one_box_scene(dir: &Path) -> PathBuf {
    let s = &urplan_core::scenes::EXP1;
    let text = json!({
        "name": "onebox",
        "robot_base": s.robot_base,
        "margin": s.margin,
        "boxes": [{"name": "block", "min": [-0.6, 0.4, 0.0], "max": [-0.4, 0.6, 0.2]}],
        "start_q": s.start_q,
        "goal_position": s.goal_position,
        "goal_rotation": s.goal_rotation,
    });
    let path = dir.join("onebox.json");
    std::fs::write(&path, text.to_string()).unwrap();
    path
}

#[test]
fn pixels_of_a_one_box_scene_are_where_the_projection_puts_them() {
    let d = tmp("onebox");
    let scene = one_box_scene(&d);
    let scene = scene.to_str().unwrap();
    let out = d.join("out");
    run_plot(&[
        "plot",
        "--scene",
        scene,
        "--out",
        out.to_str().unwrap(),
        "--size",
        "800x600",
    ])
    .unwrap();
    let img = decode_png(&out.join("scene.png"));

    // The same projection the figure used.
    let args = match parse(&["plot", "--scene", scene, "--out", "x"]) {
        Command::Plot(a) => a,
        _ => unreachable!(),
    };
    let problem = args.problem.problem().unwrap();
    let mut planners = Planners::new();
    let report = problem.plan(1, &mut planners);
    let pic = files::picture(&problem, &report, &planners, 1, (-50.0, 30.0), None);
    let top = pic.projectors(800, 600)[0];

    let centre = top.px(Vec3::new(-0.5, 0.5, 0.2));
    assert_eq!(
        pixel(&img, centre.0, centre.1),
        [world::OBSTACLE.0, world::OBSTACLE.1, world::OBSTACLE.2],
        "box centre at {centre:?}"
    );
    // Near the panel's top-right corner: inside the fitting pad, so nothing drawn.
    let [x, y, w, _] = top.rect;
    let far = (x + w - 15.0, y + 30.0);
    let (u, v) = top.unproject_axes(far.0, far.1);
    assert!(
        (u - -0.5).abs() > 0.5 && (v - 0.5).abs() < 1.0,
        "({u}, {v}) is far from the box"
    );
    assert_eq!(
        pixel(&img, far.0, far.1),
        [255, 255, 255],
        "background at {far:?}"
    );
    // The start configuration's base, seen from above, is in the start colour.
    let base = top.px(problem.loaded.scene.base().origin);
    assert_eq!(
        pixel(&img, base.0, base.1),
        [world::START.0, world::START.1, world::START.2],
        "base at {base:?}"
    );
    std::fs::remove_dir_all(d).ok();
}

/// The points of one SVG polyline, pixels.
type Polyline = Vec<(f32, f32)>;

/// `(group id, every polyline's points)` of an SVG's `<g>` elements.
fn groups(svg: &str) -> Vec<(String, Vec<Polyline>)> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("g"))
        .filter_map(|g| {
            let id = g.attribute("id")?.to_string();
            let lines = g
                .children()
                .filter(|n| n.has_tag_name("polyline"))
                .map(|n| {
                    n.attribute("points")
                        .unwrap()
                        .split(' ')
                        .map(|p| {
                            let (x, y) = p.split_once(',').unwrap();
                            (x.parse().unwrap(), y.parse().unwrap())
                        })
                        .collect()
                })
                .collect();
            Some((id, lines))
        })
        .collect()
}

#[test]
fn joint_curves_stay_inside_their_limit_lines() {
    let d = tmp("joints");
    for (scene, rate) in [("exp1", "125"), ("exp3", "500")] {
        run_plot(&[
            "plot",
            "--scene",
            scene,
            "--rate",
            rate,
            "--out",
            d.to_str().unwrap(),
        ])
        .unwrap();
        let svg = std::fs::read_to_string(d.join("joints.svg")).unwrap();
        let gs = groups(&svg);
        let mut panels = 0;
        for (id, lines) in &gs {
            let Some(key) = id.strip_prefix("curve-") else {
                continue;
            };
            let limits = &gs
                .iter()
                .find(|(i, _)| i == &format!("limit-{key}"))
                .expect("limit group")
                .1;
            assert_eq!(limits.len(), 2, "{key}: two limit lines");
            let ys: Vec<f32> = limits.iter().map(|l| l[0].1).collect();
            let (top, bottom) = (ys[0].min(ys[1]), ys[0].max(ys[1]));
            assert!(bottom - top > 10.0, "{key}: limit lines apart");
            assert_eq!(lines.len(), 1);
            let curve = &lines[0];
            assert!(curve.len() > 100, "{key}: {} points", curve.len());
            // SVG coordinates are rounded to 0.1 px.
            for &(_, y) in curve {
                assert!(
                    y >= top - 0.1 && y <= bottom + 0.1,
                    "{scene} {key}: y {y} outside [{top}, {bottom}]"
                );
            }
            panels += 1;
        }
        assert_eq!(panels, 18, "q, qd, qdd of six joints");
    }
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn animation_has_ceil_duration_times_fps_plus_one_frames_and_the_same_bytes_twice() {
    let d = tmp("anim");
    let (a, b) = (d.join("a.gif"), d.join("b.gif"));
    for f in [&a, &b] {
        run_animate(&[
            "animate",
            "--scene",
            "exp3",
            "--seed",
            "2",
            "--rate",
            "500",
            "--fps",
            "10",
            "--size",
            "320x160",
            "--out",
            f.to_str().unwrap(),
        ])
        .unwrap();
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let (w, h, delays) = decode_gif(&a);
    assert_eq!((w, h), (320, 160));
    // The duration from the same plan, timed the same way.
    let args = match parse(&["animate", "--scene", "exp3", "--seed", "2", "--out", "x"]) {
        Command::Animate(a) => a,
        _ => unreachable!(),
    };
    let problem = args.problem.problem().unwrap();
    let mut planners = Planners::new();
    let report = problem.plan(2, &mut planners);
    let path = report.joint_path().unwrap();
    let settings = TrajSettings {
        rate: Rate::ESeries,
        ..TrajSettings::default()
    };
    let sp = Timed::new(path, &problem.loaded.scene, &settings)
        .unwrap()
        .setpoints;
    let period = Rate::ESeries.period();
    let duration = f64::from((sp.len() - 1) as f32 * period);
    let expect = (duration * 10.0).ceil() as usize + 1;
    assert_eq!(delays.len(), expect, "duration {duration} s at 10 fps");
    assert_eq!(anim::frame_count(duration as f32, 10), expect);
    // The first frame shows the start's clearance in its colour (top right box).
    let f = std::fs::File::open(&a).unwrap();
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(std::io::BufReader::new(f)).unwrap();
    let first = dec.read_next_frame().unwrap().unwrap();
    let i = 4 * (10 * 320 + (320 - 12));
    let c = problem
        .loaded
        .scene
        .clearance(&problem.loaded.start_q)
        .distance;
    let want = anim::clearance_color(c);
    assert_eq!(
        &first.buffer[i..i + 3],
        &[want.0, want.1, want.2],
        "clearance {c}"
    );
    // Evenly spaced frames, 0.1 s or a little less each.
    assert!(
        delays
            .iter()
            .all(|&c| c == delays[0] && (9..=10).contains(&c)),
        "{delays:?}"
    );
    std::fs::remove_dir_all(d).ok();
}

#[test]
fn run_plot_draws_what_the_box_executed() {
    let d = tmp("run");
    let argv = [
        "run",
        "--scene",
        "exp1",
        "--plot",
        d.to_str().unwrap(),
        "--view",
        "-70,35",
    ];
    let a = match parse(&argv) {
        Command::Run(a) => a,
        other => panic!("{other:?}"),
    };
    let done = urplan_host_sim::cli::run::execute(&a).unwrap();
    let executed = done.report.link.as_ref().unwrap().report.executed as usize;
    done.result().unwrap();
    for stem in ["scene", "trees", "joints"] {
        let png = decode_png(&d.join(format!("{stem}.png")));
        assert_eq!((png.0, png.1), (1200, 900));
        svg_size(&std::fs::read_to_string(d.join(format!("{stem}.svg"))).unwrap());
    }
    let svg = std::fs::read_to_string(d.join("scene.svg")).unwrap();
    assert!(svg.contains("flange path, executed"));
    let svg = std::fs::read_to_string(d.join("joints.svg")).unwrap();
    assert!(svg.contains(&format!("{executed} setpoints")));
    // One frame every 1/25 s (or a little less) over the executed setpoints at 125 Hz.
    let (_, _, delays) = decode_gif(&d.join("animation.gif"));
    let duration = f64::from((executed - 1) as f32 * 0.008);
    assert_eq!(delays.len(), (duration * 25.0).ceil() as usize + 1);
    std::fs::remove_dir_all(d).ok();
}
