//! A small 3-vector and rigid frame for the collision inner loop.
//!
//! Our own `Copy` struct of three `f32` rather than nalgebra's `Vector3<f32>`:
//! the clearance query runs hundreds of thousands of times per plan, and a
//! plain struct keeps every operation inlined and branch-free even in
//! unoptimised test builds, with no generic machinery between the planner
//! and the arithmetic. Conversions to and from nalgebra and `[f32; 3]` are
//! provided for the API boundary.

use core::ops::{Add, AddAssign, Mul, Neg, Sub};

/// `min` for finite inputs, compiled to one `minss` (no NaN handling,
/// unlike `f32::min`; for NaN the result is `b`).
#[inline(always)]
pub(crate) fn fmin(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

/// `max` for finite inputs, compiled to one `maxss` (for NaN the result is `b`).
#[inline(always)]
pub(crate) fn fmax(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// A point or direction in 3-D, metres (frame given by context).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3 {
    /// x component.
    pub x: f32,
    /// y component.
    pub y: f32,
    /// z component.
    pub z: f32,
}

impl Vec3 {
    /// The zero vector.
    pub const ZERO: Vec3 = Vec3::new(0.0, 0.0, 0.0);

    /// A vector from its components.
    #[inline]
    pub const fn new(x: f32, y: f32, z: f32) -> Self {
        Self { x, y, z }
    }

    /// A vector from an array `[x, y, z]`.
    #[inline]
    pub const fn from_array(a: [f32; 3]) -> Self {
        Self::new(a[0], a[1], a[2])
    }

    /// The components as `[x, y, z]`.
    #[inline]
    pub const fn to_array(self) -> [f32; 3] {
        [self.x, self.y, self.z]
    }

    /// Component `k` (0 = x, 1 = y, 2 = z); any other `k` gives z.
    #[inline]
    pub fn get(self, k: usize) -> f32 {
        match k {
            0 => self.x,
            1 => self.y,
            _ => self.z,
        }
    }

    /// Dot product.
    #[inline]
    pub fn dot(self, o: Vec3) -> f32 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// Cross product.
    #[inline]
    pub fn cross(self, o: Vec3) -> Vec3 {
        Vec3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }

    /// Squared Euclidean length.
    #[inline]
    pub fn norm_squared(self) -> f32 {
        self.dot(self)
    }

    /// Euclidean length ([`crate::math::sqrt`]).
    #[inline]
    pub fn norm(self) -> f32 {
        crate::math::sqrt(self.norm_squared())
    }

    /// `true` when every component is finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }

    /// Componentwise minimum.
    #[inline]
    pub fn min(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x.min(o.x), self.y.min(o.y), self.z.min(o.z))
    }

    /// Componentwise maximum.
    #[inline]
    pub fn max(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x.max(o.x), self.y.max(o.y), self.z.max(o.z))
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    #[inline]
    fn add(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl AddAssign for Vec3 {
    #[inline]
    fn add_assign(&mut self, o: Vec3) {
        *self = *self + o;
    }
}

impl Sub for Vec3 {
    type Output = Vec3;
    #[inline]
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl Mul<f32> for Vec3 {
    type Output = Vec3;
    #[inline]
    fn mul(self, s: f32) -> Vec3 {
        Vec3::new(self.x * s, self.y * s, self.z * s)
    }
}

impl Neg for Vec3 {
    type Output = Vec3;
    #[inline]
    fn neg(self) -> Vec3 {
        Vec3::new(-self.x, -self.y, -self.z)
    }
}

impl From<[f32; 3]> for Vec3 {
    fn from(a: [f32; 3]) -> Self {
        Vec3::from_array(a)
    }
}

impl From<Vec3> for [f32; 3] {
    fn from(v: Vec3) -> Self {
        v.to_array()
    }
}

impl From<nalgebra::Vector3<f32>> for Vec3 {
    fn from(v: nalgebra::Vector3<f32>) -> Self {
        Vec3::new(v.x, v.y, v.z)
    }
}

impl From<Vec3> for nalgebra::Vector3<f32> {
    fn from(v: Vec3) -> Self {
        nalgebra::Vector3::new(v.x, v.y, v.z)
    }
}

/// A rigid frame: orthonormal axes and origin, expressed in a parent frame
/// (metres). Maps a point `p` given in this frame to `origin + x·p.x + y·p.y + z·p.z`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// The frame's x axis in the parent frame (unit).
    pub x: Vec3,
    /// The frame's y axis in the parent frame (unit).
    pub y: Vec3,
    /// The frame's z axis in the parent frame (unit).
    pub z: Vec3,
    /// The frame's origin in the parent frame, metres.
    pub origin: Vec3,
}

impl Frame {
    /// The identity frame.
    pub const IDENTITY: Frame = Frame {
        x: Vec3::new(1.0, 0.0, 0.0),
        y: Vec3::new(0.0, 1.0, 0.0),
        z: Vec3::new(0.0, 0.0, 1.0),
        origin: Vec3::ZERO,
    };

    /// A pure translation.
    pub const fn translation(t: Vec3) -> Frame {
        Frame {
            origin: t,
            ..Frame::IDENTITY
        }
    }

    /// A point given in this frame, expressed in the parent frame.
    #[inline]
    pub fn point(&self, p: Vec3) -> Vec3 {
        self.origin + self.x * p.x + self.y * p.y + self.z * p.z
    }

    /// A frame from an nalgebra isometry (rotation matrix columns become the axes).
    pub fn from_pose(pose: &nalgebra::IsometryMatrix3<f32>) -> Frame {
        let m = pose.rotation.matrix();
        Frame {
            x: Vec3::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
            y: Vec3::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
            z: Vec3::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
            origin: pose.translation.vector.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic() {
        let a = Vec3::new(1.0, 2.0, 3.0);
        let b = Vec3::new(-2.0, 0.5, 4.0);
        assert_eq!(a + b, Vec3::new(-1.0, 2.5, 7.0));
        assert_eq!(a - b, Vec3::new(3.0, 1.5, -1.0));
        assert_eq!(a.dot(b), -2.0 + 1.0 + 12.0);
        assert_eq!(a.cross(b), Vec3::new(8.0 - 1.5, -6.0 - 4.0, 0.5 + 4.0));
        assert_eq!((a * 2.0).norm_squared(), 56.0);
        assert_eq!(Vec3::new(3.0, 4.0, 0.0).norm(), 5.0);
        assert_eq!(a.get(0) + a.get(1) + a.get(2), 6.0);
    }

    #[test]
    fn frame_maps_points() {
        let f = Frame {
            x: Vec3::new(0.0, 1.0, 0.0),
            y: Vec3::new(-1.0, 0.0, 0.0),
            z: Vec3::new(0.0, 0.0, 1.0),
            origin: Vec3::new(1.0, 2.0, 3.0),
        };
        assert_eq!(f.point(Vec3::new(1.0, 0.0, 0.0)), Vec3::new(1.0, 3.0, 3.0));
        assert_eq!(f.point(Vec3::new(0.0, 1.0, 1.0)), Vec3::new(0.0, 2.0, 4.0));
    }
}
