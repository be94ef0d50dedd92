//! Planner correctness across the thesis's scenes: every solved plan is
//! re-checked densely and independently of the planner's certified walk.

use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use urplan_core::collision::{Scene, Tool};
use urplan_core::kinematics::{Joints, UR3, forward};
use urplan_core::plan::{Algorithm, GoalSet, Planner, Settings, Status};
use urplan_core::scenes::{ALL, SceneSpec};
use urplan_core::space::{Counters, JointSpace, Space, lerp};
use urplan_host_sim::problem::{PlanReport, Planners};

type P = Planner<6, 4096, 128>;

/// Every 2e-4 rad of the largest joint change along a segment (0.1 mm of
/// motion for the farthest point of the UR3), the full clearance query.
fn dense_min_clearance(scene: &Scene<8>, a: &Joints, b: &Joints) -> f32 {
    let span = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max);
    let n = (span / 2e-4).ceil().max(1.0) as usize;
    (0..=n)
        .map(|k| scene.clearance(&lerp(a, b, k as f32 / n as f32)).distance)
        .fold(f32::INFINITY, f32::min)
}

fn pose_error(spec: &SceneSpec, q: &Joints) -> (f32, f32) {
    let t = forward(&UR3.dh, q);
    let p = t.translation.vector;
    let b = spec.robot_base;
    let g = spec.goal_position;
    let dp =
        ((p.x + b[0] - g[0]).powi(2) + (p.y + b[1] - g[1]).powi(2) + (p.z + b[2] - g[2]).powi(2))
            .sqrt();
    let r = t.rotation.matrix();
    let mut fro = 0.0f32;
    for i in 0..3 {
        for j in 0..3 {
            fro += (r[(i, j)] - spec.goal_rotation[i][j]).powi(2);
        }
    }
    (dp, 2.0 * (fro.sqrt() / (2.0 * 2f32.sqrt())).min(1.0).asin())
}

#[test]
fn rrt_connect_plans_are_collision_free_in_every_scene() {
    plans_are_collision_free(Algorithm::RrtConnect, 25);
}

#[test]
fn rrt_plans_are_collision_free_in_every_scene() {
    plans_are_collision_free(Algorithm::Rrt, 10);
}

fn plans_are_collision_free(algorithm: Algorithm, seeds: u64) {
    let mut planner: Box<P> = Box::default();
    for spec in ALL {
        let (scene, goals) = urplan_tests::scene_and_goals(spec);
        let space = JointSpace::new(&scene);
        for seed in 0..seeds {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let out = planner.solve(
                &space,
                algorithm,
                &spec.start_q,
                &goals,
                &Settings::default(),
                &mut rng,
            );
            assert_eq!(out.status, Status::Solved, "{} seed {seed}", spec.name);
            for path in [planner.raw_path(), planner.path()] {
                assert_eq!(path[0], spec.start_q);
                let (dp, dr) = pose_error(spec, path.last().unwrap());
                assert!(
                    dp < 1e-4 && dr < 1e-3,
                    "{} seed {seed}: goal off by {dp} m, {dr} rad",
                    spec.name
                );
                for q in path {
                    assert!(
                        UR3.limits.contains(q),
                        "{} seed {seed}: {q:?} outside the limits",
                        spec.name
                    );
                }
                for (k, w) in path.windows(2).enumerate() {
                    let c = dense_min_clearance(&scene, &w[0], &w[1]);
                    assert!(
                        c >= 0.0,
                        "{} seed {seed}: segment {k} dips to clearance {c}",
                        spec.name
                    );
                }
            }
            assert!(out.stats.path_length <= out.stats.path_length_raw + 1e-4);
        }
    }
}

/// The arm with a long thin tool sweeps its base joint through 2.4 rad; a
/// 1 mm plate is placed where only the tool tip clips it, for less than one
/// interval of a 101-sample check. The sampled check steps over it; the
/// certified check must not.
#[test]
fn a_one_millimetre_plate_is_never_crossed() {
    let mut scene: Scene<8> = Scene::new([0.0, 0.0, 0.4], 0.0).unwrap();
    scene
        .set_tool(Some(Tool {
            length: 0.25,
            radius: 0.005,
        }))
        .unwrap();
    // Arm stretched out horizontally, the tool pointing radially outwards.
    let pose = |q1: f32| -> Joints {
        [
            q1,
            -0.3,
            0.3,
            -core::f32::consts::FRAC_PI_2,
            -core::f32::consts::FRAC_PI_2,
            0.0,
        ]
    };
    let tip = |q: &Joints| {
        let f = forward(&UR3.dh, q);
        let p = f.translation.vector + f.rotation.matrix().column(2) * 0.25;
        [p.x, p.y, p.z + 0.4]
    };
    // Put the tip on the +y axis at t = 0.505, halfway between samples 50 and 51.
    let p0 = tip(&pose(0.0));
    let azimuth0 = p0[1].atan2(p0[0]);
    let (span, t_mid) = (2.4f32, 0.505f32);
    let q1_mid = core::f32::consts::FRAC_PI_2 - azimuth0;
    let a = pose(q1_mid - span * t_mid);
    let b = pose(q1_mid + span * (1.0 - t_mid));
    let m = tip(&pose(q1_mid));
    let r_tip = (m[0] * m[0] + m[1] * m[1]).sqrt();
    // 1 mm thick in x (the direction of motion there), reaching 3 mm into the tip.
    scene
        .add_box(
            "plate",
            [m[0] - 0.0005, r_tip - 0.003, m[2] - 0.03],
            [m[0] + 0.0005, r_tip + 0.05, m[2] + 0.03],
        )
        .unwrap();
    let sampled_clear =
        (0..=100).all(|k| scene.clearance(&lerp(&a, &b, k as f32 / 100.0)).distance >= 0.0);
    assert!(
        sampled_clear,
        "premise: the 101-sample check misses the plate"
    );
    assert!(
        dense_min_clearance(&scene, &a, &b) < 0.0,
        "premise: the motion does hit the plate"
    );
    let space = JointSpace::new(&scene);
    let mut c = Counters::default();
    let (ca, cb) = (space.clearance(&a), space.clearance(&b));
    assert!(ca > 0.0 && cb > 0.0);
    assert!(
        !space.motion_valid(&a, ca, &b, cb, &mut c),
        "the certified check crossed a 1 mm plate"
    );
    // And a planner asked to go from a to b never returns a path through it.
    let mut planner: Box<P> = Box::default();
    for seed in 0..10 {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let out = planner.solve(
            &space,
            Algorithm::RrtConnect,
            &a,
            &GoalSet::<6, 1>::one(b),
            &Settings::default(),
            &mut rng,
        );
        if out.status == Status::Solved {
            for w in planner.path().windows(2) {
                assert!(
                    dense_min_clearance(&scene, &w[0], &w[1]) >= 0.0,
                    "seed {seed} crossed the plate"
                );
            }
        }
    }
}

/// Plans exactly as `urplan plan ARGS` does (same problem builder, same
/// spaces, same settings), returning the report, or the problem's refusal.
fn plan_as_the_cli(args: &[&str]) -> Result<PlanReport, String> {
    use clap::Parser;
    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        problem: urplan_host_sim::cli::args::ProblemArgs,
        #[command(flatten)]
        space: urplan_host_sim::cli::args::SpaceChoice,
    }
    let mut cli = Cli::try_parse_from(std::iter::once("plan").chain(args.iter().copied()))
        .unwrap_or_else(|e| panic!("{args:?}: {e}"));
    cli.problem.space = cli.space.space;
    let problem = cli.problem.problem().map_err(|e| e.to_string())?;
    Ok(problem.plan(1, &mut Planners::new()))
}

/// Issue 9, wrong answer 1: a step too small to move a state used to make
/// EXTEND report `Reached` at the node it started from, so CONNECT joined
/// the trees across a motion nobody checked: `Solved` through slab_B (joint
/// space, step 1e-30) and straight through slab_A (point3d, step 1e-8).
#[test]
fn a_step_too_small_to_move_is_invalid_settings_not_a_path_through_a_wall() {
    for args in [
        &["--step", "1e-30"][..],
        &[
            "--space",
            "point3d",
            "--goal-position",
            "0.5",
            "-0.6",
            "0.5",
            "--step",
            "1e-8",
        ][..],
    ] {
        // The problem refuses it before planning, by the planner's own check.
        let e = plan_as_the_cli(args).expect_err("refused");
        assert_eq!(
            e, "invalid setting step: too small to move a state by one f32 ulp",
            "{args:?}"
        );
    }
    // The smallest step the check lets through still plans honestly: every
    // path it returns is certified (the final guard), or it says why not.
    let mut planner: Box<P> = Box::default();
    let spec = &urplan_core::scenes::EXP1;
    let (scene, goals) = urplan_tests::scene_and_goals(spec);
    let space = JointSpace::new(&scene);
    // The planner refuses it too when called directly.
    let tiny = Settings {
        step: 1e-30,
        ..Settings::default()
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let out = planner.solve(
        &space,
        Algorithm::RrtConnect,
        &spec.start_q,
        &goals,
        &tiny,
        &mut rng,
    );
    assert!(
        matches!(out.status, Status::InvalidSettings { field: "step", .. }),
        "{out:?}"
    );
    assert!(planner.path().is_empty());
    let settings = Settings {
        step: 1.2e-6,
        max_iterations: 300,
        ..Settings::default()
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let out = planner.solve(
        &space,
        Algorithm::RrtConnect,
        &spec.start_q,
        &goals,
        &settings,
        &mut rng,
    );
    assert!(
        matches!(
            out.status,
            Status::IterationLimit | Status::CapacityExhausted(_)
        ),
        "{out:?}"
    );
}

/// Issue 9: a point-space goal in exp1's point3d space a step of 1e-8 m cannot
/// leave; with a usable step the same problem is solved around the slab.
#[test]
fn the_point3d_problem_of_the_issue_plans_around_the_slab() {
    let r = plan_as_the_cli(&[
        "--space",
        "point3d",
        "--goal-position",
        "0.5",
        "-0.6",
        "0.5",
    ])
    .unwrap();
    assert_eq!(r.outcome.status, Status::Solved);
    assert!(r.path.len() >= 2);
}

/// Issue 9: a start or goal closer than MOTION_EPS to an obstacle cannot be
/// the end of any certified motion: `InvalidStart` / `InvalidGoal` at once,
/// not `IterationLimit` after every sample was spent.
#[test]
fn start_or_goal_within_motion_eps_is_invalid_at_once() {
    use urplan_core::space::{MOTION_EPS, PointSpace};
    let mut s = PointSpace::<2>::new([[0.0, 1.0], [0.0, 1.0]], 0.0);
    s.add_box([[0.5, 0.6], [0.0, 1.0]]).unwrap();
    let near = [0.5 - 0.5 * MOTION_EPS, 0.5];
    let c = s.clearance(&near);
    assert!((0.0..MOTION_EPS).contains(&c), "premise: clearance {c}");
    let free = [0.1, 0.5];
    let mut planner: Box<Planner<2, 512, 64>> = Box::default();
    let settings = Settings {
        step: 0.05,
        max_iterations: 2000,
        ..Settings::default()
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let out = planner.solve(
        &s,
        Algorithm::RrtConnect,
        &near,
        &GoalSet::<2, 1>::one(free),
        &settings,
        &mut rng,
    );
    assert!(
        matches!(out.status, Status::InvalidStart { clearance, .. } if clearance == c),
        "{out:?}"
    );
    assert_eq!(out.stats.iterations, 0);
    assert!(
        out.status
            .to_string()
            .contains("no certified motion can start there")
    );
    let out = planner.solve_to(&s, Algorithm::Rrt, &free, &near, &settings, &mut rng);
    assert!(
        matches!(out.status, Status::InvalidGoal { clearance, .. } if clearance == c),
        "{out:?}"
    );
    assert_eq!(out.stats.iterations, 0);
    assert!(
        out.status
            .to_string()
            .contains("no certified motion can end there")
    );
}

/// Every edge of every path the planner returns passes the planner's own
/// check in path order (the final guard's promise), so the trajectory's
/// segment check, which is that check, passes too.
#[test]
fn returned_edges_certify_in_path_order() {
    let mut planner: Box<P> = Box::default();
    for spec in ALL {
        let (scene, goals) = urplan_tests::scene_and_goals(spec);
        let space = JointSpace::new(&scene);
        for seed in 0..20 {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let algorithm = [Algorithm::RrtConnect, Algorithm::Rrt][seed as usize % 2];
            let out = planner.solve(
                &space,
                algorithm,
                &spec.start_q,
                &goals,
                &Settings::default(),
                &mut rng,
            );
            if out.status != Status::Solved {
                continue;
            }
            for path in [planner.raw_path(), planner.path()] {
                for w in path.windows(2) {
                    let mut c = Counters::default();
                    let (ca, cb) = (space.clearance(&w[0]), space.clearance(&w[1]));
                    assert!(
                        space.motion_valid(&w[0], ca, &w[1], cb, &mut c),
                        "{} seed {seed}",
                        spec.name
                    );
                }
            }
        }
    }
}
