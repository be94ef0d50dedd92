//! A tree's node coordinates, kept in k-d order for an exact nearest-node
//! search: balanced k-d trees over blocks of the nodes in insertion order
//! (Bentley & Saxe's logarithmic method), in flat arrays of `N` and a box
//! a block.
//!
//! Nodes are grouped in units of [`UNIT`] consecutive ids. Nodes
//! `0..indexed` form blocks of `2ʲ` units, one per set bit `j` of
//! `indexed / UNIT`, largest (oldest) first; the newest nodes, fewer than
//! a unit, are the tail. When the tail fills a unit, the blocks it
//! completes with are rebuilt as one (a binary carry), so every node is
//! rebuilt at most log₂(N/UNIT) times and no block unbalances, whatever
//! order the planner adds nodes in.
//!
//! A block of ids `lo..hi` occupies the slots `lo..hi` of `at` (`id` and
//! `slot` map slots and ids both ways; a tail node sits in the slot of its
//! id): slot `lo` holds one node on its own, the apex, and the slots
//! `lo+1..hi` a complete k-d tree: a range longer than [`LEAF`] is the
//! node in slot `mid = (lo+hi)/2` and the two ranges `lo..mid` and
//! `mid+1..hi`, split on the coordinate `k = split[mid]` of the range's
//! widest spread: every node of `lo..mid` at most `at[mid][k]`, every node
//! of `mid+1..hi` at least it. Every leaf holds exactly [`LEAF`] nodes in
//! consecutive slots, scanned [`LANES`] side by side (which the compiler
//! turns into SIMD on the host). Block `j` also keeps its bounding box,
//! `boxes[j]`.
//!
//! The search is exact in `f32`: it finds the node of least
//! [`distance_squared`], the lowest id among equal ones, as a scan in id
//! order with a strict `<` does, because a subtree is skipped only when a
//! lower bound that the very same `f32` expression gives is above the best
//! so far (see [`Points::nearest`]).

use super::NodeId;
use crate::space::distance_squared;

/// Nodes a leaf holds.
const LEAF: usize = 16;

/// Nodes a unit holds: a block of `2ʲ` units is an apex and a complete
/// tree of `2ʲ` leaves and `2ʲ − 1` split nodes.
const UNIT: usize = LEAF + 1;

/// Trees below this many nodes are only scanned: below it, the scan's few
/// distances cost less than building and descending blocks. A power of
/// two times [`UNIT`].
pub(super) const INDEX_FROM: usize = 4 * UNIT;

/// Blocks at most: one per bit of `N / UNIT` for `N ≤ 65 535`.
const BLOCKS: usize = (usize::BITS - (65_535 / UNIT).leading_zeros()) as usize;

/// Nodes whose distances [`Points::scan`] computes side by side.
const LANES: usize = 4;

const _: () = assert!(INDEX_FROM.is_multiple_of(UNIT) && (INDEX_FROM / UNIT).is_power_of_two());
const _: () = assert!(LEAF.is_multiple_of(LANES));

/// Up to `N` points of dimension `D` by id, stored in k-d order: `4·D + 5`
/// bytes a point, a box of `8·D` bytes for each of the [`BLOCKS`] blocks,
/// and two words.
#[derive(Clone, Debug)]
pub(super) struct Points<const D: usize, const N: usize> {
    /// The coordinates, by slot.
    at: [[f32; D]; N],
    /// The id of the point in each slot.
    id: [NodeId; N],
    /// The slot of each id.
    slot: [NodeId; N],
    /// The split coordinate of the slot range whose middle is this slot.
    split: [u8; N],
    /// Block `j`'s bounding box: the least and the greatest of each
    /// coordinate.
    boxes: [[[f32; D]; 2]; BLOCKS],
    /// Points held.
    len: usize,
    /// Points `0..indexed` are in blocks; a multiple of [`UNIT`].
    indexed: usize,
    /// A point has a NaN coordinate: no order to split by, so every point
    /// is scanned until they are cleared (the planner never adds one).
    nan: bool,
}

/// [`Points::nearest_with`]: the exact search.
const EXACT: u8 = 0;
/// [`Points::nearest_with`] sabotaged: the bound one ulp high, so a
/// subtree whose bound only ties the best is skipped.
const BOUND_ULP_HIGH: u8 = 1;
/// [`Points::nearest_with`] sabotaged: each split's offset one ulp high.
const OFFSET_ULP_HIGH: u8 = 2;

/// The best point so far, kept in [`LANES`] lanes: lane `l` holds the
/// least squared distance `ds[l]` offered to it, with the lowest id
/// `ids[l]` among equal ones (`i32::MAX`, above every id, while there is
/// none); `d` is the least of the `ds`.
#[derive(Clone, Copy)]
struct Best {
    ds: [f32; LANES],
    ids: [i32; LANES],
    d: f32,
}

impl Best {
    const NONE: Self = Self {
        ds: [f32::INFINITY; LANES],
        ids: [i32::MAX; LANES],
        d: f32::INFINITY,
    };

    /// Takes point `id` at squared distance `d` into lane 0 if it is
    /// nearer than that lane's, or as near with a lower id.
    #[inline(always)]
    fn offer(&mut self, d: f32, id: NodeId) {
        let id = id as i32;
        if d < self.ds[0] || (d == self.ds[0] && id < self.ids[0]) {
            self.ds[0] = d;
            self.ids[0] = id;
            if d < self.d {
                self.d = d;
            }
        }
    }

    /// The least squared distance of the lanes, the lowest id among equal
    /// ones: what one strict `<` in id order over every point offered
    /// would keep; `None` unless it is below `+∞`.
    fn result(&self) -> Option<NodeId> {
        let (mut d, mut id) = (self.ds[0], self.ids[0]);
        for l in 1..LANES {
            if self.ds[l] < d || (self.ds[l] == d && self.ids[l] < id) {
                d = self.ds[l];
                id = self.ids[l];
            }
        }
        (d < f32::INFINITY).then_some(id as NodeId)
    }
}

impl<const D: usize, const N: usize> Points<D, N> {
    /// No points.
    pub(super) const fn new() -> Self {
        Self {
            at: [[0.0; D]; N],
            id: [0; N],
            slot: [0; N],
            split: [0; N],
            boxes: [[[0.0; D]; 2]; BLOCKS],
            len: 0,
            indexed: 0,
            nan: false,
        }
    }

    /// Points held.
    pub(super) fn len(&self) -> usize {
        self.len
    }

    /// Forgets every point.
    pub(super) fn clear(&mut self) {
        self.len = 0;
        self.indexed = 0;
        self.nan = false;
    }

    /// The point `id`.
    ///
    /// # Panics
    /// If `id` is not below [`Points::len`].
    pub(super) fn get(&self, id: NodeId) -> &[f32; D] {
        &self.at[self.slot[..self.len][id as usize] as usize]
    }

    /// Adds `q` as the point `len()`; gives it back when full. From
    /// [`INDEX_FROM`] points on, builds the blocks the tail completes.
    pub(super) fn push(&mut self, q: [f32; D]) -> Result<NodeId, [f32; D]> {
        let n = self.len;
        if n >= N {
            return Err(q);
        }
        self.at[n] = q;
        self.id[n] = n as NodeId;
        self.slot[n] = n as NodeId;
        self.len = n + 1;
        if q.iter().any(|x| x.is_nan()) {
            self.nan = true;
        }
        if !self.nan && D > 0 && self.len >= INDEX_FROM {
            while self.len - self.indexed >= UNIT {
                self.carry();
            }
        }
        Ok(n as NodeId)
    }

    /// Makes the next [`UNIT`] tail points a block, with every block
    /// smaller than the one that results.
    fn carry(&mut self) {
        let end = self.indexed + UNIT;
        let j = (end / UNIT).trailing_zeros() as usize;
        let lo = end - (UNIT << j);
        let mut b = [[f32::INFINITY; D], [f32::NEG_INFINITY; D]];
        for p in &self.at[lo..end] {
            for k in 0..D {
                if p[k] < b[0][k] {
                    b[0][k] = p[k];
                }
                if p[k] > b[1][k] {
                    b[1][k] = p[k];
                }
            }
        }
        if let Some(slot) = self.boxes.get_mut(j) {
            *slot = b;
        }
        self.build(lo + 1, end);
        for s in lo..end {
            self.slot[self.id[s] as usize] = s as NodeId;
        }
        self.indexed = end;
    }

    /// Orders the slots `lo..hi` into a k-d tree: splits at the middle on
    /// the coordinate of widest spread (the first such among the first 256).
    fn build(&mut self, lo: usize, hi: usize) {
        if hi - lo <= LEAF {
            return;
        }
        let mut min = [f32::INFINITY; D];
        let mut max = [f32::NEG_INFINITY; D];
        for p in &self.at[lo..hi] {
            for j in 0..D {
                if p[j] < min[j] {
                    min[j] = p[j];
                }
                if p[j] > max[j] {
                    max[j] = p[j];
                }
            }
        }
        let mut k = 0;
        let mut widest = f32::NEG_INFINITY;
        for j in 0..D.min(256) {
            let w = max[j] - min[j];
            if w > widest {
                widest = w;
                k = j;
            }
        }
        let mid = lo + (hi - lo) / 2;
        select(&mut self.at[lo..hi], &mut self.id[lo..hi], mid - lo, k);
        self.split[mid] = k as u8;
        // The median stays in `mid`, so its coordinate stays the split's.
        self.build(lo, mid);
        self.build(mid + 1, hi);
    }

    /// The point nearest to `q`, exactly as a scan in id order with a
    /// strict `<` finds it: of least [`distance_squared`], the lowest id
    /// among equal ones; `None` when no squared distance is below `+∞` (no
    /// points, a NaN in `q`).
    ///
    /// Why it is exact: rounding is monotonic, so for a point `p` on the
    /// far side of a plane `s` on coordinate `k` from `q` (`p[k] ≥ s ≥ q[k]`
    /// or `p[k] ≤ s ≤ q[k]`), `|fl(p[k] − q[k])| ≥ |fl(s − q[k])|`; squaring
    /// and summing non-negative terms in order are monotonic too, so
    /// `distance_squared(p, q)` is at least `distance_squared(off, 0)`,
    /// where `off[j]` is the largest such `|fl(s − q[j])|` over the planes
    /// that bound the subtree (its block's box, the splits passed on their
    /// far side), 0 where there is none. A subtree is skipped only when
    /// that bound is strictly above the best squared distance so far, so
    /// every point that could equal it, and win by a lower id, is seen.
    pub(super) fn nearest(&self, q: &[f32; D]) -> Option<NodeId> {
        self.nearest_with::<EXACT>(q)
    }

    /// [`Points::nearest`], or with its bound sabotaged (`SABOTAGE`, tests
    /// only: the property test must see the difference).
    fn nearest_with<const SABOTAGE: u8>(&self, q: &[f32; D]) -> Option<NodeId> {
        let mut best = Best::NONE;
        if self.nan {
            // Blocks built before the NaN came keep their slots' order.
            self.scan::<false>(0, self.len, q, &mut best);
            return best.result();
        }
        let mut lo = 0;
        let mut units = self.indexed / UNIT;
        while units > 0 {
            let j = (usize::BITS - 1 - units.leading_zeros()) as usize;
            let size = UNIT << j;
            units -= 1 << j;
            let mut off = [0.0; D];
            if let Some([min, max]) = self.boxes.get(j) {
                for k in 0..D {
                    off[k] = if q[k] < min[k] {
                        min[k] - q[k]
                    } else if q[k] > max[k] {
                        q[k] - max[k]
                    } else {
                        0.0
                    };
                }
            }
            if !(bound::<D, SABOTAGE>(&off) > best.d) {
                best.offer(distance_squared(&self.at[lo], q), self.id[lo]);
                self.search::<SABOTAGE>(q, lo + 1, lo + size, &mut off, &mut best);
            }
            lo += size;
        }
        self.scan::<true>(lo, self.len, q, &mut best);
        best.result()
    }

    fn search<const SABOTAGE: u8>(
        &self,
        q: &[f32; D],
        lo: usize,
        hi: usize,
        off: &mut [f32; D],
        best: &mut Best,
    ) {
        if hi - lo <= LEAF {
            self.scan::<false>(lo, hi, q, best);
            return;
        }
        let mid = lo + (hi - lo) / 2;
        let k = self.split[mid] as usize;
        let p = &self.at[mid];
        best.offer(distance_squared(p, q), self.id[mid]);
        let s = p[k];
        let (near, far) = if q[k] < s {
            ((lo, mid), (mid + 1, hi))
        } else {
            ((mid + 1, hi), (lo, mid))
        };
        self.search::<SABOTAGE>(q, near.0, near.1, off, best);
        let old = off[k];
        let mut a = (s - q[k]).abs();
        if SABOTAGE == OFFSET_ULP_HIGH {
            a = a.next_up();
        }
        if a > old {
            off[k] = a;
        }
        if !(bound::<D, SABOTAGE>(off) > best.d) {
            self.search::<SABOTAGE>(q, far.0, far.1, off, best);
        }
        off[k] = old;
    }

    /// Offers `best` the points in slots `lo..hi`: [`LANES`] consecutive
    /// slots side by side, slot `s` into lane `s − lo mod LANES`, then the
    /// last few into lane 0. `IN_ORDER`: the slots are the tail's (each
    /// holds its own id) and above every id offered before, so a strict
    /// `<` alone keeps the lowest id among equal distances in a lane.
    fn scan<const IN_ORDER: bool>(&self, lo: usize, hi: usize, q: &[f32; D], best: &mut Best) {
        let (Some(at), Some(ids)) = (self.at.get(lo..hi), self.id.get(lo..hi)) else {
            return;
        };
        // The lanes in locals, not behind `best`: so they stay in registers.
        let (mut bd, mut bi) = (best.ds, best.ids);
        let mut base = lo as i32;
        for (p, id) in at.chunks_exact(LANES).zip(ids.chunks_exact(LANES)) {
            // Coordinate-major, so that each step is one vector operation
            // over the lanes; per lane it is the very sum of
            // `distance_squared`, term by term.
            let mut d = [0.0f32; LANES];
            for j in 0..D {
                for l in 0..LANES {
                    let t = p[l][j] - q[j];
                    d[l] += t * t;
                }
            }
            for l in 0..LANES {
                let i = if IN_ORDER {
                    base + l as i32
                } else {
                    id[l] as i32
                };
                // `|` and `&`, not `||` and `&&`: a select per lane, no branch.
                let take = if IN_ORDER {
                    d[l] < bd[l]
                } else {
                    (d[l] < bd[l]) | ((d[l] == bd[l]) & (i < bi[l]))
                };
                bd[l] = if take { d[l] } else { bd[l] };
                bi[l] = if take { i } else { bi[l] };
            }
            base += LANES as i32;
        }
        best.ds = bd;
        best.ids = bi;
        let rest = at.len() - at.len() % LANES;
        for (p, &i) in at[rest..].iter().zip(&ids[rest..]) {
            best.offer(distance_squared(p, q), i);
        }
        let mut m = best.ds[0];
        for &d in &best.ds[1..] {
            if d < m {
                m = d;
            }
        }
        best.d = m;
    }
}

/// The lower bound `distance_squared(off, 0)` on the squared distance of
/// every point beyond the planes at distances `off` (see
/// [`Points::nearest`]), or sabotaged.
#[inline(always)]
fn bound<const D: usize, const SABOTAGE: u8>(off: &[f32; D]) -> f32 {
    let b = distance_squared(off, &[0.0; D]);
    if SABOTAGE == BOUND_ULP_HIGH {
        b.next_up()
    } else {
        b
    }
}

/// Hoare's FIND (as Wirth writes it) on the `k`-th coordinates of `at`,
/// swapping `ids` along: afterwards `at[m][k]` is at least every such
/// coordinate before it and at most every one after it. No NaN allowed.
fn select<const D: usize>(at: &mut [[f32; D]], ids: &mut [NodeId], m: usize, k: usize) {
    if m >= at.len() || ids.len() != at.len() {
        return;
    }
    let (mut l, mut r) = (0, at.len() - 1);
    while l < r {
        let x = at[m][k];
        let (mut i, mut j) = (l, r);
        loop {
            // The pivot, then the elements just swapped, stop both scans
            // inside `l..=r`.
            while at[i][k] < x {
                i += 1;
            }
            while x < at[j][k] {
                j -= 1;
            }
            if i <= j {
                at.swap(i, j);
                ids.swap(i, j);
                i += 1;
                if j == 0 {
                    break;
                }
                j -= 1;
            }
            if i > j {
                break;
            }
        }
        if j < m {
            l = i;
        }
        if m < i {
            r = j;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::Tree;
    use super::*;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

    impl<const D: usize, const N: usize> Points<D, N> {
        /// Checks the slots: `id` and `slot` invert each other, every block
        /// holds its own ids in k-d order (each split's left range at most,
        /// its right range at least the split value) inside its box, and
        /// the tail sits in the slots of its ids.
        fn check_order(&self) -> Result<(), String> {
            for s in 0..self.len {
                if self.slot[self.id[s] as usize] as usize != s {
                    return Err(format!("slot {s} and id {} disagree", self.id[s]));
                }
                if s >= self.indexed && self.id[s] as usize != s {
                    return Err(format!("tail slot {s} holds id {}", self.id[s]));
                }
            }
            let mut lo = 0;
            let mut units = self.indexed / UNIT;
            while units > 0 {
                let j = usize::BITS - 1 - units.leading_zeros();
                let size = UNIT << j;
                let mut ids: std::vec::Vec<_> = self.id[lo..lo + size].to_vec();
                ids.sort();
                if ids.iter().enumerate().any(|(i, &id)| id as usize != lo + i) {
                    return Err(format!("block {lo}..{} holds other ids", lo + size));
                }
                self.check_range(lo + 1, lo + size)?;
                let [min, max] = self.boxes[j as usize];
                for p in &self.at[lo..lo + size] {
                    if (0..D).any(|k| !(p[k] >= min[k] && p[k] <= max[k])) {
                        return Err(format!("{p:?} outside its block's box"));
                    }
                }
                lo += size;
                units -= 1 << j;
            }
            Ok(())
        }

        fn check_range(&self, lo: usize, hi: usize) -> Result<(), String> {
            if hi - lo <= LEAF {
                return if hi - lo == LEAF {
                    Ok(())
                } else {
                    Err(format!("leaf {lo}..{hi}"))
                };
            }
            let mid = lo + (hi - lo) / 2;
            let k = self.split[mid] as usize;
            let s = self.at[mid][k];
            let key = |i: usize| self.at[i][k];
            if (lo..mid).any(|i| key(i) > s) || (mid..hi).any(|i| key(i) < s) {
                return Err(format!("slots {lo}..{hi} are not split at {s} on {k}"));
            }
            self.check_range(lo, mid)?;
            self.check_range(mid + 1, hi)
        }
    }

    /// One step of building and querying a tree as the planner does.
    #[derive(Clone, Debug)]
    enum Op<const D: usize> {
        /// EXTEND: a new node `step` from the nearest node towards `target`
        /// (all of the way when nearer), under it.
        Extend { target: [f32; D], step: f32 },
        /// A node at `q` under an existing node.
        Add { q: [f32; D], parent: f32 },
        /// A copy of an existing node, coordinate `j` moved by `ulps` (0:
        /// a duplicate).
        Copy { of: f32, j: usize, ulps: i8 },
        /// A copy of an existing node with coordinate `j` NaN (the tree is
        /// scanned until it is cleared).
        Nan { of: f32, j: usize },
        /// A query anywhere.
        Query { q: [f32; D] },
        /// A query at an existing node, coordinate `j` [`moved`] by `by`.
        QueryAt { of: f32, j: usize, by: i8 },
        /// A query half-way between two nodes (equidistant on the grid).
        QueryMid { a: f32, b: f32 },
        /// Empties the tree.
        Clear,
    }

    /// Coordinates that make ties: half-integers (exact in every sum
    /// here), signed zeros, and arbitrary values in the joint range.
    fn coord() -> impl Strategy<Value = f32> {
        prop_oneof![
            4 => (-6i32..=6).prop_map(|k| k as f32 * 0.5),
            1 => Just(-0.0f32),
            4 => -7.0f32..7.0,
        ]
    }

    /// Anywhere, or on a coarse grid in a plane of the first two
    /// coordinates (where a node on a split plane often ties a query).
    fn point<const D: usize>() -> impl Strategy<Value = [f32; D]> {
        let flat = proptest::array::uniform2((-2i32..=2).prop_map(|k| k as f32 * 0.5))
            .prop_map(|[a, b]| core::array::from_fn(|j| [a, b].get(j).copied().unwrap_or(0.0)));
        prop_oneof![1 => proptest::array::uniform::<_, D>(coord()), 1 => flat]
    }

    fn op<const D: usize>() -> impl Strategy<Value = Op<D>> {
        let frac = 0.0f32..1.0;
        prop_oneof![
            60 => (point::<D>(), prop_oneof![Just(0.5f32), Just(1.0), 0.01f32..3.0])
                .prop_map(|(target, step)| Op::Extend { target, step }),
            40 => (point::<D>(), frac.clone()).prop_map(|(q, parent)| Op::Add { q, parent }),
            20 => (frac.clone(), 0..D, -1i8..=1).prop_map(|(of, j, ulps)| Op::Copy { of, j, ulps }),
            1 => (frac.clone(), 0..D).prop_map(|(of, j)| Op::Nan { of, j }),
            30 => point::<D>().prop_map(|q| Op::Query { q }),
            30 => (frac.clone(), 0..D, -2i8..=2).prop_map(|(of, j, by)| Op::QueryAt { of, j, by }),
            30 => (frac.clone(), frac).prop_map(|(a, b)| Op::QueryMid { a, b }),
            10 => Just(Op::Clear),
        ]
    }

    /// `x` moved by `by`: ±1 an ulp, ±2 a quarter (half-way to the next
    /// grid value: a tie between two nodes on the grid), 0 not at all.
    fn moved(x: f32, by: i8) -> f32 {
        match by {
            -2 => x - 0.25,
            -1 => x.next_down(),
            1 => x.next_up(),
            2 => x + 0.25,
            _ => x,
        }
    }

    /// Runs `ops` on a tree and compares the index (sabotaged unless
    /// `SABOTAGE` is [`EXACT`]) with the scan on every query and every
    /// EXTEND.
    fn run<const D: usize, const N: usize, const SABOTAGE: u8>(
        tree: &mut Tree<D, N>,
        ops: &[Op<D>],
    ) -> Result<(), TestCaseError> {
        tree.clear();
        let pick = |t: &Tree<D, N>, f: f32| ((f * t.len() as f32) as usize).min(t.len() - 1);
        for op in ops {
            let query = match *op {
                Op::Extend { target, .. } | Op::Query { q: target } => Some(target),
                Op::QueryAt { of, j, by } if !tree.is_empty() => {
                    let mut q = *tree.node(pick(tree, of) as NodeId);
                    q[j] = moved(q[j], by);
                    Some(q)
                }
                Op::QueryMid { a, b } if !tree.is_empty() => {
                    let (a, b) = (
                        tree.node(pick(tree, a) as NodeId),
                        tree.node(pick(tree, b) as NodeId),
                    );
                    Some(core::array::from_fn(|j| 0.5 * (a[j] + b[j])))
                }
                _ => None,
            };
            if let Some(q) = query {
                let got = if SABOTAGE == EXACT {
                    tree.nearest(&q)
                } else {
                    tree.points.nearest_with::<SABOTAGE>(&q)
                };
                let want = tree.nearest_by_scan(&q);
                prop_assert_eq!(got, want, "query {:?} on {} nodes", q, tree.len());
            }
            match *op {
                Op::Extend { target, step } => {
                    if let Some(near) = tree.nearest_by_scan(&target) {
                        let from = *tree.node(near);
                        let d = libm::sqrtf(distance_squared(&from, &target));
                        let t = if d <= step { 1.0 } else { step / d };
                        let q = core::array::from_fn(|j| from[j] + t * (target[j] - from[j]));
                        let _ = tree.add(q, 0.0, near);
                    } else {
                        let _ = tree.add_root(target, 0.0);
                    }
                }
                Op::Add { q, parent } => {
                    let p = if tree.is_empty() {
                        0
                    } else {
                        pick(tree, parent)
                    };
                    let _ = tree.add(q, 0.0, p as NodeId);
                }
                Op::Copy { of, j, ulps } if !tree.is_empty() => {
                    let p = pick(tree, of) as NodeId;
                    let mut q = *tree.node(p);
                    q[j] = moved(q[j], ulps);
                    let _ = tree.add(q, 0.0, p);
                }
                Op::Nan { of, j } if !tree.is_empty() => {
                    let p = pick(tree, of) as NodeId;
                    let mut q = *tree.node(p);
                    q[j] = f32::NAN;
                    let _ = tree.add(q, 0.0, p);
                }
                Op::Clear => tree.clear(),
                _ => {}
            }
            tree.points.check_order().map_err(TestCaseError::fail)?;
        }
        Ok(())
    }

    fn ops<const D: usize>(most: usize) -> impl Strategy<Value = std::vec::Vec<Op<D>>> {
        proptest::collection::vec(op::<D>(), 0..most)
    }

    /// Nodes on a coarse grid in three coordinates (many
    /// duplicates) and queries on the grid of half its spacing: the
    /// exact ties the scan breaks by the lowest id, a good share of them
    /// across a split plane.
    fn grid_ops<const D: usize>(most: usize) -> impl Strategy<Value = std::vec::Vec<Op<D>>> {
        let on = |scale: f32| {
            proptest::array::uniform3(-2i32..=2).prop_map(move |k| {
                // Coordinates 0, 1, 2 in 3-D; 0, 2, 4 in 6-D.
                core::array::from_fn(|j| match (3 * j % D, 3 * j / D) {
                    (0, i) => k[i] as f32 * scale,
                    _ => 0.0,
                })
            })
        };
        let op = prop_oneof![
            2 => (on(0.5), 0.0f32..1.0).prop_map(|(q, parent)| Op::Add { q, parent }),
            3 => on(0.25).prop_map(|q| Op::Query { q }),
            1 => (0.0f32..1.0, 0.0f32..1.0).prop_map(|(a, b)| Op::QueryMid { a, b }),
        ];
        proptest::collection::vec(op, 0..most)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        /// Exact ties in the joint space's dimension.
        #[test]
        fn the_index_breaks_ties_as_the_scan_in_6d(ops in grid_ops::<6>(900)) {
            let mut tree: std::boxed::Box<Tree<6, 512>> = std::boxed::Box::default();
            run::<6, 512, EXACT>(&mut tree, &ops)?;
        }

        /// Exact ties in three dimensions.
        #[test]
        fn the_index_breaks_ties_as_the_scan_in_3d(ops in grid_ops::<3>(900)) {
            let mut tree: std::boxed::Box<Tree<3, 512>> = std::boxed::Box::default();
            run::<3, 512, EXACT>(&mut tree, &ops)?;
        }

        /// The joint space's trees, past several carries of blocks.
        #[test]
        fn the_index_finds_the_scans_node_in_6d(ops in ops::<6>(1200)) {
            let mut tree: std::boxed::Box<Tree<6, 1024>> = std::boxed::Box::default();
            run::<6, 1024, EXACT>(&mut tree, &ops)?;
        }

        /// A small space on the grid (many exact ties) and a small
        /// capacity (full trees refuse nodes).
        #[test]
        fn the_index_finds_the_scans_node_in_2d(ops in ops::<2>(600)) {
            let mut tree: std::boxed::Box<Tree<2, 200>> = std::boxed::Box::default();
            run::<2, 200, EXACT>(&mut tree, &ops)?;
        }
    }

    /// The tie properties above catch an index whose pruning bound is one
    /// ulp too high (it skips a subtree whose bound only ties the best so
    /// far) or whose split offsets are (it skips a node on a split plane
    /// that ties the best): each sabotage fails within their 48 cases.
    #[test]
    fn a_bound_one_ulp_high_is_caught() {
        fn caught<const D: usize, const N: usize, const SABOTAGE: u8>(most: usize) -> bool {
            let tree = core::cell::RefCell::new(std::boxed::Box::<Tree<D, N>>::default());
            runner()
                .run(&grid_ops::<D>(most), |ops| {
                    run::<D, N, SABOTAGE>(&mut tree.borrow_mut(), &ops)
                })
                .is_err()
        }
        assert!(caught::<6, 512, BOUND_ULP_HIGH>(900), "6-D, bound");
        assert!(caught::<6, 512, OFFSET_ULP_HIGH>(900), "6-D, offsets");
        assert!(caught::<3, 512, BOUND_ULP_HIGH>(900), "3-D, bound");
        assert!(caught::<3, 512, OFFSET_ULP_HIGH>(900), "3-D, offsets");
    }

    fn runner() -> TestRunner {
        TestRunner::new_with_rng(
            Config {
                cases: std::env::var("KD_CASES")
                    .map(|s| s.parse().unwrap())
                    .unwrap_or(48),
                failure_persistence: None,
                ..Config::default()
            },
            TestRng::deterministic_rng(RngAlgorithm::ChaCha),
        )
    }

    /// A tree grown as RRT grows one, to the host's capacity, queried
    /// at every sample; the index is in use from [`INDEX_FROM`] nodes on.
    #[test]
    fn a_full_rrt_tree_is_searched_exactly() {
        use rand_core::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let mut unit = || (rng.next_u32() >> 8) as f32 / (1u32 << 24) as f32;
        let mut tree: std::boxed::Box<Tree<6, 4096>> = std::boxed::Box::default();
        let _ = tree.add_root([0.0, -1.5707964, 0.0, -1.5707964, 0.0, 0.0], 0.0);
        let mut queries = 0;
        while !tree.is_full() {
            let s: [f32; 6] = core::array::from_fn(|_| -6.2831855 + 12.566371 * unit());
            let near = tree.nearest(&s);
            let scan = tree.nearest_by_scan(&s);
            if near != scan {
                let d = |i: Option<NodeId>| distance_squared(tree.node(i.unwrap()), &s);
                panic!(
                    "at {} nodes: {near:?} {} vs {scan:?} {}",
                    tree.len(),
                    d(near),
                    d(scan)
                );
            }
            queries += 1;
            let Some(near) = near else { unreachable!() };
            let from = *tree.node(near);
            // A trapped tree: most samples add nothing.
            if unit() < 0.25 {
                let d = libm::sqrtf(distance_squared(&from, &s));
                let t = if d <= 0.1 { 1.0 } else { 0.1 / d };
                let q = core::array::from_fn(|j| from[j] + t * (s[j] - from[j]));
                tree.add(q, 0.0, near).unwrap();
            }
        }
        assert_eq!(tree.points.indexed, 4096 / UNIT * UNIT);
        tree.points.check_order().unwrap();
        assert!(queries > 3 * 4096);
    }

    /// NaN, infinities and overflow: the index still answers as the scan.
    #[test]
    fn non_finite_values_give_the_scans_answer() {
        let mut tree: Tree<3, 256> = Tree::new();
        for i in 0..200 {
            // Out of order along the line, so that the blocks reorder them.
            let x = (i * 37 % 200) as f32;
            let _ = tree.add_root([x, -x, 0.5 * x], 0.0);
        }
        assert!(tree.points.indexed > 0);
        let big = 3.0e38f32;
        for q in [
            [f32::NAN, 0.0, 0.0],
            [f32::INFINITY, 0.0, 0.0],
            [f32::NEG_INFINITY, 1.0, 2.0],
            [big, -big, big],
            [-0.0, 0.0, -0.0],
            [100.5, -100.5, 50.25],
        ] {
            assert_eq!(tree.nearest(&q), tree.nearest_by_scan(&q), "{q:?}");
        }
        let _ = tree.add_root([f32::INFINITY, 1.0, f32::NEG_INFINITY], 0.0);
        let _ = tree.add_root([big, big, big], 0.0);
        for q in [[f32::INFINITY, 0.0, 0.0], [big, big, big], [1.0, 2.0, 3.0]] {
            assert_eq!(tree.nearest(&q), tree.nearest_by_scan(&q), "{q:?}");
        }
        let _ = tree.add_root([f32::NAN, 1.0, 1.0], 0.0);
        assert!(tree.points.nan);
        for q in [[f32::NAN, 1.0, 1.0], [7.0, -7.0, 3.5]] {
            assert_eq!(tree.nearest(&q), tree.nearest_by_scan(&q), "{q:?}");
        }
        tree.clear();
        assert!(!tree.points.nan && tree.points.indexed == 0);
        assert_eq!(tree.nearest(&[0.0; 3]), None);
    }
}
