//! urplan on a Cortex-M4F: plans the thesis's experiment 1 with the same `urplan-core`
//! the host uses, streams the setpoints with `urplan-driver`'s sender (to a simulated box
//! on an in-memory link, every byte copied to UART0; see `workload`), and reports by
//! semihosting. Runs on QEMU's mps2-an386 (`cargo xtask firmware`).
//!
//! With the semihosting command line `<name> ethernet key=value...` (see `cmdline`) the
//! same image runs the Ethernet application instead (`cargo xtask firmware --ethernet`,
//! see `ethernet`): it reads the robot's joints by RTDE, plans from them with the same
//! planning function, sends urplan's URScript program and streams `servoj` targets to
//! it over TCP (LAN9118 + smoltcp). Its output is the plan line (as below, with
//! `"start_bits"`) and one `{"ethernet":{...}}` line.
//!
//! Output (semihosting stdout), one JSON object per line:
//! 1. the plan: `{"status","seed","iterations","path_bits":[[q1..q6],...],"setpoints","frames_sent"}`,
//!    each waypoint's joints as the IEEE-754 bit patterns of their `f32` radians (JSON
//!    integers; `f32::from_bits` gives the exact values);
//! 2. the measurements: `{"measure":{...}}` (instructions, stack, sizes of the state);
//!    the path's length is `"path_length_bits"` (its `f32` radians as bits, like the
//!    path) and `"plan_ms_at_168mhz"` is `plan_insns / 168 000` rounded to the µs.
//!
//! The firmware formats no float: one `{:?}` or `{}` of an `f32`/`f64` anywhere (here, in
//! an error message it prints, or in a panic message) links all of core's float
//! formatting, about 18 KiB of flash. Errors are written by [`describe`], floats as bits.
//!
//! Exit status (semihosting): 0 when the plan was solved and the box executed every
//! setpoint, 1 otherwise (a panic also exits with 1, through `panic-semihosting`).
#![no_std]
#![no_main]

mod alarm;
mod cmdline;
mod describe;
mod ethernet;
mod lan9118;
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

/// What the boot check of `urplan_core::math::sqrt` (`vsqrt.f32` here) found.
struct SqrtCheck {
    /// Inputs compared.
    checked: u32,
    /// Inputs where its bits differ from `libm::sqrtf`'s (two NaNs count as equal).
    mismatches: u32,
    /// Instructions of one `math::sqrt` and of one `libm::sqrtf`, each called through a
    /// function pointer in a loop.
    core_insns: u64,
    libm_insns: u64,
}

/// Compares `urplan_core::math::sqrt` with `libm::sqrtf` (the host's function: both
/// must be IEEE's correctly rounded root) bit for bit on every power of two from the
/// smallest subnormal up, three neighbours of each, signed zeros, infinities, a
/// negative number, NaN, and 4096 positive finite floats drawn from all bit patterns;
/// and times both on the drawn ones (net of the loop that draws them).
#[inline(never)]
fn sqrt_check(counter: &InsnCounter) -> SqrtCheck {
    use core::hint::black_box;
    let same = |x: f32| {
        let (a, b) = (urplan_core::math::sqrt(black_box(x)), libm::sqrtf(x));
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    };
    let (mut checked, mut mismatches) = (0u32, 0u32);
    let mut check = |x: f32| {
        checked += 1;
        if !same(x) {
            mismatches += 1;
        }
    };
    for x in [
        0.0f32,
        -0.0,
        f32::INFINITY,
        f32::NEG_INFINITY,
        -1.0,
        f32::NAN,
    ] {
        check(x);
    }
    let mut x = f32::from_bits(1);
    while x.is_finite() {
        for y in [x, x.next_up(), x.next_down(), 1.732_050_8 * x] {
            check(y);
        }
        x *= 2.0;
    }
    // xorshift32 over the positive finite bit patterns (no buffer: the stack stays small).
    const DRAWN: u32 = 4096;
    let drawn = |i: u32| {
        let mut state = 0x9e37_79b9u32 ^ i.wrapping_mul(0x85eb_ca6b);
        for _ in 0..3 {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
        }
        f32::from_bits(state % 0x7f80_0000)
    };
    for i in 0..DRAWN {
        check(drawn(i));
    }
    let time = |f: &dyn Fn(f32) -> f32| {
        let (loop_only, a) = counter.count(|| {
            let mut acc = 0.0f32;
            for i in 0..DRAWN {
                acc += black_box(drawn(i));
            }
            acc
        });
        let (with_sqrt, b) = counter.count(|| {
            let mut acc = 0.0f32;
            for i in 0..DRAWN {
                acc += f(black_box(drawn(i)));
            }
            acc
        });
        black_box((a, b));
        with_sqrt.saturating_sub(loop_only) / u64::from(DRAWN)
    };
    SqrtCheck {
        checked,
        mismatches,
        core_insns: time(&urplan_core::math::sqrt),
        libm_insns: time(&libm::sqrtf),
    }
}

/// Writes the path as `[[b1,...,b6],...]`, each `f32` as its bit pattern (exact).
fn write_path(out: &mut Out, path: &[[f32; 6]]) -> core::fmt::Result {
    out.write_str("[")?;
    for (i, q) in path.iter().enumerate() {
        if i > 0 {
            out.write_str(",")?;
        }
        let b = q.map(f32::to_bits);
        write!(
            out,
            "[{},{},{},{},{},{}]",
            b[0], b[1], b[2], b[3], b[4], b[5]
        )?;
    }
    out.write_str("]")
}

/// Instructions as milliseconds on a 168 MHz Cortex-M4F at one instruction per cycle,
/// written `m.uuu` (rounded to the nearest µs, in integers: no float formatting).
struct MsAt168Mhz(u64);

impl core::fmt::Display for MsAt168Mhz {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let us = (self.0 + 84) / 168;
        write!(f, "{}.{:03}", us / 1000, us % 1000)
    }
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

/// The loops `measure::calibrate` runs (two instructions each).
const CALIBRATION_LOOPS: u32 = 1_000_000;

/// Prints the plan line and the measure line (see the module docs). Not inlined into
/// `main`: its formatting temporaries would otherwise sit in `main`'s frame, under
/// the stack's deepest point (the stream, called from `main` through `workload::run`).
#[inline(never)]
fn print_report(
    out: &mut Out,
    r: &workload::Report<'_>,
    sqrt: &SqrtCheck,
    calibration: u64,
    uart_bytes: usize,
) {
    let s = r.outcome.stats;
    let _ = write!(
        out,
        "{{\"status\":\"{}\",\"seed\":{},\"iterations\":{},\"path_bits\":",
        r.outcome.status.name(),
        workload::SEED,
        s.iterations
    );
    let _ = write_path(out, r.path);
    let _ = writeln!(
        out,
        ",\"setpoints\":{},\"frames_sent\":{}}}",
        r.setpoints, r.frames_sent
    );

    let stack = measure::stack_high_water();
    let _ = writeln!(
        out,
        "{{\"measure\":{{\"error\":\"{}\",\"sender\":\"{}\",\"executed\":{},\"link_rounds\":{},\
         \"uart_bytes\":{},\"nodes\":[{},{}],\"clearance_evals\":{},\"path_length_bits\":{},\
         \"plan_insns\":{},\"plan_ms_at_168mhz\":{},\"goal_insns\":{},\"traj_insns\":{},\"traj_clearance_evals\":{},\
         \"stream_insns\":{},\"stream_insns_per_setpoint\":{},\
         \"clearance_eval_insns\":{},\"core_sincos_per_eval_insns\":{},\
         \"calibration\":{{\"expected\":{},\"counted\":{}}},\"insns_per_tick\":{},\
         \"sqrt_checked\":{},\"sqrt_mismatches\":{},\"sqrt_insns\":{},\"libm_sqrtf_insns\":{},\
         \"planner_bytes\":{},\"trajectory_bytes\":{},\"scene_bytes\":{},\
         \"sender_bytes\":{},\"receiver_bytes\":{},\"link_bytes\":{},\
         \"stack_bytes\":{},\"stack_high_water_bytes\":{}}}}}",
        Shown(r.error.as_ref()),
        describe::MaybeSender(r.sender),
        r.executed,
        r.link_rounds,
        uart_bytes,
        s.nodes[0],
        s.nodes[1],
        s.clearance_evals,
        s.path_length.to_bits(),
        r.plan_insns,
        MsAt168Mhz(r.plan_insns),
        r.goal_insns,
        r.traj_insns,
        r.traj_clearance_evals,
        r.stream_insns,
        r.stream_insns / (r.setpoints.max(1) as u64),
        r.clearance_eval_insns,
        r.core_sincos_per_eval_insns,
        2 * u64::from(CALIBRATION_LOOPS),
        calibration,
        measure::INSNS_PER_TICK,
        sqrt.checked,
        sqrt.mismatches,
        sqrt.core_insns,
        sqrt.libm_insns,
        workload::PlannerT::BYTES,
        urplan_core::traj::Trajectory::<{ workload::PATH_POINTS }>::BYTES,
        core::mem::size_of::<urplan_core::collision::Scene<{ workload::SCENE_BOXES }>>(),
        core::mem::size_of::<workload::SenderT>(),
        core::mem::size_of::<workload::ReceiverT>(),
        core::mem::size_of::<workload::LinkT>(),
        stack.size,
        stack.high_water,
    );
}

#[entry]
fn main() -> ! {
    let cp = cortex_m::Peripherals::take().expect("first and only take");
    let counter = InsnCounter::start(cp.SYST);
    let mut out = Out(hio::hstdout().expect("semihosting stdout"));
    let mut words = cmdline::read().unwrap_or("").split_whitespace().skip(1);
    let ok = if words.next() == Some("ethernet") {
        ethernet_main(&counter, &mut out, words)
    } else {
        uart_main(&counter, &mut out)
    };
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

/// The UART application: plan, stream to the in-memory box, report; whether it all worked.
fn uart_main(counter: &InsnCounter, out: &mut Out) -> bool {
    let mut uart = uart::Uart0::take().expect("first and only take");
    let calibration = measure::calibrate(counter, CALIBRATION_LOOPS);
    let sqrt = sqrt_check(counter);
    let r = workload::run(counter, &mut uart);
    print_report(out, &r, &sqrt, calibration, uart.bytes_written());
    r.error.is_none() && r.executed == r.setpoints as u64 && sqrt.mismatches == 0
}

/// An `f32`'s bits for each joint, `[b1,...,b6]`.
struct Bits6<'a>(&'a [f32; 6]);

impl core::fmt::Display for Bits6<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let b = self.0.map(f32::to_bits);
        write!(f, "[{},{},{},{},{},{}]", b[0], b[1], b[2], b[3], b[4], b[5])
    }
}

/// An `f64`'s bits for each joint.
struct Bits6f64<'a>(&'a [f64; 6]);

impl core::fmt::Display for Bits6f64<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let b = self.0.map(f64::to_bits);
        write!(f, "[{},{},{},{},{},{}]", b[0], b[1], b[2], b[3], b[4], b[5])
    }
}

/// Any `Display` as the inside of a JSON string.
struct JsonText<T>(Option<T>);

impl<T: core::fmt::Display> core::fmt::Display for JsonText<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match &self.0 {
            Some(e) => write!(JsonEscape(f), "{e}"),
            None => Ok(()),
        }
    }
}

/// What a stream end carries, as text.
struct EndDetail(Option<ethernet::StreamEnd>);

impl core::fmt::Display for EndDetail {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        use ethernet::StreamEnd::*;
        match self.0 {
            Some(ProtectiveStop(m)) => write!(f, "safety_mode {m}"),
            Some(Overrun(us)) => write!(f, "{us} us after its due time"),
            // StreamError's Display holds integers only.
            Some(Refused(e)) => write!(f, "{e}"),
            _ => Ok(()),
        }
    }
}

/// The Ethernet application (see `ethernet`); whether the motion completed.
#[inline(never)]
fn ethernet_main<'a>(
    counter: &InsnCounter,
    out: &mut Out,
    words: impl Iterator<Item = &'a str>,
) -> bool {
    let cfg = match cmdline::EthConfig::parse(words) {
        Ok(c) => c,
        Err(cmdline::BadArg(w)) => {
            let _ = writeln!(
                out,
                "{{\"ethernet\":{{\"error\":\"bad command-line word '{}'\"}}}}",
                JsonText(Some(w))
            );
            return false;
        }
    };
    let mut plan = workload::empty_report();
    let r = ethernet::run(counter, &cfg, &mut plan);
    let s = plan.outcome.stats;
    let _ = write!(
        out,
        "{{\"status\":\"{}\",\"seed\":{},\"iterations\":{},\"start_bits\":{},\"path_bits\":",
        plan.outcome.status.name(),
        workload::SEED,
        s.iterations,
        Bits6(&r.start),
    );
    let _ = write_path(out, plan.path);
    let _ = writeln!(
        out,
        ",\"setpoints\":{},\"path_length_bits\":{}}}",
        r.setpoints,
        s.path_length.to_bits()
    );
    let stack = measure::stack_high_water();
    let st = &r.last_state;
    let _ = writeln!(
        out,
        "{{\"ethernet\":{{\"error\":\"{}\",\"end\":\"{}\",\"end_detail\":\"{}\",\"stopped_sent\":{},\
         \"rate_hz\":{},\"controller\":[{},{},{},{}],\"goal_bits\":{},\"setpoints\":{},\"setpoints_sent\":{},\
         \"messages_sent\":{},\"worst_period_error_ns\":{},\"worst_lateness_ns\":{},\"worst_lateness_index\":{},\"late_messages\":{},\"overrun_us\":{},\
         \"plan_ns\":{},\"traj_ns\":{},\
         \"rtde_samples\":{},\"rtde_texts\":{},\"final_q_bits\":{},\"final_safety_mode\":{},\
         \"final_runtime_state\":{},\"program_ended\":{},\"nic\":{{\"rx\":{},\"rx_dropped\":{},\"tx\":{},\
         \"tx_errors\":{},\"tx_full\":{}}},\"net_bytes\":{},\"planner_bytes\":{},\"stack_bytes\":{},\
         \"stack_high_water_bytes\":{}}}}}",
        JsonText(r.error.as_ref()),
        r.end.map_or("", |e| e.name()),
        EndDetail(r.end),
        r.stopped_sent,
        cfg.rate,
        r.controller[0],
        r.controller[1],
        r.controller[2],
        r.controller[3],
        Bits6(&r.goal),
        r.setpoints,
        r.targets_sent,
        r.messages_sent,
        r.worst_period_error_ns,
        r.worst_lateness_ns,
        r.worst_lateness_index,
        r.late_messages,
        cfg.overrun_us,
        r.plan_ns,
        r.traj_ns,
        r.rtde_samples,
        r.rtde_texts,
        Bits6f64(&st.actual_q),
        st.safety_mode,
        st.runtime_state,
        r.program_ended,
        r.nic.rx_frames,
        r.nic.rx_dropped,
        r.nic.tx_frames,
        r.nic.tx_errors,
        r.nic.tx_full,
        ethernet::NET_BYTES,
        workload::PlannerT::BYTES,
        stack.size,
        stack.high_water,
    );
    r.error.is_none() && r.end == Some(ethernet::StreamEnd::Completed) && r.program_ended
}
