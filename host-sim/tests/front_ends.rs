//! One problem, one pipeline: a suite problem's pose goal planned through
//! `urplan plan`, `urplan run` and `urplan bench suite` reaches the same
//! goal set and, for the same seed, the same path (Python joins in
//! `python/tests/test_urplan.py`). The problem is one whose path ends at a
//! turned goal, so the goal sets' later stages are compared too.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn json(args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_urplan"))
        .args(args)
        .output()
        .expect("the urplan binary runs");
    assert!(
        out.status.success(),
        "urplan {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

#[test]
fn plan_run_and_the_suite_bench_reach_the_same_goal_set_and_path() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/suite/cage/cage_000.json");
    let f = file.to_str().unwrap();
    let plan = json(&[
        "plan", "--scene", f, "--goal", "pose", "--seed", "0", "--json",
    ]);
    let run = json(&[
        "run", "--scene", f, "--goal", "pose", "--seed", "0", "--json",
    ]);
    // The suite bench on a directory holding this problem alone, from its own start.
    let dir = std::env::temp_dir().join(format!("urplan-front-ends-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("cage")).unwrap();
    std::fs::copy(&file, dir.join("cage/cage_000.json")).unwrap();
    let d = dir.to_str().unwrap();
    let bench = json(&[
        "bench", "suite", "--dir", d, "--start", "member", "--paths", "--json",
    ]);
    std::fs::remove_dir_all(&dir).ok();
    let suite = &bench["paths"][0];
    assert_eq!(suite["problem"], "cage_000");
    assert_eq!(suite["seed"], 0);

    let goals = &plan["goal_set"];
    let path = &plan["path"];
    assert_eq!(plan["status"], "Solved");
    assert_eq!(&run["plan"]["goal_set"], goals);
    assert_eq!(&run["plan"]["path"], path);
    assert_eq!(&suite["goal_set"], goals);
    assert_eq!(&suite["path"], path);
    assert_eq!(run["plan"]["iterations"], plan["iterations"]);
    assert_eq!(suite["iterations"], plan["iterations"]);

    // The goal set: the problem's goal_q first, and a later stage of turns,
    // one of which this path ends at (the first stage ran out of samples).
    let loaded: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let first = goals["first_stage"].as_u64().unwrap() as usize;
    let all = goals["goals"].as_array().unwrap();
    let q = |v: &Value| -> Vec<f32> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap() as f32)
            .collect()
    };
    assert_eq!(q(&all[0]), q(&loaded["goal_q"]));
    assert!(all.len() > first, "no later stage: {goals}");
    let end = path.as_array().unwrap().last().unwrap();
    let at = all
        .iter()
        .position(|g| g == end)
        .expect("the path ends at a goal");
    assert!(
        at >= first,
        "ends at goal {at}, in the first stage of {first}"
    );
    assert!(plan["iterations"].as_u64().unwrap() > 20_000);
    // With the turns off the same problem plans to the first stage alone.
    let off = json(&[
        "plan",
        "--scene",
        f,
        "--goal",
        "pose",
        "--seed",
        "0",
        "--goal-turns",
        "off",
        "--json",
    ]);
    assert_eq!(
        off["goal_set"]["goals"].as_array().unwrap()[..],
        all[..first]
    );
}
