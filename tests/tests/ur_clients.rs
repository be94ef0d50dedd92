//! `urplan ur sim` against UR's own client software, over real TCP on
//! 127.0.0.1 with ephemeral ports:
//!
//! - an RTDE client written from UR's RTDE guide (raw bytes, its own copy of
//!   the guide's field table) that reads every output field and writes every
//!   input, with IN_USE / NOT_FOUND, frequency limits, pause/start and
//!   several clients at once, and URCL's example recipes;
//! - a dashboard session as URCL's dashboard client runs it (power on,
//!   brake release, load, play, pause, stop), RTDE reporting the same modes;
//! - URCL's `external_control.urscript` (the vendored copy) delivered as
//!   URCL delivers it (placeholders and `{% if %}` resolved for the robot's
//!   version, headless: `stop program`, wrapped in `def externalControl():`,
//!   to the primary interface), then driven as URCL's reverse,
//!   trajectory-point and script-command interfaces drive it.

use std::collections::HashMap;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::PathBuf;
use std::thread;
use std::time::{Duration, Instant};
use urplan_core::kinematics::{UR3, forward};
use urplan_core::scenes;
use urplan_driver::ur::primary::{self, VersionMessage};
use urplan_host_sim::ur::sim::{self, ProgramEnd, ProgramSource, SimConfig, SimHandle};

// ---------------------------------------------------------------------------
// The guide's field table, written out here independently of the driver's.

/// Output-only fields of the RTDE guide and their types.
const OUTPUTS: &[(&str, &str)] = &[
    ("timestamp", "DOUBLE"),
    ("target_q", "VECTOR6D"),
    ("target_qd", "VECTOR6D"),
    ("target_qdd", "VECTOR6D"),
    ("target_current", "VECTOR6D"),
    ("target_moment", "VECTOR6D"),
    ("actual_q", "VECTOR6D"),
    ("actual_qd", "VECTOR6D"),
    ("actual_current", "VECTOR6D"),
    ("actual_current_window", "VECTOR6D"),
    ("actual_current_as_torque", "VECTOR6D"),
    ("joint_control_output", "VECTOR6D"),
    ("actual_TCP_pose", "VECTOR6D"),
    ("actual_TCP_speed", "VECTOR6D"),
    ("actual_TCP_force", "VECTOR6D"),
    ("target_TCP_pose", "VECTOR6D"),
    ("target_TCP_speed", "VECTOR6D"),
    ("tcp_offset", "VECTOR6D"),
    ("actual_TCP_acceleration", "VECTOR6D"),
    ("target_TCP_acceleration", "VECTOR6D"),
    ("actual_digital_input_bits", "UINT64"),
    ("actual_configurable_digital_input_bits", "UINT64"),
    ("joint_temperatures", "VECTOR6D"),
    ("actual_execution_time", "DOUBLE"),
    ("target_execution_time", "DOUBLE"),
    ("robot_mode", "INT32"),
    ("joint_mode", "VECTOR6INT32"),
    ("safety_mode", "INT32"),
    ("safety_status", "INT32"),
    ("actual_tool_accelerometer", "VECTOR3D"),
    ("speed_scaling", "DOUBLE"),
    ("target_speed_fraction", "DOUBLE"),
    ("actual_momentum", "DOUBLE"),
    ("actual_main_voltage", "DOUBLE"),
    ("actual_robot_voltage", "DOUBLE"),
    ("actual_robot_current", "DOUBLE"),
    ("actual_joint_voltage", "VECTOR6D"),
    ("actual_digital_output_bits", "UINT64"),
    ("actual_configurable_digital_output_bits", "UINT64"),
    ("runtime_state", "UINT32"),
    ("elbow_position", "VECTOR3D"),
    ("elbow_velocity", "VECTOR3D"),
    ("robot_status_bits", "UINT32"),
    ("safety_status_bits", "UINT32"),
    ("analog_io_types", "UINT32"),
    ("standard_analog_input0", "DOUBLE"),
    ("standard_analog_input1", "DOUBLE"),
    ("standard_analog_output0", "DOUBLE"),
    ("standard_analog_output1", "DOUBLE"),
    ("io_current", "DOUBLE"),
    ("output_bit_registers0_to_31", "UINT32"),
    ("output_bit_registers32_to_63", "UINT32"),
    ("actual_robot_energy_consumed", "DOUBLE"),
    ("actual_robot_braking_energy_dissipated", "DOUBLE"),
    ("encoder0_raw", "INT32"),
    ("encoder1_raw", "INT32"),
    ("euromap67_input_bits", "UINT32"),
    ("euromap67_output_bits", "UINT32"),
    ("euromap67_24V_voltage", "DOUBLE"),
    ("euromap67_24V_current", "DOUBLE"),
    ("tool_mode", "UINT32"),
    ("tool_analog_input_types", "UINT32"),
    ("tool_analog_input0", "DOUBLE"),
    ("tool_analog_input1", "DOUBLE"),
    ("tool_output_voltage", "INT32"),
    ("tool_output_current", "DOUBLE"),
    ("tool_temperature", "DOUBLE"),
    ("tool_output_mode", "UINT8"),
    ("tool_digital_output0_mode", "UINT8"),
    ("tool_digital_output1_mode", "UINT8"),
    ("tcp_force_scalar", "DOUBLE"),
    ("joint_position_deviation_ratio", "DOUBLE"),
    ("joint_position_deviation_ratios", "VECTOR6D"),
    ("collision_detection_ratio", "DOUBLE"),
    ("collision_detection_ratios", "VECTOR6D"),
    ("ft_raw_wrench", "VECTOR6D"),
    ("wrench_calc_from_currents", "VECTOR6D"),
    ("payload", "DOUBLE"),
    ("payload_cog", "VECTOR3D"),
    ("payload_inertia", "VECTOR6D"),
    ("script_control_line", "UINT32"),
    ("time_scale_source", "INT32"),
    ("target_gravity", "VECTOR3D"),
    ("target_base_acceleration", "VECTOR6D"),
    ("control_step", "UINT64"),
    ("target_base_wrench", "VECTOR6D"),
];

/// Input-only fields of the RTDE guide and their types.
const INPUTS: &[(&str, &str)] = &[
    ("speed_slider_mask", "UINT32"),
    ("speed_slider_fraction", "DOUBLE"),
    ("standard_digital_output_mask", "UINT8"),
    ("standard_digital_output", "UINT8"),
    ("configurable_digital_output_mask", "UINT8"),
    ("configurable_digital_output", "UINT8"),
    ("tool_digital_output_mask", "UINT8"),
    ("tool_digital_output", "UINT8"),
    ("standard_analog_output_mask", "UINT8"),
    ("standard_analog_output_type", "UINT8"),
    ("standard_analog_output_0", "DOUBLE"),
    ("standard_analog_output_1", "DOUBLE"),
    ("external_force_torque", "VECTOR6D"),
];

/// The input registers, readable and writable: (name, type).
fn input_registers() -> Vec<(String, &'static str)> {
    let mut v = vec![
        ("input_bit_registers0_to_31".to_string(), "UINT32"),
        ("input_bit_registers32_to_63".to_string(), "UINT32"),
    ];
    v.extend((64..128).map(|i| (format!("input_bit_register_{i}"), "BOOL")));
    v.extend((0..48).map(|i| (format!("input_int_register_{i}"), "INT32")));
    v.extend((0..48).map(|i| (format!("input_double_register_{i}"), "DOUBLE")));
    v
}

/// Every readable field: the outputs, the output registers, the input registers.
fn readable() -> Vec<(String, &'static str)> {
    let mut v: Vec<(String, &str)> = OUTPUTS.iter().map(|(n, t)| (n.to_string(), *t)).collect();
    v.extend((64..128).map(|i| (format!("output_bit_register_{i}"), "BOOL")));
    v.extend((0..48).map(|i| (format!("output_int_register_{i}"), "INT32")));
    v.extend((0..48).map(|i| (format!("output_double_register_{i}"), "DOUBLE")));
    v.extend(input_registers());
    v
}

fn size_of(t: &str) -> usize {
    match t {
        "BOOL" | "UINT8" => 1,
        "UINT32" | "INT32" => 4,
        "UINT64" | "DOUBLE" => 8,
        "VECTOR3D" | "VECTOR6INT32" | "VECTOR6UINT32" => 24,
        "VECTOR6D" => 48,
        other => panic!("type {other}"),
    }
}

// ---------------------------------------------------------------------------
// A minimal RTDE client, from the guide.

/// One decoded field value.
#[derive(Clone, Debug, PartialEq)]
enum V {
    I(i64),
    F(f64),
    Vf(Vec<f64>),
    Vi(Vec<i64>),
}

impl V {
    fn f(&self) -> f64 {
        match self {
            V::F(x) => *x,
            V::I(x) => *x as f64,
            other => panic!("not a scalar: {other:?}"),
        }
    }
    fn i(&self) -> i64 {
        match self {
            V::I(x) => *x,
            other => panic!("not an integer: {other:?}"),
        }
    }
    fn vf(&self) -> &[f64] {
        match self {
            V::Vf(x) => x,
            other => panic!("not a vector: {other:?}"),
        }
    }
}

fn decode(t: &str, b: &[u8]) -> V {
    let f = |i: usize| f64::from_be_bytes(b[i..i + 8].try_into().unwrap());
    let i32_ = |i: usize| i32::from_be_bytes(b[i..i + 4].try_into().unwrap());
    match t {
        "BOOL" | "UINT8" => V::I(i64::from(b[0])),
        "UINT32" => V::I(i64::from(u32::from_be_bytes(b[..4].try_into().unwrap()))),
        "INT32" => V::I(i64::from(i32_(0))),
        "UINT64" => V::I(u64::from_be_bytes(b[..8].try_into().unwrap()) as i64),
        "DOUBLE" => V::F(f(0)),
        "VECTOR3D" => V::Vf((0..3).map(|j| f(8 * j)).collect()),
        "VECTOR6D" => V::Vf((0..6).map(|j| f(8 * j)).collect()),
        "VECTOR6INT32" => V::Vi((0..6).map(|j| i64::from(i32_(4 * j))).collect()),
        other => panic!("type {other}"),
    }
}

fn encode(t: &str, v: &V) -> Vec<u8> {
    match (t, v) {
        ("BOOL" | "UINT8", V::I(x)) => vec![*x as u8],
        ("UINT32", V::I(x)) => (*x as u32).to_be_bytes().to_vec(),
        ("INT32", V::I(x)) => (*x as i32).to_be_bytes().to_vec(),
        ("DOUBLE", V::F(x)) => x.to_be_bytes().to_vec(),
        ("VECTOR6D", V::Vf(x)) => x.iter().flat_map(|y| y.to_be_bytes()).collect(),
        other => panic!("encode {other:?}"),
    }
}

struct Rtde {
    s: TcpStream,
    messages: Vec<String>,
}

impl Rtde {
    fn connect(addr: SocketAddr) -> Self {
        let s = TcpStream::connect(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(3))).unwrap();
        s.set_nodelay(true).unwrap();
        let mut c = Self {
            s,
            messages: Vec::new(),
        };
        c.send(b'V', &2u16.to_be_bytes());
        assert_eq!(c.expect(b'V'), vec![1], "protocol 2 accepted");
        c
    }

    fn send(&mut self, kind: u8, payload: &[u8]) {
        let mut p = ((payload.len() + 3) as u16).to_be_bytes().to_vec();
        p.push(kind);
        p.extend_from_slice(payload);
        self.s.write_all(&p).unwrap();
    }

    /// The next packet: (type, payload).
    fn packet(&mut self) -> (u8, Vec<u8>) {
        let mut h = [0u8; 3];
        self.s.read_exact(&mut h).unwrap();
        let n = usize::from(u16::from_be_bytes([h[0], h[1]])) - 3;
        let mut p = vec![0u8; n];
        self.s.read_exact(&mut p).unwrap();
        (h[2], p)
    }

    /// The next packet of `kind`, keeping text messages and dropping data packages.
    fn expect(&mut self, kind: u8) -> Vec<u8> {
        loop {
            let (k, p) = self.packet();
            if k == kind {
                return p;
            }
            match k {
                b'M' => {
                    let n = usize::from(p[0]);
                    self.messages
                        .push(String::from_utf8_lossy(&p[1..1 + n]).into());
                }
                b'U' => {}
                other => panic!("expected '{}', got '{}'", kind as char, other as char),
            }
        }
    }

    fn setup_outputs(&mut self, frequency: f64, names: &[&str]) -> (u8, Vec<String>) {
        let mut p = frequency.to_be_bytes().to_vec();
        p.extend_from_slice(names.join(",").as_bytes());
        self.send(b'O', &p);
        let r = self.expect(b'O');
        (
            r[0],
            String::from_utf8(r[1..].to_vec())
                .unwrap()
                .split(',')
                .map(String::from)
                .collect(),
        )
    }

    fn setup_inputs(&mut self, names: &[&str]) -> (u8, Vec<String>) {
        self.send(b'I', names.join(",").as_bytes());
        let r = self.expect(b'I');
        (
            r[0],
            String::from_utf8(r[1..].to_vec())
                .unwrap()
                .split(',')
                .map(String::from)
                .collect(),
        )
    }

    fn start(&mut self) {
        self.send(b'S', &[]);
        assert_eq!(self.expect(b'S'), vec![1], "start accepted");
    }

    fn pause(&mut self) {
        self.send(b'P', &[]);
        assert_eq!(self.expect(b'P'), vec![1], "pause accepted");
    }

    /// The next data package of recipe 1, decoded by `types`.
    fn data(&mut self, names: &[&str], types: &[String]) -> HashMap<String, V> {
        loop {
            let (k, p) = self.packet();
            if k == b'M' {
                let n = usize::from(p[0]);
                self.messages
                    .push(String::from_utf8_lossy(&p[1..1 + n]).into());
                continue;
            }
            assert_eq!(k, b'U', "a data package");
            assert_eq!(p[0], 1, "recipe id");
            let want: usize = types.iter().map(|t| size_of(t)).sum();
            assert_eq!(p.len() - 1, want, "package length");
            let mut at = 1;
            let mut out = HashMap::new();
            for (n, t) in names.iter().zip(types) {
                out.insert(n.to_string(), decode(t, &p[at..]));
                at += size_of(t);
            }
            return out;
        }
    }
}

fn start_q(scene: &str) -> [f64; 6] {
    scenes::by_name(scene).unwrap().start_q.map(f64::from)
}

/// Splits fields into recipes whose data packages fit the sim's 4096 bytes.
fn chunks(fields: &[(String, &'static str)]) -> Vec<Vec<(String, &'static str)>> {
    let mut out: Vec<Vec<(String, &str)>> = vec![Vec::new()];
    let mut size = 4;
    for f in fields {
        if size + size_of(f.1) > 4000 {
            out.push(Vec::new());
            size = 4;
        }
        size += size_of(f.1);
        out.last_mut().unwrap().push(f.clone());
    }
    out
}

#[test]
fn an_rtde_client_from_the_guide_reads_every_output_and_writes_every_input() {
    let q0 = start_q("exp2");
    let s = sim::start(SimConfig::local(500, q0)).unwrap();
    // Every readable field, over as many connections as the package size needs, all at once.
    let all = readable();
    let groups = chunks(&all);
    let mut clients: Vec<(Rtde, Vec<String>, Vec<String>)> = Vec::new();
    for g in &groups {
        let mut c = Rtde::connect(s.rtde_addr);
        c.send(b'v', &[]);
        let v = c.expect(b'v');
        assert_eq!(&v[..4], &[0, 0, 0, 5], "e-Series controller");
        let names: Vec<&str> = g.iter().map(|(n, _)| n.as_str()).collect();
        let (id, types) = c.setup_outputs(125.0, &names);
        assert_eq!(id, 1, "{:?}", c.messages);
        for ((n, want), got) in g.iter().zip(&types) {
            assert_eq!(got, want, "type of {n}");
        }
        c.start();
        clients.push((c, names.iter().map(|n| n.to_string()).collect(), types));
    }
    let mut got: HashMap<String, V> = HashMap::new();
    for (c, names, types) in &mut clients {
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        got.extend(c.data(&names, types));
    }
    assert_eq!(got.len(), all.len());
    // Values taken from the sim's state.
    let q = got["actual_q"].vf().to_vec();
    assert!((0..6).all(|j| (q[j] - q0[j]).abs() < 1e-12), "{q:?}");
    let fk = forward(&UR3.dh, &q0.map(|x| x as f32));
    let pose = got["actual_TCP_pose"].vf();
    let t = fk.translation.vector;
    assert!((pose[0] - f64::from(t.x)).abs() < 1e-6 && (pose[2] - f64::from(t.z)).abs() < 1e-6);
    let r = fk.rotation.scaled_axis();
    assert!((pose[3] - f64::from(r.x)).abs() < 1e-5 && (pose[5] - f64::from(r.z)).abs() < 1e-5);
    assert_eq!(got["robot_mode"], V::I(7));
    assert_eq!(got["safety_mode"], V::I(1));
    assert_eq!(got["runtime_state"], V::I(1));
    assert_eq!(got["robot_status_bits"], V::I(1), "powered, no program");
    assert_eq!(got["safety_status_bits"], V::I(1), "normal mode");
    assert_eq!(got["joint_mode"], V::Vi(vec![253; 6]));
    assert_eq!(got["speed_scaling"], V::F(1.0));
    assert_eq!(got["target_execution_time"], V::F(2.0));
    assert!(got["timestamp"].f() > 0.0);
    drop(clients);

    // Inputs: every writable field, in two recipes of one client.
    let mut w = Rtde::connect(s.rtde_addr);
    let named: Vec<&str> = INPUTS.iter().map(|(n, _)| *n).collect();
    let (id1, t1) = w.setup_inputs(&named);
    assert_eq!(id1, 1);
    assert_eq!(
        t1,
        INPUTS
            .iter()
            .map(|(_, t)| t.to_string())
            .collect::<Vec<_>>()
    );
    let regs = input_registers();
    let reg_names: Vec<&str> = regs.iter().map(|(n, _)| n.as_str()).collect();
    let (id2, t2) = w.setup_inputs(&reg_names);
    assert_eq!(id2, 2);
    assert!(t2.iter().zip(&regs).all(|(a, (_, b))| a == b));
    // Another client: IN_USE for what the first writes, NOT_FOUND for what no one can.
    let mut other = Rtde::connect(s.rtde_addr);
    let (id, t) = other.setup_inputs(&[
        "speed_slider_mask",
        "input_int_register_30",
        "no_such_field",
        "actual_q",
    ]);
    assert_eq!(
        (id, t),
        (
            0,
            vec![
                "IN_USE".into(),
                "IN_USE".into(),
                "NOT_FOUND".into(),
                "NOT_FOUND".into()
            ]
        )
    );
    let (id, t) = other.setup_outputs(125.0, &["speed_slider_mask", "actual_q"]);
    assert_eq!(
        (id, t),
        (0, vec!["NOT_FOUND".to_string(), "VECTOR6D".to_string()])
    );
    // Frequency limits: 1 Hz up to the robot's 500 Hz.
    assert_eq!(other.setup_outputs(0.5, &["timestamp"]).0, 0);
    assert_eq!(other.setup_outputs(501.0, &["timestamp"]).0, 0);
    assert_eq!(other.setup_outputs(500.0, &["timestamp"]).0, 1);

    w.start();
    let mut p = vec![1u8];
    let values: Vec<V> = vec![
        V::I(1),
        V::F(0.25),
        V::I(0xff),
        V::I(0b1010_0101),
        V::I(0x0f),
        V::I(0x03),
        V::I(0b11),
        V::I(0b01),
        V::I(0b01),
        V::I(0b01),
        V::F(0.5),
        V::F(0.9),
        V::Vf(vec![1.0, 2.0, 3.0, 0.1, 0.2, 0.3]),
    ];
    for ((_, t), v) in INPUTS.iter().zip(&values) {
        p.extend(encode(t, v));
    }
    w.send(b'U', &p);
    let mut p = vec![2u8];
    for (n, t) in &regs {
        let v = match *t {
            "UINT32" if n.ends_with("0_to_31") => V::I(0xdead_beef),
            "UINT32" => V::I(0x0102_0304),
            "BOOL" => V::I(i64::from(
                n.trim_start_matches("input_bit_register_")
                    .parse::<u32>()
                    .unwrap()
                    % 3
                    == 0,
            )),
            "INT32" => V::I(
                3 * n
                    .trim_start_matches("input_int_register_")
                    .parse::<i64>()
                    .unwrap()
                    - 70,
            ),
            _ => V::F(
                0.5 * n
                    .trim_start_matches("input_double_register_")
                    .parse::<f64>()
                    .unwrap(),
            ),
        };
        p.extend(encode(t, &v));
    }
    w.send(b'U', &p);
    thread::sleep(Duration::from_millis(50));
    // Read them back through the outputs.
    let echo: Vec<(String, &str)> = [
        ("speed_scaling", "DOUBLE"),
        ("target_speed_fraction", "DOUBLE"),
        ("actual_digital_output_bits", "UINT64"),
        ("standard_analog_output0", "DOUBLE"),
        ("analog_io_types", "UINT32"),
        ("actual_TCP_force", "VECTOR6D"),
    ]
    .iter()
    .map(|(n, t)| (n.to_string(), *t))
    .chain(regs.iter().cloned())
    .collect();
    let mut r = Rtde::connect(s.rtde_addr);
    let names: Vec<&str> = echo.iter().map(|(n, _)| n.as_str()).collect();
    let (id, types) = r.setup_outputs(100.0, &names);
    assert_eq!(id, 1);
    r.start();
    let v = r.data(&names, &types);
    assert_eq!(
        v["speed_scaling"],
        V::F(0.25),
        "the slider scales the speed"
    );
    assert_eq!(v["target_speed_fraction"], V::F(0.25));
    assert_eq!(
        v["actual_digital_output_bits"],
        V::I(0xa5 | (0x03 << 8) | (1 << 16))
    );
    assert_eq!(v["standard_analog_output0"], V::F(5.0), "half of 10 V");
    assert_eq!(
        v["analog_io_types"],
        V::I(0b0100),
        "output 0 in voltage mode"
    );
    assert_eq!(
        v["actual_TCP_force"],
        V::Vf(vec![0.0; 6]),
        "no ft_rtde_input_enable"
    );
    assert_eq!(v["input_bit_registers0_to_31"], V::I(0xdead_beef));
    assert_eq!(v["input_bit_register_66"], V::I(1));
    assert_eq!(v["input_bit_register_67"], V::I(0));
    assert_eq!(v["input_int_register_47"], V::I(3 * 47 - 70));
    assert_eq!(v["input_double_register_9"], V::F(4.5));
    // Pause: no data packages; start: they come back.
    r.pause();
    r.s.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let mut b = [0u8; 1];
    assert!(r.s.read(&mut b).is_err(), "nothing while paused");
    r.s.set_read_timeout(Some(Duration::from_secs(3))).unwrap();
    r.start();
    r.data(&names, &types);
    // The writer leaves: its fields are free again.
    drop(w);
    thread::sleep(Duration::from_millis(100));
    let mut again = Rtde::connect(s.rtde_addr);
    assert_eq!(again.setup_inputs(&["speed_slider_mask"]).0, 1);
    s.shutdown();
}

#[test]
fn several_rtde_clients_get_their_own_frequencies() {
    let s = sim::start(SimConfig::local(500, start_q("exp1"))).unwrap();
    let mut clients: Vec<(f64, Rtde)> = [500.0, 250.0, 125.0, 10.0]
        .into_iter()
        .map(|f| {
            let mut c = Rtde::connect(s.rtde_addr);
            assert_eq!(c.setup_outputs(f, &["timestamp"]).0, 1);
            c.start();
            (f, c)
        })
        .collect();
    for (f, c) in &mut clients {
        let n = if *f > 20.0 { 60 } else { 6 };
        let types = vec!["DOUBLE".to_string()];
        let ts: Vec<f64> = (0..n)
            .map(|_| c.data(&["timestamp"], &types)["timestamp"].f())
            .collect();
        let mut d: Vec<f64> = ts.windows(2).map(|w| w[1] - w[0]).collect();
        d.sort_by(f64::total_cmp);
        let median = d[d.len() / 2];
        assert!(
            (median - 1.0 / *f).abs() < 0.2 / *f,
            "{f} Hz: median spacing {median} s"
        );
    }
    s.shutdown();
}

/// The vendored URCL copy: `shared/vendor/urcl/` beside the repository.
fn urcl_dir() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.ancestors()
        .map(|a| a.join("shared/vendor/urcl"))
        .find(|p| p.join("external_control.urscript").exists())
        .expect("shared/vendor/urcl/ beside the repository (URCL's script and recipes)")
}

#[test]
fn urcls_example_recipes_are_served_in_full() {
    let dir = urcl_dir();
    let read = |f: &str| -> Vec<String> {
        std::fs::read_to_string(dir.join(f))
            .unwrap()
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .map(String::from)
            .collect()
    };
    let outputs = read("rtde_output_recipe.txt");
    let inputs = read("rtde_input_recipe.txt");
    assert!(outputs.len() >= 28 && inputs.len() >= 12);
    let s = sim::start(SimConfig::local(500, start_q("exp1"))).unwrap();
    let mut c = Rtde::connect(s.rtde_addr);
    let names: Vec<&str> = outputs.iter().map(String::as_str).collect();
    // URCL asks at the robot's maximum frequency.
    let (id, types) = c.setup_outputs(500.0, &names);
    assert_eq!(id, 1);
    assert!(!types.iter().any(|t| t == "NOT_FOUND"), "{types:?}");
    let names_in: Vec<&str> = inputs.iter().map(String::as_str).collect();
    let (id, types_in) = c.setup_inputs(&names_in);
    assert_eq!(id, 1, "{types_in:?}");
    assert!(!types_in.iter().any(|t| t == "NOT_FOUND" || t == "IN_USE"));
    c.start();
    let v = c.data(&names, &types);
    assert_eq!(v["robot_mode"], V::I(7));
    s.shutdown();
}

// ---------------------------------------------------------------------------
// URCL's side: the program as URCL renders it, and its three servers.

/// Resolves URCL's `{% if ROBOT_SOFTWARE_VERSION … vX.Y.Z %}` blocks for `version`.
fn resolve_templates(text: &str, version: [u32; 3]) -> String {
    let cond = |c: &str| -> bool {
        let c = c.trim();
        let rest = c.strip_prefix("ROBOT_SOFTWARE_VERSION").expect(c).trim();
        let (op, v) = rest.split_once(' ').unwrap();
        let v: Vec<u32> = v
            .trim()
            .trim_start_matches('v')
            .split('.')
            .map(|x| x.parse().unwrap())
            .collect();
        let v = [v[0], v[1], v[2]];
        match op {
            "<" => version < v,
            "<=" => version <= v,
            ">" => version > v,
            ">=" => version >= v,
            "==" => version == v,
            "!=" => version != v,
            other => panic!("operator {other}"),
        }
    };
    // (enclosing block active, a branch of this block was taken, this branch active)
    let mut stack: Vec<(bool, bool, bool)> = Vec::new();
    let active = |s: &Vec<(bool, bool, bool)>| s.last().is_none_or(|t| t.2);
    let mut out = String::new();
    for line in text.lines() {
        let l = line.trim();
        if let Some(tag) = l.strip_prefix("{%").and_then(|r| r.strip_suffix("%}")) {
            let tag = tag.trim();
            if let Some(c) = tag.strip_prefix("if ") {
                let outer = active(&stack);
                let take = outer && cond(c);
                stack.push((outer, take, take));
            } else if let Some(c) = tag.strip_prefix("elif ") {
                let t = stack.last_mut().unwrap();
                let take = t.0 && !t.1 && cond(c);
                t.1 |= take;
                t.2 = take;
            } else if tag == "else" {
                let t = stack.last_mut().unwrap();
                t.2 = t.0 && !t.1;
                t.1 = true;
            } else if tag == "endif" {
                stack.pop();
            } else {
                panic!("tag {tag}");
            }
            continue;
        }
        if active(&stack) {
            out.push_str(line);
            out.push('\n');
        }
    }
    assert!(stack.is_empty());
    out
}

/// URCL's servers on the PC.
struct Pc {
    reverse: TcpListener,
    trajectory: TcpListener,
    command: TcpListener,
}

impl Pc {
    fn new() -> Self {
        let l = || TcpListener::bind("127.0.0.1:0").unwrap();
        Self {
            reverse: l(),
            trajectory: l(),
            command: l(),
        }
    }

    /// The program as URCL's UrDriver fills it in for these ports.
    fn program(&self, version: [u32; 3]) -> String {
        let t = std::fs::read_to_string(urcl_dir().join("external_control.urscript")).unwrap();
        let port = |l: &TcpListener| l.local_addr().unwrap().port().to_string();
        resolve_templates(&t, version)
            .replace("{{BEGIN_REPLACE}}", "")
            .replace("{{JOINT_STATE_REPLACE}}", "1000000")
            .replace("{{TIME_REPLACE}}", "1000")
            .replace("{{SERVO_J_REPLACE}}", "lookahead_time=0.03, gain=2000")
            .replace("{{SERVER_IP_REPLACE}}", "127.0.0.1")
            .replace("{{SERVER_PORT_REPLACE}}", &port(&self.reverse))
            .replace(
                "{{TRAJECTORY_SERVER_PORT_REPLACE}}",
                &port(&self.trajectory),
            )
            .replace(
                "{{SCRIPT_COMMAND_SERVER_PORT_REPLACE}}",
                &port(&self.command),
            )
    }

    /// Accepts the robot's three connections, in the program's order.
    fn accept(&self) -> (TcpStream, TcpStream, TcpStream) {
        let take = |l: &TcpListener| {
            l.set_nonblocking(true).unwrap();
            let until = Instant::now() + Duration::from_secs(5);
            loop {
                match l.accept() {
                    Ok((s, _)) => {
                        s.set_nonblocking(false).unwrap();
                        s.set_nodelay(true).unwrap();
                        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
                        return s;
                    }
                    Err(_) if Instant::now() < until => thread::sleep(Duration::from_millis(2)),
                    Err(e) => panic!("the robot's program did not connect: {e}"),
                }
            }
        };
        let t = take(&self.trajectory);
        let c = take(&self.command);
        let r = take(&self.reverse);
        (r, t, c)
    }
}

/// URCL's headless delivery: `stop program`, the program wrapped in `def externalControl():`.
fn headless(program: &str) -> String {
    let mut s = String::from("stop program\ndef externalControl():\n");
    for l in program.lines() {
        s.push('\t');
        s.push_str(l);
        s.push('\n');
    }
    s.push_str("end\n");
    // URCL's sendScript appends a newline to every script.
    s.push('\n');
    s
}

fn words(ws: &[i32]) -> Vec<u8> {
    ws.iter().flat_map(|w| w.to_be_bytes()).collect()
}

fn urad(q: f64) -> i32 {
    (q * 1e6).round() as i32
}

/// A reverse message: timeout ms, six joints, mode.
fn reverse(timeout: i32, q: &[f64; 6], mode: i32) -> Vec<u8> {
    let mut w = vec![timeout];
    w.extend(q.iter().map(|x| urad(*x)));
    w.push(mode);
    words(&w)
}

fn read_i32(s: &mut TcpStream) -> i32 {
    let mut b = [0u8; 4];
    s.read_exact(&mut b).unwrap();
    i32::from_be_bytes(b)
}

/// Streams `n` messages one period apart, the `k`-th from `msg(k)`.
fn stream(s: &mut TcpStream, n: usize, period: Duration, mut msg: impl FnMut(usize) -> Vec<u8>) {
    let t0 = Instant::now();
    for k in 0..n {
        s.write_all(&msg(k)).unwrap();
        let due = t0 + period * (k as u32 + 1);
        if let Some(d) = due.checked_duration_since(Instant::now()) {
            thread::sleep(d);
        }
    }
}

/// One fresh RTDE sample of `names` (a new connection, so it is not a queued old one).
fn sample(s: &SimHandle, names: &[&str]) -> HashMap<String, V> {
    let mut c = Rtde::connect(s.rtde_addr);
    let (id, types) = c.setup_outputs(100.0, names);
    assert_eq!(id, 1);
    c.start();
    c.data(names, &types)
}

#[test]
fn urcls_program_delivered_headless_runs_servoj_speedj_trajectories_and_commands() {
    let q0 = start_q("exp1");
    let s = sim::start(SimConfig::local(500, q0)).unwrap();
    let pc = Pc::new();
    // The primary interface: the version message first, as URCL reads it.
    let mut prim = TcpStream::connect(s.primary_addr).unwrap();
    prim.set_read_timeout(Some(Duration::from_secs(3))).unwrap();
    let mut head = [0u8; 5];
    prim.read_exact(&mut head).unwrap();
    let n = u32::from_be_bytes(head[..4].try_into().unwrap()) as usize;
    let mut body = vec![0u8; n - 5];
    prim.read_exact(&mut body).unwrap();
    assert_eq!(head[4], primary::ROBOT_MESSAGE);
    let v = VersionMessage::parse(&body).expect("a version message");
    assert_eq!((v.project_name, v.major, v.minor), ("URControl", 5, 11));
    let version = [u32::from(v.major), u32::from(v.minor), v.bugfix as u32];
    // Then robot-state packages with the kinematics URCL's calibration check reads.
    let kin = loop {
        prim.read_exact(&mut head).unwrap();
        let n = u32::from_be_bytes(head[..4].try_into().unwrap()) as usize;
        let mut body = vec![0u8; n - 5];
        prim.read_exact(&mut body).unwrap();
        if head[4] == primary::ROBOT_STATE
            && let Some((_, k)) =
                primary::sub_packages(&body).find(|(k, _)| *k == primary::KINEMATICS_INFO)
        {
            break primary::KinematicsInfo::parse(k).unwrap();
        }
    };
    assert_eq!(kin.dh_d, UR3.dh.d.map(f64::from));
    assert_eq!(kin.dh_a, UR3.dh.a.map(f64::from));

    prim.write_all(headless(&pc.program(version)).as_bytes())
        .unwrap();
    let (mut rev, mut traj, mut cmd) = pc.accept();
    let names = ["actual_q", "runtime_state", "payload"];
    let period = Duration::from_millis(2);

    // servoj: joint 1 ramps 0.2 rad in 1 s.
    let mut q = q0;
    stream(&mut rev, 500, period, |k| {
        q[0] = q0[0] + 0.2 * (k + 1) as f64 / 500.0;
        reverse(100, &q, 1)
    });
    // URCL keeps streaming: a period without a setpoint is extrapolated by the program.
    stream(&mut rev, 75, period, |_| reverse(100, &q, 1));
    let v = sample(&s, &names);
    let a = v["actual_q"].vf();
    assert!(
        (a[0] - (q0[0] + 0.2)).abs() < 0.01,
        "servoj reached {} of {}",
        a[0],
        q0[0] + 0.2
    );
    assert_eq!(v["runtime_state"], V::I(2), "playing");

    // speedj: joint 2 at -0.3 rad/s for 0.5 s, then IDLE (stopj at 4 rad/s²).
    let before = s.q();
    let qd = [0.0, -0.3, 0.0, 0.0, 0.0, 0.0];
    stream(&mut rev, 250, period, |_| reverse(100, &qd, 2));
    stream(&mut rev, 50, period, |_| reverse(100, &[0.0; 6], 0));
    let moved = s.q()[1] - before[1];
    let expected = -0.3 * 0.5 - 0.3 * 0.3 / (2.0 * 4.0);
    assert!(
        (moved - expected).abs() < 0.03,
        "speedj moved {moved}, expected about {expected}"
    );

    // The speed slider scales the executed speed: at 0.5 the same speedj moves half as far.
    let mut slider = Rtde::connect(s.rtde_addr);
    assert_eq!(
        slider
            .setup_inputs(&["speed_slider_mask", "speed_slider_fraction"])
            .0,
        1
    );
    slider.start();
    let set = |c: &mut Rtde, f: f64| {
        let mut p = vec![1u8];
        p.extend(1u32.to_be_bytes());
        p.extend(f.to_be_bytes());
        c.send(b'U', &p);
        thread::sleep(Duration::from_millis(50));
    };
    set(&mut slider, 0.5);
    let before = s.q();
    stream(&mut rev, 250, period, |_| reverse(100, &qd, 2));
    stream(&mut rev, 50, period, |_| reverse(100, &[0.0; 6], 0));
    let slow = s.q()[1] - before[1];
    let half = -0.15 * 0.5 - 0.15 * 0.15 / (2.0 * 4.0);
    assert!(
        (slow - half).abs() < 0.02,
        "speedj at slider 0.5 moved {slow}, expected about {half}"
    );
    set(&mut slider, 1.0);

    // Trajectory forwarding: a movej and a cubic spline, joint space.
    let here = s.q();
    let mut q1 = here;
    q1[2] += 0.1;
    let mut q2 = q1;
    q2[3] -= 0.1;
    rev.write_all(&words(&[200, 1, 2, 0, 0, 0, 0, 3])).unwrap();
    let point = |q: &[f64; 6], time_ms: i32, blend_or_spline: i32, kind: i32| {
        let mut w: Vec<i32> = q.iter().map(|x| urad(*x)).collect();
        w.extend([0; 12]);
        w.extend([time_ms, blend_or_spline, kind]);
        words(&w)
    };
    traj.write_all(&point(&q1, 400, 0, 0)).unwrap();
    traj.write_all(&point(&q2, 400, 1, 51)).unwrap();
    // Keep the reverse interface alive in FORWARD mode while it runs.
    let keep = thread::spawn(move || {
        stream(&mut rev, 600, period, |_| {
            words(&[200, 0, 0, 0, 0, 0, 0, 3])
        });
        rev
    });
    assert_eq!(read_i32(&mut traj), 0, "trajectory result SUCCESS");
    let mut rev = keep.join().unwrap();
    let at = s.q();
    assert!(
        (0..6).all(|j| (at[j] - q2[j]).abs() < 1e-6),
        "{at:?} vs {q2:?}"
    );

    // Script commands: the payload shows in RTDE; ending tool contact answers "canceled".
    let mut c = vec![1, urad(1.5), 0, 0, urad(0.02)];
    c.resize(28, 0);
    cmd.write_all(&words(&c)).unwrap();
    let mut c = vec![5];
    c.resize(28, 0);
    cmd.write_all(&words(&c)).unwrap();
    let mut c = vec![6];
    c.resize(28, 0);
    cmd.write_all(&words(&c)).unwrap();
    stream(&mut rev, 50, period, |_| reverse(100, &[0.0; 6], 0));
    assert_eq!(read_i32(&mut cmd), 1, "tool contact: canceled");
    let until = Instant::now() + Duration::from_secs(2);
    while sample(&s, &names)["payload"].f() != 1.5 {
        assert!(Instant::now() < until, "payload never set");
    }

    // STOPPED ends the program.
    rev.write_all(&reverse(100, &[0.0; 6], -2)).unwrap();
    let p = s.wait_programs(1, Duration::from_secs(3)).expect("ended");
    assert_eq!(p[0].end, ProgramEnd::Stopped("stopped by the PC".into()));
    assert!(matches!(
        p[0].program,
        Some(sim::script::Program::ExternalControl(_))
    ));
    assert_eq!(p[0].targets.len(), 575, "every servoj setpoint taken");
    s.shutdown();
}

#[test]
fn urcls_program_stops_when_the_pc_falls_silent() {
    let s = sim::start(SimConfig::local(500, start_q("exp1"))).unwrap();
    let pc = Pc::new();
    let mut prim = TcpStream::connect(s.secondary_addr).unwrap();
    prim.write_all(headless(&pc.program([5, 11, 1])).as_bytes())
        .unwrap();
    let (mut rev, _t, _c) = pc.accept();
    let q = s.q();
    // Keep-alive with a 40 ms read timeout, then nothing.
    stream(&mut rev, 100, Duration::from_millis(2), |_| {
        reverse(40, &q, 1)
    });
    let p = s.wait_programs(1, Duration::from_secs(3)).expect("stopped")[0].clone();
    assert_eq!(
        p.end,
        ProgramEnd::Stopped("no command on the reverse socket within the read timeout".into())
    );
    assert!(
        p.silence_s > 0.040 && p.silence_s < 0.040 + 0.004 + 0.010,
        "{}",
        p.silence_s
    );
    s.shutdown();
}

#[test]
fn primary_interface_commands_move_the_robot_modes() {
    let mut cfg = SimConfig::local(125, start_q("exp1"));
    cfg.power_off = true;
    let s = sim::start(cfg).unwrap();
    let mut p = TcpStream::connect(s.primary_addr).unwrap();
    // URCL's primary client: one command a text.
    p.write_all(b"power on\n").unwrap();
    thread::sleep(Duration::from_millis(100));
    p.write_all(b"set robotmode run\n").unwrap();
    let until = Instant::now() + Duration::from_secs(3);
    while sample(&s, &["robot_mode"])["robot_mode"] != V::I(7) {
        assert!(Instant::now() < until, "never RUNNING");
        thread::sleep(Duration::from_millis(50));
    }
    p.write_all(b"power off\n").unwrap();
    thread::sleep(Duration::from_millis(100));
    assert_eq!(sample(&s, &["robot_mode"])["robot_mode"], V::I(3));
    assert!(s.programs().is_empty(), "commands are no programs");
    s.shutdown();
}

// ---------------------------------------------------------------------------
// The dashboard, as URCL's dashboard client talks to it.

struct Dashboard {
    s: TcpStream,
    buf: Vec<u8>,
}

impl Dashboard {
    fn connect(addr: SocketAddr) -> Self {
        let s = TcpStream::connect(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(3))).unwrap();
        let mut d = Self { s, buf: Vec::new() };
        assert_eq!(d.line(), "Connected: Universal Robots Dashboard Server");
        d
    }

    fn line(&mut self) -> String {
        loop {
            if let Some(i) = self.buf.iter().position(|&b| b == b'\n') {
                let l: Vec<u8> = self.buf.drain(..=i).collect();
                return String::from_utf8(l).unwrap().trim_end().to_string();
            }
            let mut b = [0u8; 256];
            let n = self.s.read(&mut b).unwrap();
            assert!(n > 0, "the dashboard closed the connection");
            self.buf.extend_from_slice(&b[..n]);
        }
    }

    fn ask(&mut self, cmd: &str) -> String {
        self.s.write_all(format!("{cmd}\n").as_bytes()).unwrap();
        self.line()
    }

    /// URCL's waitForReply: ask every 100 ms until the reply is `want`.
    fn wait_for(&mut self, cmd: &str, want: &str) {
        let until = Instant::now() + Duration::from_secs(5);
        loop {
            let r = self.ask(cmd);
            if r == want {
                return;
            }
            assert!(Instant::now() < until, "{cmd}: '{r}', waited for '{want}'");
            thread::sleep(Duration::from_millis(100));
        }
    }
}

#[test]
fn a_dashboard_session_powers_on_plays_pauses_and_stops() {
    let pc = Pc::new();
    // URCL's script sender for the External Control URCap (non-headless mode).
    let sender = TcpListener::bind("127.0.0.1:0").unwrap();
    let sender_addr = sender.local_addr().unwrap();
    let program = pc.program([5, 11, 1]);
    let serve = thread::spawn(move || {
        let (mut s, _) = sender.accept().unwrap();
        let mut req = [0u8; 16];
        s.read_exact(&mut req).unwrap();
        assert_eq!(&req, b"request_program\n");
        s.write_all(program.as_bytes()).unwrap();
        s
    });
    let mut cfg = SimConfig::local(500, start_q("exp3"));
    cfg.power_off = true;
    cfg.programs.push((
        "external_control.urp".into(),
        ProgramSource::ExternalControl(sender_addr.to_string()),
    ));
    let s = sim::start(cfg).unwrap();
    let mut d = Dashboard::connect(s.dashboard_addr);
    assert_eq!(
        d.ask("PolyscopeVersion"),
        "URSoftware 5.11.1.108318 (Nov 04 2021)"
    );
    assert_eq!(d.ask("is in remote control"), "true");
    assert_eq!(d.ask("robotmode"), "Robotmode: POWER_OFF");
    let names = ["robot_mode", "robot_status_bits", "runtime_state"];
    assert_eq!(sample(&s, &names)["robot_mode"], V::I(3), "RTDE: POWER_OFF");
    assert_eq!(d.ask("play"), "Failed to execute: play");
    assert_eq!(d.ask("power on"), "Powering on");
    d.wait_for("robotmode", "Robotmode: IDLE");
    let v = sample(&s, &names);
    assert_eq!(
        (v["robot_mode"].i(), v["robot_status_bits"].i()),
        (5, 1),
        "RTDE: IDLE, powered"
    );
    assert_eq!(d.ask("brake release"), "Brake releasing");
    d.wait_for("robotmode", "Robotmode: RUNNING");
    assert_eq!(sample(&s, &names)["robot_mode"], V::I(7), "RTDE: RUNNING");
    assert_eq!(d.ask("safetystatus"), "Safetystatus: NORMAL");
    assert_eq!(d.ask("load nothing.urp"), "File not found: nothing.urp");
    assert_eq!(
        d.ask("load /programs/external_control.urp"),
        "Loading program: /programs/external_control.urp"
    );
    d.wait_for("programState", "STOPPED external_control.urp");
    assert_eq!(
        d.ask("get loaded program"),
        "Loaded program: external_control.urp"
    );
    assert_eq!(d.ask("running"), "Program running: false");
    assert_eq!(d.ask("play"), "Starting program");
    let _sender_conn = serve.join().unwrap();
    let (mut rev, _t, _c) = pc.accept();
    d.wait_for("programState", "PLAYING external_control.urp");
    assert_eq!(d.ask("running"), "Program running: true");
    let q = s.q();
    rev.write_all(&reverse(0, &q, 0)).unwrap();
    assert_eq!(d.ask("pause"), "Pausing program");
    d.wait_for("programState", "PAUSED external_control.urp");
    assert_eq!(sample(&s, &names)["runtime_state"], V::I(4), "RTDE: PAUSED");
    assert_eq!(d.ask("play"), "Starting program");
    d.wait_for("programState", "PLAYING external_control.urp");
    assert_eq!(d.ask("stop"), "Stopped");
    d.wait_for("programState", "STOPPED external_control.urp");
    assert_eq!(d.ask("running"), "Program running: false");
    assert_eq!(d.ask("stop"), "Failed to execute: stop");
    let p = s.wait_programs(1, Duration::from_secs(2)).unwrap();
    assert_eq!(
        p[0].end,
        ProgramEnd::Stopped("the program was stopped on the robot".into())
    );
    assert_eq!(d.ask("unlock protective stop"), "Protective stop releasing");
    assert_eq!(d.ask("close safety popup"), "closing safety popup");
    assert_eq!(d.ask("hello"), "could not understand: 'hello'");
    assert_eq!(d.ask("power off"), "Powering off");
    assert_eq!(d.ask("robotmode"), "Robotmode: POWER_OFF");
    assert_eq!(d.ask("quit"), "Disconnected");
    let mut b = [0u8; 1];
    assert_eq!(d.s.read(&mut b).unwrap(), 0, "closed after quit");
    let mut d = Dashboard::connect(s.dashboard_addr);
    assert_eq!(d.ask("shutdown"), "Shutting down");
    let until = Instant::now() + Duration::from_secs(2);
    while !s.shut_down() {
        assert!(Instant::now() < until);
    }
    s.shutdown();
}
