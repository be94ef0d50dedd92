//! Path shortcutting: the thesis's greedy pass, then random shortcuts,
//! every new motion certified like any tree edge.

use super::Settings;
use crate::space::{Counters, Space, lerp, unit};
use heapless::Vec;
use rand_core::Rng;

/// Length of a polyline, in the space's units.
pub fn path_length<const D: usize>(path: &[[f32; D]]) -> f32 {
    path.windows(2)
        .map(|w| libm::sqrtf(crate::space::distance_squared(&w[0], &w[1])))
        .sum()
}

/// Shortens `path` in place (`clearance[k]` is the clearance of `path[k]`).
/// The result never gets longer and keeps both ends; every new straight
/// motion between two shortcut points is certified by
/// [`Space::motion_valid`] in path order (the pieces of old segments that
/// remain are left to the final guard).
pub(super) fn shortcut<const D: usize, const P: usize, S: Space<D>, R: Rng + ?Sized>(
    space: &S,
    path: &mut Vec<[f32; D], P>,
    clearance: &mut Vec<f32, P>,
    settings: &Settings,
    rng: &mut R,
    counters: &mut Counters,
) {
    if settings.greedy_shortcut {
        greedy(space, path, clearance, counters);
    }
    for _ in 0..settings.shortcut_attempts {
        if path.len() < 3 {
            break;
        }
        random_shortcut(space, path, clearance, settings, rng, counters);
    }
}

/// The thesis's pass: from each kept waypoint, jump to the farthest later
/// waypoint reachable by a valid straight motion, dropping those between.
fn greedy<const D: usize, const P: usize, S: Space<D>>(
    space: &S,
    path: &mut Vec<[f32; D], P>,
    clearance: &mut Vec<f32, P>,
    counters: &mut Counters,
) {
    let n = path.len();
    if n < 3 {
        return;
    }
    // Compacts in place: `kept` waypoints are final, `i` is the last kept.
    let mut kept = 1;
    let mut i = 0;
    while i < n - 1 {
        let mut j = n - 1;
        while j > i + 1
            && !space.motion_valid(&path[i], clearance[i], &path[j], clearance[j], counters)
        {
            j -= 1;
        }
        path[kept] = path[j];
        clearance[kept] = clearance[j];
        kept += 1;
        i = j;
    }
    path.truncate(kept);
    clearance.truncate(kept);
}

/// One random shortcut: `settings.shortcut_candidates` random pairs of
/// points on the path (by arc length) on different segments; the pair that
/// would save the most length, if that saving is at least
/// `settings.shortcut_min_gain`, is joined straight when that motion is valid.
///
/// Choosing among drawn pairs by their saving, and skipping small savings,
/// decides only which motions are asked for: every edge that enters the path
/// is certified exactly as before, so the result is as certified as ever, and
/// it never gets longer (a skipped pair leaves the path as it is).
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
    let ca = space.check_state(&a, counters);
    let cb = space.check_state(&b, counters);
    if !space.motion_valid(&a, ca, &b, cb, counters) {
        return;
    }
    // New path: path[..=i], a, b, path[j+1..]. The pieces path[i] -> a and
    // b -> path[j+1] lie on certified segments (up to the f32 rounding of a
    // and b); they are not certified here, as edges, but by the final guard
    // (see `Planner::solve`), which falls back to the path as found in the
    // rare case one does not pass (never seen in 900 runs on exp1-3).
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
