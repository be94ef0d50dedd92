//! The trajectory's curves for the one certifier ([`crate::space::certify`]):
//! blends ([`Bezier`]) and straight stretches ([`Segment`]), defined in
//! `f64` and certified in their `f32` forms [`Blend`] and [`Approach`],
//! each with a proven allowance for its evaluation error (a Cortex-M4F has
//! no `f64` unit).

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
    /// `a + t·(b − a)` in `f64`, rounded to `f32`; exactly `a` and `b`
    /// (rounded) at the two ends, as [`Approach::at`] gives them.
    fn at(&self, t: f32) -> Joints {
        if t == 1.0 {
            return self.b.map(|x| x as f32);
        }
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

/// A blend for the certifier: the quadratic Bézier `a, b, c` of a [`Bezier`]
/// as `q(u) = b + (1−u)²·A + u²·C` (`A = a − b`, `C = c − b`), evaluated in
/// `f32` only.
///
/// # Error
///
/// With `ε = 2⁻²⁴`, take `da = fl(A)`, `dc = fl(C)` (stored), `v = fl(1 − u)`,
/// `w0 = fl(v·v)`, `w2 = fl(u·u)`, `s = fl(fl(w0·da) + fl(w2·dc))` and
/// `at(u) = fl(b + s)`, `b` exact (a waypoint). Each of `da`, `v`, `w0` and
/// the product carries a relative error of at most `ε` (`A` itself is one
/// `f64` difference, relative error `2⁻⁵³`), so `fl(w0·da) = (1−u)²A(1+θ)`
/// with `|θ| ≤ 5.0001ε`; likewise `fl(w2·dc) = u²C(1+θ')`, `|θ'| ≤ 3.0001ε`;
/// the sum adds `ε` of itself. Since `(1−u)² + u² ≤ 1`,
///
/// ```text
/// |s − ((1−u)²A + u²C)| ≤ 6.001ε·max(|A|, |C|) + 2⁻¹⁴⁰
///                       ≤ 3.001ε·rate + 2⁻¹⁴⁰,   rate = up(2·max(|A|, |C|))
/// ```
///
/// per joint, where `rate` is [`Bezier::rate`] (this curve's too); the
/// absolute term covers underflow (each of the four products and the sum is
/// off by at most 2⁻¹⁵⁰ when subnormal, `u²` by that times `|C|`, and legs
/// are far below 2⁸ rad). The last rounding, `fl(b + s)`, is the rounding of
/// the configuration to `f32` that every certified curve has (the `f64`
/// evaluation rounds once too).
///
/// [`Blend::allowance`] returns `2⁻²¹·rate + 2⁻¹²⁶` (rounded up), at least
/// 2.6 times that bound, per joint. Its motion bound in metres, added to the
/// floor (rounded up), makes a clearance measured at `at(u)` worth at least
/// the floor at the exact point of the Bézier, since clearance is
/// 1-Lipschitz in the motion; the margin of 2.6 absorbs the rounding of the
/// motion bound's sum (relative `6ε`). At `u = 0` and `u = 1`, `at` returns
/// `fl(a)` and `fl(c)`, the ends rounded once, as [`Bezier::at`] does, so
/// that the straight approaches share them bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Blend {
    a: Joints,
    b: Joints,
    c: Joints,
    da: Joints,
    dc: Joints,
    rate: [f32; DOF],
}

impl Blend {
    /// The `f32` form of `bz`, whose middle control point is a waypoint (an `f32`).
    pub(super) fn new(bz: &Bezier) -> Self {
        Blend {
            a: bz.a.map(|x| x as f32),
            b: bz.b.map(|x| x as f32),
            c: bz.c.map(|x| x as f32),
            da: core::array::from_fn(|j| (bz.a[j] - bz.b[j]) as f32),
            dc: core::array::from_fn(|j| (bz.c[j] - bz.b[j]) as f32),
            rate: bz.rate(),
        }
    }

    /// Per joint, a bound on how far `at(u)` may stray from the exact Bézier
    /// beyond its final rounding to `f32`, radians (see [`Blend`]).
    pub(super) fn allowance(&self) -> [f32; DOF] {
        const K: f32 = 1.0 / 2_097_152.0; // 2⁻²¹, exact
        self.rate.map(|r| (r * K + f32::MIN_POSITIVE).next_up())
    }
}

impl Curve<DOF> for Blend {
    fn at(&self, t: f32) -> Joints {
        if t == 0.0 {
            return self.a;
        }
        if t == 1.0 {
            return self.c;
        }
        let v = 1.0 - t;
        let (w0, w2) = (v * v, t * t);
        core::array::from_fn(|j| self.b[j] + (w0 * self.da[j] + w2 * self.dc[j]))
    }
    fn rate(&self) -> [f32; DOF] {
        self.rate
    }
}

/// A straight stretch for the certifier: the [`Segment`] `a → b` as
/// `q(t) = a + t·D` (`D = b − a`), evaluated in `f32` only.
///
/// # Error
///
/// With `ε = 2⁻²⁴`, take `a' = fl(a)`, `d = fl(D)` (stored; `D` is one `f64`
/// difference) and `at(t) = fl(a' + fl(t·d))`. Then `|a' − a| ≤ ε|a|`, and
/// `fl(t·d) = tD(1+θ)` with `|θ| ≤ 2.0001ε`, so per joint
///
/// ```text
/// |a' + fl(t·d) − (a + tD)| ≤ ε|a| + 2.0001ε|D| + 2⁻¹⁴⁸   (underflow, absolute)
/// ```
///
/// beyond the final rounding to `f32`, which every certified curve has.
/// [`Approach::allowance`] returns `2⁻²²·(|a'| + rate) + 2⁻¹²⁶` (rounded
/// up, `rate = up(|D|) ≥ |D|`), at least 1.99 times that bound, per joint;
/// as for [`Blend`], its motion bound added to the floor makes the measured
/// clearances certify the exact stretch. The ends are `fl(a)` and `fl(b)`
/// exactly, as [`Segment::at`] gives them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Approach {
    a: Joints,
    b: Joints,
    d: Joints,
    rate: [f32; DOF],
}

impl Approach {
    /// The `f32` form of `seg`.
    pub(super) fn new(seg: &Segment) -> Self {
        Approach {
            a: seg.a.map(|x| x as f32),
            b: seg.b.map(|x| x as f32),
            d: core::array::from_fn(|j| (seg.b[j] - seg.a[j]) as f32),
            rate: seg.rate(),
        }
    }

    /// Per joint, a bound on how far `at(t)` may stray from the exact
    /// stretch beyond its final rounding to `f32`, radians (see [`Approach`]).
    pub(super) fn allowance(&self) -> [f32; DOF] {
        const K: f32 = 1.0 / 4_194_304.0; // 2⁻²², exact
        core::array::from_fn(|j| {
            ((self.a[j].abs() + self.rate[j]) * K + f32::MIN_POSITIVE).next_up()
        })
    }
}

impl Curve<DOF> for Approach {
    fn at(&self, t: f32) -> Joints {
        if t == 0.0 {
            return self.a;
        }
        if t == 1.0 {
            return self.b;
        }
        core::array::from_fn(|j| self.a[j] + t * self.d[j])
    }
    fn rate(&self) -> [f32; DOF] {
        self.rate
    }
}
