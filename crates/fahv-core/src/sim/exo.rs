//! The step loop's side of the exogenous inputs: the elevator actuator's state and RK4
//! stages, the sensor's delay line and noise, and the recorded exogenous channels.

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::integrate::StageInputs;
use super::trace::EXOGENOUS_CHANNELS;
use super::Scenario;
use crate::error::Result;
use crate::exogenous::ActuatorSpec;
use crate::num::MulAdd;
use crate::plant::{ix, NU, NX};

/// The elevator actuator's state (delta, delta'), advanced by the same RK4 as the plant.
#[derive(Clone, Copy, Debug)]
pub(super) struct Actuator {
    spec: ActuatorSpec,
    s: [f64; 2],
    next: [f64; 2],
}

impl Actuator {
    pub(super) fn new(spec: ActuatorSpec, delta0: f64) -> Self {
        Actuator { spec, s: [delta0, 0.0], next: [delta0, 0.0] }
    }

    pub(super) fn applied(&self) -> f64 {
        self.spec.applied(&self.s)
    }

    /// The plant inputs at the four RK4 stages of a step under the held command `u`, and the
    /// actuator's state at the step's end (taken by `commit`). The actuator does not depend
    /// on the plant, so its own RK4 stages are the stages of the joint RK4.
    #[inline(always)]
    pub(super) fn stages<M: MulAdd>(&mut self, u: &[f64; NU], dt: f64) -> [[f64; NU]; 4] {
        let (a, fma) = (&self.spec, M::mul_add);
        let s0 = self.s;
        let at = |k: &[f64; 2], h: f64| [fma(h, k[0], s0[0]), fma(h, k[1], s0[1])];
        let k1 = a.rate(&s0, u[1]);
        let s2 = at(&k1, 0.5 * dt);
        let k2 = a.rate(&s2, u[1]);
        let s3 = at(&k2, 0.5 * dt);
        let k3 = a.rate(&s3, u[1]);
        let s4 = at(&k3, dt);
        let k4 = a.rate(&s4, u[1]);
        for i in 0..2 {
            self.next[i] = fma(dt / 6.0, fma(2.0, k2[i] + k3[i], k1[i]) + k4[i], s0[i]);
        }
        [s0, s2, s3, s4].map(|s| [u[0], a.applied(&s)])
    }

    pub(super) fn commit(&mut self) {
        self.s = self.next;
    }
}

/// The sensor: the state `delay` steps ago (the initial state before that) plus seeded
/// Gaussian noise. The delay line is allocated once, before the first step.
pub(super) struct Sensor {
    sigma: [f64; NX],
    noisy: bool,
    delay: usize,
    line: Vec<[f64; NX]>,
    rng: Xoshiro256PlusPlus,
}

impl Sensor {
    /// The scenario's sensor, None when it is ideal (the paper's loop).
    pub(super) fn of(sc: &Scenario) -> Result<Option<Sensor>> {
        let spec = &sc.exogenous.sensor;
        if spec.is_ideal() {
            return Ok(None);
        }
        let (sigma, delay) = (spec.sigmas()?, spec.delay_steps(sc.sim.dt)?);
        let noisy = sigma.iter().any(|s| *s > 0.0);
        let line = vec![sc.x0; delay + 1];
        Ok(Some(Sensor { sigma, noisy, delay, line, rng: Xoshiro256PlusPlus::seed_from_u64(spec.seed) }))
    }

    /// What the controller measures at step k of true state x (call once per step, in order).
    pub(super) fn measure(&mut self, k: usize, x: &[f64; NX]) -> [f64; NX] {
        let n = self.delay + 1;
        self.line[k % n] = *x;
        // Before the delay has passed, the slot still holds the initial state.
        let mut y = self.line[(k + 1) % n];
        if self.noisy {
            for (yi, s) in y.iter_mut().zip(self.sigma) {
                // Draw for every channel in order, so that one sigma's change moves no other.
                let z: f64 = StandardNormal.sample(&mut self.rng);
                *yi += s * z;
            }
        }
        y
    }
}

/// The plant inputs of one step: through the actuator if there is one, the held output else;
/// and the measured V and h for the error integrals when a sensor model is on.
#[inline(always)]
pub(super) fn stage_inputs<M: MulAdd>(
    act: Option<&mut Actuator>,
    u: &[f64; NU],
    y: Option<&[f64; NX]>,
    dt: f64,
) -> StageInputs {
    let u = match act {
        Some(a) => a.stages::<M>(u, dt),
        None => [*u; 4],
    };
    StageInputs { u, measured: y.map(|y| [y[ix::V], y[ix::H]]) }
}

/// The recorded exogenous channels at time t, None when the run records none.
#[inline(always)]
pub(super) fn channels(sc: &Scenario, t: f64, applied: f64, y: &[f64; NX]) -> Option<[f64; EXOGENOUS_CHANNELS]> {
    if !sc.exogenous.recorded() {
        return None;
    }
    let mut c = [0.0; EXOGENOUS_CHANNELS];
    c[0] = applied;
    c[1..5].copy_from_slice(&sc.exogenous.disturbances.at(t));
    c[5..].copy_from_slice(y);
    Some(c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::num::Unfused;

    /// Unlimited, the actuator's RK4 matches the exact step response of the second-order
    /// system, delta(t) = 1 - e^(-zeta w t) (cos(wd t) + zeta w / wd sin(wd t)), to RK4's error.
    #[test]
    fn actuator_step_response_is_the_exact_one() {
        let spec = ActuatorSpec { omega: 20.0, zeta: 0.5, rate_limit: 1e9, position: [-10.0, 10.0] };
        let mut a = Actuator::new(spec, 0.0);
        let dt = 1e-3;
        for _ in 0..1000 {
            a.stages::<Unfused>(&[0.0, 1.0], dt);
            a.commit();
        }
        let (w, z) = (20.0f64, 0.5f64);
        let wd = w * (1.0 - z * z).sqrt();
        let want = 1.0 - (-z * w).exp() * (wd.cos() + z * w / wd * wd.sin());
        assert!((a.applied() - want).abs() < 1e-10, "{} vs {want}", a.applied());
    }

    /// The delay line returns the state of `delay` steps before, the initial one before that.
    #[test]
    fn sensor_delay_line() {
        let mut sc = Scenario::from_trim(crate::Vehicle::parker2007(), 7710.0, 85000.0, 0.0, 0.0).unwrap();
        sc.exogenous.sensor.delay = 3.0 * sc.sim.dt;
        let mut s = Sensor::of(&sc).unwrap().unwrap();
        for k in 0..10 {
            let x = [k as f64; NX];
            let y = s.measure(k, &x);
            assert_eq!(y[0], if k < 3 { sc.x0[0] } else { (k - 3) as f64 }, "step {k}");
        }
    }
}
