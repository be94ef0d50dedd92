//! The kinematic tree of a URDF: the 6R chain from the root to the tip,
//! the rigid bodies (links grouped by the DH frame they move with), the
//! DH parameters of the chain and the check that URDF and DH agree.
//!
//! # DH from the URDF
//! Core's closed-form IK takes standard DH parameters with no joint
//! offsets (`θ_i = q_i`), so every DH x axis at `q = 0` is one direction
//! `X`: `x_i = Rot(z_{i-1}, 0)·x_{i-1}`. From the joint axes at `q = 0`
//! (lines in the root frame), `z_{i-1}` = joint `i`'s axis, `z_6` = the
//! tip's z; `X = z_0 × z_1` (normalised); every `z` must be perpendicular
//! to `X` (else the chain needs a joint offset: refused, naming the joint).
//! Frame 0's origin is the joint-1 parent link's origin moved onto joint
//! 1's axis; then each origin follows `o_i = o_{i-1} + d_i z_{i-1} + a_i X`
//! with `o_i` on joint `i+1`'s axis (`o_6` = the tip's origin), `d_i = 0`
//! where consecutive axes are parallel (the DH convention, and what the IK
//! assumes), and `α_i` the angle from `z_{i-1}` to `z_i` about `X`. The
//! tip's x axis must be `X` too (frame 6 is the tip). The mount is frame
//! 0 in the root frame.
//!
//! Lengths are rounded to 1e-8 m and twists within 1e-6 rad of a multiple of
//! π/2 are snapped to it (as `DhParams::new` does); the agreement check
//! runs on the rounded values, so it checks what is stored.

use std::collections::HashMap;
use std::f64::consts::{FRAC_PI_2, PI};
use std::fmt;

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::urdf::{JointKind, Pos, Urdf};

/// Number of arm joints.
pub const DOF: usize = 6;

/// Why the URDF's tree is not a UR-shaped arm.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ChainError {
    /// A joint names a link the URDF does not have.
    UnknownLink {
        /// The joint.
        joint: String,
        /// The link it names.
        link: String,
        /// Where the joint starts.
        at: Pos,
    },
    /// A link is the child of two joints.
    TwoParents {
        /// The link.
        link: String,
        /// The joints.
        joints: [String; 2],
    },
    /// Not exactly one link without a parent.
    Roots {
        /// The links without a parent (empty: a cycle).
        roots: Vec<String>,
    },
    /// `--tip` names no link.
    NoTip {
        /// The name given.
        tip: String,
    },
    /// A joint of the wrong type: on the chain (needs revolute), or off it (needs fixed).
    JointType {
        /// The joint.
        joint: String,
        /// Its type.
        kind: JointKind,
        /// Where it starts.
        at: Pos,
        /// What was needed.
        message: String,
    },
    /// The chain root→tip does not have 6 revolute joints.
    JointCount {
        /// The movable joints on the chain, root first.
        joints: Vec<String>,
        /// The tip.
        tip: String,
    },
    /// The geometry of the chain at zero is not that of a UR arm (DH with
    /// the UR twists, no joint offsets).
    NotUr {
        /// The joint (or the tip link) where it breaks.
        element: String,
        /// How.
        message: String,
    },
    /// FK of the URDF and of the derived DH disagree.
    Disagree {
        /// The first joint whose frame differs.
        joint: String,
        /// Position error, m.
        position: f64,
        /// Rotation error, rad.
        rotation: f64,
        /// At this configuration.
        q: [f64; DOF],
    },
}

impl fmt::Display for ChainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ChainError::UnknownLink { joint, link, at } => {
                write!(
                    f,
                    "URDF {at}: joint '{joint}' names link '{link}', which the URDF does not have"
                )
            }
            ChainError::TwoParents { link, joints } => write!(
                f,
                "link '{link}' is the child of two joints, '{}' and '{}': a URDF is a tree",
                joints[0], joints[1]
            ),
            ChainError::Roots { roots } if roots.is_empty() => {
                f.write_str("every link has a parent: the joints form a cycle")
            }
            ChainError::Roots { roots } => write!(
                f,
                "{} links have no parent ({}): a URDF has one root",
                roots.len(),
                roots.join(", ")
            ),
            ChainError::NoTip { tip } => write!(f, "tip link '{tip}' is not in the URDF (--tip)"),
            ChainError::JointType {
                joint,
                kind,
                at,
                message,
            } => {
                write!(
                    f,
                    "URDF {at}: joint '{joint}' is {}: {message}",
                    kind.as_str()
                )
            }
            ChainError::JointCount { joints, tip } => write!(
                f,
                "the chain from the root to '{tip}' has {} movable joints ({}); a UR arm has 6",
                joints.len(),
                if joints.is_empty() {
                    "none".to_string()
                } else {
                    joints.join(", ")
                }
            ),
            ChainError::NotUr { element, message } => {
                write!(f, "not a UR-shaped chain at {element}: {message}")
            }
            ChainError::Disagree {
                joint,
                position,
                rotation,
                q,
            } => write!(
                f,
                "FK of the URDF and of the derived DH disagree from joint '{joint}' on: {position:.3e} m, {rotation:.3e} rad at q = {q:?}"
            ),
        }
    }
}

impl std::error::Error for ChainError {}

/// Standard DH parameters in f64, as stored in the model file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dh {
    /// Link offsets `d_i`, m.
    pub d: [f64; DOF],
    /// Link lengths `a_i`, m.
    pub a: [f64; DOF],
    /// Link twists `α_i`, rad.
    pub alpha: [f64; DOF],
}

impl Dh {
    /// `A_i = Rot(z, θ)·Trans(z, d_i)·Trans(x, a_i)·Rot(x, α_i)`.
    pub fn link(&self, i: usize, theta: f64) -> Isometry3<f64> {
        let rz = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta);
        let rx = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), self.alpha[i]);
        Isometry3::from_parts(Translation3::identity(), rz)
            * Isometry3::from_parts(Translation3::new(self.a[i], 0.0, self.d[i]), rx)
    }

    /// DH frames 0..=6 in frame 0.
    pub fn frames(&self, q: &[f64; DOF]) -> [Isometry3<f64>; DOF + 1] {
        let mut f = [Isometry3::identity(); DOF + 1];
        for i in 0..DOF {
            f[i + 1] = f[i] * self.link(i, q[i]);
        }
        f
    }

    /// Core's f32 parameters.
    pub fn to_core(
        &self,
    ) -> Result<urplan_core::kinematics::DhParams, urplan_core::kinematics::DhError> {
        urplan_core::kinematics::DhParams::new(
            self.d.map(|x| x as f32),
            self.a.map(|x| x as f32),
            self.alpha.map(|x| x as f32),
        )
    }
}

/// The UR twists core's IK is written for.
pub const UR_ALPHA: [f64; DOF] = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];

/// The arm read from a URDF: chain, bodies, DH, mount.
#[derive(Clone, Debug)]
pub struct Chain {
    /// The root link.
    pub root: String,
    /// The tip link (DH frame 6).
    pub tip: String,
    /// The six arm joints, base first: indices into `Urdf::joints`.
    pub joints: [usize; DOF],
    /// Position limits per joint, rad (continuous joints: ± the given limit).
    pub position_limits: [[f64; 2]; DOF],
    /// Every link's body: the DH frame it moves with (0 = base … 6 = flange).
    pub body: HashMap<String, usize>,
    /// Every link's pose in the root frame at `q = 0`.
    pub pose0: HashMap<String, Isometry3<f64>>,
    /// The links on the path root → tip, root first.
    pub path_links: Vec<String>,
    /// The derived DH parameters (rounded as stored).
    pub dh: Dh,
    /// DH frame 0 in the root frame.
    pub mount: Isometry3<f64>,
}

/// Rounds a length to 1e-8 m (so 0.1625 stays 0.1625, not 0.16250000000000003).
fn round_length(x: f64) -> f64 {
    let r = (x * 1e8).round() / 1e8;
    if r == 0.0 { 0.0 } else { r }
}

/// Snaps a twist to the nearest multiple of π/2 when within 1e-6 rad.
fn round_twist(a: f64) -> f64 {
    let k = (a / FRAC_PI_2).round();
    if (a - k * FRAC_PI_2).abs() <= 1e-6 {
        let s = k.rem_euclid(4.0);
        // Keep the sign the UR convention writes: -π/2 rather than 3π/2.
        match s as i64 {
            0 => 0.0,
            1 => FRAC_PI_2,
            2 => PI,
            _ => -FRAC_PI_2,
        }
    } else {
        (a * 1e9).round() / 1e9
    }
}

/// Tolerance on unit-vector products and on offsets, in the zero-pose derivation.
const ZERO_POSE_TOL: f64 = 1e-7;

impl Chain {
    /// Checks the tree and derives the DH parameters of the chain from the
    /// root to `tip`. `continuous_limit`: the position range ± this (rad)
    /// given to `continuous` arm joints; without it they are refused.
    pub fn new(urdf: &Urdf, tip: &str, continuous_limit: Option<f64>) -> Result<Self, ChainError> {
        // The tree: every link's parent joint.
        let mut parent_of: HashMap<&str, usize> = HashMap::new();
        for (k, j) in urdf.joints.iter().enumerate() {
            for l in [&j.parent, &j.child] {
                if urdf.link(l).is_none() {
                    return Err(ChainError::UnknownLink {
                        joint: j.name.clone(),
                        link: l.clone(),
                        at: j.at,
                    });
                }
            }
            if let Some(&other) = parent_of.get(j.child.as_str()) {
                return Err(ChainError::TwoParents {
                    link: j.child.clone(),
                    joints: [urdf.joints[other].name.clone(), j.name.clone()],
                });
            }
            parent_of.insert(&j.child, k);
        }
        let roots: Vec<String> = urdf
            .links
            .iter()
            .filter(|l| !parent_of.contains_key(l.name.as_str()))
            .map(|l| l.name.clone())
            .collect();
        if roots.len() != 1 {
            return Err(ChainError::Roots { roots });
        }
        let root = roots[0].clone();
        if urdf.link(tip).is_none() {
            return Err(ChainError::NoTip {
                tip: tip.to_string(),
            });
        }
        // Path tip → root (a cycle cannot reach the root: one root and
        // one parent each means every walk up ends there or loops, and a
        // loop would have to avoid the root forever; bounded by the count).
        let mut path_joints = Vec::new();
        let mut at = tip;
        while let Some(&k) = parent_of.get(at) {
            path_joints.push(k);
            at = &urdf.joints[k].parent;
            if path_joints.len() > urdf.joints.len() {
                return Err(ChainError::Roots { roots: Vec::new() });
            }
        }
        path_joints.reverse();
        let mut arm = Vec::new();
        for &k in &path_joints {
            let j = &urdf.joints[k];
            match j.kind {
                JointKind::Fixed => {}
                JointKind::Revolute => arm.push(k),
                JointKind::Continuous if continuous_limit.is_some() => arm.push(k),
                JointKind::Continuous => {
                    return Err(ChainError::JointType {
                        joint: j.name.clone(),
                        kind: j.kind,
                        at: j.at,
                        message: "an arm joint needs position limits: make it revolute with <limit lower upper>, or give the range continuous joints get (--continuous-limit)".into(),
                    });
                }
                other => {
                    return Err(ChainError::JointType {
                        joint: j.name.clone(),
                        kind: other,
                        at: j.at,
                        message: "the joints of a UR arm are revolute".into(),
                    });
                }
            }
        }
        if arm.len() != DOF {
            return Err(ChainError::JointCount {
                joints: arm.iter().map(|&k| urdf.joints[k].name.clone()).collect(),
                tip: tip.to_string(),
            });
        }
        let joints: [usize; DOF] = [arm[0], arm[1], arm[2], arm[3], arm[4], arm[5]];
        let mut position_limits = [[0.0; 2]; DOF];
        for (i, &k) in joints.iter().enumerate() {
            let j = &urdf.joints[k];
            position_limits[i] = match (j.kind, j.limit, continuous_limit) {
                (JointKind::Continuous, _, Some(c)) => [-c, c],
                (_, Some(l), _) if l.lower < l.upper => [l.lower, l.upper],
                _ => {
                    return Err(ChainError::JointType {
                        joint: j.name.clone(),
                        kind: j.kind,
                        at: j.at,
                        message: "needs <limit lower upper> with lower < upper".into(),
                    });
                }
            };
        }
        // Bodies and poses at zero, from the root down (breadth first).
        let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
        for (k, j) in urdf.joints.iter().enumerate() {
            children.entry(j.parent.as_str()).or_default().push(k);
        }
        let mut body = HashMap::new();
        let mut pose0 = HashMap::new();
        body.insert(root.clone(), 0usize);
        pose0.insert(root.clone(), Isometry3::identity());
        let mut queue = vec![root.as_str()];
        while let Some(l) = queue.pop() {
            let (b, p) = (body[l], pose0[l]);
            for &k in children.get(l).map(Vec::as_slice).unwrap_or(&[]) {
                let j = &urdf.joints[k];
                let moves = j.kind != JointKind::Fixed;
                if moves && !joints.contains(&k) {
                    return Err(ChainError::JointType {
                        joint: j.name.clone(),
                        kind: j.kind,
                        at: j.at,
                        message: format!(
                            "it moves link '{}' off the chain from '{root}' to '{tip}'; urplan models the arm's links as rigid: make the joint fixed",
                            j.child
                        ),
                    });
                }
                body.insert(j.child.clone(), b + moves as usize);
                pose0.insert(j.child.clone(), p * j.origin);
                queue.push(&j.child);
            }
        }
        let mut path_links = vec![root.clone()];
        path_links.extend(path_joints.iter().map(|&k| urdf.joints[k].child.clone()));
        let (dh, mount) = derive_dh(urdf, &joints, &pose0, tip)?;
        let chain = Chain {
            root,
            tip: tip.to_string(),
            joints,
            position_limits,
            body,
            pose0,
            path_links,
            dh,
            mount,
        };
        Ok(chain)
    }

    /// DH frame `k` in the root frame at `q = 0`.
    pub fn frame0(&self, k: usize) -> Isometry3<f64> {
        self.mount * self.dh.frames(&[0.0; DOF])[k]
    }

    /// A link's pose in the root frame at `q` (the URDF chain, f64).
    pub fn urdf_pose(&self, urdf: &Urdf, link: &str, q: &[f64; DOF]) -> Option<Isometry3<f64>> {
        let mut chain = Vec::new();
        let mut at = link;
        while at != self.root {
            let k = urdf.joints.iter().position(|j| j.child == at)?;
            chain.push(k);
            at = &urdf.joints[k].parent;
        }
        let mut t = Isometry3::identity();
        for &k in chain.iter().rev() {
            let j = &urdf.joints[k];
            t *= j.origin;
            if let Some(i) = self.joints.iter().position(|&m| m == k) {
                let axis = nalgebra::Unit::new_normalize(j.axis);
                t *= Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&axis, q[i]),
                );
            }
        }
        Some(t)
    }

    /// The pose of `link` in its body's DH frame (constant: the link is rigid with it).
    pub fn in_body_frame(&self, link: &str) -> Option<Isometry3<f64>> {
        let b = *self.body.get(link)?;
        Some(self.frame0(b).inverse() * self.pose0.get(link)?)
    }

    /// Compares FK of the URDF chain with `mount · DH` at `samples` random
    /// configurations within the limits (seeded), frame by frame: every
    /// body frame `k` (URDF link of joint `k` times its constant offset)
    /// against DH frame `k`, and the tip. Returns the largest position (m)
    /// and rotation (rad) error of the tip; refuses (naming the first joint
    /// whose frame differs) beyond `tol_m`, `tol_rad`.
    pub fn check_fk(
        &self,
        urdf: &Urdf,
        samples: usize,
        tol_m: f64,
        tol_rad: f64,
    ) -> Result<(f64, f64), ChainError> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x5eed_f00d);
        let body_links: Vec<&str> = (1..=DOF)
            .map(|k| urdf.joints[self.joints[k - 1]].child.as_str())
            .collect();
        let offsets: Vec<Isometry3<f64>> = (1..=DOF)
            .map(|k| self.pose0[body_links[k - 1]].inverse() * self.frame0(k))
            .collect();
        let (mut worst_p, mut worst_r) = (0.0f64, 0.0f64);
        for _ in 0..samples {
            let q = self.random_q(&mut rng);
            let dh = self.dh.frames(&q);
            for k in 1..=DOF {
                let link = if k == DOF {
                    self.tip.as_str()
                } else {
                    body_links[k - 1]
                };
                let Some(u) = self.urdf_pose(urdf, link, &q) else {
                    continue;
                };
                let u = if k == DOF { u } else { u * offsets[k - 1] };
                let d = self.mount * dh[k];
                let (ep, er) = pose_error(&u, &d);
                if k == DOF {
                    worst_p = worst_p.max(ep);
                    worst_r = worst_r.max(er);
                }
                if ep > tol_m || er > tol_rad {
                    return Err(ChainError::Disagree {
                        joint: urdf.joints[self.joints[k - 1]].name.clone(),
                        position: ep,
                        rotation: er,
                        q,
                    });
                }
            }
        }
        Ok((worst_p, worst_r))
    }

    /// A configuration uniform within the position limits.
    pub fn random_q(&self, rng: &mut Xoshiro256PlusPlus) -> [f64; DOF] {
        let mut q = [0.0; DOF];
        for (i, qi) in q.iter_mut().enumerate() {
            let [lo, hi] = self.position_limits[i];
            *qi = lo + (hi - lo) * unit(rng);
        }
        q
    }

    /// The largest tip deviation of core's f32 `forward` from the URDF
    /// chain, at `samples` random configurations: (m, rad).
    pub fn core_fk_deviation(&self, urdf: &Urdf, samples: usize) -> Option<(f64, f64)> {
        let dh = self.dh.to_core().ok()?;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0xc0de);
        let (mut wp, mut wr) = (0.0f64, 0.0f64);
        for _ in 0..samples {
            let q = self.random_q(&mut rng);
            let qf = q.map(|x| x as f32);
            let c = urplan_core::kinematics::forward(&dh, &qf);
            let m = c.rotation.matrix();
            let rot = Matrix3::from_fn(|i, j| m[(i, j)] as f64);
            let t = c.translation.vector;
            let core = self.mount
                * Isometry3::from_parts(
                    Translation3::new(t.x as f64, t.y as f64, t.z as f64),
                    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rot)),
                );
            // The f32 input angles are what core saw: compare the URDF at them.
            let qr = qf.map(|x| x as f64);
            let u = self.urdf_pose(urdf, &self.tip, &qr)?;
            let (ep, er) = pose_error(&u, &core);
            wp = wp.max(ep);
            wr = wr.max(er);
        }
        Some((wp, wr))
    }
}

/// Uniform in [0, 1).
pub fn unit(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Position (m) and rotation (rad) difference of two poses.
pub fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let ep = (a.translation.vector - b.translation.vector).norm();
    let er = a.rotation.angle_to(&b.rotation);
    (ep, er)
}

fn derive_dh(
    urdf: &Urdf,
    joints: &[usize; DOF],
    pose0: &HashMap<String, Isometry3<f64>>,
    tip: &str,
) -> Result<(Dh, Isometry3<f64>), ChainError> {
    let name = |i: usize| format!("joint '{}'", urdf.joints[joints[i]].name);
    // DH row i places frame i on joint i+1's axis (frame 6 on the tip).
    let later = |i: usize| {
        if i + 1 < DOF {
            name(i + 1)
        } else {
            format!("tip '{tip}'")
        }
    };
    // Axis lines at zero, root frame: through the child frame's origin.
    let mut pts = [Point3::origin(); DOF];
    let mut z = [Vector3::zeros(); DOF + 1];
    for i in 0..DOF {
        let j = &urdf.joints[joints[i]];
        let c = pose0[&j.child];
        pts[i] = Point3::from(c.translation.vector);
        z[i] = (c.rotation * j.axis).normalize();
    }
    let tip_pose = pose0[tip];
    z[DOF] = tip_pose.rotation * Vector3::z();
    let x = z[0].cross(&z[1]);
    if x.norm() < 1e-6 {
        return Err(ChainError::NotUr {
            element: name(1),
            message: format!(
                "its axis is parallel to {}'s; a UR's shoulder lift is perpendicular to its base joint",
                name(0)
            ),
        });
    }
    let x = x.normalize();
    for (i, zi) in z.iter().enumerate().skip(2) {
        let off = zi.dot(&x);
        if off.abs() > ZERO_POSE_TOL {
            let element = if i < DOF {
                name(i)
            } else {
                format!("tip '{tip}'")
            };
            return Err(ChainError::NotUr {
                element,
                message: format!(
                    "at q = 0 its z axis leans {:.3e} rad out of the plane of the others; the DH chain would need a joint offset (core's DH has none)",
                    off.asin()
                ),
            });
        }
    }
    // Frame 0: on joint 1's axis, at the joint-1 parent link's origin.
    let parent0 = pose0[&urdf.joints[joints[0]].parent].translation.vector;
    let o0 = pts[0] + z[0] * (parent0 - pts[0].coords).dot(&z[0]);
    let mut o = o0;
    let (mut d, mut a, mut alpha) = ([0.0; DOF], [0.0; DOF], [0.0; DOF]);
    for i in 0..DOF {
        let zp = z[i];
        let (di, ai, oi);
        if i + 1 < DOF {
            // o + d·zp + a·x on the line (pts[i+1], z[i+1]).
            let u = z[i + 1];
            let r = pts[i + 1] - o;
            if zp.cross(&u).norm() < 1e-9 {
                // Parallel axes: d = 0; the offset along the common normal is a.
                let side = r - zp * r.dot(&zp) - x * r.dot(&x);
                if side.norm() > ZERO_POSE_TOL {
                    return Err(ChainError::NotUr {
                        element: name(i + 1),
                        message: format!(
                            "its axis is {:.3e} m off the plane the DH x axis sweeps",
                            side.norm()
                        ),
                    });
                }
                di = 0.0;
                ai = r.dot(&x);
            } else {
                let m = Matrix3::from_columns(&[zp, x, -u]);
                let Some(inv) = m.try_inverse() else {
                    return Err(ChainError::NotUr {
                        element: name(i + 1),
                        message: "its axis meets no common normal".into(),
                    });
                };
                let s = inv * r;
                di = s[0];
                ai = s[1];
            }
            oi = o + zp * di + x * ai;
        } else {
            let r = tip_pose.translation.vector - o.coords;
            let side = r - zp * r.dot(&zp) - x * r.dot(&x);
            if side.norm() > ZERO_POSE_TOL {
                return Err(ChainError::NotUr {
                    element: format!("tip '{tip}'"),
                    message: format!(
                        "its origin is {:.3e} m off the plane of joint 6's DH frame",
                        side.norm()
                    ),
                });
            }
            di = r.dot(&zp);
            ai = r.dot(&x);
            oi = o + zp * di + x * ai;
        }
        let zn = z[i + 1];
        alpha[i] = zp.cross(&zn).dot(&x).atan2(zp.dot(&zn));
        d[i] = di;
        a[i] = ai;
        o = oi;
    }
    let tip_x = tip_pose.rotation * Vector3::x();
    let turn = tip_x.cross(&x).dot(&z[DOF]).atan2(tip_x.dot(&x));
    if turn.abs() > ZERO_POSE_TOL {
        return Err(ChainError::NotUr {
            element: format!("tip '{tip}'"),
            message: format!(
                "its x axis is turned {turn:.3e} rad about its z from the DH x axis; frame 6 must be the tip"
            ),
        });
    }
    let dh = Dh {
        d: d.map(round_length),
        a: a.map(round_length),
        alpha: alpha.map(round_twist),
    };
    // The UR shape core's IK is written for.
    for (i, (&got, &want)) in dh.alpha.iter().zip(&UR_ALPHA).enumerate() {
        if (got - want).abs() > 1e-6 {
            return Err(ChainError::NotUr {
                element: later(i),
                message: format!("twist α{} = {got:.6} rad, a UR has {want:.6}", i + 1),
            });
        }
    }
    for (i, field, v) in [
        (0, "a", dh.a[0]),
        (3, "a", dh.a[3]),
        (4, "a", dh.a[4]),
        (5, "a", dh.a[5]),
        (1, "d", dh.d[1]),
        (2, "d", dh.d[2]),
    ] {
        if v != 0.0 {
            return Err(ChainError::NotUr {
                element: later(i),
                message: format!("{field}{} = {v} m, a UR has 0 there", i + 1),
            });
        }
    }
    let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, z[0].cross(&x), z[0]]));
    let mount = Isometry3::from_parts(
        Translation3::from(o0.coords),
        UnitQuaternion::from_rotation_matrix(&rot),
    );
    Ok((dh, mount))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A UR5e as UR's URDF writes it, chain only.
    pub(crate) fn ur5e_like(wrist3: &str) -> String {
        format!(
            r#"<robot name="t">
  <link name="world"/><link name="base_link"/><link name="base_link_inertia"/><link name="shoulder_link"/>
  <link name="upper_arm_link"/><link name="forearm_link"/><link name="wrist_1_link"/><link name="wrist_2_link"/>
  <link name="wrist_3_link"/><link name="flange"/><link name="tool0"/>
  <joint name="base_joint" type="fixed"><parent link="world"/><child link="base_link"/></joint>
  <joint name="bi" type="fixed"><parent link="base_link"/><child link="base_link_inertia"/><origin rpy="0 0 3.141592653589793" xyz="0 0 0"/></joint>
  <joint name="shoulder_pan_joint" type="revolute"><parent link="base_link_inertia"/><child link="shoulder_link"/><origin rpy="0 0 0" xyz="0 0 0.1625"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" velocity="3.14"/></joint>
  <joint name="shoulder_lift_joint" type="revolute"><parent link="shoulder_link"/><child link="upper_arm_link"/><origin rpy="1.570796327 0 0" xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" velocity="3.14"/></joint>
  <joint name="elbow_joint" type="revolute"><parent link="upper_arm_link"/><child link="forearm_link"/><origin rpy="0 0 0" xyz="-0.425 0 0"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" velocity="3.14"/></joint>
  <joint name="wrist_1_joint" type="revolute"><parent link="forearm_link"/><child link="wrist_1_link"/><origin rpy="0 0 0" xyz="-0.3922 0 0.1333"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" velocity="3.14"/></joint>
  <joint name="wrist_2_joint" type="revolute"><parent link="wrist_1_link"/><child link="wrist_2_link"/><origin rpy="1.570796327 0 0" xyz="0 -0.0997 -2.044881182297852e-11"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" velocity="3.14"/></joint>
  {wrist3}
  <joint name="wrist_3-flange" type="fixed"><parent link="wrist_3_link"/><child link="flange"/><origin rpy="0 -1.5707963267948966 -1.5707963267948966" xyz="0 0 0"/></joint>
  <joint name="flange-tool0" type="fixed"><origin rpy="1.5707963267948966 0 1.5707963267948966" xyz="0 0 0"/><parent link="flange"/><child link="tool0"/></joint>
</robot>"#
        )
    }

    pub(crate) const WRIST3: &str = r#"<joint name="wrist_3_joint" type="revolute"><parent link="wrist_2_link"/><child link="wrist_3_link"/><origin rpy="1.570796326589793 3.141592653589793 3.141592653589793" xyz="0 0.0996 -2.042830148012698e-11"/><axis xyz="0 0 1"/><limit lower="-6.28" upper="6.28" velocity="3.14"/></joint>"#;

    #[test]
    fn ur5e_dh_is_derived_and_agrees() {
        let u = Urdf::parse(&ur5e_like(WRIST3)).unwrap();
        let c = Chain::new(&u, "tool0", None).unwrap();
        assert_eq!(c.dh.d, [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996]);
        assert_eq!(c.dh.a, [0.0, -0.425, -0.3922, 0.0, 0.0, 0.0]);
        assert_eq!(c.dh.alpha, UR_ALPHA);
        // base_link_inertia is turned π about z: so is the mount.
        let r = c.mount.rotation.to_rotation_matrix();
        assert!(
            (r.matrix() - Matrix3::new(-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0)).norm()
                < 1e-12
        );
        let (p, rot) = c.check_fk(&u, 1000, 1e-6, 1e-6).unwrap();
        assert!(p < 1e-8 && rot < 1e-8, "{p} {rot}");
        // Core's DH is exactly what the model constants say.
        assert_eq!(c.dh.to_core().unwrap(), urplan_core::kinematics::UR5E.dh);
        let (cp, _) = c.core_fk_deviation(&u, 200).unwrap();
        assert!(cp < 1e-5, "{cp}");
    }

    #[test]
    fn bad_chains_are_refused_naming_the_joint() {
        let cases: &[(String, &str)] = &[
            (
                ur5e_like(&WRIST3.replace("revolute", "prismatic")),
                "joint 'wrist_3_joint' is prismatic: the joints of a UR arm are revolute",
            ),
            (
                ur5e_like(&WRIST3.replace("revolute", "continuous")),
                "joint 'wrist_3_joint' is continuous: an arm joint needs position limits",
            ),
            (
                ur5e_like(&WRIST3.replace("revolute", "fixed")),
                "has 5 movable joints (shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint); a UR arm has 6",
            ),
            (
                ur5e_like(&WRIST3.replace("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 1 0\"/>")),
                "not a UR-shaped chain at",
            ),
            (
                ur5e_like(&WRIST3.replace("xyz=\"0 0.0996", "xyz=\"0.01 0.0996")),
                "not a UR-shaped chain at joint 'wrist_3_joint'",
            ),
            (
                ur5e_like(&WRIST3.replace(
                    "<child link=\"wrist_3_link\"/>",
                    "<child link=\"nowhere\"/>",
                )),
                "joint 'wrist_3_joint' names link 'nowhere'",
            ),
        ];
        for (text, want) in cases {
            let u = Urdf::parse(text).unwrap();
            let e = Chain::new(&u, "tool0", None).unwrap_err().to_string();
            assert!(e.contains(want), "{e:?} does not contain {want:?}");
        }
        let u = Urdf::parse(&ur5e_like(WRIST3)).unwrap();
        assert_eq!(
            Chain::new(&u, "gripper", None).unwrap_err().to_string(),
            "tip link 'gripper' is not in the URDF (--tip)"
        );
        let c = Chain::new(
            &Urdf::parse(&ur5e_like(&WRIST3.replace("revolute", "continuous"))).unwrap(),
            "tool0",
            Some(std::f64::consts::TAU),
        )
        .unwrap();
        assert_eq!(
            c.position_limits[5],
            [-std::f64::consts::TAU, std::f64::consts::TAU]
        );
    }
}
