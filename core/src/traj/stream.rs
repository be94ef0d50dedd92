//! The setpoint stream: the motion's pieces sampled every control period.

use super::Setpoint;
use super::piece::Piece;
use super::table::Trajectory;

impl<'p, const W: usize> Trajectory<'p, W> {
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
        let tau = super::table::clip(raw, 0.0, p.dur);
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
