//! UR model data: DH parameters and joint limits, as constants.

use core::f32::consts::{FRAC_PI_2, PI, TAU};
use core::fmt;

/// Number of joints of every UR arm.
pub const DOF: usize = 6;

/// A joint configuration, radians, joints 1 (base) to 6 (wrist 3).
pub type Joints = [f32; DOF];

/// Standard Denavit–Hartenberg parameters of a 6-joint arm.
///
/// Link transform: `A_i = Rot(z, θ_i) · Trans(z, d_i) · Trans(x, a_i) · Rot(x, α_i)`.
///
/// The twists are private so that `α_i`, `sin α_i` and `cos α_i` stay
/// consistent by construction ([`DhParams::ur`], [`DhParams::new`]): FK and
/// the sweep bound use the sines and cosines and trust them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhParams {
    /// Link offsets `d_i`, metres.
    pub d: [f32; DOF],
    /// Link lengths `a_i`, metres.
    pub a: [f32; DOF],
    alpha: [f32; DOF],
    sin_alpha: [f32; DOF],
    cos_alpha: [f32; DOF],
}

/// DH parameters that could not be built: which field, which joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum DhError {
    /// `field[joint]` (`"d"`, `"a"` or `"alpha"`, 0-based joint) is NaN or infinite.
    NotFinite {
        /// `"d"`, `"a"` or `"alpha"`.
        field: &'static str,
        /// 0-based joint index.
        joint: usize,
    },
}

impl fmt::Display for DhError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            DhError::NotFinite { field, joint } => {
                write!(f, "dh.{field}[{joint}] is not a finite number")
            }
        }
    }
}

impl core::error::Error for DhError {}

/// Twists within this many radians of a multiple of π/2 get exact sines and
/// cosines (0, ±1): the f32 nearest π/2 has `cos` ≈ −4.4e-8, not 0.
const RIGHT_ANGLE_EPS: f32 = 1e-6;

impl DhParams {
    /// DH parameters of a UR arm from its `d` and `a`; the twists are the UR
    /// family's `[π/2, 0, 0, π/2, −π/2, 0]`, with exact sines and cosines.
    pub const fn ur(d: [f32; DOF], a: [f32; DOF]) -> Self {
        Self {
            d,
            a,
            alpha: [PI / 2.0, 0.0, 0.0, PI / 2.0, -PI / 2.0, 0.0],
            sin_alpha: [1.0, 0.0, 0.0, 1.0, -1.0, 0.0],
            cos_alpha: [0.0, 1.0, 1.0, 0.0, 0.0, 1.0],
        }
    }

    /// DH parameters from `d`, `a` (metres) and the twists `alpha`
    /// (radians). Sines and cosines are computed here, once; twists within
    /// 1e-6 rad of a multiple of π/2 get exact values (so `new` with the UR
    /// twists equals [`DhParams::ur`]).
    pub fn new(d: [f32; DOF], a: [f32; DOF], alpha: [f32; DOF]) -> Result<Self, DhError> {
        for (field, v) in [("d", &d), ("a", &a), ("alpha", &alpha)] {
            if let Some(joint) = v.iter().position(|x| !x.is_finite()) {
                return Err(DhError::NotFinite { field, joint });
            }
        }
        let mut sin_alpha = [0.0; DOF];
        let mut cos_alpha = [0.0; DOF];
        for i in 0..DOF {
            let k = libm::roundf(alpha[i] / (PI / 2.0));
            (sin_alpha[i], cos_alpha[i]) = if (alpha[i] - k * (PI / 2.0)).abs() <= RIGHT_ANGLE_EPS {
                match (k as i64).rem_euclid(4) {
                    0 => (0.0, 1.0),
                    1 => (1.0, 0.0),
                    2 => (0.0, -1.0),
                    _ => (-1.0, 0.0),
                }
            } else {
                (libm::sinf(alpha[i]), libm::cosf(alpha[i]))
            };
        }
        Ok(Self {
            d,
            a,
            alpha,
            sin_alpha,
            cos_alpha,
        })
    }

    /// Link twists `α_i`, radians.
    pub const fn alpha(&self) -> &[f32; DOF] {
        &self.alpha
    }

    /// `sin α_i`, exact for right angles.
    pub const fn sin_alpha(&self) -> &[f32; DOF] {
        &self.sin_alpha
    }

    /// `cos α_i`, exact for right angles.
    pub const fn cos_alpha(&self) -> &[f32; DOF] {
        &self.cos_alpha
    }
}

/// Per-joint limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Position range `[lower, upper]` per joint, radians.
    pub position: [[f32; 2]; DOF],
    /// Speed limit per joint, rad/s.
    pub velocity: [f32; DOF],
    /// Acceleration limit per joint, rad/s².
    pub acceleration: [f32; DOF],
}

/// A configuration that breaks the position limits, or is not a number.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum LimitError {
    /// Joint `joint` (0-based) is NaN or infinite.
    NotFinite {
        /// 0-based joint index.
        joint: usize,
    },
    /// Joint `joint` (0-based) lies outside `[lower, upper]`.
    OutOfRange {
        /// 0-based joint index.
        joint: usize,
        /// The offending value, radians.
        value: f32,
        /// Lower limit, radians.
        lower: f32,
        /// Upper limit, radians.
        upper: f32,
    },
}

impl fmt::Display for LimitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            LimitError::NotFinite { joint } => {
                write!(f, "joint {} is not a finite number", joint + 1)
            }
            LimitError::OutOfRange {
                joint,
                value,
                lower,
                upper,
            } => write!(
                f,
                "joint {} at {value} rad is outside its limits [{lower}, {upper}] rad",
                joint + 1
            ),
        }
    }
}

impl core::error::Error for LimitError {}

impl JointLimits {
    /// Checks that every joint is finite and within its position range.
    pub fn check(&self, q: &Joints) -> Result<(), LimitError> {
        for (joint, (&value, &[lower, upper])) in q.iter().zip(self.position.iter()).enumerate() {
            if !value.is_finite() {
                return Err(LimitError::NotFinite { joint });
            }
            if value < lower || value > upper {
                return Err(LimitError::OutOfRange {
                    joint,
                    value,
                    lower,
                    upper,
                });
            }
        }
        Ok(())
    }

    /// `true` when [`check`](Self::check) passes.
    pub fn contains(&self, q: &Joints) -> bool {
        self.check(q).is_ok()
    }

    /// Calls `f` with every configuration that equals `q` modulo 2π in the
    /// joints marked in `turn` (the others as in `q`) and lies within the
    /// limits: `q` itself first when it does.
    ///
    /// A UR joint's range is two turns (±2π), so one flange pose is reached
    /// with the base turned either way round, or the shoulder over the top
    /// or under: the same configuration in the world, but different motions
    /// to get there, which a planner given only the nearest one never tries.
    /// Each marked joint takes `q[j] + k·2π` for `k` in 0, -1, 1, -2, 2
    /// (every turn within a range of up to ±4π).
    ///
    /// ```
    /// use urplan_core::kinematics::UR3;
    /// let q = [0.5, -1.0, 0.3, 0.0, 0.0, 0.0];
    /// let mut all = Vec::new();
    /// UR3.limits.for_each_turn(&q, [true, true, false, false, false, false], &mut |v| all.push(*v));
    /// assert_eq!(all.len(), 4); // base and shoulder each at q and q ∓ 2π
    /// assert_eq!(all[0], q);
    /// ```
    pub fn for_each_turn(&self, q: &Joints, turn: [bool; DOF], f: &mut impl FnMut(&Joints)) {
        self.turns_from(*q, 0, &turn, f);
    }

    fn turns_from(&self, q: Joints, j: usize, turn: &[bool; DOF], f: &mut impl FnMut(&Joints)) {
        if j == DOF {
            if self.contains(&q) {
                f(&q);
            }
            return;
        }
        if !turn[j] {
            return self.turns_from(q, j + 1, turn, f);
        }
        let [lower, upper] = self.position[j];
        for k in [0.0, -1.0, 1.0, -2.0, 2.0] {
            let mut v = q;
            v[j] = q[j] + k * TAU;
            if v[j] >= lower && v[j] <= upper {
                self.turns_from(v, j + 1, turn, f);
            }
        }
    }

    /// These limits with the position range of `joint` narrowed to
    /// `[lower, upper]` (intersected with the current range).
    pub fn with_position(mut self, joint: usize, lower: f32, upper: f32) -> Self {
        if let Some(r) = self.position.get_mut(joint) {
            r[0] = r[0].max(lower);
            r[1] = r[1].min(upper);
        }
        self
    }
}

/// A robot arm: name, kinematics and limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotModel {
    /// Model name, e.g. `"UR3"`.
    pub name: &'static str,
    /// Kinematic parameters.
    pub dh: DhParams,
    /// Joint limits.
    pub limits: JointLimits,
}

const fn deg(x: f32) -> f32 {
    x * PI / 180.0
}

/// The upright configuration: the arm straight up from its base (shoulder
/// lift and wrist 1 at -π/2, every other joint at 0), the UR's usual home.
pub const UPRIGHT: Joints = [0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.0, 0.0];

/// Position limits of the UR family: ±2π on every joint except the elbow,
/// which UR's ROS description limits to ±π because the arm blocks itself beyond.
pub const UR_POSITION_LIMITS: [[f32; 2]; DOF] = [
    [-TAU, TAU],
    [-TAU, TAU],
    [-PI, PI],
    [-TAU, TAU],
    [-TAU, TAU],
    [-TAU, TAU],
];

/// Acceleration limit chosen for every joint of every model, rad/s².
///
/// UR publishes none (the controller limits torque, not acceleration). We use
/// 5 rad/s², the conservative value `ur_moveit_config` gives MoveIt for time
/// parameterisation: the UR3 base reaches its 180°/s in 0.63 s, the wrist its
/// 360°/s in 1.26 s. Tighten it for heavy payloads.
pub const UR_ACCELERATION_LIMIT: f32 = 5.0;

const fn ur_limits(velocity_deg: [f32; DOF]) -> JointLimits {
    let mut velocity = [0.0; DOF];
    let mut i = 0;
    while i < DOF {
        velocity[i] = deg(velocity_deg[i]);
        i += 1;
    }
    JointLimits {
        position: UR_POSITION_LIMITS,
        velocity,
        acceleration: [UR_ACCELERATION_LIMIT; DOF],
    }
}

/// UR3 (CB3), the default model: the thesis's Table 2; 180°/s on joints
/// 1–3 and 360°/s on joints 4–6 (data sheet).
pub const UR3: RobotModel = RobotModel {
    name: "UR3",
    dh: DhParams::ur(
        [0.1519, 0.0, 0.0, 0.11235, 0.08535, 0.0819],
        [0.0, -0.24365, -0.21325, 0.0, 0.0, 0.0],
    ),
    limits: ur_limits([180.0, 180.0, 180.0, 360.0, 360.0, 360.0]),
};

/// UR3e: 180°/s on joints 1–3, 360°/s on joints 4–6.
pub const UR3E: RobotModel = RobotModel {
    name: "UR3e",
    dh: DhParams::ur(
        [0.15185, 0.0, 0.0, 0.13105, 0.08535, 0.0921],
        [0.0, -0.24355, -0.2132, 0.0, 0.0, 0.0],
    ),
    limits: ur_limits([180.0, 180.0, 180.0, 360.0, 360.0, 360.0]),
};

/// UR5 (CB3): 180°/s on every joint.
pub const UR5: RobotModel = RobotModel {
    name: "UR5",
    dh: DhParams::ur(
        [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823],
        [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0],
    ),
    limits: ur_limits([180.0; DOF]),
};

/// UR5e: 180°/s on every joint.
pub const UR5E: RobotModel = RobotModel {
    name: "UR5e",
    dh: DhParams::ur(
        [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996],
        [0.0, -0.425, -0.3922, 0.0, 0.0, 0.0],
    ),
    limits: ur_limits([180.0; DOF]),
};

/// UR10 (CB3): 120°/s on base and shoulder, 180°/s on the others.
pub const UR10: RobotModel = RobotModel {
    name: "UR10",
    dh: DhParams::ur(
        [0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922],
        [0.0, -0.612, -0.5723, 0.0, 0.0, 0.0],
    ),
    limits: ur_limits([120.0, 120.0, 180.0, 180.0, 180.0, 180.0]),
};

/// UR10e: 120°/s on base and shoulder, 180°/s on the others.
pub const UR10E: RobotModel = RobotModel {
    name: "UR10e",
    dh: DhParams::ur(
        [0.1807, 0.0, 0.0, 0.17415, 0.11985, 0.11655],
        [0.0, -0.6127, -0.57155, 0.0, 0.0, 0.0],
    ),
    limits: ur_limits([120.0, 120.0, 180.0, 180.0, 180.0, 180.0]),
};

/// Every model compiled in.
pub const ALL_MODELS: [&RobotModel; 6] = [&UR3, &UR3E, &UR5, &UR5E, &UR10, &UR10E];

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn new_with_the_ur_twists_is_ur() {
        for m in ALL_MODELS {
            let built = DhParams::new(m.dh.d, m.dh.a, *m.dh.alpha()).unwrap();
            assert_eq!(built, m.dh, "{}", m.name);
        }
        let (_, _, fit_alpha) = crate::collision::CAPSULE_FIT_DH;
        assert_eq!(
            DhParams::new(UR3.dh.d, UR3.dh.a, fit_alpha).unwrap(),
            UR3.dh
        );
        let turned = DhParams::new(
            [0.0; DOF],
            [0.0; DOF],
            [PI, -PI, 3.0 * PI / 2.0, 0.0, 0.0, 0.0],
        )
        .unwrap();
        assert_eq!(turned.sin_alpha()[..3], [0.0, 0.0, -1.0]);
        assert_eq!(turned.cos_alpha()[..3], [-1.0, -1.0, 0.0]);
    }

    #[test]
    fn new_rejects_non_finite_input() {
        let mut alpha = [0.0; DOF];
        alpha[4] = f32::NAN;
        let e = DhParams::new([0.0; DOF], [0.0; DOF], alpha).unwrap_err();
        assert_eq!(
            e,
            DhError::NotFinite {
                field: "alpha",
                joint: 4
            }
        );
        assert_eq!(std::format!("{e}"), "dh.alpha[4] is not a finite number");
        let mut d = [0.0; DOF];
        d[0] = f32::INFINITY;
        assert_eq!(
            DhParams::new(d, [0.0; DOF], [0.0; DOF]).unwrap_err(),
            DhError::NotFinite {
                field: "d",
                joint: 0
            }
        );
    }

    proptest! {
        /// Every turn is within the limits, differs from `q` by whole turns
        /// in the marked joints only, reaches the same flange pose, and
        /// none is missed or repeated: each marked joint has as many as
        /// `q[j] + k·2π` (|k| ≤ 2) fall within its range.
        #[test]
        fn turns_are_every_in_limits_equivalent_once(
            q in proptest::array::uniform6(-6.2f32..6.2),
            turn in proptest::array::uniform6(proptest::bool::ANY),
        ) {
            let tau = TAU;
            let mut all: std::vec::Vec<Joints> = std::vec::Vec::new();
            UR3.limits.for_each_turn(&q, turn, &mut |v| all.push(*v));
            let expected: usize = (0..DOF)
                .map(|j| {
                    let [lo, hi] = UR3.limits.position[j];
                    let ks: &[i32] = if turn[j] { &[-2, -1, 0, 1, 2] } else { &[0] };
                    ks.iter().filter(|&&k| (lo..=hi).contains(&(q[j] + k as f32 * tau))).count()
                })
                .product();
            prop_assert_eq!(all.len(), expected);
            if UR3.limits.contains(&q) {
                prop_assert_eq!(all[0], q);
            }
            let p = crate::kinematics::forward(&UR3.dh, &q);
            for (i, v) in all.iter().enumerate() {
                prop_assert!(UR3.limits.contains(v));
                for j in 0..DOF {
                    let k = (v[j] - q[j]) / tau;
                    prop_assert!((k - k.round()).abs() < 1e-5, "joint {j}: {k} turns");
                    prop_assert!(turn[j] || v[j] == q[j], "joint {j} moved");
                }
                let pv = crate::kinematics::forward(&UR3.dh, v);
                prop_assert!((pv.translation.vector - p.translation.vector).norm() < 1e-4);
                prop_assert!(all[..i].iter().all(|w| w != v), "repeated {v:?}");
            }
        }

        #[test]
        fn sines_and_cosines_match_the_twists(alpha in proptest::array::uniform6(-7.0f32..7.0)) {
            let dh = DhParams::new([0.1; DOF], [0.2; DOF], alpha).unwrap();
            for (i, &al) in alpha.iter().enumerate() {
                let (s, c) = (dh.sin_alpha()[i], dh.cos_alpha()[i]);
                prop_assert!((s - libm::sinf(al)).abs() < 2e-6, "sin α{i}");
                prop_assert!((c - libm::cosf(al)).abs() < 2e-6, "cos α{i}");
                prop_assert_eq!(dh.alpha()[i], al);
            }
        }
    }
}
