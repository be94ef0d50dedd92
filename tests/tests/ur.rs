//! `urplan ur` end to end over real TCP on 127.0.0.1 with ephemeral ports:
//! `ur run` against `ur sim` (threads in this process), and the faults
//! the issue lists: the PC falls silent, a setpoint too fast, a bad RTDE
//! peer, the robot's program disconnecting.

use clap::Parser;
use serde_json::{Map, Value};
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::PathBuf;
use std::thread;
use std::time::{Duration, Instant};
use urplan_core::kinematics::{Joints, UR3};
use urplan_core::scenes;
use urplan_driver::ur::{ControlMode, Emit, ReverseMsg, ServoStreamer, StreamerConfig};
use urplan_host_sim::cli::args::ProblemArgs;
use urplan_host_sim::cli::ur::{UrCommand, UrRunArgs};
use urplan_host_sim::cli::{Cli, Command};
use urplan_host_sim::monitor::check_executed;
use urplan_host_sim::pipeline::plan_and_time;
use urplan_host_sim::problem::Planners;
use urplan_host_sim::scene_file;
use urplan_host_sim::trajectory::{Rate, Timed, TrajSettings};
use urplan_host_sim::ur::export::{joint_trajectory_yaml, parse_servoj_targets, servoj_program};
use urplan_host_sim::ur::rtde_client::RtdeClient;
use urplan_host_sim::ur::run::{UrRunReport, streamed_targets};
use urplan_host_sim::ur::script::{self, ScriptParams};
use urplan_host_sim::ur::sim::{self, ProgramEnd, SimConfig, SimHandle};
use urplan_host_sim::ur::{tracking_bound, wire_limits};

/// `urplan ur run` without printing: whether it succeeded, and its JSON report.
fn execute(a: &UrRunArgs) -> (Result<(), String>, Map<String, Value>) {
    let mut report = UrRunReport::default();
    let r = urplan_host_sim::cli::ur::execute(a, &mut report).map_err(|e| e.to_string());
    let Value::Object(map) = serde_json::to_value(&report).expect("JSON") else {
        panic!("the report is an object")
    };
    (r, map)
}

/// The motion `ur run` plans for `args` from `start` (default: the scene's), timed at `rate` Hz.
fn planned(args: &ProblemArgs, seed: u64, rate: u32, start: Option<Joints>) -> Timed {
    let mut problem = args.problem().expect("the problem");
    if let Some(q) = start {
        problem.start = q;
    }
    let traj = TrajSettings {
        rate: Rate::from_hz(rate).unwrap(),
        ..TrajSettings::default()
    };
    plan_and_time(&problem, seed, &mut Planners::new(), &traj)
        .1
        .expect("planned and timed")
}

fn run_args(sim: &SimHandle, extra: &[&str]) -> UrRunArgs {
    let rtde = sim.rtde_addr.port().to_string();
    let sec = sim.secondary_addr.port().to_string();
    let mut argv = vec![
        "urplan",
        "ur",
        "run",
        "--robot",
        "127.0.0.1",
        "--rtde-port",
        &rtde,
        "--secondary-port",
        &sec,
        "--reverse-port",
        "0",
    ];
    argv.extend_from_slice(extra);
    match Cli::try_parse_from(argv).expect("arguments").command {
        Command::Ur(u) => match u.command {
            UrCommand::Run(a) => a,
            other => panic!("{other:?}"),
        },
        other => panic!("{other:?}"),
    }
}

fn field<'a>(v: &'a Map<String, Value>, path: &[&str]) -> &'a Value {
    let mut x = v.get(path[0]).unwrap_or_else(|| panic!("no {}", path[0]));
    for p in &path[1..] {
        x = x.get(*p).unwrap_or_else(|| panic!("no {p} in {x}"));
    }
    x
}

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("urplan-ur-{}-{name}", std::process::id()))
}

fn read_log(p: &PathBuf) -> Vec<(f64, [f64; 6])> {
    let text = std::fs::read_to_string(p).expect("the sim's log");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,q1,q2,q3,q4,q5,q6"));
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().expect("a number")).collect();
            assert_eq!(v.len(), 7, "{l}");
            (v[0], core::array::from_fn(|j| v[j + 1]))
        })
        .collect()
}

fn start_of(scene: &str) -> [f64; 6] {
    scenes::by_name(scene)
        .expect("scene")
        .start_q
        .map(f64::from)
}

/// exp1–3 at 125 and 500 Hz: `ur run` reaches the goal; every executed
/// period (the sim's log) stays within the tracking bound of the streamed
/// trajectory and is collision-free by the one certifier; the export's
/// servoj list is what the sim received.
#[test]
fn ur_run_against_ur_sim_reaches_the_goal_in_every_scene_at_both_rates() {
    let t0 = Instant::now();
    for scene in ["exp1", "exp2", "exp3"] {
        for rate in [125u32, 500] {
            let log = temp(&format!("{scene}-{rate}.csv"));
            let mut cfg = SimConfig::local(rate, start_of(scene));
            cfg.log = Some(log.clone());
            let sim = sim::start(cfg).expect("the sim starts");
            let rate_s = rate.to_string();
            let a = run_args(&sim, &["--scene", scene, "--rate", &rate_s, "--seed", "2"]);
            let (r, report) = execute(&a);
            assert!(r.is_ok(), "{scene} at {rate} Hz: {r:?}\n{report:?}");
            assert_eq!(
                field(&report, &["outcome"]),
                "completed: goal reached, every executed step collision-free"
            );
            let programs = sim.wait_programs(1, Duration::from_secs(5)).expect("ended");
            let p = &programs[0];
            assert_eq!(p.end, ProgramEnd::Completed, "{scene} {rate}");

            // What the PC planned, again (same seed, same start): the
            // export's list must be exactly what the sim received.
            let start: Joints = start_of(scene).map(|x| x as f32);
            let planned = planned(&a.problem, 2, rate, Some(start));
            let streamed =
                streamed_targets(Rate::from_hz(rate).unwrap(), 100, &planned.setpoints).unwrap();
            let n = streamed.len();
            assert_eq!(&p.targets[..n], &streamed[..], "{scene} {rate}");
            assert!(
                p.targets[n..].iter().all(|q| *q == streamed[n - 1]),
                "holds"
            );
            let program = servoj_program(&streamed, rate, 0.03, 2000.0, &start);
            assert_eq!(parse_servoj_targets(&program).unwrap()[..n], streamed[..]);

            // The executed motion, period by period, from the sim's log.
            let rows = read_log(&log);
            assert_eq!(rows.len() as u64, p.periods);
            let bound = tracking_bound(0.03, rate);
            let mut worst = 0.0f64;
            let mut sq = 0.0;
            let mut cnt = 0usize;
            for (i, (_, x)) in rows.iter().enumerate() {
                let sp = planned.setpoints[i.min(n - 1)].q;
                for j in 0..6 {
                    let e = (x[j] - f64::from(sp[j])).abs();
                    assert!(
                        e <= bound[j],
                        "{scene} {rate} Hz period {i} joint {}: {e} > {}",
                        j + 1,
                        bound[j]
                    );
                    worst = worst.max(e);
                    sq += e * e;
                    cnt += 1;
                }
            }
            let qs: Vec<Joints> = rows.iter().map(|(_, q)| q.map(|v| v as f32)).collect();
            let scene_l = scene_file::load(scene).unwrap();
            let mon = check_executed(&scene_l.scene, &qs);
            assert!(mon.safe(), "{scene} {rate}: {mon:?}");
            let last = rows.last().unwrap().1;
            let goal = planned.setpoints.last().unwrap().q;
            assert!((0..6).all(|j| (last[j] - f64::from(goal[j])).abs() < 1e-3));
            // Figures for the closing note (run with --nocapture).
            eprintln!(
                "FIGURE {scene} {rate} Hz: {} periods; tracking error vs setpoint (log) max {worst:.4} rad, rms {:.4} rad; \
                 model |x-target| max {:.4} rad; ur run RTDE max error {}; lag {}; send->target {}; min clearance {} m",
                rows.len(),
                (sq / cnt as f64).sqrt(),
                p.max_model_error,
                field(&report, &["tracking", "max_error_rad"]),
                field(&report, &["tracking", "setpoint_to_execution_lag_s"]),
                field(&report, &["tracking", "setpoint_to_target_s"]),
                mon.min_clearance,
            );
            sim.shutdown();
            let _ = std::fs::remove_file(&log);
        }
    }
    eprintln!("FIGURE six runs in {:.1} s", t0.elapsed().as_secs_f64());
}

/// The PC's side by hand: serve the reverse port, send the program, accept.
fn connect_program(sim: &SimHandle, rate: u32) -> TcpStream {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let p = ScriptParams {
        host: "127.0.0.1".into(),
        port: l.local_addr().unwrap().port(),
        rate,
        lookahead: 0.03,
        gain: 2000.0,
    };
    let mut s = TcpStream::connect(sim.secondary_addr).unwrap();
    s.write_all(script::program(&p).unwrap().as_bytes())
        .unwrap();
    drop(s);
    let (c, _) = l.accept().unwrap();
    c
}

/// A slow ramp on joint 1 from `start`, one target a period.
fn ramp(start: [f64; 6], n: usize, rate: u32) -> Vec<[f32; 6]> {
    (0..n)
        .map(|k| {
            let mut q = start.map(|x| x as f32);
            q[0] += 0.5 * k as f32 / rate as f32;
            q
        })
        .collect()
}

#[test]
fn the_sim_stops_within_the_timeout_when_the_pc_falls_silent() {
    for rate in [125u32, 500] {
        let start = start_of("exp1");
        let sim = sim::start(SimConfig::local(rate, start)).unwrap();
        let mut c = connect_program(&sim, rate);
        let timeout_ms = 40;
        let mut st = ServoStreamer::new(StreamerConfig {
            period_us: 1_000_000 / rate,
            timeout_ms,
            limits: wire_limits().unwrap(),
            hold_periods: 0,
            start_q: start.map(|x| (x * 1e6).round() as i32),
        })
        .unwrap();
        let targets = ramp(start, 60, rate);
        let mut it = targets.iter().copied();
        let base = Instant::now();
        // 30 targets, then nothing (the connection stays open).
        while st.targets() < 30 {
            match st.poll(base.elapsed().as_micros() as u64, &mut it).unwrap() {
                Emit::Send(b) => c.write_all(&b).unwrap(),
                Emit::Wait { until_us } => {
                    thread::sleep(Duration::from_micros(until_us).saturating_sub(base.elapsed()))
                }
                Emit::Done => break,
            }
        }
        let p = sim
            .wait_programs(1, Duration::from_secs(3))
            .expect("stopped")[0]
            .clone();
        assert_eq!(
            p.end,
            ProgramEnd::Stopped("no setpoint within the read timeout".into())
        );
        assert_eq!(p.targets.len(), 30);
        let period = 1.0 / f64::from(rate);
        let limit = f64::from(timeout_ms) / 1000.0 + 2.0 * period + 0.010;
        assert!(
            p.silence_s > f64::from(timeout_ms) / 1000.0 && p.silence_s <= limit,
            "{rate} Hz: stopped {} s after the last message (timeout {timeout_ms} ms)",
            p.silence_s
        );
        eprintln!(
            "FIGURE silent PC at {rate} Hz: stopped {:.4} s after the last message",
            p.silence_s
        );
        drop(c);
        sim.shutdown();
    }
}

#[test]
fn a_setpoint_beyond_a_speed_limit_is_a_protective_stop_naming_the_joint() {
    let rate = 500;
    let start = start_of("exp2");
    let sim = sim::start(SimConfig::local(rate, start)).unwrap();
    let mut c = connect_program(&sim, rate);
    let q0 = start.map(|x| (x * 1e6).round() as i32);
    let mut q = q0;
    for k in 0..10 {
        q[0] = q0[0] + k * 100;
        let m = ReverseMsg {
            timeout_ms: 100,
            q,
            mode: ControlMode::Servoj,
        };
        c.write_all(&m.encode()).unwrap();
        thread::sleep(Duration::from_millis(2));
    }
    // Joint 3 jumps 0.02 rad in 2 ms: 10 rad/s against its 3.14 rad/s.
    q[2] += 20_000;
    c.write_all(
        &ReverseMsg {
            timeout_ms: 100,
            q,
            mode: ControlMode::Servoj,
        }
        .encode(),
    )
    .unwrap();
    let p = sim
        .wait_programs(1, Duration::from_secs(3))
        .expect("stopped")[0]
        .clone();
    assert_eq!(
        p.end,
        ProgramEnd::ProtectiveStop("joint 3 beyond its speed limit".into())
    );
    assert_eq!(p.targets.len(), 10);
    // RTDE says so, and the program's connection is closed.
    let mut r = RtdeClient::connect(sim.rtde_addr, 500.0, Duration::from_secs(2)).unwrap();
    assert_eq!(r.next_state().unwrap().safety_mode, 3);
    let mut b = [0u8; 1];
    c.set_read_timeout(Some(Duration::from_secs(1))).unwrap();
    assert_eq!(c.read(&mut b).unwrap(), 0);
    // A robot in a protective stop refuses the next program.
    let mut s = TcpStream::connect(sim.secondary_addr).unwrap();
    let p2 = script::program(&ScriptParams {
        host: "127.0.0.1".into(),
        port: 1,
        rate,
        lookahead: 0.03,
        gain: 2000.0,
    })
    .unwrap()
    .into_bytes();
    s.write_all(&p2).unwrap();
    drop(s);
    let all = sim.wait_programs(2, Duration::from_secs(3)).unwrap();
    assert_eq!(
        all[1].end,
        ProgramEnd::Refused("the robot is in a protective stop".into())
    );
    sim.shutdown();
}

#[test]
fn a_position_limit_and_other_scripts_are_refused_by_name() {
    let rate = 125;
    let sim = sim::start(SimConfig::local(rate, [0.0, -1.5, 3.1, 0.0, 0.0, 0.0])).unwrap();
    let mut c = connect_program(&sim, rate);
    // Joint 3 at 3.1 rad steps to 3.1416 (its limit is π): 5 rad/s, but the position check comes first.
    let m = ReverseMsg {
        timeout_ms: 100,
        q: [0, -1_500_000, 3_141_700, 0, 0, 0],
        mode: ControlMode::Servoj,
    };
    c.write_all(&m.encode()).unwrap();
    let p = sim.wait_programs(1, Duration::from_secs(3)).unwrap()[0].clone();
    assert_eq!(
        p.end,
        ProgramEnd::ProtectiveStop("joint 3 beyond its position limit".into())
    );
    sim.shutdown();

    let sim = sim::start(SimConfig::local(rate, [0.0; 6])).unwrap();
    // Subscribed first: the robot forwards its messages as they happen.
    let mut r = RtdeClient::connect(sim.rtde_addr, 125.0, Duration::from_secs(2)).unwrap();
    let mut s = TcpStream::connect(sim.secondary_addr).unwrap();
    s.write_all(b"def prog():\n  movej([0,0,0,0,0,0])\nend\n")
        .unwrap();
    drop(s);
    let p = sim.wait_programs(1, Duration::from_secs(3)).unwrap()[0].clone();
    match &p.end {
        ProgramEnd::Refused(why) => assert!(why.contains("not a program the sim runs"), "{why}"),
        other => panic!("{other:?}"),
    }
    // The refusal reaches RTDE clients as a text message.
    let t = Instant::now();
    while !r.messages.iter().any(|m| m.contains("refused the program"))
        && t.elapsed() < Duration::from_secs(2)
    {
        r.next_state().unwrap();
    }
    assert!(
        r.messages
            .iter()
            .any(|m| m.contains("refused the program: not a program the sim runs")),
        "{:?}",
        r.messages
    );
    sim.shutdown();
}

/// A fake RTDE robot that answers the handshake up to `good` replies, then sends `bad`.
fn bad_rtde(good: usize, bad: Vec<u8>) -> SocketAddr {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap();
    thread::spawn(move || {
        let (mut s, _) = l.accept().unwrap();
        let replies: [&[u8]; 4] = [
            &[0, 4, b'V', 1],
            &[0, 19, b'v', 0, 0, 0, 5, 0, 0, 0, 11, 0, 0, 0, 0, 0, 0, 0, 0],
            b"\x00\x50O\x01DOUBLE,VECTOR6D,VECTOR6D,VECTOR6D,INT32,INT32,UINT32",
            &[0, 4, b'S', 1],
        ];
        let mut buf = [0u8; 512];
        for r in replies.iter().take(good) {
            let _ = s.read(&mut buf);
            let mut r = r.to_vec();
            if r[2] == b'O' {
                let n = r.len() as u16;
                r[..2].copy_from_slice(&n.to_be_bytes());
            }
            s.write_all(&r).unwrap();
        }
        if good < 4 {
            let _ = s.read(&mut buf);
        }
        let _ = s.write_all(&bad);
        // Close after a moment.
        thread::sleep(Duration::from_millis(50));
    });
    addr
}

/// A packet of `kind` with `payload`, its size filled in.
fn pkt(kind: u8, payload: &[u8]) -> Vec<u8> {
    let n = (payload.len() + 3) as u16;
    let mut v = n.to_be_bytes().to_vec();
    v.push(kind);
    v.extend_from_slice(payload);
    v
}

#[test]
fn a_bad_rtde_peer_gives_a_clear_error_and_no_panic() {
    let connect = |addr| match RtdeClient::connect(addr, 125.0, Duration::from_secs(2)) {
        Ok(mut c) => c.next_state().map(|_| ()),
        Err(e) => Err(e),
    };
    let cases: Vec<(usize, Vec<u8>, &str)> = vec![
        (0, vec![0, 1, b'V'], "bytes 0-1 (size): 1"),
        (0, vec![0, 4, b'z', 0], "byte 2 (type): 0x7a"),
        (
            0,
            vec![0, 5, b'V', 1],
            "truncated packet: the connection closed after 4 of 5 bytes",
        ),
        (
            1,
            vec![0, 6, b'v', 0, 0, 0],
            "payload of 3 bytes, expected 16",
        ),
        (2, pkt(b'O', b"\x01DOUBLE,NOT"), "lists 2 types for 7 names"),
        (
            2,
            pkt(
                b'O',
                b"\x01DOUBLE,NOT_FOUND,VECTOR6D,VECTOR6D,INT32,INT32,UINT32",
            ),
            "field 2 of the request is NOT_FOUND",
        ),
        (
            2,
            pkt(
                b'O',
                b"\x01DOUBLE,VECTOR6D,VECTOR6D,VECTOR6D,INT32,DOUBLE,UINT32",
            ),
            "field 6 should be INT32",
        ),
        (3, vec![0, 4, b'S', 0], "refused to start"),
        (
            4,
            vec![0, 10, b'U', 1, 0, 0, 0, 0, 0, 0],
            "payload of 7 bytes, expected 165",
        ),
        (4, vec![0, 4, b'U', 9], "recipe id): 9"),
        (4, vec![0xff, 0xff, b'U'], "bytes 0-1 (size): 65535"),
        (4, vec![], "the robot closed the connection"),
    ];
    for (good, bad, want) in cases {
        let addr = bad_rtde(good, bad.clone());
        let e = connect(addr).expect_err("an error").to_string();
        assert!(e.contains(want), "{bad:?}: '{e}' lacks '{want}'");
        assert!(!e.contains('\n'), "one line: {e}");
    }
}

#[test]
fn ur_run_reports_a_disconnecting_program_and_fails() {
    let rate = 125;
    let sim = sim::start(SimConfig::local(rate, start_of("exp3"))).unwrap();
    let a = run_args(
        &sim,
        &["--scene", "exp3", "--rate", "125", "--speed", "0.3"],
    );
    let h = thread::scope(|sc| {
        let job = sc.spawn(|| execute(&a));
        // Wait until the program runs, then stop it on the "pendant".
        let t = Instant::now();
        while !sim.running() && t.elapsed() < Duration::from_secs(5) {
            thread::sleep(Duration::from_millis(5));
        }
        thread::sleep(Duration::from_millis(400));
        sim.stop_program();
        job.join().unwrap()
    });
    let (r, report) = h;
    let e = r.expect_err("ur run must fail");
    assert!(e.contains("the robot's program disconnected"), "{e}");
    assert!(
        field(&report, &["outcome"])
            .as_str()
            .unwrap()
            .starts_with("stopped: the robot's program disconnected")
    );
    let p = sim.wait_programs(1, Duration::from_secs(2)).unwrap();
    assert_eq!(
        p[0].end,
        ProgramEnd::Stopped("the program was stopped on the robot".into())
    );
    sim.shutdown();
}

#[test]
fn ur_run_refuses_a_start_in_collision() {
    // The elbow folded into the floor.
    let q = [0.0, 0.9, 1.2, 0.0, 0.0, 0.0];
    let sl = scene_file::load("exp1").unwrap();
    assert!(check_executed(&sl.scene, &[q.map(|x| x as f32)]).min_clearance < 0.0);
    let sim = sim::start(SimConfig::local(125, q)).unwrap();
    let a = run_args(&sim, &["--scene", "exp1"]);
    let e = execute(&a).0.expect_err("refused");
    assert!(e.contains("refusing the start"), "{e}");
    assert!(sim.programs().is_empty() && !sim.running());
    sim.shutdown();
}

#[test]
fn the_joint_trajectory_yaml_parses_with_increasing_times() {
    let a = run_args_export();
    let planned = planned(&a, 1, 500, None);
    let yaml = joint_trajectory_yaml(&planned.setpoints, 0.002);
    let v: serde_yaml_ng::Value = serde_yaml_ng::from_str(&yaml).expect("YAML");
    let names: Vec<&str> = v["joint_names"]
        .as_sequence()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    assert_eq!(names, urplan_driver::ur::JOINT_NAMES);
    let points = v["points"].as_sequence().unwrap();
    assert_eq!(points.len(), planned.setpoints.len());
    let mut prev = -1.0f64;
    for (p, sp) in points.iter().zip(&planned.setpoints) {
        let t = &p["time_from_start"];
        let secs = t["sec"].as_u64().unwrap() as f64 + t["nanosec"].as_u64().unwrap() as f64 * 1e-9;
        assert!(secs > prev, "{secs} after {prev}");
        prev = secs;
        let pos: Vec<f64> = p["positions"]
            .as_sequence()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(pos.len(), 6);
        for (x, q) in pos.iter().zip(&sp.q) {
            assert_eq!(*x as f32, *q);
        }
        assert_eq!(p["velocities"].as_sequence().unwrap().len(), 6);
    }
    let lim = UR3.limits.velocity;
    assert!(
        planned
            .setpoints
            .iter()
            .all(|s| (0..6).all(|j| s.qd[j].abs() <= lim[j] * 1.0001))
    );
}

fn run_args_export() -> ProblemArgs {
    match Cli::try_parse_from([
        "urplan",
        "ur",
        "export",
        "--scene",
        "exp2",
        "--urscript",
        "x",
    ])
    .unwrap()
    .command
    {
        Command::Ur(u) => match u.command {
            UrCommand::Export(e) => e.problem,
            other => panic!("{other:?}"),
        },
        other => panic!("{other:?}"),
    }
}
