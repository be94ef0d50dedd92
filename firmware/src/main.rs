//! urplan on a Cortex-M4F: plans the thesis's experiment 1 with the same `urplan-core`
//! the host uses, streams the setpoints out of UART0 with `urplan-driver`'s sender, and
//! reports by semihosting. Runs on QEMU's mps2-an386 (`cargo xtask firmware`).
//!
//! Output (semihosting stdout), one JSON object per line:
//! 1. the plan: `{"status","seed","iterations","path":[[q1..q6],...],"setpoints","frames_sent"}`,
//!    waypoints in `{:?}` form, which round-trips `f32` exactly;
//! 2. the measurements: `{"measure":{...}}` (instructions, stack, sizes of the state).
//!
//! Exit status (semihosting): 0 when the plan was solved and sent, 1 otherwise.
#![no_std]
#![no_main]

mod measure;
mod uart;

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

#[entry]
fn main() -> ! {
    let cp = cortex_m::Peripherals::take().expect("first and only take");
    let counter = InsnCounter::start(cp.SYST);
    let mut out = Out(hio::hstdout().expect("semihosting stdout"));
    let mut uart = uart::Uart0::take().expect("first and only take");

    const CALIBRATION_LOOPS: u32 = 1_000_000;
    let calibration = measure::calibrate(&counter, CALIBRATION_LOOPS);

    let ok = run(&counter, &mut uart, &mut out);

    let (sincos, loop_overhead) = sincos_cost(&counter, 1000);
    let stack = measure::stack_high_water();
    let _ = writeln!(
        out,
        "{{\"measure\":{{\"calibration\":{{\"expected\":{},\"counted\":{}}},\"insns_per_tick\":{},\
         \"sinf_cosf_pair_insns\":{},\"bench_loop_insns\":{},\
         \"stack_bytes\":{},\"stack_high_water_bytes\":{},\"uart_bytes\":{}}}}}",
        2 * u64::from(CALIBRATION_LOOPS),
        calibration,
        measure::INSNS_PER_TICK,
        sincos,
        loop_overhead,
        stack.size,
        stack.high_water,
        uart.bytes_written(),
    );
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {}
}

/// The workload. Until the planner lands: forward kinematics of exp1's start.
fn run(counter: &InsnCounter, uart: &mut uart::Uart0, out: &mut Out) -> bool {
    let scene = &urplan_core::scenes::EXP1;
    let (insns, pose) = counter.count(|| {
        urplan_core::kinematics::forward(&urplan_core::kinematics::UR3.dh, &scene.start_q)
    });
    let t = pose.translation.vector;
    uart.write_all(b"urplan");
    let _ = writeln!(
        out,
        "{{\"fk_start\":[{:?},{:?},{:?}],\"fk_insns\":{}}}",
        t.x, t.y, t.z, insns
    );
    unimplemented!("the planner (core/src/plan) has not landed yet")
}
