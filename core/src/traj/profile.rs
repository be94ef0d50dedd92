//! Building a [`Trajectory`]: validation, corner speeds, blend certification.

use super::curves::{Approach, Blend};
use super::table::{Corner, EMPTY, TrajStats, Trajectory};
use super::{Settings, TrajError};
use crate::kinematics::{DOF, JointLimits, Joints, LimitError};
use crate::space::{Counters, Curve, Line, PLANNER_FLOOR, Space, certify_with_ends};

/// The limits used inside are `(1 − LIMIT_MARGIN)·limit`, so that storing the
/// table in `f32` (relative error 6·10⁻⁸) can never push a joint past a limit.
const LIMIT_MARGIN: f64 = 1e-5;
/// Head-room kept by the corner-speed passes for the same reason.
const PASS_MARGIN: f64 = 1e-6;
/// Most setpoints a trajectory may have (`f32` time stays exact to the period).
const MAX_STEPS: f64 = 16_777_216.0;

fn sq(x: f64) -> f64 {
    x * x
}

fn limit_error(waypoint: usize, e: LimitError) -> TrajError {
    match e {
        LimitError::OutOfRange {
            joint,
            value,
            lower,
            upper,
        } => TrajError::OutOfLimits {
            waypoint,
            joint,
            value,
            lower,
            upper,
        },
        LimitError::NotFinite { joint } => TrajError::NotFinite { waypoint, joint },
        // LimitError is non_exhaustive; every variant it has today is above.
        #[allow(unreachable_patterns)]
        _ => TrajError::NotFinite { waypoint, joint: 0 },
    }
}

impl<'p, const W: usize> Trajectory<'p, W> {
    /// Parameterises `path` (waypoints in radians) under `limits` (velocity and
    /// acceleration scaled by `settings.speed` and its square), certifying the
    /// motion in `space` (normally a [`JointSpace`](crate::space::JointSpace))
    /// with the one certifier, [`certify`](mod@crate::space::certify). See the [module docs](super) for
    /// the method.
    ///
    /// Repeated waypoints are dropped; a single distinct waypoint gives a
    /// one-setpoint trajectory at rest.
    ///
    /// Cost: one clearance evaluation per waypoint plus the certified checks
    /// (each segment once; each blend and its two approaches once per corner
    /// speed tried: four evaluations for their ends, which the blend shares
    /// with its approaches, plus their interiors),
    /// and about 25·`W` bytes of stack for the corner-speed work arrays and
    /// the waypoints' clearances.
    pub fn new<S: Space<DOF> + ?Sized>(
        path: &'p [Joints],
        limits: &JointLimits,
        settings: &Settings,
        space: &S,
    ) -> Result<Self, TrajError> {
        const {
            assert!(
                W >= 1 && W <= 65536,
                "trajectory capacity W must be in 1..=65536"
            )
        };
        let speed = settings.speed;
        if !(speed > 0.0 && speed <= 1.0) {
            return Err(TrajError::InvalidSpeed { speed });
        }
        let period = settings.period;
        if !(period > 0.0 && period <= 1.0) {
            return Err(TrajError::InvalidPeriod { period });
        }
        let tol = settings.tolerance;
        if !(tol.is_finite() && tol >= 0.0) {
            return Err(TrajError::InvalidTolerance { tolerance: tol });
        }
        let jerk = settings.jerk;
        if !(jerk.is_finite() && jerk >= 0.0) {
            return Err(TrajError::InvalidJerk { jerk });
        }
        let s = f64::from(speed);
        let mut vmax = [0.0f64; 6];
        let mut amax = [0.0f64; 6];
        let mut velocity = [0.0f32; 6];
        let mut acceleration = [0.0f32; 6];
        for j in 0..6 {
            let (v, a, [lo, hi]) = (
                limits.velocity[j],
                limits.acceleration[j],
                limits.position[j],
            );
            let ok = v.is_finite() && v > 0.0 && a.is_finite() && a > 0.0 && lo <= hi;
            if !ok {
                return Err(TrajError::InvalidLimit { joint: j });
            }
            velocity[j] = v * speed;
            acceleration[j] = a * speed * speed;
            vmax[j] = f64::from(v) * s * (1.0 - LIMIT_MARGIN);
            amax[j] = f64::from(a) * s * s * (1.0 - LIMIT_MARGIN);
        }
        if path.is_empty() {
            return Err(TrajError::EmptyPath);
        }
        for (w, q) in path.iter().enumerate() {
            limits.check(q).map_err(|e| limit_error(w, e))?;
        }
        // Rounding the setpoints to f32 moves each by up to half an ulp, so a
        // finite difference may exceed the true speed by ulp/h: keep that much
        // below the speed limit (at most 5e-4 rad/s: |q| < 8 rad, h ≥ 2 ms),
        // so that the f32 stream itself obeys it (the driver checks it).
        for j in 0..6 {
            let qmax = path.iter().fold(0.0f32, |m, q| m.max(q[j].abs()));
            let ulp = f64::from(qmax.next_up() - qmax);
            let v = vmax[j] - ulp / f64::from(period);
            vmax[j] = v.max(0.5 * vmax[j]);
        }
        let distinct = 1 + path.windows(2).filter(|p| p[0] != p[1]).count();
        if distinct > W || path.len() > 65536 {
            return Err(TrajError::TooManyWaypoints {
                waypoints: distinct,
                capacity: W.min(65536),
            });
        }

        let mut t = Trajectory {
            path,
            corners: [EMPTY; W],
            n: 0,
            period: f64::from(period),
            // Averaging over T seconds turns acceleration steps of at most
            // 2·a into jerks of at most 2·a/T. At least one period: a shorter
            // window would meet a larger limit anyway, and would divide the
            // integral's rounding by almost nothing.
            filter: if jerk > 0.0 {
                let w = 2.0 * amax.iter().fold(0.0f64, |m, &a| m.max(a))
                    / (f64::from(jerk) * s * s * s);
                w.max(f64::from(period))
            } else {
                0.0
            },
            steps: 0,
            duration: 0.0,
            stop_and_go: 0.0,
            velocity,
            acceleration,
            stats: TrajStats::default(),
        };
        for (i, q) in path.iter().enumerate() {
            if t.n == 0 || *q != path[t.corners[t.n - 1].idx as usize] {
                t.corners[t.n] = Corner {
                    idx: i as u16,
                    ..EMPTY
                };
                t.n += 1;
            }
        }
        let n = t.n;
        if n < 2 {
            // At rest on the one waypoint: nothing to filter.
            t.filter = 0.0;
        }
        t.stats.waypoints = n;

        // Segment rate and acceleration limits, rounded to the stored f32 first
        // so that everything below uses exactly the values the stream will.
        for k in 0..n.saturating_sub(1) {
            let dq = t.delta(k);
            let (mut sigma, mut alpha) = (f64::INFINITY, f64::INFINITY);
            for j in 0..6 {
                if dq[j] != 0.0 {
                    sigma = sigma.min(vmax[j] / dq[j].abs());
                    alpha = alpha.min(amax[j] / dq[j].abs());
                }
            }
            let (sigma, alpha) = (sigma as f32, alpha as f32);
            // Rates of a segment shorter than ~1e-30 rad overflow f32; a speed
            // fraction below ~1e-19 underflows them.
            if !(sigma.is_normal() && alpha.is_normal()) {
                let (from, to) = (t.corners[k].idx as usize, t.corners[k + 1].idx as usize);
                return Err(TrajError::DegenerateSegment { from, to });
            }
            t.corners[k].sigma = sigma;
            t.corners[k].alpha = alpha;
        }
        // Blend shape at λ = 1 and the caps on λ that do not depend on other corners.
        let mut cap = [0.0f64; W];
        for i in 1..n.saturating_sub(1) {
            let dv = t.dv_hat(i);
            let tau = (0..6)
                .map(|j| dv[j].abs() / (2.0 * amax[j]))
                .fold(0.0, f64::max);
            let tau = f64::from(tau as f32);
            t.corners[i].tau_hat = tau as f32;
            let dev = dv.iter().map(|x| x.abs()).fold(0.0, f64::max) * tau / 4.0;
            let mut c2 = 1.0f64;
            if dev > 0.0 {
                c2 = c2.min(f64::from(tol) / dev);
            }
            let half = 0.5 * (1.0 - PASS_MARGIN);
            for sigma in [t.corners[i - 1].sigma, t.corners[i].sigma] {
                let p = f64::from(sigma) * tau;
                if p > 0.0 {
                    c2 = c2.min(half / p);
                }
            }
            cap[i] = libm::sqrt(c2);
        }

        let h = t.period;
        let tf = t.filter;
        // Chords between setpoints stray at most a·h²/8 per joint from the
        // curve; on straight pieces they stay on the line, so only blends
        // (and the line within one period of them) need that allowance.
        // The jerk filter's average over T seconds lies within a·T²/24 of the
        // curve at the window's middle (and on the line where the whole
        // window is). In metres through the space's motion bound.
        let stray: [f32; DOF] = core::array::from_fn(|j| {
            let x = amax[j] * (h * h / 8.0 + tf * tf / 24.0);
            let r = x as f32;
            // Rounded up: it must stay a bound.
            if f64::from(r) < x { r.next_up() } else { r }
        });
        let blend_floor = PLANNER_FLOOR + space.motion_bound(&[0.0; DOF], &stray);
        let budget = settings.certify_budget;
        let mut counters = Counters::default();
        if settings.check_segments {
            let mut ends = [0.0f32; W];
            for k in 0..n {
                let idx = t.corners[k].idx as usize;
                let c = space.clearance(&path[idx]);
                counters.clearance_evals += 1;
                if c.is_nan() || c <= 0.0 {
                    return Err(TrajError::WaypointInCollision {
                        waypoint: idx,
                        clearance: c,
                    });
                }
                ends[k] = c;
            }
            for k in 0..n.saturating_sub(1) {
                let (a, b) = (t.corners[k].idx as usize, t.corners[k + 1].idx as usize);
                // Exactly the planner's check of the same edge (within the budget).
                let line = Line {
                    a: path[a],
                    b: path[b],
                };
                let e = [ends[k], ends[k + 1]];
                if !certify_with_ends(space, &line, e, PLANNER_FLOOR, budget, &mut counters) {
                    return Err(TrajError::SegmentNotCertified { from: a, to: b });
                }
            }
        }

        let mut shrinks = [0u8; W];
        let mut certified = [f32::NAN; W];
        loop {
            t.passes(&cap, &shrinks, settings.max_shrinks);
            let mut all_ok = true;
            for i in 1..n.saturating_sub(1) {
                let lambda = t.corners[i].lambda;
                if lambda == 0.0 || t.corners[i].tau_hat == 0.0 || lambda == certified[i] {
                    continue;
                }
                let ok =
                    t.certify_blend(i, space, blend_floor, h + tf / 2.0, budget, &mut counters);
                if ok {
                    certified[i] = lambda;
                } else {
                    shrinks[i] = shrinks[i].saturating_add(1);
                    t.stats.shrinks += 1;
                    all_ok = false;
                }
            }
            if all_ok {
                break;
            }
        }
        t.stats.clearance_evals = counters.clearance_evals;
        for i in 1..n.saturating_sub(1) {
            if t.corners[i].lambda == 0.0 {
                t.stats.stops += 1;
            } else {
                t.stats.blends += 1;
            }
        }

        // Rest at every interior stop for the filter window (so that no
        // average mixes the segments before and after it) and up to the next
        // setpoint time (so that no chord between setpoints cuts the corner).
        let mut duration = 0.0f64;
        for k in 0..n.saturating_sub(1) {
            if k > 0 && t.corners[k].lambda == 0.0 {
                let settled = duration + tf;
                let dwell = (tf + libm::ceil(settled / h) * h - settled).max(0.0);
                // Rounded up, so that the setpoint falls inside the rest.
                let d = dwell as f32;
                t.corners[k].dwell = if f64::from(d) < dwell { d.next_up() } else { d };
            }
            // In piece order, so the sum is that of every `piece(p).dur`.
            for dur in t.segment_durations(k) {
                duration += dur;
            }
        }
        duration += tf;
        let steps = libm::ceil(duration / h);
        if !(steps <= MAX_STEPS) {
            return Err(TrajError::TooLong {
                duration: duration as f32,
            });
        }
        t.duration = duration;
        t.steps = steps as u32;
        t.stop_and_go = (0..n.saturating_sub(1))
            .map(|k| {
                let (sigma, alpha) = (f64::from(t.corners[k].sigma), f64::from(t.corners[k].alpha));
                if sq(sigma) / alpha <= 1.0 {
                    1.0 / sigma + sigma / alpha
                } else {
                    2.0 / libm::sqrt(alpha)
                }
            })
            .sum::<f64>()
            + tf * n.saturating_sub(1) as f64;
        Ok(t)
    }

    /// Certifies blend `i` and the straight stretches within `reach` seconds
    /// before and after it at `floor`. The curves are evaluated in `f32`
    /// ([`Blend`], [`Approach`]), so each one's floor is raised by the
    /// motion bound of its evaluation error; each clearance at an end the
    /// blend shares with an approach (the same configuration, bit for bit)
    /// is measured once.
    fn certify_blend<S: Space<DOF> + ?Sized>(
        &self,
        i: usize,
        space: &S,
        floor: f32,
        reach: f64,
        budget: u32,
        counters: &mut Counters,
    ) -> bool {
        let bz = self.blend(i);
        let blend = Blend::new(&bz);
        // Each curve's floor, raised by the motion bound of its f32
        // evaluation's error and rounded up.
        let raised =
            |allowance: &[f32; DOF]| (floor + space.motion_bound(&[0.0; DOF], allowance)).next_up();
        let (qa, qc) = (blend.at(0.0), blend.at(1.0));
        let (ca, cc) = (space.clearance(&qa), space.clearance(&qc));
        counters.clearance_evals += 2;
        let blend_floor = raised(&blend.allowance());
        if !certify_with_ends(space, &blend, [ca, cc], blend_floor, budget, counters) {
            return false;
        }
        let [before, after] = self
            .blend_approaches(i, &bz, reach)
            .map(|s| Approach::new(&s));
        let bits = |q: &Joints| q.map(f32::to_bits);
        // The approach before ends where the blend starts (both are that
        // point rounded once); the one after starts where it ends.
        let mut shared = |q: &Joints, known: &Joints, c: f32| {
            if bits(q) == bits(known) {
                c
            } else {
                counters.clearance_evals += 1;
                space.clearance(q)
            }
        };
        let before_end = shared(&before.at(1.0), &qa, ca);
        let after_start = shared(&after.at(0.0), &qc, cc);
        let before_start = space.clearance(&before.at(0.0));
        counters.clearance_evals += 1;
        let ends = [before_start, before_end];
        if !certify_with_ends(
            space,
            &before,
            ends,
            raised(&before.allowance()),
            budget,
            counters,
        ) {
            return false;
        }
        let after_end = space.clearance(&after.at(1.0));
        counters.clearance_evals += 1;
        let ends = [after_start, after_end];
        certify_with_ends(
            space,
            &after,
            ends,
            raised(&after.allowance()),
            budget,
            counters,
        )
    }

    /// Sets every corner's `λ`: its cap (halved per shrink, 0 past
    /// `max_shrinks`), then a backward and a forward pass so that each
    /// segment's acceleration can take it from one corner speed to the next
    /// in the length the two blends leave free.
    fn passes(&mut self, cap: &[f64; W], shrinks: &[u8; W], max_shrinks: u8) {
        let n = self.n;
        let mut lam = [0.0f64; W];
        for i in 1..n.saturating_sub(1) {
            lam[i] = if shrinks[i] > max_shrinks {
                0.0
            } else {
                cap[i] * libm::pow(0.5, f64::from(shrinks[i]))
            };
        }
        // On segment k (σ, α), entering at rate λ_k σ after a blend that used
        // λ_k² σ τ̂_k of it and leaving at λ_{k+1} σ before one using
        // λ_{k+1}² σ τ̂_{k+1}: |σ_out² − σ_in²| ≤ 2α·(1 − both portions).
        // Every λ is rounded down to the f32 it will be stored as before any
        // later bound uses it, so the stored values meet every constraint
        // (a constraint met tightly with a value later rounded down is not).
        let down = |x: f64| {
            let l = x as f32;
            f64::from(if f64::from(l) > x { l.next_down() } else { l })
        };
        for l in lam.iter_mut() {
            *l = down(*l);
        }
        let bound = |c: &Corner, tau_this: f64, lam_other: f64, tau_other: f64| {
            let (sigma, alpha) = (f64::from(c.sigma), f64::from(c.alpha) * (1.0 - PASS_MARGIN));
            let num =
                sq(lam_other) * sq(sigma) + 2.0 * alpha * (1.0 - sq(lam_other) * sigma * tau_other);
            let den = sq(sigma) + 2.0 * alpha * sigma * tau_this;
            libm::sqrt(num.max(0.0) / den)
        };
        for k in (1..n.saturating_sub(1)).rev() {
            let c = &self.corners[k];
            let b = bound(
                c,
                f64::from(c.tau_hat),
                lam[k + 1],
                f64::from(self.corners[k + 1].tau_hat),
            );
            lam[k] = down(lam[k].min(b));
        }
        for k in 0..n.saturating_sub(2) {
            let c = &self.corners[k];
            let b = bound(
                c,
                f64::from(self.corners[k + 1].tau_hat),
                lam[k],
                f64::from(c.tau_hat),
            );
            lam[k + 1] = down(lam[k + 1].min(b));
        }
        for i in 0..n {
            let l = lam[i] as f32;
            self.corners[i].lambda = if f64::from(l) > lam[i] {
                l.next_down()
            } else {
                l
            };
        }
    }
}
