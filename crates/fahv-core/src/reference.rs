//! Reference generator: step commands through a linear prefilter whose output derivatives
//! up to order 4 follow exactly from the filter state (no numerical differentiation).

use crate::num::Scalar;

/// Prefilter shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PrefilterOrder {
    /// omega^2 / (s^2 + 2 zeta omega s + omega^2): the paper's filter. Its second
    /// derivative jumps at a step.
    Second,
    /// Two such filters in cascade: output derivatives up to order 3 are continuous.
    Fourth,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prefilter {
    pub omega: f64,
    pub zeta: f64,
    pub order: PrefilterOrder,
}

impl Default for Prefilter {
    /// omega_f = 0.06 rad/s, zeta_f = 0.95 (paper, §4).
    fn default() -> Self {
        Prefilter { omega: 0.06, zeta: 0.95, order: PrefilterOrder::Second }
    }
}

/// State of one channel's filter: (y1, y1') of the first stage and, for the fourth-order
/// cascade, (y2, y2') of the second. The reference is the last stage's output.
pub type FilterState = [f64; 4];

impl Prefilter {
    /// A filter at rest at `y0`.
    pub fn rest(&self, y0: f64) -> FilterState {
        [y0, 0.0, y0, 0.0]
    }

    /// Time derivative of the filter state under command `r`.
    #[inline(always)]
    pub fn rate(&self, s: &FilterState, r: f64) -> FilterState {
        self.rate_by(s, r)
    }

    /// [`Prefilter::rate`] over any number type: the batched loop takes four runs' filters
    /// in lanes, with the same operations (and so the same bits) in each lane.
    #[inline(always)]
    pub fn rate_by<T: Scalar>(&self, s: &[T; 4], r: T) -> [T; 4] {
        let (w2, c) = (self.omega * self.omega, 2.0 * self.zeta * self.omega);
        let a1 = (r - s[0]) * w2 - s[1] * c;
        match self.order {
            PrefilterOrder::Second => [s[1], a1, T::cst(0.0), T::cst(0.0)],
            PrefilterOrder::Fourth => [s[1], a1, s[3], (s[0] - s[2]) * w2 - s[3] * c],
        }
    }

    /// The reference y itself (the last stage's position), without its derivatives.
    #[inline(always)]
    pub fn value(&self, s: &FilterState) -> f64 {
        self.value_by(s)
    }

    /// [`Prefilter::value`] over any number type.
    #[inline(always)]
    pub fn value_by<T: Copy>(&self, s: &[T; 4]) -> T {
        match self.order {
            PrefilterOrder::Second => s[0],
            PrefilterOrder::Fourth => s[2],
        }
    }

    /// [`Prefilter::output`] under a ramping command: `r` with slope `r_dot` (r'' = 0, as
    /// between the knots of a piecewise-linear command). Only the second-order filter's third
    /// and fourth derivatives see the slope; the cascade's first stage absorbs it.
    #[inline(always)]
    pub fn output_ramp(&self, s: &FilterState, r: f64, r_dot: f64) -> [f64; 5] {
        match self.order {
            PrefilterOrder::Second => {
                let (w2, c) = (self.omega * self.omega, 2.0 * self.zeta * self.omega);
                let y2 = w2 * (r - s[0]) - c * s[1];
                let y3 = w2 * (r_dot - s[1]) - c * y2;
                let y4 = -w2 * y2 - c * y3;
                [s[0], s[1], y2, y3, y4]
            }
            PrefilterOrder::Fourth => self.output(s, r),
        }
    }

    /// Reference and its derivatives (y, y', y'', y''', y'''') under command `r`.
    #[inline(always)]
    pub fn output(&self, s: &FilterState, r: f64) -> [f64; 5] {
        let (w2, c) = (self.omega * self.omega, 2.0 * self.zeta * self.omega);
        // Each stage: y'' = w2 (input - y) - c y'; differentiate the relation repeatedly.
        let y1 = [s[0], s[1], w2 * (r - s[0]) - c * s[1]];
        let y1_3 = -w2 * y1[1] - c * y1[2];
        match self.order {
            PrefilterOrder::Second => {
                let y4 = -w2 * y1[2] - c * y1_3;
                [y1[0], y1[1], y1[2], y1_3, y4]
            }
            PrefilterOrder::Fourth => {
                let (y, yd) = (s[2], s[3]);
                let ydd = w2 * (y1[0] - y) - c * yd;
                let y3 = w2 * (y1[1] - yd) - c * ydd;
                let y4 = w2 * (y1[2] - ydd) - c * y3;
                [y, yd, ydd, y3, y4]
            }
        }
    }

    /// [`Prefilter::output`] over any number type (the batched loop's measurement), with the
    /// same operations. `output` keeps its own f64 copy: through this one the single-run loop
    /// ran 3-4 % slower in its explicit mode (docs/performance.md, "Copies"); a test checks
    /// that the two agree bit for bit.
    #[inline(always)]
    pub fn output_by<T: Scalar>(&self, s: &[T; 4], r: T) -> [T; 5] {
        let (w2, c) = (self.omega * self.omega, 2.0 * self.zeta * self.omega);
        // Each stage: y'' = w2 (input - y) - c y'; differentiate the relation repeatedly.
        let y1 = [s[0], s[1], (r - s[0]) * w2 - s[1] * c];
        let y1_3 = y1[1] * -w2 - y1[2] * c;
        match self.order {
            PrefilterOrder::Second => {
                let y4 = y1[2] * -w2 - y1_3 * c;
                [y1[0], y1[1], y1[2], y1_3, y4]
            }
            PrefilterOrder::Fourth => {
                let (y, yd) = (s[2], s[3]);
                let ydd = (y1[0] - y) * w2 - yd * c;
                let y3 = (y1[1] - yd) * w2 - ydd * c;
                let y4 = (y1[2] - ydd) * w2 - y3 * c;
                [y, yd, ydd, y3, y4]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The generic output (the batch's) has the bits of the f64 one, for both orders.
    #[test]
    fn generic_output_has_the_bits_of_the_f64_one() {
        let mut u = crate::test_rng::uniform_pm1(7);
        for order in [PrefilterOrder::Second, PrefilterOrder::Fourth] {
            let f = Prefilter { order, ..Prefilter::default() };
            for _ in 0..200 {
                let s = [8e4 + 1e4 * u(), 50.0 * u(), 8e4 + 1e4 * u(), 9.0 * u()];
                let r = 8e4 + 2e3 * u();
                let (a, b) = (f.output(&s, r), f.output_by(&s, r));
                assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{order:?} {s:?} {r}");
            }
        }
    }

    #[test]
    fn second_order_prefilter_jumps_at_the_step_match_closed_form() {
        // The paper's prefilter (omega_f = 0.06, zeta_f = 0.95) on its 100 ft/s and 2000 ft steps
        // (docs/paper-deviations.md D17): y''(0+) = omega^2 dr and y'''(0+) = -2 zeta omega y''(0+),
        // so V_d''(0+) = 0.36, h_d''(0+) = 7.2, h_d'''(0+) = -0.821.
        let f = Prefilter::default();
        let v = f.output(&f.rest(0.0), 100.0);
        assert!((v[2] - 0.36).abs() < 1e-15);
        let h = f.output(&f.rest(0.0), 2000.0);
        assert!((h[2] - 7.2).abs() < 1e-12 && (h[3] + 2.0 * 0.95 * 0.06 * 7.2).abs() < 1e-12);
    }

    #[test]
    fn derivatives_are_consistent_with_the_state_rate() {
        // Integrate finely and check y' and y'' against differences of the output.
        for order in [PrefilterOrder::Second, PrefilterOrder::Fourth] {
            let f = Prefilter { order, ..Prefilter::default() };
            let mut s = f.rest(0.0);
            let dt = 1e-3;
            let mut prev = f.output(&s, 1.0);
            for _ in 0..300_000 {
                let k1 = f.rate(&s, 1.0);
                let add = |a: &FilterState, b: &FilterState, h: f64| -> FilterState {
                    std::array::from_fn(|i| a[i] + h * b[i])
                };
                let k2 = f.rate(&add(&s, &k1, dt / 2.0), 1.0);
                let k3 = f.rate(&add(&s, &k2, dt / 2.0), 1.0);
                let k4 = f.rate(&add(&s, &k3, dt), 1.0);
                s = std::array::from_fn(|i| s[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
                let out = f.output(&s, 1.0);
                assert_eq!(f.value(&s), out[0]);
                for k in 0..4 {
                    let fd = (out[k] - prev[k]) / dt;
                    let mid = 0.5 * (out[k + 1] + prev[k + 1]);
                    assert!((fd - mid).abs() < 1e-8, "{order:?} order {k}: {fd} vs {mid}");
                }
                prev = out;
            }
            // Unit DC gain.
            assert!((prev[0] - 1.0).abs() < 1e-3, "{order:?}: {}", prev[0]);
        }
    }
}
