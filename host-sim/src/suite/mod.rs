//! The MotionBenchMaker-style suite: the seven families at UR3 scale
//! ([`families`]), written as scene files with `start_q` and `goal_q`
//! (`urplan suite generate`), and planned per family ([`bench`](mod@bench),
//! `urplan bench suite`).
//!
//! Problem `i` of family `f` depends only on `(seed, f, i)`: its own random
//! stream, so `--per-family 10` writes the first 10 problems of
//! `--per-family 100`, and the same seed always writes the same files.
//!
//! A problem is kept only if (checked on the file as written, read back by
//! the one scene parser):
//! - start and goal are valid with the scene's margin, as the planner tests
//!   them: clearance (margin subtracted) ≥ `MOTION_EPS` (0.1 mm);
//! - the straight joint motion between them is NOT valid by the one
//!   certifier (`Space::motion_valid`), so no problem is trivial;
//! - the goal is in the obstacle's pocket: the goal configuration's flange
//!   point (FK in the world) lies inside the family's pocket box (between
//!   the two shelf boards and the side walls, inside the bin's walls, inside
//!   the cage, under the table top within its footprint, or up to 0.25 m
//!   above the table top within its footprint), expressed in the family's
//!   local frame.
//!
//! Whether urplan solves a problem plays no part.

pub mod bench;
pub mod families;

use core::fmt;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};
use urplan_core::collision::world_frames;
use urplan_core::kinematics::{Joints, UR3, pose_from_parts};
use urplan_core::space::{Counters, JointSpace, MOTION_EPS, Space};

use crate::scene_file::{self, LoadedScene, SceneError};
use families::{BASE, FAMILIES, Member, Rng, member};

/// Margin of every suite scene, metres.
pub const MARGIN: f64 = 0.01;

/// Attempts per problem before generation gives up (an error, never a silent gap).
const ATTEMPTS: usize = 2000;

/// Why suite problems could not be made or read.
#[derive(Debug)]
#[non_exhaustive]
pub enum SuiteError {
    /// No attempt passed the filters: the problem and how often each filter refused.
    GaveUp {
        /// `FAMILY_NNN`.
        name: String,
        /// Refusals by reason.
        why: std::collections::BTreeMap<&'static str, usize>,
    },
    /// A scene as written did not read back.
    Scene(SceneError),
    /// A file or directory could not be written or read.
    Io {
        /// The path.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// A directory without `FAMILY/*.json` problem files.
    NoProblems {
        /// The directory.
        dir: PathBuf,
    },
    /// A family name that is not one of [`FAMILIES`].
    UnknownFamily {
        /// The name given.
        name: String,
    },
}

impl fmt::Display for SuiteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SuiteError::GaveUp { name, why } => write!(
                f,
                "{name}: no problem passed the filters in {ATTEMPTS} attempts ({why:?})"
            ),
            SuiteError::Scene(e) => write!(f, "{e}"),
            SuiteError::Io { path, error } => write!(f, "{}: {error}", path.display()),
            SuiteError::NoProblems { dir } => {
                write!(f, "--dir {}: no FAMILY/*.json problem files", dir.display())
            }
            SuiteError::UnknownFamily { name } => {
                write!(f, "--family {name}: not one of {}", FAMILIES.join(", "))
            }
        }
    }
}

impl std::error::Error for SuiteError {}

/// One problem: the file's JSON text and its name.
pub struct Generated {
    /// `FAMILY_NNN`.
    pub name: String,
    /// The scene file, pretty-printed JSON.
    pub text: String,
    /// Attempts it took.
    pub attempts: usize,
}

fn scene_json(
    name: &str,
    family: &str,
    m: &Member,
    start: &Joints,
    goal: &Joints,
    seed: u64,
) -> Value {
    let q = |j: &Joints| j.map(|x| ((x as f64) * 1e6).round() / 1e6);
    json!({
        "name": name,
        "description": format!("MotionBenchMaker family {family} at UR3 scale (urplan suite generate, seed {seed})"),
        "robot_base": BASE,
        "margin": MARGIN,
        "boxes": m.boxes,
        "capsules": m.capsules,
        "start_q": q(start),
        "goal_q": q(goal),
        "goal_position": m.grasp_position,
        "goal_rotation": m.grasp_rotation.map(|r| r.map(|x| (x * 1e7).round() / 1e7)),
        "notes": {
            "family": family,
            "grasp_position": m.grasp_position,
            "pocket_local_min": m.pocket.min,
            "pocket_local_max": m.pocket.max,
            "pocket_origin": m.pocket.origin,
            "pocket_yaw": m.pocket.yaw,
        },
    })
}

/// The scene of a member, for the checks (start and goal placeholders).
fn load_member(m: &Member) -> Result<LoadedScene, SceneError> {
    let v = scene_json("m", "m", m, &[0.0; 6], &[0.0; 6], 0);
    scene_file::parse(&v.to_string(), "m")
}

/// A collision-free IK solution of the member's grasp pose, chosen at random.
fn grasp(m: &Member, scene: &LoadedScene, rng: &mut Rng) -> Option<Joints> {
    let rot = m.grasp_rotation.map(|r| r.map(|x| x as f32));
    let world = pose_from_parts(m.grasp_position.map(|x| x as f32), rot);
    let space = JointSpace::new(&scene.scene);
    let near = [0.0, -1.57, 0.0, -1.57, 0.0, 0.0];
    let sols = space.goal_configurations(&world, &near).ok()?;
    Some(sols[rng.below(sols.len())])
}

/// The filters of the module docs, on a scene as read back from its file.
pub fn keep(loaded: &LoadedScene, pocket: &families::Pocket) -> Result<(), &'static str> {
    let s = &loaded.scene;
    let goal = loaded.goal_q.ok_or("no goal_q")?;
    let (cs, cg) = (
        s.clearance(&loaded.start_q).distance,
        s.clearance(&goal).distance,
    );
    // The planner's own test of a start or goal: clearance (margin
    // included) of at least MOTION_EPS, where a certified motion can begin.
    if cs < MOTION_EPS {
        return Err("start invalid");
    }
    if cg < MOTION_EPS {
        return Err("goal invalid");
    }
    let space = JointSpace::new(s);
    if space.motion_valid(&loaded.start_q, cs, &goal, cg, &mut Counters::default()) {
        return Err("trivial: the straight joint motion is valid");
    }
    let p = world_frames(&UR3.dh, s.base(), &goal)[6].origin.to_array();
    if !pocket.contains(p.map(f64::from)) {
        return Err("goal not in the pocket");
    }
    Ok(())
}

/// Problem `index` of `family` for `seed`.
pub fn generate(family: usize, index: usize, seed: u64) -> Result<Generated, SuiteError> {
    let fam = FAMILIES[family];
    let mut rng =
        Rng::new(seed.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ ((family as u64) << 40) ^ index as u64);
    let name = format!("{fam}_{index:03}");
    let mut why: std::collections::BTreeMap<&'static str, usize> = Default::default();
    for attempt in 1..=ATTEMPTS {
        let a = member(family, &mut rng);
        let b = member(family, &mut rng);
        let (Ok(sa), Ok(sb)) = (load_member(&a), load_member(&b)) else {
            *why.entry("scene refused").or_default() += 1;
            continue;
        };
        let Some(goal) = grasp(&a, &sa, &mut rng) else {
            *why.entry("no valid IK solution of the grasp").or_default() += 1;
            continue;
        };
        // The start: the grasp configuration of another member of the family.
        let Some(start) = grasp(&b, &sb, &mut rng) else {
            *why.entry("no valid IK solution of the other member's grasp")
                .or_default() += 1;
            continue;
        };
        let v = scene_json(&name, fam, &a, &start, &goal, seed);
        // A `Value` of numbers and strings always prints.
        let text = serde_json::to_string_pretty(&v).unwrap_or_default();
        let loaded = scene_file::parse(&text, &name).map_err(SuiteError::Scene)?;
        match keep(&loaded, &a.pocket) {
            Ok(()) => {
                return Ok(Generated {
                    name,
                    text,
                    attempts: attempt,
                });
            }
            Err(e) => *why.entry(e).or_default() += 1,
        }
    }
    Err(SuiteError::GaveUp { name, why })
}

/// Writes `per_family` problems of every family under `out`; returns how many.
pub fn write_suite(out: &Path, per_family: usize, seed: u64) -> Result<usize, SuiteError> {
    let mut n = 0;
    for (f, fam) in FAMILIES.iter().enumerate() {
        let dir = out.join(fam);
        std::fs::create_dir_all(&dir).map_err(|error| SuiteError::Io {
            path: dir.clone(),
            error,
        })?;
        for i in 0..per_family {
            let g = generate(f, i, seed)?;
            let path = dir.join(format!("{}.json", g.name));
            std::fs::write(&path, g.text + "\n").map_err(|error| SuiteError::Io {
                path: path.clone(),
                error,
            })?;
            n += 1;
        }
    }
    Ok(n)
}

/// The pocket of a suite file, from its `notes` (for the tests and the bench).
pub fn pocket_of(loaded: &LoadedScene) -> Option<families::Pocket> {
    let n = loaded.notes.as_ref()?;
    let v3 = |k: &str| -> Option<[f64; 3]> {
        let a = n.get(k)?.as_array()?;
        Some([
            a.first()?.as_f64()?,
            a.get(1)?.as_f64()?,
            a.get(2)?.as_f64()?,
        ])
    };
    Some(families::Pocket {
        origin: v3("pocket_origin")?,
        yaw: n.get("pocket_yaw")?.as_f64()?,
        min: v3("pocket_local_min")?,
        max: v3("pocket_local_max")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn committed() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("data/suite")
    }

    /// Every committed problem passes the filters again (valid start and
    /// goal, straight motion not valid, goal flange in the pocket), and is
    /// byte for byte what `generate` writes for seed 1: generation is
    /// deterministic, across runs and builds.
    #[test]
    fn committed_problems_are_valid_non_trivial_and_regenerate_identically() {
        let mut n = 0;
        for (f, fam) in FAMILIES.iter().enumerate() {
            for i in 0..10 {
                let path = committed().join(fam).join(format!("{fam}_{i:03}.json"));
                let text = std::fs::read_to_string(&path).unwrap();
                let loaded = scene_file::parse(&text, "x").unwrap();
                let pocket = pocket_of(&loaded).unwrap();
                assert_eq!(keep(&loaded, &pocket), Ok(()), "{}", path.display());
                let again = generate(f, i, 1).unwrap();
                assert_eq!(
                    again.text + "\n",
                    text,
                    "{} regenerated differently",
                    path.display()
                );
                n += 1;
            }
        }
        assert_eq!(n, 70);
        // Another seed gives other problems.
        assert_ne!(
            generate(0, 0, 2).unwrap().text,
            generate(0, 0, 1).unwrap().text
        );
    }

    #[test]
    fn the_filters_refuse_trivial_and_out_of_pocket_problems() {
        let path = committed().join("box/box_000.json");
        let loaded = scene_file::load(path.to_str().unwrap()).unwrap();
        let pocket = pocket_of(&loaded).unwrap();
        // Start = goal: the straight motion is valid, so it is trivial.
        let mut same = loaded.clone();
        same.start_q = loaded.goal_q.unwrap();
        assert_eq!(
            keep(&same, &pocket),
            Err("trivial: the straight joint motion is valid")
        );
        // A pocket moved 1 m away no longer holds the goal.
        let mut far = pocket;
        far.origin[0] += 1.0;
        assert_eq!(keep(&loaded, &far), Err("goal not in the pocket"));
    }
}

#[cfg(test)]
mod plan_tests {
    use super::bench::{SuiteSettings, SuiteStart, problem};
    use super::*;
    use crate::problem::{Planners, SceneGoal};

    /// Plans every committed problem (member start, pose goal) and re-checks
    /// each solved path densely with the scene's clearance (every 2 mrad of
    /// the largest joint step), not with the planner's certifier; the path
    /// ends at one of the goals it was given and starts at the start.
    #[test]
    fn committed_plans_pass_a_dense_check() {
        let mut planners = Planners::new();
        let settings = SuiteSettings {
            start: SuiteStart::Member,
            goal: SceneGoal::Pose,
            ..SuiteSettings::default()
        };
        let mut solved = 0;
        for fam in FAMILIES {
            for i in 0..10 {
                let path = Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("data/suite")
                    .join(fam)
                    .join(format!("{fam}_{i:03}.json"));
                let loaded = scene_file::load(path.to_str().unwrap()).unwrap();
                let p = problem(&loaded, &settings).unwrap();
                let g = p.goal_set().unwrap();
                assert_eq!(g.all()[0], loaded.goal_q.unwrap());
                let r = p.plan(0, &mut planners);
                let Ok(path) = r.joint_path() else { continue };
                solved += 1;
                assert_eq!(path[0], loaded.start_q);
                assert!(g.contains(path.last().unwrap()));
                for w in path.windows(2) {
                    let (a, b) = (w[0], w[1]);
                    let len = (0..6).map(|k| (b[k] - a[k]).abs()).fold(0.0f32, f32::max);
                    let n = (len / 0.002).ceil().max(1.0) as usize;
                    for k in 0..=n {
                        let s = k as f32 / n as f32;
                        let q: Joints = [0, 1, 2, 3, 4, 5].map(|j| a[j] + (b[j] - a[j]) * s);
                        let c = loaded.scene.clearance(&q).distance;
                        assert!(c >= 0.0, "{fam}_{i:03}: {q:?} has clearance {c}");
                    }
                }
            }
        }
        // Most are solved (the bench reports the rates); a dense check of none would prove nothing.
        assert!(solved >= 50, "only {solved}/70 solved");
    }
}
