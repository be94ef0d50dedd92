//! The primary (30001) and secondary (30002) interfaces. On connect a
//! client gets the version message, then a robot-state package (robot
//! mode, joints, Cartesian info, kinematics info: what URCL's primary
//! client and its calibration check read) ten times a second, and the
//! robot's text messages as they happen. Text it sends is URScript: a
//! pause of [`SCRIPT_IDLE`] after the last byte, or the connection closing,
//! ends one text, which [`launch`] runs.

use std::io::{ErrorKind, Read};
use std::net::TcpStream;
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};
use urplan_core::kinematics::UR3;
use urplan_driver::msg::DOF;
use urplan_driver::ur::primary::{
    JointState, KinematicsInfo, RobotModeData, RobotStateRepr, VersionMessage, emit_text,
};
use urplan_driver::ur::rtde::{
    ROBOT_MODE_RUNNING, RUNTIME_PAUSED, RUNTIME_PLAYING, SAFETY_MODE_PROTECTIVE_STOP,
};

use super::robot::Robot;
use super::{Origin, Shared, launch, lock, refuse, write_all_nb};

/// Silence after which received bytes are taken as one whole URScript text.
pub const SCRIPT_IDLE: Duration = Duration::from_millis(50);
/// Period of the robot-state packages.
pub const STATE_PERIOD: Duration = Duration::from_millis(100);
/// Largest URScript text taken, bytes.
pub const MAX_SCRIPT: usize = 1 << 20;

/// The kinematics the sim reports: core's UR3 DH parameters.
pub fn kinematics_info() -> KinematicsInfo {
    let dh = &UR3.dh;
    KinematicsInfo {
        checksum: [0; DOF],
        dh_theta: [0.0; DOF],
        dh_a: dh.a.map(f64::from),
        dh_d: dh.d.map(f64::from),
        dh_alpha: dh.alpha().map(f64::from),
        calibration_status: 0,
    }
}

/// The robot-state package of `r` now.
pub fn robot_state(r: &Robot) -> RobotStateRepr {
    let jm = match r.output(urplan_driver::ur::rtde::Field::JointMode) {
        Some(urplan_driver::ur::rtde::Value::Vector6Int32(m)) => m[0] as u8,
        _ => 0,
    };
    let on = r.robot_status_bits() & 1 == 1;
    let temp = if on {
        super::robot::JOINT_TEMPERATURE_C as f32
    } else {
        25.0
    };
    RobotStateRepr {
        mode: RobotModeData {
            timestamp: (r.now_s() * 1e6) as u64,
            real_robot_connected: false,
            real_robot_enabled: r.robot_mode == ROBOT_MODE_RUNNING,
            robot_power_on: on,
            emergency_stopped: false,
            protective_stopped: r.safety_mode == SAFETY_MODE_PROTECTIVE_STOP,
            program_running: r.runtime_state == RUNTIME_PLAYING,
            program_paused: r.runtime_state == RUNTIME_PAUSED,
            robot_mode: r.robot_mode as u8,
            control_mode: 0,
            target_speed_fraction: r.slider,
            speed_scaling: r.speed_scaling(),
            target_speed_fraction_limit: 1.0,
        },
        joints: core::array::from_fn(|j| JointState {
            q_actual: r.q[j],
            q_target: r.target_q[j],
            qd_actual: r.qd[j],
            current: 0.0,
            voltage: if on {
                super::robot::BUS_VOLTAGE_V as f32
            } else {
                0.0
            },
            motor_temperature: temp,
            micro_temperature: temp,
            mode: jm,
        }),
        tcp_pose: r.tcp_pose(&r.q),
        tcp_offset: r.tcp_offset,
        kinematics: kinematics_info(),
    }
}

/// Serves one primary-interface client.
pub fn serve_primary(s: TcpStream, shared: Arc<Shared>) {
    serve(s, shared);
}

/// Serves one secondary-interface client (the same packages and text intake).
pub fn serve_secondary(s: TcpStream, shared: Arc<Shared>) {
    serve(s, shared);
}

fn serve(mut s: TcpStream, shared: Arc<Shared>) {
    let _ = s.set_nodelay(true);
    if s.set_nonblocking(true).is_err() {
        return;
    }
    let mut out = vec![0u8; 2048];
    let v = shared.cfg().version();
    let hello = VersionMessage {
        timestamp: (shared.robot().now_s() * 1e6) as u64,
        project_name: "URControl",
        major: v[0] as u8,
        minor: v[1] as u8,
        bugfix: v[2] as i32,
        build: v[3] as i32,
        build_date: "04-11-2021, 10:00:00",
    };
    match hello.emit(&mut out) {
        Ok(n) if write_all_nb(&mut s, &out[..n]) => {}
        _ => return,
    }
    let mut said = lock(&shared.messages).len();
    let mut text: Vec<u8> = Vec::new();
    let mut last_byte = Instant::now();
    let mut next_state = Instant::now();
    let mut chunk = [0u8; 8192];
    let mut open = true;
    while !shared.shutting_down() {
        match s.read(&mut chunk) {
            Ok(0) => open = false,
            Ok(n) => {
                if text.len() + n <= MAX_SCRIPT {
                    text.extend_from_slice(&chunk[..n]);
                }
                last_byte = Instant::now();
                continue;
            }
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::Interrupted) => {}
            Err(_) => open = false,
        }
        if !text.is_empty() && (!open || last_byte.elapsed() >= SCRIPT_IDLE) {
            match String::from_utf8(std::mem::take(&mut text)) {
                Ok(t) => launch(&shared, t, Origin::Interface),
                Err(e) => refuse(
                    &shared,
                    format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
                ),
            }
        }
        if !open {
            return;
        }
        if Instant::now() >= next_state {
            let st = robot_state(&shared.robot());
            match st.emit(&mut out) {
                Ok(n) if write_all_nb(&mut s, &out[..n]) => {}
                _ => return,
            }
            next_state += STATE_PERIOD;
            if Instant::now() > next_state {
                next_state = Instant::now() + STATE_PERIOD;
            }
        }
        let new: Vec<String> = lock(&shared.messages)[said..].to_vec();
        said += new.len();
        for m in new {
            let t = (shared.robot().now_s() * 1e6) as u64;
            match emit_text(t, -1, &m, &mut out) {
                Ok(n) if write_all_nb(&mut s, &out[..n]) => {}
                Ok(_) => return,
                Err(_) => {}
            }
        }
        thread::sleep(Duration::from_millis(2));
    }
}
