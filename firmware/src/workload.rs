//! The firmware's job: plan exp1, time-parameterise the path, stream it.
//!
//! The control box's end of the link runs here too (the driver's `Receiver` over an
//! in-memory `Duplex`), because the sender needs its replies (`HelloAck`, acks, flow
//! control) and a box on the host would run on the host's wall clock while the firmware
//! runs on QEMU's instruction-counted virtual clock. Every byte the sender writes also
//! goes out of UART0, where the host decodes it. Link time is simulated: 1 ms per
//! round of both ends, so the stream does not depend on how fast the CPU is.

use core::sync::atomic::{AtomicBool, Ordering};

use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use urplan_core::collision::Scene;
use urplan_core::kinematics::{Joints, UR3, pose_from_parts};
use urplan_core::plan::{
    Algorithm, GoalSet, GoalTurns, Outcome, POSE_GOALS, Planner, Settings, Status,
};
use urplan_core::scenes::EXP1;
use urplan_core::space::JointSpace;
use urplan_core::traj::{self, Trajectory};
use urplan_driver::{
    Duplex, DuplexEnd, JointSetpoint, Receiver, ReceiverConfig, Sender, SenderConfig, SenderState,
    Transport,
};

use crate::measure::{
    InsnCounter, urplan_profile_end, urplan_profile_plan, urplan_profile_trajectory,
};
use crate::uart::Uart0;

/// The fixed seed of the plan (`urplan plan --scene exp1 --seed 1` on the host).
pub const SEED: u64 = 1;
/// Nodes per tree.
pub const TREE_NODES: usize = 1024;
/// Waypoints per path (raw and shortcut), and corners of the trajectory.
pub const PATH_POINTS: usize = 64;
/// Boxes the scene holds.
pub const SCENE_BOXES: usize = 4;
/// The planner's type; its state is [`PlannerT::BYTES`] bytes.
pub type PlannerT = Planner<6, TREE_NODES, PATH_POINTS>;
/// Bytes of buffer each way of the in-memory link to the box.
const LINK_BYTES: usize = 512;
/// The driver's sender, with a retransmit window of 32 setpoints.
pub type SenderT = Sender<32>;
/// The simulated control box, buffering up to 32 setpoints.
pub type ReceiverT = Receiver<32>;
/// The in-memory link between them.
pub type LinkT = Duplex<LINK_BYTES>;
/// Link rounds (1 ms each) allowed beyond the trajectory's duration.
const LINK_SLACK_ROUNDS: u64 = 5_000;

/// The planner's state, in `.bss` (it is too large for the stack). Reached
/// only through [`take_planner`], which hands it out once (the pattern of
/// `Uart0::take`).
static mut PLANNER: PlannerT = PlannerT::new();

/// Set once [`take_planner`] has handed out `PLANNER`.
static PLANNER_TAKEN: AtomicBool = AtomicBool::new(false);

/// The planner's state, or `None` if it was taken already.
pub fn take_planner() -> Option<&'static mut PlannerT> {
    if PLANNER_TAKEN.swap(true, Ordering::AcqRel) {
        return None;
    }
    let planner = &raw mut PLANNER;
    // SAFETY: the flag lets this line run at most once, so this is the only
    // reference to PLANNER the program ever makes.
    Some(unsafe { &mut *planner })
}

/// What stopped the run.
#[derive(Debug)]
pub enum Failure {
    /// exp1 does not fit `Scene<SCENE_BOXES>`.
    Scene(urplan_core::collision::SceneError),
    /// No valid goal configuration.
    Goal(urplan_core::space::GoalError),
    /// The planner ended without a path (its status is in the plan line).
    NotSolved,
    /// The path could not be time-parameterised.
    Trajectory(traj::TrajError),
    /// The sender or the box refused its configuration.
    LinkConfig,
    /// The sender stopped in this state before the box executed the whole stream.
    Stream(SenderState),
    /// The planner's state was taken already (`run` called twice).
    PlannerTaken,
}

/// The stage and the error's variant and fields, floats as bits (see [`crate::describe`]:
/// the errors' own `Display` would link core's float formatting).
impl core::fmt::Display for Failure {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        use crate::describe;
        match self {
            Failure::Scene(e) => write!(f, "exp1: {}", describe::Scene(e)),
            Failure::Goal(e) => write!(f, "goal: {}", describe::Goal(e)),
            Failure::NotSolved => write!(f, "not solved"),
            Failure::Trajectory(e) => write!(f, "trajectory: {}", describe::Traj(e)),
            Failure::LinkConfig => write!(f, "link configuration refused"),
            Failure::Stream(s) => write!(
                f,
                "the stream did not complete: sender {}",
                describe::Sender(*s)
            ),
            Failure::PlannerTaken => write!(f, "the planner's state was taken already"),
        }
    }
}

/// What the run produced and what it cost.
pub struct Report<'a> {
    /// The planner's outcome.
    pub outcome: Outcome,
    /// The shortcut path (empty unless solved).
    pub path: &'a [Joints],
    /// Setpoints in the trajectory's stream (0 if it was not built).
    pub setpoints: usize,
    /// Frames the sender wrote.
    pub frames_sent: u64,
    /// Setpoints the box executed.
    pub executed: u64,
    /// The sender's final state.
    pub sender: Option<SenderState>,
    /// What went wrong, if anything.
    pub error: Option<Failure>,
    /// Instructions of `Planner::solve` (plan and shortcut).
    pub plan_insns: u64,
    /// Instructions to build the goal set (IK, clearance, the turns).
    pub goal_insns: u64,
    /// Instructions of `Trajectory::new`.
    pub traj_insns: u64,
    /// Clearance evaluations `Trajectory::new` spent certifying segments and blends.
    pub traj_clearance_evals: u32,
    /// Instructions of streaming: setpoint generation, both link ends, UART.
    pub stream_insns: u64,
    /// Link rounds (simulated milliseconds) until the sender was done.
    pub link_rounds: u64,
    /// Mean instructions of one `Scene::clearance` over the path's waypoints.
    pub clearance_eval_insns: u64,
    /// Mean instructions of six `urplan_core::math::sincos` (f32 only) at those
    /// configurations: the trigonometry of one clearance evaluation (the collision
    /// model's forward kinematics calls it once per joint).
    pub core_sincos_per_eval_insns: u64,
}

/// A transport that copies every byte written to UART0 as well.
struct TeeUart<'u, T> {
    inner: T,
    uart: &'u mut Uart0,
}

impl<T: Transport> Transport for TeeUart<'_, T> {
    type Error = T::Error;
    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        let n = self.inner.write(buf)?;
        self.uart.write_all(&buf[..n]);
        Ok(n)
    }
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        self.inner.read(buf)
    }
    fn advance(&mut self, now_us: u64) {
        self.inner.advance(now_us)
    }
}

/// The setpoint the sender streams for a trajectory point: its position, one control
/// period after the previous one (the first: one period from the start, where the box is).
pub fn joint_setpoint(p: &traj::Setpoint, period_us: u32) -> JointSetpoint {
    JointSetpoint {
        q: p.q,
        duration_us: period_us,
    }
}

/// A report with nothing done yet.
pub fn empty_report() -> Report<'static> {
    Report {
        outcome: Outcome {
            status: Status::IterationLimit,
            stats: Default::default(),
        },
        path: &[],
        setpoints: 0,
        frames_sent: 0,
        executed: 0,
        sender: None,
        error: None,
        plan_insns: 0,
        goal_insns: 0,
        traj_insns: 0,
        traj_clearance_evals: 0,
        stream_insns: 0,
        link_rounds: 0,
        clearance_eval_insns: 0,
        core_sincos_per_eval_insns: 0,
    }
}

/// Plans exp1 (compiled in) from `start`: the scene, its goal configurations
/// (counted), `Planner::solve` with RRT-Connect and the default settings from
/// the fixed seed (counted, between the profile markers). The one planning
/// function of both applications (the UART one plans from exp1's start, the
/// Ethernet one from the robot's `actual_q`). Fills `report`'s outcome, path
/// and counts; on success returns the scene and the shortcut path.
#[inline(never)]
pub fn plan(
    counter: &InsnCounter,
    start: &Joints,
    report: &mut Report<'static>,
) -> Result<(Scene<SCENE_BOXES>, &'static [Joints]), Failure> {
    let planner = take_planner().ok_or(Failure::PlannerTaken)?;
    let scene = Scene::<SCENE_BOXES>::from_spec(&EXP1).map_err(Failure::Scene)?;
    let space = JointSpace::new(&scene);
    let goal_pose = pose_from_parts(EXP1.goal_position, EXP1.goal_rotation);
    let (goal_insns, goals) = counter.count(|| {
        GoalSet::<6, POSE_GOALS>::pose(&space, &goal_pose, start, None, GoalTurns::default())
    });
    report.goal_insns = goal_insns;
    let goals = goals.map_err(Failure::Goal)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(SEED);
    let settings = Settings::default();
    urplan_profile_plan();
    let (plan_insns, outcome) = counter.count(|| {
        planner.solve(
            &space,
            Algorithm::RrtConnect,
            start,
            &goals,
            &settings,
            &mut rng,
        )
    });
    urplan_profile_end();
    report.plan_insns = plan_insns;
    report.outcome = outcome;
    if outcome.status != Status::Solved {
        return Err(Failure::NotSolved);
    }
    let path: &'static [Joints] = planner.path();
    report.path = path;
    Ok((scene, path))
}

/// Time-parameterises `path` at the control period `period` (s) with the
/// default settings otherwise (the host's `traj_cmd::settings` for that
/// rate), counted, between the profile markers.
pub fn trajectory<'p>(
    counter: &InsnCounter,
    scene: &Scene<SCENE_BOXES>,
    path: &'p [Joints],
    period: f32,
    report: &mut Report<'_>,
) -> Result<Trajectory<'p, PATH_POINTS>, Failure> {
    let tsettings = traj::Settings {
        period,
        ..traj::Settings::default()
    };
    urplan_profile_trajectory();
    let (traj_insns, trajectory) = counter.count(|| {
        Trajectory::<PATH_POINTS>::new(path, &UR3.limits, &tsettings, &JointSpace::new(scene))
    });
    urplan_profile_end();
    report.traj_insns = traj_insns;
    let trajectory = trajectory.map_err(Failure::Trajectory)?;
    report.setpoints = trajectory.setpoint_count();
    report.traj_clearance_evals = trajectory.stats().clearance_evals;
    Ok(trajectory)
}

/// Plans, parameterises and streams; see the module docs.
#[inline(never)]
pub fn run(counter: &InsnCounter, uart: &mut Uart0) -> Report<'static> {
    let mut report = empty_report();
    let (scene, path) = match plan(counter, &EXP1.start_q, &mut report) {
        Ok(p) => p,
        Err(e) => {
            report.error = Some(e);
            return report;
        }
    };
    eval_costs(counter, &scene, path, &mut report);
    let trajectory = match trajectory(counter, &scene, path, traj::PERIOD_CB3, &mut report) {
        Ok(t) => t,
        Err(e) => {
            report.error = Some(e);
            return report;
        }
    };
    let (stream_insns, ()) = counter.count(|| stream(&trajectory, uart, &mut report));
    report.stream_insns = stream_insns;
    report
}

/// Measures, as means over the configurations `qs`: one clearance evaluation, and the
/// trigonometry of one forward kinematics (six f32-only `urplan_core::math::sincos`).
///
/// `libm`'s `sinf`/`cosf`/`sincosf`, which evaluate in software `f64` here (about 12 900
/// instructions for six `sincosf`, measured before core had `math::sincos`), are no longer
/// measured: their 10 KiB of code were in the image for that comparison only.
fn eval_costs(
    counter: &InsnCounter,
    scene: &Scene<SCENE_BOXES>,
    qs: &[Joints],
    report: &mut Report<'_>,
) {
    use core::hint::black_box;
    let (mut clearance, mut core_sincos) = (0u64, 0u64);
    for q in qs {
        clearance += counter.count(|| black_box(scene.clearance(black_box(q)))).0;
        core_sincos += counter
            .count(|| {
                let mut acc = 0.0f32;
                for &x in q {
                    let (s, c) = urplan_core::math::sincos(black_box(x));
                    acc += s + c;
                }
                black_box(acc)
            })
            .0;
    }
    let n = qs.len().max(1) as u64;
    report.clearance_eval_insns = clearance / n;
    report.core_sincos_per_eval_insns = core_sincos / n;
}

/// Streams the trajectory with the driver's sender to a box on an in-memory link,
/// copying the sender's bytes to UART0.
fn stream(trajectory: &Trajectory<'_, PATH_POINTS>, uart: &mut Uart0, report: &mut Report<'_>) {
    let rate_hz = (1.0 / trajectory.period() + 0.5) as u16;
    let period_us = 1_000_000 / u32::from(rate_hz);
    let scfg = SenderConfig::new(UR3.limits.position, UR3.limits.velocity, rate_hz);
    let mut rcfg = ReceiverConfig::new(UR3.limits.position, UR3.limits.velocity, rate_hz);
    rcfg.initial_q = EXP1.start_q;
    let (Ok(mut sender), Ok(mut receiver)) = (SenderT::new(&scfg, 1), ReceiverT::new(&rcfg)) else {
        report.error = Some(Failure::LinkConfig);
        return;
    };
    let link = LinkT::new();
    let (host_end, mut box_end): (DuplexEnd<'_, LINK_BYTES>, _) = link.ends();
    let mut host = TeeUart {
        inner: host_end,
        uart,
    };
    let mut source = trajectory
        .setpoints()
        .map(|p| joint_setpoint(&p, period_us));
    let max_rounds = (f64::from(trajectory.duration()) * 1000.0) as u64 + LINK_SLACK_ROUNDS;
    let mut executed = 0u64;
    let mut state = SenderState::Connecting;
    for round in 0..max_rounds {
        let now_us = round * 1000;
        // The in-memory link's error type is uninhabited.
        let Ok(s) = sender.poll(now_us, &mut host, &mut source);
        state = s;
        let Ok(()) = receiver.poll(now_us, &mut box_end, |_| executed += 1);
        report.link_rounds = round + 1;
        if !matches!(state, SenderState::Connecting | SenderState::Streaming) {
            break;
        }
    }
    report.sender = Some(state);
    report.executed = executed;
    report.frames_sent = sender.counters().frames;
    if state != SenderState::Done {
        report.error = Some(Failure::Stream(state));
    }
}
