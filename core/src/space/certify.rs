//! The one certified motion check: any curve, any space, one rule.
//!
//! # The rule
//!
//! A curve `t ∈ [0, 1] → q(t)` comes with a per-coordinate bound `rᵢ` of
//! `|dqᵢ/dt|` ([`Curve::rate`]); the space turns it into metres,
//! `L = motion_bound(0, r)`: no point of the robot moves more than
//! `L·|t' − t|` between `q(t)` and `q(t')`. Clearance is 1-Lipschitz in
//! that motion (it is a distance), so a point measured with clearance `c`
//! certifies every `t'` with
//!
//! ```text
//! |t' − t| ≤ (c − floor) / L
//! ```
//!
//! to keep a clearance of at least `floor`. [`certify`] bisects `[0, 1]`:
//! an interval whose two ends' certified stretches overlap is done;
//! otherwise its midpoint is measured and both halves are examined (depth
//! first). A measured clearance below `floor + MOTION_EPS/2` rejects the
//! curve. That band is what bounds the work: every measured point that does
//! not reject certifies at least `MOTION_EPS/(2L)` on each side, so an
//! interval shorter than `MOTION_EPS/L` is always done, and a curve that
//! grazes an obstacle is rejected after a bounded number of steps instead of
//! creeping towards it forever. The band never makes a colliding curve pass;
//! it makes the check conservative by `MOTION_EPS/2`.
//!
//! A certified curve keeps a clearance of at least `floor` at every point
//! (up to the `f32` rounding of the configurations measured, ~10⁻⁷ rad).
//! The planner certifies its edges at [`PLANNER_FLOOR`] `= MOTION_EPS/2`:
//! it rejects a measured clearance below [`MOTION_EPS`] and every point of
//! its paths keeps at least `MOTION_EPS/2`. The trajectory certifies its
//! straight segments at the same floor and its blends higher (by the chord
//! deviation between setpoints, see [`crate::traj`]), so every chord the
//! controller executes keeps `PLANNER_FLOOR`; the run monitor checks the
//! executed chords at a floor below that by exactly the wire's quantisation
//! and this rejection band, so it accepts whatever the trajectory certified.
//!
//! # Groups
//!
//! The rule above with one clearance and one `L` is the case of one group.
//! A space may share its distances out into groups ([`Space::groups`],
//! at most [`MAX_GROUPS`]): group `g` has its own clearance `c_g`
//! ([`Space::group_clearances`]) and its own bound `L_g`
//! ([`Space::group_bounds`]), and the clearance is `min_g c_g`. In the
//! UR3's joint space a group is, for instance, the wrist's capsules against
//! the obstacles, moved by all six joints, or the forearm–wrist pairs, moved
//! only by joints 4–6 (see [`crate::collision::Scene::group_radii`]). Each
//! `c_g` is 1-Lipschitz in its own motion, so a point measured with `c_g`
//! keeps group `g` above `floor` for `|t' − t| ≤ (c_g − floor)/L_g`. An
//! interval is done when, for every group, its two ends' stretches overlap:
//! then every `t'` in it has every `c_g(t') ≥ floor`, so its clearance
//! (their minimum) too. The rejection band is unchanged (a measured group
//! below `floor + MOTION_EPS/2` rejects), so a point that does not reject
//! certifies at least `MOTION_EPS/(2·L_g) ≥ MOTION_EPS/(2L)` of every group
//! on each side, `L_g ≤ L`: the work stays bounded as before, and an
//! interval shorter than `MOTION_EPS/max_g L_g` is always done. A curve's
//! ends given as one clearance ([`certify_with_ends`]: the planner keeps
//! one per node) stand for every group's (the minimum is at most each).
//!
//! # Caps
//!
//! The midpoint `tm` of an interval `[t0, t1]` is only ever an end of its
//! two halves (the bisection never uses it again once both are done). For
//! group `g` both halves are done as soon as its reach is at least
//! `need_g = max(tm − t0 − r0_g, t1 − tm − r1_g)`, and more changes no
//! decision. So the certifier asks the space for `c_g` only up to the cap
//! `floor + L_g·(need_g + len/1024)` (never below the rejection band): the
//! space may return the cap itself for any group at least that clear, and
//! may stop at the first group it finds below the band. A returned value is
//! never above the group's clearance, so soundness holds whatever the
//! space returns; and since a capped value certifies both halves (the
//! `len/1024` covers the rounding of the reach computed back from it) and an
//! uncapped value is exact, the intervals split, and so the evaluations and
//! the verdict, are those of the exact query. A cap is what makes the
//! question cheap: the scene skips every pair whose bounding-sphere bound is
//! above it, and where both halves are already done, the cap is the band and
//! the question is only "is every group above the band?". (The two ends of
//! [`certify`] are capped at what certifies all of `[0, 1]`.)
//!
//! # Done groups
//!
//! An interval is split because some group is not done on it; the others
//! may be. A group `g` done on `[t0, t1]` (`r0_g + r1_g ≥ len`) keeps
//! `c_g ≥ floor` on all of it, so nothing about it is asked at the midpoint
//! (cap `-∞`: the scene skips all of that group's pairs) and the midpoint
//! gets the reach its ends give it, `max(r0_g − (tm − t0), r1_g − (t1 − tm))`
//! (the Lipschitz bound from either end: `c_g(tm) ≥ c_g(t0) − L_g·(tm − t0)`).
//! With it both halves are again done for `g` (`r0 + r1 − (t1 − tm) ≥ tm − t0`
//! is `r0 + r1 ≥ len`, and likewise on the other side), so by induction `g`
//! is never asked about again below that interval. Whether an interval is
//! split so depends on the groups not yet done, exactly as with the measured
//! values (a measured or capped value certifies both halves just as well),
//! so the evaluations are the same and each costs less. A done group is not
//! measured against the rejection band inside the interval: its certificate
//! at `floor` already holds there, so the rule stays sound and can only
//! accept a curve the measured band would have rejected, never a worse one
//! (in `f32` the derived reach may be an ulp off, as every stretch the
//! certifier computes).
//!
//! # Local bounds
//!
//! `L_g` bounds group `g`'s speed over every configuration of the robot;
//! at a measured point the space may know a smaller one. With each
//! measured value the space may return a local bound `A_g` for the point
//! `q(t₀)`, and per curve a growth `B_g` ([`Space::group_growth`]), such
//! that `|c_g(t) − c_g(t₀)| ≤ A_g·τ + B_g·τ²` for `τ = |t − t₀|` (in the
//! UR3's joint space: the distances of the moving capsules from the joint
//! axes at `q(t₀)` instead of their largest in any configuration, and how
//! fast the motion can take them further out; proof at
//! [`crate::collision::Scene::group_local_bounds`]). Then the value `v`
//! certifies `τ ≤ 2x/(A_g + √(A_g² + 4·B_g·x))`, `x = v − floor`, the root
//! of `A_g·τ + B_g·τ² = x`, on each side; the point's reach is the longer
//! of that and `x/L_g` (both bounds hold). Nothing else changes: a reach
//! is still "the group keeps `floor` on `[t₀ − r, t₀ + r]`", which is all
//! "Done groups" and the rest rely on, and a capped value still certifies
//! both halves (its reach is at least the one `L_g` gives it). A longer
//! reach can only make an interval done sooner, so the evaluations fall,
//! and every interval certified
//! is certified by a sound bound. The space gives a local bound only for
//! the groups it measured exactly (below their caps): a capped group
//! already certifies both halves. The two ends of [`certify_with_ends`]
//! (the planner's node clearances, one number each) have none.
//!
//! # Order
//!
//! The bisection is depth first from the less clear end of the curve: the
//! curve is certified from that end on, one interval after the other, and
//! of the two halves of a split interval the one nearer that end is
//! examined first. A curve that meets an obstacle usually gets closer to it
//! on the side of its less clear end, so a rejection comes after fewer
//! evaluations than from `t = 0` always. Only the points between the certified part and the far end
//! are kept, each once: a stack of at most one point per level.
//!
//! The order changes no verdict. Whether an interval is split, and where,
//! depends only on its two ends, so the intervals form one tree whatever the
//! order, a measured point that rejects being a leaf. If no point of that
//! tree rejects and no guard trips, every order measures every point of it,
//! the same count, so the budget is met or spent alike and the curve is
//! certified; otherwise every order stops at a rejecting point or a guard
//! and rejects, only sooner or later. The stack holds the points ahead of
//! the current interval, one per level above it, so it fills only for
//! trees deeper than 30 levels, which the band excludes for `L` below 10⁵
//! (see Guards). So for every space in urplan the verdict of every check,
//! and every plan, is that of the plain left-first order, and only the
//! count of evaluations of rejected curves differs; beyond, a full stack
//! still only ever rejects.
//!
//! # Guards
//!
//! The points ahead live on a fixed stack of 32 (of `4 + 4·MAX_GROUPS`
//! bytes each); each level halves the interval and the band stops it once
//! shorter than `MOTION_EPS/L`, so the stack cannot fill for `L` below 10⁵
//! space units (`2³⁰·MOTION_EPS`; in the UR3's joint space `L ≤ 4π·Σᵢ Rᵢ`,
//! tens of metres). When the midpoint of an
//! interval rounds to one of its ends (`t0` and `t1` adjacent `f32`s: `L`
//! so large, for instance coordinates in millimetres, that `MOTION_EPS/L` is
//! below the resolution of `t`), the curve is rejected. A full stack, a
//! spent `budget`, an infinite or NaN `L`, a NaN floor or clearance: all
//! reject. The check is never wrongly valid; it may be wrongly invalid.

use super::{Counters, MAX_GROUPS, MOTION_EPS, Space, lerp};
// `f32::max` is a library call on the Cortex-M4F; reaches are never NaN.
use crate::geometry::fmax;

/// The floor at which the planner certifies its edges, metres: every point
/// of a planned path keeps at least this clearance, and a measured clearance
/// below `PLANNER_FLOOR + MOTION_EPS/2 = MOTION_EPS` rejects a motion. A
/// state with clearance below [`MOTION_EPS`] cannot be the end of any
/// certified motion.
pub const PLANNER_FLOOR: f32 = 0.5 * MOTION_EPS;

/// A curve `t ∈ [0, 1] → configuration`, with a bound on its speed.
pub trait Curve<const D: usize> {
    /// The configuration at `t` (in `f32`: what the clearance is measured at).
    fn at(&self, t: f32) -> [f32; D];
    /// Per coordinate `i`, an upper bound of `|dqᵢ/dt|` over `t ∈ [0, 1]`,
    /// in the space's units per unit `t`.
    fn rate(&self) -> [f32; D];
}

/// The straight motion from `a` to `b`: `at(t) = a + t·(b − a)` (in `f32`,
/// [`lerp`]), `rate = |b − a|`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line<const D: usize> {
    /// Where the motion starts.
    pub a: [f32; D],
    /// Where it ends.
    pub b: [f32; D],
}

impl<const D: usize> Curve<D> for Line<D> {
    fn at(&self, t: f32) -> [f32; D] {
        lerp(&self.a, &self.b, t)
    }
    fn rate(&self) -> [f32; D] {
        core::array::from_fn(|i| (self.b[i] - self.a[i]).abs())
    }
}

/// Certifies `curve` in `space` at `floor` (metres), measuring its two ends
/// first (two clearance evaluations). See the [module docs](self) for the
/// rule; `budget` caps the clearance evaluations of the interior (beyond it
/// the curve is not certified).
pub fn certify<const D: usize, S: Space<D> + ?Sized, C: Curve<D> + ?Sized>(
    space: &S,
    curve: &C,
    floor: f32,
    budget: u32,
    counters: &mut Counters,
) -> bool {
    let rate = curve.rate();
    let Some(b) = Bounds::new(space, &rate, floor) else {
        return false;
    };
    // An end certifies at most the whole of [0, 1]: beyond the cap its
    // value changes no decision (see "Caps").
    let mut cap = [f32::INFINITY; MAX_GROUPS];
    for (g, c) in cap.iter_mut().enumerate().take(b.n) {
        *c = b.cap_group(g, 1.0 + CAP_SLACK);
    }
    let va = space.group_clearances(&curve.at(0.0), &cap, b.reject_below, &rate);
    let vb = space.group_clearances(&curve.at(1.0), &cap, b.reject_below, &rate);
    counters.clearance_evals += 2;
    bisect(
        space,
        &|t| curve.at(t),
        &rate,
        &b,
        [va, vb],
        budget,
        counters,
    )
}

/// [`certify`] with the clearances of the curve's two ends already measured
/// (`ends[0]` at `t = 0`, `ends[1]` at `t = 1`); the caller vouches that
/// they are the clearances of the configurations the curve starts and ends
/// at (each is then at most every group's clearance there).
pub fn certify_with_ends<const D: usize, S: Space<D> + ?Sized, C: Curve<D> + ?Sized>(
    space: &S,
    curve: &C,
    ends: [f32; 2],
    floor: f32,
    budget: u32,
    counters: &mut Counters,
) -> bool {
    let rate = curve.rate();
    let Some(b) = Bounds::new(space, &rate, floor) else {
        return false;
    };
    let none = [f32::INFINITY; MAX_GROUPS];
    bisect(
        space,
        &|t| curve.at(t),
        &rate,
        &b,
        [([ends[0]; MAX_GROUPS], none), ([ends[1]; MAX_GROUPS], none)],
        budget,
        counters,
    )
}

/// Relative allowance of a cap over what a point must certify (see
/// "Caps" in the module docs): it covers the rounding of the reach
/// computed back from a capped value.
const CAP_SLACK: f32 = 1.0 / 1024.0;

/// Depth of the bisection's stack of points (see "Guards").
const STACK: usize = 32;

/// The per-curve constants of the bisection.
struct Bounds {
    floor: f32,
    reject_below: f32,
    /// The number of groups, `1..=MAX_GROUPS`.
    n: usize,
    /// Each group's bound, metres per unit `t`.
    l: [f32; MAX_GROUPS],
    /// Each group's growth of its local bounds, metres per unit `t²`.
    growth: [f32; MAX_GROUPS],
}

impl Bounds {
    /// `None` when the curve cannot be certified (an infinite or NaN bound).
    fn new<const D: usize, S: Space<D> + ?Sized>(
        space: &S,
        rate: &[f32; D],
        floor: f32,
    ) -> Option<Self> {
        let n = space.groups().clamp(1, MAX_GROUPS);
        let l = space.group_bounds(rate);
        if !l[..n].iter().all(|x| x.is_finite()) {
            return None;
        }
        Some(Self {
            floor,
            reject_below: floor + 0.5 * MOTION_EPS,
            n,
            l,
            growth: space.group_growth(rate),
        })
    }

    /// Whether every group's stretches of `a` and `b` cover `len`.
    #[inline(never)]
    fn done(&self, a: &Point, b: &Point, len: f32) -> bool {
        (0..self.n).all(|g| a.r[g] + b.r[g] >= len)
    }

    /// Whether every group of `v` is above the rejection band.
    #[inline(never)]
    fn clear(&self, v: &[f32; MAX_GROUPS]) -> bool {
        v[..self.n].iter().all(|&x| x >= self.reject_below)
    }

    /// The caps of the midpoint between `near` and `ahead`, `spans` from
    /// each, of an interval `len` long (see "Caps"); `-∞` for a group
    /// already done on the interval (see "Done groups").
    #[inline(never)]
    fn caps(&self, near: &Point, ahead: &Point, spans: [f32; 2], len: f32) -> [f32; MAX_GROUPS] {
        let slack = CAP_SLACK * len;
        let mut cap = [f32::INFINITY; MAX_GROUPS];
        for (g, c) in cap.iter_mut().enumerate().take(self.n) {
            *c = if near.r[g] + ahead.r[g] >= len {
                f32::NEG_INFINITY
            } else {
                let need = fmax(spans[0] - near.r[g], spans[1] - ahead.r[g]);
                self.cap_group(g, need + slack)
            };
        }
        cap
    }

    /// The midpoint's reaches from its measured values `v`, and for a group
    /// done on the interval (cap `-∞`, value not asked for) the reach its
    /// ends give it, `max(r_near − span_near, r_ahead − span_ahead)`;
    /// `None` when a measured group is below the rejection band.
    #[inline(never)]
    fn mid_reach(
        &self,
        (v, local): &Measured,
        cap: &[f32; MAX_GROUPS],
        near: &Point,
        ahead: &Point,
        spans: [f32; 2],
    ) -> Option<[f32; MAX_GROUPS]> {
        let mut r = [f32::INFINITY; MAX_GROUPS];
        for g in 0..self.n {
            if cap[g] == f32::NEG_INFINITY {
                r[g] = fmax(near.r[g] - spans[0], ahead.r[g] - spans[1]);
            } else if !(v[g] >= self.reject_below) {
                return None;
            } else {
                r[g] = self.stretch(g, v[g], local[g]);
            }
        }
        Some(r)
    }

    /// Per group, the span of `t` a clearance `v` (with its local bounds)
    /// certifies on each side.
    #[inline(never)]
    fn reach(&self, (v, local): &Measured) -> [f32; MAX_GROUPS] {
        let mut r = [f32::INFINITY; MAX_GROUPS];
        for g in 0..self.n {
            r[g] = self.stretch(g, v[g], local[g]);
        }
        r
    }

    /// The span of `t` a value `v` of group `g` certifies on each side:
    /// `(v − floor)/L_g`, or, with a local bound `a` (see "Local bounds"),
    /// the larger root-free form `2x/(a + √(a² + 4·B_g·x))`, `x = v − floor`,
    /// of `a·τ + B_g·τ² = x` if it is longer; `+∞` for a group that does
    /// not move.
    #[inline(always)]
    fn stretch(&self, g: usize, v: f32, a: f32) -> f32 {
        let l = self.l[g];
        if !(l > 0.0) {
            return f32::INFINITY;
        }
        let x = v - self.floor;
        let plain = x / l;
        if a < l {
            let local = self.local_stretch(g, x, a);
            if local > plain { local } else { plain }
        } else {
            plain
        }
    }

    /// `2x/(a + √(a² + 4·B_g·x))`: the `τ ≥ 0` with `a·τ + B_g·τ² = x`.
    #[inline(never)]
    fn local_stretch(&self, g: usize, x: f32, a: f32) -> f32 {
        let local = 2.0 * x / (a + crate::math::sqrt(a * a + 4.0 * self.growth[g] * x));
        if local > 0.0 { local } else { 0.0 }
    }

    /// The clearance for group `g` beyond which a point certifies `span`,
    /// never below the rejection band (a capped value must not reject).
    fn cap_group(&self, g: usize, span: f32) -> f32 {
        let c = self.floor + self.l[g] * span;
        if c > self.reject_below {
            c
        } else {
            self.reject_below
        }
    }
}

/// What the space returns for a point: per group its value and local bound.
type Measured = ([f32; MAX_GROUPS], [f32; MAX_GROUPS]);

/// A measured point of the bisection: its `t` and, per group, its reach.
#[derive(Clone, Copy)]
struct Point {
    t: f32,
    r: [f32; MAX_GROUPS],
}

/// The bisection of [`certify`] from the two ends' group values, the
/// curve given by its `at` (out of line and not generic over the curve: one
/// copy per space, which keeps the firmware's flash small).
#[inline(never)]
fn bisect<const D: usize, S: Space<D> + ?Sized>(
    space: &S,
    at: &dyn Fn(f32) -> [f32; D],
    rate: &[f32; D],
    b: &Bounds,
    ends: [Measured; 2],
    budget: u32,
    counters: &mut Counters,
) -> bool {
    let n = b.n;
    if !(b.clear(&ends[0].0) && b.clear(&ends[1].0)) {
        return false;
    }
    if b.l[..n].iter().all(|&x| x <= 0.0) {
        return true;
    }
    let least = |v: &[f32; MAX_GROUPS]| v[..n].iter().copied().fold(f32::INFINITY, f32::min);
    let a = Point {
        t: 0.0,
        r: b.reach(&ends[0]),
    };
    let z = Point {
        t: 1.0,
        r: b.reach(&ends[1]),
    };
    // From the less clear end (see "Order"): `near` is the point up to
    // which the curve is certified, the stack holds the points still ahead
    // of it, the nearest on top.
    let forward = least(&ends[0].0) <= least(&ends[1].0);
    let (mut near, far) = if forward { (a, z) } else { (z, a) };
    let mut stack: heapless::Vec<Point, STACK> = heapless::Vec::new();
    let _ = stack.push(far);
    let mut spent = 0u32;
    while let Some(&ahead) = stack.last() {
        let (t0, t1) = if forward {
            (near.t, ahead.t)
        } else {
            (ahead.t, near.t)
        };
        let len = t1 - t0;
        if b.done(&near, &ahead, len) {
            near = ahead;
            stack.pop();
            continue;
        }
        let tm = 0.5 * (t0 + t1);
        if !(tm > t0 && tm < t1) || spent >= budget {
            // Adjacent floats: the interval cannot be split any further.
            return false;
        }
        spent += 1;
        // Per group, the clearance at which the midpoint certifies both
        // halves at once; beyond it, its value changes no decision.
        let (to_near, to_ahead) = if forward {
            (tm - t0, t1 - tm)
        } else {
            (t1 - tm, tm - t0)
        };
        let cap = b.caps(&near, &ahead, [to_near, to_ahead], len);
        let v = space.group_clearances(&at(tm), &cap, b.reject_below, rate);
        counters.clearance_evals += 1;
        let Some(r) = b.mid_reach(&v, &cap, &near, &ahead, [to_near, to_ahead]) else {
            return false;
        };
        let mid = Point { t: tm, r };
        if stack.push(mid).is_err() {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::PointSpace;

    /// A point space in millimetres: 20 m long, a plate 0.2 mm beside the
    /// line. `MOTION_EPS/L` is 5·10⁻⁹ while `f32` resolves `t` near 1 only to
    /// 6·10⁻⁸, so the bisection reaches adjacent floats before it is done.
    /// Before the guard the same interval was pushed again forever.
    #[test]
    fn adjacent_floats_reject_instead_of_looping() {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut s = PointSpace::<2>::new([[0.0, 20_000.0], [-1.0, 1.0]], 0.0);
            s.add_box([[5_000.0, 15_000.0], [2e-4, 1.0]]).unwrap();
            let line = Line {
                a: [0.0, 0.0],
                b: [20_000.0, 0.0],
            };
            let mut c = Counters::default();
            let ok = certify(&s, &line, PLANNER_FLOOR, u32::MAX, &mut c);
            let _ = tx.send((ok, c.clearance_evals));
        });
        let (ok, evals) = rx
            .recv_timeout(std::time::Duration::from_secs(20))
            .expect("the certified check did not terminate");
        assert!(!ok, "a curve the f32 parameter cannot resolve is rejected");
        assert!(evals < 1 << 20, "{evals} evaluations");
    }

    #[test]
    fn the_floor_moves_the_rejection_band() {
        // A point 0.3 m from a plate, moving parallel to it: clearance 0.3
        // everywhere; certified at any floor up to 0.3 − MOTION_EPS/2.
        let mut s = PointSpace::<2>::new([[0.0, 1.0], [0.0, 1.0]], 0.0);
        s.add_box([[0.0, 1.0], [0.8, 1.0]]).unwrap();
        let line = Line {
            a: [0.1, 0.5],
            b: [0.9, 0.5],
        };
        let mut c = Counters::default();
        assert!(certify(&s, &line, 0.29, u32::MAX, &mut c));
        assert!(!certify(
            &s,
            &line,
            0.3 - 0.25 * MOTION_EPS,
            u32::MAX,
            &mut c
        ));
        assert!(certify(&s, &line, -1.0, u32::MAX, &mut c));
        assert!(!certify(&s, &line, f32::NAN, u32::MAX, &mut c));
    }

    /// The certifier as it was before the less-clear-first order (left half
    /// first, otherwise the same rule): the reference for the order's proof.
    fn left_first<const D: usize, S: Space<D>, C: Curve<D>>(
        space: &S,
        curve: &C,
        floor: f32,
    ) -> (bool, u32) {
        let reject_below = floor + 0.5 * MOTION_EPS;
        let ends = [
            space.clearance(&curve.at(0.0)),
            space.clearance(&curve.at(1.0)),
        ];
        if !(ends[0] >= reject_below && ends[1] >= reject_below) {
            return (false, 0);
        }
        let l = space.motion_bound(&[0.0; D], &curve.rate());
        let reach = |c: f32| (c - floor) / l;
        let mut evals = 0;
        let mut stack = std::vec![[0.0, reach(ends[0]), 1.0, reach(ends[1])]];
        while let Some([t0, r0, t1, r1]) = stack.pop() {
            if r0 + r1 >= t1 - t0 {
                continue;
            }
            let tm = 0.5 * (t0 + t1);
            assert!(tm > t0 && tm < t1 && stack.len() < 63);
            evals += 1;
            let c = space.clearance(&curve.at(tm));
            if !(c >= reject_below) {
                return (false, evals);
            }
            stack.push([tm, reach(c), t1, r1]);
            stack.push([t0, r0, tm, reach(c)]);
        }
        (true, evals)
    }

    /// The order proof, tested: over random lines among boxes (many of them
    /// grazing a box within the band), the verdict is the plain order's, and
    /// a certified line takes exactly as many evaluations.
    #[test]
    fn the_order_changes_no_verdict() {
        use rand_core::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        let mut s = PointSpace::<2>::new([[0.0, 1.0], [0.0, 1.0]], 0.01);
        s.add_box([[0.3, 0.4], [0.2, 0.7]]).unwrap();
        s.add_box([[0.6, 0.62], [0.5, 1.0]]).unwrap();
        s.add_box([[0.7, 0.9], [0.1, 0.2]]).unwrap();
        let mut u = || (rng.next_u32() >> 8) as f32 / 16_777_216.0;
        let (mut valid, mut invalid, mut fewer) = (0, 0, 0i64);
        for k in 0..20_000 {
            let a = [u(), u()];
            // Every fourth line ends on a box's face offset by the margin
            // plus a few MOTION_EPS: the band decides.
            let b = if k % 4 == 0 {
                [0.3 - 0.01 - 3.0 * MOTION_EPS * u(), 0.2 + 0.5 * u()]
            } else {
                [u(), u()]
            };
            let line = Line { a, b };
            let (want, want_evals) = left_first(&s, &line, PLANNER_FLOOR);
            let mut c = Counters::default();
            let got = certify(&s, &line, PLANNER_FLOOR, u32::MAX, &mut c);
            assert_eq!(got, want, "{line:?}");
            let evals = c.clearance_evals - 2;
            if got {
                valid += 1;
                assert_eq!(evals, want_evals, "{line:?}");
            } else {
                invalid += 1;
                fewer += i64::from(want_evals) - i64::from(evals);
            }
        }
        assert!(
            valid > 1000 && invalid > 1000,
            "{valid} valid, {invalid} invalid"
        );
        assert!(
            fewer >= 0,
            "the less-clear half first took {} more evaluations",
            -fewer
        );
    }

    /// The joint space's groups against its whole-arm certificate: on
    /// random lines in exp1, every line the whole-arm rule certifies the
    /// finer one certifies too, usually with fewer evaluations, and no line
    /// the finer rule certifies comes closer than the floor at any of 2 000
    /// points along it.
    #[test]
    fn groups_certify_what_the_whole_arm_does_and_stay_clear() {
        use crate::collision::Scene;
        use crate::scenes::EXP1;
        use crate::space::JointSpace;
        use rand_core::SeedableRng;
        let scene: Scene<8> = Scene::from_spec(&EXP1).unwrap();
        let space = JointSpace::new(&scene);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let (mut both, mut finer_only, mut whole_only) = (0, 0, 0);
        let (mut evals_whole, mut evals_finer) = (0u64, 0u64);
        let mut k = 0;
        while both + finer_only < 300 && k < 20_000 {
            k += 1;
            let a = space.sample(&mut rng);
            let b = space.steer(&a, &space.sample(&mut rng), 0.5 + (k % 4) as f32);
            let (ca, cb) = (space.clearance(&a), space.clearance(&b));
            if !(ca >= MOTION_EPS && cb >= MOTION_EPS) {
                continue;
            }
            let line = Line { a, b };
            let (whole, we) = left_first(&space, &line, PLANNER_FLOOR);
            let mut c = Counters::default();
            let finer = certify_with_ends(&space, &line, [ca, cb], PLANNER_FLOOR, u32::MAX, &mut c);
            match (whole, finer) {
                (true, true) => {
                    both += 1;
                    evals_whole += u64::from(we);
                    evals_finer += u64::from(c.clearance_evals);
                }
                (false, true) => finer_only += 1,
                (true, false) => whole_only += 1,
                _ => {}
            }
            if finer {
                for i in 0..=2000 {
                    let q = line.at(i as f32 / 2000.0);
                    assert!(
                        space.clearance(&q) >= PLANNER_FLOOR - 1e-6,
                        "{line:?} at {i}/2000"
                    );
                }
            }
        }
        std::println!(
            "both {both}, finer only {finer_only}, whole only {whole_only}; evals {evals_whole} -> {evals_finer}"
        );
        assert!(both > 100, "{both} lines certified by both");
        assert_eq!(whole_only, 0);
        assert!(evals_finer < evals_whole);
    }

    #[test]
    fn a_spent_budget_rejects() {
        let mut s = PointSpace::<2>::new([[0.0, 1.0], [0.0, 1.0]], 0.0);
        s.add_box([[0.0, 1.0], [0.51, 1.0]]).unwrap();
        let line = Line {
            a: [0.0, 0.5],
            b: [1.0, 0.5],
        };
        let mut c = Counters::default();
        assert!(certify(&s, &line, PLANNER_FLOOR, u32::MAX, &mut c));
        let needed = c.clearance_evals - 2;
        assert!(needed > 1);
        let mut c = Counters::default();
        assert!(!certify(&s, &line, PLANNER_FLOOR, needed - 1, &mut c));
    }
}
