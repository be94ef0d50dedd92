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
//! # Order
//!
//! The bisection is depth first, and of the two halves of a split interval
//! the one whose outer end is the less clear is examined first: a curve that
//! meets an obstacle usually gets closer to it on that side, so a rejection
//! comes after fewer evaluations (`urplan bench`, 150 seeds: 6 % fewer
//! evaluations a plan in exp1 and exp2, none in exp3).
//!
//! The order changes no verdict. Whether an interval is split, and where,
//! depends only on its two ends, so the intervals form one tree whatever the
//! order, a measured point that rejects being a leaf. If no point of that
//! tree rejects and no guard trips, every order measures every point of it,
//! the same count, so the budget is met or spent alike and the curve is
//! certified; otherwise every order stops at a rejecting point or a guard
//! and rejects, only sooner or later. The stack holds at most one pending
//! sibling per level plus the two children just pushed, in any depth-first
//! order, so it fills only for trees deeper than 62 levels, which the band
//! excludes for `L` below 10⁸ (see Guards). So for every space in urplan the
//! verdict of every check, and every plan, is that of the plain left-first
//! order, and only the count of evaluations of rejected curves differs;
//! beyond, a full stack still only ever rejects.
//!
//! # Guards
//!
//! The pending intervals live on a fixed stack of 64; each level halves the
//! interval and the band stops it once shorter than `MOTION_EPS/L`, so the
//! stack cannot fill for `L` below 10⁸ space units. When the midpoint of an
//! interval rounds to one of its ends (`t0` and `t1` adjacent `f32`s: `L`
//! so large, for instance coordinates in millimetres, that `MOTION_EPS/L` is
//! below the resolution of `t`), the curve is rejected. A full stack, a
//! spent `budget`, an infinite or NaN `L`, a NaN floor or clearance: all
//! reject. The check is never wrongly valid; it may be wrongly invalid.

use super::{Counters, MOTION_EPS, Space, lerp};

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
    let ca = space.clearance(&curve.at(0.0));
    let cb = space.clearance(&curve.at(1.0));
    counters.clearance_evals += 2;
    certify_with_ends(space, curve, [ca, cb], floor, budget, counters)
}

/// [`certify`] with the clearances of the curve's two ends already measured
/// (`ends[0]` at `t = 0`, `ends[1]` at `t = 1`); the caller vouches that
/// they are the clearances of the configurations the curve starts and ends
/// at.
pub fn certify_with_ends<const D: usize, S: Space<D> + ?Sized, C: Curve<D> + ?Sized>(
    space: &S,
    curve: &C,
    ends: [f32; 2],
    floor: f32,
    budget: u32,
    counters: &mut Counters,
) -> bool {
    let reject_below = floor + 0.5 * MOTION_EPS;
    if !(ends[0] >= reject_below && ends[1] >= reject_below) {
        return false;
    }
    let l = space.motion_bound(&[0.0; D], &curve.rate());
    if !l.is_finite() {
        return false;
    }
    if l <= 0.0 {
        return true;
    }
    let reach = |c: f32| (c - floor) / l;
    let mut spent = 0u32;
    // (t0, reach at t0, t1, reach at t1)
    let mut stack: heapless::Vec<[f32; 4], 64> = heapless::Vec::new();
    let _ = stack.push([0.0, reach(ends[0]), 1.0, reach(ends[1])]);
    while let Some([t0, r0, t1, r1]) = stack.pop() {
        if r0 + r1 >= t1 - t0 {
            continue;
        }
        let tm = 0.5 * (t0 + t1);
        if !(tm > t0 && tm < t1) || spent >= budget {
            // Adjacent floats: the interval cannot be split any further.
            return false;
        }
        spent += 1;
        let c = space.clearance(&curve.at(tm));
        counters.clearance_evals += 1;
        if !(c >= reject_below) {
            return false;
        }
        let rm = reach(c);
        // The half whose outer end is the less clear is examined first (it
        // is popped first): see "Order" in the module docs.
        let (left, right) = ([t0, r0, tm, rm], [tm, rm, t1, r1]);
        let (first, second) = if r0 <= r1 {
            (left, right)
        } else {
            (right, left)
        };
        if stack.push(second).is_err() || stack.push(first).is_err() {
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
