//! Sweep radii: per joint, how far from its axis the capsules it moves can
//! reach, in any configuration. The planner's certified edge check rests on it.

use super::robot::{CapsuleSpec, Tool, spec_points};
use crate::geometry::Vec3;
use crate::kinematics::{DOF, DhParams};

/// Upper bound on the distance from joint `i`'s axis to any point of the
/// capsules joint `i` moves, for every configuration of every joint.
///
/// `R[i]` (0-based, joint `i + 1`, axis `z_i` of DH frame `i`) bounds the
/// distance from that axis to every point of every capsule on DH frames
/// `≥ i + 1` and of the tool (frame 6). Frame-0 capsules move with no joint.
///
/// # Use
/// A point of the arm moves, for a joint step `Δq` along a straight
/// joint-space segment, by at most `Σᵢ R[i]·|Δqᵢ|` (its velocity is
/// `Σᵢ ωᵢ × (point − axisᵢ)`). The same sum bounds how much any capsule–box,
/// capsule–floor or capsule–capsule distance can change, since for a
/// self-collision pair only the joints between the two capsules' frames move
/// one relative to the other, and each such joint moves the outer capsule
/// by at most its `R[i]·|Δqᵢ|`. So a step is collision-free when
/// `Σᵢ R[i]·|Δqᵢ|` is below the clearance at its start.
///
/// # How it is computed
/// A capsule's distance from a line is at most its segment's distance plus
/// its radius, and a segment's distance from a line is largest at an
/// endpoint (convexity), so each endpoint is bounded and the radius added.
/// For an endpoint `e` on frame `k`, walk the chain inwards: in frame `k − 1`
/// the point is `Rot(z, θ_k)·B_k·e` with `B_k = Trans(z, d_k)·Trans(x, a_k)·Rot(x, α_k)`,
/// so its cylindrical coordinates about `z_{k−1}` are exact: radius
/// `ρ = |(B_k e)_xy|`, height `h = (B_k e)_z`, and any azimuth `φ` (θ_k free).
/// Going one frame further in, `B_j` maps the circle `(ρ cos φ, ρ sin φ, h)`
/// to a point at distance `|(a_j + ρ cos φ, cos α_j·ρ sin φ − sin α_j·h)|` from
/// axis `z_{j−1}` and height `d_j + sin α_j·ρ sin φ + cos α_j·h`. Keeping, per
/// level, the largest `ρ` and the interval of `h` (an over-approximation of
/// the reachable `(ρ, h)` set, so every step is conservative), the maxima
/// over `φ` are, exactly for the box:
/// `|a_j| + ρ` when `sin α_j = 0`; `√((|a_j| + ρ)² + max h²)` when
/// `cos α_j = 0` (the UR family has only these); and the triangle-inequality
/// bound `√(a_j² + sin²α_j·max h²) + ρ` for any other twist. The box
/// decouples `ρ` and `h`, which are not both at their maximum together, so a
/// third bound is carried: the largest distance `D` from the frame's origin
/// (`ρ² + h² ≤ D²`). At a ±90° link that gives `√(a_j² + 2|a_j|ρ + D²)`, and
/// whichever of the two is smaller is kept; `D` itself propagates as
/// `D'² ≤ D² + a_j² + d_j² + 2ρ·√(a_j² + d_j² sin²α_j) + 2·max(d_j cos α_j·h)`
/// (the maximum over `φ` of `|B_j P|²`), or `D + |(a_j, d_j)|` if smaller.
pub fn sweep_radii(dh: &DhParams, capsules: &[CapsuleSpec], tool: Option<&Tool>) -> [f32; DOF] {
    max_over_frames(&sweep_radii_by_frame(dh, capsules, tool))
}

/// Per joint, the largest of the per-frame radii of
/// [`sweep_radii_by_frame`]: [`sweep_radii`] from rows already computed.
/// Inlined: out of line, LLVM re-splits `Scene::set_tool` on the firmware,
/// +2.2 KB of flash and +0.9 KB of stack (measured, `cargo xtask firmware`).
#[inline(always)]
pub(crate) fn max_over_frames(by_frame: &[[f32; DOF]; DOF + 1]) -> [f32; DOF] {
    let mut r = [0.0f32; DOF];
    for row in by_frame {
        for (ri, &x) in r.iter_mut().zip(row.iter()) {
            *ri = ri.max(x);
        }
    }
    r
}

/// [`sweep_radii`] per DH frame: `R[f][i]` bounds the distance from joint
/// `i`'s axis (0-based) to every point of the capsules fixed to frame `f`
/// (the tool counts as frame 6), in every configuration; 0 where joint `i`
/// does not move frame `f` (`i ≥ f`) or no capsule is on `f`.
/// [`sweep_radii`] is the maximum over the frames, so `R[f][i] ≤ R[i]`.
///
/// The same bound as [`sweep_radii`] (see there), restricted to one
/// frame's capsules: the walk inwards from an endpoint on frame `f` bounds
/// that endpoint's distance from each axis `i < f` on its own, and a
/// capsule on frame `f` is moved only by joints `1..=f`. It serves the
/// finer certificates of [`crate::space::certify`](mod@crate::space::certify): a capsule on frame `f`
/// moves, along a joint step `Δq`, by at most `Σ_{i<f} R[f][i]·|Δqᵢ|`, and
/// relative to a capsule on frame `e < f` (a self-collision pair) by at most
/// `Σ_{e≤i<f} R[f][i]·|Δqᵢ|` (in frame `e`'s coordinates only the joints
/// between the two frames turn it).
pub fn sweep_radii_by_frame(
    dh: &DhParams,
    capsules: &[CapsuleSpec],
    tool: Option<&Tool>,
) -> [[f32; DOF]; DOF + 1] {
    let mut by_frame = [[0.0f32; DOF]; DOF + 1];
    let mut visit = |frame: usize, e: Vec3, radius: f32| {
        let Some(r) = by_frame.get_mut(frame) else {
            return;
        };
        if frame == 0 {
            return;
        }
        // Joint `frame` (index frame − 1): exact cylindrical coordinates.
        let v = link_fixed(dh, frame - 1, e);
        let mut rho = crate::math::sqrt(v.x * v.x + v.y * v.y);
        let (mut lo, mut hi) = (v.z, v.z);
        let mut dist = v.norm();
        r[frame - 1] = r[frame - 1].max(rho + radius);
        for j in (0..frame - 1).rev() {
            let (a, d) = (libm::fabsf(dh.a[j]), dh.d[j]);
            let (sa, ca) = (dh.sin_alpha()[j], dh.cos_alpha()[j]);
            let hmax2 = (lo * lo).max(hi * hi);
            let next_rho = if sa == 0.0 {
                a + rho
            } else if ca == 0.0 {
                // |(a + ρ cos φ, ∓h)|² ≤ (a + ρ)² + h², and also
                // = a² + 2aρ cos φ + ρ² cos² φ + h² ≤ a² + 2aρ + dist².
                let x = a + rho;
                crate::math::sqrt((x * x + hmax2).min(a * a + 2.0 * a * rho + dist * dist))
            } else {
                crate::math::sqrt(a * a + sa * sa * hmax2) + rho
            };
            // |B·P|² = |P|² + |t|² + 2 t·Rot(x, α)P with t = (a_j, 0, d_j):
            // t·Rot P = a ρ cos φ + d sin α ρ sin φ + d cos α h.
            let t2 = a * a + d * d;
            let cross =
                rho * crate::math::sqrt(a * a + d * d * sa * sa) + (d * ca * lo).max(d * ca * hi);
            let next_dist = crate::math::sqrt((dist * dist + t2 + 2.0 * cross).max(0.0))
                .min(dist + crate::math::sqrt(t2));
            let (c0, c1) = (ca * lo, ca * hi);
            let spread = libm::fabsf(sa) * rho;
            lo = d + c0.min(c1) - spread;
            hi = d + c0.max(c1) + spread;
            rho = next_rho;
            dist = next_dist;
            r[j] = r[j].max(rho + radius);
        }
    };
    for c in capsules {
        let (p, q) = spec_points(c);
        visit(c.frame as usize, p, c.radius);
        visit(c.frame as usize, q, c.radius);
    }
    if let Some(t) = tool {
        let (p, q) = t.endpoints();
        visit(DOF, Vec3::from_array(p), t.radius);
        visit(DOF, Vec3::from_array(q), t.radius);
    }
    by_frame
}

/// `B_i·e = Trans(z, d_i)·Trans(x, a_i)·Rot(x, α_i)·e`: a point of frame
/// `i + 1` in frame `i` before the joint rotation.
fn link_fixed(dh: &DhParams, i: usize, e: Vec3) -> Vec3 {
    let (sa, ca) = (dh.sin_alpha()[i], dh.cos_alpha()[i]);
    Vec3::new(
        e.x + dh.a[i],
        ca * e.y - sa * e.z,
        sa * e.y + ca * e.z + dh.d[i],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::robot::{UR3_CAPSULES, world_frames};
    use crate::geometry::Frame;
    use crate::kinematics::{Joints, UR3, UR5};
    use rand_core::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// The largest distance from joint i's axis to a moved capsule point, at q.
    fn measured(
        dh: &DhParams,
        caps: &[CapsuleSpec],
        tool: Option<&Tool>,
        q: &Joints,
    ) -> [f32; DOF] {
        let f = world_frames(dh, &Frame::IDENTITY, q);
        let mut out = [0.0f32; DOF];
        let mut pts: Vec<(usize, Vec3, f32)> = Vec::new();
        for c in caps {
            let (p, r) = spec_points(c);
            let fr = f[c.frame as usize];
            pts.push((c.frame as usize, fr.point(p), c.radius));
            pts.push((c.frame as usize, fr.point(r), c.radius));
        }
        if let Some(t) = tool {
            let (p, r) = t.endpoints();
            pts.push((6, f[6].point(Vec3::from_array(p)), t.radius));
            pts.push((6, f[6].point(Vec3::from_array(r)), t.radius));
        }
        for (i, o) in out.iter_mut().enumerate() {
            let axis = f[i];
            for &(frame, p, radius) in &pts {
                if frame > i {
                    let w = p - axis.origin;
                    let along = w.dot(axis.z);
                    let radial = (w - axis.z * along).norm();
                    *o = o.max(radial + radius);
                }
            }
        }
        out
    }

    fn sampled_max(
        dh: &DhParams,
        caps: &[CapsuleSpec],
        tool: Option<&Tool>,
        n: usize,
    ) -> [f32; DOF] {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let mut worst = [0.0f32; DOF];
        for _ in 0..n {
            let mut q = [0.0f32; DOF];
            for qi in &mut q {
                *qi = (rng.next_u32() as f32 / u32::MAX as f32) * 2.0 * core::f32::consts::PI
                    - core::f32::consts::PI;
            }
            let m = measured(dh, caps, tool, &q);
            for i in 0..DOF {
                worst[i] = worst[i].max(m[i]);
            }
        }
        worst
    }

    #[test]
    fn bound_holds_and_is_tight_on_sampled_configurations() {
        let tool = Tool {
            length: 0.15,
            radius: 0.03,
        };
        for tool in [None, Some(&tool)] {
            let bound = sweep_radii(&UR3.dh, &UR3_CAPSULES, tool);
            let seen = sampled_max(&UR3.dh, &UR3_CAPSULES, tool, 20_000);
            std::println!("tool {tool:?}\n bound   {bound:?}\n sampled {seen:?}");
            for i in 0..DOF {
                assert!(
                    seen[i] <= bound[i] + 1e-5,
                    "joint {}: sampled {} > bound {}",
                    i + 1,
                    seen[i],
                    bound[i]
                );
                // Tight: within 10% of what 20 000 random configurations reach.
                assert!(
                    bound[i] <= seen[i] * 1.10,
                    "joint {}: bound {} loose vs sampled {}",
                    i + 1,
                    bound[i],
                    seen[i]
                );
            }
        }
    }

    /// Coordinate ascent from random starts: a much closer estimate of each
    /// joint's true maximum than plain sampling, so the bound is tested
    /// where it is tightest.
    fn climbed_max(dh: &DhParams, caps: &[CapsuleSpec], tool: Option<&Tool>, joint: usize) -> f32 {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11 + joint as u64);
        let mut best = 0.0f32;
        for _ in 0..40 {
            let mut q = [0.0f32; DOF];
            for qi in &mut q {
                *qi = (rng.next_u32() as f32 / u32::MAX as f32) * 6.2 - 3.1;
            }
            let mut v = measured(dh, caps, tool, &q)[joint];
            let mut step = 0.3f32;
            while step > 1e-4 {
                let mut improved = false;
                for k in 0..DOF {
                    for dir in [-1.0f32, 1.0] {
                        let mut t = q;
                        t[k] += dir * step;
                        let w = measured(dh, caps, tool, &t)[joint];
                        if w > v {
                            (q, v, improved) = (t, w, true);
                        }
                    }
                }
                if !improved {
                    step *= 0.5;
                }
            }
            best = best.max(v);
        }
        best
    }

    #[test]
    fn bound_holds_at_local_maxima() {
        let tool = Tool {
            length: 0.15,
            radius: 0.03,
        };
        for tool in [None, Some(&tool)] {
            let bound = sweep_radii(&UR3.dh, &UR3_CAPSULES, tool);
            let climbed: Vec<f32> = (0..DOF)
                .map(|i| climbed_max(&UR3.dh, &UR3_CAPSULES, tool, i))
                .collect();
            std::println!("tool {tool:?}\n bound   {bound:?}\n climbed {climbed:?}");
            for i in 0..DOF {
                assert!(
                    climbed[i] <= bound[i] + 1e-5,
                    "joint {}: found {} > bound {}",
                    i + 1,
                    climbed[i],
                    bound[i]
                );
                assert!(
                    bound[i] <= climbed[i] * 1.05,
                    "joint {}: bound {} loose vs {}",
                    i + 1,
                    bound[i],
                    climbed[i]
                );
            }
        }
    }

    /// The per-frame bound holds for each frame's own capsules, sampled and
    /// climbed, and its maximum over the frames is `sweep_radii`.
    #[test]
    fn per_frame_bound_holds_and_sweep_radii_is_its_maximum() {
        let tool = Tool {
            length: 0.15,
            radius: 0.03,
        };
        for tool in [None, Some(&tool)] {
            let by_frame = sweep_radii_by_frame(&UR3.dh, &UR3_CAPSULES, tool);
            let whole = sweep_radii(&UR3.dh, &UR3_CAPSULES, tool);
            for i in 0..DOF {
                let m = (0..=DOF).map(|f| by_frame[f][i]).fold(0.0f32, f32::max);
                assert_eq!(m, whole[i], "joint {}", i + 1);
            }
            for (f, bound) in by_frame.iter().enumerate() {
                let caps: Vec<CapsuleSpec> = UR3_CAPSULES
                    .iter()
                    .filter(|c| c.frame as usize == f)
                    .copied()
                    .collect();
                let t = if f == DOF { tool } else { None };
                let seen = sampled_max(&UR3.dh, &caps, t, 5_000);
                for i in 0..DOF {
                    if i >= f {
                        assert_eq!(bound[i], 0.0, "joint {} moves frame {f}?", i + 1);
                    }
                    let climbed = if caps.is_empty() && t.is_none() {
                        0.0
                    } else {
                        climbed_max(&UR3.dh, &caps, t, i)
                    };
                    assert!(
                        seen[i].max(climbed) <= bound[i] + 1e-5,
                        "frame {f} joint {}: found {} > bound {}",
                        i + 1,
                        seen[i].max(climbed),
                        bound[i]
                    );
                }
            }
        }
    }

    #[test]
    fn bound_holds_for_another_model() {
        // The same capsules on a UR5 chain: the bound depends on the DH data, not on UR3 constants.
        let bound = sweep_radii(&UR5.dh, &UR3_CAPSULES, None);
        let seen = sampled_max(&UR5.dh, &UR3_CAPSULES, None, 5_000);
        for i in 0..DOF {
            assert!(
                seen[i] <= bound[i] + 1e-5,
                "joint {}: sampled {} > bound {}",
                i + 1,
                seen[i],
                bound[i]
            );
        }
    }

    #[test]
    fn wrist3_and_tool_on_the_last_axis() {
        // Joint 6 only turns capsules lying on its own axis: R6 is their radius.
        let tool = Tool {
            length: 0.1,
            radius: 0.05,
        };
        let r = sweep_radii(&UR3.dh, &UR3_CAPSULES, Some(&tool));
        assert!((r[5] - 0.05).abs() < 1e-7);
        // Without a tool: the largest radius among the data's frame-6 capsules
        // (read from the file, not from the constants under test).
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/ur3-capsules.json");
        let file = urplan_scene::RobotFile::read(std::path::Path::new(path)).unwrap();
        let on_axis = file
            .capsules
            .iter()
            .filter(|c| c.frame == 6)
            .map(|c| {
                assert!(c.p[0] == 0.0 && c.p[1] == 0.0 && c.q[0] == 0.0 && c.q[1] == 0.0);
                c.radius
            })
            .fold(0.0f32, f32::max);
        assert!(on_axis > 0.0);
        let r = sweep_radii(&UR3.dh, &UR3_CAPSULES, None);
        assert!((r[5] - on_axis).abs() < 1e-7, "{} vs {on_axis}", r[5]);
    }
}
