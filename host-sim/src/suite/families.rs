//! The seven MotionBenchMaker families at UR3 scale: one randomised member
//! (obstacles, a grasp pose, and the pocket the grasp must lie in) per call.
//!
//! Every family is built in a local frame whose origin is on the floor at
//! the middle of the object's near edge, +x pointing away from the robot
//! (into the object), z up. The local frame is placed at 0.16–0.26 m from
//! the robot's axis, at an angle of ±0.6 rad from the world's +x, and yawed
//! by a further ±0.25 rad. Every obstacle is an oriented box (tables,
//! boards, walls, plates, clutter) or a capsule (legs, posts, bars, cans).

use serde_json::{Value, json};

/// The families, in the order they are generated and reported.
pub const FAMILIES: [&str; 7] = [
    "table_pick",
    "table_under_pick",
    "box",
    "bookshelf_small",
    "bookshelf_tall",
    "bookshelf_thin",
    "cage",
];

/// The robot base, world frame, metres (identity rotation).
pub const BASE: [f64; 3] = [0.0, 0.0, 0.3];

/// A small deterministic generator (SplitMix64): the same numbers on every
/// platform and version, unlike an external crate's distributions.
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }

    /// Uniform in `0..n`.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

type M3 = [[f64; 3]; 3];

fn rz(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

fn mul(a: &M3, b: &M3) -> M3 {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

fn apply(r: &M3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|k| r[i][k] * v[k]).sum())
}

/// Rounded to 0.1 mm (positions) so that files stay short; the checks are
/// made on the file as written and read back.
fn r4(x: f64) -> f64 {
    (x * 1e4).round() / 1e4
}

fn r7(x: f64) -> f64 {
    (x * 1e7).round() / 1e7
}

/// The pocket: a box in the family's local frame; a grasp is in the pocket
/// when its flange point, expressed in that frame, lies inside it.
#[derive(Clone, Copy, Debug)]
pub struct Pocket {
    /// Local frame origin, world.
    pub origin: [f64; 3],
    /// Local frame yaw about world z, radians.
    pub yaw: f64,
    /// Minimum corner, local frame.
    pub min: [f64; 3],
    /// Maximum corner, local frame.
    pub max: [f64; 3],
}

impl Pocket {
    /// `true` when the world point `p` lies in the pocket.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        let d = [
            p[0] - self.origin[0],
            p[1] - self.origin[1],
            p[2] - self.origin[2],
        ];
        let l = apply(&rz(-self.yaw), d);
        (0..3).all(|k| l[k] >= self.min[k] && l[k] <= self.max[k])
    }
}

/// One family member: its obstacles as scene-file JSON, a grasp pose and the pocket.
pub struct Member {
    /// `boxes` entries of the scene file.
    pub boxes: Vec<Value>,
    /// `capsules` entries of the scene file.
    pub capsules: Vec<Value>,
    /// Grasp flange position, world, metres.
    pub grasp_position: [f64; 3],
    /// Grasp flange rotation, world, row-major; its z column (the tool
    /// axis) points into the pocket.
    pub grasp_rotation: M3,
    /// The region the grasp must lie in.
    pub pocket: Pocket,
}

struct Builder {
    origin: [f64; 3],
    yaw: f64,
    rot: M3,
    boxes: Vec<Value>,
    capsules: Vec<Value>,
}

impl Builder {
    fn new(rng: &mut Rng) -> Self {
        let dist = rng.range(0.16, 0.26);
        let phi = rng.range(-0.6, 0.6);
        let yaw = phi + rng.range(-0.25, 0.25);
        let origin = [BASE[0] + dist * phi.cos(), BASE[1] + dist * phi.sin(), 0.0];
        Builder {
            origin,
            yaw,
            rot: rz(yaw),
            boxes: Vec::new(),
            capsules: Vec::new(),
        }
    }

    fn world(&self, l: [f64; 3]) -> [f64; 3] {
        let v = apply(&self.rot, l);
        [0, 1, 2].map(|k| self.origin[k] + v[k])
    }

    /// An oriented box, centre and yaw (about its own z) in the local frame.
    fn obox(&mut self, name: &str, center: [f64; 3], size: [f64; 3], yaw: f64) {
        let r = mul(&self.rot, &rz(yaw));
        let c = self.world(center);
        self.boxes.push(json!({
            "name": name,
            "center": c.map(r4),
            "size": size.map(r4),
            "rotation": r.iter().flatten().map(|&x| r7(x)).collect::<Vec<_>>(),
        }));
    }

    fn capsule(&mut self, name: &str, p: [f64; 3], q: [f64; 3], radius: f64) {
        self.capsules.push(json!({
            "name": name,
            "p": self.world(p).map(r4),
            "q": self.world(q).map(r4),
            "radius": r4(radius),
        }));
    }

    /// Clutter on a surface at height `z` within `[x0, x1] × [y0, y1]`
    /// (local): upright cans (capsules) and small yawed boxes.
    fn clutter(&mut self, rng: &mut Rng, n: usize, z: f64, x: [f64; 2], y: [f64; 2]) {
        for i in 0..n {
            let (cx, cy) = (rng.range(x[0], x[1]), rng.range(y[0], y[1]));
            let h = rng.range(0.05, 0.12);
            if rng.below(2) == 0 {
                let r = rng.range(0.015, 0.03);
                self.capsule(&format!("can_{i}"), [cx, cy, z + r], [cx, cy, z + h - r], r);
            } else {
                let s = [rng.range(0.03, 0.07), rng.range(0.03, 0.07), h];
                self.obox(
                    &format!("block_{i}"),
                    [cx, cy, z + h / 2.0],
                    s,
                    rng.range(-1.5, 1.5),
                );
            }
        }
    }

    /// A grasp at local point `p` with the tool axis along local `dir`
    /// (unit), rolled by `roll` about it.
    fn finish(self, p: [f64; 3], dir: [f64; 3], roll: f64, min: [f64; 3], max: [f64; 3]) -> Member {
        let z = apply(&self.rot, dir);
        // Any unit vector perpendicular to z, then rolled.
        let helper = if z[2].abs() < 0.9 {
            [0.0, 0.0, 1.0]
        } else {
            [1.0, 0.0, 0.0]
        };
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let norm = |a: [f64; 3]| {
            let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            a.map(|x| x / n)
        };
        let x0 = norm(cross(helper, z));
        let y0 = cross(z, x0);
        let (s, c) = roll.sin_cos();
        let x = [0, 1, 2].map(|k| c * x0[k] + s * y0[k]);
        let y = cross(z, x);
        let rot = [0, 1, 2].map(|i| [x[i], y[i], z[i]]);
        Member {
            grasp_position: self.world(p).map(r4),
            grasp_rotation: rot,
            pocket: Pocket {
                origin: self.origin,
                yaw: self.yaw,
                min,
                max,
            },
            boxes: self.boxes,
            capsules: self.capsules,
        }
    }
}

fn tilted(dir: [f64; 3], rng: &mut Rng, amount: f64) -> [f64; 3] {
    let d = [
        dir[0] + rng.range(-amount, amount),
        dir[1] + rng.range(-amount, amount),
        dir[2] + rng.range(-amount, amount),
    ];
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    d.map(|x| x / n)
}

/// A table (top slab and four capsule legs) with clutter on it; returns its
/// top height, thickness, depth and width.
fn table(b: &mut Builder, rng: &mut Rng, h: [f64; 2]) -> (f64, f64, f64, f64) {
    let (d, w) = (rng.range(0.35, 0.5), rng.range(0.5, 0.8));
    let t = rng.range(0.02, 0.05);
    let top = rng.range(h[0], h[1]);
    b.obox("table_top", [d / 2.0, 0.0, top - t / 2.0], [d, w, t], 0.0);
    for (i, (x, y)) in [(0.03, -1.0), (0.03, 1.0), (d - 0.03, -1.0), (d - 0.03, 1.0)]
        .into_iter()
        .enumerate()
    {
        let y = y * (w / 2.0 - 0.03);
        b.capsule(&format!("leg_{i}"), [x, y, 0.02], [x, y, top - t], 0.02);
    }
    (top, t, d, w)
}

/// One member of `family` (an index into [`FAMILIES`]).
pub fn member(family: usize, rng: &mut Rng) -> Member {
    let mut b = Builder::new(rng);
    match FAMILIES[family] {
        "table_pick" => {
            let (top, _, d, w) = table(&mut b, rng, [0.12, 0.28]);
            let n = 3 + rng.below(3);
            b.clutter(
                rng,
                n,
                top,
                [0.04, d - 0.05],
                [-w / 2.0 + 0.05, w / 2.0 - 0.05],
            );
            // The target: a can between the others, grasped from above.
            let (tx, ty, h) = (
                rng.range(0.06, 0.2),
                rng.range(-0.15, 0.15),
                rng.range(0.06, 0.12),
            );
            b.capsule(
                "target",
                [tx, ty, top + 0.02],
                [tx, ty, top + h - 0.02],
                0.02,
            );
            let p = [tx, ty, top + h + rng.range(0.03, 0.07)];
            let dir = tilted([0.0, 0.0, -1.0], rng, 0.25);
            b.finish(
                p,
                dir,
                rng.range(-3.1, 3.1),
                [0.0, -w / 2.0, top],
                [d, w / 2.0, top + 0.25],
            )
        }
        "table_under_pick" => {
            let (top, t, d, w) = table(&mut b, rng, [0.32, 0.42]);
            let n = 2 + rng.below(3);
            b.clutter(
                rng,
                n,
                top,
                [0.04, d - 0.05],
                [-w / 2.0 + 0.05, w / 2.0 - 0.05],
            );
            let under = top - t;
            let p = [
                rng.range(0.04, 0.1),
                rng.range(-0.15, 0.15),
                under - rng.range(0.06, 0.12),
            ];
            let dir = tilted([1.0, 0.0, 0.0], rng, 0.2);
            b.finish(
                p,
                dir,
                rng.range(-3.1, 3.1),
                [0.0, -w / 2.0, 0.0],
                [d, w / 2.0, under],
            )
        }
        "box" => {
            let (l, w) = (rng.range(0.22, 0.3), rng.range(0.22, 0.32));
            let (hw, tw) = (rng.range(0.1, 0.16), rng.range(0.01, 0.02));
            let z0 = rng.range(0.0, 0.15);
            if z0 > 0.0 {
                b.obox(
                    "pedestal",
                    [l / 2.0, 0.0, z0 / 2.0],
                    [l * 0.8, w * 0.8, z0],
                    0.0,
                );
            }
            b.obox("bin_bottom", [l / 2.0, 0.0, z0 + tw / 2.0], [l, w, tw], 0.0);
            let zt = z0 + hw;
            let zc = z0 + hw / 2.0;
            b.obox("bin_near", [tw / 2.0, 0.0, zc], [tw, w, hw], 0.0);
            b.obox("bin_far", [l - tw / 2.0, 0.0, zc], [tw, w, hw], 0.0);
            b.obox(
                "bin_left",
                [l / 2.0, w / 2.0 - tw / 2.0, zc],
                [l, tw, hw],
                0.0,
            );
            b.obox(
                "bin_right",
                [l / 2.0, -w / 2.0 + tw / 2.0, zc],
                [l, tw, hw],
                0.0,
            );
            let n = 1 + rng.below(2);
            b.clutter(
                rng,
                n,
                z0 + tw,
                [0.05, l - 0.05],
                [-w / 2.0 + 0.05, w / 2.0 - 0.05],
            );
            let p = [
                rng.range(0.08, l - 0.08),
                rng.range(-w / 2.0 + 0.08, w / 2.0 - 0.08),
                zt - rng.range(0.0, 0.04),
            ];
            let dir = tilted([0.0, 0.0, -1.0], rng, 0.3);
            b.finish(
                p,
                dir,
                rng.range(-3.1, 3.1),
                [tw, -w / 2.0 + tw, z0 + tw],
                [l - tw, w / 2.0 - tw, zt],
            )
        }
        fam @ ("bookshelf_small" | "bookshelf_tall" | "bookshelf_thin") => {
            let (levels, gap, thick) = match fam {
                "bookshelf_small" => (3, [0.2, 0.26], [0.015, 0.03]),
                "bookshelf_tall" => (6, [0.18, 0.24], [0.015, 0.03]),
                _ => (5, [0.15, 0.2], [0.005, 0.01]),
            };
            let (d, w) = (rng.range(0.2, 0.3), rng.range(0.4, 0.7));
            let ts = rng.range(0.015, 0.03);
            let z0 = rng.range(0.0, 0.12);
            let mut boards = vec![z0];
            for _ in 0..levels {
                let last = *boards.last().unwrap_or(&z0);
                boards.push(last + rng.range(gap[0], gap[1]));
            }
            let height = boards[levels] + 0.02;
            for (i, &z) in boards.iter().enumerate() {
                let t = rng.range(thick[0], thick[1]);
                b.obox(
                    &format!("board_{i}"),
                    [d / 2.0, 0.0, z + t / 2.0],
                    [d, w, t],
                    0.0,
                );
            }
            b.obox(
                "side_left",
                [d / 2.0, w / 2.0 + ts / 2.0, height / 2.0],
                [d, ts, height],
                0.0,
            );
            b.obox(
                "side_right",
                [d / 2.0, -w / 2.0 - ts / 2.0, height / 2.0],
                [d, ts, height],
                0.0,
            );
            b.obox(
                "back",
                [d + ts / 2.0, 0.0, height / 2.0],
                [ts, w + 2.0 * ts, height],
                0.0,
            );
            // The shelf level to reach into: one whose middle the UR3 reaches.
            let reachable: Vec<usize> = (0..levels)
                .filter(|&i| {
                    let mid = 0.5 * (boards[i] + boards[i + 1]);
                    (0.12..0.6).contains(&mid)
                })
                .collect();
            let k = if reachable.is_empty() {
                0
            } else {
                reachable[rng.below(reachable.len())]
            };
            let (lo, hi) = (boards[k] + thick[1], boards[k + 1]);
            let n = 1 + rng.below(2);
            b.clutter(
                rng,
                n,
                lo,
                [0.1, d - 0.04],
                [-w / 2.0 + 0.04, w / 2.0 - 0.04],
            );
            let p = [
                rng.range(0.03, 0.09),
                rng.range(-w / 2.0 + 0.1, w / 2.0 - 0.1),
                0.5 * (lo + hi) + rng.range(-0.02, 0.02),
            ];
            let dir = tilted([1.0, 0.0, 0.0], rng, 0.2);
            b.finish(
                p,
                dir,
                rng.range(-3.1, 3.1),
                [0.0, -w / 2.0, lo],
                [d, w / 2.0, hi],
            )
        }
        _ => {
            // cage: top and bottom plates, four corner posts, bars on three sides.
            let (d, w) = (rng.range(0.26, 0.34), rng.range(0.3, 0.4));
            let (z0, h) = (rng.range(0.1, 0.22), rng.range(0.22, 0.3));
            let t = 0.015;
            b.obox("cage_bottom", [d / 2.0, 0.0, z0 - t / 2.0], [d, w, t], 0.0);
            b.obox("cage_top", [d / 2.0, 0.0, z0 + h + t / 2.0], [d, w, t], 0.0);
            if z0 > 0.03 {
                b.capsule("stand", [d / 2.0, 0.0, 0.02], [d / 2.0, 0.0, z0 - t], 0.02);
            }
            let r = rng.range(0.006, 0.012);
            for (i, (x, y)) in [(0.0, -1.0), (0.0, 1.0), (d, -1.0), (d, 1.0)]
                .into_iter()
                .enumerate()
            {
                let y = y * w / 2.0;
                b.capsule(&format!("post_{i}"), [x, y, z0], [x, y, z0 + h], r);
            }
            let zb = z0 + h * rng.range(0.4, 0.6);
            b.capsule("bar_left", [0.0, w / 2.0, zb], [d, w / 2.0, zb], r);
            b.capsule("bar_right", [0.0, -w / 2.0, zb], [d, -w / 2.0, zb], r);
            b.capsule("bar_back", [d, -w / 2.0, zb], [d, w / 2.0, zb], r);
            b.capsule("bar_back_v", [d, 0.0, z0], [d, 0.0, z0 + h], r);
            let p = [
                rng.range(0.06, 0.14),
                rng.range(-w / 2.0 + 0.1, w / 2.0 - 0.1),
                z0 + h * rng.range(0.4, 0.6),
            ];
            let dir = tilted([1.0, 0.0, 0.0], rng, 0.2);
            b.finish(
                p,
                dir,
                rng.range(-3.1, 3.1),
                [0.0, -w / 2.0, z0],
                [d, w / 2.0, z0 + h],
            )
        }
    }
}
