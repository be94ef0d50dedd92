//! The UR3 capsule model (compiled from `data/ur3-capsules.json`), its
//! self-collision pairs, the optional tool capsule, and the chain of DH
//! frames placed in the world.

use crate::geometry::{Frame, Vec3};
use crate::kinematics::{DOF, DhParams, Joints};

/// One capsule of the robot model, fixed to a DH frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CapsuleSpec {
    /// Name used in clearance reports (e.g. `"forearm"`).
    pub name: &'static str,
    /// The DH frame the capsule is fixed to: k = the frame after joint k
    /// (0 = robot base, which never moves; 6 = flange).
    pub frame: u8,
    /// One end of the capsule's segment in its frame, metres.
    pub p: [f32; 3],
    /// The other end of the capsule's segment in its frame, metres.
    pub q: [f32; 3],
    /// Radius, metres.
    pub radius: f32,
}

include!(concat!(env!("OUT_DIR"), "/robot_data.rs"));

/// Number of capsules of the UR3 model (without the tool).
pub const UR3_CAPSULE_COUNT: usize = UR3_CAPSULES.len();

/// Number of capsule pairs of the UR3 model checked for self-collision.
pub const UR3_CHECKED_PAIR_COUNT: usize =
    UR3_CAPSULE_COUNT * (UR3_CAPSULE_COUNT - 1) / 2 - UR3_IGNORED_PAIRS.len();

/// The capsule pairs `(i, j)`, `i < j`, of [`UR3_CAPSULES`] checked for
/// self-collision: every pair not in [`UR3_IGNORED_PAIRS`], in
/// lexicographic order.
pub const UR3_CHECKED_PAIRS: [(u8, u8); UR3_CHECKED_PAIR_COUNT] = checked_pairs();

const fn is_ignored(i: usize, j: usize) -> bool {
    let mut k = 0;
    while k < UR3_IGNORED_PAIRS.len() {
        let (a, b) = (
            UR3_IGNORED_PAIRS[k].0 as usize,
            UR3_IGNORED_PAIRS[k].1 as usize,
        );
        if (a == i && b == j) || (a == j && b == i) {
            return true;
        }
        k += 1;
    }
    false
}

const fn checked_pairs() -> [(u8, u8); UR3_CHECKED_PAIR_COUNT] {
    let mut out = [(0u8, 0u8); UR3_CHECKED_PAIR_COUNT];
    let mut n = 0;
    let mut i = 0;
    while i < UR3_CAPSULE_COUNT {
        let mut j = i + 1;
        while j < UR3_CAPSULE_COUNT {
            if !is_ignored(i, j) {
                // Overflows (a compile error) if the ignored list has duplicates.
                out[n] = (i as u8, j as u8);
                n += 1;
            }
            j += 1;
        }
        i += 1;
    }
    // Fails to compile if the ignored list names a pair twice or a pair (i, i).
    assert!(n == UR3_CHECKED_PAIR_COUNT);
    out
}

/// Number of leading capsules of [`UR3_CAPSULES`] fixed to DH frame 0 (the
/// static base); no later capsule is on frame 0 (checked at compile time).
pub const UR3_STATIC_CAPSULES: usize = static_capsules();

const fn static_capsules() -> usize {
    let mut n = 0;
    while n < UR3_CAPSULE_COUNT && UR3_CAPSULES[n].frame == 0 {
        n += 1;
    }
    let mut k = n;
    while k < UR3_CAPSULE_COUNT {
        assert!(
            UR3_CAPSULES[k].frame != 0,
            "frame-0 capsules must come first in ur3-capsules.json"
        );
        assert!(
            UR3_CAPSULES[k].frame as usize <= DOF,
            "capsule frame beyond the flange"
        );
        k += 1;
    }
    n
}

/// Name of the tool capsule in clearance reports.
pub const TOOL_NAME: &str = "tool";

/// A tool on the flange, modelled as a capsule along the flange's z axis
/// from the flange face (z = 0 in DH frame 6) to `length`, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tool {
    /// Length along the flange z axis, metres (≥ 0; 0 makes it a sphere).
    pub length: f32,
    /// Radius, metres (≥ 0).
    pub radius: f32,
}

impl Tool {
    /// The tool's segment endpoints in DH frame 6, metres.
    pub fn endpoints(&self) -> ([f32; 3], [f32; 3]) {
        ([0.0, 0.0, 0.0], [0.0, 0.0, self.length])
    }

    /// Whether the tool is checked for self-collision against arm capsule `c`.
    ///
    /// Exempt are the capsules whose distance to the tool no joint can
    /// change, so that checking them would only ever report a constant:
    /// those on frames 5 and 6 (rigid with the tool up to a rotation about
    /// the tool's own axis: the UR3's wrist 3 housing, which the tool always
    /// touches) and axial capsules of frame 4 (on joint 5's axis, about
    /// which the tool only turns: the wrist 2 housing). Every other capsule
    /// is checked (a long tool can fold back onto the forearm or base).
    pub const fn checks_against(c: &CapsuleSpec) -> bool {
        let axial = c.p[0] == 0.0 && c.p[1] == 0.0 && c.q[0] == 0.0 && c.q[1] == 0.0;
        !(c.frame >= 5 || (c.frame == 4 && axial))
    }
}

/// The seven DH frames (0 = robot base … 6 = flange) in the world, for a
/// robot base placed at `base`. Same chain as [`crate::kinematics::forward_all`]
/// (`A_i = Rot(z, θ_i)·Trans(z, d_i)·Trans(x, a_i)·Rot(x, α_i)`), written on
/// [`Frame`] axes so that one link costs one `math::sincos` and ~30 flops.
#[inline]
pub fn world_frames(dh: &DhParams, base: &Frame, q: &Joints) -> [Frame; DOF + 1] {
    chain(dh, base, q, DOF)
}

/// [`world_frames`] with the joints from `rotated` on left unturned: their
/// frames get the right origin and z axis, their x and y axes are those of
/// `θ = 0`. Exact for every point on those frames' z axes when the links
/// from `rotated` on have `a = 0` and `sin α = 0` (so a joint only spins its
/// z axis in place): the UR wrist 3.
#[inline(always)]
pub(crate) fn chain(dh: &DhParams, base: &Frame, q: &Joints, rotated: usize) -> [Frame; DOF + 1] {
    let mut f = [*base; DOF + 1];
    for i in 0..DOF {
        let (s, c) = if i < rotated {
            crate::math::sincos(q[i])
        } else {
            (0.0, 1.0)
        };
        let p = f[i];
        let x = p.x * c + p.y * s;
        let y1 = p.y * c - p.x * s;
        let (sa, ca) = (dh.sin_alpha()[i], dh.cos_alpha()[i]);
        // The UR twists are right angles: skip the products by 0 (which
        // the compiler may not drop itself, for NaN's sake).
        let (y, z) = if sa == 0.0 {
            (y1 * ca, p.z * ca)
        } else if ca == 0.0 {
            (p.z * sa, -(y1 * sa))
        } else {
            (y1 * ca + p.z * sa, p.z * ca - y1 * sa)
        };
        let mut origin = p.origin;
        if dh.d[i] != 0.0 {
            origin += p.z * dh.d[i];
        }
        if dh.a[i] != 0.0 {
            origin += x * dh.a[i];
        }
        f[i + 1] = Frame { x, y, z, origin };
    }
    f
}

/// `true` when every frame-6 capsule of the UR3 lies on the flange's z axis
/// and the last link has `a = 0`, `α = 0`: joint 6 then moves no capsule
/// (the tool is on that axis by construction) and its sine/cosine are skipped.
pub(crate) const UR3_FRAME6_AXIAL: bool = frame6_axial();

const fn frame6_axial() -> bool {
    let mut k = 0;
    while k < UR3_CAPSULE_COUNT {
        let c = &UR3_CAPSULES[k];
        if c.frame == 6 && !(c.p[0] == 0.0 && c.p[1] == 0.0 && c.q[0] == 0.0 && c.q[1] == 0.0) {
            return false;
        }
        k += 1;
    }
    crate::kinematics::UR3.dh.a[5] == 0.0 && crate::kinematics::UR3.dh.sin_alpha()[5] == 0.0
}

/// The endpoints of a capsule spec as vectors.
pub(crate) fn spec_points(c: &CapsuleSpec) -> (Vec3, Vec3) {
    (Vec3::from_array(c.p), Vec3::from_array(c.q))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{UR3, forward_all};
    use proptest::prelude::*;

    #[test]
    fn capsules_were_fitted_with_our_dh() {
        let (d, a, alpha) = CAPSULE_FIT_DH;
        assert_eq!(d, UR3.dh.d);
        assert_eq!(a, UR3.dh.a);
        assert_eq!(&alpha, UR3.dh.alpha());
    }

    #[test]
    fn checked_pairs_are_the_complement_of_the_ignored_ones() {
        // Derived from the file itself, through the format's own parser.
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/ur3-capsules.json");
        let file = urplan_scene::RobotFile::read(std::path::Path::new(path)).unwrap();
        assert_eq!(UR3_CAPSULE_COUNT, file.capsules.len());
        assert_eq!(UR3_CHECKED_PAIR_COUNT, file.checked_pair_count());
        for &(i, j) in &UR3_CHECKED_PAIRS {
            assert!(i < j && (j as usize) < UR3_CAPSULE_COUNT);
            assert!(!UR3_IGNORED_PAIRS.contains(&(i, j)) && !UR3_IGNORED_PAIRS.contains(&(j, i)));
        }
        // forearm–wrist3 is the pair the scene files report as the start's worst.
        let idx = |n: &str| UR3_CAPSULES.iter().position(|c| c.name == n).unwrap() as u8;
        assert!(UR3_CHECKED_PAIRS.contains(&(idx("forearm"), idx("wrist3"))));
        assert!(!UR3_CHECKED_PAIRS.contains(&(idx("wrist2"), idx("wrist3"))));
    }

    #[test]
    fn skipping_joint_6_keeps_the_flange_axis() {
        const { assert!(UR3_FRAME6_AXIAL) };
        let q = [0.3, -1.2, 2.0, 0.4, -0.7, 1.9];
        let full = world_frames(&UR3.dh, &Frame::IDENTITY, &q);
        let short = chain(&UR3.dh, &Frame::IDENTITY, &q, 5);
        assert!((full[6].origin - short[6].origin).norm() < 1e-7);
        assert!((full[6].z - short[6].z).norm() < 1e-7);
    }

    #[test]
    fn tool_exemptions() {
        let names: Vec<&str> = UR3_CAPSULES
            .iter()
            .filter(|c| !Tool::checks_against(c))
            .map(|c| c.name)
            .collect();
        assert_eq!(names, ["wrist2", "wrist3"]);
    }

    proptest! {
        #[test]
        fn world_frames_match_forward_all(q in proptest::array::uniform6(-7.0f32..7.0), t in proptest::array::uniform3(-1.0f32..1.0)) {
            let base = Frame::translation(Vec3::from_array(t));
            let ours = world_frames(&UR3.dh, &base, &q);
            let reference = forward_all(&UR3.dh, &q);
            for k in 0..=DOF {
                let r = Frame::from_pose(&reference[k]);
                let want = r.origin + base.origin;
                prop_assert!((ours[k].origin - want).norm() < 2e-6, "frame {k} origin");
                prop_assert!((ours[k].x - r.x).norm() < 2e-6 && (ours[k].y - r.y).norm() < 2e-6 && (ours[k].z - r.z).norm() < 2e-6, "frame {k} axes");
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// The exempt tool pairs really have a configuration-independent distance.
        #[test]
        fn exempt_tool_distances_are_constant(q in proptest::array::uniform6(-3.2f32..3.2), len in 0.0f32..0.3) {
            use crate::geometry::segment_segment_distance;
            let tool = Tool { length: len, radius: 0.02 };
            let dist = |q: &Joints, c: &CapsuleSpec| {
                let f = world_frames(&UR3.dh, &Frame::IDENTITY, q);
                let (p, r) = spec_points(c);
                let (tp, tq) = tool.endpoints();
                let fc = f[c.frame as usize];
                segment_segment_distance(fc.point(p), fc.point(r), f[6].point(Vec3::from_array(tp)), f[6].point(Vec3::from_array(tq)))
            };
            for c in UR3_CAPSULES.iter().filter(|c| !Tool::checks_against(c)) {
                prop_assert!((dist(&q, c) - dist(&[0.0; 6], c)).abs() < 1e-5, "{}", c.name);
            }
        }
    }
}
