//! Views of the world (z up, metres) and their projection into a panel of
//! pixels: three orthographic views and a perspective camera.

use urplan_core::geometry::Vec3;

use super::PlotError;
use super::canvas::Px;

/// Which way a panel looks at the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum View {
    /// Top: x right, y up the page (looking down -z).
    Top,
    /// Front: x right, z up (looking along +y).
    Front,
    /// Side: y right, z up (looking along -x).
    Side,
    /// Perspective from azimuth and elevation, degrees (azimuth from +x
    /// towards +y, elevation above the floor plane).
    Perspective {
        /// Degrees from +x towards +y.
        azimuth: f32,
        /// Degrees above the x–y plane.
        elevation: f32,
    },
}

/// The default perspective: from the front right, 30° up.
pub const DEFAULT_VIEW: (f32, f32) = (-50.0, 30.0);

impl View {
    /// The panel title.
    pub fn title(&self) -> String {
        match self {
            View::Top => "top (x-y)".into(),
            View::Front => "front (x-z)".into(),
            View::Side => "side (y-z)".into(),
            View::Perspective { azimuth, elevation } => {
                format!("perspective (azimuth {azimuth}, elevation {elevation} deg)")
            }
        }
    }
    /// Names of the horizontal and vertical axes (orthographic views).
    pub fn axis_names(&self) -> Option<(&'static str, &'static str)> {
        match self {
            View::Top => Some(("x (m)", "y (m)")),
            View::Front => Some(("x (m)", "z (m)")),
            View::Side => Some(("y (m)", "z (m)")),
            View::Perspective { .. } => None,
        }
    }
}

/// Parses `--view azimuth,elevation` (degrees): the elevation within ±89°.
pub fn parse_view(s: &str) -> Result<(f32, f32), PlotError> {
    let bad = |reason: String| PlotError::View {
        given: s.into(),
        reason,
    };
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 2 {
        return Err(bad(
            "expected AZIMUTH,ELEVATION in degrees, e.g. -50,30".into()
        ));
    }
    let az: f32 = parts[0]
        .parse()
        .map_err(|_| bad(format!("azimuth '{}' is not a number", parts[0])))?;
    let el: f32 = parts[1]
        .parse()
        .map_err(|_| bad(format!("elevation '{}' is not a number", parts[1])))?;
    if !az.is_finite() {
        return Err(bad("azimuth must be finite".into()));
    }
    if !(el.is_finite() && (-89.0..=89.0).contains(&el)) {
        return Err(bad(format!(
            "elevation must be within -89..89 degrees, got {el}"
        )));
    }
    Ok((az, el))
}

/// A projected point: pixel position and pixels per metre at its depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projected {
    /// Pixel position.
    pub px: Px,
    /// Pixels per metre at this point (constant in orthographic views).
    pub scale: f32,
    /// Distance along the viewing direction (larger = farther), metres.
    pub depth: f32,
}

/// A view fitted into a rectangle of pixels.
#[derive(Clone, Copy, Debug)]
pub struct Projector {
    /// The view.
    pub view: View,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    eye: Vec3,
    /// Pixels per unit of (u, v).
    s: f32,
    /// Pixel of (u, v) = (0, 0).
    origin: Px,
    /// The panel: x, y, width, height in pixels.
    pub rect: [f32; 4],
}

impl Projector {
    /// Fits `view` of the points `content` (world, metres) into `rect`
    /// (x, y, width, height pixels), keeping the aspect ratio (1 m is as
    /// long across as up) with `pad` pixels left free at each side.
    pub fn fit(view: View, content: &[Vec3], rect: [f32; 4], pad: f32) -> Self {
        let (lo, hi) = bounds(content);
        let centre = (lo + hi) * 0.5;
        let radius = ((hi - lo).norm() * 0.5).max(0.05);
        let (right, up, forward, eye) = match view {
            View::Top => (
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(0.0, 0.0, -1.0),
                Vec3::ZERO,
            ),
            View::Front => (
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::ZERO,
            ),
            View::Side => (
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(-1.0, 0.0, 0.0),
                Vec3::ZERO,
            ),
            View::Perspective { azimuth, elevation } => {
                let (az, el) = (azimuth.to_radians(), elevation.to_radians());
                let dir = Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
                let eye = centre + dir * (3.5 * radius);
                let forward = dir * -1.0;
                let right = normalize(forward.cross(Vec3::new(0.0, 0.0, 1.0)));
                let up = right.cross(forward);
                (right, up, forward, eye)
            }
        };
        let mut p = Self {
            view,
            right,
            up,
            forward,
            eye,
            s: 1.0,
            origin: (0.0, 0.0),
            rect,
        };
        let uv: Vec<(f32, f32)> = content.iter().filter_map(|&q| p.uv(q)).collect();
        let (mut u0, mut u1, mut v0, mut v1) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
        for &(u, v) in &uv {
            u0 = u0.min(u);
            u1 = u1.max(u);
            v0 = v0.min(v);
            v1 = v1.max(v);
        }
        if uv.is_empty() {
            (u0, u1, v0, v1) = (-1.0, 1.0, -1.0, 1.0);
        }
        let w = (rect[2] - 2.0 * pad).max(1.0);
        let h = (rect[3] - 2.0 * pad).max(1.0);
        p.s = (w / (u1 - u0).max(1e-6)).min(h / (v1 - v0).max(1e-6));
        let (uc, vc) = ((u0 + u1) * 0.5, (v0 + v1) * 0.5);
        let (cx, cy) = (rect[0] + rect[2] * 0.5, rect[1] + rect[3] * 0.5);
        p.origin = (cx - uc * p.s, cy + vc * p.s);
        p
    }

    /// `true` for the perspective view.
    pub fn is_perspective(&self) -> bool {
        matches!(self.view, View::Perspective { .. })
    }

    /// View-plane coordinates of a point (None behind the camera).
    fn uv(&self, p: Vec3) -> Option<(f32, f32)> {
        let d = p - self.eye;
        let (x, y) = (d.dot(self.right), d.dot(self.up));
        if self.is_perspective() {
            let z = d.dot(self.forward);
            (z > 1e-3).then(|| (x / z, y / z))
        } else {
            Some((x, y))
        }
    }

    /// Projects a world point; `None` behind the perspective camera.
    pub fn project(&self, p: Vec3) -> Option<Projected> {
        let d = p - self.eye;
        let depth = d.dot(self.forward);
        let (u, v) = self.uv(p)?;
        let scale = if self.is_perspective() {
            self.s / depth
        } else {
            self.s
        };
        Some(Projected {
            px: (self.origin.0 + u * self.s, self.origin.1 - v * self.s),
            scale,
            depth,
        })
    }

    /// Pixel of a world point (off the picture behind the camera).
    pub fn px(&self, p: Vec3) -> Px {
        self.project(p).map_or((f32::NAN, f32::NAN), |q| q.px)
    }

    /// The world coordinate along the horizontal axis at pixel column `x`
    /// and along the vertical axis at pixel row `y` (orthographic views).
    pub fn unproject_axes(&self, x: f32, y: f32) -> (f32, f32) {
        ((x - self.origin.0) / self.s, (self.origin.1 - y) / self.s)
    }

    /// Pixels per metre (orthographic views).
    pub fn scale(&self) -> f32 {
        self.s
    }
}

fn normalize(v: Vec3) -> Vec3 {
    let n = v.norm();
    if n > 0.0 { v * (1.0 / n) } else { v }
}

/// Componentwise bounds of points (a unit box around the origin when empty).
pub fn bounds(pts: &[Vec3]) -> (Vec3, Vec3) {
    let mut lo = Vec3::new(f32::MAX, f32::MAX, f32::MAX);
    let mut hi = Vec3::new(f32::MIN, f32::MIN, f32::MIN);
    for &p in pts.iter().filter(|p| p.is_finite()) {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    if lo.x > hi.x {
        return (Vec3::new(-0.5, -0.5, 0.0), Vec3::new(0.5, 0.5, 1.0));
    }
    (lo, hi)
}

/// The outline of a capsule's projection: the convex hull of its two end
/// discs (a stadium in an orthographic view; in perspective each end sphere
/// is drawn as a disc of its radius at its depth), `n` points an arc.
pub fn stadium(a: Projected, b: Projected, radius: f32, n: usize) -> Vec<Px> {
    let (ra, rb) = (radius * a.scale, radius * b.scale);
    let (dx, dy) = (b.px.0 - a.px.0, b.px.1 - a.px.1);
    let d = (dx * dx + dy * dy).sqrt();
    let circle = |c: Px, r: f32| -> Vec<Px> {
        (0..2 * n)
            .map(|k| {
                let t = std::f32::consts::PI * k as f32 / n as f32;
                (c.0 + r * t.cos(), c.1 + r * t.sin())
            })
            .collect()
    };
    if d <= (ra - rb).abs() + 1e-4 {
        return if ra >= rb {
            circle(a.px, ra)
        } else {
            circle(b.px, rb)
        };
    }
    // Outer tangents: the normal at angle ±phi from the a→b direction.
    let base = dy.atan2(dx);
    let phi = ((ra - rb) / d).clamp(-1.0, 1.0).acos();
    let mut out = Vec::with_capacity(2 * n + 2);
    // Arc on b from -phi to +phi (the far side of b).
    for k in 0..=n {
        let t = base - phi + 2.0 * phi * k as f32 / n as f32;
        out.push((b.px.0 + rb * t.cos(), b.px.1 + rb * t.sin()));
    }
    // Arc on a from +phi to 2π - phi (the far side of a).
    let span = 2.0 * std::f32::consts::PI - 2.0 * phi;
    for k in 0..=n {
        let t = base + phi + span * k as f32 / n as f32;
        out.push((a.px.0 + ra * t.cos(), a.px.1 + ra * t.sin()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orthographic_views_keep_the_axes() {
        let pts = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 2.0, 0.5)];
        let p = Projector::fit(View::Top, &pts, [0.0, 0.0, 100.0, 200.0], 0.0);
        let a = p.px(Vec3::new(0.0, 0.0, 0.0));
        let b = p.px(Vec3::new(1.0, 2.0, 0.0));
        assert!((b.0 - a.0 - 100.0).abs() < 1e-3 && (a.1 - b.1 - 200.0).abs() < 1e-3);
        let f = Projector::fit(View::Front, &pts, [0.0, 0.0, 100.0, 100.0], 0.0);
        assert!(f.px(Vec3::new(0.0, 0.0, 0.5)).1 < f.px(Vec3::new(0.0, 0.0, 0.0)).1);
    }

    #[test]
    fn a_capsule_projects_to_a_stadium() {
        let a = Projected {
            px: (0.0, 0.0),
            scale: 10.0,
            depth: 0.0,
        };
        let b = Projected {
            px: (50.0, 0.0),
            ..a
        };
        let s = stadium(a, b, 1.0, 8);
        for p in &s {
            // Every outline point is 10 px from the segment (0,0)-(50,0).
            let dx = p.0.clamp(0.0, 50.0) - p.0;
            assert!(((dx * dx + p.1 * p.1).sqrt() - 10.0).abs() < 1e-3, "{p:?}");
        }
        assert!(s.iter().any(|p| p.0 > 59.9) && s.iter().any(|p| p.0 < -9.9));
    }

    #[test]
    fn view_argument() {
        assert_eq!(parse_view("-50,30").ok(), Some((-50.0, 30.0)));
        let e = |v: &str| parse_view(v).unwrap_err().to_string();
        assert!(e("10").contains("AZIMUTH,ELEVATION"));
        assert!(e("10,95").contains("elevation"));
        assert!(e("x,5").contains("azimuth 'x'"));
    }
}
