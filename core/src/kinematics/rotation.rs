//! The one check that a 3×3 matrix is a rotation, used for goal poses
//! (inverse kinematics), the robot base pose of a scene, and the rotations
//! written in scene files.

use core::fmt;

/// Largest `|RᵀR − I|` element (and `|det R − 1|`) accepted for a rotation.
///
/// 1e-3 accepts rotations written with four significant digits (0.7071)
/// and rejects anything visibly skewed; a matrix that passes changes
/// lengths by at most 0.05 % (0.25 mm over the UR3's 0.5 m reach).
pub const ROTATION_TOLERANCE: f32 = 1e-3;

/// A matrix that is not a rotation within [`ROTATION_TOLERANCE`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotationError {
    /// The largest `|RᵀR − I|` element or `|det R − 1|`; `+∞` when an element
    /// is NaN or infinite.
    pub deviation: f32,
}

impl fmt::Display for RotationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "not a rotation: orthonormal with determinant +1 only to {:.2e} (at most {ROTATION_TOLERANCE:.0e} allowed)",
            self.deviation
        )
    }
}

impl core::error::Error for RotationError {}

/// How far a row-major matrix is from a rotation: the largest `|RᵀR − I|`
/// element or `|det R − 1|`; `+∞` when an element is NaN or infinite.
#[inline]
pub fn rotation_deviation(r: &[[f32; 3]; 3]) -> f32 {
    if r.iter().flatten().any(|x| !x.is_finite()) {
        return f32::INFINITY;
    }
    let mut dev: f32 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            // (RᵀR)_ij = column i · column j.
            let rtr = r[0][i] * r[0][j] + r[1][i] * r[1][j] + r[2][i] * r[2][j];
            let target = if i == j { 1.0 } else { 0.0 };
            dev = dev.max((rtr - target).abs());
        }
    }
    let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
        - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    dev.max((det - 1.0).abs())
}

/// Checks that a row-major matrix is a rotation (orthonormal, determinant
/// +1) within [`ROTATION_TOLERANCE`].
#[inline]
pub fn check_rotation(r: &[[f32; 3]; 3]) -> Result<(), RotationError> {
    let deviation = rotation_deviation(r);
    if deviation <= ROTATION_TOLERANCE {
        Ok(())
    } else {
        Err(RotationError { deviation })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotations_pass_and_others_fail() {
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(rotation_deviation(&id), 0.0);
        // Four significant digits, as people write them (not the constant).
        #[allow(clippy::approx_constant)]
        let s = 0.7071;
        assert!(check_rotation(&[[s, -s, 0.0], [s, s, 0.0], [0.0, 0.0, 1.0]]).is_ok());
        // A reflection: orthonormal, determinant −1.
        let e = check_rotation(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]).unwrap_err();
        assert_eq!(e.deviation, 2.0);
        // Skewed by 0.1, and stretched by just over the tolerance.
        assert!(check_rotation(&[[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).is_err());
        let k = 1.0 + 0.6 * ROTATION_TOLERANCE;
        assert!(check_rotation(&[[k, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).is_err());
        let k = 1.0 + 0.4 * ROTATION_TOLERANCE;
        assert!(check_rotation(&[[k, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).is_ok());
        let nan = [[f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(check_rotation(&nan).unwrap_err().deviation, f32::INFINITY);
        assert_eq!(
            std::format!("{}", RotationError { deviation: 0.25 }),
            "not a rotation: orthonormal with determinant +1 only to 2.50e-1 (at most 1e-3 allowed)"
        );
    }
}
