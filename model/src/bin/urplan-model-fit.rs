//! `urplan-model-fit`: the fit as a small command until `urplan model fit`
//! calls [`urplan_model::fit`] (same options), and the generator of the
//! built-in models.
//!
//! ```text
//! urplan-model-fit fit --urdf FILE [--package-root DIR] [--tip LINK] --out MODEL.json [--report REPORT.json]
//! urplan-model-fit builtin [NAME ...] [--check] [--report-dir DIR]
//! ```

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(about = "Fit a urplan robot model (DH, limits, capsules, self pairs) to a URDF")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
#[allow(clippy::large_enum_variant)] // parsed once
enum Cmd {
    /// Fit a URDF and write the model file.
    Fit {
        /// The URDF.
        #[arg(long)]
        urdf: PathBuf,
        /// Where package:// paths resolve (default: the URDF's folder).
        #[arg(long)]
        package_root: Option<PathBuf>,
        /// The tip link: DH frame 6, the flange.
        #[arg(long, default_value = "tool0")]
        tip: String,
        /// The model file to write.
        #[arg(long)]
        out: PathBuf,
        /// Also write the fit report (JSON) here.
        #[arg(long)]
        report: Option<PathBuf>,
        /// A ROS joint_limits.yaml with each arm joint's max_velocity.
        #[arg(long)]
        joint_limits: Option<PathBuf>,
        /// Give continuous arm joints the position range +- this, rad.
        #[arg(long)]
        continuous_limit: Option<f64>,
        /// Acceleration limit of every joint, rad/s^2 (default 5).
        #[arg(long)]
        acceleration: Option<f64>,
        /// The model's id (default: the URDF's robot name).
        #[arg(long)]
        id: Option<String>,
        /// The model's display name (default: the id).
        #[arg(long)]
        name: Option<String>,
        /// The name of the tool (the links fixed to the flange off the chain).
        #[arg(long, default_value = "tool")]
        tool_name: String,
        /// Most capsules on the arm.
        #[arg(long, default_value_t = 12)]
        arm_capsules: usize,
        /// Most capsules on the tool.
        #[arg(long, default_value_t = 12)]
        tool_capsules: usize,
    },
    /// Regenerate the built-in models (core/data/models/NAME.json) from
    /// ../shared/robots, or with --check compare them byte for byte.
    Builtin {
        /// Models (default: all).
        names: Vec<String>,
        /// Compare with the committed files instead of writing them.
        #[arg(long)]
        check: bool,
        /// Write each fit report here as NAME.report.json.
        #[arg(long)]
        report_dir: Option<PathBuf>,
    },
}

fn run() -> Result<(), String> {
    match Cli::parse().cmd {
        Cmd::Fit {
            urdf,
            package_root,
            tip,
            out,
            report,
            joint_limits,
            continuous_limit,
            acceleration,
            id,
            name,
            tool_name,
            arm_capsules,
            tool_capsules,
        } => {
            let mut o = urplan_model::FitOptions::new(urdf);
            o.package_root = package_root;
            o.tip = tip;
            o.joint_limits = joint_limits;
            o.continuous_limit = continuous_limit;
            o.acceleration = acceleration;
            o.id = id;
            o.name = name;
            o.tool_name = tool_name;
            o.arm_capsules = arm_capsules;
            o.tool_capsules = tool_capsules;
            let (model, rep) = urplan_model::fit(&o).map_err(|e| e.to_string())?;
            std::fs::write(&out, model.to_json()).map_err(|e| format!("{}: {e}", out.display()))?;
            if let Some(r) = report {
                let text = serde_json::to_string_pretty(&rep).map_err(|e| e.to_string())?;
                std::fs::write(&r, text + "\n").map_err(|e| format!("{}: {e}", r.display()))?;
            }
            print!("{}", rep.table());
            Ok(())
        }
        Cmd::Builtin {
            names,
            check,
            report_dir,
        } => {
            let robots = urplan_model::builtin::shared_robots()?;
            let names: Vec<String> = if names.is_empty() {
                urplan_model::builtin::BUILTINS
                    .iter()
                    .map(|b| b.id.to_string())
                    .collect()
            } else {
                names
            };
            let mut stale = Vec::new();
            for n in &names {
                let (text, rep) =
                    urplan_model::builtin::generate(n, &robots).map_err(|e| format!("{n}: {e}"))?;
                let path = urplan_model::builtin::model_path(n);
                if let Some(r) = &rep {
                    print!("{}", r.table());
                    if let Some(dir) = &report_dir {
                        let p = dir.join(format!("{n}.report.json"));
                        let t = serde_json::to_string_pretty(r).map_err(|e| e.to_string())?;
                        std::fs::write(&p, t + "\n")
                            .map_err(|e| format!("{}: {e}", p.display()))?;
                    }
                }
                if check {
                    let old = std::fs::read_to_string(&path).unwrap_or_default();
                    if old != text {
                        stale.push(n.clone());
                    }
                } else {
                    std::fs::write(&path, &text).map_err(|e| format!("{}: {e}", path.display()))?;
                    println!("wrote {}", path.display());
                }
            }
            if stale.is_empty() {
                Ok(())
            } else {
                Err(format!(
                    "not what the generator writes: {}",
                    stale.join(", ")
                ))
            }
        }
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
