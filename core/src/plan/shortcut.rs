//! Path shortcutting: the thesis's greedy pass, then random shortcuts,
//! every new motion certified like any tree edge.

use super::{Settings, Status};
use crate::space::{Counters, MOTION_EPS, PLANNER_FLOOR, Space, lerp, unit};
use heapless::Vec;
use rand_core::Rng;

/// Length of a polyline, in the space's units.
pub fn path_length<const D: usize>(path: &[[f32; D]]) -> f32 {
    path.windows(2)
        .map(|w| libm::sqrtf(crate::space::distance_squared(&w[0], &w[1])))
        .sum()
}

/// Shortens the path as found, `raw`, into `path` (with `clearance[k]` the
/// clearance of `path[k]`), and is the final guard of what [`Planner::solve`]
/// returns: `Solved` when `path` holds the result, otherwise
/// [`Status::Uncertified`] (a planner defect) with `path` empty.
///
/// # The guard, by construction
///
/// The old final guard re-measured every waypoint of the result and
/// re-certified every edge with [`Space::motion_valid`] in path order. Here
/// an edge enters `path` only through a call of `motion_valid` in path
/// order, from the waypoint before it to the waypoint after it, with both
/// clearances measured by [`Space::check_state`] during this call (never
/// taken from the trees), and the waypoints and clearances stored are exactly
/// the values certified (see [`greedy`] and [`random_shortcut`]).
/// `motion_valid` is a function of its arguments (the certificate itself
/// rests on that: a clearance measured once certifies the motion forever),
/// so re-certifying the result would repeat those very calls and return
/// their verdicts, all `true`: the old guard cannot fail on a path built
/// this way, and repeating it is left to the tests, which run it on every
/// result (`shortcut_results_pass_the_full_guard`). What it was there for, a
/// planner defect that puts an uncertified edge into the result (a CONNECT
/// that joined two different nodes, a wrong parent, a stale clearance), is
/// caught as before: every edge (or piece of an edge) of the path as found
/// that the result keeps is certified here again before it is kept, and an
/// edge that fails makes the run [`Status::Uncertified`], never `Solved`.
/// An edge of the path as found that the result jumps over is not
/// re-certified: it is not returned. (The former passes, one over the path
/// as found and one over the result, were 220 and 209 of the 744
/// evaluations after the path was found in exp1, mean of 150 seeds.)
///
/// The result never gets longer than `raw` and keeps both of its ends.
///
/// [`Planner::solve`]: super::Planner::solve
/// [`Status::Uncertified`]: super::Status::Uncertified
pub(super) fn shortcut<const D: usize, const P: usize, S: Space<D>, R: Rng + ?Sized>(
    space: &S,
    raw: &[[f32; D]],
    path: &mut Vec<[f32; D], P>,
    clearance: &mut Vec<f32, P>,
    settings: &Settings,
    rng: &mut R,
    counters: &mut Counters,
) -> Status {
    // Without the greedy pass the path as found is taken as it is, every
    // edge certified again. A pass over pieces that gets stuck is no defect
    // (see `greedy`): then the pass over the waypoints decides. One call
    // site, so that the firmware holds one copy of the pass.
    let passes = if settings.greedy_shortcut {
        [(settings.greedy_pieces, true), (1, true)]
    } else {
        [(1, false); 2]
    };
    let mut built = Ok(());
    for (pieces, jump) in passes {
        built = greedy(space, raw, pieces, jump, path, clearance, counters);
        if built.is_ok() || pieces <= 1 {
            break;
        }
    }
    if let Err(edge) = built {
        path.clear();
        clearance.clear();
        return Status::Uncertified { edge };
    }
    for _ in 0..settings.shortcut_attempts {
        if path.len() < 3 {
            break;
        }
        random_shortcut(space, path, clearance, settings, rng, counters);
    }
    Status::Solved
}

/// A motion whose midpoint has a clearance below this, metres, cannot be
/// certified ([`PLANNER_FLOOR`] less 10⁻⁵ m, far more than the rounding of
/// the certifier's reaches and of the midpoint itself): a certified motion
/// keeps `PLANNER_FLOOR` at every point. So a probe of the midpoint, a
/// query that stops at the first distance below this, rejects such a motion
/// before its ends are measured and its interior bisected, with the verdict
/// the certifier would give: the paths are those without the probe. The
/// probe looks at the floor, the obstacles and the base ([`Space::probe`]; a
/// self-collision between arm links is left to the certifier), which makes it cheaper
/// than a clearance evaluation. Used for every random shortcut and, while
/// it pays ([`Probes`]), for the greedy pass's jumps.
const PROBE_BELOW: f32 = PLANNER_FLOOR - 1e-5;

/// Whether the greedy pass still probes its jumps: a probe costs about a
/// clearance evaluation and saves the end's measurement and the bisection
/// only when it catches. In the suite's cells it catches about half of the
/// failed jumps; in exp1 13 of 1 761 (they fail near an obstacle, not
/// through it at the midpoint). So the pass stops probing once its probes
/// have passed more than twice as often as they caught, plus [`MISSES`].
/// Which motions are probed changes no verdict (see [`PROBE_BELOW`]).
#[derive(Default)]
struct Probes {
    caught: u32,
    passed: u32,
}

/// Probes of a greedy pass that may pass before the rule of [`Probes`]
/// applies.
const MISSES: u32 = 2;

impl Probes {
    fn worth_it(&self) -> bool {
        self.passed < MISSES + 2 * self.caught
    }

    /// Records a probe's answer and returns it.
    fn tell(&mut self, pass: bool) -> bool {
        if pass {
            self.passed += 1;
        } else {
            self.caught += 1;
        }
        pass
    }
}

/// Most points the greedy pass considers: each kept point may try every
/// later one, so on a long path with many pieces the failed jumps cost more
/// than the corners they cut (the suite's cage family). Also the firmware's
/// path capacity, so that its result never outgrows it.
const GREEDY_POINTS: usize = 64;

/// The thesis's pass, over the path as found with each edge cut into `k`
/// equal pieces (`k = pieces`, at least 1, fewer if that would make more
/// than [`GREEDY_POINTS`] points): from each kept point, jump to
/// the farthest later point reachable by a valid straight motion, dropping
/// those between. The last candidate from a point is the next point along
/// the path as found, certified like every jump; if it fails, or the result
/// outgrows `P`, `Err(edge)` names the edge of the path as found it lies on.
/// A point is measured when a jump needs it. Without `jump` the next point
/// is the only candidate: the path as found is taken as it is, every
/// waypoint measured and every edge certified in path order (the full guard
/// of the path as found). The result does not depend on `P` unless it
/// outgrows it (a path of more than `P` points, only if `P` < 64).
///
/// With `k = 1` that last candidate is an edge of the path as found itself,
/// certified as the tree certified it (same ends, same clearances unless the
/// planner has a defect, so the same verdict): its failure is a planner
/// defect. A piece of an edge (`k > 1`) may fail although the edge passed:
/// its check measures other points of the edge, which may lie within the
/// rejection band (below [`MOTION_EPS`], above the edge's floor), and its
/// points are rounded off the edge's line. So `shortcut` runs the pass
/// again with `k = 1` when a pass over pieces fails, and only that verdict
/// counts.
fn greedy<const D: usize, const P: usize, S: Space<D>>(
    space: &S,
    raw: &[[f32; D]],
    pieces: u32,
    jump: bool,
    path: &mut Vec<[f32; D], P>,
    clearance: &mut Vec<f32, P>,
    counters: &mut Counters,
) -> Result<(), usize> {
    path.clear();
    clearance.clear();
    let n = raw.len();
    if n == 0 {
        return Ok(());
    }
    let edges = n - 1;
    // At most GREEDY_POINTS points (fewer pieces on a long path), whatever `P`.
    let fit = (GREEDY_POINTS - 1).checked_div(edges).unwrap_or(1);
    let k = (pieces as usize).min(fit).max(1);
    let last = edges * k;
    let point = |v: usize| {
        let (e, r) = (v / k, v % k);
        if r == 0 {
            raw[e]
        } else {
            lerp(&raw[e], &raw[e + 1], r as f32 / k as f32)
        }
    };
    let c0 = space.check_state(&raw[0], counters);
    if !(c0 >= MOTION_EPS) || path.push(raw[0]).is_err() || clearance.push(c0).is_err() {
        return Err(0);
    }
    let mut probes = Probes::default();
    let mut i = 0;
    while i < last {
        let (pi, ci) = (path[path.len() - 1], clearance[clearance.len() - 1]);
        let mut j = if jump { last } else { i + 1 };
        let (pj, cj) = loop {
            let pj = point(j);
            if jump
                && probes.worth_it()
                && !probes.tell(space.probe(&lerp(&pi, &pj, 0.5), PROBE_BELOW, counters))
            {
                // No certificate passes this motion (see PROBE_BELOW).
                if j == i + 1 {
                    return Err(i / k);
                }
                j -= 1;
                continue;
            }
            let cj = space.check_state(&pj, counters);
            if space.motion_valid(&pi, ci, &pj, cj, counters) {
                break (pj, cj);
            }
            if j == i + 1 {
                return Err(i / k);
            }
            j -= 1;
        };
        if path.push(pj).is_err() || clearance.push(cj).is_err() {
            return Err(i / k);
        }
        i = j;
    }
    Ok(())
}

/// One random shortcut: `settings.shortcut_candidates` random pairs of
/// points on the path (by arc length) on different segments; the pair that
/// would save the most length, if that saving is at least
/// `settings.shortcut_min_gain`, replaces the path between them when the
/// three motions it makes, `path[i] -> a`, `a -> b` and `b -> path[j+1]`,
/// are valid (certified in path order, `a -> b` first as the one most
/// likely to fail, with `a` and `b` measured here; before them, a probe of
/// the midpoint of `a -> b` turns down a pair no certificate would pass:
/// see [`PROBE_BELOW`]).
///
/// Choosing among drawn pairs by their saving, and skipping small savings,
/// decides only which motions are asked for: every edge that enters the path
/// is certified, so the result is as certified as ever, and it never gets
/// longer (a skipped pair leaves the path as it is).
fn random_shortcut<const D: usize, const P: usize, S: Space<D>, R: Rng + ?Sized>(
    space: &S,
    path: &mut Vec<[f32; D], P>,
    clearance: &mut Vec<f32, P>,
    settings: &Settings,
    rng: &mut R,
    counters: &mut Counters,
) {
    let total = path_length(path);
    if !(total > 0.0) {
        return;
    }
    // The best pair drawn so far: (saving, (i, a), (j, b)).
    type Pair<const D: usize> = (f32, (usize, [f32; D]), (usize, [f32; D]));
    let mut best: Option<Pair<D>> = None;
    for _ in 0..settings.shortcut_candidates {
        let (mut s1, mut s2) = (unit(rng) * total, unit(rng) * total);
        if s1 > s2 {
            core::mem::swap(&mut s1, &mut s2);
        }
        let (i, t1) = locate(path, s1);
        let (j, t2) = locate(path, s2);
        // Same segment: a straight line already. Adjacent segments add a waypoint.
        if j <= i || (j == i + 1 && path.len() >= P) {
            continue;
        }
        let a = lerp(&path[i], &path[i + 1], t1);
        let b = lerp(&path[j], &path[j + 1], t2);
        let saving = saving(path, i, &a, j, &b);
        // Written so that a NaN saving is never tried.
        if saving >= settings.shortcut_min_gain && best.is_none_or(|(s, ..)| saving > s) {
            best = Some((saving, (i, a), (j, b)));
        }
    }
    let Some((_, (i, a), (j, b))) = best else {
        return;
    };
    if !space.probe(&lerp(&a, &b, 0.5), PROBE_BELOW, counters) {
        return;
    }
    let ca = space.check_state(&a, counters);
    let cb = space.check_state(&b, counters);
    // The pieces path[i] -> a and b -> path[j+1] lie on certified segments
    // (up to the f32 rounding of a and b), so they rarely fail; they are
    // certified here all the same, as the edges they become.
    let valid = space.motion_valid(&a, ca, &b, cb, counters)
        && space.motion_valid(&path[i], clearance[i], &a, ca, counters)
        && space.motion_valid(&b, cb, &path[j + 1], clearance[j + 1], counters);
    if !valid {
        return;
    }
    // New path: path[..=i], a, b, path[j+1..].
    let mut k = i + 1;
    let tail = j + 1;
    let removed = tail - k; // waypoints i+1 ..= j
    if removed == 1 {
        // One waypoint becomes two: shift the tail right by one.
        let _ = path.push([0.0; D]);
        let _ = clearance.push(0.0);
        for m in (tail + 1..path.len()).rev() {
            path[m] = path[m - 1];
            clearance[m] = clearance[m - 1];
        }
        path[k] = a;
        clearance[k] = ca;
        path[k + 1] = b;
        clearance[k + 1] = cb;
        return;
    }
    path[k] = a;
    clearance[k] = ca;
    k += 1;
    path[k] = b;
    clearance[k] = cb;
    k += 1;
    for m in tail..path.len() {
        path[k] = path[m];
        clearance[k] = clearance[m];
        k += 1;
    }
    path.truncate(k);
    clearance.truncate(k);
}

/// The path length that joining `a` (on segment `i`) straight to `b` (on
/// segment `j > i`) would save: the path's length from `a` to `b` minus
/// `|a − b|`, in the space's units.
fn saving<const D: usize>(
    path: &[[f32; D]],
    i: usize,
    a: &[f32; D],
    j: usize,
    b: &[f32; D],
) -> f32 {
    let d = |p: &[f32; D], q: &[f32; D]| libm::sqrtf(crate::space::distance_squared(p, q));
    let along = d(a, &path[i + 1]) + path_length(&path[i + 1..=j]) + d(&path[j], b);
    along - d(a, b)
}

/// The segment index and the fraction along it at arc length `s`.
fn locate<const D: usize>(path: &[[f32; D]], s: f32) -> (usize, f32) {
    let mut acc = 0.0;
    for k in 0..path.len() - 1 {
        let len = libm::sqrtf(crate::space::distance_squared(&path[k], &path[k + 1]));
        if s <= acc + len && len > 0.0 {
            return (k, ((s - acc) / len).clamp(0.0, 1.0));
        }
        acc += len;
    }
    (path.len() - 2, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The probe's claim, tested: on random valid motions in exp1, every
    /// motion whose midpoint the probe rejects the certifier rejects too.
    #[test]
    fn a_probed_midpoint_below_the_floor_is_never_certified() {
        use crate::collision::Scene;
        use crate::scenes::EXP1;
        use crate::space::JointSpace;
        use rand_core::SeedableRng;
        let scene: Scene<8> = Scene::from_spec(&EXP1).unwrap();
        let space = JointSpace::new(&scene);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
        let (mut probed_out, mut certified) = (0, 0);
        for _ in 0..20_000 {
            let a = space.sample(&mut rng);
            let b = space.steer(&a, &space.sample(&mut rng), 2.0);
            let mut c = Counters::default();
            let (ca, cb) = (space.check_state(&a, &mut c), space.check_state(&b, &mut c));
            if !(ca >= MOTION_EPS && cb >= MOTION_EPS) {
                continue;
            }
            let valid = space.motion_valid(&a, ca, &b, cb, &mut c);
            certified += usize::from(valid);
            if !space.probe(&lerp(&a, &b, 0.5), PROBE_BELOW, &mut c) {
                probed_out += 1;
                assert!(!valid, "{a:?} -> {b:?} certified through a probed midpoint");
            }
        }
        assert!(
            probed_out > 100 && certified > 200,
            "{probed_out} probed out, {certified} certified"
        );
    }

    #[test]
    fn saving_is_the_length_cut_off() {
        let path = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.0]];
        // Around one corner: 0.5 + 0.5 along, √0.5 straight.
        let s = saving(&path, 0, &[0.5, 0.0], 1, &[1.0, 0.5]);
        assert!((s - (1.0 - 0.5f32.sqrt())).abs() < 1e-6, "{s}");
        // Around two corners: 0.5 + 1 + 0.5 along, √(1² + 1²) straight.
        let s = saving(&path, 0, &[0.5, 0.0], 2, &[1.5, 1.0]);
        assert!((s - (2.0 - 2.0f32.sqrt())).abs() < 1e-6, "{s}");
        // Along a straight stretch nothing is saved.
        let line = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        assert!(saving(&line, 0, &[0.5, 0.0], 1, &[1.5, 0.0]).abs() < 1e-6);
    }
}
