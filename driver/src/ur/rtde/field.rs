//! The RTDE field catalogue: every name of UR's RTDE guide (e-Series 5.x
//! and its later additions), its type, and whether it can be read (an
//! output recipe), written (an input recipe) or both; and [`Value`], one
//! field's value with its big-endian encoding.
//!
//! The list is the guide's field tables; it was cross-checked against the
//! table URCL's own test RTDE server keeps (`tests/fake_rtde_server.cpp`).
//! The general-purpose registers are indexed variants: bits 64–127 by name
//! (bits 0–63 only through the two `UINT32` words), integers and doubles
//! 0–47.

use core::fmt;

/// An RTDE data type, by the name the setup reply gives it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum FieldType {
    /// `BOOL`, 1 byte.
    Bool,
    /// `UINT8`, 1 byte.
    Uint8,
    /// `UINT32`, 4 bytes.
    Uint32,
    /// `UINT64`, 8 bytes.
    Uint64,
    /// `INT32`, 4 bytes.
    Int32,
    /// `DOUBLE`, 8 bytes.
    Double,
    /// `VECTOR3D`, 3 × `f64`.
    Vector3d,
    /// `VECTOR6D`, 6 × `f64`.
    Vector6d,
    /// `VECTOR6INT32`, 6 × `i32`.
    Vector6Int32,
    /// `VECTOR6UINT32`, 6 × `u32`.
    Vector6Uint32,
}

impl FieldType {
    const ALL: [FieldType; 10] = [
        FieldType::Bool,
        FieldType::Uint8,
        FieldType::Uint32,
        FieldType::Uint64,
        FieldType::Int32,
        FieldType::Double,
        FieldType::Vector3d,
        FieldType::Vector6d,
        FieldType::Vector6Int32,
        FieldType::Vector6Uint32,
    ];

    /// The name in setup replies, e.g. `"VECTOR6D"`.
    pub const fn name(self) -> &'static str {
        match self {
            FieldType::Bool => "BOOL",
            FieldType::Uint8 => "UINT8",
            FieldType::Uint32 => "UINT32",
            FieldType::Uint64 => "UINT64",
            FieldType::Int32 => "INT32",
            FieldType::Double => "DOUBLE",
            FieldType::Vector3d => "VECTOR3D",
            FieldType::Vector6d => "VECTOR6D",
            FieldType::Vector6Int32 => "VECTOR6INT32",
            FieldType::Vector6Uint32 => "VECTOR6UINT32",
        }
    }

    /// Bytes in a data package.
    pub const fn size(self) -> usize {
        match self {
            FieldType::Bool | FieldType::Uint8 => 1,
            FieldType::Uint32 | FieldType::Int32 => 4,
            FieldType::Uint64 | FieldType::Double => 8,
            FieldType::Vector3d => 24,
            FieldType::Vector6d => 48,
            FieldType::Vector6Int32 | FieldType::Vector6Uint32 => 24,
        }
    }

    /// The type named `s`, if any.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == s)
    }
}

/// Which recipes a field may appear in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// Output recipes only: the robot reports it.
    Read,
    /// Input recipes only: the client sets it.
    Write,
    /// Both: an input register the client writes and can read back.
    ReadWrite,
}

/// Lowest index of `input_bit_register_X` / `output_bit_register_X` (bits
/// 0–63 are reached through the `…bit_registers0_to_31` / `32_to_63` words).
pub const BIT_REGISTER_FIRST: u8 = 64;
/// Number of named bit registers (64–127).
pub const BIT_REGISTERS: usize = 64;
/// Number of integer and of double registers of each direction (0–47).
pub const WORD_REGISTERS: usize = 48;

macro_rules! indexed {
    ($prefix:literal; $($n:literal)*) => { [$(concat!($prefix, $n)),*] };
}

const IN_BIT: [&str; BIT_REGISTERS] = indexed!("input_bit_register_";
    64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89 90 91 92 93 94 95
    96 97 98 99 100 101 102 103 104 105 106 107 108 109 110 111 112 113 114 115 116 117 118 119 120
    121 122 123 124 125 126 127);
const OUT_BIT: [&str; BIT_REGISTERS] = indexed!("output_bit_register_";
    64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89 90 91 92 93 94 95
    96 97 98 99 100 101 102 103 104 105 106 107 108 109 110 111 112 113 114 115 116 117 118 119 120
    121 122 123 124 125 126 127);
const IN_INT: [&str; WORD_REGISTERS] = indexed!("input_int_register_";
    0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34
    35 36 37 38 39 40 41 42 43 44 45 46 47);
const OUT_INT: [&str; WORD_REGISTERS] = indexed!("output_int_register_";
    0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34
    35 36 37 38 39 40 41 42 43 44 45 46 47);
const IN_DOUBLE: [&str; WORD_REGISTERS] = indexed!("input_double_register_";
    0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34
    35 36 37 38 39 40 41 42 43 44 45 46 47);
const OUT_DOUBLE: [&str; WORD_REGISTERS] = indexed!("output_double_register_";
    0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34
    35 36 37 38 39 40 41 42 43 44 45 46 47);

macro_rules! catalogue {
    ($( #[doc = $doc:literal] $var:ident = $name:literal, $ty:ident, $acc:ident; )*) => {
        /// An RTDE field: a name of UR's RTDE guide.
        ///
        /// The registers carry their index: [`Field::InputBitRegister`]`(64..=127)`,
        /// the others `0..=47` (checked by [`Field::from_name`]; an index out of
        /// range has no name and is refused by [`Field::name`] callers as
        /// `BadName`).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[non_exhaustive]
        pub enum Field {
            $( #[doc = $doc] $var, )*
            /// `input_bit_register_X`, BOOL, X in 64..=127 (read and write).
            InputBitRegister(u8),
            /// `input_int_register_X`, INT32, X in 0..=47 (read and write).
            InputIntRegister(u8),
            /// `input_double_register_X`, DOUBLE, X in 0..=47 (read and write).
            InputDoubleRegister(u8),
            /// `output_bit_register_X`, BOOL, X in 64..=127 (read; set by the robot's program).
            OutputBitRegister(u8),
            /// `output_int_register_X`, INT32, X in 0..=47 (read).
            OutputIntRegister(u8),
            /// `output_double_register_X`, DOUBLE, X in 0..=47 (read).
            OutputDoubleRegister(u8),
        }

        const NAMED: &[Field] = &[$(Field::$var),*];

        impl Field {
            const fn named(self) -> Option<(&'static str, FieldType, Access)> {
                match self {
                    $( Field::$var => Some(($name, FieldType::$ty, Access::$acc)), )*
                    _ => None,
                }
            }
        }
    };
}

catalogue! {
    /// `timestamp`, DOUBLE: seconds since the controller started.
    Timestamp = "timestamp", Double, Read;
    /// `target_q`, VECTOR6D: joint position targets, rad.
    TargetQ = "target_q", Vector6d, Read;
    /// `target_qd`, VECTOR6D: joint speed targets, rad/s.
    TargetQd = "target_qd", Vector6d, Read;
    /// `target_qdd`, VECTOR6D: joint acceleration targets, rad/s².
    TargetQdd = "target_qdd", Vector6d, Read;
    /// `target_current`, VECTOR6D: joint current targets, A.
    TargetCurrent = "target_current", Vector6d, Read;
    /// `target_moment`, VECTOR6D: joint torque targets, Nm.
    TargetMoment = "target_moment", Vector6d, Read;
    /// `actual_q`, VECTOR6D: measured joint positions, rad.
    ActualQ = "actual_q", Vector6d, Read;
    /// `actual_qd`, VECTOR6D: measured joint speeds, rad/s.
    ActualQd = "actual_qd", Vector6d, Read;
    /// `actual_current`, VECTOR6D: measured joint currents, A.
    ActualCurrent = "actual_current", Vector6d, Read;
    /// `actual_current_window`, VECTOR6D: the current window of each joint, A.
    ActualCurrentWindow = "actual_current_window", Vector6d, Read;
    /// `actual_current_as_torque`, VECTOR6D: measured currents as torques, Nm.
    ActualCurrentAsTorque = "actual_current_as_torque", Vector6d, Read;
    /// `joint_control_output`, VECTOR6D: joint control currents, A.
    JointControlOutput = "joint_control_output", Vector6d, Read;
    /// `actual_TCP_pose`, VECTOR6D: tool pose (x, y, z, rx, ry, rz), m and rad (rotation vector).
    ActualTcpPose = "actual_TCP_pose", Vector6d, Read;
    /// `actual_TCP_speed`, VECTOR6D: tool speed, m/s and rad/s.
    ActualTcpSpeed = "actual_TCP_speed", Vector6d, Read;
    /// `actual_TCP_force`, VECTOR6D: generalised force at the tool, N and Nm.
    ActualTcpForce = "actual_TCP_force", Vector6d, Read;
    /// `target_TCP_pose`, VECTOR6D: target tool pose.
    TargetTcpPose = "target_TCP_pose", Vector6d, Read;
    /// `target_TCP_speed`, VECTOR6D: target tool speed.
    TargetTcpSpeed = "target_TCP_speed", Vector6d, Read;
    /// `tcp_offset`, VECTOR6D: the active tool centre point, flange frame.
    TcpOffset = "tcp_offset", Vector6d, Read;
    /// `actual_TCP_acceleration`, VECTOR6D: tool acceleration, m/s² and rad/s².
    ActualTcpAcceleration = "actual_TCP_acceleration", Vector6d, Read;
    /// `target_TCP_acceleration`, VECTOR6D: target tool acceleration.
    TargetTcpAcceleration = "target_TCP_acceleration", Vector6d, Read;
    /// `actual_digital_input_bits`, UINT64: standard (0–7), configurable (8–15), tool (16–17) inputs.
    ActualDigitalInputBits = "actual_digital_input_bits", Uint64, Read;
    /// `actual_configurable_digital_input_bits`, UINT64: configurable inputs.
    ActualConfigurableDigitalInputBits = "actual_configurable_digital_input_bits", Uint64, Read;
    /// `joint_temperatures`, VECTOR6D: °C.
    JointTemperatures = "joint_temperatures", Vector6d, Read;
    /// `actual_execution_time`, DOUBLE: the real-time thread's execution time, ms.
    ActualExecutionTime = "actual_execution_time", Double, Read;
    /// `target_execution_time`, DOUBLE: the real-time thread's time budget, ms.
    TargetExecutionTime = "target_execution_time", Double, Read;
    /// `robot_mode`, INT32 (3 POWER_OFF, 4 POWER_ON, 5 IDLE, 7 RUNNING).
    RobotMode = "robot_mode", Int32, Read;
    /// `joint_mode`, VECTOR6INT32: each joint's control mode (253 RUNNING, 255 IDLE, 239 POWER_OFF).
    JointMode = "joint_mode", Vector6Int32, Read;
    /// `safety_mode`, INT32 (1 NORMAL, 3 PROTECTIVE_STOP).
    SafetyMode = "safety_mode", Int32, Read;
    /// `safety_status`, INT32: as `safety_mode`, with the three-position-enabling states.
    SafetyStatus = "safety_status", Int32, Read;
    /// `actual_tool_accelerometer`, VECTOR3D: tool accelerometer, tool frame, m/s².
    ActualToolAccelerometer = "actual_tool_accelerometer", Vector3d, Read;
    /// `speed_scaling`, DOUBLE: the speed slider × scaling, 0..1.
    SpeedScaling = "speed_scaling", Double, Read;
    /// `target_speed_fraction`, DOUBLE: the speed slider, 0..1.
    TargetSpeedFraction = "target_speed_fraction", Double, Read;
    /// `actual_momentum`, DOUBLE: norm of the Cartesian linear momentum, kg·m/s.
    ActualMomentum = "actual_momentum", Double, Read;
    /// `actual_main_voltage`, DOUBLE: safety board main voltage, V.
    ActualMainVoltage = "actual_main_voltage", Double, Read;
    /// `actual_robot_voltage`, DOUBLE: robot voltage (48 V when powered), V.
    ActualRobotVoltage = "actual_robot_voltage", Double, Read;
    /// `actual_robot_current`, DOUBLE: robot current, A.
    ActualRobotCurrent = "actual_robot_current", Double, Read;
    /// `actual_joint_voltage`, VECTOR6D: joint voltages, V.
    ActualJointVoltage = "actual_joint_voltage", Vector6d, Read;
    /// `actual_digital_output_bits`, UINT64: standard (0–7), configurable (8–15), tool (16–17) outputs.
    ActualDigitalOutputBits = "actual_digital_output_bits", Uint64, Read;
    /// `actual_configurable_digital_output_bits`, UINT64: configurable outputs.
    ActualConfigurableDigitalOutputBits = "actual_configurable_digital_output_bits", Uint64, Read;
    /// `runtime_state`, UINT32 (1 STOPPED, 2 PLAYING, 4 PAUSED).
    RuntimeState = "runtime_state", Uint32, Read;
    /// `elbow_position`, VECTOR3D: elbow position, base frame, m.
    ElbowPosition = "elbow_position", Vector3d, Read;
    /// `elbow_velocity`, VECTOR3D: elbow velocity, base frame, m/s.
    ElbowVelocity = "elbow_velocity", Vector3d, Read;
    /// `robot_status_bits`, UINT32: bit 0 power on, 1 program running, 2 teach button, 3 power button.
    RobotStatusBits = "robot_status_bits", Uint32, Read;
    /// `safety_status_bits`, UINT32: bit 0 normal, 1 reduced, 2 protective stop, … 10 stopped due to safety.
    SafetyStatusBits = "safety_status_bits", Uint32, Read;
    /// `analog_io_types`, UINT32: bits 0–1 inputs, 2–3 outputs; 0 current, 1 voltage.
    AnalogIoTypes = "analog_io_types", Uint32, Read;
    /// `standard_analog_input0`, DOUBLE: A or V.
    StandardAnalogInput0 = "standard_analog_input0", Double, Read;
    /// `standard_analog_input1`, DOUBLE: A or V.
    StandardAnalogInput1 = "standard_analog_input1", Double, Read;
    /// `standard_analog_output0`, DOUBLE: A or V.
    StandardAnalogOutput0 = "standard_analog_output0", Double, Read;
    /// `standard_analog_output1`, DOUBLE: A or V.
    StandardAnalogOutput1 = "standard_analog_output1", Double, Read;
    /// `io_current`, DOUBLE: I/O current, A.
    IoCurrent = "io_current", Double, Read;
    /// `output_bit_registers0_to_31`, UINT32: output bit registers 0–31.
    OutputBitRegisters0To31 = "output_bit_registers0_to_31", Uint32, Read;
    /// `output_bit_registers32_to_63`, UINT32: output bit registers 32–63.
    OutputBitRegisters32To63 = "output_bit_registers32_to_63", Uint32, Read;
    /// `actual_robot_energy_consumed`, DOUBLE: J since power-on.
    ActualRobotEnergyConsumed = "actual_robot_energy_consumed", Double, Read;
    /// `actual_robot_braking_energy_dissipated`, DOUBLE: J since power-on.
    ActualRobotBrakingEnergyDissipated = "actual_robot_braking_energy_dissipated", Double, Read;
    /// `encoder0_raw`, INT32: raw tick count of encoder 0.
    Encoder0Raw = "encoder0_raw", Int32, Read;
    /// `encoder1_raw`, INT32: raw tick count of encoder 1.
    Encoder1Raw = "encoder1_raw", Int32, Read;
    /// `euromap67_input_bits`, UINT32.
    Euromap67InputBits = "euromap67_input_bits", Uint32, Read;
    /// `euromap67_output_bits`, UINT32.
    Euromap67OutputBits = "euromap67_output_bits", Uint32, Read;
    /// `euromap67_24V_voltage`, DOUBLE: V.
    Euromap6724vVoltage = "euromap67_24V_voltage", Double, Read;
    /// `euromap67_24V_current`, DOUBLE: A.
    Euromap6724vCurrent = "euromap67_24V_current", Double, Read;
    /// `tool_mode`, UINT32: the tool's mode.
    ToolMode = "tool_mode", Uint32, Read;
    /// `tool_analog_input_types`, UINT32: bits 0–1; 0 current, 1 voltage.
    ToolAnalogInputTypes = "tool_analog_input_types", Uint32, Read;
    /// `tool_analog_input0`, DOUBLE: A or V.
    ToolAnalogInput0 = "tool_analog_input0", Double, Read;
    /// `tool_analog_input1`, DOUBLE: A or V.
    ToolAnalogInput1 = "tool_analog_input1", Double, Read;
    /// `tool_output_voltage`, INT32: V (0, 12 or 24).
    ToolOutputVoltage = "tool_output_voltage", Int32, Read;
    /// `tool_output_current`, DOUBLE: A.
    ToolOutputCurrent = "tool_output_current", Double, Read;
    /// `tool_temperature`, DOUBLE: °C.
    ToolTemperature = "tool_temperature", Double, Read;
    /// `tool_output_mode`, UINT8: the tool's output mode.
    ToolOutputMode = "tool_output_mode", Uint8, Read;
    /// `tool_digital_output0_mode`, UINT8.
    ToolDigitalOutput0Mode = "tool_digital_output0_mode", Uint8, Read;
    /// `tool_digital_output1_mode`, UINT8.
    ToolDigitalOutput1Mode = "tool_digital_output1_mode", Uint8, Read;
    /// `tcp_force_scalar`, DOUBLE: norm of the TCP force, N.
    TcpForceScalar = "tcp_force_scalar", Double, Read;
    /// `joint_position_deviation_ratio`, DOUBLE: 1.0 triggers a position-deviation protective stop.
    JointPositionDeviationRatio = "joint_position_deviation_ratio", Double, Read;
    /// `joint_position_deviation_ratios`, VECTOR6D: the same per joint.
    JointPositionDeviationRatios = "joint_position_deviation_ratios", Vector6d, Read;
    /// `collision_detection_ratio`, DOUBLE: 1.0 triggers a collision protective stop.
    CollisionDetectionRatio = "collision_detection_ratio", Double, Read;
    /// `collision_detection_ratios`, VECTOR6D: the same per joint.
    CollisionDetectionRatios = "collision_detection_ratios", Vector6d, Read;
    /// `ft_raw_wrench`, VECTOR6D: raw force-torque measurement, flange frame.
    FtRawWrench = "ft_raw_wrench", Vector6d, Read;
    /// `wrench_calc_from_currents`, VECTOR6D: wrench estimated from the joint currents.
    WrenchCalcFromCurrents = "wrench_calc_from_currents", Vector6d, Read;
    /// `payload`, DOUBLE: payload mass, kg.
    Payload = "payload", Double, Read;
    /// `payload_cog`, VECTOR3D: payload centre of gravity, flange frame, m.
    PayloadCog = "payload_cog", Vector3d, Read;
    /// `payload_inertia`, VECTOR6D: payload inertia (Ixx, Iyy, Izz, Ixy, Ixz, Iyz), kg·m².
    PayloadInertia = "payload_inertia", Vector6d, Read;
    /// `script_control_line`, UINT32: the line of the running script.
    ScriptControlLine = "script_control_line", Uint32, Read;
    /// `time_scale_source`, INT32: what scales the speed (0: nothing).
    TimeScaleSource = "time_scale_source", Int32, Read;
    /// `target_gravity`, VECTOR3D: the gravity direction the controller uses, base frame, m/s².
    TargetGravity = "target_gravity", Vector3d, Read;
    /// `target_base_acceleration`, VECTOR6D: acceleration of a moving base.
    TargetBaseAcceleration = "target_base_acceleration", Vector6d, Read;
    /// `control_step`, UINT64: control periods since the controller started.
    ControlStep = "control_step", Uint64, Read;
    /// `target_base_wrench`, VECTOR6D: wrench on a moving base.
    TargetBaseWrench = "target_base_wrench", Vector6d, Read;
    /// `input_bit_registers0_to_31`, UINT32: input bit registers 0–31 (read and write).
    InputBitRegisters0To31 = "input_bit_registers0_to_31", Uint32, ReadWrite;
    /// `input_bit_registers32_to_63`, UINT32: input bit registers 32–63 (read and write).
    InputBitRegisters32To63 = "input_bit_registers32_to_63", Uint32, ReadWrite;
    /// `speed_slider_mask`, UINT32: bit 0 set: `speed_slider_fraction` is applied.
    SpeedSliderMask = "speed_slider_mask", Uint32, Write;
    /// `speed_slider_fraction`, DOUBLE: the speed slider, 0..1.
    SpeedSliderFraction = "speed_slider_fraction", Double, Write;
    /// `standard_digital_output_mask`, UINT8: which standard outputs to set.
    StandardDigitalOutputMask = "standard_digital_output_mask", Uint8, Write;
    /// `standard_digital_output`, UINT8: standard outputs 0–7.
    StandardDigitalOutput = "standard_digital_output", Uint8, Write;
    /// `configurable_digital_output_mask`, UINT8: which configurable outputs to set.
    ConfigurableDigitalOutputMask = "configurable_digital_output_mask", Uint8, Write;
    /// `configurable_digital_output`, UINT8: configurable outputs 0–7.
    ConfigurableDigitalOutput = "configurable_digital_output", Uint8, Write;
    /// `tool_digital_output_mask`, UINT8: which tool outputs to set.
    ToolDigitalOutputMask = "tool_digital_output_mask", Uint8, Write;
    /// `tool_digital_output`, UINT8: tool outputs 0–1.
    ToolDigitalOutput = "tool_digital_output", Uint8, Write;
    /// `standard_analog_output_mask`, UINT8: which analog outputs to set.
    StandardAnalogOutputMask = "standard_analog_output_mask", Uint8, Write;
    /// `standard_analog_output_type`, UINT8: bit per output, 0 current, 1 voltage.
    StandardAnalogOutputType = "standard_analog_output_type", Uint8, Write;
    /// `standard_analog_output_0`, DOUBLE: analog output 0 as a ratio of its range, 0..1.
    StandardAnalogOutputRatio0 = "standard_analog_output_0", Double, Write;
    /// `standard_analog_output_1`, DOUBLE: analog output 1 as a ratio of its range, 0..1.
    StandardAnalogOutputRatio1 = "standard_analog_output_1", Double, Write;
    /// `external_force_torque`, VECTOR6D: an external force-torque sensor's wrench.
    ExternalForceTorque = "external_force_torque", Vector6d, Write;
}

/// Named fields (the registers not counted), plus 2 × 64 bit and 4 × 48 word registers.
pub const FIELD_COUNT: usize = NAMED.len() + 2 * BIT_REGISTERS + 4 * WORD_REGISTERS;

impl Field {
    /// Every field of the catalogue: the named ones in the guide's order, then
    /// the registers (input bits, ints, doubles; output bits, ints, doubles).
    pub const ALL: [Field; FIELD_COUNT] = {
        let mut all = [Field::Timestamp; FIELD_COUNT];
        let mut i = 0;
        while i < NAMED.len() {
            all[i] = NAMED[i];
            i += 1;
        }
        let mut k = 0;
        while k < BIT_REGISTERS {
            all[i] = Field::InputBitRegister(BIT_REGISTER_FIRST + k as u8);
            all[i + BIT_REGISTERS + 2 * WORD_REGISTERS] =
                Field::OutputBitRegister(BIT_REGISTER_FIRST + k as u8);
            i += 1;
            k += 1;
        }
        let mut k = 0;
        while k < WORD_REGISTERS {
            all[i] = Field::InputIntRegister(k as u8);
            all[i + WORD_REGISTERS] = Field::InputDoubleRegister(k as u8);
            all[i + 2 * WORD_REGISTERS + BIT_REGISTERS] = Field::OutputIntRegister(k as u8);
            all[i + 3 * WORD_REGISTERS + BIT_REGISTERS] = Field::OutputDoubleRegister(k as u8);
            i += 1;
            k += 1;
        }
        all
    };

    /// The fields `urplan ur state` and `ur run` subscribe to, in this order.
    pub const STATE: [Field; 7] = [
        Field::Timestamp,
        Field::ActualQ,
        Field::ActualQd,
        Field::TargetQ,
        Field::RobotMode,
        Field::SafetyMode,
        Field::RuntimeState,
    ];

    /// The name in setup requests, e.g. `"actual_q"`; `""` for a register
    /// index outside its range (such a field is not in [`Field::ALL`]).
    pub const fn name(self) -> &'static str {
        if let Some((n, _, _)) = self.named() {
            return n;
        }
        let (table, i): (&[&'static str], usize) = match self {
            Field::InputBitRegister(x) => (&IN_BIT, (x as usize).wrapping_sub(64)),
            Field::OutputBitRegister(x) => (&OUT_BIT, (x as usize).wrapping_sub(64)),
            Field::InputIntRegister(x) => (&IN_INT, x as usize),
            Field::OutputIntRegister(x) => (&OUT_INT, x as usize),
            Field::InputDoubleRegister(x) => (&IN_DOUBLE, x as usize),
            Field::OutputDoubleRegister(x) => (&OUT_DOUBLE, x as usize),
            _ => return "",
        };
        if i < table.len() { table[i] } else { "" }
    }

    /// Its type, as UR's RTDE guide lists it.
    pub const fn ty(self) -> FieldType {
        if let Some((_, t, _)) = self.named() {
            return t;
        }
        match self {
            Field::InputBitRegister(_) | Field::OutputBitRegister(_) => FieldType::Bool,
            Field::InputIntRegister(_) | Field::OutputIntRegister(_) => FieldType::Int32,
            _ => FieldType::Double,
        }
    }

    /// Which recipes it may appear in.
    pub const fn access(self) -> Access {
        if let Some((_, _, a)) = self.named() {
            return a;
        }
        match self {
            Field::InputBitRegister(_)
            | Field::InputIntRegister(_)
            | Field::InputDoubleRegister(_) => Access::ReadWrite,
            _ => Access::Read,
        }
    }

    /// It may appear in an output recipe (the robot reports it).
    pub const fn readable(self) -> bool {
        matches!(self.access(), Access::Read | Access::ReadWrite)
    }

    /// It may appear in an input recipe (the client sets it).
    pub const fn writable(self) -> bool {
        matches!(self.access(), Access::Write | Access::ReadWrite)
    }

    /// The field named `s`, if the catalogue has it (registers with their index in range).
    pub fn from_name(s: &str) -> Option<Self> {
        if let Some(f) = NAMED.iter().copied().find(|f| f.name() == s) {
            return Some(f);
        }
        let index = |prefix: &str, lo: usize, n: usize| -> Option<u8> {
            let digits = s.strip_prefix(prefix)?;
            // No sign, no leading zero (other than "0" itself), only digits.
            if digits.is_empty()
                || !digits.bytes().all(|b| b.is_ascii_digit())
                || (digits.len() > 1 && digits.starts_with('0'))
            {
                return None;
            }
            let v: usize = digits.parse().ok()?;
            (lo..lo + n).contains(&v).then_some(v as u8)
        };
        let bit = BIT_REGISTER_FIRST as usize;
        if let Some(i) = index("input_bit_register_", bit, BIT_REGISTERS) {
            return Some(Field::InputBitRegister(i));
        }
        if let Some(i) = index("output_bit_register_", bit, BIT_REGISTERS) {
            return Some(Field::OutputBitRegister(i));
        }
        if let Some(i) = index("input_int_register_", 0, WORD_REGISTERS) {
            return Some(Field::InputIntRegister(i));
        }
        if let Some(i) = index("output_int_register_", 0, WORD_REGISTERS) {
            return Some(Field::OutputIntRegister(i));
        }
        if let Some(i) = index("input_double_register_", 0, WORD_REGISTERS) {
            return Some(Field::InputDoubleRegister(i));
        }
        index("output_double_register_", 0, WORD_REGISTERS).map(Field::OutputDoubleRegister)
    }
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One field's value, in its RTDE type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// BOOL.
    Bool(bool),
    /// UINT8.
    Uint8(u8),
    /// UINT32.
    Uint32(u32),
    /// UINT64.
    Uint64(u64),
    /// INT32.
    Int32(i32),
    /// DOUBLE.
    Double(f64),
    /// VECTOR3D.
    Vector3d([f64; 3]),
    /// VECTOR6D.
    Vector6d([f64; 6]),
    /// VECTOR6INT32.
    Vector6Int32([i32; 6]),
    /// VECTOR6UINT32.
    Vector6Uint32([u32; 6]),
}

fn be<const N: usize>(b: &[u8], at: usize) -> [u8; N] {
    let mut w = [0u8; N];
    w.copy_from_slice(&b[at..at + N]);
    w
}

impl Value {
    /// Its type.
    pub const fn ty(&self) -> FieldType {
        match self {
            Value::Bool(_) => FieldType::Bool,
            Value::Uint8(_) => FieldType::Uint8,
            Value::Uint32(_) => FieldType::Uint32,
            Value::Uint64(_) => FieldType::Uint64,
            Value::Int32(_) => FieldType::Int32,
            Value::Double(_) => FieldType::Double,
            Value::Vector3d(_) => FieldType::Vector3d,
            Value::Vector6d(_) => FieldType::Vector6d,
            Value::Vector6Int32(_) => FieldType::Vector6Int32,
            Value::Vector6Uint32(_) => FieldType::Vector6Uint32,
        }
    }

    /// The zero of type `t` (`false`, 0, 0.0, zero vectors).
    pub const fn zero(t: FieldType) -> Self {
        match t {
            FieldType::Bool => Value::Bool(false),
            FieldType::Uint8 => Value::Uint8(0),
            FieldType::Uint32 => Value::Uint32(0),
            FieldType::Uint64 => Value::Uint64(0),
            FieldType::Int32 => Value::Int32(0),
            FieldType::Double => Value::Double(0.0),
            FieldType::Vector3d => Value::Vector3d([0.0; 3]),
            FieldType::Vector6d => Value::Vector6d([0.0; 6]),
            FieldType::Vector6Int32 => Value::Vector6Int32([0; 6]),
            FieldType::Vector6Uint32 => Value::Vector6Uint32([0; 6]),
        }
    }

    /// Reads a value of type `t` from the first [`FieldType::size`] bytes of
    /// `b`; `None` if `b` is shorter. A BOOL is any nonzero byte.
    pub fn parse(t: FieldType, b: &[u8]) -> Option<Self> {
        if b.len() < t.size() {
            return None;
        }
        let f = |at| f64::from_be_bytes(be(b, at));
        Some(match t {
            FieldType::Bool => Value::Bool(b[0] != 0),
            FieldType::Uint8 => Value::Uint8(b[0]),
            FieldType::Uint32 => Value::Uint32(u32::from_be_bytes(be(b, 0))),
            FieldType::Uint64 => Value::Uint64(u64::from_be_bytes(be(b, 0))),
            FieldType::Int32 => Value::Int32(i32::from_be_bytes(be(b, 0))),
            FieldType::Double => Value::Double(f(0)),
            FieldType::Vector3d => Value::Vector3d(core::array::from_fn(|j| f(8 * j))),
            FieldType::Vector6d => Value::Vector6d(core::array::from_fn(|j| f(8 * j))),
            FieldType::Vector6Int32 => {
                Value::Vector6Int32(core::array::from_fn(|j| i32::from_be_bytes(be(b, 4 * j))))
            }
            FieldType::Vector6Uint32 => {
                Value::Vector6Uint32(core::array::from_fn(|j| u32::from_be_bytes(be(b, 4 * j))))
            }
        })
    }

    /// Writes the value big-endian into the start of `out`; returns the bytes
    /// written, or `None` if `out` is shorter than its size.
    pub fn emit(&self, out: &mut [u8]) -> Option<usize> {
        let n = self.ty().size();
        let dst = out.get_mut(..n)?;
        let mut put = |at: usize, b: &[u8]| dst[at..at + b.len()].copy_from_slice(b);
        match *self {
            Value::Bool(v) => put(0, &[u8::from(v)]),
            Value::Uint8(v) => put(0, &[v]),
            Value::Uint32(v) => put(0, &v.to_be_bytes()),
            Value::Uint64(v) => put(0, &v.to_be_bytes()),
            Value::Int32(v) => put(0, &v.to_be_bytes()),
            Value::Double(v) => put(0, &v.to_be_bytes()),
            Value::Vector3d(v) => v
                .iter()
                .enumerate()
                .for_each(|(j, x)| put(8 * j, &x.to_be_bytes())),
            Value::Vector6d(v) => v
                .iter()
                .enumerate()
                .for_each(|(j, x)| put(8 * j, &x.to_be_bytes())),
            Value::Vector6Int32(v) => v
                .iter()
                .enumerate()
                .for_each(|(j, x)| put(4 * j, &x.to_be_bytes())),
            Value::Vector6Uint32(v) => v
                .iter()
                .enumerate()
                .for_each(|(j, x)| put(4 * j, &x.to_be_bytes())),
        }
        Some(n)
    }

    /// As `f64` (DOUBLE), if it is one.
    pub const fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Double(v) => Some(v),
            _ => None,
        }
    }

    /// As six `f64` (VECTOR6D), if it is one.
    pub const fn as_vec6(&self) -> Option<[f64; 6]> {
        match *self {
            Value::Vector6d(v) => Some(v),
            _ => None,
        }
    }

    /// An integer value (BOOL, UINT8, UINT32, UINT64, INT32) widened to `i64`
    /// (a UINT64 above `i64::MAX` wraps), if it is one.
    pub const fn as_i64(&self) -> Option<i64> {
        match *self {
            Value::Bool(v) => Some(v as i64),
            Value::Uint8(v) => Some(v as i64),
            Value::Uint32(v) => Some(v as i64),
            Value::Uint64(v) => Some(v as i64),
            Value::Int32(v) => Some(v as i64),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_round_trips_and_is_unique() {
        for (i, f) in Field::ALL.iter().enumerate() {
            let n = f.name();
            assert!(!n.is_empty() && !n.contains(','), "{f:?}");
            assert_eq!(Field::from_name(n), Some(*f), "{n}");
            assert!(Field::ALL[..i].iter().all(|g| g.name() != n), "{n} twice");
        }
        assert_eq!(FIELD_COUNT, Field::ALL.len());
    }

    #[test]
    fn registers_have_the_guides_ranges_and_types() {
        assert_eq!(
            Field::from_name("input_bit_register_64"),
            Some(Field::InputBitRegister(64))
        );
        assert_eq!(Field::from_name("input_bit_register_63"), None);
        assert_eq!(
            Field::from_name("output_int_register_47").unwrap().ty(),
            FieldType::Int32
        );
        assert_eq!(Field::from_name("output_int_register_48"), None);
        assert_eq!(Field::from_name("input_double_register_07"), None);
        assert_eq!(Field::from_name("input_double_register_+7"), None);
        assert_eq!(Field::OutputIntRegister(48).name(), "");
        assert!(Field::InputIntRegister(3).readable() && Field::InputIntRegister(3).writable());
        assert!(Field::OutputIntRegister(3).readable() && !Field::OutputIntRegister(3).writable());
        assert!(!Field::SpeedSliderMask.readable() && Field::SpeedSliderMask.writable());
        assert_eq!(Field::ActualQ.name(), "actual_q");
        assert_eq!(Field::JointMode.ty(), FieldType::Vector6Int32);
    }

    #[test]
    fn values_encode_big_endian_and_parse_back() {
        let mut b = [0u8; 48];
        assert_eq!(Value::Int32(-2).emit(&mut b), Some(4));
        assert_eq!(&b[..4], &[0xff, 0xff, 0xff, 0xfe]);
        assert_eq!(Value::Double(1.0).emit(&mut b), Some(8));
        assert_eq!(&b[..8], &[0x3f, 0xf0, 0, 0, 0, 0, 0, 0]);
        assert_eq!(Value::Bool(true).emit(&mut b[..1]), Some(1));
        assert_eq!(Value::Vector6d([0.0; 6]).emit(&mut b[..47]), None);
        for v in [
            Value::Bool(true),
            Value::Uint8(7),
            Value::Uint32(1 << 31),
            Value::Uint64(u64::MAX),
            Value::Int32(i32::MIN),
            Value::Double(-0.5),
            Value::Vector3d([1.0, 2.0, 3.0]),
            Value::Vector6d([1.0, -2.0, 3.0, 4.5, 5.0, 6.0]),
            Value::Vector6Int32([1, -2, 3, -4, 5, -6]),
            Value::Vector6Uint32([1, 2, 3, 4, 5, u32::MAX]),
        ] {
            let n = v.emit(&mut b).unwrap();
            assert_eq!(Value::parse(v.ty(), &b[..n]), Some(v));
            assert_eq!(Value::parse(v.ty(), &b[..n - 1]), None);
        }
    }
}
