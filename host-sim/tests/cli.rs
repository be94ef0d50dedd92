//! The `urplan` binary as a user meets it: exit codes, one-line errors that
//! name the bad joint, axis or option, and reports that say what happened.

use serde_json::Value;
use std::process::{Command, Output};

fn urplan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_urplan"))
        .args(args)
        .output()
        .expect("the urplan binary runs")
}

/// Runs `urplan`, expects failure, returns its one-line error.
fn fails(args: &[&str]) -> String {
    let out = urplan(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "urplan {args:?} should fail; stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "one line of error, got {stderr:?}");
    let line = lines[0].to_string();
    assert!(line.starts_with("urplan: "), "{line}");
    for debug in ["{", "Contact", "Some(", "None"] {
        assert!(!line.contains(debug), "Rust debug output in {line:?}");
    }
    line
}

/// Runs `urplan ... --json`, expects success, returns the object.
fn json_ok(args: &[&str]) -> Value {
    let out = urplan(args);
    assert!(
        out.status.success(),
        "urplan {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

#[test]
fn joint_angles_outside_the_limits_are_refused_naming_the_joint() {
    let e = fails(&["fk", "1e9", "0", "0", "0", "0", "0"]);
    assert!(e.contains("joint 1") && e.contains("1e9"), "{e}");
    let e = fails(&["fk", "1e10", "0", "0", "0", "0", "0"]);
    assert!(e.contains("joint 1"), "{e}");
    // The elbow's range is ±π.
    let e = fails(&["fk", "0", "0", "4", "0", "0", "0"]);
    assert!(e.contains("joint 3") && e.contains("3.1416"), "{e}");
    let e = fails(&["fk", "--deg", "0", "0", "0", "0", "400", "0"]);
    assert!(e.contains("joint 5") && e.contains("deg"), "{e}");
    let e = fails(&[
        "ik",
        "--position",
        "0.4",
        "-0.1",
        "0.1",
        "--rotation",
        "0",
        "0",
        "1",
        "0",
        "1",
        "0",
        "-1",
        "0",
        "0",
        "--near",
        "0",
        "0",
        "0",
        "0",
        "0",
        "7",
    ]);
    assert!(e.contains("--near") && e.contains("joint 6"), "{e}");
    let e = fails(&["clearance", "0", "1e30", "0", "0", "0", "0"]);
    assert!(e.contains("joint 2"), "{e}");
    let e = fails(&["plan", "--goal-joints", "0", "0", "0", "0", "1e300", "0"]);
    assert!(e.contains("--goal-joints") && e.contains("joint 5"), "{e}");
    // Within the limits still works.
    let v = json_ok(&["fk", "6.28", "0", "-3.14", "0", "0", "0", "--json"]);
    assert!(v["position"][0].is_number());
}

#[test]
fn values_beyond_f32_name_their_field() {
    let e = fails(&["plan", "--goal-position", "0.4", "-0.1", "1e308"]);
    assert!(e.contains("--goal-position: z"), "{e}");
    let e = fails(&["plan", "--goal-position", "1e39", "-0.1", "0.3"]);
    assert!(e.contains("--goal-position: x"), "{e}");
    let e = fails(&["model", "--tool", "0.1", "1e39"]);
    assert!(e.contains("RADIUS"), "{e}");
}

#[test]
fn negative_numbers_are_values_not_options() {
    // Parsed as a tool length and refused for being negative, not rejected
    // by the argument parser as an unknown option `-1`.
    let e = fails(&["model", "--tool", "-1", "0.1"]);
    assert!(e.contains("--tool: LENGTH -1"), "{e}");
    let v = json_ok(&[
        "clearance",
        "--tool",
        "0.05",
        "0.02",
        "0.61",
        "-0.146",
        "-1.27",
        "2.99",
        "-1.57",
        "0",
        "--json",
    ]);
    assert!(v["clearance"].is_number());
}

#[test]
fn every_subcommand_defaults_to_the_same_scene() {
    let v = json_ok(&[
        "clearance",
        "0",
        "-1.5708",
        "0",
        "-1.5708",
        "0",
        "0",
        "--json",
    ]);
    let with = json_ok(&[
        "clearance",
        "--scene",
        "exp1",
        "0",
        "-1.5708",
        "0",
        "-1.5708",
        "0",
        "0",
        "--json",
    ]);
    assert_eq!(v, with);
    let plan = json_ok(&["plan", "--json"]);
    let plan1 = json_ok(&["plan", "--scene", "exp1", "--json"]);
    assert_eq!(plan["path"], plan1["path"]);
}

#[test]
fn bench_kinematics_uses_the_scene_it_is_given() {
    // It used to time clearance in exp1 whatever --scene said; a scene it
    // cannot load must now be an error, before any timing.
    let e = fails(&["bench", "kinematics", "--scene", "no-such-scene"]);
    assert!(e.contains("no-such-scene"), "{e}");
}

#[test]
fn run_help_offers_only_what_run_accepts() {
    let out = urplan(&["run", "--help"]);
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(!help.contains("--space"), "{help}");
    assert!(!help.contains("point3d"), "{help}");
    let out = urplan(&["plan", "--help"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("point3d"));
    // And the option is gone, not merely hidden.
    let out = urplan(&["run", "--space", "point3d"]);
    assert_eq!(out.status.code(), Some(2), "clap usage error");
}

#[test]
fn unsolved_plans_say_why_in_words() {
    let e = fails(&["plan", "--max-iterations", "1", "--step", "0.0001"]);
    assert!(
        e.contains("IterationLimit: no path within 1 samples"),
        "{e}"
    );
    assert!(!e.contains("IterationLimit: IterationLimit"), "{e}");
    // A goal point inside a box, in the point space: no Debug struct.
    let e = fails(&[
        "plan",
        "--space",
        "point3d",
        "--goal-position",
        "0.5",
        "-0.6",
        "-1",
    ]);
    assert!(e.contains("InvalidGoal"), "{e}");
}

#[test]
fn a_bench_where_every_run_fails_says_why_and_fails() {
    let e = fails(&[
        "bench",
        "--runs",
        "3",
        "--max-iterations",
        "1",
        "--step",
        "0.0001",
    ]);
    assert!(
        e.contains("none of 3 runs solved") && e.contains("seed 0") && e.contains("no path"),
        "{e}"
    );
    let out = urplan(&[
        "bench",
        "--runs",
        "3",
        "--max-iterations",
        "1",
        "--step",
        "0.0001",
        "--json",
    ]);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["solved"], 0);
    assert!(
        v["failures"][0]["why"]
            .as_str()
            .unwrap()
            .contains("no path")
    );
    // Progress bars only on a terminal: none here.
    assert!(
        !String::from_utf8_lossy(&out.stderr).contains("runs,"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn run_and_setpoint_counts_are_capped() {
    let e = fails(&["bench", "--runs", "100001"]);
    assert!(e.contains("--runs") && e.contains("100000"), "{e}");
    let e = fails(&["link-test", "--setpoints", "1000001"]);
    assert!(e.contains("--setpoints") && e.contains("1000000"), "{e}");
    let out = urplan(&["bench", "--help"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("100 000"));
    let out = urplan(&["link-test", "--help"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("1 000 000"));
}

#[test]
fn link_test_fails_unless_the_stream_completes() {
    let e = fails(&["link-test", "--setpoints", "100", "--fault-drop", "1.0"]);
    assert!(
        e.contains("did not complete") && e.contains("0 of 100"),
        "{e}"
    );
    assert!(!e.contains("LinkLost"), "words, not a variant name: {e}");
    let v = json_ok(&["link-test", "--setpoints", "200", "--json"]);
    assert_eq!(v["outcome"], "completed");
}

#[test]
fn link_test_pace_counts_a_single_setpoint() {
    let v = json_ok(&["link-test", "--setpoints", "1", "--json"]);
    assert_eq!(v["outcome"], "completed");
    assert_eq!(v["pace"], 1.0, "{v}");
    assert_eq!(v["executed_duration_s"], 0.008, "{v}");
}

#[test]
fn run_at_500_hz_keeps_the_control_rate_on_the_default_line() {
    let v = json_ok(&["run", "--rate", "500", "--json"]);
    let link = &v["link"];
    assert_eq!(link["outcome"], "completed");
    assert_eq!(link["holds"], 0, "{link}");
    let planned = v["trajectory"]["duration_s"].as_f64().unwrap();
    let executed = link["executed_duration_s"].as_f64().unwrap();
    // One period per setpoint: the executed span is the trajectory's, to a period.
    assert!(
        (executed - planned).abs() <= 0.004,
        "executed {executed} s for a {planned} s trajectory"
    );
    let baud = link["baud"].as_u64().unwrap();
    let load = v["line_load"].as_f64().unwrap();
    assert!(load <= 0.8, "default baud {baud} loaded to {load}");
    // 125 Hz keeps the classic 115 200 baud.
    let v = json_ok(&["run", "--json"]);
    assert_eq!(v["link"]["baud"], 115_200);
    assert_eq!(v["link"]["holds"], 0);
}

#[test]
fn run_refuses_a_line_too_slow_for_the_rate_before_streaming() {
    let e = fails(&["run", "--rate", "500", "--baud", "115200"]);
    assert!(
        e.contains("--baud 115200 is too slow for 500 Hz") && e.contains(" % of the line"),
        "{e}"
    );
    let out = urplan(&["run", "--rate", "500", "--baud", "115200", "--json"]);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v.get("link").is_none(), "nothing streamed: {v}");
    assert!(v["line_load"].as_f64().unwrap() > 1.0);
}

#[test]
fn run_text_report_shows_holds_and_executed_duration() {
    let out = urplan(&["run"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("0 holds"), "{text}");
    assert!(
        text.contains("s from the first executed setpoint"),
        "{text}"
    );
}

#[test]
fn bench_reports_the_clearance_evaluations_of_its_runs() {
    // Seeds 0..3 of exp3: the bench's mean and median are those of the
    // three plans' own counts.
    let b = json_ok(&["bench", "--scene", "exp3", "--runs", "3", "--json"]);
    assert_eq!(b["solved"], 3, "{b}");
    let mut counts: Vec<f64> = (0..3)
        .map(|seed| {
            let p = json_ok(&[
                "plan",
                "--scene",
                "exp3",
                "--seed",
                &seed.to_string(),
                "--json",
            ]);
            p["clearance_evals"]
                .as_f64()
                .expect("plan reports clearance_evals")
        })
        .collect();
    counts.sort_by(f64::total_cmp);
    let mean = counts.iter().sum::<f64>() / 3.0;
    assert_eq!(
        b["clearance_evals"]["median"].as_f64(),
        Some(counts[1]),
        "{b}"
    );
    let m = b["clearance_evals"]["mean"].as_f64().unwrap();
    assert!((m - mean).abs() < 1e-9, "{m} vs {mean}");
    assert!(counts[0] > 0.0);
}

#[test]
fn bench_reports_what_certifying_the_result_alone_costs() {
    // exp3's result is the straight start-goal edge, which the greedy pass
    // probes at its midpoint (one query), certifies first and keeps: its
    // shortcutting costs what certifying the result from scratch does, plus
    // that probe. exp1's shortcutting also certifies the jumps and corners
    // it tries and drops.
    let b = json_ok(&["bench", "--scene", "exp3", "--runs", "3", "--json"]);
    let r = b["result_certify_evals"]["mean"]
        .as_f64()
        .expect("exp3 result_certify_evals");
    assert!(r > 2.0, "{b}");
    assert_eq!(b["shortcut_evals"]["mean"].as_f64(), Some(r + 1.0), "{b}");
    let b = json_ok(&["bench", "--scene", "exp1", "--runs", "3", "--json"]);
    let r = b["result_certify_evals"]["mean"]
        .as_f64()
        .expect("exp1 result_certify_evals");
    let s = b["shortcut_evals"]["mean"].as_f64().unwrap();
    assert!(r > 2.0 && r < s, "{b}");
    // Point spaces have no joint-space certificate to count.
    let b = json_ok(&[
        "bench", "--scene", "exp3", "--space", "point3d", "--runs", "2", "--json",
    ]);
    assert!(b["result_certify_evals"].is_null(), "{b}");
}
