//! Geometric primitives and exact distances: capsules, axis-aligned boxes,
//! the floor plane; segment–box and segment–segment distance.
