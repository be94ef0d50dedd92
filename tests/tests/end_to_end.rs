//! The whole job across the crates: plan (core) → trajectory (core) →
//! sender (driver) → real pseudo-terminal → simulated control box
//! (host-sim, on the driver's receiver) → independent collision monitor.

use clap::Parser;
use serde_json::Value;
use urplan_host_sim::cli::run::RunArgs;
use urplan_host_sim::cli::{Cli, Command};

/// `urplan run` without printing: its JSON report, and whether it succeeded.
fn execute(a: &RunArgs) -> (Option<serde_json::Map<String, Value>>, Result<(), String>) {
    match urplan_host_sim::cli::run::execute(a) {
        Ok(run) => {
            let json = serde_json::to_value(&run.report).expect("a JSON report");
            let Value::Object(map) = json else {
                panic!("the report is an object")
            };
            (Some(map), run.result().map_err(|e| e.to_string()))
        }
        Err(e) => (None, Err(e.to_string())),
    }
}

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

/// What every run must show whatever happened on the line: nothing
/// executed out of order, changed, unsafe or off the plan.
fn assert_executed_safely(report: &serde_json::Map<String, Value>) {
    for (path, what) in [
        (["link", "out_of_order_executed"], "executed out of order"),
        (["link", "mismatched"], "mismatched"),
        (["monitor", "unsafe_steps"], "unsafe steps"),
        (["monitor", "deviating_setpoints"], "deviating setpoints"),
    ] {
        assert_eq!(field(report, &path).as_u64(), Some(0), "{what}: {report:?}");
    }
}

#[test]
fn a_line_with_realistic_byte_faults_completes_every_run() {
    // 0.1 % of bytes dropped and 0.05 % corrupted, each way, on the default
    // line for the rate: every scene, several seeds, both rates complete,
    // without the box holding mid-motion.
    for scene in ["exp1", "exp2", "exp3"] {
        for seed in ["1", "2", "3"] {
            for rate in ["125", "500"] {
                let (report, result) = execute(&args(&[
                    "--scene",
                    scene,
                    "--seed",
                    seed,
                    "--rate",
                    rate,
                    "--fault-drop",
                    "0.001",
                    "--fault-corrupt",
                    "0.0005",
                ]));
                let report = report.expect("a report");
                assert_executed_safely(&report);
                assert!(
                    result.is_ok(),
                    "{scene} seed {seed} at {rate} Hz: {result:?}"
                );
                assert_eq!(field(&report, &["link", "outcome"]), "completed");
                assert_eq!(field(&report, &["link", "holds"]).as_u64(), Some(0));
                let rejected = field(&report, &["link", "rejected_crc"]).as_u64().unwrap()
                    + field(&report, &["link", "rejected_other"])
                        .as_u64()
                        .unwrap();
                assert!(rejected > 0, "{scene} seed {seed}: the faults hit frames");
            }
        }
    }
}

#[test]
fn ten_thousand_setpoints_through_the_pty_complete_at_realistic_fault_rates() {
    use urplan_host_sim::cli::link::{LinkTestArgs, run_link_test};
    use urplan_host_sim::link::LinkOutcome;
    for seed in [1u64, 2, 3] {
        let a = match Cli::try_parse_from([
            "urplan",
            "link-test",
            "--setpoints",
            "10000",
            "--rate",
            "500",
            "--fault-drop",
            "0.001",
            "--fault-corrupt",
            "0.0005",
            "--seed",
            &seed.to_string(),
        ])
        .expect("arguments")
        .command
        {
            Command::LinkTest(a) => a,
            other => panic!("{other:?}"),
        };
        let a: LinkTestArgs = a;
        let (r, baud) = run_link_test(&a, None).expect("the link test runs");
        assert_eq!(r.outcome, LinkOutcome::Completed, "seed {seed}: {r:?}");
        assert_eq!(r.executed, 10_000);
        assert_eq!((r.out_of_order_executed, r.mismatched), (0, 0));
        assert_eq!(r.holds, 0, "seed {seed} at {baud} baud: {r:?}");
        assert!(r.rejected_crc + r.rejected_other > 0);
    }
}

#[test]
fn a_line_with_extreme_byte_faults_ends_in_a_controlled_stop() {
    // 5 % of bytes dropped and 1 % corrupted lose about 9 frames in 10: at
    // 115 200 baud the stream cannot keep the box fed, and the box must stop
    // under control (its watchdog), having executed only what was sent.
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
        assert_executed_safely(&report);
        let outcome = field(&report, &["link", "outcome"]).as_str().unwrap();
        assert!(
            outcome.starts_with("controlled stop: watchdog"),
            "seed {seed}: {outcome}"
        );
        assert!(result.is_err(), "an incomplete run fails");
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
