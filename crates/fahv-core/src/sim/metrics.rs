//! The run's metrics, computed at every step of the loop (not from the decimated record).

use super::SimConfig;
use crate::control::{ControlOutput, Measurement};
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
