//! The whole job across the crates: plan (core) → trajectory (core) →
//! sender (driver) → real pseudo-terminal → simulated control box
//! (host-sim, on the driver's receiver) → independent collision monitor.

use clap::Parser;
use serde_json::Value;
use urplan_host_sim::cli::{Cli, Command};
use urplan_host_sim::run::{RunArgs, execute};

fn args(extra: &[&str]) -> RunArgs {
    let mut argv = vec!["urplan", "run"];
    argv.extend_from_slice(extra);
    match Cli::try_parse_from(argv).expect("arguments").command {
        Command::Run(a) => a,
        other => panic!("{other:?}"),
    }
}

fn field<'a>(v: &'a serde_json::Map<String, Value>, path: &[&str]) -> &'a Value {
    let mut x = v.get(path[0]).unwrap_or_else(|| panic!("no {}", path[0]));
    for p in &path[1..] {
        x = x.get(*p).unwrap_or_else(|| panic!("no {p}"));
    }
    x
}

#[test]
fn every_scene_runs_to_the_goal_collision_free() {
    for scene in ["exp1", "exp2", "exp3"] {
        for rate in ["125", "500"] {
            let (report, result) = execute(&args(&[
                "--scene", scene, "--rate", rate, "--baud", "0", "--seed", "3",
            ]));
            let report = report.expect("a report");
            assert!(
                result.is_ok(),
                "{scene} at {rate} Hz: {result:?} {report:?}"
            );
            assert_eq!(field(&report, &["link", "outcome"]), "completed");
            let sent = field(&report, &["trajectory", "setpoints"])
                .as_u64()
                .unwrap();
            assert_eq!(field(&report, &["link", "executed"]).as_u64(), Some(sent));
            assert!(
                field(&report, &["monitor", "min_clearance_m"])
                    .as_f64()
                    .unwrap()
                    >= 0.0
            );
            assert_eq!(
                field(&report, &["monitor", "unsafe_steps"]).as_u64(),
                Some(0)
            );
            // The box ends exactly where the plan ends (µrad quantisation).
            let last = field(&report, &["plan", "path"])
                .as_array()
                .unwrap()
                .last()
                .unwrap()
                .clone();
            let fin = field(&report, &["monitor", "final_q"]).clone();
            for (a, b) in last.as_array().unwrap().iter().zip(fin.as_array().unwrap()) {
                assert!((a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-6);
            }
        }
    }
}

#[test]
fn a_lossy_line_ends_completed_or_in_a_controlled_stop() {
    for seed in ["1", "2", "3"] {
        let (report, result) = execute(&args(&[
            "--scene",
            "exp1",
            "--seed",
            seed,
            "--baud",
            "115200",
            "--fault-drop",
            "0.05",
            "--fault-corrupt",
            "0.01",
        ]));
        let report = report.expect("a report");
        let outcome = field(&report, &["link", "outcome"])
            .as_str()
            .unwrap()
            .to_string();
        // Whatever happened on the line, nothing unsafe or out of order was executed.
        assert_eq!(
            field(&report, &["link", "out_of_order_executed"]).as_u64(),
            Some(0),
            "{report:?}"
        );
        assert_eq!(field(&report, &["link", "mismatched"]).as_u64(), Some(0));
        assert_eq!(
            field(&report, &["monitor", "unsafe_steps"]).as_u64(),
            Some(0)
        );
        assert_eq!(
            field(&report, &["monitor", "deviating_setpoints"]).as_u64(),
            Some(0)
        );
        assert!(
            outcome == "completed" || outcome.starts_with("controlled stop"),
            "seed {seed}: {outcome}"
        );
        assert_eq!(result.is_ok(), outcome == "completed", "{result:?}");
    }
}

#[test]
fn an_unreachable_goal_is_reported_not_streamed() {
    let (report, result) = execute(&args(&["--goal-position", "2", "0", "0.5"]));
    let report = report.expect("a report");
    assert!(result.is_err());
    assert_eq!(field(&report, &["plan", "status"]), "InvalidGoal");
    assert!(report.get("link").is_none());
}
