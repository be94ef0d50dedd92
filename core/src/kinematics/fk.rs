//! Forward kinematics of the standard DH chain.

use super::model::{DOF, DhParams, Joints};
use nalgebra::{Matrix3, Rotation3, Translation3, Vector3};

/// A rigid transform (rotation matrix + translation), metres.
pub type Pose = nalgebra::IsometryMatrix3<f32>;

/// The transform of link `i` (0-based) at joint angle `theta`, radians:
/// `Rot(z, θ) · Trans(z, d) · Trans(x, a) · Rot(x, α)`.
#[inline]
pub fn link_transform(dh: &DhParams, i: usize, theta: f32) -> Pose {
    let (s, c) = crate::math::sincos(theta);
    let (sa, ca) = (dh.sin_alpha()[i], dh.cos_alpha()[i]);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{ALL_MODELS, UR3};
    use core::f64::consts::{PI, TAU};
    use proptest::prelude::*;

    /// An independent float64 DH chain: 4×4 homogeneous matrices, std trig.
    fn forward_all_f64(
        d: &[f64; 6],
        a: &[f64; 6],
        alpha: &[f64; 6],
        q: &[f64; 6],
    ) -> Vec<[[f64; 4]; 4]> {
        let mut t = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let mut out = vec![t];
        for i in 0..6 {
            let (s, c) = q[i].sin_cos();
            let (sa, ca) = alpha[i].sin_cos();
            let ai = [
                [c, -s * ca, s * sa, a[i] * c],
                [s, c * ca, -c * sa, a[i] * s],
                [0.0, sa, ca, d[i]],
                [0.0, 0.0, 0.0, 1.0],
            ];
            let mut n = [[0.0; 4]; 4];
            for r in 0..4 {
                for k in 0..4 {
                    n[r][k] = (0..4).map(|m| t[r][m] * ai[m][k]).sum();
                }
            }
            t = n;
            out.push(t);
        }
        out
    }

    fn widen(x: [f32; 6]) -> [f64; 6] {
        x.map(f64::from)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(5000))]
        #[test]
        fn f32_chain_matches_f64(q in proptest::array::uniform6(-TAU..TAU), elbow in -PI..PI) {
            let mut q = q;
            q[2] = elbow;
            let q32 = q.map(|x| x as f32);
            for model in ALL_MODELS {
                let dh = &model.dh;
                // The reference uses the f32 inputs widened, so only the chain's rounding is compared.
                let reference = forward_all_f64(&widen(dh.d), &widen(dh.a), &[PI / 2.0, 0.0, 0.0, PI / 2.0, -PI / 2.0, 0.0], &widen(q32));
                let frames = forward_all(dh, &q32);
                for (k, (f, r)) in frames.iter().zip(&reference).enumerate() {
                    let p = f.translation.vector;
                    for i in 0..3 {
                        prop_assert!((f64::from(p[i]) - r[i][3]).abs() < 1e-5, "{} frame {k} position", model.name);
                    }
                    // Rotation error as an angle: |R32ᵀ R64| ≈ small rotation; elementwise bound suffices.
                    let m = f.rotation.matrix();
                    let mut err: f64 = 0.0;
                    for i in 0..3 {
                        for j in 0..3 {
                            err = err.max((f64::from(m[(i, j)]) - r[i][j]).abs());
                        }
                    }
                    prop_assert!(err < 1e-5, "{} frame {k} rotation off by {err}", model.name);
                }
            }
        }
    }

    #[test]
    fn flange_equals_last_frame() {
        let q = [0.1, -0.5, 1.0, 0.3, -1.2, 2.0];
        let all = forward_all(&UR3.dh, &q);
        let f = forward(&UR3.dh, &q);
        assert!((all[6].translation.vector - f.translation.vector).norm() < 1e-7);
        assert_eq!(all[0], Pose::identity());
    }
}
