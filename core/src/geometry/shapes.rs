//! The primitives as data: axis-aligned boxes and capsules. Their distance
//! queries live in `distance.rs`, which depends on this file and not the
//! other way round.

use super::vec3::Vec3;

/// An axis-aligned box `[min, max]`, metres, in the frame given by context
/// (the world for scene obstacles). A box with `min == max` on an axis is flat.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Minimum corner.
    pub min: Vec3,
    /// Maximum corner (componentwise ≥ `min` for a valid box).
    pub max: Vec3,
}

impl Aabb {
    /// A box from its corners (not checked: see [`Aabb::is_valid`]).
    pub const fn new(min: Vec3, max: Vec3) -> Self {
        Self { min, max }
    }

    /// `true` when both corners are finite and `min ≤ max` on every axis.
    pub fn is_valid(&self) -> bool {
        self.min.is_finite()
            && self.max.is_finite()
            && self.min.x <= self.max.x
            && self.min.y <= self.max.y
            && self.min.z <= self.max.z
    }

    /// The box's centre.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// `true` when `p` lies in the closed box.
    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        p.x >= self.min.x
            && p.x <= self.max.x
            && p.y >= self.min.y
            && p.y <= self.max.y
            && p.z >= self.min.z
            && p.z <= self.max.z
    }
}

/// A capsule: every point within `radius` of the segment `a`–`b`, metres.
/// `a == b` makes it a sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capsule {
    /// One end of the axis segment.
    pub a: Vec3,
    /// The other end of the axis segment.
    pub b: Vec3,
    /// Radius, metres (≥ 0).
    pub radius: f32,
}

impl Capsule {
    /// A capsule from its segment and radius.
    pub const fn new(a: Vec3, b: Vec3, radius: f32) -> Self {
        Self { a, b, radius }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validity() {
        let unit = Aabb::new(Vec3::ZERO, Vec3::new(1.0, 1.0, 1.0));
        assert!(unit.is_valid());
        assert!(
            unit.contains(Vec3::new(0.5, 0.5, 0.5)) && !unit.contains(Vec3::new(1.5, 0.5, 0.5))
        );
        assert_eq!(unit.center(), Vec3::new(0.5, 0.5, 0.5));
        assert!(!Aabb::new(Vec3::new(1.0, 0.0, 0.0), Vec3::ZERO).is_valid());
        assert!(!Aabb::new(Vec3::new(f32::NAN, 0.0, 0.0), Vec3::ZERO).is_valid());
    }
}
