//! What a fit measured: the report `urplan model fit` prints and writes.

use serde::Serialize;

/// FK agreement of the URDF chain and the derived DH.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FkReport {
    /// Random configurations compared (uniform within the limits, seeded).
    pub samples: usize,
    /// Largest tip position difference, URDF (f64) vs `mount · DH` (f64, as stored), m.
    pub max_position_m: f64,
    /// Largest tip rotation difference, rad.
    pub max_rotation_rad: f64,
    /// The same for core's f32 `kinematics::forward` (f32 DH, f32 angles), m.
    pub core_f32_position_m: f64,
    /// And rad.
    pub core_f32_rotation_rad: f64,
}

/// One fitted unit: an arm link, or the tool (every link fixed to the flange off the chain).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct UnitReport {
    /// The link's name, or the tool's.
    pub name: String,
    /// `"arm"` or `"tool"`.
    pub part: &'static str,
    /// DH frame.
    pub frame: usize,
    /// The URDF links whose geometry it holds.
    pub links: Vec<String>,
    /// Triangles read.
    pub triangles: usize,
    /// Its capsules' names (none when another unit's capsules already hold it).
    pub capsules: Vec<String>,
    /// When it has no capsules of its own: whose hold it.
    pub covered_by: Option<String>,
    /// Largest signed distance of a vertex or triangle sample outside the
    /// union of its body's capsules, m (≤ 0: everything inside).
    pub max_outside_m: f64,
    /// Points checked for that: every vertex and samples ≤ 1 mm apart.
    pub outside_samples: usize,
    /// Convex hull volume of its geometry, m³.
    pub hull_volume_m3: f64,
    /// Volume of the union of its capsules, m³ (quasi-Monte Carlo, 200 000 points).
    pub capsule_volume_m3: f64,
    /// `capsule_volume_m3 / hull_volume_m3`.
    pub volume_ratio: f64,
}

/// How far the capsules stand off a link's geometry.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Coverage {
    /// The link.
    pub link: String,
    /// DH frame.
    pub frame: usize,
    /// Largest distance from a point of the body's capsule-union surface
    /// to the body's geometry, over the points whose nearest geometry is
    /// this link's, m.
    pub max_m: f64,
    /// Mean of those distances, m.
    pub mean_m: f64,
    /// Surface points attributed to this link.
    pub samples: usize,
}

/// The self-collision pairs.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PairsReport {
    /// All capsule pairs.
    pub total: usize,
    /// Checked.
    pub kept: usize,
    /// Not checked: both on one DH frame.
    pub ignored_same_body: usize,
    /// Not checked: adjacent DH frames.
    pub ignored_adjacent: usize,
    /// Not checked: in contact at every sampled configuration.
    pub ignored_always_in_contact: usize,
    /// Not checked by the model file although the policy would check them
    /// (only a hand-made file has any: today's UR3 model's "never overlap"
    /// pairs); negative when the file checks pairs the policy ignores.
    pub ignored_other: isize,
    /// Configurations sampled for that.
    pub samples: usize,
}

/// Everything a fit measured.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FitReport {
    /// The model's id.
    pub model: String,
    /// The tip link (DH frame 6).
    pub tip: String,
    /// FK agreement.
    pub fk: FkReport,
    /// Capsules on the arm.
    pub arm_capsules: usize,
    /// Capsules of the tool.
    pub tool_capsules: usize,
    /// Per fitted unit.
    pub units: Vec<UnitReport>,
    /// Per link with geometry.
    pub over_coverage: Vec<Coverage>,
    /// Largest `max_outside_m` of all units, m.
    pub max_outside_m: f64,
    /// Self pairs.
    pub pairs: PairsReport,
    /// Core's `sweep_radii` (per joint, m) for these capsules.
    pub sweep_radii: [f32; 6],
    /// Core's `sweep_radii_by_frame` (`[frame][joint]`, m).
    pub sweep_radii_by_frame: [[f32; 6]; 7],
    /// Wall time of the fit, s (not part of the model).
    pub seconds: f64,
}

impl FitReport {
    /// A short text table: one line per unit, then the totals.
    pub fn table(&self) -> String {
        let mut s = format!(
            "{}: {} capsules (arm {}, tool {}); FK URDF vs DH {:.1e} m {:.1e} rad (core f32 {:.1e} m {:.1e} rad); max outside {:.2e} m; pairs kept {} ignored {} (same body {}, adjacent {}, always in contact {}, other {})\n",
            self.model,
            self.arm_capsules + self.tool_capsules,
            self.arm_capsules,
            self.tool_capsules,
            self.fk.max_position_m,
            self.fk.max_rotation_rad,
            self.fk.core_f32_position_m,
            self.fk.core_f32_rotation_rad,
            self.max_outside_m,
            self.pairs.kept,
            self.pairs.total - self.pairs.kept,
            self.pairs.ignored_same_body,
            self.pairs.ignored_adjacent,
            self.pairs.ignored_always_in_contact,
            self.pairs.ignored_other
        );
        for u in &self.units {
            s += &format!(
                "  {:<24} frame {} {:<4} caps {:>2}  outside {:>9.2e} m  volume ratio {:>5.2}{}\n",
                u.name,
                u.frame,
                u.part,
                u.capsules.len(),
                u.max_outside_m,
                u.volume_ratio,
                u.covered_by
                    .as_ref()
                    .map(|c| format!("  (held by {c})"))
                    .unwrap_or_default()
            );
        }
        for c in &self.over_coverage {
            s += &format!(
                "  over-coverage {:<36} max {:>5.1} mm  mean {:>4.1} mm\n",
                c.link,
                c.max_m * 1e3,
                c.mean_m * 1e3
            );
        }
        s += &format!("  sweep radii {:?} m\n", self.sweep_radii);
        s
    }
}
