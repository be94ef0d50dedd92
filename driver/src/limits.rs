//! Joint limit checks shared by both ends, in integer micro-units so the
//! sender and the box agree to the last µrad.

use core::fmt;

use crate::msg::{DOF, MicroRad, SetpointMsg, WireLimits, rad_to_urad};

/// Joint limits given in SI units could not be used.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum LimitsError {
    /// Joint `joint` (0-based): range not finite, empty, or beyond ±2147 rad.
    Position {
        /// 0-based joint index.
        joint: usize,
    },
    /// Joint `joint` (0-based): speed limit not finite, not positive, or above 4294 rad/s.
    Velocity {
        /// 0-based joint index.
        joint: usize,
    },
}

impl fmt::Display for LimitsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            LimitsError::Position { joint } => {
                write!(
                    f,
                    "joint {}: position range is not a finite, non-empty range",
                    joint + 1
                )
            }
            LimitsError::Velocity { joint } => {
                write!(
                    f,
                    "joint {}: speed limit is not a finite positive number",
                    joint + 1
                )
            }
        }
    }
}

impl core::error::Error for LimitsError {}

/// Rounding allowance of the speed check, µrad: the two positions of a step
/// are each rounded to the nearest µrad, so their difference may exceed the
/// true motion by up to 1 µrad (at 500 Hz, 5·10⁻⁴ rad/s over the limit at most).
pub const QUANTISATION_SLACK_URAD: u64 = 1;

impl WireLimits {
    /// Limits from radians and rad/s (positions rounded to the nearest µrad,
    /// speeds rounded down to the µrad/s).
    pub fn from_si(position: &[[f32; 2]; DOF], velocity: &[f32; DOF]) -> Result<Self, LimitsError> {
        let mut out = WireLimits {
            position: [[0; 2]; DOF],
            velocity: [0; DOF],
        };
        for j in 0..DOF {
            let (lo, hi) = match (rad_to_urad(position[j][0]), rad_to_urad(position[j][1])) {
                (Some(lo), Some(hi)) if lo < hi => (lo, hi),
                _ => return Err(LimitsError::Position { joint: j }),
            };
            out.position[j] = [lo, hi];
            let v = velocity[j];
            if !(v.is_finite() && v > 0.0 && f64::from(v) * 1e6 < f64::from(u32::MAX)) {
                return Err(LimitsError::Velocity { joint: j });
            }
            out.velocity[j] = (f64::from(v) * 1e6) as u32;
            if out.velocity[j] == 0 {
                return Err(LimitsError::Velocity { joint: j });
            }
        }
        Ok(out)
    }

    /// The first joint (0-based) where `self` is wider than `outer`, if any.
    pub fn first_exceeding(&self, outer: &WireLimits) -> Option<usize> {
        (0..DOF).find(|&j| {
            self.position[j][0] < outer.position[j][0]
                || self.position[j][1] > outer.position[j][1]
                || self.position[j][0] >= self.position[j][1]
                || self.velocity[j] > outer.velocity[j]
        })
    }

    /// Checks `sp` against the limits, moving from `prev` (µrad).
    ///
    /// The speed check allows [`QUANTISATION_SLACK_URAD`]: both positions
    /// were rounded to the µrad, so a motion exactly at the speed limit can
    /// differ by up to 1 µrad from `v · duration` on the wire.
    // Joint j is read from three arrays at once.
    #[allow(clippy::needless_range_loop)]
    pub fn check(&self, prev: &MicroRad, sp: &SetpointMsg) -> Result<(), Violation> {
        for j in 0..DOF {
            let [lo, hi] = self.position[j];
            if sp.q[j] < lo || sp.q[j] > hi {
                return Err(Violation::Position { joint: j });
            }
        }
        for j in 0..DOF {
            let dq = (i64::from(sp.q[j]) - i64::from(prev[j])).unsigned_abs();
            let dq = dq.saturating_sub(QUANTISATION_SLACK_URAD);
            // |Δq| / duration ≤ v  ⇔  |Δq| · 10⁶ ≤ v · duration (µrad, µs, µrad/s).
            if u128::from(dq) * 1_000_000
                > u128::from(self.velocity[j]) * u128::from(sp.duration_us)
            {
                return Err(Violation::Velocity { joint: j });
            }
        }
        Ok(())
    }
}

/// Which limit a setpoint breaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Violation {
    /// Outside joint `joint`'s position range (0-based).
    Position {
        /// 0-based joint index.
        joint: usize,
    },
    /// Faster than joint `joint`'s speed limit (0-based).
    Velocity {
        /// 0-based joint index.
        joint: usize,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lim() -> WireLimits {
        WireLimits::from_si(&[[-1.0, 1.0]; DOF], &[2.0; DOF]).unwrap()
    }

    #[test]
    fn speed_at_the_limit_plus_rounding_passes_two_urad_more_fails() {
        let l = lim();
        let prev = [0; DOF];
        // 2 rad/s for 8 ms = 16 000 µrad, plus 1 µrad of rounding.
        let mut sp = SetpointMsg {
            q: [0, 0, 16_001, 0, 0, 0],
            duration_us: 8000,
            last: false,
        };
        assert_eq!(l.check(&prev, &sp), Ok(()));
        sp.q[2] = -16_002;
        assert_eq!(l.check(&prev, &sp), Err(Violation::Velocity { joint: 2 }));
    }

    #[test]
    fn position_range_names_the_joint() {
        let l = lim();
        let sp = SetpointMsg {
            q: [0, 0, 0, 0, 1_000_001, 0],
            duration_us: 1_000_000,
            last: false,
        };
        assert_eq!(
            l.check(&[0, 0, 0, 0, 999_000, 0], &sp),
            Err(Violation::Position { joint: 4 })
        );
    }

    #[test]
    fn bad_si_limits_name_the_joint() {
        let mut p = [[-1.0, 1.0]; DOF];
        p[3] = [1.0, -1.0];
        assert_eq!(
            WireLimits::from_si(&p, &[1.0; DOF]),
            Err(LimitsError::Position { joint: 3 })
        );
        let mut v = [1.0; DOF];
        v[5] = f32::NAN;
        assert_eq!(
            WireLimits::from_si(&[[-1.0, 1.0]; DOF], &v),
            Err(LimitsError::Velocity { joint: 5 })
        );
    }
}
