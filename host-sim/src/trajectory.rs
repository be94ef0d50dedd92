//! Time parameterisation of a planned joint path: the controller rate, the
//! settings, the one place the host builds a [`Trajectory`] of a scene's
//! path ([`time_path`], certified through the scene's [`JointSpace`]), the
//! setpoints it streams ([`Timed`]) and the report of `plan --trajectory`
//! ([`TrajReport`]).

use core::fmt;
use core::str::FromStr;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Serialize, Serializer};
use urplan_core::collision::Scene;
use urplan_core::kinematics::{Joints, UR3};
use urplan_core::space::{JointSpace, Space};
use urplan_core::traj::{PERIOD_CB3, PERIOD_E_SERIES, Setpoint, Settings, TrajError, Trajectory};

/// Most distinct waypoints a path may have for a trajectory.
pub const TRAJ_CAPACITY: usize = 256;

/// A UR controller's rate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Rate {
    /// 125 Hz (CB3).
    #[default]
    Cb3,
    /// 500 Hz (e-Series).
    ESeries,
}

/// A rate that is not a UR controller's.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RateError {
    /// What was given.
    pub given: String,
}

impl fmt::Display for RateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} Hz: the rate must be 125 (CB3) or 500 (e-Series)",
            self.given
        )
    }
}

impl std::error::Error for RateError {}

impl Rate {
    /// The rate, Hz.
    pub fn hz(self) -> u32 {
        match self {
            Rate::Cb3 => 125,
            Rate::ESeries => 500,
        }
    }

    /// The rate of `hz`.
    pub fn from_hz(hz: u32) -> Result<Self, RateError> {
        match hz {
            125 => Ok(Rate::Cb3),
            500 => Ok(Rate::ESeries),
            _ => Err(RateError {
                given: hz.to_string(),
            }),
        }
    }

    /// The control period, seconds (as the trajectory's `f32`).
    pub fn period(self) -> f32 {
        match self {
            Rate::Cb3 => PERIOD_CB3,
            Rate::ESeries => PERIOD_E_SERIES,
        }
    }

    /// The control period, µs.
    pub fn period_us(self) -> u32 {
        1_000_000 / self.hz()
    }
}

impl FromStr for Rate {
    type Err = RateError;
    fn from_str(s: &str) -> Result<Self, RateError> {
        match s {
            "125" => Ok(Rate::Cb3),
            "500" => Ok(Rate::ESeries),
            _ => Err(RateError { given: s.into() }),
        }
    }
}

impl fmt::Display for Rate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.hz())
    }
}

impl Serialize for Rate {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u32(self.hz())
    }
}

/// How a path is timed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajSettings {
    /// The controller rate.
    pub rate: Rate,
    /// Fraction of the joint limits, 0 < S ≤ 1 (velocity × S, acceleration × S²).
    pub speed: f32,
    /// Largest deviation of a corner blend from its waypoint, radians per joint.
    pub blend_tolerance: f32,
    /// Jerk limit, rad/s³ on every joint (scaled by S³); 0: none.
    pub jerk: f32,
}

impl Default for TrajSettings {
    /// 125 Hz, full speed, 0.05 rad blends, no jerk limit.
    fn default() -> Self {
        Self {
            rate: Rate::Cb3,
            speed: 1.0,
            blend_tolerance: 0.05,
            jerk: 0.0,
        }
    }
}

impl TrajSettings {
    /// The core's settings.
    pub fn core(&self) -> Settings {
        Settings {
            speed: self.speed,
            period: self.rate.period(),
            tolerance: self.blend_tolerance,
            jerk: self.jerk,
            ..Settings::default()
        }
    }
}

/// Why a path could not be timed or its setpoints written.
#[derive(Debug)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// The trajectory refused the path or the settings.
    Build(TrajError),
    /// The CSV file could not be written.
    Csv {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
}

impl fmt::Display for TrajectoryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrajectoryError::Build(e) => write!(f, "trajectory: {e}"),
            TrajectoryError::Csv { path, error } => write!(f, "--csv {}: {error}", path.display()),
        }
    }
}

impl std::error::Error for TrajectoryError {}

/// Times a planned joint path in `scene`, certified through the scene's
/// [`JointSpace`] (the planner's certifier).
pub fn time_path<'p, const B: usize>(
    path: &'p [Joints],
    scene: &Scene<B>,
    settings: &TrajSettings,
) -> Result<Trajectory<'p, TRAJ_CAPACITY>, TrajectoryError> {
    Trajectory::new(path, &UR3.limits, &settings.core(), &JointSpace::new(scene))
        .map_err(TrajectoryError::Build)
}

/// A timed path: its setpoints and durations.
#[derive(Clone, Debug)]
pub struct Timed {
    /// One setpoint a control period, the first at the start, the last at rest at the goal.
    pub setpoints: Vec<Setpoint>,
    /// The settings it was timed with.
    pub settings: TrajSettings,
    /// Duration with blends, seconds.
    pub duration: f32,
    /// Duration stopping at every waypoint, seconds.
    pub stop_and_go: f32,
    /// Time to build the trajectory and generate its stream, seconds.
    pub generation_time_s: f64,
}

impl Timed {
    /// Times `path` in `scene` and generates every setpoint.
    pub fn new<const B: usize>(
        path: &[Joints],
        scene: &Scene<B>,
        settings: &TrajSettings,
    ) -> Result<Self, TrajectoryError> {
        let t0 = Instant::now();
        let traj = time_path(path, scene, settings)?;
        let setpoints = traj.setpoints().collect();
        Ok(Self {
            setpoints,
            settings: *settings,
            duration: traj.duration(),
            stop_and_go: traj.stop_and_go_duration(),
            generation_time_s: t0.elapsed().as_secs_f64(),
        })
    }

    /// The positions of the setpoints, radians.
    pub fn positions(&self) -> Vec<Joints> {
        self.setpoints.iter().map(|s| s.q).collect()
    }

    /// The summary the run reports give.
    pub fn report(&self) -> TimedReport {
        TimedReport {
            duration_s: self.duration,
            duration_stop_and_go_s: self.stop_and_go,
            setpoints: self.setpoints.len(),
            rate_hz: self.settings.rate,
            blend_tolerance_rad: self.settings.blend_tolerance,
            generation_time_s: self.generation_time_s,
        }
    }
}

/// A timed path in `run` and `ur run` reports.
#[derive(Clone, Debug, Serialize)]
pub struct TimedReport {
    /// Duration with blends, seconds.
    pub duration_s: f32,
    /// Duration stopping at every waypoint, seconds.
    pub duration_stop_and_go_s: f32,
    /// Setpoints in the stream.
    pub setpoints: usize,
    /// Controller rate, Hz.
    pub rate_hz: Rate,
    /// Blend tolerance, radians.
    pub blend_tolerance_rad: f32,
    /// Time to build the trajectory and generate its stream, seconds.
    pub generation_time_s: f64,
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

/// What `plan --trajectory` reports of a timed path (its keys join the plan's).
#[derive(Clone, Debug, Serialize)]
pub struct TrajReport {
    /// Duration with blends, seconds.
    pub duration_s: f32,
    /// Duration stopping at every waypoint, seconds.
    pub duration_stop_and_go_s: f32,
    /// Setpoints in the stream.
    pub setpoints: usize,
    /// Controller rate, Hz.
    pub rate_hz: Rate,
    /// Fraction of the limits.
    pub speed: f32,
    /// Blend tolerance, radians.
    pub blend_tolerance_rad: f32,
    /// Largest |v|/v_max over every joint and setpoint (finite differences).
    pub max_velocity_ratio: f32,
    /// Largest |a|/a_max (second differences): at most `speed²` up to `f32` rounding.
    pub max_acceleration_ratio: f32,
    /// The share of an acceleration ratio `f32` rounding of the setpoints alone can produce.
    pub acceleration_ratio_rounding_floor: f32,
    /// Largest jerk from second differences of the setpoint velocities, rad/s³.
    pub max_jerk_rad_s3: f32,
    /// The jerk limit asked for, rad/s³ (0: none).
    pub jerk_limit_rad_s3: f32,
    /// The jerk window, seconds.
    pub jerk_window_s: f32,
    /// Corners blended.
    pub blends: usize,
    /// Corners stopped at.
    pub stops: usize,
    /// Blends shrunk to certify.
    pub blend_shrinks: usize,
    /// Clearance evaluations of the trajectory's certification.
    pub trajectory_clearance_evals: u32,
    /// Time to build the trajectory, ms.
    pub trajectory_build_ms: f32,
    /// Time to generate its whole stream, ms.
    pub stream_generation_ms: f32,
    /// Of that, µs a setpoint.
    pub stream_us_per_setpoint: f32,
    /// The CSV written, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub csv: Option<String>,
}

/// Parameterises `path` in `model` (a scene's space) and reports it (see
/// [`TrajReport`]); writes one CSV row per setpoint, `t,q1..q6,qd1..qd6`
/// (seconds, radians, rad/s), to `csv` when given.
pub fn report<S: Space<6> + ?Sized>(
    path: &[Joints],
    model: &S,
    settings: &TrajSettings,
    csv: Option<&Path>,
) -> Result<TrajReport, TrajectoryError> {
    let t0 = Instant::now();
    let traj = Trajectory::<TRAJ_CAPACITY>::new(path, &UR3.limits, &settings.core(), model)
        .map_err(TrajectoryError::Build)?;
    let build_s = t0.elapsed().as_secs_f64();

    // Timed pass: the stream alone, as a controller would consume it.
    let t1 = Instant::now();
    let mut sum = 0.0f32;
    for p in traj.setpoints() {
        sum += std::hint::black_box(p).q[0];
    }
    std::hint::black_box(sum);
    let stream_s = t1.elapsed().as_secs_f64();

    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |error| TrajectoryError::Csv { path, error }
    };
    let mut out = match csv {
        Some(file) => {
            let f = File::create(file).map_err(io(file))?;
            let mut w = BufWriter::new(f);
            writeln!(w, "t,q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6").map_err(io(file))?;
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
        if let Some((w, file)) = out.as_mut() {
            csv_row(w, &p).map_err(io(file))?;
        }
        prev2 = prev;
        prev = Some(p);
    }
    if let Some((mut w, file)) = out {
        w.flush().map_err(io(file))?;
    }
    let st = traj.stats();
    let n = traj.setpoint_count();
    Ok(TrajReport {
        duration_s: traj.duration(),
        duration_stop_and_go_s: traj.stop_and_go_duration(),
        setpoints: n,
        rate_hz: settings.rate,
        speed: settings.speed,
        blend_tolerance_rad: settings.blend_tolerance,
        max_velocity_ratio: ratios.velocity as f32,
        max_acceleration_ratio: ratios.acceleration as f32,
        acceleration_ratio_rounding_floor: ratios.rounding as f32,
        max_jerk_rad_s3: ratios.jerk as f32,
        jerk_limit_rad_s3: settings.jerk,
        jerk_window_s: traj.jerk_window(),
        blends: st.blends,
        stops: st.stops,
        blend_shrinks: st.shrinks,
        trajectory_clearance_evals: st.clearance_evals,
        trajectory_build_ms: (build_s * 1e3) as f32,
        stream_generation_ms: (stream_s * 1e3) as f32,
        stream_us_per_setpoint: (stream_s * 1e6 / n as f64) as f32,
        csv: csv.map(|f| f.display().to_string()),
    })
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
        let settings = TrajSettings {
            rate: Rate::ESeries,
            ..TrajSettings::default()
        };
        let m = report(&path, &Free, &settings, Some(&file)).unwrap();
        let d = f64::from(m.duration_s);
        let sg = f64::from(m.duration_stop_and_go_s);
        assert!(d > 0.5 && d < sg, "{d} vs {sg}");
        let n = m.setpoints;
        assert_eq!(n as f64, (d / 0.002).ceil() + 1.0);
        let vr = m.max_velocity_ratio;
        let ar = m.max_acceleration_ratio;
        assert!(vr > 0.5 && vr <= 1.0 + 1e-4, "{vr}");
        assert!(
            ar > 0.9 && ar <= 1.0 + m.acceleration_ratio_rounding_floor,
            "{ar}"
        );
        let text = std::fs::read_to_string(&file).unwrap();
        std::fs::remove_file(&file).ok();
        let rows: Vec<&str> = text.lines().collect();
        assert_eq!(rows[0], "t,q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6");
        assert_eq!(rows.len(), n + 1);
        let last: Vec<f32> = rows[n].split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(&last[1..7], &path[2]);
        assert_eq!(&last[7..], &[0.0; 6]);
        let json = serde_json::to_value(&m).unwrap();
        assert_eq!(json["rate_hz"], 500);
        assert!(json["csv"].is_string());
        let jerky = TrajSettings {
            jerk: 40.0,
            ..TrajSettings::default()
        };
        let m = report(&path, &Free, &jerky, None).unwrap();
        let j = m.max_jerk_rad_s3;
        assert!(j > 20.0 && j <= 40.1, "{j}");
        assert!(f64::from(m.duration_s) > d + 0.2);
        assert!(serde_json::to_value(&m).unwrap().get("csv").is_none());
    }

    #[test]
    fn bad_settings_are_one_line() {
        let path = [[0.0; 6], [1.0; 6]];
        let settings = TrajSettings {
            speed: 0.0,
            ..TrajSettings::default()
        };
        let e = report(&path, &Free, &settings, None)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "trajectory: speed fraction 0 is not in (0, 1]");
        assert_eq!(
            "250".parse::<Rate>().unwrap_err().to_string(),
            "250 Hz: the rate must be 125 (CB3) or 500 (e-Series)"
        );
        assert_eq!("500".parse::<Rate>(), Ok(Rate::ESeries));
        assert_eq!(Rate::from_hz(125).map(Rate::period_us), Ok(8000));
    }
}
