//! `urplan model`: the robot model as compiled in (capsules, ignored
//! self-collision pairs, joint limits, sweep radii).

use clap::Args;
use serde_json::{Value, json};
use urplan_core::collision::{
    CapsuleSpec, TOOL_NAME, Tool, UR3_CAPSULES, UR3_IGNORED_PAIRS, sweep_radii,
};
use urplan_core::kinematics::UR3;

use super::output::{CliError, CliResult, err, num, nums, print_json};
use crate::input::show;

/// Arguments of `urplan model`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct ModelArgs {
    /// Add a tool capsule on the flange: LENGTH along the flange z axis and RADIUS, metres.
    #[arg(long, num_args = 2, value_names = ["LENGTH", "RADIUS"])]
    pub tool: Option<Vec<f64>>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// A tool from `--tool LENGTH RADIUS`, checked.
pub fn parse_tool(v: &Option<Vec<f64>>) -> Result<Option<Tool>, CliError> {
    let Some(v) = v else { return Ok(None) };
    if v.len() != 2 {
        return Err(err(format!(
            "--tool: expected LENGTH RADIUS, got {} numbers",
            v.len()
        )));
    }
    for (name, x) in [("LENGTH", v[0]), ("RADIUS", v[1])] {
        if !((x as f32).is_finite() && x >= 0.0) {
            return Err(err(format!(
                "--tool: {name} {} is not a number in 0 ..= 3.4e38",
                show(x)
            )));
        }
    }
    Ok(Some(Tool {
        length: v[0] as f32,
        radius: v[1] as f32,
    }))
}

/// Runs `urplan model`.
pub fn model(a: ModelArgs) -> CliResult {
    let tool = parse_tool(&a.tool)?;
    let radii = sweep_radii(&UR3.dh, &UR3_CAPSULES, tool.as_ref());
    let mut caps: Vec<CapsuleSpec> = UR3_CAPSULES.to_vec();
    if let Some(t) = tool {
        let (p, q) = t.endpoints();
        caps.push(CapsuleSpec {
            name: TOOL_NAME,
            frame: 6,
            p,
            q,
            radius: t.radius,
        });
    }
    let pairs: Vec<[&str; 2]> = UR3_IGNORED_PAIRS
        .iter()
        .map(|&(i, j)| [UR3_CAPSULES[i as usize].name, UR3_CAPSULES[j as usize].name])
        .collect();
    let lim = &UR3.limits;
    if a.json {
        let capsules: Vec<Value> = caps
            .iter()
            .map(|c| json!({"name": c.name, "frame": c.frame, "p": nums(&c.p), "q": nums(&c.q), "radius": num(c.radius)}))
            .collect();
        print_json(&json!({
            "capsules": capsules,
            "ignored_pairs": pairs,
            "joint_limits": {
                "position": lim.position.iter().map(|r| nums(r)).collect::<Vec<_>>(),
                "velocity": nums(&lim.velocity),
                "acceleration": nums(&lim.acceleration),
            },
            "sweep_radii": nums(&radii),
        }));
        return Ok(());
    }
    println!("{} capsules (p, q in their DH frame, m)", UR3.name);
    println!(
        "  {:<15} {:>5}  {:>26}  {:>26}  {:>7}",
        "name", "frame", "p", "q", "radius"
    );
    let v = |x: &[f32; 3]| format!("[{:+.4} {:+.4} {:+.4}]", x[0], x[1], x[2]);
    for c in &caps {
        println!(
            "  {:<15} {:>5}  {:>26}  {:>26}  {:>7.4}",
            c.name,
            c.frame,
            v(&c.p),
            v(&c.q),
            c.radius
        );
    }
    println!("self-collision pairs never checked ({}):", pairs.len());
    for chunk in pairs.chunks(4) {
        let line: Vec<String> = chunk.iter().map(|[a, b]| format!("{a}–{b}")).collect();
        println!("  {}", line.join(", "));
    }
    println!(
        "joint  position limits (rad)   velocity (rad/s)  acceleration (rad/s²)  sweep radius (m)"
    );
    for (j, r) in radii.iter().enumerate() {
        let ([lo, hi], v, acc) = (lim.position[j], lim.velocity[j], lim.acceleration[j]);
        println!(
            "  {}    [{lo:+.4}, {hi:+.4}]      {v:>8.4}          {acc:>8.4}               {r:.4}",
            j + 1
        );
    }
    Ok(())
}
