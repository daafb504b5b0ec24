//! The HOSM laws of a batch (`sim::lanes`) in lanes: Hong's law of the runs' V and h
//! chains (`hosm::HongLanes`) and, for the paper's laws (chains from the design model, the
//! observer stepped implicitly), the whole sample around it: the errors and chains from
//! the measured state and the linearization in lanes, the observers (`smdo::SmdoLanes`)
//! and the inputs the law asks for. Only the input map (its singular-matrix check and its
//! limits) and the output a run records are taken lane by lane. Other HOSM laws (`hosm_red`)
//! take their sample up to Hong's law and after it lane by lane.
//!
//! Every operation is the one the single-run law does, in the same order, so that each
//! lane has the bits of its run alone (tests/lanes.rs).

#![allow(clippy::needless_range_loop)] // i is the lane: it indexes every per-lane array

use super::lanes::{Lane, Measured};
use super::metrics::LaneSample;
use crate::control::{errors_of, paper_chains, reference_drift, HosmController, HosmSample, Measurement};
use crate::discretization::Discretization;
use crate::error::Result;
use crate::hosm::{HongLanes, HongStates};
use crate::iolin::IoLinearization;
use crate::num::lanes::{F64xN, Mask};
use crate::num::MulAdd;
use crate::plant::{ix, NX};
use crate::smdo::{SmdoGains, SmdoLanes};

/// The HOSM laws of a batch: Hong's law of each chain for the batch's slots and its memory,
/// kept here between samples, and for the paper's laws their observers. The members are the
/// HOSM runs with the first one's discretization; a slot without a member repeats the first
/// member's law, and the other runs (the SMC laws, another discretization) run their law
/// lane by lane.
pub(super) struct HosmLanes<const W: usize> {
    step: Discretization,
    members: [bool; W],
    v: HongLanes<W>,
    h: HongLanes<W>,
    memory: [HongStates<W>; 2],
    paper: PaperLanes<W>,
}

/// The paper's sample in lanes, for the members whose law allows it (`paper`).
struct PaperLanes<const W: usize> {
    paper: [bool; W],
    lambda: [F64xN<W>; 2],
    /// The lanes whose law has an observer (the others' estimate is zero).
    observed: Mask<W>,
    observers: [SmdoLanes<W>; 2],
}

/// The paper's sample of the lanes up to Hong's law (`HosmSample` in lanes).
struct PaperSample<const W: usize> {
    zv: [F64xN<W>; 3],
    zh: [F64xN<W>; 4],
    a_ref: [F64xN<W>; 2],
    a: [F64xN<W>; 2],
    s: [F64xN<W>; 2],
    d_hat: [F64xN<W>; 2],
}

impl<const W: usize> HosmLanes<W> {
    /// Whether slot `i`'s run takes its whole sample in lanes (the paper's laws): its law
    /// needs no linearization of its own.
    #[inline(always)]
    pub(super) fn in_lanes(&self, i: usize) -> bool {
        self.members[i] && self.paper.paper[i]
    }

    /// The packed laws of the batch's HOSM runs, when there is one and their laws can share
    /// the vector code. Runs that never started are not members.
    pub(super) fn of(lanes: &[Result<Lane>]) -> Option<HosmLanes<W>> {
        let mut hosm: [Option<&HosmController>; W] =
            std::array::from_fn(|i| lanes.get(i)?.as_ref().ok()?.controller().law.hosm());
        let first = hosm.iter().flatten().next().copied()?;
        let step = first.law_step();
        for c in &mut hosm {
            *c = c.filter(|c| c.law_step() == step);
        }
        let laws = |k: usize| std::array::from_fn(|i| hosm[i].unwrap_or(first).laws()[k]);
        let (v, h) = (HongLanes::new(laws(0))?, HongLanes::new(laws(1))?);
        let paper = PaperLanes::of(hosm.map(|c| c.and_then(HosmController::paper_sample)));
        Some(HosmLanes { step, members: hosm.map(|c| c.is_some()), v, h, memory: Default::default(), paper })
    }

    /// The V and h controls of the slots for the chains `zv`, `zh`.
    #[inline(always)]
    fn controls<M: MulAdd>(&mut self, zv: &[F64xN<W>; 4], zh: &[F64xN<W>; 4], dt: f64) -> [F64xN<W>; 2] {
        let [mv, mh] = &mut self.memory;
        match self.step {
            Discretization::Explicit => [self.v.explicit::<M>(mv, zv), self.h.explicit::<M>(mh, zh)],
            Discretization::Implicit => HongLanes::implicit_pair::<M>([&self.v, &self.h], [mv, mh], [zv, zh], dt),
        }
    }
}

impl<const W: usize> PaperLanes<W> {
    /// From each slot's `HosmController::paper_sample` (None: not taken in lanes).
    fn of(sample: [Option<([f64; 2], Option<SmdoGains>)>; W]) -> Self {
        let lambda = |k: usize| F64xN(sample.map(|p| p.map_or(1.0, |(l, _)| l[k])));
        let gains = sample.map(|p| p.and_then(|(_, g)| g).unwrap_or(SmdoGains::paper()));
        PaperLanes {
            paper: sample.map(|p| p.is_some()),
            lambda: [lambda(0), lambda(1)],
            observed: Mask::from_fn(|i| matches!(sample[i], Some((_, Some(_))))),
            observers: [SmdoLanes::new(gains), SmdoLanes::new(gains)],
        }
    }

    /// `HosmController::before_law` of the design-model chains in every lane; `sampled`
    /// are the lanes whose runs take this sample (the others' observers copy one of them).
    #[inline(always)]
    fn before_law(
        &mut self,
        sampled: [bool; W],
        ms: &Measured<W>,
        io: &IoLinearization<F64xN<W>>,
        dt: f64,
    ) -> PaperSample<W> {
        let (a, [rv, rh]) = (ms.a, ms.refs);
        let e = errors_of(a[ix::V], a[ix::H], rv, rh, io);
        let (zv, zh) = paper_chains(&e, [a[NX + 8], a[NX + 9]], self.lambda);
        let a_ref = reference_drift(&e, rv, rh, self.lambda);
        let a = [io.f[0] + a_ref[0], io.f[1] + a_ref[1]];
        let s = [zv[2], zh[3]];
        if let Some(first) = sampled.iter().position(|s| *s) {
            for i in (0..W).filter(|i| !sampled[*i]) {
                for o in &mut self.observers {
                    o.copy_lane(first, i);
                }
            }
        }
        let zero = F64xN::splat(0.0);
        let mut d_hat = [zero; 2];
        for k in 0..2 {
            self.observers[k].sample(s[k], dt);
            d_hat[k] = zero.select(self.observed, self.observers[k].z[1]);
        }
        PaperSample { zv, zh, a_ref, a, s, d_hat }
    }

    /// `HosmController::after_law` for the controls `w` of every lane: the laws' inputs
    /// (`nu`) in lanes, each run's input map (on the linearization `io` in lanes) and
    /// sample, then the observers' hold. The sampled lanes' outputs go into `lane_out`.
    /// Returns, for the lanes in `sampled`, whether their sample passed its checks.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // the sample's parts, each used once
    fn after_law<M: MulAdd>(
        &mut self,
        lanes: &mut [Result<Lane>],
        ms: &Measured<W>,
        sampled: [bool; W],
        p: &PaperSample<W>,
        io: &IoLinearization<F64xN<W>>,
        w: [F64xN<W>; 2],
        dt: f64,
        lane_out: &mut LaneSample<W>,
    ) -> [Option<bool>; W] {
        let nu = [w[0] - p.d_hat[0] - p.a_ref[0], w[1] - p.d_hat[1] - p.a_ref[1]];
        (lane_out.chain_v, lane_out.chain_h) = (p.zv, p.zh);
        let mut bu = [F64xN::splat(0.0); 2];
        let mut done = [None; W];
        for (i, lane) in lanes.iter_mut().enumerate() {
            let (true, Ok(st)) = (sampled[i], lane) else { continue };
            let Some(c) = st.controller_mut().law.hosm_mut() else { continue };
            let (u, b, saturated) = match c.input_map(&io.lane(i), [nu[0].0[i], nu[1].0[i]], dt) {
                Ok(inputs) => inputs,
                Err(e) => {
                    done[i] = Some(st.sample_lane::<M>(&ms.of(i), Some(Err(e))));
                    continue;
                }
            };
            (bu[0].0[i], bu[1].0[i]) = (b[0], b[1]);
            (lane_out.u[0].0[i], lane_out.u[1].0[i]) = (u[0], u[1]);
            lane_out.saturated.set_lane(i, saturated);
            done[i] = Some(st.sample_lane_filled(
                || ms.of(i),
                |o| {
                    let lane = |v: &F64xN<W>| v.0[i];
                    (o.u, o.saturated) = (u, saturated);
                    (o.chain_v, o.chain_h) = (p.zv.each_ref().map(lane), p.zh.each_ref().map(lane));
                    (o.d_hat, o.surface) = (p.d_hat.each_ref().map(lane), p.s.each_ref().map(lane));
                },
            ));
        }
        for k in 0..2 {
            self.observers[k].hold(p.a[k], bu[k]);
        }
        done
    }
}

/// The samples of the packed laws' members with a measurement in `ms`: the paper's laws in
/// lanes around Hong's law, the other members up to Hong's law and after it lane by lane,
/// Hong's law of them all in lanes. Returns, for the lanes it sampled, whether the sample
/// passed its checks (the caller samples the others with their own law), and the lanes
/// whose outputs it wrote into `out` (the paper's).
#[inline(always)]
pub(super) fn hosm_samples<M: MulAdd, const W: usize>(
    lanes: &mut [Result<Lane>],
    ms: &Measured<W>,
    io: &IoLinearization<F64xN<W>>,
    hosm: &mut HosmLanes<W>,
    dt: f64,
    out: &mut LaneSample<W>,
) -> ([Option<bool>; W], [bool; W]) {
    let sampled: [bool; W] = std::array::from_fn(|i| hosm.members[i] && ms.live[i]);
    let mut done = [None; W];
    let Some(first) = sampled.iter().position(|s| *s) else { return (done, [false; W]) };
    let paper: [bool; W] = std::array::from_fn(|i| hosm.in_lanes(i) && ms.live[i]);
    // Not `bool::then` with a closure: the closure was compiled apart from the loop, for the
    // baseline processor (in the x86-64-v4 loop that cost 8 %: docs/performance.md).
    let packed = if paper.iter().any(|p| *p) { Some(hosm.paper.before_law(paper, ms, io, dt)) } else { None };
    let (mut zv, mut zh) = ([F64xN::splat(0.0); 4], [F64xN::splat(0.0); 4]);
    if let Some(p) = &packed {
        zv[..3].copy_from_slice(&p.zv);
        zh.copy_from_slice(&p.zh);
    }
    // The other members' samples up to Hong's law, with their measurements for after it.
    let mut before: [Option<(HosmSample, Measurement)>; W] = [None; W];
    for (i, lane) in lanes.iter_mut().enumerate() {
        if let (true, false, Ok(st)) = (sampled[i], paper[i], lane) {
            let (law, m) = (st.controller_mut(), ms.of(i));
            let Some(c) = law.law.hosm_mut() else { continue };
            let p = c.before_law::<M>(&m, &law.io, dt);
            for k in 0..3 {
                zv[k].0[i] = p.zv[k];
            }
            for k in 0..4 {
                zh[k].0[i] = p.zh[k];
            }
            before[i] = Some((p, m));
        }
    }
    for i in 0..W {
        if !sampled[i] {
            for z in zv.iter_mut().chain(zh.iter_mut()) {
                z.0[i] = z.0[first];
            }
        }
    }
    let [wv, wh] = hosm.controls::<M>(&zv, &zh, dt);
    if let Some(p) = &packed {
        done = hosm.paper.after_law::<M>(lanes, ms, paper, p, io, [wv, wh], dt, out);
    }
    for (i, lane) in lanes.iter_mut().enumerate() {
        let (Some((p, m)), Ok(st)) = (&before[i], lane) else { continue };
        let law = st.controller_mut();
        let Some(c) = law.law.hosm_mut() else { continue };
        let out = c.after_law::<M>(m, &law.io, dt, p, [wv.0[i], wh.0[i]]);
        done[i] = Some(st.sample_lane::<M>(m, Some(out)));
    }
    (done, paper)
}

#[cfg(test)]
mod tests {
    use super::super::lanes::start_lane;
    use super::*;
    use crate::sim::Scenario;
    use crate::vehicle::Vehicle;

    /// The packed laws take the HOSM runs with the first one's discretization, and only
    /// those; a batch without a HOSM run has none. The paper's sample is taken in lanes for
    /// the laws on the design model's chains with an implicit observer or none.
    #[test]
    fn packed_laws_take_the_hosm_runs_of_one_discretization() {
        let base = Scenario::from_trim(Vehicle::parker2007(), 7710.0, 85000.0, 100.0, 2000.0).unwrap();
        let with = |kind: &str, step: Discretization| {
            let mut s = base.clone();
            s.controller.kind = crate::control::ControllerKind::from_name(kind).unwrap();
            s.controller.law_step = step;
            s
        };
        let (imp, exp) = (Discretization::Implicit, Discretization::Explicit);
        let runs = [with("smc_sat", imp), with("hosm_smdo", imp), with("hosm", exp), with("hosm_red", imp)];
        let lanes: Vec<Result<Lane>> = runs.iter().map(start_lane).collect();
        let packed = HosmLanes::of(&lanes).unwrap();
        assert_eq!(packed.members, [false, true, false, true]);
        assert_eq!(packed.paper.paper, [false, true, false, false]);
        let mut explicit_observer = with("hosm_smdo", imp);
        explicit_observer.controller.observer_step = exp;
        let paper_runs = [with("hosm", imp), explicit_observer, with("hosm_smdo", imp)];
        let paper_lanes: Vec<Result<Lane>> = paper_runs.iter().map(start_lane).collect();
        let packed = HosmLanes::of(&paper_lanes).unwrap();
        assert_eq!(packed.paper.paper, [true, false, true, false]);
        assert_eq!(packed.paper.observed, Mask::from_fn(|i| i == 2));
        let smc_runs = [with("smc_sign", imp), with("smc_sat", imp)];
        let smc: Vec<Result<Lane>> = smc_runs.iter().map(start_lane).collect();
        assert!(HosmLanes::<4>::of(&smc).is_none());
    }
}
