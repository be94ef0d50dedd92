//! `urplan fk`, `urplan ik`: the kinematics, exposed.

use clap::Args;
use serde_json::json;
use urplan_core::kinematics::{IkOptions, Joints, UR3, forward, inverse, pose_from_parts};

use crate::output::{CliError, CliResult, err, nums, print_json, show};

/// Arguments of `urplan fk`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct FkArgs {
    /// Six joint angles, radians (degrees with --deg).
    #[arg(num_args = 1.., value_name = "Q")]
    pub q: Vec<f64>,
    /// Angles are in degrees.
    #[arg(long)]
    pub deg: bool,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Six joint angles from the command line, in radians: each finite and
/// within the UR3's position limits (±2π, the elbow ±π), naming the first
/// bad joint. Angles beyond the limits are refused rather than wrapped,
/// because the robot cannot take them.
pub fn parse_joints(what: &str, values: &[f64], deg: bool) -> Result<Joints, CliError> {
    if values.len() != 6 {
        return Err(err(format!(
            "{what}: expected 6 joint angles, got {}",
            values.len()
        )));
    }
    let unit = if deg { "deg" } else { "rad" };
    let mut q = [0.0f32; 6];
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(err(format!(
                "{what}: joint {} is not a finite number ({v})",
                i + 1
            )));
        }
        let x = if deg { v.to_radians() } else { v } as f32;
        let [lo, hi] = UR3.limits.position[i];
        if !(lo..=hi).contains(&x) {
            let (lo, hi) = if deg {
                (lo.to_degrees(), hi.to_degrees())
            } else {
                (lo, hi)
            };
            return Err(err(format!(
                "{what}: joint {} at {} {unit} is outside its limits [{lo:.4}, {hi:.4}] {unit}",
                i + 1,
                show(v)
            )));
        }
        q[i] = x;
    }
    Ok(q)
}

/// Runs `urplan fk`.
pub fn fk(a: FkArgs) -> CliResult {
    let q = parse_joints("fk", &a.q, a.deg)?;
    let t = forward(&UR3.dh, &q);
    let p = t.translation.vector;
    let r = t.rotation.matrix();
    if a.json {
        print_json(&json!({
            "position": nums(&[p.x, p.y, p.z]),
            "rotation": (0..3).map(|i| nums(&[r[(i, 0)], r[(i, 1)], r[(i, 2)]])).collect::<Vec<_>>(),
        }));
    } else {
        println!(
            "flange position (m)   x {:+.6}  y {:+.6}  z {:+.6}",
            p.x, p.y, p.z
        );
        println!(
            "flange rotation       [{:+.6} {:+.6} {:+.6}]",
            r[(0, 0)],
            r[(0, 1)],
            r[(0, 2)]
        );
        println!(
            "                      [{:+.6} {:+.6} {:+.6}]",
            r[(1, 0)],
            r[(1, 1)],
            r[(1, 2)]
        );
        println!(
            "                      [{:+.6} {:+.6} {:+.6}]",
            r[(2, 0)],
            r[(2, 1)],
            r[(2, 2)]
        );
    }
    Ok(())
}

/// Arguments of `urplan ik`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct IkArgs {
    /// Flange position X Y Z in the robot base frame, metres.
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"], required = true)]
    pub position: Vec<f64>,
    /// Flange rotation, row-major R11 R12 R13 R21 .. R33.
    #[arg(long, num_args = 9, value_name = "R", required = true)]
    pub rotation: Vec<f64>,
    /// Return each solution as the 2π-equivalent nearest to this configuration.
    #[arg(long, num_args = 6, value_name = "Q")]
    pub near: Option<Vec<f64>>,
    /// Angles (for --near and the output) in degrees.
    #[arg(long)]
    pub deg: bool,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Finite numbers from the command line as `f32`, naming the first bad one
/// (not a number, or too large for `f32`).
pub fn parse_finite<const N: usize>(
    what: &str,
    names: [&str; N],
    values: &[f64],
) -> Result<[f32; N], CliError> {
    if values.len() != N {
        return Err(err(format!(
            "{what}: expected {N} numbers, got {}",
            values.len()
        )));
    }
    let mut out = [0.0f32; N];
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(err(format!(
                "{what}: {} is not a finite number ({v})",
                names[i]
            )));
        }
        let x = v as f32;
        if !x.is_finite() {
            return Err(err(format!(
                "{what}: {} = {} is too large (a 32-bit float holds at most 3.4e38)",
                names[i],
                show(v)
            )));
        }
        out[i] = x;
    }
    Ok(out)
}

/// A rotation matrix, row-major, from nine command-line numbers.
pub fn parse_rotation(what: &str, values: &[f64]) -> Result<[[f32; 3]; 3], CliError> {
    let r = parse_finite(
        what,
        [
            "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33",
        ],
        values,
    )?;
    Ok([[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]])
}

/// Runs `urplan ik`.
pub fn ik(a: IkArgs) -> CliResult {
    let position = parse_finite("--position", ["x", "y", "z"], &a.position)?;
    let rotation = parse_rotation("--rotation", &a.rotation)?;
    let near = match &a.near {
        Some(v) => Some(parse_joints("--near", v, a.deg)?),
        None => None,
    };
    let pose = pose_from_parts(position, rotation);
    let opts = IkOptions {
        near,
        free_q6: near.map_or(0.0, |q| q[5]),
    };
    let sols = match inverse(&UR3.dh, &UR3.limits, &pose, &opts) {
        Ok(s) => s,
        Err(e) => {
            if a.json {
                print_json(&json!({ "error": e.to_string() }));
            }
            return Err(err(format!("ik: {e}")));
        }
    };
    let show = |q: &Joints| -> Vec<f32> {
        q.iter()
            .map(|&x| if a.deg { x.to_degrees() } else { x })
            .collect()
    };
    if a.json {
        let list: Vec<_> = sols.iter().map(|q| nums(&show(q))).collect();
        print_json(&json!({ "solutions": list, "wrist_singular": sols.wrist_singular }));
    } else {
        let unit = if a.deg { "deg" } else { "rad" };
        println!(
            "{} solution(s), joint angles in {unit}{}",
            sols.len(),
            if sols.wrist_singular {
                " (wrist singular: q6 free)"
            } else {
                ""
            }
        );
        println!("  #        q1        q2        q3        q4        q5        q6");
        for (i, q) in sols.iter().enumerate() {
            let v = show(q);
            println!(
                "{:>3} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4}",
                i, v[0], v[1], v[2], v[3], v[4], v[5]
            );
        }
    }
    Ok(())
}
