//! The animation: the arm executing a timed motion, in the perspective view
//! and the top view, one GIF frame every `1/fps` seconds or a little less,
//! with the clearance of each frame as a number and a colour.

use std::borrow::Cow;
use std::collections::HashMap;

use urplan_core::geometry::Vec3;
use urplan_core::kinematics::Joints;

use super::PlotError;
use super::camera::{Projector, View};
use super::canvas::{Anchor, Canvas, Line, Raster, Rgba, TextSize};
use super::world::{self, GOAL, INK, Pose, Track};
use crate::scene_file::LoadedScene;

/// Clearance (beyond the margin) at and above which a frame is all green, metres.
pub const GREEN_AT: f32 = 0.10;

/// Number of frames for a motion of `duration` seconds at `fps`:
/// `ceil(duration × fps) + 1` (both ends included).
pub fn frame_count(duration: f32, fps: u32) -> usize {
    (f64::from(duration) * f64::from(fps)).ceil() as usize + 1
}

/// Colour of a clearance `c` (metres beyond the margin): green at
/// [`GREEN_AT`] and above, through yellow, to red at 0 (the margin), dark
/// red below; in 20 steps, so a whole animation needs few colours.
pub fn clearance_color(c: f32) -> Rgba {
    if c.is_nan() || c < 0.0 {
        return Rgba::rgb(120, 0, 0);
    }
    let t = ((c / GREEN_AT).min(1.0) * 20.0).round() / 20.0;
    if t >= 0.5 {
        let u = (t - 0.5) * 2.0; // yellow → green
        Rgba::rgb(
            (230.0 * (1.0 - u)).round() as u8,
            (200.0 - 30.0 * u).round() as u8,
            20,
        )
    } else {
        let u = t * 2.0; // red → yellow
        Rgba::rgb(230, (200.0 * u).round() as u8, 20)
    }
}

/// A motion sampled every `period` seconds from time 0.
pub struct Timed<'a> {
    /// Configurations, one a period.
    pub q: &'a [Joints],
    /// Seconds between samples.
    pub period: f32,
}

impl Timed<'_> {
    /// Duration, seconds.
    pub fn duration(&self) -> f32 {
        self.q.len().saturating_sub(1) as f32 * self.period
    }
    /// The configuration at time `t` (linear between samples, clamped).
    pub fn at(&self, t: f32) -> Joints {
        let n = self.q.len();
        if n == 0 {
            return [0.0; 6];
        }
        let x = (t / self.period).max(0.0);
        let k = (x.floor() as usize).min(n - 1);
        if k + 1 >= n {
            return self.q[n - 1];
        }
        urplan_core::space::lerp(&self.q[k], &self.q[k + 1], x - k as f32)
    }
}

/// What one animation shows.
pub struct Animation<'a> {
    /// The scene.
    pub loaded: &'a LoadedScene,
    /// The motion.
    pub motion: Timed<'a>,
    /// Title line.
    pub title: String,
    /// The planned flange track, drawn faint for reference.
    pub track: Option<Track>,
    /// Goal flange position, world.
    pub goal_point: Vec3,
    /// Frames per second.
    pub fps: u32,
    /// Perspective camera (azimuth, elevation), degrees.
    pub view: (f32, f32),
}

/// Frame times, seconds: `frame_count` evenly spaced from 0 to the duration.
pub fn frame_times(duration: f32, fps: u32) -> Vec<f32> {
    let n = frame_count(duration, fps);
    if n <= 1 {
        return vec![0.0];
    }
    (0..n)
        .map(|k| duration * k as f32 / (n - 1) as f32)
        .collect()
}

fn projectors(a: &Animation, w: u32, h: u32) -> [Projector; 2] {
    let scene = &a.loaded.scene;
    let step = (a.motion.q.len() / 40).max(1);
    let poses: Vec<Joints> = a
        .motion
        .q
        .iter()
        .step_by(step)
        .copied()
        .chain(a.motion.q.last().copied())
        .collect();
    let content = world::content(scene, &poses, &[a.goal_point]);
    let (w, h) = (w as f32, h as f32);
    let top = 48.0;
    let pw = (w - 18.0) * 0.58;
    let left = [6.0, top, pw, h - top - 6.0];
    let right = [12.0 + pw, top, w - 18.0 - pw, h - top - 6.0];
    let (azimuth, elevation) = a.view;
    [
        Projector::fit(
            View::Perspective { azimuth, elevation },
            &content,
            left,
            20.0,
        ),
        Projector::fit(View::Top, &content, right, 24.0),
    ]
}

/// Draws frame `t` (seconds) on `c`; returns the clearance shown.
pub fn frame(c: &mut dyn Canvas, a: &Animation, projs: &[Projector; 2], t: f32) -> f32 {
    let scene = &a.loaded.scene;
    let q = a.motion.at(t);
    let clearance = scene.clearance(&q).distance;
    let col = clearance_color(clearance);
    let (w, _) = c.size();
    c.text((8.0, 14.0), &a.title, TextSize::Normal, Anchor::Start, INK);
    c.text(
        (8.0, 34.0),
        &format!("t = {t:.2} s of {:.2} s", a.motion.duration()),
        TextSize::Normal,
        Anchor::Start,
        INK,
    );
    let label = format!("clearance {clearance:.4} m");
    let bw = label.len() as f32 * TextSize::Large.advance() + 16.0;
    let bx = w as f32 - bw - 8.0;
    c.rect(bx, 6.0, bw, 36.0, col, Some(Line::solid(INK, 1.0)));
    c.text(
        (bx + bw / 2.0, 24.0),
        &label,
        TextSize::Large,
        Anchor::Middle,
        INK,
    );
    for p in projs {
        world::panel_frame(c, p);
        let around = world::content(scene, &[q], &[]);
        world::floor(c, p, &around);
        world::obstacles(c, p, scene);
        if let Some(tr) = &a.track {
            world::track(c, p, tr);
        }
        let g = p.px(a.goal_point);
        c.circle(g, 4.0, GOAL);
        world::arm(
            c,
            p,
            scene,
            &Pose {
                q,
                fill: col,
                outline: Some(INK),
            },
        );
        world::panel_end(c, p);
    }
    clearance
}

fn gif_error(e: gif::EncodingError) -> PlotError {
    PlotError::Encode {
        format: "GIF",
        message: e.to_string(),
    }
}

/// The GIF file's bytes and the clearance of every frame. Frames are drawn
/// without anti-aliasing, so each holds only the colours drawn, and one
/// global palette covers the animation; more than 256 colours fall back to
/// per-frame NeuQuant quantisation.
pub fn gif(a: &Animation, w: u32, h: u32) -> Result<(Vec<u8>, Vec<f32>), PlotError> {
    let (Ok(w16), Ok(h16)) = (u16::try_from(w), u16::try_from(h)) else {
        return Err(PlotError::Picture {
            width: w,
            height: h,
        });
    };
    let projs = projectors(a, w, h);
    let times = frame_times(a.motion.duration(), a.fps);
    let mut frames = Vec::with_capacity(times.len());
    let mut clearances = Vec::with_capacity(times.len());
    for &t in &times {
        let mut r = Raster::new(w, h, false)?;
        clearances.push(frame(&mut r, a, &projs, t));
        frames.push(r.rgba());
    }
    // Delay in centiseconds (the GIF's unit) of the frames' spacing.
    let dt = if times.len() > 1 {
        times[1] - times[0]
    } else {
        0.0
    };
    let delay = (dt * 100.0).round().max(1.0) as u16;

    let mut palette: Vec<[u8; 3]> = Vec::new();
    let mut index: HashMap<[u8; 3], u8> = HashMap::new();
    let mut fits = true;
    'scan: for f in &frames {
        for px in f.chunks_exact(4) {
            let key = [px[0], px[1], px[2]];
            if let std::collections::hash_map::Entry::Vacant(e) = index.entry(key) {
                if palette.len() == 256 {
                    fits = false;
                    break 'scan;
                }
                e.insert(palette.len() as u8);
                palette.push(key);
            }
        }
    }
    let mut out = Vec::new();
    {
        let flat: Vec<u8> = if fits {
            palette.iter().flatten().copied().collect()
        } else {
            Vec::new()
        };
        let mut enc = gif::Encoder::new(&mut out, w16, h16, &flat).map_err(gif_error)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(gif_error)?;
        let mut prev: Option<Vec<u8>> = None;
        for mut f in frames {
            let mut frame = if fits {
                let buf: Vec<u8> = f
                    .chunks_exact(4)
                    .map(|p| index[&[p[0], p[1], p[2]]])
                    .collect();
                let sub = changed(prev.as_deref(), &buf, w as usize, h as usize);
                prev = Some(buf);
                sub
            } else {
                gif::Frame::from_rgba_speed(w16, h16, &mut f, 10)
            };
            frame.delay = delay;
            enc.write_frame(&frame).map_err(gif_error)?;
        }
    }
    Ok((out, clearances))
}

/// The frame of palette indices `cur` as the smallest rectangle that
/// differs from `prev` (the whole frame first; one pixel when nothing
/// changed), kept on screen under the next (GIF disposal "keep").
fn changed(prev: Option<&[u8]>, cur: &[u8], w: usize, h: usize) -> gif::Frame<'static> {
    let (mut x0, mut y0, mut x1, mut y1) = (0, 0, w, h);
    if let Some(p) = prev {
        (x0, y0, x1, y1) = (w, h, 0, 0);
        for y in 0..h {
            let row = y * w..(y + 1) * w;
            let (a, b) = (&p[row.clone()], &cur[row]);
            if a == b {
                continue;
            }
            let first = a.iter().zip(b).position(|(u, v)| u != v).unwrap_or(0);
            let last = w - a
                .iter()
                .rev()
                .zip(b.iter().rev())
                .position(|(u, v)| u != v)
                .unwrap_or(0);
            (x0, x1, y0, y1) = (x0.min(first), x1.max(last), y0.min(y), y + 1);
        }
        if x0 >= x1 {
            (x0, y0, x1, y1) = (0, 0, 1, 1);
        }
    }
    let mut buf = Vec::with_capacity((x1 - x0) * (y1 - y0));
    for y in y0..y1 {
        buf.extend_from_slice(&cur[y * w + x0..y * w + x1]);
    }
    gif::Frame {
        left: x0 as u16,
        top: y0 as u16,
        width: (x1 - x0) as u16,
        height: (y1 - y0) as u16,
        buffer: Cow::Owned(buf),
        dispose: gif::DisposalMethod::Keep,
        ..gif::Frame::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_count_and_times() {
        assert_eq!(frame_count(1.0, 25), 26);
        assert_eq!(frame_count(1.01, 25), 27);
        assert_eq!(frame_count(0.0, 25), 1);
        let t = frame_times(1.01, 25);
        assert_eq!(t.len(), 27);
        assert_eq!(t[0], 0.0);
        assert!((t[26] - 1.01).abs() < 1e-6);
        let d: Vec<f32> = t.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(d.iter().all(|x| (x - d[0]).abs() < 1e-5 && *x <= 0.04));
    }

    #[test]
    fn clearance_colours() {
        assert_eq!(clearance_color(0.5), clearance_color(GREEN_AT));
        let g = clearance_color(1.0);
        assert!(g.1 > 150 && g.0 == 0);
        let r = clearance_color(0.0);
        assert!(r.0 > 200 && r.1 == 0);
        assert_eq!(clearance_color(-0.01), Rgba::rgb(120, 0, 0));
        assert_eq!(clearance_color(f32::NAN), Rgba::rgb(120, 0, 0));
    }

    #[test]
    fn frames_after_the_first_hold_only_what_changed() {
        let a = vec![0u8; 12];
        let mut b = a.clone();
        b[5] = 1; // (1, 1) of a 4x3 frame
        b[10] = 2; // (2, 2)
        let f = changed(Some(&a), &b, 4, 3);
        assert_eq!((f.left, f.top, f.width, f.height), (1, 1, 2, 2));
        assert_eq!(&*f.buffer, &[1, 0, 0, 2]);
        let same = changed(Some(&a), &a, 4, 3);
        assert_eq!((same.width, same.height), (1, 1));
        let first = changed(None, &b, 4, 3);
        assert_eq!((first.width, first.height, first.buffer.len()), (4, 3, 12));
    }

    #[test]
    fn timed_interpolates() {
        let q = [[0.0; 6], [1.0; 6]];
        let m = Timed { q: &q, period: 0.5 };
        assert_eq!(m.duration(), 0.5);
        assert_eq!(m.at(0.25), [0.5; 6]);
        assert_eq!(m.at(9.0), [1.0; 6]);
    }
}
