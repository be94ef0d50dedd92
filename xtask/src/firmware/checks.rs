//! What the firmware printed, checked: its path against the host's bit for bit,
//! and its UART bytes against the setpoint stream the host computes.

pub(super) fn measure_line(stdout: &str) -> Result<serde_json::Value, String> {
    for line in stdout.lines() {
        if let Ok(serde_json::Value::Object(mut o)) = serde_json::from_str(line)
            && let Some(m) = o.remove("measure")
        {
            return Ok(m);
        }
    }
    Err("the firmware printed no {\"measure\":...} line".into())
}

pub(super) fn json_u64(v: &serde_json::Value, key: &str) -> Result<u64, String> {
    v.get(key)
        .and_then(serde_json::Value::as_u64)
        .ok_or_else(|| format!("the firmware's output has no integer {key:?}"))
}

/// The firmware's `"path_bits"` array of a JSON line: each joint the bit pattern of
/// its `f32` (the firmware formats no float; see `firmware/src/main.rs`), as
/// `[[b1..b6],...]` of integers below 2³².
pub fn parse_path_bits(line: &str) -> Result<Vec<[f32; 6]>, String> {
    let v: serde_json::Value = serde_json::from_str(line).map_err(|e| format!("not JSON: {e}"))?;
    let rows = v
        .get("path_bits")
        .ok_or("no \"path_bits\" field")?
        .as_array()
        .ok_or("\"path_bits\" is not an array")?;
    let mut path = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .ok_or_else(|| format!("waypoint {i} is not an array"))?;
        if row.len() != 6 {
            return Err(format!("waypoint {i} has {} joints, not 6", row.len()));
        }
        let mut q = [0f32; 6];
        for (j, b) in row.iter().enumerate() {
            let bits = b
                .as_u64()
                .and_then(|b| u32::try_from(b).ok())
                .ok_or_else(|| {
                    format!(
                        "waypoint {i} joint {}: {b} is not an f32 bit pattern (an integer below 2^32)",
                        j + 1
                    )
                })?;
            q[j] = f32::from_bits(bits);
        }
        path.push(q);
    }
    Ok(path)
}

/// The number after `"key":` in a JSON line, parsed from its own text as `f32`
/// (going through `f64` could round differently).
fn json_f32_text(line: &str, key: &str) -> Result<f32, String> {
    let tag = format!("\"{key}\":");
    let start = line.find(&tag).ok_or_else(|| format!("no {key:?} field"))? + tag.len();
    let rest = line[start..].trim_start();
    let end = rest.find([',', '}', ']']).unwrap_or(rest.len());
    let text = rest[..end].trim();
    text.parse::<f32>()
        .map_err(|e| format!("{key:?}: {text:?}: {e}"))
}

/// The `"path"` array of a JSON line (`urplan plan --json` on the host), each number
/// parsed from its own text as `f32` (going through `f64` could round differently), so
/// that equality is bit equality.
pub fn parse_path(line: &str) -> Result<Vec<[f32; 6]>, String> {
    let start = line.find("\"path\":").ok_or("no \"path\" field")? + "\"path\":".len();
    let rest = line[start..].trim_start();
    let rest = rest.strip_prefix('[').ok_or("\"path\" is not an array")?;
    let mut path = Vec::new();
    let mut s = rest.trim_start();
    loop {
        if s.starts_with(']') {
            return Ok(path);
        }
        s = s.strip_prefix(',').unwrap_or(s).trim_start();
        let inner = s
            .strip_prefix('[')
            .ok_or_else(|| format!("waypoint {} is not an array", path.len()))?;
        let close = inner
            .find(']')
            .ok_or_else(|| format!("waypoint {} is not closed", path.len()))?;
        let mut q = [0f32; 6];
        let mut n = 0;
        for (j, text) in inner[..close].split(',').enumerate() {
            let text = text.trim();
            let v = text
                .parse::<f32>()
                .map_err(|e| format!("waypoint {} joint {}: {text:?}: {e}", path.len(), j + 1))?;
            *q.get_mut(j)
                .ok_or_else(|| format!("waypoint {} has more than 6 joints", path.len()))? = v;
            n += 1;
        }
        if n != 6 {
            return Err(format!("waypoint {} has {n} joints, not 6", path.len()));
        }
        path.push(q);
        s = inner[close + 1..].trim_start();
    }
}

/// The plan line of the firmware's output: the line with a `"status"` field.
pub(super) fn plan_line(stdout: &str) -> Result<&str, String> {
    stdout
        .lines()
        .find(|l| l.starts_with("{\"status\""))
        .ok_or_else(|| "the firmware printed no plan line ({\"status\":...})".into())
}

/// Checks that the host's `urplan plan --scene exp1 --algo connect --space joint --seed N
/// --json` (default planner settings, like the firmware's) gives, bit for bit, the
/// waypoints the firmware printed, and the same path length (`fw_length`).
pub(super) fn check_determinism(
    stdout: &str,
    fw: &[[f32; 6]],
    fw_length: f32,
) -> Result<(), String> {
    let line = plan_line(stdout)?;
    let v: serde_json::Value =
        serde_json::from_str(line).map_err(|e| format!("the firmware's plan line: {e}"))?;
    let seed = v
        .get("seed")
        .and_then(serde_json::Value::as_u64)
        .ok_or("the plan line has no seed")?;
    let mut c = crate::cargo();
    c.args([
        "run",
        "--quiet",
        "--release",
        "-p",
        "urplan-host-sim",
        "--",
        "plan",
        "--scene",
        "exp1",
        "--algo",
        "connect",
        "--space",
        "joint",
        "--seed",
    ])
    .arg(seed.to_string())
    .arg("--json");
    eprintln!("xtask: plan exp1 on the host: {c:?}");
    let out = c
        .output()
        .map_err(|e| format!("cannot run urplan plan: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "urplan plan failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let host_text = String::from_utf8_lossy(&out.stdout);
    let host = parse_path(&host_text).map_err(|e| format!("urplan plan's path: {e}"))?;
    if host.len() != fw.len() {
        return Err(format!(
            "determinism: the host's path has {} waypoints, the firmware's {}",
            host.len(),
            fw.len()
        ));
    }
    for (i, (h, f)) in host.iter().zip(fw).enumerate() {
        for j in 0..6 {
            if h[j].to_bits() != f[j].to_bits() {
                return Err(format!(
                    "determinism: waypoint {i} joint {}: host {:?} ({:#010x}), firmware {:?} ({:#010x})",
                    j + 1,
                    h[j],
                    h[j].to_bits(),
                    f[j],
                    f[j].to_bits()
                ));
            }
        }
    }
    let host_length =
        json_f32_text(&host_text, "path_length").map_err(|e| format!("urplan plan: {e}"))?;
    if host_length.to_bits() != fw_length.to_bits() {
        return Err(format!(
            "determinism: path length: host {host_length:?} ({:#010x}), firmware {fw_length:?} ({:#010x})",
            host_length.to_bits(),
            fw_length.to_bits()
        ));
    }
    eprintln!(
        "xtask: determinism: the firmware's {} waypoints and path length ({fw_length} rad) equal the host's bit for bit (seed {seed})",
        fw.len()
    );
    Ok(())
}

/// Checks that the bytes that came out of UART0 decode, with the driver's `Receiver`,
/// into exactly the setpoint stream the host computes from the same path: the host
/// parameterises `path` with the same settings, and a host-side box is fed the UART
/// bytes frame by frame, running control ticks while it has setpoints buffered.
pub(super) fn check_uart(path: &[[f32; 6]], uart: &[u8], frames_sent: u64) -> Result<(), String> {
    use urplan_core::kinematics::UR3;
    use urplan_core::scenes::EXP1;
    use urplan_core::traj::{Settings, Trajectory};
    use urplan_driver::msg::rad_to_urad;
    use urplan_driver::{Receiver, ReceiverConfig};

    let scene =
        urplan_core::collision::Scene::<16>::from_spec(&EXP1).map_err(|e| format!("exp1: {e}"))?;
    let space = urplan_core::space::JointSpace::new(&scene);
    let traj = Trajectory::<256>::new(path, &UR3.limits, &Settings::default(), &space)
        .map_err(|e| format!("host trajectory: {e}"))?;
    let rate_hz = (1.0 / traj.period() + 0.5) as u16;
    let period_us = 1_000_000 / u32::from(rate_hz);
    let expected: Vec<([i32; 6], u32)> = traj
        .setpoints()
        .map(|p| {
            let q =
                p.q.map(|x| rad_to_urad(x).expect("a trajectory point is finite and in range"));
            (q, period_us)
        })
        .collect();

    let mut cfg = ReceiverConfig::new(UR3.limits.position, UR3.limits.velocity, rate_hz);
    cfg.initial_q = EXP1.start_q;
    let mut rx = Receiver::<32>::new(&cfg).map_err(|e| format!("host receiver: {e:?}"))?;
    let frames = uart.iter().filter(|&&b| b == 0).count() as u64;
    if frames != frames_sent || uart.last().is_some_and(|&b| b != 0) {
        return Err(format!(
            "UART: {} bytes hold {frames} complete frames, the sender reports {frames_sent} sent",
            uart.len()
        ));
    }
    let mut executed: Vec<([i32; 6], u32, bool)> = Vec::new();
    let mut now_us = 0u64;
    let mut sink = [0u8; 256];
    for frame in uart.split_inclusive(|&b| b == 0) {
        rx.receive(now_us, frame);
        while rx.free_slots() < cfg.slots {
            now_us += u64::from(period_us);
            rx.control_tick(now_us, &mut |e| {
                executed.push((e.setpoint.q, e.setpoint.duration_us, e.setpoint.last))
            });
            while rx.next_output(now_us, &mut sink).is_some() {}
        }
        while rx.next_output(now_us, &mut sink).is_some() {}
    }
    let c = rx.counters();
    if c.rejected_other() != 0 {
        return Err(format!("UART: the host's receiver rejected frames: {c:?}"));
    }
    if executed.len() != expected.len() {
        return Err(format!(
            "UART: {} setpoints decoded, the host computes {} (receiver counters {c:?})",
            executed.len(),
            expected.len()
        ));
    }
    for (k, ((q, d, last), (eq, ed))) in executed.iter().zip(&expected).enumerate() {
        if q != eq || d != ed {
            return Err(format!(
                "UART: setpoint {k}: decoded {q:?} µrad after {d} µs, the host computes {eq:?} after {ed} µs"
            ));
        }
        if *last != (k + 1 == expected.len()) {
            return Err(format!("UART: setpoint {k} has last = {last}"));
        }
    }
    eprintln!(
        "xtask: UART: {} bytes decode into the host's {} setpoints exactly ({} µs apart)",
        uart.len(),
        expected.len(),
        period_us
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_path_reads_each_number_as_f32_exactly() {
        // 0.1f32 printed by `{:?}` is "0.1"; a value whose f64 parse would round twice
        // must still come back as the same bits.
        let x = f32::from_bits(0x3f80_0001); // 1.0000001
        let line = format!(
            "{{\"status\":\"Solved\",\"path\":[[0.1,-2.5,{x:?},0.0,-0.0,1e-7],[1,2,3,4,5,6]],\"n\":1}}"
        );
        let p = parse_path(&line).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[0][0].to_bits(), 0.1f32.to_bits());
        assert_eq!(p[0][2].to_bits(), x.to_bits());
        assert_eq!(p[0][4].to_bits(), (-0.0f32).to_bits());
        assert_eq!(p[1], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    }

    #[test]
    fn parse_path_bits_gives_the_exact_f32s() {
        let q = [
            0.1f32,
            -2.5,
            f32::from_bits(0x3f80_0001),
            0.0,
            -0.0,
            f32::from_bits(1), // the smallest subnormal
        ];
        let bits = q.map(f32::to_bits);
        let line = format!(
            "{{\"status\":\"Solved\",\"path_bits\":[[{},{},{},{},{},{}],[0,0,0,0,0,1065353216]],\"n\":1}}",
            bits[0], bits[1], bits[2], bits[3], bits[4], bits[5]
        );
        let p = parse_path_bits(&line).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].map(f32::to_bits), bits);
        assert_eq!(p[1], [0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        assert_eq!(
            parse_path_bits("{\"path_bits\":[]}").unwrap(),
            Vec::<[f32; 6]>::new()
        );
    }

    #[test]
    fn parse_path_bits_names_the_bad_waypoint() {
        let e = parse_path_bits("{\"path_bits\":[[1,2,3,4,5,6],[1,2,3]]}").unwrap_err();
        assert!(e.contains("waypoint 1 has 3 joints"), "{e}");
        let e = parse_path_bits("{\"path_bits\":[[1,2,3,4,5,4294967296]]}").unwrap_err();
        assert!(e.contains("waypoint 0 joint 6"), "{e}");
        let e = parse_path_bits("{\"path_bits\":[[1,2,3,0.5,5,6]]}").unwrap_err();
        assert!(e.contains("waypoint 0 joint 4"), "{e}");
        let e = parse_path_bits("{\"path_bits\":[[1,2,3,-4,5,6]]}").unwrap_err();
        assert!(e.contains("waypoint 0 joint 4"), "{e}");
        // The host's float form is not accepted for the firmware's path.
        assert!(parse_path_bits("{\"path\":[[1,2,3,4,5,6]]}").is_err());
    }

    #[test]
    fn json_f32_text_reads_the_keyed_number_not_a_longer_key() {
        let line = "{\"path_length_raw\":4.034689,\"path_length\":2.9344678,\"x\":1}";
        assert_eq!(
            json_f32_text(line, "path_length").unwrap().to_bits(),
            2.934_467_8f32.to_bits()
        );
        assert_eq!(json_f32_text("{\"a\":1e-7}", "a").unwrap(), 1e-7f32);
        assert!(json_f32_text("{\"a\":null}", "a").is_err());
        assert!(json_f32_text("{\"b\":1}", "a").is_err());
    }

    #[test]
    fn parse_path_names_the_bad_waypoint() {
        let e = parse_path("{\"path\":[[1,2,3,4,5,6],[1,2,3]]}").unwrap_err();
        assert!(e.contains("waypoint 1 has 3 joints"), "{e}");
        let e = parse_path("{\"path\":[[1,2,3,4,5,x]]}").unwrap_err();
        assert!(e.contains("waypoint 0 joint 6"), "{e}");
        assert!(parse_path("{\"status\":1}").is_err());
        assert_eq!(parse_path("{\"path\":[]}").unwrap(), Vec::<[f32; 6]>::new());
    }
}
