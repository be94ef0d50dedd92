//! The joint figure: q, q̇ and q̈ of every joint against time, one panel a
//! joint and quantity, with the UR3's limits drawn as dashed lines.

use urplan_core::kinematics::{DOF, JointLimits, Joints};
use urplan_core::traj::Setpoint;

use super::canvas::{Anchor, Canvas, Line, Px, Rgba, TextSize};
use super::world::{FRAME, INK, nice_step, tick_label};

/// One quantity of every joint sampled in time.
#[derive(Clone, Debug, Default)]
pub struct Series {
    /// Sample times, seconds.
    pub t: Vec<f32>,
    /// Values of the six joints at each time.
    pub v: Vec<Joints>,
}

/// Positions, velocities and accelerations of a motion.
#[derive(Clone, Debug, Default)]
pub struct Motion {
    /// q, radians.
    pub q: Series,
    /// q̇, rad/s.
    pub qd: Series,
    /// q̈, rad/s².
    pub qdd: Series,
}

/// Curve colours of the six joints.
pub const JOINT_COLORS: [Rgba; DOF] = [
    Rgba::rgb(31, 119, 180),
    Rgba::rgb(255, 127, 14),
    Rgba::rgb(44, 160, 44),
    Rgba::rgb(148, 103, 189),
    Rgba::rgb(140, 86, 75),
    Rgba::rgb(227, 119, 194),
];
/// Limit lines.
pub const LIMIT: Rgba = Rgba::rgb(214, 39, 40);

fn diff(s: &Series) -> Series {
    let mut out = Series::default();
    for k in 1..s.t.len() {
        let h = s.t[k] - s.t[k - 1];
        if h <= 0.0 {
            continue;
        }
        out.t.push(0.5 * (s.t[k] + s.t[k - 1]));
        out.v
            .push(std::array::from_fn(|j| (s.v[k][j] - s.v[k - 1][j]) / h));
    }
    out
}

impl Motion {
    /// From a trajectory's setpoints: q and q̇ as streamed, q̈ as the mean
    /// acceleration over each period (q̇ differences, at mid-period).
    pub fn from_setpoints(sp: &[Setpoint]) -> Self {
        let q = Series {
            t: sp.iter().map(|s| s.t).collect(),
            v: sp.iter().map(|s| s.q).collect(),
        };
        let qd = Series {
            t: q.t.clone(),
            v: sp.iter().map(|s| s.qd).collect(),
        };
        let qdd = diff(&qd);
        Self { q, qd, qdd }
    }

    /// From positions alone, one every `period` seconds (what a control box
    /// executed): q̇ and q̈ by finite differences.
    pub fn from_positions(q: &[Joints], period: f32) -> Self {
        let q = Series {
            t: (0..q.len()).map(|k| k as f32 * period).collect(),
            v: q.to_vec(),
        };
        let qd = diff(&q);
        let qdd = diff(&qd);
        Self { q, qd, qdd }
    }
}

/// Which quantity a row shows: name, unit, SVG id part.
const ROWS: [(&str, &str, &str); 3] = [
    ("q", "rad", "q"),
    ("qd", "rad/s", "qd"),
    ("qdd", "rad/s^2", "qdd"),
];

/// Draws the figure: 3 rows (q, q̇, q̈) × 6 joints. Each panel's curve is
/// the SVG group `curve-<row>-<joint>` (joint 1..6) and its two limit lines
/// the group `limit-<row>-<joint>`.
pub fn figure(c: &mut dyn Canvas, m: &Motion, limits: &JointLimits, title: &str) {
    let (w, h) = c.size();
    let (w, h) = (w as f32, h as f32);
    c.text((8.0, 15.0), title, TextSize::Large, Anchor::Start, INK);
    c.text(
        (w - 8.0, 15.0),
        "dashed: UR3 joint limits",
        TextSize::Normal,
        Anchor::End,
        LIMIT,
    );
    let top = 34.0;
    let (gap_x, gap_y) = (8.0, 10.0);
    let pw = (w - 7.0 * gap_x) / 6.0;
    let ph = (h - top - 3.0 * gap_y - 4.0) / 3.0;
    let t_end = m.q.t.last().copied().unwrap_or(0.0).max(1e-3);
    for (row, (name, unit, id)) in ROWS.iter().enumerate() {
        let series = match row {
            0 => &m.q,
            1 => &m.qd,
            _ => &m.qdd,
        };
        for j in 0..DOF {
            let (lo, hi) = match row {
                0 => (limits.position[j][0], limits.position[j][1]),
                1 => (-limits.velocity[j], limits.velocity[j]),
                _ => (-limits.acceleration[j], limits.acceleration[j]),
            };
            let (mut y0, mut y1) = (lo, hi);
            for v in &series.v {
                if v[j].is_finite() {
                    y0 = y0.min(v[j]);
                    y1 = y1.max(v[j]);
                }
            }
            let pad = 0.08 * (y1 - y0).max(1e-6);
            let (y0, y1) = (y0 - pad, y1 + pad);
            let rect = [
                gap_x + j as f32 * (pw + gap_x),
                top + row as f32 * (ph + gap_y),
                pw,
                ph,
            ];
            let plot = PlotArea::new(rect, (0.0, t_end), (y0, y1));
            c.begin(&format!("panel-{id}-{}", j + 1));
            c.rect(
                rect[0],
                rect[1],
                rect[2],
                rect[3],
                Rgba::rgb(255, 255, 255),
                Some(Line::solid(FRAME, 1.0)),
            );
            plot.ticks(c);
            c.begin(&format!("limit-{id}-{}", j + 1));
            for lim in [lo, hi] {
                c.segment(
                    plot.px(0.0, lim),
                    plot.px(t_end, lim),
                    Line::dashed(LIMIT, 1.2),
                );
            }
            c.end();
            let pts: Vec<Px> = series
                .t
                .iter()
                .zip(&series.v)
                .map(|(&t, v)| plot.px(t, v[j]))
                .collect();
            c.begin(&format!("curve-{id}-{}", j + 1));
            c.polyline(&pts, Line::solid(JOINT_COLORS[j], 1.5));
            c.end();
            let label = format!("{name}{} ({unit})", j + 1);
            c.text(
                (rect[0] + pw - 5.0, rect[1] + 9.0),
                &label,
                TextSize::Small,
                Anchor::End,
                INK,
            );
            c.end();
        }
    }
    c.text(
        (w - 8.0, h - 6.0),
        "t (s)",
        TextSize::Small,
        Anchor::End,
        INK,
    );
}

/// A panel's data-to-pixel map, with room for tick labels inside.
struct PlotArea {
    x: (f32, f32),
    y: (f32, f32),
    inner: [f32; 4],
}

impl PlotArea {
    fn new(rect: [f32; 4], x: (f32, f32), y: (f32, f32)) -> Self {
        let inner = [
            rect[0] + 34.0,
            rect[1] + 16.0,
            rect[2] - 40.0,
            rect[3] - 30.0,
        ];
        Self { x, y, inner }
    }
    fn px(&self, x: f32, y: f32) -> Px {
        let [ix, iy, iw, ih] = self.inner;
        (
            ix + (x - self.x.0) / (self.x.1 - self.x.0) * iw,
            iy + ih - (y - self.y.0) / (self.y.1 - self.y.0) * ih,
        )
    }
    fn ticks(&self, c: &mut dyn Canvas) {
        let tick = Line::solid(FRAME, 1.0);
        let grid = Line::solid(Rgba::rgb(235, 235, 235), 1.0);
        let [ix, iy, iw, ih] = self.inner;
        let step = nice_step(self.x.1 - self.x.0, 4.0);
        let mut k = 0;
        while k as f32 * step <= self.x.1 + 1e-6 {
            let t = k as f32 * step;
            let (px, _) = self.px(t, self.y.0);
            c.segment((px, iy), (px, iy + ih), grid);
            c.segment((px, iy + ih), (px, iy + ih + 4.0), tick);
            c.text(
                (px, iy + ih + 10.0),
                &tick_label(t, step),
                TextSize::Small,
                Anchor::Middle,
                INK,
            );
            k += 1;
        }
        let step = nice_step(self.y.1 - self.y.0, 5.0);
        let mut k = (self.y.0 / step).ceil() as i32;
        while k as f32 * step <= self.y.1 {
            let v = k as f32 * step;
            let (_, py) = self.px(self.x.0, v);
            c.segment((ix, py), (ix + iw, py), grid);
            c.segment((ix - 4.0, py), (ix, py), tick);
            c.text(
                (ix - 5.0, py),
                &tick_label(v, step),
                TextSize::Small,
                Anchor::End,
                INK,
            );
            k += 1;
        }
    }
}
