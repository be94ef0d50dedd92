//! Time parameterisation of a joint path into a stream of setpoints.
//!
//! [`Trajectory::new`] turns a path of joint waypoints into a motion that
//! starts and ends at rest exactly at the first and last waypoint, keeps every
//! joint within its velocity and acceleration limits, and does not stop at the
//! interior waypoints: it cuts each corner with a parabolic blend that passes
//! within a tolerance of the waypoint. [`Trajectory::setpoints`] then yields a
//! [`Setpoint`] every control period, computed on the fly; nothing holds the
//! whole trajectory.
//!
//! ```
//! use urplan_core::collision::Scene;
//! use urplan_core::kinematics::{Joints, UR3};
//! use urplan_core::scenes::EXP3;
//! use urplan_core::space::JointSpace;
//! use urplan_core::traj::{Settings, Trajectory, PERIOD_E_SERIES};
//!
//! let scene: Scene<8> = Scene::from_spec(&EXP3).unwrap();
//! let space = JointSpace::new(&scene);
//! let (a, b) = (EXP3.start_q, EXP3.goal_q_candidates[0]);
//! let off = [0.05, 0.1, -0.1, 0.0, 0.0, 0.3];
//! let mid: Joints = core::array::from_fn(|j| 0.5 * (a[j] + b[j]) + off[j]);
//! let path = [a, mid, b];
//! let settings = Settings { period: PERIOD_E_SERIES, ..Settings::default() };
//! let traj: Trajectory<16> = Trajectory::new(&path, &UR3.limits, &settings, &space).unwrap();
//! assert!(traj.duration() < traj.stop_and_go_duration());
//! let mut n = 0;
//! for sp in traj.setpoints() {
//!     assert!(scene.is_valid(&sp.q));
//!     n += 1;
//! }
//! assert_eq!(n, traj.setpoint_count());
//! assert_eq!(traj.setpoints().last().unwrap().q, b);
//! ```
//!
//! # Method: linear segments, parabolic blends, junction speeds
//!
//! Every joint moves in lockstep: on segment `k` (waypoint `k` to `k + 1`,
//! direction `Δq_k`) the configuration is `q_k + s(t)·Δq_k` with one scalar
//! `s` from 0 to 1, so all joints start, cruise and stop together. Its rate
//! `ṡ` is at most `σ_k = min_j v_j/|Δq_kj|` and its acceleration at most
//! `α_k = min_j a_j/|Δq_kj|`; the segment's motion is a scalar trapezoid
//! (accelerate, cruise, decelerate) between the speeds at its two ends.
//!
//! At an interior waypoint `i` the arm arrives with joint velocity
//! `v_in = λ_i σ_{i-1} Δq_{i-1}` and leaves with `v_out = λ_i σ_i Δq_i`
//! (`λ_i ∈ [0, 1]` is the corner's speed, as a fraction of the two segments'
//! top speeds). In between, for `2τ` seconds with
//! `τ = max_j |v_out − v_in|_j / (2 a_j)`, the acceleration is the constant
//! `(v_out − v_in)/(2τ)`: the path is a parabola (a quadratic Bézier with
//! control points `q_i − v_in τ`, `q_i`, `q_i + v_out τ`), the velocity moves
//! linearly from `v_in` to `v_out`, and the binding joint uses its full
//! acceleration. The blend passes `|v_out − v_in|·τ/4` from the waypoint, so
//! `λ_i` is capped by the tolerance (deviation grows as `λ²`), by the blend
//! fitting in half of each neighbouring segment, by the speed limits (`λ ≤ 1`),
//! and, through a backward and a forward pass over the corners (as CNC
//! look-ahead planners do), by what the segments' acceleration can reach from
//! the next and previous corner. The first and last waypoints have `λ = 0`.
//!
//! This is not Kunz & Stilman's time-optimal parameterisation: a segment's
//! speed only changes along the straight part, and the corner speed follows a
//! fixed ratio of the segments' limits, which keeps the construction two
//! closed-form passes with no phase-plane integration.
//!
//! # Jerk (optional)
//!
//! The motion above has piecewise-constant acceleration. With
//! [`Settings::jerk`] `= J > 0`, the stream is that motion averaged over a
//! sliding window of `T = 2·max_j a_j / J` seconds, at least one period
//! (a moving-average FIR
//! filter, as in Biagiotti & Melchiorri's FIR trajectory generators): the
//! average of a velocity- and acceleration-bounded motion obeys the same
//! bounds, its acceleration `(q̇(t) − q̇(t − T))/T` changes by at most
//! `2·a/T = J` per second, all joints share the window (still
//! synchronised), and the motion is `T` longer. The setpoint comes from the
//! integral of the piecewise-quadratic motion at the window's two ends (two
//! cursors, no sample buffer). Averaging stays on the line along straight
//! pieces and cuts curves by at most `a·T²/24` per joint, which the blend
//! certification adds to its slack (below); interior stops rest for `T` so
//! that no window mixes the segments before and after them.
//!
//! # Collision
//!
//! Everything is certified by the planner's own certifier,
//! [`certify`](mod@crate::space::certify) (one rule, one epsilon
//! [`MOTION_EPS`](crate::space::MOTION_EPS)), in the [`Space`](crate::space::Space)
//! given to [`Trajectory::new`]. Each straight segment is certified at the
//! planner's floor [`PLANNER_FLOOR`](crate::space::PLANNER_FLOOR) (unless [`Settings::check_segments`] is
//! off): exactly the check [`Space::motion_valid`](crate::space::Space::motion_valid)
//! makes of the same two waypoints, so a segment the planner certified (in
//! path order; the planner certifies every edge it returns in path order)
//! passes here too, within [`Settings::certify_budget`].
//!
//! The controller moves along the chord between two setpoints, not along the
//! curve. On a straight piece the chord lies on the segment. Anywhere else it
//! strays at most `aᵢ·h²/8` per joint from the curve (`|q̈ᵢ| ≤ aᵢ`), and the
//! jerk filter's average at most `aᵢ·T²/24` more, so each blend (a quadratic
//! Bézier, its joint velocity bounded by twice its largest control-polygon
//! leg) and the straight stretch the arm covers within one period plus half
//! a jerk window before and after it, is certified at the floor
//!
//! ```text
//! PLANNER_FLOOR + motion_bound(0, a·(h²/8 + T²/24))   (= Σᵢ Rᵢ·aᵢ·(h²/8 + T²/24) in joint space)
//! ```
//!
//! (7·10⁻⁵ m above the planner's floor for the UR3 at 125 Hz without a jerk
//! limit). The blend and its approaches are evaluated in `f32` (no `f64`
//! unit on a Cortex-M4F), so each one's floor is higher still by the motion
//! bound of its evaluation's proven error (about 10⁻⁷ m for a blend and
//! 10⁻⁶ m for an approach; the proofs are on `curves::Blend` and
//! `curves::Approach`); a blend and its approaches share their ends,
//! measured once. Hence every chord between consecutive (exact, unrounded)
//! setpoints keeps a clearance of at least `PLANNER_FLOOR`, the planner's
//! own guarantee. Interior stops are aligned to the setpoint grid (a dwell
//! of less than one period), so that no chord cuts a stopped corner. A blend
//! that fails is shrunk (its `λ` halved, up to [`Settings::max_shrinks`]
//! times) and, as a last resort, replaced by a full stop at its waypoint,
//! which follows the certified segments exactly.
//!
//! # Quantisation
//!
//! Setpoint `k` is at `t = k·h` (the period `h` as given, in `f64`,
//! reported as `f32`); there are `⌈T/h⌉ + 1` of them for a duration `T`
//! (which includes the dwells at interior stops, each `< h` plus the jerk
//! window, and the jerk window itself). The
//! last one is at `⌈T/h⌉·h ≥ T`, where the motion is already at rest, and it
//! is the goal waypoint itself (bit for bit) with zero velocity; the first is
//! the start waypoint itself. Because the motion is at rest at both ends and
//! `C¹` with bounded acceleration in between, finite differences of the
//! samples (averages of velocity and acceleration) obey the same limits.
//! Evaluation is in `f64`; the only error in a setpoint is its rounding to
//! `f32` (half an ulp). The speed limits used inside are lowered by `ulp(q)/h`
//! (at most 5·10⁻⁴ rad/s), so finite-difference velocities of the `f32`
//! stream meet the limits with no tolerance at all; finite-difference
//! accelerations meet them within `2·ulp(q)/h²` (up to 0.24 rad/s² at
//! 500 Hz for |q| ≥ 4 rad: lowering the limit by that much would cost too
//! much), and
//! second differences of the `f32` velocities meet a jerk limit within
//! `2·ulp(q̇)/h²`.

// Joint-indexed arrays (limits, radii, Δq) read clearer indexed by joint.
#![allow(clippy::needless_range_loop)]

mod curves;
mod piece;
mod profile;
mod stream;
mod table;
#[cfg(test)]
mod tests;

pub use stream::Setpoints;
pub use table::{TrajStats, Trajectory};

use crate::kinematics::Joints;
use core::fmt;

/// One joint setpoint of the stream.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setpoint {
    /// Time since the start of the motion, seconds (`k` control periods).
    pub t: f32,
    /// Joint positions, radians.
    pub q: Joints,
    /// Joint velocities, rad/s.
    pub qd: Joints,
}

/// The UR3 CB3 controller's period, seconds (125 Hz).
pub const PERIOD_CB3: f32 = 0.008;
/// The e-Series controller's period, seconds (500 Hz).
pub const PERIOD_E_SERIES: f32 = 0.002;

/// How to parameterise a path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Fraction of the joint limits to use, `0 < speed ≤ 1`: velocity limits
    /// are scaled by `speed` and acceleration limits by `speed²`, so the same
    /// path shape is followed `1/speed` times slower.
    pub speed: f32,
    /// Control period `h`, seconds (`> 0`, at most 1 s); see [`PERIOD_CB3`].
    pub period: f32,
    /// Largest deviation of a blend from its waypoint, radians, per joint
    /// (`≥ 0`; 0 means stop at every corner that is not straight).
    pub tolerance: f32,
    /// Certify the straight segments too (the blends are always certified).
    pub check_segments: bool,
    /// How many times a blend that is not collision-free is halved before its
    /// waypoint becomes a full stop.
    pub max_shrinks: u8,
    /// Most clearance evaluations spent inside one segment, blend or
    /// approach (besides its two ends); beyond it the curve counts as not
    /// certified.
    pub certify_budget: u32,
    /// Jerk limit, rad/s³ on every joint (scaled by `speed³`); 0 = none.
    /// Met by a moving-average filter of the motion: see the module docs.
    pub jerk: f32,
}

impl Default for Settings {
    /// Full speed, CB3 period, 0.05 rad tolerance, segments checked, 6 shrinks,
    /// 16384 evaluations per curve, no jerk limit.
    fn default() -> Self {
        Self {
            speed: 1.0,
            period: PERIOD_CB3,
            tolerance: 0.05,
            check_segments: true,
            max_shrinks: 6,
            certify_budget: 16384,
            jerk: 0.0,
        }
    }
}

/// Why a path could not be parameterised.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum TrajError {
    /// The speed fraction is not in `(0, 1]` (or is NaN).
    InvalidSpeed {
        /// The value given.
        speed: f32,
    },
    /// The control period is not a finite number in `(0, 1]` seconds.
    InvalidPeriod {
        /// The value given, seconds.
        period: f32,
    },
    /// The jerk limit is negative, infinite or NaN.
    InvalidJerk {
        /// The value given, rad/s³.
        jerk: f32,
    },
    /// The path tolerance is negative or not finite.
    InvalidTolerance {
        /// The value given, radians.
        tolerance: f32,
    },
    /// A joint's velocity or acceleration limit is not a finite positive number,
    /// or its position range is empty.
    InvalidLimit {
        /// 0-based joint index.
        joint: usize,
    },
    /// The path has no waypoint.
    EmptyPath,
    /// A waypoint has a NaN or infinite joint value.
    NotFinite {
        /// 0-based waypoint index in the path.
        waypoint: usize,
        /// 0-based joint index.
        joint: usize,
    },
    /// A waypoint lies outside a joint's position limits.
    OutOfLimits {
        /// 0-based waypoint index in the path.
        waypoint: usize,
        /// 0-based joint index.
        joint: usize,
        /// The value, radians.
        value: f32,
        /// Lower limit, radians.
        lower: f32,
        /// Upper limit, radians.
        upper: f32,
    },
    /// More distinct waypoints than the trajectory's capacity `W`.
    TooManyWaypoints {
        /// Distinct waypoints in the path (repeats removed).
        waypoints: usize,
        /// The capacity.
        capacity: usize,
    },
    /// A waypoint is in collision (clearance `≤ 0` with the scene's margin).
    WaypointInCollision {
        /// 0-based waypoint index in the path.
        waypoint: usize,
        /// Its clearance, metres.
        clearance: f32,
    },
    /// A straight segment could not be certified collision-free.
    SegmentNotCertified {
        /// 0-based index of the segment's first waypoint in the path.
        from: usize,
        /// 0-based index of its last waypoint.
        to: usize,
    },
    /// A segment's joint rates are not representable in `f32`: it is
    /// shorter than about 10⁻³⁰ rad, or the speed fraction is below about 10⁻¹⁹.
    DegenerateSegment {
        /// 0-based index of the segment's first waypoint in the path.
        from: usize,
        /// 0-based index of its last waypoint.
        to: usize,
    },
    /// The motion would need more than 2²⁴ setpoints (`f32` time would lose
    /// whole periods).
    TooLong {
        /// The motion's duration, seconds.
        duration: f32,
    },
}

impl fmt::Display for TrajError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            TrajError::InvalidSpeed { speed } => {
                write!(f, "speed fraction {speed} is not in (0, 1]")
            }
            TrajError::InvalidPeriod { period } => {
                write!(f, "control period {period} s is not in (0, 1] s")
            }
            TrajError::InvalidJerk { jerk } => {
                write!(f, "jerk limit {jerk} rad/s^3 is not a finite number >= 0")
            }
            TrajError::InvalidTolerance { tolerance } => {
                write!(
                    f,
                    "path tolerance {tolerance} rad is not a finite number >= 0"
                )
            }
            TrajError::InvalidLimit { joint } => write!(
                f,
                "joint {}: velocity/acceleration limit not a finite positive number, or empty position range",
                joint + 1
            ),
            TrajError::EmptyPath => f.write_str("the path has no waypoint"),
            TrajError::NotFinite { waypoint, joint } => {
                write!(
                    f,
                    "waypoint {waypoint}: joint {} is not a finite number",
                    joint + 1
                )
            }
            TrajError::OutOfLimits {
                waypoint,
                joint,
                value,
                lower,
                upper,
            } => write!(
                f,
                "waypoint {waypoint}: joint {} at {value} rad is outside its limits [{lower}, {upper}] rad",
                joint + 1
            ),
            TrajError::TooManyWaypoints {
                waypoints,
                capacity,
            } => write!(
                f,
                "{waypoints} distinct waypoints exceed the trajectory capacity of {capacity}"
            ),
            TrajError::WaypointInCollision {
                waypoint,
                clearance,
            } => {
                write!(
                    f,
                    "waypoint {waypoint} is in collision (clearance {clearance} m)"
                )
            }
            TrajError::SegmentNotCertified { from, to } => write!(
                f,
                "segment from waypoint {from} to {to} could not be certified collision-free"
            ),
            TrajError::DegenerateSegment { from, to } => write!(
                f,
                "segment from waypoint {from} to {to} is too short (or the speed too small) for its rates to be represented"
            ),
            TrajError::TooLong { duration } => {
                write!(f, "a {duration} s motion needs more than 2^24 setpoints")
            }
        }
    }
}

impl core::error::Error for TrajError {}
