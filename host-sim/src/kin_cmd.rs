//! `urplan fk`, `urplan ik`: the kinematics, exposed.

use clap::Args;
use serde_json::json;
use urplan_core::kinematics::{forward, Joints, UR3};

use crate::output::{err, nums, print_json, CliError, CliResult};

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

/// Six finite joint angles from the command line, in radians.
pub fn parse_joints(what: &str, values: &[f64], deg: bool) -> Result<Joints, CliError> {
    if values.len() != 6 {
        return Err(err(format!("{what}: expected 6 joint angles, got {}", values.len())));
    }
    let mut q = [0.0f32; 6];
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(err(format!("{what}: joint {} is not a finite number ({v})", i + 1)));
        }
        q[i] = if deg { v.to_radians() } else { v } as f32;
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
        println!("flange position (m)   x {:+.6}  y {:+.6}  z {:+.6}", p.x, p.y, p.z);
        println!("flange rotation       [{:+.6} {:+.6} {:+.6}]", r[(0, 0)], r[(0, 1)], r[(0, 2)]);
        println!("                      [{:+.6} {:+.6} {:+.6}]", r[(1, 0)], r[(1, 1)], r[(1, 2)]);
        println!("                      [{:+.6} {:+.6} {:+.6}]", r[(2, 0)], r[(2, 1)], r[(2, 2)]);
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
pub fn ik(_a: IkArgs) -> CliResult {
    unimplemented!("urplan ik: closed-form IK is being written (issue 2)")
}
