//! Unit tests of the trajectory on synthetic paths and synthetic scenes.

use super::*;
use crate::kinematics::{JointLimits, Joints, UR3};
use crate::space::{Curve, Space};
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A joint-space scene: obstacles are balls in the weighted L1 metric
/// `Σ Rⱼ|qⱼ − cⱼ|`, which is exactly the metric of the sweep bound, so the
/// clearance model is honest.
struct Balls {
    radii: [f32; 6],
    balls: Vec<(Joints, f32)>,
}

impl Space<6> for Balls {
    fn bounds(&self) -> &[[f32; 2]; 6] {
        &UR3.limits.position
    }
    fn clearance(&self, q: &Joints) -> f32 {
        self.balls
            .iter()
            .map(|(c, r)| {
                (0..6)
                    .map(|j| self.radii[j] * (q[j] - c[j]).abs())
                    .sum::<f32>()
                    - r
            })
            .fold(1.0, f32::min)
    }
    fn motion_bound(&self, a: &Joints, b: &Joints) -> f32 {
        (0..6).map(|j| self.radii[j] * (b[j] - a[j]).abs()).sum()
    }
}

fn free() -> Balls {
    Balls {
        radii: [0.6, 0.5, 0.3, 0.15, 0.1, 0.05],
        balls: vec![],
    }
}

/// The distance from `x` to the next `f32` above it.
fn ulp(x: f32) -> f32 {
    let a = x.abs();
    a.next_up() - a
}

/// Largest |v|/v_max and |a|/a_max from finite differences, after checking every guarantee.
fn check<const W: usize>(
    tr: &Trajectory<'_, W>,
    path: &[Joints],
    limits: &JointLimits,
    settings: &Settings,
    model: &impl Space<6>,
) -> (f32, f32) {
    let h = settings.period;
    let s = settings.speed;
    let v: [f32; 6] = core::array::from_fn(|j| limits.velocity[j] * s);
    let a: [f32; 6] = core::array::from_fn(|j| limits.acceleration[j] * s * s);
    let sp: Vec<Setpoint> = tr.setpoints().collect();
    assert_eq!(sp.len(), tr.setpoint_count());
    assert_eq!(tr.setpoints().len(), sp.len());
    let first = sp[0];
    let last = *sp.last().unwrap();
    assert_eq!(first.q, path[0], "first setpoint is the start");
    assert_eq!(last.q, *path.last().unwrap(), "last setpoint is the goal");
    assert_eq!(first.qd, [0.0; 6]);
    assert_eq!(last.qd, [0.0; 6]);
    assert!(f64::from(last.t) >= f64::from(tr.duration()) - 1e-6);
    assert!(f64::from(last.t) < f64::from(tr.duration()) + f64::from(h) + 1e-6);
    let (mut vr, mut ar) = (0.0f32, 0.0f32);
    for (k, p) in sp.iter().enumerate() {
        assert_eq!(p.t, (k as f64 * f64::from(h)) as f32, "setpoint {k} at k·h");
        assert!(
            limits.contains(&p.q),
            "setpoint {k} within the position limits"
        );
        for j in 0..6 {
            assert!(
                p.qd[j].abs() <= v[j] * (1.0 + 1e-6),
                "setpoint {k} joint {j} velocity {}",
                p.qd[j]
            );
        }
        assert!(model.clearance(&p.q) > 0.0, "setpoint {k} collision-free");
    }
    for k in 0..sp.len().saturating_sub(1) {
        let (p0, p1) = (&sp[k], &sp[k + 1]);
        for j in 0..6 {
            let u = ulp(p0.q[j].abs().max(p1.q[j].abs()));
            let fd = (f64::from(p1.q[j]) - f64::from(p0.q[j])) / f64::from(h);
            let tol_v = f64::from(u) / f64::from(h);
            // Strict: the speed limit keeps ulp/h of head-room for the f32
            // rounding (unless that is more than half the limit).
            let allowance = if f64::from(v[j]) > 2e-3 { 0.0 } else { tol_v };
            assert!(
                fd.abs() <= f64::from(v[j]) + allowance,
                "fd velocity {k} joint {j}: {fd} > {}",
                v[j]
            );
            vr = vr.max((fd.abs() / f64::from(v[j])) as f32);
            // Velocity is continuous (steps of at most a·h) and is the derivative of q.
            let dqd = (p1.qd[j] - p0.qd[j]).abs();
            assert!(
                dqd <= a[j] * h * (1.0 + 1e-5) + 1e-6,
                "velocity jump {k} joint {j}: {dqd}"
            );
            let mean = (f64::from(p0.qd[j]) + f64::from(p1.qd[j])) / 2.0;
            assert!(
                (fd - mean).abs() <= f64::from(a[j] * h) / 2.0 + tol_v + 1e-6,
                "qd is not the derivative of q at {k} joint {j}: fd {fd}, mean qd {mean}"
            );
        }
        // Dense independent check of the chord the controller interpolates.
        for m in 1..8 {
            let u = m as f32 / 8.0;
            let q: Joints = core::array::from_fn(|j| p0.q[j] + u * (p1.q[j] - p0.q[j]));
            assert!(
                model.clearance(&q) > 0.0,
                "chord {k}..{} collision-free at {u}",
                k + 1
            );
        }
    }
    for k in 1..sp.len().saturating_sub(1) {
        for j in 0..6 {
            let u = ulp(sp[k - 1].q[j]
                .abs()
                .max(sp[k].q[j].abs())
                .max(sp[k + 1].q[j].abs()));
            let d2 =
                f64::from(sp[k + 1].q[j]) - 2.0 * f64::from(sp[k].q[j]) + f64::from(sp[k - 1].q[j]);
            let acc = d2 / f64::from(h * h);
            let tol_a = 2.0 * f64::from(u) / f64::from(h * h);
            assert!(
                acc.abs() <= f64::from(a[j]) + tol_a,
                "fd acceleration {k} joint {j}: {acc} > {}",
                a[j]
            );
            // The ratio beyond the f32 rounding floor (which dominates at low speed and 500 Hz).
            ar = ar.max(((acc.abs() - tol_a).max(0.0) / f64::from(a[j])) as f32);
        }
    }
    if settings.jerk > 0.0 {
        // q̈ is Lipschitz with constant J, so second differences of q̇ are within J.
        let jmax = f64::from(settings.jerk) * f64::from(s).powi(3);
        let h = f64::from(h);
        for k in 1..sp.len().saturating_sub(1) {
            for j in 0..6 {
                let (a0, a1, a2) = (sp[k - 1].qd[j], sp[k].qd[j], sp[k + 1].qd[j]);
                let d2 = f64::from(a2) - 2.0 * f64::from(a1) + f64::from(a0);
                let u = ulp(a0.abs().max(a1.abs()).max(a2.abs()));
                let jerk = d2 / (h * h);
                let tol = 2.0 * f64::from(u) / (h * h) + 1e-3;
                assert!(
                    jerk.abs() <= jmax + tol,
                    "jerk {k} joint {j}: {jerk} > {jmax}"
                );
            }
        }
    }
    // Blending never loses to stopping (up to the grid-aligning dwells at stops).
    let dwells = tr.stats().stops as f32 * (h + tr.jerk_window());
    assert!(tr.duration() <= tr.stop_and_go_duration() * (1.0 + 1e-5) + dwells + 1e-6);
    // The arm rests exactly on every stopped waypoint at some setpoint.
    for (idx, lambda) in tr.corner_speeds() {
        if lambda == 0.0 {
            // Exact without a jerk filter; within the f64 integral's rounding with one.
            let exact = if settings.jerk > 0.0 { 1e-6 } else { 0.0 };
            let at = |p: &Setpoint| {
                (0..6).all(|j| (p.q[j] - path[idx][j]).abs() <= exact)
                    && p.qd.iter().all(|v| v.abs() <= exact)
            };
            assert!(sp.iter().any(at), "stop at waypoint {idx} on the grid");
        }
    }
    (vr, ar)
}

/// A random path of `n` waypoints within the UR3's limits, with repeats and
/// near-reversals mixed in.
fn random_path(rng: &mut Xoshiro256PlusPlus, n: usize, step: f32) -> Vec<Joints> {
    let mut unit = || (rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
    let mut path = vec![[0.0f32; 6]];
    for _ in 1..n {
        let prev = *path.last().unwrap();
        let r = unit();
        let q = if r < 0.1 {
            prev
        } else if r < 0.2 && path.len() >= 2 {
            path[path.len() - 2]
        } else {
            core::array::from_fn(|j| {
                let lim = UR3.limits.position[j];
                (prev[j] + (unit() * 2.0 - 1.0) * step).clamp(lim[0], lim[1])
            })
        };
        path.push(q);
    }
    path
}

#[test]
fn random_paths_meet_every_guarantee() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let model = free();
    let mut worst = (0.0f32, 0.0f32);
    for case in 0..120 {
        let n = 2 + case % 9;
        let path = random_path(&mut rng, n, if case % 2 == 0 { 1.0 } else { 0.2 });
        let settings = Settings {
            speed: [1.0, 0.5, 0.1][case % 3],
            period: if case % 4 < 2 {
                PERIOD_CB3
            } else {
                PERIOD_E_SERIES
            },
            tolerance: [0.05, 0.0, 0.3, 1e-3][case % 4],
            jerk: [0.0, 0.0, 30.0, 400.0, 0.0][case % 5],
            ..Settings::default()
        };
        let tr = Trajectory::<16>::new(&path, &UR3.limits, &settings, &model).unwrap();
        let (v, a) = check(&tr, &path, &UR3.limits, &settings, &model);
        worst = (worst.0.max(v), worst.1.max(a));
    }
    // The limits are used: not a trajectory that crawls.
    assert!(worst.0 > 0.6 && worst.1 > 0.9, "worst ratios {worst:?}");
}

#[test]
fn single_and_repeated_waypoints() {
    let model = free();
    let q = [0.1, -1.0, 0.5, 0.0, 1.0, 0.0];
    let s = Settings::default();
    for path in [vec![q], vec![q, q, q]] {
        let tr = Trajectory::<4>::new(&path, &UR3.limits, &s, &model).unwrap();
        assert_eq!(tr.duration(), 0.0);
        let sp: Vec<_> = tr.setpoints().collect();
        assert_eq!(
            sp,
            vec![Setpoint {
                t: 0.0,
                q,
                qd: [0.0; 6]
            }]
        );
    }
    let b = [0.5, -0.5, 0.2, 0.3, 0.0, 1.0];
    let c = [0.9, -0.2, -0.4, 0.3, 0.5, 1.0];
    let plain = [q, b, c];
    let repeated = [q, q, b, b, b, c, c];
    let t1 = Trajectory::<3>::new(&plain, &UR3.limits, &s, &model).unwrap();
    let t2 = Trajectory::<3>::new(&repeated, &UR3.limits, &s, &model).unwrap();
    assert_eq!(t1.duration(), t2.duration());
    assert!(t1.setpoints().eq(t2.setpoints()));
    assert_eq!(t2.stats().waypoints, 3);
    check(&t2, &repeated, &UR3.limits, &s, &model);
}

#[test]
fn one_segment_is_the_stop_and_go_trapezoid() {
    let model = free();
    let path = [[0.0; 6], [1.0, -0.5, 0.25, 2.0, 0.0, -1.0]];
    let tr = Trajectory::<2>::new(&path, &UR3.limits, &Settings::default(), &model).unwrap();
    assert!((tr.duration() - tr.stop_and_go_duration()).abs() < 1e-6);
    // Joint 4 (2 rad at π rad/s², 2π rad/s) binds: a triangle, 2·sqrt(2/5) s.
    let expect = 2.0 * (2.0f64 / 5.0).sqrt();
    assert!(
        (f64::from(tr.duration()) - expect).abs() < 1e-4,
        "{}",
        tr.duration()
    );
}

#[test]
fn zero_tolerance_stops_at_every_corner() {
    let model = free();
    let path = [
        [0.0; 6],
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0; 6],
    ];
    let s = Settings {
        tolerance: 0.0,
        ..Settings::default()
    };
    let tr = Trajectory::<4>::new(&path, &UR3.limits, &s, &model).unwrap();
    assert_eq!(tr.stats().stops, 2);
    let excess = tr.duration() - tr.stop_and_go_duration();
    assert!((-1e-5..2.0 * s.period).contains(&excess), "{excess}");
    check(&tr, &path, &UR3.limits, &s, &model);
    let s = Settings {
        tolerance: 0.1,
        ..Settings::default()
    };
    let tr = Trajectory::<4>::new(&path, &UR3.limits, &s, &model).unwrap();
    assert_eq!(tr.stats().blends, 2);
    assert!(tr.duration() < tr.stop_and_go_duration() * 0.95);
    check(&tr, &path, &UR3.limits, &s, &model);
}

#[test]
fn collinear_waypoints_cost_nothing() {
    let model = free();
    let a = [0.0; 6];
    let b = [2.0, 1.0, -1.0, 0.5, 0.0, 0.0];
    let mid = [1.0, 0.5, -0.5, 0.25, 0.0, 0.0];
    let s = Settings {
        tolerance: 0.0,
        ..Settings::default()
    };
    let (p1, p2) = ([a, b], [a, mid, b]);
    let direct = Trajectory::<4>::new(&p1, &UR3.limits, &s, &model).unwrap();
    let via = Trajectory::<4>::new(&p2, &UR3.limits, &s, &model).unwrap();
    assert_eq!(via.stats().blends, 1);
    assert!(
        (direct.duration() - via.duration()).abs() < 1e-5,
        "{} vs {}",
        direct.duration(),
        via.duration()
    );
}

#[test]
fn blends_pass_within_the_tolerance() {
    let model = free();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    for case in 0..40 {
        let path = random_path(&mut rng, 6, 1.0);
        let tol = [0.01f32, 0.05, 0.2][case % 3];
        let s = Settings {
            tolerance: tol,
            period: PERIOD_E_SERIES,
            ..Settings::default()
        };
        let tr = Trajectory::<8>::new(&path, &UR3.limits, &s, &model).unwrap();
        let sp: Vec<_> = tr.setpoints().collect();
        for (idx, lambda) in tr.corner_speeds() {
            if lambda == 0.0 {
                continue;
            }
            let w = path[idx];
            let near = sp
                .iter()
                .map(|p| (0..6).map(|j| (p.q[j] - w[j]).abs()).fold(0.0, f32::max))
                .fold(f32::INFINITY, f32::min);
            // Sampling may miss the blend's closest point by up to v·h/2.
            assert!(
                near <= tol + 2.0 * core::f32::consts::PI * s.period,
                "corner {idx}: {near} > {tol}"
            );
        }
    }
}

#[test]
fn a_blend_into_an_obstacle_is_shrunk() {
    let radii = [1.0; 6];
    let corner = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let path = [[0.0; 6], corner, [1.0, 1.0, 0.0, 0.0, 0.0, 0.0]];
    // Inside the corner, 0.1 rad from either segment (L1 0.1 away): the
    // polyline keeps 0.05 of clearance, a blend reaching 0.1 rad into the
    // corner does not.
    let ball = ([0.9, 0.1, 0.0, 0.0, 0.0, 0.0], 0.05);
    let model = Balls {
        radii,
        balls: vec![ball],
    };
    let s = Settings {
        tolerance: 0.3,
        ..Settings::default()
    };
    let unchecked = Trajectory::<4>::new(&path, &UR3.limits, &s, &free()).unwrap();
    let (_, _, _, tau) = unchecked.blend_parts(1);
    assert!(tau > 0.0);
    let blend_mid = unchecked.blend(1).at(0.5);
    assert!(
        model.clearance(&blend_mid) <= 0.0,
        "the full blend does hit the ball"
    );
    let tr = Trajectory::<4>::new(&path, &UR3.limits, &s, &model).unwrap();
    assert!(tr.stats().shrinks > 0);
    assert_eq!(tr.stats().blends, 1, "shrunk, not stopped");
    check(&tr, &path, &UR3.limits, &s, &model);
    assert!(tr.duration() > unchecked.duration());
    assert!(tr.duration() < tr.stop_and_go_duration());
}

#[test]
fn collisions_on_the_path_are_errors() {
    let model = Balls {
        radii: [1.0; 6],
        balls: vec![([0.5, 0.0, 0.0, 0.0, 0.0, 0.0], 0.1)],
    };
    let s = Settings::default();
    let path = [[0.0; 6], [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]];
    let e = Trajectory::<4>::new(&path, &UR3.limits, &s, &model).unwrap_err();
    assert_eq!(e, TrajError::SegmentNotCertified { from: 0, to: 1 });
    let path = [[0.0; 6], [0.5, 0.0, 0.0, 0.0, 0.0, 0.0]];
    let e = Trajectory::<4>::new(&path, &UR3.limits, &s, &model).unwrap_err();
    assert!(
        matches!(e, TrajError::WaypointInCollision { waypoint: 1, .. }),
        "{e}"
    );
    // Unchecked segments are the caller's word.
    let s = Settings {
        check_segments: false,
        ..s
    };
    let path = [[0.0; 6], [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]];
    assert!(Trajectory::<4>::new(&path, &UR3.limits, &s, &model).is_ok());
}

#[test]
fn bad_input_is_named() {
    let model = free();
    let ok = [[0.0; 6], [1.0; 6]];
    let s = Settings::default();
    let new = |path: &[Joints], s: &Settings| {
        Trajectory::<4>::new(path, &UR3.limits, s, &model).map(|_| ())
    };
    for speed in [0.0, -1.0, 1.0001, f32::NAN] {
        assert!(matches!(
            new(&ok, &Settings { speed, ..s }),
            Err(TrajError::InvalidSpeed { .. })
        ));
    }
    for period in [0.0, -0.008, f32::NAN, f32::INFINITY, 2.0] {
        assert!(matches!(
            new(&ok, &Settings { period, ..s }),
            Err(TrajError::InvalidPeriod { .. })
        ));
    }
    for tolerance in [-0.1, f32::NAN, f32::INFINITY] {
        assert!(matches!(
            new(&ok, &Settings { tolerance, ..s }),
            Err(TrajError::InvalidTolerance { .. })
        ));
    }
    assert_eq!(new(&[], &s), Err(TrajError::EmptyPath));
    let mut bad = [[0.0; 6], [1.0; 6], [0.5; 6]];
    bad[2][3] = f32::NAN;
    assert_eq!(
        new(&bad, &s),
        Err(TrajError::NotFinite {
            waypoint: 2,
            joint: 3
        })
    );
    let e = new(&bad, &s).unwrap_err().to_string();
    assert_eq!(e, "waypoint 2: joint 4 is not a finite number");
    bad[2][3] = 0.5;
    bad[1][2] = 4.0;
    assert!(matches!(
        new(&bad, &s),
        Err(TrajError::OutOfLimits {
            waypoint: 1,
            joint: 2,
            ..
        })
    ));
    let many: Vec<Joints> = (0..5).map(|i| [i as f32 * 0.1; 6]).collect();
    assert_eq!(
        new(&many, &s),
        Err(TrajError::TooManyWaypoints {
            waypoints: 5,
            capacity: 4
        })
    );
    let tiny = [[0.0; 6], [1e-40, 0.0, 0.0, 0.0, 0.0, 0.0]];
    assert_eq!(
        new(&tiny, &s),
        Err(TrajError::DegenerateSegment { from: 0, to: 1 })
    );
    let small = [[0.0; 6], [1e-20, 0.0, 0.0, 0.0, 0.0, 0.0]];
    assert!(new(&small, &s).is_ok(), "a 1e-20 rad segment is fine");
    let slow = Settings { speed: 1e-30, ..s };
    assert_eq!(
        new(&ok, &slow),
        Err(TrajError::DegenerateSegment { from: 0, to: 1 })
    );
    let slowish = Settings { speed: 1e-6, ..s };
    assert!(matches!(new(&ok, &slowish), Err(TrajError::TooLong { .. })));
    let mut lim = UR3.limits;
    lim.acceleration[5] = 0.0;
    let e = Trajectory::<4>::new(&ok, &lim, &s, &model).unwrap_err();
    assert_eq!(e, TrajError::InvalidLimit { joint: 5 });
}

#[test]
fn speed_fraction_scales_time() {
    let model = free();
    let path = [
        [0.0; 6],
        [1.0, 0.5, 0.0, 0.0, 0.0, 0.0],
        [1.5, -0.5, 0.3, 0.0, 0.0, 0.0],
    ];
    let full = Trajectory::<4>::new(&path, &UR3.limits, &Settings::default(), &model).unwrap();
    let half = Trajectory::<4>::new(
        &path,
        &UR3.limits,
        &Settings {
            speed: 0.5,
            ..Settings::default()
        },
        &model,
    )
    .unwrap();
    assert!((half.duration() - 2.0 * full.duration()).abs() < 1e-4);
    assert!((half.stop_and_go_duration() - 2.0 * full.stop_and_go_duration()).abs() < 1e-4);
}

#[test]
fn table_size_is_documented() {
    assert_eq!(Trajectory::<64>::TABLE_BYTES, 24 * 64);
    let bytes = Trajectory::<64>::BYTES;
    assert!(bytes <= 24 * 64 + 152, "{bytes}");
}

#[test]
fn random_obstacles_inside_corners_shrink_blends_safely() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(23);
    let radii = [0.6, 0.5, 0.3, 0.15, 0.1, 0.05];
    let (mut shrinks, mut stops, mut cases) = (0, 0, 0);
    for case in 0..60 {
        let path = random_path(&mut rng, 5, 1.0);
        let s = Settings {
            tolerance: 0.3,
            period: if case % 2 == 0 {
                PERIOD_CB3
            } else {
                PERIOD_E_SERIES
            },
            jerk: [0.0, 0.0, 100.0][case % 3],
            ..Settings::default()
        };
        // One ball inside each corner, as large as keeps the polyline clear.
        let free_tr = Trajectory::<8>::new(&path, &UR3.limits, &s, &free()).unwrap();
        let mut balls = vec![];
        for i in 1..free_tr.n.saturating_sub(1) {
            if free_tr.corners[i].lambda == 0.0 {
                continue;
            }
            let centre = free_tr.blend(i).at(0.5);
            let l1 = |q: &Joints| {
                (0..6)
                    .map(|j| radii[j] * (q[j] - centre[j]).abs())
                    .sum::<f32>()
            };
            let mut d = f32::INFINITY;
            for k in 0..free_tr.n - 1 {
                let (a, b) = (free_tr.q(k), free_tr.q(k + 1));
                for m in 0..=2000 {
                    let u = m as f64 / 2000.0;
                    d = d.min(l1(&core::array::from_fn(|j| {
                        (a[j] + u * (b[j] - a[j])) as f32
                    })));
                }
            }
            // A corner that folds back on itself leaves no room inside.
            if d > 0.02 {
                balls.push((centre, 0.5 * d));
            }
        }
        let model = Balls { radii, balls };
        let tr = Trajectory::<8>::new(&path, &UR3.limits, &s, &model).unwrap();
        check(&tr, &path, &UR3.limits, &s, &model);
        shrinks += tr.stats().shrinks;
        stops += tr.stats().stops;
        cases += 1;
    }
    assert_eq!(cases, 60);
    assert!(shrinks > 20, "{shrinks} shrinks, {stops} stops");
}

/// exp3's start to its goal through a waypoint off the straight line, in the real scene.
#[test]
fn exp3_hand_made_path_in_the_real_scene() {
    use crate::collision::Scene;
    use crate::scenes::EXP3;
    let scene: Scene<8> = Scene::from_spec(&EXP3).unwrap();
    let scene = crate::space::JointSpace::new(&scene);
    let (a, b) = (EXP3.start_q, EXP3.goal_q_candidates[0]);
    let mid: Joints =
        core::array::from_fn(|j| 0.5 * (a[j] + b[j]) + [0.05, 0.1, -0.1, 0.0, 0.0, 0.3][j]);
    let path = [a, mid, b];
    for rate in [PERIOD_CB3, PERIOD_E_SERIES] {
        let s = Settings {
            period: rate,
            ..Settings::default()
        };
        let tr = Trajectory::<4>::new(&path, &UR3.limits, &s, &scene).unwrap();
        let (v, a) = check(&tr, &path, &UR3.limits, &s, &scene);
        std::println!(
            "exp3 hand-made, h = {rate}: {} s blended, {} s stop-and-go, {} setpoints, ratios v {v} a {a}, {:?}",
            tr.duration(),
            tr.stop_and_go_duration(),
            tr.setpoint_count(),
            tr.stats()
        );
        assert_eq!(tr.stats().blends, 1);
        assert!(tr.duration() < tr.stop_and_go_duration());
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]
    /// Any input at all: an error or a stream that meets the guarantees, never a panic.
    #[test]
    fn never_panics_on_any_input(
        raw in proptest::collection::vec(proptest::array::uniform6(proptest::num::f32::ANY), 0..6),
        pick in proptest::collection::vec(0usize..8, 0..6),
        speed in proptest::prop_oneof![0.05f32..=1.0, proptest::num::f32::ANY],
        tolerance in proptest::prop_oneof![0.0f32..0.5, proptest::num::f32::ANY],
        e_series in proptest::bool::ANY,
        jerk in proptest::prop_oneof![proptest::strategy::Just(0.0f32), 10.0f32..1000.0, proptest::num::f32::ANY],
    ) {
        // Mix arbitrary floats with in-range values and exact repeats.
        let mut path: Vec<Joints> = vec![];
        for (i, q) in raw.iter().enumerate() {
            let q = match pick.get(i).copied().unwrap_or(0) {
                0 => *q,
                1 | 5 | 6 | 7 => q.map(|x| if x.is_finite() { x.clamp(-3.0, 3.0) } else { 0.5 }),
                2 | 4 => path.last().copied().unwrap_or(*q),
                _ => q.map(|x| if x.is_finite() { (x % 3.0) * 1e-3 } else { 0.0 }),
            };
            path.push(q);
        }
        let period = if e_series { PERIOD_E_SERIES } else { PERIOD_CB3 };
        let s = Settings { speed, tolerance, period, jerk, ..Settings::default() };
        let model = free();
        match Trajectory::<6>::new(&path, &UR3.limits, &s, &model) {
            Ok(tr) => {
                if tr.setpoint_count() < 50_000 {
                    check(&tr, &path, &UR3.limits, &s, &model);
                }
            }
            Err(e) => {
                let _ = std::format!("{e}");
            }
        }
    }
}

/// Largest |Δ²q̇|/h² over the stream: the jerk, up to rounding.
fn max_jerk<const W: usize>(tr: &Trajectory<'_, W>) -> f64 {
    let sp: Vec<Setpoint> = tr.setpoints().collect();
    let h = f64::from(tr.period());
    let mut m = 0.0f64;
    for k in 1..sp.len() - 1 {
        for j in 0..6 {
            let d2 = f64::from(sp[k + 1].qd[j]) - 2.0 * f64::from(sp[k].qd[j])
                + f64::from(sp[k - 1].qd[j]);
            m = m.max(d2.abs() / (h * h));
        }
    }
    m
}

#[test]
fn jerk_filter_bounds_the_jerk() {
    let model = free();
    let path = [
        [0.0; 6],
        [1.0, 0.5, 0.0, 0.0, 0.0, 0.0],
        [1.5, -0.5, 0.3, 0.0, 0.0, 0.0],
        [0.0; 6],
    ];
    for period in [PERIOD_CB3, PERIOD_E_SERIES] {
        let plain = Settings {
            period,
            ..Settings::default()
        };
        let tr0 = Trajectory::<4>::new(&path, &UR3.limits, &plain, &model).unwrap();
        // Acceleration steps of up to 2·5 rad/s² in one period.
        assert!(
            max_jerk(&tr0) > 0.5 * 5.0 / f64::from(period),
            "{}",
            max_jerk(&tr0)
        );
        for (jerk, speed) in [(50.0f32, 1.0f32), (200.0, 1.0), (50.0, 0.5)] {
            let s = Settings {
                jerk,
                speed,
                ..plain
            };
            let tr = Trajectory::<4>::new(&path, &UR3.limits, &s, &model).unwrap();
            let limit = f64::from(jerk * speed * speed * speed);
            let got = max_jerk(&tr);
            // Velocities below 4 rad/s are rounded to f32 within 2.4e-7.
            let rounding = 2.0 * 2.4e-7 / f64::from(period * period);
            assert!(
                got <= limit + rounding && got > 0.5 * limit,
                "jerk {got} vs {limit}"
            );
            // The window is 2·a_max/J, the motion that much longer than unfiltered.
            let w = 2.0 * 5.0 * speed * speed / (jerk * speed.powi(3));
            assert!((tr.jerk_window() - w).abs() < 1e-4 * w);
            let tr_slow =
                Trajectory::<4>::new(&path, &UR3.limits, &Settings { jerk: 0.0, ..s }, &model)
                    .unwrap();
            assert!(
                (tr.duration() - tr_slow.duration() - w).abs() < 1e-4,
                "{} {}",
                tr.duration(),
                tr_slow.duration()
            );
            check(&tr, &path, &UR3.limits, &s, &model);
        }
    }
    let e = Trajectory::<4>::new(
        &path,
        &UR3.limits,
        &Settings {
            jerk: -1.0,
            ..Settings::default()
        },
        &model,
    );
    assert_eq!(e.unwrap_err(), TrajError::InvalidJerk { jerk: -1.0 });
}

/// An `f32` curve `at` against its exact (`f64`) form `exact(t, joint)` at 65
/// parameters in `[0, 1]` (every other one nudged off the 1/64 grid): each
/// joint within half an ulp of its final rounding plus its `allowance`;
/// `worst` keeps the largest error beyond the half ulp over the allowance.
fn check_f32_curve(
    at: impl Fn(f32) -> [f32; 6],
    exact: impl Fn(f64, usize) -> f64,
    allowance: &[f32; 6],
    worst: &mut f64,
) {
    for k in 0..=64 {
        let t = (k as f32 / 64.0 + if k % 2 == 1 { 1e-3 } else { 0.0 }).min(1.0);
        let q = at(t);
        for j in 0..6 {
            let exact = exact(f64::from(t), j);
            let half_ulp = f64::from(ulp(exact as f32)) / 2.0;
            let err = (f64::from(q[j]) - exact).abs() - half_ulp;
            assert!(
                err <= f64::from(allowance[j]),
                "t {t} joint {j}: error {err:e} beyond half an ulp, allowance {:e}",
                allowance[j]
            );
            *worst = worst.max(err / f64::from(allowance[j]));
        }
    }
}

/// The `f32` blend stays within its final rounding plus its allowance of the
/// exact (`f64`) Bézier, and shares its ends with the `f64` one bit for bit.
#[test]
fn f32_blend_error_is_within_its_allowance() {
    use super::curves::{Bezier, Blend};
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let mut worst = 0.0f64;
    for _ in 0..2000 {
        let b: Joints = core::array::from_fn(|_| 6.0 * (crate::space::unit(&mut rng) - 0.5));
        let scale = [1.0f64, 1e-3, 1e-7][(rng.next_u32() % 3) as usize];
        let leg = |rng: &mut Xoshiro256PlusPlus| -> [f64; 6] {
            core::array::from_fn(|_| scale * (f64::from(crate::space::unit(rng)) - 0.5))
        };
        let (la, lc) = (leg(&mut rng), leg(&mut rng));
        let bz = Bezier {
            a: core::array::from_fn(|j| f64::from(b[j]) + la[j]),
            b: b.map(f64::from),
            c: core::array::from_fn(|j| f64::from(b[j]) + lc[j]),
        };
        let blend = Blend::new(&bz);
        let allowance = blend.allowance();
        assert_eq!(blend.at(0.0), bz.at(0.0));
        assert_eq!(blend.at(1.0), bz.at(1.0));
        assert_eq!(blend.rate(), bz.rate());
        let exact = |u: f64, j: usize| {
            (1.0 - u) * (1.0 - u) * bz.a[j] + 2.0 * u * (1.0 - u) * bz.b[j] + u * u * bz.c[j]
        };
        check_f32_curve(|u| blend.at(u), exact, &allowance, &mut worst);
    }
    assert!(
        worst > 0.0 && worst < 1.0,
        "worst error / allowance {worst}"
    );
}

/// `segment_durations`, which `Trajectory::new` sums, is exactly the pieces'
/// durations that the stream plays.
#[test]
fn segment_durations_are_the_pieces_durations() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let space = free();
    for n in [2usize, 3, 5, 9] {
        for tolerance in [0.0f32, 0.05] {
            let path = random_path(&mut rng, n, 0.4);
            let settings = Settings {
                tolerance,
                ..Settings::default()
            };
            let tr: Trajectory<16> =
                Trajectory::new(&path, &UR3.limits, &settings, &space).unwrap();
            for k in 0..tr.n - 1 {
                let d = tr.segment_durations(k);
                for part in 0..4 {
                    assert_eq!(d[part].to_bits(), tr.piece(4 * k + part).dur.to_bits());
                }
            }
        }
    }
}

/// The `f32` approach stays within its final rounding plus its allowance of
/// the exact (`f64`) stretch, and has the `f64` one's ends bit for bit.
#[test]
fn f32_approach_error_is_within_its_allowance() {
    use super::curves::{Approach, Segment};
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(12);
    let mut worst = 0.0f64;
    for _ in 0..2000 {
        let scale = [1.0f64, 1e-3, 1e-7][(rng.next_u32() % 3) as usize];
        let a: [f64; 6] =
            core::array::from_fn(|_| 6.0 * f64::from(crate::space::unit(&mut rng) - 0.5) + 1e-9);
        let seg = Segment {
            a,
            b: core::array::from_fn(|j| {
                a[j] + scale * f64::from(crate::space::unit(&mut rng) - 0.5)
            }),
        };
        let ap = Approach::new(&seg);
        let allowance = ap.allowance();
        assert_eq!(ap.at(0.0), seg.at(0.0));
        assert_eq!(ap.at(1.0), seg.at(1.0));
        assert_eq!(ap.rate(), seg.rate());
        let exact = |t: f64, j: usize| seg.a[j] + t * (seg.b[j] - seg.a[j]);
        check_f32_curve(|t| ap.at(t), exact, &allowance, &mut worst);
    }
    assert!(
        worst > 0.0 && worst < 1.0,
        "worst error / allowance {worst}"
    );
}

#[test]
fn clip_is_clamp_without_its_panic() {
    let xs = [
        f64::NEG_INFINITY,
        -2.0,
        -1.0,
        -0.0,
        0.0,
        f64::MIN_POSITIVE,
        0.5,
        1.0,
        3.0,
        f64::INFINITY,
        f64::NAN,
    ];
    for &lo in &xs[..10] {
        for &hi in &xs[..10] {
            for &x in &xs {
                let got = super::table::clip(x, lo, hi);
                if lo <= hi {
                    let want = x.clamp(lo, hi);
                    assert!(
                        got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                        "clip({x}, {lo}, {hi}) = {got}, clamp gives {want}"
                    );
                } else {
                    // Where clamp would panic, clip returns one of its inputs.
                    assert!(got == lo || got == hi || got.to_bits() == x.to_bits());
                }
            }
        }
    }
}
