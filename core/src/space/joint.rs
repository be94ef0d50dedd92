//! The UR3's joint space in a scene.

use super::{Counters, MAX_GROUPS, Space};
use crate::collision::{Clearance, Scene};
use crate::kinematics::{DOF, IkError, IkOptions, Joints, Pose, UR3, inverse};
use core::fmt;
use nalgebra::{Matrix3, Rotation3, Translation3, Vector3};

/// The six joints of the UR3 within the scene's position limits; distance
/// is Euclidean in radians, clearance is the scene's whole-arm clearance.
#[derive(Clone, Copy, Debug)]
pub struct JointSpace<'s, const B: usize> {
    scene: &'s Scene<B>,
    bounds: [[f32; 2]; DOF],
    sweep: [f32; DOF],
}

/// Why no goal configuration could be planned to.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum GoalError {
    /// The goal pose has no IK solution.
    Ik(IkError),
    /// Every IK solution (or the given goal configuration) is in collision;
    /// the clearance of the best one and where it is smallest.
    InCollision(Clearance),
    /// A given goal configuration breaks the joint limits.
    OutOfLimits(crate::kinematics::LimitError),
    /// No goal configuration was given.
    Empty,
    /// The goal set holds at most this many configurations, fewer than the
    /// goal's solutions and their turns.
    Capacity {
        /// The goal set's capacity.
        capacity: usize,
    },
}

impl fmt::Display for GoalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GoalError::Ik(e) => write!(f, "goal pose: {e}"),
            GoalError::InCollision(c) => write!(
                f,
                "every goal configuration collides (best clearance {:.4} m, capsule {} against {:?})",
                c.distance, c.capsule, c.obstacle
            ),
            GoalError::OutOfLimits(e) => write!(f, "goal configuration: {e}"),
            GoalError::Empty => write!(f, "no goal configuration given"),
            GoalError::Capacity { capacity } => write!(
                f,
                "the goal set holds {capacity} configurations, fewer than the goal's solutions and their turns"
            ),
        }
    }
}

impl core::error::Error for GoalError {}

impl<'s, const B: usize> JointSpace<'s, B> {
    /// The joint space of `scene`, bounded by the scene's joint limits.
    pub fn new(scene: &'s Scene<B>) -> Self {
        Self {
            scene,
            bounds: scene.limits().position,
            sweep: scene.sweep_radii(),
        }
    }

    /// The scene.
    pub fn scene(&self) -> &'s Scene<B> {
        self.scene
    }

    /// A flange pose given in the world, expressed in the robot base frame.
    pub fn world_to_base(&self, world: &Pose) -> Pose {
        let b = self.scene.base();
        let r = Matrix3::from_columns(&[b.x.into(), b.y.into(), b.z.into()]);
        let base = Pose::from_parts(
            Translation3::from(Vector3::from(b.origin)),
            Rotation3::from_matrix_unchecked(r),
        );
        base.inverse() * world
    }

    /// The collision-free IK solutions of a flange pose given in the world,
    /// each as the 2π-equivalent nearest to `near` (normally the start).
    pub fn goal_configurations(
        &self,
        world: &Pose,
        near: &Joints,
    ) -> Result<heapless::Vec<Joints, 8>, GoalError> {
        let pose = self.world_to_base(world);
        let opts = IkOptions {
            near: Some(*near),
            free_q6: near[5],
        };
        let sols = inverse(&UR3.dh, self.scene.limits(), &pose, &opts).map_err(GoalError::Ik)?;
        let mut out = heapless::Vec::new();
        let mut best: Option<Clearance> = None;
        for q in sols.iter() {
            let c = self.scene.clearance(q);
            if c.distance >= 0.0 {
                let _ = out.push(*q); // at most 8 IK solutions
            } else if best.is_none_or(|b| c.distance > b.distance) {
                best = Some(c);
            }
        }
        match (out.is_empty(), best) {
            (false, _) => Ok(out),
            (true, Some(c)) => Err(GoalError::InCollision(c)),
            (true, None) => Err(GoalError::Empty),
        }
    }

    /// Checks given goal configurations: within limits and collision-free.
    pub fn check_goal(&self, q: &Joints) -> Result<(), GoalError> {
        self.scene
            .limits()
            .check(q)
            .map_err(GoalError::OutOfLimits)?;
        let c = self.scene.clearance(q);
        if c.distance >= 0.0 {
            Ok(())
        } else {
            Err(GoalError::InCollision(c))
        }
    }
}

impl<const B: usize> Space<DOF> for JointSpace<'_, B> {
    fn bounds(&self) -> &[[f32; 2]; DOF] {
        &self.bounds
    }

    fn clearance(&self, q: &Joints) -> f32 {
        self.scene.clearance(q).distance
    }

    /// The negation of [`Scene::world_closer_than`] (the floor, the obstacles and the base).
    fn probe(&self, q: &Joints, threshold: f32, counters: &mut Counters) -> bool {
        counters.clearance_evals += 1;
        !self.scene.world_closer_than(q, threshold)
    }

    /// [`Scene::clearance_unless_below`].
    fn clearance_unless_below(&self, q: &Joints, threshold: f32) -> f32 {
        self.scene.clearance_unless_below(q, threshold)
    }

    fn contact(&self, q: &Joints) -> super::Contact {
        let c = self.scene.clearance(q);
        super::Contact {
            part: Some(c.capsule),
            obstacle: Some(c.obstacle),
        }
    }

    fn groups(&self) -> usize {
        self.scene.group_radii().len()
    }

    /// `Σᵢ Rg[i]·rateᵢ` with the scene's [`group_radii`](Scene::group_radii)
    /// (a seminorm of the rates, each `Rg ≤` the sweep radii).
    fn group_bounds(&self, rate: &Joints) -> [f32; MAX_GROUPS] {
        let mut l = [0.0; MAX_GROUPS];
        for (lg, rg) in l.iter_mut().zip(self.scene.group_radii()) {
            for i in 0..DOF {
                *lg += rg[i] * rate[i];
            }
        }
        l
    }

    /// [`Scene::group_clearances_and_bounds`].
    fn group_clearances(
        &self,
        q: &Joints,
        cap: &[f32; MAX_GROUPS],
        stop: f32,
        rate: &Joints,
    ) -> ([f32; MAX_GROUPS], [f32; MAX_GROUPS]) {
        self.scene.group_clearances_and_bounds(q, cap, stop, rate)
    }

    /// [`Scene::group_growth`].
    fn group_growth(&self, rate: &Joints) -> [f32; MAX_GROUPS] {
        self.scene.group_growth(rate)
    }

    fn motion_bound(&self, a: &Joints, b: &Joints) -> f32 {
        let mut l = 0.0;
        for i in 0..DOF {
            l += self.sweep[i] * (b[i] - a[i]).abs();
        }
        l
    }
}
