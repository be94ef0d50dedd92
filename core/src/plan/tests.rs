//! Planner tests on the thesis's scenes in joint space and on point spaces.

use super::*;
use crate::collision::Scene;
use crate::kinematics::{Joints, forward, pose_from_parts};
use crate::scenes::{ALL, SceneSpec};
use crate::space::{JointSpace, PointSpace, Space, lerp};
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn goal_pose(spec: &SceneSpec) -> crate::kinematics::Pose {
    pose_from_parts(spec.goal_position, spec.goal_rotation)
}

/// An independent dense check of a straight joint motion: samples every
/// 1e-3 rad of the largest joint change (not the planner's certified walk).
fn dense_valid(scene: &Scene<8>, a: &Joints, b: &Joints) -> bool {
    let span = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max);
    let n = (span / 1e-3).ceil().max(1.0) as usize;
    (0..=n).all(|k| scene.clearance(&lerp(a, b, k as f32 / n as f32)).distance >= 0.0)
}

fn solve_scene(
    spec: &SceneSpec,
    algorithm: Algorithm,
    seed: u64,
) -> (Outcome, std::vec::Vec<Joints>, Scene<8>) {
    let scene: Scene<8> = Scene::from_spec(spec).unwrap();
    let space = JointSpace::new(&scene);
    let goals = space
        .goal_configurations(&goal_pose(spec), &spec.start_q)
        .unwrap();
    let mut planner: std::boxed::Box<Planner<6, 4096, 128>> = std::boxed::Box::default();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let out = planner.solve(
        &space,
        algorithm,
        &spec.start_q,
        &goals,
        &Settings::default(),
        &mut rng,
    );
    (out, planner.path().to_vec(), scene)
}

#[test]
fn joint_space_plans_are_valid_in_every_scene() {
    for spec in ALL {
        for algorithm in [Algorithm::RrtConnect, Algorithm::Rrt] {
            let mut solved = 0;
            for seed in 0..6 {
                let (out, path, scene) = solve_scene(spec, algorithm, seed);
                if algorithm == Algorithm::RrtConnect {
                    assert_eq!(
                        out.status,
                        Status::Solved,
                        "{} seed {seed}: {out:?}",
                        spec.name
                    );
                } else if out.status != Status::Solved {
                    // RRT in six dimensions may fill its tree first; that must be said.
                    assert_eq!(out.status, Status::CapacityExhausted(Capacity::Tree));
                    continue;
                }
                solved += 1;
                assert_eq!(path[0], spec.start_q);
                assert!(out.stats.path_length <= out.stats.path_length_raw + 1e-4);
                let end = forward(&crate::kinematics::UR3.dh, path.last().unwrap());
                let goal = goal_pose(spec);
                let base = [spec.robot_base[0], spec.robot_base[1], spec.robot_base[2]];
                let p = end.translation.vector;
                let dp = ((p.x + base[0] - goal.translation.vector.x).powi(2)
                    + (p.y + base[1] - goal.translation.vector.y).powi(2)
                    + (p.z + base[2] - goal.translation.vector.z).powi(2))
                .sqrt();
                assert!(dp < 1e-4, "{}: goal missed by {dp} m", spec.name);
                for q in &path {
                    assert!(scene.limits().contains(q));
                }
                for w in path.windows(2) {
                    assert!(
                        dense_valid(&scene, &w[0], &w[1]),
                        "{} seed {seed}: segment collides",
                        spec.name
                    );
                }
            }
            assert!(
                solved >= 3,
                "{} {algorithm:?}: only {solved}/6 solved",
                spec.name
            );
        }
    }
}

#[test]
fn same_seed_same_path() {
    let a = solve_scene(&crate::scenes::EXP1, Algorithm::RrtConnect, 42);
    let b = solve_scene(&crate::scenes::EXP1, Algorithm::RrtConnect, 42);
    assert_eq!(a.1, b.1);
    assert_eq!(a.0, b.0);
}

#[test]
fn failures_are_statuses() {
    let spec = &crate::scenes::EXP1;
    let scene: Scene<8> = Scene::from_spec(spec).unwrap();
    let space = JointSpace::new(&scene);
    let goals = space
        .goal_configurations(&goal_pose(spec), &spec.start_q)
        .unwrap();
    let mut planner: std::boxed::Box<Planner<6, 4, 128>> = std::boxed::Box::default();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let s = Settings::default();
    let out = planner.solve(
        &space,
        Algorithm::RrtConnect,
        &spec.start_q,
        &goals,
        &s,
        &mut rng,
    );
    assert_eq!(out.status, Status::CapacityExhausted(Capacity::Tree));
    let few = Settings {
        max_iterations: 2,
        ..s
    };
    let mut big: std::boxed::Box<Planner<6, 1024, 128>> = std::boxed::Box::default();
    let out = big.solve(
        &space,
        Algorithm::Rrt,
        &spec.start_q,
        &goals,
        &few,
        &mut rng,
    );
    assert_eq!(out.status, Status::IterationLimit);
    assert_eq!(out.stats.iterations, 2);
    // exp1's IK solution 0: the elbow 6.8 mm inside slab_B's margin.
    let inside = [
        2.4933495, -0.8465562, 1.620442, -0.7738858, 0.92255324, -1.5707964,
    ];
    assert!(scene.clearance(&inside).distance < 0.0);
    let out = big.solve(&space, Algorithm::RrtConnect, &inside, &goals, &s, &mut rng);
    assert!(
        matches!(out.status, Status::InvalidStart { clearance, contact } if clearance < 0.0
            && contact.part.and_then(|c| scene.capsule_name(c)) == Some("elbow")
            && contact.obstacle.map(|o| scene.obstacle_name(o)) == Some("slab_B")),
        "{out:?}"
    );
    let out = big.solve(
        &space,
        Algorithm::RrtConnect,
        &spec.start_q,
        &[inside],
        &s,
        &mut rng,
    );
    assert!(matches!(out.status, Status::InvalidGoal { .. }));
    let out = big.solve(
        &space,
        Algorithm::RrtConnect,
        &spec.start_q,
        &[],
        &s,
        &mut rng,
    );
    assert!(matches!(out.status, Status::InvalidGoal { .. }));
    let nan = [f32::NAN; 6];
    let out = big.solve(&space, Algorithm::RrtConnect, &nan, &goals, &s, &mut rng);
    assert!(matches!(out.status, Status::InvalidStart { .. }));
    assert!(big.path().is_empty());
}

#[test]
fn point_spaces_plan_around_a_thin_plate() {
    // A 1 mm plate across the whole box except a gap near the top.
    let mut space = PointSpace::<3>::new([[0.0, 1.0]; 3], 0.0);
    space
        .add_box([[0.5, 0.501], [0.0, 1.0], [0.0, 0.8]])
        .unwrap();
    let mut planner: std::boxed::Box<Planner<3, 2048, 64>> = std::boxed::Box::default();
    for seed in 0..10 {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let settings = Settings {
            step: 0.1,
            goal_radius: 0.1,
            ..Settings::default()
        };
        for algorithm in [Algorithm::Rrt, Algorithm::RrtConnect] {
            let out = planner.solve(
                &space,
                algorithm,
                &[0.1, 0.5, 0.2],
                &[[0.9, 0.5, 0.2]],
                &settings,
                &mut rng,
            );
            assert_eq!(out.status, Status::Solved);
            for w in planner.path().windows(2) {
                let n = 10_000;
                for k in 0..=n {
                    let p = lerp(&w[0], &w[1], k as f32 / n as f32);
                    assert!(space.clearance(&p) >= 0.0, "{p:?} inside the plate");
                }
            }
        }
    }
}

/// The final guard re-certifies a path edge by edge: a path through a wall
/// (what CONNECT once returned after a step that did not move) is
/// `Uncertified` at the edge that crosses it, never `Solved`.
#[test]
fn the_final_guard_rejects_an_edge_through_a_wall() {
    use super::planner::recertify;
    use crate::space::Counters;
    let mut s = PointSpace::<2>::new([[0.0, 1.0], [0.0, 1.0]], 0.0);
    s.add_box([[0.45, 0.55], [0.0, 1.0]]).unwrap();
    let mut c = Counters::default();
    let free = [[0.1, 0.1], [0.2, 0.9], [0.3, 0.5]];
    assert_eq!(recertify(&s, &free, &mut [0.0; 3], &mut c), Status::Solved);
    let through = [[0.1, 0.1], [0.2, 0.9], [0.9, 0.9]];
    assert_eq!(
        recertify(&s, &through, &mut [0.0; 3], &mut c),
        Status::Uncertified { edge: 1 }
    );
    assert_eq!(Status::Uncertified { edge: 1 }.name(), "Uncertified");
}

/// Settings that cannot work are refused before any sample, naming the field.
#[test]
fn unusable_settings_name_the_field() {
    let mut s = PointSpace::<2>::new([[0.0, 1.0], [0.0, 1.0]], 0.0);
    s.add_box([[0.45, 0.55], [0.0, 0.5]]).unwrap();
    let mut planner: std::boxed::Box<Planner<2, 256, 32>> = std::boxed::Box::default();
    let cases = [
        (
            Settings {
                step: 0.0,
                ..Settings::default()
            },
            "step",
        ),
        (
            Settings {
                step: f32::NAN,
                ..Settings::default()
            },
            "step",
        ),
        (
            Settings {
                step: 1e-8,
                ..Settings::default()
            },
            "step",
        ),
        (
            Settings {
                goal_bias: 1.5,
                ..Settings::default()
            },
            "goal_bias",
        ),
        (
            Settings {
                goal_radius: f32::NAN,
                ..Settings::default()
            },
            "goal_radius",
        ),
        (
            Settings {
                shortcut_candidates: 0,
                ..Settings::default()
            },
            "shortcut_candidates",
        ),
        (
            Settings {
                shortcut_min_gain: -1e-3,
                ..Settings::default()
            },
            "shortcut_min_gain",
        ),
        (
            Settings {
                shortcut_min_gain: f32::NAN,
                ..Settings::default()
            },
            "shortcut_min_gain",
        ),
    ];
    for (settings, name) in cases {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let out = planner.solve(
            &s,
            Algorithm::Rrt,
            &[0.1, 0.1],
            &[[0.9, 0.1]],
            &settings,
            &mut rng,
        );
        match out.status {
            Status::InvalidSettings { field, .. } => assert_eq!(field, name),
            other => panic!("{settings:?}: {other:?}"),
        }
        assert_eq!(out.stats.iterations, 0);
        assert!(out.status.to_string().contains(name));
    }
    // The smallest step the check lets through moves a state.
    let settings = Settings {
        step: 2.0f32.sqrt() * f32::EPSILON,
        max_iterations: 50,
        ..Settings::default()
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let out = planner.solve(
        &s,
        Algorithm::RrtConnect,
        &[0.1, 0.1],
        &[[0.9, 0.1]],
        &settings,
        &mut rng,
    );
    assert!(
        !matches!(out.status, Status::InvalidSettings { .. } | Status::Solved),
        "{out:?}"
    );
}

/// A shortcut that would save less than `shortcut_min_gain` is not tried and
/// costs nothing: with an infinite minimum the random attempts evaluate no
/// clearance and leave the greedy path as it is; with the default attempts
/// they shorten it, and each attempt picks the best of its candidates. The
/// greedy pass runs over waypoints only (`greedy_pieces: 1`), so that it
/// leaves corners for the attempts to cut (over sixths, the default, it
/// leaves none worth the minimum gain in exp1 with this seed).
#[test]
fn shortcuts_below_the_minimum_gain_cost_nothing() {
    for spec in ALL {
        let scene: Scene<8> = Scene::from_spec(spec).unwrap();
        let space = JointSpace::new(&scene);
        let goals = space
            .goal_configurations(&goal_pose(spec), &spec.start_q)
            .unwrap();
        let mut planner: std::boxed::Box<Planner<6, 4096, 128>> = std::boxed::Box::default();
        let mut run = |settings: &Settings| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
            let out = planner.solve(
                &space,
                Algorithm::RrtConnect,
                &spec.start_q,
                &goals,
                settings,
                &mut rng,
            );
            assert_eq!(out.status, Status::Solved, "{}", spec.name);
            (out.stats, planner.path().to_vec())
        };
        let base = Settings {
            greedy_pieces: 1,
            ..Settings::default()
        };
        let (none, none_path) = run(&Settings {
            shortcut_attempts: 0,
            ..base
        });
        let (inf, inf_path) = run(&Settings {
            shortcut_min_gain: f32::INFINITY,
            ..base
        });
        assert_eq!(inf.clearance_evals, none.clearance_evals, "{}", spec.name);
        assert_eq!(inf_path, none_path);
        let (def, _) = run(&base);
        assert!(def.path_length <= none.path_length, "{}", spec.name);
        if none_path.len() >= 3 {
            assert!(
                def.path_length < none.path_length,
                "{}: no shortcut paid",
                spec.name
            );
        }
    }
}

/// The guard by construction (see `shortcut`): a path as found with an edge
/// through a wall is `Uncertified` at that edge, with the greedy pass or
/// without, and no path is left.
#[test]
fn the_shortcut_guard_rejects_an_edge_through_a_wall() {
    use super::shortcut::shortcut;
    use crate::space::Counters;
    let mut s = PointSpace::<2>::new([[0.0, 1.0], [0.0, 1.0]], 0.0);
    s.add_box([[0.45, 0.55], [0.0, 1.0]]).unwrap();
    let through = [[0.1, 0.1], [0.2, 0.9], [0.9, 0.9]];
    for greedy_shortcut in [true, false] {
        let settings = Settings {
            greedy_shortcut,
            ..Settings::default()
        };
        let mut path = heapless::Vec::<[f32; 2], 8>::new();
        let mut clearance = heapless::Vec::<f32, 8>::new();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut c = Counters::default();
        let status = shortcut(
            &s,
            &through,
            &mut path,
            &mut clearance,
            &settings,
            &mut rng,
            &mut c,
        );
        assert_eq!(
            status,
            Status::Uncertified { edge: 1 },
            "greedy {greedy_shortcut}"
        );
        assert!(path.is_empty() && clearance.is_empty());
        // A start below MOTION_EPS is edge 0.
        let inside = [[0.5, 0.5], [0.2, 0.9]];
        let status = shortcut(
            &s,
            &inside,
            &mut path,
            &mut clearance,
            &settings,
            &mut rng,
            &mut c,
        );
        assert_eq!(
            status,
            Status::Uncertified { edge: 0 },
            "greedy {greedy_shortcut}"
        );
    }
}

/// What the guard by construction claims, tested with the full guard: every
/// result (exp1-3, both planners, with and without the greedy pass)
/// re-certifies edge by edge in path order, from freshly measured
/// waypoints, and keeps the ends of the path as found.
#[test]
fn shortcut_results_pass_the_full_guard() {
    use super::planner::recertify;
    use crate::space::Counters;
    let check = |path: &[[f32; 6]], raw: &[[f32; 6]], space: &JointSpace<'_, 8>, what: &str| {
        let mut c = Counters::default();
        let mut cl = std::vec![0.0; path.len()];
        assert_eq!(
            recertify(space, path, &mut cl, &mut c),
            Status::Solved,
            "{what}"
        );
        assert_eq!(path.first(), raw.first(), "{what}");
        assert_eq!(path.last(), raw.last(), "{what}");
    };
    for spec in ALL {
        let scene: Scene<8> = Scene::from_spec(spec).unwrap();
        let space = JointSpace::new(&scene);
        let goals = space
            .goal_configurations(&goal_pose(spec), &spec.start_q)
            .unwrap();
        let mut planner: std::boxed::Box<Planner<6, 4096, 128>> = std::boxed::Box::default();
        for algorithm in [Algorithm::RrtConnect, Algorithm::Rrt] {
            for greedy_shortcut in [true, false] {
                for seed in 0..8 {
                    let settings = Settings {
                        greedy_shortcut,
                        ..Settings::default()
                    };
                    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
                    let out = planner.solve(
                        &space,
                        algorithm,
                        &spec.start_q,
                        &goals,
                        &settings,
                        &mut rng,
                    );
                    if out.status != Status::Solved {
                        assert_eq!(out.status, Status::CapacityExhausted(Capacity::Tree));
                        continue;
                    }
                    let what = std::format!(
                        "{} {algorithm:?} greedy {greedy_shortcut} seed {seed}",
                        spec.name
                    );
                    check(planner.path(), planner.raw_path(), &space, &what);
                    assert!(
                        out.stats.path_length <= out.stats.path_length_raw + 1e-4,
                        "{what}"
                    );
                    assert!(
                        out.stats.shortcut_evals <= out.stats.clearance_evals,
                        "{what}"
                    );
                }
            }
        }
    }
}

/// The greedy pass over pieces of the edges cuts a corner the waypoints
/// cannot, and its result does not depend on the path's capacity: around a
/// box, quarters of the edges give a shorter path than the waypoints, the
/// same in a path of 3 waypoints as in one of 16.
#[test]
fn the_greedy_pass_over_pieces_cuts_corners() {
    use super::planner::recertify;
    use super::shortcut::shortcut;
    use crate::space::Counters;
    let mut s = PointSpace::<2>::new([[0.0, 1.0], [0.0, 1.0]], 0.0);
    s.add_box([[0.3, 1.0], [0.0, 0.7]]).unwrap();
    let raw = [[0.1, 0.1], [0.1, 0.9], [0.9, 0.9]];
    fn run<const P: usize>(
        s: &PointSpace<2>,
        raw: &[[f32; 2]],
        pieces: u32,
    ) -> std::vec::Vec<[f32; 2]> {
        let settings = Settings {
            greedy_pieces: pieces,
            shortcut_attempts: 0,
            ..Settings::default()
        };
        let (mut path, mut clearance) = (heapless::Vec::<[f32; 2], P>::new(), heapless::Vec::new());
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let status = shortcut(
            s,
            raw,
            &mut path,
            &mut clearance,
            &settings,
            &mut rng,
            &mut Counters::default(),
        );
        assert_eq!(status, Status::Solved);
        assert_eq!(path.len(), clearance.len());
        path.to_vec()
    }
    let waypoints = run::<16>(&s, &raw, 1);
    assert_eq!(waypoints, raw);
    let quarters = run::<16>(&s, &raw, 4);
    // The corner moves to a quarter of the second edge (0.3 up to f32 rounding).
    assert_eq!(quarters.len(), 3);
    assert_eq!((quarters[0], quarters[2]), (raw[0], raw[2]));
    assert!((quarters[1][0] - 0.3).abs() < 1e-6 && quarters[1][1] == 0.9);
    assert!(path_length(&quarters) < path_length(&waypoints) - 0.1);
    let mut c = Counters::default();
    assert_eq!(
        recertify(&s, &quarters, &mut [0.0; 3], &mut c),
        Status::Solved
    );
    assert_eq!(run::<3>(&s, &raw, 4), quarters);
}
