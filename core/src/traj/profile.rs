//! Building a [`Trajectory`]: validation, corner speeds, blend certification.

use super::certify::{Bezier, Line, certify};
use super::{ClearanceModel, Settings, TrajError};
use crate::kinematics::{JointLimits, Joints, LimitError};

/// The limits used inside are `(1 − LIMIT_MARGIN)·limit`, so that storing the
/// table in `f32` (relative error 6·10⁻⁸) can never push a joint past a limit.
const LIMIT_MARGIN: f64 = 1e-5;
/// Head-room kept by the corner-speed passes for the same reason.
const PASS_MARGIN: f64 = 1e-6;
/// Clearance kept on top of the chord slack, metres: covers rounding the
/// checked configurations to `f32`.
const SLACK_M: f64 = 1e-6;
/// Most setpoints a trajectory may have (`f32` time stays exact to the period).
const MAX_STEPS: f64 = 16_777_216.0;

/// One distinct waypoint and the segment that starts there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Corner {
    /// Index of the waypoint in the caller's path.
    pub idx: u16,
    /// Speed through this corner as a fraction of the neighbouring segments'
    /// top speeds; 0 at the ends and at full stops.
    pub lambda: f32,
    /// The blend's half-duration at `λ = 1`, seconds (0 at the ends).
    pub tau_hat: f32,
    /// Top rate of the segment starting here, 1/s (0 for the last waypoint).
    pub sigma: f32,
    /// Acceleration limit of that segment's scalar, 1/s² (0 for the last).
    pub alpha: f32,
    /// At an interior stop: time at rest there, seconds (the jerk window plus
    /// less than one period), so that the arm is at rest on the waypoint at a
    /// setpoint's time.
    pub dwell: f32,
}

const EMPTY: Corner = Corner {
    idx: 0,
    lambda: 0.0,
    tau_hat: 0.0,
    sigma: 0.0,
    alpha: 0.0,
    dwell: 0.0,
};

/// What building a trajectory found and spent.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TrajStats {
    /// Distinct waypoints (repeats removed).
    pub waypoints: usize,
    /// Interior waypoints passed with a blend.
    pub blends: usize,
    /// Interior waypoints where the motion comes to rest (tolerance 0, a
    /// reversal too sharp for the tolerance at any useful speed, or a blend
    /// that could not be made collision-free).
    pub stops: usize,
    /// Times a blend was halved because it was not certified collision-free.
    pub shrinks: usize,
    /// Clearance evaluations spent certifying segments and blends.
    pub clearance_evals: u32,
}

/// A time-parameterised path: a table of at most `W` corners, borrowing the
/// path it was built from. Setpoints come from [`setpoints`](Self::setpoints).
///
/// Size: [`Self::BYTES`] = 24·`W` bytes of corner table
/// ([`Self::TABLE_BYTES`]) plus 152 bytes on a 64-bit host, fewer on a 32-bit
/// MCU (the path slice, durations, statistics and limits): 1688 bytes for
/// `W = 64` on x86-64.
#[derive(Clone, Debug)]
pub struct Trajectory<'p, const W: usize> {
    pub(super) path: &'p [Joints],
    pub(super) corners: [Corner; W],
    pub(super) n: usize,
    pub(super) period: f64,
    /// Length of the jerk-limiting moving-average window, seconds (0 = none).
    pub(super) filter: f64,
    pub(super) steps: u32,
    duration: f64,
    stop_and_go: f64,
    velocity: [f32; 6],
    acceleration: [f32; 6],
    stats: TrajStats,
}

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
    /// Size of a `Trajectory<W>`, bytes.
    pub const BYTES: usize = core::mem::size_of::<Self>();
    /// Size of its corner table, bytes (24 per corner).
    pub const TABLE_BYTES: usize = core::mem::size_of::<[Corner; W]>();

    /// Parameterises `path` (waypoints in radians) under `limits` (velocity and
    /// acceleration scaled by `settings.speed` and its square), checking the
    /// motion against `model`. See the [module docs](super) for the method.
    ///
    /// Repeated waypoints are dropped; a single distinct waypoint gives a
    /// one-setpoint trajectory at rest.
    ///
    /// Cost: one clearance evaluation per waypoint plus the certified walks
    /// (each segment once, each blend once per corner speed tried), and
    /// about 21·`W` bytes of stack for the corner-speed work arrays.
    pub fn new<M: ClearanceModel + ?Sized>(
        path: &'p [Joints],
        limits: &JointLimits,
        settings: &Settings,
        model: &M,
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

        let radii = model.sweep_radii().map(f64::from);
        let h = t.period;
        // Chords between setpoints stray at most a·h²/8 per joint from the
        // curve; on straight pieces they stay on the line, so only blends
        // (and the line within one period of them) need that slack.
        // The jerk filter's average over T seconds lies within a·T²/24 of the
        // curve at the window's middle (and on the line where the whole window is).
        let tf = t.filter;
        let chord_slack = SLACK_M
            + (0..6)
                .map(|j| radii[j] * amax[j] * (h * h / 8.0 + tf * tf / 24.0))
                .sum::<f64>();
        let mut evals = 0u32;
        if settings.check_segments {
            for k in 0..n {
                let idx = t.corners[k].idx as usize;
                let c = model.clearance(&path[idx]);
                if c.is_nan() || c <= 0.0 {
                    return Err(TrajError::WaypointInCollision {
                        waypoint: idx,
                        clearance: c,
                    });
                }
            }
            for k in 0..n.saturating_sub(1) {
                let line = Line {
                    a: t.q(k),
                    b: t.q(k + 1),
                };
                if !certify(
                    model,
                    &line,
                    &radii,
                    SLACK_M,
                    settings.certify_budget,
                    &mut evals,
                ) {
                    let (from, to) = (t.corners[k].idx as usize, t.corners[k + 1].idx as usize);
                    return Err(TrajError::SegmentNotCertified { from, to });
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
                let budget = settings.certify_budget;
                let ok = certify(model, &t.blend(i), &radii, chord_slack, budget, &mut evals)
                    && t.blend_approaches(i, h + tf / 2.0)
                        .iter()
                        .all(|line| certify(model, line, &radii, chord_slack, budget, &mut evals));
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
        t.stats.clearance_evals = evals;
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
        for p in 0..t.piece_count() {
            let k = p / super::stream::MAX_PARTS;
            if p % super::stream::MAX_PARTS == 0 && k > 0 && t.corners[k].lambda == 0.0 {
                let settled = duration + tf;
                let dwell = (tf + libm::ceil(settled / h) * h - settled).max(0.0);
                // Rounded up, so that the setpoint falls inside the rest.
                let d = dwell as f32;
                t.corners[k].dwell = if f64::from(d) < dwell { d.next_up() } else { d };
            }
            duration += t.piece(p).dur;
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

    /// Waypoint `k` (of the distinct ones), radians, as `f64`.
    pub(super) fn q(&self, k: usize) -> [f64; 6] {
        self.path[self.corners[k].idx as usize].map(f64::from)
    }

    /// `q_{k+1} − q_k`, radians (exact: a difference of two `f32` in `f64`).
    pub(super) fn delta(&self, k: usize) -> [f64; 6] {
        let (a, b) = (self.q(k), self.q(k + 1));
        core::array::from_fn(|j| b[j] - a[j])
    }

    /// Velocity change across corner `i` at `λ = 1`, rad/s.
    pub(super) fn dv_hat(&self, i: usize) -> [f64; 6] {
        let (d0, d1) = (self.delta(i - 1), self.delta(i));
        let (s0, s1) = (
            f64::from(self.corners[i - 1].sigma),
            f64::from(self.corners[i].sigma),
        );
        core::array::from_fn(|j| s1 * d1[j] - s0 * d0[j])
    }

    /// The blend at corner `i` as a Bézier, and its velocities in and out.
    pub(super) fn blend(&self, i: usize) -> Bezier {
        let (b, vin, vout, tau) = self.blend_parts(i);
        Bezier {
            a: core::array::from_fn(|j| b[j] - vin[j] * tau),
            b,
            c: core::array::from_fn(|j| b[j] + vout[j] * tau),
        }
    }

    /// The straight stretches the arm covers within one period `h` before
    /// blend `i` starts and after it ends (clipped to their segments).
    pub(super) fn blend_approaches(&self, i: usize, h: f64) -> [Line; 2] {
        let bz = self.blend(i);
        let (d0, d1) = (self.delta(i - 1), self.delta(i));
        let (s0, s1) = (
            f64::from(self.corners[i - 1].sigma),
            f64::from(self.corners[i].sigma),
        );
        let (p0, p1) = (self.q(i - 1), self.q(i));
        // The segment's rate never exceeds σ, so one period covers at most σ·h of it.
        let back = (s0 * h).min(1.0);
        let fwd = (s1 * h).min(1.0);
        let before: [f64; 6] = core::array::from_fn(|j| {
            (bz.a[j] - back * d0[j]).clamp(p0[j].min(p1[j]), p0[j].max(p1[j]))
        });
        let p2 = self.q(i + 1);
        let after: [f64; 6] = core::array::from_fn(|j| {
            (bz.c[j] + fwd * d1[j]).clamp(p1[j].min(p2[j]), p1[j].max(p2[j]))
        });
        [Line { a: before, b: bz.a }, Line { a: bz.c, b: after }]
    }

    /// Corner `i`'s waypoint, velocity in, velocity out (rad/s) and half-duration `τ` (s).
    pub(super) fn blend_parts(&self, i: usize) -> ([f64; 6], [f64; 6], [f64; 6], f64) {
        let c = &self.corners[i];
        let lambda = f64::from(c.lambda);
        let (d0, d1) = (self.delta(i - 1), self.delta(i));
        let (s0, s1) = (
            lambda * f64::from(self.corners[i - 1].sigma),
            lambda * f64::from(c.sigma),
        );
        let vin = d0.map(|x| s0 * x);
        let vout = d1.map(|x| s1 * x);
        (self.q(i), vin, vout, lambda * f64::from(c.tau_hat))
    }

    /// Length of the jerk limit's moving-average window, seconds (0 without one).
    pub fn jerk_window(&self) -> f32 {
        self.filter as f32
    }

    /// Duration of the motion, seconds (the last setpoint is at
    /// `⌈duration/period⌉·period`).
    pub fn duration(&self) -> f32 {
        self.duration as f32
    }

    /// Duration of the same path with a full stop at every waypoint (one
    /// synchronised rest-to-rest trapezoid per segment, each lengthened by
    /// the jerk window if there is one), seconds.
    pub fn stop_and_go_duration(&self) -> f32 {
        self.stop_and_go as f32
    }

    /// Number of setpoints the stream yields, `⌈duration/period⌉ + 1`.
    pub fn setpoint_count(&self) -> usize {
        self.steps as usize + 1
    }

    /// The control period, seconds.
    pub fn period(&self) -> f32 {
        self.period as f32
    }

    /// The limits the motion obeys: velocity (rad/s) and acceleration (rad/s²)
    /// per joint, already scaled by the speed fraction.
    pub fn limits(&self) -> ([f32; 6], [f32; 6]) {
        (self.velocity, self.acceleration)
    }

    /// What building found and spent.
    pub fn stats(&self) -> TrajStats {
        self.stats
    }

    /// The speed through each distinct waypoint as a fraction of the
    /// neighbouring segments' top speeds (0 at the ends and at stops), with
    /// the waypoint's index in the path.
    pub fn corner_speeds(&self) -> impl Iterator<Item = (usize, f32)> + '_ {
        self.corners[..self.n]
            .iter()
            .map(|c| (c.idx as usize, c.lambda))
    }
}
