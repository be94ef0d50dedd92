//! The four-view figures: `scene` (obstacles, arm at start, goal and every
//! waypoint, flange tracks) and `trees` (both planner trees over the scene).

use urplan_core::collision::Scene;
use urplan_core::geometry::Vec3;
use urplan_core::kinematics::Joints;

use super::camera::{Projector, View};
use super::canvas::{Anchor, Canvas, Rgba, TextSize};
use super::world::{self, GOAL, INK, OBSTACLE, Pose, START, Track, TreeDraw, WAYPOINT};
use crate::scene_file::MAX_BOXES;

/// Height of the title strip, pixels.
pub const TITLE_H: f32 = 30.0;
/// Height of the legend strip, pixels.
pub const LEGEND_H: f32 = 44.0;

/// Everything the figures show of one plan.
pub struct Picture<'a> {
    /// The scene.
    pub scene: &'a Scene<MAX_BOXES>,
    /// Title (scene name and how it was planned).
    pub title: String,
    /// Start configuration.
    pub start: Joints,
    /// Goal configuration reached (joint space), if any.
    pub goal_q: Option<Joints>,
    /// Goal flange position, world, metres.
    pub goal_point: Vec3,
    /// Intermediate configurations to draw faint (joint space).
    pub waypoints: Vec<Joints>,
    /// Flange tracks (raw, shortcut, executed...).
    pub tracks: Vec<Track>,
    /// The planner's trees.
    pub trees: Vec<TreeDraw>,
    /// A note under the title (e.g. how the trees are shown).
    pub note: Option<String>,
    /// Perspective camera (azimuth, elevation), degrees.
    pub view: (f32, f32),
}

impl Picture<'_> {
    /// The four projections of this picture on a `w`×`h` canvas.
    pub fn projectors(&self, w: u32, h: u32) -> [Projector; 4] {
        let mut poses = vec![self.start];
        poses.extend(self.goal_q);
        poses.extend(self.waypoints.iter().copied());
        let mut extra: Vec<Vec3> = self
            .tracks
            .iter()
            .flat_map(|t| t.points.iter().copied())
            .collect();
        extra.extend(self.trees.iter().flat_map(|t| t.nodes.iter().copied()));
        extra.push(self.goal_point);
        let content = world::content(self.scene, &poses, &extra);
        let rects = world::four_panels(w, h, TITLE_H, LEGEND_H);
        let (azimuth, elevation) = self.view;
        let views = [
            View::Top,
            View::Front,
            View::Side,
            View::Perspective { azimuth, elevation },
        ];
        std::array::from_fn(|i| Projector::fit(views[i], &content, rects[i], 34.0))
    }
}

fn title(c: &mut dyn Canvas, text: &str, note: Option<&str>) {
    c.text((8.0, 15.0), text, TextSize::Large, Anchor::Start, INK);
    if let Some(n) = note {
        let (w, _) = c.size();
        c.text(
            (w as f32 - 8.0, 15.0),
            n,
            TextSize::Normal,
            Anchor::End,
            INK,
        );
    }
}

fn markers(c: &mut dyn Canvas, p: &Projector, pic: &Picture) {
    let s = world::flange(pic.scene, &pic.start);
    c.circle(p.px(s), 4.5, START);
    let g = p.px(pic.goal_point);
    c.circle(g, 5.5, INK);
    c.circle(g, 4.0, GOAL);
}

/// The scene figure: four views of obstacles, floor, the arm at the start
/// (drawn last, on top), at the goal and faint at every waypoint, and the
/// flange tracks; a legend and the title.
pub fn scene(c: &mut dyn Canvas, pic: &Picture) {
    let (w, h) = c.size();
    title(c, &pic.title, None);
    let projs = pic.projectors(w, h);
    for p in &projs {
        c.begin(&format!("view-{}", view_id(&p.view)));
        world::panel_frame(c, p);
        let poses: Vec<Joints> = std::iter::once(pic.start).chain(pic.goal_q).collect();
        let around = world::content(pic.scene, &poses, &[]);
        world::floor(c, p, &around);
        world::obstacles(c, p, pic.scene);
        for q in &pic.waypoints {
            world::arm(
                c,
                p,
                pic.scene,
                &Pose {
                    q: *q,
                    fill: WAYPOINT,
                    outline: None,
                },
            );
        }
        if let Some(q) = pic.goal_q {
            world::arm(
                c,
                p,
                pic.scene,
                &Pose {
                    q,
                    fill: GOAL,
                    outline: Some(INK),
                },
            );
        }
        world::arm(
            c,
            p,
            pic.scene,
            &Pose {
                q: pic.start,
                fill: START,
                outline: Some(INK),
            },
        );
        for t in &pic.tracks {
            world::track(c, p, t);
        }
        markers(c, p, pic);
        world::panel_end(c, p);
        c.end();
    }
    let mut items = vec![
        ("start".to_string(), START, false),
        ("goal".to_string(), GOAL, false),
    ];
    if !pic.waypoints.is_empty() {
        items.push(("waypoints".into(), WAYPOINT, false));
    }
    items.extend(
        pic.tracks
            .iter()
            .map(|t| (t.label.clone(), t.line.color, true)),
    );
    items.push(("obstacles".into(), OBSTACLE, false));
    items.push(("floor (z = 0)".into(), world::FLOOR, false));
    legend_strip(c, &items);
}

fn legend_strip(c: &mut dyn Canvas, items: &[(String, Rgba, bool)]) {
    let (w, h) = c.size();
    world::legend(c, items, 10.0, h as f32 - LEGEND_H + 14.0, w as f32 - 10.0);
}

/// The trees figure: both trees over the scene in the four views, the arm
/// faint at start and goal, and the shortcut track.
pub fn trees(c: &mut dyn Canvas, pic: &Picture) {
    let (w, h) = c.size();
    title(c, &pic.title, pic.note.as_deref());
    let projs = pic.projectors(w, h);
    for p in &projs {
        c.begin(&format!("view-{}", view_id(&p.view)));
        world::panel_frame(c, p);
        let poses: Vec<Joints> = std::iter::once(pic.start).chain(pic.goal_q).collect();
        let around = world::content(pic.scene, &poses, &[]);
        world::floor(c, p, &around);
        world::obstacles(c, p, pic.scene);
        if let Some(q) = pic.goal_q {
            world::arm(
                c,
                p,
                pic.scene,
                &Pose {
                    q,
                    fill: GOAL.alpha(60),
                    outline: None,
                },
            );
        }
        world::arm(
            c,
            p,
            pic.scene,
            &Pose {
                q: pic.start,
                fill: START.alpha(60),
                outline: None,
            },
        );
        for t in &pic.trees {
            world::tree(c, p, t);
        }
        for t in &pic.tracks {
            world::track(c, p, t);
        }
        markers(c, p, pic);
        world::panel_end(c, p);
        c.end();
    }
    let mut items: Vec<(String, Rgba, bool)> = pic
        .trees
        .iter()
        .map(|t| {
            (
                format!("{} ({} nodes)", t.label, t.nodes.len()),
                t.color.alpha(255),
                true,
            )
        })
        .collect();
    items.extend(
        pic.tracks
            .iter()
            .map(|t| (t.label.clone(), t.line.color, true)),
    );
    items.push(("obstacles".into(), OBSTACLE, false));
    legend_strip(c, &items);
}

/// `top`, `front`, `side` or `perspective`: the SVG group of a panel.
pub fn view_id(v: &View) -> &'static str {
    match v {
        View::Top => "top",
        View::Front => "front",
        View::Side => "side",
        View::Perspective { .. } => "perspective",
    }
}
