//! The run's metrics, computed at every step of the loop (not from the decimated record).

use super::SimConfig;
use crate::control::{ControlOutput, Measurement};
use crate::num::lanes::{F64xN, Mask};
use crate::plant::{ix, NX};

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
    /// Last time the sliding chain was outside the settle_eps box; NaN when it was still
    /// outside at the last sample (never settled).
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

/// The running sums behind the metrics, updated at every sample of the step loop.
#[derive(Clone)]
pub(super) struct MetricsAccumulator {
    mt: Metrics,
    cfg: SimConfig,
    dt: f64,
    t_final0: f64,
    sum_ev: f64,
    sum_eh: f64,
    n_err: usize,
    hp_sum: [f64; 2],
    n_hp: usize,
    hp: [f64; 2],
    hp_a: f64,
    u_prev: Option<[f64; 2]>,
    tv: [f64; 2],
    t_tv0: f64,
    /// Whether each chain was outside the settle box at the last sample.
    unsettled: [bool; 2],
}

impl MetricsAccumulator {
    pub(super) fn new(cfg: &SimConfig, duration: f64) -> Self {
        // Windowed metrics stay NaN when the run never reaches their window.
        let mt = Metrics {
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
        let rc = 1.0 / (2.0 * std::f64::consts::PI * cfg.highpass_hz);
        MetricsAccumulator {
            mt,
            cfg: *cfg,
            dt: cfg.dt,
            t_final0: duration - cfg.final_window,
            sum_ev: 0.0,
            sum_eh: 0.0,
            n_err: 0,
            hp_sum: [0.0; 2],
            n_hp: 0,
            hp: [0.0; 2],
            hp_a: rc / (rc + cfg.dt),
            u_prev: None,
            tv: [0.0; 2],
            t_tv0: f64::NAN,
            unsettled: [false; 2],
        }
    }

    /// The metrics of a run that never stepped.
    pub(super) fn initial(&self) -> Metrics {
        self.mt
    }

    /// One sample: the state, the reference values and what the controller produced.
    #[inline(always)]
    pub(super) fn observe(&mut self, t: f64, x: &[f64; NX], m: &Measurement, out: &ControlOutput) {
        let (cfg, mt) = (&self.cfg, &mut self.mt);
        let (ev, eh) = ((x[ix::V] - m.ref_v[0]).abs(), (x[ix::H] - m.ref_h[0]).abs());
        mt.max_abs_err_v = mt.max_abs_err_v.max(ev);
        mt.max_abs_err_h = mt.max_abs_err_h.max(eh);
        if t >= cfg.tracking_from {
            mt.max_abs_err_v_after = mt.max_abs_err_v_after.max(ev);
            mt.max_abs_err_h_after = mt.max_abs_err_h_after.max(eh);
        }
        if t >= self.t_final0 {
            mt.final_abs_err_v = mt.final_abs_err_v.max(ev);
            mt.final_abs_err_h = mt.final_abs_err_h.max(eh);
        }
        self.sum_ev += ev * ev;
        self.sum_eh += eh * eh;
        self.n_err += 1;
        self.unsettled = [
            out.chain_v.iter().any(|z| z.abs() > cfg.settle_eps),
            out.chain_h.iter().any(|z| z.abs() > cfg.settle_eps),
        ];
        if self.unsettled[0] {
            mt.settle_time_s1 = t;
        }
        if self.unsettled[1] {
            mt.settle_time_s2 = t;
        }
        mt.max_abs_phi_c = mt.max_abs_phi_c.max(out.u[0].abs());
        mt.max_abs_delta_e = mt.max_abs_delta_e.max(out.u[1].abs());
        mt.max_abs_alpha = mt.max_abs_alpha.max(x[ix::ALPHA].abs());
        mt.saturation_events += out.saturated as u64;
        self.observe_inputs(t, &out.u);
    }

    /// Chattering metrics: total variation, high-passed RMS and largest step of the inputs.
    #[inline(always)]
    fn observe_inputs(&mut self, t: f64, u: &[f64; 2]) {
        let (cfg, mt) = (&self.cfg, &mut self.mt);
        if let Some(up) = self.u_prev {
            for i in 0..2 {
                let du = u[i] - up[i];
                self.hp[i] = self.hp_a * (self.hp[i] + du);
                if t >= cfg.chatter_from {
                    self.tv[i] += du.abs();
                    self.hp_sum[i] += self.hp[i] * self.hp[i];
                    let step = [&mut mt.max_step_phi_c, &mut mt.max_step_delta_e];
                    *step[i] = step[i].max(du.abs());
                }
            }
            if t >= cfg.chatter_from {
                self.n_hp += 1;
                if self.t_tv0.is_nan() {
                    self.t_tv0 = t - self.dt;
                }
            }
        }
        self.u_prev = Some(*u);
    }

    /// The metrics of a run that ended at time `t`.
    pub(super) fn finish(self, t: f64) -> Metrics {
        let mut mt = self.mt;
        mt.rms_err_v = (self.sum_ev / self.n_err.max(1) as f64).sqrt();
        mt.rms_err_h = (self.sum_eh / self.n_err.max(1) as f64).sqrt();
        let span = t - self.t_tv0;
        if span > 0.0 {
            mt.tv_phi_c = self.tv[0] / span;
            mt.tv_delta_e = self.tv[1] / span;
        }
        // A chain still outside its box at the end never settled.
        if self.unsettled[0] {
            mt.settle_time_s1 = f64::NAN;
        }
        if self.unsettled[1] {
            mt.settle_time_s2 = f64::NAN;
        }
        if self.n_hp > 0 {
            mt.hp_rms_phi_c = (self.hp_sum[0] / self.n_hp as f64).sqrt();
            mt.hp_rms_delta_e = (self.hp_sum[1] / self.n_hp as f64).sqrt();
        }
        mt
    }
}

/// The outputs of one sample of `W` lanes, as [`MetricsAccumulator::observe`] takes them
/// with the plant's state: the references V_d and h_d, and the outputs' inputs, chains and
/// saturation.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct LaneSample<const W: usize> {
    pub refs: [F64xN<W>; 2],
    pub u: [F64xN<W>; 2],
    pub chain_v: [F64xN<W>; 3],
    pub chain_h: [F64xN<W>; 4],
    pub saturated: Mask<W>,
}

impl<const W: usize> LaneSample<W> {
    /// Lane `i` from its run's output.
    #[inline(always)]
    pub(super) fn set_lane(&mut self, i: usize, o: &ControlOutput) {
        for k in 0..2 {
            self.u[k].0[i] = o.u[k];
        }
        for k in 0..3 {
            self.chain_v[k].0[i] = o.chain_v[k];
        }
        for k in 0..4 {
            self.chain_h[k].0[i] = o.chain_h[k];
        }
        self.saturated.set_lane(i, o.saturated);
    }
}

/// [`MetricsAccumulator`] of the `W` lanes of a batch (the runs share their `SimConfig`):
/// each lane's extremes, sums and counts have the bits of that run's own accumulator fed
/// the same samples, and go back to it at the end ([`MetricsLanes::hand_to_run`]). The counts
/// are exact integers in f64.
#[derive(Clone)]
pub(super) struct MetricsLanes<const W: usize> {
    cfg: SimConfig,
    dt: f64,
    t_final0: f64,
    hp_a: f64,
    max_err: [F64xN<W>; 2],
    max_err_after: [F64xN<W>; 2],
    final_err: [F64xN<W>; 2],
    sum_sq: [F64xN<W>; 2],
    n_err: F64xN<W>,
    settle: [F64xN<W>; 2],
    unsettled: [Mask<W>; 2],
    max_abs_u: [F64xN<W>; 2],
    max_abs_alpha: F64xN<W>,
    saturation_events: F64xN<W>,
    has_prev: Mask<W>,
    u_prev: [F64xN<W>; 2],
    hp: [F64xN<W>; 2],
    hp_sum: [F64xN<W>; 2],
    tv: [F64xN<W>; 2],
    max_step: [F64xN<W>; 2],
    n_hp: F64xN<W>,
    t_tv0: F64xN<W>,
}

#[allow(clippy::needless_range_loop)] // k is the channel: it indexes every per-channel array
impl<const W: usize> MetricsLanes<W> {
    /// The lanes of the runs' (equal) accumulator before any sample.
    pub(super) fn new(acc: &MetricsAccumulator) -> Self {
        let (mt, s) = (&acc.mt, F64xN::splat);
        MetricsLanes {
            cfg: acc.cfg,
            dt: acc.dt,
            t_final0: acc.t_final0,
            hp_a: acc.hp_a,
            max_err: [s(mt.max_abs_err_v), s(mt.max_abs_err_h)],
            max_err_after: [s(mt.max_abs_err_v_after), s(mt.max_abs_err_h_after)],
            final_err: [s(mt.final_abs_err_v), s(mt.final_abs_err_h)],
            sum_sq: [s(acc.sum_ev), s(acc.sum_eh)],
            n_err: s(acc.n_err as f64),
            settle: [s(mt.settle_time_s1), s(mt.settle_time_s2)],
            unsettled: acc.unsettled.map(Mask::splat),
            max_abs_u: [s(mt.max_abs_phi_c), s(mt.max_abs_delta_e)],
            max_abs_alpha: s(mt.max_abs_alpha),
            saturation_events: s(mt.saturation_events as f64),
            has_prev: Mask::splat(acc.u_prev.is_some()),
            u_prev: acc.u_prev.unwrap_or_default().map(s),
            hp: acc.hp.map(s),
            hp_sum: acc.hp_sum.map(s),
            tv: acc.tv.map(s),
            max_step: [s(mt.max_step_phi_c), s(mt.max_step_delta_e)],
            n_hp: s(acc.n_hp as f64),
            t_tv0: s(acc.t_tv0),
        }
    }

    /// [`MetricsAccumulator::observe`] in the lanes `on` (the others keep their values).
    #[inline(always)]
    pub(super) fn observe(&mut self, t: f64, on: Mask<W>, x: &[F64xN<W>], p: &LaneSample<W>) {
        let cfg = self.cfg;
        let e = [(x[ix::V] - p.refs[0]).abs(), (x[ix::H] - p.refs[1]).abs()];
        let one = F64xN::splat(1.0);
        for k in 0..2 {
            self.max_err[k] = self.max_err[k].select(on, self.max_err[k].max(e[k]));
            if t >= cfg.tracking_from {
                self.max_err_after[k] = self.max_err_after[k].select(on, self.max_err_after[k].max(e[k]));
            }
            if t >= self.t_final0 {
                self.final_err[k] = self.final_err[k].select(on, self.final_err[k].max(e[k]));
            }
            self.sum_sq[k] = self.sum_sq[k].select(on, self.sum_sq[k] + e[k] * e[k]);
            self.max_abs_u[k] = self.max_abs_u[k].select(on, self.max_abs_u[k].max(p.u[k].abs()));
        }
        self.n_err = self.n_err.select(on, self.n_err + one);
        let outside = |z: &[F64xN<W>]| {
            let eps = cfg.settle_eps;
            z.iter().fold(Mask::splat(false), |m, z| m.or(z.abs().test(|v| v > eps)))
        };
        let unsettled = [outside(&p.chain_v), outside(&p.chain_h)];
        for k in 0..2 {
            self.unsettled[k] = unsettled[k].and(on).or(self.unsettled[k].and(!on));
            self.settle[k] = self.settle[k].select(on.and(unsettled[k]), F64xN::splat(t));
        }
        self.max_abs_alpha = self.max_abs_alpha.select(on, self.max_abs_alpha.max(x[ix::ALPHA].abs()));
        self.saturation_events = self.saturation_events.select(on.and(p.saturated), self.saturation_events + one);
        self.observe_inputs(t, on, &p.u);
    }

    /// `MetricsAccumulator::observe_inputs` in the lanes `on`.
    #[inline(always)]
    fn observe_inputs(&mut self, t: f64, on: Mask<W>, u: &[F64xN<W>; 2]) {
        let (on_prev, chatter) = (on.and(self.has_prev), t >= self.cfg.chatter_from);
        for k in 0..2 {
            let du = u[k] - self.u_prev[k];
            self.hp[k] = self.hp[k].select(on_prev, F64xN::splat(self.hp_a) * (self.hp[k] + du));
            if chatter {
                self.tv[k] = self.tv[k].select(on_prev, self.tv[k] + du.abs());
                self.hp_sum[k] = self.hp_sum[k].select(on_prev, self.hp_sum[k] + self.hp[k] * self.hp[k]);
                self.max_step[k] = self.max_step[k].select(on_prev, self.max_step[k].max(du.abs()));
            }
        }
        if chatter {
            self.n_hp = self.n_hp.select(on_prev, self.n_hp + F64xN::splat(1.0));
            let first = on_prev.and(self.t_tv0.test(f64::is_nan));
            self.t_tv0 = self.t_tv0.select(first, F64xN::splat(t - self.dt));
        }
        for k in 0..2 {
            self.u_prev[k] = self.u_prev[k].select(on, u[k]);
        }
        self.has_prev = self.has_prev.or(on);
    }

    /// Lane `i`'s sums and extremes into its run's accumulator `acc`.
    pub(super) fn hand_to_run(&self, i: usize, acc: &mut MetricsAccumulator) {
        let (l, mt) = (|v: &F64xN<W>| v.0[i], &mut acc.mt);
        [mt.max_abs_err_v, mt.max_abs_err_h] = self.max_err.each_ref().map(l);
        [mt.max_abs_err_v_after, mt.max_abs_err_h_after] = self.max_err_after.each_ref().map(l);
        [mt.final_abs_err_v, mt.final_abs_err_h] = self.final_err.each_ref().map(l);
        [mt.settle_time_s1, mt.settle_time_s2] = self.settle.each_ref().map(l);
        [mt.max_abs_phi_c, mt.max_abs_delta_e] = self.max_abs_u.each_ref().map(l);
        [mt.max_step_phi_c, mt.max_step_delta_e] = self.max_step.each_ref().map(l);
        mt.max_abs_alpha = l(&self.max_abs_alpha);
        mt.saturation_events = l(&self.saturation_events) as u64;
        [acc.sum_ev, acc.sum_eh] = self.sum_sq.each_ref().map(l);
        acc.n_err = l(&self.n_err) as usize;
        acc.unsettled = self.unsettled.map(|m| m.lane(i));
        acc.u_prev = self.has_prev.lane(i).then(|| self.u_prev.each_ref().map(l));
        acc.hp = self.hp.each_ref().map(l);
        acc.hp_sum = self.hp_sum.each_ref().map(l);
        acc.tv = self.tv.each_ref().map(l);
        acc.n_hp = l(&self.n_hp) as usize;
        acc.t_tv0 = l(&self.t_tv0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Four (and eight) lanes observed on and off, with errors, inputs and chains that cross
    /// every window and threshold, end with the bits of accumulators fed only their lanes'
    /// observed samples.
    #[test]
    fn lanes_have_the_bits_of_each_run_alone() {
        lanes_alone::<4>();
        lanes_alone::<8>();
    }

    #[allow(clippy::needless_range_loop)] // i is the lane, j the state: they index arrays
    fn lanes_alone<const W: usize>() {
        let cfg = SimConfig {
            dt: 0.01,
            duration: 10.0,
            tracking_from: 4.0,
            chatter_from: 2.5,
            final_window: 1.0,
            settle_eps: 0.05,
            ..SimConfig::default()
        };
        let mut alone: [MetricsAccumulator; W] = std::array::from_fn(|_| MetricsAccumulator::new(&cfg, 10.0));
        let mut packed = MetricsLanes::<W>::new(&alone[0]);
        let mut unif = crate::test_rng::uniform_pm1(0x3c6e_f372_fe94_f82b);
        for n in 0..1000 {
            let t = n as f64 * cfg.dt;
            let mut x = [F64xN::splat(0.0); NX];
            let mut p = LaneSample::<W>::default();
            let mut outs = [ControlOutput::default(); W];
            let mut ms = [Measurement::default(); W];
            for i in 0..W {
                let scale = (-(t + i as f64) / 3.0).exp();
                for j in 0..NX {
                    x[j].0[i] = 100.0 * unif() * scale;
                }
                let o = &mut outs[i];
                o.u = [0.2 * unif(), 0.01 * unif() * scale];
                o.chain_v = std::array::from_fn(|_| 0.1 * unif() * scale);
                o.chain_h = std::array::from_fn(|_| unif() * scale);
                o.saturated = unif() > 0.7;
                p.set_lane(i, o);
                ms[i].ref_v[0] = x[ix::V].0[i] + 10.0 * unif() * scale;
                ms[i].ref_h[0] = x[ix::H].0[i] + 30.0 * unif() * scale;
                p.refs[0].0[i] = ms[i].ref_v[0];
                p.refs[1].0[i] = ms[i].ref_h[0];
                for j in 0..NX {
                    ms[i].x[j] = x[j].0[i];
                }
            }
            // Lane 3 stops for good at n = 150, unsettled; lanes 1 and 2 skip samples now and then.
            let on = Mask::<W>::from_fn(|i| match i {
                1 => n % 7 != 3,
                2 => !(300..320).contains(&n),
                3 => n < 150,
                _ => true,
            });
            packed.observe(t, on, &x, &p);
            for i in (0..W).filter(|i| on.lane(*i)) {
                alone[i].observe(t, &ms[i].x, &ms[i], &outs[i]);
            }
        }
        for (i, acc) in alone.iter().enumerate() {
            let mut from_lanes = MetricsAccumulator::new(&cfg, 10.0);
            packed.hand_to_run(i, &mut from_lanes);
            let (want, got) = (acc.clone().finish(10.0), from_lanes.finish(10.0));
            let bits = |m: &Metrics| m.values().map(f64::to_bits);
            assert_eq!(bits(&got), bits(&want), "lane {i}: {got:?} vs {want:?}");
            let windows = [want.max_abs_err_v_after, want.final_abs_err_h, want.hp_rms_phi_c, want.settle_time_s2];
            // Lane 3 stopped before the final window.
            let reached = windows.iter().all(|v| v.is_finite() && *v > 0.0) == (i != 3);
            assert!(want.saturation_events > 20 && reached, "lane {i}: {want:?}");
        }
    }
}
