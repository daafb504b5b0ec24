//! Closed-loop simulation: fixed-step RK4 for the truth plant, the reference filters and the
//! error integrals; the controller and observer as a sampled law with zero-order hold.
//! Deterministic; no heap allocation inside the step loop (buffers are reserved up front).

use crate::control::{build, ControllerConfig, Measurement};
use crate::error::{check_finite, invalid, Result};
use crate::num::{MulAdd, Unfused};
use crate::plant::{derivatives_with, ix, Coupling, Uncertainty, NU, NX};
use crate::reference::{FilterState, Prefilter};
use crate::vehicle::Vehicle;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimConfig {
    pub dt: f64,
    /// Horizon, s: the run takes the whole steps of dt that fit in it.
    pub duration: f64,
    /// Record every n-th step (the first and last sample are always kept).
    pub record_every: usize,
    /// Start of the window of the `*_after` tracking metrics, s.
    pub tracking_from: f64,
    /// Start of the window of the chattering metrics, s.
    pub chatter_from: f64,
    /// Length of the final window, s.
    pub final_window: f64,
    /// |s| threshold of the settling-time metrics.
    pub settle_eps: f64,
    /// Cut-off of the high-pass filter of the chattering RMS, Hz.
    pub highpass_hz: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            dt: 1e-3,
            duration: 300.0,
            record_every: 10,
            tracking_from: 30.0,
            chatter_from: 50.0,
            final_window: 10.0,
            settle_eps: 1e-3,
            highpass_hz: 1.0,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Truth plant (full model with elastic modes) and the controller's design model.
    pub truth: Vehicle,
    pub design: Vehicle,
    pub uncertainty: Uncertainty,
    pub x0: [f64; NX],
    /// Inputs at t = 0 (the trim inputs); seeds the frozen elevator deflection.
    pub u0: [f64; NU],
    /// Commanded final (V, h): steps applied at t = 0.
    pub command: [f64; 2],
    pub prefilter: Prefilter,
    pub controller: ControllerConfig,
    pub sim: SimConfig,
}

/// Samples of `channels` signals, channel-major in one buffer: each channel's samples are
/// contiguous, so the finished trace is a (channels, samples) array with time on the last
/// axis that the bindings hand to NumPy without a copy.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Channel i's samples start at i * cap.
    data: Vec<f64>,
    channels: usize,
    cap: usize,
    len: usize,
}

impl Trace {
    pub fn with_capacity(channels: usize, cap: usize) -> Self {
        Trace { data: vec![0.0; channels * cap], channels, cap, len: 0 }
    }

    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Samples per channel.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Channel i's samples.
    pub fn channel(&self, i: usize) -> &[f64] {
        &self.data[i * self.cap..i * self.cap + self.len]
    }

    #[inline(always)]
    fn push(&mut self, vals: &[f64]) {
        debug_assert_eq!(vals.len(), self.channels);
        if self.len == self.cap {
            self.regrow(2 * self.cap + 1);
        }
        for (i, v) in vals.iter().enumerate() {
            self.data[i * self.cap + self.len] = *v;
        }
        self.len += 1;
    }

    /// Moves the channels to a new stride `cap` (>= len), in place.
    fn regrow(&mut self, cap: usize) {
        if cap > self.cap {
            self.data.resize(self.channels * cap, 0.0);
            // Move the later channels first: their new places lie above the old ones.
            for i in (0..self.channels).rev() {
                self.data.copy_within(i * self.cap..i * self.cap + self.len, i * cap);
            }
        } else {
            for i in 0..self.channels {
                self.data.copy_within(i * self.cap..i * self.cap + self.len, i * cap);
            }
            self.data.truncate(self.channels * cap);
        }
        self.cap = cap;
    }

    /// The samples as one row-major (channels, len) buffer.
    pub fn into_row_major(mut self) -> Vec<f64> {
        self.regrow(self.len);
        self.data
    }
}

/// Recorded signals, each group a (channels, samples) trace.
#[derive(Clone, Debug, Default)]
pub struct Record {
    pub time: Vec<f64>,
    pub states: Trace,
    pub inputs: Trace,
    pub ref_v: Trace,
    pub ref_h: Trace,
    pub chain_v: Trace,
    pub chain_h: Trace,
    pub d_hat: Trace,
    pub surface: Trace,
}

impl Record {
    fn with_capacity(n: usize) -> Self {
        Record {
            time: Vec::with_capacity(n),
            states: Trace::with_capacity(NX, n),
            inputs: Trace::with_capacity(NU, n),
            ref_v: Trace::with_capacity(5, n),
            ref_h: Trace::with_capacity(5, n),
            chain_v: Trace::with_capacity(3, n),
            chain_h: Trace::with_capacity(4, n),
            d_hat: Trace::with_capacity(2, n),
            surface: Trace::with_capacity(2, n),
        }
    }

    #[inline(always)]
    fn push(&mut self, t: f64, x: &[f64; NX], m: &Measurement, out: &crate::control::ControlOutput) {
        self.time.push(t);
        self.states.push(x);
        self.inputs.push(&out.u);
        self.ref_v.push(&m.ref_v);
        self.ref_h.push(&m.ref_h);
        self.chain_v.push(&out.chain_v);
        self.chain_h.push(&out.chain_h);
        self.d_hat.push(&out.d_hat);
        self.surface.push(&out.surface);
    }
}

/// Streaming metrics, computed at every step (not from the decimated record). A windowed
/// metric is NaN when the run ended before its window began.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Metrics {
    pub max_abs_err_v: f64,
    pub max_abs_err_h: f64,
    pub max_abs_err_v_after: f64,
    pub max_abs_err_h_after: f64,
    pub rms_err_v: f64,
    pub rms_err_h: f64,
    pub final_abs_err_v: f64,
    pub final_abs_err_h: f64,
    /// Total variation per second over [chatter_from, end].
    pub tv_phi_c: f64,
    pub tv_delta_e: f64,
    /// RMS of the high-passed inputs over [chatter_from, end].
    pub hp_rms_phi_c: f64,
    pub hp_rms_delta_e: f64,
    /// Largest per-step change of the inputs over [chatter_from, end].
    pub max_step_phi_c: f64,
    pub max_step_delta_e: f64,
    /// Last time the sliding chain left the settle_eps box.
    pub settle_time_s1: f64,
    pub settle_time_s2: f64,
    pub max_abs_phi_c: f64,
    pub max_abs_delta_e: f64,
    pub max_abs_alpha: f64,
    pub saturation_events: u64,
}

impl Metrics {
    pub const NAMES: [&'static str; 20] = [
        "max_abs_err_V",
        "max_abs_err_h",
        "max_abs_err_V_after",
        "max_abs_err_h_after",
        "rms_err_V",
        "rms_err_h",
        "final_abs_err_V",
        "final_abs_err_h",
        "tv_phi_c",
        "tv_delta_e",
        "hp_rms_phi_c",
        "hp_rms_delta_e",
        "max_step_phi_c",
        "max_step_delta_e",
        "settle_time_s1",
        "settle_time_s2",
        "max_abs_phi_c",
        "max_abs_delta_e",
        "max_abs_alpha",
        "saturation_events",
    ];
    pub fn values(&self) -> [f64; 20] {
        [
            self.max_abs_err_v,
            self.max_abs_err_h,
            self.max_abs_err_v_after,
            self.max_abs_err_h_after,
            self.rms_err_v,
            self.rms_err_h,
            self.final_abs_err_v,
            self.final_abs_err_h,
            self.tv_phi_c,
            self.tv_delta_e,
            self.hp_rms_phi_c,
            self.hp_rms_delta_e,
            self.max_step_phi_c,
            self.max_step_delta_e,
            self.settle_time_s1,
            self.settle_time_s2,
            self.max_abs_phi_c,
            self.max_abs_delta_e,
            self.max_abs_alpha,
            self.saturation_events as f64,
        ]
    }
}

#[derive(Clone, Debug)]
pub struct Outcome {
    pub record: Record,
    pub metrics: Metrics,
    pub success: bool,
    pub message: String,
    /// Time reached (the stop time when the run failed).
    pub t_end: f64,
    pub steps: usize,
    pub interrupted: bool,
}

/// Augmented state of the RK4: plant, V and h filters, error integrals.
const NA: usize = NX + 4 + 4 + 2;

struct Loop<'a> {
    sc: &'a Scenario,
    coupling: Coupling,
}

impl Loop<'_> {
    fn split(a: &[f64; NA]) -> (&[f64; NX], FilterState, FilterState, [f64; 2]) {
        let x: &[f64; NX] = a[..NX].try_into().unwrap();
        let fv = [a[NX], a[NX + 1], a[NX + 2], a[NX + 3]];
        let fh = [a[NX + 4], a[NX + 5], a[NX + 6], a[NX + 7]];
        (x, fv, fh, [a[NX + 8], a[NX + 9]])
    }

    fn measure(&self, a: &[f64; NA]) -> Measurement {
        let (x, fv, fh, int_e) = Self::split(a);
        let p = &self.sc.prefilter;
        Measurement { x: *x, ref_v: p.output(&fv, self.sc.command[0]), ref_h: p.output(&fh, self.sc.command[1]), int_e }
    }

    /// The augmented state's rate at `a`, written into `out`.
    #[inline(always)]
    fn rate<M: MulAdd>(&self, a: &[f64; NA], u: &[f64; NU], out: &mut [f64; NA]) {
        let (x, fv, fh, _) = Self::split(a);
        let sc = self.sc;
        let dx = derivatives_with::<M, f64>(&sc.truth, self.coupling, x, u, &sc.uncertainty);
        let p = &sc.prefilter;
        let (rv, rh) = (p.rate(&fv, sc.command[0]), p.rate(&fh, sc.command[1]));
        out[..NX].copy_from_slice(&dx);
        out[NX..NX + 4].copy_from_slice(&rv);
        out[NX + 4..NX + 8].copy_from_slice(&rh);
        // Error integrals: the reference is the last filter stage's output.
        out[NX + 8] = x[ix::V] - p.value(&fv);
        out[NX + 9] = x[ix::H] - p.value(&fh);
    }

    /// One RK4 step from `a`, written into `next` (the buffers live in the caller's frame:
    /// arrays returned by value were copied at every stage).
    #[inline(always)]
    fn rk4<M: MulAdd>(&self, a: &[f64; NA], u: &[f64; NU], dt: f64, k: &mut [[f64; NA]; 4], next: &mut [f64; NA]) {
        let [k1, k2, k3, k4] = k;
        let fma = M::mul_add;
        // The state a + h k at which the next stage is evaluated.
        let stage = |y: &mut [f64; NA], h: f64, k: &[f64; NA]| {
            for i in 0..NA {
                y[i] = fma(h, k[i], a[i]);
            }
        };
        self.rate::<M>(a, u, k1);
        stage(next, 0.5 * dt, k1);
        self.rate::<M>(next, u, k2);
        stage(next, 0.5 * dt, k2);
        self.rate::<M>(next, u, k3);
        stage(next, dt, k3);
        self.rate::<M>(next, u, k4);
        for i in 0..NA {
            next[i] = fma(dt / 6.0, fma(2.0, k2[i] + k3[i], k1[i]) + k4[i], a[i]);
        }
    }

    /// Whether the state is inside the model's domain (finite, V, h and alpha in range): the
    /// step loop's test, one conjunction; `domain_violation` repeats the bounds only to say
    /// which one failed. (A single check returning the reason, inlined, made Case 1 8-13 %
    /// slower.)
    #[inline(always)]
    fn in_domain(&self, x: &[f64; NX]) -> bool {
        let e = &self.sc.truth.envelope;
        let (v, h, a) = (x[ix::V], x[ix::H], x[ix::ALPHA]);
        x.iter().all(|v| v.is_finite())
            && v > e.v_min
            && v < e.v_max
            && h > e.h_min
            && h < e.h_max
            && a > e.alpha_min
            && a < e.alpha_max
    }

    /// Why the state is outside the model's domain, if it is.
    #[cold]
    fn domain_violation(&self, x: &[f64; NX]) -> Option<String> {
        let e = &self.sc.truth.envelope;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Some(format!("state {} is not finite", crate::plant::STATE_NAMES[i]));
        }
        let (v, h, a) = (x[ix::V], x[ix::H], x[ix::ALPHA]);
        if !(v > e.v_min && v < e.v_max) {
            return Some(format!("V = {v:.3} ft/s left the model's range [{}, {}]", e.v_min, e.v_max));
        }
        if !(h > e.h_min && h < e.h_max) {
            return Some(format!("h = {h:.3} ft left the model's range [{}, {}]", e.h_min, e.h_max));
        }
        if !(a > e.alpha_min && a < e.alpha_max) {
            return Some(format!(
                "alpha = {:.3} deg left the model's range [{:.2}, {:.2}] deg",
                a.to_degrees(),
                e.alpha_min.to_degrees(),
                e.alpha_max.to_degrees()
            ));
        }
        None
    }
}

fn validate(sc: &Scenario) -> Result<usize> {
    let s = &sc.sim;
    if !(s.dt.is_finite() && s.dt > 0.0) {
        return Err(invalid("dt", format!("must be finite and > 0, got {}", s.dt)));
    }
    // RK4 on the fastest plant mode: |lambda dt| must stay well inside the stability region.
    let fastest = sc.truth.omega.iter().chain([&sc.truth.omega_n]).fold(0.0f64, |m, w| m.max(*w));
    if fastest * s.dt > 1.0 {
        return Err(invalid(
            "dt",
            format!(
                "{} s is too large for the fastest plant mode ({fastest} rad/s): need dt <= {:.3e} s",
                s.dt,
                1.0 / fastest
            ),
        ));
    }
    if !(s.duration.is_finite() && s.duration > 0.0) {
        return Err(invalid("duration", format!("must be finite and > 0, got {}", s.duration)));
    }
    // Whole steps that do not run past the duration: a duration that is a multiple of dt up
    // to the division's rounding (0.7 / 0.001 = 699.9999999999999) takes that multiple.
    let q = s.duration / s.dt;
    let steps = if (q - q.round()).abs() <= 1e-9 * q.max(1.0) { q.round() } else { q.floor() };
    if steps > 1e9 {
        return Err(invalid("duration", format!("{steps} steps is more than the 1e9 fahv accepts")));
    }
    if s.record_every == 0 {
        return Err(invalid("record_every", "must be >= 1"));
    }
    check_finite("initial_state", &sc.x0)?;
    check_finite("initial_inputs", &sc.u0)?;
    check_finite("command", &sc.command)?;
    check_finite("uncertainty", &sc.uncertainty.as_array())?;
    if sc.uncertainty.as_array().iter().any(|m| *m <= 0.0) {
        return Err(invalid("uncertainty", "multipliers must be > 0"));
    }
    let p = &sc.prefilter;
    if !(p.omega > 0.0 && p.zeta > 0.0 && p.omega.is_finite() && p.zeta.is_finite()) {
        return Err(invalid("prefilter", "omega and zeta must be finite and > 0"));
    }
    Ok(steps as usize)
}

/// Run one closed-loop simulation. `should_stop` is polled every few thousand steps (Ctrl-C).
///
/// On x86-64 processors with AVX2 and FMA (x86-64-v3) the step loop runs as compiled for
/// them, with the hot path's polynomial and dot-product kernels in fused multiply-adds
/// (`num::Fused`); else as compiled for the baseline, unfused. Each loop is deterministic;
/// the two differ by the roundings the fused operations save, which the closed loop carries
/// along: on a 60-s Case 1 the states and inputs agree to 1.2e-11 of their range and the
/// observer's estimate to 4e-10 (tested). `FAHV_CPU=baseline` forces the baseline loop.
pub fn simulate(sc: &Scenario, should_stop: &dyn Fn() -> bool) -> Result<Outcome> {
    #[cfg(target_arch = "x86_64")]
    if cpu::v3() {
        // SAFETY: the processor has the features `simulate_v3` is compiled for.
        return unsafe { simulate_v3(sc, should_stop) };
    }
    simulate_loop::<Unfused>(sc, should_stop)
}

/// The step loop this process runs: "x86-64-v3" or "baseline".
pub fn cpu_path() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    if cpu::v3() {
        return "x86-64-v3";
    }
    "baseline"
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,avx2,bmi1,bmi2,fma,lzcnt,movbe,popcnt,f16c")]
unsafe fn simulate_v3(sc: &Scenario, should_stop: &dyn Fn() -> bool) -> Result<Outcome> {
    simulate_loop::<crate::num::Fused>(sc, should_stop)
}

/// Which code the processor runs.
#[cfg(target_arch = "x86_64")]
pub mod cpu {
    use std::sync::OnceLock;

    /// True when the x86-64-v3 loop runs: the processor has its features and `FAHV_CPU` is
    /// not `baseline`.
    pub fn v3() -> bool {
        static V3: OnceLock<bool> = OnceLock::new();
        *V3.get_or_init(|| {
            // The features `simulate_v3` is compiled for.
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
}

#[inline(always)]
fn simulate_loop<M: MulAdd>(sc: &Scenario, should_stop: &dyn Fn() -> bool) -> Result<Outcome> {
    let steps = validate(sc)?;
    let cfg = &sc.sim;
    let dt = cfg.dt;
    let mut ctrl = build(&sc.controller, &sc.design, sc.u0[1])?;
    let lp = Loop { sc, coupling: Coupling::of(&sc.truth) };

    let mut a = [0.0; NA];
    a[..NX].copy_from_slice(&sc.x0);
    a[NX..NX + 4].copy_from_slice(&sc.prefilter.rest(sc.x0[ix::V]));
    a[NX + 4..NX + 8].copy_from_slice(&sc.prefilter.rest(sc.x0[ix::H]));

    // Exactly the samples of a complete run: every record_every-th step and the last.
    let mut rec = Record::with_capacity(steps / cfg.record_every + 1 + usize::from(steps % cfg.record_every != 0));
    // Windowed metrics stay NaN when the run never reaches their window.
    let mut mt = Metrics {
        max_abs_err_v_after: f64::NAN,
        max_abs_err_h_after: f64::NAN,
        final_abs_err_v: f64::NAN,
        final_abs_err_h: f64::NAN,
        tv_phi_c: f64::NAN,
        tv_delta_e: f64::NAN,
        hp_rms_phi_c: f64::NAN,
        hp_rms_delta_e: f64::NAN,
        max_step_phi_c: f64::NAN,
        max_step_delta_e: f64::NAN,
        ..Metrics::default()
    };
    let (mut sum_ev, mut sum_eh, mut n_err) = (0.0, 0.0, 0usize);
    let (mut hp_sum, mut n_hp) = ([0.0; 2], 0usize);
    let mut hp = [0.0; 2];
    let rc = 1.0 / (2.0 * std::f64::consts::PI * cfg.highpass_hz);
    let hp_a = rc / (rc + dt);
    let mut u_prev: Option<[f64; 2]> = None;
    let mut tv = [0.0; 2];
    let mut t_tv0 = f64::NAN;
    let t_final0 = sc.sim.duration - cfg.final_window;
    let (mut success, mut message, mut interrupted) = (true, String::from("completed"), false);
    if let Some(why) = lp.domain_violation(&sc.x0) {
        // Nothing to integrate: keep the initial sample so the result is not empty.
        let m = lp.measure(&a);
        rec.push(0.0, &sc.x0, &m, &crate::control::ControlOutput { u: sc.u0, ..Default::default() });
        let message = format!("started outside the model's domain at t = 0 s: {why}");
        return Ok(Outcome {
            record: rec,
            metrics: mt,
            success: false,
            message,
            t_end: 0.0,
            steps: 0,
            interrupted: false,
        });
    }
    let (mut k_buf, mut next) = ([[0.0; NA]; 4], [0.0; NA]);
    let mut k = 0usize;
    loop {
        let t = k as f64 * dt;
        let m = lp.measure(&a);
        let out = ctrl.update::<M>(&m, dt);
        let out = match out {
            Ok(o) => o,
            Err(e) => {
                success = false;
                message = format!("controller failed at t = {t} s: {e}");
                break;
            }
        };
        let x: [f64; NX] = a[..NX].try_into().unwrap();
        // Metrics at every sample.
        let (ev, eh) = ((x[ix::V] - m.ref_v[0]).abs(), (x[ix::H] - m.ref_h[0]).abs());
        mt.max_abs_err_v = mt.max_abs_err_v.max(ev);
        mt.max_abs_err_h = mt.max_abs_err_h.max(eh);
        if t >= cfg.tracking_from {
            mt.max_abs_err_v_after = mt.max_abs_err_v_after.max(ev);
            mt.max_abs_err_h_after = mt.max_abs_err_h_after.max(eh);
        }
        if t >= t_final0 {
            mt.final_abs_err_v = mt.final_abs_err_v.max(ev);
            mt.final_abs_err_h = mt.final_abs_err_h.max(eh);
        }
        sum_ev += ev * ev;
        sum_eh += eh * eh;
        n_err += 1;
        if out.chain_v.iter().any(|z| z.abs() > cfg.settle_eps) {
            mt.settle_time_s1 = t;
        }
        if out.chain_h.iter().any(|z| z.abs() > cfg.settle_eps) {
            mt.settle_time_s2 = t;
        }
        mt.max_abs_phi_c = mt.max_abs_phi_c.max(out.u[0].abs());
        mt.max_abs_delta_e = mt.max_abs_delta_e.max(out.u[1].abs());
        mt.max_abs_alpha = mt.max_abs_alpha.max(x[ix::ALPHA].abs());
        mt.saturation_events += out.saturated as u64;
        if let Some(up) = u_prev {
            for i in 0..2 {
                let du = out.u[i] - up[i];
                hp[i] = hp_a * (hp[i] + du);
                if t >= cfg.chatter_from {
                    tv[i] += du.abs();
                    hp_sum[i] += hp[i] * hp[i];
                    let step = [&mut mt.max_step_phi_c, &mut mt.max_step_delta_e];
                    *step[i] = step[i].max(du.abs());
                }
            }
            if t >= cfg.chatter_from {
                n_hp += 1;
                if t_tv0.is_nan() {
                    t_tv0 = t - dt;
                }
            }
        }
        u_prev = Some(out.u);
        if k % cfg.record_every == 0 || k == steps {
            rec.push(t, &x, &m, &out);
        }
        if k == steps {
            break;
        }
        if k % 4096 == 0 && should_stop() {
            success = false;
            interrupted = true;
            message = format!("interrupted at t = {t} s");
            break;
        }
        lp.rk4::<M>(&a, &out.u, dt, &mut k_buf, &mut next);
        let xn: &[f64; NX] = next[..NX].try_into().unwrap();
        if let Some(why) = if lp.in_domain(xn) { None } else { lp.domain_violation(xn) } {
            success = false;
            message = format!("left the model's domain at t = {:.3} s: {why}", t + dt);
            // Keep the last good sample in the record.
            if rec.time.last() != Some(&t) {
                rec.push(t, &x, &m, &out);
            }
            break;
        }
        a = next;
        k += 1;
    }
    mt.rms_err_v = (sum_ev / n_err.max(1) as f64).sqrt();
    mt.rms_err_h = (sum_eh / n_err.max(1) as f64).sqrt();
    let t = k as f64 * dt;
    let span = t - t_tv0;
    if span > 0.0 {
        mt.tv_phi_c = tv[0] / span;
        mt.tv_delta_e = tv[1] / span;
    }
    if n_hp > 0 {
        mt.hp_rms_phi_c = (hp_sum[0] / n_hp as f64).sqrt();
        mt.hp_rms_delta_e = (hp_sum[1] / n_hp as f64).sqrt();
    }
    Ok(Outcome { record: rec, metrics: mt, success, message, t_end: t, steps: k, interrupted })
}

/// Run many scenarios on `workers` threads; results come back in input order, each one
/// identical to a serial run.
pub fn simulate_many(
    scenarios: &[Scenario],
    workers: usize,
    should_stop: &(dyn Fn() -> bool + Sync),
) -> Vec<Result<Outcome>> {
    use rayon::prelude::*;
    let run = || scenarios.par_iter().map(|s| simulate(s, should_stop)).collect();
    // More threads than runs (or than any machine has cores) only costs memory and time.
    let threads = workers.clamp(1, scenarios.len().clamp(1, 512));
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(run),
        Err(_) => scenarios.iter().map(|s| simulate(s, should_stop)).collect(),
    }
}

impl Scenario {
    /// Start in level-flight trim of the nominal truth plant at (V, h) and command steps
    /// (dV, dh); the paper's Case 1 is `from_trim(v, 7710, 85000, 100, 2000)`.
    pub fn from_trim(truth: Vehicle, v: f64, h: f64, dv: f64, dh: f64) -> Result<Scenario> {
        let t = crate::trim::trim(&truth, v, h, &Uncertainty::default())?;
        Ok(Scenario {
            design: truth.clone(),
            truth,
            uncertainty: Uncertainty::default(),
            x0: t.state,
            u0: t.inputs,
            command: [v + dv, h + dh],
            prefilter: Prefilter::default(),
            controller: ControllerConfig::default(),
            sim: SimConfig::default(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::Trace;

    /// Channels stay contiguous through growth past the capacity, and the finished trace is
    /// the row-major (channels, samples) array, also when fewer samples than the capacity came.
    #[test]
    fn trace_is_channel_major_through_growth_and_short_runs() {
        for (cap, n) in [(0, 5), (3, 3), (3, 10), (8, 2)] {
            let mut t = Trace::with_capacity(3, cap);
            for k in 0..n {
                let k = k as f64;
                t.push(&[k, 10.0 + k, 100.0 + k]);
            }
            let want: Vec<f64> = (0..3).flat_map(|c| (0..n).map(move |k| [0.0, 10.0, 100.0][c] + k as f64)).collect();
            assert_eq!((t.channels(), t.len()), (3, n));
            assert_eq!(t.channel(1), &want[n..2 * n]);
            assert_eq!(t.into_row_major(), want, "cap {cap}, {n} samples");
        }
    }
}
