//! The independent monitor of an executed motion: every executed setpoint
//! and every executed chord (the straight joint motion the controller makes
//! between two consecutive setpoints) checked against the scene with the
//! planner's own certifier, [`certify_with_ends`], at the floor
//! [`floor`] derived below, and every executed setpoint compared with the
//! one sent.
//!
//! # Why whatever the trajectory certifies, the monitor accepts
//!
//! 1. **Planner.** Every edge of a solved path is certified at
//!    [`PLANNER_FLOOR`] (`MOTION_EPS/2`): every point of it keeps at least
//!    that clearance.
//! 2. **Trajectory** ([`urplan_core::traj`], "Collision"). Its straight
//!    segments are certified by the same check at the same floor; its
//!    blends, and the line within one period (plus half a jerk window) of
//!    them, at `PLANNER_FLOOR` plus the farthest a chord between setpoints
//!    strays from the curve. So every chord between consecutive *exact*
//!    setpoints keeps at least `PLANNER_FLOOR`.
//! 3. **Executed chords.** The controller executes chords between the
//!    setpoints as the wire carries them, in µrad, and the monitor measures
//!    them in `f32`. Per joint, a configuration the monitor measures is at
//!    most [`POSITION_SLOP_RAD`] from the exact chord point it stands for:
//!    0.5 µrad for the wire's rounding, plus four `f32` roundings of a joint
//!    angle within ±2π (half an ulp, `2⁻²²` rad, each): the setpoint
//!    itself, its decoding from µrad, the monitor's interpolation along the
//!    chord, and the trajectory certifier's own evaluation of its curve. An
//!    offset of `δ` per joint moves the arm by at most
//!    `S = motion_bound(0, δ)` (`Σᵢ Rᵢ·δ`), so the true clearance along an
//!    executed chord is at least `PLANNER_FLOOR − S`, and a measured one at
//!    least `PLANNER_FLOOR − S − CLEARANCE_ROUNDING_M` (the allowance for
//!    evaluating the clearance itself in `f32`: FK and distances, a few ulps
//!    of ~1 m; this one term is an estimate, not a bound).
//! 4. **Monitor.** It certifies each executed chord at
//!    `F = PLANNER_FLOOR − S − CLEARANCE_ROUNDING_M − MOTION_EPS/2`. The
//!    certifier rejects only a measured clearance below `F + MOTION_EPS/2`,
//!    which by 3 no point of an executed chord has, and every measured point
//!    certifies at least `MOTION_EPS/(2L)` of the chord on each side, so the
//!    bisection finishes. Hence it accepts.
//!
//! What acceptance guarantees in turn: every executed chord keeps a
//! clearance of at least `F` (−3.7 µm for the UR3: never closer to an
//! obstacle than the scene's margin minus 3.7 µm). A chord through an
//! obstacle, or one that enters the margin by more than that, is rejected.

use urplan_core::kinematics::{DOF, Joints};
use urplan_core::space::{Counters, Line, MOTION_EPS, PLANNER_FLOOR, Space, certify_with_ends};
use urplan_driver::msg::urad_to_rad;

/// Half an ulp of a joint angle within ±2π (`2π < 8`): `2⁻²²` rad.
const HALF_ULP_2PI: f32 = 2.0 * f32::EPSILON;

/// Per joint, how far a configuration the monitor measures on an executed
/// chord can be from the exact trajectory chord point it stands for,
/// radians: the wire's rounding to whole µrad (0.5 µrad) and four `f32`
/// roundings (see the [module docs](self), step 3). About 1.45 µrad.
pub const POSITION_SLOP_RAD: f32 = 0.5e-6 + 4.0 * HALF_ULP_2PI;

/// Allowance for the `f32` evaluation of the clearance itself, metres.
pub const CLEARANCE_ROUNDING_M: f32 = 1e-6;

/// Largest difference between a sent setpoint and the executed one that
/// counts as the same setpoint, radians: the µrad rounding and the decoding,
/// with room.
pub const DEVIATION_RAD: f32 = 1e-6;

/// The floor at which the monitor certifies executed chords in `space`,
/// metres: `PLANNER_FLOOR − motion_bound(0, POSITION_SLOP_RAD) −
/// CLEARANCE_ROUNDING_M − MOTION_EPS/2` (see the [module docs](self)).
pub fn floor<S: Space<DOF> + ?Sized>(space: &S) -> f32 {
    let slop = space.motion_bound(&[0.0; DOF], &[POSITION_SLOP_RAD; DOF]);
    PLANNER_FLOOR - slop - CLEARANCE_ROUNDING_M - 0.5 * MOTION_EPS
}

/// What the monitor saw of an executed motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// Smallest clearance over every executed setpoint, metres.
    pub min_clearance: f32,
    /// Executed chords (consecutive distinct setpoints) not certified at
    /// [`floor`](Report::floor).
    pub unsafe_steps: usize,
    /// Index of the first executed setpoint that ends an uncertified chord.
    pub first_unsafe: Option<usize>,
    /// Executed setpoints farther than [`DEVIATION_RAD`] from the one sent
    /// with the same index (or with no sent one).
    pub deviating: usize,
    /// The floor the chords were certified at, metres.
    pub floor: f32,
    /// Clearance evaluations the monitor spent.
    pub clearance_evals: u32,
}

impl Report {
    /// No uncertified chord, no setpoint in collision, none deviating.
    pub fn safe(&self) -> bool {
        self.unsafe_steps == 0 && self.min_clearance >= 0.0 && self.deviating == 0
    }
}

/// What the monitor saw along a sequence of executed configurations.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Chords {
    /// Configurations checked.
    pub configurations: usize,
    /// Smallest clearance over every configuration, metres.
    pub min_clearance: f32,
    /// Chords (consecutive distinct configurations) not certified at `floor`.
    pub unsafe_steps: usize,
    /// Index of the first configuration in collision or ending an
    /// uncertified chord.
    pub first_unsafe: Option<usize>,
    /// Clearance evaluations spent.
    pub clearance_evals: u32,
}

impl Chords {
    /// Every configuration and every chord between them is collision-free.
    pub fn safe(&self) -> bool {
        self.unsafe_steps == 0 && self.min_clearance >= 0.0
    }
}

/// Checks executed configurations (RTDE samples, the simulated UR's
/// executed periods, a predicted motion) in `scene`: [`chords`] at the
/// monitor's [`floor`].
pub fn check_executed<const B: usize>(
    scene: &urplan_core::collision::Scene<B>,
    qs: &[Joints],
) -> Chords {
    let space = urplan_core::space::JointSpace::new(scene);
    chords(&space, qs.iter().copied(), floor(&space))
}

/// Measures every configuration of `qs` and certifies every chord between
/// consecutive distinct ones at `floor` with the planner's certifier: the
/// one walk behind [`check`] and the simulated UR's monitor.
pub fn chords<S: Space<DOF> + ?Sized>(
    space: &S,
    qs: impl IntoIterator<Item = Joints>,
    floor: f32,
) -> Chords {
    let mut out = Chords {
        configurations: 0,
        min_clearance: f32::INFINITY,
        unsafe_steps: 0,
        first_unsafe: None,
        clearance_evals: 0,
    };
    let mut counters = Counters::default();
    let mut prev: Option<(Joints, f32)> = None;
    for (k, q) in qs.into_iter().enumerate() {
        out.configurations += 1;
        let c = space.clearance(&q);
        counters.clearance_evals += 1;
        out.min_clearance = out.min_clearance.min(c);
        let mut bad = c.is_nan() || c < 0.0;
        if let Some((p, cp)) = prev
            && p != q
        {
            let chord = Line { a: p, b: q };
            if !certify_with_ends(space, &chord, [cp, c], floor, u32::MAX, &mut counters) {
                out.unsafe_steps += 1;
                bad = true;
            }
        }
        if bad {
            out.first_unsafe.get_or_insert(k);
        }
        prev = Some((q, c));
    }
    out.clearance_evals = counters.clearance_evals;
    out
}

/// Checks the executed setpoints `executed` (µrad, as the wire carries
/// them, in execution order) against `space` and against the setpoints
/// `sent` (radians, the trajectory's stream in order).
pub fn check<S: Space<DOF> + ?Sized>(
    space: &S,
    sent: &[Joints],
    executed: &[[i32; DOF]],
) -> Report {
    let floor = floor(space);
    let qs = || {
        executed
            .iter()
            .map(|e| -> Joints { core::array::from_fn(|j| urad_to_rad(e[j])) })
    };
    let walk = chords(space, qs(), floor);
    let deviating = qs()
        .enumerate()
        .filter(|(k, q)| {
            sent.get(*k)
                .is_none_or(|m| m.iter().zip(q).any(|(x, y)| (x - y).abs() > DEVIATION_RAD))
        })
        .count();
    Report {
        min_clearance: walk.min_clearance,
        unsafe_steps: walk.unsafe_steps,
        first_unsafe: walk.first_unsafe,
        deviating,
        floor,
        clearance_evals: walk.clearance_evals,
    }
}

/// The setpoints as the wire carries them: each joint rounded to whole µrad
/// (`None` for a value the wire cannot carry).
pub fn quantise(setpoints: &[Joints]) -> Option<Vec<[i32; DOF]>> {
    setpoints
        .iter()
        .map(|q| {
            let mut out = [0i32; DOF];
            for j in 0..DOF {
                out[j] = urplan_driver::msg::rad_to_urad(q[j])?;
            }
            Some(out)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use urplan_core::collision::Scene;
    use urplan_core::scenes::EXP1;
    use urplan_core::space::JointSpace;

    #[test]
    fn the_floor_is_a_few_micrometres_below_the_margin() {
        let scene: Scene<8> = Scene::from_spec(&EXP1).unwrap();
        let space = JointSpace::new(&scene);
        let f = floor(&space);
        // Σ Rᵢ = 1.865 m: 1.865 · 1.454 µrad + 1 µm below zero.
        let radii: f32 = scene.sweep_radii().iter().sum();
        let want = -(radii * POSITION_SLOP_RAD + CLEARANCE_ROUNDING_M);
        assert!((f - want).abs() < 1e-8, "{f} vs {want}");
        assert!(f < -3.5e-6 && f > -4e-6, "{f}");
    }

    #[test]
    fn a_chord_through_an_obstacle_is_rejected() {
        let scene: Scene<8> = Scene::from_spec(&EXP1).unwrap();
        let space = JointSpace::new(&scene);
        // exp1's start and its goal: the straight joint motion between them
        // passes through a slab (the planner needs a detour).
        let (a, b) = (EXP1.start_q, EXP1.goal_q_candidates[0]);
        let dense_min = (0..=1000)
            .map(|k| space.clearance(&urplan_core::space::lerp(&a, &b, k as f32 / 1000.0)))
            .fold(f32::INFINITY, f32::min);
        assert!(dense_min < 0.0, "the test needs a colliding chord");
        let sent = [a, b];
        let r = check(&space, &sent, &quantise(&sent).unwrap());
        assert_eq!(r.unsafe_steps, 1, "{r:?}");
        assert_eq!(r.first_unsafe, Some(1));
        assert!(!r.safe());
        assert!(r.min_clearance >= 0.0, "both ends are free");
    }

    #[test]
    fn deviating_setpoints_are_counted() {
        let scene: Scene<8> = Scene::from_spec(&EXP1).unwrap();
        let space = JointSpace::new(&scene);
        let q = EXP1.start_q;
        let mut moved = q;
        moved[0] += 1e-4;
        let r = check(&space, &[q, q], &quantise(&[q, moved]).unwrap());
        assert_eq!(r.deviating, 1);
        assert_eq!(r.unsafe_steps, 0);
    }
}
