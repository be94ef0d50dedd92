//! The planner state and the RRT / RRT-Connect loops.

use super::shortcut::{path_length, shortcut};
use super::tree::{NodeId, Tree};
use super::{Algorithm, Capacity, GoalSet, Outcome, Settings, Stats, Status};
use crate::space::{Counters, MOTION_EPS, Space, unit};
use heapless::Vec;
use rand_core::Rng;

/// Why an EXTEND step stops the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stop {
    /// A fixed capacity ran out.
    Capacity(Capacity),
    /// The step rounded back to the node it started from: too small to move.
    StepTooSmall,
}

impl Stop {
    fn status(self) -> Status {
        match self {
            Stop::Capacity(c) => Status::CapacityExhausted(c),
            Stop::StepTooSmall => Status::InvalidSettings {
                field: "step",
                reason: "too small to move a state by one f32 ulp",
            },
        }
    }
}

/// What one EXTEND step did (Kuffner & LaValle 2000).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Extend {
    /// No valid step towards the target.
    Trapped,
    /// A node was added on the way to the target.
    Advanced(NodeId),
    /// The node returned is the target itself (just added, or already in
    /// the tree).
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

    /// Plans from `start` to any goal of `goals` with `algorithm`, drawing
    /// samples from `rng`. The same generator state gives the same result
    /// on every target.
    ///
    /// The first stage plans to [`GoalSet::first_stage`] with at most
    /// [`Settings::first_stage_iterations`] samples when the set has a later
    /// stage (and the budget is larger), otherwise with the whole budget. If
    /// that runs out of samples or tree capacity, a fresh run plans to every
    /// goal with the rest of `settings.max_iterations`, drawing on the same
    /// `rng`; its statistics count both stages' samples, state checks and
    /// clearance evaluations (the trees, lengths and shortcut evaluations
    /// are the last run's). A problem the first stage solves gets the same
    /// path as without the later goals.
    pub fn solve<S: Space<D>, R: Rng + ?Sized, const G: usize>(
        &mut self,
        space: &S,
        algorithm: Algorithm,
        start: &[f32; D],
        goals: &GoalSet<D, G>,
        settings: &Settings,
        rng: &mut R,
    ) -> Outcome {
        let staged =
            !goals.later().is_empty() && settings.max_iterations > settings.first_stage_iterations;
        let first = Settings {
            max_iterations: if staged {
                settings.first_stage_iterations
            } else {
                settings.max_iterations
            },
            ..*settings
        };
        let out = self.solve_stage(space, algorithm, start, goals.first_stage(), &first, rng);
        if !(staged
            && matches!(
                out.status,
                Status::IterationLimit | Status::CapacityExhausted(_)
            ))
        {
            return out;
        }
        let rest = Settings {
            max_iterations: settings.max_iterations - out.stats.iterations,
            ..*settings
        };
        let mut second = self.solve_stage(space, algorithm, start, goals.all(), &rest, rng);
        second.stats.iterations += out.stats.iterations;
        second.stats.state_checks += out.stats.state_checks;
        second.stats.clearance_evals += out.stats.clearance_evals;
        second
    }

    /// [`solve`](Self::solve) to the one configuration `goal`.
    pub fn solve_to<S: Space<D>, R: Rng + ?Sized>(
        &mut self,
        space: &S,
        algorithm: Algorithm,
        start: &[f32; D],
        goal: &[f32; D],
        settings: &Settings,
        rng: &mut R,
    ) -> Outcome {
        let goals: GoalSet<D, 1> = GoalSet::one(*goal);
        self.solve(space, algorithm, start, &goals, settings, rng)
    }

    /// One run from `start` to any of `goals`.
    fn solve_stage<S: Space<D>, R: Rng + ?Sized>(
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
        let mut status = status;
        // Clearance evaluations until the path was found; the rest is
        // shortcutting and the final guard (`Stats::shortcut_evals`).
        let found = counters.clearance_evals;
        if status == Status::Solved {
            stats.path_length_raw = path_length(&self.raw);
            // The final guard: see `shortcut`, which builds the result only
            // from edges certified in path order with freshly measured ends.
            status = shortcut(
                space,
                &self.raw,
                &mut self.path,
                &mut self.clearance,
                settings,
                rng,
                &mut counters,
            );
            stats.path_length = path_length(&self.path);
        }
        if status != Status::Solved {
            self.raw.clear();
            self.path.clear();
        }
        stats.nodes = [
            self.trees[START].len() as u32,
            self.trees[GOAL].len() as u32,
        ];
        stats.state_checks = counters.state_checks;
        stats.clearance_evals = counters.clearance_evals;
        stats.shortcut_evals = counters.clearance_evals - found;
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
        if let Err(status) = check_settings(space, settings) {
            return status;
        }
        let c = space.check_state(start, counters);
        if !(c >= MOTION_EPS) {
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
            if c >= MOTION_EPS {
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

    /// EXTEND `tree` one step towards `target`. `Reached` only when the
    /// node it returns is `target` itself. The new edge is certified in the
    /// direction the path will run: from the tree to the new node in the
    /// start tree, from the new node to the tree in the goal tree (`towards_root`).
    fn extend<S: Space<D>>(
        tree: &mut Tree<D, N>,
        space: &S,
        target: &[f32; D],
        step: f32,
        towards_root: bool,
        counters: &mut Counters,
    ) -> Result<Extend, Stop> {
        let Some(near) = tree.nearest(target) else {
            return Ok(Extend::Trapped);
        };
        let from = *tree.node(near);
        if from == *target {
            return Ok(Extend::Reached(near));
        }
        let q = space.steer(&from, target, step);
        if q == from {
            // `check_settings` refuses such steps up front; this is the last word.
            return Err(Stop::StepTooSmall);
        }
        let c = space.check_candidate(&q, counters);
        let cf = tree.clearance(near);
        let valid = c >= 0.0
            && if towards_root {
                space.motion_valid(&q, c, &from, cf, counters)
            } else {
                space.motion_valid(&from, cf, &q, c, counters)
            };
        if !valid {
            return Ok(Extend::Trapped);
        }
        let id = tree
            .add(q, c, near)
            .map_err(|_| Stop::Capacity(Capacity::Tree))?;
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
            let new = match Self::extend(ta, space, &sample, settings.step, a == GOAL, counters) {
                Err(stop) => return stop.status(),
                Ok(Extend::Trapped) => None,
                Ok(Extend::Advanced(id) | Extend::Reached(id)) => Some(id),
            };
            if let Some(new) = new {
                let target = *ta.node(new);
                // CONNECT: extend the other tree towards the new node until it
                // gets there or is trapped.
                loop {
                    match Self::extend(tb, space, &target, settings.step, b == GOAL, counters) {
                        Err(stop) => return stop.status(),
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
            a = if settings.balance_trees {
                // See `Settings::balance_trees`.
                let (ns, ng) = (self.trees[START].len(), self.trees[GOAL].len());
                if ns > 2 * ng + 8 {
                    GOAL
                } else if ng > 2 * ns + 8 {
                    START
                } else {
                    b
                }
            } else {
                b
            };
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
            let new = match Self::extend(ts, space, &sample, settings.step, false, counters) {
                Err(stop) => return stop.status(),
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

/// Refuses settings that cannot work: a step that is not finite and
/// positive, or too small to move a state (the coordinate that changes most
/// along a step of length `step` changes by at least `step/√D`, which must
/// be at least one `f32` ulp of the largest coordinate of the bounds), a
/// goal bias outside `[0, 1]`, a goal radius that is negative or NaN, no
/// shortcut candidates for the attempts, a minimum shortcut gain that is
/// negative or NaN.
pub(super) fn check_settings<const D: usize, S: Space<D>>(
    space: &S,
    s: &Settings,
) -> Result<(), Status> {
    let bad = |field, reason| Err(Status::InvalidSettings { field, reason });
    if !(s.step > 0.0 && s.step.is_finite()) {
        return bad("step", "must be a finite number > 0");
    }
    let m = space
        .bounds()
        .iter()
        .flatten()
        .fold(0.0f32, |m, x| m.max(x.abs()));
    let ulp = m.next_up() - m;
    if !(s.step >= libm::sqrtf(D as f32) * ulp) {
        return bad("step", "too small to move a state by one f32 ulp");
    }
    if !(s.goal_bias >= 0.0 && s.goal_bias <= 1.0) {
        return bad("goal_bias", "must be a probability in [0, 1]");
    }
    if !(s.goal_radius >= 0.0) {
        return bad("goal_radius", "must be >= 0");
    }
    if s.shortcut_attempts > 0 && s.shortcut_candidates == 0 {
        return bad(
            "shortcut_candidates",
            "must be >= 1 when shortcut_attempts > 0",
        );
    }
    if !(s.shortcut_min_gain >= 0.0) {
        return bad(
            "shortcut_min_gain",
            "must be >= 0 (a length, or +inf to try none)",
        );
    }
    Ok(())
}

/// The full guard of a path, as [`Planner::solve`] once ran it on every
/// result, kept as the tests' reference: re-measures every waypoint of
/// `path` into `clearance` (of the same length) and certifies every edge, in
/// path order, exactly as the planner certified it. `Uncertified { edge }`
/// names the first edge that fails (edge 0 also for a start below
/// [`MOTION_EPS`]). `solve` builds the same property into its shortcutting
/// (see `shortcut`), so the tests run this on its results.
#[cfg(test)]
pub(super) fn recertify<const D: usize, S: Space<D>>(
    space: &S,
    path: &[[f32; D]],
    clearance: &mut [f32],
    counters: &mut Counters,
) -> Status {
    let mut prev: Option<([f32; D], f32)> = None;
    for (k, (q, out)) in path.iter().zip(clearance.iter_mut()).enumerate() {
        let c = space.check_state(q, counters);
        *out = c;
        let ok = match prev {
            None => c >= MOTION_EPS,
            Some((p, cp)) => space.motion_valid(&p, cp, q, c, counters),
        };
        if !ok {
            return Status::Uncertified {
                edge: k.saturating_sub(1),
            };
        }
        prev = Some((*q, c));
    }
    if clearance.len() < path.len() {
        return Status::Uncertified {
            edge: clearance.len().saturating_sub(1),
        };
    }
    Status::Solved
}

/// Mutable access to tree `a` and the other tree at once.
fn split<const D: usize, const N: usize>(
    trees: &mut [Tree<D, N>; 2],
    a: usize,
) -> (&mut Tree<D, N>, &mut Tree<D, N>) {
    let [t0, t1] = trees;
    if a == 0 { (t0, t1) } else { (t1, t0) }
}
