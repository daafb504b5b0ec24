//! The batched step loop: up to eight runs of one scenario family advanced together, their
//! numbers side by side in [`F64xN`] lanes (four or eight wide: `simulate_batch`), for
//! Monte-Carlo campaigns and sweeps.
//!
//! Runs share a batch when they differ only in what a campaign, a gain sweep or a comparison
//! changes per run: the uncertainty multipliers, the truth's mass and inertia, the initial
//! trim and command, and the controller, law and gains (`batchable`). The paper's loop runs
//! in the batch (step commands; no disturbance, actuator or sensor model: anything else runs
//! alone, `lane_eligible`). Each lane is a [`Stepper`] (its sample's checks, record and
//! outcome are the single-run loop's code); the batch evaluates, for all lanes at
//! once, the parts that have no data-dependent branch: the measurement, the four RK4 stages
//! of the truth plant and the prefilters, the domain test, the design model's input-output
//! linearization, and for the HOSM laws, Hong's law of the runs' V and h chains and,
//! for the paper's laws, the errors, chains and observers around it (`sim::hosm_lanes`).
//! The states, the laws' memory, the observers and the metrics stay in lanes from step to
//! step; a run's `Stepper` gets its state back only where it stops, and its metrics at the
//! end. The input map, the other laws and each run's checks and record run lane by lane
//! (docs/performance.md: what that costs).
//!
//! Every vector operation is the scalar one in each lane with the same rounding (see
//! `num::lanes`), so a lane's result has the bits of the run alone on the same CPU loop,
//! whichever runs share its batch. A lane that fails or ends is masked: it stops sampling and
//! integrating, and its slot in the vectors takes a copy of a live lane's values so that it
//! can neither change the others nor send the kernels down their slow paths.

#![allow(clippy::needless_range_loop)] // i is the lane: it indexes every per-lane array

use super::hosm_lanes::{hosm_samples, HosmLanes};
use super::integrate::NA;
use super::metrics::{LaneSample, MetricsLanes};
use super::{simulate, Outcome, Scenario, Stepper};
use crate::coefficients::LaneCoefficients;
use crate::control::{build, Control, ControlOutput, Law, Measurement};
use crate::error::{invalid, Result};
use crate::iolin::{io_linearization_by, ElevatorLift, IoLinearization, DESIGN_STATES};
use crate::num::lanes::{F64xN, Mask, MAX_LANES};
use crate::num::{MulAdd, Unfused};
use crate::plant::{derivatives_by, ix, Coupling, Factors, Inertia, NU, NX};

/// A built-in law whose linearization at the coming sample the batch evaluated.
pub(super) struct LaneLaw {
    pub(super) law: Law,
    /// Written for the runs that take their law lane by lane; a run whose whole sample
    /// the batch takes in lanes (`HosmLanes::in_lanes`) never reads it.
    pub(super) io: IoLinearization,
}

impl Control for LaneLaw {
    #[inline(always)]
    fn control<M: MulAdd>(&mut self, _t: f64, m: &Measurement, dt: f64) -> Result<ControlOutput> {
        self.law.update_from::<M>(m, &self.io, dt)
    }
}

/// Whether a run can go into a batch: the paper's loop (a step command; no disturbance,
/// actuator or sensor model).
pub fn lane_eligible(s: &Scenario) -> bool {
    let e = &s.exogenous;
    matches!(e.reference, crate::exogenous::ReferenceSpec::Step)
        && e.disturbances.is_empty()
        && e.actuator.is_none()
        && e.sensor.is_ideal()
}

/// Whether two (eligible) runs can share a batch: equal but for the uncertainty, the truth's
/// mass and inertia, the initial state and inputs, the command and the controller. Each lane
/// runs its own law, so the laws and their gains may differ (a gain sweep, a comparison of
/// controllers); the batch evaluates the design model's linearization for all lanes at once,
/// so the design model and the way it treats the elevator's lift (removed, or frozen at each
/// lane's own value) must be the same.
pub fn batchable(a: &Scenario, b: &Scenario) -> bool {
    // The cheap tests first: a sweep asks this of many pairs that differ.
    let same_lift = std::mem::discriminant(&a.controller.lift) == std::mem::discriminant(&b.controller.lift);
    let same_truth = || {
        let mut tb = b.truth.clone();
        (tb.m, tb.iyy) = (a.truth.m, a.truth.iyy);
        a.truth == tb
    };
    same_lift
        && a.sim == b.sim
        && a.prefilter == b.prefilter
        && a.exogenous == b.exogenous
        && lane_eligible(a)
        && a.design == b.design
        && same_truth()
}

/// The batch width `lanes` asks for, checked: 1 to [`MAX_LANES`], or None for the default,
/// [`default_lanes`].
pub fn lane_width(lanes: Option<i64>) -> Result<usize> {
    match lanes {
        None => Ok(default_lanes()),
        Some(n) if (1..=MAX_LANES as i64).contains(&n) => Ok(n as usize),
        Some(n) => Err(invalid("lanes", format!("must be 1 to {MAX_LANES} (1: one run at a time), got {n}"))),
    }
}

/// The lanes of one AVX2 register: the batch width of the x86-64-v3 and baseline loops, and
/// of the v4 loop's batches of up to four runs.
const AVX2_LANES: usize = 4;

/// The default batch width: eight lanes where the x86-64-v4 loop runs (one AVX-512
/// register, [`MAX_LANES`]), else four (one AVX2 register).
pub fn default_lanes() -> usize {
    #[cfg(target_arch = "x86_64")]
    if super::cpu::v4() {
        return MAX_LANES;
    }
    AVX2_LANES
}

/// Run up to [`MAX_LANES`] batchable runs together; each result has the bits of `simulate`
/// for that run. Runs that are not batchable with the first run alone. More than four runs
/// share one batch of eight lanes in the x86-64-v4 loop; the other loops, whose vectors are
/// four lanes wide (eight ran slower there: docs/performance.md), take them four at a time.
pub fn simulate_batch(scs: &[&Scenario], should_stop: &dyn Fn() -> bool) -> Vec<Result<Outcome>> {
    let together = (2..=MAX_LANES).contains(&scs.len()) && scs.iter().all(|s| batchable(scs[0], s));
    if !together {
        return scs.iter().map(|s| simulate(s, should_stop)).collect();
    }
    #[cfg(target_arch = "x86_64")]
    if super::cpu::v4() {
        // SAFETY: the processor has the features `batch_v4` is compiled for.
        return unsafe {
            if scs.len() > AVX2_LANES {
                batch_v4::<MAX_LANES>(scs, should_stop)
            } else {
                batch_v4::<AVX2_LANES>(scs, should_stop)
            }
        };
    }
    if scs.len() > AVX2_LANES {
        return scs.chunks(AVX2_LANES).flat_map(|c| simulate_batch(c, should_stop)).collect();
    }
    #[cfg(target_arch = "x86_64")]
    if super::cpu::v3() {
        // SAFETY: the processor has the features `batch_v3` is compiled for.
        return unsafe { batch_v3(scs, should_stop) };
    }
    batch_loop::<Unfused, AVX2_LANES>(scs, should_stop)
}

super::cpu::compiled_for_v4! {
    unsafe fn batch_v4<const W: usize>(scs: &[&Scenario], should_stop: &dyn Fn() -> bool) -> Vec<Result<Outcome>> {
        batch_loop::<crate::num::Fused, W>(scs, should_stop)
    }
}

super::cpu::compiled_for_v3! {
    unsafe fn batch_v3(scs: &[&Scenario], should_stop: &dyn Fn() -> bool) -> Vec<Result<Outcome>> {
        batch_loop::<crate::num::Fused, AVX2_LANES>(scs, should_stop)
    }
}

pub(super) type Lane<'a> = Stepper<&'a Scenario, LaneLaw>;

/// The lane of a run, as `simulate` starts it (the same checks, in the same order).
pub(super) fn start_lane(sc: &Scenario) -> Result<Lane<'_>> {
    sc.steps()?;
    let law = build(&sc.controller, &sc.design, sc.u0[1])?;
    Stepper::new(sc, LaneLaw { law, io: IoLinearization::default() })
}

/// What the batch keeps in lanes from sample to sample: the packed HOSM laws, the runs'
/// metrics (a batch's runs share their SimConfig; each gets its own back at the end) and the
/// last sample's outputs (for the metrics, and the inputs of the step).
struct Kept<const W: usize> {
    hosm: Option<HosmLanes<W>>,
    metrics: MetricsLanes<W>,
    outs: LaneSample<W>,
}

/// What the lanes share and what differs lane by lane in the truth plant's rate.
struct Plant<const W: usize> {
    /// The truth's coefficients (the same for every run of a batch), in lanes.
    truth: LaneCoefficients<W>,
    coupling: Coupling,
    unc: Factors<F64xN<W>>,
    inertia: Inertia<F64xN<W>>,
    /// The commanded V and h.
    command: [F64xN<W>; 2],
}

#[inline(always)]
fn batch_loop<M: MulAdd, const W: usize>(scs: &[&Scenario], should_stop: &dyn Fn() -> bool) -> Vec<Result<Outcome>> {
    let mut lanes: Vec<Result<Lane>> = scs.iter().map(|s| start_lane(s)).collect();
    // Lanes that never started are not slots of the law: the hosm check skips them.
    let hosm = HosmLanes::of(&lanes);
    // The slot of a missing lane repeats the first run's values.
    let slot = |i: usize| scs[if i < scs.len() { i } else { 0 }];
    let per_lane = |f: &dyn Fn(&Scenario) -> f64| F64xN(std::array::from_fn(|i| f(slot(i))));
    let plant = Plant {
        truth: LaneCoefficients::of(&scs[0].truth),
        coupling: Coupling::of(&scs[0].truth),
        unc: Factors {
            cl: per_lane(&|s| s.uncertainty.cl),
            cd: per_lane(&|s| s.uncertainty.cd),
            cm: per_lane(&|s| s.uncertainty.cm),
            ct: per_lane(&|s| s.uncertainty.ct),
        },
        inertia: Inertia { inv_m: per_lane(&|s| 1.0 / s.truth.m), inv_iyy: per_lane(&|s| 1.0 / s.truth.iyy) },
        command: [per_lane(&|s| s.command[0]), per_lane(&|s| s.command[1])],
    };
    let (dt, prefilter) = (scs[0].sim.dt, scs[0].prefilter);
    // The runs' states live in `buf.a` from here on; a run gets its own back where it stops.
    let mut buf = Buffers::starting(&lanes);
    let Some(Ok(st)) = lanes.iter_mut().find(|l| l.is_ok()) else {
        return lanes.into_iter().map(|l| l.map(Stepper::finish)).collect();
    };
    let mut kept = Kept { hosm, metrics: MetricsLanes::new(st.metrics_mut()), outs: LaneSample::default() };
    loop {
        let sampling = lanes_where(&lanes, |st| st.awaiting_sample());
        if !sampling.iter().any(|l| *l) {
            break;
        }
        let refs = references(&plant, &prefilter, &buf.a);
        sample_lanes::<M, W>(&mut lanes, &Measured { live: sampling, a: &buf.a, refs: &refs }, &mut kept, dt);
        let stepping = lanes_where(&lanes, |st| st.awaiting_step());
        let Some(k) =
            stepping.iter().zip(&lanes).find_map(|(s, l)| l.as_ref().ok().filter(|_| *s)).map(|st| st.steps().0)
        else {
            break;
        };
        if k.is_multiple_of(4096) && should_stop() {
            for (st, _) in lanes.iter_mut().zip(stepping).filter(|(_, s)| *s) {
                if let Ok(st) = st {
                    st.interrupt();
                }
            }
            break;
        }
        gather(stepping, &kept.outs.u, &mut buf);
        // The sample's state, for the measurement of a lane that leaves the domain.
        buf.start = buf.a;
        rk4::<M, W>(&plant, &prefilter, dt, &mut buf);
        let inside = in_domain(&scs[0].truth.envelope, &buf.a);
        for (i, lane) in lanes.iter_mut().enumerate() {
            // A stepping lane took its sample this step.
            if let (true, Ok(st)) = (stepping[i], lane) {
                if inside.lane(i) {
                    st.step_lane();
                } else {
                    let m = Measured { live: stepping, a: &buf.start, refs: &refs }.of(i);
                    st.leave_lane(&m, |next| {
                        for (n, b) in next.iter_mut().zip(&buf.a) {
                            *n = b.0[i];
                        }
                    });
                }
            }
        }
    }
    for (i, lane) in lanes.iter_mut().enumerate() {
        if let Ok(st) = lane {
            kept.metrics.hand_to_run(i, st.metrics_mut());
        }
    }
    lanes.into_iter().map(|l| l.map(Stepper::finish)).collect()
}

/// `Loop::in_domain` in lanes: the plant's state finite, and V, h and alpha in range.
#[inline(always)]
fn in_domain<const W: usize>(e: &crate::vehicle::Envelope, a: &[F64xN<W>; NA]) -> Mask<W> {
    // 0 x is 0 for a finite x and NaN for an infinite or NaN one, so the sum is 0 exactly
    // where every state is finite: whole-vector arithmetic, where a fold of per-state masks
    // was compiled into gathers (docs/performance.md).
    let zero = F64xN::splat(0.0);
    let excess = a[..NX].iter().fold(zero, |s, x| s + *x * 0.0);
    let finite = excess.test2(zero, |s, z| s == z);
    let range = |x: F64xN<W>, lo: f64, hi: f64| x.test(|v| v > lo && v < hi);
    finite.and(range(a[ix::V], e.v_min, e.v_max)).and(range(a[ix::H], e.h_min, e.h_max)).and(range(
        a[ix::ALPHA],
        e.alpha_min,
        e.alpha_max,
    ))
}

/// Which lanes (of the W slots) hold a run for which `f` holds.
fn lanes_where<const W: usize>(lanes: &[Result<Lane>], f: impl Fn(&Lane) -> bool) -> [bool; W] {
    std::array::from_fn(|i| matches!(lanes.get(i), Some(Ok(st)) if f(st)))
}

/// The references (V_d, h_d and their derivatives) in lanes, from the prefilters' states in
/// `a`, as `Loop::measure` takes them for a step command.
#[inline(always)]
fn references<const W: usize>(
    p: &Plant<W>,
    pf: &crate::reference::Prefilter,
    a: &[F64xN<W>; NA],
) -> [[F64xN<W>; 5]; 2] {
    let (fv, fh) = ([a[NX], a[NX + 1], a[NX + 2], a[NX + 3]], [a[NX + 4], a[NX + 5], a[NX + 6], a[NX + 7]]);
    [pf.output_by(&fv, p.command[0]), pf.output_by(&fh, p.command[1])]
}

/// The measurements of a sample, lane by lane: `live` are the lanes that take it, from the
/// augmented states `a` and the references `refs` in lanes. A lane's measurement is built
/// where its run asks for one (its law, its record, its leaving the domain): the paper's
/// laws read the lanes themselves, and building every lane's at every sample cost 4 % of
/// the batch of eight lanes (docs/performance.md).
#[derive(Clone, Copy)]
pub(super) struct Measured<'a, const W: usize> {
    pub live: [bool; W],
    pub a: &'a [F64xN<W>; NA],
    pub refs: &'a [[F64xN<W>; 5]; 2],
}

impl<const W: usize> Measured<'_, W> {
    /// Lane `i`'s measurement (`live[i]` or not).
    #[inline(always)]
    pub fn of(&self, i: usize) -> Measurement {
        let (a, [rv, rh]) = (self.a, self.refs);
        // Written in place: `array::from_fn` and `map` copied every measurement, and
        // `Measurement::default()` took 9 more instructions per run-step than the literal.
        let mut m = Measurement { x: [0.0; NX], ref_v: [0.0; 5], ref_h: [0.0; 5], int_e: [0.0; 2] };
        for j in 0..NX {
            m.x[j] = a[j].0[i];
        }
        for k in 0..5 {
            (m.ref_v[k], m.ref_h[k]) = (rv[k].0[i], rh[k].0[i]);
        }
        m.int_e = [a[NX + 8].0[i], a[NX + 9].0[i]];
        m
    }
}

/// Take the sample `ms` of its live lanes: the linearizations together from the states in
/// lanes, then each lane's law (the HOSM laws' Hong's law together) and record (a lane whose
/// law fails stops there), then the metrics of the lanes together.
#[inline(always)]
fn sample_lanes<M: MulAdd, const W: usize>(lanes: &mut [Result<Lane>], ms: &Measured<W>, kept: &mut Kept<W>, dt: f64) {
    let Kept { hosm, metrics, outs: out } = kept;
    let (a, refs) = (ms.a, ms.refs);
    let Some(first) = ms.live.iter().position(|l| *l) else { return };
    let mut xd = DESIGN_STATES.map(|j| a[j]);
    let mut frozen = [None::<f64>; W];
    for (i, lane) in lanes.iter().enumerate() {
        if let (true, Ok(st)) = (ms.live[i], lane) {
            frozen[i] = match st.controller().law.elevator_lift() {
                ElevatorLift::Removed => None,
                ElevatorLift::Frozen(de) => Some(de),
            };
        }
    }
    for i in 0..W {
        if !ms.live[i] {
            for x in xd.iter_mut() {
                x.0[i] = x.0[first];
            }
            frozen[i] = frozen[first];
        }
    }
    let frozen = frozen[first].map(|_| F64xN(std::array::from_fn(|i| frozen[i].unwrap_or(0.0))));
    let Ok(st) = &lanes[first] else { return };
    let (t, io) = (st.time(), io_linearization_by::<M, F64xN<W>>(st.controller().law.design(), &xd, frozen));
    for (i, lane) in lanes.iter_mut().enumerate() {
        if let (true, Ok(st), false) = (ms.live[i], lane, hosm.as_ref().is_some_and(|h| h.in_lanes(i))) {
            st.controller_mut().io = io.lane(i);
        }
    }
    let (mut taken, mut filled) = ([None; W], [false; W]);
    if let Some(hosm) = hosm.as_mut() {
        (taken, filled) = hosm_samples::<M, W>(lanes, ms, &io, hosm, dt, out);
    }
    for (i, lane) in lanes.iter_mut().enumerate() {
        let (true, Ok(st)) = (ms.live[i], lane) else { continue };
        if taken[i].is_none() {
            taken[i] = Some(st.sample_lane::<M>(&ms.of(i), None));
        }
        if let (false, Some(o)) = (filled[i], st.held()) {
            out.set_lane(i, o);
        }
    }
    out.refs = [refs[0][0], refs[1][0]];
    metrics.observe(t, Mask::from_fn(|i| taken[i] == Some(true)), &a[..NX], out);
}

/// The RK4 step's state and stage buffers, lane by lane: `a` holds the step's start, and
/// its end once `rk4` returns (the next step starts there).
struct Buffers<const W: usize> {
    a: [F64xN<W>; NA],
    /// The step's start, kept through `rk4`.
    start: [F64xN<W>; NA],
    u: [F64xN<W>; NU],
    k: [[F64xN<W>; NA]; 4],
    stage: [F64xN<W>; NA],
}

impl<const W: usize> Buffers<W> {
    /// The buffers at the runs' start: the started runs' states in their lanes, the other
    /// slots a copy of the first started run's.
    fn starting(lanes: &[Result<Lane>]) -> Self {
        let z = F64xN::splat(0.0);
        let mut buf = Buffers { a: [z; NA], start: [z; NA], u: [z; NU], k: [[z; NA]; 4], stage: [z; NA] };
        let started: [bool; W] = lanes_where(lanes, |_| true);
        let first = started.iter().position(|s| *s).unwrap_or(0);
        for i in 0..W {
            let from = if started[i] { i } else { first };
            if let Some(Ok(st)) = lanes.get(from) {
                for (b, x) in buf.a.iter_mut().zip(st.augmented_state()) {
                    b.0[i] = *x;
                }
            }
        }
        buf
    }
}

/// The live lanes' inputs `u` (their last sample's) into the buffers (their states are
/// there from the last step); the other slots copy a live one's inputs and state.
#[inline(always)]
fn gather<const W: usize>(live: [bool; W], u: &[F64xN<W>; NU], buf: &mut Buffers<W>) {
    let first = live.iter().position(|l| *l).unwrap_or(0);
    buf.u = *u;
    for i in 0..W {
        if !live[i] {
            for x in buf.a.iter_mut().chain(buf.u.iter_mut()) {
                x.0[i] = x.0[first];
            }
        }
    }
}

/// The augmented state's rate, lane by lane: `Loop::rate` for a step command without
/// disturbances or sensor model.
#[inline(always)]
fn rate<M: MulAdd, const W: usize>(
    p: &Plant<W>,
    pf: &crate::reference::Prefilter,
    a: &[F64xN<W>; NA],
    u: &[F64xN<W>; NU],
    out: &mut [F64xN<W>; NA],
) {
    let x: &[F64xN<W>; NX] = a[..NX].try_into().unwrap();
    let dx = derivatives_by::<M, _, F64xN<W>, F64xN<W>>(&p.truth, p.coupling, x, u, &p.unc, p.inertia);
    out[..NX].copy_from_slice(&dx);
    let (fv, fh): (&[F64xN<W>; 4], &[F64xN<W>; 4]) =
        (a[NX..NX + 4].try_into().unwrap(), a[NX + 4..NX + 8].try_into().unwrap());
    out[NX..NX + 4].copy_from_slice(&pf.rate_by(fv, p.command[0]));
    out[NX + 4..NX + 8].copy_from_slice(&pf.rate_by(fh, p.command[1]));
    out[NX + 8] = x[ix::V] - pf.value_by(fv);
    out[NX + 9] = x[ix::H] - pf.value_by(fh);
}

/// `Loop::rk4` lane by lane (the inputs are held over the step: no actuator model), from
/// `b.a` into `b.a`.
#[inline(always)]
fn rk4<M: MulAdd, const W: usize>(p: &Plant<W>, pf: &crate::reference::Prefilter, dt: f64, b: &mut Buffers<W>) {
    let Buffers { a, u, k, stage: next, .. } = b;
    let [k1, k2, k3, k4] = k;
    let fma = F64xN::mul_add::<M>;
    let stage = |s: &mut [F64xN<W>; NA], h: f64, k: &[F64xN<W>; NA]| {
        for i in 0..NA {
            s[i] = fma(F64xN::splat(h), k[i], a[i]);
        }
    };
    rate::<M, W>(p, pf, a, u, k1);
    stage(next, 0.5 * dt, k1);
    rate::<M, W>(p, pf, next, u, k2);
    stage(next, 0.5 * dt, k2);
    rate::<M, W>(p, pf, next, u, k3);
    stage(next, dt, k3);
    rate::<M, W>(p, pf, next, u, k4);
    let (sixth, two) = (F64xN::splat(dt / 6.0), F64xN::splat(2.0));
    for i in 0..NA {
        a[i] = fma(sixth, fma(two, k2[i] + k3[i], k1[i]) + k4[i], a[i]);
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::schema::ScenarioSpec;
    use crate::vehicle::Vehicle;

    /// The domain test in lanes is the single-run loop's, lane by lane: non-finite states
    /// (NaN and both infinities, in any state) and V, h and alpha at or past their limits.
    #[test]
    fn the_domain_test_in_lanes_is_the_runs_own() {
        let sc = Scenario::from_trim(Vehicle::parker2007(), 7710.0, 85000.0, 100.0, 2000.0).unwrap();
        let e = &sc.truth.envelope;
        let x0 = sc.x0;
        let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        let mut states = vec![x0];
        for j in 0..NX {
            states.extend(bad.iter().map(|b| {
                let mut x = x0;
                x[j] = *b;
                x
            }));
        }
        for (j, lo, hi) in [(ix::V, e.v_min, e.v_max), (ix::H, e.h_min, e.h_max), (ix::ALPHA, e.alpha_min, e.alpha_max)]
        {
            for v in [lo, hi, lo + 1e-9 * lo.abs().max(1.0), hi - 1e-9 * hi.abs().max(1.0)] {
                let mut x = x0;
                x[j] = v;
                states.push(x);
            }
        }
        for chunk in states.chunks(MAX_LANES) {
            let mut a = [F64xN::<MAX_LANES>::splat(0.0); NA];
            for (i, x) in chunk.iter().enumerate() {
                for j in 0..NX {
                    a[j].0[i] = x[j];
                }
            }
            let inside = in_domain(e, &a);
            for (i, x) in chunk.iter().enumerate() {
                assert_eq!(inside.lane(i), super::super::integrate::Loop::in_domain(&sc, x), "{x:?}");
            }
        }
        assert!(states.iter().filter(|x| super::super::integrate::Loop::in_domain(&sc, x)).count() >= 7);
    }

    /// The x86-64-v4 batches, of four lanes and of eight, give every run the bits of the
    /// x86-64-v3 batch of four: the paper's setup with its own multipliers per run, the
    /// paper's law beside the other built-in laws. (`Debug` prints every f64 so that it
    /// reads back to the same bits.)
    #[test]
    fn the_v4_batch_has_the_bits_of_the_v3_batch() {
        if !(super::super::cpu::v3() && super::super::cpu::v4()) {
            eprintln!("skipped: this processor (or FAHV_CPU) runs no x86-64-v4 batch");
            return;
        }
        let flex = include_str!("../../../../python/fahv/vehicles/parker2007-flex.toml");
        let truth = Vehicle::from_toml_str(flex, "parker2007-flex.toml").unwrap();
        let laws = ["hosm_smdo", "hosm_smdo", "hosm_red", "smc_sign", "hosm_smdo", "smc_sat", "hosm_smdo", "hosm"];
        let runs: Vec<Scenario> = (0..MAX_LANES)
            .map(|i| {
                let mut spec =
                    ScenarioSpec { duration: 2.0, record_every: 1, controller: laws[i].into(), ..Default::default() };
                spec.uncertainty.C_L = 0.9 + 0.025 * i as f64;
                spec.uncertainty.C_D = 1.1 - 0.025 * i as f64;
                spec.resolve(&truth, Some(&Vehicle::parker2007())).unwrap()
            })
            .collect();
        let refs: Vec<&Scenario> = runs.iter().collect();
        // SAFETY: the processor has the features of both loops (checked above).
        let (v3, v4, v4_8) = unsafe {
            let v3: Vec<_> = refs.chunks(4).flat_map(|c| batch_v3(c, &|| false)).collect();
            let v4: Vec<_> = refs.chunks(4).flat_map(|c| batch_v4::<4>(c, &|| false)).collect();
            (v3, v4, batch_v4::<8>(&refs, &|| false))
        };
        for (i, ((a, b), c)) in v3.iter().zip(&v4).zip(&v4_8).enumerate() {
            let (a, b, c) = (a.as_ref().unwrap(), b.as_ref().unwrap(), c.as_ref().unwrap());
            assert!(a.success, "run {i}: {}", a.message);
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "run {i} ({}), four lanes", laws[i]);
            assert_eq!(format!("{a:?}"), format!("{c:?}"), "run {i} ({}), eight lanes", laws[i]);
        }
    }
}
