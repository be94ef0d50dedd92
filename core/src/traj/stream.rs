//! The setpoint stream: the motion as constant-acceleration pieces, sampled
//! every control period.

use super::Setpoint;
use super::profile::Trajectory;

/// Pieces per segment: the blend at its first corner, accelerate, cruise, decelerate.
pub(super) const MAX_PARTS: usize = 4;

/// A stretch of constant joint acceleration: `q(τ) = q0 + v0·τ + a·τ²/2`,
/// `0 ≤ τ ≤ dur`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Piece {
    /// Duration, seconds.
    pub dur: f64,
    /// Position at the start, radians.
    pub q0: [f64; 6],
    /// Velocity at the start, rad/s.
    pub v0: [f64; 6],
    /// Acceleration, rad/s².
    pub a: [f64; 6],
}

impl Piece {
    fn at_rest(q: [f64; 6]) -> Self {
        Piece {
            dur: 0.0,
            q0: q,
            v0: [0.0; 6],
            a: [0.0; 6],
        }
    }
}

/// Segment `k`'s scalar motion along `q_k + s·Δq_k`: from `s_a` at rate
/// `r_in` to `s_b` (at the next corner's rate), peaking at `r_peak`, with acceleration `alpha`.
struct Profile {
    s_a: f64,
    s_b: f64,
    r_in: f64,
    r_peak: f64,
    alpha: f64,
    d_acc: f64,
    d_dec: f64,
    t_acc: f64,
    t_cruise: f64,
    t_dec: f64,
}

impl<'p, const W: usize> Trajectory<'p, W> {
    /// Pieces in the whole motion: per segment a blend (at its first corner)
    /// then accelerate, cruise, decelerate. Zero-duration pieces are kept.
    pub(super) fn piece_count(&self) -> usize {
        MAX_PARTS * self.n.saturating_sub(1)
    }

    fn profile(&self, k: usize) -> Profile {
        let c0 = &self.corners[k];
        let c1 = &self.corners[k + 1];
        let (sigma, alpha) = (f64::from(c0.sigma), f64::from(c0.alpha));
        let (l0, l1) = (f64::from(c0.lambda), f64::from(c1.lambda));
        let s_a = l0 * l0 * sigma * f64::from(c0.tau_hat);
        let s_b = 1.0 - l1 * l1 * sigma * f64::from(c1.tau_hat);
        let (r_in, r_out) = (l0 * sigma, l1 * sigma);
        let dist = (s_b - s_a).max(0.0);
        let mut alpha_eff = alpha;
        let need = (r_in * r_in - r_out * r_out).abs();
        if need > 2.0 * alpha * dist && dist > 0.0 {
            // Only by rounding: the passes keep 1e-6 of head-room in the
            // stored f32 values (no excess above 1e-12 in any test), and the
            // table's α is 1e-5 below the true limit.
            alpha_eff = need / (2.0 * dist);
            debug_assert!(
                alpha_eff <= alpha * (1.0 + 1e-5),
                "segment {k}: {alpha_eff} > {alpha}"
            );
        }
        let peak2 = (2.0 * alpha_eff * dist + r_in * r_in + r_out * r_out) / 2.0;
        let r_peak = libm::sqrt(peak2).min(sigma).max(r_in).max(r_out);
        let (t_acc, t_dec) = if alpha_eff.is_finite() && alpha_eff > 0.0 {
            ((r_peak - r_in) / alpha_eff, (r_peak - r_out) / alpha_eff)
        } else {
            (0.0, 0.0)
        };
        let d_acc = (r_peak + r_in) / 2.0 * t_acc;
        let d_dec = (r_peak + r_out) / 2.0 * t_dec;
        let d_cruise = (dist - d_acc - d_dec).max(0.0);
        let t_cruise = if r_peak > 0.0 { d_cruise / r_peak } else { 0.0 };
        Profile {
            s_a,
            s_b,
            r_in,
            r_peak,
            alpha: alpha_eff,
            d_acc,
            d_dec,
            t_acc,
            t_cruise,
            t_dec,
        }
    }

    /// Piece number `p` of the motion (`p < piece_count()`).
    pub(super) fn piece(&self, p: usize) -> Piece {
        let (k, part) = (p / MAX_PARTS, p % MAX_PARTS);
        if part == 0 {
            if k == 0 || self.corners[k].lambda == 0.0 {
                // A stop (or the start): at rest on the waypoint until the next setpoint time.
                let mut rest = Piece::at_rest(self.q(k));
                rest.dur = f64::from(self.corners[k].dwell);
                return rest;
            }
            let (q, vin, vout, tau) = self.blend_parts(k);
            if tau <= 0.0 {
                return Piece {
                    dur: 0.0,
                    q0: q,
                    v0: vin,
                    a: [0.0; 6],
                };
            }
            return Piece {
                dur: 2.0 * tau,
                q0: core::array::from_fn(|j| q[j] - vin[j] * tau),
                v0: vin,
                a: core::array::from_fn(|j| (vout[j] - vin[j]) / (2.0 * tau)),
            };
        }
        let pr = self.profile(k);
        let (s0, r0, acc, dur) = match part {
            1 => (pr.s_a, pr.r_in, pr.alpha, pr.t_acc),
            2 => (pr.s_a + pr.d_acc, pr.r_peak, 0.0, pr.t_cruise),
            // Anchored at the end so the segment lands exactly where the next blend starts.
            _ => (pr.s_b - pr.d_dec, pr.r_peak, -pr.alpha, pr.t_dec),
        };
        let (q, dq) = (self.q(k), self.delta(k));
        Piece {
            dur,
            q0: core::array::from_fn(|j| q[j] + s0 * dq[j]),
            v0: dq.map(|x| r0 * x),
            a: dq.map(|x| acc * x),
        }
    }

    /// The setpoint stream, one per control period from `t = 0` to the last
    /// at `⌈duration/period⌉·period`. Each call starts from the beginning.
    pub fn setpoints(&self) -> Setpoints<'_, 'p, W> {
        let start = self.q(0);
        Setpoints {
            traj: self,
            k: 0,
            lead: Cursor::new(start),
            lag: Cursor::new(start),
        }
    }
}

/// A walk through the pieces in time order, keeping `∫₀ᵗ (q − q_start) ds`.
#[derive(Clone, Debug)]
struct Cursor {
    next_piece: usize,
    piece: Piece,
    /// Start time of `piece`, seconds.
    t0: f64,
    /// `∫ (q − q_start)` from 0 to `t0`, rad·s.
    integral: [f64; 6],
}

impl Cursor {
    fn new(start: [f64; 6]) -> Self {
        Cursor {
            next_piece: 0,
            piece: Piece::at_rest(start),
            t0: 0.0,
            integral: [0.0; 6],
        }
    }

    /// Position, velocity and integral at `t` (non-decreasing from call to
    /// call; before 0 the arm rests on the start, after the end on the goal).
    fn at<const W: usize>(
        &mut self,
        tr: &Trajectory<'_, W>,
        t: f64,
        start: &[f64; 6],
    ) -> [[f64; 6]; 3] {
        let count = tr.piece_count();
        // 1 ns of grace: a stop's dwell is stored in f32, and a setpoint meant
        // to land on the rest there must not slip into the next piece.
        while t > self.t0 + self.piece.dur + 1e-9 && self.next_piece < count {
            let p = &self.piece;
            let d = p.dur;
            for j in 0..6 {
                self.integral[j] +=
                    (p.q0[j] - start[j]) * d + p.v0[j] * d * d / 2.0 + p.a[j] * d * d * d / 6.0;
            }
            self.t0 += d;
            self.piece = tr.piece(self.next_piece);
            self.next_piece += 1;
        }
        let p = &self.piece;
        let raw = t - self.t0;
        let tau = raw.clamp(0.0, p.dur);
        let q: [f64; 6] =
            core::array::from_fn(|j| p.q0[j] + p.v0[j] * tau + 0.5 * p.a[j] * tau * tau);
        let v: [f64; 6] = core::array::from_fn(|j| p.v0[j] + p.a[j] * tau);
        // Past the clamp (before the start, after the goal) the arm is at rest.
        let i: [f64; 6] = core::array::from_fn(|j| {
            self.integral[j]
                + (p.q0[j] - start[j]) * tau
                + p.v0[j] * tau * tau / 2.0
                + p.a[j] * tau * tau * tau / 6.0
                + (q[j] - start[j]) * (raw - tau)
        });
        [q, v, i]
    }
}

/// Iterator over a [`Trajectory`]'s setpoints, computed on the fly: it walks
/// the corner table forward with one cursor (two with a jerk limit: at `t`
/// and at `t − T`), each holding one constant-acceleration piece, about 440
/// bytes in all; a whole stream costs `O(setpoints + waypoints)`.
///
/// With a jerk limit the setpoint at `t` is the average of the motion over
/// `[t − T, t]` (`T` = [`Trajectory::jerk_window`]), from the integral of
/// the position at the two ends; its velocity is `(q(t) − q(t − T))/T`.
#[derive(Clone, Debug)]
pub struct Setpoints<'t, 'p, const W: usize> {
    traj: &'t Trajectory<'p, W>,
    k: u32,
    lead: Cursor,
    lag: Cursor,
}

impl<const W: usize> Iterator for Setpoints<'_, '_, W> {
    type Item = Setpoint;

    fn next(&mut self) -> Option<Setpoint> {
        let tr = self.traj;
        if self.k > tr.steps {
            return None;
        }
        let k = self.k;
        self.k += 1;
        let t = f64::from(k) * tr.period;
        if k == 0 || k == tr.steps {
            // Exactly the first / last waypoint, at rest.
            let q = if k == 0 {
                tr.path[tr.corners[0].idx as usize]
            } else {
                tr.path[tr.corners[tr.n - 1].idx as usize]
            };
            return Some(Setpoint {
                t: t as f32,
                q,
                qd: [0.0; 6],
            });
        }
        let start = tr.q(0);
        let [q, v, i] = self.lead.at(tr, t, &start);
        if tr.filter <= 0.0 {
            return Some(Setpoint {
                t: t as f32,
                q: q.map(|x| x as f32),
                qd: v.map(|x| x as f32),
            });
        }
        let w = tr.filter;
        let [q_lag, _, i_lag] = self.lag.at(tr, t - w, &start);
        let qf = core::array::from_fn(|j| (start[j] + (i[j] - i_lag[j]) / w) as f32);
        let qd = core::array::from_fn(|j| ((q[j] - q_lag[j]) / w) as f32);
        Some(Setpoint {
            t: t as f32,
            q: qf,
            qd,
        })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = (self.traj.steps as usize + 1).saturating_sub(self.k as usize);
        (left, Some(left))
    }
}

impl<const W: usize> ExactSizeIterator for Setpoints<'_, '_, W> {}
