//! Closed-form inverse kinematics of the UR family.
//!
//! The geometry is that of Hawkins' `ur_kinematics` ("Analytic Inverse
//! Kinematics for the Universal Robots UR-5/UR-10 Arms", 2013), derived
//! again for the standard DH chain of [`DhParams`]:
//!
//! 1. `q1` from the wrist point `p05 = p − d6·z6`, which must lie at the
//!    lateral offset `d4` from the plane of the arm: `q1 = ψ + π/2 ± acos(d4/r)`
//!    with `ψ = atan2(p05y, p05x)`, `r = |p05xy|` (two branches).
//! 2. `q5 = ±acos(z6 · z1)`, `z1 = (sin q1, −cos q1, 0)` being the common axis
//!    of joints 2–4 (two branches).
//! 3. `q6` from `x6 · z1 = sin q5 cos q6` and `y6 · z1 = −sin q5 sin q6`; when
//!    `|sin q5| <` [`WRIST_SINGULAR_EPS`] joints 4 and 6 are aligned, `q6` is
//!    free and the caller's [`IkOptions::free_q6`] is used.
//! 4. `q2, q3, q4` from the planar three-link problem in frame 1 (two elbow
//!    branches).
//!
//! Up to 8 solutions, no iteration, no allocation.

use super::fk::{Pose, link_transform};
use super::model::{DOF, DhParams, JointLimits, Joints};
use super::rotation::{ROTATION_TOLERANCE, check_rotation};
use core::f32::consts::{FRAC_PI_2, PI, TAU};
use core::fmt;
use heapless::Vec;

/// Below this `|sin q5|` the wrist is treated as singular and `q6` is free.
pub const WRIST_SINGULAR_EPS: f32 = 1e-4;

/// Below this distance (metres) from the base axis the wrist point makes
/// `q1` undefined: the shoulder singularity.
pub const SHOULDER_SINGULAR_EPS: f32 = 1e-6;

/// Slack, metres, within which a pose just outside the boundary of the
/// workspace (by f32 rounding) is still solved, by clamping to the boundary.
const BOUNDARY_EPS: f32 = 1e-5;

/// How [`inverse`] picks among solutions and fills free joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkOptions {
    /// Write each solution as the 2π-equivalent (within the limits) nearest
    /// to this configuration; otherwise each joint is wrapped to `[−π, π)`
    /// (or the nearest equivalent inside tighter limits).
    pub near: Option<Joints>,
    /// `q6`, radians, used when the wrist is singular (`sin q5 ≈ 0`).
    pub free_q6: f32,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            near: None,
            free_q6: 0.0,
        }
    }
}

/// Up to 8 IK solutions of one pose.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolutions {
    /// The solutions, each within the joint limits, radians.
    pub solutions: Vec<Joints, 8>,
    /// `true` when the wrist was singular and `q6` was taken from
    /// [`IkOptions::free_q6`].
    pub wrist_singular: bool,
}

impl core::ops::Deref for IkSolutions {
    type Target = [Joints];
    fn deref(&self) -> &[Joints] {
        &self.solutions
    }
}

/// Why a pose has no IK solution.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum IkError {
    /// An element of the pose is NaN or infinite: 0–2 position x, y, z,
    /// 3–11 rotation row-major (r11 .. r33).
    NotFinite {
        /// Index of the element.
        element: u8,
    },
    /// The rotation is not orthonormal with determinant +1; `deviation` is
    /// the largest `|RᵀR − I|` element or `|det R − 1|`.
    NotRotation {
        /// The deviation found (tolerance [`ROTATION_TOLERANCE`]).
        deviation: f32,
    },
    /// The wrist point `p − d6·z6` lies on the base axis: `q1` is undefined
    /// (the shoulder singularity) and the pose cannot be reached.
    ShoulderSingularity {
        /// Distance of the wrist point from the base axis, metres.
        distance: f32,
    },
    /// The wrist point lies inside the cylinder of radius `d4` around the
    /// base axis, which no configuration reaches.
    InsideShoulderCylinder {
        /// How far inside, metres.
        by: f32,
    },
    /// The elbow cannot close the triangle shoulder–elbow–wrist for any
    /// branch: the pose is too far (or too near the shoulder).
    OutOfReach {
        /// The smallest amount by which a branch misses, metres.
        by: f32,
    },
    /// Solutions exist but none fits the joint limits.
    OutOfLimits {
        /// 0-based index of a joint that broke its limits.
        joint: u8,
    },
}

impl fmt::Display for IkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const NAMES: [&str; 12] = [
            "position x",
            "position y",
            "position z",
            "r11",
            "r12",
            "r13",
            "r21",
            "r22",
            "r23",
            "r31",
            "r32",
            "r33",
        ];
        match *self {
            IkError::NotFinite { element } => {
                let name = NAMES.get(element as usize).copied().unwrap_or("element");
                write!(f, "pose {name} is not a finite number")
            }
            IkError::NotRotation { deviation } => write!(
                f,
                "rotation is not orthonormal with determinant +1 (deviation {deviation:.2e} > {ROTATION_TOLERANCE:.0e})"
            ),
            IkError::ShoulderSingularity { distance } => write!(
                f,
                "shoulder singularity: the wrist point is {distance:.2e} m from the base axis, q1 is undefined"
            ),
            IkError::InsideShoulderCylinder { by } => write!(
                f,
                "unreachable: the wrist point is {by:.4} m inside the shoulder cylinder (radius d4)"
            ),
            IkError::OutOfReach { by } => {
                write!(
                    f,
                    "unreachable: the elbow misses the wrist point by {by:.4} m"
                )
            }
            IkError::OutOfLimits { joint } => {
                write!(
                    f,
                    "no solution within the joint limits (joint {} breaks them)",
                    joint + 1
                )
            }
        }
    }
}

impl core::error::Error for IkError {}

/// Checks that a pose is finite and its rotation is proper and orthonormal
/// (within [`ROTATION_TOLERANCE`], by [`check_rotation`]).
pub fn check_pose(pose: &Pose) -> Result<(), IkError> {
    let p = pose.translation.vector;
    for i in 0..3 {
        if !p[i].is_finite() {
            return Err(IkError::NotFinite { element: i as u8 });
        }
    }
    let r = pose.rotation.matrix();
    for i in 0..3 {
        for j in 0..3 {
            if !r[(i, j)].is_finite() {
                return Err(IkError::NotFinite {
                    element: (3 + 3 * i + j) as u8,
                });
            }
        }
    }
    let rows = [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]);
    check_rotation(&rows).map_err(|e| IkError::NotRotation {
        deviation: e.deviation,
    })
}

/// Wraps an angle into `[−π, π)`.
pub fn wrap_pi(x: f32) -> f32 {
    // floorf is exact and cheap; libm's fmodf is a bit-by-bit loop.
    let y = x - TAU * libm::floorf((x + PI) / TAU);
    // Rounding may land exactly on ±π or a hair outside.
    if y >= PI {
        y - TAU
    } else if y < -PI {
        y + TAU
    } else {
        y
    }
}

/// The 2π-equivalent of `x` within `[lower, upper]` nearest to `reference`,
/// or `None` when no equivalent lies within the range.
pub fn nearest_equivalent(x: f32, reference: f32, lower: f32, upper: f32) -> Option<f32> {
    let base = wrap_pi(x);
    let k = libm::roundf((reference - base) / TAU);
    let mut best: Option<f32> = None;
    for dk in [-1.0, 0.0, 1.0, -2.0, 2.0] {
        let c = base + (k + dk) * TAU;
        if c >= lower && c <= upper {
            match best {
                Some(b) if (b - reference).abs() <= (c - reference).abs() => {}
                _ => best = Some(c),
            }
        }
    }
    best
}

/// Every closed-form IK solution (up to 8) of the flange `pose`, given in the
/// robot base frame, each within `limits`.
///
/// Solutions come in the order (q1 branch, q5 branch, elbow branch); near a
/// boundary or a singularity branches may coincide and are then returned
/// once.
pub fn inverse(
    dh: &DhParams,
    limits: &JointLimits,
    pose: &Pose,
    opts: &IkOptions,
) -> Result<IkSolutions, IkError> {
    check_pose(pose)?;
    let r = pose.rotation.matrix();
    let p = pose.translation.vector;
    let (d4, d6, a2, a3) = (dh.d[3], dh.d[5], dh.a[1], dh.a[2]);
    let (xx, xy) = (r[(0, 0)], r[(1, 0)]);
    let (yx, yy) = (r[(0, 1)], r[(1, 1)]);
    let (zx, zy) = (r[(0, 2)], r[(1, 2)]);

    // 1. Shoulder: q1.
    let p05x = p.x - d6 * zx;
    let p05y = p.y - d6 * zy;
    let rxy = libm::sqrtf(p05x * p05x + p05y * p05y);
    if rxy < SHOULDER_SINGULAR_EPS {
        return Err(IkError::ShoulderSingularity { distance: rxy });
    }
    if rxy < d4.abs() - BOUNDARY_EPS {
        return Err(IkError::InsideShoulderCylinder { by: d4.abs() - rxy });
    }
    let psi = libm::atan2f(p05y, p05x);
    let phi = libm::acosf((d4 / rxy).clamp(-1.0, 1.0));
    let q1s = [psi + FRAC_PI_2 + phi, psi + FRAC_PI_2 - phi];

    let mut out = IkSolutions {
        solutions: Vec::new(),
        wrist_singular: false,
    };
    let mut best_miss = f32::INFINITY;
    let mut last_limit_joint: Option<u8> = None;
    for (i1, &q1) in q1s.iter().enumerate() {
        if i1 == 1 && phi == 0.0 {
            break; // both q1 branches coincide
        }
        let (s1, c1) = crate::math::sincos(q1);
        // 2. Wrist 2: z6·z1 = cos q5, and |sin q5| from x6·z1 = s5 c6,
        //    y6·z1 = −s5 s6 (better conditioned than sin(acos(..)) near 0).
        let c5 = zx * s1 - zy * c1;
        let x6z1 = xx * s1 - xy * c1;
        let y6z1 = yx * s1 - yy * c1;
        let s5a = libm::sqrtf(x6z1 * x6z1 + y6z1 * y6z1);
        let singular = s5a < WRIST_SINGULAR_EPS;
        for (i5, s5) in [s5a, -s5a].into_iter().enumerate() {
            if i5 == 1 && singular {
                break; // q5 = 0 or π: both branches are one
            }
            let q5 = libm::atan2f(s5, c5);
            // 3. Wrist 3: q6 from x6·z1 = s5 c6, y6·z1 = −s5 s6.
            let q6 = if singular {
                out.wrist_singular = true;
                opts.free_q6
            } else {
                libm::atan2f(-y6z1 / s5, x6z1 / s5)
            };
            // 4. The planar arm in frame 1: T14 = T01⁻¹ · T06 · (T45 · T56)⁻¹.
            let t01 = link_transform(dh, 0, q1);
            let t46 = link_transform(dh, 4, q5) * link_transform(dh, 5, q6);
            let t14 = t01.inverse() * pose * t46.inverse();
            let (px, py) = (t14.translation.vector.x, t14.translation.vector.y);
            let dist2 = px * px + py * py;
            let c3 = (dist2 - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
            if c3.abs() > 1.0 {
                // Beyond full stretch (c3 > 1) or inside full fold (c3 < −1), in metres.
                let dist = libm::sqrtf(dist2);
                let miss = if c3 > 0.0 {
                    dist - (a2.abs() + a3.abs())
                } else {
                    (a2.abs() - a3.abs()).abs() - dist
                };
                if miss > BOUNDARY_EPS {
                    best_miss = best_miss.min(miss);
                    continue;
                }
            }
            let q3a = libm::acosf(c3.clamp(-1.0, 1.0));
            let r14 = t14.rotation.matrix();
            let q234 = libm::atan2f(r14[(1, 0)], r14[(0, 0)]);
            for (i3, q3) in [q3a, -q3a].into_iter().enumerate() {
                if i3 == 1 && q3a == 0.0 {
                    break;
                }
                let (s3, c3) = crate::math::sincos(q3);
                let q2 = libm::atan2f(py, px) - libm::atan2f(a3 * s3, a2 + a3 * c3);
                let q4 = q234 - q2 - q3;
                let raw = [q1, q2, q3, q4, q5, q6];
                match place(&raw, limits, opts.near.as_ref()) {
                    Ok(q) => {
                        if !out.solutions.iter().any(|s| same(s, &q)) {
                            // At most 2·2·2 = 8 pushes: never full.
                            let _ = out.solutions.push(q);
                        }
                    }
                    Err(j) => last_limit_joint = Some(j),
                }
            }
        }
    }
    if out.solutions.is_empty() {
        return Err(match last_limit_joint {
            Some(joint) => IkError::OutOfLimits { joint },
            None => IkError::OutOfReach { by: best_miss },
        });
    }
    Ok(out)
}

fn same(a: &Joints, b: &Joints) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6)
}

/// Wraps each joint of `raw` into the limits (nearest to `near`, or to 0,
/// i.e. into `[−π, π)` when the limits allow it); `Err(joint)` if impossible.
fn place(raw: &Joints, limits: &JointLimits, near: Option<&Joints>) -> Result<Joints, u8> {
    let mut q = [0.0; DOF];
    for j in 0..DOF {
        let [lo, hi] = limits.position[j];
        let reference = match near {
            Some(n) => n[j],
            None => wrap_pi(raw[j]),
        };
        q[j] = nearest_equivalent(raw[j], reference, lo, hi).ok_or(j as u8)?;
    }
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{ALL_MODELS, UR3, forward, forward_all};
    use proptest::prelude::*;

    /// Position error (m) and rotation error (rad), computed in f64: the
    /// angle θ between two rotations satisfies |Ra − Rb|_F = 2√2·sin(θ/2).
    fn pose_error(a: &Pose, b: &Pose) -> (f64, f64) {
        let dp = (a.translation.vector - b.translation.vector)
            .map(f64::from)
            .norm();
        let (ma, mb) = (a.rotation.matrix(), b.rotation.matrix());
        let fro = (0..9)
            .map(|k| f64::from(ma[k] - mb[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        let dr = 2.0 * (fro / (2.0 * 2f64.sqrt())).min(1.0).asin();
        (dp, dr)
    }

    fn angle_diff(a: f32, b: f32) -> f32 {
        wrap_pi(a - b).abs()
    }

    fn joints() -> impl Strategy<Value = Joints> {
        (
            -TAU..TAU,
            -TAU..TAU,
            -PI..PI,
            -TAU..TAU,
            -TAU..TAU,
            -TAU..TAU,
        )
            .prop_map(|(a, b, c, d, e, f)| [a, b, c, d, e, f])
    }

    /// Away from the wrist singularity (sin q5 = 0), the elbow singularity
    /// (sin q3 = 0) and the shoulder singularity (the wrist point on the
    /// cylinder of radius d4, where the two q1 branches meet): near them the
    /// configuration is not unique, or so ill-conditioned that the f32
    /// rounding of the pose itself moves the solution by more than 1e-3 rad.
    fn regular(q: &Joints) -> bool {
        libm::sinf(q[4]).abs() > 1e-2 && libm::sinf(q[2]).abs() > 1e-2 && shoulder_regular(q)
    }

    fn shoulder_regular(q: &Joints) -> bool {
        let wrist = forward_all(&UR3.dh, q)[5].translation.vector;
        let tangent = wrist.x * wrist.x + wrist.y * wrist.y - UR3.dh.d[3] * UR3.dh.d[3];
        tangent > 1e-2 * 1e-2
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]

        #[test]
        fn every_solution_reaches_the_pose(q in joints()) {
            for model in ALL_MODELS {
                let target = forward(&model.dh, &q);
                // q6 as the hint: at the wrist singularity another q6 may make the pose unreachable.
                let opts = IkOptions { near: None, free_q6: q[5] };
                let sols = inverse(&model.dh, &model.limits, &target, &opts).unwrap();
                for s in sols.iter() {
                    let (dp, dr) = pose_error(&forward(&model.dh, s), &target);
                    prop_assert!(dp < 1e-4, "{}: {s:?} misses by {dp} m", model.name);
                    prop_assert!(dr < 1e-3, "{}: {s:?} misses by {dr} rad", model.name);
                    prop_assert!(model.limits.contains(s));
                }
            }
        }

        #[test]
        fn one_solution_is_the_original(q in joints()) {
            prop_assume!(regular(&q));
            let target = forward(&UR3.dh, &q);
            let opts = IkOptions { near: Some(q), free_q6: q[5] };
            let sols = inverse(&UR3.dh, &UR3.limits, &target, &opts).unwrap();
            let best = sols
                .iter()
                .map(|s| s.iter().zip(&q).map(|(a, b)| angle_diff(*a, *b)).fold(0.0, f32::max))
                .fold(f32::INFINITY, f32::min);
            prop_assert!(best < 1e-3, "closest solution is {best} rad from {q:?}");
            // With `near`, the matching solution is the same number, not just modulo 2π.
            let exact = sols
                .iter()
                .map(|s| s.iter().zip(&q).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max))
                .fold(f32::INFINITY, f32::min);
            prop_assert!(exact < 1e-3);
        }

        #[test]
        fn wrist_singular_pose_uses_the_given_q6(q in joints(), q6 in -PI..PI, flip in proptest::bool::ANY) {
            let mut q = q;
            q[4] = if flip { PI } else { 0.0 };
            prop_assume!(shoulder_regular(&q));
            let target = forward(&UR3.dh, &q);
            // With the original q6 the original configuration comes back.
            let sols = inverse(&UR3.dh, &UR3.limits, &target, &IkOptions { near: Some(q), free_q6: q[5] }).unwrap();
            prop_assert!(sols.wrist_singular);
            if libm::sinf(q[2]).abs() > 1e-2 {
                let best = sols
                    .iter()
                    .map(|s| s.iter().zip(&q).map(|(a, b)| angle_diff(*a, *b)).fold(0.0, f32::max))
                    .fold(f32::INFINITY, f32::min);
                prop_assert!(best < 1e-3, "closest solution is {best} rad from {q:?}");
            }
            // With another q6, joints 2-4 compensate where they can; what comes back reaches the pose.
            if let Ok(sols) = inverse(&UR3.dh, &UR3.limits, &target, &IkOptions { near: None, free_q6: q6 }) {
                for s in sols.iter() {
                    if libm::sinf(s[4]).abs() < WRIST_SINGULAR_EPS {
                        prop_assert!(angle_diff(s[5], q6) < 1e-6);
                    }
                    let (dp, dr) = pose_error(&forward(&UR3.dh, s), &target);
                    prop_assert!(dp < 1e-4 && dr < 1e-3, "{dp} m {dr} rad");
                }
            }
        }
    }

    #[test]
    fn a_regular_pose_has_eight_solutions() {
        let q = [0.3, -1.2, 1.1, -0.7, 1.3, 0.4];
        let sols = inverse(
            &UR3.dh,
            &UR3.limits,
            &forward(&UR3.dh, &q),
            &IkOptions::default(),
        )
        .unwrap();
        assert_eq!(sols.len(), 8);
        assert!(!sols.wrist_singular);
    }

    #[test]
    fn unreachable_poses_say_why() {
        let far = crate::kinematics::pose_from_parts(
            [1.0, 0.0, 0.2],
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        );
        match inverse(&UR3.dh, &UR3.limits, &far, &IkOptions::default()) {
            Err(IkError::OutOfReach { by }) => assert!(by > 0.3 && by < 1.0, "{by}"),
            other => panic!("{other:?}"),
        }
        // Tool pointing down right above the base: the wrist point is on the axis.
        let down = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]];
        let above = crate::kinematics::pose_from_parts([0.0, 0.0, 0.4], down);
        assert!(matches!(
            inverse(&UR3.dh, &UR3.limits, &above, &IkOptions::default()),
            Err(IkError::ShoulderSingularity { .. })
        ));
        let inside = crate::kinematics::pose_from_parts([0.05, 0.0, 0.4], down);
        match inverse(&UR3.dh, &UR3.limits, &inside, &IkOptions::default()) {
            Err(IkError::InsideShoulderCylinder { by }) => {
                assert!((by - (0.11235 - 0.05)).abs() < 1e-5)
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_poses_are_rejected() {
        let mut pose = forward(&UR3.dh, &[0.1; 6]);
        pose.translation.vector.y = f32::NAN;
        assert_eq!(
            inverse(&UR3.dh, &UR3.limits, &pose, &IkOptions::default()),
            Err(IkError::NotFinite { element: 1 })
        );
        let skew = crate::kinematics::pose_from_parts(
            [0.3, 0.1, 0.2],
            [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        );
        assert!(matches!(
            inverse(&UR3.dh, &UR3.limits, &skew, &IkOptions::default()),
            Err(IkError::NotRotation { .. })
        ));
        let mirror = crate::kinematics::pose_from_parts(
            [0.3, 0.1, 0.2],
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]],
        );
        assert!(matches!(
            inverse(&UR3.dh, &UR3.limits, &mirror, &IkOptions::default()),
            Err(IkError::NotRotation { .. })
        ));
    }

    #[test]
    fn tight_limits_filter_solutions() {
        let q = [0.3, -1.2, 1.1, -0.7, 1.3, 0.4];
        let target = forward(&UR3.dh, &q);
        // Elbow only in [0, π]: half of the solutions remain.
        let limits = UR3.limits.with_position(2, 0.0, PI);
        let sols = inverse(&UR3.dh, &limits, &target, &IkOptions::default()).unwrap();
        assert_eq!(sols.len(), 4);
        assert!(sols.iter().all(|s| s[2] >= 0.0));
        let none = UR3
            .limits
            .with_position(0, 1.0, 1.1)
            .with_position(1, 3.0, 3.1);
        assert!(matches!(
            inverse(&UR3.dh, &none, &target, &IkOptions::default()),
            Err(IkError::OutOfLimits { .. })
        ));
    }

    #[test]
    fn near_picks_the_closest_equivalent() {
        let near = |x, r| nearest_equivalent(x, r, -TAU, TAU).unwrap();
        assert!((near(-1.0, 5.0) - (TAU - 1.0)).abs() < 1e-6);
        assert!((near(1.0, -5.0) - (1.0 - TAU)).abs() < 1e-6);
        // 0.1 + 2π lies beyond the +2π limit: 0.1 is the nearest allowed.
        assert!((near(0.1, 6.0) - 0.1).abs() < 1e-6);
        assert_eq!(nearest_equivalent(3.0, 0.0, -1.0, 1.0), None);
        assert!((wrap_pi(PI) + PI).abs() < 1e-6);
        assert!((wrap_pi(7.0) - (7.0 - TAU)).abs() < 1e-6);
    }
}
