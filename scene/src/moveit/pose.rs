//! Rigid poses as MoveIt writes them: a position and a unit quaternion
//! `[x, y, z, w]`, composed in `f64` (the files' precision) before anything
//! is rounded to the `f32` that `urplan-core` computes in.

/// How far a quaternion's norm may be from 1 and still be normalised
/// (beyond it the file is refused: a quaternion that far off is a mistake,
/// not rounding).
pub const QUATERNION_TOLERANCE: f64 = 1e-3;

/// A rigid pose: `position` (metres) and a unit quaternion `orientation`
/// `[x, y, z, w]`, taking points of the posed frame into its parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Origin of the posed frame in the parent frame, metres.
    pub position: [f64; 3],
    /// Rotation posed frame → parent, as a unit quaternion `[x, y, z, w]`.
    pub orientation: [f64; 4],
}

impl Pose {
    /// The identity pose.
    pub const IDENTITY: Pose = Pose {
        position: [0.0; 3],
        orientation: [0.0, 0.0, 0.0, 1.0],
    };

    /// `self ∘ inner`: the pose of a frame given as `inner` in the frame `self` poses.
    pub fn compose(&self, inner: &Pose) -> Pose {
        let p = self.transform_point(inner.position);
        let [x1, y1, z1, w1] = self.orientation;
        let [x2, y2, z2, w2] = inner.orientation;
        let q = [
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        ];
        // Renormalised so that long chains do not drift from unit length.
        let n = norm4(q);
        Pose {
            position: p,
            orientation: q.map(|c| c / n),
        }
    }

    /// A point of the posed frame in the parent frame.
    pub fn transform_point(&self, p: [f64; 3]) -> [f64; 3] {
        let r = self.rotation();
        let mut out = self.position;
        for (i, o) in out.iter_mut().enumerate() {
            *o += r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2];
        }
        out
    }

    /// The rotation posed frame → parent as a matrix, row-major.
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        let [x, y, z, w] = self.orientation;
        [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - z * w),
                2.0 * (x * z + y * w),
            ],
            [
                2.0 * (x * y + z * w),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - x * w),
            ],
            [
                2.0 * (x * z - y * w),
                2.0 * (y * z + x * w),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ]
    }

    /// The position rounded to `f32` (finite: the reader checked it).
    pub fn position_f32(&self) -> [f32; 3] {
        self.position.map(|x| x as f32)
    }

    /// The rotation rounded to `f32`, row-major (a rotation within `f32`
    /// rounding, well inside `urplan_core::kinematics::ROTATION_TOLERANCE`).
    pub fn rotation_f32(&self) -> [[f32; 3]; 3] {
        self.rotation().map(|row| row.map(|x| x as f32))
    }
}

pub(crate) fn norm4(q: [f64; 4]) -> f64 {
    (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt()
}

/// `q` normalised when its norm is within [`QUATERNION_TOLERANCE`] of 1;
/// otherwise the norm, for the error message.
pub(crate) fn unit_quaternion(q: [f64; 4]) -> Result<[f64; 4], f64> {
    let n = norm4(q);
    if (n - 1.0).abs() <= QUATERNION_TOLERANCE {
        Ok(q.map(|c| c / n))
    } else {
        Err(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    #[test]
    fn quarter_turns_compose() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        // 90° about z, then a point on x goes to y.
        let turn = Pose {
            position: [1.0, 2.0, 3.0],
            orientation: [0.0, 0.0, s, s],
        };
        assert!(close(
            turn.transform_point([1.0, 0.0, 0.0]),
            [1.0, 3.0, 3.0]
        ));
        // Twice is 180°: x goes to −x.
        let twice = turn.compose(&Pose {
            position: [0.0; 3],
            orientation: [0.0, 0.0, s, s],
        });
        assert!(close(
            twice.transform_point([1.0, 0.0, 0.0]),
            [0.0, 2.0, 3.0]
        ));
        // The matrix of 90° about x takes y to z.
        let rx = Pose {
            position: [0.0; 3],
            orientation: [s, 0.0, 0.0, s],
        }
        .rotation();
        assert!(close([rx[0][1], rx[1][1], rx[2][1]], [0.0, 0.0, 1.0]));
        // Composition agrees with applying the two poses in turn.
        let a = Pose {
            position: [0.3, -0.2, 0.9],
            orientation: [0.1, 0.2, 0.3, 0.927_361_849_549_570_3],
        };
        let b = Pose {
            position: [-1.0, 0.5, 0.25],
            orientation: [-0.5, 0.5, 0.5, 0.5],
        };
        let p = [0.7, -0.1, 0.4];
        assert!(close(
            a.compose(&b).transform_point(p),
            a.transform_point(b.transform_point(p))
        ));
        assert_eq!(Pose::IDENTITY.transform_point(p), p);
    }

    #[test]
    fn near_unit_quaternions_are_normalised_and_others_refused() {
        let q = unit_quaternion([0.0, 0.0, 0.0, 1.0005]).unwrap();
        assert_eq!(q, [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(unit_quaternion([0.0, 0.0, 0.0, 0.5]), Err(0.5));
        assert_eq!(unit_quaternion([0.0; 4]), Err(0.0));
        assert!(unit_quaternion([f64::NAN, 0.0, 0.0, 1.0]).is_err());
    }
}
