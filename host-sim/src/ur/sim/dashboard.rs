//! The dashboard server (port 29999): one command a line, one reply a line,
//! in the wording of UR's Dashboard Server manual (e-Series, PolyScope 5).
//!
//! | command | reply |
//! |---|---|
//! | (on connect) | `Connected: Universal Robots Dashboard Server` |
//! | `PolyscopeVersion` | `URSoftware 5.11.1.108318 (Nov 04 2021)` |
//! | `version` | `5.11.1.108318` |
//! | `robotmode` | `Robotmode: POWER_OFF` … `RUNNING` |
//! | `safetymode` / `safetystatus` | `Safetymode: NORMAL` / `Safetystatus: NORMAL` |
//! | `programState` | `STOPPED <name>`, `PLAYING <name>`, `PAUSED <name>` |
//! | `running` | `Program running: true` / `false` |
//! | `is in remote control` | `true` / `false` |
//! | `get loaded program` | `Loaded program: <name>` / `No program loaded` |
//! | `power on` / `power off` | `Powering on` / `Powering off` |
//! | `brake release` | `Brake releasing` |
//! | `load <file>` | `Loading program: <file>` / `File not found: <file>` |
//! | `play` / `pause` / `stop` | `Starting program` / `Pausing program` / `Stopped`, or `Failed to execute: <cmd>` |
//! | `close safety popup` / `close popup` | `closing safety popup` / `closing popup` |
//! | `unlock protective stop` | `Protective stop releasing`, or the 5 s refusal |
//! | `quit` | `Disconnected`, then the connection closes |
//! | `shutdown` | `Shutting down`, then the sim stops |
//! | anything else | `could not understand: '<line>'` |
//!
//! `load` knows the programs of [`SimConfig::programs`](super::SimConfig);
//! `play` fetches its URScript and runs it as the primary interface would.

use std::io::{BufRead, BufReader, ErrorKind, Read, Write};
use std::net::TcpStream;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};
use urplan_driver::ur::rtde::{
    ROBOT_MODE_RUNNING, RUNTIME_PAUSED, RUNTIME_PLAYING, SAFETY_MODE_NORMAL,
};

use super::robot::{robot_mode_name, safety_mode_name};
use super::{Origin, ProgramSource, Shared, launch};

/// The `PolyscopeVersion` reply for a controller `version`.
pub fn polyscope_version(v: [u32; 4]) -> String {
    let date = if v[0] >= 5 {
        "Nov 04 2021"
    } else {
        "Nov 10 2021"
    };
    format!("URSoftware {}.{}.{}.{} ({date})", v[0], v[1], v[2], v[3])
}

/// Fetches a program's URScript text.
fn fetch(source: &ProgramSource) -> Result<String, String> {
    match source {
        ProgramSource::File(p) => {
            std::fs::read_to_string(p).map_err(|e| format!("cannot read {}: {e}", p.display()))
        }
        ProgramSource::ExternalControl(addr) => {
            let a = super::super::rtde_client::resolve(
                addr.rsplit_once(':').map_or(addr.as_str(), |(h, _)| h),
                addr.rsplit_once(':')
                    .and_then(|(_, p)| p.parse().ok())
                    .ok_or_else(|| format!("external control address {addr}: no port"))?,
            )
            .map_err(|e| e.to_string())?;
            let mut s = TcpStream::connect_timeout(&a, Duration::from_secs(2))
                .map_err(|e| format!("External Control: cannot connect to {addr}: {e}"))?;
            s.write_all(b"request_program\n")
                .map_err(|e| format!("External Control: {e}"))?;
            // The script sender writes the program and keeps the connection:
            // a pause of 200 ms after the first bytes ends it.
            let _ = s.set_read_timeout(Some(Duration::from_millis(200)));
            let mut text = Vec::new();
            let mut buf = [0u8; 8192];
            let give_up = Instant::now() + Duration::from_secs(3);
            loop {
                match s.read(&mut buf) {
                    Ok(0) => break,
                    Ok(n) => text.extend_from_slice(&buf[..n]),
                    Err(e) if e.kind() == ErrorKind::Interrupted => {}
                    Err(_) if text.is_empty() && Instant::now() < give_up => {}
                    Err(_) => break,
                }
            }
            String::from_utf8(text).map_err(|_| "External Control: the program is not UTF-8".into())
        }
    }
}

/// The reply to one command line (`Disconnected` also closes the connection).
fn reply(line: &str, shared: &Arc<Shared>) -> String {
    let cmd = line.trim();
    let name = |r: &super::robot::Robot| r.loaded.clone().unwrap_or_else(|| "<unnamed>".into());
    let running = shared.running.load(Ordering::SeqCst);
    match cmd {
        "PolyscopeVersion" => polyscope_version(shared.cfg().version()),
        "version" => {
            let v = shared.cfg().version();
            format!("{}.{}.{}.{}", v[0], v[1], v[2], v[3])
        }
        "robotmode" => format!("Robotmode: {}", robot_mode_name(shared.robot().robot_mode)),
        "safetymode" => format!(
            "Safetymode: {}",
            safety_mode_name(shared.robot().safety_mode)
        ),
        "safetystatus" => format!(
            "Safetystatus: {}",
            safety_mode_name(shared.robot().safety_mode)
        ),
        "programState" => {
            let r = shared.robot();
            format!("{} {}", r.program_state_name(), name(&r))
        }
        "running" => format!("Program running: {}", running),
        "is in remote control" => shared.robot().remote_control.to_string(),
        "get loaded program" => match &shared.robot().loaded {
            Some(n) => format!("Loaded program: {n}"),
            None => "No program loaded".into(),
        },
        "isProgramSaved" => format!("true {}", name(&shared.robot())),
        "get robot model" => "UR3".into(),
        "get serial number" => "20000000000".into(),
        "get operational mode" => "NONE".into(),
        "clear operational mode" => {
            "No longer controlling the operational mode. Current operational mode: 'NONE'.".into()
        }
        "power on" => {
            shared.robot().power_on();
            "Powering on".into()
        }
        "power off" => {
            shared.kill.store(true, Ordering::SeqCst);
            shared.robot().power_off();
            "Powering off".into()
        }
        "brake release" => {
            shared.robot().brake_release();
            "Brake releasing".into()
        }
        "play" => {
            let (state, loaded, mode, safety) = {
                let r = shared.robot();
                (
                    r.runtime_state,
                    r.loaded.clone(),
                    r.robot_mode,
                    r.safety_mode,
                )
            };
            if state == RUNTIME_PAUSED {
                shared.robot().runtime_state = RUNTIME_PLAYING;
                return "Starting program".into();
            }
            let source = loaded.as_ref().and_then(|n| {
                shared
                    .cfg()
                    .programs
                    .iter()
                    .find(|(p, _)| p == n)
                    .map(|(_, s)| s.clone())
            });
            match source {
                Some(src)
                    if !running && mode == ROBOT_MODE_RUNNING && safety == SAFETY_MODE_NORMAL =>
                {
                    match fetch(&src) {
                        Ok(text) => {
                            launch(shared, text, Origin::Dashboard);
                            "Starting program".into()
                        }
                        Err(e) => {
                            shared.say(format!("urplan sim: play: {e}"));
                            "Failed to execute: play".into()
                        }
                    }
                }
                _ => "Failed to execute: play".into(),
            }
        }
        "pause" => {
            let mut r = shared.robot();
            if running && r.runtime_state == RUNTIME_PLAYING {
                r.runtime_state = RUNTIME_PAUSED;
                "Pausing program".into()
            } else {
                "Failed to execute: pause".into()
            }
        }
        "stop" => {
            if running {
                super::stop_running(shared);
                "Stopped".into()
            } else {
                "Failed to execute: stop".into()
            }
        }
        "close safety popup" => "closing safety popup".into(),
        "close popup" => "closing popup".into(),
        "unlock protective stop" => match shared.robot().unlock_protective_stop() {
            Ok(()) => "Protective stop releasing".into(),
            Err(why) => why.into(),
        },
        "restart safety" => {
            let mut r = shared.robot();
            r.safety_mode = SAFETY_MODE_NORMAL;
            r.power_off();
            "Restarting safety".into()
        }
        "shutdown" => {
            shared.shutdown.store(true, Ordering::SeqCst);
            shared.kill.store(true, Ordering::SeqCst);
            "Shutting down".into()
        }
        "quit" => "Disconnected".into(),
        _ => {
            if let Some(file) = cmd.strip_prefix("load installation ") {
                return format!("Loading installation: {file}");
            }
            if let Some(file) = cmd.strip_prefix("load ") {
                let file = file.trim();
                let base = std::path::Path::new(file)
                    .file_name()
                    .and_then(|n| n.to_str())
                    .unwrap_or(file)
                    .to_string();
                if running {
                    return format!("Error while loading program: {file}");
                }
                return if shared.cfg().programs.iter().any(|(n, _)| *n == base) {
                    shared.robot().loaded = Some(base);
                    format!("Loading program: {file}")
                } else {
                    format!("File not found: {file}")
                };
            }
            if cmd.starts_with("popup ") {
                return "showing popup".into();
            }
            if let Some(m) = cmd.strip_prefix("addToLog ") {
                shared.say(format!("dashboard: {m}"));
                return "Added log message".into();
            }
            format!("could not understand: '{cmd}'")
        }
    }
}

/// Serves one dashboard client.
pub fn serve(s: TcpStream, shared: Arc<Shared>) {
    let _ = s.set_read_timeout(Some(Duration::from_millis(50)));
    let mut w = match s.try_clone() {
        Ok(w) => w,
        Err(_) => return,
    };
    if w.write_all(b"Connected: Universal Robots Dashboard Server\n")
        .is_err()
    {
        return;
    }
    let mut r = BufReader::new(s);
    let mut line = String::new();
    while !shared.shutting_down() {
        match r.read_line(&mut line) {
            Ok(0) => return,
            Ok(_) if line.ends_with('\n') => {
                let answer = reply(&line, &shared);
                if w.write_all(format!("{answer}\n").as_bytes()).is_err()
                    || answer == "Disconnected"
                {
                    return;
                }
                line.clear();
            }
            Ok(_) => {}
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                ) => {}
            Err(_) => return,
        }
    }
}
