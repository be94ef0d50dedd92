//! The simulated robot's state: joints and their derivatives, the robot,
//! safety and runtime modes and how they move, I/O, registers, payload and
//! TCP; and every RTDE output field's value taken from it.
//!
//! Modes move as a real robot's do: POWER_OFF → (power on) POWER_ON →
//! IDLE after [`POWER_ON_S`] → (brake release) RUNNING after
//! [`BRAKE_RELEASE_S`]. The TCP comes from core's forward kinematics
//! (the one FK) with the active TCP offset. Quantities the sim has no
//! model for are documented constants ([`JOINT_TEMPERATURE_C`], currents 0 A).

use std::time::Instant;

use nalgebra::{Rotation3, Translation3, Vector3};
use urplan_core::kinematics::{Pose, UR3, forward_all};
use urplan_driver::msg::DOF;
use urplan_driver::ur::rtde::{
    self, Field, ROBOT_MODE_IDLE, ROBOT_MODE_POWER_OFF, ROBOT_MODE_POWER_ON, ROBOT_MODE_RUNNING,
    RUNTIME_PAUSED, RUNTIME_PLAYING, SAFETY_MODE_NORMAL, SAFETY_MODE_PROTECTIVE_STOP, Value,
};

/// Seconds from `power on` to IDLE.
pub const POWER_ON_S: f64 = 0.3;
/// Seconds from `brake release` to RUNNING.
pub const BRAKE_RELEASE_S: f64 = 0.3;
/// Seconds after a protective stop before it can be unlocked (UR's rule).
pub const UNLOCK_AFTER_S: f64 = 5.0;
/// Joint and tool temperature while powered, °C (no thermal model).
pub const JOINT_TEMPERATURE_C: f64 = 30.0;
/// Main and robot voltage while powered, V (e-Series 48 V bus).
pub const BUS_VOLTAGE_V: f64 = 48.0;
/// `joint_mode` RUNNING.
pub const JOINT_MODE_RUNNING: i32 = 253;
/// `joint_mode` IDLE (powered, brakes on).
pub const JOINT_MODE_IDLE: i32 = 255;
/// `joint_mode` POWER_OFF.
pub const JOINT_MODE_POWER_OFF: i32 = 239;
/// `joint_mode` BOOTING (while powering on).
pub const JOINT_MODE_BOOTING: i32 = 247;

/// The name of a robot mode as the dashboard spells it.
pub fn robot_mode_name(m: i32) -> &'static str {
    match m {
        -1 => "NO_CONTROLLER",
        0 => "DISCONNECTED",
        1 => "CONFIRM_SAFETY",
        2 => "BOOTING",
        3 => "POWER_OFF",
        4 => "POWER_ON",
        5 => "IDLE",
        6 => "BACKDRIVE",
        7 => "RUNNING",
        _ => "UNKNOWN",
    }
}

/// The name of a safety mode as the dashboard spells it.
pub fn safety_mode_name(m: i32) -> &'static str {
    match m {
        1 => "NORMAL",
        2 => "REDUCED",
        3 => "PROTECTIVE_STOP",
        4 => "RECOVERY",
        5 => "SAFEGUARD_STOP",
        6 => "SYSTEM_EMERGENCY_STOP",
        7 => "ROBOT_EMERGENCY_STOP",
        8 => "VIOLATION",
        9 => "FAULT",
        _ => "UNDEFINED_SAFETY_MODE",
    }
}

/// The simulated robot.
#[derive(Clone, Debug)]
pub struct Robot {
    /// Control period, s.
    pub period: f64,
    /// When the controller started.
    pub t0: Instant,
    /// Actual joints, rad; speeds, rad/s; accelerations, rad/s².
    pub q: [f64; DOF],
    /// Actual joint speeds, rad/s.
    pub qd: [f64; DOF],
    /// Actual joint accelerations, rad/s².
    pub qdd: [f64; DOF],
    /// Target joints, rad.
    pub target_q: [f64; DOF],
    /// Target joint speeds, rad/s.
    pub target_qd: [f64; DOF],
    /// Target joint accelerations, rad/s².
    pub target_qdd: [f64; DOF],
    /// `robot_mode`.
    pub robot_mode: i32,
    /// Mode changes under way, in time order: (when, to which mode).
    pub pending: Vec<(Instant, i32)>,
    /// `safety_mode`.
    pub safety_mode: i32,
    /// When the last protective stop happened.
    pub protective_stop_at: Option<Instant>,
    /// `runtime_state`.
    pub runtime_state: u32,
    /// Programs from the primary/secondary interfaces are accepted (e-Series remote control).
    pub remote_control: bool,
    /// The program the dashboard loaded, by file name.
    pub loaded: Option<String>,
    /// The speed slider, 0..1.
    pub slider: f64,
    /// Digital outputs: standard 0–7, configurable 8–15, tool 16–17.
    pub digital_out: u64,
    /// Analog output types: bit i set = output i in voltage mode.
    pub analog_out_voltage: u8,
    /// Analog outputs as a ratio of their range, 0..1.
    pub analog_out_ratio: [f64; 2],
    /// Input bit registers 0–127.
    pub in_bits: u128,
    /// Input integer registers.
    pub in_int: [i32; 48],
    /// Input double registers.
    pub in_double: [f64; 48],
    /// External force-torque input (`external_force_torque`).
    pub external_ft: [f64; 6],
    /// `ft_rtde_input_enable` is on: the external wrench is the TCP force.
    pub ft_from_rtde: bool,
    /// Payload mass, kg; centre of gravity, m; inertia, kg·m².
    pub payload: f64,
    /// Payload centre of gravity, flange frame, m.
    pub payload_cog: [f64; 3],
    /// Payload inertia (Ixx, Iyy, Izz, Ixy, Ixz, Iyz).
    pub payload_inertia: [f64; 6],
    /// The TCP offset (x, y, z, rx, ry, rz), flange frame.
    pub tcp_offset: [f64; 6],
    /// The gravity direction, base frame, m/s².
    pub gravity: [f64; 3],
    /// Tool output voltage, V.
    pub tool_voltage: i32,
    /// TCP pose now and one and two periods ago (for speeds and accelerations).
    tcp: [[f64; 6]; 3],
    /// Target TCP pose history.
    target_tcp: [[f64; 6]; 3],
    /// Elbow position history.
    elbow: [[f64; 3]; 2],
    /// Wall time the last executed period took, ms.
    pub execution_ms: f64,
}

/// Axis-angle vector of a rotation.
fn rotvec(r: &Rotation3<f64>) -> [f64; 3] {
    let v = r.scaled_axis();
    [v.x, v.y, v.z]
}

fn pose_of(p: &[f64; 6]) -> nalgebra::Isometry3<f64> {
    nalgebra::Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        nalgebra::UnitQuaternion::from_scaled_axis(Vector3::new(p[3], p[4], p[5])),
    )
}

fn to_f64(p: &Pose) -> nalgebra::Isometry3<f64> {
    let t = p.translation.vector;
    let r = Rotation3::from_matrix_unchecked(p.rotation.matrix().cast::<f64>());
    nalgebra::Isometry3::from_parts(
        Translation3::new(f64::from(t.x), f64::from(t.y), f64::from(t.z)),
        nalgebra::UnitQuaternion::from_rotation_matrix(&r),
    )
}

impl Robot {
    /// A robot at `q`, in `mode` (POWER_OFF or RUNNING), at `rate` Hz.
    pub fn new(rate: u32, q: [f64; DOF], mode: i32) -> Self {
        let mut r = Self {
            period: 1.0 / f64::from(rate),
            t0: Instant::now(),
            q,
            qd: [0.0; DOF],
            qdd: [0.0; DOF],
            target_q: q,
            target_qd: [0.0; DOF],
            target_qdd: [0.0; DOF],
            robot_mode: mode,
            pending: Vec::new(),
            safety_mode: SAFETY_MODE_NORMAL,
            protective_stop_at: None,
            runtime_state: rtde::RUNTIME_STOPPED,
            remote_control: true,
            loaded: None,
            slider: 1.0,
            digital_out: 0,
            analog_out_voltage: 0,
            analog_out_ratio: [0.0; 2],
            in_bits: 0,
            in_int: [0; 48],
            in_double: [0.0; 48],
            external_ft: [0.0; 6],
            ft_from_rtde: false,
            payload: 0.0,
            payload_cog: [0.0; 3],
            payload_inertia: [0.0; 6],
            tcp_offset: [0.0; 6],
            gravity: [0.0, 0.0, 9.82],
            tool_voltage: 0,
            tcp: [[0.0; 6]; 3],
            target_tcp: [[0.0; 6]; 3],
            elbow: [[0.0; 3]; 2],
            execution_ms: 0.0,
        };
        let p = r.tcp_pose(&q);
        r.tcp = [p; 3];
        r.target_tcp = [p; 3];
        let e = r.elbow_position(&q);
        r.elbow = [e; 2];
        r
    }

    /// Seconds since the controller started.
    pub fn now_s(&self) -> f64 {
        self.t0.elapsed().as_secs_f64()
    }

    /// Applies the mode changes whose time has come.
    pub fn poll(&mut self) {
        let now = Instant::now();
        while let Some(&(at, mode)) = self.pending.first() {
            if at > now {
                break;
            }
            self.robot_mode = mode;
            self.pending.remove(0);
        }
    }

    fn after_pending(&self, s: f64) -> Instant {
        let base = self.pending.last().map_or_else(Instant::now, |p| p.0);
        base + std::time::Duration::from_secs_f64(s)
    }

    /// `power on`: POWER_OFF → POWER_ON → IDLE. No change when already powered.
    pub fn power_on(&mut self) {
        self.poll();
        if self.robot_mode == ROBOT_MODE_POWER_OFF && self.pending.is_empty() {
            self.robot_mode = ROBOT_MODE_POWER_ON;
            let at = self.after_pending(POWER_ON_S);
            self.pending.push((at, ROBOT_MODE_IDLE));
        }
    }

    /// `brake release`: IDLE → RUNNING (from POWER_OFF through power-on, as a real robot does).
    pub fn brake_release(&mut self) {
        self.poll();
        if self.robot_mode == ROBOT_MODE_POWER_OFF {
            self.power_on();
        }
        let releasing = self.pending.iter().any(|p| p.1 == ROBOT_MODE_RUNNING);
        if matches!(self.robot_mode, ROBOT_MODE_POWER_ON | ROBOT_MODE_IDLE) && !releasing {
            let at = self.after_pending(BRAKE_RELEASE_S);
            self.pending.push((at, ROBOT_MODE_RUNNING));
        }
    }

    /// `power off`: POWER_OFF at once, motion stopped.
    pub fn power_off(&mut self) {
        self.robot_mode = ROBOT_MODE_POWER_OFF;
        self.pending.clear();
        self.halt();
    }

    /// A protective stop: the arm halts where it is.
    pub fn protective_stop(&mut self) {
        self.safety_mode = SAFETY_MODE_PROTECTIVE_STOP;
        self.protective_stop_at = Some(Instant::now());
        self.halt();
    }

    /// Releases a protective stop, if it is at least [`UNLOCK_AFTER_S`] old
    /// (UR's rule); `Err` with UR's refusal otherwise.
    pub fn unlock_protective_stop(&mut self) -> Result<(), &'static str> {
        let since = self
            .protective_stop_at
            .map_or(f64::INFINITY, |t| t.elapsed().as_secs_f64());
        if self.safety_mode != SAFETY_MODE_PROTECTIVE_STOP {
            return Ok(());
        }
        if since < UNLOCK_AFTER_S {
            return Err(
                "Cannot unlock protective stop until 5s after occurrence. Always inspect cause of protective stop before unlocking",
            );
        }
        self.safety_mode = SAFETY_MODE_NORMAL;
        self.protective_stop_at = None;
        Ok(())
    }

    /// Stops the motion in place.
    pub fn halt(&mut self) {
        self.qd = [0.0; DOF];
        self.qdd = [0.0; DOF];
        self.target_q = self.q;
        self.target_qd = [0.0; DOF];
        self.target_qdd = [0.0; DOF];
    }

    /// The speed scaling in force: the slider (no safety reduction is modelled).
    pub fn speed_scaling(&self) -> f64 {
        if self.robot_mode == ROBOT_MODE_RUNNING {
            self.slider
        } else {
            0.0
        }
    }

    /// The TCP pose at joints `q`: FK (core's) times the TCP offset; (x, y, z, rotation vector).
    pub fn tcp_pose(&self, q: &[f64; DOF]) -> [f64; 6] {
        let qf = q.map(|x| x as f32);
        let flange = to_f64(&forward_all(&UR3.dh, &qf)[DOF]);
        let p = flange * pose_of(&self.tcp_offset);
        let t = p.translation.vector;
        let r = rotvec(&p.rotation.to_rotation_matrix());
        [t.x, t.y, t.z, r[0], r[1], r[2]]
    }

    /// The elbow's position (the origin of DH frame 3), base frame, m.
    pub fn elbow_position(&self, q: &[f64; DOF]) -> [f64; 3] {
        let qf = q.map(|x| x as f32);
        let e = forward_all(&UR3.dh, &qf)[2].translation.vector;
        [f64::from(e.x), f64::from(e.y), f64::from(e.z)]
    }

    /// One executed control period: the new actual joints `q` and target
    /// `target`, `dt` s after the previous period. Derives speeds,
    /// accelerations and the Cartesian quantities.
    pub fn step(&mut self, q: [f64; DOF], target: [f64; DOF], dt: f64) {
        let dt = dt.max(1e-6);
        for j in 0..DOF {
            let qd = (q[j] - self.q[j]) / dt;
            self.qdd[j] = (qd - self.qd[j]) / dt;
            self.qd[j] = qd;
            let tqd = (target[j] - self.target_q[j]) / dt;
            self.target_qdd[j] = (tqd - self.target_qd[j]) / dt;
            self.target_qd[j] = tqd;
        }
        self.q = q;
        self.target_q = target;
        self.tcp = [self.tcp_pose(&q), self.tcp[0], self.tcp[1]];
        self.target_tcp = [
            self.tcp_pose(&target),
            self.target_tcp[0],
            self.target_tcp[1],
        ];
        self.elbow = [self.elbow_position(&q), self.elbow[0]];
    }

    /// Marks the arm at rest after a stop (speeds zero, histories at the pose).
    pub fn settle(&mut self) {
        self.halt();
        let p = self.tcp_pose(&self.q);
        self.tcp = [p; 3];
        self.target_tcp = [p; 3];
        let e = self.elbow_position(&self.q);
        self.elbow = [e; 2];
    }

    fn powered(&self) -> bool {
        matches!(
            self.robot_mode,
            ROBOT_MODE_POWER_ON | ROBOT_MODE_IDLE | ROBOT_MODE_RUNNING | 6
        )
    }

    /// `robot_status_bits`: bit 0 power on, bit 1 program running.
    pub fn robot_status_bits(&self) -> u32 {
        u32::from(self.powered()) | (u32::from(self.runtime_state == RUNTIME_PLAYING) << 1)
    }

    /// `safety_status_bits`: bit 0 normal, bit 2 protective stop, bit 10 stopped due to safety.
    pub fn safety_status_bits(&self) -> u32 {
        match self.safety_mode {
            SAFETY_MODE_NORMAL => 1,
            SAFETY_MODE_PROTECTIVE_STOP => (1 << 2) | (1 << 10),
            _ => 0,
        }
    }

    fn joint_mode(&self) -> i32 {
        match self.robot_mode {
            ROBOT_MODE_RUNNING => JOINT_MODE_RUNNING,
            ROBOT_MODE_IDLE => JOINT_MODE_IDLE,
            ROBOT_MODE_POWER_ON => JOINT_MODE_BOOTING,
            _ => JOINT_MODE_POWER_OFF,
        }
    }

    /// The value of an output field now (`None`: not readable).
    pub fn output(&self, f: Field) -> Option<Value> {
        use Value::*;
        let on = self.powered();
        let zero6 = Vector6d([0.0; 6]);
        let d = |t: &[[f64; 6]; 3], k: usize| -> [f64; 6] {
            core::array::from_fn(|j| match k {
                1 => (t[0][j] - t[1][j]) / self.period,
                _ => (t[0][j] - 2.0 * t[1][j] + t[2][j]) / (self.period * self.period),
            })
        };
        let analog = |i: usize| {
            if self.analog_out_voltage & (1 << i) != 0 {
                10.0 * self.analog_out_ratio[i]
            } else {
                0.004 + 0.016 * self.analog_out_ratio[i]
            }
        };
        let tcp_force = if self.ft_from_rtde {
            self.external_ft
        } else {
            [0.0; 6]
        };
        let speed = d(&self.tcp, 1);
        let accel_g = {
            // The accelerometer reads the specific force (gravity's reaction) in the tool frame.
            let r = pose_of(&self.tcp[0]).rotation;
            let g = r.inverse() * Vector3::new(self.gravity[0], self.gravity[1], self.gravity[2]);
            [g.x, g.y, g.z]
        };
        Some(match f {
            Field::Timestamp => Double(self.now_s()),
            Field::TargetQ => Vector6d(self.target_q),
            Field::TargetQd => Vector6d(self.target_qd),
            Field::TargetQdd => Vector6d(self.target_qdd),
            Field::TargetCurrent
            | Field::TargetMoment
            | Field::ActualCurrent
            | Field::ActualCurrentWindow
            | Field::ActualCurrentAsTorque
            | Field::JointControlOutput => zero6,
            Field::ActualQ => Vector6d(self.q),
            Field::ActualQd => Vector6d(self.qd),
            Field::ActualTcpPose => Vector6d(self.tcp[0]),
            Field::ActualTcpSpeed => Vector6d(speed),
            Field::ActualTcpForce => Vector6d(tcp_force),
            Field::TargetTcpPose => Vector6d(self.target_tcp[0]),
            Field::TargetTcpSpeed => Vector6d(d(&self.target_tcp, 1)),
            Field::TcpOffset => Vector6d(self.tcp_offset),
            Field::ActualTcpAcceleration => Vector6d(d(&self.tcp, 2)),
            Field::TargetTcpAcceleration => Vector6d(d(&self.target_tcp, 2)),
            Field::ActualDigitalInputBits | Field::ActualConfigurableDigitalInputBits => Uint64(0),
            Field::JointTemperatures => Vector6d([if on { JOINT_TEMPERATURE_C } else { 25.0 }; 6]),
            Field::ActualExecutionTime => Double(self.execution_ms),
            Field::TargetExecutionTime => Double(self.period * 1000.0),
            Field::RobotMode => Int32(self.robot_mode),
            Field::JointMode => Vector6Int32([self.joint_mode(); 6]),
            Field::SafetyMode | Field::SafetyStatus => Int32(self.safety_mode),
            Field::ActualToolAccelerometer => Vector3d(accel_g),
            Field::SpeedScaling => Double(self.speed_scaling()),
            Field::TargetSpeedFraction => Double(self.slider),
            Field::ActualMomentum => Double(
                self.payload
                    * (speed[0] * speed[0] + speed[1] * speed[1] + speed[2] * speed[2]).sqrt(),
            ),
            Field::ActualMainVoltage => Double(BUS_VOLTAGE_V),
            Field::ActualRobotVoltage => Double(if on { BUS_VOLTAGE_V } else { 0.0 }),
            Field::ActualRobotCurrent => Double(0.0),
            Field::ActualJointVoltage => Vector6d([if on { BUS_VOLTAGE_V } else { 0.0 }; 6]),
            Field::ActualDigitalOutputBits => Uint64(self.digital_out),
            Field::ActualConfigurableDigitalOutputBits => Uint64((self.digital_out >> 8) & 0xff),
            Field::RuntimeState => Uint32(self.runtime_state),
            Field::ElbowPosition => Vector3d(self.elbow[0]),
            Field::ElbowVelocity => Vector3d(core::array::from_fn(|j| {
                (self.elbow[0][j] - self.elbow[1][j]) / self.period
            })),
            Field::RobotStatusBits => Uint32(self.robot_status_bits()),
            Field::SafetyStatusBits => Uint32(self.safety_status_bits()),
            Field::AnalogIoTypes => Uint32(u32::from(self.analog_out_voltage & 0b11) << 2),
            Field::StandardAnalogInput0 | Field::StandardAnalogInput1 => Double(0.0),
            Field::StandardAnalogOutput0 => Double(analog(0)),
            Field::StandardAnalogOutput1 => Double(analog(1)),
            Field::IoCurrent => Double(0.0),
            Field::OutputBitRegisters0To31 | Field::OutputBitRegisters32To63 => Uint32(0),
            Field::ActualRobotEnergyConsumed | Field::ActualRobotBrakingEnergyDissipated => {
                Double(0.0)
            }
            Field::Encoder0Raw | Field::Encoder1Raw => Int32(0),
            Field::Euromap67InputBits | Field::Euromap67OutputBits => Uint32(0),
            Field::Euromap6724vVoltage | Field::Euromap6724vCurrent => Double(0.0),
            Field::ToolMode | Field::ToolAnalogInputTypes => Uint32(0),
            Field::ToolAnalogInput0 | Field::ToolAnalogInput1 => Double(0.0),
            Field::ToolOutputVoltage => Int32(self.tool_voltage),
            Field::ToolOutputCurrent => Double(0.0),
            Field::ToolTemperature => Double(if on { JOINT_TEMPERATURE_C } else { 25.0 }),
            Field::ToolOutputMode
            | Field::ToolDigitalOutput0Mode
            | Field::ToolDigitalOutput1Mode => Uint8(0),
            Field::TcpForceScalar => Double(
                (tcp_force[0] * tcp_force[0]
                    + tcp_force[1] * tcp_force[1]
                    + tcp_force[2] * tcp_force[2])
                    .sqrt(),
            ),
            Field::JointPositionDeviationRatio | Field::CollisionDetectionRatio => Double(0.0),
            Field::JointPositionDeviationRatios | Field::CollisionDetectionRatios => zero6,
            Field::FtRawWrench => Vector6d(tcp_force),
            Field::WrenchCalcFromCurrents => zero6,
            Field::Payload => Double(self.payload),
            Field::PayloadCog => Vector3d(self.payload_cog),
            Field::PayloadInertia => Vector6d(self.payload_inertia),
            Field::ScriptControlLine => Uint32(0),
            Field::TimeScaleSource => Int32(0),
            Field::TargetGravity => Vector3d(self.gravity),
            Field::TargetBaseAcceleration | Field::TargetBaseWrench => zero6,
            Field::ControlStep => Uint64((self.now_s() / self.period) as u64),
            Field::InputBitRegisters0To31 => Uint32(self.in_bits as u32),
            Field::InputBitRegisters32To63 => Uint32((self.in_bits >> 32) as u32),
            Field::InputBitRegister(i) => Bool(self.in_bits >> i & 1 == 1),
            Field::InputIntRegister(i) => Int32(*self.in_int.get(usize::from(i))?),
            Field::InputDoubleRegister(i) => Double(*self.in_double.get(usize::from(i))?),
            Field::OutputBitRegister(_) => Bool(false),
            Field::OutputIntRegister(_) => Int32(0),
            Field::OutputDoubleRegister(_) => Double(0.0),
            _ => return None,
        })
    }

    /// Applies one input recipe's values (the masks of the same package first).
    pub fn apply_inputs(&mut self, values: &[(Field, Value)]) {
        let get = |f: Field| values.iter().find(|(g, _)| *g == f).map(|(_, v)| *v);
        let byte = |f: Field| get(f).and_then(|v| v.as_i64()).map(|v| v as u64 & 0xff);
        if let (Some(mask), Some(frac)) = (
            get(Field::SpeedSliderMask).and_then(|v| v.as_i64()),
            get(Field::SpeedSliderFraction).and_then(|v| v.as_f64()),
        ) && mask & 1 == 1
            && frac.is_finite()
        {
            self.slider = frac.clamp(0.0, 1.0);
        }
        for (mask_f, val_f, shift, width) in [
            (
                Field::StandardDigitalOutputMask,
                Field::StandardDigitalOutput,
                0,
                8,
            ),
            (
                Field::ConfigurableDigitalOutputMask,
                Field::ConfigurableDigitalOutput,
                8,
                8,
            ),
            (
                Field::ToolDigitalOutputMask,
                Field::ToolDigitalOutput,
                16,
                2,
            ),
        ] {
            if let (Some(mask), Some(val)) = (byte(mask_f), byte(val_f)) {
                let m = (mask & ((1 << width) - 1)) << shift;
                self.digital_out = (self.digital_out & !m) | ((val << shift) & m);
            }
        }
        if let Some(mask) = byte(Field::StandardAnalogOutputMask) {
            if let Some(t) = byte(Field::StandardAnalogOutputType) {
                let m = (mask & 0b11) as u8;
                self.analog_out_voltage = (self.analog_out_voltage & !m) | (t as u8 & m);
            }
            for (i, f) in [
                Field::StandardAnalogOutputRatio0,
                Field::StandardAnalogOutputRatio1,
            ]
            .into_iter()
            .enumerate()
            {
                if mask & (1 << i) != 0
                    && let Some(v) = get(f).and_then(|v| v.as_f64())
                    && v.is_finite()
                {
                    self.analog_out_ratio[i] = v.clamp(0.0, 1.0);
                }
            }
        }
        for (f, v) in values {
            match (*f, *v) {
                (Field::InputBitRegisters0To31, Value::Uint32(x)) => {
                    self.in_bits = (self.in_bits & !0xffff_ffff) | u128::from(x);
                }
                (Field::InputBitRegisters32To63, Value::Uint32(x)) => {
                    self.in_bits = (self.in_bits & !(0xffff_ffff << 32)) | (u128::from(x) << 32);
                }
                (Field::InputBitRegister(i), Value::Bool(b)) if i < 128 => {
                    self.in_bits = (self.in_bits & !(1 << i)) | (u128::from(b) << i);
                }
                (Field::InputIntRegister(i), Value::Int32(x)) => {
                    if let Some(r) = self.in_int.get_mut(usize::from(i)) {
                        *r = x;
                    }
                }
                (Field::InputDoubleRegister(i), Value::Double(x)) => {
                    if let Some(r) = self.in_double.get_mut(usize::from(i)) {
                        *r = x;
                    }
                }
                (Field::ExternalForceTorque, Value::Vector6d(w)) => self.external_ft = w,
                _ => {}
            }
        }
    }

    /// The program's state as the dashboard's `programState` names it.
    pub fn program_state_name(&self) -> &'static str {
        match self.runtime_state {
            RUNTIME_PLAYING => "PLAYING",
            RUNTIME_PAUSED => "PAUSED",
            _ => "STOPPED",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tcp_is_fk_times_the_offset() {
        let q = [0.3, -1.2, 1.0, -0.5, 1.4, 0.2];
        let mut r = Robot::new(500, q, ROBOT_MODE_RUNNING);
        let flange = r.tcp_pose(&q);
        r.tcp_offset = [0.0, 0.0, 0.1, 0.0, 0.0, 0.0];
        let tool = r.tcp_pose(&q);
        // 10 cm along the flange's z axis.
        let dz = ((0..3).map(|i| (tool[i] - flange[i]).powi(2)).sum::<f64>()).sqrt();
        assert!((dz - 0.1).abs() < 1e-6, "{dz}");
        assert!((0..3).all(|i| (tool[3 + i] - flange[3 + i]).abs() < 1e-9));
    }

    #[test]
    fn modes_move_as_a_robots_do() {
        let mut r = Robot::new(125, [0.0; 6], ROBOT_MODE_POWER_OFF);
        assert_eq!(r.output(Field::RobotStatusBits), Some(Value::Uint32(0)));
        r.power_on();
        assert_eq!(r.robot_mode, ROBOT_MODE_POWER_ON);
        r.brake_release();
        std::thread::sleep(std::time::Duration::from_secs_f64(POWER_ON_S + 0.05));
        r.poll();
        assert_eq!(r.robot_mode, ROBOT_MODE_IDLE);
        std::thread::sleep(std::time::Duration::from_secs_f64(BRAKE_RELEASE_S));
        r.poll();
        assert_eq!(r.robot_mode, ROBOT_MODE_RUNNING);
        assert_eq!(r.output(Field::RobotStatusBits), Some(Value::Uint32(1)));
        r.power_off();
        assert_eq!(r.robot_mode, ROBOT_MODE_POWER_OFF);
    }

    #[test]
    fn inputs_take_effect_through_their_masks() {
        let mut r = Robot::new(500, [0.0; 6], ROBOT_MODE_RUNNING);
        r.apply_inputs(&[
            (Field::SpeedSliderMask, Value::Uint32(0)),
            (Field::SpeedSliderFraction, Value::Double(0.2)),
        ]);
        assert_eq!(r.slider, 1.0);
        r.apply_inputs(&[
            (Field::SpeedSliderMask, Value::Uint32(1)),
            (Field::SpeedSliderFraction, Value::Double(0.2)),
            (Field::StandardDigitalOutputMask, Value::Uint8(0b101)),
            (Field::StandardDigitalOutput, Value::Uint8(0xff)),
            (Field::ToolDigitalOutputMask, Value::Uint8(0b11)),
            (Field::ToolDigitalOutput, Value::Uint8(0b10)),
            (Field::InputBitRegister(70), Value::Bool(true)),
            (Field::InputIntRegister(24), Value::Int32(-7)),
        ]);
        assert_eq!(r.output(Field::SpeedScaling), Some(Value::Double(0.2)));
        assert_eq!(
            r.output(Field::ActualDigitalOutputBits),
            Some(Value::Uint64(0b101 | (0b10 << 16)))
        );
        assert_eq!(
            r.output(Field::InputBitRegister(70)),
            Some(Value::Bool(true))
        );
        assert_eq!(
            r.output(Field::InputBitRegisters32To63),
            Some(Value::Uint32(0))
        );
        assert_eq!(
            r.output(Field::InputIntRegister(24)),
            Some(Value::Int32(-7))
        );
        assert_eq!(r.output(Field::SpeedSliderMask), None);
    }

    #[test]
    fn every_readable_field_has_a_value_of_its_type() {
        let r = Robot::new(500, [0.1; 6], ROBOT_MODE_RUNNING);
        for f in Field::ALL.iter().filter(|f| f.readable()) {
            let v = r.output(*f).unwrap_or_else(|| panic!("{f}"));
            assert_eq!(v.ty(), f.ty(), "{f}");
        }
    }
}
