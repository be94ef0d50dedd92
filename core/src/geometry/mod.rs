//! Geometric primitives and exact distances: capsules, axis-aligned and oriented boxes,
//! the floor plane; segment–box and segment–segment distance.
//!
//! Every distance here is computed in closed form (no sampling, no
//! iteration count to tune): segment–segment by clamping the closest points
//! of the two lines (Ericson's method, with a cancellation-free
//! denominator), segment–box by
//! minimising the convex piecewise-quadratic squared distance piece by
//! piece, and the depth of a segment inside a box by maximising a concave
//! piecewise-linear function over its finitely many breakpoints.

mod distance;
mod shapes;
mod vec3;

pub use distance::{
    point_aabb_distance_squared, point_segment_distance_squared, segment_aabb_distance,
    segment_aabb_distance_squared, segment_aabb_signed_distance, segment_depth_in_aabb,
    segment_obb_signed_distance, segment_segment_distance, segment_segment_distance_squared,
};
pub use shapes::{Aabb, Capsule, Obb};
pub use vec3::{Frame, Vec3};
pub(crate) use vec3::{fmax, fmin};
