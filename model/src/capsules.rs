//! Capsule fitting: a few capsules per link whose union encloses the link's
//! collision geometry.
//!
//! # The guarantee
//! Each link's triangles (subdivided so no edge is longer than a fraction of
//! the link) are split into groups, and every group gets one capsule that
//! holds all vertices of all its triangles. A capsule is convex, so it then
//! holds each of those triangles whole: the union encloses every point of
//! the geometry, not only samples of it. The stored values are rounded
//! outward: endpoints to a 0.1 mm grid first, then the radius recomputed
//! from every vertex against the endpoints as f32 will hold them, rounded
//! up to 0.1 mm and raised until the f32 radius is no smaller. The report
//! measures the result on the original triangles anyway ([`outside`]).
//!
//! # The fit
//! One capsule for a point set: over candidate axis directions (the point
//! set's principal axes and a spread of directions, then a local search
//! around the best), the axis through the centre of the smallest circle
//! holding the points' projections, and the radius that minimises
//! `π r² L + 4/3 π r³` given that every point must be within it (the
//! segment's ends follow from the radius). Points are the group's convex
//! hull vertices (a capsule holds a set iff it holds its hull).
//!
//! Splits: a group may be cut in two by a plane across one of its
//! principal axes (at a few positions), triangles going to the side of
//! their centroid. Splits are taken greedily across all the links of one
//! budget (the arm, the tool), largest volume saved first (relative to the
//! link's hull volume), while the saving is at least `min_gain` and the
//! budget lasts; then each link's groups are refined by reassigning every
//! triangle to the capsule that holds it with the least growth.

use nalgebra::{Point3, Vector3};

use crate::geom::{Capsule, capsule_volume, subdivide};
use crate::mesh::Triangle;

/// Storage grid of capsule endpoints and radii, m (0.1 mm).
pub const GRID: f64 = 1e-4;

/// A capsule as stored: decimal values on [`GRID`] whose f32 conversions
/// still enclose the group.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stored {
    /// Endpoint, m (a multiple of the grid, as f64 from `k / 10000`).
    pub p: [f64; 3],
    /// Endpoint, m.
    pub q: [f64; 3],
    /// Radius, m.
    pub radius: f64,
}

impl Stored {
    /// The capsule as core will hold it: every value through f32.
    pub fn as_f32(&self) -> Capsule {
        let f =
            |v: [f64; 3]| Point3::new(v[0] as f32 as f64, v[1] as f32 as f64, v[2] as f32 as f64);
        Capsule {
            p: f(self.p),
            q: f(self.q),
            radius: self.radius as f32 as f64,
        }
    }
}

/// Rounds a capsule fitted in f64 to the grid, outward, for `points` (the
/// group's vertices).
pub fn store(c: &Capsule, points: &[Point3<f64>]) -> Stored {
    let grid = |x: f64| (x / GRID).round() / (1.0 / GRID);
    let p = [grid(c.p.x), grid(c.p.y), grid(c.p.z)];
    let q = [grid(c.q.x), grid(c.q.y), grid(c.q.z)];
    let mut s = Stored { p, q, radius: 0.0 };
    let f = s.as_f32();
    let need = points
        .iter()
        .map(|x| f.axis_distance(x))
        .fold(0.0f64, f64::max);
    let mut k = (need / GRID - 1e-9).ceil().max(1.0);
    loop {
        s.radius = k / (1.0 / GRID);
        if (s.radius as f32 as f64) >= need {
            return s;
        }
        k += 1.0;
    }
}

fn basis(d: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let a = if d.x.abs() < 0.6 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = d.cross(&a).normalize();
    let e2 = d.cross(&e1);
    (e1, e2)
}

/// The smallest circle holding 2-D points (Welzl, iterative, in a fixed
/// order of the input: deterministic).
fn min_circle(pts: &[[f64; 2]]) -> ([f64; 2], f64) {
    let d2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
    let inside = |c: [f64; 2], r2: f64, p: [f64; 2]| d2(c, p) <= r2 * (1.0 + 1e-12) + 1e-24;
    let two =
        |a: [f64; 2], b: [f64; 2]| ([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0], d2(a, b) / 4.0);
    let three = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        let (bx, by) = (b[0] - a[0], b[1] - a[1]);
        let (cx, cy) = (c[0] - a[0], c[1] - a[1]);
        let den = 2.0 * (bx * cy - by * cx);
        if den.abs() < 1e-30 {
            // Collinear: the circle on the farthest pair.
            let cand = [two(a, b), two(a, c), two(b, c)];
            return cand
                .into_iter()
                .fold(cand[0], |m, x| if x.1 > m.1 { x } else { m });
        }
        let ux = (cy * (bx * bx + by * by) - by * (cx * cx + cy * cy)) / den;
        let uy = (bx * (cx * cx + cy * cy) - cx * (bx * bx + by * by)) / den;
        ([a[0] + ux, a[1] + uy], ux * ux + uy * uy)
    };
    if pts.is_empty() {
        return ([0.0; 2], 0.0);
    }
    let (mut c, mut r2) = (pts[0], 0.0);
    for i in 1..pts.len() {
        if inside(c, r2, pts[i]) {
            continue;
        }
        (c, r2) = (pts[i], 0.0);
        for j in 0..i {
            if inside(c, r2, pts[j]) {
                continue;
            }
            (c, r2) = two(pts[i], pts[j]);
            for k in 0..j {
                if !inside(c, r2, pts[k]) {
                    (c, r2) = three(pts[i], pts[j], pts[k]);
                }
            }
        }
    }
    let r = pts.iter().map(|&p| d2(c, p)).fold(0.0, f64::max).sqrt();
    (c, r)
}

/// The best capsule with axis direction `d`: (volume, capsule).
fn along(points: &[Point3<f64>], d: &Vector3<f64>) -> (f64, Capsule) {
    let (e1, e2) = basis(d);
    let uv: Vec<[f64; 2]> = points
        .iter()
        .map(|p| [p.coords.dot(&e1), p.coords.dot(&e2)])
        .collect();
    let t: Vec<f64> = points.iter().map(|p| p.coords.dot(d)).collect();
    let (c, r0) = min_circle(&uv);
    let rho2: Vec<f64> = uv
        .iter()
        .map(|p| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2))
        .collect();
    let (tmin, tmax) = t
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let ends = |r: f64| -> (f64, f64) {
        let mut hi = f64::NEG_INFINITY;
        let mut lo = f64::INFINITY;
        for (ti, &p2) in t.iter().zip(&rho2) {
            let s = (r * r - p2).max(0.0).sqrt();
            hi = hi.max(ti - s);
            lo = lo.min(ti + s);
        }
        (lo, hi)
    };
    let vol = |r: f64| -> f64 {
        let (lo, hi) = ends(r);
        capsule_volume(r, (hi - lo).max(0.0))
    };
    let rmax = (r0 * r0 + ((tmax - tmin) / 2.0).powi(2)).sqrt();
    // Coarse scan, then golden section around the best.
    let n = 16;
    let mut best = (vol(r0), r0);
    for k in 1..=n {
        let r = r0 + (rmax - r0) * k as f64 / n as f64;
        let v = vol(r);
        if v < best.0 {
            best = (v, r);
        }
    }
    let step = (rmax - r0) / n as f64;
    let (mut a, mut b) = ((best.1 - step).max(r0), (best.1 + step).min(rmax));
    let g = 0.618_033_988_749_894_9;
    for _ in 0..30 {
        let (x1, x2) = (b - g * (b - a), a + g * (b - a));
        if vol(x1) < vol(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let r = if vol((a + b) / 2.0) < best.0 {
        (a + b) / 2.0
    } else {
        best.1
    };
    let (lo, hi) = ends(r);
    let (lo, hi) = if hi < lo {
        ((lo + hi) / 2.0, (lo + hi) / 2.0)
    } else {
        (lo, hi)
    };
    let center = e1 * c[0] + e2 * c[1];
    let cap = Capsule {
        p: Point3::from(center + d * lo),
        q: Point3::from(center + d * hi),
        radius: r,
    };
    (capsule_volume(r, hi - lo), cap)
}

/// Principal axes of a point set, largest spread first.
fn principal_axes(points: &[Point3<f64>]) -> [Vector3<f64>; 3] {
    let n = points.len().max(1) as f64;
    let mean: Vector3<f64> = points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
    let mut cov = nalgebra::Matrix3::zeros();
    for p in points {
        let v = p.coords - mean;
        cov += v * v.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov / n);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    idx.map(|i| {
        let v: Vector3<f64> = eig.eigenvectors.column(i).into();
        if v.norm() > 0.0 {
            v.normalize()
        } else {
            Vector3::z()
        }
    })
}

/// Directions spread over a hemisphere (a Fibonacci lattice).
fn spread(n: usize) -> Vec<Vector3<f64>> {
    let ga = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|k| {
            let z = 1.0 - (k as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let a = ga * k as f64;
            Vector3::new(r * a.cos(), r * a.sin(), z)
        })
        .collect()
}

/// How thoroughly [`fit_one`] searches.
#[derive(Clone, Copy, Debug)]
pub enum Effort {
    /// For comparing split candidates.
    Quick,
    /// For the capsules kept.
    Full,
}

/// Most points the direction search looks at; the chosen direction is then
/// fitted to all of them.
const SEARCH_POINTS: usize = 400;

/// The smallest-volume capsule this search finds that holds `points`.
pub fn fit_one(points: &[Point3<f64>], effort: Effort) -> Capsule {
    let (n_spread, n_best, steps) = match effort {
        Effort::Quick => (12, 1, 6),
        Effort::Full => (48, 3, 14),
    };
    // A spread-out subset for the search (hull points come in no order
    // that would bias a stride).
    let sub: Vec<Point3<f64>> = if points.len() > SEARCH_POINTS {
        (0..SEARCH_POINTS)
            .map(|i| points[i * points.len() / SEARCH_POINTS])
            .collect()
    } else {
        points.to_vec()
    };
    let mut cands: Vec<(f64, Vector3<f64>)> = principal_axes(&sub)
        .into_iter()
        .chain(spread(n_spread))
        .map(|d| (along(&sub, &d).0, d))
        .collect();
    cands.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best: Option<(f64, Capsule)> = None;
    for &(_, d0) in cands.iter().take(n_best) {
        let mut d = d0;
        let mut v = along(&sub, &d).0;
        let mut h = 0.2;
        for _ in 0..steps {
            let (e1, e2) = basis(&d);
            let mut moved = false;
            for e in [e1, -e1, e2, -e2] {
                let nd = (d + e * h).normalize();
                let nv = along(&sub, &nd).0;
                if nv < v {
                    (d, v, moved) = (nd, nv, true);
                }
            }
            if !moved {
                h /= 2.0;
            }
        }
        let (v, c) = along(points, &d);
        if best.is_none_or(|b| v < b.0) {
            best = Some((v, c));
        }
    }
    best.map(|b| b.1).unwrap_or(Capsule {
        p: Point3::origin(),
        q: Point3::origin(),
        radius: 0.0,
    })
}

/// The convex hull's vertices of `points` (all points when the hull is
/// degenerate: flat or fewer than four points).
pub fn hull_points(points: &[Point3<f64>]) -> Vec<Point3<f64>> {
    use parry3d_f64::math::Vector;
    let v: Vec<Vector> = points.iter().map(|p| Vector::new(p.x, p.y, p.z)).collect();
    match parry3d_f64::transformation::try_convex_hull(&v) {
        Ok((verts, _)) if verts.len() >= 4 => {
            verts.iter().map(|p| Point3::new(p.x, p.y, p.z)).collect()
        }
        _ => points.to_vec(),
    }
}

/// Volume of the convex hull of `points`, m³ (0 when flat).
pub fn hull_volume(points: &[Point3<f64>]) -> f64 {
    use parry3d_f64::math::Vector;
    let v: Vec<Vector> = points.iter().map(|p| Vector::new(p.x, p.y, p.z)).collect();
    match parry3d_f64::transformation::try_convex_hull(&v) {
        Ok((verts, idx)) => crate::geom::closed_mesh_volume(idx.iter().map(|t| {
            t.map(|i| {
                let p = verts[i as usize];
                Point3::new(p.x, p.y, p.z)
            })
        })),
        Err(_) => 0.0,
    }
}

/// The union volume of capsules by quasi-Monte Carlo (Halton, bases 2, 3, 5) in their bounding box.
pub fn union_volume(caps: &[Capsule], n: usize) -> f64 {
    if caps.is_empty() {
        return 0.0;
    }
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for c in caps {
        for e in [c.p, c.q] {
            lo = lo.inf(&(e.coords - Vector3::repeat(c.radius)));
            hi = hi.sup(&(e.coords + Vector3::repeat(c.radius)));
        }
    }
    let halton = |mut i: usize, b: usize| {
        let (mut f, mut r) = (1.0, 0.0);
        while i > 0 {
            f /= b as f64;
            r += f * (i % b) as f64;
            i /= b;
        }
        r
    };
    let size = hi - lo;
    let mut inside = 0usize;
    for i in 1..=n {
        let x = Point3::new(
            lo.x + size.x * halton(i, 2),
            lo.y + size.y * halton(i, 3),
            lo.z + size.z * halton(i, 5),
        );
        if caps.iter().any(|c| c.signed_distance(&x) <= 0.0) {
            inside += 1;
        }
    }
    size.x * size.y * size.z * inside as f64 / n as f64
}

/// One group of triangles and its capsule.
#[derive(Clone, Debug)]
struct Group {
    tris: Vec<usize>,
    cap: Capsule,
    volume: f64,
}

fn vertices(tris: &[Triangle], idx: &[usize]) -> Vec<Point3<f64>> {
    idx.iter().flat_map(|&k| tris[k].iter().copied()).collect()
}

fn fit_group(tris: &[Triangle], idx: Vec<usize>, effort: Effort) -> Group {
    let pts = hull_points(&vertices(tris, &idx));
    let cap = fit_one(&pts, effort);
    Group {
        tris: idx,
        volume: cap.volume(),
        cap,
    }
}

/// A split of a group: the volume it saves, and the two halves fitted.
type Split = (f64, [Group; 2]);

/// The best split of a group: (volume saved, the two halves fitted).
/// Candidates are compared with quick fits; the best is fitted in full.
fn best_split(tris: &[Triangle], g: &Group) -> Option<Split> {
    if g.tris.len() < 2 {
        return None;
    }
    let cents: Vec<Point3<f64>> = g
        .tris
        .iter()
        .map(|&k| Point3::from((tris[k][0].coords + tris[k][1].coords + tris[k][2].coords) / 3.0))
        .collect();
    let axis = (g.cap.q - g.cap.p).try_normalize(1e-12);
    let pa = principal_axes(&cents);
    let dirs: Vec<Vector3<f64>> = match axis {
        Some(a) => {
            let (e1, e2) = basis(&a);
            vec![a, e1, e2]
        }
        None => pa.to_vec(),
    };
    let mut best: Option<(f64, [Vec<usize>; 2])> = None;
    for d in dirs {
        let s: Vec<f64> = cents.iter().map(|c| c.coords.dot(&d)).collect();
        let (lo, hi) = s
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        if hi - lo < 1e-9 {
            continue;
        }
        for f in [0.15, 0.3, 0.5, 0.7, 0.85] {
            let cut = lo + (hi - lo) * f;
            let (mut a, mut b) = (Vec::new(), Vec::new());
            for (k, &x) in s.iter().enumerate() {
                if x < cut {
                    a.push(g.tris[k])
                } else {
                    b.push(g.tris[k])
                }
            }
            if a.is_empty() || b.is_empty() {
                continue;
            }
            let ca = fit_group(tris, a.clone(), Effort::Quick).cap;
            let cb = fit_group(tris, b.clone(), Effort::Quick).cap;
            let sum = union_volume(&[ca, cb], 4000);
            if best.as_ref().is_none_or(|x| sum < x.0) {
                best = Some((sum, [a, b]));
            }
        }
    }
    let (_, [a, b]) = best?;
    let (ga, gb) = (
        fit_group(tris, a, Effort::Full),
        fit_group(tris, b, Effort::Full),
    );
    let v = union_volume(&[ga.cap, gb.cap], 20_000);
    Some((g.volume - v, [ga, gb]))
}

/// The geometry of one link to fit.
#[derive(Clone, Debug)]
pub struct LinkGeometry {
    /// The link's name.
    pub link: String,
    /// Its triangles in its body's DH frame, m.
    pub tris: Vec<Triangle>,
}

/// The fit of one link: stored capsules with the vertices each holds.
#[derive(Clone, Debug)]
pub struct LinkFit {
    /// The link's name.
    pub link: String,
    /// The capsules, largest first.
    pub capsules: Vec<Stored>,
}

/// Fits the links of one budget: at most `budget` capsules in all (at least
/// one a link), splitting while a split saves at least `min_gain` of the
/// link's hull volume. Triangles are first cut to edges of at most
/// `edge_share` of the link's size (3 mm to 5 cm), so that splits can
/// follow the shape.
pub fn fit_links(
    links: &[LinkGeometry],
    budget: usize,
    min_gain: f64,
    edge_share: f64,
) -> Vec<LinkFit> {
    // Subdivide each link's triangles to edges of at most `edge_share` of its size.
    let subs: Vec<Vec<Triangle>> = links
        .iter()
        .map(|l| {
            let pts: Vec<Point3<f64>> = l.tris.iter().flat_map(|t| t.iter().copied()).collect();
            let (lo, hi) = pts.iter().fold(
                (
                    Vector3::repeat(f64::INFINITY),
                    Vector3::repeat(f64::NEG_INFINITY),
                ),
                |(a, b), p| (a.inf(&p.coords), b.sup(&p.coords)),
            );
            let size = (hi - lo).max();
            let h = (size * edge_share).clamp(0.003, 0.05);
            let mut out = Vec::new();
            subdivide(&l.tris, h, &mut out);
            out
        })
        .collect();
    let hull_vol: Vec<f64> = subs
        .iter()
        .map(|t| {
            hull_volume(&t.iter().flat_map(|t| t.iter().copied()).collect::<Vec<_>>()).max(1e-12)
        })
        .collect();
    if std::env::var_os("URPLAN_FIT_DEBUG").is_some() {
        for (l, t) in links.iter().zip(&subs) {
            let t0 = std::time::Instant::now();
            let h = hull_points(&t.iter().flat_map(|t| t.iter().copied()).collect::<Vec<_>>());
            let t1 = t0.elapsed().as_secs_f64();
            let _ = fit_one(&h, Effort::Full);
            eprintln!(
                "{}: {} triangles ({} subdivided), hull {} points in {t1:.3} s, full fit {:.3} s",
                l.link,
                l.tris.len(),
                t.len(),
                h.len(),
                t0.elapsed().as_secs_f64() - t1
            );
        }
    }
    let mut groups: Vec<Vec<Group>> = subs
        .iter()
        .map(|t| vec![fit_group(t, (0..t.len()).collect(), Effort::Full)])
        .collect();
    let mut splits: Vec<Vec<Option<Split>>> = groups
        .iter()
        .zip(&subs)
        .map(|(gs, t)| gs.iter().map(|g| best_split(t, g)).collect())
        .collect();
    let mut count: usize = links.len();
    while count < budget {
        // The split saving the most, relative to its link's hull.
        let mut pick: Option<(f64, usize, usize)> = None;
        for (l, ss) in splits.iter().enumerate() {
            for (g, s) in ss.iter().enumerate() {
                if let Some((gain, _)) = s {
                    let rel = gain / hull_vol[l];
                    if pick.is_none_or(|p| rel > p.0) {
                        pick = Some((rel, l, g));
                    }
                }
            }
        }
        let Some((rel, l, g)) = pick else { break };
        if std::env::var_os("URPLAN_FIT_DEBUG").is_some() {
            eprintln!(
                "split? link {} group {g}: saves {rel:.3} of hull {:.3e} m3 (count {count})",
                links[l].link, hull_vol[l]
            );
        }
        if rel < min_gain {
            break;
        }
        let Some((_, [ga, gb])) = splits[l][g].take() else {
            break;
        };
        groups[l].swap_remove(g);
        splits[l].swap_remove(g);
        for ng in [ga, gb] {
            splits[l].push(best_split(&subs[l], &ng));
            groups[l].push(ng);
        }
        count += 1;
    }
    // Refine: each triangle to the capsule it grows least, refit; keep if smaller.
    for (l, gs) in groups.iter_mut().enumerate() {
        if gs.len() < 2 {
            continue;
        }
        for _ in 0..3 {
            let caps: Vec<Capsule> = gs.iter().map(|g| g.cap).collect();
            let mut parts: Vec<Vec<usize>> = vec![Vec::new(); caps.len()];
            for (k, t) in subs[l].iter().enumerate() {
                let excess = |c: &Capsule| {
                    t.iter()
                        .map(|v| c.signed_distance(v))
                        .fold(f64::NEG_INFINITY, f64::max)
                };
                let (best, _) = caps
                    .iter()
                    .enumerate()
                    .map(|(i, c)| (i, excess(c)))
                    .fold((0, f64::INFINITY), |m, x| if x.1 < m.1 { x } else { m });
                parts[best].push(k);
            }
            if parts.iter().any(Vec::is_empty) {
                break;
            }
            let new: Vec<Group> = parts
                .into_iter()
                .map(|p| fit_group(&subs[l], p, Effort::Full))
                .collect();
            let old_v = union_volume(&gs.iter().map(|g| g.cap).collect::<Vec<_>>(), 20_000);
            let new_v = union_volume(&new.iter().map(|g| g.cap).collect::<Vec<_>>(), 20_000);
            if new_v < old_v * (1.0 - 1e-4) {
                *gs = new;
            } else {
                break;
            }
        }
        gs.sort_by(|a, b| b.volume.total_cmp(&a.volume));
    }
    groups
        .iter()
        .zip(&subs)
        .zip(links)
        .map(|((gs, t), l)| LinkFit {
            link: l.link.clone(),
            capsules: gs
                .iter()
                .map(|g| store(&g.cap, &vertices(t, &g.tris)))
                .collect(),
        })
        .collect()
}

/// The largest signed distance from the union of `caps` of any vertex and
/// any sample (no farther than `spacing` apart) of the triangles: ≤ 0 when
/// all is inside. Also returns the number of points checked.
pub fn outside(caps: &[Capsule], tris: &[Triangle], spacing: f64) -> (f64, usize) {
    let mut worst = f64::NEG_INFINITY;
    let mut n = 0;
    let mut pts = Vec::new();
    for t in tris {
        pts.clear();
        crate::geom::sample_triangle(t, spacing, 20_000, &mut pts);
        for x in &pts {
            let d = caps
                .iter()
                .map(|c| c.signed_distance(x))
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(d);
        }
        n += pts.len();
    }
    (worst, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(n: usize, size: [f64; 3]) -> Vec<Triangle> {
        let b = crate::mesh::primitive(&crate::urdf::Geometry::Box { size }).unwrap();
        let mut out = Vec::new();
        subdivide(
            &b,
            size.iter().cloned().fold(f64::INFINITY, f64::min) / n as f64,
            &mut out,
        );
        out
    }

    #[test]
    fn min_circle_is_the_smallest() {
        let pts = [[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [1.0, -0.2]];
        let (c, r) = min_circle(&pts);
        assert!((c[0] - 1.0).abs() < 1e-12 && c[1].abs() < 1e-12 && (r - 1.0).abs() < 1e-12);
        let tri = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]];
        let (_, r) = min_circle(&tri);
        assert!(r < 0.6 && r > 0.5, "{r}");
    }

    #[test]
    fn a_rod_gets_a_thin_capsule_along_it() {
        let tris = cube(2, [0.02, 0.02, 0.4]);
        let pts: Vec<_> = tris.iter().flat_map(|t| t.iter().copied()).collect();
        let c = fit_one(&hull_points(&pts), Effort::Full);
        assert!((c.q - c.p).normalize().z.abs() > 0.999, "{c:?}");
        // The circumscribed radius of the 2 cm square is 1.41 cm.
        assert!(c.radius < 0.0142 + 1e-6, "{c:?}");
        let s = store(&c, &pts);
        let (out, n) = outside(&[s.as_f32()], &tris, 0.002);
        assert!(out <= 0.0 && n > 1000, "{out}");
    }

    #[test]
    fn a_long_l_splits_and_stays_enclosed() {
        let a: Vec<Triangle> = cube(4, [0.4, 0.04, 0.04]);
        let b: Vec<Triangle> = cube(4, [0.04, 0.04, 0.3])
            .into_iter()
            .map(|t| t.map(|v| v + Vector3::new(0.18, 0.0, 0.17)))
            .collect();
        let tris: Vec<Triangle> = a.into_iter().chain(b).collect();
        let one = fit_links(
            &[LinkGeometry {
                link: "l".into(),
                tris: tris.clone(),
            }],
            1,
            0.1,
            0.1,
        );
        let two = fit_links(
            &[LinkGeometry {
                link: "l".into(),
                tris: tris.clone(),
            }],
            4,
            0.1,
            0.1,
        );
        assert_eq!(one[0].capsules.len(), 1);
        assert!(two[0].capsules.len() >= 2);
        let vol = |f: &LinkFit| f.capsules.iter().map(|c| c.as_f32().volume()).sum::<f64>();
        assert!(
            vol(&two[0]) < 0.5 * vol(&one[0]),
            "{} vs {}",
            vol(&two[0]),
            vol(&one[0])
        );
        for f in [&one[0], &two[0]] {
            let caps: Vec<Capsule> = f.capsules.iter().map(Stored::as_f32).collect();
            let (out, _) = outside(&caps, &tris, 0.002);
            assert!(out <= 0.0, "{out}");
        }
    }

    #[test]
    fn stored_values_round_outward() {
        let c = Capsule {
            p: Point3::new(0.012345, 0.0, 0.0),
            q: Point3::new(0.1, 0.00004, 0.0),
            radius: 0.01,
        };
        let pts = [Point3::new(0.05, 0.01, 0.0), Point3::new(0.1, -0.01, 0.0)];
        let s = store(&c, &pts);
        assert_eq!(s.p, [0.0123, 0.0, 0.0]);
        assert_eq!(s.q, [0.1, 0.0, 0.0]);
        let f = s.as_f32();
        assert!(pts.iter().all(|x| f.signed_distance(x) <= 0.0));
        assert_eq!(s.radius, 0.0101);
    }
}
