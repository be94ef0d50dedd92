//! The corner table: a trajectory's whole state, and what follows from it
//! directly (waypoints, blends as curves, the public figures).

use super::curves::{Bezier, Segment};
use crate::kinematics::Joints;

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

pub(super) const EMPTY: Corner = Corner {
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
    pub(super) duration: f64,
    pub(super) stop_and_go: f64,
    pub(super) velocity: [f32; 6],
    pub(super) acceleration: [f32; 6],
    pub(super) stats: TrajStats,
}

impl<'p, const W: usize> Trajectory<'p, W> {
    /// Size of a `Trajectory<W>`, bytes.
    pub const BYTES: usize = core::mem::size_of::<Self>();
    /// Size of its corner table, bytes (24 per corner).
    pub const TABLE_BYTES: usize = core::mem::size_of::<[Corner; W]>();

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
    /// blend `i` (`bz`, its [`blend`](Self::blend)) starts and after it ends
    /// (clipped to their segments).
    pub(super) fn blend_approaches(&self, i: usize, bz: &Bezier, h: f64) -> [Segment; 2] {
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
            clip(bz.a[j] - back * d0[j], p0[j].min(p1[j]), p0[j].max(p1[j]))
        });
        let p2 = self.q(i + 1);
        let after: [f64; 6] = core::array::from_fn(|j| {
            clip(bz.c[j] + fwd * d1[j], p1[j].min(p2[j]), p1[j].max(p2[j]))
        });
        [
            Segment { a: before, b: bz.a },
            Segment { a: bz.c, b: after },
        ]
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

/// `x.clamp(lo, hi)` without its panic when `lo > hi` or either is NaN (which would
/// link core's float formatting, about 18 KiB, into the firmware for the message):
/// the same result whenever `clamp` returns.
pub(super) fn clip(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}
