//! Commands, disturbances, the elevator actuator and the sensor model in the closed loop,
//! each against a reference that does not use it: the paper's step, hand-derived rates, the
//! recorded true states, the exact solution of a linear actuator.

use fahv_core::control::{External, Measurement};
use fahv_core::exogenous::{ActuatorSpec, Profile, ReferenceSpec};
use fahv_core::plant::{derivatives, derivatives_disturbed, ix, Coupling, Uncertainty, NX};
use fahv_core::sim::{simulate, simulate_with, Outcome, Scenario};
use fahv_core::Vehicle;

fn case1(duration: f64) -> Scenario {
    let mut sc = Scenario::from_trim(Vehicle::parker2007(), 7710.0, 85000.0, 100.0, 2000.0).unwrap();
    sc.sim.duration = duration;
    sc.sim.record_every = 1;
    sc
}

fn max_diff(a: &Outcome, b: &Outcome, channel: usize) -> f64 {
    let (x, y) = (a.record.states.channel(channel), b.record.states.channel(channel));
    x.iter().zip(y).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max)
}

/// A one-knot table at the step's value is the paper's step, bitwise (the ramp's slope is 0).
#[test]
fn a_constant_table_is_the_step() {
    let sc = case1(2.0);
    let want = simulate(&sc, &|| false).unwrap();
    let mut tab = sc.clone();
    let table = ReferenceSpec::Table { timepts: vec![0.0], v: vec![sc.command[0]], h: vec![sc.command[1]] };
    tab.exogenous.reference = table;
    let got = simulate(&tab, &|| false).unwrap();
    assert_eq!(got.record.states.channel(ix::H), want.record.states.channel(ix::H));
    assert_eq!(got.record.ref_h.channel(3), want.record.ref_h.channel(3));
}

/// A ramp command through the second-order prefilter: the reference's third derivative is
/// w^2 (r' - y') - 2 zeta w y'' (hand-derived), which a step would miss by w^2 r'.
#[test]
fn a_ramp_command_drives_the_reference_derivatives() {
    let mut sc = case1(20.0);
    let (h0, slope) = (sc.x0[ix::H], 10.0);
    let table =
        ReferenceSpec::Table { timepts: vec![0.0, 100.0], v: vec![sc.x0[ix::V]; 2], h: vec![h0, h0 + 100.0 * slope] };
    sc.exogenous.reference = table;
    let o = simulate(&sc, &|| false).unwrap();
    assert!(o.success, "{}", o.message);
    let (p, k) = (&sc.prefilter, o.record.time.len() - 1);
    let (w2, c) = (p.omega * p.omega, 2.0 * p.zeta * p.omega);
    let y: Vec<f64> = (0..5).map(|i| o.record.ref_h.channel(i)[k]).collect();
    let want3 = w2 * (slope - y[1]) - c * y[2];
    assert!((y[3] - want3).abs() <= 1e-12 * want3.abs().max(1.0), "{} vs {want3}", y[3]);
    // The filter's rate under a ramp is the ramp's slope times its step response,
    // 1 - e^(-zeta w t) (cos(wd t) + zeta / sqrt(1 - zeta^2) sin(wd t)) (hand-derived).
    let (z, w, t) = (p.zeta, p.omega, o.record.time[k]);
    let wd = w * (1.0 - z * z).sqrt();
    let step = 1.0 - (-z * w * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin());
    assert!((y[1] - slope * step).abs() < 1e-6, "h_d' = {} vs {}", y[1], slope * step);
}

/// The reference given as samples (the step's own recorded reference with its derivatives)
/// reproduces the step's run: only the error integrals' mid-step references differ, by the
/// Taylor polynomial's O(dt^5).
#[test]
fn sampled_references_reproduce_the_filtered_step() {
    let sc = case1(5.0);
    let want = simulate(&sc, &|| false).unwrap();
    let r = &want.record;
    let pack = |tr: &fahv_core::sim::Trace| -> Vec<f64> {
        (0..r.time.len()).flat_map(|k| (0..5).map(move |i| tr.channel(i)[k])).collect()
    };
    let mut s2 = sc.clone();
    s2.exogenous.reference = ReferenceSpec::Samples { dt: sc.sim.dt, v: pack(&r.ref_v), h: pack(&r.ref_h) };
    let got = simulate(&s2, &|| false).unwrap();
    assert_eq!(got.record.ref_h.channel(4), r.ref_h.channel(4), "the samples are the references at the samples");
    let (dv, dh) = (max_diff(&got, &want, ix::V), max_diff(&got, &want, ix::H));
    assert!(dv < 1e-7 && dh < 1e-6, "V differs by {dv:e} ft/s, h by {dh:e} ft");
}

/// The disturbed rates: zero inputs give the plant's rates bitwise; d_V, d_gamma, d_Q add to
/// V', gamma' (and subtract from alpha'), Q'; a gust is the plant at alpha + atan(w/V) in
/// its forces (checked on lift through gamma', which depends on alpha only through them).
#[test]
fn disturbed_rates_by_hand() {
    let v = Vehicle::parker2007();
    let (c, unc) = (Coupling::of(&v), Uncertainty::default());
    let t = fahv_core::trim::trim(&v, 7710.0, 85000.0, &unc).unwrap();
    let (x, u) = (t.state, t.inputs);
    let base = derivatives(&v, &x, &u, &unc);
    let d0 = derivatives_disturbed::<fahv_core::num::Unfused>(&v, c, &x, &u, &unc, &[0.0; 4]);
    assert_eq!(d0, base);
    let d = derivatives_disturbed::<fahv_core::num::Unfused>(&v, c, &x, &u, &unc, &[0.5, 1e-3, -2e-3, 0.0]);
    let diff: Vec<f64> = (0..NX).map(|i| d[i] - base[i]).collect();
    assert!((diff[ix::V] - 0.5).abs() < 1e-12 && (diff[ix::GAMMA] - 1e-3).abs() < 1e-15);
    assert!((diff[ix::ALPHA] + 1e-3).abs() < 1e-15 && (diff[ix::Q] + 2e-3).abs() < 1e-15);
    assert!(diff[ix::H] == 0.0 && diff[ix::ETA_DOT[0]] == 0.0);
    let w = 20.0;
    let g = derivatives_disturbed::<fahv_core::num::Unfused>(&v, c, &x, &u, &unc, &[0.0, 0.0, 0.0, w]);
    let mut xa = x;
    xa[ix::ALPHA] += (w / x[ix::V]).atan();
    let at_alpha = derivatives(&v, &xa, &u, &unc);
    // gamma' = (L + T sin alpha)/(m V) - g cos gamma / V: the thrust's direction keeps the
    // kinematic alpha, so compare the moment rate and the modes, which see only the forces.
    assert_eq!(g[ix::Q], at_alpha[ix::Q]);
    assert_eq!(g[ix::ETA_DOT[1]], at_alpha[ix::ETA_DOT[1]]);
    assert!(g[ix::GAMMA] > base[ix::GAMMA], "an up-gust raises the lift");
}

/// A constant disturbance on V' in a trimmed open loop (inputs held at trim): V' = d_V
/// at the first instant, so V after a short time is V0 + d_V t to first order.
#[test]
fn a_disturbance_profile_enters_the_loop() {
    let mut sc = case1(0.1);
    sc.exogenous.disturbances.V = Some(Profile { timepts: vec![0.0], values: vec![2.0] });
    let u0 = sc.u0;
    let held = External { law: move |_t: f64, _m: &Measurement| Ok(u0), limits: None };
    let o = simulate_with(&sc, held, &|| false).unwrap();
    let dv = o.record.states.channel(ix::V).last().unwrap() - sc.x0[ix::V];
    assert!((dv - 0.2).abs() < 5e-3, "dV = {dv}");
    let d_v = o.record.exogenous.channel(1);
    assert!(d_v.iter().all(|&d| d == 2.0));
}

/// Behind a delay of n steps the controller sees the true state of n steps before (the
/// initial state before that); noise is seeded and has the given sigma.
#[test]
fn the_sensor_delays_and_adds_seeded_noise() {
    let mut sc = case1(1.0);
    sc.exogenous.sensor.delay = 0.02;
    let o = simulate(&sc, &|| false).unwrap();
    let (h, seen) = (o.record.states.channel(ix::H), o.record.exogenous.channel(5 + ix::H));
    for k in 0..h.len() {
        assert_eq!(seen[k], if k < 20 { sc.x0[ix::H] } else { h[k - 20] }, "sample {k}");
    }
    sc.exogenous.sensor.delay = 0.0;
    sc.exogenous.sensor.noise.insert("h".into(), 1.0);
    let (a, b) = (simulate(&sc, &|| false).unwrap(), simulate(&sc, &|| false).unwrap());
    assert_eq!(a.record.exogenous.channel(5 + ix::H), b.record.exogenous.channel(5 + ix::H));
    let n: Vec<f64> = (0..a.record.time.len())
        .map(|k| a.record.exogenous.channel(5 + ix::H)[k] - a.record.states.channel(ix::H)[k])
        .collect();
    let mean = n.iter().sum::<f64>() / n.len() as f64;
    let sd = (n.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n.len() as f64).sqrt();
    // 1001 draws: the sample mean's sd is 0.032, the sample sd's 0.022.
    assert!(mean.abs() < 0.15 && (sd - 1.0).abs() < 0.1, "mean {mean}, sd {sd}");
    assert_eq!(a.record.exogenous.channel(5 + ix::V), a.record.states.channel(ix::V), "V has no noise");
    sc.exogenous.sensor.seed = 7;
    let c = simulate(&sc, &|| false).unwrap();
    assert_ne!(c.record.exogenous.channel(5 + ix::H), a.record.exogenous.channel(5 + ix::H));
}

/// The actuator, fast and unlimited, lags the command by 2 zeta / omega: the loop's
/// departure from the loop without it halves when omega doubles. Rate-limited, the applied
/// deflection never moves faster than the limit.
#[test]
fn the_actuator_filters_and_limits_the_elevator() {
    let sc = case1(3.0);
    let want = simulate(&sc, &|| false).unwrap();
    let departure = |omega: f64| {
        let mut fast = sc.clone();
        fast.exogenous.actuator = Some(ActuatorSpec { omega, zeta: 0.9, rate_limit: 100.0, position: [-1.0, 1.0] });
        let got = simulate(&fast, &|| false).unwrap();
        assert!(got.success, "{}", got.message);
        max_diff(&got, &want, ix::H)
    };
    let (d1, d2) = (departure(200.0), departure(400.0));
    assert!(d2 < d1 && (1.6..2.5).contains(&(d1 / d2)), "h departs by {d1} ft at 200 rad/s, {d2} ft at 400");
    let mut slow = sc.clone();
    slow.exogenous.actuator = Some(ActuatorSpec { rate_limit: 0.01, ..ActuatorSpec::default() });
    let o = simulate(&slow, &|| false).unwrap();
    let de = o.record.exogenous.channel(0);
    let fastest = de.windows(2).map(|w| (w[1] - w[0]).abs() / sc.sim.dt).fold(0.0, f64::max);
    assert!(fastest <= 0.01 * (1.0 + 1e-9), "delta_e moved at {fastest} rad/s");
    let mut stiff = sc.clone();
    stiff.exogenous.actuator = Some(ActuatorSpec { omega: 5000.0, ..ActuatorSpec::default() });
    assert_eq!(stiff.validate().unwrap_err().field(), Some("dt"));
}
