//! The primitives as data: axis-aligned and oriented boxes, capsules and
//! solid cylinders. Their distance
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

/// An oriented box: the axis-aligned box `[-half, half]` of its own frame,
/// placed in the world by a rotation (box frame to world) and its centre,
/// metres. Distances put the query in the box frame ([`Obb::to_local`]) and
/// use the axis-aligned queries there, so they are exact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obb {
    /// Centre, world frame.
    pub center: Vec3,
    /// The box's axes in the world: the columns of the rotation box → world.
    pub axes: [Vec3; 3],
    /// Half the edge lengths along `axes` (≥ 0).
    pub half: Vec3,
}

impl Obb {
    /// An oriented box from its centre, full edge lengths `size` and the
    /// row-major rotation box → world (not checked: the scene checks it).
    pub fn new(center: Vec3, size: Vec3, rotation: &[[f32; 3]; 3]) -> Self {
        Self {
            center,
            axes: columns(rotation),
            half: size * 0.5,
        }
    }

    /// A world point in the box frame (centre at the origin).
    #[inline]
    pub fn to_local(&self, p: Vec3) -> Vec3 {
        let d = p - self.center;
        Vec3::new(
            d.dot(self.axes[0]),
            d.dot(self.axes[1]),
            d.dot(self.axes[2]),
        )
    }

    /// The box in its own frame: `[-half, half]`.
    #[inline]
    pub fn local_box(&self) -> Aabb {
        Aabb::new(-self.half, self.half)
    }

    /// The eight corners, world frame.
    pub fn corners(&self) -> [Vec3; 8] {
        let mut out = [Vec3::ZERO; 8];
        for (i, o) in out.iter_mut().enumerate() {
            let s = |bit: usize, h: f32| if i & bit != 0 { h } else { -h };
            *o = self.center
                + self.axes[0] * s(1, self.half.x)
                + self.axes[1] * s(2, self.half.y)
                + self.axes[2] * s(4, self.half.z);
        }
        out
    }

    /// The smallest axis-aligned box (world frame) holding this box.
    pub fn bounding_aabb(&self) -> Aabb {
        let c = self.corners();
        let (mut lo, mut hi) = (c[0], c[0]);
        for p in &c[1..] {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        Aabb::new(lo, hi)
    }
}

/// A solid cylinder: the points within `radius` of its axis and within
/// `half_height` of its centre along the axis, metres. Its frame is
/// MoveIt's: the axis is the frame's z (`axes[2]`), placed in the world by
/// a rotation (cylinder frame to world) and its centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// Centre, world frame.
    pub center: Vec3,
    /// The cylinder frame's axes in the world: the columns of the rotation
    /// cylinder → world; `axes[2]` is the cylinder's axis.
    pub axes: [Vec3; 3],
    /// Half the length along the axis (≥ 0).
    pub half_height: f32,
    /// Radius (≥ 0).
    pub radius: f32,
}

impl Cylinder {
    /// A cylinder from its centre, full `height`, `radius` and the
    /// row-major rotation cylinder → world (not checked: the scene checks it).
    pub fn new(center: Vec3, height: f32, radius: f32, rotation: &[[f32; 3]; 3]) -> Self {
        Self {
            center,
            axes: columns(rotation),
            half_height: 0.5 * height,
            radius,
        }
    }

    /// A world point in the cylinder frame (centre at the origin, axis along z).
    #[inline]
    pub fn to_local(&self, p: Vec3) -> Vec3 {
        let d = p - self.center;
        Vec3::new(
            d.dot(self.axes[0]),
            d.dot(self.axes[1]),
            d.dot(self.axes[2]),
        )
    }

    /// The smallest axis-aligned box (world frame) holding the cylinder:
    /// along world axis `k` it reaches `half_height·|u_k| + radius·√(1 − u_k²)`
    /// from the centre, `u` the unit axis (the two end discs' extent plus
    /// the axis's). `1 − u_k²` is computed as the sum of the other two
    /// squares, which does not cancel for an axis near `k`.
    pub fn bounding_aabb(&self) -> Aabb {
        let u = self.axes[2].to_array();
        let ext: [f32; 3] = core::array::from_fn(|k| {
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            self.half_height * u[k].abs()
                + self.radius * crate::math::sqrt(u[i] * u[i] + u[j] * u[j])
        });
        let e = Vec3::from_array(ext);
        Aabb::new(self.center - e, self.center + e)
    }
}

/// The columns of a row-major rotation: a shape's own axes in the world.
fn columns(r: &[[f32; 3]; 3]) -> [Vec3; 3] {
    [
        Vec3::new(r[0][0], r[1][0], r[2][0]),
        Vec3::new(r[0][1], r[1][1], r[2][1]),
        Vec3::new(r[0][2], r[1][2], r[2][2]),
    ]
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
