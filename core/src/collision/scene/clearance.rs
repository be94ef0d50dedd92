//! The clearance query of a [`Scene`]: one FK chain, then bounding-sphere
//! bounds that skip every exact distance that cannot be the minimum.

use super::{MAX_CAPSULES, MAX_GROUPS, MAX_PAIRS, Obstacle, Scene, Solid, TOOL_INDEX};
use crate::collision::robot::{UR3_CAPSULES, UR3_FRAME6_AXIAL, UR3_STATIC_CAPSULES, chain};
use crate::geometry::{
    Aabb, Capsule, Frame, Vec3, fmax, fmin, point_aabb_distance_squared,
    segment_aabb_signed_distance, segment_segment_distance,
};
use crate::kinematics::{DOF, Joints, UR3};

/// The clearance of a configuration and where it is smallest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// Smallest signed distance over all checked capsule–obstacle pairs,
    /// minus the scene's margin, metres; negative means a collision or a
    /// margin violation; `-∞` for an invalid configuration.
    pub distance: f32,
    /// The capsule that gave it: an index into [`UR3_CAPSULES`], or
    /// [`TOOL_INDEX`] (0 for [`Obstacle::InvalidJoint`]).
    pub capsule: usize,
    /// What it was measured against.
    pub obstacle: Obstacle,
}

/// Rounding allowance, metres, added to the lower bounds that skip exact
/// distance computations, so that a skipped pair can never have been the minimum.
pub(super) const BOUND_SLACK: f32 = 1e-5;

/// Arm capsules in the world at one configuration, with their segment midpoints.
struct Posed {
    caps: [Capsule; MAX_CAPSULES],
    center: [Vec3; MAX_CAPSULES],
}

/// Relative allowance on a local bound (see [`Scene::group_local_bounds`]):
/// it covers the `f32` rounding of the distances from the axes and of the
/// sums, each a few ulps, with room to spare.
const LOCAL_SLACK: f32 = 1.0 / 1024.0;

/// Absolute allowance, metres, on each distance from an axis: the FK's
/// axes are unit and orthogonal only to ~5·10⁻⁷, and a point near an axis
/// has a tiny distance whose relative rounding is large.
const AXIS_SLACK: f32 = 1e-6;

/// Whether the box `[lo, hi]` and `bx` are at least `u > 0` apart: the
/// gap between a segment's bounding box and a box bounds the segment's
/// distance to the box (and to any solid inside it) from below. The group
/// query's second test, after the bounding sphere's: with `u` what could
/// still lower the group (its `t` less the capsule's half length, so `u` is
/// the wanted distance plus the radius and the rounding allowance), a pair
/// that far apart is skipped as the first test skips it.
#[inline(always)]
fn boxes_apart(lo: Vec3, hi: Vec3, bx: &Aabb, u: f32) -> bool {
    u > 0.0 && gap_squared(lo, hi, bx) >= u * u
}

/// The squared gap between the box `[lo, hi]` and `bx` (0 when they meet).
#[inline(always)]
fn gap_squared(lo: Vec3, hi: Vec3, bx: &Aabb) -> f32 {
    let gap = |l: f32, h: f32, bl: f32, bh: f32| fmax(fmax(bl - h, l - bh), 0.0);
    let gx = gap(lo.x, hi.x, bx.min.x, bx.max.x);
    let gy = gap(lo.y, hi.y, bx.min.y, bx.max.y);
    let gz = gap(lo.z, hi.z, bx.min.z, bx.max.z);
    gx * gx + gy * gy + gz * gz
}

/// The distance of an obstacle of another kind than the fast path's
/// axis-aligned boxes, kept out of line so that the axis-aligned path of the
/// clearance query is compiled as before these kinds existed.
#[cold]
#[inline(never)]
fn solid_distance(s: &Solid, a: Vec3, b: Vec3) -> f32 {
    s.segment_signed_distance(a, b)
}

impl<const B: usize> Scene<B> {
    /// The arm's capsules in the world at configuration `q` (UR3 order, then
    /// the tool), or the first invalid joint (see [`Obstacle::InvalidJoint`]).
    pub fn capsules(&self, q: &Joints) -> Result<heapless::Vec<Capsule, MAX_CAPSULES>, usize> {
        self.check_joints(q)?;
        let posed = self.pose(q);
        Ok(posed.caps[..self.capsule_count()].iter().copied().collect())
    }

    /// The clearance of configuration `q`: the smallest signed distance,
    /// minus the margin, metres, from any arm capsule (frames 1–6 and the
    /// tool) to any box and to the floor plane, and between the capsules of
    /// every checked self-collision pair; with the capsule and the obstacle
    /// that gave it.
    ///
    /// Signed distances: capsule–box as [`Capsule::signed_distance_to_aabb`]
    /// (negative inside), capsule–floor as [`Capsule::signed_distance_to_floor`],
    /// capsule–capsule (and sphere) as [`Capsule::signed_distance_to_capsule`],
    /// capsule–cylinder as [`Capsule::signed_distance_to_cylinder`] (never
    /// above the exact value, at most ~5 µm below it). Exempt pairs
    /// ([`Scene::set_exempt`]) are not measured. On an
    /// exact tie, which of the tied pairs is reported depends on the bounds
    /// (deterministically).
    ///
    /// A configuration with a NaN, infinite or out-of-limits joint gives
    /// `distance = -∞` with [`Obstacle::InvalidJoint`], so it is never valid.
    ///
    /// Cost: one FK chain (six `math::sincos`), then bounding-sphere lower bounds
    /// skip every exact distance that cannot be the minimum.
    pub fn clearance(&self, q: &Joints) -> Clearance {
        self.evaluate(q, f32::NEG_INFINITY, f32::INFINITY)
    }

    /// `true` when `clearance(q).distance >= threshold` (exactly the same
    /// comparison), but stops at the first pair below the threshold and skips
    /// every pair whose lower bound is above it: the cheap test for state validity.
    pub fn clearance_at_least(&self, q: &Joints, threshold: f32) -> bool {
        self.evaluate(q, threshold, threshold).distance >= threshold
    }

    /// `true` when some moving capsule is closer than `threshold` (minus
    /// the margin, like [`clearance`](Self::clearance)) to the floor or an
    /// obstacle at `q` (or to a base capsule: those self pairs share the
    /// capsule's group), or `q` is not a valid configuration: then
    /// `clearance(q).distance < threshold`. The other self pairs are not
    /// looked at, so `false` says nothing. A cheap probe: the group query
    /// asked about the capsule–world groups only, capped at `threshold` and
    /// stopping at the first distance below it.
    pub fn world_closer_than(&self, q: &Joints, threshold: f32) -> bool {
        let mut cap = [f32::NEG_INFINITY; MAX_GROUPS];
        for i in UR3_STATIC_CAPSULES..self.capsule_count() {
            cap[self.env_group[i] as usize] = threshold;
        }
        if self.check_joints(q).is_err() {
            return true;
        }
        // A group not asked for reports −∞: only the asked ones count.
        let (v, _) = self.group_query(q, &cap, threshold, None);
        (0..self.groups as usize).any(|g| cap[g] == threshold && v[g] < threshold)
    }

    /// [`clearance(q).distance`](Self::clearance) bit for bit when it is at
    /// least `threshold`; otherwise some value below `threshold` (the query
    /// stops at the first distance it finds below it). What a candidate
    /// state needs: its exact clearance if it can be a node, and only that
    /// it cannot otherwise.
    pub fn clearance_unless_below(&self, q: &Joints, threshold: f32) -> f32 {
        self.evaluate(q, threshold, f32::INFINITY).distance
    }

    /// The clearance of `q` per group (see [`group_radii`](Self::group_radii)),
    /// each capped: for each group `g < n`, metres (minus the margin, like
    /// [`clearance`](Self::clearance)), a value `v[g]` with
    ///
    /// - `v[g] ≤` the group's clearance, and `v[g]` equal to it (the same
    ///   `f32`) when `v[g] < cap[g]`; so the minimum over the groups of
    ///   `v` with every cap `+∞` is `clearance(q).distance` bit for bit
    ///   (the same exact distances, and `x ↦ x − margin` is monotone);
    /// - or, as soon as some group is found below `stop`, every `v[g]`
    ///   below `stop` (the query stops there);
    /// - `-∞` everywhere for an invalid configuration (as `clearance`).
    ///
    /// A group with cap `-∞` is not asked for: its pairs are skipped and its
    /// value is `-∞`; and the query stops only at a group found below `stop`
    /// and below its cap. Entries from `n` on are unspecified. A pair whose bounding-sphere
    /// lower bound is at least its group's `min(cap, smallest so far)` (with
    /// `BOUND_SLACK` for rounding) is not computed exactly: it cannot make
    /// the group's value smaller than `v[g] = min(smallest, cap)`. So low
    /// caps make the query cheap: that is what the certifier asks of it.
    pub fn group_clearances(
        &self,
        q: &Joints,
        cap: &[f32; MAX_GROUPS],
        stop: f32,
    ) -> [f32; MAX_GROUPS] {
        self.group_query(q, cap, stop, None).0
    }

    /// [`group_clearances`](Self::group_clearances) (the same values, bit
    /// for bit) and, for a curve through `q` whose joints move at most
    /// `rate[i]` per unit `t`, each group's local bound at `q` (see
    /// [`group_local_bounds`](Self::group_local_bounds)) for the groups
    /// measured exactly (`v[g] < cap[g]`); `+∞` (no bound) for the others
    /// and when the query stopped.
    pub fn group_clearances_and_bounds(
        &self,
        q: &Joints,
        cap: &[f32; MAX_GROUPS],
        stop: f32,
        rate: &Joints,
    ) -> ([f32; MAX_GROUPS], [f32; MAX_GROUPS]) {
        self.group_query(q, cap, stop, Some(rate))
    }

    /// Per group, `Σᵢ ρ_gᵢ(q)·rateᵢ` metres per unit `t`, where `ρ_gᵢ(q)` is
    /// the largest distance at `q` from joint `i`'s axis to an endpoint of a
    /// capsule segment whose motion moves the group's distances (for a self
    /// pair, the outer capsule), over the joints that move it relative to
    /// the group's inner frame (plus 10⁻⁶ m a distance and 2⁻¹⁰ of the sum
    /// for rounding): the speed at which the group's distances can change at
    /// `q` itself, where [`group_radii`](Self::group_radii) bounds it over
    /// every configuration.
    /// `+∞` for an invalid configuration.
    ///
    /// With [`group_growth`](Self::group_growth) `B_g` it bounds a group's
    /// change along a curve: `|c_g(t) − c_g(t₀)| ≤ A_g·τ + B_g·τ²`,
    /// `τ = |t − t₀|`, `A_g` this bound at `q(t₀)`. Proof: a point `p` of a
    /// capsule on frame `f` moves relative to the group's inner frame `e`
    /// (the world for `e = 0`) with velocity `Σ_{e≤i<f} q̇ᵢ·zᵢ × (p − oᵢ)`,
    /// of norm at most `Σᵢ rateᵢ·ρᵢ(t)` with `ρᵢ(t)` its distance from axis
    /// `i`. That distance changes only as `p` moves relative to frame `i`
    /// (the joints before `i` move axis and point together, joint `i` turns
    /// the point about the axis), which the joints after `i` do at a speed
    /// at most `Sᵢ = Σ_{j>i} rateⱼ·R_g[j]` ([`sweep_radii_by_frame`]'s bound,
    /// in [`group_radii`](Self::group_radii)); so `ρᵢ(t) ≤ ρᵢ(t₀) + Sᵢ·τ`
    /// and `|p(t) − p(t₀)| ≤ Σᵢ rateᵢ·(ρᵢ(t₀)·τ + Sᵢ·τ²/2)`. A segment's
    /// distance from a line is largest at an endpoint (convexity), so the
    /// endpoints' `ρᵢ(t₀)` bound every point of the capsule, and a distance
    /// changes at most by how far its points move (it is 1-Lipschitz). Joint
    /// 6 is left out as in the group radii (the frame-6 capsules lie on its
    /// axis and do not move).
    ///
    /// [`sweep_radii_by_frame`]: crate::collision::sweep_radii_by_frame
    pub fn group_local_bounds(&self, q: &Joints, rate: &Joints) -> [f32; MAX_GROUPS] {
        if self.check_joints(q).is_err() {
            return [f32::INFINITY; MAX_GROUPS];
        }
        let f = self.frames(q);
        let p = self.place(&f);
        let mut a = [f32::INFINITY; MAX_GROUPS];
        for (g, ag) in a.iter_mut().enumerate().take(self.groups as usize) {
            *ag = self.local_bound(&p, &f, g, rate);
        }
        a
    }

    /// Per group, `B_g = ½·Σᵢ rateᵢ·Σ_{j>i} rateⱼ·R_g[j]` (plus 2⁻¹⁰ of
    /// it for rounding), metres per unit `t²`: how fast a local bound can
    /// grow along the curve (see [`group_local_bounds`](Self::group_local_bounds)).
    pub fn group_growth(&self, rate: &Joints) -> [f32; MAX_GROUPS] {
        let mut b = [0.0; MAX_GROUPS];
        for (bg, rg) in b.iter_mut().zip(self.group_radii()) {
            let mut outer = 0.0;
            for i in (0..DOF).rev() {
                *bg += rate[i] * outer;
                outer += rg[i] * rate[i];
            }
            *bg *= 0.5 * (1.0 + LOCAL_SLACK);
        }
        b
    }

    /// [`group_local_bounds`](Self::group_local_bounds) of group `g` from
    /// the placed capsules and frames.
    fn local_bound(&self, p: &Posed, f: &[Frame; DOF + 1], g: usize, rate: &Joints) -> f32 {
        let last = if UR3_FRAME6_AXIAL { DOF - 1 } else { DOF };
        let first = self.group_first[g] as usize;
        // Per joint, the largest squared distance of a mover's endpoint.
        let mut far2 = [0.0f32; DOF];
        let mut movers = self.group_movers[g];
        while movers != 0 {
            let c = movers.trailing_zeros() as usize;
            movers &= movers - 1;
            let (Some(cap), Some(&end)) = (p.caps.get(c), self.mover_end.get(c)) else {
                continue;
            };
            for k in first..end as usize {
                let (Some(fr), Some(f2)) = (f.get(k), far2.get_mut(k)) else {
                    break;
                };
                let da = (cap.a - fr.origin).cross(fr.z).norm_squared();
                let db = (cap.b - fr.origin).cross(fr.z).norm_squared();
                *f2 = fmax(*f2, fmax(da, db));
            }
        }
        let mut a = 0.0;
        for k in first..last {
            if rate[k] != 0.0 {
                a += rate[k] * (crate::math::sqrt(far2[k]) + AXIS_SLACK);
            }
        }
        a * (1.0 + LOCAL_SLACK)
    }

    /// The query of [`group_clearances_and_bounds`](Self::group_clearances_and_bounds)
    /// (without `rate`, no bounds: all `+∞`).
    #[inline(never)]
    fn group_query(
        &self,
        q: &Joints,
        cap: &[f32; MAX_GROUPS],
        stop: f32,
        rate: Option<&Joints>,
    ) -> ([f32; MAX_GROUPS], [f32; MAX_GROUPS]) {
        let no_bounds = [f32::INFINITY; MAX_GROUPS];
        if self.check_joints(q).is_err() {
            return ([f32::NEG_INFINITY; MAX_GROUPS], no_bounds);
        }
        let m = self.margin;
        let n = self.groups as usize;
        // Raw distances (before the margin) below `lim[g]` are wanted exactly.
        let mut lim = [f32::INFINITY; MAX_GROUPS];
        for g in 0..n {
            lim[g] = cap[g] + m;
        }
        let mut best = [f32::INFINITY; MAX_GROUPS];
        let frames = self.frames(q);
        let p = self.place(&frames);
        let moving = UR3_STATIC_CAPSULES..self.capsule_count();
        let stopped =
            |d: f32| -> ([f32; MAX_GROUPS], [f32; MAX_GROUPS]) { ([d - m; MAX_GROUPS], no_bounds) };
        for i in moving.clone() {
            let g = self.env_group[i] as usize;
            let d = p.caps[i].signed_distance_to_floor();
            if d - m < stop && d - m < cap[g] {
                return stopped(d);
            }
            best[g] = fmin(d, best[g]);
        }
        // Group by group: a group not asked for (cap −∞) is skipped whole.
        for g in 0..n {
            if lim[g] == f32::NEG_INFINITY {
                continue;
            }
            let [lo, hi] = self.group_pairs[g];
            for &pn in &self.pair_order[lo as usize..hi as usize] {
                let pn = pn as usize;
                let (i, j) = self.pairs[pn];
                let (i, j) = (i as usize, j as usize);
                let sq = (p.center[i] - p.center[j]).norm_squared();
                let t = fmin(best[g], lim[g]) + self.pair_pad[pn];
                if t <= 0.0 || sq >= t * t {
                    continue;
                }
                let (ci, cj) = (&p.caps[i], &p.caps[j]);
                let d = segment_segment_distance(ci.a, ci.b, cj.a, cj.b) - ci.radius - cj.radius;
                if d - m < stop {
                    return stopped(d);
                }
                best[g] = fmin(d, best[g]);
            }
        }
        for i in moving {
            let g = self.env_group[i] as usize;
            if lim[g] == f32::NEG_INFINITY {
                // A group not asked for (cap −∞).
                continue;
            }
            let c = &p.caps[i];
            let (ctr, r, pad) = (p.center[i], c.radius, self.env_pad[i]);
            // The segment's own bounding box, for the second test (`boxes_apart`).
            let (slo, shi) = (
                Vec3::new(fmin(c.a.x, c.b.x), fmin(c.a.y, c.b.y), fmin(c.a.z, c.b.z)),
                Vec3::new(fmax(c.a.x, c.b.x), fmax(c.a.y, c.b.y), fmax(c.a.z, c.b.z)),
            );
            let half = self.half[i];
            for (bx, _) in self.aabbs.iter() {
                let sq = point_aabb_distance_squared(ctr, bx);
                let t = fmin(best[g], lim[g]) + pad;
                if sq > 0.0 && (t <= 0.0 || sq >= t * t) {
                    continue;
                }
                // The gap between the segment's box and the box bounds the
                // segment's distance from below: skip when it is at least
                // what could still lower the group (`t` less the half length).
                if boxes_apart(slo, shi, bx, t - half) {
                    continue;
                }
                let d = segment_aabb_signed_distance(c.a, c.b, bx) - r;
                if d - m < stop {
                    return stopped(d);
                }
                best[g] = fmin(d, best[g]);
            }
            for &(ref hull, k, exempt) in self.others.iter() {
                if exempt & (1 << i) != 0 {
                    continue;
                }
                let t = fmin(best[g], lim[g]) + pad;
                // The solid lies inside its hull: as far from the hull is
                // at least as far from the solid.
                let sq = point_aabb_distance_squared(ctr, hull);
                if sq > 0.0 && (t <= 0.0 || sq >= t * t) {
                    continue;
                }
                if boxes_apart(slo, shi, hull, t - half) {
                    continue;
                }
                let bx = &self.boxes[k as usize];
                if bx.point_at_least(ctr, t) {
                    continue;
                }
                let d = solid_distance(bx, c.a, c.b) - r;
                if d - m < stop {
                    return stopped(d);
                }
                best[g] = fmin(d, best[g]);
            }
        }
        let mut v = [f32::INFINITY; MAX_GROUPS];
        let mut local = no_bounds;
        for g in 0..n {
            // A capped group reports its cap itself (not `lim − m`, which
            // may round below it); every skipped pair is at least that far.
            let d = best[g] - m;
            v[g] = if d < cap[g] {
                if let Some(rate) = rate {
                    local[g] = self.local_bound(&p, &frames, g, rate);
                }
                d
            } else {
                cap[g]
            };
        }
        (v, local)
    }

    /// `clearance(q).distance >= 0`: collision-free with the margin, and within the limits.
    pub fn is_valid(&self, q: &Joints) -> bool {
        self.clearance_at_least(q, 0.0)
    }

    fn check_joints(&self, q: &Joints) -> Result<(), usize> {
        for (j, (&v, &[lo, hi])) in q.iter().zip(self.limits.position.iter()).enumerate() {
            // Written so that NaN fails too.
            if !(v >= lo && v <= hi) {
                return Err(j);
            }
        }
        Ok(())
    }

    /// The capsules placed at `q` ([`Self::place`] of [`Self::frames`]).
    #[inline]
    fn pose(&self, q: &Joints) -> Posed {
        self.place(&self.frames(q))
    }

    /// The DH frames in the world at `q`: joint `i` (0-based) turns about
    /// `f[i].z` through `f[i].origin`.
    #[inline(always)]
    fn frames(&self, q: &Joints) -> [Frame; DOF + 1] {
        chain(
            &UR3.dh,
            &self.base,
            q,
            if UR3_FRAME6_AXIAL { DOF - 1 } else { DOF },
        )
    }

    /// The capsules in the world on the frames `f`.
    #[inline(always)]
    fn place(&self, f: &[Frame; DOF + 1]) -> Posed {
        // Only the nonzero coordinates of the (constant) capsule endpoints
        // cost arithmetic: most endpoints lie on a frame axis.
        #[inline(always)]
        fn sparse(fr: &Frame, p: [f32; 3]) -> Vec3 {
            let mut v = fr.origin;
            if p[0] != 0.0 {
                v += fr.x * p[0];
            }
            if p[1] != 0.0 {
                v += fr.y * p[1];
            }
            if p[2] != 0.0 {
                v += fr.z * p[2];
            }
            v
        }
        let zero = Capsule::new(Vec3::ZERO, Vec3::ZERO, 0.0);
        let mut caps = [zero; MAX_CAPSULES];
        for (c, s) in caps.iter_mut().zip(UR3_CAPSULES.iter()) {
            let fr = &f[s.frame as usize];
            *c = Capsule::new(sparse(fr, s.p), sparse(fr, s.q), s.radius);
        }
        if let Some(t) = &self.tool {
            caps[TOOL_INDEX] =
                Capsule::new(f[DOF].origin, f[DOF].origin + f[DOF].z * t.length, t.radius);
        }
        let mut center = [Vec3::ZERO; MAX_CAPSULES];
        for i in 0..MAX_CAPSULES {
            center[i] = (caps[i].a + caps[i].b) * 0.5;
        }
        Posed { caps, center }
    }

    /// The minimum, except: any result whose `distance < stop` as soon as
    /// one is found; and a pair whose lower bound (before the margin) is at
    /// least `cut + margin` is never computed exactly, so with a finite `cut`
    /// a result at least `cut` is only known to be at least `cut`, not
    /// exact. (`stop = −∞, cut = +∞`: the exact minimum.)
    ///
    /// Three passes. (1) Every pair gets a lower bound from bounding spheres
    /// (segment midpoint, half length + radius): the signed distance to a box
    /// and between segments is 1-Lipschitz along a segment, so
    /// `d ≥ d(centre) − bound`; the same centre distances give an upper
    /// bound `d ≤ d(centre) − radius`. (2) The pair with the smallest lower
    /// bound is computed exactly. (3) Every other pair is computed exactly
    /// unless its lower bound is at least the best exact value so far or the
    /// smallest upper bound (plus [`BOUND_SLACK`] for rounding), so a skipped
    /// pair can never be smaller than the result.
    #[inline]
    fn evaluate(&self, q: &Joints, stop: f32, cut: f32) -> Clearance {
        if let Err(j) = self.check_joints(q) {
            return Clearance {
                distance: f32::NEG_INFINITY,
                capsule: 0,
                obstacle: Obstacle::InvalidJoint(j),
            };
        }
        let m = self.margin;
        // Pairs whose lower bound (raw distance) is at least `cut` cannot matter.
        let cut = cut + m;
        let p = self.pose(q);
        // Capsules 0..UR3_STATIC_CAPSULES sit on frame 0: self-collision only.
        let moving = UR3_STATIC_CAPSULES..self.capsule_count();

        // The floor: exact and cheap.
        let mut floor = f32::INFINITY;
        let mut floor_cap = 0;
        for i in moving.clone() {
            let d = p.caps[i].signed_distance_to_floor();
            if d < floor {
                floor = d;
                floor_cap = i;
            }
        }
        if floor - m < stop {
            return Clearance {
                distance: floor - m,
                capsule: floor_cap,
                obstacle: Obstacle::Floor,
            };
        }

        // Pass 1: bounds. A pair whose lower bound is not below the smallest
        // upper bound so far can never be the minimum and is dropped (lower
        // bound +∞) without a square root; `seed` is the pair with the
        // smallest lower bound.
        let mut upper = floor;
        let mut seed_lb = floor;
        let mut seed = (floor_cap, Obstacle::Floor);
        let mut self_lb = [f32::INFINITY; MAX_PAIRS];
        for (n, &(i, j)) in self.pairs.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            let sq = (p.center[i] - p.center[j]).norm_squared();
            let (ri, hi) = (
                p.caps[i].radius + p.caps[j].radius,
                self.half[i] + self.half[j],
            );
            let t = fmin(upper, cut) + self.pair_pad[n];
            if t <= 0.0 || sq >= t * t {
                continue;
            }
            let dc = crate::math::sqrt(sq) - ri;
            upper = fmin(upper, dc);
            self_lb[n] = dc - hi;
            if dc - hi < seed_lb {
                seed_lb = dc - hi;
                seed = (i, Obstacle::Capsule(j));
            }
        }
        let mut box_lb = [[f32::INFINITY; B]; MAX_CAPSULES];
        for i in moving.clone() {
            let (ctr, r, h) = (p.center[i], p.caps[i].radius, self.half[i]);
            let pad = self.env_pad[i];
            // The axis-aligned boxes: the fast path, no match on the kind.
            for &(ref bx, k) in self.aabbs.iter() {
                let k = k as usize;
                let sq = point_aabb_distance_squared(ctr, bx);
                let t = fmin(upper, cut) + pad;
                if sq > 0.0 && (t <= 0.0 || sq >= t * t) {
                    continue;
                }
                let dc = bx.signed_distance_to_point(ctr) - r;
                upper = fmin(upper, dc);
                box_lb[i][k] = dc - h;
                if dc - h < seed_lb {
                    seed_lb = dc - h;
                    seed = (i, Obstacle::Box(k));
                }
            }
            // The other kinds (and boxes with exempt capsules); an exempt
            // pair keeps its lower bound +∞, so pass 3 skips it too.
            for &(ref hull, k, exempt) in self.others.iter() {
                if exempt & (1 << i) != 0 {
                    continue;
                }
                let k = k as usize;
                let t = fmin(upper, cut) + pad;
                // The hull first, as in `group_query`.
                let sq = point_aabb_distance_squared(ctr, hull);
                if sq > 0.0 && (t <= 0.0 || sq >= t * t) {
                    continue;
                }
                let bx = &self.boxes[k];
                if bx.point_at_least(ctr, t) {
                    continue;
                }
                let dc = bx.signed_distance_to_point(ctr) - r;
                upper = fmin(upper, dc);
                box_lb[i][k] = dc - h;
                if dc - h < seed_lb {
                    seed_lb = dc - h;
                    seed = (i, Obstacle::Box(k));
                }
            }
        }

        // Pass 2: the most promising pair, exactly.
        let exact = |i: usize, o: Obstacle| -> f32 {
            let c = &p.caps[i];
            match o {
                Obstacle::Box(k) => match &self.boxes[k] {
                    Solid::Aabb(bx) => segment_aabb_signed_distance(c.a, c.b, bx) - c.radius,
                    other => solid_distance(other, c.a, c.b) - c.radius,
                },
                Obstacle::Capsule(j) => {
                    let o = &p.caps[j];
                    segment_segment_distance(c.a, c.b, o.a, o.b) - c.radius - o.radius
                }
                _ => floor,
            }
        };
        let mut best = exact(seed.0, seed.1);
        let mut out = Clearance {
            distance: best - m,
            capsule: seed.0,
            obstacle: seed.1,
        };
        if best - m < stop {
            return out;
        }
        macro_rules! offer {
            ($d:expr, $c:expr, $o:expr) => {{
                let d = $d;
                if d < best {
                    best = d;
                    out.capsule = $c;
                    out.obstacle = $o;
                    if d - m < stop {
                        out.distance = d - m;
                        return out;
                    }
                }
            }};
        }

        // Pass 3: the rest, where the bounds allow a smaller value.
        match seed.1 {
            Obstacle::Box(k) => box_lb[seed.0][k] = f32::INFINITY,
            Obstacle::Capsule(j) => {
                if let Some(n) = self
                    .pairs
                    .iter()
                    .position(|&pr| pr == (seed.0 as u8, j as u8))
                {
                    self_lb[n] = f32::INFINITY;
                }
            }
            _ => {}
        }
        for (n, &(i, j)) in self.pairs.iter().enumerate() {
            if self_lb[n] < fmin(fmin(best, upper), cut) + BOUND_SLACK {
                let (i, j) = (i as usize, j as usize);
                offer!(exact(i, Obstacle::Capsule(j)), i, Obstacle::Capsule(j));
            }
        }
        for i in moving.clone() {
            for (k, &lb) in box_lb[i].iter().enumerate().take(self.boxes.len()) {
                if lb < fmin(fmin(best, upper), cut) + BOUND_SLACK {
                    offer!(exact(i, Obstacle::Box(k)), i, Obstacle::Box(k));
                }
            }
        }
        if seed.1 != Obstacle::Floor {
            offer!(floor, floor_cap, Obstacle::Floor);
        }
        out.distance = best - m;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::Tool;
    use crate::scenes::EXP1;
    use proptest::prelude::*;

    /// Every checked pair, exactly, no pruning: the reference for `clearance`.
    fn brute<const B: usize>(s: &Scene<B>, q: &Joints) -> f32 {
        let caps = s.capsules(q).unwrap();
        let mut best = f32::INFINITY;
        for (i, c) in caps.iter().enumerate().skip(UR3_STATIC_CAPSULES) {
            for k in (0..s.box_count()).filter(|&k| s.is_checked(i, k)) {
                let sol = s.solid(k).unwrap();
                best = best.min(sol.segment_signed_distance(c.a, c.b) - c.radius);
            }
            best = best.min(c.signed_distance_to_floor());
        }
        for &(i, j) in s.self_pairs() {
            let (a, b) = (caps[i as usize], caps[j as usize]);
            best = best.min(segment_segment_distance(a.a, a.b, b.a, b.b) - a.radius - b.radius);
        }
        best - s.margin()
    }

    /// The distance of the reported pair, recomputed.
    fn reported<const B: usize>(s: &Scene<B>, q: &Joints, c: &Clearance) -> f32 {
        let caps = s.capsules(q).unwrap();
        let a = caps[c.capsule];
        let d = match c.obstacle {
            Obstacle::Box(k) => s.solid(k).unwrap().segment_signed_distance(a.a, a.b) - a.radius,
            Obstacle::Floor => a.signed_distance_to_floor(),
            Obstacle::Capsule(j) => a.signed_distance_to_capsule(&caps[j]),
            Obstacle::InvalidJoint(_) => f32::NEG_INFINITY,
        };
        d - s.margin()
    }

    fn cluttered() -> Scene<16> {
        let mut s: Scene<16> = Scene::from_spec(&EXP1).unwrap();
        s.add_box("shelf", [0.1, 0.1, 0.55], [0.5, 0.4, 0.6])
            .unwrap();
        s.add_box("post", [-0.3, -0.05, 0.0], [-0.25, 0.05, 0.9])
            .unwrap();
        s.add_box("overhead", [-0.4, -0.4, 0.95], [0.4, 0.4, 1.0])
            .unwrap();
        let (c, sn) = (0.6f32.cos(), 0.6f32.sin());
        s.add_oriented_box(
            "tilted",
            [-0.2, 0.3, 0.6],
            [0.3, 0.05, 0.2],
            &[[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]],
        )
        .unwrap();
        s.add_capsule("pipe", [0.2, -0.4, 0.5], [-0.3, -0.2, 0.8], 0.03)
            .unwrap();
        // A can on the shelf, a tilted post and a ball overhead.
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        s.add_cylinder("can", [0.3, 0.25, 0.66], 0.12, 0.03, &id)
            .unwrap();
        let (c, sn) = (0.4f32.cos(), 0.4f32.sin());
        s.add_cylinder(
            "post",
            [0.35, -0.2, 0.4],
            0.5,
            0.04,
            &[[1.0, 0.0, 0.0], [0.0, c, -sn], [0.0, sn, c]],
        )
        .unwrap();
        s.add_sphere("ball", [-0.1, 0.35, 0.85], 0.06).unwrap();
        // The overhead plate and the can allow some capsules to touch them
        // (MoveIt's allowed collisions): the wrists and the tool.
        let wrists = (1 << TOOL_INDEX) | (1 << (TOOL_INDEX - 1)) | (1 << (TOOL_INDEX - 2));
        for name in ["overhead", "can"] {
            let k = (0..s.box_count())
                .find(|&k| s.box_name(k) == Some(name))
                .unwrap();
            s.set_exempt(k, wrists).unwrap();
        }
        s.set_tool(Some(Tool {
            length: 0.12,
            radius: 0.025,
        }))
        .unwrap();
        s
    }

    fn joints() -> impl Strategy<Value = Joints> {
        let t = core::f32::consts::TAU;
        let pi = core::f32::consts::PI;
        [-t..t, -t..t, -pi..pi, -t..t, -t..t, -t..t]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        #[test]
        fn clearance_is_the_exact_minimum(q in joints()) {
            for s in [Scene::<16>::from_spec(&EXP1).unwrap(), cluttered()] {
                let c = s.clearance(&q);
                let b = brute(&s, &q);
                prop_assert!((c.distance - b).abs() < 1e-6, "pruned {} vs brute {}", c.distance, b);
                prop_assert!((reported(&s, &q, &c) - c.distance).abs() < 1e-6, "reported pair does not give the distance");
            }
        }

        #[test]
        fn clearance_at_least_agrees(q in joints(), t in -0.1f32..0.2) {
            let s = cluttered();
            let c = s.clearance(&q);
            prop_assert_eq!(s.clearance_at_least(&q, t), c.distance >= t);
            prop_assert_eq!(s.clearance_at_least(&q, c.distance), true);
            prop_assert_eq!(s.is_valid(&q), c.distance >= 0.0);
        }
    }

    /// Every group's exact clearance, no pruning, from the scene's own
    /// group tables: the reference for `group_clearances`.
    fn brute_groups<const B: usize>(s: &Scene<B>, q: &Joints) -> [f32; MAX_GROUPS] {
        let caps = s.capsules(q).unwrap();
        let mut best = [f32::INFINITY; MAX_GROUPS];
        for (i, c) in caps.iter().enumerate().skip(UR3_STATIC_CAPSULES) {
            let g = s.env_group[i] as usize;
            for k in (0..s.box_count()).filter(|&k| s.is_checked(i, k)) {
                let sol = s.solid(k).unwrap();
                best[g] = best[g].min(sol.segment_signed_distance(c.a, c.b) - c.radius);
            }
            best[g] = best[g].min(c.signed_distance_to_floor());
        }
        for (n, &(i, j)) in s.self_pairs().iter().enumerate() {
            let g = s.pair_group[n] as usize;
            let (a, b) = (caps[i as usize], caps[j as usize]);
            best[g] =
                best[g].min(segment_segment_distance(a.a, a.b, b.a, b.b) - a.radius - b.radius);
        }
        best.map(|b| b - s.margin())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1000))]

        #[test]
        fn group_clearances_are_the_groups_minima(q in joints(), caps in proptest::array::uniform8(-0.05f32..0.3), stop in -0.2f32..0.05) {
            for s in [Scene::<16>::from_spec(&EXP1).unwrap(), cluttered()] {
                let n = s.group_radii().len();
                let want = brute_groups(&s, &q);
                let open = s.group_clearances(&q, &[f32::INFINITY; MAX_GROUPS], f32::NEG_INFINITY);
                let least = open[..n].iter().copied().fold(f32::INFINITY, f32::min);
                prop_assert_eq!(least.to_bits(), s.clearance(&q).distance.to_bits());
                for g in 0..n {
                    prop_assert!((open[g] - want[g]).abs() < 1e-6, "group {}: {} vs brute {}", g, open[g], want[g]);
                }
                let capped = s.group_clearances(&q, &caps, f32::NEG_INFINITY);
                for g in 0..n {
                    prop_assert!(capped[g] <= open[g], "group {} above its clearance", g);
                    if capped[g] < caps[g] {
                        prop_assert_eq!(capped[g].to_bits(), open[g].to_bits(), "group {} below its cap but not exact", g);
                    } else {
                        prop_assert!(open[g] >= caps[g] - 1e-6);
                    }
                }
                // A group not asked for (cap −∞) is skipped: −∞, and the
                // others as before.
                let mut some = caps;
                let skip = (q[0].to_bits() as usize) % n;
                some[skip] = f32::NEG_INFINITY;
                let partial = s.group_clearances(&q, &some, f32::NEG_INFINITY);
                for g in 0..n {
                    if g == skip {
                        prop_assert_eq!(partial[g], f32::NEG_INFINITY);
                    } else {
                        prop_assert_eq!(partial[g].to_bits(), capped[g].to_bits(), "group {}", g);
                    }
                }
                let stopped = s.group_clearances(&q, &caps, stop);
                let below = open[..n].iter().any(|&v| v < stop);
                let reported = stopped[..n].iter().any(|&v| v < stop);
                // A cap below `stop` may report a group below it too.
                prop_assert!(reported || !below, "stop {}", stop);
                if !below {
                    prop_assert_eq!(stopped, capped);
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]
        /// The probe: it answers `true` whenever some capsule is closer than
        /// the threshold to the floor or an obstacle, and only when the
        /// clearance is below it.
        #[test]
        fn world_closer_than_is_the_world_pairs_minimum(q in joints(), t in -0.1f32..0.3) {
            let s = cluttered();
            let caps = s.capsules(&q).unwrap();
            let mut world = f32::INFINITY;
            for (i, c) in caps.iter().enumerate().skip(UR3_STATIC_CAPSULES) {
                for k in (0..s.box_count()).filter(|&k| s.is_checked(i, k)) {
                    world = world.min(s.solid(k).unwrap().segment_signed_distance(c.a, c.b) - c.radius);
                }
                world = world.min(c.signed_distance_to_floor());
            }
            let world = world - s.margin();
            let closer = s.world_closer_than(&q, t);
            // Every world pair below the threshold is found.
            if world < t - 1e-5 {
                prop_assert!(closer, "world {} threshold {}", world, t);
            }
            // And `true` proves the clearance below it.
            if closer {
                prop_assert!(s.clearance(&q).distance < t + 1e-5);
            }
        }
    }

    /// Per group, `Σᵢ Rg[i]·rateᵢ` (what `JointSpace::group_bounds` gives).
    fn global_bounds<const B: usize>(s: &Scene<B>, rate: &Joints) -> [f32; MAX_GROUPS] {
        let mut l = [0.0; MAX_GROUPS];
        for (lg, rg) in l.iter_mut().zip(s.group_radii()) {
            *lg = (0..DOF).map(|i| rg[i] * rate[i]).sum();
        }
        l
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]
        /// The local bounds' proof, tested: along random joint lines (long
        /// and short, with a tool, among boxes and a capsule), no group's
        /// exact clearance at 65 points differs from its value at `t₀` by
        /// more than `A_g(t₀)·τ + B_g·τ²`; and no local bound exceeds the
        /// group's global one (beyond the allowances).
        #[test]
        fn local_bounds_bound_each_groups_change(
            a in joints(),
            d in proptest::array::uniform6(-1.5f32..1.5),
            long in proptest::bool::ANY,
            t0 in 0f32..=1.0,
        ) {
            let s = cluttered();
            let t = core::f32::consts::TAU;
            let b: Joints = core::array::from_fn(|i| {
                let lim = if i == 2 { core::f32::consts::PI } else { t };
                let x = if long { -a[i] + d[i] } else { a[i] + d[i] * 0.2 };
                x.clamp(-lim, lim)
            });
            let rate: Joints = core::array::from_fn(|i| (b[i] - a[i]).abs());
            let at = |t: f32| crate::space::lerp(&a, &b, t);
            let inf = [f32::INFINITY; MAX_GROUPS];
            let n = s.group_radii().len();
            let q0 = at(t0);
            let v0 = s.group_clearances(&q0, &inf, f32::NEG_INFINITY);
            prop_assume!(v0[0] != f32::NEG_INFINITY);
            let local = s.group_local_bounds(&q0, &rate);
            let growth = s.group_growth(&rate);
            let global = global_bounds(&s, &rate);
            for g in 0..n {
                let allowed = (global[g] + AXIS_SLACK * rate.iter().sum::<f32>()) * (1.0 + LOCAL_SLACK);
                prop_assert!(local[g] <= allowed * (1.0 + 1e-6),
                    "group {}: local {} above global {}", g, local[g], global[g]);
            }
            let p0 = s.pose(&q0);
            for i in 0..=64 {
                let t = i as f32 / 64.0;
                // The proof's step itself: against the world, each mover's
                // endpoints move at most that far.
                let p = s.pose(&at(t));
                let tau = (t - t0).abs();
                for g in (0..n).filter(|&g| s.group_first[g] == 0) {
                    for c in (0..MAX_CAPSULES).filter(|&c| s.group_movers[g] & (1 << c) != 0) {
                        for (x, x0) in [(p.caps[c].a, p0.caps[c].a), (p.caps[c].b, p0.caps[c].b)] {
                            let moved = (x - x0).norm();
                            let bound = local[g] * tau + growth[g] * tau * tau;
                            prop_assert!(moved <= bound + 2e-6,
                                "group {} capsule {} at t {} from {}: moved {} > {}", g, c, t, t0, moved, bound);
                        }
                    }
                }
                let v = s.group_clearances(&at(t), &inf, f32::NEG_INFINITY);
                if v[0] == f32::NEG_INFINITY {
                    // Rounded past a joint limit: not a configuration.
                    continue;
                }
                for g in 0..n {
                    let moved = (v[g] - v0[g]).abs();
                    let bound = local[g] * tau + growth[g] * tau * tau;
                    prop_assert!(moved <= bound + 2e-6,
                        "group {} at t {} from {}: changed {} > {}", g, t, t0, moved, bound);
                }
            }
        }
    }

    /// The local bounds are what makes them worth measuring: on random
    /// short steps they are well below the global ones on the whole.
    #[test]
    fn local_bounds_are_tighter_than_the_global_ones() {
        use rand_core::{Rng, SeedableRng};
        let s = cluttered();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let mut u =
            |lo: f32, hi: f32| lo + (hi - lo) * ((rng.next_u32() >> 8) as f32 / 16_777_216.0);
        let (mut local, mut global) = (0.0f64, 0.0f64);
        for _ in 0..2000 {
            let q: Joints =
                core::array::from_fn(|i| if i == 2 { u(-3.1, 3.1) } else { u(-6.2, 6.2) });
            let rate: Joints = core::array::from_fn(|_| u(0.0, 0.2));
            let (l, g) = (s.group_local_bounds(&q, &rate), global_bounds(&s, &rate));
            for k in 0..s.group_radii().len() {
                local += f64::from(l[k]);
                global += f64::from(g[k]);
            }
        }
        assert!(
            local < 0.85 * global,
            "local {local} against global {global}"
        );
    }

    /// The groups of the UR3 model: five moving frames against the world,
    /// three inner frames of self pairs; each group's radii within the sweep
    /// radii and zero for the joints that do not move it.
    #[test]
    fn the_ur3_has_eight_groups() {
        let s: Scene<4> = Scene::from_spec(&EXP1).unwrap();
        let r = s.group_radii();
        assert_eq!(r.len(), 8);
        let sweep = s.sweep_radii();
        for g in r {
            for i in 0..DOF {
                assert!(g[i] <= sweep[i]);
            }
        }
        // The forearm–wrist3 pair (the start's worst) moves with joints 4–6 only.
        let n = s
            .self_pairs()
            .iter()
            .position(|&(i, j)| {
                s.capsule_name(i as usize) == Some("forearm")
                    && s.capsule_name(j as usize) == Some("wrist3")
            })
            .unwrap();
        let g = r[s.pair_group[n] as usize];
        assert_eq!(&g[..3], &[0.0; 3]);
        assert!(g[3] > 0.0 && g[3] < 0.5 * sweep[0]);
        // Joint 6 turns only the axial wrist 3 and tool: no group's distances.
        assert!(r.iter().all(|g| g[5] == 0.0));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(500))]
        /// What `Rg[5] = 0` rests on: with a tool, no group's clearance
        /// depends on joint 6.
        #[test]
        fn joint_6_changes_no_group(q in joints(), q6 in -6.2f32..6.2) {
            let s = cluttered();
            let mut turned = q;
            turned[5] = q6;
            let inf = [f32::INFINITY; MAX_GROUPS];
            let (a, b) = (
                s.group_clearances(&q, &inf, f32::NEG_INFINITY),
                s.group_clearances(&turned, &inf, f32::NEG_INFINITY),
            );
            prop_assert_eq!(a, b);
        }
    }

    #[test]
    fn invalid_joints_are_never_valid() {
        let s: Scene<8> = Scene::from_spec(&EXP1).unwrap();
        for (j, v) in [(0, f32::NAN), (2, 3.5), (4, f32::INFINITY), (5, -7.0)] {
            let mut q = EXP1.start_q;
            q[j] = v;
            let c = s.clearance(&q);
            assert_eq!(c.obstacle, Obstacle::InvalidJoint(j));
            assert_eq!(c.distance, f32::NEG_INFINITY);
            assert!(!s.is_valid(&q) && !s.clearance_at_least(&q, -1e30));
            assert_eq!(s.capsules(&q), Err(j));
        }
    }

    #[test]
    fn base_capsules_are_not_checked_against_boxes_or_floor() {
        // A box around the static base only, and the robot base below the floor plane.
        let mut s: Scene<2> = Scene::new([0.0, 0.0, 0.02], 0.0).unwrap();
        s.add_box("around_base", [-0.1, -0.1, 0.0], [0.1, 0.12, 0.06])
            .unwrap();
        let q = crate::kinematics::UPRIGHT;
        let c = s.clearance(&q);
        assert!(c.capsule >= UR3_STATIC_CAPSULES);
        // The shoulder (frame 1) does reach into that box.
        assert_eq!(c.obstacle, Obstacle::Box(0));
        assert_eq!(s.capsule_name(c.capsule), Some("shoulder"));
    }
}
