//! The self-collision pairs: which capsule pairs are never checked.
//!
//! The policy, per pair of capsules on DH frames `a ≤ b`:
//! - same frame (one rigid body: the links joined by fixed joints): ignored,
//!   their distance never changes, so a check could only report a constant;
//! - adjacent frames (`b = a + 1`, the links either side of one joint):
//!   ignored, they touch at the joint;
//! - in contact at every sampled configuration: ignored (checking it would
//!   make every configuration invalid);
//! - every other pair is checked. A pair is never dropped because sampling
//!   never saw it collide: that is MoveIt's setup assistant's shortcut, and
//!   sampling cannot prove a pair safe.

use nalgebra::Point3;
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;

use crate::chain::{Chain, DOF};
use crate::geom::{Capsule, segment_segment_distance};

/// Why a pair is not checked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Ignored {
    /// Both capsules are on one DH frame.
    SameBody,
    /// On adjacent DH frames.
    Adjacent,
    /// Overlapping at every sampled configuration.
    AlwaysInContact,
}

/// A capsule with its DH frame, as the pair choice needs it.
#[derive(Clone, Copy, Debug)]
pub struct Placed {
    /// DH frame 0..=6.
    pub frame: usize,
    /// The capsule in that frame (the stored f32 values).
    pub capsule: Capsule,
}

/// Every pair `(i, j)`, `i < j`, that is not checked, and why; sampled at
/// `samples` configurations within the chain's limits (seeded).
pub fn ignored_pairs(
    chain: &Chain,
    caps: &[Placed],
    samples: usize,
) -> Vec<(usize, usize, Ignored)> {
    let n = caps.len();
    let mut out = Vec::new();
    let mut candidates = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (
                caps[i].frame.min(caps[j].frame),
                caps[i].frame.max(caps[j].frame),
            );
            if a == b {
                out.push((i, j, Ignored::SameBody));
            } else if b == a + 1 {
                out.push((i, j, Ignored::Adjacent));
            } else {
                candidates.push((i, j));
            }
        }
    }
    let mut always = vec![true; candidates.len()];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x9a1f5);
    for _ in 0..samples {
        if !always.iter().any(|&x| x) {
            break;
        }
        let q: [f64; DOF] = chain.random_q(&mut rng);
        let f = chain.dh.frames(&q);
        let world: Vec<(Point3<f64>, Point3<f64>)> = caps
            .iter()
            .map(|c| (f[c.frame] * c.capsule.p, f[c.frame] * c.capsule.q))
            .collect();
        for (k, &(i, j)) in candidates.iter().enumerate() {
            if !always[k] {
                continue;
            }
            let d = segment_segment_distance(&world[i].0, &world[i].1, &world[j].0, &world[j].1);
            if d >= caps[i].capsule.radius + caps[j].capsule.radius {
                always[k] = false;
            }
        }
    }
    for (k, &(i, j)) in candidates.iter().enumerate() {
        if always[k] {
            out.push((i, j, Ignored::AlwaysInContact));
        }
    }
    out.sort_by_key(|&(i, j, _)| (i, j));
    out
}
