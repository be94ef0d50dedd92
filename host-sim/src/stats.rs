//! The one summary of a sample the benchmarks report.

use serde::Serialize;

/// Mean, median, 95th percentile, largest and smallest of a sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Arithmetic mean.
    pub mean: f64,
    /// Median (the mean of the middle two for an even count).
    pub median: f64,
    /// The smallest value at or above 95 % of the sorted sample (nearest rank).
    pub p95: f64,
    /// Largest value.
    pub max: f64,
    /// Smallest value.
    pub min: f64,
}

impl Summary {
    /// The summary of `xs` (`None` when empty).
    pub fn of(xs: &[f64]) -> Option<Self> {
        if xs.is_empty() {
            return None;
        }
        let mut v = xs.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
        Some(Self {
            mean: v.iter().sum::<f64>() / n as f64,
            median,
            p95: v[((0.95 * n as f64).ceil() as usize).clamp(1, n) - 1],
            max: v[n - 1],
            min: v[0],
        })
    }

    /// The summary of `xs`, NaN everywhere when empty (for text tables).
    pub fn or_nan(xs: &[f64]) -> Self {
        Self::of(xs).unwrap_or(Self {
            mean: f64::NAN,
            median: f64::NAN,
            p95: f64::NAN,
            max: f64::NAN,
            min: f64::NAN,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_p95_by_rank() {
        let s = Summary::of(&[4.0, 1.0, 3.0, 2.0]).unwrap();
        assert_eq!(
            (s.mean, s.median, s.p95, s.max, s.min),
            (2.5, 2.5, 4.0, 4.0, 1.0)
        );
        let v: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(Summary::of(&v).unwrap().p95, 19.0);
        assert!(Summary::of(&[]).is_none());
        assert!(Summary::or_nan(&[]).median.is_nan());
    }
}
