//! urplan on a Cortex-M4F: plans the thesis's experiment 1 with the same `urplan-core`
//! the host uses, streams the setpoints with `urplan-driver`'s sender (to a simulated box
//! on an in-memory link, every byte copied to UART0; see `workload`), and reports by
//! semihosting. Runs on QEMU's mps2-an386 (`cargo xtask firmware`).
//!
//! Output (semihosting stdout), one JSON object per line:
//! 1. the plan: `{"status","seed","iterations","path":[[q1..q6],...],"setpoints","frames_sent"}`,
//!    waypoints in `{:?}` form, which round-trips `f32` exactly;
//! 2. the measurements: `{"measure":{...}}` (instructions, stack, sizes of the state).
//!
//! Exit status (semihosting): 0 when the plan was solved and the box executed every
//! setpoint, 1 otherwise (a panic also exits with 1, through `panic-semihosting`).
#![no_std]
#![no_main]

mod measure;
mod uart;
mod workload;

use core::fmt::Write;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
use panic_semihosting as _;

use measure::InsnCounter;

/// Semihosting stdout as a `core::fmt::Write` (one host call per `write_str`).
struct Out(hio::HostStream);

impl Write for Out {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        self.0.write_all(s.as_bytes()).map_err(|_| core::fmt::Error)
    }
}

/// Instructions one `libm::sinf` + `libm::cosf` pair takes on average over `n` angles
/// spread over [-π, π] (libm evaluates both in f64, i.e. in software on an M4F).
fn sincos_cost(counter: &InsnCounter, n: u32) -> (u64, u64) {
    let angle =
        |i: u32| -core::f32::consts::PI + (i as f32) * (2.0 * core::f32::consts::PI / n as f32);
    let (loop_only, acc0) = counter.count(|| {
        let mut acc = 0.0f32;
        for i in 0..n {
            acc += core::hint::black_box(angle(i));
        }
        acc
    });
    let (with_trig, acc1) = counter.count(|| {
        let mut acc = 0.0f32;
        for i in 0..n {
            let a = core::hint::black_box(angle(i));
            acc += libm::sinf(a) + libm::cosf(a);
        }
        acc
    });
    core::hint::black_box((acc0, acc1));
    (
        with_trig.saturating_sub(loop_only) / u64::from(n),
        loop_only / u64::from(n),
    )
}

/// Writes the path as `[[q1,...,q6],...]`, each `f32` in `{:?}` form (exact round trip).
fn write_path(out: &mut Out, path: &[[f32; 6]]) -> core::fmt::Result {
    out.write_str("[")?;
    for (i, q) in path.iter().enumerate() {
        if i > 0 {
            out.write_str(",")?;
        }
        write!(
            out,
            "[{:?},{:?},{:?},{:?},{:?},{:?}]",
            q[0], q[1], q[2], q[3], q[4], q[5]
        )?;
    }
    out.write_str("]")
}

/// Instructions as milliseconds on a 168 MHz Cortex-M4F at one instruction per cycle.
fn ms_at_168mhz(insns: u64) -> f64 {
    insns as f64 / 168_000.0
}

/// An optional failure as the inside of a JSON string (empty when there is none).
struct Shown<'a>(Option<&'a workload::Failure>);

/// Escapes what passes through for a JSON string.
struct JsonEscape<'a, 'b>(&'a mut core::fmt::Formatter<'b>);

impl Write for JsonEscape<'_, '_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for c in s.chars() {
            match c {
                '"' => self.0.write_str("\\\"")?,
                '\\' => self.0.write_str("\\\\")?,
                c if (c as u32) < 0x20 => write!(self.0, "\\u{:04x}", c as u32)?,
                c => self.0.write_char(c)?,
            }
        }
        Ok(())
    }
}

impl core::fmt::Display for Shown<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.0 {
            Some(e) => write!(JsonEscape(f), "{e}"),
            None => Ok(()),
        }
    }
}

#[entry]
fn main() -> ! {
    let cp = cortex_m::Peripherals::take().expect("first and only take");
    let counter = InsnCounter::start(cp.SYST);
    let mut out = Out(hio::hstdout().expect("semihosting stdout"));
    let mut uart = uart::Uart0::take().expect("first and only take");

    const CALIBRATION_LOOPS: u32 = 1_000_000;
    let calibration = measure::calibrate(&counter, CALIBRATION_LOOPS);

    let r = workload::run(&counter, &mut uart);
    let s = r.outcome.stats;
    let _ = write!(
        out,
        "{{\"status\":\"{}\",\"seed\":{},\"iterations\":{},\"path\":",
        r.outcome.status.name(),
        workload::SEED,
        s.iterations
    );
    let _ = write_path(&mut out, r.path);
    let _ = writeln!(
        out,
        ",\"setpoints\":{},\"frames_sent\":{}}}",
        r.setpoints, r.frames_sent
    );

    let (sincos, loop_overhead) = sincos_cost(&counter, 1000);
    let stack = measure::stack_high_water();
    let _ = writeln!(
        out,
        "{{\"measure\":{{\"error\":\"{}\",\"sender\":\"{:?}\",\"executed\":{},\"link_rounds\":{},\
         \"uart_bytes\":{},\"nodes\":[{},{}],\"clearance_evals\":{},\"path_length\":{:?},\
         \"plan_insns\":{},\"plan_ms_at_168mhz\":{:.3},\"goal_insns\":{},\"traj_insns\":{},\"traj_clearance_evals\":{},\
         \"stream_insns\":{},\"stream_insns_per_setpoint\":{},\
         \"clearance_eval_insns\":{},\"trig_per_eval_insns\":{},\"sincosf_per_eval_insns\":{},\"core_sincos_per_eval_insns\":{},\
         \"calibration\":{{\"expected\":{},\"counted\":{}}},\"insns_per_tick\":{},\
         \"sinf_cosf_pair_insns\":{},\"bench_loop_insns\":{},\
         \"planner_bytes\":{},\"trajectory_bytes\":{},\"scene_bytes\":{},\
         \"sender_bytes\":{},\"receiver_bytes\":{},\"link_bytes\":{},\
         \"stack_bytes\":{},\"stack_high_water_bytes\":{}}}}}",
        Shown(r.error.as_ref()),
        r.sender,
        r.executed,
        r.link_rounds,
        uart.bytes_written(),
        s.nodes[0],
        s.nodes[1],
        s.clearance_evals,
        s.path_length,
        r.plan_insns,
        ms_at_168mhz(r.plan_insns),
        r.goal_insns,
        r.traj_insns,
        r.traj_clearance_evals,
        r.stream_insns,
        r.stream_insns / (r.setpoints.max(1) as u64),
        r.clearance_eval_insns,
        r.trig_per_eval_insns,
        r.sincosf_per_eval_insns,
        r.core_sincos_per_eval_insns,
        2 * u64::from(CALIBRATION_LOOPS),
        calibration,
        measure::INSNS_PER_TICK,
        sincos,
        loop_overhead,
        workload::PlannerT::BYTES,
        urplan_core::traj::Trajectory::<{ workload::PATH_POINTS }>::BYTES,
        core::mem::size_of::<urplan_core::collision::Scene<{ workload::SCENE_BOXES }>>(),
        core::mem::size_of::<workload::SenderT>(),
        core::mem::size_of::<workload::ReceiverT>(),
        core::mem::size_of::<workload::LinkT>(),
        stack.size,
        stack.high_water,
    );
    let ok = r.error.is_none() && r.executed == r.setpoints as u64;
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    // Only reached without a debugger that ends the run.
    loop {
        cortex_m::asm::wfi();
    }
}
