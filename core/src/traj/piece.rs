//! The motion as constant-acceleration pieces: per segment the blend at its
//! first corner, then its speed ramp (accelerate, cruise, decelerate).

use super::table::Trajectory;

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
    /// At rest at `q`, for no time.
    pub(super) fn at_rest(q: [f64; 6]) -> Self {
        Piece {
            dur: 0.0,
            q0: q,
            v0: [0.0; 6],
            a: [0.0; 6],
        }
    }
}

/// Segment `k`'s scalar speed ramp (a trapezoid: accelerate, cruise,
/// decelerate) along `q_k + s·Δq_k`: from `s_a` at rate `r_in` to `s_b` (at
/// the next corner's rate), peaking at `r_peak`, with acceleration `alpha`.
struct Ramp {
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

    fn ramp(&self, k: usize) -> Ramp {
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
        Ramp {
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

    /// The durations of segment `k`'s pieces: its blend (or rest) and its
    /// accelerate, cruise and decelerate parts; exactly the `dur` of
    /// [`piece`](Self::piece) `4k` to `4k + 3`, without their positions and
    /// velocities (software `f64` on a Cortex-M4F) and with one ramp for all
    /// three parts.
    pub(super) fn segment_durations(&self, k: usize) -> [f64; MAX_PARTS] {
        let c = &self.corners[k];
        let first = if k == 0 || c.lambda == 0.0 {
            f64::from(c.dwell)
        } else {
            // `blend_parts`'s τ, and `piece`'s duration for it.
            let tau = f64::from(c.lambda) * f64::from(c.tau_hat);
            if tau <= 0.0 { 0.0 } else { 2.0 * tau }
        };
        let pr = self.ramp(k);
        [first, pr.t_acc, pr.t_cruise, pr.t_dec]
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
        let pr = self.ramp(k);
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
}
