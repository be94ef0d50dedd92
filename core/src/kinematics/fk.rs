//! Forward kinematics of the standard DH chain.

use super::model::{DhParams, Joints, DOF};
use nalgebra::{Matrix3, Rotation3, Translation3, Vector3};

/// A rigid transform (rotation matrix + translation), metres.
pub type Pose = nalgebra::IsometryMatrix3<f32>;

/// The transform of link `i` (0-based) at joint angle `theta`, radians:
/// `Rot(z, θ) · Trans(z, d) · Trans(x, a) · Rot(x, α)`.
#[inline]
pub fn link_transform(dh: &DhParams, i: usize, theta: f32) -> Pose {
    let (s, c) = (libm::sinf(theta), libm::cosf(theta));
    let (sa, ca) = (dh.sin_alpha[i], dh.cos_alpha[i]);
    let r = Matrix3::new(c, -s * ca, s * sa, s, c * ca, -c * sa, 0.0, sa, ca);
    Pose::from_parts(
        Translation3::new(dh.a[i] * c, dh.a[i] * s, dh.d[i]),
        Rotation3::from_matrix_unchecked(r),
    )
}

/// All seven DH frames, 0 (robot base, identity) to 6 (flange), in the robot base frame.
pub fn forward_all(dh: &DhParams, q: &Joints) -> [Pose; DOF + 1] {
    let mut frames = [Pose::identity(); DOF + 1];
    for i in 0..DOF {
        frames[i + 1] = frames[i] * link_transform(dh, i, q[i]);
    }
    frames
}

/// The flange pose (DH frame 6) in the robot base frame.
pub fn forward(dh: &DhParams, q: &Joints) -> Pose {
    let mut t = Pose::identity();
    for (i, &qi) in q.iter().enumerate() {
        t *= link_transform(dh, i, qi);
    }
    t
}

/// A pose from a position (metres) and a row-major rotation matrix.
pub fn pose_from_parts(position: [f32; 3], rotation: [[f32; 3]; 3]) -> Pose {
    let r = rotation;
    Pose::from_parts(
        Translation3::from(Vector3::new(position[0], position[1], position[2])),
        Rotation3::from_matrix_unchecked(Matrix3::new(
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
        )),
    )
}
