//! A point among boxes: the thesis's 2-D and 3-D demos.

use super::Space;
use heapless::Vec;

/// Most boxes a [`PointSpace`] holds.
pub const MAX_POINT_BOXES: usize = 16;

/// A point in D dimensions among axis-aligned boxes, with a safety margin
/// (the thesis grew each box by its `security_offset`). Units are metres.
#[derive(Clone, Debug)]
pub struct PointSpace<const D: usize> {
    bounds: [[f32; 2]; D],
    boxes: Vec<[[f32; 2]; D], MAX_POINT_BOXES>,
    margin: f32,
}

impl<const D: usize> PointSpace<D> {
    /// An empty space within `bounds` (`[lower, upper]` per axis) and a
    /// margin, metres.
    pub fn new(bounds: [[f32; 2]; D], margin: f32) -> Self {
        Self {
            bounds,
            boxes: Vec::new(),
            margin,
        }
    }

    /// Adds a box given by `[min, max]` per axis; gives it back when full.
    pub fn add_box(&mut self, b: [[f32; 2]; D]) -> Result<(), [[f32; 2]; D]> {
        self.boxes.push(b)
    }

    /// The boxes.
    pub fn boxes(&self) -> &[[[f32; 2]; D]] {
        &self.boxes
    }
}

impl<const D: usize> Space<D> for PointSpace<D> {
    fn bounds(&self) -> &[[f32; 2]; D] {
        &self.bounds
    }

    /// Signed distance to the nearest box (negative inside) minus the
    /// margin; `-∞` outside the bounds or for NaN.
    fn clearance(&self, p: &[f32; D]) -> f32 {
        for (x, [lo, hi]) in p.iter().zip(self.bounds.iter()) {
            if !(*x >= *lo && *x <= *hi) {
                return f32::NEG_INFINITY;
            }
        }
        let mut best = f32::INFINITY;
        for b in self.boxes.iter() {
            let mut outside = 0.0f32;
            let mut inside = f32::INFINITY;
            for k in 0..D {
                let [lo, hi] = b[k];
                let d = (lo - p[k]).max(p[k] - hi);
                if d > 0.0 {
                    outside += d * d;
                }
                inside = inside.min(-d);
            }
            let sd = if outside > 0.0 {
                crate::math::sqrt(outside)
            } else {
                -inside
            };
            best = best.min(sd);
        }
        best - self.margin
    }

    fn motion_bound(&self, a: &[f32; D], b: &[f32; D]) -> f32 {
        self.distance(a, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::Counters;

    #[test]
    fn clearance_of_a_point() {
        let mut s = PointSpace::<2>::new([[0.0, 1.0], [0.0, 1.0]], 0.01);
        s.add_box([[0.4, 0.6], [0.4, 0.6]]).unwrap();
        assert!((s.clearance(&[0.1, 0.5]) - (0.3 - 0.01)).abs() < 1e-6);
        assert!((s.clearance(&[0.5, 0.5]) - (-0.1 - 0.01)).abs() < 1e-6);
        assert!((s.clearance(&[0.7, 0.7]) - (libm::sqrtf(0.02) - 0.01)).abs() < 1e-6);
        assert_eq!(s.clearance(&[1.5, 0.5]), f32::NEG_INFINITY);
        assert_eq!(s.clearance(&[f32::NAN, 0.5]), f32::NEG_INFINITY);
    }

    #[test]
    fn a_one_millimetre_plate_blocks_the_motion() {
        let mut s = PointSpace::<3>::new([[0.0, 1.0]; 3], 0.0);
        s.add_box([[0.503, 0.504], [0.0, 1.0], [0.0, 1.0]]).unwrap();
        let (a, b) = ([0.1, 0.5, 0.5], [0.9, 0.5, 0.5]);
        let mut c = Counters::default();
        assert!(!s.motion_valid(&a, s.clearance(&a), &b, s.clearance(&b), &mut c));
        // A 101-sample check (the thesis's) steps right over it.
        let hit =
            (0..=100).any(|i| s.clearance(&crate::space::lerp(&a, &b, i as f32 / 100.0)) < 0.0);
        assert!(!hit);
    }
}
