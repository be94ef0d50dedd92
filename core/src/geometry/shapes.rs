//! The primitives: axis-aligned boxes, capsules and the floor plane.

use super::distance::{
    point_aabb_distance_squared, segment_aabb_signed_distance, segment_segment_distance,
};
use super::vec3::{Vec3, fmin};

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

    /// Signed distance of a point: Euclidean distance outside, minus the
    /// distance to the nearest face inside, metres.
    #[inline]
    pub fn signed_distance_to_point(&self, p: Vec3) -> f32 {
        if self.contains(p) {
            -depth(self, p)
        } else {
            libm::sqrtf(point_aabb_distance_squared(p, self))
        }
    }
}

/// Depth of a point inside a box: its distance to the nearest face
/// (negative when the point is outside on some axis).
#[inline]
pub(crate) fn depth(b: &Aabb, p: Vec3) -> f32 {
    let dx = fmin(p.x - b.min.x, b.max.x - p.x);
    let dy = fmin(p.y - b.min.y, b.max.y - p.y);
    let dz = fmin(p.z - b.min.z, b.max.z - p.z);
    fmin(fmin(dx, dy), dz)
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

    /// Signed distance to a box, metres: the distance from the axis segment
    /// to the box minus the radius; where the segment enters the box, minus
    /// the deepest depth the segment reaches inside, minus the radius.
    pub fn signed_distance_to_aabb(&self, b: &Aabb) -> f32 {
        segment_aabb_signed_distance(self.a, self.b, b) - self.radius
    }

    /// Signed distance to another capsule, metres: the distance between the
    /// two axis segments minus both radii (`-(r1 + r2)` when the axes cross).
    pub fn signed_distance_to_capsule(&self, o: &Capsule) -> f32 {
        segment_segment_distance(self.a, self.b, o.a, o.b) - self.radius - o.radius
    }

    /// Signed distance to the floor plane z = 0 (the half-space z ≤ 0 is
    /// solid), metres: the lower endpoint's height minus the radius.
    pub fn signed_distance_to_floor(&self) -> f32 {
        fmin(self.a.z, self.b.z) - self.radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capsule_queries() {
        let unit = Aabb::new(Vec3::ZERO, Vec3::new(1.0, 1.0, 1.0));
        assert!(unit.is_valid());
        assert!(!Aabb::new(Vec3::new(1.0, 0.0, 0.0), Vec3::ZERO).is_valid());
        assert!(!Aabb::new(Vec3::new(f32::NAN, 0.0, 0.0), Vec3::ZERO).is_valid());
        // Above the box, lying flat.
        let c = Capsule::new(Vec3::new(0.2, 0.5, 1.5), Vec3::new(0.8, 0.5, 1.5), 0.1);
        assert!((c.signed_distance_to_aabb(&unit) - 0.4).abs() < 1e-6);
        assert!((c.signed_distance_to_floor() - 1.4).abs() < 1e-6);
        // Through the middle: the segment reaches 0.5 deep.
        let c = Capsule::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::new(2.0, 0.5, 0.5), 0.1);
        assert!((c.signed_distance_to_aabb(&unit) + 0.6).abs() < 1e-6);
        let d = Capsule::new(Vec3::new(0.0, 0.0, 3.0), Vec3::new(0.0, 0.0, 2.0), 0.25);
        let e = Capsule::new(Vec3::new(1.0, 0.0, 2.5), Vec3::new(2.0, 0.0, 2.5), 0.25);
        assert!((d.signed_distance_to_capsule(&e) - 0.5).abs() < 1e-6);
        assert!((unit.signed_distance_to_point(Vec3::new(0.5, 0.5, 0.9)) + 0.1).abs() < 1e-6);
        assert!((unit.signed_distance_to_point(Vec3::new(0.5, 0.5, 2.0)) - 1.0).abs() < 1e-6);
    }
}
