//! `urplan bench`: the thesis's protocol (many seeded plans, statistics
//! beside the thesis's published figures) and kinematics timings.

use clap::{Args, ValueEnum};
use serde::Serialize;
use std::hint::black_box;
use std::time::Instant;
use urplan_core::kinematics::{IkOptions, Joints, UR3, forward, inverse};
use urplan_core::plan::Algorithm;

use super::args::{ProblemArgs, SpaceChoice};
use super::output::{CliResult, err, print_json, progress_bar};
use crate::problem::{Planners, SpaceKind, algorithm_name};
use crate::scene_file::load;
use crate::stats::Summary;

/// What to benchmark.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BenchWhat {
    /// Many seeded planning runs on a scene (the thesis's protocol).
    Plan,
    /// Time per FK, IK and clearance call, and their accuracy.
    Kinematics,
    /// Bytes of every fixed-capacity structure at the capacities urplan uses.
    Memory,
    /// RRT-Connect on the MotionBenchMaker-style suite, per family (see `urplan suite`).
    Suite,
}

/// Arguments of `urplan bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// What to benchmark.
    #[arg(value_enum, default_value = "plan")]
    pub what: BenchWhat,
    /// The problem (for `plan`; `kinematics` times clearance in its scene).
    #[command(flatten)]
    pub problem: ProblemArgs,
    /// The space (for `plan`).
    #[command(flatten)]
    pub space: SpaceChoice,
    /// Number of runs, seeds 0 .. runs-1, 1 to 100 000 (the thesis ran about 150).
    #[arg(long, default_value_t = 150)]
    pub runs: u64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// The suite (for `suite`).
    #[command(flatten)]
    pub suite: super::suite::SuiteBenchArgs,
}

/// Most runs one `bench` takes (a joint-space run takes up to a few ms,
/// so the cap is minutes, not hours).
pub const MAX_RUNS: u64 = 100_000;

/// The thesis's published row (Table of chapter 4) for a scene and planner:
/// mean, median, max, min iterations; mean, median, max, min time (s).
fn thesis_row(scene: &str, algo: Algorithm) -> Option<([f64; 4], [f64; 4])> {
    Some(match (scene, algo) {
        ("exp1", Algorithm::Rrt) => (
            [755.95, 340.0, 4740.0, 100.0],
            [0.4353, 0.1282, 4.5450, 0.0604],
        ),
        ("exp1", Algorithm::RrtConnect) => {
            ([38.538, 32.0, 63.0, 26.0], [0.0418, 0.02152, 0.5, 0.0121])
        }
        ("exp2", Algorithm::Rrt) => (
            [307.0, 180.0, 3570.0, 60.0],
            [0.1353, 0.0882, 4.4199, 0.0304],
        ),
        ("exp2", Algorithm::RrtConnect) => (
            [34.811, 32.0, 90.0, 16.0],
            [0.02611, 0.01953, 0.05497, 0.0098],
        ),
        ("exp3", Algorithm::Rrt) => (
            [74.4711, 70.0, 250.0, 40.0],
            [0.02103, 0.01093, 0.05899, 0.00571],
        ),
        ("exp3", Algorithm::RrtConnect) => {
            ([7.0671, 5.0, 90.0, 4.0], [0.0019, 0.0011, 0.0506, 0.0009])
        }
        _ => return None,
    })
}

/// Runs `urplan bench`.
pub fn bench(mut a: BenchArgs) -> CliResult {
    a.problem.space = a.space.space;
    match a.what {
        BenchWhat::Plan => bench_plan(a),
        BenchWhat::Kinematics => bench_kinematics(&a.problem.scene, a.json),
        BenchWhat::Memory => bench_memory(a.json),
        BenchWhat::Suite => super::suite::bench_suite(&a.suite, &a.problem, a.json),
    }
}

/// `size_of` of every capacity-bearing type, as this build lays it out
/// (64-bit host: pointers and `usize` are 8 bytes; the firmware reports its own).
fn bench_memory(json_out: bool) -> CliResult {
    use crate::control_box::BOX_SLOTS;
    use crate::problem::{HOST_NODES, HOST_PATH, HostPlanner};
    use crate::scene_file::MAX_BOXES;
    use crate::trajectory::TRAJ_CAPACITY;
    use std::mem::size_of;
    use urplan_core::collision::Scene;
    use urplan_core::plan::{GoalSet, POSE_GOALS, Tree};
    use urplan_core::traj::Trajectory;
    let rows: Vec<(String, String, usize)> = vec![
        (
            format!("Tree<6, {HOST_NODES}>"),
            "one tree of the joint-space planner".into(),
            Tree::<6, HOST_NODES>::BYTES,
        ),
        (
            format!("Planner<6, {HOST_NODES}, {HOST_PATH}>"),
            "joint-space planner: 2 trees, raw and shortcut paths".into(),
            HostPlanner::<6>::BYTES,
        ),
        (
            format!("Planner<3, {HOST_NODES}, {HOST_PATH}>"),
            "3-D point planner".into(),
            HostPlanner::<3>::BYTES,
        ),
        (
            format!("GoalSet<6, {POSE_GOALS}>"),
            "a pose goal: IK solutions and their base and shoulder turns".into(),
            size_of::<GoalSet<6, POSE_GOALS>>(),
        ),
        (
            format!("Scene<{MAX_BOXES}>"),
            "boxes with names, base, margin, tool, limits, pairs".into(),
            size_of::<Scene<MAX_BOXES>>(),
        ),
        (
            format!("Trajectory<{TRAJ_CAPACITY}>"),
            "corner table of the time parameterisation".into(),
            Trajectory::<TRAJ_CAPACITY>::BYTES,
        ),
        (
            format!("Receiver<{BOX_SLOTS}>"),
            "control-box side of the link, setpoint buffer".into(),
            size_of::<urplan_driver::Receiver<BOX_SLOTS>>(),
        ),
        (
            "Sender<64>".into(),
            "host side of the link, resend window".into(),
            size_of::<urplan_driver::Sender<64>>(),
        ),
    ];
    if json_out {
        #[derive(Serialize)]
        struct Size<'a> {
            r#type: &'a str,
            what: &'a str,
            bytes: usize,
        }
        #[derive(Serialize)]
        struct Sizes<'a> {
            sizes: Vec<Size<'a>>,
            pointer_bytes: usize,
        }
        let sizes = rows
            .iter()
            .map(|(t, what, b)| Size {
                r#type: t,
                what,
                bytes: *b,
            })
            .collect();
        print_json(&Sizes {
            sizes,
            pointer_bytes: size_of::<usize>(),
        });
    } else {
        println!("{:<28} {:>9}  what", "type", "bytes");
        for (t, what, b) in &rows {
            println!("{t:<28} {b:>9}  {what}");
        }
    }
    Ok(())
}

/// The thesis's published row, as `bench --json` reports it.
#[derive(Serialize)]
struct ThesisJson {
    iterations: Row4,
    time_s: Row4,
    space: &'static str,
}

/// Mean, median, max, min.
#[derive(Serialize)]
struct Row4 {
    mean: f64,
    median: f64,
    max: f64,
    min: f64,
}

impl Row4 {
    fn of(v: [f64; 4]) -> Self {
        Self {
            mean: v[0],
            median: v[1],
            max: v[2],
            min: v[3],
        }
    }
}

/// Mean and median.
#[derive(Serialize)]
struct MeanMedian {
    mean: f64,
    median: f64,
}

impl MeanMedian {
    fn of(s: &Summary) -> Self {
        Self {
            mean: s.mean,
            median: s.median,
        }
    }
}

/// Raw and shortcut median path lengths.
#[derive(Serialize)]
struct Lengths {
    raw_median: f64,
    shortcut_median: f64,
}

/// One unsolved run.
#[derive(Serialize)]
struct BenchFailure {
    seed: u64,
    status: &'static str,
    why: String,
}

/// `urplan bench --json`.
#[derive(Serialize)]
struct BenchReport {
    scene: String,
    algo: &'static str,
    space: &'static str,
    goal_turns: &'static str,
    runs: u64,
    solved: usize,
    success_rate: f64,
    iterations: Row4,
    time_s: Summary,
    path_length: Lengths,
    clearance_evals: MeanMedian,
    shortcut_evals: MeanMedian,
    result_certify_evals: Option<MeanMedian>,
    planner_bytes: usize,
    failures: Vec<BenchFailure>,
    thesis: Option<ThesisJson>,
}

fn bench_plan(a: BenchArgs) -> CliResult {
    if !(1..=MAX_RUNS).contains(&a.runs) {
        return Err(err(format!("--runs: {} is outside 1..={MAX_RUNS}", a.runs)));
    }
    let problem = a.problem.problem()?;
    let mut planners = Planners::new();
    let bar = progress_bar(a.runs, "runs", a.json);
    let (mut iters, mut times, mut raw_len, mut short_len) = (vec![], vec![], vec![], vec![]);
    let (mut evals, mut short_evals, mut result_evals) = (vec![], vec![], vec![]);
    let joint = (problem.settings.space == SpaceKind::Joint)
        .then(|| urplan_core::space::JointSpace::new(&problem.loaded.scene));
    let mut failures: Vec<BenchFailure> = vec![];
    let mut bytes = 0;
    for seed in 0..a.runs {
        let r = problem.plan(seed, &mut planners);
        bytes = r.planner_bytes;
        let st = &r.outcome.stats;
        match &r.error {
            None => {
                iters.push(f64::from(st.iterations));
                times.push(r.planning_time_s);
                raw_len.push(f64::from(st.path_length_raw));
                short_len.push(f64::from(st.path_length));
                evals.push(f64::from(st.clearance_evals));
                short_evals.push(f64::from(st.shortcut_evals));
                if let (Some(space), Some(path)) = (&joint, r.path.joints()) {
                    result_evals.push(f64::from(certify_from_scratch(space, path)));
                }
            }
            Some(e) => failures.push(BenchFailure {
                seed,
                status: r.outcome.status.name(),
                why: e.to_string(),
            }),
        }
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let solved = iters.len();
    let it = Summary::or_nan(&iters);
    let t = Summary::or_nan(&times);
    let rl = Summary::or_nan(&raw_len);
    let sl = Summary::or_nan(&short_len);
    let ev = Summary::or_nan(&evals);
    let sev = Summary::or_nan(&short_evals);
    let rev = Summary::or_nan(&result_evals);
    let algo = problem.settings.algorithm;
    let space = problem.settings.space;
    let thesis = thesis_row(&problem.loaded.name, algo);
    let none_solved = (solved == 0).then(|| failures.first()).flatten().map(|f| {
        format!(
            "bench: none of {} runs solved; the first (seed {}) ended {}: {}",
            a.runs, f.seed, f.status, f.why
        )
    });
    if a.json {
        print_json(&BenchReport {
            scene: problem.loaded.name.clone(),
            algo: algorithm_name(algo),
            space: space.name(),
            goal_turns: problem.settings.goal_turns.name(),
            runs: a.runs,
            solved,
            success_rate: solved as f64 / a.runs as f64,
            iterations: Row4::of([it.mean, it.median, it.max, it.min]),
            time_s: t,
            path_length: Lengths {
                raw_median: rl.median,
                shortcut_median: sl.median,
            },
            clearance_evals: MeanMedian::of(&ev),
            shortcut_evals: MeanMedian::of(&sev),
            result_certify_evals: joint.is_some().then(|| MeanMedian::of(&rev)),
            planner_bytes: bytes,
            failures,
            thesis: thesis.map(|(ti, tt)| ThesisJson {
                iterations: Row4::of(ti),
                time_s: Row4::of(tt),
                space: "point3d (end-effector point, Python)",
            }),
        });
    } else {
        let unit = if space == SpaceKind::Joint {
            "rad"
        } else {
            "m"
        };
        println!(
            "scene {}  algo {}  space {}  runs {}  solved {} ({:.1} %)  planner {} bytes",
            problem.loaded.name,
            algorithm_name(algo),
            space.name(),
            a.runs,
            solved,
            100.0 * solved as f64 / a.runs as f64,
            bytes
        );
        println!(
            "{:<22} {:>12} {:>12} {:>12} {:>12} {:>12}",
            "", "mean", "median", "p95", "max", "min"
        );
        println!(
            "{:<22} {:>12.2} {:>12.1} {:>12} {:>12.0} {:>12.0}",
            "iterations (urplan)", it.mean, it.median, "", it.max, it.min
        );
        if let Some((ti, _)) = thesis {
            println!(
                "{:<22} {:>12.2} {:>12.1} {:>12} {:>12.0} {:>12.0}",
                "iterations (thesis)", ti[0], ti[1], "", ti[2], ti[3]
            );
        }
        println!(
            "{:<22} {:>12.4} {:>12.4} {:>12.4} {:>12.4} {:>12.4}",
            "time ms (urplan)",
            t.mean * 1e3,
            t.median * 1e3,
            t.p95 * 1e3,
            t.max * 1e3,
            t.min * 1e3
        );
        if let Some((_, tt)) = thesis {
            println!(
                "{:<22} {:>12.4} {:>12.4} {:>12} {:>12.4} {:>12.4}",
                "time ms (thesis)",
                tt[0] * 1e3,
                tt[1] * 1e3,
                "",
                tt[2] * 1e3,
                tt[3] * 1e3
            );
            println!(
                "(the thesis planned the end-effector point in Python; urplan plans {} space)",
                space.name()
            );
        }
        println!(
            "path length median: raw {:.4} {unit}, shortcut {:.4} {unit}",
            rl.median, sl.median
        );
        println!(
            "clearance evaluations a solved run: mean {:.1}, median {:.1}",
            ev.mean, ev.median
        );
        println!(
            "  after the path was found: mean {:.1}, median {:.1}",
            sev.mean, sev.median
        );
        if joint.is_some() {
            println!(
                "  certifying the result alone (the least a final guard costs): mean {:.1}, median {:.1}",
                rev.mean, rev.median
            );
        }
        for f in failures.iter().take(10) {
            println!("seed {}: {}: {}", f.seed, f.status, f.why);
        }
    }
    match none_solved {
        Some(e) => Err(err(e)),
        None => Ok(()),
    }
}

/// The clearance evaluations that certify `path` from scratch in `space`:
/// every waypoint measured, every edge certified in path order, as the
/// planner's final guard does. The least any guard of the returned path
/// costs, whatever the shortcutting before it (`"result_certify_evals"`).
fn certify_from_scratch<const B: usize>(
    space: &urplan_core::space::JointSpace<'_, B>,
    q: &[Joints],
) -> u32 {
    use urplan_core::space::{Counters, Space};
    let mut c = Counters::default();
    let Some(first) = q.first() else {
        return 0;
    };
    let mut prev = space.check_state(first, &mut c);
    for w in q.windows(2) {
        let next = space.check_state(&w[1], &mut c);
        let _ = space.motion_valid(&w[0], prev, &w[1], next, &mut c);
        prev = next;
    }
    c.clearance_evals
}

/// Median time per call, nanoseconds, over `batches` batches of `per` calls.
fn median_ns(batches: usize, per: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut v: Vec<f64> = (0..batches)
        .map(|b| {
            let t = Instant::now();
            for i in 0..per {
                f(b * per + i);
            }
            t.elapsed().as_secs_f64() * 1e9 / per as f64
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// FK, IK and clearance timings; the clearance calls run in `scene_name`.
fn bench_kinematics(scene_name: &str, json_out: bool) -> CliResult {
    use rand_core::{Rng, SeedableRng};
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(0);
    let lim = UR3.limits.position;
    let configs: Vec<[f32; 6]> = (0..10_000)
        .map(|_| {
            let mut q = [0.0f32; 6];
            for (j, x) in q.iter_mut().enumerate() {
                let u = (rng.next_u32() >> 8) as f32 / 16_777_216.0;
                *x = lim[j][0] + (lim[j][1] - lim[j][0]) * u;
            }
            q
        })
        .collect();
    let poses: Vec<_> = configs.iter().map(|q| forward(&UR3.dh, q)).collect();
    let loaded = load(scene_name)?;
    let scene = loaded.scene;
    let opts = IkOptions::default();
    let fk = median_ns(200, 1000, |i| {
        black_box(forward(&UR3.dh, black_box(&configs[i % configs.len()])));
    });
    let ik = median_ns(200, 1000, |i| {
        let _ = black_box(inverse(
            &UR3.dh,
            &UR3.limits,
            black_box(&poses[i % poses.len()]),
            &opts,
        ));
    });
    let clearance = median_ns(200, 1000, |i| {
        black_box(scene.clearance(black_box(&configs[i % configs.len()])));
    });
    let acc = accuracy(&configs);
    if json_out {
        #[derive(Serialize)]
        struct Kinematics<'a> {
            fk_ns: f64,
            ik_ns: f64,
            clearance_ns: f64,
            fk_orthonormality_error: f64,
            ik_max_error_m: f64,
            ik_max_error_rad: f64,
            ik_solutions_checked: usize,
            scene: &'a str,
            calls: u32,
            statistic: &'static str,
        }
        print_json(&Kinematics {
            fk_ns: fk,
            ik_ns: ik,
            clearance_ns: clearance,
            fk_orthonormality_error: acc.fk_orthonormality,
            ik_max_error_m: acc.ik_m,
            ik_max_error_rad: acc.ik_rad,
            ik_solutions_checked: acc.solutions,
            scene: &loaded.name,
            calls: 200_000,
            statistic: "median over 200 batches of 1000 calls, random configurations",
        });
    } else {
        println!("median time per call (200 batches x 1000 calls, random configurations)");
        println!("  fk          {fk:>9.1} ns   (flange pose)");
        println!("  ik          {ik:>9.1} ns   (all solutions)");
        println!(
            "  clearance   {clearance:>9.1} ns   ({}: whole arm vs boxes, floor, self)",
            loaded.name
        );
        println!("accuracy over {} random configurations", configs.len());
        println!(
            "  fk (largest |R^T R - I| entry, frames 1-6)   {:.2e}",
            acc.fk_orthonormality
        );
        println!(
            "  ik (fk of each of {} solutions)     {:.2e} m  {:.2e} rad",
            acc.solutions, acc.ik_m, acc.ik_rad
        );
    }
    Ok(())
}

/// Largest errors measured over a set of configurations.
struct Accuracy {
    /// Largest |RᵀR − I| entry over every frame core's FK returns.
    fk_orthonormality: f64,
    ik_m: f64,
    ik_rad: f64,
    solutions: usize,
}

/// Rotation angle between two rotation matrices (|Ra − Rb|_F = 2√2 sin(θ/2)).
fn angle_between(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> f64 {
    let fro: f64 = (0..9)
        .map(|k| (a[k / 3][k % 3] - b[k / 3][k % 3]).powi(2))
        .sum::<f64>()
        .sqrt();
    2.0 * (fro / (2.0 * 2f64.sqrt())).min(1.0).asin()
}

/// How far core's f32 FK frames drift from rotations (their orthonormality
/// error), and IK round trips through core's FK. Core's own tests compare
/// the FK against an independent float64 chain; the bench does not keep a
/// second chain.
fn accuracy(configs: &[[f32; 6]]) -> Accuracy {
    let dh = &UR3.dh;
    let mut acc = Accuracy {
        fk_orthonormality: 0.0,
        ik_m: 0.0,
        ik_rad: 0.0,
        solutions: 0,
    };
    let mat = |p: &urplan_core::kinematics::Pose| -> ([f64; 3], [[f64; 3]; 3]) {
        let r = p.rotation.matrix();
        let t = p.translation.vector;
        (
            [t.x.into(), t.y.into(), t.z.into()],
            std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)].into())),
        )
    };
    for q in configs {
        for frame in urplan_core::kinematics::forward_all(dh, q).iter().skip(1) {
            let (_, r) = mat(frame);
            for i in 0..3 {
                for j in 0..3 {
                    let rtr: f64 = (0..3).map(|k| r[k][i] * r[k][j]).sum();
                    let id = if i == j { 1.0 } else { 0.0 };
                    acc.fk_orthonormality = acc.fk_orthonormality.max((rtr - id).abs());
                }
            }
        }
        let target = forward(dh, q);
        let (tp, tr) = mat(&target);
        if let Ok(sols) = inverse(dh, &UR3.limits, &target, &IkOptions::default()) {
            for s in sols.iter() {
                let (sp, sr) = mat(&forward(dh, s));
                let dp = (0..3).map(|k| (sp[k] - tp[k]).powi(2)).sum::<f64>().sqrt();
                acc.ik_m = acc.ik_m.max(dp);
                acc.ik_rad = acc.ik_rad.max(angle_between(&sr, &tr));
                acc.solutions += 1;
            }
        }
    }
    acc
}
