//! `urplan plan ... --trajectory`: the planned path as a stream of joint
//! setpoints, its durations and limit ratios, and optionally a CSV of it.

use clap::Args;
use serde_json::{Map, Value};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::time::Instant;
use urplan_core::collision::Scene;
use urplan_core::kinematics::{Joints, UR3};
use urplan_core::space::{JointSpace, Space};
use urplan_core::traj::{PERIOD_CB3, PERIOD_E_SERIES, Setpoint, Settings, Trajectory};

use crate::output::{CliError, err, num};

/// Most distinct waypoints a path may have for `--trajectory`.
pub const TRAJ_CAPACITY: usize = 256;

/// Times a planned joint path in `scene`: the one place the host builds a
/// [`Trajectory`] of a scene's path (`run`, `plot`, `ur`, the Python
/// bindings), certified through the scene's [`JointSpace`], the planner's
/// certifier. The error is the trajectory's one-line reason.
pub fn time_path<'p, const B: usize>(
    path: &'p [Joints],
    scene: &Scene<B>,
    settings: &Settings,
) -> Result<Trajectory<'p, TRAJ_CAPACITY>, String> {
    Trajectory::new(path, &UR3.limits, settings, &JointSpace::new(scene))
        .map_err(|e| format!("trajectory: {e}"))
}

/// Trajectory options of `urplan plan` (flattened into its arguments).
#[derive(Args, Debug, Clone, PartialEq)]
pub struct TrajArgs {
    /// Time-parameterise the path into joint setpoints (adds durations and limit ratios to the output).
    #[arg(long)]
    pub trajectory: bool,
    /// Controller rate, Hz: 125 (CB3) or 500 (e-Series).
    #[arg(long, default_value_t = 125, value_parser = parse_rate, requires = "trajectory")]
    pub rate: u32,
    /// Fraction of the joint limits to use, 0 < S <= 1 (velocity x S, acceleration x S²).
    #[arg(long, default_value_t = 1.0, value_name = "S", requires = "trajectory")]
    pub speed: f32,
    /// Largest deviation of a corner blend from its waypoint, radians per joint (0: stop at every corner).
    #[arg(
        long,
        default_value_t = 0.05,
        value_name = "RAD",
        requires = "trajectory"
    )]
    pub blend_tolerance: f32,
    /// Jerk limit, rad/s³ on every joint (scaled by S³); 0: none.
    #[arg(long, default_value_t = 0.0, value_name = "J", requires = "trajectory")]
    pub jerk: f32,
    /// Write one row per setpoint: t,q1..q6,qd1..qd6 (seconds, radians, rad/s).
    #[arg(long, value_name = "FILE", requires = "trajectory")]
    pub csv: Option<PathBuf>,
}

impl Default for TrajArgs {
    fn default() -> Self {
        Self {
            trajectory: true,
            rate: 125,
            speed: 1.0,
            blend_tolerance: 0.05,
            jerk: 0.0,
            csv: None,
        }
    }
}

fn parse_rate(s: &str) -> Result<u32, String> {
    match s {
        "125" => Ok(125),
        "500" => Ok(500),
        _ => Err(format!(
            "{s} Hz: the rate must be 125 (CB3) or 500 (e-Series)"
        )),
    }
}

/// The trajectory settings these arguments ask for.
pub fn settings(args: &TrajArgs) -> Result<Settings, CliError> {
    let period = match args.rate {
        125 => PERIOD_CB3,
        500 => PERIOD_E_SERIES,
        r => return Err(err(format!("--rate {r}: must be 125 or 500"))),
    };
    Ok(Settings {
        speed: args.speed,
        period,
        tolerance: args.blend_tolerance,
        jerk: args.jerk,
        ..Settings::default()
    })
}

/// Largest finite-difference ratios to the UR3's (unscaled) limits.
#[derive(Default)]
struct Ratios {
    velocity: f64,
    acceleration: f64,
    /// The part of an acceleration ratio that `f32` rounding of the setpoints alone can produce.
    rounding: f64,
    /// Largest |Δ²q̇|/h², rad/s³.
    jerk: f64,
}

impl Ratios {
    fn add(&mut self, prev2: Option<&Setpoint>, prev: &Setpoint, cur: &Setpoint, h: f64) {
        let lim = &UR3.limits;
        for j in 0..6 {
            let v = (f64::from(cur.q[j]) - f64::from(prev.q[j])) / h;
            self.velocity = self.velocity.max(v.abs() / f64::from(lim.velocity[j]));
            if let Some(p2) = prev2 {
                let d2 = f64::from(cur.q[j]) - 2.0 * f64::from(prev.q[j]) + f64::from(p2.q[j]);
                let a = f64::from(lim.acceleration[j]);
                self.acceleration = self.acceleration.max((d2 / (h * h)).abs() / a);
                let m = cur.q[j].abs().max(prev.q[j].abs()).max(p2.q[j].abs());
                let ulp = f64::from(m.next_up() - m);
                self.rounding = self.rounding.max(2.0 * ulp / (h * h) / a);
                let dd = f64::from(cur.qd[j]) - 2.0 * f64::from(prev.qd[j]) + f64::from(p2.qd[j]);
                self.jerk = self.jerk.max(dd.abs() / (h * h));
            }
        }
    }
}

fn csv_row(w: &mut impl Write, p: &Setpoint) -> std::io::Result<()> {
    write!(w, "{:?}", p.t)?;
    for x in p.q.iter().chain(p.qd.iter()) {
        write!(w, ",{x:?}")?;
    }
    writeln!(w)
}

/// Parameterises `path` in `model` (a scene) and reports, as JSON fields:
/// `duration_s`, `duration_stop_and_go_s`, `setpoints`, `max_velocity_ratio`
/// and `max_acceleration_ratio` (largest |v|/v_max and |a|/a_max over every
/// joint and setpoint, from finite differences of the setpoints, against the
/// UR3's limits: at most `speed` and `speed²` up to `f32` rounding, whose
/// share is `acceleration_ratio_rounding_floor`), `max_jerk_rad_s3` (from
/// second differences of the setpoint velocities), the blend statistics, and
/// the time to build the trajectory and to generate its whole stream.
/// Writes the CSV when `args.csv` is set.
pub fn report<S: Space<6> + ?Sized>(
    path: &[Joints],
    model: &S,
    args: &TrajArgs,
) -> Result<Map<String, Value>, CliError> {
    let settings = settings(args)?;
    let t0 = Instant::now();
    let traj = Trajectory::<TRAJ_CAPACITY>::new(path, &UR3.limits, &settings, model)
        .map_err(|e| err(format!("trajectory: {e}")))?;
    let build_s = t0.elapsed().as_secs_f64();

    // Timed pass: the stream alone, as a controller would consume it.
    let t1 = Instant::now();
    let mut sum = 0.0f32;
    for p in traj.setpoints() {
        sum += std::hint::black_box(p).q[0];
    }
    std::hint::black_box(sum);
    let stream_s = t1.elapsed().as_secs_f64();

    let mut csv = match &args.csv {
        Some(file) => {
            let f =
                File::create(file).map_err(|e| err(format!("--csv {}: {e}", file.display())))?;
            let mut w = BufWriter::new(f);
            let header = "t,q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6";
            writeln!(w, "{header}").map_err(|e| err(format!("--csv {}: {e}", file.display())))?;
            Some((w, file))
        }
        None => None,
    };
    let h = f64::from(traj.period());
    let mut ratios = Ratios::default();
    let (mut prev2, mut prev): (Option<Setpoint>, Option<Setpoint>) = (None, None);
    for p in traj.setpoints() {
        if let Some(pr) = prev.as_ref() {
            ratios.add(prev2.as_ref(), pr, &p, h);
        }
        if let Some((w, file)) = csv.as_mut() {
            csv_row(w, &p).map_err(|e| err(format!("--csv {}: {e}", file.display())))?;
        }
        prev2 = prev;
        prev = Some(p);
    }
    if let Some((mut w, file)) = csv {
        w.flush()
            .map_err(|e| err(format!("--csv {}: {e}", file.display())))?;
    }

    let st = traj.stats();
    let n = traj.setpoint_count();
    let mut m = Map::new();
    m.insert("duration_s".into(), num(traj.duration()));
    m.insert(
        "duration_stop_and_go_s".into(),
        num(traj.stop_and_go_duration()),
    );
    m.insert("setpoints".into(), n.into());
    m.insert("rate_hz".into(), args.rate.into());
    m.insert("speed".into(), num(args.speed));
    m.insert("blend_tolerance_rad".into(), num(args.blend_tolerance));
    m.insert("max_velocity_ratio".into(), num(ratios.velocity as f32));
    m.insert(
        "max_acceleration_ratio".into(),
        num(ratios.acceleration as f32),
    );
    m.insert(
        "acceleration_ratio_rounding_floor".into(),
        num(ratios.rounding as f32),
    );
    m.insert("max_jerk_rad_s3".into(), num(ratios.jerk as f32));
    m.insert("jerk_limit_rad_s3".into(), num(args.jerk));
    m.insert("jerk_window_s".into(), num(traj.jerk_window()));
    m.insert("blends".into(), st.blends.into());
    m.insert("stops".into(), st.stops.into());
    m.insert("blend_shrinks".into(), st.shrinks.into());
    m.insert(
        "trajectory_clearance_evals".into(),
        st.clearance_evals.into(),
    );
    m.insert("trajectory_build_ms".into(), num((build_s * 1e3) as f32));
    m.insert("stream_generation_ms".into(), num((stream_s * 1e3) as f32));
    m.insert(
        "stream_us_per_setpoint".into(),
        num((stream_s * 1e6 / n as f64) as f32),
    );
    if let Some(file) = &args.csv {
        m.insert("csv".into(), Value::String(file.display().to_string()));
    }
    Ok(m)
}

/// The report as readable lines, for the table output.
pub fn table(m: &Map<String, Value>) -> String {
    let g = |k: &str| m.get(k).map(|v| v.to_string()).unwrap_or_default();
    format!(
        "trajectory            {} setpoints at {} Hz, speed {}\n\
         duration (s)          {} blended, {} stop-and-go\n\
         corners               {} blended, {} stops, {} shrinks\n\
         max ratio to limits   velocity {}, acceleration {} (f32 rounding alone: {})\n\
         jerk (rad/s^3)        max {} (limit {}, window {} s)\n\
         time (ms)             build {}, whole stream {}",
        g("setpoints"),
        g("rate_hz"),
        g("speed"),
        g("duration_s"),
        g("duration_stop_and_go_s"),
        g("blends"),
        g("stops"),
        g("blend_shrinks"),
        g("max_velocity_ratio"),
        g("max_acceleration_ratio"),
        g("acceleration_ratio_rounding_floor"),
        g("max_jerk_rad_s3"),
        g("jerk_limit_rad_s3"),
        g("jerk_window_s"),
        g("trajectory_build_ms"),
        g("stream_generation_ms"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Free;
    impl Space<6> for Free {
        fn bounds(&self) -> &[[f32; 2]; 6] {
            &UR3.limits.position
        }
        fn clearance(&self, _q: &Joints) -> f32 {
            1.0
        }
        fn motion_bound(&self, a: &Joints, b: &Joints) -> f32 {
            let r = [0.6, 0.5, 0.3, 0.15, 0.1, 0.05];
            (0..6).map(|j| r[j] * (b[j] - a[j]).abs()).sum()
        }
    }

    #[test]
    fn report_fields_and_csv() {
        let path = [
            [0.0; 6],
            [1.0, -0.5, 0.5, 0.0, 0.0, 0.0],
            [1.5, -1.0, 0.0, 1.0, 0.0, 0.0],
        ];
        let file = std::env::temp_dir().join(format!("urplan-traj-{}.csv", std::process::id()));
        let args = TrajArgs {
            rate: 500,
            csv: Some(file.clone()),
            ..TrajArgs::default()
        };
        let m = report(&path, &Free, &args).unwrap();
        let d = m["duration_s"].as_f64().unwrap();
        let sg = m["duration_stop_and_go_s"].as_f64().unwrap();
        assert!(d > 0.5 && d < sg, "{d} vs {sg}");
        let n = m["setpoints"].as_u64().unwrap() as usize;
        assert_eq!(n as f64, (d / 0.002).ceil() + 1.0);
        let vr = m["max_velocity_ratio"].as_f64().unwrap();
        let ar = m["max_acceleration_ratio"].as_f64().unwrap();
        let floor = m["acceleration_ratio_rounding_floor"].as_f64().unwrap();
        assert!(vr > 0.5 && vr <= 1.0 + 1e-4, "{vr}");
        assert!(ar > 0.9 && ar <= 1.0 + floor, "{ar}");
        let text = std::fs::read_to_string(&file).unwrap();
        std::fs::remove_file(&file).ok();
        let rows: Vec<&str> = text.lines().collect();
        assert_eq!(rows[0], "t,q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6");
        assert_eq!(rows.len(), n + 1);
        let last: Vec<f32> = rows[n].split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(&last[1..7], &path[2]);
        assert_eq!(&last[7..], &[0.0; 6]);
        assert!(!table(&m).is_empty());
        let jerky = TrajArgs {
            jerk: 40.0,
            ..TrajArgs::default()
        };
        let m = report(&path, &Free, &jerky).unwrap();
        let j = m["max_jerk_rad_s3"].as_f64().unwrap();
        assert!(j > 20.0 && j <= 40.1, "{j}");
        assert!(m["duration_s"].as_f64().unwrap() > d + 0.2);
    }

    #[test]
    fn bad_speed_is_one_line() {
        let path = [[0.0; 6], [1.0; 6]];
        let args = TrajArgs {
            speed: 0.0,
            ..TrajArgs::default()
        };
        let e = report(&path, &Free, &args).unwrap_err().to_string();
        assert_eq!(e, "trajectory: speed fraction 0 is not in (0, 1]");
        assert!(parse_rate("250").is_err());
    }
}
