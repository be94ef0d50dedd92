//! Exact (closed-form) distances between points, segments and boxes.
//!
//! Segments are given by their endpoints; `a == b` is a valid (degenerate)
//! segment, i.e. a point. All lengths are metres in a common frame.

use super::shapes::{Aabb, Capsule, Cylinder, Obb};
use super::vec3::{Vec3, fmax, fmin};

/// Below this relative size of `|d1 × d2|²` (`sin²` of the angle between the
/// segments, θ ≲ 1e-6 rad) two segments are treated as parallel (`s = 0`,
/// then the boundary): exact for parallel segments, and for θ below the
/// threshold the distance changes by under θ·length ≈ 1e-7 m at robot scale.
const PARALLEL_SIN2: f32 = 1e-12;

/// Squared distance from point `p` to segment `a`–`b`.
#[inline]
pub fn point_segment_distance_squared(p: Vec3, a: Vec3, b: Vec3) -> f32 {
    let d = b - a;
    let dd = d.norm_squared();
    let w = p - a;
    let t = if dd > 0.0 {
        fmin(fmax(w.dot(d) / dd, 0.0), 1.0)
    } else {
        0.0
    };
    (w - d * t).norm_squared()
}

/// Squared distance between segments `p1`–`q1` and `p2`–`q2`.
///
/// The squared distance between a point of each segment is a convex
/// quadratic in their parameters `(s, t) ∈ [0, 1]²` (Ericson, *Real-Time
/// Collision Detection*, 5.1.9): take `s` of the closest points of the two
/// lines, clamped to `[0, 1]`; the best `t` for it, clamped; if `t` was
/// clamped, the best `s` for that `t`, clamped. By convexity this is the
/// exact minimum. `s` is computed as `((p2 − p1) × d2)·n / |n|²` with
/// `n = d1 × d2`, whose denominator has no cancellation (unlike
/// `|d1|²|d2|² − (d1·d2)²`); (nearly) parallel segments take `s = 0`, exact
/// for parallel ones, and degenerate segments (points) are handled apart.
#[inline]
pub fn segment_segment_distance_squared(p1: Vec3, q1: Vec3, p2: Vec3, q2: Vec3) -> f32 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(r);
    let (s, t);
    if a <= f32::MIN_POSITIVE && e <= f32::MIN_POSITIVE {
        return r.norm_squared();
    } else if a <= f32::MIN_POSITIVE {
        s = 0.0;
        t = clamp01(f / e);
    } else {
        let c = d1.dot(r);
        if e <= f32::MIN_POSITIVE {
            t = 0.0;
            s = clamp01(-c / a);
        } else {
            let b = d1.dot(d2);
            let n = d1.cross(d2);
            let nn = n.norm_squared();
            let s0 = if nn > PARALLEL_SIN2 * a * e {
                clamp01((-r).cross(d2).dot(n) / nn)
            } else {
                0.0
            };
            let tn = b * s0 + f;
            if tn < 0.0 {
                t = 0.0;
                s = clamp01(-c / a);
            } else if tn > e {
                t = 1.0;
                s = clamp01((b - c) / a);
            } else {
                t = tn / e;
                s = s0;
            }
        }
    }
    (r + d1 * s - d2 * t).norm_squared()
}

#[inline(always)]
fn clamp01(x: f32) -> f32 {
    fmin(fmax(x, 0.0), 1.0)
}

/// Distance between segments `p1`–`q1` and `p2`–`q2` (see
/// [`segment_segment_distance_squared`]).
#[inline]
pub fn segment_segment_distance(p1: Vec3, q1: Vec3, p2: Vec3, q2: Vec3) -> f32 {
    crate::math::sqrt(segment_segment_distance_squared(p1, q1, p2, q2))
}

/// Squared distance from point `p` to box `b` (0 inside).
#[inline]
pub fn point_aabb_distance_squared(p: Vec3, b: &Aabb) -> f32 {
    let ex = fmax(fmax(b.min.x - p.x, p.x - b.max.x), 0.0);
    let ey = fmax(fmax(b.min.y - p.y, p.y - b.max.y), 0.0);
    let ez = fmax(fmax(b.min.z - p.z, p.z - b.max.z), 0.0);
    ex * ex + ey * ey + ez * ez
}

/// Squared distance from segment `a`–`b` to box `bx` (0 when they touch).
///
/// Along the segment `p(t) = a + t·(b − a)`, each axis is below, inside or
/// above the box's slab, switching only where `p(t)` crosses a face plane (at
/// most six parameters). Between consecutive switches the squared distance
/// is an explicit quadratic in `t`. The squared distance is convex in `t`, so
/// walking the pieces in order, the first piece whose quadratic's minimiser
/// does not lie beyond the piece holds the minimum, at that minimiser
/// clamped to the piece: exact, with no search.
pub fn segment_aabb_distance_squared(a: Vec3, b: Vec3, bx: &Aabb) -> f32 {
    let d = (b - a).to_array();
    let a = a.to_array();
    let (lo, hi) = (bx.min.to_array(), bx.max.to_array());
    let mut ts = [0.0f32; 8];
    let mut n = 1;
    for k in 0..3 {
        if d[k] != 0.0 {
            let inv = 1.0 / d[k];
            for t in [(lo[k] - a[k]) * inv, (hi[k] - a[k]) * inv] {
                if t > 0.0 && t < 1.0 {
                    // Insertion into the sorted prefix.
                    let mut j = n;
                    while j > 1 && ts[j - 1] > t {
                        ts[j] = ts[j - 1];
                        j -= 1;
                    }
                    ts[j] = t;
                    n += 1;
                }
            }
        }
    }
    ts[n] = 1.0;
    let mut t = 1.0;
    for w in ts[..=n].windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let tm = 0.5 * (t0 + t1);
        // On this piece each axis outside its slab contributes (c_k + d_k t)².
        let (mut num, mut den) = (0.0f32, 0.0f32);
        for k in 0..3 {
            let pk = a[k] + d[k] * tm;
            let c = if pk < lo[k] {
                a[k] - lo[k]
            } else if pk > hi[k] {
                a[k] - hi[k]
            } else {
                continue;
            };
            num += c * d[k];
            den += d[k] * d[k];
        }
        // Minimiser of this piece's quadratic (anywhere when it is flat: t0).
        let tu = if den > 0.0 { -num / den } else { t0 };
        if tu < t1 {
            t = fmax(tu, t0);
            break;
        }
    }
    let p = Vec3::new(a[0] + d[0] * t, a[1] + d[1] * t, a[2] + d[2] * t);
    point_aabb_distance_squared(p, bx)
}

/// Distance from segment `a`–`b` to box `bx` (see [`segment_aabb_distance_squared`]).
pub fn segment_aabb_distance(a: Vec3, b: Vec3, bx: &Aabb) -> f32 {
    crate::math::sqrt(segment_aabb_distance_squared(a, b, bx))
}

/// The parameter interval `[t0, t1] ⊆ [0, 1]` of segment `a + t·(b − a)`
/// inside the closed box, or `None` when the segment misses it.
#[inline]
fn clip(a: Vec3, d: Vec3, bx: &Aabb) -> Option<(f32, f32)> {
    let (a, d) = (a.to_array(), d.to_array());
    let (lo, hi) = (bx.min.to_array(), bx.max.to_array());
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for k in 0..3 {
        if d[k] == 0.0 {
            if a[k] < lo[k] || a[k] > hi[k] {
                return None;
            }
        } else {
            let inv = 1.0 / d[k];
            let (ta, tb) = ((lo[k] - a[k]) * inv, (hi[k] - a[k]) * inv);
            t0 = fmax(t0, fmin(ta, tb));
            t1 = fmin(t1, fmax(ta, tb));
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((t0, t1))
}

/// The deepest depth (distance to the nearest face) that segment `a`–`b`
/// reaches inside box `bx`, metres, or `None` when it does not touch the box.
///
/// The depth along the segment is the minimum of six linear functions of
/// `t` (one per face), a concave function; its maximum over the clipped
/// interval lies at an end of the interval or where two of the lines cross,
/// and all of those (at most 17) are evaluated.
pub fn segment_depth_in_aabb(a: Vec3, b: Vec3, bx: &Aabb) -> Option<f32> {
    let d = b - a;
    let (t0, t1) = clip(a, d, bx)?;
    // Face k: depth_k(t) = c[k] + m[k]·t.
    let (a, d) = (a.to_array(), d.to_array());
    let (lo, hi) = (bx.min.to_array(), bx.max.to_array());
    let mut c = [0.0f32; 6];
    let mut m = [0.0f32; 6];
    for k in 0..3 {
        c[2 * k] = a[k] - lo[k];
        m[2 * k] = d[k];
        c[2 * k + 1] = hi[k] - a[k];
        m[2 * k + 1] = -d[k];
    }
    let f = |t: f32| {
        let mut v = f32::INFINITY;
        for j in 0..6 {
            v = fmin(v, c[j] + m[j] * t);
        }
        v
    };
    let mut best = fmax(f(t0), f(t1));
    for i in 0..6 {
        for j in i + 1..6 {
            let dm = m[i] - m[j];
            if dm != 0.0 {
                let t = (c[j] - c[i]) / dm;
                if t > t0 && t < t1 {
                    best = fmax(best, f(t));
                }
            }
        }
    }
    // A segment that only grazes the box reaches depth 0, not a rounding-negative one.
    Some(fmax(best, 0.0))
}

/// Signed distance from segment `a`–`b` to box `bx`, metres: the distance
/// when the segment misses the box; where it enters the box, minus the
/// deepest depth it reaches inside (≤ 0). Continuous: 0 when it grazes a face.
///
/// Equals the minimum over the segment's points of the point's signed
/// distance (outside: Euclidean distance; inside: minus the distance to the
/// nearest face).
pub fn segment_aabb_signed_distance(a: Vec3, b: Vec3, bx: &Aabb) -> f32 {
    match segment_depth_in_aabb(a, b, bx) {
        Some(depth) => -depth,
        None => segment_aabb_distance(a, b, bx),
    }
}

/// Signed distance from segment `a`–`b` to the oriented box `bx`, metres, as
/// [`segment_aabb_signed_distance`]: the segment is put in the box's frame
/// (a rigid motion, so distances are unchanged), then the axis-aligned query
/// is exact there.
pub fn segment_obb_signed_distance(a: Vec3, b: Vec3, bx: &Obb) -> f32 {
    segment_aabb_signed_distance(bx.to_local(a), bx.to_local(b), &bx.local_box())
}

/// The iteration's share of [`segment_cylinder_signed_distance`]'s
/// allowance, metres: the golden-section search runs until the Lipschitz
/// bound over its last bracket, `|b − a|·w/2`, is at most this (or the
/// bracket is 10⁻⁶ of the segment), and the larger of the two is subtracted.
pub const CYLINDER_SEARCH_TOLERANCE: f32 = 1e-6;

/// The rounding share of [`segment_cylinder_signed_distance`]'s allowance,
/// metres: what `f32` rounding of the point distances can cost the search
/// (at most 4.6 roundings of one point's distance, see the proof there),
/// for points within a few metres of the cylinder.
pub const CYLINDER_ROUNDING: f32 = 4e-6;

/// Golden-section ratio `(√5 − 1)/2`.
const GOLDEN: f32 = 0.618_034;

/// Signed distance of a point given in a cylinder's frame (axis along z)
/// to the solid cylinder of radius `r` and half height `hh`, metres:
/// outside, the distance to the nearest of the side (`ρ − r`), a cap
/// (`|z| − hh`) or a rim (`√((ρ − r)² + (|z| − hh)²)` when both are
/// positive); inside, minus the distance to the nearest face. Exact.
#[inline]
fn cylinder_point_sd(p: Vec3, r: f32, hh: f32) -> f32 {
    let dr = crate::math::sqrt(p.x * p.x + p.y * p.y) - r;
    let dz = p.z.abs() - hh;
    if dr > 0.0 && dz > 0.0 {
        crate::math::sqrt(dr * dr + dz * dz)
    } else {
        fmax(dr, dz)
    }
}

/// Signed distance from segment `a`–`b` to the solid cylinder `c`, metres,
/// as [`segment_aabb_signed_distance`] defines it for boxes (the minimum
/// over the segment of each point's signed distance): never above the
/// exact value, and at most [`CYLINDER_SEARCH_TOLERANCE`] `+`
/// [`CYLINDER_ROUNDING`] `+` one point's rounding (5·10⁻⁶ m in all for
/// segments up to 2 m) below it.
///
/// Why not exact: the closest points of a segment and a cylinder's rim (a
/// circle) solve a quartic. Instead the segment's signed distance
/// `f(t) = sd(a + t·(b − a))` is minimised over `t ∈ [0, 1]` by golden
/// section, and a bound of what the search can miss is subtracted.
///
/// Proof that the result never overestimates. (1) `f` is convex: the signed
/// distance of a convex solid `C` is `sd(p) = sup_{|n| = 1} (n·p − h_C(n))`
/// (`h_C` its support function: outside, the separating plane attains the
/// distance; inside, the nearest face's plane attains minus the depth), a
/// supremum of affine functions, and `t ↦ a + t·(b − a)` is affine. (2) `f`
/// is `L`-Lipschitz with `L = |b − a|` (a signed distance is 1-Lipschitz).
/// (3) Golden section keeps a bracket `[lo, hi]` with two inner points
/// `x1 < x2`, all four evaluated, and drops `(x2, hi]` when
/// `f(x1) ≤ f(x2)` (else `[lo, x1)`); by convexity the minimiser stays in
/// the bracket. If rounding (each evaluation within `ε` of `f`) made the
/// comparison wrong, `f(x1) ≤ f(x2) + 2ε`, and convexity on `x1 < x2 < t`
/// gives `f(t) ≥ f(x2) − 2ε·(t − x2)/(x2 − x1) ≥ f(x2) − 2ε·1.62` on the
/// dropped part (the golden ratio of the gaps, 1.8 allowing for the
/// rounding of the points while the bracket stays above 10⁻⁶): a dropped
/// part never holds a value below the smallest evaluation less `4.6·ε`.
/// (4) On the final bracket, from its two evaluated ends and (2),
/// `f(t) ≥ min(f(lo), f(hi)) − L·(hi − lo)/2`. So the exact minimum is at
/// least the smallest evaluation less `L·(hi − lo)/2 + 4.6·ε`. The result
/// subtracts the larger of `L·(hi − lo)/2` and the search tolerance, and
/// then the rounding allowance: that covers `ε` up to 8·10⁻⁷ m (points
/// within ~3 m of the cylinder in `f32`). The subtracted amount is the same
/// constant for every segment up to 2 m, so the result moves with the
/// segment as the exact distance does, within the search's own error.
///
/// Cost: at most 33 point distances (two square roots each), deterministic
/// (the same `f32` operations on every target).
pub fn segment_cylinder_signed_distance(a: Vec3, b: Vec3, c: &Cylinder) -> f32 {
    let (r, hh) = (c.radius, c.half_height);
    let la = c.to_local(a);
    let d = c.to_local(b) - la;
    let f = |t: f32| cylinder_point_sd(la + d * t, r, hh);
    let len = d.norm();
    if !(len > 0.0) {
        return f(0.0);
    }
    // The ends and the two inner points, evaluated in one place (one copy
    // of the point distance in the code, which the firmware's flash counts).
    let mut x = [0.0f32, 1.0 - GOLDEN, GOLDEN, 1.0];
    let mut v = [0.0f32; 4];
    for (vi, &xi) in v.iter_mut().zip(x.iter()) {
        *vi = f(xi);
    }
    let mut best = fmin(fmin(v[0], v[1]), fmin(v[2], v[3]));
    // x[0] = lo < x[1] < x[2] < x[3] = hi.
    while len * (x[3] - x[0]) * 0.5 > CYLINDER_SEARCH_TOLERANCE && x[3] - x[0] > 1e-6 {
        let keep_low = v[1] <= v[2];
        let t = if keep_low {
            // Drop (x2, hi]: x2 is the new hi, x1 the new x2.
            x = [x[0], 0.0, x[1], x[2]];
            v = [v[0], 0.0, v[1], v[2]];
            x[3] - GOLDEN * (x[3] - x[0])
        } else {
            // Drop [lo, x1): x1 is the new lo, x2 the new x1.
            x = [x[1], x[2], 0.0, x[3]];
            v = [v[1], v[2], 0.0, v[3]];
            x[0] + GOLDEN * (x[3] - x[0])
        };
        let ft = f(t);
        let k = if keep_low { 1 } else { 2 };
        x[k] = t;
        v[k] = ft;
        best = fmin(best, ft);
    }
    best - fmax(len * (x[3] - x[0]) * 0.5, CYLINDER_SEARCH_TOLERANCE) - CYLINDER_ROUNDING
}

impl Cylinder {
    /// Signed distance of a point: Euclidean distance outside, minus the
    /// distance to the nearest face inside, metres. Exact.
    #[inline]
    pub fn signed_distance_to_point(&self, p: Vec3) -> f32 {
        cylinder_point_sd(self.to_local(p), self.radius, self.half_height)
    }
}

impl Obb {
    /// Signed distance of a point (see [`Aabb::signed_distance_to_point`]).
    #[inline]
    pub fn signed_distance_to_point(&self, p: Vec3) -> f32 {
        self.local_box().signed_distance_to_point(self.to_local(p))
    }
}

impl Aabb {
    /// Signed distance of a point: Euclidean distance outside, minus the
    /// distance to the nearest face inside, metres.
    #[inline]
    pub fn signed_distance_to_point(&self, p: Vec3) -> f32 {
        if self.contains(p) {
            -depth(self, p)
        } else {
            crate::math::sqrt(point_aabb_distance_squared(p, self))
        }
    }
}

/// Depth of a point inside a box: its distance to the nearest face
/// (negative when the point is outside on some axis).
#[inline]
fn depth(b: &Aabb, p: Vec3) -> f32 {
    let dx = fmin(p.x - b.min.x, b.max.x - p.x);
    let dy = fmin(p.y - b.min.y, b.max.y - p.y);
    let dz = fmin(p.z - b.min.z, b.max.z - p.z);
    fmin(fmin(dx, dy), dz)
}

impl Capsule {
    /// Signed distance to a box, metres: the distance from the axis segment
    /// to the box minus the radius; where the segment enters the box, minus
    /// the deepest depth the segment reaches inside, minus the radius.
    pub fn signed_distance_to_aabb(&self, b: &Aabb) -> f32 {
        segment_aabb_signed_distance(self.a, self.b, b) - self.radius
    }

    /// Signed distance to an oriented box, metres (as [`Capsule::signed_distance_to_aabb`]).
    pub fn signed_distance_to_obb(&self, b: &Obb) -> f32 {
        segment_obb_signed_distance(self.a, self.b, b) - self.radius
    }

    /// Signed distance to a solid cylinder, metres (as
    /// [`segment_cylinder_signed_distance`]: never above the exact value,
    /// at most ~5·10⁻⁶ m below it), minus the radius.
    pub fn signed_distance_to_cylinder(&self, c: &Cylinder) -> f32 {
        segment_cylinder_signed_distance(self.a, self.b, c) - self.radius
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
    use proptest::prelude::*;

    const N: usize = 400;

    fn v(a: [f32; 3]) -> Vec3 {
        Vec3::from_array(a)
    }

    fn coord() -> impl Strategy<Value = f32> {
        -1.0f32..1.0
    }

    fn point() -> impl Strategy<Value = [f32; 3]> {
        [coord(), coord(), coord()]
    }

    fn aabb() -> impl Strategy<Value = Aabb> {
        (point(), [0.0f32..0.8, 0.0f32..0.8, 0.0f32..0.8]).prop_map(|(c, e)| {
            let c = v(c);
            let e = v(e);
            Aabb::new(c - e * 0.5, c + e * 0.5)
        })
    }

    /// Brute-force segment–segment distance over an (N+1)² grid of parameters.
    fn brute_seg_seg(p1: Vec3, q1: Vec3, p2: Vec3, q2: Vec3) -> f32 {
        let mut best = f32::INFINITY;
        for i in 0..=N {
            let x = p1 + (q1 - p1) * (i as f32 / N as f32);
            for j in 0..=N {
                let y = p2 + (q2 - p2) * (j as f32 / N as f32);
                best = best.min((x - y).norm());
            }
        }
        best
    }

    fn signed_point_box(p: Vec3, bx: &Aabb) -> f32 {
        bx.signed_distance_to_point(p)
    }

    /// Brute-force (signed) segment–box distance over N·20+1 samples.
    fn brute_seg_box(a: Vec3, b: Vec3, bx: &Aabb, signed: bool) -> f32 {
        let m = N * 20;
        let mut best = f32::INFINITY;
        for i in 0..=m {
            let p = a + (b - a) * (i as f32 / m as f32);
            let dist = if signed {
                signed_point_box(p, bx)
            } else {
                point_aabb_distance_squared(p, bx).sqrt()
            };
            best = best.min(dist);
        }
        best
    }

    /// `exact` is never above a sample (it is a minimum) and a sample grid
    /// with spacing h misses the minimum by at most the Lipschitz bound h/2
    /// per segment; 2e-5 m absorbs f32 rounding.
    fn check(exact: f32, brute: f32, slack: f32) {
        assert!(
            exact <= brute + 2e-5,
            "exact {exact} above brute force {brute}"
        );
        assert!(
            brute - exact <= slack + 2e-5,
            "exact {exact} below brute force {brute} by more than {slack}"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        #[test]
        fn seg_seg_matches_brute_force(p1 in point(), q1 in point(), p2 in point(), q2 in point()) {
            let (p1, q1, p2, q2) = (v(p1), v(q1), v(p2), v(q2));
            let exact = segment_segment_distance(p1, q1, p2, q2);
            let slack = ((q1 - p1).norm() + (q2 - p2).norm()) / (2 * N) as f32;
            check(exact, brute_seg_seg(p1, q1, p2, q2), slack);
            // Symmetric in the two segments and in their directions.
            prop_assert!((exact - segment_segment_distance(q2, p2, p1, q1)).abs() < 1e-5);
        }

        /// Segment–oriented-box signed distance against brute force: the
        /// segment sampled densely, each sample's signed distance computed
        /// through nalgebra's rotation (Rᵀ(p − c), not `Obb::to_local`).
        #[test]
        fn seg_obb_matches_brute_force(a in point(), b in point(), c in point(), e in [0.0f32..0.8, 0.0f32..0.8, 0.0f32..0.8], axis in point(), angle in -3.2f32..3.2) {
            let (a, b, c, e) = (v(a), v(b), v(c), v(e));
            let ax = nalgebra::Vector3::new(axis[0], axis[1], axis[2] + 1e-3);
            let rot = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(ax), angle);
            let m = rot.matrix();
            let rows = [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]);
            let obb = Obb::new(c, e, &rows);
            let exact = segment_obb_signed_distance(a, b, &obb);
            let local = Aabb::new(e * -0.5, e * 0.5);
            let n = N * 20;
            let mut brute = f32::INFINITY;
            for i in 0..=n {
                let p = a + (b - a) * (i as f32 / n as f32);
                let d = nalgebra::Vector3::from(p - c);
                let l: Vec3 = (rot.inverse() * d).into();
                brute = brute.min(signed_point_box(l, &local));
            }
            check(exact, brute, (b - a).norm() / (2 * n) as f32 + 1e-5);
            // The bounding box holds every corner, and the centre is inside.
            let bb = obb.bounding_aabb();
            for p in obb.corners() {
                prop_assert!(bb.contains(p));
            }
            prop_assert!(obb.signed_distance_to_point(c) <= 0.0);
        }

        #[test]
        fn seg_seg_parallel_and_degenerate(p1 in point(), dir in point(), off in point(), s0 in -1.5f32..1.5, s1 in -1.5f32..1.5, degenerate in 0u8..3) {
            let (p1, dir, off) = (v(p1), v(dir), v(off));
            let q1 = p1 + dir;
            // A segment parallel to the first (same or opposite direction), or a point.
            let (p2, q2) = match degenerate {
                0 => (p1 + off + dir * s0, p1 + off + dir * s1),
                1 => (p1 + off, p1 + off),
                _ => (p1, p1),
            };
            let exact = segment_segment_distance(p1, q1, p2, q2);
            let slack = ((q1 - p1).norm() + (q2 - p2).norm()) / (2 * N) as f32;
            check(exact, brute_seg_seg(p1, q1, p2, q2), slack);
        }

        #[test]
        fn seg_box_matches_brute_force(a in point(), b in point(), bx in aabb(), degenerate in proptest::bool::weighted(0.1)) {
            let (a, b) = (v(a), if degenerate { v(a) } else { v(b) });
            let slack = (b - a).norm() / (2 * N * 20) as f32;
            check(segment_aabb_distance(a, b, &bx), brute_seg_box(a, b, &bx, false), slack);
            check(segment_aabb_signed_distance(a, b, &bx), brute_seg_box(a, b, &bx, true), slack);
        }

        #[test]
        fn seg_box_axis_aligned(a in point(), len in -1.0f32..1.0, axis in 0usize..3, bx in aabb()) {
            // Segments parallel to a box axis exercise the d_k == 0 paths.
            let a = v(a);
            let mut e = [0.0f32; 3];
            e[axis] = len;
            let b = a + v(e);
            let slack = (b - a).norm() / (2 * N * 20) as f32;
            check(segment_aabb_distance(a, b, &bx), brute_seg_box(a, b, &bx, false), slack);
            check(segment_aabb_signed_distance(a, b, &bx), brute_seg_box(a, b, &bx, true), slack);
        }
    }

    /// A random rotation (axis–angle through nalgebra), row-major.
    fn rotation(axis: [f32; 3], angle: f32) -> (nalgebra::Rotation3<f32>, [[f32; 3]; 3]) {
        let ax = nalgebra::Vector3::new(axis[0], axis[1], axis[2] + 1e-3);
        let rot = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(ax), angle);
        let m = rot.matrix();
        (rot, [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]))
    }

    /// A point's signed distance to the cylinder of radius `r` and half
    /// height `hh` about the z axis, in `f64`, by the closest point of the
    /// solid (clamped radially and axially) outside and the nearest face
    /// inside: written apart from `cylinder_point_sd`.
    fn cylinder_sd_f64(p: [f64; 3], r: f64, hh: f64) -> f64 {
        let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
        let inside = rho <= r && p[2].abs() <= hh;
        if inside {
            return -(r - rho).min(hh - p[2].abs());
        }
        let cr = rho.min(r);
        let cz = p[2].clamp(-hh, hh);
        ((rho - cr).powi(2) + (p[2] - cz).powi(2)).sqrt()
    }

    /// The segment's minimum signed distance to the cylinder in `f64`,
    /// within 10⁻¹⁰ m: dense samples, then ternary search on the convex
    /// function around the best (the reference for the `f32` search).
    fn cylinder_reference(a: [f64; 3], b: [f64; 3], r: f64, hh: f64) -> f64 {
        let f = |t: f64| cylinder_sd_f64([0, 1, 2].map(|k| a[k] + t * (b[k] - a[k])), r, hh);
        let n = 4000;
        let mut best = (f64::INFINITY, 0usize);
        for i in 0..=n {
            let v = f(i as f64 / n as f64);
            if v < best.0 {
                best = (v, i);
            }
        }
        let (mut lo, mut hi) = (
            (best.1.saturating_sub(1)) as f64 / n as f64,
            ((best.1 + 1).min(n)) as f64 / n as f64,
        );
        for _ in 0..200 {
            let m1 = lo + (hi - lo) / 3.0;
            let m2 = hi - (hi - lo) / 3.0;
            if f(m1) <= f(m2) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        best.0.min(f(0.5 * (lo + hi)))
    }

    fn cylinder() -> impl Strategy<Value = (Vec3, f32, f32, [f32; 3], f32)> {
        (point(), 0.0f32..0.8, 0.0f32..0.4, point(), -3.2f32..3.2)
            .prop_map(|(c, h, r, axis, angle)| (v(c), h, r, axis, angle))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Segment–cylinder against brute force: the segment sampled
        /// densely, each sample's signed distance from the local point
        /// nalgebra gives (Rᵀ(p − c), not `Cylinder::to_local`) by an
        /// independent formula; and against the `f64` reference minimum:
        /// never above it, at most the documented allowance below.
        #[test]
        fn seg_cylinder_matches_brute_force(a in point(), b in point(), cyl in cylinder(), degenerate in proptest::bool::weighted(0.05)) {
            let (c, h, r, axis, angle) = cyl;
            let (a, b) = (v(a), if degenerate { v(a) } else { v(b) });
            let (rot, rows) = rotation(axis, angle);
            let cy = Cylinder::new(c, h, r, &rows);
            let got = segment_cylinder_signed_distance(a, b, &cy);
            let local = |p: Vec3| -> [f64; 3] {
                let l = rot.inverse() * nalgebra::Vector3::from(p - c);
                [l.x as f64, l.y as f64, l.z as f64]
            };
            let n = N * 20;
            let mut brute = f64::INFINITY;
            for i in 0..=n {
                let p = a + (b - a) * (i as f32 / n as f32);
                brute = brute.min(cylinder_sd_f64(local(p), r as f64, 0.5 * h as f64));
            }
            check(got, brute as f32, (b - a).norm() / (2 * n) as f32 + 6e-6);
            let exact = cylinder_reference(local(a), local(b), r as f64, 0.5 * h as f64) as f32;
            // Never above (beyond the f32 rounding of the local frame) ...
            prop_assert!(got <= exact + 1e-6, "{} above the exact {}", got, exact);
            // ... and within the allowance below.
            let allowance = CYLINDER_SEARCH_TOLERANCE + CYLINDER_ROUNDING + 1e-6;
            prop_assert!(exact - got <= allowance, "{} below the exact {} by more than {}", got, exact, allowance);
            // The point distance is exact, and the bounding box holds the solid.
            let pt = cy.signed_distance_to_point(a);
            prop_assert!((pt as f64 - cylinder_sd_f64(local(a), r as f64, 0.5 * h as f64)).abs() < 2e-6);
            let bb = cy.bounding_aabb();
            for k in 0..64 {
                // Points of the two rims and the axis ends, world frame.
                let th = k as f32 * core::f32::consts::TAU / 64.0;
                let z = if k % 2 == 0 { 0.5 * h } else { -0.5 * h };
                let p = nalgebra::Vector3::new(r * th.cos(), r * th.sin(), z);
                let w: Vec3 = (rot * p).into();
                let w = w + c;
                let grown = Aabb::new(bb.min - Vec3::new(1e-6, 1e-6, 1e-6), bb.max + Vec3::new(1e-6, 1e-6, 1e-6));
                prop_assert!(grown.contains(w), "rim point {:?} outside {:?}", w, bb);
            }
        }

        /// Segments along and across the axis, and through the rims, where
        /// the closest feature changes: the same checks, tighter samples.
        #[test]
        fn seg_cylinder_special_directions(z0 in -0.6f32..0.6, z1 in -0.6f32..0.6, x0 in -0.5f32..0.5, y0 in -0.5f32..0.5, kind in 0u8..3, h in 0.0f32..0.6, r in 0.0f32..0.3) {
            let cy = Cylinder::new(Vec3::ZERO, h, r, &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
            let (a, b) = match kind {
                // Parallel to the axis.
                0 => (v([x0, y0, z0]), v([x0, y0, z1])),
                // Across it at a fixed height.
                1 => (v([x0, y0, z0]), v([-x0, y0 + 0.3, z0])),
                // From a cap's plane out past the rim.
                _ => (v([0.0, 0.0, 0.5 * h]), v([x0 * 2.0, y0 * 2.0, 0.5 * h + z1])),
            };
            let got = segment_cylinder_signed_distance(a, b, &cy);
            let exact = cylinder_reference(
                [a.x as f64, a.y as f64, a.z as f64],
                [b.x as f64, b.y as f64, b.z as f64],
                r as f64,
                0.5 * h as f64,
            ) as f32;
            prop_assert!(got <= exact + 1e-6, "{} above the exact {}", got, exact);
            prop_assert!(exact - got <= CYLINDER_SEARCH_TOLERANCE + CYLINDER_ROUNDING + 1e-6, "{} vs {}", got, exact);
        }
    }

    #[test]
    fn cylinder_known_values() {
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        // A can 0.14 m tall, 0.03 m in radius, standing at the origin.
        let can = Cylinder::new(Vec3::ZERO, 0.14, 0.03, &id);
        let tol = CYLINDER_SEARCH_TOLERANCE + CYLINDER_ROUNDING + 1e-6;
        let near = |got: f32, want: f32| got <= want + 1e-7 && want - got <= tol;
        // Beside it, parallel to the axis: 0.07 from the side.
        assert!(near(
            segment_cylinder_signed_distance(v([0.1, 0.0, -0.3]), v([0.1, 0.0, 0.3]), &can),
            0.07
        ));
        // Above it, level: 0.05 above the cap.
        assert!(near(
            segment_cylinder_signed_distance(v([-1.0, 0.01, 0.12]), v([1.0, 0.01, 0.12]), &can),
            0.05
        ));
        // Past the rim, diagonally: the distance to the rim circle.
        let d = segment_cylinder_signed_distance(v([0.06, -1.0, 0.1]), v([0.06, 1.0, 0.1]), &can);
        assert!(near(d, (0.03f32 * 0.03 + 0.03 * 0.03).sqrt()), "{d}");
        // Through the middle along the axis: the deepest point is 0.03 in.
        assert!(near(
            segment_cylinder_signed_distance(v([0.0, 0.0, -1.0]), v([0.0, 0.0, 1.0]), &can),
            -0.03
        ));
        // Through it across, at the centre's height: 0.03 deep at the axis.
        assert!(near(
            segment_cylinder_signed_distance(v([-1.0, 0.0, 0.0]), v([1.0, 0.0, 0.0]), &can),
            -0.03
        ));
        // A point is exact: on the rim, 0.
        assert_eq!(can.signed_distance_to_point(v([0.03, 0.0, 0.07])), 0.0);
        assert_eq!(
            segment_cylinder_signed_distance(v([0.0, 0.0, 1.07]), v([0.0, 0.0, 1.07]), &can),
            can.signed_distance_to_point(v([0.0, 0.0, 1.07]))
        );
        // Lying along x (axis = the frame's z turned onto x).
        let lying = Cylinder::new(
            Vec3::ZERO,
            1.0,
            0.1,
            &[[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]],
        );
        assert!(near(
            lying.signed_distance_to_point(v([0.0, 0.0, 0.5])),
            0.4
        ));
        assert!(near(
            lying.signed_distance_to_point(v([0.8, 0.0, 0.0])),
            0.3
        ));
        let bb = lying.bounding_aabb();
        assert!(
            (bb.max.x - 0.5).abs() < 1e-6
                && (bb.max.y - 0.1).abs() < 1e-6
                && (bb.max.z - 0.1).abs() < 1e-6
        );
    }

    #[test]
    fn known_values() {
        let bx = Aabb::new(v([0.0, 0.0, 0.0]), v([1.0, 1.0, 1.0]));
        // Diagonal through the centre: the deepest point is the centre, 0.5 deep.
        assert!(
            (segment_aabb_signed_distance(v([-1.0, -1.0, -1.0]), v([2.0, 2.0, 2.0]), &bx) + 0.5)
                .abs()
                < 1e-6
        );
        // Ending inside at depth 0.2.
        assert!(
            (segment_aabb_signed_distance(v([0.5, 0.5, 3.0]), v([0.5, 0.5, 0.8]), &bx) + 0.2).abs()
                < 1e-6
        );
        // Grazing a face is distance 0, not negative.
        assert_eq!(
            segment_aabb_signed_distance(v([-1.0, 0.5, 1.0]), v([2.0, 0.5, 1.0]), &bx),
            0.0
        );
        // Past an edge: closest to the edge x = 1, y = 1.
        let d = segment_aabb_distance(v([2.0, 2.0, -5.0]), v([2.0, 2.0, 5.0]), &bx);
        assert!((d - core::f32::consts::SQRT_2).abs() < 1e-6);
        // Crossing segments.
        let d = segment_segment_distance(
            v([-1.0, 0.0, 0.0]),
            v([1.0, 0.0, 0.0]),
            v([0.0, -1.0, 0.3]),
            v([0.0, 1.0, 0.3]),
        );
        assert!((d - 0.3).abs() < 1e-6);
        // Collinear, disjoint.
        let d = segment_segment_distance(
            v([0.0, 0.0, 0.0]),
            v([1.0, 0.0, 0.0]),
            v([1.5, 0.0, 0.0]),
            v([3.0, 0.0, 0.0]),
        );
        assert!((d - 0.5).abs() < 1e-6);
        // Two points.
        let d = segment_segment_distance(
            v([0.0; 3]),
            v([0.0; 3]),
            v([0.0, 3.0, 4.0]),
            v([0.0, 3.0, 4.0]),
        );
        assert!((d - 5.0).abs() < 1e-6);
    }

    #[test]
    fn shape_queries() {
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
