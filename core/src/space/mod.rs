//! Configuration spaces the planners search: the UR3's joint space and the
//! thesis's 2-D/3-D point spaces.
//!
//! A [`Space`] supplies two primitive facts about a configuration: its
//! clearance (metres to the nearest obstacle, minus the margin; negative in
//! collision) and a bound on how far any point of the robot can move along a
//! straight motion. Everything else, sampling, steering and above all the
//! certified motion check, is built on those two here, once, for every space.
//! A space may also split both into clearance groups ([`Space::groups`]):
//! the certifier then certifies each group with its own bound, which lets a
//! motion go far when the parts that move most are clear (see
//! [`certify`](mod@certify)); a space that does not is one group.

pub mod certify;
mod joint;
mod point;

pub use certify::{Curve, Line, PLANNER_FLOOR, certify, certify_with_ends};
pub use joint::{GoalError, JointSpace};
pub use point::{MAX_POINT_BOXES, PointSpace};

use rand_core::Rng;

/// The certifier's one epsilon, metres (0.1 mm): a point measured with a
/// clearance below `floor + MOTION_EPS/2` rejects a curve certified at
/// `floor`, which is what bounds the work of the check (see
/// [`certify`](mod@certify)). For the planner (`floor` =
/// [`PLANNER_FLOOR`] `= MOTION_EPS/2`): a configuration met while
/// certifying a motion with clearance below `MOTION_EPS` counts as a
/// collision, every point of a certified motion keeps at least
/// `MOTION_EPS/2`, and a start or goal with clearance below `MOTION_EPS`
/// cannot be the end of any certified motion.
pub const MOTION_EPS: f32 = 1e-4;

/// Most clearance groups a [`Space`] reports ([`Space::groups`]): the
/// UR3's joint space has eight (five moving frames against the world and
/// three kinds of self pair, see [`crate::collision::Scene::group_radii`]).
pub const MAX_GROUPS: usize = 8;

/// Counts of the work a planner asked of its space.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Configurations checked as candidate tree nodes or path points.
    pub state_checks: u32,
    /// Clearance evaluations of any kind (states and motion steps).
    pub clearance_evals: u32,
}

/// Where a configuration's clearance is smallest, for reports: which part
/// of the robot (a capsule index of [`crate::collision`]) against which
/// obstacle. `None` where a space does not tell.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Contact {
    /// The robot part (capsule index), if known.
    pub part: Option<usize>,
    /// The obstacle, if known.
    pub obstacle: Option<crate::collision::Obstacle>,
}

/// A D-dimensional configuration space with obstacles.
pub trait Space<const D: usize> {
    /// Sampling bounds `[lower, upper]` per coordinate.
    fn bounds(&self) -> &[[f32; 2]; D];

    /// Clearance of `q`, metres: the smallest distance from the robot to any
    /// obstacle minus the safety margin. Negative (or `-∞`) when `q` is in
    /// collision or outside the bounds.
    fn clearance(&self, q: &[f32; D]) -> f32;

    /// An upper bound, metres, on how far any point of the robot moves
    /// along the straight motion from `a` to `b` (for the joint space:
    /// `Σᵢ Rᵢ·|bᵢ − aᵢ|` with the sweep radii `Rᵢ`; for a point space the
    /// Euclidean distance).
    ///
    /// It must depend only on `|bᵢ − aᵢ|`, be non-decreasing in each of
    /// them, and be a seminorm of `b − a` (homogeneous, triangle
    /// inequality): then `motion_bound(0, r)` bounds how fast any point of
    /// the robot moves along any curve whose coordinates move at most `rᵢ`
    /// per unit parameter, which is how [`certify`](mod@certify) turns a
    /// [`Curve::rate`] into metres.
    fn motion_bound(&self, a: &[f32; D], b: &[f32; D]) -> f32;

    /// How many clearance groups the space reports (`1..=`[`MAX_GROUPS`]):
    /// see [`group_clearances`](Self::group_clearances). One by default.
    fn groups(&self) -> usize {
        1
    }

    /// Per clearance group `g < groups()`, a bound, metres per unit `t`, on
    /// how fast any distance of that group changes along a curve whose
    /// coordinates move at most `rate[i]` per unit `t`; with the same
    /// properties as [`motion_bound`](Self::motion_bound) (depends only on
    /// the rates, non-decreasing in each, a seminorm), and at most
    /// `motion_bound(0, rate)`. By default one group: `motion_bound(0, rate)`.
    fn group_bounds(&self, rate: &[f32; D]) -> [f32; MAX_GROUPS] {
        let mut l = [0.0; MAX_GROUPS];
        l[0] = self.motion_bound(&[0.0; D], rate);
        l
    }

    /// The clearance of `q` split into groups, for the finer certificates of
    /// [`certify`](mod@certify): the space shares its distances (robot part
    /// against obstacle) out into `groups()` groups, each moving with its own
    /// [`group_bounds`](Self::group_bounds); a group's clearance is its
    /// smallest distance minus the margin, and the smallest over the groups
    /// is [`clearance`](Self::clearance). Returned, for each `g < groups()`:
    ///
    /// - a value `v[g]` at most the group's clearance, equal to it when
    ///   `v[g] < cap[g]` (a cap lets the space skip the distances that
    ///   cannot bring the group below it);
    /// - or, when the space finds a group below `stop`, any values of which
    ///   at least one is below `stop`.
    ///
    /// Second, per group, an optional *local bound* `A_g` for a curve
    /// through `q` whose coordinates move at most `rate[i]` per unit `t`:
    /// with [`group_growth`](Self::group_growth) `B_g`, the group's
    /// clearance changes along the curve by at most `A_g·τ + B_g·τ²` within
    /// `τ = |t − t₀|` of the point `q = q(t₀)`; `+∞` where the space gives
    /// none (the certifier then uses `group_bounds` alone). A space need only
    /// give it for the groups it measured exactly.
    ///
    /// The default is the one group, `clearance(q)` exactly, no local bound.
    fn group_clearances(
        &self,
        q: &[f32; D],
        _cap: &[f32; MAX_GROUPS],
        _stop: f32,
        _rate: &[f32; D],
    ) -> ([f32; MAX_GROUPS], [f32; MAX_GROUPS]) {
        ([self.clearance(q); MAX_GROUPS], [f32::INFINITY; MAX_GROUPS])
    }

    /// Per group, the growth `B_g` of the local bounds of
    /// [`group_clearances`](Self::group_clearances) along a curve with
    /// these rates, metres per unit `t²`. Zero by default (no local bounds).
    fn group_growth(&self, _rate: &[f32; D]) -> [f32; MAX_GROUPS] {
        [0.0; MAX_GROUPS]
    }

    /// Which part of the robot is closest to which obstacle at `q` (for
    /// reporting an invalid start or goal; not on the planning path).
    fn contact(&self, _q: &[f32; D]) -> Contact {
        Contact::default()
    }

    /// A configuration drawn uniformly within [`bounds`](Self::bounds).
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> [f32; D] {
        let mut q = [0.0; D];
        for (x, [lo, hi]) in q.iter_mut().zip(self.bounds().iter()) {
            *x = lo + (hi - lo) * unit(rng);
        }
        q
    }

    /// Distance between configurations: Euclidean, in the space's units.
    fn distance(&self, a: &[f32; D], b: &[f32; D]) -> f32 {
        crate::math::sqrt(distance_squared(a, b))
    }

    /// The point at most `step` from `from` on the way to `to`.
    fn steer(&self, from: &[f32; D], to: &[f32; D], step: f32) -> [f32; D] {
        let d = self.distance(from, to);
        if d <= step {
            return *to;
        }
        lerp(from, to, step / d)
    }

    /// The clearance of `q` exactly when it is at least `threshold`;
    /// otherwise any value below `threshold` (a space may stop at the first
    /// distance it finds below). By default [`clearance`](Self::clearance).
    fn clearance_unless_below(&self, q: &[f32; D], threshold: f32) -> f32 {
        let _ = threshold;
        self.clearance(q)
    }

    /// `false` only when the clearance of `q` is below `threshold`;
    /// `true` when it is not, or when the space looked at only part of its
    /// distances and found none below (a cheap probe may). Counted as a
    /// clearance evaluation. By default `clearance(q) >= threshold`.
    fn probe(&self, q: &[f32; D], threshold: f32, counters: &mut Counters) -> bool {
        counters.clearance_evals += 1;
        self.clearance(q) >= threshold
    }

    /// Clearance of a state, counted as a state check.
    fn check_state(&self, q: &[f32; D], counters: &mut Counters) -> f32 {
        counters.state_checks += 1;
        counters.clearance_evals += 1;
        self.clearance(q)
    }

    /// [`check_state`](Self::check_state) of a candidate node: exact when
    /// at least [`MOTION_EPS`], the least clearance a motion's end may have
    /// ([`motion_valid`](Self::motion_valid) rejects below it), and otherwise
    /// only some value below it, which rejects the node just as well.
    fn check_candidate(&self, q: &[f32; D], counters: &mut Counters) -> f32 {
        counters.state_checks += 1;
        counters.clearance_evals += 1;
        self.clearance_unless_below(q, MOTION_EPS)
    }

    /// Certifies the straight motion from `a` (clearance `ca`) to `b`
    /// (clearance `cb`), both already measured: [`certify_with_ends`] of the
    /// [`Line`] from `a` to `b` at [`PLANNER_FLOOR`], with no budget. A
    /// measured clearance below [`MOTION_EPS`] rejects; every point of a
    /// valid motion keeps a clearance of at least `MOTION_EPS/2`. See
    /// [`certify`](mod@certify) for the rule and its guards.
    fn motion_valid(
        &self,
        a: &[f32; D],
        ca: f32,
        b: &[f32; D],
        cb: f32,
        counters: &mut Counters,
    ) -> bool {
        let line = Line { a: *a, b: *b };
        certify_with_ends(self, &line, [ca, cb], PLANNER_FLOOR, u32::MAX, counters)
    }
}

/// A uniform `f32` in `[0, 1)` from the generator's next 32 bits (24 of
/// them), the same on every target.
pub fn unit<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Squared Euclidean distance.
#[inline]
pub fn distance_squared<const D: usize>(a: &[f32; D], b: &[f32; D]) -> f32 {
    let mut s = 0.0;
    for i in 0..D {
        let d = a[i] - b[i];
        s += d * d;
    }
    s
}

/// `a + t·(b − a)`.
#[inline]
pub fn lerp<const D: usize>(a: &[f32; D], b: &[f32; D], t: f32) -> [f32; D] {
    let mut q = [0.0; D];
    for i in 0..D {
        q[i] = a[i] + t * (b[i] - a[i]);
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1-D space with a wall at [0.5, 0.5 + width] and unit Lipschitz bound.
    struct Wall {
        bounds: [[f32; 2]; 1],
        lo: f32,
        hi: f32,
    }

    impl Space<1> for Wall {
        fn bounds(&self) -> &[[f32; 2]; 1] {
            &self.bounds
        }
        fn clearance(&self, q: &[f32; 1]) -> f32 {
            let x = q[0];
            if x < self.lo {
                self.lo - x
            } else if x > self.hi {
                x - self.hi
            } else {
                -(x - self.lo).min(self.hi - x)
            }
        }
        fn motion_bound(&self, a: &[f32; 1], b: &[f32; 1]) -> f32 {
            (b[0] - a[0]).abs()
        }
    }

    #[test]
    fn a_thin_wall_is_never_stepped_over() {
        for width in [1e-3, 1e-4, 0.0] {
            let w = Wall {
                bounds: [[0.0, 1.0]],
                lo: 0.5,
                hi: 0.5 + width,
            };
            let mut c = Counters::default();
            let (a, b) = ([0.0], [1.0]);
            let ok = w.motion_valid(&a, w.clearance(&a), &b, w.clearance(&b), &mut c);
            assert!(!ok, "crossed a wall {width} m thick");
        }
        let w = Wall {
            bounds: [[0.0, 1.0]],
            lo: 0.5,
            hi: 0.501,
        };
        let mut c = Counters::default();
        assert!(w.motion_valid(&[0.0], 0.5, &[0.4], 0.11, &mut c));
        assert_eq!(
            c.clearance_evals, 0,
            "two clearances that cover the segment need no step"
        );
    }

    #[test]
    fn endpoints_below_eps_fail() {
        let w = Wall {
            bounds: [[0.0, 1.0]],
            lo: 0.5,
            hi: 0.6,
        };
        let mut c = Counters::default();
        assert!(!w.motion_valid(&[0.0], 0.5, &[0.5], 0.0, &mut c));
        assert!(!w.motion_valid(&[0.0], f32::NAN, &[0.1], 0.4, &mut c));
    }

    #[test]
    fn steer_stops_at_the_step() {
        let w = Wall {
            bounds: [[0.0, 1.0]],
            lo: 0.5,
            hi: 0.6,
        };
        assert_eq!(w.steer(&[0.0], &[0.3], 0.1), [0.1]);
        assert_eq!(w.steer(&[0.0], &[0.05], 0.1), [0.05]);
    }
}
