//! The planner state and the RRT / RRT-Connect loops.

use super::shortcut::{path_length, shortcut};
use super::tree::{NodeId, Tree};
use super::{Algorithm, Capacity, Outcome, Settings, Stats, Status};
use crate::space::{Counters, Space, unit};
use heapless::Vec;
use rand_core::Rng;

/// What one EXTEND step did (Kuffner & LaValle 2000).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Extend {
    /// No valid step towards the target.
    Trapped,
    /// A node was added on the way to the target.
    Advanced(NodeId),
    /// A node was added at the target itself.
    Reached(NodeId),
}

/// All state of a planning run, in caller-owned, fixed-size storage: two
/// trees of `N` nodes of dimension `D`, and the raw and shortcut paths of
/// up to `P` waypoints with their clearances.
///
/// Size: [`Planner::BYTES`] = `2·Tree::<D, N>::BYTES + 2·P·(4·D + 4)` bytes
/// plus a few words; for `Planner<6, 2048, 128>` about 127 KiB.
pub struct Planner<const D: usize, const N: usize, const P: usize> {
    trees: [Tree<D, N>; 2],
    raw: Vec<[f32; D], P>,
    path: Vec<[f32; D], P>,
    clearance: Vec<f32, P>,
}

impl<const D: usize, const N: usize, const P: usize> Default for Planner<D, N, P> {
    fn default() -> Self {
        Self::new()
    }
}

/// The start tree's index in `trees`.
const START: usize = 0;
/// The goal tree's index in `trees`.
const GOAL: usize = 1;

impl<const D: usize, const N: usize, const P: usize> Planner<D, N, P> {
    /// Size of the planner's state in bytes.
    pub const BYTES: usize = core::mem::size_of::<Self>();

    /// An empty planner (usable in a `static` initialiser).
    pub const fn new() -> Self {
        Self {
            trees: [Tree::new(), Tree::new()],
            raw: Vec::new(),
            path: Vec::new(),
            clearance: Vec::new(),
        }
    }

    /// The last solution after shortcutting (empty unless the last run solved).
    pub fn path(&self) -> &[[f32; D]] {
        &self.path
    }

    /// The last solution as found, before shortcutting.
    pub fn raw_path(&self) -> &[[f32; D]] {
        &self.raw
    }

    /// The start tree (0) or the goal tree (1) of the last run.
    pub fn tree(&self, which: usize) -> Option<&Tree<D, N>> {
        self.trees.get(which)
    }

    /// Plans from `start` to any of `goals` with `algorithm`, drawing
    /// samples from `rng`. The same generator state gives the same result
    /// on every target.
    pub fn solve<S: Space<D>, R: Rng + ?Sized>(
        &mut self,
        space: &S,
        algorithm: Algorithm,
        start: &[f32; D],
        goals: &[[f32; D]],
        settings: &Settings,
        rng: &mut R,
    ) -> Outcome {
        let mut counters = Counters::default();
        let mut stats = Stats::default();
        let status = self.run(
            space,
            algorithm,
            start,
            goals,
            settings,
            rng,
            &mut counters,
            &mut stats,
        );
        if status == Status::Solved {
            stats.path_length_raw = path_length(&self.raw);
            shortcut(
                space,
                &mut self.path,
                &mut self.clearance,
                settings,
                rng,
                &mut counters,
            );
            stats.path_length = path_length(&self.path);
        } else {
            self.raw.clear();
            self.path.clear();
        }
        stats.nodes = [
            self.trees[START].len() as u32,
            self.trees[GOAL].len() as u32,
        ];
        stats.state_checks = counters.state_checks;
        stats.clearance_evals = counters.clearance_evals;
        Outcome { status, stats }
    }

    #[allow(clippy::too_many_arguments)]
    fn run<S: Space<D>, R: Rng + ?Sized>(
        &mut self,
        space: &S,
        algorithm: Algorithm,
        start: &[f32; D],
        goals: &[[f32; D]],
        settings: &Settings,
        rng: &mut R,
        counters: &mut Counters,
        stats: &mut Stats,
    ) -> Status {
        for t in &mut self.trees {
            t.clear();
        }
        self.raw.clear();
        self.path.clear();
        self.clearance.clear();
        if !(settings.step > 0.0) || !settings.step.is_finite() {
            // A planner that cannot move explores nothing: say so rather than loop.
            return Status::IterationLimit;
        }
        let c = space.check_state(start, counters);
        if !(c >= 0.0) {
            return Status::InvalidStart {
                clearance: c,
                contact: space.contact(start),
            };
        }
        let _ = self.trees[START].add_root(*start, c); // N ≥ 1
        let mut best = f32::NEG_INFINITY;
        let mut best_goal = None;
        for g in goals {
            let c = space.check_state(g, counters);
            if c >= 0.0 {
                if self.trees[GOAL].add_root(*g, c).is_err() {
                    return Status::CapacityExhausted(Capacity::Goals);
                }
            } else if c > best || best_goal.is_none() {
                best = c;
                best_goal = Some(g);
            }
        }
        if self.trees[GOAL].is_empty() {
            let contact = best_goal.map(|g| space.contact(g)).unwrap_or_default();
            return Status::InvalidGoal {
                clearance: best,
                contact,
            };
        }
        match algorithm {
            Algorithm::Rrt => self.rrt(space, settings, rng, counters, stats),
            Algorithm::RrtConnect => self.rrt_connect(space, settings, rng, counters, stats),
        }
    }

    /// EXTEND `tree` one step towards `target`.
    fn extend<S: Space<D>>(
        tree: &mut Tree<D, N>,
        space: &S,
        target: &[f32; D],
        step: f32,
        counters: &mut Counters,
    ) -> Result<Extend, Capacity> {
        let Some(near) = tree.nearest(target) else {
            return Ok(Extend::Trapped);
        };
        let from = *tree.node(near);
        let q = space.steer(&from, target, step);
        if q == from {
            return Ok(Extend::Reached(near));
        }
        let c = space.check_state(&q, counters);
        if !(c >= 0.0) || !space.motion_valid(&from, tree.clearance(near), &q, c, counters) {
            return Ok(Extend::Trapped);
        }
        let id = tree.add(q, c, near).map_err(|_| Capacity::Tree)?;
        Ok(if q == *target {
            Extend::Reached(id)
        } else {
            Extend::Advanced(id)
        })
    }

    fn rrt_connect<S: Space<D>, R: Rng + ?Sized>(
        &mut self,
        space: &S,
        settings: &Settings,
        rng: &mut R,
        counters: &mut Counters,
        stats: &mut Stats,
    ) -> Status {
        // `a` is the tree that extends towards the sample this iteration.
        let mut a = START;
        while stats.iterations < settings.max_iterations {
            stats.iterations += 1;
            let sample = space.sample(rng);
            let b = 1 - a;
            let (ta, tb) = split(&mut self.trees, a);
            let new = match Self::extend(ta, space, &sample, settings.step, counters) {
                Err(cap) => return Status::CapacityExhausted(cap),
                Ok(Extend::Trapped) => None,
                Ok(Extend::Advanced(id) | Extend::Reached(id)) => Some(id),
            };
            if let Some(new) = new {
                let target = *ta.node(new);
                // CONNECT: extend the other tree towards the new node until it
                // gets there or is trapped.
                loop {
                    match Self::extend(tb, space, &target, settings.step, counters) {
                        Err(cap) => return Status::CapacityExhausted(cap),
                        Ok(Extend::Advanced(_)) => continue,
                        Ok(Extend::Trapped) => break,
                        Ok(Extend::Reached(other)) => {
                            let (s, g) = if a == START {
                                (new, other)
                            } else {
                                (other, new)
                            };
                            return self.extract(s, g);
                        }
                    }
                }
            }
            a = b;
        }
        Status::IterationLimit
    }

    fn rrt<S: Space<D>, R: Rng + ?Sized>(
        &mut self,
        space: &S,
        settings: &Settings,
        rng: &mut R,
        counters: &mut Counters,
        stats: &mut Stats,
    ) -> Status {
        let goals = self.trees[GOAL].len();
        while stats.iterations < settings.max_iterations {
            stats.iterations += 1;
            let sample = if unit(rng) < settings.goal_bias {
                let k = ((unit(rng) * goals as f32) as usize).min(goals - 1);
                *self.trees[GOAL].node(k as NodeId)
            } else {
                space.sample(rng)
            };
            let (ts, tg) = split(&mut self.trees, START);
            let new = match Self::extend(ts, space, &sample, settings.step, counters) {
                Err(cap) => return Status::CapacityExhausted(cap),
                Ok(Extend::Trapped) => continue,
                Ok(Extend::Advanced(id) | Extend::Reached(id)) => id,
            };
            // The goal is reached when the new node connects to a goal
            // configuration by a valid straight motion.
            let q = *ts.node(new);
            let Some(g) = tg.nearest(&q) else { continue };
            if space.distance(&q, tg.node(g)) <= settings.goal_radius
                && (q == *tg.node(g)
                    || space.motion_valid(
                        &q,
                        ts.clearance(new),
                        tg.node(g),
                        tg.clearance(g),
                        counters,
                    ))
            {
                return self.extract(new, g);
            }
        }
        Status::IterationLimit
    }

    /// Joins the start tree's branch to `s` with the goal tree's branch from
    /// `g` into the raw path (and the working copy to shortcut).
    fn extract(&mut self, s: NodeId, g: NodeId) -> Status {
        let st = &self.trees[START];
        let gt = &self.trees[GOAL];
        // Start branch, root first: count its depth, then fill from the end.
        let mut depth = 1;
        let mut n = s;
        while st.parent(n) != n {
            n = st.parent(n);
            depth += 1;
        }
        if depth > P {
            return Status::CapacityExhausted(Capacity::Path);
        }
        self.raw.clear();
        self.clearance.clear();
        for _ in 0..depth {
            let _ = self.raw.push([0.0; D]);
            let _ = self.clearance.push(0.0);
        }
        let mut n = s;
        for k in (0..depth).rev() {
            self.raw[k] = *st.node(n);
            self.clearance[k] = st.clearance(n);
            n = st.parent(n);
        }
        // Goal branch, from g to its root; skip g when it duplicates s.
        let mut n = g;
        let mut first = true;
        loop {
            let q = *gt.node(n);
            let duplicate = first && self.raw.last() == Some(&q);
            if !duplicate
                && (self.raw.push(q).is_err() || self.clearance.push(gt.clearance(n)).is_err())
            {
                self.raw.clear();
                return Status::CapacityExhausted(Capacity::Path);
            }
            first = false;
            if gt.parent(n) == n {
                break;
            }
            n = gt.parent(n);
        }
        self.path.clone_from(&self.raw);
        Status::Solved
    }
}

/// Mutable access to tree `a` and the other tree at once.
fn split<const D: usize, const N: usize>(
    trees: &mut [Tree<D, N>; 2],
    a: usize,
) -> (&mut Tree<D, N>, &mut Tree<D, N>) {
    let [t0, t1] = trees;
    if a == 0 { (t0, t1) } else { (t1, t0) }
}
