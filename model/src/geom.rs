//! f64 geometry the fit needs: capsules, distances, volumes.

use nalgebra::{Point3, Vector3};

use crate::mesh::Triangle;

/// A capsule: the points within `radius` of the segment `p`–`q`, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capsule {
    /// One end of the segment.
    pub p: Point3<f64>,
    /// The other end.
    pub q: Point3<f64>,
    /// Radius.
    pub radius: f64,
}

impl Capsule {
    /// Distance from `x` to the segment.
    pub fn axis_distance(&self, x: &Point3<f64>) -> f64 {
        point_segment_distance(x, &self.p, &self.q)
    }

    /// Signed distance from `x` to the capsule's surface (negative inside).
    pub fn signed_distance(&self, x: &Point3<f64>) -> f64 {
        self.axis_distance(x) - self.radius
    }

    /// Volume, m³: `π r² L + 4/3 π r³`.
    pub fn volume(&self) -> f64 {
        capsule_volume(self.radius, (self.q - self.p).norm())
    }
}

/// `π r² L + 4/3 π r³`.
pub fn capsule_volume(r: f64, len: f64) -> f64 {
    std::f64::consts::PI * r * r * (len + 4.0 / 3.0 * r)
}

/// Distance from `x` to the segment `a`–`b`.
pub fn point_segment_distance(x: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let t = if l2 > 0.0 {
        ((x - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (x - (a + ab * t)).norm()
}

/// Distance between the segments `p1`–`q1` and `p2`–`q2` (Ericson,
/// Real-Time Collision Detection, 5.1.9).
pub fn segment_segment_distance(
    p1: &Point3<f64>,
    q1: &Point3<f64>,
    p2: &Point3<f64>,
    q2: &Point3<f64>,
) -> f64 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    let eps = 1e-18;
    let (s, t);
    if a <= eps && e <= eps {
        return r.norm();
    }
    if a <= eps {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= eps {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > eps {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

/// Volume of a closed, outward-wound triangle mesh (divergence theorem).
pub fn closed_mesh_volume(tris: impl Iterator<Item = Triangle>) -> f64 {
    tris.map(|t| t[0].coords.dot(&t[1].coords.cross(&t[2].coords)) / 6.0)
        .sum::<f64>()
        .abs()
}

/// Whether `x` lies inside the convex polyhedron whose faces are `tris`
/// (any winding), within `eps`: on the inner side of every face plane,
/// taking "inner" as the side of the polyhedron's centroid.
pub fn point_in_convex(tris: &[Triangle], x: &Point3<f64>, eps: f64) -> bool {
    let n = (tris.len() * 3) as f64;
    let c: Vector3<f64> = tris
        .iter()
        .flat_map(|t| t.iter())
        .map(|v| v.coords)
        .sum::<Vector3<f64>>()
        / n;
    tris.iter().all(|t| {
        let nrm = (t[1] - t[0]).cross(&(t[2] - t[0]));
        if nrm.norm() == 0.0 {
            return true;
        }
        let side_c = nrm.dot(&(c - t[0].coords));
        let side_x = nrm.dot(&(x - t[0]));
        side_x * side_c.signum() >= -eps * nrm.norm()
    })
}

/// Longest edge of a triangle.
pub fn longest_edge(t: &Triangle) -> f64 {
    (t[1] - t[0])
        .norm()
        .max((t[2] - t[1]).norm())
        .max((t[0] - t[2]).norm())
}

/// Splits triangles (at edge midpoints, four ways) until no edge is longer
/// than `h`. The pieces cover the triangle exactly.
pub fn subdivide(tris: &[Triangle], h: f64, out: &mut Vec<Triangle>) {
    let mut stack: Vec<Triangle> = tris.to_vec();
    while let Some(t) = stack.pop() {
        if longest_edge(&t) <= h {
            out.push(t);
            continue;
        }
        let m = |a: &Point3<f64>, b: &Point3<f64>| Point3::from((a.coords + b.coords) / 2.0);
        let (m01, m12, m20) = (m(&t[0], &t[1]), m(&t[1], &t[2]), m(&t[2], &t[0]));
        stack.push([t[0], m01, m20]);
        stack.push([m01, t[1], m12]);
        stack.push([m20, m12, t[2]]);
        stack.push([m01, m12, m20]);
    }
}

/// Points on a triangle no farther than `spacing` apart (a barycentric
/// grid), vertices included; at most `cap` points (the spacing grows).
pub fn sample_triangle(t: &Triangle, spacing: f64, cap: usize, out: &mut Vec<Point3<f64>>) {
    let mut n = (longest_edge(t) / spacing).ceil().max(1.0) as usize;
    while (n + 1) * (n + 2) / 2 > cap && n > 1 {
        n -= 1;
    }
    for i in 0..=n {
        for j in 0..=n - i {
            let (a, b) = (i as f64 / n as f64, j as f64 / n as f64);
            let c = 1.0 - a - b;
            out.push(Point3::from(
                t[0].coords * a + t[1].coords * b + t[2].coords * c,
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_distances() {
        let p = Point3::new;
        assert!(
            (point_segment_distance(&p(0.5, 1.0, 0.0), &p(0.0, 0.0, 0.0), &p(1.0, 0.0, 0.0)) - 1.0)
                .abs()
                < 1e-15
        );
        assert!(
            (point_segment_distance(&p(2.0, 0.0, 0.0), &p(0.0, 0.0, 0.0), &p(1.0, 0.0, 0.0)) - 1.0)
                .abs()
                < 1e-15
        );
        let d = segment_segment_distance(
            &p(0.0, 0.0, 0.0),
            &p(1.0, 0.0, 0.0),
            &p(0.5, -1.0, 2.0),
            &p(0.5, 1.0, 2.0),
        );
        assert!((d - 2.0).abs() < 1e-15);
        let d = segment_segment_distance(
            &p(0.0, 0.0, 0.0),
            &p(1.0, 0.0, 0.0),
            &p(2.0, 0.0, 0.0),
            &p(3.0, 0.0, 0.0),
        );
        assert!((d - 1.0).abs() < 1e-15);
    }

    #[test]
    fn subdivision_and_samples_stay_on_the_triangle() {
        let t = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 2.0, 0.0),
        ];
        let mut out = Vec::new();
        subdivide(&[t], 0.3, &mut out);
        assert!(out.iter().all(|s| longest_edge(s) <= 0.3));
        let area = |t: &Triangle| (t[1] - t[0]).cross(&(t[2] - t[0])).norm() / 2.0;
        let total: f64 = out.iter().map(area).sum();
        assert!((total - 1.0).abs() < 1e-12);
        let mut pts = Vec::new();
        sample_triangle(&t, 0.1, 10_000, &mut pts);
        assert!(
            pts.len() > 200
                && pts
                    .iter()
                    .all(|q| q.x >= -1e-15 && q.y >= -1e-15 && q.x + q.y / 2.0 <= 1.0 + 1e-12)
        );
    }
}
