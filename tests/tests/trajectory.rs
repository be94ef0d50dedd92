//! Trajectories of real planned paths in the thesis's three scenes: every
//! guarantee of `urplan_core::traj` re-checked from the setpoints alone, with
//! a dense collision check of the chords between setpoints that does not use
//! the trajectory's certified walk.

use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use urplan_core::collision::Scene;
use urplan_core::kinematics::{Joints, UR3};
use urplan_core::plan::{Algorithm, Planner, Settings, Status};
use urplan_core::scenes::ALL;
use urplan_core::space::JointSpace;
use urplan_core::traj::{
    PERIOD_CB3, PERIOD_E_SERIES, Setpoint, Settings as TrajSettings, Trajectory,
};

type P = Planner<6, 4096, 128>;

/// The distance from `x` to the next `f32` above it.
fn ulp(x: f32) -> f64 {
    let a = x.abs();
    f64::from(a.next_up() - a)
}

/// Checks every guarantee on the stream of `tr`; returns the largest
/// finite-difference velocity and acceleration ratios to the (scaled) limits,
/// the acceleration one net of `f32` rounding.
fn check(
    tr: &Trajectory<'_, 128>,
    path: &[Joints],
    s: &TrajSettings,
    scene: &Scene<8>,
    what: &str,
) -> (f64, f64) {
    let h = f64::from(s.period);
    let sp: Vec<Setpoint> = tr.setpoints().collect();
    let v: [f64; 6] = core::array::from_fn(|j| f64::from(UR3.limits.velocity[j] * s.speed));
    let a: [f64; 6] =
        core::array::from_fn(|j| f64::from(UR3.limits.acceleration[j] * s.speed * s.speed));
    assert_eq!(sp.len(), tr.setpoint_count(), "{what}");
    assert_eq!(sp[0].q, path[0], "{what}: first setpoint is the start");
    assert_eq!(
        sp.last().unwrap().q,
        *path.last().unwrap(),
        "{what}: last setpoint is the goal"
    );
    assert_eq!(sp[0].qd, [0.0; 6], "{what}");
    assert_eq!(sp.last().unwrap().qd, [0.0; 6], "{what}");
    let (mut vr, mut ar) = (0.0f64, 0.0f64);
    for (k, p) in sp.iter().enumerate() {
        assert_eq!(p.t, (k as f64 * h) as f32, "{what}: setpoint {k} at k·h");
        assert!(
            UR3.limits.contains(&p.q),
            "{what}: setpoint {k} outside the position limits"
        );
        assert!(
            scene.clearance(&p.q).distance > 0.0,
            "{what}: setpoint {k} in collision"
        );
    }
    for k in 0..sp.len() - 1 {
        let (p0, p1) = (&sp[k], &sp[k + 1]);
        for j in 0..6 {
            let fd = (f64::from(p1.q[j]) - f64::from(p0.q[j])) / h;
            // Strict: the f32 stream itself, as the driver checks it.
            assert!(fd.abs() <= v[j], "{what}: fd velocity {k} joint {j}: {fd}");
            vr = vr.max(fd.abs() / v[j]);
            let jump = f64::from(p1.qd[j] - p0.qd[j]).abs();
            assert!(
                jump <= a[j] * h * (1.0 + 1e-5) + 1e-6,
                "{what}: velocity jump {k} joint {j}: {jump}"
            );
        }
        // Dense: at most 1e-3 rad of the largest joint change between checks.
        let span = (0..6)
            .map(|j| (p1.q[j] - p0.q[j]).abs())
            .fold(0.0, f32::max);
        let n = (span / 1e-3).ceil().max(1.0) as usize;
        for m in 1..n {
            let u = m as f32 / n as f32;
            let q: Joints = core::array::from_fn(|j| p0.q[j] + u * (p1.q[j] - p0.q[j]));
            assert!(
                scene.clearance(&q).distance > 0.0,
                "{what}: chord {k} in collision at {u}"
            );
        }
    }
    for k in 1..sp.len() - 1 {
        for (j, &a_max) in a.iter().enumerate() {
            let (q0, q1, q2) = (sp[k - 1].q[j], sp[k].q[j], sp[k + 1].q[j]);
            let acc = (f64::from(q2) - 2.0 * f64::from(q1) + f64::from(q0)) / (h * h);
            let tol = 2.0 * ulp(q0.abs().max(q1.abs()).max(q2.abs())) / (h * h);
            assert!(
                acc.abs() <= a_max + tol,
                "{what}: fd acceleration {k} joint {j}: {acc}"
            );
            ar = ar.max((acc.abs() - tol).max(0.0) / a[j]);
        }
    }
    if s.jerk > 0.0 {
        let jmax = f64::from(s.jerk) * f64::from(s.speed).powi(3);
        for k in 1..sp.len() - 1 {
            for j in 0..6 {
                let (a0, a1, a2) = (sp[k - 1].qd[j], sp[k].qd[j], sp[k + 1].qd[j]);
                let jerk = (f64::from(a2) - 2.0 * f64::from(a1) + f64::from(a0)) / (h * h);
                let tol = 2.0 * ulp(a0.abs().max(a1.abs()).max(a2.abs())) / (h * h) + 1e-3;
                assert!(
                    jerk.abs() <= jmax + tol,
                    "{what}: jerk {k} joint {j}: {jerk}"
                );
            }
        }
    }
    (vr, ar)
}

#[test]
fn planned_paths_in_every_scene_meet_every_guarantee() {
    let mut planner: Box<P> = Box::default();
    for spec in ALL {
        let (scene, goals) = urplan_tests::scene_and_goals(spec);
        let space = JointSpace::new(&scene);
        let (mut blended, mut stop_go, mut runs, mut stops, mut shrinks) =
            (0.0f64, 0.0f64, 0, 0, 0);
        let (mut worst_v, mut worst_a) = (0.0f64, 0.0f64);
        let (mut jerky, mut jerky_stops, mut jerky_shrinks) = (0.0f64, 0, 0);
        for seed in 0..8u64 {
            let algorithm = if seed % 2 == 0 {
                Algorithm::RrtConnect
            } else {
                Algorithm::Rrt
            };
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let out = planner.solve(
                &space,
                algorithm,
                &spec.start_q,
                &goals,
                &Settings::default(),
                &mut rng,
            );
            if out.status != Status::Solved {
                assert_eq!(
                    algorithm,
                    Algorithm::Rrt,
                    "{} seed {seed}: RRT-Connect failed",
                    spec.name
                );
                continue;
            }
            // The shortcut path and the raw one (more, sharper corners).
            for (kind, path) in [
                ("shortcut", planner.path().to_vec()),
                ("raw", planner.raw_path().to_vec()),
            ] {
                for (period, speed, jerk) in [
                    (PERIOD_CB3, 1.0, 0.0),
                    (PERIOD_E_SERIES, 1.0, 0.0),
                    (PERIOD_CB3, 0.4, 0.0),
                    (PERIOD_E_SERIES, 1.0, 100.0),
                ] {
                    let s = TrajSettings {
                        period,
                        speed,
                        jerk,
                        ..TrajSettings::default()
                    };
                    let what = format!(
                        "{} seed {seed} {kind} h={period} s={speed} j={jerk}",
                        spec.name
                    );
                    let tr = Trajectory::<128>::new(&path, &UR3.limits, &s, &space)
                        .unwrap_or_else(|e| panic!("{what}: {e}"));
                    let (v, a) = check(&tr, &path, &s, &scene, &what);
                    worst_v = worst_v.max(v);
                    worst_a = worst_a.max(a);
                    let dwell = tr.stats().stops as f32 * (period + tr.jerk_window());
                    assert!(
                        tr.duration() <= tr.stop_and_go_duration() + dwell + 1e-5,
                        "{what}"
                    );
                    if kind == "shortcut" && period == PERIOD_CB3 && speed == 1.0 && jerk == 0.0 {
                        blended += f64::from(tr.duration());
                        stop_go += f64::from(tr.stop_and_go_duration());
                        runs += 1;
                        stops += tr.stats().stops;
                        shrinks += tr.stats().shrinks;
                    }
                    if kind == "shortcut" && jerk > 0.0 {
                        jerky += f64::from(tr.duration());
                        jerky_stops += tr.stats().stops;
                        jerky_shrinks += tr.stats().shrinks;
                    }
                }
            }
        }
        assert!(runs >= 4, "{}: only {runs} plans", spec.name);
        assert!(
            worst_a > 0.9,
            "{}: the acceleration limit is never used ({worst_a})",
            spec.name
        );
        println!(
            "{}: {runs} shortcut paths at 125 Hz, full speed: mean {:.3} s blended vs {:.3} s stop-and-go; \
             {stops} stops, {shrinks} blend shrinks; worst fd ratios v {worst_v:.4} a {worst_a:.4}; \
             with jerk <= 100 rad/s^3 at 500 Hz: mean {:.3} s, {jerky_stops} stops, {jerky_shrinks} shrinks",
            spec.name,
            blended / runs as f64,
            stop_go / runs as f64,
            jerky / runs as f64
        );
    }
}

/// The run's pipeline without the pty: plan exactly as `urplan run` does,
/// time the path with the run's settings at `rate`, quantise the stream to
/// µrad as the wire does, and give the monitor the result as executed.
fn monitor_a_run(scene: &str, seed: u64, rate: u32) -> Option<urplan_host_sim::monitor::Report> {
    use clap::Parser;
    use urplan_host_sim::cli::args::ProblemArgs;
    use urplan_host_sim::monitor;
    use urplan_host_sim::pipeline::plan_and_time;
    use urplan_host_sim::problem::Planners;
    use urplan_host_sim::trajectory::{Rate, TrajSettings};
    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        problem: ProblemArgs,
    }
    let cli = Cli::try_parse_from(["run", "--scene", scene]).unwrap();
    let problem = cli.problem.problem().unwrap();
    let traj = TrajSettings {
        rate: Rate::from_hz(rate).unwrap(),
        ..TrajSettings::default()
    };
    let (plan, timed) = plan_and_time(&problem, seed, &mut Planners::new(), &traj);
    if plan.outcome.status != Status::Solved {
        return None;
    }
    let timed = timed.unwrap_or_else(|e| panic!("{scene} seed {seed}: {e}"));
    let space = JointSpace::new(&problem.loaded.scene);
    let sent = timed.positions();
    let executed = monitor::quantise(&sent).unwrap();
    Some(monitor::check(&space, &sent, &executed))
}

/// Issue 9, wrong answer 2: the trajectory certified with its own slacks and
/// the monitor with the planner's rule, so `urplan run --scene exp1 --seed
/// 25` printed UNSAFE for a motion that kept 0.1 mm. Now the whole chain
/// agrees: whatever the trajectory certifies, the monitor accepts, for
/// every seed and both control rates.
#[test]
fn the_monitor_accepts_every_certified_trajectory() {
    let (mut runs, mut worst) = (0, f32::INFINITY);
    for scene in ["exp1", "exp2", "exp3"] {
        for seed in 0..60 {
            for rate in [125, 500] {
                let Some(r) = monitor_a_run(scene, seed, rate) else {
                    continue;
                };
                assert_eq!(r.unsafe_steps, 0, "{scene} seed {seed} at {rate} Hz: {r:?}");
                assert_eq!(r.deviating, 0, "{scene} seed {seed} at {rate} Hz: {r:?}");
                assert!(r.safe(), "{scene} seed {seed} at {rate} Hz: {r:?}");
                worst = worst.min(r.min_clearance);
                runs += 1;
            }
        }
    }
    assert!(runs >= 300, "only {runs} runs planned");
    let r = monitor_a_run("exp1", 25, 125).expect("exp1 seed 25 plans");
    assert!(r.safe(), "exp1 seed 25: {r:?}");
    println!("{runs} runs accepted; smallest executed clearance {worst} m");
}

/// The trajectory's straight segments are certified by the planner's own
/// check: the same answer as `Space::motion_valid` on the same two
/// endpoints, including an end closer than MOTION_EPS to an obstacle (which
/// the trajectory's former slack of 1e-6 m accepted).
#[test]
fn segments_give_the_planners_answer() {
    use urplan_core::space::{Counters, MOTION_EPS, Space};
    let spec = &urplan_core::scenes::EXP1;
    let (scene, _) = urplan_tests::scene_and_goals(spec);
    let space = JointSpace::new(&scene);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let (mut valid, mut invalid, mut grazing) = (0, 0, 0);
    let mut free = vec![];
    while free.len() < 40 {
        let q = space.sample(&mut rng);
        if space.clearance(&q) > 0.0 {
            free.push(q);
        }
    }
    // Ends with clearance in (0, MOTION_EPS): bisect towards a colliding sample.
    let mut near = vec![];
    for w in free.windows(2) {
        let (mut lo, mut hi) = (w[0], space.sample(&mut rng));
        if space.clearance(&hi) >= 0.0 {
            continue;
        }
        for _ in 0..60 {
            let mid = urplan_core::space::lerp(&lo, &hi, 0.5);
            if space.clearance(&mid) >= 0.5 * MOTION_EPS {
                lo = mid;
            } else {
                hi = mid;
            }
            let c = space.clearance(&lo);
            if c < MOTION_EPS {
                break;
            }
        }
        let c = space.clearance(&lo);
        if c > 0.0 && c < MOTION_EPS {
            near.push(lo);
        }
    }
    assert!(
        near.len() >= 3,
        "premise: found {} grazing ends",
        near.len()
    );
    let mut pairs = vec![];
    for i in 0..free.len() {
        pairs.push((free[i], free[(i + 7) % free.len()]));
    }
    for (k, q) in near.iter().enumerate() {
        pairs.push((free[k], *q));
    }
    let s = TrajSettings::default();
    for (a, b) in pairs {
        let (ca, cb) = (space.clearance(&a), space.clearance(&b));
        let planner = space.motion_valid(&a, ca, &b, cb, &mut Counters::default());
        let path = [a, b];
        let traj = Trajectory::<4>::new(&path, &UR3.limits, &s, &space);
        assert_eq!(traj.is_ok(), planner, "{a:?} -> {b:?}: {:?}", traj.err());
        if cb < MOTION_EPS {
            grazing += 1;
        } else if planner {
            valid += 1;
        } else {
            invalid += 1;
        }
    }
    assert!(
        valid > 0 && invalid > 0 && grazing > 0,
        "{valid} {invalid} {grazing}"
    );
}

/// A wall parallel to a straight joint motion, `MOTION_EPS` plus 0.1 µm
/// away: the planner's rule certifies the segment, and the wire's µrad
/// rounding moves every executed setpoint 0.4 µrad towards the wall. The
/// planner's own rule (the former monitor) then rejects the executed chords;
/// the monitor's floor, lower by exactly the quantisation and the rejection
/// band, accepts them, and still rejects a chord into the wall.
#[test]
fn the_monitor_floor_absorbs_the_wire_quantisation() {
    use urplan_core::space::{Counters, MOTION_EPS, Space};
    use urplan_host_sim::monitor;
    struct Wall {
        at: f32,
    }
    impl Space<6> for Wall {
        fn bounds(&self) -> &[[f32; 2]; 6] {
            &UR3.limits.position
        }
        fn clearance(&self, q: &Joints) -> f32 {
            q[1] - self.at
        }
        fn motion_bound(&self, a: &Joints, b: &Joints) -> f32 {
            (0..6).map(|j| (b[j] - a[j]).abs()).sum()
        }
    }
    let q1 = 0.100_000_4f32;
    let wall = Wall {
        at: q1 - (MOTION_EPS + 1e-7),
    };
    let (a, b) = ([0.0, q1, 0.0, 0.0, 0.0, 0.0], [1.0, q1, 0.0, 0.0, 0.0, 0.0]);
    let (ca, cb) = (wall.clearance(&a), wall.clearance(&b));
    assert!(ca >= MOTION_EPS && wall.motion_valid(&a, ca, &b, cb, &mut Counters::default()));
    let path = [a, b];
    let tr = Trajectory::<4>::new(&path, &UR3.limits, &TrajSettings::default(), &wall).unwrap();
    let sent: Vec<Joints> = tr.setpoints().map(|s| s.q).collect();
    let executed = monitor::quantise(&sent).unwrap();
    assert_eq!(
        executed[0][1], 100_000,
        "premise: q1 rounds towards the wall"
    );
    let decoded: Vec<Joints> = executed
        .iter()
        .map(|e| core::array::from_fn(|j| urplan_driver::msg::urad_to_rad(e[j])))
        .collect();
    let strict_rejects = decoded
        .windows(2)
        .filter(|w| {
            let (c0, c1) = (wall.clearance(&w[0]), wall.clearance(&w[1]));
            !wall.motion_valid(&w[0], c0, &w[1], c1, &mut Counters::default())
        })
        .count();
    assert_eq!(
        strict_rejects,
        decoded.len() - 1,
        "the planner's rule rejects them"
    );
    let r = monitor::check(&wall, &sent, &executed);
    assert!(r.safe(), "{r:?}");
    // A chord that ends in the wall is still rejected.
    let mut into = sent.clone();
    let last = *into.last().unwrap();
    into.push([last[0], wall.at - 1e-3, 0.0, 0.0, 0.0, 0.0]);
    let r = monitor::check(&wall, &into, &monitor::quantise(&into).unwrap());
    assert_eq!(r.unsafe_steps, 1);
    assert!(!r.safe());
}
