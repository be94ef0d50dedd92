//! Planner tests on the thesis's scenes in joint space and on point spaces.

use super::*;
use crate::collision::Scene;
use crate::kinematics::{Joints, forward, pose_from_parts};
use crate::scenes::{ALL, SceneSpec};
use crate::space::{GoalError, JointSpace, PointSpace, Space, lerp};
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// One stage of `goals`.
fn set<const D: usize>(goals: &[[f32; D]]) -> GoalSet<D, 16> {
    GoalSet::from_slice(goals).unwrap()
}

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
        &set(&goals),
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
        &set(&goals),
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
        &set(&goals),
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
    let out = big.solve(
        &space,
        Algorithm::RrtConnect,
        &inside,
        &set(&goals),
        &s,
        &mut rng,
    );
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
        &set(&[inside]),
        &s,
        &mut rng,
    );
    assert!(matches!(out.status, Status::InvalidGoal { .. }));
    let out = big.solve(
        &space,
        Algorithm::RrtConnect,
        &spec.start_q,
        &GoalSet::<6, 1>::new(),
        &s,
        &mut rng,
    );
    assert!(matches!(out.status, Status::InvalidGoal { .. }));
    let nan = [f32::NAN; 6];
    let out = big.solve(
        &space,
        Algorithm::RrtConnect,
        &nan,
        &set(&goals),
        &s,
        &mut rng,
    );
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
                &set(&[[0.9, 0.5, 0.2]]),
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
            &set(&[[0.9, 0.1]]),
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
        &set(&[[0.9, 0.1]]),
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
                &set(&goals),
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
                        &set(&goals),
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

/// A pose goal set: the IK solutions nearest the start first (duplicates
/// within `SAME_GOAL_RAD` dropped), then only base and shoulder turns of
/// them, each a different configuration with the same flange pose; a
/// listed configuration leads; `Off` has no later stage.
#[test]
fn a_pose_goal_set_is_the_near_solutions_then_their_turns() {
    use core::f32::consts::TAU;
    for spec in ALL {
        let scene: Scene<8> = Scene::from_spec(spec).unwrap();
        let space = JointSpace::new(&scene);
        let world = goal_pose(spec);
        let near = space.goal_configurations(&world, &spec.start_q).unwrap();
        let g: GoalSet<6, POSE_GOALS> =
            GoalSet::pose(&space, &world, &spec.start_q, None, GoalTurns::Staged).unwrap();
        assert_eq!(g.first_stage(), &near[..], "{}", spec.name);
        assert!(!g.later().is_empty(), "{}", spec.name);
        for (i, v) in g.later().iter().enumerate() {
            let from = g.first_stage().iter().find(|q| {
                (0..6).all(|j| {
                    let k = (v[j] - q[j]) / TAU;
                    (k - k.round()).abs() < 1e-5 && (j < 2 || v[j] == q[j])
                })
            });
            assert!(from.is_some(), "{}: turn {v:?} of no near goal", spec.name);
            assert!(g.all()[..g.first_stage().len() + i].iter().all(|w| w != v));
            assert!(scene.limits().contains(v));
            let (a, b) = (
                forward(&crate::kinematics::UR3.dh, v),
                forward(&crate::kinematics::UR3.dh, from.unwrap()),
            );
            assert!((a.translation.vector - b.translation.vector).norm() < 1e-4);
        }
        let off: GoalSet<6, POSE_GOALS> =
            GoalSet::pose(&space, &world, &spec.start_q, None, GoalTurns::Off).unwrap();
        assert_eq!(off.all(), g.first_stage());
        // A listed configuration leads; the IK solution it duplicates goes.
        let listed = near[near.len() - 1];
        let l: GoalSet<6, POSE_GOALS> =
            GoalSet::pose(&space, &world, &spec.start_q, Some(&listed), GoalTurns::Off).unwrap();
        assert_eq!(l.first_stage()[0], listed);
        assert_eq!(l.len(), near.len());
        assert!(g.len() > 2);
        let small = GoalSet::<6, 2>::pose(&space, &world, &spec.start_q, None, GoalTurns::Staged);
        assert!(
            matches!(small, Err(GoalError::Capacity { capacity: 2 })),
            "{small:?}"
        );
    }
    let far = pose_from_parts(
        [5.0, 5.0, 5.0],
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    );
    let scene: Scene<8> = Scene::from_spec(ALL[0]).unwrap();
    let space = JointSpace::new(&scene);
    let start = ALL[0].start_q;
    let e = GoalSet::<6, POSE_GOALS>::pose(&space, &far, &start, None, GoalTurns::Staged);
    assert!(matches!(e, Err(GoalError::Ik(_))), "{e:?}");
    // With a listed configuration, an unreachable pose leaves it alone.
    let g = GoalSet::<6, POSE_GOALS>::pose(&space, &far, &start, Some(&start), GoalTurns::Off);
    assert_eq!(g.unwrap().all(), &[start]);
}

/// The thesis scenes solve in the first stage: the turns change no path.
#[test]
fn the_turns_change_no_thesis_path() {
    let mut planner: std::boxed::Box<Planner<6, 4096, 128>> = std::boxed::Box::default();
    for spec in ALL {
        let scene: Scene<8> = Scene::from_spec(spec).unwrap();
        let space = JointSpace::new(&scene);
        let world = goal_pose(spec);
        for algorithm in [Algorithm::RrtConnect, Algorithm::Rrt] {
            for seed in 0..4 {
                let mut paths = std::vec::Vec::new();
                for turns in [GoalTurns::Off, GoalTurns::Staged] {
                    let g: GoalSet<6, POSE_GOALS> =
                        GoalSet::pose(&space, &world, &spec.start_q, None, turns).unwrap();
                    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
                    let s = Settings::default();
                    let out = planner.solve(&space, algorithm, &spec.start_q, &g, &s, &mut rng);
                    assert_eq!(
                        out.status,
                        Status::Solved,
                        "{} {algorithm:?} {seed}",
                        spec.name
                    );
                    paths.push((planner.path().to_vec(), out.stats));
                }
                assert_eq!(
                    paths[0], paths[1],
                    "{} {algorithm:?} seed {seed}",
                    spec.name
                );
            }
        }
    }
}

/// The stages: a first stage that runs out of samples hands the rest of
/// the budget to a fresh run to every goal, on the same random stream; a
/// budget within the first stage never reaches the later goals.
#[test]
fn a_later_stage_runs_only_when_the_first_runs_out() {
    // The near goal is sealed in a box; the later goal is in the open.
    let mut space = PointSpace::<2>::new([[0.0, 1.0], [0.0, 1.0]], 0.0);
    for b in [
        [[0.70, 0.90], [0.70, 0.72]],
        [[0.70, 0.90], [0.88, 0.90]],
        [[0.70, 0.72], [0.70, 0.90]],
        [[0.88, 0.90], [0.70, 0.90]],
    ] {
        space.add_box(b).unwrap();
    }
    let mut goals: GoalSet<2, 4> = GoalSet::new();
    goals.push_later([0.9, 0.1]).unwrap();
    goals.push([0.8, 0.8]).unwrap();
    assert_eq!(goals.first_stage(), &[[0.8, 0.8]]);
    assert_eq!(goals.later(), &[[0.9, 0.1]]);
    let settings = Settings {
        step: 0.05,
        max_iterations: 2000,
        first_stage_iterations: 300,
        ..Settings::default()
    };
    let mut planner: std::boxed::Box<Planner<2, 1024, 64>> = std::boxed::Box::default();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let out = planner.solve(
        &space,
        Algorithm::RrtConnect,
        &[0.1, 0.1],
        &goals,
        &settings,
        &mut rng,
    );
    assert_eq!(out.status, Status::Solved);
    assert_eq!(planner.path().last(), Some(&[0.9, 0.1]));
    assert!(out.stats.iterations > 300, "{:?}", out.stats);
    // The second stage alone, from the first stage's random state.
    let mut rng2 = Xoshiro256PlusPlus::seed_from_u64(3);
    let first = Settings {
        max_iterations: 300,
        ..settings
    };
    let one = planner.solve(
        &space,
        Algorithm::RrtConnect,
        &[0.1, 0.1],
        &set(goals.first_stage()),
        &first,
        &mut rng2,
    );
    assert_eq!(one.status, Status::IterationLimit);
    let rest = Settings {
        max_iterations: 2000 - 300,
        ..settings
    };
    let two = planner.solve(
        &space,
        Algorithm::RrtConnect,
        &[0.1, 0.1],
        &set(goals.all()),
        &rest,
        &mut rng2,
    );
    assert_eq!(two.stats.iterations + 300, out.stats.iterations);
    assert_eq!(
        two.stats.clearance_evals + one.stats.clearance_evals,
        out.stats.clearance_evals
    );
    // Within the first stage's budget the later goal never joins.
    let short = Settings {
        max_iterations: 300,
        ..settings
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let out = planner.solve(
        &space,
        Algorithm::RrtConnect,
        &[0.1, 0.1],
        &goals,
        &short,
        &mut rng,
    );
    assert_eq!(out.status, Status::IterationLimit);
}
