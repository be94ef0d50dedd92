//! Geometric primitives and their distances: capsules, axis-aligned and
//! oriented boxes, solid cylinders, the floor plane; segment–box,
//! segment–segment and segment–cylinder distance.
//!
//! Every distance here is computed in closed form (no sampling, no
//! iteration count to tune): segment–segment by clamping the closest points
//! of the two lines (Ericson's method, with a cancellation-free
//! denominator), segment–box by
//! minimising the convex piecewise-quadratic squared distance piece by
//! piece, and the depth of a segment inside a box by maximising a concave
//! piecewise-linear function over its finitely many breakpoints. The one
//! exception is segment–cylinder (the closest points to a rim circle solve
//! a quartic): a convex one-dimensional search with a proved bound of what
//! it can miss subtracted, so it never overestimates (see
//! [`segment_cylinder_signed_distance`]).

mod distance;
mod shapes;
mod vec3;

pub use distance::{
    CYLINDER_ROUNDING, CYLINDER_SEARCH_TOLERANCE, point_aabb_distance_squared,
    point_segment_distance_squared, segment_aabb_distance, segment_aabb_distance_squared,
    segment_aabb_signed_distance, segment_cylinder_signed_distance, segment_depth_in_aabb,
    segment_obb_signed_distance, segment_segment_distance, segment_segment_distance_squared,
};
pub use shapes::{Aabb, Capsule, Cylinder, Obb};
pub use vec3::{Frame, Vec3};
pub(crate) use vec3::{fmax, fmin};
