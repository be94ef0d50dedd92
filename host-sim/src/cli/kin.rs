//! `urplan fk`, `urplan ik`: the kinematics, exposed.

use clap::Args;
use urplan_core::kinematics::{IkOptions, Joints, UR3, forward, inverse, pose_from_parts};

use super::output::{CliResult, err, print_json};
use crate::input::{parse_finite, parse_joints, parse_rotation};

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

/// Runs `urplan fk`.
pub fn fk(a: FkArgs) -> CliResult {
    let q = parse_joints("fk", &a.q, a.deg)?;
    let t = forward(&UR3.dh, &q);
    let p = t.translation.vector;
    let r = t.rotation.matrix();
    if a.json {
        #[derive(serde::Serialize)]
        struct Fk {
            position: [f32; 3],
            rotation: [[f32; 3]; 3],
        }
        print_json(&Fk {
            position: [p.x, p.y, p.z],
            rotation: [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]),
        });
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
                #[derive(serde::Serialize)]
                struct IkError {
                    error: String,
                }
                print_json(&IkError {
                    error: e.to_string(),
                });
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
        #[derive(serde::Serialize)]
        struct Ik {
            solutions: Vec<Vec<f32>>,
            wrist_singular: bool,
        }
        print_json(&Ik {
            solutions: sols.iter().map(show).collect(),
            wrist_singular: sols.wrist_singular,
        });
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
