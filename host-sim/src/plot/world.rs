//! The world in one panel: floor, obstacles, the arm as projected
//! capsules, flange tracks, trees, axes. Shared by every figure.

use urplan_core::collision::{Scene, Solid};
use urplan_core::geometry::{Aabb, Vec3};
use urplan_core::kinematics::{Joints, UR3};

use super::camera::{Projector, View, stadium};
use super::canvas::{Anchor, Canvas, Line, Rgba, TextSize};
use crate::scene_file::MAX_BOXES;

/// The arm at the start.
pub const START: Rgba = Rgba::rgb(31, 119, 180);
/// The arm at the goal.
pub const GOAL: Rgba = Rgba::rgb(255, 127, 14);
/// The arm at the path's intermediate waypoints (drawn faint).
pub const WAYPOINT: Rgba = Rgba(110, 110, 110, 70);
/// Obstacles (boxes).
pub const OBSTACLE: Rgba = Rgba::rgb(181, 164, 140);
/// Obstacle outlines.
pub const OBSTACLE_EDGE: Rgba = Rgba::rgb(110, 95, 78);
/// The floor (ground below z = 0, the perspective view's grid).
pub const FLOOR: Rgba = Rgba::rgb(232, 232, 224);
/// The flange's path as the planner found it.
pub const RAW_PATH: Rgba = Rgba::rgb(214, 39, 40);
/// The flange's path after shortcutting.
pub const SHORTCUT_PATH: Rgba = Rgba::rgb(44, 160, 44);
/// The flange's path as the simulated box executed it.
pub const EXECUTED_PATH: Rgba = Rgba::rgb(148, 103, 189);
/// The start tree.
pub const START_TREE: Rgba = Rgba(31, 119, 180, 150);
/// The goal tree.
pub const GOAL_TREE: Rgba = Rgba(255, 127, 14, 170);
/// Text and axes.
pub const INK: Rgba = Rgba::rgb(40, 40, 40);
/// Panel frames and ticks.
pub const FRAME: Rgba = Rgba::rgb(150, 150, 150);

/// A polyline in the world, with its legend label and style.
#[derive(Clone, Debug)]
pub struct Track {
    /// Legend label.
    pub label: String,
    /// Points, world frame, metres.
    pub points: Vec<Vec3>,
    /// Style.
    pub line: Line,
}

/// A tree drawn as its nodes' positions in the world and their parent links.
#[derive(Clone, Debug)]
pub struct TreeDraw {
    /// Legend label.
    pub label: String,
    /// Node positions, world, metres.
    pub nodes: Vec<Vec3>,
    /// Parent index of each node (a root is its own parent).
    pub parent: Vec<usize>,
    /// Colour of edges and nodes.
    pub color: Rgba,
}

/// One arm configuration to draw, with its fill colour and outline.
#[derive(Clone, Copy, Debug)]
pub struct Pose {
    /// Joint angles, radians.
    pub q: Joints,
    /// Fill.
    pub fill: Rgba,
    /// Outline (none for faint arms).
    pub outline: Option<Rgba>,
}

/// The flange position in the world at `q` (the core's FK).
pub fn flange<const B: usize>(scene: &Scene<B>, q: &Joints) -> Vec3 {
    urplan_core::collision::world_frames(&UR3.dh, scene.base(), q)[6].origin
}

/// The flange's path along straight joint-space segments of `path`
/// (each segment sampled `per_segment` times: a curve in the world).
pub fn flange_track<const B: usize>(
    scene: &Scene<B>,
    path: &[Joints],
    per_segment: usize,
) -> Vec<Vec3> {
    let mut out = Vec::new();
    for (i, w) in path.windows(2).enumerate() {
        let start = if i == 0 { 0 } else { 1 };
        for k in start..=per_segment {
            let t = k as f32 / per_segment as f32;
            let q = urplan_core::space::lerp(&w[0], &w[1], t);
            out.push(flange(scene, &q));
        }
    }
    if path.len() == 1 {
        out.push(flange(scene, &path[0]));
    }
    out
}

/// Half the side of the region around the robot base whose obstacles a
/// panel is fitted to, metres (the UR3 reaches 0.5 m; a 3 m floor slab
/// would otherwise shrink the arm to a few pixels).
pub const REACH: f32 = 0.75;

/// The points a panel must show for `scene` with the arm at `poses`: the
/// box corners within [`REACH`] of the base (boxes are clipped to it), the
/// capsules' ends ± their radius, and `extra`.
pub fn content(scene: &Scene<MAX_BOXES>, poses: &[Joints], extra: &[Vec3]) -> Vec<Vec3> {
    let mut pts = Vec::new();
    let o = scene.base().origin;
    let reach = Aabb::new(
        Vec3::new(o.x - REACH, o.y - REACH, o.z.min(0.0) - 0.05),
        Vec3::new(o.x + REACH, o.y + REACH, o.z + REACH),
    );
    for i in 0..scene.box_count() {
        // Oriented boxes and capsule obstacles by their world bounding boxes.
        if let Some(b) = scene.solid(i).map(|s| s.bounding_aabb()).as_ref() {
            let clipped = Aabb::new(b.min.max(reach.min), b.max.min(reach.max));
            if clipped.is_valid() {
                pts.extend(corners(&clipped));
            }
        }
    }
    for q in poses {
        if let Ok(caps) = scene.capsules(q) {
            for c in &caps {
                let r = Vec3::new(c.radius, c.radius, c.radius);
                pts.extend([c.a - r, c.a + r, c.b - r, c.b + r]);
            }
        }
    }
    let b = scene.base().origin;
    pts.push(Vec3::new(b.x, b.y, 0.0));
    pts.extend_from_slice(extra);
    pts
}

fn corners(b: &Aabb) -> [Vec3; 8] {
    let (l, h) = (b.min, b.max);
    [
        Vec3::new(l.x, l.y, l.z),
        Vec3::new(h.x, l.y, l.z),
        Vec3::new(h.x, h.y, l.z),
        Vec3::new(l.x, h.y, l.z),
        Vec3::new(l.x, l.y, h.z),
        Vec3::new(h.x, l.y, h.z),
        Vec3::new(h.x, h.y, h.z),
        Vec3::new(l.x, h.y, h.z),
    ]
}

/// Panel frame; clips what follows to the panel until [`panel_end`].
pub fn panel_frame(c: &mut dyn Canvas, p: &Projector) {
    let [x, y, w, h] = p.rect;
    c.rect(
        x,
        y,
        w,
        h,
        Rgba::rgb(255, 255, 255),
        Some(Line::solid(FRAME, 1.0)),
    );
    c.clip(Some([x + 1.0, y + 1.0, w - 2.0, h - 2.0]));
}

/// Ends the panel's clip; draws its title and (orthographic views) its axes on top.
pub fn panel_end(c: &mut dyn Canvas, p: &Projector) {
    c.clip(None);
    let [x, y, w, h] = p.rect;
    c.rect(x, y, w, 20.0, Rgba(255, 255, 255, 200), None);
    c.text(
        (x + 6.0, y + 10.0),
        &p.view.title(),
        TextSize::Normal,
        Anchor::Start,
        INK,
    );
    c.polygon(
        &[(x, y), (x + w, y), (x + w, y + h), (x, y + h)],
        Rgba(0, 0, 0, 0),
        Some(Line::solid(FRAME, 1.0)),
    );
    axes(c, p);
}

/// The floor: ground below z = 0 in the front and side views, a 0.1 m
/// grid under the content in the perspective view (the top view looks at
/// it, so it stays the background there).
pub fn floor(c: &mut dyn Canvas, p: &Projector, around: &[Vec3]) {
    let [x, y, w, h] = p.rect;
    match p.view {
        View::Front | View::Side => {
            let gy = p.px(Vec3::ZERO).1;
            if gy < y + h {
                let top = gy.max(y);
                c.rect(x + 1.0, top, w - 2.0, y + h - 1.0 - top, FLOOR, None);
                c.segment(
                    (x + 1.0, top),
                    (x + w - 1.0, top),
                    Line::solid(OBSTACLE_EDGE, 1.0),
                );
            }
        }
        View::Top => {}
        View::Perspective { .. } => {
            let (lo, hi) = super::camera::bounds(around);
            let step = 0.1;
            let (x0, x1) = (
                (lo.x / step).floor() * step - step,
                (hi.x / step).ceil() * step + step,
            );
            let (y0, y1) = (
                (lo.y / step).floor() * step - step,
                (hi.y / step).ceil() * step + step,
            );
            let quad = [
                p.px(Vec3::new(x0, y0, 0.0)),
                p.px(Vec3::new(x1, y0, 0.0)),
                p.px(Vec3::new(x1, y1, 0.0)),
                p.px(Vec3::new(x0, y1, 0.0)),
            ];
            c.polygon(&quad, FLOOR, None);
            let grid = Line::solid(Rgba::rgb(205, 205, 195), 1.0);
            let nx = ((x1 - x0) / step).round() as i32;
            let ny = ((y1 - y0) / step).round() as i32;
            for i in 0..=nx {
                let gx = x0 + i as f32 * step;
                c.segment(
                    p.px(Vec3::new(gx, y0, 0.0)),
                    p.px(Vec3::new(gx, y1, 0.0)),
                    grid,
                );
            }
            for j in 0..=ny {
                let gy = y0 + j as f32 * step;
                c.segment(
                    p.px(Vec3::new(x0, gy, 0.0)),
                    p.px(Vec3::new(x1, gy, 0.0)),
                    grid,
                );
            }
            // World axes at the origin, 0.2 m.
            let o = p.px(Vec3::ZERO);
            for (v, name, col) in [
                (Vec3::new(0.2, 0.0, 0.0), "x", Rgba::rgb(200, 30, 30)),
                (Vec3::new(0.0, 0.2, 0.0), "y", Rgba::rgb(30, 150, 30)),
                (Vec3::new(0.0, 0.0, 0.2), "z", Rgba::rgb(30, 60, 200)),
            ] {
                let e = p.px(v);
                c.segment(o, e, Line::solid(col, 2.0));
                c.text((e.0 + 4.0, e.1), name, TextSize::Small, Anchor::Start, col);
            }
        }
    }
}

/// The boxes of the scene, farthest first: opaque rectangles in the
/// orthographic views, the six faces (shaded by orientation, a little
/// transparent) in the perspective view; then the oriented boxes and
/// capsule obstacles ([`solids`]).
pub fn obstacles(c: &mut dyn Canvas, p: &Projector, scene: &Scene<MAX_BOXES>) {
    // Boxes lying on or under the floor (z ≤ 0: a floor slab) first, then
    // the rest farthest first (by their nearest corner in the orthographic
    // views, by their centre in perspective).
    let mut boxes: Vec<(bool, f32, Aabb)> = (0..scene.box_count())
        .filter_map(|i| scene.box_at(i).copied())
        .map(|b| {
            let d = if p.is_perspective() {
                p.project(b.center()).map_or(f32::MAX, |q| q.depth)
            } else {
                nearest_depth(p, &b)
            };
            (b.max.z > 0.0, d, b)
        })
        .collect();
    boxes.sort_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)));
    let edge = Some(Line::solid(OBSTACLE_EDGE, 1.0));
    for (_, _, b) in boxes {
        if p.is_perspective() {
            let k = corners(&b);
            // Faces as corner indices, with a shade factor (top lightest).
            let faces: [([usize; 4], f32); 6] = [
                ([0, 1, 2, 3], 0.7),
                ([4, 5, 6, 7], 1.08),
                ([0, 1, 5, 4], 0.85),
                ([3, 2, 6, 7], 0.85),
                ([0, 3, 7, 4], 0.95),
                ([1, 2, 6, 5], 0.95),
            ];
            let mut fs: Vec<(f32, [usize; 4], f32)> = faces
                .iter()
                .map(|&(f, shade)| {
                    let centre = (k[f[0]] + k[f[1]] + k[f[2]] + k[f[3]]) * 0.25;
                    let d = p.project(centre).map_or(f32::MAX, |q| q.depth);
                    (d, f, shade)
                })
                .collect();
            fs.sort_by(|a, b| b.0.total_cmp(&a.0));
            for (_, f, shade) in fs {
                let pts: Vec<_> = f.iter().map(|&i| p.px(k[i])).collect();
                c.polygon(&pts, shaded(OBSTACLE, shade).alpha(215), edge);
            }
        } else {
            let k = corners(&b);
            let pts: Vec<_> = k.iter().map(|&v| p.px(v)).collect();
            let (mut x0, mut x1, mut y0, mut y1) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
            for q in &pts {
                x0 = x0.min(q.0);
                x1 = x1.max(q.0);
                y0 = y0.min(q.1);
                y1 = y1.max(q.1);
            }
            c.rect(
                x0,
                y0,
                (x1 - x0).max(1.0),
                (y1 - y0).max(1.0),
                OBSTACLE,
                edge,
            );
        }
    }
    solids(c, p, scene);
}

/// The oriented boxes, capsules and cylinders of the scene, farthest first
/// (by their centre), after the axis-aligned boxes: an oriented box as the
/// convex hull of its projected corners (its silhouette), a capsule (or
/// sphere) as its projected stadium, a cylinder as the hull of its rims.
pub fn solids(c: &mut dyn Canvas, p: &Projector, scene: &Scene<MAX_BOXES>) {
    let mut items: Vec<(f32, Vec<(f32, f32)>)> = Vec::new();
    for i in 0..scene.box_count() {
        match scene.solid(i) {
            Some(Solid::Obb(b)) => {
                let d = p.project(b.center).map_or(f32::MAX, |q| q.depth);
                let pts: Vec<(f32, f32)> = b.corners().iter().map(|&v| p.px(v)).collect();
                items.push((d, hull(pts)));
            }
            Some(Solid::Capsule(cap)) => {
                if let (Some(a), Some(b)) = (p.project(cap.a), p.project(cap.b)) {
                    items.push((0.5 * (a.depth + b.depth), stadium(a, b, cap.radius, 10)));
                }
            }
            Some(Solid::Cylinder(cy)) => {
                // The hull of its two rims, 16 points each: its silhouette.
                let d = p.project(cy.center).map_or(f32::MAX, |q| q.depth);
                let rims = (0..32).map(|k| {
                    let th = (k % 16) as f32 * std::f32::consts::TAU / 16.0;
                    let z = if k < 16 {
                        cy.half_height
                    } else {
                        -cy.half_height
                    };
                    let [u, v, w] = cy.axes;
                    p.px(cy.center
                        + u * (cy.radius * th.cos())
                        + v * (cy.radius * th.sin())
                        + w * z)
                });
                items.push((d, hull(rims.collect())));
            }
            _ => {}
        }
    }
    items.sort_by(|a, b| b.0.total_cmp(&a.0));
    let edge = Some(Line::solid(OBSTACLE_EDGE, 1.0));
    for (_, poly) in items {
        c.polygon(&poly, OBSTACLE.alpha(215), edge);
    }
}

/// Convex hull of points (Andrew's monotone chain), counter-clockwise.
fn hull(mut pts: Vec<(f32, f32)>) -> Vec<(f32, f32)> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let cross = |o: (f32, f32), a: (f32, f32), b: (f32, f32)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut h: Vec<(f32, f32)> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let iter: Vec<(f32, f32)> = if pass == 0 {
            pts.clone()
        } else {
            pts.iter().rev().copied().collect()
        };
        for q in iter {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

fn nearest_depth(p: &Projector, b: &Aabb) -> f32 {
    corners(b)
        .iter()
        .filter_map(|&v| p.project(v))
        .map(|q| q.depth)
        .fold(f32::MAX, f32::min)
}

fn shaded(c: Rgba, f: f32) -> Rgba {
    let s = |v: u8| (f32::from(v) * f).round().clamp(0.0, 255.0) as u8;
    Rgba(s(c.0), s(c.1), s(c.2), c.3)
}

/// The arm at `pose`: every capsule as its projected stadium, farthest first.
pub fn arm(c: &mut dyn Canvas, p: &Projector, scene: &Scene<MAX_BOXES>, pose: &Pose) {
    let Ok(caps) = scene.capsules(&pose.q) else {
        return;
    };
    let mut items: Vec<(f32, Vec<(f32, f32)>)> = caps
        .iter()
        .filter_map(|cap| {
            let a = p.project(cap.a)?;
            let b = p.project(cap.b)?;
            Some((0.5 * (a.depth + b.depth), stadium(a, b, cap.radius, 10)))
        })
        .collect();
    items.sort_by(|a, b| b.0.total_cmp(&a.0));
    let outline = pose.outline.map(|o| Line::solid(o, 1.0));
    for (_, poly) in items {
        c.polygon(&poly, pose.fill, outline);
    }
}

/// A world polyline.
pub fn track(c: &mut dyn Canvas, p: &Projector, t: &Track) {
    let pts: Vec<_> = t.points.iter().map(|&v| p.px(v)).collect();
    c.polyline(&pts, t.line);
}

/// A tree: its edges, then its nodes as dots.
pub fn tree(c: &mut dyn Canvas, p: &Projector, t: &TreeDraw) {
    let line = Line::solid(t.color, 1.0);
    for (i, &par) in t.parent.iter().enumerate() {
        if par != i && par < t.nodes.len() {
            c.segment(p.px(t.nodes[par]), p.px(t.nodes[i]), line);
        }
    }
    for &n in &t.nodes {
        c.circle(p.px(n), 1.8, t.color);
    }
}

/// A "nice" tick step (1, 2, 2.5 or 5 times a power of ten) giving about `n` ticks over `span`.
pub fn nice_step(span: f32, n: f32) -> f32 {
    let raw = (span / n).max(1e-9);
    let mag = 10f32.powf(raw.log10().floor());
    for m in [1.0, 2.0, 2.5, 5.0, 10.0] {
        if m * mag >= raw {
            return m * mag;
        }
    }
    10.0 * mag
}

/// A tick label: as few decimals as the step needs (`-0` printed as `0`).
pub fn tick_label(v: f32, step: f32) -> String {
    let dec = (0..6)
        .find(|&d| {
            let m = step * 10f32.powi(d);
            (m - m.round()).abs() < 1e-3 * m.max(1.0)
        })
        .unwrap_or(6) as usize;
    let s = format!("{v:.dec$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|ch| ch == '0' || ch == '.')
    {
        format!("{:.dec$}", 0.0)
    } else {
        s
    }
}

/// Metre ticks along the bottom and left edges of an orthographic panel, and the axis names.
pub fn axes(c: &mut dyn Canvas, p: &Projector) {
    let Some((hn, vn)) = p.view.axis_names() else {
        return;
    };
    let [x, y, w, h] = p.rect;
    let (u0, v0) = p.unproject_axes(x, y + h);
    let (u1, v1) = p.unproject_axes(x + w, y);
    let tick = Line::solid(FRAME, 1.0);
    let step = nice_step(u1 - u0, 6.0);
    let mut k = (u0 / step).ceil() as i32;
    while (k as f32) * step <= u1 {
        let u = k as f32 * step;
        let px = x + (u - u0) * p.scale();
        if px > x + 14.0 && px < x + w - 14.0 {
            c.segment((px, y + h), (px, y + h - 5.0), tick);
            c.text(
                (px, y + h - 11.0),
                &tick_label(u, step),
                TextSize::Small,
                Anchor::Middle,
                INK,
            );
        }
        k += 1;
    }
    let step = nice_step(v1 - v0, 6.0);
    let mut k = (v0 / step).ceil() as i32;
    while (k as f32) * step <= v1 {
        let v = k as f32 * step;
        let py = y + h - (v - v0) * p.scale();
        if py > y + 40.0 && py < y + h - 20.0 {
            c.segment((x, py), (x + 5.0, py), tick);
            c.text(
                (x + 8.0, py),
                &tick_label(v, step),
                TextSize::Small,
                Anchor::Start,
                INK,
            );
        }
        k += 1;
    }
    c.text(
        (x + w - 6.0, y + h - 24.0),
        hn,
        TextSize::Small,
        Anchor::End,
        INK,
    );
    c.text((x + 8.0, y + 28.0), vn, TextSize::Small, Anchor::Start, INK);
}

/// A legend row of coloured swatches with labels, starting at `(x, y)`;
/// wraps to a new row before `max_x`.
pub fn legend(c: &mut dyn Canvas, items: &[(String, Rgba, bool)], x: f32, y: f32, max_x: f32) {
    let (mut cx, mut cy) = (x, y);
    for (label, col, is_line) in items {
        let width = 22.0 + label.len() as f32 * TextSize::Normal.advance() + 18.0;
        if cx + width > max_x && cx > x {
            cx = x;
            cy += 18.0;
        }
        if *is_line {
            c.segment((cx, cy), (cx + 16.0, cy), Line::solid(*col, 3.0));
        } else {
            c.rect(cx, cy - 6.0, 16.0, 12.0, *col, Some(Line::solid(INK, 0.5)));
        }
        c.text((cx + 22.0, cy), label, TextSize::Normal, Anchor::Start, INK);
        cx += width;
    }
}

/// The four panels of a figure below a `title_h` title strip and above a
/// `legend_h` legend strip: top, front (upper row), side, perspective.
pub fn four_panels(w: u32, h: u32, title_h: f32, legend_h: f32) -> [[f32; 4]; 4] {
    let (w, h) = (w as f32, h as f32);
    let gap = 6.0;
    let pw = (w - 3.0 * gap) / 2.0;
    let ph = ((h - title_h - legend_h - gap) / 2.0).max(10.0);
    let r = |col: f32, row: f32| [gap + col * (pw + gap), title_h + row * (ph + gap), pw, ph];
    [r(0.0, 0.0), r(1.0, 0.0), r(0.0, 1.0), r(1.0, 1.0)]
}
