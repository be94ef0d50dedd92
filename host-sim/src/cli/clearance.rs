//! `urplan clearance`: the clearance of one configuration in a scene.

use clap::Args;

use super::model::parse_tool;
use super::output::{CliResult, err, print_json};
use crate::input::parse_joints;
use crate::scene_file::load;

/// Arguments of `urplan clearance`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct ClearanceArgs {
    /// Built-in scene (exp1, exp2, exp3) or a scene file (JSON).
    #[arg(long, value_name = "NAME_OR_FILE", default_value = "exp1")]
    pub scene: String,
    /// Six joint angles, radians (degrees with --deg).
    #[arg(num_args = 1.., value_name = "Q")]
    pub q: Vec<f64>,
    /// Angles are in degrees.
    #[arg(long)]
    pub deg: bool,
    /// Add a tool capsule on the flange: LENGTH along the flange z axis and RADIUS, metres.
    #[arg(long, num_args = 2, value_names = ["LENGTH", "RADIUS"])]
    pub tool: Option<Vec<f64>>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `urplan clearance`.
pub fn clearance(a: ClearanceArgs) -> CliResult {
    let q = parse_joints("clearance", &a.q, a.deg)?;
    let mut loaded = load(&a.scene)?;
    let scene = &mut loaded.scene;
    scene
        .set_tool(parse_tool(&a.tool)?)
        .map_err(|e| err(format!("--tool: {e}")))?;
    scene
        .limits()
        .check(&q)
        .map_err(|e| err(format!("clearance: {e}")))?;
    let c = scene.clearance(&q);
    let capsule = scene.capsule_name(c.capsule).unwrap_or("?");
    let obstacle = scene.obstacle_name(c.obstacle);
    if a.json {
        #[derive(serde::Serialize)]
        struct Clearance<'a> {
            clearance: f32,
            capsule: &'a str,
            obstacle: &'a str,
            valid: bool,
        }
        print_json(&Clearance {
            clearance: c.distance,
            capsule,
            obstacle,
            valid: c.distance >= 0.0,
        });
    } else {
        println!(
            "scene          {} (margin {} m, {} boxes)",
            loaded.name,
            scene.margin(),
            scene.box_count()
        );
        println!(
            "clearance (m)  {:+.6}  (signed distance minus the margin)",
            c.distance
        );
        println!("closest pair   {capsule} – {obstacle}");
        println!(
            "valid          {}",
            if c.distance >= 0.0 {
                "yes"
            } else {
                "no (collision or within the margin)"
            }
        );
    }
    Ok(())
}
