//! The trajectory's curves for the one certifier ([`crate::space::certify`]):
//! blends and straight stretches, evaluated in `f64`, handed over in `f32`.

use crate::kinematics::{DOF, Joints};
use crate::space::Curve;

/// Rounds a non-negative rate up to the next `f32`, so that it stays a bound.
fn up(x: f64) -> f32 {
    let r = x as f32;
    if f64::from(r) < x { r.next_up() } else { r }
}

/// The straight motion from `a` to `b`, both in `f64`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Segment {
    pub a: [f64; DOF],
    pub b: [f64; DOF],
}

impl Curve<DOF> for Segment {
    fn at(&self, t: f32) -> Joints {
        let t = f64::from(t);
        core::array::from_fn(|j| (self.a[j] + t * (self.b[j] - self.a[j])) as f32)
    }
    fn rate(&self) -> [f32; DOF] {
        core::array::from_fn(|j| up((self.b[j] - self.a[j]).abs()))
    }
}

/// The quadratic Bézier with control points `a`, `b`, `c`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Bezier {
    pub a: [f64; DOF],
    pub b: [f64; DOF],
    pub c: [f64; DOF],
}

impl Curve<DOF> for Bezier {
    fn at(&self, t: f32) -> Joints {
        let u = f64::from(t);
        let (w0, w1, w2) = ((1.0 - u) * (1.0 - u), 2.0 * u * (1.0 - u), u * u);
        core::array::from_fn(|j| (w0 * self.a[j] + w1 * self.b[j] + w2 * self.c[j]) as f32)
    }
    fn rate(&self) -> [f32; DOF] {
        // dq/du = 2(1−u)(b−a) + 2u(c−b): per joint at most twice the larger leg.
        core::array::from_fn(|j| {
            up(2.0
                * (self.b[j] - self.a[j])
                    .abs()
                    .max((self.c[j] - self.b[j]).abs()))
        })
    }
}
