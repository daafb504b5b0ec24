//! Which step loop the processor runs: the baseline one, or the one compiled for x86-64-v3
//! (AVX2 and FMA), chosen once per process; the batched loop also has a copy compiled for
//! x86-64-v4 (AVX-512), with the bits of the x86-64-v3 one.

use std::borrow::Borrow;

use super::{simulate_loop, Outcome, Scenario, Stepper};
use crate::control::{build, Control, ControlOutput, Measurement};
use crate::error::Result;
use crate::num::{MulAdd, Unfused};

/// The items inside, compiled for x86-64-v3 (AVX2, FMA and the rest of the level), on
/// x86-64 only: the one copy of the level's feature list for `#[target_feature]`. `v3()`
/// detects the same features at run time. Callers check `v3()` before they call an item.
macro_rules! compiled_for_v3 {
    ($($item:item)*) => {
        $(
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx,avx2,bmi1,bmi2,fma,lzcnt,movbe,popcnt,f16c")]
            $item
        )*
    };
}
pub(super) use compiled_for_v3;

/// The items inside, compiled for x86-64-v4 (x86-64-v3 and AVX-512 F, VL, DQ, BW, CD), on
/// x86-64 only; `v4()` detects the same features. What AVX-512 gives the batched loop is
/// eight f64 lanes in one register (`sim::lanes::simulate_batch`), 32 vector registers
/// instead of 16 and comparisons into mask registers (docs/performance.md, "A Zen 5
/// machine with AVX-512"). The operations and their rounding are those of the x86-64-v3
/// code, so the two loops give the same bits (tested).
macro_rules! compiled_for_v4 {
    ($($item:item)*) => {
        // `compiled_for_v3`'s features (its one list) and AVX-512's.
        $crate::sim::cpu::compiled_for_v3! {
            $(
                #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx512cd")]
                $item
            )*
        }
    };
}
pub(super) use compiled_for_v4;

/// Run one closed-loop simulation. `should_stop` is polled every few thousand steps (Ctrl-C).
///
/// On x86-64 processors with AVX2 and FMA (x86-64-v3) the step loop runs as compiled for
/// them, with the hot path's polynomial and dot-product kernels in fused multiply-adds
/// (`num::Fused`); else as compiled for the baseline, unfused. Each loop is deterministic;
/// the two differ by the roundings the fused operations save, which the closed loop carries
/// along: on a 60-s Case 1 the states and inputs agree to 1.2e-11 of their range and the
/// observer's estimate to 4e-10 (tested). `FAHV_CPU=baseline` forces the baseline loop.
pub fn simulate(sc: &Scenario, should_stop: &dyn Fn() -> bool) -> Result<Outcome> {
    sc.steps()?;
    let law = build(&sc.controller, &sc.design, sc.u0[1])?;
    simulate_with(sc, law, should_stop)
}

/// `simulate` with a given controller (a built-in `Law` or a user's `External` law).
pub fn simulate_with<C: Control>(sc: &Scenario, ctrl: C, should_stop: &dyn Fn() -> bool) -> Result<Outcome> {
    #[cfg(target_arch = "x86_64")]
    if v3() {
        // SAFETY: the processor has the features `simulate_v3` is compiled for.
        return unsafe { simulate_v3(sc, ctrl, should_stop) };
    }
    simulate_loop::<Unfused, C>(sc, ctrl, should_stop)
}

/// One step of a step-wise run (`Stepper::advance`) on the loop `simulate` runs, so that
/// stepping to the end gives bitwise the result of `simulate`.
pub fn advance<S: Borrow<Scenario>, C: Control>(st: &mut Stepper<S, C>, u: Option<[f64; 2]>) -> bool {
    #[cfg(target_arch = "x86_64")]
    if v3() {
        // SAFETY: the processor has the features `advance_v3` is compiled for.
        return unsafe { advance_v3(st, u) };
    }
    st.advance::<Unfused>(u, &|| false)
}

/// One sample of a controller outside the loop (a built-in law used as a component), with
/// the kernels the loop uses.
pub fn control_once<C: Control>(c: &mut C, t: f64, m: &Measurement, dt: f64) -> Result<ControlOutput> {
    #[cfg(target_arch = "x86_64")]
    if v3() {
        // SAFETY: the processor has the features `control_v3` is compiled for.
        return unsafe { control_v3(c, t, m, dt) };
    }
    c.control::<Unfused>(t, m, dt)
}

/// The step loop this process runs: "x86-64-v3" or "baseline".
pub fn cpu_path() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    if v3() {
        return "x86-64-v3";
    }
    "baseline"
}

compiled_for_v3! {
    unsafe fn simulate_v3<C: Control>(sc: &Scenario, ctrl: C, should_stop: &dyn Fn() -> bool) -> Result<Outcome> {
        simulate_loop::<crate::num::Fused, C>(sc, ctrl, should_stop)
    }

    unsafe fn advance_v3<S: Borrow<Scenario>, C: Control>(st: &mut Stepper<S, C>, u: Option<[f64; 2]>) -> bool {
        st.advance::<crate::num::Fused>(u, &|| false)
    }

    unsafe fn control_v3<C: Control>(c: &mut C, t: f64, m: &Measurement, dt: f64) -> Result<ControlOutput> {
        c.control::<crate::num::Fused>(t, m, dt)
    }
}

/// A part of the step that the step evaluates several times (the plant's rate, four times
/// per RK4 step), to be taken in a function of its own by [`out_of_line`]: its inputs, and
/// the part itself as `run` (marked `#[inline(always)]`, so that it is compiled into that
/// function with the function's features).
pub(crate) trait OutOfLine {
    type Output;
    fn run<M: MulAdd>(self) -> Self::Output;
}

/// `part.run::<M>()` in one function for all its calls: the single-run loop with one copy
/// of the plant instead of four ran a few per cent faster (docs/performance.md, "Code size
/// and caches"). In the loops of `M = Fused` the function is compiled for x86-64-v3 like
/// the loop around it, so the part keeps the loop's instructions and bits.
#[inline(always)]
pub(crate) fn out_of_line<M: MulAdd, P: OutOfLine>(part: P) -> P::Output {
    #[cfg(target_arch = "x86_64")]
    if M::FUSED && v3() {
        // SAFETY: the processor has the features `out_of_line_v3` is compiled for.
        return unsafe { out_of_line_v3(part) };
    }
    out_of_line_baseline::<M, P>(part)
}

compiled_for_v3! {
    #[inline(never)]
    unsafe fn out_of_line_v3<P: OutOfLine>(part: P) -> P::Output {
        part.run::<crate::num::Fused>()
    }
}

#[inline(never)]
fn out_of_line_baseline<M: MulAdd, P: OutOfLine>(part: P) -> P::Output {
    part.run::<M>()
}

/// The batched loop this process runs (`sim::lanes`): "x86-64-v4", "x86-64-v3" or
/// "baseline"; the first two give the same bits.
pub fn batch_path() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    if v4() {
        return "x86-64-v4";
    }
    cpu_path()
}

/// True when the batched loop runs as compiled for x86-64-v4: the x86-64-v3 loop runs, the
/// processor has AVX-512 F, VL, DQ, BW and CD, and `FAHV_CPU` is not `v3`.
#[cfg(target_arch = "x86_64")]
pub fn v4() -> bool {
    use std::sync::OnceLock;
    static V4: OnceLock<bool> = OnceLock::new();
    *V4.get_or_init(|| {
        // The features `compiled_for_v4` adds to `compiled_for_v3`'s.
        v3() && std::env::var("FAHV_CPU").map_or(true, |v| v != "v3")
            && is_x86_feature_detected!("avx512f")
            && is_x86_feature_detected!("avx512vl")
            && is_x86_feature_detected!("avx512dq")
            && is_x86_feature_detected!("avx512bw")
            && is_x86_feature_detected!("avx512cd")
    })
}

/// True when the x86-64-v3 loop runs: the processor has its features and `FAHV_CPU` is
/// not `baseline`.
#[cfg(target_arch = "x86_64")]
pub fn v3() -> bool {
    use std::sync::OnceLock;
    static V3: OnceLock<bool> = OnceLock::new();
    *V3.get_or_init(|| {
        // The features of `compiled_for_v3`.
        std::env::var("FAHV_CPU").map_or(true, |v| v != "baseline")
            && is_x86_feature_detected!("avx")
            && is_x86_feature_detected!("avx2")
            && is_x86_feature_detected!("bmi1")
            && is_x86_feature_detected!("bmi2")
            && is_x86_feature_detected!("fma")
            && is_x86_feature_detected!("lzcnt")
            && is_x86_feature_detected!("movbe")
            && is_x86_feature_detected!("popcnt")
            && is_x86_feature_detected!("f16c")
    })
}
