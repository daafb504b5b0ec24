//! Sliding-mode disturbance observer (paper eqs 26-28, n = 2, with A_i in its input as in
//! controller.md §3.2): a Levant differentiator of the top chain state S with the known part
//! of its rate fed forward, so that zeta_1 estimates the unknown part Delta.

use crate::hosm::spow;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmdoGains {
    /// Lipschitz constant L of Delta''.
    pub lipschitz: f64,
    /// (lambda_0, lambda_1, lambda_2).
    pub lambda: [f64; 3],
}

impl SmdoGains {
    /// The paper's values: L = 3, lambda = (1.5, 1.3, 1.1).
    pub fn paper() -> Self {
        SmdoGains { lipschitz: 3.0, lambda: [1.5, 1.3, 1.1] }
    }
    /// Levant (2003) recursive-form gains for n = 2: (2, 1.5, 1.1).
    pub fn levant() -> Self {
        SmdoGains { lipschitz: 3.0, lambda: [2.0, 1.5, 1.1] }
    }
}

/// One channel: state (zeta_0, zeta_1, zeta_2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Smdo {
    pub gains: SmdoGains,
    pub z: [f64; 3],
    /// lambda_0 L^(1/3), lambda_1 L^(1/2), lambda_2 L, computed once.
    k: [f64; 3],
}

impl Smdo {
    /// Started at zeta_0 = S(0), zeta_1 = zeta_2 = 0 (controller.md §3.4).
    pub fn new(gains: SmdoGains, s0: f64) -> Self {
        Smdo::at(gains, [s0, 0.0, 0.0])
    }

    /// An observer in state `z`.
    pub fn at(gains: SmdoGains, z: [f64; 3]) -> Self {
        let (l, [g0, g1, g2]) = (gains.lipschitz, gains.lambda);
        Smdo { gains, z, k: [g0 * l.cbrt(), g1 * l.sqrt(), g2 * l] }
    }

    /// Disturbance estimate used by the control (zeta_1).
    #[inline]
    pub fn estimate(&self) -> f64 {
        self.z[1]
    }

    /// d/dt of the observer state for measured S, known drift A and applied input u~.
    #[inline]
    pub fn rate(&self, s: f64, a: f64, u: f64) -> [f64; 3] {
        let [k0, k1, k2] = self.k;
        let v0 = -k0 * spow(self.z[0] - s, 2.0 / 3.0) + self.z[1];
        // |e|^(1/2) by sqrt: cheaper than powf.
        let e1 = self.z[1] - v0;
        let v1 = -k1 * e1.abs().sqrt().copysign(e1) + self.z[2];
        let sgn = if self.z[2] == v1 { 0.0 } else { (self.z[2] - v1).signum() };
        [v0 + a + u, v1, -k2 * sgn]
    }

    /// Explicit Euler step (the observer runs as a sampled law).
    #[inline]
    pub fn step(&mut self, s: f64, a: f64, u: f64, dt: f64) {
        let r = self.rate(s, a, u);
        for i in 0..3 {
            self.z[i] += dt * r[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// controller.md §3.2 test vector.
    #[test]
    fn test_vector() {
        let o = Smdo::at(SmdoGains::paper(), [0.5, 0.1, -0.2]);
        let r = o.rate(0.3, 0.05, -0.1);
        let want = [-0.6898636223, -2.136777882, -3.3];
        for i in 0..3 {
            assert!((r[i] - want[i]).abs() < 1e-9, "{i}: {} vs {}", r[i], want[i]);
        }
    }

    /// With S' = A + u + Delta(t), zeta_1 converges to Delta (here a slow sinusoid).
    #[test]
    fn estimates_a_smooth_disturbance() {
        let dt = 1e-3;
        let delta = |t: f64| 0.2 + 0.5 * (0.5 * t).sin();
        let (mut s, mut o) = (0.0, Smdo::new(SmdoGains::paper(), 0.0));
        let mut worst = 0.0f64;
        for k in 0..40_000 {
            let t = k as f64 * dt;
            let (a, u) = (0.3 * (0.2 * t).cos(), -0.1);
            o.step(s, a, u, dt);
            s += dt * (a + u + delta(t));
            if t > 20.0 {
                worst = worst.max((o.estimate() - delta(t + dt)).abs());
            }
        }
        assert!(worst < 1e-3, "estimate error {worst}");
    }
}
