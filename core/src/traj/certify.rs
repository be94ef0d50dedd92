//! Certified collision checks of a straight segment and of a quadratic Bézier.

use super::ClearanceModel;
use crate::kinematics::Joints;

/// A curve `u ∈ [0, 1] → q` in joint space, with a bound on how far the arm
/// can move per unit of `u`.
pub(super) trait Curve {
    /// The configuration at `u`, radians.
    fn at(&self, u: f64) -> [f64; 6];
    /// `max_u Σᵢ Rᵢ·|dqᵢ/du|`, metres per unit `u`.
    fn sweep_rate(&self, radii: &[f64; 6]) -> f64;
}

/// The straight segment from `a` to `b`.
pub(super) struct Line {
    pub a: [f64; 6],
    pub b: [f64; 6],
}

impl Curve for Line {
    fn at(&self, u: f64) -> [f64; 6] {
        core::array::from_fn(|j| self.a[j] + u * (self.b[j] - self.a[j]))
    }
    fn sweep_rate(&self, radii: &[f64; 6]) -> f64 {
        (0..6)
            .map(|j| radii[j] * (self.b[j] - self.a[j]).abs())
            .sum()
    }
}

/// The quadratic Bézier with control points `a`, `b`, `c`.
pub(super) struct Bezier {
    pub a: [f64; 6],
    pub b: [f64; 6],
    pub c: [f64; 6],
}

impl Curve for Bezier {
    fn at(&self, u: f64) -> [f64; 6] {
        let (w0, w1, w2) = ((1.0 - u) * (1.0 - u), 2.0 * u * (1.0 - u), u * u);
        core::array::from_fn(|j| w0 * self.a[j] + w1 * self.b[j] + w2 * self.c[j])
    }
    fn sweep_rate(&self, radii: &[f64; 6]) -> f64 {
        // dq/du = 2(1−u)(b−a) + 2u(c−b): per joint at most twice the larger leg.
        (0..6)
            .map(|j| {
                radii[j]
                    * 2.0
                    * (self.b[j] - self.a[j])
                        .abs()
                        .max((self.c[j] - self.b[j]).abs())
            })
            .sum()
    }
}

/// Converts a configuration to the `f32` the clearance model takes.
pub(super) fn to_f32(q: &[f64; 6]) -> Joints {
    core::array::from_fn(|j| q[j] as f32)
}

/// `true` when every point of `curve` is certified to have clearance above
/// `slack` metres: walks `u` from 0 by `(c − slack)/rate` where `c` is the
/// clearance just measured. Counts evaluations into `evals`; gives up (`false`)
/// after `budget` of them or at a clearance `≤ slack`.
pub(super) fn certify<M: ClearanceModel + ?Sized>(
    model: &M,
    curve: &impl Curve,
    radii: &[f64; 6],
    slack: f64,
    budget: u32,
    evals: &mut u32,
) -> bool {
    let rate = curve.sweep_rate(radii);
    let mut u = 0.0f64;
    let mut spent = 0u32;
    loop {
        if spent >= budget {
            return false;
        }
        spent += 1;
        *evals = evals.saturating_add(1);
        let c = f64::from(model.clearance(&to_f32(&curve.at(u))));
        if c.is_nan() || c <= slack {
            return false;
        }
        if rate <= 0.0 {
            return true;
        }
        u += (c - slack) / rate;
        if u >= 1.0 {
            return true;
        }
    }
}
